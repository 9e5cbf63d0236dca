# SPDX-License-Identifier: GPL-2.0-or-later
"""The bi-periodic (Lees-Edwards) shear cell of fix shear/dilate with fix
gear/sphere, in steady state (Rognon et al. sections 3.1, 3.3, 4, 5.1).

One small, soft, cohesionless system (eta = 0, I = 0.1, n = 200 disks, h0 =
P/kn = 1e-4, L = 40 sqrt(n/800) = 20 as in the shear deck, so H ~ 10 and the
cell flips every strain L/H ~ 2) is prepared once for the module: random gas
(section 5.1), closing with a 10 times faster height control (g_p/10) until P0
averaged over 5000 steps reaches 0.9 P, then shear with the paper's g_p =
sqrt(m kn) over a strain of 6.  The restart file is then sheared over a
production strain of 50 (1,284,000 steps of dt = tau_c/50) with every output
the tests need, and each test reads that one production run:

* <P0> = P within 1 %, from the per-step P0 averaged over the production; the
  control law dH/dt = (P0 - P) L/g_p makes <P0> - P = g_p (H_end - H_start)/(L T)
  exactly, which is asserted too (it bounds the error of <P0> by the
  fluctuation of H, far below the batch-means standard error of P0);
* V/H = gamma_dot to round-off (1e-12 relative) at every step, and the tilt
  advancing by dt V every step (checked over blocks of 2000 steps);
* linear mean velocity profile v_x(y) from the dumps, Lees-Edwards images
  unwrapped (atoms past the y boundary brought into the cell with v_x -+ V);
* Sigma_xx ~ Sigma_yy within 10 % (contact stress, eq. 5.1);
* >= 10 flips, no lost atom (thermo_modify lost error), no jump of the largest
  elastic normal force N_e over contacts at a flip (nor of the largest |T|,
  the number of contacts, and the kinetic stress of the fluctuations);
* power balance: (S_contact + S_kinetic) gamma_dot L H = contact dissipation
  within 3 %, and = contact dissipation + energy taken out by the dilation +
  d(energy)/dt within 2 %.

A last, deterministic test wraps free atoms across y by a flip: they must get
the Lees-Edwards shift of v_x as at an ordinary reneighbouring.

Run ``pytest -s`` to see the measured numbers.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from conftest import DECK_2D, INPUTS, read_dump_frames, run_lammps

# ------------------------------------------------------------------ parameters
N = 200             # flowing disks
LX = 20.0           # cell length, 40 sqrt(n/800) as inputs/shear.in (Table 1)
H0_STIFF = 1e-4     # stiffness number P/kn (soft, for speed)
P = 1.0
I_NUM = 0.1
GDOT = I_NUM * math.sqrt(P)     # I = gdot sqrt(m/P), m = d = 1
E_REST, MU = 0.1, 0.4
SEED = 2026
KN = P / H0_STIFF
GP = math.sqrt(KN)              # g_p = sqrt(m kn), section 4
D2MEAN = 1.0 + 0.4**2 / 12      # <d^2>, diameters uniform in [0.8, 1.2]
TAU_C = math.sqrt((math.pi**2 + math.log(E_REST) ** 2) / (4.0 * KN))
DT = TAU_C / 50
PREP_STRAIN = 6.0
STRAIN = 50.0                   # production (~25 flips of ~2 strain each)
BLOCK = 2000                    # steps per block average
SAMPLE = 100                    # steps between contact samples (elastic dilation work)
DUMP_EVERY = 1000
NBINS = 10                      # velocity-profile bins over H (~1 d each)

PREP = DECK_2D + f"""
variable        n equal {N}
variable        seed equal {SEED}
variable        rho equal 4.0/(PI*{D2MEAN!r})
variable        H0 equal {N}*PI*{D2MEAN!r}/4.0/(0.47*{LX})
region          cell prism 0 {LX} 0 ${{H0}} -0.5 0.5 0 0 0
create_box      1 cell
variable        place_region string NULL
include         {INPUTS / 'lib' / 'disks.in'}
pair_style      cohesive
pair_coeff      * * kn {KN!r} kt {0.5 * KN!r} e {E_REST} mu {MU} nc 0 cohesion sqrt
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
timestep        {DT!r}
fix             move all gear/sphere
fix             flat all enforce2d
fix             cell all shear/dilate biperiodic pressure {P} rate {GDOT} gp {0.1 * GP!r}
thermo_style    custom step f_cell[1] f_cell[3] f_cell[5]
thermo_modify   lost error norm no
thermo          10000
fix             p0avg all ave/time 10 500 5000 f_cell[3]
variable        closed equal f_p0avg>0.9*{P}
fix             closing all halt 5000 v_closed > 0.5 error continue
run             400000
unfix           closing
print           "CLOSED $(step) $(f_cell[1]:%.6f) $(v_closed)"
unfix           p0avg
unfix           cell
fix             cell all shear/dilate biperiodic pressure {P} rate {GDOT} gp {GP!r}
run             {math.ceil(PREP_STRAIN / (GDOT * DT))}
# production starts at a block boundary
run             $({BLOCK}-step%{BLOCK})
write_restart   steady.restart
"""

# production: per-step file (V/H, flips, largest N_e and |T|, contacts, Pkin),
# block averages over BLOCK steps of every step (stresses, powers) or of every
# 10th step (the costly kinetic sums), and instantaneous energies every BLOCK
PROD = """
read_restart    {restart}
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
comm_modify     vel yes
fix             move all gear/sphere
fix             cell all shear/dilate biperiodic pressure {P} rate {gdot} gp {gp!r}
fix             flat all enforce2d
compute         stress all pressure NULL virial
compute         contacts all contact/local
compute         cmax all reduce max c_contacts[5] c_contacts[8] inputs local
compute         cmin all reduce min c_contacts[8] inputs local
compute         diss all pair cohesive
compute         epot all pe pair
compute         om all property/atom omegaz
# fluctuations about the imposed mean flow u = gdot (y - y_mid), as fix shear/dilate
variable        ux atom vx-{gdot}*(y-(ylo+0.5*ly))
variable        kx atom mass*v_ux
variable        ky atom mass*vy
variable        kxy atom mass*v_ux*vy
variable        kxx atom mass*v_ux*v_ux
variable        kyy atom mass*vy*vy
variable        kxs atom mass*v_ux*(y-(ylo+0.5*ly))
variable        ks atom mass*(y-(ylo+0.5*ly))
variable        m atom mass
variable        er atom 0.25*mass*radius*radius*c_om*c_om
compute         ksum all reduce sum v_kx v_ky v_kxy v_kxx v_kyy v_kxs v_ks v_er v_m
variable        M equal c_ksum[9]
# contact and kinetic shear stresses S = -Pxy, powers, dilation work
variable        Sc equal -c_stress[4]
variable        Sk equal -(c_ksum[3]-c_ksum[1]*c_ksum[2]/v_M)/(lx*ly)
variable        ScH equal v_Sc*ly
variable        SkH equal v_Sk*ly
variable        wdilc equal c_stress[2]*lx*f_cell[6]
variable        wdilk equal {gdot}*f_cell[6]/ly*(c_ksum[6]-c_ksum[1]*c_ksum[7]/v_M)
variable        wp0 equal f_cell[3]*lx*f_cell[6]
variable        ke equal 0.5*(c_ksum[4]+c_ksum[5]-(c_ksum[1]^2+c_ksum[2]^2)/v_M)
variable        dev1 equal f_cell[2]/({gdot}*f_cell[1])-1
variable        dev2 equal f_cell[2]/({gdot}*ly)-1
variable        devsum equal abs(v_dev1)+abs(v_dev2)
variable        tabs equal (c_cmax[2]>-c_cmin)*c_cmax[2]+(c_cmax[2]<=-c_cmin)*(-c_cmin)
variable        nc equal c_contacts
fix             blk all ave/time 1 {block} {block} f_cell[3] c_stress[1] c_stress[2] v_Sc v_ScH v_wdilc v_wp0 f_cell[1] f_cell[7] f_cell[2] file blocks.txt format " %.17g"
fix             blkk all ave/time 10 {block10} {block} v_Sk v_SkH v_wdilk file blocksk.txt format " %.17g"
fix             inst all print {block} "$(step) $(c_diss[1]:%.17g) $(c_diss[2]:%.17g) $(c_diss[3]:%.17g) $(v_ke:%.17g) $(c_ksum[8]:%.17g) $(c_epot:%.17g) $(f_cell[1]:%.17g) $(f_cell[5]) $(lx:%.17g) $(xy:%.17g)" file inst.txt screen no
fix             every all ave/time 1 1 1 v_devsum f_cell[5] c_cmax[1] v_tabs v_nc f_cell[7] file steps.txt format " %.10g"
fix             samp all ave/time {sample} 1 {sample} f_cell[6] c_stress[2] file samples.txt format " %.17g"
dump            contacts all local {sample} dump.contacts c_contacts[3] c_contacts[4] c_contacts[5]
dump_modify     contacts format float %.10g colname 1 bx colname 2 by colname 3 Ne
dump            atoms all custom {dump_every} dump.atoms id x y vx vy
dump_modify     atoms sort id format float %.10g
thermo_style    custom step f_cell[1] f_cell[3] f_cell[5] v_Sc atoms
thermo_modify   lost error norm no flush yes
thermo          {block50}
run             {nsteps}
print           "ATOMS $(atoms)"
"""


@dataclass
class Production:
    steps: np.ndarray        # per step: step, |V/(gdot H)-1|+|V/(gdot ly)-1|, flips, max Ne, max |T|, contacts, Pkin
    blocks: np.ndarray       # per block: step, P0, Pxx, Pyy, Sc, Sc*H, Pyy L Hdot, P0 L Hdot, H, Pkin, V
    kblocks: np.ndarray      # per block: step, Sk, Sk*H, kinetic dilation power
    inst: np.ndarray         # block ends (and start): step, Dvisc, Dslide, Drelease, KE, Erot, PE, H, flips, L, xy
    frames: list
    samples: np.ndarray      # every SAMPLE steps: step, dH/dt, Pyy (virial), Pyy of the elastic N_e only
    atoms_end: int
    workdir: Path
    seconds: float

    @property
    def duration(self) -> float:
        return (self.inst[-1, 0] - self.inst[0, 0]) * DT


def _read_columns(path: Path, ncol: int) -> np.ndarray:
    text = path.read_text().split("\n")
    body = " ".join(line for line in text if line and not line.startswith("#"))
    return np.array(body.split(), dtype=float).reshape(-1, ncol)


def _elastic_pyy(path: Path) -> dict[int, float]:
    """Per frame of the contact dump (bx by Ne): sum Ne by^2/|b| / (L H), the
    yy stress of the elastic normal forces alone."""
    out = {}
    lines = path.read_text().split("\n")
    k = 0
    while k < len(lines) and lines[k].startswith("ITEM: TIMESTEP"):
        step = int(lines[k + 1])
        count = int(lines[k + 3])
        ylo, yhi = map(float, lines[k + 6].split()[:2])
        data = np.array(" ".join(lines[k + 9:k + 9 + count]).split(), dtype=float).reshape(count, 3)
        bx, by, ne = data.T
        out[step] = float((ne * by * by / np.hypot(bx, by)).sum() / (LX * (yhi - ylo)))
        k += 9 + count
    return out


def batch_se(x: np.ndarray, nbatch: int) -> float:
    """Standard error of the mean of a time series from nbatch batch means."""
    k = len(x) // nbatch
    means = x[: k * nbatch].reshape(nbatch, k).mean(axis=1)
    return float(means.std(ddof=1) / math.sqrt(nbatch))


@pytest.fixture(scope="module")
def steady(tmp_path_factory):
    work = tmp_path_factory.mktemp("cell_prep")
    run = run_lammps(PREP, work, timeout=300)
    closed = run.printed("CLOSED")
    assert closed and closed[0][2] == 1.0, run.stdout[-2000:]
    restart = work / "steady.restart"
    assert restart.exists()
    return restart


@pytest.fixture(scope="module")
def production(steady, tmp_path_factory):
    work = tmp_path_factory.mktemp("cell_prod")
    nsteps = BLOCK * math.ceil(STRAIN / (GDOT * DT) / BLOCK)
    deck = PROD.format(restart=steady, P=P, gdot=GDOT, gp=GP, block=BLOCK,
                       block10=BLOCK // 10, block50=50 * BLOCK, dump_every=DUMP_EVERY,
                       sample=SAMPLE, nsteps=nsteps)
    t0 = time.time()
    run = run_lammps(deck, work, timeout=900)
    seconds = time.time() - t0
    steps = _read_columns(work / "steps.txt", 7)
    blocks = _read_columns(work / "blocks.txt", 11)
    kblocks = _read_columns(work / "blocksk.txt", 4)
    inst = _read_columns(work / "inst.txt", 11)
    # blocks cover (s - BLOCK, s]; inst rows at the production start and every block end
    assert inst[0, 0] % BLOCK == 0 and np.array_equal(blocks[:, 0], inst[1:, 0])
    assert np.array_equal(kblocks[:, 0], blocks[:, 0])
    frames = read_dump_frames(work / "dump.atoms")
    samp = _read_columns(work / "samples.txt", 3)
    pyy_el = _elastic_pyy(work / "dump.contacts")
    samples = np.column_stack([samp, [pyy_el[int(st)] for st in samp[:, 0]]])
    atoms_end = int(run.printed("ATOMS")[0][0])
    prod = Production(steps, blocks, kblocks, inst, frames, samples, atoms_end, work, seconds)
    print(f"\nproduction: {nsteps} steps, strain {nsteps * DT * GDOT:.2f}, "
          f"T = {prod.duration:.2f}, {seconds:.1f} s wall")
    return prod


# ------------------------------------------------------------------ tests

def test_mean_p0_equals_imposed_pressure(production):
    """<P0> = P within 1 % over the production (section 3.1: steady state)."""
    b, inst = production.blocks, production.inst
    p0 = b[:, 1]
    mean = p0.mean()
    nbatch = int(round(STRAIN))           # batches of strain ~1
    se = batch_se(p0, nbatch)
    # the control law integrated over the run: <P0> - P = g_p (H_end - H_start)/(L T)
    h_start, h_end = inst[0, 7], inst[-1, 7]
    identity = GP * (h_end - h_start) / (LX * production.duration)
    pc = 0.5 * (b[:, 2] + b[:, 3])
    # the error of <P0> is that of H_end - H_start: sqrt(2) sigma_H for a run
    # much longer than the correlation time of H
    se_h = GP * math.sqrt(2.0) * b[:, 8].std() / (LX * production.duration)
    print(f"\n<P0>/P = {mean / P:.5f} +- {se / P:.5f} (batch means of strain 1, "
          f"production strain {production.duration * GDOT:.2f}, {len(production.steps)} steps); "
          f"g_p (H_end - H_start)/(L T) = {identity:.3e}, sigma_H = {b[:, 8].std():.4f}, "
          f"so the error of <P0> is ~{se_h:.1e}; contact part <(Sxx+Syy)/2> = {pc.mean():.4f}, "
          f"kinetic part <Pkin> = {b[:, 9].mean():.4f}")
    assert abs(mean - P - identity) < 1e-6 * P
    assert abs(mean / P - 1.0) < 0.01
    # statistically meaningful, not just lucky
    assert se < 0.02 * P


def test_production_is_steady(production):
    """The two halves of the production agree: H within 1 %, mu* within 10 %."""
    b = production.blocks
    half = len(b) // 2
    h1, h2 = b[:half, 8].mean(), b[half:, 8].mean()
    mu1 = b[:half, 4].mean() / (0.5 * (b[:half, 2] + b[:half, 3])).mean()
    mu2 = b[half:, 4].mean() / (0.5 * (b[half:, 2] + b[half:, 3])).mean()
    nu = N * math.pi * D2MEAN / 4 / (LX * b[:, 8].mean())
    print(f"\nhalves: H = {h1:.4f}, {h2:.4f}; mu* = {mu1:.4f}, {mu2:.4f}; "
          f"mean solid fraction {nu:.4f}")
    assert abs(h1 / h2 - 1.0) < 0.01
    assert abs(mu1 / mu2 - 1.0) < 0.10
    assert 0.74 < nu < 0.86


def test_shear_rate_exact_every_step(production):
    """V = gamma_dot H at every step (to round-off), and the tilt moves at V."""
    s = production.steps
    assert len(s) >= STRAIN / (GDOT * DT)
    assert np.all(np.diff(s[:, 0]) == 1)
    worst = s[:, 1].max()
    # tilt advance over each block: step k advances it by V_{k-1} dt, the V
    # the images had over the step, so over steps a+1..b it is
    # B dt <V>_{a+1..b} + (V_a - V_b) dt, with V = gamma_dot H; flips add L
    inst, b = production.inst, production.blocks
    dxy = np.diff(inst[:, 10]) + np.diff(inst[:, 8]) * inst[1:, 9]
    expected = BLOCK * DT * b[:, 10] - GDOT * DT * np.diff(inst[:, 7])
    tilt_err = np.abs(dxy / expected - 1.0).max()
    print(f"\nmax |V/(gdot H) - 1| + |V/(gdot ly) - 1| over {len(s)} steps = {worst:.3e}; "
          f"max relative error of the tilt advance per block = {tilt_err:.3e}")
    assert worst <= 1e-12
    assert tilt_err < 1e-10


def test_velocity_profile_linear(production):
    """Time-averaged v_x(y) over the production is linear with slope gamma_dot."""
    sums = np.zeros(NBINS)
    count = np.zeros(NBINS)
    ysum = np.zeros(NBINS)
    outside = 0
    heights = []
    for frame in production.frames:
        (_, _, _), (ylo, yhi, _), _ = frame["box"]
        height = yhi - ylo
        heights.append(height)
        v_shift = GDOT * height            # the image cells move at +-V = gdot H
        y = frame["y"].copy()
        vx = frame["vx"].copy()
        above, below = y >= yhi, y < ylo
        outside += int(above.sum() + below.sum())
        y[above] -= height
        vx[above] -= v_shift
        y[below] += height
        vx[below] += v_shift
        s = (y - ylo) / height
        k = np.minimum((s * NBINS).astype(int), NBINS - 1)
        np.add.at(sums, k, vx)
        np.add.at(count, k, 1)
        np.add.at(ysum, k, s)
    assert count.min() > 0
    v = sums / count
    y = ysum / count * np.mean(heights)
    slope, intercept = np.polyfit(y, v, 1)
    r2 = 1 - ((v - (slope * y + intercept)) ** 2).sum() / ((v - v.mean()) ** 2).sum()
    print(f"\nvelocity profile: {len(production.frames)} frames, {NBINS} bins, "
          f"R^2 = {r2:.6f}, slope/gamma_dot = {slope / GDOT:.4f}, "
          f"{outside} atom samples outside the cell unwrapped")
    assert r2 > 0.99
    assert abs(slope / GDOT - 1.0) < 0.05


def test_normal_stresses_equal(production):
    """Sigma_xx ~ Sigma_yy (section 5.1) within 10 %, contact stress of eq. (5.1)."""
    b = production.blocks
    sxx, syy = b[:, 2].mean(), b[:, 3].mean()
    nbatch = int(round(STRAIN))
    k = len(b) // nbatch
    ratios = (b[: k * nbatch, 2].reshape(nbatch, k).mean(1)
              / b[: k * nbatch, 3].reshape(nbatch, k).mean(1))
    se = ratios.std(ddof=1) / math.sqrt(nbatch)
    mu_star = b[:, 4].mean() / (0.5 * (sxx + syy))
    print(f"\nSxx = {sxx:.4f}, Syy = {syy:.4f}, Sxx/Syy = {sxx / syy:.4f} "
          f"(+- {se:.4f} from batches of strain 1); mu* = {mu_star:.4f}")
    assert abs(sxx / syy - 1.0) < 0.10


def _flip_jumps(steps: np.ndarray, col: int):
    """Per flip, the largest |x_k - x_(k-1)| of column col over the step of the
    flip and the two after it; and the largest and 99th percentile of that
    change over all the other steps (flips +- 6 steps left out)."""
    flips = steps[:, 2]
    at = np.nonzero(np.diff(flips))[0] + 1          # first step after each flip
    d = np.abs(np.diff(steps[:, col]))              # d[k-1] = |x_k - x_(k-1)|
    quiet = np.ones(len(d), bool)
    for k in at:
        quiet[max(0, k - 6):k + 6] = False
    at_flip = np.array([d[k - 1:k + 2].max() for k in at])
    return at, at_flip, d[quiet].max(), np.percentile(d[quiet], 99)


def test_flips_keep_atoms_and_contact_forces(production):
    """>= 10 flips, no atom lost, the largest N_e does not jump at a flip.

    Criterion: J = max |Fmax(k) - Fmax(k-1)| over the step of the flip and the
    two after it must not exceed the largest step-to-step change of Fmax seen
    over all the other steps of the production (Fmax is continuous in time: a
    contact's N_e = kn h starts and ends at 0, so only a flip that misplaces
    images or loses contacts can make it jump).  The same holds for the largest
    |T| (a flip that loses the contact history resets T to 0) and the number of
    contacts.
    """
    s = production.steps
    nflips = int(s[-1, 2] - s[0, 2])
    at, jf, maxf, q99f = _flip_jumps(s, 3)
    _, jt, maxt, _ = _flip_jumps(s, 4)
    _, jn, maxn, _ = _flip_jumps(s, 5)
    assert len(at) == nflips
    print(f"\n{nflips} flips; Fmax median {np.median(s[:, 3]):.3f}; "
          f"jump of Fmax at flips: max {jf.max():.4f}, median {np.median(jf):.4f} "
          f"(natural step-to-step change: max {maxf:.4f}, 99th percentile {q99f:.4f}); "
          f"|T|max jump at flips max {jt.max():.4f} (natural max {maxt:.4f}); "
          f"contact count jump at flips max {jn.max():.0f} (natural max {maxn:.0f})")
    assert production.atoms_end == N
    assert all(len(f["id"]) == N for f in production.frames)
    assert nflips >= 10
    assert np.all(jf <= maxf)
    assert np.all(jt <= maxt)
    assert np.all(jn <= maxn)


def test_flips_keep_fluctuation_energy(production):
    """The kinetic stress of the fluctuations (f_ID[7]) is continuous at flips.

    An atom that is past the y boundary when the cell flips is wrapped by the
    flip; if it does not get the -+V shift of its x velocity there, it moves at
    ~V relative to its new neighbours and adds m V^2/2 / (L H) ~ 2.5e-3 to
    Pkin in one step (and starts a violent collision).  Criterion as for Fmax.
    """
    s = production.steps
    at, jk, maxk, q99k = _flip_jumps(s, 6)
    bad = [(int(s[k, 0]), round(float(j), 6)) for k, j in zip(at, jk) if j > maxk]
    print(f"\nPkin (median {np.median(s[:, 6]):.4g}) jump at {len(at)} flips: max {jk.max():.3g}, "
          f"median {np.median(jk):.3g} (natural max {maxk:.3g}, 99th percentile {q99k:.3g}); "
          f"flips above the natural max (step, jump): {bad}")
    assert not bad


def test_power_balance(production):
    """Power input by the Lees-Edwards boundaries = dissipation within 3 %,
    and the complete energy balance within 2 %.

    Energy E = kinetic energy of the fluctuations about u = gamma_dot (y - y_mid)
    (translation, drift removed, and rotation) + elastic energy of the contacts.
    Over the production:
      W_in  = gamma_dot L <(S_contact + S_kinetic) H>: both stresses transport
              x momentum across the images moving at +-V (S = -P_xy); the
              kinetic part is ~0.2 % here
      D     = viscous + Coulomb sliding + spring release (compute pair cohesive)
      W_dil = what the affine dilation takes out of E: it moves the centres
              (not the velocities), so it changes the normal overlaps, i.e.
              the elastic energy by -P_yy,el L dH with P_yy,el the yy stress of
              the elastic normal forces N_e alone (the tangential springs and
              the viscous forces do not see it), plus a kinetic term
              (the fluctuation about u changes when y is rescaled).  At
              g_p = sqrt(m kn) this is the damping of the height fluctuations,
              ~2.5 % of W_in; the full virial P_yy would overstate it by ~70 %
              (its viscous part correlates with dH/dt through P0)
      dE    = E_end - E_start
    and W_in = D + W_dil + dE/T up to the integration error.  P_yy,el comes from
    contact dumps every SAMPLE steps (sampling error checked on the full virial).
    """
    b, kb, inst = production.blocks, production.kblocks, production.inst
    T = production.duration
    w_in_c = GDOT * LX * b[:, 5].mean()
    w_in_k = GDOT * LX * kb[:, 2].mean()
    w_in = w_in_c + w_in_k
    d = (inst[-1, 1:4] - inst[0, 1:4]) / T
    diss = d.sum()
    w_dil_virial = b[:, 6].mean()                   # every step, full virial P_yy
    sm = production.samples
    w_dil_virial_sampled = LX * (sm[:, 1] * sm[:, 2]).mean()
    w_dil_el = LX * (sm[:, 1] * sm[:, 3]).mean()
    w_dil_k = kb[:, 3].mean()
    w_p0 = b[:, 7].mean()
    e0 = inst[0, 4:7]
    e1 = inst[-1, 4:7]
    de = (e1 - e0).sum() / T
    balance = (w_in - diss - w_dil_el - w_dil_k - de) / w_in
    print(f"\npower over T = {T:.1f}: input (S_c + S_k) gdot L H = {w_in:.5f} "
          f"(contact {w_in_c:.5f}, kinetic {w_in_k:.5f}); "
          f"dissipation {diss:.5f} (viscous {d[0]:.5f}, sliding {d[1]:.5f}, release {d[2]:.3e}); "
          f"dilation {w_dil_el + w_dil_k:.5f} (elastic P_yy,el L dH/dt {w_dil_el:.5f}, "
          f"kinetic {w_dil_k:.2e}; with the full virial P_yy {w_dil_virial:.5f} every step, "
          f"{w_dil_virial_sampled:.5f} sampled; P0 L dH/dt {w_p0:.5f}); dE/dt {de:.2e} "
          f"(KE {(e1[0] - e0[0]) / T:.2e}, rotation {(e1[1] - e0[1]) / T:.2e}, "
          f"elastic {(e1[2] - e0[2]) / T:.2e}); "
          f"(input - dissipation)/input = {(w_in - diss) / w_in:+.4f}; "
          f"full balance residual/input = {balance:+.4f}")
    # the sampled dilation work is representative of the every-step one
    assert abs(w_dil_virial_sampled - w_dil_virial) < 0.005 * w_in
    # acceptance: S gamma_dot L H = dissipation rate within 3 % (the difference
    # is mostly the damping of the height, ~1 %)
    assert abs(w_in - diss) < 0.03 * w_in
    # the complete balance closes better (observed +0.6 % with gear/sphere)
    assert abs(balance) < 0.02


# ------------------------------------------------- a flip with atoms past y

FLIP_DECK = DECK_2D + """
region          box prism 0 10 0 10 -0.5 0.5 4.975 0 0
create_box      1 box
create_atoms    1 single 5.0 9.993 0.0
create_atoms    1 single 5.0 0.007 0.0
create_atoms    1 single 1.0 5.0 0.0
set             group all diameter 1.0 density/disc 1.0
velocity        all set 0 0 0
set             atom 1 vx 0.3 vy 0.5
set             atom 2 vx -0.2 vy -0.5
pair_style      cohesive
pair_coeff      * * kn 1000 kt 500 e 0.1 mu 0.4 nc 0 cohesion sqrt
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
timestep        0.01
fix             move all gear/sphere
fix             cell all shear/dilate biperiodic pressure 1 rate 0.1 gp 1e12 flip {flip}
fix             flat all enforce2d
thermo_style    custom step xy f_cell[2] f_cell[5]
thermo_modify   format float %.15g
thermo          1
dump            d all custom 1 atoms.dump id x y vx vy ix iy
dump_modify     d sort id format float %.17g
run             30
"""


@pytest.mark.parametrize("flip", ["yes", "no"])
def test_atoms_wrapped_in_y_get_the_lees_edwards_shift(tmp_path, flip):
    """Free atoms crossing the top and bottom of the cell keep v_x + V i_y.

    Atom 1 leaves through the top and atom 2 through the bottom at step 2;
    neither has moved the half skin yet, so they stay outside the cell until
    the cell flips at step 4 (tilt 4.975 + 0.01 per step passes L/2 = 5 at
    step 3).  Wrapped into the cell by the flip, each must take the velocity
    of its new image cell: v_x -= V through the top (i_y + 1), += V through
    the bottom, exactly as at an ordinary reneighbouring (flip no: at the
    first rebuild, step 7).  Otherwise it moves at V ~ 1 relative to its new
    neighbours.
    """
    run = run_lammps(FLIP_DECK.format(flip=flip), tmp_path, timeout=60)
    frames = read_dump_frames(tmp_path / "atoms.dump")
    assert len(frames) == 31
    thermo = [line.split() for line in run.stdout.splitlines()]
    rows = [r for r in thermo if len(r) == 4 and r[0].isdigit()]
    V = {int(r[0]): float(r[2]) for r in rows}
    flips = {int(r[0]): int(float(r[3])) for r in rows}
    assert flips[30] == (1 if flip == "yes" else 0)
    for atom in (0, 1):
        invariant = [f["vx"][atom] + V[f["step"]] * f["iy"][atom] for f in frames]
        crossed = [f["step"] for f in frames if f["iy"][atom] != 0]
        assert crossed, "the atom never wrapped"
        assert np.allclose(invariant, invariant[0], rtol=0, atol=1e-9), (
            f"atom {atom + 1}: v_x + V i_y jumps at step {crossed[0]} "
            f"(v_x {frames[crossed[0] - 1]['vx'][atom]} -> {frames[crossed[0]]['vx'][atom]}, "
            f"i_y {frames[crossed[0]]['iy'][atom]:.0f}, V = {V[crossed[0]]})")
