# SPDX-License-Identifier: GPL-2.0-or-later
"""Rheology of the shear runs (section 5): mu* = S/P and nu over time with
block error bars, Z, profiles across the cell, and the constitutive laws
mu*(I) = mu*_min + b I, nu(I) = nu_max - a I over a set of runs (Figs. 4, 6, 7).

Per frame of the dumps: the contact stress of eq. (5.1) over the cell,
Sigma = Sym(sum F (x) b)/(L H) (compression positive), P = (Sxx + Syy)/2,
S = -Sxy; nu = sum pi r^2 / (L H) of the flowing grains.  mu* of a run is
<S>/<P> (the ratio of time averages, as the decks' blocks), with the
standard error from 10 blocks of consecutive frames.  Profiles come from
:func:`cohesive.profiles.layer_profiles` (layers of 1 d; disk areas and
branch segments cut by the layers; Latzel et al. 2000).

The fits over runs use the runs' summary.json (block means and standard
errors of the decks): weighted least squares at each eta, parameter errors
from the covariance scaled by the reduced chi^2 when it exceeds 1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import io
from .network import pressure_shear, stress_from_contacts
from .runcheck import SUMMARY_KEYS
from .onepass import RunAnalysis, RunReader
from .profiles import ProfileAccumulator
from .stats import block_error, mean_error


def frame_rheology(frame: io.Frame, contacts: io.Contacts) -> tuple:
    """(step, P, S, nu, Z) of one frame: the contact stress of eq. (5.1) over
    the cell, the solid fraction and the coordination of the flowing grains
    (type 1)."""
    flow = frame.types == 1
    area = frame.box.area
    P, S = pressure_shear(stress_from_contacts(contacts, area))
    nu = np.pi * np.sum(frame.radius[flow] ** 2) / area
    ids_flow = frame.ids[flow]
    both = np.isin(contacts.id1, ids_flow) & np.isin(contacts.id2, ids_flow)
    Z = 2.0 * np.count_nonzero(both) / max(len(ids_flow), 1)
    return frame.step, P, S, nu, Z


def finish_time_series(rows: list[tuple], summary: dict) -> dict:
    """The series and averages of :func:`time_series` from the rows of
    :func:`frame_rheology`."""
    if not rows:
        raise ValueError("no frames")
    step, P, S, nu, Z = np.array(rows).T
    dt = float(summary.get("timestep", 1.0))
    gdot = float(summary.get("I", 0.0))      # P = m = 1: gdot = I
    return {"step": step.astype(int), "strain": gdot * dt * (step - step[0]), "P": P, "S": S,
            "mu_star": np.where(P > 0, S / np.where(P > 0, P, 1.0), np.nan), "nu": nu, "Z": Z,
            "mu_star_mean": float(S.sum() / P.sum()) if P.sum() > 0 else float("nan"),
            "mu_star_mean_err": block_error(S, P),
            "nu_mean": float(nu.mean()), "nu_mean_err": block_error(nu),
            "Z_mean": float(Z.mean()), "Z_mean_err": block_error(Z),
            "P_mean": float(P.mean()), "P_mean_err": block_error(P)}


def time_series(run_dir: str | Path, progress: bool = False) -> dict:
    """Per-frame P, S, mu*, nu, Z and their averages over the dump frames.

    Returns a dict with arrays ``step``, ``strain`` (gdot t from the first
    frame), ``P``, ``S``, ``mu_star``, ``nu``, ``Z`` and the scalars
    ``mu_star_mean`` (<S>/<P>), ``nu_mean``, ``Z_mean``, ``P_mean`` with
    ``*_err`` (blocked standard errors)."""
    return Rheology.of_run(run_dir, progress=progress).results.time_series


def shear_profiles(run_dir: str | Path, dy: float = 1.0, progress: bool = False):
    """Layer profiles nu, v_x, gdot, P, S across a shear run (Fig. 4)."""
    return Rheology.of_run(run_dir, dy=dy, progress=progress).results.profiles


#: D above which a bi-periodic run is reported as localised: a linear profile
#: with noise gives D ~ 0.02-0.05 (n = 800, eta <= 100, docs/benchmarks.md);
#: a shear band between rigid blocks D ~ 0.1 or more
LOCALISED_D = 0.1

#: shear fraction (fitted velocity difference across the layers over gdot H)
#: below which a bi-periodic run is reported as localised although D is
#: small: the 188 shear runs of the reduced campaign (n = 400, I = 0.01-0.3,
#: eta = 0-70) give 0.94-1.06; runs from random gases at I = 0.3, eta = 30
#: whose cohesive grains fractured into a slab sliding on its image give
#: 0.00-0.04 (D 0.00-0.02), and 0.51 where a band formed inside the slab
SHEAR_FRACTION_MIN = 0.8


def _layer_means(y: np.ndarray, vx: np.ndarray, ylo: float, ly: float,
                 layers: int | None) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """``layers`` (default about one per d) layers across the height ly of a
    periodic cell from ylo: the number of layers, the grains in each, and the
    mean v_x and mean v_x^2 of each (0 where a layer is empty)."""
    nb = layers or max(4, int(round(ly)))
    frac = np.mod(np.asarray(y) - ylo, ly) / ly
    k = np.minimum((frac * nb).astype(int), nb - 1)
    cnt = np.bincount(k, minlength=nb)
    v = np.bincount(k, weights=vx, minlength=nb) / np.maximum(cnt, 1)
    v2 = np.bincount(k, weights=np.asarray(vx) ** 2, minlength=nb) / np.maximum(cnt, 1)
    return nb, cnt, v, v2


def homogeneity_frame(y: np.ndarray, vx: np.ndarray, ylo: float, ly: float, gdot: float,
                      layers: int | None = None) -> tuple[float, float, np.ndarray, float, float]:
    """Homogeneity of the shear in one frame of a bi-periodic cell (section 5.1).

    The mean v_x in ``layers`` layers (default: about one per d) across the
    cell height H, a straight-line fit, and D = rms(v_layer - fit)/(gdot H):
    0 for a linear profile, about 0.1 or more for a shear band between rigid
    blocks.  The layer means carry the noise of the velocity fluctuations,
    D_noise = sqrt(<var_k / n_k>)/(gdot H) (var_k, n_k: variance of v_x and
    number of grains in layer k), large at small I where the fluctuations are
    large against gdot d.  D alone misses a band that sits where the fit
    does not look: at the Lees-Edwards boundary, or across a void layer
    that no grain holds (a cohesive slab that fractured and slides on its
    image, section 5.1), where every layer moves with the same velocity and
    the fitted line is flat; the shear fraction, the fitted velocity
    difference across the cell over gdot H, is 1 for homogeneous shear and
    0 for such a slab.  Returns D, the largest layer-to-layer shear rate
    over gdot, the layer velocities minus their mean over gdot H, D_noise
    and the shear fraction."""
    nb, cnt, v, v2 = _layer_means(y, vx, ylo, ly, layers)
    yc = (np.arange(nb) + 0.5) / nb
    good = cnt > 1
    slope, icpt = np.polyfit(yc[good], v[good], 1)
    V = gdot * ly
    D = float(np.sqrt(np.mean((v[good] - (slope * yc[good] + icpt)) ** 2)) / V)
    var = np.maximum(v2 - v ** 2, 0.0) * cnt / np.maximum(cnt - 1, 1)   # unbiased
    D_noise = float(np.sqrt(np.mean(var[good] / cnt[good])) / V)
    rate_max = float(np.max(np.abs(np.diff(v))) * nb / V)
    return D, rate_max, (v - v.mean()) / V, D_noise, float(slope / V)


def band_frame(y: np.ndarray, vx: np.ndarray, ylo: float, ly: float, gdot: float,
               layers: int | None = None) -> tuple[float, float, float]:
    """Where and how wide the shear sits in one frame of a bi-periodic cell
    (the shear bands of section 5.1, issue 16).

    The mean v_x of the grains in ``layers`` layers across the height H; the
    velocity jumps between consecutive layers that hold grains (an empty
    layer, a void, is crossed by one jump), the last one through the
    Lees-Edwards boundary, where the image above moves faster by gdot H, so
    that the jumps m_j over gaps l_j sum to gdot H.  The width is the
    participation length of the shear-rate profile,
    w = (sum m_j)^2 / sum (m_j^2 / l_j): H for homogeneous shear, l for all
    of it across one gap of length l (the noise of the layer means, which
    would narrow it, taken out).  The position is the circular mean of
    the gaps' mid-heights weighted by their jumps (a band at the periodic
    boundary is as much a band as one inside), and the concentration the
    length of that resultant over sum m_j = gdot H: 0 for homogeneous shear,
    1 for a single sharp band (up to the noise of the layer means); the
    position means nothing when it is near 0.
    Returns (position from ylo in [0, H), width, concentration)."""
    nb, cnt, v_all, v2_all = _layer_means(y, vx, ylo, ly, layers)
    full = np.flatnonzero(cnt > 0)
    if full.size < 2:
        return float("nan"), float("nan"), float("nan")
    n_k, v, v2 = cnt[full], v_all[full], v2_all[full]
    # variance of each layer mean (unbiased; a layer of one grain: none known)
    var_mean = np.maximum(v2 - v ** 2, 0.0) / np.maximum(n_k - 1, 1)
    yc = (full + 0.5) * ly / nb
    V = gdot * ly
    jumps = np.append(np.diff(v), v[0] + V - v[-1])
    gaps = np.append(np.diff(yc), yc[0] + ly - yc[-1])
    mids = np.mod(yc + 0.5 * gaps, ly)
    # the noise of the layer means adds var(m_j) to each m_j^2: take it out,
    # within the bound w <= H of a uniform profile
    noise = (var_mean + np.roll(var_mean, -1)) / gaps
    width = float(min(ly, jumps.sum() ** 2 / max(np.sum(jumps ** 2 / gaps - noise), 1e-300)))
    phase = np.exp(2j * np.pi * mids / ly)
    resultant = np.sum(jumps * phase)
    concentration = float(abs(resultant) / jumps.sum())
    position = float(np.mod(np.angle(resultant) * ly / (2 * np.pi), ly))
    return position, width, concentration


def finish_band(rows: list[tuple], summary: dict) -> dict:
    """The per-frame (step, H, :func:`band_frame` values) of a run as series
    over the strain (from the first frame) and their frame means:
    ``band_width`` (d), ``band_width_over_H`` (1 for homogeneous shear) and
    ``band_concentration``."""
    if not rows:
        return {}
    step, height, pos, width, conc = np.array(rows, float).T
    dt = float(summary.get("timestep", 1.0))
    gdot = float(summary.get("I", 0.0))      # P = m = 1: gdot = I
    return {"band_width": float(np.nanmean(width)),
            "band_width_over_H": float(np.nanmean(width / height)),
            "band_concentration": float(np.nanmean(conc)),
            "band_series": {"strain": (gdot * dt * (step - step[0])).tolist(),
                            "position": pos.tolist(), "width": width.tolist(),
                            "H": height.tolist(), "concentration": conc.tolist()}}


def finish_localisation(D: list, rate: list, noise: list, fraction: list,
                        layers: int | None) -> dict:
    """The frame averages of :func:`localisation` from the per-frame
    :func:`homogeneity_frame` values: localised when the excess D is above
    LOCALISED_D (a band inside the layers) or the shear fraction below
    SHEAR_FRACTION_MIN (the shear taken up where no layer sees it)."""
    D2 = np.array(D) ** 2
    excess = np.sqrt(np.maximum(D2 - np.array(noise) ** 2, 0.0))
    D_excess = float(np.mean(excess))
    shear_fraction = float(np.mean(fraction))
    return {"localisation_D": float(np.mean(D)),
            "localisation_D_err": mean_error(D),
            "localisation_D_noise": float(np.mean(noise)),
            "localisation_D_excess": D_excess,
            "localisation_shear_fraction": shear_fraction,
            "shear_rate_max": float(np.mean(rate)),
            "localised": bool(D_excess > LOCALISED_D or shear_fraction < SHEAR_FRACTION_MIN),
            "localisation_layers": layers}


def localisation(run_dir: str | Path, progress: bool = False) -> dict:
    """Frame average of :func:`homogeneity_frame` over a bi-periodic run's dump.

    ``localisation_D`` is the measured D, ``localisation_D_noise`` what the
    noise of the layer means alone gives, ``localisation_D_excess`` =
    sqrt(D^2 - D_noise^2) (0 when D is all noise) the part a non-linear mean
    profile makes, ``localisation_shear_fraction`` the share of the imposed
    velocity difference taken up across the layers; ``localised`` =
    D_excess > LOCALISED_D or shear fraction < SHEAR_FRACTION_MIN (the paper
    sees shear bands from eta ~ 100).  Needs only the atom dump."""
    return Rheology.of_run(run_dir, progress=progress, contacts=False).results.localisation


class Rheology(RunAnalysis):
    """Section 5 of a shear run in one pass over its frames: the time series
    of P, S, mu*, nu, Z (:func:`frame_rheology`), the layer profiles of
    Fig. 4 (:class:`~cohesive.profiles.ProfileAccumulator`) and, in a
    bi-periodic cell, the localisation indicator (:func:`homogeneity_frame`).

    ``results.time_series``, ``results.profiles``, ``results.localisation``
    (None between walls) after ``run()``; ``contacts=False`` (atom dump
    only) gives the localisation alone."""

    def __init__(self, reader: RunReader, dy: float = 1.0, contacts: bool = True,
                 verbose: bool = False):
        super().__init__(reader, verbose=verbose)
        self.dy = dy
        self.use_contacts = contacts
        summary = reader.summary
        self.periodic = summary.get("geometry", "biperiodic") == "biperiodic"
        self.gdot = float(summary.get("I", 0.0))

    @classmethod
    def of_run(cls, run_dir: str | Path, progress: bool = False, **kwargs) -> "Rheology":
        """Run the family over all the frames of a run directory (checked as
        they are read; with contacts summary.json needs eta and h0, as
        :func:`~cohesive.runcheck.check_run`)."""
        keys = SUMMARY_KEYS if kwargs.get("contacts", True) else ()
        return cls(RunReader(run_dir, summary_keys=keys), verbose=progress, **kwargs).run()

    def _prepare(self):
        self._rows = []
        # bi-periodic cells: Lees-Edwards images at +-gdot L_y (gdot = I with P = m = 1)
        self._profiles = ProfileAccumulator(self.dy,
                                            shear_rate=self.gdot if self.periodic else 0.0)
        self._loc = ([], [], [], [])
        self._band = []
        self._layers = None

    def _single_frame(self):
        frame = self.frame
        if self.use_contacts:
            contacts = self.contacts
            self._rows.append(frame_rheology(frame, contacts))
            self._profiles.add(frame, contacts)
        if self.periodic:
            self._layers = self._layers or max(4, int(round(frame.box.ly)))
            d, r, _, dn, sf = homogeneity_frame(frame.y, frame.vx, frame.box.ylo, frame.box.ly,
                                                self.gdot, self._layers)
            for acc, v in zip(self._loc, (d, r, dn, sf)):
                acc.append(v)
            self._band.append((frame.step, frame.box.ly,
                               *band_frame(frame.y, frame.vx, frame.box.ylo, frame.box.ly,
                                           self.gdot, self._layers)))

    def _conclude(self):
        if self.use_contacts:
            self.results.time_series = finish_time_series(self._rows, self.reader.summary)
            self.results.profiles = self._profiles.result()
        self.results.localisation = (finish_localisation(*self._loc, self._layers)
                                     if self.periodic else None)
        self.results.band = (finish_band(self._band, self.reader.summary)
                             if self.periodic else None)


def fit_linear(x: np.ndarray, y: np.ndarray, err: np.ndarray | None = None) -> dict:
    """Weighted least squares y = c0 + c1 x: c0, c1, their standard errors,
    chi2 per degree of freedom (errors scaled by sqrt(chi2/dof) when > 1)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 2:
        raise ValueError("a linear fit needs at least 2 points")
    inv_err = None if err is None else 1.0 / np.maximum(np.asarray(err, float), 1e-12)
    # numpy's weighted fit (w = 1/sigma) and its covariance (A^T W A)^-1
    slope_first, cov = np.polyfit(x, y, 1, w=inv_err, cov="unscaled")
    coef, cov = slope_first[::-1], cov[::-1, ::-1]
    w = np.ones_like(x) if inv_err is None else inv_err ** 2
    resid = y - (coef[0] + coef[1] * x)
    dof = len(x) - 2
    chi2 = float(np.sum(w * resid ** 2) / dof) if dof > 0 else float("nan")
    if err is None and dof > 0:
        cov = cov * float(np.sum(resid ** 2) / dof)
    elif dof > 0 and chi2 > 1:
        cov = cov * chi2
    errs = np.sqrt(np.diag(cov)) if dof > 0 else np.array([np.nan, np.nan])
    return {"c0": float(coef[0]), "c1": float(coef[1]), "c0_err": float(errs[0]),
            "c1_err": float(errs[1]), "chi2_dof": chi2, "points": int(len(x))}


