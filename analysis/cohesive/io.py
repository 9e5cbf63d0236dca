# SPDX-License-Identifier: GPL-2.0-or-later
"""Reading the run directories the decks write.

* per-atom dumps (``dump.atoms.lammpstrj``: ``id type x y z radius mass vx vy vz
  omegaz ix iy``) through MDAnalysis's ``LAMMPSDUMP`` reader.  MDAnalysis keeps
  positions in float32 and shifts them to the box origin; the frames returned
  here take x, y from the additional (float64) columns instead, and masses
  from radius and the areal density (:func:`grain_masses`), never MDAnalysis's
  guess;
* contact dumps (``dump.contacts``, compute contact/local) with numpy;
* the box of each frame with its tilt (Lees-Edwards: ``xy`` = offset of the
  top image), read from the dump header.

A :class:`Frame` is plain numpy, so every analysis works on it without
MDAnalysis; :func:`iter_frames` is the one place that touches the reader.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

ATOM_COLUMNS = ("radius", "mass", "omegaz", "x", "y", "vx", "vy")
CONTACT_COLUMNS = ("id1", "id2", "bx", "by", "Ne", "Nv", "Na", "T", "delta",
                   "sliding", "birth")


@dataclass
class Box:
    """2D periodic (possibly sheared) box: x in [xlo, xlo+lx), tilt xy."""
    xlo: float
    ylo: float
    lx: float
    ly: float
    xy: float = 0.0
    periodic_y: bool = True

    @property
    def area(self) -> float:
        return self.lx * self.ly

    def minimum_image(self, dx: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Minimum-image separation in the sheared box (Lees-Edwards images:
        crossing y shifts x by the tilt)."""
        dx = np.array(dx, dtype=float, copy=True)
        dy = np.array(dy, dtype=float, copy=True)
        if self.periodic_y:
            k = np.rint(dy / self.ly)
            dy -= k * self.ly
            dx -= k * self.xy
        dx -= np.rint(dx / self.lx) * self.lx
        return dx, dy

    def fold_y(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the positions with y folded into [ylo, ylo + ly) and x
        shifted by the tilt for every period crossed (Lees-Edwards)."""
        x = np.array(x, dtype=float, copy=True)
        y = np.array(y, dtype=float, copy=True)
        if self.periodic_y:
            k = np.floor((y - self.ylo) / self.ly)
            y -= k * self.ly
            x -= k * self.xy
        return x, y

    def wrap(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions folded into the primary cell (x follows the tilt)."""
        x, y = self.fold_y(x, y)
        s = (y - self.ylo) / self.ly if self.periodic_y else 0.0
        x -= np.floor((x - self.xlo - s * self.xy) / self.lx) * self.lx
        return x, y


@dataclass
class Frame:
    """One dump frame, float64, atoms sorted by id."""
    step: int
    time: float
    box: Box
    ids: np.ndarray
    types: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray

    def select(self, mask: np.ndarray) -> "Frame":
        return Frame(self.step, self.time, self.box, *(a[mask] for a in (
            self.ids, self.types, self.x, self.y, self.vx, self.vy, self.omega,
            self.radius, self.mass)))


def grain_masses(radius: np.ndarray, density: float) -> np.ndarray:
    """Disk masses m = rho pi r^2 (the decks: ``set density/disc``)."""
    return density * np.pi * np.asarray(radius) ** 2


def read_box(header: str, fh) -> Box:
    """The box of a dump frame: ``header`` is the ``ITEM: BOX BOUNDS`` line,
    the three bound lines are read from ``fh``.  A tilted box's bounding box
    is turned back into the box (LAMMPS Howto_triclinic)."""
    words = header.split()[3:]
    tilted = "xy" in words
    bounds = [fh.readline().split() for _ in range(3)]
    flags = [w for w in words if w not in ("xy", "xz", "yz")]
    xlo, xhi = float(bounds[0][0]), float(bounds[0][1])
    ylo, yhi = float(bounds[1][0]), float(bounds[1][1])
    xy = float(bounds[0][2]) if tilted else 0.0
    if tilted:
        xlo -= min(0.0, xy)
        xhi -= max(0.0, xy)
    return Box(xlo, ylo, xhi - xlo, yhi - ylo, xy, len(flags) > 1 and flags[1] == "pp")


def read_boxes(path: str | Path) -> list[tuple[int, Box]]:
    """(step, box) of every frame of a LAMMPS text dump, tilt included."""
    boxes = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("ITEM: TIMESTEP"):
                step = int(fh.readline())
            elif line.startswith("ITEM: BOX BOUNDS"):
                boxes.append((step, read_box(line, fh)))
    return boxes


def open_atoms(path: str | Path):
    """MDAnalysis Universe of a per-atom dump, with the extra columns."""
    import MDAnalysis as mda
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # dt = 1: times are steps (the decks' dumps carry no time)
        return mda.Universe(str(path), format="LAMMPSDUMP", topology_format="LAMMPSDUMP",
                            additional_columns=list(ATOM_COLUMNS), dt=1.0)


def frame_from_ts(universe, ts, box: Box, density: float | None = None) -> Frame:
    """Build a float64 :class:`Frame` from an MDAnalysis timestep."""
    data = ts.data
    radius = np.asarray(data["radius"], dtype=float)
    mass = grain_masses(radius, density) if density else np.asarray(data["mass"], float)
    ids = np.asarray(universe.atoms.ids)
    types = np.asarray(universe.atoms.types).astype(int)
    order = np.argsort(ids)
    return Frame(int(data.get("step", ts.frame)), float(data.get("time", ts.time)), box,
                 ids[order], types[order], np.asarray(data["x"], float)[order],
                 np.asarray(data["y"], float)[order], np.asarray(data["vx"], float)[order],
                 np.asarray(data["vy"], float)[order],
                 np.asarray(data["omegaz"], float)[order], radius[order], mass[order])


def iter_frames(path: str | Path, density: float | None = None, start: int = 0,
                stop: int | None = None, step: int = 1,
                progress: bool = False) -> Iterator[Frame]:
    """Frames of a per-atom dump as :class:`Frame` (float64, sorted by id).

    ``density``: areal density for the masses (default: the dump's mass column,
    which the decks write from the same density)."""
    universe = open_atoms(path)
    boxes = read_boxes(path)
    traj = universe.trajectory[start:stop:step]
    if progress:
        from tqdm.auto import tqdm
        traj = tqdm(traj, desc=Path(path).name, unit="frame")
    for ts in traj:
        _, box = boxes[ts.frame]
        yield frame_from_ts(universe, ts, box, density)


def count_frames(path: str | Path) -> int:
    return len(read_boxes(path))


@dataclass
class Contacts:
    """Contacts of one frame (compute contact/local): branch vector b = r_j - r_i,
    forces N = Ne + Nv + Na (on j by i, along b), T, tangential spring delta,
    sliding flag, birth step."""
    step: int
    box: Box
    id1: np.ndarray
    id2: np.ndarray
    bx: np.ndarray
    by: np.ndarray
    Ne: np.ndarray
    Nv: np.ndarray
    Na: np.ndarray
    T: np.ndarray
    delta: np.ndarray
    sliding: np.ndarray
    birth: np.ndarray

    @property
    def N(self) -> np.ndarray:
        return self.Ne + self.Nv + self.Na

    def __len__(self) -> int:
        return len(self.id1)


def iter_contacts(path: str | Path, progress: bool = False) -> Iterator[Contacts]:
    """Frames of a contact (local) dump."""
    size = Path(path).stat().st_size
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=size, unit="B", unit_scale=True, desc=Path(path).name)
    with open(path) as fh:
        while True:
            line = fh.readline()
            if not line:
                break
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            try:
                step = int(fh.readline())
                fh.readline()                       # ITEM: NUMBER OF ENTRIES
                count = int(fh.readline())
                box = read_box(fh.readline(), fh)   # ITEM: BOX BOUNDS ...
            except (ValueError, IndexError):
                raise ValueError(f"{path}: malformed frame header") from None
            names = fh.readline().split()[2:]   # ITEM: ENTRIES ...
            rows = list(itertools.islice(fh, count))
            if len(rows) < count or (count and not rows[-1].endswith("\n")):
                raise ValueError(f"{path}: truncated at step {step} ({len(rows)} of {count} rows)")
            try:
                table = (np.loadtxt(rows, ndmin=2) if count else
                         np.zeros((0, len(CONTACT_COLUMNS))))
            except ValueError as err:
                raise ValueError(f"{path}: unreadable rows at step {step} ({err})") from None
            if table.shape[1] != len(names):
                raise ValueError(f"{path}: step {step} has {table.shape[1]} values per row "
                                 f"for {len(names)} columns")
            cols = {name: table[:, k] for k, name in enumerate(names)}
            if bar is not None:
                bar.update(fh.tell() - bar.n) if hasattr(fh, "tell") else None
            yield Contacts(step, box, cols["id1"].astype(np.int64), cols["id2"].astype(np.int64),
                           cols["bx"], cols["by"], cols["Ne"], cols["Nv"], cols["Na"],
                           cols["T"], cols["delta"], cols["sliding"].astype(bool),
                           cols["birth"].astype(np.int64))
    if bar is not None:
        bar.close()


