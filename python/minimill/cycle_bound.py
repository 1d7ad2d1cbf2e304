"""A bound on the planned cycle time, checked before a job is simulated.

A feed typed a thousand times too slow (``F0.001`` for ``F1000``, or an F written in
mm/min read in G20 and the reverse), a dwell in milliseconds read as seconds or an arc of
many ``P`` turns plans a job of days; the simulation then runs for hours (BENCHMARKS.md:
120-185 times real time with cutting, about 1500 without, so a week of program is 1.4 h of
computer). The planner knows the cycle time before the first servo tick, so
`check_cycle_time` refuses such a plan at once, naming the line that takes most of it.

`MAX_HOURS` is 24 h: longer than any one job a mini mill runs (long 3D finishing passes run
a few hours, 10-20 h at the most, and can be split), and 24 h of program simulate in 1 to
12 min. A job planned longer is refused as bad input unless the caller raises the bound
(``minimill simulate --max-hours``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from minimill.gcode.errors import GCodeError
from minimill.gcode.lexer import normalize_line
from minimill.planner.geometry import KIND_ARC, KIND_DWELL

#: The default bound on the planned cycle time, h (see the module's note).
MAX_HOURS = 24.0


def _hours(seconds: float) -> str:
    hours = seconds / 3600.0
    return f"{hours:.3g} h" if hours >= 1.0 else f"{seconds / 60.0:.3g} min"


def _word_col(text: str, letter: str) -> int:
    """1-based column of the first ``letter`` word outside comments in a source line, or 0
    (the interpreter's own comment rules: `normalize_line`; the line was read already)."""
    norm = normalize_line(text)
    at = norm.text.upper().find(letter)
    return norm.col(at) if at >= 0 else 0


def check_cycle_time(plan: Any, max_hours: float, lines: Sequence[str],
                     source: str) -> None:
    """Raise `GCodeError` (at the line whose moves plan the most time, on its F word, or
    its P word for a dwell) when ``plan.cycle_time_s`` exceeds ``max_hours``."""
    total = float(plan.cycle_time_s)
    if not total > max_hours * 3600.0:
        return
    geo = plan.geometry
    duration = np.asarray(plan.profiles.duration, dtype=np.float64)
    line_of = np.asarray(geo.line, dtype=np.int64)
    per_line = np.bincount(line_of, weights=duration)
    line = int(np.argmax(per_line))
    on_line = line_of == line
    spent = float(per_line[line])
    kinds = np.asarray(geo.kind)[on_line]
    text = lines[line - 1] if 0 < line <= len(lines) else ""
    if np.all(kinds == KIND_DWELL):
        what = f"a dwell of {float(np.asarray(geo.dwell)[on_line].sum()):g} s"
        col = _word_col(text, "P")
    else:
        moving = on_line & (np.asarray(geo.kind) != KIND_DWELL)
        length_mm = float(np.asarray(geo.length)[moving].sum()) * 1e3
        feeds = np.asarray(geo.feed)[moving]
        feeds = feeds[np.isfinite(feeds) & (feeds > 0.0)]
        feed = f" at F{float(feeds.min()) * 6e4:.4g} mm/min" if len(feeds) else ""
        noun = "of arc" if np.any(kinds == KIND_ARC) else "of travel"
        what = f"{length_mm:.4g} mm {noun}{feed}"
        col = _word_col(text, "F")
    raise GCodeError(
        f"the planned cycle time is {_hours(total)}, more than the {max_hours:g} h bound "
        f"(--max-hours): line {line} alone plans {_hours(spent)} ({what}); a feed that slow "
        "(or a dwell that long) is more likely a slip than a job: check the F and P words "
        "and the units (G20/G21), or raise --max-hours to simulate it",
        line, col or 1, source)
