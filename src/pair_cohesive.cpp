/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Equations refer to Rognon, Roux, Naaim & Chevoir, "Dense flows of
   cohesive granular materials", section 3.2.
------------------------------------------------------------------------- */

#include "pair_cohesive.h"

#include "cohesive_version.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_cohesive_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;

static constexpr double PI = 3.14159265358979323846;
static const char HISTORY_FIX_ID[] = "COHESIVE_HISTORY";
// holds the history fix's place in the fix list from the pair_style command on
static const char HISTORY_PLACEHOLDER_ID[] = "COHESIVE_HISTORY_PLACEHOLDER";

/* ---------------------------------------------------------------------- */

PairCohesive::PairCohesive(LAMMPS *lmp) :
    Pair(lmp), kn(nullptr), kt(nullptr), restitution(nullptr), mu(nullptr), nc(nullptr),
    damp_coeff(nullptr), sqrt4knnc(nullptr), cohesion(nullptr), coeffs(nullptr), maxrad(nullptr),
    substep(1),
    reported(0), fix_history(nullptr)
{
  single_enable = 1;
  restartinfo = 1;
  no_virial_fdotr_compute = 1;
  single_extra = 6;
  svector = new double[single_extra];
  nextra = NDISSIPATION;
  pvector = new double[nextra];
  for (int k = 0; k < nextra; k++) pvector[k] = 0.0;
  force_box[0] = force_box[1] = force_box[2] = 0.0;

  // The history must be folded onto the atoms (pre_exchange) before any fix
  // that migrates or reorders atoms in its own pre_exchange (fix deform flip,
  // fix balance, deposit, ...).  Fixes act in the order of the fix list, so
  // the history fix takes its place now, when the pair style is defined and
  // before the deck's fixes; it becomes the real fix in init_style(), after a
  // read_restart has stored the fixes' restart data (the pair style is
  // created before that).  Fixes defined before the pair style are handled
  // by the history fix itself (FixCohesiveHistory::init).
  if (!modify->get_fix_by_id(HISTORY_FIX_ID) && !modify->get_fix_by_id(HISTORY_PLACEHOLDER_ID))
    modify->add_fix(fmt::format("{} all DUMMY", HISTORY_PLACEHOLDER_ID), 1);
}

/* ---------------------------------------------------------------------- */

PairCohesive::~PairCohesive()
{
  if (copymode) return;
  delete[] svector;
  delete[] pvector;
  if (fix_history && modify->get_fix_by_id(HISTORY_FIX_ID)) modify->delete_fix(HISTORY_FIX_ID);
  if (modify->get_fix_by_id(HISTORY_PLACEHOLDER_ID)) modify->delete_fix(HISTORY_PLACEHOLDER_ID);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(kn);
    memory->destroy(kt);
    memory->destroy(restitution);
    memory->destroy(mu);
    memory->destroy(nc);
    memory->destroy(damp_coeff);
    memory->destroy(sqrt4knnc);
    memory->destroy(cohesion);
    delete[] coeffs;
    delete[] maxrad;
  }
}

/* ---------------------------------------------------------------------- */

void PairCohesive::allocate()
{
  allocated = 1;
  const int np1 = atom->ntypes + 1;
  memory->create(setflag, np1, np1, "pair:setflag");
  for (int i = 1; i < np1; i++)
    for (int j = i; j < np1; j++) setflag[i][j] = 0;
  memory->create(cutsq, np1, np1, "pair:cutsq");
  memory->create(kn, np1, np1, "pair:kn");
  memory->create(kt, np1, np1, "pair:kt");
  memory->create(restitution, np1, np1, "pair:restitution");
  memory->create(mu, np1, np1, "pair:mu");
  memory->create(nc, np1, np1, "pair:nc");
  memory->create(damp_coeff, np1, np1, "pair:damp_coeff");
  memory->create(sqrt4knnc, np1, np1, "pair:sqrt4knnc");
  memory->create(cohesion, np1, np1, "pair:cohesion");
  coeffs = new Coeffs[np1 * np1];
  for (int k = 0; k < np1 * np1; k++) coeffs[k] = Coeffs{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0};
  maxrad = new double[np1];
  for (int i = 0; i < np1; i++) maxrad[i] = 0.0;
}

/* ----------------------------------------------------------------------
   cohesive part of the normal force, N_a(h) <= 0
------------------------------------------------------------------------- */

