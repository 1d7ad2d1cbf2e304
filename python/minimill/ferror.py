"""The following-error limit, as LinuxCNC's motion module applies it.

LinuxCNC aborts motion with "joint n following error" when a joint's following error
(commanded position less the position feedback) passes a limit that scales with the
commanded speed (``[JOINT_n]FERROR`` at ``MAX_VELOCITY``) and never drops below
``MIN_FERROR`` at rest:

    limit(v) = max(MIN_FERROR, FERROR · |v| / v_max).

A machine whose drive trails its program by millimetres (the seed's PID trails by 30 mm) is
one that stops there on the shop floor; saying "warnings" over it tells the user nothing
they can act on. The core judges the limit at every servo tick (``metrics.rs``: the error
the controller sees, commanded less encoder, at the planner's commanded speed) and keeps the
first tick past it; this module words that as a fault. The simulation itself runs on, so
that the report still shows what the program would have done.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from minimill.config import AXES, Machine


def following_error_faults(axes: list[dict[str, Any]], machine: Machine,
                           signals: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """One ``following_error`` fault per axis whose following error passed its limit.

    ``axes``: the core's metrics of X, Y, Z (``ferror_pass``: the first tick past the limit,
    ``max_encoder_error_m``: the largest error at the full servo rate). ``signals``, when
    recorded, only date the largest error (to the recording's rate)."""
    out: list[dict[str, Any]] = []
    for i, (a, m) in enumerate(zip(AXES, axes, strict=True)):
        p = m.get("ferror_pass")
        if p is None:
            continue
        lim = machine._axis(a)["limits"]
        largest = float(m["max_encoder_error_m"])
        when = _time_of_largest(signals, i)
        out.append({
            "kind": "following_error", "axis": a, "time_s": round(float(p["time_s"]), 6),
            "line": int(p["line"]) if int(p["line"]) > 0 else None,
            "message": (
                f"following error {p['error_m'] * 1e3:.3g} mm passes its limit "
                f"{p['limit_m'] * 1e3:.3g} mm at {p['speed_m_per_s'] * 1e3:.3g} mm/s "
                f"(axes.{a}.limits: ferror_m {lim['ferror_m'] * 1e3:g} mm at "
                f"{lim['max_velocity_m_per_s'] * 1e3:g} mm/s, min_ferror_m "
                f"{lim['min_ferror_m'] * 1e3:g} mm, LinuxCNC's FERROR and MIN_FERROR): "
                f"LinuxCNC stops here with 'joint {i} following error'; the largest is "
                f"{largest * 1e3:.3g} mm" + (f", at t = {when:.3f} s" if when is not None else "")),
        })
    return out


def _time_of_largest(signals: dict[str, Any] | None, axis: int) -> float | None:
    """When the recorded following error of ``axis`` was largest (s), if recorded."""
    if not signals or signals.get("t") is None or len(signals["t"]) == 0:
        return None
    err = np.abs(np.asarray(signals["commanded"], dtype=float)[:, axis]
                 - np.asarray(signals["encoder"], dtype=float)[:, axis])
    return float(np.asarray(signals["t"], dtype=float)[int(np.argmax(err))])
