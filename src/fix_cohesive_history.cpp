/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later
------------------------------------------------------------------------- */

#include "fix_cohesive_history.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair.h"
#include "update.h"

#include <algorithm>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr int INITIAL_CAPACITY = 8;

/* ---------------------------------------------------------------------- */

FixCohesiveHistory::FixCohesiveHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), birth_index(0), nvalues(0), pair(nullptr), npartner(nullptr),
    partner_tag(nullptr), partner_values(nullptr), capacity(INITIAL_CAPACITY), nmax_atom(0),
    partners_current(true), fold_every_step(false), slot_offset(nullptr), slot_values(nullptr), maxlocal_slots(0),
    maxslots(0)
{
  if (narg != 5)
    error->all(FLERR, "Illegal fix {} command: expected <nvalues> <birth_index>", style);
  nvalues = utils::inumeric(FLERR, arg[3], false, lmp);
  birth_index = utils::inumeric(FLERR, arg[4], false, lmp);
  if (nvalues < 1) error->all(FLERR, "Fix {}: nvalues must be >= 1, got {}", style, nvalues);
  if (birth_index < 0 || birth_index >= nvalues)
    error->all(FLERR, "Fix {}: birth_index must be in [0, {}), got {}", style, nvalues,
               birth_index);

  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  maxexchange_dynamic = 1;

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  update_maxexchange();
}

/* ---------------------------------------------------------------------- */

FixCohesiveHistory::~FixCohesiveHistory()
{
  if (copymode) return;
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(npartner);
  memory->sfree(partner_tag);
  memory->sfree(partner_values);
  memory->destroy(slot_offset);
  memory->sfree(slot_values);
}

/* ---------------------------------------------------------------------- */

int FixCohesiveHistory::setmask()
{
  int mask = 0;
  mask |= POST_INTEGRATE;
  mask |= PRE_EXCHANGE;
  mask |= POST_NEIGHBOR;
  mask |= MIN_PRE_EXCHANGE;
  mask |= MIN_POST_NEIGHBOR;
  mask |= POST_RUN;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixCohesiveHistory::init()
{
  pair = force->pair_match("^cohesive", 0);
  if (!pair)
    error->all(FLERR, "Fix {} requires pair style cohesive (it is created by that pair style)",
               style);

  // fixes act in the order of the fix list.  One that acts in pre_exchange
  // before this fix (defined before the pair style) may migrate, sort, create
  // or delete atoms there (fix deform flip, balance, deposit ...), after which
  // the slots no longer match the atoms: then the history is saved on the
  // atoms at every step, before any pre_exchange
  fold_every_step = false;
  std::string first;
  const auto &fixes = modify->get_fix_list();
  for (std::size_t k = 0; k < fixes.size() && fixes[k] != this; k++)
    if (modify->fmask[k] & (PRE_EXCHANGE | MIN_PRE_EXCHANGE)) {
      fold_every_step = true;
      first = fmt::format("{} ({})", fixes[k]->id, fixes[k]->style);
      break;
    }
  if (fold_every_step && comm->me == 0)
    error->warning(FLERR,
                   "Fix {} is defined before pair_style cohesive and acts before the contact "
                   "history when atoms migrate: the history is saved on the atoms at every "
                   "step (slower); define pair_style cohesive before that fix",
                   first);
}

/* ---------------------------------------------------------------------- */

void FixCohesiveHistory::setup_post_neighbor()
{
  post_neighbor();
}

void FixCohesiveHistory::post_neighbor()
{
  unfold_partners_into_slots();
}

void FixCohesiveHistory::post_integrate()
{
  if (fold_every_step) fold_slots_into_partners();
}

void FixCohesiveHistory::pre_exchange()
{
  if (!partners_current) fold_slots_into_partners();
}

void FixCohesiveHistory::min_pre_exchange()
{
  fold_slots_into_partners();
}

void FixCohesiveHistory::min_post_neighbor()
{
  unfold_partners_into_slots();
}

// atoms can be moved or deleted between runs: keep the history on the atoms
void FixCohesiveHistory::post_run()
{
  if (!partners_current) fold_slots_into_partners();
}

/* ----------------------------------------------------------------------
   copy every active slot into the partner lists of both atoms of the pair.
   newton on: a pair with a ghost atom exists on one rank only, so records
   put on ghosts are sent back to their owners (variable-size reverse comm).
   newton off: the owner of the ghost has the same pair in its own list.
------------------------------------------------------------------------- */

void FixCohesiveHistory::fold_slots_into_partners()
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton_pair = force->newton_pair;
  const tagint *const tag = atom->tag;

  for (int i = 0; i < nall; i++) npartner[i] = 0;

  NeighList *list = pair ? pair->list : nullptr;
  if (list && slot_values) {
    const int inum = list->inum;
    const int *const ilist = list->ilist;
    const int *const numneigh = list->numneigh;
    int **firstneigh = list->firstneigh;
    for (int ii = 0; ii < inum; ii++) {
      const int i = ilist[ii];
      const int *const jlist = firstneigh[i];
      const int jnum = numneigh[i];
      const double *s = slots(i);
      for (int jj = 0; jj < jnum; jj++, s += nvalues) {
        if (s[birth_index] < 0.0) continue;
        const int j = jlist[jj] & NEIGHMASK;
        add_partner(i, tag[j], s);
        if (newton_pair || j < nlocal) add_partner(j, tag[i], s);
      }
    }
  }

  if (newton_pair) comm->reverse_comm_variable(this);
  for (int i = nlocal; i < nall; i++) npartner[i] = 0;

  partners_current = true;
  update_maxexchange();
}

