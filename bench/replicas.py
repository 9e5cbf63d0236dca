# SPDX-License-Identifier: GPL-2.0-or-later
"""Error bars validated on independent replicas (issue 14, item 2).

Runs the default shear deck (n = 800, I = 0.1, h0 = 1e-5, gear, tau_c/50)
at eta = 0, 30, 70 with seeds 1..S (independent random gases) and a fixed
production strain (target_err 0: a stop on the error itself would bias the
test), then asks of each quantity X (mu*, nu) and each error estimator
(``X_err``: the default of fix flow/control, the largest of
``X_err_autocorr``, Sokal's autocorrelation window, ``X_err_blocking``,
automated blocking, and ``X_err_batch_ar1``, 8 batch means corrected for
the AR(1) correlation of neighbouring batches; ``X_err_batch``: the plain
batch means; ``X_block_err``: independent blocks of strain 1, the
estimator of early versions):

    r = sqrt( N/(N-1) * mean_i ((x_i - xbar)/sigma_i)^2 )

the rms over replicas of the deviation from the replica mean in units of
the run's own error (the factor N/(N-1) because xbar is estimated from the
same runs).  Honest error bars give r = 1 (with N replicas, r scatters
by about 1/sqrt(2(N-1)): 0.24 for 10, 0.13 for 30); the issue's acceptance is
0.8 <= r <= 1.25 for the default estimator.

    .venv/bin/python -m bench.replicas [--seeds 10] [--jobs 2] [--out results/replicas]

``--groups K`` judges the error of grid points run as K replicas (``cohesive
sweep``, ``replicas = K``: the larger of the runs' own errors combined and
their scatter) on disjoint groups of K of these replicas; with ``--folders``
on replicas already run, else after the runs on ``--out``.  From nothing, in
one command (about 3.5 h on the 2 cores)::

    .venv/bin/python -m bench.replicas --seeds 50 --first-seed 11 --strain 20 \
        --out results/replicas_50 --groups 4 --groups-out results/replicas_50

Resumable: a replica whose summary.json exists is not run again.  Only the
small outputs (summary.json, the last lines of the screen) are kept: the
folders are meant to be committed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
STATES = (0, 30, 70)
QUANTITIES = ("mu_star", "nu")
ESTIMATORS = ("err", "err_autocorr", "err_blocking", "err_batch", "err_batch_ar1", "block_err")
PARAMS = {"n": 800, "I": 0.1, "h0": 1e-5, "strain": 10, "target_err": 0, "frames": 1}


def lmp_binary() -> str:
    env = os.environ.get("COHESIVE_LMP")
    if env:
        return env
    local = ROOT / ".venv" / "bin" / "lmp"
    return str(local) if local.exists() else "lmp"


def run_shear(rdir: Path, variables: dict, lmp: str, deckdir: Path,
              keep: tuple[str, ...] = ("summary.json",)) -> dict:
    """One run of the shear deck in rdir/run; the files ``keep`` are moved
    to rdir, the rest (dumps, restarts) deleted.  Not run again if
    rdir/summary.json exists.  Returns the summary, with the process's wall
    time as "wall_total" (closing included)."""
    summary = rdir / "summary.json"
    if summary.is_file():
        return json.loads(summary.read_text())
    work = rdir / "run"
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    cmd = [lmp, "-in", str(deckdir / "shear.in"), "-nocite", "-log", "none",
           "-var", "deckdir", str(deckdir) + "/", "-var", "out", str(work)]
    for key, value in variables.items():
        cmd += ["-var", key, str(value)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    wall = time.perf_counter() - t0
    (rdir / "screen_tail.txt").write_text("\n".join((proc.stdout + proc.stderr).splitlines()[-40:]) + "\n")
    if proc.returncode != 0 or not (work / "summary.json").is_file():
        raise RuntimeError(f"{rdir} failed (exit {proc.returncode}); see {rdir / 'screen_tail.txt'}")
    data = json.loads((work / "summary.json").read_text())
    data["wall_total"] = wall
    for name in keep:
        if name != "summary.json" and (work / name).exists():
            shutil.move(str(work / name), str(rdir / name))
    summary.write_text(json.dumps(data, indent=1) + "\n")
    shutil.rmtree(work)
    return data


def run_one(out: Path, eta: float, seed: int, lmp: str, deckdir: Path, params: dict = PARAMS) -> dict:
    """One replica; its summary.json (run again only if missing)."""
    return run_shear(out / f"eta{eta:g}" / f"seed{seed}", dict(params, eta=eta, seed=seed), lmp, deckdir,
                     keep=("summary.json", "series.txt"))


def rms_ratio(xs: list[float], sigmas: list[float]) -> float:
    """sqrt(N/(N-1) mean((x - xbar)/sigma)^2); nan without errors."""
    n = len(xs)
    if n < 2 or any(not (s and s > 0 and math.isfinite(s)) for s in sigmas):
        return float("nan")
    xbar = sum(xs) / n
    return math.sqrt(n / (n - 1) * sum(((x - xbar) / s) ** 2 for x, s in zip(xs, sigmas)) / n)


def analyse(runs: dict[float, list[dict]], params: dict = PARAMS) -> dict:
    table = []
    for eta, summaries in runs.items():
        for q in QUANTITIES:
            xs = [s[q] for s in summaries]
            n = len(xs)
            xbar = sum(xs) / n
            spread = math.sqrt(sum((x - xbar) ** 2 for x in xs) / (n - 1)) if n > 1 else float("nan")
            row = {"eta": eta, "quantity": q, "replicas": n, "mean": xbar, "replica_std": spread}
            for est in ESTIMATORS:
                sig = [s.get(f"{q}_{est}") for s in summaries]
                row[f"rms_{est}"] = rms_ratio(xs, sig)
                good = [x for x in sig if x]
                row[f"mean_{est}"] = sum(good) / len(good) if good else float("nan")
            row["tau_int_mean"] = (sum(s.get(f"{q}_tau_int") or 0.0 for s in summaries) / n)
            # r^2 = (spread / sigma_rms)^2 x <sigma_rms^2 / sigma_i^2> when the
            # deviations do not depend on the run's own sigma: the first factor
            # is the bias of the estimator, the second the inflation by its noise
            # (1 for exact errors, nu/(nu-2) for a chi^2 estimate of nu degrees)
            sig = [s.get(f"{q}_err") for s in summaries]
            if n > 1 and all(x and x > 0 for x in sig):
                ms = sum(x * x for x in sig) / n
                row["spread_over_sigma_rms"] = spread / math.sqrt(ms)
                row["sigma_noise_factor"] = math.sqrt(ms * sum(1 / (x * x) for x in sig) / n)
            # the band r scatters in for honest errors and N replicas
            row["r_scatter"] = 1 / math.sqrt(2 * (n - 1)) if n > 1 else float("nan")
            row["pass"] = bool(0.8 <= row["rms_err"] <= 1.25)
            table.append(row)
    return {"params": params, "states": list(runs), "table": table,
            "all_pass": all(r["pass"] for r in table)}


# ---------------------------------------------------------------- offline
# the estimators on the production bins each replica wrote (series.txt), to
# choose fix flow/control's default from the replicas (--offline)

def _columns(rdir: Path) -> dict[str, np.ndarray]:
    path = rdir / "series.txt"
    names = path.read_text().splitlines()[1].lstrip("# ").split()
    data = np.loadtxt(path, ndmin=2)
    return {n: data[:, k] for k, n in enumerate(names)}


def _first_strain(col: dict[str, np.ndarray], summary: dict, strain: float) -> dict:
    """The bins of the first ``strain`` of a production (of ``summary["strain"]``)."""
    keep = int(round(len(next(iter(col.values()))) * strain / summary["strain"]))
    return {k: v[:keep] for k, v in col.items()}


def value_and_series(col: dict[str, np.ndarray], quantity: str) -> tuple[float, np.ndarray]:
    """The production estimate of mu* = <S>/<P> (less its regression on the
    control variate P0/P when the series has it, as the decks do) or of nu
    from the bins, and the (linearised) series its error comes from."""
    if quantity != "mu_star":
        x = col[quantity]
        return float(x.mean()), x
    A, B = col["Scell"].mean(), col["Pcell"].mean()
    u = col["Scell"] / B - A / B ** 2 * col["Pcell"]
    x = A / B
    if "P0P" in col:            # the decks' control variate (docs/fix_flow_control.md)
        c = col["P0P"] - col["P0P"].mean()
        beta = np.dot(u - u.mean(), c) / np.dot(c, c)
        u = u - beta * c
        x -= beta * (col["P0P"].mean() - 1.0)
    return float(x), u


def sokal(u: np.ndarray, c: float) -> float:
    d = u - u.mean()
    n = len(d)
    acf = np.correlate(d, d, "full")[n - 1:] / n
    tau = 1 + 2 * np.cumsum(acf[1:n // 2] / acf[0])
    ok = np.nonzero(np.arange(1, n // 2) >= c * tau)[0]
    return float(np.sqrt(acf[0] * tau[ok[0]] / n)) if len(ok) else float("nan")


def jonsson(u: np.ndarray) -> float:
    """Automated blocking (Jonsson 2018), as src/flow_statistics.cpp."""
    from scipy.stats import chi2
    d = int(np.floor(np.log2(len(u))))
    if d < 4:
        return float("nan")
    y = np.asarray(u[len(u) - 2 ** d:], float)
    mean = y.mean()
    s, g = np.empty(d), np.empty(d)
    for k in range(d):
        s[k] = np.sum((y - mean) ** 2) / len(y)
        g[k] = np.sum((y[:-1] - mean) * (y[1:] - mean)) / len(y)
        y = 0.5 * (y[0::2] + y[1::2])
    M = np.cumsum((((g / s) ** 2) * 2.0 ** np.arange(d, 0, -1))[::-1])[::-1]
    for k in range(d):
        if M[k] < chi2.ppf(0.99, d - k):
            return float(np.sqrt(s[k] / 2 ** (d - k))) if d - k >= 2 else float("nan")
    return float("nan")


def batch_means(u: np.ndarray, nb: int = 8) -> float:
    """The last nb * (n // nb) samples in nb batches, as src/flow_statistics.cpp."""
    n = len(u) // nb
    if n < 1:
        return float("nan")
    m = np.asarray(u[len(u) - n * nb:]).reshape(nb, n).mean(axis=1)
    return float(m.std(ddof=1) / np.sqrt(nb))


def largest(*errors: float) -> float:
    e = [x for x in errors if math.isfinite(x)]
    return max(e) if e else float("nan")


def default_error(u: np.ndarray) -> float:
    """errors max of fix flow/control: the largest available of Sokal's
    window, automated blocking and AR(1)-corrected batch means."""
    return largest(sokal(u, 5), jonsson(u), ar1_batch_means(u, 8))


def old_default_error(u: np.ndarray) -> float:
    """errors max before the AR(1) correction (plain batch means)."""
    return largest(sokal(u, 5), jonsson(u), batch_means(u, 8))


def ar1_batch_means(u: np.ndarray, nb: int = 8) -> float:
    """Batch means corrected for the correlation of neighbouring batches: the
    variance of the mean s_b^2/nb times (1 + rho)/(1 - rho), rho the lag-1
    correlation of the nb batch means (0 if negative), the AR(1) form of a
    slow mode that one batch does not outlast (errors ar1 of fix
    flow/control, src/flow_statistics.cpp)."""
    n = len(u) // nb
    if n < 1 or nb < 3:
        return float("nan")
    m = np.asarray(u[len(u) - n * nb:], float).reshape(nb, n).mean(axis=1)
    dm = m - m.mean()
    rho = min(max(0.0, float(np.dot(dm[:-1], dm[1:]) / np.dot(dm, dm))), 0.9)
    return float(np.sqrt(m.var(ddof=1) / nb * (1 + rho) / (1 - rho)))


def fixed_blocks(u: np.ndarray, nb: int) -> float:
    m = np.array([b.mean() for b in np.array_split(u, nb)])
    return float(m.std(ddof=1) / np.sqrt(nb))


OFFLINE = {"default (largest of 3)": default_error, "old default": old_default_error, "sokal c=5": lambda u: sokal(u, 5),
           "sokal c=20": lambda u: sokal(u, 20), "blocking": jonsson,
           "8 batches": batch_means, "8 batches AR(1)": ar1_batch_means,
           "5 blocks": lambda u: fixed_blocks(u, 5),
           "20 blocks": lambda u: fixed_blocks(u, 20)}


def offline(out: Path, etas: list[float], strain: float | None = None,
            seeds: tuple[int, int] | None = None) -> list[dict]:
    """The rms ratio of each estimator of OFFLINE on the replicas' series,
    over their whole production or its first ``strain``; ``seeds`` = (first,
    last): only those replicas (an estimator chosen on some seeds is judged
    on others)."""
    rows = []
    for eta in etas:
        dirs = sorted((out / f"eta{eta:g}").glob("seed*/series.txt"))
        if seeds is not None:
            dirs = [d for d in dirs if seeds[0] <= int(d.parent.name[4:]) <= seeds[1]]
        for q in QUANTITIES:
            xs, errs, check = [], {k: [] for k in OFFLINE}, []
            for path in dirs:
                summary = json.loads((path.parent / "summary.json").read_text())
                col = _columns(path.parent)
                if strain is not None:
                    col = _first_strain(col, summary, strain)
                else:   # the port against the fix's own numbers
                    x, u = value_and_series(col, q)
                    check.append(abs(default_error(u) / summary[f"{q}_err"] - 1))
                x, u = value_and_series(col, q)
                xs.append(x)
                for k, f in OFFLINE.items():
                    errs[k].append(f(u))
            rows.append({"eta": eta, "quantity": q, "replicas": len(xs),
                         "port_max_rel_dev": max(check) if check else None,
                         **{k: rms_ratio(xs, v) for k, v in errs.items()}})
    return rows


def pooled(out: Path, etas: list[float], quantity: str = "nu",
           windows=(0.5, 1, 2, 3, 5, 8)) -> list[dict]:
    """What one production does not show: the autocorrelation of a quantity
    pooled over the replicas about their grand mean, its integrated
    correlation time for windows of ``windows`` strain with the standard
    error it implies for one production, against the replica spread; and
    the correlation across replicas of the means of the first and second
    halves (0 without a mode as slow as half a production)."""
    rows = []
    for eta in etas:
        runs = sorted((out / f"eta{eta:g}").glob("seed*/series.txt"))
        if len(runs) < 3:
            continue
        series = [_columns(r.parent) for r in runs]
        strain = json.loads((runs[0].parent / "summary.json").read_text())["strain"]
        n = min(len(c[quantity]) for c in series)
        X = np.array([c[quantity][:n] for c in series])
        D = X - X.mean()
        var = float((D ** 2).mean())
        per_bin = strain / n
        row = {"eta": eta, "replicas": len(runs), "replica_std": float(X.mean(axis=1).std(ddof=1)),
               "halves_correlation": float(np.corrcoef(X[:, :n // 2].mean(1),
                                                       X[:, n // 2:].mean(1))[0, 1])}
        for w in windows:
            W = int(round(w / per_bin))
            acf = np.array([(D[:, :n - k] * D[:, k:]).mean() for k in range(W + 1)]) / var
            tau = 1 + 2 * acf[1:].sum()
            row[f"W{w:g}"] = {"acf": float(acf[-1]), "tau_int_strain": float(tau * per_bin),
                              "sigma": float(np.sqrt(var * tau / n))}
        rows.append(row)
    return rows


# ---------------------------------------------------------------- groups
# the error of a grid point run as k replicas (cohesive sweep, replicas = k):
# the larger of the runs' own errors combined and the replicas' scatter
# (sweep.replica_row), judged on disjoint groups of k replicas

def _summaries(folders: list[Path], eta: float) -> list[dict]:
    """The replicas' summaries of one state from several folders, one per seed."""
    seen: dict[int, dict] = {}
    for folder in folders:
        for path in sorted((folder / f"eta{eta:g}").glob("seed*/summary.json")):
            s = json.loads(path.read_text())
            seen.setdefault(s["seed"], {**s, "_dir": path.parent})
    return [seen[k] for k in sorted(seen)]


def _truncated(summary: dict, rdir: Path, strain: float) -> dict:
    """A replica's mu*, nu and their default errors from the first ``strain``
    of its production (its series.txt, the Python port of the default)."""
    col = _first_strain(_columns(rdir), summary, strain)
    out = dict(summary)
    for q in QUANTITIES:
        x, u = value_and_series(col, q)
        out[q], out[q + "_err"] = x, default_error(u)
    return out


def grouped(folders: list[Path], etas: list[float], k: int = 4, partitions: int = 2000,
            seed: int = 0, truncate: float | None = None) -> list[dict]:
    """r of replicated points: the replicas of a state cut into disjoint
    groups of k (a grid point of ``replicas = k`` each), each group's mean and
    error by :func:`cohesive.sweep.replica_row`, r over the groups as in
    :func:`rms_ratio`.  One partition of N replicas gives only N/k groups,
    whose r scatters widely (with 12 groups an honest error lands in
    0.8-1.25 about 6 times in 10); r is therefore given as sqrt(mean r^2)
    over ``partitions`` random partitions (seeded: reproducible), which
    keeps all the information of the N replicas, with the r of the
    partition in seed order beside it.  The same for the runs' own errors
    combined alone (``within``) and the scatter alone (``scatter``).  With
    ``truncate``, from the first ``truncate`` strain of each production (the
    replicas that kept their series.txt)."""
    sys.path.insert(0, str(ROOT / "analysis"))
    from cohesive.sweep import replica_row
    rng = np.random.default_rng(seed)
    rows = []
    for eta in etas:
        runs = _summaries(folders, eta)
        if truncate is not None:
            runs = [_truncated(s, s["_dir"], truncate) for s in runs
                    if (s["_dir"] / "series.txt").is_file()]
        n = len(runs)
        g = n // k
        if g < 3:
            continue
        cuts = [np.arange(g * k).reshape(g, k)] + [rng.permutation(n)[:g * k].reshape(g, k)
                                                   for _ in range(partitions)]
        for q in QUANTITIES:
            fake = [{"sweep": "s", "key": f"g_{j}", "group": "g", "replica": j, "run_dir": "",
                     q: s[q], q + "_err": s[q + "_err"]} for j, s in enumerate(runs)]
            r2 = {"default": [], "within": [], "scatter": []}
            for cut in cuts:
                agg = [replica_row([fake[j] for j in grp]) for grp in cut]
                x = [a[q] for a in agg]
                for name, col in (("default", q + "_err"), ("within", q + "_err_within"),
                                  ("scatter", q + "_err_scatter")):
                    r2[name].append(rms_ratio(x, [a[col] for a in agg]) ** 2)
            row = {"eta": eta, "quantity": q, "replicas": n, "k": k, "groups": g,
                   "partitions": partitions}
            for name, v in r2.items():
                row[f"r_{name}"] = math.sqrt(float(np.mean(v[1:])))
                row[f"r_{name}_seed_order"] = math.sqrt(v[0])
            row["pass"] = bool(0.8 <= row["r_default"] <= 1.25)
            rows.append(row)
    return rows


def markdown(res: dict) -> str:
    heads = {"err": "default", "err_autocorr": "autocorr.", "err_blocking": "blocking",
             "err_batch": "8 batches", "err_batch_ar1": "8 batches AR(1)",
             "block_err": "blocks of 1"}
    lines = ["| η | quantity | replicas | mean | replica std | "
             + " | ".join(f"σ {heads[e]} (mean) | rms {heads[e]}" for e in ESTIMATORS)
             + " | 0.8 ≤ rms ≤ 1.25 (default) |",
             "|---|---|---|---|---|" + "---|---|" * len(ESTIMATORS) + "---|"]
    for r in res["table"]:
        cells = " | ".join(f"{r['mean_' + e]:.4f} | {r['rms_' + e]:.2f}" for e in ESTIMATORS)
        lines.append(f"| {r['eta']:g} | {r['quantity']} | {r['replicas']} | {r['mean']:.4f} | "
                     f"{r['replica_std']:.4f} | {cells} | {'yes' if r['pass'] else 'NO'} |")
    lines += ["", "The default's r as bias x noise: r^2 = (replica std / rms sigma)^2 x "
              "<rms sigma^2 / sigma_i^2>; honest errors scatter r by +/- r_scatter.", "",
              "| η | quantity | r default | replica std / rms σ | noise factor | r_scatter |",
              "|---|---|---|---|---|---|"]
    for r in res["table"]:
        f = [r.get(k) for k in ("spread_over_sigma_rms", "sigma_noise_factor", "r_scatter")]
        lines.append(f"| {r['eta']:g} | {r['quantity']} | {r['rms_err']:.2f} | "
                     + " | ".join("n/a" if v is None else f"{v:.2f}" for v in f) + " |")
    return "\n".join(lines) + "\n"


def groups_report(args, etas: list[float]) -> int:
    """--groups: the replicated points' r, printed and (--groups-out) written."""
    folders = [Path(f) for f in (args.folders.split(",") if args.folders else [args.out])]
    rows = grouped(folders, etas, args.groups, truncate=args.truncate)
    part = f", the first {args.truncate:g} strain of each production" if args.truncate else ""
    lines = [f"replicated points of k = {args.groups} replicas (cohesive sweep), "
             f"from {', '.join(str(f) for f in folders)}{part}: r over disjoint groups, "
             f"sqrt(mean r^2) over {rows[0]['partitions'] if rows else 0} random "
             "partitions (in brackets: the partition in seed order)", "",
             "| η | quantity | replicas | groups | r default | r own errors combined | "
             "r scatter alone | 0.8 ≤ r ≤ 1.25 |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cell = lambda n: f"{r['r_' + n]:.2f} ({r['r_' + n + '_seed_order']:.2f})"
        lines.append(f"| {r['eta']:g} | {r['quantity']} | {r['replicas']} | {r['groups']} | "
                     f"{cell('default')} | {cell('within')} | {cell('scatter')} | "
                     f"{'yes' if r['pass'] else 'NO'} |")
    text = "\n".join(lines) + "\n"
    if args.groups_out:
        dest = Path(args.groups_out)
        dest.mkdir(parents=True, exist_ok=True)
        stem = f"groups{args.groups}" + (f"_T{args.truncate:g}" if args.truncate else "")
        (dest / f"{stem}.json").write_text(json.dumps(rows, indent=1) + "\n")
        (dest / f"{stem}.md").write_text(text)
    print(text)
    return 0 if rows and all(r["pass"] for r in rows) else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--seeds", type=int, default=10, help="replicas per state (default 10)")
    ap.add_argument("--first-seed", type=int, default=1, help="seeds first-seed ... first-seed + seeds - 1 (default 1)")
    ap.add_argument("--strain", type=float, default=PARAMS["strain"],
                    help=f"fixed production strain of each replica (default {PARAMS['strain']})")
    ap.add_argument("--etas", default=",".join(str(e) for e in STATES), help="states (default 0,30,70)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="runs at a time")
    ap.add_argument("--out", default=str(ROOT / "results" / "replicas"))
    ap.add_argument("--lmp", default=lmp_binary())
    ap.add_argument("--offline", action="store_true",
                    help="no runs: the rms of other estimators on the replicas' series.txt")
    ap.add_argument("--truncate", type=float, default=None,
                    help="with --offline or --groups: only the first TRUNCATE strain of each "
                    "production")
    ap.add_argument("--seed-range", default=None, metavar="FIRST:LAST",
                    help="with --offline: only the replicas of these seeds")
    ap.add_argument("--pooled", action="store_true",
                    help="no runs: the autocorrelation of nu pooled over the replicas' series.txt")
    ap.add_argument("--groups", type=int, default=0, metavar="K",
                    help="the error of grid points of K replicas (cohesive sweep replicas = K) "
                    "judged on disjoint groups of the replicas: with --folders of those "
                    "folders' replicas, running nothing; else after the runs, on --out")
    ap.add_argument("--folders", default=None, metavar="DIR,DIR",
                    help="with --groups: the replicas' folders (default --out)")
    ap.add_argument("--groups-out", default=None, metavar="DIR",
                    help="with --groups: also write groupsK.json and groupsK.md there")
    ap.add_argument("--deckdir", default=str(ROOT / "inputs"),
                    help="the decks (default inputs/; pass a copy to edit inputs/ while this runs)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    etas = [float(x) for x in args.etas.split(",")]
    if args.groups and args.folders:          # no runs: the replicas of those folders
        return groups_report(args, etas)
    if args.pooled:
        for r in pooled(out, etas):
            print(f"eta {r['eta']:g}: {r['replicas']} replicas, replica std {r['replica_std']:.5f}, "
                  f"halves correlation {r['halves_correlation']:+.2f}")
            for k, v in r.items():
                if k.startswith("W"):
                    print(f"   window {k[1:]} strain: acf {v['acf']:+.3f}, tau_int "
                          f"{v['tau_int_strain']:.2f} strain, sigma of one production {v['sigma']:.5f}")
        return 0
    if args.offline:
        seeds = (tuple(int(x) for x in args.seed_range.split(":")) if args.seed_range
                 else None)
        rows = offline(out, etas, args.truncate, seeds)
        print(f"production strain {args.truncate or 'as run'}: rms ratio per estimator")
        print("| η | quantity | replicas | " + " | ".join(OFFLINE) + " |")
        print("|---|---|---|" + "---|" * len(OFFLINE))
        for r in rows:
            print(f"| {r['eta']:g} | {r['quantity']} | {r['replicas']} | "
                  + " | ".join(f"{r[k]:.2f}" for k in OFFLINE) + " |")
        dev = [r["port_max_rel_dev"] for r in rows if r["port_max_rel_dev"] is not None]
        if dev:
            print(f"the Python default against the fix's own errors: largest relative deviation {max(dev):.1e}")
        return 0
    params = dict(PARAMS, strain=args.strain, max_strain=max(40, args.strain))
    tasks = [(eta, seed) for seed in range(args.first_seed, args.first_seed + args.seeds) for eta in etas]
    try:
        from tqdm import tqdm
    except ImportError:                      # progress bars are optional
        def tqdm(it, **_):
            return it
    results: dict[float, list[dict]] = {eta: [] for eta in etas}
    failed = []
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = {pool.submit(run_one, out, eta, seed, args.lmp, Path(args.deckdir), params): (eta, seed) for eta, seed in tasks}
        for fut in tqdm(futures, desc="replicas", total=len(futures)):
            eta, seed = futures[fut]
            try:
                results[eta].append(fut.result())
            except RuntimeError as err:
                failed.append(str(err))
    # every replica of the folder counts, also those of earlier calls with
    # other seeds (--first-seed), if they ran with the same production
    for eta in etas:
        seen = {s["seed"] for s in results[eta]}
        for path in sorted((out / f"eta{eta:g}").glob("seed*/summary.json")):
            s = json.loads(path.read_text())
            if s["seed"] not in seen and s.get("min_strain") == params["strain"]:
                results[eta].append(s)
    res = analyse(results, params)
    res["failed"] = failed
    out.mkdir(parents=True, exist_ok=True)
    (out / "replicas.json").write_text(json.dumps(res, indent=1) + "\n")
    (out / "replicas.md").write_text(markdown(res))
    print(markdown(res))
    for f in failed:
        print("FAILED:", f, file=sys.stderr)
    print(f"replicas: {'all states pass' if res['all_pass'] else 'NOT all states pass'} "
          f"(0.8 <= rms <= 1.25 for the default error of mu* and nu); {out / 'replicas.json'}")
    if args.groups:                           # then the replicated points of these replicas
        return groups_report(args, etas) or (1 if failed else 0)
    return 0 if res["all_pass"] and not failed else 1


if __name__ == "__main__":
    sys.exit(main())
