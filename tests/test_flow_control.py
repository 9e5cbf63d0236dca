# SPDX-License-Identifier: GPL-2.0-or-later
"""fix flow/control on a process with known statistics.

N non-interacting particles under fix langevin (damping time D, kT, mass m)
have a centre-of-mass velocity that is an Ornstein-Uhlenbeck process: mean
0, variance kT/(N m), autocorrelation exp(-t/D).  The mean of u = vcm + 1
over a production of duration T then has the standard error
sqrt(2 D kT / (N m T)) (for T >> D) and the integrated autocorrelation time
2 D: the fix's estimate must find both.  The same deck checks the stop
rules, the "n/a" of a one-block production, the JSON of recorded numbers
and the errors of bad arguments.  Synthetic series (functions of the step)
check the abort conditions, the production after an abort, the scan stage,
the steady tests and the summary written with fix_modify."""

from __future__ import annotations

import json
import math

import pytest

from conftest import run_lammps

N, KT, DAMP, DT = 100, 1.0, 0.5, 0.01


def ou_deck(production="200 200", extra="", seed=4321, steps=None):
    return f"""
units lj
atom_style atomic
dimension 3
boundary p p p
region box block 0 10 0 10 0 10
create_box 1 box
create_atoms 1 random {N} 12345 NULL
mass 1 1.0
pair_style zero 1.0
pair_coeff * *
neighbor 0.3 bin
velocity all create {KT} 777 dist gaussian
fix move all nve
fix bath all langevin {KT} {KT} {DAMP} {seed}
timestep {DT}
variable u equal vcm(all,x)+1.0
variable tnow equal time
variable nat equal {N}
thermo 100000
fix control all flow/control sample 5 block 2000 progress v_tnow label time &
    value u v_u production {production} transient 100 {extra} summary summary.json &
    record n:nat x1=.1 x2=1e-1 x3=0.10 x4=inf word=gear
""" + (f"run {steps}\n" if steps else """label stage
  run 1000000000 post no
  if "${event} != done" then "jump SELF stage"
""")


@pytest.fixture(scope="module")
def ou_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("ou")
    run = run_lammps(ou_deck(extra="series series.txt blocks blocks.dat"), work, timeout=300)
    return run, json.loads((work / "summary.json").read_text()), work / "series.txt"


def test_error_and_correlation_time_of_an_ou_process(ou_run):
    _, s, _ = ou_run
    T = s["time"]
    assert T == pytest.approx(200, rel=1e-9)
    analytic = math.sqrt(2 * DAMP * KT / (N * T))
    # the estimate of one run scatters by ~ sqrt(2 W / N_bins) ~ 15 % here
    assert s["u_err"] == pytest.approx(analytic, rel=0.3), (s["u_err"], analytic)
    assert s["u_tau_int"] == pytest.approx(2 * DAMP, rel=0.3), s["u_tau_int"]
    # both estimators find it, and the reported error is the larger
    assert s["u_err_autocorr"] == pytest.approx(analytic, rel=0.3)
    assert s["u_err_blocking"] == pytest.approx(analytic, rel=0.4)
    # batch means (8 batches of 25 time units, 7 degrees of freedom: ~27 % scatter)
    assert s["u_err_batch"] == pytest.approx(analytic, rel=0.6)
    # batches of 25 correlation times are nearly independent: the AR(1)
    # correction (1 + rho)/(1 - rho), rho clipped to [0, 0.9], is small
    rho = s["u_batch_rho"]
    assert -1 < rho < 1
    factor = (1 + min(max(rho, 0), 0.9)) / (1 - min(max(rho, 0), 0.9))
    assert s["u_err_batch_ar1"] == pytest.approx(s["u_err_batch"] * math.sqrt(factor), rel=1e-12)
    assert s["u_err_batch_ar1"] == pytest.approx(analytic, rel=0.8)
    assert s["u_err"] == max(s["u_err_autocorr"], s["u_err_blocking"], s["u_err_batch_ar1"])
    assert "u_err_note" not in s
    # the mean is 1 within a few of its errors
    assert abs(s["u"] - 1.0) < 4 * analytic
    # blocks of 20 time units = 20 correlation times: the block error is honest here too
    assert s["u_block_err"] == pytest.approx(analytic, rel=0.6)
    assert s["stop_rule"] == "max_time" and s["steady_detected"] == 1


