# SPDX-License-Identifier: GPL-2.0-or-later
"""``cohesive analyze RUN_DIR``: every analysis the run's dumps allow, in one
pass per family, and ``RUN_DIR/analysis.json``.

Shear runs (bi-periodic or walls): rheology (section 5), microstructure
(section 7), contact network (section 8) and a Fig. 5 picture.  Chute runs:
the depth profiles and local law of section 6.  The families write their own
JSON files and figures too (rheology.json, microstructure.json,
network.json, chute_profiles.json)."""

from __future__ import annotations

import time
from pathlib import Path

from . import io

#: keys of analysis.json taken from each family (with their *_err)
KEYS = {
    "rheology": ("mu_star", "nu", "Z", "localisation_D", "localisation_D_noise",
                 "localisation_D_excess", "localisation_shear_fraction", "shear_rate_max",
                 "localised", "band_width", "band_width_over_H", "band_concentration"),
    "microstructure": ("delta_nu", "ell_nu", "ell_p", "eps_p", "ell_v"),
    "network": ("mu_star_normal", "mu_star_tangential", "mu_star_fabric", "mu_star_eq81",
                "mu_star_eq81_force", "mu_star_eq81_branch",
                "sliding_fraction", "std_N_over_Nc", "h_star", "h_star_eq44"),
}


def analyze_run(run_dir: str | Path, figures: bool = True, progress: bool = True,
                frames: int | None = None) -> dict:
    """Run the analyses of a run directory; returns (and writes) analysis.json.

    Raises ValueError naming the file and the problem for unreadable runs."""
    run_dir = Path(run_dir)
    summary_path = run_dir / "summary.json"
    if not summary_path.is_file():
        raise ValueError(f"{summary_path}: not found (is {run_dir} a run directory of the decks?)")
    summary = io.read_run(run_dir)
    result: dict = {"run_dir": str(run_dir), "geometry": summary.get("geometry"),
                    "parameters": {k: summary.get(k) for k in
                                   ("eta", "I", "n", "h0", "e", "mu", "theta", "Bog")
                                   if k in summary},
                    "seconds": {}}
    if summary.get("geometry") == "chute":
        from . import chute
        t0 = time.perf_counter()
        res = chute.analyze_run(run_dir, progress=progress)
        if figures:
            chute.plot_profiles(res, run_dir / "fig8_chute_profiles.png")
        data = res.summary()
        result.update({k: data[k] for k in ("plug_thickness", "surface", "nu_bulk",
                                            "tau_over_syy", "tau_over_P", "tan_theta")})
        # what the figures need (Figs. 8-10), so that cohesive figures draws
        # them from the committed analysis.json, without the dumps
        result["local_law"] = {k: v.tolist() for k, v in chute.local_law(res).items()}
        result["profiles"] = chute.figure_profiles(res)
        if (run_dir / "blocks.dat").is_file():
            # what is left of the transient in the production (its blocks'
            # trend): a continued point can pass the steady test while it
            # still relaxes slowly
            result["production_drift"] = chute.production_drift(
                io.read_blocks(run_dir / "blocks.dat"))
        if summary.get("ramp") and any((run_dir / f).is_file()
                                       for f in ("blocks.dat", "log.lammps")):
            # the slope ramp block by block (theta_stop, theta_acc: section 6.2)
            result["ramp"] = chute.ramp_series(run_dir, summary["theta"], summary["ramp"],
                                               summary["block_time"])
        result["seconds"]["chute"] = time.perf_counter() - t0
    else:
        from . import microstructure, network, pictures, rheology
        from .onepass import OnePass, RunReader
        from .runcheck import SUMMARY_KEYS
        # the dumps read once for every family, and checked as they are read
        # (issue 15)
        t0 = time.perf_counter()
        reader = RunReader(run_dir, summary_keys=SUMMARY_KEYS)
        families = {"rheology": rheology.Rheology(reader),
                    "microstructure": microstructure.Microstructure(reader, frames=frames),
                    "network": network.Network(reader)}
        OnePass(reader, families.values(), verbose=progress).run()
        last_frame, last_contacts = reader.last()
        reader.close()
        result["seconds"]["pass"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        rheo = rheology.analyze(run_dir, figures=figures, family=families["rheology"])
        micro = microstructure.finish_analysis(families["microstructure"].results.microstructure,
                                               run_dir, t0, figures, write=True)
        net = families["network"].results.network
        if figures:
            network.make_figures(net, run_dir)
        io.write_json(run_dir / "network.json", net)
        result["seconds"]["outputs"] = time.perf_counter() - t0
        for family, data in (("rheology", rheo), ("microstructure", micro), ("network", net)):
            for key in KEYS[family]:
                if key in data:
                    result[key] = data[key]
                    if key + "_err" in data:
                        result[key + "_err"] = data[key + "_err"]
        if figures:
            t0 = time.perf_counter()
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            fig = pictures.draw_frame(last_frame, last_contacts, "contacts",
                                      run_dir / "fig5_snapshot.png",
                                      gdot=pictures._shear_rate(run_dir))
            plt.close(fig)
            result["seconds"]["picture"] = time.perf_counter() - t0
        result["deck"] = {k: summary.get(k) for k in ("mu_star", "mu_star_err", "nu", "nu_err",
                                                      "Z", "Z_err")}
    result["seconds"]["total"] = sum(result["seconds"].values())
    io.write_json(run_dir / "analysis.json", result)
    return result


def register_cli(subparsers) -> None:
    from .clitools import add_run_dirs, add_subcommand, per_run, positive_int
    p = add_subcommand(subparsers, "analyze",
                       help="every analysis of run directories -> RUN_DIR/analysis.json")
    add_run_dirs(p)
    p.add_argument("--frames", type=positive_int, default=None, metavar="N",
                   help="at most N atom frames for the spatial microstructure indicators")
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(func=per_run(_cmd_analyze))


def _cmd_analyze(args) -> int:
    r = analyze_run(args.run_dir, figures=not args.no_figures, progress=not args.quiet,
                    frames=args.frames)
    shown = {k: v for k, v in r.items() if isinstance(v, (int, float)) and v is not None}
    width = max(len(k) for k in shown) if shown else 0
    for k, v in shown.items():
        print(f"{k:>{width}} = {v:.5g}")
    print(f"analysis.json written in {args.run_dir} ({r['seconds']['total']:.1f} s)")
    return 0
