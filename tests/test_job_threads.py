"""A job without cutting runs its X and Z axes on a second thread (the core's axis passes,
``crates/minimill-core/src/job/axis_pass.rs``); ``MINIMILL_THREADS=1`` in the
environment when the job starts keeps it on one (the serial tick). The two give the
same report and signals to the bit, on the samples and on the three presets' drives.
And the settling figure, taken from the recording's tail, is the first recorded
instant after which every axis stays in position, as a scan of its definition finds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from minimill import Machine, run_job
from minimill.job import settling

SAMPLES = Path(__file__).resolve().parents[1] / "gcode_samples"


def _run(path: Path, machine: Machine, threads: bool, monkeypatch: pytest.MonkeyPatch
         ) -> tuple[dict, dict]:
    if threads:
        monkeypatch.delenv("MINIMILL_THREADS", raising=False)
    else:
        monkeypatch.setenv("MINIMILL_THREADS", "1")
    res = run_job(path, machine)
    return res.report, res.signals


@pytest.mark.parametrize(("sample", "preset"), [
    ("pocket.nc", None), ("parametric.nc", None), ("arcs.nc", "pid"), ("slot.nc", "paper"),
])
def test_the_axes_on_two_threads_give_the_serial_results(
        sample: str, preset: str | None, monkeypatch: pytest.MonkeyPatch) -> None:
    base = Machine.preset(preset) if preset else Machine.default()
    m = base.with_values({"cutting.enabled": False})
    one_report, one = _run(SAMPLES / sample, m, False, monkeypatch)
    two_report, two = _run(SAMPLES / sample, m, True, monkeypatch)
    assert one_report == two_report
    assert sorted(one) == sorted(two)
    for name in one:
        a, b = np.asarray(one[name]), np.asarray(two[name])
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert a.tobytes() == b.tobytes(), name
    # The job is long enough for the passes (2 s chunks) and moved.
    assert one["t"][-1] > 2.0 and one_report["stable"]


def _settled_by_scan(t: np.ndarray, cmd: np.ndarray, act: np.ndarray, tol: float,
                     planned: float, end: float) -> dict:
    """The definition, sample by sample from the end: the last sample at or after the
    planned end with an axis out of position; settled at the next sample."""
    for k in range(len(t) - 1, -1, -1):
        if t[k] < planned:
            break
        if any(abs(c - a) > tol for c, a in zip(cmd[k], act[k], strict=True)):
            if k + 1 >= len(t):
                return {"cycle_time_s": end, "settled": False}
            return {"cycle_time_s": float(t[k + 1]), "settled": True}
    return {"cycle_time_s": max(planned, 0.0), "settled": True}


def test_settling_is_the_first_instant_after_which_every_axis_stays_in_position() -> None:
    m = Machine.default()
    tol = m.to_dict()["servo"]["in_position_tolerance_m"]
    rng = np.random.default_rng(5)
    n = 400
    t = np.arange(n) * 1e-3
    cmd = rng.uniform(0.0, 0.1, (n, 3))
    cases = []
    for last_out in (None, 10, 199, 200, 250, n - 1):
        act = cmd + rng.uniform(-0.5, 0.5, (n, 3)) * tol  # in position
        act[:50] += 3 * tol  # out of position before the planned end only
        if last_out is not None:
            act[last_out, last_out % 3] -= 2 * tol
        cases.append(act)
    for act in cases:
        for planned in (0.0, 0.1995, 0.2, 0.2005, t[-1], 1.0):
            raw = {"signals": {"t": t, "commanded": cmd, "actual": act},
                   "simulated_time_s": float(t[-1]), "completed": True}
            want = _settled_by_scan(t, cmd, act, tol, planned, float(t[-1]))
            assert settling(raw, m, planned) == want, (planned, want)
    raw = {"signals": {"t": t, "commanded": cmd, "actual": cases[0]},
           "simulated_time_s": 0.4, "completed": False}
    assert settling(raw, m, 0.2) == {"cycle_time_s": 0.4, "settled": False}
