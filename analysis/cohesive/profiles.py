# SPDX-License-Identifier: GPL-2.0-or-later
"""Profiles across y by coarse-graining in layers (Latzel et al. 2000; the
method of the paper's section 5.1 and Figs. 4, 8, 9).

Layers are horizontal slabs [y_k, y_k + dy) of the cell length L.  Per layer
and frame:

* solid fraction nu: the exact area of every disk inside the slab (circular
  segments), divided by L dy;
* velocity v_x: the mean of the grain velocities weighted by mass times the
  fraction of the disk inside the slab; shear rate dv_x/dy by centred
  differences;
* contact stress, eq. (5.1) restricted to the layer: every contact adds
  F (x) b times the fraction of its branch segment b (from grain i to grain j)
  that lies in the slab, over L dy (symmetrised); with periodic y (Lees-Edwards)
  the parts of a segment beyond the cell fold back;
* kinetic stress: sum of m w (v - v_x(y)) (x) (v - v_x(y)) over L dy, w the
  fraction of the disk in the slab.

Signs: compression positive, P = (s_xx + s_yy)/2; the shear stress is
tau = -s_xy, positive when the material above a layer moves faster in +x
than below it (both shear cells and the chute).  Profiles are averaged over
frames, with the standard error over frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .io import Box, Contacts, Frame
from .stats import mean_error


def _below_area(t: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Area of a disk of radius r below the line at height t above its centre."""
    u = np.clip(t / r, -1.0, 1.0)
    return r * r * (np.arcsin(u) + u * np.sqrt(1.0 - u * u) + 0.5 * np.pi)


