"""Speed of the axis core, measured side by side in one run.

1. Closed loop, ns per axis-tick: `_core.simulate_job` (three axes, servo
   5 kHz) following a long back-and-forth trajectory, recording every 1000th
   tick, so the figure is the per-tick physics of the Rust loop (encoder,
   control law, exact step with the friction's switching, metrics, contour
   error), on three machines side by side: the commissioned default (cascade,
   dry friction with Stribeck on sled and motor fed forward, elastic nut: the
   switching path), the default with viscous friction only (the non-switching
   path, elastic nut), and that with the rigid nut; and `_core.closed_loop`
   for one axis of the default recording every tick (12 arrays).
   `--rust` also times the same job without Python at all: the example
   `crates/minimill-core/examples/job_ticks.rs` (built with
   `cargo build --release -p minimill-core --example job_ticks`) on the
   machines' parameters written to a text file, wall and on-CPU time (the
   latter is what the other processes of a loaded machine do not inflate by
   taking the CPU away); the example runs with `MINIMILL_THREADS=1`, the
   serial tick: one thread doing the three axes, the per-axis-tick cost that
   issue 12's aim is about (the axes on two threads, the default since
   b5afd14, change the wall time, not that);
   `--rust-bin PATH` adds another build of that example
   (e.g. of the commit before a change), run interleaved with this one;
   `--rust-only` times only that (no Python loop, no open loop);
   `--standing yz` adds the commissioned default with those axes standing
   at mid-travel (at rest, stuck in static friction, as Y and Z stand
   between a raster's rows; the example's fourth argument, which builds of
   it before session 9 ignore: build an older commit with this example to
   compare).
2. The open-loop case of tests/test_axis_open_loop.py (trapezoidal 0→24 V,
   0→50 N pulse, 0.3 s on a 0.1 ms grid): `minimill.open_loop` against scipy
   `solve_ivp` (DOP853, rtol 1e-9, atol 1e-12, restarted at the input kinks).

Medians of repeated runs. Usage:
python benchmarks/bench_axis.py [--ticks N] [--rust] [--rust-bin PATH ...] [--rust-only] [--repeats K]
                                [--standing AXES]
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import platform
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import minimill
import numpy as np
from minimill import _core
from minimill.config import Machine
from scipy.integrate import solve_ivp

V_KNOTS = ([0.0, 0.02, 0.20, 0.22, 0.30], [0.0, 24.0, 24.0, 0.0, 0.0])
F_KNOTS = ([0.0, 0.05, 0.06, 0.12, 0.13, 0.30], [0.0, 0.0, 50.0, 50.0, 0.0, 0.0])
BREAKS = sorted(set(V_KNOTS[0]) | set(F_KNOTS[0]))


def median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def trajectory(n: int, rate: float, mid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sinusoidal back-and-forth moves (±20 mm around ``mid``, mid-travel, 0.5–0.8 Hz)."""
    t = np.arange(n) / rate
    f = np.array([0.5, 0.65, 0.8])
    w = 2 * np.pi * f
    pos = mid + 0.02 * np.sin(w * t[:, None])
    vel = 0.02 * w * np.cos(w * t[:, None])
    acc = -0.02 * w**2 * np.sin(w * t[:, None])
    return pos, vel, acc


def variants() -> dict[str, Machine]:
    """The machines of the job figure (module doc), by name."""
    m = Machine.default()
    # The default without dry friction (the viscous parts stay), without its feed-forward.
    viscous = {f"axes.{a}.{k}": 0.0 for a in "xyz" for k in (
        "friction.sled_coulomb_n", "friction.sled_breakaway_n", "friction.motor_coulomb_nm",
        "friction.motor_breakaway_nm", "controller.friction_compensation")}
    rigid = {f"axes.{a}.axial.model": "rigid" for a in "xyz"}
    return {"commissioned default (dry friction, elastic nut)": m,
            "viscous friction only, elastic nut": m.with_values(viscous),
            "viscous friction only, rigid nut": m.with_values({**viscous, **rigid})}


