"""Import cost (issue 12): a job run loads only what it uses.

``import minimill`` and ``run_job`` without text output must not load the
modules a job does not need — rich (the text report), yaml (machine files),
matplotlib and scipy (plots, analysis), minimill.dynamics (open_loop /
step_response), minimill.chatter, the per-operation table (no cutting
here) — since every whole-process run pays for them. Checked in a fresh interpreter; the lazy names still resolve."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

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
