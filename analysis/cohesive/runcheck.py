# SPDX-License-Identifier: GPL-2.0-or-later
"""Checks of a run directory of the decks: its summary.json and its atom and
contact dumps (missing, empty or truncated dumps, missing columns, a 3D
dump, atom counts that change, contact frames that do not match the atom
frames, contact ids that are not atoms).  Every failure is a ValueError
naming the file and the problem, one line for the CLI.

Two ways to use them: :func:`check_run` scans a whole run directory (a
separate read of both dumps); :class:`cohesive.onepass.RunReader` makes the
same checks while the analysis reads the dumps, with the pieces below (the
first frame of each dump when it opens them, every contact frame as it is
read), so that ``cohesive analyze`` reads each dump once.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from . import io as cio

ATOM_REQUIRED = ("id", "type") + cio.ATOM_COLUMNS
CONTACT_REQUIRED = cio.CONTACT_COLUMNS


@dataclass
class RunFiles:
    """What :func:`check_run` found in a run directory."""
    run_dir: Path
    atoms: Path
    contacts: Path
    summary: dict | None
    steps: list[int]
    n_atoms: int
    atom_ids: np.ndarray = field(repr=False)
    contact_counts: list[int] = field(default_factory=list)



SUMMARY_KEYS = ("eta", "h0")


def read_summary(run_dir: str | Path, require_summary: bool = True,
                 keys: Sequence[str] = SUMMARY_KEYS) -> dict | None:
    """summary.json of a run directory (None if absent and not required);
    with ``require_summary`` it must exist and hold the numeric ``keys``
    (default eta and h0)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"{run_dir}: not a directory")
    summary = None
    spath = run_dir / "summary.json"
    if spath.is_file():
        try:
            summary = json.loads(spath.read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"{spath}: not valid JSON ({err})") from None
    if require_summary:
        if summary is None:
            raise ValueError(f"{spath}: no summary (did the run finish?)")
        missing = [k for k in keys if not isinstance(summary.get(k), (int, float))]
        if missing:
            raise ValueError(f"{spath}: missing numeric keys {', '.join(missing)}")
    return summary


def dump_paths(run_dir: str | Path, summary: dict | None) -> tuple[Path, Path]:
    """The atom and contact dumps of a run directory (names from summary.json)."""
    names = summary or {}
    run_dir = Path(run_dir)
    return (run_dir / names.get("dump_atoms", "dump.atoms.lammpstrj"),
            run_dir / names.get("dump_contacts", "dump.contacts"))


def scan_dump(path: Path, kind: str, required: Sequence[str],
              id_columns: Sequence[str] = (), max_frames: int | None = None,
              header_only: bool = False) -> dict:
    """Frames of a LAMMPS text dump (the first ``max_frames``, default all):
    steps, counts, columns, first-frame data and the ``id_columns`` of every
    frame; with ``header_only`` the first frame's header alone (no data).
    Raises ValueError naming the file."""
    if not path.is_file():
        raise ValueError(f"{path}: {kind} dump not found")
    if path.stat().st_size == 0:
        raise ValueError(f"{path}: {kind} dump is empty")
    steps, counts, ids, first = [], [], [], None
    columns = None
    with open(path) as fh:
        line = fh.readline()
        while line:
            if not line.startswith("ITEM: TIMESTEP"):
                line = fh.readline()
                continue
            try:
                step = int(fh.readline())
                fh.readline()                        # ITEM: NUMBER OF ...
                count = int(fh.readline())
            except ValueError:
                raise ValueError(f"{path}: malformed frame header after "
                                 f"{len(steps)} frames") from None
            head = fh.readline()
            if head.startswith("ITEM: BOX BOUNDS"):
                for _ in range(3):
                    fh.readline()
                head = fh.readline()
            if not (head.startswith("ITEM: ATOMS") or head.startswith("ITEM: ENTRIES")):
                raise ValueError(f"{path}: frame of step {step} has no ATOMS/ENTRIES line")
            cols = head.split()[2:]
            if columns is None:
                columns = cols
                missing = [c for c in required if c not in cols]
                if missing:
                    raise ValueError(f"{path}: {kind} dump lacks columns "
                                     f"{', '.join(missing)} (has: {' '.join(cols)})")
            elif cols != columns:
                raise ValueError(f"{path}: columns change at step {step}")
            if header_only:
                return {"steps": [step], "counts": [count], "columns": columns, "first": None,
                        "ids": []}
            rows = list(itertools.islice(fh, count))
            if len(rows) < count:
                raise ValueError(f"{path}: truncated at step {step} "
                                 f"({len(rows)} of {count} rows)")
            want = [columns.index(c) for c in id_columns]
            if first is None or want:
                try:
                    table = (np.loadtxt(rows, ndmin=2) if count
                             else np.zeros((0, len(columns))))
                except ValueError as err:
                    raise ValueError(f"{path}: unreadable rows at step {step} ({err})") from None
                if table.shape[1] != len(columns):
                    raise ValueError(f"{path}: step {step} has {table.shape[1]} values "
                                     f"per row for {len(columns)} columns")
                if first is None:
                    first = {c: table[:, k] for k, c in enumerate(columns)}
                if want:
                    ids.append(table[:, want].astype(np.int64))
            steps.append(step)
            counts.append(count)
            if max_frames is not None and len(steps) >= max_frames:
                break
            line = fh.readline()
    if not steps:
        raise ValueError(f"{path}: no frames (no 'ITEM: TIMESTEP'): not a LAMMPS text dump")
    return {"steps": steps, "counts": counts, "columns": columns, "first": first, "ids": ids}



