# SPDX-License-Identifier: GPL-2.0-or-later
"""The ``cohesive`` command line as a whole (issue 15, item 5): every
subcommand has ``--quiet`` and ``--jobs`` and a line in ``cohesive --help``;
a missing or incomplete run directory, a bad flag value or a missing optional
dependency gives one line ``cohesive NAME: error: ...`` on stderr and exit
status 2, never a traceback; the JSON the package writes is strict JSON."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import INPUTS, REPO, run_lammps

sys.path.insert(0, str(REPO / "analysis"))
from cohesive import io as cio  # noqa: E402
from cohesive.cli import build_parser  # noqa: E402

#: subcommands over run directories, and the files each needs beyond summary.json
RUN_DIR_COMMANDS = ("summary", "analyze", "rheology", "fit", "microstructure", "network",
                    "picture", "movie", "chute")
#: subcommands over campaign files or tables
CAMPAIGN_COMMANDS = ("sweep", "figures")


def cohesive(*args, block: tuple[str, ...] = (), cwd: Path | None = None):
    """``cohesive ARGS`` in a fresh interpreter, with the modules ``block``
    made unimportable (as if the optional extras were not installed)."""
    code = ("import sys\n"
            f"sys.path.insert(0, {str(REPO / 'analysis')!r})\n"
            + "".join(f"sys.modules[{m!r}] = None\n" for m in block)
            + "from cohesive.cli import main\n"
            f"sys.exit(main({[str(a) for a in args]!r}))\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def assert_one_line_error(proc, command: str, *needles: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = [ln for ln in lines if ln.startswith(f"cohesive {command}: error: ")]
    assert len(errors) == 1, proc.stderr
    for needle in needles:
        assert needle in errors[0], (needle, errors[0])


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A short bi-periodic run with both dumps (n = 200, strain 2)."""
    work = tmp_path_factory.mktemp("cli_run")
    out = work / "out"
    run_lammps(f"include {INPUTS / 'shear.in'}\n", work,
               variables={"n": 200, "h0": 1e-3, "eta": 0, "I": 0.1, "strain": 2,
                          "frames": 10, "out": out, "deckdir": f"{INPUTS}/"}, timeout=300)
    return out


def test_help_lists_every_subcommand_with_a_line():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    names = set(sub.choices)
    assert names >= set(RUN_DIR_COMMANDS + CAMPAIGN_COMMANDS + ("sweep-compare",))
    text = parser.format_help()
    helps = {a.dest: a.help for a in sub._choices_actions}
    for name in names:
        assert helps.get(name), f"{name} has no help line"
        assert name in text


def test_every_subcommand_takes_quiet_and_jobs():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, p in sub.choices.items():
        flags = {s for a in p._actions for s in a.option_strings}
        assert {"--quiet", "--jobs"} <= flags, name
        jobs = next(a for a in p._actions if "--jobs" in a.option_strings)
        with pytest.raises(Exception):
            jobs.type("0")                  # below 1: refused by the type


@pytest.mark.parametrize("command", RUN_DIR_COMMANDS)
def test_missing_run_directory(command, tmp_path):
    missing = tmp_path / "no_such_run"
    assert_one_line_error(cohesive(command, missing, "--quiet"), command, str(missing))


@pytest.mark.parametrize("command", RUN_DIR_COMMANDS)
def test_run_directory_without_summary(command, tmp_path):
    """An empty atom dump and no summary: the analyses ask for the summary;
    picture and movie, which can draw a dump alone, name the dump."""
    (tmp_path / "dump.atoms.lammpstrj").write_text("")
    proc = cohesive(command, tmp_path, "--quiet")
    if command == "movie":
        assert_one_line_error(proc, command)
        assert "ffmpeg" in proc.stderr or "dump" in proc.stderr
    else:
        assert_one_line_error(proc, command, "dump" if command == "picture" else "summary")


