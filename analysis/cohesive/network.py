# SPDX-License-Identifier: GPL-2.0-or-later
"""The contact network of a shear run and its link to the macroscopic friction
(Rognon et al., section 8; stress of eq. 5.1; stiffness number of eq. 4.4).

Conventions (those of compute contact/local, docs/compute_contact_local.md):
a contact row (i = ``id1``, j = ``id2``) has the branch vector
b = r_j - r_i (nearest image), n = b/|b|, t = (-n_y, n_x), and the force
exerted by i on j is F = N n + T t with N = Ne + Nv + Na (> 0 repulsive).
Swapping i and j flips b, n and t and keeps N and T, so nothing below depends
on the order of a pair.

Stress, eq. (5.1): Sigma = (1/(L H)) Sym(sum_contacts F (x) b).  With F on j
by i and b = r_j - r_i, F.b = N |b| > 0 for a repulsive contact, so Sigma is
the compressive-positive stress of LAMMPS's ``compute pressure`` (the deck's
``c_stress``): pressure P = (Sxx + Syy)/2 > 0, and in the deck's shear
(v_x increasing with y) the shear stress is S = -Sigma_xy > 0, mu* = S/P
(the deck's ``Scell = -c_stress[4]``).

Eq. (8.1).  With phi the orientation of b in [0, pi) counted counterclockwise
from the flow direction x, Sigma_xy = (1/2A) sum |b| (N sin 2phi + T cos 2phi)
and P = (1/2A) sum |b| N, hence

    mu* = - int_0^pi zeta_N(phi) sin 2phi dphi - int_0^pi zeta_T(phi) cos 2phi dphi,

zeta_N (zeta_T) = orientation distribution zeta(phi) times the mean normal
(tangential) force in direction phi, divided by the mean normal force.  The
paper prints ``+ int zeta_T cos 2phi``: its T is minus the T of this project
(on the real dumps -int zeta_T cos 2phi with this project's T is positive,
friction resisting the shear, and the sum reproduces S/P).  The paper
normalises by the plain mean force <N>; the identity with eq. (5.1) is exact
only with the branch length in the force intensities (``weight="branch"``:
|b| N / <|b|>, |b| T / <|b|>).  The two agree for rigid grains, but with soft
cohesive contacts the overlap h = O(h* d) makes |b| and N correlated, and
<N> is a small difference of large attractive and repulsive forces: at
eta = 30, h0 = 1e-3 (h* = 0.12) the plain-force version gives 2.4 against
S/P = 3.9; at eta = 3, h0 = 1e-3 they agree to 1 %.  ``weight="force"``,
the default, gives the paper's literal definition; :func:`analyze` returns
both.

The integrals of eq. (8.1) see only the second harmonic of zeta_N and zeta_T,
which is exactly a sum over the contacts: they are evaluated from the
contacts, with no binning error; the histograms are for the figures (and
their integral is returned as ``*_binned``).  The paper (section 8.3) does not
fit the distributions; :func:`angular_distributions` also returns the usual
second-harmonic (Fourier) forms, zeta(phi) = (1 + a cos 2(phi - theta))/pi,
whose coefficients are those contact sums (so they reproduce eq. (8.1)
exactly): mu*_N = -(a_N/2) sin 2 theta_N, mu*_T = -(a_T/2) cos 2 theta_T, and
the fabric part of mu*_N, -(a_c/2) sin 2 theta_c = -<sin 2phi>.

Units of the decks: d = 1 (mean diameter), P = 1, so N_c = eta and
k_n = 1/h0 (inputs/lib/params.in).

Figures (:func:`make_figures`, ``network RUN_DIR``) carry the numbers of the
paper's section 8 figures: 14 (normal forces), 16 (angular distributions),
17 (mu* from eq. 8.1).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence, Union

import numpy as np

from . import io as cio
from .onepass import RunAnalysis, RunReader
from . import runcheck
from .runcheck import SUMMARY_KEYS

#: the checks of a whole run directory (moved to :mod:`cohesive.runcheck`)
check_run = runcheck.check_run
from .stats import block_error

#: imposed pressure and mean diameter of the decks (inputs/lib/params.in)
P_DECK = 1.0
D_DECK = 1.0

ContactFrames = Union[cio.Contacts, Iterable[cio.Contacts]]


# ---------------------------------------------------------------- helpers

def _frames(contact_frames: ContactFrames) -> list[cio.Contacts]:
    """One Contacts or an iterable of them -> list."""
    if isinstance(contact_frames, cio.Contacts):
        return [contact_frames]
    return list(contact_frames)


def _branch(c: cio.Contacts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|b|, n_x, n_y of the contacts of one frame."""
    bx = np.asarray(c.bx, float)
    by = np.asarray(c.by, float)
    length = np.hypot(bx, by)
    if np.any(length <= 0):
        raise ValueError(f"contacts of step {c.step}: zero-length branch vector")
    return length, bx / length, by / length


