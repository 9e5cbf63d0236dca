# SPDX-License-Identifier: GPL-2.0-or-later
"""Chart 5: throughput against the LAMMPS peer.

The same dense bi-periodic shear (eta = 0, I = 0.1, P = 1, dt = tau_c/50),
continued from one data file (a short run of the shear deck followed by
write_data, bench/decks/prepare.in; larger n by ``replicate k k 1`` of it,
with the x velocities of the copies shifted so that the mean shear profile
stays continuous), by three routes of bench/decks/continue.in:

* ``project``: pair cohesive (nc 0) + fix gear/sphere + fix shear/dilate biperiodic;
* ``hooke``: pair gran/hooke/history kn kt gamma_n 0 mu 0 + fix nve/sphere disc +
  fix deform/pressure (y pressure, xy erate/rescale, remap v, flip yes), like
  the shear deck's ``route lammps``;
* ``granular``: pair granular hooke kn gamma_n tangential linear_history kt 0 mu
  damping mass_velocity + the same fixes.

Peer parameters: k_n = P/h0, k_t = k_n/2, mu = 0.4, no tangential damping
(pair cohesive has none); gamma_n = 2 zeta_r sqrt(k_n/m_eff) with
zeta_r = -ln e/sqrt(pi^2 + ln^2 e) at the mean reduced mass m_eff = 1/2 (the
peers' damping force is m_eff gamma_n v_n, so e = 0.1 exactly only for equal
mean disks; pair cohesive uses the m_ij of each contact).  The peers' Coulomb
limit uses the total normal force, ours the elastic part (eq. 3.2).

Part ``throughput``: ``warmup`` steps, then ``steps`` steps whose ``Loop
time`` gives atom-steps/s = atoms * steps / loop time and the wall time per
unit strain = loop time/(steps dt gdot); the best of ``repeats`` runs (other
jobs on the machine only ever slow a run down); on each rank count of
``--np``.

Part ``tts`` (time to solution): one paper-fidelity point (n = 800,
h0 = 1e-5, I = 0.1, steady state plus a production strain of 10) by the
whole shear deck inputs/shear.in, from the random gas to summary.json, as
one process on one rank: ours (route project, the deck's defaults), the
peer (``-var route lammps``: gran/hooke/history + nve/sphere +
deform/pressure in the same deck, with the same closing, steady-state
detector and output, which favours the peer), and ours at the larger time
step that chart 1 finds as accurate (``fast_dtfactor``).  Reported: the
wall time of the process, its split into closing + transient and
production, mu* and nu with their errors; the mean over ``repeats`` random
starts (seeds 2026, 2027, ...: the strain the steady-state detector needs
varies from start to start; every variant gets the same starts).
"""

from __future__ import annotations

import json
import math

import numpy as np

from .common import Context, fmt, fmt_pm, md_table, plain_log_ticks, pyplot, savefig, shear_cost, write_json

QUICK = {"n0": 800, "reps": [1, 2], "h0": 1e-3, "I": 0.1, "warmup": 100, "steps": 600, "repeats": 2,
         "routes": ["project", "hooke", "granular"], "prep_strain": 0.5, "dtfactor": 50,
         "tts": {"n": 200, "h0": 1e-3, "I": 0.1, "strain": 1, "block": 0.5, "fast_dtfactor": 20,
                 "repeats": 1}}
# reps up to 16: n = 800 to 204 800 (weak scaling); every measured run has
# >= min_atom_steps atom-steps and >= steps steps
FULL = {"n0": 800, "reps": [1, 2, 4, 8, 16], "h0": 1e-5, "I": 0.1, "warmup": 500, "steps": 500, "repeats": 5,
        "min_atom_steps": 3.2e7,
        "routes": ["project", "hooke", "granular"], "prep_strain": 2.0, "dtfactor": 50,
        "tts": {"n": 800, "h0": 1e-5, "I": 0.1, "strain": 10, "block": 1.0, "fast_dtfactor": 20,
                "repeats": 3}}
LABELS = {"project": "ours: cohesive + gear/sphere + shear/dilate",
          "hooke": "peer: gran/hooke/history + nve/sphere + deform/pressure",
          "granular": "peer: granular hooke + nve/sphere + deform/pressure"}


