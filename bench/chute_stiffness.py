# SPDX-License-Identifier: GPL-2.0-or-later
"""The chute's stiffness study (issue 16, item 2): what h0 the chute's
observables need.

Reads the finished points of the ``chute_stiffness`` sweeps of
``inputs/campaigns/full.toml`` (theta = 25 degrees, Bo_g = 0 and 100, h0 =
1e-4, 1e-5, 1e-6, each stiffer point continued from the softer one) and
gives, per point: the outcome and the length of its transient, the flow rate
Q, nu_bulk and H with their errors (fix flow/control), the change of Q
and of the kinetic energy across the production (what is left of the
transient, where the run's blocks.dat was analysed), the plug thickness
(the deck's and the analysis' definition), the Fig. 10 deviation of the
chute's sheared bulk layers from the plane-shear law mu*(I, eta) of a
campaign table, and the cost (lmp seconds, steps).  Then, per Bo_g, each
observable's change from one stiffness to the next against its error.

    .venv/bin/python -m bench.chute_stiffness [--results results/full]
        [--shear-table results/reduced/table.json] [--out results/full/chute_stiffness]
        [--sweep chute ...]

Writes stiffness.json and stiffness.png into --out, prints a Markdown table.
``--sweep NAME`` (repeatable) reads other chute sweeps instead, the same
numbers per point (the chute over Bo_g: ``--sweep chute``, written as
points.json and points.png into results/full/chute).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "analysis"))

from bench.common import fmt, fmt_pm, md_table, pyplot, savefig, write_json  # noqa: E402
from cohesive import chute, reproduce, sweep  # noqa: E402

#: the study's sweeps in full.toml: h0 = 1e-4 and 1e-5, then 1e-6 on its own
SWEEPS = ("chute_stiffness", "chute_stiffness_1e-6")


def shear_law(table: Path) -> dict:
    """The plane-shear law mu*(I) = mu_min + b I per eta of a campaign's
    table (plane-shear rows: deck shear, mu = 0.4, the paper's n)."""
    rows = json.loads(table.read_text())
    shear = reproduce.split_rows(rows)["shear"]
    return chute.plane_shear_law([{"eta": r["eta"], "I": r["I"], "mu_star": r["mu_star"]}
                                  for r in shear])


def plug_of_local_law(profiles: dict, theta: float, law: dict) -> float | None:
    """The plug the plane-shear law predicts (section 6.2's argument for
    ~Bo_g/10): from the surface down to the highest dense layer whose
    mu*_min(eta(y)) of the law is at most tan theta (that layer can flow at
    some I > 0; those above cannot), in d."""
    y = np.asarray(profiles["y"], float)
    eta = np.array([np.nan if v is None else v for v in profiles["eta"]], float)
    bulk = np.asarray(profiles["bulk"], bool)
    if not law or not bulk.any():
        return None
    mu_min = chute.predict_plane_shear(law, np.zeros_like(eta), eta)
    dense = y <= profiles["surface"]
    can_flow = dense & (mu_min <= np.tan(np.radians(theta)))
    if not can_flow.any():
        return float(profiles["surface"])
    top = np.nonzero(can_flow)[0][-1]
    return max(float(profiles["surface"] - (y[top] + 0.5)), 0.0)


def point(run_dir: Path, law: dict) -> dict:
    summary = json.loads((run_dir / "summary.json").read_text())
    ana = json.loads((run_dir / "analysis.json").read_text())
    timing = json.loads((run_dir / "timing.json").read_text())
    fig10 = chute.compare_fig10([reproduce.chute_local_law(run_dir)], law)
    row = {"key": run_dir.name, "Bog": summary["Bog"], "h0": summary["h0"],
           "state": summary["state"], "transient": summary["time_to_decision"],
           "plug_deck": summary.get("plug_thickness"), "plug": ana["plug_thickness"],
           "plug_local_law": plug_of_local_law(ana["profiles"], summary["theta"], law),
           "fig10_mean_relative_deviation": fig10["mean_relative_deviation"],
           "fig10_rms_relative_deviation": fig10["rms_relative_deviation"],
           "fig10_eta_below_10": fig10["by_eta"]["eta_below_10"]["mean_relative_deviation"],
           "fig10_eta_10_and_above": fig10["by_eta"]["eta_10_and_above"]["mean_relative_deviation"],
           "fig10_layers": fig10["compared"],
           # over every attempt of a resumed run (timing.json: the last one's)
           "lmp_seconds": sweep.wall_seconds(summary, timing),
           # the step counter of a continued run goes on from its source's:
           # this run's own steps are its simulated time over dt
           "steps": round((summary["time_to_decision"] + summary["time"]) / summary["timestep"]),
           "from": timing.get("from")}
    row["steps_per_second"] = row["steps"] / row["lmp_seconds"]
    # what was left of the transient in the production (analysis.json of
    # runs whose blocks.dat was at hand: chute.production_drift)
    drift = ana.get("production_drift", {}).get("values", {})
    for k in ("flow_rate", "kinetic_energy"):
        row[k + "_drift"] = drift.get(k, {}).get("relative_change")
        row[k + "_drift_err"] = drift.get(k, {}).get("change_err")
        if row[k + "_drift_err"] is not None:
            row[k + "_drift_err"] /= drift[k]["mean"]
    for k in ("flow_rate", "nu_bulk", "H", "I_bagnold", "mean_velocity"):
        row[k] = summary.get(k)
        row[k + "_err"] = summary.get(k + "_err")
    return row


def changes(rows: list[dict]) -> list[dict]:
    """Per Bo_g, each observable from one stiffness to the next stiffer: the
    difference over its combined error (Q, nu_bulk, H) or the difference
    (plug, in d; Fig. 10 deviation)."""
    out = []
    for bog in sorted({r["Bog"] for r in rows}):
        chain = sorted((r for r in rows if r["Bog"] == bog), key=lambda r: -r["h0"])
        for a, b in zip(chain, chain[1:]):
            c = {"Bog": bog, "h0": f"{a['h0']:g} -> {b['h0']:g}",
                 "plug_change": b["plug"] - a["plug"]}
            for k in ("flow_rate", "nu_bulk", "H"):
                err = math.hypot(a[k + "_err"] or 0.0, b[k + "_err"] or 0.0)
                c[k + "_relative_change"] = (b[k] - a[k]) / a[k]
                c[k + "_sigmas"] = (b[k] - a[k]) / err if err > 0 else None
            da, db = a["fig10_mean_relative_deviation"], b["fig10_mean_relative_deviation"]
            c["fig10_change"] = None if da is None or db is None else db - da
            out.append(c)
    return out


def plot(rows: list[dict], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(1, 4, figsize=(14, 3.6))
    for bog, style in zip(sorted({r["Bog"] for r in rows}), ("ko-", "rs-", "b^-")):
        rr = sorted((r for r in rows if r["Bog"] == bog), key=lambda r: r["h0"])
        h0 = [r["h0"] for r in rr]
        ax[0].plot(h0, [r["plug"] for r in rr], style, label=f"Bo$_g$ = {bog:g}")
        ax[1].errorbar(h0, [r["nu_bulk"] for r in rr], [r["nu_bulk_err"] for r in rr],
                       fmt=style, capsize=3)
        ax[2].errorbar(h0, [r["flow_rate"] for r in rr], [r["flow_rate_err"] for r in rr],
                       fmt=style, capsize=3)
        ax[3].plot(h0, [100 * (r["fig10_mean_relative_deviation"] or math.nan) for r in rr],
                   style)
    for a, label in zip(ax, ("plug thickness / d", r"$\nu_{bulk}$",
                             r"Q / $d\sqrt{gd}$", "Fig. 10 deviation / %")):
        a.set_xscale("log")
        a.set_xlabel("$h_0$")
        a.set_ylabel(label)
    ax[0].axhline(10, color="0.6", lw=0.8, ls=":")
    ax[0].legend(fontsize=8)
    fig.suptitle(r"chute, $\theta$ = 25$^\circ$: the observables against the stiffness")
    savefig(fig, path)


def plot_over_bog(rows: list[dict], path: Path) -> None:
    """The chute at one stiffness against Bo_g: the plug (ours, the
    plane-shear law's and the paper's Bo_g/10, section 6.2), nu_bulk (Fig.
    8a), Q and the Fig. 10 deviation."""
    plt = pyplot()
    fig, ax = plt.subplots(1, 4, figsize=(14, 3.6))
    rr = sorted(rows, key=lambda r: r["Bog"])
    bog = np.array([r["Bog"] for r in rr], float)
    ax[0].plot(bog, [r["plug"] for r in rr], "ko-", label="ours")
    ax[0].plot(bog, [np.nan if r["plug_local_law"] is None else r["plug_local_law"] for r in rr],
               "b^--", label="plane-shear law")
    ax[0].plot(bog, bog / 10, color="0.6", lw=0.8, ls=":", label="Bo$_g$/10 (paper)")
    ax[1].errorbar(bog, [r["nu_bulk"] for r in rr], [r["nu_bulk_err"] for r in rr],
                   fmt="ko-", capsize=3)
    ax[2].errorbar(bog, [r["flow_rate"] for r in rr], [r["flow_rate_err"] for r in rr],
                   fmt="ko-", capsize=3)
    ax[3].plot(bog, [100 * (r["fig10_mean_relative_deviation"] or math.nan) for r in rr], "ko-")
    for a, label in zip(ax, ("plug thickness / d", r"$\nu_{bulk}$",
                             r"Q / $d\sqrt{gd}$", "Fig. 10 deviation / %")):
        a.set_xlabel("Bo$_g$")
        a.set_ylabel(label)
    ax[0].legend(fontsize=8)
    h0 = ", ".join(sorted({f"{r['h0']:g}" for r in rr}))
    fig.suptitle(rf"chute, $\theta$ = 25$^\circ$, $h_0$ = {h0}: the observables against Bo$_g$")
    savefig(fig, path)


def markdown(rows: list[dict]) -> str:
    header = ["Bo_g", "h0", "state", "transient", "Q", "nu_bulk", "H", "plug (d)", "local law",
              "Fig. 10 dev.: mean, rms", "η < 10", "η ≥ 10", "drift of Q, KE", "lmp s",
              "steps/s"]

    def pct(x, sign="+"):
        return "—" if x is None else f"{100 * x:{sign}.1f} %"

    body = []
    for r in sorted(rows, key=lambda r: (r["Bog"], -r["h0"])):
        body.append([f"{r['Bog']:g}", f"{r['h0']:g}", r["state"], fmt(r["transient"], ".0f"),
                     fmt_pm(r["flow_rate"], r["flow_rate_err"], ".1f"),
                     fmt_pm(r["nu_bulk"], r["nu_bulk_err"], ".4f"), fmt_pm(r["H"], r["H_err"], ".2f"),
                     fmt(r["plug"], ".1f"), fmt(r["plug_local_law"], ".1f"),
                     f"{pct(r['fig10_mean_relative_deviation'])}, "
                     f"{pct(r['fig10_rms_relative_deviation'], '')}",
                     pct(r["fig10_eta_below_10"]), pct(r["fig10_eta_10_and_above"]),
                     ", ".join(pct(r[k + "_drift"]) for k in ("flow_rate", "kinetic_energy"))
                     if r.get("flow_rate_drift") is not None else "—",
                     fmt(r["lmp_seconds"], ".0f"), fmt(r["steps_per_second"], ".0f")])
    return md_table(header, body)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", default=str(ROOT / "results" / "full"))
    p.add_argument("--shear-table", default=str(ROOT / "results" / "reduced" / "table.json"))
    p.add_argument("--out", default=None)
    p.add_argument("--sweep", action="append", default=None,
                   help=f"a chute sweep of the campaign to read (repeatable; default: "
                        f"{', '.join(SWEEPS)})")
    args = p.parse_args(argv)
    sweeps = tuple(args.sweep) if args.sweep else SWEEPS
    stem = "stiffness" if sweeps == SWEEPS else "points"
    sweep_dir = Path(args.results) / sweeps[0]
    runs = sorted(d for name in sweeps for d in (Path(args.results) / name).glob("*")
                  if (d / "analysis.json").is_file())
    if not runs:
        print(f"no finished points in {sweep_dir}", file=sys.stderr)
        return 2
    law = shear_law(Path(args.shear_table))
    rows = [point(d, law) for d in runs]
    out = Path(args.out) if args.out else sweep_dir
    result = {"points": rows, "changes": changes(rows), "shear_table": args.shear_table}
    write_json(out / f"{stem}.json", result)
    # one stiffness (the chute over Bo_g): against Bo_g; else against h0
    (plot_over_bog if len({r["h0"] for r in rows}) == 1 else plot)(rows, out / f"{stem}.png")
    print(markdown(rows))
    for c in result["changes"]:
        print(f"Bo_g = {c['Bog']:g}, h0 {c['h0']}: plug {c['plug_change']:+.1f} d, "
              + ", ".join(f"{k} {100 * c[k + '_relative_change']:+.2f} % "
                          f"({c[k + '_sigmas']:+.1f} sigma)" for k in ("flow_rate", "nu_bulk", "H"))
              + (f", Fig. 10 {100 * c['fig10_change']:+.1f} points"
                 if c["fig10_change"] is not None else ""))
    print(f"wrote {out / (stem + '.json')} and {out / (stem + '.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
