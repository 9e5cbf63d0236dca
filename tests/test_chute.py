# SPDX-License-Identifier: GPL-2.0-or-later
"""Chute flow down a rough incline (inputs/chute.in, section 6) and its
analysis (cohesive.chute, cohesive.profiles).

Small systems: L = 20 d, n = 300 (H ~ 16 d) or n = 600 (H ~ 33 d), h0 = 1e-3
(k_n = P_base/h0, the rigid limit needs h0 <= 1e-4 but the stress balance,
the Bagnold shape and the plug do not depend on it at this level)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import INPUTS, LMP, REPO

sys.path.insert(0, str(REPO / "analysis"))
from cohesive import chute, profiles, sweep  # noqa: E402
from cohesive.io import read_blocks  # noqa: E402

SMALL = {"n": 300, "L": 20, "h0": 1e-3, "block": 5}


def run_chute(out: Path, timeout: float = 900, **variables) -> dict:
    """Run inputs/chute.in into ``out``; return its summary.json."""
    out.mkdir(parents=True, exist_ok=True)
    cmd = [LMP, "-in", str(INPUTS / "chute.in"), "-nocite", "-log", "none",
           "-var", "deckdir", f"{INPUTS}/", "-var", "out", str(out)]
    for key, value in variables.items():
        cmd += ["-var", key, str(value)]
    proc = subprocess.run(cmd, cwd=out, capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, OMP_NUM_THREADS="1"))
    (out / "screen.txt").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-25:])
        pytest.fail(f"chute deck failed ({proc.returncode}):\n{tail}")
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def cohesionless(tmp_path_factory):
    """Bo_g = 0 at 22 degrees: a steady dense flow; 1000 frames over 150
    sqrt(d/g) so that the frame-averaged stresses are within ~2 % noise."""
    out = tmp_path_factory.mktemp("chute_bog0")
    summary = run_chute(out, theta=22, Bog=0, time=150, frames=1000, **SMALL)
    return out, summary, chute.analyze_run(out)


@pytest.fixture(scope="module")
def cohesive(tmp_path_factory):
    """Bo_g = 100, H ~ 33 d: at 35 degrees the base layers flow under a plug
    (from rest, slopes below ~30 degrees do not flow at all)."""
    out = tmp_path_factory.mktemp("chute_bog100")
    # substep yes: the model this flow was measured with (with the decks'
    # default substep no the plug's edge layers shear at 1.2-1.3 times the
    # plug threshold)
    summary = run_chute(out, theta=35, Bog=100, n=600, L=20, h0=1e-3, block=5, time=50,
                        substep="yes")
    return out, summary, chute.analyze_run(out)


# ------------------------------------------------------------ analytic pieces

def test_disk_layer_fractions_exact():
    edges = np.array([-2.0, 0.0, 2.0])
    frac = profiles.disk_layer_fractions(np.array([0.0, 1.0, 0.3]), np.array([0.5, 0.5, 0.5]),
                                         edges)
    np.testing.assert_allclose(frac.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(frac[0], [0.5, 0.5], atol=1e-12)   # centred on an edge
    np.testing.assert_allclose(frac[1], [0.0, 1.0], atol=1e-12)
    # disk of radius 0.5 at 0.3: the part below 0 is a circular segment
    t = -0.3 / 0.5
    segment = 0.25 * (np.arcsin(t) + t * np.sqrt(1 - t * t) + np.pi / 2) / (np.pi * 0.25)
    np.testing.assert_allclose(frac[2, 0], segment, rtol=1e-12)


def test_segment_fractions_and_periodic_fold():
    edges = np.arange(0.0, 5.0, 1.0)   # 4 layers, period 4
    frac = profiles.segment_layer_fractions(np.array([0.5, 1.2, 3.5]),
                                            np.array([2.0, 0.0, 1.0]), edges, period=4.0)
    np.testing.assert_allclose(frac[0], [0.25, 0.5, 0.25, 0.0])
    np.testing.assert_allclose(frac[1], [0.0, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(frac[2], [0.5, 0.0, 0.0, 0.5])  # folds back to the bottom


def test_deck_stresses_replace_the_frames_contact_stress(tmp_path):
    """The deck's profile.dat (fix ave/chunk, running average: one block per
    averaging block, the last over the whole production) gives the contact
    stress s = -sum(stress/atom)/(L dy) on the layers it shares with the
    profiles; layers above its top hold none; other layers: not used."""
    deck = tmp_path / "profile.dat"
    head = "# title\n# Timestep Number-of-chunks Total-count\n# Chunk Coord1 Ncount ...\n"
    block = "{step} 3 30\n" + "".join(
        f"  {k + 1} {k + 0.5} 10 7 9 1 {-2.0 * (3 - k)} {-4.0 * (3 - k)} {3 - k}\n"
        for k in range(3))
    deck.write_text(head + block.format(step=100).replace(" 7 9", " 0 0") + block.format(step=200))
    last = chute.read_deck_profile(deck)
    assert last.shape == (3, 9) and last[0, 3] == 7    # the last block
    n = 4
    zero = np.zeros(n)
    prof = profiles.Profiles(y=np.arange(n) + 0.5, dy=1.0, length=5.0, frames=10, nu=zero + 0.7,
                             vx=zero, gdot=zero, sxx=zero + 9, syy=zero + 9, sxy=zero + 9,
                             kxx=zero + 0.1, kyy=zero + 0.2, kxy=zero - 0.05, mass=zero + 1,
                             err={"syy": zero + 1, "nu": zero + 0.01})
    better = chute.with_deck_stresses(prof, last)
    np.testing.assert_allclose(better.syy, [2.4, 1.6, 0.8, 0.0])    # 4 (3 - k)/(5 * 1)
    np.testing.assert_allclose(better.sxx, [1.2, 0.8, 0.4, 0.0])
    np.testing.assert_allclose(better.tau, [0.6, 0.4, 0.2, 0.0])    # -s_xy = +sum/(L dy)
    np.testing.assert_allclose(better.kyy, prof.kyy)                 # the kinetic part stays
    assert "syy" not in better.err and "nu" in better.err            # no frame error for it
    # layers of another thickness or origin: the frames' stresses stay
    assert chute.with_deck_stresses(profiles.Profiles(**{**vars(prof), "dy": 0.5}), last) is None
    assert chute.with_deck_stresses(profiles.Profiles(**{**vars(prof), "y": prof.y + 0.25}),
                                    last) is None


def test_ramp_series_from_the_log(tmp_path):
    """The ramp block by block from log.lammps: the slope at each block's
    middle; the later line of a block written twice (a run killed and resumed
    from a checkpoint of its ramp) wins; an earlier attempt's ramp and the
    echoed print command do not count."""
    def block(k, q):
        return (f"flow/control: scan block {k}, time {5 * k:.3g} (max 90)  flow_rate = {q}"
                f"  mean_velocity = 1.5  kinetic_energy = 2e-3  I_bagnold = 0.1\n")
    echo = 'print           "ramp: theta from ${theta} at ${ramp} degrees per sqrt(d/g)"\n'
    start = "ramp: theta from 25 at -0.02 degrees per sqrt(d/g), at most 250 blocks\n"
    log = tmp_path / "log.lammps"
    log.write_text(echo + start + "".join(block(k, 90 + k) for k in range(1, 6))   # failed attempt
                   + echo + start + "".join(block(k, 40 - k) for k in range(1, 4))  # the run
                   + "restored out at step 100 (time 5.00), stage scan\n"
                   + block(3, 30.5) + block(4, 29.5))                               # resumed
    r = chute.ramp_series(log, theta=25.0, ramp=-0.02, block_time=5.0)
    assert r["block"] == [1, 2, 3, 4]
    assert r["flow_rate"] == [39.0, 38.0, 30.5, 29.5]
    np.testing.assert_allclose(r["theta"], [25 - 0.02 * 5 * (k - 0.5) for k in (1, 2, 3, 4)])
    assert r["kinetic_energy"] == [2e-3] * 4 and set(r) >= {"mean_velocity", "I_bagnold"}
    log.write_text(echo)                       # no ramp ran
    assert chute.ramp_series(log, 25.0, -0.02, 5.0)["block"] == []


def test_plane_shear_law_interpolation():
    runs = [{"eta": eta, "I": I, "mu_star": 0.25 + 0.01 * eta + (1.0 + 0.1 * eta) * I}
            for eta in (0.0, 10.0, 30.0) for I in (0.01, 0.05, 0.1, 0.2)]
    law = chute.plane_shear_law(runs)
    assert sorted(law) == [0.0, 10.0, 30.0]
    np.testing.assert_allclose(law[10.0][:2], (0.35, 2.0), rtol=1e-9)
    pred = chute.predict_plane_shear(law, np.array([0.1, 0.1]), np.array([5.0, 40.0]))
    np.testing.assert_allclose(pred[0], 0.30 + 1.5 * 0.1, rtol=1e-9)   # halfway in eta
    assert np.isnan(pred[1])                                           # outside the sweep


def test_fig10_deviation_that_changes_sign_with_eta():
    """Layers 10 % above the law at eta < 10 and 10 % below it above: the mean
    cancels, the rms and the split by eta show both."""
    runs = [{"eta": eta, "I": I, "mu_star": 0.3 + 0.01 * eta + I}
            for eta in (0.0, 30.0) for I in (0.01, 0.1)]
    law = chute.plane_shear_law(runs)
    I = np.array([0.05, 0.05, 0.05, 0.05])
    eta = np.array([2.0, 5.0, 15.0, 20.0])
    pred = chute.predict_plane_shear(law, I, eta)
    mu = pred * np.array([1.1, 1.1, 0.9, 0.9])
    res = chute.compare_fig10([{"I": I, "eta": eta, "mu_imposed": mu}], law)
    assert res["compared"] == 4
    assert res["mean_relative_deviation"] == pytest.approx(0.0, abs=1e-12)
    assert res["rms_relative_deviation"] == pytest.approx(0.1, rel=1e-9)
    assert res["by_eta"]["eta_below_10"] == {"layers": 2, "mean_relative_deviation": pytest.approx(0.1)}
    assert res["by_eta"]["eta_10_and_above"]["mean_relative_deviation"] == pytest.approx(-0.1)


# ------------------------------------------------------------ acceptance 1: Bo_g = 0

def test_cohesionless_flow_is_steady_and_hydrostatic(cohesionless):
    out, summary, result = cohesionless
    assert summary["state"] == "steady", summary
    p = result.profiles
    # bulk: from 3 d above the base centre line to 5 d below the free surface
    bulk = (p.y > 3.0) & (p.y < result.surface - 5.0)
    assert bulk.sum() >= 6, (p.y, result.surface)
    syy = (p.syy + p.kyy)[bulk]          # normal stress on horizontal planes, eq. (5.1) + kinetic
    tau = p.tau_total[bulk]
    dev_P = np.abs(syy / result.P_h[bulk] - 1.0)
    dev_tau = np.abs(tau / result.tau_h[bulk] - 1.0)
    print(f"bulk layers {p.y[bulk][0]}..{p.y[bulk][-1]}: max |s_yy/P_h - 1| = {dev_P.max():.4f}, "
          f"max |tau/tau_h - 1| = {dev_tau.max():.4f}")
    assert dev_P.max() < 0.05
    assert dev_tau.max() < 0.05
    # the contact stress is the deck's running average (profile.dat): with
    # the kinetic part it carries the weight above, the momentum balance of a
    # steady uniform flow, in the mean over the bulk
    assert result.stress_source == "profile.dat"
    print(f"mean s_yy/P_h - 1 = {np.mean(syy / result.P_h[bulk]) - 1:+.4f}, "
          f"mean tau/tau_h - 1 = {np.mean(tau / result.tau_h[bulk]) - 1:+.4f}")
    assert abs(np.mean(syy / result.P_h[bulk]) - 1.0) < 0.03
    assert abs(np.mean(tau / result.tau_h[bulk]) - 1.0) < 0.03
    tan = np.tan(np.radians(22.0))
    mu_yy = tau.sum() / syy.sum()
    mu_P = tau.sum() / p.P_total[bulk].sum()
    print(f"tau/s_yy = {mu_yy:.4f}, tau/P = {mu_P:.4f}, tan theta = {tan:.4f}")
    assert abs(mu_yy / tan - 1.0) < 0.05
    assert abs(mu_P / tan - 1.0) < 0.05


def test_cohesionless_velocity_is_bagnold(cohesionless):
    _, _, result = cohesionless
    p = result.profiles
    bulk = (p.y > 3.0) & (p.y < result.surface - 3.0)
    fit = chute.bagnold_fit(p.y, p.vx, result.surface, bulk)
    print(f"Bagnold fit over {fit['layers']} layers: v0 = {fit['v0']:.3f}, A = {fit['A']:.4f}, "
          f"RMS residual = {fit['rms_residual']:.4f} ({fit['relative_rms_residual']:.2%} of the "
          "velocity range)")
    assert fit["A"] > 0
    assert fit["relative_rms_residual"] < 0.02
    # a linear profile fits clearly worse: the 3/2 power is seen
    z = np.column_stack([np.ones(bulk.sum()), p.y[bulk]])
    lin = p.vx[bulk] - z @ np.linalg.lstsq(z, p.vx[bulk], rcond=None)[0]
    assert np.sqrt(np.mean(lin ** 2)) > 2 * fit["rms_residual"]


def test_cohesionless_summary_matches_analysis(cohesionless):
    out, summary, result = cohesionless
    for key in ("theta", "Bog", "flow_rate", "mean_velocity", "plug_thickness", "state", "H",
                "nu_bulk"):
        assert key in summary, key
    # no plug: the resolution is one layer (the top dense layer has no dense
    # layer above it to give a shear rate)
    assert summary["plug_thickness"] <= 1.5
    assert result.plug_thickness <= 1.5
    assert abs(summary["nu_bulk"] - result.nu_bulk) < 0.02
    assert abs(summary["H"] - result.surface) < 1.0
    # the flow rate is int nu v_x dy: the profile gives it too
    q = np.nansum(result.profiles.nu * result.profiles.vx) * result.profiles.dy
    assert abs(q / summary["flow_rate"] - 1.0) < 0.05, (q, summary["flow_rate"])


def test_trend_change_is_the_least_squares_change():
    """stats.trend_change: N times the least-squares slope per block and its
    error from the residuals (the quantities of flow/control's steady test
    trend N); exact for a line, numpy's polyfit for a noisy series."""
    from cohesive import stats
    change, err = stats.trend_change(3.0 + 0.5 * np.arange(10))
    assert change == pytest.approx(5.0, rel=1e-12) and err == pytest.approx(0.0, abs=1e-12)
    rng = np.random.default_rng(7)
    y = 10.0 - 0.2 * np.arange(12) + rng.normal(0.0, 0.3, 12)
    coef, cov = np.polyfit(np.arange(12.0), y, 1, cov=True)
    change, err = stats.trend_change(y)
    assert change == pytest.approx(12 * coef[0], rel=1e-10)
    assert err == pytest.approx(12 * np.sqrt(cov[0, 0]), rel=1e-10)
    assert all(np.isnan(stats.trend_change([1.0, 2.0])))


