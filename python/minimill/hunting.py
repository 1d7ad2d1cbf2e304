"""Servo hunting at standstill: found in a job's recorded signals and named in a note.

An axis whose setpoint holds still between two encoder counts never sees a zero position
error: the encoder reads one count on one side or the other. The cascade's velocity
integrator (``controller.kiv``) therefore always winds, at ``kiv·kp_pos·e`` A/s for an
error ``e`` below a count, until the motor torque passes the rotor's breakaway friction;
the rotor creeps over the count edge, the error changes sign, and the integrator winds
back through the whole static band to the breakaway on the other side. The current
saw-tooths by ``2·T_breakaway/kt`` (the band end to end, the same with breakaway =
Coulomb friction) with a period ``(ΔI − kv·kp_pos·q)/(kiv·kp_pos)·(1/e₊ + 1/e₋)`` (``q``
one count, ``e₊ + e₋ = q`` the setpoint's distances to the two edges), while the sled
does not move: docs/tuning.md, "Hunting at standstill", derives it and gives the
measurements.

:func:`hunts` finds it per axis over every hold (setpoint still): a current that swings
periodically, by far more than its noise, for at least :data:`MIN_CYCLES` cycles while the
encoder reads at most :data:`MAX_COUNTS` counts. Everything is vectorised over the samples;
only the holds (a handful per job) are looped over.

:func:`hunting_notes` names it in the report's ``notes``, not its ``warnings``: the position
stays within those few counts (a fraction of a micrometre), so the part is not affected and
the job's verdict stays what the rest of the report makes it. A swing whose encoder walks over
more counts is not called hunting at all (the axis is moving, not standing), so there is no
case in which hunting itself is a warning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from minimill.config import AXES, Machine

#: Full cycles a hold must show: one swing is a transient, three a limit cycle.
MIN_CYCLES = 3
#: Counts the encoder may read over the cycles: the rotor creeps across one count edge (two
#: counts), one more allows for the edge a kick of the difference speed may touch.
MAX_COUNTS = 3
#: Shortest period, recorded samples: faster oscillations (the velocity loop dithering
#: one count at a few hundred Hz, with no dry friction) are not this mechanism, and at
#: 1 kHz recording their period is not resolved.
MIN_PERIOD_SAMPLES = 20
#: Smallest swing worth naming, A (a hundredth of an ampere heats nothing and hums nothing).
MIN_SWING_A = 0.02
#: The swing over the current's noise (its standard deviation).
MIN_SWING_OVER_NOISE = 20.0
#: Periods of one hold within this fraction of their median: a periodic swing.
PERIOD_SPREAD = 0.3
#: The swing over the mechanism's ``2·T_breakaway/kt`` within which the note names the
#: integrator's hunting: measured 0.99–1.01 of it on the default machine and four variants,
#: 0.71 on a hold that cutting pulses cut short (docs/tuning.md); outside it the note says
#: what it saw without naming a mechanism that predicts another figure.
SWING_BAND = (0.5, 1.5)
#: The setpoint counts as still when it moves less than this between samples, m.
STILL_M = 1e-12


@dataclass(frozen=True)
class Hunt:
    """One hold whose current hunts: its span (s), the swing (A), the period (s), the
    cycles counted, the encoder's span (counts) and the true position's excursion (m),
    and the program lines executed meanwhile."""

    start_s: float
    end_s: float
    i_min_a: float
    i_max_a: float
    period_s: float
    cycles: int
    counts: int
    excursion_m: float
    lines: tuple[int, int]

    @property
    def swing_a(self) -> float:
        return self.i_max_a - self.i_min_a


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts and ends (exclusive) of the runs of True in ``mask``."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def rising_crossings(x: np.ndarray, h: float) -> np.ndarray:
    """Indices where ``x`` rises through ``+h`` after last having been below ``−h``
    (a Schmitt trigger: one-sample spikes inside the band do not count as crossings)."""
    state = np.where(x > h, 1, np.where(x < -h, -1, 0))
    at = np.flatnonzero(state)
    if len(at) < 2:
        return at[:0]
    s = state[at]
    return at[1:][(s[1:] == 1) & (s[:-1] == -1)]


def _noise_std(i: np.ndarray) -> float:
    """The current's noise: the second difference removes the ramps of the saw-tooth (a
    white noise of standard deviation σ gives one of √6·σ), the median its corners."""
    if len(i) < 3:
        return 0.0
    return float(1.4826 * np.median(np.abs(np.diff(i, 2))) / math.sqrt(6.0))


def _hold_hunt(t: np.ndarray, i: np.ndarray, encoder: np.ndarray, resolution_m: float,
               actual: np.ndarray, line: np.ndarray | None) -> Hunt | None:
    """The hunt of one hold's samples, or None. The cheap tests come first: most holds of
    a job are quiet or too short for three cycles."""
    if np.ptp(i) < MIN_SWING_A:
        return None
    # The band the current spans, without the move's tail at the hold's start or a kick.
    lo_i, hi_i = np.percentile(i, [1.0, 99.0])
    ptp = float(hi_i - lo_i)
    if ptp < MIN_SWING_A:
        return None
    up = rising_crossings(i - i.mean(), 0.25 * ptp)
    if len(up) < MIN_CYCLES + 1:
        return None
    # The cycles whose period agrees with the time-weighted median: the hold may start with
    # the move's transient (a ringing loop's fast crossings, many but short), and now and
    # then a slip stops short of the count edge, so the integrator winds on through one more
    # band (a cycle 1.5-2 periods long). The median over the time is the hunt's period.
    periods = np.diff(t[up])
    order = np.sort(periods)
    cum = np.cumsum(order)
    med = float(order[np.searchsorted(cum, 0.5 * cum[-1])])
    ok = np.abs(periods - med) <= PERIOD_SPREAD * med
    if ok.sum() < MIN_CYCLES:
        return None
    first = int(np.argmax(ok))
    last = len(ok) - int(np.argmax(ok[::-1]))
    a, b = up[first], up[last]
    if med < MIN_PERIOD_SAMPLES * (t[b] - t[a]) / (b - a):
        return None
    # Well above the noise (a swing of 20σ also clears the trigger's ±¼ of it by 3σ).
    if ptp < MIN_SWING_OVER_NOISE * _noise_std(i[a:b + 1]):
        return None
    span = int(np.ptp(np.rint(encoder[a:b + 1] / resolution_m)))
    if span + 1 > MAX_COUNTS:
        return None
    # The typical cycle's extremes: a count change kicks the difference speed, and so the
    # current, for one tick now and then, beyond the band; the median over cycles ignores it.
    hi = np.maximum.reduceat(i, up)[:-1][ok]
    lo = np.minimum.reduceat(i, up)[:-1][ok]
    lines = (int(line[a]), int(line[b])) if line is not None else (0, 0)
    return Hunt(start_s=float(t[a]), end_s=float(t[b]), i_min_a=float(np.median(lo)),
                i_max_a=float(np.median(hi)), period_s=float(np.median(periods[ok])),
                cycles=int(ok.sum()), counts=span + 1,
                excursion_m=float(np.ptp(actual[a:b + 1])), lines=lines)


def hunts(signals: dict[str, Any], axis: int, resolution_m: float,
          min_hold_s: float = 1.0) -> list[Hunt]:
    """The holds of axis ``axis`` (index) over which its current hunts.

    ``signals`` are a job's recorded signals (``t``, ``commanded``, ``encoder``, ``actual``,
    ``current``, optionally ``line``); ``resolution_m`` is one encoder count. A hold is a
    run of samples over which the setpoint stays still for at least ``min_hold_s``.
    """
    t = np.asarray(signals.get("t", ()), dtype=float)
    if len(t) < 2:
        return []
    cmd = np.asarray(signals["commanded"], dtype=float)[:, axis]
    still = np.abs(np.diff(cmd)) <= STILL_M
    starts, ends = _runs(still)
    # Run [s, e) of still intervals: samples s..e are at the same setpoint.
    long = (t[ends] - t[starts]) >= min_hold_s
    if not long.any():
        return []
    cur = np.asarray(signals["current"], dtype=float)[:, axis]
    enc = np.asarray(signals["encoder"], dtype=float)[:, axis]
    act = np.asarray(signals["actual"], dtype=float)[:, axis]
    line = signals.get("line")
    line_a = np.asarray(line) if line is not None and len(line) == len(t) else None
    out = []
    for s, e in zip(starts[long], ends[long], strict=True):
        seg = slice(s, e + 1)
        h = _hold_hunt(t[seg], cur[seg], enc[seg], resolution_m, act[seg],
                       None if line_a is None else line_a[seg])
        if h is not None:
            out.append(h)
    return out


def expected_swing_a(axis: dict[str, Any]) -> tuple[float, str]:
    """The swing the mechanism predicts, A, and the breakaway key(s) that set it:
    ``2·T/kt`` with ``T`` the breakaway torque of what the encoder watches creep, the
    rotor alone for a motor-mounted encoder, rotor and sled (through ``r = lead/2π``)
    for a linear scale."""
    f, kt = axis["friction"], axis["motor"]["torque_constant_nm_per_a"]
    if axis["encoder"]["mount"] == "sled":
        r = axis["screw"]["lead_m"] / (2.0 * math.pi)
        return (2.0 * (f["motor_breakaway_nm"] + r * f["sled_breakaway_n"]) / kt,
                "friction.motor_breakaway_nm and friction.sled_breakaway_n")
    return 2.0 * f["motor_breakaway_nm"] / kt, "friction.motor_breakaway_nm"


def _text(a: str, found: list[Hunt], machine: Machine) -> str:
    """The note of axis ``a``'s hunts: the longest one's figures, the mechanism in a line
    (docs/tuning.md derives it), the position's bound and the keys that change it."""
    w = max(found, key=lambda h: h.cycles)
    ax = machine.axis_dict(a)
    expect, keys = expected_swing_a(ax)
    # The encoder's window over all the axis's hunts: reading n counts puts the position
    # within n counts' width.
    counts = max(h.counts for h in found)
    window_um = counts * ax["screw"]["lead_m"] / ax["encoder"]["counts_per_rev"] * 1e6
    if w.lines[0] <= 0:  # signals without source lines
        lines = ""
    elif w.lines[0] == w.lines[1]:
        lines = f" (line {w.lines[0]})"
    else:
        lines = f" (lines {w.lines[0]}–{w.lines[1]})"
    more = ""
    if len(found) > 1:
        lo, hi = (f"{f(h.period_s for h in found):.2g}" for f in (min, max))
        total = sum(h.end_s - h.start_s for h in found)
        more = (f" (in {len(found)} holds, {total:.0f} s in all, "
                f"{f'period {lo} s' if lo == hi else f'periods {lo}–{hi} s'})")
    keys = " + ".join(f"axes.{a}.{k}" for k in keys.split(" and "))
    figures = (f"at {w.start_s:.1f}–{w.end_s:.1f} s{lines} the current saw-tooths "
               f"{w.i_min_a:.2f}–{w.i_max_a:.2f} A ({w.swing_a:.2f} A; 2 × breakaway / kt = "
               f"{expect:.2f} A) with a {w.period_s:.2g} s period, the encoder on {w.counts} "
               f"count{'s' if w.counts != 1 else ''}, the sled moving "
               f"{w.excursion_m * 1e6:.2f} µm")
    if not SWING_BAND[0] <= w.swing_a / expect <= SWING_BAND[1]:
        # Periodic, at standstill, within a few counts, but not the integrator's swing: say
        # what was seen and not a mechanism that would give another figure (a fast dither
        # recorded slower than it swings aliases into a slow saw-tooth, say).
        return (f"axis {a}: a periodic current swing at standstill{more}: {figures}, "
                "which is not the swing of integrator hunting (docs/tuning.md, \"Hunting at "
                "standstill\"): a faster oscillation recorded at recording.rate_hz "
                "(aliased), or a load that changes with the hold?")
    return (
        f"axis {a}: servo hunting at standstill{more}: {figures}"
        ": the setpoint lies between two encoder counts, so the velocity integrator winds "
        "the current across the static friction band and back (docs/tuning.md, \"Hunting at "
        f"standstill\"). The position stays within {counts} counts ({window_um:.2g} µm), so "
        "the part is not affected. The controller has no dead band, the usual cure: less "
        f"{keys} narrows the swing, a lower axes.{a}.controller.kiv or a finer "
        f"axes.{a}.encoder.counts_per_rev slows it, axes.{a}.controller.kiv 0 stops it (and "
        "leaves a standing error under a constant load)")


def hunting_notes(signals: dict[str, Any] | None, machine: Machine) -> list[str]:
    """One note (the report's ``notes``: no effect on the verdict) per cascade axis whose
    current hunts in some hold of the job. (A PID axis's integrator hunts the same way, but
    the note's remedies are the cascade's keys, and the PID is the paper preset's, kept as
    the seed had it.)"""
    if not signals or signals.get("t") is None:
        return []
    out = []
    for k, a in enumerate(AXES):
        ax = machine.axis_dict(a)
        if ax["controller"]["type"] != "cascade":
            continue
        res = ax["screw"]["lead_m"] / ax["encoder"]["counts_per_rev"]
        found = hunts(signals, k, res)
        if found:
            out.append(_text(a, found, machine))
    return out
