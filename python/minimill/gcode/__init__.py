"""G-code front end: LinuxCNC's RS274/NGC dialect in, a `Program` of moves out.

Use `parse_gcode` (text) or `parse_gcode_file` (path). Every problem with the
input is a `GCodeError` with the line and column of the offending word.
"""

from __future__ import annotations

import gc
import math
import os
from collections.abc import Mapping, Sequence

from minimill.gcode.errors import GCodeError
from minimill.gcode.interpreter import DEFAULT_MAX_ITERATIONS, Interpreter
from minimill.gcode.stock_header import declared_stock
from minimill.gcode.tool_header import (
    declared_tools,
    operation_tools,
    tapered_tools,
    unread_tool_comments,
)
from minimill.gcode.tools import read_tool_table, read_tool_table_file
from minimill.program import Program, Tool, Vec3

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "GCodeError",
    "parse_gcode",
    "parse_gcode_file",
    "read_tool_table",
    "read_tool_table_file",
]


def parse_gcode(
    text: str | bytes,
    *,
    work_offset_mm: Vec3 = (0.0, 0.0, 0.0),
    initial_position_mm: Vec3 = (0.0, 0.0, 0.0),
    tool_table: Mapping[int, float | Tool] | None = None,
    source: str = "<string>",
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    block_delete: bool = False,
    default_units: str = "mm",
    subroutine_path: Sequence[str | os.PathLike[str]] = (),
    g28_position_mm: Vec3 = (0.0, 0.0, 0.0),
    g30_position_mm: Vec3 = (0.0, 0.0, 0.0),
    spindle_rpm: float | None = None,
) -> Program:
    """Interpret a G-code program.

    Args:
        text: the program. Bytes are decoded as UTF-8 with ``surrogateescape``
            so that stray bytes are reported (as bad characters) at their column.
        work_offset_mm: the G54 offset at program start (what a controller's
            parameter file holds), mm machine coordinates of the program zero.
        initial_position_mm: machine position of the controlled point at start.
        tool_table: tool number -> `Tool` (or its length in mm), as LinuxCNC's
            tool table: T words must name a tool in it, G43 uses its length,
            G10 L1/L10/L11 write it. None: no table, T words are accepted and
            named in a warning, every length is 0.
        source: name used in error messages and in `Program.source`.
        max_iterations: bound on loop iterations plus subroutine calls; a
            program that goes beyond it is refused as a runaway loop.
        block_delete: skip lines starting with ``/`` (the controller's block
            delete switch; off by default, as in ``rs274``).
        default_units: ``"mm"`` or ``"inch"``: the units of a program that
            moves before any G20/G21 (a warning says so).
        subroutine_path: folders searched, in order, for ``name.ngc`` when the
            program calls ``o<name>`` without defining it (LinuxCNC's
            SUBROUTINE_PATH); the program's own folder is searched last.
        g28_position_mm, g30_position_mm: the positions G28 and G30 go to, mm
            machine coordinates (LinuxCNC's parameters 5161-5163 and 5181-5183,
            kept in its var file; G28.1/G30.1 overwrite them).
        spindle_rpm: a spindle switched on by hand: it turns clockwise at this speed
            (rpm, finite, above 0) from the program's start, as if the program began
            with ``S<rpm> M3``; the program's own S, M3, M4, M5 and M6 words act on it
            as usual afterwards. None (the default): the spindle starts stopped, as
            LinuxCNC's does. `Program.notes` says it was used.

    Returns:
        The moves in mm, machine coordinates, whatever the program's units, with
        the program's warnings, events (M0, M8, M62 ...) and tool table.

    Raises:
        GCodeError: bad or unsupported input, with ``.line`` and ``.col``.
    """
    if isinstance(text, (bytes, bytearray)):
        text = bytes(text).decode("utf-8", errors="surrogateescape")
    for name, vector in (
        ("work_offset_mm", work_offset_mm),
        ("initial_position_mm", initial_position_mm),
        ("g28_position_mm", g28_position_mm),
        ("g30_position_mm", g30_position_mm),
    ):
        if len(vector) != 3 or not all(
            isinstance(v, (int, float)) and math.isfinite(v) for v in vector
        ):
            raise ValueError(f"{name} must be three finite numbers, got {vector!r}")
    interpreter = Interpreter(
        text,
        work_offset_mm=work_offset_mm,
        initial_position_mm=initial_position_mm,
        tool_table=tool_table,
        source=source,
        max_iterations=max_iterations,
        block_delete=block_delete,
        default_units=default_units,
        subroutine_path=subroutine_path,
        g28_position_mm=g28_position_mm,
        g30_position_mm=g30_position_mm,
        spindle_rpm=spindle_rpm,
        declared_tools=declared_tools(text, default_units) if tool_table is None else None,
        operation_tools=operation_tools(text, default_units) if tool_table is None else (),
        tapered_tools=tapered_tools(text, default_units) if tool_table is None else (),
    )
    # A long program allocates millions of moves and tuples but no reference
    # cycles; the cyclic collector would re-scan them over and over (half the
    # run time for a million-line program), so it is paused while we read.
    collector_was_enabled = gc.isenabled()
    gc.disable()
    try:
        program = interpreter.run()
    finally:
        if collector_was_enabled:
            gc.enable()
    # The stock the CAM declares in its header (a comment, so nothing the interpreter reads).
    program.declared_stock, unread = declared_stock(text, default_units)
    program.warnings.extend(unread)
    # A tool the header names in a form no reader takes, in a job no table or read declaration
    # gives a tool: every cut is the machine's tool's, which the report would not say.
    if tool_table is None and not program.tools:
        named = unread_tool_comments(text)
        if named:
            shown = "; ".join(f"line {n}: {c}" for n, c in named[:3])
            program.warnings.append(
                f"the program's comments name a tool ({shown}) in a form minimill does not "
                "read: every cut uses the machine's tool (its tool: section), so the forces, "
                "chip loads and faults are that tool's, not the one the program was made for "
                "(give the tool in --tool-table FILE or tools: in the machine file)")
    return program


def parse_gcode_file(path: str | os.PathLike[str], **options: object) -> Program:
    """`parse_gcode` on a file; ``source`` defaults to the path."""
    with open(path, "rb") as handle:
        data = handle.read()
    options.setdefault("source", os.fspath(path))
    return parse_gcode(data, **options)  # type: ignore[arg-type]