inline double PairCohesive::normal_cohesion(int itype, int jtype, double h) const
{
  switch (cohesion[itype][jtype]) {
    case COHESION_SQRT:    // eq. (3.1); written so that N_c = 0 gives +0, not -0
      return 0.0 - sqrt4knnc[itype][jtype] * sqrt(h);
    case COHESION_DMT:
      return 0.0 - nc[itype][jtype];
    default:
      return 0.0;
  }
}

/* ---------------------------------------------------------------------- */

void PairCohesive::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  force_box[0] = domain->xprd;
  force_box[1] = domain->yprd;
  force_box[2] = domain->triclinic ? domain->xy : 0.0;

  // a run continued without setup (run ... pre no) has not unfolded the
  // partner lists since the last post_run: they must be folded again there
  if (update->setupflag == 0) fix_history->slots_changed();

  // the common step needs at most the global virial (pressure control): it
  // is summed in the loop; energy and per-atom tallies go through Pair's
  // tally functions
  const bool tally = eflag || vflag_atom || cvflag_atom;
  if (force->newton_pair) {
    if (tally)
      eval<1, 1>();
    else
      eval<1, 0>();
  } else {
    if (tally)
      eval<0, 1>();
    else
      eval<0, 0>();
  }
}

/* ----------------------------------------------------------------------
   the contact loop.  NEWTON: newton_pair on; TALLY: energy or per-atom
   virial wanted (ev_tally, v_tally_tensor), else the global virial only
------------------------------------------------------------------------- */