def test_the_estimators_equal_an_independent_implementation(ou_run):
    """The four error estimates of the summary against the numpy/scipy ones
    of bench/replicas.py on the production bins the fix wrote (series)."""
    from bench.replicas import _columns, ar1_batch_means, batch_means, jonsson, sokal
    _, s, series = ou_run
    u = _columns(series.parent)["u"]
    assert len(u) >= 64
    assert s["u"] == pytest.approx(u.mean(), rel=1e-12)
    for key, value in (("u_err_autocorr", sokal(u, 5)), ("u_err_blocking", jonsson(u)),
                       ("u_err_batch", batch_means(u, 8)),
                       ("u_err_batch_ar1", ar1_batch_means(u, 8))):
        assert s[key] == pytest.approx(value, rel=1e-9), key


def test_the_blocks_file_holds_every_block(ou_run):
    """blocks FILE: a line per block of every stage as it ended; the
    production's block means average to the production mean (blocks of
    equal length), the progress steps by the block length (2000 steps)."""
    import numpy as np
    from cohesive.io import read_blocks
    _, s, series = ou_run
    blocks = read_blocks(series.parent / "blocks.dat")
    assert blocks["progress_label"] == "time" and list(blocks["values"]) == ["u"]
    stages = blocks["stage"]
    first = stages.index("production")
    assert set(stages[:first]) == {"transient"} and set(stages[first:]) == {"production"}
    assert blocks["event"][first - 1] == "steady" and blocks["event"][-1] == "done"
    assert blocks["block"][first:] == list(range(1, len(stages) - first + 1))
    np.testing.assert_allclose(np.diff(blocks["progress"]), 2000 * DT, rtol=1e-9)
    assert 2000 * DT * (len(stages) - first) == pytest.approx(s["time"], rel=1e-9)
    assert np.mean(blocks["values"]["u"][first:]) == pytest.approx(s["u"], rel=1e-12)


def test_recorded_numbers_are_json_in_any_spelling(ou_run):
    _, s, _ = ou_run
    assert s["n"] == N and s["x1"] == 0.1 and s["x2"] == 0.1 and s["x3"] == 0.1
    assert s["x4"] is None and "not a finite number" in s["x4_reason"]
    assert s["word"] == "gear"


def test_the_screen_shows_progress_and_the_summary(ou_run):
    run, _, _ = ou_run
    lines = [ln for ln in run.stdout.splitlines() if ln.startswith("flow/control:")]
    assert any("transient block 4" in ln for ln in lines)
    assert any("production block" in ln and "ETA" in ln and "u = " in ln for ln in lines)
    assert "flow/control summary" in run.stdout and "stop rule: max_time" in run.stdout


def test_one_production_block_has_no_error(tmp_path):
    run_lammps(ou_deck(production="20 20"), tmp_path, timeout=300)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["blocks"] == 1
    assert s["u_err"] is None and "1 block" in s["u_err_reason"]
    assert math.isfinite(s["u"])


def test_target_error_ends_the_production(tmp_path):
    # a loose target: met as soon as the minimum is produced
    a = tmp_path / "loose"
    run_lammps(ou_deck(production="40 400", extra="target u 0.05"), a, timeout=300)
    s = json.loads((a / "summary.json").read_text())
    assert s["stop_rule"] == "target_err" and s["time"] == pytest.approx(40, rel=1e-9)
    assert s["u_err"] <= 0.05 * s["u"]
    # a target between: the production goes on until it holds (analytic error
    # 0.0158 at T = 40, so T ~ 100 for 0.01)
    b = tmp_path / "between"
    run_lammps(ou_deck(production="40 400", extra="target u 0.01"), b, timeout=300)
    s = json.loads((b / "summary.json").read_text())
    assert s["stop_rule"] == "target_err" and 40 < s["time"] < 400
    assert s["u_err"] <= 0.01 * s["u"]
    # an unreachable target: the maximum ends it
    c = tmp_path / "tight"
    run_lammps(ou_deck(production="40 60", extra="target u 1e-6"), c, timeout=300)
    s = json.loads((c / "summary.json").read_text())
    assert s["stop_rule"] == "max_time" and s["time"] == pytest.approx(60, rel=1e-9)


