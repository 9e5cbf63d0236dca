# SPDX-License-Identifier: GPL-2.0-or-later
"""Wrong inputs must stop LAMMPS with an ERROR that names the problem.

Every case is the small valid deck below (2 touching disks, pair style
cohesive, ``run 0``) with exactly one thing wrong.  LAMMPS must exit with
code 1 (an ERROR, not a signal, a crash or a hang) and print an ERROR line
holding a specific part of the message written in the C++ sources.

The shear deck (inputs/shear.in) checks its own variables before anything
runs; those checks are tested at the end.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import INPUTS, LMP, mpiexec_command

TIMEOUT = 60  # seconds; a wrong input must fail quickly, never hang

GOOD_COEFF = "pair_coeff 1 1 kn 1000 kt 500 e 0.1 mu 0.4 nc 1 cohesion sqrt"

# one command per key, in deck order; a case replaces or drops some of them
BASE = {
    "dimension": "dimension 2",
    "units": "units lj",
    "atom_style": "atom_style sphere",
    "atom_modify": None,
    "boundary": "boundary p p p",
    "comm_modify": "comm_modify vel yes",
    "region": "region box block 0 10 0 10 -0.5 0.5",
    "create_box": "create_box 1 box",
    "atom1": "create_atoms 1 single 4.0 5.0 0.0",
    "atom2": "create_atoms 1 single 4.95 5.0 0.0",
    "set": "set group all diameter 1.0 density/disc 1.0",
    "pair_style": "pair_style cohesive",
    "pair_coeff": GOOD_COEFF,
    "pair_coeff2": None,
    "compute": None,
    "run": "run 0",
}


def deck(**changes: str | None) -> str:
    """The base deck with some commands replaced (a string) or dropped (None)."""
    unknown = set(changes) - set(BASE)
    assert not unknown, f"unknown deck keys {unknown}"
    commands = dict(BASE, **changes)
    return "\n".join(line for line in commands.values() if line is not None) + "\n"


def coeff(**values: str | None) -> str:
    """pair_coeff 1 1 with the standard values, some replaced or dropped."""
    params = {"kn": "1000", "kt": "500", "e": "0.1", "mu": "0.4", "nc": "1"}
    params.update(values)
    words = [f"{k} {v}" for k, v in params.items() if v is not None]
    return "pair_coeff 1 1 " + " ".join(words)


TWO_TYPES = {
    "create_box": "create_box 2 box",
    "atom2": "create_atoms 2 single 4.95 5.0 0.0",
}

# (id, deck changes, substring of the expected ERROR message)
CASES = [
    # --- pair_coeff values out of range
    ("kn_zero", {"pair_coeff": coeff(kn="0")}, "kn must be > 0"),
    ("kn_negative", {"pair_coeff": coeff(kn="-1000")}, "kn must be > 0"),
    ("kt_negative", {"pair_coeff": coeff(kt="-1")}, "kt must be >= 0"),
    ("e_zero", {"pair_coeff": coeff(e="0")}, "restitution e must be in (0, 1]"),
    ("e_above_one", {"pair_coeff": coeff(e="1.5")}, "restitution e must be in (0, 1]"),
    ("e_negative", {"pair_coeff": coeff(e="-0.1")}, "restitution e must be in (0, 1]"),
    ("mu_negative", {"pair_coeff": coeff(mu="-0.4")}, "friction mu must be >= 0"),
    ("nc_negative", {"pair_coeff": coeff(nc="-1")}, "cohesion nc must be >= 0"),
    ("kn_not_a_number", {"pair_coeff": coeff(kn="abc")},
     "Expected floating point parameter instead of 'abc'"),
    # --- pair_coeff syntax
    ("missing_nc", {"pair_coeff": coeff(nc=None)}, "missing keyword 'nc'"),
    ("missing_kt", {"pair_coeff": coeff(kt=None)}, "missing keyword 'kt'"),
    ("no_keywords", {"pair_coeff": "pair_coeff 1 1"}, "missing keyword 'kn'"),
    ("unknown_keyword", {"pair_coeff": GOOD_COEFF + " gamma 2"}, "unknown keyword 'gamma'"),
    ("keyword_twice", {"pair_coeff": coeff() + " mu 0.5"}, "keyword 'mu' given twice"),
    ("cohesion_twice", {"pair_coeff": GOOD_COEFF + " cohesion dmt"},
     "keyword 'cohesion' given twice"),
    ("keyword_without_value", {"pair_coeff": coeff() + " cohesion"},
     "keyword 'cohesion' needs a value"),
    ("last_value_missing", {"pair_coeff": "pair_coeff 1 1 kn 1000 kt 500 e 0.1 mu 0.4 nc"},
     "keyword 'nc' needs a value"),
    ("unknown_cohesion_law", {"pair_coeff": coeff() + " cohesion jkr"},
     "unknown cohesion law 'jkr'"),
    ("type_out_of_range", {"pair_coeff": GOOD_COEFF.replace("1 1", "1 2", 1)},
     "Numeric index 2 is out of bounds"),
    # --- pair_style
    ("pair_style_arguments", {"pair_style": "pair_style cohesive 1.0"},
     "Pair style cohesive: unknown keyword '1.0' (accepted: substep yes|no, reach pair|global|all)"),
    ("pair_style_reach", {"pair_style": "pair_style cohesive reach fast"},
     "Pair style cohesive: unknown reach 'fast'; accepted: pair, global, all"),
    # --- requirements checked at init
    ("dimension_3",
     {"dimension": "dimension 3", "set": "set group all diameter 1.0 density 1.0"},
     "Pair style cohesive is a 2D contact law of disks"),
    ("atom_style_atomic", {"atom_style": "atom_style atomic", "set": "mass * 1.0"},
     "use 'atom_style sphere'"),
    ("no_comm_modify_vel", {"comm_modify": None}, "add 'comm_modify vel yes'"),
    ("no_atom_ids", {"atom_modify": "atom_modify id no"}, "atom IDs"),
    ("periodic_box_too_small",
     {"region": "region box block 0 1.9 0 10 -0.5 0.5", "atom1": None,
      "atom2": "create_atoms 1 single 1.0 5.0 0.0"},
     "periodic box length 1.9 in x must exceed twice the largest contact distance"),
    # --- coefficients are not mixed
    ("missing_cross_pair", dict(TWO_TYPES, pair_coeff2=GOOD_COEFF.replace("1 1", "2 2", 1)),
     "no pair_coeff for atom types 1 2"),
    ("missing_type_pair", dict(TWO_TYPES), "All pair coeffs are not set"),
    # --- compute contact/local
    ("compute_extra_argument", {"compute": "compute c all contact/local 5"},
     "it takes no arguments after the style (got 1)"),
    ("compute_without_cohesive",
     {"pair_style": "pair_style zero 1.0", "pair_coeff": "pair_coeff * *",
      "compute": "compute c all contact/local"},
     "Compute contact/local requires pair style cohesive"),
]


def assert_lammps_error(run, expected: str) -> None:
    tail = "\n".join(run.stdout.splitlines()[-25:])
    assert run.returncode >= 0, f"lmp killed by signal {-run.returncode}:\n{tail}"
    assert run.returncode == 1, f"lmp exit code {run.returncode}, expected 1:\n{tail}"
    assert "ERROR" in run.stdout, f"no ERROR printed:\n{tail}"
    assert expected in run.error_text(), (
        f"ERROR does not contain {expected!r}; got:\n{run.error_text() or tail}")


def test_base_deck_runs(lammps):
    """The unmodified deck is valid, so each case fails for its one change only."""
    run = lammps(deck(compute="compute c all contact/local"), timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-3000:]
    assert "ERROR" not in run.stdout


def test_two_type_deck_runs(lammps):
    """The two-type deck with every type pair given is valid."""
    run = lammps(deck(**TWO_TYPES, pair_coeff="pair_coeff * * kn 1000 kt 500 e 0.1 mu 0.4 nc 1"),
                 timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-3000:]


@pytest.mark.parametrize("changes, expected", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_bad_input(lammps, changes, expected):
    run = lammps(deck(**changes), timeout=TIMEOUT, check=False)
    assert_lammps_error(run, expected)


# ------------------------------------------------- shear deck's own checks

SHEAR_CASES = [
    ("eta", "-1"),
    ("I", "0"),
    ("I", "2"),
    ("h0", "0"),
    ("n", "3"),
    ("e", "0"),
    ("mu", "-0.1"),
    ("strain", "0"),
    ("integrator", "foo"),
    ("route", "foo"),
    ("checkpoint", "-1"),
    ("resume", "maybe"),
]


# ------------------------------------------- walls deck (inputs/shear_walls.in)

WALLS_DECK_CASES = [
    ("eta", "-1"),
    ("I", "0"),
    ("integrator", "foo"),
    ("checkpoint", "-2"),
]

# ------------------------------------------- chute deck (inputs/chute.in)

CHUTE_DECK_CASES = [
    ("theta", "90"),
    ("theta", "120"),
    ("theta", "-1"),
    ("Bog", "-1"),
    ("nbase", "0"),      # a base with no grains
    ("nbase", "100"),    # base grains too small to touch along L = 50
    ("L", "2"),
    ("n", "3"),
    ("h0", "0"),
    ("time", "0"),
    ("ramp", "5"),
    ("maxtransient", "2"),
    ("steadytol", "0"),
    ("steadyblocks", "3"),
    ("plugrate", "1"),
    ("kestop", "1"),
    ("integrator", "foo"),
]

DECK_CASES = ([("shear.in", n, v) for n, v in SHEAR_CASES]
              + [("shear_walls.in", n, v) for n, v in WALLS_DECK_CASES]
              + [("chute.in", n, v) for n, v in CHUTE_DECK_CASES])


def run_deck(tmp_path: Path, deck: str, timeout: float = TIMEOUT,
             **variables: str) -> tuple[int, str, Path]:
    """Run inputs/DECK with ``-var`` VARIABLES (deckdir and out by default):
    exit code, screen output (stdout + stderr) and the run directory."""
    deck_path = INPUTS / deck
    assert deck_path.is_file(), deck_path
    out = tmp_path / "out"
    variables = dict({"out": str(out), "deckdir": f"{INPUTS}/"}, **variables)
    cmd = [LMP, "-in", str(deck_path), "-nocite", "-log", "none"]
    for key, value in variables.items():
        cmd += ["-var", key, value]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, OMP_NUM_THREADS="1"))
    return proc.returncode, proc.stdout + proc.stderr, out


def assert_variable_rejected(returncode: int, text: str, out: Path, name: str, value: str,
                             expected: str | None = None) -> None:
    """LAMMPS stopped with exit code 1 (an ERROR: no signal, crash or Python
    traceback) on an ERROR line naming NAME = VALUE (and holding EXPECTED),
    before anything was built or run."""
    tail = "\n".join(text.splitlines()[-20:])
    assert returncode == 1, f"exit code {returncode}:\n{tail}"
    assert "Traceback" not in text and "Segmentation" not in text, tail
    lines = [line for line in text.splitlines() if line.startswith("ERROR")]
    assert lines, f"no ERROR line:\n{tail}"
    assert lines[0].startswith(f"ERROR: variable {name} "), lines[0]
    assert f"= {value}" in lines[0], lines[0]
    if expected is not None:
        assert expected in lines[0], f"{expected!r} not in {lines[0]!r}"
    # refused before anything was built or run
    assert "Created" not in text and "Setting up" not in text, tail
    assert not (out / "summary.json").exists()


@pytest.mark.parametrize("deck, name, value", DECK_CASES,
                         ids=[f"{d}:{n}={v}" for d, n, v in DECK_CASES])
def test_deck_rejects(tmp_path, deck, name, value):
    returncode, text, out = run_deck(tmp_path, deck, **{name: value})
    assert_variable_rejected(returncode, text, out, name, value)


# ------------------------------------------- values that are not numbers,
# integers or one of the accepted words (command check_var, docs/check_var.md):
# the ERROR names the variable, its value and what is accepted

DECK_MESSAGES = [
    ("shear.in", "n", "abc", "expected an integer >= 16"),
    ("shear.in", "n", "12.5", "expected an integer >= 16"),
    ("shear.in", "n", "1e3", "expected an integer >= 16"),
    ("shear.in", "I", "abc", "expected a number in (0, 1]"),
    ("shear.in", "I", "2", "expected a number in (0, 1]"),
    ("shear.in", "I", "0", "expected a number in (0, 1]"),
    ("shear.in", "I", "nan", "expected a number in (0, 1]"),
    ("shear.in", "I", "0.1x", "expected a number in (0, 1]"),
    ("shear.in", "h0", "inf", "expected a number in (0, 0.01]"),
    ("shear.in", "eta", "1,5", "expected a number >= 0"),
    ("shear.in", "seed", "1.5", "expected an integer in (0, 899000000]"),
    ("shear.in", "seed", "0", "expected an integer in (0, 899000000]"),
    ("shear.in", "frames", "ten", "expected an integer >= 1"),
    ("shear.in", "maxtransient", "40.5", "expected an integer >= 4"),
    ("shear.in", "checkpoint", "-1", "expected a number >= 0"),
    ("shear.in", "route", "foo", "accepted project, lammps"),
    ("shear.in", "resume", "maybe", "accepted yes, no"),
    ("shear.in", "kinetic", "1", "accepted yes, no"),
    ("shear.in", "substep", "on", "accepted yes, no"),
    ("shear.in", "integrator", "euler", "accepted gear, verlet"),
    ("shear.in", "dtfactor", "4", "expected a number >= 5"),
    ("shear.in", "px", "abc", "expected an integer >= 0"),
    ("shear.in", "px", "-1", "expected an integer >= 0"),
    ("shear_walls.in", "n", "abc", "expected an integer >= 16"),
    ("shear_walls.in", "I", "abc", "expected a number in (0, 1]"),
    ("chute.in", "theta", "abc", "expected a number in [0, 90)"),
    ("chute.in", "L", "abc", "expected a number >= 5"),
    ("chute.in", "nbase", "100", "expected an integer in [42, 62]"),
    ("chute.in", "nbase", "50.5", "expected an integer in [42, 62]"),
    ("chute.in", "n", "1e3", "expected an integer >= 16"),
    ("chute.in", "ramp", "-1.5", "expected a number in [-1, 1]"),
    ("chute.in", "kestop", "abc", "expected a number in (0, 1)"),
    ("chute.in", "maxtransient", "4.5", "expected an integer >= 4"),
    ("chute.in", "steadytol", "0.6", "expected a number in (0, 0.5]"),
    ("chute.in", "steadyblocks", "61", "expected an integer in [4, 60]"),
    ("chute.in", "seed", "-3", "expected an integer in (0, 899000000]"),
    ("chute.in", "checkpoint", "-1", "expected a number >= 0"),
    ("chute.in", "resume", "maybe", "accepted yes, no"),
]


@pytest.mark.parametrize("deck, name, value, expected", DECK_MESSAGES,
                         ids=[f"{d}:{n}={v}" for d, n, v, _ in DECK_MESSAGES])
def test_deck_names_value_and_range(tmp_path, deck, name, value, expected):
    returncode, text, out = run_deck(tmp_path, deck, **{name: value})
    assert_variable_rejected(returncode, text, out, name, value, expected)


@pytest.mark.parametrize("deck", ["shear.in", "shear_walls.in", "chute.in"])
def test_deck_names_a_missing_deckdir(tmp_path, deck):
    missing = tmp_path / "nowhere"
    returncode, text, out = run_deck(tmp_path, deck, deckdir=str(missing))
    lib = "chute_params.in" if deck == "chute.in" else "params.in"
    assert_variable_rejected(returncode, text, out, "deckdir", str(missing),
                             f"{missing}/lib/{lib} not found; run from the repository root "
                             "or pass -var deckdir /path/to/inputs")


@pytest.mark.parametrize("deck, lib", [("shear_walls.in", "params.in"),
                                       ("chute.in", "chute_params.in")])
def test_deckdir_without_trailing_slash(tmp_path, deck, lib):
    """-var deckdir /path/inputs finds inputs/lib/...: the run gets past
    lib/LIB and lib/common.in, where a wrong e stops it."""
    returncode, text, out = run_deck(tmp_path, deck, deckdir=str(INPUTS), e="0")
    assert "inputslib" not in text, text[-2000:]
    assert_variable_rejected(returncode, text, out, "e", "0", "expected a number in (0, 1]")


def test_shear_deck_takes_deckdir_without_slash_and_other_spellings(tmp_path):
    """A small shear run (as tests/test_shear_deck.py) to its summary with
    deckdir without its trailing slash and I = .1, n = +200: the deck takes
    them and writes them in plain form (summary.json is valid JSON)."""
    returncode, text, out = run_deck(
        tmp_path, "shear.in", timeout=300, deckdir=str(INPUTS), I=".1", n="+200",
        h0="1e-4", strain="2", block="0.5", frames="10", target_err="0")
    tail = "\n".join(text.splitlines()[-30:])
    assert returncode == 0, tail
    assert "ERROR" not in text, tail
    summary = json.loads((out / "summary.json").read_text())
    assert summary["I"] == 0.1 and summary["n"] == 200 and summary["min_strain"] == 2
    assert summary["stop_rule"] == "min_strain"
    assert f"variable deckdir = {INPUTS} redefined as {INPUTS}/" in text


# ------------------------------------------- command check_var itself

def check_var_deck(*lines: str) -> str:
    return "\n".join(lines) + "\n"


# (id, value of x, check_var arguments after the name, value printed after it)
CHECK_VAR_ACCEPTS = [
    ("leading_point", ".1", "number > 0 <= 1", "0.1"),
    ("exponent", "1e-1", "number > 0 <= 1", "1e-1"),
    ("trailing_zero", "0.10", "number > 0 <= 1", "0.10"),
    ("plus_sign", "+1", "number > 0 <= 1", "1"),
    ("trailing_point", "1.", "number >= 1 <= 1", "1"),
    ("negative_leading_point", "-.5", "number >= -1 < 0", "-0.5"),
    ("large_plain", "1.e5", "number", "100000"),
    ("bounds_inclusive", "0", "number >= 0 <= 0", "0"),
    ("no_bounds", "-3.5", "number", "-3.5"),
    ("integer", "16", "integer >= 16", "16"),
    ("integer_plus", "+16", "integer >= 16", "16"),
    ("integer_leading_zero", "016", "integer >= 16 < 17", "16"),
    ("integer_negative", "-2", "integer > -3 < 0", "-2"),
    ("choice", "lammps", "choice project lammps", "lammps"),
    ("choice_with_hint", "no", "choice yes no hint 'a hint'", "no"),
]


@pytest.mark.parametrize("value, args, printed", [c[1:] for c in CHECK_VAR_ACCEPTS],
                         ids=[c[0] for c in CHECK_VAR_ACCEPTS])
def test_check_var_accepts(lammps, value, args, printed):
    run = lammps(check_var_deck(f"variable x index {value}", f"check_var x {args}",
                                "print \"x=[${x}]\""), timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-2000:]
    assert f"x=[{printed}]" in run.stdout, run.stdout[-2000:]


# (id, value of x, check_var arguments after the name, expected ERROR)
CHECK_VAR_REJECTS = [
    ("not_a_number", "abc", "number > 0 <= 1", "variable x = abc: expected a number in (0, 1]"),
    ("above", "2", "number > 0 <= 1", "variable x = 2: expected a number in (0, 1]"),
    ("strict_lower", "0", "number > 0", "variable x = 0: expected a number > 0"),
    ("strict_upper", "90", "number >= 0 < 90", "variable x = 90: expected a number in [0, 90)"),
    ("nan", "nan", "number", "variable x = nan: expected a number"),
    ("inf", "inf", "number", "variable x = inf: expected a number"),
    ("overflow", "1e999", "number", "variable x = 1e999: expected a number"),
    ("hex", "0x10", "number", "variable x = 0x10: expected a number"),
    ("trailing_garbage", "1.5abc", "number", "variable x = 1.5abc: expected a number"),
    ("empty_exponent", "1e", "number", "variable x = 1e: expected a number"),
    ("lone_point", ".", "number", "variable x = .: expected a number"),
    ("empty", "''", "number", 'variable x = "": expected a number'),
    ("integer_fraction", "12.5", "integer >= 16", "variable x = 12.5: expected an integer >= 16"),
    ("integer_exponent", "1e3", "integer", "variable x = 1e3: expected an integer"),
    ("integer_point_zero", "16.0", "integer", "variable x = 16.0: expected an integer"),
    ("integer_too_large", "99999999999999999999", "integer",
     "variable x = 99999999999999999999: expected an integer"),
    ("integer_range", "3", "integer >= 16 <= 20", "variable x = 3: expected an integer in [16, 20]"),
    ("choice", "foo", "choice project lammps", "variable x = foo: accepted project, lammps"),
    ("choice_case", "Yes", "choice yes no", "variable x = Yes: accepted yes, no"),
    ("hint", "-1", "number >= 0 hint 'the friction'",
     "variable x = -1: expected a number >= 0; the friction"),
]


@pytest.mark.parametrize("value, args, expected", [c[1:] for c in CHECK_VAR_REJECTS],
                         ids=[c[0] for c in CHECK_VAR_REJECTS])
def test_check_var_rejects(lammps, value, args, expected):
    run = lammps(check_var_deck(f"variable x index {value}", f"check_var x {args}",
                                "print REACHED"), timeout=TIMEOUT, check=False)
    assert_lammps_error(run, "ERROR: " + expected)
    assert "REACHED" not in run.stdout.replace("print REACHED", "")
    assert "Traceback" not in run.stdout


def test_check_var_missing_variable(lammps):
    run = lammps("check_var nosuch number > 0\n", timeout=TIMEOUT, check=False)
    assert_lammps_error(run, "ERROR: variable nosuch is not defined")


def test_check_var_atom_style_variable(lammps):
    run = lammps("variable a atom x\ncheck_var a number\n", timeout=TIMEOUT, check=False)
    assert_lammps_error(run, "variable a is an atom- or vector-style variable")


def test_check_var_equal_style_variable(lammps):
    """An equal-style variable is checked on its value, and left as it is."""
    run = lammps("variable a equal 2*8\ncheck_var a integer >= 16\nprint \"a=[${a}]\"\n",
                 timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-2000:]
    assert "a=[16]" in run.stdout and "redefined" not in run.stdout


# the command's own arguments: (id, check_var arguments, expected ERROR)
CHECK_VAR_SYNTAX = [
    ("no_kind", "check_var x", "Illegal check_var command: usage: check_var NAME"),
    ("nothing", "check_var", "Illegal check_var command: usage: check_var NAME"),
    ("unknown_kind", "check_var x real > 0",
     "check_var x: unknown kind 'real'; accepted: number, integer, choice, directory"),
    ("unknown_bound", "check_var x number = 1",
     "check_var x number: unknown argument '='; accepted: > A or >= A, < B or <= B"),
    ("bound_without_value", "check_var x number >", "check_var x: '>' needs a value"),
    ("bound_not_a_number", "check_var x number > abc",
     "check_var x number: the bound of '>' must be a number, got 'abc'"),
    ("bound_nan", "check_var x number < nan",
     "check_var x number: the bound of '<' must be a number, got 'nan'"),
    ("integer_bound_fraction", "check_var x integer >= 1.5",
     "check_var x integer: the bound of '>=' must be an integer, got '1.5'"),
    ("two_lower_bounds", "check_var x number >= 1 > 0",
     "check_var x: two lower bounds ('>= 1' and '> 0')"),
    ("two_upper_bounds", "check_var x number < 1 <= 2",
     "check_var x: two upper bounds ('< 1' and '<= 2')"),
    ("empty_range", "check_var x number > 1 < 1", "check_var x: the range (1, 1) is empty"),
    ("empty_range_reversed", "check_var x number >= 2 <= 1",
     "check_var x: the range [2, 1] is empty"),
    ("empty_integer_range", "check_var x integer > 1 < 2",
     "check_var x: the range (1, 2) is empty"),
    ("hint_not_last", "check_var x number hint 'a hint' > 0",
     "check_var x number: unknown argument 'hint'"),
    ("choice_without_words", "check_var x choice", "check_var x choice: give the accepted words"),
    ("choice_only_hint", "check_var x choice hint 'a hint'",
     "check_var x choice: give the accepted words"),
    ("directory_two_files", "check_var x directory a b",
     "check_var x directory: takes one FILE, got 2 words after 'directory'"),
    ("directory_absolute_file", "check_var x directory /etc/passwd",
     "check_var x directory: FILE '/etc/passwd' must be relative to the folder"),
]


@pytest.mark.parametrize("command, expected", [c[1:] for c in CHECK_VAR_SYNTAX],
                         ids=[c[0] for c in CHECK_VAR_SYNTAX])
def test_check_var_syntax(lammps, command, expected):
    # x holds a valid value for every kind: only the arguments are wrong
    run = lammps(check_var_deck("variable x index 1", command, "print REACHED"),
                 timeout=TIMEOUT, check=False)
    assert_lammps_error(run, "ERROR: " + expected)
    assert "Traceback" not in run.stdout


@pytest.mark.parametrize("written, folder", [
    ("{tmp}/inputs", "{tmp}/inputs/"),
    ("{tmp}/inputs/", "{tmp}/inputs/"),
    ("{tmp}/inputs///", "{tmp}/inputs/"),
    ("inputs", "inputs/"),
])
def test_check_var_directory(lammps, tmp_path, written, folder):
    """NAME is redefined with exactly one trailing slash; FILE is found in it."""
    (tmp_path / "inputs" / "lib").mkdir(parents=True)
    (tmp_path / "inputs" / "lib" / "params.in").write_text("print 'PARAMS READ'\n")
    written, folder = written.format(tmp=tmp_path), folder.format(tmp=tmp_path)
    if not written.startswith("/"):    # relative to the run folder, tmp_path/run1
        (tmp_path / "run1").mkdir()
        (tmp_path / "run1" / "inputs").symlink_to(tmp_path / "inputs")
    run = lammps(check_var_deck(f"variable d index {written}",
                                "check_var d directory lib/params.in",
                                "print \"d=[${d}]\"", "include ${d}lib/params.in"),
                 timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-2000:]
    assert f"d=[{folder}]" in run.stdout and "PARAMS READ" in run.stdout, run.stdout[-2000:]


def test_check_var_directory_rejects(lammps, tmp_path):
    (tmp_path / "inputs").mkdir()
    run = lammps(check_var_deck(f"variable d index {tmp_path}/inputs",
                                "check_var d directory lib/params.in hint 'pass -var d DIR'"),
                 timeout=TIMEOUT, check=False)
    assert_lammps_error(run, f"ERROR: variable d = {tmp_path}/inputs: "
                             f"{tmp_path}/inputs/lib/params.in not found; pass -var d DIR")
    run = lammps(check_var_deck(f"variable d index {tmp_path}/nowhere", "check_var d directory"),
                 timeout=TIMEOUT, check=False)
    assert_lammps_error(run, f"ERROR: variable d = {tmp_path}/nowhere: no folder "
                             f"{tmp_path}/nowhere/")


# ------------------------------------------- fix shear/dilate and fix gear/sphere
#
# A valid bi-periodic cell (triclinic, periodic, two touching disks integrated
# by fix gear/sphere, fix shear/dilate biperiodic, `run 10`) and a valid cell
# between walls (rows of type 2 and 3 disks at y = 0 and 10, boundary p s p);
# each case changes one thing.

CELL = {
    "dimension": "dimension 2",
    "units": "units lj",
    "atom_style": "atom_style sphere",
    "atom_modify": "atom_modify map array",
    "processors": None,
    "boundary": "boundary p p p",
    "comm_modify": "comm_modify vel yes",
    "region": "region box prism 0 10 0 10 -0.5 0.5 0 0 0",
    "create_box": "create_box 3 box",
    "atoms": "create_atoms 1 single 4.0 5.0 0.0\ncreate_atoms 1 single 4.95 5.0 0.0",
    "walls": None,
    "set": "set group all diameter 1.0 density/disc 1.0",
    "groups": None,
    "pair_style": "pair_style cohesive",
    "pair_coeff": "pair_coeff * * kn 1000 kt 500 e 0.1 mu 0.4 nc 1 cohesion sqrt",
    "move": "fix move all gear/sphere",
    "cell": "fix cell all shear/dilate biperiodic pressure 1 rate 0.1",
    "extra": None,
    "run": "run 10",
}

WALL_ROWS = "\n".join(f"create_atoms {t} single {x + 0.5} {y} 0.0"
                       for t, y in ((2, 0.0), (3, 10.0)) for x in range(10))
WALLS = {
    "boundary": "boundary p s p",
    "region": "region box block 0 10 -1 11 -0.5 0.5",
    "walls": WALL_ROWS,
    "groups": "group bottom type 2\ngroup top type 3\ngroup grains type 1",
    "move": "fix move grains gear/sphere",
    "cell": "fix cell all shear/dilate walls pressure 1 rate 0.1 bottom bottom top top",
}

# no pair style cohesive (its own 2D / atom style checks come first at init)
PAIR_ZERO = {"pair_style": "pair_style zero 2.0", "pair_coeff": "pair_coeff * *"}
DIM3 = {"dimension": "dimension 3", "set": "set group all diameter 1.0 density 1.0"}


def cell_deck(**changes: str | None) -> str:
    """The bi-periodic cell deck with some commands replaced or dropped."""
    unknown = set(changes) - set(CELL)
    assert not unknown, f"unknown deck keys {unknown}"
    commands = dict(CELL, **changes)
    return "\n".join(line for line in commands.values() if line is not None) + "\n"


def walls(**changes: str | None) -> dict:
    return dict(WALLS, **changes)


BI = "fix cell all shear/dilate biperiodic"
WA = "fix cell all shear/dilate walls"

CELL_CASES = [
    # --- geometry checked at init
    ("shear_dilate_3d", dict(DIM3, **PAIR_ZERO, move="fix move all nve/sphere",
                             cell=BI + " pressure 1 rate 0.1 gp 1"),
     "Fix shear/dilate is a 2D shear cell: use 'dimension 2'"),
    ("biperiodic_orthogonal_box", {"region": "region box block 0 10 0 10 -0.5 0.5"},
     "Fix shear/dilate biperiodic needs a triclinic box"),
    ("biperiodic_y_not_periodic", {"boundary": "boundary p s p"},
     "Fix shear/dilate biperiodic needs a box periodic in y (Lees-Edwards)"),
    ("x_not_periodic", {"boundary": "boundary s p p"},
     "Fix shear/dilate needs a box periodic in x"),
    ("walls_periodic_y", walls(boundary="boundary p p p"),
     "Fix shear/dilate walls needs a non-periodic y boundary"),
    # --- wall groups
    ("walls_without_groups", walls(cell=WA + " pressure 1 rate 0.1"),
     "keywords 'bottom GROUP' and 'top GROUP' are required"),
    ("walls_without_top", walls(cell=WA + " pressure 1 rate 0.1 bottom bottom"),
     "keywords 'bottom GROUP' and 'top GROUP' are required"),
    ("walls_missing_group", walls(cell=WA + " pressure 1 rate 0.1 bottom nosuch top top"),
     "Fix shear/dilate walls: bottom group 'nosuch' does not exist"),
    ("walls_empty_group",
     walls(groups=WALLS["groups"] + "\ngroup none empty",
           cell=WA + " pressure 1 rate 0.1 bottom bottom top none"),
     "Fix shear/dilate walls: wall group 'none' has no atoms"),
    ("wall_groups_in_biperiodic", {"cell": BI + " pressure 1 rate 0.1 bottom all top all"},
     "'bottom' and 'top' wall groups are for walls mode"),
    # --- values
    ("gp_zero", {"cell": BI + " pressure 1 rate 0.1 gp 0"}, "gp must be > 0, got 0"),
    ("gp_negative", {"cell": BI + " pressure 1 rate 0.1 gp -2"}, "gp must be > 0, got -2"),
    ("pressure_zero", {"cell": BI + " pressure 0 rate 0.1"}, "pressure must be > 0, got 0"),
    ("pressure_negative", {"cell": BI + " pressure -1 rate 0.1"}, "pressure must be > 0, got -1"),
    ("pressure_missing", {"cell": BI + " rate 0.1"}, "keyword 'pressure' is required"),
    ("rate_negative", {"cell": BI + " pressure 1 rate -0.1"},
     "rate (shear rate) must be >= 0, got -0.1"),
    ("rate_and_velocity", walls(cell=WA + " pressure 1 rate 0.1 velocity 1 bottom bottom top top"),
     "give exactly one of 'rate' (shear rate, V = rate*H) and 'velocity'"),
    ("neither_rate_nor_velocity", {"cell": BI + " pressure 1"},
     "give exactly one of 'rate' (shear rate, V = rate*H) and 'velocity'"),
    ("velocity_in_biperiodic", {"cell": BI + " pressure 1 velocity 1"},
     "'velocity' is for walls mode; biperiodic cells take 'rate'"),
    ("gp_default_needs_cohesive", dict(PAIR_ZERO),
     "give 'gp' (the default sqrt(m kn) needs pair style cohesive)"),
    # --- syntax
    ("no_mode", {"cell": "fix cell all shear/dilate"}, "Illegal fix shear/dilate command; usage"),
    ("unknown_mode", {"cell": "fix cell all shear/dilate plane pressure 1 rate 0.1"},
     "unknown mode 'plane'; accepted: biperiodic, walls"),
    ("unknown_keyword", {"cell": BI + " pressure 1 rate 0.1 damp 2"},
     "Fix shear/dilate: unknown keyword 'damp'"),
    ("keyword_without_value", {"cell": BI + " pressure 1 rate 0.1 gp"},
     "Fix shear/dilate: keyword 'gp' needs a value"),
    ("flip_not_boolean", {"cell": BI + " pressure 1 rate 0.1 flip maybe"},
     "Expected boolean parameter instead of 'maybe'"),
    # --- other fixes
    ("with_fix_deform_x", {"extra": "fix def all deform 1 x scale 1.01"},
     "Fix shear/dilate controls the cell: fix def (deform) changes the box too"),
    ("with_fix_deform_xy", {"extra": "fix def all deform 1 xy erate 0.1 remap v"},
     "Must not have multiple fixes change box parameter xy"),
    ("walls_integrated_by_gear", walls(move="fix move all gear/sphere"),
     "Fix move (gear/sphere) integrates wall grains of fix shear/dilate"),
    ("walls_integrated_by_nve", walls(extra="fix more top nve/sphere disc"),
     "Fix more (nve/sphere) integrates wall grains of fix shear/dilate"),
    # --- wrong uses that used to pass silently: the same group for both walls
    # gave H = 0/0 (NaN positions), two walls fixes moved the top wall twice
    # per step (V doubled)
    ("walls_same_group", walls(cell=WA + " pressure 1 rate 0.1 bottom bottom top bottom"),
     "Fix shear/dilate walls: groups 'bottom' (bottom) and 'bottom' (top) share atoms"),
    ("walls_overlapping_groups",
     walls(groups=WALLS["groups"] + "\ngroup rows type 2 3",
           cell=WA + " pressure 1 rate 0.1 bottom bottom top rows"),
     "Fix shear/dilate walls: groups 'bottom' (bottom) and 'rows' (top) share atoms"),
    ("two_walls_fixes",
     walls(extra="fix cell2 all shear/dilate walls pressure 1 rate 0.1 bottom bottom top top"),
     "Fix shear/dilate: only one may be defined"),
    # --- fix gear/sphere
    ("gear_3d", dict(DIM3, **PAIR_ZERO, cell=None),
     "Fix gear/sphere integrates 2D disks: use 'dimension 2'"),
    ("gear_atomic", dict(PAIR_ZERO, atom_style="atom_style atomic", set="mass * 1.0", cell=None),
     "Fix gear/sphere requires 'atom_style sphere'"),
    ("gear_unknown_keyword", {"move": "fix move all gear/sphere order 5"},
     "Fix gear/sphere: unknown keyword 'order' (accepted: corrector, neighcheck)"),
    ("gear_neighcheck_no_value", {"move": "fix move all gear/sphere neighcheck"},
     "keyword 'neighcheck' needs a value (0 < s <= 0.9)"),
    ("gear_neighcheck_zero", {"move": "fix move all gear/sphere neighcheck 0"},
     "neighcheck safety must be in (0, 0.9], got 0"),
    ("gear_neighcheck_one", {"move": "fix move all gear/sphere neighcheck 1"},
     "neighcheck safety must be in (0, 0.9], got 1"),
    ("gear_corrector_three_values", {"move": "fix move all gear/sphere corrector 0.2 0.8 1"},
     "keyword 'corrector' needs 4 values c0 c1 c2 c3"),
    ("gear_corrector_zero", {"move": "fix move all gear/sphere corrector 0 0.8 1 0.3"},
     "corrector coefficient c0 must be in (0, 1], got 0"),
    ("gear_corrector_above_one", {"move": "fix move all gear/sphere corrector 0.2 1.5 1 0.3"},
     "corrector coefficient c1 must be in (0, 1], got 1.5"),
    ("gear_corrector_not_a_number", {"move": "fix move all gear/sphere corrector a 0.8 1 0.3"},
     "Expected floating point parameter instead of 'a'"),
]


def test_cell_deck_runs(lammps):
    """The unmodified bi-periodic cell deck is valid."""
    run = lammps(cell_deck(), timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-3000:]
    assert "ERROR" not in run.stdout


def test_walls_cell_deck_runs(lammps):
    """The unmodified cell deck between walls is valid."""
    run = lammps(cell_deck(**WALLS), timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-3000:]
    assert "ERROR" not in run.stdout


@pytest.mark.parametrize("changes, expected", [c[1:] for c in CELL_CASES],
                         ids=[c[0] for c in CELL_CASES])
def test_bad_cell_input(lammps, changes, expected):
    run = lammps(cell_deck(**changes), timeout=TIMEOUT, check=False)
    assert_lammps_error(run, expected)


def _mpi_ranks_work(n: int) -> str:
    """'' if ``mpiexec -n n`` runs here, else the reason why not."""
    try:
        launcher = mpiexec_command()
    except BaseException as exc:    # pytest.fail when no launcher exists
        return f"no MPI launcher: {exc}"
    try:
        proc = subprocess.run(launcher + ["-n", str(n), sys.executable, "-c", "pass"],
                              capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"mpiexec -n {n} failed: {exc}"
    return "" if proc.returncode == 0 else f"mpiexec -n {n} failed: {proc.stderr[-300:]}"


@pytest.mark.mpi
@pytest.mark.parametrize("flip", ["yes", "no"])
def test_flips_on_three_ranks_in_x(lammps, flip):
    """A flip moves atoms by up to a cell length in x: fix shear/dilate
    migrates them through intermediate tilts, so 3 ranks along x work with
    and without flips (the trajectories: tests/test_processor_grids.py)."""
    reason = _mpi_ranks_work(3)
    if reason:
        pytest.skip(reason)
    run = lammps(cell_deck(processors="processors 3 1 1",
                           cell=BI + f" pressure 1 rate 0.1 flip {flip}"),
                 nprocs=3, timeout=TIMEOUT, check=False)
    assert run.returncode == 0, run.stdout[-3000:]
    assert "3 by 1 by 1 MPI processor grid" in run.stdout


@pytest.mark.parametrize("newton, expected", [
    ("on", "Pair style cohesive with 'newton on' needs 'comm_style brick'"),
    ("off", "Fix shear/dilate biperiodic with flips needs 'comm_style brick'"),
])
def test_tiled_decomposition_refused(lammps, newton, expected):
    """The history of pairs across sub-domains goes back to the ghosts' owners
    by a reverse communication CommTiled lacks (newton on), and the staged
    migration of a flip walks along a brick processor grid: comm_style tiled
    gets a clear error at init instead of one in the middle of a run."""
    run = lammps(cell_deck(processors=f"comm_style tiled\nnewton {newton}",
                           cell=BI + " pressure 1 rate 0.1"),
                 timeout=TIMEOUT, check=False)
    assert_lammps_error(run, expected)
