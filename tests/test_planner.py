"""Planner tests against closed forms and invariants (never the planner against itself).

Closed forms: rest-to-rest trapezoid t = L/V + V/A, triangle t = 2·√(L/A), arc and
helix length, braking distance v²/2A. Invariants: axis velocity/acceleration
limits, integrated velocity = position, exact end points, coordinated axes,
junction speeds within braking distance, the corner velocity step ≤ a_i·Ts.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from minimill.config import Machine
from minimill.gcode import GCodeError
from minimill.planner import PlanError, PlannerLimits, plan, plan_moves
from minimill.program import Move, Program
from minimill.results import save_figure

RATE = 5000.0
TS = 1.0 / RATE


def limits(v=(0.25, 0.25, 0.25), a=(2.0, 2.0, 2.0), travel=0.110, rate=RATE,
           blend=1e-5, arc_tol=1e-6) -> PlannerLimits:
    return PlannerLimits(max_velocity=np.array(v, float), max_acceleration=np.array(a, float),
                         max_jerk=np.zeros(3), min_position=np.zeros(3),
                         max_position=np.full(3, travel), servo_rate_hz=rate,
                         arc_tolerance_m=arc_tol, blend_tolerance_m=blend)


def chain(points, feed=600.0, kind="feed", exact=False, tol=None, line0=1) -> list[Move]:
    """Straight moves through ``points`` (mm); feed may be a list per move."""
    feeds = feed if isinstance(feed, (list, tuple)) else [feed] * (len(points) - 1)
    out = []
    for i, (p, q) in enumerate(itertools.pairwise(points)):
        f = None if kind == "rapid" else feeds[i]
        out.append(Move(kind, tuple(map(float, p)), tuple(map(float, q)), line0 + i,
                        feed_mm_min=f, exact_stop=exact, blend_tolerance_mm=tol))
    return out


def line_caps(p, q, lim, feed_mm_min=None):
    """Path speed and acceleration of a line: the axis limits over the direction cosines."""
    d = np.subtract(q, p, dtype=float)
    u = np.abs(d / np.linalg.norm(d))
    m = u > 0
    v = (lim.max_velocity[m] / u[m]).min()
    if feed_mm_min is not None:
        v = min(v, feed_mm_min / 60000.0)
    return v, (lim.max_acceleration[m] / u[m]).min()


def rest_to_rest_time(length, v, a):
    """Closed form: trapezoid L/V + V/A, or triangle 2√(L/A) when V is not reached."""
    if length >= v * v / a:
        return length / v + v / a
    return 2.0 * math.sqrt(length / a)


def assert_within_limits(tr, lim, rtol=1e-9):
    v_lim = lim.max_velocity * (1 + rtol) + 1e-15
    a_lim = lim.max_acceleration * (1 + rtol) + 1e-12
    assert np.all(np.abs(tr.velocity) <= v_lim), np.abs(tr.velocity).max(axis=0)
    assert np.all(np.abs(tr.acceleration) <= a_lim), np.abs(tr.acceleration).max(axis=0)


def assert_velocity_integrates_to_position(tr, lim):
    # Trapezoidal rule over one tick is exact for piecewise-linear velocity; a phase
    # switch or a corner inside the tick costs at most ~a·Ts² (2x margin).
    dp = np.diff(tr.position, axis=0)
    integ = 0.5 * (tr.velocity[1:] + tr.velocity[:-1]) * TS
    assert np.all(np.abs(dp - integ) <= 2.0 * lim.max_acceleration * TS * TS + 1e-13)


def assert_velocity_steps(tr, lim):
    # One tick of full acceleration inside a move, plus at most a_i·Ts at a corner.
    dv = np.abs(np.diff(tr.velocity, axis=0))
    assert np.all(dv <= 2.0 * lim.max_acceleration * TS * (1 + 1e-9) + 1e-15)


# ---------------------------------------------------------------- closed forms


@pytest.mark.parametrize("length_mm,feed", [(50.0, 600.0), (0.1, 6000.0), (30.0, 12000.0)])
def test_single_axis_move_matches_trapezoid_or_triangle(length_mm, feed):
    lim = limits()
    prog = Program(chain([(10, 20, 30), (10 + length_mm, 20, 30)], feed=feed))
    tr = plan(prog, lim)
    v = min(feed / 60000.0, 0.25)
    expected = rest_to_rest_time(length_mm * 1e-3, v, 2.0)
    assert tr.cycle_time_s == pytest.approx(expected, rel=1e-12)
    assert np.abs(tr.velocity[:, 0]).max() <= v * (1 + 1e-12)
    if length_mm * 1e-3 >= v * v / 2.0:
        assert np.abs(tr.velocity[:, 0]).max() == pytest.approx(v, rel=1e-9)
    assert tuple(tr.position[-1]) == ((10 + length_mm) * 1e-3, 0.02, 0.03)
    assert np.all(tr.velocity[-1] == 0)


def test_diagonal_rapid_limited_by_direction_cosines():
    lim = limits(v=(0.2, 0.1, 0.25), a=(2.0, 1.0, 3.0))
    prog = Program(chain([(5, 5, 5), (85, 85, 5)], kind="rapid"))
    tr = plan(prog, lim)
    c = 1.0 / math.sqrt(2.0)
    v_path = min(0.2 / c, 0.1 / c)  # Y binds
    a_path = min(2.0 / c, 1.0 / c)
    length = 0.08 * math.sqrt(2.0)
    assert tr.cycle_time_s == pytest.approx(rest_to_rest_time(length, v_path, a_path), rel=1e-12)
    assert np.abs(tr.velocity[:, 1]).max() == pytest.approx(0.1, rel=1e-9)
    assert np.abs(tr.acceleration[:, 1]).max() == pytest.approx(1.0, rel=1e-9)
    assert_within_limits(tr, lim)


def test_rapid_runs_at_the_axis_limit():
    lim = limits()
    tr = plan(Program(chain([(1, 50, 50), (101, 50, 50)], kind="rapid")), lim)
    assert np.abs(tr.velocity[:, 0]).max() == pytest.approx(0.25, rel=1e-12)
    assert tr.cycle_time_s == pytest.approx(0.1 / 0.25 + 0.25 / 2.0, rel=1e-12)


def test_collinear_chain_blends_into_one_trapezoid():
    pts = [(5 + x, 40, 60) for x in (0, 0.3, 1.1, 2.0, 7.5, 7.6, 30.0, 61.0)]
    tr = plan(Program(chain(pts, feed=1200.0)), limits())
    length = (61.0 - 0.0) * 1e-3
    assert tr.cycle_time_s == pytest.approx(rest_to_rest_time(length, 0.02, 2.0), rel=1e-9)


def test_exact_stop_every_move_starts_and_ends_at_rest():
    pts = [(5, 5, 50), (45, 5, 50), (45, 35, 50), (45.05, 35.05, 50), (5, 5, 50)]
    prog = Program(chain(pts, feed=3000.0, exact=True))
    lim = limits()
    mp = plan_moves(prog, lim)
    entry, exit_ = mp.move_speeds()
    assert np.all(entry == 0) and np.all(exit_ == 0)
    expected = sum(rest_to_rest_time(math.dist(p, q) * 1e-3, *line_caps(p, q, lim, 3000.0))
                   for p, q in itertools.pairwise(pts))
    assert mp.cycle_time_s == pytest.approx(expected, rel=1e-12)


def dwell_between(dwell_s: float, end: tuple[float, float, float]) -> list[Move]:
    """A 20 mm move along X to (25, 5, 50) at F900 (line 1), a dwell there (line 2), then a
    move to ``end`` (line 3)."""
    d = Move("dwell", (25.0, 5.0, 50.0), (25.0, 5.0, 50.0), 2, dwell_s=dwell_s)
    return (chain([(5, 5, 50), (25, 5, 50)], feed=900.0) + [d]
            + chain([(25, 5, 50), end], feed=900.0, line0=3))


def test_dwell_holds_position_and_adds_its_time():
    lim = limits()
    tr = plan(Program(dwell_between(0.7, (25, 35, 50))), lim)
    t1 = rest_to_rest_time(0.02, 0.015, 2.0)
    t2 = rest_to_rest_time(0.03, 0.015, 2.0)
    assert tr.cycle_time_s == pytest.approx(t1 + 0.7 + t2, rel=1e-12)
    during = (tr.t > t1 + 1e-9) & (tr.t < t1 + 0.7 - 1e-9)
    assert during.sum() >= int(0.7 * RATE) - 2
    assert np.all(tr.position[during] == np.array([0.025, 0.005, 0.05]))
    assert np.all(tr.velocity[during] == 0) and np.all(tr.acceleration[during] == 0)
    assert np.all(tr.line[during] == 2)


def test_zero_dwell_stops_the_tool_between_collinear_moves():
    # LinuxCNC waits for motion to finish before any dwell, G4 P0 too (its task's
    # preconditions of EMC_TRAJ_DELAY): the two 20 mm moves are each rest to rest,
    # where without the dwell they blend into one 40 mm trapezoid.
    lim = limits()
    moves = dwell_between(0.0, (45, 5, 50))
    tr = plan(Program(moves), lim)
    t1 = rest_to_rest_time(0.02, 0.015, 2.0)
    assert tr.cycle_time_s == pytest.approx(2 * t1, rel=1e-12)
    blended = plan(Program(moves[:1] + moves[2:]), lim)
    assert blended.cycle_time_s == pytest.approx(rest_to_rest_time(0.04, 0.015, 2.0), rel=1e-12)
    # At rest at the junction: the sample nearest t1 (within TS/2 of it, decelerating
    # at 2 m/s²) within a·TS/2 of rest and a·(TS/2)²/2 = 10 nm of the junction.
    k = int(np.argmin(np.abs(tr.t - t1)))
    assert np.abs(tr.position[k] - [0.025, 0.005, 0.05]).max() <= 1e-8 * (1 + 1e-9)
    assert np.abs(tr.velocity[k]).max() <= 2.0 * TS / 2 * (1 + 1e-9)
    # A zero dwell first in the program (nothing moving before it) changes nothing.
    d0 = Move("dwell", (5.0, 5.0, 50.0), (5.0, 5.0, 50.0), 1, dwell_s=0.0)
    assert plan(Program([d0] + chain([(5, 5, 50), (25, 5, 50)], feed=900.0, line0=2)),
                lim).cycle_time_s == pytest.approx(t1, rel=1e-12)


# ---------------------------------------------------------------- arcs


def circle(r_mm, kind="arc_ccw", feed=600.0, turns=1, c=(50.0, 50.0, 40.0)) -> Program:
    """Full circle(s) in XY of radius r_mm around c, starting at +X."""
    start = (c[0] + r_mm, c[1], c[2])
    return Program([Move(kind, start, start, 1, feed_mm_min=feed, center=c, turns=turns)])


def test_full_circle_follows_the_circle_exactly():
    lim = limits()
    tr = plan(circle(10.0), lim)
    rad = np.hypot(tr.position[:, 0] - 0.05, tr.position[:, 1] - 0.05)
    assert np.abs(rad - 0.01).max() < 1e-12
    assert np.all(tr.position[:, 2] == 0.04)
    # Arc length 2πR at v = 10 mm/s; tangential acceleration √(a² − (v²/R)²).
    v = 0.01
    a_t = math.sqrt(2.0**2 - (v * v / 0.01) ** 2)
    assert tr.cycle_time_s == pytest.approx(2 * math.pi * 0.01 / v + v / a_t, rel=1e-12)
    travelled = np.linalg.norm(np.diff(tr.position, axis=0), axis=1).sum()
    assert travelled == pytest.approx(2 * math.pi * 0.01, rel=1e-6)
    assert_within_limits(tr, lim)
    assert_velocity_integrates_to_position(tr, lim)


def test_small_radius_arc_is_limited_by_centripetal_acceleration():
    lim = limits()
    tr = plan(circle(0.5, "arc_cw", feed=6000.0, turns=3), lim)
    speed = np.linalg.norm(tr.velocity, axis=1)
    # centripetal v²/R never above √3/2 of the axis acceleration
    assert (speed**2 / 0.0005).max() <= math.sqrt(3) / 2 * 2.0 * (1 + 1e-9)
    assert speed.max() == pytest.approx(math.sqrt(math.sqrt(3) / 2 * 2.0 * 0.0005), rel=1e-6)
    assert_within_limits(tr, lim)
    assert_velocity_integrates_to_position(tr, lim)


def test_helical_multi_turn_arc():
    lim = limits()
    c = (40.0, 60.0, 80.0)
    r = 4.0
    start = (c[0], c[1] + r, c[2])
    end = (c[0], c[1] + r, c[2] - 3.0)
    prog = Program([Move("arc_cw", start, end, 7, feed_mm_min=1200.0, center=c, turns=3)])
    tr = plan(prog, lim)
    p = tr.position
    rad = np.hypot(p[:, 0] - 0.04, p[:, 1] - 0.06)
    assert np.abs(rad - 0.004).max() < 1e-12
    ang = np.unwrap(np.arctan2(p[:, 1] - 0.06, p[:, 0] - 0.04))
    travelled = ang[0] - ang  # clockwise: the angle decreases
    assert travelled[-1] == pytest.approx(3 * 2 * math.pi, rel=1e-12)
    np.testing.assert_allclose(p[:, 2], 0.08 - 0.003 * travelled / travelled[-1], atol=1e-12)
    assert tuple(p[-1]) == (0.04, 0.064, 0.077)
    length = math.hypot(3 * 2 * math.pi * 0.004, 0.003)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
    assert seg == pytest.approx(length, rel=1e-6)
    assert np.all(tr.line == 7)
    assert_within_limits(tr, lim)


@pytest.mark.parametrize("plane,normal", [("XY", 2), ("XZ", 1), ("YZ", 0)])
@pytest.mark.parametrize("kind,sign", [("arc_ccw", 1.0), ("arc_cw", -1.0)])
def test_arc_direction_follows_linuxcnc_planes(plane, normal, kind, sign):
    # Counter-clockwise is positive about the plane's normal (+Z, +Y, +X): the
    # initial motion is along ±n × (p − c).
    c = np.array([50.0, 50.0, 50.0])
    off = np.zeros(3)
    first = {"XY": 0, "XZ": 2, "YZ": 1}[plane]
    off[first] = 5.0
    start = tuple(c + off)
    prog = Program([Move(kind, start, start, 1, feed_mm_min=300.0, center=tuple(c),
                         plane=plane)])
    tr = plan(prog, limits())
    n = np.zeros(3)
    n[normal] = 1.0
    expect = sign * np.cross(n, off)
    v = tr.velocity[5]
    assert np.dot(v, expect) > 0.999 * np.linalg.norm(v) * np.linalg.norm(expect)


def test_arc_path_is_densified_within_tolerance():
    lim = limits(arc_tol=1e-6)
    c = np.array([50.0, 50.0, 30.0])
    start = (55.0, 50.0, 30.0)
    end = (45.0, 50.0, 28.0)  # half turn, helical
    prog = Program(chain([(20, 50, 30), start], feed=600.0)
                   + [Move("arc_ccw", start, end, 2, feed_mm_min=600.0, center=tuple(c))])
    tr = plan(prog, lim)
    path = tr.path
    assert tuple(path[0]) == (0.02, 0.05, 0.03) and tuple(path[-1]) == (0.045, 0.05, 0.028)
    arc_pts = path[1:]
    rad = np.hypot(arc_pts[:, 0] - 0.05, arc_pts[:, 1] - 0.05)
    assert np.abs(rad - 0.005).max() < 1e-12
    mid = 0.5 * (arc_pts[1:] + arc_pts[:-1])
    sagitta = 0.005 - np.hypot(mid[:, 0] - 0.05, mid[:, 1] - 0.05)
    assert sagitta.max() <= 1e-6 * (1 + 1e-9)
    assert len(arc_pts) - 1 >= math.pi / (2 * math.acos(1 - 1e-6 / 0.005))
    # every sample lies within the tolerance of the segment it is indexed to
    assert np.all(np.diff(tr.path_index) >= 0)
    a, b = path[tr.path_index], path[tr.path_index + 1]
    ab = b - a
    w = np.clip(((tr.position - a) * ab).sum(1) / (ab * ab).sum(1), 0, 1)
    dist = np.linalg.norm(tr.position - (a + w[:, None] * ab), axis=1)
    assert dist.max() <= 1e-6 * (1 + 1e-6) + 1e-12


# ---------------------------------------------------------------- junctions


def test_corner_velocity_step_within_one_tick_of_acceleration():
    lim = limits(a=(2.0, 1.0, 2.0))
    pts = [(5, 5, 50), (30, 6, 50), (55, 9, 50), (80, 15, 50), (80, 40, 50), (60, 60, 50)]
    prog = Program(chain(pts, feed=3000.0))
    mp = plan_moves(prog, lim)
    _, exit_ = mp.move_speeds()
    p = np.array(pts, float)
    u = np.diff(p, axis=0)
    u /= np.linalg.norm(u, axis=1)[:, None]
    jump = exit_[:-1, None] * np.abs(u[1:] - u[:-1])
    assert np.all(jump <= lim.max_acceleration * TS * (1 + 1e-9))
    assert exit_[0] > 0  # shallow corners are blended, not stopped
    tr = mp.trajectory()
    assert_within_limits(tr, lim)
    assert_velocity_steps(tr, lim)
    assert_velocity_integrates_to_position(tr, lim)


def test_reversal_is_an_exact_stop():
    prog = Program(chain([(5, 5, 50), (40, 5, 50), (10, 5, 50)], feed=3000.0))
    _, exit_ = plan_moves(prog, limits()).move_speeds()
    assert exit_[0] == 0.0


def test_p_tolerance_bounds_the_junction_speed():
    # A 2° corner with a tiny P: the junction deviation (not the velocity step)
    # binds: v² ≤ A·δ·sin(θ/2)/(1 − sin(θ/2)), cos θ = −u1·u2.
    tol_mm = 1e-9
    ang = math.radians(2.0)
    pts = [(5, 50, 50), (55, 50, 50), (55 + 50 * math.cos(ang), 50 + 50 * math.sin(ang), 50)]
    prog = Program(chain(pts, feed=6000.0, tol=tol_mm))
    _, exit_ = plan_moves(prog, limits()).move_speeds()
    sin_half = math.sqrt(0.5 * (1.0 - math.cos(math.pi - ang)))
    a_min = min(2.0, 2.0 / math.cos(ang))
    bound = math.sqrt(a_min * tol_mm * 1e-3 * sin_half / (1 - sin_half))
    assert 0 < exit_[0] <= bound * (1 + 1e-9)
    # without P the machine default (10 µm) applies and allows more
    prog2 = Program(chain(pts, feed=6000.0))
    _, exit2 = plan_moves(prog2, limits()).move_speeds()
    assert exit2[0] > bound


def test_junction_speeds_never_exceed_braking_distance():
    # Collinear G64 chain with feeds that fall and rise: at every sample the speed
    # must allow braking (v²/2A) to every later move's feed and to the final stop.
    xs = [5, 6, 9, 9.4, 20, 20.5, 21, 40, 41]
    feeds = [6000, 12000, 600, 9000, 300, 15000, 6000, 1200]
    tr = plan(Program(chain([(x, 30, 30) for x in xs], feed=feeds)), limits())
    a = 2.0
    sigma = tr.position[:, 0] - 0.005  # distance travelled along the chain
    starts = (np.array(xs[:-1]) - 5) * 1e-3
    caps = np.array(feeds) / 60000.0
    speed = np.abs(tr.velocity[:, 0])
    ahead = starts[None, :] - sigma[:, None]  # distance to each move's start
    allowed = np.sqrt(caps[None, :] ** 2 + 2 * a * np.maximum(ahead, 0))
    ok = (ahead < 0) | (speed[:, None] <= allowed * (1 + 1e-9) + 1e-12)
    assert ok.all()
    to_end = (xs[-1] - 5) * 1e-3 - sigma
    assert np.all(speed**2 <= 2 * a * to_end * (1 + 1e-9) + 1e-12)


def test_all_axes_start_and_stop_together():
    lim = limits(v=(0.25, 0.1, 0.05), a=(2.0, 0.5, 1.0))
    prog = Program(chain([(5, 5, 90), (80, 30, 60)], kind="rapid"))
    tr = plan(prog, lim)
    u = np.array([75.0, 25.0, -30.0])
    u /= np.linalg.norm(u)
    cross = np.linalg.norm(np.cross(tr.velocity, u), axis=1)
    assert np.all(cross <= 1e-12)
    moving = np.abs(tr.velocity) > 0
    assert np.array_equal(moving[:, 0], moving[:, 1]) and np.array_equal(moving[:, 0], moving[:, 2])
    assert_within_limits(tr, lim)


# ---------------------------------------------------------------- output structure


def test_trajectory_arrays_follow_the_interface():
    prog = Program(chain([(5, 5, -5), (30, 20, -10), (30, 40, -10)], feed=1500.0))
    tr = plan(prog, Machine.default())
    n = len(tr.t)
    np.testing.assert_array_equal(tr.t, np.arange(n) / 5000.0)
    assert tr.position.shape == tr.velocity.shape == tr.acceleration.shape == (n, 3)
    for arr in (tr.line, tr.move_index, tr.path_index):
        assert arr.dtype == np.int32 and arr.shape == (n,)
    assert tr.t[-1] >= tr.cycle_time_s > tr.t[-2]
    assert tuple(tr.position[0]) == (0.005, 0.005, -0.005)
    assert tuple(tr.position[-1]) == (0.03, 0.04, -0.01)
    assert set(np.unique(tr.line)) == {1, 2}
    assert np.all(np.diff(tr.move_index) >= 0)
    np.testing.assert_array_equal(tr.path, [[0.005, 0.005, -0.005], [0.03, 0.02, -0.01],
                                            [0.03, 0.04, -0.01]])


def test_chunks_cover_the_trajectory_contiguously():
    prog = Program(chain([(5, 5, 50), (95, 5, 50), (95, 95, 50)], feed=6000.0))
    mp = plan_moves(prog, limits())
    parts = list(mp.chunks(1000))
    t = np.concatenate([p.t for p in parts])
    np.testing.assert_array_equal(t, np.arange(mp.n_samples) / RATE)
    assert tuple(parts[-1].position[-1]) == (0.095, 0.095, 0.05)


def test_plot_writes_a_file(tmp_path):
    tr = plan(Program(chain([(5, 5, 50), (25, 15, 50)], feed=3000.0)), limits())
    out = tmp_path / "v.png"
    save_figure(tr.plot(), out)
    assert out.stat().st_size > 1000


# ---------------------------------------------------------------- bad input


def test_line_beyond_travel_is_refused_with_its_line():
    prog = Program(chain([(5, 5, 50), (50, 5, 50), (111, 5, 50)], feed=600.0, line0=10))
    with pytest.raises(PlanError) as e:
        plan(prog, limits())
    assert isinstance(e.value, ValueError)
    assert e.value.line == 11 and e.value.col == 1
    assert ":11:1:" in str(e.value) and "X = 111" in e.value.message
    assert isinstance(e.value, GCodeError)


def test_arc_checked_on_its_true_extent():
    start, end, c = (105.0, 42.0, 50.0), (105.0, 58.0, 50.0), (105.0, 50.0, 50.0)
    bulging = Program([Move("arc_ccw", start, end, 4, feed_mm_min=600.0, center=c)])
    with pytest.raises(PlanError) as e:
        plan(bulging, limits())
    assert e.value.line == 4 and "113" in str(e.value)
    inside = Program([Move("arc_cw", start, end, 4, feed_mm_min=600.0, center=c)])
    tr = plan(inside, limits())
    assert tr.position[:, 0].min() == pytest.approx(0.097, abs=1e-9)


def test_path_touching_the_travel_ends_is_accepted():
    tr = plan(Program(chain([(0, 0, 0), (110, 110, 110)], kind="rapid")), limits())
    assert tuple(tr.position[-1]) == (0.11, 0.11, 0.11)


@pytest.mark.parametrize("feed", [0.0, -100.0, None, math.nan])
def test_bad_feed_is_refused(feed):
    m = Move("feed", (5.0, 5.0, 5.0), (10.0, 5.0, 5.0), 3, feed_mm_min=feed)
    with pytest.raises(PlanError) as e:
        plan(Program([m]), limits())
    assert e.value.line == 3


def test_discontinuous_moves_are_refused():
    a = Move("feed", (5.0, 5.0, 5.0), (10.0, 5.0, 5.0), 1, feed_mm_min=100.0)
    b = Move("feed", (11.0, 5.0, 5.0), (12.0, 5.0, 5.0), 2, feed_mm_min=100.0)
    with pytest.raises(PlanError) as e:
        plan(Program([a, b]), limits())
    assert e.value.line == 2


def test_empty_program_is_a_single_sample_at_rest():
    tr = plan(Program([]), limits())
    assert tr.cycle_time_s == 0.0 and len(tr.t) == 1


# ---------------------------------------------------------------- properties

coord = st.floats(5.0, 105.0)


@st.composite
def programs(draw):
    p = (draw(coord), draw(coord), draw(coord))
    moves: list[Move] = []
    for i in range(draw(st.integers(1, 7))):
        f = draw(st.sampled_from([None, 60.0, 600.0, 3000.0, 20000.0]))
        exact = draw(st.booleans())
        if draw(st.integers(0, 3)) == 0:
            r = draw(st.floats(0.2, 20.0))
            beta = draw(st.floats(0, 2 * math.pi))
            sweep = draw(st.floats(0.05, 2 * math.pi))
            c = (p[0] - r * math.cos(beta), p[1] - r * math.sin(beta), p[2])
            ccw = draw(st.booleans())
            ang = beta + (sweep if ccw else -sweep)
            q = (c[0] + r * math.cos(ang), c[1] + r * math.sin(ang),
                 p[2] + draw(st.floats(-3, 3)))
            moves.append(Move("arc_ccw" if ccw else "arc_cw", p, q, i + 1,
                              feed_mm_min=f or 900.0, center=c, exact_stop=exact,
                              turns=draw(st.integers(1, 2))))
        else:
            q = (draw(coord), draw(coord), draw(coord))
            moves.append(Move("rapid" if f is None else "feed", p, q, i + 1, feed_mm_min=f,
                              exact_stop=exact))
        p = q
    return Program(moves)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(prog=programs(),
       v=st.tuples(*[st.floats(0.02, 0.3)] * 3), a=st.tuples(*[st.floats(0.3, 5.0)] * 3))
def test_random_programs_respect_every_invariant(prog, v, a):
    lim = limits(v=v, a=a)
    try:
        mp = plan_moves(prog, lim)
    except PlanError as e:
        assume("soft limit" not in str(e))
        raise
    assume(mp.n_samples < 400_000)
    tr = mp.trajectory()
    assert_within_limits(tr, lim, rtol=1e-7)
    assert_velocity_integrates_to_position(tr, lim)
    assert_velocity_steps(tr, lim)
    assert tuple(tr.position[-1]) == tuple(np.array(prog.moves[-1].end) * 1e-3)
    assert np.all(tr.velocity[-1] == 0)
    assert np.all(np.diff(tr.path_index) >= 0)


@pytest.mark.parametrize("name", ["arcs", "drilling", "inch", "parametric", "pocket", "slot"])
def test_sample_programs_plan_within_the_limits(name):
    from pathlib import Path

    from minimill import parse_gcode

    machine = Machine.default()
    text = (Path(__file__).parent.parent / "gcode_samples" / f"{name}.nc").read_text()
    prog = parse_gcode(text, work_offset_mm=machine.work_offset_mm,
                       initial_position_mm=machine.home_mm)
    tr = plan(prog, machine)
    lim = PlannerLimits.from_machine(machine)
    assert_within_limits(tr, lim, rtol=1e-7)
    assert_velocity_integrates_to_position(tr, lim)
    assert_velocity_steps(tr, lim)
    assert tuple(tr.position[-1]) == tuple(np.array(prog.moves[-1].end) * 1e-3)
    assert np.all((tr.position >= lim.min_position) & (tr.position <= lim.max_position))
    assert set(np.unique(tr.line)) <= {m.line for m in prog.moves}


def test_lookahead_is_the_largest_feasible_speed_profile():
    # Independent characterisation of the look-ahead result w (squared speeds):
    # feasible (w_i ≤ cap_i, |w_i − w_{i+1}| ≤ 2·A·L_i) and maximal (each w_i is
    # held down by its own cap or by braking/accelerating to a neighbour).
    from minimill.planner.profile import lookahead

    rng = np.random.default_rng(3)
    n = 5000  # several blocks of the vectorised recurrence
    junction = rng.uniform(0, 0.05, n + 1)
    junction[rng.random(n + 1) < 0.02] = 0.0
    accel = rng.uniform(0.5, 3.0, n)
    length = rng.uniform(1e-5, 2e-3, n)
    w = lookahead(junction, accel, length) ** 2
    cap = junction**2
    cap[0] = cap[-1] = 0
    reach = 2 * accel * length
    tol = 1e-14
    assert w[0] == 0 and w[-1] == 0
    assert np.all(w <= cap + tol)
    assert np.all(np.abs(np.diff(w)) <= reach + tol)
    held = np.isclose(w, cap, rtol=1e-9, atol=tol)
    held[:-1] |= np.isclose(w[:-1], w[1:] + reach, rtol=1e-9, atol=tol)
    held[1:] |= np.isclose(w[1:], w[:-1] + reach, rtol=1e-9, atol=tol)
    assert held.all()
