"""The workpiece of a job: the interpreter's options that place the program on the
machine (G54, home, G28/G30, units, the tool table), the stock block in work
coordinates, and the program's cuts against it.

What every job needs of the placement (`minimill.job`, the report's checks, the run
folder). Fitting a program into the travel, its extents and the messages that say
why it does not fit are `minimill.placement`'s (``--fit``, ``--work-offset``, a
soft-limit refusal explained): a job imports that module only on those paths, not
its dataclasses at every start (placement re-exports these names).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from minimill import cutters
from minimill.gcode.moves import KIND_CODE, MoveTable
from minimill.program import Move, Program

AXES = ("x", "y", "z")
_QUADRANTS = (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)
_PLANE_AXES = {"XY": (0, 1), "XZ": (2, 0), "YZ": (1, 2)}


def parse_options(machine: Any) -> dict[str, Any]:
    """The interpreter's options for a job on ``machine``: its G54, home, default
    units, G28/G30 positions and, when the machine file has ``tools:``, that tool
    table (``--tool-table`` replaces it: later options win)."""
    options = {"work_offset_mm": machine.work_offset_mm, "initial_position_mm": machine.home_mm,
               "default_units": machine.default_units,
               "g28_position_mm": machine.stored_position_mm("g28"),
               "g30_position_mm": machine.stored_position_mm("g30")}
    if machine.tools:
        options["tool_table"] = machine.tools
    return options


def _arc_box(move: Move) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of an arc (or helix), mm: its end points, plus centre ± r on
    each in-plane axis whose extreme angle (0, π/2, π, 3π/2) the sweep passes."""
    start, end = np.array(move.start), np.array(move.end)
    lo, hi = np.minimum(start, end), np.maximum(start, end)
    assert move.center is not None
    a, b = _PLANE_AXES[move.plane]
    c = np.array(move.center)
    r = max(math.hypot(start[a] - c[a], start[b] - c[b]), math.hypot(end[a] - c[a], end[b] - c[b]))
    phi0 = math.atan2(start[b] - c[b], start[a] - c[a])
    phi1 = math.atan2(end[b] - c[b], end[a] - c[a])
    ccw = move.kind == "arc_ccw"
    sweep = (phi1 - phi0) % (2 * math.pi) if ccw else (phi0 - phi1) % (2 * math.pi)
    if sweep < 1e-12 or move.turns > 1:
        sweep += 2 * math.pi * max(1, move.turns - (0 if sweep < 1e-12 else 1))
    for k, psi in enumerate(_QUADRANTS):
        ahead = (psi - phi0) % (2 * math.pi) if ccw else (phi0 - psi) % (2 * math.pi)
        if ahead <= sweep:
            axis = a if k % 2 == 0 else b
            value = c[axis] + (r if k < 2 else -r)
            lo[axis], hi[axis] = min(lo[axis], value), max(hi[axis], value)
    return lo, hi


def swept_boxes(moves: list[Move]) -> tuple[np.ndarray, np.ndarray]:
    """Per move, (n, 3) low and high corners of what it sweeps, mm: a line's end points
    (every move's, in one array operation: a numpy call per move cost 2 µs, 4 ms on the
    six-minute pocket), then each arc's `_arc_box` in its row."""
    n = len(moves)
    start = np.fromiter(itertools.chain.from_iterable(m.start for m in moves), dtype=float,
                        count=3 * n).reshape(n, 3)
    end = np.fromiter(itertools.chain.from_iterable(m.end for m in moves), dtype=float,
                      count=3 * n).reshape(n, 3)
    lo = np.minimum(start, end)
    hi = np.maximum(start, end)
    for i, m in enumerate(moves):
        if m.kind in ("arc_cw", "arc_ccw"):
            lo[i], hi[i] = _arc_box(m)
    return lo, hi


