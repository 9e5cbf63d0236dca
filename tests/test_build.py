# SPDX-License-Identifier: GPL-2.0-or-later
"""The LAMMPS under test (the wheel's lmp with the plugin, or a build with the
styles compiled in, COHESIVE_LMP) knows every style of the project and
reports the project's version."""

from __future__ import annotations

import os
import re
import subprocess

import pytest

from conftest import DECK_2D, LMP, REPO, run_lammps

STYLES = {
    "Pair styles": ["cohesive"],
    "Fix styles": ["gear/sphere", "shear/dilate"],
    "Compute styles": ["contact/local"],
    "Command styles": ["check_var"],
}


def _version_of_sources() -> str:
    text = (REPO / "src" / "cohesive_version.h").read_text()
    return re.search(r'#define COHESIVE_VERSION "([^"]+)"', text).group(1)


def test_versions_agree():
    pyproject = (REPO / "pyproject.toml").read_text()
    assert re.search(r'^version = "([^"]+)"', pyproject, re.M).group(1) == _version_of_sources()


def _style_list(text: str, heading: str) -> list[str]:
    """Names listed under a 'Heading:' block (lmp -h puts '* ' before it)."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.lstrip("* ").startswith(heading))
    names = []
    for line in lines[start + 1:]:
        if line.strip().endswith("styles:"):
            break
        names += line.split()
    return names


def test_lammps_knows_the_styles(tmp_path):
    """`info styles` lists plugin and compiled-in styles alike."""
    run = run_lammps("info styles\n", tmp_path)
    for heading, styles in STYLES.items():
        listed = _style_list(run.stdout, heading)
        for style in styles:
            assert style in listed, f"{style} not under '{heading}' of info styles"


@pytest.mark.skipif("COHESIVE_LMP" not in os.environ,
                    reason="lmp -h lists styles of the binary only; the wheel's lmp "
                           "loads the plugin after printing its help")
def test_compiled_in_lmp_lists_the_styles():
    help_text = subprocess.run([LMP, "-h"], capture_output=True, text=True, timeout=60).stdout
    for heading, styles in STYLES.items():
        listed = _style_list(help_text, heading)
        for style in styles:
            assert style in listed, f"{style} not under '{heading}' of {LMP} -h"


#: two disks in contact under pair cohesive, run 0
TWO_DISKS = DECK_2D + """
region          box block -4 4 -4 4 -0.5 0.5
create_box      1 box
create_atoms    1 single -0.6 0 0 units box
create_atoms    1 single 0.6 0 0 units box
set             group all diameter 1.0 density/disc 1.0
pair_style      cohesive
pair_coeff      * * kn 1e4 kt 5e3 e 0.1 mu 0.4 nc 1
run             0
"""


def test_run_reports_version_and_options(tmp_path):
    run = run_lammps(TWO_DISKS, tmp_path)
    assert f"pair style cohesive (lammps-cohesive {_version_of_sources()}): substep no" \
        in run.stdout


#: the info text of each style the plugin registers (src/cohesive_plugin.cpp)
PLUGIN_INFOS = {"cohesive disks contact law", "contact history of pair cohesive",
                "Gear order-3 predictor-corrector for disks",
                "pressure-controlled plane shear cells",
                "run control and statistics of steady flows",
                "per-contact forces of pair cohesive", "validation of deck variables"}


def test_styles_survive_clear(tmp_path):
    """Every checkpoint of a deck runs `clear`: LAMMPS then loads the plugin
    again and restores its styles from the structs it kept at the first load.
    Their texts stay valid across clears (they were freed by the second load:
    the third clear printed bytes that are not text, and the deck's screen
    output could not be decoded), and the styles work after them."""
    run = run_lammps(TWO_DISKS + "clear\n" + TWO_DISKS + "clear\nclear\n" + TWO_DISKS, tmp_path)
    assert run.stdout.count("pair style cohesive (lammps-cohesive") == 3
    restored = [line for line in run.stdout.splitlines() if line.startswith("Restoring plugin: ")]
    if "COHESIVE_LMP" in os.environ:
        return        # styles compiled in: no plugin to restore
    assert len(restored) == 3 * len(PLUGIN_INFOS), restored
    version = _version_of_sources()
    for line in restored:
        m = re.fullmatch(r"Restoring plugin: (.+) \(lammps-cohesive (\S+)\) by "
                         r"lammps-cohesive developers", line)
        assert m and m.group(1) in PLUGIN_INFOS and m.group(2) == version, line
