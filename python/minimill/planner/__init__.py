"""Trajectory planner: Program (mm, machine coordinates) → setpoints at the servo rate.

Pipeline (one module each):

- ``geometry``: validate the moves, resolve arcs (planar, helical, multi-turn)
  into an exact parametrisation by path length, check the soft limits on the true
  extent of the path, densify the path polyline for the contour error.
- ``profile``: per-segment path limits (speed, acceleration, jerk) from the
  axis limits; junction speeds (velocity jump per servo tick, junction
  deviation within the G64 tolerance, with jerk the curvature step per servo
  tick); backward/forward look-ahead; trapezoid or S-curve timing.
- ``scurve``: the jerk-limited ramps in closed form, the segment's peak speed,
  the look-ahead's jerk-feasible reach.
- ``sampling``: ``MotionPlan``, the per-segment profiles, evaluated analytically
  at the servo ticks (vectorised; chunked for long programs).

Corner policy (G64). The path is followed exactly: there is no corner rounding.
A junction passed at speed v is an instantaneous change of direction, so v is
limited such that the velocity step of every axis at the corner is at most what
that axis's acceleration gives in one servo period (|Δv_i| ≤ a_i·Ts), and by
grbl's junction deviation with the G64 P tolerance (or
``planner.blend_tolerance_m``). Tangent junctions keep full speed; reversals,
dwells, G61 moves and the program end stop exactly.

Jerk. Without a jerk limit (``max_jerk_m_per_s3 = 0`` on every axis) the
profiles are the seed's trapezoids. With ``max_jerk_m_per_s3 > 0`` on an axis
every segment is a seven-phase S-curve (``scurve``) starting and ending at
zero path acceleration, time-optimal under V, A and J for its entry and exit
speeds; the look-ahead keeps its passes with a jerk-feasible reach per
segment. What stays instantaneous at a junction: the velocity step of a
non-tangent corner (≤ a_i·Ts per axis, as above) and the centripetal
acceleration step where the curvature changes (≤ j_i·Ts per axis).
"""

from __future__ import annotations

from minimill.planner.geometry import build_geometry, build_path, move_count
from minimill.planner.limits import MachineLike, PlanError, PlannerLimits
from minimill.planner.profile import build_profiles
from minimill.planner.sampling import MotionPlan
from minimill.planner.trajectory import Trajectory
from minimill.program import Program

__all__ = ["MotionPlan", "PlanError", "PlannerLimits", "Trajectory", "plan", "plan_moves"]


def plan_moves(program: Program,
               machine_or_limits: MachineLike | PlannerLimits | None = None) -> MotionPlan:
    """Plan the per-move profiles (no sampling): soft limits, look-ahead, timing.

    Raises:
        PlanError: a move the planner refuses (soft limit, feed ≤ 0, ...), with
            ``.line`` and ``.col``.
    """
    limits = PlannerLimits.coerce(machine_or_limits)
    try:
        geo = build_geometry(program, limits)
    except PlanError as e:
        raise PlanError(e.line, e.message, e.col, program.source) from None
    profiles = build_profiles(geo, limits)
    path, base, chords = build_path(geo, limits.arc_tolerance_m)
    return MotionPlan(geometry=geo, profiles=profiles, limits=limits, path=path,
                      path_base=base, path_chords=chords, n_moves=move_count(program))


def plan(program: Program,
         machine_or_limits: MachineLike | PlannerLimits | None = None) -> Trajectory:
    """Plan and sample a program at the servo rate (see ``docs/INTERFACES.md``)."""
    return plan_moves(program, machine_or_limits).trajectory()
