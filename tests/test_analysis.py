# SPDX-License-Identifier: GPL-2.0-or-later
"""The analysis package as a whole: rheology (section 5), the fits over runs,
``cohesive analyze`` (analysis.json), bad input, and 1 vs 2 MPI ranks.
The families have their own tests (test_microstructure, test_network,
test_pictures, test_chute)."""

from __future__ import annotations

import json
import sys
import time
import warnings

import numpy as np
import pytest

from conftest import INPUTS, REPO, run_lammps

sys.path.insert(0, str(REPO / "analysis"))
from cohesive import io as cio  # noqa: E402
from cohesive import rheology  # noqa: E402
from cohesive.cli import main  # noqa: E402

DECK = {"n": 200, "h0": 1e-3, "eta": 0, "I": 0.1, "strain": 10, "frames": 100}
REQUIRED = ("mu_star", "nu", "Z", "delta_nu", "ell_nu", "ell_p", "eps_p", "ell_v",
            "mu_star_normal", "mu_star_tangential", "sliding_fraction", "std_N_over_Nc")


@pytest.fixture(scope="module")
def shear_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("analysis_run")
    out = work / "out"
    run_lammps(f"include {INPUTS / 'shear.in'}\n", work,
               variables=dict(DECK, out=out, deckdir=f"{INPUTS}/"), timeout=300)
    return out


# ------------------------------------------------------------ fits (synthetic)

def test_fit_linear_recovers_line_and_errors():
    rng = np.random.default_rng(1)
    x = np.linspace(0.01, 0.3, 40)
    err = np.full_like(x, 0.002)
    y = 0.25 + 1.1 * x + rng.normal(0.0, 0.002, x.size)
    f = rheology.fit_linear(x, y, err)
    assert abs(f["c0"] - 0.25) < 3 * f["c0_err"] + 1e-12
    assert abs(f["c1"] - 1.1) < 3 * f["c1_err"]
    assert 0.5 < f["chi2_dof"] < 1.6
    exact = rheology.fit_linear([0.0, 1.0, 2.0], [1.0, 3.0, 5.0])
    assert exact["c0"] == pytest.approx(1.0) and exact["c1"] == pytest.approx(2.0)


def test_constitutive_fits_per_eta():
    runs = []
    for eta, mu_min, b, nu_max, a in ((0, 0.26, 1.0, 0.81, 0.3), (30, 0.55, 2.0, 0.70, 0.6)):
        for I in (0.01, 0.025, 0.05, 0.1, 0.2, 0.3):
            runs.append({"eta": eta, "I": I, "mu_star": mu_min + b * I, "mu_star_err": 0.01,
                         "nu": nu_max - a * I, "nu_err": 0.001})
    fits = rheology.constitutive_fits(runs)
    assert set(fits) == {"0", "30"}
    assert fits["30"]["mu_min"] == pytest.approx(0.55, abs=1e-9)
    assert fits["30"]["b"] == pytest.approx(2.0, abs=1e-9)
    assert fits["0"]["nu_max"] == pytest.approx(0.81, abs=1e-9)
    assert fits["0"]["a"] == pytest.approx(0.3, abs=1e-9)
    fig7 = rheology.mu_of_nu(runs)
    assert len(fig7) == 12 and fig7[0]["eta"] == 0 and fig7[0]["I"] == 0.01


def test_constitutive_fits_with_a_null_error():
    """A point whose error is null (NaN after io) counts with the largest
    error of the others: neither NaN fits (as before: nu_max = nan in the
    reduced campaign) nor a point of weight 1e12 (the old `or 1e-6`)."""
    runs = [{"eta": 0, "I": I, "mu_star": 0.3 + I, "mu_star_err": 0.01,
             "nu": 0.8 - 0.3 * I, "nu_err": 0.001} for I in (0.01, 0.05, 0.1, 0.2)]
    runs.append({"eta": 0, "I": 0.3, "mu_star": 0.6 + 0.05, "mu_star_err": None,
                 "nu": 0.71 + 0.01, "nu_err": float("nan")})
    f = rheology.constitutive_fits(runs)["0"]
    assert np.isfinite(f["nu_max"]) and np.isfinite(f["nu_max_err"])
    # weighted as the others, the outlier pulls the slope by a fraction of
    # its offset; with a weight of 1e12 it would sit exactly on the line
    assert 0.3 + 0.3 < f["mu_min"] + f["b"] * 0.3 < 0.65 - 0.01
    assert f["a"] < 0.3


