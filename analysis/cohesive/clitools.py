# SPDX-License-Identifier: GPL-2.0-or-later
"""What every ``cohesive`` subcommand shares: the common flags (``--quiet``,
``--jobs``), the checks of a run directory, and one-line errors.

A subcommand raises :class:`CliError` (or ``ValueError`` / ``OSError``, which
the readers raise for unreadable files); :func:`run_command` prints
``cohesive NAME: error: MESSAGE`` on one line and returns exit status 2.  A
missing optional dependency (the ``[analysis]`` extras) gives the same
one-line error with the install command.  ``COHESIVE_DEBUG=1`` in the
environment re-raises instead, with the traceback.

Kept free of the optional dependencies: ``cohesive --help`` and ``cohesive
summary`` work with numpy alone.
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Callable

#: modules of the ``[analysis]`` extras (pyproject.toml) and freud
OPTIONAL_MODULES = ("MDAnalysis", "scipy", "matplotlib", "tqdm", "freud")
INSTALL_HINT = "install lammps-cohesive[analysis] (pip install 'lammps-cohesive[analysis]')"


class CliError(Exception):
    """A user error of a subcommand: one line, exit status 2."""


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is below 1 (accepted: 1 or more)")
    return value


def add_subcommand(subparsers, name: str, help: str, jobs_help: str | None = None,
                   jobs_default: int = 1, **kwargs) -> argparse.ArgumentParser:
    """A subcommand's parser with the flags every subcommand has:
    ``--quiet`` (no progress bars) and ``--jobs N``."""
    kwargs.setdefault("description", help)
    p = subparsers.add_parser(name, help=help, **kwargs)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--jobs", type=positive_int, default=jobs_default, metavar="N",
                   help=jobs_help or f"run directories processed at a time (default "
                                     f"{jobs_default})")
    return p


def require_run_dir(path: str | Path, files: tuple[str, ...] = ("summary.json",)) -> Path:
    """``path`` as a run directory of the decks holding ``files``; raises
    :class:`CliError` naming what is missing."""
    path = Path(path)
    if not path.exists():
        raise CliError(f"{path}: no such run directory")
    if not path.is_dir():
        raise CliError(f"{path}: not a directory (give the folder passed to the deck as -var out)")
    missing = [f for f in files if not (path / f).is_file()]
    if missing:
        what = "did the run finish?" if "summary.json" in missing else "incomplete run directory"
        raise CliError(f"{path}: no {', '.join(missing)} ({what})")
    return path


def one_output(args: argparse.Namespace, flag: str) -> None:
    """Refuse an output path ``--FLAG`` shared by several run directories
    (each would overwrite the last)."""
    if getattr(args, flag, None) is not None and len(getattr(args, "run_dirs", ())) > 1:
        raise CliError(f"--{flag}: one path for {len(args.run_dirs)} run directories would "
                       "keep only the last; leave it out (each run writes into its own folder)")


def optional_dependency(err: ImportError) -> str | None:
    """The optional module whose absence raised ``err``, else None."""
    name = (err.name or "").split(".")[0]
    return name if name in OPTIONAL_MODULES else None


def error_text(err: BaseException) -> str:
    """One line for the user."""
    if isinstance(err, ImportError) and optional_dependency(err):
        return f"{optional_dependency(err)} is not installed: {INSTALL_HINT}"
    if isinstance(err, OSError) and err.filename and err.strerror:
        text = f"{err.filename}: {err.strerror}"
    else:
        text = str(err) or type(err).__name__
    return " ".join(text.split())


def _user_error(err: BaseException) -> bool:
    if isinstance(err, ImportError):
        return optional_dependency(err) is not None
    return isinstance(err, (CliError, ValueError, OSError))


def run_command(prog: str, func: Callable[[argparse.Namespace], int],
                args: argparse.Namespace) -> int:
    """``func(args)``; a user error becomes one line on stderr and status 2."""
    try:
        return func(args)
    except (CliError, ValueError, OSError, ImportError) as err:
        if not _user_error(err) or os.environ.get("COHESIVE_DEBUG"):
            raise
        print(f"{prog}: error: {error_text(err)}", file=sys.stderr)
        return 2


def _one_run(job: tuple) -> tuple[int, str]:
    """Worker of :func:`per_run`: (status, error line)."""
    prog, func, needs, args = job
    try:
        require_run_dir(args.run_dir, needs)
        return func(args), ""
    except (CliError, ValueError, OSError, ImportError) as err:
        if not _user_error(err):
            raise
        return 2, f"{prog}: error: {error_text(err)}"


def per_run(func: Callable[[argparse.Namespace], int],
            needs: tuple[str, ...] = ("summary.json",)) -> Callable[[argparse.Namespace], int]:
    """Lift a command of one run (``args.run_dir``, checked by
    :func:`require_run_dir` for the files ``needs`` first) to
    ``args.run_dirs``, ``args.jobs`` at a time (processes; their progress
    bars are off).  Every run is tried; the status is the worst of the
    runs'."""
    def command(args: argparse.Namespace) -> int:
        prog = f"cohesive {args.command}"
        runs = list(args.run_dirs)
        try:
            one_output(args, "out")
        except CliError as err:
            print(f"{prog}: error: {error_text(err)}", file=sys.stderr)
            return 2
        jobs = []
        for run in runs:
            one = argparse.Namespace(**{k: v for k, v in vars(args).items() if k != "func"})
            one.run_dir = run
            one.quiet = args.quiet or (args.jobs > 1 and len(runs) > 1)
            jobs.append((prog, func, needs, one))
        if args.jobs == 1 or len(runs) == 1:
            results = []
            for job in jobs:
                results.append(_one_run(job))
                if results[-1][1]:
                    print(results[-1][1], file=sys.stderr)
            return max(r[0] for r in results)
        with ProcessPoolExecutor(max_workers=min(args.jobs, len(runs))) as pool:
            results = list(pool.map(_one_run, jobs))
        for _, line in results:
            if line:
                print(line, file=sys.stderr)
        return max(r[0] for r in results)
    command.__doc__ = func.__doc__
    return command


def add_run_dirs(p: argparse.ArgumentParser, help: str = "run directories (the folders "
                 "given to the deck as -var out)") -> None:
    """Positional ``RUN_DIR ...`` of a :func:`per_run` command."""
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help=help)
