"""The interactive report (issue 15): report.html, `minimill report DIR`, `minimill compare`,
reading run folders as data, and the pages in a real browser.

References: the program itself (the slot is S10000, 1 mm deep, as wide as the Ø6 mm tool),
the core's full-rate metrics (max contour error and its line, removed volume) against what
the page and the saved height map show, and headless Chromium for "works in a browser".
"""

from __future__ import annotations

import json
import math
import os
import pickle
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import minimill
from minimill import Machine, report_html, run_folder
from minimill.cli import app

ROOT = Path(__file__).resolve().parent.parent
SLOT = ROOT / "gcode_samples" / "slot.nc"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
runner = CliRunner()


@pytest.fixture(scope="module")
def slot(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, Path]:
    out = tmp_path_factory.mktemp("runs") / "slot"
    # The seed's drive with its PID (the ``pid`` preset): its slowest transient is what the
    # 1 kHz recording is checked to catch within 1 % below; the commissioned cascade's
    # worst point on the slot lasts ~2 ms and the recording reads it 5 % low.
    r = minimill.run_job(SLOT, Machine.preset("pid"))
    r.save(out)
    return r, out


@pytest.fixture(scope="module")
def slot_paper(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "slot_paper"
    minimill.run_job(SLOT, Machine.preset("paper")).save(out)
    return out


# -- the page ------------------------------------------------------------------


def test_the_page_is_one_self_contained_file(slot: tuple[Any, Path]) -> None:
    _, out = slot
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.count("plotly.js v") >= 1 and len(page) < report_html.MAX_BYTES
    # nothing fetched: no external script, stylesheet, image or frame
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)=", page)
    for div in ("fig-path", "fig-machine", "fig-signals", "fig-lobes"):
        assert f'id="{div}"' in page or f"id='{div}'" in page, div
    assert "G1 X65 F2100" in page  # the worst line's source, in the table and the line map


def test_per_line_table_agrees_with_the_cores_full_rate_metrics(slot: tuple[Any, Path]) -> None:
    r, out = slot
    rows = report_html.per_line(run_folder.load(out))
    worst = rows[0]
    assert worst["line"] == r.report["worst_line"] == 10
    # recorded samples are a subset of the servo ticks: never above the full-rate maximum,
    # and the recording (1 kHz of a 5 kHz loop) catches it within 1 %
    assert worst["max_contour_error_um"] <= r.report["max_contour_error_um"] * (1 + 1e-6)
    assert worst["max_contour_error_um"] > 0.99 * r.report["max_contour_error_um"]
    assert [row["max_contour_error_um"] for row in rows] == sorted(
        (row["max_contour_error_um"] for row in rows), reverse=True)


def test_height_map_is_the_slot_the_program_cuts(slot: tuple[Any, Path]) -> None:
    r, _ = slot
    st = r.stock
    top = np.asarray(st["top_m"], dtype=np.float64)
    cx, cy = st["cell_m"]
    # the stock is given in work coordinates and moves with G54 (issue 11's frame)
    ox, oy, oz = (v * 1e-3 for v in r.machine.work_offset_mm)
    z_max = r.machine.to_dict()["stock"]["z_max_m"] + oz
    # the core accumulates the removed volume separately: the map must hold the same volume
    removed = float(((z_max - top) * cx * cy).sum()) * 1e9
    assert removed == pytest.approx(r.report["cutting"]["removed_volume_mm3"], rel=1e-4)
    # mid-slot, program X30 Y20 (plus G54 in machine coordinates), 0.3 mm deep, as wide as the Ø6 mm tool
    j = int((0.020 + oy - st["origin_m"][1]) / cy)
    i = int((0.030 + ox - st["origin_m"][0]) / cx)
    assert z_max - top[j, i] == pytest.approx(0.3e-3, abs=3e-5)
    across = top[:, i] < z_max - 0.15e-3
    assert across.sum() * cy == pytest.approx(6e-3, abs=3 * cy)


