"""The motion emitter: end points, feeds and arcs of a block, written as moves.

`MotionEmitter` turns the motion words of a block into moves in the
`MoveTable`: it resolves the end point (absolute, incremental, G53 or polar),
the feed (mm/min, G93 inverse time converted with the move's length), and the
centre of an arc (I/J/K or R format, with LinuxCNC 2.9's tolerances from
``interp_internal.hh``), and records every move with the modal state it runs
in. It reads and moves `ModalState.pos`; it never changes a mode.

Errors are `LineError` (the caller knows the line): a move the program makes
impossible is refused with the column of the word at fault.
"""

from __future__ import annotations

import math

from minimill.gcode.blocks import Block
from minimill.gcode.errors import LineError
from minimill.gcode.moves import MoveTable
from minimill.gcode.radius_comp import CutterComp
from minimill.gcode.state import PLANES, ModalState
from minimill.program import MoveKind, Vec3

MM_PER_INCH = 25.4
# Arc tolerances of LinuxCNC 2.9 (interp_internal.hh), in program units.
_RADIUS_TOLERANCE_INCH = 0.00005
_SPIRAL_ABS_TOLERANCE_MM = 2 * 0.01 * math.sqrt(2.0)
_SPIRAL_ABS_TOLERANCE_INCH = 2 * 0.001 * math.sqrt(2.0)
_SPIRAL_REL_TOLERANCE = 0.001
_TINY = 1e-12
#: Positions beyond this (mm) are typing errors or overflow, never a real machine.
COORDINATE_LIMIT = 1e9
_AXES = "XYZ"
_OFFSET_LETTERS = "IJK"


