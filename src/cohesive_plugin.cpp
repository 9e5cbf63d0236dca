/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Registers the styles of this project with a running LAMMPS.
------------------------------------------------------------------------- */

#include "cohesive_plugin_abi.h"
#include "cohesive_version.h"

#include "check_var.h"
#include "compute_contact_local.h"
#include "fix_cohesive_history.h"
#include "fix_flow_control.h"
#include "fix_gear_sphere.h"
#include "fix_shear_dilate.h"
#include "pair_cohesive.h"

using namespace LAMMPS_NS;

#ifndef COHESIVE_LAMMPS_VERSION
#error \
    "COHESIVE_LAMMPS_VERSION must be defined by the build (LAMMPS version string, e.g. 22 Jul 2025)"
#endif

static Pair *create_pair_cohesive(LAMMPS *lmp)
{
  return new PairCohesive(lmp);
}

static Fix *create_fix_cohesive_history(LAMMPS *lmp, int argc, char **argv)
{
  return new FixCohesiveHistory(lmp, argc, argv);
}

static Fix *create_fix_gear_sphere(LAMMPS *lmp, int argc, char **argv)
{
  return new FixGearSphere(lmp, argc, argv);
}

static Fix *create_fix_shear_dilate(LAMMPS *lmp, int argc, char **argv)
{
  return new FixShearDilate(lmp, argc, argv);
}

static Fix *create_fix_flow_control(LAMMPS *lmp, int argc, char **argv)
{
  return new FixFlowControl(lmp, argc, argv);
}

static Command *create_check_var(LAMMPS *lmp)
{
  return new CheckVar(lmp);
}

static Compute *create_compute_contact_local(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeContactLocal(lmp, argc, argv);
}

// the info text of a style: a string literal, so that the pointer LAMMPS keeps
// stays valid for the life of the library (LAMMPS loads the plugin again after
// every `clear` and restores the styles from the structs it kept)
#define COHESIVE_INFO(text) text " (lammps-cohesive " COHESIVE_VERSION ")"

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  struct Entry {
    const char *style, *name, *info;
    cohesive_plugin_factory1 *v1;
    cohesive_plugin_factory2 *v2;
  };
  static const Entry entries[] = {
      {"pair", "cohesive", COHESIVE_INFO("cohesive disks contact law"),
       (cohesive_plugin_factory1 *) &create_pair_cohesive, nullptr},
      {"fix", "COHESIVE/HISTORY", COHESIVE_INFO("contact history of pair cohesive"), nullptr,
       (cohesive_plugin_factory2 *) &create_fix_cohesive_history},
      {"fix", "gear/sphere", COHESIVE_INFO("Gear order-3 predictor-corrector for disks"), nullptr,
       (cohesive_plugin_factory2 *) &create_fix_gear_sphere},
      {"fix", "shear/dilate", COHESIVE_INFO("pressure-controlled plane shear cells"), nullptr,
       (cohesive_plugin_factory2 *) &create_fix_shear_dilate},
      {"fix", "flow/control", COHESIVE_INFO("run control and statistics of steady flows"),
       nullptr, (cohesive_plugin_factory2 *) &create_fix_flow_control},
      {"compute", "contact/local", COHESIVE_INFO("per-contact forces of pair cohesive"), nullptr,
       (cohesive_plugin_factory2 *) &create_compute_contact_local},
      {"command", "check_var", COHESIVE_INFO("validation of deck variables"),
       (cohesive_plugin_factory1 *) &create_check_var, nullptr},
  };

  auto reg = (cohesive_plugin_regfunc) regfunc;
  for (const auto &entry : entries) {
    // the registration keeps the struct, not copies of its strings: all of
    // them are literals
    cohesive_plugin_t plugin{};
    plugin.version = COHESIVE_LAMMPS_VERSION;
    plugin.style = entry.style;
    plugin.name = entry.name;
    plugin.info = entry.info;
    plugin.author = "lammps-cohesive developers";
    if (entry.v1)
      plugin.creator.v1 = entry.v1;
    else
      plugin.creator.v2 = entry.v2;
    plugin.handle = handle;
    (*reg)(&plugin, lmp);
  }
}