template <int NEWTON, int TALLY> void PairCohesive::eval()
{
  // atom arrays are contiguous: flat pointers let the compiler keep them in registers
  const double *const x = atom->x[0];
  const double *const v = atom->v[0];
  double *const f = atom->f[0];
  const double *const omega = atom->omega[0];
  double *const torque = atom->torque[0];
  const double *const radius = atom->radius;
  const double *const rmass = atom->rmass;
  const int *const type = atom->type;
  const int nlocal = atom->nlocal;
  const int ntp = atom->ntypes + 1;
  const int eflag = eflag_either;
  const bool virial_sum = (vflag_global != 0);
  const double dt = update->dt;
  const double now = (double) update->ntimestep;
  // the setup force evaluation repeats the last one: history must not advance
  const bool advance = (update->setupflag == 0);

  const int inum = list->inum;
  const int *const ilist = list->ilist;
  const int *const numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  // dissipated energy of this step; a pair with a ghost atom is computed on
  // both ranks with newton off, each takes half
  double diss_viscous = 0.0, diss_friction = 0.0, diss_release = 0.0;
  double vxx = 0.0, vyy = 0.0, vxy = 0.0;

  // sub-step contact time: a pair that is apart now touches during
  // [t - dt/2, t + dt/2] (phi > 0 below) only if its gap r - (R_i + R_j) is
  // below |vn| dt/2.  REACH_PAIR tests each pair against that bound without a
  // square root (see the loop); REACH_GLOBAL, the bound of earlier versions,
  // against (fastest speed) * dt >= |vn| dt/2 for every pair; REACH_ALL admits
  // every neighbour entry.  All three give the same forces to the bit
  double reach = 0.0;
  if (substep && reach_mode == REACH_GLOBAL) {
    // four independent maxima: one chain of maxsd would cost its latency per atom
    double m[4] = {0.0, 0.0, 0.0, 0.0};
    const int nall = nlocal + atom->nghost;
    int k = 0;
    for (; k + 3 < nall; k += 4)
      for (int l = 0; l < 4; l++) {
        const double *vk = v + 3 * (k + l);
        const double s2 = vk[0] * vk[0] + vk[1] * vk[1];
        m[l] = (s2 > m[l]) ? s2 : m[l];
      }
    for (; k < nall; k++) m[0] = MAX(m[0], v[3 * k] * v[3 * k] + v[3 * k + 1] * v[3 * k + 1]);
    reach = sqrt(MAX(MAX(m[0], m[1]), MAX(m[2], m[3]))) * dt;
  }
  const double halfdt = 0.5 * dt;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xi = x[3 * i], yi = x[3 * i + 1];
    const double vxi = v[3 * i], vyi = v[3 * i + 1];
    const double radi = radius[i];
    const double wri = radi * omega[3 * i + 2];
    const double mi = rmass[i];
    const int itype = type[i];
    const Coeffs *const crow = coeffs + itype * ntp;
    const int *const jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double *hist = fix_history->slots(i);
    double fxi = 0.0, fyi = 0.0, ti = 0.0;

    for (int jj = 0; jj < jnum; jj++, hist += NHISTORY) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xi - x[3 * j];
      const double dely = yi - x[3 * j + 1];
      const double rsq = delx * delx + dely * dely;
      const double radj = radius[j];
      const double radsum = radi + radj;
      const bool touching = rsq < radsum * radsum;
      const Coeffs &c = crow[type[j]];
      const double share = (NEWTON || j < nlocal) ? 1.0 : 0.5;

      if (!touching) {
        // the contact opens: delta_e vanishes (section 3.2), with the energy of the
        // spring.  Not in a setup evaluation: with a predictor-corrector the setup
        // sees the corrected state, the history belongs to the predicted one
        if (advance && hist[HIST_BIRTH] >= 0.0) {
          diss_release += share * 0.5 * c.kt * hist[HIST_DELTA] * hist[HIST_DELTA];
          hist[HIST_DELTA] = 0.0;
          hist[HIST_BIRTH] = -1.0;
          hist[HIST_SLIDING] = 0.0;
        }
        if (!substep) continue;
        if (reach_mode == REACH_PAIR) {
          // phi > 0 needs r - R < |vn| dt/2 = |dot| dt/(2 r), R = R_i + R_j,
          // dot = del.(v_i - v_j) = -r vn; r > R makes that imply
          // R r < R^2 + |dot| dt/2, squared: rsq R^2 < (R^2 + |dot| dt/2)^2.
          // The factor 1 + 1e-12 keeps the pairs at the bound whose phi is a
          // rounding error above 0
          const double dot = delx * (vxi - v[3 * j]) + dely * (vyi - v[3 * j + 1]);
          const double rs2 = radsum * radsum;
          const double lim = rs2 + halfdt * fabs(dot);
          if (rsq * rs2 >= (1.0 + 1.0e-12) * lim * lim) continue;
        } else if (reach_mode == REACH_GLOBAL && rsq >= (radsum + reach) * (radsum + reach))
          continue;
      }

      if (rsq == 0.0)
        error->one(FLERR, "Pair style cohesive: atoms {} and {} are at the same position",
                   atom->tag[i], atom->tag[j]);
      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double h = radsum - r;

      // n_ij points from i to j, (n_ij, t_ij) positively oriented
      const double nx = -delx * rinv, ny = -dely * rinv;
      const double tx = -ny, ty = nx;

      // relative velocity at the contact: V_ij = v_i - v_j + (r_i w_i + r_j w_j) t_ij
      const double dvx = vxi - v[3 * j];
      const double dvy = vyi - v[3 * j + 1];
      const double vn = nx * dvx + ny * dvy;    // dh/dt

      // fraction phi of the step [t - dt/2, t + dt/2] in contact, from
      // h(t + s) = h + vn s: 1 except in the steps where a contact begins or
      // ends.  Weighting the force of those steps by phi removes the O(dt)
      // error that the jump of the viscous force at h = 0 causes.  A contact
      // deeper than |vn| dt/2 stays closed over the whole step (phi = 1)
      double phi = touching ? 1.0 : 0.0;
      if (substep && vn != 0.0 && !(touching && h >= fabs(vn) * halfdt))
        phi = MIN(1.0, MAX(0.0, 0.5 + h / (fabs(vn) * dt)));
      if (phi <= 0.0) continue;

      // viscous force N_v = zeta_ij dh/dt, zeta_ij = damp sqrt(m_ij k_n) (section 3.2).
      // (Caching zeta_ij per contact saved no time at n = 800 and adds a
      // quarter to the history's memory traffic at large n)
      const double mj = rmass[j];
      const double mij = mi * mj / (mi + mj);
      const double Nv = c.damp * sqrt(mij * c.kn) * vn;

      // elastic and cohesive parts: at h in a full step; in a step where the
      // contact begins or ends, their mean over the time in contact, during
      // which h grows linearly from 0 to h_end = |vn| phi dt
      double Ne, Na = 0.0, hend = 0.0;
      if (phi < 1.0) {
        hend = fabs(vn) * phi * dt;
        Ne = 0.5 * c.kn * hend;
        if (c.force_law == COHESION_SQRT)
          Na = 0.0 - (2.0 / 3.0) * c.sqrt4knnc * sqrt(hend);
        else if (c.force_law == COHESION_DMT)
          Na = 0.0 - c.nc;
      } else {
        Ne = c.kn * h;
        if (c.force_law == COHESION_SQRT)    // eq. (3.1)
          Na = 0.0 - c.sqrt4knnc * sqrt(h);
        else if (c.force_law == COHESION_DMT)
          Na = 0.0 - c.nc;
      }

      double N, T = 0.0, delta = 0.0;
      if (!touching) {
        // apart at mid-step but in contact over the fraction phi of the step
        N = phi * (Ne + Nv + Na);
        if (advance) diss_viscous += share * phi * Nv * vn * dt;
      } else {
        const double vt = tx * dvx + ty * dvy + wri + radj * omega[3 * j + 2];

        // tangential spring, Coulomb bound by the elastic part only, eqs. (3.2)-(3.3);
        // a contact seen first in a setup evaluation is born then, with delta = 0
        // (the next step would give it the same delta)
        if (hist[HIST_BIRTH] < 0.0) {
          hist[HIST_BIRTH] = now;
          hist[HIST_DELTA] = 0.0;
        }
        delta = hist[HIST_DELTA];
        if (advance) delta += phi * vt * dt;
        T = c.kt * delta;
        const double Tmax = c.mu * Ne;
        int sliding = 0;
        double slip = 0.0;
        if (fabs(T) > Tmax) {
          T = copysign(Tmax, T);
          const double clamped = (c.kt > 0.0) ? T / c.kt : 0.0;
          slip = delta - clamped;
          delta = clamped;
          sliding = 1;
        }
        if (advance) {
          hist[HIST_DELTA] = delta;
          hist[HIST_SLIDING] = sliding;
          // work of the viscous force over the step, and of the Coulomb force
          // over the sliding part of the tangential displacement
          diss_viscous += share * phi * Nv * vn * dt;
          diss_friction += share * fabs(T * slip);
        }
        N = phi * (Ne + Nv + Na);
        T *= phi;
      }

      // force exerted by i on j: F_ij = N n_ij + T t_ij; contact torques -r T
      const double fx = N * nx + T * tx;
      const double fy = N * ny + T * ty;
      fxi -= fx;
      fyi -= fy;
      ti -= radi * T;
      if (NEWTON || j < nlocal) {
        f[3 * j] += fx;
        f[3 * j + 1] += fy;
        torque[3 * j + 2] -= radj * T;
      }

      // contact stress of eq. (5.1): Sym(F_ij (x) r_ij), with the force on i
      // (-fx, -fy) and del = r_i - r_j; the tangential force makes the
      // plain product asymmetric, the paper takes its symmetric part
      if (TALLY) {
        if (eflag) {
          // U = k_n h^2/2 - (2/3) sqrt(4 k_n N_c) h^(3/2) + k_t delta^2/2 (sqrt law).
          // In a step where the contact begins or ends the force is the mean of
          // the law over the step along h + vn s, and so is the energy: phi
          // times the mean of U(u) for u from 0 to h_end, k_n h_end^2/6 -
          // (4/15) sqrt(4 k_n N_c) h_end^(3/2) (dmt: -N_c h_end/2), apart pairs
          // included; the tangential spring keeps k_t delta^2/2 while h > 0
          double evdwl = 0.0;
          if (phi < 1.0) {
            evdwl = c.kn * hend * hend / 6.0;
            if (c.law == COHESION_SQRT)
              evdwl -= (4.0 / 15.0) * c.sqrt4knnc * hend * sqrt(hend);
            else if (c.law == COHESION_DMT)
              evdwl -= 0.5 * c.nc * hend;
            evdwl *= phi;
            if (touching) evdwl += 0.5 * c.kt * delta * delta;
          } else {
            evdwl = 0.5 * c.kn * h * h + 0.5 * c.kt * delta * delta;
            if (c.law == COHESION_SQRT)
              evdwl -= (2.0 / 3.0) * c.sqrt4knnc * h * sqrt(h);
            else if (c.law == COHESION_DMT)
              evdwl -= c.nc * h;
          }
          ev_tally(i, j, nlocal, NEWTON, evdwl, 0.0, 0.0, 0.0, 0.0, 0.0);
        }
        if (vflag_either)
          v_tally_tensor(i, j, nlocal, NEWTON, -delx * fx, -dely * fy, 0.0,
                         -0.5 * (delx * fy + dely * fx), 0.0, 0.0);
      } else if (virial_sum) {
        // as v_tally_tensor: with newton off a pair with a ghost counts half here
        vxx -= share * delx * fx;
        vyy -= share * dely * fy;
        vxy -= share * 0.5 * (delx * fy + dely * fx);
      }
    }
    f[3 * i] += fxi;
    f[3 * i + 1] += fyi;
    torque[3 * i + 2] += ti;
  }
  if (!TALLY && virial_sum) {
    virial[0] += vxx;
    virial[1] += vyy;
    virial[3] += vxy;
  }
  pvector[DISS_VISCOUS] += diss_viscous;
  pvector[DISS_FRICTION] += diss_friction;
  pvector[DISS_RELEASE] += diss_release;
}

