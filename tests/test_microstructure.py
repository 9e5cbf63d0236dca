# SPDX-License-Identifier: GPL-2.0-or-later
"""Microstructure indicators of section 7 (analysis/cohesive/microstructure.py):
radical tessellation on exact lattices and against a brute-force power
assignment, pores of a lattice with vacancies, correlation lengths of
synthetic random fields, contact persistence of synthetic exponential
lifetimes, and one small real shear run end to end."""

from __future__ import annotations

import sys
from pathlib import Path

ANALYSIS = Path(__file__).resolve().parents[1] / "analysis"
sys.path.insert(0, str(ANALYSIS))

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cohesive import microstructure as ms  # noqa: E402
from cohesive.stats import exp_scale_through_origin  # noqa: E402
from cohesive import io  # noqa: E402

from conftest import INPUTS, run_lammps  # noqa: E402

TRI_NU = math.pi / (2.0 * math.sqrt(3.0))


def make_frame(x, y, r, box, vx=None, vy=None, step=0):
    n = len(x)
    z = np.zeros(n)
    r = np.broadcast_to(np.asarray(r, float), (n,)).copy()
    return io.Frame(step, 0.0, box, np.arange(1, n + 1, dtype=float), np.ones(n),
                    np.asarray(x, float), np.asarray(y, float),
                    z if vx is None else np.asarray(vx, float),
                    z if vy is None else np.asarray(vy, float), z, r, r * r)


def triangular(nx, ny, D=1.0, r=None, xy=0.0, wrap=True, y0=0.3):
    """Triangular lattice (rows along x, spacing D) filling a periodic box,
    first row at y0 x row spacing."""
    h = D * math.sqrt(3.0) / 2.0
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    x = ((i + 0.5 * (j % 2)) * D + 0.25 * D).ravel()
    y = (j * h + y0 * h).ravel()
    box = io.Box(0.0, 0.0, nx * D, ny * h, xy, True)
    if wrap:                   # LAMMPS convention: inside the slanted cell
        x, y = box.wrap(x, y)
    return make_frame(x, y, 0.5 * D if r is None else r, box)


# ------------------------------------------------------------------ tessellation
@pytest.mark.parametrize("ny, tilt", [(10, 0.0), (10, 3.0), (11, 2.5), (11, -4.5), (12, 6.0)])
def test_triangular_packing_is_exact(ny, tilt):
    D = 1.0
    frame = triangular(12, ny, D, xy=tilt * D)
    nu, area = ms.local_solid_fraction(frame, return_areas=True)
    assert np.abs(nu - TRI_NU).max() < 1e-9
    assert np.abs(area - math.sqrt(3) / 2).max() < 1e-9
    assert abs(area.sum() - frame.box.area) < 1e-9 * frame.box.area


