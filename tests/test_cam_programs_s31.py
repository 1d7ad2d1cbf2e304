"""What the session-31 trial's public CAM programs exposed (tests/corpus/SOURCES.md,
"Session 31 trial").

Each test runs a program written here in the format of the generator that exposed the
finding (``pcbgcode_drill_rack.nc``, with rs274's canonical calls committed next to it and
compared move for move by ``test_corpus.py``, and the corpus's ``fusion_grbl.nc``); the
expectations are rs274's behaviour and figures read off the programs by hand.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from minimill import Machine, cutters
from minimill.gcode import parse_gcode_file
from test_gcode_conformance import oracle

CORPUS = Path(__file__).resolve().parent / "corpus"


# -- pcb-gcode's drill rack: the program's own drills ---------------------------------------------


def test_pcb_gcodes_drill_rack_gives_the_drills_their_size() -> None:
    """pcb-gcode (Eagle's ULP) heads its drill file with the rack, ``( T01 | 0.700mm 0.0276in
    | ... )``, and loads each drill with ``M06 T01``. Without a tool table every hole was
    drilled by the machine's Ø6 mm end mill, the warning naming T1..T3 "ignored"; the rack's
    mm figures are the drills now (0.7, 1.0 and 3.2 mm: not 0.0276 in = 0.701 mm, the
    rounded inch figure). rs274 runs the program (its committed output: no error, the three
    tool changes) and the moves are its own: the rack is a comment."""
    program = CORPUS / "pcbgcode_drill_rack.nc"
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error is None
    canon = program.with_suffix(".canon").read_text()
    assert [c for c in ("CHANGE_TOOL(1)", "CHANGE_TOOL(2)", "CHANGE_TOOL(3)") if c in canon] == [
        "CHANGE_TOOL(1)", "CHANGE_TOOL(2)", "CHANGE_TOOL(3)"]
    parsed = parse_gcode_file(program)
    assert len(parsed.moves) == len(theirs.moves)
    for ours, rs274 in zip(parsed.moves, theirs.moves, strict=True):
        # rs274 prints inches with four decimals: 0.00005 in = 1.27 µm
        assert ours.end == pytest.approx(rs274.end, abs=0.00127), ours
    assert {t: parsed.tools[t].diameter_mm for t in (1, 2, 3)} == {1: 0.7, 2: 1.0, 3: 3.2}
    assert not [w for w in parsed.warnings if w.startswith("no tool table")]
    [note] = [n for n in parsed.notes if n.startswith("no tool table")]
    assert note.startswith("no tool table: the cuts use the tools the program's comments "
                           "declare, T1 Ø0.7 mm drill (line 24), T2 Ø1 mm drill (line 25), "
                           "T3 Ø3.2 mm drill (line 26)")
    rows = cutters.report_rows(parsed, Machine.default())
    assert [r["simulated_as"] for r in rows] == ["T1 (Ø0.7 mm)", "T2 (Ø1 mm)", "T3 (Ø3.2 mm)"]
    # the holes: T1's three at y = 0.3 in, T3's two at x = 1.2 in (G82 to Z-0.065 in)
    bottoms = sorted({(round(m.end[0], 2), round(m.end[1], 2)) for m in parsed.moves
                      if m.kind == "feed" and m.end[2] == pytest.approx(-1.651, abs=1e-3)})
    assert bottoms == [(7.62, 7.62), (7.62, 20.32), (10.16, 7.62), (12.7, 7.62),
                       (20.32, 20.32), (30.48, 5.08), (30.48, 25.4)]
    assert {m.tool for m in parsed.moves if m.end[0] == pytest.approx(30.48)} == {3}


# -- a T word without M6, no tool table --------------------------------------------------------


def test_a_t_word_no_m6_loads_is_not_sent_to_a_tool_table() -> None:
    """Fusion 360's grbl post writes ``(T1  D=3.175 CR=0 - ZMIN=-2 - flat end mill)`` and
    then ``T1`` with no M6 (shooshx/led_floor's 1024_block_14bit.nc, the corpus's
    fusion_grbl.nc). rs274 selects T1 and never changes the tool (SELECT_TOOL(1), no
    CHANGE_TOOL), so tool 0 cuts with or without a table; the warning told the user to
    "give --tool-table FILE", which changes nothing. It now says what does (an M6), and
    that the comments' Ø3.175 mm is not the cutter until then."""
    program = CORPUS / "fusion_grbl.nc"
    canon = program.with_suffix(".canon").read_text()
    assert "SELECT_TOOL(1)" in canon and "CHANGE_TOOL" not in canon
    parsed = parse_gcode_file(program)
    assert {m.tool for m in parsed.moves} == {0}
    [warned] = [w for w in parsed.warnings if w.startswith("no tool table")]
    assert warned == (
        "no tool table: T1 (line 8) selected but never loaded: the program has no M6, so the "
        "spindle keeps tool 0, as in LinuxCNC, and every cut uses the machine's tool, with a "
        "tool table too; the comments' T1 Ø3.175 mm (line 2) cuts only once an M6 loads it "
        "(put M6 after the T word, or make the machine's tool the one the operator puts in)")
    assert not [n for n in parsed.notes if n.startswith("no tool table")]


def test_with_the_m6_the_declared_tool_cuts(tmp_path: Path) -> None:
    """The same program with ``T1 M6``: rs274 changes to T1, the comments' Ø3.175 mm cuts
    and no warning names T1."""
    text = (CORPUS / "fusion_grbl.nc").read_text()
    program = tmp_path / "grbl_m6.nc"
    program.write_text(text.replace("\nT1\n", "\nT1 M6\n", 1))
    assert "CHANGE_TOOL(1)" in oracle.run_rs274(program)
    parsed = parse_gcode_file(program)
    assert {m.tool for m in parsed.moves} == {1}
    assert parsed.tools[1].diameter_mm == pytest.approx(3.175)
    assert not [w for w in parsed.warnings if w.startswith("no tool table")]