/* ----------------------------------------------------------------------
   give each entry of the new neighbor list its record, found by the tag of
   the partner in the owned atom's partner list; other entries start empty
------------------------------------------------------------------------- */

void FixCohesiveHistory::unfold_partners_into_slots()
{
  NeighList *list = pair->list;
  const int nlocal = atom->nlocal;
  const tagint *const tag = atom->tag;
  const int inum = list->inum;
  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  if (nlocal > maxlocal_slots) {
    maxlocal_slots = atom->nmax;
    memory->destroy(slot_offset);
    memory->create(slot_offset, maxlocal_slots, "cohesive/history:slot_offset");
  }
  bigint nslots = 0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    slot_offset[i] = nslots;
    nslots += numneigh[i];
  }
  if (nslots > maxslots || !slot_values) {
    maxslots = std::max<bigint>(nslots + nslots / 4, 1);
    memory->sfree(slot_values);
    slot_values = (double *) memory->smalloc(maxslots * nvalues * sizeof(double),
                                             "cohesive/history:slot_values");
  }

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];
    const int n = npartner[i];
    const tagint *const ptag = &partner_tag[(bigint) i * capacity];
    const double *const pval = &partner_values[(bigint) i * capacity * nvalues];
    double *s = slots(i);
    for (int jj = 0; jj < jnum; jj++, s += nvalues) {
      const tagint tj = tag[jlist[jj] & NEIGHMASK];
      int k = 0;
      while (k < n && ptag[k] != tj) k++;
      if (k < n) {
        memcpy(s, &pval[k * nvalues], nvalues * sizeof(double));
      } else {
        for (int m = 0; m < nvalues; m++) s[m] = 0.0;
        s[birth_index] = -1.0;
      }
    }
  }
  partners_current = false;
}

/* ---------------------------------------------------------------------- */

void FixCohesiveHistory::add_partner(int i, tagint tagj, const double *values)
{
  if (npartner[i] >= capacity) ensure_capacity(2 * capacity);
  const int k = npartner[i]++;
  partner_tag[(bigint) i * capacity + k] = tagj;
  memcpy(&partner_values[((bigint) i * capacity + k) * nvalues], values, nvalues * sizeof(double));
}

/* ----------------------------------------------------------------------
   more partners per atom than fit: grow the per-atom stride, keep contents
------------------------------------------------------------------------- */

void FixCohesiveHistory::ensure_capacity(int newcap)
{
  if (newcap <= capacity) return;
  auto new_tag = (tagint *) memory->smalloc((bigint) nmax_atom * newcap * sizeof(tagint),
                                            "cohesive/history:partner_tag");
  auto new_values = (double *) memory->smalloc(
      (bigint) nmax_atom * newcap * nvalues * sizeof(double), "cohesive/history:partner_values");
  for (int i = 0; i < nmax_atom; i++) {
    const int n = npartner[i];
    if (n <= 0) continue;
    memcpy(&new_tag[(bigint) i * newcap], &partner_tag[(bigint) i * capacity], n * sizeof(tagint));
    memcpy(&new_values[(bigint) i * newcap * nvalues],
           &partner_values[(bigint) i * capacity * nvalues], n * nvalues * sizeof(double));
  }
  memory->sfree(partner_tag);
  memory->sfree(partner_values);
  partner_tag = new_tag;
  partner_values = new_values;
  capacity = newcap;
}

/* ---------------------------------------------------------------------- */

void FixCohesiveHistory::update_maxexchange()
{
  int maxn = 0;
  for (int i = 0; i < atom->nlocal; i++) maxn = std::max(maxn, npartner[i]);
  maxexchange = 1 + maxn * (1 + nvalues);
}

/* ----------------------------------------------------------------------
   per-atom storage, called through Atom::GROW
------------------------------------------------------------------------- */

void FixCohesiveHistory::grow_arrays(int nmax)
{
  if (nmax <= nmax_atom) return;
  memory->grow(npartner, nmax, "cohesive/history:npartner");
  partner_tag = (tagint *) memory->srealloc(partner_tag, (bigint) nmax * capacity * sizeof(tagint),
                                            "cohesive/history:partner_tag");
  partner_values = (double *) memory->srealloc(partner_values,
                                               (bigint) nmax * capacity * nvalues * sizeof(double),
                                               "cohesive/history:partner_values");
  for (int i = nmax_atom; i < nmax; i++) npartner[i] = 0;
  nmax_atom = nmax;
}

