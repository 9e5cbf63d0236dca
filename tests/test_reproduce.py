# SPDX-License-Identifier: GPL-2.0-or-later
"""The comparison logic of ``cohesive figures`` on a synthetic table: rows
made from a known law must give back its parameters (mu*_min, b, nu_max, a,
alpha) and the verdicts the stated criteria imply, both ways; and the figures
and comparisons of the committed reduced campaign redrawn from its committed
files alone."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "analysis"))
from cohesive import reproduce, rheology  # noqa: E402

ETAS = (0.0, 2.0, 10.0, 30.0, 70.0)
IS = (0.01, 0.1, 0.3)


def law(eta, alpha=0.012):
    """mu*_min flat to eta = 10 then alpha eta; nu_max dropping by eta = 2."""
    mu_min = 0.25 + alpha * max(eta - 10.0, 0.0)
    b = 1.0 + 0.2 * max(eta - 10.0, 0.0)
    nu_max = 0.82 - 0.03 * min(eta, 2.0) - 0.0005 * max(eta - 2.0, 0.0)
    a = 0.3 if eta == 0 else 0.2 * (1 - eta / 80.0)
    return mu_min, b, nu_max, a


def table(alpha=0.012):
    rows = []
    for eta in ETAS:
        mu_min, b, nu_max, a = law(eta, alpha)
        for I in IS:
            rows.append({"sweep": "grid", "deck": "shear", "key": f"I{I}_eta{eta}", "eta": eta,
                         "I": I, "mu": 0.4, "mu_star": mu_min + b * I, "mu_star_err": 1e-3,
                         "nu": nu_max - a * I, "nu_err": 1e-4})
    return rows


def fits_of(rows):
    return rheology.constitutive_fits([{k: r[k] for k in ("eta", "I", "mu_star", "mu_star_err",
                                                           "nu", "nu_err")} for r in rows])


def test_fits_recover_the_law():
    fits = fits_of(table())
    for eta in ETAS:
        mu_min, b, nu_max, a = law(eta)
        f = fits[f"{eta:g}"]
        assert f["mu_min"] == pytest.approx(mu_min, abs=1e-9)
        assert f["b"] == pytest.approx(b, abs=1e-9)
        assert f["nu_max"] == pytest.approx(nu_max, abs=1e-9)
        assert f["a"] == pytest.approx(a, abs=1e-9)
    alpha = reproduce.fit_alpha(fits)
    # mu*_min over eta >= 10 is 0.25 + 0.012 (eta - 10): slope alpha
    assert alpha["c1"] == pytest.approx(0.012, abs=1e-9)


@pytest.mark.parametrize("alpha, verdict", [(0.012, "agrees"), (0.03, "differs")])
def test_alpha_verdict(alpha, verdict):
    rows = table(alpha)
    checks = {c["quantity"]: c for c in reproduce.comparisons(
        reproduce.split_rows(rows), fits_of(rows), None)}
    assert checks["alpha of mu*_min(eta) = mu*_min(0) + alpha eta"]["verdict"] == verdict
    assert checks["mu* at eta = 0, small I"]["verdict"] == "agrees"
    assert checks["mu*_min(eta) flat below eta ≈ 10, rising steeply above"]["verdict"] == "agrees"
    assert checks["nu_max(eta) falls strongly for eta ≲ 2, then more slowly"]["verdict"] == "agrees"


def test_split_rows_by_deck_and_friction():
    rows = table() + [dict(table()[0], mu=0.0, sweep="frictionless"),
                      {"sweep": "walls", "deck": "walls", "key": "point", "eta": 0, "I": 0.1},
                      {"sweep": "chute", "deck": "chute", "key": "Bog100", "Bog": 100}]
    groups = reproduce.split_rows(rows)
    assert len(groups["shear"]) == len(ETAS) * len(IS)
    assert len(groups["frictionless"]) == 1 and len(groups["walls"]) == 1
    assert len(groups["chute"]) == 1


def test_figures_from_the_committed_results(tmp_path):
    """``cohesive figures`` from the committed files of results/reduced/ alone
    (a fresh clone: no dumps, no earlier figures/): every figure is drawn,
    Figs. 4 and 10 from the profiles and local law in rheology.json and
    analysis.json, and the comparisons are those committed with it."""
    import json
    import shutil
    import subprocess

    repo = Path(__file__).resolve().parent.parent
    listed = subprocess.run(["git", "ls-files", "results/reduced"], cwd=repo,
                            capture_output=True, text=True)
    if listed.returncode != 0 or not listed.stdout.strip():
        pytest.skip("not a git checkout of the repository")
    for name in listed.stdout.split():
        if "/figures/" in name:
            continue
        dst = tmp_path / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(repo / name, dst)
    assert not list((tmp_path / "results").rglob("dump.*"))
    res = reproduce.reproduce(repo / "inputs" / "campaigns" / "reduced.toml",
                              results=tmp_path / "results")
    figures = tmp_path / "results" / "reduced" / "figures"
    assert "fig4_walls_profiles.png" in res["figures"]
    assert "fig10_chute_vs_shear.png" in res["figures"]
    for name in res["figures"]:
        assert (figures / name).stat().st_size > 10_000, name
    committed = json.loads((repo / "results/reduced/figures/reproduction.json").read_text())
    assert [(c["quantity"], c["ours"], c["verdict"]) for c in res["checks"]] == \
        [(c["quantity"], c["ours"], c["verdict"]) for c in committed["checks"]]
    for side in ("walls", "no wall"):
        assert res["fig4"][side] == pytest.approx(committed["fig4"][side], rel=1e-12)
    assert res["chute_vs_shear"]["mean_relative_deviation"] == \
        pytest.approx(committed["chute_vs_shear"]["mean_relative_deviation"], rel=1e-12)


def test_split_rows_by_the_campaigns_figures_table():
    """[figures] picks the rows of each kind by sweep: a stiffness study, LAMMPS's
    own route or bands at another n (decks shear/chute, mu = 0.4) are not
    plane-shear or chute rows of the figures."""
    rows = table() + [dict(table()[0], sweep="lammps_route", route="lammps"),
                      dict(table()[1], sweep="bands", n=3200),
                      {"sweep": "chute_stiffness", "deck": "chute", "key": "a", "Bog": 0},
                      {"sweep": "chute", "deck": "chute", "key": "b", "Bog": 100}]
    groups = reproduce.split_rows(rows, {"shear": ["grid"], "chute": ["chute"]})
    assert len(groups["shear"]) == len(ETAS) * len(IS)
    assert [r["key"] for r in groups["chute"]] == ["b"]
    assert {r["sweep"] for r in groups["other"]} == {"lammps_route", "bands", "chute_stiffness"}
    # without the table: by deck and friction, as before
    assert len(reproduce.split_rows(rows)["shear"]) == len(ETAS) * len(IS) + 2


def test_split_rows_the_first_named_sweep_draws_a_shared_point():
    """chute = ["chute_relaxed", "chute"]: at a Bo_g both hold, the relaxed
    rerun is drawn and the chain's row is not; elsewhere the chain fills in."""
    rows = [{"sweep": "chute", "deck": "chute", "key": f"Bog{b}", "Bog": b} for b in (0, 20, 50)]
    rows.append({"sweep": "chute_relaxed", "deck": "chute", "key": "Bog20", "Bog": 20})
    groups = reproduce.split_rows(rows, {"chute": ["chute_relaxed", "chute"]})
    assert sorted((r["Bog"], r["sweep"]) for r in groups["chute"]) == [
        (0, "chute"), (20, "chute_relaxed"), (50, "chute")]
    assert [(r["sweep"], r["key"]) for r in groups["other"]] == [("chute", "Bog20")]
    # the other order draws the chain's point
    groups = reproduce.split_rows(rows, {"chute": ["chute", "chute_relaxed"]})
    assert sorted((r["Bog"], r["sweep"]) for r in groups["chute"]) == [
        (0, "chute"), (20, "chute"), (50, "chute")]


