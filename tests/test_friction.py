# SPDX-License-Identifier: GPL-2.0-or-later
"""Coulomb friction of pair style cohesive (Rognon et al. §3.2, eqs. 3.2-3.3).

Physics
-------
The tangential force is ``T = kt delta_e`` with ``delta_e`` the elastic part of
the tangential relative displacement: it grows as ``int V_T dt`` with
``V_T = t_ij . (v_i - v_j) + r_i w_i + r_j w_j`` while the contact sticks,
and is bounded by the Coulomb condition (3.2) ``|T| <= mu Ne`` written with the
*elastic part* ``Ne = kn h`` of the normal force only, not with the total
``N = Ne + Nv + Na``.  While sliding ``|T| = mu Ne`` and ``T`` has the sign of
``V_T`` (positive dissipation).  ``delta_e`` vanishes when the contact opens,
so a new contact starts from ``delta = 0`` with a new birth step.  The force
on ``j`` is ``N n_ij + T t_ij`` and both grains get the torque ``-r T``.

Two set-ups, both with ``kn = 1e5, kt = kn/2, mu = 0.4, Nc = 30`` (sqrt law)
so that ``mu |N|`` differs from ``mu Ne`` by far more than round-off (the test
asserts it), i.e. a bound written with ``N`` would be caught:

* kinematic (exact): two disks with fixed centres at ``h = h_c/2`` spin at
  imposed rates (no integrator), so ``V_T = r_1 w_1 + r_2 w_2`` is constant and
  ``delta`` after k steps is exactly ``k V_T dt`` until sliding; the spin is
  then reversed (the contact sticks again, then slides the other way; the
  history must survive between runs), the disks are pulled apart and put back
  with ``displace_atoms`` between runs (new contact, ``delta`` restarts at 0).
* dynamic: a disk pressed on a fixed disk by a constant load (``fix addforce``)
  and dragged at constant tangential velocity (``fix setforce`` on x, ``fix
  nve``: translation only, so no rolling), then pulled off and pressed again
  within the same run and the same neighbor list (so that only the reset of
  the history on opening, not a rebuilt list, gives the new contact
  ``delta = 0``).
  ``delta`` is compared with ``sum V_T dt`` rebuilt from the dumped positions,
  velocities and forces (``V_T`` uses the half-step velocity
  ``v(n-1) + dt f(n-1)/(2m)`` with which velocity Verlet evaluates the force).

Tolerances
----------
* Coulomb bound at every step: ``|T| <= mu Ne + 1e-12`` (force units);
* sliding: ``|T| = mu Ne`` within 1e-12 relative;
* sticking: applied ``T`` (from the torque on a grain) ``= kt delta`` and
  ``delta = sum V_T dt``: 1e-12 relative to ``mu Ne / kt`` in the kinematic case
  (exact arithmetic up to round-off), 1e-9 in the dynamic case (rebuilt from
  dumped states);
* new contact: ``delta`` at its first step equals that step's ``V_T dt`` (same
  tolerances) and its birth step is the step at which it formed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DECK_2D, read_dump_frames, run_lammps

KN, KT, MU, NC, E_REST = 1.0e5, 5.0e4, 0.4, 30.0, 0.1
H_C = 4.0 * NC / KN
BOUND_ABS = 1e-12

HEADER = DECK_2D + """region          box block -4 4 -4 4 -0.5 0.5
create_box      1 box
"""

# the step-sampled law (substep no): the reconstruction delta = sum V_T dt
# counts whole steps, while the default weights the steps where a contact
# begins or ends by their fraction in contact (tested in test_gear.py)
PAIR = f"""
pair_style      cohesive substep no
pair_coeff      1 1 kn {KN} kt {KT} e {E_REST} mu {MU} nc {NC} cohesion sqrt
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
compute         c all contact/local
dump            a all custom 1 atoms.dump id x y vx vy omegaz fx fy tqz radius mass
dump_modify     a sort id format float %.17g
dump            l all local 1 contacts.dump c_c[*]
dump_modify     l format float %.17g colname 1 id1 colname 2 id2 colname 3 bx colname 4 by colname 5 Ne colname 6 Nv colname 7 Na colname 8 T colname 9 delta colname 10 sliding colname 11 birth
"""


def load(workdir):
    """Per step: the two atoms (sorted by id) and the contact row (or None).

    A step dumped twice (end of one run and setup of the next) keeps the last.
    """
    atoms = {f["step"]: f for f in read_dump_frames(workdir / "atoms.dump")}
    contacts = {}
    for f in read_dump_frames(workdir / "contacts.dump"):
        n = len(f.get("id1", []))
        assert n <= 1, "two disks make at most one contact"
        contacts[f["step"]] = ({k: float(v[0]) for k, v in f.items() if k not in ("step", "box")}
                               if n else None)
    steps = sorted(atoms)
    assert steps == sorted(contacts) and steps == list(range(steps[0], steps[-1] + 1))
    return steps, atoms, contacts


def geometry(frame, c):
    """n_ij, t_ij, radii and masses (i = id1, j = id2) of contact row c at this frame."""
    i, j = int(c["id1"]) - 1, int(c["id2"]) - 1
    b = np.array([frame["x"][j] - frame["x"][i], frame["y"][j] - frame["y"][i]])
    assert b == pytest.approx([c["bx"], c["by"]], rel=1e-14, abs=1e-15)
    n = b / np.hypot(*b)
    t = np.array([-n[1], n[0]])
    return i, j, n, t


def check_coulomb(contacts, label):
    """|T| <= mu Ne + 1e-12 at every step; sliding rows: |T| = mu Ne.

    Returns the worst excess |T| - mu Ne, the number of sliding rows and how
    many of them discriminate the paper's bound from a bound mu |N| with the
    total normal force (|mu |N| - mu Ne| > 10 % of mu Ne there).
    """
    worst, nslide, ndiscriminating = -np.inf, 0, 0
    for step, c in contacts.items():
        if c is None:
            continue
        bound = MU * c["Ne"]
        worst = max(worst, abs(c["T"]) - bound)
        assert abs(c["T"]) <= bound + BOUND_ABS, (label, step, c)
        if c["sliding"] == 1.0:
            nslide += 1
            assert abs(c["T"]) == pytest.approx(bound, rel=1e-12), (label, step, c)
            n_total = c["Ne"] + c["Nv"] + c["Na"]
            # the paper's bound uses Ne only: count the rows where mu |N| is far from it
            ndiscriminating += abs(MU * abs(n_total) - bound) > 0.1 * bound
        else:
            assert c["sliding"] == 0.0
    return worst, nslide, ndiscriminating


# --------------------------------------------------------------- kinematic

R1, R2 = 0.6, 0.4            # bottom (id 1) and top (id 2) radii
W1, W2 = 0.1, 0.13           # spins: V_T = r1 w1 + r2 w2 = 0.112
DT_KIN = 1.0e-4
ANGLE = math.radians(70.0)   # direction of the line of centres
H0 = 0.5 * H_C               # Ne = 60, Na = -84.85, N = -24.85: mu Ne = 24, mu |N| = 9.9
RUN_A, RUN_B, RUN_C, RUN_D = 80, 120, 5, 20
LIFT = 0.01                  # > H0: opens the contact


def test_kinematic_stick_slip_reverse_reopen(tmp_path):
    """Exact stick, slide, reversal and re-contact with constant imposed spins."""
    ux, uy = math.cos(ANGLE), math.sin(ANGLE)
    dist = R1 + R2 - H0
    script = HEADER + f"""
