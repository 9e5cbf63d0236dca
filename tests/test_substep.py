# SPDX-License-Identifier: GPL-2.0-or-later
"""The sub-step contact time of pair cohesive (docs/pair_cohesive.md).

* Its reach test: the per-pair bound (``reach pair``, the default) never
  leaves out a pair whose fraction phi of the step in contact is > 0.  On a
  dense, sheared, cohesive packing (the equivalence tests' 200 disks, shear
  streaming included) 300 steps with ``reach pair``, ``reach global`` (the
  bound of earlier versions: the fastest atom's speed times dt for every pair)
  and ``reach all`` (every neighbour entry evaluated) give the same
  positions, velocities, rotation rates and dissipation tallies to the bit.
* Its energy: in a step where a contact begins or ends the pair energy is
  the mean of the law's energy over the step, phi times the mean of U(u) for
  u from 0 to h_end (pairs still apart at the step included), as its force is
  the mean of the law's force; ``run 0`` on two disks at set gaps and speeds
  checks it against the formula.  Over whole binary collisions the kinetic
  energy lost equals the tallied dissipation (``compute pair cohesive``:
  viscous work phi N_v dh/dt dt, sliding, spring release) with and without the
  sub-step model, at the paper's dt and every onset phase: the sub-step
  elastic and cohesive force does no net work.
"""

from __future__ import annotations

import math

import pytest

from conftest import RESTART_2D, DECK_2D, run_lammps
from test_equivalence import PREP

CONTINUE = RESTART_2D + """
pair_style      cohesive substep ${substep} reach ${reach}
pair_coeff      1 1 kn 1.0e4 kt 5.0e3 e 0.1 mu 0.4 nc 1.0
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
fix             move all nve/sphere disc
fix             flat all enforce2d
fix             cell all deform 1 xy erate 0.1 remap v flip yes
compute         diss all pair cohesive
thermo_style    custom step pe c_diss[1] c_diss[2] c_diss[3]
thermo_modify   format float %.17g
thermo          50
run             300
print           "DISS $(c_diss[1]:%.17g) $(c_diss[2]:%.17g) $(c_diss[3]:%.17g)"
write_dump      all custom final.dump id x y vx vy omegaz fx fy tqz modify sort id format float %.17g
"""


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    work = tmp_path_factory.mktemp("prep")
    run_lammps(PREP, work)
    return work / "prep.restart"


def _continue(workdir, restart, substep, reach):
    run = run_lammps(CONTINUE, workdir, variables={"restart": restart, "substep": substep,
                                                   "reach": reach})
    return (workdir / "final.dump").read_text(), [float(x) for x in run.printed("DISS")[0]]


def test_reach_bounds_give_the_same_trajectory(prepared, tmp_path):
    runs = {reach: _continue(tmp_path / reach, prepared, "yes", reach)
            for reach in ("pair", "global", "all")}
    dump, diss = runs["pair"]
    print(f"\ndissipation after 300 steps (viscous, sliding, release): {diss}")
    for reach in ("global", "all"):
        assert runs[reach][0] == dump, f"reach {reach}: trajectory differs from reach pair"
        assert runs[reach][1] == diss, f"reach {reach}: tallies differ from reach pair"
    # and the step-sampled law differs from it (the comparison can tell)
    other, diss_no = _continue(tmp_path / "no", prepared, "no", "pair")
    assert other != dump and diss_no != diss


# ------------------------------------------------------------ energy

KN = 1.0e4
TWO = DECK_2D + """region          box block -4 4 -4 4 -0.5 0.5
create_box      1 box
create_atoms    1 single {x1!r} 0.0 0.0
create_atoms    1 single {x2!r} 0.0 0.0
set             group all diameter 1.0
set             group all density/disc 1.0
velocity        all set 0.0 0.0 0.0
set             atom 1 vx {v1!r}
set             atom 2 vx {v2!r}
pair_style      cohesive substep {substep}
pair_coeff      1 1 kn {kn!r} kt {kt!r} e {e!r} mu 0.4 nc {nc!r} cohesion {law}
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
timestep        {dt!r}
compute         ep all pe pair
compute         diss all pair cohesive
compute         c all contact/local
"""


def law_energy(law: str, nc: float, h: float) -> float:
    """U(h) of docs/pair_cohesive.md (no tangential part)."""
    u = 0.5 * KN * h * h
    if law == "sqrt":
        u -= (2.0 / 3.0) * math.sqrt(4.0 * KN * nc) * h ** 1.5
    elif law == "dmt":
        u -= nc * h
    return u


