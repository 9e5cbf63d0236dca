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
    checkpoint = 2                    # strain between checkpoints (shear decks; chute: flow time)
    np = 1                            # MPI ranks per point
    continuation = true               # chains of neighbours (also campaign-wide)

Every point gets its own run directory ``<results>/<campaign>/<sweep>/<key>``,
the key made of the grid values (``I0.1_eta30_seed2026``), with
``params.json`` (deck and every -var), the deck's outputs and
``analysis.json`` (``cohesive analyze``).  A point is done when its
``summary.json`` and ``analysis.json`` exist and its parameters are the
campaign's; a point with a checkpoint resumes from it (the dumps are first cut
back to the checkpoint's step), and the shear decks make a resumed run the
same, bit for bit, as an uninterrupted one (``inputs/lib/checkpoint.in``).

With ``continuation = true`` (per sweep, or campaign-wide; decks that take
``-var from``) the points of a sweep form chains of neighbours: for each I a
chain over increasing eta, the chains' first points linked along increasing
I (``plan_chains``); each point starts from the final state of its
predecessor (``-var from``) once that one has finished, from a random gas if
it failed.  The choice is recorded in ``params.json`` (``start``), so a
resumed point continues the same run.  ``chain = ["h0", "Bog"]`` in a sweep
sets the variables the chains run along and link along, in the order of
their grid lists (a stiffness study from soft to stiff).  A continued point's
final state is also kept compressed (``final.restart.gz``, about 100 kB at
n = 800), the one file beside the small outputs that is committed: on a new
machine the points continuing it start from it, as on the machine it ran on.

Local mode runs the pending points over the cores (``--jobs``; a point of
np ranks takes np of them) with a progress bar.  ``--slurm`` writes a job-array script and runs nothing: each
array task runs one point through this same module (``--point``), with
``srun`` as the MPI launcher, into the same layout.  ``--collect`` gathers
the done points into ``table.csv`` and ``table.json``.

An unfinished point's last checkpoint of its transient (no dump needed) is
packed as it comes into ``checkpoint.tar.gz`` (``park_checkpoint``; also
``--park``), which is committed with the small outputs: a clone on a new
machine resumes the point from there (``unpark_checkpoint``).
"""

from __future__ import annotations

import csv
import gzip
import io
import itertools
import json
import math
import os
import queue
import re
import shlex
import shutil
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .io import write_json

DECKS = {"shear": "shear.in", "walls": "shear_walls.in", "chute": "chute.in"}
#: decks whose runs checkpoint and resume, with the default progress between
#: checkpoints: strain for the shear decks; flow time in sqrt(d/g) for the
#: chute, whose transient only is checkpointed (inputs/chute.in)
CHECKPOINTING = {"shear": 2.0, "walls": 2.0, "chute": 50.0}
#: what a deck's checkpoint interval counts
CHECKPOINT_UNIT = {"shear": "strain", "walls": "strain", "chute": "flow time"}
#: summary.json keys copied into the table (when the deck writes them); "strain"
#: is the production done (it replaces the deck variable strain, an alias of
#: min_strain, which the summary gives as min_strain)
SUMMARY_KEYS = ("mu_star", "mu_star_err", "nu", "nu_err", "Z", "Z_err", "P0_over_P",
                "P0_over_P_err", "I_local", "I_local_err", "stop_rule", "strain",
                "min_strain", "max_strain", "target_err", "time_to_steady",
                "steady_detected", "wall_transient", "wall_production", "steps",
                "production_steps", "timestep",
                # the chute deck's: production means with errors, the outcome and
                # the slope at which a ramp's flow stopped or accelerated
                "state", "flow_rate", "flow_rate_err", "mean_velocity", "mean_velocity_err",
                "nu_bulk", "nu_bulk_err", "H", "H_err", "I_bagnold", "I_bagnold_err",
                "theta_event", "theta_final", "time_to_decision")
#: the variables a chain of continued points runs along, per deck, in the
#: order of the links: a chain over the first (cohesion: eta, Bo_g) for each
#: value of the second (I; the chute's slope), the chains' first points linked
#: along the second
CHAIN_VARS = {"shear": ("eta", "I"), "walls": ("eta", "I"), "chute": ("Bog", "theta")}
#: analysis.json keys copied into the table
ANALYSIS_KEYS = ("localisation_D", "localisation_D_noise", "localisation_D_excess",
                 "localisation_shear_fraction", "band_width", "band_width_over_H",
                 "band_concentration", "shear_rate_max", "localised", "delta_nu", "ell_nu",
                 "ell_p", "eps_p", "ell_v", "mu_star_normal",
                 "mu_star_tangential", "mu_star_fabric", "mu_star_eq81", "sliding_fraction",
                 "std_N_over_Nc", "h_star", "h_star_eq44", "plug_thickness", "surface",
                 "tau_over_syy", "tau_over_P", "tan_theta")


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
    #: start each point from its predecessor's final state (-var from)
    continuation: bool = False
    #: ident (sweep/key) of the planned predecessor, None: a chain's first point
    predecessor: str | None = None
    #: the sweep's ``chain``: the variables its chains run and link along, in
    #: the order of their grid lists (empty: CHAIN_VARS, ascending)
    chain: tuple = ()
    #: the grid point's key, shared by its replicas (``key`` without ``_seedN``)
    group: str = ""
    #: which replica of the grid point (0: the deck's seed, the key alone)
    replica: int = 0
    #: how many replicas the grid point has (the sweep's ``replicas``)
    replicas: int = 1

    @property
    def ident(self) -> str:
        return f"{self.sweep}/{self.key}"

    def params(self) -> dict:
        """What identifies the point's results (params.json without its start)."""
        return {"deck": self.deck, "vars": self.variables, "checkpoint": self.checkpoint}


