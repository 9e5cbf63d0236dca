# SPDX-License-Identifier: GPL-2.0-or-later
"""Static normal law of pair style cohesive (Rognon et al. §3.2, eq. 3.1, Fig. 3).

Physics
-------
In the static limit (``Nv = 0``) the normal force is ``N(h) = Ne + Na`` with
``Ne = kn h`` and

* ``cohesion sqrt`` (eq. 3.1): ``Na = -sqrt(4 kn Nc h)``.  ``N`` has its minimum
  ``-Nc`` at ``h = Nc/kn`` (``dN/dh = 0`` there) and vanishes at the equilibrium
  deflection ``h_c = 4 Nc / kn``; the energy is
  ``E = kn h^2/2 - (2/3) sqrt(4 kn Nc) h^(3/2)``, minimal at ``h_c``;
* ``cohesion dmt``: ``Na = -Nc`` for every ``h > 0``;
* ``cohesion none``: ``N = kn h``.

LAMMPS' ``pair_write`` prints ``i r E F`` with ``F = -dE/dr = fforce * r``, so
for a contact law (``h = r_i + r_j - r``) ``F = +N``: repulsive positive.  The
tables are written with ``%.15g`` and the ``r`` grid is chosen so that
``h = Nc/kn`` and ``h = h_c`` are grid points; every value is compared with the
formula evaluated at ``h = 1 - r`` of the printed ``r`` (two disks of
diameter 1).

Tolerances
----------
* law values, minimum ``-Nc`` at ``Nc/kn``, zero at ``h_c``: 1e-9 relative
  (to ``Nc`` for forces, to ``Nc h_c`` for energies);
* the forces actually applied by ``compute()`` (two disks at rest at given h,
  ``run 0``) and the columns of ``compute contact/local``: 1e-9 relative;
* relaxation: a cohesive pair released at rest reaches ``h = h_c`` within
  1e-6 relative after 30 contact times (the linearised oscillation about
  ``h_c`` has stiffness ``kn/2`` and damping ratio ~0.84 for e = 0.1, so its
  amplitude decays by ~10 per contact time: 30 of them leave only round-off).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DECK_2D, read_dump_frames, run_lammps

KN = 1.0e5
KT = 0.5 * KN
NC = 30.0
MU = 0.4
E_REST = 0.1
H_MIN = NC / KN            # location of the minimum -Nc of the sqrt law
H_C = 4.0 * NC / KN        # equilibrium deflection (N = 0)
REL = 1e-9

# r grid of pair_write: r = R_IN + (1 - R_IN) i/(NPTS-1), spacing 1e-5, so that
# h = 1 - r takes the values 1.6e-3, 1.59e-3, ..., 0 (h_c and Nc/kn included)
R_IN, NPTS = 1.0 - 1.6e-3, 161

HEADER = DECK_2D


def n_sqrt(h):
    return KN * h - np.sqrt(4.0 * KN * NC * h)


def e_sqrt(h):
    return 0.5 * KN * h ** 2 - (2.0 / 3.0) * math.sqrt(4.0 * KN * NC) * h ** 1.5


def read_table(path):
    """Rows (i, r, E, F) of a pair_write table (single section)."""
    rows = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0].isdigit():
            rows.append([float(p) for p in parts])
    return np.array(rows)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """pair_write tables of the three cohesion laws for two disks of diameter 1."""
    work = tmp_path_factory.mktemp("pair_write")
    laws = ("sqrt", "dmt", "none")
    script = HEADER + """
