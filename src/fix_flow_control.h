/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Run control of a steady flow (paper section 5.1): samples the deck's
   equal-style variables, detects the steady state from block means,
   estimates the means of the production and their standard errors from the
   integrated autocorrelation time of the sampled series, stops the run (as
   fix halt does) at the steady state, at checkpoints and once the
   production has reached its target error, and writes the summary as JSON.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(flow/control,FixFlowControl);
// clang-format on
#else

#ifndef LMP_FIX_FLOW_CONTROL_H
#define LMP_FIX_FLOW_CONTROL_H

#include "fix.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixFlowControl : public Fix {
 public:
  FixFlowControl(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  void post_run() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  enum { TRANSIENT, PRODUCTION, DONE };
  // global vector f_ID[1..NOUT]
  enum { OUT_STAGE, OUT_PROGRESS, OUT_STAGE_PROGRESS, OUT_ETA, OUT_BLOCKS, NOUT };

  // statistics of one quantity <a> <b>^q over a production (public for the docs
  // and for a unit test through the summary)
  struct Estimate {
    double mean, err, tau, neff;
    double err_autocorr, err_blocking;    // the two estimators (err is one of them, or the larger)
    std::string why;    // non-empty: err is not available, and why
  };

 private:
  // a reported quantity: <a> (b < 0) or <a> <b>^q (mu* = <S>/<P>: q = -1)
  struct Value {
    std::string name;
    int a, b;
    double q;
  };
  // a steady-state criterion on a value: |change| <= tol (abs) or tol |mean| (rel)
  struct Steady {
    int value;
    int relative;
    double tol;
  };

  // settings
  std::vector<std::string> series;    // names of the sampled equal-style variables
  std::vector<int> ivar;
  std::vector<Value> values;
  std::vector<Steady> steadies;
  int steady_trend, steady_blocks;    // the steady test: halves (0) or trend (1) over steady_blocks
  int sample_every, block_steps;
  std::string progress_name, progress_label;
  int iprogress;
  double min_production, max_production, max_transient, checkpoint_every;
  int target_value;
  double target_err;
  double window_c;
  enum { ERR_AUTOCORR, ERR_BLOCKING, ERR_MAX };
  int error_method;
  std::string series_file;
  std::string stage_var, event_var, summary_file;
  std::vector<std::string> records;
  int maxbins;

  // state (in restart files)
  int stage;
  int started;                   // the first run has set stage_start
  bigint origin;                 // step the sampling started from
  bigint next_sample;
  int block_samples;             // samples in the current block
  std::vector<double> block_sum;   // per series, over the current block
  std::vector<std::vector<double>> history;    // value means of the blocks of this stage
  double stage_start;            // progress at the start of the stage
  double time_to_steady;
  int steady_found;
  double last_checkpoint;
  std::vector<double> total_sum;    // per series, over the production
  bigint total_samples;
  std::vector<double> bins;         // production bins, series-major within a bin
  int bin_size, bin_fill, nbins;
  std::vector<double> bin_acc;
  double wall_transient, wall_production;    // wall seconds spent in each stage
  double progress_transient_done;
  std::string stop_rule;
  std::vector<std::string> record_values;    // as recorded at creation (restart check)

  // run-time
  double wall_mark, eta_seconds;
  bool halted;

  int parse_series(const std::string &);
  double progress() const;
  void sample();
  void end_block();
  bool steady_now() const;
  bool window_change(int, double &, double &, double &) const;
  bool production_done(std::string &) const;
  Estimate estimate(int) const;
  double block_value(const Value &, const std::vector<double> &, int) const;
  void merge_bins();
  void set_string(const std::string &, const std::string &);
  void halt(const std::string &);
  void print_block();
  void update_eta();
  void write_summary();
  void write_series();
  std::string record_text(const std::string &) const;
  static std::string record_key(const std::string &);
};

}    // namespace LAMMPS_NS

#endif
#endif