@pytest.mark.parametrize("change, message", [
    ("sample 5 block 2000", None),
    ("sample 7 block 2000", "block = 2000 steps must be a multiple of sample = 7"),
    ("sample 0 block 2000", "sample = 0: must be >= 1"),
    ("progress tnow", "progress tnow: expected v_name"),
    ("production 40 20", "production MAX = 20: must be >= MIN = 40"),
    ("target nothing 0.1", "nothing is not a value defined before"),
    ("steady u sideways 0.1", "steady u sideways: accepted abs, rel, near"),
    ("steady u near 1 -0.1", "steady u tolerance = -0.1: must be >= 0"),
    ("steady u near 1 0.1", None),
    ("bogus 1", "unknown keyword bogus"),
])
def test_bad_arguments_are_named(tmp_path, change, message):
    deck = ou_deck(steps=10)
    key = change.split()[0]
    if key == "sample":
        deck = deck.replace("sample 5 block 2000", change)
    elif key == "progress":
        deck = deck.replace("progress v_tnow", change)
    elif key == "production":
        deck = deck.replace("production 200 200", change)
    else:
        deck = deck.replace("summary summary.json", change + " summary summary.json")
    run = run_lammps(deck, tmp_path, timeout=120, check=False)
    if message is None:
        assert run.returncode == 0, run.error_text
        return
    assert run.returncode != 0
    assert "ERROR" in run.stdout and message in run.stdout, run.stdout[-2000:]


# ------------------------------------------------------------ synthetic series
# fix flow/control on synthetic series (docs/fix_flow_control.md): the
# abort conditions (< and > on block values, relative to the largest earlier
# block value with max, rising at the end of a transient), the production
# after an abort, the scan stage, the steady tests (halves, trend), the
# summary written with fix_modify, a state restored in the middle of a scan,
# and the errors of the new keywords.
#
# The decks hold one atom that does not move: the sampled variables are
# functions of the step, so that every block value, decision and summary
# entry is known exactly (computed here with the formulas of the docs).

SAMPLE, BLOCK = 10, 50

PREAMBLE = """
units           lj
atom_style      atomic
region          box block 0 1 0 1 0 1
create_box      1 box
create_atoms    1 single 0.5 0.5 0.5
mass            1 1.0
variable        p equal step
"""

# the stage loop of the decks (lib/stages.in): one run per event
STAGES = """
label stage
  run           1000000 post no
  print         "EVENT ${event} ${stage} ${outcome}"
  EXTRA
  if "${event} != done" then "jump SELF stage"
"""


def deck(fix: str, variables: str = "", extra: str = "", after: str = "") -> str:
    return PREAMBLE + variables + fix + STAGES.replace("EXTRA", extra) + after


def events(run) -> list[tuple[str, str, str]]:
    return [tuple(line.split()[1:4]) for line in run.stdout.splitlines() if line.startswith("EVENT ")]


def block_means(f, first: int, count: int) -> list[float]:
    """Means of f over the samples of blocks first .. first + count - 1 (1-based)."""
    per = BLOCK // SAMPLE
    return [sum(f(BLOCK * (k - 1) + SAMPLE * i) for i in range(1, per + 1)) / per
            for k in range(first, first + count)]


def halves4_steady_block(m: list[float], tol: float) -> int:
    for k in range(4, len(m) + 1):
        m1, m2, m3, m4 = m[k - 1], m[k - 2], m[k - 3], m[k - 4]
        change = abs(m1 + m2 - m3 - m4) / 2
        scatter = min(abs(m1 - m2), abs(m3 - m4)) / math.sqrt(2)
        if change <= tol * abs(m1 + m2) / 2 + 2 * scatter:
            return k
    raise AssertionError("no steady block")


