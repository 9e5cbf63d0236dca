# SPDX-License-Identifier: GPL-2.0-or-later
"""Shared machinery of the benchmark driver (bench/run.py).

* :class:`Context`: output folder, LAMMPS binary, MPI launcher, a private copy
  of the decks in ``OUT/runs/_decks`` (``inputs/`` and ``bench/decks/``: a deck
  that LAMMPS is reading with ``jump SELF`` must not change under it),
  progress bars, concurrency;
* :func:`Context.lmp`: one LAMMPS run in its own folder, timed, never raising:
  a LAMMPS error, a non-zero exit or a timeout is reported in the result;
* parsers of LAMMPS output (``Loop time`` lines, thermo blocks, ``print`` tags)
  and light numpy readers of the decks' atom and contact dumps (the bench does
  not need the ``cohesive`` analysis package);
* :func:`Context.prepare`: a dense sheared state (data file) made by the shear
  deck followed by ``write_data`` (bench/decks/prepare.in), cached per
  parameters for the whole driver run;
* the JSON writer (NaN/inf -> null) and the physical helpers shared by charts.

Units of the decks: mean diameter d = 1, mean mass m = 1, pressure P = 1;
k_n = P/h0; tau_c = sqrt((pi^2 + ln^2 e)/(4 k_n)); dt = tau_c/dtfactor.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
E_DEFAULT = 0.1


# ---------------------------------------------------------------- physics helpers

def tau_c(h0: float, e: float = E_DEFAULT, P: float = 1.0) -> float:
    """tau_c = sqrt(m (pi^2 + ln^2 e)/(4 k_n)) with k_n = P/h0, m = 1 (section 3.3)."""
    kn = P / h0
    return math.sqrt((math.pi ** 2 + math.log(e) ** 2) / (4.0 * kn))


def h_star_eq44(eta: float, h0: float) -> float:
    """Eq. (4.4): h*(eta) = h0 (1 + 2 eta + 2 sqrt(eta + eta^2))."""
    return h0 * (1.0 + 2.0 * eta + 2.0 * math.sqrt(eta + eta * eta))


def finite(x) -> bool:
    try:
        return x is not None and math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def nan_to_none(obj):
    """JSON-safe copy (numpy to Python, NaN/inf to None): the package's own
    ``cohesive.io.json_safe``."""
    from cohesive.io import json_safe
    return json_safe(obj)


def write_json(path: Path, data) -> Path:
    """``cohesive.io.write_json`` (strict JSON), creating the folder."""
    from cohesive.io import write_json as package_write_json
    path.parent.mkdir(parents=True, exist_ok=True)
    return package_write_json(path, data)


def merge_parts(path: Path, result: dict, parts: Iterable[str], computed: Iterable[str],
                mode: str) -> dict:
    """Keep, from an earlier JSON of the same chart and mode, the parts not
    computed now (a chart run with --only on one part keeps the others)."""
    computed = set(computed)
    try:
        old = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError):
        return result
    if old.get("mode") != mode:
        return result
    for part in parts:
        if part not in computed and old.get(part) is not None and result.get(part) is None:
            result[part] = old[part]
    return result


def fmt(x, spec: str = ".4g") -> str:
    """Number for tables and prints; '—' for missing/NaN."""
    if not finite(x):
        return "—"
    return format(float(x), spec)


def fmt_pm(x, err, spec: str = ".4f") -> str:
    if not finite(x):
        return "—"
    if not finite(err):
        return format(float(x), spec)
    return f"{format(float(x), spec)} ± {format(float(err), spec)}"


# ---------------------------------------------------------------- LAMMPS output parsers

LOOP_RE = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
CPU_RE = re.compile(r"^([0-9.]+)% CPU use with")


SECTION_NAMES = ("Pair", "Bond", "Kspace", "Neigh", "Comm", "Output", "Modify", "Other")


def loop_times(text: str) -> list[dict]:
    """Every ``Loop time of T on P procs for S steps with A atoms`` line, with
    the average seconds of each section of the timing breakdown after it
    (``sections``: {'Pair': s, 'Modify': s, ...}; 'Other' has only an average)
    and the fraction of the loop time the process had a CPU (``cpu``, from
    ``NN% CPU use``; NaN if not printed): loop time x cpu is the CPU time,
    which depends much less than the loop time on other jobs of the machine."""
    rows = []
    for line in text.splitlines():
        m = LOOP_RE.match(line.strip())
        if m:
            rows.append({"time": float(m.group(1)), "procs": int(m.group(2)),
                         "steps": int(m.group(3)), "atoms": int(m.group(4)), "sections": {},
                         "cpu": float("nan")})
            continue
        c = CPU_RE.match(line.strip())
        if c and rows:
            rows[-1]["cpu"] = 0.01 * float(c.group(1))
            continue
        cells = [c.strip() for c in line.split("|")]
        if rows and len(cells) >= 3 and cells[0] in SECTION_NAMES:
            try:
                # min | avg | max ...; the Other row has only the avg
                rows[-1]["sections"][cells[0]] = float(cells[2] if cells[2] else cells[1])
            except ValueError:
                pass
    return rows


def thermo_blocks(text: str) -> list[dict[str, np.ndarray]]:
    """Thermo output of each run: list (one per run) of {column: array}.

    A block starts at a header line beginning with ``Step`` and ends at the
    ``Loop time`` line; non-numeric lines inside (warnings) are skipped."""
    blocks = []
    header = None
    rows: list[list[float]] = []
    for line in text.splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "Step" and header is None:
            header, rows = words, []
            continue
        if header is not None:
            if line.startswith("Loop time"):
                arr = np.array(rows, dtype=float).reshape(len(rows), len(header))
                blocks.append({h: arr[:, k] for k, h in enumerate(header)})
                header = None
                continue
            if len(words) == len(header):
                try:
                    rows.append([float(w) for w in words])
                except ValueError:
                    pass
    if header is not None and rows:      # run that died before its Loop time line
        arr = np.array(rows, dtype=float).reshape(len(rows), len(header))
        blocks.append({h: arr[:, k] for k, h in enumerate(header)})
    return blocks


def printed(text: str, tag: str) -> list[dict[str, str]]:
    """Lines ``TAG key value key value ...`` as dicts (values as strings)."""
    out = []
    for line in text.splitlines():
        words = line.split()
        if words and words[0] == tag:
            out.append({words[k]: words[k + 1] for k in range(1, len(words) - 1, 2)})
    return out


def error_lines(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if "ERROR" in line]


# ---------------------------------------------------------------- dump readers

def _read_box(header: str, fh) -> dict:
    """Box of a dump frame as a dict (xlo, lx, ylo, ly, xy): the analysis
    package's parser (cohesive.io.read_box), tilt included."""
    from cohesive.io import read_box
    box = read_box(header, fh)
    return {"xlo": box.xlo, "lx": box.lx, "ylo": box.ylo, "ly": box.ly, "xy": box.xy}


