"""`minimill optimize`'s "chatter at every feed" gives the way out: the lobes' numbers.

The reference is independent of the code: a slot cut by a 4-tooth cutter on a 1-DOF mode in X
(the feed). With four equally spaced teeth in a slot two always cut, at φ and φ + π/2, and the
X entry of Altintas' directional matrix, −K_T sin φ cos φ − K_R sin²φ, sums over them to
−K_R: the delay equation m ẍ + c ẋ + k x = −b K_R (x(t) − x(t − τ)) is autonomous, so
Tlusty's / Altintas–Budak's closed form is exact here, not a zeroth-order approximation:
b_lim = −1/(2 K_R Re G(iω_c)), lowest at Re G's minimum −1/(4kζ(1+ζ)) (at ω_c = ω_n √(1+2ζ)):

    b_lim,min = 2 k ζ (1 + ζ) / K_R,

at the speeds whose tooth period τ puts ω_c τ on the phase condition cot(ω_c τ/2) = −Im G/Re G
(+ 2πj). The material is shear-only (no edge force, no minimum chip): the lobes' linear
model, which the job's cutting process then matches (docs/cutting.md: with the edge force a
job chatters a little below the linear lobes, which the advice cannot see).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from minimill import Machine, line_lobes
from minimill import optimize as opt
from minimill.job import run_job
from minimill.line_lobes import line_cut

TEETH = 4
FN, ZETA, K = 2000.0, 0.02, 5.863e6  # a soft tool mode: wide lobes within the spindle's range
MASS = K / (2 * math.pi * FN) ** 2
FZ_MM = 0.02


def machine() -> Machine:
    return Machine.default().with_values({
        "axes.y.compliance.model": "none", "tool.teeth": TEETH,
        "axes.x.compliance.stiffness_n_per_m": K, "axes.x.compliance.mass_kg": MASS,
        "axes.x.compliance.damping_n_s_per_m": 2 * ZETA * math.sqrt(K * MASS),
        "material.edge_kte_n_per_m": 0.0, "material.edge_kre_n_per_m": 0.0,
        "material.edge_kae_n_per_m": 0.0, "cutting.min_chip_thickness_m": 0.0})


def b_lim_min(m: Machine) -> float:
    return 2 * K * ZETA * (1 + ZETA) / m.section("material")["kr_n_per_m2"]


def valley_rpm(near: float) -> float:
    """The lobe valley nearest ``near``: ω_c = ω_n √(1+2ζ), ω_c τ = 2 arccot(−I/R) + 2πj."""
    wn = 2 * math.pi * FN
    r = math.sqrt(1 + 2 * ZETA)
    den = K * ((1 - r * r) ** 2 + (2 * ZETA * r) ** 2)
    re, im = (1 - r * r) / den, -2 * ZETA * r / den
    assert re == pytest.approx(-1 / (4 * K * ZETA * (1 + ZETA)), rel=1e-12)
    x0 = 2 * math.atan2(1.0, -im / re)
    speeds = [60 / (TEETH * (x0 + 2 * math.pi * j) / (wn * r)) for j in range(0, 12)]
    return min(speeds, key=lambda s: abs(s - near))


def slot(tmp_path: Path, rpm: float, depth_mm: float) -> Path:
    path = tmp_path / f"slot_{rpm:.0f}.ngc"
    path.write_text(f"G21 G90 G17 G94\nM3 S{rpm:.0f}\nG0 X-8 Y25 Z2\nG1 Z-{depth_mm:.4f} F200\n"
                    f"G1 X40 F{FZ_MM * TEETH * rpm:.0f}\nG0 Z5\nM2\n")
    return path


def test_a_slot_at_twice_the_critical_depth_is_told_the_depth_and_a_speed(tmp_path: Path) -> None:
    m = machine()
    b_min = b_lim_min(m)  # 1.417 mm
    rpm = round(valley_rpm(17500.0))
    depth_mm = 2 * b_min * 1e3
    result = opt.optimize(slot(tmp_path, rpm, depth_mm), m)
    [bad] = [i for i in result.infeasible if i["line"] == 5]
    way = bad["chatter"]
    assert way is not None, bad
    assert way["rpm"] == rpm
    assert way["axial_depth_mm"] == pytest.approx(depth_mm, rel=0.02)
    assert (way["radial_immersion"], way["model"]) == (1.0, "1-DOF X mode")
    # the lobes' depth at the line's speed, the valley: the closed form's minimum
    assert way["critical_depth_mm"] == pytest.approx(b_min * 1e3, rel=0.02)
    assert f"critical depth is {way['critical_depth_mm']:.3g} mm" in bad["reason"]
    assert f"or cut at most {way['max_depth_mm']:.3g} mm deep at S{rpm}" in bad["reason"]
    lo, hi = way["spindle_rpm"]
    assert (lo, hi) == (0.25 * 24000, 24000)  # spindle.rated_speed_rpm and a quarter of it
    suggested = way["suggested_rpm"]
    assert suggested is not None and lo <= suggested <= hi
    first = way["stable_rpm"][0]
    assert first["from"] <= suggested <= first["to"]
    assert f"stable from S{first['from']:.0f} to S{first['to']:.0f}" in bad["reason"]
    assert first["critical_depth_mm"] > line_lobes.MARGIN * depth_mm

    # The line as written chatters; at the suggested speed (the same chip a tooth) it does not.
    assert run_job(slot(tmp_path, rpm, depth_mm), m).report["chatter"]["detected"]
    again = run_job(slot(tmp_path, round(suggested), depth_mm), m).report
    assert not again["chatter"]["detected"], again["chatter"]


@pytest.mark.parametrize(("case", "a_e"), [("up", 1.5), ("down", 1.5), ("up", 3.6),
                                          ("down", 3.6)])
def test_a_pass_s_immersion_and_direction_are_read_from_its_force(case: str, a_e: float,
                                                                 tmp_path: Path) -> None:
    """A pass a_e mm wide (a/D 0.25, 0.6) with the stock on its left (up milling, M3) or
    right (down milling), placed by the stock's edge at Y0 / Y50, read from the job's
    engagement arc as optimize reads it (within 0.02 of a_e/D)."""
    m = Machine.preset("rigid")
    y = {"up": -3.0 + a_e, "down": 50.0 + 3.0 - a_e}[case]
    path = tmp_path / "pass.ngc"
    path.write_text(f"G21 G90 G17 G94\nS10000 M3\nG0 X-5 Y{y} Z2\nG1 Z-1 F200\nG1 X65 F450\n"
                    "G0 Z5\nM2\n")
    cut = line_cut(run_job(path, m), 5)
    assert cut is not None
    assert cut.milling == case
    assert cut.radial_immersion == pytest.approx(a_e / 6.0, abs=0.02)
    assert cut.depth_m == pytest.approx(1e-3, rel=0.01)


def test_the_cli_prints_it_and_its_json_carries_it(tmp_path: Path) -> None:
    """``minimill optimize --json``: the infeasible line's ``chatter`` holds the numbers the
    text prints (exit 1: the limits are not held)."""
    import json

    from minimill.cli import app
    from typer.testing import CliRunner

    yaml = tmp_path / "soft.yaml"
    yaml.write_text(machine().to_yaml())
    rpm = round(valley_rpm(17500.0))
    job = slot(tmp_path, rpm, 2 * b_lim_min(machine()) * 1e3)
    runner = CliRunner()
    r = runner.invoke(app, ["optimize", str(job), "--machine", str(yaml), "--json"])
    assert r.exit_code == 1, r.output
    [bad] = [i for i in json.loads(r.stdout)["infeasible"] if i["line"] == 5]
    way = bad["chatter"]
    assert way["critical_depth_mm"] == pytest.approx(b_lim_min(machine()) * 1e3, rel=0.02)
    assert way["suggested_rpm"] is not None
    text = runner.invoke(app, ["optimize", str(job), "--machine", str(yaml)])
    assert text.exit_code == 1
    assert f"{job}:5: cannot meet the limits: {bad['reason']}" in text.output
