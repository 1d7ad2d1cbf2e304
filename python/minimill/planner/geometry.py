"""Move geometry: the program's moves as arrays (SI), arcs resolved, soft limits, path.

Every kept move becomes one *segment* of the plan, described by columns of numpy
arrays (one row per segment) so that the look-ahead and the sampler work on whole
programs at once. Zero-length lines and zero-time dwells are dropped (they take
no time and have no direction); a zero-time dwell still stops the tool (an exact
stop at the end of the move before it, as LinuxCNC stops for any dwell).

Arc parametrisation (all arcs, planar or helical, single or multi-turn). In the
arc plane's right-handed coordinates (a, b) with normal n (G17: X Y Z, G18: Z X Y,
G19: Y Z X, so that "counter-clockwise" is a positive angle about +n, as in
LinuxCNC), a point at path parameter s ∈ [0, L] is

    p(s) = c + r(s)·e_r(φ(s)) + h(s)·n,   e_r = (cos φ, sin φ),  e_φ = (−sin φ, cos φ)
    φ(s) = φ0 + φ'·s,   r(s) = r0 + r'·s,   h(s) = h0 + h'·s

with φ' = θ/L (θ the signed sweep incl. extra turns), r' = (r1 − r0)/L (the tiny
start/end radius mismatch the interpreter tolerates is spread linearly, like
LinuxCNC's spiral arcs, so the end point is hit exactly), h' = Δh/L and
L = √((r̄θ)² + Δh²) the helix length (r̄ the mean radius). Then |dp/ds| = 1 for a
true circle/helix and

    dp/ds   = r'·e_r + r·φ'·e_φ + h'·n
    d²p/ds² = 2·r'·φ'·e_φ − r·φ'²·e_r
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from minimill.planner.limits import AXES, PlanError, PlannerLimits
from minimill.program import ArcData, MoveColumns, MoveError, Program

KIND_LINE = 0
KIND_ARC = 1
KIND_DWELL = 2

#: Consecutive moves whose start and end differ by more than this are refused.
_CONTINUITY_M = 1.0e-9
#: Soft-limit slack: a path may touch the limits up to rounding.
_SOFT_LIMIT_SLACK_M = 1.0e-9
#: Radius mismatch accepted between an arc's start and end: LinuxCNC 2.9's rule
#: (``interp_internal.hh``, ``arc_data_ijk``), which refuses an arc only when the
#: radii differ by more than the absolute spiral tolerance AND by more than
#: 0.1 % of the larger radius. The absolute tolerance is 2·√2 times the last
#: digit of a 3-decimal inch or 2-decimal mm program (an end point and a centre
#: each rounded by half a digit in both axes): 2·0.001·√2 in = 0.0718 mm in G20,
#: 2·0.01·√2 mm = 0.0283 mm in G21. The planner does not know the program's
#: units, so it takes the larger (inch) one; the interpreter enforces the rule
#: of the program's units. The mismatch is spread over the arc as a spiral, as
#: LinuxCNC's motion does, so the end point is still reached exactly.
_SPIRAL_ABS_M = 2.0 * 0.001 * math.sqrt(2.0) * 25.4e-3
_SPIRAL_REL = 1.0e-3


@dataclass
class Arcs:
    """The arc segments' parameters, one row per arc (module docstring)."""

    seg: np.ndarray  # (k,) int64: segment index of each arc (increasing)
    perm: np.ndarray  # (k, 3) intp: (a, b, n) axis indices
    center: np.ndarray  # (k, 2) m, centre in (a, b)
    r0: np.ndarray  # (k,) m
    dr: np.ndarray  # (k,) r' (dimensionless)
    phi0: np.ndarray  # (k,) rad
    dphi: np.ndarray  # (k,) φ' rad/m
    h0: np.ndarray  # (k,) m
    dh: np.ndarray  # (k,) h' (dimensionless)
    r_max: np.ndarray  # (k,) m
    length: np.ndarray  # (k,) m

    def __len__(self) -> int:
        return len(self.seg)

    def rows(self, seg: np.ndarray) -> np.ndarray:
        """Arc rows of segment indices ``seg`` (which must be arcs)."""
        return np.searchsorted(self.seg, seg)


