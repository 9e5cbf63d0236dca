# SPDX-License-Identifier: GPL-2.0-or-later
"""The benchmark driver (bench/run.py) in quick mode on a subset of its charts.

Runs ``bench/run.py --quick --only dt.collision,size,stability.gp,peer,substep --np 1``
(about 1 min of one free core: a dozen collision runs, four small shear-deck
runs, three prepared states, a dozen continued runs, three whole shear decks
for the time to solution, six small shear decks with and without the sub-step
contact time) and checks that the charts,
the JSON results and summary.md are written and that the numbers are
finite.  Nothing is asserted on timings: only that they are positive numbers.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from conftest import REPO

SUBSET = "dt.collision,size,stability.gp,peer,substep"

pytest.importorskip("matplotlib")
pytest.importorskip("tqdm")


def finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


@pytest.fixture(scope="module")
def bench_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    cmd = [sys.executable, str(REPO / "bench" / "run.py"), "--quick", "--only", SUBSET,
           "--np", "1", "--out", str(out), "--no-progress"]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    text = proc.stdout + proc.stderr
    (out / "driver_output.txt").write_text(text)
    assert proc.returncode == 0, "bench/run.py failed:\n" + "\n".join(text.splitlines()[-40:])
    return out, proc.stdout


def test_charts_and_files(bench_out):
    out, stdout = bench_out
    for name in ("dt_collision.png", "size.png", "gp.png", "peer.png", "substep.png", "substep_h0.png"):
        path = out / name
        assert path.exists() and path.stat().st_size > 10_000, f"{name} missing or empty"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("dt.json", "size.json", "stability.json", "peer.json", "substep.json", "summary.json",
                 "summary.md"):
        assert (out / name).exists(), name
    summary = (out / "summary.md").read_text()
    for heading in ("## 1.", "## 3.", "## 4.", "## 5.", "## 6."):
        assert heading in summary
    # the driver prints the numbers as it goes
    assert "collision gear" in stdout and "atom-steps/s" in stdout
    driver = json.loads((out / "summary.json").read_text())
    assert driver["crashed"] == []


def test_collision_numbers(bench_out):
    out, _ = bench_out
    res = json.loads((out / "dt.json").read_text())["collision"]
    assert res["runs"], "no collision runs"
    for r in res["runs"]:
        assert r["ok"], r
        assert all(finite(e) and 0 < e < 1 for e in r["e_meas"]), r["e_meas"]
        assert finite(r["err_ref_max"]) and finite(r["err_exact_max"])
    # gear at the reference step reproduces e = 0.1 (sub-step contact time, docs/pair_cohesive.md)
    ref = next(r for r in res["runs"] if r["integrator"] == "gear" and r["N"] == res["reference"]["N"])
    assert ref["err_exact_max"] < 1e-3


def test_size_numbers(bench_out):
    out, _ = bench_out
    res = json.loads((out / "size.json").read_text())
    for r in res["runs"]:
        assert r["ok"], r
        for key in ("mu_star", "mu_star_err", "nu", "nu_err", "wall_per_strain"):
            assert finite(r[key]), (key, r)
        assert 0.1 < r["mu_star"] < 1.0 and 0.6 < r["nu"] < 0.9
        assert r["wall_per_strain"] > 0
    long = next(r for r in res["runs"] if r["kind"] == "long")
    w = long["windows"]
    assert len(w["window"]) >= 2
    assert all(finite(x) for x in w["mu_star"] + w["nu"])


def test_gp_numbers(bench_out):
    out, _ = bench_out
    gp = json.loads((out / "stability.json").read_text())["gp"]
    assert gp["control"]["ok"] and finite(gp["control"]["H_ref"])
    runs = {r["gpratio"]: r for r in gp["runs"]}
    assert runs[1]["ok"], runs[1]
    # at the paper's gain the 5 % dilation relaxes within the quick run
    assert finite(runs[1]["t_half_tauc"]) and runs[1]["t_half_tauc"] > 0
    assert finite(runs[1]["t_conv_tauc"])


def test_peer_numbers(bench_out):
    out, _ = bench_out
    res = json.loads((out / "peer.json").read_text())
    routes = {r["route"] for r in res["runs"]}
    assert {"project", "hooke"} <= routes
    for r in res["runs"]:
        assert r["ok"], r
        assert finite(r["atom_steps_per_s"]) and r["atom_steps_per_s"] > 0
        assert finite(r["wall_per_strain"]) and r["wall_per_strain"] > 0
        assert finite(r["P_last"])
    assert res["ratios"] and all(finite(x["ratio"]) and x["ratio"] > 0 for x in res["ratios"])


def test_time_to_solution_numbers(bench_out):
    """Part tts of the peer chart: the whole shear deck by both routes, finite numbers."""
    out, stdout = bench_out
    tts = json.loads((out / "peer.json").read_text())["tts"]
    assert {"ours", "peer"} <= set(tts["best"]), tts["best"].keys()
    for r in tts["runs"]:
        assert r["ok"], r
        assert finite(r["wall"]) and r["wall"] > 0
        assert 0 < r["production_loop"] < r["wall"]
        assert finite(r["mu_star"]) and finite(r["nu"]) and 0.5 < r["nu"] < 0.9
    assert all(0 < r["production_loop"] < r["wall"] for r in tts["best"].values())
    fast = next(r for r in tts["runs"] if "dtfactor" in r["vars"])
    assert abs(fast["timestep"] * fast["vars"]["dtfactor"]
               - tts["best"]["ours"]["timestep"] * 50) < 1e-12, "fast variant must only change dt"
    assert all(finite(x) and x > 0 for x in tts["peer_over"].values())
    assert "time to solution: peer/" in stdout


def test_substep_numbers(bench_out):
    """Chart substep: every (eta, I, h0, dt) case with substep yes and no, the
    paired differences and the per-step cost of the three variants."""
    out, stdout = bench_out
    res = json.loads((out / "substep.json").read_text())
    assert not res["partial"]
    p = res["params"]
    want = {(eta, I, p["h0"], dtf, sub) for eta in p["etas"] for I in p["Is"] for dtf in p["dtfactors"]
            for sub in p["substeps"]}
    want |= {(p["h0_eta"], p["h0_I"], h0, dtf, sub) for h0 in p["h0s"] for dtf in p["h0_dtfactors"]
             for sub in p["h0_substeps"]}
    got = {(r["eta"], r["I"], r["h0"], r["dtfactor"], r["substep"]) for r in res["runs"]}
    assert got == want
    for r in res["runs"]:
        assert r["ok"], r
        for key in ("mu_star", "nu", "Z", "wall_per_strain", "atom_steps_per_strain", "loop_ns_per_atom_step"):
            assert finite(r[key]) and r[key] > 0, (key, r)
        # the step is tau_c/dtfactor of the run's own h0
        tauc = math.sqrt((math.pi ** 2 + math.log(0.1) ** 2) * r["h0"] / 4.0)
        assert r["timestep"] == pytest.approx(tauc / r["dtfactor"], rel=1e-9)
    assert len(res["pairs"]) == len(want) // 2
    assert all(finite(d["d_mu_star"]) and finite(d["d_nu"]) for d in res["pairs"])
    table = res["cost"]["table"]
    assert {(r["substep"], r["reach"]) for r in table} == {("no", "pair"), ("yes", "pair"), ("yes", "global")}
    assert all(finite(r["loop_best"]) and r["loop_best"] > 0 for r in table)
    assert "substep yes - no beyond 2 combined standard errors" in stdout
