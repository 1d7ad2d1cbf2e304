"""`simulate --out DIR --no-html`: the run folder without report.html (trial finding F13: its
stability-lobe diagram is most of `--out`'s time), which `minimill report DIR` writes later
from the folder alone."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from minimill import report_schema

ROOT = Path(__file__).resolve().parent.parent
SLOT = ROOT / "gcode_samples" / "slot.nc"


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "minimill", *args], capture_output=True,
                          text=True, env=dict(os.environ), cwd=ROOT, timeout=600)


def test_no_html_leaves_report_html_out_and_report_writes_it_later(tmp_path: Path) -> None:
    out = tmp_path / "slot"
    r = _cli("simulate", str(SLOT), "--out", str(out), "--no-html")
    assert r.returncode == 0, r.stderr
    names = {p.name for p in out.iterdir()}
    assert "report.html" not in names
    assert {"report.json", "signals.npz", "scene.npz", "machine.yaml", "axes.png"} <= names
    # The printed list is what was written.
    listed = r.stdout.strip().splitlines()[-1]
    assert listed.startswith(f"wrote {out}/:") and "report.html" not in listed
    report_schema.check(json.loads((out / "report.json").read_text()))
    r = _cli("report", str(out), "--no-plots")
    assert r.returncode == 0, r.stderr
    html = (out / "report.html").read_text()
    assert html.startswith("<!DOCTYPE html>") or html.lstrip().lower().startswith("<!doctype html")
    assert "slot.nc" in html
