# SPDX-License-Identifier: GPL-2.0-or-later
"""Contact network analysis (cohesive.network, paper section 8).

* synthetic contact sets with prescribed angular distributions of contacts
  and forces: eq. (8.1) gives the mu* computed analytically and the mu* of
  the direct stress of eq. (5.1);
* the normal-force distribution, coordination, sliding fraction and h* of
  eq. (4.4) on contacts with known values;
* one small real run of the shear deck (eta = 3, h0 = 1e-3, n = 200): eq. (8.1)
  against the direct mu* of the same contacts, the direct mu* and Z against the
  deck's summary, Z against the count of compute contact/local, and the
  analysis of the same system continued on 1 and 2 MPI ranks;
* bad run directories: a ValueError naming the file and the problem.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))

import numpy as np
import pytest

from cohesive import io as cio
from cohesive import network
from conftest import DECK_2D, INPUTS, run_lammps

BOX = cio.Box(0.0, 0.0, 20.0, 10.0, 0.0, True)


def make_contacts(phi, N, T=None, length=None, Na=None, sliding=None, box=BOX, step=0,
                  ids=None) -> cio.Contacts:
    """Contacts at orientations phi (branch vector along phi, length 1 by
    default) with total normal force N (put in Ne, or split Ne + Na)."""
    phi = np.asarray(phi, float)
    n = len(phi)
    length = np.ones(n) if length is None else np.asarray(length, float)
    N = np.asarray(N, float)
    T = np.zeros(n) if T is None else np.asarray(T, float)
    Na = np.zeros(n) if Na is None else np.asarray(Na, float)
    if ids is None:
        ids = (np.arange(n) + 1, np.arange(n) + n + 1)
    return cio.Contacts(step, box, np.asarray(ids[0]), np.asarray(ids[1]),
                        length * np.cos(phi), length * np.sin(phi), N - Na, np.zeros(n), Na,
                        T, T / 500.0,
                        np.zeros(n, bool) if sliding is None else np.asarray(sliding, bool),
                        np.zeros(n, np.int64))


def grid(n=7200):
    return (np.arange(n) + 0.5) * np.pi / n


# ---------------------------------------------------------------- eq. (8.1), synthetic

@pytest.mark.parametrize("a,phi0,b,phi1", [(0.6, 3 * np.pi / 4, 0.0, 0.0),
                                           (0.4, 2.1, 0.3, 1.6),
                                           (0.8, 0.5, -0.2, 0.3)])
def test_eq81_prescribed_force_anisotropy(a, phi0, b, phi1):
    """Uniform orientations, N = N0 (1 + a cos 2(phi - phi0)),
    T = N0 b cos 2(phi - phi1): zeta = 1/pi, zeta_N = (1 + a cos 2(phi - phi0))/pi,
    zeta_T = b cos 2(phi - phi1)/pi, hence mu*_N = -(a/2) sin 2phi0 and
    mu*_T = -(b/2) cos 2phi1; the direct stress gives their sum."""
    phi = grid()
    N0 = 2.5
    N = N0 * (1 + a * np.cos(2 * (phi - phi0)))
    T = N0 * b * np.cos(2 * (phi - phi1))
    # a cohesive part in N: only the total counts in eq. (8.1)
    c = make_contacts(phi, N, T, Na=-0.7 * np.ones_like(phi))
    res = network.angular_distributions(c, nbins=36)
    mu_n, mu_t = -a / 2 * np.sin(2 * phi0), -b / 2 * np.cos(2 * phi1)
    assert res["mu_star_normal"] == pytest.approx(mu_n, abs=1e-3)
    assert res["mu_star_tangential"] == pytest.approx(mu_t, abs=1e-3)
    assert res["mu_star_normal_binned"] == pytest.approx(mu_n, abs=1e-3)
    assert res["mu_star_tangential_binned"] == pytest.approx(mu_t, abs=1e-3)
    assert res["mu_star_fabric"] == pytest.approx(0.0, abs=1e-6)
    # second-harmonic amplitudes and directions
    assert res["a_N"] == pytest.approx(a, abs=1e-6)
    assert res["theta_N"] == pytest.approx(phi0 % np.pi, abs=1e-6)
    assert res["a_c"] == pytest.approx(0.0, abs=1e-6)
    # normalisations: int zeta = int zeta_N = 1; the mean force per bin
    width = np.diff(res["edges"])
    assert np.sum(res["zeta"] * width) == pytest.approx(1.0)
    assert np.sum(res["zeta_N"] * width) == pytest.approx(1.0)
    assert np.allclose(res["zeta"], 1 / np.pi)
    # mean force of a bin of width w: the bin average of cos 2(phi - phi0)
    # is cos 2(center - phi0) sin(w)/w
    centers, w = res["centers"], width[0]
    expect = N0 * (1 + a * np.sin(w) / w * np.cos(2 * (centers - phi0)))
    assert np.allclose(res["mean_N"], expect, rtol=1e-5)
    # the direct stress of eq. (5.1)
    direct = network.mu_star_direct(c)["mu_star"]
    assert direct == pytest.approx(mu_n + mu_t, abs=1e-3)
    assert res["mu_star"] == pytest.approx(direct, abs=1e-9)


def test_eq81_prescribed_fabric():
    """Orientations distributed as zeta = (1 + ac cos 2(phi - thc))/pi (regular
    quantiles), equal forces: mu* = mu*_fabric = -(ac/2) sin 2thc."""
    ac, thc = 0.5, 2.2
    fine = np.linspace(0, np.pi, 200001)
    cdf = (fine + ac / 2 * (np.sin(2 * (fine - thc)) + np.sin(2 * thc))) / np.pi
    phi = np.interp((np.arange(20000) + 0.5) / 20000, cdf, fine)
    c = make_contacts(phi, np.full_like(phi, 3.0), length=np.full_like(phi, 0.9))
    res = network.angular_distributions(c, nbins=36)
    expected = -ac / 2 * np.sin(2 * thc)
    assert res["mu_star_fabric"] == pytest.approx(expected, abs=1e-3)
    assert res["mu_star_normal"] == pytest.approx(expected, abs=1e-3)
    assert res["mu_star_normal_force"] == pytest.approx(0.0, abs=1e-9)
    assert res["a_c"] == pytest.approx(ac, abs=1e-3)
    assert res["theta_c"] == pytest.approx(thc, abs=1e-3)
    assert np.allclose(res["zeta"], res["zeta_fit"], atol=0.01)
    assert network.mu_star_direct(c)["mu_star"] == pytest.approx(expected, abs=1e-3)


def test_branch_weight_is_exact_and_force_weight_is_not():
    """Branch lengths correlated with the forces (soft cohesive contacts): the
    branch-weighted eq. (8.1) equals eq. (5.1) to round-off, the paper's
    plain-force version does not."""
    rng = np.random.default_rng(1)
    phi = rng.uniform(0, np.pi, 5000)
    N = 1.0 + 0.8 * np.cos(2 * (phi - 2.3)) + rng.normal(0, 3, phi.size)
    length = 1.0 - 0.03 * N                       # more repulsive, more overlap
    T = 0.3 * np.cos(2 * (phi - 1.5)) + rng.normal(0, 0.5, phi.size)
    c = make_contacts(phi, N, T, length=length, Na=np.full_like(phi, -2.0))
    direct = network.mu_star_direct(c)["mu_star"]
    branch = network.angular_distributions(c, weight="branch")
    force = network.angular_distributions(c, weight="force")
    assert branch["mu_star"] == pytest.approx(direct, rel=1e-10)
    assert abs(force["mu_star"] - direct) > 0.02 * abs(direct)
    with pytest.raises(ValueError, match="weight"):
        network.angular_distributions(c, weight="length")


def test_stress_sign_and_pair_order():
    """A repulsive contact gives P > 0; a contact pair listed either way round
    (b -> -b) gives the same tensor; F = N n + T t with t = (-n_y, n_x)."""
    c = make_contacts([np.pi / 4], [2.0], [0.5])
    sig = network.stress_from_contacts(c, area=2.0)
    # F = 2 n + 0.5 t, b = n: F (x) b = 2 n n + 0.5 sym(t n)
    n = np.array([1, 1]) / np.sqrt(2)
    t = np.array([-1, 1]) / np.sqrt(2)
    expect = (2 * np.outer(n, n) + 0.25 * (np.outer(t, n) + np.outer(n, t))) / 2.0
    assert np.allclose(sig, expect)
    P, S = network.pressure_shear(sig)
    assert P == pytest.approx(0.5) and S == pytest.approx(-0.5)
    flipped = make_contacts([np.pi / 4 + np.pi], [2.0], [0.5], ids=([2], [1]))
    assert np.allclose(network.stress_from_contacts(flipped, area=2.0), sig)
    # default area: the box
    assert np.allclose(network.stress_from_contacts(c), sig * 2.0 / BOX.area)


# ---------------------------------------------------------------- section 8.1 and the rest

def test_normal_force_distribution_known_values():
    Nc = 2.0
    x = np.array([-1.0, -0.5, -0.25, 0.0, 0.5, 1.5, 2.0, 3.0])   # N/Nc
    c = make_contacts(np.linspace(0.1, 3.0, x.size), x * Nc, Na=np.full(x.size, -1.5))
    c.Nv[:] = 100.0                              # excluded (N = Ne + Na, section 8.1)
    res = network.normal_force_distribution(c, Nc, bins=4, range=(-1.0, 3.0))
    assert res["std"] == pytest.approx(np.std(x))
    assert res["mean"] == pytest.approx(np.mean(x))
    assert res["scale_name"] == "Nc" and res["count"] == x.size
    assert np.allclose(res["pdf"], np.array([3, 2, 1, 2]) / x.size)    # bin width 1
    assert np.allclose(res["centers"], [-0.5, 0.5, 1.5, 2.5])
    # two frames: the per-frame standard deviations
    two = network.normal_force_distribution([c, c], Nc)
    assert np.allclose(two["std_frames"], np.std(x)) and two["std"] == pytest.approx(np.std(x))
    # cohesionless: scaled by <N>
    res0 = network.normal_force_distribution(c, 0.0)
    assert res0["scale_name"] == "<N>" and res0["mean"] == pytest.approx(1.0)
    assert res0["std"] == pytest.approx(np.std(x) / np.mean(x))
    with_v = network.normal_force_distribution(c, Nc, include_viscous=True)
    assert with_v["mean"] == pytest.approx(np.mean(x) + 50.0)


def test_h_star_eq44_is_the_static_deflection_at_N_equal_Pd():
    """h*(eta) = h0 (1 + 2 eta + 2 sqrt(eta + eta^2)) is the deflection of the
    static law N = kn h - sqrt(4 kn Nc h) carrying N = P d (P = d = 1)."""
    for eta, h0 in ((0.0, 1e-5), (1.0, 1e-4), (30.0, 1e-3), (85.0, 1e-5)):
        kn, Nc = 1.0 / h0, eta
        h = network.h_star_eq44(eta, h0)
        Ne, Na = kn * h, -np.sqrt(4 * kn * Nc * h)
        assert Ne + Na == pytest.approx(1.0, rel=1e-9)
        c = make_contacts([0.3, 1.2], [1.0, 1.0], Na=[Na, Na])
        assert network.stiffness_number(c, kn) == pytest.approx(h, rel=1e-12)
    assert network.h_star_eq44(0.0, 1e-5) == pytest.approx(1e-5)
    assert network.h_star_eq44(1.0, 1.0) == pytest.approx(3 + 2 * np.sqrt(2))


def test_coordination_and_sliding():
    frame = cio.Frame(0, 0.0, BOX, np.array([1, 2, 3, 4, 5]), np.array([1, 1, 1, 2, 1]),
                      *(np.zeros(5) for _ in range(5)), np.full(5, 0.5), np.ones(5))
    c = make_contacts([0.1, 0.2, 0.3, 0.4], [1, 1, 1, 1], ids=([1, 3, 3, 5], [2, 2, 4, 1]),
                      sliding=[True, False, False, False])
    # contacts between flowing grains: 1-2, 3-2, 5-1 (3-4 is with a wall grain)
    assert network.coordination(c, frame) == pytest.approx(2 * 3 / 4)
    assert network.coordination(c, n_grains=5) == pytest.approx(2 * 4 / 5)
    assert network.sliding_fraction([c, c]) == pytest.approx(0.25)
    bad = make_contacts([0.1], [1.0], ids=([1], [9]))
    with pytest.raises(ValueError, match="not in the atom frame"):
        network.coordination(bad, frame)


def test_block_error():
    rng = np.random.default_rng(3)
    x = rng.normal(0, 1, 1000)
    err = network.block_error(x, nblocks=10)
    assert 0.5 / np.sqrt(1000) < err < 2 / np.sqrt(1000)
    assert math.isnan(network.block_error(x[:1]))
    # ratio form: constant ratio, no error
    assert network.block_error(2 * np.arange(1, 11.0), np.arange(1, 11.0)) == 0.0


# ---------------------------------------------------------------- synthetic run directories

ATOM_HEADER = "id type x y z radius mass vx vy vz omegaz ix iy"


def write_atom_dump(path, steps, pos, radius, types=None, box=(0.0, 20.0, 0.0, 10.0, 0.0),
                    columns=ATOM_HEADER, z=None):
    xlo, xhi, ylo, yhi, xy = box
    n = len(radius)
    types = np.ones(n, int) if types is None else types
    with open(path, "w") as fh:
        for step in steps:
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n"
                     "ITEM: BOX BOUNDS xy xz yz pp pp pp\n"
                     f"{xlo + min(0, xy)} {xhi + max(0, xy)} {xy}\n{ylo} {yhi} 0\n-0.5 0.5 0\n"
                     f"ITEM: ATOMS {columns}\n")
            for k in range(n):
                row = {"id": k + 1, "type": types[k], "x": pos[k][0], "y": pos[k][1],
                       "z": 0.0 if z is None else z[k], "radius": radius[k],
                       "mass": np.pi * radius[k] ** 2, "vx": 0.1 * pos[k][1], "vy": 0.0,
                       "vz": 0.0, "omegaz": 0.0, "ix": 0, "iy": 0}
                fh.write(" ".join(str(row[c]) for c in columns.split()) + "\n")


def write_contact_dump(path, steps, rows, columns=" ".join(cio.CONTACT_COLUMNS)):
    with open(path, "w") as fh:
        for step in steps:
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\n"
                     "ITEM: BOX BOUNDS xy xz yz pp pp pp\n0 20 0\n0 10 0\n-0.5 0.5 0\n"
                     f"ITEM: ENTRIES {columns}\n")
            for r in rows:
                fh.write(" ".join(str(v) for v in r[:len(columns.split())]) + "\n")


#: 4 disks in a row along x (touching pairs 1-2, 2-3) and one apart
POS = [(2.0, 5.0), (2.95, 5.0), (3.9, 5.0), (10.0, 2.0)]
RAD = [0.5, 0.5, 0.5, 0.5]
ROWS = [(1, 2, 0.95, 0.0, 50.0, 0.0, -20.0, 1.0, 0.002, 0, 0),
        (2, 3, 0.95, 0.0, 50.0, 0.0, -20.0, -1.0, -0.002, 1, 0)]


def good_run(tmp_path, **summary):
    run = tmp_path / "run"
    run.mkdir()
    write_atom_dump(run / "dump.atoms.lammpstrj", [0, 10], POS, RAD)
    write_contact_dump(run / "dump.contacts", [0, 10], ROWS)
    (run / "summary.json").write_text(json.dumps(dict({"eta": 1.0, "h0": 1e-2}, **summary)))
    return run


def test_check_run_accepts_a_good_run_and_analyze_runs(tmp_path):
    run = good_run(tmp_path)
    files = network.check_run(run)
    assert files.steps == [0, 10] and files.n_atoms == 4 and files.contact_counts == [2, 2]
    res = network.analyze(run)
    assert res["Z"] == pytest.approx(2 * 2 / 4)
    assert res["sliding_fraction"] == pytest.approx(0.5)
    # two horizontal contacts: no shear stress, P = sum N l / (2 A)
    assert res["P"] == pytest.approx(2 * 30.0 * 0.95 / (2 * 200.0))
    assert res["mu_star"] == pytest.approx(0.0, abs=1e-12)
    assert res["h_star"] == pytest.approx(50.0 * 1e-2)


@pytest.mark.parametrize("case,match", [
    ("empty atoms", r"dump.atoms.lammpstrj: atom dump is empty"),
    ("empty contacts", r"dump.contacts: contact dump is empty"),
    ("no frames", r"dump.atoms.lammpstrj: no frames"),
    ("missing atom column", r"dump.atoms.lammpstrj: atom dump lacks columns radius"),
    ("missing contact column", r"dump.contacts: contact dump lacks columns .*T"),
    ("3D", r"dump.atoms.lammpstrj: a 3D dump \(z"),
    ("foreign ids", r"dump.contacts: contact ids of step 0 are not atoms of "
                    r"dump.atoms.lammpstrj: 7"),
    ("other steps", r"dump.contacts: its 2 frames do not match"),
    ("truncated", r"dump.contacts: truncated at step 10"),
    ("extra contact frame", r"dump.contacts: its 3 frames do not match the 2 frames"),
    ("atoms change", r"the number of atoms changes between frames"),
    ("no summary", r"summary.json: no summary"),
    ("summary without eta", r"summary.json: missing numeric keys eta"),
    ("no contact dump", r"dump.contacts: contact dump not found"),
])
def test_check_run_rejects(tmp_path, case, match):
    """The same errors from the check of a whole run directory and from the
    one pass, which checks the dumps as it reads them."""
    run = good_run(tmp_path)
    atoms, contacts = run / "dump.atoms.lammpstrj", run / "dump.contacts"
    if case == "empty atoms":
        atoms.write_text("")
    elif case == "empty contacts":
        contacts.write_text("")
    elif case == "no frames":
        atoms.write_text("this is not a dump\n")
    elif case == "missing atom column":
        write_atom_dump(atoms, [0, 10], POS, RAD, columns=ATOM_HEADER.replace(" radius", ""))
    elif case == "missing contact column":
        write_contact_dump(contacts, [0, 10], [r[:7] + r[8:] for r in ROWS],
                           columns=" ".join(c for c in cio.CONTACT_COLUMNS if c != "T"))
    elif case == "3D":
        write_atom_dump(atoms, [0, 10], POS, RAD, z=[0.0, 0.3, -0.2, 0.1])
    elif case == "foreign ids":
        write_contact_dump(contacts, [0, 10], ROWS + [(3, 7) + ROWS[0][2:]])
    elif case == "other steps":
        write_contact_dump(contacts, [0, 20], ROWS)
    elif case == "truncated":
        text = contacts.read_text().splitlines()
        contacts.write_text("\n".join(text[:-1]) + "\n")
    elif case == "extra contact frame":
        write_contact_dump(contacts, [0, 10, 20], ROWS)
    elif case == "atoms change":
        with open(atoms, "a") as fh:           # a third frame of 3 atoms
            tail = run / "tail"
            write_atom_dump(tail, [20], POS[:3], RAD[:3])
            fh.write(tail.read_text())
        tail.unlink()
        write_contact_dump(contacts, [0, 10, 20], ROWS)
    elif case == "no summary":
        (run / "summary.json").unlink()
    elif case == "summary without eta":
        (run / "summary.json").write_text(json.dumps({"h0": 1e-3}))
    elif case == "no contact dump":
        contacts.unlink()
    with pytest.raises(ValueError, match=match):
        network.check_run(run)
    with pytest.raises(ValueError, match=match):
        network.analyze(run)


def test_cli_reports_bad_input(tmp_path, capsys):
    run = good_run(tmp_path)
    (run / "dump.atoms.lammpstrj").write_text("")
    assert network.main(["network", str(run), "--no-progress"]) == 2
    assert "dump.atoms.lammpstrj: atom dump is empty" in capsys.readouterr().err


# ---------------------------------------------------------------- a real run

DECK = {"n": 200, "h0": 1e-3, "eta": 3, "I": 0.1, "strain": 4, "frames": 100}


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("network_run")
    out = work / "out"
    run_lammps(f"include {INPUTS / 'shear.in'}\n", work,
               variables=dict(DECK, out=out, deckdir=f"{INPUTS}/"), timeout=300)
    return out


@pytest.fixture(scope="module")
def real_contacts(real_run):
    return list(cio.iter_contacts(real_run / "dump.contacts"))


@pytest.fixture(scope="module")
def real_result(real_run):
    return network.analyze(real_run)


def test_real_eq81_equals_direct_mu_star(real_run, real_contacts, real_result):
    """Eq. (8.1) against S/P of eq. (5.1) over the same contacts, within 2 %
    (acceptance criterion) in both normalisations; the branch-weighted one
    also frame by frame to round-off (only the 1/(LH) of each frame differs
    over several frames)."""
    direct = network.mu_star_direct(real_contacts)
    mu = direct["mu_star"]
    assert mu > 0.2
    for weight in ("branch", "force"):
        ang = network.angular_distributions(real_contacts, weight=weight)
        assert ang["mu_star"] == pytest.approx(mu, rel=0.02), weight
        # both parts resist the shear; the normal part dominates (paper: 70-90 %)
        assert ang["mu_star_normal"] > 0 and ang["mu_star_tangential"] > 0
        assert 0.5 < ang["mu_star_normal"] / ang["mu_star"] < 0.95
        assert ang["mu_star_normal_binned"] == pytest.approx(ang["mu_star_normal"], rel=0.01)
    for c in real_contacts[::25]:
        one = network.angular_distributions(c, weight="branch")["mu_star"]
        assert one == pytest.approx(network.mu_star_direct(c)["mu_star"], rel=1e-9)
    assert real_result["mu_star"] == pytest.approx(mu)
    assert real_result["mu_star_eq81"] == pytest.approx(
        real_result["mu_star_normal"] + real_result["mu_star_tangential"])
    # the paper's plain forces by default (issue 15), both weightings kept
    assert real_result["weight"] == "force"
    assert real_result["mu_star_eq81"] == real_result["mu_star_eq81_force"]
    branch = network.angular_distributions(real_contacts, weight="branch")
    assert real_result["mu_star_eq81_branch"] == pytest.approx(branch["mu_star"], rel=1e-12)


def test_real_direct_mu_star_and_Z_agree_with_the_deck_summary(real_run, real_result):
    """The deck's mu* is <S>/<P> of the pair virial sampled every 20 steps in
    blocks of strain 1; ours <S>/<P> of eq. (5.1) over the 100 dump frames of
    the same production.  Statistical comparison: the difference must be
    below 3 combined standard errors (ours blocked over frames, the deck's
    over its blocks) plus 2 % for what the two samplings do not share."""
    s = json.loads((real_run / "summary.json").read_text())
    r = real_result
    tol = 3 * math.hypot(s["mu_star_err"], r["mu_star_err"]) + 0.02 * abs(s["mu_star"])
    assert abs(r["mu_star"] - s["mu_star"]) < tol, (r["mu_star"], s["mu_star"], tol)
    assert r["mu_star_err"] < 0.2 * r["mu_star"]
    tolZ = 3 * math.hypot(s["Z_err"], r["Z_err"]) + 0.01
    assert abs(r["Z"] - s["Z"]) < tolZ, (r["Z"], s["Z"], tolZ)
    assert r["grains"] == DECK["n"] and r["frames"] == DECK["frames"]


def test_real_forces_sliding_and_h_star(real_result, real_contacts):
    r = real_result
    # static part of the law: N = Ne + Na >= -Nc (section 8.1)
    Nc = DECK["eta"]
    for c in real_contacts:
        assert ((c.Ne + c.Na) / Nc).min() >= -1 - 1e-6
    assert 0.1 < r["std_N_over_Nc"] < 10
    assert 0 <= r["sliding_fraction"] < 0.5
    # |T| <= mu Ne, equality on the sliding contacts.  Not to round-off: the
    # dump's Ne is that of the positions at the end of the step, the Coulomb
    # projection used the force evaluation's; the two differ by up to a
    # step's change of Ne, large for the rare weak, fast-changing contacts
    # (~0.3 % of the contacts here exceed 1.01 mu Ne)
    ratio = np.concatenate([np.abs(c.T) / (0.4 * c.Ne) for c in real_contacts])
    sliding = np.concatenate([c.sliding for c in real_contacts])
    assert np.mean(ratio > 1.01) < 0.01
    assert np.median(ratio[sliding]) == pytest.approx(1.0, abs=1e-3)
    assert np.median(ratio[~sliding]) < 0.9
    # h* = <h>/d against eq. (4.4) (the deflection at N = P d): same scale
    assert 0.5 < r["h_star"] / r["h_star_eq44"] < 2.0
    assert r["h_star_eq44"] == pytest.approx(network.h_star_eq44(3, 1e-3))


def test_real_cli_writes_json_and_figures(real_run, capsys):
    parser = argparse.ArgumentParser()
    network.register_cli(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["network", str(real_run), "--no-progress"])
    assert args.func(args) == 0
    data = json.loads((real_run / "network.json").read_text())
    for key in ("mu_star", "mu_star_normal", "mu_star_tangential", "sliding_fraction",
                "std_N_over_Nc", "Z", "h_star", "mu_star_err", "Z_err", "h_star_err",
                "sliding_fraction_err", "std_N_over_Nc_err"):
        assert isinstance(data[key], float), key
    for name in ("fig14_normal_forces.png", "fig16_angular_distributions.png",
                 "fig17_mu_star_decomposition.png"):
        path = real_run / name
        assert path.is_file() and path.stat().st_size > 1000, name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "mu* =" in capsys.readouterr().out


# ---------------------------------------------------------------- Z and 1 vs 2 ranks

CONTINUE = DECK_2D + """
PROCESSORS
read_data       state.data
set             type 1 density/disc $(4.0/(PI*(1.0+0.4^2/12)))
pair_style      cohesive
pair_coeff      * * kn ${kn} kt $(0.5*v_kn) e 0.1 mu 0.4 nc ${nc} cohesion sqrt
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
timestep        ${dt}
fix             move all gear/sphere
fix             flat all enforce2d
fix             cell all shear/dilate biperiodic pressure 1.0 rate ${gdot}
compute         contacts all contact/local
thermo_style    custom step c_contacts
thermo_modify   norm no
thermo          50
dump            atoms all custom 50 out/dump.atoms.lammpstrj id type x y z radius mass vx vy vz omegaz ix iy
dump_modify     atoms sort id format float %.17g
dump            contacts all local 50 out/dump.contacts c_contacts[*]
dump_modify     contacts format float %.17g colname 1 id1 colname 2 id2 colname 3 bx colname 4 by colname 5 Ne colname 6 Nv colname 7 Na colname 8 T colname 9 delta colname 10 sliding colname 11 birth
run             200
"""


def write_data(frame: cio.Frame, path: Path):
    b = frame.box
    x, y = b.wrap(frame.x, frame.y)
    f = lambda v: repr(float(v))          # noqa: E731  (shortest exact decimal)
    lines = ["state of a shear run (test_network)", "", f"{len(x)} atoms", "1 atom types", "",
             f"{f(b.xlo)} {f(b.xlo + b.lx)} xlo xhi", f"{f(b.ylo)} {f(b.ylo + b.ly)} ylo yhi",
             "-0.5 0.5 zlo zhi", f"{f(b.xy)} 0.0 0.0 xy xz yz", "", "Atoms # sphere", ""]
    lines += [f"{int(i)} 1 {f(2 * r)} 1.0 {f(xi)} {f(yi)} 0.0"
              for i, r, xi, yi in zip(frame.ids, frame.radius, x, y)]
    lines += ["", "Velocities", ""]
    lines += [f"{int(i)} {f(vx)} {f(vy)} 0.0 0.0 0.0 {f(w)}"
              for i, vx, vy, w in zip(frame.ids, frame.vx, frame.vy, frame.omega)]
    path.write_text("\n".join(lines) + "\n")


def thermo_counts(log: str) -> dict[int, int]:
    """step -> c_contacts from the thermo table of a log."""
    counts, on = {}, False
    for line in log.splitlines():
        words = line.split()
        if words[:2] == ["Step", "c_contacts"]:
            on = True
            continue
        if on and len(words) == 2 and re.fullmatch(r"\d+", words[0]):
            counts[int(words[0])] = int(float(words[1]))
        elif on:
            on = False
    return counts


@pytest.fixture(scope="module")
def continued(real_run, tmp_path_factory):
    """200 steps from the last frame of the real run, on 1 and on 2 ranks."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        frames = list(cio.iter_frames(real_run / "dump.atoms.lammpstrj"))
    s = json.loads((real_run / "summary.json").read_text())
    out = {}
    for nprocs in (1, 2):
        work = tmp_path_factory.mktemp(f"continue{nprocs}")
        (work / "out").mkdir()
        write_data(frames[-1], work / "state.data")
        (work / "out" / "summary.json").write_text(json.dumps({"eta": s["eta"], "h0": s["h0"]}))
        deck = CONTINUE.replace("PROCESSORS", "processors 2 1 1" if nprocs == 2 else "")
        run = run_lammps(deck, work, nprocs=nprocs, timeout=120,
                         variables={"kn": 1.0 / s["h0"], "nc": s["eta"], "dt": s["timestep"],
                                    "gdot": s["I"]})
        out[nprocs] = (work / "out", thermo_counts(run.log))
    return out