def _table_cuts(table: MoveTable, turning_only: bool = True
                ) -> tuple[np.ndarray, np.ndarray, list[int], list[int]] | None:
    """What :func:`stock_warnings` reads of the feed and arc moves with the spindle turning,
    from a table program's columns (``program.move_table``) without building a `Move` per
    line (``program.moves`` would: 2.3 ms of the six-minute pocket's 1865 lines, and the
    job reads no move besides): their swept boxes (mm), cutters and source lines. The same
    numbers as the `Move` objects (``MoveTable.to_moves``): each move starts at the
    previous one's end, the modal state is its run's. None if one of them is an arc: its
    box is `_arc_box`'s, of the `Move`."""
    rec = table.columns()
    run_of, states = table.states()
    code = rec[:, 0]
    turning = np.array([s.spindle_rpm != 0.0 or not turning_only for s in states],
                       dtype=bool)[run_of]
    cut = turning & ((code == KIND_CODE["feed"]) | (code == KIND_CODE["arc_cw"])
                     | (code == KIND_CODE["arc_ccw"]))
    if (cut & (code != KIND_CODE["feed"])).any():
        return None
    end = rec[:, 1:4]
    start = np.concatenate([np.asarray([table.start], dtype=float), end[:-1]])[: len(end)]
    tools = np.array([s.tool for s in states], dtype=np.int64)[run_of]
    return (np.minimum(start[cut], end[cut]), np.maximum(start[cut], end[cut]),
            tools[cut].tolist(), rec[cut, 5].astype(np.int64).tolist())


def lines_text(lines: list[int], limit: int = 5) -> str:
    """Line numbers for a message: the first ``limit``, then how many more."""
    shown = ", ".join(str(n) for n in lines[:limit])
    return shown + (f" and {len(lines) - limit} more" if len(lines) > limit else "")


