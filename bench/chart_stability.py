# SPDX-License-Identifier: GPL-2.0-or-later
"""Chart 4: stability map, pressure-control gain, localisation.

(a) Stability: per integrator (gear/sphere, nve/sphere disc) and eta, the
    largest dt/tau_c for which a short bi-periodic shear run continued from a
    dense steady state (bench/decks/prepare.in, then continue.in) stays
    stable, found by bisection (geometric) over dt/tau_c.  A run is unstable
    if LAMMPS fails (any ERROR, lost atoms, timeout), if a thermo value is not
    finite, if the atom count changes, if the largest kinetic energy per grain
    exceeds ``ke_factor`` times that of the run at the smallest dt (energy
    blow-up; that run itself: times its initial value), or if the largest
    deflection max(N_e/k_n) exceeds ``h_limit`` = max(0.05 d, 5 h*(eta))
    (h*(eta) of eq. (4.4): in the soft quick-mode cells the cohesive contacts
    themselves are deflected by a few h*, so a fixed 0.05 d would flag stable
    runs).  The result depends on the length of the runs (``strain``).
(b) Pressure-control gain g_p/sqrt(m k_n) = gpratio: from a dense state, H
    is raised by ``dilate`` (affine, change_box) and the run continues with
    fix shear/dilate; a control run (gpratio 1, no dilation) gives the
    reference height H_control and its noise.  From the thermo (ly every few
    steps): the time to relax to half the initial perturbation, the time of
    first entry into the band max(10 % of it, 2 sigma of the noise), the
    undershoot below H_control after that (in units of the perturbation) and
    the number of crossings of H_control outside the band (oscillation), in
    tau_c and strain units (see :func:`step_response`).
(c) Localisation at high eta: the shear deck at eta in ``etas``; from the
    production atom dump, per frame, the mean v_x in layers of ~1 d across
    the cell, a straight-line fit, and the homogeneity indicator
    D = rms(v_layer - fit)/(gdot H) (0 for a linear profile; a shear band
    with a plug gives D ~ 0.1 or more) averaged over the frames, and the
    largest local shear rate over the imposed one.
"""

from __future__ import annotations

import math

import numpy as np

from .common import (Context, fmt, fmt_pm, h_star_eq44, md_table, merge_parts, pyplot, read_dump, savefig,
                     tau_c, write_json)

QUICK = {
    "stability": {"n": 200, "h0": 1e-4, "etas": [0, 50], "I": 0.1, "strain": 0.3,
                  "x_lo": 0.02, "x_hi": 0.5, "iters": 4, "ke_factor": 10.0, "h_fixed": 0.05,
                  "prep_strain": 0.5},
    "gp": {"n": 200, "h0": 1e-3, "eta": 0, "I": 0.1, "gpratios": [0.01, 0.1, 1, 10, 100],
           "dilate": 1.05, "strain": 1.0, "samples": 400, "prep_strain": 0.5},
    "localisation": {"n": 200, "h0": 1e-4, "etas": [0, 50, 100], "I": 0.1, "strain": 1,
                     "block": 0.5, "maxtransient": 6, "frames": 20},
}
FULL = {
    "stability": {"n": 800, "h0": 1e-5, "etas": [0, 50], "I": 0.1, "strain": 2.0,
                  "x_lo": 0.02, "x_hi": 0.5, "iters": 7, "ke_factor": 10.0, "h_fixed": 0.05,
                  "prep_strain": 2.0},
    "gp": {"n": 800, "h0": 1e-5, "eta": 0, "I": 0.1,
           "gpratios": [0.01, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100],
           "dilate": 1.02, "strain": 5.0, "samples": 1000, "prep_strain": 2.0},
    "localisation": {"n": 800, "h0": 1e-5, "etas": [0, 30, 50, 70, 100], "I": 0.1, "strain": 20,
                     "block": 1.0, "maxtransient": 40, "frames": 100},
}
INTEGRATORS = ("gear", "verlet")


# ---------------------------------------------------------------- (a) stability

