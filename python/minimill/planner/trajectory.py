"""The sampled trajectory (planner output, see docs/INTERFACES.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill.results import AXES, Result, panels

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass
class Trajectory(Result):
    """Setpoints at the servo rate, machine coordinates, SI units.

    Attributes:
        t: (n,) s, ``k / servo_rate_hz`` from 0; the last sample is at or after
            the planned end, at rest on the program's last point.
        position, velocity, acceleration: (n, 3) m, m/s, m/s² (x, y, z).
        line: (n,) int32 source line of the move being executed.
        move_index: (n,) int32 index in ``program.moves`` of that move.
        path: (m, 3) m, the programmed path as a polyline (arcs densified to
            ``planner.arc_tolerance_m``).
        path_index: (n,) int32, segment ``path[j] → path[j+1]`` of each sample
            (non-decreasing).
        cycle_time_s: planned duration of the program, s.
        servo_rate_hz: the sampling rate.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    line: np.ndarray
    move_index: np.ndarray
    path: np.ndarray
    path_index: np.ndarray
    cycle_time_s: float
    servo_rate_hz: float

    def __len__(self) -> int:
        return len(self.t)

    @property
    def path_speed(self) -> np.ndarray:
        """(n,) m/s: |velocity|."""
        return np.linalg.norm(self.velocity, axis=1)

    def plot(self, ax: Any = None, **kw: Any) -> Figure:
        """Velocity profile: path speed and per-axis velocities, and the
        accelerations, over time; returns the figure (``minimill.results``'s
        convention: two axes or a new bare figure, ``kw`` to the axis lines)."""
        fig, (ax_v, ax_a) = panels(ax, 2, figsize=(9, 6))
        ax_v.plot(self.t, self.path_speed * 1e3, color="k", lw=1.2, label="path")
        for i, name in enumerate(AXES):
            ax_v.plot(self.t, self.velocity[:, i] * 1e3, **{"lw": 0.8, "label": name, **kw})
            ax_a.plot(self.t, self.acceleration[:, i], **{"lw": 0.8, "label": name, **kw})
        ax_v.set_ylabel("velocity [mm/s]")
        ax_a.set_ylabel("acceleration [m/s²]")
        ax_a.set_xlabel("time [s]")
        ax_v.legend(loc="upper right", fontsize="small")
        ax_v.set_title(f"planned trajectory, cycle time {self.cycle_time_s:.3f} s")
        for a in (ax_v, ax_a):
            a.grid(True, alpha=0.3)
        return fig
