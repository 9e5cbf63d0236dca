# SPDX-License-Identifier: GPL-2.0-or-later
"""fix gear/sphere neighcheck S: LAMMPS's neighbour-list distance check only
when the atoms and the box could have used up the skin.

With `neigh_modify delay 0 every 1 check yes` LAMMPS compares every atom's
displacement since the last build with half the skin (less the box
deformation) at every step.  neighcheck measures, when a check is due, the
margin left (largest displacement since the build and box corner motion,
all ranks) and the largest speed and acceleration, and skips the checks of
the steps that use at most a fraction S of that margin; near the trigger
LAMMPS checks every step again.  A skip that let the margin run out counts
as a dangerous build.

- the dense sheared cohesive packing of test_equivalence (gear/sphere, fix
  deform at constant height, through a flip): the same trajectory as the
  every-step check to 1e-10, the same number of builds, no dangerous build,
  most checks skipped, on 1 and 2 ranks;
- the pressure-controlled Lees-Edwards cell of fix shear/dilate (the decks'
  route): no dangerous build, builds as with the every-step check;
- disks accelerating from rest (the speed grows while checks are skipped):
  no dangerous build;
- another neigh_modify than 'delay 0 every 1 check yes' is an error.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from conftest import RESTART_2D, PACKING_200, read_dump_frames, run_lammps
from test_equivalence import PREP as SHEARED_PREP
from test_gear_inverse import DECK as FREE_DISKS

TOL = 1e-10

CONTINUE = RESTART_2D + """
neighbor        0.1 bin
neigh_modify    delay 0 every 1 check yes
fix             move all gear/sphere ${keyword}
fix             flat all enforce2d
fix             cell all deform 1 xy erate 0.1 remap v flip yes
thermo_style    custom step xy f_move[1] f_move[2]
thermo          100
run             ${steps}
print           "COUNTS $(f_move[1]) $(f_move[2]) $(step)"
write_dump      all custom final.dump id xu yu vx vy omegaz modify sort id format float %.17g
"""


def _stats(run):
    text = run.stdout
    builds = int(re.search(r"Neighbor list builds = (\d+)", text).group(1))
    dangerous = int(re.search(r"Dangerous builds = (\d+)", text).group(1))
    counts = run.printed("COUNTS")
    skipped, evaluated = (counts[0][0], counts[0][1]) if counts else (0, 0)
    return builds, dangerous, skipped, evaluated


@pytest.fixture(scope="module")
def sheared(tmp_path_factory):
    work = tmp_path_factory.mktemp("ncprep")
    run_lammps(SHEARED_PREP, work)
    return work / "prep.restart"


def _continue(workdir, restart, keyword, steps):
    run = run_lammps(CONTINUE, workdir,
                     variables={"restart": restart, "keyword": keyword, "steps": steps})
    return run, read_dump_frames(workdir / "final.dump")[0]


def test_same_trajectory_as_every_step_check(sheared, tmp_path):
    ref_run, ref = _continue(tmp_path / "ref", sheared, "", 400)
    run, other = _continue(tmp_path / "nc", sheared, "neighcheck 0.5", 400)
    box_x = ref["box"][0][1] - ref["box"][0][0]
    dpos = max(np.max(np.abs(ref["xu"] - other["xu"])),
               np.max(np.abs(ref["yu"] - other["yu"]))) / box_x
    vscale = max(np.max(np.abs(ref["vx"])), np.max(np.abs(ref["vy"])))
    dvel = max(np.max(np.abs(ref["vx"] - other["vx"])),
               np.max(np.abs(ref["vy"] - other["vy"]))) / vscale
    builds_ref, dangerous_ref, _, _ = _stats(ref_run)
    builds, dangerous, skipped, evaluated = _stats(run)
    print(f"every-step check: {builds_ref} builds; neighcheck 0.5: {builds} builds, "
          f"{skipped:.0f} of 400 checks skipped, {evaluated:.0f} evaluations; "
          f"dpos {dpos:.1e} dvel {dvel:.1e}")
    assert dangerous_ref == 0 and dangerous == 0
    assert builds == builds_ref
    assert skipped > 0.8 * 400
    assert dpos < TOL and dvel < TOL


def test_runs_without_setup_continue_the_plan(sheared, tmp_path):
    """`run 200` + `run 200 pre no` (the decks' blocks) in the pressure-controlled
    cell of fix shear/dilate: with neighcheck the trajectory and the builds
    of the same runs with the every-step check, no dangerous build.  (fix
    deform does not continue across `pre no`: its box jumps at the split.)"""
    deck = CONTINUE.replace("fix             cell all deform 1 xy erate 0.1 remap v flip yes",
                            "fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1")
    deck = deck.replace("run             ${steps}", "run 200\nrun 200 pre no")
    runs, finals = [], []
    for name, keyword in (("plain", ""), ("nc", "neighcheck 0.5")):
        runs.append(run_lammps(deck, tmp_path / name,
                               variables={"restart": sheared, "keyword": keyword}))
        finals.append(read_dump_frames(tmp_path / name / "final.dump")[0])
    ref, other = finals
    box_x = ref["box"][0][1] - ref["box"][0][0]
    dpos = max(np.max(np.abs(ref["xu"] - other["xu"])),
               np.max(np.abs(ref["yu"] - other["yu"]))) / box_x
    # a run without setup keeps counting the builds of the run before
    builds = [int(re.findall(r"Neighbor list builds = (\d+)", r.stdout)[-1]) for r in runs]
    dangerous = [int(re.findall(r"Dangerous builds = (\d+)", r.stdout)[-1]) for r in runs]
    skipped = runs[1].printed("COUNTS")[0][0]
    print(f"run 200 + run 200 pre no: builds {builds}, {skipped:.0f} checks skipped, "
          f"dpos {dpos:.1e}")
    assert dangerous == [0, 0]
    assert builds[0] == builds[1]
    assert skipped > 0.8 * 400
    assert dpos < TOL


@pytest.mark.mpi
def test_two_ranks_same_trajectory(sheared, tmp_path):
    """2 ranks with neighcheck against 1 rank with the every-step check: the
    plan is made from global maxima, so both ranks skip the same checks."""
    ref_run, ref = _continue(tmp_path / "ref", sheared, "", 400)
    run = run_lammps("processors 2 1 1\n" + CONTINUE, tmp_path / "nc2", nprocs=2,
                     variables={"restart": sheared, "keyword": "neighcheck 0.5", "steps": 400})
    other = read_dump_frames(tmp_path / "nc2" / "final.dump")[0]
    box_x = ref["box"][0][1] - ref["box"][0][0]
    dpos = max(np.max(np.abs(ref["xu"] - other["xu"])),
               np.max(np.abs(ref["yu"] - other["yu"]))) / box_x
    builds, dangerous, skipped, _ = _stats(run)
    print(f"2 ranks: {builds} builds, {skipped:.0f} checks skipped, dpos {dpos:.1e}")
    assert dangerous == 0
    assert builds == _stats(ref_run)[0]
    assert skipped > 0.8 * 400
    assert dpos < TOL


CELL = PACKING_200.replace("KN_VALUE", "1.0e3") + """
fix             move all gear/sphere ${keyword}
fix             flat all enforce2d
fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1 gp 10.0
thermo_style    custom step xy ly f_move[1] f_move[2]
thermo          5000
run             30000
print           "COUNTS $(f_move[1]) $(f_move[2]) $(step)"
"""


def test_shear_cell_no_dangerous_build(tmp_path):
    """30000 steps of the closing and shearing cell from random placement
    (fast grains at first, then a dense flow with flips)."""
    ref = _stats(run_lammps(CELL, tmp_path / "ref", variables={"keyword": ""}))
    nc = _stats(run_lammps(CELL, tmp_path / "nc", variables={"keyword": "neighcheck 0.5"}))
    print(f"every-step check: {ref[0]} builds; neighcheck 0.5: {nc[0]} builds, "
          f"{nc[2]:.0f} of 30000 checks skipped, {nc[3]:.0f} evaluations")
    assert ref[1] == 0 and nc[1] == 0
    # chaos: not the same trajectory, but the same cadence of builds
    assert abs(nc[0] - ref[0]) <= 0.05 * ref[0]
    assert nc[2] > 0.5 * 30000


def test_accelerating_disks_no_dangerous_build(tmp_path):
    """Disks accelerated from rest by a constant force: each skip is planned
    with the acceleration, not only the speed of the moment."""
    deck = FREE_DISKS.replace("PROCESSORS", "").replace(
        "fix             int all gear/sphere",
        "fix             int all gear/sphere neighcheck 0.5")
    # one run: no set / adapt in between (they restart the planning)
    deck = deck[:deck.index("# new sizes")] + 'print "COUNTS $(f_int[1]) $(f_int[2])"\n'
    deck = deck.replace("run             300", "run             1000").replace(
        "efield 0.3 0.2 0.0", "efield 0.03 0.02 0.0").replace("neighbor        0.3 bin",
                                                            "neighbor        1.0 bin")
    builds, dangerous, skipped, evaluated = _stats(run_lammps(deck, tmp_path))
    print(f"{builds} builds, {skipped:.0f} of 1000 checks skipped, {evaluated:.0f} evaluations")
    assert dangerous == 0
    assert skipped > 0.3 * 1000


def test_needs_every_step_check(tmp_path):
    deck = FREE_DISKS.replace("PROCESSORS", "").replace(
        "fix             int all gear/sphere",
        "fix             int all gear/sphere neighcheck 0.5").replace(
        "neigh_modify    delay 0 every 1 check yes", "neigh_modify    delay 0 every 10 check yes")
    run = run_lammps(deck, tmp_path, check=False)
    assert run.returncode != 0
    assert "neighcheck requires 'neigh_modify delay 0 every 1 check yes'" in run.error_text()