def test_the_cuts_sit_where_the_program_puts_them_on_the_lobes(slot: tuple[Any, Path]) -> None:
    _, out = slot
    run = run_folder.load(out)
    n = list(run.scene["line_number"]).index(10)
    assert run.scene["line_rpm"][n] == 23400.0
    assert run.scene["line_depth_m"][n] == pytest.approx(0.3e-3, abs=5e-5)
    fig = report_html.lobes_figure(run)
    assert fig is not None
    marks = fig["data"][1]
    assert 23400.0 in marks["x"]
    # The default tool's 11 kHz mode: lobes N·rpm²/(60 f_n) = 1665 rpm apart at 23 400 rpm,
    # 7 over 0.5x the job's speed to the spindle's 24 000 rpm (the figure zooms only past 30):
    # the whole range the spindle runs, and the title says where it stops.
    lobes = fig["data"][0]["x"]
    assert min(lobes) == pytest.approx(0.5 * 23400.0) and max(lobes) == pytest.approx(24000.0)
    assert "rpm apart" not in fig["layout"]["title"]["text"]
    assert "up to 24000 rpm, the spindle's rated speed" in fig["layout"]["title"]["text"]
    # The same cut at 10 000 rpm: 300 rpm apart, 100 speeds would alias them, so the figure
    # zooms to 0.8-1.2x the job's speed and says so in its title.
    import dataclasses

    slow = dataclasses.replace(run, scene={**run.scene, "line_rpm": np.where(
        np.asarray(run.scene["line_rpm"]) > 0, 10000.0, 0.0)})
    fig = report_html.lobes_figure(slow)
    assert fig is not None
    lobes = fig["data"][0]["x"]
    assert min(lobes) == pytest.approx(8000.0) and max(lobes) == pytest.approx(12000.0)
    assert "rpm apart" in fig["layout"]["title"]["text"]


def test_the_lobes_are_those_of_the_cut_the_job_cut_longest(tmp_path: Path) -> None:
    """A side pass with the stock on the feed's left (up milling under M3) 1.5 mm into the
    Ø6 mm tool, a/D 0.25 (its engagement arc, tests/test_engagement_arc.py), then a shorter
    full slot: the diagram is the pass's cut, whose critical depths are the
    semi-discretization's at a/D 0.25 up milling (not the slot's) with the edge force's pulse
    at the programmed feed per tooth, F/(N·S) = 450/(2·10000) = 0.0225 mm (the lobes the
    chatter advice reads, tests/test_lobes_edge_force.py), and the slot's line is marked
    apart."""
    from minimill import chatter
    from minimill.job import run_job

    prog = tmp_path / "pass_then_slot.ngc"
    prog.write_text("G21 G90 G17 G94\nS10000 M3\nG0 X5 Y-1.5 Z2\nG1 Z-0.2 F200\n"
                    "G1 X60 F450\nG0 Z2\nG0 X5 Y25\nG1 Z-0.2 F200\nG1 X20 F450\nG0 Z5\nM2\n")
    out = tmp_path / "out"
    run_job(prog, Machine.default()).save(out, plots=False, html=False)
    run = run_folder.load(out)
    fig = report_html.lobes_figure(run)
    assert fig is not None
    title = fig["layout"]["title"]["text"]
    # the pass's feed per tooth: its table's, within 1 % of F/(N·S) = 450/(2·10000) mm
    feed = run.cutting_lines()[5]["feed_per_tooth_mm"]
    assert feed == pytest.approx(450.0 / (2 * 10000.0), rel=0.01)
    assert (f"a/D 0.25, up milling, {feed:.3g} mm a tooth with the edge force, the job's "
            "longest cut" in title), title
    assert title.startswith("stability lobes of the tool ("), title
    pass_marks, slot_marks = fig["data"][1], fig["data"][2]
    assert [t.split(":")[0] for t in pass_marks["text"]] == ["line 5"]
    assert [t.split(":")[0] for t in slot_marks["text"]] == ["line 9"]
    cfg = chatter.LobeConfig.from_machine(run.machine, "x", 0.25, "up").with_cut(
        feed_per_tooth_m=feed * 1e-3)
    assert cfg.cut.has_edge_force
    grid = fig["data"][0]["x"]
    for i in (20, 70):
        want = chatter.critical_depth(cfg.modal, cfg.cut, grid[i], steps=20, modal_y=cfg.modal_y)
        assert fig["data"][0]["y"][i] == pytest.approx(want * 1e3, rel=2e-3)


