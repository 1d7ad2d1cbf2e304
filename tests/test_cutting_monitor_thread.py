"""A job with cutting runs the chatter monitor's analysis on a worker thread
(``crates/minimill-core/src/cutting/monitor_feed.rs``): the tick hands it the vibration
samples in batches, and the summary waits for it; and the height map's removal on another
(``cutting/stock/behind.rs``: the tick's probes read what the inline removal leaves).
``MINIMILL_THREADS=1`` keeps both inline. The two give the same report, signals, per-line table and stock map to
the bit: on the chattering sample (chatter declared, windows flagged on its lines) and
on the pocket and slot samples (stable cuts, windows on many lines)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from minimill import Machine, run_job
from minimill.job import JobResult

SAMPLES = Path(__file__).resolve().parents[1] / "gcode_samples"


def _run(path: Path, threads: bool, monkeypatch: pytest.MonkeyPatch) -> JobResult:
    if threads:
        monkeypatch.delenv("MINIMILL_THREADS", raising=False)
    else:
        monkeypatch.setenv("MINIMILL_THREADS", "1")
    return run_job(path, Machine.default())


@pytest.mark.parametrize("sample", ["chatter.nc", "pocket.nc", "slot.nc"])
def test_the_monitor_on_its_worker_gives_the_inline_results(
        sample: str, monkeypatch: pytest.MonkeyPatch) -> None:
    one = _run(SAMPLES / sample, False, monkeypatch)
    two = _run(SAMPLES / sample, True, monkeypatch)
    assert one.report == two.report
    assert one.lines.rows == two.lines.rows
    assert sorted(one.signals) == sorted(two.signals)
    for name in one.signals:
        a, b = np.asarray(one.signals[name]), np.asarray(two.signals[name])
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert a.tobytes() == b.tobytes(), name
    assert one.stock is not None and two.stock is not None
    assert np.asarray(one.stock["top_m"]).tobytes() == np.asarray(two.stock["top_m"]).tobytes()
    # Long enough for many batches of the worker (2048 samples, ≈ 230 ticks) and windows.
    chatter = one.report["chatter"]
    assert one.report["cycle_time_s"] > 3.0 and chatter["windows"] >= 10
    if sample == "chatter.nc":
        assert chatter["detected"] and any(r["chatter"] for r in one.lines.rows)
