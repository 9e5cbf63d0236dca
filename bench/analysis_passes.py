# SPDX-License-Identifier: GPL-2.0-or-later
"""How often ``cohesive analyze`` reads a run's dumps, and how long it takes
(issue 15, item 1).

    .venv/bin/python -m bench.analysis_passes RUN_DIR [RUN_DIR ...] [--json FILE]

For each run directory: the number of times each dump is opened (every
``open`` of the file, MDAnalysis's included), the bytes read from each
dump (every read of its file objects, MDAnalysis's included) in units of
its size ("reads": 1 is the dump read once; "passes", both dumps' bytes
over their sizes; the process's ``rchar`` counted the imports of the
libraries too, so earlier figures were higher), and the wall time of each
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


def measure(run_dir: Path, frames: int | None = None) -> dict:
    from cohesive.analyze import analyze_run

    summary = json.loads((run_dir / "summary.json").read_text())
    dumps = {"atoms": run_dir / summary.get("dump_atoms", "dump.atoms.lammpstrj"),
             "contacts": run_dir / summary.get("dump_contacts", "dump.contacts")}
    sizes = {k: p.stat().st_size for k, p in dumps.items()}
    opens = {k: 0 for k in dumps}
    read = {k: 0 for k in dumps}
    targets = {str(p.resolve()): k for k, p in dumps.items()}
    real_open, real_io_open = builtins.open, _io.open

    class Counted:
        """A dump's file object that counts the bytes (characters) read from
        it, whoever reads: MDAnalysis, the contact stream, the checks."""

        def __init__(self, fh, key):
            self._fh, self._key = fh, key

        def __getattr__(self, name):
            return getattr(self._fh, name)

        def _count(self, data):
            read[self._key] += len(data)
            return data

        def read(self, *args):
            return self._count(self._fh.read(*args))

        def readline(self, *args):
            return self._count(self._fh.readline(*args))

        def read1(self, *args):
            return self._count(self._fh.read1(*args))

        def readinto(self, buf):
            n = self._fh.readinto(buf)
            read[self._key] += n or 0
            return n

        def readinto1(self, buf):
            n = self._fh.readinto1(buf)
            read[self._key] += n or 0
            return n

        def readlines(self, *args):
            lines = self._fh.readlines(*args)
            read[self._key] += sum(map(len, lines))
            return lines

        def __iter__(self):
            for line in self._fh:
                yield self._count(line)

        def __next__(self):
            return self._count(next(self._fh))

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return self._fh.__exit__(*exc)

    def counting(opener):
        def wrapped(file, *args, **kwargs):
            try:
                key = targets.get(str(Path(file).resolve()))
            except TypeError:              # a file descriptor
                key = None
            fh = opener(file, *args, **kwargs)
            if key:
                opens[key] += 1
                return Counted(fh, key)
            return fh
        return wrapped

    # MDAnalysis opens plain files for reading with its picklable open
    from MDAnalysis.lib import util as mda_util
    real_mda_open = mda_util.pickle_open
    builtins.open, _io.open = counting(real_open), counting(real_io_open)
    mda_util.pickle_open = counting(real_mda_open)
    try:
        t0 = time.perf_counter()
        result = analyze_run(run_dir, figures=False, progress=False, frames=frames)
        wall = time.perf_counter() - t0
    finally:
        builtins.open, _io.open = real_open, real_io_open
        mda_util.pickle_open = real_mda_open
    return {"run_dir": str(run_dir), "grains": summary.get("n"),
            "frames": summary.get("frames"), "dump_bytes": sizes, "opens": opens,
            "bytes_read": read, "passes": sum(read.values()) / sum(sizes.values()),
            "reads": {k: read[k] / sizes[k] for k in dumps}, "wall_s": wall,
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
              f" read: atoms {r['reads']['atoms']:.2f}, contacts {r['reads']['contacts']:.2f}"
              f" times, {r['passes']:.2f} x the dumps in all; {r['wall_s']:.1f} s ("
              + ", ".join(f"{k} {v:.1f}" for k, v in (r["seconds"] or {}).items()) + ")")
    if args.json:
        from cohesive.io import write_json
        write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