def judge(run, n: int, ke_factor: float, h_limit: float, ke_ref: float | None = None
          ) -> tuple[bool, str, dict]:
    """Stable? reason, and the maxima seen in the thermo.  The kinetic energy
    criterion compares the largest kinetic energy per grain of the run with
    ``ke_ref`` (that of the run at the smallest dt; the prepared states are
    not always fully steady), or with the initial one when ``ke_ref`` is None."""
    info = {"ke_ratio": float("nan"), "h_max": float("nan"), "ke_max": float("nan")}
    if not run.ok:
        return False, run.failure or "LAMMPS failed", info
    blocks = run.thermo
    if not blocks:
        return False, "no thermo output", info
    th = blocks[-1]
    cols = [c for c in th if c != "Step"]
    if any(not np.all(np.isfinite(th[c])) for c in cols):
        return False, "non-finite thermo value", info
    ke = th["KinEng"]
    info["ke_max"] = float(np.max(ke))
    base = ke_ref if ke_ref else max(float(ke[0]), 1e-300)
    info["ke_ratio"] = info["ke_max"] / base
    info["h_max"] = float(np.max(th["v_maxh"]))
    if np.any(th["Atoms"] != n):
        return False, "atoms lost", info
    if "Fix halt condition" in run.stdout:
        return False, "halted: max deflection above the limit", info
    if info["ke_ratio"] > ke_factor:
        return False, f"kinetic energy x{info['ke_ratio']:.3g} of the {'reference' if ke_ref else 'initial'}", info
    if info["h_max"] > h_limit:
        return False, f"max deflection {info['h_max']:.3g} d > {h_limit:.3g} d", info
    return True, "", info


