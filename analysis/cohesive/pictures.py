# SPDX-License-Identifier: GPL-2.0-or-later
"""Pictures of the sheared cell, as in Fig. 5 of Rognon et al.

:func:`draw_frame` draws the disks to scale in the (Lees-Edwards) sheared
cell: the tilted cell outline, the periodic images of the disks that cross a
boundary on both sides of it (clipped to the cell), wall grains (type 2) in
black, optionally the force network (segments between centres, width
proportional to |N|, red repulsive, blue attractive) and a colour per grain:
its number of contacts, its velocity fluctuation |v - gdot (y - y0) e_x|
(relative to the mean), or any per-grain array (e.g. a local solid fraction
computed elsewhere).  :func:`movie` makes an mp4 of a run with ffmpeg.
Everything renders with matplotlib's Agg backend (no display needed).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Sequence

import numpy as np

from . import io as cio

COLOR_CHOICES = ("nu_local", "velocity_fluctuation", "contacts", "none")


# ---------------------------------------------------------------- geometry

def cell_corners(box: cio.Box) -> np.ndarray:
    """The 4 corners (4 x 2) of the cell parallelogram, counterclockwise from
    (xlo, ylo); the top edge is shifted by the tilt xy."""
    x0, y0 = box.xlo, box.ylo
    return np.array([[x0, y0], [x0 + box.lx, y0],
                     [x0 + box.lx + box.xy, y0 + box.ly], [x0 + box.xy, y0 + box.ly]])


def periodic_images(x: np.ndarray, y: np.ndarray, radius: np.ndarray,
                    box: cio.Box) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions of all copies of the disks that overlap the cell.

    The disks are first folded into the cell (:meth:`Box.wrap`); every disk
    then has its own copy, plus one copy shifted by +-lx for each x boundary
    it crosses and, in a periodic y direction, copies shifted by
    (+-xy, +-ly) (Lees-Edwards: the image above is displaced by the tilt)
    for each y boundary it crosses (and both, near a corner).  A disk
    crosses a slanted side when its distance to it is below its radius.

    Returns (xs, ys, index): image positions and, for each, the index of the
    disk it is a copy of (index sorted; a disk away from the boundaries
    appears once, one straddling a side twice, one at a corner 4 times)."""
    x, y = box.wrap(np.asarray(x, float), np.asarray(y, float))
    r = np.asarray(radius, float)
    n = len(x)
    # sheared coordinates: s in [0, 1) across y, u in [0, lx) along x
    if box.periodic_y:
        s = (y - box.ylo) / box.ly
    else:
        s = np.zeros(n)
    u = x - box.xlo - s * box.xy
    ru = r * np.hypot(1.0, box.xy / box.ly)      # a slanted side's distance, in u
    kx_opts = [np.zeros(n)]
    kx_opts.append(np.where(u < ru, 1.0, np.where(u > box.lx - ru, -1.0, np.nan)))
    ky_opts = [np.zeros(n)]
    if box.periodic_y:
        dy = y - box.ylo
        ky_opts.append(np.where(dy < r, 1.0, np.where(dy > box.ly - r, -1.0, np.nan)))
    xs, ys, idx = [], [], []
    for kx in kx_opts:
        for ky in ky_opts:
            keep = ~(np.isnan(kx) | np.isnan(ky))
            if not keep.any():
                continue
            i = np.nonzero(keep)[0]
            xs.append(x[i] + kx[i] * box.lx + ky[i] * box.xy)
            ys.append(y[i] + ky[i] * box.ly)
            idx.append(i)
    xs, ys, idx = np.concatenate(xs), np.concatenate(ys), np.concatenate(idx)
    order = np.argsort(idx, kind="stable")
    return xs[order], ys[order], idx[order]


# ---------------------------------------------------------------- colours

def contact_counts(frame: cio.Frame, contacts: cio.Contacts) -> np.ndarray:
    """Number of contacts of each grain of ``frame`` (in the frame's order)."""
    ids = np.asarray(frame.ids)
    k = np.searchsorted(ids, np.concatenate([contacts.id1, contacts.id2]))
    k = np.minimum(k, len(ids) - 1)
    if np.any(ids[k] != np.concatenate([contacts.id1, contacts.id2])):
        raise ValueError(f"contacts of step {contacts.step}: ids not in the atom frame "
                         f"of step {frame.step}")
    return np.bincount(k, minlength=len(ids))


