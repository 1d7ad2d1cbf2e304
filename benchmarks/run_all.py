"""Run every benchmark side by side in one session and print their figures.

    python benchmarks/run_all.py            # the full suite (figures for BENCHMARKS.md)
    python benchmarks/run_all.py --smoke    # tiny sizes: CI checks that every script runs

Each script runs in its own process (so peak-memory figures are per script),
one after the other on the same machine, and the machine (`lscpu` model,
cores, load) is printed first: quote the figures with it. The smoke run
asserts nothing about time; it fails only when a script fails.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: script -> (full arguments, smoke arguments)
SUITE: dict[str, tuple[list[str], list[str]]] = {
    "bench_axis.py": ([], ["--ticks", "20000"]),
    "bench_gcode_plan.py": (["--lines", "1000000", "--repeat", "3"], ["--lines", "3000"]),
    "gcode_parse.py": (["1000000"], ["20000"]),
    "bench_job.py": ([], ["--repeats", "1", "--hours", "0.002", "--only", "slot"]),
    "bench_cutting.py": (["--compliance", "none"], ["--passes", "1", "--compliance", "none"]),
    "bench_lobes.py": ([], ["--speeds", "5", "--repeats", "1"]),
    "bench_sweep.py": ([], ["--runs", "16"]),
    "bench_optimize.py": ([], ["--only", "slot.nc", "--lines", "200", "--repeats", "1"]),
    "bench_cli.py": ([], ["--repeats", "1", str(HERE.parent / "gcode_samples" / "slot.nc")]),
}


def machine() -> str:
    out = subprocess.run(["lscpu"], check=False, capture_output=True, text=True).stdout
    model = next((ln.split(":", 1)[1].strip() for ln in out.splitlines()
                  if ln.startswith("Model name")), platform.processor() or "unknown CPU")
    return (f"{model}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, "
            f"{platform.system()} {platform.release()}, Python {platform.python_version()}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes; only checks that each runs")
    ap.add_argument("only", nargs="*", help="run only these scripts")
    args = ap.parse_args(argv)
    print(f"machine: {machine()}", flush=True)
    failed = []
    for script, (full, smoke) in SUITE.items():
        if args.only and script not in args.only:
            continue
        path = HERE / script
        if not path.exists():
            print(f"== {script}: missing, skipped", flush=True)
            continue
        cmd = [sys.executable, str(path), *(smoke if args.smoke else full)]
        print(f"== {' '.join([script, *cmd[2:]])}", flush=True)
        t0 = time.perf_counter()
        r = subprocess.run(cmd, check=False)
        print(f"   ({time.perf_counter() - t0:.1f} s wall, exit {r.returncode})", flush=True)
        if r.returncode != 0:
            failed.append(script)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