/* ---------------------------------------------------------------------- */

void PairCohesive::settings(int narg, char **arg)
{
  // default: the paper's law, sampled once per step (chart 6 of docs/benchmarks.md)
  substep = 0;
  reach_mode = REACH_PAIR;
  for (int iarg = 0; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (key != "substep" && key != "reach")
      error->all(FLERR,
                 "Pair style cohesive: unknown keyword '{}' (accepted: substep yes|no, reach "
                 "pair|global|all); give the contact law with pair_coeff I J kn K_N kt K_T e E "
                 "mu MU nc N_C [cohesion sqrt|dmt|none]",
                 key);
    if (iarg + 1 >= narg)
      error->all(FLERR, "Pair style cohesive: keyword '{}' needs a value: {}", key,
                 key == "substep" ? "yes or no" : "pair, global or all");
    if (key == "substep") {
      substep = utils::logical(FLERR, arg[iarg + 1], false, lmp);
    } else {
      const std::string val = arg[iarg + 1];
      if (val == "pair")
        reach_mode = REACH_PAIR;
      else if (val == "global")
        reach_mode = REACH_GLOBAL;
      else if (val == "all")
        reach_mode = REACH_ALL;
      else
        error->all(FLERR, "Pair style cohesive: unknown reach '{}'; accepted: pair, global, all",
                   val);
    }
  }
}

