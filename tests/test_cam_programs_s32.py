"""What the session-32 trial's public CAM programs exposed (tests/corpus/SOURCES.md,
"Session 32 trial"), and Voxelizer 2's tool header.

Each test runs a program written here in the format of the generator that exposed the
finding (``sender_dwell_first_inch.nc``, ``voxelizer_two_tools.gcode``: rs274's canonical
calls committed next to each and compared move for move by ``test_corpus.py``); the
expectations are rs274's behaviour and figures read off the programs by hand.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from minimill import Machine, cutters
from minimill.gcode import parse_gcode, parse_gcode_file
from test_gcode_conformance import oracle

CORPUS = Path(__file__).resolve().parent / "corpus"


def _same_moves_as_rs274(program: Path, tolerance_mm: float) -> list:
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error is None
    parsed = parse_gcode_file(program)
    assert len(parsed.moves) == len(theirs.moves)
    for ours, rs274 in zip(parsed.moves, theirs.moves, strict=True):
        assert ours.kind == rs274.kind, ours
        assert ours.end == pytest.approx(rs274.end, abs=tolerance_mm), ours
    return parsed


# -- a dwell before G20: the units still come before the first move ----------------------------


def test_a_dwell_before_g20_is_not_a_move_before_the_units() -> None:
    """The gSender example KB-4's form: ``G4 P10`` on line 1, ``G20`` on line 2, then the
    moves. rs274 dwells, then switches to inches before its first STRAIGHT_FEED (its committed
    output: DWELL(10), USE_LENGTH_UNITS(CANON_UNITS_INCHES), then the feeds), and the moves are
    in inches: the rectangle's corner X1.5 Y0.75 in is (38.1, 19.05) mm. The warning "no G20 or
    G21 before the first move (line 1): read in millimetres" said the opposite of what was done;
    a dwell moves nothing, so it is gone."""
    program = CORPUS / "sender_dwell_first_inch.nc"
    canon = program.with_suffix(".canon").read_text()
    assert canon.index("DWELL(10.0000)") < canon.index("USE_LENGTH_UNITS(CANON_UNITS_INCHES)") \
        < canon.index("STRAIGHT_FEED")
    # rs274 prints inches with four decimals: 0.00005 in = 1.27 µm
    parsed = _same_moves_as_rs274(program, 0.00127)
    assert parsed.moves[0].kind == "dwell" and parsed.moves[0].dwell_s == 10.0
    assert (38.1, 19.05) in {(round(m.end[0], 3), round(m.end[1], 3)) for m in parsed.moves}
    assert not [w for w in parsed.warnings if "G20 or G21" in w], parsed.warnings


def test_without_units_the_warning_names_the_first_move_not_the_dwell() -> None:
    """No G20/G21 at all, a dwell on line 1 and the first feed on line 2: read in mm, and the
    warning names line 2, where the first move is."""
    parsed = parse_gcode("G4 P1\nG1 X1 F100\nM2\n")
    assert any(w.startswith("no G20 or G21 before the first move (line 2): read in millimetres")
               for w in parsed.warnings), parsed.warnings


# -- Voxelizer 2: a tool diameter per operation, no T words -------------------------------------


def test_voxelizers_operations_cut_with_the_tools_their_headers_declare() -> None:
    """Voxelizer 2 writes no T word: each operation opens with ``; Tool diameter: D`` (mm, as
    its moves: its Ø5 mm outline in the public file runs D/2 = 2.5 outside its square). Without
    a table every cut was the machine's Ø6 mm tool's; now the two Ø3 mm passes (lines 15-31)
    are T1's and the slot (line 35 on) T2's, Ø1 mm, numbered in order of first use. rs274 runs
    the program and the moves are its own (the header is comments); a warning says that
    nothing stops for the change between the two tools (line 34 is the Ø1 mm header)."""
    program = CORPUS / "voxelizer_two_tools.gcode"
    parsed = _same_moves_as_rs274(program, 1e-4)
    text = program.read_text().splitlines()
    assert text[33] == "; Tool diameter: 1.000000" and text[13] == "; Tool diameter: 3.000000"
    assert {m.line: m.tool for m in parsed.moves if m.line < 34} == {
        line: 1 for line in range(15, 32) if text[line - 1].startswith("G1")}
    assert {m.tool for m in parsed.moves if m.line > 34} == {2}
    assert {t: (e.diameter_mm, e.comment) for t, e in parsed.tools.items()} == {
        1: (3.0, "cylindrical"), 2: (1.0, "cylindrical")}
    [note] = [n for n in parsed.notes if n.startswith("no tool table")]
    assert "T1 Ø3 mm cylindrical (lines 14, 24), T2 Ø1 mm cylindrical (line 34)" in note
    [warning] = [w for w in parsed.warnings if "Voxelizer" in w]
    assert warning.startswith("the program's Voxelizer operations call for 2 tools (Ø3 mm from "
                              "line 14, Ø1 mm from line 34) but nothing stops for a tool change")
    # the file starts no spindle (ZMorph's CNC head is switched on by hand): the cutters are
    # those of the spindle turning, --spindle-rpm
    turning = parse_gcode_file(program, spindle_rpm=12000.0)
    rows = cutters.report_rows(turning, Machine.default())
    assert [(r["simulated_as"], r["first_line"], r["last_line"]) for r in rows] == [
        ("T1 (Ø3 mm)", 15, 31), ("T2 (Ø1 mm)", 35, 41)]


def test_voxelizer_tools_follow_the_program_units_and_a_table_wins(tmp_path: Path) -> None:
    """The diameter is in the moves' units: read as inches (``default_units="inch"``, the
    file has no G20/G21), 3.0 is 76.2 mm, as X8.5 is 215.9 mm. With a tool table the table
    decides (the header is not read): every move is tool 0's, the machine's."""
    program = CORPUS / "voxelizer_two_tools.gcode"
    inch = parse_gcode_file(program, default_units="inch")
    assert inch.tools[1].diameter_mm == pytest.approx(76.2)
    assert inch.moves[0].end[0] == pytest.approx(215.9)
    table = parse_gcode_file(program, tool_table={})
    assert {m.tool for m in table.moves} == {0}
    assert not [w for w in table.warnings if "Voxelizer" in w]


def test_a_tool_diameter_comment_without_voxelizers_header_is_not_read() -> None:
    """``; Tool diameter: 3.175`` heads other generators' files too (gcodekit4's designer, with
    ``mm``; session 29): only a file that says ``; Generated with Voxelizer`` is read so."""
    parsed = parse_gcode("; Generated G-code from Designer tool\n; Tool diameter: 3.175\n"
                         "G21\nG1 X1 F100\nM2\n")
    assert {m.tool for m in parsed.moves} == {0} and not parsed.tools


# -- Fusion 360's Haas Desktop Mill post: one tool in the header, no T word, no M6 --------------


def test_one_header_tool_and_no_t_word_is_the_tool_in_the_spindle() -> None:
    """The post writes "(Multiple tools disallowed.  Please ensure the tool in the spindle is
    T1)", lists ``(T1 D=0.125 CR=0. - ZMIN=-0.0625 - flat end mill)`` and never writes a T
    word or an M6. Every cut was the machine's Ø6 mm tool's (the public program broke it);
    now T1, 0.125 in = 3.175 mm, cuts them all, and the note says why. rs274 runs the program
    (its committed output: no CHANGE_TOOL, the two arcs) and the moves are its own."""
    program = CORPUS / "fusion_haas_desktop_no_t.nc"
    canon = program.with_suffix(".canon").read_text()
    assert "CHANGE_TOOL" not in canon and canon.count("ARC_FEED") == 2
    parsed = _same_moves_as_rs274(program, 0.00127)
    assert {m.tool for m in parsed.moves} == {1}
    assert parsed.tools[1].diameter_mm == pytest.approx(3.175)
    [note] = [n for n in parsed.notes if n.startswith("no tool table")]
    assert note.startswith("no tool table: the program has no T word nor M6, and its header "
                           "declares one tool, T1 Ø3.175 mm flat end mill (line 9): every cut "
                           "uses it")
    assert not [w for w in parsed.warnings if "tool" in w], parsed.warnings


def test_with_a_t_word_or_a_table_the_header_tool_is_not_taken() -> None:
    """A T word without M6 is session 31's case (LinuxCNC keeps tool 0 in the spindle, the
    warning says so); two header tools say nothing of which one is in; a table decides for
    itself: in each the machine's tool (0) cuts."""
    text = (CORPUS / "fusion_haas_desktop_no_t.nc").read_text()
    with_t = parse_gcode(text.replace("N25 S5000 M3", "N25 T1 S5000 M3"))
    assert {m.tool for m in with_t.moves} == {0}
    assert any("selected but never loaded" in w for w in with_t.warnings), with_t.warnings
    two = parse_gcode(text.replace("(T1 D=0.125", "(T2 D=0.25 CR=0. - flat end mill)\n(T1 D=0.125"))
    assert {m.tool for m in two.moves} == {0}
    table = parse_gcode(text, tool_table={})
    assert {m.tool for m in table.moves} == {0}


