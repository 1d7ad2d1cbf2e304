"""Parse-and-plan speed on a generated CAM-style program (a script, not a test).

    python benchmarks/bench_gcode_plan.py [--lines 1000000] [--sample] [--json] [--jerk J]

The program is a 3-D raster finish: rows of short G1 segments (0.3 mm, X Y Z
on every line) over a wavy surface, a G2/G3 semicircle at the end of each row
to step over, a G0 back to the start and a Z step-down per layer, feed changes
every 50 lines, under G64 P0.01. Phases measured separately:

- generate: building the text (not counted);
- parse: ``minimill.parse_gcode(text)`` (if the interpreter is available;
  otherwise the same moves are built directly as ``Move`` objects and that
  time is reported, not counted as parsing);
- plan: ``plan_moves`` = geometry, soft limits, look-ahead and per-move
  trapezoids (S-curves with ``--jerk J``: every axis's ``max_jerk_m_per_s3``
  set to J): the lines/s figure is lines / (parse + plan);
- sample (``--sample``): the whole trajectory at the servo rate, streamed in
  chunks so memory stays bounded (samples/s).

Memory: the resident set before parsing (interpreter, numpy, the program
text), after parsing and after planning, and the process's peak resident set
(``ru_maxrss``, which also covers generating the text). ``--repeat K`` runs
parse and plan K times and reports the medians (the machine is shared);
``--numbered`` puts ``N`` line numbers on the lines, as many post-processors do.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np
from minimill.config import Machine
from minimill.planner import plan_moves
from minimill.program import Move, Program

SEG_MM = 0.3  # raster segment length
ROW_MM = 60.0  # raster row length
STEP_MM = 1.0  # step-over (arc diameter)
ROWS = 60  # rows per layer
DOWN_MM = 0.05  # Z step per layer


def _peak_mb() -> float:
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024.0


def _ops(n_lines: int) -> Iterator[tuple[Any, ...]]:
    """The program as (kind, x, y, z, i, j, feed) in program mm (G54 applied later)."""
    per_row = int(ROW_MM / SEG_MM)
    count = 0
    layer = 0
    while True:
        z_base = -1.0 - DOWN_MM * layer
        yield ("G0", 0.0, 0.0, z_base + 2.0, None, None, None)
        count += 1
        z = z_base + 2.0
        for row in range(ROWS):
            y = row * STEP_MM
            forward = row % 2 == 0
            for k in range(1, per_row + 1):
                x = k * SEG_MM if forward else ROW_MM - k * SEG_MM
                z = z_base + 0.4 * math.sin(x / 5.0) * math.cos(y / 7.0)
                feed = 1200.0 + 300.0 * ((count // 50) % 3) if count % 50 == 0 else None
                yield ("G1", x, y, z, None, None, feed)
                count += 1
                if count >= n_lines:
                    return
            # semicircle step-over to the next row: G3 at the +X end, G2 at 0
            kind = "G3" if forward else "G2"
            x_end = ROW_MM if forward else 0.0
            yield (kind, x_end, y + STEP_MM, z, 0.0, STEP_MM / 2, None)
            count += 1
            if count >= n_lines:
                return
        layer += 1


def _text(ops: Iterable[tuple[Any, ...]]) -> str:
    out = ["%", "G21 G90 G17 G54 G64 P0.01", "M3 S12000", "F1200"]
    for kind, x, y, z, i, j, f in ops:
        if kind in ("G2", "G3"):
            out.append(f"{kind} X{x:.4f} Y{y:.4f} I{i:.4f} J{j:.4f}")
        else:
            word = f" F{f:.0f}" if f is not None else ""
            out.append(f"{kind} X{x:.4f} Y{y:.4f} Z{z:.4f}{word}")
    out += ["M5", "M30", "%"]
    return "\n".join(out) + "\n"


def _moves(ops: Iterable[tuple[Any, ...]], machine: Machine) -> Program:
    """The moves the interpreter would produce (machine coordinates, mm)."""
    off = machine.work_offset_mm
    cur = machine.home_mm
    feed = 1200.0
    moves = []
    header = 4  # lines before the first op
    for n, (kind, x, y, z, i, j, f) in enumerate(ops):
        line = header + n + 1
        if f is not None:
            feed = f
        if kind in ("G2", "G3"):
            end = (x + off[0], y + off[1], cur[2])
            center = (cur[0] + i, cur[1] + j, cur[2])
            moves.append(Move("arc_ccw" if kind == "G3" else "arc_cw", cur, end, line,
                              feed_mm_min=feed, center=center))
        else:
            end = (x + off[0], y + off[1], z + off[2])
            rapid = kind == "G0"
            moves.append(Move("rapid" if rapid else "feed", cur, end, line,
                              feed_mm_min=None if rapid else feed))
        cur = end
    return Program(moves)


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _rss_mb() -> float:
    """Current resident set (Linux /proc; the peak figure where it is unavailable)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * resource.getpagesize() / 2**20
    except OSError:
        return _peak_mb()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=1,
                    help="parse and plan this many times, report the medians")
    ap.add_argument("--numbered", action="store_true",
                    help="put a line number N.. on every G/M/F line, as many posts do")
    ap.add_argument("--sample", action="store_true", help="also sample the whole trajectory")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--no-parse", action="store_true",
                    help="build the moves directly (planner alone), even if the parser exists")
    ap.add_argument("--jerk", type=float, default=None,
                    help="plan jerk-limited: max_jerk_m_per_s3 = J (m/s³) on every axis")
    args = ap.parse_args(argv)

    machine = Machine.default()
    if args.jerk is not None:
        cfg = machine.to_dict()
        for ax in ("x", "y", "z"):
            cfg["axes"][ax]["limits"]["max_jerk_m_per_s3"] = args.jerk
        machine = Machine.from_dict(cfg)
    res: dict[str, Any] = {"lines": args.lines, "jerk_m_per_s3": args.jerk}
    text, res["generate_s"] = _timed(lambda: _text(_ops(args.lines)))
    if args.numbered:
        text = "\n".join(f"N{10 * i} {line}" if line[:1] in "GMF" else line
                         for i, line in enumerate(text.splitlines())) + "\n"
    res["text_mb"] = len(text) / 1e6
    try:
        from minimill import parse_gcode  # type: ignore[attr-defined]
    except ImportError:
        parse_gcode = None
    if args.no_parse:
        parse_gcode = None
    res["rss_before_parse_mb"] = _rss_mb()
    parse_times, plan_times = [], []
    program = mp = None
    for _ in range(max(1, args.repeat)):
        program = mp = None  # the previous run's program and plan are freed first
        if parse_gcode is not None:
            program, t = _timed(lambda: parse_gcode(
                text, work_offset_mm=machine.work_offset_mm, initial_position_mm=machine.home_mm))
            res["parser"] = "minimill.parse_gcode"
        else:
            program, res["build_moves_s"] = _timed(lambda: _moves(_ops(args.lines), machine))
            t = None
            res["parser"] = "none (moves built directly)"
        parse_times.append(t)
        res["rss_after_parse_mb"] = _rss_mb()
        res["peak_rss_after_parse_mb"] = _peak_mb()
        mp, t = _timed(lambda p=program: plan_moves(p, machine))
        plan_times.append(t)
        res["rss_after_plan_mb"] = _rss_mb()
        res["peak_rss_after_plan_mb"] = _peak_mb()
    assert program is not None and mp is not None
    res["moves"] = mp.n_moves
    res["parse_s"] = None if parse_gcode is None else statistics.median(parse_times)
    res["plan_s"] = statistics.median(plan_times)
    if parse_gcode is not None:
        res["parse_plan_s"] = statistics.median(
            [a + b for a, b in zip(parse_times, plan_times, strict=True)])
        res["parse_lines_per_s"] = args.lines / res["parse_s"]
    else:
        res["parse_plan_s"] = res["plan_s"]
    res["lines_per_s"] = args.lines / res["parse_plan_s"]
    res["plan_lines_per_s"] = args.lines / res["plan_s"]
    res["cycle_time_s"] = mp.cycle_time_s
    res["samples"] = mp.n_samples
    res["path_points"] = len(mp.path)
    if args.sample:
        def stream() -> float:
            peak = 0.0
            for part in mp.chunks():
                peak = max(peak, float(np.abs(part.velocity).max()))
            return peak

        peak_v, res["sample_s"] = _timed(stream)
        res["samples_per_s"] = mp.n_samples / res["sample_s"]
        res["peak_axis_velocity_m_per_s"] = peak_v
        res["peak_rss_after_sample_mb"] = _peak_mb()

    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    runs = f" (median of {args.repeat})" if args.repeat > 1 else ""
    print(f"program: {args.lines:,} lines ({res['text_mb']:.1f} MB), {res['moves']:,} moves, "
          f"generated in {res['generate_s']:.2f} s")
    if res["parse_s"] is not None:
        print(f"parse:      {res['parse_s']:.2f} s ({res['parse_lines_per_s']:,.0f} lines/s){runs}")
    else:
        print(f"parse:      {res['parser']}; building them took {res['build_moves_s']:.2f} s")
    print(f"plan:       {res['plan_s']:.2f} s ({res['plan_lines_per_s']:,.0f} lines/s){runs}")
    print(f"parse+plan: {res['parse_plan_s']:.2f} s ({res['lines_per_s']:,.0f} lines/s){runs}")
    print(f"memory:     RSS {res['rss_before_parse_mb']:.0f} MB with the text, "
          f"{res['rss_after_parse_mb']:.0f} MB parsed, {res['rss_after_plan_mb']:.0f} MB planned; "
          f"process peak {res['peak_rss_after_plan_mb']:.0f} MB")
    print(f"trajectory: cycle time {res['cycle_time_s']:.1f} s = {res['samples']:,} samples at "
          f"{machine.servo_rate_hz:g} Hz, path {res['path_points']:,} points")
    if args.sample:
        print(f"sample:     {res['sample_s']:.2f} s ({res['samples_per_s']:,.0f} samples/s, "
              f"chunked), peak RSS {res['peak_rss_after_sample_mb']:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