def test_the_lobes_are_those_of_the_tool_the_job_cut_with(tmp_path: Path) -> None:
    """A slot cut with a table tool (FreeCAD's Ø5 mm two-flute end mill with its 30 mm
    flutes, tests/corpus/freecad_tools.yaml) after a shorter one with the machine's Ø6 mm
    tool: the diagram is T1's, the Ø5 mm beam's mode at the stick-out the job cut it at
    (`LobeConfig.from_machine(tool=)`, the machine tool's mode scaled as a beam:
    tests/test_tool_stick_out.py), at its lines' feed per tooth with the edge force, so it
    gives the critical depth the chatter advice gives for those lines
    (`line_lobes.critical_depth_of`); the Ø6 mm tool's lobes lie many times higher. Until
    session 35 the figure drew the machine's tool at every job."""
    from minimill import chatter
    from minimill.job import run_job
    from minimill.line_lobes import critical_depth_of, line_cut
    from minimill.program import Tool

    machine_file = tmp_path / "tools.yaml"
    machine_file.write_text("extends: default\ntools:\n"
                            "  1: {diameter_m: 0.005, teeth: 2, flute_length_m: 0.030}\n")
    machine = Machine.from_yaml(machine_file)
    prog = tmp_path / "two_tools.ngc"
    prog.write_text("G21 G90 G17 G94\nS10000 M3\nG0 X5 Y10 Z2\nG1 Z-0.02 F200\n"
                    "G1 X15 F400\nG0 Z5\nT1 M6\nS10000 M3\nG0 X5 Y30 Z2\nG1 Z-0.02 F200\n"
                    "G1 X45 F400\nG0 Z5\nM2\n")
    result = run_job(prog, machine)
    out = tmp_path / "out"
    result.save(out, plots=False, html=False)
    fig = report_html.lobes_figure(run_folder.load(out))
    assert fig is not None
    title = fig["layout"]["title"]["text"]
    # the slot line's feed per tooth: its table's, within 2 % of F/(N·S) = 400/(2·10000) mm
    feed = run_folder.load(out).cutting_lines()[11]["feed_per_tooth_mm"]
    assert feed == pytest.approx(400.0 / (2 * 10000.0), rel=0.02)
    assert title.startswith(f"stability lobes of T1, Ø5 mm (full immersion, {feed:.3g} mm a "
                            "tooth with the edge force"), title
    assert [t.split(":")[0] for t in fig["data"][1]["text"]] == ["line 11"]
    assert [t.split(":")[0] for t in fig["data"][2]["text"]] == ["line 5"]
    t1 = Tool(1, diameter_mm=5.0, teeth=2, flute_length_mm=30.0)
    cfg = chatter.LobeConfig.from_machine(machine, "x", 1.0, "down", tool=t1).with_cut(
        feed_per_tooth_m=feed * 1e-3)
    own = chatter.LobeConfig.from_machine(machine, "x", 1.0, "down").with_cut(
        feed_per_tooth_m=feed * 1e-3)
    grid = fig["data"][0]["x"]
    for i in (20, 70):
        want = chatter.critical_depth(cfg.modal, cfg.cut, grid[i], steps=20, modal_y=cfg.modal_y)
        assert fig["data"][0]["y"][i] == pytest.approx(want * 1e3, rel=5e-3)
        six = chatter.critical_depth(own.modal, own.cut, grid[i], steps=20, modal_y=own.modal_y)
        assert six > 3 * want
    # the advice's critical depth of the T1 slot at its S10000 is that of the lobes drawn (the
    # same tool, cut and feed; the advice's steps 40 against the figure's 20)
    cut = line_cut(result, 11)
    assert cut is not None and cut.tool is not None and cut.tool.number == 1
    advice = critical_depth_of(machine, cut) * 1e3
    drawn = chatter.critical_depth(cfg.modal, cfg.cut, 10000.0, steps=20, modal_y=cfg.modal_y)
    assert advice == pytest.approx(drawn * 1e3, rel=0.02)


