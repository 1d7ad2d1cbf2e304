"""Jerk-limited (S-curve) planning, checked against Ruckig and on every sample.

Ruckig (``ruckig`` on PyPI, the time-optimal jerk-limited trajectory generator
LinuxCNC 2.10 uses per segment) is the independent reference for the duration
of a single move; the sample checks use only the limits and the sampled
arrays (finite differences), never the planner's own formulas.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from minimill.config import Machine
from minimill.planner import PlanError, PlannerLimits, plan, plan_moves, scurve
from minimill.program import Move, Program
from test_planner import assert_velocity_integrates_to_position, chain, programs

ruckig = pytest.importorskip("ruckig")

RATE = 5000.0
TS = 1.0 / RATE
RTOL = 1e-4  # the acceptance bound on every sample (LinuxCNC issue 3773 reached 1.9x)


def jlimits(v=(0.25, 0.25, 0.25), a=(1.0, 1.0, 1.0), j=(50.0, 50.0, 50.0), travel=0.110,
            rate=RATE) -> PlannerLimits:
    return PlannerLimits(max_velocity=np.array(v, float), max_acceleration=np.array(a, float),
                         max_jerk=np.array(j, float), min_position=np.zeros(3),
                         max_position=np.full(3, travel),
                         servo_rate_hz=rate)


def ruckig_duration(length, v, a, j, v0=0.0, v1=0.0) -> float:
    """Ruckig's time-optimal duration for a 1-D move, zero acceleration at both ends."""
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [length], [v1], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    traj = ruckig.Trajectory(1)
    assert ruckig.Ruckig(1).calculate(inp, traj) == ruckig.Result.Working
    return float(traj.duration)


def assert_samples_within_limits(mp, lim: PlannerLimits) -> None:
    """|v_i|, |a_i|, |j_i| ≤ limit·(1 + 1e-4) at every sample, per axis.

    v and a are the sampled setpoints; the jerk is checked twice: the plan's
    analytic jerk at the samples, and independently the finite difference of
    the sampled acceleration between consecutive samples on one segment (the
    mean jerk over the tick, so it is bounded by the limit too).
    """
    tr = mp.trajectory()
    v_lim = lim.max_velocity * (1 + RTOL)
    a_lim = lim.max_acceleration * (1 + RTOL)
    j_max = np.where(lim.max_jerk > 0, lim.max_jerk, np.inf)
    j_lim = j_max * (1 + RTOL)
    assert np.all(np.abs(tr.velocity) <= v_lim), np.abs(tr.velocity).max(axis=0)
    assert np.all(np.abs(tr.acceleration) <= a_lim), np.abs(tr.acceleration).max(axis=0)
    jk = mp.jerk(tr.t)
    assert np.all(np.abs(jk) <= j_lim), np.abs(jk).max(axis=0)
    same = np.diff(tr.move_index) == 0
    fd = np.abs(np.diff(tr.acceleration, axis=0))[same] / TS
    # rounding of a difference of two accelerations: ~1e-15·a/Ts
    assert np.all(fd <= j_lim + 1e-9), fd.max(axis=0)


# ------------------------------------------------------------ time-optimality


@pytest.mark.parametrize("length_mm,feed", [
    (0.005, 1000.0),  # reaches neither v nor a
    (0.2, 1000.0),  # reaches a, not v
    (0.3, 600.0),  # reaches v, not a
    (2.0, None),  # rapid, reaches a only
    (5.0, 3000.0),
    (60.0, None),  # cruises at the axis limit
])
def test_single_move_duration_equals_ruckig(length_mm, feed):
    lim = jlimits()
    kind = "rapid" if feed is None else "feed"
    mp = plan_moves(Program([Move(kind, (20, 20, 20), (20 + length_mm, 20, 20), 1,
                                  feed_mm_min=feed)]), lim)
    v = 0.25 if feed is None else feed / 60000.0
    ref = ruckig_duration(length_mm * 1e-3, v, 1.0, 50.0)
    assert mp.cycle_time_s == pytest.approx(ref, rel=1e-9)  # acceptance: 0.5 %
    assert_samples_within_limits(mp, lim)


