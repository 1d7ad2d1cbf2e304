"""The job's tools: which cutter the cutting model simulates, and the tool of each cut.

The interpreter gives every move the number of the tool in the spindle
(``Move.tool``, set by ``T``/``M6``) and the program its tool table
(``Program.tools``: ``--tool-table FILE`` or the machine file's ``tools:``).
The core's cutting process holds one cutter for a whole job (its engagement
and its delay line are sized by that cutter's radius and teeth), so:

- the simulated cutter is the table's entry of the tool that makes the first
  cut (a feed or arc move with the spindle turning); the diameter, teeth and
  flute length it gives replace the machine's ``tool`` section (a ``.tbl``
  entry gives only the diameter: teeth and flute length stay the machine's);
  a tool with longer flutes than the machine's sticks out of the collet by its
  flutes plus the machine tool's exposed shank (``tool.stick_out_m`` less
  ``tool.flute_length_m``), the lever of the tool-overload check;
- without a table (or when that tool has no diameter) the machine's ``tool``
  cuts, and the interpreter's warning names the T words it ignored;
- cuts made by another tool of the table are simulated with that cutter too,
  and a warning names them, their lines and the cutter used instead.

The report's ``tools`` lists every tool that cuts, in order of first cut,
with its table entry, lines, number of cuts and whether it was simulated.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from minimill.config import Machine
from minimill.program import KIND_CODES, Program, Tool

_CUTTING_CODES = (KIND_CODES["feed"], KIND_CODES["arc_cw"], KIND_CODES["arc_ccw"])


@dataclass(frozen=True)
class ToolUse:
    """One tool's cuts: its number, table entry (None: not in a table), first and
    last line it cuts on and the number of cutting moves."""

    number: int
    entry: Tool | None
    first_line: int
    last_line: int
    cuts: int


def tool_uses(program: Program) -> list[ToolUse]:
    """The tools that cut (feed or arc moves with the spindle turning), in order of first cut."""
    if program.move_count() == 0:
        return []
    cols = program.columns()
    tool = np.asarray(program.state_column("tool"), dtype=np.int64)
    rpm = np.asarray(program.state_column("spindle_rpm"), dtype=np.float64)
    cutting = np.isin(cols.code, _CUTTING_CODES) & (rpm != 0.0)
    if not cutting.any():
        return []
    line = np.asarray(cols.line)[cutting]
    tool = tool[cutting]
    numbers, first = np.unique(tool, return_index=True)
    out = []
    for number in numbers[np.argsort(first)]:
        lines = line[tool == number]
        out.append(ToolUse(int(number), program.tools.get(int(number)), int(lines.min()),
                           int(lines.max()), len(lines)))
    return out


def simulated(program: Program) -> ToolUse | None:
    """The use whose table entry the cutting model simulates (None: the machine's ``tool``)."""
    uses = tool_uses(program)
    if uses and uses[0].entry is not None and uses[0].entry.diameter_mm:
        return uses[0]
    return None


def tool_section(machine: Machine, program: Program | None) -> dict[str, Any]:
    """The machine's ``tool`` section with the simulated cutter's geometry (SI)."""
    tool = machine.to_dict()["tool"]
    use = simulated(program) if program is not None else None
    e = use.entry if use is not None else None
    if e is None or e.diameter_mm is None:
        return tool
    tool["diameter_m"] = e.diameter_mm * 1e-3
    if e.teeth is not None:
        tool["teeth"] = int(e.teeth)
    if e.flute_length_mm is not None:
        flutes = e.flute_length_mm * 1e-3
        if "stick_out_m" in tool:
            # The machine's tool sticks out of the collet by its flutes and some shank;
            # a table tool with longer flutes sticks out at least as far beyond them.
            shank = max(tool["stick_out_m"] - tool["flute_length_m"], 0.0)
            tool["stick_out_m"] = max(tool["stick_out_m"], flutes + shank)
        tool["flute_length_m"] = flutes
    return tool


def _name(number: int, entry: Tool | None) -> str:
    if entry is None or not entry.diameter_mm:
        return f"T{number}"
    teeth = f", {entry.teeth} teeth" if entry.teeth else ""
    return f"T{number} (Ø{entry.diameter_mm:g} mm{teeth})"


def warnings(program: Program) -> list[str]:
    """A warning naming the cuts of tools the cutting model did not simulate."""
    uses = tool_uses(program)
    use = simulated(program)
    if use is None or not program.tools:
        return []
    others = [u for u in uses if u.number != use.number]
    if not others:
        return []
    named = ", ".join(f"{_name(u.number, u.entry)} lines {u.first_line}-{u.last_line}"
                      for u in others)
    return [f"the cutting model holds one cutter per job: the cuts of {named} are simulated "
            f"with {_name(use.number, use.entry)}"]


def report_rows(program: Program, machine: Machine) -> list[dict[str, Any]]:
    """The report's ``tools``: per cutting tool, its entry, lines, cuts and whether simulated."""
    use = simulated(program)
    machine_tool = machine.to_dict()["tool"]
    rows = []
    for u in tool_uses(program):
        e = u.entry
        own = use is not None and u.number == use.number
        rows.append({
            "number": u.number,
            "in_table": e is not None,
            "diameter_mm": e.diameter_mm if e is not None else None,
            "teeth": e.teeth if e is not None else None,
            "flute_length_mm": e.flute_length_mm if e is not None else None,
            "corner_radius_mm": e.corner_radius_mm if e is not None else None,
            "length_mm": e.length_mm if e is not None else None,
            "first_line": u.first_line,
            "last_line": u.last_line,
            "cuts": u.cuts,
            # what the cutting model cut these lines with
            "simulated_as": (_name(u.number, e) if own else
                             _name(use.number, use.entry) if use is not None else
                             f"the machine's tool (Ø{machine_tool['diameter_m'] * 1e3:g} mm, "
                             f"{machine_tool['teeth']} teeth)"),
        })
    return rows


def tool_at_lines(program: Program) -> dict[int, int]:
    """The tool in the spindle on each source line that moves (last move of the line)."""
    if program.move_count() == 0:
        return {}
    line = np.asarray(program.columns().line)
    tool = np.asarray(program.state_column("tool"), dtype=np.int64)
    return {int(n): int(t) for n, t in zip(line, tool, strict=True)}