def _chute_row(bog, nu, plug, theta=25.0, **extra):
    return {"deck": "chute", "sweep": "chute", "run_dir": f"c/Bog{bog:g}", "Bog": bog,
            "theta": theta, "ramp": 0.0, "nu_bulk": nu, "nu_bulk_err": 0.001,
            "plug_thickness": plug, **extra}


def test_chute_checks_of_section_6():
    """Figs. 8-9 and the ramps: nu_bulk falling and the plug thickening with
    Bo_g (within their resolutions), the hydrostatic balance, Bagnold's
    constant I without cohesion, theta_stop and theta_acc rising with Bo_g."""
    rows = [_chute_row(0, 0.759, 1.0), _chute_row(50, 0.741, 3.0), _chute_row(100, 0.7415, 6.0)]
    figs = {r["run_dir"]: {"syy_over_Ph": 0.997, "tau_over_tauh": 1.004, "I_bulk_mean": 0.18,
                           "I_bulk_cv": 0.06, "bulk_layers": 26} for r in rows}
    ramps = [dict(_chute_row(b, 0.7, 1.0), ramp=r, state=s, theta_event=t, sweep="chute_ramps")
             for b, r, s, t in ((0, -0.02, "stopped", 20.1), (50, -0.02, "stopped", 21.5),
                                (100, -0.02, "stopped", 23.0), (0, 0.02, "accelerating", 29.0),
                                (100, 0.02, "accelerating", 28.0))]
    checks = {c["quantity"].split(" (")[0]: c for c in reproduce.chute_checks(rows, figs, ramps)}
    assert checks["chute: bulk solid fraction falls as Bo_g rises"]["verdict"] == "agrees"
    assert checks["chute: the plug thickens as Bo_g rises"]["verdict"] == "agrees"
    assert checks["chute: measured stresses = hydrostatic stresses"]["verdict"] == "agrees"
    assert checks["chute without cohesion: I constant along the depth"]["verdict"] == "agrees"
    assert checks["chute: cohesion raises theta_stop"]["verdict"] == "agrees"
    assert checks["chute: cohesion raises theta_acc"]["verdict"] == "differs"   # 29.0 -> 28.0
    # a rise of nu beyond 2 sigma, a plug thinner by 2 d, a stress 4 % off
    rows[2]["nu_bulk"] = 0.745
    rows[2]["plug_thickness"] = 1.0
    figs[rows[1]["run_dir"]]["syy_over_Ph"] = 1.04
    figs[rows[0]["run_dir"]]["I_bulk_cv"] = 0.3
    checks = {c["quantity"].split(" (")[0]: c for c in reproduce.chute_checks(rows, figs, ramps)}
    for name in ("chute: bulk solid fraction falls as Bo_g rises",
                 "chute: the plug thickens as Bo_g rises",
                 "chute: measured stresses = hydrostatic stresses",
                 "chute without cohesion: I constant along the depth"):
        assert checks[name]["verdict"] == "differs", name
    # a single Bo_g at a slope: no trend to judge
    assert not any("rises" in c["quantity"] for c in reproduce.chute_checks(rows[:1], {}, []))
    # without a [figures] table, chute runs with a ramp are the ramps' rows
    groups = reproduce.split_rows(rows + ramps)
    assert len(groups["chute"]) == 3 and len(groups["ramps"]) == 5