def test_box_flip_and_translation_leave_cells_unchanged():
    rng = np.random.default_rng(7)
    n = 150
    box = io.Box(0.0, 0.0, 14.0, 12.0, 3.3, True)
    s, t = rng.random(n), rng.random(n)
    x, y = s * box.lx + t * box.xy, t * box.ly
    r = rng.uniform(0.35, 0.6, n)
    ref = ms.radical_cell_areas(make_frame(x, y, r, box))
    assert abs(ref.sum() - box.area) < 1e-9 * box.area
    # the widest band of images gives the same cells
    assert np.allclose(ms.radical_cell_areas(make_frame(x, y, r, box), margin=1e9), ref,
                       rtol=0, atol=1e-10)
    # translated across the periodic boundaries
    xt, yt = box.wrap(x + 5.3, y + 7.1)
    assert np.allclose(ms.radical_cell_areas(make_frame(xt, yt, r, box)), ref, atol=1e-10)
    # flipped box (tilt - lx), atoms remapped into the new cell, and unflipped
    for shift in (-box.lx, box.lx, 2 * box.lx):
        flipped = io.Box(0.0, 0.0, box.lx, box.ly, box.xy + shift, True)
        xf, yf = flipped.wrap(x, y)
        assert np.allclose(ms.radical_cell_areas(make_frame(xf, yf, r, flipped)), ref,
                           atol=1e-10)
    # unwrapped positions (an image in another cell) change nothing either
    xi, yi = x + 2 * box.xy + 3 * box.lx, y + 2 * box.ly
    assert np.allclose(ms.radical_cell_areas(make_frame(xi, yi, r, box)), ref, atol=1e-10)

    # independent check: assign the points of a fine grid to the grain of
    # least power distance |q - r_i|^2 - r_i^2 (minimum image), count them
    h = 0.04
    gs, gt = np.meshgrid((np.arange(int(box.lx / h)) + 0.5) / int(box.lx / h),
                         (np.arange(int(box.ly / h)) + 0.5) / int(box.ly / h))
    gx = (gs * box.lx + gt * box.xy).ravel()
    gy = (gt * box.ly).ravel()
    owner = np.empty(len(gx), dtype=int)
    for a in range(0, len(gx), 4000):
        dx, dy = box.minimum_image(gx[a:a + 4000, None] - x[None, :],
                                   gy[a:a + 4000, None] - y[None, :])
        owner[a:a + 4000] = np.argmin(dx * dx + dy * dy - r[None, :] ** 2, axis=1)
    brute = np.bincount(owner, minlength=n) * box.area / len(gx)
    assert np.abs(brute - ref).max() < 0.03
    assert np.abs(brute - ref).mean() < 0.006
    # ... and a plain Voronoi (equal weights) would be far off
    owner_v = np.empty(len(gx), dtype=int)
    for a in range(0, len(gx), 4000):
        dx, dy = box.minimum_image(gx[a:a + 4000, None] - x[None, :],
                                   gy[a:a + 4000, None] - y[None, :])
        owner_v[a:a + 4000] = np.argmin(dx * dx + dy * dy, axis=1)
    voronoi = np.bincount(owner_v, minlength=n) * box.area / len(gx)
    assert np.abs(voronoi - ref).mean() > 5 * np.abs(brute - ref).mean()


def test_solid_fraction_distribution_on_two_phases():
    # half the frames a dense lattice, half a looser one: Delta nu known
    dense = triangular(10, 10)
    nu_d = ms.local_solid_fraction(dense)
    loose = triangular(10, 10, D=1.0, r=0.4)
    nu_l = ms.local_solid_fraction(loose)
    assert np.allclose(nu_l, TRI_NU * 0.64, atol=1e-9)
    dist = ms.solid_fraction_distribution([nu_d, nu_l] * 5, bins=100)
    assert abs(dist.mean - 0.5 * (nu_d[0] + nu_l[0])) < 1e-12
    assert abs(dist.delta_nu - 0.5 * (nu_d[0] - nu_l[0])) < 1e-12
    assert abs(np.sum(dist.density * np.diff(dist.edges)) - 1.0) < 1e-12


# ------------------------------------------------------------------ pores
def _lens(r, D):
    return 2 * r * r * math.acos(D / (2 * r)) - 0.5 * D * math.sqrt(4 * r * r - D * D)


@pytest.mark.parametrize("rows, tilt, shift, pixel", [
    (12, 0.0, (0.0, 0.0), 1 / 20), (13, 2.5, (3.7, 5.0), 1 / 40), (13, -6.5, (-1.3, -2.0), 1 / 40),
    (12, 7.0, (0.3, 0.4), 1 / 40)])
