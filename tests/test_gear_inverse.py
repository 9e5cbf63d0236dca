# SPDX-License-Identifier: GPL-2.0-or-later
"""fix gear/sphere keeps 1/m and I per atom: they must follow every change
of an atom's mass and radius and every move of an atom in memory.

Gear's corrector sets the acceleration to a_p + c2 (f/m - a_p) with c2 = 1, so
after every step the stored derivatives are exactly f/m and torque/I of the
atom's *current* mass and moment of inertia I = m r^2/2 (to round-off).  Free
disks of different sizes, with a charge and a dipole in a constant electric
field (fix efield: constant force and torque, no pair force), accelerate
through a small periodic cell: they cross the periodic boundaries and, on 2
ranks, the sub-domains; atoms are sorted every 5 steps.  Between runs `set`
changes diameters and masses (and the run after it builds no neighbour list
in its first 20 steps: the setup alone must take the new masses) and
`create_atoms` adds a disk; in the last run
fix adapt changes every diameter (and so the mass) at each step.  At every
dumped step f_int[1], f_int[2] and f_int[5] must equal fx/m, fy/m and
tqz/(m r^2/2) of the dumped mass and radius; stale or misplaced inverses give
errors of order one.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import read_dump_frames, run_lammps

DECK = """
units           lj
dimension       2
atom_style      hybrid sphere 1 dipole
atom_modify     map array
boundary        p p p
comm_modify     vel yes
newton          on
PROCESSORS
region          box block 0 12 0 12 -0.5 0.5
create_box      1 box
create_atoms    1 random 24 8181 NULL
atom_modify     sort 5 1.0
variable        dia atom 0.6+0.8*random(0,1,99)
set             group all diameter v_dia
set             group all density/disc 1.0
set             group all charge 1.0
set             group all dipole 1.0 0.0 0.0
pair_style      zero 1.0
pair_coeff      * *
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
fix             e all efield 0.3 0.2 0.0
fix             int all gear/sphere
fix             flat all enforce2d
timestep        0.01
dump            d all custom 10 traj.dump id mass radius fx fy tqz f_int[1] f_int[2] f_int[5]
dump_modify     d format float %.17g
run             300
# new sizes and masses between runs
variable        dia2 atom 0.5+0.9*random(0,1,123)
set             group all diameter v_dia2
set             group all density/disc 2.0
# no neighbour build before step 320: only the setup sees the new masses
neigh_modify    delay 0 every 20 check no
run             300
neigh_modify    delay 0 every 1 check yes
# a new, heavier disk
create_atoms    1 single 6.1 6.1 0.0
set             atom 25 diameter 1.3 density/disc 3.0 charge 1.0 dipole 0.0 1.0 0.0
run             200
# diameters (and masses, density kept) change at every step of the run
variable        dd equal 0.8+0.3*sin(0.05*step)
fix             grow all adapt 1 atom diameter/disc v_dd
run             200
"""


def _check(workdir):
    frames = read_dump_frames(workdir / "traj.dump")
    assert len(frames) > 90
    worst = 0.0
    for fr in frames:
        m, r = fr["mass"], fr["radius"]
        inertia = 0.5 * m * r * r
        for got, want in ((fr["f_int[1]"], fr["fx"] / m), (fr["f_int[2]"], fr["fy"] / m),
                          (fr["f_int[5]"], fr["tqz"] / inertia)):
            dev = np.max(np.abs(got - want) / np.abs(want))
            worst = max(worst, dev)
            assert dev < 1e-12, (fr["step"], dev)
    # the runs did what they are for: masses changed, the new atom arrived,
    # the diameters followed fix adapt
    assert len(frames[0]["id"]) == 24 and len(frames[-1]["id"]) == 25
    assert len({round(float(fr["mass"].sum()), 9) for fr in frames}) > 3
    print(f"largest relative deviation of the derivatives from f/m, torque/I: {worst:.1e}")


def test_inverse_masses_follow_set_create_and_adapt(tmp_path):
    run_lammps(DECK.replace("PROCESSORS", ""), tmp_path)
    _check(tmp_path)


@pytest.mark.mpi
def test_inverse_masses_follow_atoms_across_ranks(tmp_path):
    run = run_lammps(DECK.replace("PROCESSORS", "processors 2 1 1"), tmp_path, nprocs=2)
    _check(tmp_path)
    # atoms did migrate between the ranks
    builds = [int(line.split()[-1]) for line in run.stdout.splitlines()
              if line.startswith("Neighbor list builds")]
    assert sum(builds) > 50
