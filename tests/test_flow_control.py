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
check the steady tests."""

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
    run = run_lammps(ou_deck(), work, timeout=300)
    return run, json.loads((work / "summary.json").read_text())


def test_error_and_correlation_time_of_an_ou_process(ou_run):
    _, s = ou_run
    T = s["time"]
    assert T == pytest.approx(200, rel=1e-9)
    analytic = math.sqrt(2 * DAMP * KT / (N * T))
    # the estimate of one run scatters by ~ sqrt(2 W / N_bins) ~ 15 % here
    assert s["u_err"] == pytest.approx(analytic, rel=0.3), (s["u_err"], analytic)
    assert s["u_tau_int"] == pytest.approx(2 * DAMP, rel=0.3), s["u_tau_int"]
    # both estimators find it, and the reported error is the larger
    assert s["u_err_autocorr"] == pytest.approx(analytic, rel=0.3)
    assert s["u_err_blocking"] == pytest.approx(analytic, rel=0.4)
    assert s["u_err"] == max(s["u_err_autocorr"], s["u_err_blocking"])
    # the mean is 1 within a few of its errors
    assert abs(s["u"] - 1.0) < 4 * analytic
    # blocks of 20 time units = 20 correlation times: the block error is honest here too
    assert s["u_block_err"] == pytest.approx(analytic, rel=0.6)
    assert s["stop_rule"] == "max_time" and s["steady_detected"] == 1


def test_recorded_numbers_are_json_in_any_spelling(ou_run):
    _, s = ou_run
    assert s["n"] == N and s["x1"] == 0.1 and s["x2"] == 0.1 and s["x3"] == 0.1
    assert s["x4"] is None and "not a finite number" in s["x4_reason"]
    assert s["word"] == "gear"


def test_the_screen_shows_progress_and_the_summary(ou_run):
    run, _ = ou_run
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
    ("steady u sideways 0.1", "steady u sideways: accepted abs, rel"),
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
# steady tests (halves, trend) and the errors of their keyword.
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
  print         "EVENT ${event} ${stage}"
  EXTRA
  if "${event} != done" then "jump SELF stage"
"""


def deck(fix: str, variables: str = "", extra: str = "", after: str = "") -> str:
    return PREAMBLE + variables + fix + STAGES.replace("EXTRA", extra) + after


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


# ------------------------------------------------------------ errors


@pytest.mark.parametrize("fix, message", [
    ("steady_test halves 5", "an even number of blocks >= 4"),
    ("steady_test trend 3", "4 blocks or more"),
    ("steady_test median 6", "accepted halves, trend"),
])
def test_bad_keywords(lammps, fix, message):
    run = lammps(PREAMBLE + "variable x equal step\n"
                 "fix control all flow/control sample 10 block 50 progress v_p value x v_x " + fix + "\n",
                 check=False)
    assert run.returncode == 1 and message in run.error_text(), run.stdout[-1500:]
