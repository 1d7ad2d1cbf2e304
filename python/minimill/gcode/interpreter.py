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

import re
from collections.abc import Mapping

from minimill.gcode import cycles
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
    format_code,
    m_code_refusal,
)
from minimill.gcode.control_flow import ControlFlow, analyse
from minimill.gcode.errors import GCodeError, LineError
from minimill.gcode.fast_path import MESSAGE, run_cam_lines
from minimill.gcode.lexer import PLAIN_LINE, NormalizedLine, normalize_line
from minimill.gcode.motion import MM_PER_INCH, MotionEmitter
from minimill.gcode.moves import MoveTable, TableProgram
from minimill.gcode.owords import MAX_CALL_DEPTH, Frame, OWordRunner
from minimill.gcode.parameters import Parameters
from minimill.gcode.state import COORDINATE_SYSTEMS, ModalState, SystemParameters
from minimill.program import Program, Vec3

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
_AXES = "XYZ"
_DEBUG_PARAM = re.compile(r"#<([^>]+)>|#(\d+)")


class Interpreter:
    """Runs one program text and collects its moves."""

    def __init__(
        self,
        text: str,
        *,
        work_offset_mm: Vec3 = (0.0, 0.0, 0.0),
        initial_position_mm: Vec3 = (0.0, 0.0, 0.0),
        tool_table: Mapping[int, float] | None = None,
        source: str = "<string>",
        max_iterations: int = DEFAULT_MAX_ITERATIONS,
        block_delete: bool = False,
        fast_path: bool = True,
    ) -> None:
        self.source = source
        self.lines = text.splitlines()
        self.tool_table = {int(k): float(v) for k, v in (tool_table or {}).items()}
        self.max_iterations = int(max_iterations)
        self.block_delete = block_delete
        self.fast_path = fast_path
        self.state = ModalState.at(initial_position_mm, work_offset_mm)
        self.table = MoveTable(initial_position_mm)
        self.program = TableProgram(source=source, table=self.table)
        self.emitter = MotionEmitter(self.state, self.table)
        system = SystemParameters(self.state, lambda: self.line_no)
        self.params = Parameters(system.read, system.write, system.read_named)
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
        while index < end and not self.ended:
            if fast:
                index = run_cam_lines(lines, index, end, self.emitter)
                if index >= end:
                    break
            raw = lines[index]
            self.line_no = index + 1
            try:
                if index in headers:
                    index = self._run_oword(index)
                    self._sync_state()
                    continue
                if plain_fullmatch(raw):
                    block = read_plain_block(raw, index + 1)
                else:
                    norm = self._normalized(index)
                    if norm.block_delete and self.block_delete:
                        index += 1
                        continue
                    block = read_block(norm, raw, index + 1, self.params)
                    for ref, value, col in block.assignments:
                        self.params.set(ref, value, col)
                    if block.comments:
                        self._comments(block)
                self.execute(block)
            except LineError as error:
                raise GCodeError(error.message, index + 1, error.col, self.source) from None
            self._sync_state()
            index += 1
        return self.program

    def _sync_state(self) -> None:
        """Make the table's current run the modal state (after a general-path line)."""
        self.table.set_state(self.state.move_state())

    def _run_oword(self, index: int) -> int:
        norm = self.normalized[index]
        if norm.block_delete and self.block_delete:
            return index + 1
        if norm.comments:
            self._comments(Block(index + 1, self.lines[index], comments=norm.comments))
        return self.owords.run(index)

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
                self.headers[i] = header
        flow = analyse(self.headers, self.source)
        self.flow = self.owords.flow = flow

    def _find_extent(self) -> None:
        """The lines between a leading ``%`` and the next ``%`` line (all lines without one)."""
        lines = self.lines
        first, last = 0, len(lines)
        for i, raw in enumerate(lines):
            if raw.strip():
                if raw.strip().startswith("%"):
                    first = i + 1
                    for j in range(first, len(lines)):
                        if "%" in lines[j] and lines[j].strip().startswith("%"):
                            last = j
                            break
                    else:
                        raise GCodeError(
                            "the program starts with '%' but has no closing '%'",
                            i + 1,
                            1,
                            self.source,
                        )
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
        norm = self._normalized(i)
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
        if block.m:
            _check_m(block)
        motion = self._block_motion(block, motion_code, non_modal)
        words = block.words
        if len(words) > 1 or (words and "F" not in words):
            _check_word_usage(block, motion, non_modal, groups)
        m_codes = [code for code, _ in block.m]
        # 3-8: feed mode, F, S, T, M6, spindle, coolant
        self._feed_speed_tool(block, groups)
        if m_codes:
            self._machine_m_codes(block, m_codes)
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
        if m_codes and (2 in m_codes or 30 in m_codes):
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
            value = words["S"]
            if value < 0.0:
                raise LineError(f"negative spindle speed: S{value:g}", block.col("S"))
            s.speed = value
        if "T" in words:
            value = words["T"]
            if value < 0.0 or value != int(value):
                raise LineError(
                    f"tool number must be a non-negative integer, got T{value:g}",
                    block.col("T"),
                )
            s.selected_tool = int(value)

    def _machine_m_codes(self, block: Block, m_codes: list[int]) -> None:
        """M6 / M61 tool change, M3/M4/M5 spindle, M7/M8/M9 coolant."""
        s = self.state
        if 6 in m_codes:
            s.tool = s.selected_tool
            s.spindle_dir = 0  # LinuxCNC stops the spindle for a tool change
        if 61 in m_codes:
            if "Q" not in block.words:
                raise LineError("M61 needs a Q word (the tool number)", 1)
            s.tool = int(block.words["Q"])
        if 3 in m_codes:
            s.spindle_dir = 1
        elif 4 in m_codes:
            s.spindle_dir = -1
        elif 5 in m_codes:
            s.spindle_dir = 0
        if 7 in m_codes:
            s.mist = True
        elif 8 in m_codes:
            s.flood = True
        elif 9 in m_codes:
            s.mist = s.flood = False
        s.coolant_state = s.coolant()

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

    def _tool_length(self, block: Block, code: int) -> None:
        s = self.state
        if code == 490:
            s.tool_z = 0.0
            return
        number = s.tool
        if "H" in block.words:
            value = block.words["H"]
            if value < 0 or value != int(value):
                raise LineError(
                    f"H word must be a non-negative integer tool number, got H{value:g}",
                    block.col("H"),
                )
            number = int(value)
        # the table is in mm; a tool not in it has length 0
        s.tool_z = self.tool_table.get(number, 0.0)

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
            if not any(letter in words for letter in _AXES):
                raise LineError("G92 needs at least one axis word", block.code_col(-1, "G", 920))
            for axis, letter in enumerate(_AXES):
                if letter in words:
                    base = s.g5x[s.cs][axis] + (s.tool_z if axis == 2 else 0.0)
                    s.g92[axis] = s.pos[axis] - base - words[letter] * s.units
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
        level = words["L"]
        if level not in (2.0, 20.0):
            raise LineError(
                f"G10 L{level:g} is not supported (only L2 and L20 work offsets)",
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
        if motion in CYCLES:
            if s.inverse_time:
                raise LineError(
                    "canned cycles cannot run in inverse time feed mode (G93)",
                    block.code_col(-1, "G", motion),
                )
            cycles.run_cycle(s, self.emitter, block, motion, self.max_iterations)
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
    if "P" in words and not (
        arc or motion in (820, 890) or non_modal in (40, 100) or groups.get(13) == 640
    ):
        raise LineError(
            "P word with no G4, G10, G64, G82, G89 or arc to use it", block.col("P")
        )
    if "Q" in words and not (
        motion in (730, 830) or groups.get(13) == 640 or any(code == 61 for code, _ in block.m)
    ):
        raise LineError("Q word with no G73, G83, G64 or M61 to use it", block.col("Q"))
    if "L" in words and not (cycle or non_modal == 100):
        raise LineError("L word with no G10 or canned cycle to use it", block.col("L"))
    if "H" in words and groups.get(8) != 430:
        raise LineError("H word with no G43 to use it", block.col("H"))
    if non_modal == 100 and "L" not in words:
        raise LineError("G10 needs an L word (L2 or L20)", block.code_col(-1, "G", 100))


def _has_axes(block: Block) -> bool:
    words = block.words
    return "X" in words or "Y" in words or "Z" in words or "@" in words or "^" in words


def _first_axis_col(block: Block) -> int:
    for letter in ("X", "Y", "Z", "@", "^"):
        if letter in block.words:
            return block.col(letter)
    return 1


def interpret(text: str, **options: object) -> Program:
    """Run ``text`` with `Interpreter` options; the public entry is `parse_gcode`."""
    interpreter = Interpreter(text, **options)  # type: ignore[arg-type]
    return interpreter.run()
