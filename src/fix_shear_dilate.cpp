/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Pressure-controlled plane shear, paper sections 3.1 and 4:
     dH/dt = (P0 - P) L / g_p,   V = gamma_dot H,   g_p = sqrt(m k_n) by default.
   biperiodic: triclinic cell periodic in x and y (Lees-Edwards, Fig. 1b).
     P0 = (Sxx + Syy)/2 of the contact stress of eq. (5.1) plus, by default,
     the kinetic stress of the velocity fluctuations about the mean shear
     flow, measured at the end of a step; the cell advances in the next
     step's post_integrate, right after the integrator's predictor: a global
     affine dilation in y, the tilt by V dt, V = gamma_dot H(t).  Atoms and
     ghost atoms crossing the y boundary carry the +-V shift of their x
     velocity (through the domain's deform flags, as fix deform ... remap v
     does); the cell flips by one length when the tilt passes half of it,
     migrating atoms through intermediate tilts so that any processor grid
     works.
   Why post_integrate: a run's setup wraps atoms and builds ghosts with the
     current cell; with the cell of the positions being integrated, that
     setup is an exact symmetry, so a split run continues the uninterrupted
     one.  Why the velocity kicks: an atom that has left the primary cell in
     y and is not wrapped yet is an image atom, whose x velocity differs from
     its primary copy by k V(t) (k = cells above); when V changes with H it
     gets k dV, so that wrapping it at any later step (at a neighbor list
     rebuild) gives the same trajectory.
   walls: rough walls of grains (Fig. 1a), bottom fixed, top moving
     rigidly at V in x and dH/dt in y; P0 is the normal force of the grains
     on the top wall per unit length; wall grains do not rotate.
------------------------------------------------------------------------- */

#include "fix_shear_dilate.h"

#include "atom.h"
#include "comm.h"
#include "bond.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "angle.h"
#include "dihedral.h"
#include "improper.h"
#include "kspace.h"
#include "pair.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixShearDilate::FixShearDilate(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), mode(BIPERIODIC), p_target(0.0), shear_rate(0.0), wall_speed(0.0),
    rate_given(0), gp(0.0), gp_given(0), kinetic(1), flipflag(1), pressure(nullptr), bottom_bit(0),
    top_bit(0), H(0.0), V(0.0), P0(0.0), Pkin(0.0), Hdot(0.0), strain(0.0), nflips(0),
    flip_pending(0)
{
  static const char usage[] =
      "fix ID group shear/dilate biperiodic|walls pressure P rate GDOT [velocity V] [gp G] "
      "[kinetic yes|no] [flip yes|no] [bottom GROUP top GROUP]";
  if (narg < 4) error->all(FLERR, "Illegal fix shear/dilate command; usage: {}", usage);
  const std::string which = arg[3];
  if (which == "biperiodic")
    mode = BIPERIODIC;
  else if (which == "walls")
    mode = WALLS;
  else
    error->all(FLERR, "Fix shear/dilate: unknown mode '{}'; accepted: biperiodic, walls", which);

  int pressure_given = 0, speed_given = 0;
  for (int iarg = 4; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg)
      error->all(FLERR, "Fix shear/dilate: keyword '{}' needs a value; usage: {}", key, usage);
    const char *val = arg[iarg + 1];
    if (key == "pressure") {
      p_target = utils::numeric(FLERR, val, false, lmp);
      if (!(p_target > 0.0))
        error->all(FLERR, "Fix shear/dilate: pressure must be > 0, got {}", p_target);
      pressure_given = 1;
    } else if (key == "rate") {
      shear_rate = utils::numeric(FLERR, val, false, lmp);
      if (!(shear_rate >= 0.0))
        error->all(FLERR, "Fix shear/dilate: rate (shear rate) must be >= 0, got {}", shear_rate);
      rate_given = 1;
    } else if (key == "velocity") {
      wall_speed = utils::numeric(FLERR, val, false, lmp);
      speed_given = 1;
    } else if (key == "gp") {
      gp = utils::numeric(FLERR, val, false, lmp);
      if (!(gp > 0.0)) error->all(FLERR, "Fix shear/dilate: gp must be > 0, got {}", gp);
      gp_given = 1;
    } else if (key == "kinetic") {
      kinetic = utils::logical(FLERR, val, false, lmp);
    } else if (key == "flip") {
      flipflag = utils::logical(FLERR, val, false, lmp);
    } else if (key == "bottom") {
      bottom_name = val;
    } else if (key == "top") {
      top_name = val;
    } else
      error->all(FLERR, "Fix shear/dilate: unknown keyword '{}'; usage: {}", key, usage);
  }
  if (!pressure_given) error->all(FLERR, "Fix shear/dilate: keyword 'pressure' is required");
  if (rate_given == speed_given)
    error->all(FLERR,
               "Fix shear/dilate: give exactly one of 'rate' (shear rate, V = rate*H) "
               "and 'velocity' (constant wall speed, walls mode only)");
  if (speed_given && mode == BIPERIODIC)
    error->all(FLERR,
               "Fix shear/dilate: 'velocity' is for walls mode; biperiodic cells take "
               "'rate'");
  if (mode == WALLS) {
    if (bottom_name.empty() || top_name.empty())
      error->all(FLERR,
                 "Fix shear/dilate walls: keywords 'bottom GROUP' and 'top GROUP' are "
                 "required (the wall grains)");
    const int ibottom = group->find(bottom_name);
    const int itop = group->find(top_name);
    if (ibottom < 0)
      error->all(FLERR, "Fix shear/dilate walls: bottom group '{}' does not exist", bottom_name);
    if (itop < 0)
      error->all(FLERR, "Fix shear/dilate walls: top group '{}' does not exist", top_name);
    bottom_bit = group->bitmask[ibottom];
    top_bit = group->bitmask[itop];
  } else if (!bottom_name.empty() || !top_name.empty()) {
    error->all(FLERR, "Fix shear/dilate: 'bottom' and 'top' wall groups are for walls mode");
  }

  vector_flag = 1;
  size_vector = NOUT;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;

  if (mode == BIPERIODIC) {
    box_change = BOX_CHANGE_Y | BOX_CHANGE_XY;
    no_change_box = 1;
    force_reneighbor = 1;
    next_reneighbor = -1;
  }
  // walls mode moves the wall grains itself; overlaps with integrators are
  // checked in init(), so time_integrate stays 0 (no double-integration warning)

  // contact stress of eq. (5.1): the pair virial, no kinetic part
  id_press = std::string(id) + "_press";
  pressure = modify->add_compute(id_press + " all pressure NULL virial");
}

