# SPDX-License-Identifier: GPL-2.0-or-later
"""Pores, Rognon et al. section 7.3 (figure 12 e-f): areas of the connected
void regions of a pixel map (pixel d/20), periodic across the sheared
boundaries; G(S), the fraction of the void area in pores larger than S,
G ~ exp(-S/S_p), and ell_p = sqrt(S_p)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .io import Frame
from .stats import NBLOCKS, exp_scale_through_origin, frame_blocks, mean_error
from .tessellation import fold, periodic_images

#: pixel size of the pore maps (section 7.3: d/20)
PORE_PIXEL = 1.0 / 20.0


def _rasterize(frame: Frame, pixel: float) -> tuple[np.ndarray, float, float]:
    """Boolean map solid[iy, ix] (pixel centre inside a grain or an image
    of it) on the rectangle [xlo, xlo+lx) x [ylo, ylo+ly); (map, dx, dy)."""
    box = frame.box
    nx = int(math.ceil(box.lx / pixel - 1e-9))
    ny = int(math.ceil(box.ly / pixel - 1e-9))
    dx, dy = box.lx / nx, box.ly / ny
    r = np.asarray(frame.radius, float)
    x, y = fold(box, frame.x, frame.y)
    X, Y, owner, _ = periodic_images(box, x, y, float(r.max()) + max(dx, dy))
    R = r[owner]
    fx = (X - box.xlo) / dx - 0.5             # continuous pixel coordinates
    fy = (Y - box.ylo) / dy - 0.5
    ix0 = np.ceil(fx - R / dx).astype(np.int64)
    iy0 = np.ceil(fy - R / dy).astype(np.int64)
    kx = int(math.ceil(2 * r.max() / dx)) + 2
    ky = int(math.ceil(2 * r.max() / dy)) + 2
    solid = np.zeros((ny, nx), dtype=bool)
    ox, oy = np.arange(kx), np.arange(ky)
    chunk = max(1, 2_000_000 // (kx * ky))
    for s in range(0, len(X), chunk):
        sl = slice(s, s + chunk)
        ix = ix0[sl, None] + ox[None, :]
        iy = iy0[sl, None] + oy[None, :]
        ddx = ((ix - fx[sl, None]) * dx) ** 2
        ddy = ((iy - fy[sl, None]) * dy) ** 2
        inside = ddy[:, :, None] + ddx[:, None, :] <= (R[sl] ** 2)[:, None, None]
        inside &= ((iy >= 0) & (iy < ny))[:, :, None] & ((ix >= 0) & (ix < nx))[:, None, :]
        g, a, b = np.nonzero(inside)
        solid[iy[g, a], ix[g, b]] = True
    return solid, dx, dy


def pore_areas(frame: Frame, pixel: float = PORE_PIXEL, return_labels: bool = False):
    """Areas of the pores (connected voids) of a frame, section 7.3.

    The box is discretised in square-ish pixels of side <= ``pixel`` (the
    paper: d/20); a pixel is solid if its centre lies inside a grain (or a
    periodic image).  Void pixels are grouped into 4-connected components
    (the invasion algorithm), joined across the periodic boundaries: across
    x in the same row, across y with the Lees-Edwards shift of the tilt (the
    pixel above the top row at x is the bottom-row pixel holding x - xy).  A
    void spanning the periodic box counts as one pore.

    Returns
    -------
    numpy.ndarray
        Area of every pore (d^2), pixel count times pixel area; they sum to
        the void area of the pixel map.
    (numpy.ndarray, numpy.ndarray)
        (areas, labels) with ``return_labels``: labels[iy, ix] = pore index
        into areas, -1 on solid pixels.
    """
    from scipy import ndimage
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    box = frame.box
    solid, dx, dy = _rasterize(frame, pixel)
    ny, nx = solid.shape
    void = ~solid
    lab, nlab = ndimage.label(void)            # 4-connectivity
    a_list = [lab[:, -1]]
    b_list = [lab[:, 0]]
    if box.periodic_y:
        shift = box.xy / dx
        c = np.arange(nx)
        up = np.floor(c + 0.5 - shift).astype(np.int64) % nx       # top c -> bottom
        down = np.floor(c + 0.5 + shift).astype(np.int64) % nx     # bottom c -> top
        a_list += [lab[-1, :], lab[0, :]]
        b_list += [lab[0, up], lab[-1, down]]
    a = np.concatenate(a_list)
    b = np.concatenate(b_list)
    link = (a > 0) & (b > 0)
    graph = coo_matrix((np.ones(int(link.sum())), (a[link], b[link])), shape=(nlab + 1, nlab + 1))
    _, comp = connected_components(graph, directed=False)
    counts = np.bincount(comp[lab[void]], minlength=comp.max() + 1)
    used = np.nonzero(counts)[0]
    areas = counts[used] * dx * dy
    if not return_labels:
        return areas
    index = np.full(comp.max() + 1, -1, dtype=np.int64)
    index[used] = np.arange(len(used))
    labels = np.where(void, index[comp[lab]], -1)
    return areas, labels


@dataclass
class PoreStatistics:
    """G(S) and ell_p (figure 12 e-f)."""
    S: np.ndarray            #: pore areas, ascending (pooled frames)
    G: np.ndarray            #: fraction of void area in pores of area >= S
    S_p: float               #: G(S) ~ exp(-S/S_p), fit of ln G through 0
    S_p_err: float
    ell_p: float             #: sqrt(S_p)
    ell_p_err: float
    S_p_moment: float        #: sum S^2 / sum S (= S_p for an exact exponential G)
    void_fraction: float     #: mean void area / box area of the pixel maps
    n_pores: int
    n_frames: int
    gmin: float = 0.01


def _G_curve(areas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    S = np.sort(np.asarray(areas, float))
    tail = np.cumsum(S[::-1])[::-1]           # area in pores >= S_k
    return S, tail / tail[0] if len(S) else tail


def _fit_Sp(areas: np.ndarray, gmin: float) -> float:
    if len(areas) == 0:
        return float("nan")
    S, G = _G_curve(areas)
    # G just above S_k (pores > S_k), the right-continuous survival function
    Gr = np.append(G[1:], 0.0)
    Gm = 0.5 * (G + Gr)                        # mid-step value
    ok = Gm >= gmin
    return exp_scale_through_origin(S[ok], Gm[ok])


def pore_size_distribution(areas_per_frame: Sequence[np.ndarray], gmin: float = 0.01,
                           nblocks: int = NBLOCKS,
                           box_areas: Sequence[float] | None = None) -> PoreStatistics:
    """G(S) = proportion of the void space belonging to pores of area larger
    than S (section 7.3), and its scale S_p, ell_p = sqrt(S_p).

    G is area-weighted (a fraction of void area, not of the number of
    pores).  S_p comes from a least-squares fit of ln G = -S/S_p (G(0) = 1)
    over the steps of G (mid-step values) with G >= ``gmin``, pooled over
    frames.

    Returns
    -------
    PoreStatistics
        S (ascending pore areas), G, S_p, ell_p with standard errors over
        blocks of frames, the moment estimate sum S^2/sum S, the void fraction
        (if ``box_areas`` are given).
    """
    per = [np.asarray(a, float) for a in areas_per_frame]
    pooled = np.concatenate(per) if per else np.zeros(0)
    S, G = _G_curve(pooled)
    Sp = _fit_Sp(pooled, gmin)
    blocks = frame_blocks(len(per), nblocks)
    Spb = [_fit_Sp(np.concatenate([per[k] for k in b]), gmin) for b in blocks]
    ellb = [math.sqrt(s) if s > 0 else np.nan for s in Spb]
    void = float("nan")
    if box_areas is not None:
        void = float(np.mean([a.sum() / A for a, A in zip(per, box_areas)]))
    moment = float(np.sum(pooled ** 2) / np.sum(pooled)) if len(pooled) else float("nan")
    return PoreStatistics(S, G, Sp, mean_error(Spb), math.sqrt(Sp) if Sp > 0 else float("nan"),
                          mean_error(ellb), moment, void, len(pooled), len(per), gmin)
