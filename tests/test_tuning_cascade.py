"""The commissioned default machine (docs/tuning.md, "The commissioned default machine").

Checked against what is independent of the code: issue 12's targets on every sample, the
closed form of a discrete PI on the ZOH R–L circuit, the seed's own values (Table 1 and the
paper's gains) for the ``paper`` preset, and python-control's margins of the loops built
from the state space (``tests/test_tuning_cascade.py::test_margins_*``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import minimill
from minimill.config import Machine

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = sorted((ROOT / "gcode_samples").glob("*.nc"))


@pytest.fixture(scope="module")
def runs() -> dict[str, minimill.JobResult]:
    m = Machine.default().with_values({"recording.rate_hz": 5000.0})  # every servo tick
    return {p.stem: minimill.run_job(p, m) for p in SAMPLES}


def test_every_sample_holds_10_um_with_cutting(runs: dict[str, minimill.JobResult]) -> None:
    """Issue 12: max contour error ≤ 10 µm on every sample, cutting on, and a clean run."""
    assert {"slot", "pocket", "arcs", "parametric", "drilling", "inch"} <= set(runs)
    for name, r in runs.items():
        rep = r.report
        assert rep["completed"] and rep["stable"], name
        assert not rep["faults"], (name, rep["faults"])
        assert rep["max_contour_error_um"] <= 10.0, (name, rep["max_contour_error_um"])


def test_the_voltage_saturates_only_on_the_plunging_xz_arc(runs: dict[str, minimill.JobResult]) -> None:
    """No saturation on any sample but arcs.nc's G18 arc (line 19), which plunges a full-width
    slot 5 mm deep: 270–300 N at the 333 Hz tooth passing need more than 24 V through the
    winding's |R + jωL| (docs/tuning.md). Read from the voltage at every tick."""
    for name, r in runs.items():
        v = r.signals["voltage"]
        supply = r.machine.axis_dict("x")["motor"]["supply_voltage_v"]
        clamped = np.abs(v).max(axis=1) >= supply * (1 - 1e-9)
        lines = set(np.unique(r.signals["line"][clamped]).tolist())
        if name == "arcs":
            assert lines == {19}, lines
            assert "G18 G2" in r.source_lines[18]
        else:
            assert not lines, (name, lines)


def test_default_current_loop_is_the_first_order_lag_of_its_pole() -> None:
    """Closed form: with C(z) = kpi + kii·Ts·z/(z − 1) on P(z) = b/(z − a) (the R–L circuit
    held over a tick, a = e^(−R Ts/L), b = (1 − a)/R), the PI's zero on a leaves
    CP/(1 + CP) = (1 − q)/(z − q), q = e^(−2π·1.5 kHz·Ts): compared at every frequency."""
    m = Machine.default()
    ts = 1.0 / m.servo_rate_hz
    q = math.exp(-2 * math.pi * 1500.0 * ts)
    for axis in "xyz":
        k, mo = m.axis_dict(axis)["controller"], m.axis_dict(axis)["motor"]
        a = math.exp(-mo["resistance_ohm"] * ts / mo["inductance_h"])
        b = (1.0 - a) / mo["resistance_ohm"]
        z = np.exp(2j * np.pi * np.linspace(1.0, 0.5 * m.servo_rate_hz, 2001) * ts)
        cp = (k["kpi"] + k["kii"] * ts * z / (z - 1.0)) * b / (z - a)
        assert np.max(np.abs(cp / (1 + cp) - (1 - q) / (z - q))) < 1e-4


def test_paper_preset_is_the_seeds_machine() -> None:
    """The seed: the PID law with Kp = 140 V/m, Ki = 9 V/(m·s), Kd = 10 V·s/m and no
    feed-forward, Table 1's no-load torque all viscous (kt·0.36 A/ω0), no dry friction, the
    screw rigid to the sled, the 1024-line encoder (×4), trapezoidal profiles."""
    w0 = 3600 * 2 * math.pi / 60
    m = Machine.preset("paper")
    for axis in "xyz":
        d = m.axis_dict(axis)
        c = d["controller"]
        assert (c["type"], c["kp"], c["ki"], c["kd"], c["kvff"], c["kaff"]) == ("pid", 140.0, 9.0, 10.0, 0.0, 0.0)
        assert c["friction_compensation"] == 0.0
        assert d["motor"]["viscous_damping_nm_s_per_rad"] == pytest.approx(0.06 * 0.36 / w0, rel=1e-3)
        assert all(d["friction"][k] == 0.0 for k in ("sled_coulomb_n", "sled_breakaway_n",
                                                      "motor_coulomb_nm", "motor_breakaway_nm"))
        assert d["axial"]["model"] == "rigid"
        assert d["encoder"]["counts_per_rev"] == 4096
        assert d["limits"]["max_jerk_m_per_s3"] == 0.0
    assert m.servo_rate_hz == 5000.0


def test_default_drive_is_commissioned_as_documented() -> None:
    """The structure docs/tuning.md derives: a cascade on every axis, friction compensated,
    an elastic nut, S-curves, the 16-bit encoder; Table 1's no-load point kept exact."""
    w0 = 3600 * 2 * math.pi / 60
    m = Machine.default()
    for axis in "xyz":
        d = m.axis_dict(axis)
        assert d["controller"]["type"] == "cascade"
        assert d["controller"]["friction_compensation"] == 1.0
        assert d["axial"]["model"] == "elastic"
        assert d["limits"]["max_jerk_m_per_s3"] > 0
        assert d["encoder"]["counts_per_rev"] == 65536
        no_load = d["friction"]["motor_coulomb_nm"] + d["motor"]["viscous_damping_nm_s_per_rad"] * w0
        assert no_load == pytest.approx(0.06 * 0.36, rel=1e-3)