def test_ramp_figure_from_the_committed_series(tmp_path):
    """The ramps' figure reads each run's analysis.json "ramp" (no log, no dumps)."""
    import json
    from types import SimpleNamespace
    rows = []
    for bog, ramp, event in ((0, -0.02, 20.5), (0, 0.02, 29.5), (50, -0.02, 22.0)):
        run = tmp_path / f"c/Bog{bog}_ramp{ramp}"
        run.mkdir(parents=True)
        theta = [25 + ramp * 10 * (k - 0.5) for k in range(1, 30)]
        (run / "analysis.json").write_text(json.dumps({"ramp": {
            "block": list(range(1, 30)), "theta": theta,
            "flow_rate": [300 * math.exp((t - 25) / 3) for t in theta]}}))
        rows.append({"run_dir": f"c/Bog{bog}_ramp{ramp}", "Bog": bog, "ramp": ramp,
                     "theta_event": event})
    camp = SimpleNamespace(results=tmp_path)
    assert reproduce.fig_ramps(camp, rows, tmp_path / "ramps.png")
    assert (tmp_path / "ramps.png").stat().st_size > 10_000
    (tmp_path / rows[0]["run_dir"] / "analysis.json").write_text("{}")
    assert not reproduce.fig_ramps(camp, rows[:1], tmp_path / "none.png")


