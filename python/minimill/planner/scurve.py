"""Jerk-limited (S-curve) ramps and segment profiles, vectorised, in closed form.

A *ramp* changes the path speed monotonically from v0 to v1 (Δ = |v1 − v0|)
starting and ending at zero acceleration, with |s̈| ≤ A and |s⃛| ≤ J. The
time-optimal ramp is bang-bang in the jerk: +J for t_j, 0 for t_a (at the
acceleration A, if reached), −J for t_j. The speed gained is J·t_j² + A·t_a,
hence (with A²/J the Δ at which the acceleration just touches A):

    Δ ≥ A²/J:  t_j = A/J,      t_a = Δ/A − A/J,   T = Δ/A + A/J
    Δ < A²/J:  t_j = √(Δ/J),   t_a = 0,           T = 2·√(Δ/J)

The acceleration profile is symmetric about the ramp's midpoint, so the speed
is point-symmetric about it and the mean speed is (v0 + v1)/2: the ramp covers
d = (v0 + v1)/2 · T. With J = ∞ (no jerk limit) t_j = 0 and this is the
trapezoid's ramp.

A *segment* goes v_e → v_p → v_x (ramp up, cruise at v_p, ramp down) over its
length L: the seven phases of the S-curve (jerk +J, 0, −J, 0, −J, 0, +J). Given
that the monotone ramp v_e → v_x fits in L (the look-ahead guarantees it), the
fastest such profile is the one with the largest peak v_p ≤ V whose two ramps
fit: D(v_p) = d(v_e, v_p) + d(v_p, v_x) ≤ L, D increasing in v_p; the rest of L
is cruised at v_p. Each ramp is then time-optimal for its Δ, and a higher peak
is never slower, so the profile is the time-optimal one among those starting
and ending at zero acceleration (what Ruckig computes for the same boundary
states; the tests compare with it).

Solving D(v_p) = L. When both ramps reach A, T(Δ) = Δ/A + A/J in both and
D(v_p) = v_p²/A + (A/J)·v_p + (v_e + v_x)·A/(2J) − (v_e² + v_x²)/(2A): a quadratic
with the closed-form root

    v_p = (A/2)·(−A/J + √((A/J)² + 4·(L − c)/A)),  c = (v_e + v_x)A/(2J) − (v_e² + v_x²)/(2A)

valid when v_p ≥ max(v_e, v_x) + A²/J. Otherwise (a ramp that never reaches A:
short moves, the dense segments of CAM code) D mixes square roots of two
different speed differences and has no convenient closed form; it is solved
by an iteration on all those segments at once (``solve_peak``). Since
2√(Δ/J) ≤ Δ/A + A/J (AM–GM), the quadratic's root is a lower bound of the
true peak and the trapezoid's √(A·L + (v_e² + v_x²)/2) an upper bound: the
bracket. The iteration keeps the lower end feasible (D ≤ L) and returns it;
what is left of L (≤ 1e-12 relative) is cruised.
"""

from __future__ import annotations

import numpy as np

#: Iterations at most of the peak-speed solve (it converges in about six).
_MAX_ITER = 60


def ramp_shape(dv: np.ndarray, accel: np.ndarray,
               jerk: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_j, t_a, a_peak) of the time-optimal ramp by ``dv ≥ 0`` (module docstring)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tj_full = accel / jerk  # 0 when J = ∞
        tri = dv < accel * tj_full  # Δ < A²/J: the acceleration never reaches A
        tj = np.where(tri, np.sqrt(dv / jerk), tj_full)
        ta = np.where(tri, 0.0, dv / accel - tj_full)
        a_peak = np.where(tri, jerk * tj, accel)
    return tj, np.maximum(ta, 0.0), a_peak


def ramp_time(dv: np.ndarray, accel: np.ndarray, jerk: np.ndarray) -> np.ndarray:
    """Duration T of the time-optimal ramp by ``dv ≥ 0``."""
    tj, ta, _ = ramp_shape(dv, accel, jerk)
    return 2.0 * tj + ta


