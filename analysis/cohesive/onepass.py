# SPDX-License-Identifier: GPL-2.0-or-later
"""One pass over a run's dumps for every family of analyses (issue 15).

:class:`RunReader` opens a run directory once: its summary, the atom dump
as one MDAnalysis ``Universe`` (MDAnalysis indexes the frames once), and the
contact dump as a stream read once, in step with the atom frames.  Each
family of analyses is an MDAnalysis ``AnalysisBase`` (``_prepare``,
``_single_frame``, ``_conclude``, ``.results``) built on a reader
(:class:`RunAnalysis`): alone, ``Rheology(reader).run(start, stop, step)``;
together, :class:`OnePass` runs several families over the same frames, each
frame read and parsed once for all of them.

Frames are :class:`cohesive.io.Frame` (float64 positions from the dump's
own columns, the box with its tilt and origin from the frame's header), not
MDAnalysis's float32 positions shifted to the origin.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

from . import io

try:                                 # the [analysis] extras
    from MDAnalysis.analysis.base import AnalysisBase
except ImportError as err:
    # the package imports without MDAnalysis (cohesive summary, fit); using a
    # family then raises the ImportError the CLI turns into its install line
    _MDA_ERROR = err

    class AnalysisBase:              # type: ignore[no-redef]
        def __init__(self, *args, **kwargs):
            raise _MDA_ERROR


class RunReader:
    """A run directory of the decks, opened once.

    ``frame(ts)`` gives the :class:`~cohesive.io.Frame` of a timestep of
    ``trajectory`` (built once per frame, whoever asks); ``contacts(ts)`` the
    contact frame of the same step, from a stream that moves forward (each
    contact frame is parsed once, those between two atom frames of a strided
    pass once and dropped; a second pass over the reader starts the stream
    again)."""

    def __init__(self, run_dir: str | Path, require_summary: bool = True):
        self.run_dir = Path(run_dir)
        spath = self.run_dir / "summary.json"
        if not self.run_dir.is_dir():
            raise ValueError(f"{self.run_dir}: not a directory")
        self.summary: dict = {}
        if spath.is_file():
            try:
                self.summary = json.loads(spath.read_text())
            except json.JSONDecodeError as err:
                raise ValueError(f"{spath}: not valid JSON ({err})") from None
        elif require_summary:
            raise ValueError(f"{spath}: no summary (did the run finish?)")
        self.atoms_path = self.run_dir / self.summary.get("dump_atoms", "dump.atoms.lammpstrj")
        self.contacts_path = self.run_dir / self.summary.get("dump_contacts", "dump.contacts")
        if not self.atoms_path.is_file() or self.atoms_path.stat().st_size == 0:
            raise ValueError(f"{self.atoms_path}: atom dump missing or empty")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.universe = io.open_atoms(self.atoms_path)
        self.trajectory = self.universe.trajectory
        self._header = open(self.atoms_path)
        self._frame_key = None
        self._frame = None
        self._contact_iter = None
        self._contact = None

    @property
    def has_contacts(self) -> bool:
        return self.contacts_path.is_file() and self.contacts_path.stat().st_size > 0

    def box(self, ts) -> io.Box:
        """The box of a timestep, from its frame header (MDAnalysis keeps the
        lengths and angles, not the origin)."""
        self._header.seek(self.trajectory._offsets[ts.frame])
        for _ in range(4):                      # TIMESTEP, step, NUMBER OF ATOMS, count
            self._header.readline()
        return io.read_box(self._header.readline(), self._header)

    def frame(self, ts) -> io.Frame:
        """The :class:`~cohesive.io.Frame` of ``ts`` (built once)."""
        if self._frame_key != ts.frame:
            self._frame = io.frame_from_ts(self.universe, ts, self.box(ts))
            self._frame_key = ts.frame
        return self._frame

    def contacts(self, ts) -> io.Contacts:
        """The contact frame of the step of ``ts``.  The contact dump is read
        forward once: frames before that step (a strided pass) are passed
        over; a ValueError names both files if the step is missing."""
        step = int(ts.data.get("step", ts.frame))
        if self._contact is not None and self._contact.step == step:
            return self._contact
        if self._contact is not None and step < self._contact.step:
            self._contact_iter = None           # a new pass: read the dump again
        if self._contact_iter is None:
            if not self.has_contacts:
                raise ValueError(f"{self.contacts_path}: contact dump missing or empty")
            self._contact_iter = io.iter_contacts(self.contacts_path)
        for c in self._contact_iter:
            if c.step == step:
                self._contact = c
                return c
            if c.step > step:
                break
        raise ValueError(f"{self.contacts_path}: no contact frame of step {step} (atom frame "
                         f"{ts.frame} of {self.atoms_path})")

    def last(self) -> tuple[io.Frame | None, io.Contacts | None]:
        """The last frame a pass read and its contacts (the picture of
        ``cohesive analyze``, without reading the dumps again)."""
        return self._frame, self._contact

    def close(self) -> None:
        self._header.close()


class RunAnalysis(AnalysisBase):
    """A family of analyses over a :class:`RunReader`'s frames (MDAnalysis
    ``AnalysisBase``: ``run(start, stop, step)``, ``.results``)."""

    def __init__(self, reader: RunReader, verbose: bool = False):
        super().__init__(reader.trajectory, verbose=verbose)
        self.reader = reader

    @property
    def frame(self) -> io.Frame:
        return self.reader.frame(self._ts)

    @property
    def contacts(self) -> io.Contacts:
        return self.reader.contacts(self._ts)


class OnePass(AnalysisBase):
    """Several :class:`RunAnalysis` of one reader over the same frames: each
    frame is read once and handed to every family in turn.  ``run(start,
    stop, step, verbose)`` as any ``AnalysisBase``; the families' own
    ``.results`` hold their numbers."""

    def __init__(self, reader: RunReader, analyses, verbose: bool = False):
        super().__init__(reader.trajectory, verbose=verbose)
        self.reader = reader
        self.analyses = list(analyses)

    def _prepare(self):
        for a in self.analyses:
            a.n_frames, a.frames, a.times = self.n_frames, self.frames, self.times
            a._prepare()

    def _single_frame(self):
        for a in self.analyses:
            a._frame_index, a._ts = self._frame_index, self._ts
            a._single_frame()

    def _conclude(self):
        for a in self.analyses:
            a._conclude()
