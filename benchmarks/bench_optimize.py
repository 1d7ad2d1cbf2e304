"""`minimill optimize`: cycle time saved with the limits held, and its speed (a script, not a test).

    python benchmarks/bench_optimize.py [--only NAME ...] [--lines 3000] [--repeats 3]
                                        [--skip-table] [--skip-speed] [--json]

Table: every ``gcode_samples/*.nc`` and every ``tests/corpus`` program that LinuxCNC's
rs274 accepts (``tests/corpus/SOURCES.md``), placed as ``minimill simulate --fit``
places it (the corpus programs with ``stock: from_program``, the block sized from their
cuts: a CAM part is not where the default block is), optimised on the default machine with the default limits
(`minimill.optimize.default_limits`: from the tool, the spindle and the machine), once
with ``--method physics`` and once with the curvature-only baseline (``--method
curvature``). Per program: input cycle time, the input's worst value against each
limit (the CAM feeds do not always hold them), the optimised cycle time and the
change (negative: the program had to slow down to hold the limits), whether every
limit holds on the result (physics: except the lines it reports as infeasible,
counted with the first reason), the simulations it took.

Speed: a generated program of ``--lines`` lines (a raster of 2 mm segments over
the default stock, ``bench_job.raster_program``), optimised ``--repeats`` times:
medians of the whole call, of the simulations in it, of the search (everything
else: measuring, the feed laws, splitting, rewriting), and of one plain
``run_job`` of the input beside it (the cost of a simulation on this machine).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

#: Corpus programs rs274 refuses (SOURCES.md "Expected: refused"): not optimised.
REFUSED = {"freecad_grbl_mm.nc", "freecad_centroid.nc", "fusion_mpcnc_pct.gcode"}


def machine_line() -> str:
    out = subprocess.run(["lscpu"], check=False, capture_output=True, text=True).stdout
    model = next((ln.split(":", 1)[1].strip() for ln in out.splitlines()
                  if ln.startswith("Model name")), platform.processor() or "unknown CPU")
    return f"{model}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"


def programs() -> list[Path]:
    out = sorted((ROOT / "gcode_samples").glob("*.nc"))
    for p in sorted((ROOT / "tests" / "corpus").iterdir()):
        if p.suffix in (".nc", ".ngc", ".tap", ".gcode") and p.name not in REFUSED:
            out.append(p)
    return out


def _input_held(res: Any) -> str:
    over = [f"{k} {v['value']:.3g} (line {v['line']})" for k, v in res.before["worst"].items()
            if k in res.limits and v["value"] > res.limits[k] * 1.02]
    return "yes" if not over else "no: " + ", ".join(over)


def table_row(path: Path) -> dict[str, Any]:
    from minimill.config import Machine
    from minimill.optimize import optimize
    from minimill.placement import place

    base = Machine.default()
    corpus = path.parent.name == "corpus"
    if corpus:  # a CAM part is not where the default block is: size the stock from its cuts
        base = base.with_values({"stock.from_program": True})
    m = place(path, base, fit=True).machine
    row: dict[str, Any] = {"program": str(path.relative_to(ROOT)),
                           "stock": "from_program" if corpus else "default"}
    for method in ("physics", "curvature"):
        r = optimize(path, m, method=method)
        row[method] = {
            "before_s": r.before["cycle_time_s"], "after_s": r.after["cycle_time_s"],
            "saved": r.cycle_time_saved, "limits_held": r.limits_held,
            "infeasible": len(r.infeasible),
            "first_infeasible": (f"line {r.infeasible[0]['line']}: {r.infeasible[0]['reason']}"
                                 if r.infeasible else ""),
            "split_lines": len(r.split), "simulations": r.simulations,
            "seconds": r.timings_s["total"],
        }
        row["limits"] = r.limits
        row["input_held"] = _input_held(r)
    return row


def speed(lines: int, repeats: int) -> dict[str, Any]:
    from bench_job import raster_program
    from minimill.config import Machine
    from minimill.job import run_job
    from minimill.optimize import optimize

    text = raster_program(1.0)
    body = text.splitlines()
    text = "\n".join([*body[:lines - 3], "G0 Z5", "M5", "M2"]) + "\n"
    m = Machine.default()
    runs: list[dict[str, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        job = Path(tmp) / "raster.nc"
        job.write_text(text)
        for _ in range(repeats):
            t0 = time.perf_counter()
            base = run_job(job, m)
            one = time.perf_counter() - t0
            r = optimize(job, m)
            runs.append({"run_job_s": one, "total_s": r.timings_s["total"],
                         "simulation_s": r.timings_s["simulation"],
                         "search_s": r.timings_s["search"], "simulations": r.simulations,
                         "cycle_s": float(base.report["cycle_time_s"]),
                         "saved": r.cycle_time_saved, "held": r.limits_held})
    med = {k: statistics.median(float(x[k]) for x in runs) for k in runs[0]}
    med["lines"] = len(text.splitlines())
    return med


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="*", default=None, help="programs whose name contains one")
    ap.add_argument("--lines", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-table", action="store_true")
    ap.add_argument("--skip-speed", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--markdown", action="store_true", help="also print the table as Markdown "
                    "(the one in README.md and BENCHMARKS.md)")
    args = ap.parse_args(argv)
    print(f"machine: {machine_line()}, Python {platform.python_version()}", flush=True)
    out: dict[str, Any] = {"machine": machine_line()}
    if not args.skip_table:
        rows = []
        for p in programs():
            if args.only and not any(s in p.name for s in args.only):
                continue
            try:
                row = table_row(p)
            except ValueError as e:  # GCodeError, PlacementError, OptimizeError: one line
                print(f"{p.name}: refused: {e}", flush=True)
                continue
            rows.append(row)
            ph, cu = row["physics"], row["curvature"]
            print(f"{row['program']:44s} in {ph['before_s']:8.2f} s | physics "
                  f"{ph['after_s']:8.2f} s {100 * ph['saved']:+6.1f} % held {ph['limits_held']!s:5s} "
                  f"infeasible {ph['infeasible']:3d} split {ph['split_lines']:2d} sims "
                  f"{ph['simulations']} {ph['seconds']:6.1f} s | curvature {cu['after_s']:8.2f} s "
                  f"{100 * cu['saved']:+6.1f} % held {cu['limits_held']!s:5s} | input held: "
                  f"{row['input_held']}", flush=True)
            if ph["first_infeasible"]:
                print(f"    {ph['first_infeasible']}", flush=True)
        out["table"] = rows
        if rows:
            print(f"limits: {rows[0]['limits']}", flush=True)
    if not args.skip_speed:
        s = speed(args.lines, args.repeats)
        out["speed"] = s
        print(f"speed: {s['lines']:.0f} lines, cycle {s['cycle_s']:.1f} s: optimize "
              f"{s['total_s']:.2f} s (simulations {s['simulation_s']:.2f} s in "
              f"{s['simulations']:.0f} runs, search {s['search_s']:.3f} s); one run_job "
              f"{s['run_job_s']:.2f} s; saved {100 * s['saved']:+.1f} %, held {s['held']} "
              f"(medians of {args.repeats})", flush=True)
    if args.markdown and out.get("table"):
        print(markdown(out["table"]))
    if args.json:
        print(json.dumps(out, indent=1))
    return 0


#: Short names of the reasons a line is reported (for the table).
_LABELS = {"edge (rubbing)": "edge force alone", "does not fall": "not set by the feed",
           "below --min-feed": "below --min-feed", "still over": "still over after the passes",
           "chatter": "chatter"}


def markdown(rows: list[dict[str, Any]]) -> str:
    """The results table: cycle times, change, limits and the lines reported."""
    out = ["| program | input s | input within limits | physics s | physics | lines reported | "
           "curvature s | curvature | curvature within limits |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ph, cu = r["physics"], r["curvature"]
        rep = str(ph["infeasible"]) if ph["infeasible"] else "0"
        if ph["first_infeasible"]:
            head, _, reason = ph["first_infeasible"].partition(": ")
            label = next((v for k, v in _LABELS.items() if k in reason), reason)
            rep += f" ({head}: {reason.split(' ')[0]}, {label})"
        out.append(f"| `{Path(r['program']).name}` | {ph['before_s']:.1f} | "
                   f"{r['input_held'].replace('no: ', 'no — ')} | {ph['after_s']:.1f} | "
                   f"**{100 * ph['saved']:+.0f} %** | {rep} | {cu['after_s']:.1f} | "
                   f"{100 * cu['saved']:+.0f} % | {'yes' if cu['limits_held'] else 'no'} |")
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