def test_a_subroutines_cuts_are_drawn_with_the_tool_that_ran_them(tmp_path: Path) -> None:
    """An O-word subroutine defined above its calls holds the cuts, run after `T1 M6`: its
    lines lie before the operation's first line in the program, and are still T1's (the
    scene's per-line tool, `cutters.tool_at_lines`). A folder of an earlier version, without
    that array, reads the report's one cutting tool for lines outside its operations."""
    from minimill.job import run_job

    machine_file = tmp_path / "tools.yaml"
    machine_file.write_text("extends: default\ntools:\n"
                            "  1: {diameter_m: 0.005, teeth: 2, flute_length_m: 0.030}\n")
    prog = tmp_path / "sub_first.ngc"
    prog.write_text("G21 G90 G17 G94\no100 sub\nG0 X5 Y#1 Z2\nG1 Z-0.02 F200\nG1 X45 F400\n"
                    "G0 Z5\no100 endsub\nT1 M6\nS10000 M3\nG0 X0 Y0 Z5\no100 call [10]\n"
                    "o100 call [30]\nG0 X0 Y0 Z10\nM2\n")
    out = tmp_path / "out"
    run_job(prog, Machine.from_yaml(machine_file)).save(out, plots=False, html=False)
    run = run_folder.load(out)
    ops = run.report["cutting"]["operations"]
    # (the operation runs from line 10 to line 13: the subroutine's lines 3-6 lie outside)
    assert [(op["tool"], op["first_line"], op["last_line"]) for op in ops] == [(1, 10, 13)]
    fig = report_html.lobes_figure(run)
    assert fig is not None
    assert fig["layout"]["title"]["text"].startswith("stability lobes of T1, Ø5 mm ("), (
        fig["layout"]["title"]["text"])
    assert [t.split(":")[0] for t in fig["data"][1]["text"]] == ["line 5"]
    assert len(fig["data"]) == 2  # no line marked as another tool's
    old = tmp_path / "old"
    shutil.copytree(out, old)
    with np.load(old / "scene.npz", allow_pickle=True) as z:
        kept = {k: z[k] for k in z.files if k not in run_folder.SCENE_LATER}
    np.savez_compressed(old / "scene.npz", **kept)
    fig = report_html.lobes_figure(run_folder.load(old))
    assert fig is not None and fig["layout"]["title"]["text"].startswith("stability lobes of T1")


def test_a_folder_of_an_earlier_version_still_draws_its_lobes(slot: tuple[Any, Path],
                                                              tmp_path: Path) -> None:
    """A run folder written before session 31 has no engagement arc in its per-line table
    (scene.npz without cut_entry_angle_deg and the three beside it): it loads, and the lobe
    diagram draws a full slot, as it did then."""
    _, out = slot
    old = tmp_path / "old"
    shutil.copytree(out, old)
    with np.load(old / "scene.npz", allow_pickle=True) as z:
        kept = {k: z[k] for k in z.files if k not in run_folder.CUT_LATER}
    assert len(kept) < len(np.load(old / "scene.npz", allow_pickle=True).files)
    np.savez_compressed(old / "scene.npz", **kept)
    run = run_folder.load(old)
    assert all(v["entry_angle_deg"] is None for v in run.cutting_lines().values())
    fig = report_html.lobes_figure(run)
    assert fig is not None and "full immersion" in fig["layout"]["title"]["text"]


def test_no_lobes_below_the_slowest_speed_the_diagram_resolves(slot: tuple[Any, Path]) -> None:
    """At 20 intervals per mode period and at most 4000 per tooth period, the default tool's
    mode f_n (2 teeth) is resolved down to 1.05·60·20·f_n/(2·4000) rpm (1732 rpm at 11 kHz);
    a job cutting only slower than that gets no diagram (it took 20 s at S1000; the slot at its
    own 23 400 rpm and at 10 000 rpm gets one, the tests above)."""
    import dataclasses

    _, out = slot
    run = run_folder.load(out)
    mode = run.machine.axis_dict("x")["compliance"]
    f_n = math.sqrt(mode["stiffness_n_per_m"] / mode["mass_kg"]) / (2 * math.pi)
    rpm_min = 1.05 * 60.0 * 20 * f_n / (2 * 4000)
    assert 1700 < rpm_min < 1750, rpm_min
    rpm = np.asarray(run.scene["line_rpm"])
    slow = dataclasses.replace(run, scene={**run.scene, "line_rpm": np.where(rpm > 0, 1000.0, 0.0)})
    assert report_html.lobes_figure(slow) is None