def run(ctx: Context, p: dict, parts=None) -> dict:
    parts = {"throughput", "tts"} if not parts else set(parts)
    result = {"params": p, "nps": ctx.nps, "mode": "quick" if ctx.quick else "full"}
    if "throughput" in parts:
        result.update(run_throughput(ctx, p))
    if "tts" in parts:
        result["tts"] = run_tts(ctx, p["tts"])
    # a run of one part keeps the other part of an earlier run in the same mode
    try:
        old = json.loads((ctx.out / "peer.json").read_text())
    except (OSError, json.JSONDecodeError):
        old = {}
    if old.get("mode") == result["mode"]:
        if "throughput" not in parts:
            for key in ("runs", "ratios", "scaling", "figures", "prepare_summary"):
                if key in old:
                    result[key] = old[key]
        if "tts" not in parts and old.get("tts"):
            result["tts"] = old["tts"]
    write_json(ctx.out / "peer.json", result)
    return result


def run_tts(ctx: Context, p: dict) -> dict:
    """Time to solution of one point by the whole shear deck, ours against the peer."""
    variants = [("ours", {"route": "project"}),
                ("peer", {"route": "lammps"}),
                (f"ours, dt = tau_c/{p['fast_dtfactor']}", {"route": "project", "dtfactor": p["fast_dtfactor"]})]
    cases = [(label, var, k) for k in range(p["repeats"]) for label, var in variants]

    def one(case):
        label, var, k = case
        key = label.split(",")[0] + ("_fast" if "dtfactor" in var else "")
        # repeat k starts from its own random gas: the strain the steady-state
        # detector needs varies from one start to the next
        run_ = ctx.shear(f"tts/{key}_r{k}", n=p["n"], h0=p["h0"], I=p["I"], strain=p["strain"],
                         block=p["block"], seed=2026 + k, **var)
        summ = run_.summary() or {}
        res = {"label": label, "vars": var, "repeat": k, "ok": bool(run_.ok and summ), "wall": run_.wall,
               "failure": run_.failure}
        if res["ok"]:
            cost = shear_cost(run_)
            res.update({q: summ.get(q) for q in ("mu_star", "mu_star_err", "nu", "nu_err", "time_to_steady",
                                                  "steady_detected", "steps", "production_steps", "timestep")})
            res.update(loop_total=cost["loop_total"], production_loop=production_time(run_.loops, summ),
                       wall_per_strain=cost["wall_per_strain"], strain_total=cost.get("strain_total"))
        ctx.write(f"  tts {label:24s} run {k}: " + (
            f"{res['wall']:.1f} s (production {fmt(res['production_loop'], '.1f')} s, "
            f"strain {fmt(res['strain_total'], '.1f')} in all), mu* = {fmt_pm(res['mu_star'], res['mu_star_err'])}"
            f", nu = {fmt_pm(res['nu'], res['nu_err'])}" if res["ok"] else f"FAILED: {res['failure']}"))
        return res

    jobs, ctx.jobs = ctx.jobs, 1          # timings one at a time
    try:
        runs = ctx.map(one, cases, "chart peer: time to solution")
    finally:
        ctx.jobs = jobs
    # per variant the mean over the starts (every variant sees the same starts)
    best = {}
    for label, _ in variants:
        rs = [r for r in runs if r["label"] == label and r["ok"]]
        if not rs:
            continue
        mean = {q: float(np.mean([r[q] for r in rs])) for q in
                ("wall", "production_loop", "strain_total", "mu_star", "nu", "wall_per_strain")}
        mean.update(label=label, starts=len(rs), timestep=rs[0]["timestep"],
                    mu_star_err=float(np.mean([r["mu_star_err"] for r in rs])),
                    nu_err=float(np.mean([r["nu_err"] for r in rs])),
                    wall_min=float(min(r["wall"] for r in rs)), wall_max=float(max(r["wall"] for r in rs)))
        best[label] = mean
    peer = best.get("peer")
    ratios = {}
    for label, r in best.items():
        if peer and label != "peer":
            ratios[label] = peer["wall"] / r["wall"]
            ctx.write(f"  time to solution: peer/({label}) = {ratios[label]:.2f} "
                      f"(mean over {r['starts']} starts: {peer['wall']:.1f} s / {r['wall']:.1f} s)")
    return {"params": p, "runs": runs, "best": best, "peer_over": ratios}


def production_time(loops: list[dict], summ: dict) -> float:
    """Loop time of the production: the deck runs it block by block, one
    ``run`` per block, as the last runs of the deck; their steps add up to
    summary.json's production_steps."""
    want = int(summ.get("production_steps", 0))
    steps, time_ = 0, 0.0
    for loop in reversed(loops):
        if steps >= want:
            break
        steps += loop["steps"]
        time_ += loop["time"]
    return time_ if steps == want and want > 0 else float("nan")


