# SPDX-License-Identifier: GPL-2.0-or-later
"""Flows down a rough incline (section 6): depth profiles, hydrostatic
stresses, Bagnold fit, plug thickness and the local constitutive law.

Depth coordinate: y from the centre line of the base grains (the deck puts it
at y = 0).  The surface y_s is where a layer of the bulk solid fraction would
end: y_s = y_m + (integral of nu above y_m)/nu_bulk with y_m the middle of the
layer, nu_bulk the mean nu over its middle half; depth z = y_s - y.

* hydrostatic stresses (section 6.1):
  [P_h, tau_h](y) = rho_p g int_y^inf nu dy' [cos theta, sin theta], the
  normal stress on horizontal planes s_yy and the shear stress tau compared
  with them (contact part of eq. 5.1 plus the kinetic part, and contact alone);
* eq. (6.1): P = rho_p g nu (H - y) cos theta, tau = P tan theta;
* Bagnold profile: v(y) = v_0 + A (y_s^3/2 - (y_s - y)^3/2), least squares over
  the bulk layers, with its relative RMS residual;
* inertial number I(y) = gdot sqrt(m/P), eq. (4.1) with the measured P and
  the mean grain mass; cohesion number eta(y) = N_c/(P d), eq. (4.3) with the
  measured P, and the paper's estimate Bo_g d/(nu cos theta (H - y));
* plug: the layers from the surface down to the first one sheared at
  plugrate v_s/H or more (v_s: velocity of the surface layer); its thickness
  in d, with the deck's definition (:func:`plug_from_profile`);
* local law (section 6.2, Fig. 10): in the sheared bulk each layer gives a
  point mu* = tan theta (imposed), measured tau/P, I(y), eta(y); compared with
  the plane-shear law mu*(I, eta) interpolated from shear runs.

Contact stresses: from the deck's profile.dat when the run has one on the
same layers (:func:`with_deck_stresses`: a running average over the whole
production, sampled every 20 steps), else from the frames of the dumps.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import io, stats
from .profiles import Profiles, layer_profiles


@dataclass
class ChuteResult:
    theta: float
    Bog: float
    rho: float
    mean_mass: float
    profiles: Profiles
    surface: float
    nu_bulk: float
    bulk: np.ndarray            # mask of the bulk layers
    P_h: np.ndarray
    tau_h: np.ndarray
    inertial: np.ndarray        # I(y)
    eta: np.ndarray             # eta(y) from the measured P
    eta_paper: np.ndarray       # Bo_g d/(nu cos theta (H - y))
    plug_thickness: float
    plug_threshold: float
    surface_velocity: float
    bagnold: dict
    stress_source: str = "frames"   # or "profile.dat" (with_deck_stresses)

    def summary(self) -> dict:
        p = self.profiles
        b = self.bulk
        syy = p.syy + p.kyy
        tau = p.tau_total
        P = p.P_total
        return {
            "theta": self.theta, "Bog": self.Bog, "frames": p.frames,
            "surface": self.surface, "nu_bulk": self.nu_bulk,
            "plug_thickness": self.plug_thickness, "plug_threshold": self.plug_threshold,
            "surface_velocity": self.surface_velocity,
            "bulk_layers": [float(p.y[b][0]), float(p.y[b][-1])] if b.any() else None,
            "syy_over_Ph_max_dev": float(np.max(np.abs(syy[b] / self.P_h[b] - 1))),
            "tau_over_tauh_max_dev": float(np.max(np.abs(tau[b] / self.tau_h[b] - 1))),
            "contact_syy_over_Ph_max_dev": float(np.max(np.abs(p.syy[b] / self.P_h[b] - 1))),
            "tau_over_syy": float(np.sum(tau[b]) / np.sum(syy[b])),
            "tau_over_P": float(np.sum(tau[b]) / np.sum(P[b])),
            "tan_theta": float(np.tan(np.radians(self.theta))),
            "bagnold": self.bagnold,
            "stress_source": self.stress_source,
        }


def surface_and_bulk(profiles: Profiles) -> tuple[float, float, np.ndarray]:
    """(y_s, nu_bulk, layer mask of the middle half of the layer)."""
    y, nu, dy = profiles.y, profiles.nu, profiles.dy
    total = np.sum(nu) * dy
    if total <= 0:
        raise ValueError("the profiles hold no grains")
    ymean = np.sum(nu * y) / np.sum(nu)
    middle = (y > 0.5 * ymean) & (y < 1.5 * ymean)
    nu_bulk = float(np.mean(nu[middle])) if middle.any() else float(np.max(nu))
    above = np.sum(nu[y >= ymean]) * dy
    surface = float(y[y >= ymean][0] - 0.5 * dy + above / nu_bulk)
    return surface, nu_bulk, middle


def bagnold_fit(y: np.ndarray, vx: np.ndarray, surface: float, mask: np.ndarray) -> dict:
    """Least squares v = v_0 + A (y_s^1.5 - (y_s - y)^1.5) over ``mask``."""
    z = np.clip(surface - y[mask], 0.0, None)
    basis = np.column_stack([np.ones_like(z), surface ** 1.5 - z ** 1.5])
    coef, *_ = np.linalg.lstsq(basis, vx[mask], rcond=None)
    model = basis @ coef
    resid = vx[mask] - model
    span = float(np.ptp(vx[mask])) if mask.sum() > 1 else 1.0
    return {"v0": float(coef[0]), "A": float(coef[1]),
            "rms_residual": float(np.sqrt(np.mean(resid ** 2))),
            "relative_rms_residual": float(np.sqrt(np.mean(resid ** 2)) / span),
            "layers": int(mask.sum())}


def plug_from_profile(y: np.ndarray, gdot: np.ndarray, vx: np.ndarray, nu: np.ndarray,
                      mass: np.ndarray, nu_bulk: float,
                      plugrate: float) -> tuple[float, float, float]:
    """(plug thickness, threshold, v_s), the definition of the deck.

    The plug surface y_s is the top of the highest layer with nu > nu_bulk/2,
    v_s the mass-weighted velocity of that layer and those above, H the
    thickness sum(nu dy)/nu_bulk; the plug reaches from y_s down to the
    highest layer of the upper half that is dense, has a dense layer above it
    (the sparse grains bouncing on the surface give no shear rate) and is
    sheared at gdot >= plugrate v_s/H, and so is the layer below it (one
    layer at the threshold in a creeping tail does not end the plug)."""
    dense = nu > 0.5 * nu_bulk
    if not dense.any():
        return 0.0, 0.0, 0.0
    dy = float(y[1] - y[0]) if len(y) > 1 else 1.0
    top = np.nonzero(dense)[0][-1]
    y_s = float(y[top] + 0.5 * dy)
    above = np.arange(len(y)) >= top
    v_s = float(np.nansum((mass * vx)[above]) / np.sum(mass[above]))
    H = float(np.sum(nu) * dy / nu_bulk)
    threshold = plugrate * abs(v_s) / H
    candidate = dense & np.roll(dense, -1) & (y > 0.5 * y_s)
    candidate[-1] = False
    fast = ~(np.abs(np.nan_to_num(gdot, nan=np.inf)) < threshold)
    sheared = candidate & fast & np.roll(fast, 1)
    sheared[0] = False
    if sheared.any():
        plug = y_s - (y[np.nonzero(sheared)[0][-1]] + 0.5 * dy)
    else:
        plug = 0.5 * y_s
    return max(float(plug), 0.0), threshold, v_s


def analyze_profiles(profiles: Profiles, theta: float, Bog: float, rho: float,
                     mean_mass: float = 1.0, g: float = 1.0, plugrate: float = 0.1,
                     base_layers: float = 3.0, surface_layers: float = 3.0) -> ChuteResult:
    """Everything of the module docstring from frame-averaged profiles.

    The bulk for the stress and Bagnold comparisons: layers more than
    ``base_layers`` d above the base centre line and ``surface_layers`` d below
    the surface."""
    p = profiles
    surface, nu_bulk, _ = surface_and_bulk(p)
    th = np.radians(theta)
    weight_above = rho * g * (np.cumsum((p.nu * p.dy)[::-1])[::-1] - 0.5 * p.nu * p.dy)
    P_h = weight_above * np.cos(th)
    tau_h = weight_above * np.sin(th)
    bulk = (p.y > base_layers) & (p.y < surface - surface_layers) & (p.nu > 0.5 * nu_bulk)
    P = p.P_total
    with np.errstate(divide="ignore", invalid="ignore"):
        inertial = np.where(P > 0, np.abs(p.gdot) * np.sqrt(mean_mass / P), np.nan)
        eta = np.where(P > 0, Bog * mean_mass * g / P, np.nan)
        eta_paper = np.where(surface - p.y > 0,
                             Bog / (nu_bulk * np.cos(th) * (surface - p.y)), np.nan)
    plug, threshold, v_s = plug_from_profile(p.y, p.gdot, p.vx, p.nu, p.mass, nu_bulk, plugrate)
    bag = bagnold_fit(p.y, p.vx, surface, bulk) if bulk.sum() >= 3 else {}
    return ChuteResult(theta, Bog, rho, mean_mass, p, surface, nu_bulk, bulk, P_h, tau_h,
                       inertial, eta, eta_paper, plug, threshold, v_s, bag)


def local_law(result: ChuteResult, min_inertial: float = 1e-4) -> dict[str, np.ndarray]:
    """Points of the local constitutive law from the sheared bulk layers
    (section 6.2): I, eta, mu* imposed (tan theta) and measured tau/P."""
    p = result.profiles
    keep = result.bulk & np.isfinite(result.inertial) & (result.inertial > min_inertial)
    P = p.P_total
    return {"y": p.y[keep], "I": result.inertial[keep], "eta": result.eta[keep],
            "mu_imposed": np.full(keep.sum(), np.tan(np.radians(result.theta))),
            "mu_measured": p.tau_total[keep] / P[keep], "nu": p.nu[keep]}


def figure_profiles(result: ChuteResult) -> dict:
    """The depth profiles of Figs. 8-9 (y, nu, v_x, shear rate, I, the measured
    normal stress on horizontal planes and shear stress, their hydrostatic
    values), as lists (NaN as None), with the surface and plug."""
    p = result.profiles

    def clean(a) -> list:
        return [None if not np.isfinite(v) else float(v) for v in np.asarray(a, float)]

    return {"y": clean(p.y), "nu": clean(p.nu), "vx": clean(p.vx), "gdot": clean(p.gdot),
            "I": clean(result.inertial), "eta": clean(result.eta),
            "syy": clean(p.syy + p.kyy), "tau": clean(p.tau_total), "P_h": clean(result.P_h),
            "tau_h": clean(result.tau_h), "surface": result.surface,
            "plug_thickness": result.plug_thickness, "bulk": [bool(b) for b in result.bulk]}


def read_deck_profile(path: str | Path) -> np.ndarray:
    """The last block of a chute deck's profile.dat (lib/chute_production.in:
    fix ave/chunk, the running average over the production): one row per
    layer with the columns chunk, y, count, area, mass, m v_x and the sums of
    stress/atom xx, yy, xy over the layer's grains."""
    lines = [ln for ln in Path(path).read_text().splitlines() if ln and not ln.startswith("#")]
    last = None
    k = 0
    while k < len(lines):
        rows = int(lines[k].split()[1])
        last = lines[k + 1:k + 1 + rows]
        k += 1 + rows
    if not last:
        raise ValueError(f"{path}: no block of layers")
    return np.array([[float(x) for x in ln.split()] for ln in last])


