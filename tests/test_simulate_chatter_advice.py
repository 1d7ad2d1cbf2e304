"""`minimill simulate` tells a chattering job what the lobes say: the speeds and the depth at
which its main chattering cut is stable (`JobResult.advise_chatter`,
`minimill.line_lobes.chatter_advice`).

The check is the job itself, a model apart from the lobes (the time-domain cutting process with
its edge force, minimum chip and teeth leaving the cut, against the linear semi-discretization):
the default machine's chatter sample, re-run at each advised speed with the same chip per tooth
and at the advised depth at its own speed, does not chatter, where the sample as written does.
In up milling the job chatters below the lobes' advice, and the note says so instead of
advising: a side pass re-run at the lobes' depth still chatters.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from minimill import line_lobes, report_schema
from minimill.cli import app
from minimill.job import run_job
from typer.testing import CliRunner

SAMPLES = Path(__file__).resolve().parent.parent / "gcode_samples"


def _simulate_json(path: Path) -> dict:
    r = CliRunner().invoke(app, ["simulate", str(path), "--json"])
    assert r.exit_code in (0, 1), r.output
    out: dict = json.loads(r.stdout)
    return out


def _variant(tmp_path: Path, name: str, rpm: float | None = None,
             depth_mm: float | None = None) -> Path:
    """chatter.nc with its S (and F, keeping 0.05 mm a tooth) or its slot's depth changed."""
    text = (SAMPLES / "chatter.nc").read_text()
    if rpm is not None:
        text = text.replace("S22600", f"S{rpm:.0f}").replace("F2260", f"F{0.1 * round(rpm):.1f}")
    if depth_mm is not None:
        text = re.sub(r"G0 Z-0\.4\b", f"G0 Z-{depth_mm:.4f}", text)
    path = tmp_path / f"{name}.nc"
    path.write_text(text)
    return path


def test_the_advised_speeds_and_depth_do_not_chatter(tmp_path: Path) -> None:
    """chatter.nc's 0.4 mm slot at S22600 is beyond its lobe (with the edge force's pulse at
    its 0.05 mm a tooth: 0.253 mm) and no speed of the spindle holds it with the margin (the
    highest slot lobe is about 0.4 mm); at 0.3 mm two bands do. The job re-run as advised, at
    each band's speed and at the advised depth, does not chatter; at 1.25× the critical depth
    it does (the job's slot starts at 0.99–1.07× of these lobes at S22600)."""
    report = _simulate_json(SAMPLES / "chatter.nc")
    report_schema.check(report)
    chatter = report["chatter"]
    assert chatter["detected"], chatter
    advice = chatter["advice"]
    assert advice is not None
    assert advice["basis"] == "lobes"
    # the slot of line 11, 0.4 mm at S22600, read from the job as it ran
    assert (advice["line"], advice["rpm"], advice["radial_immersion"]) == (11, 22600.0, 1.0)
    assert abs(advice["axial_depth_mm"] - 0.4) < 0.01
    assert advice["critical_depth_mm"] < advice["axial_depth_mm"]
    assert advice["max_depth_mm"] < advice["critical_depth_mm"]
    assert advice["text"] in report["notes"]
    assert f"critical depth there is {advice['critical_depth_mm']:.3g} mm" in advice["text"]
    assert "--feed-per-tooth 0.05" in advice["text"]
    assert advice["stable_rpm"] == [] and advice["suggested_rpm"] is None
    assert "no speed from S6000 to S24000 puts the lobe 1.25× above" in advice["text"]
    assert advice["deepest_stable"]["depth_mm"] < 1.25 * advice["axial_depth_mm"]

    thinner = _simulate_json(_variant(tmp_path, "thinner", depth_mm=0.3))
    report_schema.check(thinner)
    advice = thinner["chatter"]["advice"]
    assert advice is not None and advice["basis"] == "lobes"
    bands = advice["stable_rpm"]
    assert bands and advice["suggested_rpm"] == bands[0]["best"]
    lo, hi = advice["spindle_rpm"]
    printed = [(float(a), float(b)) for a, b in re.findall(r"from S(\d+) to S(\d+)",
                                                           advice["text"])]
    assert len(printed) == len(bands)
    for band, (a, b) in zip(bands, printed, strict=True):
        assert lo <= band["from"] <= band["best"] <= band["to"] <= hi
        assert band["critical_depth_mm"] >= 1.25 * advice["axial_depth_mm"]
        # (the JSON's speeds are to 0.1 rpm, the text's to 1 rpm)
        assert abs(band["from"] - a) <= 0.6 and abs(band["to"] - b) <= 0.6

    # The job, re-run as advised: at each band's speed, and at the advised depth.
    for k, band in enumerate(bands):
        again = run_job(_variant(tmp_path, f"speed{k}", rpm=band["best"], depth_mm=0.3))
        assert not again.report["chatter"]["detected"], (band, again.report["chatter"])
    shallower = run_job(_variant(tmp_path, "depth", depth_mm=advice["max_depth_mm"]))
    assert not shallower.report["chatter"]["detected"], shallower.report["chatter"]
    beyond = run_job(_variant(tmp_path, "beyond", depth_mm=1.25 * advice["critical_depth_mm"]))
    assert beyond.report["chatter"]["detected"]