def test_production_drift_of_a_run(cohesionless):
    """analysis.json's production_drift (what is left of the transient): over
    the production's blocks of blocks.dat, their mean the production mean
    of fix flow/control (blocks of equal length), and the change the
    least-squares one."""
    from cohesive import analyze, stats
    out, summary, _ = cohesionless
    ana = analyze.analyze_run(out, figures=False, progress=False)
    drift = ana["production_drift"]
    blocks = read_blocks(out / "blocks.dat")
    rows = [k for k, st in enumerate(blocks["stage"]) if st == "production"]
    assert drift["blocks"] == len(rows) == summary["blocks"]
    q = drift["values"]["flow_rate"]
    assert q["mean"] == pytest.approx(summary["flow_rate"], rel=1e-12)
    change, err = stats.trend_change(blocks["values"]["flow_rate"][rows])
    assert (q["change"], q["change_err"]) == (change, err)
    assert q["relative_change"] == pytest.approx(change / summary["flow_rate"], rel=1e-12)


# ------------------------------------------------------------ acceptance 2: the plug

def test_cohesive_flow_has_a_surface_plug(cohesive, cohesionless):
    _, summary, result = cohesive
    _, _, result0 = cohesionless
    assert summary["state"] in ("steady", "unsteady"), summary["state"]
    assert summary["flow_rate"] > 10.0
    print(f"Bo_g = 100: plug {result.plug_thickness:.1f} d (deck {summary['plug_thickness']:.1f} d, "
          f"Bo_g/10 = 10), Bo_g = 0: {result0.plug_thickness:.1f} d")
    assert result.plug_thickness > result0.plug_thickness + 5.0
    assert abs(summary["plug_thickness"] - result.plug_thickness) <= 2.0
    # the plug moves as a block: its shear rate is below the threshold
    p = result.profiles
    plug = (p.y > result.surface - result.plug_thickness) & (p.nu > 0.5 * result.nu_bulk)
    assert np.all(np.abs(p.gdot[plug]) < result.plug_threshold)


