"""The rubbing warning names a line only where a tooth really cut a chip thinner than
``tool.chip_load_min_m`` (`minimill.cutting_table.line_warnings`).

Session 13: a new user running CAM programs from tests/corpus/ read "thickest chip below
10 µm: the edge rubs (raise the feed per tooth) on line ... 41 (0 µm), ... 50 (0 µm)":
lines whose teeth never carried a counted chip (every tooth that touched the stock there
engaged less than the core's 5 µm floor skim, ``FLOOR_SKIM_M``) were said to rub at a
0 µm chip, and raising the feed would change nothing there. The chips expected below
are computed by hand from the programs' words: a plunge's end edges each cut
``f = F/(S·z)`` a revolution (the feed per revolution F/S shared by the z edges); a slot's
thickest chip is the feed per tooth ``F/(S·z)`` too (full immersion, sin φ = 1).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import minimill
from minimill import Machine
from minimill.cutting_table import LineTable, line_warnings
from minimill.placement import place

CORPUS = Path(__file__).resolve().parent / "corpus"
RUBS = "thickest chip below 10 µm: the edge rubs (raise the feed per tooth) on line "

TOOL = {"chip_load_min_m": 10e-6, "chip_load_max_m": 76e-6}
SPINDLE = {"rated_power_w": 800.0, "rated_speed_rpm": 24000.0}


def _row(line: int, cut_s: float, chip_um: float) -> dict[str, Any]:
    """A hand-made per-line row: ``cut_s`` of cutting at a thickest chip of ``chip_um``,
    25 µm a tooth commanded (inside the tool's 10-76 µm), no spindle overload."""
    return {"line": line, "cutting_time_s": cut_s, "removed_volume_mm3": 1.0 if cut_s else 0.0,
            "max_chip_um": chip_um, "feed_per_tooth_mm": 0.025, "peak_torque_nm": 0.01,
            "peak_power_w": 10.0, "mean_power_w": 5.0, "min_spindle_rpm": 20000.0}


def test_a_line_with_no_chip_counted_does_not_rub() -> None:
    """Hand-made rows (lines with no cut between them end a run):

    - line 1, 20 ms at no counted chip (a floor skim): not named (it was, "1 (0 µm)");
    - line 3, 20 ms at 240/(20000·2) mm = 6 µm: named, 0 < 6 < 10 µm;
    - line 5, 20 ms at 25 µm: not named;
    - lines 7 + 8, 5 + 6 ms (a run of 11 ms) both without a counted chip: neither named
      (the run's thickest was taken as 0 µm and both were);
    - lines 10 + 11, 4 + 8 ms: 10 cut 3 µm, 11 no counted chip: 10 is named by its run's
      thickest counted chip (3 µm), 11 is not.
    """
    chip_6um = 240 / (20000 * 2) * 1e3  # µm
    rows = [_row(1, 0.02, 0.0), _row(2, 0.0, 0.0), _row(3, 0.02, chip_6um), _row(4, 0.0, 0.0),
            _row(5, 0.02, 25.0), _row(6, 0.0, 0.0), _row(7, 0.005, 0.0), _row(8, 0.006, 0.0),
            _row(9, 0.0, 0.0), _row(10, 0.004, 3.0), _row(11, 0.008, 0.0)]
    warnings = line_warnings(LineTable(rows), TOOL, SPINDLE)
    assert warnings == [f"{RUBS}3 (6 µm), 10 (3 µm)"], warnings


def test_a_real_rub_is_still_named() -> None:
    """A line that cut 20 ms at 9.99 µm, just under the 10 µm minimum: named; at exactly
    10 µm it is not below the minimum."""
    assert line_warnings(LineTable([_row(4, 0.02, 9.99)]), TOOL, SPINDLE) == [
        f"{RUBS}4 (9.99 µm)"]
    assert line_warnings(LineTable([_row(4, 0.02, 10.0)]), TOOL, SPINDLE) == []


@pytest.fixture(scope="module")
def estlcam() -> minimill.JobResult:
    path = CORPUS / "estlcam11_mm.nc"
    machine = place(path, Machine.default(), fit=True).machine
    return minimill.run_job(path, machine)


def test_estlcam_plunges_rub_its_corner_skims_do_not(estlcam: minimill.JobResult) -> None:
    """tests/corpus/estlcam11_mm.nc at S24000 with the default two-flute tool: the plunges
    ``G01 Z-1/-2/-3 F300`` (lines 33, 42, 51) cut ``f = 300/(24000·2) = 6.25 µm`` an edge,
    below the 10 µm minimum: named. The contour's F1200 lines cut up to
    ``1200/(24000·2) = 25 µm``: not named. The arcs closing each contour (``G02 X-1.5 Y0``,
    lines 41, 50, 59) end over the spot the plunge and the contour's first line cut: their
    teeth touch the stock for more than 10 ms without a counted chip (the table shows
    0 µm): not named. Before the fix the warning read "33 (6.36 µm), 41 (0 µm), 42 (6.4 µm),
    50 (0 µm), 51 (6.34 µm) and 1 more"."""
    rows = {r["line"]: r for r in estlcam.lines.rows}
    hand_plunge_um = 300 / (24000 * 2) * 1e3
    assert Machine.default().to_dict()["tool"]["teeth"] == 2
    for line in (33, 42, 51):
        assert rows[line]["source"].startswith("G01 Z-")
        # every edge of a plunge cuts the same chip: the mean is the feed per edge
        assert rows[line]["mean_chip_um"] == pytest.approx(hand_plunge_um, rel=0.05)
    for line in (41, 50, 59):
        assert rows[line]["source"].startswith("G02 X-1.5000 Y0.0000")
        assert rows[line]["cutting_time_s"] >= 0.01 and rows[line]["max_chip_um"] == 0.0
    (rubs,) = [w for w in estlcam.report["warnings"] if "the edge rubs" in w]
    named = [int(part.split(" (")[0]) for part in rubs[len(RUBS):].split(", ")]
    assert named == [33, 42, 51], rubs
    assert "(0 µm)" not in rubs