# ------------------------------------------------------------ a real shear run

def test_time_series_agree_with_the_deck(shear_run):
    ts = rheology.time_series(shear_run)
    s = json.loads((shear_run / "summary.json").read_text())
    # the dump frames sample the same production as the deck's blocks: the
    # means agree within 3 combined standard errors (+ a small bias margin
    # for nu: frames vs 20-step samples)
    tol_mu = 3 * np.hypot(ts["mu_star_mean_err"], s["mu_star_err"])
    assert abs(ts["mu_star_mean"] - s["mu_star"]) < tol_mu, (ts["mu_star_mean"], s["mu_star"])
    assert abs(ts["nu_mean"] - s["nu"]) < 3 * np.hypot(ts["nu_mean_err"], s["nu_err"]) + 2e-3
    assert abs(ts["Z_mean"] - s["Z"]) < 3 * np.hypot(ts["Z_mean_err"], s["Z_err"]) + 0.02
    assert ts["strain"][-1] == pytest.approx(DECK["strain"], rel=0.05)


def test_shear_profiles_are_homogeneous(shear_run):
    prof = rheology.shear_profiles(shear_run, dy=2.0)
    s = json.loads((shear_run / "summary.json").read_text())
    inner = slice(1, -1)
    # Lees-Edwards: no walls, so nu(y) is flat and v_x linear with slope gdot = I
    assert np.all(np.abs(prof.nu[inner] / s["nu"] - 1) < 0.06), prof.nu
    slope = np.polyfit(prof.y, prof.vx, 1)[0]
    assert slope == pytest.approx(DECK["I"], rel=0.15)
    # the layer stresses average to the cell's contact pressure and mu*
    assert np.mean(prof.tau) / np.mean(prof.P) == pytest.approx(s["mu_star"], abs=0.05)


def test_analyze_writes_every_required_key(shear_run):
    t0 = time.perf_counter()
    assert main(["analyze", str(shear_run), "--quiet"]) == 0
    seconds = time.perf_counter() - t0
    data = json.loads((shear_run / "analysis.json").read_text())
    print(f"cohesive analyze of {DECK['n']} disks x {DECK['frames']} frames: {seconds:.1f} s")
    for key in REQUIRED:
        assert key in data and data[key] is not None, key
    for key in ("mu_star", "nu", "Z", "delta_nu", "ell_nu", "ell_p", "eps_p", "ell_v"):
        assert data[key + "_err"] is not None and data[key + "_err"] >= 0, key
    # eq. (8.1) reproduces the direct mu*
    assert data["mu_star_eq81"] == pytest.approx(data["mu_star"], rel=0.02)
    for fig in ("fig4_profiles.png", "fig5_snapshot.png", "fig6_constitutive_law.png"):
        if fig == "fig6_constitutive_law.png":
            continue                     # over a set of runs: `cohesive fit`
        assert (shear_run / fig).stat().st_size > 5000, fig


def test_one_pass_equals_each_family_alone(shear_run):
    """OnePass hands each frame to every family: their results are those of
    each family run alone over the same reader's frames (issue 15)."""
    from cohesive import microstructure, network
    from cohesive.onepass import OnePass, RunReader

    def families(reader):
        return [rheology.Rheology(reader), network.Network(reader),
                microstructure.Microstructure(reader, frames=10)]

    together = families(RunReader(shear_run))
    OnePass(together[0].reader, together).run()
    alone = [f.run() for f in families(RunReader(shear_run))]
    ts_a, ts_b = together[0].results.time_series, alone[0].results.time_series
    for key in ("mu_star", "nu", "Z", "P", "S"):
        assert np.array_equal(ts_a[key], ts_b[key]), key
    assert np.array_equal(together[0].results.profiles.vx, alone[0].results.profiles.vx,
                          equal_nan=True)
    assert together[0].results.localisation == alone[0].results.localisation
    for key in ("mu_star", "mu_star_eq81", "sliding_fraction", "std_N_over_Nc", "Z"):
        assert together[1].results.network[key] == alone[1].results.network[key], key
    ma, mb = together[2].results.microstructure, alone[2].results.microstructure
    for key in ("delta_nu", "ell_nu", "ell_p", "eps_p", "ell_v", "Z", "n_frames"):
        assert ma[key] == mb[key], key
    assert ma["n_frames"] == 10 and ma["n_contact_frames"] == len(together[0].reader.trajectory)


