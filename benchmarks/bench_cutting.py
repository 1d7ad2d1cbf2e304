"""Speed of a three-axis job with cutting and regeneration (a script, not a test).

    python benchmarks/bench_cutting.py [--passes 12] [--rpm 10000] [--compliance modal] [--json]

The program face-mills the default stock: a plunge, then ``passes`` rows of
60 mm along X at 1 mm depth with a 3 mm step-over (half immersion after the
first full-width slot), alternating direction (up and down milling), a ramp
between rows, at 450 mm/min and S``rpm`` M3. X and Y carry the tool-side
benchmark mode (``compliance.model: modal``, 922 Hz) unless told otherwise,
so every sub-step integrates the mode and reads the delay line.

Measured: wall time of ``run_job`` (parse + plan + simulate + report) and of
the core's ``simulate_job`` alone (the planner's trajectory reused), against
the simulated (cycle) time: the real-time factor is simulated / wall.

    python benchmarks/bench_cutting.py --side-by-side [--minutes 6] [--repeats 3]
                                       [--tools rigid,flexible,off] [--pythonpath DIR]

runs the issue's job instead: the six-minute three-axis raster pocket finish of
``bench_job.py`` (``raster_program``: 2 mm G1 segments, 0.5 mm step-over, 0.3 mm
per layer, F600, S10000) on the default machine with the rigid tool
(``compliance.model: none`` on X and Y), with the Ø6 mm tool's mode (``modal`` on X
and Y, as ``--preset flexible``) and with cutting off (``TOOLS``), each in a fresh process (whole process, interpreter start and
imports included; the bytecode cache warmed first), the three interleaved
``--repeats`` times; medians. It prints the real-time factor of the whole process
and of ``run_job``, by wall time and by the process's CPU time (on a loaded machine
the wall time includes waiting for a CPU), and each tool's CPU cost against
cutting off. ``--against DIR`` runs every tool on a second build as well
(``PYTHONPATH=DIR``, e.g. a copy of main's ``python/`` with its built extension),
interleaved with this one run by run, so both see the same load; ``--env KEY=VALUE``
sets a variable in every child (``MINIMILL_THREADS=1``: one thread).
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

import numpy as np
from minimill import _core
from minimill.config import AXES, Machine
from minimill.gcode import parse_gcode
from minimill.job import cutting_config, run_job, spindle_rpm
from minimill.planner import plan


def program(passes: int, rpm: float) -> str:
    lines = ["(bench_cutting: face milling rows, alternating up/down milling)",
             "G21 G90 G17 G94", f"S{rpm:.0f} M3", "G0 X0 Y3 Z2", "G1 Z-1 F200"]
    x_end = 60.0
    for i in range(passes):
        y = 3.0 + 3.0 * i
        x = x_end if i % 2 == 0 else 0.0
        lines.append(f"G1 X{x:.3f} Y{y:.3f} F450")
        if i + 1 < passes:
            lines.append(f"G1 Y{y + 3.0:.3f} F200")
    lines += ["G0 Z5", "M5", "M2"]
    return "\n".join(lines) + "\n"


#: The tools of ``--side-by-side`` as machine overrides of the default machine, each named
#: explicitly so that the figures keep their meaning whichever tool the default carries:
#: the rigid tool (no tool-side mode, ``--preset rigid``), the Ø6 mm tool's bending mode on X
#: and Y (``compliance.model: modal`` with the default's modal parameters, as ``--preset
#: flexible``), and cutting off.
TOOLS: dict[str, dict[str, object]] = {
    "rigid": {"axes.x.compliance.model": "none", "axes.y.compliance.model": "none"},
    "flexible": {"axes.x.compliance.model": "modal", "axes.y.compliance.model": "modal"},
    "off": {"cutting.enabled": False},
}


#: The ``--side-by-side`` child: ``bench_job``'s figures plus CPU times (on a loaded
#: machine the wall time waits for a CPU; the process's own CPU time much less so).
CHILD = r"""
import json, resource, sys, time
t0, c0 = time.perf_counter(), time.process_time()
from minimill import Machine, run_job
t1, c1 = time.perf_counter(), time.process_time()
overrides = json.loads(sys.argv[2])
res = run_job(sys.argv[1], Machine.default().with_values(overrides) if overrides else None)
t2, c2 = time.perf_counter(), time.process_time()
ru = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"cycle_time_s": res.report["cycle_time_s"], "import_s": t1 - t0,
                  "run_job_s": t2 - t1, "run_job_cpu_s": c2 - c1,
                  "process_cpu_s": ru.ru_utime + ru.ru_stime,
                  "substeps_per_tick": (res.report.get("cutting") or {}).get("substeps_per_tick"),
                  "chatter": (res.report.get("chatter") or {}).get("detected")}))
