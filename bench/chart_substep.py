# SPDX-License-Identifier: GPL-2.0-or-later
"""Chart 6: the sub-step contact time of pair cohesive, decided by data.

(flow) The shear deck (gear, n = 800, h0 = 1e-5) with ``-var substep yes``
       (the force of a step in which a contact begins or ends weighted by the
       fraction phi of the step in contact, docs/pair_cohesive.md) and
       ``-var substep no`` (the paper's law, sampled once per step), at
       eta = 0, 30, 70, I = 0.01, 0.1 and dt = tau_c/50, tau_c/20: mu*, nu, Z
       with their block errors and the cost per unit strain of each run (wall
       time of the production loop, its pair section, and atom-steps per
       strain, n/(I dt), which does not depend on the machine's load).
(cost) The per-step cost of the model from a prepared dense state (n = 800,
       h0 = 1e-5, I = 0.1, eta = 0 and 70; bench/decks/continue.in): substep
       no, substep yes (per-pair reach bound, the default) and substep yes
       reach global (the bound of earlier versions), interleaved repeat by
       repeat, loop and pair-section time per atom-step and the paired ratios.
(h0)   eta = 30, I = 0.1: mu*, nu at h0 = 1e-4, 1e-5, 1e-6 for dt = tau_c/50
       and tau_c/100, with and without the sub-step model: does the
       h0-dependence of cohesive flows (chart 2) move with the numerics?

Both parts are one list of runs, ordered so that the cheap, decisive ones
come first (I = 0.1, then eta = 0 and 70 at I = 0.01, h0 = 1e-6 last); the
run shared by both parts (eta = 30, I = 0.1, h0 = 1e-5, tau_c/50) runs once.
``substep.json`` is rewritten after every run, so a driver stopped early
keeps what was measured; with ``--reuse`` the runs it records (same
parameters, ended well) are taken from it and not run again, so a later
session on another machine completes the grid from the committed JSON.
"""

from __future__ import annotations

import json
import math
import threading

import numpy as np

from .common import Context, fmt, fmt_pm, md_table, pyplot, savefig, shear_cost, write_json

QUICK = {"n": 200, "h0": 1e-4, "strain": 1, "block": 0.5, "maxtransient": 6, "frames": 2,
         "etas": [0, 30], "Is": [0.1], "dtfactors": [20], "substeps": ["yes", "no"],
         "h0_eta": 30, "h0_I": 0.1, "h0s": [1e-3, 1e-4], "h0_dtfactors": [20], "h0_substeps": ["yes", "no"],
         "cost_etas": [0], "cost_steps": 500, "cost_repeats": 2, "cost_prep_strain": 0.5}
FULL = {"n": 800, "h0": 1e-5, "strain": 10, "block": 1.0, "maxtransient": 40, "frames": 10,
        "etas": [0, 30, 70], "Is": [0.1, 0.01], "dtfactors": [50, 20], "substeps": ["yes", "no"],
        "h0_eta": 30, "h0_I": 0.1, "h0s": [1e-4, 1e-5, 1e-6], "h0_dtfactors": [50, 100],
        "h0_substeps": ["yes", "no"],
        "cost_etas": [0, 70], "cost_steps": 20000, "cost_repeats": 5, "cost_prep_strain": 2.0}

COST_VARIANTS = [("no", "pair"), ("yes", "pair"), ("yes", "global")]

KEYS = ("mu_star", "mu_star_err", "nu", "nu_err", "Z", "Z_err", "timestep", "strain", "time_to_steady")


def _priority(case: tuple) -> tuple:
    """Order of the runs, by their steps per unit strain within each group:
    I = 0.1 (h0 >= 1e-5) first; then the cheaper half of I = 0.01 at eta != 30
    and of h0 = 1e-6 (tau_c/20 and tau_c/50 respectively); then the rest of
    both; I = 0.01 at eta = 30 last.  A case is (eta, I, h0, dtfactor, substep)."""
    eta, I, h0, dtf, _ = case
    cost = dtf / (I * math.sqrt(h0 / 1e-5))          # steps per strain, relative
    if I >= 0.1 and h0 >= 1e-5:
        group = 0
    elif I < 0.1 and eta == 30:
        group = 3
    else:
        group = 1 if cost <= 2000 else 2
    return (group, cost, eta)


