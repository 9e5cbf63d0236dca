# SPDX-License-Identifier: GPL-2.0-or-later
"""Chart 1: speed and accuracy of the integrator and of the time step.

fix gear/sphere (Gear order 3, the paper's) versus velocity Verlet (fix
nve/sphere disc) at dt = tau_c/N.

(a) Restitution of binary collisions (pair cohesive, nc 0, mu 0, head-on,
    approach speed 1): ``npairs`` pairs in one box, equal disks (d = 1) and
    unequal ones (0.8, 1.2), with the contact onset at ``nphase`` phases
    within a step (the error depends on where the onset falls between two
    steps).  Error of each pair relative to the reference (gear at the
    smallest dt, same pair); the chart shows the largest over the pairs, the
    exact e is also reported.
(b) mu* and nu of the bi-periodic shear deck (inputs/shear.in) at eta = 0 and
    30, I = 0.1, -var dtfactor N: |value - reference| with the combined
    block standard error as error bar, against the wall time per unit strain
    of the production run (production loop time / production strain).  The
    reference (gear, smallest dt) is ``ref_strain`` long.
"""

from __future__ import annotations

import math

import numpy as np

from .common import Context, fmt, fmt_pm, md_table, merge_parts, pyplot, savefig, shear_cost, tau_c, write_json

QUICK = {
    "Ns": [10, 20, 50], "N_ref": 100,
    "collision_Ns": [10, 15, 20, 30, 50, 100], "collision_ref": 200,
    "collision_h0": 1e-5, "nphase": 4,
    "etas": [0, 30], "I": 0.1, "n": 200, "h0": 1e-3, "strain": 2, "ref_strain": 4,
    "block": 0.5, "maxtransient": 8, "frames": 5,
}
FULL = {
    "Ns": [10, 15, 20, 30, 50, 100], "N_ref": 200,
    "collision_Ns": [10, 15, 20, 30, 50, 100], "collision_ref": 200,
    "collision_h0": 1e-5, "nphase": 8,
    "etas": [0, 30], "I": 0.1, "n": 800, "h0": 1e-5, "strain": 20, "ref_strain": 60,
    "block": 1.0, "maxtransient": 40, "frames": 20,
}
INTEGRATORS = ("gear", "verlet")
TOL = 0.01        # "1 % error"

COLLISION_DECK = """
units           lj
dimension       2
atom_style      sphere
atom_modify     map array
boundary        p p p
comm_modify     vel yes
newton          on
region          box block -6 6 0 {ybox} -0.5 0.5
create_box      1 box
{atoms}
set             group all density/disc {rho}
velocity        all set 0.0 0.0 0.0
{velocities}
pair_style      cohesive substep yes
pair_coeff      1 1 kn {kn} kt {kt} e {e} mu 0.0 nc 0.0 cohesion none
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
{fix}
fix             flat all enforce2d
timestep        {dt}
thermo          {nsteps}
run             {nsteps}
{prints}
"""