def with_deck_stresses(profiles: Profiles, deck: np.ndarray) -> Profiles | None:
    """The profiles with the contact stress of the deck's running average
    (``read_deck_profile``) instead of the frames' average; None if the deck's
    layers are not the profiles' (another dy or origin).

    Why: the dumps hold 100 snapshots of a stiff contact network, whose whole
    column's contact stress changes from one snapshot to the next.  In the
    stiffness study (h0 = 1e-5) the frame average of the bulk s_yy was 4-8 %
    above the weight of the grains above, the deck's average (samples every
    20 steps) 2-3 % below it, the kinetic part making up the rest.  The
    deck's stress/atom gives each contact half to each grain (not the frames'
    split along the branch vector): the same layer means in the bulk; the
    first layer lacks the half of the contacts with the base grains."""
    y = profiles.y
    index = {round(float(yc), 6): k for k, yc in enumerate(deck[:, 1])}
    rows = [index.get(round(float(yc), 6)) for yc in y]
    if len(deck) < 2 or not np.isclose(deck[1, 1] - deck[0, 1], profiles.dy) or \
            rows[0] is None:
        return None
    # the layers above the deck's top one hold no grains in a flowing layer
    found = np.array([r is not None for r in rows])
    sums = np.zeros((len(y), 3))
    sums[found] = deck[[r for r in rows if r is not None]][:, 6:9]
    # stress/atom is minus the per-atom pressure tensor times volume
    s = -sums / (profiles.length * profiles.dy)
    err = {k: v for k, v in profiles.err.items() if k not in ("sxx", "syy", "sxy")}
    return replace(profiles, sxx=s[:, 0], syy=s[:, 1], sxy=s[:, 2], err=err)


