"""Chatter that builds up within short cutting episodes, as a real CAM program met it.

A Fusion 360 helical bore run on the default machine (session 21, a trial of real CAM
programs) chattered on every turn while the tool was in the stock's corner and died in the
air after it: its force grew to the tool's overload, every line and the operation table said
chatter, and the summary said "no chatter" because no two flagged windows ever followed each
other. The program below is ours: the Ø6 mm tool on a helix of radius 1.5 mm around the
default stock's corner (X0 Y0), 0.8 mm a turn at F1080, S17000 (0.032 mm/tooth), in the cut
for about half of each 0.53 s turn.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from minimill.cli import app
from minimill.report import FAULTS_SHOWN_PER_KIND
from typer.testing import CliRunner

runner = CliRunner()

TURNS = 18
HELIX = "\n".join(
    ["(helical bore around the default stock's corner)", "G21 G90 G17", "G0 X1.5 Y0 Z2",
     "M3 S17000", "G1 Z0 F1080"]
    + [f"G3 X1.5 Y0 Z{-0.8 * (k + 1):.1f} I-1.5 J0" for k in range(TURNS)]
    + ["G0 Z5", "M5", "M2"]) + "\n"
FIRST_TURN_LINE = 6


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, dict, list[dict[str, str]]]:
    d = tmp_path_factory.mktemp("helix")
    prog = d / "helix.nc"
    prog.write_text(HELIX)
    out = d / "run"
    r = runner.invoke(app, ["simulate", str(prog), "--fit", "--out", str(out)])
    assert r.exit_code == 1, r.output  # the tool is overloaded: faults
    report = json.loads((out / "report.json").read_text())
    with (out / "lines.csv").open() as f:
        rows = list(csv.DictReader(f))
    return r.output, report, rows


def test_the_summary_says_chatter_where_the_lines_do(run) -> None:
    _, report, rows = run
    chatter = report["chatter"]
    flagged = [int(r["line"]) for r in rows if r["chatter"] == "True"]
    assert len(flagged) >= 10, flagged
    # The worst window far above the level and off the harmonics: chatter, not a ringing
    # entry (the detector's rule: one window above twice its level is chatter alone).
    assert chatter["nonharmonic_rms_um"] > 4 * chatter["chatter_level_um"], chatter
    assert chatter["nonharmonic_fraction"] > 0.9, chatter
    assert chatter["detected"] is True, chatter
    assert chatter["start_line"] in flagged and chatter["start_line"] >= FIRST_TURN_LINE
    # At the tool's mode (11 kHz), not at a tooth-passing harmonic (566.7 Hz apart).
    assert abs(chatter["chatter_frequency_hz"] - 11_200) < 300, chatter
    assert abs(chatter["offset_from_harmonic_hz"]) > 50, chatter


def test_fail_on_chatter_gates_it(run, tmp_path: Path) -> None:
    prog = tmp_path / "helix.nc"
    prog.write_text(HELIX)
    r = runner.invoke(app, ["simulate", str(prog), "--fit", "--json", "--fail-on", "chatter"])
    assert r.exit_code == 1
    assert "fail-on: chatter" in r.output, r.output[-2000:]


def test_repeated_faults_print_once_per_kind(run) -> None:
    output, report, _ = run
    overloads = [f for f in report["faults"] if f["kind"] == "tool_overload"]
    assert len(overloads) > FAULTS_SHOWN_PER_KIND  # report.json keeps every one
    paragraphs = output.count("fault tool_overload at t = ")
    assert paragraphs == FAULTS_SHOWN_PER_KIND, output
    rest = overloads[FAULTS_SHOWN_PER_KIND:]
    lines = list(dict.fromkeys(str(f["line"]) for f in rest))
    named = ", ".join(lines[:8]) + (f" and {len(lines) - 8} more lines" if len(lines) > 8 else "")
    assert f"fault tool_overload: {len(rest)} more on line {named}" in " ".join(output.split())
