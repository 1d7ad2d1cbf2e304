"""Cutter radius compensation: closed-form geometry and what rs274 cannot show.

The move-for-move comparison with LinuxCNC is in the conformance test
(``tests/gcode_cases/comp_*.ngc``, ``err_comp_*.ngc``) and the generated
outlines (``test_gcode_comp_random.py``); these checks need no rs274.
"""

from __future__ import annotations

import math

import pytest
from minimill import GCodeError, parse_gcode
from minimill.program import Tool

TOOLS = {1: Tool(1, 0.0, 6.0), 2: Tool(2, 0.0, 10.0)}


def _moves(text: str) -> list:
    return parse_gcode(text, tool_table=TOOLS).moves


def test_outside_of_a_square_is_offset_lines_joined_by_tool_radius_arcs() -> None:
    # G41 on a clockwise square: the tool stays r = 3 mm outside, every corner an arc of r
    moves = _moves("G21 G17 F100\nT1 M6\nG0 X-10 Y-10\nG41 D1\nG1 X0 Y0\nG1 Y20\n"
                   "G1 X20\nG1 Y0\nG1 X0\nG1 Y20\nG40\nG1 X-10 Y-10\nM2\n")
    arcs = [m for m in moves if m.kind.startswith("arc")]
    assert len(arcs) == 4
    for arc in arcs:
        assert arc.kind == "arc_cw"
        corner = arc.center[:2]
        assert corner in {(0.0, 0.0), (0.0, 20.0), (20.0, 20.0), (20.0, 0.0)}
        for point in (arc.start, arc.end):
            assert math.hypot(point[0] - corner[0], point[1] - corner[1]) == pytest.approx(3.0)
    lines = [m for m in moves if m.kind == "feed" and m.line in (7, 8, 9)]
    # the edges X20 (line 7), Y0 (8), X0 (9), each after its corner arc: 3 mm outside
    assert lines[0].start == pytest.approx((0.0, 23.0, 0.0))
    assert lines[0].end == pytest.approx((20.0, 23.0, 0.0))
    assert lines[1].end == pytest.approx((23.0, 0.0, 0.0))
    assert lines[2].end == pytest.approx((0.0, -3.0, 0.0))


def test_inside_corner_is_where_the_offset_lines_cross() -> None:
    # G41 on a counter-clockwise pocket: the tool is inside, corners at (r, r) from the walls
    moves = _moves("G21 G17 F100\nT2 M6\nG0 X20 Y10\nG41 D2\nG1 X40 Y10\nG1 X40 Y30\n"
                   "G1 X0 Y30\nG1 X0 Y0\nG1 X40 Y0\nG1 X40 Y10\nG40\nG1 X20 Y10\nM2\n")
    assert not [m for m in moves if m.kind.startswith("arc")]
    ends = {(round(m.end[0], 9), round(m.end[1], 9)) for m in moves}
    assert {(35.0, 25.0), (5.0, 25.0), (5.0, 5.0), (35.0, 5.0)} <= ends


def test_circle_radius_grows_or_shrinks_by_the_tool_radius() -> None:
    for side, expected in (("G42", 25.0), ("G41", 15.0)):  # G3: G42 outside, G41 inside
        moves = _moves(f"G21 G17 F100\nT2 M6\nG0 X0 Y0\n{side} D2\nG1 X0 Y-20\n"
                       "G3 X0 Y-20 I0 J20\nG40\nG1 X0 Y0\nM2\n")
        circle = [m for m in moves if m.line == 6][-1]  # after any corner arc
        assert circle.center == pytest.approx((0.0, 0.0, 0.0))
        assert math.hypot(circle.end[0], circle.end[1]) == pytest.approx(expected)


def test_moves_held_for_their_corner_keep_their_own_spindle_speed() -> None:
    # the S word comes after the X20 move was read but before its corner is known
    program = parse_gcode("G21 G17 F100\nT1 M6\nS1000 M3\nG0 X-10 Y0\nG41 D1\nG1 X0 Y0\n"
                          "G1 X20\nS2000\nG1 Y20\nG40\nM2\n", tool_table=TOOLS)
    by_line = {m.line: m.spindle_rpm for m in program.moves}
    assert by_line[7] == 1000.0 and by_line[9] == 2000.0


def test_a_program_ending_with_compensation_on_keeps_its_moves_and_warns() -> None:
    program = parse_gcode("%\nG21 G17 F100\nT1 M6\nG0 X-10 Y0\nG41 D1\nG1 X0 Y0\nG1 X20\n%\n",
                          tool_table=TOOLS)
    assert program.moves[-1].end == pytest.approx((20.0, 3.0, 0.0))
    assert any("cutter radius compensation on" in w for w in program.warnings)