"""


def run_child(job: Path, pythonpath: str | None, overrides: dict[str, object],
              extra_env: dict[str, str] | None = None) -> dict[str, float]:
    """One fresh process running ``CHILD`` on ``job`` (as ``bench_job.run_child``)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(extra_env or {})
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CHILD, str(job), json.dumps(overrides)], env=env,
                         check=True, capture_output=True, text=True).stdout
    r = json.loads(out.strip().splitlines()[-1])
    r["process_s"] = time.perf_counter() - t0
    return r


def side_by_side(minutes: float, repeats: int, tools: list[str], pythonpath: str | None,
                 as_json: bool, against: str | None = None, env: dict[str, str] | None = None) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_job import raster_program

    # (label, PYTHONPATH): this build, and with --against another build, run interleaved.
    builds = [("this", pythonpath)] + ([("against", against)] if against else [])
    with tempfile.TemporaryDirectory() as tmp:
        job = Path(tmp) / f"raster_{minutes:g}min.nc"
        job.write_text(raster_program(minutes / 60.0))
        for tool in tools:  # warm the bytecode cache (not counted)
            for _, path in builds:
                run_child(job, path, TOOLS[tool], env)
        runs: dict[tuple[str, str], list[dict[str, float]]] = {(b, t): [] for b, _ in builds for t in tools}
        for _ in range(repeats):
            for tool in tools:
                for b, path in builds:
                    runs[(b, tool)].append(run_child(job, path, TOOLS[tool], env))
    rows = []
    for (build, tool), rs in runs.items():
        cycle = float(rs[0]["cycle_time_s"])
        keys = ("process_s", "process_cpu_s", "run_job_s", "run_job_cpu_s", "import_s")
        med = {k: statistics.median(float(r[k]) for r in rs) for k in keys}
        rows.append({
            "build": build,
            "tool": tool,
            "substeps_per_tick": rs[0]["substeps_per_tick"],
            "chatter": rs[0]["chatter"],
            "cycle_time_s": round(cycle, 1),
            **{k: round(v, 3) for k, v in med.items()},
            "realtime_process": round(cycle / med["process_s"], 1),
            "realtime_process_cpu": round(cycle / med["process_cpu_s"], 1),
            "realtime_run_job": round(cycle / med["run_job_s"], 1),
            "realtime_run_job_cpu": round(cycle / med["run_job_cpu_s"], 1),
            "runs_process_s": [round(float(r["process_s"]), 3) for r in rs],
        })
    for r in rows:
        off = next((o for o in rows if o["tool"] == "off" and o["build"] == r["build"]), None)
        if off is not None:
            r["process_cpu_vs_off"] = round(float(r["process_cpu_s"]) / float(off["process_cpu_s"]), 2)
    if as_json:
        print(json.dumps(rows, indent=2))
        return
    print(f"{'build':>8} {'tool':>9} {'sub-steps':>9} {'simulated':>10} {'process':>9} {'x':>7} {'CPU':>7} {'x':>7} "
          f"{'run_job':>8} {'x':>7} {'CPU':>7} {'x':>7} {'CPU vs off':>10}")
    for r in rows:
        print(f"{r['build']:>8} {r['tool']:>9} {r['substeps_per_tick'] or '-':>9} {r['cycle_time_s']:>9.1f}s "
              f"{r['process_s']:>8.2f}s {r['realtime_process']:>6.1f}x {r['process_cpu_s']:>6.2f}s "
              f"{r['realtime_process_cpu']:>6.1f}x {r['run_job_s']:>7.2f}s {r['realtime_run_job']:>6.1f}x "
              f"{r['run_job_cpu_s']:>6.2f}s {r['realtime_run_job_cpu']:>6.1f}x {r.get('process_cpu_vs_off', ''):>10}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--passes", type=int, default=12)
    ap.add_argument("--rpm", type=float, default=10000.0)
    ap.add_argument("--compliance", default="modal", choices=["none", "modal"])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--side-by-side", action="store_true",
                    help="the six-minute raster with each of --tools, whole process (see above)")
    ap.add_argument("--minutes", type=float, default=6.0, help="length of the --side-by-side job")
    ap.add_argument("--repeats", type=int, default=3, help="--side-by-side runs per tool (median)")
    ap.add_argument("--tools", default="rigid,flexible,off", help="--side-by-side tools, of " + ",".join(TOOLS))
    ap.add_argument("--pythonpath", help="--side-by-side: PYTHONPATH of the children (another checkout)")
    ap.add_argument("--against", metavar="DIR",
                    help="--side-by-side: also run each tool with PYTHONPATH=DIR (another build: its python/ "
                         "with the built extension, or the checkout holding it), interleaved with this one")
    ap.add_argument("--env", action="append", default=[], metavar="KEY=VALUE",
                    help="--side-by-side: set in every child's environment (e.g. MINIMILL_THREADS=1)")
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_job import package_path

    args.pythonpath = package_path(args.pythonpath, "--pythonpath")
    args.against = package_path(args.against, "--against")
    if args.side_by_side:
        tools = [t.strip() for t in args.tools.split(",") if t.strip()]
        bad = [t for t in tools if t not in TOOLS]
        if bad or not tools or args.repeats < 1 or not args.minutes > 0:
            ap.error(f"--tools must name some of {', '.join(TOOLS)} (got {args.tools!r}), "
                     "--repeats >= 1 and --minutes > 0")
        if any("=" not in e for e in args.env):
            ap.error(f"--env takes KEY=VALUE (got {args.env!r})")
        env = dict(e.split("=", 1) for e in args.env)
        side_by_side(args.minutes, args.repeats, tools, args.pythonpath, args.json, args.against, env)
        return

    machine = Machine.default().with_values({
        "axes.x.compliance.model": args.compliance,
        "axes.y.compliance.model": args.compliance,
    })
    text = program(args.passes, args.rpm)
    prog = parse_gcode(text, work_offset_mm=machine.work_offset_mm,
                       initial_position_mm=machine.home_mm)
    t0 = time.perf_counter()
    res = run_job(prog, machine)
    wall_job = time.perf_counter() - t0

    traj = plan(prog, machine)
    core_args = ([machine.axis_dict(a) for a in AXES], machine.servo_rate_hz,
            *(np.ascontiguousarray(a, dtype=np.float64)
              for a in (traj.position, traj.velocity, traj.acceleration)),
            np.ascontiguousarray(traj.line, dtype=np.int32),
            np.ascontiguousarray(traj.path, dtype=np.float64),
            np.ascontiguousarray(traj.path_index, dtype=np.int32),
            max(1, round(machine.servo_rate_hz / machine.recording_rate_hz)), machine.seed)
    rpm = spindle_rpm(prog, traj)
    t0 = time.perf_counter()
    _core.simulate_job(*core_args, cutting=cutting_config(machine), spindle_rpm=rpm)
    wall_core = time.perf_counter() - t0
    t0 = time.perf_counter()
    _core.simulate_job(*core_args)
    wall_nocut = time.perf_counter() - t0

    rep = res.report
    sim_t = rep["cycle_time_s"]
    out = {
        "simulated_s": sim_t,
        "cutting_s": rep["cutting"]["cutting_time_s"],
        "substeps_per_tick": rep["cutting"]["substeps_per_tick"],
        "servo_rate_hz": machine.servo_rate_hz,
        "wall_run_job_s": round(wall_job, 3),
        "wall_simulate_job_s": round(wall_core, 3),
        "realtime_factor_run_job": round(sim_t / wall_job, 1),
        "realtime_factor_core": round(sim_t / wall_core, 1),
        "wall_simulate_job_without_cutting_s": round(wall_nocut, 3),
        "removed_volume_mm3": rep["cutting"]["removed_volume_mm3"],
        "peak_force_n": rep["cutting"]["peak_force_n"],
        "chatter": rep["chatter"]["detected"],
        "compliance": args.compliance,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    for k, v in out.items():
        print(f"{k:36s} {v}")


if __name__ == "__main__":
    main()