# -- a tapered tool declared, no T word: the V-carving cut by the machine's end mill -----------


def test_a_tapered_tool_with_no_t_word_is_named() -> None:
    """The gSender example KB-63's form: APT tool statements, the second a V-bit
    ``(TOOL/MILL,0.0250,0,10.0000,30.0)`` (tip 0.025 mm, 30° taper), no T word, no M6. The
    tapered tool is not declared (the straight end mill model would take its tip for the
    cutter), so the machine's Ø6 mm end mill cut the V-carving (the public one broke it) and
    nothing said so; a warning names the V-bit and its line. A program with a T word has the
    no-table warning name the T word, and (since session 35: Carbide Create's ``M6T390``
    after its 45° V-bit's statement read as just another ignored tool) a warning that the
    V-bit its comments declare is cut as the machine's end mill."""
    text = ("%\n(TOOL/MILL,0.1,0.05,0.000,0)\nM3 S15000\nG21\nG90\nG0X0.000Y0.000Z5.000\n"
            "(TOOL/MILL,0.0250,0,10.0000,30.0)\nG0X10.000Y10.000\nG1Z-1.000F300.0\n"
            "G1X20.000Y12.000Z-1.500F600.0\nG0Z5.000\nM5\nM30\n%\n")
    parsed = parse_gcode(text)
    assert {m.tool for m in parsed.moves} == {0} and not parsed.tools
    [w] = [w for w in parsed.warnings if "tapered" in w]
    assert w.startswith("the program's comments declare a tapered tool, a V-bit or an engraver "
                        "(TOOL/MILL Ø0.025 mm at the tip, 30° taper, line 7), and it has no T "
                        "word: every cut uses the machine's tool")
    with_t = parse_gcode(text.replace("30.0)\n", "30.0)\nT1 M6\n"))
    [w] = [w for w in with_t.warnings if "tapered" in w]
    assert w.startswith("the program's comments declare a tapered tool, a V-bit or an engraver "
                        "(TOOL/MILL Ø0.025 mm at the tip, 30° taper, line 7): the cuts of the T "
                        "word that loads it use the machine's tool, a straight end mill"), w
    assert any(w.startswith("no tool table: T1 (line 8) ignored") for w in with_t.warnings), \
        with_t.warnings


