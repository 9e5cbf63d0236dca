/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Gear's 4-value predictor-corrector for second-order equations, in
   unscaled form: per atom and direction the position r, velocity v,
   acceleration a and its time derivative b (the 4 values r, dt v,
   dt^2 a/2, dt^3 b/6 of the Nordsieck vector of Allen & Tildesley, App. E).
   Predictor (Taylor series), at the start of the step:
     r += v dt + a dt^2/2 + b dt^3/6,  v += a dt + b dt^2/2,  a += b dt
   forces and torques are then evaluated at the predicted positions AND
   velocities (the contact law is velocity dependent); corrector, with
   the acceleration error e = f/m - a_predicted:
     r += c0 e dt^2/2,  v += c1 e dt/2,  a += c2 e,  b += 3 c3 e/dt
   with (c0, c1, c2, c3) = (1/6, 5/6, 1, 1/3).  The same scheme advances
   the rotation rate omega_z with the torque and I = m r^2/2 (disks); the
   orientation angle is not needed by the contact law and not stored.
   The corrector multiplies by 1/m and divides by I kept per atom (the same
   operations as from the masses and radii, so the same round-off; a
   product by 1/I would differ in the last bit, and dense flows amplify
   that into other trajectories of the fragile tests): computed at setup
   and after every neighbour build (atoms exchanged, sorted, created or
   deleted), carried with the atom by copy_arrays and pack/unpack_exchange;
   with a fix adapt (masses or radii changing during a run) it divides.
------------------------------------------------------------------------- */

#include "fix_gear_sphere.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;

// most steps whose neighbour check one plan skips (neighcheck): bounds the
// time over which the speeds, accelerations and box rate of the plan hold
static constexpr int MAXSKIP = 50;

/* ---------------------------------------------------------------------- */

FixGearSphere::FixGearSphere(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), deriv(nullptr), primed(nullptr), unprimed(1), massprop(nullptr),
    varmass(0), safety(0.0), armed(0), skipping(0), boxknown(0), nskipped(0), nevaluated(0)
{
  // Gear's coefficients for the 4-value scheme of second-order equations
  corrector[0] = 1.0 / 6.0;
  corrector[1] = 5.0 / 6.0;
  corrector[2] = 1.0;
  corrector[3] = 1.0 / 3.0;

  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "corrector") {
      if (iarg + 5 > narg)
        error->all(FLERR, "Fix gear/sphere: keyword 'corrector' needs 4 values c0 c1 c2 c3");
      for (int k = 0; k < 4; k++) {
        corrector[k] = utils::numeric(FLERR, arg[iarg + 1 + k], false, lmp);
        if (!(corrector[k] > 0.0 && corrector[k] <= 1.0))
          error->all(FLERR, "Fix gear/sphere: corrector coefficient c{} must be in (0, 1], got {}",
                     k, corrector[k]);
      }
      iarg += 5;
    } else if (key == "neighcheck") {
      if (iarg + 2 > narg)
        error->all(FLERR, "Fix gear/sphere: keyword 'neighcheck' needs a value (0 < s <= 0.9)");
      safety = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(safety > 0.0 && safety <= 0.9))
        error->all(FLERR, "Fix gear/sphere: neighcheck safety must be in (0, 0.9], got {}", safety);
      iarg += 2;
    } else
      error->all(FLERR, "Fix gear/sphere: unknown keyword '{}' (accepted: corrector, neighcheck)",
                 key);
  }

  time_integrate = 1;
  restart_peratom = 1;
  restart_global = 1;
  create_attribute = 1;
  maxexchange = NDERIV + 1;
  // per-atom output f_ID[1..6]: ax ay bx by alpha beta
  peratom_flag = 1;
  size_peratom_cols = NDERIV;
  peratom_freq = 1;
  // global output f_ID[1], f_ID[2]: steps whose neighbour check was skipped,
  // evaluations of the margin (neighcheck)
  vector_flag = 1;
  size_vector = 2;
  extvector = 0;
  for (int c = 0; c < 8; c++)
    for (int k = 0; k < 3; k++) corners_hold[c][k] = corners_prev[c][k] = 0.0;
  boxstep = 0.0;

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

