"""Feeds the machine cannot reach: which lines' F the axes' velocity limits clamp.

The planner never runs a segment faster than its axes allow (`profile.speed_caps`):
a line with unit direction u moves axis i at u_i·v, so its path speed is at most
V = min_i v_max,i / |u_i|; an arc's in-plane axes move at k·v (k = r·|φ'|, 1 for
a planar arc) and its normal axis at |h'|·v, so V = min(v_max,plane / k,
v_max,normal / |h'|). A programmed feed above V is clamped to V; this module
names those lines so the report can say so (centripetal and acceleration limits
slow arcs further, but they are the machine's dynamics, not a clamp of the feed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from minimill.planner.geometry import KIND_LINE

#: Feeds within this fraction of the limit are not reported (rounding of F words).
_SLACK = 1e-9
#: Lines named in the warning; the rest are counted.
_SHOWN = 5


def velocity_caps(geo: Any, max_velocity: np.ndarray) -> np.ndarray:
    """Path speed (m/s) every segment's axes allow (inf where no axis moves)."""
    n = len(geo)
    cap = np.full(n, np.inf)
    lines = np.flatnonzero(geo.kind == KIND_LINE)
    with np.errstate(divide="ignore"):
        v_lines = np.full(len(lines), np.inf)
        for i in range(3):
            np.minimum(v_lines, max_velocity[i] / np.abs(geo.u[lines, i]), out=v_lines)
        cap[lines] = v_lines
        arcs = geo.arcs
        if len(arcs):
            v = max_velocity[arcs.perm]
            k = arcs.r_max * np.abs(arcs.dphi)
            cap[arcs.seg] = np.minimum(np.minimum(v[:, 0], v[:, 1]) / k,
                                       v[:, 2] / np.abs(arcs.dh))
    return cap


def feed_clamp_warning(plan: Any) -> str | None:
    """One sentence naming the lines whose feed is above the velocity limit, or None."""
    geo = plan.geometry
    if len(geo) == 0:
        return None
    cap = velocity_caps(geo, plan.limits.max_velocity)
    feed = np.asarray(geo.feed)
    over = np.isfinite(feed) & (feed > 0) & (feed > cap * (1 + _SLACK))
    if not over.any():
        return None
    rows = np.flatnonzero(over)
    seen: dict[int, tuple[float, float]] = {}
    for r in rows.tolist():
        line = int(geo.line[r])
        if line not in seen:
            seen[line] = (float(feed[r]) * 60000.0, float(cap[r]) * 60000.0)
    shown = ", ".join(f"line {line} F{f:.0f} -> {c:.0f}" for line, (f, c) in
                      list(seen.items())[:_SHOWN])
    more = f" and {len(seen) - _SHOWN} more lines" if len(seen) > _SHOWN else ""
    return (f"feed above the axes' velocity limits, clamped (mm/min): {shown}{more}")