/* ----------------------------------------------------------------------
   pair_coeff I J kn K_N kt K_T e E mu MU nc N_C [cohesion sqrt|dmt|none]
------------------------------------------------------------------------- */

void PairCohesive::coeff(int narg, char **arg)
{
  static const char usage[] =
      "pair_coeff I J kn K_N kt K_T e E mu MU nc N_C [cohesion sqrt|dmt|none]";
  if (narg < 2) error->all(FLERR, "Incorrect args for pair coefficients: usage: {}", usage);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  enum { KN, KT, E, MU, NC, NREQUIRED };
  static const char *names[NREQUIRED] = {"kn", "kt", "e", "mu", "nc"};
  double value[NREQUIRED];
  bool given[NREQUIRED] = {false, false, false, false, false};
  int law = COHESION_SQRT;
  bool law_given = false;

  for (int iarg = 2; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg)
      error->all(FLERR, "pair_coeff cohesive: keyword '{}' needs a value; usage: {}", key, usage);
    if (key == "cohesion") {
      if (law_given) error->all(FLERR, "pair_coeff cohesive: keyword 'cohesion' given twice");
      const std::string val = arg[iarg + 1];
      if (val == "sqrt")
        law = COHESION_SQRT;
      else if (val == "dmt")
        law = COHESION_DMT;
      else if (val == "none")
        law = COHESION_NONE;
      else
        error->all(FLERR,
                   "pair_coeff cohesive: unknown cohesion law '{}'; accepted: sqrt, dmt, none",
                   val);
      law_given = true;
      continue;
    }
    int k = 0;
    while (k < NREQUIRED && key != names[k]) k++;
    if (k == NREQUIRED)
      error->all(FLERR, "pair_coeff cohesive: unknown keyword '{}'; usage: {}", key, usage);
    if (given[k]) error->all(FLERR, "pair_coeff cohesive: keyword '{}' given twice", key);
    value[k] = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    given[k] = true;
  }
  for (int k = 0; k < NREQUIRED; k++)
    if (!given[k])
      error->all(FLERR,
                 "pair_coeff cohesive: missing keyword '{}' (every physical parameter must be "
                 "given); usage: {}",
                 names[k], usage);

  if (!(value[KN] > 0.0))
    error->all(FLERR, "pair_coeff cohesive: kn must be > 0, got {}", value[KN]);
  if (!(value[KT] >= 0.0))
    error->all(FLERR, "pair_coeff cohesive: kt must be >= 0, got {}", value[KT]);
  if (!(value[E] > 0.0 && value[E] <= 1.0))
    error->all(FLERR, "pair_coeff cohesive: restitution e must be in (0, 1], got {}", value[E]);
  if (!(value[MU] >= 0.0))
    error->all(FLERR, "pair_coeff cohesive: friction mu must be >= 0, got {}", value[MU]);
  if (!(value[NC] >= 0.0))
    error->all(FLERR, "pair_coeff cohesive: cohesion nc must be >= 0, got {}", value[NC]);

  // damping of section 3.2: zeta_ij = sqrt(m_ij k_n) (-2 ln e) / sqrt(pi^2 + ln^2 e)
  const double lne = log(value[E]);
  const double damp = -2.0 * lne / sqrt(PI * PI + lne * lne);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      kn[i][j] = value[KN];
      kt[i][j] = value[KT];
      restitution[i][j] = value[E];
      mu[i][j] = value[MU];
      nc[i][j] = value[NC];
      damp_coeff[i][j] = damp;
      sqrt4knnc[i][j] = sqrt(4.0 * value[KN] * value[NC]);
      cohesion[i][j] = law;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients: no type pair matched");
}

