"""The largest chip load of a machine tool that is not Ø6 mm: one rule.

Where the machine file does not set ``tool.chip_load_max_m`` itself, the limit is its
material's Ø6 mm reference ∝ D (the default material, 7075-T6, included: Harvey Tool's
0.003 in/tooth, 76 µm as the schema rounds it); where it sets it, that value stands.
A Ø10 mm tool with no material named kept 76 µm while ``--material al7075-t6`` gave it
127 µm. The per-line warning, ``optimize``'s limits and a table tool's limit all read it.
The figures here are computed from the reference and the diameters, not from the code.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from minimill import Machine, run_job
from minimill.cutters import chip_load_max_m, section
from minimill.optimize import tool_limits
from minimill.program import Tool

REF_AL_M = 76e-6  # Harvey Tool's Ø6 mm 2-flute carbide in aluminium (docs/cutting.md)
REF_TI_M = 0.004 * 6e-3  # ISCAR 2022 p. 92: f_z 0.004 D in Ti6Al4V, on Ø6 mm


def ten_mm(tmp_path: Path, tool: str = "diameter_m: 0.010", material: str = "") -> Machine:
    path = tmp_path / "m.yaml"
    path.write_text(f"extends: default\ntool: {{{tool}}}\n{material}")
    return Machine.from_yaml(path)


def test_a_10_mm_tool_with_no_material_gets_the_default_material_s_127_um(
        tmp_path: Path) -> None:
    m = ten_mm(tmp_path)
    expect = REF_AL_M * 10.0 / 6.0  # 126.7 µm
    assert m.section("tool")["chip_load_max_m"] == pytest.approx(expect, rel=1e-12)
    # the same as naming the default material, in the file or on the command line
    named = ten_mm(tmp_path, material="material: al7075-t6\n")
    assert named.section("tool")["chip_load_max_m"] == pytest.approx(expect, rel=1e-12)
    assert m.with_material("al7075-t6").section("tool")["chip_load_max_m"] == pytest.approx(
        expect, rel=1e-12)
    # and titanium on the same tool: its own reference ∝ D
    assert m.with_material("ti6al4v").section("tool")["chip_load_max_m"] == pytest.approx(
        REF_TI_M * 10.0 / 6.0, rel=1e-12)
    # a diameter changed by key path (a sweep) follows too
    assert Machine.default().with_values({"tool.diameter_m": 0.010}).section("tool")[
        "chip_load_max_m"] == pytest.approx(expect, rel=1e-12)
    # optimize's limit is the same number
    assert tool_limits(m)["chip_load_mm"] == pytest.approx(expect * 1e3, rel=1e-12)


def test_a_chip_load_the_file_sets_stands(tmp_path: Path) -> None:
    m = ten_mm(tmp_path, "diameter_m: 0.010, chip_load_max_m: 5.0e-5")
    assert m.section("tool")["chip_load_max_m"] == 5.0e-5
    assert m.with_material("ti6al4v").section("tool")["chip_load_max_m"] == 5.0e-5
    assert m.with_values({"tool.diameter_m": 0.012}).section("tool")["chip_load_max_m"] == 5.0e-5
    # a file extending it keeps its base's own value
    child = tmp_path / "child.yaml"
    child.write_text("extends: m.yaml\ntool: {teeth: 3}\n")
    assert Machine.from_yaml(child).section("tool")["chip_load_max_m"] == 5.0e-5
    assert tool_limits(m)["chip_load_mm"] == pytest.approx(5.0e-2, rel=1e-12)


def test_a_3_mm_table_tool_gets_38_um_whatever_the_machine_tool(tmp_path: Path) -> None:
    """76 × 3/6 = 38 µm, on the default Ø6 mm machine tool and on a Ø10 mm one (127 × 3/10):
    the per-line warning's and optimize's limit for it."""
    expect = REF_AL_M * 3.0 / 6.0
    t2 = Tool(2, diameter_mm=3.0, teeth=2, flute_length_mm=9.0)
    for m in (Machine.default(), ten_mm(tmp_path)):
        own = section(m, t2)
        assert chip_load_max_m(m.section("tool"), own) == pytest.approx(expect, rel=1e-12)
        assert tool_limits(m, own)["chip_load_mm"] == pytest.approx(expect * 1e3, rel=1e-12)


def test_the_per_line_warning_holds_a_10_mm_tool_to_127_um(tmp_path: Path) -> None:
    """A slot fed at 100 µm a tooth (F = f_z z n = 0.1 × 2 × 10000 = 2000 mm/min) on the Ø10
    mm tool: under 127 µm, no chip-load warning, where 76 µm warned; at 150 µm (3000) it
    warns with 0.1267 mm/tooth."""
    from minimill.job import run_job

    m = ten_mm(tmp_path)
    for feed, warned in ((2000, False), (3000, True)):
        path = tmp_path / f"slot{feed}.nc"
        path.write_text(f"G21 G90 G17 G94\nM3 S10000\nG0 X-8 Y25 Z2\nG1 Z-0.2 F200\n"
                        f"G1 X30 F{feed}\nG0 Z5\nM2\n")
        report = run_job(path, m).report
        chip = [w for w in report["warnings"] if w.startswith("chip load above")]
        assert bool(chip) == warned, report["warnings"]
        if warned:
            assert f"recommended {REF_AL_M * 10 / 6 * 1e3:.4g} mm/tooth" in chip[0], chip[0]


def test_a_file_setting_the_materials_own_value_keeps_it(tmp_path: Path) -> None:
    """Which chip load follows is what the machine's sources set, not its value: a file
    that writes the default's 76 µm on its Ø6 mm tool, exactly the aluminium reference, keeps
    76 µm on a Ø10 mm tool and in titanium (it once became 127 and 24 µm: read as unset);
    the same file without the key follows, to 76 × 10/6 µm and ISCAR's 24 µm."""
    own = tmp_path / "own.yaml"
    own.write_text(f"extends: default\ntool: {{chip_load_max_m: {REF_AL_M!r}}}\n")
    unset = tmp_path / "unset.yaml"
    unset.write_text("extends: default\ntool: {teeth: 2}\n")
    for path, d10, ti in ((own, REF_AL_M, REF_AL_M),
                          (unset, REF_AL_M * 10.0 / 6.0, REF_TI_M)):
        m = Machine.from_yaml(path)
        assert m.section("tool")["chip_load_max_m"] == pytest.approx(REF_AL_M, rel=1e-12)
        assert m.with_values({"tool.diameter_m": 0.010}).section("tool")[
            "chip_load_max_m"] == pytest.approx(d10, rel=1e-12), path.name
        assert m.with_material("ti6al4v").section("tool")["chip_load_max_m"] == pytest.approx(
            ti, rel=1e-12), path.name
        # a file extending it inherits what it set (a Ø10 mm tool of its own)
        child = tmp_path / f"child_{path.name}"
        child.write_text(f"extends: {path.name}\ntool: {{diameter_m: 0.010}}\n")
        assert Machine.from_yaml(child).section("tool")["chip_load_max_m"] == pytest.approx(
            d10, rel=1e-12), child.name
    # set by key path (a sweep's or the API's change) to the same number: it stands too
    keyed = Machine.default().with_values({"tool.chip_load_max_m": REF_AL_M})
    assert keyed.with_material("ti6al4v").section("tool")["chip_load_max_m"] == REF_AL_M
    assert keyed.with_values({"tool.diameter_m": 0.010}).section("tool")[
        "chip_load_max_m"] == REF_AL_M