def stability(ctx: Context, p: dict) -> dict:
    tc = tau_c(p["h0"])
    states = {eta: ctx.prepare(p["n"], p["h0"], eta, p["I"], strain=p["prep_strain"])
              for eta in p["etas"]}
    for eta, st in states.items():
        ctx.write(f"  stability: prepared n={p['n']} h0={p['h0']:g} eta={eta:g} "
                  f"({'ok' if st['ok'] else 'FAILED: ' + st['failure']}, {st['wall']:.1f} s)")
    tasks = [(integ, eta) for eta in p["etas"] for integ in INTEGRATORS]
    bar = ctx.bar(len(tasks) * (p["iters"] + 2), "chart stability: bisection")

    def test(integ, eta, x, tag, ke_ref=None):
        h_limit = max(p["h_fixed"], 5.0 * h_star_eq44(eta, p["h0"]))
        dt = x * tc
        steps = max(20, int(round(p["strain"] / (p["I"] * dt))))
        thevery = max(1, steps // 100)
        st = states[eta]
        run = ctx.cont(f"stability/eta{eta:g}_{integ}_{tag}", st["data"], route="project",
                       integrator=integ, h0=p["h0"], eta=eta, I=p["I"], dtfactor=repr(1.0 / x),
                       steps=steps, thevery=thevery, monitor="yes",
                       hlimit=h_limit)
        ok, why, info = judge(run, p["n"], p["ke_factor"], h_limit, ke_ref)
        bar.update(1)
        ctx.write(f"  stability eta={eta:<4g} {integ:6s} dt = {x:.4f} tau_c (tau_c/{1 / x:.1f}): "
                  f"{'stable' if ok else 'UNSTABLE (' + why + ')'}"
                  f"  max h = {fmt(info['h_max'], '.3g')} d, KE x{fmt(info['ke_ratio'], '.3g')}")
        return {"x": x, "stable": ok, "reason": why, "steps": steps, "h_limit": h_limit, **info}

    def bisect(task):
        integ, eta = task
        if not states[eta]["ok"]:
            bar.update(p["iters"] + 2)
            return {"integrator": integ, "eta": eta, "x_max": float("nan"), "tests": [],
                    "note": "preparation failed"}
        tests = []
        lo, hi = p["x_lo"], p["x_hi"]
        t = test(integ, eta, lo, "lo")
        tests.append(t)
        if not t["stable"]:
            bar.update(p["iters"] + 1)
            return {"integrator": integ, "eta": eta, "x_max": float("nan"), "bound": "below",
                    "x_lo": lo, "tests": tests, "note": f"unstable already at dt = {lo} tau_c"}
        ke_ref = t["ke_max"]
        t = test(integ, eta, hi, "hi", ke_ref)
        tests.append(t)
        if t["stable"]:
            bar.update(p["iters"])
            return {"integrator": integ, "eta": eta, "x_max": hi, "bound": "above", "tests": tests,
                    "note": f"stable up to the largest tested dt = {hi} tau_c"}
        for k in range(p["iters"]):
            mid = math.sqrt(lo * hi)
            t = test(integ, eta, mid, f"b{k}", ke_ref)
            tests.append(t)
            if t["stable"]:
                lo = mid
            else:
                hi = mid
        return {"integrator": integ, "eta": eta, "x_max": lo, "x_unstable": hi, "tests": tests,
                "note": f"stable at {lo:.4f}, unstable at {hi:.4f} tau_c"}

    # each bisection is sequential; the (integrator, eta) pairs are independent
    results = []
    if ctx.jobs > 1:
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(max_workers=ctx.jobs) as pool:
            results = list(pool.map(bisect, tasks))
    else:
        results = [bisect(t) for t in tasks]
    bar.close()
    for r in results:
        ctx.write(f"  stability limit eta={r['eta']:<4g} {r['integrator']:6s}: dt/tau_c <= "
                  f"{fmt(r['x_max'], '.4f')}  ({r['note']})")
    return {"params": p, "tau_c": tc, "results": results}


# ---------------------------------------------------------------- (b) gp

def join_thermo(blocks: list[dict]) -> dict:
    """Thermo of consecutive runs as one series (the first row of a run
    repeats the last of the previous one)."""
    out = {k: np.asarray(v) for k, v in blocks[0].items()}
    for b in blocks[1:]:
        for k in out:
            out[k] = np.concatenate([out[k], np.asarray(b[k])[1:]])
    return out


def step_response(t: np.ndarray, H: np.ndarray, H_ref: float, noise: float) -> dict:
    """Metrics of the relaxation of H(t) after an upward step of H.

    ``H_ref``, ``noise``: mean and standard deviation of H in the unperturbed
    control run.  dev = H - H_ref, A0 = dev(0).  t_half: first time dev <=
    A0/2; t_conv: first time |dev| <= band = max(0.1 A0, 2 noise);
    undershoot: largest -dev/A0 within [t_conv, t_conv + 4 t_half] (after
    the first entry into the band: the overshoot of the control); crossings:
    sign changes of dev outside the band in the same window (oscillation)."""
    dev = H - H_ref
    A0 = float(dev[0])
    band = max(0.1 * abs(A0), 2.0 * noise)
    out = {"H_ref": H_ref, "noise": noise, "A0": A0, "band": band,
           "noise_over_A0": noise / abs(A0) if A0 else float("nan"),
           "t_half": float("nan"), "t_conv": float("nan"), "undershoot": float("nan"),
           "crossings": 0, "note": ""}
    if not A0 > 2.0 * noise:
        out["note"] = "perturbation within the noise"
        return out
    half = np.flatnonzero(dev <= 0.5 * A0)
    if half.size == 0:
        out["note"] = "not relaxed to half the perturbation within the run"
        return out
    out["t_half"] = float(t[half[0]] - t[0])
    conv = np.flatnonzero(np.abs(dev) <= band)
    if conv.size == 0:
        out["note"] = "not converged within the run"
        return out
    k0 = conv[0]
    out["t_conv"] = float(t[k0] - t[0])
    window = (t >= t[k0]) & (t <= t[k0] + 4.0 * max(out["t_half"], t[1] - t[0]))
    out["undershoot"] = float(max(0.0, -np.min(dev[window])) / A0)
    sgn = np.where(dev[window] > band, 1, np.where(dev[window] < -band, -1, 0))
    sgn = sgn[sgn != 0]
    out["crossings"] = int(np.count_nonzero(np.diff(sgn) != 0)) if sgn.size else 0
    return out


def gp_scan(ctx: Context, p: dict) -> dict:
    tc = tau_c(p["h0"])
    st = ctx.prepare(p["n"], p["h0"], p["eta"], p["I"], strain=p["prep_strain"])
    ctx.write(f"  gp: prepared n={p['n']} h0={p['h0']:g} eta={p['eta']:g} "
              f"({'ok' if st['ok'] else 'FAILED: ' + st['failure']}, {st['wall']:.1f} s)")
    dt = tc / 50
    steps = int(round(p["strain"] / (p["I"] * dt)))
    thevery = max(1, steps // p["samples"])

    def go(g, dilate, tag):
        return ctx.cont(f"gp/{tag}", st["data"], route="project", integrator="gear",
                        h0=p["h0"], eta=p["eta"], I=p["I"], dtfactor=50, gpratio=g,
                        dilate=dilate, steps=steps, thevery=thevery, fine=min(steps // 2, 10 * thevery))

    control = {"ok": False}
    if st["ok"]:
        run = go(1.0, 1.0, "control")
        if run.ok and run.thermo:
            th = join_thermo(run.thermo)
            control = {"ok": True, "H_ref": float(np.mean(th["Ly"])), "noise": float(np.std(th["Ly"])),
                       "t": th["v_time"], "H": th["Ly"]}
            ctx.write(f"  gp control (ratio 1, no dilation): H = {control['H_ref']:.4f} "
                      f"+/- {control['noise']:.4f} (std over the run)")
        else:
            control["failure"] = run.failure

    def one(g):
        res = {"gpratio": g, "ok": False}
        if not control["ok"]:
            res["failure"] = "preparation or control run failed"
            return res
        run = go(g, p["dilate"], f"gp{g:g}")
        res["failure"] = run.failure
        blocks = run.thermo
        if run.ok and blocks:
            th = join_thermo(blocks)
            t, H = th["v_time"], th["Ly"]
            m = step_response(t, H, control["H_ref"], control["noise"])
            res.update(m, ok=True, t=t, H=H, P=th["v_Pcell"],
                       t_conv_strain=m["t_conv"] * p["I"], t_conv_tauc=m["t_conv"] / tc,
                       t_half_strain=m["t_half"] * p["I"], t_half_tauc=m["t_half"] / tc)
        ctx.write(f"  gp ratio {g:<6g}: " + (
            f"half relaxed after {fmt(res.get('t_half_tauc'), '.3g')} tau_c, within the band after "
            f"{fmt(res.get('t_conv_tauc'), '.3g')} tau_c (strain {fmt(res.get('t_conv_strain'), '.3g')}), "
            f"undershoot {fmt(res.get('undershoot'), '.2f')} x dH0, crossings {res.get('crossings')}"
            f"{'; ' + res['note'] if res.get('note') else ''}"
            if res["ok"] else f"FAILED: {res['failure']}"))
        return res

    runs = ctx.map(one, p["gpratios"], "chart gp")
    return {"params": p, "tau_c": tc, "steps": steps, "control": control, "runs": runs}


# ---------------------------------------------------------------- (c) localisation

def velocity_profiles(run_dir, gdot: float) -> dict:
    """Per-frame layer profiles of v_x and the homogeneity indicator."""
    frames = read_dump(run_dir / "dump.atoms.lammpstrj")
    if not frames:
        return {}
    from cohesive.rheology import homogeneity_frame
    D, rate_max, profiles = [], [], []
    nb0 = None
    for f in frames:
        box = f["box"]
        nb0 = nb0 or max(4, int(round(box["ly"])))
        d, r, prof, _, _ = homogeneity_frame(f["y"], f["vx"], box["ylo"], box["ly"], gdot, nb0)
        D.append(d)
        rate_max.append(r)
        profiles.append(prof)
    prof = np.array(profiles)
    return {"D": float(np.mean(D)), "D_err": float(np.std(D, ddof=1) / math.sqrt(len(D))) if len(D) > 1
            else float("nan"), "rate_max": float(np.mean(rate_max)), "frames": len(frames),
            "layers": nb0, "profile_mean": prof.mean(axis=0), "profile_last": prof[-1],
            "y": (np.arange(nb0) + 0.5) / nb0}


def localisation(ctx: Context, p: dict) -> dict:
    def one(eta):
        name = f"localisation/eta{eta:g}"
        r = ctx.shear(name, eta=eta, I=p["I"], n=p["n"], h0=p["h0"], strain=p["strain"],
                      block=p["block"], maxtransient=p["maxtransient"], frames=p["frames"])
        s = r.summary()
        res = {"eta": eta, "ok": r.ok and bool(s), "failure": r.failure}
        for key in ("mu_star", "mu_star_err", "nu", "nu_err"):
            res[key] = float(s[key]) if key in s else float("nan")
        if res["ok"]:
            res.update(velocity_profiles(r.workdir, p["I"]))
        ctx.write(f"  localisation eta={eta:<4g}: D = rms(v - linear)/(gdot H) = "
                  f"{fmt_pm(res.get('D'), res.get('D_err'), '.3f')}, max local rate/gdot = "
                  f"{fmt(res.get('rate_max'), '.2f')}, mu* = {fmt_pm(res['mu_star'], res['mu_star_err'])}"
                  + ("" if res["ok"] else f"  FAILED: {res['failure']}"))
        return res

    runs = ctx.map(one, p["etas"], "chart localisation")
    return {"params": p, "runs": runs}


# ---------------------------------------------------------------- plots, driver

def plot(ctx: Context, res: dict) -> list:
    plt = pyplot()
    figs = []
    stab = res.get("stability")
    if stab:
        fig, ax = plt.subplots(figsize=(6, 4))
        etas = stab["params"]["etas"]
        for j, integ in enumerate(INTEGRATORS):
            xs, ys, marks = [], [], []
            for r in stab["results"]:
                if r["integrator"] != integ:
                    continue
                xs.append(etas.index(r["eta"]) + (j - 0.5) * 0.2)
                ys.append(r["x_max"] if np.isfinite(r["x_max"]) else stab["params"]["x_lo"])
                marks.append(r.get("bound", ""))
            ax.bar(xs, ys, width=0.2, label=integ)
            for x, y, m in zip(xs, ys, marks):
                if m:
                    ax.annotate(">=" if m == "above" else "<", (x, y), ha="center", fontsize=8)
        ax.set_xticks(range(len(etas)))
        ax.set_xticklabels([f"eta = {e:g}" for e in etas])
        ax.axhline(1 / 50, color="grey", ls=":", lw=1, label="paper: tau_c/50")
        ax.set_yscale("log")
        ax.set_ylabel("largest stable dt / tau_c")
        ax.set_title(f"stability, n = {stab['params']['n']}, h0 = {stab['params']['h0']:g}, "
                     f"runs of strain {stab['params']['strain']}", fontsize=9)
        ax.legend(fontsize=8)
        figs.append(savefig(fig, ctx.out / "stability.png"))
    gp = res.get("gp")
    if gp:
        fig, ax = plt.subplots(1, 3, figsize=(14, 4))
        tc = gp["tau_c"]
        ctl = gp.get("control", {})
        if ctl.get("ok"):
            ax[0].plot(np.asarray(ctl["t"]) / tc, (np.asarray(ctl["H"]) - ctl["H_ref"]) / ctl["H_ref"],
                       color="grey", lw=0.8, label="control (no step)")
        for r in gp["runs"]:
            if r.get("ok"):
                ax[0].plot(np.asarray(r["t"]) / tc, (np.asarray(r["H"]) - r["H_ref"]) / r["H_ref"],
                           lw=1, label=f"gp ratio {r['gpratio']:g}")
        ax[0].set_xscale("symlog", linthresh=1.0)
        ax[0].set_xlabel("time after the step / tau_c")
        ax[0].set_ylabel("(H - H_control) / H_control")
        ax[0].set_title(f"height after a {100 * (gp['params']['dilate'] - 1):.0f} % dilation", fontsize=9)
        ax[0].legend(fontsize=7)
        ok = [r for r in gp["runs"] if r.get("ok")]
        g = [r["gpratio"] for r in ok]
        ax[1].semilogx(g, [r.get("undershoot", np.nan) for r in ok], "o-", label="undershoot / dH0")
        ax[1].semilogx(g, [r.get("crossings", np.nan) for r in ok], "s-", label="crossings of H_control")
        if ok:
            ax[1].axhline(ok[0]["noise_over_A0"], color="grey", ls=":", lw=1, label="noise / dH0")
        ax[1].set_xlabel("gp / sqrt(m kn)")
        ax[1].legend(fontsize=8)
        ax[2].loglog(g, [r.get("t_half_tauc", np.nan) for r in ok], "o-", label="half relaxed")
        ax[2].loglog(g, [r.get("t_conv_tauc", np.nan) for r in ok], "s-", label="within the band")
        ax[2].set_xlabel("gp / sqrt(m kn)")
        ax[2].set_ylabel("time / tau_c (missing: not within the run)")
        ax[2].legend(fontsize=8)
        fail = [r["gpratio"] for r in gp["runs"] if not r.get("ok")]
        if fail:
            ax[1].set_title("failed: gp ratio " + ", ".join(f"{x:g}" for x in fail), fontsize=8)
        figs.append(savefig(fig, ctx.out / "gp.png"))
    loc = res.get("localisation")
    if loc:
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        ok = [r for r in loc["runs"] if r.get("ok") and "y" in r]
        for r in ok:
            line, = ax[0].plot(r["profile_mean"], r["y"], "-", label=f"eta = {r['eta']:g} (mean)")
            ax[0].plot(r["profile_last"], r["y"], ":", color=line.get_color(), lw=1)
        ax[0].plot([-0.5, 0.5], [0, 1], "k--", lw=0.8, label="homogeneous")
        ax[0].set_xlabel("(v_x - <v_x>) / (gdot H)")
        ax[0].set_ylabel("y / H")
        ax[0].set_title("velocity profiles (dotted: last frame)", fontsize=9)
        ax[0].legend(fontsize=7)
        ax[1].errorbar([r["eta"] for r in ok], [r["D"] for r in ok], yerr=[r["D_err"] for r in ok],
                       fmt="o-", capsize=3, label="D = rms(v - fit)/(gdot H)")
        ax[1].set_xlabel("eta")
        ax[1].set_ylabel("homogeneity indicator D")
        ax2 = ax[1].twinx()
        ax2.plot([r["eta"] for r in ok], [r["rate_max"] for r in ok], "s:", color="C1")
        ax2.set_ylabel("max local rate / gdot", color="C1")
        ax[1].legend(fontsize=8)
        figs.append(savefig(fig, ctx.out / "localisation.png"))
    return figs


def run(ctx: Context, p: dict, parts: set[str]) -> dict:
    res = {}
    if "stability" in parts:
        res["stability"] = stability(ctx, p["stability"])
    if "gp" in parts:
        res["gp"] = gp_scan(ctx, p["gp"])
    if "localisation" in parts:
        res["localisation"] = localisation(ctx, p["localisation"])
    figs = plot(ctx, res)
    res["figures"] = [f.name for f in figs]
    res["mode"] = "quick" if ctx.quick else "full"
    merge_parts(ctx.out / "stability.json", res, ("stability", "gp", "localisation"), parts, res["mode"])
    write_json(ctx.out / "stability.json", res)
    return res


def summary_md(res: dict) -> str:
    out = ["## 4. Stability, pressure control, localisation", ""]
    stab = res.get("stability")
    if stab:
        rows = [[r["integrator"], fmt(r["eta"], "g"), fmt(r["x_max"], ".4f"),
                 fmt(r.get("x_unstable"), ".4f"), r["note"]] for r in stab["results"]]
        p = stab["params"]
        out += [f"Largest stable dt/τ_c (n = {p['n']}, h0 = {p['h0']:g}, runs of strain {p['strain']}):", "",
                md_table(["integrator", "η", "stable dt/τ_c", "unstable dt/τ_c", "note"], rows), ""]
    gp = res.get("gp")
    if gp:
        rows = [[fmt(r["gpratio"], "g"), fmt(r.get("t_half_tauc"), ".3g"), fmt(r.get("t_conv_tauc"), ".3g"),
                 fmt(r.get("t_conv_strain"), ".3g"), fmt(r.get("undershoot"), ".2f"), str(r.get("crossings", "—")),
                 ("ok" if r.get("ok") else "failed: " + str(r.get("failure"))) + (
                     f" ({r['note']})" if r.get("note") else "")] for r in gp["runs"]]
        ctl = gp.get("control") or {}
        out += [f"Height control after a {100 * (gp['params']['dilate'] - 1):.0f} % dilation "
                f"(n = {gp['params']['n']}, h0 = {gp['params']['h0']:g}; control run H = "
                f"{fmt(ctl.get('H_ref'), '.4f')} ± {fmt(ctl.get('noise'), '.4f')} std):", "",
                md_table(["g_p/√(m k_n)", "τ_c to half", "τ_c to band", "strain to band",
                          "undershoot/ΔH0", "crossings", "run"], rows), ""]
    loc = res.get("localisation")
    if loc:
        rows = [[fmt(r["eta"], "g"), fmt_pm(r.get("D"), r.get("D_err"), ".3f"), fmt(r.get("rate_max"), ".2f"),
                 fmt_pm(r["mu_star"], r["mu_star_err"])] for r in loc["runs"]]
        out += ["Localisation (velocity profile):", "",
                md_table(["η", "D = rms(v − linear)/(γ̇H)", "max local rate/γ̇", "μ*"], rows), ""]
    return "\n".join(out)
