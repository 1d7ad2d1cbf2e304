"""The drives' share of the contour error (issue 12's contour targets are the servo's).

With cutting on and the default Ø6 mm tool's bending mode, the tool point is the sleds plus the
tool's deflection, and the report's `max_contour_error_um` is the tool point's. The report also
carries `drives_contour_error_um`: the sleds' own distance to the programmed path on the feed
moves (its rapids' are left out, as the tool point's are). Checked here
against an independent computation from the recorded sled positions (numpy point-to-segment
distances to the program's polyline, not the core's contour search), recorded at every servo
tick so that the two maxima are over the same ticks.
"""

from __future__ import annotations

import itertools

import minimill
import numpy as np
import pytest
from minimill import Machine
from minimill.report import drives_contour_text

# The seed's slotting case (gcode_samples/slot.nc): straight moves only, so the programmed
# path is the polyline of the move end points.
PROGRAM = """G21 G90 G17 G94 G54
S23400 M3
G0 Z5
G0 X-5 Y20
G0 Z-0.3
G1 X65 F2100
G0 Z5
M5
M2
"""
# End points in program coordinates (the start is the machine's home).
POINTS_MM = [(None, None, 5.0), (-5.0, 20.0, None), (None, None, -0.3), (65.0, None, None),
             (None, None, 5.0)]


def _polyline_m(machine: Machine) -> np.ndarray:
    off = np.asarray(machine.work_offset_mm)
    p = np.asarray(machine.home_mm, dtype=float)
    pts = [p.copy()]
    for q in POINTS_MM:
        p = np.array([p[i] if q[i] is None else q[i] + off[i] for i in range(3)])
        pts.append(p.copy())
    return np.asarray(pts) / 1e3


def _distance_to_polyline(x: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Each row of `x` to its nearest point of the polyline, m (every segment tried)."""
    best = np.full(len(x), np.inf)
    for a, b in itertools.pairwise(pts):
        ab = b - a
        tau = np.clip((x - a) @ ab / (ab @ ab), 0.0, 1.0)
        d = np.linalg.norm(x - (a + tau[:, None] * ab), axis=1)
        best = np.minimum(best, d)
    return best


def _run(tmp_path, machine: Machine):
    path = tmp_path / "slot.nc"
    path.write_text(PROGRAM)
    return minimill.run_job(path, machine.with_values({"recording.rate_hz": 5000.0}))


@pytest.fixture(scope="module")
def flexible(tmp_path_factory):
    machine = Machine.default()
    return machine, _run(tmp_path_factory.mktemp("flex"), machine)


def test_drives_figure_is_the_sleds_distance_to_the_path(flexible) -> None:
    machine, r = flexible
    s = r.signals
    assert len(s["t"]) > 10_000  # every servo tick recorded
    d = _distance_to_polyline(s["actual"], _polyline_m(machine))
    rep = r.report
    # The figure is the feed moves' (the rapids are left out, session 25): the ticks of the
    # program's G1 line, read from its text.
    line = np.asarray(s["line"])
    feed = np.array([PROGRAM.splitlines()[k - 1].startswith("G1") for k in line])
    # rel 5e-6: the report rounds to 6 significant digits.
    assert rep["drives_contour_error_um"] == pytest.approx(d[feed].max() * 1e6, rel=5e-6)
    i = int(np.flatnonzero(feed)[np.argmax(d[feed])])
    assert rep["drives_worst_line"] == int(line[i])


def test_the_tool_point_adds_the_tools_bending(flexible) -> None:
    _machine, r = flexible
    rep = r.report
    # The tool bends under the cut (5.9 N/µm under ~20 N), so the tool point's contour error is
    # larger than the sleds'; the sleds themselves are those of a rigid tool's run within the
    # tolerance test_tuning_cascade.py holds their following errors to (5 % + 0.1 µm).
    assert rep["max_contour_error_um"] > rep["drives_contour_error_um"] + 1.0
    text = drives_contour_text(rep)
    assert text is not None and f"{rep['drives_contour_error_um']:.2f} µm" in text


def test_without_a_tool_mode_the_two_figures_are_one(tmp_path) -> None:
    r = _run(tmp_path, Machine.preset("rigid"))
    rep = r.report
    assert rep["drives_contour_error_um"] == pytest.approx(rep["max_contour_error_um"], abs=1e-9)
    assert drives_contour_text(rep) is None
    off = _run(tmp_path, Machine.default().with_values({"cutting.enabled": False}))
    assert off.report["drives_contour_error_um"] == off.report["max_contour_error_um"]
    assert off.report["drives_worst_line"] == off.report["worst_line"]


def test_a_report_of_an_earlier_version_still_reads(flexible) -> None:
    """Run folders written before these keys existed lack them; they are read, not refused."""
    from minimill import report_schema

    _machine, r = flexible
    old = {k: v for k, v in r.report.items() if not k.startswith("drives_")}
    report_schema.check(old)
    del old["max_contour_error_um"]
    with pytest.raises(ValueError, match="max_contour_error_um: missing"):
        report_schema.check(old)