def velocity_fluctuation(frame: cio.Frame, gdot: float | None = None) -> np.ndarray:
    """|delta v| per grain, delta v = v - gdot (y - ylo) e_x - <v - gdot (y - ylo) e_x>
    over the flowing grains (type 1).  ``gdot``: shear rate (default: least
    squares slope of v_x against y over the flowing grains)."""
    _, y = frame.box.wrap(frame.x, frame.y)
    flow = np.asarray(frame.types) == 1
    if not flow.any():
        flow = np.ones(len(y), bool)
    if gdot is None:
        yf = y[flow] - y[flow].mean()
        gdot = float(np.sum(yf * frame.vx[flow]) / max(np.sum(yf * yf), 1e-300))
    ux = frame.vx - gdot * (y - frame.box.ylo)
    ux = ux - ux[flow].mean()
    uy = frame.vy - frame.vy[flow].mean()
    return np.hypot(ux, uy)


# ---------------------------------------------------------------- drawing

def draw_frame(frame: cio.Frame, contacts: cio.Contacts | None = None,
               color_by: str | Sequence[float] | np.ndarray | None = None,
               path: str | Path | None = None, *, values: np.ndarray | None = None,
               gdot: float | None = None, forces: bool = True, cmap: str = "viridis",
               force_width: float = 3.0, title: str | None = None, ax=None,
               dpi: int = 150, colorbar: bool = True):
    """Picture of one frame (Fig. 5).

    ``contacts``: the contacts of the same step (needed for the force network
    and ``color_by="contacts"``); ``color_by``: "contacts" (contacts per
    grain), "velocity_fluctuation" (:func:`velocity_fluctuation`, with
    ``gdot``), "nu_local" (the per-grain array ``values``, in the frame's
    order, e.g. a local solid fraction from another module), a per-grain
    array directly, or None / "none" (plain grey disks).  ``forces``: draw
    the force network if contacts are given (line width ``force_width`` for
    the largest |N|).  Saves a PNG to ``path`` if given; draws into ``ax``
    if given.  Returns the matplotlib Figure."""
    import matplotlib
    if ax is None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.patches import Polygon

    n = len(frame.ids)
    label = None
    if isinstance(color_by, str):
        key = color_by
        if key == "none":
            key = None
    elif color_by is None:
        key = None
    else:
        key, values = "values", color_by
    if key is None:
        colors = None
    elif key == "contacts":
        if contacts is None:
            raise ValueError("color_by='contacts' needs the contacts of the frame")
        colors, label = contact_counts(frame, contacts).astype(float), "contacts per grain"
    elif key == "velocity_fluctuation":
        colors, label = velocity_fluctuation(frame, gdot), "|delta v|"
    elif key in ("nu_local", "values"):
        if values is None:
            raise ValueError("color_by='nu_local' needs values=<per-grain array> "
                             "(local solid fraction, computed by another module)")
        colors = np.asarray(values, float)
        label = "local solid fraction" if key == "nu_local" else None
        if colors.shape != (n,):
            raise ValueError(f"per-grain values: shape {colors.shape}, expected ({n},)")
    else:
        raise ValueError(f"color_by must be one of {', '.join(COLOR_CHOICES)} or a "
                         f"per-grain array, got {color_by!r}")

    box = frame.box
    corners = cell_corners(box)
    if ax is None:
        span = np.ptp(corners, axis=0)
        width = 8.0
        fig, ax = plt.subplots(figsize=(width, max(2.0, width * span[1] / span[0]) + 0.6))
    else:
        fig = ax.figure
    outline = Polygon(corners, closed=True, fill=False, edgecolor="k", lw=1.0, zorder=4)
    ax.add_patch(outline)
    clip = Polygon(corners, closed=True, transform=ax.transData)

    xs, ys, idx = periodic_images(frame.x, frame.y, frame.radius, box)
    wall = np.asarray(frame.types)[idx] == 2
    diam = 2.0 * np.asarray(frame.radius)[idx]
    mappable = None
    for sel, is_wall in ((~wall, False), (wall, True)):
        if not sel.any():
            continue
        coll = EllipseCollection(diam[sel], diam[sel], np.zeros(sel.sum()), units="xy",
                                 offsets=np.column_stack([xs[sel], ys[sel]]),
                                 offset_transform=ax.transData, edgecolors="0.2",
                                 linewidths=0.3, zorder=2)
        if is_wall:
            coll.set_facecolor("k")
        elif colors is None:
            coll.set_facecolor("0.75")
        else:
            coll.set_array(colors[idx][sel])
            coll.set_cmap(cmap)
            flow_vals = colors[np.asarray(frame.types) != 2]
            if flow_vals.size:
                coll.set_clim(np.nanmin(flow_vals), np.nanmax(flow_vals))
            mappable = coll
        coll.set_clip_path(clip)
        ax.add_collection(coll)

    if contacts is not None and forces and len(contacts):
        ids = np.asarray(frame.ids)
        i = np.minimum(np.searchsorted(ids, contacts.id1), n - 1)
        if np.any(ids[i] != contacts.id1):
            raise ValueError(f"contacts of step {contacts.step}: ids not in the atom frame")
        x, y = box.wrap(frame.x, frame.y)
        # each contact from grain i along b; its copies as the grain's images
        # (drawn from both ends would double it inside the cell)
        start = np.column_stack([x[i], y[i]])
        b = np.column_stack([contacts.bx, contacts.by])
        N = np.asarray(contacts.N, float)
        nmax = np.max(np.abs(N)) or 1.0
        shifts = [(0.0, 0.0)]
        for kx in (-1, 0, 1):
            for ky in ((-1, 0, 1) if box.periodic_y else (0,)):
                if (kx, ky) != (0, 0):
                    shifts.append((kx * box.lx + ky * box.xy, ky * box.ly))
        segs, widths, cols = [], [], []
        for sx, sy in shifts:
            p0 = start + (sx, sy)
            segs.append(np.stack([p0, p0 + b], axis=1))
            widths.append(force_width * np.abs(N) / nmax)
            cols.append(np.where(N >= 0, 0, 1))
        segs, widths, cols = np.concatenate(segs), np.concatenate(widths), np.concatenate(cols)
        palette = np.array([[0.8, 0.1, 0.1, 0.9], [0.1, 0.3, 0.9, 0.9]])
        lines = LineCollection(segs, linewidths=widths, colors=palette[cols], zorder=3,
                               capstyle="round")
        lines.set_clip_path(clip)
        ax.add_collection(lines)

    lo, hi = corners.min(axis=0), corners.max(axis=0)
    pad = 0.02 * max(hi - lo)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title if title is not None else f"step {frame.step}", fontsize=9)
    if mappable is not None and colorbar:
        cb = fig.colorbar(mappable, ax=ax, fraction=0.03, pad=0.01)
        if label:
            cb.set_label(label)
    if path is not None:
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return fig


