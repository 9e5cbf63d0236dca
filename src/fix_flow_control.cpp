/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   fix flow/control: the run control of a steady flow (docs/fix_flow_control.md).

   A run has two stages.  In the transient the fix compares block means of
   the quantities named by `steady` (section 5.1: constant time-averaged
   stress, solid fraction and kinetic energy); once the last two blocks and
   the two before agree, the production starts.  In the production every
   sample of the deck's variables goes into bins of equal length; a mean
   <a> <b>^q (e.g. mu* = <S>/<P>, eq. 5.1) has the standard error of its
   linearised series, with the integrated autocorrelation time of that
   series (Sokal's automatic window), so that correlated samples count for
   what they are worth.  The production ends at the first block end where
   its length is >= the minimum and the target value's relative error is
   <= the target, or at the maximum length.  Abort conditions on block
   values (a chute flow that stops or accelerates) end the transient or the
   production early, and an optional scan stage after the production (the
   deck varies a parameter, e.g. the slope) runs until one of them holds.
   At each of these events, and at checkpoints, the fix ends the run as
   fix halt does and tells the deck which event it was through a string
   variable.
------------------------------------------------------------------------- */

#include "fix_flow_control.h"

#include "flow_statistics.h"

#include "comm.h"
#include "error.h"
#include "input.h"
#include "modify.h"
#include "platform.h"
#include "timer.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

// 2: without the abort and scan state; 3: without the definition's fingerprint
constexpr int RESTART_VERSION = 4;
constexpr int MIN_BLOCKS_FOR_ERROR = 2;
// a control variate is used while its production mean is c0 within this
// fraction of c0 plus three standard errors (control_variate)
constexpr double CONTROL_TOL = 0.05;
const double NaN = std::numeric_limits<double>::quiet_NaN();

// a number as JSON: finite -> shortest round-trip text, else null
std::string json_number(double x)
{
  if (!std::isfinite(x)) return "null";
  char buf[40];
  snprintf(buf, sizeof(buf), "%.15g", x);
  if (strtod(buf, nullptr) != x) snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

std::string json_string(const std::string &s)
{
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else
          out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

// the whole text is a number as C reads it (".1", "1e-1", "+2"): value in x
bool parse_number(const std::string &text, double &x)
{
  if (text.empty()) return false;
  const char *s = text.c_str();
  char *end = nullptr;
  errno = 0;
  x = strtod(s, &end);
  if (end == s) return false;
  while (*end == ' ' || *end == '\t') ++end;
  return *end == '\0';
}

std::string hms(double seconds)
{
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  auto s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02d}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02d}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

}    // namespace

/* ---------------------------------------------------------------------- */

FixFlowControl::FixFlowControl(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), sample_every(0), block_steps(0), progress_label("strain"), iprogress(-1),
    min_production(10.0), max_production(40.0), max_transient(40.0), checkpoint_every(0.0),
    target_value(-1), target_err(0.0), window_c(5.0), nbatches(8), error_method(ERR_MAX),
    stage_var("stage"), event_var("event"), maxbins(4096), stage(TRANSIENT), started(0), origin(0),
    next_sample(0), block_samples(0), stage_start(0.0), time_to_steady(NaN), steady_found(0),
    last_checkpoint(0.0), total_samples(0), bin_size(1), bin_fill(0), nbins(0), wall_transient(0.0),
    wall_production(0.0), progress_transient_done(0.0), wall_mark(0.0), eta_seconds(NaN),
    halted(false)
{
  after_abort = max_scan = 0.0;
  steady_trend = 0;
  steady_blocks = 4;
  outcome_var = "outcome";
  stop_code = scan_stop_code = RULE_NONE;
  abort_fired = abort_stage = -1;
  abort_value = abort_threshold = NaN;
  outcome_code = OUTCOME_NONE;
  production_length = scan_length = NaN;
  scan_blocks = 0;
  wall_scan = 0.0;
  const std::string usage =
      "fix flow/control: usage: fix ID group flow/control sample N block N progress v_name "
      "value NAME v_a [v_b q] ... [steady NAME abs|rel TOL] [steady NAME near X TOL] ... "
      "[steady_test halves|trend N] [production MIN MAX] [transient MAX] [target NAME ERR] "
      "[abort LABEL NAME <|> X [max]] [abort LABEL NAME rising|falling TOL] [after_abort X] "
      "[scan MAX] [checkpoint X] [label WORD] [window C] "
      "[errors autocorr|blocking|batch|ar1|max] [series FILE] [blocks FILE] [stage VAR] "
      "[event VAR] [outcome VAR] [summary FILE] [record NAME|KEY:VAR|KEY=TEXT ...]";
  if (narg < 9) error->all(FLERR, usage);

  auto need = [&](int iarg, int n, const char *kw) {
    if (iarg + n >= narg)
      error->all(FLERR, "fix flow/control: keyword {} needs {} argument(s)", kw, n);
  };
  auto positive = [&](const char *kw, double x) {
    if (!(x > 0.0)) error->all(FLERR, "fix flow/control: {} = {}: must be > 0", kw, x);
  };
  auto value_index = [&](const std::string &name) {
    for (size_t k = 0; k < values.size(); ++k)
      if (values[k].name == name) return static_cast<int>(k);
    error->all(FLERR, "fix flow/control: {} is not a value defined before (value {} v_...)", name,
               name);
    return -1;
  };
  const char *keywords[] = {"sample",     "block",       "progress", "value",       "steady",
                            "production", "transient",   "target",   "checkpoint",  "label",
                            "window",     "stage",       "event",    "summary",     "record",
                            "errors",     "series",      "abort",    "after_abort", "scan",
                            "outcome",    "steady_test", "batches",  "blocks"};
  auto is_keyword = [&](const char *s) {
    for (const char *kw : keywords)
      if (strcmp(s, kw) == 0) return true;
    return false;
  };

  struct PendingSteady {
    std::string name;
    int relative;
    double tol;
    int near = 0;
    double target = 0.0;
  };
  std::vector<PendingSteady> pending;
  struct PendingAbort {
    std::string label, name;
    int op;
    double x;
    int relmax;
  };
  std::vector<PendingAbort> pending_aborts;
  std::string target_name;

  int iarg = 3;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw == "sample") {
      need(iarg, 1, "sample");
      sample_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (sample_every < 1)
        error->all(FLERR, "fix flow/control: sample = {}: must be >= 1 step", sample_every);
      iarg += 2;
    } else if (kw == "block") {
      need(iarg, 1, "block");
      block_steps = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (block_steps < 1)
        error->all(FLERR, "fix flow/control: block = {}: must be >= 1 step", block_steps);
      iarg += 2;
    } else if (kw == "progress") {
      need(iarg, 1, "progress");
      if (!utils::strmatch(arg[iarg + 1], "^v_"))
        error->all(FLERR,
                   "fix flow/control: progress {}: expected v_name (an equal-style variable)",
                   arg[iarg + 1]);
      progress_name = arg[iarg + 1] + 2;
      iarg += 2;
    } else if (kw == "value") {
      need(iarg, 2, "value");
      Value v;
      v.name = arg[iarg + 1];
      for (const auto &other : values)
        if (other.name == v.name)
          error->all(FLERR, "fix flow/control: value {} defined twice", v.name);
      v.a = parse_series(arg[iarg + 2]);
      v.b = -1;
      v.q = 0.0;
      iarg += 3;
      if (iarg < narg && utils::strmatch(arg[iarg], "^v_")) {
        need(iarg - 1, 2, "value NAME v_a v_b");
        v.b = parse_series(arg[iarg]);
        v.q = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        iarg += 2;
      }
      if (iarg < narg && strcmp(arg[iarg], "control") == 0) {
        need(iarg, 2, "value NAME ... control v_c c0");
        v.c = parse_series(arg[iarg + 1]);
        v.c0 = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        if (v.c == v.a || v.c == v.b)
          error->all(
              FLERR,
              "fix flow/control: value {}: the control variable {} is one of the value's own",
              v.name, arg[iarg + 1]);
        iarg += 3;
      }
      values.push_back(v);
    } else if (kw == "steady") {
      need(iarg, 3, "steady");
      PendingSteady s;
      s.name = arg[iarg + 1];
      const std::string mode = arg[iarg + 2];
      if (mode != "abs" && mode != "rel" && mode != "near")
        error->all(FLERR, "fix flow/control: steady {} {}: accepted abs, rel, near", s.name, mode);
      s.relative = (mode == "rel");
      if (mode == "near") {    // steady NAME near X TOL
        need(iarg, 4, "steady NAME near");
        s.near = 1;
        s.target = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
        ++iarg;
      }
      s.tol = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      if (s.tol < 0.0)
        error->all(FLERR, "fix flow/control: steady {} tolerance = {}: must be >= 0", s.name,
                   s.tol);
      pending.push_back(s);
      iarg += 4;
    } else if (kw == "production") {
      need(iarg, 2, "production");
      min_production = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      max_production = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      positive("production MIN", min_production);
      if (max_production < min_production)
        error->all(FLERR, "fix flow/control: production MAX = {}: must be >= MIN = {}",
                   max_production, min_production);
      iarg += 3;
    } else if (kw == "transient") {
      need(iarg, 1, "transient");
      max_transient = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      positive("transient", max_transient);
      iarg += 2;
    } else if (kw == "target") {
      need(iarg, 2, "target");
      target_name = arg[iarg + 1];
      target_err = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (target_err < 0.0)
        error->all(FLERR, "fix flow/control: target {} error = {}: must be >= 0 (0: no target)",
                   target_name, target_err);
      iarg += 3;
    } else if (kw == "checkpoint") {
      need(iarg, 1, "checkpoint");
      checkpoint_every = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (checkpoint_every < 0.0)
        error->all(FLERR, "fix flow/control: checkpoint = {}: must be >= 0 (0: none)",
                   checkpoint_every);
      iarg += 2;
    } else if (kw == "label") {
      need(iarg, 1, "label");
      progress_label = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "window") {
      need(iarg, 1, "window");
      window_c = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (window_c < 1.0)
        error->all(FLERR, "fix flow/control: window = {}: must be >= 1", window_c);
      iarg += 2;
    } else if (kw == "errors") {
      need(iarg, 1, "errors");
      const std::string m = arg[iarg + 1];
      if (m == "autocorr")
        error_method = ERR_AUTOCORR;
      else if (m == "blocking")
        error_method = ERR_BLOCKING;
      else if (m == "batch")
        error_method = ERR_BATCH;
      else if (m == "ar1")
        error_method = ERR_AR1;
      else if (m == "max")
        error_method = ERR_MAX;
      else
        error->all(FLERR,
                   "fix flow/control: errors {}: accepted autocorr, blocking, batch, ar1, max", m);
      iarg += 2;
    } else if (kw == "batches") {
      need(iarg, 1, "batches");
      nbatches = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (nbatches < 4) error->all(FLERR, "fix flow/control: batches = {}: must be >= 4", nbatches);
      iarg += 2;
    } else if (kw == "series") {
      need(iarg, 1, "series");
      series_file = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "blocks") {
      need(iarg, 1, "blocks");
      blocks_file = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "stage") {
      need(iarg, 1, "stage");
      stage_var = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "event") {
      need(iarg, 1, "event");
      event_var = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "summary") {
      need(iarg, 1, "summary");
      summary_file = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "abort") {
      need(iarg, 4, "abort");
      PendingAbort a;
      a.label = arg[iarg + 1];
      a.name = arg[iarg + 2];
      const std::string op = arg[iarg + 3];
      if (a.label == "steady" || a.label == "unsteady" || a.label == "none")
        error->all(FLERR,
                   "fix flow/control: abort {}: the label must not be steady, unsteady or none "
                   "(outcomes of their own)",
                   a.label);
      if (op == "<")
        a.op = ABORT_LT;
      else if (op == ">")
        a.op = ABORT_GT;
      else if (op == "rising")
        a.op = ABORT_RISING;
      else if (op == "falling")
        a.op = ABORT_FALLING;
      else
        error->all(FLERR, "fix flow/control: abort {} {} {}: accepted <, >, rising, falling",
                   a.label, a.name, op);
      a.x = utils::numeric(FLERR, arg[iarg + 4], false, lmp);
      if ((a.op == ABORT_RISING || a.op == ABORT_FALLING) && a.x < 0.0)
        error->all(FLERR, "fix flow/control: abort {} {} {} {}: the tolerance must be >= 0",
                   a.label, a.name, op, a.x);
      a.relmax = 0;
      iarg += 5;
      if (iarg < narg && strcmp(arg[iarg], "max") == 0) {
        if (a.op != ABORT_LT && a.op != ABORT_GT)
          error->all(FLERR, "fix flow/control: abort {} {} {}: max applies to < and > only",
                     a.label, a.name, op);
        a.relmax = 1;
        ++iarg;
      }
      pending_aborts.push_back(a);
    } else if (kw == "steady_test") {
      need(iarg, 2, "steady_test");
      const std::string how = arg[iarg + 1];
      if (how != "halves" && how != "trend")
        error->all(FLERR, "fix flow/control: steady_test {}: accepted halves, trend", how);
      steady_trend = how == "trend";
      steady_blocks = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
      if (!steady_trend && (steady_blocks < 4 || steady_blocks % 2))
        error->all(FLERR, "fix flow/control: steady_test halves {}: an even number of blocks >= 4",
                   steady_blocks);
      if (steady_trend && steady_blocks < 4)
        error->all(FLERR, "fix flow/control: steady_test trend {}: 4 blocks or more",
                   steady_blocks);
      iarg += 3;
    } else if (kw == "after_abort") {
      need(iarg, 1, "after_abort");
      after_abort = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (after_abort < 0.0)
        error->all(FLERR, "fix flow/control: after_abort = {}: must be >= 0 (0: none)",
                   after_abort);
      iarg += 2;
    } else if (kw == "scan") {
      need(iarg, 1, "scan");
      max_scan = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (max_scan < 0.0)
        error->all(FLERR, "fix flow/control: scan = {}: must be >= 0 (0: none)", max_scan);
      iarg += 2;
    } else if (kw == "outcome") {
      need(iarg, 1, "outcome");
      outcome_var = arg[iarg + 1];
      iarg += 2;
    } else if (kw == "record") {
      ++iarg;
      while (iarg < narg && !is_keyword(arg[iarg])) records.emplace_back(arg[iarg++]);
    } else
      error->all(FLERR, "fix flow/control: unknown keyword {}", kw);
  }

  if (sample_every == 0 || block_steps == 0 || progress_name.empty() || values.empty())
    error->all(FLERR,
               "fix flow/control: sample, block, progress and at least one value are required");
  if (block_steps % sample_every)
    error->all(FLERR, "fix flow/control: block = {} steps must be a multiple of sample = {}",
               block_steps, sample_every);
  for (const auto &s : pending)
    steadies.push_back({value_index(s.name), s.relative, s.tol, s.near, s.target});
  for (const auto &a : pending_aborts)
    aborts.push_back({a.label, value_index(a.name), a.op, a.x, a.relmax});
  bool level_abort = false;    // < or >: the conditions checked in the scan
  for (const auto &a : aborts) level_abort = level_abort || a.op == ABORT_LT || a.op == ABORT_GT;
  if (max_scan > 0.0 && !level_abort)
    error->all(FLERR,
               "fix flow/control: scan {} needs an abort condition (< or >) to end it before "
               "its maximum",
               max_scan);
  if (!target_name.empty() && target_err > 0.0) target_value = value_index(target_name);

  nevery = 1;
  global_freq = 1;
  vector_flag = 1;
  size_vector = NOUT + static_cast<int>(values.size());
  extvector = 0;
  restart_global = 1;

  origin = update->ntimestep;
  next_sample = origin + sample_every;
  block_sum.assign(series.size(), 0.0);
  total_sum.assign(series.size(), 0.0);
  bin_acc.assign(series.size(), 0.0);
  value_max.assign(values.size(), NaN);
  for (const auto &r : records) record_values.push_back(record_key(r) + "=" + record_text(r));

  set_string(stage_var, "transient");
  set_string(event_var, "none");
  set_string(outcome_var, "none");

  // a record under a key of the fix's own would make a JSON object with a
  // key twice: refused now rather than at the end of the run
  summary_items({});
}

