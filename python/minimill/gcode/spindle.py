"""Feed moves the spindle is stopped for, and what stopped it.

LinuxCNC stops the spindle at a tool change (``M6``: rs274's canonical calls
are ``START_CHANGE``, ``STOP_SPINDLE_TURNING``, ``CHANGE_TOOL``) and starts
with it stopped, so a program written for a controller that keeps it turning
(CAMotics' examples put ``M3 S10000`` before ``M6 T1``; many have no ``M3``
at all) feeds into the stock with a stopped spindle: the tool crashes there.
The interpreter reads such programs as LinuxCNC does; `SpindleStops` keeps the
blocks that stopped the spindle (M5, M6, S0, an M3/M4 without a speed, M72's
restore) with the move count at the time, and `stopped_feed_warning` names the
feed moves that run stopped and, for each run of them, the block that stopped
it. A program that never starts the spindle is not warned about here (snippets
and plotter programs do not): the job's ``spindle_off_in_cut`` fault names a
cut it makes.
"""

from __future__ import annotations

import bisect

import numpy as np

from minimill.gcode.moves import KIND_CODE, MoveTable

#: Kind codes of the moves that feed (G1, G2/G3 and the feed legs of canned cycles).
_FEEDS = (KIND_CODE["feed"], KIND_CODE["arc_cw"], KIND_CODE["arc_ccw"])
#: Runs of stopped feed moves named in the warning; the rest are counted.
_SHOWN = 3


class SpindleStops:
    """The blocks that may have left the spindle stopped: (move index, line, code)."""

    __slots__ = ("index", "records")

    def __init__(self) -> None:
        self.index: list[int] = []
        self.records: list[tuple[int, str]] = []

    def add(self, move_index: int, line: int, code: str) -> None:
        self.index.append(move_index)
        self.records.append((line, code))

    def cause(self, move_index: int) -> str | None:
        """What stopped the spindle for the move at ``move_index`` (None: it never ran)."""
        k = bisect.bisect_right(self.index, move_index)
        if k == 0:
            return None
        line, code = self.records[k - 1]
        if code == "M6":
            return (f"M6 at line {line} stopped it, as LinuxCNC stops the spindle at a tool "
                    "change: M3/M4 after the M6 starts it again")
        if code == "M3":
            return f"M3/M4 at line {line} at speed 0: no S word before it"
        if code == "M72":
            return f"M72 at line {line} restored a stopped spindle"
        return f"{code} at line {line} stopped it"


def stopped_feed_warning(table: MoveTable, stops: SpindleStops) -> str | None:
    """The warning naming the feed moves that run with the spindle the program stopped
    (M5, M6, S0, M72) or started at speed 0, or None. Feed moves before any M3/M4 are
    not named: a program that never starts the spindle (a test snippet, a plotter's) says
    so itself, and the simulation's ``spindle_off_in_cut`` fault names any of them that cuts."""
    if not len(table) or not stops.index:
        return None
    run_of, states = table.states()
    rpm = np.array([state.spindle_rpm for state in states], dtype=float)[run_of]
    records = table.columns()
    stopped = (rpm == 0.0) & np.isin(records[:, 0], _FEEDS)
    stopped[: stops.index[0]] = False  # before the first record the spindle never ran
    if not stopped.any():
        return None
    index = np.flatnonzero(stopped)
    # a run: stopped feed moves with no move at a turning spindle between them
    run = np.cumsum(rpm != 0.0)[index]
    starts = np.flatnonzero(np.diff(run, prepend=-1))
    parts = []
    for k, first in enumerate(starts[:_SHOWN]):
        last = starts[k + 1] - 1 if k + 1 < len(starts) else len(index) - 1
        lo, hi = int(records[index[first], 5]), int(records[index[last], 5])
        count = last - first + 1
        lines = f"line {lo}" if lo == hi else f"lines {min(lo, hi)}-{max(lo, hi)}"
        moves = "1 move" if count == 1 else f"{count} moves"
        parts.append(f"{lines} ({moves}; {stops.cause(int(index[first]))})")
    more = f" and {len(starts) - _SHOWN} more runs" if len(starts) > _SHOWN else ""
    return (f"the spindle is stopped on {len(index)} feed moves: {'; '.join(parts)}{more}; "
            "a cut there crashes the tool into the stock")