def test_a_session_33_advice_is_still_read(tmp_path: Path) -> None:
    """A report.json written before session 34 has no feed per tooth in its advice and can
    say ``basis: up_milling``: the schema reads it (run folders, `minimill report`,
    `compare`)."""
    report = _simulate_json(_side_pass(tmp_path, 2.0))
    advice = report["chatter"]["advice"]
    del advice["feed_per_tooth_mm"]
    advice["basis"] = "up_milling"
    for o in advice["others"]:
        del o["feed_per_tooth_mm"]
    report_schema.check(report)
    advice["basis"] = "up"  # not a basis
    with pytest.raises(ValueError, match="chatter.advice.basis"):
        report_schema.check(report)


def test_run_job_leaves_it_to_the_caller_and_a_quiet_job_gets_none() -> None:
    result = run_job(SAMPLES / "chatter.nc")
    assert result.report["chatter"]["detected"]
    assert "advice" not in result.report["chatter"]  # run_job does not pay for the lobes
    text = result.advise_chatter()
    assert text is not None and text == result.report["chatter"]["advice"]["text"]
    assert result.report["notes"].count(text) == 1
    assert result.advise_chatter() == text  # asked again: the same, noted once
    assert result.report["notes"].count(text) == 1
    report = result.to_dict()
    report_schema.check(report)
    # every key of the schema's advice section is in the advised report, and no other
    from test_verdict import flat_keys

    assert ({k for k in flat_keys(report) if k.startswith("chatter.advice.")}
            == {k for k in report_schema.keys() if k.startswith("chatter.advice.")})

    quiet = run_job(SAMPLES / "chatter_stable.nc")
    assert not quiet.report["chatter"]["detected"]
    assert quiet.advise_chatter() is None
    assert "advice" not in quiet.report["chatter"]


def _side_pass(tmp_path: Path, depth_mm: float) -> Path:
    """A quarter-diameter (1.5 mm) up-milling pass at S22600, 0.05 mm a tooth: the stock on
    the tool's +Y side, fed along +X with M3."""
    path = tmp_path / f"up_{depth_mm:.4f}.nc"
    path.write_text("G21 G90 G17 G94 G54\nS22600 M3\nG0 Z5\nG0 X-5 Y-1.5\n"
                    f"G0 Z-{depth_mm:.4f}\nG1 X65 F2260\nG0 Z5\nM5\nM2\n")
    return path