/* ---------------------------------------------------------------------- */

FixShearDilate::~FixShearDilate()
{
  if (copymode) return;
  if (modify->get_compute_by_id(id_press)) modify->delete_compute(id_press);
}

/* ---------------------------------------------------------------------- */

int FixShearDilate::setmask()
{
  int mask = 0;
  if (mode == WALLS) mask |= INITIAL_INTEGRATE;
  if (mode == BIPERIODIC) mask |= POST_INTEGRATE | PRE_EXCHANGE;
  mask |= END_OF_STEP;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixShearDilate::init()
{
  if (domain->dimension != 2)
    error->all(FLERR, "Fix shear/dilate is a 2D shear cell: use 'dimension 2'");
  if (!domain->xperiodic)
    error->all(FLERR, "Fix shear/dilate needs a box periodic in x (the flow direction)");

  for (const auto &fix : modify->get_fix_list())
    if (fix != this && utils::strmatch(fix->style, "^shear/dilate"))
      error->all(FLERR, "Fix shear/dilate: only one may be defined (fix {} is another)", fix->id);
  for (const auto &fix : modify->get_fix_list())
    if (fix != this && fix->box_change)
      error->all(FLERR,
                 "Fix shear/dilate controls the cell: fix {} ({}) changes the box too; "
                 "remove one of them",
                 fix->id, fix->style);

  if (mode == BIPERIODIC) {
    if (!domain->triclinic)
      error->all(FLERR,
                 "Fix shear/dilate biperiodic needs a triclinic box (region prism with "
                 "an xy tilt, or change_box all triclinic)");
    if (!domain->yperiodic)
      error->all(FLERR,
                 "Fix shear/dilate biperiodic needs a box periodic in y (Lees-Edwards); "
                 "use mode walls between rough walls");
    // a flip migrates atoms by up to a cell length in x, through
    // neighbour-to-neighbour exchanges of a brick decomposition
    if (flipflag && comm->style == Comm::TILED)
      error->all(FLERR,
                 "Fix shear/dilate biperiodic with flips needs 'comm_style brick' (the flip "
                 "migrates atoms along the processor grid); comm_style tiled is not supported");
  } else {
    if (domain->yperiodic)
      error->all(FLERR,
                 "Fix shear/dilate walls needs a non-periodic y boundary (e.g. "
                 "'boundary p s p'); a periodic y cell is mode biperiodic");
    const bigint nbottom = group->count(group->find(bottom_name));
    const bigint ntop = group->count(group->find(top_name));
    if (nbottom == 0 || ntop == 0)
      error->all(FLERR, "Fix shear/dilate walls: wall group '{}' has no atoms",
                 nbottom == 0 ? bottom_name : top_name);
    int shared = 0, shared_all = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & bottom_bit) && (atom->mask[i] & top_bit)) shared = 1;
    MPI_Allreduce(&shared, &shared_all, 1, MPI_INT, MPI_MAX, world);
    if (shared_all)
      error->all(FLERR,
                 "Fix shear/dilate walls: groups '{}' (bottom) and '{}' (top) share atoms; "
                 "each wall grain belongs to one wall",
                 bottom_name, top_name);
    // wall grains are moved by this fix only
    const int *mask = atom->mask;
    for (const auto &fix : modify->get_fix_list()) {
      if (fix == this || !fix->time_integrate) continue;
      int overlap = 0, overlap_all = 0;
      for (int i = 0; i < atom->nlocal; i++)
        if ((mask[i] & fix->groupbit) && (mask[i] & (bottom_bit | top_bit))) overlap = 1;
      MPI_Allreduce(&overlap, &overlap_all, 1, MPI_INT, MPI_MAX, world);
      if (overlap_all)
        error->all(FLERR,
                   "Fix {} ({}) integrates wall grains of fix shear/dilate: give it a group "
                   "without the walls",
                   fix->id, fix->style);
    }
  }

  // g_p = sqrt(m k_n) with the mean grain mass: g_p/sqrt(m k_n) = 1 (section 4)
  if (!gp_given) {
    int dim = 0;
    auto kn = force->pair ? (double **) force->pair->extract("kn", dim) : nullptr;
    if (!kn || dim != 2)
      error->all(FLERR,
                 "Fix shear/dilate: give 'gp' (the default sqrt(m kn) needs pair style "
                 "cohesive)");
    double msum = 0.0, nsum = 0.0;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) {
        msum += atom->rmass ? atom->rmass[i] : atom->mass[atom->type[i]];
        nsum += 1.0;
      }
    double local[2] = {msum, nsum}, global[2];
    MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_SUM, world);
    if (global[1] == 0.0) error->all(FLERR, "Fix shear/dilate: its group has no atoms");
    gp = sqrt(global[0] / global[1] * kn[1][1]);
  }

  pressure = modify->get_compute_by_id(id_press);
  if (!pressure) error->all(FLERR, "Fix shear/dilate: its pressure compute was deleted");

  H = current_height();
  V = rate_given ? shear_rate * H : wall_speed;
  if (mode == BIPERIODIC) {
    // ghost atoms across the y boundary move at +-V: the domain adds h_rate
    // to their velocities, as for fix deform with remap v
    domain->deform_flag = 1;
    domain->deform_vremap = 1;
    domain->deform_groupbit = groupbit;
    for (int k = 0; k < 6; k++) domain->h_rate[k] = 0.0;
    for (int k = 0; k < 3; k++) domain->h_ratelo[k] = 0.0;
    domain->h_rate[5] = V;
    // the atom style copies these flags in Atom::init(), which LAMMPS runs
    // before the fixes are initialized: run it again so that ghost atoms
    // get the velocity shift (Atom::init only re-reads settings here)
    atom->init();
  }
}