def test_Z_equals_the_count_of_compute_contact_local(continued):
    """Z of the analysis (2 contacts / grains, from the dumps) equals
    2 c_contacts / count(all) printed by the deck at every dump step."""
    for nprocs, (out, counts) in continued.items():
        steps = network.check_run(out).steps
        assert len(steps) == 5 and set(steps) <= set(counts), (steps, counts)
        res = network.analyze(out, keep_frames=True)
        Z_deck = [2.0 * counts[s] / DECK["n"] for s in steps]
        assert np.array_equal(res["frames_series"]["Z"], Z_deck), nprocs


def _pairs(c: cio.Contacts):
    """Contacts keyed by the unordered pair: (N, T, b oriented from the lower id)."""
    sign = np.where(c.id1 < c.id2, 1.0, -1.0)
    key = [tuple(k) for k in np.sort(np.column_stack([c.id1, c.id2]), axis=1)]
    return {k: (n, t, s * bx, s * by) for k, n, t, s, bx, by in
            zip(key, c.N, c.T, sign, c.bx, c.by)}


@pytest.mark.mpi
def test_one_and_two_ranks_give_the_same_network(continued):
    """The same 200 steps on 1 and 2 ranks: the same contacts (matched by pair,
    whatever the order of rows or of the two ids) with the same forces, and
    the same analysis results.  Round-off of the force sums differs between
    the rank counts; after 200 steps it is below 1e-10 (test_cell_equivalence),
    so 1e-7 leaves room."""
    (out1, _), (out2, _) = continued[1], continued[2]
    c1 = list(cio.iter_contacts(out1 / "dump.contacts"))
    c2 = list(cio.iter_contacts(out2 / "dump.contacts"))
    assert [c.step for c in c1] == [c.step for c in c2]
    scale = max(np.max(np.abs(c.N)) for c in c1)
    for a, b in zip(c1, c2):
        pa, pb = _pairs(a), _pairs(b)
        assert set(pa) == set(pb), a.step
        diff = max(max(abs(x - y) for x, y in zip(pa[k], pb[k])) for k in pa)
        assert diff < 1e-7 * scale, (a.step, diff)
    r1, r2 = network.analyze(out1), network.analyze(out2)
    for key in ("mu_star", "mu_star_normal", "mu_star_tangential", "sliding_fraction",
                "std_N_over_Nc", "Z", "h_star", "P"):
        assert r1[key] == pytest.approx(r2[key], rel=1e-7, abs=1e-12), key