@dataclass
class Geometry:
    """The kept segments of a program, one row each (SI units)."""

    move_index: np.ndarray  # (n,) int32: index in program.moves
    line: np.ndarray  # (n,) int32
    kind: np.ndarray  # (n,) int8: KIND_LINE / KIND_ARC / KIND_DWELL
    p0: np.ndarray  # (n, 3) m, start
    p1: np.ndarray  # (n, 3) m, end
    length: np.ndarray  # (n,) m, path length (0 for dwells)
    feed: np.ndarray  # (n,) m/s programmed path speed (inf for rapids, 0 for dwells)
    dwell: np.ndarray  # (n,) s
    exact_stop: np.ndarray  # (n,) bool: G61, stop at the end of this segment
    blend_tol: np.ndarray  # (n,) m, G64 P (nan: not given)
    u: np.ndarray  # (n, 3) unit direction of lines (0 elsewhere)
    arcs: Arcs
    home: np.ndarray  # (3,) m: where the program starts

    def __len__(self) -> int:
        return len(self.kind)

    def tangents(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangents (n, 3) at the start and at the end of every segment."""
        t0 = self.u.copy()
        t1 = self.u.copy()
        a = self.arcs
        if len(a):
            rows = np.arange(len(a))
            t0[a.seg] = arc_tangent(a, rows, np.zeros(len(a)))
            t1[a.seg] = arc_tangent(a, rows, a.length)
        return t0, t1


def move_count(program: Program) -> int:
    """``len(program.moves)``, without building the moves of a table-backed program."""
    return program.move_count()


def move_columns(program: Program) -> MoveColumns:
    """The program's moves as columns (`Program.columns`), malformed moves as `PlanError`."""
    try:
        cols = program.columns()
    except MoveError as error:
        raise PlanError(error.line, error.message) from None
    arc_data = cols.arc_data

    def checked_arc_data(rows: np.ndarray) -> ArcData:
        try:
            return arc_data(rows)
        except MoveError as error:
            raise PlanError(error.line, error.message) from None

    cols.arc_data = checked_arc_data
    return cols


def build_geometry(program: Program, limits: PlannerLimits) -> Geometry:
    """Validate the moves and resolve them into segments (lines, arcs, dwells)."""
    cols = move_columns(program)
    n_all = len(cols)
    code, start, end, line_all = cols.code, cols.start, cols.end, cols.line

    def first_line(mask: np.ndarray) -> int:
        return int(line_all[int(np.flatnonzero(mask)[0])])

    # (Column-wise arithmetic: reductions along the short axis of (n, 3) are slow.)
    d = end - start
    seg_len = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    bad = ~(np.isfinite(seg_len) & np.isfinite(start[:, 0] + start[:, 1] + start[:, 2]))
    if bad.any():
        raise PlanError(first_line(bad), "non-finite coordinate in the move")
    if n_all > 1:
        g = start[1:] - end[:-1]
        gap = (g[:, 0] * g[:, 0] + g[:, 1] * g[:, 1] + g[:, 2] * g[:, 2]) > _CONTINUITY_M**2
        if gap.any():
            i = int(np.flatnonzero(gap)[0]) + 1
            raise PlanError(int(line_all[i]), "the move does not start where the previous one "
                            f"ended ({_mm(start[i])} vs {_mm(end[i - 1])} mm)")
        del g, gap
    del d

    is_dwell = code == 4
    is_arc = (code == 2) | (code == 3)
    feed = cols.feed
    bad = ((code == 1) | is_arc) & ~(np.isfinite(feed) & (feed > 0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        f = cols.feed_of(i)
        what = "no feed rate" if f is None else f"feed rate F{f:g} mm/min"
        raise PlanError(int(line_all[i]), f"{what} on a feed move: the feed must be > 0")
    feed *= 1.0 / 60000.0
    feed[code == 0] = math.inf
    feed[is_dwell] = 0.0
    dwell = np.zeros(n_all)
    if is_dwell.any():
        di = np.flatnonzero(is_dwell)
        dwell[di] = cols.dwell_s(di)
        bad = ~(np.isfinite(dwell) & (dwell >= 0))
        if bad.any():
            raise PlanError(first_line(bad),
                            f"dwell time must be >= 0 s, got {dwell[bad][0]:g}")
    blend = cols.blend
    exact = cols.exact

    # Zero-length lines and zero-time dwells take no time: drop them.
    keep = np.where(is_dwell, dwell > 0, is_arc | (seg_len > 1e-12))
    # A dwell stops the tool even for no time: LinuxCNC's task waits for motion (and
    # IO) to finish before it starts any delay (emctaskmain.cc, the preconditions of
    # EMC_TRAJ_DELAY), so G64 blends nothing across `G4 P0` (pcb2gcode writes it for
    # exactly that: "G64 should not smooth over this point"). The dropped dwell leaves
    # an exact stop at the end of the last segment kept before it.
    zero_dwell = np.flatnonzero(is_dwell & ~keep)
    if len(zero_dwell):
        last_kept = np.maximum.accumulate(np.where(keep, np.arange(n_all), -1))[zero_dwell]
        exact = exact.copy()
        exact[last_kept[last_kept >= 0]] = True
    if keep.all():
        idx = np.arange(n_all, dtype=np.int32)
    else:
        sel = np.flatnonzero(keep)
        idx = sel.astype(np.int32)
        code, start, end, seg_len, line_all = (code[sel], start[sel], end[sel], seg_len[sel],
                                               line_all[sel])
        feed, dwell, exact, blend = feed[sel], dwell[sel], exact[sel], blend[sel]
    n = len(idx)
    kind = np.full(n, KIND_LINE, dtype=np.int8)
    arc_seg = np.flatnonzero((code == 2) | (code == 3))
    kind[arc_seg] = KIND_ARC
    kind[code == 4] = KIND_DWELL
    length = seg_len
    length[kind != KIND_LINE] = 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (end - start) / length[:, None]
    u[kind != KIND_LINE] = 0.0

    arcs = _resolve_arcs(line_all[arc_seg], cols.arc_data(idx[arc_seg]), arc_seg, start[arc_seg],
                         end[arc_seg], ccw=code[arc_seg] == 3)
    length[arc_seg] = arcs.length
    if n:
        home = start[0].copy()
    else:
        home = cols.start[0].copy() if n_all else np.zeros(3)
    geo = Geometry(move_index=idx, line=line_all, kind=kind, p0=start, p1=end, length=length,
                   feed=feed, dwell=dwell, exact_stop=exact, blend_tol=blend, u=u, arcs=arcs,
                   home=home)
    check_soft_limits(geo, limits)
    return geo


def _mm(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v * 1e3:.4f}" for v in p) + ")"


def _resolve_arcs(lines: np.ndarray, data: ArcData, seg: np.ndarray, p0: np.ndarray,
                  p1: np.ndarray, ccw: np.ndarray) -> Arcs:
    perm, center3, turns, turns_given = data
    if not np.all(np.isfinite(center3)):
        raise PlanError(int(lines[int(np.flatnonzero(~np.isfinite(center3).all(1))[0])]),
                        "non-finite arc centre")
    if np.any((turns < 1) | (turns != np.round(turns))):
        i = int(np.flatnonzero((turns < 1) | (turns != np.round(turns)))[0])
        raise PlanError(int(lines[i]),
                        f"arc turns (P) must be a whole number >= 1, got {turns_given[i]}")

    def local(p: np.ndarray) -> np.ndarray:
        return np.take_along_axis(p, perm, axis=1)

    s_loc, e_loc, c_loc = local(p0), local(p1), local(center3)
    r0 = np.hypot(s_loc[:, 0] - c_loc[:, 0], s_loc[:, 1] - c_loc[:, 1])
    r1 = np.hypot(e_loc[:, 0] - c_loc[:, 0], e_loc[:, 1] - c_loc[:, 1])
    bad = (r0 <= 1e-9) | (r1 <= 1e-9)
    if bad.any():
        raise PlanError(int(lines[int(np.flatnonzero(bad)[0])]), "arc of zero radius")
    bad = ((np.abs(r1 - r0) > _SPIRAL_ABS_M)
           & (np.abs(r1 - r0) > _SPIRAL_REL * np.maximum(r0, r1)))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise PlanError(int(lines[i]), f"arc start and end radii differ: "
                        f"{r0[i] * 1e3:.4f} mm vs {r1[i] * 1e3:.4f} mm")
    phi0 = np.arctan2(s_loc[:, 1] - c_loc[:, 1], s_loc[:, 0] - c_loc[:, 0])
    phi1 = np.arctan2(e_loc[:, 1] - c_loc[:, 1], e_loc[:, 0] - c_loc[:, 0])
    # Sweep: the angle from start to end in the arc's direction, in (0, 2π]; an end
    # that coincides with the start is a full circle (LinuxCNC's rule); each extra
    # turn (P) adds 2π.
    two_pi = 2.0 * math.pi
    sweep = np.where(ccw, np.mod(phi1 - phi0, two_pi), np.mod(phi0 - phi1, two_pi))
    sweep = np.where(sweep <= 1e-12, two_pi, sweep) + two_pi * (turns - 1)
    theta = np.where(ccw, sweep, -sweep)
    h0 = s_loc[:, 2]
    dh_total = e_loc[:, 2] - s_loc[:, 2]
    r_mean = 0.5 * (r0 + r1)
    length = np.sqrt((r_mean * sweep) ** 2 + dh_total**2)

    return Arcs(seg=seg, perm=perm, center=c_loc[:, :2].copy(), r0=r0, dr=(r1 - r0) / length,
                phi0=phi0, dphi=theta / length, h0=h0, dh=dh_total / length,
                r_max=np.maximum(r0, r1), length=length)


def arc_local(arcs: Arcs, rows: np.ndarray, s: np.ndarray, sd: np.ndarray | None = None,
              sdd: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Position (and velocity, acceleration given ṡ, s̈) on arcs, in global axes.

    ``rows`` are arc rows (``Arcs.rows``), ``s`` the path parameters, one per entry.
    """
    phi = arcs.phi0[rows] + arcs.dphi[rows] * s
    r = arcs.r0[rows] + arcs.dr[rows] * s
    c, sn = np.cos(phi), np.sin(phi)
    m = len(rows)
    loc = np.empty((m, 3))
    loc[:, 0] = arcs.center[rows, 0] + r * c
    loc[:, 1] = arcs.center[rows, 1] + r * sn
    loc[:, 2] = arcs.h0[rows] + arcs.dh[rows] * s
    idx = np.arange(m)[:, None]
    cols = arcs.perm[rows]
    pos = np.empty((m, 3))
    pos[idx, cols] = loc
    if sd is None or sdd is None:
        return pos, None, None
    dr, dphi = arcs.dr[rows], arcs.dphi[rows]
    # dp/ds and d²p/ds² from the module docstring.
    d1 = np.empty((m, 3))
    d1[:, 0] = dr * c - r * dphi * sn
    d1[:, 1] = dr * sn + r * dphi * c
    d1[:, 2] = arcs.dh[rows]
    d2 = np.empty((m, 3))
    d2[:, 0] = -2.0 * dr * dphi * sn - r * dphi**2 * c
    d2[:, 1] = 2.0 * dr * dphi * c - r * dphi**2 * sn
    d2[:, 2] = 0.0
    vel = np.empty((m, 3))
    acc = np.empty((m, 3))
    vel[idx, cols] = d1 * sd[:, None]
    acc[idx, cols] = d1 * sdd[:, None] + d2 * (sd * sd)[:, None]
    return pos, vel, acc


def arc_tangent(arcs: Arcs, rows: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Unit tangent dp/ds / |dp/ds| of arc ``rows`` at path parameters ``s``."""
    _, d1, _ = arc_local(arcs, rows, s, np.ones(len(rows)), np.zeros(len(rows)))
    assert d1 is not None
    return d1 / np.linalg.norm(d1, axis=1)[:, None]


def check_soft_limits(geo: Geometry, limits: PlannerLimits) -> None:
    """Refuse a path that leaves the soft limits [min, max] of any axis (machine
    coordinates; arcs on their true extent).

    Lines are convex: their end points bound them. An arc's in-plane coordinates
    reach their extremes at φ = 0, π/2, π, 3π/2 (a = c_a ± r, b = c_b ± r) when the
    sweep passes those angles; the normal coordinate is linear in s. The radius
    used there is the larger of the start and end radii (the spiral's bound).
    """
    lo_m = limits.min_position - _SOFT_LIMIT_SLACK_M
    hi_m = limits.max_position + _SOFT_LIMIT_SLACK_M
    # End points (the start of segment i is the end of i-1, and the home).
    out = (geo.p1 < lo_m) | (geo.p1 > hi_m)
    value = geo.p1.copy()
    if len(geo):
        out_home = (geo.p0[0] < lo_m) | (geo.p0[0] > hi_m)
        out[0] |= out_home
        value[0] = np.where(out_home, geo.p0[0], geo.p1[0])
    arcs = geo.arcs
    if len(arcs):
        sweep = arcs.dphi * arcs.length
        full = np.abs(sweep) >= 2.0 * math.pi
        for k, psi in enumerate((0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)):
            # Is ψ inside the sweep? The angle travelled from φ0 to ψ in the arc's
            # direction, in [0, 2π), must not exceed |θ|.
            ahead = np.where(sweep > 0, np.mod(psi - arcs.phi0, 2 * math.pi),
                             np.mod(arcs.phi0 - psi, 2 * math.pi))
            ax = k % 2  # 0: a-axis (cos), 1: b-axis (sin)
            extreme = arcs.center[:, ax] + (1.0 if k < 2 else -1.0) * arcs.r_max
            col = arcs.perm[:, ax]
            hit = (full | (ahead <= np.abs(sweep))) & ((extreme < lo_m[col]) |
                                                        (extreme > hi_m[col]))
            out[arcs.seg[hit], col[hit]] = True
            value[arcs.seg[hit], col[hit]] = extreme[hit]
    bad = out.any(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        ax = int(np.flatnonzero(out[i])[0])
        what = "the arc reaches" if geo.kind[i] == KIND_ARC else "the move reaches"
        raise PlanError(int(geo.line[i]), f"soft limit: {what} {AXES[ax].upper()} = "
                        f"{value[i, ax] * 1e3:.4f} mm (machine coordinates), outside the "
                        f"travel [{limits.min_position[ax] * 1e3:g}, "
                        f"{limits.max_position[ax] * 1e3:g}] mm")


def build_path(geo: Geometry, arc_tolerance_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The programmed path as a polyline, and where each segment's chords start.

    Returns ``(path, base, chords)``: ``path`` (m, 3); segment ``i`` covers
    polyline segments ``base[i] .. base[i] + chords[i] - 1`` (lines: one chord,
    dwells: none).

    Chord count of an arc: a chord spanning Δφ deviates from the circle by the
    sagitta r·(1 − cos(Δφ/2)) (the helix's normal coordinate is linear in φ, so it
    adds nothing at the chord's midpoint); sagitta ≤ tol ⇔ Δφ ≤ 2·acos(1 − tol/r).
    At least 4 chords per full turn.
    """
    n = len(geo)
    chords = (geo.kind == KIND_LINE).astype(np.int64)
    arcs = geo.arcs
    if len(arcs):
        ratio = np.clip(1.0 - arc_tolerance_m / arcs.r_max, -1.0, 1.0)
        dphi_max = np.minimum(2.0 * np.arccos(ratio), 0.5 * math.pi)
        sweep = np.abs(arcs.dphi * arcs.length)
        chords[arcs.seg] = np.maximum(np.ceil(sweep / dphi_max - 1e-9), 1).astype(np.int64)
    base = np.zeros(n, dtype=np.int64)
    if n:
        np.cumsum(chords[:-1], out=base[1:])
    total = int(chords.sum())
    path = np.empty((total + 1, 3))
    path[0] = geo.p0[0] if n else geo.home
    # The point ending each segment's last chord is the segment's end point.
    moving = chords > 0
    path[(base + chords)[moving]] = geo.p1[moving]
    if len(arcs):
        k = chords[arcs.seg]
        inner = k - 1
        m = int(inner.sum())
        if m:
            rows = np.repeat(np.arange(len(arcs)), inner)
            first = np.repeat(np.cumsum(inner) - inner, inner)
            j = np.arange(m) - first + 1  # 1 .. k-1 within each arc
            s = arcs.length[rows] * j / k[rows]
            pts, _, _ = arc_local(arcs, rows, s)
            path[base[arcs.seg][rows] + j] = pts
    if total == 0:
        path = np.vstack([path, path[:1]])
    return path, base, chords