def test_pore_areas_of_a_lattice_with_vacancies(rows, tilt, shift, pixel):
    # the sheared seam y = 0 cuts a layer of interstices in their middle
    D, r, cols = 1.03, 0.53, 16
    h = D * math.sqrt(3) / 2
    frame = triangular(cols, rows, D, r=r, xy=tilt * D, wrap=False, y0=0.5)
    keep = np.ones(len(frame.x), bool)
    keep[[cols * 2 + 3, cols * 8 + 11]] = False          # two vacancies, far apart
    x, y = frame.box.wrap(frame.x[keep] + shift[0] * D, frame.y[keep] + shift[1] * h)
    frame = make_frame(x, y, r, frame.box)
    areas = np.sort(ms.pore_areas(frame, pixel=pixel))
    lens = _lens(r, D)
    tri = math.sqrt(3) / 4 * D * D - math.pi * r * r / 2 + 1.5 * lens
    hexa = 6 * math.sqrt(3) / 4 * D * D - 2 * math.pi * r * r + 3 * lens
    sites = cols * rows
    pix = frame.box.area / (math.ceil(frame.box.lx / pixel) * math.ceil(frame.box.ly / pixel))
    # 4-connected pores; the thin cusps of an interstice may leave pieces of
    # a few pixels, so count the pores of more than 5 pixels
    big = areas[areas > 5 * pix]
    assert len(big) == 2 * sites - 12 + 2
    assert np.allclose(big[-2:], hexa, rtol=0.03)
    # interstices of ~10 (pixel d/20) or ~40 pixels (d/40), none cut in two
    # by the seam (the lattice is commensurate with the pixels: errors repeat)
    assert np.all(np.abs(big[:-2] - tri) < 0.2 * tri + 2 * pix)
    assert abs(areas[:-2].sum() / (2 * sites - 12) / tri - 1) < 0.01
    # total void = box - union of the disks (pair overlaps only)
    n = keep.sum()
    bonds = 3 * sites - 2 * 6                              # lattice bonds left
    void = frame.box.area - (n * math.pi * r * r - bonds * lens)
    assert abs(areas.sum() / void - 1) < 0.01
    # labels: one index per pore, -1 on grains
    a2, labels = ms.pore_areas(frame, return_labels=True)
    assert labels.max() == len(a2) - 1 and (labels == -1).any()


def test_periodic_pore_is_one_pore():
    # a few grains in a big box: the void percolates, across the sheared seam
    box = io.Box(0.0, 0.0, 6.0, 5.0, 1.7, True)
    frame = make_frame([1.0, 3.0, 4.5], [1.0, 4.6, 2.5], 0.5, box)
    areas = ms.pore_areas(frame)
    assert len(areas) == 1
    assert abs(areas[0] - (box.area - 3 * math.pi * 0.25)) < 0.02


def test_pore_size_distribution_is_area_weighted_exponential():
    rng = np.random.default_rng(3)
    Sp, Smin = 2.0, 0.02
    # number density ~ exp(-S/Sp)/S: the void area is exponential in S
    cand = Smin + rng.exponential(Sp, 400000)
    S = cand[rng.random(len(cand)) < Smin / cand]
    frames = np.array_split(rng.permutation(S), 20)
    stats = ms.pore_size_distribution(frames)
    assert abs(stats.S_p / Sp - 1) < 0.1
    assert abs(stats.ell_p / math.sqrt(Sp) - 1) < 0.05
    assert stats.ell_p_err < 0.05 * stats.ell_p
    assert abs(stats.G[0] - 1) < 1e-12 and np.all(np.diff(stats.G) <= 0)
    # a number-weighted G would give a far smaller scale
    number_G = 1 - np.arange(len(S)) / len(S)
    assert exp_scale_through_origin(np.sort(S), number_G) < 0.5 * Sp


# ------------------------------------------------------------------ synthetic fields
def gaussian_field(n, xi, rng, size=None):
    """Periodic Gaussian random field on an n x n grid (unit spacing) with
    covariance exp(-r/xi), r the torus distance."""
    k = np.minimum(np.arange(n), n - np.arange(n))
    cov = np.exp(-np.hypot(k[:, None], k[None, :]) / xi)
    spec = np.clip(np.fft.fft2(cov).real, 0, None)
    noise = rng.standard_normal((n, n) if size is None else (size, n, n))
    return np.fft.ifft2(np.sqrt(spec) * np.fft.fft2(noise)).real


def grid_frame(n, xy=0.0, vx=None, vy=None, step=0):
    j, i = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    box = io.Box(0.0, 0.0, float(n), float(n), xy, True)
    x, y = (i + 0.5).ravel(), (j + 0.5).ravel()
    x, y = box.wrap(x + (y / n) * xy, y) if xy else (x, y)
    return make_frame(x, y, 0.5, box, vx, vy, step)


