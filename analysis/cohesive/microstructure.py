# SPDX-License-Identifier: GPL-2.0-or-later
"""Microstructure of the sheared flows: Rognon et al., section 7.

Per run (bi-periodic Lees-Edwards cell, or any :class:`~cohesive.io.Box`):

* local solid fraction nu_i = pi r_i^2 / A_i from the radical (power,
  Laguerre) tessellation, its distribution and standard deviation Delta nu
  (section 7.2, figure 12 a-b): :func:`local_solid_fraction`,
  :func:`solid_fraction_distribution`;
* auto-correlation F(R) of the fluctuations delta nu, eq. (7.1), and the
  length ell_nu where F = 0.4 (figure 12 c-d):
  :func:`solid_fraction_autocorrelation`;
* pore areas from a pixel map (pixel d/20) of the void space, connected
  components periodic across the sheared boundaries; G(S) = fraction of the
  void area belonging to pores larger than S, G ~ exp(-S/S_p), ell_p =
  sqrt(S_p) (section 7.3, figure 12 e-f): :func:`pore_areas`,
  :func:`pore_size_distribution`;
* persistence of contacts P(eps): proportion of the contacts present at t
  still unbroken at t + T, eps = gdot T, P ~ exp(-eps/eps_p) (section 7.4,
  figure 12 g-h), from the ages of the present contacts at any frame
  cadence: :func:`age_persistence`; from following contacts over frame
  lags and from their lifetimes (cross-checks): :func:`contact_persistence`,
  :func:`contact_lifetimes`;
* velocity correlation C(R) of eq. (7.2) with a Gaussian weight of width
  w = 0.4 d, C ~ exp(-R/ell_v) (section 7.5, figure 13):
  :func:`velocity_correlation`;
* the coordination number Z (section 7.1, figure 11):
  :func:`coordination_number`.

The estimators live in one module per family (:mod:`.tessellation`,
:mod:`.solid_fraction`, :mod:`.pores`, :mod:`.persistence`,
:mod:`.velocity`; the block errors in :mod:`.stats`); this module re-exports
them.  :func:`analyze` computes all of them for a run directory and writes
``microstructure.json`` and the figures; :func:`register_cli` adds the
``cohesive microstructure RUN_DIR`` subcommand.

Lengths are in mean diameters d (the decks' unit), strains are gdot times
times.  Error bars (``*_err``) are standard errors over blocks of
consecutive frames (default 10 blocks): successive dump frames are
correlated, so a plain standard error over frames would be too small.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from . import io
from .onepass import RunAnalysis, RunReader
from .persistence import (AgePersistence, ContactLifetimes, ContactPersistence,
                          age_persistence, contact_lifetimes, contact_persistence,
                          coordination_number)
from .pores import PORE_PIXEL, PoreStatistics, pore_areas, pore_size_distribution
from .solid_fraction import (ELL_NU_LEVEL, SolidFractionCorrelation, SolidFractionDistribution,
                             ScalarCorrelation, finish_nu_correlation, nu_fluctuation,
                             solid_fraction_autocorrelation, solid_fraction_distribution)
from .stats import NBLOCKS, frame_blocks, mean_error
from .tessellation import (check_rmax, default_rmax, local_solid_fraction, pairs_up_to,
                           radical_cell_areas)
from .velocity import (VELOCITY_WIDTH, VectorCorrelation, VelocityCorrelation, components,
                       finish_velocity, velocity_correlation, velocity_fluctuations)

__all__ = [
    "radical_cell_areas", "local_solid_fraction", "solid_fraction_distribution",
    "solid_fraction_autocorrelation", "pore_areas", "pore_size_distribution",
    "age_persistence", "contact_persistence", "contact_lifetimes", "velocity_fluctuations",
    "velocity_correlation", "coordination_number", "analyze", "register_cli",
    "SolidFractionDistribution", "SolidFractionCorrelation", "PoreStatistics",
    "AgePersistence", "ContactPersistence", "ContactLifetimes", "VelocityCorrelation",
]


# =================================================================== run directories
def analyze(run_dir: str | Path, frames: int | None = None, out: str | Path | None = None,
            rmax: float | None = None, dr: float = 0.1, w: float = VELOCITY_WIDTH,
            pixel: float = PORE_PIXEL, spacing: float = 0.1, dr_nu: float = 0.1,
            nblocks: int = NBLOCKS, component: str = "vector",
            figures: bool = True, progress: bool = True, write: bool = True) -> dict:
    """All the indicators of section 7 for a run directory.

    Reads ``summary.json`` (shear rate gdot = I, the decks' units P = m = 1;
    time step "timestep"), the per-atom dump (``dump_atoms``) and the contact
    dump (``dump_contacts``).  Spatial indicators (nu, F, pores, C) use at
    most ``frames`` atom frames, evenly spaced (default: all); the
    persistence of contacts and Z use every contact frame (P needs the
    consecutive frames).  Runs between walls (summary "geometry" not
    "biperiodic") take the binned mean velocity profile.

    Parameters
    ----------
    rmax : float, optional
        Largest distance of F(R) and C(R) (default min(10, 0.9 x half the
        first frame's box), C stopping 4 w earlier so that its Gaussian
        weight fits): the rule of :func:`solid_fraction_autocorrelation` and
        :func:`velocity_correlation`, so that API and CLI agree.
    out : path, optional
        Folder of ``microstructure.json`` and the figures (default run_dir).

    Returns
    -------
    dict
        delta_nu, ell_nu, ell_p, eps_p, ell_v (lengths in d, strains), each
        with ``*_err`` (standard error over ``nblocks`` blocks of frames), and
        nu_mean (mean of nu_i), nu_global (sum pi r^2 / area), S_p, eps_p_method,
        eps_p_lags (frame lags; NaN if the frames do not resolve it), eps_p_mle,
        void_fraction, Z, Z_err, n_frames, n_grains, gdot, timestep,
        analysis_seconds, parameters, files, and "curves" (the data of the
        figures).  Written to ``out/microstructure.json`` if ``write``.
    """
    t_start = time.perf_counter()
    run_dir = Path(run_dir)
    out = run_dir if out is None else Path(out)
    summary = io.read_run(run_dir)
    for key in ("dump_atoms", "dump_contacts"):
        path = run_dir / summary.get(key, DUMP_NAMES[key])
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such dump")
    family = Microstructure(RunReader(run_dir), frames=frames, rmax=rmax, dr=dr, w=w,
                            pixel=pixel, spacing=spacing, dr_nu=dr_nu, nblocks=nblocks,
                            component=component, verbose=progress).run()
    return finish_analysis(family.results.microstructure, out, t_start, figures, write)


#: default dump names of the decks (summary.json names them)
DUMP_NAMES = {"dump_atoms": "dump.atoms.lammpstrj", "dump_contacts": "dump.contacts"}


class Microstructure(RunAnalysis):
    """Section 7 of a run in one pass: the spatial indicators (local solid
    fraction, F(R), pores, C(R)) on at most ``frames`` evenly spaced atom
    frames, Z and the persistence of contacts on every contact frame;
    ``results.microstructure`` holds the numbers of :func:`analyze`."""

    def __init__(self, reader: RunReader, frames: int | None = None, rmax: float | None = None,
                 dr: float = 0.1, w: float = VELOCITY_WIDTH, pixel: float = PORE_PIXEL,
                 spacing: float = 0.1, dr_nu: float = 0.1, nblocks: int = NBLOCKS,
                 component: str = "vector", verbose: bool = False):
        super().__init__(reader, verbose=verbose)
        self.max_frames, self.rmax, self.dr, self.w = frames, rmax, dr, w
        self.pixel, self.spacing, self.dr_nu = pixel, spacing, dr_nu
        self.nblocks, self.component = nblocks, component
        summary = reader.summary
        self.gdot = float(summary.get("gdot", summary["I"]))
        self.dt = float(summary["timestep"])
        periodic = summary.get("geometry", "biperiodic") == "biperiodic"
        self.profile = "linear" if periodic else "binned"

    def _prepare(self):
        self.stride = max(1, math.ceil(self.n_frames / self.max_frames)) if self.max_frames else 1
        self._nus, self._areas, self._pores, self._box_areas = [], [], [], []
        self._nu_acc = self._grain_acc = self._vel_acc = None
        self._n_grains = 0
        self._contact_frames = []

    def _single_frame(self):
        self._contact_frames.append(self.contacts)
        if self._frame_index % self.stride:
            return
        frame, w = self.frame, self.w
        if self._nu_acc is None:
            self._n_grains = len(frame.ids)
            # the rule of the public functions (first frame's box), so that
            # API and CLI agree on a run
            self._r_nu = (default_rmax(frame.box) if self.rmax is None
                          else check_rmax(frame.box, self.rmax))
            r_v = (self._r_nu - 4 * w if self.rmax is None
                   else check_rmax(frame.box, self.rmax + 4 * w) - 4 * w)
            self._reach = max(self._r_nu, r_v + 4 * w)
            self._nu_acc = ScalarCorrelation(self._r_nu, self.dr_nu)
            self._grain_acc = ScalarCorrelation(self._r_nu, self.dr)
            self._vel_acc = VectorCorrelation(r_v, self.dr, w)
        nu, A = local_solid_fraction(frame, return_areas=True)
        i, j, r = pairs_up_to(frame, self._reach)
        near = r < self._r_nu
        self._nu_acc.add_field(frame, nu, self.spacing)
        self._grain_acc.add_pairs(nu_fluctuation(nu), i[near], j[near], r[near])
        a, b = components(*velocity_fluctuations(frame, self.gdot, self.profile), self.component)
        self._vel_acc.add(a, b, i, j, r)
        self._pores.append(pore_areas(frame, self.pixel))
        self._nus.append(nu)
        self._areas.append(A)
        self._box_areas.append(frame.box.area)

    def _conclude(self):
        if self._nu_acc is None:
            raise ValueError(f"{self.reader.atoms_path}: no frames")
        nblocks = self.nblocks
        dist = solid_fraction_distribution(self._nus, self._areas, nblocks=nblocks)
        corr = finish_nu_correlation(self._nu_acc, ELL_NU_LEVEL, nblocks, "field")
        corr_g = finish_nu_correlation(self._grain_acc, ELL_NU_LEVEL, nblocks, "grains")
        pst = pore_size_distribution(self._pores, nblocks=nblocks, box_areas=self._box_areas)
        vel = finish_velocity(self._vel_acc, (1.0, None), 0.05, nblocks, self.component)
        per = contact_persistence(self._contact_frames, self.dt, self.gdot, nblocks=nblocks)
        ages = age_persistence(self._contact_frames, self.dt, self.gdot, nblocks=nblocks)
        zs = np.array([2.0 * len(c) / self._n_grains for c in self._contact_frames])
        csteps = [c.step for c in self._contact_frames]
        self.results.microstructure = self._indicators(dist, corr, corr_g, pst, vel, per, ages, zs,
                                                       csteps)

    def _indicators(self, dist, corr, corr_g, pst, vel, per, ages, zs, csteps) -> dict:
        """The numbers and curves of :func:`analyze` from the estimators' results."""
        gdot, dt, nblocks = self.gdot, self.dt, self.nblocks
        nus, nu_acc, vel_acc = self._nus, self._nu_acc, self._vel_acc
        n_grains, stride = self._n_grains, self.stride
        dr, dr_nu, spacing, w, pixel = self.dr, self.dr_nu, self.spacing, self.w, self.pixel
        component, profile = self.component, self.profile
        run_dir = self.reader.run_dir
        zs = np.asarray(zs)
        zblocks = frame_blocks(len(zs), nblocks)

        res = {
            "run_dir": str(run_dir),
            "n_frames": len(nus), "n_contact_frames": int(per.n_frames), "n_grains": n_grains,
            "gdot": gdot, "timestep": dt,
            "nu_mean": dist.mean, "nu_global": dist.nu_global,
            "nu_global_err": dist.nu_global_err,
            "delta_nu": dist.delta_nu, "delta_nu_err": dist.delta_nu_err,
            "ell_nu": corr.ell_nu, "ell_nu_err": corr.ell_nu_err,
            "ell_nu_grains": corr_g.ell_nu, "ell_nu_grains_err": corr_g.ell_nu_err,
            "S_p": pst.S_p, "S_p_err": pst.S_p_err, "S_p_moment": pst.S_p_moment,
            "ell_p": pst.ell_p, "ell_p_err": pst.ell_p_err,
            "void_fraction": pst.void_fraction, "n_pores": pst.n_pores,
            # P(eps) from the ages of the present contacts resolves any eps_p;
            # following contacts over frame lags (eps_p_lags) only an eps_p
            # longer than the frame interval (not eta = 0 at 100 frames over a
            # strain of 10), and so does the lifetimes' exponential estimate
            # (eps_p_mle; half the frame interval when the frames are sparse)
            "eps_p": ages.eps_p, "eps_p_err": ages.eps_p_err,
            "eps_p_method": "fit of P(eps) from the ages of the contacts present in each frame",
            "eps_p_mean_age": ages.mean_age, "eps_p_mean_age_err": ages.mean_age_err,
            "eps_p_lags": per.eps_p, "eps_p_lags_err": per.eps_p_err,
            "eps_p_mle": per.eps_p_mle,
            "contact_frame_interval_strain": gdot * dt * frame_interval_steps(csteps),
            "n_contacts": per.n_contacts,
            "ell_v": vel.ell_v, "ell_v_err": vel.ell_v_err,
            "Z": float(zs.mean()), "Z_err": mean_error([zs[b].mean() for b in zblocks]),
            "parameters": {"rmax_nu": float(nu_acc.edges[-1]), "rmax_v": float(vel_acc.rmax),
                           "dr": dr, "dr_nu": dr_nu, "nu_field_spacing": spacing, "w": w,
                           "pixel": pixel, "nblocks": nblocks,
                           "ell_nu_level": ELL_NU_LEVEL, "component": component,
                           "profile": profile, "frame_stride": stride,
                           "ell_v_fit_range": list(vel.fit_range), "eps_p_fit_max": ages.fit_max,
                           "eps_p_lags_fit_max": per.fit_max},
            "curves": {
                "nu_hist": {"edges": dist.edges, "density": dist.density},
                "F": {"R": corr.R, "F": corr.F, "F_err": corr.F_err},
                "F_grains": {"R": corr_g.R, "F": corr_g.F, "F_err": corr_g.F_err},
                "G": _thin_G(pst.S, pst.G),
                "P": {"eps": ages.eps, "P": ages.P, "P_err": ages.P_err},
                "P_lags": {"eps": per.eps, "P": per.P, "P_err": per.P_err},
                "C": {"R": vel.R, "C": vel.C, "C_err": vel.C_err, "amplitude": vel.amplitude},
                "Z": {"strain": gdot * dt * (np.asarray(csteps) - csteps[0]), "Z": zs},
            },
        }
        return res


def frame_interval_steps(steps) -> float:
    """Steps between the first two contact frames (NaN for one frame)."""
    return float(steps[1] - steps[0]) if len(steps) > 1 else float("nan")


def finish_analysis(res: dict, out: Path, t_start: float, figures: bool, write: bool) -> dict:
    """Figures, timing and microstructure.json of :func:`analyze`."""
    res = dict(res)
    if write or figures:
        out.mkdir(parents=True, exist_ok=True)
    if figures:
        res["files"] = [p.name for p in plot_figures(res, out)]
    res["analysis_seconds"] = time.perf_counter() - t_start
    res = io.json_safe(res)
    if write:
        io.write_json(out / "microstructure.json", res)
    return res


def _thin_G(S: np.ndarray, G: np.ndarray, nmax: int = 400) -> dict:
    """G(S) steps, thinned to at most ``nmax`` points for the JSON."""
    if len(S) > nmax:
        k = np.unique(np.linspace(0, len(S) - 1, nmax).astype(int))
        S, G = S[k], G[k]
    return {"S": S, "G": G}


#: figure files of :func:`plot_figures`, after the paper's figures
FIGURES = {
    "Z": "fig11_coordination_number.png",
    "nu_hist": "fig12a_local_solid_fraction.png",
    "F": "fig12c_solid_fraction_correlation.png",
    "G": "fig12e_pore_size.png",
    "P": "fig12g_contact_persistence.png",
    "C": "fig13_velocity_correlation.png",
}


def plot_figures(res: dict, out: str | Path) -> list[Path]:
    """PNG figures of one run (Agg backend), named after the paper's figures.

    Per-run panels: figure 11 (Z along the run), 12 a (distribution of nu),
    12 c (F(R), ell_nu), 12 e (G(S), exp(-S/S_p)), 12 g (P(eps),
    exp(-eps/eps_p)), 13 (C(R), exp fit giving ell_v).  The paper's panels
    b, d, f, h and 13 a-b plot these numbers against eta and I over runs.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    cur = res["curves"]
    arr = lambda v: np.asarray([np.nan if x is None else x for x in v], dtype=float)  # noqa: E731
    title = f"I = {res['gdot']:g}, n = {res['n_grains']}"
    written = []

    def save(fig, key):
        path = out / FIGURES[key]
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(arr(cur["Z"]["strain"]), arr(cur["Z"]["Z"]), "-", lw=0.8)
    ax.axhline(res["Z"], color="k", ls="--", lw=0.8, label=f"Z = {res['Z']:.3f}")
    ax.set(xlabel=r"strain $\dot\gamma t$", ylabel="Z", title=title)
    ax.legend()
    save(fig, "Z")

    fig, ax = plt.subplots(figsize=(5, 3.6))
    e = arr(cur["nu_hist"]["edges"])
    ax.step(0.5 * (e[1:] + e[:-1]), arr(cur["nu_hist"]["density"]), where="mid")
    ax.set(xlabel=r"local solid fraction $\nu$", ylabel="probability density",
           title=rf"{title}: $\Delta\nu$ = {res['delta_nu']:.4f}")
    save(fig, "nu_hist")

    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.errorbar(arr(cur["F"]["R"]), arr(cur["F"]["F"]), yerr=arr(cur["F"]["F_err"]), fmt=".",
                ms=3)
    ax.axhline(ELL_NU_LEVEL, color="k", ls=":", lw=0.8)
    if res["ell_nu"] is not None:
        ax.axvline(res["ell_nu"], color="r", ls="--", lw=0.8,
                   label=rf"$\ell_\nu$ = {res['ell_nu']:.2f} d")
        ax.legend()
    ax.set(xlabel="R / d", ylabel="F(R)", title=title)
    save(fig, "F")

    fig, ax = plt.subplots(figsize=(5, 3.6))
    S, G = arr(cur["G"]["S"]), arr(cur["G"]["G"])
    ax.semilogy(S, G, ".", ms=3)
    if res["S_p"] is not None:
        s = np.linspace(0, S.max() if len(S) else 1, 100)
        ax.semilogy(s, np.exp(-s / res["S_p"]), "r-", lw=0.8,
                    label=rf"exp(-S/S$_p$), $\ell_p$ = {res['ell_p']:.2f} d")
        ax.legend()
    ax.set(xlabel=r"pore area S / d$^2$", ylabel="G(S)", title=title, ylim=(1e-3, 1.2))
    save(fig, "G")

    fig, ax = plt.subplots(figsize=(5, 3.6))
    eps, P = arr(cur["P"]["eps"]), arr(cur["P"]["P"])
    ax.semilogy(eps, P, ".", ms=3, label="ages of present contacts")
    if "P_lags" in cur and len(cur["P_lags"]["eps"]) > 1:
        ax.semilogy(arr(cur["P_lags"]["eps"]), arr(cur["P_lags"]["P"]), "s", ms=3, mfc="none",
                    label="followed over frame lags")
    if res["eps_p"] is not None:
        ax.semilogy(eps, np.exp(-eps / res["eps_p"]), "r-", lw=0.8,
                    label=rf"$\varepsilon_p$ = {res['eps_p']:.3f}")
        ax.legend()
    ax.set(xlabel=r"strain $\varepsilon = \dot\gamma T$", ylabel=r"P($\varepsilon$)",
           title=title, ylim=(1e-3, 1.2), xlim=(0, 1.05 * eps.max() if len(eps) else 1))
    save(fig, "P")

    fig, ax = plt.subplots(figsize=(5, 3.6))
    R, C = arr(cur["C"]["R"]), arr(cur["C"]["C"])
    pos = C > 0
    ax.semilogy(R[pos], C[pos], ".", ms=3)
    if res["ell_v"] is not None and cur["C"]["amplitude"] is not None:
        lo, hi = res["parameters"]["ell_v_fit_range"]
        r = np.linspace(lo, hi, 50)
        ax.semilogy(r, cur["C"]["amplitude"] * np.exp(-r / res["ell_v"]), "r-", lw=0.8,
                    label=rf"$\ell_v$ = {res['ell_v']:.2f} d")
        ax.legend()
    ax.set(xlabel="R / d", ylabel="C(R)", title=title)
    save(fig, "C")
    return written


def format_results(res: dict) -> str:
    """Human-readable lines of an :func:`analyze` result."""
    def pm(key, fmt=".4g"):
        v, e = res.get(key), res.get(key + "_err")
        if v is None:
            return f"{key:9s}= n/a"
        return f"{key:9s}= {v:{fmt}}" + (f" +/- {e:{fmt}}" if e is not None else "")
    lines = [f"{res['run_dir']}: {res['n_frames']} frames, {res['n_grains']} grains, "
             f"{res['n_contact_frames']} contact frames, {res['analysis_seconds']:.1f} s"]
    lines += [pm(k) for k in ("nu_global", "delta_nu", "ell_nu", "ell_p", "eps_p", "ell_v", "Z")]
    return "\n".join(lines)


def _cmd_microstructure(args) -> int:
    if args.rmax is not None and not args.rmax > 0:
        raise ValueError(f"--rmax {args.rmax}: must be > 0 (in d)")
    res = analyze(args.run_dir, frames=args.frames, out=args.out, rmax=args.rmax,
                  figures=not args.no_figures, progress=not args.quiet)
    print(format_results(res))
    return 0


def register_cli(subparsers):
    """Add ``microstructure RUN_DIR [--frames N] [--out DIR]`` to an argparse
    subparsers object; the parsed namespace calls ``args.func(args)`` (exit
    status: 0, or 2 on unreadable run directories).

    Returns
    -------
    argparse.ArgumentParser
        The subcommand's parser.
    """
    from .clitools import add_run_dirs, add_subcommand, per_run, positive_int
    p = add_subcommand(
        subparsers, "microstructure",
        help="microstructure indicators of runs (Rognon et al. section 7)",
        description="Local solid fraction (Delta nu, ell_nu), pores (ell_p), persistence of "
                    "contacts (eps_p), velocity correlations (ell_v) and Z of a run directory; "
                    "writes microstructure.json and the figures fig11..fig13.")
    add_run_dirs(p)
    p.add_argument("--frames", type=positive_int, default=None, metavar="N",
                   help="use at most N atom frames, evenly spaced (default: all)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="folder for microstructure.json and the PNG figures (default: RUN_DIR)")
    p.add_argument("--rmax", type=float, default=None,
                   help="largest distance of F(R) and C(R) in d (default: min(10, 0.9 x "
                        "half the first frame's box))")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=per_run(_cmd_microstructure))
    return p


def main(argv: list[str] | None = None) -> int:
    """``python -m cohesive.microstructure RUN_DIR ...`` (same options)."""
    import argparse
    parser = argparse.ArgumentParser(prog="cohesive")
    register_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["microstructure", *(argv if argv is not None else
                                                   __import__("sys").argv[1:])])
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
