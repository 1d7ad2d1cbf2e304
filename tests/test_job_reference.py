"""A three-axis job against an independent reference (issue 6).

The planner's setpoints (Python) drive, per axis, the reference discrete law of
`reference_law.py` (scipy expm ZOH on the seed's equations, the encoder and
the PID law written from DESIGN.md — not the Rust core). The core's job
simulation, recorded at every servo tick, must agree sample by sample, and its
report's figures must be those of the reference signals.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_law import simulate_axis

import minimill
from minimill import Machine

PROGRAM = """(a short 3-axis job: diagonal line, helix, rapid back; no cutting)
G21 G90 G17 G94
G0 X-20 Y-20 Z20
G1 X0 Y-10 Z10 F900
G2 X10 Y0 Z8 I0 J10 F600
G0 X-20 Y-20 Z20
M2
"""


@pytest.fixture(scope="module")
def job_and_reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("job") / "ref.nc"
    path.write_text(PROGRAM)
    machine = Machine.preset("pid").with_values({"cutting.enabled": False,
                                             "recording.rate_hz": 5000.0})
    assert machine.servo_rate_hz == 5000.0
    result = minimill.run_job(path, machine)
    traj = minimill.plan(minimill.parse_gcode(PROGRAM, work_offset_mm=machine.work_offset_mm,
                                              initial_position_mm=machine.home_mm), machine)
    # After the program the setpoint holds still for servo.settle_timeout_s.
    hold = round(machine.to_dict()["servo"]["settle_timeout_s"] * machine.servo_rate_hz)
    pos = np.vstack([traj.position, np.repeat(traj.position[-1:], hold, axis=0)])
    vel = np.vstack([traj.velocity, np.zeros((hold, 3))])
    acc = np.vstack([traj.acceleration, np.zeros((hold, 3))])
    ref = [simulate_axis(machine.axis_dict(a), machine.servo_rate_hz, machine.home_mm[i] / 1e3,
                         pos[:, i], vel[:, i], acc[:, i])
           for i, a in enumerate("xyz")]
    for r in ref:
        r["setpoint"] = pos
    return result, traj, ref


def test_signals_match_the_reference_law_tick_by_tick(job_and_reference) -> None:
    result, traj, ref = job_and_reference
    s = result.signals
    n = len(ref[0]["position"])
    assert len(s["t"]) == n
    for i, a in enumerate("xyz"):
        assert np.max(np.abs(s["commanded"][:n, i] - ref[0]["setpoint"][:, i])) < 1e-12, a
        assert np.max(np.abs(s["actual"][:n, i] - ref[i]["position"])) < 1e-9, a
        assert np.max(np.abs(s["encoder"][:n, i] - ref[i]["encoder"])) < 1e-9, a
        assert np.max(np.abs(s["voltage"][:n, i] - ref[i]["voltage"])) < 1e-6, a
        assert np.max(np.abs(s["current"][:n, i] - ref[i]["current"])) < 1e-6, a


def test_report_figures_are_those_of_the_reference(job_and_reference) -> None:
    result, traj, ref = job_and_reference
    n = len(traj.t)
    rep = result.report
    sp = ref[0]["setpoint"]
    for i, a in enumerate("xyz"):
        err = sp[:, i] - ref[i]["position"]
        enc = sp[:, i] - ref[i]["encoder"]
        m = rep["axes"][a]
        assert m["max_following_error_um"] == pytest.approx(np.max(np.abs(err)) * 1e6, rel=1e-5), a
        assert m["rms_following_error_um"] == pytest.approx(
            np.sqrt(np.mean(err**2)) * 1e6, rel=1e-5), a
        assert m["max_encoder_error_um"] == pytest.approx(np.max(np.abs(enc)) * 1e6, rel=1e-5), a
        assert m["peak_current_a"] == pytest.approx(np.max(np.abs(ref[i]["current"])), rel=1e-4), a
        assert m["peak_voltage_v"] == pytest.approx(np.max(np.abs(ref[i]["voltage"])), rel=1e-5), a
    # The tool point's distance to the programmed path never exceeds its distance to
    # the setpoint (the setpoint lies on the path).
    act = np.stack([r["position"] for r in ref], axis=1)
    assert rep["max_contour_error_um"] <= np.max(np.linalg.norm(act - sp, axis=1)) * 1e6 * (1 + 1e-5)
    assert rep["max_contour_error_um"] > 0
    assert n > 1000