def test_up_milling_is_advised_from_the_lobes_with_the_edge_force(tmp_path: Path) -> None:
    """2 mm of a/D 0.25 up milling at 0.05 mm a tooth is beyond its lobe: with the edge
    force's end-of-cut pulse the lobes put the critical depth at about 1.0 mm, and the depth
    they advise (critical ÷ 1.25) does not chatter in the job. The pulse is what makes that
    advice hold: the depth the shear-only lobes would advise (their 1.69 mm ÷ 1.25) chatters
    (until session 34 such a pass was told no speed or depth)."""
    from minimill import Machine, chatter

    report = _simulate_json(_side_pass(tmp_path, 2.0))
    report_schema.check(report)
    advice = report["chatter"]["advice"]
    assert advice is not None
    assert (advice["milling"], advice["basis"]) == ("up", "lobes")
    assert abs(advice["radial_immersion"] - 0.25) < 0.03
    assert 0.7 < advice["critical_depth_mm"] < 1.3
    assert advice["max_depth_mm"] == pytest.approx(advice["critical_depth_mm"] / 1.25, rel=1e-3)
    assert "--feed-per-tooth 0.05" in advice["text"]
    assert not run_job(_side_pass(tmp_path, advice["max_depth_mm"])).report["chatter"]["detected"]
    cfg = chatter.LobeConfig.from_machine(Machine.default(), "x").with_cut(
        radial_immersion=advice["radial_immersion"], milling="up")
    shear_only = chatter.critical_depth(cfg.modal, cfg.cut, 22600.0, modal_y=cfg.modal_y)
    assert shear_only > 1.4 * advice["critical_depth_mm"] * 1e-3
    assert run_job(_side_pass(tmp_path, shear_only * 1e3 / 1.25)).report["chatter"]["detected"]


def test_each_tool_gets_its_own_lobes_under_one_diagram_cache() -> None:
    """Two programs' T1, Ø6 and Ø4 mm, on one machine, through one `way_out` diagram cache:
    each gets its own critical depth, the lobes' of its own tool (a cache keyed by the tool's
    number once gave the Ø4 the Ø6's 0.310 mm, its own being 0.064 mm)."""
    from minimill import Machine, chatter
    from minimill.line_lobes import LineCut, way_out
    from minimill.program import Tool

    m = Machine.default()
    diagrams: dict = {}
    depths = []
    for d_mm in (6.0, 4.0):
        tool = Tool(number=1, length_mm=0.0, diameter_mm=d_mm)
        cut = LineCut(1, 22600.0, 1e-3, 1.0, "down", tool)
        cfg = chatter.LobeConfig.from_machine(m, "x", tool=tool).with_cut(radial_immersion=1.0,
                                                                          milling="down")
        alone = chatter.critical_depth(cfg.modal, cfg.cut, 22600.0, modal_y=cfg.modal_y,
                                       rel_tol=1e-4)
        shared = way_out(m, cut, diagrams)
        assert shared.critical_depth_m == alone
        assert shared.stable == way_out(m, cut).stable  # its own diagram, not the other's
        depths.append(alone)
    assert depths[1] < 0.5 * depths[0]


def test_the_longest_case_is_advised_and_the_others_named(tmp_path: Path) -> None:
    """A program of three cuts at S22600: a long 0.4 mm slot, a short 0.6 mm slot (the same
    case, deeper) and a shorter 3.5 mm quarter-diameter down-milling pass (another case, twice
    its ≈ 1.5 mm lobe; down milling is quieter than its lobe, from 1.3–1.9×). The slots' case
    cut longest: it is advised on, named by its longest line with the case's deepest depth, and
    the pass is named as another case with its own critical depth (the lobes' at its 0.05 mm a
    tooth, asked here apart) and the depth that is stable there."""
    from minimill import Machine, chatter

    path = tmp_path / "three.nc"
    path.write_text("G21 G90 G17 G94 G54\nS22600 M3\nG0 Z5\nG0 X-5 Y20\nG0 Z-0.4\n"
                    "G1 X65 F2260\n"          # line 6: the long slot
                    "G0 Z5\nG0 X-5 Y30\nG0 Z-0.6\n"
                    "G1 X15 F2260\n"          # line 10: a short deeper slot
                    "G0 Z5\nG0 X-5 Y51.5\nG0 Z-3.5\n"
                    "G1 X45 F2260\n"          # line 14: a/D 0.25 down milling (stock at -Y)
                    "G0 Z5\nM5\nM2\n")
    report = _simulate_json(path)
    report_schema.check(report)
    advice = report["chatter"]["advice"]
    assert advice is not None, report["chatter"]
    assert (advice["line"], advice["radial_immersion"], advice["basis"]) == (6, 1.0, "lobes")
    assert abs(advice["axial_depth_mm"] - 0.6) < 0.01  # the case's deepest
    assert "line 6's cut and 1 more of its kind" in advice["text"]
    [other] = advice["others"]
    assert (other["line"], other["milling"], other["basis"]) == (14, "down", "lobes")
    assert abs(other["radial_immersion"] - 0.25) < 0.03
    cfg = chatter.LobeConfig.from_machine(Machine.default(), "x").with_cut(
        radial_immersion=other["radial_immersion"], milling="down",
        feed_per_tooth_m=other["feed_per_tooth_mm"] * 1e-3)
    assert 0.045 < other["feed_per_tooth_mm"] <= 0.0501  # the line's mean: F2260 at S22600, less its ramps
    alone = chatter.critical_depth(cfg.modal, cfg.cut, 22600.0, modal_y=cfg.modal_y,
                                   rel_tol=1e-4) * 1e3
    assert abs(other["critical_depth_mm"] - alone) <= 1e-3 * alone
    assert other["critical_depth_mm"] < other["axial_depth_mm"]
    assert abs(other["max_depth_mm"] - other["critical_depth_mm"] / line_lobes.MARGIN) < 1e-3
    assert f"line 14's cut, {other['axial_depth_mm']:.3g} mm deep" in advice["text"]