def _errors_or_largest(errors: list) -> np.ndarray | None:
    """Fit weights' errors: a point without a finite positive error (null in
    its summary: e.g. a correlation time the production cannot resolve)
    gets the largest error of the others, so that it counts without
    dominating the fit; None (unweighted) when no point has one."""
    e = np.array([x if x is not None else np.nan for x in errors], float)
    good = np.isfinite(e) & (e > 0)
    if not good.any():
        return None
    e[~good] = e[good].max()
    return e


def constitutive_fits(summaries: list[dict], use_local_I: bool = False) -> dict:
    """mu*(I) = mu*_min + b I and nu(I) = nu_max - a I at each eta (Fig. 6).

    ``summaries``: summary.json dicts of shear runs (keys eta, I or I_local,
    mu_star(_err), nu(_err)).  Returns {eta: {mu_min, b, nu_max, a, *_err,
    points}} with eta as a string key (JSON), sorted by eta."""
    groups: dict[float, list[dict]] = {}
    for s in summaries:
        groups.setdefault(float(s["eta"]), []).append(s)
    out = {}
    for eta in sorted(groups):
        runs = sorted(groups[eta], key=lambda s: s["I"])
        if len({r["I"] for r in runs}) < 2:
            continue
        I = np.array([r["I_local"] if use_local_I and "I_local" in r else r["I"] for r in runs])
        mu = np.array([r["mu_star"] for r in runs])
        nu = np.array([r["nu"] for r in runs])
        mu_err = _errors_or_largest([r.get("mu_star_err") for r in runs])
        nu_err = _errors_or_largest([r.get("nu_err") for r in runs])
        fm = fit_linear(I, mu, mu_err)
        fn = fit_linear(I, nu, nu_err)
        out[f"{eta:g}"] = {"eta": eta, "mu_min": fm["c0"], "mu_min_err": fm["c0_err"],
                           "b": fm["c1"], "b_err": fm["c1_err"], "mu_chi2_dof": fm["chi2_dof"],
                           "nu_max": fn["c0"], "nu_max_err": fn["c0_err"],
                           "a": -fn["c1"], "a_err": fn["c1_err"], "nu_chi2_dof": fn["chi2_dof"],
                           "points": fm["points"], "I": I.tolist()}
    return out


