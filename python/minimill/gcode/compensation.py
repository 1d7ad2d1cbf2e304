"""Cutter radius compensation (G41, G42, G41.1, G42.1, G40) as LinuxCNC 2.9 applies it.

With compensation on, the tool centre runs at the tool radius ``r`` to the left
(G41) or right (G42) of the programmed path, in the active plane (G17; G18 as
LinuxCNC allows it). The behaviour follows LinuxCNC's documentation
(``docs/src/gcode/tool-compensation.adoc`` and ``g-code.adoc``, "G41, G42"):

- **Entry move** (the first move after G41/G42): from the current point to a
  point ``r`` beside the programmed end, perpendicular to the programmed
  line (for a line) or on the arc's normal (for an arc, whose centre is then
  moved so that it starts at the current point). The entry move must be
  longer than ``r``.
- **Convex corner**: the tool goes round the programmed corner point on an
  arc of radius ``r`` (a straight rapid for G0, as there is no arc traverse).
- **Concave corner**: the previous compensated move is shortened to the
  point where the two offset paths meet (line-line, line-arc, arc-line,
  arc-arc intersections); if they do not meet, or shortening would reverse
  the previous move, the program gouges and is refused.
- **Exit**: G40 leaves the tool where it is; the next move (straight, an arc
  is refused) goes from there to its programmed end.

A move's end is known only once the next move's corner is: the compensated
moves wait in a queue (with the dwells issued after them, as LinuxCNC's
``interp_queue.cc`` holds its canonical calls) and are written to the move
table when the corner after them is decided, at G40, or at M0/M1/M2/M30.

While compensation is on, `ModalState.pos` is the *programmed* point (what
incremental moves and arc centres are relative to) and `CutterComp.cur` the
tool's (compensated) position. Angles are in radians, positions in mm, in
the plane's (first, second) axes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from minimill.gcode.errors import LineError
from minimill.gcode.moves import MoveState
from minimill.gcode.state import PLANES, ModalState
from minimill.program import MoveKind, Vec3

#: Writes a held move: ``(kind, end, line, feed, center, turns, dwell_s, state)``
#: (`MotionEmitter.emit_held`).
HeldWriter = Callable[
    [MoveKind, Vec3, int, "float | None", "Vec3 | None", int, float, MoveState], None
]

LEFT = 1
RIGHT = -1
#: LinuxCNC's TOLERANCE_CONCAVE_CORNER (interp_internal.hh): corners within
#: 0.05 rad of straight need no arc; beyond pi + 0.05 they are concave.
SMALL_ANGLE = 0.05
#: LinuxCNC's TOLERANCE_EQUAL.
_EQUAL = 1e-6
_HALF_PI = math.pi / 2
_TWO_PI = 2 * math.pi
#: Growth of an arc's sweep (rad) beyond which ending it at a concave corner
#: gouges: LinuxCNC's figures (interp_queue.cc), 0.0254 in mm programs, 0.001 in inch.
_ARC_GROWTH_MM = 0.0254
_ARC_GROWTH_INCH = 0.001


@dataclass(slots=True)
class Queued:
    """A compensated move (or a dwell after one) waiting for the corner after it."""

    kind: str  # "rapid", "feed", "arc" or "dwell"
    end: list[float]
    line: int
    feed: float | None
    state: MoveState
    center: list[float] | None = None
    #: LinuxCNC's turn: +n counter-clockwise, -n clockwise (arcs)
    turn: int = 0
    #: swept angle as first written (0: never checked for growth)
    sweep: float = 0.0
    #: direction of the programmed move (straights; 0, 0 for a Z-only move)
    dx: float = 0.0
    dy: float = 0.0
    dwell: float = 0.0


def find_turn(x1: float, y1: float, cx: float, cy: float, turn: int,
              x2: float, y2: float) -> float:
    """Signed swept angle (ccw > 0) of an arc of ``turn`` from (x1, y1) to (x2, y2)."""
    if turn == 0:
        return 0.0
    alpha = math.atan2(y1 - cy, x1 - cx)
    beta = math.atan2(y2 - cy, x2 - cx)
    if turn > 0:
        if beta <= alpha:
            beta += _TWO_PI
        return beta - alpha + (turn - 1) * _TWO_PI
    if alpha <= beta:
        alpha += _TWO_PI
    return beta - alpha + (turn + 1) * _TWO_PI


def _inside(side: int, turn: int) -> bool:
    """Whether the tool is on the arc's centre side (LinuxCNC's TOOL_INSIDE_ARC)."""
    return side * turn > 0


class CutterComp:
    """The compensation mode, the tool's compensated position and the queue of moves."""

    __slots__ = ("arc_not_allowed", "col", "cur", "endpoint", "endpoint_valid",
                 "firstmove", "queue", "radius", "side", "state", "write")

    def __init__(self, state: ModalState, write: HeldWriter) -> None:
        self.state = state
        self.write = write
        #: LEFT (G41), RIGHT (G42) or 0 (G40)
        self.side = 0
        #: tool radius, mm (>= 0; a negative diameter swaps the side)
        self.radius = 0.0
        self.firstmove = True
        #: the move after G40 must be straight
        self.arc_not_allowed = False
        #: the tool's position (machine mm) while compensating
        self.cur = [0.0, 0.0, 0.0]
        self.queue: list[Queued] = []
        #: start of the queued moves, for the gouge checks of a shortened move
        self.endpoint = (0.0, 0.0)
        self.endpoint_valid = False
        #: column for errors of the block being run
        self.col = 1

    @property
    def active(self) -> bool:
        """Whether moves are compensated now (on, with a radius > 0)."""
        return self.side != 0 and self.radius > 0.0

    # ----------------------------------------------------------- mode changes
    def turn_on(self, side: int, diameter_mm: float) -> None:
        """G41/G42 with a tool diameter (a negative one puts the tool on the other side)."""
        radius = diameter_mm / 2.0
        if radius < 0.0:
            radius = -radius
            side = -side
        self.side = side
        self.radius = radius

    def turn_off(self) -> None:
        """G40: flush the queue where the tool is; the next move starts there."""
        if self.side != 0 and self.radius > 0.0 and not self.firstmove:
            a1, a2, _ = self._axes()
            self.move_endpoint_and_flush(self.cur[a1], self.cur[a2])
            self.dequeue()
            self.arc_not_allowed = True
        self.side = 0
        self.firstmove = True

    def flush(self) -> None:
        """M0/M1/M2/M30 (and the program's end): write every queued move as it is."""
        if self.queue:
            a1, a2, _ = self._axes()
            self.move_endpoint_and_flush(self.cur[a1], self.cur[a2])
            self.dequeue()

    @property
    def displaced(self) -> bool:
        """Whether the tool is not at the programmed point (`ModalState.pos`) now."""
        return bool(self.queue) or self.arc_not_allowed or (self.active and not self.firstmove)

    def dwell(self, seconds: float, line: int) -> None:
        """A dwell where the tool is: behind the waiting moves, or now if none waits."""
        if self.queue:
            self.queue.append(Queued("dwell", list(self.cur), line, None,
                                     self.state.move_state(), dwell=seconds))
            return
        self.write("dwell", (self.cur[0], self.cur[1], self.cur[2]), line, None, None, 1,
                   seconds, self.state.move_state())

    # ------------------------------------------------------------------ queue
    def _axes(self) -> tuple[int, int, int]:
        _, a1, a2, normal = PLANES[self.state.plane]
        return a1, a2, normal

    def _point(self, p1: float, p2: float, normal_value: float) -> list[float]:
        a1, a2, normal = self._axes()
        point = [0.0, 0.0, 0.0]
        point[a1], point[a2], point[normal] = p1, p2, normal_value
        return point

    def _enqueue(self, item: Queued) -> None:
        self.queue.append(item)

    def _front(self) -> Queued | None:
        return self.queue[0] if self.queue else None

    def dequeue(self) -> None:
        """Write the queued moves and dwells to the table."""
        self.endpoint_valid = False
        write = self.write
        for q in self.queue:
            end = (q.end[0], q.end[1], q.end[2])
            if q.kind == "arc":
                assert q.center is not None
                kind: MoveKind = "arc_ccw" if q.turn > 0 else "arc_cw"
                center = (q.center[0], q.center[1], q.center[2])
                write(kind, end, q.line, q.feed, center, abs(q.turn), 0.0, q.state)
            elif q.kind == "dwell":
                write("dwell", end, q.line, None, None, 1, q.dwell, q.state)
            else:
                write("rapid" if q.kind == "rapid" else "feed", end, q.line, q.feed, None, 1,
                      0.0, q.state)
        self.queue.clear()

    def set_endpoint(self, x: float, y: float) -> None:
        self.endpoint = (x, y)
        self.endpoint_valid = True

    def move_endpoint_and_flush(self, x: float, y: float) -> None:
        """End every queued move at (x, y) in the plane, refuse a gouge, write them out."""
        if not self.queue:
            return
        a1, a2, _ = self._axes()
        ex, ey = self.endpoint
        for q in self.queue:
            if q.kind == "arc":
                assert q.center is not None
                c1, c2 = q.center[a1], q.center[a2]
                r1 = math.hypot(q.end[a1] - c1, q.end[a2] - c2)
                r2 = math.hypot(x - c1, y - c2)
                if abs(r1 - r2) > 0.01 * self.state.units:
                    raise LineError(
                        "cutter compensation made an arc whose radii differ "
                        f"({r1:.4f} and {r2:.4f} mm): please report this program", self.col)
                grown = find_turn(ex, ey, c1, c2, q.turn, x, y)
                # LinuxCNC compares the sweeps (rad) with 0.0254 in a mm program and
                # 0.001 in an inch one (its length tolerance, used as an angle)
                growth = _ARC_GROWTH_MM if self.state.units == 1.0 else _ARC_GROWTH_INCH
                if (q.sweep != 0.0 and self.endpoint_valid
                        and abs(grown) > abs(q.sweep) + growth):
                    raise LineError(
                        "cutter compensation: the arc before this concave corner cannot be "
                        "reached by the tool without gouging", self.col)
            elif q.kind in ("feed", "rapid"):
                if self.endpoint_valid and q.dx * (x - ex) + q.dy * (y - ey) < 0.0:
                    what = "straight feed" if q.kind == "feed" else "straight traverse"
                    raise LineError(
                        f"cutter compensation: the {what} before this concave corner is "
                        "shorter than the tool radius needs: the tool would gouge", self.col)
            q.end[a1] = x
            q.end[a2] = y
        self.dequeue()
        self.set_endpoint(x, y)

    # ---------------------------------------------------------- straight moves
    def straight(self, rapid: bool, end: list[float], line: int, feed: float | None) -> None:
        """A compensated G0/G1 to the programmed end ``end`` (machine mm)."""
        if self.firstmove:
            self._straight_entry(rapid, end, line, feed)
        else:
            self._straight_next(rapid, end, line, feed)
        self.state.pos = [end[0], end[1], end[2]]

    def _straight_entry(self, rapid: bool, end: list[float], line: int,
                        feed: float | None) -> None:
        a1, a2, normal = self._axes()
        s = self.state
        r = self.radius
        cx, cy = s.pos[a1], s.pos[a2]
        px, py, pz = end[a1], end[a2], end[normal]
        if math.hypot(px - cx, py - cy) <= r:
            raise LineError(
                f"cutter compensation entry move is not longer than the tool radius "
                f"({r / s.units:.4g}): the tool cannot reach the offset path", self.col)
        alpha = math.atan2(py - cy, px - cx) + (_HALF_PI if self.side == LEFT else -_HALF_PI)
        x, y = px + r * math.cos(alpha), py + r * math.sin(alpha)
        self.set_endpoint(cx, cy)
        self._enqueue(Queued("rapid" if rapid else "feed", self._point(x, y, pz), line,
                             feed, s.move_state(), dx=math.cos(alpha), dy=math.sin(alpha)))
        self.firstmove = False
        self.cur = self._point(x, y, pz)

    def _straight_next(self, rapid: bool, end: list[float], line: int,
                       feed: float | None) -> None:
        a1, a2, normal = self._axes()
        s = self.state
        kind = "rapid" if rapid else "feed"
        cx, cy, cz = self.cur[a1], self.cur[a2], self.cur[normal]
        opx, opy = s.pos[a1], s.pos[a2]
        px, py, pz = end[a1], end[a2], end[normal]
        if px == opx and py == opy:
            # no motion in the plane: the tool moves along the normal where it is
            self._enqueue(Queued(kind, self._point(cx, cy, pz), line, feed, s.move_state()))
            self.cur = self._point(cx, cy, pz)
            return
        side, r = self.side, self.radius
        theta = math.atan2(cy - opy, cx - opx)  # programmed point -> tool
        alpha = math.atan2(py - opy, px - opx)  # direction of the new move
        if side == LEFT:
            if theta < alpha:
                theta += _TWO_PI
            beta = theta - alpha - _HALF_PI
            gamma = _HALF_PI
        else:
            if alpha < theta:
                alpha += _TWO_PI
            beta = alpha - theta - _HALF_PI
            gamma = -_HALF_PI
        x = px + r * math.cos(alpha + gamma)
        y = py + r * math.sin(alpha + gamma)
        mid_x = opx + r * math.cos(alpha + gamma)
        mid_y = opy + r * math.sin(alpha + gamma)
        front = self._front()
        if beta < -SMALL_ANGLE or beta > math.pi + SMALL_ANGLE:
            concave = True
        else:
            # the "h" shape: off an arc the tool is outside of, straight back along it
            concave = (beta > math.pi - SMALL_ANGLE and front is not None
                       and front.kind == "arc" and side * front.turn < 0)
        if not concave and beta > SMALL_ANGLE:
            # convex corner: round it about the programmed corner (a rapid cannot arc)
            self.move_endpoint_and_flush(cx, cy)
            if rapid:
                self._enqueue(Queued("rapid", self._point(mid_x, mid_y, cz), line, None,
                                     s.move_state()))
            else:
                self._enqueue(Queued("arc", self._point(mid_x, mid_y, cz), line, feed,
                                     s.move_state(), center=self._point(opx, opy, cz),
                                     turn=-side))
            self.dequeue()
            self.set_endpoint(mid_x, mid_y)
        elif concave:
            if front is None or front.kind != "arc":
                # line -> line: back up along the previous offset line to the crossing
                half_corner = (beta + math.pi) / 2.0
                if half_corner == 0.0:
                    raise LineError("cutter compensation: a zero-degree inside corner "
                                    "cannot be cut", self.col)
                retreat = r / math.tan(half_corner)
                self.move_endpoint_and_flush(cx + retreat * math.cos(theta + gamma),
                                             cy + retreat * math.sin(theta + gamma))
            else:
                self._arc_to_line(front, px, py, opx, opy)
        else:
            # straight on (or tangent off an arc): nothing to add
            self.dequeue()
            self.set_endpoint(cx, cy)
        self._enqueue(Queued(kind, self._point(x, y, pz), line, feed, s.move_state(),
                             dx=px - opx, dy=py - opy))
        self.cur = self._point(x, y, pz)

    def _circle_of(self, arc: Queued) -> tuple[float, float, float]:
        """Centre (in the plane) and radius of a queued compensated arc."""
        a1, a2, _ = self._axes()
        assert arc.center is not None
        c1, c2 = arc.center[a1], arc.center[a2]
        return c1, c2, math.hypot(c2 - arc.end[a2], c1 - arc.end[a1])

    def _arc_to_line(self, prev: Queued, px: float, py: float, opx: float,
                     opy: float) -> None:
        """Concave arc -> line: end the queued (compensated) arc where it meets the line's offset."""
        r = self.radius
        c1, c2, old_radius = self._circle_of(prev)
        base = math.atan2(py - opy, px - opx)
        theta = base + _HALF_PI if prev.turn > 0 else base - _HALF_PI
        phi = math.atan2(c2 - opy, c1 - opx)
        inside = _inside(self.side, prev.turn)
        programmed_radius = old_radius + r if inside else old_radius - r
        # distance from the old centre to the new line, perpendicular to it
        d = programmed_radius * math.cos(theta - phi)
        ratio = (d - r if inside else d + r) / old_radius
        if ratio > 1.0 or ratio < -1.0:
            raise LineError("cutter compensation: the arc-to-line corner is too tight for the "
                            "tool: it would gouge", self.col)
        if inside == (prev.turn > 0):
            angle = -math.acos(ratio) + theta + math.pi
        else:
            angle = math.acos(ratio) + theta + math.pi
        self.move_endpoint_and_flush(c1 + old_radius * math.cos(angle),
                                     c2 + old_radius * math.sin(angle))

    # -------------------------------------------------------------------- arcs
    def arc(self, motion: int, end: list[float], center: tuple[float, float, float],
            turn: int, feed: float, radius_word: float | None, line: int) -> None:
        """A compensated G2/G3 (``motion`` 20/30) of programmed ``center`` and ``end``.

        ``turn`` is LinuxCNC's (+P for G3, -P for G2); ``radius_word`` the R
        word in mm (None for I/J/K).
        """
        if self.firstmove:
            self._arc_entry(motion, end, center, turn, feed, radius_word, line)
        else:
            self._arc_next(motion, end, center, turn, feed, line)
        self.state.pos = [end[0], end[1], end[2]]

    def _arc_entry(self, motion: int, end: list[float], center: tuple[float, float, float],
                   turn: int, feed: float, radius_word: float | None, line: int) -> None:
        a1, a2, normal = self._axes()
        s = self.state
        side, r = self.side, self.radius
        cx, cy, cz = s.pos[a1], s.pos[a2], s.pos[normal]
        ex, ey = end[a1], end[a2]
        c1, c2 = center[a1], center[a2]
        if math.hypot(ex - cx, ey - cy) <= r:
            raise LineError(
                f"cutter compensation entry arc is not longer than the tool radius "
                f"({r / s.units:.4g}): the tool cannot reach the offset path", self.col)
        arc_radius = abs(radius_word) if radius_word is not None else math.hypot(c1 - cx,
                                                                                  c2 - cy)
        inside = _inside(side, turn)
        if arc_radius <= r and inside:
            raise LineError(self._too_small(), self.col)
        if inside:
            gamma = math.atan2(c2 - ey, c1 - ex)
        else:
            gamma = math.atan2(ey - c2, ex - c1)
        self.firstmove = False
        ex += r * math.cos(gamma)
        ey += r * math.sin(gamma)
        # the centre moves along the end's normal so that the arc still starts at
        # the current point: in the triangle end-centre-chord midpoint,
        # |end - centre| = (chord / 2) / cos(angle at the end)
        half_chord = math.hypot(cy - ey, cx - ex) / 2.0
        to_center = math.atan2(c2 - ey, c1 - ex)
        corner = math.atan2(cy - ey, cx - ex) - to_center
        if abs(math.cos(corner)) < _EQUAL:
            raise LineError(self._too_small(), self.col)
        distance = half_chord / math.cos(corner)
        n1 = ex + distance * math.cos(to_center)
        n2 = ey + distance * math.sin(to_center)
        self._enqueue(Queued("arc", self._point(ex, ey, end[normal]), line, feed,
                             s.move_state(), center=self._point(n1, n2, cz), turn=turn,
                             sweep=find_turn(cx, cy, n1, n2, turn, ex, ey)))
        self.cur = self._point(ex, ey, end[normal])

    def _too_small(self) -> str:
        return (f"cutter compensation: the tool radius ({self.radius / self.state.units:.4g}) "
                "is not less than the radius of the arc it must cut inside")

    def _arc_next(self, motion: int, end: list[float], center: tuple[float, float, float],
                  turn: int, feed: float, line: int) -> None:
        a1, a2, normal = self._axes()
        s = self.state
        side, r = self.side, self.radius
        opx, opy = s.pos[a1], s.pos[a2]
        cx, cy, cz = self.cur[a1], self.cur[a2], self.cur[normal]
        c1, c2 = center[a1], center[a2]
        ex, ey = end[a1], end[a2]
        arc_radius = math.hypot(c1 - ex, c2 - ey)
        theta = math.atan2(cy - opy, cx - opx)
        theta = theta - _HALF_PI if side == LEFT else theta + _HALF_PI  # previous direction
        delta = math.atan2(c2 - opy, c1 - opx)
        alpha = delta - _HALF_PI if motion == 30 else delta + _HALF_PI  # arc's start tangent
        beta = theta - alpha if side == LEFT else alpha - theta
        if beta > 1.5 * math.pi:
            beta -= _TWO_PI
        elif beta < -_HALF_PI:
            beta += _TWO_PI
        inside = _inside(side, turn)
        if inside:
            gamma = math.atan2(c2 - ey, c1 - ex)
            if arc_radius <= r:
                raise LineError(self._too_small(), self.col)
        else:
            gamma = math.atan2(ey - c2, ex - c1)
            delta += math.pi
        new_x = ex + r * math.cos(gamma)
        new_y = ey + r * math.sin(gamma)
        main = Queued("arc", self._point(new_x, new_y, end[normal]), line, feed,
                      s.move_state(), center=self._point(c1, c2, cz), turn=turn,
                      sweep=find_turn(opx, opy, c1, c2, turn, ex, ey))
        front = self._front()
        if (beta < -SMALL_ANGLE or beta > math.pi + SMALL_ANGLE
                or (abs(beta - math.pi) < SMALL_ANGLE and not inside)):
            if front is None or front.kind != "arc":
                self._line_to_arc(beta, theta, arc_radius, c1, c2, turn)
            else:
                self._arc_to_arc(front, arc_radius, c1, c2, turn)
        elif beta > SMALL_ANGLE:
            # convex corner: an arc of the tool radius about the programmed corner first
            mid_x = opx + r * math.cos(delta)
            mid_y = opy + r * math.sin(delta)
            self.dequeue()
            self._enqueue(Queued("arc", self._point(mid_x, mid_y, cz), line, feed,
                                 s.move_state(), center=self._point(opx, opy, cz),
                                 turn=-side))
            self.dequeue()
            self.set_endpoint(mid_x, mid_y)
        else:
            self.dequeue()
            self.set_endpoint(cx, cy)
        self._enqueue(main)
        self.cur = self._point(new_x, new_y, end[normal])

    def _line_to_arc(self, beta: float, theta: float, arc_radius: float, c1: float,
                     c2: float, turn: int) -> None:
        """Concave line -> arc: end the queued line where it meets the arc's offset."""
        r = self.radius
        toward = arc_radius * math.sin(beta - _HALF_PI)
        if _inside(self.side, turn):
            distance = arc_radius - r
            ratio = (toward + r) / distance
            self._check_reach(ratio)
            angle = theta + math.asin(ratio) if turn > 0 else theta - math.asin(ratio)
        else:
            distance = arc_radius + r
            ratio = (toward - r) / distance
            self._check_reach(ratio)
            angle = (theta + math.pi - math.asin(ratio) if turn > 0
                     else theta + math.pi + math.asin(ratio))
        self.move_endpoint_and_flush(c1 + distance * math.cos(angle),
                                     c2 + distance * math.sin(angle))

    def _check_reach(self, ratio: float) -> None:
        if ratio > 1.0 or ratio < -1.0:
            raise LineError("cutter compensation: the arc after this concave corner cannot be "
                            "reached by the tool without gouging", self.col)

    def _arc_to_arc(self, prev: Queued, arc_radius: float, c1: float, c2: float,
                    turn: int) -> None:
        """Concave arc -> arc: end the queued arc where the two offset circles cross."""
        r = self.radius
        p1, p2, old_radius = self._circle_of(prev)
        new_radius = arc_radius - r if _inside(self.side, turn) else arc_radius + r
        between = math.hypot(p2 - c2, p1 - c1)
        if old_radius == 0.0 or between == 0.0:
            raise LineError("cutter compensation: two arcs with the same centre meet in a "
                            "concave corner: the compensated path is undefined", self.col)
        # law of cosines in the triangle old centre - new centre - crossing
        cosine = (old_radius**2 + between**2 - new_radius**2) / (2 * old_radius * between)
        if cosine > 1.0 or cosine < -1.0:
            raise LineError("cutter compensation: the arc-to-arc corner is too tight for the "
                            "tool: it would gouge", self.col)
        pullback = math.acos(cosine)
        direction = math.atan2(c2 - p2, c1 - p1)
        if _inside(self.side, prev.turn) == (turn > 0):
            direction += pullback
        else:
            direction -= pullback
        self.move_endpoint_and_flush(p1 + old_radius * math.cos(direction),
                                     p2 + old_radius * math.sin(direction))