/* ---------------------------------------------------------------------- */

void FixShearDilate::setup(int /*vflag*/)
{
  if (mode == BIPERIODIC) pressure->addstep(update->ntimestep + 1);
}

/* ----------------------------------------------------------------------
   cell height: the box length in y, or the distance between the mean
   lines of the wall grains
------------------------------------------------------------------------- */

double FixShearDilate::current_height()
{
  if (mode == BIPERIODIC) return domain->yprd;
  double local[4] = {0.0, 0.0, 0.0, 0.0}, global[4];
  const int *mask = atom->mask;
  double **x = atom->x;
  for (int i = 0; i < atom->nlocal; i++) {
    if (mask[i] & top_bit) {
      local[0] += x[i][1];
      local[1] += 1.0;
    } else if (mask[i] & bottom_bit) {
      local[2] += x[i][1];
      local[3] += 1.0;
    }
  }
  MPI_Allreduce(local, global, 4, MPI_DOUBLE, MPI_SUM, world);
  return global[0] / global[1] - global[2] / global[3];
}

/* ----------------------------------------------------------------------
   walls: move the wall grains rigidly before the forces are evaluated
------------------------------------------------------------------------- */

void FixShearDilate::initial_integrate(int /*vflag*/)
{
  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  const int *mask = atom->mask;
  const double dt = update->dt;
  for (int i = 0; i < atom->nlocal; i++) {
    if (mask[i] & top_bit) {
      x[i][0] += V * dt;
      x[i][1] += Hdot * dt;
      v[i][0] = V;
      v[i][1] = Hdot;
    } else if (mask[i] & bottom_bit) {
      v[i][0] = v[i][1] = 0.0;
    } else
      continue;
    v[i][2] = 0.0;
    if (omega) omega[i][0] = omega[i][1] = omega[i][2] = 0.0;
  }
}