def test_ell_nu_of_a_field_with_exponential_correlation():
    rng = np.random.default_rng(11)
    n, xi = 64, 2.0
    fields = gaussian_field(n, xi, rng, size=8)
    frames = [grid_frame(n, step=k) for k in range(len(fields))]
    nus = [0.8 + 0.05 * f.ravel() for f in fields]
    expected = xi * math.log(1 / 0.4)                   # F = exp(-R/xi) = 0.4
    for method in ("field", "grains"):
        corr = ms.solid_fraction_autocorrelation(frames, rmax=5.0, dr=0.1, nus=nus,
                                                 method=method)
        assert abs(corr.ell_nu / expected - 1) < 0.1, (method, corr.ell_nu, expected)
        assert np.isfinite(corr.ell_nu_err) and corr.ell_nu_err < 0.1 * expected
    # white noise: ell_nu below the grain size
    white = [0.8 + 0.05 * rng.standard_normal(n * n) for _ in range(2)]
    corr = ms.solid_fraction_autocorrelation(frames[:2], rmax=3.0, nus=white)
    assert corr.ell_nu < 0.7


def test_correlations_do_not_depend_on_the_box_representation():
    # same configuration in the tilted cell and in its flipped copy
    rng = np.random.default_rng(4)
    n = 32
    nu = 0.8 + 0.05 * gaussian_field(n, 2.0, rng).ravel()
    v = rng.standard_normal((2, n * n))
    frames = []
    for tilt in (7.0, 7.0 - n, 7.0 - 2 * n):
        f = grid_frame(n, xy=7.0, vx=v[0], vy=v[1])
        box = io.Box(0.0, 0.0, float(n), float(n), tilt, True)
        x, y = box.wrap(f.x, f.y)
        frames.append(make_frame(x, y, f.radius, box, f.vx, f.vy))
    for method in ("field", "grains"):
        a, *others = (ms.solid_fraction_autocorrelation([f], rmax=8.0, dr=0.1, nus=[nu],
                                                        method=method, nblocks=1) for f in frames)
        # the field is sampled on grids aligned with each cell: not the same points
        tol = 1e-10 if method == "grains" else 0.01
        for b in others:
            assert np.allclose(a.F, b.F, atol=tol, equal_nan=True), method
            assert np.allclose(a.R, b.R, atol=tol), method
    a, *others = (ms.velocity_correlation([f], gdot=0.0, rmax=8.0, nblocks=1) for f in frames)
    for b in others:
        assert np.allclose(a.C, b.C, atol=1e-10, equal_nan=True)


def test_ell_v_of_a_velocity_field_with_exponential_correlation():
    rng = np.random.default_rng(5)
    n, xi = 64, 2.0
    vx = gaussian_field(n, xi, rng, size=6)
    vy = gaussian_field(n, xi, rng, size=6)
    frames = [grid_frame(n, vx=a.ravel(), vy=b.ravel(), step=k)
              for k, (a, b) in enumerate(zip(vx, vy))]
    vel = ms.velocity_correlation(frames, gdot=0.0, rmax=6.0)
    assert abs(vel.ell_v / xi - 1) < 0.1, vel.ell_v
    assert vel.ell_v_err < 0.1 * xi
    assert abs(vel.amplitude - 1) < 0.15
    vel_x = ms.velocity_correlation(frames, gdot=0.0, rmax=6.0, component="x")
    assert abs(vel_x.ell_v / xi - 1) < 0.15


def test_velocity_correlation_removes_the_sheared_mean_flow():
    rng = np.random.default_rng(9)
    n, gdot = 32, 0.37
    base = [grid_frame(n, xy=7.0, vx=rng.standard_normal(n * n), vy=rng.standard_normal(n * n),
                       step=k) for k in range(3)]
    flow = [make_frame(f.x, f.y, f.radius, f.box, f.vx + gdot * (f.y - f.box.ylo) + 0.8,
                       f.vy - 0.3, f.step) for f in base]
    a = ms.velocity_correlation(base, gdot=0.0, rmax=5.0, nblocks=1)
    b = ms.velocity_correlation(flow, gdot=gdot, rmax=5.0, nblocks=1)
    assert np.allclose(a.C, b.C, atol=1e-10, equal_nan=True)
    # uncorrelated velocities: C ~ 0 at every R (no self pair i = j)
    assert np.nanmax(np.abs(a.C)) < 0.1
    # and a wrong shear rate leaves a correlated part
    c = ms.velocity_correlation(flow, gdot=0.0, rmax=5.0, nblocks=1)
    assert np.nanmin(c.C[(a.R >= 1.0) & (a.R <= 3.0)]) > 0.3