def read_dump(path: Path, max_frames: int | None = None) -> list[dict]:
    """Frames of a LAMMPS text dump (atom or local): dicts with ``step``,
    ``box`` (xlo, lx, ylo, ly, xy) and one numpy array per column."""
    frames = []
    with open(path) as fh:
        while True:
            line = fh.readline()
            if not line:
                break
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            step = int(fh.readline())
            fh.readline()                         # ITEM: NUMBER OF ATOMS/ENTRIES
            count = int(fh.readline())
            box = _read_box(fh.readline(), fh)    # ITEM: BOX BOUNDS ...
            names = fh.readline().split()[2:]     # ITEM: ATOMS/ENTRIES names
            rows = [fh.readline() for _ in range(count)]
            table = (np.loadtxt(rows, ndmin=2) if count else np.zeros((0, len(names))))
            frame = {"step": step, "box": box}
            frame.update({name: table[:, k] for k, name in enumerate(names)})
            frames.append(frame)
            if max_frames and len(frames) >= max_frames:
                break
    return frames


def contact_stress(frame: dict) -> tuple[float, float]:
    """(P, S) of eq. (5.1) from one contact-dump frame: Sigma = Sym(sum F (x) b)/(L H),
    F = N n + T t (on j by i), b = r_j - r_i, P = (Sxx + Syy)/2, S = -Sxy."""
    box = frame["box"]
    area = box["lx"] * box["ly"]
    if len(frame.get("bx", [])) == 0:
        return 0.0, 0.0
    bx, by = frame["bx"], frame["by"]
    r = np.hypot(bx, by)
    nx, ny = bx / r, by / r
    N = frame["Ne"] + frame["Nv"] + frame["Na"]
    T = frame["T"]
    Fx, Fy = N * nx - T * ny, N * ny + T * nx
    sxx = np.sum(Fx * bx) / area
    syy = np.sum(Fy * by) / area
    sxy = 0.5 * (np.sum(Fx * by) + np.sum(Fy * bx)) / area
    return 0.5 * (sxx + syy), -sxy