/* ---------------------------------------------------------------------- */

FixGearSphere::~FixGearSphere()
{
  if (copymode) return;
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(deriv);
  memory->destroy(primed);
  memory->destroy(massprop);
}

/* ---------------------------------------------------------------------- */

int FixGearSphere::setmask()
{
  int mask = 0;
  mask |= INITIAL_INTEGRATE;
  mask |= POST_NEIGHBOR;
  mask |= FINAL_INTEGRATE;
  mask |= POST_RUN;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixGearSphere::init()
{
  if (domain->dimension != 2)
    error->all(FLERR, "Fix gear/sphere integrates 2D disks: use 'dimension 2'");
  if (!atom->radius_flag || !atom->omega_flag || !atom->torque_flag || !atom->rmass_flag)
    error->all(FLERR, "Fix gear/sphere requires 'atom_style sphere'");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix gear/sphere does not support run_style respa");
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && atom->radius[i] <= 0.0)
      error->one(FLERR, "Fix gear/sphere requires finite-size disks (atom {} has radius 0)",
                 atom->tag[i]);

  // fix adapt (diameter, mass) changes masses and radii between neighbour
  // builds: the precomputed 1/m and I would go stale
  varmass = 0;
  for (const auto &ifix : modify->get_fix_list())
    if (utils::strmatch(ifix->style, "^adapt")) varmass = 1;

  // neighcheck steers the delay of LAMMPS's distance check: it starts from
  // LAMMPS's every-step check
  if (safety > 0.0) {
    if (neighbor->every != 1 || neighbor->delay != 0 || !neighbor->dist_check)
      error->all(FLERR,
                 "Fix gear/sphere neighcheck requires 'neigh_modify delay 0 every 1 check yes' "
                 "(got delay {} every {} check {})",
                 neighbor->delay, neighbor->every, neighbor->dist_check ? "yes" : "no");
    int count = 0;
    for (const auto &ifix : modify->get_fix_by_style("^gear/sphere"))
      if (static_cast<FixGearSphere *>(ifix)->safety > 0.0) count++;
    if (count > 1) error->all(FLERR, "Fix gear/sphere: only one fix may use neighcheck");
  }
}

/* ----------------------------------------------------------------------
   atoms whose derivatives are not known yet start from the forces of the
   setup evaluation: a = f/m, b = 0.  Fixes defined after this one add their
   setup forces later, so the first initial_integrate() takes them again
   from the complete forces; this early copy only serves output at step 0
------------------------------------------------------------------------- */

void FixGearSphere::setup(int /*vflag*/)
{
  // masses and radii may have changed since the last run (set, read_restart)
  compute_massprop();
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && !primed[i]) start_derivatives(i);
  unprimed = 1;
}

/* ----------------------------------------------------------------------
   after a neighbour build the local atoms are those exchanged, sorted,
   created or deleted in this step: their 1/m and I are recomputed
------------------------------------------------------------------------- */

void FixGearSphere::post_neighbor()
{
  compute_massprop();
  if (safety > 0.0) {
    // the margin is full again: plan the next check from the next step on
    domain->box_corners();
    memcpy(corners_hold, domain->corners, sizeof(corners_hold));
    neighbor->delay = 0;
    armed = 1;
    skipping = 0;
  }
}

void FixGearSphere::setup_post_neighbor()
{
  post_neighbor();
  // no box rate known before the first step of a run
  memcpy(corners_prev, corners_hold, sizeof(corners_prev));
  boxstep = 0.0;
  boxknown = 0;
}