/* ---------------------------------------------------------------------- */

void PairCohesive::init_style()
{
  if (domain->dimension != 2)
    error->all(FLERR,
               "Pair style cohesive is a 2D contact law of disks: use 'dimension 2' (this box "
               "is {}D)",
               domain->dimension);
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR,
               "Pair style cohesive needs per-atom radius, mass, omega and torque: use "
               "'atom_style sphere'");
  if (!atom->tag_enable)
    error->all(FLERR,
               "Pair style cohesive keeps the contact history by atom IDs: do not use "
               "'atom_modify id no'");
  if (comm->ghost_velocity == 0)
    error->all(FLERR,
               "Pair style cohesive needs the velocities of ghost atoms (viscous and tangential "
               "forces): add 'comm_modify vel yes'");

  // with newton on the history of pairs with a ghost atom goes back to its
  // owner by a variable-size reverse communication, which CommTiled lacks
  if (force->newton_pair && comm->style == Comm::TILED)
    error->all(FLERR,
               "Pair style cohesive with 'newton on' needs 'comm_style brick' (the contact "
               "history of pairs across sub-domains is sent back to the owners of their ghost "
               "atoms, which comm_style tiled does not support); use comm_style brick or "
               "newton off");

  neighbor->add_request(this, NeighConst::REQ_SIZE);
  if (comm->me == 0 && !reported)
    utils::logmesg(lmp, "pair style cohesive (lammps-cohesive {}): substep {}\n", COHESIVE_VERSION,
                   substep ? "yes" : "no");
  reported = 1;

  if (!fix_history) {
    fix_history = dynamic_cast<FixCohesiveHistory *>(modify->get_fix_by_id(HISTORY_FIX_ID));
    if (!fix_history) {
      const std::string cmd = fmt::format("{} all COHESIVE/HISTORY {} {}", HISTORY_FIX_ID,
                                          (int) NHISTORY, (int) HIST_BIRTH);
      Fix *created = modify->get_fix_by_id(HISTORY_PLACEHOLDER_ID)
          ? modify->replace_fix(HISTORY_PLACEHOLDER_ID, cmd, 1)
          : modify->add_fix(cmd, 1);
      fix_history = dynamic_cast<FixCohesiveHistory *>(created);
    }
    if (!fix_history) error->all(FLERR, "Pair style cohesive could not create its history fix");
  }
  if (fix_history->values_per_contact() != NHISTORY || fix_history->birth_index != HIST_BIRTH)
    error->all(FLERR,
               "Fix {} has {} values per contact, pair style cohesive needs {}: the fix ID is "
               "reserved for the pair style's contact history",
               HISTORY_FIX_ID, fix_history->values_per_contact(), (int) NHISTORY);

  // largest radius per type sets the interaction cutoff
  const int ntypes = atom->ntypes;
  auto onerad = new double[ntypes + 1];
  for (int t = 0; t <= ntypes; t++) onerad[t] = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    onerad[atom->type[i]] = MAX(onerad[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(onerad, maxrad, ntypes + 1, MPI_DOUBLE, MPI_MAX, world);
  delete[] onerad;

  // the history finds a partner by its atom ID: two periodic images of one
  // atom must never touch the same disk at once
  double largest = 0.0;
  for (int t = 1; t <= ntypes; t++) largest = MAX(largest, maxrad[t]);
  for (int dim = 0; dim < 2; dim++)
    if (domain->periodicity[dim] && domain->prd[dim] <= 4.0 * largest)
      error->all(FLERR,
                 "Pair style cohesive: periodic box length {} in {} must exceed twice the "
                 "largest contact distance ({}), or contacts with two images of one disk "
                 "would share their history",
                 domain->prd[dim], dim == 0 ? "x" : "y", 2.0 * largest);
}

/* ---------------------------------------------------------------------- */

double PairCohesive::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR,
               "Pair style cohesive: no pair_coeff for atom types {} {} (coefficients are not "
               "mixed: give every type pair)",
               i, j);
  kn[j][i] = kn[i][j];
  kt[j][i] = kt[i][j];
  restitution[j][i] = restitution[i][j];
  mu[j][i] = mu[i][j];
  nc[j][i] = nc[i][j];
  damp_coeff[j][i] = damp_coeff[i][j];
  sqrt4knnc[j][i] = sqrt4knnc[i][j];
  cohesion[j][i] = cohesion[i][j];

  const int np1 = atom->ntypes + 1;
  Coeffs c;
  c.kn = kn[i][j];
  c.kt = kt[i][j];
  c.mu = mu[i][j];
  c.damp = damp_coeff[i][j];
  c.sqrt4knnc = sqrt4knnc[i][j];
  c.nc = nc[i][j];
  c.law = cohesion[i][j];
  // with N_c = 0 both laws give N_a = +0 exactly: skipping them changes no bit
  c.force_law = (nc[i][j] == 0.0) ? (int) COHESION_NONE : cohesion[i][j];
  coeffs[i * np1 + j] = coeffs[j * np1 + i] = c;

  // no interaction beyond contact (range D = 0); the skin is added by the neighbor lists
  double cut = maxrad[i] + maxrad[j];
  if (cut <= 0.0) cut = 1.0;    // no atoms of these types yet
  return cut;
}