/* ---------------------------------------------------------------------- */

void FixShearDilate::end_of_step()
{
  if (mode == BIPERIODIC)
    measure_biperiodic();
  else
    measure_walls();
}

/* ----------------------------------------------------------------------
   P0 of the step's forces and velocities, and dH/dt = (P0 - P) L / g_p.
   One reduction: the global virial of the contact stress (the terms of
   compute pressure NULL virial, summed in its order) and the mass, momentum
   and kinetic-stress sums of the fluctuations about the mean flow
   u = (gamma_dot (y - y_mid) + c_x, c_y)
------------------------------------------------------------------------- */

void FixShearDilate::measure_biperiodic()
{
  if (update->vflag_global != update->ntimestep)
    error->all(FLERR,
               "Fix shear/dilate: the virial was not computed at step {} (another fix or run "
               "style changed the force evaluation?)",
               update->ntimestep);

  enum { VXX, VYY, MASS, PX, PY, KXX, KYY, NSUM };
  double local[NSUM] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, global[NSUM];
  auto add_virial = [&](const double *w) {
    local[VXX] += w[0];
    local[VYY] += w[1];
  };
  if (force->pair) add_virial(force->pair->virial);
  if (atom->molecular != Atom::ATOMIC) {
    if (force->bond) add_virial(force->bond->virial);
    if (force->angle) add_virial(force->angle->virial);
    if (force->dihedral) add_virial(force->dihedral->virial);
    if (force->improper) add_virial(force->improper->virial);
  }
  for (const auto &fix : modify->get_fix_list())
    if (fix->virial_global_flag && fix->thermo_virial) add_virial(fix->virial);
  if (force->kspace) add_virial(force->kspace->virial);

  if (kinetic) {
    const int *mask = atom->mask;
    const double *const x = atom->x[0];
    const double *const v = atom->v[0];
    const double *const rmass = atom->rmass;
    const double *const mass = atom->mass;
    const int *const type = atom->type;
    const int nlocal = atom->nlocal;
    const bool all = (groupbit == 1);
    const double ymid = domain->boxlo[1] + 0.5 * domain->yprd;
    double msum = 0.0, px = 0.0, py = 0.0, kxx = 0.0, kyy = 0.0;
    for (int i = 0; i < nlocal; i++) {
      if (!all && !(mask[i] & groupbit)) continue;
      const double m = rmass ? rmass[i] : mass[type[i]];
      const double ux = v[3 * i] - shear_rate * (x[3 * i + 1] - ymid);
      const double uy = v[3 * i + 1];
      msum += m;
      px += m * ux;
      py += m * uy;
      kxx += m * ux * ux;
      kyy += m * uy * uy;
    }
    local[MASS] = msum;
    local[PX] = px;
    local[PY] = py;
    local[KXX] = kxx;
    local[KYY] = kyy;
  }
  MPI_Allreduce(local, global, NSUM, MPI_DOUBLE, MPI_SUM, world);

  const double area = domain->xprd * domain->yprd;
  const double contact = 0.5 * (global[VXX] + global[VYY]) * force->nktv2p / area;
  Pkin = 0.0;
  if (kinetic && global[MASS] > 0.0) {
    const double kin = global[KXX] + global[KYY] -
        (global[PX] * global[PX] + global[PY] * global[PY]) / global[MASS];
    Pkin = 0.5 * kin / area;
  }
  P0 = contact + Pkin;
  // dH/dt = (P0 - P) L / g_p (section 4), applied in the next step
  Hdot = (P0 - p_target) * domain->xprd / gp;
  pressure->addstep(update->ntimestep + 1);
}