def test_a_flat_header_tool_beside_a_tapered_one_is_not_taken_as_the_spindles() -> None:
    """Fusion's header listing a chamfer mill (TAPER=90DEG, never declared) and a flat end
    mill, no T word: two tools, so the header says nothing of which one is in; the machine's
    tool cuts, and the tapered-tool warning says so."""
    parsed = parse_gcode("(T1 D=0.2 CR=0. TAPER=90DEG - ZMIN=-0.2 - CHAMFER MILL)\n"
                         "(T2 D=3. CR=0. - ZMIN=-1. - FLAT END MILL)\nG21\nS9000 M3\n"
                         "G0 X0 Y0 Z5\nG1 Z-1 F100\nG1 X10\nM30\n")
    assert {m.tool for m in parsed.moves} == {0}
    [w] = [w for w in parsed.warnings if "tapered" in w]
    assert "(T1 Ø0.2 mm, TAPER=90°, line 1)" in w and "every cut uses the machine's tool" in w


# -- Voxelizer 2's tool shape: only a flat end mill is the cutting model's -----------------------


def _voxelizer(shape3: str | None) -> str:
    """voxelizer_two_tools.gcode with the third operation's shape line (line 33) replaced
    (None: dropped, the lines after it one up)."""
    lines = (CORPUS / "voxelizer_two_tools.gcode").read_text().splitlines()
    assert lines[32] == "; Tool shape: Cylindrical"
    if shape3 is None:
        del lines[32]
    else:
        lines[32] = f"; Tool shape: {shape3}"
    return "\n".join(lines) + "\n"