def collision_deck(N: int, integrator: str, h0: float, e: float, nphase: int) -> tuple[str, list]:
    """Deck with 2*nphase head-on pairs; returns (text, [(pair k, id1, id2, m1, m2)])."""
    kn = 1.0 / h0
    tc = tau_c(h0, e)
    dt = tc / N
    rho = 4.0 / math.pi          # m = 1 for d = 1
    atoms, vels, prints, pairs = [], [], [], []
    sizes = [(1.0, 1.0), (0.8, 1.2)]
    k = 0
    for d1, d2 in sizes:
        for ph in range(nphase):
            y = 3.0 * (k + 1)
            # onset at a fraction ph/nphase of a step: gap = (4 + ph/nphase) v0 dt
            gap = (4.0 + ph / nphase) * 1.0 * dt
            m1, m2 = rho * math.pi * d1 ** 2 / 4, rho * math.pi * d2 ** 2 / 4
            sep = 0.5 * (d1 + d2) + gap
            x1, x2 = -sep * m2 / (m1 + m2), sep * m1 / (m1 + m2)
            w1, w2 = m2 / (m1 + m2), -m1 / (m1 + m2)       # relative speed 1, centre of mass at rest
            i1, i2 = 2 * k + 1, 2 * k + 2
            atoms.append(f"create_atoms    1 single {x1!r} {y} 0.0\n"
                         f"create_atoms    1 single {x2!r} {y} 0.0\n"
                         f"set             atom {i1} diameter {d1}\n"
                         f"set             atom {i2} diameter {d2}")
            vels.append(f"set             atom {i1} vx {w1!r}\nset             atom {i2} vx {w2!r}")
            prints.append(f'print           "PAIR k {k} v1 $(vx[{i1}]:%.17g) v2 $(vx[{i2}]:%.17g)"')
            pairs.append((k, d1, d2))
            k += 1
    # longest contact: equal disks, m_ij = 1/2
    t_contact = math.sqrt(0.5 * (math.pi ** 2 + math.log(e) ** 2) / kn)
    nsteps = int((5.0 * dt + 1.3 * t_contact) / dt) + 10
    fix = "fix             move all gear/sphere" if integrator == "gear" else \
        "fix             move all nve/sphere disc"
    text = COLLISION_DECK.format(ybox=3.0 * (k + 1), atoms="\n".join(atoms), rho=rho,
                                 velocities="\n".join(vels), kn=kn, kt=0.5 * kn, e=e,
                                 fix=fix, dt=repr(dt), nsteps=nsteps, prints="\n".join(prints))
    return text, pairs


def run_collisions(ctx: Context, p: dict) -> dict:
    e = 0.1
    cases = [(integ, N) for integ in INTEGRATORS for N in p["collision_Ns"]]
    cases.append(("gear", p["collision_ref"]))
    if ("verlet", p["collision_ref"]) not in cases:
        cases.append(("verlet", p["collision_ref"]))
    cases = list(dict.fromkeys(cases))

    def one(case):
        integ, N = case
        text, pairs = collision_deck(N, integ, p["collision_h0"], e, p["nphase"])
        name = f"dt/collision_{integ}_N{N}"
        deck = ctx.tmp / "collisions" / f"collision_{integ}_N{N}.in"
        deck.parent.mkdir(parents=True, exist_ok=True)
        deck.write_text(text)
        run = ctx.lmp(name, deck)
        rows = []
        for line in run.stdout.splitlines():
            w = line.split()
            if w and w[0] == "PAIR":
                rows.append((int(w[2]), float(w[4]), float(w[6])))
        emeas = np.full(len(pairs), np.nan)
        for k, v1, v2 in rows:
            emeas[k] = (v2 - v1) / 1.0            # relative speed after / before (before = -1)
        res = {"integrator": integ, "N": N, "ok": run.ok, "failure": run.failure,
               "e_meas": emeas, "pairs": pairs, "wall": run.wall,
               "err_exact": emeas / e - 1.0}
        worst = float(np.nanmax(np.abs(res["err_exact"]))) if np.any(np.isfinite(emeas)) else float("nan")
        ctx.write(f"  collision {integ:6s} dt = tau_c/{N:<4d}: e = {fmt(np.nanmean(emeas), '.6f')} "
                  f"(mean of {len(pairs)} pairs), max |e/0.1 - 1| = {fmt(worst, '.2e')}"
                  + ("" if run.ok else f"  FAILED: {run.failure}"))
        return res

    results = ctx.map(one, cases, "chart dt: collisions")
    ref = next(r for r in results if r["integrator"] == "gear" and r["N"] == p["collision_ref"])
    for r in results:
        rel = r["e_meas"] / ref["e_meas"] - 1.0
        r["err_ref"] = rel
        r["err_ref_max"] = float(np.nanmax(np.abs(rel))) if np.any(np.isfinite(rel)) else float("nan")
        r["err_exact_max"] = float(np.nanmax(np.abs(r["err_exact"]))) \
            if np.any(np.isfinite(r["err_exact"])) else float("nan")
        ctx.write(f"  collision {r['integrator']:6s} dt = tau_c/{r['N']:<4d}: "
                  f"max |e/e_ref - 1| = {fmt(r['err_ref_max'], '.2e')} (reference gear tau_c/{ref['N']})")
    needed = {}
    for integ in INTEGRATORS:
        rs = sorted((r for r in results if r["integrator"] == integ and r is not ref),
                    key=lambda r: r["N"])
        # smallest N from which on every finer step stays within 1 %
        nmin = None
        for r in reversed(rs):
            if r["err_ref_max"] <= TOL:
                nmin = r["N"]
            else:
                break
        needed[integ] = nmin
        ctx.write(f"  collision: {integ} needs dt <= tau_c/{nmin} for a 1 % restitution error"
                  if nmin else f"  collision: {integ} is not within 1 % at any scanned dt")
    return {"runs": results, "reference": {"integrator": "gear", "N": p["collision_ref"]},
            "N_for_1pc": needed}