# ---------------------------------------------------------------- run directories

def _run_files(run_dir: Path) -> tuple[Path, Path]:
    import json
    names = {}
    spath = run_dir / "summary.json"
    if spath.is_file():
        try:
            names = json.loads(spath.read_text())
        except ValueError:
            names = {}
    atoms = run_dir / names.get("dump_atoms", "dump.atoms.lammpstrj")
    contacts = run_dir / names.get("dump_contacts", "dump.contacts")
    if not atoms.is_file() or atoms.stat().st_size == 0:
        raise ValueError(f"{atoms}: atom dump missing or empty")
    return atoms, contacts


def _shear_rate(run_dir: Path) -> float | None:
    """gdot = I sqrt(P/m) of the deck (P = m = 1) from summary.json, if there."""
    import json
    try:
        return float(json.loads((run_dir / "summary.json").read_text())["I"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def load_frame(run_dir: str | Path, k: int = -1) -> tuple[cio.Frame, cio.Contacts | None]:
    """Atom frame number ``k`` (negative: from the end) of a run directory and
    the contacts of the same step (None if there is no contact dump or no
    frame of that step)."""
    run_dir = Path(run_dir)
    atoms, cpath = _run_files(run_dir)
    nframes = cio.count_frames(atoms)
    if nframes == 0:
        raise ValueError(f"{atoms}: no frames")
    kk = k + nframes if k < 0 else k
    if not 0 <= kk < nframes:
        raise ValueError(f"{atoms}: frame {k} out of range ({nframes} frames)")
    import warnings
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Reader has no dt")
        frame = next(cio.iter_frames(atoms, start=kk, stop=kk + 1))
    contacts = None
    if cpath.is_file():
        for c in cio.iter_contacts(cpath):
            if c.step == frame.step:
                contacts = c
                break
    return frame, contacts


def movie(run_dir: str | Path, out: str | Path | None = None,
          color_by: str | None = "velocity_fluctuation", fps: int = 10, every: int = 1,
          forces: bool = True, dpi: int = 100, progress: bool = True) -> Path:
    """mp4 movie of a run (one picture per ``every``-th dump frame), written
    with ffmpeg to ``out`` (default RUN_DIR/movie.mp4).  Raises RuntimeError
    with instructions if ffmpeg is not on PATH (before any work)."""
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise RuntimeError("ffmpeg not found on PATH: install it (e.g. 'apt-get install "
                           "ffmpeg' or 'conda install ffmpeg') to make movies; single "
                           "pictures need no ffmpeg ('cohesive picture RUN_DIR')")
    import warnings
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / "movie.mp4"
    atoms, cpath = _run_files(run_dir)
    gdot = _shear_rate(run_dir)
    contacts_iter = cio.iter_contacts(cpath) if cpath.is_file() else None
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Reader has no dt")
        frames = cio.iter_frames(atoms, step=1)
        if progress:
            from tqdm.auto import tqdm
            frames = tqdm(frames, total=cio.count_frames(atoms), desc="movie", unit="frame")
        count = 0
        for k, frame in enumerate(frames):
            contacts = next(contacts_iter, None) if contacts_iter is not None else None
            if contacts is not None and contacts.step != frame.step:
                contacts = None
            if k % every:
                continue
            fig = draw_frame(frame, contacts, color_by, gdot=gdot, forces=forces,
                             colorbar=False)
            fig.savefig(Path(tmp) / f"frame_{count:05d}.png", dpi=dpi)
            plt.close(fig)
            count += 1
        if count == 0:
            raise ValueError(f"{atoms}: no frames for the movie")
        cmd = [ffmpeg, "-y", "-loglevel", "error", "-framerate", str(fps), "-i",
               str(Path(tmp) / "frame_%05d.png"), "-vf",
               "scale=trunc(iw/2)*2:trunc(ih/2)*2", "-pix_fmt", "yuv420p", str(out)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"ffmpeg failed ({proc.returncode}): {proc.stderr.strip()}")
    return out


# ---------------------------------------------------------------- command line

def _cmd_picture(args: argparse.Namespace) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    run_dir = Path(args.run_dir)
    frame, contacts = load_frame(run_dir, args.frame)
    values = None
    color = args.color
    if color == "nu_local":
        if args.values:
            values = np.load(args.values)
        else:
            try:   # the radical tessellation of section 7.2, if that module is there
                from .tessellation import local_solid_fraction
            except ImportError:
                raise ValueError("--color nu_local needs --values FILE.npy (per-grain "
                                 "values in id order)") from None
            values = local_solid_fraction(frame)
    if color == "contacts" and contacts is None:
        raise ValueError(f"{run_dir}: no contacts for step {frame.step}")
    out = Path(args.out) if args.out else run_dir / "fig5_snapshot.png"
    fig = draw_frame(frame, contacts, None if color == "none" else color, out,
                     values=values, gdot=_shear_rate(run_dir), forces=not args.no_forces)
    plt.close(fig)
    print(f"wrote {out}")
    return 0


def _cmd_movie(args: argparse.Namespace) -> int:
    from .clitools import CliError
    try:
        out = movie(args.run_dir, args.out, None if args.color == "none" else args.color,
                    fps=args.fps, every=args.every, forces=not args.no_forces)
    except RuntimeError as err:          # ffmpeg missing or failing
        raise CliError(str(err)) from None
    print(f"wrote {out}")
    return 0


def register_cli(subparsers) -> None:
    """Add ``picture RUN_DIR [--frame K] [--color ...]`` (writes
    RUN_DIR/fig5_snapshot.png) and ``movie RUN_DIR`` to argparse subparsers."""
    from .clitools import add_run_dirs, add_subcommand, per_run, positive_int
    p = add_subcommand(subparsers, "picture",
                       help="picture of a frame (Fig. 5): RUN_DIR/fig5_snapshot.png")
    add_run_dirs(p, "run directories (dump.atoms.lammpstrj, dump.contacts)")
    p.add_argument("--frame", type=int, default=-1, help="dump frame (default: last)")
    p.add_argument("--color", choices=COLOR_CHOICES, default="contacts",
                   help="grain colour (nu_local needs --values)")
    p.add_argument("--values", help=".npy of per-grain values (id order) for --color "
                   "nu_local (default: cohesive.microstructure.local_solid_fraction)")
    p.add_argument("--out", help="PNG to write (default RUN_DIR/fig5_snapshot.png)")
    p.add_argument("--no-forces", action="store_true", help="no force network")
    p.set_defaults(func=per_run(_cmd_picture, needs=()))   # a dump alone will do

    m = add_subcommand(subparsers, "movie", help="mp4 of runs (needs ffmpeg)")
    add_run_dirs(m)
    m.add_argument("--out", help="mp4 to write (default RUN_DIR/movie.mp4)")
    m.add_argument("--color", choices=("velocity_fluctuation", "contacts", "none"),
                   default="velocity_fluctuation")
    m.add_argument("--fps", type=positive_int, default=10)
    m.add_argument("--every", type=positive_int, default=1, help="use every k-th frame")
    m.add_argument("--no-forces", action="store_true")
    m.set_defaults(func=per_run(_cmd_movie, needs=()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cohesive.pictures")
    register_cli(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
