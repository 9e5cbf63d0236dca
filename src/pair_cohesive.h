/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Contact law of Rognon et al. (cohesive disks, paper section 3.2):
   linear elastic + viscous normal force, cohesive sqrt law (eq. 3.1),
   Coulomb friction bounded by the elastic normal force (eq. 3.2) on a
   tangential spring with per-contact history (eq. 3.3).
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(cohesive,PairCohesive);
// clang-format on
#else

#ifndef LMP_PAIR_COHESIVE_H
#define LMP_PAIR_COHESIVE_H

#include "pair.h"

namespace LAMMPS_NS {

class PairCohesive : public Pair {
 public:
  // cohesive part N_a(h) of the normal force
  enum CohesionLaw { COHESION_NONE = 0, COHESION_SQRT = 1, COHESION_DMT = 2 };

  // energy dissipated since the pair style was created, per rank (pvector,
  // summed by compute pair): viscous, Coulomb sliding, tangential spring
  // energy lost when a contact opens
  enum { DISS_VISCOUS = 0, DISS_FRICTION = 1, DISS_RELEASE = 2, NDISSIPATION = 3 };

  // which apart pairs the sub-step contact time evaluates: those within the
  // bound of each pair's relative speed, of the fastest atom's speed, or all
  enum { REACH_PAIR = 0, REACH_GLOBAL = 1, REACH_ALL = 2 };

  // per-contact history values, in this order
  enum { HIST_DELTA = 0, HIST_BIRTH = 1, HIST_SLIDING = 2, NHISTORY = 3 };

  // all parts of one contact, as used by single() and compute contact/local
  struct ContactForces {
    double h;             // deflection (d_i + d_j)/2 - |r_ij|
    double Ne, Nv, Na;    // elastic, viscous, cohesive normal force (positive = repulsive)
    double T;             // tangential force k_t delta_e
    double delta;         // elastic tangential displacement delta_e
    double birth;         // step at which the contact was born (-1: no contact)
    int sliding;          // 1 if Coulomb-limited at the last force evaluation
  };

  PairCohesive(class LAMMPS *);
  ~PairCohesive() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;

  // evaluate contact (i,j) from the current positions, velocities and the stored
  // history without changing anything; returns false if i and j do not touch
  bool contact_forces(int i, int j, const double *history, ContactForces &out) const;

  // periodic lengths and tilt (xprd, yprd, xy) of the box at the last force
  // evaluation: compute contact/local places ghosts with them, since a fix may
  // change the box after the forces (fix shear/dilate, fix deform)
  double force_box[3];

  class FixCohesiveHistory *history_fix() const { return fix_history; }

 protected:
  // per type pair coefficients
  double **kn, **kt, **restitution, **mu, **nc;
  double **damp_coeff;    // (-2 ln e)/sqrt(pi^2 + ln^2 e), times sqrt(m_ij k_n) gives zeta_ij
  double **sqrt4knnc;     // sqrt(4 k_n N_c) of eq. (3.1)
  int **cohesion;

  // the coefficients of one type pair, side by side for the contact loop
  struct Coeffs {
    double kn, kt, mu, damp, sqrt4knnc, nc;
    int law;          // cohesion law of the energy
    int force_law;    // of the force: COHESION_NONE where N_c = 0 (no sqrt for a zero)
  };
  Coeffs *coeffs;    // [(ntypes + 1) * (ntypes + 1)], set by init_one()

  double *maxrad;    // largest radius of each type, for the neighbor cutoff
  int substep;       // weight the force of the steps where a contact begins or ends
  int reported;      // version line printed
  class FixCohesiveHistory *fix_history;

  // REACH_*: which apart pairs the sub-step test evaluates (set by settings())
  int reach_mode = REACH_PAIR;

  void allocate();
  template <int NEWTON, int TALLY> void eval();
  double normal_cohesion(int itype, int jtype, double h) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