def run_shear(ctx: Context, p: dict) -> dict:
    cases = []
    for eta in p["etas"]:
        cases.append(("gear", p["N_ref"], eta, p["ref_strain"], True))
        for integ in INTEGRATORS:
            for N in p["Ns"]:
                cases.append((integ, N, eta, p["strain"], False))
        if p["N_ref"] not in p["Ns"]:
            cases.append(("verlet", p["N_ref"], eta, p["strain"], False))

    def one(case):
        integ, N, eta, strain, is_ref = case
        name = f"dt/shear_eta{eta:g}_{integ}_N{N}" + ("_ref" if is_ref else "")
        run = ctx.shear(name, eta=eta, I=p["I"], n=p["n"], h0=p["h0"], strain=strain,
                        block=p["block"], maxtransient=p["maxtransient"], frames=p["frames"],
                        integrator=integ, dtfactor=N)
        s = run.summary()
        cost = shear_cost(run)
        res = {"integrator": integ, "N": N, "eta": eta, "strain": strain, "reference": is_ref,
               "ok": run.ok and bool(s), "failure": run.failure, **cost}
        for key in ("mu_star", "mu_star_err", "nu", "nu_err", "steps", "production_steps",
                    "timestep", "time_to_steady"):
            res[key] = float(s[key]) if key in s else float("nan")
        ctx.write(f"  shear eta={eta:<4g} {integ:6s} dt = tau_c/{N:<4d}"
                  f"{' (reference)' if is_ref else ''}: mu* = {fmt_pm(res['mu_star'], res['mu_star_err'])}"
                  f"  nu = {fmt_pm(res['nu'], res['nu_err'])}  wall/strain = {fmt(res['wall_per_strain'], '.3g')} s"
                  + ("" if res["ok"] else f"  FAILED: {res['failure']}"))
        return res

    results = ctx.map(one, cases, "chart dt: shear")
    cheaper = {}
    for eta in p["etas"]:
        ref = next(r for r in results if r["eta"] == eta and r["reference"])
        for r in results:
            if r["eta"] != eta:
                continue
            for q in ("mu_star", "nu"):
                r[f"d_{q}"] = abs(r[q] - ref[q]) if not r["reference"] else float("nan")
                r[f"d_{q}_err"] = math.hypot(r[f"{q}_err"], ref[f"{q}_err"]) \
                    if not r["reference"] else float("nan")
        cheaper[eta] = _cheapest(ctx, [r for r in results if r["eta"] == eta and not r["reference"]],
                                 ref, eta)
    return {"runs": results, "cheapest_1pc_mu": cheaper}