// the deck's 'delay 0' again after a run (a run continued without setup
// measures the margin in its first step)
void FixGearSphere::post_run()
{
  if (safety <= 0.0) return;
  // checks skipped up to the end of the run: was the margin kept?
  if (skipping) {
    double unused[3];
    if (measure_margin(unused) <= 0.0) neighbor->ndanger++;
  }
  neighbor->delay = 0;
  skipping = 0;
}

/* ----------------------------------------------------------------------
   adaptive neighbour check, before the distance check of this step would
   run.  LAMMPS rebuilds once an atom has moved more than
   (skin - c1 - c2)/2 since the last build, c1, c2 the two largest
   displacements of the box corners (computed here in the same way), so the
   margin left is m = (skin - c1 - c2)/2 - max_i |x_i - xhold_i|; the box
   takes at most its largest corner displacement per step.  An atom moves over
   tau by at most v tau + a tau^2/2 with the largest speed and acceleration
   now, and the box by tau times its mean rate since the build: the check
   is skipped for the k steps that use a fraction 'safety' of m, minus one
   (other fixes move the box after this point of the step), at most
   MAXSKIP; none in the first step of a run.  When k < 1
   LAMMPS checks every step until the next build.  A margin found used up
   after skipped checks counts as a dangerous build.
------------------------------------------------------------------------- */

// the margin left before LAMMPS's trigger (all ranks); also the largest
// speed and acceleration and the box part (c1 + c2)/2 of the trigger
double FixGearSphere::measure_margin(double *vmax_amax_box)
{
  const double *__restrict x = atom->x[0];
  const double *__restrict v = atom->v[0];
  const double *__restrict d = deriv[0];
  const double *__restrict xh = neighbor->get_xhold()[0];
  const int nlocal = atom->nlocal;

  double local[3] = {0.0, 0.0, 0.0};    // max |x - xhold|^2, |v|^2, |a|^2
  for (int i = 0; i < nlocal; i++) {
    const double dx = x[3 * i] - xh[3 * i];
    const double dy = x[3 * i + 1] - xh[3 * i + 1];
    const double vsq = v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1];
    const double ax = d[NDERIV * i + AX];
    const double ay = d[NDERIV * i + AY];
    local[0] = MAX(local[0], dx * dx + dy * dy);
    local[1] = MAX(local[1], vsq);
    local[2] = MAX(local[2], ax * ax + ay * ay);
  }
  double global[3];
  MPI_Allreduce(local, global, 3, MPI_DOUBLE, MPI_MAX, world);
  nevaluated++;
  vmax_amax_box[0] = sqrt(global[1]);
  vmax_amax_box[1] = sqrt(global[2]);

  // LAMMPS's trigger: (skin - c1 - c2)/2 with the two largest corner
  // displacements since the build
  domain->box_corners();
  double c1 = 0.0, c2 = 0.0;
  for (int c = 0; c < 8; c++) {
    const double dx = domain->corners[c][0] - corners_hold[c][0];
    const double dy = domain->corners[c][1] - corners_hold[c][1];
    const double dz = domain->corners[c][2] - corners_hold[c][2];
    const double dc = sqrt(dx * dx + dy * dy + dz * dz);
    if (dc > c1) {
      c2 = c1;
      c1 = dc;
    } else if (dc > c2)
      c2 = dc;
  }
  vmax_amax_box[2] = 0.5 * (c1 + c2);
  return 0.5 * neighbor->skin - vmax_amax_box[2] - sqrt(global[0]);
}

