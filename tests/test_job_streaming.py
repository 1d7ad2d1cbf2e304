"""The job streamed in chunks (``run_job`` → ``MotionPlan.chunks`` → ``JobSimulator``)
gives exactly the results of the whole trajectory simulated in one call, whatever
the chunk size, and never materialises the whole trajectory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from minimill import _core, parse_gcode
from minimill.config import AXES, Machine
from minimill.job import (
    _placement_keys,
    _unbook_the_wait,
    cutting_config,
    recording_interval,
    run_job,
    settling,
    sampled_moves,
    spindle_rpm,
    spindle_rpm_range,
)
from minimill.planner import MotionPlan, plan_moves
from minimill.report import build_report

SAMPLES = sorted((Path(__file__).resolve().parents[1] / "gcode_samples").glob("*.nc"))


def _whole_job(path: Path, m: Machine) -> tuple[dict, dict]:
    """The job as one ``simulate_job`` call on the whole sampled trajectory."""
    from minimill.job import load_program

    program, lines = load_program(path, m)
    mp = plan_moves(program, m)
    tr = mp.trajectory()
    # The program, then its last setpoint held for servo.settle_timeout_s.
    hold = round(m.to_dict()["servo"]["settle_timeout_s"] * m.servo_rate_hz)

    def held(a: np.ndarray, zero: bool = False) -> np.ndarray:
        tail = np.repeat(a[-1:], hold, axis=0)
        return np.ascontiguousarray(np.concatenate([a, np.zeros_like(tail) if zero else tail]))

    raw = _core.simulate_job(
        [m.axis_dict(a) for a in AXES], m.servo_rate_hz, held(tr.position),
        held(tr.velocity, True), held(tr.acceleration, True), held(tr.line), tr.path,
        held(tr.path_index), recording_interval(m, len(tr.t) + hold), m.seed, None,
        cutting=cutting_config(m), spindle_rpm=held(spindle_rpm(program, tr)),
        rapid_segments=mp.rapid_segments)
    raw.update(settling(raw, m, mp.cycle_time_s))
    # Not physics: the per-line table's bookkeeping of the hold (run_job does the same).
    _unbook_the_wait(raw, int(tr.line[-1]), m.servo_rate_hz)
    report = build_report(raw, mp, program, m, lines)
    _placement_keys(report, program, m)  # where the job ran (G54, stock): not physics
    return report, raw["signals"]


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.stem)
def test_streamed_job_equals_the_one_call_job_whatever_the_chunks(path: Path) -> None:
    """Every sample with cutting (the default machine cuts): identical report and
    signals for the one-call job and 2 s chunks; on slot.nc also odd 0.0173 s
    chunks (87 ticks); on pocket.nc (46 s) chunks asked larger than the job (10⁴ s, fed
    in pieces of the sampler's limit, not refused)."""
    m = Machine.default()
    report, signals = _whole_job(path, m)
    assert report["cutting"] is not None
    chunks = {"slot.nc": (2.0, 0.0173), "pocket.nc": (2.0, 1e4)}.get(path.name, (2.0,))
    for chunk_s in chunks:
        res = run_job(path, m, chunk_s=chunk_s)
        assert res.report == report, chunk_s
        assert set(res.signals) == set(signals)
        for name, v in res.signals.items():
            np.testing.assert_array_equal(v, signals[name], err_msg=f"{name} at chunk_s={chunk_s}")


def test_run_job_streams_without_the_whole_trajectory(monkeypatch: pytest.MonkeyPatch) -> None:
    import minimill.job

    calls: list[tuple[int, int]] = []
    feed = minimill.job._feed_plan
    sample = MotionPlan.sample

    def no_whole(self: MotionPlan) -> None:
        raise AssertionError("run_job materialised the whole trajectory")

    def one_tick(self: MotionPlan, start: int = 0, stop: int | None = None):  # type: ignore[no-untyped-def]
        # The first setpoint and the last (the settling hold): single ticks only.
        assert stop is not None and stop - start == 1, (start, stop)
        return sample(self, start, stop)

    def spy(sim, sampler, start: int, stop: int, per_move):  # type: ignore[no-untyped-def]
        calls.append((start, stop))
        return feed(sim, sampler, start, stop, per_move)

    monkeypatch.setattr(MotionPlan, "trajectory", no_whole)
    monkeypatch.setattr(MotionPlan, "sample", one_tick)
    monkeypatch.setattr(minimill.job, "_feed_plan", spy)
    fractions: list[float] = []
    m = Machine.default()
    res = run_job(next(p for p in SAMPLES if p.name == "inch.nc"), m, progress=fractions.append,
                  chunk_s=0.25)
    size = round(0.25 * m.servo_rate_hz)
    assert len(calls) > 10 and all(b - a <= size for a, b in calls)
    assert [a for a, _ in calls] == list(range(0, res.plan.n_samples, size))
    # One progress call per sampled chunk, and one for the settling hold after it.
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and len(fractions) == len(calls) + 1
    assert res.report["planned_cycle_time_s"] == pytest.approx(res.plan.cycle_time_s, rel=1e-5)


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.stem)
def test_sampled_moves_are_those_of_the_sampled_trajectory(path: Path) -> None:
    m = Machine.default()
    prog = parse_gcode(path.read_text(), work_offset_mm=m.work_offset_mm,
                       initial_position_mm=m.home_mm)
    mp = plan_moves(prog, m)
    tr = mp.trajectory()
    np.testing.assert_array_equal(np.unique(sampled_moves(mp)), np.unique(tr.move_index))
    rpm = np.abs(spindle_rpm(prog, tr))
    rng = spindle_rpm_range(prog, mp)
    turning = rpm[rpm != 0]
    assert rng == ((turning.min(), turning.max()) if len(turning) else None)