def test_analyze_reads_each_dump_once(shear_run, tmp_path):
    """cohesive analyze reads the contact dump once and the atom dump twice:
    MDAnalysis's index of its frames (a line scan when the Universe opens)
    and the one pass, which also checks the run (before the one pass: 21
    and 8 times; with a separate check of the run: 3 and 2)."""
    import shutil
    sys.path.insert(0, str(REPO))
    from bench.analysis_passes import measure
    run = tmp_path / "run"
    shutil.copytree(shear_run, run)
    m = measure(run, frames=5)       # the pass reads every frame; the costly
    #                                   spatial indicators only 5 of them
    # (MDAnalysis reads the first frame again when it opens the dump: ~1 %
    # each time at 100 frames)
    assert 1.0 <= m["reads"]["contacts"] < 1.05, m
    assert 2.0 <= m["reads"]["atoms"] < 2.1, m


def test_fit_cli_on_runs(shear_run, tmp_path):
    dirs = []
    for k, I in enumerate((0.05, 0.1, 0.2)):
        d = tmp_path / f"run{k}"
        d.mkdir()
        s = json.loads((shear_run / "summary.json").read_text())
        s.update({"I": I, "mu_star": 0.3 + 0.8 * I, "nu": 0.8 - 0.2 * I})
        (d / "summary.json").write_text(json.dumps(s))
        dirs.append(str(d))
    assert main(["fit", *dirs, "--out", str(tmp_path / "fits")]) == 0
    fits = json.loads((tmp_path / "fits" / "fits.json").read_text())
    assert fits["0"]["mu_min"] == pytest.approx(0.3, abs=1e-6)
    assert (tmp_path / "fits" / "fig6_constitutive_law.png").stat().st_size > 5000
    assert (tmp_path / "fits" / "fig7_mu_of_nu.json").is_file()


# ------------------------------------------------------------ bad input

