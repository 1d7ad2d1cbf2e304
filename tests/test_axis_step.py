"""Issue 2, test 5: the closed-loop step against the reference discrete law.

The `paper` preset (the seed's Kp = 140, Ki = 9, Kd = 10 in SI units) must
give a well-damped 1 mm step (overshoot < 5 %), and the simulation must agree
with an independent implementation written here from DESIGN.md: the plant's
exact ZOH map from `scipy.linalg.expm` (Van Loan block matrix), the encoder's
floor quantization and the PID law (conditional integration, filtered D,
feedforward, clamp), ticked in plain Python. The metrics are checked against
`control.step_info` on the same samples.
"""

from __future__ import annotations

import control
import minimill
import numpy as np
import pytest
from minimill.config import Machine
from reference_law import simulate_axis, without_dry_friction


def reference_step(p: dict, rate: float, x0: float, target: float, n: int) -> dict[str, np.ndarray]:
    """Tick the reference discrete law for `n` ticks from rest at `x0` towards `target`."""
    return simulate_axis(p, rate, x0, np.full(n, target))


def check_against_reference(machine: Machine, axis: str, distance: float, duration: float,
                            tol_m: float) -> minimill.StepResponse:
    s = minimill.step_response(machine, axis, distance, duration)
    x0 = machine.home_mm["xyz".index(axis)] / 1000.0
    ref = reference_step(machine.axis_dict(axis), machine.servo_rate_hz, x0, x0 + distance, len(s.t))
    assert np.max(np.abs(s.position - (ref["position"] - x0))) <= tol_m
    assert np.max(np.abs(s.position_encoder - (ref["encoder"] - x0))) <= tol_m
    supply = machine.axis_dict(axis)["motor"]["supply_voltage_v"]
    assert np.max(np.abs(s.voltage - ref["voltage"])) <= 1e-6 * supply
    # The metrics: python-control on the same samples.
    want = control.step_info(s.position, s.t)
    for key, value in want.items():
        assert s.info[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    assert s.info["SteadyStateError"] == pytest.approx(distance - want["SteadyStateValue"], rel=1e-12)
    return s


def test_paper_preset_step_is_well_damped_and_matches_reference_law() -> None:
    s = check_against_reference(Machine.preset("paper"), "x", 1e-3, 3.0, tol_m=1e-9)
    assert s.info["Overshoot"] < 5.0
    # Also against the target itself (not only the final sample): < 5 % past 1 mm.
    assert np.max(s.position) < 1.05e-3
    # DESIGN.md: rise time "of the order of a second" for these gains.
    assert 0.2 < s.info["RiseTime"] < 2.0


@pytest.mark.parametrize("axis", ["x", "z"])
def test_pid_machine_step_matches_reference_law(axis: str) -> None:
    """The tuned PID (filtered D; on Z the spindle's weight as sled load) on the seed's drive,
    the ``pid`` preset (the reference law is the PID of DESIGN.md on the rigid plant)."""
    s = check_against_reference(without_dry_friction(Machine.preset("pid")), axis, 1e-3, 0.3, tol_m=1e-9)
    assert s.info["Overshoot"] < 10.0