@dataclass
class Campaign:
    name: str
    path: Path
    inputs: Path
    results: Path
    points: list[Point] = field(default_factory=list)
    slurm: dict = field(default_factory=dict)
    #: [figures]: which sweeps are the plane shear, frictionless, walls, chute
    #: and slope-ramp rows of ``cohesive figures`` (empty: told apart by deck,
    #: mu and ramp)
    figures: dict = field(default_factory=dict)
    #: every point of the campaign file, when ``points`` holds a selection
    #: (--sweep): predecessors in other sweeps are looked up here
    every_point: list = field(default_factory=list)

    def find(self, ident: str) -> "Point | None":
        for p in self.every_point or self.points:
            if p.ident == ident:
                return p
        return None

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
    continuation_all = spec.get("continuation", False)
    if not isinstance(continuation_all, bool):
        raise CampaignError(f"{path}: continuation = {continuation_all!r}: must be true or false")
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
        continuation = sw.get("continuation", continuation_all)
        if not isinstance(continuation, bool):
            raise CampaignError(f"{where} ({sname}): continuation = {continuation!r}: must be "
                                "true or false")
        if continuation and not deck_takes_from(inputs, deck):
            raise CampaignError(
                f"{where} ({sname}): continuation = true, but the {deck} deck "
                f"({inputs / DECKS[deck]}) does not take -var from (it cannot start from "
                f"another run's final state); set continuation = false in this sweep")
        runner_vars = ("out", "deckdir", "resume", "checkpoint") + (("from",) if continuation
                                                                     else ())
        for var in list(fixed) + list(grid):
            if var in runner_vars:
                raise CampaignError(f"{where} ({sname}): {var} is set by the runner"
                                    + (" (continuation = true)" if var == "from" else ""))
        chain = sw.get("chain", [])
        if (not isinstance(chain, list) or len(chain) > 2
                or not all(isinstance(v, str) and v in grid for v in chain)):
            raise CampaignError(f"{where} ({sname}): chain = {chain!r}: one or two grid "
                                "variables, the first the chains run along, the second the one "
                                "their first points link along (in the order of the grid lists)")
        if chain and not continuation:
            raise CampaignError(f"{where} ({sname}): chain = {chain!r} needs continuation = true")
        order = {v: [_number(x) for x in grid[v]] for v in chain}
        after = sw.get("after")
        known = {q.ident for q in camp.points}
        if after is not None:
            if not continuation:
                raise CampaignError(f"{where} ({sname}): after = {after!r} needs continuation = true")
            if not isinstance(after, str) or ("{" not in after and after not in known):
                raise CampaignError(f"{where} ({sname}): after = {after!r}: the point (SWEEP/KEY) "
                                    "of an earlier sweep that this sweep's first points continue, "
                                    "or a pattern of it with {VAR} (every point continues its own)")
        checkpoint = sw.get("checkpoint", CHECKPOINTING.get(deck, 0.0))
        unit = CHECKPOINT_UNIT.get(deck, "progress")
        if isinstance(checkpoint, bool) or not isinstance(checkpoint, (int, float)):
            raise CampaignError(f"{where} ({sname}): checkpoint = {checkpoint!r}: the {unit} "
                                "between checkpoints must be a number >= 0 (0: none)")
        checkpoint = float(checkpoint)
        if checkpoint < 0:
            raise CampaignError(f"{where} ({sname}): checkpoint = {checkpoint}: the {unit} "
                                "between checkpoints must be >= 0 (0: none)")
        if checkpoint > 0 and deck not in CHECKPOINTING:
            raise CampaignError(f"{where} ({sname}): checkpoint = {checkpoint}: the {deck} "
                                "deck does not checkpoint; set checkpoint = 0")
        np_ = sw.get("np", 1)
        if isinstance(np_, bool) or not isinstance(np_, int) or np_ < 1:
            raise CampaignError(f"{where} ({sname}): np = {np_!r}: MPI ranks per point, a whole number >= 1")
        replicas = sw.get("replicas", spec.get("replicas", 1))
        if isinstance(replicas, bool) or not isinstance(replicas, int) or replicas < 1:
            raise CampaignError(f"{where} ({sname}): replicas = {replicas!r}: must be a whole "
                                "number >= 1 (independent seeds per grid point; 1: none)")
        if replicas > 1 and "seed" in grid:
            raise CampaignError(f"{where} ({sname}): replicas = {replicas} and grid.seed: the "
                                "replicas set the seeds; give the first in vars.seed")
        seed0 = 0
        if replicas > 1:
            seed0 = fixed.get("seed", deck_seed(inputs))
            if isinstance(seed0, bool) or not isinstance(seed0, int) or seed0 < 1:
                raise CampaignError(f"{where} ({sname}): vars.seed = {seed0!r}: the first seed "
                                    "of the replicas must be a whole number >= 1")
        names = list(grid)
        points = []
        for values in itertools.product(*(grid[v] for v in names)):
            g = dict(zip(names, values))
            variables = {k: _number(v) for k, v in {**fixed, **g}.items()}
            group = _key(g) if g else "point"
            for r in range(replicas):
                # replica 0 is the grid point itself (the deck's or vars' seed, no
                # seed in its key): adding replicas to a campaign keeps its runs
                key, rg, rv = group, g, variables
                if r > 0:
                    seed = replica_seed(seed0, r)
                    key = f"{group}_seed{seed}" if g else f"seed{seed}"
                    rg, rv = {**g, "seed": seed}, {**variables, "seed": str(seed)}
                points.append(Point(sweep=sname, deck=deck, key=key, variables=rv, grid=rg,
                                    run_dir=camp.root / sname / key, checkpoint=checkpoint,
                                    np=np_, continuation=continuation, group=group,
                                    replica=r, replicas=replicas, chain=tuple(chain)))
        if continuation and after is not None and "{" in after:
            # a pattern: every point continues the point it names with its own
            # grid values (e.g. a slope ramp from the steady flow at its Bo_g)
            for p in points:
                try:
                    pred = after.format(**{k: _number(v) for k, v in p.grid.items()})
                except (KeyError, IndexError, ValueError) as err:
                    raise CampaignError(f"{where} ({sname}): after = {after!r}: {err!r} is not "
                                        f"a grid variable of the sweep") from None
                if pred not in known:
                    raise CampaignError(f"{where} ({sname}): after = {after!r} gives {pred} for "
                                        f"{p.key}, not a point of an earlier sweep")
                p.predecessor = pred
        elif continuation:
            for p, pred in zip(points, plan_chains(points, order)):
                p.predecessor = pred if pred is not None else after
        camp.points += points
    figures = spec.get("figures", {})
    if not isinstance(figures, dict):
        raise CampaignError(f"{path}: [figures] must be a table of lists of sweep names")
    for role, names in figures.items():
        if role not in FIGURE_ROLES:
            raise CampaignError(f"{path}: [figures] {role}: accepted roles "
                                + ", ".join(FIGURE_ROLES))
        if (not isinstance(names, list)
                or not all(isinstance(n, str) and n in seen for n in names)):
            raise CampaignError(f"{path}: [figures] {role} = {names!r}: a list of this "
                                f"campaign's sweeps ({', '.join(sorted(seen))})")
    camp.figures = {role: list(names) for role, names in figures.items()}
    return camp


#: the kinds of rows ``cohesive figures`` draws (``[figures]`` of a campaign)
FIGURE_ROLES = ("shear", "frictionless", "walls", "chute", "ramps")


#: seed distance between replicas: the decks draw seed + k and seed + 100 + k
#: for their insertion rounds k, so replicas 1000 apart never share a stream
REPLICA_SEED_STEP = 1000


def replica_seed(seed0: int, replica: int) -> int:
    """The seed of replica ``replica`` of a grid point whose replica 0 has ``seed0``."""
    return seed0 + REPLICA_SEED_STEP * replica


def deck_seed(inputs: Path) -> int:
    """The decks' default seed (``variable seed index N`` of lib/common.in)."""
    text = (Path(inputs) / "lib" / "common.in").read_text(errors="replace")
    m = re.search(r"^variable\s+seed\s+index\s+(\d+)", text, re.M)
    if not m:
        raise CampaignError(f"{inputs / 'lib' / 'common.in'}: no 'variable seed index N' line; "
                            "give the first seed of the replicas in vars.seed")
    return int(m.group(1))


def deck_takes_from(inputs: Path, deck: str) -> bool:
    """Whether a deck starts from another run's final state with -var from
    (its text tests ${fromgas} or ${from}, or includes lib/continuation.in:
    shear.in and shear_walls.in do, chute.in not yet)."""
    try:
        text = (Path(inputs) / DECKS[deck]).read_text(errors="replace")
    except OSError:
        return False
    return re.search(r"\$\{from(gas)?\}|lib/continuation\.in", text) is not None


def _chain_value(v, name: str) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        raise CampaignError(f"continuation: the chains run along {name}, whose values must "
                            f"be numbers (got {v!r})") from None