def test_cli_writes_profiles_and_fig10(cohesive, tmp_path):
    out, _, _ = cohesive
    shear = []
    for k, (eta, I, mu) in enumerate([(0, 0.05, 0.33), (0, 0.1, 0.40), (10, 0.05, 0.5),
                                      (10, 0.1, 0.6)]):
        d = tmp_path / f"shear{k}"
        d.mkdir()
        (d / "summary.json").write_text(json.dumps({"eta": eta, "I": I, "mu_star": mu,
                                                    "geometry": "biperiodic"}))
        shear.append(str(d))
    from cohesive.cli import main
    assert main(["chute", str(out), "--shear", *shear, "--out", str(tmp_path)]) == 0
    data = json.loads((out / "chute_profiles.json").read_text())
    assert data["plug_thickness"] > 5
    assert (out / "fig8_chute_profiles.png").stat().st_size > 10000
    fig10 = json.loads((tmp_path / "fig10_comparison.json").read_text())
    assert fig10["points"] > 5 and fig10["compared"] > 0
    assert (tmp_path / "fig10_chute_vs_plane_shear.png").stat().st_size > 10000


# ------------------------------------------------------------ acceptance 3: stopping

def test_gentle_slope_stops(tmp_path):
    summary = run_chute(tmp_path / "stop", theta=10, Bog=0, time=20, **SMALL)
    text = (tmp_path / "stop" / "screen.txt").read_text()
    assert summary["state"] == "stopped"
    assert "flow stopped after" in text
    # the kinetic energy fell by more than three orders of magnitude, and the
    # run ended at once instead of waiting for maxtransient blocks
    assert summary["kinetic_energy"] < 1e-3 * summary["kinetic_energy_max"]
    assert summary["time_to_decision"] < 0.5 * 60 * SMALL["block"]
    assert summary["plug_thickness"] == pytest.approx(summary["H"])