def disk_layer_fractions(y: np.ndarray, r: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Fraction of each disk's area in each layer: array (n_grains, n_layers)."""
    below = _below_area(edges[None, :] - y[:, None], r[:, None])
    return np.diff(below, axis=1) / (np.pi * r * r)[:, None]


def segment_layer_fractions(y0: np.ndarray, by: np.ndarray, edges: np.ndarray,
                            period: float | None = None) -> np.ndarray:
    """Fraction of each segment [y0, y0 + by] inside each layer (n_seg, n_layers).

    Horizontal segments (by = 0) belong wholly to the layer holding y0.  With a
    ``period`` the segment parts beyond [edges[0], edges[0] + period) fold back."""
    lo = np.minimum(y0, y0 + by)[:, None]
    hi = np.maximum(y0, y0 + by)[:, None]
    length = (hi - lo)[:, 0]
    shifts = [0.0] if period is None else [-period, 0.0, period]
    frac = np.zeros((len(y0), len(edges) - 1))
    flat = length < 1e-12
    for s in shifts:
        a = np.maximum(lo + s, edges[None, :-1])
        b = np.minimum(hi + s, edges[None, 1:])
        overlap = np.clip(b - a, 0.0, None)
        frac += np.where(flat[:, None], 0.0, overlap / np.where(flat, 1.0, length)[:, None])
        if flat.any():
            yf = y0[flat] + s
            inside = (yf[:, None] >= edges[None, :-1]) & (yf[:, None] < edges[None, 1:])
            frac[flat] += inside
    return frac


@dataclass
class Profiles:
    """Frame-averaged layer profiles; every array has one entry per layer and a
    matching ``*_err`` (standard error over frames)."""
    y: np.ndarray
    dy: float
    length: float
    frames: int
    nu: np.ndarray
    vx: np.ndarray
    gdot: np.ndarray
    sxx: np.ndarray          # contact stress, eq. (5.1)
    syy: np.ndarray
    sxy: np.ndarray
    kxx: np.ndarray          # kinetic stress
    kyy: np.ndarray
    kxy: np.ndarray
    mass: np.ndarray         # mass per layer
    err: dict = field(default_factory=dict)

    @property
    def P(self) -> np.ndarray:
        """Contact pressure (s_xx + s_yy)/2."""
        return 0.5 * (self.sxx + self.syy)

    @property
    def tau(self) -> np.ndarray:
        """Contact shear stress -s_xy."""
        return -self.sxy

    @property
    def P_total(self) -> np.ndarray:
        return 0.5 * (self.sxx + self.syy + self.kxx + self.kyy)

    @property
    def tau_total(self) -> np.ndarray:
        return -(self.sxy + self.kxy)

    def as_dict(self) -> dict:
        out = {"y": self.y.tolist(), "dy": self.dy, "frames": self.frames}
        for name in ("nu", "vx", "gdot", "sxx", "syy", "sxy", "kxx", "kyy", "kxy"):
            out[name] = getattr(self, name).tolist()
            if name in self.err:
                out[name + "_err"] = self.err[name].tolist()
        out["P"] = self.P.tolist()
        out["tau"] = self.tau.tolist()
        return out


def frame_layers(frame: Frame, contacts: Contacts | None, edges: np.ndarray,
                 grains: np.ndarray | None = None,
                 shear_rate: float = 0.0) -> dict[str, np.ndarray]:
    """Layer sums of one frame (not yet averaged): nu, momentum, stresses.

    ``grains``: mask of the atoms that count as flowing grains for nu, v_x and
    the kinetic stress (default: all); contacts count whatever their grains.
    ``shear_rate``: with periodic y, the Lees-Edwards images above (below) the
    cell move at +(-) shear_rate L_y: the parts of disks straddling the top or
    bottom that fold back carry that velocity shift."""
    box: Box = frame.box
    length = box.lx
    dy = np.diff(edges)
    if grains is None:
        grains = np.ones(len(frame.ids), dtype=bool)
    y = frame.y[grains]
    r = frame.radius[grains]
    m = frame.mass[grains]
    vx = frame.vx[grains]
    vy = frame.vy[grains]
    if box.periodic_y:
        _, y = box.wrap(frame.x[grains], y)
    images = [(0.0, 0.0)]
    if box.periodic_y:    # disks straddling the cell's top/bottom fold back
        shift = shear_rate * box.ly
        images += [(-box.ly, -shift), (box.ly, shift)]
    area = np.zeros(len(dy))
    mass = np.zeros(len(dy))
    px = np.zeros(len(dy))
    parts = []
    for dy_image, dv_image in images:
        w = disk_layer_fractions(y + dy_image, r, edges)
        mw = w * m[:, None]
        area += (w * (np.pi * r * r)[:, None]).sum(axis=0)
        mass += mw.sum(axis=0)
        px += (mw * (vx + dv_image)[:, None]).sum(axis=0)
        parts.append((mw, vx + dv_image))
    vbar = px / np.where(mass > 0, mass, 1.0)
    kxx = np.zeros(len(dy))
    kyy = np.zeros(len(dy))
    kxy = np.zeros(len(dy))
    for mw, v in parts:
        dvx = v[:, None] - vbar[None, :]
        kxx += (mw * dvx * dvx).sum(axis=0)
        kyy += (mw * (vy * vy)[:, None]).sum(axis=0)
        kxy += (mw * dvx * vy[:, None]).sum(axis=0)
    out = {"area": area, "mass": mass, "px": px, "kxx": kxx, "kyy": kyy, "kxy": kxy}
    sxx = np.zeros(len(dy))
    syy = np.zeros(len(dy))
    sxy = np.zeros(len(dy))
    if contacts is not None and len(contacts):
        index = np.searchsorted(frame.ids, contacts.id1)
        if np.any(index >= len(frame.ids)) or np.any(frame.ids[index] != contacts.id1):
            raise ValueError(f"contact dump step {contacts.step}: atom ids missing from "
                             f"the atom dump frame at step {frame.step}")
        y0 = frame.y[index]
        if box.periodic_y:
            _, y0 = box.wrap(frame.x[index], y0)
        bx, by = contacts.bx, contacts.by
        norm = np.hypot(bx, by)
        nx, ny = bx / norm, by / norm
        fx = contacts.N * nx - contacts.T * ny
        fy = contacts.N * ny + contacts.T * nx
        frac = segment_layer_fractions(y0, by, edges, box.ly if box.periodic_y else None)
        sxx = (fx * bx) @ frac
        syy = (fy * by) @ frac
        sxy = (0.5 * (fx * by + fy * bx)) @ frac
    out.update({"sxx": sxx, "syy": syy, "sxy": sxy})
    return {k: v / (length * dy) if k not in ("mass", "px") else v for k, v in out.items()}


class ProfileAccumulator:
    """Layer profiles summed frame by frame (:meth:`add`), averaged by
    :meth:`result`: the per-frame accumulator behind :func:`layer_profiles`
    and the one-pass analysis (``cohesive.onepass``).

    Layers of ``dy`` from ``ylo`` (default: the box bottom of the first
    frame) to ``yhi``; ``grains_type``: atom type of the flowing grains (None:
    all).  In a box periodic in y the layers tile the cell of every frame
    exactly (round(L_y/dy) layers that follow its dilation; ``ylo``/``yhi``
    ignored) and ``shear_rate`` gives the Lees-Edwards velocity of the
    images."""

    def __init__(self, dy: float = 1.0, ylo: float | None = None, yhi: float | None = None,
                 grains_type: int | None = 1, shear_rate: float = 0.0):
        self.dy, self.ylo, self.yhi = dy, ylo, yhi
        self.grains_type, self.shear_rate = grains_type, shear_rate
        self.sums: dict[str, list[np.ndarray]] = {}
        self.edges = None
        self.length = None
        self.nperiodic = None
        self.centres_sum = None
        self.count = 0

    def add(self, frame: Frame, contacts: Contacts | None = None) -> None:
        if contacts is not None and contacts.step != frame.step:
            raise ValueError(f"contact dump frame at step {contacts.step} does not match the "
                             f"atom dump frame at step {frame.step}")
        box = frame.box
        if box.periodic_y:
            if self.nperiodic is None:
                self.nperiodic = max(1, int(round(box.ly / self.dy)))
            self.edges = box.ylo + box.ly * np.arange(self.nperiodic + 1) / self.nperiodic
            self.length = box.lx
        elif self.edges is None:
            lo = box.ylo if self.ylo is None else self.ylo
            hi = (box.ylo + box.ly) if self.yhi is None else self.yhi
            nlayers = max(1, int(np.ceil((hi - lo) / self.dy - 1e-9)))
            self.edges = lo + self.dy * np.arange(nlayers + 1)
            self.length = box.lx
        centres_now = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.centres_sum = (centres_now if self.centres_sum is None
                            else self.centres_sum + centres_now)
        grains = frame.types == self.grains_type if self.grains_type is not None else None
        for k, v in frame_layers(frame, contacts, self.edges, grains, self.shear_rate).items():
            self.sums.setdefault(k, []).append(v)
        self.count += 1

    def result(self) -> Profiles:
        if self.count == 0:
            raise ValueError("no frames to average")
        stack = {k: np.array(v) for k, v in self.sums.items()}
        mean = {k: v.mean(axis=0) for k, v in stack.items()}
        err = {k: mean_error(v) for k, v in stack.items()}     # NaN for a single frame
        dy_arr = np.diff(self.edges)
        centres = self.centres_sum / self.count
        mass = mean["mass"]
        vx = np.where(mass > 0, mean["px"] / np.where(mass > 0, mass, 1.0), np.nan)
        gdot = np.gradient(vx, centres) if len(centres) > 1 else np.zeros_like(vx)
        per_frame_v = np.where(stack["mass"] > 0,
                               stack["px"] / np.where(stack["mass"] > 0, stack["mass"], 1.0),
                               np.nan)
        err["vx"] = mean_error(per_frame_v)
        err["nu"] = err["area"]
        return Profiles(centres, float(dy_arr[0]), float(self.length), self.count, mean["area"],
                        vx, gdot, mean["sxx"], mean["syy"], mean["sxy"], mean["kxx"],
                        mean["kyy"], mean["kxy"], mass, err)


def layer_profiles(frames, contact_frames=None, dy: float = 1.0,
                   ylo: float | None = None, yhi: float | None = None,
                   grains_type: int | None = 1, shear_rate: float = 0.0) -> Profiles:
    """Average layer profiles over frames (:class:`ProfileAccumulator`).

    ``frames``: iterable of :class:`Frame`; ``contact_frames``: matching
    iterable of :class:`Contacts` (same steps) or None (no contact stress)."""
    acc = ProfileAccumulator(dy, ylo, yhi, grains_type, shear_rate)
    contact_iter = iter(contact_frames) if contact_frames is not None else None
    for frame in frames:
        acc.add(frame, next(contact_iter) if contact_iter is not None else None)
    return acc.result()
