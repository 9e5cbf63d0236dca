# SPDX-License-Identifier: GPL-2.0-or-later
"""Velocity correlations, Rognon et al. section 7.5 (figure 13): C(R) of
eq. (7.2) with a Gaussian weight of width w = 0.4 d, C ~ exp(-R/ell_v)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .io import Frame
from .stats import NBLOCKS, frame_blocks, leading_run, mean_error
from .tessellation import check_rmax, default_rmax, fold, pairs_up_to

#: width of the Gaussian weight of eq. (7.2), in d
VELOCITY_WIDTH = 0.4


@dataclass
class VelocityCorrelation:
    """C(R) of eq. (7.2) and ell_v (figure 13)."""
    R: np.ndarray
    C: np.ndarray            #: normalised by <dv_i . dv_i> (C -> 1 as R -> 0 for a smooth field)
    C_err: np.ndarray
    ell_v: float             #: C ~ A exp(-R/ell_v)
    ell_v_err: float
    amplitude: float         #: A of the fit
    fit_range: tuple[float, float]
    w: float = VELOCITY_WIDTH
    component: str = "vector"
    n_frames: int = 0


def velocity_fluctuations(frame: Frame, gdot: float, profile: str = "linear",
                          bin_width: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Velocity fluctuations about the mean shear flow.

    ``profile="linear"``: dv = (vx - gdot (y - ylo), vy) minus its mean over
    the grains (the homogeneous Lees-Edwards flow; y as dumped, not folded,
    so that the velocity of an atom slightly outside the box stays
    consistent with its position).  ``profile="binned"``: in addition, the
    mean of each slab of thickness ``bin_width`` in y is removed (a
    non-affine mean profile, e.g. between walls).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        dvx, dvy per grain.  The field is periodic across the sheared
        boundary (the Lees-Edwards velocity shift gdot ly is removed).
    """
    dvx = np.asarray(frame.vx, float) - gdot * (np.asarray(frame.y, float) - frame.box.ylo)
    dvy = np.asarray(frame.vy, float).copy()
    dvx -= dvx.mean()
    dvy -= dvy.mean()
    if profile == "binned":
        _, yf = fold(frame.box, frame.x, frame.y)
        nb = max(1, int(round(frame.box.ly / bin_width)))
        k = np.clip(((yf - frame.box.ylo) / frame.box.ly * nb).astype(int), 0, nb - 1)
        cnt = np.bincount(k, minlength=nb)
        cnt = np.maximum(cnt, 1)
        dvx -= (np.bincount(k, weights=dvx, minlength=nb) / cnt)[k]
        dvy -= (np.bincount(k, weights=dvy, minlength=nb) / cnt)[k]
    elif profile != "linear":
        raise ValueError(f"profile = {profile!r}: accepted 'linear', 'binned'")
    return dvx, dvy


class VectorCorrelation:
    """Pair sums of dv_i . dv_j in fine distance bins (Gaussian weight later)."""

    def __init__(self, rmax: float, dr: float, w: float):
        self.rmax, self.dr, self.w = rmax, dr, w
        self.reach = rmax + 4.0 * w
        self.fine = min(dr, w) / 20.0
        self.nfine = int(math.ceil(self.reach / self.fine))
        self.S, self.N, self.V = [], [], []

    def add(self, a: np.ndarray, b: np.ndarray | None, i, j, r) -> None:
        """a (and b): per-grain components; products a_i a_j (+ b_i b_j)."""
        prod = a[i] * a[j] + (b[i] * b[j] if b is not None else 0.0)
        self_ = a * a + (b * b if b is not None else 0.0)
        k = np.minimum((r / self.fine).astype(np.int64), self.nfine - 1)
        use = r < self.reach
        self.S.append(np.bincount(k[use], weights=prod[use], minlength=self.nfine))
        self.N.append(np.bincount(k[use], minlength=self.nfine).astype(float))
        self.V.append(float(self_.mean()))

    @property
    def R(self) -> np.ndarray:
        return np.arange(0.0, self.rmax + 0.5 * self.dr, self.dr)

    def curve(self, sel=None) -> np.ndarray:
        sel = slice(None) if sel is None else sel
        S = np.sum(np.asarray(self.S)[sel], axis=0)
        N = np.sum(np.asarray(self.N)[sel], axis=0)
        V = np.mean(np.asarray(self.V)[sel])
        rf = (np.arange(self.nfine) + 0.5) * self.fine
        g = np.exp(-0.5 * ((rf[None, :] - self.R[:, None]) / self.w) ** 2)
        num, den = g @ S, g @ N
        with np.errstate(invalid="ignore", divide="ignore"):
            # a weight below 1e-6 pair: no pair within ~5 w of R
            return np.where(den > 1e-6, num / np.where(den > 0, den, 1) / V, np.nan)