def run_throughput(ctx: Context, p: dict) -> dict:
    st = ctx.prepare(p["n0"], p["h0"], 0.0, p["I"], strain=p["prep_strain"])
    ctx.write(f"  peer: prepared n={p['n0']} h0={p['h0']:g} "
              f"({'ok' if st['ok'] else 'FAILED: ' + st['failure']}, {st['wall']:.1f} s)")
    # one case per (n, ranks): the routes run in turn, repeat after repeat
    # (A B C A B C ...), so that a slow phase of the machine hits all of them;
    # the ratio is the median of the ratios of the same repeat
    cases = [(rep, np_) for rep in p["reps"] for np_ in ctx.nps]

    def steps_for(n):
        # at least min_atom_steps per measured run: short runs are all timer noise
        return max(p["steps"], int(math.ceil(p.get("min_atom_steps", 0) / n / 100.0)) * 100)

    def measure(rep, np_, route, k):
        n = p["n0"] * rep * rep
        steps = steps_for(n)
        run_ = ctx.cont(f"peer/{route}_n{n}_np{np_}_r{k}", st["data"], np_=np_, route=route,
                        integrator="gear", h0=p["h0"], eta=0, I=p["I"], dtfactor=p["dtfactor"],
                        rep=rep, warmup=p["warmup"], steps=steps,
                        thevery=max(1, steps // 4))
        loops = run_.loops
        bench = [l for l in run_.stdout.splitlines() if l.startswith("BENCH ")]
        if not (run_.ok and loops and bench):
            return {"ok": False, "failure": run_.failure or "no BENCH line"}
        last = loops[-1]
        words = bench[-1].split()
        vals = {words[j]: words[j + 1] for j in range(1, len(words) - 1, 2)}
        dt = float(vals["dt"])
        m = {"ok": True, "atoms": last["atoms"], "steps": last["steps"], "loop": last["time"],
             "procs": last["procs"], "dt": dt,
             "atom_steps_per_s": last["atoms"] * last["steps"] / last["time"],
             "wall_per_strain": last["time"] / (last["steps"] * dt * p["I"]), "wall": run_.wall,
             "sections": last.get("sections", {})}
        th = run_.thermo
        if th:
            m["P_last"] = float(th[-1]["v_Pcell"][-1])
            m["H_last"] = float(th[-1]["Ly"][-1])
        return m

    def one(case):
        rep, np_ = case
        n = p["n0"] * rep * rep
        out = []
        tries = {route: [] for route in p["routes"]}
        if st["ok"]:
            for k in range(p.get("repeats", 1)):
                for route in p["routes"]:
                    tries[route].append(measure(rep, np_, route, k))
        for route in p["routes"]:
            res = {"route": route, "n": n, "rep": rep, "np": np_, "ok": False}
            good = [t for t in tries[route] if t["ok"]]
            if good:
                best = max(good, key=lambda t: t["atom_steps_per_s"])
                res.update(best)
                res["all_atom_steps_per_s"] = [t["atom_steps_per_s"] if t["ok"] else None
                                               for t in tries[route]]
                res["median_atom_steps_per_s"] = float(np.median([t["atom_steps_per_s"] for t in good]))
            else:
                res["failure"] = tries[route][0]["failure"] if tries[route] else "preparation failed"
            if res["ok"]:
                spread = ", ".join(f"{x:.3g}" for x in res["all_atom_steps_per_s"] if x)
                ctx.write(f"  {route:8s} n={n:<6d} np={np_}: {res['atom_steps_per_s']:.3e} atom-steps/s "
                          f"(best of {len(good)}: {spread}), {res['wall_per_strain']:.3g} s per strain"
                          f" (P = {fmt(res.get('P_last'), '.3f')})")
            else:
                ctx.write(f"  {route:8s} n={n:<6d} np={np_}: FAILED: {res['failure']}")
            out.append(res)
        # paired ratios, repeat by repeat
        ours = tries.get("project", [])
        for res in out:
            if res["route"] == "project" or not res["ok"]:
                continue
            pairs = [a["atom_steps_per_s"] / b["atom_steps_per_s"]
                     for a, b in zip(ours, tries[res["route"]]) if a["ok"] and b["ok"]]
            res["paired_ratios"] = pairs
        return out

    # timing runs one at a time whatever --jobs says
    jobs, ctx.jobs = ctx.jobs, 1
    try:
        runs = [r for group in ctx.map(one, cases, "chart peer") for r in group]
    finally:
        ctx.jobs = jobs
    ratios = []
    for rep in p["reps"]:
        for np_ in ctx.nps:
            ours = next((r for r in runs if r["rep"] == rep and r["np"] == np_
                         and r["route"] == "project" and r["ok"]), None)
            for peer in p["routes"]:
                if peer == "project":
                    continue
                other = next((r for r in runs if r["rep"] == rep and r["np"] == np_
                              and r["route"] == peer and r["ok"]), None)
                if ours and other:
                    ratio = ours["atom_steps_per_s"] / other["atom_steps_per_s"]
                    pairs = other.get("paired_ratios") or [ratio]
                    ratios.append({"n": ours["n"], "np": np_, "peer": peer, "ratio": ratio,
                                   "ratio_median_paired": float(np.median(pairs)),
                                   "ratio_min_paired": float(min(pairs)), "ratio_max_paired": float(max(pairs))})
                    ctx.write(f"  n={ours['n']:<6d} np={np_}: ours/{peer} atom-steps/s = {ratio:.2f} (best/best); "
                              f"paired repeats: median {np.median(pairs):.2f}, {min(pairs):.2f}-{max(pairs):.2f}")
    # strong scaling from 1 to each rank count, best runs
    scaling = []
    for rep in p["reps"]:
        for route in p["routes"]:
            one_rank = next((r for r in runs if r["rep"] == rep and r["np"] == 1 and r["route"] == route
                             and r["ok"]), None)
            for np_ in ctx.nps:
                other = next((r for r in runs if r["rep"] == rep and r["np"] == np_ and r["route"] == route
                              and r["ok"]), None)
                if one_rank and other and np_ > 1:
                    eff = other["atom_steps_per_s"] / (np_ * one_rank["atom_steps_per_s"])
                    scaling.append({"n": other["n"], "np": np_, "route": route, "efficiency": eff})
                    ctx.write(f"  strong scaling {route:8s} n={other['n']:<6d} 1 -> {np_} ranks: {100 * eff:.0f} %")
    fig = plot(ctx, runs, ratios, p)
    return {"runs": runs, "ratios": ratios, "scaling": scaling, "figures": [fig.name],
            "prepare_summary": st.get("summary", {})}


def plot(ctx: Context, runs: list[dict], ratios: list[dict], p: dict):
    plt = pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    styles = {1: "-", 2: "--", 4: ":", 8: "-."}
    for k, route in enumerate(p["routes"]):
        for np_ in ctx.nps:
            rs = sorted((r for r in runs if r["route"] == route and r["np"] == np_ and r["ok"]),
                        key=lambda r: r["n"])
            if not rs:
                continue
            n = [r["n"] for r in rs]
            kw = dict(color=f"C{k}", ls=styles.get(np_, "-"), marker="os^"[k % 3])
            ax[0].loglog(n, [r["atom_steps_per_s"] for r in rs], label=f"{route}, {np_} rank(s)", **kw)
            ax[1].loglog(n, [r["wall_per_strain"] for r in rs], label=f"{route}, {np_} rank(s)", **kw)
    for peer_k, peer in enumerate(p["routes"]):
        for np_ in ctx.nps:
            rs = sorted((r for r in ratios if r["peer"] == peer and r["np"] == np_), key=lambda r: r["n"])
            if rs:
                ax[2].semilogx([r["n"] for r in rs], [r["ratio"] for r in rs], marker="os^"[peer_k % 3],
                               color=f"C{peer_k}", ls=styles.get(np_, "-"), label=f"vs {peer}, {np_} rank(s)")
    ax[2].axhline(1.0, color="grey", lw=0.8)
    ax[0].set_ylabel("atom-steps / s")
    ax[1].set_ylabel("wall time per unit strain (s)")
    ax[2].set_ylabel("ours / peer (atom-steps/s)")
    for a in ax:
        a.set_xlabel("n (disks)")
        a.legend(fontsize=7)
        plain_log_ticks(a, [p["n0"] * r * r for r in p["reps"]])
    fig.suptitle(f"throughput, dense bi-periodic shear, eta = 0, h0 = {p['h0']:g}, dt = tau_c/{p['dtfactor']}, "
                 f"runs of >= {p['steps']} steps and >= {p.get('min_atom_steps', 0):.2g} atom-steps after {p['warmup']}, "
                 f"best of {p.get('repeats', 1)} (busy machine: compare ratios)", fontsize=9)
    return savefig(fig, ctx.out / "peer.png")


def summary_md(res: dict) -> str:
    rows = []
    for r in sorted(res.get("runs", []), key=lambda r: (r["n"], r["np"], r["route"])):
        rows.append([str(r["n"]), str(r["np"]), r["route"],
                     f"{r['atom_steps_per_s']:.3e}" if r.get("ok") else "failed",
                     fmt(r.get("wall_per_strain"), ".3g")])
    out = ["## 5. Throughput against the LAMMPS peer", "",
           md_table(["n", "ranks", "route", "atom-steps/s", "wall s / strain"], rows), ""]
    if res.get("ratios"):
        out += [md_table(["n", "ranks", "peer", "ours/peer (best/best)", "paired repeats: median (min-max)"],
                         [[str(r["n"]), str(r["np"]), r["peer"], f"{r['ratio']:.2f}",
                           f"{r.get('ratio_median_paired', r['ratio']):.2f} "
                           f"({r.get('ratio_min_paired', r['ratio']):.2f}-{r.get('ratio_max_paired', r['ratio']):.2f})"]
                          for r in res["ratios"]]), ""]
    if res.get("scaling"):
        out += ["Strong scaling (best runs): atom-steps/s on N ranks / (N × on 1 rank):", "",
                md_table(["n", "ranks", "route", "efficiency"],
                         [[str(r["n"]), str(r["np"]), r["route"], f"{100 * r['efficiency']:.0f} %"]
                          for r in res["scaling"]]), ""]
    # where the time goes: ns per atom-step of each section, best runs on one rank
    rows = []
    for r in sorted(res.get("runs", []), key=lambda r: (r["n"], r["route"])):
        sec = r.get("sections") or {}
        if r.get("ok") and r["np"] == 1 and sec:
            per = 1e9 / (r["atoms"] * r["steps"])
            rows.append([str(r["n"]), r["route"]] + [fmt(sec.get(k, 0.0) * per, ".1f")
                                                     for k in ("Pair", "Neigh", "Comm", "Modify", "Other")]
                        + [fmt(r["loop"] * per, ".1f")])
    if rows:
        out += ["Time per atom-step (ns) by section of the LAMMPS timing breakdown, one rank:", "",
                md_table(["n", "route", "Pair", "Neigh", "Comm", "Modify", "Other", "total"], rows), ""]
    # weak scaling: cost per atom-step (core-ns: loop time x ranks / atom-steps) against n
    routes = sorted({r["route"] for r in res.get("runs", []) if r.get("ok")})
    nps = sorted({r["np"] for r in res.get("runs", []) if r.get("ok")})
    rows = []
    for n in sorted({r["n"] for r in res.get("runs", []) if r.get("ok")}):
        row = [str(n)]
        for route in routes:
            for np_ in nps:
                r = next((r for r in res["runs"] if r["n"] == n and r["np"] == np_
                          and r["route"] == route and r.get("ok")), None)
                row.append(fmt(1e9 * np_ / r["atom_steps_per_s"], ".1f") if r else "–")
        rows.append(row)
    if rows:
        out += ["Weak scaling: core-nanoseconds per atom-step (ranks / atom-steps per s, best runs) "
                "against the number of disks:", "",
                md_table(["n"] + [f"{route}, {np_} rank{'s' if np_ > 1 else ''}"
                                  for route in routes for np_ in nps], rows), ""]
    tts = res.get("tts")
    if tts:
        tp = tts["params"]
        rows = []
        for label, r in tts["best"].items():
            rows.append([label, f"{r['wall']:.1f} ({r.get('wall_min', r['wall']):.1f}–{r.get('wall_max', r['wall']):.1f})",
                         fmt(r["wall"] - r["production_loop"], ".1f"),
                         fmt(r["production_loop"], ".1f"), fmt(r.get("strain_total"), ".1f"),
                         fmt_pm(r["mu_star"], r["mu_star_err"]), fmt_pm(r["nu"], r["nu_err"]),
                         fmt(tts["peer_over"].get(label), ".2f")])
        out += [f"Time to solution: the shear deck, n = {tp['n']}, h0 = {tp['h0']:g}, I = {tp['I']:g}, "
                f"steady state + strain {tp['strain']:g}, one rank, mean over {tp['repeats']} random starts "
                f"(seeds 2026, 2027, ...; wall min–max in brackets):", "",
                md_table(["variant", "wall s", "closing + transient s", "production s", "strain in all",
                          "μ*", "ν", "peer / this"], rows), ""]
    return "\n".join(out)