# ------------------------------------------------------------------ contacts
def synthetic_contacts(rng, slots=1000, nframes=300, every=100, tau=3000.0, s0=100000,
                       lifetimes="exponential"):
    """Contacts of ``slots`` grain pairs; each pair is in contact all the
    time, with exponential lifetimes (mean tau steps; or uniform on
    [0, 2 tau]): a broken contact forms again at once with the same ids and
    a new birth step."""
    box = io.Box(0.0, 0.0, 10.0, 10.0, 0.0, True)
    steps = s0 + every * np.arange(nframes)
    span = steps[-1] + every - s0 + 5 * tau
    nlife = int(3 * span / tau) + 50
    life = (rng.exponential(tau, (slots, nlife)) if lifetimes == "exponential"
            else rng.uniform(0.0, 2 * tau, (slots, nlife)))
    start = s0 - rng.uniform(0, 5 * tau, (slots, 1)) + np.cumsum(life, axis=1) - life
    assert np.all(start[:, -1] > steps[-1])
    slot = np.broadcast_to(np.arange(slots)[:, None], life.shape).ravel()
    begin, end = start.ravel(), (start + life).ravel()
    frames = []
    for s in steps:
        on = (np.floor(begin) <= s) & (s < end)
        k = int(on.sum())
        swap = rng.random(k) < 0.5
        a, b = 2 * slot[on] + 1, 2 * slot[on] + 2
        z = np.zeros(k)
        frames.append(io.Contacts(int(s), box, np.where(swap, b, a), np.where(swap, a, b),
                                  z, z, z, z, z, z, z, z.astype(bool),
                                  np.floor(begin[on]).astype(np.int64)))
    return frames


def test_contact_persistence_of_exponential_lifetimes():
    rng = np.random.default_rng(2)
    dt, gdot, tau = 1e-3, 0.1, 3000.0
    frames = synthetic_contacts(rng, tau=tau)
    expected = gdot * dt * tau                       # 0.3
    per = ms.contact_persistence(frames, dt=dt, gdot=gdot)
    assert per.P[0] == 1.0 and np.all(np.diff(per.P) <= 1e-12)
    assert np.allclose(np.diff(per.eps), gdot * dt * 100)
    assert abs(per.eps_p / expected - 1) < 0.1, per.eps_p
    assert abs(per.eps_p_mle / expected - 1) < 0.1, per.eps_p_mle
    assert np.isfinite(per.eps_p_err) and per.eps_p_err < 0.1 * expected
    life = ms.contact_lifetimes(frames, dt=dt, gdot=gdot)
    assert life.alive_at_end.sum() == len(frames[-1])
    assert np.all(life.id1 < life.id2)
    # every slot reforms: ~ slots x (record / tau) distinct contacts, not slots
    assert life.id1.size > 5 * 1000
    done = ~life.alive_at_end & ~life.born_before
    assert abs(life.lifetime[done].mean() / tau - 1) < 0.15
    # frames listed twice (a dump written at a run boundary) are dropped
    again = ms.contact_persistence(frames[:100] + [frames[99]] + frames[100:], dt=dt, gdot=gdot)
    assert np.allclose(again.P, per.P)


def test_age_persistence_resolves_eps_p_below_the_frame_interval():
    """Frames 5 eps_p apart: following contacts over lags sees no lag with
    P >= 0.05, the ages of the present contacts still give eps_p."""
    rng = np.random.default_rng(5)
    dt, gdot, tau = 1e-3, 0.1, 500.0
    frames = synthetic_contacts(rng, nframes=100, every=2500, tau=tau)
    expected = gdot * dt * tau                       # 0.05, frames 0.25 apart
    lags = ms.contact_persistence(frames, dt=dt, gdot=gdot)
    assert not math.isfinite(lags.eps_p)
    ages = ms.age_persistence(frames, dt=dt, gdot=gdot)
    assert ages.P[0] == 1.0 and np.all(np.diff(ages.P) <= 0)
    assert abs(ages.eps_p / expected - 1) < 0.05, ages.eps_p
    # the block error is honest: within 3 errors, and a few per cent
    assert abs(ages.eps_p - expected) < 3 * ages.eps_p_err + 1e-3 * expected
    assert 0 < ages.eps_p_err < 0.05 * expected
    assert ages.fit_max > 2.5 * expected             # fitted down to P ~ 0.05, not one point
    assert abs(ages.mean_age / expected - 1) < 0.05
    # the lifetimes' estimate only sees half a frame interval
    assert lags.eps_p_mle == pytest.approx(0.5 * gdot * dt * 2500, rel=0.05)