def test_the_lobes_stop_at_what_the_spindle_runs(slot: tuple[Any, Path]) -> None:
    """The diagram's speeds end at spindle.rated_speed_rpm (its top speed: a 400 Hz VFD's),
    not at 1.5x the job's; a job programmed faster than that is still drawn to its speed."""
    import dataclasses

    _, out = slot
    run = run_folder.load(out)
    for rated, top in ((30000.0, 30000.0), (40000.0, 1.5 * 23400.0), (20000.0, 23400.0)):
        machine = Machine.default().with_values({"spindle.rated_speed_rpm": rated})
        fig = report_html.lobes_figure(dataclasses.replace(run, machine=machine))
        assert fig is not None
        assert max(fig["data"][0]["x"]) == pytest.approx(top), rated
        title = fig["layout"]["title"]["text"]
        assert ("the spindle's rated speed" in title) == (top < 1.5 * 23400.0), rated
        assert ("or the job's fastest cut" in title) == (rated < 23400.0), rated


def test_a_machine_with_the_mode_on_y_alone_draws_that_modes_lobes(
        slot: tuple[Any, Path]) -> None:
    """Tool mode on Y only: the diagram is the 2-DOF model with X rigid (what the job
    simulates): it matches ``chatter.critical_depth(None, ..., modal_y=)``
    (tests/test_chatter_one_axis.py checks that against an independent reference) and the
    title says so. (In this full slot of a two-tooth cutter it equals the feed-direction
    diagram of the same mode: one tooth cuts at a time and ``A_yy(φ + π/2) = A_xx(φ)``, a
    shift in time; at partial immersion the two differ, see that test.)"""
    import dataclasses

    from minimill import chatter

    _, out = slot
    machine = Machine.default().with_values({"axes.x.compliance.model": "none",
                                             "axes.y.compliance.model": "modal"})
    fig = report_html.lobes_figure(dataclasses.replace(run_folder.load(out), machine=machine))
    assert fig is not None
    title = fig["layout"]["title"]["text"]
    assert "Y tool mode, X rigid" in title and "not simulated" not in title
    # The lobes with the edge force's pulse at the slot line's feed per tooth: its table's,
    # within 2 % of the programmed F/(N·S) = 2100/(2·23400) mm (the line's ramps lower it).
    feed = run_folder.load(out).cutting_lines()[10]["feed_per_tooth_mm"]
    assert feed == pytest.approx(2100.0 / (2 * 23400.0), rel=0.02)
    assert f"{feed:.3g} mm a tooth with the edge force" in title, title
    cfg = chatter.LobeConfig.from_machine(machine, "x", 1.0, "down").with_cut(
        feed_per_tooth_m=feed * 1e-3)
    assert cfg.modal is None and cfg.modal_y is not None
    grid = np.linspace(0.5 * 23400.0, 24000.0, 100)  # the figure's speeds (rounded in it)
    assert fig["data"][0]["x"] == pytest.approx(grid, abs=0.5)
    for i in (10, 50, 90):
        crit = fig["data"][0]["y"][i]
        want = chatter.critical_depth(None, cfg.cut, grid[i], steps=20, modal_y=cfg.modal_y)
        assert crit == pytest.approx(want * 1e3, rel=1e-3)


def test_a_flexible_machines_lobes_are_the_2dof_ones_the_job_simulates(
        slot: tuple[Any, Path]) -> None:
    """With the tool mode on X and Y the job is the 2-DOF model, so is its diagram: for the
    slot, the tangential coupling puts every 2-DOF critical depth below the 1-DOF diagram's
    valley (3.7 mm, docs/cutting.md) — the zeroth-order factor |π(−K_R/K_T ± i)| against
    π K_R/K_T — and the title says which model it draws."""
    import dataclasses

    _, out = slot
    run = dataclasses.replace(run_folder.load(out), machine=Machine.preset("flexible"))
    fig = report_html.lobes_figure(run)
    assert fig is not None
    assert "2-DOF" in fig["layout"]["title"]["text"]
    crit = [d for d in fig["data"][0]["y"] if d is not None]
    assert len(crit) > 90 and max(crit) < 1.0


def test_size_stays_bounded_on_a_long_job(tmp_path: Path) -> None:
    lines = ["G21 G90", "G0 X10 Y10"] + [f"G1 X{50 if i % 2 == 0 else 10} Y{10 + i % 7} F600"
                                         for i in range(60)]
    job = tmp_path / "long.nc"
    job.write_text("\n".join([*lines, "M2", ""]))
    r = minimill.run_job(job, Machine.default().with_values({"cutting.enabled": False}))
    assert len(r.signals["t"]) > 100 * report_html.MAX_POINTS
    out = tmp_path / "run"
    r.save(out, plots=False)
    size = (out / "report.html").stat().st_size
    print(f"\nreport.html of a {r.report['cycle_time_s']:.0f} s job: {size / 1e6:.2f} MB")
    assert size < report_html.MAX_BYTES


