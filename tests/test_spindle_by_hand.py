"""A spindle switched on by hand (``spindle_rpm`` / ``--spindle-rpm``, trial finding F14).

jscut, Voxelizer and many hobby-router posts write no spindle word: the router's spindle is
switched on by hand. LinuxCNC starts with the spindle stopped, so such a cut is a
``spindle_off_in_cut`` fault; the option starts the run as if the program began with
``S<rpm> M3`` and the program's own words act after that as LinuxCNC runs them: M5 stops the
spindle (rs274's STOP_SPINDLE_TURNING), S<n> M3 sets a new speed, M3 alone keeps the speed in
force (the modal S). The figures below are those rules applied by hand to small programs.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from minimill.cli import app
from minimill.gcode import parse_gcode
from minimill.job import JobResult, run_job
from typer.testing import CliRunner

runner = CliRunner()

#: A 1 mm deep slot along X with no spindle word (as jscut writes it): line 4 cuts.
SLOT = "G21 G90 G17\nG0 X5 Y25 Z2\nG1 Z-1 F50\nG1 X20 F200\nG0 Z5\nM2\n"
NOTE = "spindle taken as turning clockwise at 12000 rpm"


def _rpm_by_line(text: str, **options: object) -> dict[int, float]:
    return {m.line: m.spindle_rpm for m in parse_gcode(text, **options).moves}


def test_the_program_starts_as_if_it_began_with_s_m3() -> None:
    assert _rpm_by_line(SLOT, spindle_rpm=12000) == {2: 12000.0, 3: 12000.0, 4: 12000.0,
                                                     5: 12000.0}
    # without it the spindle starts stopped, as LinuxCNC's does
    assert set(_rpm_by_line(SLOT).values()) == {0.0}


def test_m5_stops_it_and_the_stop_is_named() -> None:
    text = "G21 G90\nG0 X0 Y0 Z1\nG1 Z-1 F100\nG1 X10\nM5\nG1 X20\nM3\nG1 X30\nM2\n"
    program = parse_gcode(text, spindle_rpm=12000)
    rpm = {m.line: m.spindle_rpm for m in program.moves}
    # M5 stops it; M3 with no S turns it again at the modal S (the option's 12000)
    assert rpm == {2: 12000.0, 3: 12000.0, 4: 12000.0, 6: 0.0, 8: 12000.0}
    assert any("M5 at line 5 stopped it" in w for w in program.warnings), program.warnings
    assert program.notes == [f"{NOTE} from the program's start (--spindle-rpm / spindle_rpm); "
                             "the program has no spindle command before line 5"]


def test_the_programs_own_s_m3_overrides_it() -> None:
    text = "G21 G90\nG0 X0 Y0 Z1\nS8000 M3\nG1 Z-1 F100\nG1 X10\nM2\n"
    program = parse_gcode(text, spindle_rpm=12000)
    assert {m.line: m.spindle_rpm for m in program.moves} == {2: 12000.0, 4: 8000.0,
                                                              5: 8000.0}
    # the program starts its spindle before its first feed move: the option covered line 2 only
    (note,) = program.notes
    assert "sets the spindle itself at line 3, before its first feed move (line 4)" in note
    assert "only covered the moves before line 3" in note


@pytest.mark.parametrize("bad", [0.0, -100.0, float("nan"), float("inf"), "12000"])
def test_bad_values_are_refused_naming_the_option(bad: object) -> None:
    with pytest.raises(ValueError, match="spindle_rpm"):
        parse_gcode(SLOT, spindle_rpm=bad)  # type: ignore[arg-type]


def _run(tmp_path: Path, **options: object) -> JobResult:
    prog = tmp_path / "slot.nc"
    prog.write_text(SLOT)
    return run_job(prog, gcode_options=options)


def test_the_slot_cuts_with_it_and_crashes_without_it(tmp_path: Path) -> None:
    crashed = _run(tmp_path).report
    (fault,) = [f for f in crashed["faults"] if f["kind"] == "spindle_off_in_cut"]
    assert "--spindle-rpm <rpm>" in fault["message"] and "spindle_rpm=" in fault["message"]
    assert not [n for n in crashed["notes"] if NOTE in n]
    result = _run(tmp_path, spindle_rpm=12000)
    assert not [f for f in result.report["faults"] if f["kind"] == "spindle_off_in_cut"]
    assert [n for n in result.report["notes"] if NOTE in n]
    # the default spindle has a speed loop (no drop under load): the slot runs at the S given
    row = next(r for r in result.lines.rows if r["line"] == 4)
    assert row["removed_volume_mm3"] > 0.0 and row["min_spindle_rpm"] == pytest.approx(12000.0)


def test_above_the_rated_speed_it_is_warned_about_under_the_options_name() -> None:
    from minimill.gcode.spindle import overspeed_warning

    # the default spindle's rated speed is 24 000 rpm: 30 000 is past it from the first move
    warning = overspeed_warning(parse_gcode(SLOT, spindle_rpm=30000), 24000.0)
    # No S word sets it: the warning names the option's speed, not an S word on line 2.
    assert warning is not None and "30000 rpm set by no S word (--spindle-rpm" in warning
    assert "S30000" not in warning and "(lower the speed," in warning


@pytest.mark.parametrize("bad", ["0", "-5", "nan", "inf"])
def test_the_cli_refuses_a_bad_value(tmp_path: Path, bad: str) -> None:
    prog = tmp_path / "slot.nc"
    prog.write_text(SLOT)
    out = tmp_path / "run"
    r = runner.invoke(app, ["simulate", str(prog), "--fit", "--out", str(out),
                            f"--spindle-rpm={bad}"])
    assert r.exit_code == 2, r.output
    assert "--spindle-rpm" in r.output and "Traceback" not in r.output
    assert not out.exists()


def test_the_cli_reports_it_in_the_notes(tmp_path: Path) -> None:
    prog = tmp_path / "slot.nc"
    prog.write_text(SLOT)
    r = runner.invoke(app, ["simulate", str(prog), "--fit", "--json", "--spindle-rpm", "12000"])
    assert r.exit_code in (0, 1), r.output
    report = json.loads(r.stdout)
    assert not [f for f in report["faults"] if f["kind"] == "spindle_off_in_cut"]
    assert [n for n in report["notes"] if NOTE in n]


def test_one_stopped_feed_move_is_counted_in_the_singular() -> None:
    """M5 before a single feed move: "on 1 feed move", not "1 feed moves"."""
    program = parse_gcode("G21 G90\nS10000 M3\nG1 X5 F300\nM5\nG1 X6\nM2\n")
    (warned,) = [w for w in program.warnings if w.startswith("the spindle is stopped on")]
    assert warned.startswith("the spindle is stopped on 1 feed move: line 5 (1 move; M5 at ")
