# SPDX-License-Identifier: GPL-2.0-or-later
"""Any processor grid in the bi-periodic cell (issue 13, item 3).

A flip changes the tilt by one cell length: an atom's fractional x
coordinate moves by up to a whole cell, across any number of sub-domains of
its row.  fix shear/dilate migrates atoms through intermediate tilts, one
neighbour-to-neighbour exchange each.  From the dense sheared packing of
test_cell_equivalence (200 disks, h0 = 1e-3), sheared at gamma_dot = 3 at nearly constant height
(g_p = 1e4) so that a flip comes every ~700 steps, 850 steps through two flips must give
the same final state on 1 rank and on 4 x 1, 2 x 2, 3 x 2 grids and
LAMMPS's own choice for 3 ranks, to 1e-9 relative (positions on the cell
length, velocities and Gear derivatives on their largest magnitude), with
the same flips and no atom lost.  4 and 6 ranks oversubscribe this 2-core
machine: correctness only, nothing is timed.  Old main refused more than 2
ranks along x.
"""

from __future__ import annotations

import pytest

from conftest import read_dump_frames, run_lammps
from test_cell_equivalence import CONTINUE, FINAL, PREP, _deviation

TOL = 1e-9

FAST = """
unfix           cell
fix             cell all shear/dilate biperiodic pressure 1.0 rate 3.0 gp 1.0e4
thermo_style    custom step atoms xy f_cell[5]
thermo          100
run             850
"""


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    work = tmp_path_factory.mktemp("gridprep")
    run = run_lammps(PREP, work, timeout=300)
    flips, _ = run.printed("PREP")[0]
    return work / "prep.restart", flips


def _run(workdir, restart, nprocs, grid):
    deck = CONTINUE.replace("PROCESSORS", grid) + FAST + FINAL
    run = run_lammps(deck, workdir, nprocs=nprocs, timeout=900,
                     variables={"restart": restart, "newton": "on"})
    (final,) = run.printed("FINAL")
    return read_dump_frames(workdir / "final.dump")[0], final, run


@pytest.fixture(scope="module")
def reference(prepared, tmp_path_factory):
    return _run(tmp_path_factory.mktemp("grid1"), prepared[0], 1, "")


GRIDS = {
    "4x1": (4, "processors 4 1 1"),
    "2x2": (4, "processors 2 2 1"),
    "3x2": (6, "processors 3 2 1"),
    "3 ranks, LAMMPS's choice": (3, ""),
}


def test_reference_crosses_two_flips(prepared, reference):
    _, flips_before = prepared
    _, final, _ = reference
    assert final[1] >= flips_before + 2, "at least two flips in the run"
    state, _, _ = reference
    # still a dense packing in contact: the derivatives are not all zero
    assert abs(state["f_move[1]"]).max() > 0.0


@pytest.mark.mpi
@pytest.mark.parametrize("grid", list(GRIDS))
def test_grid_same_trajectory(grid, prepared, reference, tmp_path):
    ref, ref_final, _ = reference
    nprocs, command = GRIDS[grid]
    other, final, run = _run(tmp_path, prepared[0], nprocs, command)
    if command:
        px, py = command.split()[1:3]
        assert f"{px} by {py} by 1 MPI processor grid" in run.log
    assert len(other["id"]) == len(ref["id"]) == 200
    assert final[1] == ref_final[1], "the same flips"
    dev = _deviation(ref, other, ref_final[4])
    print(grid, {k: f"{v:.1e}" for k, v in dev.items()})
    assert max(dev.values()) < TOL, dev
    assert abs(final[0] - ref_final[0]) / ref_final[0] < TOL