def test_the_written_machine_keeps_what_was_set_and_what_follows(tmp_path: Path) -> None:
    """``to_yaml`` (a run folder's machine.yaml, ``config --default``) writes a chip load no
    source set as a comment: read back, the whole file follows its tool and material as the
    machine did (127 µm on Ø10 mm); one that was set is written as a value and stands."""
    import yaml

    d = Machine.default()
    text = d.to_yaml()
    (line,) = [ln for ln in text.splitlines() if "chip_load_max_m:" in ln]
    assert line.lstrip().startswith("# chip_load_max_m:") and "not set" in line
    back = Machine.from_dict(yaml.safe_load(text))
    assert back == d
    assert back.with_values({"tool.diameter_m": 0.010}).section("tool")[
        "chip_load_max_m"] == pytest.approx(REF_AL_M * 10.0 / 6.0, rel=1e-12)
    kept = Machine.from_dict(yaml.safe_load(
        d.with_values({"tool.chip_load_max_m": REF_AL_M}).to_yaml()))
    assert kept.with_values({"tool.diameter_m": 0.010}).section("tool")[
        "chip_load_max_m"] == REF_AL_M


def test_a_file_s_aluminium_chip_load_in_titanium_is_warned_of(tmp_path: Path) -> None:
    """A machine file that sets exactly the default aluminium's 76 µm (what `config --default`
    wrote as a value before session 31) keeps it in titanium (above); the job's report says
    so, with titanium's own reference (ISCAR's 24 µm on Ø6 mm) and what to do. A value of
    no material's, and a chip load no source set, are not warned of."""
    prog = tmp_path / "p.nc"
    prog.write_text("G21 G90 G17 G94\nS8000 M3\nG0 X-5 Y25 Z1\nG1 Z-0.2 F200\nG1 X20 F300\n"
                    "G0 Z5\nM2\n")
    own = tmp_path / "own.yaml"
    own.write_text(f"extends: default\ntool: {{chip_load_max_m: {REF_AL_M!r}}}\n")
    m = Machine.from_yaml(own).with_material("ti6al4v")
    warning = m.chip_load_warning()
    assert warning is not None
    assert f"{REF_AL_M * 1e6:.3g} µm" in warning and f"{REF_TI_M * 1e6:.3g} µm" in warning
    assert "ti6al4v" in warning and "remove the key" in warning
    assert warning in run_job(prog, m).report["warnings"]
    assert Machine.from_yaml(own).chip_load_warning() is None  # its own material's value
    other = tmp_path / "other.yaml"
    other.write_text("extends: default\ntool: {chip_load_max_m: 5.0e-05}\n")
    assert Machine.from_yaml(other).with_material("ti6al4v").chip_load_warning() is None
    assert Machine.default().with_material("ti6al4v").chip_load_warning() is None