def test_age_persistence_is_the_persistence_of_non_exponential_lifetimes():
    """Lifetimes uniform on [0, 2 tau]: a contact present at t survives T
    with P(T) = (1 - T / (2 tau))^2 (the remaining life of a present
    contact, length-biased), not the lifetimes' own survival 1 - T/(2 tau).
    The age estimate and the frame-lag estimate both find it."""
    rng = np.random.default_rng(6)
    dt, gdot, tau = 1e-3, 0.1, 3000.0
    frames = synthetic_contacts(rng, nframes=200, every=100, tau=tau, lifetimes="uniform")
    ages = ms.age_persistence(frames, dt=dt, gdot=gdot)
    exact = np.clip(1 - ages.eps / (2 * gdot * dt * tau), 0, None) ** 2
    inside = ages.P > 0.05
    assert np.all(np.abs(ages.P - exact)[inside] < 4 * ages.P_err[inside] + 0.01)
    lags = ms.contact_persistence(frames, dt=dt, gdot=gdot)
    exact_lags = np.clip(1 - lags.eps / (2 * gdot * dt * tau), 0, None) ** 2
    ok = lags.P > 0.05
    assert np.all(np.abs(lags.P - exact_lags)[ok] < 0.03)


# ------------------------------------------------------------------ one real run
SMALL = {"n": 200, "h0": 1e-3, "strain": 2, "eta": 0}
KEYS = ("delta_nu", "ell_nu", "ell_p", "eps_p", "ell_v", "Z")


@pytest.fixture(scope="module")
def shear_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("microstructure")
    out = work / "out"
    run_lammps(f"include {INPUTS / 'shear.in'}\n", work,
               variables=dict(SMALL, out=out, deckdir=f"{INPUTS}/"), timeout=300)
    return out


@pytest.fixture(scope="module")
def analysed(shear_run, tmp_path_factory):
    dest = tmp_path_factory.mktemp("ms_out")
    t0 = time.perf_counter()
    res = ms.analyze(shear_run, out=dest, progress=False)
    seconds = time.perf_counter() - t0
    print(f"\nmicrostructure analysis of the n = 200 run ({res['n_frames']} frames): "
          f"{seconds:.2f} s")
    return res, dest


def test_real_run_cells_and_global_solid_fraction(shear_run):
    summary = json.loads((shear_run / "summary.json").read_text())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        frames = list(io.iter_frames(shear_run / "dump.atoms.lammpstrj", step=9))
    glob = []
    for frame in frames:
        nu, area = ms.local_solid_fraction(frame, return_areas=True)
        assert abs(area.sum() - frame.box.area) < 1e-9 * frame.box.area
        exact = math.pi * np.sum(frame.radius ** 2) / frame.box.area
        assert abs(np.sum(nu * area) / area.sum() - exact) < 1e-12
        assert np.all(np.isfinite(nu)) and 0.3 < nu.min() and nu.max() < 1.0
        # the cells do not depend on the representation of the sheared box
        flipped = io.Box(frame.box.xlo, frame.box.ylo, frame.box.lx, frame.box.ly,
                         frame.box.xy - frame.box.lx, True)
        xf, yf = flipped.wrap(frame.x, frame.y)
        alt = ms.radical_cell_areas(make_frame(xf, yf, frame.radius, flipped))
        assert np.allclose(alt, area, atol=1e-10)
        glob.append(exact)
    assert abs(np.mean(glob) - summary["nu"]) < 3 * summary["nu_err"]


