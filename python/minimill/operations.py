"""Per-operation figures: the per-line cutting table summed over each operation.

A process engineer plans a job as operations — "face with T1", "drill the
pattern with T3" — and reads their cost (time, volume, peak load) before the
lines'. An *operation* here is a maximal run of the job's lines, in the order
the job first ran them (the per-line table's order), with the same tool in the
spindle and the same kind of cut:

- ``drilling``: a canned cycle's lines (G73, G81-G89: a line whose moves are both
  rapids and feeds, which only a cycle makes), a canned-cycle group;
- ``milling``: every other line that cuts (slots, pockets, contours, ramps, and the
  plunge that starts a pass: its end cutting shows in ``drilling_time_s``).

A tool change (``T``/``M6``: another tool on the next line) or a change of kind
starts a new operation; lines that cut nothing (rapids, retracts, dwells) belong
to the operation in progress (before the first cut: to the first operation).
So with one tool a drilling cycle group between two milling passes is an
operation of its own, and a program that only drills is one.

Per operation: the lines it spans, their summed time, cutting time, removed
volume and cutting energy (sums of the per-line figures, so the operations add
up to the job), the material removal rate and mean power over its cutting time,
and the largest per-line peak force per axis, torque, power, chip and feed per
tooth, and whether a line chattered. Nothing here computes physics.
"""

from __future__ import annotations

from dataclasses import dataclass
from operator import itemgetter
from typing import Any

import numpy as np

from minimill.program import KIND_CODES, Program

#: Summed per-line columns and the maxima taken over the lines.
SUMS = ("time_s", "cutting_time_s", "drilling_time_s", "removed_volume_mm3", "energy_j")
MAXIMA = ("peak_force_x_n", "peak_force_y_n", "peak_force_z_n", "peak_torque_nm",
          "peak_power_w", "max_chip_um", "feed_per_tooth_mm")


def _r(v: float, digits: int = 6) -> float:
    return float(f"{v:.{digits}g}")


def cycle_lines(program: Program) -> set[int]:
    """The source lines of canned cycles: lines whose moves are both rapids and feeds."""
    if program.move_count() == 0:
        return set()
    cols = program.columns()
    line = np.asarray(cols.line)
    rapid = set(line[cols.code == KIND_CODES["rapid"]].tolist())
    feed = set(line[cols.code == KIND_CODES["feed"]].tolist())
    return {int(n) for n in rapid & feed}


def line_kind(row: dict[str, Any], cycles: set[int]) -> str | None:
    """``drilling`` (a canned cycle's line), ``milling``, or None for a line that cut nothing."""
    if row["cutting_time_s"] <= 0:
        return None
    return "drilling" if int(row["line"]) in cycles else "milling"


@dataclass
class Operations:
    """The job's operations (``rows``: dicts in report units, keys as :func:`operations`)."""

    rows: list[dict[str, Any]]

    def to_dict(self) -> dict[str, Any]:
        return {"rows": self.rows}


def operations(line_rows: list[dict[str, Any]], tool_at_line: dict[int, int],
               cycles: set[int]) -> Operations:
    """Group the per-line table's rows (``minimill.cutting_table.LineTable.rows``,
    in execution order) into operations; ``tool_at_line`` maps a source line to the
    tool in the spindle there (``minimill.cutters.tool_at_lines``), ``cycles`` holds
    the canned cycles' lines (:func:`cycle_lines`)."""
    groups: list[tuple[int, str | None, list[dict[str, Any]]]] = []
    for row in line_rows:
        tool = tool_at_line.get(int(row["line"]), groups[-1][0] if groups else 0)
        kind = line_kind(row, cycles)
        if groups:
            g_tool, g_kind, g_rows = groups[-1]
            if tool == g_tool and (kind is None or g_kind is None or kind == g_kind):
                groups[-1] = (g_tool, g_kind or kind, g_rows)
                g_rows.append(row)
                continue
        groups.append((tool, kind, [row]))
    out = []
    for n, (tool, kind, rows) in enumerate(groups, start=1):
        op: dict[str, Any] = {
            "operation": n, "tool": tool, "kind": kind or "none",
            "first_line": int(rows[0]["line"]), "last_line": int(rows[-1]["line"]),
            "lines": len(rows),
        }
        # The table's cells are floats (`LineTable`): summed in the rows' order and compared
        # as they are, through itemgetter rather than a generator (a third of the time).
        for key in SUMS:
            op[key] = _r(float(sum(map(itemgetter(key), rows))))
        for key in MAXIMA:
            op[key] = _r(float(max(map(itemgetter(key), rows))))
        cut = op["cutting_time_s"]
        op["mrr_mm3_per_s"] = _r(op["removed_volume_mm3"] / cut if cut > 0 else 0.0)
        op["mean_power_w"] = _r(op["energy_j"] / cut if cut > 0 else 0.0)
        # Over the lines a detector window judged; None when none was (a rigid tool, a
        # drilling operation, cuts too short for a window: the rows' column is None).
        judged = [bool(r["chatter"]) for r in rows if r["chatter"] is not None]
        op["chatter"] = any(judged) if judged else None
        out.append(op)
    return Operations(out)


#: The text table: (header, key, format, width). The widths and the box's single
#: spaces between the 11 columns make 80 columns at most.
TEXT_COLUMNS = (
    ("op", "operation", "d", 3), ("tool", "tool", "d", 4), ("kind", "kind", "s", 5),
    ("lines", "span", "s", 9), ("time\ns", "time_s", ".2f", 7),
    ("removed\nmm³", "removed_volume_mm3", ".1f", 7), ("F xy\nN", "force_xy", ".1f", 7),
    ("F z\nN", "peak_force_z_n", ".1f", 7), ("power\nW", "peak_power_w", ".1f", 7),
    ("chip\nµm", "max_chip_um", ".1f", 7), ("chatter", "chatter", "s", 7),
)


def text_cells(op: dict[str, Any]) -> list[str]:
    """One operation's cells for the report's text table (each within its column's width).

    ``F xy`` is the larger of the X and Y peaks (each axis's peak over the lines),
    ``F z`` the Z peak: the drilling thrust.
    """
    values = {**op, "span": f"{op['first_line']}-{op['last_line']}",
              "force_xy": max(op["peak_force_x_n"], op["peak_force_y_n"]),
              "chatter": "-" if op["chatter"] is None else "yes" if op["chatter"] else "no",
              "kind": {"drilling": "drill", "milling": "mill"}.get(op["kind"], "-")}
    cells = []
    for _head, key, fmt, width in TEXT_COLUMNS:
        v = values[key]
        text = format(v, fmt)
        if len(text) > width:
            text = format(float(v), ".0e") if not isinstance(v, str) else text[:width]
        cells.append(text)
    return cells