/* ---------------------------------------------------------------------- */

int FixFlowControl::parse_series(const std::string &ref)
{
  if (!utils::strmatch(ref, "^v_"))
    error->all(FLERR, "fix flow/control: {}: expected v_name (an equal-style variable)", ref);
  const std::string name = ref.substr(2);
  for (size_t k = 0; k < series.size(); ++k)
    if (series[k] == name) return static_cast<int>(k);
  series.push_back(name);
  return static_cast<int>(series.size()) - 1;
}

int FixFlowControl::setmask()
{
  return END_OF_STEP;
}

void FixFlowControl::init()
{
  ivar.clear();
  for (const auto &name : series) {
    int k = input->variable->find(name.c_str());
    if (k < 0) error->all(FLERR, "fix flow/control: variable {} does not exist", name);
    if (!input->variable->equalstyle(k))
      error->all(FLERR, "fix flow/control: variable {} is not equal-style", name);
    ivar.push_back(k);
  }
  iprogress = input->variable->find(progress_name.c_str());
  if (iprogress < 0 || !input->variable->equalstyle(iprogress))
    error->all(FLERR, "fix flow/control: progress variable {} does not exist or is not equal-style",
               progress_name);
  if (next_sample <= update->ntimestep)
    error->all(FLERR,
               "fix flow/control: the next sample (step {}) is not after step {}: the "
               "state does not belong to this run",
               next_sample, update->ntimestep);
  // computes the variables use must be current at the sampling steps
  modify->addstep_compute_all(next_sample);
}