def test_real_run_analysis(analysed, shear_run):
    res, dest = analysed
    summary = json.loads((shear_run / "summary.json").read_text())
    saved = json.loads((dest / "microstructure.json").read_text())
    for key in KEYS:
        assert saved[key] is not None and math.isfinite(saved[key]), key
        assert saved[key + "_err"] is not None and 0 < saved[key + "_err"] < saved[key], key
    assert res["n_frames"] >= 100 and res["n_grains"] == SMALL["n"]
    # the area-weighted mean of nu_i is the global solid fraction of the deck
    assert abs(res["nu_global"] - summary["nu"]) < 1e-3
    assert res["nu_mean"] < res["nu_global"]            # small cells are the dense ones
    assert abs(res["void_fraction"] - (1 - res["nu_global"])) < 0.005
    assert abs(res["Z"] - summary["Z"]) < 3 * summary["Z_err"] + 0.02
    # dense cohesionless flow at I = 0.1: orders of magnitude of section 7
    assert 0.01 < res["delta_nu"] < 0.15
    assert 0.3 < res["ell_nu"] < 3.0
    assert 0.2 < res["ell_p"] < 3.0
    assert 0.005 < res["eps_p"] < 1.0                    # eps_p < 1 without cohesion
    assert res["eps_p_method"].startswith("fit of P(eps) from the ages")
    # P is close to exponential: the mean age (its integral) is near eps_p
    assert 0.7 < res["eps_p_mean_age"] / res["eps_p"] < 1.5, res["eps_p_mean_age"]
    assert 0.3 < res["ell_v"] < 10.0
    P = np.array(res["curves"]["P"]["P"], float)
    # (past P ~ 1e-3 the few long-lived contacts make the estimate noisy)
    assert P[0] == 1.0 and np.all(np.diff(P[P > 0.01]) <= 1e-12)
    for name in ms.FIGURES.values():
        assert (dest / name).stat().st_size > 1000, name


def test_cli_subcommand(shear_run, tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="cohesive")
    ms.register_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["microstructure", str(shear_run), "--frames", "10",
                              "--out", str(tmp_path), "--no-figures", "--quiet"])
    assert args.func(args) == 0
    res = json.loads((tmp_path / "microstructure.json").read_text())
    assert res["n_frames"] == 10 and "ell_nu" in capsys.readouterr().out
    bad = parser.parse_args(["microstructure", str(tmp_path / "missing"), "--quiet"])
    assert bad.func(bad) == 2


def freud_pairs(frame, rmax):
    """The same pairs from freud's AABBQuery on the sheared cell (a cell
    between walls as a periodic box tall enough that no y image is within
    rmax): queried 1e-4 beyond rmax (freud is float32), cut in float64."""
    import freud
    box = frame.box
    tilt = box.xy - np.rint(box.xy / box.lx) * box.lx if box.periodic_y else 0.0
    ly = box.ly if box.periodic_y else max(box.ly + 2.5 * rmax, 1.01 * box.lx)
    fbox = freud.box.Box(Lx=box.lx, Ly=ly, xy=tilt / ly, is2D=True)
    x, y = box.fold_y(frame.x, frame.y)
    pts = fbox.wrap(np.column_stack([x - box.xlo - box.lx / 2, y - box.ylo - box.ly / 2,
                                     np.zeros(len(x))]))
    nl = freud.locality.AABBQuery(fbox, pts).query(
        pts, {"r_max": rmax + 1e-4, "exclude_ii": True}).toNeighborList()
    i, j = nl.query_point_indices.astype(int), nl.point_indices.astype(int)
    dx, dy = box.minimum_image(frame.x[j] - frame.x[i], frame.y[j] - frame.y[i])
    keep = np.hypot(dx, dy) < rmax
    return sorted(zip(i[keep].tolist(), j[keep].tolist()))


@pytest.mark.parametrize("tilt_fraction, periodic_y", [(0.0, True), (0.31, True), (0.5, True),
                                                       (-0.47, True), (0.0, False)])
