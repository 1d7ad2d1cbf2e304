"""A spindle stopped at the bottom of a hole the tool then backs out of (G86 P0) is the
tool's spring-back, not a crash; a stopped tool moved anywhere else still crashes.

G86 as ``rs274`` runs it: feed to the bottom, dwell P, stop the spindle, rapid out, start
the spindle again. With P0 the spindle stops (at once, in the simulation) while the tool
still pushes the floor with the drilling thrust; the Z drive, holding against it, springs
the tool a few micrometres into the floor, and the core's ``spindle_off_in_cut`` check
sees a stopped tool remove stock. The references below are geometry: a Ø6 mm bore 5 mm
into the default block (its top is program Z0) is π·3²·5 = 141.37 mm³; a stopped tool
that goes down into the block or sideways through it at depth passes through stock no
turning tool removed, a crash by definition.
"""

from __future__ import annotations

import math

import pytest
from minimill.config import Machine
from minimill.gcode import parse_gcode
from minimill.job import JobResult, run_job

#: Two G86 holes 5 mm deep in the default block (X 0-60, Y 0-50): line 5 with P0, line 6 P0.5.
G86 = ("G21 G90 G17 G94\nS3000 M3\nG0 X10 Y25 Z5\nF100\nG99 G86 X10 Y25 Z-5 R1 P0\n"
       "G86 X20 Y25 Z-5 R1 P0.5\nG80\nG0 Z10\nM5\nM30\n")
BORE_MM3 = math.pi * 3.0**2 * 5.0


def _run(text: str) -> JobResult:
    m = Machine.default()
    return run_job(parse_gcode(text, work_offset_mm=m.work_offset_mm,
                               initial_position_mm=m.home_mm), m)


def _crashes(res: JobResult) -> list[dict[str, object]]:
    return [f for f in res.report["faults"] if f["kind"] == "spindle_off_in_cut"]


def test_g86_p0_backing_out_of_its_bore_is_a_note_not_a_crash() -> None:
    res = _run(G86)
    # rs274's order: the rapid out of each bore runs with the spindle stopped
    out = [m for m in res.program.moves if m.kind == "rapid" and m.line in (5, 6)
           and m.start[2] < m.end[2]]
    assert [(m.line, m.spindle_rpm) for m in out] == [(5, 0.0), (6, 0.0)]
    assert _crashes(res) == [], res.report["faults"]
    assert res.report["verdict"] != "faults"
    (note,) = [n for n in res.report["notes"] if "into the floor" in n]
    assert note.startswith("line 5: the spindle stopped at the bottom of a hole the tool")
    assert "not a spindle_off_in_cut crash" in note and "dwell" in note
    # the figure is micrometres of spring-back, far less than a chip's millimetres
    dip_um = float(note.split("sprang it ")[1].split(" µm")[0])
    assert 1.0 < dip_um < 50.0, note
    cut = res.report["cutting"]
    assert cut["removed_stopped_mm3"] == 0.0
    # two bores, and a few µm of floor: the map's circle of 50 µm cells is within 0.5 %
    assert cut["removed_volume_mm3"] == pytest.approx(2 * BORE_MM3, rel=5e-3)


@pytest.mark.parametrize(("text", "line"), [
    # a G0 into the block's top at a stopped spindle
    ("G21 G90 G17 G94\nS3000 M3\nG0 X10 Y25 Z2\nM5\nG0 Z-2\nM30\n", 5),
    # the tool fed 3 mm down, stopped, then out sideways through the uncut block
    ("G21 G90 G17 G94\nS3000 M3\nG0 X10 Y25 Z1\nG1 Z-3 F100\nM5\nG0 X20\nM30\n", 6),
    # backing out of its own hole at first, then sideways at depth, all at the stopped spindle
    ("G21 G90 G17 G94\nS3000 M3\nG0 X10 Y25 Z1\nG1 Z-5 F100\nM5\nG0 Z-2\nG0 X20\nM30\n",
     None),
], ids=["g0-into-stock", "sideways-out", "out-then-sideways"])
def test_a_stopped_tool_moved_through_uncut_stock_still_crashes(text: str,
                                                                line: int | None) -> None:
    res = _run(text)
    crashes = _crashes(res)
    assert len(crashes) == 1, res.report["faults"]
    if line is not None:
        assert crashes[0]["line"] == line
    assert res.report["verdict"] == "faults"
    assert not [n for n in res.report["notes"] if "into the floor" in n]
    assert res.report["cutting"]["removed_stopped_mm3"] > 0.0


def test_a_stopped_tool_dragged_back_along_its_slot_is_not_read_as_a_spring_back() -> None:
    """The spring-back reading is a hole's (a retrace along Z): a slot fed along X, the
    spindle stopped, the tool dragged back along the slot it cut, rubs its walls with a
    stopped tool; whatever the core's check finds there stays its fault, never the note."""
    res = _run("G21 G90 G17 G94\nS3000 M3\nG0 X-5 Y25 Z1\nG1 Z-1 F100\nG1 X20 F300\nM5\n"
               "G1 X-5 F300\nM30\n")
    assert not [n for n in res.report.get("notes", []) if "into the floor" in n]
    assert [f["line"] for f in _crashes(res)] in ([], [7])
