# SPDX-License-Identifier: GPL-2.0-or-later
"""Persistence of contacts, Rognon et al. section 7.4 (figure 12 g-h): the
proportion P(eps) of the contacts present at t still unbroken at t + T,
eps = gdot T, P ~ exp(-eps/eps_p); and the coordination number Z (section
7.1, figure 11).

Three estimates of P(eps) and eps_p from a contact dump:

- :func:`age_persistence` (the default of the analysis): in a steady flow
  the age t - birth of a contact present at t has the distribution of its
  remaining life (a present contact of lifetime L is at a uniformly
  distributed point of it, so age and remaining life are exchangeable), so
  P(eps) is the fraction of the present contacts older than eps.  The birth
  column of compute contact/local gives every age to the step, so P(eps) is
  resolved at any frame cadence (eta = 0: eps_p ~ 0.05 against frames 0.1
  apart in strain).
- :func:`contact_persistence`: the same P from following the contacts from
  frame to frame (lags of whole frame intervals); a cross-check where the
  frames resolve eps_p.
- the exponential-lifetime estimate ``eps_p_mle`` of :func:`contact_lifetimes`,
  from the exposure between the first and the last sighting: it needs
  frames much closer than the lifetimes (a contact seen once counts half a
  frame interval, so with sparse frames eps_p_mle is half the frame
  interval whatever the flow: 0.05 for frames 0.1 apart in strain).

The mean age of the present contacts (the integral of P) is a fourth,
model-free scale, equal to eps_p when P is exponential.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .io import Contacts
from .stats import NBLOCKS, exp_scale_through_origin, frame_blocks, leading_run, mean_error


@dataclass
class ContactPersistence:
    """P(eps) and eps_p (figure 12 g-h)."""
    eps: np.ndarray          #: strain lags gdot * T (multiples of the frame interval)
    P: np.ndarray            #: fraction of the contacts present at t unbroken at t + T
    P_err: np.ndarray        #: standard error over blocks of reference frames
    n_ref: np.ndarray        #: contacts (reference observations) entering each lag
    eps_p: float             #: P ~ exp(-eps/eps_p), fit of ln P through 0
    eps_p_err: float
    eps_p_mle: float         #: exponential estimate from the lifetimes (contact_lifetimes)
    fit_max: float           #: largest lag of the fit
    n_contacts: int          #: distinct contacts (id pair and birth)
    n_frames: int


@dataclass
class AgePersistence:
    """P(eps) from the ages of the contacts present in each frame."""
    eps: np.ndarray          #: strain grid (0 ... beyond the age with P = pmin)
    P: np.ndarray            #: fraction of the present contacts older than eps
    P_err: np.ndarray        #: standard error over blocks of frames
    eps_p: float             #: P ~ exp(-eps/eps_p), fit of ln P through 0
    eps_p_err: float
    fit_max: float           #: largest eps of the fit
    mean_age: float          #: mean age of the present contacts = integral of P (= eps_p if exponential)
    mean_age_err: float
    n_observations: int      #: contacts x frames
    n_frames: int


@dataclass
class ContactLifetimes:
    """Per distinct contact (id pair, birth): observation record."""
    id1: np.ndarray
    id2: np.ndarray
    birth: np.ndarray        #: step of formation
    first: np.ndarray        #: first step seen
    last: np.ndarray         #: last step seen
    alive_at_end: np.ndarray  #: seen in the last frame (lifetime censored)
    born_before: np.ndarray  #: formed before the first frame (left-truncated)
    lifetime: np.ndarray     #: last - birth, + half a frame interval if it broke (steps)
    frame_interval: int
    eps_p_mle: float = float("nan")   #: gdot dt <exposure> per observed break


def _contact_table(contact_frames: Iterable[Contacts]):
    """Keys of all observations: codes (distinct contacts), frame index, steps."""
    rows, fidx, steps = [], [], []
    for k, c in enumerate(contact_frames):
        if steps and c.step == steps[-1]:
            continue                           # repeated frame
        a = np.minimum(c.id1, c.id2)
        b = np.maximum(c.id1, c.id2)
        rows.append(np.column_stack([a, b, c.birth]).astype(np.int64))
        fidx.append(np.full(len(a), len(steps), dtype=np.int64))
        steps.append(int(c.step))
    if not steps:
        raise ValueError("no contact frames")
    rows = np.concatenate(rows) if rows else np.zeros((0, 3), np.int64)
    fidx = np.concatenate(fidx)
    keys, code = np.unique(rows, axis=0, return_inverse=True)
    return keys, code.ravel(), fidx, np.asarray(steps, dtype=np.int64)


def _frame_interval(steps: np.ndarray) -> int:
    if len(steps) < 2:
        raise ValueError("contact persistence needs at least two frames")
    d = np.diff(steps)
    if np.any(d != d[0]) or d[0] <= 0:
        raise ValueError("contact frames must be equally spaced in steps")
    return int(d[0])


def _lifetimes(keys, code, fidx, steps, dt: float, gdot: float) -> ContactLifetimes:
    nf = len(steps)
    every = _frame_interval(steps)
    ncon = len(keys)
    first = np.full(ncon, nf, dtype=np.int64)
    last = np.full(ncon, -1, dtype=np.int64)
    np.minimum.at(first, code, fidx)
    np.maximum.at(last, code, fidx)
    alive = last == nf - 1
    birth = keys[:, 2]
    life = steps[last] - birth + np.where(alive, 0.0, 0.5 * every)
    # memoryless estimate: exposure from the first sighting (contacts born and
    # broken between two frames are never seen) to the break (mid-interval)
    exposure = steps[last] - steps[first] + np.where(alive, 0.0, 0.5 * every)
    breaks = int((~alive).sum())
    mle = gdot * dt * exposure.sum() / breaks if breaks else float("nan")
    return ContactLifetimes(keys[:, 0], keys[:, 1], birth, steps[first], steps[last], alive,
                            birth < steps[0], life, every, float(mle))


def contact_lifetimes(contact_frames: Iterable[Contacts], dt: float = 1.0,
                      gdot: float = 1.0) -> ContactLifetimes:
    """Lifetimes of the distinct contacts of a contact dump.

    A contact is the triple (smaller id, larger id, birth step): a pair that
    breaks and forms again, even between two frames, is a new contact.  Its
    age at step s is s - birth; its lifetime is taken from the last frame it
    is seen in, plus half a frame interval if it broke before the last frame.
    Contacts still present in the last frame are flagged ``alive_at_end``
    (their lifetime is a lower bound), contacts seen once are kept.

    Returns
    -------
    ContactLifetimes
        Per-contact arrays, and ``eps_p_mle`` = gdot dt x (observed exposure
        from first sighting) / (number of observed breaks), the maximum
        likelihood strain scale of exponential lifetimes with censoring,
        when the frames are much closer than the lifetimes (otherwise about
        half the frame interval, module docstring).
    """
    keys, code, fidx, steps = _contact_table(contact_frames)
    return _lifetimes(keys, code, fidx, steps, dt, gdot)


def _persistence_curve(L: np.ndarray, f: np.ndarray, nf: int, kmax: int):
    """num(k) = observations surviving k frames, den(k) = observations
    with k frames left (f <= nf-1-k)."""
    num = np.bincount(L, minlength=nf)[::-1].cumsum()[::-1][:kmax + 1].astype(float)
    per_frame = np.bincount(f, minlength=nf)
    den = np.cumsum(per_frame)[::-1][:kmax + 1].astype(float)
    return num, den


def contact_persistence(contact_frames: Iterable[Contacts], dt: float, gdot: float,
                        pmin: float = 0.05, max_lag_fraction: float = 0.5,
                        nblocks: int = NBLOCKS) -> ContactPersistence:
    """Persistence of contacts P(eps), section 7.4.

    Starting from the contacts present at a frame t, P(T) is the proportion
    still unbroken at t + T (same id pair and same birth step), averaged over
    all reference frames t with t + T inside the record; eps = gdot T,
    T = lag x frame interval x dt.  A contact present at two frames with the
    same birth was present in between, so a contact seen at frame f and last
    seen at frame l survives the lags k <= l - f.

    eps_p comes from a least-squares fit of ln P = -eps/eps_p (P(0) = 1) over
    the lags with P >= ``pmin`` and at most ``max_lag_fraction`` of the
    record.  ``eps_p_mle`` is the exponential-lifetime estimate of
    :func:`contact_lifetimes` (equal for exponential lifetimes).

    Parameters
    ----------
    contact_frames : iterable of Contacts
        Equally spaced frames (repeated steps are dropped).
    dt : float
        Time step (summary.json "timestep").
    gdot : float
        Shear rate (the decks: gdot = I).

    Returns
    -------
    ContactPersistence
        eps, P, P_err (blocks of reference frames), eps_p, eps_p_err.
    """
    keys, code, fidx, steps = _contact_table(contact_frames)
    life = _lifetimes(keys, code, fidx, steps, dt, gdot)
    nf = len(steps)
    every = life.frame_interval
    last = np.full(len(keys), -1, dtype=np.int64)
    np.maximum.at(last, code, fidx)
    L = last[code] - fidx                      # frames survived after each observation
    kmax = max(1, int(math.floor(max_lag_fraction * (nf - 1))))
    num, den = _persistence_curve(L, fidx, nf, kmax)
    with np.errstate(invalid="ignore", divide="ignore"):
        P = num / den
    eps = gdot * dt * every * np.arange(kmax + 1)
    fit = leading_run(np.isfinite(P) & (P >= pmin))
    eps_p = exp_scale_through_origin(eps[fit], P[fit])
    # blocks of reference frames
    Pb, epsb = [], []
    for b in frame_blocks(nf, nblocks):
        sel = (fidx >= b[0]) & (fidx <= b[-1])
        nb_, db_ = _persistence_curve(L[sel], fidx[sel], nf, kmax)
        with np.errstate(invalid="ignore", divide="ignore"):
            p = np.where(db_ > 0, nb_ / np.where(db_ > 0, db_, 1), np.nan)
        Pb.append(p)
        use = fit & np.isfinite(p)
        epsb.append(exp_scale_through_origin(eps[use], p[use]) if use.sum() > 1 else np.nan)
    Pb = np.asarray(Pb)
    P_err = mean_error(Pb)
    fit_max = float(eps[fit].max()) if fit.any() else float("nan")
    return ContactPersistence(eps, P, P_err, den, eps_p, mean_error(epsb), life.eps_p_mle,
                              fit_max, len(keys), nf)


def contact_ages(contact_frames: Iterable[Contacts], dt: float, gdot: float) -> list[np.ndarray]:
    """Ages gdot dt (step - birth) in strain of the contacts of each frame
    (repeated frames dropped)."""
    ages, last = [], None
    for c in contact_frames:
        if c.step == last:
            continue
        last = c.step
        ages.append(gdot * dt * (c.step - np.asarray(c.birth, dtype=float)))
    if not ages:
        raise ValueError("no contact frames")
    if any(np.any(a < 0) for a in ages):
        raise ValueError("contact births after the frame's step: the dump's birth column "
                         "does not count in this run's steps")
    return ages


def _older_than(ages: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """Fraction of ``ages`` >= each eps (1 at eps = 0: a contact born at the
    frame's step is present)."""
    s = np.sort(ages)
    return 1.0 - np.searchsorted(s, eps, side="left") / max(len(s), 1)


def age_persistence(contact_frames: Iterable[Contacts], dt: float, gdot: float,
                    pmin: float = 0.05, npoints: int = 100,
                    nblocks: int = NBLOCKS) -> AgePersistence:
    """Persistence of contacts P(eps) (section 7.4) from the contacts' ages.

    P(eps) = fraction of the contacts present in a frame whose age
    gdot dt (step - birth) exceeds eps, over all frames: in a steady state
    the proportion of the contacts present at t still unbroken at t + T
    (module docstring).  eps_p from a least-squares fit of ln P = -eps/eps_p
    through the origin over the grid points with P >= ``pmin``; its error
    from ``nblocks`` blocks of frames.

    Parameters
    ----------
    contact_frames : iterable of Contacts
        Frames of a steady flow, at any cadence.
    dt, gdot : float
        Time step and shear rate (summary.json "timestep", "gdot" or "I").
    pmin : float
        Smallest P of the fit.
    npoints : int
        Points of the eps grid, 0 to the age that a fraction pmin/2 exceeds.
    """
    ages = contact_ages(contact_frames, dt, gdot)
    everything = np.concatenate(ages)
    if everything.size == 0:
        raise ValueError("no contacts in the contact frames")
    top = float(np.quantile(everything, 1.0 - 0.5 * pmin))
    eps = np.linspace(0.0, top if top > 0 else 1.0, npoints + 1)
    P = _older_than(everything, eps)
    fit = leading_run(P >= pmin)
    eps_p = exp_scale_through_origin(eps[fit], P[fit])
    Pb, epsb, meanb = [], [], []
    for b in frame_blocks(len(ages), nblocks):
        block = np.concatenate([ages[k] for k in b])
        p = _older_than(block, eps)
        Pb.append(p)
        epsb.append(exp_scale_through_origin(eps[fit], p[fit]))
        meanb.append(block.mean() if block.size else np.nan)
    fit_max = float(eps[fit].max()) if fit.any() else float("nan")
    return AgePersistence(eps, P, mean_error(np.asarray(Pb)), eps_p, mean_error(epsb), fit_max,
                          float(everything.mean()), mean_error(meanb), int(everything.size),
                          len(ages))


def coordination_number(contact_frames: Iterable[Contacts], n_grains: int) -> np.ndarray:
    """Coordination number Z = 2 N_contacts / N_grains of every frame (section 7.1).

    Returns
    -------
    numpy.ndarray
        Z per contact frame (no rattler exclusion, as the decks' summary).
    """
    return np.array([2.0 * len(c) / n_grains for c in contact_frames])
