# SPDX-License-Identifier: GPL-2.0-or-later
"""Shared helpers: run the installed ``lmp`` (the wheel's launcher, which loads
the plugin through the ``lammps.plugins`` entry point) on small decks."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
INPUTS = REPO / "inputs"

#: preamble of the small test decks: 2D disks, ghost velocities, atom map
DECK_2D = """
units           lj
dimension       2
atom_style      sphere
atom_modify     map array
boundary        p p p
comm_modify     vel yes
newton          on
"""


#: preamble of a run continued from a restart file ${restart} (newton on)
RESTART_2D = """
units           lj
dimension       2
atom_style      sphere
boundary        p p p
comm_modify     vel yes
newton          on
read_restart    ${restart}
"""


#: 200 polydisperse cohesive disks (eta = 1) placed at random in a 22 x 22
#: triclinic cell, contact law of Table 2 with the stiffness KN_VALUE (to be
#: replaced); the equivalence tests shear and compress it into a dense flow
PACKING_200 = DECK_2D + """
variable        kn equal KN_VALUE
variable        dt equal sqrt((PI^2+ln(0.1)^2)/(4.0*${kn}))/50
timestep        ${dt}
region          cell prism 0 22 0 22 -0.5 0.5 0 0 0
create_box      1 cell
create_atoms    1 random 200 4242 NULL overlap 1.2 maxtry 10000
variable        dia atom 0.8+0.4*random(0,1,777)
set             group all diameter v_dia
set             group all density/disc $(4.0/(PI*(1.0+0.4^2/12)))
pair_style      cohesive
pair_coeff      1 1 kn ${kn} kt $(0.5*v_kn) e 0.1 mu 0.4 nc 1.0
neighbor        0.3 bin
neigh_modify    delay 0 every 1 check yes
"""


def _tool(name: str) -> str:
    """Prefer the tool installed beside this Python (the project's venv)."""
    here = Path(sys.executable).parent / name
    if here.exists():
        return str(here)
    found = shutil.which(name)
    if not found:
        pytest.fail(f"'{name}' not found next to {sys.executable} or on PATH: "
                    "install the project with 'make install' (or 'pip install .')")
    return found


# the LAMMPS under test: the wheel's lmp (plugin) by default, or another
# build with the styles compiled in (COHESIVE_LMP=/path/to/lmp); MPI runs use
# the launcher next to it, or COHESIVE_MPIEXEC (e.g. "mpirun --oversubscribe")
LMP = os.environ.get("COHESIVE_LMP") or _tool("lmp")


def mpiexec_command() -> list[str]:
    launcher = os.environ.get("COHESIVE_MPIEXEC")
    return shlex.split(launcher) if launcher else [_tool("mpiexec")]


@dataclass
class LammpsRun:
    returncode: int
    stdout: str
    workdir: Path

    @property
    def log(self) -> str:
        path = self.workdir / "log.lammps"
        return path.read_text() if path.exists() else ""

    def error_text(self) -> str:
        """The ERROR lines LAMMPS printed (empty if none)."""
        return "\n".join(line for line in self.stdout.splitlines() if "ERROR" in line)

    def printed(self, tag: str) -> list[list[float]]:
        """Rows of numbers from lines ``TAG v1 v2 ...`` written with ``print``."""
        rows = []
        for line in self.stdout.splitlines():
            parts = line.split()
            if parts and parts[0] == tag:
                rows.append([float(p) for p in parts[1:]])
        return rows


def run_lammps(script: str, workdir: Path, nprocs: int = 1, variables: dict | None = None,
               timeout: float = 600, check: bool = True) -> LammpsRun:
    """Write ``script`` to ``workdir/in.test`` and run it with ``lmp``.

    With ``check`` a non-zero exit fails the test and shows the tail of the output.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.test").write_text(script)
    cmd = [LMP, "-in", "in.test", "-nocite"]
    variables = dict(variables or {})
    # the decks' tests produce a fixed strain (the decks' default stops on the
    # error of mu*, up to max_strain): a test that wants the target passes it
    variables.setdefault("target_err", 0)
    for key, value in variables.items():
        cmd += ["-var", str(key), str(value)]
    if nprocs > 1:
        cmd = mpiexec_command() + ["-n", str(nprocs)] + cmd
    env = dict(os.environ, OMP_NUM_THREADS="1")
    if nprocs > (os.cpu_count() or 1):
        # oversubscribed (correctness tests with more ranks than cores): let
        # MPICH's waiting ranks yield the core instead of spinning on it
        # (Open MPI does the same by itself under --oversubscribe)
        env.update(MPIR_CVAR_ENABLE_HEAVY_YIELD="1", MPIR_CVAR_POLLS_BEFORE_YIELD="10")
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout,
                          env=env)
    out = proc.stdout + proc.stderr
    result = LammpsRun(proc.returncode, out, workdir)
    if check and proc.returncode != 0:
        tail = "\n".join(out.splitlines()[-30:])
        pytest.fail(f"lmp exited with {proc.returncode} in {workdir}:\n{tail}")
    return result


def read_dump_frames(path: Path) -> list[dict]:
    """Frames of a LAMMPS text dump (atom or local) as dicts of numpy columns."""
    frames = []
    lines = path.read_text().splitlines()
    k = 0
    while k < len(lines):
        if not lines[k].startswith("ITEM: TIMESTEP"):
            k += 1
            continue
        step = int(lines[k + 1])
        count = int(lines[k + 3])
        k += 4
        box = []
        if lines[k].startswith("ITEM: BOX"):
            box = [list(map(float, lines[k + 1 + b].split())) for b in range(3)]
            k += 4
        header = lines[k].split()[2:]
        rows = [lines[k + 1 + r].split() for r in range(count)]
        data = np.array(rows, dtype=float).reshape(count, len(header))
        frame = {"step": step, "box": box}
        frame.update({name: data[:, c] for c, name in enumerate(header)})
        frames.append(frame)
        k += 1 + count
    return frames


@pytest.fixture
def lammps(tmp_path):
    """``lammps(script, **kw)`` runs a deck in a fresh folder under tmp_path."""
    counter = {"n": 0}

    def _run(script: str, **kwargs) -> LammpsRun:
        counter["n"] += 1
        return run_lammps(script, tmp_path / f"run{counter['n']}", **kwargs)

    return _run