def analyze_run(run_dir: str | Path, dy: float = 1.0, plugrate: float | None = None,
                start: int = 0, progress: bool = False) -> ChuteResult:
    """Profiles and chute analysis of a chute run directory (summary.json,
    dump.atoms.lammpstrj, dump.contacts)."""
    run_dir = Path(run_dir)
    summary = io.read_run(run_dir)
    if summary.get("geometry") != "chute":
        raise ValueError(f"{run_dir / 'summary.json'}: geometry is "
                         f"{summary.get('geometry')!r}, not a chute run")
    atoms = run_dir / summary.get("dump_atoms", "dump.atoms.lammpstrj")
    contacts = run_dir / summary.get("dump_contacts", "dump.contacts")
    frames = list(io.iter_frames(atoms, start=start, progress=progress))
    if not frames:
        raise ValueError(f"{atoms}: no frames")
    grains = frames[0].types == 1
    rho = float(np.sum(frames[0].mass[grains]) / np.sum(np.pi * frames[0].radius[grains] ** 2))
    mean_mass = float(np.mean(frames[0].mass[grains]))
    contact_frames = list(io.iter_contacts(contacts))[start:] if contacts.exists() else None
    ytop = max(float(np.max(f.y[f.types == 1] + f.radius[f.types == 1])) for f in frames)
    prof = layer_profiles(frames, contact_frames, dy=dy, ylo=0.0, yhi=ytop + dy)
    source = "frames"
    deck_file = run_dir / summary.get("profile", "profile.dat")
    if start == 0 and deck_file.is_file():     # the deck averages the whole production
        better = with_deck_stresses(prof, read_deck_profile(deck_file))
        if better is not None:
            prof, source = better, "profile.dat"
    result = analyze_profiles(prof, summary["theta"], summary["Bog"], rho, mean_mass,
                              summary.get("g", 1.0),
                              plugrate if plugrate is not None else summary.get("plugrate", 0.1))
    result.stress_source = source
    if summary.get("state") == "stopped":    # at rest: all plug, as the deck reports it
        result.plug_thickness = result.surface
    return result