/* ----------------------------------------------------------------------
   the cell at the time of the predicted positions: H += dH/dt dt as a
   global affine dilation in y, tilt += V dt, then V = gamma_dot H
------------------------------------------------------------------------- */

void FixShearDilate::post_integrate()
{
  advance_biperiodic();
}

void FixShearDilate::advance_biperiodic()
{
  const double dt = update->dt;
  const double Hold = domain->yprd;
  const double Hnew = Hold + Hdot * dt;
  if (!(Hnew > 0.0))
    error->one(FLERR,
               "Fix shear/dilate: the cell height became {} (P0 = {}): lower the "
               "timestep or raise gp",
               Hnew, P0);
  const double ylo = domain->boxlo[1];
  const double scale = Hnew / Hold;
  const double Vold = shear_rate * Hold;
  const double Vnew = shear_rate * Hnew;
  const double dV = Vnew - Vold;
  const double inv_H = 1.0 / Hold;
  double *const x = atom->x[0];
  double *const v = atom->v[0];
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const bool all = (groupbit == 1);
  for (int i = 0; i < nlocal; i++) {
    if (!all && !(mask[i] & groupbit)) continue;
    const double rel = x[3 * i + 1] - ylo;
    x[3 * i + 1] = ylo + rel * scale;
    // an atom k cells above the primary cell (not wrapped yet) moves with
    // the image velocity k V(t): it follows the change of V
    const double frac = rel * inv_H;
    if (frac < 0.0 || frac >= 1.0) v[3 * i] += floor(frac) * dV;
  }
  domain->boxhi[1] = ylo + Hnew;
  // the image cells move at V = gamma_dot H(t): the tilt advances by the V
  // that the images had over the step
  domain->xy += Vold * dt;
  H = Hnew;
  V = Vnew;
  domain->h_rate[5] = V;
  strain += shear_rate * dt;

  if (flipflag) {
    const double half = 0.5 * domain->xprd;
    if (domain->xy > half)
      flip_pending = -1;
    else if (domain->xy < -half)
      flip_pending = 1;
    // reneighbor in this step: the flip is carried out in pre_exchange
    if (flip_pending) next_reneighbor = update->ntimestep;
  }
  domain->set_global_box();
  domain->set_local_box();
}

/* ----------------------------------------------------------------------
   walls: P0 = normal force of the grains on the top wall per unit length,
   the height from the mean lines of the wall grains (one reduction)
------------------------------------------------------------------------- */

void FixShearDilate::measure_walls()
{
  enum { FY, YTOP, NTOP, YBOT, NBOT, NSUM };
  double local[NSUM] = {0.0, 0.0, 0.0, 0.0, 0.0}, global[NSUM];
  const int *mask = atom->mask;
  double **f = atom->f;
  double **x = atom->x;
  for (int i = 0; i < atom->nlocal; i++) {
    if (mask[i] & top_bit) {
      local[FY] += f[i][1];
      local[YTOP] += x[i][1];
      local[NTOP] += 1.0;
    } else if (mask[i] & bottom_bit) {
      local[YBOT] += x[i][1];
      local[NBOT] += 1.0;
    }
  }
  MPI_Allreduce(local, global, NSUM, MPI_DOUBLE, MPI_SUM, world);
  P0 = global[FY] / domain->xprd;
  Hdot = (P0 - p_target) * domain->xprd / gp;
  H = global[YTOP] / global[NTOP] - global[YBOT] / global[NBOT];
  V = rate_given ? shear_rate * H : wall_speed;
  strain += V * update->dt / H;
}

