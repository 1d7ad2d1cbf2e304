"""The tools a CAM program's comments declare (`minimill.gcode.tool_header`), cut with when
the job has no tool table. The expected entries are read off the formats by hand: Fusion
360's header list ``(T1 D=6. CR=0. - ZMIN=-3. - FLAT END MILL)`` in the program's units (the
corpus' fusion_linuxcnc_mm.ngc and fusion_linuxcnc_inch_r.ngc carry it), and Carbide Create's
``(TOOL/MILL,6.00, 0.00, 0.00, 0.00)`` before the ``M6T102`` that loads it. The moves must
stay those of the same program without the comments, which is what rs274 gives for it."""

from __future__ import annotations

import pytest

from minimill import Machine
from minimill.gcode import parse_gcode
from minimill.job import cutting_config

FUSION = """(1001)
(T1 D=6. CR=0. - ZMIN=-3. - FLAT END MILL)
(T2 D=3. CR=0. TAPER=118DEG - ZMIN=-8.901 - DRILL)
G90 G94 G40 G17
G21
T1 M6
S9000 M3
G0 X10 Y10 Z5
G1 Z-1 F300
G43 H1 G1 X20 Y10 F600
G1 X20 Y20
G1 X10 Y20
G0 Z5
T2 M6
S5000 M3
G0 X30 Y30
G1 Z-3 F100
G0 Z5
T3 M6
G0 X40 Y40
G1 Z-0.5 F100
G0 Z5
M5
M30
"""


def test_fusions_header_list_in_mm_and_inch() -> None:
    p = parse_gcode(FUSION)
    assert {t: (e.diameter_mm, e.corner_radius_mm, e.comment) for t, e in p.tools.items()} == {
        1: (6.0, 0.0, "flat end mill"), 2: (3.0, 0.0, "drill")}
    inch = parse_gcode("(T1 D=0.25 CR=0. - ZMIN=-0.125 - FLAT END MILL)\nG20\nT1 M6\nS9000 M3\n"
                       "G0 X1 Y1 Z0.2\nG1 Z-0.05 F10\nM5\nM2\n")
    assert inch.tools[1].diameter_mm == pytest.approx(6.35)


def test_the_moves_are_those_of_the_program_without_the_comments() -> None:
    """G43 H1 with no table: rs274 adds no length whatever a comment says; nothing of the
    header reaches the moves."""
    bare = "\n".join("(a comment)" if line.startswith("(T") else line
                     for line in FUSION.splitlines()) + "\n"
    assert parse_gcode(FUSION).moves == parse_gcode(bare).moves


def test_the_job_cuts_with_the_declared_tools_and_says_so() -> None:
    p = parse_gcode(FUSION)
    cfg = cutting_config(Machine.default(), p)
    diameters = sorted(c["tool"]["diameter_m"] for c in cfg["cutters"].values())
    assert diameters == [pytest.approx(0.003), pytest.approx(0.006), pytest.approx(0.006)]
    (note,) = [n for n in p.notes if "comments declare" in n]
    assert "T1 Ø6 mm flat end mill (line 2)" in note and "T2 Ø3 mm drill (line 3)" in note
    # T3 is declared nowhere: the warning names it alone; T1 and T2 as cut with their own.
    (warning,) = [w for w in p.warnings if w.startswith("no tool table")]
    assert "T3 (line 19)" in warning and "T1 (" not in warning
    assert "T1, T2 cut with the diameter the program's comments declare" in warning


def test_carbide_creates_apt_tool_before_its_m6() -> None:
    p = parse_gcode("(stockMin:0.00mm, 0.00mm, -12.70mm)\n(stockMax:100.00mm, 80.00mm, 0.00mm)\n"
                    "G90\nG21\n(TOOL/MILL,3.175, 0.00, 0.00, 0.00)\nM6T102\nM03S18000\n"
                    "G0X10Y10Z5\nG1Z-1F300\nG1X20F1000\nG0Z5\nM05\nM02\n")
    assert p.tools[102].diameter_mm == pytest.approx(3.175)
    assert not any(w.startswith("no tool table") for w in p.warnings)


def test_a_tool_table_wins_over_the_comments() -> None:
    p = parse_gcode(FUSION, tool_table={1: 8.0, 2: 4.0, 3: 2.0})
    assert {t: e.diameter_mm for t, e in p.tools.items() if e.diameter_mm} == {}
    assert not any("comments declare" in n for n in p.notes)


def test_a_tapered_tool_is_not_declared() -> None:
    """Carbide Create's V-bit, (TOOL/MILL,0.03, 0.00, 10.00, 45.00): D is the tip of a 45°
    flank, no end mill of 0.03 mm; Fusion's engraver with TAPER=90DEG likewise. Both stay
    undeclared (the no-table warning names them); a drill's point angle does not count."""
    p = parse_gcode("G21\n(TOOL/MILL,0.03, 0.00, 10.00, 45.00)\nM6T390\nM3S18000\n"
                    "G0X1Y1Z1\nG1Z-0.1F100\nG0Z5\nM5\nM2\n")
    assert 390 not in p.tools
    assert any("T390" in w for w in p.warnings if w.startswith("no tool table"))
    f = parse_gcode("(T1 D=0.2 CR=0. TAPER=90DEG - ZMIN=-0.2 - CHAMFER MILL)\n"
                    "(T2 D=3. CR=0. TAPER=118DEG - ZMIN=-8. - DRILL)\nG21\nT1 M6\nS9000 M3\n"
                    "G0 X1 Y1 Z1\nG1 Z-0.1 F100\nT2 M6\nG1 Z-1 F100\nM5\nM2\n")
    assert 1 not in f.tools and f.tools[2].diameter_mm == 3.0


def test_a_preselected_tool_that_is_never_loaded_is_not_in_the_note() -> None:
    """Fusion's preselect: T1 M6, then T2 alone (the changer fetches it): T2 never enters the
    spindle, so the note names T1 only."""
    p = parse_gcode("(T1 D=6. CR=0. - FLAT END MILL)\n(T2 D=3. CR=0. - FLAT END MILL)\nG21\n"
                    "T1 M6\nT2\nS9000 M3\nG0 X1 Y1 Z1\nG1 Z-0.5 F100\nM5\nM2\n")
    (note,) = [n for n in p.notes if "comments declare" in n]
    assert "T1 Ø6 mm" in note and "T2" not in note
