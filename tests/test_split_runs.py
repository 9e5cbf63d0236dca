# SPDX-License-Identifier: GPL-2.0-or-later
"""A run of fix shear/dilate split in any way continues the uninterrupted one
(issue 13, item 2).

Every `run` starts with a setup: atoms are wrapped into the cell, ghosts
rebuilt, forces evaluated again.  fix shear/dilate advances the cell right
after the integrator's predictor (post_integrate), so the cell of a setup is
that of the positions, and wrapping an atom is an exact symmetry of the
Lees-Edwards cell.  An atom that has left the cell in y and is not wrapped
yet follows the change of the image velocity V = gamma_dot H(t) as the cell
dilates; so the trajectory does not depend on when atoms are wrapped either.

From a dense, sheared cohesive packing (200 disks, eta = 1, h0 = 1e-3,
about 100 steps before a flip in the bi-periodic cell; 300 disks between
rough walls), each variant must end where one uninterrupted `run` ends, to
1e-10 relative (positions on the cell length, velocities, Gear derivatives;
the measure of test_cell_equivalence), on 1 and 2 ranks:

- `run 120` + `run 80` against `run 200`;
- `run 70` + `run 0` + `run 130` against `run 200`;
- write_restart after 100 steps, read_restart in a new process, `run 100`,
  against `run 200` (no write_restart in the reference);
- neighbour lists rebuilt every 10 steps against every step (check no), 400
  steps (between walls 200: see CADENCE_STEPS).

The splits use the decks' neighbour settings (rebuild once an atom has moved
half the skin), so that atoms sit outside the cell at a split.

Old main: 2e-3 (split, potential energy), 3.8e-5 (cadence), see the closing
note of issue 13.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import DECK_2D, read_dump_frames, run_lammps
from test_cell_equivalence import PREP

TOL = 1e-10

WALLS_PREP = DECK_2D.replace("boundary        p p p", "boundary        p s p") + """
variable        kn equal 1.0e3
variable        dt equal sqrt((PI^2+ln(0.1)^2)/(4.0*${kn}))/50
timestep        ${dt}
region          box block 0 20 -1 22 -0.5 0.5
create_box      1 box
lattice         sq 1.0 origin 0.5 0.5 0.0
region          lowrow block 0 20 -0.01 0.99 INF INF units box
region          highrow block 0 20 20.01 20.99 INF INF units box
create_atoms    1 region lowrow
create_atoms    1 region highrow
group           bottom region lowrow
group           top region highrow
region          inner block 0 20 1.5 19.5 INF INF units box
create_atoms    1 random 300 4243 inner overlap 1.0 maxtry 10000 units box
group           walls union bottom top
group           grains subtract all walls
variable        dia atom 0.8+0.4*random(0,1,778)
set             group grains diameter v_dia
set             group walls diameter 1.0
set             group all density/disc $(4.0/(PI*(1.0+0.4^2/12)))
pair_style      cohesive
pair_coeff      1 1 kn ${kn} kt $(0.5*v_kn) e 0.1 mu 0.4 nc 1.0
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
fix             move grains gear/sphere
fix             cell all shear/dilate walls pressure 1.0 rate 0.1 gp 10.0 bottom bottom top top
thermo          10000
run             40000
unfix           cell
fix             cell all shear/dilate walls pressure 1.0 rate 0.1 bottom bottom top top
run             20000
write_restart   prep.restart
"""

# continue from the prepared restart; GEOMETRY: the cell fix, MOVE: the integrator's group
CONTINUE = DECK_2D.replace("boundary        p p p", "") + """
PROCESSORS
read_restart    ${restart}
neighbor        0.3 bin
neigh_modify    delay 0 every ${every} check ${check}
fix             move MOVE gear/sphere
CELL
thermo          50
"""

CELLS = {
    "biperiodic": ("all", "fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1"),
    "walls": ("grains",
              "fix             cell all shear/dilate walls pressure 1.0 rate 0.1 bottom bottom top top"),
}

FINAL = """
print           "FINAL $(f_cell[1]:%.17g) $(f_cell[5]) $(dt:%.17g)"
write_dump      all custom final.dump id xu yu vx vy omegaz modify sort id format float %.17g
"""


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    out = {}
    for geometry, deck in (("biperiodic", PREP), ("walls", WALLS_PREP)):
        work = tmp_path_factory.mktemp(f"split_{geometry}")
        run_lammps(deck, work, timeout=300)
        out[geometry] = work / "prep.restart"
    return out


def _deck(geometry, nprocs):
    group, cell = CELLS[geometry]
    return (CONTINUE.replace("PROCESSORS", "processors 2 1 1" if nprocs == 2 else "")
            .replace("MOVE", group).replace("CELL", cell))


# the decks' neighbour settings: rebuild when an atom has moved half the skin,
# so that atoms stay outside the cell for a while before they are wrapped
DECK_NEIGHBOR = {"every": 1, "check": "yes"}


def _run(workdir, geometry, restart, body, nprocs, neighbor=None):
    variables = {"restart": restart, **(neighbor or DECK_NEIGHBOR)}
    run = run_lammps(_deck(geometry, nprocs) + body + FINAL, workdir, nprocs=nprocs,
                     variables=variables)
    (final,) = run.printed("FINAL")
    return read_dump_frames(workdir / "final.dump")[0], final


def _compare(ref, other):
    (a, fa), (b, fb) = ref, other
    cols = ("xu", "yu", "vx", "vy", "omegaz")
    dev = _deviation(a, b, cols)
    dev["H"] = abs(fa[0] - fb[0]) / fa[0]
    print({k: f"{v:.1e}" for k, v in dev.items()})
    assert fa[1] == fb[1], "the same number of flips"
    return max(dev.values())


def _deviation(a, b, cols):
    """Largest deviation per column, positions relative to the cell length,
    the others to the column's largest magnitude."""
    assert np.array_equal(a["id"], b["id"])
    box_x = a["box"][0][1] - a["box"][0][0]
    out = {}
    for col in cols:
        scale = box_x if col in ("xu", "yu") else np.max(np.abs(a[col]))
        out[col] = np.max(np.abs(a[col] - b[col])) / scale
    return out