def cases_of(p: dict, parts) -> list[tuple]:
    cases = set()
    if "flow" in parts:
        for eta in p["etas"]:
            for I in p["Is"]:
                for dtf in p["dtfactors"]:
                    for sub in p["substeps"]:
                        cases.add((eta, I, p["h0"], dtf, sub))
    if "h0" in parts:
        for h0 in p["h0s"]:
            for dtf in p["h0_dtfactors"]:
                for sub in p["h0_substeps"]:
                    cases.add((p["h0_eta"], p["h0_I"], h0, dtf, sub))
    return sorted(cases, key=_priority)


def run_cost(ctx: Context, p: dict) -> dict:
    """Per-step cost of substep no / yes (reach pair) / yes (reach global) from
    a prepared dense state, one run at a time, the variants taking turns."""
    runs, ratios = [], []
    for eta in p["cost_etas"]:
        st = ctx.prepare(p["n"], p["h0"], eta, 0.1, strain=p["cost_prep_strain"])
        if not st["ok"]:
            runs.append({"eta": eta, "ok": False, "failure": st["failure"]})
            continue
        for rep in range(p["cost_repeats"]):
            this = {}
            for sub, reach in COST_VARIANTS:
                r = ctx.cont(f"substep/cost_eta{eta:g}_{sub}_{reach}_r{rep}", st["data"], route="project",
                             h0=p["h0"], eta=eta, I=0.1, substep=sub, reach=reach,
                             steps=p["cost_steps"], warmup=200, thevery=p["cost_steps"])
                loop = r.loops[-1] if r.ok and r.loops else {}
                atoms_steps = loop.get("atoms", 0) * loop.get("steps", 0)
                # CPU time = loop time x the fraction of it the process ran: the
                # machine is shared, and the loop time counts the waits too
                cpu = loop.get("cpu", float("nan"))
                res = {"eta": eta, "substep": sub, "reach": reach, "repeat": rep, "ok": bool(loop),
                       "failure": r.failure, "cpu": cpu,
                       "loop_ns_per_atom_step": 1e9 * loop["time"] / atoms_steps if loop else float("nan"),
                       "cpu_ns_per_atom_step": 1e9 * loop["time"] * cpu / atoms_steps if loop else float("nan"),
                       "pair_ns_per_atom_step": (1e9 * loop["sections"].get("Pair", float("nan")) * cpu
                                                 / atoms_steps if loop else float("nan"))}
                runs.append(res)
                this[(sub, reach)] = res
            base = this.get(("no", "pair"))
            for key, res in this.items():
                if key == ("no", "pair") or not (base and base["ok"] and res["ok"]):
                    continue
                ratios.append({"eta": eta, "substep": key[0], "reach": key[1], "repeat": rep,
                               "loop": res["loop_ns_per_atom_step"] / base["loop_ns_per_atom_step"],
                               "cpu": res["cpu_ns_per_atom_step"] / base["cpu_ns_per_atom_step"],
                               "pair": res["pair_ns_per_atom_step"] / base["pair_ns_per_atom_step"]})
    table = []
    for eta in p["cost_etas"]:
        for sub, reach in COST_VARIANTS:
            rs = [r for r in runs if r.get("eta") == eta and r.get("substep") == sub
                  and r.get("reach") == reach and r["ok"]]
            if not rs:
                continue
            rr = [x for x in ratios if x["eta"] == eta and x["substep"] == sub and x["reach"] == reach]
            row = {"eta": eta, "substep": sub, "reach": reach,
                   "loop_best": min(r["loop_ns_per_atom_step"] for r in rs),
                   "cpu_best": min(r["cpu_ns_per_atom_step"] for r in rs),
                   "pair_best": min(r["pair_ns_per_atom_step"] for r in rs),
                   "loop_ratio_median": float(np.median([x["loop"] for x in rr])) if rr else float("nan"),
                   "cpu_ratio_median": float(np.median([x["cpu"] for x in rr])) if rr else float("nan"),
                   "pair_ratio_median": float(np.median([x["pair"] for x in rr])) if rr else float("nan")}
            table.append(row)
            ctx.write(f"  cost eta={eta:g} substep {sub} reach {reach}: CPU {row['cpu_best']:.3g} ns "
                      f"(loop {row['loop_best']:.3g} ns), pair CPU {row['pair_best']:.3g} ns per atom-step "
                      f"(best of {len(rs)}); paired median / substep no: CPU "
                      f"{fmt(row['cpu_ratio_median'], '.3f')}, loop {fmt(row['loop_ratio_median'], '.3f')}, "
                      f"pair {fmt(row['pair_ratio_median'], '.3f')}")
    return {"runs": runs, "ratios": ratios, "table": table}