void FixGearSphere::plan_neighbor_check()
{
  // a fix (shear/dilate at a flip, deform ...) forces a build in this step:
  // nothing to plan, post_neighbor() starts afresh
  for (const auto &ifix : modify->get_fix_list())
    if (ifix->force_reneighbor && ifix->next_reneighbor == update->ntimestep) return;

  double global[3];
  const double margin = measure_margin(global);
  const double cbox = global[2];
  const int ago = neighbor->ago;    // steps since the build, before this step
  const double dt = update->dt;
  if (margin <= 0.0) {
    if (skipping) neighbor->ndanger++;
    neighbor->delay = 0;
    armed = skipping = 0;
    return;
  }
  const double vmax = global[0];
  const double amax = global[1];
  // the box: its rate in the last step, or its mean rate since the build
  const double boxrate = MAX(boxstep, ago > 0 ? cbox / ago : 0.0) / dt;
  // largest tau with (vmax + 2 boxrate) tau + amax tau^2 / 2 <= safety margin:
  // the box corners use the margin at up to boxrate, and a fix that dilates
  // the cell affinely (shear/dilate, deform remap x) moves atoms by up to as
  // much again, which their velocities do not show
  const double budget = safety * margin;
  const double w = vmax + 2.0 * boxrate;
  double tau;
  if (amax > 0.0)
    tau = 2.0 * budget / (w + sqrt(w * w + 2.0 * amax * budget));
  else
    tau = w > 0.0 ? budget / w : 1.0e3 * dt;
  const double k = MIN(floor(tau / dt) - 1.0, (double) MAXSKIP);
  if (k >= 1.0) {
    const int skip = static_cast<int>(k);
    neighbor->delay = ago + 1 + skip;    // this check and the next skip - 1 are skipped
    skipping = 1;
  } else {
    neighbor->delay = 0;
    armed = skipping = 0;
  }
}

// 1/m and I = m r^2 / 2 of atom i or of all local atoms (1/m = 0 for mass 0:
// init() rejects atoms of radius 0 in the group)
void FixGearSphere::set_massprop(int i)
{
  // the fix may be defined with another atom style: init() rejects it
  if (!atom->rmass_flag || !atom->radius_flag) {
    massprop[i][0] = massprop[i][1] = 0.0;
    return;
  }
  const double m = atom->rmass[i];
  const double r = atom->radius[i];
  massprop[i][0] = m > 0.0 ? 1.0 / m : 0.0;
  massprop[i][1] = 0.5 * m * r * r;
}

void FixGearSphere::compute_massprop()
{
  const double *__restrict rmass = atom->rmass;
  const double *__restrict radius = atom->radius;
  double *__restrict mp = massprop[0];
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    const double m = rmass[i];
    const double r = radius[i];
    mp[2 * i] = m > 0.0 ? 1.0 / m : 0.0;
    mp[2 * i + 1] = 0.5 * m * r * r;
  }
}

// a = f/m, b = 0 and alpha = torque/I, beta = 0 from the current forces
void FixGearSphere::start_derivatives(int i)
{
  const double m = atom->rmass[i];
  const double r = atom->radius[i];
  double *d = deriv[i];
  d[AX] = atom->f[i][0] / m;
  d[AY] = atom->f[i][1] / m;
  d[BX] = d[BY] = 0.0;
  d[ALPHA] = atom->torque[i][2] / (0.5 * m * r * r);
  d[BETA] = 0.0;
}

/* ---------------------------------------------------------------------- */

void FixGearSphere::initial_integrate(int /*vflag*/)
{
  // atoms new to this rank since the last step (created, read, or moved in
  // unprimed) start from the complete setup forces
  if (unprimed) {
    const int *mask = atom->mask;
    const int nlocal = atom->nlocal;
    for (int i = 0; i < nlocal; i++)
      if ((mask[i] & groupbit) && !primed[i]) {
        start_derivatives(i);
        primed[i] = 1;
      }
    unprimed = 0;
  }

  // group all: no mask test in the loop
  if (groupbit == 1)
    predictor<true>();
  else
    predictor<false>();

  if (safety > 0.0) {
    // how far the box corners moved in the last step (its rate now)
    domain->box_corners();
    double step = 0.0;
    for (int c = 0; c < 8; c++) {
      const double dx = domain->corners[c][0] - corners_prev[c][0];
      const double dy = domain->corners[c][1] - corners_prev[c][1];
      const double dz = domain->corners[c][2] - corners_prev[c][2];
      step = MAX(step, sqrt(dx * dx + dy * dy + dz * dz));
    }
    memcpy(corners_prev, domain->corners, sizeof(corners_prev));
    boxstep = step;
    // the distance check of this step is due (ago is incremented before it);
    // the box rate is known from the second step of a run on
    if (armed && boxknown && neighbor->ago + 1 >= neighbor->delay) plan_neighbor_check();
    boxknown = 1;
    if (skipping && neighbor->ago + 1 < neighbor->delay) nskipped++;
  }
}

