/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Gear's order-3 (4-value) predictor-corrector for the translation and
   rotation of 2D disks (paper section 3.3; Allen & Tildesley, appendix E).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(gear/sphere,FixGearSphere);
// clang-format on
#else

#ifndef LMP_FIX_GEAR_SPHERE_H
#define LMP_FIX_GEAR_SPHERE_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGearSphere : public Fix {
 public:
  FixGearSphere(class LAMMPS *, int, char **);
  ~FixGearSphere() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void setup_post_neighbor() override;
  void post_neighbor() override;
  void initial_integrate(int) override;
  void final_integrate() override;
  void post_run() override;
  void reset_dt() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;
  void *extract(const char *, int &) override;

  // higher time derivatives per atom: ax ay bx by alpha beta
  enum { AX, AY, BX, BY, ALPHA, BETA, NDERIV };

 private:
  double corrector[4];    // c0..c3 of the Nordsieck corrector
  double **deriv;         // [nmax][NDERIV]: acceleration and its time derivative
  int *primed;            // 1 once an atom's derivatives hold the state of a step
  int unprimed;           // an atom may have primed = 0: initial_integrate() looks
  double **massprop;      // [nmax][2]: 1/m and I = m r^2/2 of the local atoms
  int varmass;            // a fix (adapt) may change masses or radii during a run:
                          // the corrector takes them instead of massprop[][]

  // adaptive neighbour check (keyword neighcheck): LAMMPS's distance check is
  // skipped while the atoms and the box cannot have used up the skin
  double safety;                // fraction of the remaining margin a skip may use (0: off)
  int armed;                    // 1 from a neighbour build until the check is handed back
  int skipping;                 // 1 while checks are skipped
  double corners_hold[8][3];    // box corners at the last neighbour build
  double corners_prev[8][3];    // and at the previous step
  double boxstep;               // largest corner displacement in the last step
  int boxknown;                 // boxstep holds a step of this run
  bigint nskipped;              // steps whose distance check was skipped
  bigint nevaluated;            // evaluations of the margin

  void start_derivatives(int);
  void plan_neighbor_check();
  double measure_margin(double *);
  void compute_massprop();
  void set_massprop(int);
  template <bool ALL> void predictor();
  template <bool ALL, bool PRECOMP> void corrector_step();
};

}    // namespace LAMMPS_NS

#endif
#endif
