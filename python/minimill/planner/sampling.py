"""The motion plan (per-segment profiles) and its evaluation at any time.

The servo ticks (``sample``, ``chunks``, ``trajectory``) are sampled by the
Rust core (``_core.MotionSampler``, ``crates/minimill-core/src/motion_sampling.rs``),
tick after tick with a cursor on the segments and phases. ``evaluate(t)`` at
arbitrary times is the numpy evaluation below, with the same formulas and the
same floating-point operations: each sample finds its segment by binary
search on the segment end times, then evaluates the segment's profile in the
path parameter s and maps s to the path (lines: p0 + u·s; arcs: geometry's
analytic p(s), dp/ds, d²p/ds²): v = dp/ds·ṡ, a = dp/ds·s̈ + d²p/ds²·ṡ².
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from minimill import _core
from minimill.planner.geometry import (
    KIND_ARC,
    KIND_DWELL,
    KIND_LINE,
    Geometry,
    arc_local,
)
from minimill.planner.limits import PlannerLimits
from minimill.planner.profile import Profiles, phase_table
from minimill.planner.trajectory import Trajectory

#: Samples evaluated at once when materialising a whole trajectory.
CHUNK = 1 << 17


def _runs(seg: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """A map per-segment array → per-sample array for samples on segments ``seg``.

    Samples in time order lie on non-decreasing segments, one run per segment:
    each segment's value is then repeated over its run (``np.repeat``), which
    is cheaper than a gather per sample; otherwise (or empty) the gather.
    """
    if len(seg) and (seg[1:] >= seg[:-1]).all():
        j0, j1 = int(seg[0]), int(seg[-1])
        counts = np.bincount(seg - j0, minlength=j1 - j0 + 1)
        run = slice(j0, j1 + 1)
        return lambda a: np.repeat(a[run], counts, axis=0)
    return lambda a: a[seg]


@dataclass
class MotionPlan:
    """Per-segment trapezoids of a program: the cheap, complete plan.

    ``trajectory()`` samples all of it; ``chunks()`` yields it piecewise so a
    long program can be streamed with bounded memory; ``evaluate(t)`` gives the
    setpoint at arbitrary times.
    """

    geometry: Geometry
    profiles: Profiles
    limits: PlannerLimits
    path: np.ndarray
    path_base: np.ndarray
    path_chords: np.ndarray
    n_moves: int  # len(program.moves)

    @property
    def cycle_time_s(self) -> float:
        t_end = self.profiles.t_end
        return float(t_end[-1]) if len(t_end) else 0.0

    @property
    def n_samples(self) -> int:
        """Samples k = 0 … n−1 at t = k/rate; the last one at or after the end."""
        return math.ceil(self.cycle_time_s * self.limits.servo_rate_hz - 1e-9) + 1

    @property
    def move_index(self) -> np.ndarray:
        """Index in program.moves of every kept segment."""
        return self.geometry.move_index

    def move_speeds(self) -> tuple[np.ndarray, np.ndarray]:
        """Planned path speed at the start and end of every program move (m/s).

        Dropped moves (zero length, zero dwell) and dwells get 0.
        """
        entry = np.zeros(self.n_moves)
        exit_ = np.zeros(self.n_moves)
        entry[self.geometry.move_index] = self.profiles.v_entry
        exit_[self.geometry.move_index] = self.profiles.v_exit
        return entry, exit_

    # -- evaluation ---------------------------------------------------------
    # Samples come in time order (``sample``/``chunks``), so the samples of one
    # segment form a run: per-segment values are spread over their run with
    # ``np.repeat`` instead of a gather per sample, and every expression below
    # is the same IEEE operation, operand for operand, as the plain formula it
    # replaces (so the samples are bit-identical to a per-sample evaluation).
    @cached_property
    def _per_segment(self) -> dict[str, np.ndarray]:
        """Per-segment columns and constants used by the evaluation (computed once)."""
        geo, pr = self.geometry, self.profiles
        d = geo.p1 - geo.p0
        out: dict[str, np.ndarray] = {"half_accel": 0.5 * pr.accel}
        for c in range(3):
            out[f"p0{c}"] = np.ascontiguousarray(geo.p0[:, c])
            out[f"p1{c}"] = np.ascontiguousarray(geo.p1[:, c])
            out[f"d{c}"] = np.ascontiguousarray(d[:, c])
            out[f"u{c}"] = np.ascontiguousarray(geo.u[:, c])
        # Polyline segment of segments with at most one chord (and dwells): fixed
        # (path_index_of's formula with ``within`` = 0); others need s.
        if len(geo):
            base = self.path_base
            fixed = np.where(geo.kind == KIND_DWELL, np.maximum(base - 1, 0), base)
            out["path_fixed"] = np.minimum(fixed, len(self.path) - 2).astype(np.int32)
            out["path_multi"] = (self.path_chords > 1) & (geo.kind != KIND_DWELL)
        return out

    def _spread(self, t: np.ndarray) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray],
                                              slice | np.ndarray]:
        """Segment of every time, a map per-segment array → per-sample array, the segments."""
        t_end = self.profiles.t_end
        last = len(self.geometry) - 1
        m = len(t)
        if m == 0 or not (t[1:] >= t[:-1]).all():  # not in time order (or NaN): gather
            seg = np.searchsorted(t_end, t, side="right")
            np.minimum(seg, last, out=seg)
            return seg, lambda a: a[seg], seg
        j0 = min(int(np.searchsorted(t_end, t[0], side="right")), last)
        j1 = min(int(np.searchsorted(t_end, t[-1], side="right")), last)
        # Samples before the end of segment j are on segments ≤ j.
        counts = np.diff(np.searchsorted(t, t_end[j0:j1], side="left"), prepend=0, append=m)
        seg = np.repeat(np.arange(j0, j1 + 1), counts)
        run = slice(j0, j1 + 1)
        return seg, lambda a: np.repeat(a[run], counts, axis=0), run

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                               np.ndarray]:
        """Position, velocity, acceleration (n, 3), segment and s at times ``t``."""
        return self._evaluate(np.asarray(t, dtype=float))[:5]

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                np.ndarray, Callable[[np.ndarray], np.ndarray]]:
        geo, pr = self.geometry, self.profiles
        m = len(t)
        if len(geo) == 0:
            pos = np.broadcast_to(geo.home, (m, 3)).copy()
            zero = np.zeros((m, 3))
            seg0 = np.zeros(m, dtype=np.int64)
            return pos, zero, zero.copy(), seg0, np.zeros(m), lambda a: a[seg0]
        if pr.ramps is not None:
            seg, s, sd, sdd, _ = self._scurve(t)
            pos, vel, acc = self._map(seg, s, sd, sdd)
            return pos, vel, acc, seg, s, _runs(seg)
        seg, g, segs = self._spread(t)
        per = self._per_segment
        r = g(pr.duration)
        tau = np.subtract(t, g(pr.t_start))
        np.clip(tau, 0.0, r, out=tau)
        np.subtract(r, tau, out=r)  # time left in the segment
        a = g(pr.accel)
        half_a = g(per["half_accel"])
        ve, vc, vx = g(pr.v_entry), g(pr.v_cruise), g(pr.v_exit)
        ta = g(pr.t_acc)
        ramp_up = tau < ta
        ramp_down = r <= g(pr.t_dec)
        length = g(geo.length)
        # s(τ): up: v_e·τ + Aτ²/2; cruise: d_acc + v_c·(τ − t_acc); down, counted
        # back from the end so that s = L exactly at the end: L − (v_x·r + A·r²/2).
        s = np.subtract(tau, ta)
        s *= vc
        s += g(pr.d_acc)
        q = half_a * r
        q *= r
        w = vx * r
        w += q
        np.subtract(length, w, out=s, where=ramp_down)
        np.multiply(half_a, tau, out=q)
        q *= tau
        np.multiply(ve, tau, out=w)
        w += q
        np.copyto(s, w, where=ramp_up)
        np.clip(s, 0.0, length, out=s)
        sd = vc  # v_c while cruising
        np.multiply(a, r, out=q)
        np.add(vx, q, out=sd, where=ramp_down)
        np.multiply(a, tau, out=q)
        np.add(ve, q, out=sd, where=ramp_up)
        sdd = np.zeros(m)
        np.negative(a, out=sdd, where=ramp_down)
        np.copyto(sdd, a, where=ramp_up)
        sdd[t >= self.cycle_time_s] = 0.0  # at rest after the end

        kinds = geo.kind[segs]
        pos = np.empty((m, 3))
        vel = np.empty((m, 3))
        acc = np.empty((m, 3))
        if (kinds == KIND_LINE).all():
            self._lines(pos, vel, acc, g, s / length, sd, sdd)
            return pos, vel, acc, seg, s, g
        kind = g(geo.kind)
        li = np.flatnonzero(kind == KIND_LINE)
        if len(li):
            sl = seg[li]
            p = np.empty((len(li), 3))
            v = np.empty((len(li), 3))
            ac = np.empty((len(li), 3))
            self._lines(p, v, ac, lambda x: x[sl], s[li] / length[li], sd[li], sdd[li])
            pos[li], vel[li], acc[li] = p, v, ac
        ai = np.flatnonzero(kind == KIND_ARC)
        if len(ai):
            sa = seg[ai]
            pa, va, aa = arc_local(geo.arcs, geo.arcs.rows(sa), s[ai], sd[ai], sdd[ai])
            assert va is not None and aa is not None
            at_end = s[ai] >= length[ai]
            pa[at_end] = geo.p1[sa[at_end]]
            pos[ai], vel[ai], acc[ai] = pa, va, aa
        di = np.flatnonzero(kind == KIND_DWELL)
        if len(di):
            pos[di] = geo.p1[seg[di]]
            vel[di] = 0.0
            acc[di] = 0.0
        return pos, vel, acc, seg, s, g

    def _scurve(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                               np.ndarray]:
        """Segment, s, ṡ, s̈, s⃛ at times ``t`` on a jerk-limited plan.

        Each sample finds its phase by binary search on the phase start times
        (``side="right"``: of phases starting at the same instant the last, the
        one that has a duration) and evaluates the phase's cubic
        s = s0 + ṡ0·τ + s̈0·τ²/2 + s⃛·τ³/6 at τ = t − start, τ clipped to the
        phase (so a time after the end gives the end state).
        """
        pr = self.profiles
        n = len(self.geometry)
        # The phase table of the segments the samples fall on (a chunk's worth).
        seg_of = np.minimum(np.searchsorted(pr.t_end, t, side="right"), n - 1)
        lo = int(seg_of.min()) if len(t) else 0
        hi = int(seg_of.max()) + 1 if len(t) else 0
        start, table = phase_table(pr, self.geometry.length, lo, hi)
        k = np.searchsorted(start, t, side="right") - 1
        np.clip(k, 0, len(start) - 1, out=k)
        ph = table[k]
        tau = np.clip(t - start[k], 0.0, ph[:, 0])
        s0, v0, a0, jk = ph[:, 1], ph[:, 2], ph[:, 3], ph[:, 4].copy()
        seg = lo + k // 7
        length = self.geometry.length[seg]
        s = np.clip(s0 + tau * (v0 + tau * (0.5 * a0 + tau * jk / 6.0)), 0.0, length)
        sd = v0 + tau * (a0 + 0.5 * tau * jk)
        sdd = a0 + tau * jk
        after = t >= self.cycle_time_s  # at rest after the end
        sdd[after] = 0.0
        jk[after] = 0.0
        return seg, s, sd, sdd, jk

    def _map(self, seg: np.ndarray, s: np.ndarray, sd: np.ndarray,
             sdd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration (n, 3) of path states on segments ``seg``."""
        geo = self.geometry
        m = len(seg)
        pos, vel, acc = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 3))
        kind = geo.kind[seg]
        if (kind == KIND_LINE).all():  # the common chunk: the same values, without the gathers
            g = _runs(seg)
            self._lines(pos, vel, acc, g, s / g(geo.length), sd, sdd)
            return pos, vel, acc
        li = np.flatnonzero(kind == KIND_LINE)
        if len(li):
            sl = seg[li]
            p, v, ac = np.empty((len(li), 3)), np.empty((len(li), 3)), np.empty((len(li), 3))
            self._lines(p, v, ac, lambda x: x[sl], s[li] / geo.length[sl], sd[li], sdd[li])
            pos[li], vel[li], acc[li] = p, v, ac
        ai = np.flatnonzero(kind == KIND_ARC)
        if len(ai):
            sa = seg[ai]
            pa, va, aa = arc_local(geo.arcs, geo.arcs.rows(sa), s[ai], sd[ai], sdd[ai])
            assert va is not None and aa is not None
            at_end = s[ai] >= geo.length[sa]
            pa[at_end] = geo.p1[sa[at_end]]
            pos[ai], vel[ai], acc[ai] = pa, va, aa
        di = np.flatnonzero(kind == KIND_DWELL)
        if len(di):
            pos[di] = geo.p1[seg[di]]
            vel[di] = 0.0
            acc[di] = 0.0
        return pos, vel, acc

    def jerk(self, t: np.ndarray) -> np.ndarray:
        """Per-axis jerk (n, 3), m/s³, of a jerk-limited plan at times ``t`` (0 at rest).

        Lines: u·s⃛. Arcs: p'''·ṡ³ + 3·p''·ṡ·s̈ + p'·s⃛ (``profile.jerk_caps``), with
        p''' = −3r'φ'²·e_r − rφ'³·e_φ (geometry's module docstring for p', p'').
        A trapezoidal plan has no finite jerk at its switching instants: ValueError.
        """
        t = np.asarray(t, dtype=float)
        geo, pr = self.geometry, self.profiles
        out = np.zeros((len(t), 3))
        if len(geo) == 0:
            return out
        if pr.ramps is None:
            raise ValueError("a trapezoidal plan (no max_jerk) has no bounded jerk")
        seg, s, sd, sdd, sddd = self._scurve(t)
        kind = geo.kind[seg]
        li = np.flatnonzero(kind == KIND_LINE)
        out[li] = geo.u[seg[li]] * sddd[li, None]
        ai = np.flatnonzero(kind == KIND_ARC)
        if len(ai):
            arcs = geo.arcs
            rows = arcs.rows(seg[ai])
            ss, v1, a1, v3 = s[ai], sd[ai], sdd[ai], sddd[ai]
            phi = arcs.phi0[rows] + arcs.dphi[rows] * ss
            rr = arcs.r0[rows] + arcs.dr[rows] * ss
            dr, dphi = arcs.dr[rows], arcs.dphi[rows]
            c, sn = np.cos(phi), np.sin(phi)
            er, ep = np.stack([c, sn], 1), np.stack([-sn, c], 1)
            d1 = dr[:, None] * er + (rr * dphi)[:, None] * ep
            d2 = (2 * dr * dphi)[:, None] * ep - (rr * dphi**2)[:, None] * er
            d3 = -(3 * dr * dphi**2)[:, None] * er - (rr * dphi**3)[:, None] * ep
            loc = np.empty((len(ai), 3))
            loc[:, :2] = d3 * (v1**3)[:, None] + 3 * d2 * (v1 * a1)[:, None] + d1 * v3[:, None]
            loc[:, 2] = arcs.dh[rows] * v3
            sub = np.empty((len(ai), 3))
            sub[np.arange(len(ai))[:, None], arcs.perm[rows]] = loc
            out[ai] = sub
        out[t >= self.cycle_time_s] = 0.0
        return out

    def _lines(self, pos: np.ndarray, vel: np.ndarray, acc: np.ndarray,
               g: Callable[[np.ndarray], np.ndarray], f: np.ndarray, sd: np.ndarray,
               sdd: np.ndarray) -> None:
        """Samples on lines at path fractions ``f``, column by column."""
        per = self._per_segment
        # Interpolate from the nearer end so both end points are exact:
        # p0 + (p1 − p0)·f below f = 1/2, p1 − (p1 − p0)·(1 − f) from there.
        near = f < 0.5
        omf = np.subtract(1.0, f)
        x = np.empty(len(f))
        y = np.empty(len(f))
        for c in range(3):
            d = g(per[f"d{c}"])
            np.multiply(d, omf, out=x)
            np.subtract(g(per[f"p1{c}"]), x, out=x)
            np.multiply(d, f, out=y)
            y += g(per[f"p0{c}"])
            np.copyto(x, y, where=near)
            pos[:, c] = x
            u = g(per[f"u{c}"])
            np.multiply(u, sd, out=vel[:, c])
            np.multiply(u, sdd, out=acc[:, c])

    @cached_property
    def rapid_segments(self) -> np.ndarray:
        """Per polyline segment of ``path``: whether it is (a chord of) a rapid move (G0,
        and the rapids of canned cycles, G28/G30 and G53): a positioning, whose contour
        error the job keeps apart from the feed moves' (``_core.JobSimulator``)."""
        rapid = np.repeat(np.isinf(self.geometry.feed), self.path_chords)
        if len(rapid) != len(self.path) - 1:  # no chord at all: the one-point path's pair
            return np.zeros(len(self.path) - 1, dtype=bool)
        return rapid

    def path_index_of(self, seg: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Polyline segment of samples on segments ``seg`` at path parameters ``s``."""
        if len(self.geometry) == 0:
            return np.zeros(len(seg), dtype=np.int32)
        return self._path_index(seg, s, lambda a: a[seg])

    def _path_index(self, seg: np.ndarray, s: np.ndarray,
                    g: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        geo = self.geometry
        per = self._per_segment
        idx = g(per["path_fixed"])
        multi = np.flatnonzero(g(per["path_multi"]))
        if len(multi):
            sm = seg[multi]
            base = self.path_base[sm]
            chords = self.path_chords[sm]
            with np.errstate(divide="ignore", invalid="ignore"):
                within = np.floor(s[multi] / geo.length[sm] * chords)
            within = np.clip(np.nan_to_num(within), 0, np.maximum(chords - 1, 0)).astype(np.int64)
            idx[multi] = np.minimum(base + within, len(self.path) - 2)
        return idx

    def __getstate__(self) -> dict[str, object]:
        """Picklable: the core's sampler is rebuilt on first use."""
        state = dict(self.__dict__)
        state.pop("sampler", None)
        return state

    @cached_property
    def sampler(self) -> _core.MotionSampler:
        """The plan in the Rust core's sampler (``sample`` uses it; built once)."""
        args, kwargs = self.sampler_inputs()
        return _core.MotionSampler(*args, **kwargs)

    def sampler_inputs(self) -> tuple[tuple[Any, ...], dict[str, Any]]:
        """``_core.MotionSampler``'s arguments for this plan (``_core.pyi``)."""
        geo, pr = self.geometry, self.profiles
        f64 = np.float64
        per = self._per_segment

        def c(a: np.ndarray, dtype: type = f64) -> np.ndarray:
            return np.ascontiguousarray(a, dtype=dtype)

        segments = {
            "kind": c(geo.kind, np.int8), "length": c(geo.length), "p0": c(geo.p0),
            "p1": c(geo.p1), "u": c(geo.u), "line": c(geo.line, np.int32),
            "move_index": c(geo.move_index, np.int32),
            "path_fixed": c(per["path_fixed"], np.int32),
            "path_base": c(self.path_base, np.int64),
            "path_chords": c(self.path_chords, np.int64), "path_points": len(self.path)}
        a = geo.arcs
        arcs = {"seg": c(a.seg, np.int64), "perm": c(a.perm, np.int64), "center": c(a.center),
                **{k: c(getattr(a, k)) for k in ("r0", "dr", "phi0", "dphi", "h0", "dh")}}
        args = (self.limits.servo_rate_hz, c(pr.t_end), segments, arcs)
        if pr.ramps is not None:
            start, table = phase_table(pr, geo.length, 0, len(geo))
            return args, {"phases": {"start": c(start), "table": c(table)}}
        return args, {"trapezoids": {k: c(getattr(pr, k)) for k in (
            "t_start", "duration", "accel", "v_entry", "v_cruise", "v_exit", "t_acc", "t_dec",
            "d_acc")}}

    def sample(self, start: int = 0, stop: int | None = None) -> Trajectory:
        """Samples ``start ≤ k < stop`` (default: all) as a Trajectory (the core's sampler)."""
        n = self.n_samples
        stop = n if stop is None else min(stop, n)
        if not len(self.geometry) or stop <= start:
            return self.sample_numpy(start, stop)
        if stop - start > CHUNK:  # in pieces (the core samples at most 2**22 ticks a call)
            return self._pieces(start, stop)
        t, pos, vel, acc, line, move, path_index = self.sampler.sample(start, stop)
        return Trajectory(t=t, position=pos, velocity=vel, acceleration=acc, line=line,
                          move_index=move, path=self.path, path_index=path_index,
                          cycle_time_s=self.cycle_time_s,
                          servo_rate_hz=self.limits.servo_rate_hz)

    def sample_numpy(self, start: int = 0, stop: int | None = None) -> Trajectory:
        """``sample`` by the numpy evaluation (``evaluate``'s), for plans without
        segments and empty ranges, and as the reference the core's sampler is
        checked against (the same operations: equal up to ``sin``/``cos`` of arcs)."""
        n = self.n_samples
        stop = n if stop is None else min(stop, n)
        k = np.arange(start, stop, dtype=np.float64)
        t = k / self.limits.servo_rate_hz
        pos, vel, acc, seg, s, g = self._evaluate(t)
        if stop == n and stop > start and len(self.geometry):
            # The last sample is at rest exactly on the last point.
            pos[-1] = self.geometry.p1[-1]
            vel[-1] = 0.0
            acc[-1] = 0.0
        geo = self.geometry
        if len(geo):
            line = g(geo.line).astype(np.int32, copy=False)
            move = g(geo.move_index).astype(np.int32, copy=False)
            path_index = self._path_index(seg, s, g)
        else:
            line = np.zeros(len(t), dtype=np.int32)
            move = np.zeros(len(t), dtype=np.int32)
            path_index = np.zeros(len(t), dtype=np.int32)
        return Trajectory(t=t, position=pos, velocity=vel, acceleration=acc, line=line,
                          move_index=move, path=self.path,
                          path_index=path_index,
                          cycle_time_s=self.cycle_time_s,
                          servo_rate_hz=self.limits.servo_rate_hz)

    def chunks(self, size: int = CHUNK) -> Iterator[Trajectory]:
        """The whole trajectory in pieces of ``size`` samples (last one shorter)."""
        for start in range(0, self.n_samples, size):
            yield self.sample(start, start + size)

    def trajectory(self) -> Trajectory:
        """The whole trajectory, evaluated chunk by chunk into preallocated arrays."""
        return self.sample()

    def _pieces(self, start: int, stop: int) -> Trajectory:
        """Samples ``start ≤ k < stop`` chunk by chunk into preallocated arrays."""
        n = stop - start
        out = Trajectory(
            t=np.empty(n), position=np.empty((n, 3)), velocity=np.empty((n, 3)),
            acceleration=np.empty((n, 3)), line=np.empty(n, dtype=np.int32),
            move_index=np.empty(n, dtype=np.int32), path=self.path,
            path_index=np.empty(n, dtype=np.int32), cycle_time_s=self.cycle_time_s,
            servo_rate_hz=self.limits.servo_rate_hz)
        for a in range(start, stop, CHUNK):
            part = self.sample(a, min(a + CHUNK, stop))
            sl = slice(a - start, a - start + len(part))
            for name in ("t", "position", "velocity", "acceleration", "line", "move_index",
                         "path_index"):
                getattr(out, name)[sl] = getattr(part, name)
        return out