/* ---------------------------------------------------------------------- */

void PairCohesive::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        double values[5] = {kn[i][j], kt[i][j], restitution[i][j], mu[i][j], nc[i][j]};
        fwrite(values, sizeof(double), 5, fp);
        fwrite(&cohesion[i][j], sizeof(int), 1, fp);
      }
    }
}

void PairCohesive::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (!setflag[i][j]) continue;
      double values[5];
      int law = COHESION_SQRT;
      if (me == 0) {
        utils::sfread(FLERR, values, sizeof(double), 5, fp, nullptr, error);
        utils::sfread(FLERR, &law, sizeof(int), 1, fp, nullptr, error);
      }
      MPI_Bcast(values, 5, MPI_DOUBLE, 0, world);
      MPI_Bcast(&law, 1, MPI_INT, 0, world);
      kn[i][j] = values[0];
      kt[i][j] = values[1];
      restitution[i][j] = values[2];
      mu[i][j] = values[3];
      nc[i][j] = values[4];
      const double lne = log(values[2]);
      damp_coeff[i][j] = -2.0 * lne / sqrt(PI * PI + lne * lne);
      sqrt4knnc[i][j] = sqrt(4.0 * values[0] * values[4]);
      cohesion[i][j] = law;
    }
}

void PairCohesive::write_restart_settings(FILE *fp)
{
  fwrite(&substep, sizeof(int), 1, fp);
}

void PairCohesive::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) utils::sfread(FLERR, &substep, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&substep, 1, MPI_INT, 0, world);
}

/* ----------------------------------------------------------------------
   evaluate a contact without changing anything (analysis, single())
------------------------------------------------------------------------- */

