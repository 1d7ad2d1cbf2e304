"""Verdicts users can act on (issue 11): ``verdict``, exit status, the plausibility
check, ``--fail-on``, empty programs, ``--version``, missing extras, the output
folder written as a unit, and the 80-column text table.

References: the bending-rupture closed form of a cylinder (σ = 32 F L / π D³),
hand-computed thresholds over the report's own figures, the installed package's
metadata, and the terminal width the user gave.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

import minimill
from minimill import Machine, fail_on, report_schema, verdict
from minimill.cli import app

ROOT = Path(__file__).resolve().parent.parent
SLOT = ROOT / "gcode_samples" / "slot.nc"
runner = CliRunner()


def _cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "minimill", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, cwd=ROOT, timeout=600)


@pytest.fixture(scope="module")
def slot_report() -> dict[str, Any]:
    return minimill.run_job(SLOT, Machine.default()).report


# -- verdict and exit status ------------------------------------------------


def test_clean_job_is_ok_and_exits_0(slot_report: dict[str, Any]) -> None:
    assert slot_report["verdict"] == "ok"
    assert slot_report["stable"] is True and slot_report["faults"] == []
    r = _cli("simulate", str(SLOT), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["verdict"] == "ok"


def test_current_past_the_demagnetization_limit_is_a_fault_and_exit_1(tmp_path: Path) -> None:
    # Z holds the head against gravity with ~1.6 A (the slot report's rms); a 1 A limit is passed.
    m = tmp_path / "m.yaml"
    m.write_text("extends: default\naxes:\n  z:\n    motor: {demagnetization_current_a: 1.0}\n")
    r = _cli("simulate", str(SLOT), "-m", str(m), "--json")
    rep = json.loads(r.stdout)
    assert r.returncode == 1
    assert rep["verdict"] == "faults"
    assert [f["kind"] for f in rep["faults"]] == ["current_limit"]
    assert rep["faults"][0]["axis"] == "z"
    assert rep["axes"]["z"]["demagnetization_exceeded"] is True
    assert rep["stable"] is True  # the loop itself stayed stable: the two fields say different things


def test_warnings_only_is_exit_0(tmp_path: Path) -> None:
    m = tmp_path / "m.yaml"
    # X peaks at 13.9 V on the slot: a 12 V supply saturates it briefly, a warning, no fault.
    m.write_text("extends: default\naxes:\n  x:\n    motor: {supply_voltage_v: 12.0}\n")
    r = _cli("simulate", str(SLOT), "-m", str(m), "--json")
    rep = json.loads(r.stdout)
    assert rep["warnings"] and not rep["faults"]
    assert rep["verdict"] == "warnings" and r.returncode == 0


# (an empty file, "" or "%\n%\n", is refused since session 25: tests/test_gcode_file_checks.py)
@pytest.mark.parametrize("text", ["G21 G90\nM2\n", "%\nG21\n%\n", "G21\nG4 P0.5\nM2\n"])
def test_program_without_motion_is_a_warning_not_a_fault(tmp_path: Path, text: str) -> None:
    job = tmp_path / "j.nc"
    job.write_text(text)
    r = _cli("simulate", str(job), "--json", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["verdict"] == "warnings" and rep["faults"] == []
    assert rep["simulated"] is False and rep["stable"] is None
    assert "nothing was simulated" in rep["warnings"][0]
    report_schema.check(rep)
    assert (tmp_path / "out" / "signals.npz").exists()


# -- plausibility ------------------------------------------------------------


def test_force_ceiling_is_the_bending_rupture_of_a_solid_rod() -> None:
    # σ = M c / I with M = F L, c = D/2, I = π D⁴ / 64: for D = 6 mm, L = 15 mm, σ = 5 GPa
    d, length, sigma = 6e-3, 15e-3, 5e9
    i = math.pi * d**4 / 64
    f = sigma * i / (length * d / 2)
    assert verdict.lateral_force_ceiling_n(d, length) == pytest.approx(f, rel=1e-12)
    assert 7000 < f < 7100


def _with(report: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    rep = json.loads(json.dumps(report))
    node = rep
    *head, last = path.split(".")
    for k in head:
        node = node[k]
    node[last] = value
    rep["faults"], rep["warnings"] = [], []
    return rep


@pytest.mark.parametrize(("figure", "value"), [
    ("chatter.vibration_amplitude_um", 2.5e6),      # metres of vibration
    ("cutting.peak_force_n.y", 8000.0),             # 8 kN from a Ø6 mm tool
    ("max_contour_error_um", 60000.0),              # 60 mm off the path, sleds within 24 µm
    ("axes.x.max_following_error_um", 3e5),         # further than the 200 mm travel... of X
    ("axes.y.peak_voltage_v", 30.0),                # above the 24 V supply
])
def test_non_physical_figure_is_a_model_range_fault(slot_report: dict[str, Any], figure: str,
                                                    value: float) -> None:
    m = Machine.default()
    if figure.startswith("axes.x.max_following"):
        value = verdict.travel_m(m, "x") * 1e6 * 1.01
    rep = verdict.assess(_with(slot_report, figure, value), m)
    assert rep["verdict"] == "faults" and rep["stable"] is False
    kinds = {(f["kind"], f.get("figure")) for f in rep["faults"]}
    assert ("model_range", figure) in kinds
    assert any("model left its valid range" in f["message"] and figure in f["message"]
               for f in rep["faults"])


def test_figures_just_inside_the_ceilings_pass(slot_report: dict[str, Any]) -> None:
    m = Machine.default()
    ceiling = verdict.lateral_force_ceiling_n(0.006, 0.015)
    rep = _with(slot_report, "cutting.peak_force_n.x", 0.99 * ceiling)
    rep["chatter"]["vibration_amplitude_um"] = 2999.0  # tool radius 3 mm
    assert verdict.plausibility(rep, m) == []


def test_a_diverging_soft_tool_breaks_and_is_a_fault(tmp_path: Path) -> None:
    """A soft tool mode slotting 5 mm deep: the chatter grows until the force breaks the
    6 mm tool (tool_broken at its rupture load; before that fault existed the force ran to
    hundreds of kN): the verdict is faults, never ok. With the plunge's end-cutting thrust
    on Z (docs/drilling.md) the tool breaks at t = 3.12 s, before the drives run away (they
    used to, 5 ms after a break at 3.34 s, and the contour error then left the model's
    range): the loop itself stays stable, and `stable` is the loop's verdict."""
    m = tmp_path / "soft.yaml"
    modal = "{model: modal, stiffness_n_per_m: 2.0e5, damping_n_s_per_m: 1.0, mass_kg: 0.04}"
    m.write_text(f"extends: default\naxes:\n  x:\n    compliance: {modal}\n  y:\n    compliance: {modal}\n")
    job = tmp_path / "deep.nc"
    job.write_text(SLOT.read_text().replace("G0 Z-0.3", "G0 Z-5"))
    r = _cli("simulate", str(job), "-m", str(m), "--json")
    rep = json.loads(r.stdout)
    assert r.returncode == 1 and rep["verdict"] == "faults"
    broken = [f for f in rep["faults"] if f["kind"] == "tool_broken"]
    assert len(broken) == 1 and broken[0]["line"] == 10
    assert rep["stable"] is True and not any(f["kind"] == "divergence" for f in rep["faults"])


