/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Plane shear at imposed pressure P and shear rate (paper sections 3.1
   and 4): the cell height follows dH/dt = (P0 - P) L / g_p, either by a
   global affine dilation of a bi-periodic Lees-Edwards cell (Fig. 1b) or
   by the motion of a rough top wall over a fixed rough bottom wall
   (Fig. 1a).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(shear/dilate,FixShearDilate);
// clang-format on
#else

#ifndef LMP_FIX_SHEAR_DILATE_H
#define LMP_FIX_SHEAR_DILATE_H

#include "fix.h"

#include <string>

namespace LAMMPS_NS {

class FixShearDilate : public Fix {
 public:
  FixShearDilate(class LAMMPS *, int, char **);
  ~FixShearDilate() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_integrate() override;
  void pre_exchange() override;
  void end_of_step() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  enum { BIPERIODIC, WALLS };
  // global vector f_ID[1..7]
  enum { OUT_H, OUT_V, OUT_P0, OUT_STRAIN, OUT_FLIPS, OUT_HDOT, OUT_PKIN, NOUT };

 private:
  int mode;
  double p_target;      // imposed pressure P
  double shear_rate;    // imposed gamma_dot (V = gamma_dot H), if rate_given
  double wall_speed;    // imposed V, if !rate_given (walls only)
  int rate_given;
  double gp;    // viscous damping of the height, g_p
  int gp_given;
  int kinetic;    // add the kinetic stress of fluctuations to P0 (bi-periodic)
  int flipflag;

  std::string id_press;
  class Compute *pressure;
  std::string bottom_name, top_name;
  int bottom_bit, top_bit;

  double H, V, P0, Pkin, Hdot, strain;
  bigint nflips;
  int flip_pending;

  double current_height();
  void measure_biperiodic();
  void advance_biperiodic();
  void measure_walls();
  int flip_stages() const;
};

}    // namespace LAMMPS_NS

#endif
#endif
