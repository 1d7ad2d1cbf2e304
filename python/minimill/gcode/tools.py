"""The tool table: LinuxCNC's ``.tbl`` format in, `Tool` entries by number out.

A LinuxCNC tool table has one tool a line, words in any order, a ``;``
comment to the end of the line (``docs/src/config/tooltable.adoc`` in
LinuxCNC)::

    T1 P1 Z12.7 D6.35 ;6.35 mm end mill

``T`` tool number, ``P`` pocket, ``X Y Z A B C U V W`` offsets per axis, ``D``
diameter, ``I J`` front and back angle, ``Q`` orientation (lathe). The
values are in the machine's units: millimetres for minimill's machine unless
``units_mm`` says otherwise (LinuxCNC's standalone ``rs274`` works in inches:
``units_mm=25.4``). A three-axis mill uses ``Z`` (the tool length, G43) and
``D``; X and Y offsets are refused (the interpreter applies only Z), lathe
words are accepted and ignored.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re

from minimill.gcode.errors import GCodeError
from minimill.gcode.tool_header import Operation
from minimill.program import Tool

_WORD = re.compile(r"([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")
#: Words of the format a mill has no use for (lathe angles, orientation, rotary offsets).
_IGNORED = frozenset("IJQABCUVW")


def read_tool_table(
    text: str, source: str = "<tool table>", units_mm: float = 1.0
) -> dict[int, Tool]:
    """Tools by number from the text of a ``.tbl`` file; `GCodeError` names line and column."""
    tools: dict[int, Tool] = {}
    for line_no, raw in enumerate(text.splitlines(), start=1):
        body = raw.split(";", 1)[0]
        comment = raw.split(";", 1)[1].strip() if ";" in raw else ""
        if not body.strip():
            continue
        values: dict[str, float] = {}
        pos = 0
        while pos < len(body):
            if body[pos].isspace():
                pos += 1
                continue
            match = _WORD.match(body, pos)
            if match is None:
                raise GCodeError(
                    f"tool table: expected a word like T1 or Z12.5, got {body[pos:].split()[0]!r}",
                    line_no, pos + 1, source,
                )
            letter, value = match.group(1).upper(), float(match.group(2))
            if not math.isfinite(value):
                raise GCodeError(f"tool table: {letter} is not a finite number", line_no,
                                 pos + 1, source)
            if letter in values:
                raise GCodeError(f"tool table: two {letter} words on one line", line_no,
                                 pos + 1, source)
            if letter in ("X", "Y") and value != 0.0:
                raise GCodeError(
                    f"tool table: {letter} tool offsets are not supported on a mill (only Z, the length)",
                    line_no, pos + 1, source,
                )
            if letter not in "TPXYZD" and letter not in _IGNORED:
                raise GCodeError(f"tool table: unknown word {letter}", line_no, pos + 1, source)
            values[letter] = value
            pos = match.end()
        if "T" not in values:
            raise GCodeError("tool table: a tool line needs a T word (the tool number)",
                             line_no, 1, source)
        number = values["T"]
        if number != int(number) or number < 0:
            raise GCodeError(f"tool table: tool number must be a non-negative integer, got "
                             f"T{number:g}", line_no, 1, source)
        if int(number) in tools:
            raise GCodeError(f"tool table: tool {int(number)} is listed twice", line_no, 1, source)
        diameter = values.get("D")
        if diameter is not None and diameter < 0.0:
            raise GCodeError(f"tool table: negative diameter D{diameter:g}", line_no, 1, source)
        pocket = values.get("P")
        tools[int(number)] = Tool(
            number=int(number),
            length_mm=values.get("Z", 0.0) * units_mm,
            diameter_mm=None if diameter is None else diameter * units_mm,
            pocket=None if pocket is None else int(pocket),
            comment=comment,
        )
    return tools


def read_tool_table_file(path: str | os.PathLike[str], units_mm: float = 1.0) -> dict[int, Tool]:
    """`read_tool_table` on a file (errors name the file)."""
    with open(path, encoding="utf-8", errors="surrogateescape") as handle:
        text = handle.read()
    return read_tool_table(text, os.fspath(path), units_mm)


class ToolTable:
    """The interpreter's tool table: entries by number and the tool in the spindle.

    As LinuxCNC with a non-random tool changer: ``T`` selects a tool (refused
    if the table does not list it; T0 is the empty spindle), ``M6`` loads the
    selected tool's entry into the spindle, ``G43`` without ``H`` uses the
    spindle's entry and ``G43 Hn`` tool n's, ``G10 L1/L10/L11`` write an
    entry (and the spindle's, when that tool is loaded). Without a table
    (``given`` False) every T word is accepted and remembered for a warning,
    and every length is 0.
    """

    def __init__(self, tools: dict[int, Tool] | None,
                 declared: dict[int, tuple[Tool, int]] | None = None) -> None:
        self.given = tools is not None
        self.tools: dict[int, Tool] = dict(tools or {})
        #: the numbers the given table lists (a G10 L1 may add others: the program's own)
        self.from_table: frozenset[int] = frozenset(self.tools)
        #: without a table, the tools the program's comments declare (number → entry, line;
        #: `minimill.gcode.tool_header`): for the job's cutters and the warning, never for
        #: the moves (G43 and cutter compensation see no table, as in ``rs274``)
        self.declared: dict[int, tuple[Tool, int]] = {} if self.given else dict(declared or {})
        #: the entry loaded by the last M6 (LinuxCNC's pocket 0)
        self.spindle: Tool | None = None
        #: ``(line, T word)`` of the T words read without a table
        self.ignored: list[tuple[int, int]] = []
        #: ``(line, T word)`` of the table's tools the program selected (T0 aside)
        self.selected: list[tuple[int, int]] = []
        #: whether an M6 or M61 ever put a tool in the spindle
        self.changed = False
        #: the tool numbers an M6 or M61 put in the spindle
        self.loaded: set[int] = set()

    def check_select(self, number: int, line: int) -> bool:
        """Whether ``T<number>`` may be selected (remembering it when there is no table)."""
        if not self.given:
            self.ignored.append((line, number))
            return True
        if number in self.tools:
            self.selected.append((line, number))
        return number == 0 or number in self.tools

    def load(self, number: int) -> None:
        """M6 of tool ``number``: its entry goes into the spindle (T0 leaves it as it was)."""
        self.changed = True
        self.loaded.add(number)
        entry = self.tools.get(number)
        if entry is not None:
            self.spindle = entry

    def length(self, number: int | None) -> float | None:
        """Tool length (mm) for G43: tool ``number`` (H word) or the spindle's; None if unknown."""
        if number is None:
            return self.spindle.length_mm if self.spindle is not None else 0.0
        entry = self.tools.get(number)
        if entry is None:
            return None if self.given and number != 0 else 0.0
        return entry.length_mm

    def write(self, number: int, current_tool: int, length_mm: float | None,
              diameter_mm: float | None) -> None:
        """G10 L1/L10/L11: set tool ``number``'s length and/or diameter."""
        entry = self.tools.get(number, Tool(number))
        if length_mm is not None:
            entry = dataclasses.replace(entry, length_mm=length_mm)
        if diameter_mm is not None:
            entry = dataclasses.replace(entry, diameter_mm=diameter_mm)
        self.tools[number] = entry
        if number == current_tool:
            self.spindle = entry

    def warnings(self) -> list[str]:
        """The warning about T words read without a table.

        Any tool the program names (T0, the empty spindle, aside) is a cutter the
        simulation does not know: the machine's ``tool`` section cuts instead,
        and the warning names the T words (a CAM program's T1 is rarely the
        machine's default Ø6 mm end mill). A tool the program gives a diameter itself
        (``G10 L1 P1 R3``, as LinuxCNC users' subroutine libraries do) and loads with M6 is
        not named: its cuts are simulated with that diameter (`minimill.cutters.own_entry`).
        """
        own = {t for t, e in self.tools.items() if e.diameter_mm} if self.changed else set()
        header = (set(self.declared) & self.loaded) - own
        named = [(line, t) for line, t in self.ignored if t != 0 and t not in own | header]
        if not named:
            return self._never_changed()
        shown = ", ".join(f"T{t} (line {line})" for line, t in named[:6])
        more = f" and {len(named) - 6} more" if len(named) > 6 else ""
        if not self.changed:
            return [self._never_loaded_without_table(shown + more, {t for _, t in named})]
        if own or header:
            said = []

            def cut(tools: set[int]) -> str:
                return f"{', '.join(f'T{t}' for t in sorted(tools))} " + (
                    "cuts" if len(tools) == 1 else "cut")
            if own:
                said.append(f"{cut(own)} with the diameter the program's G10 L1 gives "
                            + ("it" if len(own) == 1 else "them"))
            if header:
                said.append(f"{cut(header)} with the diameter the program's comments declare")
            whose = "its" if len(named) == 1 else "their"
            return [f"no tool table: {shown}{more} ignored: {whose} cuts use the machine's tool, "
                    f"while {' and '.join(said)} (give --tool-table FILE or tools: in the "
                    "machine file)"]
        return [f"no tool table: {shown}{more} ignored; every cut uses the machine's tool "
                "(give --tool-table FILE or tools: in the machine file)"]

    def _never_loaded_without_table(self, shown: str, numbers: set[int]) -> str:
        """The warning about T words read without a table in a program with no M6 (nor
        M61): a table would not change the cutter (LinuxCNC keeps tool 0 in the spindle,
        `_never_changed`), so the advice is the M6, not a table; a tool the program's
        comments declare for such a T word is named, as it is not the one that cuts (Fusion
        360's grbl post lists ``(T1 D=1.4 ...)`` and writes ``T1`` alone)."""
        declared = ", ".join(f"T{t} Ø{e.diameter_mm:.4g} mm (line {line})"
                             for t, (e, line) in sorted(self.declared.items()) if t in numbers)
        one = len([t for t in self.declared if t in numbers]) == 1
        theirs = (f"; the comments' {declared} cut{'s' if one else ''} only once an M6 loads "
                  f"{'it' if one else 'them'}" if declared else "")
        return (f"no tool table: {shown} selected but never loaded: the program has no M6, "
                "so the spindle keeps tool 0, as in LinuxCNC, and every cut uses the machine's "
                f"tool, with a tool table too{theirs} (put M6 after the T word, or make the "
                "machine's tool the one the operator puts in)")

    def declared_used(self) -> dict[int, tuple[Tool, int]]:
        """The declared tools the program loads (a T word it selected, then an M6), which the
        job cuts with (none without an M6: the spindle keeps tool 0)."""
        return {t: d for t, d in self.declared.items()
                if t in self.loaded and not (t in self.tools and self.tools[t].diameter_mm)}

    def _never_changed(self) -> list[str]:
        """The warning about table tools a program selects with T but never loads: with
        no M6 (nor M61) anywhere, LinuxCNC keeps tool 0 in the spindle, so every cut is
        the machine's tool, whatever the T words and the table say (posts for GRBL, which
        ignores T and M6, write T alone: the operator changes the tool by hand)."""
        if self.changed or not self.selected:
            return []
        shown = ", ".join(f"T{t} (line {line})" for line, t in self.selected[:6])
        more = f" and {len(self.selected) - 6} more" if len(self.selected) > 6 else ""
        return [f"{shown}{more} selected but never loaded: the program has no M6, so the "
                "spindle keeps tool 0, as in LinuxCNC, and every cut uses the machine's tool, "
                "not the table's (put M6 after the T word, or make the machine's tool the one "
                "the operator puts in)"]


#: How the tools the program's comments declare cut (both notes below end with it).
_MACHINE_TOOL_REST = ("with the machine tool's teeth, flutes and stick-out (a tool table, "
                      "--tool-table FILE or tools: in the machine file, gives them all)")


def declared_tools_note(used: dict[int, tuple[Tool, int]],
                        in_spindle: tuple[int, int] | None = None) -> str:
    """The report's note on the tools a job cuts with from the program's own comments;
    ``in_spindle`` (tool, line): the one tool the header of a program with no T word nor M6
    declares, taken as the one the operator put in."""
    def one(t: int, entry: Tool, line: int) -> str:
        kind = f" {entry.comment}" if entry.comment else ""
        return f"T{t} Ø{entry.diameter_mm:.4g} mm{kind} (line {line})"

    listed = ", ".join(one(t, e, line) for t, (e, line) in sorted(used.items()))
    rest = _MACHINE_TOOL_REST
    if in_spindle is not None:
        return (f"no tool table: the program has no T word nor M6, and its header declares one "
                f"tool, {listed}: every cut uses it, as the tool the operator puts in, {rest}")
    return f"no tool table: the cuts use the tools the program's comments declare, {listed}, {rest}"


def operation_tools_note(operations: list[Operation]) -> str:
    """The report's note on the tools a Voxelizer program declares per operation (no T words:
    `tool_header.operation_tools` numbers them)."""
    lines: dict[int, list[int]] = {}
    entries: dict[int, Tool] = {}
    for op in operations:
        lines.setdefault(op.tool.number, []).append(op.line)
        entries.setdefault(op.tool.number, op.tool)

    def one(t: int) -> str:
        e = entries[t]
        kind = f" {e.comment}" if e.comment else ""
        at = lines[t]
        where = f"line {at[0]}" if len(at) == 1 else f"lines {', '.join(map(str, at))}"
        return f"T{t} Ø{e.diameter_mm:.4g} mm{kind} ({where})"

    listed = ", ".join(one(t) for t in sorted(entries))
    return ("no tool table: each Voxelizer operation cuts with the tool its '; Tool diameter:' "
            f"line declares, numbered here in order of first use (the program has no T words): "
            f"{listed}, {_MACHINE_TOOL_REST}")
