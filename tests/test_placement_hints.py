"""What the placement says when it refuses or moves a job (the session-24 trial's F6, F9): the
part larger than the travel names the axis, the key and the value that make it fit, and
--fit says where the program went and where the stock stayed when they no longer meet.

References: the default machine's travel (X, Y 0..110 mm, Z -110..0 mm, README "Your own
program") and stock (X0..60 Y0..50 Z-10..0 mm, work coordinates, `minimill config
--default`); the spans and offsets below are worked out by hand from the programs' words.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from minimill import Machine
from minimill.placement import Frame, PlacementError, place

ROOT = Path(__file__).resolve().parent.parent


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "minimill", *args], capture_output=True,
                          text=True, env=dict(os.environ), cwd=cwd, timeout=600)


# -- F6: the part larger than the travel -----------------------------------------------------


@pytest.mark.parametrize(("moves", "hints", "not_named"), [
    # X 0..150 (150 mm > 110): X's maximum goes to 0 + 150 mm; Y 0..50 fits
    ("G0 X0 Y0 Z5\nG1 Z-1 F100\nG1 X150\nG1 Y50\n",
     ["raise axes.x.sled.max_limit_m (0.11 m now) to 0.15 m"], ["axes.y", "axes.z"]),
    # X -1.5..118.2 (119.7 mm) and Y 0..333.3: rounded up to whole mm, 0.12 and 0.334 m
    ("G0 X-1.5 Y0 Z5\nG1 Z-1 F100\nG1 X118.2\nG1 Y333.3\n",
     ["raise axes.x.sled.max_limit_m (0.11 m now) to 0.12 m",
      "raise axes.y.sled.max_limit_m (0.11 m now) to 0.334 m"], ["axes.z"]),
    # Z 5..-120 (125 mm > 110): Z homes at the top (0), so its minimum goes down to -125 mm
    ("G0 X0 Y0 Z5\nG1 Z-120 F100\n",
     ["lower axes.z.sled.min_limit_m (-0.11 m now) to -0.125 m"], ["axes.x", "axes.y"]),
])
def test_a_part_larger_than_the_travel_names_the_key_that_makes_it_fit(
        tmp_path: Path, moves: str, hints: list[str], not_named: list[str]) -> None:
    job = tmp_path / "big.nc"
    job.write_text("G21 G90\n" + moves + "M2\n")
    with pytest.raises(PlacementError) as caught:
        place(job, Machine.default(), fit=True)
    message = str(caught.value)
    assert "the part is larger than the machine's travel" in message
    for hint in hints:
        assert hint in message
    for key in not_named:
        assert f"raise {key}" not in message and f"lower {key}" not in message
    assert "`extends: default`" in message
    # the machine file the message spells out is one that takes the program
    axes = re.search(r"`(axes: \{.*\})`", message)
    assert axes is not None
    bigger = tmp_path / "bigger.yaml"
    bigger.write_text(f"extends: default\n{axes.group(1)}\n")
    machine = Machine.from_yaml(bigger)
    placed = place(job, machine, fit=True)
    frame = Frame.from_machine(placed.machine)
    assert placed.extents is not None
    span = placed.extents.work_max - placed.extents.work_min
    travel = [hi - lo for lo, hi in zip(frame.min_mm, frame.max_mm, strict=True)]
    assert all(s <= t + 1e-9 for s, t in zip(span, travel, strict=True))


def test_the_cli_refusal_at_the_machines_offset_carries_the_hint(tmp_path: Path) -> None:
    job = tmp_path / "wide.nc"
    job.write_text("G21 G90\nG0 X0 Y0 Z5\nG1 Z-1 F100\nG1 X150\nM2\n")
    r = _cli("simulate", str(job))
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "raise axes.x.sled.max_limit_m (0.11 m now) to 0.15 m" in r.stderr


# -- F9: --fit and a stock that is not the program's -------------------------------------------

_STOCK = ("extends: default\nstock: {x_min_m: 0.0, x_max_m: 0.060, y_min_m: 0.0, y_max_m: 0.050, "
          "z_min_m: -0.020, z_max_m: 0.0}\n")


def _job(tmp_path: Path, x0: float, x1: float) -> Path:
    """A rectangle cut 1 mm deep from X x0 to x1, Y 10 to 30 (spindle on)."""
    job = tmp_path / "job.nc"
    job.write_text(f"G21 G90\nS10000 M3\nG0 X{x0} Y10 Z5\nG1 Z-1 F300\nG1 X{x1}\nG1 Y30\n"
                   "G0 Z5\nM2\n")
    return job


def test_fit_says_where_the_program_and_the_stock_went_when_the_cuts_miss_it(
        tmp_path: Path) -> None:
    """Program X-40..-10 Y10..30 (Z-1..5): --fit centres it in the 110 mm travel, offset
    X 55 - (-25) = 80, Y 55 - 20 = 35, Z -55 - 2 = -57; the stock X0..60 Y0..50 Z-20..0
    (work) goes with it to machine X80..140 Y35..85 Z-77..-57; no cut lies over it (0 %)."""
    machine = tmp_path / "m.yaml"
    machine.write_text(_STOCK)
    placed = place(_job(tmp_path, -40, -10), Machine.from_yaml(machine), fit=True)
    assert placed.offset_mm == pytest.approx((80.0, 35.0, -57.0))
    note = placed.stock_note
    assert note is not None
    assert "cuts at X-40..-10 Y10..30 mm in work coordinates (machine X40..70 Y45..65)" in note
    assert ("the stock stays where the machine file puts it in work coordinates, at "
            "X0..60 Y0..50 Z-20..0 mm (machine X80..140 Y35..85 Z-77..-57") in note
    assert "0 % of the cuts' XY box lies over the stock" in note
    assert "add --stock-from-program" in note


@pytest.mark.parametrize(("x0", "x1", "share"), [
    (-30, 10, 25),     # X: 10 of 40 mm over the stock (0..60), Y 10..30 all of it: 25 %
    (-20, 20, None),   # 20 of 40 mm: half, not "mostly missing"
    (10, 50, None),    # all of it
])
def test_the_note_comes_only_when_most_of_the_cuts_miss(
        tmp_path: Path, x0: float, x1: float, share: int | None) -> None:
    machine = tmp_path / "m.yaml"
    machine.write_text(_STOCK)
    note = place(_job(tmp_path, x0, x1), Machine.from_yaml(machine), fit=True).stock_note
    if share is None:
        assert note is None
    else:
        assert note is not None and f"{share} % of the cuts' XY box" in note


def test_the_note_is_on_the_cli_and_not_with_a_stock_from_the_program(tmp_path: Path) -> None:
    machine = tmp_path / "m.yaml"
    machine.write_text(_STOCK)
    job = _job(tmp_path, -40, -10)
    r = _cli("simulate", str(job), "-m", str(machine), "--fit")
    assert r.returncode == 0, r.stderr
    assert "warning: --fit placed the program's cuts at X-40..-10 Y10..30" in r.stderr
    sized = _cli("simulate", str(job), "-m", str(machine), "--fit", "--stock-from-program")
    assert sized.returncode == 0, sized.stderr
    assert "--fit placed" not in sized.stderr + sized.stdout
    # the stock stays where the machine file puts it (work coordinates): --fit moves only G54
    plain = Machine.from_yaml(machine)
    assert place(job, plain, fit=True).machine.section("stock") == plain.section("stock")