def trend_steady_block(m: list[float], tol: float, n: int) -> int:
    for k in range(n, len(m) + 1):
        y = m[k - n:k]
        ybar, xbar, sxx = sum(y) / n, (n - 1) / 2, n * (n * n - 1) / 12
        b = sum((i - xbar) * (y[i] - ybar) for i in range(n)) / sxx
        s2 = max(0.0, sum((v - ybar) ** 2 for v in y) - b * b * sxx) / (n - 2)
        if abs(b) * n <= tol * abs(ybar) + 2 * n * math.sqrt(s2 / sxx):
            return k
    raise AssertionError("no steady block")


def decay(s: float) -> float:
    return math.exp(-s / 100)


FIX_DECAY = ("fix control all flow/control sample 10 block 50 progress v_p label step value x v_x "
             "steady x rel 0.02 abort stopped x < 0.001 max transient 10000 production 500 500 "
             "AFTER summary out.json\n")


# ------------------------------------------------------------ aborts


def test_abort_ends_the_transient(lammps):
    """x = exp(-step/100) never settles in relative terms; `abort stopped x <
    0.001 max` ends the transient at the first block whose mean is below
    1e-3 times the largest earlier one (the first), with event done, the
    condition in stop_rule and the summary of the stage it stopped in."""
    run = lammps(deck(FIX_DECAY.replace("AFTER", ""), "variable x equal exp(-step/100)\n"))
    m = block_means(decay, 1, 40)
    k = next(k for k in range(2, 41) if m[k - 1] < 1e-3 * max(m[:k - 1]))
    assert k == 15
    assert events(run) == [("done", "done", "stopped")]
    s = json.loads((run.workdir / "out.json").read_text())
    assert s["stop_rule"] == "abort stopped: x < 0.001 max"
    assert (s["abort"], s["abort_stage"], s["outcome"]) == ("stopped", "transient", "stopped")
    assert s["steps"] == k * BLOCK and s["time_to_steady"] == k * BLOCK
    assert s["steady_detected"] == 0 and s["blocks"] == 0 and s["production_steps"] == 0
    assert s["abort_value"] == pytest.approx(m[k - 1], rel=1e-12)
    assert s["abort_threshold"] == pytest.approx(1e-3 * m[0], rel=1e-12)
    assert s["x_max"] == pytest.approx(m[0], rel=1e-12)
    # no production: no mean, and the reason
    assert s["x"] is None and s["x_err_reason"] == "no production samples"
    assert "flow/control: abort stopped in the transient after step 750" in run.stdout


def test_abort_then_a_production_of_fixed_length(lammps):
    """after_abort 100: the abort's event is abort (the deck starts its
    outputs), then a production of two blocks records the state the flow
    ended in; its means are the summary's values."""
    run = lammps(deck(FIX_DECAY.replace("AFTER", "after_abort 100"),
                      "variable x equal exp(-step/100)\n",
                      extra='print "MEAN $(f_control[6]:%.17g)"'))
    assert events(run) == [("abort", "production", "stopped"), ("done", "done", "stopped")]
    s = json.loads((run.workdir / "out.json").read_text())
    production = block_means(decay, 16, 2)
    mean = sum(production) / 2
    assert s["stop_rule"] == "abort stopped: x < 0.001 max"
    assert s["blocks"] == 2 and s["step"] == 100 and s["production_steps"] == 100
    assert s["steps"] == 17 * BLOCK
    assert s["x"] == pytest.approx(mean, rel=1e-12)
    # f_control[6]: the value's current mean (the last block's in the transient)
    means = [float(line.split()[1]) for line in run.stdout.splitlines() if line.startswith("MEAN ")]
    assert means[0] == pytest.approx(block_means(decay, 15, 1)[0], rel=1e-12)
    assert means[1] == pytest.approx(mean, rel=1e-12)


def test_abort_in_the_production(lammps):
    """`abort accelerating y > 1` (absolute) ends a production that started
    from a steady state: stop_rule names it, the production's statistics
    end with the block that crossed."""
    fix = ("fix control all flow/control sample 10 block 50 progress v_p label step value c v_c "
           "value y v_y steady c abs 0.01 abort accelerating y > 1 transient 10000 "
           "production 2000 2000 summary out.json\n")
    run = lammps(deck(fix, "variable c equal 1.0\nvariable y equal (step>600)*5\n"))
    assert events(run) == [("steady", "production", "steady"), ("done", "done", "accelerating")]
    s = json.loads((run.workdir / "out.json").read_text())
    assert s["time_to_steady"] == 200 and s["steady_detected"] == 1
    assert (s["abort"], s["abort_stage"]) == ("accelerating", "production")
    assert s["stop_rule"] == "abort accelerating: y > 1"
    assert s["step"] == 450 and s["blocks"] == 9 and s["steps"] == 650
    assert s["abort_value"] == 5 and s["abort_threshold"] == 1
    assert s["c"] == 1 and s["c_err"] == 0
    assert "x_max" not in s and "y_max" not in s     # no `max` condition