def plan_chains(points: list[Point], order: dict | None = None) -> list[str | None]:
    """The predecessor (ident) of each point of one sweep, None for the first
    point of a family.

    The chains run along the sweep's ``chain`` variables (Point.chain) in the
    order of their grid lists (``order``: variable -> values as in the keys),
    else along CHAIN_VARS of the deck in increasing order, as follows.

    A family is the points that share every grid value other than eta and I
    (CHAIN_VARS; for the chute Bo_g and theta): seeds, friction, ... are never
    mixed, each is a tree of its own.  In a family, for each I the points form
    a chain over increasing eta; the chains' first points (the lowest eta)
    are linked along increasing I.  The family is thus a tree rooted at
    (lowest I, lowest eta): every point but the root starts from a finished
    neighbour, and once the root is done the points ready to run grow by one
    per finished point (the wavefront of the (I, eta) grid), so --jobs keeps
    its cores busy after the first point.  The chain of the lowest I (the
    costliest points: most steps per strain) starts first."""
    order = order or {}

    def chain_vars(p: Point) -> tuple[str, str]:
        if p.chain:
            return (p.chain + ("",))[:2]
        return CHAIN_VARS.get(p.deck, ("eta", "I"))

    def rank(p: Point, var: str) -> float:
        if var not in p.grid:
            return 0.0
        if var in order:
            return float(order[var].index(_number(p.grid[var])))
        return _chain_value(p.variables[var], var)

    families: dict[tuple, list[Point]] = {}
    for p in points:
        along, across = chain_vars(p)
        fam = tuple((k, _number(v)) for k, v in p.grid.items() if k not in (along, across))
        families.setdefault(fam, []).append(p)
    pred: dict[str, str | None] = {}
    for members in families.values():
        along, across = chain_vars(members[0])
        by_i: dict[float, list[Point]] = {}
        for p in members:
            by_i.setdefault(rank(p, across), []).append(p)
        heads: list[Point] = []
        for i in sorted(by_i):
            chain = sorted(by_i[i], key=lambda p: rank(p, along))
            pred[chain[0].ident] = heads[-1].ident if heads else None
            for a, b in zip(chain, chain[1:]):
                pred[b.ident] = a.ident
            heads.append(chain[0])
    return [pred[p.ident] for p in points]


# ---------------------------------------------------------------- one point


def status(point: Point) -> str:
    """'done', 'resumable' (a checkpoint exists), 'failed', or 'new'.

    Raises CampaignError if the run directory holds another point's run."""
    params_file = point.run_dir / "params.json"
    if params_file.is_file():
        old = json.loads(params_file.read_text())
        old.pop("start", None)     # how the run started, not what it is (recorded_start)
        if old != point.params():
            raise CampaignError(
                f"{point.run_dir}: holds a run with other parameters ({old}); the campaign "
                f"now asks for {point.params()}: rename the campaign or move that folder")
    if (point.run_dir / "summary.json").is_file():
        return "done" if (point.run_dir / "analysis.json").is_file() else "analyze"
    if (point.run_dir / "checkpoint.state").is_file() or \
            (point.run_dir / PARKED_ARCHIVE).is_file():
        return "resumable"
    if (point.run_dir / "FAILED").is_file():
        return "failed"
    return "new"


def recorded_start(point: Point) -> dict | None:
    """The start a run in the point's folder was given (params.json "start":
    ``from``, the ident of the point it continues or None for a random gas;
    ``planned``, the predecessor of the chain; ``note``), None if not recorded
    (a run of continuation = false)."""
    params_file = point.run_dir / "params.json"
    if not params_file.is_file():
        return None
    return json.loads(params_file.read_text()).get("start")


#: a continued point's final state, compressed: committed with the small
#: outputs, so that its successors continue it on any machine
FINAL_ARCHIVE = "final.restart.gz"


def archive_final_state(run_dir: Path) -> Path | None:
    """Write run_dir/final.restart.gz from final.restart (if newer or missing;
    no time stamp in it, so the same state gives the same bytes); None if the
    run left no final.restart."""
    src, dst = run_dir / "final.restart", run_dir / FINAL_ARCHIVE
    if not src.is_file():
        return None
    if dst.is_file() and dst.stat().st_mtime >= src.stat().st_mtime:
        return dst
    tmp = run_dir / (FINAL_ARCHIVE + ".tmp")
    with open(src, "rb") as fin, open(tmp, "wb") as raw, \
            gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0) as fout:
        shutil.copyfileobj(fin, fout)
    tmp.replace(dst)
    return dst


def restore_final_state(run_dir: Path) -> bool:
    """Make run_dir/final.restart exist, from final.restart.gz if need be
    (a point finished on another machine); False if neither exists."""
    target, archive = run_dir / "final.restart", run_dir / FINAL_ARCHIVE
    if target.is_file():
        return True
    if not archive.is_file():
        return False
    # the successors of a point may start at once (--jobs): each decompresses
    # into a file of its own and renames it, so the last rename wins with
    # the same bytes and none finds its file gone
    fd, tmp = tempfile.mkstemp(prefix="final.restart.", suffix=".tmp", dir=run_dir)
    with gzip.open(archive, "rb") as fin, os.fdopen(fd, "wb") as fout:
        shutil.copyfileobj(fin, fout)
    os.replace(tmp, target)
    return True


#: a running or stopped point's last checkpoint, packed for a commit
#: (checkpoint.state, ckpt.restart, blocks.dat): the one file of an
#: unfinished point that is committed, so that a campaign moved to a new
#: machine (or a clone) resumes the point from there instead of from its start
PARKED_ARCHIVE = "checkpoint.tar.gz"
#: the stages whose checkpoint needs no dump (the dumps start with the
#: production; lib/stages.in, inputs/chute.in): a checkpoint of the
#: production (shear decks) or of the chute's ramp needs its dump files,
#: too large to commit, and is not parked
PORTABLE_STAGES = ("transient",)
_PARKED_MEMBERS = ("checkpoint.state", "ckpt.restart", "blocks.dat")


def checkpoint_stage(run_dir: Path) -> str | None:
    """The stage of the last complete checkpoint in run_dir (None: none)."""
    state = run_dir / "checkpoint.state"
    if not state.is_file():
        return None
    m = re.search(r"^variable stage string (\S+)", state.read_text(), re.M)
    return m.group(1) if m else None


def park_checkpoint(run_dir: Path) -> tuple[str, int | None]:
    """Pack run_dir's last checkpoint into run_dir/checkpoint.tar.gz if it is
    of a portable stage and newer than the archive there.  Returns (what,
    step): what is 'parked', 'current' (the archive holds it already),
    'not portable' (a production or ramp checkpoint: the archive, if any,
    keeps an older transient one), 'finished' or 'none' (no checkpoint).
    The archive has no time stamps (the same checkpoint gives the same
    bytes); blocks.dat is cut to its complete lines (the deck appends to it
    while it runs, and a resumed run cuts the lines past its checkpoint)."""
    if (run_dir / "summary.json").is_file():
        return "finished", None
    # the deck renames ckpt.restart into place before checkpoint.state: a
    # state read before and after the copy names the restart that was copied
    for _attempt in range(3):
        if not (run_dir / "checkpoint.state").is_file() or \
                not (run_dir / "ckpt.restart").is_file():
            return "none", None
        before = (run_dir / "checkpoint.state").read_bytes()
        step = checkpoint_step(run_dir)
        if checkpoint_stage(run_dir) not in PORTABLE_STAGES:
            return "not portable", step
        archive = run_dir / PARKED_ARCHIVE
        if archive.is_file() and parked_step(run_dir) == step:
            return "current", step
        restart = (run_dir / "ckpt.restart").read_bytes()
        blocks = b""
        if (run_dir / "blocks.dat").is_file():
            blocks = (run_dir / "blocks.dat").read_bytes()
            blocks = blocks[:blocks.rfind(b"\n") + 1]
        if (run_dir / "checkpoint.state").read_bytes() != before:
            continue     # a new checkpoint came in while reading: once more
        tmp = run_dir / (PARKED_ARCHIVE + ".tmp")
        with open(tmp, "wb") as raw, \
                gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0) as gz, \
                tarfile.open(fileobj=gz, mode="w", format=tarfile.USTAR_FORMAT) as tar:
            for name, data in zip(_PARKED_MEMBERS, (before, restart, blocks)):
                info = tarfile.TarInfo(name)
                info.size, info.mode = len(data), 0o644
                tar.addfile(info, io.BytesIO(data))
        tmp.replace(archive)
        return "parked", step
    return "none", None


