# SPDX-License-Identifier: GPL-2.0-or-later
"""Shear bands beyond the paper (issue 16, item 3): the finished points of the
``bands`` and ``bands_slow`` sweeps of ``inputs/campaigns/full.toml``
(I = 0.1, eta = 70, 100, 120 and I = 0.01, eta = 50, 70; n = 800 and 3200;
a production of strain 20 with 200 frames).

Per run, from its analysis.json and rheology.json (``rheology.band_frame``
per frame): mu*, nu, the localisation measures (excess D, shear fraction),
the band's mean participation width over H, its concentration, the
fraction of frames in which the band is narrower than half the cell
(width/H < 0.5, a band rather than noise about a linear profile), and how
far its centre wanders (circular standard deviation of the position, in d).
The figure shows width/H and the position over strain.

    .venv/bin/python -m bench.bands [--results results/full] [--out results/full/bands]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from bench.common import fmt, fmt_pm, md_table, pyplot, savefig, write_json

ROOT = Path(__file__).resolve().parent.parent
SWEEPS = ("bands", "bands_slow")
#: a frame's band counts as one (not the noise of a homogeneous profile,
#: whose participation width is 0.8-0.95 H) below this width/H
BAND_WIDTH_MAX = 0.5


def circular_spread(position: np.ndarray, H: np.ndarray) -> float:
    """Circular standard deviation of the band centre, in d (the cell is periodic in y)."""
    phase = 2 * np.pi * position / H
    R = float(np.abs(np.mean(np.exp(1j * phase))))
    return float(np.mean(H) / (2 * np.pi) * math.sqrt(-2 * math.log(max(R, 1e-12))))


def run(run_dir: Path) -> dict:
    summary = json.loads((run_dir / "summary.json").read_text())
    ana = json.loads((run_dir / "analysis.json").read_text())
    series = json.loads((run_dir / "rheology.json").read_text())["band_series"]
    width = np.asarray(series["width"], float)
    H = np.asarray(series["H"], float)
    pos = np.asarray(series["position"], float)
    frac = width / H
    banded = frac < BAND_WIDTH_MAX
    return {"sweep": run_dir.parent.name, "key": run_dir.name, "n": summary["n"],
            "I": summary["I"], "eta": summary["eta"],
            "mu_star": summary["mu_star"], "mu_star_err": summary["mu_star_err"],
            "nu": summary["nu"], "nu_err": summary["nu_err"],
            "H": float(np.mean(H)),
            "excess_D": ana.get("localisation_D_excess"),
            "shear_fraction": ana.get("localisation_shear_fraction"),
            "width_over_H": ana.get("band_width_over_H"),
            "concentration": ana.get("band_concentration"),
            "banded_frames": float(np.mean(banded)),
            "position_spread": circular_spread(pos, H),
            "localised": ana.get("localised"),
            "series": {"strain": series["strain"], "width_over_H": frac.tolist(),
                       "position": pos.tolist()}}


def plot(rows: list[dict], path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for r in rows:
        s = r["series"]
        label = f"I = {r['I']:g}, $\\eta$ = {r['eta']:g}, n = {r['n']}"
        line, = ax[0].plot(s["strain"], s["width_over_H"], lw=0.8, label=label)
        ax[1].plot(s["strain"], np.asarray(s["position"]) / r["H"], ".", ms=2,
                   color=line.get_color())
    ax[0].axhline(BAND_WIDTH_MAX, color="0.5", ls=":", lw=0.8)
    ax[0].set_ylabel("band width / H")
    ax[1].set_ylabel("band centre / H")
    ax[1].set_xlabel("production strain")
    ax[0].legend(fontsize=7, ncol=2)
    savefig(fig, path)


def markdown(rows: list[dict]) -> str:
    header = ["I", "eta", "n", "mu*", "nu", "excess D", "shear fraction", "width/H",
              "concentration", "frames banded", "centre spread (d)"]
    body = [[f"{r['I']:g}", f"{r['eta']:g}", r["n"], fmt_pm(r["mu_star"], r["mu_star_err"], ".3f"),
             fmt_pm(r["nu"], r["nu_err"], ".4f"), fmt(r["excess_D"], ".3f"),
             fmt(r["shear_fraction"], ".2f"), fmt(r["width_over_H"], ".2f"),
             fmt(r["concentration"], ".2f"), f"{100 * r['banded_frames']:.0f} %",
             fmt(r["position_spread"], ".1f")]
            for r in sorted(rows, key=lambda r: (r["I"], r["eta"], r["n"]))]
    return md_table(header, body)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", default=str(ROOT / "results" / "full"))
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    dirs = sorted(d for s in SWEEPS for d in (Path(args.results) / s).glob("*")
                  if (d / "analysis.json").is_file() and (d / "rheology.json").is_file())
    if not dirs:
        print(f"no finished band runs under {args.results}", file=sys.stderr)
        return 2
    rows = [run(d) for d in dirs]
    out = Path(args.out) if args.out else Path(args.results) / "bands"
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "bands.json", [{k: v for k, v in r.items() if k != "series"} for r in rows])
    plot(rows, out / "bands.png")
    print(markdown(rows))
    print(f"wrote {out / 'bands.json'} and {out / 'bands.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