class MotionEmitter:
    """Writes the moves of one program into its table, from the shared modal state."""

    __slots__ = ("comp", "state", "table")

    def __init__(self, state: ModalState, table: MoveTable) -> None:
        self.state = state
        self.table = table
        #: the cutter radius compensation while it is on (G41/G42): it gets every move
        self.comp: CutterComp | None = None

    def emit(
        self,
        kind: MoveKind,
        end: list[float],
        line: int,
        feed: float | None,
        center: Vec3 | None = None,
        turns: int = 1,
        dwell: float = 0.0,
        exact_stop: bool | None = None,
    ) -> None:
        """Append one move from the current position to ``end`` (mm) and go there."""
        end_tuple = (end[0], end[1], end[2])
        limit = COORDINATE_LIMIT
        # one chained comparison rejects NaN, infinities and absurd values alike
        if not (
            -limit < end_tuple[0] < limit
            and -limit < end_tuple[1] < limit
            and -limit < end_tuple[2] < limit
        ):
            raise LineError(
                f"coordinate out of range (|value| must stay below {limit:g} mm)", 1
            )
        comp = self.comp
        if comp is not None:
            # the programmed point stays the current position; comp writes the tool's moves
            comp.move(kind, self.state.pos, end_tuple, line, feed, center, turns, dwell,
                      self.state.move_state(exact_stop))
        else:
            self.table.set_state(self.state.move_state(exact_stop))
            self.table.append(kind, end_tuple, line, feed, center, turns, dwell)
        self.state.pos = [end_tuple[0], end_tuple[1], end_tuple[2]]

    def feed_for(self, length_mm: float, block: Block, what: str) -> float:
        """Feed of a feed move, mm/min (G93 converts inverse time with the length)."""
        s = self.state
        if s.inverse_time:
            if "F" not in block.words:
                raise LineError(f"F word missing with inverse time (G93) {what} move", 1)
            if s.inverse_feed <= 0.0:
                raise LineError(
                    f"cannot do a {what} move with zero inverse-time feed",
                    block.col("F"),
                )
            return length_mm * s.inverse_feed if length_mm > 0.0 else s.feed
        if s.feed <= 0.0:
            col = block.col("F") if "F" in block.words else 1
            raise LineError(
                f"cannot do a {what} move with zero feed rate (no F word yet?)", col
            )
        return s.feed

    # ------------------------------------------------------------ end points
    def tool_position(self) -> list[float]:
        """Where the last move written ended (mm): the tool's position, which differs from
        the programmed one (`ModalState.pos`) under cutter compensation and after G40."""
        records = self.table.records
        if records:
            return [records[-5], records[-4], records[-3]]
        return list(self.table.start)

    def end_point(self, block: Block, g53: bool) -> list[float]:
        """Machine end point of a move (mm) from the block's axis and polar words."""
        s = self.state
        words = block.words
        u = s.units
        end = list(s.pos)
        if "@" in words or "^" in words:
            self._polar_end(block, end)
        for axis, letter in enumerate(_AXES):
            value = words.get(letter)
            if value is None:
                continue
            if g53:
                end[axis] = value * u
            elif s.absolute:
                end[axis] = value * u + s.offset(axis)
            else:
                end[axis] = s.pos[axis] + value * u
        return end

    def _polar_end(self, block: Block, end: list[float]) -> None:
        """X and Y of ``end`` from the polar words ``@`` (radius) and ``^`` (angle, degrees)."""
        s = self.state
        words = block.words
        col = block.col("@" if "@" in words else "^")
        if "X" in words or "Y" in words:
            raise LineError("cannot use polar words (@ ^) together with X or Y", col)
        if s.plane != 170:
            raise LineError("polar coordinates (@ ^) work only in the XY plane (G17)", col)
        x, y = s.program_coord(0), s.program_coord(1)
        if s.absolute:
            radius = words["@"] if "@" in words else math.hypot(x, y)
            theta = math.radians(words["^"]) if "^" in words else math.atan2(y, x)
        else:
            if x == 0.0 and y == 0.0:
                raise LineError("incremental polar motion is indeterminate at the origin", col)
            radius = math.hypot(x, y) + words.get("@", 0.0)
            theta = math.atan2(y, x) + math.radians(words.get("^", 0.0))
        end[0] = s.to_machine(0, radius * math.cos(theta))
        end[1] = s.to_machine(1, radius * math.sin(theta))

    # ---------------------------------------------------------------- moves
    def straight(self, block: Block, motion: int, g53: bool) -> None:
        """G0 or G1 to the block's end point."""
        end = self.end_point(block, g53)
        if motion == 0:
            self.emit("rapid", end, block.line, None)
            return
        pos = self.state.pos
        length = math.sqrt(
            (end[0] - pos[0]) ** 2 + (end[1] - pos[1]) ** 2 + (end[2] - pos[2]) ** 2
        )
        self.emit("feed", end, block.line, self.feed_for(length, block, "G1"))

    def arc(self, block: Block, motion: int, end: list[float]) -> None:
        """G2 (``motion`` 20) or G3 (30) from the current position to ``end`` (mm)."""
        s = self.state
        words = block.words
        name, a1, a2, normal = PLANES[s.plane]
        code = "G2" if motion == 20 else "G3"
        start = s.pos
        normal_letter = _OFFSET_LETTERS[normal]
        if normal_letter in words:
            raise LineError(
                f"{normal_letter} word given for an arc in the {name} plane",
                block.col(normal_letter),
            )
        turns = 1
        if "P" in words:
            p = words["P"]
            if p != int(p) or p < 1:
                raise LineError(
                    f"arc P (number of turns) must be a positive integer, got P{p:g}",
                    block.col("P"),
                )
            turns = int(p)
        if "R" in words:
            c1, c2 = self._center_from_radius(block, motion, end, a1, a2)
        else:
            c1, c2 = self._center_from_offsets(block, motion, end, a1, a2)
        center = [0.0, 0.0, 0.0]
        center[a1], center[a2], center[normal] = c1, c2, start[normal]
        s1, s2 = start[a1], start[a2]
        radius_mm = math.hypot(s1 - c1, s2 - c2)
        angle = _swept_angle(
            s1 - c1, s2 - c2, end[a1] - c1, end[a2] - c2, motion == 30
        ) + 2 * math.pi * (turns - 1)
        length = math.hypot(radius_mm * angle, end[normal] - start[normal])
        feed = self.feed_for(length, block, code)
        kind: MoveKind = "arc_cw" if motion == 20 else "arc_ccw"
        self.emit(
            kind, end, block.line, feed, center=(center[0], center[1], center[2]),
            turns=turns,
        )

    def _center_from_radius(
        self, block: Block, motion: int, end: list[float], a1: int, a2: int
    ) -> tuple[float, float]:
        """Arc centre (mm, in-plane) of an R-format arc, as LinuxCNC's ``arc_data_r``.

        The centre lies on the chord's perpendicular bisector at distance
        ``sqrt(R² - (chord/2)²)`` from the midpoint, on the right of the chord
        for G2 with R > 0 (or G3 with R < 0), on the left otherwise.
        """
        s = self.state
        words = block.words
        u = s.units
        code = "G2" if motion == 20 else "G3"
        letter1, letter2 = _OFFSET_LETTERS[a1], _OFFSET_LETTERS[a2]
        if letter1 in words or letter2 in words:
            raise LineError(
                "mixed radius and center format (R with I/J/K) in an arc", block.col("R")
            )
        s1, s2 = s.pos[a1], s.pos[a2]
        e1, e2 = end[a1], end[a2]
        radius = words["R"] * u
        if e1 == s1 and e2 == s2:
            raise LineError(
                f"{code} with R: the end point equals the start point (use I/J/K for a full circle)",
                block.col("R"),
            )
        abs_radius = abs(radius)
        mid1, mid2 = (s1 + e1) / 2.0, (s2 + e2) / 2.0
        half = math.hypot(mid1 - e1, mid2 - e2)
        # LinuxCNC's tolerances are in program units; here everything is mm
        if half - abs_radius > _RADIUS_TOLERANCE_INCH * MM_PER_INCH:
            raise LineError(
                f"arc radius R{words['R']:g} too small to reach the end point (half chord {half / u:.4f})",
                block.col("R"),
            )
        if abs_radius == 0.0 or half / abs_radius > 1.0 - _TINY:
            half = abs_radius
        if (motion == 20 and radius > 0) or (motion == 30 and radius < 0):
            theta = math.atan2(e2 - s2, e1 - s1) - math.pi / 2
        else:
            theta = math.atan2(e2 - s2, e1 - s1) + math.pi / 2
        offset = (
            abs_radius * math.cos(math.asin(min(1.0, half / abs_radius)))
            if abs_radius
            else 0.0
        )
        return mid1 + offset * math.cos(theta), mid2 + offset * math.sin(theta)

    def _center_from_offsets(
        self, block: Block, motion: int, end: list[float], a1: int, a2: int
    ) -> tuple[float, float]:
        """Arc centre (mm, in-plane) of an I/J/K arc, with LinuxCNC's spiral check.

        The start and end radii may differ by LinuxCNC's absolute spiral tolerance
        or by 0.1 % of the larger radius, whichever is more lenient.
        """
        s = self.state
        words = block.words
        u = s.units
        letter1, letter2 = _OFFSET_LETTERS[a1], _OFFSET_LETTERS[a2]
        if letter1 not in words and letter2 not in words:
            code = "G2" if motion == 20 else "G3"
            raise LineError(
                f"{code} needs R or the center offsets {letter1}/{letter2}",
                block.code_col(-1, "G", motion),
            )
        s1, s2 = s.pos[a1], s.pos[a2]
        e1, e2 = end[a1], end[a2]
        radius_tolerance = _RADIUS_TOLERANCE_INCH * MM_PER_INCH
        spiral_tolerance = (
            (_SPIRAL_ABS_TOLERANCE_INCH * MM_PER_INCH)
            if u != 1.0
            else _SPIRAL_ABS_TOLERANCE_MM
        )
        i1, i2 = words.get(letter1, 0.0) * u, words.get(letter2, 0.0) * u
        if s.arc_absolute:
            c1, c2 = i1 + s.offset(a1), i2 + s.offset(a2)
        else:
            c1, c2 = s1 + i1, s2 + i2
        r1 = math.hypot(c1 - s1, c2 - s2)
        r2 = math.hypot(c1 - e1, c2 - e2)
        given = letter1 if letter1 in words else letter2
        if r1 < radius_tolerance or r2 < radius_tolerance:
            raise LineError("zero-radius arc", block.col(given))
        abs_err = abs(r1 - r2)
        if abs_err > spiral_tolerance and abs_err / max(r1, r2) > _SPIRAL_REL_TOLERANCE:
            raise LineError(
                f"radius to end of arc differs from radius to start: r1={r1 / u:.4f} r2={r2 / u:.4f} "
                f"(LinuxCNC allows {spiral_tolerance / u:.4g} and 0.1%)",
                block.col(given),
            )
        return c1, c2


def _swept_angle(v1: float, v2: float, w1: float, w2: float, ccw: bool) -> float:
    """Angle from start vector v to end vector w, in the arc's direction, in (0, 2 pi]."""
    a0 = math.atan2(v2, v1)
    a1 = math.atan2(w2, w1)
    sweep = (a1 - a0) if ccw else (a0 - a1)
    while sweep <= 1e-12:
        sweep += 2 * math.pi
    return sweep