def parked_step(run_dir: Path) -> int | None:
    """The checkpoint step held by run_dir/checkpoint.tar.gz (None: no archive)."""
    archive = run_dir / PARKED_ARCHIVE
    if not archive.is_file():
        return None
    with tarfile.open(archive, "r:gz") as tar:
        text = tar.extractfile("checkpoint.state").read().decode()
    m = re.search(r"^variable ckpt_step equal (\d+)", text, re.M)
    if not m:
        raise CampaignError(f"{archive}: its checkpoint.state has no ckpt_step line")
    return int(m.group(1))


def unpark_checkpoint(run_dir: Path) -> bool:
    """Unpack run_dir/checkpoint.tar.gz when run_dir has no ckpt.restart of
    its own (a point parked on another machine); a local checkpoint is the
    same run or further on and wins.  True if it unpacked."""
    archive = run_dir / PARKED_ARCHIVE
    if (run_dir / "ckpt.restart").is_file() or not archive.is_file():
        return False
    with tarfile.open(archive, "r:gz") as tar:
        # ckpt.restart last: unpacking stopped half-way is done again
        for name in ("checkpoint.state", "blocks.dat", "ckpt.restart"):
            data = tar.extractfile(name).read()
            tmp = run_dir / (name + ".unpark")
            tmp.write_bytes(data)
            tmp.replace(run_dir / name)
    return True


def finished(camp: Campaign, ident: str) -> bool:
    """Whether the point `ident` of the campaign has a finished run (its
    summary.json, params of the campaign) with a final state to continue from
    (final.restart, or final.restart.gz)."""
    point = camp.find(ident)
    if point is None:
        return False
    try:
        st = status(point)
    except CampaignError:
        return False
    run_dir = point.run_dir
    return st in ("done", "analyze") and ((run_dir / "final.restart").is_file()
                                          or (run_dir / FINAL_ARCHIVE).is_file())


def plan_start(camp: Campaign, point: Point) -> dict | None:
    """How a point that runs afresh (new or failed) starts: None without
    continuation; else from its predecessor if that one finished, else from a
    random gas, with the reason in ``note``."""
    if not point.continuation:
        return None
    pred = point.predecessor
    if pred is None:
        return {"from": None, "planned": None, "note": "random gas (the first point of its chain)"}
    if finished(camp, pred):
        return {"from": pred, "planned": pred, "note": f"from {pred}"}
    match = [p for p in [camp.find(pred)] if p is not None]
    if match and (match[0].run_dir / "FAILED").is_file():
        why = "failed"
    elif match and (match[0].run_dir / "summary.json").is_file():
        why = "left no final.restart"
    else:
        why = "has not finished"
    return {"from": None, "planned": pred, "note": f"random gas: the predecessor {pred} {why}"}


def from_dir(camp: Campaign, point: Point, start: dict | None) -> str | None:
    """The -var from of a start: the predecessor's run directory relative to
    the point's own (the run's working directory), so that a results folder
    moved between a checkpoint and its resume still names the same run."""
    if not start or not start.get("from"):
        return None
    return os.path.relpath(camp.root / start["from"], point.run_dir)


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
                  lmp: str | None = None, start: dict | None = None) -> list[str]:
    """The command line that runs (or resumes) a point; ``start`` (plan_start,
    recorded_start) adds -var from with the predecessor's run directory."""
    if launcher == "auto":
        launcher = "mpirun" if point.np > 1 else "none"
    cmd = launcher_command(launcher, point.np) + [
        lmp or lmp_executable(), "-nocite", "-log", "none",
        "-in", str(camp.inputs / DECKS[point.deck]),
        "-var", "deckdir", str(camp.inputs) + "/", "-var", "out", str(point.run_dir)]
    for k, v in point.variables.items():
        cmd += ["-var", k, v]
    source = from_dir(camp, point, start)
    if source is not None:
        cmd += ["-var", "from", source]
    if point.deck in CHECKPOINTING:
        cmd += ["-var", "checkpoint", _number(point.checkpoint)]
        cmd += ["-var", "resume", "yes" if resume else "no"]
    return cmd


def run_point(camp: Campaign, point: Point, launcher: str = "auto", lmp: str | None = None,
              analyze: bool = True, on_run_end=None, notify=None) -> dict:
    """Run, resume or just analyse one point; returns its table row.

    The deck's screen output goes to run_dir/stdout.txt (appended across
    attempts); a failed run leaves run_dir/FAILED with the exit code and the
    last lines, and raises CampaignError.  A point that runs afresh starts as
    plan_start says; a resumed one as its params.json recorded.
    ``on_run_end(ok)`` is called once the deck has ended (before the
    analysis): the points continuing this one may start; ``notify(text)``
    gets the start of a point whose predecessor failed."""
    try:
        st = status(point)
    except CampaignError:
        if on_run_end is not None:
            on_run_end(False)
        raise
    point.run_dir.mkdir(parents=True, exist_ok=True)
    start = plan_start(camp, point) if st in ("new", "failed") else recorded_start(point)
    params = point.params()
    if start is not None:
        params["start"] = start
    write_json(point.run_dir / "params.json", params)
    seconds = 0.0
    try:
        if st in ("new", "resumable", "failed"):
            resume = st == "resumable"
            if resume:
                unpark_checkpoint(point.run_dir)
                step = checkpoint_step(point.run_dir)
                # (the chute's production dumps are written anew from its
                # transient's checkpoint; its ramp's frames append)
                for dump in ("dump.atoms.lammpstrj", "dump.contacts", "dump.ramp.lammpstrj"):
                    truncate_dump(point.run_dir / dump, step)
            (point.run_dir / "FAILED").unlink(missing_ok=True)
            if start is not None and start.get("from"):
                pred_dir = camp.root / start["from"]
                if not restore_final_state(pred_dir):
                    raise CampaignError(f"{point.ident}: starts from {start['from']}, whose "
                                        f"folder {pred_dir} has no final.restart(.gz)")
            cmd = point_command(camp, point, resume, launcher, lmp, start)
            how = "resume" if resume else "start"
            if start is not None:
                how += f" ({start['note']})"
                if notify is not None and start["planned"] and not start["from"] and not resume:
                    notify(f"{point.ident}: {start['note']}")
            t0 = time.perf_counter()
            with open(point.run_dir / "stdout.txt", "a") as out:
                out.write(f"\n### {time.strftime('%Y-%m-%d %H:%M:%S')} "
                          f"{how}: {shlex.join(cmd)}\n")
                out.flush()
                # stdout keeps what the deck prints before it opens its log file
                # (the checks of the inputs) as well
                rc = _run_parking(cmd, out, point)
            seconds = time.perf_counter() - t0
            if rc != 0 or not (point.run_dir / "summary.json").is_file():
                tail = _error_tail(point.run_dir)
                (point.run_dir / "FAILED").write_text(f"exit code {rc}\n{tail}\n")
                raise CampaignError(f"{point.ident}: lmp exited with {rc}: {tail}")
            if point.continuation:
                archive_final_state(point.run_dir)
            (point.run_dir / PARKED_ARCHIVE).unlink(missing_ok=True)   # finished: not needed
            timing = {"lmp_seconds": seconds, "resumed": resume, "np": point.np}
            if start is not None:
                timing.update({"from": start["from"], "start": start["note"]})
            write_json(point.run_dir / "timing.json", timing)
    except BaseException:
        if on_run_end is not None:
            on_run_end(False)
        raise
    if on_run_end is not None:
        on_run_end(True)
    if analyze and not (point.run_dir / "analysis.json").is_file():
        cmd = [sys.executable, "-m", "cohesive", "analyze", str(point.run_dir), "--quiet",
               "--no-figures"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise CampaignError(f"{point.ident}: cohesive analyze failed: "
                                f"{res.stderr.strip()[-500:]}")
    return table_row(point)


#: seconds between two looks for a new checkpoint to park
PARK_POLL = 10.0


def _run_parking(cmd: list[str], out, point: Point) -> int:
    """Run the deck; park every new checkpoint of a portable stage as it comes
    (park_checkpoint), so that a machine that dies leaves a committable
    checkpoint behind.  Returns the exit code."""
    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=point.run_dir)
    state = point.run_dir / "checkpoint.state"
    seen = None     # the first look parks a checkpoint already there (a resumed run's)
    while True:
        try:
            rc = proc.wait(timeout=PARK_POLL)
            break
        except subprocess.TimeoutExpired:
            pass
        except BaseException:
            proc.kill()
            proc.wait()
            raise
        stamp = state.stat().st_mtime_ns if state.is_file() else None
        if stamp is not None and stamp != seen:
            seen = stamp
            park_checkpoint(point.run_dir)
    return rc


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
    row: dict = {"sweep": point.sweep, "deck": point.deck, "key": point.key,
                 "group": point.group or point.key, "replica": point.replica}
    row.update({k: _maybe_float(v) for k, v in point.variables.items()})
    summary = json.loads((point.run_dir / "summary.json").read_text())
    for k in SUMMARY_KEYS:
        if k in summary:
            row[k] = summary[k]
    for k in ("eta", "I", "n", "h0", "mu", "theta", "Bog", "seed"):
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
        t = json.loads(timing.read_text())
        row["lmp_seconds"] = t["lmp_seconds"]
        # lmp_seconds is the last attempt's: a resumed run's misses the attempts before
        row["resumed"] = t.get("resumed", False)
    # the point it continued (-var from), "" for a random gas; how it started
    start = recorded_start(point)
    row["predecessor"] = (start or {}).get("from") or ""
    row["start"] = start["note"] if start else "random gas"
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
    """Run every pending point (their ranks on at most `jobs` cores at a time);
    returns the table rows.

    Points fail one by one (FAILED in their folder); the others go on.  With
    continuation, a point that runs afresh waits until its predecessor's run
    has ended (finished: it starts from it; failed: from a random gas)."""
    points = [p for p in camp.points if only is None or p.sweep == only]
    states = {p.ident: status(p) for p in points}
    todo = [p for p in points if states[p.ident] != "done"]
    done = [p for p in points if states[p.ident] == "done"]
    for p in done:
        if p.continuation:
            archive_final_state(p.run_dir)    # finished before the runner archived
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
    waits = pending_predecessors(todo, states)
    running: dict[str, Point] = {}
    stop = threading.Event()
    events: queue.Queue = queue.Queue()

    def say(text: str) -> None:
        if bar is not None:
            bar.write(text)
        else:
            print(f"cohesive sweep: {text}", file=sys.stderr)

    def one(p: Point) -> None:
        running[p.ident] = p
        try:
            row = run_point(camp, p, launcher, lmp,
                            on_run_end=lambda ok: events.put(("ended", p.ident)), notify=say)
            events.put(("done", p, row, None))
        except Exception as err:   # noqa: BLE001 - reported with the point, the others go on
            events.put(("done", p, None, err))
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
    queued = list(todo)
    ended: set[str] = set()     # points whose deck has ended (their successors may start)
    active = finished_count = 0
    while finished_count < len(todo):
        for p in startable(queued, waits, ended, active, jobs):
            queued.remove(p)
            active += p.np
            threading.Thread(target=one, args=(p,), daemon=True).start()
        msg = events.get()
        if msg[0] == "ended":
            ended.add(msg[1])
            continue
        _, p, row, err = msg
        ended.add(p.ident)
        active -= p.np
        finished_count += 1
        if err is None:
            rows.append(row)
        else:
            text = str(err) if isinstance(err, CampaignError) else f"{p.ident}: {err!r}"
            failures.append(text)
            if bar is not None:
                bar.write(f"FAILED {text}")
        if bar is not None:
            bar.set_description(f"{camp.name}: {len(rows)} done, {len(failures)} failed")
            bar.update(1)
    stop.set()
    if bar is not None:
        bar.close()
    rows = write_table(camp, rows)
    if failures:
        raise CampaignError(f"{len(failures)} point(s) failed:\n" + "\n".join(failures))
    return rows