def test_diagonal_move_uses_the_direction_cosines():
    # X at 3/5, Y at 4/5 of the path: Y binds every limit (a_y/0.8, j_y/0.8, v_y/0.8).
    lim = jlimits(v=(0.25, 0.1, 0.25), a=(1.0, 0.5, 1.0), j=(50.0, 20.0, 50.0))
    mp = plan_moves(Program([Move("rapid", (10, 10, 10), (40, 50, 10), 1)]), lim)
    ref = ruckig_duration(0.05, 0.1 / 0.8, 0.5 / 0.8, 20.0 / 0.8)
    assert mp.cycle_time_s == pytest.approx(ref, rel=1e-9)
    assert_samples_within_limits(mp, lim)


@settings(max_examples=300, deadline=None)
@given(v=st.floats(0.005, 0.3), a=st.floats(0.1, 10.0), j=st.floats(1.0, 5000.0),
       f0=st.floats(0.0, 1.0), f1=st.floats(0.0, 1.0), extra=st.floats(1e-4, 50.0))
def test_segment_with_junction_speeds_equals_ruckig(v, a, j, f0, f1, extra):
    # A segment entered at v0 and left at v1 (zero acceleration at both, as at
    # every junction of the plan), long enough for the monotone ramp v0 → v1.
    # (Ruckig 0.19 fails its step 1 within ~1e-5 of the shortest such segment,
    # where only the ramp itself fits: that case is checked separately below.)
    v0, v1 = f0 * v, f1 * v
    lo, hi = min(v0, v1), max(v0, v1)
    d_min = 0.5 * (lo + hi) * float(scurve.ramp_time(np.array(hi - lo), a, j))
    length = d_min * (1.0 + extra) + 1e-7
    args = [np.array([x]) for x in (v0, v1, v, a, j, length)]
    vp = scurve.solve_peak(*args)
    t = float(scurve.segment_duration(args[0], args[1], vp, args[3], args[4], args[5])[0])
    assert t == pytest.approx(ruckig_duration(length, v, a, j, v0, v1), rel=1e-9)


def test_shortest_segment_is_the_bare_ramp():
    # L equal to the ramp's own distance: no room to rise above max(v0, v1), so
    # the duration is the ramp's, Δv/A + A/J here (Δv = 0.125 ≥ A²/J = 0.1).
    v0, v1, a, j = 0.25, 0.125, 1.0, 10.0
    t_ramp = (v0 - v1) / a + a / j
    length = 0.5 * (v0 + v1) * t_ramp
    args = [np.array([x]) for x in (v0, v1, 0.25, a, j, length)]
    vp = scurve.solve_peak(*args)
    assert vp[0] == pytest.approx(v0, rel=1e-12)
    t = scurve.segment_duration(args[0], args[1], vp, args[3], args[4], args[5])[0]
    assert t == pytest.approx(t_ramp, rel=1e-12)


def test_lookahead_reach_is_feasible():
    # Any pair of speeds within the reach and below v_max has its ramp fit in L
    # (the distance of the time-optimal ramp, (v0 + v1)/2 · T, from Ruckig).
    rng = np.random.default_rng(7)
    n = 400
    a, j = rng.uniform(0.2, 5, n), 10 ** rng.uniform(0, 3.5, n)
    length = 10 ** rng.uniform(-6, -1.5, n)
    v_max = rng.uniform(0.0, 0.3, n)
    rho = scurve.lookahead_reach(a, j, length, v_max)
    w = rng.uniform(0, 1, n) * v_max
    v = np.sqrt(np.minimum(w**2 + rho, v_max**2))
    for i in range(n):
        if v[i] - w[i] < 1e-12:
            continue
        t = ruckig_duration(1.0, 10.0, a[i], j[i], w[i], v[i])  # long: a pure ramp inside
        dv = v[i] - w[i]
        t_ramp = float(scurve.ramp_time(np.array(dv), a[i], j[i]))
        assert t_ramp <= t + 1e-12
        assert 0.5 * (v[i] + w[i]) * t_ramp <= length[i] * (1 + 1e-9)


# ------------------------------------------------------------ every sample


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(prog=programs(), v=st.tuples(*[st.floats(0.02, 0.3)] * 3),
       a=st.tuples(*[st.floats(0.3, 5.0)] * 3),
       j=st.tuples(*[st.sampled_from([0.0, 5.0, 50.0, 500.0])] * 3))