@pytest.mark.parametrize("command", [c for c in RUN_DIR_COMMANDS if c not in ("summary", "fit")])
def test_run_directory_without_dumps(command, small_run, tmp_path):
    """summary.json alone: the analyses name the missing dump (movie: ffmpeg or
    the dump, whichever is missing first)."""
    (tmp_path / "summary.json").write_text((small_run / "summary.json").read_text())
    proc = cohesive(command, tmp_path, "--quiet")
    if command == "movie":
        assert_one_line_error(proc, command)
        assert "ffmpeg" in proc.stderr or "dump" in proc.stderr
    elif command == "chute":
        assert_one_line_error(proc, command, "not a chute run")
    else:
        assert_one_line_error(proc, command, "dump")


@pytest.mark.parametrize("command", CAMPAIGN_COMMANDS)
def test_missing_campaign_file(command, tmp_path):
    assert_one_line_error(cohesive(command, tmp_path / "none.toml"), command, "none.toml")


def test_sweep_compare_without_tables(tmp_path):
    assert_one_line_error(cohesive("sweep-compare", tmp_path, tmp_path), "sweep-compare",
                          "table")


@pytest.mark.parametrize("argv, command, needle", [
    (("rheology", "{run}", "--dy", "-1"), "rheology", "--dy -1"),
    (("network", "{run}", "--nbins", "1"), "network", "--nbins 1"),
    (("microstructure", "{run}", "--rmax", "0"), "microstructure", "--rmax 0"),
    (("picture", "{run}", "{run}", "--out", "x.png"), "picture", "--out"),
    (("fit", "{run}"), "fit", "2 or more I values"),
    (("chute", "{run}", "--dy", "0"), "chute", "--dy 0"),
])
def test_bad_flag_values(argv, command, needle, small_run, tmp_path):
    args = [a.format(run=small_run) for a in argv]
    proc = cohesive(*args, "--quiet", cwd=tmp_path)
    assert_one_line_error(proc, command, needle)
    assert not list(tmp_path.iterdir()), "a refused command wrote files"


def test_argparse_errors_exit_2():
    for argv in (("summary", "x", "--jobs", "0"), ("analyze", "x", "--frames", "-3"),
                 ("nosuchcommand",)):
        proc = cohesive(*argv)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr


def test_missing_optional_dependency(small_run):
    """Without MDAnalysis: the analyses stop with the install line; the
    summary still prints and says what it could not measure."""
    proc = cohesive("analyze", small_run, "--quiet", "--no-figures", block=("MDAnalysis",))
    assert_one_line_error(proc, "analyze", "MDAnalysis", "lammps-cohesive[analysis]")
    proc = cohesive("summary", small_run, block=("MDAnalysis",))
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "mu*" in proc.stdout and "lammps-cohesive[analysis]" in proc.stdout
    proc = cohesive("rheology", small_run, "--no-figures", block=("tqdm", "MDAnalysis"))
    assert_one_line_error(proc, "rheology", "lammps-cohesive[analysis]")


def test_several_run_directories_and_jobs(small_run, tmp_path):
    """summary over two runs, two at a time; one bad run among good ones makes
    the status 2 but the good ones are still done."""
    proc = cohesive("summary", small_run, small_run, "--jobs", "2")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("mu*") == 2
    proc = cohesive("summary", small_run, tmp_path / "missing", "--jobs", "2")
    assert_one_line_error(proc, "summary", "missing")
    assert proc.stdout.count("mu*") == 1


def test_json_writer_is_strict(tmp_path):
    data = {"a": float("nan"), "b": [1.0, float("inf"), np.float64(2.5)],
            "c": np.array([1, 2]), "d": {"e": -math.inf, 3: np.int64(7)}, "p": Path("x")}
    path = cio.write_json(tmp_path / "x.json", data)
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    back = json.loads(text)
    assert back == {"a": None, "b": [1.0, None, 2.5], "c": [1, 2],
                    "d": {"e": None, "3": 7}, "p": "x"}