def startable(queued: list[Point], waits: dict[str, str], ended: set[str], busy: int,
              cores: int) -> list[Point]:
    """The queued points to start now, in queue order: those whose predecessor
    (``waits``) has ended and whose ranks fit in the free cores (``cores``
    minus the ``busy`` ranks of the running points); a point of more ranks
    than ``cores`` starts alone.  Ranks beyond the cores would spin against
    each other (MPI ranks poll while they wait)."""
    out = []
    for p in queued:
        if waits.get(p.ident) is not None and waits[p.ident] not in ended:
            continue
        if busy + p.np <= max(cores, 1) or busy == 0:
            out.append(p)
            busy += p.np
    return out


def pending_predecessors(todo: list[Point], states: dict[str, str]) -> dict[str, str]:
    """ident -> the predecessor it must wait for, for the points of `todo` that
    run afresh (new, failed) with continuation while their predecessor is to
    run too (its deck not ended: new, failed, resumable).  A resumed point
    keeps the start it had and waits for nothing."""
    ids = {p.ident for p in todo}
    return {p.ident: p.predecessor for p in todo
            if p.continuation and states[p.ident] in ("new", "failed")
            and p.predecessor in ids and states[p.predecessor] in ("new", "failed", "resumable")}


def chain_levels(todo: list[Point], states: dict[str, str]) -> dict[str, int]:
    """The wave in which each pending point can run: 0 if it waits for no
    predecessor, else one more than its predecessor's."""
    waits = pending_predecessors(todo, states)
    level: dict[str, int] = {}
    for p in todo:
        path = [p.ident]
        while path[-1] in waits and waits[path[-1]] not in level:
            path.append(waits[path[-1]])
        base = level.get(path[-1], 0 if path[-1] not in waits else level[waits[path[-1]]] + 1)
        for k, ident in enumerate(reversed(path)):
            level[ident] = base + k
    return level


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
            if p.continuation:
                archive_final_state(p.run_dir)
            rows.append(table_row(p))
        else:
            pending.append(p.ident)
    if pending:
        print(f"cohesive sweep: {len(pending)} point(s) not done: " + ", ".join(pending[:10])
              + (" ..." if len(pending) > 10 else ""), file=sys.stderr)
    return write_table(camp, rows)


#: table keys that are a cost: a replicated grid point's is the sum over its
#: replicas (production and transient strain, steps, wall seconds)
COST_KEYS = ("strain", "time_to_steady", "steps", "production_steps", "wall_transient",
             "wall_production", "lmp_seconds")