def test_a_voxelizer_shape_other_than_cylindrical_is_no_tool_and_named() -> None:
    """The public file's operations say ``; Tool shape: Cylindrical``, a flat end mill, the
    cutting model's cutter. Our third operation says ``Ball`` instead (a shape the model's
    straight end mill is not): its Ø1 mm is not declared, its moves (line 35 on) are the
    machine's tool 0, the first two stay T1 Ø3 mm; a warning quotes the shape line, 33, and
    the tool-change warning lists it beside Ø3 mm. With no tapered tool in the comments the
    V-bit warning stays silent (it is no TOOL/MILL nor Fusion taper)."""
    parsed = parse_gcode(_voxelizer("Ball"))
    assert {m.tool for m in parsed.moves if m.line > 34} == {0}
    assert {m.tool for m in parsed.moves if 15 <= m.line <= 31} == {1}
    assert {t: e.diameter_mm for t, e in parsed.tools.items()} == {1: 3.0}
    [shape] = [w for w in parsed.warnings if "tool shape" in w]
    assert shape.startswith("the program's Voxelizer operations declare a tool shape the "
                            "cutting model has not ('; Tool shape: Ball' on line 33, Ø1 mm): "
                            "it has a straight end mill only, so those operations cut with "
                            "the machine's tool")
    [change] = [w for w in parsed.warnings if "nothing stops" in w]
    assert change.startswith("the program's Voxelizer operations call for 2 tools (Ø3 mm from "
                             "line 14, Ø1 mm Ball from line 34)")
    assert "or with the machine's where the shape is not a flat end mill" in change
    [note] = [n for n in parsed.notes if n.startswith("no tool table")]
    assert "T1 Ø3 mm cylindrical (lines 14, 24)" in note and "T2" not in note
    assert not [w for w in parsed.warnings if "tapered" in w]


def test_every_voxelizer_shape_other_than_flat_leaves_the_machines_tool() -> None:
    """All three operations ``V-shaped`` (a name of our own: any shape but cylindrical or
    flat is treated alike): no tool is declared, every move is tool 0's, and no note claims
    a declared tool cuts; the warning names the first three shape lines, 13, 23 and 33."""
    text = _voxelizer("V-shaped").replace("; Tool shape: Cylindrical", "; Tool shape: V-shaped")
    parsed = parse_gcode(text)
    assert {m.tool for m in parsed.moves} == {0} and not parsed.tools
    [shape] = [w for w in parsed.warnings if "tool shape" in w]
    assert ("('; Tool shape: V-shaped' on line 13, Ø3 mm; '; Tool shape: V-shaped' on line 23, "
            "Ø3 mm; '; Tool shape: V-shaped' on line 33, Ø1 mm)") in shape
    assert not [n for n in parsed.notes if n.startswith("no tool table")]


def test_a_voxelizer_operation_without_a_shape_line_is_taken_as_flat() -> None:
    """No Voxelizer file read writes an operation without ``; Tool shape:``; one without it
    (line 33 dropped, the Ø1 mm line now 33) is taken as a flat end mill, as the diameter
    line alone says nothing else: T2 Ø1 mm from line 34 (its moves start there), with no
    shape and no shape warning. A shape does not carry over from the operation before."""
    parsed = parse_gcode(_voxelizer(None))
    assert {t: (e.diameter_mm, e.comment) for t, e in parsed.tools.items()} == {
        1: (3.0, "cylindrical"), 2: (1.0, "")}
    assert {m.tool for m in parsed.moves if m.line >= 34} == {2}
    assert not [w for w in parsed.warnings if "tool shape" in w]
