# SPDX-License-Identifier: GPL-2.0-or-later
"""The sweep runner (``cohesive sweep``) and the decks' checkpoints.

- a 2 x 2 grid (I x eta) of short shear runs through the runner in local mode:
  the table holds the four points with their parameters and finite results; a
  second call runs nothing; ``cohesive figures`` draws from the table;
- a run killed (SIGKILL) after a checkpoint, with dump frames written past it,
  then resumed by the runner, gives the same summary.json and the same dump
  files, byte for byte, as the same point run without interruption;
- the Slurm job array: ``bash -n``, its #SBATCH lines, and task 1 run with a
  stand-in ``srun`` that records its arguments and runs them;
- replicas (``replicas = k``): the seeds, keys and chains of the replicas, a
  grid point's row from its replicas (mean; the larger of their own errors
  combined and their scatter), one replicated point run end to end;
- campaign files and run folders the runner must refuse, and the deck's own
  refusals of resume without a checkpoint and checkpoints on route lammps;
- continuation (``continuation = true``): the chains of neighbours (for each
  I a chain over eta, the chains' first points linked along I), each
  continued point started with ``-var from`` its predecessor's run directory
  (its log reads that final.restart), a failed predecessor's successors from
  a random gas (said in stdout.txt and --list), resumed points that keep
  the start they had, the Slurm waves, the refusal on the chute deck;
  ``chain`` (the variables and order of the chains); the final states
  archived (final.restart.gz), from which a campaign moved to a new machine
  with only its committed files continues;
- ``cohesive sweep-compare`` on fake tables.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import INPUTS, LMP, REPO

sys.path.insert(0, str(REPO / "analysis"))
from cohesive import sweep  # noqa: E402
from cohesive.io import write_json  # noqa: E402

COHESIVE = [sys.executable, "-m", "cohesive"]
# short, soft runs: a strain of 2 at I = 0.2-0.3 takes about a second
TINY = """name = "tiny"
inputs = "{inputs}"
[[sweep]]
name = "shear"
deck = "shear"
vars = {{ n = 100, h0 = 1e-3, strain = 2, target_err = 0, maxtransient = 4, frames = 10 }}
grid = {{ I = [0.2, 0.3], eta = [0, 10] }}
checkpoint = 1
"""
# one point, production of 8 blocks with a checkpoint after each, 80 frames
ONE = """name = "one"
inputs = "{inputs}"
[[sweep]]
name = "shear"
deck = "shear"
vars = {{ n = 200, h0 = 1e-3, strain = 8, target_err = 0, maxtransient = 6, frames = 80, I = 0.3 }}
grid = {{ eta = [5] }}
checkpoint = 1
"""


def _env():
    # the installed package: its lmp entry point loads the plugin built beside it
    return dict(os.environ, OMP_NUM_THREADS="1")


def _cohesive(*args, cwd, check=True, **kw):
    proc = subprocess.run(COHESIVE + [str(a) for a in args], cwd=cwd, capture_output=True,
                          text=True, env=_env(), timeout=600, **kw)
    if check:
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return proc


def _campaign(tmp_path: Path, text: str, name: str = "campaign.toml") -> Path:
    path = tmp_path / name
    path.write_text(text.format(inputs=INPUTS))
    return path


@pytest.fixture(scope="module")
def tiny_grid(tmp_path_factory):
    work = tmp_path_factory.mktemp("sweep")
    camp = _campaign(work, TINY)
    proc = _cohesive("sweep", camp, "--results", work / "results", "--jobs", 2, cwd=work)
    return work, camp, proc


def test_tiny_grid_table(tiny_grid):
    work, camp, proc = tiny_grid
    table = work / "results" / "tiny" / "table.csv"
    rows = list(csv.DictReader(open(table)))
    assert sorted(r["key"] for r in rows) == sorted(
        ["I0.2_eta0", "I0.2_eta10", "I0.3_eta0", "I0.3_eta10"])
    for r in rows:
        # the parameters of the key are the run's, as its summary.json reports them
        run_dir = work / "results" / r["run_dir"]
        summary = json.loads((run_dir / "summary.json").read_text())
        assert r["key"] == f"I{summary['I']:g}_eta{summary['eta']:g}"
        assert float(r["I"]) == summary["I"] and float(r["eta"]) == summary["eta"]
        assert summary["n"] == 100 and summary["min_strain"] == 2
        assert float(r["mu_star"]) == pytest.approx(summary["mu_star"], rel=1e-12)
        for key in ("mu_star", "nu", "Z", "eps_p", "sliding_fraction", "mu_star_normal"):
            assert math.isfinite(float(r[key])), (r["key"], key, r[key])
        assert 0.5 < float(r["nu"]) < 0.9
        # checkpoints were written and the last one kept
        assert (run_dir / "checkpoint.state").is_file()
        assert (run_dir / "ckpt.restart").is_file()
        assert not (run_dir / "-p").exists()   # LAMMPS shell mkdir takes no options
    # cohesion raises mu* at both I (Fig. 6), a physics check the grid can make
    by = {(float(r["I"]), float(r["eta"])): float(r["mu_star"]) for r in rows}
    assert by[(0.2, 10)] > by[(0.2, 0)] and by[(0.3, 10)] > by[(0.3, 0)]


def test_second_call_runs_nothing(tiny_grid):
    work, camp, _ = tiny_grid
    stamps = {p: p.stat().st_mtime_ns for p in (work / "results").rglob("summary.json")}
    assert len(stamps) == 4
    t0 = time.perf_counter()
    proc = _cohesive("sweep", camp, "--results", work / "results", "--list", cwd=work)
    assert proc.stdout.count("done") == 4, proc.stdout
    _cohesive("sweep", camp, "--results", work / "results", "--quiet", cwd=work)
    assert time.perf_counter() - t0 < 30
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps


def test_figures_from_table(tiny_grid):
    work, camp, _ = tiny_grid
    proc = _cohesive("figures", camp, "--results", work / "results", cwd=work)
    out = work / "results" / "tiny" / "figures"
    res = json.loads((out / "reproduction.json").read_text())
    for name in ("fig6_friction_dilatancy.png", "fig7_mu_of_nu.png", "fig11_coordination.png"):
        assert (out / name).stat().st_size > 5000, name
    assert set(res["fits"]) == {"0", "10"}
    assert res["checks"] and all(c["verdict"] in ("agrees", "differs") for c in res["checks"])
    assert "| quantity | paper | ours |" in proc.stdout


def _last_step(path: Path) -> int:
    if not path.is_file():
        return -1
    lines = path.read_bytes().split(b"\n")
    steps = [int(lines[k + 1]) for k, line in enumerate(lines[:-1])
             if line.startswith(b"ITEM: TIMESTEP") and lines[k + 1].strip()]
    return steps[-1] if steps else -1


@pytest.fixture(scope="module")
def one_straight(tmp_path_factory):
    """The point of ONE run without interruption: the reference of the resumes."""
    work = tmp_path_factory.mktemp("straight")
    camp = _campaign(work, ONE)
    _cohesive("sweep", camp, "--results", work / "results", "--point", "shear/eta5", cwd=work)
    return work / "results" / "one" / "shear" / "eta5"


def _same_run(ref: Path, run_dir: Path) -> None:
    """Two runs of a point are the same run: every number of summary.json to
    the last bit (the wall times are the machine's), the dumps and blocks.dat
    byte for byte."""
    a = json.loads((ref / "summary.json").read_text())
    b = json.loads((run_dir / "summary.json").read_text())
    wall = {"wall_transient", "wall_production"}
    assert {k: v for k, v in a.items() if k not in wall} == {k: v for k, v in b.items() if k not in wall}
    assert wall <= set(a) and wall <= set(b)
    for name in ("dump.atoms.lammpstrj", "dump.contacts", "blocks.dat"):
        assert (ref / name).read_bytes() == (run_dir / name).read_bytes(), name
        assert (ref / name).stat().st_size > 0


def _kill_when(proc: subprocess.Popen, ready, timeout: float = 300) -> None:
    """SIGKILL the runner and its lmp once ready() holds (polled every 5 ms)."""
    try:
        deadline = time.time() + timeout
        while time.time() < deadline and proc.poll() is None and not ready():
            time.sleep(0.005)
        assert proc.poll() is None, "the run finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def _start_point(camp: Path, results: Path, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(COHESIVE + ["sweep", str(camp), "--results", str(results),
                                        "--point", "shear/eta5"], cwd=cwd, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def test_killed_run_resumes_exactly(tmp_path, one_straight):
    camp = _campaign(tmp_path, ONE)
    killed = tmp_path / "killed"
    run_dir = killed / "one" / "shear" / "eta5"
    def past_a_production_checkpoint():
        state = run_dir / "checkpoint.state"
        return (state.is_file() and "stage string production" in state.read_text()
                and _last_step(run_dir / "dump.atoms.lammpstrj") > sweep.checkpoint_step(run_dir))

    _kill_when(_start_point(camp, killed, tmp_path), past_a_production_checkpoint)
    assert not (run_dir / "summary.json").exists()
    ckpt = sweep.checkpoint_step(run_dir)
    assert _last_step(run_dir / "dump.atoms.lammpstrj") > ckpt   # frames to cut back

    proc = _cohesive("sweep", camp, "--results", killed, "--list", cwd=tmp_path)
    assert "resumable" in proc.stdout
    _cohesive("sweep", camp, "--results", killed, "--point", "shear/eta5", cwd=tmp_path)
    assert "resume:" in (run_dir / "stdout.txt").read_text(errors="replace")
    assert json.loads((run_dir / "timing.json").read_text())["resumed"] is True

    _same_run(one_straight, run_dir)
    # a production checkpoint needs the dumps: not parked
    assert not (run_dir / sweep.PARKED_ARCHIVE).exists()


def _committed_copy(src: Path, dst: Path) -> list[str]:
    """Copy of the folder src with only the files a commit of it keeps (the
    repository's .gitignore, as for results/<campaign>/<sweep>/<key>/);
    returns their names."""
    names = sorted(f.name for f in src.iterdir() if f.is_file())
    paths = [f"results/full/chute/Bog20/{name}" for name in names]
    res = subprocess.run(["git", "-C", str(REPO), "check-ignore", "--no-index", "--stdin"],
                         input="\n".join(paths), capture_output=True, text=True)
    assert res.returncode in (0, 1), res.stderr
    ignored = {Path(line).name for line in res.stdout.split()}
    dst.mkdir(parents=True)
    kept = [n for n in names if n not in ignored]
    for name in kept:
        shutil.copy2(src / name, dst / name)
    return kept


def test_parked_checkpoint_resumes_on_a_new_machine(tmp_path, one_straight):
    """A run killed in its transient, its folder reduced to what a commit of
    it keeps (no ckpt.restart, no log, no blocks.dat: only checkpoint.tar.gz
    beside the small files), resumes in a new results folder and gives the
    uninterrupted run to the last bit."""
    camp = _campaign(tmp_path, ONE)
    old = tmp_path / "machine1" / "one" / "shear" / "eta5"
    archive = old / sweep.PARKED_ARCHIVE

    def a_transient_checkpoint():
        return sweep.checkpoint_stage(old) == "transient"

    _kill_when(_start_point(camp, tmp_path / "machine1", tmp_path), a_transient_checkpoint)
    step = sweep.checkpoint_step(old)
    # parked by the runner within PARK_POLL of the checkpoint, or by --park
    proc = _cohesive("sweep", camp, "--results", tmp_path / "machine1", "--park", cwd=tmp_path)
    assert f"shear/eta5 at step {step}" in proc.stdout and sweep.PARKED_ARCHIVE in proc.stdout
    assert sweep.parked_step(old) == step
    blob = archive.read_bytes()
    assert sweep.park_checkpoint(old) == ("current", step)
    archive.unlink()
    assert sweep.park_checkpoint(old) == ("parked", step)
    assert archive.read_bytes() == blob          # no time stamps: same checkpoint, same bytes

    new = tmp_path / "machine2" / "one" / "shear" / "eta5"
    kept = _committed_copy(old, new)
    assert sweep.PARKED_ARCHIVE in kept and "params.json" in kept
    assert not {"ckpt.restart", "log.lammps", "blocks.dat", "stdout.txt"} & set(kept), kept
    proc = _cohesive("sweep", camp, "--results", tmp_path / "machine2", "--list", cwd=tmp_path)
    assert "resumable" in proc.stdout
    _cohesive("sweep", camp, "--results", tmp_path / "machine2", "--point", "shear/eta5",
              cwd=tmp_path)
    assert f"restored {new} at step {step}" in (new / "log.lammps").read_text()
    _same_run(one_straight, new)
    assert not (new / sweep.PARKED_ARCHIVE).exists()   # a finished point drops it
    proc = _cohesive("sweep", camp, "--results", tmp_path / "machine2", "--park", cwd=tmp_path)
    assert "nothing to park" in proc.stdout


def test_runner_parks_checkpoints_as_they_come(tmp_path, monkeypatch):
    """The runner packs each new checkpoint of a transient while the deck
    runs (a stand-in deck writing three, keeping a copy of the archive after
    each), and not the one of the production."""
    run_dir = tmp_path / "point"
    run_dir.mkdir()
    deck = tmp_path / "deck.sh"
    deck.write_text(
        "#!/bin/sh\nset -e\n"
        "ckpt() { echo \"restart $1\" > ckpt.restart; printf 'b %s\\n' $1 >> blocks.dat\n"
        "  printf 'variable ckpt_step equal %s\\nvariable stage string %s\\n' $1 $2 "
        "> checkpoint.state; sleep 0.5; mkdir after$1; cp checkpoint.tar.gz after$1/; }\n"
        "ckpt 100 transient; ckpt 200 transient; ckpt 300 production\n")
    deck.chmod(0o755)
    monkeypatch.setattr(sweep, "PARK_POLL", 0.05)
    point = sweep.Point(sweep="s", deck="shear", key="k", variables={}, grid={},
                        run_dir=run_dir, checkpoint=1.0, np=1)
    with open(tmp_path / "out.txt", "w") as out:
        assert sweep._run_parking([str(deck)], out, point) == 0
    assert sweep.parked_step(run_dir / "after100") == 100
    assert sweep.parked_step(run_dir / "after200") == 200
    assert sweep.parked_step(run_dir / "after300") == 200
    # what it packed: the three files as they were at step 200
    unpacked = tmp_path / "unpacked"
    unpacked.mkdir()
    shutil.copy(run_dir / "after200" / sweep.PARKED_ARCHIVE, unpacked)
    assert sweep.unpark_checkpoint(unpacked)
    assert (unpacked / "ckpt.restart").read_text() == "restart 200\n"
    assert (unpacked / "blocks.dat").read_text() == "b 100\nb 200\n"
    assert sweep.checkpoint_stage(unpacked) == "transient"
    # a local checkpoint wins over the archive
    assert not sweep.unpark_checkpoint(unpacked)


def test_truncate_dump_cuts_a_half_written_frame(tmp_path):
    frame = "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n" \
            "0 1\n0 1\n0 1\nITEM: ATOMS id x\n1 0.5\n2 0.25\n"
    full = frame.format(100) + frame.format(200)
    path = tmp_path / "d.lammpstrj"
    path.write_text(full + frame.format(300) + frame.format(400)[:60])
    assert sweep.truncate_dump(path, 200) == 2
    assert path.read_text() == full
    path.write_text(full + frame.format(300)[:-8])   # killed inside the atoms of step 300
    sweep.truncate_dump(path, 300)
    assert path.read_text() == full


def test_slurm_array(tmp_path):
    camp = _campaign(tmp_path, TINY)
    results = tmp_path / "results"
    proc = _cohesive("sweep", camp, "--results", results, "--slurm", cwd=tmp_path)
    script = results / "tiny" / "slurm" / "sweep.sbatch"
    assert "sbatch" in proc.stdout and str(script) in proc.stdout
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    text = script.read_text()
    assert "#SBATCH --array=1-4\n" in text
    assert "#SBATCH --ntasks=1\n" in text
    assert '--point "$point" --launcher srun' in text
    points = (results / "tiny" / "slurm" / "points.txt").read_text().split()
    assert sorted(points) == sorted(f"shear/I{i}_eta{e}" for i in (0.2, 0.3) for e in (0, 10))
    assert not list(results.rglob("summary.json")), "--slurm must run nothing"

    # task 1 of the array, with a stand-in srun that logs and runs its command
    bindir = tmp_path / "bin"
    bindir.mkdir()
    log = tmp_path / "srun.log"
    (bindir / "srun").write_text(f'#!/bin/sh\necho "srun $*" >> {log}\nshift 2\nexec "$@"\n')
    (bindir / "srun").chmod(0o755)
    env = dict(_env(), SLURM_ARRAY_TASK_ID="1", PATH=f"{bindir}:{os.environ['PATH']}")
    res = subprocess.run(["bash", str(script)], env=env, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    srun = log.read_text()
    assert srun.startswith("srun -n 1 ") and "-in " + str(INPUTS / "shear.in") in srun
    assert "-var checkpoint 1" in srun and "-var I 0.2 -var eta 0" in srun
    assert (results / "tiny" / points[0] / "summary.json").is_file()
    # the array written now holds only the 3 points left
    _cohesive("sweep", camp, "--results", results, "--slurm", cwd=tmp_path)
    assert "#SBATCH --array=1-3\n" in script.read_text()


BAD_CAMPAIGNS = [
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "foo"\n', "deck = 'foo'; accepted shear"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\ngrid = { I = 0.1 }\n',
     "grid.I must be a non-empty list"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "chute"\ncheckpoint = -5\n',
     "checkpoint = -5.0: the flow time between checkpoints must be >= 0"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nvars = { out = "y" }\n',
     "out is set by the runner"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nvars = { I = 0.1 }\n'
     'grid = { I = [0.1] }\n', "I is both in vars and in grid"),
    ('name = "x y"\n[[sweep]]\nname = "a"\ndeck = "shear"\n', "'name' must be a word"),
    ('name = "x"\n', "no [[sweep]] tables"),
    ('name = "x"\n[[sweep]\n', "not valid TOML"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\ncheckpoint = "often"\n',
     "checkpoint = 'often': the strain between checkpoints must be a number >= 0"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nnp = "two"\n',
     "np = 'two': MPI ranks per point, a whole number >= 1"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nreplicas = 0\n',
     "replicas = 0: must be a whole number >= 1"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nreplicas = 2.5\n',
     "replicas = 2.5: must be a whole number >= 1"),
    ('name = "x"\nreplicas = true\n[[sweep]]\nname = "a"\ndeck = "shear"\n',
     "replicas = True: must be a whole number >= 1"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nreplicas = 4\n'
     'grid = { seed = [1, 2] }\n', "the replicas set the seeds; give the first in vars.seed"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nreplicas = 4\n'
     'vars = { seed = "abc" }\n', "vars.seed = 'abc': the first seed of the replicas must be"),
    ('name = "x"\ncontinuation = true\n[[sweep]]\nname = "a"\ndeck = "shear"\n'
     'chain = ["h0"]\ngrid = { eta = [0, 1] }\n',
     "chain = ['h0']: one or two grid variables, the first the chains run along"),
    ('name = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\nchain = ["eta"]\n'
     'grid = { eta = [0, 1] }\n', "chain = ['eta'] needs continuation = true"),
    ('name = "x"\ncontinuation = true\n[[sweep]]\nname = "a"\ndeck = "shear"\n'
     'after = "b/eta0"\ngrid = { eta = [0, 1] }\n',
     "after = 'b/eta0': the point (SWEEP/KEY) of an earlier sweep"),
    ('name = "x"\ncontinuation = true\n[[sweep]]\nname = "a"\ndeck = "shear"\n'
     'grid = { eta = [0, 1] }\n[[sweep]]\nname = "b"\ndeck = "shear"\n'
     'after = "a/eta{I}"\ngrid = { eta = [0, 1] }\n',
     "after = 'a/eta{I}': KeyError('I') is not a grid variable of the sweep"),
    ('name = "x"\ncontinuation = true\n[[sweep]]\nname = "a"\ndeck = "shear"\n'
     'grid = { eta = [0, 1] }\n[[sweep]]\nname = "b"\ndeck = "shear"\n'
     'after = "a/eta{eta}"\ngrid = { eta = [0, 2] }\n',
     "after = 'a/eta{eta}' gives a/eta2 for eta2, not a point of an earlier sweep"),
    ('name = "x"\n[figures]\nshear = ["b"]\n[[sweep]]\nname = "a"\ndeck = "shear"\n',
     "[figures] shear = ['b']: a list of this campaign's sweeps (a)"),
    ('name = "x"\n[figures]\nbands = ["a"]\n[[sweep]]\nname = "a"\ndeck = "shear"\n',
     "[figures] bands: accepted roles shear, frictionless, walls, chute"),
]


@pytest.mark.parametrize("text, expected", BAD_CAMPAIGNS, ids=[e for _, e in BAD_CAMPAIGNS])
def test_bad_campaign(tmp_path, text, expected):
    path = tmp_path / "bad.toml"
    path.write_text(f'inputs = "{INPUTS}"\n' + text)
    proc = _cohesive("sweep", path, "--results", tmp_path / "r", check=False, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith("cohesive sweep: error:") and expected in proc.stderr, \
        proc.stderr
    assert not (tmp_path / "r").exists()


def test_point_folder_of_other_parameters_is_refused(tiny_grid, tmp_path):
    work, camp, _ = tiny_grid
    other = _campaign(tmp_path, TINY.replace("strain = 2", "strain = 3"))
    proc = _cohesive("sweep", other, "--results", work / "results", check=False, cwd=tmp_path)
    assert proc.returncode == 2 and "holds a run with other parameters" in proc.stderr


def _deck(tmp_path, *var):
    cmd = [LMP, "-in", str(INPUTS / "shear.in"), "-nocite", "-var", "deckdir", f"{INPUTS}/",
           "-var", "out", str(tmp_path / "out")] + list(var)
    return subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=60)


def test_deck_resume_without_checkpoint(tmp_path):
    proc = _deck(tmp_path, "-var", "resume", "yes")
    assert proc.returncode == 1
    assert "ERROR: resume yes: " in proc.stdout and "ckpt.restart not found" in proc.stdout


def test_deck_checkpoint_needs_route_project(tmp_path):
    proc = _deck(tmp_path, "-var", "route", "lammps", "-var", "checkpoint", "2")
    assert proc.returncode == 1
    assert "ERROR: variable checkpoint = 2: checkpoints need route project" in proc.stdout


def test_campaign_files_of_the_repository(tmp_path):
    """The reduced grid as docs/reproduction.md states it; the full grid of
    section 4.4 (6 I x 36 eta, 0 <= eta <= 85, h0 = 1e-5) as one Slurm array."""
    reduced = sweep.load_campaign(INPUTS / "campaigns" / "reduced.toml", results=tmp_path)
    grid = [p for p in reduced.points if p.sweep == "plane_shear" and p.replica == 0]
    assert len(grid) == 36
    # 4 replicas in the plane-shear sweeps, single runs between walls and down the chute
    for p in reduced.points:
        assert p.replicas == (1 if p.deck in ("walls", "chute") else 4), p.ident
    assert {p.variables["I"] for p in grid} == {"0.01", "0.025", "0.05", "0.1", "0.2", "0.3"}
    assert {p.variables["h0"] for p in grid} == {"1e-05"}
    # production to a target error of mu*, continued from the neighbours (but the chute)
    for p in reduced.points:
        assert p.continuation == (p.deck != "chute"), p.ident
        if p.deck != "chute":
            v = p.variables
            assert (v["target_err"], v["min_strain"], v["max_strain"]) == ("0.02", "10", "20")
            assert "strain" not in v and "from" not in v
    roots = [p.ident for p in reduced.points if p.continuation and p.predecessor is None]
    seeds = [""] + [f"_seed{s}" for s in (3026, 4026, 5026)]
    assert sorted(roots) == sorted([f"plane_shear/I0.01_eta0{s}" for s in seeds]
                                   + [f"small_eta/eta0.5{s}" for s in seeds]
                                   + [f"frictionless/eta0{s}" for s in seeds] + ["walls/point"])
    # reduced_fixed: the same points, a fixed strain of 10 from random gases
    fixed = sweep.load_campaign(INPUTS / "campaigns" / "reduced_fixed.toml", results=tmp_path)
    assert fixed.name == "reduced_fixed"
    single = [p for p in reduced.points if p.replica == 0]
    assert [p.ident for p in fixed.points] == [p.ident for p in single]
    for p, q in zip(fixed.points, single):
        assert not p.continuation and p.predecessor is None
        if p.deck != "chute":
            assert (p.variables["target_err"], p.variables["min_strain"]) == ("0", "10")
        drop = ("target_err", "max_strain")
        assert {k: v for k, v in p.variables.items() if k not in drop} == \
            {k: v for k, v in q.variables.items() if k not in drop}
    full = sweep.load_campaign(INPUTS / "campaigns" / "full.toml", results=tmp_path)
    grid = [p for p in full.points if p.sweep == "plane_shear"]
    etas = sorted({float(p.variables["eta"]) for p in grid})
    # issue 16: 6 I x 12 eta, 4 replicas, continued along eta then I
    assert len(grid) == 288 and len(etas) == 12 and etas[0] == 0 and etas[-1] == 85
    assert {p.replica for p in grid} == {0, 1, 2, 3}
    assert {p.variables["h0"] for p in grid} == {"1e-05"} and {p.variables["n"] for p in grid} == {"800"}
    assert {p.variables["target_err"] for p in grid} == {"0.04"}
    heads = [p for p in grid if p.predecessor is None]
    assert len(heads) == 4 and all(float(p.variables["I"]) == 0.01 for p in heads)
    assert all(p.continuation for p in grid)
    stiff = {p.key: (p.predecessor or "").split("/")[-1] for p in full.points
             if p.sweep == "chute_stiffness"}
    assert stiff == {"Bog0_h00.0001": "", "Bog0_h01e-05": "Bog0_h00.0001",
                     "Bog100_h00.0001": "Bog0_h00.0001", "Bog100_h01e-05": "Bog100_h00.0001"}
    # the stiffest point, a sweep of its own on 2 ranks, continues the chain
    (stiffest,) = [p for p in full.points if p.sweep == "chute_stiffness_1e-6"]
    assert stiffest.predecessor == "chute_stiffness/Bog100_h01e-05" and stiffest.np == 2
    # the chute: one chain along Bo_g after the study's Bo_g = 0 flow; each ramp
    # continues the chute point of its Bo_g
    # continues the relaxed point of its Bo_g, and each relaxed point the chute
    # point of its Bo_g, with the tighter steady test
    chute_pred = {p.ident: p.predecessor for p in full.points
                  if p.sweep in ("chute", "chute_relaxed", "chute_ramps")}
    assert chute_pred["chute/Bog0"] == "chute_stiffness/Bog0_h01e-05"
    assert chute_pred["chute/Bog200"] == "chute/Bog150"
    assert chute_pred["chute_relaxed/Bog50"] == "chute/Bog50"
    assert chute_pred["chute_ramps/Bog100_ramp0.02"] == "chute_relaxed/Bog100"
    assert len(chute_pred) == 18
    relaxed = [p for p in full.points if p.sweep == "chute_relaxed"]
    assert {(p.variables["steadytol"], p.variables["steadyblocks"], p.np) for p in relaxed} \
        == {("0.005", "12", 2)}
    # the chute sweeps that have not run checkpoint their transient (and ramp)
    # every 50 sqrt(d/g); the study's first four ran without (params.json: 0)
    ckpt = {p.sweep: p.checkpoint for p in full.points if p.deck == "chute"}
    assert ckpt == {"chute_stiffness": 0.0, "chute_stiffness_1e-6": 50.0, "chute": 50.0,
                    "chute_relaxed": 50.0, "chute_ramps": 50.0}
    cmd = sweep.point_command(full, next(p for p in full.points if p.ident == "chute/Bog20"),
                              resume=True, launcher="mpirun")
    assert cmd[cmd.index("checkpoint") + 1] == "50" and cmd[cmd.index("resume") + 1] == "yes"
    # the sweeps ask for different numbers of ranks: submitted one by one (--sweep)
    with pytest.raises(sweep.CampaignError, match="ask for different"):
        sweep.write_slurm(full)
    full.every_point, full.points = full.points, grid
    script = sweep.write_slurm(full)
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    # continued points go in waves (each after the one before): 12 eta + 6 I - 1
    assert f"the {len(grid)} points not done" in script.read_text()
    assert "in 17 waves" in script.read_text()



# ---------------------------------------------------------------- continuation

#: the tiny grid, each point continued from its neighbour
CHAINED = TINY.replace('name = "tiny"\n', 'name = "chained"\ncontinuation = true\n')


def _points(text: str, tmp_path: Path) -> dict:
    camp = sweep.load_campaign(_campaign(tmp_path, text), results=tmp_path / "r")
    return {p.ident: p for p in camp.points}


def test_chain_order(tmp_path):
    """For each I a chain over increasing eta, the chains' first points linked
    along increasing I, whatever the order of the grid's lists; other grid
    variables (seed) are separate families; without continuation nothing."""
    text = CHAINED.replace("grid = {{ I = [0.2, 0.3], eta = [0, 10] }}",
                           "grid = {{ seed = [1, 2], I = [0.3, 0.1, 0.2], eta = [10, 0, 5] }}")
    pts = _points(text, tmp_path)
    assert len(pts) == 18
    for seed in (1, 2):
        pred = {k.split("/")[1].replace(f"seed{seed}_", ""): (v.predecessor or "").split("/")[-1]
                .replace(f"seed{seed}_", "") for k, v in pts.items() if f"seed{seed}_" in k}
        assert pred == {
            "I0.1_eta0": "", "I0.1_eta5": "I0.1_eta0", "I0.1_eta10": "I0.1_eta5",
            "I0.2_eta0": "I0.1_eta0", "I0.2_eta5": "I0.2_eta0", "I0.2_eta10": "I0.2_eta5",
            "I0.3_eta0": "I0.2_eta0", "I0.3_eta5": "I0.3_eta0", "I0.3_eta10": "I0.3_eta5"}
    assert all(p.continuation for p in pts.values())
    # the waves of a fresh campaign: the wavefront of the (I, eta) grid, so
    # that after the first point 2, then 3 points can run at once
    todo = list(pts.values())
    levels = sweep.chain_levels(todo, {p: "new" for p in pts})
    assert levels["shear/seed1_I0.1_eta0"] == 0 and levels["shear/seed2_I0.1_eta0"] == 0
    assert levels["shear/seed1_I0.3_eta10"] == 4
    assert sorted(v for k, v in levels.items() if "seed1" in k) == [0, 1, 1, 2, 2, 2, 3, 3, 4]
    # a finished predecessor frees its successors (a resumed point waits for nothing)
    states = {p: "new" for p in pts}
    states["shear/seed1_I0.1_eta0"] = "analyze"
    states["shear/seed1_I0.2_eta0"] = "resumable"
    waits = sweep.pending_predecessors(todo, states)
    assert "shear/seed1_I0.1_eta5" not in waits and "shear/seed1_I0.2_eta0" not in waits
    assert waits["shear/seed1_I0.3_eta0"] == "shear/seed1_I0.2_eta0"
    # eta alone: one chain; a sweep may turn the campaign's continuation off
    text = CHAINED + ('[[sweep]]\nname = "b"\ndeck = "shear"\ngrid = {{ eta = [3, 1, 2] }}\n'
                      '[[sweep]]\nname = "c"\ndeck = "shear"\ncontinuation = false\n'
                      'grid = {{ eta = [1, 2] }}\n')
    pts = _points(text, tmp_path)
    assert [pts[f"b/eta{e}"].predecessor for e in (1, 2, 3)] == [None, "b/eta1", "b/eta2"]
    assert not pts["c/eta2"].continuation and pts["c/eta2"].predecessor is None
    assert all(p.predecessor is None for p in _points(TINY, tmp_path).values())
    # chain = [...]: along and across in the order of the grid lists (a
    # stiffness study from soft to stiff, the heads linked along Bo_g)
    text = CHAINED + ('[[sweep]]\nname = "k"\ndeck = "shear"\nchain = ["h0", "eta"]\n'
                      'grid = {{ h0 = [1e-4, 1e-5, 1e-6], eta = [70, 0] }}\n')
    pts = _points(text, tmp_path)
    pred = {k[2:]: (v.predecessor or "")[2:] for k, v in pts.items() if k.startswith("k/")}
    # after = SWEEP/KEY: a sweep's first point continues a point of an earlier sweep
    later = _points(text + ('[[sweep]]\nname = "z"\ndeck = "shear"\nafter = "k/h01e-06_eta0"\n'
                            'grid = {{ eta = [5, 6] }}\n'), tmp_path)
    assert later["z/eta5"].predecessor == "k/h01e-06_eta0"
    assert later["z/eta6"].predecessor == "z/eta5"
    # a pattern: every point continues its own point of the earlier sweep
    ramps = _points(text + ('[[sweep]]\nname = "r"\ndeck = "shear"\n'
                            'after = "k/h01e-05_eta{{eta}}"\n'
                            'grid = {{ eta = [0, 70], ramp = [-1, 1] }}\n'), tmp_path)
    assert {k: v.predecessor for k, v in ramps.items() if k.startswith("r/")} == {
        "r/eta0_ramp-1": "k/h01e-05_eta0", "r/eta0_ramp1": "k/h01e-05_eta0",
        "r/eta70_ramp-1": "k/h01e-05_eta70", "r/eta70_ramp1": "k/h01e-05_eta70"}
    assert pred == {"h00.0001_eta70": "", "h01e-05_eta70": "h00.0001_eta70",
                    "h01e-06_eta70": "h01e-05_eta70", "h00.0001_eta0": "h00.0001_eta70",
                    "h01e-05_eta0": "h00.0001_eta0", "h01e-06_eta0": "h01e-05_eta0"}


@pytest.fixture(scope="module")
def chained_grid(tmp_path_factory):
    work = tmp_path_factory.mktemp("chained")
    camp = _campaign(work, CHAINED)
    _cohesive("sweep", camp, "--results", work / "results", "--jobs", 2, "--quiet", cwd=work)
    return work, camp


def _start_lines(run_dir: Path) -> list[str]:
    return [ln for ln in (run_dir / "stdout.txt").read_text(errors="replace").splitlines()
            if ln.startswith("### ")]


def test_continued_points_start_from_their_predecessor(chained_grid):
    work, camp = chained_grid
    root = work / "results" / "chained" / "shear"
    expected = {"I0.2_eta0": None, "I0.2_eta10": "I0.2_eta0", "I0.3_eta0": "I0.2_eta0",
                "I0.3_eta10": "I0.3_eta0"}
    rows = {r["key"]: r for r in json.loads((root.parent / "table.json").read_text())}
    assert set(rows) == set(expected)
    for key, pred in expected.items():
        run_dir = root / key
        (line,) = _start_lines(run_dir)
        log = (run_dir / "log.lammps").read_text(errors="replace")
        params = json.loads((run_dir / "params.json").read_text())
        timing = json.loads((run_dir / "timing.json").read_text())
        summary = json.loads((run_dir / "summary.json").read_text())
        assert (run_dir / "final.restart").is_file()
        read = re.findall(r"^read_restart\s+(\S*final\.restart)$", log, re.M)
        if pred is None:
            assert " -var from " not in line and "random gas (the first point" in line
            assert read == [] and "fix             closing" in log    # closed a random gas
            assert params["start"] == {"from": None, "planned": None,
                                       "note": "random gas (the first point of its chain)"}
            assert rows[key]["predecessor"] == ""
        else:
            # the command names the predecessor's run directory (relative to
            # the point's own: the folder may move between kill and resume) ...
            assert f" -var from ../{pred} " in line and f"start (from shear/{pred})" in line
            # ... and the deck read its final state (no closing of a random gas)
            assert read == [f"../{pred}/final.restart"] and "Reading restart file" in log
            assert "fix             closing" not in log
            assert params["start"]["from"] == f"shear/{pred}" == params["start"]["planned"]
            assert timing["from"] == f"shear/{pred}" and summary["from"] == f"../{pred}"
            assert rows[key]["predecessor"] == f"shear/{pred}"
        # the table's new columns
        for col in ("stop_rule", "strain", "min_strain", "time_to_steady", "wall_transient",
                    "wall_production", "predecessor", "start"):
            assert col in rows[key], (key, col)
        assert rows[key]["strain"] == summary["strain"] >= 2       # the production done
        assert rows[key]["stop_rule"] == "min_strain"
    proc = _cohesive("sweep", camp, "--results", work / "results", "--list", cwd=work)
    assert "done       shear/I0.3_eta10  [from shear/I0.3_eta0]" in proc.stdout, proc.stdout


def test_continuation_from_the_committed_archive(chained_grid, tmp_path):
    """A continued point's final state is archived (final.restart.gz, the same
    bytes); a campaign moved to a new machine with only the committed files
    (small outputs and the archive) continues its successors from it."""
    work, camp = chained_grid
    root = work / "results" / "chained" / "shear"
    import gzip
    for key in ("I0.2_eta0", "I0.2_eta10", "I0.3_eta0", "I0.3_eta10"):
        with gzip.open(root / key / "final.restart.gz", "rb") as fh:
            assert fh.read() == (root / key / "final.restart").read_bytes()
    # the new machine: what git would carry of the chain's first point only
    moved = tmp_path / "results" / "chained" / "shear"
    (moved / "I0.2_eta0").mkdir(parents=True)
    for name in ("params.json", "summary.json", "analysis.json", "timing.json",
                 "final.restart.gz"):
        (moved / "I0.2_eta0" / name).write_bytes((root / "I0.2_eta0" / name).read_bytes())
    _cohesive("sweep", camp, "--results", tmp_path / "results", "--jobs", 2, "--quiet",
              cwd=tmp_path)
    for key in ("I0.2_eta10", "I0.3_eta0"):
        (line,) = _start_lines(moved / key)
        assert " -var from ../I0.2_eta0 " in line and "start (from shear/I0.2_eta0)" in line
        log = (moved / key / "log.lammps").read_text(errors="replace")
        assert "Reading restart file" in log and "fix             closing" not in log
        # the same start gives the same run as on the first machine
        a = json.loads((moved / key / "summary.json").read_text())
        b = json.loads((root / key / "summary.json").read_text())
        assert a["mu_star"] == b["mu_star"] and a["steps"] == b["steps"]
    assert (moved / "I0.2_eta0" / "final.restart").read_bytes() == \
        (root / "I0.2_eta0" / "final.restart").read_bytes()


def test_restore_final_state_from_concurrent_successors(tmp_path):
    """Successors that start at once (--jobs) decompress the same archive
    together: every one finds final.restart, with the archive's bytes."""
    import gzip
    from concurrent.futures import ThreadPoolExecutor
    data = os.urandom(1 << 20)
    with gzip.open(tmp_path / sweep.FINAL_ARCHIVE, "wb") as fh:
        fh.write(data)
    for _ in range(5):
        (tmp_path / "final.restart").unlink(missing_ok=True)
        with ThreadPoolExecutor(8) as pool:
            ok = list(pool.map(lambda _: sweep.restore_final_state(tmp_path), range(8)))
        assert ok == [True] * 8
        assert (tmp_path / "final.restart").read_bytes() == data
    assert not list(tmp_path.glob("*.tmp"))


def _failing_lmp(tmp_path: Path, pattern: str) -> Path:
    """An lmp that fails for the points whose command matches `pattern`."""
    path = tmp_path / "lmp-failing"
    path.write_text(f'#!/bin/sh\ncase " $* " in *"{pattern}"*) echo "ERROR: injected failure"; '
                    f'exit 3;; esac\nexec {LMP} "$@"\n')
    path.chmod(0o755)
    return path


def test_failed_predecessor_and_resumed_points_keep_their_start(tmp_path):
    camp = _campaign(tmp_path, CHAINED)
    results = tmp_path / "results"
    root = results / "chained" / "shear"
    # the chain's first point fails: its two successors start from random gases
    env = dict(_env(), COHESIVE_LMP=str(_failing_lmp(tmp_path, " -var I 0.2 -var eta 0 ")))
    proc = subprocess.run(COHESIVE + ["sweep", str(camp), "--results", str(results), "--jobs",
                                      "2", "--quiet"], cwd=tmp_path, capture_output=True,
                          text=True, env=env, timeout=600)
    assert proc.returncode == 2 and "1 point(s) failed" in proc.stderr, proc.stderr
    assert "shear/I0.2_eta0: lmp exited with 3" in proc.stderr
    note = "random gas: the predecessor shear/I0.2_eta0 failed"
    assert f"shear/I0.3_eta0: {note}" in proc.stderr
    for key in ("I0.2_eta10", "I0.3_eta0"):
        (line,) = _start_lines(root / key)
        assert f"start ({note})" in line and " -var from " not in line
        log = (root / key / "log.lammps").read_text(errors="replace")
        assert "fix             closing" in log and not re.search(r"^read_restart.*final", log, re.M)
        assert json.loads((root / key / "params.json").read_text())["start"] == \
            {"from": None, "planned": "shear/I0.2_eta0", "note": note}
    (line,) = _start_lines(root / "I0.3_eta10")
    assert " -var from ../I0.3_eta0 " in line
    listing = _cohesive("sweep", camp, "--results", results, "--list", cwd=tmp_path).stdout
    assert "failed     shear/I0.2_eta0" in listing and f"done       shear/I0.3_eta0  [{note}]" in listing

    # make two points resumable (their checkpoints kept, summary and analysis
    # gone) and run the campaign again with the real lmp: the failed point
    # reruns; the resumed points keep their start, the random gas of I0.3_eta0
    # although its predecessor is finished now, and -var from ../I0.3_eta0 of
    # I0.3_eta10 (the deck refuses a checkpoint resumed with another from)
    ref = json.loads((root / "I0.3_eta10" / "summary.json").read_text())
    for key in ("I0.3_eta0", "I0.3_eta10"):
        for name in ("summary.json", "analysis.json"):
            (root / key / name).unlink()
    listing = _cohesive("sweep", camp, "--results", results, "--list", cwd=tmp_path).stdout
    assert "resumable  shear/I0.3_eta10  [from shear/I0.3_eta0]" in listing
    _cohesive("sweep", camp, "--results", results, "--jobs", 2, "--quiet", cwd=tmp_path)
    first = _start_lines(root / "I0.2_eta0")[-1]
    assert "start (random gas (the first point of its chain))" in first
    resumed = _start_lines(root / "I0.3_eta0")[-1]
    assert f"resume ({note})" in resumed and " -var from " not in resumed
    resumed = _start_lines(root / "I0.3_eta10")[-1]
    assert "resume (from shear/I0.3_eta0)" in resumed and " -var from ../I0.3_eta0 " in resumed
    assert len(_start_lines(root / "I0.2_eta10")) == 1         # done: not run again
    assert json.loads((root / "I0.3_eta0" / "params.json").read_text())["start"]["note"] == note
    timing = json.loads((root / "I0.3_eta10" / "timing.json").read_text())
    assert timing["resumed"] is True and timing["from"] == "shear/I0.3_eta0"
    wall = {"wall_transient", "wall_production"}
    got = json.loads((root / "I0.3_eta10" / "summary.json").read_text())
    assert {k: v for k, v in got.items() if k not in wall} == \
        {k: v for k, v in ref.items() if k not in wall}
    rows = {r["key"]: r for r in json.loads((root.parent / "table.json").read_text())}
    assert len(rows) == 4 and rows["I0.3_eta0"]["predecessor"] == ""
    assert rows["I0.3_eta10"]["predecessor"] == "shear/I0.3_eta0"


def _decks_folder(tmp_path: Path, chute_text: str) -> Path:
    """A decks folder with the repository's lib/ and shear deck and a stand-in chute.in."""
    inputs = tmp_path / "decks"
    inputs.mkdir()
    (inputs / "lib").symlink_to(INPUTS / "lib")
    (inputs / "shear.in").symlink_to(INPUTS / "shear.in")
    (inputs / "chute.in").write_text(chute_text)
    return inputs


CHUTE = 'name = "x"\ninputs = "{inputs}"\n{top}[[sweep]]\nname = "c"\ndeck = "chute"\n' \
        'checkpoint = 0\n{sweep}grid = {{ Bog = [0, 10] }}\n'


@pytest.mark.parametrize("top, sw", [("", "continuation = true\n"),
                                     ("continuation = true\n", "")],
                         ids=["sweep", "campaign-wide"])
def test_continuation_refused_on_the_chute_deck(tmp_path, top, sw):
    inputs = _decks_folder(tmp_path, "# a chute deck without continuation\n")
    path = tmp_path / "c.toml"
    path.write_text(CHUTE.format(inputs=inputs, top=top, sweep=sw))
    proc = _cohesive("sweep", path, "--results", tmp_path / "r", check=False, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.startswith("cohesive sweep: error:")
    assert "sweep 1 (c): continuation = true, but the chute deck" in proc.stderr
    assert "does not take -var from" in proc.stderr
    assert "set continuation = false in this sweep" in proc.stderr
    assert not (tmp_path / "r").exists()
    # the sweep's own false wins over the campaign's true
    path.write_text(CHUTE.format(inputs=inputs, top=top, sweep="continuation = false\n"))
    proc = _cohesive("sweep", path, "--results", tmp_path / "r", "--list", cwd=tmp_path)
    assert proc.stdout.count("new") == 2
    # a chute deck that takes -var from is accepted
    (inputs / "chute.in").write_text('if "${fromgas} == 0" then "jump SELF continuation"\n')
    path.write_text(CHUTE.format(inputs=inputs, top=top, sweep=sw))
    proc = _cohesive("sweep", path, "--results", tmp_path / "r", "--list", cwd=tmp_path)
    assert "new        c/Bog10  [after c/Bog0]" in proc.stdout, proc.stdout
    # the repository's chute deck, as long as it does not take -var from
    if not sweep.deck_takes_from(INPUTS, "chute"):
        path.write_text(CHUTE.format(inputs=INPUTS, top=top, sweep=sw))
        proc = _cohesive("sweep", path, "--results", tmp_path / "r", check=False, cwd=tmp_path)
        assert proc.returncode == 2 and "does not take -var from" in proc.stderr


@pytest.mark.parametrize("text, expected", [
    ('continuation = "yes"\n', "continuation = 'yes': must be true or false"),
    ('continuation = true\nvars = { from = "x" }\n', "from is set by the runner"),
], ids=["not a boolean", "from in vars"])
def test_bad_continuation(tmp_path, text, expected):
    path = tmp_path / "bad.toml"
    path.write_text(f'inputs = "{INPUTS}"\nname = "x"\n[[sweep]]\nname = "a"\ndeck = "shear"\n'
                    + text)
    proc = _cohesive("sweep", path, "--results", tmp_path / "r", check=False, cwd=tmp_path)
    assert proc.returncode == 2 and expected in proc.stderr, proc.stderr


def test_deck_from_takes_a_path_with_dots(tmp_path):
    """-var from names a run folder as the runner does (../I0.1_eta0): the deck
    looks for its final.restart (LAMMPS's if compared words only: stod)."""
    proc = _deck(tmp_path, "-var", "from", "../I0.1_no-such")
    assert proc.returncode == 1
    assert ("ERROR: variable from = ../I0.1_no-such: ../I0.1_no-such/final.restart not found"
            in proc.stdout), proc.stdout[-1500:]


def test_slurm_waves_of_continued_points(tmp_path):
    camp = sweep.load_campaign(_campaign(tmp_path, CHAINED), results=tmp_path / "results")
    submit = sweep.write_slurm(camp)
    folder = submit.parent
    assert submit.name == "submit.sh"
    waves = [(folder / f"points.{k}.txt").read_text().split() for k in range(3)]
    assert waves == [["shear/I0.2_eta0"], ["shear/I0.2_eta10", "shear/I0.3_eta0"],
                     ["shear/I0.3_eta10"]]
    assert not (folder / "points.3.txt").exists()
    sbatch = folder / "sweep.sbatch"
    for script in (submit, sbatch):
        assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    assert "#SBATCH --array=1-1\n" in sbatch.read_text()
    # submit.sh with a stand-in sbatch: each wave after the one before
    bindir = tmp_path / "bin"
    bindir.mkdir()
    log = tmp_path / "sbatch.log"
    (bindir / "sbatch").write_text(f'#!/bin/sh\necho "$*" >> {log}\n'
                                   f'echo "$(wc -l < {log});cluster"\n')
    (bindir / "sbatch").chmod(0o755)
    res = subprocess.run(["bash", str(submit)], capture_output=True, text=True,
                         env=dict(os.environ, PATH=f"{bindir}:{os.environ['PATH']}"))
    assert res.returncode == 0, res.stderr
    calls = log.read_text().splitlines()
    assert calls == [f"--parsable --array=1-1 {sbatch} {folder / 'points.0.txt'}",
                     f"--parsable --array=1-2 --dependency=afterany:1 {sbatch} "
                     f"{folder / 'points.1.txt'}",
                     f"--parsable --array=1-1 --dependency=afterany:2 {sbatch} "
                     f"{folder / 'points.2.txt'}"]
    assert "wave 2: job 3, 1 point(s)" in res.stdout
    # a task of wave 1 reads its line from the wave's file (stand-in python)
    text = sbatch.read_text().replace(sys.executable, "echo")
    (folder / "echo.sbatch").write_text(text)
    res = subprocess.run(["bash", str(folder / "echo.sbatch"), str(folder / "points.1.txt")],
                         capture_output=True, text=True,
                         env=dict(os.environ, SLURM_ARRAY_TASK_ID="2"))
    assert res.returncode == 0 and '--point shear/I0.3_eta0 --launcher srun' in res.stdout


# ---------------------------------------------------------------- sweep-compare


def _row(key, **kw):
    row = {"sweep": "plane_shear", "key": key, "deck": "shear", "predecessor": "",
           "stop_rule": "min_strain", "resumed": False}
    row.update(kw)
    return row


#: A: fixed strain from random gases; B: target error with continuation
FAKE_A = [
    _row("I0.1_eta0", strain=10.0, time_to_steady=6.0, lmp_seconds=100.0, wall_transient=50.0,
         wall_production=40.0, mu_star=0.400, mu_star_err=0.004, nu=0.800, nu_err=0.001),
    _row("I0.1_eta10", strain=10.0, time_to_steady=8.0, lmp_seconds=200.0, mu_star=0.60,
         mu_star_err=0.01, nu=0.750, nu_err=None, nu_err_reason="too short"),
    _row("I0.1_eta70", strain=10.0, time_to_steady=5.0, lmp_seconds=300.0, resumed=True,
         wall_transient=100.0, wall_production=150.0, mu_star=1.50, mu_star_err=0.07,
         nu=0.600, nu_err=0.002),
    _row("I0.1_eta99", strain=10.0, time_to_steady=5.0, lmp_seconds=10.0, mu_star=2.0,
         mu_star_err=None, nu=0.5, nu_err=None),
    _row("I0.1_only_a", strain=10.0, time_to_steady=5.0, lmp_seconds=10.0),
]
FAKE_B = [
    _row("I0.1_eta0", strain=10.0, time_to_steady=4.0, lmp_seconds=60.0, mu_star=0.404,
         mu_star_err=0.004, nu=0.801, nu_err=0.001),
    _row("I0.1_eta10", strain=10.0, time_to_steady=4.0, lmp_seconds=150.0, mu_star=0.70,
         mu_star_err=0.01, nu=0.751, nu_err=0.001, predecessor="plane_shear/I0.1_eta0"),
    _row("I0.1_eta70", strain=20.0, time_to_steady=4.0, lmp_seconds=400.0, stop_rule="max_strain",
         mu_star=1.55, mu_star_err=0.05, nu=0.601, nu_err=0.002,
         predecessor="plane_shear/I0.1_eta10"),
    _row("I0.1_eta99", strain=12.0, time_to_steady=None, lmp_seconds=10.0, mu_star=2.0,
         mu_star_err=None, nu=0.5, nu_err=None),
]


def test_compare_campaigns_on_fake_tables(tmp_path):
    res = sweep.compare_campaigns(FAKE_A, FAKE_B)
    pts = {p["key"]: p for p in res["points"]}
    assert list(pts) == ["I0.1_eta0", "I0.1_eta10", "I0.1_eta70", "I0.1_eta99"]
    assert res["only_A"] == ["plane_shear/I0.1_only_a"] and res["only_B"] == []
    # mu* 1 sigma apart (0.004 / 0.0057), nu too: agree
    assert pts["I0.1_eta0"]["mu_star"]["diff_over_err"] == pytest.approx(0.004 / math.hypot(0.004, 0.004))
    assert pts["I0.1_eta0"]["verdict"] == "agree"
    # mu* 7 sigma apart: differs, whatever nu (whose error A lacks: n/a)
    assert pts["I0.1_eta10"]["mu_star"]["verdict"] == "differ"
    assert pts["I0.1_eta10"]["nu"]["verdict"] == "n/a" and pts["I0.1_eta10"]["verdict"] == "differ"
    assert pts["I0.1_eta70"]["verdict"] == "agree"
    assert pts["I0.1_eta99"]["verdict"] == "n/a"          # no error anywhere
    assert res["verdicts"] == {"agree": 2, "differ": 1, "n/a": 1}
    # a resumed run's wall time is the run control's (all attempts)
    assert pts["I0.1_eta70"]["wall"] == {"A": 250.0, "B": 400.0, "A_run_control_only": True,
                                         "B_run_control_only": False}
    t = res["totals"]
    assert (t["strain"]["A"], t["strain"]["B"], t["strain"]["points"]) == (40.0, 52.0, 4)
    assert t["strain"]["saved"] == -12.0                    # B added production strain
    # a missing transient (null) leaves that point out of the transient total
    assert (t["time_to_steady"]["A"], t["time_to_steady"]["B"]) == (19.0, 12.0)
    assert t["time_to_steady"]["points"] == 3
    assert (t["wall"]["A"], t["wall"]["B"], t["wall"]["saved"]) == (560.0, 620.0, -60.0)
    text = sweep.format_comparison(res)
    assert "production strain  total A 40.0, B 52.0: B adds 12.0 = 30 % of A over 4 point(s)" in text
    assert "transient strain   total A 19.0, B 12.0: B saves 7.0 = 37 % of A over 3 point(s)" in text
    assert "2 agree, 1 differ, 1 n/a" in text and "only in A: plane_shear/I0.1_only_a" in text
    assert "250* -> 400" in text and "0.7500±n/a" in text
    # the CLI, from a results folder (table.json) and a table.csv with empty cells
    a_dir = tmp_path / "reduced_fixed"
    a_dir.mkdir()
    (a_dir / "table.json").write_text(json.dumps(FAKE_A))
    columns = sorted({c for r in FAKE_B for c in r})
    with open(tmp_path / "b.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        w.writerows({c: ("" if r.get(c) is None else r.get(c, "")) for c in columns}
                    for r in FAKE_B)
    proc = _cohesive("sweep-compare", a_dir, tmp_path / "b.csv", "--json", tmp_path / "c.json",
                     cwd=tmp_path)
    assert "B adds 12.0" in proc.stdout and "2 agree, 1 differ, 1 n/a" in proc.stdout
    saved = json.loads((tmp_path / "c.json").read_text())
    assert saved["totals"] == json.loads(json.dumps(res["totals"]))
    proc = _cohesive("sweep-compare", a_dir, tmp_path / "none", check=False, cwd=tmp_path)
    assert proc.returncode == 2 and "no such table" in proc.stderr


# ---------------------------------------------------------------- replicas

REPLICATED = CHAINED.replace("checkpoint = 1\n", "checkpoint = 1\nreplicas = 4\n")


def test_replicas_plan(tmp_path):
    """replicas = k: replica 0 is the grid point itself (same key, same
    parameters: a campaign that adds replicas keeps its runs), replica r the
    same with seed + 1000 r in its key and variables; each replica index is
    its own chain of continued points."""
    plain = _points(CHAINED, tmp_path)
    pts = _points(REPLICATED, tmp_path)
    assert len(pts) == 4 * len(plain)
    for ident, p in plain.items():
        assert pts[ident].params() == p.params() and pts[ident].replica == 0
        assert pts[ident].predecessor == p.predecessor
    for r, seed in enumerate((3026, 4026, 5026), start=1):
        q = pts[f"shear/I0.2_eta10_seed{seed}"]
        assert (q.replica, q.replicas, q.group) == (r, 4, "I0.2_eta10")
        assert q.variables == {**plain["shear/I0.2_eta10"].variables, "seed": str(seed)}
        assert q.predecessor == f"shear/I0.2_eta0_seed{seed}"
        assert pts[f"shear/I0.3_eta0_seed{seed}"].predecessor == f"shear/I0.2_eta0_seed{seed}"
        assert pts[f"shear/I0.2_eta0_seed{seed}"].predecessor is None
    # the first seed from vars.seed
    pts = _points(REPLICATED.replace("frames = 10", "frames = 10, seed = 7"), tmp_path)
    assert {p.variables["seed"] for p in pts.values() if p.group == "I0.2_eta0"} == \
        {"7", "1007", "2007", "3007"}


def _fake_run(p, mu, mu_err, nu, nu_err, **extra):
    return {"sweep": p.sweep, "deck": p.deck, "key": p.key, "group": p.group,
            "replica": p.replica, **{k: float(v) for k, v in p.variables.items()},
            "seed": 2026 + 1000 * p.replica, "mu_star": mu, "mu_star_err": mu_err, "nu": nu,
            "nu_err": nu_err, "strain": 10.0, "wall_production": 60.0, "stop_rule": "min_strain",
            "run_dir": f"chained/shear/{p.key}", "predecessor": "", **extra}


def test_replica_rows(tmp_path):
    """A grid point's row from its replicas: the mean; the error the larger of
    the runs' own errors combined, sqrt(sum err^2)/k, and the scatter,
    std/sqrt(k); costs summed; localised if any replica is; a point whose
    replicas are not all done stays out of the table (runs.csv has its runs)."""
    import numpy as np
    camp = sweep.load_campaign(_campaign(tmp_path, REPLICATED), results=tmp_path / "r")
    group = [p for p in camp.points if p.group == "I0.2_eta0"]
    mu = np.array([0.40, 0.41, 0.39, 0.42])          # scatter 0.0065 > own errors 0.001
    nu = np.array([0.7800, 0.7801, 0.7799, 0.7800])  # scatter 0.00004 < own errors 0.0005
    rows = [_fake_run(p, mu[p.replica], 0.002, nu[p.replica], 0.001, localised=p.replica == 2,
                      time_to_steady=3.0 + p.replica) for p in group]
    other = [p for p in camp.points if p.group == "I0.3_eta0"][:3]      # 3 of 4 replicas
    rows += [_fake_run(p, 0.5, 0.01, 0.7, 0.001) for p in other]
    table = sweep.write_table(camp, rows)
    assert len(table) == 1
    row = table[0]
    assert row["key"] == "I0.2_eta0" and row["replicas"] == 4
    assert row["seeds"] == "2026; 3026; 4026; 5026"
    assert row["mu_star"] == pytest.approx(mu.mean())
    assert row["mu_star_err_scatter"] == pytest.approx(mu.std(ddof=1) / 2)
    assert row["mu_star_err_within"] == pytest.approx(0.001)
    assert row["mu_star_err"] == pytest.approx(mu.std(ddof=1) / 2)
    assert row["nu_err"] == pytest.approx(0.0005) and row["nu_err_within"] == pytest.approx(0.0005)
    assert row["nu_err_scatter"] == pytest.approx(nu.std(ddof=1) / 2)
    assert (row["strain"], row["wall_production"], row["time_to_steady"]) == (40.0, 240.0, 18.0)
    assert row["I"] == 0.2 and row["stop_rule"] == "min_strain"
    assert row["localised"] is True and row["localised_replicas"] == 1
    assert row["run_dir"] == "chained/shear/I0.2_eta0"
    saved = json.loads((camp.root / "table.json").read_text())
    assert saved == json.loads(json.dumps(table))
    with open(camp.root / "runs.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 7
    # one replica: the run's own row
    solo = sweep.load_campaign(_campaign(tmp_path, CHAINED), results=tmp_path / "s")
    p = solo.points[0]
    row = sweep.replica_row([_fake_run(p, 0.4, 0.002, 0.78, 0.001)])
    assert row["mu_star_err"] == 0.002 and row["replicas"] == 1 and row["key"] == p.key


def test_replicated_point_runs(tmp_path):
    """End to end: one grid point of 4 replicas through the runner: 4 runs of
    4 seeds (different results), one table row of their mean."""
    text = TINY.replace("grid = {{ I = [0.2, 0.3], eta = [0, 10] }}",
                        "grid = {{ I = [0.3], eta = [0] }}\nreplicas = 4")
    camp = _campaign(tmp_path, text)
    _cohesive("sweep", camp, "--results", tmp_path / "results", "--jobs", 2, "--quiet",
              cwd=tmp_path)
    root = tmp_path / "results" / "tiny"
    table = json.loads((root / "table.json").read_text())
    runs = json.loads((root / "runs.json").read_text())
    assert len(table) == 1 and len(runs) == 4
    assert sorted(r["seed"] for r in runs) == [2026, 3026, 4026, 5026]
    mus = [r["mu_star"] for r in runs]
    assert len(set(mus)) == 4                      # independent replicas
    assert table[0]["mu_star"] == pytest.approx(sum(mus) / 4)
    assert table[0]["mu_star_err"] >= table[0]["mu_star_err_within"] > 0
    for r in runs:
        summary = json.loads((tmp_path / "results" / r["run_dir"] / "summary.json").read_text())
        assert summary["seed"] == r["seed"]


def test_compare_one_replica(tmp_path):
    """sweep-compare --replica 0: runs.json rows, the first replica of each
    grid point against a campaign of single runs (its own key is the grid
    point's); the other replicas are left out, not listed as missing."""
    b_runs = [{**r, "group": r["key"], "replica": 0} for r in FAKE_B]
    b_runs += [{**r, "key": r["key"] + "_seed3026", "group": r["key"], "replica": 1,
                "mu_star": 9.0} for r in FAKE_B]
    (tmp_path / "b.json").write_text(json.dumps(b_runs))
    (tmp_path / "a.json").write_text(json.dumps(FAKE_A))
    proc = _cohesive("sweep-compare", tmp_path / "a.json", tmp_path / "b.json", "--replica", 0,
                     "--json", tmp_path / "c.json", cwd=tmp_path)
    got = json.loads((tmp_path / "c.json").read_text())
    assert got["verdicts"] == sweep.compare_campaigns(FAKE_A, FAKE_B)["verdicts"]
    assert got["only_B"] == [] and "2 agree, 1 differ, 1 n/a" in proc.stdout
    proc = _cohesive("sweep-compare", tmp_path / "a.json", tmp_path / "b.json", "--replica", 1,
                     "--json", tmp_path / "d.json", cwd=tmp_path)
    got = json.loads((tmp_path / "d.json").read_text())
    assert all(p["mu_star"]["B"] == 9.0 for p in got["points"])


def test_replicated_error_on_synthetic_replicas(tmp_path):
    """bench.replicas --groups on Gaussian replicas of known spread: with
    honest own errors the replicated points' r is near 1 (0.93 in theory for
    k = 4: the scatter floor errs on the safe side); with own errors too small
    by 2, r of the own errors combined is 2 and the scatter floor brings the
    default down to 1.31 in theory (simulated, 200 000 groups)."""
    import numpy as np
    sys.path.insert(0, str(REPO))
    from bench.replicas import grouped
    rng = np.random.default_rng(7)
    for name, bias in (("honest", 1.0), ("small", 2.0)):
        for seed in range(400):
            d = tmp_path / name / "eta0" / f"seed{seed}"
            d.mkdir(parents=True)
            # own errors with 60 degrees of freedom, as a production's estimate
            err = 0.01 / bias * math.sqrt(rng.chisquare(60) / 60)
            d.joinpath("summary.json").write_text(json.dumps(
                {"seed": seed, "strain": 20, "mu_star": 0.4 + 0.01 * rng.normal(), "mu_star_err": err,
                 "nu": 0.78 + 0.01 * rng.normal(), "nu_err": err}))
    honest = {r["quantity"]: r for r in grouped([tmp_path / "honest"], [0.0], 4, partitions=50)}
    small = {r["quantity"]: r for r in grouped([tmp_path / "small"], [0.0], 4, partitions=50)}
    for q in ("mu_star", "nu"):
        assert honest[q]["groups"] == 100
        assert 0.85 < honest[q]["r_default"] < 1.02 and 0.9 < honest[q]["r_within"] < 1.1
        assert 1.8 < small[q]["r_within"] < 2.2
        assert 1.18 < small[q]["r_default"] < 1.45
        # the scatter alone: s/sqrt(k) of 3 degrees of freedom, r ~ sqrt(3) in theory
        assert small[q]["r_scatter"] > 1.4


def test_cost_report_counts_every_attempt_and_the_ranks(tmp_path):
    """cohesive sweep --cost (issue 16, item 6): core-seconds per done point
    = seconds x ranks; a resumed run's lmp seconds are its last attempt's, so
    its run control's wall seconds over all attempts count when larger; the
    ranks are those the run recorded (before that: the sweep's np)."""
    text = TINY.replace('checkpoint = 1\n', 'checkpoint = 1\nnp = 2\n')
    camp = sweep.load_campaign(_campaign(tmp_path, text), results=tmp_path / "r")
    a, b, c, _ = camp.points
    for p, timing, wall in (
            (a, {"lmp_seconds": 100.0, "resumed": False, "np": 2}, (60.0, 30.0)),
            (b, {"lmp_seconds": 50.0, "resumed": True, "np": 1}, (300.0, 40.0)),   # 2 attempts
            (c, {"lmp_seconds": 80.0, "resumed": False}, (50.0, 20.0))):           # no np kept
        p.run_dir.mkdir(parents=True)
        write_json(p.run_dir / "params.json", p.params())
        write_json(p.run_dir / "summary.json", {"wall_transient": wall[0],
                                                "wall_production": wall[1], "steps": 1000})
        write_json(p.run_dir / "analysis.json", {})
        write_json(p.run_dir / "timing.json", timing)
    report = sweep.cost_report(camp)
    by_key = {q["key"]: q for q in report["points"]}
    assert by_key[a.key]["core_seconds"] == 200.0            # 100 s on 2 ranks
    assert by_key[b.key]["core_seconds"] == 340.0            # all attempts, 1 rank
    assert by_key[c.key]["core_seconds"] == 160.0            # the sweep's np = 2
    entry = report["sweeps"]["shear"]
    assert (entry["done"], entry["points"]) == (3, 4)
    assert entry["core_hours"] == pytest.approx(700.0 / 3600.0)
    assert entry["core_minutes_per_point"]["max"] == pytest.approx(340.0 / 60.0)
    assert json.loads((camp.root / "cost.json").read_text())["core_hours"] == \
        pytest.approx(700.0 / 3600.0)
    assert (camp.root / "cost.csv").read_text().count("\n") == 4   # header + 3 points
    assert entry["ranks"] == [1, 2]
    assert "| shear | 1, 2 | 3 of 4 | 0.19 |" in sweep.cost_markdown(report)


def test_points_start_while_their_ranks_fit_the_cores(tmp_path):
    """--jobs counts cores: a point of np ranks takes np of them (ranks beyond
    the cores poll against each other); one larger than --jobs starts alone;
    a point whose predecessor has not ended waits, the ones behind it may go."""
    text = TINY + '[[sweep]]\nname = "chute"\ndeck = "chute"\ncheckpoint = 0\nnp = 2\n' \
        'grid = {{ Bog = [0, 10, 20] }}\n'
    camp = sweep.load_campaign(_campaign(tmp_path, text), results=tmp_path / "r")
    shear = [p for p in camp.points if p.deck == "shear"]
    chute = [p for p in camp.points if p.deck == "chute"]
    queue = chute + shear
    pick = sweep.startable
    assert [p.ident for p in pick(queue, {}, set(), 0, 2)] == [chute[0].ident]
    assert [p.ident for p in pick(queue, {}, set(), 0, 4)] == [chute[0].ident, chute[1].ident]
    # one core busy: no chute point fits, a shear point does
    assert [p.ident for p in pick(queue, {}, set(), 1, 2)] == [shear[0].ident]
    assert pick(queue, {}, set(), 2, 2) == []
    # more ranks than cores: alone, and only on an idle machine
    assert [p.ident for p in pick(queue, {}, set(), 0, 1)] == [chute[0].ident]
    assert pick(queue, {}, set(), 1, 1) == []
    # a waiting point is skipped, not a barrier for the others
    waits = {chute[0].ident: "x/y"}
    assert [p.ident for p in pick(queue, waits, set(), 0, 3)] == [chute[1].ident, shear[0].ident]
    assert pick(queue, waits, {"x/y"}, 0, 2)[0].ident == chute[0].ident


def test_time_to_solution_pairs_the_routes(tmp_path):
    """bench.time_to_solution (issue 16, item 6): a lammps_route point is
    paired with the plane_shear point of its key; ratio = peer / ours of the
    seconds (every attempt of a resumed run, as --cost) and of the steps;
    the routes' mu* and nu differences in combined errors; a key done by one
    route only is left out."""
    sys.path.insert(0, str(REPO))
    from bench import time_to_solution as tts
    camp_file = _campaign(tmp_path, """name = "tts"
inputs = "{inputs}"
[[sweep]]
name = "plane_shear"
deck = "shear"
vars = {{ n = 100 }}
grid = {{ I = [0.01, 0.1], eta = [0] }}
[[sweep]]
name = "lammps_route"
deck = "shear"
vars = {{ route = "lammps", n = 100 }}
grid = {{ I = [0.01, 0.1], eta = [0] }}
checkpoint = 0
""")
    camp = sweep.load_campaign(camp_file, tmp_path / "results")

    def done(ident, seconds, steps, mu, nu, resumed=False, wall=0.0):
        p = camp.find(ident)
        p.run_dir.mkdir(parents=True)
        write_json(p.run_dir / "params.json", p.params())
        write_json(p.run_dir / "summary.json", {
            "I": 0.01, "seed": 2026, "steps": steps, "strain": 10.0, "time_to_steady": 4.0,
            "stop_rule": "target_err", "wall_transient": wall / 2, "wall_production": wall / 2,
            "mu_star": mu, "mu_star_err": 0.003, "nu": nu, "nu_err": 0.0004})
        write_json(p.run_dir / "analysis.json", {})
        write_json(p.run_dir / "timing.json", {"lmp_seconds": seconds, "resumed": resumed, "np": 1})

    # ours resumed: its run control's 1200 s over both attempts count, not the last 400
    done("plane_shear/I0.01_eta0", 400.0, 1000, 0.280, 0.8090, resumed=True, wall=1200.0)
    done("lammps_route/I0.01_eta0", 1800.0, 1500, 0.284, 0.8087)
    done("lammps_route/I0.1_eta0", 100.0, 100, 0.4, 0.78)     # ours not done: no pair
    res = tts.study(camp)
    assert [p["key"] for p in res["pairs"]] == ["I0.01_eta0"]
    p = res["pairs"][0]
    assert p["ratio_seconds"] == pytest.approx(1.5)
    assert p["ratio_steps"] == pytest.approx(1.5)
    assert p["mu_star_difference_sigmas"] == pytest.approx(0.004 / math.hypot(0.003, 0.003))
    assert p["nu_difference_sigmas"] == pytest.approx(-0.0003 / math.hypot(0.0004, 0.0004))
    assert res["total"]["ratio_seconds"] == pytest.approx(1.5)
    assert "| I0.01_eta0 | 1200 | 1800 | 1.50 |" in tts.markdown(res)


def test_chute_points_bench_counts_every_attempt(tmp_path):
    """bench.chute_stiffness --sweep chute on the committed results/full: one
    row per finished chute point with its summary's numbers, and its seconds
    those of cohesive sweep --cost (point_cost: every attempt of a resumed run, not the
    last attempt's timing.json)."""
    sys.path.insert(0, str(REPO))
    from bench import chute_stiffness as cs
    results = REPO / "results" / "full"
    done = sorted(d.name for d in (results / "chute").glob("Bog*")
                  if (d / "analysis.json").is_file())
    if not done:
        pytest.skip("no finished chute point in results/full")
    assert cs.main(["--results", str(results), "--sweep", "chute", "--out", str(tmp_path)]) == 0
    rows = {r["key"]: r for r in json.loads((tmp_path / "points.json").read_text())["points"]}
    assert sorted(rows) == done
    camp = sweep.load_campaign(REPO / "inputs" / "campaigns" / "full.toml",
                               results=REPO / "results")
    for key, row in rows.items():
        summary = json.loads((results / "chute" / key / "summary.json").read_text())
        assert row["flow_rate"] == summary["flow_rate"] and row["Bog"] == summary["Bog"]
        assert row["lmp_seconds"] == pytest.approx(
            sweep.point_cost(camp.find(f"chute/{key}"))["seconds"])
        timing = json.loads((results / "chute" / key / "timing.json").read_text())
        if timing["resumed"]:
            assert row["lmp_seconds"] >= summary["wall_transient"] + summary["wall_production"]
    assert (tmp_path / "points.png").stat().st_size > 0
