#!/usr/bin/env bash
# Write pgo/minimill-core.profdata: build the core instrumented into the active environment,
# run the training jobs, merge what they counted, record the rustc (release and commit: the
# profile is for it alone, pgo/README.md), and build again
# with the new profile. Run from anywhere, in the environment minimill is installed in
# (it leaves minimill installed there editable, `pip install -e .`); takes about ten minutes
# on two cores.
#
# The training jobs: every gcode_samples program on the default machine, every tests/corpus
# program as `minimill simulate --fit` runs it (the real CAM programs, refusals included), and
# one minute of the benchmarks' raster finish (benchmarks/bench_job.py: 2 mm G1 segments,
# the kind of program CAM writes for a pocket or a surface) with the Ø6 mm tool's mode and
# with the rigid tool; the raster and the samples again with cutting off (the drives alone);
# `minimill step`, `bode`, `ballbar` and `lobes` as they run by default. A path that no job
# takes is laid out as cold, so each of the tool's main uses is here. BENCHMARKS.md measures
# the six-minute version of that raster: a job of the kind the profile was made from (said
# there).
set -euo pipefail
shopt -s nullglob
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# (An array, not `ls`: with nullglob a pattern that matches nothing leaves `ls` no argument,
# and it then lists the current folder.)
found=("$(rustc --print sysroot)"/lib/rustlib/*/bin/llvm-profdata)
profdata=${found[0]:-}
if [ -z "$profdata" ] || [ ! -x "$profdata" ]; then
    echo "error: llvm-profdata not found: rustup component add llvm-tools" >&2
    exit 2
fi
raw=$(mktemp -d)
out=$(mktemp -d)
trap 'rm -rf "$raw" "$out"' EXIT

MINIMILL_PGO="generate:$raw" python -m pip install -q --no-deps --force-reinstall -e .
for f in gcode_samples/*.nc; do
    minimill simulate "$f" --out "$out/$(basename "$f")" >/dev/null 2>&1 || true
done
for f in tests/corpus/*.nc tests/corpus/*.ngc tests/corpus/*.gcode tests/corpus/*.tap; do
    extra=()
    case $(basename "$f") in freecad_*) extra=(--machine tests/corpus/freecad_tools.yaml) ;; esac
    minimill simulate "$f" --fit "${extra[@]}" --out "$out/$(basename "$f")" >/dev/null 2>&1 || true
done
python - "$out" <<'PY'
import sys
from pathlib import Path
sys.path.insert(0, "benchmarks")
from bench_job import raster_program
from minimill import Machine, run_job
job = f"{sys.argv[1]}/raster_1min.nc"
open(job, "w").write(raster_program(1.0 / 60.0))
for model in ("modal", "none"):
    run_job(job, Machine.default().with_values({f"axes.{a}.compliance.model": model for a in "xy"}))
# The drives alone (commissioning without cutting: the axes run apart, on two threads).
off = Machine.default().with_values({"cutting.enabled": False})
for program in [job, *sorted(Path("gcode_samples").glob("*.nc"))]:
    run_job(program, off)
PY
# The other commands' physics: step and frequency responses, the ballbar, the lobes.
for cmd in step bode ballbar lobes; do
    minimill "$cmd" >/dev/null 2>&1 || true
done
"$profdata" merge --sparse -o pgo/minimill-core.profdata "$raw"/*.profraw
rustc -vV | grep -E '^(release|commit-hash):' > pgo/rustc-version
python -m pip install -q --no-deps --force-reinstall -e .
echo "pgo/minimill-core.profdata: $(du -k pgo/minimill-core.profdata | cut -f1) kB, for rustc $(sed -n 's/^release: //p' pgo/rustc-version)"