def test_analyze_bad_input(tmp_path, capsys, shear_run):
    assert main(["analyze", str(tmp_path / "missing")]) == 2
    assert "no such run directory" in capsys.readouterr().err
    bad = tmp_path / "empty"
    bad.mkdir()
    (bad / "summary.json").write_text((shear_run / "summary.json").read_text())
    (bad / "dump.atoms.lammpstrj").write_text("")
    (bad / "dump.contacts").write_text((shear_run / "dump.contacts").read_text())
    assert main(["analyze", str(bad), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "dump.atoms.lammpstrj" in err and "empty" in err.lower(), err


# ------------------------------------------------------------ 1 vs 2 ranks

@pytest.mark.mpi
def test_one_and_two_ranks_give_the_same_analysis(shear_run, tmp_path_factory):
    """200 steps continued from the last frame on 1 and on 2 ranks (as in
    test_network): rheology and microstructure read from the two sets of
    dumps agree to round-off."""
    from test_network import CONTINUE, write_data
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        last = list(cio.iter_frames(shear_run / "dump.atoms.lammpstrj"))[-1]
    s = json.loads((shear_run / "summary.json").read_text())
    results = {}
    for nprocs in (1, 2):
        work = tmp_path_factory.mktemp(f"analysis_ranks{nprocs}")
        (work / "out").mkdir()
        write_data(last, work / "state.data")
        (work / "out" / "summary.json").write_text(json.dumps(dict(s, dump_every=50)))
        deck = CONTINUE.replace("PROCESSORS", "processors 2 1 1" if nprocs == 2 else "")
        run_lammps(deck, work, nprocs=nprocs, timeout=120,
                   variables={"kn": 1.0 / s["h0"], "nc": s["eta"], "dt": s["timestep"],
                              "gdot": s["I"]})
        ts = rheology.time_series(work / "out")
        from cohesive import microstructure
        micro = microstructure.analyze(work / "out", figures=False, progress=False,
                                       write=False)
        results[nprocs] = (ts, micro)
    (ts1, m1), (ts2, m2) = results[1], results[2]
    for key in ("mu_star_mean", "nu_mean", "Z_mean"):
        assert ts1[key] == pytest.approx(ts2[key], rel=1e-7, abs=1e-12), key
    for key in ("delta_nu", "ell_nu", "ell_p", "ell_v"):
        assert m1[key] == pytest.approx(m2[key], rel=1e-6), key


def test_read_thermo_of_the_deck_log(shear_run):
    tables = cio.read_thermo(shear_run / "log.lammps")
    # closing, transient and production: one run each (fix control ends them)
    assert len(tables) >= 3
    last = tables[-1]
    assert "v_mustar" in last and "v_nu" in last and "v_remaining" in last
    assert np.all(np.diff(last["Step"]) > 0)
    # the time left (fix control's estimate for the whole run, updated at
    # block ends) counts down through the production: at the last line at
    # most the last block's (1 of 10) is left
    left = last["v_remaining"]
    assert np.all(left >= 0) and left[0] > 0, left
    assert left[-1] < 0.2 * left[0], left
    s = json.loads((shear_run / "summary.json").read_text())
    assert abs(last["v_nu"].mean() - s["nu"]) < 0.02


def test_contact_dump_stress_equals_the_virial_of_a_stiff_sheared_cell(tmp_path):
    """At h0 = 1e-5 the tilt change of the Lees-Edwards cell during one step
    (V dt) is ~50 overlaps: the contact dump must place the images with the
    box of the force evaluation.  Then mu* = S/P from the dumped contacts
    equals the instantaneous mu* of the deck's thermo (pair virial) at the
    same steps."""
    out = tmp_path / "out"
    run_lammps(f"include {INPUTS / 'shear.in'}\n", tmp_path,
               variables=dict(n=200, h0=1e-5, strain=10, frames=100, out=out,
                              deckdir=f"{INPUTS}/"), timeout=300)
    tables = cio.read_thermo(out / "log.lammps")
    steps = np.concatenate([t["Step"] for t in tables])
    mu_thermo = np.concatenate([t["v_mustar"] for t in tables])
    ts = rheology.time_series(out)
    common = np.intersect1d(steps, ts["step"])
    assert len(common) >= 5
    # a step that ends one run and starts the next is printed twice; the dump
    # written at the setup of the next run goes with the second line
    a = np.array([mu_thermo[steps == c][-1] for c in common])
    b = np.array([ts["mu_star"][ts["step"] == c][0] for c in common])
    diff = b - a
    print(f"mu*_dump - mu*_thermo over {len(common)} steps: mean {diff.mean():.1e}, "
          f"median |.| {np.median(np.abs(diff)):.1e}, max |.| {np.max(np.abs(diff)):.1e}")
    # what remains is the corrector's move of the positions after the forces
    # and the sub-step weighting of the contacts that begin or end in the
    # step (the virial has them, the dump lists touching pairs only): small
    # and of either sign.  Images placed with the new box gave a bias of
    # +0.036 (all 100 frames of the default run).  A contact in its first,
    # partial step is the one large term: its viscous force phi N_v ~
    # phi 1.3 sqrt(m kn / 2) v_n is ~15 at v_n ~ 0.1, i.e. ~0.04 in mu* over
    # this 20 x 10 cell, so a few of the ~100 steps compared (a strain of 10,
    # thermo and dump every 0.1) differ by several 0.01 (0.06 seen)
    assert abs(diff.mean()) < 0.002
    assert np.median(np.abs(diff)) < 0.002
    assert np.mean(np.abs(diff) < 0.005) >= 0.9
    assert np.max(np.abs(diff)) < 0.1


def _frames(profile, ly=20.0, gdot=0.1, n=400, frames=20, void=None, seed=3):
    """Synthetic bi-periodic frames: n grains uniform in y (none inside the
    ``void`` interval), v_x = profile(y) plus thermal noise of 0.05 gdot ly."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(frames):
        y = rng.uniform(0.0, ly, 4 * n)
        if void is not None:
            y = y[(y < void[0]) | (y > void[1])]
        y = y[:n]
        out.append((y, profile(y) + rng.normal(0.0, 0.05 * gdot * ly, y.size)))
    return out


def _localisation_of(frames, ly=20.0, gdot=0.1):
    acc = ([], [], [], [])
    for y, vx in frames:
        d, r, _, dn, sf = rheology.homogeneity_frame(y, vx, 0.0, ly, gdot, 20)
        for a, v in zip(acc, (d, r, dn, sf)):
            a.append(v)
    return rheology.finish_localisation(*acc, 20)


def test_localisation_sees_homogeneous_band_and_fractured_slab():
    """Homogeneous shear: excess D ~ 0, shear fraction 1, not localised.  A
    band inside the cell (v_x a step at mid-height): excess D well above
    0.1.  A slab that fractured and slides on its image across a void layer
    (v_x the same everywhere): D ~ 0, which alone would call it homogeneous,
    but a shear fraction ~ 0 -> localised (the state of 3 of 4 random-gas
    starts at I = 0.3, eta = 30; docs/reproduction.md)."""
    ly, gdot = 20.0, 0.1
    homo = _localisation_of(_frames(lambda y: gdot * (y - ly / 2)))
    assert homo["localised"] is False
    assert homo["localisation_D_excess"] < 0.03
    assert abs(homo["localisation_shear_fraction"] - 1.0) < 0.05
    band = _localisation_of(_frames(lambda y: gdot * ly * (np.where(y > ly / 2, 0.5, -0.5))))
    assert band["localised"] is True and band["localisation_D_excess"] > 0.2
    slab = _localisation_of(_frames(lambda y: np.full_like(y, 0.3), void=(17.0, 20.0)))
    assert slab["localisation_D_excess"] < 0.03          # D alone misses it
    assert abs(slab["localisation_shear_fraction"]) < 0.05
    assert slab["localised"] is True


def test_band_position_width_and_concentration():
    """band_frame on synthetic profiles: homogeneous shear spreads over the
    cell (width ~ H, concentration ~ 0); a sharp step at mid-height is one
    band of the width of a layer at that height (concentration ~ 1); a band
    through the Lees-Edwards boundary or across a void is found where it is,
    which a straight-line fit cannot do; a tanh band of half-width 1.5 has a
    participation width of 3 x 1.5 ((int sech^2)^2 / int sech^4 = 3 a)."""
    ly, gdot, V = 20.0, 0.1, 2.0

    def bands(frames):
        rows = [rheology.band_frame(y, vx, 0.0, ly, gdot, 20) for y, vx in frames]
        return np.array(rows).T

    pos, width, conc = bands(_frames(lambda y: gdot * (y - ly / 2)))
    assert np.mean(width) / ly > 0.8 and np.mean(conc) < 0.3
    pos, width, conc = bands(_frames(lambda y: V * np.where(y > ly / 2, 0.5, -0.5)))
    assert np.allclose(pos, ly / 2, atol=0.2) and np.allclose(width, 1.0, atol=0.15)
    assert np.mean(conc) > 0.9
    # the whole jump at the periodic boundary: every layer at the same v_x
    pos, width, conc = bands(_frames(lambda y: np.full_like(y, 0.3)))
    assert np.all(np.minimum(pos, ly - pos) < 0.2) and np.mean(conc) > 0.9
    # a slab across the periodic boundary with a void from 14 to 17: rigid,
    # so the grains above the void move with the image of those at the
    # bottom (+ gdot H); the band is the gap, 15.5 (layer centres 13.5, 17.5)
    pos, width, conc = bands(_frames(lambda y: np.where(y > 15.5, 0.3 + V, 0.3),
                                     void=(14.0, 17.0)))
    assert np.allclose(pos, 15.5, atol=0.2) and np.allclose(width, 4.0, atol=0.3)
    # a smooth band: v = (V/2) tanh((y - 6)/1.5)
    pos, width, conc = bands(_frames(lambda y: 0.5 * V * np.tanh((y - 6.0) / 1.5), n=2000))
    assert abs(np.mean(pos) - 6.0) < 0.3
    assert abs(np.mean(width) - 3.0 * 1.5) < 0.4
