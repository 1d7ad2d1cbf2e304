"""Drilling (end cutting) in the job against Sandvik Coromant's published drilling formulas.

References written here from the catalogue formulas, not from the code
(docs/drilling.md has the derivation):
- specific cutting force (Kienzle): k_c = k_c1 · (h_m / 1 mm)^(−m_c), with the
  chip of each of the N edges h_m = (f_n/N) sin κ_r (a drill's two lips: f_n/2),
  κ_r half the point angle;
- net power P_c = f_n v_c D_c k_c / (240·10³) kW (f_n mm/r, v_c m/min, D_c mm,
  k_c N/mm²), torque M_c = P_c · 30·10³ / (π n) N·m;
- feed force F_f ≈ 0.5 · k_c · (D_c/2) · f_n · sin κ_r N.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from minimill.config import ConfigError, Machine
from minimill.gcode import parse_gcode
from minimill.job import run_job

RPM, FEED, D, DEPTH = 6000.0, 200.0, 6.0, 4.0  # rpm, mm/min, mm, mm


def sandvik(kc1_n_mm2: float, mc: float, point_deg: float, edges: int, d_mm: float,
            fn_mm: float, n_rpm: float) -> tuple[float, float, float]:
    """(feed force N, torque N·m, net power W) of the catalogue's drilling formulas."""
    kr = math.radians(point_deg / 2)
    kc = kc1_n_mm2 * (fn_mm / edges * math.sin(kr)) ** (-mc)
    vc = math.pi * d_mm * n_rpm / 1000.0
    pc_kw = fn_mm * vc * d_mm * kc / 240e3
    mc_nm = pc_kw * 30e3 / (math.pi * n_rpm)
    ff = 0.5 * kc * (d_mm / 2) * fn_mm * math.sin(kr)
    return ff, mc_nm, pc_kw * 1e3


def _hole(point_deg: float | None = None, **values: object):
    m = Machine.default()
    over: dict[str, object] = {"recording.rate_hz": 5000.0, **values}
    if point_deg is not None:
        over["drilling.point_angle_deg"] = point_deg
    m = m.with_values(over)
    text = (f"G21 G90 G17 G94\nS{RPM:.0f} M3\nG0 X30 Y25 Z5\n"
            f"G98 G81 X30 Y25 Z-{DEPTH} R1 F{FEED}\nG80\nM5\nM2\n")
    prog = parse_gcode(text, work_offset_mm=m.work_offset_mm, initial_position_mm=m.home_mm)
    return m, run_job(prog, m)


@pytest.mark.parametrize("point_deg", [None, 118.0])
def test_g81_mean_thrust_torque_and_power_match_sandvik(point_deg: float | None) -> None:
    """A Ø6 mm G81 hole 4 mm deep at F200 S6000 (0.033 mm/r): the job's mean thrust over
    the drilling time of the line, and its mean power, within 2 % of the catalogue
    formulas — with the default flat end mill (180°, its 2 teeth) and a 118° drill.
    2 %: the thrust follows the sled's real feed, f^0.75, and the Z servo's velocity
    ripple around the commanded feed lowers the mean of a concave function a little."""
    m, res = _hole(point_deg)
    cfg = m.to_dict()
    dr = cfg["drilling"]
    fn = FEED / RPM  # mm/r
    ff, torque, power = sandvik(dr["kc1_n_per_m2"] * 1e-6, dr["mc"], dr["point_angle_deg"],
                                cfg["tool"]["teeth"], D, fn, RPM)
    row = next(r for r in res.lines.rows if r["line"] == 4)
    assert row["drilling_time_s"] > 0.9 * DEPTH / (FEED / 60), row
    assert abs(row["mean_thrust_n"] - ff) < 0.02 * ff, (row["mean_thrust_n"], ff)
    assert abs(row["mean_power_w"] - power) < 0.02 * power, (row["mean_power_w"], power)
    # The peaks: the thrust's step at the entry slows the Z drive (the sled lags, then
    # its loop catches up past the commanded feed), so the peak torque and thrust are the
    # formulas at the sled's largest feed per revolution into the hole: N times its descent
    # over a tooth period (what the edge before left, docs/drilling.md), read from the
    # recorded positions (1 kHz; the tooth period, 60/(2·6000) = 5 ms, is 5 samples).
    sig = res.signals
    teeth = cfg["tool"]["teeth"]
    lag = round(60.0 / (teeth * RPM) / float(sig["t"][1] - sig["t"][0]))
    z = sig["actual"][:, 2] * 1e3  # mm
    descent = np.zeros_like(z)
    descent[lag:] = z[:-lag] - z[lag:]
    drilling = sig["cutting_force"][:, 2] != 0
    fn_pk = teeth * float(descent[drilling].max())  # mm/r
    ff_pk, torque_pk, _ = sandvik(dr["kc1_n_per_m2"] * 1e-6, dr["mc"], dr["point_angle_deg"],
                                  teeth, D, fn_pk, RPM)
    assert abs(row["peak_torque_nm"] - torque_pk) < 0.03 * torque_pk, (row, torque_pk, torque)
    # Z's peak force is the thrust, X and Y see none.
    pk = res.report["cutting"]["peak_force_n"]
    assert abs(pk["z"] - ff_pk) < 0.03 * ff_pk and pk["x"] == pk["y"] == 0.0, (pk, ff_pk)
    # Removed volume: the cylinder πR²·depth (the height map's cells: 1 %).
    vol = math.pi * (D / 2) ** 2 * DEPTH
    assert abs(row["removed_volume_mm3"] - vol) < 0.01 * vol, (row["removed_volume_mm3"], vol)