def _fit_ell_v(R, C, rfit: tuple[float, float | None], cmin: float):
    """ell_v and amplitude of C = A exp(-R/ell_v): weighted least squares
    of ln C (weights C^2, i.e. uniform noise on C) over the first run of
    R in rfit with C > cmin."""
    lo, hi = rfit
    hi = R.max() if hi is None else hi
    ok = leading_run((R >= lo) & (R <= hi) & np.isfinite(C) & (C > cmin))
    if ok.sum() < 3:
        return float("nan"), float("nan"), (float(lo), float(hi))
    x, c = R[ok], C[ok]
    slope, icpt = np.polyfit(x, np.log(c), 1, w=c)
    ell = -1.0 / slope if slope < 0 else float("nan")
    return float(ell), float(math.exp(icpt)), (float(x.min()), float(x.max()))


def finish_velocity(acc: VectorCorrelation, rfit, cmin, nblocks, component) -> VelocityCorrelation:
    R = acc.R
    C = acc.curve()
    ell, amp, used = _fit_ell_v(R, C, rfit, cmin)
    blocks = frame_blocks(len(acc.V), nblocks)
    Cb = np.array([acc.curve(b) for b in blocks])
    ells = [_fit_ell_v(R, c, rfit, cmin)[0] for c in Cb]
    C_err = mean_error(Cb) if len(blocks) > 1 else np.full_like(C, np.nan)
    return VelocityCorrelation(R, C, C_err, ell, mean_error(ells), amp, used, acc.w, component,
                               len(acc.V))


def components(dvx, dvy, component: str):
    if component == "vector":
        return dvx, dvy
    if component == "x":
        return dvx, None
    if component == "y":
        return dvy, None
    if component == "magnitude":
        m = np.hypot(dvx, dvy)
        return m - m.mean(), None
    raise ValueError(f"component = {component!r}: accepted vector, x, y, magnitude")


def velocity_correlation(frames: Iterable[Frame], gdot: float, w: float = VELOCITY_WIDTH,
                         rmax: float | None = None, dr: float = 0.1,
                         component: str = "vector", profile: str = "linear",
                         fit_range: tuple[float, float | None] = (1.0, None),
                         cmin: float = 0.05, nblocks: int = NBLOCKS) -> VelocityCorrelation:
    """Correlation C(R) of the velocity fluctuations, eq. (7.2), and ell_v.

    C(R) = sum_{i != j} dv_i dv_j g(r_ij - R) / sum_{i != j} g(r_ij - R) / <dv^2>,
    g(x) = exp(-x^2 / (2 w^2)) a Gaussian of standard deviation w = 0.4 d,
    r_ij the minimum-image distance in the Lees-Edwards box, sums over all
    frames, dv the fluctuation about the mean shear flow
    (:func:`velocity_fluctuations`).  The paper writes dv_i = |dv_i|; a
    product of magnitudes tends to <|dv|>^2, not to 0, and cannot decay as
    exp(-R/ell_v), so the default ``component="vector"`` uses the scalar
    product dv_i . dv_j; "x", "y" use one component (the paper: same
    results), "magnitude" the centred magnitudes |dv_i| - <|dv|>.  The
    self pairs i = j are left out; the normalisation <dv^2> (mean over grains
    of dv_i . dv_i) makes C dimensionless.  ell_v comes from a fit
    C = A exp(-R/ell_v) over R in ``fit_range`` (default from d), stopping
    where C first drops below ``cmin``.

    Returns
    -------
    VelocityCorrelation
        R (grid of step dr), C, C_err, ell_v, ell_v_err (blocks of frames),
        the fit amplitude and range.
    """
    acc = None
    for frame in frames:
        if acc is None:
            rmax = (default_rmax(frame.box) - 4 * w if rmax is None
                    else check_rmax(frame.box, rmax + 4 * w) - 4 * w)
            acc = VectorCorrelation(rmax, dr, w)
        dvx, dvy = velocity_fluctuations(frame, gdot, profile)
        a, b = components(dvx, dvy, component)
        i, j, r = pairs_up_to(frame, acc.reach)
        acc.add(a, b, i, j, r)
    if acc is None:
        raise ValueError("no frames")
    return finish_velocity(acc, fit_range, cmin, nblocks, component)
