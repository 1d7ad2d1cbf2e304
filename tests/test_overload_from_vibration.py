"""A tool overload whose force the tool's own swing made is said to be an upper bound.

Session 35's trial of Carbide Create output: a Ø3.17 mm end mill (its ``TOOL/MILL`` header)
cutting 0.2 mm deep at 2 µm a tooth "broke" 42 ms into the cut, at 244 N, where the steady
cut's force is a few newtons (``K_T b f_z + K_TE b``). The cut is far beyond its lobe (the
beam-scaled mode of a Ø3.17 mm tool), the chatter grew without the flank's contact that
bounds real chatter, and the monitor had no window to judge it in. The fault stays (the cut
chatters, beyond what the tool can take steadily); its message says the force is the
vibration's, with the figures checked here against their closed forms.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from minimill import Machine
from minimill.job import run_job
from minimill.report import REGEN_PERIODS, overload_from_vibration

#: The trial's program, written again: Carbide Create's header, a plunge, a 40 mm pass.
PROGRAM = ("G90\nG21\n(TOOL/MILL,3.17, 0.00, 0.00, 0.00)\nM6T102\nM03S18000\nG0X10Y10\nG0Z2\n"
           "G1Z-0.2F381.0\nX50Y10F100.0\nZ5.000\nM02\n")


def test_a_break_by_the_tools_own_swing_says_its_force_is_an_upper_bound(tmp_path: Path) -> None:
    p = tmp_path / "carbide_light.nc"
    p.write_text(PROGRAM)
    r = run_job(p, Machine.default())
    faults = [f for f in r.report["faults"] if f["kind"] in ("tool_overload", "tool_broken")]
    # the overload, then the break, both on line 9: the first says it all, the second a clause
    assert [(f["kind"], f["line"]) for f in faults] == [("tool_overload", 9), ("tool_broken", 9)]
    assert faults[1]["message"].endswith("; this force comes from the tool's vibration, as the "
                                         "line's first fault says: an upper bound")
    msg = faults[0]["message"]
    assert "this force comes from the tool's vibration: the line's thickest chip" in msg, msg
    # (an overload without a break of its own claims no break)
    assert "the force is an upper bound of a cut that chatters" in msg and "break" not in msg
    # the steady cut's force is a few newtons: the break's is not the cut's
    mat = Machine.default().section("material")
    steady = mat["kt_n_per_m2"] * 0.2e-3 * 100.0 / (2 * 18000.0) * 1e-3 \
        + mat["edge_kte_n_per_m"] * 0.2e-3
    assert steady < 10.0
    for f in faults:
        force = float(f["message"].split("lateral cutting force ")[1].split(" N")[0])
        assert force > 10 * steady
    # the Ø3.17 mm beam's mode: f_n ∝ d/L² (k ∝ d⁴/L³, m ∝ d²L) at the machine tool's 20 mm
    # stick-out, from the default tool's 10.96 kHz
    comp = Machine.default().axis_dict("x")["compliance"]
    f0 = math.sqrt(comp["stiffness_n_per_m"] / comp["mass_kg"]) / (2 * math.pi)
    f_n = f0 * 3.17 / 6.0
    assert f"at its {f_n:.0f} Hz bending mode" in msg, msg
    # the flank's limit V_c·tan 10°, V_c = πD·n/60
    v_c = math.pi * 3.17e-3 * 18000.0 / 60.0
    assert f"V_c·tan 10° = {v_c * math.tan(math.radians(10.0)):.2g} m/s" in msg, msg


def _fault() -> dict[str, object]:
    return {"kind": "tool_overload", "line": 9, "message": "lateral cutting force 130 N passes"}


@pytest.mark.parametrize(("chip_per_feed", "said"), [(3.0, False), (REGEN_PERIODS + 1.0, False),
                                                      (40.0, True)])
def test_only_a_chip_the_feed_cannot_make_is_read_as_the_tools_swing(
        chip_per_feed: float, said: bool) -> None:
    """Without vibration a chip is at most four feeds per tooth thick (a tooth that left the
    cut leaves its chip to the next, four tooth periods of surface): a line whose thickest
    chip is within that is an overload of the cut itself, and its message is left alone; at
    40 feeds the swing is at least (40 − 4)·f_z/2, and at 20 µm a tooth on the Ø6 mm tool at
    S10000 that moves the tip at 2π·10.96 kHz·0.36 mm = 25 m/s, far past V_c·tan 10°."""
    from minimill.gcode import parse_gcode

    program = parse_gcode("G21 G90\nS10000 M3\nG0 X0 Y0 Z1\nG1 Z-1 F200\nG1 X10 F400\n"
                          "G1 X20\nM2\n")
    fz_mm = 0.02
    rows = [{"line": 9, "max_chip_um": chip_per_feed * fz_mm * 1e3, "feed_per_tooth_mm": fz_mm}]
    # a line without a turning spindle's move (line 9 is none of this program's): left alone
    faults = [_fault()]
    overload_from_vibration(faults, rows, program, Machine.default())
    assert "tool's vibration" not in str(faults[0]["message"])
    faults = [{**_fault(), "line": 5}]
    overload_from_vibration(faults, [{**rows[0], "line": 5}], program, Machine.default())
    assert ("this force comes from the tool's vibration" in str(faults[0]["message"])) is said
    # a rigid tool cannot swing: nothing said whatever the chip
    rigid = Machine.default().with_values({"axes.x.compliance.model": "none",
                                           "axes.y.compliance.model": "none"})
    faults = [{**_fault(), "line": 5}]
    overload_from_vibration(faults, [{**rows[0], "line": 5}], program, rigid)
    assert "tool's vibration" not in str(faults[0]["message"])


def test_simulate_says_what_the_lobes_say_of_the_cut_the_swing_broke_the_tool_in(
        tmp_path: Path) -> None:
    """The monitor had no window to judge the chatter in (the tool broke 42 ms into the cut),
    so no chatter advice; the overload's note gives it instead: the line's cut beyond its
    lobe, whose critical depth is the semi-discretization's of the Ø3.17 mm beam's mode (the
    machine tool's scaled, `LobeConfig.from_machine(tool=)`) in a slot at S18000 and the
    line's programmed feed per tooth, and the depth the lobes advise is that over 1.25."""
    from minimill import chatter
    from minimill.program import Tool

    p = tmp_path / "carbide_light.nc"
    p.write_text(PROGRAM)
    r = run_job(p, Machine.default())
    assert not (r.report.get("chatter") or {}).get("detected")
    text = r.advise_chatter()
    assert text is not None and r.report["notes"][0] == text
    # (the overload comes first, on the same line as the break)
    assert text.startswith("the tool's overload on line 9 comes from chatter, which the monitor "
                           "had no window to judge (its force came from the tool's swing"), text
    # the cut as programmed: F/(N·S) (the table's mean is lower, the tool broke accelerating)
    row = next(x for x in r.lines.rows if x["line"] == 9)
    feed = 100.0 / (2 * 18000.0) * 1e-3
    assert row["feed_per_tooth_mm"] * 1e-3 < feed
    cfg = chatter.LobeConfig.from_machine(Machine.default(), "x", 1.0, "down",
                                          tool=Tool(102, diameter_mm=3.17)).with_cut(
        feed_per_tooth_m=feed)
    want = chatter.critical_depth(cfg.modal, cfg.cut, 18000.0, modal_y=cfg.modal_y,
                                  rel_tol=1e-4)
    assert f"whose critical depth there is {want * 1e3:.3g} mm" in text, (text, want)
    assert f"cut at most {want / 1.25 * 1e3:.3g} mm deep at S18000" in text, text
    # asked again: the same note, once
    assert r.advise_chatter() == text and r.report["notes"].count(text) == 1
