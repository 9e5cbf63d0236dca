# SPDX-License-Identifier: GPL-2.0-or-later
"""The one standard error of the analyses: blocks of consecutive frames.

The frames of a dump are correlated, blocks of many frames much less; every
family cuts its frames into contiguous blocks (:func:`frame_blocks`),
estimates its quantity in each block and reports the scatter of the block
estimates (:func:`mean_error`).  :func:`block_error` does both for a
per-frame series.  The run's own estimator of the correlation time (fix
flow/control: Sokal, blocking, batch means) is the one for the deck's
numbers; these errors are for quantities only the dumps hold.
"""

from __future__ import annotations

import warnings

import numpy as np

#: default number of blocks of consecutive frames for the error bars
NBLOCKS = 10


def frame_blocks(n: int, nblocks: int) -> list[np.ndarray]:
    """Index arrays of ``min(nblocks, n)`` contiguous blocks of ``n`` frames
    (at least one block when ``n > 0``)."""
    return [b for b in np.array_split(np.arange(n), max(1, min(nblocks, n))) if len(b)]


def mean_error(estimates, axis: int = 0) -> float | np.ndarray:
    """Standard error of the mean of independent estimates (one per block):
    their standard deviation over sqrt(count), NaN entries left out.  NaN
    where fewer than 2 estimates are finite (an error of one block is
    unknown, not 0).  A scalar for a 1D input, else an array over the
    remaining axes."""
    v = np.asarray(estimates, dtype=float)
    if v.ndim == 0 or v.shape[axis] == 0:
        return float("nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # all-NaN or single columns
        count = np.isfinite(v).sum(axis=axis)
        err = np.nanstd(v, axis=axis, ddof=1) / np.sqrt(np.maximum(count, 1))
    err = np.where(count > 1, err, np.nan)
    return float(err) if np.ndim(err) == 0 else err


def block_error(values, weights=None, nblocks: int = 10) -> float:
    """Standard error of a per-frame series' mean by :func:`frame_blocks`.

    With ``weights`` the quantity is the ratio sum(values)/sum(weights) (e.g.
    mu* = sum S / sum P over frames) and each block contributes its own
    ratio.  NaN with fewer than 2 frames."""
    values = np.asarray(values, float)
    blocks = frame_blocks(len(values), nblocks)
    if len(blocks) < 2:
        return float("nan")
    if weights is None:
        means = [values[b].mean() for b in blocks]
    else:
        weights = np.asarray(weights, float)
        means = [values[b].sum() / weights[b].sum() for b in blocks]
    return mean_error(means)


def trend_change(values) -> tuple[float, float]:
    """(change, its error) across a series of block means y_1 ... y_N by its
    least-squares line: change = N b (b the slope per block), error = N
    sqrt(s^2/S_xx) with s^2 the residual variance about the line (N - 2
    degrees of freedom) and S_xx = N (N^2 - 1)/12: the quantities of fix
    flow/control's ``steady_test trend N`` (docs/fix_flow_control.md), so
    that a production can be judged by the test its transient passed.  The
    error assumes independent block means (it is too small for correlated
    ones).  (nan, nan) below 3 finite values."""
    y = np.asarray(values, float)
    y = y[np.isfinite(y)]
    n = len(y)
    if n < 3:
        return float("nan"), float("nan")
    x = np.arange(n) - 0.5 * (n - 1)
    sxx = n * (n * n - 1) / 12.0
    slope = float(np.dot(x, y - y.mean()) / sxx)
    resid = y - y.mean() - slope * x
    s2 = float(np.dot(resid, resid) / (n - 2))
    return n * slope, n * float(np.sqrt(s2 / sxx))


# ---------------------------------------------------------------- fits of curves

def first_crossing(R: np.ndarray, F: np.ndarray, level: float) -> float:
    """First R where F, starting from F(0) = 1, falls below ``level``
    (linear interpolation between the neighbouring defined points)."""
    ok = np.isfinite(F)
    R = np.concatenate([[0.0], R[ok]])
    F = np.concatenate([[1.0], F[ok]])
    below = np.nonzero(F < level)[0]
    if len(below) == 0:
        return float("nan")
    k = below[0]
    r0, r1, f0, f1 = R[k - 1], R[k], F[k - 1], F[k]
    return float(r0 + (f0 - level) / (f0 - f1) * (r1 - r0))


def exp_scale_through_origin(x: np.ndarray, g: np.ndarray) -> float:
    """Scale s of g = exp(-x/s) by least squares on ln g, through the origin."""
    ok = (g > 0) & np.isfinite(g) & (x > 0)
    if ok.sum() < 1:
        return float("nan")
    lg = np.log(g[ok])
    den = -np.sum(x[ok] * lg)
    return float(np.sum(x[ok] ** 2) / den) if den > 0 else float("nan")


def leading_run(mask: np.ndarray) -> np.ndarray:
    """Mask of the first contiguous run of True values."""
    out = np.zeros_like(mask, dtype=bool)
    idx = np.nonzero(mask)[0]
    if len(idx) == 0:
        return out
    start = idx[0]
    stop = start
    while stop < len(mask) and mask[stop]:
        stop += 1
    out[start:stop] = True
    return out


__all__ = ["NBLOCKS", "frame_blocks", "mean_error", "block_error", "first_crossing",
           "exp_scale_through_origin", "leading_run"]