def mu_of_nu(summaries: list[dict]) -> list[dict]:
    """The data of Fig. 7: (eta, I, nu, mu*) of every run, with errors."""
    return [{k: s.get(k) for k in ("eta", "I", "nu", "nu_err", "mu_star", "mu_star_err")}
            for s in sorted(summaries, key=lambda s: (s["eta"], s["I"]))]


def plot_time_series(ts: dict, path: str | Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(6, 6), sharex=True)
    for a, key, label in zip(ax, ("mu_star", "nu", "Z"), (r"$\mu^*$", r"$\nu$", "Z")):
        a.plot(ts["strain"], ts[key], "k-", lw=0.8)
        a.axhline(ts[key + "_mean"], color="r", lw=1)
        a.set_ylabel(label)
    ax[-1].set_xlabel(r"strain $\dot\gamma t$ (production)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_profiles(prof, path: str | Path) -> None:
    """Fig. 4: gdot(y), P(y), S(y), nu(y)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 4, figsize=(12, 3.8), sharey=True)
    for a, values, label in zip(ax, (prof.gdot, prof.P, prof.tau, prof.nu),
                                (r"$\dot\gamma(y)$", "P(y)", "S(y)", r"$\nu(y)$")):
        a.plot(values, prof.y, "k.-")
        a.set_xlabel(label)
    ax[0].set_ylabel("y / d")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fits(summaries: list[dict], fits: dict, out: str | Path) -> list[Path]:
    """Fig. 6-like mu*(I), nu(I) per eta with the fits, and Fig. 7 mu*(nu)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(out)
    paths = []
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for key, f in fits.items():
        runs = [s for s in summaries if float(s["eta"]) == f["eta"]]
        I = np.array([s["I"] for s in runs])
        line = ax[0].errorbar(I, [s["mu_star"] for s in runs],
                              yerr=[s.get("mu_star_err", 0) for s in runs], fmt="o",
                              label=rf"$\eta$ = {key}")
        xx = np.linspace(0, max(I) * 1.05, 20)
        ax[0].plot(xx, f["mu_min"] + f["b"] * xx, color=line[0].get_color(), lw=0.8)
        ax[1].errorbar(I, [s["nu"] for s in runs], yerr=[s.get("nu_err", 0) for s in runs],
                       fmt="o", color=line[0].get_color())
        ax[1].plot(xx, f["nu_max"] - f["a"] * xx, color=line[0].get_color(), lw=0.8)
    ax[0].set_xlabel("I")
    ax[0].set_ylabel(r"$\mu^*$")
    ax[1].set_xlabel("I")
    ax[1].set_ylabel(r"$\nu$")
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    paths.append(out / "fig6_constitutive_law.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5, 4))
    sc = ax.scatter([s["nu"] for s in summaries], [s["mu_star"] for s in summaries],
                    c=[s["eta"] for s in summaries], cmap="viridis")
    fig.colorbar(sc, label=r"$\eta$")
    ax.set_xlabel(r"$\nu$")
    ax.set_ylabel(r"$\mu^*$")
    fig.tight_layout()
    paths.append(out / "fig7_mu_of_nu.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths


def analyze(run_dir: str | Path, dy: float = 1.0, figures: bool = True,
            progress: bool = False, family: Rheology | None = None) -> dict:
    """Time series, averages and profiles of one shear run; writes
    ``rheology.json`` and figures (fig4_profiles.png, rheology_time_series.png).
    ``family``: a :class:`Rheology` already run (the one pass of ``cohesive
    analyze``); else one pass over the run's frames."""
    run_dir = Path(run_dir)
    res = (family or Rheology.of_run(run_dir, dy=dy, progress=progress)).results
    ts, prof = res.time_series, res.profiles
    result = {k: v for k, v in ts.items() if not isinstance(v, np.ndarray)}
    result.update({"mu_star": ts["mu_star_mean"], "mu_star_err": ts["mu_star_mean_err"],
                   "nu": ts["nu_mean"], "nu_err": ts["nu_mean_err"],
                   "Z": ts["Z_mean"], "Z_err": ts["Z_mean_err"],
                   "series": {k: ts[k].tolist() for k in ("strain", "mu_star", "nu", "Z")},
                   "profiles": prof.as_dict()})
    if res.localisation is not None:
        result.update(res.localisation)
    if res.band:
        result.update(res.band)
    if figures:
        plot_time_series(ts, run_dir / "rheology_time_series.png")
        plot_profiles(prof, run_dir / "fig4_profiles.png")
    io.write_json(run_dir / "rheology.json", result)
    return result


def register_cli(subparsers) -> None:
    from .clitools import add_run_dirs, add_subcommand, per_run
    p = add_subcommand(subparsers, "rheology",
                       help="mu*, nu, Z over time and profiles of shear runs")
    add_run_dirs(p)
    p.add_argument("--dy", type=float, default=1.0, help="layer thickness of the profiles (d)")
    p.add_argument("--no-figures", action="store_true")
    p.set_defaults(func=per_run(_cmd_rheology))
    p = add_subcommand(subparsers, "fit", help="mu*(I) and nu(I) fits over a set of shear runs",
                       jobs_help="accepted for uniformity: the fit reads only the summaries")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    p.add_argument("--out", default=".", help="folder for fits.json, fig6, fig7 and fig7 data")
    p.add_argument("--local-I", action="store_true", help="fit against the measured I_local")
    p.set_defaults(func=_cmd_fit)


def _cmd_rheology(args) -> int:
    if not args.dy > 0:
        raise ValueError(f"--dy {args.dy}: the layer thickness must be > 0 (in d)")
    r = analyze(args.run_dir, dy=args.dy, figures=not args.no_figures, progress=not args.quiet)
    print(f"mu* = {r['mu_star']:.4f} +/- {r['mu_star_err']:.4f}   nu = {r['nu']:.4f} +/- "
          f"{r['nu_err']:.4f}   Z = {r['Z']:.3f} +/- {r['Z_err']:.3f}")
    return 0


def _cmd_fit(args) -> int:
    from .clitools import require_run_dir
    summaries = [io.read_run(require_run_dir(d)) for d in args.run_dirs]
    fits = constitutive_fits(summaries, use_local_I=args.local_I)
    if not fits:
        etas = sorted({float(s["eta"]) for s in summaries})
        raise ValueError(f"no fit: a line in I needs runs at 2 or more I values at one eta; "
                         f"the {len(summaries)} run(s) given have eta = "
                         + ", ".join(f"{e:g}" for e in etas) + " with one I each")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    io.write_json(out / "fits.json", fits)
    io.write_json(out / "fig7_mu_of_nu.json", mu_of_nu(summaries))
    plot_fits(summaries, fits, out)
    for key, f in fits.items():
        print(f"eta = {key:>5}: mu* = {f['mu_min']:.3f}(+/-{f['mu_min_err']:.3f}) + "
              f"{f['b']:.3f}(+/-{f['b_err']:.3f}) I    nu = {f['nu_max']:.4f}"
              f"(+/-{f['nu_max_err']:.4f}) - {f['a']:.3f}(+/-{f['a_err']:.3f}) I")
    return 0
