# SPDX-License-Identifier: GPL-2.0-or-later
"""The shear deck end to end, on a small and soft system (n = 200, h0 = 1e-4,
production strain 2 in blocks of 0.5) so that it runs in seconds: it must
prepare, close the cell, reach a steady state, write dumps and a summary with
the documented keys, and the `cohesive summary` command must read it."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import INPUTS, read_dump_frames, run_lammps

SMALL = {"n": 200, "h0": 1e-4, "strain": 2, "block": 0.5, "frames": 10}

KEYS = ("mu_star", "mu_star_err", "nu", "nu_err", "Z", "Z_err", "P0_over_P", "eta", "I",
        "n", "h0", "strain", "steps")


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("shear")
    out = work / "out"
    script = f"include {INPUTS / 'shear.in'}\n"
    run = run_lammps(script, work, variables=dict(SMALL, out=out, deckdir=f"{INPUTS}/"),
                     timeout=300)
    return run, out


def test_summary_has_documented_keys_and_sane_values(small_run):
    run, out = small_run
    summary = json.loads((out / "summary.json").read_text())
    for key in KEYS:
        assert key in summary, key
    assert summary["eta"] == 0 and summary["n"] == 200 and summary["min_strain"] == 2
    assert 2 <= summary["strain"] < 2.01   # whole blocks of steps
    # dense cohesionless flow at I = 0.1 (da Cruz et al. 2005; paper section 5.2)
    assert 0.15 < summary["mu_star"] < 0.6
    assert 0.74 < summary["nu"] < 0.86
    assert 0.5 < summary["Z"] < 3.5
    # the pressure control holds the contact pressure at its target on average
    assert abs(summary["P0_over_P"] - 1.0) < 0.15
    for key in ("mu_star_err", "nu_err", "Z_err"):
        assert 0 < summary[key] < 0.2 * abs(summary[key.replace("_err", "")])
    assert summary["steady_detected"] == 1
    assert "flow/control summary" in run.stdout and "mu_star" in run.stdout


def test_dumps_have_frames_and_columns(small_run):
    _, out = small_run
    atoms = read_dump_frames(out / "dump.atoms.lammpstrj")
    contacts = read_dump_frames(out / "dump.contacts")
    assert len(atoms) >= SMALL["frames"] and len(contacts) == len(atoms)
    for col in ("id", "type", "x", "y", "radius", "vx", "vy", "vz", "omegaz", "ix", "iy"):
        assert col in atoms[0], col
    assert len(atoms[0]["id"]) == SMALL["n"]
    # polydispersity +/- 20 % around d = 1 (section 3): uniform in [0.8, 1.2],
    # standard deviation 0.4/sqrt(12) = 0.115
    d = 2 * atoms[0]["radius"]
    assert d.min() >= 0.8 - 1e-9 and d.max() <= 1.2 + 1e-9
    assert d.min() < 0.82 and d.max() > 1.18
    assert abs(d.mean() - 1.0) < 0.03 and abs(d.std() - 0.4 / np.sqrt(12)) < 0.015
    # disks of one areal density with a mean mass of 1: m = rho pi r^2,
    # rho = 4/(pi <d^2>) (a 3D 'set density' would give (4/3) pi r^3 rho)
    rho = 4.0 / (np.pi * (1.0 + 0.4**2 / 12))
    assert np.allclose(atoms[0]["mass"], rho * np.pi * atoms[0]["radius"] ** 2, rtol=1e-9)
    assert abs(atoms[0]["mass"].mean() - 1.0) < 0.06
    for col in ("id1", "id2", "bx", "by", "Ne", "Nv", "Na", "T", "delta", "sliding", "birth"):
        assert col in contacts[0], col
    # every listed contact is a real overlap: |branch| < r_i + r_j
    frame, atoms0 = contacts[-1], atoms[-1]
    radius = dict(zip(atoms0["id"].astype(int), atoms0["radius"]))
    reach = [radius[int(a)] + radius[int(b)] for a, b in zip(frame["id1"], frame["id2"])]
    assert (frame["bx"] ** 2 + frame["by"] ** 2 < [r * r for r in reach]).all()


def test_cli_summary_reads_the_run(small_run):
    _, out = small_run
    proc = subprocess.run([sys.executable, "-m", "cohesive", "summary", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert f"{summary['mu_star']:.4f}" in proc.stdout


def test_cli_summary_names_a_missing_run(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cohesive", "summary", str(tmp_path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "summary.json" in proc.stderr and str(tmp_path) in proc.stderr
