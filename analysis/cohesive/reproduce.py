# SPDX-License-Identifier: GPL-2.0-or-later
"""``cohesive figures CAMPAIGN``: the paper's figures and the side-by-side
comparison with it, from a campaign's results table (``cohesive sweep``).

Rows are told apart by their deck and friction: plane shear (deck shear,
mu = 0.4: every sweep of that kind, e.g. the grid and the small-eta points),
frictionless plane shear (mu = 0), walls, chute.  Writes into
``<results>/<campaign>/figures/``: the PNG figures, ``reproduction.json``
(every comparison: the paper's value, ours with its error, the criterion
and the verdict) and ``reproduction.md`` (the same as a Markdown table)."""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np

from . import io, rheology
from .sweep import CampaignError, load_campaign

MU_DEFAULT = 0.4


@functools.lru_cache(maxsize=256)
def _parsed_json(path: str, mtime_ns: int, size: int) -> dict:
    return json.loads(Path(path).read_text())


def run_json(run_dir: Path, name: str = "analysis.json") -> dict:
    """A run's small output (analysis.json, rheology.json), parsed once per
    version of the file however many figures read it; {} if it is absent."""
    path = Path(run_dir) / name
    if not path.is_file():
        return {}
    st = path.stat()
    return _parsed_json(str(path), st.st_mtime_ns, st.st_size)



def _localised_text(row: dict) -> str:
    """How a localised point localised: its excess D; for a grid point of
    replicas, how many of them localised and their mean excess D."""
    d = f"excess D {_f(row, 'localisation_D_excess'):.3f}"
    k = int(row.get("replicas") or 1)
    if k > 1:
        return f"{int(_f(row, 'localised_replicas'))} of {k} replicas, mean {d}"
    return d

def _f(row: dict, key: str) -> float:
    v = row.get(key)
    return float(v) if v is not None and v != "" else float("nan")


def split_rows(rows: list[dict], roles: dict | None = None) -> dict[str, list[dict]]:
    """Rows by kind: shear (mu = 0.4), frictionless (mu = 0), other (other mu),
    walls, chute (ramp = 0), ramps (chute runs with a slope ramp).

    ``roles`` (a campaign's ``[figures]``: kind -> sweep names) picks the rows
    of each kind by their sweep instead; rows of other sweeps go to "other"
    (e.g. a stiffness study, shear bands at other n, LAMMPS's own route).
    Where two sweeps of a kind hold the same point (the same ``key``, e.g. the
    chute's chain and its relaxed rerun at one Bo_g), the one named first
    draws it and the other's row goes to "other"."""
    groups: dict[str, list[dict]] = {"shear": [], "frictionless": [], "walls": [], "chute": [],
                                     "ramps": []}
    if roles:
        kind_of = {name: kind for kind, names in roles.items() for name in names}
        rank = {name: i for names in roles.values() for i, name in enumerate(names)}
        first: dict[tuple[str, str], int] = {}
        for r in rows:
            if r["sweep"] in kind_of and r.get("key") is not None:
                point, i = (kind_of[r["sweep"]], r["key"]), rank[r["sweep"]]
                first[point] = min(first.get(point, i), i)
        for r in rows:
            kind = kind_of.get(r["sweep"], "other")
            if kind != "other" and r.get("key") is not None \
                    and first[(kind, r["key"])] < rank[r["sweep"]]:
                kind = "other"
            groups.setdefault(kind, []).append(r)
        return groups
    for r in rows:
        kind = r["deck"]
        ramp = _f(r, "ramp")
        if kind == "chute" and math.isfinite(ramp) and ramp != 0:
            kind = "ramps"
        if kind == "shear":
            mu = float(r.get("mu", MU_DEFAULT))
            kind = "shear" if mu == MU_DEFAULT else "frictionless" if mu == 0 else "other"
        groups.setdefault(kind, []).append(r)
    return groups


def _grid(rows: list[dict]) -> tuple[list[float], list[float]]:
    return (sorted({_f(r, "eta") for r in rows}), sorted({_f(r, "I") for r in rows}))


def _at(rows: list[dict], eta: float, I: float | None = None) -> list[dict]:
    return [r for r in rows if _f(r, "eta") == eta and (I is None or _f(r, "I") == I)]


def _check(quantity: str, paper: str, ours: str, passed: bool | None, criterion: str,
           figure: str = "", note: str = "") -> dict:
    verdict = "n/a" if passed is None else ("agrees" if passed else "differs")
    return {"quantity": quantity, "paper": paper, "ours": ours, "criterion": criterion,
            "verdict": verdict, "figure": figure, "note": note}


def _pm(v: float, e: float, spec: str = ".3f") -> str:
    if not math.isfinite(v):
        return "n/a"
    return f"{v:{spec}} ± {e:{spec}}" if math.isfinite(e) else f"{v:{spec}}"


def fit_alpha(fits: dict, eta_min: float = 10.0) -> dict:
    """mu*_min(eta) = mu*_min(0) + alpha eta (section 5.3) over eta >= eta_min."""
    pts = [(f["eta"], f["mu_min"], f["mu_min_err"]) for f in fits.values() if f["eta"] >= eta_min]
    if len(pts) < 2:
        return {"c0": float("nan"), "c1": float("nan"), "c0_err": float("nan"),
                "c1_err": float("nan"), "points": len(pts)}
    arr = np.array(pts)
    # weights from the fits' errors when every one is known (a fit through two
    # I values has none): otherwise unweighted
    err = arr[:, 2] if np.all(np.isfinite(arr[:, 2])) else None
    return rheology.fit_linear(arr[:, 0], arr[:, 1],
                               None if err is None else np.maximum(err, 1e-6))