def test_pairs_within_equal_brute_force_and_freud(tilt_fraction, periodic_y):
    """tessellation.pairs_within (k-d tree against the Lees-Edwards images)
    against all N^2 minimum-image distances of io.Box up to the largest
    accepted rmax, and against freud's neighbour query, at tilts up to the
    flip (lx/2) and between walls."""
    from cohesive import tessellation
    rng = np.random.default_rng(7)
    lx, ly, n = 14.0, 11.0, 300
    box = io.Box(-3.0, 2.0, lx, ly, tilt_fraction * lx, periodic_y)
    x = rng.uniform(-20, 20, n) if periodic_y else rng.uniform(-3, 11, n)
    y = rng.uniform(-20, 20, n) if periodic_y else rng.uniform(2.0, 13.0, n)
    frame = make_frame(x, y, np.full(n, 0.5), box)
    limit = tessellation.pair_limit(box)
    dx, dy = box.minimum_image(x[None, :] - x[:, None], y[None, :] - y[:, None])
    dist = np.hypot(dx, dy)
    # freud's own limit: half the smallest distance between faces of the cell
    tilt = abs(box.xy - np.rint(box.xy / lx) * lx) if periodic_y else 0.0
    freud_limit = 0.5 * min(ly, lx * ly / math.hypot(ly, tilt)) if periodic_y else 0.5 * lx
    for rmax in (1.3, 0.7 * limit, 0.999 * limit):
        i, j, r = tessellation.pairs_within(frame, rmax)
        got = sorted(zip(i.tolist(), j.tolist()))
        expect = np.argwhere((dist < rmax) & ~np.eye(n, dtype=bool))
        assert got == sorted(map(tuple, expect.tolist()))
        assert np.allclose(r, dist[i, j], rtol=0, atol=1e-12)
        if rmax + 1e-4 < freud_limit:
            assert got == freud_pairs(frame, rmax), rmax
    with pytest.raises(ValueError, match="minimum image"):
        tessellation.pairs_within(frame, 1.001 * limit)
    # a frame whose cell shrank below rmax gives the pairs it can
    i, j, r = tessellation.pairs_up_to(frame, 2 * limit)
    assert r.max() < limit and len(r) > 0
    assert tessellation.default_rmax(box) == pytest.approx(min(10.0, 0.9 * limit))


@pytest.mark.parametrize("tilt", [0.0, 3.7, -5.9])
def test_radical_cells_equal_lammps_compute_voronoi_radius(tilt, tmp_path):
    """The project's power diagram (tessellation.radical_cell_areas) against
    LAMMPS's ``compute voronoi/atom radius`` (voro++, in the wheel) on the
    same tilted 2D periodic frame of polydisperse, overlapping disks: every
    cell area to 1e-9 of the mean cell (they agree to round-off, ~1e-11)."""
    rng = np.random.default_rng(3)
    n, lx, ly = 120, 12.0, 10.0
    fx, fy = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    y, x = fy * ly, fx * lx + fy * tilt
    r = rng.uniform(0.4, 0.6, n)
    rows = "".join(f"{k + 1} 1 {2 * r[k]:.15g} 1 {x[k]:.15g} {y[k]:.15g} 0\n" for k in range(n))
    (tmp_path / "data.vor").write_text(
        f"tilted frame\n\n{n} atoms\n1 atom types\n0 {lx} xlo xhi\n0 {ly} ylo yhi\n"
        f"-0.5 0.5 zlo zhi\n{tilt} 0 0 xy xz yz\n\nAtoms # sphere\n\n{rows}")
    run_lammps("dimension 2\nunits lj\natom_style sphere\nboundary p p p\n"
               "read_data data.vor\ncomm_modify cutoff 6\nvariable r atom radius\n"
               "compute v all voronoi/atom radius v_r\n"
               "dump d all custom 1 vor.dump id x y radius c_v[1]\n"
               "dump_modify d format float %.15g sort id\nrun 0\n", tmp_path)
    d = np.loadtxt(tmp_path / "vor.dump", skiprows=9)
    frame = make_frame(d[:, 1], d[:, 2], d[:, 3], io.Box(0.0, 0.0, lx, ly, tilt))
    areas = ms.radical_cell_areas(frame)
    assert d[:, 4].sum() == pytest.approx(lx * ly, rel=1e-12)
    assert np.max(np.abs(areas - d[:, 4])) < 1e-9 * d[:, 4].mean()