def substep_energy(law: str, nc: float, h: float, vn: float, dt: float) -> float:
    """phi times the mean of U(u), u from 0 to h_end = |vn| phi dt."""
    phi = min(1.0, max(0.0, 0.5 + h / (abs(vn) * dt)))
    if phi == 1.0:
        return law_energy(law, nc, h)
    H = abs(vn) * phi * dt
    u = KN * H * H / 6.0
    if law == "sqrt":
        u -= (4.0 / 15.0) * math.sqrt(4.0 * KN * nc) * H ** 1.5
    elif law == "dmt":
        u -= 0.5 * nc * H
    return phi * u


@pytest.mark.parametrize("law,nc", [("none", 0.0), ("sqrt", 2.0), ("dmt", 2.0)])
def test_pair_energy_of_the_substep_steps(tmp_path, law, nc):
    """run 0 on two disks closing at 1 d/tau: the pair energy at gaps inside
    and outside |vn| dt/2, on both sides of h = 0."""
    dt = 0.01
    vn = 1.0
    a = 0.5 * vn * dt
    # deflections h = R_i + R_j - r: apart beyond reach, apart within reach,
    # touching within a half step, touching deeper
    for k, h in enumerate((-1.5 * a, -0.6 * a, -0.2 * a, 0.3 * a, 0.9 * a, 2.0 * a)):
        r = 1.0 - h
        for substep in ("yes", "no"):
            run = run_lammps(TWO.format(x1=-0.5 * r, x2=0.5 * r, v1=0.5 * vn, v2=-0.5 * vn, kn=KN,
                                        kt=0.5 * KN, e=0.5, nc=nc, law=law, dt=dt, substep=substep)
                             + 'run 0\nprint "PE $(c_ep:%.17g) $(c_c)"\n',
                             tmp_path / f"h{k}_{substep}")
            pe, ncontacts = run.printed("PE")[0]
            assert ncontacts == (1 if h > 0 else 0)
            want = (substep_energy(law, nc, h, vn, dt) if substep == "yes"
                    else (law_energy(law, nc, h) if h > 0 else 0.0))
            print(f"{law} h = {h / a:+.1f} vn dt/2, substep {substep}: pe = {pe:.10g}, expected {want:.10g}")
            assert pe == pytest.approx(want, rel=1e-9, abs=1e-300)   # cancellation of the two terms
            if substep == "yes" and -a < h < a:
                assert pe != 0.0


COLLIDE = TWO + """fix             move all gear/sphere
thermo_style    custom step ke pe c_diss[1] c_diss[2] c_diss[3]
thermo_modify   norm no
thermo          {nsteps}
run             {nsteps}
print           "END $(ke:%.17g) $(c_ep:%.17g) $(c_diss[1]:%.17g) $(c_diss[2]:%.17g) $(c_diss[3]:%.17g) $(c_c)"
"""


@pytest.mark.parametrize("substep", ["yes", "no"])
@pytest.mark.parametrize("law,nc,e", [("none", 0.0, 0.1), ("none", 0.0, 0.5), ("sqrt", 1.0, 0.5)])
def test_collision_energy_balance(tmp_path, substep, law, nc, e):
    """Head-on collisions of two equal disks (gear/sphere, dt = tau_c/50),
    the onset at 8 phases within a step: kinetic energy after separation +
    tallied dissipation = initial kinetic energy."""
    m = math.pi / 4.0
    tauc = math.sqrt(m * (math.pi ** 2 + math.log(0.1) ** 2) / (4.0 * KN))
    dt = tauc / 50.0
    ke0 = 0.5 * m * 0.5 ** 2 * 2
    worst = 0.0
    for k in range(8):
        gap = 0.02 + (k / 8.0) * dt
        nsteps = int(round((gap + 3.0 * tauc) / dt))
        run = run_lammps(COLLIDE.format(x1=-0.5 * (1 + gap), x2=0.5 * (1 + gap), v1=0.5, v2=-0.5, kn=KN,
                                        kt=0.5 * KN, e=e, nc=nc, law=law, dt=dt, substep=substep,
                                        nsteps=nsteps), tmp_path / f"p{k}")
        ke, pe, dv, df, dr, ncontacts = run.printed("END")[0]
        assert ncontacts == 0 and pe == 0.0, "the disks must have separated"
        assert dv > 0.1 * ke0
        worst = max(worst, abs(ke + dv + df + dr - ke0) / ke0)
    print(f"\nsubstep {substep} {law} e = {e}: largest |KE_end + D - KE_0|/KE_0 over 8 phases = {worst:.2e}")
    assert worst < 2e-3