void FixFlowControl::setup(int)
{
  // the stage starts at the first run (not at the fix's definition, where a
  // variable may not be evaluable yet); a restored state has started
  if (!started) {
    stage_start = last_checkpoint = progress();
    started = 1;
  }
  if (!blocks_file.empty() && !blocks_ready) {
    const double p = progress();    // on all ranks: the variable may need them
    if (comm->me == 0) start_blocks_file(p);
    blocks_ready = true;
  }
  set_string(event_var, "none");
  wall_mark = platform::walltime();
  halted = false;
  if (stage == DONE && comm->me == 0)
    error->warning(FLERR,
                   "fix flow/control: the production is complete; this run adds nothing to it");
}

double FixFlowControl::progress() const
{
  return input->variable->compute_equal(iprogress);
}

void FixFlowControl::set_string(const std::string &name, const std::string &text)
{
  if (input->variable->set_string(name.c_str(), text.c_str()) < 0)
    input->variable->set(name + " string " + text);
}

/* ---------------------------------------------------------------------- */

void FixFlowControl::end_of_step()
{
  if (update->ntimestep != next_sample) return;
  if (stage == DONE) {    // the statistics are complete: runs after the end add nothing
    next_sample += sample_every;
    return;
  }
  sample();
  next_sample += sample_every;
  modify->addstep_compute(next_sample);
  if (block_samples * sample_every == block_steps) end_block();
}

void FixFlowControl::sample()
{
  modify->clearstep_compute();
  std::vector<double> x(series.size());
  for (size_t k = 0; k < series.size(); ++k) x[k] = input->variable->compute_equal(ivar[k]);
  for (size_t k = 0; k < series.size(); ++k) block_sum[k] += x[k];
  ++block_samples;
  if (stage != PRODUCTION) return;
  for (size_t k = 0; k < series.size(); ++k) {
    total_sum[k] += x[k];
    bin_acc[k] += x[k];
  }
  ++total_samples;
  if (++bin_fill == bin_size) {
    for (size_t k = 0; k < series.size(); ++k) {
      bins.push_back(bin_acc[k] / bin_size);
      bin_acc[k] = 0.0;
    }
    bin_fill = 0;
    if (++nbins == maxbins) merge_bins();
  }
}

// pairs of bins -> one bin of twice the length (memory stays O(maxbins))
void FixFlowControl::merge_bins()
{
  const size_t ns = series.size();
  for (int j = 0; j < nbins / 2; ++j)
    for (size_t k = 0; k < ns; ++k)
      bins[j * ns + k] = 0.5 * (bins[2 * j * ns + k] + bins[(2 * j + 1) * ns + k]);
  nbins /= 2;
  bins.resize(nbins * ns);
  bin_size *= 2;
  // the partial bin keeps its sums; it now needs twice the samples
}

double FixFlowControl::block_value(const Value &v, const std::vector<double> &sums, int count) const
{
  const double a = sums[v.a] / count;
  if (v.b < 0) return a;
  const double b = sums[v.b] / count;
  if (b <= 0.0 && v.q != std::floor(v.q)) return NaN;
  if (b == 0.0 && v.q < 0) return NaN;
  return a * std::pow(b, v.q);
}

/* ----------------------------------------------------------------------
   mean and standard error of value k over the production: the error of
   the mean of the series u_i = B^q a_i + q A B^(q-1) b_i of the bins (the
   linearisation of <a><b>^q about the production means A, B), from
   Sokal's autocorrelation window, from automated blocking, or the larger
   of the two (keyword errors; flow_statistics.h)
------------------------------------------------------------------------- */

FixFlowControl::Estimate FixFlowControl::estimate(int k) const
{
  Estimate e{NaN, NaN, NaN, NaN, NaN, NaN, NaN, NaN, NaN, ""};
  const Value &v = values[k];
  if (total_samples == 0) {
    e.why = "no production samples";
    return e;
  }
  const double A = total_sum[v.a] / total_samples;
  const double B = v.b >= 0 ? total_sum[v.b] / total_samples : 1.0;
  if (v.b >= 0 && ((B <= 0.0 && v.q != std::floor(v.q)) || (B == 0.0 && v.q < 0))) {
    e.why =
        fmt::format("the production mean of {} is {}: {} is not defined", series[v.b], B, v.name);
    return e;
  }
  e.mean = v.b >= 0 ? A * std::pow(B, v.q) : A;
  e.plain = e.mean;
  const int nblocks = static_cast<int>(history.size());
  if (stage == TRANSIENT || nblocks < MIN_BLOCKS_FOR_ERROR) {
    e.why = fmt::format("a production of {} block(s) gives no error estimate (>= {} needed)",
                        nblocks, MIN_BLOCKS_FOR_ERROR);
    return e;
  }
  const size_t ns = series.size();
  const int N = nbins;
  std::vector<double> u(N);
  const double ca = v.b >= 0 ? std::pow(B, v.q) : 1.0;
  const double cb = v.b >= 0 ? v.q * A * std::pow(B, v.q - 1.0) : 0.0;
  for (int i = 0; i < N; ++i)
    u[i] = ca * bins[i * ns + v.a] + (v.b >= 0 ? cb * bins[i * ns + v.b] : 0.0);
  if (v.c >= 0) control_variate(v, u, e);
  const auto sokal = FlowStatistics::autocorrelation_window(u, window_c);
  const auto blocking = FlowStatistics::automated_blocking(u);
  const auto batch = FlowStatistics::batch_means(u, nbatches);
  const auto ar1 = FlowStatistics::ar1_batch_means(u, nbatches);
  e.err_autocorr = sokal.err;
  e.err_blocking = blocking.err;
  e.err_batch = batch.err;
  e.err_ar1 = ar1.err;
  e.batch_rho = FlowStatistics::batch_lag1_correlation(u, nbatches);
  const FlowStatistics::MeanError *use = error_method == ERR_AUTOCORR ? &sokal
      : error_method == ERR_BLOCKING                                  ? &blocking
      : error_method == ERR_BATCH                                     ? &batch
                                                                      : &ar1;
  if (error_method == ERR_MAX) {
    // the largest of those available; the others' reasons are noted.  Plain
    // batch means are not among them: the AR(1) correction never lowers them
    use = nullptr;
    std::string missing;
    const std::pair<const char *, const FlowStatistics::MeanError *> all[] = {
        {"autocorrelation window", &sokal},
        {"automated blocking", &blocking},
        {"AR(1) batch means", &ar1}};
    for (const auto &m : all) {
      if (!std::isfinite(m.second->err)) {
        missing += fmt::format("{}{}: {}", missing.empty() ? "" : "; ", m.first, m.second->why);
        continue;
      }
      if (!use || m.second->err > use->err) use = m.second;
    }
    e.why = missing;
    if (!use) return e;
  }
  if (!std::isfinite(use->err)) {
    e.why = use->why;
    return e;
  }
  e.err = use->err;
  e.tau = use->tau * bin_size;    // in samples
  e.neff = N / use->tau;
  return e;
}

// the largest standard error of the mean of a series of bins among the
// estimators of errors max (NaN: none available)
double FixFlowControl::largest_error(const std::vector<double> &x) const
{
  double err = NaN;
  for (double e : {FlowStatistics::autocorrelation_window(x, window_c).err,
                   FlowStatistics::automated_blocking(x).err,
                   FlowStatistics::ar1_batch_means(x, nbatches).err})
    if (std::isfinite(e) && !(e <= err)) err = e;
  return err;
}

/* ----------------------------------------------------------------------
   control variate (e.g. Nelson, Management Science 36, 1990): c has the
   exact steady mean c0 -- the cell's measured pressure over the imposed
   one, since dH/dt = (P0 - P) L / gp keeps the integral of P0 - P bounded
   (section 3.1: steady state is <P0> = P).  The fluctuations of mu* that
   follow those of the pressure average out faster than 1/sqrt(T) and fool
   the correlation-time estimators (the replicas of docs/reproduction.md);
   the estimate x - beta (<c> - c0), beta the regression coefficient of the
   linearised series u on c over the bins, removes them, and its error is
   that of the series u - beta c.
   The correction holds only if the production's <c> is c0 within its
   noise: a cell whose box was still closing (stiff grains, <P0>/P = 0.4)
   would get x moved by beta (<c> - c0), far outside any error bar.  When
   <c> is further from c0 than CONTROL_TOL c0 plus three standard errors of
   <c> (the largest of the estimators' for the series of c), the control is
   not used (the plain estimate, beta 0) and control_off says why.
------------------------------------------------------------------------- */

