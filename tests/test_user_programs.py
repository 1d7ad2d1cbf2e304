"""What programs we did not write exposed (session 10, tried as a new user would).

Each test holds one finding against an independent reference: a closed form, or
LinuxCNC's ``rs274`` (its canonical calls, committed as ``.canon`` fixtures in
``tests/corpus/``). The programs' origins are in ``tests/corpus/SOURCES.md``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

import minimill
from minimill import Machine, verdict
from minimill.report import servo_loops_text

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "corpus"


# -- a chip thicker than the tool is outside the model ------------------------------------------

#: CAMotics' ``examples/locket/engrave.ngc`` (a laser-style engraving: ``M3 S100``, F1016
#: along the stock top) reduced to its one cut: 1016 mm/min at 100 rpm on the two-flute
#: tool is a feed per tooth of 1016 / (100 · 2) = 5.08 mm, beyond the tool's 3 mm radius.
CRAWL = "G21 G90\nM3 S100\nG0 X10 Y10 Z1\nG1 Z-0.5 F1016\nG1 X30\nG0 Z5\nM5\nM30\n"


@pytest.fixture(scope="module")
def crawl_report(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    path = tmp_path_factory.mktemp("crawl") / "crawl.nc"
    path.write_text(CRAWL)
    machine = Machine.default().with_values(
        {"work_offset_m.x": 0.03, "work_offset_m.y": 0.03, "work_offset_m.z": -0.05})
    return minimill.run_job(path, machine).report


def test_a_chip_thicker_than_the_tool_radius_is_a_model_range_fault(
        crawl_report: dict[str, Any]) -> None:
    """Session 10: this cut reported 70-117 kN on Z and a 162-180 mm chip from a Ø6 mm tool
    under "servo loops stable" (report ``stable: true``): the plausibility check looked at the
    lateral force only. The feed per tooth alone, 5.08 mm (closed form above), is past the
    3 mm radius; the reported chip is past it too, and the report now says the model left its
    range and claims no stability."""
    machine = Machine.default()
    radius_um = 0.5 * machine.to_dict()["tool"]["diameter_m"] * 1e6
    feed_per_tooth_um = 1016.0 / (100.0 * 2) * 1e3
    assert feed_per_tooth_um > radius_um
    line5 = [w for w in crawl_report["cutting"]["worst_lines"] if w["line"] == 5]
    # the line's feed per tooth is the sleds' (it accelerates to F): below F/(nz), past r
    assert line5 and radius_um < 1e3 * line5[0]["feed_per_tooth_mm"] <= feed_per_tooth_um
    chip, _line = verdict.thickest_chip(crawl_report["cutting"])
    assert chip is not None and chip > radius_um
    faults = [f for f in crawl_report["faults"] if f["kind"] == "model_range"
              and f["figure"] == "cutting.operations.max_chip_um"]
    assert len(faults) == 1
    assert f"beyond {radius_um:.4g} µm" in faults[0]["message"]
    assert crawl_report["verdict"] == "faults" and crawl_report["stable"] is False
    assert servo_loops_text(crawl_report) == "servo loops not judged: model out of its range"


def test_the_chip_ceiling_is_the_radius(crawl_report: dict[str, Any]) -> None:
    """Just inside the 3 mm radius no chip fault, just past it one (the other figures of
    the report set low, so that only the chip is judged)."""
    machine = Machine.default()
    radius_um = 0.5 * machine.to_dict()["tool"]["diameter_m"] * 1e6
    for factor, faults in ((0.99, 0), (1.01, 1)):
        rep = json.loads(json.dumps(crawl_report))
        rep["max_contour_error_um"] = 1.0
        rep["chatter"]["vibration_amplitude_um"] = 1.0
        rep["cutting"]["peak_force_n"] = {"x": 1.0, "y": 1.0, "z": 1.0}
        for a in "xyz":
            rep["axes"][a]["max_following_error_um"] = 1.0
            rep["axes"][a]["peak_voltage_v"] = 1.0
        for op in rep["cutting"]["operations"]:
            op["max_chip_um"] = min(op["max_chip_um"], factor * radius_um)
        rep["cutting"]["operations"][0]["max_chip_um"] = factor * radius_um
        found = verdict.plausibility(rep, machine)
        assert [f["figure"] for f in found] == ["cutting.operations.max_chip_um"] * faults
