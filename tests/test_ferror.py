"""The following-error limit (LinuxCNC's FERROR / MIN_FERROR) against the law as LinuxCNC
documents it: a joint faults when |commanded − feedback| passes
max(MIN_FERROR, FERROR·|v|/v_max), v the commanded speed.

The core judges it at every tick (its test by hand: `metrics.rs`,
`following_error_limit_by_hand`); the reference here is the same law applied in numpy to the
signals recorded at every tick, written from LinuxCNC's documentation, not from the code.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from minimill.config import AXES, Machine
from minimill.job import run_job

SAMPLES = sorted((Path(__file__).resolve().parents[1] / "gcode_samples").glob("*.nc"))


def _law_first_pass(signals: dict, machine: Machine, axis: int) -> tuple[float, float] | None:
    """The law applied here, from the recorded signals alone: the first sample whose
    |commanded − encoder| passes max(MIN_FERROR, FERROR·|v|/v_max), v the commanded
    position's gradient; (time, error) or None."""
    lim = machine.axis_dict(AXES[axis])["limits"]
    t = np.asarray(signals["t"])
    cmd = np.asarray(signals["commanded"])[:, axis]
    err = np.abs(cmd - np.asarray(signals["encoder"])[:, axis])
    v = np.abs(np.gradient(cmd, t))
    limit = np.maximum(lim["min_ferror_m"], lim["ferror_m"] * v / lim["max_velocity_m_per_s"])
    over = np.flatnonzero(err > limit)
    return (float(t[over[0]]), float(err[over[0]])) if over.size else None


def test_the_limit_scales_with_the_commanded_speed_and_floors_at_min_ferror(tmp_path: Path) -> None:
    """A cascade without its velocity feed-forward and a slow position loop (kp_pos
    100 /s: a ramp followed with a lag of 10 ms, v·10 ms of error at speed v) on a 40 mm
    move at 150 mm/s: 1.5 mm of error at speed. The error (v·10 ms) passes the floor
    MIN_FERROR = 0.25 mm at ≈ 25–35 mm/s, where the speed's share of the limit
    (1 mm · v/250 mm/s, 0.14 mm at 35 mm/s) is still below it. The core judges it at every
    tick; the same law applied to the full-rate recording (every tick recorded) gives the
    same tick within two (the recording's speed is the position's gradient, the core's
    the planner's velocity), and the limit the fault names is the law's at the speed it
    names. (The speed-scaled part of the law is the core's test by hand.) The default
    drive, with its millimetre lag gone, never faults."""
    program = tmp_path / "move.nc"
    program.write_text("G21 G90 G94\nG1 X40 F9000\nM2\n")
    slow = Machine.default().with_values({"cutting.enabled": False,
                                           "recording.rate_hz": 5000.0,
                                           "axes.x.controller.kp_pos": 100.0,
                                           "axes.x.controller.vff": 0.0,
                                           "axes.x.controller.aff": 0.0})
    lim = slow.axis_dict("x")["limits"]
    assert (lim["ferror_m"], lim["min_ferror_m"], lim["max_velocity_m_per_s"]) == (1e-3, 2.5e-4, 0.25)
    res = run_job(program, slow)
    fast = run_job(program, Machine.default().with_values({"cutting.enabled": False}))
    faults = [f for f in res.report["faults"] if f["kind"] == "following_error"]
    assert [f["axis"] for f in faults] == ["x"], res.report["faults"]
    (f,) = faults
    assert f["line"] == 2 and "joint 0 following error" in f["message"]
    ref = _law_first_pass(res.signals, slow, 0)
    assert ref is not None
    assert abs(f["time_s"] - ref[0]) <= 2 / 5000.0 + 1e-9, (f, ref)
    limit = float(f["message"].split("passes its limit ")[1].split(" mm")[0])
    speed = float(f["message"].split(" mm at ")[1].split(" mm/s")[0])
    assert 20.0 < speed < 40.0 and limit == pytest.approx(max(0.25, speed / 250.0), rel=2e-3)
    assert not [f for f in fast.report["faults"] if f["kind"] == "following_error"]


def test_the_seed_pid_trails_past_the_limit_and_the_default_drive_never_does() -> None:
    """The paper preset trails the slot by 30 mm: every axis faults, and the largest figure
    the fault gives is the report's own largest encoder error (recorded at 1 kHz, the
    report's at the full 5 kHz: within 1 %). The commissioned default stays in µm."""
    paper = run_job(SAMPLES[[p.name for p in SAMPLES].index("slot.nc")], Machine.preset("paper"))
    faults = [f for f in paper.report["faults"] if f["kind"] == "following_error"]
    assert [f["axis"] for f in faults] == list(AXES)
    assert paper.report["verdict"] == "faults" and paper.report["stable"]
    for f in faults:
        largest = float(f["message"].split("the largest is ")[1].split(" mm")[0])
        full_rate = paper.report["axes"][f["axis"]]["max_encoder_error_um"] * 1e-3
        assert largest == pytest.approx(full_rate, rel=0.01)
    for path in SAMPLES:
        report = run_job(path, Machine.default()).report
        assert not [f for f in report["faults"] if f["kind"] == "following_error"], path.name
        assert max(report["axes"][a]["max_encoder_error_um"] for a in AXES) < 250.0


def test_a_complete_machine_file_written_before_the_limit_existed_still_loads() -> None:
    cfg = Machine.default().to_dict()
    for a in AXES:
        del cfg["axes"][a]["limits"]["ferror_m"], cfg["axes"][a]["limits"]["min_ferror_m"]
    m = Machine.from_dict(cfg)
    assert m.axis_dict("z")["limits"]["ferror_m"] == 1e-3
    with pytest.raises(Exception, match="min_ferror_m"):
        Machine.default().with_values({"axes.x.limits.min_ferror_m": 2e-3})


def test_a_sparse_recording_dates_the_fault_as_the_full_rate_one_does() -> None:
    """The core judges the limit at every tick, so the recording's rate does not move the
    fault: the paper preset's slot (30 mm of trail) recorded at one sample faults every
    axis at the same tick and line as recorded at the full 5 kHz, and that tick is where
    the law applied to the full-rate recording first passes (within two ticks: the
    recording's speed is the position's gradient)."""
    slot = SAMPLES[[p.name for p in SAMPLES].index("slot.nc")]
    full_m = Machine.preset("paper").with_values({"recording.rate_hz": 5000.0})
    full = run_job(slot, full_m)
    sparse = run_job(slot, Machine.preset("paper").with_values({"recording.max_samples": 1}))
    got = {f["axis"]: f for f in full.report["faults"] if f["kind"] == "following_error"}
    few = {f["axis"]: f for f in sparse.report["faults"] if f["kind"] == "following_error"}
    assert list(got) == list(few) == list(AXES)
    for i, a in enumerate(AXES):
        assert (few[a]["time_s"], few[a]["line"]) == (got[a]["time_s"], got[a]["line"])
        ref = _law_first_pass(full.signals, full_m, i)
        assert ref is not None and abs(got[a]["time_s"] - ref[0]) <= 2 / 5000.0 + 1e-9, (a, got[a], ref)
    assert sparse.report["verdict"] == "faults"