def case_of(r: dict) -> tuple:
    return (r["eta"], r["I"], r["h0"], r["dtfactor"], r["substep"])


def earlier(ctx: Context, p: dict) -> dict:
    """The substep.json of an earlier driver run in the same folder, if its
    parameters are these: {"runs": {case: run that ended well}, "parts", "cost"}."""
    try:
        old = json.loads((ctx.out / "substep.json").read_text())
    except (OSError, json.JSONDecodeError):
        return {"runs": {}, "parts": [], "cost": None}
    if old.get("params") != json.loads(json.dumps(p)):
        return {"runs": {}, "parts": [], "cost": None}
    return {"runs": {case_of(r): r for r in old.get("runs", []) if r.get("ok")},
            "parts": old.get("parts", []), "cost": old.get("cost")}


def run(ctx: Context, p: dict, parts=None) -> dict:
    parts = set(parts or ("flow", "h0", "cost"))
    old = earlier(ctx, p) if ctx.reuse else {"runs": {}, "parts": [], "cost": None}
    cost = run_cost(ctx, p) if "cost" in parts else old["cost"]
    cases = cases_of(p, parts)
    # runs of the earlier driver that this selection does not make are kept
    kept = [r for c, r in old["runs"].items() if c not in set(cases)]
    parts |= set(old["parts"])
    done: list[dict] = list(kept)
    lock = threading.Lock()

    def one(case):
        eta, I, h0, dtf, sub = case
        if case in old["runs"]:
            ctx.write(f"  eta={eta:<3g} I={I:<5g} h0={h0:<6g} tau_c/{dtf:<4g} substep {sub:<3}: "
                      "from the earlier substep.json")
            with lock:
                done.append(old["runs"][case])
            return old["runs"][case]
        name = f"substep/eta{eta:g}_I{I:g}_h{h0:g}_dt{dtf:g}_{sub}"
        r = ctx.shear(name, eta=eta, I=I, n=p["n"], h0=h0, strain=p["strain"], block=p["block"],
                      maxtransient=p["maxtransient"], frames=p["frames"], dtfactor=dtf, substep=sub)
        s = r.summary()
        res = {"eta": eta, "I": I, "h0": h0, "dtfactor": dtf, "substep": sub, "n": p["n"],
               "ok": r.ok and bool(s), "failure": r.failure, **shear_cost(r)}
        for key in KEYS:
            res[key] = float(s[key]) if key in s and s[key] is not None else float("nan")
        # cost that does not depend on the load: atom-steps per unit strain, and
        # the production loop's pair section per atom-step
        dt = res["timestep"]
        res["atom_steps_per_strain"] = p["n"] / (I * dt) if dt > 0 else float("nan")
        steps = res.get("production_steps", 0)
        # (the deck's production runs print no CPU share: `run ... post no`)
        res["loop_ns_per_atom_step"] = (1e9 * res["production_loop"] / (steps * p["n"])
                                        if steps else float("nan"))
        ctx.write(f"  eta={eta:<3g} I={I:<5g} h0={h0:<6g} tau_c/{dtf:<4g} substep {sub:<3}: "
                  f"mu* = {fmt_pm(res['mu_star'], res['mu_star_err'])}  "
                  f"nu = {fmt_pm(res['nu'], res['nu_err'])}  Z = {fmt_pm(res['Z'], res['Z_err'], '.3f')}  "
                  f"wall/strain = {fmt(res['wall_per_strain'], '.3g')} s  "
                  f"atom-steps/strain = {fmt(res['atom_steps_per_strain'], '.3g')}  "
                  f"loop {fmt(res['loop_ns_per_atom_step'], '.3g')} ns per atom-step"
                  + ("" if res["ok"] else f"  FAILED: {res['failure']}"))
        with lock:
            done.append(res)
            write_json(ctx.out / "substep.json", {**assemble(list(done), p, parts, partial=True),
                                                  "cost": cost})
        return res

    runs = kept + ctx.map(one, cases, "chart substep")
    result = assemble(runs, p, parts, partial=False)
    result["cost"] = cost
    for line in verdict_lines(result):
        ctx.write("  " + line)
    figs = []
    if "flow" in parts:
        figs.append(plot_flow(ctx, result).name)
    if "h0" in parts:
        figs.append(plot_h0(ctx, result).name)
    result["figures"] = figs
    write_json(ctx.out / "substep.json", result)
    return result