void FixFlowControl::control_variate(const Value &v, std::vector<double> &u, Estimate &e) const
{
  const size_t ns = series.size();
  const int N = static_cast<int>(u.size());
  double um = 0.0, cm = 0.0;
  for (int i = 0; i < N; ++i) {
    um += u[i];
    cm += bins[i * ns + v.c];
  }
  um /= N;
  cm /= N;
  double cov = 0.0, var = 0.0;
  for (int i = 0; i < N; ++i) {
    const double dc = bins[i * ns + v.c] - cm;
    cov += (u[i] - um) * dc;
    var += dc * dc;
  }
  if (!(var > 0.0)) return;    // a constant control: nothing to remove
  const double cbar = total_sum[v.c] / total_samples;
  std::vector<double> c(N);
  for (int i = 0; i < N; ++i) c[i] = bins[i * ns + v.c];
  double se = largest_error(c);    // a slow mode of c makes <c> - c0 large and its error too
  if (!std::isfinite(se)) se = std::sqrt(var / (N - 1) / N);
  if (std::fabs(cbar - v.c0) > CONTROL_TOL * std::fabs(v.c0) + 3.0 * se) {
    e.control_off = fmt::format("the production mean of {} is {:.4g} +- {:.2g}, not {} (the flow "
                                "is not in the steady state the control assumes)",
                                series[v.c], cbar, se, v.c0);
    return;
  }
  e.beta = cov / var;
  for (int i = 0; i < N; ++i) u[i] -= e.beta * (bins[i * ns + v.c] - cm);
  e.mean -= e.beta * (total_sum[v.c] / total_samples - v.c0);
}

/* ---------------------------------------------------------------------- */

bool FixFlowControl::steady_now() const
{
  const size_t nb = history.size();
  if (nb < static_cast<size_t>(steady_blocks)) return false;
  for (const auto &s : steadies) {
    if (s.near) {
      if (!near_target(s)) return false;
      continue;
    }
    if (!steady_trend && steady_blocks == 4) {
      // the four-block test of the first version, operation for operation
      const double m1 = history[nb - 1][s.value], m2 = history[nb - 2][s.value];
      const double m3 = history[nb - 3][s.value], m4 = history[nb - 4][s.value];
      if (!std::isfinite(m1 + m2 + m3 + m4)) return false;
      const double change = std::fabs(m1 + m2 - m3 - m4) / 2.0;
      // the block scatter of the quieter window, so that a decaying transient
      // inside the older window does not pass for noise
      const double scatter = std::min(std::fabs(m1 - m2), std::fabs(m3 - m4)) / std::sqrt(2.0);
      const double tol = s.relative ? s.tol * std::fabs(m1 + m2) / 2.0 : s.tol;
      if (change > tol + 2.0 * scatter) return false;
      continue;
    }
    double change, noise, mean;
    if (!window_change(s.value, change, noise, mean)) return false;
    const double tol = s.relative ? s.tol * std::fabs(mean) : s.tol;
    if (std::fabs(change) > tol + noise) return false;
  }
  return true;
}

/* ----------------------------------------------------------------------
   steady NAME near X TOL: the mean of the last steady_blocks block values
   is within TOL plus twice its standard error (from their scatter) of X.
   A level test where the flow has a known steady value: the cell's
   pressure ratio P0/P, exactly 1 once the box no longer moves on average
   (dH/dt = (P0 - P) L / gp, section 3.1); a change test does not see a box
   still closing slowly at a constant rate (stiff grains: g_p ~ sqrt(k_n)).
------------------------------------------------------------------------- */

bool FixFlowControl::near_target(const Steady &s) const
{
  const int N = steady_blocks;
  const size_t nb = history.size();
  if (nb < static_cast<size_t>(N)) return false;
  double mean = 0.0;
  for (size_t i = nb - N; i < nb; ++i) mean += history[i][s.value];
  mean /= N;
  double var = 0.0;
  for (size_t i = nb - N; i < nb; ++i) {
    const double d = history[i][s.value] - mean;
    var += d * d;
  }
  const double se = std::sqrt(var / (N - 1) / N);
  if (!std::isfinite(mean + se)) return false;
  return std::fabs(mean - s.target) <= s.tol + 2.0 * se;
}

/* ----------------------------------------------------------------------
   the change of value k across the last steady_blocks blocks (new minus
   old), twice its standard error from the block scatter, and the mean the
   relative tolerances refer to:
   halves: the means of the newer and the older half; the error of their
   difference from the sample deviation of the quieter half (so that a
   decaying transient inside the older half does not pass for noise); the
   mean of the newer half;
   trend: the least-squares slope b over the window times its length N; the
   error from the scatter about the line, 2 N sqrt(s^2/Sxx) with s^2 the
   residual variance (N - 2 degrees of freedom); the mean of the window.
   false: a block value is not finite.
------------------------------------------------------------------------- */

bool FixFlowControl::window_change(int k, double &change, double &noise, double &mean) const
{
  const int N = steady_blocks;
  const size_t nb = history.size();
  if (nb < static_cast<size_t>(N)) return false;
  std::vector<double> y(N);    // oldest first
  for (int i = 0; i < N; ++i) {
    y[i] = history[nb - N + i][k];
    if (!std::isfinite(y[i])) return false;
  }
  if (!steady_trend) {
    const int h = N / 2;
    double so = 0.0, sn = 0.0;
    for (int i = 0; i < h; ++i) {
      so += y[i];
      sn += y[h + i];
    }
    const double mo = so / h, mn = sn / h;
    double vo = 0.0, vn = 0.0;
    for (int i = 0; i < h; ++i) {
      vo += (y[i] - mo) * (y[i] - mo);
      vn += (y[h + i] - mn) * (y[h + i] - mn);
    }
    const double squiet = std::sqrt(std::min(vo, vn) / (h - 1));
    change = mn - mo;
    noise = 2.0 * std::sqrt(2.0) * squiet / std::sqrt(static_cast<double>(h));
    mean = mn;
  } else {
    double sy = 0.0;
    for (double v : y) sy += v;
    const double ybar = sy / N, xbar = 0.5 * (N - 1);
    const double sxx = N * (static_cast<double>(N) * N - 1.0) / 12.0;
    double sxy = 0.0, syy = 0.0;
    for (int i = 0; i < N; ++i) {
      sxy += (i - xbar) * (y[i] - ybar);
      syy += (y[i] - ybar) * (y[i] - ybar);
    }
    const double b = sxy / sxx;
    const double s2 = std::max(0.0, syy - b * b * sxx) / (N - 2);
    change = b * N;
    noise = 2.0 * N * std::sqrt(s2 / sxx);
    mean = ybar;
  }
  return true;
}

bool FixFlowControl::production_done(int &rule) const
{
  const double done = progress() - stage_start;
  // the production after an abort in the transient: a fixed length
  if (abort_fired >= 0) {
    if (done >= after_abort - 1e-9 * std::max(1.0, after_abort)) {
      rule = RULE_ABORT;
      return true;
    }
    return false;
  }
  const double eps = 1e-9 * std::max(1.0, max_production);
  if (done >= max_production - eps) {
    rule = RULE_MAX;
    return true;
  }
  if (done < min_production - eps) return false;
  if (target_value < 0) {
    rule = RULE_MIN;
    return true;
  }
  const Estimate e = estimate(target_value);
  if (std::isfinite(e.err) && e.err <= target_err * std::fabs(e.mean)) {
    rule = RULE_TARGET;
    return true;
  }
  return false;
}

/* ----------------------------------------------------------------------
   abort conditions on the block values `row` of the block just ended:
   trends = false: < and > (x, or x times the largest earlier block value;
   with max, not before there is an earlier block); trends = true: rising
   and falling over the last four blocks of the transient (the mirror of
   the steady test: a change beyond tol |mean| plus twice the block
   scatter).  Returns the index of the first condition that holds (-1:
   none), its block value and threshold in abort_value, abort_threshold.
------------------------------------------------------------------------- */

int FixFlowControl::check_aborts(const std::vector<double> &row, bool trends)
{
  for (size_t j = 0; j < aborts.size(); ++j) {
    const Abort &a = aborts[j];
    const bool trend = a.op == ABORT_RISING || a.op == ABORT_FALLING;
    if (trend != trends) continue;
    if (!trend) {
      const double x = row[a.value];
      if (!std::isfinite(x)) continue;
      double threshold = a.x;
      if (a.relmax) {
        if (!std::isfinite(value_max[a.value])) continue;
        threshold = a.x * value_max[a.value];
      }
      if ((a.op == ABORT_LT && x < threshold) || (a.op == ABORT_GT && x > threshold)) {
        abort_value = x;
        abort_threshold = threshold;
        return static_cast<int>(j);
      }
    } else {
      double change, noise, mean;
      if (!window_change(a.value, change, noise, mean)) continue;
      const double threshold = a.x * std::fabs(mean) + noise;
      if ((a.op == ABORT_RISING && change > threshold) ||
          (a.op == ABORT_FALLING && -change > threshold)) {
        abort_value = change;
        abort_threshold = threshold;
        return static_cast<int>(j);
      }
    }
  }
  return -1;
}

