/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later
------------------------------------------------------------------------- */

#include "compute_contact_local.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_cohesive_history.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "pair_cohesive.h"
#include "update.h"

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

ComputeContactLocal::ComputeContactLocal(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), pair(nullptr), nmax(0), rows(nullptr)
{
  if (narg != 3)
    error->all(FLERR, "Illegal compute {} command: it takes no arguments after the style (got {})",
               style, narg - 3);
  local_flag = 1;
  size_local_rows = 0;
  size_local_cols = NCOLUMNS;
  scalar_flag = 1;
  extscalar = 1;
  comm_forward = 4;
}

/* ---------------------------------------------------------------------- */

ComputeContactLocal::~ComputeContactLocal()
{
  memory->destroy(rows);
}

/* ---------------------------------------------------------------------- */

void ComputeContactLocal::init()
{
  pair = dynamic_cast<PairCohesive *>(force->pair_match("^cohesive", 0));
  if (!pair) error->all(FLERR, "Compute {} requires pair style cohesive", style);
}

/* ----------------------------------------------------------------------
   a contact is counted on the rank and at the list entry that computes its
   force: newton off lists hold pairs with a ghost on both ranks, keep the
   one whose owned atom has the lower tag
------------------------------------------------------------------------- */

int ComputeContactLocal::scan_contacts(bool store)
{
  NeighList *list = pair->list;
  FixCohesiveHistory *history = pair->history_fix();
  if (!list || !history || !list->numneigh) return 0;

  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const tagint *tag = atom->tag;
  const int *mask = atom->mask;
  double **x = atom->x;
  const int stride = history->values_per_contact();

  int count = 0;
  PairCohesive::ContactForces c;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    const int *jlist = list->firstneigh[i];
    const double *hist = history->slots(i);
    for (int jj = 0; jj < list->numneigh[i]; jj++, hist += stride) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;
      if (!newton_pair && j >= nlocal && tag[i] > tag[j]) continue;
      if (!pair->contact_forces(i, j, hist, c)) continue;
      if (store) {
        double *row = rows[count];
        row[COL_ID1] = tag[i];
        row[COL_ID2] = tag[j];
        row[COL_BX] = x[j][0] - x[i][0];    // branch vector r_ij = r_j - r_i
        row[COL_BY] = x[j][1] - x[i][1];
        row[COL_NE] = c.Ne;
        row[COL_NV] = c.Nv;
        row[COL_NA] = c.Na;
        row[COL_T] = c.T;
        row[COL_DELTA] = c.delta;
        row[COL_SLIDING] = c.sliding;
        row[COL_BIRTH] = c.birth;
      }
      count++;
    }
  }
  return count;
}

/* ---------------------------------------------------------------------- */

void ComputeContactLocal::compute_local()
{
  invoked_local = update->ntimestep;
  // ghosts from the current positions and velocities of their owners, as a
  // plain forward comm would, but placed with the box of the last force
  // evaluation: a fix may have changed the box after the forces (fix
  // shear/dilate, fix deform: new tilt and height at the end of the step),
  // and images placed with the new box would shift every contact across a
  // periodic boundary by V dt, far more than the overlaps of stiff grains
  // (V dt / h ~ 50 at h0 = 1e-5)
  comm->forward_comm(this);
  const int count = scan_contacts(false);
  if (count > nmax) {
    nmax = count + count / 4 + 1;
    memory->destroy(rows);
    memory->create(rows, nmax, NCOLUMNS, "contact/local:rows");
    array_local = rows;
  }
  size_local_rows = count;
  scan_contacts(true);
  array_local = rows;
}

/* ----------------------------------------------------------------------
   ghost positions with the box of the last force evaluation, and ghost
   velocities with the image velocity of a deforming box (remap v), as
   AtomVec::pack_comm_vel adds it
------------------------------------------------------------------------- */

int ComputeContactLocal::pack_forward_comm(int n, int *list, double *buf, int pbc_flag, int *pbc)
{
  double **x = atom->x;
  double **v = atom->v;
  const int *mask = atom->mask;
  double dx = 0.0, dy = 0.0, dvx = 0.0, dvy = 0.0;
  if (pbc_flag) {
    const double *box = pair->force_box;
    dx = pbc[0] * box[0] + pbc[5] * box[2];
    dy = pbc[1] * box[1];
  }
  const bool remap = pbc_flag && domain->deform_vremap;
  if (remap) {
    const double *h_rate = domain->h_rate;
    dvx = pbc[0] * h_rate[0] + pbc[5] * h_rate[5] + pbc[4] * h_rate[4];
    dvy = pbc[1] * h_rate[1] + pbc[3] * h_rate[3];
  }
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list[k];
    const bool shift = remap && (mask[j] & domain->deform_groupbit);
    buf[m++] = x[j][0] + dx;
    buf[m++] = x[j][1] + dy;
    buf[m++] = v[j][0] + (shift ? dvx : 0.0);
    buf[m++] = v[j][1] + (shift ? dvy : 0.0);
  }
  return m;
}

void ComputeContactLocal::unpack_forward_comm(int n, int first, double *buf)
{
  double **x = atom->x;
  double **v = atom->v;
  int m = 0;
  for (int i = first; i < first + n; i++) {
    x[i][0] = buf[m++];
    x[i][1] = buf[m++];
    v[i][0] = buf[m++];
    v[i][1] = buf[m++];
  }
}

/* ---------------------------------------------------------------------- */

double ComputeContactLocal::compute_scalar()
{
  invoked_scalar = update->ntimestep;
  // not const: the serial MPI stand-in of LAMMPS (-DBUILD_MPI=off) takes void *
  double mine = scan_contacts(false);
  MPI_Allreduce(&mine, &scalar, 1, MPI_DOUBLE, MPI_SUM, world);
  return scalar;
}

/* ---------------------------------------------------------------------- */

double ComputeContactLocal::memory_usage()
{
  return (double) nmax * NCOLUMNS * sizeof(double);
}