def test_ramp_down_finds_the_stopping_angle(tmp_path):
    summary = run_chute(tmp_path / "ramp", theta=22, Bog=0, time=10, ramp=-0.25, **SMALL)
    text = (tmp_path / "ramp" / "screen.txt").read_text()
    assert summary["state"] == "stopped"
    theta_stop = float(summary["theta_event"])
    print(f"theta_stop = {theta_stop:.2f} degrees at d theta/dt = -0.25 degrees per sqrt(d/g)")
    assert 5.0 < theta_stop < 22.0
    assert f"flow stopped at theta = {theta_stop:.2f}" in text
    # the ramp block by block (analysis.json "ramp"): it ends at the stop
    ramp = chute.ramp_series(tmp_path / "ramp", 22.0, -0.25, summary["block_time"])
    assert len(ramp["block"]) >= 3 and ramp["block"] == list(range(1, len(ramp["block"]) + 1))
    # from blocks.dat at full precision: the log's lines (4 digits) are the same blocks
    logged = chute.ramp_series(tmp_path / "ramp" / "log.lammps", 22.0, -0.25, summary["block_time"])
    assert logged["block"] == ramp["block"] and set(ramp) > set(logged)
    for name in ("flow_rate", "kinetic_energy", "I_bagnold"):
        np.testing.assert_allclose(logged[name], ramp[name], rtol=5e-4, err_msg=name)
    blocks = read_blocks(tmp_path / "ramp" / "blocks.dat")
    assert blocks["progress_label"] == "time" and blocks["stage"][0] == "transient"
    assert blocks["stage"][-1] == "scan" and blocks["event"][-1] == "done"
    assert np.all(np.diff(blocks["progress"]) > 0)
    assert ramp["theta"][-1] - 0.25 * summary["block_time"] / 2 == pytest.approx(theta_stop, abs=0.01)
    assert ramp["kinetic_energy"][-1] < 1e-3 * max(ramp["kinetic_energy"][0], summary["kinetic_energy_max"])