/* ----------------------------------------------------------------------
   flip the cell by one length in x.  The tilt changes by a cell length, so
   an atom's fractional x coordinate changes by up to a whole cell: it may
   belong to any rank of its row of the processor grid.  Comm::exchange only
   hands atoms to the neighbouring ranks, so the tilt goes there in stages,
   each moving no atom by more than the narrowest sub-domain, each followed
   by an exchange; the last stage is left to the exchange of the reneighbor
   that follows.  Atoms are first wrapped in y with the old tilt (the remaps
   at intermediate tilts then never cross y, where their x shift would be
   that of the intermediate tilt).
------------------------------------------------------------------------- */

int FixShearDilate::flip_stages() const
{
  const int px = comm->procgrid[0];
  if (px <= 2) return 1;
  double narrowest = 1.0 / px;
  if (comm->layout == Comm::LAYOUT_NONUNIFORM && comm->xsplit)
    for (int k = 0; k < px; k++) narrowest = MIN(narrowest, comm->xsplit[k + 1] - comm->xsplit[k]);
  // |change of fractional x| < 1/stages <= narrowest
  return static_cast<int>(ceil(1.0 / narrowest - 1.0e-12));
}

void FixShearDilate::pre_exchange()
{
  if (!flip_pending) return;
  double **x = atom->x;
  double **v = atom->v;
  const int *mask = atom->mask;
  imageint *image = atom->image;

  // into the old cell: an atom wrapped across y takes the velocity of its
  // new image cell, as Domain::pbc() gives it: v_x -= V per crossing of the
  // top boundary (LAMMPS's fix deform flips leave this out)
  auto remap_all = [&]() {
    for (int i = 0; i < atom->nlocal; i++) {
      const imageint ybefore = (image[i] >> IMGBITS) & IMGMASK;
      domain->remap(x[i], image[i]);
      const imageint yafter = (image[i] >> IMGBITS) & IMGMASK;
      if (yafter != ybefore && (mask[i] & groupbit)) {
        const int crossings = (int) ((yafter - ybefore + IMGMAX) & IMGMASK) - IMGMAX;
        v[i][0] -= crossings * domain->h_rate[5];
      }
    }
  };
  remap_all();

  // image flags of the flipped cell, before any remap with a new tilt
  domain->image_flip(flip_pending, 0, 0);
  const double xy_old = domain->xy;
  const double jump = flip_pending * domain->xprd;
  const int stages = flip_stages();
  for (int s = 1; s <= stages; s++) {
    domain->xy = (s == stages) ? xy_old + jump : xy_old + jump * s / stages;
    domain->set_global_box();
    domain->set_local_box();
    for (int i = 0; i < atom->nlocal; i++) domain->remap(x[i], image[i]);
    if (s < stages) {
      domain->x2lamda(atom->nlocal);
      comm->exchange();
      domain->lamda2x(atom->nlocal);
      // x, v, image may have been reallocated by arriving atoms
      x = atom->x;
      v = atom->v;
      mask = atom->mask;
      image = atom->image;
    }
  }
  // other fixes' pre_exchange may look atoms up by ID
  if (stages > 1 && atom->map_style != Atom::MAP_NONE) atom->map_set();
  flip_pending = 0;
  nflips++;
}

/* ---------------------------------------------------------------------- */

double FixShearDilate::compute_vector(int n)
{
  switch (n) {
    case OUT_H:
      return H;
    case OUT_V:
      return V;
    case OUT_P0:
      return P0;
    case OUT_STRAIN:
      return strain;
    case OUT_FLIPS:
      return (double) nflips;
    case OUT_HDOT:
      return Hdot;
    case OUT_PKIN:
      return Pkin;
    default:
      return 0.0;
  }
}

/* ---------------------------------------------------------------------- */

void FixShearDilate::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    // a flip decided at the last step is carried out at the next one
    double list[6] = {strain, (double) nflips, Hdot, P0, Pkin, (double) flip_pending};
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 6, fp);
  }
}

void FixShearDilate::restart(char *buf)
{
  auto list = (double *) buf;
  strain = list[0];
  nflips = (bigint) list[1];
  Hdot = list[2];
  P0 = list[3];
  Pkin = list[4];
  flip_pending = static_cast<int>(list[5]);
  if (flip_pending) next_reneighbor = update->ntimestep + 1;
}