def test_drilling_sample_loads_z() -> None:
    """gcode_samples/drilling.nc (G81 and G83 holes with the default end mill): the Z drive
    carries the thrust. Over the ticks the end edges cut, Z's motor current differs from
    the same job without end cutting by the thrust's torque on the screw over the torque
    constant, F̄·(p/2π)/k_t (the load balance of the screw, eq. 3/6 with eq. 9 at a steady
    feed), and the report's Z peak force is the thrust of the F200 legs."""
    m = Machine.default()
    job_on = run_job("gcode_samples/drilling.nc", m)
    job_off = run_job("gcode_samples/drilling.nc", m.with_values({"drilling.enabled": False}))
    on, off = job_on.report, job_off.report
    cfg = m.to_dict()
    ff200, _, _ = sandvik(cfg["drilling"]["kc1_n_per_m2"] * 1e-6, cfg["drilling"]["mc"],
                          180.0, cfg["tool"]["teeth"], D, 200.0 / 6000.0, 6000.0)
    assert off["cutting"]["peak_force_n"]["z"] == 0.0
    # At least the F200 legs' thrust; above it by the entry's feed overshoot (the G81
    # test above reads it from the sled: 1.16× here, f^0.75 of a 22 % faster feed).
    assert ff200 <= on["cutting"]["peak_force_n"]["z"] < 1.25 * ff200
    cut = job_on.signals["cutting_force"][:, 2] != 0
    thrust = float(np.mean(job_on.signals["cutting_force"][cut, 2]))
    z = cfg["axes"]["z"]
    expected = thrust * z["screw"]["lead_m"] / (2 * math.pi) / z["motor"]["torque_constant_nm_per_a"]
    di = float(np.mean(job_off.signals["current"][cut, 2] - job_on.signals["current"][cut, 2]))
    assert abs(di - expected) < 0.03 * expected, (di, expected)
    assert expected > 2.0  # A: visibly loaded
    # Removed volume against the holes' geometry: three Ø6 × 1 mm G81 holes, three
    # Ø6 × 8 mm G83 holes, three Ø6 × 1 mm holes centred on the block's Y50 face (half in
    # the stock); the height map's cells: 0.5 %.
    vol = math.pi * (D / 2) ** 2 * (3 * 1.0 + 3 * 8.0 + 3 * 0.5)
    for rep in (on, off):
        assert abs(rep["cutting"]["removed_volume_mm3"] - vol) < 0.005 * vol, (rep, vol)
    drill = [op for op in on["cutting"]["operations"] if op["kind"] == "drilling"]
    assert len(drill) == 1 and drill[0]["peak_force_z_n"] == on["cutting"]["peak_force_n"]["z"]