def test_the_advised_diagram_command_draws_the_advised_lobe(tmp_path: Path) -> None:
    """A Fusion 360 program whose header declares its Ø4 mm end mill (no tool table): the
    note's diagram command names it (`--program FILE --tool 2`), and that command, run at the
    line's speed, gives the critical depth the note gives (the same tool, cut, feed and
    model; the note's search to 1e-4, the command's to 1e-6)."""
    prog = tmp_path / "fusion_t2.nc"
    prog.write_text("%\n(T2 D=4. CR=0. - ZMIN=-1. - flat end mill)\nG21 G90 G17\nT2 M6\n"
                    "S10000 M3\nG0 X5 Y20 Z5\nG1 Z-0.1 F300\nG1 X55 F800\nG0 Z5\nM30\n%\n")
    r = CliRunner().invoke(app, ["simulate", str(prog), "--json"])
    assert r.exit_code in (0, 1), r.output
    advice = json.loads(r.stdout)["chatter"]["advice"]
    assert advice is not None and advice["tool"] == 2, advice
    m = re.search(r"`minimill lobes ([^`]*)` with this machine's --machine or --preset, and "
                  r"--program (\S+) --tool 2\)", advice["text"])
    assert m is not None and m.group(2) == str(prog), advice["text"]
    rpm = advice["rpm"]
    lobes = CliRunner().invoke(app, ["lobes", *m.group(1).split(), "--program", m.group(2),
                                     "--tool", "2", "--rpm", f"{rpm:g}:{rpm:g}:1", "--verify",
                                     "0", "--json"])
    assert lobes.exit_code == 0, lobes.output
    data = json.loads(lobes.stdout)
    assert data["model"]["tool_diameter_m"] == pytest.approx(4e-3)
    assert data["critical_depth_mm"][0] == pytest.approx(advice["critical_depth_mm"], rel=1e-3)


def test_a_cut_slower_than_the_searched_range_widens_it_to_its_own_speed(tmp_path: Path) -> None:
    """The speeds searched run from a quarter of the spindle's rated speed (S6000) to it, or
    from the line's own speed where it runs slower: chatter.nc's slot at S4000 (0.05 mm a
    tooth kept) 0.8 mm deep, beyond its lobe there, is searched from S4000, and the highest
    lobe the note names lies in the range it says it searched (session 35's second trial: a
    job at S3000 was told "no speed from S6000 to S24000 ... (the highest found: 0.578 mm at
    S3000)")."""
    data = _simulate_json(_variant(tmp_path, "slow", rpm=4000, depth_mm=0.8))
    advice = data["chatter"]["advice"]
    assert advice is not None and advice["rpm"] == 4000.0, advice
    lo, hi = advice["spindle_rpm"]
    assert lo == 4000.0 and hi == 24000.0
    best = advice["deepest_stable"]
    assert best is None or lo <= best["rpm"] <= hi
    assert advice["basis"] == "lobes", advice["text"]
    assert "from S4000 to S24000" in advice["text"] or advice["stable_rpm"], advice["text"]
