"""What the planner needs to know about the machine, and the planner's error."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from minimill.gcode.errors import GCodeError
from minimill.results import AXES


class PlanError(GCodeError):
    """A program the planner refuses (soft limits, missing or bad feed, ...).

    A :class:`minimill.GCodeError` (hence a ``ValueError``), so that callers and
    the CLI report it like any bad program: ``FILE:LINE:COL: message``.

    Attributes:
        line: 1-based source line of the offending move.
        col: column, always 1 (the planner sees whole blocks, not words).
        message: what is wrong, without the location.
        source: the program's name.
    """

    def __init__(self, line: int, message: str, col: int = 1,
                 source: str = "<string>") -> None:
        super().__init__(message, line, col, source)


class MachineLike(Protocol):
    """The part of :class:`minimill.config.Machine` the planner reads."""

    @property
    def servo_rate_hz(self) -> float: ...

    def axis_dict(self, axis: str) -> dict[str, Any]: ...

    def section(self, name: str) -> Any: ...


@dataclass(frozen=True)
class PlannerLimits:
    """Per-axis kinematic limits and planner settings, SI units.

    Attributes:
        max_velocity: (3,) m/s per axis (x, y, z).
        max_acceleration: (3,) m/s² per axis.
        max_jerk: (3,) m/s³ per axis, 0 = no jerk limit (trapezoids); > 0 on
            any axis plans S-curves (see ``minimill.planner``).
        min_position, max_position: (3,) m, the soft limits of each axis in
            machine coordinates (``sled.min_limit_m`` / ``max_limit_m``, LinuxCNC's
            MIN_LIMIT / MAX_LIMIT); the path must stay within them.
        servo_rate_hz: rate of the sampled trajectory.
        arc_tolerance_m: max chord deviation of the densified arcs in ``path``.
        blend_tolerance_m: G64 path tolerance when the program gives no P.
    """

    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray
    min_position: np.ndarray
    max_position: np.ndarray
    servo_rate_hz: float
    arc_tolerance_m: float = 1.0e-6
    blend_tolerance_m: float = 1.0e-5

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_acceleration", "max_jerk", "min_position",
                     "max_position"):
            arr = np.asarray(getattr(self, name), dtype=float).reshape(3).copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"PlannerLimits.{name}: must be finite, got {arr.tolist()}")
        for name in ("max_velocity", "max_acceleration"):
            if np.any(getattr(self, name) <= 0):
                raise ValueError(f"PlannerLimits.{name}: must be > 0, got "
                                 f"{getattr(self, name).tolist()}")
        if np.any(self.max_position <= self.min_position):
            raise ValueError(f"PlannerLimits.max_position: must be > min_position "
                             f"{self.min_position.tolist()}, got {self.max_position.tolist()}")
        if np.any(self.max_jerk < 0):
            raise ValueError(f"PlannerLimits.max_jerk: must be >= 0, got {self.max_jerk.tolist()}")
        for name in ("servo_rate_hz", "arc_tolerance_m", "blend_tolerance_m"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"PlannerLimits.{name}: must be > 0, got {v}")
            object.__setattr__(self, name, v)

    @property
    def servo_period_s(self) -> float:
        return 1.0 / self.servo_rate_hz

    @classmethod
    def from_machine(cls, machine: MachineLike) -> PlannerLimits:
        """Read the limits, soft limits, servo rate and planner tolerances of a Machine."""
        axes = [machine.axis_dict(a) for a in AXES]
        planner = machine.section("planner")
        return cls(
            max_velocity=np.array([ax["limits"]["max_velocity_m_per_s"] for ax in axes]),
            max_acceleration=np.array([ax["limits"]["max_acceleration_m_per_s2"] for ax in axes]),
            max_jerk=np.array([ax["limits"].get("max_jerk_m_per_s3", 0.0) for ax in axes]),
            min_position=np.array([ax["sled"]["min_limit_m"] for ax in axes]),
            max_position=np.array([ax["sled"]["max_limit_m"] for ax in axes]),
            servo_rate_hz=float(machine.servo_rate_hz),
            arc_tolerance_m=float(planner.get("arc_tolerance_m", 1.0e-6)),
            blend_tolerance_m=float(planner.get("blend_tolerance_m", 1.0e-5)),
        )

    @classmethod
    def coerce(cls, machine_or_limits: MachineLike | PlannerLimits | None) -> PlannerLimits:
        """Accept limits as they are, a Machine, or None (the default machine)."""
        if isinstance(machine_or_limits, PlannerLimits):
            return machine_or_limits
        if machine_or_limits is None:
            from minimill.config import Machine

            return cls.from_machine(Machine.default())
        return cls.from_machine(machine_or_limits)
