"""A program planned absurdly long is refused before it is simulated (`minimill.cycle_bound`).

`F0.001` (mm/min) on a 10 mm line plans 10 / 0.001 = 10 000 min = 166.7 h: before the
bound, ``minimill simulate`` planned it silently and simulated for hours. The figures
below are hand-computed from the programs' words.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

import minimill
from minimill import Machine
from minimill.cli import app
from minimill.cycle_bound import MAX_HOURS, check_cycle_time
from minimill.job import load_program
from minimill.planner import plan_moves

ROOT = Path(__file__).resolve().parent.parent
SLOW = "G21 G90 G0 X0 Y0 Z5\nG1 X10 F0.001\n"


def _write(tmp_path: Path, text: str, name: str = "slow.nc") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_feed_of_f0_001_is_refused_naming_its_line(tmp_path: Path) -> None:
    program = _write(tmp_path, SLOW)
    result = CliRunner().invoke(app, ["simulate", str(program), "--fit"])
    assert result.exit_code == 2
    # 10 mm at 0.001 mm/min: 10 000 min = 166.7 h, on line 2, the F word at column 8
    assert (f"{program}:2:8: error: the planned cycle time is 167 h, more than the 24 h "
            "bound (--max-hours): line 2 alone plans 167 h (10 mm of travel at F0.001 "
            "mm/min)") in result.output
    assert "Traceback" not in result.output


def test_a_dwell_of_a_day_is_refused_at_its_p_word(tmp_path: Path) -> None:
    """`G4 P100000` (milliseconds meant, seconds read): 100 000 s = 27.8 h."""
    program = _write(tmp_path, "G21 G90 G0 X0 Y0 Z5\nG4 P100000\nG1 X10 F100\nM2\n")
    result = CliRunner().invoke(app, ["simulate", str(program), "--fit", "--json"])
    assert result.exit_code == 2
    assert f"{program}:2:4: error: the planned cycle time is 27.8 h" in result.output
    assert "line 2 alone plans 27.8 h (a dwell of 100000 s)" in result.output


def test_the_bound_is_the_callers(tmp_path: Path) -> None:
    """`G1 X10 F1`: 10 mm at 1 mm/min, 600 s on line 2 (the rapid before it takes well under
    10 s). A bound of 590 s refuses it, naming 10 min on line 2; one of an hour does not."""
    machine = Machine.default()
    program, lines = load_program(_write(tmp_path, "G21 G90 G0 X0 Y0 Z5\nG1 X10 F1\nM2\n"),
                                  machine)
    plan = plan_moves(program, machine)
    assert 600.0 <= plan.cycle_time_s < 610.0
    with pytest.raises(minimill.GCodeError) as caught:
        check_cycle_time(plan, 590.0 / 3600.0, lines, "p.nc")
    assert (caught.value.line, caught.value.col) == (2, 8)
    assert "line 2 alone plans 10 min (10 mm of travel at F1 mm/min)" in caught.value.message
    check_cycle_time(plan, 1.0, lines, "p.nc")


def test_run_job_refuses_before_simulating(tmp_path: Path) -> None:
    program = _write(tmp_path, SLOW)
    machine = Machine.default().with_values(
        {"work_offset_m.x": 0.05, "work_offset_m.y": 0.055, "work_offset_m.z": -0.06})
    with pytest.raises(minimill.GCodeError) as caught:
        minimill.run_job(program, machine, max_hours=MAX_HOURS)
    assert (caught.value.line, caught.value.col) == (2, 8)


@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_a_bound_that_is_no_number_of_hours_is_refused(tmp_path: Path, value: str) -> None:
    result = CliRunner().invoke(app, ["simulate", str(_write(tmp_path, SLOW)),
                                      "--max-hours", value])
    assert result.exit_code == 2
    assert "error: --max-hours must be a number of hours above 0" in result.output


@pytest.mark.parametrize("sample", sorted((ROOT / "gcode_samples").glob("*.nc")),
                         ids=lambda p: p.name)
def test_the_samples_are_within_the_bound(sample: Path) -> None:
    machine = Machine.default()
    program, lines = load_program(sample, machine)
    plan = plan_moves(program, machine)
    # every sample is a job of minutes at most
    assert plan.cycle_time_s < 3600.0
    check_cycle_time(plan, MAX_HOURS, lines, str(sample))


def test_a_sample_simulates_with_the_default_bound(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["simulate", str(ROOT / "gcode_samples" / "arcs.nc"),
                                      "--json"])
    assert result.exit_code in (0, 1), result.output
    assert "planned cycle time" not in result.output