# -- --fail-on ---------------------------------------------------------------


def _checks(expr: str) -> list[fail_on.Check]:
    return fail_on.parse(expr, report_schema.keys())


def test_fail_on_evaluates_against_the_reports_figures(slot_report: dict[str, Any]) -> None:
    ce = slot_report["max_contour_error_um"]
    z = slot_report["axes"]["z"]["peak_current_a"]
    assert fail_on.evaluate(_checks(f"max_contour_error_um>{ce + 1}"), slot_report) == []
    assert len(fail_on.evaluate(_checks(f"max_contour_error_um>{ce - 1}"), slot_report)) == 1
    assert len(fail_on.evaluate(_checks(f"max_contour_error_um>={ce}"), slot_report)) == 1
    assert fail_on.evaluate(_checks(f"max_contour_error_um<{ce}"), slot_report) == []
    # the wildcard and an explicit axis
    hits = fail_on.evaluate(_checks(f"axes.*.peak_current_a>={z}"), slot_report)
    assert hits == [f"axes.*.peak_current_a>={z}: axes.z.peak_current_a = {z}"]
    assert len(fail_on.evaluate(_checks(f"axes.z.peak_current_a>={z}"), slot_report)) == 1
    # bare names: no chatter, no saturation, no warnings on the slot
    assert fail_on.evaluate(_checks("chatter,saturation,warnings,faults,demagnetization"),
                            slot_report) == []
    assert len(fail_on.evaluate(_checks("verdict==ok"), slot_report)) == 1
    assert len(fail_on.evaluate(_checks("chatter.detected==false"), slot_report)) == 1


