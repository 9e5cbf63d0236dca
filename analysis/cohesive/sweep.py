# SPDX-License-Identifier: GPL-2.0-or-later
"""``cohesive sweep CAMPAIGN.toml``: parameter grids of the decks, run locally
in parallel or submitted to Slurm as a job array, resumed from checkpoints,
collected into one table.

A campaign file (TOML) names its sweeps; each sweep is one deck and a grid::

    name = "reduced"                  # results go to <results>/reduced/
    [[sweep]]
    name = "plane_shear"
    deck = "shear"                    # shear | walls | chute (inputs/<deck>.in)
    vars = { n = 400, h0 = 1e-5 }     # -var values shared by the points
    grid = { I = [0.01, 0.1], eta = [0, 30], seed = [2026] }
    checkpoint = 2                    # strain between checkpoints (shear decks)
    np = 1                            # MPI ranks per point

Every point gets its own run directory ``<results>/<campaign>/<sweep>/<key>``,
the key made of the grid values (``I0.1_eta30_seed2026``), with
``params.json`` (deck and every -var), the deck's outputs and
``analysis.json`` (``cohesive analyze``).  A point is done when its
``summary.json`` and ``analysis.json`` exist and its parameters are the
campaign's; a point with a checkpoint resumes from it (the dumps are first cut
back to the checkpoint's step), and the shear decks make a resumed run the
same, bit for bit, as an uninterrupted one (``inputs/lib/checkpoint.in``).

Local mode runs the pending points over the cores (``--jobs``) with a
progress bar.  ``--slurm`` writes a job-array script and runs nothing: each
array task runs one point through this same module (``--point``), with
``srun`` as the MPI launcher, into the same layout.  ``--collect`` gathers
the done points into ``table.csv`` and ``table.json``.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

DECKS = {"shear": "shear.in", "walls": "shear_walls.in", "chute": "chute.in"}
#: decks whose runs checkpoint and resume (the chute deck does not, yet)
CHECKPOINTING = {"shear", "walls"}
#: summary.json keys copied into the table (when the deck writes them)
SUMMARY_KEYS = ("mu_star", "mu_star_err", "nu", "nu_err", "Z", "Z_err", "P0_over_P",
                "P0_over_P_err", "I_local", "I_local_err", "time_to_steady",
                "steady_detected", "steps", "timestep")
#: analysis.json keys copied into the table
ANALYSIS_KEYS = ("localisation_D", "localisation_D_noise", "localisation_D_excess",
                 "shear_rate_max", "localised", "delta_nu", "ell_nu", "ell_p", "eps_p", "ell_v", "mu_star_normal",
                 "mu_star_tangential", "mu_star_fabric", "mu_star_eq81", "sliding_fraction",
                 "std_N_over_Nc", "h_star", "h_star_eq44", "plug_thickness", "surface",
                 "nu_bulk", "tau_over_syy", "tau_over_P", "tan_theta")


class CampaignError(ValueError):
    """A campaign file or a run directory that cannot be used, with the reason."""


# ---------------------------------------------------------------- campaign


@dataclass
class Point:
    sweep: str
    deck: str
    key: str
    variables: dict           # every -var of the run (fixed + grid), in a stable order
    grid: dict                # the grid values only
    run_dir: Path
    checkpoint: float
    np: int

    @property
    def ident(self) -> str:
        return f"{self.sweep}/{self.key}"

    def params(self) -> dict:
        return {"deck": self.deck, "vars": self.variables, "checkpoint": self.checkpoint}


@dataclass
class Campaign:
    name: str
    path: Path
    inputs: Path
    results: Path
    points: list[Point] = field(default_factory=list)
    slurm: dict = field(default_factory=dict)

    @property
    def root(self) -> Path:
        return self.results / self.name


def _number(text: str) -> str:
    """A value as it goes into a key and a -var (1e-05 -> 1e-05, 2.0 -> 2)."""
    if isinstance(text, bool):
        raise CampaignError("booleans are not deck variables")
    if isinstance(text, float) and text.is_integer() and abs(text) < 1e15:
        return str(int(text))
    return str(text)


def _key(grid: dict) -> str:
    return "_".join(f"{k}{_number(v)}" for k, v in grid.items())


def _load_toml(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        try:
            import tomli as tomllib
        except ModuleNotFoundError as err:
            raise CampaignError("reading campaign files needs Python >= 3.11 or the "
                                "package tomli") from err
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as err:
        raise CampaignError(f"{path}: {err.strerror}") from err
    except tomllib.TOMLDecodeError as err:
        raise CampaignError(f"{path}: not valid TOML: {err}") from err


def load_campaign(path: str | Path, results: str | Path | None = None,
                  inputs: str | Path | None = None) -> Campaign:
    """Read a campaign file; its points with their run directories.

    ``inputs`` (the decks' folder) defaults to the campaign file's ``inputs``
    entry, relative to the file, else to the folder above ``campaigns/``;
    ``results`` to the file's ``results`` entry, else ``results`` in the
    current directory."""
    path = Path(path)
    spec = _load_toml(path)
    name = spec.get("name")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise CampaignError(f"{path}: 'name' must be a word of letters, digits, _ . - "
                            f"(got {name!r})")
    if inputs is None:
        inputs = (path.parent / spec["inputs"]) if "inputs" in spec else path.parent.parent
    inputs = Path(inputs).resolve()
    if not (inputs / "lib" / "params.in").is_file():
        raise CampaignError(f"{path}: decks folder {inputs} has no lib/params.in "
                            "(set 'inputs' in the campaign file or pass --inputs)")
    results = Path(results if results is not None else spec.get("results", "results")).resolve()
    camp = Campaign(name=name, path=path.resolve(), inputs=inputs, results=results,
                    slurm=dict(spec.get("slurm", {})))
    sweeps = spec.get("sweep")
    if not isinstance(sweeps, list) or not sweeps:
        raise CampaignError(f"{path}: no [[sweep]] tables")
    seen: set[str] = set()
    for k, sw in enumerate(sweeps):
        where = f"{path}: sweep {k + 1}"
        sname = sw.get("name")
        if not isinstance(sname, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", sname):
            raise CampaignError(f"{where}: 'name' must be a word of letters, digits, _ . -")
        if sname in seen:
            raise CampaignError(f"{where}: sweep name {sname!r} used twice")
        seen.add(sname)
        deck = sw.get("deck")
        if deck not in DECKS:
            raise CampaignError(f"{where} ({sname}): deck = {deck!r}; accepted "
                                + ", ".join(DECKS))
        fixed = dict(sw.get("vars", {}))
        grid = dict(sw.get("grid", {}))
        for var, values in grid.items():
            if not isinstance(values, list) or not values:
                raise CampaignError(f"{where} ({sname}): grid.{var} must be a non-empty list")
            if var in fixed:
                raise CampaignError(f"{where} ({sname}): {var} is both in vars and in grid")
        for var in list(fixed) + list(grid):
            if var in ("out", "deckdir", "resume", "checkpoint"):
                raise CampaignError(f"{where} ({sname}): {var} is set by the runner")
        checkpoint = float(sw.get("checkpoint", 2.0 if deck in CHECKPOINTING else 0.0))
        if checkpoint < 0:
            raise CampaignError(f"{where} ({sname}): checkpoint = {checkpoint}: the strain "
                                "between checkpoints must be >= 0 (0: none)")
        if checkpoint > 0 and deck not in CHECKPOINTING:
            raise CampaignError(f"{where} ({sname}): checkpoint = {checkpoint}: the {deck} "
                                "deck does not checkpoint; set checkpoint = 0")
        np_ = int(sw.get("np", 1))
        if np_ < 1:
            raise CampaignError(f"{where} ({sname}): np = {np_}: need at least 1 MPI rank")
        names = list(grid)
        for values in itertools.product(*(grid[v] for v in names)):
            g = dict(zip(names, values))
            variables = {k: _number(v) for k, v in {**fixed, **g}.items()}
            key = _key(g) if g else "point"
            camp.points.append(Point(sweep=sname, deck=deck, key=key, variables=variables,
                                     grid=g, run_dir=camp.root / sname / key,
                                     checkpoint=checkpoint, np=np_))
    return camp


# ---------------------------------------------------------------- one point


def status(point: Point) -> str:
    """'done', 'resumable' (a checkpoint exists), 'failed', or 'new'.

    Raises CampaignError if the run directory holds another point's run."""
    params_file = point.run_dir / "params.json"
    if params_file.is_file():
        old = json.loads(params_file.read_text())
        if old != point.params():
            raise CampaignError(
                f"{point.run_dir}: holds a run with other parameters ({old}); the campaign "
                f"now asks for {point.params()}: rename the campaign or move that folder")
    if (point.run_dir / "summary.json").is_file():
        return "done" if (point.run_dir / "analysis.json").is_file() else "analyze"
    if (point.run_dir / "checkpoint.state").is_file():
        return "resumable"
    if (point.run_dir / "FAILED").is_file():
        return "failed"
    return "new"


def checkpoint_step(run_dir: Path) -> int:
    """The step of the last complete checkpoint in run_dir."""
    text = (run_dir / "checkpoint.state").read_text()
    m = re.search(r"^variable ckpt_step equal (\d+)", text, re.M)
    if not m:
        raise CampaignError(f"{run_dir / 'checkpoint.state'}: no ckpt_step line")
    return int(m.group(1))


def truncate_dump(path: Path, last_step: int) -> int:
    """Cut a LAMMPS text dump (custom or local) after the frame of last_step:
    frames a killed run wrote past its checkpoint are written again by the
    resumed run.  Returns the number of frames removed."""
    if not path.is_file():
        return 0
    removed = 0
    cut = None
    with open(path, "rb") as fh:
        offset = 0
        expect_step = False
        frame_start = 0
        for line in fh:
            if expect_step:
                if int(line.split()[0]) > last_step:
                    if cut is None:
                        cut = frame_start
                    removed += 1
                expect_step = False
            elif line.startswith(b"ITEM: TIMESTEP"):
                expect_step = True
                frame_start = offset
            offset += len(line)
        size = offset
    if cut is None and size > 0:
        # a frame cut off in the middle of its header lines ends the file
        cut = _incomplete_tail(path)
    if cut is not None:
        with open(path, "rb+") as fh:
            fh.truncate(cut)
    return removed


def _incomplete_tail(path: Path) -> int | None:
    """Offset of a last frame whose atom lines are incomplete (killed mid-write)."""
    with open(path, "rb") as fh:
        data = fh.read()
    start = data.rfind(b"ITEM: TIMESTEP")
    if start < 0:
        return None
    frame = data[start:].split(b"\n")
    try:
        k = next(i for i, line in enumerate(frame) if line.startswith(b"ITEM: NUMBER OF"))
        count = int(frame[k + 1])
        k = next(i for i, line in enumerate(frame) if i > k and
                 (line.startswith(b"ITEM: ATOMS") or line.startswith(b"ITEM: ENTRIES")))
    except (StopIteration, ValueError, IndexError):
        return start
    rows = [line for line in frame[k + 1:] if line.strip()]
    complete = data.endswith(b"\n") and len(rows) == count
    return None if complete else start


def lmp_executable() -> str:
    """The wheel's lmp next to this Python (a venv), else the one on PATH."""
    env = os.environ.get("COHESIVE_LMP")
    if env:
        return env
    here = Path(sys.executable).parent / "lmp"
    return str(here) if here.exists() else (shutil.which("lmp") or "lmp")


def launcher_command(launcher: str, np_: int) -> list[str]:
    if launcher == "srun":
        return ["srun", "-n", str(np_)]
    if launcher == "mpirun":
        mpi = Path(sys.executable).parent / "mpirun"
        return [str(mpi) if mpi.exists() else (shutil.which("mpirun") or "mpirun"),
                "-np", str(np_)]
    if launcher == "none":
        if np_ != 1:
            raise CampaignError(f"np = {np_} needs an MPI launcher (--launcher mpirun|srun)")
        return []
    raise CampaignError(f"launcher {launcher!r}: accepted none, mpirun, srun")


def point_command(camp: Campaign, point: Point, resume: bool, launcher: str = "auto",
                  lmp: str | None = None) -> list[str]:
    """The command line that runs (or resumes) a point."""
    if launcher == "auto":
        launcher = "mpirun" if point.np > 1 else "none"
    cmd = launcher_command(launcher, point.np) + [
        lmp or lmp_executable(), "-nocite", "-log", "none",
        "-in", str(camp.inputs / DECKS[point.deck]),
        "-var", "deckdir", str(camp.inputs) + "/", "-var", "out", str(point.run_dir)]
    for k, v in point.variables.items():
        cmd += ["-var", k, v]
    if point.deck in CHECKPOINTING:
        cmd += ["-var", "checkpoint", _number(point.checkpoint)]
        cmd += ["-var", "resume", "yes" if resume else "no"]
    return cmd


def run_point(camp: Campaign, point: Point, launcher: str = "auto", lmp: str | None = None,
              analyze: bool = True) -> dict:
    """Run, resume or just analyse one point; returns its table row.

    The deck's screen output goes to run_dir/stdout.txt (appended across
    attempts); a failed run leaves run_dir/FAILED with the exit code and the
    last lines, and raises CampaignError."""
    st = status(point)
    point.run_dir.mkdir(parents=True, exist_ok=True)
    (point.run_dir / "params.json").write_text(json.dumps(point.params(), indent=1))
    seconds = 0.0
    if st in ("new", "resumable", "failed"):
        resume = st == "resumable"
        if resume:
            step = checkpoint_step(point.run_dir)
            for dump in ("dump.atoms.lammpstrj", "dump.contacts"):
                truncate_dump(point.run_dir / dump, step)
        (point.run_dir / "FAILED").unlink(missing_ok=True)
        cmd = point_command(camp, point, resume, launcher, lmp)
        t0 = time.perf_counter()
        with open(point.run_dir / "stdout.txt", "a") as out:
            out.write(f"\n### {time.strftime('%Y-%m-%d %H:%M:%S')} "
                      f"{'resume' if resume else 'start'}: {shlex.join(cmd)}\n")
            out.flush()
            # stdout keeps what the deck prints before it opens its log file
            # (the checks of the inputs) as well
            rc = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT,
                                cwd=point.run_dir).returncode
        seconds = time.perf_counter() - t0
        if rc != 0 or not (point.run_dir / "summary.json").is_file():
            tail = _error_tail(point.run_dir)
            (point.run_dir / "FAILED").write_text(f"exit code {rc}\n{tail}\n")
            raise CampaignError(f"{point.ident}: lmp exited with {rc}: {tail}")
        timing = {"lmp_seconds": seconds, "resumed": resume}
        (point.run_dir / "timing.json").write_text(json.dumps(timing))
    if analyze and not (point.run_dir / "analysis.json").is_file():
        cmd = [sys.executable, "-m", "cohesive", "analyze", str(point.run_dir), "--quiet",
               "--no-figures"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise CampaignError(f"{point.ident}: cohesive analyze failed: "
                                f"{res.stderr.strip()[-500:]}")
    return table_row(point)


def _error_tail(run_dir: Path) -> str:
    lines: list[str] = []
    for name in ("log.lammps", "stdout.txt"):
        p = run_dir / name
        if p.is_file():
            lines = p.read_text(errors="replace").splitlines()
            errs = [ln for ln in lines if "ERROR" in ln]
            if errs:
                return errs[-1].strip()
    return " | ".join(ln.strip() for ln in lines[-3:])


def table_row(point: Point) -> dict:
    row: dict = {"sweep": point.sweep, "deck": point.deck, "key": point.key}
    row.update({k: _maybe_float(v) for k, v in point.variables.items()})
    summary = json.loads((point.run_dir / "summary.json").read_text())
    for k in SUMMARY_KEYS:
        if k in summary:
            row[k] = summary[k]
    for k in ("eta", "I", "n", "h0", "mu", "theta", "Bog"):
        if k in summary and k not in row:
            row[k] = summary[k]
    ana_path = point.run_dir / "analysis.json"
    if ana_path.is_file():
        ana = json.loads(ana_path.read_text())
        for k in ANALYSIS_KEYS:
            for kk in (k, k + "_err"):
                if kk in ana:
                    row[kk] = ana[kk]
    timing = point.run_dir / "timing.json"
    if timing.is_file():
        row["lmp_seconds"] = json.loads(timing.read_text())["lmp_seconds"]
    row["run_dir"] = str(point.run_dir.relative_to(point.run_dir.parents[2]))
    return row


def _maybe_float(v: str):
    try:
        return float(v)
    except ValueError:
        return v


# ---------------------------------------------------------------- modes


def run_local(camp: Campaign, jobs: int, launcher: str = "auto", lmp: str | None = None,
              progress: bool = True, only: str | None = None) -> list[dict]:
    """Run every pending point (at most `jobs` at a time); returns the table rows.

    Points fail one by one (FAILED in their folder); the others go on."""
    points = [p for p in camp.points if only is None or p.sweep == only]
    states = {p.ident: status(p) for p in points}
    todo = [p for p in points if states[p.ident] != "done"]
    done = [p for p in points if states[p.ident] == "done"]
    rows = [table_row(p) for p in done]
    failures: list[str] = []
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(points), initial=len(done), unit="point",
                   desc=f"{camp.name}: {len(done)} done, {len(todo)} to run")
    # the costliest points first (the chute, the walls, then the lowest I: most
    # steps per strain), so that the last minutes do not wait on one long point
    todo.sort(key=lambda p: ({"chute": 0, "walls": 1}.get(p.deck, 2),
                             float(p.variables.get("I", 1.0))))
    running: dict[str, Point] = {}
    stop = threading.Event()

    def one(p: Point) -> dict:
        running[p.ident] = p
        try:
            return run_point(camp, p, launcher, lmp)
        finally:
            running.pop(p.ident, None)

    def monitor() -> None:
        # the bar counts points; the postfix shows where the running ones are
        while not stop.wait(5.0):
            bar.set_postfix_str("; ".join(f"{k} {_where(p.run_dir)}"
                                          for k, p in sorted(running.copy().items())))

    watcher = threading.Thread(target=monitor, daemon=True) if bar is not None else None
    if watcher is not None:
        watcher.start()
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {pool.submit(one, p): p for p in todo}
        for fut in as_completed(futures):
            try:
                rows.append(fut.result())
            except CampaignError as err:
                failures.append(str(err))
                if bar is not None:
                    bar.write(f"FAILED {err}")
            if bar is not None:
                bar.set_description(f"{camp.name}: {len(rows)} done, {len(failures)} failed")
                bar.update(1)
    stop.set()
    if bar is not None:
        bar.close()
    write_table(camp, rows)
    if failures:
        raise CampaignError(f"{len(failures)} point(s) failed:\n" + "\n".join(failures))
    return rows