def check_first_atom_frame(apath: Path, first: dict, count: int) -> np.ndarray:
    """The checks of an atom dump's first frame (columns ``first``): atoms
    present, 2D, no duplicate ids; returns the sorted atom ids."""
    if count == 0:
        raise ValueError(f"{apath}: frames without atoms")
    scale = max(float(np.ptp(first["x"])), float(np.ptp(first["y"])), 1.0)
    # a 2D run has z = const and vz = omegax = omegay = 0 (fix enforce2d)
    three_d = [c for c in ("z",) if c in first and np.ptp(first[c]) > 1e-9 * scale]
    three_d += [c for c in ("vz", "omegax", "omegay") if c in first
                and np.max(np.abs(first[c]), initial=0.0) > 0]
    if three_d:
        c = three_d[0]
        raise ValueError(f"{apath}: a 3D dump ({c} is not {'constant' if c == 'z' else 'zero'}"
                         f": {first[c].min():g} to {first[c].max():g}); "
                         "the analysis is for 2D disks (dimension 2)")
    atom_ids = np.sort(first["id"].astype(np.int64))
    if len(np.unique(atom_ids)) != len(atom_ids):
        raise ValueError(f"{apath}: duplicate atom ids")
    return atom_ids


def check_contact_columns(cpath: Path, columns: Sequence[str]) -> None:
    if "bz" in columns:
        raise ValueError(f"{cpath}: a 3D contact dump (column bz); the analysis is for 2D disks")


def check_contact_ids(cpath: Path, apath: Path, step: int, id1: np.ndarray, id2: np.ndarray,
                      atom_ids: np.ndarray) -> None:
    """The contacts of a frame join two different atoms of the atom dump."""
    if len(id1) == 0:
        return
    flat = np.concatenate([id1, id2]).astype(np.int64)
    k = np.minimum(np.searchsorted(atom_ids, flat), len(atom_ids) - 1)
    unknown = np.unique(flat[atom_ids[k] != flat])
    if unknown.size:
        raise ValueError(f"{cpath}: contact ids of step {step} are not atoms of "
                         f"{apath.name}: {', '.join(map(str, unknown[:5]))}"
                         + (" ..." if unknown.size > 5 else ""))
    if np.any(id1 == id2):
        raise ValueError(f"{cpath}: a contact of a grain with itself at step {step}")


def frames_mismatch(cpath: Path, apath: Path, contact_steps, atom_steps) -> ValueError:
    """The error for contact frames that are not those of the atom dump."""
    only_a = sorted(set(atom_steps) - set(contact_steps))[:3]
    only_c = sorted(set(contact_steps) - set(atom_steps))[:3]
    return ValueError(f"{cpath}: its {len(contact_steps)} frames do not match the "
                      f"{len(atom_steps)} frames of {apath.name} (steps only in the "
                      f"atom dump: {only_a}, only in the contact dump: {only_c})")


def check_run(run_dir: str | Path, require_summary: bool = True) -> RunFiles:
    """Check a whole run directory before analysing it (reads both dumps);
    raise ValueError naming the file and the problem: missing, empty or
    truncated dumps, missing columns, a 3D dump, atom count changing between
    frames, contact and atom dumps with different steps, contact ids absent
    from the atom dump, and (with ``require_summary``) a summary.json
    without eta and h0."""
    run_dir = Path(run_dir)
    summary = read_summary(run_dir, require_summary)
    apath, cpath = dump_paths(run_dir, summary)
    atoms = scan_dump(apath, "atom", ATOM_REQUIRED)
    if len(set(atoms["counts"])) != 1:
        raise ValueError(f"{apath}: the number of atoms changes between frames "
                         f"({min(atoms['counts'])} to {max(atoms['counts'])})")
    atom_ids = check_first_atom_frame(apath, atoms["first"], atoms["counts"][0])
    cont = scan_dump(cpath, "contact", CONTACT_REQUIRED, id_columns=("id1", "id2"))
    check_contact_columns(cpath, cont["columns"])
    if cont["steps"] != atoms["steps"]:
        raise frames_mismatch(cpath, apath, cont["steps"], atoms["steps"])
    for step, pair in zip(cont["steps"], cont["ids"]):
        check_contact_ids(cpath, apath, step, pair[:, 0], pair[:, 1], atom_ids)
    return RunFiles(run_dir, apath, cpath, summary, atoms["steps"], atoms["counts"][0],
                    atom_ids, cont["counts"])