bool PairCohesive::contact_forces(int i, int j, const double *history, ContactForces &out) const
{
  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int itype = atom->type[i], jtype = atom->type[j];

  const double delx = x[i][0] - x[j][0];
  const double dely = x[i][1] - x[j][1];
  const double r = sqrt(delx * delx + dely * dely);
  out.h = radius[i] + radius[j] - r;
  if (out.h <= 0.0 || r == 0.0) return false;

  const double nx = -delx / r, ny = -dely / r;
  const double vn = nx * (v[i][0] - v[j][0]) + ny * (v[i][1] - v[j][1]);
  const double mij = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
  out.Ne = kn[itype][jtype] * out.h;
  out.Nv = damp_coeff[itype][jtype] * sqrt(mij * kn[itype][jtype]) * vn;
  out.Na = normal_cohesion(itype, jtype, out.h);
  if (history && history[HIST_BIRTH] >= 0.0) {
    out.delta = history[HIST_DELTA];
    out.birth = history[HIST_BIRTH];
    out.sliding = history[HIST_SLIDING] > 0.5 ? 1 : 0;
  } else {
    out.delta = 0.0;
    out.birth = -1.0;
    out.sliding = 0;
  }
  out.T = kt[itype][jtype] * out.delta;
  (void) omega;
  return true;
}

/* ----------------------------------------------------------------------
   static normal law N_e + N_a at distance sqrt(rsq) (pair_write, pair/local);
   extras: N_e, N_v, N_a, T, sliding flag, birth step of the live contact
------------------------------------------------------------------------- */

double PairCohesive::single(int i, int j, int itype, int jtype, double rsq, double /*factor_coul*/,
                            double /*factor_lj*/, double &fforce)
{
  for (int k = 0; k < single_extra; k++) svector[k] = 0.0;
  svector[5] = -1.0;
  fforce = 0.0;
  // pair_write calls single(0, 1, ...) and takes the radii of these atoms
  if (i >= atom->nlocal + atom->nghost || j >= atom->nlocal + atom->nghost)
    error->one(FLERR,
               "Pair style cohesive: single() needs existing atoms {} and {} for their radii "
               "(pair_write uses the radii of the first two atoms: create at least two)",
               i, j);

  const double r = sqrt(rsq);
  const double h = atom->radius[i] + atom->radius[j] - r;
  if (h <= 0.0 || r == 0.0) return 0.0;

  const double Ne = kn[itype][jtype] * h;
  const double Na = normal_cohesion(itype, jtype, h);
  fforce = (Ne + Na) / r;
  svector[0] = Ne;
  svector[2] = Na;

  // live contact: look for its history in the neighbor list of i (or of j)
  const double *history = nullptr;
  if (list && fix_history && list->numneigh) {
    const int nlocal = atom->nlocal;
    auto find = [&](int a, int b) -> const double * {
      if (a >= nlocal) return nullptr;
      const int *jlist = list->firstneigh[a];
      for (int jj = 0; jj < list->numneigh[a]; jj++)
        if ((jlist[jj] & NEIGHMASK) == b) return fix_history->slots(a) + jj * NHISTORY;
      return nullptr;
    };
    history = find(i, j);
    if (!history) history = find(j, i);
  }
  ContactForces c;
  if (history && contact_forces(i, j, history, c)) {
    svector[1] = c.Nv;
    svector[3] = c.T;
    svector[4] = c.sliding;
    svector[5] = c.birth;
  }

  double u = 0.5 * kn[itype][jtype] * h * h;
  if (cohesion[itype][jtype] == COHESION_SQRT)
    u -= (2.0 / 3.0) * sqrt4knnc[itype][jtype] * h * sqrt(h);
  else if (cohesion[itype][jtype] == COHESION_DMT)
    u -= nc[itype][jtype] * h;
  return u;
}

/* ---------------------------------------------------------------------- */

void *PairCohesive::extract(const char *str, int &dim)
{
  dim = 2;
  if (strcmp(str, "kn") == 0) return (void *) kn;
  if (strcmp(str, "kt") == 0) return (void *) kt;
  if (strcmp(str, "mu") == 0) return (void *) mu;
  if (strcmp(str, "nc") == 0) return (void *) nc;
  if (strcmp(str, "e") == 0) return (void *) restitution;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

double PairCohesive::memory_usage()
{
  return Pair::memory_usage();
}