def _find(runs, **kw):
    for r in runs:
        if all(r[k] == v for k, v in kw.items()):
            return r
    return None


def assemble(runs: list[dict], p: dict, parts, partial: bool) -> dict:
    """Runs plus the paired comparisons: substep yes - no at each (eta, I, h0,
    dt) in mu*, nu, Z (with the combined standard error), and the cost ratio
    yes/no of the paired runs."""
    pairs = []
    for r in runs:
        if r["substep"] != "yes" or not r["ok"]:
            continue
        o = _find(runs, eta=r["eta"], I=r["I"], h0=r["h0"], dtfactor=r["dtfactor"], substep="no")
        if not o or not o["ok"]:
            continue
        d = {"eta": r["eta"], "I": r["I"], "h0": r["h0"], "dtfactor": r["dtfactor"]}
        for key in ("mu_star", "nu", "Z"):
            d["d_" + key] = r[key] - o[key]
            d["d_" + key + "_err"] = math.hypot(r[key + "_err"], o[key + "_err"])
        for key in ("wall_per_strain", "loop_ns_per_atom_step"):
            d["ratio_" + key] = r[key] / o[key] if o[key] and o[key] > 0 else float("nan")
        pairs.append(d)
    return {"params": p, "parts": sorted(parts), "partial": partial, "runs": runs, "pairs": pairs}


def verdict_lines(res: dict) -> list[str]:
    """Where the sub-step model changes mu* or nu by more than 2 combined
    standard errors, and its paired cost ratio."""
    out = []
    big = [d for d in res["pairs"]
           if abs(d["d_mu_star"]) > 2 * d["d_mu_star_err"] or abs(d["d_nu"]) > 2 * d["d_nu_err"]]
    for d in res["pairs"]:
        out.append(f"eta={d['eta']:g} I={d['I']:g} h0={d['h0']:g} tau_c/{d['dtfactor']:g}: "
                   f"yes - no: d mu* = {d['d_mu_star']:+.4f} +- {d['d_mu_star_err']:.4f}, "
                   f"d nu = {d['d_nu']:+.4f} +- {d['d_nu_err']:.4f}, d Z = {d['d_Z']:+.3f}; "
                   f"wall per strain yes/no {fmt(d['ratio_wall_per_strain'], '.3f')}")
    out.append(f"substep yes - no beyond 2 combined standard errors in mu* or nu: {len(big)} of "
               f"{len(res['pairs'])} pairs"
               + (": " + ", ".join(f"eta={d['eta']:g} I={d['I']:g} h0={d['h0']:g} tau_c/{d['dtfactor']:g}"
                                   for d in big) if big else ""))
    return out


