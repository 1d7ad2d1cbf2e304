"""Speed of the stability-lobe computation: a 200-speed diagram, parallel across cores.

For each benchmark case (1-DOF milling benchmark: m = 0.03993 kg, f_n = 922 Hz,
ζ = 0.011, 2 teeth, K_t = 6e8, K_n = 2e8 N/m²) the 200 speeds 5000, 5100, …,
24900 rpm are solved by `minimill.chatter.lobes` (first-order semi-discretization,
steps = 40, Rust + rayon on all cores). Run with RAYON_NUM_THREADS=1 to see the
single-core time (the script also runs one case that way itself, in a subprocess).

Usage: python benchmarks/bench_lobes.py [--repeats 3] [--json]

    python benchmarks/bench_lobes.py --default-tool [--json]

times instead the default machine's tool (the Ø6 mm carbide's 10.96 kHz mode in X and Y,
the 2-DOF model, Al7075) over 41 speeds 8000–24000 rpm at steps 20 and rel_tol 1e-6, in a
slot, a/D 0.25 up and a/D 0.25 down milling, without the edge force's pulse and with it at
0.02, 0.0073 (FreeCAD's corpus programs) and 0.004 mm a tooth: the stiff mode's flip lobes,
where the dominant multiplier is nearly defective (the Arnoldi rule of session 35).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np
from minimill import chatter

CASES = [(a, m) for a in (1.0, 0.5, 0.1, 0.05) for m in ("down", "up")]
def grid(speeds: int) -> np.ndarray:
    """`speeds` spindle speeds from 5000 rpm in steps spanning 5000–24900 rpm."""
    return 5000.0 + 19900.0 / max(speeds - 1, 1) * np.arange(speeds)


GRID = grid(200)


def time_case(a: float, milling: str, repeats: int) -> tuple[float, float]:
    modal = chatter.ModalParams.benchmark()
    cut = chatter.CutParams.benchmark(a, milling)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        lob = chatter.lobes(modal, cut, GRID)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), lob.minimum()[1]


#: ``--default-tool``: the cuts and the feeds per tooth (m; 0: the shear-only lobes).
TOOL_CUTS = [(1.0, "down"), (0.25, "up"), (0.25, "down")]
TOOL_FEEDS = [0.0, 0.02e-3, 0.0073e-3, 0.004e-3]


def default_tool(as_json: bool) -> None:
    """The ``--default-tool`` run: one 41-speed diagram per cut and feed, its time and lowest
    critical depth."""
    from minimill.config import Machine

    machine = Machine.default()
    speeds = np.linspace(8000.0, 24000.0, 41)
    rows = []
    for fz in TOOL_FEEDS:
        for a, m in TOOL_CUTS:
            cfg = chatter.LobeConfig.from_machine(machine, "x", a, m).with_cut(feed_per_tooth_m=fz)
            t0 = time.perf_counter()
            lob = chatter.lobes(cfg.modal, cfg.cut, speeds, steps=20, modal_y=cfg.modal_y)
            rows.append({"radial_immersion": a, "milling": m, "feed_per_tooth_mm": fz * 1e3,
                         "seconds": time.perf_counter() - t0,
                         "min_depth_mm": float(np.nanmin(lob.depth_m)) * 1e3})
    if as_json:
        print(json.dumps({"cores": os.cpu_count(), "load_avg": os.getloadavg()[0],
                          "cases": rows}))
        return
    print(f"41-speed lobe diagrams of the default tool, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f}")
    for r in rows:
        print(f"  a/D = {r['radial_immersion']:<5g} {r['milling']:<5s} f_z "
              f"{r['feed_per_tooth_mm']:<7.4g} mm {r['seconds']:7.2f} s   "
              f"(lowest depth {r['min_depth_mm']:.4f} mm)")
    print(f"  total {sum(r['seconds'] for r in rows):.1f} s")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--single", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--speeds", type=int, default=200, help="speeds per diagram (CI smoke: few)")
    ap.add_argument("--default-tool", action="store_true",
                    help="the default machine's tool mode at four feeds (see the module doc)")
    args = ap.parse_args()
    if args.default_tool:
        default_tool(args.json)
        return
    global GRID
    GRID = grid(args.speeds)
    if args.single:  # child process: one core
        t, _ = time_case(1.0, "down", args.repeats)
        print(t)
        return
    rows = []
    for a, m in CASES:
        t, dmin = time_case(a, m, args.repeats)
        rows.append(
            {
                "radial_immersion": a,
                "milling": m,
                "seconds": t,
                "min_depth_mm": dmin * 1e3,
            }
        )
    env = {**os.environ, "RAYON_NUM_THREADS": "1"}
    single = float(
        subprocess.run(
            [sys.executable, __file__, "--single", "--repeats", str(args.repeats),
             "--speeds", str(args.speeds)],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    )
    info = {
        "speeds": len(GRID),
        "cores": os.cpu_count(),
        "load_avg": os.getloadavg()[0],
        "python": platform.python_version(),
        "cases": rows,
        "full_immersion_one_core_s": single,
    }
    if args.json:
        print(json.dumps(info))
        return
    print(
        f"200-speed lobe diagrams, {os.cpu_count()} cores, load average {info['load_avg']:.1f}"
    )
    for r in rows:
        print(
            f"  a/D = {r['radial_immersion']:<5g} {r['milling']:<5s} {r['seconds']:6.2f} s   "
            f"(lowest depth {r['min_depth_mm']:.3f} mm)"
        )
    par = rows[0]["seconds"]
    print(
        f"  a/D = 1 down on one core: {single:.2f} s (parallel speed-up {single / par:.2f}x)"
    )


if __name__ == "__main__":
    main()