def comparisons(groups: dict[str, list[dict]], fits: dict, chute_cmp: dict | None,
                chute_figs: dict | None = None) -> list[dict]:
    """Every quantity the paper gives in words or numbers, ours beside it."""
    shear = groups["shear"]
    out: list[dict] = []
    etas, Is = _grid(shear)
    F = {float(k): v for k, v in fits.items()}
    # --- friction law (section 5.2, 5.3, Fig. 6)
    if 0.0 in F:
        f0 = F[0.0]
        low = _at(shear, 0.0, min(Is)) if Is else []
        mu_low = _f(low[0], "mu_star") if low else float("nan")
        out.append(_check(
            "mu* at eta = 0, small I", "≈ 0.25 (mu*_min(0))",
            f"mu*_min(0) = {_pm(f0['mu_min'], f0['mu_min_err'])}; mu*(I = {min(Is):g}) = "
            f"{mu_low:.3f}", abs(f0["mu_min"] - 0.25) <= 0.05, "abs(mu*_min(0) - 0.25) <= 0.05",
            "fig6_friction_dilatancy.png"))
    hi = [e for e in F if e >= 30]
    if 0.0 in F and 10.0 in F and hi:
        e_hi = max(hi)
        d_low = F[10.0]["mu_min"] - F[0.0]["mu_min"]
        d_high = F[e_hi]["mu_min"] - F[10.0]["mu_min"]
        slope_low, slope_high = d_low / 10.0, d_high / (e_hi - 10.0)
        out.append(_check(
            "mu*_min(eta) flat below eta ≈ 10, rising steeply above", "flat, then steep",
            f"d mu*_min/d eta = {slope_low:.4f} (0-10), {slope_high:.4f} (10-{e_hi:g})",
            slope_high > 2 * max(slope_low, 0.0), "slope above 10 > 2 x slope below",
            "fig6_friction_dilatancy.png"))
        b_ratio = F[10.0]["b"] / F[0.0]["b"]
        b_hi = F[e_hi]["b"] / F[0.0]["b"]
        out.append(_check(
            "b(eta) flat below eta ≈ 10, strongly enhanced above", "flat, then strong rise",
            f"b(10)/b(0) = {b_ratio:.2f}, b({e_hi:g})/b(0) = {b_hi:.2f} "
            f"(b(0) = {_pm(F[0.0]['b'], F[0.0]['b_err'], '.2f')})",
            b_ratio < 2.0 and b_hi > 2 * b_ratio, "b(10)/b(0) < 2 and b(max)/b(0) > 2 b(10)/b(0)",
            "fig6_friction_dilatancy.png"))
    alpha = fit_alpha(fits)
    if alpha["points"] >= 2:
        out.append(_check(
            "alpha of mu*_min(eta) = mu*_min(0) + alpha eta", "≈ 0.012",
            f"{_pm(alpha['c1'], alpha['c1_err'], '.4f')} (fit over eta >= 10, "
            f"{alpha['points']} etas)", abs(alpha["c1"] - 0.012) <= 0.3 * 0.012,
            "within 30 % of 0.012", "fig6_friction_dilatancy.png"))
    # --- dilatancy law (Fig. 6 c, d)
    if 0.0 in F and 2.0 in F:
        e_top = max(F)
        dn02 = F[0.0]["nu_max"] - F[2.0]["nu_max"]
        dn2t = F[2.0]["nu_max"] - F[e_top]["nu_max"]
        out.append(_check(
            "nu_max(eta) falls strongly for eta ≲ 2, then more slowly", "strong drop by eta = 2",
            f"nu_max: {F[0.0]['nu_max']:.4f} (0), {F[2.0]['nu_max']:.4f} (2), "
            f"{F[e_top]['nu_max']:.4f} ({e_top:g}); drop per unit eta "
            f"{dn02 / 2:.4f} (0-2) vs {dn2t / (e_top - 2):.4f} (2-{e_top:g})",
            dn02 / 2 > 3 * dn2t / (e_top - 2) and dn02 > 0,
            "drop rate on 0-2 > 3 x the rate beyond", "fig6_friction_dilatancy.png"))
        a_top = F[e_top]["a"]
        out.append(_check(
            "a(eta) falls for eta ≲ 2 and goes to 0 at the strongest cohesion",
            "a -> 0 at eta = 85",
            f"a: {_pm(F[0.0]['a'], F[0.0]['a_err'], '.3f')} (0), "
            f"{_pm(F[2.0]['a'], F[2.0]['a_err'], '.3f')} (2), "
            f"{_pm(a_top, F[e_top]['a_err'], '.3f')} ({e_top:g})",
            F[2.0]["a"] < F[0.0]["a"] and abs(a_top) < 0.25 * F[0.0]["a"] + 2 * F[e_top]["a_err"],
            "a(2) < a(0) and abs(a(max eta)) < a(0)/4 + 2 sigma", "fig6_friction_dilatancy.png"))
    # --- coordination (Fig. 11)
    if Is and etas:
        z_rows = {(_f(r, "eta"), _f(r, "I")): _f(r, "Z") for r in shear}
        e5 = [e for e in etas if e <= 5]
        I0 = 0.1 if 0.1 in Is else Is[len(Is) // 2]
        e5 = [e for e in e5 if math.isfinite(z_rows.get((e, I0), float("nan")))]
        zs = [z_rows[(e, I0)] for e in e5]
        strong = [e for e in etas if e >= 30
                  and math.isfinite(z_rows.get((e, max(Is)), float("nan")))]
        z_high_I = [z_rows[(e, max(Is))] for e in strong]
        if len(e5) >= 2:
            out.append(_check(
                "Z rises with eta for eta ≲ 5", "strong rise",
                f"Z(I = {I0:g}) = " + ", ".join(f"{z:.2f} (eta {e:g})" for e, z in zip(e5, zs)),
                bool(np.all(np.diff(zs) > 0)), "increasing over eta <= 5", "fig11_coordination.png"))
        if strong:
            zm = float(np.mean(z_high_I))
            out.append(_check(
                "Z at the largest I for strong cohesion", "≈ 2.5",
                f"Z(I = {max(Is):g}) = " + ", ".join(f"{z:.2f} (eta {e:g})"
                                                     for e, z in zip(strong, z_high_I)),
                abs(zm - 2.5) <= 0.5, "mean within 2.5 ± 0.5", "fig11_coordination.png"))
    # --- persistence of contacts (Fig. 12 h)
    eps0 = [(_f(r, "eps_p"), _f(r, "I")) for r in _at(shear, 0.0)]
    epsc = [(_f(r, "eps_p"), _f(r, "eta"), _f(r, "I")) for r in shear if _f(r, "eta") >= 10]
    if eps0 and epsc:
        e0 = max(v for v, _ in eps0 if math.isfinite(v)) if any(math.isfinite(v) for v, _ in eps0) \
            else float("nan")
        ec = min(v for v, _, _ in epsc if math.isfinite(v)) if any(math.isfinite(v) for v, _, _ in epsc) \
            else float("nan")
        out.append(_check(
            "eps_p < 1 at eta = 0, > 1 with cohesion", "< 1 (eta = 0), > 1 (cohesive)",
            f"eta = 0: max {e0:.2f}; eta >= 10: min {ec:.2f}", e0 < 1 and ec > 1,
            "all eta = 0 points < 1, all eta >= 10 points > 1", "fig12_persistence.png"))
    # --- normal forces (Fig. 14 b)
    mid = [r for r in shear if 3 <= _f(r, "eta") <= 10]
    if mid:
        s = [(_f(r, "std_N_over_Nc"), _f(r, "eta"), _f(r, "I")) for r in mid]
        out.append(_check(
            "std(N/N_c) below 1 for eta between 3 and 10", "< 1 from eta ≈ 3-10",
            ", ".join(f"{v:.2f} (eta {e:g}, I {i:g})" for v, e, i in s[:6])
            + (" ..." if len(s) > 6 else ""),
            all(v < 1 for v, e, _ in s if e >= 10) and any(v < 1 for v, _, _ in s),
            "< 1 at eta = 10 for every I", "fig14_normal_force_std.png"))
    # --- anisotropy (Fig. 17 b)
    share0 = [(_f(r, "mu_star_normal") / _f(r, "mu_star_eq81"), _f(r, "I")) for r in _at(shear, 0.0)]
    sharec = [(_f(r, "mu_star_normal") / _f(r, "mu_star_eq81"), _f(r, "eta"), _f(r, "I"))
              for r in shear if _f(r, "eta") >= 10]
    share0 = [t for t in share0 if math.isfinite(t[0])]
    sharec = [t for t in sharec if math.isfinite(t[0])]
    if share0 and sharec:
        m0 = float(np.mean([v for v, _ in share0]))
        mc = float(np.mean([v for v, _, _ in sharec]))
        out.append(_check(
            "normal-force share of mu* (eq. 8.1)", "≈ 90 % (eta = 0) -> ≈ 70 % (eta ≳ 10)",
            f"{100 * m0:.0f} % (eta = 0, mean over I), {100 * mc:.0f} % (eta >= 10)",
            abs(m0 - 0.9) <= 0.07 and abs(mc - 0.7) <= 0.1,
            "90 ± 7 % and 70 ± 10 %", "fig17_normal_share.png"))
    # --- frictionless grains (Fig. 15)
    fl = groups.get("frictionless", [])
    if fl:
        I_fl = sorted({_f(r, "I") for r in fl})[0]
        fr = [r for r in shear if _f(r, "I") == I_fl]
        def nu_of(rows, eta):
            m = _at(rows, eta, I_fl)
            return _f(m[0], "nu") if m else float("nan")
        if _at(fl, 0.0, I_fl) and _at(fl, 2.0, I_fl) and _at(fr, 0.0) and _at(fr, 2.0):
            d_fr = nu_of(fr, 0.0) - nu_of(fr, 2.0)
            d_fl = nu_of(fl, 0.0) - nu_of(fl, 2.0)
            out.append(_check(
                "dilation by eta = 2: frictional vs frictionless (I = %g)" % I_fl,
                "frictional grains expand from eta ≲ 2, frictionless ones not",
                f"nu(0) - nu(2) = {d_fr:.4f} (mu = 0.4), {d_fl:.4f} (mu = 0)",
                d_fr > 2 * max(d_fl, 0.0) and d_fr > 0, "mu = 0.4 drop > 2 x mu = 0 drop",
                "fig15_frictionless.png"))
            s0, s2 = (_f(_at(fr, e)[0], "sliding_fraction") for e in (0.0, 2.0))
            out.append(_check(
                "sliding contacts reduced for eta ≲ 2 (mu = 0.4)", "strong reduction",
                f"sliding fraction {s0:.3f} (eta 0) -> {s2:.3f} (eta 2)", s2 < 0.7 * s0,
                "fraction at eta = 2 < 0.7 x at eta = 0", "fig15_frictionless.png"))
    # --- walls (Fig. 4): the bulk between walls shears at I_local < I (the
    # grains slip at the walls), so it is compared with the bi-periodic law at
    # its own I_local
    walls = groups.get("walls", [])
    if walls:
        w = walls[0]
        eta_w, I_w = _f(w, "eta"), _f(w, "I_local")
        f = F.get(eta_w)
        if f is not None and math.isfinite(I_w):
            pred = f["mu_min"] + f["b"] * I_w
            pred_err = math.hypot(f["mu_min_err"], f["b_err"] * I_w)
            err = math.hypot(_f(w, "mu_star_err"), pred_err if math.isfinite(pred_err) else 0.0)
            out.append(_check(
                f"bulk mu* between walls vs the bi-periodic law (eta = {eta_w:g})", "the same",
                f"walls {_pm(_f(w, 'mu_star'), _f(w, 'mu_star_err'))} at I_local = {I_w:.4f}; "
                f"bi-periodic law there {_pm(pred, pred_err)}",
                abs(_f(w, "mu_star") - pred) <= max(3 * err, 0.03 * pred), "within 3 sigma or 3 %",
                "fig4_walls_profiles.png"))
    # --- homogeneity (section 5.1): no shear band up to eta = 85
    measured = [r for r in shear if "localised" in r and r["localised"] not in (None, "")]
    if measured:
        loc = [r for r in measured if str(r["localised"]).lower() == "true"]
        out.append(_check(
            "homogeneous shear in the range explored", "homogeneous up to eta = 85",
            (f"{len(loc)} of {len(measured)} points localised: " + ", ".join(
                f"{r['key']} ({_localised_text(r)})" for r in loc))
            if loc else f"none of {len(measured)} points localised (largest excess D "
                        f"{max(_f(r, 'localisation_D_excess') for r in measured):.3f})",
            not loc, "excess D <= 0.1 in every run", ""))
    # --- chute (Figs. 8-10)
    for r in sorted(groups.get("chute", []), key=lambda r: (_f(r, "theta"), _f(r, "Bog"))):
        plug, bog = _f(r, "plug_thickness"), _f(r, "Bog")
        if bog == 0:       # the paper's estimate is of the cohesive plug
            continue
        out.append(_check(
            f"chute plug thickness (Bo_g = {bog:g}, theta = {_f(r, 'theta'):g})",
            f"≈ Bo_g/10 = {bog / 10:g} d", f"{plug:.1f} d",
            abs(plug - bog / 10) <= 0.3 * bog / 10, "within 30 % of Bo_g/10", "chute"))
    out += chute_checks(groups.get("chute", []), chute_figs or {}, groups.get("ramps", []))
    if chute_cmp and chute_cmp.get("compared"):
        rel = chute_cmp["mean_relative_deviation"]
        out.append(_check(
            "chute local law vs plane-shear law (Fig. 10)", "agree",
            f"mean relative deviation {100 * rel:+.0f} %, rms {chute_cmp['rms_deviation']:.3f} "
            f"over {chute_cmp['compared']} layers", abs(rel) <= 0.2, "abs(mean deviation) <= 20 %",
            "fig10_chute_vs_shear.png"))
    return out


def _by_theta(rows: list[dict]) -> dict[float, list[dict]]:
    """Chute rows by slope, each list sorted by Bo_g."""
    out: dict[float, list[dict]] = {}
    for r in rows:
        out.setdefault(_f(r, "theta"), []).append(r)
    return {t: sorted(rs, key=lambda r: _f(r, "Bog")) for t, rs in sorted(out.items())}


def chute_checks(chute_rows: list[dict], figs: dict, ramp_rows: list[dict]) -> list[dict]:
    """The statements of section 6 on the chute's profiles (Figs. 8-9) and on
    the stopping and accelerating slopes, ours beside them.  ``figs``: the
    per-run numbers of fig8_fig9 (run_dir -> dict)."""
    out: list[dict] = []
    for theta, rows in _by_theta(chute_rows).items():
        if len(rows) < 2:
            continue
        nu = [(_f(r, "Bog"), _f(r, "nu_bulk"), _f(r, "nu_bulk_err")) for r in rows]
        steps_ok = all(b[1] - a[1] < 2 * math.hypot(a[2], b[2]) for a, b in zip(nu, nu[1:]))
        first, last = nu[0], nu[-1]
        out.append(_check(
            f"chute: bulk solid fraction falls as Bo_g rises (theta = {theta:g}, Fig. 8a)",
            "ν(y) constant in the bulk, its mean decreasing with Bo_g",
            ", ".join(f"{_pm(v, e, '.4f')} (Bo_g = {b:g})" for b, v, e in nu),
            steps_ok and last[1] < first[1] - 2 * math.hypot(first[2], last[2]),
            "no rise beyond 2 sigma from one Bo_g to the next; last below first by 2 sigma",
            "fig8_chute_profiles.png"))
        plugs = [(_f(r, "Bog"), _f(r, "plug_thickness")) for r in rows]
        out.append(_check(
            f"chute: the plug thickens as Bo_g rises (theta = {theta:g}, Fig. 9)",
            "a solid surface layer, thicker as Bo_g increases",
            ", ".join(f"{p:.1f} d (Bo_g = {b:g})" for b, p in plugs),
            all(q >= p - 1.0 for (_, p), (_, q) in zip(plugs, plugs[1:]))
            and plugs[-1][1] >= plugs[0][1] + 2.0,
            "never thinner by more than 1 d (a layer) from one Bo_g to the next; "
            "the largest Bo_g's at least 2 d thicker than the smallest's", "fig9_chute_profiles.png"))
    drawn = [(r, figs[r["run_dir"]]) for r in chute_rows if r["run_dir"] in figs]
    if drawn:
        worst = max(drawn, key=lambda d: max(abs(d[1]["syy_over_Ph"] - 1),
                                             abs(d[1]["tau_over_tauh"] - 1)))
        w = worst[1]
        dev = max(abs(w["syy_over_Ph"] - 1), abs(w["tau_over_tauh"] - 1))
        out.append(_check(
            "chute: measured stresses = hydrostatic stresses (eq. 6.1, Fig. 8b)", "good agreement",
            f"bulk means over {len(drawn)} runs, worst Bo_g = {_f(worst[0], 'Bog'):g}: "
            f"s_yy/P_h = {w['syy_over_Ph']:.3f}, tau/tau_h = {w['tau_over_tauh']:.3f}",
            dev <= 0.03, "every run: abs(mean ratio - 1) <= 3 %", "fig8_chute_profiles.png"))
    bagnold = [(r, d) for r, d in drawn if _f(r, "Bog") == 0]
    for r, d in bagnold:
        out.append(_check(
            f"chute without cohesion: I constant along the depth (Bagnold, theta = "
            f"{_f(r, 'theta'):g}, Fig. 9)", "approximately constant (but near base and surface)",
            f"I = {d['I_bulk_mean']:.3f}, relative spread {d['I_bulk_cv']:.2f} over "
            f"{d['bulk_layers']} bulk layers", d["I_bulk_cv"] <= 0.15,
            "std/mean of I(y) over the bulk layers <= 0.15", "fig9_chute_profiles.png"))
    # --- stopping and accelerating slopes (section 6.2: slope ramps)
    for word, sign, state in (("stop", -1, "stopped"), ("acc", 1, "accelerating")):
        ends = sorted((_f(r, "Bog"), _f(r, "theta_event"), _f(r, "theta"))
                      for r in ramp_rows if np.sign(_f(r, "ramp")) == sign
                      and r.get("state") == state and math.isfinite(_f(r, "theta_event")))
        if len(ends) < 2:
            continue
        out.append(_check(
            f"chute: cohesion raises theta_{word} (slope ramps)",
            "cohesion raises the angles of repose and of avalanche (section 2.2)",
            ", ".join(f"{t:.2f}° (Bo_g = {b:g})" for b, t, _ in ends),
            all(b[1] >= a[1] - 0.5 for a, b in zip(ends, ends[1:])) and ends[-1][1] > ends[0][1],
            "never lower by more than 0.5° from one Bo_g to the next; the largest Bo_g's "
            "higher than the smallest's", "fig_chute_ramps.png"))
    return out


def fig_ramps(camp, rows: list[dict], path: Path) -> bool:
    """The slope ramps (section 6.2): the flow rate block by block against the
    slope (analysis.json "ramp"), one curve per run, the slope at which the
    flow stopped or accelerated marked; False if no run has its ramp series."""
    series = []
    for r in sorted(rows, key=lambda r: (_f(r, "Bog"), _f(r, "ramp"))):
        ramp = run_json(camp.results / r["run_dir"]).get("ramp")
        if ramp and ramp.get("block"):
            series.append((r, ramp))
    if not series:
        return False
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    colors = {b: c for b, c in zip(sorted({_f(r, "Bog") for r, _ in series}),
                                   plt.cm.viridis(np.linspace(0, 0.9, len(series))))}
    for r, ramp in series:
        color = colors[_f(r, "Bog")]
        style = "v-" if _f(r, "ramp") < 0 else "^-"
        ax.plot(ramp["theta"], ramp["flow_rate"], style, color=color, ms=3,
                label=f"Bo$_g$ = {_f(r, 'Bog'):g}, {_f(r, 'ramp'):+g}°/√(d/g)")
        if math.isfinite(_f(r, "theta_event")):
            ax.axvline(_f(r, "theta_event"), color=color, ls=":", lw=1)
    ax.set(xlabel="θ (degrees)", ylabel="Q (block mean)", yscale="log",
           title="Slope ramps: θ$_{stop}$ (▼) and θ$_{acc}$ (▲), dotted")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def chute_profiles(run_dir: Path) -> dict:
    """The depth profiles of a chute run (Figs. 8-9): those its analysis wrote
    into analysis.json (results/ alone), else from its dumps."""
    from . import chute
    prof = run_json(run_dir).get("profiles")
    if prof is not None:
        return prof
    return chute.figure_profiles(chute.analyze_run(run_dir, progress=False))


def _layers(prof: dict, key: str) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in prof[key]], float)


