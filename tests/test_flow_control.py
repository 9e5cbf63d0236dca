# SPDX-License-Identifier: GPL-2.0-or-later
"""fix flow/control on a process with known statistics.

N non-interacting particles under fix langevin (damping time D, kT, mass m)
have a centre-of-mass velocity that is an Ornstein-Uhlenbeck process: mean
0, variance kT/(N m), autocorrelation exp(-t/D).  The mean of u = vcm + 1
over a production of duration T then has the standard error
sqrt(2 D kT / (N m T)) (for T >> D) and the integrated autocorrelation time
2 D: the fix's estimate must find both.  The same deck checks the stop
rules, the "n/a" of a one-block production, the JSON of recorded numbers
and the errors of bad arguments."""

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
