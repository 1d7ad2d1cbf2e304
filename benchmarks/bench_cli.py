"""Whole-process time of the command line on a job (a script, not a test).

    python benchmarks/bench_cli.py [JOB] [--against DIR] [--repeats 11] [--json]
                                   [-- simulate options...]

Runs ``python -m minimill simulate JOB`` (default: the issue's six-minute raster pocket
of ``bench_job.py``, written to a temporary folder, on the default machine) in a fresh
process, stdout and stderr to pipes as a script or CI reads them, ``--repeats`` times
(the bytecode cache warmed first), and prints the median wall time, its spread and the
real-time factor (simulated cycle time / wall). This is the user's figure: interpreter
start, the CLI's imports (typer, rich), the job, the text report and the exit, where
``bench_cutting.py --side-by-side`` times a bare ``run_job`` script.

``--against DIR`` runs a second build too (``PYTHONPATH=DIR``: another checkout or its
``python/`` with the built extension), interleaved run by run so both see the same load,
and checks that both printed the same stdout and stderr to the byte.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_cli(args: list[str], pythonpath: str | None) -> tuple[float, float, str, str]:
    """One fresh ``python -m minimill ARGS``: its wall time, its CPU time (user + system:
    on a loaded machine the wall time includes waiting for a CPU), stdout and stderr."""
    env = dict(os.environ)
    # Without the bytecode cache every child would compile the package again (bench_job's
    # run_child says why this variable may be set here and not at a user's).
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "minimill", *args], env=env, capture_output=True,
                       text=True)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime
    if r.returncode not in (0, 1):  # 1: a verdict of faults, still a finished run
        raise SystemExit(f"minimill {' '.join(args)} exited {r.returncode}:\n{r.stderr}")
    return wall, cpu, r.stdout, r.stderr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("job", nargs="?", help="G-code program (default: the six-minute raster pocket)")
    ap.add_argument("--against", metavar="DIR", help="also run another build (PYTHONPATH=DIR), interleaved")
    ap.add_argument("--repeats", type=int, default=11, help="runs per build (median)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("options", nargs=argparse.REMAINDER, help="after --: more simulate options")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_job import package_path, raster_program

    against = package_path(args.against, "--against")
    builds = [("this", None)] + ([("against", against)] if against else [])
    options = [o for o in args.options if o != "--"]
    with tempfile.TemporaryDirectory() as tmp:
        job = args.job
        if job is None:
            job = str(Path(tmp) / "raster_6min.nc")
            Path(job).write_text(raster_program(0.1))
        cli = ["simulate", job, *options]
        outputs = {b: run_cli(cli, path)[2:] for b, path in builds}  # warms the cache
        walls: dict[str, list[float]] = {b: [] for b, _ in builds}
        cpus: dict[str, list[float]] = {b: [] for b, _ in builds}
        for _ in range(args.repeats):
            for b, path in builds:
                wall, cpu, *printed = run_cli(cli, path)
                walls[b].append(wall)
                cpus[b].append(cpu)
                # The progress bar's line on stderr depends on the job's length (after 1 s),
                # so each run is checked against its own build's first one on stdout only.
                if printed[0] != outputs[b][0]:
                    raise SystemExit(f"{b}: stdout differs between runs")
        cycle = float(json.loads(run_cli([*cli, "--json"], None)[2])["cycle_time_s"])
    rows = [{"build": b, "median_s": round(statistics.median(w), 4), "min_s": round(min(w), 4),
             "max_s": round(max(w), 4), "realtime": round(cycle / statistics.median(w), 1),
             "median_cpu_s": round(statistics.median(cpus[b]), 4),
             "runs_s": [round(x, 4) for x in w]} for b, w in walls.items()]
    same = {"stdout": len({o[0] for o in outputs.values()}) == 1,
            "stderr": len({o[1] for o in outputs.values()}) == 1}
    if args.json:
        print(json.dumps({"cycle_time_s": cycle, "builds": rows, "same_output": same}, indent=2))
        return
    print(f"minimill {' '.join(cli)}: {cycle:.1f} s simulated, {args.repeats} runs per build")
    for r in rows:
        print(f"{r['build']:>8}: median {r['median_s']:.3f} s (min {r['min_s']:.3f}, max "
              f"{r['max_s']:.3f}) = {r['realtime']:.1f}x real time; CPU median {r['median_cpu_s']:.3f} s")
    if against:
        print(f"same stdout: {same['stdout']}, same stderr: {same['stderr']}")


if __name__ == "__main__":
    main()
