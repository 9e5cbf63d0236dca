/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Command check_var: validates the value of a deck variable (a number or an
   integer in a range, one of a list of words, a folder holding a file) and
   stops LAMMPS with an error naming the variable, its value and what is
   accepted (docs/check_var.md).
------------------------------------------------------------------------- */

#ifdef COMMAND_CLASS
// clang-format off
CommandStyle(check_var,CheckVar);
// clang-format on
#else

#ifndef LMP_CHECK_VAR_H
#define LMP_CHECK_VAR_H

#include "command.h"

#include <string>

namespace LAMMPS_NS {

class CheckVar : public Command {
 public:
  CheckVar(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;

 private:
  std::string name;     // the variable checked
  std::string value;    // its current value
  std::string hint;     // appended to the error message ("" if none)

  void fetch();
  void check_number(int, char **, bool);
  void check_choice(int, char **);
  void check_directory(int, char **);
  [[noreturn]] void reject(const std::string &);
  void redefine(const std::string &);
};

}    // namespace LAMMPS_NS

#endif
#endif