def test_fail_on_bare_names_fire(slot_report: dict[str, Any]) -> None:
    rep = json.loads(json.dumps(slot_report))
    rep["chatter"]["detected"] = True
    rep["chatter"]["assessed"] = True
    rep["axes"]["y"]["saturation_fraction"] = 0.02
    rep["warnings"] = ["w"]
    out = fail_on.evaluate(_checks("chatter,saturation,warnings"), rep)
    assert out == ["chatter: chatter.detected = true", "saturation: axes.y.saturation_fraction = 0.02",
                   "warnings: warnings = 1 item(s): w"]
    # On a rigid tool the vibration the monitor found is the drives' own: the gate still
    # fails (a vibration in the cut), and says what it is.
    rep["chatter"]["assessed"] = False
    assert fail_on.evaluate(_checks("chatter"), rep) == [
        "chatter: chatter.detected = true (drive vibration under the cut; tool chatter not "
        "assessed: rigid tool)"]


def test_fail_on_a_missing_figure_fails_closed(slot_report: dict[str, Any]) -> None:
    rep = dict(slot_report, chatter=None)
    out = fail_on.evaluate(_checks("chatter.vibration_amplitude_um>5"), rep)
    assert out and "no numeric value" in out[0]
    assert fail_on.evaluate(_checks("chatter"), rep) == []


@pytest.mark.parametrize(("expr", "message"), [
    ("max_contur_error_um>20", "did you mean 'max_contour_error_um'"),
    ("axes.x.peak_curent_a>3", "did you mean 'axes.*.peak_current_a'"),
    ("chatterr", "did you mean 'chatter'"),
    ("max_contour_error_um=>20", "'=>' is not an operator"),
    ("max_contour_error_um=20", "'=' is not an operator"),
    ("max_contour_error_um>abc", "needs a number"),
    ("max_contour_error_um>nan", "finite number"),
    ("max_contour_error_um>20,,chatter", "empty check"),
    ("__import__('os').system('true')", "cannot read"),
    ("", "empty expression"),
])
def test_bad_fail_on_is_one_line_and_exit_2(expr: str, message: str) -> None:
    with pytest.raises(fail_on.FailOnError):
        _checks(expr)
    r = runner.invoke(app, ["simulate", str(SLOT), "--fail-on", expr])
    assert r.exit_code == 2
    err = r.stderr if hasattr(r, "stderr") else r.output
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and message in lines[0], err


def test_fail_on_cli_prints_the_failing_checks_and_exits_1(slot_report: dict[str, Any]) -> None:
    # the default machine holds the slot within a few µm: 2 µm is a check it fails
    assert slot_report["max_contour_error_um"] > 2
    r = _cli("simulate", str(SLOT), "--fail-on", "max_contour_error_um>2,chatter,saturation")
    assert r.returncode == 1
    assert r.stderr.strip().splitlines() == [
        f"fail-on: max_contour_error_um>2: max_contour_error_um = {slot_report['max_contour_error_um']}"]
    r = _cli("simulate", str(SLOT), "--fail-on", "max_contour_error_um>50,chatter,saturation")
    assert r.returncode == 0 and r.stderr == ""


# -- --version, extras --------------------------------------------------------


def test_version() -> None:
    r = _cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"minimill {version('minimill')}"