def read_run(run_dir: str | Path) -> dict:
    """The summary.json of a run directory (parameters and results).

    An error the run could not estimate (``null`` in the JSON, the reason in
    ``KEY_reason``, e.g. a production of one block) is nan here, so that
    numeric code carries it as missing."""
    with open(Path(run_dir) / "summary.json") as fh:
        data = json.load(fh)
    return {k: (float("nan") if v is None and k.endswith("_err") else v) for k, v in data.items()}


def json_safe(obj):
    """``obj`` with numpy scalars and arrays as Python numbers and lists and
    NaN / inf as None (JSON has no NaN: ``json.dumps`` would write the
    invalid token ``NaN``)."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        return json_safe(obj.item())
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json(path: str | Path, obj, indent: int = 1) -> Path:
    """The one JSON writer of the package: ``obj`` through :func:`json_safe`,
    strict JSON (``allow_nan=False``), a trailing newline."""
    path = Path(path)
    path.write_text(json.dumps(json_safe(obj), indent=indent, allow_nan=False) + "\n")
    return path


def read_blocks(path: str | Path) -> dict:
    """The blocks file of fix flow/control (keyword ``blocks``; the decks
    write ``blocks.dat``), a line per block: ``stage`` and ``event`` (lists of
    strings), ``block`` (its number in its stage), ``progress`` (at its end,
    in the unit ``progress_label``: strain, time) and ``values``, each value's
    block means by name (float arrays, nan where it was not defined)."""
    names: list[str] | None = None
    rows: list[list[str]] = []
    with open(path) as fh:
        for line in fh:
            words = line.split()
            if not words:
                continue
            if words[0] == "#":
                if len(words) > 2 and words[1:3] == ["stage", "block"]:
                    names = words[1:]
                continue
            rows.append(words)
    if names is None:
        raise ValueError(f"{path}: no column line (# stage block ...): not a blocks file")
    if any(len(r) != len(names) for r in rows):
        raise ValueError(f"{path}: a line has not the {len(names)} columns {' '.join(names)}")
    return {"stage": [r[0] for r in rows], "block": [int(r[1]) for r in rows],
            "event": [r[-1] for r in rows], "progress_label": names[2],
            "progress": np.array([float(r[2]) for r in rows]),
            "values": {name: np.array([float(r[k]) for r in rows])
                       for k, name in enumerate(names[3:-1], start=3)}}


def read_thermo(path: str | Path) -> list[dict[str, np.ndarray]]:
    """Thermo tables of a LAMMPS log: one dict of numpy columns per run.

    A table starts at the header line (first word ``Step``) and ends at the
    ``Loop time`` line; lines that are not all numbers (warnings, prints
    between thermo lines) are skipped.  (The wheel's
    ``lammps.formats.LogFile`` stops with a ValueError on the decks' logs: a
    line of ``=`` that fix flow/control prints inside a thermo table has no
    letter, so it takes it for data.)"""
    tables: list[dict[str, np.ndarray]] = []
    header: list[str] | None = None
    rows: list[list[float]] = []
    with open(path) as fh:
        for line in fh:
            words = line.split()
            if words and words[0] == "Step":
                header, rows = words, []
                continue
            if header is None:
                continue
            if line.startswith("Loop time"):
                if rows:
                    data = np.array(rows)
                    tables.append({name: data[:, k] for k, name in enumerate(header)})
                header = None
                continue
            if len(words) == len(header):
                try:
                    rows.append([float(w) for w in words])
                except ValueError:
                    pass
    return tables


def iter_frame_pairs(atoms: str | Path, contacts: str | Path, progress: bool = False,
                     desc: str | None = None,
                     total: int | None = None) -> Iterator[tuple[Frame, "Contacts"]]:
    """(atom frame, contact frame) pairs of the two dumps of a run, checked to
    be of the same step (ValueError naming both files otherwise); MDAnalysis's
    "no dt" warning is silenced (times come from the steps)."""
    import warnings
    pairs = zip(iter_frames(atoms), iter_contacts(contacts))
    if progress:
        from tqdm.auto import tqdm
        pairs = tqdm(pairs, total=total, desc=desc or Path(atoms).parent.name, unit="frame")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Reader has no dt")
        for frame, contact in pairs:
            if frame.step != contact.step:
                raise ValueError(f"{contacts}: step {contact.step} paired with atom frame "
                                 f"of step {frame.step} in {atoms}")
            yield frame, contact