create_atoms    1 single 0.0 0.0 0.0
create_atoms    1 single {dist * ux!r} {dist * uy!r} 0.0
set             atom 1 diameter {2 * R1}
set             atom 2 diameter {2 * R2}
set             group all density/disc 1.0
velocity        all set 0.0 0.0 0.0
set             atom 1 omega 0.0 0.0 {W1}
set             atom 2 omega 0.0 0.0 {W2}
group           top id 2
timestep        {DT_KIN}
{PAIR}
# no time integration: centres and spins stay as imposed
run             {RUN_A}
set             atom 1 omega 0.0 0.0 {-W1}
set             atom 2 omega 0.0 0.0 {-W2}
run             {RUN_B}
displace_atoms  top move {LIFT * ux!r} {LIFT * uy!r} 0.0
run             {RUN_C}
displace_atoms  top move {-LIFT * ux!r} {-LIFT * uy!r} 0.0
run             {RUN_D}
"""
    run_lammps(script, tmp_path)
    steps, atoms, contacts = load(tmp_path)
    end_a, end_b, end_c = RUN_A, RUN_A + RUN_B, RUN_A + RUN_B + RUN_C
    assert steps[0] == 0 and steps[-1] == end_c + RUN_D
    vt = R1 * W1 + R2 * W2

    c0 = contacts[0]
    ne, na = KN * H0, -math.sqrt(4 * KN * NC * H0)
    assert c0["Ne"] == pytest.approx(ne, rel=1e-9) and c0["Na"] == pytest.approx(na, rel=1e-9)
    delta_max = MU * c0["Ne"] / KT      # Ne of the positions LAMMPS holds (constant here)
    worst_stick = 0.0

    expected = {}                       # step -> (delta, birth)
    d = 0.0
    for s in range(0, end_b + 1):       # runs A and B: one contact, born at step 0
        if s > 0:
            d += (vt if s <= end_a else -vt) * DT_KIN
            d = max(-delta_max, min(delta_max, d))
        expected[s] = (d, 0.0)
    for s in range(end_c + 1, end_c + RUN_D + 1):   # new contact formed at setup of run D
        expected[s] = ((s - end_c) * (-vt) * DT_KIN, float(end_c))

    nstick = {"A": 0, "B": 0, "D": 0}
    for s in steps:
        c, f = contacts[s], atoms[s]
        if end_b < s <= end_c:
            assert c is None, f"step {s}: the disks were pulled apart"
            continue
        assert c is not None, f"step {s}: contact missing"
        d_exp, birth = expected[s]
        assert c["birth"] == birth, (s, c)
        sliding = abs(d_exp) >= delta_max
        assert c["sliding"] == float(sliding and s != 0 and s != end_c), (s, c, d_exp)
        i, j, n, t = geometry(f, c)
        # force and torques actually applied: F_j = N n + T t, F_i = -F_j, torques -r T
        T_applied = -f["tqz"][j] / f["radius"][j]
        assert -f["tqz"][i] / f["radius"][i] == pytest.approx(T_applied, rel=1e-13, abs=1e-13)
        assert T_applied == pytest.approx(c["T"], rel=1e-13, abs=1e-13)
        fj = np.array([f["fx"][j], f["fy"][j]])
        fi = np.array([f["fx"][i], f["fy"][i]])
        assert fj == pytest.approx(-fi, rel=1e-13, abs=1e-12)
        assert fj @ n == pytest.approx(c["Ne"] + c["Na"], rel=1e-12)   # Nv = 0: at rest
        assert fj @ t == pytest.approx(T_applied, rel=1e-12, abs=1e-12)
        assert c["Nv"] == 0.0
        if not sliding:
            nstick["A" if s <= end_a else "B" if s <= end_b else "D"] += 1
            err = max(abs(c["delta"] - d_exp), abs(T_applied / KT - d_exp)) / delta_max
            worst_stick = max(worst_stick, err)
            assert err <= 1e-12, (s, c, d_exp)
        else:
            assert c["T"] == pytest.approx(math.copysign(MU * c["Ne"], d_exp), rel=1e-12)
            assert c["delta"] == pytest.approx(math.copysign(delta_max, d_exp), rel=1e-9)

    worst, nslide, ndisc = check_coulomb(contacts, "kinematic")
    assert ndisc == nslide      # mu |N| = 9.9 vs mu Ne = 24 at every step
    print(f"\nkinematic: stick steps {nstick}, sliding steps {nslide}, "
          f"max(|T| - mu Ne) = {worst:.2e}, max stick delta error / delta_max = {worst_stick:.2e}")
    # every regime was visited: stick then slide, reversed stick then slide, new contact
    assert nstick["A"] >= 30 and nstick["B"] >= 60 and nstick["D"] == RUN_D
    assert nslide >= 50
    assert contacts[end_a]["sliding"] == 1.0 and contacts[end_a]["T"] > 0
    assert contacts[end_b]["sliding"] == 1.0 and contacts[end_b]["T"] < 0


# ----------------------------------------------------------------- dynamic

LOAD, PULL, LOAD_BACK, V_DRAG = 10.0, 60.0, 100.0, 0.05
M_DISK = math.pi * 0.25                       # d = 1, areal density 1
TC = math.sqrt(0.5 * M_DISK * (math.pi ** 2 + math.log(E_REST) ** 2) / KN)
DT_DYN = TC / 100
RUN_EQ, RUN_DRAG, RUN_PULL, RUN_BACK = 2000, 2000, 200, 1300


def test_dynamic_drag_under_load(tmp_path):
    """Pressed and dragged disk: stick then slide at mu Ne, then pulled off and re-pressed.

    After the equilibration under the load, drag, pull-off and return happen in
    one run without any neighbor-list rebuild, so the re-formed contact reuses
    the very history slot of the old one: only the reset on opening gives it
    delta = 0 (a rebuild, e.g. at the setup of a new run, would hide a missing
    reset).
    """
    # static equilibrium under the load: kn h - sqrt(4 kn Nc h) = LOAD
    h_eq = (math.sqrt(NC) + math.sqrt(NC + LOAD)) ** 2 / KN
    s_drag = RUN_EQ
    s_pull = s_drag + RUN_DRAG
    s_back = s_pull + RUN_PULL
    script = HEADER + f"""
