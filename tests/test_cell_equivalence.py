# SPDX-License-Identifier: GPL-2.0-or-later
"""Equivalence of runs of the project's own route, fix gear/sphere + fix
shear/dilate biperiodic (issue: Gear / shear cells, point 6).

A dense, sheared, cohesive packing of 200 disks (eta = 1, I = 0.1, pressure
controlled, h0 = P/kn = 1e-3) is prepared and stopped at most 150 steps
before a box flip. From there, 200 steps (through the flip) must give the same positions,
velocities, Gear derivatives and cell height H, to 1e-10 relative, on 1 and
2 MPI ranks and for a run split by write_restart / read_restart (new
process) vs the same 200 steps in one run.  For the split, both sides
rebuild neighbor lists every step and never sort atoms, so that the order of
the force sums is the same and chaos has no round-off to amplify: the only
possible difference is state missing from the restart file.  read_restart
itself moves positions by one unit in the last place (its triclinic
coordinate round trip, 7e-15 here); the contact stiffness turns that into
force differences of kn times as much, so at h0 = 1e-4 the accelerations
after 100 steps differ by 2.7e-10 relative (velocities 1e-11), at
h0 = 1e-3 by 1.5e-11: the stiffness of this test is 1e3.  With Gear the split needs no
special reference: the setup force evaluation of a new run does not enter
the trajectory (the derivatives come from the restart file, the contact
history does not advance in a setup), so the reference is one `run 200`.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import PACKING_200, DECK_2D, read_dump_frames, run_lammps

TOL = 1e-10

PREP = PACKING_200.replace("KN_VALUE", "1.0e3") + """
fix             move all gear/sphere
fix             flat all enforce2d
fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1 gp 10.0
thermo          10000
run             60000
unfix           cell
fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1
run             60000
# stop at most 150 steps before the next flip (tilt grows by V dt per step; V
# follows H, which drifts by ~1 % over the approach: repeat it until close)
variable        togo equal floor((0.5*lx-xy)/(f_cell[2]*dt))
if "${togo} < 150" then "run $(v_togo+20)"
label           approach
run             $(v_togo-100)
if "${togo} > 150" then "jump SELF approach"
print           "PREP $(f_cell[5]) $(v_togo)"
write_restart   prep.restart
"""

CONTINUE = DECK_2D.replace("newton          on", "newton          ${newton}") + """
PROCESSORS
read_restart    ${restart}
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
fix             move all gear/sphere
fix             flat all enforce2d
fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1
thermo          50
"""

FINAL = """
print           "FINAL $(f_cell[1]:%.17g) $(f_cell[5]) $(ly:%.17g) $(xy:%.17g) $(dt:%.17g)"
write_dump      all custom final.dump id xu yu vx vy omegaz f_move[1] f_move[2] f_move[3] f_move[4] f_move[5] f_move[6] modify sort id format float %.17g
"""


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    work = tmp_path_factory.mktemp("cellprep")
    run = run_lammps(PREP, work, timeout=300)
    flips, togo = run.printed("PREP")[0]
    return work / "prep.restart", flips


def _continue(workdir, restart, steps, nprocs=1, newton="on", extra=""):
    deck = CONTINUE.replace("PROCESSORS", "processors 2 1 1" if nprocs == 2 else "")
    run = run_lammps(deck + extra + steps + FINAL, workdir, nprocs=nprocs,
                     variables={"restart": restart, "newton": newton})
    (final,) = run.printed("FINAL")
    return read_dump_frames(workdir / "final.dump")[0], final


COLUMNS = ("xu", "yu", "vx", "vy", "omegaz", "f_move[1]", "f_move[2]", "f_move[3]",
           "f_move[4]", "f_move[5]", "f_move[6]")


def _deviation(a, b, dt):
    """Largest deviation per column, relative to the column's largest magnitude;
    positions relative to the cell length; the jerks b (f_move[3], [4], [6]) on
    their natural scale max|a|/dt: the corrector builds b from the acceleration
    error divided by dt, so b carries the round-off of the accelerations / dt
    (1/(omega dt) ~ 20 times their relative round-off here)."""
    assert np.array_equal(a["id"], b["id"])
    box_x = a["box"][0][1] - a["box"][0][0]
    acc = max(np.max(np.abs(a["f_move[1]"])), np.max(np.abs(a["f_move[2]"])))
    jerk_scale = {"f_move[3]": acc / dt, "f_move[4]": acc / dt,
                  "f_move[6]": np.max(np.abs(a["f_move[5]"])) / dt}
    out = {}
    for col in COLUMNS:
        if col in ("xu", "yu"):
            scale = box_x
        else:
            scale = jerk_scale.get(col, np.max(np.abs(a[col])))
        out[col] = np.max(np.abs(a[col] - b[col])) / scale
    return out


@pytest.fixture(scope="module")
def straight(prepared, tmp_path_factory):
    restart, _ = prepared
    return _continue(tmp_path_factory.mktemp("straight"), restart, "run 200\n")


def test_reference_crosses_a_flip(prepared, straight):
    _, flips_before = prepared
    _, final = straight
    assert final[1] == flips_before + 1, "the 200 steps must contain exactly one box flip"


@pytest.mark.mpi
def test_two_ranks_same_trajectory(prepared, straight, tmp_path):
    restart, _ = prepared
    ref, ref_final = straight
    other, final = _continue(tmp_path, restart, "run 200\n", nprocs=2)
    dev = _deviation(ref, other, ref_final[4])
    print({k: f"{v:.1e}" for k, v in dev.items()})
    assert max(dev.values()) < TOL, dev
    assert abs(final[0] - ref_final[0]) / ref_final[0] < TOL      # H
    assert final[1] == ref_final[1]                               # flips


# same neighbor lists and atom order on both sides of the split: rebuilt at
# every step, never sorted; then nothing but the restart file can differ
SAME_ORDER = "neigh_modify delay 0 every 1 check no\natom_modify sort 0 0.0\n"


def test_restart_split_same_trajectory(prepared, tmp_path):
    restart, _ = prepared
    # write_restart wraps atoms that left the cell during the last step back
    # into it, x - L, where the straight run would wrap them one step later
    # after the predictor, (x + dx) - L: a round-off difference that the
    # contact stiffness turns into 1e-10 of the accelerations.  The straight
    # run therefore also calls write_restart at step 100 (in memory only, it
    # does nothing else to the state)
    ref, ref_final = _continue(tmp_path / "straight", restart,
                               "run 100\nwrite_restart unused.restart\nrun 100\n",
                               extra=SAME_ORDER)
    first = tmp_path / "first"
    run_lammps(CONTINUE.replace("PROCESSORS", "") + SAME_ORDER
               + "run 100\nwrite_restart split.restart\n",
               first, variables={"restart": restart, "newton": "on"})
    split, final = _continue(tmp_path / "second", first / "split.restart", "run 100\n",
                             extra=SAME_ORDER)
    dev = _deviation(ref, split, ref_final[4])
    print({k: f"{v:.1e}" for k, v in dev.items()})
    assert max(dev.values()) < TOL, dev
    assert abs(final[0] - ref_final[0]) / ref_final[0] < TOL
    assert final[1] == ref_final[1]