def _chute_profiles(bog: float) -> dict:
    """Depth profiles of a steady chute flow, as analysis.json holds them."""
    y = [0.5 + k for k in range(30)]
    nu = [0.76 - 0.001 * bog * (k > 25) for k in range(30)]
    p_h = [(30 - v) * 0.76 * math.cos(math.radians(25)) for v in y]
    return {"y": y, "nu": nu, "vx": [0.1 * v ** 1.5 for v in y],
            "I": [0.02 + 0.001 * (k % 3) for k in range(30)],
            "syy": [0.98 * p for p in p_h], "P_h": p_h,
            "tau": [0.99 * math.tan(math.radians(25)) * p for p in p_h],
            "tau_h": [math.tan(math.radians(25)) * p for p in p_h],
            "bulk": [5 <= k <= 22 for k in range(30)], "surface": 30.0,
            "plug_thickness": 1.0 + bog / 100}


def test_a_campaign_under_way_draws_what_it_has(tmp_path):
    """A campaign with chute rows and no plane-shear row yet: figs. 8-9 and
    the chute's checks from results/ alone, the other figures named as
    waiting (no error, no empty figure)."""
    import json
    root = Path(__file__).resolve().parent.parent
    camp_file = tmp_path / "campaigns" / "partial.toml"
    camp_file.parent.mkdir()
    camp_file.write_text('name = "partial"\n[figures]\nchute = ["chute"]\n\n[[sweep]]\n'
                         'name = "chute"\ndeck = "chute"\nvars = { theta = 25 }\n'
                         'grid = { Bog = [0, 100] }\n')
    results = tmp_path / "results"
    rows = []
    for bog in (0, 100):
        run = results / "partial" / "chute" / f"Bog{bog}"
        run.mkdir(parents=True)
        (run / "analysis.json").write_text(json.dumps({"profiles": _chute_profiles(bog)}))
        rows.append({"sweep": "chute", "deck": "chute", "key": f"Bog{bog}", "Bog": bog,
                     "theta": 25, "run_dir": f"partial/chute/Bog{bog}",
                     "plug_thickness": 1.0 + bog / 100, "nu_bulk": 0.76 - 0.0001 * bog})
    (results / "partial" / "table.json").write_text(json.dumps(rows))
    res = reproduce.reproduce(camp_file, results, root / "inputs")
    out = results / "partial" / "figures"
    assert res["figures"] == ["fig8_chute_profiles.png", "fig9_chute_profiles.png"]
    assert all((out / f).stat().st_size > 10_000 for f in res["figures"])
    assert not list(out.glob("fig6*")) and not list(out.glob("fig10*"))
    waiting = {w["needs"]: w["figures"] for w in res["waiting"]}
    assert "6, 7, 11, 12, 14, 15, 17, 4, 10" in waiting.values() and "ramps rows" in waiting
    checks = {c["quantity"]: c for c in res["checks"]}
    assert checks["chute plug thickness (Bo_g = 100, theta = 25)"]["ours"] == "2.0 d"
    assert not any("Fig. 10" in c["quantity"] for c in res["checks"])
    assert json.loads((out / "reproduction.json").read_text())["waiting"] == res["waiting"]
