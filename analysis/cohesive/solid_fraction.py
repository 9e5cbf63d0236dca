# SPDX-License-Identifier: GPL-2.0-or-later
"""Local solid fraction, Rognon et al. section 7.2 (figure 12 a-d): the
distribution of nu_i = pi r_i^2 / A_i over the radical cells, its standard
deviation Delta nu, and the auto-correlation F(R) of its fluctuations,
eq. (7.1), with the length ell_nu where F = 0.4."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from .io import Frame
from .stats import NBLOCKS, first_crossing, frame_blocks, mean_error
from .tessellation import (check_rmax, default_rmax, fold, local_solid_fraction, pairs_up_to,
                           periodic_images)

#: level of F(R) defining ell_nu (section 7.2)
ELL_NU_LEVEL = 0.4


@dataclass
class SolidFractionDistribution:
    """Distribution of the local solid fraction (figure 12 a-b)."""
    edges: np.ndarray        #: histogram bin edges
    density: np.ndarray      #: probability density over the bins (pooled frames)
    mean: float              #: mean of nu_i over grains and frames
    delta_nu: float          #: standard deviation of nu_i (pooled)
    delta_nu_err: float      #: standard error over blocks of frames
    nu_global: float         #: mean over frames of sum(pi r^2) / box area
    nu_global_err: float
    n_frames: int


def solid_fraction_distribution(nus: Sequence[np.ndarray], areas: Sequence[np.ndarray] | None = None,
                                bins: int = 60, range: tuple[float, float] = (0.0, 1.0),
                                nblocks: int = NBLOCKS) -> SolidFractionDistribution:
    """Histogram and standard deviation Delta nu of the local solid fraction.

    Parameters
    ----------
    nus : sequence of arrays
        Local solid fractions, one array per frame (:func:`local_solid_fraction`).
    areas : sequence of arrays, optional
        The cell areas of the same frames; gives the global solid fraction
        sum(nu A) / sum(A) (otherwise NaN).

    Returns
    -------
    SolidFractionDistribution
        ``delta_nu`` is the standard deviation of nu_i over all grains of all
        frames, ``delta_nu_err`` the standard error of the per-block values.
    """
    raw = [np.asarray(v, float) for v in nus]
    nus = [v[np.isfinite(v)] for v in raw]
    pooled = np.concatenate(nus)
    density, edges = np.histogram(pooled, bins=bins, range=range, density=True)
    blocks = frame_blocks(len(nus), nblocks)
    per_block = [np.concatenate([nus[k] for k in b]).std() for b in blocks]
    glob, glob_err = float("nan"), float("nan")
    if areas is not None:
        g = np.array([np.sum(np.where(np.isfinite(v), v, 0.0) * a) / np.sum(a)
                      for v, a in zip(raw, areas)])
        glob = float(g.mean())
        glob_err = mean_error([g[b].mean() for b in blocks])
    return SolidFractionDistribution(edges, density, float(pooled.mean()), float(pooled.std()),
                                     mean_error(per_block), glob, glob_err, len(nus))


@dataclass
class SolidFractionCorrelation:
    """F(R) of eq. (7.1) and ell_nu (figure 12 c-d)."""
    R: np.ndarray            #: mean distance of each bin (bin centre if empty)
    F: np.ndarray            #: <dnu(r) dnu(r+R)> / <dnu^2> in the bin (NaN: empty bin)
    F_err: np.ndarray        #: standard error over blocks of frames
    ell_nu: float            #: R where F first falls to ``level`` (interpolated)
    ell_nu_err: float
    level: float = ELL_NU_LEVEL
    method: str = "field"
    n_frames: int = 0


class ScalarCorrelation:
    """Per-frame sums of a scalar fluctuation product, histogrammed in r:
    S (products), N (counts), Rs (distances), V (variance)."""

    def __init__(self, rmax: float, dr: float):
        self.edges = np.arange(0.0, rmax + 0.5 * dr, dr)
        self.S, self.N, self.Rs, self.V = [], [], [], []

    def _bin(self, r, prod, weight=None):
        nb = len(self.edges) - 1
        k = np.searchsorted(self.edges, r, side="right") - 1
        inside = (k >= 0) & (k < nb)
        k, r, prod = k[inside], r[inside], prod[inside]
        wt = None if weight is None else weight[inside]
        self.S.append(np.bincount(k, weights=prod if wt is None else prod * wt, minlength=nb))
        self.N.append(np.bincount(k, weights=wt, minlength=nb).astype(float))
        self.Rs.append(np.bincount(k, weights=r if wt is None else r * wt, minlength=nb))

    def add_pairs(self, values: np.ndarray, i: np.ndarray, j: np.ndarray, r: np.ndarray) -> None:
        """Grain pairs: ``values`` per-grain fluctuations (NaN = excluded)."""
        ok = np.isfinite(values)
        d = np.where(ok, values, 0.0)
        use = ok[i] & ok[j]
        self._bin(r[use], (d[i] * d[j])[use])
        self.V.append(float(np.mean(d[ok] ** 2)) if ok.any() else np.nan)

    def add_field(self, frame: Frame, nu: np.ndarray, spacing: float) -> None:
        """Space field nu(r) = nu_i in the radical cell of grain i, sampled on a
        grid aligned with the periodic cell; covariance by FFT."""
        box = frame.box
        field, mask, (nx, ny) = solid_fraction_field(frame, nu, spacing, _padded=True)
        f = np.where(mask, field - field[mask].mean(), 0.0)
        F = np.fft.rfft2(f)
        cov = np.fft.irfft2(F * np.conj(F), s=f.shape)
        if mask.all():
            cnt = np.full(f.shape, float(mask.size))
        else:
            Mk = np.fft.rfft2(mask.astype(float))
            cnt = np.rint(np.fft.irfft2(Mk * np.conj(Mk), s=f.shape))
        # lattice displacement (dj rows, di columns) -> vector -> minimum image
        pj, pi = f.shape
        di = np.fft.fftfreq(pi, 1.0 / pi)
        dj = np.fft.fftfreq(pj, 1.0 / pj)
        tilt = box.xy if box.periodic_y else 0.0
        vx = di[None, :] * (box.lx / nx) + dj[:, None] * (tilt / ny)
        vy = np.broadcast_to(dj[:, None] * (box.ly / ny), vx.shape)
        if box.periodic_y:
            vx, vy = box.minimum_image(vx, vy)
        else:
            vx = vx - np.rint(vx / box.lx) * box.lx
        r = np.hypot(vx, vy).ravel()
        good = cnt.ravel() > 0.5
        # covariance per displacement = cov / cnt; every displacement weighs 1
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.where(good, cov.ravel() / np.where(good, cnt.ravel(), 1), 0.0)
        self._bin(r[good], c[good])
        self.V.append(float(np.mean(f[mask] ** 2)))

    def curve(self, sel=None) -> tuple[np.ndarray, np.ndarray]:
        sel = slice(None) if sel is None else sel
        S = np.sum(np.asarray(self.S)[sel], axis=0)
        N = np.sum(np.asarray(self.N)[sel], axis=0)
        Rs = np.sum(np.asarray(self.Rs)[sel], axis=0)
        V = np.nanmean(np.asarray(self.V)[sel])
        safe = np.where(N > 0, N, 1)
        R = np.where(N > 0, Rs / safe, self.centres)
        return R, np.where(N > 0, S / safe / V, np.nan)

    @property
    def centres(self) -> np.ndarray:
        return 0.5 * (self.edges[1:] + self.edges[:-1])


def solid_fraction_field(frame: Frame, nu: np.ndarray | None = None, spacing: float = 0.1,
                         _padded: bool = False):
    """The field nu(r) of section 7.2: nu(r) = nu_i for r in the radical cell of i.

    Sampled at the centres of an nx x ny grid aligned with the periodic cell:
    r = (xlo, ylo) + (i + 1/2)/nx (lx, 0) + (j + 1/2)/ny (xy, ly), which is
    doubly periodic in (i, j) for the Lees-Edwards box (grid step <=
    ``spacing``).  A point belongs to the grain of least power distance
    |r - r_i|^2 - r_i^2 (nearest neighbour of the lifted points
    (x, y, sqrt(rmax^2 - r^2))).

    Returns
    -------
    numpy.ndarray
        field[j, i] (ny x nx); ``nu`` defaults to :func:`local_solid_fraction`.
    """
    from scipy.spatial import cKDTree

    box = frame.box
    if nu is None:
        nu = local_solid_fraction(frame)
    nu = np.asarray(nu, float)
    r = np.asarray(frame.radius, float)
    nx = int(math.ceil(box.lx / spacing - 1e-9))
    ny = int(math.ceil(box.ly / spacing - 1e-9))
    s = (np.arange(nx) + 0.5) / nx
    t = (np.arange(ny) + 0.5) / ny
    tilt = box.xy if box.periodic_y else 0.0
    gx = box.xlo + s[None, :] * box.lx + t[:, None] * tilt
    gy = np.broadcast_to(box.ylo + t[:, None] * box.ly, gx.shape)
    gx, gy = fold(box, gx.ravel(), gy.ravel())
    x, y = fold(box, frame.x, frame.y)
    rm = float(r.max())
    margin = min(box.lx, box.ly, 20.0 * rm + 2.0 * math.sqrt(box.area / len(r)))
    X, Y, owner, _ = periodic_images(box, x, y, margin, mirror=True)
    tree = cKDTree(np.column_stack([X, Y, np.sqrt(rm * rm - r[owner] ** 2)]))
    _, k = tree.query(np.column_stack([gx, gy, np.zeros_like(gx)]))
    field = nu[owner[k]].reshape(ny, nx)
    if not _padded:
        return field
    if box.periodic_y:
        return field, np.isfinite(field), (nx, ny)
    pad = np.zeros((2 * ny, nx))
    mask = np.zeros((2 * ny, nx), dtype=bool)
    pad[:ny] = field
    mask[:ny] = np.isfinite(field)
    return np.where(mask, pad, 0.0), mask, (nx, ny)


def nu_fluctuation(nu: np.ndarray) -> np.ndarray:
    nu = np.asarray(nu, float)
    return nu - np.nanmean(nu)


def finish_nu_correlation(acc: ScalarCorrelation, level: float, nblocks: int,
                           method: str) -> SolidFractionCorrelation:
    R, F = acc.curve()
    blocks = frame_blocks(len(acc.V), nblocks)
    curves = [acc.curve(b) for b in blocks]
    Fb = np.array([c[1] for c in curves])
    ells = [first_crossing(Rb, f, level) for Rb, f in curves]
    F_err = mean_error(Fb) if len(blocks) > 1 else np.full_like(F, np.nan)
    return SolidFractionCorrelation(R, F, F_err, first_crossing(R, F, level), mean_error(ells),
                                    level, method, len(acc.V))


def solid_fraction_autocorrelation(frames: Iterable[Frame], rmax: float | None = None,
                                   dr: float = 0.1, nus: Sequence[np.ndarray] | None = None,
                                   level: float = ELL_NU_LEVEL, method: str = "field",
                                   spacing: float = 0.1,
                                   nblocks: int = NBLOCKS) -> SolidFractionCorrelation:
    """Auto-correlation F(R) of the local solid fraction, eq. (7.1), and ell_nu.

    F(R) = <dnu(r) dnu(r + R)> / <dnu^2>, dnu = nu - <nu>, sums over all
    frames, isotropic (section 7.2: only |R| is binned, the vector R taken
    as its minimum image in the Lees-Edwards box).  ell_nu is the distance
    where F first falls to ``level`` = 0.4, linearly interpolated between
    bins, starting from F(0) = 1.

    ``method="field"`` (default, the paper's "field of local solid fraction
    nu(r)"): nu(r) = nu_i over the radical cell of grain i
    (:func:`solid_fraction_field`, grid step ``spacing``), averages over
    space, covariance by FFT; F decreases continuously from 1 at R = 0.
    ``method="grains"``: average of dnu_i dnu_j over the pairs of grains at
    distance R (no pair below the contact distance, ~0.8 d, so ell_nu
    interpolates from F(0) = 1 when F(d) < 0.4).

    Parameters
    ----------
    frames : iterable of Frame
    rmax, dr : float
        Largest distance (default min(10, 0.9 x half the first frame's
        box)) and bin width (d).
    nus : sequence of arrays, optional
        Precomputed nu_i per frame (otherwise :func:`local_solid_fraction`).

    Returns
    -------
    SolidFractionCorrelation
        R (mean distance in each bin), F, F_err, ell_nu, ell_nu_err
        (standard errors over blocks of consecutive frames).
    """
    if method not in ("field", "grains"):
        raise ValueError(f"method = {method!r}: accepted 'field', 'grains'")
    acc = None
    for k, frame in enumerate(frames):
        if acc is None:
            rmax = default_rmax(frame.box) if rmax is None else check_rmax(frame.box, rmax)
            acc = ScalarCorrelation(rmax, dr)
        nu = local_solid_fraction(frame) if nus is None else np.asarray(nus[k], float)
        if method == "field":
            acc.add_field(frame, nu, spacing)
        else:
            i, j, r = pairs_up_to(frame, rmax)
            acc.add_pairs(nu_fluctuation(nu), i, j, r)
    if acc is None:
        raise ValueError("no frames")
    return finish_nu_correlation(acc, level, nblocks, method)
