"""``tune``'s saturation judgement reads the core's per-tick flags (the voltage past the
supply, the current limit holding the law back), not the current's closeness to the limit.

References, independent of the code:
- statics of the screw drive: holding a force F on a sled driven by a screw of lead p
  through a motor of torque constant kt takes the current I = F p / (2π kt) (friction set
  to zero); a force whose I exceeds ``current_limit_a`` cannot be
  held, so the drive must sit at its limit;
- the definition of a current limit: a limit above the largest current the loop asks for
  with no limit never acts (the run is the unlimited one), one below it must act.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from minimill import _core
from minimill.config import Machine
from minimill.tuning import GAINS, Bench, Targets


def _gains(m: Machine, axis: str) -> dict[str, float]:
    k = m.axis_dict(axis)["controller"]
    return {g: float(k[g]) for g in GAINS[k["type"]]}


def _holding_current_a(m: Machine, axis: str, force_n: float) -> float:
    ad = m.axis_dict(axis)
    return force_n * ad["screw"]["lead_m"] / (2 * math.pi * ad["motor"]["torque_constant_nm_per_a"])


@pytest.mark.parametrize("preset", ["pid", "default"])
def test_a_force_beyond_the_current_limit_saturates_and_a_small_one_does_not(preset: str) -> None:
    # no friction, so the statics are the screw's alone
    m = Machine.preset(preset).with_values({f"axes.x.friction.{k}": 0.0 for k in (
        "sled_coulomb_n", "sled_breakaway_n", "motor_coulomb_nm", "motor_breakaway_nm")})
    ad = m.axis_dict("x")
    limit = ad["controller"]["current_limit_a"]
    # 1.5 times the force the limit holds: 566 N on the 10 mm lead, 0.06 N·m/A, 10 A drive
    big = 1.5 * limit / _holding_current_a(m, "x", 1.0)
    assert Bench(m, "x", Targets(force_n=big)).evaluate(_gains(m, "x")).saturated
    # 20 N takes 0.53 A; the move's acceleration (1 m/s² on 8 kg and the reflected
    # 4.4e-5 kg m² (2π/p)² = 17 kg) another 0.67 A: a ninth of the limit, with the
    # voltage, 1.33 Ω times that plus the back-EMF at 17 mm/s, far under the 24 V supply
    small = Bench(m, "x", Targets(force_n=20.0)).evaluate(_gains(m, "x"))
    assert _holding_current_a(m, "x", 20.0) < 0.06 * limit
    assert not small.saturated and small.peak_voltage_v < ad["motor"]["supply_voltage_v"]


def test_a_current_near_the_limit_that_the_limit_never_touches_is_not_saturation() -> None:
    """The PID's amplifier window cuts the voltage only where the next tick's current would
    pass the limit: with the limit 1 % above the unlimited run's peak current it never acts
    (the old judgement, |I| >= 98 % of the limit, called that run saturated); 10 % below the
    peak it must."""
    m = Machine.preset("pid")
    targets = Targets()
    bench = Bench(m, "x", targets)
    pos, vel, acc = bench.ref
    moving = np.arange(len(pos)) >= bench.settle

    def run(limit_a: float) -> dict[str, np.ndarray]:
        ad = m.with_values({"axes.x.controller.current_limit_a": limit_a}).axis_dict("x")
        return _core.closed_loop(ad, m.servo_rate_hz, pos, vel, acc, bench.force, seed=m.seed,
                                 axis_name="x", initial_position=float(pos[0]))

    free = run(2000.0)  # the largest limit a machine file takes: 200 times the 10 A
    assert not free["saturated"][moving].any() and not free["current_limited"][moving].any()
    peak = float(np.abs(free["current"][moving]).max())
    for limit_a, expect in ((peak / 0.99, False), (0.9 * peak, True)):
        tuned = m.with_values({"axes.x.controller.current_limit_a": limit_a})
        ev = Bench(tuned, "x", targets).evaluate(_gains(tuned, "x"))
        assert ev.saturated is expect, (limit_a, peak)
    # the run 1 % under its limit is the unlimited one: its current peaks at 99 % of it
    near = run(peak / 0.99)
    np.testing.assert_array_equal(near["current"], free["current"])
