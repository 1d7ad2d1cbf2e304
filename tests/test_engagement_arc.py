"""The per-line engagement arc (the core's `cutting::lines::EngagedArc`; the table's
``entry_angle_deg``, ``exit_angle_deg``, ``axial_depth_mm``) against the closed form of a
straight pass, and the lobe case `minimill.line_lobes` reads from it.

The reference: a straight pass at constant feed, the stock's edge parallel to it at a radial
depth a_e from the tool's side. Altintas' immersion angle φ (Manufacturing Automation §2.2),
clockwise from the feed's left normal for M3 (from its right for M4): the teeth are in the
material over up milling's ``[0, arccos(1 − 2a_e/D)]`` (the stock on the feed's left) and
down milling's ``[π − arccos(1 − 2a_e/D), π]``, a slot's ``[0, π]``. At the stock's free
side (up milling's entry, down milling's exit) the chip ``f_z sin φ`` is below the minimum
chip ``h_min`` until ``arcsin(h_min/f_z)``, where the tooth starts (or stops) cutting. The
axial depth is the pass's programmed depth.

The table's angles are within half a sample step of the true ends (the core's doc): 2° for
the rigid tool's 3 sub-steps a tick at S10000 (4° steps), 0.375° for the default tool's 16
(0.75°). The default tool chatters at 1 mm (its vibration reaches ≈ 1° further into the wall
there); the arc's ends are still the material's, and the teeth that touch the plunge hole's
wall behind the tool as the pass leaves it (at −80°) are no part of the arc.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from minimill import Machine
from minimill.job import run_job
from minimill.line_lobes import arc_cut, line_cut, wall_resolution_rad

D_MM = 6.0
RPM = 10000
FEED = 450.0  # mm/min: f_z = 22.5 µm with two teeth


def pass_program(tmp_path: Path, case: str, a_e: float, spin: str = "M3",
                 depth_mm: float = 1.0) -> Path:
    """A plunge into the stock (line 4), then a pass along +X (line 5) with the stock's edge
    (Y0, or Y50 on the far side) a_e into the tool: for M3 the stock on the feed's left (+Y)
    is up milling, on its right down milling; M4 mirrors it."""
    left = (case == "up") == (spin == "M3")
    y = {True: -D_MM / 2 + a_e, False: 50.0 + D_MM / 2 - a_e}[left] if case != "slot" else 25.0
    path = tmp_path / f"pass_{case}_{a_e}_{spin}.ngc"
    path.write_text(f"G21 G90 G17 G94\nS{RPM} {spin}\nG0 X5 Y{y:.4f} Z2\nG1 Z-{depth_mm} F200\n"
                    f"G1 X40 F{FEED:.0f}\nG0 Z5\nM2\n")
    return path


def closed_form(case: str, a_e: float) -> tuple[float, float]:
    """The material's arc (deg), before the minimum chip."""
    phi = math.degrees(math.acos(1.0 - 2.0 * a_e / D_MM))
    return {"up": (0.0, phi), "down": (180.0 - phi, 180.0), "slot": (0.0, 180.0)}[case]


CASES = [("rigid", "up", 1.5, "M3"), ("rigid", "down", 1.5, "M3"), ("rigid", "up", 3.6, "M3"),
         ("rigid", "down", 3.6, "M3"), ("rigid", "slot", 6.0, "M3"), ("rigid", "up", 1.5, "M4"),
         ("default", "up", 1.5, "M3"), ("default", "down", 3.6, "M3"),
         ("default", "slot", 6.0, "M3")]