def test_rising_at_the_end_of_the_transient(lammps):
    """A value that keeps rising: without a trend condition the production
    starts after the transient's maximum (outcome unsteady); with `abort
    accelerating r rising 0.02` the run ends there as accelerating."""
    base = ("fix control all flow/control sample 10 block 50 progress v_p label step value r v_r "
            "steady r rel 0.02 steady_test trend 6 transient 500 production 100 100 ABORT "
            "summary out.json\n")
    var = "variable r equal 1+step/100\n"
    plain = lammps(deck(base.replace("ABORT", "abort stopped r < 0.001 max"), var))
    assert events(plain) == [("steady", "production", "unsteady"), ("done", "done", "unsteady")]
    s = json.loads((plain.workdir / "out.json").read_text())
    assert s["outcome"] == "unsteady" and s["steady_detected"] == 0 and s["abort"] is None
    rising = lammps(deck(base.replace("ABORT", "abort accelerating r rising 0.02"), var))
    assert events(rising) == [("done", "done", "accelerating")]
    s = json.loads((rising.workdir / "out.json").read_text())
    assert s["stop_rule"] == "abort accelerating: r rising 0.02"
    assert s["time_to_steady"] == 500 and s["abort_stage"] == "transient"
    # the trend over the last 6 blocks times 6: 6 blocks x 0.5 per block
    assert s["abort_value"] == pytest.approx(3.0, rel=1e-12)


# ------------------------------------------------------------ steady tests


def test_steady_tests_halves_and_trend(lammps):
    """A slow decay with an oscillation: the default four-block test (halves
    4) and the trend test over 6 blocks find the steady state at the blocks
    their documented formulas give, the trend test later."""
    formula = "10+5*exp(-step/500)+0.5*sin(0.031*step)"

    def f(s):
        return 10 + 5 * math.exp(-s / 500) + 0.5 * math.sin(0.031 * s)

    m = block_means(f, 1, 100)
    expected = {"": halves4_steady_block(m, 0.02), "steady_test trend 6": trend_steady_block(m, 0.02, 6),
                "steady_test halves 4": halves4_steady_block(m, 0.02)}
    assert expected[""] < expected["steady_test trend 6"]
    for test, k in expected.items():
        fix = (f"fix control all flow/control sample 10 block 50 progress v_p label step value y v_y "
               f"steady y rel 0.02 {test} transient 5000 production 100 100 summary out.json\n")
        run = lammps(deck(fix, f"variable y equal {formula}\n"))
        s = json.loads((run.workdir / "out.json").read_text())
        assert s["steady_detected"] == 1 and s["time_to_steady"] == k * BLOCK, (test, k)


def near_steady_block(m: list[float], target: float, tol: float, n: int = 4) -> int:
    for k in range(n, len(m) + 1):
        y = m[k - n:k]
        ybar = sum(y) / n
        sd = math.sqrt(sum((v - ybar) ** 2 for v in y) / (n - 1))
        if abs(ybar - target) <= tol + 2 * sd / math.sqrt(n):
            return k
    raise AssertionError("no steady block")


