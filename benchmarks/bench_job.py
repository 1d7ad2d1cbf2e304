"""Whole-process speed and peak memory of simulated jobs (a script, not a test).

    python benchmarks/bench_job.py [--repeats 3] [--hour-repeats 1] [--hours 1.0]
                                   [--skip-hour] [--only NAME] [--no-cutting]
                                   [--recording-hz HZ] [--pythonpath DIR] [--against DIR]
                                   [--json]

Every job runs in a fresh ``python`` subprocess that imports minimill, runs
``minimill.run_job`` (parse + plan + simulate + report) on the default machine
(5 kHz servo, 1 kHz recording, cutting on) and prints its figures; the parent
times the whole subprocess. Reported per job (medians over the repeats):

- simulated seconds per wall second of the whole process (cycle time / wall
  time from process start to exit, interpreter start and imports included) —
  the aim is ≥ 1000× for three axes (≥ 100× with cutting and regeneration);
- the same for ``run_job`` alone (imports excluded), on wall time and on the
  main thread's CPU time (``time.thread_time`` around ``run_job``: what the
  other processes of a loaded machine do not inflate by taking the CPU away,
  and without the OpenBLAS worker thread that numpy starts, which spins for
  ≈ 0.1 s of CPU after the import on a core of its own);
- peak RSS (``resource.getrusage(RUSAGE_SELF).ru_maxrss`` in the child) —
  the aim for a one-hour job is ≤ 300 MB with the default recording.

Jobs: every ``gcode_samples/*.nc`` and a generated ``--hours`` long raster
finish (``raster_program``): 2 mm ``G1`` segments along X at F600 over the
default stock (60 × 40 mm), 0.5 mm step-over, 0.3 mm deeper per layer, so the
6 mm tool cuts a 0.5 mm wide crescent on every row.

``--pythonpath DIR`` runs the children on another checkout's ``python/``
(e.g. the commit before a change, with its own built ``_core``), to measure
before and after on the same machine; ``--against DIR`` runs every job on
both, the runs interleaved (before, after, before, …) so that a shared
machine's changing load falls alike on both, and prints the ratios. The CPU
time (the child's user + system time) is printed beside the wall time: on a
loaded machine it spreads less.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from minimill import Machine, run_job
t1 = time.perf_counter()
overrides = json.loads(sys.argv[2])
machine = Machine.default().with_values(overrides) if overrides else None
c1 = time.thread_time()
res = run_job(sys.argv[1], machine)
c2 = time.thread_time()
t2 = time.perf_counter()
print(json.dumps({
    "cycle_time_s": res.report["cycle_time_s"],
    "stable": res.report["stable"],
    "import_s": t1 - t0,
    "run_job_s": t2 - t1,
    "run_job_cpu_s": c2 - c1,
    "recorded_samples": int(len(res.signals["t"])),
    "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    "cpu_s": (lambda r: r.ru_utime + r.ru_stime)(resource.getrusage(resource.RUSAGE_SELF)),
}))
"""


def raster_program(hours: float) -> str:
    """A raster finish of the default stock lasting about ``hours`` (see the module doc)."""
    feed, seg, x_len, y0, y1, step, depth = 600.0, 2.0, 60.0, 5.0, 45.0, 0.5, 0.3
    row_s = x_len / (feed / 60.0) + step / (feed / 60.0)
    rows = max(1, round(hours * 3600.0 / row_s))
    per_layer = int((y1 - y0) / step) + 1
    out = ["(bench_job: raster finish, 2 mm G1 segments, 0.5 mm step-over, 0.3 mm per layer)",
           "G21 G90 G17 G94 G54", "T1 M6", "S10000 M3", "G0 Z5", f"G0 X0 Y{y0:.3f}"]
    row = 0
    layer = 0
    while row < rows:
        layer += 1
        z = -depth * layer
        out += ["G0 Z1", f"G0 X0 Y{y0:.3f}", f"G1 Z{z:.3f} F200"]
        x_dir = 1
        for i in range(min(per_layer, rows - row)):
            y = y0 + step * i
            if i:
                out.append(f"G1 Y{y:.3f} F{feed:.0f}")
            n_seg = int(x_len / seg)
            for j in range(1, n_seg + 1):
                x = seg * j if x_dir > 0 else x_len - seg * j
                out.append(f"G1 X{x:.3f}" + (f" F{feed:.0f}" if j == 1 else ""))
            x_dir = -x_dir
            row += 1
    out += ["G0 Z5", "M5", "M2"]
    return "\n".join(out) + "\n"


def package_path(path: str | None, flag: str) -> str | None:
    """``path`` as a PYTHONPATH holding ``minimill``: the folder itself, or its ``python/``
    (a checkout's root). Anything else exits with a message: a PYTHONPATH without the
    package would let the child import this checkout's installed one, and a side-by-side
    run would silently compare the build with itself."""
    if path is None:
        return None
    for p in (Path(path), Path(path) / "python"):
        if (p / "minimill" / "__init__.py").is_file():
            return str(p)
    raise SystemExit(f"{flag} {path}: no minimill package there or in its python/")


def run_child(job: Path, pythonpath: str | None, overrides: dict[str, object]) -> dict[str, float]:
    env = dict(os.environ)
    # An installed package imports from its bytecode cache; with PYTHONDONTWRITEBYTECODE set
    # (some CI and sandbox shells set it) every child would compile every module from source
    # again, ≈ 0.1–0.3 s that no user's run pays. `measure` warms the cache first.
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CHILD, str(job), json.dumps(overrides)], env=env, check=True,
                         capture_output=True, text=True, cwd=ROOT).stdout
    wall = time.perf_counter() - t0
    r = json.loads(out.strip().splitlines()[-1])
    r["process_s"] = wall
    return r