@pytest.mark.parametrize(("preset", "case", "a_e", "spin"), CASES)
def test_a_pass_s_arc_and_depth_are_the_closed_form_s(preset: str, case: str, a_e: float,
                                                      spin: str, tmp_path: Path) -> None:
    m = Machine.preset(preset)
    result = run_job(pass_program(tmp_path, case, a_e, spin), m)
    row = {r["line"]: r for r in result.lines.rows}[5]
    half_step = 2.0 if preset == "rigid" else 0.375
    # the vibration's reach into the wall: the chattering default tool's (≈ 1°)
    reach = 0.0 if preset == "rigid" else 1.2
    st, ex = closed_form(case, a_e)
    h_min = m.section("cutting")["min_chip_thickness_m"]
    fz = row["feed_per_tooth_mm"] * 1e-3
    # (the mean over the cutting ticks: the pass's start accelerates)
    assert fz == pytest.approx(FEED / (2 * RPM) * 1e-3, rel=0.01)
    free = math.degrees(math.asin(h_min / fz))  # 2.5°: where the thinnest chip cuts
    # The material's end: within half a step (and the vibration's reach outward).
    if case == "up":
        assert ex - half_step <= row["exit_angle_deg"] <= ex + half_step + reach
    if case == "down":
        assert st - half_step - reach <= row["entry_angle_deg"] <= st + half_step
    # A free side's end (both of a slot's): no later than the minimum chip's angle or the
    # height map's resolution at the wall the tool cuts, arccos(1 − c/R) (10.5° for 50 µm
    # cells on the Ø6 mm tool), and half a step; never beyond 0 or 180°.
    wall = math.degrees(wall_resolution_rad(m.section("stock")["cell_m"], D_MM / 2 * 1e-3))
    assert 10.0 < wall < 11.0
    late = max(free, wall) + half_step
    if case in ("up", "slot"):
        assert 0.0 <= row["entry_angle_deg"] <= late
    if case in ("down", "slot"):
        assert 180.0 - late <= row["exit_angle_deg"] <= 180.0
    # (the tip sits up to 6 µm lower under the default tool's cut: its Z servo's error)
    assert row["axial_depth_mm"] == pytest.approx(1.0, abs=0.01)
    # The plunge (no feed in XY) has no immersion angle: no arc.
    plunge = {r["line"]: r for r in result.lines.rows}[4]
    assert plunge["cutting_time_s"] > 0
    assert (plunge["entry_angle_deg"], plunge["exit_angle_deg"], plunge["axial_depth_mm"]) == (0, 0, 0)
    # And the lobe case read from it, the job as it ran (no second simulation).
    cut = line_cut(result, 5)
    assert cut is not None
    assert cut.milling == ("down" if case == "slot" else case)
    assert cut.radial_immersion == pytest.approx(a_e / D_MM, abs=0.02)
    assert cut.depth_m == pytest.approx(1e-3, abs=1e-5)
    assert cut.rpm == RPM


@pytest.mark.parametrize("a", [0.05, 0.25, 0.5, 0.6, 0.9])
def test_arc_cut_inverts_the_arcs_of_up_and_down_milling(a: float) -> None:
    """The arcs of a/D ``a`` in each direction, their free ends at the minimum chip's angle
    (1 µm at f_z 22.5 µm: 2.5°), read back as ``a`` and the direction."""
    h_min, fz = 1e-6, 22.5e-6
    free = math.asin(h_min / fz)
    phi = math.acos(1.0 - 2.0 * a)
    assert arc_cut(free, phi, h_min, fz) == (pytest.approx(a, abs=1e-3), "up")
    assert arc_cut(math.pi - phi, math.pi - free, h_min, fz) == (pytest.approx(a, abs=1e-3),
                                                                 "down")


def test_arc_cut_calls_both_ends_at_their_limits_a_slot() -> None:
    # Both free ends at the minimum chip's angle (a thin chip: 10 µm of 25 µm, 23.6°).
    free = math.asin(10e-6 / 25e-6)
    assert arc_cut(free, math.pi - free, 10e-6, 25e-6) == (1.0, "down")
    assert arc_cut(0.0, math.pi) == (1.0, "down")
    # The rigid tool's slot ends at 8° and 172°: within the height map's resolution at the
    # wall (10.5° for 50 µm cells on the Ø6 mm tool), both at their limits.
    assert arc_cut(math.radians(8.0), math.radians(172.0), 1e-6, 22.5e-6,
                   wall_resolution_rad(5e-5, 3e-3)) == (1.0, "down")
    # A tool inside a wider face (20°-150°): the nearer end (the entry, 20° from up
    # milling's 0) decides, a/D from the other; mirrored, down milling.
    a, milling = arc_cut(math.radians(20.0), math.radians(150.0))
    assert milling == "up" and a == pytest.approx((1 - math.cos(math.radians(150.0))) / 2,
                                                  abs=1e-3)
    a, milling = arc_cut(math.radians(30.0), math.radians(160.0))
    assert milling == "down" and a == pytest.approx((1 + math.cos(math.radians(30.0))) / 2,
                                                    abs=1e-3)