#: the block lines fix flow/control prints in the scan stage, and the line
#: lib/chute_ramp.in prints when the ramp starts (not its echoed command)
_SCAN_BLOCK = re.compile(r"^flow/control: scan block (\d+), ")
_RAMP_START = re.compile(r"^ramp: theta from ")
_VALUE = re.compile(r"  (\w+) = ([-+0-9.eE]+|nan|inf)")


def ramp_series(source: str | Path, theta: float, ramp: float, block_time: float) -> dict:
    """The slope ramp of a chute run (section 6.2) block by block: the slope
    at the middle of each block, theta + ramp (k - 1/2) T_block, and the block
    means of fix flow/control's values (flow_rate, mean_velocity, nu_bulk, H,
    kinetic_energy, Z, I_bagnold).  ``source``: the run's folder (its
    blocks.dat, at full precision and cut back to the checkpoint by a resumed
    run; else its log) or its log.lammps."""
    source = Path(source)
    if source.is_dir():
        if (source / "blocks.dat").is_file():
            blocks = io.read_blocks(source / "blocks.dat")
            scan = [k for k, s in enumerate(blocks["stage"]) if s == "scan"]
            order = [blocks["block"][k] for k in scan]
            out: dict = {"block": order,
                         "theta": [theta + ramp * (k - 0.5) * block_time for k in order]}
            for name, col in blocks["values"].items():
                out[name] = [float(col[k]) for k in scan]
            return out
        source = source / "log.lammps"
    return _ramp_series_from_log(source, theta, ramp, block_time)