def test_random_programs_within_velocity_acceleration_and_jerk(prog, v, a, j):
    assume(any(x > 0 for x in j))
    lim = jlimits(v=v, a=a, j=j)
    try:
        mp = plan_moves(prog, lim)
    except PlanError as e:
        assume("soft limit" not in str(e))
        raise
    assume(mp.n_samples < 400_000)
    assert_samples_within_limits(mp, lim)
    tr = mp.trajectory()
    assert_velocity_integrates_to_position(tr, lim)
    assert tuple(tr.position[-1]) == tuple(np.array(prog.moves[-1].end) * 1e-3)
    assert np.all(tr.velocity[-1] == 0)


def _jerk_machine(jerk: float = 50.0) -> Machine:
    data = Machine.default().to_dict()
    for ax in "xyz":
        data["axes"][ax]["limits"]["max_jerk_m_per_s3"] = jerk
    return Machine.from_dict(data)


def _programs_dir(name: str) -> list[Path]:
    return sorted((Path(__file__).parent.parent / name).glob("**/*.nc"))


@pytest.mark.parametrize("path", _programs_dir("gcode_samples") + _programs_dir("tests/corpus"),
                         ids=lambda p: p.name)
def test_sample_and_corpus_programs_within_limits_with_jerk(path):
    from minimill import parse_gcode

    machine = _jerk_machine()
    from minimill.gcode import GCodeError

    try:
        prog = parse_gcode(path.read_text(errors="replace"), work_offset_mm=machine.work_offset_mm,
                           initial_position_mm=machine.home_mm)
    except GCodeError as e:  # the corpus's refusals, at rs274's line (tests/test_corpus.py)
        pytest.skip(f"refused as rs274 refuses it: {e}")
    lim = PlannerLimits.from_machine(machine)
    try:
        mp = plan_moves(prog, lim)
    except PlanError as e:
        pytest.skip(f"the program does not fit the default machine: {e}")
    assert_samples_within_limits(mp, lim)
    tr = mp.trajectory()
    assert_velocity_integrates_to_position(tr, lim)
    assert tuple(tr.position[-1]) == tuple(np.array(prog.moves[-1].end) * 1e-3)


def test_jerk_limit_lengthens_a_move_by_about_a_over_j():
    # Rest-to-rest with both A and V reached: T = L/V + V/A + A/J (the ramps each
    # take A/J longer, the distance they cover grows by V·A/J in total).
    trap = plan(Program([Move("rapid", (5, 5, 5), (105, 5, 5), 1)]), jlimits(j=(0, 0, 0)))
    jerk = plan(Program([Move("rapid", (5, 5, 5), (105, 5, 5), 1)]), jlimits())
    assert trap.cycle_time_s == pytest.approx(0.1 / 0.25 + 0.25 / 1.0, rel=1e-12)
    assert jerk.cycle_time_s == pytest.approx(0.1 / 0.25 + 0.25 / 1.0 + 1.0 / 50.0, rel=1e-12)


def test_collinear_chain_keeps_speed_through_junctions():
    pts = [(5 + 3 * k, 30, 30) for k in range(10)]
    mp = plan_moves(Program(chain(pts, feed=3000.0)), jlimits())
    _, exit_ = mp.move_speeds()
    assert np.all(exit_[:-1] > 0.9 * 0.05)
    assert exit_[-1] == 0.0
    assert_samples_within_limits(mp, jlimits())


def test_line_into_tangent_arc_limited_by_the_curvature_step():
    # Line along +X into a CCW quarter circle of r = 2 mm tangent to it: the
    # centripetal acceleration steps by v²/r at the junction; allowed j·Ts per axis.
    r = 2.0
    moves = [Move("feed", (10, 10, 10), (30, 10, 10), 1, feed_mm_min=3000.0),
             Move("arc_ccw", (30, 10, 10), (30 + r, 10 + r, 10), 2, feed_mm_min=3000.0,
                  center=(30, 10 + r, 10))]
    lim = jlimits()
    mp = plan_moves(Program(moves), lim)
    _, exit_ = mp.move_speeds()
    assert exit_[0] == pytest.approx(math.sqrt(50.0 * TS * r * 1e-3), rel=1e-9)
    assert_samples_within_limits(mp, lim)