def replica_row(runs: list[dict]) -> dict:
    """One table row for the replicas of a grid point (their run rows).

    Every quantity X that has an error X_err in some run becomes the mean
    over the replicas, with

        X_err = max( sqrt(sum_i err_i^2) / k ,  s / sqrt(k) )

    (X_err_within, X_err_scatter): the runs' own errors combined, unless the
    replicas scatter more than these say, s their standard deviation.  This
    is the Particle Data Group's scale factor S = max(1, sqrt(chi^2/(k-1)))
    for equal errors: the runs' errors where they are honest (mu*), the
    scatter where a mode slower than one production leaves them too small
    (nu at eta >= 30; docs/reproduction.md, where it is checked on groups of
    replicas).  The costs (COST_KEYS) are summed; other numbers averaged;
    ``localised`` is true if any replica localised (``localised_replicas``
    counts them); texts that differ are joined with "; "."""
    if len(runs) == 1:
        return {**runs[0], "replicas": 1}
    from .stats import mean_error
    runs = sorted(runs, key=lambda r: r.get("replica", 0))
    k = len(runs)
    out: dict = {}
    keys: list[str] = []
    for r in runs:
        keys += [c for c in r if c not in keys]
    with_err = {c[:-4] for c in keys if c.endswith("_err") and c[:-4] in keys}
    for c in keys:
        values = [r.get(c) for r in runs]
        nums = [_num(v) for v in values]
        if c in ("key", "replica", "run_dir", "seed"):
            continue
        if c in with_err:
            x = [v for v in nums if v is not None]
            out[c] = sum(x) / len(x) if x else None
            errs = [_num(r.get(c + "_err")) for r in runs]
            within = (math.sqrt(sum(e * e for e in errs)) / k
                      if all(e is not None for e in errs) else None)
            scatter = _num(mean_error(x)) if len(x) == k else None
            known = [e for e in (within, scatter) if e is not None]
            out[c + "_err"] = max(known) if known else None
            out[c + "_err_within"] = within
            out[c + "_err_scatter"] = scatter
        elif c.endswith("_err") and c[:-4] in with_err:
            continue
        elif c == "localised":
            flags = [str(v).lower() == "true" for v in values if v not in (None, "")]
            out[c] = any(flags) if flags else None
            out["localised_replicas"] = sum(flags)
        elif c == "resumed":
            out[c] = any(bool(v) for v in values)
        elif all(isinstance(v, bool) for v in values):
            out[c] = all(values)
        elif all(v is not None for v in nums) and not any(isinstance(v, bool) for v in values):
            out[c] = sum(nums) if c in COST_KEYS else sum(nums) / k
        else:
            texts = list(dict.fromkeys("" if v is None else str(v) for v in values))
            out[c] = texts[0] if len(texts) == 1 else "; ".join(texts)
    out["key"] = runs[0]["group"]
    out["replicas"] = k
    out["seeds"] = "; ".join(str(r.get("seed", "")) for r in runs)
    out["run_dir"] = runs[0]["run_dir"]
    out["run_dirs"] = "; ".join(r["run_dir"] for r in runs)
    return out


def _write_rows(stem: Path, rows: list[dict], json_too: bool = True) -> None:
    if json_too:
        write_json(stem.with_suffix(".json"), rows)
    columns: list[str] = []
    for r in rows:
        columns += [c for c in r if c not in columns]
    with open(stem.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)


def write_table(camp: Campaign, rows: list[dict]) -> list[dict]:
    """Write the runs' rows (runs.csv / runs.json, one per run) and the
    campaign's table (table.csv / table.json, one per grid point whose
    replicas are all done: :func:`replica_row`); returns the table's rows."""
    camp.root.mkdir(parents=True, exist_ok=True)
    order = {p.ident: k for k, p in enumerate(camp.points)}
    rows = sorted(rows, key=lambda r: order.get(f"{r['sweep']}/{r['key']}", 1 << 30))
    _write_rows(camp.root / "runs", rows)
    by_ident = {f"{r['sweep']}/{r['key']}": r for r in rows}
    groups: dict[tuple, list[Point]] = {}
    for p in camp.points:
        groups.setdefault((p.sweep, p.group or p.key), []).append(p)
    table = []
    for members in groups.values():
        runs = [by_ident.get(p.ident) for p in members]
        if all(r is not None for r in runs):
            table.append(replica_row(runs))
    _write_rows(camp.root / "table", table)
    return table


def wall_seconds(summary: dict, timing: dict) -> float:
    """The wall seconds of a done run.  timing.json has the last attempt's lmp
    seconds; for a resumed run the run control's wall seconds over all
    attempts (transient, production, scan: summary.json) count instead when
    larger, which miss only the setup before the run control starts
    (packing, closing, deposit) of the first attempt."""
    control = sum(float(summary.get(k) or 0.0)
                  for k in ("wall_transient", "wall_production", "wall_scan"))
    seconds = float(timing.get("lmp_seconds", control))
    if timing.get("resumed", False):
        seconds = max(seconds, control)
    return seconds


def point_cost(point: Point) -> dict:
    """The cost of a done point: wall seconds of lmp (wall_seconds) and
    core-seconds (times its ranks).  The ranks are those timing.json records
    (points run before it recorded them: the sweep's np)."""
    summary = json.loads((point.run_dir / "summary.json").read_text())
    timing_file = point.run_dir / "timing.json"
    timing = json.loads(timing_file.read_text()) if timing_file.is_file() else {}
    seconds = wall_seconds(summary, timing)
    resumed = bool(timing.get("resumed", False))
    # the ranks it ran on (timing.json; before it kept them: the sweep's)
    ranks = int(timing.get("np", point.np))
    return {"sweep": point.sweep, "key": point.key, "np": ranks, "seconds": seconds,
            "core_seconds": seconds * ranks, "resumed": resumed,
            "steps": summary.get("steps")}


def cost_report(camp: Campaign) -> dict:
    """Core-hours per sweep of the done points (issue 16, item 6), written to
    cost.json (per sweep and per point) and cost.csv (per point)."""
    per_point, sweeps = [], {}
    for p in camp.points:
        entry = sweeps.setdefault(p.sweep, {"points": 0, "done": 0, "np": p.np, "ranks": [],
                                            "core_seconds": 0.0, "per_point": []})
        entry["points"] += 1
        if status(p) != "done":
            continue
        c = point_cost(p)
        per_point.append(c)
        entry["done"] += 1
        entry["core_seconds"] += c["core_seconds"]
        entry["per_point"].append(c["core_seconds"])
        if c["np"] not in entry["ranks"]:
            entry["ranks"] = sorted(entry["ranks"] + [c["np"]])
    for entry in sweeps.values():
        pp = entry.pop("per_point")
        entry["core_hours"] = entry["core_seconds"] / 3600.0
        entry["core_minutes_per_point"] = ({"mean": sum(pp) / len(pp) / 60.0,
                                            "min": min(pp) / 60.0, "max": max(pp) / 60.0}
                                           if pp else None)
    total = sum(e["core_seconds"] for e in sweeps.values())
    report = {"campaign": camp.name, "core_hours": total / 3600.0, "sweeps": sweeps,
              "points": per_point}
    camp.root.mkdir(parents=True, exist_ok=True)
    write_json(camp.root / "cost.json", report)
    _write_rows(camp.root / "cost", per_point, json_too=False)
    return report


def cost_markdown(report: dict) -> str:
    lines = ["| sweep | ranks run on | done | core-hours | core-min per point: mean (min-max) |",
             "|---|---|---|---|---|"]
    for name, e in report["sweeps"].items():
        pp = e["core_minutes_per_point"]
        ranks = ", ".join(str(k) for k in e["ranks"]) or f"({e['np']})"
        lines.append(f"| {name} | {ranks} | {e['done']} of {e['points']} | "
                     f"{e['core_hours']:.2f} | "
                     + (f"{pp['mean']:.1f} ({pp['min']:.1f}-{pp['max']:.1f})" if pp else "—")
                     + " |")
    lines.append(f"| all | | {len(report['points'])} | {report['core_hours']:.2f} | |")
    return "\n".join(lines)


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
[ -n "$point" ] || {{ echo "no point on line $SLURM_ARRAY_TASK_ID of "{points} >&2; exit 1; }}
exec {python} -m cohesive sweep {campaign} --results {results} --inputs {inputs} \\
    --point "$point" --launcher srun