create_atoms    1 single 0.0 0.0 0.0
create_atoms    1 single 0.0 {1.0 - 1.1 * h_eq!r} 0.0
set             group all diameter 1.0
set             group all density/disc 1.0
velocity        all set 0.0 0.0 0.0
group           top id 2
timestep        {DT_DYN!r}
{PAIR}
# load on the top disk: press, then pull off, then press harder
variable        fy equal "-{LOAD} + (step > {s_pull})*(step <= {s_back})*{PULL + LOAD} - (step > {s_back})*{LOAD_BACK - LOAD}"
# bottom disk: not integrated (fixed, v = w = 0); top disk: translation only
fix             int top nve
fix             flat all enforce2d
fix             load top addforce 0.0 v_fy 0.0
fix             drag top setforce 0.0 NULL 0.0
run             {RUN_EQ}
set             atom 2 vx {V_DRAG}
run             {RUN_DRAG + RUN_PULL + RUN_BACK}
"""
    run = run_lammps(script, tmp_path)
    builds = [line for line in run.stdout.splitlines() if line.startswith("Neighbor list builds")]
    assert builds[-1].split("=")[1].strip() == "0", "drag/pull/return must not rebuild the lists"
    steps, atoms, contacts = load(tmp_path)
    assert steps[-1] == s_back + RUN_BACK

    # equilibrium under load reached, no tangential history yet
    c = contacts[s_drag]
    assert c["Ne"] == pytest.approx(KN * h_eq, rel=1e-6) and c["delta"] == 0.0
    for s in steps:      # bottom disk fixed, no disk spins
        f = atoms[s]
        assert f["vx"][0] == 0.0 and f["vy"][0] == 0.0 and np.all(f["omegaz"] == 0.0)

    def vt_half(s, c):
        """V_T with which the force of step s was computed (half-step velocities)."""
        i, j, n, t = geometry(atoms[s], c)
        prev = atoms[s - 1]
        v = np.array([[prev["vx"][k] + 0.5 * DT_DYN * prev["fx"][k] / prev["mass"][k],
                       prev["vy"][k] + 0.5 * DT_DYN * prev["fy"][k] / prev["mass"][k]]
                      for k in range(2)])
        v[0] = 0.0                                   # bottom disk: not integrated
        if s == s_drag + 1:
            v[1, 0] = V_DRAG                         # set between the runs
        return t @ (v[i] - v[j])

    # --- drag: sticking until the first sliding step, delta = sum V_T dt
    drag = list(range(s_drag + 1, s_pull + 1))
    assert all(contacts[s] is not None for s in drag), "contact lost while dragging"
    slide = [s for s in drag if contacts[s]["sliding"] == 1.0]
    assert slide, "never slid"
    first_slide = slide[0]
    assert slide == list(range(first_slide, s_pull + 1)), "steady drag must keep sliding"
    delta, worst_stick = 0.0, 0.0
    delta_scale = MU * KN * h_eq / KT
    for s in drag:
        c, f = contacts[s], atoms[s]
        vt = vt_half(s, c)
        i, j, n, t = geometry(f, c)
        T_applied = -f["tqz"][0] / f["radius"][0]      # torque on the free bottom disk
        assert T_applied == pytest.approx(c["T"], rel=1e-13, abs=1e-13)
        f_bottom_t = np.array([f["fx"][0], f["fy"][0]]) @ t
        assert f_bottom_t == pytest.approx(T_applied if j == 0 else -T_applied,
                                           rel=1e-12, abs=1e-12)
        trial = delta + vt * DT_DYN
        if s < first_slide:
            delta = trial
            err = max(abs(c["delta"] - delta), abs(T_applied / KT - delta)) / delta_scale
            worst_stick = max(worst_stick, err)
            assert err <= 1e-9, (s, c, delta)
        else:
            if s == first_slide:      # slides exactly when kt (delta + V_T dt) exceeds mu Ne
                assert KT * abs(trial) >= MU * c["Ne"] * (1 - 1e-9), (s, c, trial)
            assert vt > 0 and c["T"] > 0, "sliding friction must oppose the motion"
            delta = c["delta"]
    nstick_drag = first_slide - s_drag - 1
    # sticking lasted about mu Ne / (kt V) (the contact tilts a little while dragged)
    assert nstick_drag * DT_DYN * V_DRAG == pytest.approx(delta_scale, rel=0.05)

    # --- pull-off: the contact opens
    assert contacts[s_back] is None, "the pull did not open the contact"
    back = [s for s in range(s_back + 1, steps[-1] + 1) if contacts[s] is not None]
    assert back, "the disk did not come back"
    s_new = back[0]
    assert all(contacts[s] is None for s in range(s_back, s_new))
    # --- pressed again: a new contact, born when it forms, starting from delta = 0
    c = contacts[s_new]
    assert c["birth"] == float(s_new) and c["sliding"] == 0.0
    vt = vt_half(s_new, c)
    assert abs(c["delta"] - vt * DT_DYN) <= 1e-9 * delta_scale, (c, vt * DT_DYN)
    assert abs(c["delta"]) < 0.01 * delta_scale   # not the old delta of the dragged contact
    # the new contact stays closed, sticks (delta = sum V_T dt) and then slides again
    assert back == list(range(s_new, steps[-1] + 1))
    assert all(contacts[s]["birth"] == float(s_new) for s in back)
    delta, nstick_back = 0.0, 0
    for s in back:
        c = contacts[s]
        if c["sliding"] == 1.0:
            break
        delta += vt_half(s, c) * DT_DYN
        nstick_back += 1
        assert abs(c["delta"] - delta) <= 1e-9 * delta_scale, (s, c, delta)
    assert nstick_back >= 10 and contacts[back[-1]]["sliding"] == 1.0

    worst, nslide, ndisc = check_coulomb(contacts, "dynamic")
    assert ndisc >= 0.9 * nslide
    ne = contacts[s_pull]
    print(f"\ndynamic: stick steps {nstick_drag}, sliding steps {nslide}, "
          f"max(|T| - mu Ne) = {worst:.2e}, max stick delta error / delta_max = {worst_stick:.2e}, "
          f"at the end of the drag mu Ne = {MU * ne['Ne']:.3f} vs mu N = "
          f"{MU * (ne['Ne'] + ne['Nv'] + ne['Na']):.3f}; new contact at step {s_new}, "
          f"sticks {nstick_back} steps")
    assert nslide >= 1000