def test_a_move_shorter_than_a_tick_adds_no_speed() -> None:
    """A 10 nm move at S24000 lasts 1 µs, between two servo ticks (the first move
    ends 0.65 tick after one), so no sample carries its speed: the range is the
    sampled one (it sizes the cutting sub-steps)."""
    text = "G21 G90 G94\nS10000 M3\nG1 X10.0013 F600\nS24000\nG1 X10.00131\nS12000\nG1 X20\nM5\nM30\n"
    m = Machine.default()
    prog = parse_gcode(text, work_offset_mm=m.work_offset_mm, initial_position_mm=m.home_mm)
    mp = plan_moves(prog, m)
    tr = mp.trajectory()
    assert 24000 in [abs(mv.spindle_rpm) for mv in prog.moves]
    np.testing.assert_array_equal(np.unique(sampled_moves(mp)), np.unique(tr.move_index))
    assert 1 not in tr.move_index
    assert spindle_rpm_range(prog, mp) == (10000.0, 12000.0)


def _simulator(m: Machine, mp: MotionPlan, prog, **kw):  # type: ignore[no-untyped-def]
    x0 = tuple(mp.sample(0, 1).position[0])
    return _core.JobSimulator([m.axis_dict(a) for a in AXES], m.servo_rate_hz, mp.path,
                              mp.n_samples, 5, 0, x0, **kw)


def _feed(sim, part, rpm=None):  # type: ignore[no-untyped-def]
    return sim.feed(part.position, part.velocity, part.acceleration, part.line,
                    part.path_index, spindle_rpm=rpm)


def test_job_simulator_contract() -> None:
    m = Machine.default()
    prog = parse_gcode("G21 G90\nS10000 M3\nG1 X5 F600\nG1 Y3\nM30\n",
                       work_offset_mm=m.work_offset_mm, initial_position_mm=m.home_mm)
    mp = plan_moves(prog, m)
    n = mp.n_samples
    sim = _simulator(m, mp, prog)
    assert (sim.ticks_total, sim.ticks_done, sim.finished) == (n, 0, False)
    whole = mp.sample()
    # A chunk past the job's end is refused whole: nothing runs.
    longer = mp.sample()
    longer.position = np.vstack([whole.position, whole.position[-1:]])
    for name in ("velocity", "acceleration"):
        setattr(longer, name, np.vstack([getattr(whole, name), getattr(whole, name)[-1:]]))
    longer.line = np.append(whole.line, whole.line[-1]).astype(np.int32)
    longer.path_index = np.append(whole.path_index, whole.path_index[-1]).astype(np.int32)
    with pytest.raises(ValueError, match=f"passes the end of the job \\({n} samples, 0 done\\)"):
        _feed(sim, longer)
    assert sim.ticks_done == 0
    assert _feed(sim, mp.sample(0, 100)) == 100
    assert _feed(sim, mp.sample(100, n)) == n - 100
    assert sim.finished and _feed(sim, mp.sample(n, n)) == 0
    raw = sim.result()
    ref = _core.simulate_job([m.axis_dict(a) for a in AXES], m.servo_rate_hz, whole.position,
                             whole.velocity, whole.acceleration, whole.line, whole.path,
                             whole.path_index, 5, 0)
    assert raw.keys() == ref.keys() and raw["signals"].keys() == ref["signals"].keys()
    assert raw["axes"] == ref["axes"] and raw["ticks"] == n
    with pytest.raises(RuntimeError, match="already taken"):
        sim.result()


def test_job_simulator_cutting_speeds_are_checked() -> None:
    m = Machine.default()
    prog = parse_gcode("G21 G90\nS10000 M3\nG1 X5 F600\nS12000\nG1 Y3\nM30\n",
                       work_offset_mm=m.work_offset_mm, initial_position_mm=m.home_mm)
    mp = plan_moves(prog, m)
    whole = mp.sample()
    rpm = spindle_rpm(prog, whole)
    cut = cutting_config(m)
    with pytest.raises(ValueError, match="spindle_rpm_range: must satisfy 0 < min <= max"):
        _simulator(m, mp, prog, cutting=cut, spindle_rpm_range=(12000.0, 10000.0))
    sim = _simulator(m, mp, prog, cutting=cut, spindle_rpm_range=(10000.0, 11000.0))
    with pytest.raises(ValueError, match="spindle_rpm: required when cutting is enabled"):
        _feed(sim, whole)
    first = int(np.argmax(rpm == 12000.0))
    with pytest.raises(ValueError, match=f"spindle_rpm: sample {first} = 12000 is outside"):
        _feed(sim, whole, rpm)
    assert sim.ticks_done == 0
    sim = _simulator(m, mp, prog, cutting=cut, spindle_rpm_range=spindle_rpm_range(prog, mp))
    assert _feed(sim, whole, rpm) == len(rpm)
    assert sim.result()["cutting"] is not None
