# SPDX-License-Identifier: GPL-2.0-or-later
"""Contact history under atom migration by other fixes (issue 13, item 1).

LAMMPS's own fixes move and reorder atoms in their ``pre_exchange``: fix
deform with ``flip yes`` remaps every atom into the flipped cell and migrates
it with irregular communication, fix balance moves sub-domain boundaries and
atoms with them.  The contact history of pair cohesive lives, between two
neighbour-list builds, in slots indexed by the list; it must be saved on the
atoms before any such fix moves them, in whatever order the deck defines the
fixes and the pair style.

A dense cohesive packing of 200 disks is sheared at constant volume by
LAMMPS's fix deform (``xy erate 4.0 remap v flip yes``, nve/sphere) through at
least three flips.  The contacts (compute contact/local: IDs, delta_e, birth
step) are dumped at every step of a window around each flip.  A contact that
touches at two consecutive steps can not have opened and closed in between,
so it must carry the same birth step at both: a lost record shows up as a
new birth step, a record handed to another contact as a different one.  The
check runs on 2 and 4 ranks (4 oversubscribes this 2-core machine: a
correctness test, nothing is timed), with the fix defined after and before
the pair style, with fix balance every 100 steps and with another atom sort
cadence.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import DECK_2D, PACKING_200, read_dump_frames, run_lammps

PREP = PACKING_200.replace("KN_VALUE", "1.0e3") + """
fix             move all gear/sphere
fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1 gp 10.0
thermo          10000
run             40000
unfix           cell
fix             cell all shear/dilate biperiodic pressure 1.0 rate 0.1
run             40000
write_data      prep.data nocoeff
"""

HEAD = DECK_2D + """
PROCESSORS
read_data       prep.data
variable        kn equal 1.0e3
variable        dt equal sqrt((PI^2+ln(0.1)^2)/(4.0*${kn}))/50
timestep        ${dt}
"""

PAIR = """
pair_style      cohesive
pair_coeff      1 1 kn ${kn} kt $(0.5*v_kn) e 0.1 mu 0.4 nc 1.0
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
"""

DEFORM = "fix             shear all deform 1 xy erate 4.0 remap v flip yes\n"

TAIL = """
fix             move all nve/sphere disc
fix             flat all enforce2d
EXTRA
compute         c all contact/local
variable        far equal abs(xy)<0.47*lx
dump            d all local 1 contacts.dump c_c[1] c_c[2] c_c[9] c_c[11]
dump_modify     d skip v_far
thermo_style    custom step xy lx c_c
thermo          500
run             1900
"""


@pytest.fixture(scope="module")
def prep_data(tmp_path_factory):
    work = tmp_path_factory.mktemp("histprep")
    run_lammps(PREP, work, timeout=300)
    return work / "prep.data"


def _run(workdir, prep_data, *, nprocs, deform_first=False, extra="", grid=""):
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "prep.data").write_bytes(prep_data.read_bytes())
    deck = HEAD.replace("PROCESSORS", grid)
    deck += (DEFORM + PAIR) if deform_first else (PAIR + DEFORM)
    deck += TAIL.replace("EXTRA", extra)
    run = run_lammps(deck, workdir, nprocs=nprocs, timeout=600)
    return run, read_dump_frames(workdir / "contacts.dump")


def _history_breaks(frames):
    """(persisting contacts, records whose birth step changed, flips seen)
    over consecutive dumped steps."""
    persisting = broken = flips = 0
    by_step = {f["step"]: f for f in frames}
    for f in frames:
        nxt = by_step.get(f["step"] + 1)
        if nxt is None:
            continue
        a, b = (np.minimum(f["c_c[1]"], f["c_c[2]"]), np.maximum(f["c_c[1]"], f["c_c[2]"]))
        before = {(int(i), int(j)): birth for i, j, birth in zip(a, b, f["c_c[11]"])}
        a, b = (np.minimum(nxt["c_c[1]"], nxt["c_c[2]"]), np.maximum(nxt["c_c[1]"], nxt["c_c[2]"]))
        after = {(int(i), int(j)): birth for i, j, birth in zip(a, b, nxt["c_c[11]"])}
        for key, birth in after.items():
            if key in before:
                persisting += 1
                broken += birth != before[key]
        # the tilt jumps by one cell length at a flip
        if f["box"] and nxt["box"] and abs(f["box"][0][2] - nxt["box"][0][2]) > 5.0:
            flips += 1
    return persisting, broken, flips


CASES = {
    "2 ranks": dict(nprocs=2),
    "4 ranks 2x2": dict(nprocs=4, grid="processors 2 2 1"),
    "4 ranks 4x1": dict(nprocs=4, grid="processors 4 1 1"),
    "2 ranks, fix deform defined before pair_style": dict(nprocs=2, deform_first=True),
    "2 ranks, fix balance every 100 steps": dict(
        nprocs=2, grid="processors 2 1 1", extra="fix bal all balance 100 1.0 shift x 10 1.02\n"),
    "2 ranks, atom sort every 7 steps": dict(nprocs=2, extra="atom_modify sort 7 1.0\n"),
}


@pytest.mark.mpi
@pytest.mark.parametrize("case", list(CASES))
def test_history_survives_migration(case, prep_data, tmp_path):
    _, frames = _run(tmp_path, prep_data, **CASES[case])
    persisting, broken, flips = _history_breaks(frames)
    print(f"{case}: {persisting} persisting contact-steps, {broken} broken, {flips} flips")
    assert flips >= 3, "the run must cross at least three flips"
    assert persisting > 1000
    assert broken == 0, f"{broken} of {persisting} persisting contacts lost or swapped their history"


def test_one_rank_reference(prep_data, tmp_path):
    """The same check on one rank, where no atom migrates between ranks."""
    _, frames = _run(tmp_path, prep_data, nprocs=1)
    persisting, broken, flips = _history_breaks(frames)
    assert flips >= 3 and persisting > 1000
    assert broken == 0