void FixCohesiveHistory::copy_arrays(int i, int j, int /*delflag*/)
{
  npartner[j] = npartner[i];
  memcpy(&partner_tag[(bigint) j * capacity], &partner_tag[(bigint) i * capacity],
         npartner[i] * sizeof(tagint));
  memcpy(&partner_values[(bigint) j * capacity * nvalues],
         &partner_values[(bigint) i * capacity * nvalues], npartner[i] * nvalues * sizeof(double));
}

void FixCohesiveHistory::set_arrays(int i)
{
  npartner[i] = 0;
}

/* ----------------------------------------------------------------------
   one atom's partner list as: count, then (tag, values) per partner
------------------------------------------------------------------------- */

int FixCohesiveHistory::pack_exchange(int i, double *buf)
{
  int m = 0;
  buf[m++] = npartner[i];
  for (int k = 0; k < npartner[i]; k++) {
    buf[m++] = ubuf(partner_tag[(bigint) i * capacity + k]).d;
    memcpy(&buf[m], &partner_values[((bigint) i * capacity + k) * nvalues],
           nvalues * sizeof(double));
    m += nvalues;
  }
  return m;
}

int FixCohesiveHistory::unpack_exchange(int nlocal, double *buf)
{
  int m = 0;
  npartner[nlocal] = 0;
  const int n = static_cast<int>(buf[m++]);
  for (int k = 0; k < n; k++) {
    const tagint t = (tagint) ubuf(buf[m++]).i;
    add_partner(nlocal, t, &buf[m]);
    m += nvalues;
  }
  // an arriving atom may have more partners than any before it
  maxexchange = std::max(maxexchange, 1 + n * (1 + nvalues));
  return m;
}

int FixCohesiveHistory::pack_reverse_comm_size(int n, int first)
{
  int m = 0;
  for (int i = first; i < first + n; i++) m += 1 + npartner[i] * (1 + nvalues);
  return m;
}

int FixCohesiveHistory::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) m += pack_exchange(i, &buf[m]);
  return m;
}

void FixCohesiveHistory::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int i = list[k];
    const int np = static_cast<int>(buf[m++]);
    for (int p = 0; p < np; p++) {
      const tagint t = (tagint) ubuf(buf[m++]).i;
      add_partner(i, t, &buf[m]);
      m += nvalues;
    }
  }
}

/* ----------------------------------------------------------------------
   restart files: global part holds the record layout; the per-atom part
   the partner lists.  Called on all ranks, so the fold may communicate.
------------------------------------------------------------------------- */

void FixCohesiveHistory::write_restart(FILE *fp)
{
  if (!partners_current) fold_slots_into_partners();
  if (comm->me == 0) {
    double layout[2] = {(double) nvalues, (double) birth_index};
    int size = sizeof(layout);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(layout, sizeof(double), 2, fp);
  }
}

void FixCohesiveHistory::restart(char *buf)
{
  auto layout = (double *) buf;
  if (static_cast<int>(layout[0]) != nvalues || static_cast<int>(layout[1]) != birth_index)
    error->all(FLERR,
               "Contact history in the restart file has {} values per contact, this version of "
               "pair style cohesive expects {}: the restart file was written by another version",
               static_cast<int>(layout[0]), nvalues);
}

int FixCohesiveHistory::pack_restart(int i, double *buf)
{
  const int m = pack_exchange(i, &buf[1]);
  buf[0] = m + 1;
  return m + 1;
}

void FixCohesiveHistory::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  unpack_exchange(nlocal, &extra[nlocal][m]);
  partners_current = true;
}

int FixCohesiveHistory::size_restart(int i)
{
  return 2 + npartner[i] * (1 + nvalues);
}

// called on all ranks, but only rank 0's value sizes the per-atom buffers of
// read_restart: it must be the largest over all ranks
int FixCohesiveHistory::maxsize_restart()
{
  int maxn = 0;
  for (int i = 0; i < atom->nlocal; i++) maxn = std::max(maxn, npartner[i]);
  int maxn_all = 0;
  MPI_Allreduce(&maxn, &maxn_all, 1, MPI_INT, MPI_MAX, world);
  return 2 + maxn_all * (1 + nvalues);
}

/* ---------------------------------------------------------------------- */

double FixCohesiveHistory::memory_usage()
{
  double bytes = (double) nmax_atom * sizeof(int);
  bytes += (double) nmax_atom * capacity * (sizeof(tagint) + nvalues * sizeof(double));
  bytes += (double) maxlocal_slots * sizeof(bigint);
  bytes += (double) maxslots * nvalues * sizeof(double);
  return bytes;
}
