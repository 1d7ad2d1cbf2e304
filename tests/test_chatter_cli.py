"""`minimill lobes`: JSON, plot, config file, errors as one line with status 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from minimill.cli import app
from typer.testing import CliRunner

runner = CliRunner()


def test_lobes_json_for_the_benchmark_config(tmp_path: Path) -> None:
    cfg = tmp_path / "sld.yaml"
    cfg.write_text("cut: {radial_immersion: 0.05, milling: down}\n")
    r = runner.invoke(
        app,
        [
            "lobes",
            "--config",
            str(cfg),
            "--rpm",
            "6000:24000:2000",
            "--json",
            "--verify",
            "3",
        ],
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert data["model"]["cut"]["radial_immersion"] == 0.05
    assert (
        len(data["rpm"])
        == len(data["critical_depth_mm"])
        == len(data["crossing"])
        == 10
    )
    assert set(data["crossing"]) <= {"hopf", "flip", "fold", "none"}
    assert len(data["verdicts"]) == 6 and data["verdicts_agree"] is True


def test_lobes_plot_and_text(tmp_path: Path) -> None:
    png = tmp_path / "sld.png"
    r = runner.invoke(
        app, ["lobes", "--rpm", "8000:12000:500", "--plot", str(png), "--verify", "2"]
    )
    assert r.exit_code == 0, r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "lowest critical depth" in r.stdout


def test_default_config_round_trips(tmp_path: Path) -> None:
    r = runner.invoke(app, ["lobes", "--default-config"])
    assert r.exit_code == 0
    cfg = tmp_path / "d.yaml"
    cfg.write_text(r.stdout)
    r2 = runner.invoke(
        app,
        ["lobes", "-c", str(cfg), "--rpm", "10000:10000:1", "--json", "--verify", "0"],
    )
    assert r2.exit_code == 0, r2.output


def test_bad_config_is_one_line_with_status_2(tmp_path: Path) -> None:
    for text, key in [
        ("cut: {radial_immersion: 1.5}\n", "cut.radial_immersion"),
        ("tool: {teeth: 0}\n", "tool.teeth"),
        ("material: {kt_n_per_m2: .nan}\n", "material.kt_n_per_m2"),
        ("mode: {damping_ratio: -0.1}\n", "mode.damping_ratio"),
        ("mode: {mass: 1.0}\n", "mode.mass"),
    ]:
        cfg = tmp_path / "bad.yaml"
        cfg.write_text(text)
        r = runner.invoke(app, ["lobes", "--config", str(cfg)])
        assert r.exit_code == 2
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and key in lines[0], r.stderr
    r = runner.invoke(app, ["lobes", "--rpm", "0:100:10"])
    assert r.exit_code == 2 and "rpm" in r.stderr


def test_two_dof_lobes_say_the_time_domain_verdicts_were_not_run() -> None:
    """The time-domain verdicts integrate the 1-DOF model: on the flexible machine's 2-DOF
    diagram they are not run, the text says so and the JSON's agreement is null (no
    verdict, no claim), never a vacuous true."""
    args = ["lobes", "--preset", "flexible", "--rpm", "10000:12000:1000", "--verify", "4"]
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    assert "(2-DOF)" in r.stdout and "time-domain verdicts: not run" in r.stdout
    data = json.loads(runner.invoke(app, [*args, "--json"]).stdout)
    assert data["verdicts"] == [] and data["verdicts_agree"] is None


def test_the_machines_lobes_stop_at_its_spindles_rated_speed(tmp_path: Path) -> None:
    """Without --rpm a machine's diagram runs from 5000 rpm to the spindle's rated speed
    (spindle.rated_speed_rpm): a lobe above what the spindle turns is no advice. The
    1-DOF benchmark (no machine) keeps the literature's 5000-25 000 rpm."""
    m = tmp_path / "m.yaml"
    m.write_text("extends: default\nspindle: {rated_speed_rpm: 6000}\n"
                 "axes:\n  y: {compliance: {model: none}}\n")  # a 1-DOF mode: quick
    r = runner.invoke(app, ["lobes", "--machine", str(m), "--json", "--verify", "0"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["rpm"] == [5000.0 + 200.0 * i for i in range(6)]


# --- --material over a lobe file, --tool of a table (session 28) ------------------------
#
# The reference of both: a slot with four teeth, whose directional factor is constant (two
# teeth always cut, sin²φ + cos²φ = 1: w = N K_R/4 = K_R), so the delay equation is autonomous
# and its lobes bottom out at the closed form b_min = 2kζ(1+ζ)/K_R, where −Re G is largest,
# at ω_c = ω_n√(1+2ζ) (tests/test_chatter_validation.py, docs/chatter.md "Validation"). The
# speed of the bottom of lobe j: cot(ωτ/2) = Im(1/G)/Re(1/G) = −√(1+2ζ) there, so
# ωτ = 2(π − atan(1/√(1+2ζ))) + 2πj and rpm = 60/(N τ).

#: CJME 34:114 (2021) Tab. 5, as config.py types them (N/m²): the presets' K_T, K_R.
AL6082_KT, AL6082_KR = 631e6, 99e6
AL7075_KR = 168.8e6


def _slot_bottom(k: float, m: float, zeta: float, kr: float, lobe: int) -> tuple[float, float]:
    """(rpm, depth m) of the bottom of lobe ``lobe`` of a four-tooth slot (closed form)."""
    r = np.sqrt(1 + 2 * zeta)
    omega = np.sqrt(k / m) * r
    tau = (2 * (np.pi - np.arctan(1 / r)) + 2 * np.pi * lobe) / omega
    return 60.0 / (4 * tau), 2 * k * zeta * (1 + zeta) / kr


def _lobes_json(args: list[str]) -> dict:
    r = runner.invoke(app, ["lobes", *args, "--json", "--verify", "0", "--steps", "80"])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def test_material_replaces_the_lobe_files_own(tmp_path: Path) -> None:
    """`--config FILE --material NAME` (refused before): the preset's K_T, K_R in the lobe
    result, and a slot's bottom at 2kζ(1+ζ)/K_R of that preset, not of the file's material."""
    cfg = tmp_path / "slot.yaml"
    # the benchmark mode (the file's defaults), four teeth in a slot, in Al 7075-T6
    cfg.write_text("tool: {teeth: 4}\nmaterial: al7075-t6\ncut: {radial_immersion: 1.0}\n")
    m, fn, zeta = 0.03993, 922.0, 0.011
    k = m * (2 * np.pi * fn) ** 2
    rpm, _ = _slot_bottom(k, m, zeta, 1.0, 3)
    assert abs(rpm - 3728) < 10  # the validation test's bottom
    grid = ["--rpm", f"{rpm - 60:.0f}:{rpm + 60:.0f}:2"]
    for args, kt, kr, name in ((["--material", "al6082-t6"], AL6082_KT, AL6082_KR, "al6082-t6"),
                               ([], 767e6, AL7075_KR, "al7075-t6")):
        data = _lobes_json(["-c", str(cfg), *grid, *args])
        assert data["model"]["material"] == name
        assert data["model"]["cut"]["kt_n_per_m2"] == kt
        assert data["model"]["cut"]["kr_n_per_m2"] == kr
        b_min = 2 * k * zeta * (1 + zeta) / kr
        assert data["minimum"]["depth_mm"] == pytest.approx(b_min * 1e3, rel=3e-3)
        assert data["minimum"]["rpm"] == pytest.approx(rpm, abs=10)
    r = runner.invoke(app, ["lobes", "-c", str(cfg), "--material", "al6082-t6", "--verify", "0",
                            "--rpm", "10000:10000:1"])
    assert r.exit_code == 0, r.output
    assert "material al6082-t6: K_T 631 N/mm², K_R 99 N/mm²" in r.stdout


@pytest.mark.parametrize("case", ["tbl", "tools", "rigid"])
def test_a_table_tools_lobes_are_its_own_beams(tmp_path: Path, case: str) -> None:
    """`--tool 2` of a .tbl (Ø4 mm: the machine tool's four teeth and 20 mm stick-out) or of
    the machine file's tools: (Ø4 mm, four teeth, its own 25 mm): the mode's stiffness is
    3EI/L³ of that tool (I = π(0.8D)⁴/64, E = 600 GPa: cutters.py, config.tool_bending_mode),
    its damping ratio the machine tool's, its tip mass the machine tool's × (D/D₀)²(L/L₀)
    (Rayleigh's (33/140)ρAL); the lobes' minimum the closed-form bottom of that mode. The
    same on the rigid preset, where no axis carries the mode (the 1-DOF diagram of X's
    values: it once gave the machine tool's own mode there)."""
    machine = tmp_path / "m.yaml"
    own = case != "tbl"
    text = ("extends: rigid\ntool: {teeth: 4}\n" if case == "rigid" else
            "extends: default\naxes: {y: {compliance: {model: none}}}\n")  # X alone: 1-DOF
    if own:
        text += ("tools: {2: {diameter_m: 0.004, teeth: 4, flute_length_m: 0.01, "
                 "stick_out_m: 0.025}}\n")
        args, stick_out = ["-m", str(machine), "--tool", "2"], 0.025
    else:
        text += "tool: {teeth: 4}\n"
        tbl = tmp_path / "tools.tbl"
        tbl.write_text("T2 P2 D4.0 Z12 ;Ø4 mm end mill\n")
        args, stick_out = ["-m", str(machine), "--tool-table", str(tbl), "--tool", "2"], 0.020
    machine.write_text(text)
    # The default machine tool's mode (the file `config` prints): Ø6 mm at 20 mm.
    k0, c0, m0 = 5863000.0, 3.406, 0.001237
    d = 0.8 * 4e-3
    k = 3 * 600e9 * (np.pi * d**4 / 64) / stick_out**3
    m = m0 * (4 / 6) ** 2 * (stick_out / 0.020)
    zeta = c0 / (2 * np.sqrt(k0 * m0))
    rpm, b_min = _slot_bottom(k, m, zeta, AL7075_KR, 5)
    data = _lobes_json([*args, "--rpm", f"{rpm * 0.99:.0f}:{rpm * 1.01:.0f}:10"])
    mode = data["model"]["modal"]
    assert data["model"]["modal_y"] is None and data["model"]["cut"]["teeth"] == 4
    assert data["model"]["tool_diameter_m"] == 4e-3
    # the machine's k0 is 3EI/L³ of its tool rounded to 100 N/m
    assert mode["mass_kg"] * (2 * np.pi * mode["natural_freq_hz"]) ** 2 == pytest.approx(k, rel=2e-5)
    assert mode["damping_ratio"] == pytest.approx(0.02, rel=1e-3)
    assert data["minimum"]["depth_mm"] == pytest.approx(b_min * 1e3, rel=3e-3)
    assert data["minimum"]["rpm"] == pytest.approx(rpm, rel=3e-3)
    assert f"{stick_out * 1e3:g} mm stick-out" in data["model"]["tool"]


def test_tool_and_material_bad_input_is_one_line_with_status_2(tmp_path: Path) -> None:
    tbl = tmp_path / "t.tbl"
    tbl.write_text("T2 P2 D4.0 Z12\nT3 P3 Z5\n")
    bad = tmp_path / "bad.tbl"
    bad.write_text("T2 P2 Dx\n")
    cfg = tmp_path / "c.yaml"
    cfg.write_text("tool: {teeth: 4}\n")
    for args, says in [
        (["--tool-table", str(tbl), "--tool", "7"], f"{tbl}: error: --tool 7: no T7 (its tools: T2, T3)"),
        (["--tool-table", str(tbl), "--tool", "3"], f"{tbl}: error: --tool 3: T3 gives no diameter"),
        (["--tool-table", str(tbl), "--tool", "0"], "T0 is the empty spindle"),
        (["--tool-table", str(tbl)], "give --tool N"),
        (["--tool", "1"], "error: --tool 1: no tools.1"),
        (["--tool-table", str(bad), "--tool", "2"], f"{bad}:1:7: error:"),
        (["--tool-table", str(tmp_path / "none.tbl"), "--tool", "2"], "No such file"),
        (["-c", str(cfg), "--tool", "2"], "not of a --config lobe-study file"),
        (["-c", str(cfg), "--preset", "default"], "give either --config or --machine/--preset"),
        (["-c", str(cfg), "--material", "al2024"], "error: --material al2024: unknown material "
                                                    "preset 'al2024'"),
        (["--material", "al2024"], "error: --material al2024: unknown material preset"),
    ]:
        r = runner.invoke(app, ["lobes", "--rpm", "10000:10000:1", "--verify", "0", *args])
        assert r.exit_code == 2, (args, r.output)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and says in lines[0], (args, r.stderr)


def test_immersion_and_milling_apply_to_a_lobe_file(tmp_path: Path) -> None:
    """`--immersion`/`--milling` were read with --machine/--preset only, and silently
    ignored with --config or the benchmark: now they replace the file's cut. A file of a
    half-immersion cut with `--immersion 1` is a slot: four teeth bottom out at the closed
    form 2kζ(1+ζ)/K_R (up and down alike in a slot)."""
    cfg = tmp_path / "half.yaml"
    cfg.write_text("tool: {teeth: 4}\ncut: {radial_immersion: 0.5, milling: down}\n")
    m, fn, zeta = 0.03993, 922.0, 0.011
    k = m * (2 * np.pi * fn) ** 2
    rpm, b_min = _slot_bottom(k, m, zeta, 2e8, 3)
    data = _lobes_json(["-c", str(cfg), "--immersion", "1", "--milling", "up",
                        "--rpm", f"{rpm - 60:.0f}:{rpm + 60:.0f}:2"])
    assert data["model"]["cut"]["radial_immersion"] == 1.0
    assert data["model"]["cut"]["milling"] == "up"
    assert data["minimum"]["depth_mm"] == pytest.approx(b_min * 1e3, rel=3e-3)


def test_lobe_options_name_themselves_in_one_line_with_status_2(tmp_path: Path) -> None:
    syntax = tmp_path / "syntax.yaml"
    syntax.write_text("cut: {radial_immersion: 0.5\n")
    for args, says in [
        (["--immersion", "2"], "error: --immersion: must be in (0, 1], got 2"),
        (["--immersion", "nan", "--preset", "default"], "error: --immersion: must be finite"),
        (["--milling", "sideways"], "error: --milling: must be \"up\" or \"down\""),
        (["--axis", "z", "--preset", "default"], "error: --axis: must be x or y, got 'z'"),
        (["--verify", "-1"], "error: --verify: must be >= 0"),
        (["--steps", "0"], "error: --steps: must be in [4, 5000], got 0"),
        (["--rpm", "0:100:10"], "error: --rpm: start must be finite and > 0"),
        # where the YAML breaks, as a G-code error: FILE:LINE:COL: error: what is wrong
        (["-c", str(syntax)], f"{syntax}:2:1: error: invalid YAML: expected ',' or '}}'"),
    ]:
        full = ["lobes", "--verify", "0", *args] if "--verify" not in args else ["lobes", *args]
        if "--rpm" not in args:
            full += ["--rpm", "10000:10000:1"]
        r = runner.invoke(app, full)
        assert r.exit_code == 2, (args, r.output)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(says), (args, r.stderr)


def test_a_tool_the_program_declares_draws_its_own_beams_lobes(tmp_path: Path) -> None:
    """`--program FILE --tool 2`: tool 2 as the program's comments declare it (Fusion's header,
    `(T2 D=4. ...)`, as `simulate` reads it without a table): Ø4 mm, with the machine tool's
    four teeth and 20 mm stick-out, so its mode is 3EI/L³ of that beam and the lobes' minimum
    the closed-form bottom of the four-tooth slot, as for the same tool from a table above.
    A tool the program does not declare, or --program without --tool or beside --tool-table,
    is one line with status 2."""
    machine = tmp_path / "m.yaml"
    machine.write_text("extends: default\naxes: {y: {compliance: {model: none}}}\n"
                       "tool: {teeth: 4}\n")
    prog = tmp_path / "fusion.nc"
    prog.write_text("%\n(T1 D=6. CR=0. - ZMIN=-3. - flat end mill)\n"
                    "(T2 D=4. CR=0. - ZMIN=-3. - flat end mill)\nG21 G90\nT2 M6\nS9000 M3\n"
                    "G0 X0 Y0 Z5\nG1 Z-1 F200\nG1 X10 F400\nM30\n%\n")
    k0, c0, m0 = 5863000.0, 3.406, 0.001237
    d = 0.8 * 4e-3
    k = 3 * 600e9 * (np.pi * d**4 / 64) / 0.020**3
    m = m0 * (4 / 6) ** 2
    zeta = c0 / (2 * np.sqrt(k0 * m0))
    rpm, b_min = _slot_bottom(k, m, zeta, AL7075_KR, 5)
    data = _lobes_json(["-m", str(machine), "--program", str(prog), "--tool", "2",
                        "--rpm", f"{rpm * 0.99:.0f}:{rpm * 1.01:.0f}:10"])
    assert data["model"]["tool_diameter_m"] == 4e-3
    assert data["minimum"]["depth_mm"] == pytest.approx(b_min * 1e3, rel=3e-3)
    assert data["minimum"]["rpm"] == pytest.approx(rpm, rel=3e-3)
    tbl = tmp_path / "t.tbl"
    tbl.write_text("T2 P2 D4.0 Z12\n")
    for args, says in [
        (["--program", str(prog), "--tool", "7"],
         f"{prog}: error: --tool 7: the program declares no T7 with a diameter (the tools it "
         "declares: T1, T2)"),
        (["--program", str(prog)], "--program: give --tool N"),
        (["--program", str(prog), "--tool-table", str(tbl), "--tool", "2"],
         "give --tool-table or --program, not both"),
        (["--program", str(tmp_path / "none.nc"), "--tool", "2"], "No such file"),
    ]:
        r = runner.invoke(app, ["lobes", "--rpm", "10000:10000:1", "--verify", "0", *args])
        assert r.exit_code == 2, (args, r.output)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and says in lines[0], (args, r.stderr)