def _where(run_dir: Path) -> str:
    """Where a running point is: the first two columns of its last thermo line
    (step and strain for the shear decks, step and time for the chute)."""
    log = run_dir / "log.lammps"
    try:
        with open(log, "rb") as fh:
            fh.seek(max(0, log.stat().st_size - 4096))
            lines = fh.read().decode(errors="replace").splitlines()
    except OSError:
        return "starting"
    for line in reversed(lines):
        words = line.split()
        if len(words) > 3:
            try:
                values = [float(w) for w in words[:2]]
            except ValueError:
                continue
            return f"at {values[1]:.1f}"
    return "starting"


def collect(camp: Campaign) -> list[dict]:
    """Table rows of the done points (pending ones are listed on stderr)."""
    rows, pending = [], []
    for p in camp.points:
        if status(p) == "done":
            rows.append(table_row(p))
        else:
            pending.append(p.ident)
    if pending:
        print(f"cohesive sweep: {len(pending)} point(s) not done: " + ", ".join(pending[:10])
              + (" ..." if len(pending) > 10 else ""), file=sys.stderr)
    write_table(camp, rows)
    return rows


def write_table(camp: Campaign, rows: list[dict]) -> Path:
    camp.root.mkdir(parents=True, exist_ok=True)
    order = {p.ident: k for k, p in enumerate(camp.points)}
    rows = sorted(rows, key=lambda r: order.get(f"{r['sweep']}/{r['key']}", 1 << 30))
    (camp.root / "table.json").write_text(json.dumps(rows, indent=1))
    columns: list[str] = []
    for r in rows:
        columns += [c for c in r if c not in columns]
    with open(camp.root / "table.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    return camp.root / "table.csv"


SBATCH = """#!/bin/bash
# Job array of campaign {name}: one task per point not done when this script
# was written ({count} of {total}).  Written by `cohesive sweep --slurm`;
# submit with: sbatch {script}
#SBATCH --job-name=cohesive-{name}
#SBATCH --array=1-{count}{throttle}
#SBATCH --ntasks={ntasks}
#SBATCH --cpus-per-task=1
#SBATCH --time={time}
#SBATCH --output={logs}/%x-%A_%a.out
#SBATCH --requeue
{extra}
set -euo pipefail
# points.txt: one point per line ("sweep/key"); task k runs line k.  A task
# that dies is requeued or resubmitted and resumes from its last checkpoint.
point=$(sed -n "${{SLURM_ARRAY_TASK_ID}}p" {points})
[ -n "$point" ] || {{ echo "no point on line $SLURM_ARRAY_TASK_ID of {points}" >&2; exit 1; }}
exec {python} -m cohesive sweep {campaign} --results {results} --inputs {inputs} \\
    --point "$point" --launcher srun
"""


def write_slurm(camp: Campaign, python: str | None = None) -> Path:
    """Write <results>/<campaign>/slurm/{points.txt, sweep.sbatch}; returns the script."""
    pending = [p for p in camp.points if status(p) != "done"]
    if not pending:
        raise CampaignError(f"campaign {camp.name}: every point is done; nothing to submit")
    nps = {p.np for p in pending}
    if len(nps) > 1:
        raise CampaignError(f"campaign {camp.name}: the pending points ask for different "
                            f"numbers of ranks ({sorted(nps)}); submit the sweeps one by one "
                            "with --sweep NAME")
    folder = camp.root / "slurm"
    (folder / "logs").mkdir(parents=True, exist_ok=True)
    points = folder / "points.txt"
    points.write_text("".join(p.ident + "\n" for p in pending))
    s = camp.slurm
    extra = []
    for key in ("partition", "account", "qos", "constraint", "mem-per-cpu"):
        if key in s:
            extra.append(f"#SBATCH --{key}={s[key]}")
    throttle = f"%{int(s['max_running'])}" if "max_running" in s else ""
    script = folder / "sweep.sbatch"
    script.write_text(SBATCH.format(
        name=camp.name, count=len(pending), total=len(camp.points), script=shlex.quote(str(script)),
        throttle=throttle, ntasks=nps.pop(), time=s.get("time", "24:00:00"),
        logs=shlex.quote(str(folder / "logs")), extra="\n".join(extra),
        points=shlex.quote(str(points)), python=shlex.quote(python or sys.executable),
        campaign=shlex.quote(str(camp.path)), results=shlex.quote(str(camp.results)),
        inputs=shlex.quote(str(camp.inputs))))
    script.chmod(0o755)
    return script


# ---------------------------------------------------------------- CLI


def register_cli(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep", help="run a campaign's grid: local in parallel, or a Slurm job array")
    p.add_argument("campaign", help="campaign file (TOML), e.g. inputs/campaigns/reduced.toml")
    p.add_argument("--results", default=None,
                   help="results folder (default: the file's 'results', else ./results)")
    p.add_argument("--inputs", default=None, help="decks folder (default: beside campaigns/)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--slurm", action="store_true",
                      help="write a Slurm job array for the pending points; run nothing")
    mode.add_argument("--collect", action="store_true",
                      help="only gather the done points into table.csv / table.json")
    mode.add_argument("--point", metavar="SWEEP/KEY", help="run one point (a Slurm task)")
    mode.add_argument("--list", action="store_true", help="list the points and their status")
    p.add_argument("--sweep", default=None, help="only this sweep of the campaign")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                   help="points at once in local mode (default: the cores)")
    p.add_argument("--launcher", default="auto", choices=("auto", "none", "mpirun", "srun"),
                   help="MPI launcher of lmp (auto: mpirun when np > 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args) -> int:
    try:
        camp = load_campaign(args.campaign, args.results, args.inputs)
        if args.sweep is not None:
            names = sorted({p.sweep for p in camp.points})
            if args.sweep not in names:
                raise CampaignError(f"--sweep {args.sweep}: the campaign has " + ", ".join(names))
            camp.points = [p for p in camp.points if p.sweep == args.sweep]
        if args.jobs < 1:
            raise CampaignError(f"--jobs {args.jobs}: need at least 1")
        if args.list:
            for p in camp.points:
                print(f"{status(p):10s} {p.ident}")
            return 0
        if args.slurm:
            script = write_slurm(camp)
            print(f"wrote {script} ({sum(1 for _ in open(script.parent / 'points.txt'))} "
                  f"tasks); submit with: sbatch {script}")
            return 0
        if args.point:
            match = [p for p in camp.points if p.ident == args.point]
            if not match:
                raise CampaignError(f"--point {args.point}: not a point of campaign {camp.name}")
            row = run_point(camp, match[0], args.launcher)
            print(json.dumps(row, indent=1))
            return 0
        if args.collect:
            rows = collect(camp)
        else:
            rows = run_local(camp, args.jobs, args.launcher, progress=not args.quiet)
        print(f"{len(rows)} point(s) in {camp.root / 'table.csv'}")
        return 0
    except CampaignError as err:
        print(f"cohesive sweep: error: {err}", file=sys.stderr)
        return 2