def _cheapest(ctx: Context, runs: list[dict], ref: dict, eta) -> dict:
    """Per integrator: the largest dt from which on (all finer steps too) mu*
    is within 1 % of the reference, and its wall time per unit strain."""
    target = TOL * abs(ref["mu_star"])
    out = {}
    for integ in INTEGRATORS:
        rs = sorted((r for r in runs if r["integrator"] == integ), key=lambda r: r["N"])
        pick = None
        for r in reversed(rs):
            if r["ok"] and math.isfinite(r["d_mu_star"]) and r["d_mu_star"] <= target:
                pick = r
            else:
                break
        resolved = bool(rs) and all(r["d_mu_star_err"] <= target for r in rs if r["ok"])
        out[integ] = {"N": pick["N"] if pick else None,
                      "wall_per_strain": pick["wall_per_strain"] if pick else float("nan"),
                      "error_bars_below_1pc": resolved}
    g, v = out["gear"], out["verlet"]
    if g["N"] and v["N"]:
        winner = "gear" if g["wall_per_strain"] <= v["wall_per_strain"] else "verlet"
        ratio = max(g["wall_per_strain"], v["wall_per_strain"]) / min(g["wall_per_strain"],
                                                                     v["wall_per_strain"])
        msg = (f"{winner} is cheaper for a 1 % error in mu* at eta = {eta:g} "
               f"(gear: tau_c/{g['N']}, {fmt(g['wall_per_strain'], '.3g')} s/strain; "
               f"verlet: tau_c/{v['N']}, {fmt(v['wall_per_strain'], '.3g')} s/strain; x{ratio:.2f})")
    else:
        winner = "gear" if g["N"] else ("verlet" if v["N"] else None)
        msg = (f"1 % in mu* at eta = {eta:g}: gear {'tau_c/' + str(g['N']) if g['N'] else 'not reached'}, "
               f"verlet {'tau_c/' + str(v['N']) if v['N'] else 'not reached'}"
               + (f" -> {winner} cheaper" if winner else ""))
    if not (g["error_bars_below_1pc"] and v["error_bars_below_1pc"]):
        msg += " [statistical error bars exceed 1 %: not resolved, run longer]"
    out["cheaper"] = winner
    out["message"] = msg
    ctx.write("  " + msg)
    return out


def plot(ctx: Context, coll: dict | None, shear: dict | None, p: dict) -> list:
    plt = pyplot()
    figs = []
    if coll:
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for integ, mk in zip(INTEGRATORS, "os"):
            rs = sorted((r for r in coll["runs"] if r["integrator"] == integ
                         and not (integ == "gear" and r["N"] == p["collision_ref"])),
                        key=lambda r: r["N"])
            N = [r["N"] for r in rs]
            ax[0].loglog(N, [max(r["err_ref_max"], 1e-12) for r in rs], mk + "-", label=integ)
            ax[1].loglog(N, [max(r["err_exact_max"], 1e-12) for r in rs], mk + "-", label=integ)
        for a, t in zip(ax, ("vs reference (gear, tau_c/%d)" % p["collision_ref"], "vs exact e = 0.1")):
            a.axhline(TOL, color="grey", ls=":", lw=1)
            a.set_xlabel("N = tau_c / dt (cost per collision ~ N)")
            a.set_ylabel("max |relative error| of e over pairs")
            a.set_title("binary collision restitution, " + t, fontsize=9)
            a.legend()
        figs.append(savefig(fig, ctx.out / "dt_collision.png"))
    if shear:
        etas = sorted({r["eta"] for r in shear["runs"]})
        fig, axes = plt.subplots(2, len(etas), figsize=(5 * len(etas), 8), squeeze=False)
        for j, eta in enumerate(etas):
            for i, q in enumerate(("mu_star", "nu")):
                a = axes[i][j]
                for integ, mk in zip(INTEGRATORS, "os"):
                    rs = sorted((r for r in shear["runs"] if r["eta"] == eta and r["integrator"] == integ
                                 and not r["reference"] and r["ok"]), key=lambda r: r["N"])
                    if not rs:
                        continue
                    x = [r["wall_per_strain"] for r in rs]
                    y = [max(r[f"d_{q}"], 1e-6) for r in rs]
                    a.errorbar(x, y, yerr=[r[f"d_{q}_err"] for r in rs], fmt=mk + "-", capsize=3,
                               label=integ)
                    for r, xx, yy in zip(rs, x, y):
                        a.annotate(f"{r['N']}", (xx, yy), fontsize=7, xytext=(3, 3),
                                   textcoords="offset points")
                ref = next((r for r in shear["runs"] if r["eta"] == eta and r["reference"]), None)
                if q == "mu_star" and ref and np.isfinite(ref["mu_star"]):
                    a.axhline(TOL * ref["mu_star"], color="grey", ls=":", lw=1, label="1 % of mu*")
                a.set_xscale("log")
                a.set_yscale("log")
                a.set_xlabel("wall time per unit strain (s)")
                a.set_ylabel(f"|{q} - reference|")
                a.set_title(f"eta = {eta:g}: {'mu*' if q == 'mu_star' else 'nu'} "
                            f"(labels: tau_c/dt; ref gear tau_c/{p['N_ref']})", fontsize=9)
                a.legend(fontsize=8)
        figs.append(savefig(fig, ctx.out / "dt_shear.png"))
    return figs