def test_steady_near_waits_for_the_level(lammps):
    """A box that still closes at a constant pace: y = 1 - 0.6 exp(-step/3000)
    (the cell's P0/P) changes by 0.3 % a block, so the change test (abs 0.02)
    calls it steady at block 4; `steady y near 1 0.05` waits until the mean
    of the last four blocks is within 0.05 plus twice its error of 1, at the
    block the documented formula gives."""
    formula = "1-0.6*exp(-step/3000)"

    def f(s):
        return 1 - 0.6 * math.exp(-s / 3000)

    m = block_means(f, 1, 400)
    k_near = near_steady_block(m, 1.0, 0.05)
    assert halves4_steady_block(m, 0.02) == 4 and k_near > 100
    for test, k in (("steady y abs 0.02", 4), ("steady y abs 0.02 steady y near 1 0.05", k_near)):
        fix = (f"fix control all flow/control sample 10 block 50 progress v_p label step value y v_y "
               f"{test} transient 50000 production 100 100 summary out.json\n")
        run = lammps(deck(fix, f"variable y equal {formula}\n"))
        s = json.loads((run.workdir / "out.json").read_text())
        assert s["steady_detected"] == 1 and s["time_to_steady"] == k * BLOCK, (test, k)


# ------------------------------------------------------------ scan


SCAN_FIX = ("fix control all flow/control sample 10 block 50 progress v_p label step value c v_c "
            "steady c abs 0.01 abort stopped c < 0.001 max transient 10000 production 200 200 "
            "scan 5000 record n=3\n")
# at the event scan the deck starts changing its parameter: here c decays
SCAN_START = ('if "${event} == scan" then "variable s0 equal $(step)" "variable c delete" '
              '"variable c equal exp(-(step-${s0})/100)"')
SCAN_END = ("fix_modify control summary out.json record s0 theta_event=null label:tag\n"
            "variable tag string done\n"
            "fix_modify control summary out2.json record tag\n")


def scan_expectations():
    # steady at block 4 (step 200), production 4 blocks (to step 400), then
    # c = exp(-(step-400)/100): the first scan block below 1e-3 x 1
    m = block_means(decay, 1, 40)
    k = next(k for k in range(1, 41) if m[k - 1] < 1e-3)
    return k, m[k - 1]


def test_scan_runs_until_an_abort_and_keeps_the_production(lammps):
    k, value = scan_expectations()
    run = lammps(deck(SCAN_FIX, "variable c equal 1.0\nvariable tag string scan\n", SCAN_START,
                      SCAN_END))
    assert events(run) == [("steady", "production", "steady"), ("scan", "scan", "steady"),
                           ("done", "done", "stopped")]
    s = json.loads((run.workdir / "out.json").read_text())
    # the production's statistics: c = 1 over 4 blocks, untouched by the scan
    assert s["c"] == 1 and s["c_err"] == 0 and s["blocks"] == 4 and s["step"] == 200
    assert s["stop_rule"] == "max_step"
    assert s["scan_step"] == k * BLOCK and s["scan_blocks"] == k
    assert s["scan_stop_rule"] == "abort stopped: c < 0.001 max"
    assert (s["outcome"], s["abort_stage"]) == ("stopped", "scan")
    assert s["abort_value"] == pytest.approx(value, rel=1e-12)
    assert s["steps"] == 400 + k * BLOCK and s["c_max"] == 1
    # the records of fix_modify: evaluated now, the text null as JSON null
    assert s["s0"] == 400 and s["theta_event"] is None and s["label"] == "scan" and s["n"] == 3
    s2 = json.loads((run.workdir / "out2.json").read_text())
    assert s2["tag"] == "done" and "s0" not in s2
    assert {k2: v for k2, v in s2.items() if not k2.startswith("wall") and k2 != "tag"} == \
        {k2: v for k2, v in s.items()
         if not k2.startswith("wall") and k2 not in ("s0", "theta_event", "label")}


def test_scan_state_restored_from_a_restart_file(lammps):
    """A state written in the scan and read back (clear, read_restart, the
    same fix) ends with the summary of the run never interrupted."""
    k, _ = scan_expectations()
    straight = lammps(deck(SCAN_FIX, "variable c equal 1.0\nvariable tag string scan\n", SCAN_START,
                           SCAN_END))
    restore = (SCAN_START + "\n"
               '  if "${event} == scan" then "write_restart state.restart" "clear" '
               '"read_restart state.restart" "include fix.in"')
    split_dir = straight.workdir.parent / "split"
    split_dir.mkdir()
    (split_dir / "fix.in").write_text(SCAN_FIX)
    split = run_lammps(deck(SCAN_FIX, "variable c equal 1.0\nvariable tag string scan\n", restore,
                            SCAN_END), split_dir)
    assert events(split)[-1] == ("done", "done", "stopped")
    a = json.loads((straight.workdir / "out.json").read_text())
    b = json.loads((split_dir / "out.json").read_text())
    drop = {"wall_transient", "wall_production", "wall_scan"}
    assert {key: v for key, v in a.items() if key not in drop} == \
        {key: v for key, v in b.items() if key not in drop}
    assert b["scan_blocks"] == k