def test_missing_extras_are_one_line_and_exit_2(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text("target: {kind: step, axis: x, distance_m: 0.001, duration_s: 0.01}\nmode: grid\n"
                    "parameters:\n  axes.x.controller.kp: [20000.0]\n")
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    r = runner.invoke(app, ["sweep", str(spec), "--scheduler", "tcp://127.0.0.1:1"])
    assert r.exit_code == 2
    assert r.output.strip() == "error: --scheduler needs the 'dask' extra: pip install 'minimill[dask]'"
    monkeypatch.setitem(sys.modules, "scipy.optimize", None)
    r = runner.invoke(app, ["tune"])
    assert r.exit_code == 2
    assert r.output.strip() == "error: minimill tune needs the 'tune' extra: pip install 'minimill[tune]'"


# -- the output folder as a unit ---------------------------------------------


def test_interrupt_while_writing_leaves_no_folder(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from minimill import plots

    def interrupted(*_a: Any, **_k: Any) -> None:
        raise KeyboardInterrupt

    # report.json and signals.npz are written by then; the plots are not.
    monkeypatch.setattr(plots, "write_job_plots", interrupted)
    out = tmp_path / "run"
    r = runner.invoke(app, ["simulate", str(SLOT), "--out", str(out)])
    assert r.exit_code == 130
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no temporary folder left beside it either


def test_an_existing_run_folder_is_replaced_whole(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "old.png").write_text("stale")
    (out / "report.json").write_text("{}")
    r = runner.invoke(app, ["simulate", str(SLOT), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert not (out / "old.png").exists()
    assert json.loads((out / "report.json").read_text())["verdict"] == "ok"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_folder_that_is_not_a_run_is_refused_untouched(tmp_path: Path) -> None:
    out = tmp_path / "src"
    out.mkdir()
    (out / "main.py").write_text("precious")
    r = runner.invoke(app, ["simulate", str(SLOT), "--out", str(out)])
    assert r.exit_code == 2
    assert "holds 'main.py'" in r.output and len(r.output.strip().splitlines()) == 1
    assert (out / "main.py").read_text() == "precious"


# -- the text table at 80 columns --------------------------------------------


@pytest.mark.parametrize("preset", ["default", "paper"])
def test_text_fits_80_columns_with_whole_headers(preset: str) -> None:
    r = _cli("simulate", str(SLOT), "--preset", preset, env={"COLUMNS": "80"})
    lines = r.stdout.splitlines()
    assert max(len(ln) for ln in lines) <= 80, "\n".join(ln for ln in lines if len(ln) > 80)
    assert "…" not in r.stdout
    header = "\n".join(lines)
    for word in ("max err", "rms err", "encoder", "err µm", "peak", "rms", "satur.", "energy"):
        assert word in header, word


def test_huge_figures_keep_the_table_in_80_columns(slot_report: dict[str, Any]) -> None:
    from rich.console import Console

    from minimill.report import render_text

    rep = json.loads(json.dumps(slot_report))
    for a in "xyz":
        for k in rep["axes"][a]:
            if k != "demagnetization_exceeded":
                rep["axes"][a][k] = -1.234567e12
    console = Console(width=80, record=True, color_system=None)
    render_text(rep, console)
    text = console.export_text()
    assert max(len(ln) for ln in text.splitlines()) <= 80
    assert "-1.2e+12" in text and "…" not in text


# -- the report schema ---------------------------------------------------------


def test_schema_keys_are_the_reports_keys(slot_report: dict[str, Any]) -> None:
    """Every key build_report writes is in the schema (so --fail-on can name it), and
    every schema key is in a real report. A new report key goes into report_schema.SCHEMA.
    (``chatter.advice`` is written by ``JobResult.advise_chatter``, not by build_report: its
    keys are held to a chattering job's advised report in
    tests/test_simulate_chatter_advice.py, with :func:`flat_keys`.)"""
    advice = {k for k in report_schema.keys() if k.startswith("chatter.advice.")}
    assert advice
    assert flat_keys(slot_report) == set(report_schema.keys()) - advice
    report_schema.check(slot_report)


def flat_keys(d: Any, prefix: str = "") -> set[str]:
    """A report's dotted key paths as `report_schema.keys` names them (``axes.*.KEY``)."""
    out: set[str] = set()
    for k, v in d.items():
        p = f"{prefix}{k}"
        if prefix == "axes.":
            p = "axes.*"
        if isinstance(v, dict):
            out |= flat_keys(v, p + ".")
        else:
            out.add(p)
    return out


def test_a_short_saturation_is_given_as_its_time_never_zero_percent() -> None:
    """One 200 µs tick of saturation in a 10 s job is 0.002 % of it: the warning names the
    time and "<0.01 %", never "0.00 %" nor "2e-03 %"."""
    from minimill.report import _share

    assert _share(2e-4 / 10.0, 10.0) == "0.2 ms (<0.01 % of the time)"
    assert _share(0.0024, 29.68) == "71.2 ms (0.24 % of the time)"
    assert _share(0.5, 30.0) == "15 s (50 % of the time)"
    assert _share(0.01, None) == "1 % of the time"
    # no scientific notation, whatever the share or the length of the job
    assert _share(1.0, 3600.0) == "3600 s (100 % of the time)"
    assert _share(0.997, 100.0) == "99.7 s (99.7 % of the time)"
    assert _share(2e-4 / 3600.0, 3600.0) == "0.2 ms (<0.01 % of the time)"


def test_a_few_ticks_of_saturation_read_below_a_hundredth_of_a_percent(
        slot_report: dict[str, Any]) -> None:
    """The per-axis table's "satur. %" of one tick in 10 s (0.002 %) is "<0.01", not the
    "0.00" of an axis that never saturated, beside the warning that names its time."""
    from rich.console import Console

    from minimill.report import render_text

    rep = json.loads(json.dumps(slot_report))
    rep["axes"]["x"]["saturation_fraction"] = 2e-5
    rep["axes"]["y"]["saturation_fraction"] = 0.0
    rep["axes"]["z"]["saturation_fraction"] = 0.0123
    console = Console(width=80, record=True, color_system=None)
    render_text(rep, console)
    rows = {ln.split()[0]: ln.split() for ln in console.export_text().splitlines()
            if ln[:1] in "XYZ" and len(ln.split()) == 9}
    assert rows["X"][7] == "<0.01" and rows["Y"][7] == "0.00" and rows["Z"][7] == "1.23"


@pytest.mark.parametrize("stable, words", [(True, "(servo loops stable)"),
                                           (False, "(servo loops NOT stable)")])
def test_the_summary_names_whose_stability_it_states(slot_report: dict[str, Any], stable: bool,
                                                     words: str) -> None:
    """The bracket after the verdict is the report key ``stable``: the servo loops'. Beside a
    chatter warning a bare "(stable)" read as a verdict on the cut, so the text names the
    loops (and the HTML summary the same)."""
    from rich.console import Console

    from minimill.report import render_text
    from minimill.report_html import _summary_html

    rep = json.loads(json.dumps(slot_report))
    rep["stable"] = stable
    rep["chatter"] = {**(rep.get("chatter") or {}), "detected": True}
    console = Console(width=200, record=True, color_system=None)
    render_text(rep, console)
    first = console.export_text().splitlines()[0]
    assert words in first and "(stable)" not in first
    assert words in _summary_html(rep)


def test_a_model_range_fault_does_not_call_the_servo_loops_unstable(
        slot_report: dict[str, Any]) -> None:
    """A figure past the model's range sets ``stable`` false (no stability is claimed over
    it), but the loops did not diverge: the bracket says the stability is not judged, and
    only a divergence or a hard stop says the loops are NOT stable."""
    from rich.console import Console

    from minimill.report import render_text

    rep = json.loads(json.dumps(slot_report))
    rep["stable"] = False
    rep["faults"] = [{"kind": "model_range", "axis": None, "time_s": 1.0, "line": 7,
                      "message": "model left its valid range"}]
    console = Console(width=200, record=True, color_system=None)
    render_text(rep, console)
    first = console.export_text().splitlines()[0]
    assert "(servo loops not judged: model out of its range)" in first, first
    rep["faults"].append({"kind": "divergence", "axis": 0, "time_s": 1.0, "line": 7,
                          "message": "diverged"})
    console = Console(width=200, record=True, color_system=None)
    render_text(rep, console)
    assert "(servo loops NOT stable)" in console.export_text().splitlines()[0]


def test_no_chatter_is_withdrawn_where_a_figure_left_the_model(tmp_path: Path) -> None:
    """A quiet slot (many monitor windows, none flagged) and then a crash 15 mm deep into the
    stock's side at 1.4 mm a tooth: the lateral force passes the rupture load of a solid
    carbide rod of the tool's diameter (σ π D³ / 32 L = 7.1 kN), so the cut left the force law
    the monitor's vibration comes from. The report must not say "no chatter" over it: the
    summary says chatter was not judged, and no operation or line says "no"."""
    from rich.console import Console

    from minimill import run_job
    from minimill.report import NOT_JUDGED, render_text

    p = tmp_path / "quiet_then_crash.nc"
    p.write_text("G21 G90 G54\nS23400 M3\nG0 X-5 Y25 Z2\nG1 Z-0.3 F300\nG1 X40 F900\nG0 Z5\n"
                 "S1600\nG0 X20 Y-5\nG0 Z-15\nG1 Y10 F4500\nG4 P0.5\nM2\n")
    res = run_job(p, Machine.default())
    rep = res.report
    ceiling = 5e9 * math.pi * 0.006**3 / (32 * 0.015)
    assert max(rep["cutting"]["peak_force_n"]["x"], rep["cutting"]["peak_force_n"]["y"]) > ceiling
    assert "model_range" in [f["kind"] for f in rep["faults"]]
    ch = rep["chatter"]
    assert ch["windows"] >= 10 and not ch["detected"]
    assert ch["note"].startswith(f"{NOT_JUDGED}: model out of its range")
    assert all(op["chatter"] is None for op in rep["cutting"]["operations"])
    assert all(r["chatter"] is None for r in res.lines.rows)
    console = Console(width=200, record=True, color_system=None)
    render_text(rep, console)
    text = console.export_text()
    assert "chatter not judged (model out of its range)" in text and "no chatter" not in text