def run(ctx: Context, p: dict, parts: set[str]) -> dict:
    coll = run_collisions(ctx, p) if "collision" in parts else None
    shear = run_shear(ctx, p) if "shear" in parts else None
    figs = plot(ctx, coll, shear, p)
    result = {"params": p, "collision": coll, "shear": shear, "figures": [f.name for f in figs],
              "mode": "quick" if ctx.quick else "full"}
    merge_parts(ctx.out / "dt.json", result, ("collision", "shear"), parts, result["mode"])
    write_json(ctx.out / "dt.json", result)
    return result


def summary_md(res: dict) -> str:
    out = ["## 1. Integrator and time step", ""]
    coll = res.get("collision")
    if coll:
        Ns = sorted({r["N"] for r in coll["runs"]})
        rows = []
        for integ in INTEGRATORS:
            row = [f"{integ}"]
            for N in Ns:
                r = next((r for r in coll["runs"] if r["integrator"] == integ and r["N"] == N), None)
                row.append(fmt(r["err_ref_max"], ".1e") if r else "")
            rows.append(row)
        out += ["Restitution, max |e/e_ref − 1| over the pairs (ref: gear, τ_c/"
                f"{coll['reference']['N']}), columns N = τ_c/dt:", "",
                md_table(["integrator"] + [str(N) for N in Ns], rows), ""]
        out += ["N for 1 %: " + ", ".join(f"{k} τ_c/{v}" if v else f"{k} not reached"
                                          for k, v in coll["N_for_1pc"].items()), ""]
    shear = res.get("shear")
    if shear:
        rows = []
        for r in sorted(shear["runs"], key=lambda r: (r["eta"], r["integrator"], r["N"])):
            rows.append([fmt(r["eta"], "g"), r["integrator"] + (" (ref)" if r["reference"] else ""),
                         str(r["N"]), fmt(r["strain"], "g"), fmt_pm(r["mu_star"], r["mu_star_err"]),
                         fmt_pm(r["nu"], r["nu_err"]), fmt(r.get("d_mu_star"), ".4f"),
                         fmt(r["wall_per_strain"], ".3g")])
        out += ["Shear deck (I = 0.1):", "",
                md_table(["η", "integrator", "τ_c/dt", "strain", "μ*", "ν", "Δμ* (abs)",
                          "wall s / strain"], rows), ""]
        for eta, c in shear["cheapest_1pc_mu"].items():
            out.append(f"- {c['message']}")
        out.append("")
    return "\n".join(out)
