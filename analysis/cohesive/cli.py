# SPDX-License-Identifier: GPL-2.0-or-later
"""Command line interface: ``cohesive SUBCOMMAND ...``."""

from __future__ import annotations

import argparse
import json

from . import __version__
from .clitools import (INSTALL_HINT, add_run_dirs, add_subcommand, optional_dependency,
                       per_run, run_command)
from .summary import format_summary, read_summary


def _cmd_summary(args: argparse.Namespace) -> int:
    data = read_summary(args.run_dir)
    if len(args.run_dirs) > 1 and not args.json:
        print(f"== {args.run_dir}")
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    print(format_summary(data))
    if data.get("geometry") == "biperiodic":
        # localisation (section 5.1: shear bands from eta ~ 100) from the dump
        try:
            from .rheology import LOCALISED_D, SHEAR_FRACTION_MIN, localisation
            loc = localisation(args.run_dir)
        except ImportError as err:
            if not optional_dependency(err):
                raise
            print(f"shear profile: not measured ({optional_dependency(err)} is not installed: "
                  f"{INSTALL_HINT})")
        except (ValueError, OSError) as err:
            print(f"shear profile: not measured ({err})")
        else:
            verdict = "LOCALISED: a shear band" if loc["localised"] else "homogeneous"
            print(f"shear profile: D = {loc['localisation_D']:.3f} +/- "
                  f"{loc['localisation_D_err']:.3f} over {loc['localisation_layers']} layers "
                  f"(noise of the layer means {loc['localisation_D_noise']:.3f}, excess "
                  f"{loc['localisation_D_excess']:.3f}; shear fraction "
                  f"{loc['localisation_shear_fraction']:.2f}): {verdict} (localised above an "
                  f"excess of {LOCALISED_D} or below a shear fraction of {SHEAR_FRACTION_MIN})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cohesive", description="Analysis of lammps-cohesive runs")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = add_subcommand(sub, "summary", help="print the summary of run directories")
    add_run_dirs(p)
    p.add_argument("--json", action="store_true", help="print the raw JSON")
    p.set_defaults(func=per_run(_cmd_summary))

    # the analysis families: each module adds its own subcommands
    from . import (analyze, chute, microstructure, network, pictures, reproduce, rheology,
                   sweep)
    for module in (analyze, rheology, microstructure, network, pictures, chute, sweep,
                   reproduce):
        module.register_cli(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return run_command(f"cohesive {args.command}", args.func, args)


if __name__ == "__main__":
    raise SystemExit(main())