def _ramp_series_from_log(log: Path, theta: float, ramp: float, block_time: float) -> dict:
    """ramp_series of a run before blocks.dat: the scan's block lines of its
    log (the values it prints, 4 digits).  The log of a run killed and resumed
    holds the blocks past its checkpoint twice: the later line wins; the
    lines before the last start of a ramp (an earlier attempt) are not read."""
    lines = Path(log).read_text(errors="replace").splitlines()
    starts = [k for k, ln in enumerate(lines) if _RAMP_START.match(ln)]
    blocks: dict[int, dict] = {}
    for ln in lines[starts[-1] + 1:] if starts else []:
        m = _SCAN_BLOCK.match(ln)
        if m:
            blocks[int(m.group(1))] = {k: float(v) for k, v in _VALUE.findall(ln)}
    order = sorted(blocks)
    out: dict = {"block": order,
                 "theta": [theta + ramp * (k - 0.5) * block_time for k in order]}
    for name in sorted({k for b in blocks.values() for k in b}):
        out[name] = [blocks[k].get(name, float("nan")) for k in order]
    return out


def production_drift(blocks: dict, stage: str = "production") -> dict:
    """How far the production of a run was from steady: per value of fix
    flow/control, its change across the production's blocks by the
    least-squares line (stats.trend_change, the quantity of the decks'
    steady test ``trend``), relative to its mean, with the error.  A
    continued chute point can pass the steady test (a change of 2 % over 6
    blocks) while a slow relaxation goes on: this measures what is left.
    ``blocks``: io.read_blocks of the run's blocks.dat."""
    rows = [k for k, s in enumerate(blocks["stage"]) if s == stage]
    out: dict = {"stage": stage, "blocks": len(rows), "values": {}}
    for name, col in blocks["values"].items():
        y = np.asarray(col, float)[rows]
        change, err = stats.trend_change(y)
        mean = float(np.nanmean(y)) if len(y) else float("nan")
        out["values"][name] = {"mean": mean, "change": change, "change_err": err,
                               "relative_change": change / mean if mean else float("nan")}
    return out


def plane_shear_law(shear_runs: list[dict]) -> dict[float, tuple[float, float, float, float]]:
    """Fit mu*(I) = mu_min + b I at each eta of a set of plane-shear summaries
    (dicts with eta, I or I_local, mu_star): {eta: (mu_min, b, err_mu_min, err_b)}."""
    by_eta: dict[float, list[tuple[float, float]]] = {}
    for run in shear_runs:
        by_eta.setdefault(float(run["eta"]), []).append(
            (float(run.get("I_local", run["I"])), float(run["mu_star"])))
    law = {}
    for eta, pts in sorted(by_eta.items()):
        arr = np.array(sorted(pts))
        if len(arr) < 2:
            continue
        if len(arr) > 3:      # enough points for a covariance estimate
            coef, cov = np.polyfit(arr[:, 0], arr[:, 1], 1, cov=True)
            errs = np.sqrt(np.diag(cov))
        else:
            coef = np.polyfit(arr[:, 0], arr[:, 1], 1)
            errs = np.array([np.nan, np.nan])
        law[eta] = (float(coef[1]), float(coef[0]), float(errs[1]), float(errs[0]))
    return law