def block_stats(values: np.ndarray, weights: np.ndarray | None, nblocks: int) -> tuple[float, float]:
    """Mean of block means (ratios sum(values)/sum(weights) per block with
    weights) and its standard error over ``nblocks`` contiguous blocks."""
    values = np.asarray(values, float)
    n = len(values)
    nb = max(1, min(nblocks, n))
    edges = np.linspace(0, n, nb + 1).astype(int)
    num = np.add.reduceat(values, edges[:-1])
    if weights is None:
        means = num / np.diff(edges)
    else:
        means = num / np.add.reduceat(np.asarray(weights, float), edges[:-1])
    mean = float(np.mean(means))
    err = float(np.std(means, ddof=1) / math.sqrt(nb)) if nb > 1 else float("nan")
    return mean, err


# ---------------------------------------------------------------- runs

NOT_RUN = -1000     # returncode of a run that --reuse-only did not start


@dataclass
class Run:
    """Result of one LAMMPS run (never raises)."""
    name: str
    workdir: Path
    cmd: list[str]
    returncode: int
    wall: float
    stdout: str
    timed_out: bool = False

    @property
    def ok(self) -> bool:
        return self.returncode == 0 and not self.timed_out and not self.errors

    @property
    def errors(self) -> list[str]:
        return error_lines(self.stdout)

    @property
    def failure(self) -> str:
        if self.returncode == NOT_RUN:
            return "not run (--reuse-only: no earlier result)"
        if self.timed_out:
            return f"timeout after {self.wall:.0f} s"
        if self.errors:
            return self.errors[0][:200]
        if self.returncode != 0:
            return f"exit code {self.returncode}"
        return ""

    @property
    def loops(self) -> list[dict]:
        return loop_times(self.stdout)

    @property
    def thermo(self) -> list[dict[str, np.ndarray]]:
        return thermo_blocks(self.stdout)

    def summary(self) -> dict:
        """The shear deck's summary.json (empty dict if missing); an error the
        run could not estimate (null) is nan."""
        path = self.workdir / "summary.json"
        if not path.exists():
            return {}
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError:
            return {}
        return {k: (float("nan") if v is None and k.endswith("_err") else v) for k, v in data.items()}


def shear_cost(run: Run) -> dict:
    """Wall time of a shear-deck run: production loop time (the deck's last two
    runs: ``run 1`` and ``run psteps-1``) per unit of production strain, and the
    totals.  The strain of a step is I dt (P = m = d = 1: gdot = I)."""
    summ = run.summary()
    loops = run.loops
    out = {"wall_total": run.wall, "loop_total": sum(l["time"] for l in loops),
           "steps_total": sum(l["steps"] for l in loops),
           "wall_per_strain": float("nan"), "production_loop": float("nan")}
    if summ and len(loops) >= 2:
        prod = loops[-2:]
        psteps = sum(l["steps"] for l in prod)
        ptime = sum(l["time"] for l in prod)
        strain = psteps * float(summ["timestep"]) * float(summ["I"])
        out.update(production_loop=ptime, production_steps=psteps,
                   wall_per_strain=ptime / strain if strain > 0 else float("nan"),
                   strain_total=out["steps_total"] * float(summ["timestep"]) * float(summ["I"]))
    return out


