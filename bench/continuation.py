# SPDX-License-Identifier: GPL-2.0-or-later
"""Continuation from a neighbouring state against a start from a random gas
(issue 14, item 4).

At three points (eta = 10 and 50 at I = 0.1, eta = 30 at I = 0.01; n = 800,
h0 = 1e-5, gear, tau_c/50, production strain 10, no stop on the error) the
shear deck runs twice: from a random gas (closing, transient, production)
and with ``-var from`` the final state of a neighbouring point (eta = 0 and
30 at I = 0.1, the sources, run first).  The steady states must agree
within the combined (honest) errors; the report gives the transient strain
and the wall time (whole process: closing, transient and production) of
each start, and what the continuation saves.

    .venv/bin/python -m bench.continuation [--jobs 2] [--out results/continuation]

Resumable (a run with its summary.json is not run again); the small outputs
are meant to be committed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from bench.replicas import ROOT, lmp_binary, run_shear

BASE = {"n": 800, "h0": 1e-5, "strain": 10, "target_err": 0, "frames": 1, "seed": 1}
SOURCES = {"I0.1_eta0": {"I": 0.1, "eta": 0}, "I0.1_eta30": {"I": 0.1, "eta": 30}}
# point: (its parameters, the source it continues)
POINTS = {"I0.1_eta10": ({"I": 0.1, "eta": 10}, "I0.1_eta0"),
          "I0.1_eta50": ({"I": 0.1, "eta": 50}, "I0.1_eta30"),
          "I0.01_eta30": ({"I": 0.01, "eta": 30}, "I0.1_eta30")}


def compare(gas: dict, cont: dict, source: dict) -> dict:
    """The two starts of a point: mu*, nu, Z within their combined errors
    (n/a where a run has no error), and the cost in steps, which the
    machine's load does not change (the continued run's step counter starts
    at its source's last step)."""
    row = {}
    for q in ("mu_star", "nu", "Z"):
        a, b = gas[q], cont[q]
        ea, eb = gas.get(q + "_err"), cont.get(q + "_err")
        comb = math.hypot(ea, eb) if ea is not None and eb is not None else 0.0
        # null, not NaN, where a run has no error: the JSON stays valid
        row[q] = {"gas": a, "gas_err": ea, "continued": b, "continued_err": eb,
                  "diff_over_err": (b - a) / comb if comb > 0 else None}
    for key in ("time_to_steady", "wall_total", "wall_transient", "wall_production"):
        row[key] = {"gas": gas.get(key), "continued": cont.get(key)}
    row["transient_strain_saved"] = gas["time_to_steady"] - cont["time_to_steady"]
    row["wall_saved"] = gas["wall_total"] - cont["wall_total"]
    row["wall_saved_fraction"] = row["wall_saved"] / gas["wall_total"]
    per_strain = 1.0 / (gas["I"] * gas["timestep"])
    row["steps"] = {"gas": gas["steps"], "continued": cont["steps"] - source["steps"],
                    "gas_closing": gas["steps"] - (gas["time_to_steady"] + gas["strain"]) * per_strain}
    row["steps_saved_fraction"] = 1.0 - row["steps"]["continued"] / row["steps"]["gas"]
    decided = [q for q in ("mu_star", "nu") if row[q]["diff_over_err"] is not None]
    row["undecided"] = [q for q in ("mu_star", "nu") if q not in decided]
    row["agree"] = all(abs(row[q]["diff_over_err"]) <= 2 for q in decided)
    return row


def markdown(res: dict) -> str:
    lines = ["| point | from | μ* gas | μ* continued | Δ/σ | ν gas | ν continued | Δ/σ | "
             "transient strain gas → continued | steps gas → continued (saved) | wall s gas → continued |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, r in res["points"].items():
        m, n = r["mu_star"], r["nu"]
        f = lambda x, e, p=4: f"{x:.{p}f} ± " + (f"{e:.{p}f}" if e is not None else "n/a")
        z = lambda d: f"{d:+.2f}" if d is not None else "n/a"
        lines.append(
            f"| {key} | {r['from']} | {f(m['gas'], m['gas_err'])} | {f(m['continued'], m['continued_err'])} | "
            f"{z(m['diff_over_err'])} | {f(n['gas'], n['gas_err'])} | {f(n['continued'], n['continued_err'])} | "
            f"{z(n['diff_over_err'])} | {r['time_to_steady']['gas']:.1f} → {r['time_to_steady']['continued']:.1f} | "
            f"{r['steps']['gas'] / 1e6:.2f}M → {r['steps']['continued'] / 1e6:.2f}M "
            f"({100 * r['steps_saved_fraction']:+.0f} %) | "
            f"{r['wall_total']['gas']:.0f} → {r['wall_total']['continued']:.0f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=str(ROOT / "results" / "continuation"))
    ap.add_argument("--lmp", default=lmp_binary())
    ap.add_argument("--deckdir", default=str(ROOT / "inputs"))
    args = ap.parse_args(argv)
    out, deckdir = Path(args.out), Path(args.deckdir)

    def source(key):
        return run_shear(out / "sources" / key, dict(BASE, **SOURCES[key]), args.lmp, deckdir,
                         keep=("summary.json", "final.restart"))

    def gas(key):
        return run_shear(out / "gas" / key, dict(BASE, **POINTS[key][0]), args.lmp, deckdir)

    def continued(key):
        params, src = POINTS[key]
        return run_shear(out / "continued" / key,
                         dict(BASE, **params, **{"from": str(out / "sources" / src)}), args.lmp, deckdir)

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        # the long random-gas run at I = 0.01 first, the sources beside it
        gas_f = {k: pool.submit(gas, k) for k in sorted(POINTS, key=lambda k: POINTS[k][0]["I"])}
        src_f = {k: pool.submit(source, k) for k in SOURCES}
        for f in src_f.values():
            f.result()
        cont_f = {k: pool.submit(continued, k) for k in POINTS}
        res = {"params": BASE, "points": {}}
        for key in POINTS:
            r = compare(gas_f[key].result(), cont_f[key].result(), src_f[POINTS[key][1]].result())
            r["from"] = POINTS[key][1]
            res["points"][key] = r
    res["all_agree"] = all(r["agree"] for r in res["points"].values())
    (out / "continuation.json").write_text(json.dumps(res, indent=1, allow_nan=False) + "\n")
    (out / "continuation.md").write_text(markdown(res))
    print(markdown(res))
    und = {k: r["undecided"] for k, r in res["points"].items() if r["undecided"]}
    print(f"continuation: steady states {'agree' if res['all_agree'] else 'DO NOT all agree'} "
          f"(|Δ| <= 2 combined errors in mu* and nu where both runs have an error"
          + (f"; no error to decide: {und}" if und else "") + f"); {out / 'continuation.json'}")
    return 0 if res["all_agree"] else 1


if __name__ == "__main__":
    sys.exit(main())