def ramp_dv_in_time(t: np.ndarray, accel: np.ndarray, jerk: np.ndarray) -> np.ndarray:
    """The largest speed change a ramp makes in time ``t`` (the inverse of ramp_time)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tj_full = accel / jerk
        return np.where(t >= 2.0 * tj_full, accel * (t - tj_full), 0.25 * jerk * t * t)


def lookahead_reach(accel: np.ndarray, jerk: np.ndarray, length: np.ndarray,
                    v_max: np.ndarray) -> np.ndarray:
    """Per-segment bound ρ such that |v_e² − v_x²| ≤ ρ guarantees the ramp fits.

    A ramp v → w (mean v̄ = (v + w)/2) fits in L iff T(|w − v|) ≤ L/v̄, i.e.
    |w − v| ≤ Δ*(L/v̄) with Δ* = ``ramp_dv_in_time``; in squared speeds
    |w² − v²| = 2·v̄·|w − v| ≤ h(v̄) := 2·v̄·Δ*(L/v̄). h is decreasing in v̄
    (trapezoid branch: 2AL − 2A²v̄/J; triangle branch: J·L²/(2v̄)), so with
    v̄ ≤ v_max (the larger junction speed allowed at either end of the
    segment) ρ = h(v_max) is a valid bound for every pair of speeds the
    look-ahead may choose, and the look-ahead keeps its trapezoid recurrence
    on squared speeds (profile.lookahead) with ρ in place of 2·A·L. With
    J = ∞ (or v_max = 0: both ends at rest) ρ = 2·A·L exactly.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        h = 2.0 * v_max * ramp_dv_in_time(length / v_max, accel, jerk)
    trap = 2.0 * accel * length
    return np.where(np.isfinite(jerk) & (v_max > 0), np.minimum(h, trap), trap)


