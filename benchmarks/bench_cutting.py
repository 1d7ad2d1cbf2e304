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
"""

from __future__ import annotations

import argparse
import json
import time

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--passes", type=int, default=12)
    ap.add_argument("--rpm", type=float, default=10000.0)
    ap.add_argument("--compliance", default="modal", choices=["none", "modal"])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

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
