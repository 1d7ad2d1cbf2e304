"""A bound on the planned cycle time, checked before a job is simulated.

A feed typed a thousand times too slow (``F0.001`` for ``F1000``, or an F written in
mm/min read in G20 and the reverse), a dwell in milliseconds read as seconds or an arc of
many ``P`` turns plans a job of days; the simulation then runs for hours (BENCHMARKS.md:
120-240 times real time with cutting, about 1500 without, so a week of program is 1.4 h of
computer). The planner knows the cycle time before the first servo tick, so
`check_cycle_time` refuses such a plan at once, naming the line that takes most of it;
`long_cycle_warning` warns of one planned longer than a third of the bound (8 h of the
default 24 h), which is simulated.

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
    if hours >= 1.0:
        return f"{hours:.3g} h"
    return f"{seconds / 60.0:.3g} min" if seconds >= 60.0 else f"{seconds:.3g} s"


def _word_col(text: str, letter: str) -> int:
    """1-based column of the first ``letter`` word outside comments in a source line, or 0
    (the interpreter's own comment rules: `normalize_line`; the line was read already)."""
    norm = normalize_line(text)
    at = norm.text.upper().find(letter)
    return norm.col(at) if at >= 0 else 0


def _longest_line(plan: Any, lines: Sequence[str]) -> tuple[int, float, str, int]:
    """The line whose moves plan the most time: its number, its seconds, what it plans
    ("10 mm of travel at F0.001 mm/min", "a dwell of 100000 s") and the column of its F
    word (its P word for a dwell; 0: none)."""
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
        return line, spent, what, _word_col(text, "P")
    moving = on_line & (np.asarray(geo.kind) != KIND_DWELL)
    length_mm = float(np.asarray(geo.length)[moving].sum()) * 1e3
    feeds = np.asarray(geo.feed)[moving]
    feeds = feeds[np.isfinite(feeds) & (feeds > 0.0)]
    feed = f" at F{float(feeds.min()) * 6e4:.4g} mm/min" if len(feeds) else ""
    noun = "of arc" if np.any(kinds == KIND_ARC) else "of travel"
    return line, spent, f"{length_mm:.4g} mm {noun}{feed}", _word_col(text, "F")


def check_cycle_time(plan: Any, max_hours: float, lines: Sequence[str],
                     source: str) -> None:
    """Raise `GCodeError` (at the line whose moves plan the most time, on its F word, or
    its P word for a dwell) when ``plan.cycle_time_s`` exceeds ``max_hours``."""
    total = float(plan.cycle_time_s)
    if not total > max_hours * 3600.0:
        return
    line, spent, what, col = _longest_line(plan, lines)
    raise GCodeError(
        f"the planned cycle time is {_hours(total)}, more than the {max_hours:g} h bound "
        f"(--max-hours): line {line} alone plans {_hours(spent)} ({what}); a feed that slow "
        "(or a dwell that long) is more likely a slip than a job: check the F and P words "
        "and the units (G20/G21), or raise --max-hours to simulate it",
        line, col or 1, source)


#: The share of the bound above which a plan is warned of before it is simulated: a third
#: of the default 24 h is 8 h, one working shift. Most mini-mill jobs run minutes to a few
#: hours (only the longest 3D finishing passes 10-20 h), so a plan of a shift or more is
#: rare enough to deserve a word, while a slip lands anywhere under the bound as well as
#: over it: ``F0.1`` typed for ``F100`` on a 100 mm line plans 100 / 0.1 = 1000 min =
#: 16.7 h, and was simulated without a word. A caller who raises the bound
#: (``--max-hours 100``) declares longer jobs plausible, so the warning scales with it
#: (33 h); with no bound (inf) there is none.
LONG_FRACTION = 1.0 / 3.0


def long_cycle_warning(plan: Any, max_hours: float, lines: Sequence[str]) -> str | None:
    """The warning for a plan longer than `LONG_FRACTION` of ``max_hours`` (and within
    it: beyond, `check_cycle_time` refuses it), naming the line that plans the most time
    and its feed (or dwell), or None. It gives no estimate of the simulation's wall time:
    that depends on the host and on how much of the plan cuts (BENCHMARKS.md: 120-240
    times real time with cutting, about 1500 without, a factor of ten between), and the
    progress bar shows the time left once the run has started."""
    total = float(plan.cycle_time_s)
    limit = LONG_FRACTION * max_hours * 3600.0
    if not total > limit or not np.isfinite(limit):
        return None
    line, spent, what, _ = _longest_line(plan, lines)
    return (f"the planned cycle time is {_hours(total)}, over {_hours(limit)} "
            f"({LONG_FRACTION * 100:.0f} % of the {max_hours:g} h --max-hours bound): line "
            f"{line} alone plans {_hours(spent)} ({what}); if that feed (or dwell) is a "
            "slip, check the F and P words and the units (G20/G21)")