def _peak_distance(vp: np.ndarray, ve: np.ndarray, vx: np.ndarray, accel: np.ndarray,
                   jerk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """D(v_p) and dD/dv_p (module docstring)."""
    out_d = np.zeros(len(vp))
    out_g = np.zeros(len(vp))
    for v0 in (ve, vx):
        dv = np.maximum(vp - v0, 0.0)
        tj, ta, _ = ramp_shape(dv, accel, jerk)
        t = 2.0 * tj + ta
        # dT/dΔ: 1/A on the trapezoid branch, 1/(J·t_j) = 1/√(JΔ) on the triangle one.
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(ta > 0, 1.0 / accel, 1.0 / (jerk * tj))
        out_d += 0.5 * (v0 + vp) * t
        out_g += 0.5 * t + 0.5 * (v0 + vp) * np.where(np.isfinite(dt), dt, 0.0)
    return out_d, out_g


def solve_peak(ve: np.ndarray, vx: np.ndarray, v_cap: np.ndarray, accel: np.ndarray,
               jerk: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Largest v_p ≤ V with D(v_p) ≤ L (module docstring), one per segment.

    Iteration. In y = √(v_p − v_hi) (v_hi = max(v_e, v_x)) D is convex and
    increasing: the ramp from v_hi contributes (2·v_hi + y²)·y/√J (or its
    trapezoid branch, linear in y²), the other ramp a product of positive
    increasing convex functions of y (T(c + y²) is √(c + y²)-like or linear in
    y²). So Newton's step from above (D > L) stays above the root, converging
    quadratically, and the secant between a point below and the point above
    lands below it (regula falsi from below): the bracket [y_lo, y_hi] shrinks
    from both sides until one end meets D = L within 1e-13·L (or the bracket
    is 1e-12 wide), and that end is returned (y_lo, always feasible, unless
    y_hi is the one within rounding of the root).
    """
    lo_v = np.maximum(ve, vx)
    d_cap, _ = _peak_distance(v_cap, ve, vx, accel, jerk)
    vp = v_cap.copy()
    need = np.flatnonzero(d_cap > length)
    if len(need) == 0:
        return vp
    e, x, a, j, ll = ve[need], vx[need], accel[need], jerk[need], length[need]
    with np.errstate(divide="ignore", invalid="ignore"):
        aj = np.where(np.isfinite(j), a / j, 0.0)
    c = (e + x) * 0.5 * aj - (e * e + x * x) / (2.0 * a)
    quad = 0.5 * a * (-aj + np.sqrt(aj * aj + 4.0 * np.maximum(ll - c, 0.0) / a))
    upper = np.minimum(np.sqrt(a * ll + 0.5 * (e * e + x * x)), v_cap[need])
    # The quadratic is exact when both ramps reach A.
    base = lo_v[need]
    exact = (quad >= base + a * aj) | ~np.isfinite(j)
    res = np.where(exact, np.minimum(quad, upper), base)
    idx = np.flatnonzero(~exact)
    if len(idx):
        e, x, a, j, ll, base = e[idx], x[idx], a[idx], j[idx], ll[idx], base[idx]
        y_hi = np.sqrt(np.maximum(upper[idx] - base, 0.0))
        y_lo = np.sqrt(np.maximum(np.minimum(quad[idx], upper[idx]) - base, 0.0))

        def f(y: np.ndarray, sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            d, g = _peak_distance(base[sel] + y * y, e[sel], x[sel], a[sel], j[sel])
            return d - ll[sel], 2.0 * y * g

        f_lo, _ = f(y_lo, np.arange(len(idx)))
        f_hi, g_hi = f(y_hi, np.arange(len(idx)))
        live = np.flatnonzero((y_hi - y_lo > 1e-12 * y_hi) & (f_lo < -1e-13 * ll)
                              & (f_hi > 1e-13 * ll))
        for _ in range(_MAX_ITER):
            if len(live) == 0:
                break
            yl, yh, fl, fh, gh = y_lo[live], y_hi[live], f_lo[live], f_hi[live], g_hi[live]
            with np.errstate(divide="ignore", invalid="ignore"):
                new_hi = np.where(gh > 0, yh - fh / gh, yh)
                new_lo = yl - fl * (yh - yl) / (fh - fl)
            new_hi = np.clip(np.where(np.isfinite(new_hi), new_hi, yh), yl, yh)
            new_lo = np.clip(np.where(np.isfinite(new_lo), new_lo, yl), yl, new_hi)
            fnl, gnl = f(new_lo, live)
            fnh, gnh = f(new_hi, live)
            # Every point with D ≤ L may raise the lower end, every one with D ≥ L
            # lower the upper end (rounding can put either a hair to the other side).
            for yn, fn, gn in ((new_lo, fnl, gnl), (new_hi, fnh, gnh)):
                up = (fn <= 0) & (yn >= y_lo[live])
                y_lo[live] = np.where(up, yn, y_lo[live])
                f_lo[live] = np.where(up, fn, f_lo[live])
                down = (fn >= 0) & (yn <= y_hi[live])
                y_hi[live] = np.where(down, yn, y_hi[live])
                f_hi[live] = np.where(down, fn, f_hi[live])
                g_hi[live] = np.where(down, gn, g_hi[live])
            gap = y_hi[live] - y_lo[live]
            tol = 1e-13 * ll[live]
            live = live[(gap > 1e-12 * y_hi[live]) & (f_lo[live] < -tol) & (f_hi[live] > tol)]
        # The upper end when it met the root within rounding (D − L ≤ 1e-13·L: the
        # cruise, clipped at 0, then overlaps by less than that), else the lower.
        tol = 1e-13 * ll
        y = np.where((f_lo < -tol) & (f_hi <= tol), y_hi, y_lo)
        res[idx] = base + y * y
    vp[need] = res
    return vp


def segment_duration(ve: np.ndarray, vx: np.ndarray, vp: np.ndarray, accel: np.ndarray,
                     jerk: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Duration of the profile v_e → v_p (ramp), cruise, v_p → v_x (ramp) over L."""
    t_up, t_dn = ramp_time(vp - ve, accel, jerk), ramp_time(vp - vx, accel, jerk)
    rest = length - 0.5 * (ve + vp) * t_up - 0.5 * (vp + vx) * t_dn
    with np.errstate(divide="ignore", invalid="ignore"):
        cruise = np.where(vp > 0, np.maximum(rest, 0.0) / vp, 0.0)
    return t_up + t_dn + cruise