void FixFlowControl::fire_abort(int j)
{
  abort_fired = j;
  abort_stage = stage;
  outcome_code = j;
  set_string(outcome_var, outcome_text());
  if (comm->me != 0) return;
  const Abort &a = aborts[j];
  const std::string &name = values[a.value].name;
  std::string how;
  if (a.op == ABORT_LT || a.op == ABORT_GT)
    how = fmt::format("{} = {:.4g} {} {:.4g}", name, abort_value, a.op == ABORT_LT ? "<" : ">",
                      abort_threshold) +
        (a.relmax ? fmt::format(" ({:g} x its largest block value {:.4g})", a.x, value_max[a.value])
                  : "");
  else
    how = fmt::format("{} {} by {:.4g} over the last two blocks (> {:.4g})", name,
                      a.op == ABORT_RISING ? "rose" : "fell", std::fabs(abort_value),
                      abort_threshold);
  utils::logmesg(lmp,
                 fmt::format("flow/control: abort {} in the {} after {} {:.4g}: {}\n", a.label,
                             stage_text(), progress_label, progress() - stage_start, how));
}

// the condition as text: "stopped: kinetic_energy < 0.001 max"
std::string FixFlowControl::abort_text(int j) const
{
  const Abort &a = aborts[j];
  const char *ops[] = {"<", ">", "rising", "falling"};
  return fmt::format("{}: {} {} {:g}{}", a.label, values[a.value].name, ops[a.op], a.x,
                     a.relmax ? " max" : "");
}

std::string FixFlowControl::rule_text(int code, const std::string &what) const
{
  switch (code) {
    case RULE_MAX:
      return "max_" + what;
    case RULE_MIN:
      return "min_" + what;
    case RULE_TARGET:
      return "target_err";
    case RULE_ABORT:
      return abort_fired >= 0 ? "abort " + abort_text(abort_fired) : std::string("abort");
  }
  return "";
}

std::string FixFlowControl::outcome_text() const
{
  if (outcome_code >= 0) return aborts[outcome_code].label;
  if (outcome_code == OUTCOME_STEADY) return "steady";
  if (outcome_code == OUTCOME_UNSTEADY) return "unsteady";
  return "none";
}

std::string FixFlowControl::stage_text() const
{
  switch (stage) {
    case TRANSIENT:
      return "transient";
    case PRODUCTION:
      return "production";
    case SCAN:
      return "scan";
  }
  return "done";
}

/* ---------------------------------------------------------------------- */

void FixFlowControl::end_block()
{
  std::vector<double> row(values.size());
  for (size_t k = 0; k < values.size(); ++k)
    row[k] = block_value(values[k], block_sum, block_samples);
  if (stage == SCAN)
    ++scan_blocks;    // the scan's blocks are not the production's
  else
    history.push_back(row);
  last_row = row;
  block_sum.assign(series.size(), 0.0);
  block_samples = 0;

  const double now = platform::walltime();
  (stage == TRANSIENT  ? wall_transient
       : stage == SCAN ? wall_scan
                       : wall_production) += now - wall_mark;
  wall_mark = now;

  // aborts: in the transient, in a production that does not follow one, in the scan
  int fired = -1;
  if (stage == TRANSIENT || stage == SCAN || (stage == PRODUCTION && abort_fired < 0))
    fired = check_aborts(row, false);

  // the decision at this block end, then its screen line, then the next stage
  const double p = progress();
  std::string event, note;
  int next = stage;
  bool steady = false;
  if (stage == TRANSIENT) {
    steady = fired < 0 && steady_now();
    const bool at_max = p - stage_start >= max_transient - 1e-9 * max_transient;
    if (fired < 0 && !steady && at_max) fired = check_aborts(row, true);
    if (fired >= 0 || steady || at_max) {
      if (fired >= 0) {
        fire_abort(fired);
        note = "abort " + aborts[fired].label;
      } else {
        outcome_code = steady ? OUTCOME_STEADY : OUTCOME_UNSTEADY;
        set_string(outcome_var, outcome_text());
        if (!steady && comm->me == 0)
          error->warning(FLERR,
                         "fix flow/control: no steady state after a transient of {} {}; the "
                         "production starts anyway",
                         p - stage_start, progress_label);
        note = steady ? "steady" : "no steady state";
      }
      if (fired >= 0 && !(after_abort > 0.0)) {
        stop_code = RULE_ABORT;
        production_length = 0.0;
        next = DONE;
        event = "done";
      } else {
        next = PRODUCTION;
        event = fired >= 0 ? "abort" : "steady";
      }
    }
  } else if (stage == PRODUCTION) {
    int rule = RULE_NONE;
    bool ended = false;
    if (fired >= 0) {
      fire_abort(fired);
      rule = RULE_ABORT;
      ended = true;
    } else
      ended = production_done(rule);
    if (ended) {
      stop_code = rule;
      production_length = p - stage_start;
      note = "stop: " + rule_text(rule, progress_label);
      // a scan starts from a steady flow: after a production that followed
      // a detected steady state and was not ended by an abort
      if (max_scan > 0.0 && steady_found && abort_fired < 0) {
        next = SCAN;
        event = "scan";
      } else {
        next = DONE;
        event = "done";
      }
    }
  } else if (stage == SCAN) {
    bool ended = false;
    if (fired >= 0) {
      fire_abort(fired);
      scan_stop_code = RULE_ABORT;
      ended = true;
    } else if (p - stage_start >= max_scan - 1e-9 * max_scan) {
      scan_stop_code = RULE_MAX;
      ended = true;
      if (comm->me == 0)
        error->warning(FLERR,
                       "fix flow/control: the scan reached its maximum {} {} without an abort "
                       "condition holding",
                       max_scan, progress_label);
    }
    if (ended) {
      scan_length = p - stage_start;
      note = "stop: " +
          (scan_stop_code == RULE_ABORT ? rule_text(RULE_ABORT, "") : "max_scan_" + progress_label);
      next = DONE;
      event = "done";
    }
  }
  print_block(note);
  if (!blocks_file.empty() && comm->me == 0) write_block_row(p, row, event);

  // the largest block values so far (after the checks: `max` compares with earlier blocks)
  for (size_t k = 0; k < values.size(); ++k)
    if (std::isfinite(row[k]) && !(row[k] <= value_max[k])) value_max[k] = row[k];

  if (stage == TRANSIENT && next != TRANSIENT) {
    steady_found = steady ? 1 : 0;
    time_to_steady = progress_transient_done = p - stage_start;
    history.clear();
  }
  if (next != stage) {
    stage = next;
    stage_start = p;
    if (stage == SCAN) scan_blocks = 0;
  }
  if (event == "done") finish();
  if (event.empty() && checkpoint_every > 0.0 &&
      p - last_checkpoint >= checkpoint_every * (1.0 - 1e-9))
    event = "checkpoint";
  if (!event.empty() && event != "done") last_checkpoint = p;
  if (!event.empty()) halt(event);
}

void FixFlowControl::halt(const std::string &event)
{
  set_string(stage_var, stage_text());
  set_string(event_var, event);
  halted = true;
  timer->force_timeout();
}

void FixFlowControl::post_run()
{
  if (halted) timer->reset_timeout();
  halted = false;
}

/* ---------------------------------------------------------------------- */

void FixFlowControl::update_eta()
{
  const double p = progress();
  const double spent = wall_transient + wall_production + wall_scan;
  const double in_stage = stage == DONE ? 0.0 : p - stage_start;
  const bool produced = (stage == SCAN || stage == DONE) && std::isfinite(production_length);
  const double covered = (stage != TRANSIENT ? progress_transient_done : 0.0) +
      (produced ? production_length : 0.0) + in_stage;
  if (!(covered > 0.0) || !(spent > 0.0)) {
    eta_seconds = NaN;
    return;
  }
  const double per = spent / covered;
  double left = 0.0;
  if (stage == TRANSIENT) {
    // at least the blocks the steady-state test still needs, then the minimum production
    const double per_block = (p - stage_start) / std::max<size_t>(1, history.size());
    left = std::max(0.0, steady_blocks - static_cast<double>(history.size())) * per_block +
        min_production;
  } else if (stage == PRODUCTION && abort_fired >= 0) {
    left = std::max(0.0, after_abort - in_stage);
  } else if (stage == PRODUCTION) {
    const double done = in_stage;
    double needed = min_production;
    if (target_value >= 0) {
      const Estimate e = estimate(target_value);
      if (std::isfinite(e.err) && e.mean != 0.0) {
        const double rel = e.err / std::fabs(e.mean);
        needed = std::max(needed, done * (rel / target_err) * (rel / target_err));
      } else
        needed = max_production;
    }
    needed = std::min(needed, max_production);
    left = std::max(0.0, needed - done);
  } else if (stage == SCAN) {
    left = std::max(0.0, max_scan - in_stage);    // an upper bound: an abort ends it earlier
  }
  eta_seconds = left * per;
}