"""


SUBMIT = """#!/bin/bash
# Campaign {name} with continuation: the {count} points not done when this
# script was written, in {waves} waves; a point of wave k continues a point of
# wave k-1 (-var from), so each wave is a job array of {sbatch} that starts
# once the wave before has ended (afterany: a point whose predecessor failed
# starts from a random gas and says so in its stdout.txt).  Written by
# `cohesive sweep --slurm`; run it on the login node: bash {script}
set -euo pipefail
{lines}
"""


def write_slurm(camp: Campaign, python: str | None = None) -> Path:
    """Write <results>/<campaign>/slurm/{points.txt, sweep.sbatch}; returns the
    script to submit: sweep.sbatch, or with continuation submit.sh, which
    submits the waves of chain_levels (points.K.txt) one after the other."""
    states = {p.ident: status(p) for p in camp.points}
    pending = [p for p in camp.points if states[p.ident] != "done"]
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
    levels = chain_levels(pending, states)
    waves = [[p for p in pending if levels[p.ident] == k]
             for k in range(max(levels.values()) + 1)]
    for old in folder.glob("points.*.txt"):
        old.unlink()
    (folder / "submit.sh").unlink(missing_ok=True)
    script = folder / "sweep.sbatch"
    if len(waves) > 1:
        files = [folder / f"points.{k}.txt" for k in range(len(waves))]
        for f, wave in zip(files, waves):
            f.write_text("".join(p.ident + "\n" for p in wave))
        # the wave's file is the script's argument (the first wave's by default)
        points_arg = f'"${{1:-{files[0]}}}"'
        count = len(waves[0])
    else:
        points_arg = shlex.quote(str(points))
        count = len(pending)
    script.write_text(SBATCH.format(
        name=camp.name, count=count, total=len(camp.points), script=shlex.quote(str(script)),
        throttle=throttle, ntasks=nps.pop(), time=s.get("time", "24:00:00"),
        logs=shlex.quote(str(folder / "logs")), extra="\n".join(extra),
        points=points_arg, python=shlex.quote(python or sys.executable),
        campaign=shlex.quote(str(camp.path)), results=shlex.quote(str(camp.results)),
        inputs=shlex.quote(str(camp.inputs))))
    script.chmod(0o755)
    if len(waves) == 1:
        return script
    lines = []
    for k, (f, wave) in enumerate(zip(files, waves)):
        after = "" if k == 0 else ' --dependency=afterany:"${jid%%;*}"'
        lines.append(f"jid=$(sbatch --parsable --array=1-{len(wave)}{throttle}{after} "
                     f"{shlex.quote(str(script))} {shlex.quote(str(f))})")
        lines.append(f'echo "wave {k}: job ${{jid%%;*}}, {len(wave)} point(s)"')
    submit = folder / "submit.sh"
    submit.write_text(SUBMIT.format(name=camp.name, count=len(pending), waves=len(waves),
                                    sbatch=shlex.quote(str(script)),
                                    script=shlex.quote(str(submit)), lines="\n".join(lines)))
    submit.chmod(0o755)
    return submit


# ---------------------------------------------------------------- comparison


def load_table(path: str | Path, results: str | Path | None = None) -> list[dict]:
    """The rows of a campaign's table: a table.json or table.csv, a folder
    holding table.json (``results/reduced``), or a campaign file (its table
    under ``results``).  Empty CSV cells and JSON nulls are None."""
    path = Path(path)
    if path.suffix == ".toml":
        path = load_campaign(path, results).root / "table.json"
    elif path.is_dir():
        path = path / "table.json"
    if not path.is_file():
        raise CampaignError(f"{path}: no such table (run the campaign, or cohesive sweep "
                            "--collect)")
    if path.suffix == ".csv":
        cells = {"": None, "True": True, "False": False}
        with open(path, newline="") as fh:
            return [{k: cells[v] if v in cells else _maybe_float(v) for k, v in r.items()}
                    for r in csv.DictReader(fh)]
    return json.loads(path.read_text())


def _num(v) -> float | None:
    """A finite number, or None (null, "", n/a, nan, text)."""
    if isinstance(v, bool) or v is None:
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _wall(row: dict) -> tuple[float | None, bool]:
    """(wall seconds of a point, whether it is the run control's time only):
    lmp_seconds, the whole process, for a run made in one attempt; for a
    resumed one (lmp_seconds is its last attempt's) the time the run control
    counted over every attempt, transient + production, without the closing."""
    lmp = _num(row.get("lmp_seconds"))
    if lmp is not None and not row.get("resumed"):
        return lmp, False
    parts = [_num(row.get("wall_transient")), _num(row.get("wall_production"))]
    if all(x is not None for x in parts):
        return sum(parts), True
    return lmp, lmp is not None


COMPARED = ("mu_star", "nu")


def compare_campaigns(a: list[dict], b: list[dict], sigmas: float = 2.0) -> dict:
    """Point by point (sweep/key) comparison of two campaigns' tables, A the
    reference (e.g. fixed strain from a random gas), B the other (target error
    with continuation): the production strain, the transient strain (to the
    steady state), the wall time, their totals over the points in both and
    what B saves (negative: adds); and whether mu* and nu agree, |B - A| <=
    sigmas * sqrt(err_A^2 + err_B^2), "n/a" where an error is missing."""
    index_a = {(r["sweep"], r["key"]): r for r in a}
    index_b = {(r["sweep"], r["key"]): r for r in b}
    both = [k for k in index_a if k in index_b]
    points = []
    totals = {q: {"A": 0.0, "B": 0.0, "points": 0} for q in ("strain", "time_to_steady", "wall")}
    counts = {"agree": 0, "differ": 0, "n/a": 0}
    for k in both:
        ra, rb = index_a[k], index_b[k]
        pt = {"sweep": k[0], "key": k[1], "predecessor": rb.get("predecessor") or "",
              "stop_rule": {"A": ra.get("stop_rule"), "B": rb.get("stop_rule")}}
        for q in ("strain", "time_to_steady"):
            pt[q] = {"A": _num(ra.get(q)), "B": _num(rb.get(q))}
        (wa, fa), (wb, fb) = _wall(ra), _wall(rb)
        pt["wall"] = {"A": wa, "B": wb, "A_run_control_only": fa, "B_run_control_only": fb}
        for q in totals:
            if pt[q]["A"] is not None and pt[q]["B"] is not None:
                totals[q]["A"] += pt[q]["A"]
                totals[q]["B"] += pt[q]["B"]
                totals[q]["points"] += 1
        verdicts = []
        for q in COMPARED:
            xa, xb = _num(ra.get(q)), _num(rb.get(q))
            ea, eb = _num(ra.get(q + "_err")), _num(rb.get(q + "_err"))
            sigma = math.hypot(ea, eb) if ea is not None and eb is not None else None
            if xa is None or xb is None or sigma is None or sigma == 0:
                z, verdict = None, "n/a"
            else:
                z = (xb - xa) / sigma
                verdict = "agree" if abs(z) <= sigmas else "differ"
            pt[q] = {"A": xa, "A_err": ea, "B": xb, "B_err": eb, "diff": None if
                     xa is None or xb is None else xb - xa, "diff_over_err": z,
                     "verdict": verdict}
            verdicts.append(verdict)
        known = [v for v in verdicts if v != "n/a"]
        pt["verdict"] = ("n/a" if not known else "differ" if "differ" in known else "agree")
        counts[pt["verdict"]] += 1
        points.append(pt)
    for q, t in totals.items():
        t["saved"] = t["A"] - t["B"]
        t["saved_fraction"] = t["saved"] / t["A"] if t["A"] > 0 else None
    return {"sigmas": sigmas, "points": points, "totals": totals, "verdicts": counts,
            "only_A": [f"{s}/{k}" for s, k in index_a if (s, k) not in index_b],
            "only_B": [f"{s}/{k}" for s, k in index_b if (s, k) not in index_a]}


def format_comparison(res: dict, names: tuple[str, str] = ("A", "B")) -> str:
    """The comparison as a text table, then the totals and the verdicts."""
    na, nb = names

    def f(x, p=1):
        return "-" if x is None else f"{x:.{p}f}"

    def val(d, p=4):
        if d["A"] is None and d["B"] is None:
            return "-"
        e = lambda x: "n/a" if x is None else f"{x:.{p}f}"
        z = "n/a" if d["diff_over_err"] is None else f"{d['diff_over_err']:+.2f}"
        return f"{f(d['A'], p)}±{e(d['A_err'])} {f(d['B'], p)}±{e(d['B_err'])} {z}"

    head = ["point", "from", "stop A/B", "prod strain A->B", "transient A->B", "wall s A->B",
            "mu* A, B, d/sigma", "nu A, B, d/sigma", "agree"]
    body = []
    marked = False
    for pt in res["points"]:
        w = pt["wall"]
        star = lambda x, m: f(x, 0) + ("*" if m and x is not None else "")
        marked |= bool(w["A_run_control_only"] or w["B_run_control_only"])
        body.append([f"{pt['sweep']}/{pt['key']}", pt["predecessor"].split("/")[-1] or "gas",
                     f"{pt['stop_rule']['A'] or '-'}/{pt['stop_rule']['B'] or '-'}",
                     f"{f(pt['strain']['A'])} -> {f(pt['strain']['B'])}",
                     f"{f(pt['time_to_steady']['A'])} -> {f(pt['time_to_steady']['B'])}",
                     f"{star(w['A'], w['A_run_control_only'])} -> "
                     f"{star(w['B'], w['B_run_control_only'])}",
                     val(pt["mu_star"]), val(pt["nu"]), pt["verdict"]])
    widths = [max(len(str(r[c])) for r in [head] + body) for c in range(len(head))]
    lines = [f"A = {na}", f"B = {nb}", ""]
    for r in [head] + body:
        lines.append("  ".join(str(x).ljust(wd) for x, wd in zip(r, widths)).rstrip())
    lines.append("")
    labels = {"strain": "production strain", "time_to_steady": "transient strain",
              "wall": "wall seconds"}
    for q, t in res["totals"].items():
        frac = "" if t["saved_fraction"] is None else \
            f" = {abs(100 * t['saved_fraction']):.0f} % of A"
        verb = "saves" if t["saved"] >= 0 else "adds"
        lines.append(f"{labels[q]:18s} total A {t['A']:.1f}, B {t['B']:.1f}: B {verb} "
                     f"{abs(t['saved']):.1f}{frac} over {t['points']} point(s)")
    v = res["verdicts"]
    lines.append(f"mu* and nu within {res['sigmas']:g} combined sigma: {v['agree']} agree, "
                 f"{v['differ']} differ, {v['n/a']} n/a (no error)")
    if marked:
        lines.append("* resumed run: the run control's wall time (transient + production, "
                     "all attempts, without the closing)")
    for side in ("only_A", "only_B"):
        if res[side]:
            lines.append(f"only in {side[-1]}: " + ", ".join(res[side]))
    return "\n".join(lines)


def _cmd_compare(args) -> int:
    try:
        a = load_table(args.a, args.results)
        b = load_table(args.b, args.results)
    except CampaignError as err:
        print(f"cohesive sweep-compare: error: {err}", file=sys.stderr)
        return 2
    if args.replica is not None:
        # runs.json rows: one replica of each grid point, keyed by the grid point
        a, b = ([{**r, "key": r.get("group", r["key"])} for r in rows
                 if r.get("replica", 0) == args.replica] for rows in (a, b))
    res = compare_campaigns(a, b, args.sigmas)
    if args.json:
        write_json(args.json, res)
    print(format_comparison(res, (str(args.a), str(args.b))))
    return 0


# ---------------------------------------------------------------- CLI


def register_cli(subparsers) -> None:
    from .clitools import add_subcommand
    p = add_subcommand(
        subparsers, "sweep", help="run a campaign's grid: local in parallel, or a Slurm job array",
        jobs_help="cores in local mode: a point of np ranks takes np of them (default: all)",
        jobs_default=os.cpu_count() or 1)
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
    mode.add_argument("--park", action="store_true",
                      help="pack the unfinished points' last checkpoints (of their "
                      "transients) into checkpoint.tar.gz, to commit (the runner does it "
                      "as they come)")
    mode.add_argument("--cost", action="store_true",
                      help="core-hours per sweep of the done points (cost.json, cost.csv)")
    p.add_argument("--sweep", default=None,
                   help="only this sweep of the campaign (or several: NAME,NAME)")
    p.add_argument("--launcher", default="auto", choices=("auto", "none", "mpirun", "srun"),
                   help="MPI launcher of lmp (auto: mpirun when np > 1)")
    p.set_defaults(func=_cmd_sweep)

    p = add_subcommand(
        subparsers, "sweep-compare",
        help="two campaigns point by point: strains, wall time, agreement",
        jobs_help="accepted for uniformity: the comparison reads two tables")
    p.add_argument("a", help="reference campaign (e.g. fixed strain, random gas): a campaign "
                   "file, its results folder, or its table.json / table.csv")
    p.add_argument("b", help="the campaign compared (e.g. target error with continuation)")
    p.add_argument("--results", default=None,
                   help="results folder of campaign files given as A or B (default: the "
                   "file's 'results', else ./results)")
    p.add_argument("--sigmas", type=float, default=2.0,
                   help="agreement: |B - A| <= SIGMAS * combined error (default 2)")
    p.add_argument("--json", default=None, metavar="FILE", help="also write the comparison as JSON")
    p.add_argument("--replica", type=int, default=None, metavar="R",
                   help="compare replica R of each grid point (give runs.json files: one row "
                   "per run) instead of the grid points' rows")
    p.set_defaults(func=_cmd_compare)


def _start_text(p: Point) -> str:
    """--list: how a point started (recorded) or will start (its chain)."""
    start = recorded_start(p)
    if start is not None:
        return f"  [{start['note']}]"
    if not p.continuation:
        return ""
    return f"  [after {p.predecessor}]" if p.predecessor else "  [first of its chain]"


def _cmd_sweep(args) -> int:
    try:
        camp = load_campaign(args.campaign, args.results, args.inputs)
        if args.sweep is not None:
            names = sorted({p.sweep for p in camp.points})
            wanted = args.sweep.split(",")
            for name in wanted:
                if name not in names:
                    raise CampaignError(f"--sweep {name}: the campaign has " + ", ".join(names))
            camp.every_point = list(camp.points)
            camp.points = [p for p in camp.points if p.sweep in wanted]
        if args.jobs < 1:
            raise CampaignError(f"--jobs {args.jobs}: need at least 1")
        if args.list:
            for p in camp.points:
                print(f"{status(p):10s} {p.ident}{_start_text(p)}")
            return 0
        if args.slurm:
            script = write_slurm(camp)
            tasks = sum(1 for _ in open(script.parent / 'points.txt'))
            if script.name == "submit.sh":
                waves = len(list(script.parent.glob("points.*.txt")))
                print(f"wrote {script} ({tasks} tasks in {waves} waves of continued points); "
                      f"submit with: bash {script}")
            else:
                print(f"wrote {script} ({tasks} tasks); submit with: sbatch {script}")
            return 0
        if args.point:
            match = [p for p in camp.points if p.ident == args.point]
            if not match:
                raise CampaignError(f"--point {args.point}: not a point of campaign {camp.name}")
            row = run_point(camp, match[0], args.launcher)
            print(json.dumps(row, indent=1))
            return 0
        if args.park:
            unfinished = 0
            for p in camp.points:
                what, step = park_checkpoint(p.run_dir)
                unfinished += what != "finished" and what != "none"
                if what in ("parked", "current"):
                    size = (p.run_dir / PARKED_ARCHIVE).stat().st_size / 1e3
                    print(f"{what:12s} {p.ident} at step {step}: "
                          f"{p.run_dir / PARKED_ARCHIVE} ({size:.0f} kB)")
                elif what == "not portable":
                    print(f"{what:12s} {p.ident} at step {step} (stage "
                          f"{checkpoint_stage(p.run_dir)}: needs its dumps); "
                          + (f"{PARKED_ARCHIVE} keeps step {parked_step(p.run_dir)}"
                             if (p.run_dir / PARKED_ARCHIVE).is_file() else "nothing parked"))
            if not unfinished:
                print("no unfinished point with a checkpoint: nothing to park")
            return 0
        if args.cost:
            print(cost_markdown(cost_report(camp)))
            print(f"wrote {camp.root / 'cost.json'} and {camp.root / 'cost.csv'}")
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