// the per-atom arrays are contiguous: flat, unaliased pointers let the
// compiler vectorise the loop
template <bool ALL> void FixGearSphere::predictor()
{
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  const double dt2 = 0.5 * dt * dt;
  const double dt3 = dt * dt * dt / 6.0;
  double *__restrict x = atom->x[0];
  double *__restrict v = atom->v[0];
  double *__restrict omega = atom->omega[0];
  double *__restrict d = deriv[0];

  for (int i = 0; i < nlocal; i++) {
    if (!ALL && !(mask[i] & groupbit)) continue;
    double *__restrict di = d + NDERIV * i;
    x[3 * i] += v[3 * i] * dt + di[AX] * dt2 + di[BX] * dt3;
    x[3 * i + 1] += v[3 * i + 1] * dt + di[AY] * dt2 + di[BY] * dt3;
    v[3 * i] += di[AX] * dt + di[BX] * dt2;
    v[3 * i + 1] += di[AY] * dt + di[BY] * dt2;
    di[AX] += di[BX] * dt;
    di[AY] += di[BY] * dt;
    omega[3 * i + 2] += di[ALPHA] * dt + di[BETA] * dt2;
    di[ALPHA] += di[BETA] * dt;
  }
}

/* ---------------------------------------------------------------------- */

void FixGearSphere::final_integrate()
{
  const bool all = (groupbit == 1);
  if (varmass) {
    if (all)
      corrector_step<true, false>();
    else
      corrector_step<false, false>();
  } else {
    if (all)
      corrector_step<true, true>();
    else
      corrector_step<false, true>();
  }
}

// PRECOMP: 1/m and I from massprop[][], else from the current masses and radii
template <bool ALL, bool PRECOMP> void FixGearSphere::corrector_step()
{
  const double *__restrict f = atom->f[0];
  const double *__restrict torque = atom->torque[0];
  double *__restrict x = atom->x[0];
  double *__restrict v = atom->v[0];
  double *__restrict omega = atom->omega[0];
  double *__restrict d = deriv[0];
  const double *__restrict mp = massprop[0];
  const double *__restrict rmass = atom->rmass;
  const double *__restrict radius = atom->radius;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  // e = f/m - a_p enters as c0 e dt^2/2, c1 e dt/2, c2 e, 3 c3 e/dt
  const double kx = corrector[0] * 0.5 * dt * dt;
  const double kv = corrector[1] * 0.5 * dt;
  const double ka = corrector[2];
  const double kb = 3.0 * corrector[3] / dt;

  for (int i = 0; i < nlocal; i++) {
    if (!ALL && !(mask[i] & groupbit)) continue;
    double *__restrict di = d + NDERIV * i;
    const double minv = PRECOMP ? mp[2 * i] : 1.0 / rmass[i];
    const double inertia = PRECOMP ? mp[2 * i + 1] : 0.5 * rmass[i] * radius[i] * radius[i];
    const double ex = f[3 * i] * minv - di[AX];
    const double ey = f[3 * i + 1] * minv - di[AY];
    const double ew = torque[3 * i + 2] / inertia - di[ALPHA];
    x[3 * i] += kx * ex;
    x[3 * i + 1] += kx * ey;
    v[3 * i] += kv * ex;
    v[3 * i + 1] += kv * ey;
    omega[3 * i + 2] += kv * ew;
    di[AX] += ka * ex;
    di[AY] += ka * ey;
    di[BX] += kb * ex;
    di[BY] += kb * ey;
    di[ALPHA] += ka * ew;
    di[BETA] += kb * ew;
  }
}