@pytest.mark.parametrize(("key", "value", "message"), [
    ("drilling.mc", 1.0, r"drilling\.mc: must be in \[0, 1\)"),
    ("drilling.point_angle_deg", 20.0, r"drilling\.point_angle_deg: must be in \[60, 180\]"),
    ("drilling.kc1_n_per_m2", -1.0, r"drilling\.kc1_n_per_m2: must be > 0"),
])
def test_bad_drilling_values_name_the_key(key: str, value: float, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        Machine.default().with_values({key: value})


def test_spindle_speed_drop_follows_its_speed_torque_line() -> None:
    """With ``spindle.speed_drop_at_rated_torque_rpm`` the G81 hole runs at the loaded speed
    n = S − Δn·M(n)/M_rated, where the torque M(n) = k_c f D²/8 grows as the speed drops
    (the feed per revolution f = v/n rises): the fixed point solved here by iteration
    from the catalogue formula. Off by default: the programmed speed."""
    drop = 1500.0  # rpm lost at the rated torque (a DC spindle's no-load minus rated speed)
    m, res = _hole(None, **{"spindle.speed_drop_at_rated_torque_rpm": drop})
    cfg = m.to_dict()
    sp, dr = cfg["spindle"], cfg["drilling"]
    m_rated = sp["rated_power_w"] / (sp["rated_speed_rpm"] * 2 * math.pi / 60)
    n = RPM
    for _ in range(50):
        _, torque, _ = sandvik(dr["kc1_n_per_m2"] * 1e-6, dr["mc"], dr["point_angle_deg"],
                               cfg["tool"]["teeth"], D, FEED / n, n)
        n = RPM - drop * torque / m_rated
    row = next(r for r in res.lines.rows if r["line"] == 4)
    # The lowest speed is at the entry's torque peak (the feed overshoot, see above): below
    # the steady point; the mean power over the hole is the steady point's M·ω within 2 %.
    assert row["min_spindle_rpm"] < n < RPM
    _, torque, power = sandvik(dr["kc1_n_per_m2"] * 1e-6, dr["mc"], dr["point_angle_deg"],
                               cfg["tool"]["teeth"], D, FEED / n, n)
    assert abs(row["mean_power_w"] - power) < 0.02 * power, (row["mean_power_w"], power, n)
    held = _hole(None)[1]
    assert next(r for r in held.lines.rows if r["line"] == 4)["min_spindle_rpm"] == RPM


def test_the_drilling_tool_is_the_cutter_in_the_spindle() -> None:
    """After ``T2 M6`` the hole is drilled by the table's Ø4 mm three-flute tool: the mean
    thrust is the formula's for D = 4 mm and N = 3 (chip f/3), not the machine tool's."""
    from minimill import placement

    m = Machine.default().with_values({"recording.rate_hz": 5000.0, "tools": {
        "2": {"diameter_m": 0.004, "teeth": 3, "flute_length_m": 0.012}}})
    text = (f"G21 G90 G17 G94\nT2 M6\nS{RPM:.0f} M3\nG0 X30 Y25 Z5\n"
            f"G98 G81 X30 Y25 Z-{DEPTH} R1 F{FEED}\nG80\nM5\nM2\n")
    res = run_job(parse_gcode(text, **placement.parse_options(m)), m)
    dr = m.to_dict()["drilling"]
    ff, _, _ = sandvik(dr["kc1_n_per_m2"] * 1e-6, dr["mc"], dr["point_angle_deg"], 3, 4.0,
                       FEED / RPM, RPM)
    row = next(r for r in res.lines.rows if r["line"] == 5)
    assert abs(row["mean_thrust_n"] - ff) < 0.02 * ff, (row["mean_thrust_n"], ff)
    vol = math.pi * 2.0 ** 2 * DEPTH
    assert abs(row["removed_volume_mm3"] - vol) < 0.01 * vol, (row["removed_volume_mm3"], vol)


def test_a_ramp_at_a_low_spindle_speed_thrusts_its_descent_not_the_z_drives_vibration() -> None:
    """A ramp 0.2 mm down over 24 mm at F762 S1000 with the rigid tool (a CamBam-style
    entry; 0.38 mm a tooth sideways): the end edges cut the ramp's descent, 762·(0.2/24)
    = 6.35 mm/min, 6.35 µm a revolution — Sandvik's feed force ≈ 32 N. The Z drive
    vibrates under the heavy lateral cut; read as a feed from its speed, that vibration
    gave 2.7 kN of thrust, a 1.16 mm chip and 8.2 N·m for single ticks. The peak Z force
    stays within the flat cut's (the milling model's axial force alone, same path at
    Z-0.2) plus twice the ramp's catalogue thrust, and the torque under the spindle's
    rating (the flat cut's torque plus the ramp's catalogue torque)."""
    m = Machine.default().with_values({"axes.x.compliance.model": "none",
                                       "axes.y.compliance.model": "none",
                                       "work_offset_m.x": 0.030, "work_offset_m.y": 0.040,
                                       "work_offset_m.z": -0.050})
    cfg = m.to_dict()
    dr = cfg["drilling"]
    head = "G21 G90\nM3 S1000\nG0 X-4 Y10 Z1\n"
    ramp = head + "G1 Z0 F254\nG1 X20 Z-0.2 F762\nG0 Z5\nM5\nM2\n"
    flat = head + "G1 Z-0.2 F254\nG1 X20 F762\nG0 Z5\nM5\nM2\n"
    kw = dict(work_offset_mm=m.work_offset_mm, initial_position_mm=m.home_mm)
    r_ramp = run_job(parse_gcode(ramp, **kw), m)
    r_flat = run_job(parse_gcode(flat, **kw), m)
    fn = 762.0 * 0.2 / 24.0 / 1000.0  # mm a revolution
    ff, mc, _ = sandvik(dr["kc1_n_per_m2"] * 1e-6, dr["mc"], dr["point_angle_deg"],
                        cfg["tool"]["teeth"], D, fn, 1000.0)
    line = {r["line"]: r for r in r_ramp.lines.rows}[5]
    flat_line = {r["line"]: r for r in r_flat.lines.rows}[5]
    assert 25.0 < ff < 40.0, ff
    assert line["peak_force_z_n"] <= flat_line["peak_force_z_n"] + 2.0 * ff, (line, ff)
    assert line["peak_torque_nm"] <= flat_line["peak_torque_nm"] + 2.0 * mc, (line, mc)
    sp = cfg["spindle"]  # rated torque: rated power over the rated speed's ω
    assert line["peak_torque_nm"] < sp["rated_power_w"] / (sp["rated_speed_rpm"] * math.pi / 30), line
    assert not any("torque" in w for w in r_ramp.report["warnings"]), r_ramp.report["warnings"]