def stock_work_mm(machine: Any, program: Program | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The stock block in work coordinates, mm: (lower corner, upper corner).

    The machine's ``stock`` faces; with ``stock.from_program`` (and a program), the block
    the program's header declares (``Program.declared_stock``: Carbide Create's
    stockMin/stockMax, an APT STOCK/BLOCK, Voxelizer 2's material_size), else the box of the program's cutting moves that reach below program Z0, each
    grown by its cutter's radius and ``stock.margin_m`` in X and Y, from Z0 down
    to the deepest cut less the margin. The moves are in machine coordinates:
    the work offset comes off, and each cutter's length (the tip is that far
    below the spindle, ``minimill.cutters``).
    """
    st = machine.section("stock")
    lo = np.array([st[f"{a}_min_m"] for a in AXES]) * 1e3
    hi = np.array([st[f"{a}_max_m"] for a in AXES]) * 1e3
    if not st.get("from_program") or program is None:
        return lo, hi
    declared = getattr(program, "declared_stock", None)
    if declared is not None:
        # The block the CAM laid its toolpaths out in (its header says so) is the stock.
        return np.array(declared.lo_mm), np.array(declared.hi_mm)
    cuts = [m for m in program.moves if m.kind in ("feed", "arc_cw", "arc_ccw")]
    if not cuts:
        return lo, hi
    w = np.array(machine.work_offset_mm)
    c_lo, c_hi = swept_boxes(cuts)
    # Each cut by its own cutter: its radius around the path, its tip its length below.
    radius, length = cutters.radius_and_length_mm(machine, program, [m.tool for m in cuts])
    c_lo, c_hi = c_lo - w, c_hi - w
    c_lo[:, 2] -= length
    c_hi[:, 2] -= length
    deep = c_lo[:, 2] < 0.0
    if deep.any():
        c_lo, c_hi, radius = c_lo[deep], c_hi[deep], radius[deep]
    margin = st["margin_m"] * 1e3
    grow = radius + margin
    lo = np.array([(c_lo[:, 0] - grow).min(), (c_lo[:, 1] - grow).min(),
                   min(c_lo[:, 2].min(), 0.0) - margin])
    hi = np.array([(c_hi[:, 0] + grow).max(), (c_hi[:, 1] + grow).max(), 0.0])
    if hi[2] - lo[2] <= 0.0:
        lo[2] = hi[2] - max(margin, 1e-3)
    return lo, hi


def stock_warnings(program: Program, machine: Any) -> list[str]:
    """Warnings about where the program cuts and where the stock is.

    A feed or arc move with the spindle turning that goes below the stock's top
    face but nowhere over the stock (its swept box, grown by the tool radius,
    misses the stock's XY box) cuts air: the program and the stock are not in
    the same place. A program whose cutting moves never go below the top cuts
    nothing at all. Both leave the stock uncut where the program means to cut.
    """
    return _beside_the_stock(program, machine)[0]


def lines_beside_the_stock(program: Program, machine: Any) -> list[int]:
    """The source lines of the cutting moves that go below the stock's top outside the stock
    (:func:`stock_warnings`' air cuts): the program means them to cut, so they are not air to
    a feed optimiser, whatever this set-up's stock makes of them."""
    return _beside_the_stock(program, machine)[1]


def _beside_the_stock(program: Program, machine: Any) -> tuple[list[str], list[int]]:
    """:func:`stock_warnings`' warnings and :func:`lines_beside_the_stock`' lines."""
    if not machine.section("cutting")["enabled"]:
        return [], []
    cuts = _cuts(program, turning_only=True)
    never_started = not cuts[3] and not _spindle_ever_turns(program)
    if never_started:
        # No cut with the spindle turning: a program for a spindle switched on by hand (a
        # router's), whose feed moves are its cuts. Where they stand against the stock is
        # then all the report can say of them (the session-32 trial: a 3-D raster beside
        # the stock read "ok", "cutting none", nothing more).
        cuts = _cuts(program, turning_only=False)
    lo, hi, tools, move_lines = cuts
    if not move_lines:
        return [], []
    started = ("" if not never_started else
               " (the program never starts the spindle: its feed moves taken as its cuts)")
    w = np.array(machine.work_offset_mm)
    lo_s, hi_s = stock_work_mm(machine, program)
    lo_s, hi_s = lo_s + w, hi_s + w
    radius, length = cutters.radius_and_length_mm(machine, program, tools)
    lo[:, 2] -= length  # the tool tip
    hi[:, 2] -= length
    below = lo[:, 2] < hi_s[2]
    where = (f"the stock is X{lo_s[0] - w[0]:g}..{hi_s[0] - w[0]:g} Y{lo_s[1] - w[1]:g}.."
             f"{hi_s[1] - w[1]:g} Z{lo_s[2] - w[2]:g}..{hi_s[2] - w[2]:g} mm in work coordinates")
    if not below.any():
        return [f"no cutting move goes below the stock's top face (work Z{hi_s[2] - w[2]:g}): "
                f"the program cuts air and leaves the stock uncut ({where}; is program Z0 "
                f"the stock top?){started}"], []
    over = ((hi[:, 0] + radius > lo_s[0]) & (lo[:, 0] - radius < hi_s[0])
            & (hi[:, 1] + radius > lo_s[1]) & (lo[:, 1] - radius < hi_s[1]))
    air = below & ~over
    if not air.any():
        return [], []
    lines = sorted({n for n, a in zip(move_lines, air, strict=True) if a})
    return [f"{int(air.sum())} of {int(below.sum())} cutting moves below the stock's top run "
            f"outside the stock (line{'s' if len(lines) > 1 else ''} {lines_text(lines)}): they cut air and leave the stock "
            f"uncut there; {where} (`--stock-from-program`, or stock: from_program in the "
            f"machine file, sizes it from the program){started}"], lines


def _spindle_ever_turns(program: Program) -> bool:
    """Whether the program starts the spindle: a move of it has the spindle turning, or the
    interpreter warned of feeds at a spindle the program stopped (an M3 written before M6,
    which LinuxCNC stops at the tool change, as CAMotics' examples do: the program means the
    spindle to turn, and that warning says why it does not)."""
    from minimill.gcode.spindle import STOPPED_FEED_WARNING

    if any(w.startswith(STOPPED_FEED_WARNING) for w in program.warnings):
        return True
    table = getattr(program, "move_table", None)
    if table is not None:
        return any(s.spindle_rpm != 0.0 for s in table.states()[1])
    return any(m.spindle_rpm != 0.0 for m in program.moves)


def _cuts(program: Program, turning_only: bool
          ) -> tuple[np.ndarray, np.ndarray, list[int], list[int]]:
    """The feed and arc moves' swept boxes (mm), cutters and source lines: those with the
    spindle turning (``turning_only``) or all of them."""
    table = getattr(program, "move_table", None)
    cuts = _table_cuts(table, turning_only) if table is not None else None
    if cuts is None:
        moves = [m for m in program.moves if m.kind in ("feed", "arc_cw", "arc_ccw")
                 and (m.spindle_rpm != 0.0 or not turning_only)]
        cuts = (*swept_boxes(moves), [m.tool for m in moves], [m.line for m in moves])
    return cuts
