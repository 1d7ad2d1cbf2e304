"""The contour error's headline leaves the rapids out (session 24's trial, finding F12).

A G0 is a positioning: LinuxCNC plans it with no path tolerance and the tool should be clear of
the stock on it, so the report's ``max_contour_error_um`` (and ``drives_contour_error_um``) are
the feed moves', and a rapid that ran further off its line is said apart
(``rapid_contour_error_um``). Checked against the full-rate recording, with each tick classed by
its source line's motion word read from the program text here (not by the planner's flags).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from minimill import Machine, run_job

#: Rapids at the machine's full speed round a corner (the rapid's contour error), then a slow
#: feed move well inside the travel; every line is all G0 or all G1, so its ticks' class is
#: its line's.
PROGRAM = """\
G21 G90 G17 G94
G0 X10 Y10 Z5
G0 X60 Y10
G0 X60 Y60
G1 Z2 F300
G1 X30 Y60 F300
G1 X30 Y40
G0 Z10
G0 X10 Y10
M2
"""


def _full_rate(machine: Machine) -> Machine:
    return machine.with_values({"recording.rate_hz": machine.servo_rate_hz,
                                "cutting.enabled": False})


def _classes(text: str) -> dict[int, str]:
    """Line number -> "G0"/"G1" from the program text (the modal motion word)."""
    out, mode = {}, None
    for n, raw in enumerate(text.splitlines(), 1):
        m = re.search(r"\bG0*([01])(?!\d)", raw)
        if m:
            mode = "G" + m.group(1)
        out[n] = mode
    return out


def test_the_headline_is_the_feed_moves_and_the_rapids_are_said_apart(tmp_path: Path) -> None:
    prog = tmp_path / "rapid_corner.nc"
    prog.write_text(PROGRAM)
    res = run_job(prog, _full_rate(Machine.default()))
    rep = res.report
    sig = res.signals
    line = np.asarray(sig["line"])
    ce = np.asarray(sig["contour_error"]) * 1e6
    assert len(ce) >= round(rep["cycle_time_s"] * Machine.default().servo_rate_hz)
    cls = _classes(PROGRAM)
    rapid = np.array([cls.get(int(k)) == "G0" for k in line])
    assert rapid.any() and (~rapid).any()
    feed_max, rapid_max = ce[~rapid].max(), ce[rapid].max()
    # The design of the program: the rapid corner runs further off than the slow feed.
    assert rapid_max > feed_max
    assert rep["max_contour_error_um"] == pytest.approx(feed_max, rel=1e-5)
    assert cls[rep["worst_line"]] == "G1"
    assert rep["rapid_contour_error_um"] == pytest.approx(rapid_max, rel=1e-5)
    assert cls[rep["rapid_worst_line"]] == "G0"
    assert rep["rapid_worst_line_source"] == PROGRAM.splitlines()[rep["rapid_worst_line"] - 1]
    # Without cutting the sleds are the tool point: the drives' figure is the same one.
    assert rep["drives_contour_error_um"] == rep["max_contour_error_um"]


def test_a_rapid_below_the_feed_moves_is_not_reported(tmp_path: Path) -> None:
    """A short rapid along one axis after a small fast circle (its centripetal lag takes the
    tool off the arc): the rapids' largest is below the feed moves', so there is no rapid
    figure, and the headline is the whole job's."""
    prog = tmp_path / "straight_rapid.nc"
    prog.write_text("G21 G90 G94 G17\nG0 X10 Y10 Z5\nG1 X20 F5000\nG2 X20 Y10 I-3 J0\nG0 X50\n"
                    "M2\n")
    res = run_job(prog, _full_rate(Machine.default()))
    ce = np.asarray(res.signals["contour_error"]) * 1e6
    rep = res.report
    assert rep["rapid_contour_error_um"] is None and rep["rapid_worst_line"] is None
    assert rep["max_contour_error_um"] == pytest.approx(ce.max(), rel=1e-5)


def test_a_drilling_jobs_headline_leaves_its_positioning_out(tmp_path: Path) -> None:
    """G81: every XY motion is a rapid (the positioning between holes), so the feed moves'
    ticks are among those whose commanded XY stands still: the headline is at most their
    largest, while the XY positioning's error is the rapid figure (or below the headline)."""
    prog = tmp_path / "drill.nc"
    prog.write_text("G21 G90 G17 G94 G98\nS8000 M3\nG0 X10 Y10 Z5\n"
                    "G81 X20 Y20 Z-1 R1 F200\nX60 Y20\nX60 Y70\nX20 Y70\nG80\nG0 Z10\nM5\nM2\n")
    res = run_job(prog, _full_rate(Machine.default()))
    rep = res.report
    cmd = np.asarray(res.signals["commanded"])
    ce = np.asarray(res.signals["contour_error"]) * 1e6
    xy_still = np.r_[True, np.all(np.diff(cmd[:, :2], axis=0) == 0.0, axis=1)]
    assert rep["max_contour_error_um"] <= ce[xy_still].max() + 1e-9
    # The positioning runs further off than any plunge (the program's design): so the job's
    # largest error is on a rapid tick, and the rapids' figure is it.
    moving_max = ce[~xy_still].max()
    assert moving_max > rep["max_contour_error_um"] + 1e-9
    assert rep["rapid_contour_error_um"] == pytest.approx(ce.max(), rel=1e-5)
    assert rep["max_contour_error_um"] < rep["rapid_contour_error_um"]


def test_a_program_of_rapids_only_has_no_feed_figure(tmp_path: Path) -> None:
    prog = tmp_path / "rapids.nc"
    prog.write_text("G21 G90\nG0 X10 Y10 Z5\nG0 X60 Y60\nM2\n")
    res = run_job(prog, _full_rate(Machine.default()))
    rep = res.report
    ce = np.asarray(res.signals["contour_error"]) * 1e6
    assert rep["max_contour_error_um"] is None and rep["worst_line"] is None
    assert rep["rapid_contour_error_um"] == pytest.approx(ce.max(), rel=1e-5)
