# SPDX-License-Identifier: GPL-2.0-or-later
"""One pass over a run's dumps for every family of analyses (issue 15).

:class:`RunReader` opens a run directory once: its summary, the atom dump
as one MDAnalysis ``Universe`` (MDAnalysis indexes the frames once), and the
contact dump as a stream read once, in step with the atom frames.  It checks
the run as it reads (:mod:`cohesive.runcheck`: the first frame of each dump
when it opens them, each atom frame's header and each contact frame as the
pass reaches them, and at the end of a full pass that no contact frame is
left over), so that no separate pass is needed to validate the dumps.  Each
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

import warnings
from pathlib import Path

from . import io, runcheck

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
    again).  ``summary_keys``: numbers summary.json must hold (the contact
    network needs eta and h0)."""

    def __init__(self, run_dir: str | Path, require_summary: bool = True,
                 summary_keys: tuple[str, ...] = ()):
        self.run_dir = Path(run_dir)
        self.summary: dict = runcheck.read_summary(self.run_dir, require_summary,
                                                   summary_keys) or {}
        self.atoms_path, self.contacts_path = runcheck.dump_paths(self.run_dir, self.summary)
        head = runcheck.scan_dump(self.atoms_path, "atom", runcheck.ATOM_REQUIRED,
                                  header_only=True)
        self.n_atoms = head["counts"][0]
        if self.n_atoms == 0:
            raise ValueError(f"{self.atoms_path}: frames without atoms")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.universe = io.open_atoms(self.atoms_path)
        except (ValueError, IndexError, EOFError, OSError) as err:
            raise ValueError(f"{self.atoms_path}: not readable as a LAMMPS dump ({err})") from None
        self.trajectory = self.universe.trajectory
        # the first frame as MDAnalysis read it when it opened the dump (the
        # rows again only for columns that MDAnalysis does not keep)
        if {"omegax", "omegay"} & set(head["columns"]):
            first = runcheck.scan_dump(self.atoms_path, "atom", runcheck.ATOM_REQUIRED,
                                       max_frames=1)["first"]
        else:
            ts = self.trajectory[0]
            first = {"id": self.universe.atoms.ids, "x": ts.data["x"], "y": ts.data["y"],
                     "z": ts.positions[:, 2].astype(float)}
            if "vz" in head["columns"] and ts.has_velocities:
                first["vz"] = ts.velocities[:, 2].astype(float)
        self.atom_ids = runcheck.check_first_atom_frame(self.atoms_path, first, self.n_atoms)
        self._header = open(self.atoms_path)
        self.steps = [self._header_step(k) for k in range(len(self.trajectory))]
        self._step_set = set(self.steps)
        self._size = self.atoms_path.stat().st_size
        self._frame_key = None
        self._frame = None
        self._contact_iter = None
        self._contact = None
        self._contact_steps: list[int] = []
        self._contacts_checked = False

    def _header_step(self, k: int) -> int:
        """The step in the header of atom frame k (and a check of that header:
        frame boundaries are where MDAnalysis put them only if every frame has
        the first frame's number of atoms)."""
        self._header.seek(self.trajectory._offsets[k])
        lines = [self._header.readline() for _ in range(4)]
        try:
            ok = lines[0].startswith("ITEM: TIMESTEP") and int(lines[3]) == self.n_atoms
            step = int(lines[1])
        except ValueError:
            ok = False
        if not ok:
            raise ValueError(f"{self.atoms_path}: frame {k} does not start where a frame of "
                             f"{self.n_atoms} atoms ends: the number of atoms changes between "
                             "frames, or the dump is damaged")
        return step

    def _check_nothing_after_last_frame(self) -> None:
        """MDAnalysis indexes whole frames of the first frame's size and drops
        what is left (a last frame with fewer atoms, or an incomplete one):
        once it has read the last frame, its file must be at the end."""
        if self.trajectory._file.tell() != self._size:
            raise ValueError(f"{self.atoms_path}: lines after the last whole frame of "
                             f"{self.n_atoms} atoms: the number of atoms changes between "
                             "frames, or the last frame is incomplete")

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
            if ts.frame == len(self.trajectory) - 1:
                self._check_nothing_after_last_frame()
            self._frame = io.frame_from_ts(self.universe, ts, self.box(ts))
            self._frame_key = ts.frame
        return self._frame

    def contacts(self, ts) -> io.Contacts:
        """The contact frame of the step of ``ts``.  The contact dump is read
        forward once: frames before that step (a strided pass) are passed
        over; each frame read is checked (runcheck); a ValueError names both
        files if the frames of the two dumps differ."""
        step = int(ts.data.get("step", ts.frame))
        if self._contact is not None and self._contact.step == step:
            return self._contact
        if self._contact is not None and step < self._contact.step:
            self._contact_iter = None           # a new pass: read the dump again
        if self._contact_iter is None:
            self._open_contacts()
        for c in self._contact_iter:
            self._check_contact_frame(c)
            if c.step == step:
                self._contact = c
                return c
            if c.step > step:
                break
        raise runcheck.frames_mismatch(self.contacts_path, self.atoms_path,
                                       self._contact_steps, self.steps)

    def _open_contacts(self) -> None:
        if not self._contacts_checked:
            head = runcheck.scan_dump(self.contacts_path, "contact", runcheck.CONTACT_REQUIRED,
                                      header_only=True)
            runcheck.check_contact_columns(self.contacts_path, head["columns"])
            self._contacts_checked = True
        self._contact_iter = io.iter_contacts(self.contacts_path)
        self._contact_steps = []

    def _check_contact_frame(self, c: io.Contacts) -> None:
        self._contact_steps.append(c.step)
        if c.step not in self._step_set:
            raise runcheck.frames_mismatch(self.contacts_path, self.atoms_path,
                                           self._contact_steps, self.steps)
        runcheck.check_contact_ids(self.contacts_path, self.atoms_path, c.step, c.id1, c.id2,
                                   self.atom_ids)

    def finish_pass(self) -> None:
        """After a pass over every atom frame that read the contacts: no
        contact frame may be left (a contact dump longer than the atom dump)."""
        if self._contact_iter is None:
            return
        for c in self._contact_iter:
            self._contact_steps.append(c.step)
            raise runcheck.frames_mismatch(self.contacts_path, self.atoms_path,
                                           self._contact_steps, self.steps)

    def last(self) -> tuple[io.Frame | None, io.Contacts | None]:
        """The last frame a pass read and its contacts (the picture of
        ``cohesive analyze``, without reading the dumps again)."""
        return self._frame, self._contact

    def close(self) -> None:
        self._header.close()


def _full_pass(start, stop, step, frames) -> bool:
    return frames is None and not start and stop is None and step in (None, 1)


class RunAnalysis(AnalysisBase):
    """A family of analyses over a :class:`RunReader`'s frames (MDAnalysis
    ``AnalysisBase``: ``run(start, stop, step)``, ``.results``)."""

    def __init__(self, reader: RunReader, verbose: bool = False):
        super().__init__(reader.trajectory, verbose=verbose)
        self.reader = reader

    def run(self, start=None, stop=None, step=None, frames=None, verbose=None, **kwargs):
        super().run(start=start, stop=stop, step=step, frames=frames, verbose=verbose, **kwargs)
        if _full_pass(start, stop, step, frames):
            self.reader.finish_pass()
        return self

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

    def run(self, start=None, stop=None, step=None, frames=None, verbose=None, **kwargs):
        super().run(start=start, stop=stop, step=step, frames=frames, verbose=verbose, **kwargs)
        if _full_pass(start, stop, step, frames):
            self.reader.finish_pass()
        return self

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