// one screen line per block, before the stage changes; note: the decision
// taken at this block end (steady, abort ..., stop: ...)
void FixFlowControl::print_block(const std::string &note)
{
  update_eta();
  if (comm->me != 0) return;
  const size_t nb = stage == SCAN ? scan_blocks : history.size();
  const double p = progress() - stage_start;
  // the first two values and those of the abort conditions
  std::vector<int> shown;
  for (size_t k = 0; k < values.size() && k < 2; ++k) shown.push_back(static_cast<int>(k));
  for (const auto &a : aborts)
    if (std::find(shown.begin(), shown.end(), a.value) == shown.end()) shown.push_back(a.value);
  std::string line;
  if (stage == TRANSIENT) {
    line = fmt::format("flow/control: transient block {}, {} {:.3g} (max {:.3g})", nb,
                       progress_label, p, max_transient);
    for (int k : shown) line += fmt::format("  {} = {:.4g}", values[k].name, last_row[k]);
    line += fmt::format("  steady = {}", steady_now() ? 1 : 0);
  } else if (stage == SCAN) {
    line = fmt::format("flow/control: scan block {}, {} {:.3g} (max {:.3g})", nb, progress_label, p,
                       max_scan);
    for (int k : shown) line += fmt::format("  {} = {:.4g}", values[k].name, last_row[k]);
  } else {
    const bool fixed = abort_fired >= 0;    // the production after an abort
    line = fmt::format("flow/control: production block {}, {} {:.3g} of {:.3g}..{:.3g}", nb,
                       progress_label, p, fixed ? after_abort : min_production,
                       fixed ? after_abort : max_production);
    for (size_t k = 0; k < values.size() && k < 2; ++k) {
      const Estimate e = estimate(static_cast<int>(k));
      line += fmt::format("  {} = {:.4g} +- {}", values[k].name, e.mean,
                          std::isfinite(e.err) ? fmt::format("{:.2g}", e.err) : std::string("n/a"));
    }
    for (int k : shown)
      if (k >= 2) line += fmt::format("  {} (block) = {:.4g}", values[k].name, last_row[k]);
    if (target_value >= 0 && !fixed) {
      const Estimate e = estimate(target_value);
      line += fmt::format("  {} rel err {} (target {:.3g})", values[target_value].name,
                          std::isfinite(e.err) && e.mean != 0.0
                              ? fmt::format("{:.3g}", e.err / std::fabs(e.mean))
                              : std::string("n/a"),
                          target_err);
    }
  }
  if (!note.empty())
    line += "  " + note;
  else
    line += (stage == TRANSIENT ? "  ETA >= " : "  ETA ") + hms(eta_seconds);
  utils::logmesg(lmp, line + "\n");
}

// value k now: its production mean once the production has samples, else
// the value of the last block (0 before the first)
double FixFlowControl::current_mean(int k) const
{
  const Value &v = values[k];
  if (total_samples > 0) {
    const double A = total_sum[v.a] / total_samples;
    if (v.b < 0) return A;
    const double B = total_sum[v.b] / total_samples;
    if ((B <= 0.0 && v.q != std::floor(v.q)) || (B == 0.0 && v.q < 0)) return NaN;
    return A * std::pow(B, v.q);
  }
  return last_row.empty() ? 0.0 : last_row[k];
}

double FixFlowControl::compute_vector(int n)
{
  switch (n) {
    case OUT_STAGE:
      return stage;
    case OUT_PROGRESS:
      return stage == DONE ? 0.0 : progress() - stage_start;
    case OUT_STAGE_PROGRESS:
      return stage == TRANSIENT ? progress() - stage_start : progress_transient_done;
    case OUT_ETA:
      return std::isfinite(eta_seconds) ? eta_seconds : -1.0;
    case OUT_BLOCKS:
      return static_cast<double>(stage == SCAN ? scan_blocks : history.size());
  }
  if (n >= NOUT && n < NOUT + static_cast<int>(values.size())) return current_mean(n - NOUT);
  return 0.0;
}

/* ----------------------------------------------------------------------
   fix_modify ID summary FILE [record ITEM ...]: write the summary now,
   with the record items of the fix command followed by these (evaluated
   now), for decks that add results computed after the stages (e.g. from
   depth profiles)
------------------------------------------------------------------------- */

int FixFlowControl::modify_param(int narg, char **arg)
{
  if (strcmp(arg[0], "summary") != 0) return 0;
  if (narg < 2)
    error->all(FLERR, "fix_modify {} summary: usage: fix_modify {} summary FILE [record ITEM ...]",
               id, id);
  std::vector<std::string> extra;
  if (narg > 2) {
    if (strcmp(arg[2], "record") != 0)
      error->all(FLERR, "fix_modify {} summary {}: expected record after the file name, got {}", id,
                 arg[1], arg[2]);
    for (int i = 3; i < narg; ++i) extra.emplace_back(arg[i]);
  }
  if (stage != DONE)
    error->all(FLERR,
               "fix_modify {} summary: the stages are not done (stage {}): write the summary "
               "after the event done",
               id, stage_text());
  write_json(arg[1], extra);
  return narg;
}

/* ---------------------------------------------------------------------- */

// a record item: NAME (the variable NAME), KEY:NAME (the variable NAME
// under the key KEY) or KEY=TEXT (the text itself)
std::string FixFlowControl::record_key(const std::string &item)
{
  const auto cut = item.find_first_of("=:");
  return cut == std::string::npos ? item : item.substr(0, cut);
}

std::string FixFlowControl::record_text(const std::string &item) const
{
  const auto cut = item.find_first_of("=:");
  if (cut != std::string::npos && item[cut] == '=') return item.substr(cut + 1);
  const std::string name = cut == std::string::npos ? item : item.substr(cut + 1);
  char *text = input->variable->retrieve(name.c_str());
  if (!text) error->all(FLERR, "fix flow/control: record {}: no variable {}", item, name);
  return text;
}

// the end of the stages: the summary on screen, and as JSON with `summary`
void FixFlowControl::finish()
{
  if (comm->me == 0)
    for (size_t k = 0; k < values.size(); ++k) {
      const Estimate e = estimate(static_cast<int>(k));
      if (!e.control_off.empty())
        error->warning(FLERR, "fix flow/control: {} without its control variate: {}",
                       values[k].name, e.control_off);
    }
  print_summary();
  if (comm->me == 0 && !series_file.empty()) write_series();
  if (!summary_file.empty()) write_json(summary_file, {});
}

void FixFlowControl::print_summary()
{
  std::vector<Estimate> est;
  for (size_t k = 0; k < values.size(); ++k) est.push_back(estimate(static_cast<int>(k)));
  if (comm->me != 0) return;
  std::string screen = fmt::format(
      "\n==================== flow/control summary ====================\n"
      " production {} = {:.4g} in {} blocks; stop rule: {}\n",
      progress_label, production_length, history.size(), rule_text(stop_code, progress_label));
  for (size_t k = 0; k < values.size(); ++k)
    screen += fmt::format(" {:<12} = {:.6g} +/- {}\n", values[k].name, est[k].mean,
                          std::isfinite(est[k].err) ? fmt::format("{:.3g}", est[k].err)
                                                    : "n/a (" + est[k].why + ")");
  screen += fmt::format(" transient {} = {:.4g} (steady state {})\n", progress_label,
                        time_to_steady, steady_found ? "detected" : "NOT detected");
  if (!aborts.empty() || outcome_code != OUTCOME_NONE)
    screen +=
        fmt::format(" outcome: {}{}\n", outcome_text(),
                    abort_fired >= 0 ? fmt::format(" (abort {} in the {})", abort_text(abort_fired),
                                                   abort_stage == SCAN             ? "scan"
                                                       : abort_stage == PRODUCTION ? "production"
                                                                                   : "transient")
                                     : std::string());
  if (max_scan > 0.0)
    screen += std::isfinite(scan_length)
        ? fmt::format(" scan {} = {:.4g} in {} blocks; stop rule: {}\n", progress_label,
                      scan_length, scan_blocks,
                      scan_stop_code == RULE_ABORT ? rule_text(RULE_ABORT, "")
                                                   : "max_scan_" + progress_label)
        : std::string(" scan: not run (it follows a steady production not ended by an abort)\n");
  screen += "==============================================================\n";
  utils::logmesg(lmp, screen);
}