# ------------------------------------------------------------ errors


@pytest.mark.parametrize("fix, message", [
    ("abort stopped x << 1", "accepted <, >, rising, falling"),
    ("abort steady x < 1", "the label must not be steady, unsteady or none"),
    ("abort stopped x rising 0.1 max", "max applies to < and > only"),
    ("abort stopped z < 1", "z is not a value defined before"),
    ("scan 100", "needs an abort condition"),
    ("steady_test halves 5", "an even number of blocks >= 4"),
    ("steady_test trend 3", "4 blocks or more"),
    ("steady_test median 6", "accepted halves, trend"),
    ("after_abort -1", "must be >= 0"),
    ("record steps=3", "the summary has the key steps twice"),
    ("batches 2", "batches = 2: must be >= 4"),
    ("errors median", "accepted autocorr, blocking, batch, ar1, max"),
    ("value y v_p control v_x", "value NAME ... control v_c c0"),
    ("value y v_x control v_x 1", "the control variable v_x is one of the value's own"),
])
def test_bad_keywords(lammps, fix, message):
    run = lammps(PREAMBLE + "variable x equal step\n"
                 "fix control all flow/control sample 10 block 50 progress v_p value x v_x " + fix + "\n",
                 check=False)
    assert run.returncode == 1 and message in run.error_text(), run.stdout[-1500:]


def test_control_variate_removes_what_follows_a_variable_of_known_mean(lammps):
    """x = 2 + 0.5 (c - 1) + 0.01 w, c = 1 + sin(0.0013 step) of known mean 1
    (as the cell's P0/P), w = cos(0.7 step): over a production that is not a
    whole period, <c> != 1 and the plain mean of x is off by 0.5 (<c> - 1);
    `control v_c 1` gives 2 + 0.01 <w> (the regression of x on c over the
    bins takes out the 0.5), and the plain mean is kept as x_plain."""
    fix = ("fix control all flow/control sample 10 block 50 progress v_p label step "
           "value x v_x control v_c 1 value y v_x transient 200 production 3000 3000 "
           "summary out.json\n")
    variables = ("variable c equal 1+sin(0.0013*step)\nvariable w equal cos(0.7*step)\n"
                 "variable x equal 2+0.5*(v_c-1)+0.01*v_w\n")
    run = lammps(deck(fix, variables))
    s = json.loads((run.workdir / "out.json").read_text())
    # the production's samples: steps after the transient, every 10
    first = int(round(s["steps"] - s["production_steps"]))
    steps = range(first + 10, int(s["steps"]) + 1, 10)
    cbar = sum(1 + math.sin(0.0013 * k) for k in steps) / len(steps)
    wbar = sum(math.cos(0.7 * k) for k in steps) / len(steps)
    assert abs(cbar - 1) > 0.05    # the test means something
    assert s["x_plain"] == pytest.approx(2 + 0.5 * (cbar - 1) + 0.01 * wbar, abs=1e-12)
    assert s["y"] == pytest.approx(s["x_plain"], abs=1e-12)
    assert s["x_control_beta"] == pytest.approx(0.5, abs=0.01)
    assert s["x"] == pytest.approx(2 + 0.01 * wbar, abs=0.01 * abs(cbar - 1) + 1e-6)
    assert abs(s["x"] - 2) < 0.011 and abs(s["y"] - 2) > 0.02
    assert s["x_err"] < s["y_err"] / 10