@pytest.mark.parametrize(("text", "line", "fragment"), [
    ("G21 F100\nT1 M6\nG41 D1\nG1 X2\nM2\n", 4, "entry move"),
    ("G21 F100\nG19\nG41.1 D4\nM2\n", 3, "XY plane"),
    ("G21 F100\nG41.1 D4\nG1 X10\nG1 X20 Y[#5420]\nM2\n", 4, "#5420"),
])
def test_refusals_name_the_line(text: str, line: int, fragment: str) -> None:
    with pytest.raises(GCodeError) as caught:
        parse_gcode(text, tool_table=TOOLS)
    assert caught.value.line == line
    assert fragment in caught.value.message


def test_a_compensated_contour_runs_as_a_job_offset_by_the_machine_tool_radius(
    tmp_path,
) -> None:
    """End to end: G41 D1 round a 40 x 20 mm rectangle (clockwise: the tool outside),
    with tool 1 of the table as the default machine's Ø6 mm end mill. The moves the job
    ran are the contour's edges 3 mm outside, joined by quarter arcs of 3 mm about the
    corners (closed form), and the job plans and simulates them as ordinary moves."""
    import minimill
    from minimill import Machine

    machine = Machine.default()
    radius = 3.0  # the default machine's tool: Ø6 mm (config.py, tool.diameter_m)
    program = tmp_path / "contour.nc"
    program.write_text("G21 G90 G17 G94 G54\nT1 M6\nS12000 M3\nG0 Z5\nG0 X-10 Y-10\n"
                       "G1 Z-0.2 F600\nG41 D1\nG1 X0 Y0\nG1 Y20\nG1 X40\nG1 Y0\nG1 X0\n"
                       "G40\nG1 X-10 Y-10\nG0 Z5\nM5\nM2\n")
    result = minimill.run_job(program, machine, gcode_options={
        "tool_table": {1: Tool(1, 0.0, 2 * radius)}})
    assert result.report["stable"]
    start = next(m.end for m in result.program.moves if m.line == 5)  # G0 X-10 Y-10
    offset = start[0] + 10.0, start[1] + 10.0
    moves = [m for m in result.program.moves if m.line in range(9, 14)]

    def program_xy(point):  # machine -> program coordinates (G54)
        return (round(point[0] - offset[0], 9), round(point[1] - offset[1], 9))

    edges = [(program_xy(m.start), program_xy(m.end)) for m in moves if m.kind == "feed"]
    # the first edge starts where the entry move's offset (45 degrees, 3 mm to its left)
    # crosses X-3: a concave corner
    entry_y = round(-3.0 + 3.0 * math.sqrt(2.0), 9)
    assert edges == [((-3.0, entry_y), (-3.0, 20.0)), ((0.0, 23.0), (40.0, 23.0)),
                     ((43.0, 20.0), (43.0, 0.0)), ((40.0, -3.0), (0.0, -3.0))]
    arcs = [m for m in moves if m.kind.startswith("arc")]
    assert [program_xy(a.center) for a in arcs] == [(0.0, 20.0), (40.0, 20.0), (40.0, 0.0)]
    for arc in arcs:
        assert arc.kind == "arc_cw"
        for point in (arc.start, arc.end):
            assert math.dist(point[:2], arc.center[:2]) == pytest.approx(radius)
    assert any("3 mm to the left" in w and "tool 1" in w for w in result.program.warnings)


def test_the_first_g41_warns_of_the_radius_and_where_it_comes_from() -> None:
    from_table = parse_gcode("G21 F100\nT2 M6\nG0 X-20\nG42 D2\nG1 X0\nG40\nM2\n",
                             tool_table=TOOLS).warnings
    assert any("5 mm to the right" in w and "tool 2's diameter in the tool table (10 mm)" in w
               and "wear" in w for w in from_table)
    from_word = parse_gcode("G21 F100\nG0 X-20\nG41.1 D4\nG1 X0\nG40\nM2\n").warnings
    assert any("2 mm to the left" in w and "D word of G41.1" in w for w in from_word)


@pytest.mark.parametrize(("text", "line", "fragment"), [
    ("G21 F100\nG0 X-20\nG41 D1\nG1 X0\nM2\n", 3, "no tool table"),
    ("G21 F100\nG0 X-20\nG1 X0 D1\nM2\n", 3, "D word with no G41"),
    ("G21 F100\nG0 X-20\nG41.1 D4\nG1 X0\nG43\nM2\n", 5, "tool length"),
    ("G21 F100\nG0 X-20\nG41.1 D4\nG1 X0\nM62 P1\nM2\n", 5, "digital output"),
    ("G21 F100\nG0 X-20\nG41.1 D4\nG1 X0\nG10 L20 P0 X1\nM2\n", 5, "active coordinate"),
])
def test_refusals_without_a_table_and_under_comp(text: str, line: int, fragment: str) -> None:
    with pytest.raises(GCodeError) as caught:
        parse_gcode(text)
    assert caught.value.line == line
    assert fragment in caught.value.message


def test_programs_without_compensation_keep_the_fast_path() -> None:
    from minimill.gcode.interpreter import Interpreter

    interpreter = Interpreter("G21 G90 F100\nG1 X1\nG1 X2\nM2\n")
    interpreter.run()
    assert interpreter.emitter.comp is None