class Context:
    """Everything a chart needs to run LAMMPS and write its results."""

    def __init__(self, out: Path, quick: bool, nps: list[int], jobs: int = 1,
                 lmp: str | None = None, mpiexec: str | None = None, timeout: float | None = None,
                 keep: bool = False, progress: bool = True, reuse: bool = False,
                 reuse_only: bool = False):
        self.out = Path(out).resolve()
        self.out.mkdir(parents=True, exist_ok=True)
        self.runs_dir = self.out / "runs"
        self.quick = quick
        self.nps = nps
        self.jobs = max(1, jobs)
        self.keep = keep
        self.reuse = reuse or reuse_only
        self.reuse_only = reuse_only
        self.progress = progress
        venv_bin = REPO / ".venv" / "bin"
        self.lmp_bin = lmp or os.environ.get("COHESIVE_LMP") or (
            str(venv_bin / "lmp") if (venv_bin / "lmp").exists() else shutil.which("lmp") or "lmp")
        self.mpiexec = mpiexec or os.environ.get("COHESIVE_MPIEXEC") or (
            str(venv_bin / "mpiexec") if (venv_bin / "mpiexec").exists()
            else shutil.which("mpiexec") or "mpiexec")
        self.timeout = timeout or (300.0 if quick else 48 * 3600.0)
        # private copy of the decks (the repository's may be edited while
        # LAMMPS reads them with jump SELF), kept with the runs so that each
        # runs/NAME/command.txt can be replayed
        self.tmp = self.runs_dir / "_decks"
        if self.tmp.exists():
            shutil.rmtree(self.tmp)
        self.tmp.mkdir(parents=True)
        shutil.copytree(REPO / "inputs", self.tmp / "inputs")
        shutil.copytree(BENCH / "decks", self.tmp / "decks")
        self.deckdir = str(self.tmp / "inputs") + "/"
        self.decks = self.tmp / "decks"
        self._lock = threading.Lock()
        self._states: dict[tuple, dict] = {}
        self._state_locks: dict[tuple, threading.Lock] = {}

    def cleanup(self):
        """Nothing to remove: the deck copies stay with the runs (runs/_decks)."""

    # ------------------------------------------------------------ printing
    def write(self, msg: str) -> None:
        """Print a line without breaking the progress bars."""
        try:
            from tqdm import tqdm
            tqdm.write(msg)
        except ImportError:
            print(msg)
        sys.stdout.flush()

    def bar(self, total: int | None, desc: str):
        from tqdm import tqdm
        return tqdm(total=total, desc=desc, unit="run", leave=True, dynamic_ncols=True,
                    disable=not self.progress, file=sys.stderr)

    def map(self, fn: Callable[[Any], Any], items: Iterable, desc: str) -> list:
        """fn over items, ``jobs`` at a time (LAMMPS runs are subprocesses),
        with a progress bar; results in the order of ``items``."""
        items = list(items)
        bar = self.bar(len(items), desc)
        results: list = [None] * len(items)

        def one(k):
            results[k] = fn(items[k])
            with self._lock:
                bar.update(1)

        if self.jobs == 1:
            for k in range(len(items)):
                one(k)
        else:
            with ThreadPoolExecutor(max_workers=self.jobs) as pool:
                list(pool.map(one, range(len(items))))
        bar.close()
        return results

    # ------------------------------------------------------------ LAMMPS
    def lmp(self, name: str, deck: str | Path, variables: dict | None = None, np_: int = 1,
            timeout: float | None = None, log: bool = True) -> Run:
        """Run ``lmp -in deck`` in ``runs/name`` (emptied first) with -var pairs.

        With ``reuse`` (driver option --reuse), a run that ended earlier in the
        same folder with the same command line (run.json written) is not run
        again: its recorded output, exit code and wall time are returned."""
        workdir = self.runs_dir / name
        cmd = [self.lmp_bin, "-in", str(deck), "-nocite",
               "-log", str(workdir / "log.lammps") if log else "none"]
        for key, value in (variables or {}).items():
            cmd += ["-var", str(key), str(value)]
        if np_ > 1:
            cmd = [self.mpiexec, "-n", str(np_)] + cmd
        if self.reuse and (workdir / "run.json").exists() and (workdir / "command.txt").exists():
            try:
                same = (workdir / "command.txt").read_text() == " ".join(cmd) + "\n"
                done = json.loads((workdir / "run.json").read_text())
                if same:
                    return Run(name, workdir, cmd, int(done["returncode"]), float(done["wall"]),
                               (workdir / "stdout.txt").read_text(), bool(done["timed_out"]))
            except (OSError, ValueError, KeyError, json.JSONDecodeError):
                pass
        if self.reuse_only:
            return Run(name, workdir, cmd, NOT_RUN, 0.0, "")
        if workdir.exists():
            shutil.rmtree(workdir)
        workdir.mkdir(parents=True)
        env = dict(os.environ, OMP_NUM_THREADS="1")
        t0 = time.perf_counter()
        timed_out = False
        try:
            proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True,
                                  timeout=timeout or self.timeout, env=env)
            rc, text = proc.returncode, proc.stdout + proc.stderr
        except subprocess.TimeoutExpired as exc:
            timed_out, rc = True, -9
            text = (exc.stdout or b"").decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        wall = time.perf_counter() - t0
        (workdir / "stdout.txt").write_text(text)
        (workdir / "command.txt").write_text(" ".join(cmd) + "\n")
        (workdir / "run.json").write_text(json.dumps({"returncode": rc, "wall": wall, "timed_out": timed_out}))
        return Run(name, workdir, cmd, rc, wall, text, timed_out)

    def shear(self, name: str, np_: int = 1, **variables) -> Run:
        """The repository's bi-periodic shear deck (a private copy of inputs/shear.in)."""
        variables = dict(variables)
        variables.setdefault("deckdir", self.deckdir)
        # the charts compare runs of equal production strain: no stop on the error
        variables.setdefault("target_err", 0)
        variables["out"] = str(self.runs_dir / name)
        return self.lmp(name, Path(self.deckdir) / "shear.in", variables, np_=np_, log=False)

    def cont(self, name: str, data: str | Path, np_: int = 1, **variables) -> Run:
        """bench/decks/continue.in from a prepared state."""
        variables = dict(variables)
        variables["data"] = str(data)
        return self.lmp(name, self.decks / "continue.in", variables, np_=np_)

    def prepare(self, n: int, h0: float, eta: float = 0.0, I: float = 0.1,
                strain: float = 1.0, block: float = 0.5, maxtransient: int = 6,
                seed: int = 2026) -> dict:
        """Dense steady state of the shear deck (gear, dt = tau_c/50) written
        with write_data; cached per parameters.  Returns {'data': path, 'ok',
        'summary', 'run'}."""
        key = (n, h0, eta, I, strain, block, maxtransient, seed)
        with self._lock:
            lock = self._state_locks.setdefault(key, threading.Lock())
        with lock:
            if key in self._states:
                return self._states[key]
            name = f"states/n{n}_h{h0:g}_eta{eta:g}_I{I:g}_s{strain:g}"
            variables = {"deckdir": self.deckdir, "out": str(self.runs_dir / name),
                         "n": n, "h0": h0, "eta": eta, "I": I, "strain": strain,
                         "block": block, "maxtransient": maxtransient, "frames": 1,
                         "seed": seed}
            run = self.lmp(name, self.decks / "prepare.in", variables, log=False)
            data = run.workdir / "state.data"
            state = {"data": data, "ok": run.ok and data.exists(), "summary": run.summary(),
                     "run": run, "wall": run.wall, "failure": run.failure}
            if not state["ok"]:
                self.write(f"  [prepare] n={n} h0={h0:g} eta={eta:g}: FAILED ({run.failure})")
            self._states[key] = state
            return state


# ---------------------------------------------------------------- plotting

def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plain_log_ticks(ax, values, axis: str = "x") -> None:
    """Log axis with ticks at the given values, labelled plainly (12, 800, 0.5)."""
    values = sorted({float(v) for v in values if finite(v) and float(v) > 0})
    if not values:
        return
    import matplotlib.ticker as mt
    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(mt.FixedLocator(values))
    target.set_major_formatter(mt.FixedFormatter([f"{v:g}" for v in values]))
    target.set_minor_locator(mt.NullLocator())


def savefig(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)