def orientation(bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Contact direction phi in [0, pi), counterclockwise from x (section 8.3)."""
    phi = np.mod(np.arctan2(by, bx), np.pi)
    return np.where(phi >= np.pi, 0.0, phi)   # mod can round up to pi


@dataclass
class _Pool:
    """Contacts of several frames, concatenated; ``frame`` = index of the frame."""
    frame: np.ndarray
    length: np.ndarray
    phi: np.ndarray
    Ne: np.ndarray
    Nv: np.ndarray
    Na: np.ndarray
    T: np.ndarray
    sliding: np.ndarray
    nframes: int

    @property
    def N(self) -> np.ndarray:
        return self.Ne + self.Nv + self.Na


def _pool(frames: Sequence[cio.Contacts]) -> _Pool:
    if not frames:
        raise ValueError("no contact frames")
    parts = {k: [] for k in ("frame", "length", "phi", "Ne", "Nv", "Na", "T", "sliding")}
    for k, c in enumerate(frames):
        length, _, _ = _branch(c)
        parts["frame"].append(np.full(len(c), k, dtype=np.int64))
        parts["length"].append(length)
        parts["phi"].append(orientation(c.bx, c.by))
        for name in ("Ne", "Nv", "Na", "T"):
            parts[name].append(np.asarray(getattr(c, name), float))
        parts["sliding"].append(np.asarray(c.sliding, bool))
    return _Pool(nframes=len(frames), **{k: np.concatenate(v) for k, v in parts.items()})


# ---------------------------------------------------------------- stress, eq. (5.1)

def stress_from_contacts(contacts: cio.Contacts, area: float | None = None) -> np.ndarray:
    """Contact stress tensor of eq. (5.1), Sigma = Sym(sum F (x) b) / area.

    ``contacts``: one frame; ``area``: L H (default: the frame's box area).
    Returns the symmetric 2x2 array [[Sxx, Sxy], [Sxy, Syy]], compressive
    positive (P = (Sxx + Syy)/2 > 0 for repulsive contacts, shear stress
    S = -Sxy; see the module docstring)."""
    if area is None:
        area = contacts.box.area
    if not area > 0:
        raise ValueError(f"area must be > 0, got {area}")
    if len(contacts) == 0:
        return np.zeros((2, 2))
    _, nx, ny = _branch(contacts)
    N = contacts.N
    T = np.asarray(contacts.T, float)
    F = np.stack([N * nx - T * ny, N * ny + T * nx], axis=1)   # N n + T t
    b = np.stack([contacts.bx, contacts.by], axis=1)
    M = F.T @ b                                                   # sum F_a b_b
    return 0.5 * (M + M.T) / area


def pressure_shear(sigma: np.ndarray) -> tuple[float, float]:
    """(P, S) = ((Sxx + Syy)/2, -Sxy) of a stress from :func:`stress_from_contacts`."""
    return 0.5 * (sigma[0, 0] + sigma[1, 1]), -sigma[0, 1]


def mu_star_direct(contact_frames: ContactFrames) -> dict:
    """mu* = <S>/<P> from eq. (5.1) over frames (the deck's block mu* is also a
    ratio of time averages).

    Returns a dict: ``mu_star``, ``mu_star_err`` (blocked standard error),
    ``P``, ``S`` (time averages), ``P_frames``, ``S_frames`` (arrays)."""
    frames = _frames(contact_frames)
    if not frames:
        raise ValueError("no contact frames")
    PS = np.array([pressure_shear(stress_from_contacts(c)) for c in frames])
    P, S = PS[:, 0], PS[:, 1]
    if P.sum() == 0:
        raise ValueError("zero contact pressure: no contacts?")
    return {"mu_star": float(S.sum() / P.sum()), "mu_star_err": block_error(S, P),
            "P": float(P.mean()), "S": float(S.mean()), "P_frames": P, "S_frames": S}


# ---------------------------------------------------------------- section 8.1

def normal_force_distribution(contact_frames: ContactFrames, Nc: float, bins: int = 50,
                              range: tuple[float, float] | None = None,
                              include_viscous: bool = False) -> dict:
    """Distribution of the normal forces N/N_c (Fig. 14a) and its standard
    deviation (Fig. 14b).

    N = Ne + Na as in section 8.1 (the static part; ``include_viscous`` adds
    Nv).  The scale is N_c if ``Nc > 0``, else the mean normal force <N>
    (cohesionless runs).  In the static limit N/N_c >= -1.

    Returns a dict: ``edges``, ``centers``, ``pdf`` (density, integrates to 1
    over the histogram range), ``std`` (standard deviation of N/scale over all
    contacts), ``std_frames`` (per frame), ``std_err`` (blocked standard error),
    ``mean``, ``min``, ``max`` (of N/scale), ``scale``, ``scale_name``
    ("Nc" or "<N>"), ``count`` (contacts)."""
    frames = _frames(contact_frames)
    pool = _pool(frames)
    N = pool.Ne + pool.Na + (pool.Nv if include_viscous else 0.0)
    if len(N) == 0:
        raise ValueError("no contacts")
    if Nc > 0:
        scale, name = float(Nc), "Nc"
    else:
        scale, name = float(N.mean()), "<N>"
        if scale == 0:
            raise ValueError("mean normal force is 0: no scale for N")
    x = N / scale
    pdf, edges = np.histogram(x, bins=bins, range=range, density=True)
    cnt = np.bincount(pool.frame, minlength=pool.nframes).astype(float)
    s1 = np.bincount(pool.frame, x, minlength=pool.nframes)
    s2 = np.bincount(pool.frame, x * x, minlength=pool.nframes)
    with np.errstate(invalid="ignore", divide="ignore"):
        std_frames = np.sqrt(np.maximum(s2 / cnt - (s1 / cnt) ** 2, 0.0))
    ok = cnt > 0
    return {"edges": edges, "centers": 0.5 * (edges[1:] + edges[:-1]), "pdf": pdf,
            "std": float(x.std()), "std_frames": std_frames,
            "std_err": block_error(std_frames[ok]), "mean": float(x.mean()),
            "min": float(x.min()), "max": float(x.max()), "scale": scale,
            "scale_name": name, "count": int(len(x))}


# ---------------------------------------------------------------- section 8.3

def _harmonic(values: np.ndarray, phi: np.ndarray, norm: float) -> tuple[float, float]:
    """(a, theta) with sum(values e^{2i phi})/(n norm) = (a/2) e^{2i theta}."""
    z = 2.0 * np.mean(values * np.exp(2j * phi)) / norm
    return float(abs(z)), float(np.mod(np.angle(z) / 2.0, np.pi))


def angular_distributions(contact_frames: ContactFrames, nbins: int = 36,
                          weight: str = "force") -> dict:
    """Angular distributions of contacts and forces, and eq. (8.1).

    ``nbins`` bins of phi over [0, pi); ``weight``: "force" (plain N and T,
    the paper's literal definition, the default) or "branch" (force
    intensities |b| N/<|b|>, |b| T/<|b|>: eq. (8.1) then equals eq. (5.1)
    exactly); see the module docstring.

    Returns a dict of arrays over the bins: ``edges``, ``centers``, ``zeta``
    (orientation density, integrates to 1 over [0, pi)), ``mean_N``,
    ``mean_T`` (mean normal and tangential force of the contacts in the bin,
    NaN if empty; plain forces), ``zeta_N``, ``zeta_T`` (the paper's zeta_N,
    zeta_T: zeta times the mean intensity in the bin over the mean normal
    intensity), ``zeta_fit``, ``zeta_N_fit``, ``zeta_T_fit`` (second-harmonic
    forms at the centers); and scalars: ``mu_star_normal`` =
    -int zeta_N sin 2phi, ``mu_star_tangential`` = -int zeta_T cos 2phi,
    ``mu_star`` (their sum), ``mu_star_fabric`` = -<sin 2phi> (normal part with
    the contact orientations only, uniform forces) and
    ``mu_star_normal_force`` (= mu_star_normal - mu_star_fabric, the part of
    the normal force anisotropy), ``mu_star_normal_binned``,
    ``mu_star_tangential_binned`` (the same integrals of the histograms),
    the anisotropies ``a_c``, ``theta_c`` (fabric), ``a_N``, ``theta_N``,
    ``a_T``, ``theta_T`` (thetas in radians), ``mean_intensity`` (the
    normalisation), ``count``, ``weight``."""
    if weight not in ("branch", "force"):
        raise ValueError(f"weight must be 'branch' or 'force', got {weight!r}")
    if nbins < 1:
        raise ValueError("nbins must be >= 1")
    pool = _pool(_frames(contact_frames))
    n = len(pool.phi)
    if n == 0:
        raise ValueError("no contacts")
    N, T, phi = pool.N, pool.T, pool.phi
    w = pool.length / pool.length.mean() if weight == "branch" else np.ones(n)
    fN, fT = w * N, w * T
    norm = float(fN.mean())
    if norm == 0:
        raise ValueError("mean normal force is 0: zeta_N, zeta_T undefined")
    edges = np.linspace(0.0, np.pi, nbins + 1)
    width = np.diff(edges)
    k = np.minimum(np.searchsorted(edges, phi, side="right") - 1, nbins - 1)
    counts = np.bincount(k, minlength=nbins).astype(float)
    sumN = np.bincount(k, N, minlength=nbins)
    sumT = np.bincount(k, T, minlength=nbins)
    sum_fN = np.bincount(k, fN, minlength=nbins)
    sum_fT = np.bincount(k, fT, minlength=nbins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_N = np.where(counts > 0, sumN / counts, np.nan)
        mean_T = np.where(counts > 0, sumT / counts, np.nan)
    zeta = counts / (n * width)
    zeta_N = sum_fN / (n * norm * width)
    zeta_T = sum_fT / (n * norm * width)

    s2, c2 = np.sin(2 * phi), np.cos(2 * phi)
    mu_n = float(-np.mean(fN * s2) / norm)
    mu_t = float(-np.mean(fT * c2) / norm)
    mu_c = float(-np.mean(s2))
    # exact integrals of the piecewise-constant histograms
    int_s = 0.5 * (np.cos(2 * edges[:-1]) - np.cos(2 * edges[1:]))
    int_c = 0.5 * (np.sin(2 * edges[1:]) - np.sin(2 * edges[:-1]))
    a_c, th_c = _harmonic(np.ones(n), phi, 1.0)
    a_N, th_N = _harmonic(fN, phi, norm)
    a_T, th_T = _harmonic(fT, phi, norm)
    t0 = float(np.mean(fT) / norm)
    x = 0.5 * (edges[1:] + edges[:-1])
    return {
        "edges": edges, "centers": x, "zeta": zeta, "mean_N": mean_N, "mean_T": mean_T,
        "zeta_N": zeta_N, "zeta_T": zeta_T,
        "zeta_fit": (1 + a_c * np.cos(2 * (x - th_c))) / np.pi,
        "zeta_N_fit": (1 + a_N * np.cos(2 * (x - th_N))) / np.pi,
        "zeta_T_fit": (t0 + a_T * np.cos(2 * (x - th_T))) / np.pi,
        "mu_star_normal": mu_n, "mu_star_tangential": mu_t, "mu_star": mu_n + mu_t,
        "mu_star_fabric": mu_c, "mu_star_normal_force": mu_n - mu_c,
        "mu_star_normal_binned": float(-np.sum(zeta_N * int_s)),
        "mu_star_tangential_binned": float(-np.sum(zeta_T * int_c)),
        "a_c": a_c, "theta_c": th_c, "a_N": a_N, "theta_N": th_N, "a_T": a_T,
        "theta_T": th_T, "mean_intensity": norm, "count": n, "weight": weight,
    }


def _eq81_per_frame(pool: _Pool, weight: str) -> dict[str, np.ndarray]:
    """Per-frame sums behind eq. (8.1), for blocked errors."""
    w = pool.length / pool.length.mean() if weight == "branch" else np.ones(len(pool.phi))
    fN, fT = w * pool.N, w * pool.T
    nf = pool.nframes
    return {"den": np.bincount(pool.frame, fN, minlength=nf),
            "normal": np.bincount(pool.frame, -fN * np.sin(2 * pool.phi), minlength=nf),
            "tangential": np.bincount(pool.frame, -fT * np.cos(2 * pool.phi), minlength=nf)}


# ---------------------------------------------------------------- coordination, sliding, h*

def coordination(contacts: cio.Contacts, frame: cio.Frame | None = None,
                 flowing_type: int = 1, n_grains: int | None = None) -> float:
    """Coordination number Z = 2 (contacts between flowing grains) / (flowing grains).

    With ``frame`` (the atom frame of the same step) flowing grains are those
    of type ``flowing_type`` (walls are type 2) and contacts with a wall
    grain are left out; without it every contact counts and ``n_grains`` is
    required.  (The bi-periodic deck's v_Z = 2 c_contacts/count(all) is the
    same number; the walls deck divides all contacts by the flowing grains.)"""
    if frame is None:
        if not n_grains:
            raise ValueError("coordination: give the atom frame or n_grains")
        return 2.0 * len(contacts) / n_grains
    flowing = np.asarray(frame.types) == flowing_type
    nflow = int(flowing.sum())
    if nflow == 0:
        raise ValueError(f"coordination: no grains of type {flowing_type}")
    ids = np.asarray(frame.ids)
    i = np.searchsorted(ids, contacts.id1)
    j = np.searchsorted(ids, contacts.id2)
    bad = (i >= len(ids)) | (j >= len(ids))
    bad |= ids[np.minimum(i, len(ids) - 1)] != contacts.id1
    bad |= ids[np.minimum(j, len(ids) - 1)] != contacts.id2
    if np.any(bad):
        raise ValueError(f"contacts of step {contacts.step}: atom ids not in the atom frame")
    both = flowing[i] & flowing[j]
    return 2.0 * int(both.sum()) / nflow


def sliding_fraction(contact_frames: ContactFrames) -> float:
    """Fraction of contacts on the Coulomb bound |T| = mu Ne (Fig. 15b), over
    all contacts of the frames."""
    pool = _pool(_frames(contact_frames))
    if len(pool.sliding) == 0:
        raise ValueError("no contacts")
    return float(pool.sliding.mean())


def h_star_eq44(eta: float, h0: float) -> float:
    """Stiffness number of eq. (4.4): h*(eta) = h0* (1 + 2 eta + 2 sqrt(eta + eta^2)),
    the deflection/d of a contact of the static law carrying N = P d."""
    if eta < 0:
        raise ValueError("eta must be >= 0")
    return h0 * (1.0 + 2.0 * eta + 2.0 * math.sqrt(eta + eta * eta))


def stiffness_number(contact_frames: ContactFrames, kn: float, d: float = D_DECK) -> float:
    """Measured stiffness number h* = <h>/d, with h = Ne/kn over all contacts (section 4.3)."""
    pool = _pool(_frames(contact_frames))
    if len(pool.Ne) == 0:
        raise ValueError("no contacts")
    return float(pool.Ne.mean() / kn / d)


# ---------------------------------------------------------------- analysis of a run

def analyze(run_dir: str | Path, nbins: int = 36, bins: int = 50, weight: str = "force",
            progress: bool = False, keep_frames: bool = False) -> dict:
    """Section 8 analysis of a shear run directory (dumps + summary.json).

    Returns a JSON-ready dict: ``mu_star`` (direct, eq. 5.1, <S>/<P> over the
    dump frames), ``mu_star_normal``, ``mu_star_tangential``, ``mu_star_fabric``,
    ``mu_star_eq81`` (their sum; eq. 8.1 with ``weight``, by default the
    paper's plain forces), the same three with each weighting as
    ``*_force`` and ``*_branch``, ``sliding_fraction``,
    ``std_N_over_Nc`` (N = Ne + Na; over N/<N> if eta = 0), ``Z`` (contacts
    between flowing grains), ``h_star`` (<Ne>/kn/d) and ``h_star_eq44``, ``P``,
    ``S``, each ``*_err`` a blocked standard error over frames; ``summary``
    (the deck's mu_star, Z with errors), counts, parameters, and
    ``distributions`` (histograms of Figs. 14 and 16 as lists).  With
    ``keep_frames`` the per-frame series are included too.

    Made for the bi-periodic deck (inputs/shear.in): with walls
    (shear_walls.in) the stresses are those of the whole cell, wall layers
    included, not the deck's bulk mu*."""
    family = Network(RunReader(run_dir, summary_keys=SUMMARY_KEYS), nbins=nbins, bins=bins, weight=weight,
                     keep_frames=keep_frames, verbose=progress).run()
    return family.results.network


class Network(RunAnalysis):
    """Section 8 of a shear run in one pass: the contacts of every frame
    with the coordination and the mean diameter of the flowing grains;
    ``results.network`` holds what :func:`analyze` returns."""

    def __init__(self, reader: RunReader, nbins: int = 36, bins: int = 50,
                 weight: str = "force", keep_frames: bool = False, verbose: bool = False):
        super().__init__(reader, verbose=verbose)
        if weight not in ("branch", "force"):
            raise ValueError(f"weight must be 'branch' or 'force', got {weight!r}")
        self.nbins, self.bins, self.weight, self.keep_frames = nbins, bins, weight, keep_frames

    def _prepare(self):
        self._contacts, self._Z, self._dmean, self._nflow, self._steps = [], [], [], [], []

    def _single_frame(self):
        frame, c = self.frame, self.contacts
        flow = frame.types == 1
        if not flow.any():
            raise ValueError(f"{self.reader.atoms_path}: no flowing grains (type 1) at step "
                             f"{frame.step}")
        self._Z.append(coordination(c, frame))
        self._dmean.append(2.0 * frame.radius[flow].mean())
        self._nflow.append(int(flow.sum()))
        self._contacts.append(c)
        self._steps.append(frame.step)

    def _conclude(self):
        self.results.network = network_of_frames(
            self.reader.run_dir, self.reader.summary, self._contacts, np.array(self._Z),
            self._dmean, self._nflow, self._steps, self.nbins, self.bins, self.weight,
            self.keep_frames)


def network_of_frames(run_dir, summary: dict, contacts: list, Z: np.ndarray, dmean, nflow,
                      steps, nbins: int, bins: int, weight: str, keep_frames: bool) -> dict:
    """The numbers of :func:`analyze` from the contacts of the frames and
    the per-frame coordination, mean diameter and count of flowing grains."""
    eta, h0 = float(summary["eta"]), float(summary["h0"])
    Nc = eta * P_DECK * D_DECK
    kn = P_DECK / h0
    nframes = len(contacts)
    d = float(np.mean(dmean))

    direct = mu_star_direct(contacts)
    ang = angular_distributions(contacts, nbins=nbins, weight=weight)
    pool = _pool(contacts)
    per = _eq81_per_frame(pool, weight)
    # eq. (8.1) in both weightings (the paper's plain forces, and the branch
    # weighting that equals eq. (5.1) exactly): their gap is the measure of
    # the soft-contact correlation of |b| and N (module docstring)
    both = {}
    for w in ("force", "branch"):
        a_w = ang if w == weight else angular_distributions(contacts, nbins=nbins, weight=w)
        p_w = per if w == weight else _eq81_per_frame(pool, w)
        both.update({
            f"mu_star_eq81_{w}": a_w["mu_star"],
            f"mu_star_eq81_{w}_err": block_error(p_w["normal"] + p_w["tangential"], p_w["den"]),
            f"mu_star_normal_{w}": a_w["mu_star_normal"],
            f"mu_star_tangential_{w}": a_w["mu_star_tangential"]})
    dist = normal_force_distribution(contacts, Nc, bins=bins)
    cnt = np.bincount(pool.frame, minlength=nframes).astype(float)
    slide = np.bincount(pool.frame, pool.sliding.astype(float), minlength=nframes)
    hsum = np.bincount(pool.frame, pool.Ne / kn / d, minlength=nframes)
    P_f, S_f = direct["P_frames"], direct["S_frames"]
    out = {
        "run_dir": str(run_dir),
        "frames": nframes, "contacts": int(len(pool.phi)), "grains": int(np.mean(nflow)),
        "eta": eta, "h0": h0, "Nc": Nc, "kn": kn, "d": d, "weight": weight, "nbins": nbins,
        "mu_star": direct["mu_star"], "mu_star_err": direct["mu_star_err"],
        "P": direct["P"], "P_err": block_error(P_f), "S": direct["S"], "S_err": block_error(S_f),
        "mu_star_normal": ang["mu_star_normal"],
        "mu_star_normal_err": block_error(per["normal"], per["den"]),
        "mu_star_tangential": ang["mu_star_tangential"],
        "mu_star_tangential_err": block_error(per["tangential"], per["den"]),
        "mu_star_fabric": ang["mu_star_fabric"],
        "mu_star_eq81": ang["mu_star"],
        "mu_star_eq81_err": block_error(per["normal"] + per["tangential"], per["den"]),
        "mu_star_normal_fraction": ang["mu_star_normal"] / ang["mu_star"] if ang["mu_star"] else None,
        **both,
        "anisotropy": {k: ang[k] for k in ("a_c", "theta_c", "a_N", "theta_N", "a_T", "theta_T")},
        "sliding_fraction": float(slide.sum() / cnt.sum()) if cnt.sum() else 0.0,
        "sliding_fraction_err": block_error(slide, cnt) if cnt.sum() else float("nan"),
        "std_N_over_Nc": dist["std"], "std_N_over_Nc_err": dist["std_err"],
        "N_scale": dist["scale_name"],
        "Z": float(Z.mean()), "Z_err": block_error(Z),
        "h_star": float(hsum.sum() / cnt.sum()) if cnt.sum() else 0.0,
        "h_star_err": block_error(hsum, cnt) if cnt.sum() else float("nan"),
        "h_star_eq44": h_star_eq44(eta, h0),
        "summary": {k: summary[k] for k in ("mu_star", "mu_star_err", "Z", "Z_err", "nu")
                    if k in summary},
        "distributions": {
            "normal_force": {k: np.asarray(dist[k]).tolist() for k in ("edges", "pdf")},
            "angular": {k: np.asarray(ang[k]).tolist() for k in (
                "edges", "zeta", "mean_N", "mean_T", "zeta_N", "zeta_T",
                "zeta_fit", "zeta_N_fit", "zeta_T_fit")},
        },
    }
    if keep_frames:
        out["frames_series"] = {"step": list(steps), "P": P_f.tolist(),
                                "S": S_f.tolist(), "Z": Z.tolist(),
                                "std_N_over_Nc": dist["std_frames"].tolist()}
    return out


# ---------------------------------------------------------------- figures

def make_figures(result: dict, out_dir: str | Path) -> list[Path]:
    """PNG figures of an :func:`analyze` result, named after the paper's
    section 8 figures: fig14_normal_forces.png (distribution of N/N_c),
    fig16_angular_distributions.png (zeta, zeta_N, zeta_T and their second
    harmonics), fig17_mu_star_decomposition.png (eq. 8.1 vs eq. 5.1)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    label = f"eta = {result['eta']:g}, h0 = {result['h0']:g}"

    nf = result["distributions"]["normal_force"]
    edges = np.array(nf["edges"])
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.step(0.5 * (edges[1:] + edges[:-1]), nf["pdf"], where="mid")
    ax.set_yscale("log")
    scale = "N_c" if result["N_scale"] == "Nc" else "<N>"
    ax.set_xlabel(f"N/{scale}  (N = Ne + Na)")
    ax.set_ylabel("probability density")
    ax.set_title(f"Fig. 14a  {label}: std = {result['std_N_over_Nc']:.3g}")
    if result["N_scale"] == "Nc":
        ax.axvline(-1.0, color="0.5", ls=":", lw=1)
    fig.tight_layout()
    paths.append(out_dir / "fig14_normal_forces.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    an = result["distributions"]["angular"]
    e = np.array(an["edges"])
    x = np.degrees(0.5 * (e[1:] + e[:-1]))
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for ax, key, name in zip(axes, ("zeta", "zeta_N", "zeta_T"),
                             ("zeta(phi)", "zeta_N(phi)", "zeta_T(phi)")):
        ax.plot(x, an[key], "o", ms=3, label="histogram")
        ax.plot(x, an[key + "_fit"], "-", label="2nd harmonic")
        ax.axhline(0, color="0.7", lw=0.8)
        ax.set_xlabel("phi (degrees)")
        ax.set_title(name)
        ax.set_xlim(0, 180)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Fig. 16  {label} ({result['weight']} weights)", fontsize=10)
    fig.tight_layout()
    paths.append(out_dir / "fig16_angular_distributions.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 3.6))
    names = ["S/P (5.1)", "eq. 8.1", "mu*_N", "mu*_T", "fabric"]
    vals = [result["mu_star"], result["mu_star_eq81"], result["mu_star_normal"],
            result["mu_star_tangential"], result["mu_star_fabric"]]
    errs = [result["mu_star_err"], result["mu_star_eq81_err"], result["mu_star_normal_err"],
            result["mu_star_tangential_err"], 0.0]
    errs = [0.0 if (v is None or not math.isfinite(v)) else v for v in errs]
    ax.bar(names, vals, yerr=errs, color=["k", "0.4", "C0", "C1", "C2"], capsize=3)
    ax.set_ylabel("mu*")
    ax.set_title(f"Fig. 17  {label}")
    fig.tight_layout()
    paths.append(out_dir / "fig17_mu_star_decomposition.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths


# ---------------------------------------------------------------- command line

def _cmd_network(args: argparse.Namespace) -> int:
    for flag in ("nbins", "bins"):
        if getattr(args, flag) < 2:
            raise ValueError(f"--{flag} {getattr(args, flag)}: need at least 2")
    result = analyze(args.run_dir, nbins=args.nbins, bins=args.bins, weight=args.weight,
                     progress=not args.quiet)
    run_dir = Path(args.run_dir)
    out = run_dir / "network.json"
    cio.write_json(out, result, indent=2)
    written = [out]
    if not args.no_figures:
        written += make_figures(result, run_dir)
    print(f"mu* = {result['mu_star']:.4f} +/- {result['mu_star_err']:.4f} (eq. 5.1), "
          f"eq. 8.1: {result['mu_star_normal']:.4f} (N) + {result['mu_star_tangential']:.4f} (T)"
          f" = {result['mu_star_eq81']:.4f}")
    print(f"Z = {result['Z']:.3f}  sliding = {result['sliding_fraction']:.3f}  "
          f"std N/{result['N_scale']} = {result['std_N_over_Nc']:.3f}  "
          f"h* = {result['h_star']:.3g} (eq. 4.4: {result['h_star_eq44']:.3g})")
    for path in written:
        print(f"wrote {path}")
    return 0


def register_cli(subparsers) -> argparse.ArgumentParser:
    """Add ``network RUN_DIR`` to an argparse subparsers object: writes
    RUN_DIR/network.json and the fig14/fig16/fig17 PNGs."""
    from .clitools import add_run_dirs, add_subcommand, per_run
    p = add_subcommand(
        subparsers, "network", help="contact network of runs (section 8): network.json and figures")
    add_run_dirs(p)
    p.add_argument("--nbins", type=int, default=36, help="orientation bins over [0, pi)")
    p.add_argument("--bins", type=int, default=50, help="bins of the N/Nc histogram")
    p.add_argument("--weight", choices=("force", "branch"), default="force",
                   help="force intensities of eq. 8.1: plain forces (the paper's, default) or "
                        "branch-length weighted (equal to eq. 5.1 exactly); network.json "
                        "holds both as mu_star_eq81_force / mu_star_eq81_branch")
    p.add_argument("--no-figures", action="store_true", help="only network.json")
    p.add_argument("--no-progress", dest="quiet", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=per_run(_cmd_network))
    return p


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cohesive.network")
    register_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