/* ----------------------------------------------------------------------
   the derivatives are kept unscaled, so a new timestep needs no rescaling
------------------------------------------------------------------------- */

void FixGearSphere::reset_dt() {}

/* ---------------------------------------------------------------------- */

double FixGearSphere::compute_vector(int n)
{
  return n == 0 ? (double) nskipped : (double) nevaluated;
}

/* ---------------------------------------------------------------------- */

void FixGearSphere::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[5] = {(double) NDERIV, corrector[0], corrector[1], corrector[2], corrector[3]};
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 5, fp);
  }
}

void FixGearSphere::restart(char *buf)
{
  auto list = (double *) buf;
  if (static_cast<int>(list[0]) != NDERIV)
    error->all(FLERR, "Fix gear/sphere: restart file holds {} derivatives per atom, expected {}",
               static_cast<int>(list[0]), (int) NDERIV);
  for (int k = 0; k < 4; k++)
    if (list[1 + k] != corrector[k] && comm->me == 0)
      error->warning(FLERR,
                     "Fix gear/sphere: corrector coefficient c{} = {} differs from the {} of "
                     "the restart file",
                     k, corrector[k], list[1 + k]);
}

/* ---------------------------------------------------------------------- */

void FixGearSphere::grow_arrays(int nmax)
{
  memory->grow(deriv, nmax, NDERIV, "gear/sphere:deriv");
  memory->grow(primed, nmax, "gear/sphere:primed");
  memory->grow(massprop, nmax, 2, "gear/sphere:massprop");
  array_atom = deriv;
}

void FixGearSphere::copy_arrays(int i, int j, int /*delflag*/)
{
  memcpy(deriv[j], deriv[i], NDERIV * sizeof(double));
  primed[j] = primed[i];
  massprop[j][0] = massprop[i][0];
  massprop[j][1] = massprop[i][1];
}

void FixGearSphere::set_arrays(int i)
{
  for (int k = 0; k < NDERIV; k++) deriv[i][k] = 0.0;
  primed[i] = 0;
  unprimed = 1;
  set_massprop(i);
}

int FixGearSphere::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < NDERIV; k++) buf[k] = deriv[i][k];
  buf[NDERIV] = primed[i];
  return NDERIV + 1;
}

int FixGearSphere::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < NDERIV; k++) deriv[nlocal][k] = buf[k];
  primed[nlocal] = static_cast<int>(buf[NDERIV]);
  if (!primed[nlocal]) unprimed = 1;
  set_massprop(nlocal);    // the atom style has unpacked its mass and radius
  return NDERIV + 1;
}

int FixGearSphere::pack_restart(int i, double *buf)
{
  buf[0] = NDERIV + 2;
  pack_exchange(i, &buf[1]);
  return NDERIV + 2;
}

void FixGearSphere::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  unpack_exchange(nlocal, &extra[nlocal][m]);
}

int FixGearSphere::size_restart(int /*i*/)
{
  return NDERIV + 2;
}

int FixGearSphere::maxsize_restart()
{
  return NDERIV + 2;
}

double FixGearSphere::memory_usage()
{
  return (double) atom->nmax * ((NDERIV + 2) * sizeof(double) + sizeof(int));
}

// per-atom derivatives for analysis and tests: "deriv" (N x 6) with
// columns ax ay bx by alpha beta
void *FixGearSphere::extract(const char *str, int &dim)
{
  if (strcmp(str, "deriv") == 0) {
    dim = 2;
    return (void *) deriv;
  }
  return nullptr;
}
