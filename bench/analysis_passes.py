# SPDX-License-Identifier: GPL-2.0-or-later
"""How often ``cohesive analyze`` reads a run's dumps, and how long it takes
(issue 15, item 1).

    .venv/bin/python -m bench.analysis_passes RUN_DIR [RUN_DIR ...] [--json FILE]

For each run directory: the number of times each dump is opened (every
``open`` of the file, MDAnalysis's included), the bytes the process read
while analysing (``rchar`` of /proc/self/io) in units of the two dumps'
size ("passes": 2 would be each dump read once), and the wall time of each
family (analysis.json ``seconds``).  It runs the analysis in this process,
without figures, and leaves analysis.json in the run directory.
"""

from __future__ import annotations

import argparse
import builtins
import io as _io
import json
import time
from pathlib import Path


def _rchar() -> int:
    with open("/proc/self/io") as fh:
        for line in fh:
            if line.startswith("rchar:"):
                return int(line.split()[1])
    return 0


def measure(run_dir: Path, frames: int | None = None) -> dict:
    from cohesive.analyze import analyze_run

    summary = json.loads((run_dir / "summary.json").read_text())
    dumps = {"atoms": run_dir / summary.get("dump_atoms", "dump.atoms.lammpstrj"),
             "contacts": run_dir / summary.get("dump_contacts", "dump.contacts")}
    sizes = {k: p.stat().st_size for k, p in dumps.items()}
    opens = {k: 0 for k in dumps}
    targets = {str(p.resolve()): k for k, p in dumps.items()}
    real_open, real_io_open = builtins.open, _io.open

    def counting(opener):
        def wrapped(file, *args, **kwargs):
            try:
                key = targets.get(str(Path(file).resolve()))
            except TypeError:              # a file descriptor
                key = None
            if key:
                opens[key] += 1
            return opener(file, *args, **kwargs)
        return wrapped

    builtins.open, _io.open = counting(real_open), counting(real_io_open)
    try:
        read0, t0 = _rchar(), time.perf_counter()
        result = analyze_run(run_dir, figures=False, progress=False, frames=frames)
        wall, read = time.perf_counter() - t0, _rchar() - read0
    finally:
        builtins.open, _io.open = real_open, real_io_open
    return {"run_dir": str(run_dir), "grains": summary.get("n"),
            "frames": summary.get("frames"), "dump_bytes": sizes, "opens": opens,
            "bytes_read": read, "passes": read / sum(sizes.values()), "wall_s": wall,
            "seconds": result.get("seconds")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dirs", nargs="+", type=Path)
    ap.add_argument("--json", type=Path, default=None, help="also write the figures as JSON")
    ap.add_argument("--frames", type=int, default=None,
                    help="at most N frames for the spatial microstructure indicators")
    args = ap.parse_args(argv)
    rows = [measure(d, args.frames) for d in args.run_dirs]
    for r in rows:
        print(f"{r['run_dir']}: n = {r['grains']}, "
              f"dumps {sum(r['dump_bytes'].values()) / 1e6:.1f} MB;"
              f" opens: atoms {r['opens']['atoms']}, contacts {r['opens']['contacts']};"
              f" read {r['passes']:.1f} x the dumps; {r['wall_s']:.1f} s ("
              + ", ".join(f"{k} {v:.1f}" for k, v in (r["seconds"] or {}).items()) + ")")
    if args.json:
        from cohesive.io import write_json
        write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