def test_control_variate_off_when_its_mean_is_not_c0(lammps):
    """The control variate assumes the steady mean c0: a production whose
    <c> is 0.5 (a box that has not reached its pressure) must not be
    corrected by beta (<c> - 1), which would move x by -0.25 here: the plain
    mean is reported, beta 0, the reason in x_control_off, and a warning."""
    fix = ("fix control all flow/control sample 10 block 50 progress v_p label step "
           "value x v_x control v_c 1 transient 200 production 3000 3000 summary out.json\n")
    variables = ("variable c equal 0.5+0.1*sin(0.0013*step)\n"
                 "variable x equal 2+0.5*(v_c-0.5)+0.01*cos(0.7*step)\n")
    run = lammps(deck(fix, variables))
    s = json.loads((run.workdir / "out.json").read_text())
    assert s["x"] == s["x_plain"] and s["x_control_beta"] == 0
    assert abs(s["x"] - 2) < 0.06
    assert "the production mean of c is 0.5" in s["x_control_off"] and "not 1" in s["x_control_off"]
    assert "x without its control variate" in run.stdout


def test_errors_ar1_on_a_slow_mode(lammps):
    """x = sin(2 pi step / 4000) over a production of 4000 steps in 8
    batches: neighbouring batch means are strongly correlated (a mode as
    slow as the production), plain batch means take them as independent.
    `errors ar1` reports the batch error times sqrt((1 + rho)/(1 - rho)),
    rho the lag-1 correlation of the 8 batch means, computed here from the
    samples."""
    fix = ("fix control all flow/control sample 10 block 50 progress v_p label step "
           "value x v_x transient 200 production 4000 4000 errors ar1 summary out.json\n")
    variables = "variable x equal sin(2*PI*step/4000)\n"
    run = lammps(deck(fix, variables))
    s = json.loads((run.workdir / "out.json").read_text())
    first = int(round(s["steps"] - s["production_steps"]))
    x = [math.sin(2 * math.pi * k / 4000) for k in range(first + 10, int(s["steps"]) + 1, 10)]
    assert len(x) == 400
    m = [sum(x[50 * b:50 * b + 50]) / 50 for b in range(8)]
    mbar = sum(m) / 8
    dm = [v - mbar for v in m]
    rho = sum(a * b for a, b in zip(dm, dm[1:])) / sum(v * v for v in dm)
    assert rho > 0.5                         # the test means something
    plain = math.sqrt(sum(v * v for v in dm) / 7 / 8)
    assert s["x_batch_rho"] == pytest.approx(rho, rel=1e-9)
    assert s["x_err_batch"] == pytest.approx(plain, rel=1e-9)
    factor = (1 + min(rho, 0.9)) / (1 - min(rho, 0.9))
    assert s["x_err"] == s["x_err_batch_ar1"] == pytest.approx(plain * math.sqrt(factor), rel=1e-9)
    assert "AR(1)" in s["error_method"]


def test_a_restart_file_of_another_definition_is_refused(lammps):
    """The state's sums are per sampled variable: a fix that samples the same
    number of variables in another order (as the decks do since mu*'s
    control variate) must not take them over silently."""
    fix = ("fix control all flow/control sample 10 block 50 progress v_p label step "
           "VALUES transient 10000\n")
    variables = "variable x equal step\nvariable y equal 2*step\n"
    first = lammps(PREAMBLE + variables + fix.replace("VALUES", "value x v_x value y v_y")
                   + "run 100\nwrite_restart state.restart\n")
    same = fix.replace("VALUES", "value x v_x value y v_y")
    swapped = fix.replace("VALUES", "value y v_y value x v_x")
    for text, refused in ((same, False), (swapped, True)):
        run = lammps(f"read_restart {first.workdir / 'state.restart'}\nvariable p equal step\n"
                     + variables + text + "run 50\n", check=False)
        if refused:
            assert run.returncode == 1 and "defined with other variables or values" in \
                run.error_text(), run.stdout[-1500:]
        else:
            assert run.returncode == 0, run.error_text()


def test_summary_before_the_end_is_refused(lammps):
    run = lammps(PREAMBLE + "variable x equal 1.0\n"
                 "fix control all flow/control sample 10 block 50 progress v_p value x v_x "
                 "transient 10000\nrun 100\nfix_modify control summary out.json\n", check=False)
    assert run.returncode == 1 and "the stages are not done (stage transient)" in run.error_text()
    assert not (run.workdir / "out.json").exists()