GEOMETRIES = ["biperiodic", "walls"]
RANKS = [1, pytest.param(2, marks=pytest.mark.mpi)]


@pytest.fixture(scope="module")
def references(prepared, tmp_path_factory):
    """One uninterrupted run of 200 and of 400 steps per geometry and rank count."""
    cache = {}

    def get(geometry, nprocs, steps, neighbor=None):
        key = (geometry, nprocs, steps, str(neighbor))
        if key not in cache:
            work = tmp_path_factory.mktemp(f"ref_{geometry}_{nprocs}_{steps}")
            cache[key] = _run(work, geometry, prepared[geometry], f"run {steps}\n", nprocs,
                              neighbor)
        return cache[key]

    return get


@pytest.mark.parametrize("nprocs", RANKS)
@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("body", ["run 120\nrun 80\n", "run 70\nrun 0\nrun 130\n"],
                         ids=["A+B", "with run 0"])
def test_split_in_one_process(geometry, nprocs, body, prepared, references, tmp_path):
    other = _run(tmp_path, geometry, prepared[geometry], body, nprocs)
    assert _compare(references(geometry, nprocs, 200), other) < TOL


@pytest.mark.parametrize("nprocs", RANKS)
@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_restart_split(geometry, nprocs, prepared, references, tmp_path):
    first = tmp_path / "first"
    run_lammps(_deck(geometry, nprocs) + "run 100\nwrite_restart split.restart\n", first,
               nprocs=nprocs, variables={"restart": prepared[geometry], **DECK_NEIGHBOR})
    other = _run(tmp_path / "second", geometry, first / "split.restart", "run 100\n", nprocs)
    assert _compare(references(geometry, nprocs, 200), other) < TOL


# steps of the cadence comparison.  Between rough walls the top wall is one
# rigid body driven by the sum of its contact forces, which couples every
# contact with it: round-off grows much faster there.  Measured from the walls
# state of this test: 1 and 2 ranks (sums in another order, same cadence)
# differ by 1e-11 in P0 after 100 steps, 4e-6 after 200 and 7e-2 after 400;
# the bi-periodic cell by 1e-12 after 400.  So the walls comparison runs 200
# steps, where round-off alone stays below 1e-10 (old main passed it too: the
# dependence on the wrap time was bi-periodic only, 2e-6 there)
CADENCE_STEPS = {"biperiodic": 400, "walls": 200}


@pytest.mark.parametrize("nprocs", RANKS)
@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_rebuild_cadence(geometry, nprocs, prepared, references, tmp_path):
    every_step = {"every": 1, "check": "no"}
    steps = CADENCE_STEPS[geometry]
    other = _run(tmp_path, geometry, prepared[geometry], f"run {steps}\n", nprocs,
                 {"every": 10, "check": "no"})
    assert _compare(references(geometry, nprocs, steps, every_step), other) < TOL
