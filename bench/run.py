#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""Benchmark driver of lammps-cohesive (issue 7).

    .venv/bin/python bench/run.py [--quick] [--only LIST] [--out DIR] [--np 1,2] [--jobs J]

Runs the selected charts, prints every number as it is measured (with tqdm
progress bars over the LAMMPS runs), and writes into the output folder
(default bench/results): one JSON per chart (dt.json, h0.json, size.json,
stability.json, peer.json, substep.json), the PNG charts, summary.md (tables to paste into
docs/benchmarks.md), summary.json (driver timings) and runs/ (one folder per
LAMMPS run: command, stdout, log, the shear deck's summary.json and dumps).

Charts (--only takes a comma-separated list of these names):

  dt            1. integrator and time step (dt.collision, dt.shear)
  h0            2. stiffness number h0
  size          3. number of disks and production strain
  stability     4. stability map, pressure-control gain, localisation
                   (stability.map, stability.gp, stability.localisation)
  peer          5. throughput against LAMMPS's granular pair styles
  substep       6. sub-step contact time yes/no: mu*, nu, Z and cost over eta, I, dt
                   (substep.flow), per-step cost (substep.cost), h0-dependence at eta = 30 (substep.h0)

--quick uses tiny parameters (seconds per run); the default is the full
parameter set of the issue (hours to days of one core: do not start it on a
busy machine).  Nothing here asserts on timings.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench import chart_dt, chart_h0, chart_peer, chart_size, chart_stability, chart_substep  # noqa: E402
from bench.common import BENCH, Context, write_json  # noqa: E402

CHARTS = {
    "dt": (chart_dt, ["collision", "shear"]),
    "h0": (chart_h0, []),
    "size": (chart_size, []),
    "stability": (chart_stability, ["map", "gp", "localisation"]),
    "peer": (chart_peer, ["throughput", "tts"]),
    "substep": (chart_substep, ["cost", "flow", "h0"]),
}
ALIASES = {"collision": "dt.collision", "gp": "stability.gp", "localisation": "stability.localisation",
           "localization": "stability.localisation", "stability.localization": "stability.localisation",
           "throughput": "peer.throughput", "tts": "peer.tts"}
PART_NAMES = {"stability": {"map": "stability"}}     # selection name -> chart's own part name


def parse_only(text: str | None) -> dict[str, set[str]]:
    """{'chart': {parts}} from 'dt,stability.gp,...' (all charts if None)."""
    if not text:
        return {name: set(parts) for name, (_, parts) in CHARTS.items()}
    sel: dict[str, set[str]] = {}
    for item in (w.strip() for w in text.split(",")):
        if not item:
            continue
        item = ALIASES.get(item, item)
        chart, _, part = item.partition(".")
        if chart not in CHARTS:
            raise SystemExit(f"--only: unknown chart '{item}'; accepted: "
                             + ", ".join(list(CHARTS) + [f"{c}.{p}" for c, (_, ps) in CHARTS.items()
                                                         for p in ps]))
        parts = CHARTS[chart][1]
        if part and part not in parts:
            raise SystemExit(f"--only: chart '{chart}' has parts {parts}, not '{part}'")
        sel.setdefault(chart, set()).update({part} if part else set(parts))
    return sel


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--quick", action="store_true", help="tiny parameters (seconds per run)")
    ap.add_argument("--only", help="comma-separated charts/parts (default: all)")
    ap.add_argument("--out", default=str(BENCH / "results"), help="output folder (default bench/results)")
    ap.add_argument("--np", default="1,2", help="MPI rank counts of the throughput chart (default 1,2)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="independent LAMMPS runs at a time in charts 1-4 (default 1; "
                         "the throughput chart always runs one at a time)")
    ap.add_argument("--timeout", type=float, help="seconds per LAMMPS run (default 300 quick, 48 h full)")
    ap.add_argument("--lmp", help="LAMMPS binary (default .venv/bin/lmp or $COHESIVE_LMP)")
    ap.add_argument("--reuse", action="store_true",
                    help="do not rerun a LAMMPS run that already ended in OUT/runs with the same "
                         "command line (a driver run stopped and started again); the decks are not compared")
    ap.add_argument("--reuse-only", action="store_true",
                    help="as --reuse, and start no LAMMPS run: the charts are made from the runs "
                         "that ended (the others are reported as not run)")
    ap.add_argument("--clean-runs", action="store_true", help="delete OUT/runs at the end")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)

    selection = parse_only(args.only)
    nps = [int(x) for x in args.np.split(",") if x.strip()]
    ctx = Context(Path(args.out), args.quick, nps, jobs=args.jobs, lmp=args.lmp,
                  timeout=args.timeout, progress=not args.no_progress, reuse=args.reuse,
                  reuse_only=args.reuse_only)
    mode = "quick" if args.quick else "full"
    load0 = os.getloadavg()
    chosen = ", ".join(f"{c}({'+'.join(sorted(p))})" if p else c for c, p in selection.items())
    ctx.write(f"bench: {mode} mode, charts {chosen}; "
              f"out {ctx.out}; lmp {ctx.lmp_bin}; load average {load0[0]:.2f} on {os.cpu_count()} cores")
    if load0[0] > 0.5 * (os.cpu_count() or 1):
        ctx.write("bench: the machine is busy: wall times and throughputs are indicative only")
    t_all = time.perf_counter()
    timings, results, crashed = {}, {}, []
    for name, parts in selection.items():
        module = CHARTS[name][0]
        params = module.QUICK if args.quick else module.FULL
        own_parts = {PART_NAMES.get(name, {}).get(p, p) for p in parts}
        ctx.write(f"\n=== chart {name} ({mode})")
        t0 = time.perf_counter()
        try:
            res = module.run(ctx, params, own_parts)
            res["mode"] = mode
            results[name] = res
        except Exception:                      # a bug in one chart must not stop the others
            crashed.append(name)
            ctx.write(f"chart {name} CRASHED:\n{traceback.format_exc()}")
        timings[name] = time.perf_counter() - t0
        ctx.write(f"=== chart {name}: {timings[name]:.1f} s")
    total = time.perf_counter() - t_all
    load1 = os.getloadavg()

    # summary.md: the charts run now, and the JSON of earlier runs for the others
    sections = []
    for name, (module, _) in CHARTS.items():
        res = results.get(name)
        note = ""
        if res is None:
            path = ctx.out / f"{name}.json"
            if name in selection or not path.exists():
                continue
            try:
                res = json.loads(path.read_text())
                note = f"\n(from an earlier driver run, {res.get('mode', '?')} mode)\n"
            except (OSError, json.JSONDecodeError):
                continue
        try:
            sections.append(module.summary_md(res) + note)
        except Exception:
            sections.append(f"## {name}\n\n(summary failed: {traceback.format_exc(limit=1)})\n")
    head = [f"# Benchmark results ({mode} mode)", "",
            f"Generated by `bench/run.py{' --quick' if args.quick else ''}"
            f"{' --only ' + args.only if args.only else ''}` on {time.strftime('%Y-%m-%d %H:%M')}; "
            f"{os.cpu_count()} cores, load average {load0[0]:.2f} at the start, {load1[0]:.2f} at the end"
            f" (other jobs make wall times and throughputs indicative only). "
            f"Driver time {total:.0f} s: " + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items()) + ".",
            ""]
    (ctx.out / "summary.md").write_text("\n".join(head + sections) + "\n")
    write_json(ctx.out / "summary.json", {"mode": mode, "selection": {k: sorted(v) for k, v in selection.items()},
                                          "timings": timings, "total": total, "load_start": load0,
                                          "load_end": load1, "crashed": crashed, "np": nps,
                                          "lmp": ctx.lmp_bin})
    ctx.write(f"\nbench: done in {total:.1f} s ({', '.join(f'{k} {v:.1f} s' for k, v in timings.items())}); "
              f"results in {ctx.out} (summary.md)")
    if args.clean_runs:
        import shutil
        shutil.rmtree(ctx.runs_dir, ignore_errors=True)
    ctx.cleanup()
    return 1 if crashed else 0


if __name__ == "__main__":
    sys.exit(main())