def _run_chute_failing(out: Path, **variables) -> str:
    """Run the chute deck expecting it to stop with an error: its screen."""
    out.mkdir(parents=True, exist_ok=True)
    cmd = [LMP, "-in", str(INPUTS / "chute.in"), "-nocite", "-log", "none",
           "-var", "deckdir", f"{INPUTS}/", "-var", "out", str(out)]
    for key, value in variables.items():
        cmd += ["-var", key, str(value)]
    proc = subprocess.run(cmd, cwd=out, capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0
    return proc.stdout + proc.stderr


def test_continuation_from_another_chute_run(tmp_path):
    """-var from RUN_DIR (section 6.1: a steady state at one Bo_g starts the
    next): the run starts from the source's final state (its grains, base
    and step counter; the flow time counts from the start), with its own
    Bo_g, decides steady, writes its own final.restart; the summary records
    the source.  The same n and L are required, with an error naming from."""
    src = tmp_path / "bog0"
    first = run_chute(src, theta=22, Bog=0, time=20, frames=4, **SMALL)
    assert first["state"] == "steady" and (src / "final.restart").is_file()
    assert first["from"] == "none"
    cont = tmp_path / "bog10"
    second = run_chute(cont, theta=22, Bog=10, time=20, frames=4, **{"from": src}, **SMALL)
    assert second["from"] == str(src) and second["Bog"] == 10
    assert second["state"] == "steady" and (cont / "final.restart").is_file()
    assert second["steps"] > first["steps"]              # the source's counter goes on
    # the flow time of the decision counts from this run's start, not the source's
    assert second["time_to_decision"] < first["steps"] * first["timestep"]
    # the cohesive flow is slower than the cohesionless one it started from
    assert second["flow_rate"] < first["flow_rate"]
    assert (second["steadytol"], second["steadyblocks"]) == (0.02, 6)
    # a tighter steady test (steadytol, steadyblocks: what a continued
    # cohesive flow's slow relaxation needs) decides on its own window: not
    # before steadyblocks blocks of the continued run
    strict = run_chute(tmp_path / "bog10_strict", theta=22, Bog=10, time=5, frames=2,
                       steadytol=0.005, steadyblocks=10, **{"from": src}, **SMALL)
    assert (strict["steadytol"], strict["steadyblocks"]) == (0.005, 10)
    blocks = read_blocks(tmp_path / "bog10_strict" / "blocks.dat")
    assert blocks["stage"].count("transient") >= 10
    assert strict["time_to_decision"] >= 10 * SMALL["block"] * (1 - 1e-9)
    screen = _run_chute_failing(tmp_path / "bad_n", theta=22, Bog=10, **{"from": src},
                                **dict(SMALL, n=301))
    assert f"ERROR: variable from = {src}: its state has 320 grains, this run 321" in screen
    screen = _run_chute_failing(tmp_path / "bad_L", theta=22, Bog=10, **{"from": src},
                                **dict(SMALL, L=21, nbase=20))
    assert f"ERROR: variable from = {src}: its cell is 20 d long, this run L = 21" in screen
    screen = _run_chute_failing(tmp_path / "none", theta=22, **{"from": tmp_path / "nowhere"},
                                **SMALL)
    assert "final.restart not found" in screen


def _same_run(a: dict, b: dict) -> None:
    """Two summaries of one run: every number to the last bit but the wall times."""
    wall = {"wall_transient", "wall_production", "wall_scan"}
    assert {k: v for k, v in a.items() if k not in wall} == \
        {k: v for k, v in b.items() if k not in wall}


def _killed_copy(run: Path, where: Path) -> Path:
    """The folder a run killed after its last checkpoint would leave: no summary,
    no final state, the frames past the checkpoint cut as the runner cuts them."""
    shutil.copytree(run, where)
    for name in ("summary.json", "final.restart"):
        (where / name).unlink()
    step = sweep.checkpoint_step(where)
    for name in ("dump.atoms.lammpstrj", "dump.contacts", "dump.ramp.lammpstrj"):
        sweep.truncate_dump(where / name, step)
    return where


def test_checkpointed_chute_resumes_exactly(cohesionless, tmp_path):
    """-var checkpoint T: the transient and the ramp checkpoint every T of flow
    time; a run resumed (-var resume yes) from its last checkpoint is the same
    run to the last bit (summary but the wall times, depth profiles, frames).
    The runs continue a steady flow (-var from), as the campaign's do, so the
    flow time counts from the source's end (t0 > 0 in checkpoint.state)."""
    common = dict(theta=22, Bog=0, time=10, frames=4, checkpoint=10,
                  **{"from": cohesionless[0]}, **SMALL)
    # a steady flow: its last checkpoint is in the transient, so a run killed
    # in the production resumes from there and writes the production anew
    flow = tmp_path / "flow"
    a = run_chute(flow, **common)
    state = (flow / "checkpoint.state").read_text()
    assert "variable stage string transient" in state, state
    t0 = float(re.search(r"variable t0 index (\S+)", state).group(1))
    assert t0 == pytest.approx(cohesionless[1]["steps"] * cohesionless[1]["timestep"], rel=1e-6)
    assert "checkpoint at step" in (flow / "screen.txt").read_text()
    killed = _killed_copy(flow, tmp_path / "flow_killed")
    (killed / "profile.dat").write_text("# stale: the production a killed run began\n")
    b = run_chute(killed, resume="yes", **common)
    assert "stage transient" in (killed / "screen.txt").read_text()
    _same_run(a, b)
    assert a["state"] == "steady" and a["from"] == str(cohesionless[0])
    # the blocks file: the killed copy holds the blocks after the checkpoint
    # (the production); the resumed run cut them and wrote them again
    for name in ("profile.dat", "blocks.dat", "dump.atoms.lammpstrj", "dump.contacts"):
        assert (flow / name).read_bytes() == (killed / name).read_bytes(), name
    # a ramp: its last checkpoint is in the scan (with the ramp's start time and
    # the plug of the production in checkpoint.state); the frames append
    ramp = tmp_path / "ramp"
    c = run_chute(ramp, ramp=-0.5, **common)
    state = (ramp / "checkpoint.state").read_text()
    assert "variable stage string scan" in state and "variable tramp0 equal " in state, state
    killed = _killed_copy(ramp, tmp_path / "ramp_killed")
    assert (killed / "dump.ramp.lammpstrj").stat().st_size < (ramp / "dump.ramp.lammpstrj").stat().st_size
    d = run_chute(killed, resume="yes", ramp=-0.5, **common)
    _same_run(c, d)
    assert c["state"] == "stopped" and float(c["theta_event"]) < 22
    assert c["plug_thickness"] == a["plug_thickness"]
    for name in ("dump.ramp.lammpstrj", "blocks.dat"):
        assert (ramp / name).read_bytes() == (killed / name).read_bytes(), name


def test_chute_resume_without_checkpoint(tmp_path):
    screen = _run_chute_failing(tmp_path / "none", resume="yes", **SMALL)
    assert "ERROR: resume yes: " in screen and "ckpt.restart not found" in screen
