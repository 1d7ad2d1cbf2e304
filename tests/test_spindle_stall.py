"""A cut that would stall the spindle is named as one (session 21, a trial of real CAM programs).

A Universal Gcode Sender designer program (S1000 in aluminium on the default 800 W, 24 000 rpm
spindle) asked for 4.4 N·m, 13.7x the spindle's rated torque, and the report only listed it
among the lines above the rated torque, while the simulation held 1000 rpm: its forces were
those of a cut the spindle cannot make. The program below is ours: a 2 mm deep slot at S1000,
F1000 (0.5 mm a tooth).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from minimill.cli import app
from minimill.config import Machine
from minimill.cutting_table import SPINDLE_STALL_TORQUE_FACTOR
from typer.testing import CliRunner

runner = CliRunner()

SLOT = "G21 G90 G17\nM3 S{s}\nG0 X5 Y25 Z2\nG1 Z-2 F100\nG1 X40 F1000\nG0 Z5\nM5\nM2\n"


def _run(tmp_path: Path, rpm: int) -> tuple[str, list[dict[str, str]]]:
    prog = tmp_path / f"slot_{rpm}.nc"
    prog.write_text(SLOT.format(s=rpm))
    out = tmp_path / f"run_{rpm}"
    r = runner.invoke(app, ["simulate", str(prog), "--fit", "--out", str(out)])
    assert r.exit_code in (0, 1), r.output
    with (out / "lines.csv").open() as f:
        return " ".join(r.output.split()), list(csv.DictReader(f))


def _stalled(rows: list[dict[str, str]]) -> list[int]:
    """Lines whose torque over the cut, P = M ω from the table's mean power and speed, passes
    the stall factor times the rated torque P_rated / ω_rated (800 W at 24 000 rpm: 0.318 N·m)."""
    spindle = Machine.default().section("spindle")
    rated = spindle["rated_power_w"] / (spindle["rated_speed_rpm"] * 2 * math.pi / 60)
    out = []
    for r in rows:
        rpm = float(r["min_spindle_rpm [rpm]"])
        if rpm > 0 and float(r["mean_power_w [W]"]) / (rpm * 2 * math.pi / 60) > (
                SPINDLE_STALL_TORQUE_FACTOR * rated):
            out.append(int(r["line"]))
    return out


def test_a_slot_at_1000_rpm_stalls_the_spindle(tmp_path: Path) -> None:
    text, rows = _run(tmp_path, 1000)
    stalled = _stalled(rows)
    assert stalled == [5], stalled
    assert "more than a spindle's motor gives: it stalls there" in text, text[-3000:]
    assert "on line 5 (" in text.split("it stalls there")[1]


def test_the_same_slot_at_speed_does_not(tmp_path: Path) -> None:
    # At S10000 and the same feed per revolution's tenth (the chip 10x thinner per tooth at
    # the same F): far below the spindle's torque.
    text, rows = _run(tmp_path, 10000)
    assert _stalled(rows) == []
    assert "it stalls there" not in text
