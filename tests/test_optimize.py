"""`minimill.optimize`: feeds from the cutting physics, the program rewritten.

Checks against independent facts: the scaling laws of eq. (12)–(13) (force and
chip ∝ feed per tooth, so a looser limit can only allow a faster feed), the
machine's velocity limit for a line that does not cut, the smaller chip/force of
partial radial engagement than full-width slotting, and LinuxCNC's rs274 for
the rewritten program's path.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest
from minimill.config import Machine
from minimill.job import run_job
from minimill.optimize import machine_max_feed, measure, optimize

_ORACLE_PATH = Path(__file__).parent / "gcode_cases" / "oracle.py"
_spec = importlib.util.spec_from_file_location("gcode_oracle_opt", _ORACLE_PATH)
assert _spec is not None and _spec.loader is not None
oracle = importlib.util.module_from_spec(_spec)
sys.modules["gcode_oracle_opt"] = oracle
_spec.loader.exec_module(oracle)

# Stock is program X0..60, Y0..50, Z-20..0. Tool Ø6 mm, 2 teeth.
#: A short pocket: the first pass is a full-width slot (line 6), the second pass
#: is offset 1.5 mm in Y (25 % radial engagement, line 8); an air feed move on line 10.
POCKET = """(pocket: slot entry then a partial-engagement pass)
G21 G90 G17 G94 G54
S10000 M3
G0 X-5 Y20 Z5
G0 Z-1
G1 X8 F600
G0 Y21.5
G1 X-5 F600 (climb back at 25 % engagement)
G0 Z5
G1 X-5 Y10 F300 (air move)
M5
M2
"""

#: One cutting line only (entered from outside the stock with G0).
SINGLE = """G21 G90 G17 G94 G54
S10000 M3
G0 X-5 Y20 Z5
G0 Z-1
G1 X6 F500
G0 Z5
M2
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def pocket(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    p = _write(tmp_path_factory.mktemp("opt"), "pocket.nc", POCKET)
    return p, optimize(p, Machine.default(), limits={"force_n": 150.0, "chip_load_mm": 0.05,
                                                       "contour_error_um": 1e3})


def test_air_move_gets_machine_max_feed(pocket):
    _, res = pocket
    cap = machine_max_feed(Machine.default())
    assert cap == pytest.approx(0.25 * 60e3)  # limits.max_velocity_m_per_s, 15 m/min
    new = {c["line"]: c["new_mm_min"] for c in res.changes}
    assert new[10] == pytest.approx(cap)
    assert res.program_text.splitlines()[2 + 9].startswith("G1 X-5 Y10 F15000")


def test_slot_entry_slower_than_partial_pass(pocket):
    _, res = pocket
    new = {c["line"]: c["new_mm_min"] for c in res.changes}
    feed = {ln: new.get(ln, 600.0) for ln in (6, 8)}
    assert feed[6] < feed[8]
    assert res.limits_held, res.after


def test_raising_a_limit_never_lengthens_the_cycle(tmp_path):
    p = _write(tmp_path, "pocket.nc", POCKET)
    m = Machine.default()
    times = [optimize(p, m, limits={"force_n": f, "chip_load_mm": 1.0,
                                    "contour_error_um": 1e3}).after["cycle_time_s"]
             for f in (60.0, 120.0)]
    assert times[1] <= times[0] + 1e-3


def test_program_at_its_limits_comes_back_unchanged(tmp_path):
    p = _write(tmp_path, "single.nc", SINGLE)
    m = Machine.default()
    meas = measure(run_job(p, m))
    cut = [x for x in meas.values() if x.cutting]
    assert len(cut) == 1
    v = cut[0].values
    res = optimize(p, m, limits={"chip_load_mm": v["chip_load_mm"], "force_n": 1e4,
                                 "contour_error_um": 1e4})
    assert res.program_text == SINGLE
    assert res.simulations == 1


@pytest.mark.skipif(shutil.which("rs274") is None,
                    reason="LinuxCNC rs274 not installed (CI installs linuxcnc-uspace)")
def test_rs274_reads_the_same_path(pocket, tmp_path):
    src, res = pocket
    opt = _write(tmp_path, "pocket.opt.nc", res.program_text)
    a = oracle.canon_moves(oracle.run_rs274(src))
    b = oracle.canon_moves(oracle.run_rs274(opt))
    assert a.error is None and b.error is None, (a.error, b.error)
    assert len(a.moves) == len(b.moves)
    for x, y in zip(a.moves, b.moves, strict=True):
        assert x.kind == y.kind
        assert x.end == pytest.approx(y.end, abs=1e-9)
    # every non-feed line and comment kept: the input's lines follow the header
    body = res.program_text.splitlines()[2:]
    assert len(body) == len(POCKET.splitlines())
    assert "(climb back at 25 % engagement)" in body[7]


def test_curvature_baseline_runs(tmp_path):
    p = _write(tmp_path, "single.nc", SINGLE)
    res = optimize(p, Machine.default(), method="curvature")
    assert res.changes and res.changes[0]["ratio"] == pytest.approx(1.5)
    assert res.simulations == 2
