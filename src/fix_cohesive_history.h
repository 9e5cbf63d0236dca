/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Per-contact history for pair style cohesive (internal fix, created by
   the pair style).  Two stores hold the same information:
   - pair slots: one record per entry of the pair's half neighbor list,
     read and written by the force loop (fast, invalid after reneighboring);
   - partner lists: per owned atom, the tags of its touching partners with
     a copy of the record (migrate with atoms, go into restart files).
   Slots are folded into partner lists before atoms move (pre_exchange,
   end of run, restart output) and unfolded after each neighbor build.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(COHESIVE/HISTORY,FixCohesiveHistory);
// clang-format on
#else

#ifndef LMP_FIX_COHESIVE_HISTORY_H
#define LMP_FIX_COHESIVE_HISTORY_H

#include "fix.h"

namespace LAMMPS_NS {

class FixCohesiveHistory : public Fix {
 public:
  FixCohesiveHistory(class LAMMPS *, int, char **);
  ~FixCohesiveHistory() override;
  int setmask() override;
  void init() override;
  void setup_post_neighbor() override;
  void post_integrate() override;
  void pre_exchange() override;
  void post_neighbor() override;
  void min_pre_exchange() override;
  void min_post_neighbor() override;
  void post_run() override;
  // the pair style changed the slots: the partner lists are behind them
  void slots_changed() { partners_current = false; }
  void write_restart(FILE *) override;
  void restart(char *) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_reverse_comm_size(int, int) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;

  // records of atom i's neighbor list entries: entry jj at slots(i) + jj*nvalues
  double *slots(int i) const { return slot_values + slot_offset[i] * nvalues; }
  int values_per_contact() const { return nvalues; }

  // a slot is active (the pair touches) when its birth value is >= 0
  int birth_index;

 private:
  int nvalues;         // doubles per contact record
  class Pair *pair;    // the pair style whose list the slots follow

  // partner lists, per owned (and, during a fold, ghost) atom
  int *npartner;
  tagint *partner_tag;       // [nmax * capacity]
  double *partner_values;    // [nmax * capacity * nvalues]
  int capacity;              // partners per atom that fit before growing
  int nmax_atom;
  bool partners_current;    // partner lists hold the latest history
  // a fix before this one in the fix list acts in pre_exchange and may move
  // atoms first: fold at every step's post_integrate instead
  bool fold_every_step;

  // pair slots, parallel to the half neighbor list
  bigint *slot_offset;    // first slot of each owned atom
  double *slot_values;
  int maxlocal_slots;
  bigint maxslots;

  void fold_slots_into_partners();
  void unfold_partners_into_slots();
  void ensure_capacity(int);
  void add_partner(int i, tagint tag, const double *values);
  void update_maxexchange();
};

}    // namespace LAMMPS_NS

#endif
#endif
