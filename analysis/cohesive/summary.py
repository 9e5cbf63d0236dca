# SPDX-License-Identifier: GPL-2.0-or-later
"""Run summaries written by the decks (``RUN_DIR/summary.json``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

#: keys every shear summary carries, as finite numbers (fix flow/control, inputs/lib/control.in)
SHEAR_KEYS = (
    "mu_star", "nu", "Z", "P0_over_P", "eta", "I", "n", "h0", "strain", "steps",
)
#: error keys: a number, or null when the production gives no estimate
#: (the summary then says why in KEY_reason)
ERROR_KEYS = ("mu_star_err", "nu_err", "Z_err")


class SummaryError(ValueError):
    """A run directory without a usable summary."""


def read_summary(run_dir: str | Path) -> dict:
    """Return the summary of a run directory as a dict.

    Raises :class:`SummaryError` naming the file if it is missing, is not
    JSON, lacks one of :data:`SHEAR_KEYS` or holds a non-finite number.
    """
    path = Path(run_dir) / "summary.json"
    if not path.is_file():
        raise SummaryError(f"{path}: no summary (did the run finish?)")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise SummaryError(f"{path}: not valid JSON ({err})") from err
    missing = [k for k in SHEAR_KEYS + ERROR_KEYS if k not in data]
    if missing:
        raise SummaryError(f"{path}: missing keys {', '.join(missing)}")
    for key in SHEAR_KEYS:
        value = data[key]
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise SummaryError(f"{path}: key {key} is {value!r}, expected a finite number")
    for key in ERROR_KEYS:
        value = data[key]
        if value is not None and (not isinstance(value, (int, float)) or not math.isfinite(value)):
            raise SummaryError(f"{path}: key {key} is {value!r}, expected a finite number or null")
    return data


def _pm(data: dict, key: str, fmt: str) -> str:
    """'x +/- err', 'x +/- n/a' when the error is null."""
    err = data.get(key + "_err")
    return f"{data[key]:{fmt}} +/- " + (f"{err:{fmt}}" if err is not None else "n/a")


def format_summary(data: dict) -> str:
    """Human-readable block with the error bars of the summary."""
    lines = [
        f"eta = {data['eta']:g}   I = {data['I']:g}   n = {data['n']:g}   "
        f"h0 = {data['h0']:g}   strain = {data['strain']:g}",
        f"mu*    = {_pm(data, 'mu_star', '.4f')}",
        f"nu     = {_pm(data, 'nu', '.4f')}",
        f"Z      = {_pm(data, 'Z', '.3f')}",
        f"<P0>/P = {_pm(data, 'P0_over_P', '.4f')}",
    ]
    if "stop_rule" in data:
        lines.append(f"production stopped by {data['stop_rule']} ({data.get('blocks', 0):g} blocks; "
                     f"errors: {data.get('error_method', '?')})")
    if "time_to_steady" in data:
        lines.append(f"strain to steady state = {data['time_to_steady']:.3g}"
                     f"   steps = {int(data['steps'])}")
    return "\n".join(lines)
