"""The RS274/NGC interpreter: blocks in execution order, moves out.

The interpreter is a few named parts around one `ModalState`:

- the parameter store (`Parameters`, with the state seen through
  `SystemParameters`) that expressions read and ``#n=`` lines write;
- the motion emitter (`MotionEmitter`) that turns motion words into moves,
  with the canned cycles (`cycles.run_cycle`) built on it;
- the control flow: `control_flow.analyse` matches the O-words before the run,
  `OWordRunner` follows them while it runs, and `Interpreter.run` steps
  through the lines (the CAM fast path, `fast_path.run_cam_lines`, takes runs
  of plain lines);
- `Interpreter.execute`, which runs one block's words in LinuxCNC's order
  (``Order of Execution`` in its G-code reference): feed mode, F, S, T, M6,
  spindle, coolant, dwell, plane, units, cutter compensation, tool length,
  coordinate system, path mode, distance modes, retract mode,
  G10/G28/G30/G92, motion, stops.

Positions are millimetres in machine coordinates (see `ModalState`).
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Mapping, Sequence

import numpy as np

from minimill.gcode.blocks import (
    Block,
    OWordHeader,
    read_block,
    read_oword_header,
    read_plain_block,
)
from minimill.gcode.codes import (
    AXIS_USERS,
    CYCLES,
    G_GROUP,
    M_GROUP,
    REFUSED_G,
    TAPPING,
    format_code,
    m_code_refusal,
)
from minimill.gcode.control_flow import ControlFlow, analyse
from minimill.gcode.dwell import long_dwell_warning
from minimill.gcode.errors import GCodeError, LineError
from minimill.gcode.fast_path import MESSAGE, run_cam_lines
from minimill.gcode.file_checks import (
    CUT_SHORT_HINT,
    after_end_warning,
    no_end_warning,
    refuse_comments_only,
    refuse_empty,
    refuse_not_text,
)
from minimill.gcode.lexer import (
    MAX_LINE_CHARS,
    PLAIN_LINE,
    NormalizedLine,
    check_skipped_line,
    cr_only_line_ends,
    long_lines,
    normalize_line,
    source_lines,
    utf16_mark,
)
from minimill.gcode.motion import MM_PER_INCH, MotionEmitter
from minimill.gcode.moves import KIND_CODE, RECORD, MoveTable, TableProgram
from minimill.gcode.owords import MAX_CALL_DEPTH, Frame, OWordRunner
from minimill.gcode.parameters import Parameters
from minimill.gcode.radius_comp import CutterComp
from minimill.gcode.spindle import (
    SpindleStops,
    check_hand_rpm,
    hand_start_note,
    reverse_warning,
    stopped_feed_warning,
)
from minimill.gcode.state import COORDINATE_SYSTEMS, PLANES, ModalState, SystemParameters
from minimill.gcode.tool_header import Operation
from minimill.gcode.tools import ToolTable, declared_tools_note, operation_tools_note
from minimill.program import Event, Program, Tool, Vec3

#: The table's code of a dwell, which moves nothing.
DWELL_CODE = KIND_CODE["dwell"]

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "MAX_CALL_DEPTH",
    "MM_PER_INCH",
    "Frame",
    "Interpreter",
    "interpret",
]

#: Default bound on loop iterations plus subroutine calls of one program.
DEFAULT_MAX_ITERATIONS = 1_000_000
#: Program units by name (mm per unit) for ``default_units``.
UNITS_MM = {"mm": 1.0, "inch": MM_PER_INCH}
#: The modal settings M70/M73 save and M72 restores (LinuxCNC's ``save_settings``):
#: units, plane, distance and feed modes, coordinate system, path and retract
#: modes, F and S, spindle and coolant.
_CONTEXT_FIELDS = (
    "units", "plane", "absolute", "arc_absolute", "inverse_time", "feed", "inverse_feed",
    "speed", "spindle_dir", "mist", "flood", "coolant_state", "cs", "exact_stop", "blend_mm",
    "retract_r_plane",
)
_AXES = "XYZ"
#: O-word keywords whose forward jump skips lines that rs274 reads (a definition's body,
#: a branch or loop not taken, the rest of a loop after a break): `check_skipped_line`.
_SKIPPING = frozenset({"sub", "if", "elseif", "else", "while", "repeat", "break"})
_DEBUG_PARAM = re.compile(r"#<([^>]+)>|#(\d+)")


#: A line of M codes only, or a lone ``%``, as `normalize_line` writes it ("n10m30"): after
#: M2/M30 such a line (a second end code, the closing ``%``) leaves nothing unread.
_M_CODES_ONLY = re.compile(r"(n[\d.]*)?(m[\d.]+)*%?")

class Interpreter:
    """Runs one program text and collects its moves."""

    def __init__(
        self,
        text: str,
        *,
        work_offset_mm: Vec3 = (0.0, 0.0, 0.0),
        initial_position_mm: Vec3 = (0.0, 0.0, 0.0),
        tool_table: Mapping[int, float | Tool] | None = None,
        source: str = "<string>",
        max_iterations: int = DEFAULT_MAX_ITERATIONS,
        block_delete: bool = False,
        fast_path: bool = True,
        default_units: str = "mm",
        subroutine_path: Sequence[str | os.PathLike[str]] = (),
        g28_position_mm: Vec3 = (0.0, 0.0, 0.0),
        g30_position_mm: Vec3 = (0.0, 0.0, 0.0),
        spindle_rpm: float | None = None,
        declared_tools: Mapping[int, tuple[Tool, int]] | None = None,
        operation_tools: Sequence[Operation] = (),
        tapered_tools: Sequence[tuple[int, str]] = (),
    ) -> None:
        self.source = source
        _refuse_unreadable(text, source)
        refuse_empty(text, source)
        self.lines = source_lines(text)
        #: the program's last line has no line end: where a copy cut short stops
        self._cut_short_line = -1 if text.endswith("\n") else len(self.lines) - 1
        #: lines LinuxCNC refuses as too long (see `MAX_LINE_CHARS`), refused when reached
        self.long_lines = long_lines(self.lines, "\r\n" in text)
        self.tools = ToolTable(_tool_entries(tool_table), dict(declared_tools or {}))
        #: without a table, the tools a program declares per operation and never loads
        #: (Voxelizer 2's ``; Tool diameter:``, `tool_header.operation_tools`)
        self.operation_tools = list(operation_tools) if not self.tools.given else []
        #: (tool, declaring line) of the one header tool of a program with no T word nor M6,
        #: taken as the spindle's (`_tools_by_operation`)
        self._header_spindle_tool: tuple[int, int] | None = None
        #: (line, description) of the tapered tools the comments declare (`tool_header`)
        self.tapered = list(tapered_tools)
        self.max_iterations = int(max_iterations)
        if default_units not in UNITS_MM:
            raise ValueError(f"default_units must be 'mm' or 'inch', got {default_units!r}")
        self.default_units = default_units
        #: folders searched for ``name.ngc`` by ``o<name> call`` (then the program's own)
        self.subroutine_path = [os.fspath(p) for p in subroutine_path]
        if source != "<string>":
            self.subroutine_path.append(os.path.dirname(os.path.abspath(source)))
        self.block_delete = block_delete
        self.fast_path = fast_path
        self.state = ModalState.at(initial_position_mm, work_offset_mm)
        self.state.units = UNITS_MM[default_units]
        # LinuxCNC's parameters 5161-5163 / 5181-5183 (its var file): machine coordinates
        self.state.g28[:] = [float(v) for v in g28_position_mm]
        self.state.g30[:] = [float(v) for v in g30_position_mm]
        #: a spindle switched on by hand: the start-up state is that of ``S<rpm> M3`` (set in
        #: the state, not written into the text, so that the line numbers stay the program's)
        self.hand_rpm = None if spindle_rpm is None else check_hand_rpm(spindle_rpm)
        if self.hand_rpm is not None:
            self.state.speed = self.hand_rpm
            self.state.spindle_dir = 1
        #: line of the first block with a spindle word (S, M3, M4, M5, M6), for the note
        self._spindle_line: int | None = None
        self.table = MoveTable(initial_position_mm)
        self.program = TableProgram(source=source, table=self.table)
        self.emitter = MotionEmitter(self.state, self.table)
        system = SystemParameters(self.state, lambda: self.line_no)
        self.params = Parameters(system.read, system.write, system.read_named)
        #: cutter radius compensation (G41/G42); `MotionEmitter.comp` is it while it is on
        self.comp = CutterComp(self.table)
        self.params.position_locked = lambda: self.emitter.comp is not None
        #: line of the G41/G42 in force (None: compensation off)
        self._comp_line: int | None = None
        #: G40 turned compensation off and no move has run since (it must be straight)
        self._comp_exit = False
        #: the line being executed (1-based)
        self.line_no = 0
        self.ended = False
        self.normalized: dict[int, NormalizedLine] = {}
        self.headers: dict[int, OWordHeader] = {}
        self.flow = ControlFlow()
        self.owords = OWordRunner(
            self.headers, self.normalized, self.flow, self.params, self.max_iterations,
            self._set_line,
        )
        self._first_line = 0
        self._last_line = len(self.lines)
        #: the program opened with '%' and its closing '%' line is still to come
        self._needs_closing_percent = False
        #: line of the first G20/G21 (None: none yet)
        self._units_line: int | None = None
        #: lines that are a program number alone ("O1001 (PART)"): skipped, as rs274 does
        self.program_numbers: set[int] = set()
        #: M70/M73 contexts by call depth: (saved settings, restore at return)
        self._contexts: dict[int, tuple[dict[str, object], bool]] = {}
        #: lines of subroutine files appended after the program: (first index, path)
        self._files: list[tuple[int, str]] = []
        #: the blocks that stopped the spindle (M5, M6, S0, ...), for the stopped-feed warning
        self.spindle_stops = SpindleStops()
        #: lines of the M4 words (the spindle turned counter-clockwise)
        self.m4_lines: list[int] = []
        #: lines of the tapping cycles (G84/G74) that ran, for their warning
        self.tap_lines: list[int] = []
        #: rotary letter -> first line of a zero rotary word (``A0.``), read and ignored
        self.rotary_lines: dict[str, int] = {}
        #: indices of lines `_prepare` could not normalise (refused when the run reaches them)
        self._unreadable: list[int] = []
        self.owords.on_return = self._on_return
        self.owords.find_sub = self._load_sub_file

    def _set_line(self, line: int) -> None:
        self.line_no = line

    # --------------------------------------------------------------- running
    def run(self) -> Program:
        """Run the program from its first line to its end (``%``, M2/M30 or the text's end)."""
        self._prepare()
        self._sync_state()
        lines = self.lines
        index = self._first_line
        end = self._last_line
        plain_fullmatch = PLAIN_LINE.fullmatch
        headers = self.headers
        fast = self.fast_path
        external = len(lines)  # subroutine files' lines are appended from here
        while (index < end or external <= index < len(lines)) and not self.ended:
            if fast and index < end and self.emitter.comp is None and not self._comp_exit:
                index = run_cam_lines(lines, index, end, self.emitter)
                if index >= end:
                    break
            raw = lines[index]
            self.line_no = index + 1 if index < external else self._call_line()
            try:
                if index in self.long_lines:
                    raise LineError(
                        f"line of {len(raw) + self.long_lines[index]} characters: LinuxCNC reads "
                        f"at most {MAX_LINE_CHARS} (rs274: Command too long)", MAX_LINE_CHARS + 1)
                if index in headers:
                    index = self._run_oword(index)
                    self._sync_state()
                    continue
                if index in self.program_numbers:  # "O1001": rs274 skips the line
                    index += 1
                    continue
                if plain_fullmatch(raw):
                    block = read_plain_block(raw, self.line_no)
                else:
                    norm = self._normalized(index)
                    if norm.block_delete and self.block_delete:
                        index += 1
                        continue
                    block = read_block(norm, raw, self.line_no, self.params)
                    for ref, value, col in block.assignments:
                        self.params.set(ref, value, col)
                    if block.comments:
                        self._comments(block)
                self.execute(block)
            except LineError as error:
                if index == self._cut_short_line:
                    error.message += CUT_SHORT_HINT
                raise self._located(error, index) from None
            self._sync_state()
            index += 1
        if self.ended and index < end:
            # An M2/M30 inside a subroutine ends the program at the main file's call that
            # ran it (the outermost frame), not where the subroutine's body lies.
            frames = self.owords.frames
            stop = frames[0].call_index if frames else index - 1
            if stop < end:
                self._warn_lines_after_end(stop, end, in_call=bool(frames))
        if self._needs_closing_percent and not self.ended:
            raise GCodeError(
                f"the program opens with '%' (line {self._first_line}) but has no closing '%' "
                "line and no M2/M30", external, 1, self.source,
            )
        if not len(self.table):  # words with no motion run; comments alone do not
            refuse_comments_only(lines[self._first_line:end], [
                self._has_words(i) for i in range(self._first_line, end)], self.source)
        self._finish()
        if not self.ended and self._first_line == 0:
            # ran to the text's end: no M2/M30 ran (here or in a subroutine file), no '%'
            warning = no_end_warning(lines[:external], self._cut_short_line < 0)
            if warning is not None:
                self.program.warnings.append(warning)
        return self.program

    def _warn_lines_after_end(self, stop: int, end: int, in_call: bool = False) -> None:
        """Warn of lines with words after the M2/M30 of line index ``stop`` (in the main
        file; ``in_call``: the call whose subroutine ran it), leaving out subroutines defined
        there, which calls before it may have run, and lines of M codes or a ``%`` only (a
        second end code, a closing ``%``)."""
        flow = self.flow
        skip = {i for start in flow.subs.values() if start > stop
                for i in range(start, flow.sub_end.get(start, start) + 1)}
        rest = [i for i in range(stop + 1, end) if i not in skip and self._has_words(i)
                and not _M_CODES_ONLY.fullmatch(self._text(i) or "?")]
        if rest:
            self.program.warnings.append(after_end_warning(self.lines, stop, rest, in_call))

    def _has_words(self, index: int) -> bool:
        """Line ``index`` holds a word (not only blanks, comments or a lone ``/``); a line
        that cannot be read (after the M2/M30: rs274 never reads it) counts as words."""
        raw = self.lines[index]
        if not raw.strip():
            return False
        return bool(PLAIN_LINE.fullmatch(raw) or self._text(index) != "")

    def _text(self, index: int) -> str | None:
        """The normalised text of line ``index``, None when it cannot be read."""
        try:
            return self._normalized(index).text
        except LineError:
            return None

    def _located(self, error: LineError, index: int) -> GCodeError:
        """The `GCodeError` of line ``index`` (in the program or in a subroutine file)."""
        for start, path in reversed(self._files):
            if index >= start:
                return GCodeError(error.message, index - start + 1, error.col, path)
        return GCodeError(error.message, index + 1, error.col, self.source)

    def _call_line(self) -> int:
        """The program line whose call runs a subroutine file's lines."""
        frames = self.owords.frames
        return frames[0].call_index + 1 if frames else 1

    def _tools_by_operation(self) -> list[Operation]:
        """The tools of a program with no T word, no M6 and no table, which its comments
        declare: Voxelizer 2's (`tool_header.operation_tools`), every move after an
        operation's ``; Tool diameter:`` line cut by that operation's tool, the moves before
        the first by the machine's, and so are an operation's whose shape is no flat end mill
        (a warning names its shape line); else the one tool a header lists (Fusion's), every
        move cut by it. Nothing in such a program loads a tool: the operator puts in the one
        the comments name. Two Voxelizer tools are a warning: no pause lets the operator
        change the tool between them. Returns the Voxelizer operations whose tool it applied
        (none: no declared tool cuts, and the tapered-tool warning may be given)."""
        tools = self.tools
        if tools.given or tools.ignored or tools.changed or not len(self.table):
            return []
        if not self.operation_tools:
            if len(tools.declared) == 1 and not self.tapered:  # one tool listed, no other
                # A post that writes no T word nor M6 and lists one tool in its header
                # (Fusion 360's Haas Desktop Mill post: "Multiple tools disallowed. Please
                # ensure the tool in the spindle is T1"): that tool is the one in the spindle.
                [(number, (_, line))] = tools.declared.items()
                self.table.retool([(0, number)])
                tools.loaded.add(number)
                self._header_spindle_tool = (number, line)
            return []
        lines = self.table.columns()[:, 5]
        ops = self.operation_tools
        # an operation whose shape is not a flat end mill is cut by the machine's tool (0)
        self.table.retool([(int(np.searchsorted(lines, op.line, side="right")), op.tool.number)
                           for op in ops])
        for op in ops:
            if op.declared:
                tools.declared.setdefault(op.tool.number, (op.tool, op.line))
                tools.loaded.add(op.tool.number)
        firsts: dict[tuple[int, float | None, str], Operation] = {}
        for op in ops:
            t = op.tool
            firsts.setdefault((t.number, t.diameter_mm, op.shape if not op.declared else ""), op)
        if len(firsts) > 1:
            shown = ", ".join(f"Ø{op.tool.diameter_mm:.4g} mm"
                              f"{'' if op.declared else ' ' + op.shape} from line {op.line}"
                              for op in firsts.values())
            later = [str(op.line) for op in list(firsts.values())[1:]]
            where = f"line {later[0]}" if len(later) == 1 else f"lines {', '.join(later)}"
            mixed = ("" if all(op.declared for op in ops)
                     else ", or with the machine's where the shape is not a flat end mill")
            self.program.warnings.append(
                f"the program's Voxelizer operations call for {len(firsts)} tools ({shown}) "
                "but nothing stops for a tool change: the machine cuts on with the tool it "
                f"holds; the simulation cuts each operation with its own{mixed} (put an M0 "
                f"before {where} to change the tool by hand)")
        other = [op for op in ops if not op.declared]
        if other:
            shown = "; ".join(f"'; Tool shape: {op.shape}' on line {op.shape_line}, "
                              f"Ø{op.tool.diameter_mm:.4g} mm" for op in other[:3])
            more = f" and {len(other) - 3} more" if len(other) > 3 else ""
            self.program.warnings.append(
                f"the program's Voxelizer operations declare a tool shape the cutting model "
                f"has not ({shown}{more}): it has a straight end mill only, so those "
                "operations cut with the machine's tool, and their forces and faults are that "
                "tool's, not the program's (set the machine file's tool: to a flat end mill "
                "you would cut them with, or read their moves alone)")
        return [op for op in ops if op.declared]

    def _first_move_line(self) -> int | None:
        """The line of the program's first move of the tool, or None: a dwell (``G4 P10``,
        a sender's pause before anything moves) takes no length, so the units of the lines
        after it still come before the first move (session 32: the G20 on line 2 after a
        ``G4 P10`` was said to come too late, "read in millimetres", of an inch program)."""
        records = self.table.records
        for at in range(0, len(records), RECORD):
            if records[at] != DWELL_CODE:
                return int(records[at + 5])
        return None

    def _finish(self) -> None:
        """The program's warnings and tool table, once it has run."""
        program = self.program
        if self._comp_line is not None:
            self.comp.flush()
            program.warnings.append(
                f"the program ends with cutter radius compensation on (G41/G42 of line "
                f"{self._comp_line}, no G40 after it): its last move ran to the offset point "
                "beside its end")
        first_move_line = self._first_move_line()
        if first_move_line is not None:
            if self._units_line is None or self._units_line > first_move_line:
                name = "millimetres" if self.default_units == "mm" else "inches"
                other = "inch" if self.default_units == "mm" else "mm"
                program.warnings.append(
                    f"no G20 or G21 before the first move (line {first_move_line}): read in "
                    f"{name} (gcode.default_units; --units {other} if the program is in "
                    f"{'inches' if other == 'inch' else 'millimetres'})"
                )
        for check in (stopped_feed_warning(self.table, self.spindle_stops),
                      reverse_warning(self.table, self.m4_lines, self.tap_lines),
                      long_dwell_warning(self.table)):
            if check is not None:
                program.warnings.append(check)
        if self.rotary_lines:
            words = ", ".join(f"{letter}0 (line {line})"
                              for letter, line in sorted(self.rotary_lines.items()))
            program.warnings.append(
                f"{words} read and ignored: this machine has no rotary axis, and a zero "
                "rotary word moves nothing (a post for a four-axis control writes it); "
                "any other value is refused")
        if self.tap_lines:
            from minimill.gcode.cycles import tapping_warning

            program.warnings.append(tapping_warning(self.tap_lines))
            program.tap_lines = list(self.tap_lines)
        operations = self._tools_by_operation()
        if (self.tapered and not operations and self._header_spindle_tool is None
                and not self.tools.given and not self.tools.ignored and not self.tools.changed):
            shown = "; ".join(f"{what}, line {line}" for line, what in self.tapered[:3])
            program.warnings.append(
                f"the program's comments declare a tapered tool, a V-bit or an engraver "
                f"({shown}), and it has no T word: every cut uses the machine's tool, a "
                "straight end mill, as the cutting model has no tapered cutter, so the forces "
                "and faults are that end mill's, not the V-bit's (set the machine file's tool: "
                "to the end mill to judge, or read the moves alone)")
        elif self.tapered and not operations and self.tools.ignored and not self.tools.given:
            # T words without a table (Carbide Create's M6T390 after its V-bit's TOOL/MILL): the
            # no-table warning names the T word; this one says what the comments made it
            shown = "; ".join(f"{what}, line {line}" for line, what in self.tapered[:3])
            program.warnings.append(
                f"the program's comments declare a tapered tool, a V-bit or an engraver "
                f"({shown}): the cuts of the T word that loads it use the machine's tool, a "
                "straight end mill, as the cutting model has no tapered cutter, so their forces "
                "and faults are that end mill's, not the V-bit's")
        program.warnings.extend(self.tools.warnings())
        if self.hand_rpm is not None:
            program.notes.append(hand_start_note(self.table, self.hand_rpm, self._spindle_line))
        program.tools = dict(self.tools.tools)
        used = self.tools.declared_used()
        if used:
            # The job cuts with them (`minimill.cutters`); the moves never saw them.
            program.tools.update({t: entry for t, (entry, _) in used.items()})
            program.notes.append(operation_tools_note(operations) if operations
                                 else declared_tools_note(used, self._header_spindle_tool))
        # An entry no table listed is the program's: its comments' or its own G10 L1's.
        program.tool_sources = {t: "table" if t in self.tools.from_table else "declared"
                                for t in program.tools}

    def _sync_state(self) -> None:
        """Make the table's current run the modal state (after a general-path line)."""
        self.table.set_state(self.state.move_state())

    def _run_oword(self, index: int) -> int:
        norm = self.normalized[index]
        if norm.block_delete and self.block_delete:
            return index + 1
        if norm.comments:
            self._comments(Block(index + 1, self.lines[index], comments=norm.comments))
        after = self.owords.run(index)
        if after > index + 1 and self.headers[index].keyword in _SKIPPING:
            for skipped in range(index + 1, after):
                try:
                    check_skipped_line(self.lines[skipped])
                except LineError as error:
                    raise self._located(error, skipped) from None
        return after

    def _normalized(self, index: int) -> NormalizedLine:
        norm = self.normalized.get(index)
        if norm is None:
            norm = normalize_line(self.lines[index])
            self.normalized[index] = norm
        return norm

    def _prepare(self) -> None:
        """Find the program's extent (``%`` delimiters) and its O-word structure."""
        self._find_extent()
        for i in range(self._first_line, self._last_line):
            try:
                header = self._oword_header(i)
            except LineError as error:
                raise GCodeError(error.message, i + 1, error.col, self.source) from None
            if header is not None:
                if header.keyword:
                    self.headers[i] = header
                else:
                    self.program_numbers.add(i)
        try:
            flow = analyse(self.headers, self.source)
        except GCodeError as error:
            # an O-word line that could not be read (left out above) unbalances the rest:
            # its own error is the cause, and the one rs274 stops at
            earlier = [i for i in self._unreadable if i + 1 <= error.line]
            if earlier:
                try:
                    normalize_line(self.lines[earlier[0]])
                except LineError as cause:
                    raise GCodeError(cause.message, earlier[0] + 1, cause.col,
                                     self.source) from None
            raise
        self.flow = self.owords.flow = flow

    def _find_extent(self) -> None:
        """The lines between an opening ``%`` line and the closing one, as rs274 reads them.

        A program whose first non-blank line is ``%`` runs up to the next line that
        is only ``%`` (blanks around it allowed); what follows is not read. A ``%``
        line with text after the ``%`` is refused (as any other ``%`` in a line),
        and a program opened with ``%`` must close it or end with M2/M30.
        """
        lines = self.lines
        first, last = 0, len(lines)
        for i, raw in enumerate(lines):
            stripped = raw.strip()
            if not stripped:
                continue
            if stripped.startswith("%"):
                if stripped != "%":
                    raise GCodeError(
                        "text after '%' on the opening line: a '%' line holds only '%'",
                        i + 1, raw.index("%") + 2, self.source,
                    )
                first = i + 1
                for j in range(first, len(lines)):
                    if lines[j].strip() == "%":
                        last = j
                        break
                else:
                    self._needs_closing_percent = True
            break
        self._first_line, self._last_line = first, last

    def _oword_header(self, i: int) -> OWordHeader | None:
        """The O-word of line ``i``, or None (O-words are the first word, after an N)."""
        raw = self.lines[i]
        if "o" not in raw and "O" not in raw:
            return None
        stripped = raw.lstrip(" \t/")
        if not stripped or stripped[0] not in "oONn":
            return None
        try:
            norm = self._normalized(i)
        except LineError:
            # rs274 reads line by line: the run refuses this line when it gets there (it
            # normalises it again), after the lines above it have run or been refused
            # ("// Note: ... (G70 inch)" below a "//" line: session 29)
            self._unreadable.append(i)
            return None
        text = norm.text
        if text.startswith("n"):
            k = 1
            while k < len(text) and (text[k].isdigit() or text[k] == "."):
                k += 1
            norm = NormalizedLine(text[k:], norm.cols[k:], norm.comments, norm.block_delete)
            self.normalized[i] = norm
        return read_oword_header(norm)

    def _comments(self, block: Block) -> None:
        for text, _col in block.comments:
            match = MESSAGE.match(text)
            if not match:
                continue
            kind, body = match.group(1).lower(), match.group(2).strip()
            if kind != "msg":
                body = _DEBUG_PARAM.sub(self._debug_value, body)
            self.program.messages.append((self.line_no, body))

    def _debug_value(self, match: re.Match[str]) -> str:
        try:
            if match.group(1) is not None:
                value = self.params.get_named(match.group(1).lower().replace(" ", ""), 1)
            else:
                value = self.params.get_numbered(int(match.group(2)), 1)
        except LineError:
            return "######"
        return f"{value:.6f}"

    # ----------------------------------------------------------------- blocks
    def execute(self, block: Block) -> None:
        """Run one block in LinuxCNC's order of execution."""
        groups, motion_code, non_modal, g53 = _g_codes(block)
        for letter in block.rotary:
            self.rotary_lines.setdefault(letter, block.line)
        if block.m:
            _check_m(block)
        motion = self._block_motion(block, motion_code, non_modal)
        words = block.words
        if len(words) > 1 or (words and "F" not in words):
            _check_word_usage(block, motion, non_modal, groups)
        m_codes = [code for code, _ in block.m]
        if m_codes:
            _check_m_words(block, m_codes)
        if self.emitter.comp is not None:
            _refuse_under_comp(block, groups, motion, non_modal, g53, m_codes, self.state)
        # 3-8: feed mode, F, S, T, M6, spindle, coolant
        self._feed_speed_tool(block, groups)
        if m_codes:
            self._machine_m_codes(block, m_codes)
            self._m_events(block, m_codes)
        # 14: dwell
        if non_modal == 40:
            self._dwell(block)
        # 15-23: plane, units, comp, tool length, coordinate system, path, distance, retract
        self._set_modes(block, groups)
        # 24: G10, G28, G30, G92
        if non_modal >= 0 and non_modal != 40:
            self._non_modal(block, non_modal, _has_axes(block))
        # 25: motion
        self._run_motion(block, motion, motion_code, g53)
        # 26: stops
        if m_codes and (0 in m_codes or 1 in m_codes):
            kind = "pause" if 0 in m_codes else "optional_pause"
            self._event(kind, "M0" if 0 in m_codes else "M1", block)
            # the held move runs to its offset end (rs274 does so at a stop)
            self.comp.flush()
        if m_codes and (2 in m_codes or 30 in m_codes):
            self.comp.flush()
            self.ended = True

    def _block_motion(self, block: Block, motion_code: int, non_modal: int) -> int:
        """The motion this block runs: explicit, or the modal one when axis words are present."""
        has_axes = _has_axes(block)
        if has_axes and non_modal in AXIS_USERS and motion_code >= 0:
            col = block.code_col(-1, "G", motion_code)
            raise LineError("cannot use two G codes that both use axis values on one line", col)
        motion = motion_code
        if motion < 0 and has_axes and non_modal not in AXIS_USERS:
            motion = self.state.motion
        if motion < 0 and self.state.motion in (20, 30) and non_modal not in AXIS_USERS:
            # rs274: I, J or K alone under a modal G2/G3 make the arc (a full circle)
            words = block.words
            if "I" in words or "J" in words or "K" in words:
                motion = self.state.motion
        if block.rotary and motion in CYCLES and non_modal not in AXIS_USERS:
            # rs274: "Cannot put an a in canned cycle", zero or not
            letter = block.rotary[0]
            article = "an" if letter == "A" else "a"
            raise LineError(f"cannot put {article} {letter} word in a canned cycle",
                            block.col(letter))
        if has_axes and motion == 800 and non_modal not in AXIS_USERS:
            raise LineError(
                "cannot use axis values without a G code that uses them (G80 or no motion mode)",
                _first_axis_col(block),
            )
        return motion

    def _feed_speed_tool(self, block: Block, groups: dict[int, int]) -> None:
        """Feed mode (G93/G94), F, S and T."""
        s = self.state
        words = block.words
        if 5 in groups:
            s.inverse_time = groups[5] == 930
            if not s.inverse_time:
                s.feed = 0.0  # LinuxCNC zeroes the feed rate when leaving G93
        if "F" in words:
            value = words["F"]
            if value < 0.0:
                raise LineError(f"negative F word: F{value:g}", block.col("F"))
            if s.inverse_time:
                s.inverse_feed = value
            else:
                s.feed = value * s.units
        if "S" in words:
            self._spindle_word(block.line)
            value = words["S"]
            if value < 0.0:
                raise LineError(f"negative spindle speed: S{value:g}", block.col("S"))
            if value == 0.0 and s.speed != 0.0 and s.spindle_dir:
                self.spindle_stops.add(len(self.table), block.line, "S0")
            if value != s.speed:
                self.program.speed_words.append((block.line, value, len(self.table)))
            s.speed = value
        if "T" in words:
            value = words["T"]
            if value < 0.0 or value != int(value):
                raise LineError(
                    f"tool number must be a non-negative integer, got T{value:g}",
                    block.col("T"),
                )
            if not self.tools.check_select(int(value), block.line):
                raise LineError(f"tool T{int(value)} is not in the tool table", block.col("T"))
            s.selected_tool = int(value)

    def _machine_m_codes(self, block: Block, m_codes: list[int]) -> None:
        """M6 / M61 tool change, M3/M4/M5 spindle, M7/M8/M9 coolant."""
        s = self.state
        if not {3, 4, 5, 6}.isdisjoint(m_codes):
            self._spindle_word(block.line)
        if 6 in m_codes:
            s.tool = s.selected_tool
            if s.spindle_dir:
                self.spindle_stops.add(len(self.table), block.line, "M6")
            s.spindle_dir = 0  # LinuxCNC stops the spindle for a tool change
            self.tools.load(s.tool)
            self._event("tool_change", "M6", block, f"T{s.tool}")
        if 61 in m_codes:
            if "Q" not in block.words:
                raise LineError("M61 needs a Q word (the tool number)", 1)
            q = block.words["Q"]
            if q < 0.0:
                raise LineError(f"M61 needs a non-negative Q (the tool number), got Q{q:g}",
                                block.col("Q"))
            if not self.tools.check_select(int(q), block.line):
                raise LineError(f"tool Q{int(q)} of M61 is not in the tool table", block.col("Q"))
            s.tool = int(q)
            self.tools.changed = True
            self.tools.loaded.add(s.tool)
            self._event("tool_change", "M61", block, f"T{s.tool} (number only)")
        if 3 in m_codes or 4 in m_codes:
            s.spindle_dir = 1 if 3 in m_codes else -1
            if 4 in m_codes:
                self.m4_lines.append(block.line)
            if s.speed == 0.0:
                self.spindle_stops.add(len(self.table), block.line, "M3")
        elif 5 in m_codes:
            if s.spindle_dir:
                self.spindle_stops.add(len(self.table), block.line, "M5")
            s.spindle_dir = 0
        if 7 in m_codes:
            s.mist = True
        elif 8 in m_codes:
            s.flood = True
        elif 9 in m_codes:
            s.mist = s.flood = False
        s.coolant_state = s.coolant()

    def _spindle_word(self, line: int) -> None:
        if self._spindle_line is None:
            self._spindle_line = line

    def _dwell(self, block: Block) -> None:
        if "P" not in block.words:
            raise LineError("G4 dwell needs a P word (seconds)", block.code_col(-1, "G", 40))
        seconds = block.words["P"]
        if seconds < 0.0:
            raise LineError(f"negative dwell time P{seconds:g}", block.col("P"))
        self.emitter.emit("dwell", self.state.pos, block.line, None, dwell=seconds)

    def _set_modes(self, block: Block, groups: dict[int, int]) -> None:
        """Plane, units, tool length, coordinate system, path, distance and retract modes."""
        s = self.state
        if 2 in groups:
            s.plane = groups[2]
        if 6 in groups:
            s.units = MM_PER_INCH if groups[6] == 200 else 1.0
        if 6 in groups and self._units_line is None:
            self._units_line = block.line
        if 7 in groups:
            self._cutter_comp(block, groups[7])
        if 8 in groups:
            self._tool_length(block, groups[8])
        if 12 in groups:
            s.cs = COORDINATE_SYSTEMS.index(groups[12])
        if 13 in groups:
            self._path_mode(block, groups[13])
        if 3 in groups:
            s.absolute = groups[3] == 900
        if 4 in groups:
            s.arc_absolute = groups[4] == 901
        if 10 in groups:
            s.retract_r_plane = groups[10] == 990

    def _cutter_comp(self, block: Block, code: int) -> None:
        """G40 off; G41/G42 with the radius of tool D (or the loaded tool's); G41.1/G42.1
        with the diameter D."""
        s = self.state
        comp = self.comp
        if code == 400:
            if self.emitter.comp is not None:
                comp.turn_off()
                self.emitter.comp = None
                self._comp_line = None
                self._comp_exit = True
            return
        name = f"G{format_code(code)}"
        col = block.code_col(-1, "G", code)
        if s.plane == 190:
            raise LineError(f"{name}: cutter radius compensation works in the XY plane (G17) and "
                            "the XZ plane (G18) only, not in YZ (G19)", col)
        if self.emitter.comp is not None:
            raise LineError(f"{name} while cutter radius compensation is already on (line "
                            f"{self._comp_line}): turn it off with G40 first", col)
        words = block.words
        side = 1 if code in (410, 411) else -1
        if code in (411, 421):
            if "D" not in words:
                raise LineError(f"{name} needs a D word: the tool diameter", col)
            radius = words["D"] * s.units / 2.0
            source = (f"the D word of {name} (diameter {2 * abs(radius):.4g} mm"
                      + (", negative: the other side" if radius < 0 else "") + ")")
        else:
            radius, source = self._comp_tool_radius(block, name, col)
        comp.turn_on(side, radius, PLANES[s.plane][1:], self.emitter.tool_position())
        self.emitter.comp = comp
        if self._comp_line is None and not any(
                w.startswith("cutter radius compensation:") for w in self.program.warnings):
            self.program.warnings.append(
                f"cutter radius compensation: {name} at line {block.line} offsets the tool "
                f"centre {abs(radius):.4g} mm to the {'left' if comp.side > 0 else 'right'} of "
                f"the programmed path, the radius from {source}; a program posted with "
                "'wear' compensation (a path that is already the tool centre's) expects a zero "
                "radius there and would be cut a full radius off")
        self._comp_line = block.line

    def _comp_tool_radius(self, block: Block, name: str, col: int) -> tuple[float, str]:
        """The radius G41/G42 take from the tool table: tool D's, or the loaded tool's."""
        words = block.words
        number = 0
        if "D" in words:
            value = words["D"]
            if value != int(value) or value < 0:
                raise LineError(f"{name} D must be a whole tool number, got D{value:g} (G41.1/"
                                "G42.1 take a diameter)", block.col("D"))
            number = int(value)
        if not self.tools.given:
            raise LineError(
                f"{name} takes the tool radius from the tool table, and there is no tool "
                "table: give "
                "--tool-table FILE (or tools: in the machine file), or write "
                f"{name}.1 D<diameter>", col)
        if number:
            entry = self.tools.tools.get(number)
            if entry is None:
                raise LineError(f"{name} D{number}: tool {number} is not in the tool table",
                                block.col("D"))
            what = f"tool {number}'s diameter in the tool table"
        else:
            entry = self.tools.spindle
            what = f"the loaded tool T{self.state.tool}'s diameter in the tool table"
        diameter = entry.diameter_mm if entry is not None and entry.diameter_mm else 0.0
        return diameter / 2.0, f"{what} ({diameter:.4g} mm)"

    def _tool_length(self, block: Block, code: int) -> None:
        s = self.state
        if code == 490:
            s.tool_z = 0.0
            return
        number: int | None = None
        if "H" in block.words:
            value = block.words["H"]
            if value < 0 or value != int(value):
                raise LineError(
                    f"H word must be a non-negative integer tool number, got H{value:g}",
                    block.col("H"),
                )
            number = int(value)
        # G43 alone: the tool loaded by M6; the table is in mm
        length = self.tools.length(number)
        if length is None:
            raise LineError(f"G43 H{number}: tool {number} is not in the tool table",
                            block.col("H"))
        s.tool_z = length

    def _path_mode(self, block: Block, code: int) -> None:
        s = self.state
        if code in (610, 611):
            s.exact_stop = True
            s.blend_mm = None
            return
        s.exact_stop = False
        if "P" in block.words:
            tolerance = block.words["P"]
            if tolerance < 0.0:
                raise LineError(
                    f"G64 P tolerance must be >= 0, got P{tolerance:g}", block.col("P")
                )
            s.blend_mm = tolerance * s.units
        else:
            s.blend_mm = None

    # -------------------------------------------------------- group 0 codes
    def _non_modal(self, block: Block, code: int, has_axes: bool) -> None:
        s = self.state
        words = block.words
        if code == 100:
            self._g10(block)
        elif code in (280, 300):
            self._go_home(block, s.g28 if code == 280 else s.g30, has_axes)
        elif code in (281, 301):
            stored = s.g28 if code == 281 else s.g30
            stored[:] = s.pos
        elif code == 920:
            if not any(letter in words for letter in _AXES) and not block.rotary:
                raise LineError("G92 needs at least one axis word", block.code_col(-1, "G", 920))
            for axis, letter in enumerate(_AXES):
                if letter in words:
                    base = s.g5x[s.cs][axis] + (s.tool_z if axis == 2 else 0.0)
                    s.g92[axis] = s.pos[axis] - base - words[letter] * s.units
            s.g92_saved = list(s.g92)
        elif code == 520:
            # G52: the local offset, LinuxCNC's G92 register set to the words' values (in the
            # units in force, G90 or G91 alike); axes without a word keep theirs.
            if not any(letter in words for letter in _AXES) and not block.rotary:
                raise LineError("G52 needs at least one axis word", block.code_col(-1, "G", 520))
            for axis, letter in enumerate(_AXES):
                if letter in words:
                    s.g92[axis] = words[letter] * s.units
            s.g92_saved = list(s.g92)
        elif code == 921:
            s.g92 = [0.0, 0.0, 0.0]
            s.g92_saved = [0.0, 0.0, 0.0]
        elif code == 922:
            s.g92 = [0.0, 0.0, 0.0]
        elif code == 923:
            s.g92 = list(s.g92_saved)

    def _go_home(self, block: Block, stored: list[float], has_axes: bool) -> None:
        """G28/G30: rapid to the intermediate point, then to the stored position."""
        emit = self.emitter.emit
        if has_axes:
            intermediate = self.emitter.end_point(block, g53=False)
            emit("rapid", intermediate, block.line, None)
            target = list(self.state.pos)
            for axis, letter in enumerate(_AXES):
                if letter in block.words:
                    target[axis] = stored[axis]
            emit("rapid", target, block.line, None)
        else:
            # LinuxCNC still makes the (zero-length) move to the intermediate point
            emit("rapid", list(self.state.pos), block.line, None)
            emit("rapid", list(stored), block.line, None)

    def _g10(self, block: Block) -> None:
        s = self.state
        words = block.words
        if "L" not in words:
            # ("G0 10" reads as G010 = G10, as rs274 reads it: spaces are not separators)
            raise LineError("G10 needs an L word (L1, L10, L11: tool table; L2, L20: work "
                            "offsets)", block.code_col(-1, "G", 100))
        level = words["L"]
        if level in (1.0, 10.0, 11.0):
            self._g10_tool(block, int(level))
            return
        if level not in (2.0, 20.0):
            raise LineError(
                f"G10 L{level:g} is not supported (L1, L10, L11 tool table; L2, L20 work offsets)",
                block.col("L"),
            )
        if "P" not in words:
            raise LineError(
                "G10 L2/L20 needs a P word (coordinate system 0-9)",
                block.code_col(-1, "G", 100),
            )
        p = words["P"]
        if p != int(p) or not 0 <= p <= 9:
            raise LineError(
                f"G10 P must be a coordinate system number 0-9, got P{p:g}", block.col("P")
            )
        if words.get("R", 0.0) != 0.0:
            raise LineError(
                "G10 R (rotation of the coordinate system) is not supported", block.col("R")
            )
        system = s.cs if p == 0 else int(p) - 1
        for axis, letter in enumerate(_AXES):
            if letter in words:
                if level == 2.0:
                    s.g5x[system][axis] = words[letter] * s.units
                else:
                    # L20: the offset that makes the current point read the given value
                    tool = s.tool_z if axis == 2 else 0.0
                    s.g5x[system][axis] = (
                        s.pos[axis] - tool - s.g92[axis] - words[letter] * s.units
                    )

    def _g10_tool(self, block: Block, level: int) -> None:
        """G10 L1/L10/L11 P<tool>: write the tool's length (Z) and radius (R) to the table.

        L1 takes Z as the length. L10 sets the length that makes the current point
        read Z in the current coordinate system (G5x and G92 included): length =
        position - G5x - G92 - Z; L11 does the same in G59.3 without G92.
        """
        s = self.state
        words = block.words
        if "P" not in words:
            raise LineError(f"G10 L{level} needs a P word (the tool number)",
                            block.code_col(-1, "G", 100))
        p = words["P"]
        if p != int(p) or p < 1:
            raise LineError(f"G10 L{level} P must be a tool number >= 1, got P{p:g}",
                            block.col("P"))
        number = int(p)
        if self.tools.given and number not in self.tools.tools:
            raise LineError(f"G10 L{level}: tool {number} is not in the tool table",
                            block.col("P"))
        for letter in ("X", "Y"):
            if letter in words:
                raise LineError(f"G10 L{level} {letter}: tool {letter} offsets are not "
                                "supported on a mill (only Z, the length)", block.col(letter))
        length = None
        if "Z" in words:
            z = words["Z"] * s.units
            if level == 1:
                length = z
            elif level == 10:
                length = s.pos[2] - s.g5x[s.cs][2] - s.g92[2] - z
            else:
                length = s.pos[2] - s.g5x[8][2] - z
        diameter = None
        if "R" in words:
            diameter = 2.0 * words["R"] * s.units
        self.tools.write(number, s.tool, length, diameter)

    # ------------------------------------------------------------ M events
    def _event(self, kind: str, code: str, block: Block, detail: str = "") -> None:
        self.program.events.append(Event(kind, block.line, code, detail))

    def _m_events(self, block: Block, m_codes: list[int]) -> None:
        """Coolant, outputs, the input wait and M70-M73, as events (in LinuxCNC's order)."""
        coolant = {7: ("coolant_mist", "mist on"), 8: ("coolant_flood", "flood on"),
                   9: ("coolant_off", "mist and flood off")}
        for code in (7, 8, 9):
            if code in m_codes:
                self._event(coolant[code][0], f"M{code}", block, coolant[code][1])
        words = block.words
        for code in (62, 63, 64, 65):
            if code in m_codes:
                state = "on" if code in (62, 64) else "off"
                timing = "synchronized with motion" if code in (62, 63) else "immediately"
                self._event(f"output_{state}", f"M{code}", block,
                            f"P{words['P']:g}, {timing}")
        for code in (67, 68):
            if code in m_codes:
                timing = "synchronized with motion" if code == 67 else "immediately"
                value = f"Q{words['Q']:g}" if "Q" in words else "no Q"
                self._event("analog_output", f"M{code}", block,
                            f"E{words['E']:g} {value}, {timing}")
        if 66 in m_codes:
            which = f"P{words['P']:g}" if "P" in words else f"E{words['E']:g}"
            mode = int(words.get("L", 0.0))
            detail = f"{which} L{mode}: no inputs are wired, " + (
                "reads 0" if mode == 0 else f"times out after Q{words['Q']:g} s")
            self._event("wait_input", "M66", block, detail)
        for code in (70, 71, 72, 73):
            if code in m_codes:
                self._modal_context(block, code)

    def _modal_context(self, block: Block, code: int) -> None:
        """M70 save, M71 invalidate, M72 restore, M73 save and restore at the sub's return."""
        depth = len(self.owords.frames)
        s = self.state
        if code in (70, 73):
            saved = {name: getattr(s, name) for name in _CONTEXT_FIELDS}
            self._contexts[depth] = (saved, code == 73)
            kind = "save_state" if code == 70 else "save_state_autorestore"
        elif code == 71:
            self._contexts.pop(depth, None)
            kind = "invalidate_state"
        else:
            context = self._contexts.get(depth)
            if context is None:
                raise LineError("M72 with no state saved by M70 or M73 at this call level",
                                block.code_col(-1, "M", 72))
            for name, value in context[0].items():
                setattr(s, name, value)
            self.spindle_stops.add(len(self.table), block.line, "M72")
            kind = "restore_state"
        self._event(kind, f"M{code}", block)

    def _on_return(self, depth: int) -> None:
        """A subroutine at call depth ``depth`` returns: M73 restores, its context goes."""
        context = self._contexts.pop(depth, None)
        if context is not None and context[1]:
            for name, value in context[0].items():
                setattr(self.state, name, value)

    # ------------------------------------------------------ subroutine files
    def _load_sub_file(self, label: str, col: int) -> int | None:
        """Find ``name.ngc`` for ``o<name> call`` on the subroutine path and load it.

        The file's lines are appended after the program (their O-words analysed
        on their own); returns the index of its ``sub`` line, None if no file.
        """
        if not (label.startswith("<") and label.endswith(">")):
            return None
        name = label[1:-1] + ".ngc"
        for folder in self.subroutine_path:
            path = os.path.join(folder, name)
            if os.path.isfile(path):
                break
        else:
            return None
        with open(path, "rb") as handle:
            text = handle.read().decode("utf-8", errors="surrogateescape")
        _refuse_unreadable(text, path)
        start = len(self.lines)
        lines = source_lines(text)
        self.lines.extend(lines)
        self.long_lines.update({start + i: cr for i, cr in long_lines(lines, "\r\n" in text).items()})
        self._files.append((start, path))
        headers: dict[int, OWordHeader] = {}
        for i in range(len(lines)):
            try:
                header = self._oword_header(start + i)
            except LineError as error:
                raise GCodeError(error.message, i + 1, error.col, path) from None
            if header is not None:
                if header.keyword:
                    headers[i] = header
                else:
                    self.program_numbers.add(start + i)
        flow = analyse(headers, path)
        if label not in flow.subs:
            raise LineError(f"{path} does not define o{label} sub", col)
        _merge_flow(self.flow, flow, start)
        for i, header in headers.items():
            self.headers[start + i] = header
        return self.flow.subs[label]

    # ----------------------------------------------------------------- motion
    def _run_motion(self, block: Block, motion: int, motion_code: int, g53: bool) -> None:
        s = self.state
        if g53 and motion not in (0, 10):
            raise LineError("G53 needs G0 or G1 motion", block.code_col(-1, "G", 530))
        if g53 and not s.absolute:
            raise LineError(
                "G53 cannot be used in incremental distance mode (G91)",
                block.code_col(-1, "G", 530),
            )
        if motion_code >= 0:
            if motion_code not in CYCLES:
                s.cycle.il_flag = False
            if motion_code == 800:
                s.motion = 800
        if motion < 0 or motion == 800:
            return
        if self._comp_exit:
            self._comp_exit = False
            if motion in (20, 30):
                raise LineError(
                    "the move just after G40 (the exit from cutter radius compensation) must "
                    "be straight, not an arc", block.code_col(-1, "G", motion))
        if motion in CYCLES:
            if s.inverse_time:
                raise LineError(
                    "canned cycles cannot run in inverse time feed mode (G93)",
                    block.code_col(-1, "G", motion),
                )
            # Imported on the first cycle: most programs have none, and a job's start
            # need not build the module's dataclass.
            from minimill.gcode.cycles import run_cycle

            run_cycle(s, self.emitter, block, motion, self.max_iterations)
            if motion in TAPPING and (not self.tap_lines or self.tap_lines[-1] != block.line):
                self.tap_lines.append(block.line)
            s.motion = motion
            return
        s.motion = motion
        if motion in (0, 10):
            self.emitter.straight(block, motion, g53)
        else:
            self.emitter.arc(block, motion, self.emitter.end_point(block, g53))


# --------------------------------------------------------------- block checks
def _g_codes(block: Block) -> tuple[dict[int, int], int, int, bool]:
    """The block's G codes by modal group, its motion code, non-modal code and G53."""
    groups: dict[int, int] = {}
    motion_code = -1
    non_modal = -1
    g53 = False
    for code, col in block.g:
        group = G_GROUP.get(code)
        if group is None:
            message = REFUSED_G.get(code)
            if message is None:
                message = f"unknown G code G{format_code(code)}"
            raise LineError(message, block.code_col(col, "G", code))
        if group == 1 and group in groups and 800 in (code, groups[1]):
            # rs274 lets G80 share a line with another motion code, which wins
            # (Vectric's header ``G00G20G17G90G40G49G80``)
            if code == 800:
                continue
            groups[1] = motion_code = code
            continue
        if group in groups:
            raise LineError(
                f"two G codes from the same modal group on one line: G{format_code(groups[group])} "
                f"and G{format_code(code)}",
                block.code_col(col, "G", code),
            )
        groups[group] = code
        if group == 1:
            motion_code = code
        elif group == 0:
            if code == 530:
                g53 = True
                del groups[0]
                continue
            non_modal = code
    return groups, motion_code, non_modal, g53


#: M codes refused with cutter radius compensation on, as rs274 refuses them
_COMP_M = {62: "set a motion digital output (M62)", 63: "set a motion digital output (M63)",
           64: "set a digital output (M64)", 65: "set a digital output (M65)",
           66: "wait for an input (M66)", 67: "set a motion analog output (M67)",
           68: "set an analog output (M68)", 6: "change tools (M6)"}
#: modal groups whose change rs274 refuses with compensation on
_COMP_GROUPS = {8: "change the tool length offset", 12: "change the coordinate system",
                13: "change the path control mode", 10: "change the canned cycle retract mode"}


def _refuse_under_comp(block: Block, groups: dict[int, int], motion: int, non_modal: int,
                       g53: bool, m_codes: list[int], state: ModalState) -> None:
    """What rs274 refuses while cutter radius compensation is on (G41/G42 in force)."""
    after = "with cutter radius compensation on (G40 first)"
    plane = groups.get(2)
    if plane is not None and plane != state.plane:
        raise LineError(f"cannot change the plane {after}", block.code_col(-1, "G", plane))
    for code in m_codes:
        if code in _COMP_M:
            raise LineError(f"cannot {_COMP_M[code]} {after}", block.code_col(-1, "M", code))
    if groups.get(7) == 400:
        return  # G40 runs before the codes below (LinuxCNC's order of execution)
    for group, what in _COMP_GROUPS.items():
        if group in groups:
            raise LineError(f"cannot {what} {after}", block.code_col(-1, "G", groups[group]))
    if non_modal in (920, 520):
        raise LineError(f"cannot change the axis offsets (G{format_code(non_modal)}) {after}",
                        block.code_col(-1, "G", non_modal))
    if non_modal in (280, 300, 281, 301):
        raise LineError(f"cannot use G{format_code(non_modal)} {after}",
                        block.code_col(-1, "G", non_modal))
    if non_modal == 100 and block.words.get("L") in (2.0, 20.0):
        p = block.words.get("P", -1.0)
        if p == 0.0 or p == state.cs + 1:
            raise LineError(f"cannot change the active coordinate system (G10 L"
                            f"{block.words['L']:g}) {after}", block.code_col(-1, "G", 100))
    if g53:
        raise LineError(f"cannot use G53 {after}", block.code_col(-1, "G", 530))
    if motion in CYCLES:
        raise LineError(f"cannot run a canned cycle {after}", block.code_col(-1, "G", motion))


def _check_m(block: Block) -> None:
    seen: dict[int, int] = {}
    if len(block.m) > 4:
        raise LineError(
            "more than four M words on one line",
            block.code_col(block.m[4][1], "M", block.m[4][0]),
        )
    for code, col in block.m:
        group = M_GROUP.get(code)
        if group is None:
            raise LineError(m_code_refusal(code), block.code_col(col, "M", code))
        if group in seen:
            raise LineError(
                f"two M codes from the same modal group on one line: M{seen[group]} and M{code}",
                block.code_col(col, "M", code),
            )
        seen[group] = code


def _check_m_words(block: Block, m_codes: list[int]) -> None:
    """The words M62-M66 need (LinuxCNC's checks, in its words' order)."""
    words = block.words
    for code in (62, 63, 64, 65):
        if code in m_codes and "P" not in words:
            raise LineError(f"M{code} needs a P word (the output number)",
                            block.code_col(-1, "M", code))
    for code in (67, 68):
        if code in m_codes and words.get("E", -1.0) < 0.0:
            raise LineError(f"M{code} needs an E word >= 0 (the analog output number)",
                            block.col("E") if "E" in words else block.code_col(-1, "M", code))
    if 66 in m_codes:
        if "P" not in words and "E" not in words:
            raise LineError("M66 needs a P (digital) or E (analog) input number",
                            block.code_col(-1, "M", 66))
        mode = words.get("L", 0.0)
        if mode not in (0.0, 1.0, 2.0, 3.0, 4.0):
            raise LineError(f"M66 L must be a wait mode 0-4, got L{mode:g}", block.col("L"))
        if mode != 0.0 and words.get("Q", 0.0) <= 0.0:
            raise LineError("M66 with a wait mode (L1-L4) needs a timeout Q > 0 s",
                            block.col("Q") if "Q" in words else block.col("L"))


def _merge_flow(flow: ControlFlow, other: ControlFlow, offset: int) -> None:
    """Add ``other`` (a subroutine file's jumps, indices from 0) to ``flow`` at ``offset``."""
    flow.subs.update({label: i + offset for label, i in other.subs.items()})
    for name in ("sub_end", "loop_end", "loop_start", "branch_endif", "loop_of"):
        target: dict[int, int] = getattr(flow, name)
        target.update({k + offset: v + offset for k, v in getattr(other, name).items()})
    flow.if_chain.update({k + offset: [v + offset for v in chain]
                          for k, chain in other.if_chain.items()})
    flow.do_tails.update(i + offset for i in other.do_tails)


def _refuse_unreadable(text: str, source: str) -> None:
    """A UTF-16 file, a file that is not text and a file whose lines end in CR alone are
    refused: LinuxCNC reads bytes, so to it the first is bad characters and NUL bytes, the
    last one line. Before the lines are read: a binary's first "line" is too long."""
    mark = utf16_mark(text)
    if mark is not None:
        raise GCodeError(
            f"the file is UTF-16 (byte-order mark {mark}: Windows Notepad's \"Unicode\"): "
            "LinuxCNC reads bytes and refuses it (rs274: Bad character '\\377', or '\\376' "
            "big-endian: the mark's first byte); save it as UTF-8 or ASCII", 1, 1, source)
    refuse_not_text(text, source)
    found = cr_only_line_ends(text)
    if found is not None:
        lines, col = found
        raise GCodeError(
            f"the lines end in CR alone (classic Mac OS line ends): LinuxCNC reads a CR as a "
            f"blank, so these {lines} lines are one line to it (rs274 runs them as one block "
            "or refuses it); convert the line ends to LF, e.g. tr '\\r' '\\n' < IN > OUT",
            1, col, source)


def _tool_entries(table: Mapping[int, float | Tool] | None) -> dict[int, Tool] | None:
    """Tool entries from a table of `Tool` or of lengths (mm)."""
    if table is None:
        return None
    return {
        int(k): (dataclasses.replace(v, number=int(k)) if isinstance(v, Tool)
                 else Tool(int(k), length_mm=float(v)))
        for k, v in table.items()
    }


def _check_word_usage(
    block: Block, motion: int, non_modal: int, groups: dict[int, int]
) -> None:
    """Refuse a word no code of the block uses (LinuxCNC's ``check_other_codes``)."""
    words = block.words
    arc = motion in (20, 30)
    cycle = motion in CYCLES
    for letter in "IJK":
        if letter in words and not arc:
            raise LineError(f"{letter} word with no G2 or G3 to use it", block.col(letter))
    if "R" in words and not (arc or cycle or non_modal == 100):
        raise LineError(
            "R word with no G2, G3, G10 or canned cycle to use it", block.col("R")
        )
    m_codes = {code for code, _ in block.m}
    if "P" in words and not (
        arc or motion in (740, 820, 840, 860, 890) or non_modal in (40, 100)
        or groups.get(13) == 640
        or m_codes & {50, 51, 52, 53, 62, 63, 64, 65, 66}
    ):
        raise LineError(
            "P word with no G4, G10, G64, G74, G82, G84, G86, G89 or arc to use it", block.col("P")
        )
    if "Q" in words and not (
        motion in (730, 830) or groups.get(13) == 640 or m_codes & {61, 66, 67, 68}
    ):
        raise LineError("Q word with no G73, G83, G64, M61, M66, M67 or M68 to use it",
                        block.col("Q"))
    comp = groups.get(7, 0)
    if "D" in words and comp not in (410, 411, 420, 421):
        raise LineError("D word with no G41, G41.1, G42 or G42.1 to use it (the D of cutter "
                        "radius compensation)", block.col("D"))
    if "L" in words and comp in (411, 421):
        raise LineError(f"G{format_code(comp)} L (a lathe tool orientation) is not for a mill",
                        block.col("L"))
    if "L" in words and not (cycle or non_modal == 100 or 66 in m_codes):
        raise LineError("L word with no G10, M66 or canned cycle to use it", block.col("L"))
    if "E" in words and not m_codes & {66, 67, 68}:
        col = block.col("E")
        raw = getattr(block, "raw", "") or ""
        # a number in exponent notation (a script's X-9.09e-13): G-code has none, and its E
        # reads as the next word
        after = raw[col:col + 1]
        exponent = (1 < col <= len(raw) and raw[col - 2].isdigit()
                    and (after in ("-", "+") or after.isdigit()))
        hint = (" (the digits before it and the number after it read as a number in exponent "
                "notation, as a script prints 1e-13: G-code has none, write it as a decimal)"
                if exponent else "")
        raise LineError(f"E word with no M66, M67 or M68 to use it{hint}", col)
    if "H" in words and groups.get(8) != 430:
        raise LineError("H word with no G43 to use it", block.col("H"))
    if "$" in words:
        _check_spindle_select(block, m_codes)
    if non_modal == 100 and "L" not in words:
        raise LineError("G10 needs an L word (L2 or L20)", block.code_col(-1, "G", 100))


def _check_spindle_select(block: Block, m_codes: set[int]) -> None:
    """LinuxCNC's ``$`` word selects the spindle of an M3, M4, M5 or S word. The machine
    has one spindle: ``$0`` names it and ``$-1`` (LinuxCNC's "all spindles") means it too,
    as in ``rs274`` with one spindle; any other number is refused."""
    value = block.words["$"]
    col = block.col("$")
    if not (m_codes & {3, 4, 5} or "S" in block.words):
        raise LineError("$ (spindle selection) word with no M3, M4, M5 or S word to use it",
                        col)
    if value != int(value):
        raise LineError(f"spindle number must be an integer, got ${value:g}", col)
    if value not in (0.0, -1.0):
        raise LineError(f"${value:g} selects spindle {value:g}, but the machine has one "
                        "spindle (spindle 0): write $0 or leave the $ word out", col)


def _has_axes(block: Block) -> bool:
    words = block.words
    return ("X" in words or "Y" in words or "Z" in words or "@" in words or "^" in words
            or bool(block.rotary))


def _first_axis_col(block: Block) -> int:
    for letter in ("X", "Y", "Z", "@", "^"):
        if letter in block.words:
            return block.col(letter)
    if block.rotary:
        return block.col(block.rotary[0])
    return 1


def interpret(text: str, **options: object) -> Program:
    """Run ``text`` with `Interpreter` options; the public entry is `parse_gcode`."""
    interpreter = Interpreter(text, **options)  # type: ignore[arg-type]
    return interpreter.run()