def predict_plane_shear(law: dict, inertial: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """mu* of the plane-shear law at (I, eta): linear in I at each fitted eta,
    linear interpolation in eta between them (NaN outside the fitted etas)."""
    etas = np.array(sorted(law))
    mu_min = np.array([law[e][0] for e in etas])
    slope = np.array([law[e][1] for e in etas])
    m = np.interp(eta, etas, mu_min, left=np.nan, right=np.nan)
    b = np.interp(eta, etas, slope, left=np.nan, right=np.nan)
    return m + b * inertial


def compare_fig10(points: list[dict], law: dict) -> dict:
    """Deviation of the chute points from the plane-shear law (Fig. 10)."""
    I = np.concatenate([p["I"] for p in points]) if points else np.zeros(0)
    eta = np.concatenate([p["eta"] for p in points]) if points else np.zeros(0)
    mu = np.concatenate([p["mu_imposed"] for p in points]) if points else np.zeros(0)
    pred = predict_plane_shear(law, I, eta) if law else np.full_like(I, np.nan)
    ok = np.isfinite(pred)
    dev = mu[ok] - pred[ok]
    rel = dev / pred[ok]
    # the mean hides a deviation that changes sign with eta (layers above and
    # below the law cancel): the rms and the means below and above eta = 10
    by_eta = {}
    for name, sel in (("eta_below_10", eta[ok] < 10), ("eta_10_and_above", eta[ok] >= 10)):
        by_eta[name] = {"layers": int(sel.sum()),
                        "mean_relative_deviation": float(np.mean(rel[sel])) if sel.any() else None}
    return {"points": int(I.size), "compared": int(ok.sum()),
            "mean_deviation": float(np.mean(dev)) if ok.any() else None,
            "rms_deviation": float(np.sqrt(np.mean(dev ** 2))) if ok.any() else None,
            "mean_relative_deviation": float(np.mean(rel)) if ok.any() else None,
            "rms_relative_deviation": float(np.sqrt(np.mean(rel ** 2))) if ok.any() else None,
            "by_eta": by_eta}


def plot_profiles(result: ChuteResult, path: str | Path) -> None:
    """Fig. 8/9-like: nu(y), v_x(y), I(y), stresses against the hydrostatic ones."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    p = result.profiles
    fig, ax = plt.subplots(1, 4, figsize=(13, 4), sharey=True)
    ax[0].plot(p.nu, p.y, "k.-")
    ax[0].set_xlabel(r"$\nu$")
    ax[0].set_ylabel("y / d")
    ax[1].plot(p.vx, p.y, "b.-", label="$v_x$")
    if result.bagnold:
        yy = p.y[p.y < result.surface]
        ax[1].plot(result.bagnold["v0"] + result.bagnold["A"] *
                   (result.surface ** 1.5 - (result.surface - yy) ** 1.5), yy, "r--",
                   label="Bagnold")
    ax[1].axhspan(result.surface - result.plug_thickness, result.surface, color="0.85",
                  label="plug")
    ax[1].legend(fontsize=8)
    ax[1].set_xlabel(r"$v_x / \sqrt{gd}$")
    ax[2].plot(result.inertial, p.y, "g.-")
    ax[2].set_xscale("log")
    ax[2].set_xlabel("I(y)")
    ax[3].plot(-p.P_total, p.y, "b-", label="-P (measured)")
    ax[3].plot(-result.P_h, p.y, "b:", label=r"$-P_h$")
    ax[3].plot(p.tau_total, p.y, "r-", label=r"$\tau$ (measured)")
    ax[3].plot(result.tau_h, p.y, "r:", label=r"$\tau_h$")
    ax[3].legend(fontsize=8)
    ax[3].set_xlabel(r"stress / (mg/d)")
    for a in ax:
        a.axhline(result.surface, color="0.5", lw=0.5)
    fig.suptitle(rf"chute $\theta$ = {result.theta}$^\circ$, Bo$_g$ = {result.Bog}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig10(points: list[dict], law: dict, path: str | Path,
               I_values=(0.01, 0.025, 0.05, 0.1), band: float = 1.5) -> None:
    """Fig. 10: mu*(eta) at fixed I, plane shear (o, the fitted law) and chute
    layers with I within a factor ``band`` of the panel's I (squares)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(I_values), figsize=(4 * len(I_values), 3.6), sharey=True)
    etas = np.array(sorted(law)) if law else np.zeros(0)
    for ax, I0 in zip(np.atleast_1d(axes), I_values):
        if etas.size:
            ax.plot(etas, [law[e][0] + law[e][1] * I0 for e in etas], "o-", mfc="none",
                    label="plane shear")
        for pt in points:
            sel = (pt["I"] > I0 / band) & (pt["I"] < I0 * band)
            ax.plot(pt["eta"][sel], pt["mu_imposed"][sel], "s", ms=4)
        ax.set_title(f"I = {I0}")
        ax.set_xlabel(r"$\eta$")
    np.atleast_1d(axes)[0].set_ylabel(r"$\mu^*$")
    np.atleast_1d(axes)[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def register_cli(subparsers) -> None:
    from .clitools import add_run_dirs, add_subcommand
    p = add_subcommand(subparsers, "chute", help="depth profiles and local law of chute runs",
                       jobs_help="chute runs analysed at a time (default 1)")
    add_run_dirs(p, "chute run directories")
    p.add_argument("--shear", nargs="*", default=[],
                   help="plane-shear run directories for the Fig. 10 comparison")
    p.add_argument("--dy", type=float, default=1.0, help="layer thickness (d)")
    p.add_argument("--plugrate", type=float, default=None,
                   help="plug threshold in units of v_s/H (default: the deck's)")
    p.add_argument("--out", default=None, help="folder for fig10 and the comparison "
                   "(default: the first run directory)")
    p.set_defaults(func=_cmd_chute)


def _chute_one(job: tuple) -> "ChuteResult":
    """Worker of ``cohesive chute --jobs``: one run's analysis."""
    run, dy, plugrate, progress = job
    return analyze_run(run, dy=dy, plugrate=plugrate, progress=progress)


def _cmd_chute(args) -> int:
    from .clitools import require_run_dir
    if not args.dy > 0:
        raise ValueError(f"--dy {args.dy}: the layer thickness must be > 0 (in d)")
    if args.plugrate is not None and not args.plugrate > 0:
        raise ValueError(f"--plugrate {args.plugrate}: must be > 0 (in v_s/H)")
    for run in list(args.run_dirs) + list(args.shear):
        require_run_dir(run)
    jobs = [(run, args.dy, args.plugrate, not args.quiet and args.jobs == 1)
            for run in args.run_dirs]
    if args.jobs > 1 and len(jobs) > 1:
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(max_workers=min(args.jobs, len(jobs))) as pool:
            results = list(pool.map(_chute_one, jobs))
    else:
        results = [_chute_one(job) for job in jobs]
    points = []
    for run, result in zip(args.run_dirs, results):
        out = Path(run)
        plot_profiles(result, out / "fig8_chute_profiles.png")
        data = result.summary()
        data["profiles"] = result.profiles.as_dict()
        data["P_h"] = result.P_h.tolist()
        data["tau_h"] = result.tau_h.tolist()
        data["I"] = np.nan_to_num(result.inertial, nan=-1).tolist()
        io.write_json(out / "chute_profiles.json", data)
        points.append(local_law(result))
        print(f"{run}: theta = {result.theta}  Bog = {result.Bog}  plug = "
              f"{result.plug_thickness:.1f} d  tau/s_yy = {data['tau_over_syy']:.4f} "
              f"(tan theta = {data['tan_theta']:.4f})  s_yy/P_h - 1 <= "
              f"{data['syy_over_Ph_max_dev']:.3f}")
    law = plane_shear_law([io.read_run(s) for s in args.shear]) if args.shear else {}
    out = Path(args.out or args.run_dirs[0])
    out.mkdir(parents=True, exist_ok=True)
    comparison = compare_fig10(points, law)
    comparison["plane_shear_law"] = {str(k): v for k, v in law.items()}
    comparison["chute_points"] = [{k: v.tolist() for k, v in p.items()} for p in points]
    io.write_json(out / "fig10_comparison.json", comparison)
    plot_fig10(points, law, out / "fig10_chute_vs_plane_shear.png")
    print(f"Fig. 10: {comparison['compared']} of {comparison['points']} chute layers compared, "
          f"mean deviation {comparison['mean_deviation']}")
    return 0