def _leaves(d: dict, prefix: str) -> Iterator[tuple[str, object]]:
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def params_text(machine: Machine) -> str:
    """The machine's axes as the `job_ticks` example reads them (`x.motor.resistance_ohm = 1.33`)."""
    lines = [f"servo_rate_hz = {machine.servo_rate_hz!r}"]
    for a in "xyz":
        for k, v in _leaves(machine.axis_dict(a), f"{a}."):
            if isinstance(v, list):  # a table (the lead error): the example reads none
                continue
            lines.append(f"{k} = {str(v).lower() if isinstance(v, bool) else v!r}".replace("'", ""))
    return "\n".join(lines) + "\n"


def bench_rust(bins: list[Path], n: int, repeats: int, standing: str = "") -> None:
    """Time the `job_ticks` example builds `bins` on every machine, interleaved, medians
    (and on the default with the axes `standing` at rest, if any)."""
    with tempfile.TemporaryDirectory() as tmp:
        files = {}
        for name, machine in variants().items():
            f = Path(tmp) / f"{len(files)}.txt"
            f.write_text(params_text(machine))
            files[name] = (f, "")
        if standing:
            first = next(iter(variants()))
            files[f"{first}, {standing.upper()} standing"] = (files[first][0], standing)
        for name, (f, still) in files.items():
            runs: dict[tuple[Path, str], list[float]] = {}
            for _ in range(repeats):
                for b in bins:
                    out = subprocess.run([str(b), str(f), str(n), "1", still], check=True,
                                         capture_output=True, text=True,
                                         env={**os.environ, "MINIMILL_THREADS": "1"}).stdout
                    for ln in out.splitlines():
                        what = "on-CPU" if "on-CPU" in ln else "wall"
                        runs.setdefault((b, what), []).append(float(ln.split()[1]))
            for (b, what), ts in runs.items():
                print(f"pure Rust loop (job_ticks, 3 axes, {n} ticks), {name}, {b}: "
                      f"{statistics.median(ts):.1f} ns per axis-tick {what} "
                      f"(runs {', '.join(f'{t:.1f}' for t in ts)})")


def bench_job(machine: Machine, n: int, repeats: int = 5) -> float:
    rate = machine.servo_rate_hz
    sleds = [machine.axis_dict(a)["sled"] for a in "xyz"]
    lo = np.array([s["min_limit_m"] for s in sleds])
    hi = np.array([s["max_limit_m"] for s in sleds])
    pos, vel, acc = trajectory(n, rate, 0.5 * (lo + hi))
    path = np.array([lo, hi])
    line = np.ones(n, dtype=np.int32)
    idx = np.zeros(n, dtype=np.int32)
    axes = [machine.axis_dict(a) for a in "xyz"]

    def run() -> None:
        r = _core.simulate_job(axes, rate, pos, vel, acc, line, path, idx, 1000, 0, None)
        assert r["completed"], r["faults"]

    return median_time(run, repeats) / (3 * n) * 1e9


def bench_closed_loop(machine: Machine, n: int) -> float:
    # The X column of the same moves, around X mid-travel (55 mm).
    mid = np.full(3, 0.055)
    pos, vel, acc = (np.ascontiguousarray(a[:, 0])
                     for a in trajectory(n, machine.servo_rate_hz, mid))
    ax = machine.axis_dict("x")
    return median_time(lambda: _core.closed_loop(ax, machine.servo_rate_hz, pos, vel, acc), 5) / n * 1e9


