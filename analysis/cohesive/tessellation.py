# SPDX-License-Identifier: GPL-2.0-or-later
"""Geometry of a 2D frame in its periodic, possibly sheared cell: the
radical (power, Laguerre) tessellation of section 7.2 (the project's own:
freud's Voronoi has no radii; cross-checked against LAMMPS's ``compute
voronoi/atom radius`` in tests/test_microstructure.py) and the pairs of
grains within a distance (minimum image across the Lees-Edwards
boundaries; cross-checked against freud's neighbour query)."""

from __future__ import annotations

import math
import warnings

import numpy as np

from .io import Box, Frame


def _reduced_tilt(box: Box) -> float:
    """Tilt folded into [-lx/2, lx/2] (same Lees-Edwards lattice)."""
    if not box.periodic_y:
        return 0.0
    return float(box.xy - np.rint(box.xy / box.lx) * box.lx)


def fold(box: Box, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions folded into the rectangle [xlo, xlo+lx) x [ylo, ylo+ly).

    The rectangle tiles the plane under the Lees-Edwards lattice
    {(lx, 0), (xy, ly)} for any tilt, so it is a valid primary cell (unlike
    io.Box.wrap, which folds into the slanted parallelogram)."""
    x, y = box.fold_y(x, y)
    x = box.xlo + np.mod(x - box.xlo, box.lx)
    x[x >= box.xlo + box.lx] -= box.lx       # np.mod can round up to lx
    return x, y


def periodic_images(box: Box, x: np.ndarray, y: np.ndarray, margin: float,
            mirror: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Periodic images of folded positions within ``margin`` of the primary
    rectangle: (X, Y, owner, kind); kind 0 = the primary copy, 1 = periodic
    image, 2 = mirror image across a non-periodic y boundary (``mirror``)."""
    margin = float(min(margin, box.lx, box.ly if box.periodic_y else np.inf))
    xy = _reduced_tilt(box)
    rows = (0, -1, 1) if box.periodic_y else (0,)
    sx, sy = [], []
    for m in rows:
        for n in (0, -1, 1, -2, 2):
            sx.append(n * box.lx + m * xy)
            sy.append(m * box.ly)
    sx = np.asarray(sx)[:, None]
    sy = np.asarray(sy)[:, None]
    X = x[None, :] + sx
    Y = y[None, :] + sy
    owner = np.broadcast_to(np.arange(len(x)), X.shape)
    kind = np.ones(X.shape, dtype=np.int8)
    kind[0] = 0
    if mirror and not box.periodic_y:
        yhi = box.ylo + box.ly
        X = np.concatenate([X, X, X])
        Y = np.concatenate([Y, 2 * box.ylo - Y, 2 * yhi - Y])
        owner = np.concatenate([owner, owner, owner])
        kind = np.concatenate([kind, np.full_like(kind, 2), np.full_like(kind, 2)])
    keep = ((X > box.xlo - margin) & (X < box.xlo + box.lx + margin)
            & (Y > box.ylo - margin) & (Y < box.ylo + box.ly + margin))
    keep[0] = True
    return X[keep], Y[keep], owner[keep], kind[keep]


def _power_cells(x, y, r, box: Box, margin: float) -> np.ndarray:
    """Areas of the power cells of the folded points (one margin)."""
    from scipy.spatial import ConvexHull

    n = len(x)
    X, Y, owner, kind = periodic_images(box, x, y, margin, mirror=True)
    R = r[owner]
    # coordinates about the box centre: better conditioned lifting
    X = X - (box.xlo + 0.5 * box.lx)
    Y = Y - (box.ylo + 0.5 * box.ly)
    hull = ConvexHull(np.column_stack([X, Y, X * X + Y * Y - R * R]))
    tri = hull.simplices[hull.equations[:, 2] < 0.0]          # lower hull
    primary = kind == 0
    tri = tri[primary[tri].any(axis=1)]
    a, b, c = tri.T
    cross = (X[b] - X[a]) * (Y[c] - Y[a]) - (Y[b] - Y[a]) * (X[c] - X[a])
    flip = cross < 0                                            # orient CCW
    b, c = np.where(flip, c, b), np.where(flip, b, c)
    # power centre q of each triangle: equal power distance to a, b, c
    ux, uy = X[b] - X[a], Y[b] - Y[a]
    vx, vy = X[c] - X[a], Y[c] - Y[a]
    s1 = 0.5 * (ux * ux + uy * uy + R[a] ** 2 - R[b] ** 2)
    s2 = 0.5 * (vx * vx + vy * vy + R[a] ** 2 - R[c] ** 2)
    det = ux * vy - uy * vx
    qx = X[a] + (vy * s1 - uy * s2) / det
    qy = Y[a] + (ux * s2 - vx * s1) / det

    area = np.zeros(n)
    for i, j, k in ((a, b, c), (b, c, a), (c, a, b)):
        # share of cell i in the triangle: quadrilateral p_i, m_ij, q, m_ik
        # (m = foot of the radical axis on the edge), signed
        sel = primary[i]
        i, j, k = i[sel], j[sel], k[sel]
        px, py = X[i], Y[i]
        ex, ey = X[j] - px, Y[j] - py
        fx, fy = X[k] - px, Y[k] - py
        e2 = ex * ex + ey * ey
        f2 = fx * fx + fy * fy
        te = (e2 + R[i] ** 2 - R[j] ** 2) / (2 * e2)
        tf = (f2 + R[i] ** 2 - R[k] ** 2) / (2 * f2)
        gx, gy = qx[sel] - px, qy[sel] - py
        contrib = 0.5 * (te * (ex * gy - ey * gx) + tf * (gx * fy - gy * fx))
        area += np.bincount(owner[i], weights=contrib, minlength=n)
    return area


def radical_cell_areas(frame: Frame, margin: float | None = None,
                       rtol: float = 1e-9) -> np.ndarray:
    """Areas of the radical (power, Laguerre) cells of the grains.

    The cell of grain i is the set of points r with
    |r - r_i|^2 - r_i^2 <= |r - r_j|^2 - r_j^2 for every j (and every
    periodic image of j).  It is computed as the dual of the regular
    triangulation, i.e. the lower convex hull of the lifted points
    (x, y, x^2 + y^2 - r^2) of the grains and of their periodic images
    (Lees-Edwards: an image across y is shifted by the tilt); a boundary
    that is not periodic in y is a mirror (the cells end on it).

    Parameters
    ----------
    frame : Frame
        Positions, radii and box.
    margin : float, optional
        Width of the band of periodic images around the cell (default: ten
        largest diameters, at most the box size).  If the cell areas do not
        sum to the box area within ``rtol``, the band is widened to the box
        size once, then a warning is issued.

    Returns
    -------
    numpy.ndarray
        Cell area A_i of every grain (order of ``frame.ids``), summing to the
        box area; 0 for a grain whose cell is empty (possible in a power
        diagram for a small grain deep inside overlapping neighbours).
    """
    box = frame.box
    r = np.asarray(frame.radius, dtype=float)
    x, y = fold(box, frame.x, frame.y)
    full = min(box.lx, box.ly if box.periodic_y else box.lx)
    if margin is None:
        margin = min(full, 20.0 * float(r.max()) + 2.0 * math.sqrt(box.area / len(r)))
    area = _power_cells(x, y, r, box, margin)
    if abs(area.sum() - box.area) > rtol * box.area and margin < full:
        area = _power_cells(x, y, r, box, full)
    if abs(area.sum() - box.area) > rtol * box.area:
        warnings.warn(f"radical cells sum to {area.sum():.12g}, box area {box.area:.12g}",
                      RuntimeWarning, stacklevel=2)
    return area


def local_solid_fraction(frame: Frame, margin: float | None = None,
                         return_areas: bool = False):
    """Local solid fraction of every grain, section 7.2.

    nu_i = pi r_i^2 / A_i with A_i the radical cell of grain i
    (:func:`radical_cell_areas`, periodic and sheared box).

    Returns
    -------
    numpy.ndarray
        nu_i per grain (order of ``frame.ids``; NaN for an empty cell).  For a
        perfect triangular packing of equal touching disks every value is
        pi / (2 sqrt 3).  The area-weighted mean sum(nu_i A_i) / sum(A_i)
        equals the global solid fraction sum(pi r^2) / box area.
    (numpy.ndarray, numpy.ndarray)
        (nu, A) if ``return_areas``.
    """
    area = radical_cell_areas(frame, margin)
    with np.errstate(divide="ignore", invalid="ignore"):
        nu = np.where(area > 0, np.pi * np.asarray(frame.radius) ** 2 / area, np.nan)
    return (nu, area) if return_areas else nu


def pair_limit(box: Box) -> float:
    """Largest pair distance with a unique minimum image: half the shortest
    lattice vector, min(lx, ly) / 2 for a tilt folded into [-lx/2, lx/2]
    (lx / 2 between walls)."""
    return 0.5 * min(box.lx, box.ly) if box.periodic_y else 0.5 * box.lx


def pairs_within(frame: Frame, rmax: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ordered pairs (i, j), i != j, at minimum-image distance r < rmax.

    A k-d tree (scipy ``cKDTree``) of the folded positions against their
    Lees-Edwards images within ``rmax`` of the rectangle: float64 throughout.
    freud's ``locality.AABBQuery`` on the same cell finds the same pairs
    (tests/test_microstructure.py) but took 3-4 times longer here (53 against
    17 ms a frame at n = 800, R = 10; 5.0 against 1.3 s at n = 51 200), and in
    float32 it loses pairs within 1e-5 of ``rmax`` (24 of 10^7 at L = 320).
    Returns (i, j, r); each unordered pair appears twice.  ``rmax`` must stay
    below :func:`pair_limit` (a ValueError otherwise)."""
    from scipy.spatial import cKDTree

    box = frame.box
    limit = pair_limit(box)
    if rmax > limit * (1 + 1e-12):
        raise ValueError(f"rmax = {rmax:g} exceeds half the box ({limit:g}): "
                         "the minimum image would not be unique")
    x, y = fold(box, frame.x, frame.y)
    X, Y, owner, _ = periodic_images(box, x, y, rmax)
    tree = cKDTree(np.column_stack([x, y]))
    other = cKDTree(np.column_stack([X, Y]))
    pairs = tree.sparse_distance_matrix(other, rmax, output_type="ndarray")
    i = pairs["i"].astype(np.int64)
    j = owner[pairs["j"]].astype(np.int64)
    r = pairs["v"]
    keep = (i != j) & (r < rmax)
    return i[keep], j[keep], r[keep]


def pairs_up_to(frame: Frame, rmax: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`pairs_within` up to ``rmax`` or, in a frame whose cell has
    shrunk below it (dilatancy, a flip), up to just under that frame's
    :func:`pair_limit`.  The correlations average products per distance bin
    (sum over count), so a frame that gives no pairs to the outermost bins
    leaves them unbiased, with fewer pairs."""
    return pairs_within(frame, min(float(rmax), pair_limit(frame.box) * (1 - 1e-5)))


def check_rmax(box: Box, rmax: float) -> float:
    """``rmax`` if the first frame's cell admits it, else a ValueError naming
    the largest accepted value."""
    limit = pair_limit(box)
    if not 0 < rmax < limit:
        raise ValueError(f"rmax = {rmax:g}: accepted 0 < rmax < {limit:g} (half the smallest "
                         "width of the first frame's cell)")
    return float(rmax)


def default_rmax(box: Box, cap: float = 10.0) -> float:
    """min(cap, 0.9 x :func:`pair_limit`): one rule for the API and the CLI,
    with room for the cell to shrink by 10 % (dilatancy) before
    :func:`pairs_up_to` has to stop short of it."""
    return float(min(cap, 0.9 * pair_limit(box)))
