# SPDX-License-Identifier: GPL-2.0-or-later
"""Time to solution against LAMMPS's own styles (issue 16, item 6).

Pairs every finished point of the ``lammps_route`` sweep of
``inputs/campaigns/full.toml`` (the eta = 0 column run by route lammps:
fix nve/sphere disc + fix deform/pressure, docs/benchmarks.md section 5)
with the ``plane_shear`` point of the same key (same seed, chain and target
error), and gives per pair and in all: the seconds of each, their ratio
(peer / ours: the project's time-to-solution figure), the strain to the
steady state and of the production, the steps, and mu* and nu with their
errors and the difference of the two routes in combined errors (the same
physics: the routes must agree within it).

    .venv/bin/python -m bench.time_to_solution [--campaign inputs/campaigns/full.toml]
        [--results results] [--out results/full/time_to_solution]

Writes tts.json into --out and prints a Markdown table.  The seconds are
those of ``cohesive sweep --cost`` (sweep.point_cost: every attempt of a
resumed run), on whatever the machine ran beside them (``--jobs 2``: two
points at a time); the steps and strains do not depend on the load.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "analysis"))

from bench.common import fmt, fmt_pm, md_table, write_json  # noqa: E402
from cohesive import sweep  # noqa: E402

OURS, PEER = "plane_shear", "lammps_route"


def run(point) -> dict | None:
    """The numbers of one done point (None if it is not done)."""
    if sweep.status(point) != "done":
        return None
    s = json.loads((point.run_dir / "summary.json").read_text())
    return {"seconds": sweep.point_cost(point)["seconds"],
            "wall_production": s["wall_production"],
            "time_to_steady": s["time_to_steady"], "strain": s["strain"], "steps": s["steps"],
            "stop_rule": s["stop_rule"], "I": s["I"], "seed": s["seed"],
            "mu_star": s["mu_star"], "mu_star_err": s["mu_star_err"],
            "nu": s["nu"], "nu_err": s["nu_err"]}


def pair(ours: dict, peer: dict) -> dict:
    """One key run by both routes: the ratios and the agreement."""
    out = {"ratio_seconds": peer["seconds"] / ours["seconds"],
           "ratio_steps": peer["steps"] / ours["steps"],
           "ratio_production_wall_per_strain": (peer["wall_production"] / peer["strain"])
           / (ours["wall_production"] / ours["strain"])}
    for q in ("mu_star", "nu"):
        err = math.hypot(ours[q + "_err"], peer[q + "_err"])
        out[q + "_difference_sigmas"] = (peer[q] - ours[q]) / err if err > 0 else math.nan
    return out


def study(camp) -> dict:
    """Every key done by both routes, and the sums over them."""
    pairs = []
    for peer_point in (p for p in camp.points if p.sweep == PEER):
        ours_point = camp.find(f"{OURS}/{peer_point.key}")
        peer = run(peer_point)
        ours = run(ours_point) if ours_point is not None else None
        if peer is None or ours is None:
            continue
        pairs.append({"key": peer_point.key, "ours": ours, "peer": peer, **pair(ours, peer)})
    total = {}
    if pairs:
        for side in ("ours", "peer"):
            total[side + "_seconds"] = sum(p[side]["seconds"] for p in pairs)
            total[side + "_steps"] = sum(p[side]["steps"] for p in pairs)
        total["ratio_seconds"] = total["peer_seconds"] / total["ours_seconds"]
        total["ratio_steps"] = total["peer_steps"] / total["ours_steps"]
    return {"pairs": pairs, "total": total,
            "note": "ratio = peer / ours (above 1: ours reaches the target error sooner)"}


def markdown(res: dict) -> str:
    rows = []
    for p in res["pairs"]:
        o, q = p["ours"], p["peer"]
        rows.append([p["key"], fmt(o["seconds"], ".0f"), fmt(q["seconds"], ".0f"),
                     fmt(p["ratio_seconds"], ".2f"),
                     f"{o['time_to_steady']:.0f} / {q['time_to_steady']:.0f}",
                     f"{o['strain']:.0f} / {q['strain']:.0f}", fmt(p["ratio_steps"], ".2f"),
                     fmt(p["ratio_production_wall_per_strain"], ".2f"),
                     fmt_pm(o["mu_star"], o["mu_star_err"]), fmt_pm(q["mu_star"], q["mu_star_err"]),
                     fmt(p["mu_star_difference_sigmas"], "+.1f"),
                     fmt(p["nu_difference_sigmas"], "+.1f")])
    t = res["total"]
    if t:
        rows.append(["all", fmt(t["ours_seconds"], ".0f"), fmt(t["peer_seconds"], ".0f"),
                     fmt(t["ratio_seconds"], ".2f"), "", "", fmt(t["ratio_steps"], ".2f"),
                     "", "", "", "", ""])
    return md_table(["key", "ours s", "peer s", "peer/ours s", "strain to steady (ours / peer)",
                     "production strain", "peer/ours steps", "peer/ours production s per strain",
                     "mu* ours", "mu* peer", "mu* diff (sigma)", "nu diff (sigma)"], rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--campaign", type=Path, default=ROOT / "inputs" / "campaigns" / "full.toml")
    ap.add_argument("--results", type=Path, default=ROOT / "results")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    camp = sweep.load_campaign(args.campaign, args.results)
    res = study(camp)
    out = args.out or camp.root / "time_to_solution"
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "tts.json", res)
    print(markdown(res))
    print(f"{len(res['pairs'])} pair(s); wrote {out / 'tts.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
