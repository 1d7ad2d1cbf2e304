"""Cutter radius compensation (G41/G42, G41.1/G42.1, G40): the tool centre beside the path.

Written from LinuxCNC's user documentation (``Cutter Compensation``) and from
what its interpreter ``rs274`` prints for probe programs, used as a black box.

With compensation on, the programmed path is the part's contour and the tool
centre runs at the tool radius ``r`` beside it: on the left of the direction
of travel with G41, on the right with G42 (in the plane's own axes: X, Y for
G17; Z, X for G18). Every programmed move in the plane has an *offset curve*:
a line moved sideways by ``r``, or an arc about the same centre with its
radius grown or shrunk by ``r``. Where a move ends is decided by the next one,
so each in-plane move is *held* until the next in-plane move comes:

- a straight continuation, or any corner turning less than 0.05 rad: the held
  move ends at its offset end and the next starts there; nothing added;
- a convex corner (the tool outside the turn): the held move ends at its
  offset end, and an arc of radius ``r`` about the programmed corner joins it
  to the next offset curve (a straight traverse if the next move is a G0);
  that arc runs with the next move's feed and line;
- a concave corner (the tool inside the turn): both moves stop at the crossing
  of their offset curves (the one nearest the programmed corner); if there is
  none, the corner cannot be cut without gouging and the block is refused.

A held line that would have to run backwards to its end (at any corner), or a
held arc whose start and end have moved past each other (at a concave corner),
gouges too: the block that decided the corner is refused. These rules, the
crossing of a line with an I/J arc whose radii differ a little, and the way a
path going straight back turns, come from rs274's output on probe programs.

Moves out of the plane (a Z-only move with G17) and dwells are queued behind
the held move and run at its end once the corner is known. The first in-plane
move after G41/G42 is the *entry move*: it starts where the tool is and ends
as any held move would (its offset curve is the programmed move's own). An
arc that starts off its offset curve (the entry arc) gets a centre on the line
from its programmed centre to its end, equally far from both ends. M0, M1,
G40, M2/M30 and the program's end run the held move to its offset end; after
M0/M1 the next move starts where the tool stopped. After G40 the next move
(which must be straight) goes from the offset point to the programmed one.

The moves written are ordinary lines and arcs of the `MoveTable`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from minimill.gcode.errors import LineError
from minimill.gcode.moves import MoveState, MoveTable
from minimill.program import MoveKind, Vec3

#: Tangents whose offset points are closer than this (mm) make no corner.
_SAME_POINT_MM = 1e-7
#: Corners turning less than this get no corner arc nor crossing (rs274 on probes: a convex
#: 2.86 degrees gets no arc, 2.87 one, whatever the tool radius or the units).
_SMALL_CORNER_RAD = 0.05
_KIND_NAME = {"rapid": "Straight traverse", "feed": "Straight feed",
              "arc_cw": "Arc move", "arc_ccw": "Arc move"}

Point = tuple[float, float]


@dataclass(slots=True)
class _Cut:
    """One programmed in-plane move, as held for its corner."""

    kind: MoveKind
    #: where the tool starts it (3D, mm): the previous corner, or the tool's position
    start: list[float]
    #: programmed start and end in the plane (first, second axis)
    p0: Point
    p1: Point
    #: programmed end (3D, mm)
    end: Vec3
    center: Point | None
    turns: int
    feed: float | None
    line: int
    state: MoveState
    #: starts off its offset curve (entry move, or the first after M0/M1)
    fresh: bool
    #: follows out-of-plane moves queued at its start: rs274 does not check that it
    #: runs forwards (observed on probes)
    unchecked: bool = False
    #: out-of-plane moves and dwells waiting behind it: (kind, end, line, feed, dwell, state)
    queued: list[tuple[MoveKind, Vec3, int, float | None, float, MoveState]] = field(
        default_factory=list)

    def radius(self, at_end: bool = True) -> float:
        """The arc's radius at its end or its start (an I/J arc's may differ a little)."""
        assert self.center is not None
        p = self.p1 if at_end else self.p0
        return math.hypot(p[0] - self.center[0], p[1] - self.center[1])

    def tangent(self, at_end: bool) -> Point:
        """Unit direction of travel at the start or the end (programmed)."""
        if self.center is None:
            dx, dy = self.p1[0] - self.p0[0], self.p1[1] - self.p0[1]
            length = math.hypot(dx, dy)
            return (dx / length, dy / length)
        p = self.p1 if at_end else self.p0
        ux, uy = p[0] - self.center[0], p[1] - self.center[1]
        length = math.hypot(ux, uy)
        ux, uy = ux / length, uy / length
        return (-uy, ux) if self.kind == "arc_ccw" else (uy, -ux)


def _cross(a: Point, b: Point) -> float:
    return a[0] * b[1] - a[1] * b[0]


class CutterComp:
    """The compensation of one program: side, radius, the held move and its queue."""

    __slots__ = ("a1", "a2", "fresh_entry", "held", "normal", "radius", "side", "table",
                 "tool_pos")

    def __init__(self, table: MoveTable) -> None:
        self.table = table
        #: +1 left (G41), -1 right (G42), 0 off
        self.side = 0
        self.radius = 0.0
        self.a1, self.a2, self.normal = 0, 1, 2
        self.held: _Cut | None = None
        #: the tool's position (mm): the end of the last move written
        self.tool_pos: list[float] = [0.0, 0.0, 0.0]
        #: the next in-plane move is the entry move (its length is checked)
        self.fresh_entry = False

    # ------------------------------------------------------------ switching
    def turn_on(self, side: int, radius: float, axes: tuple[int, int, int],
                tool_pos: list[float]) -> None:
        self.side = side if radius >= 0.0 else -side
        self.radius = abs(radius)
        self.a1, self.a2, self.normal = axes
        self.tool_pos = list(tool_pos)
        self.held = None
        self.fresh_entry = True

    def turn_off(self) -> None:
        self.flush()
        self.side = 0

    @property
    def on(self) -> bool:
        return self.side != 0

    # ---------------------------------------------------------------- moves
    def move(self, kind: MoveKind, start: list[float], end: Vec3, line: int,
             feed: float | None, center: Vec3 | None, turns: int, dwell: float,
             state: MoveState) -> None:
        """A programmed move (mm, machine coordinates) while compensation is on."""
        a1, a2 = self.a1, self.a2
        p0 = (start[a1], start[a2])
        p1 = (end[a1], end[a2])
        if kind == "dwell" or (center is None and p0 == p1):
            self._out_of_plane(kind, end, line, feed, dwell, state)
            return
        c2 = None if center is None else (center[a1], center[a2])
        cut = _Cut(kind, list(self.tool_pos), p0, p1, end, c2, turns, feed, line, state,
                   fresh=False)
        if c2 is not None and self._inside(cut) and cut.radius() <= self.radius:
            raise LineError(
                f"the tool radius ({self.radius:.4f} mm) is not less than the radius of this "
                f"arc ({cut.radius():.4f} mm), which the compensated tool cuts inside", 1)
        if self.held is None:
            if self.fresh_entry:
                self._check_entry(cut)
            cut.fresh = True
            self.fresh_entry = False
            self.held = cut
            return
        cut.unchecked = bool(self.held.queued) and cut.center is None
        self._corner(self.held, cut)
        self.held = cut

    def _inside(self, cut: _Cut) -> bool:
        """Whether the tool runs inside the arc ``cut`` (its offset radius shrinks)."""
        ccw = cut.kind == "arc_ccw"
        return (self.side > 0) == ccw

    def _offset_radius(self, cut: _Cut, at_end: bool) -> float:
        radius = cut.radius(at_end)
        return radius - self.radius if self._inside(cut) else radius + self.radius

    def _check_entry(self, cut: _Cut) -> None:
        r = self.radius
        if cut.center is None:
            length = math.hypot(cut.p1[0] - cut.start[self.a1], cut.p1[1] - cut.start[self.a2])
            if length <= r:
                raise LineError(
                    f"the cutter compensation entry move ({length:.4f} mm in the plane) is not "
                    f"longer than the tool radius ({r:.4f} mm)", 1)
        elif cut.radius() <= r:
            raise LineError(
                f"the radius of the cutter compensation entry arc ({cut.radius():.4f} mm) is "
                f"not greater than the tool radius ({r:.4f} mm)", 1)

    def _out_of_plane(self, kind: MoveKind, end: Vec3, line: int, feed: float | None,
                      dwell: float, state: MoveState) -> None:
        if self.held is not None:
            self.held.queued.append((kind, end, line, feed, dwell, state))
            return
        target = list(self.tool_pos)
        target[self.normal] = end[self.normal]
        self._write(kind, target, line, feed, None, 1, dwell, state)

    def _normal(self, tangent: Point) -> Point:
        s = self.side
        return (-s * tangent[1], s * tangent[0])

    def _offset_point(self, cut: _Cut, at_end: bool) -> Point:
        p = cut.p1 if at_end else cut.p0
        n = self._normal(cut.tangent(at_end))
        r = self.radius
        return (p[0] + r * n[0], p[1] + r * n[1])

    def _corner(self, a: _Cut, b: _Cut) -> None:
        """Decide where held move ``a`` ends, given the next in-plane move ``b``; write ``a``."""
        q = a.p1
        ta, tb = a.tangent(True), b.tangent(False)
        ea = self._offset_point(a, True)
        sb = self._offset_point(b, False)
        turn = _cross(ta, tb)
        dot = ta[0] * tb[0] + ta[1] * tb[1]
        if math.hypot(ea[0] - sb[0], ea[1] - sb[1]) <= _SAME_POINT_MM and dot > 0.0:
            self._write_cut(a, ea, check=a.center is None)
            b.start = list(self.tool_pos)
            return
        if abs(turn) < 1e-12 and dot < 0.0:
            turn = _reversal_turn(a, b)
        convex = turn * self.side < 0.0
        if math.atan2(abs(turn), dot) < _SMALL_CORNER_RAD:
            # rs274 joins a corner of less than 0.05 rad (convex or concave) without an arc
            # or a crossing: the next move starts where this one's offset ends
            self._write_cut(a, ea, check=a.center is None)
            b.start = list(self.tool_pos)
            return
        if convex:
            self._write_cut(a, ea, check=a.center is None)
            target = list(self.tool_pos)
            target[self.a1], target[self.a2] = sb
            if self.radius > 0.0:
                if b.kind == "rapid":
                    self._write("rapid", target, b.line, None, None, 1, 0.0, b.state)
                else:
                    center = list(self.tool_pos)
                    center[self.a1], center[self.a2] = q
                    kind: MoveKind = "arc_cw" if self.side > 0 else "arc_ccw"
                    self._write(kind, target, b.line, b.feed, (center[0], center[1], center[2]),
                                1, 0.0, b.state)
            b.start = list(self.tool_pos)
            return
        crossing = self._crossing(a, b, q)
        if crossing is None:
            raise LineError(f"{_KIND_NAME[b.kind]} in concave corner cannot be reached by the "
                            "tool without gouging", 1)
        self._write_cut(a, crossing)
        b.start = list(self.tool_pos)

    def _reaches(self, a: _Cut, end: Point) -> bool:
        """Whether held move ``a`` can run from where it starts to ``end`` going forwards:
        a line's end not behind its start; an arc's start moved forwards and its end
        backwards by no more than its programmed sweep, both angles signed."""
        if a.fresh or a.unchecked:
            return True
        start = (a.start[self.a1], a.start[self.a2])
        if a.center is None:
            ta = a.tangent(True)
            return (end[0] - start[0]) * ta[0] + (end[1] - start[1]) * ta[1] >= 0.0
        c = a.center
        ccw = a.kind == "arc_ccw"
        whole = _sweep(c, a.p0, a.p1, ccw) + 2.0 * math.pi * (a.turns - 1)
        if a.p0 == a.p1:
            whole = 2.0 * math.pi * a.turns
        moved_start = _signed(_sweep(c, a.p0, start, ccw))
        moved_end = _signed(_sweep(c, end, a.p1, ccw))
        return moved_start + moved_end <= whole + 1e-12

    def _curve(self, cut: _Cut, at_end: bool) -> tuple[Point, Point | float]:
        """The offset curve of ``cut``: (point, direction) of a line or (centre, radius)."""
        if cut.center is None:
            return self._offset_point(cut, at_end), cut.tangent(at_end)
        # an I/J arc's end radius may differ a little from its start radius: rs274 matches
        # best (generated outlines) with the end radius at both ends
        return cut.center, self._offset_radius(cut, True)

    def _crossing(self, a: _Cut, b: _Cut, q: Point) -> Point | None:
        """Where the offset curves of ``a`` and ``b`` cross, nearest the corner ``q``."""
        ca, cb = self._curve(a, True), self._curve(b, False)
        if a.center is None and b.center is None:
            (pa, da), (pb, db) = ca, cb
            assert isinstance(da, tuple) and isinstance(db, tuple)
            denom = _cross(da, db)
            if denom == 0.0:
                return None
            s = _cross((pb[0] - pa[0], pb[1] - pa[1]), db) / denom
            return (pa[0] + s * da[0], pa[1] + s * da[1])
        if a.center is None or b.center is None:
            (pl, dl), (cc, rc) = (ca, cb) if a.center is None else (cb, ca)
            assert isinstance(dl, tuple) and isinstance(rc, float)
            if a.center is None:
                return self._line_to_arc(pl, dl, b, q)
            points = _line_circle(pl, dl, cc, rc)
        else:
            (c1, r1), (c2, r2) = ca, cb
            assert isinstance(r1, float) and isinstance(r2, float)
            points = _circle_circle(c1, r1, c2, r2)
        if not points:
            return None
        return min(points, key=lambda p: math.hypot(p[0] - q[0], p[1] - q[1]))

    def _line_to_arc(self, pl: Point, dl: Point, b: _Cut, q: Point) -> Point | None:
        """The concave crossing of a line's offset (``pl``, ``dl``) and the arc ``b``'s.

        An I/J arc's end radius may differ from its start radius (within the spiral
        tolerance). rs274's crossing, on probes, is the one with the circle of the start
        radius moved along the arc's start radius by the difference (so off the line by a
        little); with the end radius throughout, generated outlines differ by 1e-4 mm.
        """
        assert b.center is not None
        points = _line_circle(pl, dl, b.center, self._offset_radius(b, False))
        if not points:
            return None
        best = min(points, key=lambda p: math.hypot(p[0] - q[0], p[1] - q[1]))
        grow = b.radius(True) - b.radius(False)
        if grow:
            ux, uy = b.p0[0] - b.center[0], b.p0[1] - b.center[1]
            length = math.hypot(ux, uy)
            best = (best[0] + grow * ux / length, best[1] + grow * uy / length)
        return best

    # -------------------------------------------------------------- writing
    def flush(self) -> None:
        """Run the held move to its offset end (M0, M1, G40, the program's end)."""
        held = self.held
        if held is None:
            return
        self._write_cut(held, self._offset_point(held, True), check=False)
        self.held = None

    def _write_cut(self, cut: _Cut, end2: Point, check: bool = True) -> None:
        """Write held move ``cut`` from the tool's position to ``end2`` (in the plane),
        refused (``check``) if it would have to run backwards to get there."""
        if check and not self._reaches(cut, end2):
            raise LineError(f"{_KIND_NAME[cut.kind]} in concave corner cannot be reached by "
                            "the tool without gouging", 1)
        target = list(cut.end)
        target[self.a1], target[self.a2] = end2
        center: Vec3 | None = None
        if cut.center is not None:
            c = self._arc_center(cut, end2)
            full = [0.0, 0.0, 0.0]
            full[self.a1], full[self.a2] = c
            full[self.normal] = self.tool_pos[self.normal]
            center = (full[0], full[1], full[2])
        self._write(cut.kind, target, cut.line, cut.feed, center, cut.turns, 0.0, cut.state)
        for kind, end, line, feed, dwell, state in cut.queued:
            after = list(self.tool_pos)
            after[self.normal] = end[self.normal]
            self._write(kind, after, line, feed, None, 1, dwell, state)

    def _arc_center(self, cut: _Cut, end2: Point) -> Point:
        """The centre of a held arc: its own, or for an arc that starts off its offset curve
        the point on the line from its centre to ``end2`` as far from the start as from
        ``end2``."""
        assert cut.center is not None
        if not cut.fresh:
            return cut.center
        s = (self.tool_pos[self.a1], self.tool_pos[self.a2])
        ux, uy = cut.center[0] - end2[0], cut.center[1] - end2[1]
        length = math.hypot(ux, uy)
        wx, wy = end2[0] - s[0], end2[1] - s[1]
        along = (wx * ux + wy * uy) / length if length else 0.0
        if length == 0.0 or abs(along) < 1e-12:
            return cut.center
        t = -(wx * wx + wy * wy) / (2.0 * along)
        return (end2[0] + t * ux / length, end2[1] + t * uy / length)

    def _write(self, kind: MoveKind, end: list[float], line: int, feed: float | None,
               center: Vec3 | None, turns: int, dwell: float, state: MoveState) -> None:
        end_tuple = (end[0], end[1], end[2])
        self.table.set_state(state)
        self.table.append(kind, end_tuple, line, feed, center, turns, dwell)
        self.tool_pos = [end_tuple[0], end_tuple[1], end_tuple[2]]


def _signed(angle: float) -> float:
    """An angle of 0 to 2 pi as -pi to pi."""
    return angle - 2.0 * math.pi if angle > math.pi else angle


def _sweep(c: Point, p: Point, q: Point, ccw: bool) -> float:
    """Angle (0 to 2 pi) from ``p`` to ``q`` about ``c`` in the arc's direction."""
    a0 = math.atan2(p[1] - c[1], p[0] - c[0])
    a1 = math.atan2(q[1] - c[1], q[0] - c[0])
    sweep = (a1 - a0) if ccw else (a0 - a1)
    return sweep % (2.0 * math.pi)


def _reversal_turn(a: _Cut, b: _Cut) -> float:
    """Which way a path that goes straight back turns (> 0: left): as the tangents just
    before and after the corner turn, that is by the arcs' curvature (1/R each; a CCW arc
    before the corner or after it makes it a right turn). Two lines: a left turn."""
    turn = 0.0
    for cut in (a, b):
        if cut.center is not None:
            turn += (-1.0 if cut.kind == "arc_ccw" else 1.0) / cut.radius()
    return turn if turn != 0.0 else 1.0


def _line_circle(p: Point, d: Point, c: Point, r: float) -> list[Point]:
    fx, fy = p[0] - c[0], p[1] - c[1]
    b = fx * d[0] + fy * d[1]
    disc = b * b - (fx * fx + fy * fy - r * r)
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    return [(p[0] + t * d[0], p[1] + t * d[1]) for t in (-b - root, -b + root)]


def _circle_circle(c1: Point, r1: float, c2: Point, r2: float) -> list[Point]:
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    dist = math.hypot(dx, dy)
    if dist == 0.0 or dist > r1 + r2 or dist < abs(r1 - r2):
        return []
    a = (r1 * r1 - r2 * r2 + dist * dist) / (2.0 * dist)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    mx, my = c1[0] + a * dx / dist, c1[1] + a * dy / dist
    return [(mx - h * dy / dist, my + h * dx / dist), (mx + h * dy / dist, my - h * dx / dist)]