def test_envelope_keeps_every_buckets_extremes() -> None:
    rng = np.random.default_rng(1)
    y = rng.normal(size=100_000)
    y[12345] = 50.0
    y[76543] = -50.0
    idx = report_html.envelope(len(y), y, 1000)
    assert len(idx) <= 1000 and 12345 in idx and 76543 in idx
    assert np.all(np.diff(idx) > 0)


# -- minimill report DIR ---------------------------------------------------------


def test_report_rebuilds_the_page_and_plots_without_simulating(
        slot: tuple[Any, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _, out = slot
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    for f in ("report.html", "axes.png", "path_xy.png", "path_3d.png"):
        (copy / f).unlink()
    import minimill.job

    def no(*_a: Any, **_k: Any) -> None:
        raise AssertionError("minimill report must not simulate")

    monkeypatch.setattr(minimill.job, "run_job", no)
    r = runner.invoke(app, ["report", str(copy)])
    assert r.exit_code == 0, r.output
    for f in ("report.html", "axes.png", "path_xy.png", "path_3d.png"):
        assert (copy / f).stat().st_size > 0, f
    # the same data gives the same page
    assert (copy / "report.html").read_text() == (out / "report.html").read_text()


class _Evil:
    def __reduce__(self) -> tuple[Any, ...]:
        return (Path.touch, (Path(os.environ["MINIMILL_EVIL_MARK"]),))


def _damage(folder: Path, how: str, tmp_path: Path) -> None:
    if how == "no report":
        (folder / "report.json").unlink()
    elif how == "not json":
        (folder / "report.json").write_text("{not json")
    elif how == "wrong schema":
        rep = json.loads((folder / "report.json").read_text())
        rep["verdict"] = "great"
        (folder / "report.json").write_text(json.dumps(rep))
    elif how == "pickle":
        with np.load(folder / "signals.npz") as d:
            arrays = {k: d[k] for k in d.files}
        arrays["t"] = np.array([_Evil()], dtype=object)
        np.savez(folder / "signals.npz", **arrays)
    elif how == "shape":
        with np.load(folder / "signals.npz") as d:
            arrays = {k: d[k] for k in d.files}
        arrays["actual"] = arrays["actual"][:-1]
        np.savez(folder / "signals.npz", **arrays)
    elif how == "not npz":
        (folder / "signals.npz").write_bytes(b"PK\x03\x04 truncated")
    elif how == "nan":
        with np.load(folder / "signals.npz") as d:
            arrays = {k: d[k] for k in d.files}
        arrays["current"][3, 1] = np.nan
        np.savez(folder / "signals.npz", **arrays)
    elif how == "bad machine":
        (folder / "machine.yaml").write_text("axes: {x: {motor: {resistance_ohm: -1}}}\n")


@pytest.mark.parametrize(("how", "message"), [
    ("no report", "report.json: missing"),
    ("not json", "report.json:1:2: not JSON"),
    ("wrong schema", "verdict: expected one of ok, warnings, faults"),
    ("pickle", "signals.npz: not a readable numpy archive"),
    ("shape", "actual: has"),
    ("not npz", "signals.npz: not a readable numpy archive"),
    ("nan", "current: holds non-finite values"),
    ("bad machine", "machine.yaml"),
])
def test_a_damaged_folder_is_one_clear_error(slot: tuple[Any, Path], tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch, how: str,
                                             message: str) -> None:
    _, out = slot
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    mark = tmp_path / "unpickled"
    monkeypatch.setenv("MINIMILL_EVIL_MARK", str(mark))
    _damage(copy, how, tmp_path)
    r = runner.invoke(app, ["report", str(copy)])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0], r.output
    assert not mark.exists(), "a pickle in the folder was executed"


def test_a_foreign_folder_and_a_huge_member_are_refused(slot: tuple[Any, Path], tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    r = runner.invoke(app, ["report", str(ROOT / "tests")])
    assert r.exit_code == 2 and "report.json: missing" in r.output
    r = runner.invoke(app, ["report", str(tmp_path / "nowhere")])
    assert r.exit_code == 2 and "not a folder" in r.output
    monkeypatch.setattr(run_folder, "MAX_ARRAY_BYTES", 1000)
    r = runner.invoke(app, ["report", str(slot[1])])
    assert r.exit_code == 2 and "more than 1000" in r.output


# -- minimill compare --------------------------------------------------------------


def test_compare_lists_the_figures_with_their_differences(slot: tuple[Any, Path],
                                                          slot_paper: Path, tmp_path: Path) -> None:
    _, a = slot
    r = runner.invoke(app, ["compare", str(a), str(slot_paper), "--json"])
    assert r.exit_code == 0, r.output
    figures = {f["key"]: f for f in json.loads(r.output)["figures"]}
    ra = json.loads((a / "report.json").read_text())
    rb = json.loads((slot_paper / "report.json").read_text())
    row = figures["max_contour_error_um"]
    assert row["a"] == ra["max_contour_error_um"] and row["b"] == rb["max_contour_error_um"]
    assert row["diff"] == pytest.approx(rb["max_contour_error_um"] - ra["max_contour_error_um"])
    assert row["relative"] == pytest.approx(row["diff"] / ra["max_contour_error_um"])
    assert figures["axes.x.peak_current_a"]["b"] == rb["axes"]["x"]["peak_current_a"]
    # The paper preset's feeble gains: its slow drives follow the slot millimetres off the
    # path (9.9 mm contour error), with warnings (spindle torque, chip load, not settled), and
    # past LinuxCNC's following-error limit on every axis: faults.
    # The plunge's end-cutting thrust (docs/drilling.md) holds its Z up against the helix's
    # axial pull; without it the pull drew the tool into the slot until it broke.
    assert figures["verdict"]["a"] == "ok" and figures["verdict"]["b"] == "faults"
    assert rb["max_contour_error_um"] > 1000.0
    assert {f["kind"] for f in rb["faults"]} == {"following_error"}  # the tool never broke
    page = tmp_path / "cmp.html"
    r = runner.invoke(app, ["compare", str(a), str(slot_paper), "--html", str(page)],
                      env={"COLUMNS": "80"})
    assert r.exit_code == 0, r.output
    assert max(len(ln) for ln in r.output.splitlines()) <= 80
    assert "max_contour_error_um" in r.output
    text = page.read_text()
    assert 'id="fig-overlay"' in text and not re.search(r"<(script|link)[^>]+(src|href)=", text)


def test_compare_a_damaged_folder_is_exit_2(slot: tuple[Any, Path], tmp_path: Path) -> None:
    r = runner.invoke(app, ["compare", str(slot[1]), str(tmp_path)])
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1


# -- in a real browser ---------------------------------------------------------------


def _browser() -> Any:
    """Playwright's Chromium driver on the system's chromium (no browser download)."""
    need = os.environ.get("MINIMILL_REQUIRE_BROWSER") == "1"
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if need:
            raise
        warnings.warn("playwright is not installed: the browser tests are SKIPPED "
                      "(pip install '.[test]')", stacklevel=2)
        pytest.skip("no playwright")
    if CHROMIUM is None:
        if need:
            pytest.fail("MINIMILL_REQUIRE_BROWSER=1 but no chromium on PATH (apt-get install chromium)")
        warnings.warn("no chromium on PATH: the browser tests are SKIPPED (apt-get install chromium)",
                      stacklevel=2)
        pytest.skip("no chromium")
    return sync_playwright


def _open(page_path: Path, screenshot: Path | None = None) -> tuple[list[str], Any]:
    sync_playwright = _browser()
    errors: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(page_path.as_uri(), timeout=180_000)
            page.wait_for_function("document.body.dataset.plotsDrawn !== undefined", timeout=180_000)
            state = page.evaluate("""() => {
                const out = {};
                for (const d of document.querySelectorAll('.js-plotly-plot')) {
                    out[d.id] = {traces: (d.data || []).length,
                                 svg: d.querySelectorAll('.main-svg').length,
                                 gl: d.querySelectorAll('canvas').length,
                                 lines: d.querySelectorAll('.scatterlayer .trace path.js-line').length};
                }
                out.drawn = document.body.dataset.plotsDrawn;
                out.machineLine = (document.getElementById('machine-line') || {}).textContent;
                return out;
            }""")
            if "fig-machine" in state:
                # move the time slider to its middle: the G-code line beside the machine follows
                before = state["machineLine"]
                page.evaluate("""() => { const gd = document.getElementById('fig-machine');
                    const n = gd._transitionData._frames.length;
                    return Plotly.animate(gd, [String(Math.floor(n / 2))],
                        {mode: 'immediate', frame: {duration: 0, redraw: true}, transition: {duration: 0}}); }""")
                page.wait_for_timeout(500)
                state["machineLineAfter"] = page.evaluate(
                    "() => document.getElementById('machine-line').textContent")
                state["machineLineBefore"] = before
            if screenshot is not None:
                page.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    return errors, state


def test_report_opens_in_chromium_without_errors_and_draws_its_plots(slot: tuple[Any, Path]) -> None:
    _, out = slot
    shot = Path(os.environ.get("MINIMILL_SCREENSHOT_DIR", out)) / "report_screenshot.png"
    errors, state = _open(out / "report.html", shot)
    assert errors == []
    assert state["drawn"] == "4"
    assert state["fig-signals"]["svg"] > 0 and state["fig-signals"]["traces"] == 12
    assert state["fig-lobes"]["lines"] >= 1
    for fig in ("fig-path", "fig-machine"):  # WebGL scenes
        assert state[fig]["gl"] >= 1 and state[fig]["traces"] >= 3, (fig, state[fig])
    assert state["machineLineBefore"].startswith("t = 0.000 s, line")
    assert state["machineLineAfter"] != state["machineLineBefore"]
    assert "line 10: G1 X65 F2100" in state["machineLineAfter"]


def test_compare_page_opens_in_chromium(slot: tuple[Any, Path], slot_paper: Path, tmp_path: Path) -> None:
    page = tmp_path / "cmp.html"
    assert runner.invoke(app, ["compare", str(slot[1]), str(slot_paper), "--html", str(page)]).exit_code == 0
    errors, state = _open(page)
    assert errors == [] and state["drawn"] == "2"
    assert state["fig-overlay"]["traces"] == 6 and state["fig-xy"]["traces"] == 4


def test_ci_installs_the_browser() -> None:
    ci = (ROOT / ".ci" / "run").read_text()
    assert "chromium" in ci and "MINIMILL_REQUIRE_BROWSER=1" in ci
    assert "playwright" in (ROOT / "pyproject.toml").read_text()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(subprocess.call([sys.executable, "-m", "pytest", "-q", __file__]))


def test_a_drilling_only_job_draws_no_lobes(tmp_path: Path) -> None:
    """The lobes are peripheral milling's: a canned cycle's lines drill, and their depth is a
    hole's, not a side cut's axial depth. A G81-only job has no diagram (its semi-
    discretization at the drill's 6000 rpm took 16 s of the report), while a slot of the same
    job is still drawn at its speed."""
    from minimill import run_job

    drill = ("G21 G90 G17 G94\nS6000 M3\nG0 X20 Y20 Z5\nG98 G81 X20 Y20 Z-3 R1 F150\nX30\n"
             "G80\nG0 Z10\nM5\nM2\n")
    p = tmp_path / "drill.nc"
    p.write_text(drill)
    out = tmp_path / "drill_run"
    run_job(p, Machine.default()).save(out, plots=False)
    run = run_folder.load(out)
    # The holes were drilled 3 mm deep (π·3²·3 mm³ each, less the cone's point), and no
    # tooth cut with a feed in XY: no axial depth of a side cut (the engagement arc's).
    assert run.report["cutting"]["removed_volume_mm3"] > 100.0
    assert max(run.scene["line_depth_m"]) == 0.0
    assert report_html.lobes_figure(run) is None
    both = drill.replace("G0 Z10\n", "G0 Z2\nS23400\nG0 X-5 Y40\nG1 Z-0.3 F300\nG1 X30 F900\n"
                         "G0 Z10\n")
    p.write_text(both)
    out2 = tmp_path / "both_run"
    run_job(p, Machine.default()).save(out2, plots=False)
    fig = report_html.lobes_figure(run_folder.load(out2))
    assert fig is not None and set(fig["data"][1]["x"]) == {23400.0}