def measure(job: Path, repeats: int, pythonpath: str | None,
            overrides: dict[str, object]) -> dict[str, float | str]:
    return measure_side_by_side(job, repeats, [pythonpath], overrides)[0]


def measure_side_by_side(job: Path, repeats: int, pythonpaths: list[str | None],
                         overrides: dict[str, object]) -> list[dict[str, float | str]]:
    """``repeats`` runs of ``job`` on every PYTHONPATH, interleaved (a, b, a, b, …) so that
    the machine's load drifts alike over all of them; medians per PYTHONPATH."""
    for path in pythonpaths:
        run_child(job, path, overrides)  # writes the bytecode cache (not counted)
    runs: list[list[dict[str, float]]] = [[] for _ in pythonpaths]
    for _ in range(repeats):
        for i, path in enumerate(pythonpaths):
            runs[i].append(run_child(job, path, overrides))
    return [_summary(job, r) for r in runs]


def _summary(job: Path, runs: list[dict[str, float]]) -> dict[str, float | str]:
    med = {k: statistics.median(float(r[k]) for r in runs)
           for k in ("process_s", "run_job_s", "run_job_cpu_s", "import_s", "peak_rss_mb", "cpu_s")}
    cycle = float(runs[0]["cycle_time_s"])
    return {
        "job": job.name,
        "cycle_time_s": cycle,
        "stable": bool(runs[0]["stable"]),
        "recorded_samples": int(runs[0]["recorded_samples"]),
        "process_s": round(med["process_s"], 3),
        "import_s": round(med["import_s"], 3),
        "run_job_s": round(med["run_job_s"], 3),
        "run_job_cpu_s": round(med["run_job_cpu_s"], 3),
        "cpu_s": round(med["cpu_s"], 3),
        "realtime_process": round(cycle / med["process_s"], 1),
        "realtime_run_job": round(cycle / med["run_job_s"], 1),
        "realtime_run_job_cpu": round(cycle / med["run_job_cpu_s"], 1),
        "peak_rss_mb": round(med["peak_rss_mb"], 1),
        "repeats": len(runs),
    }


def _line(r: dict[str, float | str], tag: str = "") -> str:
    return (f"{r['job']:>16}{tag}: {r['cycle_time_s']:8.1f} s simulated, process {r['process_s']:7.2f} s "
            f"({r['realtime_process']:6.1f}x; run_job {r['realtime_run_job']:6.1f}x, "
            f"on its thread's CPU {r['realtime_run_job_cpu']:6.1f}x, "
            f"imports {r['import_s']:.2f} s, CPU {r['cpu_s']:.2f} s), peak RSS {r['peak_rss_mb']:6.1f} MB, "
            f"{r['recorded_samples']} recorded")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3, help="runs per sample job (median)")
    ap.add_argument("--hour-repeats", type=int, default=1, help="runs of the long job (median)")
    ap.add_argument("--hours", type=float, default=1.0, help="length of the generated job")
    ap.add_argument("--skip-hour", action="store_true", help="sample jobs only")
    ap.add_argument("--only", help="run only the jobs whose name contains this")
    ap.add_argument("--pythonpath", help="PYTHONPATH of the children (another checkout)")
    ap.add_argument("--against", metavar="DIR",
                    help="also run every job on PYTHONPATH DIR (the 'before' checkout), interleaved "
                         "with the runs on --pythonpath, and print both and their ratio")
    ap.add_argument("--no-cutting", action="store_true", help="cutting.enabled: false (axes only)")
    ap.add_argument("--recording-hz", type=float, help="recording.rate_hz (default machine: 1000)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args(argv)
    args.pythonpath = package_path(args.pythonpath, "--pythonpath")
    args.against = package_path(args.against, "--against")

    overrides: dict[str, object] = {}
    if args.no_cutting:
        overrides["cutting.enabled"] = False
    if args.recording_hz:
        overrides["recording.rate_hz"] = args.recording_hz
    jobs = [(p, args.repeats) for p in sorted((ROOT / "gcode_samples").glob("*.nc"))]
    with tempfile.TemporaryDirectory() as tmp:
        if not args.skip_hour:
            long_job = Path(tmp) / f"raster_{args.hours:g}h.nc"
            long_job.write_text(raster_program(args.hours))
            jobs.append((long_job, args.hour_repeats))
        rows = []
        print(f"load average at start: {os.getloadavg()[0]:.2f}", file=sys.stderr, flush=True)
        for job, repeats in jobs:
            if args.only and args.only not in job.name:
                continue
            if args.against:
                before, after = measure_side_by_side(job, repeats, [args.against, args.pythonpath],
                                                     overrides)
                rows.append({"before": before, "after": after,
                             "ratio_process": round(float(before["process_s"]) / float(after["process_s"]), 3),
                             "ratio_cpu": round(float(before["cpu_s"]) / float(after["cpu_s"]), 3),
                             "ratio_run_job_cpu": round(float(before["run_job_cpu_s"])
                                                        / float(after["run_job_cpu_s"]), 3)})
                if not args.json:
                    print(_line(before, " before"), flush=True)
                    print(_line(after, "  after"), flush=True)
                    print(f"{'':>16}  whole process {rows[-1]['ratio_process']:.2f}x faster, "
                          f"CPU {rows[-1]['ratio_cpu']:.2f}x less, run_job's thread CPU "
                          f"{rows[-1]['ratio_run_job_cpu']:.2f}x less", flush=True)
                continue
            rows.append(measure(job, repeats, args.pythonpath, overrides))
            if not args.json:
                print(_line(rows[-1]), flush=True)
        print(f"load average at end: {os.getloadavg()[0]:.2f}", file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