def chute_profile_numbers(prof: dict) -> dict:
    """Over the bulk layers of a chute run: the measured stresses over the
    hydrostatic ones of eq. (6.1) (mean ratios), and the mean and relative
    spread of I(y) (Bagnold: constant)."""
    b = np.asarray(prof["bulk"], bool)
    inertial = _layers(prof, "I")[b]
    return {"syy_over_Ph": float(np.mean(_layers(prof, "syy")[b] / _layers(prof, "P_h")[b])),
            "tau_over_tauh": float(np.mean(_layers(prof, "tau")[b] / _layers(prof, "tau_h")[b])),
            "I_bulk_mean": float(np.mean(inertial)),
            "I_bulk_cv": float(np.std(inertial) / np.mean(inertial)),
            "bulk_layers": int(b.sum()), "plug_thickness": prof["plug_thickness"],
            "surface": prof["surface"]}


def fig8_fig9(camp, rows: list[dict], out: Path) -> dict:
    """Fig. 8 (nu(y); s_yy and tau against the hydrostatic stresses, pressures
    drawn negative as in the paper) and Fig. 9 (nu(y), v_x(y), I(y)) for the
    chute rows; returns chute_profile_numbers per run_dir."""
    plt = _plt()
    f8, a8 = plt.subplots(1, 2, figsize=(9, 4.2), sharey=True)
    f9, a9 = plt.subplots(1, 3, figsize=(12, 4.2), sharey=True)
    numbers = {}
    colors = plt.cm.viridis(np.linspace(0, 0.9, max(len(rows), 1)))
    several_sweeps = len({r.get("sweep") for r in rows}) > 1
    for color, r in zip(colors, sorted(rows, key=lambda r: (_f(r, "theta"), _f(r, "Bog")))):
        prof = chute_profiles(camp.results / r["run_dir"])
        numbers[r["run_dir"]] = chute_profile_numbers(prof)
        y = _layers(prof, "y")
        label = f"Bo$_g$ = {_f(r, 'Bog'):g}, θ = {_f(r, 'theta'):g}°"
        if several_sweeps:     # which sweep drew the point (e.g. the relaxed rerun)
            label += f" ({r['sweep']})"
        a8[0].plot(_layers(prof, "nu"), y, ".-", color=color, label=label)
        a8[1].plot(-_layers(prof, "syy"), y, "-", color=color)
        a8[1].plot(-_layers(prof, "P_h"), y, ":", color=color)
        a8[1].plot(_layers(prof, "tau"), y, "-", color=color)
        a8[1].plot(_layers(prof, "tau_h"), y, ":", color=color)
        a9[0].plot(_layers(prof, "nu"), y, ".-", color=color, label=label)
        a9[1].plot(_layers(prof, "vx"), y, ".-", color=color)
        a9[1].axhspan(prof["surface"] - prof["plug_thickness"], prof["surface"], color=color,
                      alpha=0.12)
        a9[2].plot(_layers(prof, "I"), y, ".-", color=color)
    a8[0].set(xlabel=r"$\nu$", ylabel="y / d", xlim=(0.3, 0.9))
    a8[1].set(xlabel=r"$-P$, $-P_h$ (left) and $\tau$, $\tau_h$ (right): measured —, hydrostatic ···")
    a8[0].legend(fontsize=7)
    f8.suptitle("Fig. 8: steady flows down the incline")
    a9[0].set(xlabel=r"$\nu$", ylabel="y / d", xlim=(0.3, 0.9))
    a9[1].set(xlabel=r"$v_x / \sqrt{gd}$ (shaded: plug)")
    a9[2].set(xlabel="I", xscale="log")
    # I(y) spans about one decade: plain numbers at 1, 2, 5 x 10^k, no minor
    # labels (matplotlib's default labels every minor tick of a short decade)
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    a9[2].xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    a9[2].xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a9[2].xaxis.set_minor_formatter(NullFormatter())
    a9[0].legend(fontsize=7)
    f9.suptitle("Fig. 9: solid fraction, velocity and inertial number")
    for fig, name in ((f8, "fig8_chute_profiles.png"), (f9, "fig9_chute_profiles.png")):
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
    return numbers