STYLE = {("yes", 50): ("o", "-", "C0"), ("no", 50): ("s", "--", "C1"),
         ("yes", 20): ("^", "-", "C2"), ("no", 20): ("v", "--", "C3"),
         ("yes", 100): ("^", "-", "C2"), ("no", 100): ("v", "--", "C3")}


def _style(sub, dtf):
    return STYLE.get((sub, dtf), ("x", ":", "k"))


def plot_flow(ctx: Context, res: dict):
    p = res["params"]
    plt = pyplot()
    Is = sorted(p["Is"], reverse=True)
    fig, ax = plt.subplots(len(Is), 4, figsize=(16, 4 * len(Is)), squeeze=False)
    combos = [(sub, dtf) for dtf in p["dtfactors"] for sub in p["substeps"]]
    for row, I in enumerate(Is):
        for k, (sub, dtf) in enumerate(combos):
            rs = sorted((r for r in res["runs"] if r["ok"] and r["I"] == I and r["h0"] == p["h0"]
                         and r["dtfactor"] == dtf and r["substep"] == sub), key=lambda r: r["eta"])
            if not rs:
                continue
            mk, ls, col = _style(sub, dtf)
            shift = (k - (len(combos) - 1) / 2) * 0.8        # side by side at each eta
            eta = np.array([r["eta"] for r in rs]) + shift
            lab = f"substep {sub}, tau_c/{dtf:g}"
            for c, key in enumerate(("mu_star", "nu", "Z")):
                ax[row][c].errorbar(eta, [r[key] for r in rs], yerr=[r[key + "_err"] for r in rs],
                                    fmt=mk + ls, color=col, capsize=3, label=lab)
            ax[row][3].semilogy(eta, [r["wall_per_strain"] for r in rs], mk + ls, color=col, label=lab)
        for c, lab in enumerate(("mu*", "nu", "Z", "wall s per unit strain (shared machine)")):
            ax[row][c].set_xticks(p["etas"])
            ax[row][c].set_xlim(min(p["etas"]) - 5, max(p["etas"]) + 5)
            ax[row][c].set_ylabel(lab)
            ax[row][c].set_xlabel("eta")
            ax[row][c].set_title(f"I = {I:g}", fontsize=9)
            ax[row][c].legend(fontsize=7)
    fig.suptitle(f"sub-step contact time: n = {p['n']}, h0 = {p['h0']:g}, gear, production strain "
                 f"{p['strain']:g}; atom-steps per strain = n/(I dt) are equal for yes and no",
                 fontsize=10)
    return savefig(fig, ctx.out / "substep.png")


def plot_h0(ctx: Context, res: dict):
    p = res["params"]
    plt = pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    for sub in p["h0_substeps"]:
        for dtf in p["h0_dtfactors"]:
            rs = sorted((r for r in res["runs"] if r["ok"] and r["eta"] == p["h0_eta"]
                         and r["I"] == p["h0_I"] and r["dtfactor"] == dtf and r["substep"] == sub),
                        key=lambda r: r["h0"])
            if not rs:
                continue
            mk, ls, col = _style(sub, dtf)
            h0 = np.array([r["h0"] for r in rs])
            lab = f"substep {sub}, tau_c/{dtf:g}"
            ax[0].errorbar(h0, [r["mu_star"] for r in rs], yerr=[r["mu_star_err"] for r in rs],
                           fmt=mk + ls, color=col, capsize=3, label=lab)
            ax[1].errorbar(h0, [r["nu"] for r in rs], yerr=[r["nu_err"] for r in rs],
                           fmt=mk + ls, color=col, capsize=3, label=lab)
            ax[2].loglog(h0, [r["wall_per_strain"] for r in rs], mk + ls, color=col, label=lab)
    for a, lab in zip(ax, ("mu*", "nu", "wall s per unit strain (shared machine)")):
        a.set_xscale("log")
        a.set_xlabel("h0 = P/(kn d)")
        a.set_ylabel(lab)
        a.legend(fontsize=7)
    fig.suptitle(f"h0-dependence at eta = {p['h0_eta']:g}, I = {p['h0_I']:g}: dt and sub-step model "
                 f"(n = {p['n']}, gear)", fontsize=10)
    return savefig(fig, ctx.out / "substep_h0.png")


