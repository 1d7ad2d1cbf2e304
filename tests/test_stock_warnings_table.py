"""`minimill.workpiece.stock_warnings` on a table program (the interpreter's column store,
read without building a `Move` per line) against the same program as a plain `Program` of
`Move` objects (the per-move path): the same warnings, to the character, over slots on and
off the stock, a stopped spindle, two table tools and no cut below the top; a program with an
arc takes the `Move` path itself."""

from __future__ import annotations

from pathlib import Path

import pytest
from minimill import Machine, parse_gcode
from minimill.program import Program
from minimill.workpiece import parse_options, stock_warnings

SLOT = (Path(__file__).resolve().parent.parent / "gcode_samples" / "slot.nc").read_text()
OFF = (SLOT.replace("X-5 Y20", "X-100 Y20").replace("G0 Z-0.3", "G1 Z-0.3 F600")
       .replace("X65 F2100", "X-70 F2100"))
TOOLS = """G21 G90 G17 G94 G54
G10 L1 P1 R2 Z40
G10 L1 P2 R4 Z55
T1 M6 G43 H1
S12000 M3
G0 X-20 Y10 Z5
G1 Z-1 F300
G1 X10 F900
G1 X30 Y40
T2 M6 G43 H2
S8000 M3
G0 X70 Y10 Z5
G1 Z-1 F300
G1 X90 F900
M5
G1 X120 F900
G1 Z-2
M30
"""
ABOVE = "G21 G90 G54\nS9000 M3\nG0 X0 Y0 Z5\nG1 X30 Y30 F600\nG1 Z1\nM30\n"
ARC = "G21 G90 G17 G54\nS9000 M3\nG0 X-30 Y10 Z5\nG1 Z-1 F300\nG2 X-10 Y10 I10 J0 F600\nM30\n"


def _plain(program: Program) -> Program:
    return Program(list(program.moves), list(program.messages), program.source,
                   list(program.warnings), list(program.events), dict(program.tools),
                   list(program.speed_words))


@pytest.mark.parametrize("text", [SLOT, OFF, TOOLS, ABOVE, ARC])
def test_table_program_warns_as_its_moves(text: str) -> None:
    machine = Machine.default()
    table = parse_gcode(text, **parse_options(machine))
    reference = parse_gcode(text, **parse_options(machine))
    assert table.move_table is not None
    got = stock_warnings(table, machine)
    # The columns were read, not the moves, unless an arc cuts (its box needs the `Move`).
    assert (table.move_table is None) == (text is ARC)
    assert got == stock_warnings(_plain(reference), machine)
    if text in (OFF, TOOLS):
        assert got and "cut air" in got[0]
    if text is ABOVE:
        assert got and "no cutting move goes below" in got[0]