# ---------------------------------------------------------------- figures


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def fig6(shear: list[dict], fits: dict, path: Path) -> None:
    plt = _plt()
    fig, ax = plt.subplots(2, 2, figsize=(10, 7.5))
    cmap = plt.get_cmap("viridis")
    F = sorted(fits.values(), key=lambda f: f["eta"])
    emax = max(f["eta"] for f in F) or 1.0
    for f in F:
        rows = sorted(_at(shear, f["eta"]), key=lambda r: _f(r, "I"))
        I = np.array([_f(r, "I") for r in rows])
        c = cmap(f["eta"] / emax)
        xx = np.linspace(0, I.max() * 1.05, 20)
        ax[0, 0].errorbar(I, [_f(r, "mu_star") for r in rows],
                          yerr=[_f(r, "mu_star_err") for r in rows], fmt="o", color=c, ms=4,
                          label=rf"$\eta$ = {f['eta']:g}")
        ax[0, 0].plot(xx, f["mu_min"] + f["b"] * xx, color=c, lw=0.8)
        ax[1, 0].errorbar(I, [_f(r, "nu") for r in rows], yerr=[_f(r, "nu_err") for r in rows],
                          fmt="o", color=c, ms=4)
        ax[1, 0].plot(xx, f["nu_max"] - f["a"] * xx, color=c, lw=0.8)
    e = np.array([f["eta"] for f in F])
    ax[0, 1].errorbar(e, [f["mu_min"] for f in F], yerr=[f["mu_min_err"] for f in F], fmt="s-",
                      label=r"$\mu^*_{min}$")
    al = fit_alpha(fits)
    if al["points"] >= 2:
        ee = np.linspace(0, e.max(), 20)
        ax[0, 1].plot(ee, al["c0"] + al["c1"] * ee, "k:", lw=0.8,
                      label=rf"$\mu^*_{{min}}(0)+\alpha\eta$, $\alpha$ = {al['c1']:.4f}")
    ax2 = ax[0, 1].twinx()
    ax2.errorbar(e, [f["b"] for f in F], yerr=[f["b_err"] for f in F], fmt="o--", color="C1",
                 mfc="none", label="b")
    ax2.set_ylabel("b", color="C1")
    ax[1, 1].errorbar(e, [f["nu_max"] for f in F], yerr=[f["nu_max_err"] for f in F], fmt="s-",
                      label=r"$\nu_{max}$")
    ax3 = ax[1, 1].twinx()
    ax3.errorbar(e, [f["a"] for f in F], yerr=[f["a_err"] for f in F], fmt="o--", color="C1",
                 mfc="none")
    ax3.set_ylabel("a", color="C1")
    ax[0, 0].set(xlabel="I", ylabel=r"$\mu^*$", title="(a) friction law")
    ax[1, 0].set(xlabel="I", ylabel=r"$\nu$", title="(c) dilatancy law")
    ax[0, 1].set(xlabel=r"$\eta$", ylabel=r"$\mu^*_{min}$", title=r"(b) $\mu^*_{min}(\eta)$, b($\eta$)")
    ax[1, 1].set(xlabel=r"$\eta$", ylabel=r"$\nu_{max}$", title=r"(d) $\nu_{max}(\eta)$, a($\eta$)")
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig_vs_eta(rows: list[dict], key: str, ylabel: str, path: Path, title: str,
               hline: float | None = None, ratio_to: str | None = None) -> None:
    """One curve per I of a table column against eta (Figs. 11, 12 h, 14 b, 17 b)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for I in sorted({_f(r, "I") for r in rows}):
        sel = sorted((r for r in rows if _f(r, "I") == I), key=lambda r: _f(r, "eta"))
        y = np.array([_f(r, key) for r in sel])
        if ratio_to:
            y = y / np.array([_f(r, ratio_to) for r in sel])
        err = None if ratio_to else np.array([_f(r, key + "_err") for r in sel])
        ax.errorbar([_f(r, "eta") for r in sel], y, yerr=err, fmt="o-", ms=4, label=f"I = {I:g}")
    if hline is not None:
        ax.axhline(hline, color="0.5", lw=0.8, ls=":")
    ax.set(xlabel=r"$\eta$", ylabel=ylabel, title=title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig7(shear: list[dict], path: Path) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    sc = ax.scatter([_f(r, "nu") for r in shear], [_f(r, "mu_star") for r in shear],
                    c=[_f(r, "eta") for r in shear], cmap="viridis", s=18)
    fig.colorbar(sc, label=r"$\eta$")
    ax.set(xlabel=r"$\nu$", ylabel=r"$\mu^*$", title=r"Fig. 7: $\mu^*(\nu)$, all I and $\eta$")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig15(shear: list[dict], frictionless: list[dict], path: Path) -> None:
    plt = _plt()
    I0 = sorted({_f(r, "I") for r in frictionless})[0]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for rows, label in ((shear, r"$\mu$ = 0.4"), (frictionless, r"$\mu$ = 0")):
        sel = sorted((r for r in rows if _f(r, "I") == I0), key=lambda r: _f(r, "eta"))
        e = [_f(r, "eta") for r in sel]
        ax[0].errorbar(e, [_f(r, "nu") for r in sel], yerr=[_f(r, "nu_err") for r in sel],
                       fmt="o-", label=label)
        ax[1].plot(e, [_f(r, "sliding_fraction") for r in sel], "o-", label=label)
    ax[0].set(xlabel=r"$\eta$", ylabel=r"$\nu$", xscale="symlog", title=f"(a) I = {I0:g}")
    ax[1].set(xlabel=r"$\eta$", ylabel="sliding contacts", xscale="symlog", title="(b)")
    ax[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def shear_run_profiles(run_dir: Path):
    """The layer profiles of a shear run (y, gdot, P, tau, nu): those its
    analysis wrote into rheology.json (results/ alone), else from its dumps."""
    from types import SimpleNamespace
    prof = run_json(run_dir, "rheology.json").get("profiles")
    if prof:
        return SimpleNamespace(**{k: np.asarray(prof[k], float)
                                  for k in ("y", "gdot", "P", "tau", "nu")})
    return rheology.shear_profiles(run_dir)


def _profiles_at_hand(run_dir: Path) -> bool:
    return bool(run_json(run_dir, "rheology.json").get("profiles")) or _have_dumps(run_dir)


def fig4(walls_dir: Path, biperiodic_dir: Path, path: Path) -> dict:
    """Profiles between walls and without walls (P = 1, gdot = 0.1, Nc = 0)."""
    plt = _plt()
    fig, ax = plt.subplots(1, 4, figsize=(12, 3.8))
    out = {}
    for run, style, label in ((walls_dir, "k.:", "walls"), (biperiodic_dir, "r.-", "no wall")):
        prof = shear_run_profiles(run)
        # between walls, the two layers at each wall hold wall grains (their
        # mutual overlaps make a meaningless stress): the flowing layer only
        sel = slice(2, -2) if label == "walls" else slice(None)
        yy = prof.y[sel]
        y = (yy - yy.min()) / max(yy.max() - yy.min(), 1e-12)
        for a, values in zip(ax, (prof.gdot, prof.P, prof.tau, prof.nu)):
            a.plot(values[sel], y, style, label=label, ms=3)
        out[label] = {"layers": int(yy.size),
                      **{f"{k}_mean": float(np.mean(v[sel])) for k, v in
                         (("gdot", prof.gdot), ("P", prof.P), ("S", prof.tau), ("nu", prof.nu))},
                      **{f"{k}_std": float(np.std(v[sel])) for k, v in
                         (("gdot", prof.gdot), ("P", prof.P), ("S", prof.tau), ("nu", prof.nu))}}
    for a, label in zip(ax, (r"$\dot\gamma(y)$", "P(y)", "S(y)", r"$\nu(y)$")):
        a.set_xlabel(label)
    ax[0].set_ylabel("y / H")
    ax[0].legend(fontsize=8)
    fig.suptitle(r"Fig. 4: P = 1, $\dot\gamma$ = 0.1, N$_c$ = 0")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return out


def _have_dumps(*run_dirs: Path) -> bool:
    return all((d / "dump.atoms.lammpstrj").is_file() for d in run_dirs)


def chute_local_law(run_dir: Path) -> dict:
    """The local-law points of a chute run (Fig. 10): from its analysis.json
    (results/ alone), else from its dumps."""
    from . import chute
    law = run_json(run_dir).get("local_law")
    if law is not None:
        return {k: np.asarray(v, float) for k, v in law.items()}
    return chute.local_law(chute.analyze_run(run_dir, progress=False))


def _chute_profiles_at_hand(run_dir: Path) -> bool:
    return "profiles" in run_json(run_dir) or _have_dumps(run_dir)


def _chute_drawable(run_dir: Path) -> bool:
    return "local_law" in run_json(run_dir) or _have_dumps(run_dir)


def chute_comparison(camp, groups: dict, shear: list[dict], out: Path) -> dict | None:
    from . import chute
    rows = groups.get("chute", [])
    if not rows:
        return None
    points = [chute_local_law(camp.results / r["run_dir"]) for r in rows]
    law = chute.plane_shear_law([{"eta": _f(r, "eta"), "I": _f(r, "I"), "mu_star": _f(r, "mu_star")}
                                 for r in shear])
    chute.plot_fig10(points, law, out / "fig10_chute_vs_shear.png")
    return chute.compare_fig10(points, law)


def markdown(checks: list[dict]) -> str:
    lines = ["| quantity | paper | ours | criterion | verdict |", "|---|---|---|---|---|"]
    for c in checks:
        lines.append(f"| {c['quantity']} | {c['paper']} | {c['ours']} | {c['criterion']} | "
                     f"**{c['verdict']}** |")
    return "\n".join(lines) + "\n"


def reproduce(campaign: str | Path, results: str | Path | None = None,
              inputs: str | Path | None = None) -> dict:
    camp = load_campaign(campaign, results, inputs)
    table = camp.root / "table.json"
    if not table.is_file():
        raise CampaignError(f"{table}: not found; run `cohesive sweep {campaign}` first")
    rows = json.loads(table.read_text())
    groups = split_rows(rows, camp.figures)
    shear = groups["shear"]
    if not rows:
        raise CampaignError(f"{table}: no finished point yet")
    out = camp.root / "figures"
    out.mkdir(parents=True, exist_ok=True)
    # a campaign under way draws what its finished points allow and names the
    # rest (waiting: the figures and the rows they need)
    waiting = []
    if not shear:
        waiting.append({"figures": "6, 7, 11, 12, 14, 15, 17, 4, 10",
                        "needs": "plane-shear rows (deck shear, mu = %g)" % MU_DEFAULT})
    summaries = [{"eta": _f(r, "eta"), "I": _f(r, "I"), "mu_star": _f(r, "mu_star"),
                  "mu_star_err": _f(r, "mu_star_err"), "nu": _f(r, "nu"), "nu_err": _f(r, "nu_err")}
                 for r in shear]
    fits = rheology.constitutive_fits(summaries)
    figures = []
    if fits:
        fig6(shear, fits, out / "fig6_friction_dilatancy.png")
        figures.append("fig6_friction_dilatancy.png")
    if shear:
        fig7(shear, out / "fig7_mu_of_nu.png")
    grid_rows = [r for r in shear if len({_f(q, "I") for q in shear if _f(q, "eta") == _f(r, "eta")}) > 1]
    for key, ylabel, name, title, hline, ratio in () if not grid_rows else (
            ("Z", "Z", "fig11_coordination.png", "Fig. 11: coordination", None, None),
            ("eps_p", r"$\epsilon_p$", "fig12_persistence.png", "Fig. 12 h: contact persistence", 1.0, None),
            ("std_N_over_Nc", r"std(N/N$_c$)", "fig14_normal_force_std.png", "Fig. 14 b", 1.0, None),
            ("mu_star_normal", r"$\mu^*_N/\mu^*$", "fig17_normal_share.png", "Fig. 17 b: normal share",
             None, "mu_star_eq81")):
        fig_vs_eta(grid_rows, key, ylabel, out / name, title, hline, ratio)
        figures.append(name)
    if shear:
        figures.append("fig7_mu_of_nu.png")
    if shear and not grid_rows:
        waiting.append({"figures": "6, 11, 12, 14, 17", "needs": "two I at one eta"})
    for kind, figs in (("chute", "8, 9, 10"), ("ramps", "chute_ramps")):
        if not groups.get(kind):
            waiting.append({"figures": figs, "needs": f"{kind} rows"})
    if groups.get("frictionless") and shear:
        fig15(shear, groups["frictionless"], out / "fig15_frictionless.png")
        figures.append("fig15_frictionless.png")
    # fig. 4 and 10 read the profiles of the committed rheology.json and
    # analysis.json, else the atom dumps (not committed); a chute analysed
    # before analysis.json had its local law and without dumps keeps the
    # numbers (and PNG) of the last drawing, from figures/reproduction.json
    previous = out / "reproduction.json"
    previous = json.loads(previous.read_text()) if previous.is_file() else {}
    result_fig4 = None
    if groups.get("walls"):
        w = groups["walls"][0]
        b = _at(shear, _f(w, "eta"), _f(w, "I"))
        if b and all(_profiles_at_hand(camp.results / r["run_dir"]) for r in (w, b[0])):
            result_fig4 = fig4(camp.results / w["run_dir"], camp.results / b[0]["run_dir"],
                               out / "fig4_walls_profiles.png")
            figures.append("fig4_walls_profiles.png")
        elif b and previous.get("fig4"):
            result_fig4 = previous["fig4"]
            figures.append("fig4_walls_profiles.png")
            print("cohesive figures: fig. 4 kept from the last drawing (no atom dumps in results/)")
    if not shear:
        chute_cmp = None
    elif all(_chute_drawable(camp.results / r["run_dir"]) for r in groups.get("chute", [])):
        chute_cmp = chute_comparison(camp, groups, shear, out)
    else:
        chute_cmp = previous.get("chute_vs_shear")
        if chute_cmp is not None:
            print("cohesive figures: fig. 10 kept from the last drawing (no atom dumps in results/)")
    if chute_cmp is not None:
        figures.append("fig10_chute_vs_shear.png")
    chute_figs = None
    if groups.get("chute") and all(_chute_profiles_at_hand(camp.results / r["run_dir"])
                                   for r in groups["chute"]):
        chute_figs = fig8_fig9(camp, groups["chute"], out)
        figures += ["fig8_chute_profiles.png", "fig9_chute_profiles.png"]
    elif groups.get("chute") and previous.get("chute_profiles"):
        chute_figs = previous["chute_profiles"]
        figures += ["fig8_chute_profiles.png", "fig9_chute_profiles.png"]
        print("cohesive figures: figs. 8-9 kept from the last drawing (no atom dumps in results/)")
    if groups.get("ramps") and fig_ramps(camp, groups["ramps"], out / "fig_chute_ramps.png"):
        figures.append("fig_chute_ramps.png")
    checks = comparisons(groups, fits, chute_cmp, chute_figs)
    result = {"campaign": camp.name, "rows": len(rows), "fits": fits, "fig4": result_fig4,
              "alpha_fit": fit_alpha(fits), "chute_vs_shear": chute_cmp,
              "chute_profiles": chute_figs, "checks": checks, "figures": figures,
              "waiting": waiting}
    io.write_json(out / "reproduction.json", result)
    (out / "reproduction.md").write_text(markdown(checks))
    return result


def register_cli(subparsers) -> None:
    from .clitools import add_subcommand
    p = add_subcommand(subparsers, "figures", help="the paper's figures and comparison table "
                                                   "from a campaign's results",
                       jobs_help="accepted for uniformity: the figures read the committed "
                                 "tables and run nothing")
    p.add_argument("campaign", help="campaign file (TOML)")
    p.add_argument("--results", default=None)
    p.add_argument("--inputs", default=None)
    p.set_defaults(func=_cmd_figures)


def _cmd_figures(args) -> int:
    res = reproduce(args.campaign, args.results, args.inputs)
    print(markdown(res["checks"]))
    agree = sum(c["verdict"] == "agrees" for c in res["checks"])
    folder = load_campaign(args.campaign, args.results, args.inputs).root / "figures"
    print(f"{agree} of {len(res['checks'])} comparisons agree; {len(res['figures'])} figures, "
          f"reproduction.json and reproduction.md in {folder}")
    for w in res["waiting"]:
        print(f"cohesive figures: figs. {w['figures']} wait for {w['needs']}")
    return 0