def scipy_open_loop(p: dict, t: np.ndarray) -> np.ndarray:
    mo, co, sc, sl = p["motor"], p["coupling"], p["screw"], p["sled"]
    R, L = mo["resistance_ohm"], mo["inductance_h"]
    kt, ke = mo["torque_constant_nm_per_a"], mo["back_emf_v_s_per_rad"]
    Jm, bm = mo["rotor_inertia_kg_m2"], mo["viscous_damping_nm_s_per_rad"]
    kc, bc = co["stiffness_nm_per_rad"], co["damping_nm_s_per_rad"]
    r = sc["lead_m"] / (2 * math.pi)
    Jeq = sc["inertia_kg_m2"] + sl["mass_kg"] * r**2
    bl = sl["viscous_damping_n_s_per_m"]

    def f(tt: float, x: np.ndarray) -> list[float]:
        i, thm, wm, ths, ws = x
        V, F = np.interp(tt, *V_KNOTS), np.interp(tt, *F_KNOTS)
        Tc = kc * (thm - ths) + bc * (wm - ws)
        return [(V - R * i - ke * wm) / L, wm, (kt * i - Tc - bm * wm) / Jm, ws,
                (Tc - r**2 * bl * ws - r * F) / Jeq]

    x = np.zeros(5)
    out = np.empty((5, len(t)))
    out[:, 0] = x
    for a, b in itertools.pairwise(BREAKS):
        sel = np.flatnonzero((t > a) & (t <= b + 1e-15))
        sol = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-9, atol=1e-12, t_eval=t[sel])
        out[:, sel] = sol.y
        x = sol.y[:, -1]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=2_000_000, help="ticks per closed-loop run")
    ap.add_argument("--rust", action="store_true", help="also time the job_ticks example (pure Rust)")
    ap.add_argument("--rust-bin", type=Path, action="append", default=[],
                    help="another job_ticks build to time beside this one (implies --rust)")
    ap.add_argument("--rust-only", action="store_true",
                    help="time only the job_ticks builds (implies --rust)")
    ap.add_argument("--repeats", type=int, default=5, help="interleaved runs of each job_ticks build")
    ap.add_argument("--standing", default="", metavar="AXES",
                    help="also time the default with these axes standing at rest (e.g. yz)")
    args = ap.parse_args()
    cpu = next((ln.split(":", 1)[1].strip() for ln in subprocess.run(
        ["lscpu"], check=False, capture_output=True, text=True).stdout.splitlines() if ln.startswith("Model name")),
        platform.processor())
    print(f"machine: {cpu}, {platform.system()} {platform.release()}, Python {platform.python_version()}")
    load = subprocess.run(["uptime"], check=False, capture_output=True, text=True).stdout.strip()
    print(f"load: {load}")
    m = Machine.default()
    n = args.ticks
    if args.rust or args.rust_bin or args.rust_only:
        root = Path(__file__).resolve().parents[1]
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "minimill-core", "--example",
                        "job_ticks"], check=True, cwd=root)
        bench_rust([*args.rust_bin, root / "target" / "release" / "examples" / "job_ticks"], n,
                   args.repeats, args.standing)
        if args.rust_only:
            return
    # Interleaved, so that each median's samples see the same load.
    cases = variants()
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(5):
        for name, machine in cases.items():
            times[name].append(bench_job(machine, n, repeats=1))
    for name, ts in times.items():
        print(f"closed loop, simulate_job (3 axes, {n} ticks, record every 1000), {name}: "
              f"{statistics.median(ts):.1f} ns per axis-tick (runs {', '.join(f'{t:.1f}' for t in ts)})")
    cl_ns = bench_closed_loop(m, n)
    print(f"closed loop, closed_loop (1 axis, {n} ticks, every tick recorded): {cl_ns:.1f} ns per axis-tick")

    # The open-loop case on the drive scipy_open_loop writes out: viscous friction, rigid nut.
    m = variants()["viscous friction only, rigid nut"]
    t = np.linspace(0.0, 0.3, 3001)
    V, F = np.interp(t, *V_KNOTS), np.interp(t, *F_KNOTS)
    ours = median_time(lambda: minimill.open_loop(m, "x", t, V, F), 21)
    ref = median_time(lambda: scipy_open_loop(m.axis_dict("x"), t), 3)
    err = np.max(np.abs(minimill.open_loop(m, "x", t, V, F).current - scipy_open_loop(m.axis_dict("x"), t)[0]))
    print(f"open loop (test 2 case, 3001 samples): minimill {ours * 1e3:.3f} ms, scipy DOP853 rtol 1e-9 "
          f"{ref * 1e3:.1f} ms, ratio {ref / ours:.0f}x (current agreement {err:.1e} A)")


if __name__ == "__main__":
    main()
