"""Speed limits per segment, junction speeds, look-ahead, and profile timing.

Every segment moves along its path with a 1-D profile in the path parameter s:
accelerate from the entry speed v_e to the cruise speed v_c, cruise,
decelerate to the exit speed v_x. Without a jerk limit the ramps are at ±A
(the seed's trapezoid); with ``max_jerk_m_per_s3 > 0`` they are jerk-limited
S-curves (``scurve``: seven phases, zero acceleration at every junction). The
axis limits enter through the path limits V (speed), A (acceleration) and J
(jerk) of each segment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from minimill.planner import scurve
from minimill.planner.geometry import KIND_DWELL, KIND_LINE, Geometry, arc_local
from minimill.planner.limits import PlannerLimits

#: Share of an axis's acceleration that an arc may spend on centripetal
#: acceleration (LinuxCNC's tp uses the same √3/2: at least half is left for the
#: tangential acceleration, since (1/2)² + (√3/2)² = 1).
CENTRIPETAL_SHARE = math.sqrt(3.0) / 2.0


@dataclass
class Profiles:
    """Per-segment trapezoids (one row per segment)."""

    v_cap: np.ndarray  # (n,) m/s, path speed limit V
    accel: np.ndarray  # (n,) m/s², path acceleration A (0 for dwells)
    v_entry: np.ndarray  # (n,) m/s
    v_cruise: np.ndarray  # (n,) m/s
    v_exit: np.ndarray  # (n,) m/s
    t_acc: np.ndarray  # (n,) s
    t_cruise: np.ndarray  # (n,) s
    t_dec: np.ndarray  # (n,) s
    d_acc: np.ndarray  # (n,) m, path length of the acceleration phase
    duration: np.ndarray  # (n,) s
    t_start: np.ndarray  # (n,) s
    t_end: np.ndarray  # (n,) s
    junction_limit: np.ndarray  # (n+1,) m/s: speed allowed at each junction before look-ahead
    #: (n,) m/s³ path jerk limit J (∞: none); None for trapezoids (no axis has a jerk limit).
    jerk: np.ndarray | None = None
    #: (n, 4) s: the S-curve ramps' jerk and constant-acceleration times
    #: (t_j up, t_a up, t_j down, t_a down); None for trapezoids (``phase_table``).
    ramps: np.ndarray | None = None


def speed_caps(geo: Geometry, lim: PlannerLimits) -> tuple[np.ndarray, np.ndarray]:
    """Path speed and acceleration limits (V, A) of every segment.

    Line with unit direction u: axis i moves at u_i·ṡ and accelerates at u_i·s̈,
    so V = min_i v_i/|u_i| (and the feed), A = min_i a_i/|u_i| (axes with u_i = 0
    do not limit). Rapids: the same without a feed: the axes' limits.

    Arc (module docstring of geometry): with k = r·|φ'| the in-plane share of the
    path speed (1 for a planar arc) and h' the normal share, the in-plane axes
    move at |v_a| ≤ k·ṡ, the normal axis at |h'|·ṡ. In-plane acceleration is the
    tangential k·s̈ plus the centripetal r·φ'²·ṡ² = (k·ṡ)²/r, at right angles, so
    each in-plane axis sees at most √((k s̈)² + (r φ'² ṡ²)²). Limit the centripetal
    part to CENTRIPETAL_SHARE·a_p (a_p the smaller in-plane axis limit):
    ṡ ≤ √(share·a_p·r)/k; then with c = r·φ'²·V² the centripetal acceleration at
    the cap, the tangential budget is A = √(a_p² − c²)/k, which keeps every
    in-plane axis within a_p at any ṡ ≤ V. The normal axis adds A ≤ a_n/|h'|.
    """
    n = len(geo)
    v_cap = np.zeros(n)
    accel = np.zeros(n)
    vmax, amax = lim.max_velocity, lim.max_acceleration
    lines = np.flatnonzero(geo.kind == KIND_LINE)
    with np.errstate(divide="ignore"):
        if len(lines):
            v_l = geo.feed[lines]
            a_l = np.full(len(lines), math.inf)
            for i in range(3):  # column by column: fast on (n, 3)
                au = np.abs(geo.u[lines, i])
                np.minimum(v_l, vmax[i] / au, out=v_l)
                np.minimum(a_l, amax[i] / au, out=a_l)
            v_cap[lines] = v_l
            accel[lines] = a_l
        arcs = geo.arcs
        if len(arcs):
            v_loc, a_loc = vmax[arcs.perm], amax[arcs.perm]
            v_p = np.minimum(v_loc[:, 0], v_loc[:, 1])
            a_p = np.minimum(a_loc[:, 0], a_loc[:, 1])
            r = arcs.r_max
            k = r * np.abs(arcs.dphi)
            hn = np.abs(arcs.dh)
            v = np.minimum.reduce([v_p / k, v_loc[:, 2] / hn, geo.feed[arcs.seg],
                                   np.sqrt(CENTRIPETAL_SHARE * a_p * r) / k])
            c = r * arcs.dphi**2 * v**2
            a = np.minimum(np.sqrt(np.maximum(a_p**2 - c**2, 0.0)) / k, a_loc[:, 2] / hn)
            v_cap[arcs.seg] = v
            accel[arcs.seg] = a
    return v_cap, accel


def junction_limits(geo: Geometry, lim: PlannerLimits, v_cap: np.ndarray,
                    accel: np.ndarray) -> np.ndarray:
    """Largest speed at each junction (n+1 entries: program start, between, end).

    Zero at the program's start and end, around dwells and after a G61 move.
    Otherwise the minimum of both segments' V and of two corner limits:

    Velocity jump. The path stays exact (no corner rounding), so passing a corner
    with unit tangents u1 → u2 at speed v changes every axis's velocity by
    v·|u2_i − u1_i| from one servo tick to the next. Allow at most what the axis
    can do in one servo period: v·|u2_i − u1_i| ≤ a_i·Ts, i.e.
    v ≤ min_i a_i·Ts/|u2_i − u1_i|. Tangent junctions (line into a tangent arc,
    collinear lines) pass at full speed; a 90° corner at a_i·Ts.

    Junction deviation (grbl's planner.c, with the G64 P tolerance, or
    planner.blend_tolerance_m, as the deviation δ). With cos θ = −u1·u2 (θ the
    angle between the incoming reversed and the outgoing direction), the circle
    tangent to both legs whose closest point lies δ from the corner has radius
    R = δ·sin(θ/2)/(1 − sin(θ/2)); taking the corner at the speed of that circle at
    acceleration A (the smaller of both segments') gives v² = A·R. A reversal
    (θ → 0) gives v = 0: the corner the tolerance can't blend is an exact stop.
    """
    n = len(geo)
    out = np.zeros(n + 1)
    if n < 2:
        return out
    motion = geo.kind != KIND_DWELL
    ok = motion[:-1] & motion[1:] & ~geo.exact_stop[:-1]
    tan0, tan1 = geo.tangents()
    u1 = tan1[:-1]
    u2 = tan0[1:]
    ts = lim.servo_period_s
    with np.errstate(divide="ignore", invalid="ignore"):
        v_jump = np.full(n - 1, math.inf)
        dot = np.zeros(n - 1)
        for i in range(3):  # column by column: fast on (n, 3)
            np.minimum(v_jump, lim.max_acceleration[i] * ts / np.abs(u2[:, i] - u1[:, i]),
                       out=v_jump)
            dot += u1[:, i] * u2[:, i]
        tol = np.where(np.isnan(geo.blend_tol) | (geo.blend_tol <= 0), lim.blend_tolerance_m,
                       geo.blend_tol)
        tol = np.minimum(tol[:-1], tol[1:])
        cos_theta = np.clip(-dot, -1.0, 1.0)
        sin_half = np.sqrt(0.5 * (1.0 - cos_theta))
        a_j = np.minimum(accel[:-1], accel[1:])
        v2_dev = np.where(sin_half >= 1.0 - 1e-12, math.inf,
                          a_j * tol * sin_half / (1.0 - sin_half))
    v2 = np.minimum.reduce([v_jump**2, v2_dev, v_cap[:-1] ** 2, v_cap[1:] ** 2])
    out[1:-1] = np.sqrt(np.where(ok, v2, 0.0))
    return out


#: Block length of the vectorised look-ahead recurrence.
_BLOCK = 1024


def _backward(cap: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """w_i = min(cap_i, w_{i+1} + reach_i) for i = n−1 … 0, w_n = cap_n (squared speeds).

    Unrolled, w_i = min over k ≥ i of (cap_k + Σ_{m=i}^{k−1} reach_m). Within a
    block [lo, hi) with suffix sums S_i = Σ_{m=i}^{hi−1} reach_m this is
    w_i = S_i + min(min_{i ≤ k < hi}(cap_k − S_k), w_hi): a reversed cumulative
    minimum, vectorised; blocks are short so that S stays small and the rounding
    of the differences negligible (≈ 1e-16·S).
    """
    n = len(reach)
    w = np.empty(n + 1)
    w[n] = carry = cap[n]
    for hi in range(n, 0, -_BLOCK):
        lo = max(0, hi - _BLOCK)
        suffix = np.cumsum(reach[lo:hi][::-1])[::-1]
        best = np.minimum.accumulate((cap[lo:hi] - suffix)[::-1])[::-1]
        w[lo:hi] = suffix + np.minimum(best, carry)
        carry = w[lo]
    # w_i ≤ cap_i exactly (a stop stays a stop), and never negative.
    np.minimum(w, cap, out=w)
    np.maximum(w, 0.0, out=w)
    return w


def lookahead(junction: np.ndarray, accel: np.ndarray, length: np.ndarray,
              reach: np.ndarray | None = None) -> np.ndarray:
    """Planned junction speeds: backward then forward pass over squared speeds.

    With constant deceleration A over a segment of length L, a speed v at its
    start can fall to w at its end only if v² ≤ w² + 2·A·L (braking distance
    v²/2A). The backward pass, from the stop at the program end, caps every
    junction by what the rest allows braking from; the forward pass, from rest
    at the start, by what acceleration can reach: w² ≤ v² + 2·A·L (the same
    recurrence run on the reversed program). A jerk-limited plan passes its own
    ``reach`` (``scurve.lookahead_reach``) in place of 2·A·L.
    """
    cap = junction * junction
    cap[0] = cap[-1] = 0.0
    if reach is None:
        reach = 2.0 * accel * length
    w = _backward(cap, reach)
    w = _backward(w[::-1].copy(), reach[::-1].copy())[::-1]
    return np.sqrt(w)


def build_profiles(geo: Geometry, lim: PlannerLimits) -> Profiles:
    """Caps, junctions, look-ahead and the trapezoid (or S-curve) of every segment."""
    if (lim.max_jerk > 0).any():
        return build_scurve_profiles(geo, lim)
    v_cap, accel = speed_caps(geo, lim)
    junction = junction_limits(geo, lim, v_cap, accel)
    v_j = lookahead(junction, accel, geo.length)
    ve, vx = v_j[:-1], v_j[1:]
    motion = geo.kind != KIND_DWELL
    a = np.where(motion, accel, 1.0)  # placeholder on dwells, zeroed below
    length = geo.length
    # Peak speed of a triangle from v_e to v_x over L: the accelerating and the
    # decelerating phase meet at v_p with (v_p² − v_e²)/2A + (v_p² − v_x²)/2A = L,
    # so v_p² = A·L + (v_e² + v_x²)/2. Cruise at min(V, v_p). The look-ahead keeps
    # |v_e² − v_x²| ≤ 2AL, hence v_c ≥ max(v_e, v_x) up to rounding.
    v_peak = np.sqrt(a * length + 0.5 * (ve * ve + vx * vx))
    vc = np.maximum(np.minimum(v_cap, v_peak), np.maximum(ve, vx))
    # Trapezoid phases: each ramp takes t = Δv/A over d = (v_c² − v²)/2A; the cruise
    # covers the rest at v_c. From rest to rest this is the closed form
    # t = L/v_c + v_c/A (trapezoid) or t = 2·√(L/A) (triangle, v_c = √(A·L)).
    t_acc = (vc - ve) / a
    t_dec = (vc - vx) / a
    d_acc = (vc * vc - ve * ve) / (2.0 * a)
    d_dec = (vc * vc - vx * vx) / (2.0 * a)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cru = np.where(motion, np.maximum(length - d_acc - d_dec, 0.0) / vc, 0.0)
    for arr in (t_acc, t_dec, d_acc, ve, vx, vc):
        arr[~motion] = 0.0
    accel = np.where(motion, accel, 0.0)
    duration = np.where(motion, t_acc + t_cru + t_dec, geo.dwell)
    t_end = np.cumsum(duration)
    t_start = np.concatenate([[0.0], t_end[:-1]])
    return Profiles(v_cap=v_cap, accel=accel, v_entry=ve, v_cruise=vc, v_exit=vx,
                    t_acc=t_acc, t_cruise=t_cru, t_dec=t_dec, d_acc=d_acc,
                    duration=duration, t_start=t_start, t_end=t_end, junction_limit=junction)


def jerk_caps(geo: Geometry, lim: PlannerLimits, v_cap: np.ndarray,
              accel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Path limits (V, A, J) of every segment with the axes' jerk limits.

    An axis with ``max_jerk = 0`` has no jerk limit (j_i = ∞).

    Line with unit direction u: axis i's jerk is u_i·s⃛, so J = min_i j_i/|u_i|.

    Arc (notation of ``speed_caps``; w = k·ṡ the in-plane speed). Differentiating
    a = p''·ṡ² + p'·s̈ once more, the jerk is p'''·ṡ³ + 3·p''·ṡ·s̈ + p'·s⃛ with
    p''' = −3r'φ'²·e_r − rφ'³·e_φ. In the plane that is a tangential part
    k·s⃛ − rφ'³ṡ³ (the centripetal acceleration turning with the tangent,
    w³/r² at constant speed) and a radial part −3rφ'²·ṡ·s̈ (the centripetal
    acceleration growing with the speed), at right angles; each in-plane axis
    sees at most their magnitude. Budget j_p (the smaller in-plane jerk limit):
    the centripetal jerk c_j = w³/r² ≤ j_p/2 caps the speed,
    V ≤ (j_p·r²/2)^(1/3)/k; the radial part R = 3rφ'²·V·A ≤ j_p/2 caps the
    acceleration, A ≤ j_p/(6rφ'²V); the tangential jerk takes the rest,
    J = (√(j_p² − R²) − c_j)/k ≥ 0.37·j_p/k, so that √((kJ + c_j)² + R²) ≤ j_p
    at any ṡ ≤ V, |s̈| ≤ A. The spiral terms in r' (the start/end radius
    mismatch the interpreter tolerates) enter |p''| and |p'''| as bounds:
    rφ'² + 2|r'φ'| and rφ'³ + 3|r'|φ'². The normal axis adds J ≤ j_n/|h'|.
    """
    n = len(geo)
    jmax = np.where(lim.max_jerk > 0, lim.max_jerk, math.inf)
    jerk = np.full(n, math.inf)
    v_cap = v_cap.copy()
    accel = accel.copy()
    lines = np.flatnonzero(geo.kind == KIND_LINE)
    with np.errstate(divide="ignore", invalid="ignore"):
        if len(lines):
            j_l = np.full(len(lines), math.inf)
            for i in range(3):
                np.minimum(j_l, jmax[i] / np.abs(geo.u[lines, i]), out=j_l)
            jerk[lines] = j_l
        arcs = geo.arcs
        if len(arcs):
            j_loc = jmax[arcs.perm]
            j_p = np.minimum(j_loc[:, 0], j_loc[:, 1])
            r = arcs.r_max
            ph = np.abs(arcs.dphi)
            k = r * ph
            hn = np.abs(arcs.dh)
            dr = np.abs(arcs.dr)
            p2 = r * ph**2 + 2.0 * dr * ph  # bound of |p''| in the plane
            p3 = r * ph**3 + 3.0 * dr * ph**2  # bound of |p'''|
            seg = arcs.seg
            v = np.minimum(v_cap[seg], np.cbrt(0.5 * j_p / p3))
            a = np.minimum(accel[seg], 0.5 * j_p / (3.0 * p2 * v))
            c_j = p3 * v**3
            rad = 3.0 * p2 * v * a
            j_in = np.where(np.isfinite(j_p),
                            (np.sqrt(np.maximum(j_p**2 - rad**2, 0.0)) - c_j) / k, math.inf)
            v_cap[seg] = v
            accel[seg] = a
            jerk[seg] = np.minimum(j_in, j_loc[:, 2] / hn)
    return v_cap, accel, jerk


def curvature_step_limits(geo: Geometry, lim: PlannerLimits) -> np.ndarray:
    """Largest speed at each junction allowed by the step of curvature (n+1 entries).

    The acceleration along the path is zero at every junction of an S-curve,
    but the centripetal part p''·v² is not: a line into an arc (or an arc into
    one of another radius) steps every axis's acceleration by v²·|Δp''_i| from
    one servo tick to the next. In the spirit of the velocity-jump rule of
    ``junction_limits`` allow at most what the axis's jerk gives in one servo
    period: v²·|Δp''_i| ≤ j_i·Ts. Axes without a jerk limit do not limit.
    """
    n = len(geo)
    out = np.full(n + 1, math.inf)
    if n < 2 or len(geo.arcs) == 0:
        return out
    arcs = geo.arcs
    rows = np.arange(len(arcs))
    ones, zeros = np.ones(len(arcs)), np.zeros(len(arcs))
    _, _, a0 = arc_local(arcs, rows, zeros, ones, zeros)
    _, _, a1 = arc_local(arcs, rows, arcs.length, ones, zeros)
    assert a0 is not None and a1 is not None
    # Only the junctions next to an arc see a step: junction j joins segments
    # j − 1 and j; p'' is 0 on lines and dwells.
    junc = np.unique(np.concatenate([arcs.seg, arcs.seg + 1]))
    junc = junc[(junc >= 1) & (junc <= n - 1)]
    before = np.zeros((len(junc), 3))  # p'' at the end of segment j − 1
    after = np.zeros((len(junc), 3))  # p'' at the start of segment j
    pos = np.searchsorted(junc, arcs.seg + 1)
    hit = (pos < len(junc)) & (junc[np.minimum(pos, len(junc) - 1)] == arcs.seg + 1)
    before[pos[hit]] = a1[hit]
    pos = np.searchsorted(junc, arcs.seg)
    hit = (pos < len(junc)) & (junc[np.minimum(pos, len(junc) - 1)] == arcs.seg)
    after[pos[hit]] = a0[hit]
    step = np.abs(after - before)
    ts = lim.servo_period_s
    with np.errstate(divide="ignore", invalid="ignore"):
        v2 = np.full(len(junc), math.inf)
        for i in range(3):
            if lim.max_jerk[i] > 0:
                np.minimum(v2, lim.max_jerk[i] * ts / step[:, i], out=v2)
    out[junc] = np.sqrt(v2)
    return out


def build_scurve_profiles(geo: Geometry, lim: PlannerLimits) -> Profiles:
    """The jerk-limited plan: caps, junctions, look-ahead, seven phases per segment."""
    v_cap, accel = speed_caps(geo, lim)
    v_cap, accel, jerk = jerk_caps(geo, lim, v_cap, accel)
    junction = np.minimum(junction_limits(geo, lim, v_cap, accel),
                          curvature_step_limits(geo, lim))
    motion = geo.kind != KIND_DWELL
    a = np.where(motion, accel, 1.0)  # placeholder on dwells, zeroed below
    j = np.where(motion, jerk, math.inf)
    length = geo.length
    reach = scurve.lookahead_reach(a, j, length, np.minimum(
        v_cap, np.maximum(junction[:-1], junction[1:])))
    reach[~motion] = 0.0
    v_j = lookahead(junction, accel, length, reach)
    ve, vx = v_j[:-1].copy(), v_j[1:].copy()
    ve[~motion] = 0.0
    vx[~motion] = 0.0
    vc = scurve.solve_peak(ve, vx, np.maximum(v_cap, np.maximum(ve, vx)), a, j, length)
    vc = np.maximum(vc, np.maximum(ve, vx))
    tj1, ta1, _ = scurve.ramp_shape(vc - ve, a, j)
    tj2, ta2, _ = scurve.ramp_shape(vc - vx, a, j)
    t_acc = 2.0 * tj1 + ta1
    t_dec = 2.0 * tj2 + ta2
    d_acc = 0.5 * (ve + vc) * t_acc
    d_dec = 0.5 * (vc + vx) * t_dec
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cru = np.where(motion & (vc > 0), np.maximum(length - d_acc - d_dec, 0.0) / vc, 0.0)
    for arr in (t_acc, t_dec, d_acc, d_dec, vc, tj1, ta1, tj2, ta2):
        arr[~motion] = 0.0
    t_cru[~motion] = geo.dwell[~motion]
    duration = t_acc + t_cru + t_dec
    t_end = np.cumsum(duration)
    t_start = np.concatenate([[0.0], t_end[:-1]])

    return Profiles(v_cap=v_cap, accel=np.where(motion, accel, 0.0), v_entry=ve, v_cruise=vc,
                    v_exit=vx, t_acc=t_acc, t_cruise=t_cru, t_dec=t_dec, d_acc=d_acc,
                    duration=duration, t_start=t_start, t_end=t_end, junction_limit=junction,
                    jerk=np.where(motion, jerk, 0.0),
                    ramps=np.stack([tj1, ta1, tj2, ta2], axis=1))


def phase_table(pr: Profiles, length: np.ndarray, lo: int,
                hi: int) -> tuple[np.ndarray, np.ndarray]:
    """The seven S-curve phases of segments ``lo ≤ i < hi``: (start times, table).

    Returns ``start`` (7m,) s and ``table`` (7m, 5): duration, s, ṡ, s̈ at the
    phase's start and its constant jerk s⃛ (segment lo + k: rows 7k … 7k + 6;
    phases: jerk +J, 0, −J, cruise, −J, 0, +J). The ramp up is integrated from
    (0, v_e, 0); the cruise starts at (d_acc, v_c, 0) and the ramp down at
    (L − d_dec, v_c, 0) with d_dec = (v_c + v_x)/2 · t_dec, so the segment ends
    at s = L up to rounding. A dwell is one "cruise" phase at ṡ = 0.
    """
    assert pr.jerk is not None and pr.ramps is not None
    sl = slice(lo, hi)
    m = hi - lo
    tj1, ta1, tj2, ta2 = pr.ramps[sl].T
    ve, vc, vx = pr.v_entry[sl], pr.v_cruise[sl], pr.v_exit[sl]
    jj = np.where(np.isfinite(pr.jerk[sl]), pr.jerk[sl], 0.0)
    table = np.zeros((m, 7, 5))
    dur = table[:, :, 0]
    dur[:, 0] = dur[:, 2] = tj1
    dur[:, 1] = ta1
    dur[:, 3] = pr.t_cruise[sl]
    dur[:, 4] = dur[:, 6] = tj2
    dur[:, 5] = ta2
    table[:, 0, 4] = table[:, 6, 4] = jj
    table[:, 2, 4] = table[:, 4, 4] = -jj
    table[:, 0, 2] = ve
    table[:, 3, 1] = pr.d_acc[sl]
    table[:, 3, 2] = table[:, 4, 2] = vc
    moving = vc > 0
    table[:, 4, 1] = np.where(moving, length[sl] - 0.5 * (vc + vx) * pr.t_dec[sl], 0.0)
    # The acceleration reached by each ramp: A when it has a constant phase, else
    # J·t_j (set, not integrated, so that J = ∞, t_j = 0 gives the trapezoid's ±A).
    acc = pr.accel[sl]
    table[:, 1, 3] = table[:, 2, 3] = np.where(ta1 > 0, acc, jj * tj1)
    table[:, 5, 3] = table[:, 6, 3] = -np.where(ta2 > 0, acc, jj * tj2)
    for p in (1, 2, 5, 6):
        s0, v0, a0, jp = (table[:, p - 1, c] for c in (1, 2, 3, 4))
        dt = dur[:, p - 1]
        table[:, p, 1] = s0 + dt * (v0 + dt * (0.5 * a0 + dt * jp / 6.0))
        table[:, p, 2] = v0 + dt * (a0 + 0.5 * dt * jp)
    start = (pr.t_start[sl, None] + np.cumsum(dur, axis=1) - dur).reshape(7 * m)
    return start, table.reshape(7 * m, 5)
