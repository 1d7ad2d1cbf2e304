"""A program planned absurdly long is refused before it is simulated (`minimill.cycle_bound`).

`F0.001` (mm/min) on a 10 mm line plans 10 / 0.001 = 10 000 min = 166.7 h: before the
bound, ``minimill simulate`` planned it silently and simulated for hours. The figures
below are hand-computed from the programs' words.
"""

from __future__ import annotations

import json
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


# -- a plan of many hours under the bound is warned of before it runs (session 13) -----------

def test_a_plan_of_16_7_h_is_warned_of_naming_its_line(tmp_path: Path) -> None:
    """`G1 X80 F0.1` from X-20 (F0.1 slipped for F100): 100 mm / 0.1 mm/min = 1000 min =
    16.7 h, under the 24 h bound (not refused) but over a third of it (8 h): warned of,
    naming line 2 and its feed. A bound raised to 100 h (warning from 33.3 h) or none
    (inf) gives no warning. Planned only: simulating 16.7 h takes minutes."""
    from minimill.cycle_bound import LONG_FRACTION, long_cycle_warning

    machine = Machine.default()
    program, lines = load_program(
        _write(tmp_path, "G21 G90 G0 X-20 Y0 Z5\nG1 X80 F0.1\nM2\n"), machine)
    plan = plan_moves(program, machine)
    hand_s = 100 / 0.1 * 60
    assert hand_s <= plan.cycle_time_s < hand_s + 10.0  # the rapid before: seconds
    check_cycle_time(plan, MAX_HOURS, lines, "p.nc")  # not refused
    assert LONG_FRACTION * MAX_HOURS == pytest.approx(8.0)
    assert long_cycle_warning(plan, MAX_HOURS, lines) == (
        "the planned cycle time is 16.7 h, over 8 h (33 % of the 24 h --max-hours bound): "
        "line 2 alone plans 16.7 h (100 mm of travel at F0.1 mm/min); if that feed (or "
        "dwell) is a slip, check the F and P words and the units (G20/G21)")
    assert long_cycle_warning(plan, 100.0, lines) is None
    assert long_cycle_warning(plan, float("inf"), lines) is None


def test_a_long_plan_is_warned_of_before_the_simulation_starts(tmp_path: Path) -> None:
    """Through the CLI, the bound lowered so the run takes a second: `G1 X10 F40` plans
    10 mm / 40 mm/min = 0.25 min = 15 s on line 2; ``--max-hours 0.01`` (36 s) refuses
    nothing and warns above a third of it, 12 s. The warning is on stderr before the
    report (the work offset of --fit is printed before the run, the report after it), is
    in the report's warnings too, and the exit status is 0 (a warning, not a fault)."""
    program = _write(tmp_path, "G21 G90 G0 X0 Y0 Z5\nG1 X10 F40\nM2\n")
    hand_s = 10 / 40 * 60
    assert 0.01 * 3600 / 3 < hand_s < 0.01 * 3600
    result = CliRunner().invoke(app, ["simulate", str(program), "--fit", "--max-hours", "0.01"])
    assert result.exit_code == 0, result.output
    said = "line 2 alone plans 15 s (10 mm of travel at F40 mm/min)"
    (warning,) = [w for w in result.stderr.splitlines() if w.startswith("warning: ")]
    assert warning.startswith("warning: the planned cycle time is ") and said in warning
    assert "over 12 s (33 % of the 0.01 h --max-hours bound)" in warning
    total_s = float(warning.split("cycle time is ")[1].split(" s,")[0])
    assert hand_s <= total_s < hand_s + 2.0  # plus the rapid to X0 Y0 Z5
    assert result.output.index(said) < result.output.index("max contour error")
    json_run = CliRunner().invoke(app, ["simulate", str(program), "--fit", "--json",
                                        "--max-hours", "0.01"])
    assert json_run.exit_code == 0, json_run.output
    assert said in json_run.stderr
    report = json.loads(json_run.stdout)
    assert [w for w in report["warnings"] if said in w]


def test_a_normal_program_gets_no_long_plan_warning(tmp_path: Path) -> None:
    """The same 15 s program at the default 24 h bound (warning from 8 h): no word."""
    program = _write(tmp_path, "G21 G90 G0 X0 Y0 Z5\nG1 X10 F40\nM2\n")
    result = CliRunner().invoke(app, ["simulate", str(program), "--fit"])
    assert result.exit_code == 0, result.output
    assert "planned cycle time is" not in result.output
    assert "alone plans" not in result.output
