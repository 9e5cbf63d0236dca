/* -*- c++ -*- ----------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   Run control of a steady flow (paper section 5.1): samples the deck's
   equal-style variables, detects the steady state from block means,
   estimates the means of the production and their standard errors from the
   integrated autocorrelation time of the sampled series, stops the run (as
   fix halt does) at the steady state, at checkpoints, at abort conditions
   on block values (a flow that stops or accelerates), at the start and end
   of an optional scan stage and once the production has reached its
   target error, and writes the summary as JSON.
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
  int modify_param(int, char **) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  // stage codes (f_ID[1]); SCAN after DONE so that the codes of earlier versions stay
  enum { TRANSIENT, PRODUCTION, DONE, SCAN };
  // global vector f_ID[1..NOUT], then one element per value (its current mean)
  enum { OUT_STAGE, OUT_PROGRESS, OUT_STAGE_PROGRESS, OUT_ETA, OUT_BLOCKS, NOUT };

  // statistics of one quantity <a> <b>^q over a production (public for the docs
  // and for a unit test through the summary)
  struct Estimate {
    double mean, err, tau, neff;
    // the estimators (err: one of them, or the largest)
    double err_autocorr, err_blocking, err_batch, err_ar1;
    double batch_rho;      // lag-1 correlation of the batch means
    std::string why;       // err not available: why; else an estimator that was not (errors max)
    double plain = 0.0;    // the mean without the control variate
    double beta = 0.0;     // the control variate's coefficient (0: none)
    std::string control_off;    // the control variate was not used: why
  };

 private:
  // a reported quantity: <a> (b < 0) or <a> <b>^q (mu* = <S>/<P>: q = -1)
  // control: a sampled variable c of exactly known steady mean c0 (the
  // measured over the imposed pressure of the cell: 1), a control variate
  struct Value {
    std::string name;
    int a, b;
    double q;
    int c = -1;
    double c0 = 0.0;
  };
  // a steady-state criterion on a value: |change| <= tol (abs) or tol |mean| (rel)
  struct Steady {
    int value;
    int relative;
    double tol;
    int near;         // steady NAME near X TOL: a level test (below)
    double target;    // its X
  };
  // an abort condition on the block values of a value: below / above x (or x
  // times the largest earlier block value), or still rising / falling at the
  // end of a transient without a steady state
  enum { ABORT_LT, ABORT_GT, ABORT_RISING, ABORT_FALLING };
  struct Abort {
    std::string label;
    int value;
    int op;
    double x;
    int relmax;
  };
  // why a stage ended (restart files keep the code)
  enum { RULE_NONE, RULE_MAX, RULE_MIN, RULE_TARGET, RULE_ABORT };
  // how the flow ended up (the outcome variable): an abort is its index >= 0
  enum { OUTCOME_NONE = -3, OUTCOME_STEADY = -2, OUTCOME_UNSTEADY = -1 };

  // settings
  std::vector<std::string> series;    // names of the sampled equal-style variables
  std::vector<int> ivar;
  std::vector<Value> values;
  std::vector<Steady> steadies;
  std::vector<Abort> aborts;
  int steady_trend, steady_blocks;    // the steady test: halves (0) or trend (1) over steady_blocks
  int sample_every, block_steps;
  std::string progress_name, progress_label;
  int iprogress;
  double min_production, max_production, max_transient, checkpoint_every;
  double after_abort, max_scan;
  int target_value;
  double target_err;
  double window_c;
  int nbatches;    // batch means: batches of the production
  enum { ERR_AUTOCORR, ERR_BLOCKING, ERR_BATCH, ERR_AR1, ERR_MAX };
  int error_method;
  std::string series_file;
  std::string blocks_file;    // one line per block (blocks FILE)
  bool blocks_ready = false;       // the blocks file is open for this run
  bool blocks_restored = false;    // the state came from a restart file
  std::string stage_var, event_var, outcome_var, summary_file;
  std::vector<std::string> records;
  int maxbins;

  // state (in restart files)
  int stage;
  int started;      // the first run has set stage_start
  bigint origin;    // step the sampling started from
  bigint next_sample;
  int block_samples;                           // samples in the current block
  std::vector<double> block_sum;               // per series, over the current block
  std::vector<std::vector<double>> history;    // value means of the blocks of this stage
  double stage_start;                          // progress at the start of the stage
  double time_to_steady;
  int steady_found;
  double last_checkpoint;
  std::vector<double> total_sum;    // per series, over the production
  bigint total_samples;
  std::vector<double> bins;    // production bins, series-major within a bin
  int bin_size, bin_fill, nbins;
  std::vector<double> bin_acc;
  double wall_transient, wall_production;    // wall seconds spent in each stage
  double progress_transient_done;
  int stop_code;                             // RULE_* of the production
  std::vector<std::string> record_values;    // as recorded at creation (restart check)
  std::vector<double> value_max;    // per value, the largest block value so far (NaN: none yet)
  std::vector<double> last_row;     // the values of the last block
  int abort_fired, abort_stage;     // index of the abort condition that held (-1: none), its stage
  double abort_value, abort_threshold;
  int outcome_code;            // OUTCOME_* or the index of an abort
  double production_length;    // progress of the production, once it has ended (NaN before)
  double scan_length;          // progress of the scan, once it has ended (NaN before)
  int scan_blocks, scan_stop_code;
  double wall_scan;

  // run-time
  double wall_mark, eta_seconds;
  bool halted;

  int parse_series(const std::string &);
  void start_blocks_file(double);
  void write_block_row(double, const std::vector<double> &, const std::string &);
  double progress() const;
  void sample();
  void end_block();
  bool steady_now() const;
  bool near_target(const Steady &) const;
  double largest_error(const std::vector<double> &) const;
  bool window_change(int, double &, double &, double &) const;
  bool production_done(int &) const;
  int check_aborts(const std::vector<double> &, bool);
  void fire_abort(int);
  std::string rule_text(int, const std::string &) const;
  std::string abort_text(int) const;
  std::string outcome_text() const;
  std::string stage_text() const;
  double current_mean(int) const;
  Estimate estimate(int) const;
  void control_variate(const Value &, std::vector<double> &, Estimate &) const;
  double definition_fingerprint() const;
  double block_value(const Value &, const std::vector<double> &, int) const;
  void merge_bins();
  void set_string(const std::string &, const std::string &);
  void halt(const std::string &);
  void print_block(const std::string &);
  void update_eta();
  void finish();
  void print_summary();
  std::vector<std::pair<std::string, std::string>>
  summary_items(const std::vector<std::string> &) const;
  void write_json(const std::string &, const std::vector<std::string> &);
  void write_series();
  std::string record_text(const std::string &) const;
  static std::string record_key(const std::string &);
};

}    // namespace LAMMPS_NS

#endif
#endif
