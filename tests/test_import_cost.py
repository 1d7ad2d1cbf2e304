"""Import cost (issue 12): a job run loads only what it uses.

``import minimill`` and ``run_job`` without text output must not load the
modules a job does not need — rich (the text report), yaml (machine files),
matplotlib and scipy (plots, analysis), minimill.dynamics (open_loop /
step_response), minimill.chatter, the per-operation table (no cutting
here) — since every whole-process run pays for them. Checked in a fresh interpreter; the lazy names still resolve."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, sys
from minimill import Machine, run_job
m = Machine.default().with_values({"cutting.enabled": False})
run_job(sys.argv[1], m)
heavy = ("rich", "yaml", "matplotlib", "scipy", "minimill.dynamics", "minimill.chatter",
         "minimill.operations")
loaded = sorted(n for n in heavy if n in sys.modules)
import minimill
lazy_ok = callable(minimill.open_loop) and callable(minimill.step_response)
print(json.dumps({"loaded": loaded, "lazy_ok": lazy_ok}))
"""


def test_a_job_run_loads_no_optional_module() -> None:
    r = subprocess.run([sys.executable, "-c", CHILD, str(ROOT / "gcode_samples" / "slot.nc")],
                       capture_output=True, text=True, timeout=300, check=True)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["loaded"] == []
    assert out["lazy_ok"]


# The job's own start (issue 13: the whole process is the figure): what the import and a
# cutting job on the default machine leave unloaded or undone, each a module or a design a
# job never uses (the placement's fitting dataclasses, the canned cycles, the seed drive of
# the paper preset), and every public name still there, the lazy ones included.
JOB_START = r"""
import json, sys
from minimill import Machine, run_job
after_import = sorted(sys.modules)
run_job(sys.argv[1], Machine.default())
unused = ("minimill.placement", "minimill.gcode.cycles")
loaded = sorted(n for n in unused if n in sys.modules)
from minimill import config
import minimill
names = list(minimill.__all__) + list(minimill._LAZY_MODULES) + list(minimill._LAZY_ATTRS)
missing = [n for n in names if getattr(minimill, n, None) is None]
from minimill import placement, workpiece
moved = ("parse_options", "stock_work_mm", "stock_warnings")
print(json.dumps({
    "third_party": sorted({n.split(".")[0] for n in after_import} & {"rich", "typer", "yaml",
                                                                      "matplotlib", "scipy"}),
    "loaded": loaded,
    "seed_designed": config._seed_drive_keys.cache_info().currsize,
    "missing": missing,
    "placement_keeps": all(getattr(placement, n) is getattr(workpiece, n) for n in moved)
                       and all(callable(getattr(placement, n)) for n in
                               ("place", "program_extents", "fit_offset", "check_fits",
                                "explain_soft_limit", "parse_offset", "Frame", "Extents",
                                "Placement", "PlacementError")),
}))
"""


def test_a_cutting_job_leaves_the_placement_the_cycles_and_the_seed_drive_alone() -> None:
    r = subprocess.run([sys.executable, "-c", JOB_START, str(ROOT / "gcode_samples" / "slot.nc")],
                       capture_output=True, text=True, timeout=300, check=True)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out == {"third_party": [], "loaded": [], "seed_designed": 0, "missing": [],
                   "placement_keeps": True}


def test_the_lazy_parts_load_when_used() -> None:
    """A canned cycle imports the cycles on its block; the paper preset designs the seed's
    drive on first use, once, the same values on every call."""
    from minimill import config, parse_gcode

    program = parse_gcode("G21 G90 G17 G0 Z5\nG81 X1 Y1 Z-1 R1 F100\nG80\n")
    assert "minimill.gcode.cycles" in sys.modules
    assert [m.kind for m in program.moves].count("feed") == 1
    first = config.Machine.preset("paper").to_dict()
    assert config.Machine.preset("paper").to_dict() == first
    assert first["axes"]["x"]["controller"]["type"] == "pid"


# Threads of this process after the import, and what the environment says: the
# kernel's count (/proc/self/task), not minimill's, so the check is independent.
THREADS = r"""
import json, os, sys
{pre}
import minimill
print(json.dumps({{"threads": len(os.listdir("/proc/self/task")),
                   "env": os.environ.get("OPENBLAS_NUM_THREADS")}}))
"""


BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def _clean_env(**env: str) -> dict[str, str]:
    return {**{k: v for k, v in os.environ.items() if k not in BLAS_THREADS}, **env}


def _threads_after_import(pre: str = "", **env: str) -> dict:
    r = subprocess.run([sys.executable, "-c", THREADS.format(pre=pre)], capture_output=True, text=True,
                       timeout=120, check=True, env=_clean_env(**env))
    return json.loads(r.stdout.strip().splitlines()[-1])


def _skip_unless_numpy_alone_starts_threads() -> None:
    if not os.path.isdir("/proc/self/task"):
        pytest.skip("needs Linux's /proc")
    r = subprocess.run([sys.executable, "-c", "import os, numpy; print(len(os.listdir('/proc/self/task')))"],
                       capture_output=True, text=True, timeout=120, check=True, env=_clean_env())
    if int(r.stdout.strip()) <= 1:
        pytest.skip("this numpy starts no BLAS threads here (one CPU, or not OpenBLAS)")


def test_import_minimill_starts_no_blas_threads_and_leaves_the_environment() -> None:
    """numpy's OpenBLAS would start a worker per extra CPU that spins ≈ 0.1 s;
    minimill loads it with one thread and takes its variable out again."""
    _skip_unless_numpy_alone_starts_threads()
    out = _threads_after_import()
    assert out == {"threads": 1, "env": None}


def test_a_users_blas_thread_count_is_kept() -> None:
    _skip_unless_numpy_alone_starts_threads()
    # The user's own count: OpenBLAS starts that many threads (the caller's included).
    assert _threads_after_import(OPENBLAS_NUM_THREADS="2") == {"threads": 2, "env": "2"}
    assert _threads_after_import(OMP_NUM_THREADS="2")["threads"] == 2
    # numpy imported before minimill: left as numpy loaded it.
    assert _threads_after_import(pre="import numpy")["threads"] > 1


# The command line's own start (issue 13): `minimill simulate` with stderr on a pipe and no
# option loads neither rich's live display (it draws nothing on a pipe), nor the placement
# (no offset), nor the --fail-on parser, and typer builds the one command it runs; the
# console script, which owns its process, froze its imports' objects (`cli.main`).
CLI_START = r"""
import json, sys
import typer.main
built = []
get_command = typer.main.get_command
typer.main.get_command = lambda app: built.append(len(app.registered_commands)) or get_command(app)
sys.argv = ["minimill", "simulate", sys.argv[1]]
from minimill.cli import main
try:
    main()
except SystemExit as e:
    code = e.code
unused = ("rich.progress", "rich.live", "minimill.placement", "minimill.fail_on",
          "minimill.report_schema")
import gc
print(json.dumps({"code": code, "loaded": [n for n in unused if n in sys.modules],
                  "built": built, "frozen": gc.get_freeze_count() > 0}))
"""


def test_simulate_on_a_pipe_loads_no_live_display_placement_or_checks() -> None:
    r = subprocess.run([sys.executable, "-c", CLI_START, str(ROOT / "gcode_samples" / "slot.nc")],
                       capture_output=True, text=True, timeout=300, check=True)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out == {"code": 0, "loaded": [], "built": [1], "frozen": True}