// the entries of the summary, in order, as (key, JSON text); the records of
// the fix command, then `extra`; a key twice is an error
std::vector<std::pair<std::string, std::string>>
FixFlowControl::summary_items(const std::vector<std::string> &extra) const
{
  std::vector<Estimate> est;
  for (size_t k = 0; k < values.size(); ++k) est.push_back(estimate(static_cast<int>(k)));
  const double p = production_length;
  const size_t nb = history.size();
  const double step_progress = total_samples > 0 && std::isfinite(p)
      ? p / (static_cast<double>(total_samples) * sample_every)
      : NaN;
  const char *stage_names[] = {"transient", "production", "done", "scan"};

  std::vector<std::pair<std::string, std::string>> items;
  auto add = [&](const std::string &key, const std::string &json) {
    for (const auto &it : items)
      if (it.first == key)
        error->all(FLERR,
                   "fix flow/control: the summary has the key {} twice (a record, value or label "
                   "named like an entry of the fix's own?)",
                   key);
    items.emplace_back(key, json);
  };
  for (size_t k = 0; k < values.size(); ++k) {
    const auto &v = values[k];
    add(v.name, json_number(est[k].mean));
    add(v.name + "_err", json_number(est[k].err));
    if (!std::isfinite(est[k].err))
      add(v.name + "_err_reason", json_string(est[k].why));
    else if (!est[k].why.empty())
      add(v.name + "_err_note", json_string("not available: " + est[k].why));
    add(v.name + "_err_autocorr", json_number(est[k].err_autocorr));
    add(v.name + "_err_blocking", json_number(est[k].err_blocking));
    add(v.name + "_err_batch", json_number(est[k].err_batch));
    add(v.name + "_err_batch_ar1", json_number(est[k].err_ar1));
    add(v.name + "_batch_rho", json_number(est[k].batch_rho));
    add(v.name + "_tau_int", json_number(est[k].tau * sample_every * step_progress));
    add(v.name + "_n_eff", json_number(est[k].neff));
    if (v.c >= 0) {
      add(v.name + "_plain", json_number(est[k].plain));
      add(v.name + "_control_beta", json_number(est[k].beta));
      if (!est[k].control_off.empty())
        add(v.name + "_control_off", json_string(est[k].control_off));
    }
    // the block error of earlier versions (independent blocks assumed), for comparison
    double s = 0.0, s2 = 0.0;
    for (const auto &row : history) {
      s += row[k];
      s2 += row[k] * row[k];
    }
    const double var = nb > 1 ? std::max(0.0, s2 / nb - (s / nb) * (s / nb)) / (nb - 1) : NaN;
    add(v.name + "_block_err", json_number(std::sqrt(var)));
  }
  add("error_method",
      json_string(
          error_method == ERR_AUTOCORR
              ? fmt::format("integrated autocorrelation time, Sokal window c = {:g}", window_c)
              : error_method == ERR_BLOCKING ? std::string("automated blocking (Jonsson 2018)")
              : error_method == ERR_BATCH    ? fmt::format("batch means, {} batches", nbatches)
              : error_method == ERR_AR1
              ? fmt::format("batch means, {} batches, AR(1)-corrected", nbatches)
              : fmt::format("the largest of: integrated autocorrelation time (Sokal window c = "
                            "{:g}), automated blocking (Jonsson 2018), AR(1)-corrected batch "
                            "means ({} batches)",
                            window_c, nbatches)));
  add(progress_label, json_number(p));
  add("blocks", json_number(static_cast<double>(nb)));
  add("block_" + progress_label, json_number(nb > 0 ? p / nb : NaN));
  add("stop_rule",
      stop_code == RULE_NONE ? "null" : json_string(rule_text(stop_code, progress_label)));
  add("min_" + progress_label, json_number(min_production));
  add("max_" + progress_label, json_number(max_production));
  add("target_err", target_value >= 0 ? json_number(target_err) : "null");
  add("target", target_value >= 0 ? json_string(values[target_value].name) : "null");
  add("time_to_steady", json_number(time_to_steady));
  add("steady_detected", json_number(steady_found));
  add("outcome", json_string(outcome_text()));
  if (!aborts.empty()) {
    add("abort", abort_fired >= 0 ? json_string(aborts[abort_fired].label) : "null");
    add("abort_rule", abort_fired >= 0 ? json_string(abort_text(abort_fired)) : "null");
    add("abort_stage", abort_fired >= 0 ? json_string(stage_names[abort_stage]) : "null");
    add("abort_value", abort_fired >= 0 ? json_number(abort_value) : "null");
    add("abort_threshold", abort_fired >= 0 ? json_number(abort_threshold) : "null");
    add("after_abort", json_number(after_abort));
    // the largest block values that the max conditions compared with
    for (size_t k = 0; k < values.size(); ++k) {
      bool relmax = false;
      for (const auto &a : aborts) relmax = relmax || (a.relmax && a.value == static_cast<int>(k));
      if (relmax) add(values[k].name + "_max", json_number(value_max[k]));
    }
  }
  if (max_scan > 0.0) {
    add("scan_" + progress_label, json_number(scan_length));
    add("max_scan_" + progress_label, json_number(max_scan));
    add("scan_blocks", json_number(scan_blocks));
    add("scan_stop_rule",
        scan_stop_code == RULE_ABORT     ? json_string(rule_text(RULE_ABORT, ""))
            : scan_stop_code == RULE_MAX ? json_string("max_scan_" + progress_label)
                                         : "null");
  }
  add("steps", json_number(static_cast<double>(update->ntimestep)));
  add("production_steps", json_number(static_cast<double>(total_samples) * sample_every));
  add("timestep", json_number(update->dt));
  add("wall_transient", json_number(wall_transient));
  add("wall_production", json_number(wall_production));
  if (max_scan > 0.0) add("wall_scan", json_number(wall_scan));
  std::vector<std::string> all = records;
  all.insert(all.end(), extra.begin(), extra.end());
  for (const auto &r : all) {
    const std::string key = record_key(r);
    const std::string text = record_text(r);
    double x;
    if (text == "null")
      add(key, "null");
    else if (parse_number(text, x)) {
      add(key, json_number(x));
      if (!std::isfinite(x)) add(key + "_reason", json_string("not a finite number: " + text));
    } else
      add(key, json_string(text));
  }
  return items;
}

void FixFlowControl::write_json(const std::string &file, const std::vector<std::string> &extra)
{
  const auto items = summary_items(extra);    // on all ranks: variables may need them
  if (comm->me != 0) return;
  std::string out = "{\n";
  for (size_t k = 0; k < items.size(); ++k)
    out += "  " + json_string(items[k].first) + ": " + items[k].second +
        (k + 1 < items.size() ? ",\n" : "\n");
  out += "}\n";
  const std::string tmp = file + ".tmp";
  FILE *fp = fopen(tmp.c_str(), "w");
  if (!fp) error->one(FLERR, "fix flow/control: cannot write {}: {}", tmp, utils::getsyserror());
  fputs(out.c_str(), fp);
  fclose(fp);
  if (rename(tmp.c_str(), file.c_str()) != 0)
    error->one(FLERR, "fix flow/control: cannot rename {} to {}: {}", tmp, file,
               utils::getsyserror());
}

// the production's bins (one line per bin, one column per sampled variable),
// for estimators of one's own; rank 0 only
void FixFlowControl::write_series()
{
  FILE *fp = fopen(series_file.c_str(), "w");
  if (!fp)
    error->one(FLERR, "fix flow/control: cannot write {}: {}", series_file, utils::getsyserror());
  fmt::print(fp, "# fix flow/control {}: production bins of {} samples ({} steps each)\n# {}\n", id,
             bin_size, static_cast<bigint>(bin_size) * sample_every,
             utils::join_words(series, " "));
  const size_t ns = series.size();
  for (int i = 0; i < nbins; ++i) {
    std::string line;
    for (size_t k = 0; k < ns; ++k) line += (k ? " " : "") + json_number(bins[i * ns + k]);
    fmt::print(fp, "{}\n", line);
  }
  fclose(fp);
}

/* ----------------------------------------------------------------------
   restart: the whole state of the stages and of the production, so that
   a run resumed from a checkpoint continues the same statistics
------------------------------------------------------------------------- */

// the variables and values the state's sums belong to, as a number a restart
// file can hold exactly (FNV-1a, 52 bits)
double FixFlowControl::definition_fingerprint() const
{
  std::string text;
  for (const auto &name : series) text += name + ";";
  for (const auto &v : values)
    text += fmt::format("{}:{}:{}:{:.17g}:{}:{:.17g};", v.name, v.a, v.b, v.q, v.c, v.c0);
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 1099511628211ULL;
  }
  return static_cast<double>(h >> 12);
}

