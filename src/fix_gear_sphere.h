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
  void post_neighbor() override;
  void initial_integrate(int) override;
  void final_integrate() override;
  void reset_dt() override;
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
  double **inverse;       // [nmax][2]: 1/m and 1/I = 2/(m r^2) of the local atoms
  int varmass;            // a fix (adapt) may change masses or radii during a run:
                          // the corrector divides instead of using inverse[][]

  void start_derivatives(int);
  void compute_inverse();
  void set_inverse(int);
  template <bool ALL> void predictor();
  template <bool ALL, bool INVERSE> void corrector_step();
};

}    // namespace LAMMPS_NS

#endif
#endif
