"""The CAM-line fast path and the move table do exactly what the general path does.

`Interpreter(fast_path=False)` reads every line with the general block reader;
the default reads plain CAM lines (``[N] [G0-G3] [X Y Z I J K R F] [comment]``)
without building blocks and stores moves in a `MoveTable`. Both must give the
same moves, messages and errors (line, column, message) on the conformance
corpus, on the benchmark's CAM program and on generated CAM-like programs; the
table must materialise the same `Move` objects the interpreter used to build;
the planner must plan a table-backed program exactly as its `Move` list.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from minimill import GCodeError, parse_gcode
from minimill.gcode.interpreter import Interpreter
from minimill.gcode.motion import MotionEmitter
from minimill.gcode.moves import TableProgram, make_move
from minimill.gcode.radius_comp import CutterComp
from minimill.planner import PlanError, PlannerLimits, plan_moves
from minimill.program import Move, Program

_HERE = Path(__file__).parent
_ORACLE_PATH = _HERE / "gcode_cases" / "oracle.py"
_spec = importlib.util.spec_from_file_location("gcode_oracle_fast", _ORACLE_PATH)
assert _spec is not None and _spec.loader is not None
oracle = importlib.util.module_from_spec(_spec)
sys.modules["gcode_oracle_fast"] = oracle
_spec.loader.exec_module(oracle)
PROGRAMS = oracle.all_programs()

_BENCH = _HERE.parent / "benchmarks" / "bench_gcode_plan.py"
_bspec = importlib.util.spec_from_file_location("bench_gcode_plan_fast", _BENCH)
assert _bspec is not None and _bspec.loader is not None
bench = importlib.util.module_from_spec(_bspec)
sys.modules["bench_gcode_plan_fast"] = bench
_bspec.loader.exec_module(bench)


def _run(text: str, fast: bool, **options: object) -> tuple[str, object]:
    """("ok", (moves, messages)) or ("error", (line, col, message))."""
    try:
        program = Interpreter(text, fast_path=fast, **options).run()  # type: ignore[arg-type]
    except GCodeError as error:
        return "error", (error.line, error.col, error.message)
    return "ok", (program.moves, program.messages)


def _same(text: str, **options: object) -> tuple[str, object]:
    fast = _run(text, True, **options)
    slow = _run(text, False, **options)
    assert fast == slow
    return fast


@pytest.mark.parametrize("program", PROGRAMS, ids=[p.parent.name + "/" + p.name for p in PROGRAMS])
def test_fast_path_matches_general_path_on_corpus(program: Path) -> None:
    _same(
        program.read_text(),
        work_offset_mm=oracle.work_offset_mm(program),
        tool_table=oracle.tool_table_mm(), subroutine_path=[oracle.SUBS],
    )


def _numbered(text: str) -> str:
    return "\n".join(f"N{10 * i} {line}" if line[:1] in "GMF" else line
                     for i, line in enumerate(text.splitlines()))


@pytest.mark.parametrize("style", ["plain", "numbered", "lower"])
def test_fast_path_matches_general_path_on_benchmark_program(style: str) -> None:
    machine = bench.Machine.default()
    text = bench._text(bench._ops(3000))
    text = {"plain": text, "numbered": _numbered(text), "lower": text.lower()}[style]
    kind, (moves, _) = _same(  # type: ignore[misc]
        text, work_offset_mm=machine.work_offset_mm, initial_position_mm=machine.home_mm
    )
    assert kind == "ok" and len(moves) == 3000
    assert {m.kind for m in moves} == {"rapid", "feed", "arc_cw", "arc_ccw"}


# --------------------------------------------------------------- generated programs
_SETUP = st.sampled_from(
    [
        "G20", "G21", "G90", "G91", "G17", "G18", "G19", "G61", "G64", "G64 P0.05",
        "G93", "G94", "M3 S1000", "M4 S500", "M5", "M8", "M9", "G92 X1 Y2", "G92.1",
        "G55", "G54", "G80", "F0", "F300", "G4 P0.1", "#1=2.5", "G1 X#1", "G1 F[100*2] X1",
        "G81 X5 Y5 Z-1 R1 F100", "(MSG, hello)", "G43 H1", "G49", "/G1 X3",
    ]
)
_NUM = st.one_of(
    st.integers(-60, 60).map(str),
    st.floats(-60, 60, allow_nan=False).map(lambda v: f"{v:.4f}"),
    st.sampled_from([".5", "-.25", "+3", "7.", "0", "-0", "1 .5", "2 0"]),
)
_COMMENT = st.sampled_from(["", " (cut)", " ;end", " (msg,hi)", " ( DEBUG, #1 )", "(a)(b)", " ; (x"])


def _word(draw: st.DrawFn, letter: str, value: str) -> str:
    if draw(st.booleans()):
        letter = letter.lower()
    return letter + draw(st.sampled_from(["", " ", "\t"])) + value + " "


@st.composite
def _cam_line(draw: st.DrawFn) -> str:
    parts = []
    if draw(st.booleans()):
        parts.append(draw(st.sampled_from(["N10 ", "n5", "N0001 ", "N1.5 "])))
    shape = draw(st.sampled_from(["line"] * 6 + ["arc_r", "arc_r", "circle", "any"]))
    if shape == "line":
        parts.append(draw(st.sampled_from(["", "", "G0 ", "G1 ", "G01 ", "g1", "G00", "G1.0 "])))
        letters = draw(st.lists(st.sampled_from("XYZF"), unique=True, max_size=4))
    elif shape == "arc_r":
        parts.append(draw(st.sampled_from(["", "G2 ", "G3 ", "G02", "g3 "])))
        letters = ["X", "Y", "R"] + draw(st.lists(st.sampled_from("ZF"), unique=True))
    elif shape == "circle":
        parts.append(draw(st.sampled_from(["G2 ", "G3 ", "G03 "])))
        letters = draw(st.sampled_from([["I"], ["J"], ["I", "J"], ["I", "K"], ["J", "K"]]))
        letters += draw(st.lists(st.sampled_from("ZF"), unique=True))
    else:
        parts.append(draw(st.sampled_from(["", "G0 ", "G1 ", "G2 ", "G3 ", "G4 ", "G80 "])))
        letters = draw(st.lists(st.sampled_from("XYZIJKRFP"), unique=True, max_size=5))
    if draw(st.integers(0, 9)) > 0:  # mostly in the fast path's order
        letters.sort(key="XYZIJKRFP".index)
    else:
        letters = draw(st.permutations(letters))
    for letter in letters:
        if letter == "R":
            value = draw(st.sampled_from(["100", "-100", "150.5", "1", "0"]))
        else:
            value = draw(_NUM)
        if letter == "F":
            value = value.lstrip("-+") or "0"
        parts.append(_word(draw, letter, value))
    line = "".join(parts)
    return draw(st.sampled_from(["", "  ", "\t"])) + line.rstrip() + draw(_COMMENT)


_LINES = st.lists(st.one_of(_cam_line(), _cam_line(), _SETUP), min_size=1, max_size=20)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lines=_LINES, feed=st.sampled_from(["F500", "", "G91 F200"]))
def test_fast_path_matches_general_path_on_generated_programs(lines: list[str], feed: str) -> None:
    _same("\n".join(["G21 G90 G17", feed, "G0 X30 Y30 Z30", *lines, "M2"]) + "\n",
          tool_table={1: 5.0})


# -------------------------------------------------------------------- the table
class _ObjectEmitter(MotionEmitter):
    """The emitter as it was: one `Move` object per emitted move, besides the table."""

    __slots__ = ("objects",)

    def emit(self, kind, end, line, feed, center=None, turns=1, dwell=0.0, exact_stop=None):  # type: ignore[no-untyped-def]
        s = self.state
        if self.comp is not None:  # cutter compensation writes the moves: _ObjectComp
            super().emit(kind, end, line, feed, center, turns, dwell, exact_stop)
            return
        start = self.tool_position()  # the programmed point but after G40
        self.objects.append(
            make_move(
                kind, (start[0], start[1], start[2]), (end[0], end[1], end[2]),
                line, feed, center, {170: "XY", 180: "XZ", 190: "YZ"}[s.plane],
                turns, dwell, s.speed * s.spindle_dir, s.tool, s.coolant_state,
                s.exact_stop if exact_stop is None else exact_stop, s.blend_mm,
            )
        )
        super().emit(kind, end, line, feed, center, turns, dwell, exact_stop)


class _ObjectComp(CutterComp):
    """Cutter compensation writing one `Move` object per move too (G41/G42 programs)."""

    __slots__ = ("objects",)

    def _write(self, kind, end, line, feed, center, turns, dwell, state):  # type: ignore[no-untyped-def]
        self.objects.append(
            make_move(
                kind, (self.tool_pos[0], self.tool_pos[1], self.tool_pos[2]),
                (end[0], end[1], end[2]), line, feed, center, state.plane, turns, dwell,
                state.spindle_rpm, state.tool, state.coolant, state.exact_stop,
                state.blend_tolerance_mm,
            )
        )
        super()._write(kind, end, line, feed, center, turns, dwell, state)


class _ObjectInterpreter(Interpreter):
    """The interpreter with `_ObjectEmitter` (general path only)."""

    def __init__(self, text: str, **options: object) -> None:
        super().__init__(text, fast_path=False, **options)  # type: ignore[arg-type]
        self.objects: list[Move] = []
        self.emitter = _ObjectEmitter(self.state, self.table)
        self.emitter.objects = self.objects
        self.comp = _ObjectComp(self.table)
        self.comp.objects = self.objects


@pytest.mark.parametrize("program", PROGRAMS, ids=[p.parent.name + "/" + p.name for p in PROGRAMS])
def test_table_materialises_the_moves_the_interpreter_emitted(program: Path) -> None:
    interpreter = _ObjectInterpreter(
        program.read_text(), work_offset_mm=oracle.work_offset_mm(program),
        tool_table=oracle.tool_table_mm(), subroutine_path=[oracle.SUBS],
    )
    try:
        result = interpreter.run()
    except GCodeError:
        return
    assert result.moves == interpreter.objects
    for ours, theirs in zip(result.moves, interpreter.objects, strict=True):
        assert dataclasses.astuple(ours) == dataclasses.astuple(theirs)


def test_table_program_behaves_as_a_program() -> None:
    text = "G21 G90 F100\nG1 X1 Y2\nG2 X3 Y2 I1 J0\nM3 S200 M8\nG4 P0.5\nG0 Z5 (MSG, done)\n"
    program = parse_gcode(text)
    assert isinstance(program, Program) and isinstance(program, TableProgram)
    assert program.move_table is not None and len(program.move_table) == 4
    table = program.move_table
    assert table.state_column("spindle_rpm").tolist() == [0.0, 0.0, 200.0, 200.0]
    assert table.state_column("coolant").tolist() == ["off", "off", "flood", "flood"]
    plain = Program(list(program.moves), list(program.messages), program.source,
                    list(program.warnings), list(program.events), dict(program.tools))
    assert program.events and program.move_table is None  # materialised once, then the list is the program
    assert program == plain and plain == program
    assert pickle.loads(pickle.dumps(parse_gcode(text))) == plain
    assert dataclasses.replace(parse_gcode(text), source="x").moves == plain.moves
    assert dataclasses.asdict(parse_gcode(text))["moves"][1]["center"] == (2.0, 2.0, 0.0)
    again = parse_gcode(text)
    again.moves = plain.moves[:2]
    assert again.move_table is None and len(again.moves) == 2


# ------------------------------------------------------------------ the planner
def _arrays(obj: object) -> dict[str, np.ndarray]:
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)  # type: ignore[arg-type]
            if isinstance(getattr(obj, f.name), np.ndarray)}


def _assert_same_plan(text: str, limits: PlannerLimits, **options: object) -> None:
    table_program = parse_gcode(text, **options)  # type: ignore[arg-type]
    assert table_program.move_table is not None
    objects = Program(list(parse_gcode(text, **options).moves))  # type: ignore[arg-type]
    try:
        a = plan_moves(table_program, limits)
    except PlanError as error:
        with pytest.raises(PlanError) as caught:
            plan_moves(objects, limits)
        assert (caught.value.line, caught.value.message) == (error.line, error.message)
        return
    b = plan_moves(objects, limits)
    assert table_program.move_table is not None  # planning did not build the moves
    assert a.n_moves == b.n_moves
    for part_a, part_b in ((a.geometry, b.geometry), (a.geometry.arcs, b.geometry.arcs),
                           (a.profiles, b.profiles)):
        for name, value in _arrays(part_a).items():
            np.testing.assert_array_equal(value, getattr(part_b, name), err_msg=name)
    np.testing.assert_array_equal(a.path, b.path)


_PLAN_PROGRAMS = [p for p in PROGRAMS if not p.stem.startswith("err_")]


@pytest.mark.parametrize("program", _PLAN_PROGRAMS,
                         ids=[p.parent.name + "/" + p.name for p in _PLAN_PROGRAMS])
def test_planner_reads_the_table_as_it_reads_the_moves(program: Path) -> None:
    limits = PlannerLimits.coerce(None)
    big = dataclasses.replace(limits, min_position=np.full(3, -1e4),
                              max_position=np.full(3, 1e4))  # the corpus ignores the travel
    options = {"work_offset_mm": oracle.work_offset_mm(program),
               "tool_table": oracle.tool_table_mm(), "subroutine_path": [oracle.SUBS], "initial_position_mm": (5000.0,) * 3}
    _assert_same_plan(program.read_text(), big, **options)
    _assert_same_plan(program.read_text(), limits, **options)  # soft-limit errors alike


def test_planner_reads_the_table_of_the_benchmark_program() -> None:
    machine = bench.Machine.default()
    _assert_same_plan(bench._text(bench._ops(5000)), PlannerLimits.coerce(machine),
                      work_offset_mm=machine.work_offset_mm,
                      initial_position_mm=machine.home_mm)


@pytest.mark.parametrize("text", [
    "G21 G90\nG1 X10 F0\n",  # the interpreter refuses; no plan
    "G21 G90 F100\nG1 X200\n",  # soft limit
    "G21 G90 F100\nG0 X10 Y10\nG2 X20 Y10 R5\nG4 P0\nG4 P1\nG1 X10\n",
])
def test_planner_errors_and_dwells_from_the_table(text: str) -> None:
    try:
        parse_gcode(text)
    except GCodeError:
        return
    _assert_same_plan(text, PlannerLimits.coerce(None))