void FixFlowControl::write_restart(FILE *fp)
{
  std::vector<double> d;
  const size_t ns = series.size(), nv = values.size();
  d.push_back(RESTART_VERSION);
  d.push_back(ns);
  d.push_back(nv);
  d.push_back(definition_fingerprint());
  d.push_back(stage);
  d.push_back(started);
  d.push_back(origin);
  d.push_back(next_sample);
  d.push_back(block_samples);
  for (double x : block_sum) d.push_back(x);
  d.push_back(history.size());
  for (const auto &row : history)
    for (double x : row) d.push_back(x);
  d.push_back(stage_start);
  d.push_back(time_to_steady);
  d.push_back(steady_found);
  d.push_back(last_checkpoint);
  for (double x : total_sum) d.push_back(x);
  d.push_back(total_samples);
  d.push_back(bin_size);
  d.push_back(bin_fill);
  d.push_back(nbins);
  for (double x : bins) d.push_back(x);
  for (double x : bin_acc) d.push_back(x);
  d.push_back(wall_transient);
  d.push_back(wall_production);
  d.push_back(progress_transient_done);
  // version 3: the abort and scan state
  for (double x : value_max) d.push_back(x);
  d.push_back(last_row.size());
  for (double x : last_row) d.push_back(x);
  d.push_back(abort_fired);
  d.push_back(abort_stage);
  d.push_back(abort_value);
  d.push_back(abort_threshold);
  d.push_back(outcome_code);
  d.push_back(stop_code);
  d.push_back(production_length);
  d.push_back(scan_length);
  d.push_back(scan_blocks);
  d.push_back(scan_stop_code);
  d.push_back(wall_scan);
  std::string text;
  for (const auto &r : record_values) text += r + '\n';
  d.push_back(text.size());
  const int size = static_cast<int>(d.size() * sizeof(double) + text.size());
  if (comm->me == 0) {
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(d.data(), sizeof(double), d.size(), fp);
    fwrite(text.data(), 1, text.size(), fp);
  }
}

void FixFlowControl::restart(char *buf)
{
  auto *d = reinterpret_cast<double *>(buf);
  size_t i = 0;
  auto next = [&]() {
    return d[i++];
  };
  const int version = static_cast<int>(next());
  if (version < 2 || version > RESTART_VERSION)
    error->all(FLERR, "fix flow/control: the restart file holds a state of another version");
  const auto ns = static_cast<size_t>(next()), nv = static_cast<size_t>(next());
  if (ns != series.size() || nv != values.size())
    error->all(FLERR,
               "fix flow/control: the restart file's state has {} variables and {} values, "
               "this fix {} and {}: define the fix as in the run that wrote it",
               ns, nv, series.size(), values.size());
  if (version >= 4) {
    if (next() != definition_fingerprint())
      error->all(FLERR,
                 "fix flow/control: the restart file's fix was defined with other variables or "
                 "values (names, order, exponents, controls): define the fix as in the run that "
                 "wrote it");
  } else {
    // the decks of that version sampled the variables in another order
    for (const auto &v : values)
      if (v.c >= 0)
        error->all(FLERR,
                   "fix flow/control: the restart file was written by an earlier version "
                   "(state version {}) and this fix has a control variate (value {}): resume "
                   "with that version, or start the run afresh",
                   version, v.name);
  }
  stage = static_cast<int>(next());
  started = static_cast<int>(next());
  origin = static_cast<bigint>(next());
  next_sample = static_cast<bigint>(next());
  block_samples = static_cast<int>(next());
  for (auto &x : block_sum) x = next();
  const auto nh = static_cast<size_t>(next());
  history.assign(nh, std::vector<double>(nv));
  for (auto &row : history)
    for (auto &x : row) x = next();
  stage_start = next();
  time_to_steady = next();
  steady_found = static_cast<int>(next());
  last_checkpoint = next();
  for (auto &x : total_sum) x = next();
  total_samples = static_cast<bigint>(next());
  bin_size = static_cast<int>(next());
  bin_fill = static_cast<int>(next());
  nbins = static_cast<int>(next());
  bins.resize(static_cast<size_t>(nbins) * ns);
  for (auto &x : bins) x = next();
  for (auto &x : bin_acc) x = next();
  wall_transient = next();
  wall_production = next();
  progress_transient_done = next();
  if (version >= 3) {
    for (auto &x : value_max) x = next();
    last_row.assign(static_cast<size_t>(next()), 0.0);
    for (auto &x : last_row) x = next();
    abort_fired = static_cast<int>(next());
    abort_stage = static_cast<int>(next());
    abort_value = next();
    abort_threshold = next();
    outcome_code = static_cast<int>(next());
    stop_code = static_cast<int>(next());
    production_length = next();
    scan_length = next();
    scan_blocks = static_cast<int>(next());
    scan_stop_code = static_cast<int>(next());
    wall_scan = next();
    if (abort_fired >= static_cast<int>(aborts.size()) ||
        outcome_code >= static_cast<int>(aborts.size()))
      error->all(FLERR,
                 "fix flow/control: the restart file's state ended on abort condition {}, this "
                 "fix has {}: define the fix as in the run that wrote it",
                 std::max(abort_fired, outcome_code) + 1, aborts.size());
  } else if (stage != TRANSIENT) {    // a version-2 state: the steady state was found or not
    outcome_code = steady_found ? OUTCOME_STEADY : OUTCOME_UNSTEADY;
  }
  const auto ntext = static_cast<size_t>(next());
  const std::string text(buf + i * sizeof(double), ntext);

  // the parameters recorded by the run that wrote the state must be this run's
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t end = text.find('\n', pos);
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    const auto eq = line.find('=');
    const std::string key = line.substr(0, eq), old = line.substr(eq + 1);
    for (const auto &now : record_values) {
      if (now.substr(0, now.find('=')) != key) continue;
      const std::string cur = now.substr(now.find('=') + 1);
      double a, b;
      const bool same = (parse_number(old, a) && parse_number(cur, b)) ? a == b : old == cur;
      if (!same)
        error->all(FLERR,
                   "fix flow/control: the restart file was written with {} = {}, this run "
                   "has {} = {}: pass the same value to continue it",
                   key, old, key, cur);
    }
  }
  set_string(stage_var, stage_text());
  set_string(outcome_var, outcome_text());
  blocks_restored = true;
}

/* ----------------------------------------------------------------------
   the blocks file: one line per block of every stage, as the block ended
   (its stage, its number in the stage, the progress, every value's block
   mean, the event of the decision).  A state taken back from a restart file
   keeps the lines up to the progress it was written at and drops the later
   ones (written by the run that died after it), so that a resumed run's file
   is the uninterrupted run's; rank 0 only.
------------------------------------------------------------------------- */

void FixFlowControl::start_blocks_file(double p)
{
  std::string kept;
  if (blocks_restored) {
    FILE *in = fopen(blocks_file.c_str(), "r");
    if (in) {
      char buf[4096];
      std::string text;
      size_t n;
      while ((n = fread(buf, 1, sizeof(buf), in)) > 0) text.append(buf, n);
      fclose(in);
      const double limit = p + 1e-9 * std::max(1.0, std::fabs(p));
      size_t pos = 0;
      while (pos < text.size()) {
        size_t end = text.find('\n', pos);
        if (end == std::string::npos) break;    // a line cut short by the death of the run
        const std::string line = text.substr(pos, end + 1 - pos);
        pos = end + 1;
        if (line[0] == '#') continue;
        const auto words = utils::split_words(line);
        double q;
        if (words.size() > 2 && parse_number(words[2], q) && q <= limit) kept += line;
      }
    }
  }
  FILE *fp = fopen(blocks_file.c_str(), "w");
  if (!fp)
    error->one(FLERR, "fix flow/control: cannot write blocks {}: {}", blocks_file,
               utils::getsyserror());
  std::string names;
  for (const auto &v : values) names += " " + v.name;
  fmt::print(fp, "# fix flow/control {}: the block means ({} steps each) of every stage\n", id,
             block_steps);
  fmt::print(fp, "# stage block {}{} event\n", progress_label, names);
  fputs(kept.c_str(), fp);
  fclose(fp);
}

void FixFlowControl::write_block_row(double p, const std::vector<double> &row,
                                     const std::string &event)
{
  FILE *fp = fopen(blocks_file.c_str(), "a");
  if (!fp)
    error->one(FLERR, "fix flow/control: cannot write blocks {}: {}", blocks_file,
               utils::getsyserror());
  const size_t nb = stage == SCAN ? scan_blocks : history.size();
  std::string line = fmt::format("{} {} {}", stage_text(), nb, json_number(p));
  for (double x : row) line += " " + (std::isfinite(x) ? json_number(x) : std::string("nan"));
  fmt::print(fp, "{} {}\n", line, event.empty() ? "-" : event);
  fclose(fp);
}