region          box block -4 4 -4 4 -0.5 0.5
create_box      1 box
# pair_write evaluates single() with the radii of the atoms of local index 0, 1
create_atoms    1 single -2.0 0.0 0.0
create_atoms    1 single  2.0 0.0 0.0
set             group all diameter 1.0
set             group all density/disc 1.0
pair_style      cohesive
neighbor        0.2 bin
"""
    for law in laws:
        script += (f"pair_coeff 1 1 kn {KN} kt {KT} e {E_REST} mu {MU} nc {NC} cohesion {law}\n"
                   f"pair_write 1 1 {NPTS} r {R_IN!r} 1.0 {law}.table {law.upper()}\n")
    run_lammps(script, work)
    out = {}
    for law in laws:
        t = read_table(work / f"{law}.table")
        assert t.shape == (NPTS, 4), f"{law}: table has {t.shape} values"
        out[law] = {"r": t[:, 1], "h": 1.0 - t[:, 1], "E": t[:, 2], "F": t[:, 3]}
    return out


def test_sqrt_law_table(tables):
    """eq. (3.1): F = kn h - sqrt(4 kn Nc h), E its potential, F = -dE/dr (repulsive > 0)."""
    t = tables["sqrt"]
    h, F, E = t["h"], t["F"], t["E"]
    inside = h > 1e-12                 # the last point is r = 1: no contact, F = E = 0
    assert inside.sum() == NPTS - 1
    assert F[~inside] == pytest.approx(0.0, abs=1e-300) and E[~inside] == pytest.approx(0.0)
    err_F = np.max(np.abs(F[inside] - n_sqrt(h[inside]))) / NC
    err_E = np.max(np.abs(E[inside] - e_sqrt(h[inside]))) / (NC * H_C)
    print(f"\nsqrt law: max |F - N(h)|/Nc = {err_F:.2e}, max |E - E(h)|/(Nc h_c) = {err_E:.2e}")
    assert err_F <= REL
    assert err_E <= REL
    # sign convention: repulsive (F > 0) beyond h_c, attractive between 0 and h_c
    assert np.all(F[inside & (h > H_C * (1 + 1e-6))] > 0.0)
    assert np.all(F[inside & (h < H_C * (1 - 1e-6))] < 0.0)
    # F = -dE/dr: the energy is minimal where the force changes sign (h = h_c)
    assert h[np.argmin(E)] == pytest.approx(H_C, rel=1e-6)


def test_sqrt_law_minimum_and_zero(tables):
    """Minimum -Nc at h = Nc/kn and N(h_c) = 0, to 1e-9 relative.

    Both deflections are grid points; the grid minimum must sit at Nc/kn, equal
    -Nc, and no grid value may lie below -Nc (beyond round-off).
    """
    t = tables["sqrt"]
    h, F = t["h"], t["F"]
    k_min = int(np.argmin(F))
    k_c = int(np.argmin(np.abs(h - H_C)))
    assert h[k_min] == pytest.approx(H_MIN, rel=1e-9), "the grid minimum is not at Nc/kn"
    assert h[k_c] == pytest.approx(H_C, rel=1e-9)
    err_min = abs(F[k_min] + NC) / NC
    err_zero = abs(F[k_c]) / NC
    print(f"\nmin: N = {F[k_min]!r} at h = {h[k_min]!r} (err {err_min:.2e}); "
          f"N(h_c) = {F[k_c]!r} (err {err_zero:.2e})")
    assert err_min <= REL
    assert err_zero <= REL
    assert np.all(F >= -NC * (1 + REL)), "N below -Nc somewhere"


def test_dmt_and_none_tables(tables):
    """dmt: N = kn h - Nc (Na = -Nc constant); none: N = kn h; energies likewise."""
    for law, na, ea in (("dmt", lambda h: -NC + 0 * h, lambda h: -NC * h),
                        ("none", lambda h: 0 * h, lambda h: 0 * h)):
        t = tables[law]
        h, F, E = t["h"], t["F"], t["E"]
        inside = h > 1e-12
        err_na = np.max(np.abs((F - KN * h)[inside] - na(h[inside]))) / NC
        err_e = np.max(np.abs(E[inside] - 0.5 * KN * h[inside] ** 2 - ea(h[inside]))) / (NC * H_C)
        print(f"\n{law}: max |(F - kn h) - Na|/Nc = {err_na:.2e}, energy err {err_e:.2e}")
        assert err_na <= REL, law
        assert err_e <= REL, law
        assert F[~inside] == pytest.approx(0.0) and E[~inside] == pytest.approx(0.0)


# ----------------------------------------------------------------- compute()

STATIC_H = [H_MIN, H_C, 0.25 * H_MIN, 0.5 * H_C, 2.0 * H_C, 1e-9]


def test_compute_forces_at_rest(tmp_path):
    """Forces applied by compute() and the contact/local columns for disks at rest.

    Pair k (well separated from the others) is placed at deflection h_k along x:
    the x force on its right disk is N(h_k) and its left disk gets -N(h_k).
    """
    lines = [HEADER, "region box block -4 4 -2 %d -0.5 0.5" % (3 * len(STATIC_H)),
             "create_box 1 box"]
    for k, h in enumerate(STATIC_H):
        half = (1.0 - h) / 2.0
        lines.append(f"create_atoms 1 single {-half!r} {3.0 * k} 0.0")
        lines.append(f"create_atoms 1 single {half!r} {3.0 * k} 0.0")
    lines.append(f"""
