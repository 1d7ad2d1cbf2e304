"""The corpus of CAM programs (tests/corpus/, provenance in SOURCES.md) against
LinuxCNC's rs274.

Each program either gives rs274's moves (kinds, end points, arc centres, turns,
feeds: the comparison of ``test_gcode_conformance``), or is refused at the block
rs274 refuses. The committed ``.canon`` fixtures always run; with rs274 installed
the same comparison runs against a live rs274 too. Regenerate the fixtures with
``python tests/gcode_cases/oracle.py tests/corpus/NAME.ext`` for each program.

A program whose expectation we do not meet yet is marked ``xfail(strict=True)``
with the feature and the engineer that owns it: it turns into a failure the day
it passes, so the mark has to go then.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from test_gcode_conformance import _compare, oracle

CORPUS = Path(__file__).resolve().parent / "corpus"
SUFFIXES = {".ngc", ".nc", ".tap", ".gcode"}
PROGRAMS = sorted(p for p in CORPUS.iterdir() if p.suffix in SUFFIXES)

#: Programs whose rs274 expectation we miss today: file -> what is missing, whose.
NOT_YET: dict[str, str] = {}


def _cases(programs: list[Path] = PROGRAMS,
           not_yet: dict[str, str] = NOT_YET) -> list[pytest.param]:  # type: ignore[valid-type]
    """``programs`` as test cases, those in ``not_yet`` marked strict xfail with the reason."""
    return [
        pytest.param(p, id=p.name, marks=[pytest.mark.xfail(strict=True, reason=not_yet[p.name])]
                     if p.name in not_yet else [])
        for p in programs
    ]


def _text(name: str) -> str:
    return (CORPUS / name).read_text()


def test_the_corpus_covers_what_cam_writes() -> None:
    """At least ten programs, each with its provenance, covering the constructs
    CAM output is made of (issue 11's list)."""
    assert len(PROGRAMS) >= 10
    assert len({p.stem for p in PROGRAMS}) == len(PROGRAMS), "one .canon per stem"
    sources = (CORPUS / "SOURCES.md").read_text()
    for program in PROGRAMS:
        section = sources.split(f"### {program.name}\n", 1)
        assert len(section) == 2, f"{program.name} is not described in SOURCES.md"
        entry = section[1].split("\n### ", 1)[0]
        for field in ("Generator:", "Origin:", "Licence:"):
            assert field in entry, f"{program.name}: SOURCES.md gives no {field}"
    texts = {p.name: p.read_text() for p in PROGRAMS}

    def having(pattern: str) -> list[str]:
        return [name for name, text in texts.items() if re.search(pattern, text, re.M)]

    assert having(r"^G20|G20G"), "an inch program"
    assert having(r"^G53 G0 Z0"), "Fusion's LinuxCNC retract G53 G0 Z0"
    assert having(r"M6 T\d|T\d+ ?M0?6"), "a tool change"
    assert having(r"G43 ?(Z\S+ )?H\d"), "G43 tool length"
    assert having(r"^G[23].*R-?\d"), "R-format arcs"
    assert having(r"^G0?[23] .*Z-?\d.* [IJ]-?\d"), "a helical entry"
    assert having(r"\(Post Processor: PathScripts\.post\.grbl_post\)"), "FreeCAD's grbl post"
    assert having(r"Estlcam"), "Estlcam"
    assert having(r"^O\d+ \("), "a Fanuc-style program number line"
    assert [n for n in texts if not re.search(r"G2[01]", texts[n])], "a program without G20/G21"


@pytest.mark.parametrize("program", _cases())
def test_against_committed_rs274_output(program: Path) -> None:
    fixture = program.with_suffix(".canon")
    assert fixture.exists(), f"no fixture {fixture}: run python tests/gcode_cases/oracle.py {program}"
    _compare(program, oracle.canon_moves(fixture.read_text()))


@pytest.mark.skipif(shutil.which("rs274") is None, reason="rs274 (linuxcnc-uspace) not installed")
@pytest.mark.parametrize("program", _cases())
def test_against_live_rs274(program: Path) -> None:
    _compare(program, oracle.canon_moves(oracle.run_rs274(program)))


# --- --fit: every program rs274 accepts runs, placed in the travel -----------------------------


#: Accepted programs that do not run with --fit today: file -> what is missing, whose.
NOT_YET_FIT: dict[str, str] = {}
#: Accepted programs that no work offset can place, and must say so: file -> the reason.
UNPLACEABLE = {"camotics_g10l2_g55.nc": "sets its own work offsets",
               "dxf2gcode_plasma_g92.ngc": "sets its own zero with G92"}


def _accepted() -> list[pytest.param]:  # type: ignore[valid-type]
    """The programs rs274 accepts (its committed output has no ERROR line) that --fit places."""
    accepted = [p for p in PROGRAMS if p.name not in UNPLACEABLE
                and oracle.canon_moves(p.with_suffix(".canon").read_text()).error is None]
    return _cases(accepted, NOT_YET_FIT)


def test_a_program_that_sets_its_own_work_offsets_is_refused_by_fit_naming_them() -> None:
    """camotics_g10l2_g55.nc zeroes G54 and G55 itself (G10 L2 P1/P2 X0 Y0 Z0, as
    CAMotics' own CAM output does) and cuts about its origin: rs274's moves reach machine
    X -23.6 mm whatever the offset it started with, below the travel's 0. --fit cannot place
    that; session 9's message called those moves "machine-coordinate moves (G53, G28/G30)",
    which the program has none of. It names the G10 lines now."""
    from minimill import Machine
    from minimill.placement import PlacementError, place

    program = CORPUS / "camotics_g10l2_g55.nc"
    theirs = oracle.canon_moves(program.with_suffix(".canon").read_text())
    assert theirs.error is None
    assert min(m.end[0] for m in theirs.moves) == pytest.approx(-23.6, abs=1e-4)
    lines = program.read_text().splitlines()
    g10 = [n for n, text in enumerate(lines, 1) if text.startswith("G10 L2")]
    assert g10 == [6, 7, 10]
    for how in ({"fit": True}, {"work_offset_mm": (55.0, 55.0, -50.0)}):
        with pytest.raises(PlacementError) as caught:
            place(program, Machine.default(), **how)  # type: ignore[arg-type]
        message = str(caught.value)
        assert UNPLACEABLE[program.name] in message and "lines 6, 7, 10" in message
        assert "G53" not in message and "-23.6..23.6" in message
        assert lines[caught.value.line - 1].startswith(("X-23.6", "G01 X-23.6", "G03X-23.6"))


@pytest.mark.parametrize("program", _accepted())
def test_runs_with_fit(program: Path) -> None:
    """Placed with --fit (the program's box centred in the travel), the job passes
    the planner's soft limits and runs to a verdict without a hard stop: the
    machine frame puts G53 G0 Z0 and G28 at the top of Z, not into the table."""
    from minimill import Machine, run_job
    from minimill.placement import Frame, place

    machine = Machine.default()
    placed = place(program, machine, fit=True)
    assert placed.extents is not None
    frame = Frame.from_machine(machine)
    centre = 0.5 * (np.array(frame.min_mm) + np.array(frame.max_mm))
    work = ~np.isnan(placed.extents.work_min)
    mid = 0.5 * (placed.extents.work_min + placed.extents.work_max) + np.array(placed.offset_mm)
    assert mid[work] == pytest.approx(centre[work], abs=1e-9)
    report = run_job(program, placed.machine).report
    assert list(report["work_offset_mm"].values()) == pytest.approx(list(placed.offset_mm), abs=1e-6)
    assert "hard_stop" not in {f["kind"] for f in report["faults"]}, report["faults"]
    assert isinstance(report["stable"], bool)


def test_an_inch_arc_rs274_accepts_is_planned_as_its_spiral() -> None:
    """freecad_linuxcnc_modal.ngc line 652: an arc at 3 inch decimals whose end lies
    0.0106 mm off its start radius. rs274 accepts it (its committed output: the arc
    with this centre and end; LinuxCNC's rule refuses only past 2·0.001·√2 in AND
    0.1 %), so the planner must too: the radius runs from the start's to the end's
    and the path ends on rs274's end point."""
    from minimill import Machine
    from minimill.gcode import parse_gcode
    from minimill.planner import plan

    lines = _text("freecad_linuxcnc_modal.ngc").splitlines()
    assert lines[651].split() == ["N6610", "G2", "X2.038", "Y1.644", "I-0.000", "J-0.098"]
    program = parse_gcode("G20 G90 G17 G94\nG0 X1.969 Y1.673 Z0\nG2 X2.038 Y1.644 I-0.000 "
                          "J-0.098 F23.622\n", work_offset_mm=(50.0, 50.0, -50.0),
                          initial_position_mm=(50.0, 50.0, -50.0))
    theirs = oracle.canon_moves(
        (CORPUS / "freecad_linuxcnc_modal.canon").read_text()).moves
    arc = program.moves[-1]
    inch = 25.4
    # rs274 made the same arc: same centre and end (program coordinates, inches)
    same = [m for m in theirs if m.kind == "arc_cw"
            and m.end[0] == pytest.approx(2.038 * inch, abs=1e-3)
            and m.end[1] == pytest.approx(1.644 * inch, abs=1e-3)]
    assert same and same[0].center[:2] == pytest.approx((1.969 * inch, 1.575 * inch), abs=1e-3)
    trajectory = plan(program, Machine.default())
    centre = np.array(arc.center[:2])
    r = np.hypot(*(trajectory.position[:, :2] * 1e3 - centre).T)
    on_arc = trajectory.line == 3
    assert r[on_arc][0] == pytest.approx(0.098 * inch, abs=1e-3)
    assert r[on_arc][-1] == pytest.approx(np.hypot(0.069, 0.069) * inch, abs=1e-3)
    assert trajectory.position[-1] * 1e3 == pytest.approx(arc.end, abs=1e-6)


@pytest.mark.parametrize("program", [p for p in PROGRAMS if p.name.startswith("freecad_")
                                     and oracle.canon_moves(p.with_suffix(".canon").read_text())
                                     .error is None], ids=lambda p: p.name)
def test_freecad_programs_name_their_tools_with_the_corpus_tool_table(program: Path) -> None:
    """With ``freecad_tools.yaml`` (the bits make_freecad.py gave FreeCAD) the T words
    are the table's: no warning about ignored T words, and the report's tools are
    FreeCAD's T1 (Ø5 mm end mill, every milling operation) and T2 (Ø3 mm drill, the
    peck drilling after the second M6)."""
    from minimill import Machine, cutters
    from minimill.job import load_program

    machine = Machine.from_yaml(CORPUS / "freecad_tools.yaml")
    parsed, lines = load_program(program, machine)
    assert not [w for w in parsed.warnings if "no tool table" in w]
    rows = cutters.report_rows(parsed, machine)
    assert [(r["number"], r["diameter_mm"]) for r in rows] == [(1, 5.0), (2, 3.0)]
    change = max(e.line for e in parsed.events if e.code in ("M6", "M06"))
    assert rows[0]["last_line"] < change < rows[1]["first_line"]
    assert "drill" in "\n".join(lines[change - 8:change]).lower()


def test_the_results_table_lists_every_program() -> None:
    """SOURCES.md's results table (tests/corpus/results.py) has a row for every program."""
    table = _text("SOURCES.md").split("## Results", 1)[1]
    for program in PROGRAMS:
        assert f"| {program.name} |" in table, f"{program.name} has no row in the results table"
