"""A cut that would stall the spindle is named as one (session 21, a trial of real CAM programs).

A Universal Gcode Sender designer program (S1000 in aluminium on the default 800 W, 24 000 rpm
spindle) asked for 4.4 N·m, 13.7x the spindle's rated torque, and the report only listed it
among the lines above the rated torque, while the simulation held 1000 rpm: its forces were
those of a cut the spindle cannot make.

The test's cut is ours and gentle enough to have a closed form: a 1 mm slot at S1000, F200
(0.1 mm a tooth) with the rigid tool (no chatter to thin the chips), on a 100 W spindle (rated
torque 0.0398 N·m) so that an ordinary load passes three times it.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from minimill.cli import app
from minimill.config import Machine
from minimill.cutting_table import SPINDLE_STALL_TORQUE_FACTOR
from typer.testing import CliRunner

runner = CliRunner()

SLOT = "G21 G90 G17\nM3 S1000\nG0 X5 Y25 Z2\nG1 Z-1 F50\nG1 X40 F200\nG0 Z5\nM5\nM2\n"
SLOT_LINE = 5
MACHINE = ("extends: default\nspindle: {{rated_power_w: {p}}}\n"
           "axes:\n  x: {{compliance: {{model: none}}}}\n  y: {{compliance: {{model: none}}}}\n")


def _warnings(tmp_path: Path, rated_power_w: float) -> list[str]:
    prog = tmp_path / "slot.nc"
    prog.write_text(SLOT)
    m = tmp_path / f"spindle_{rated_power_w:g}.yaml"
    m.write_text(MACHINE.format(p=rated_power_w))
    r = runner.invoke(app, ["simulate", str(prog), "--fit", "-m", str(m), "--json"])
    assert r.exit_code in (0, 1), r.output
    return json.loads(r.stdout)["warnings"]


def _slot_torque() -> float:
    """Altintas' mean slot torque, N·m: one of the two teeth in the cut at a time, its
    tangential force (K_tc h + K_te) b with h = f_z sin φ over φ ∈ [0, π], times R:
    M̄ = N R b (2 K_tc f_z + π K_te) / (2π)."""
    mat, tool = Machine.default().section("material"), Machine.default().section("tool")
    n, r, b, fz = tool["teeth"], 0.5 * tool["diameter_m"], 1e-3, 200 / (1000 * 2) * 1e-3
    return n * r * b * (2 * mat["kt_n_per_m2"] * fz + math.pi * mat["edge_kte_n_per_m"]) / (
        2 * math.pi)


def test_a_slot_past_three_times_the_rated_torque_stalls_the_spindle(tmp_path: Path) -> None:
    rated = 100.0 / (24000 * 2 * math.pi / 60)
    expected = _slot_torque()  # 0.230 N·m, 5.8x the 100 W spindle's rated torque
    assert expected > SPINDLE_STALL_TORQUE_FACTOR * rated
    stall = [w for w in _warnings(tmp_path, 100.0) if "it stalls there" in w]
    assert len(stall) == 1, stall
    m = re.search(rf"\b{SLOT_LINE} \(([0-9.]+) N·m, ([0-9.]+)×\)", stall[0])
    assert m, stall[0]
    # The torque the warning judges is the cut's mean torque: within 3 % of the closed form
    # (the minimum chip and the axial force's share of the power take a little).
    assert abs(float(m[1]) - expected) < 0.03 * expected, (m[1], expected)
    assert abs(float(m[2]) - float(m[1]) / rated) < 0.01 * float(m[2])


def test_the_default_spindle_carries_the_same_slot(tmp_path: Path) -> None:
    # 800 W: rated 0.318 N·m, three times it 0.955 N·m, four times the slot's mean torque
    # (and the plunge's, the line before it, under half of it).
    assert _slot_torque() < SPINDLE_STALL_TORQUE_FACTOR * 800.0 / (24000 * 2 * math.pi / 60)
    assert not [w for w in _warnings(tmp_path, 800.0) if "it stalls there" in w]