set             group all diameter 1.0
set             group all density/disc 1.0
velocity        all set 0.0 0.0 0.0
pair_style      cohesive
pair_coeff      1 1 kn {KN} kt {KT} e {E_REST} mu {MU} nc {NC} cohesion sqrt
neighbor        0.2 bin
fix             int all nve/sphere disc
fix             flat all enforce2d
compute         c all contact/local
dump            a all custom 1 atoms.dump id x y fx fy tqz
dump_modify     a sort id format float %.17g
dump            l all local 1 contacts.dump c_c[*]
dump_modify     l format float %.17g colname 1 id1 colname 2 id2 colname 3 bx colname 4 by colname 5 Ne colname 6 Nv colname 7 Na colname 8 T colname 9 delta colname 10 sliding colname 11 birth
run             0
print           "NCONTACT $(c_c)"
""")
    run = run_lammps("\n".join(lines), tmp_path)
    assert run.printed("NCONTACT") == [[float(len(STATIC_H))]]

    (atoms,) = read_dump_frames(tmp_path / "atoms.dump")
    (contacts,) = read_dump_frames(tmp_path / "contacts.dump")
    x, fx, fy, tq = atoms["x"], atoms["fx"], atoms["fy"], atoms["tqz"]
    worst = 0.0
    for k, _ in enumerate(STATIC_H):
        left, right = 2 * k, 2 * k + 1
        h = 1.0 - (x[right] - x[left])      # deflection of the positions LAMMPS holds
        n = n_sqrt(h)
        err = max(abs(fx[right] - n), abs(fx[left] + n)) / NC
        worst = max(worst, err)
        assert err <= REL, (k, h, fx[right], n)
        assert fy[left] == 0.0 and fy[right] == 0.0 and tq[left] == 0.0 and tq[right] == 0.0

        row = np.flatnonzero((contacts["id1"] + contacts["id2"]) == (left + 1) + (right + 1))
        assert row.size == 1
        c = {key: contacts[key][row[0]] for key in contacts if key not in ("step", "box")}
        assert {c["id1"], c["id2"]} == {left + 1.0, right + 1.0}
        sign = 1.0 if c["id1"] == left + 1 else -1.0    # branch vector r_id2 - r_id1
        assert c["bx"] == pytest.approx(sign * (1.0 - h), rel=1e-14) and c["by"] == 0.0
        assert c["Ne"] == pytest.approx(KN * h, rel=REL)
        assert c["Na"] == pytest.approx(-math.sqrt(4 * KN * NC * h), rel=REL)
        assert c["Nv"] == 0.0 and c["T"] == 0.0 and c["delta"] == 0.0
        assert c["sliding"] == 0.0 and c["birth"] == 0.0
    print(f"\ncompute(): max |f - N(h)|/Nc = {worst:.2e}")


# ----------------------------------------------------------------- relaxation

RELAX_DECK = HEADER + """
region          box block -4 4 -4 4 -0.5 0.5
create_box      1 box
create_atoms    1 single {x1!r} {y1!r} 0.0
create_atoms    1 single {x2!r} {y2!r} 0.0
set             atom 1 diameter {d1}
set             atom 2 diameter {d2}
set             group all density/disc 1.0
velocity        all set 0.0 0.0 0.0
pair_style      cohesive
pair_coeff      1 1 kn {kn} kt {kt} e {e} mu {mu} nc {nc} cohesion sqrt
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
fix             int all nve/sphere disc
fix             flat all enforce2d
compute         c all contact/local
compute         Ne all reduce sum c_c[5] inputs local
compute         Nv all reduce sum c_c[6] inputs local
compute         Na all reduce sum c_c[7] inputs local
timestep        {dt!r}
thermo_style    custom step c_c c_Ne c_Nv c_Na
thermo          {thermo}
fix             out all print {thermo} "RELAX $(step) $(c_c) $(x[1]:%.17g) $(y[1]:%.17g) $(x[2]:%.17g) $(y[2]:%.17g) $(vx[1]:%.17g) $(vy[1]:%.17g) $(vx[2]:%.17g) $(vy[2]:%.17g) $(c_Ne:%.17g) $(c_Nv:%.17g) $(c_Na:%.17g)"
run             {nsteps}
"""

RELAX_TC = 30          # contact times simulated
RELAX_STEPS_PER_TC = 100
RELAX_TOL = 1e-6


@pytest.mark.parametrize("d1,d2,h0_over_hc,angle", [(1.0, 1.0, 0.01, 0.0),
                                                    (0.8, 1.2, 1.5, 40.0)])
def test_relaxation_to_hc(tmp_path, d1, d2, h0_over_hc, angle):
    """A pair released at rest (h0 = 0.01 h_c: pulled in; 1.5 h_c: pushed out) relaxes to h_c.

    1.5 h_c is below the deflection whose static energy equals that of the open
    contact, so the pair cannot separate even without damping.
    """
    r1, r2 = d1 / 2, d2 / 2
    m1, m2 = math.pi * r1 ** 2, math.pi * r2 ** 2
    m_ij = m1 * m2 / (m1 + m2)
    tc = math.sqrt(m_ij * (math.pi ** 2 + math.log(E_REST) ** 2) / KN)
    dt = tc / RELAX_STEPS_PER_TC
    nsteps = RELAX_TC * RELAX_STEPS_PER_TC
    h0 = h0_over_hc * H_C
    ux, uy = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    sep = r1 + r2 - h0
    run = run_lammps(RELAX_DECK.format(x1=-0.5 * sep * ux, y1=-0.5 * sep * uy,
                                       x2=0.5 * sep * ux, y2=0.5 * sep * uy, d1=d1, d2=d2,
                                       kn=KN, kt=KT, e=E_REST, mu=MU, nc=NC, dt=dt,
                                       thermo=RELAX_STEPS_PER_TC // 10, nsteps=nsteps),
                     tmp_path)
    rows = np.array(run.printed("RELAX"))
    assert np.all(rows[:, 1] == 1.0), "the contact opened"
    p1, p2 = rows[:, 2:4], rows[:, 4:6]
    h = r1 + r2 - np.hypot(*(p2 - p1).T)
    assert h[0] == pytest.approx(h0, rel=1e-9)
    # the contact does relax: it was far from h_c and moved towards it
    assert abs(h[0] - H_C) > 0.1 * H_C
    err = abs(h[-1] / H_C - 1.0)
    vmax = np.max(np.abs(rows[-1, 6:10]))
    ne, nv, na = rows[-1, 10:13]
    print(f"\nrelaxation from {h0_over_hc} h_c: |h/h_c - 1| = {err:.2e}, |v| = {vmax:.1e}, "
          f"Ne+Na = {ne + na:.1e}, Nv = {nv:.1e}")
    assert err <= RELAX_TOL
    # static equilibrium of the contact law: Ne = -Na = kn h_c = 4 Nc, no damping force
    assert ne == pytest.approx(4.0 * NC, rel=RELAX_TOL)
    assert abs(ne + na) <= RELAX_TOL * NC
    assert abs(nv) <= RELAX_TOL * NC