def summary_md(res: dict) -> str:
    p = res["params"]
    rows = []
    for r in sorted(res["runs"], key=lambda r: (-r["I"], r["eta"], -r["h0"], r["dtfactor"], r["substep"])):
        rows.append([fmt(r["eta"], "g"), fmt(r["I"], "g"), fmt(r["h0"], "g"), f"τ_c/{r['dtfactor']:g}",
                     r["substep"], fmt_pm(r["mu_star"], r["mu_star_err"]), fmt_pm(r["nu"], r["nu_err"]),
                     fmt_pm(r["Z"], r["Z_err"], ".3f"), fmt(r["atom_steps_per_strain"], ".3g"),
                     fmt(r["wall_per_strain"], ".3g"), "ok" if r["ok"] else r["failure"][:60]])
    prow = []
    for d in sorted(res["pairs"], key=lambda d: (-d["I"], d["eta"], -d["h0"], d["dtfactor"])):
        prow.append([fmt(d["eta"], "g"), fmt(d["I"], "g"), fmt(d["h0"], "g"), f"τ_c/{d['dtfactor']:g}",
                     fmt_pm(d["d_mu_star"], d["d_mu_star_err"]), fmt_pm(d["d_nu"], d["d_nu_err"]),
                     fmt_pm(d["d_Z"], d["d_Z_err"], ".3f"), fmt(d["ratio_wall_per_strain"], ".3f")])
    out = ["## 6. Sub-step contact time", "",
           f"n = {p['n']}, production strain {p['strain']:g}, gear; cost of the production: atom-steps "
           "and wall s per unit strain (the wall time depends on the other jobs of the machine; the "
           "per-step CPU cost of the two models is the table of part cost)" +
           (" (partial: the driver was stopped before every run ended)" if res.get("partial") else ""), "",
           md_table(["η", "I", "h0", "dt", "substep", "μ*", "ν", "Z", "atom-steps / strain",
                     "wall s / strain", "run"], rows), "",
           "Paired differences substep yes − no:", "",
           md_table(["η", "I", "h0", "dt", "Δμ*", "Δν", "ΔZ", "wall yes/no"], prow), ""]
    out += ["- " + line for line in verdict_lines(res)[-1:]]
    out.append("")
    cost = res.get("cost")
    if cost and cost.get("table"):
        crow = [[fmt(r["eta"], "g"), r["substep"], r["reach"] if r["substep"] == "yes" else "—",
                 fmt(r.get("cpu_best"), ".3g"), fmt(r["pair_best"], ".3g"), fmt(r.get("cpu_ratio_median"), ".3f"),
                 fmt(r["pair_ratio_median"], ".3f"), fmt(r["loop_ratio_median"], ".3f")] for r in cost["table"]]
        out += [f"Per-step cost from a prepared state (n = {p['n']}, I = 0.1, {p['cost_steps']} steps, "
                f"{p['cost_repeats']} interleaved repeats):", "",
                md_table(["η", "substep", "reach", "CPU ns / atom-step (best)", "pair CPU ns / atom-step (best)",
                          "CPU / no (paired median)", "pair / no (paired median)", "loop time / no (paired median)"],
                         crow), ""]
    return "\n".join(out)
