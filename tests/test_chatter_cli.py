"""`minimill lobes`: JSON, plot, config file, errors as one line with status 2."""

from __future__ import annotations

import json
from pathlib import Path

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
