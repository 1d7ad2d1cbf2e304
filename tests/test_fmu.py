"""The FMU (`minimill fmu`) run by FMPy — an independent FMI importer — against
minimill's own `step_response` and `open_loop`, a scipy ZOH discretization of
the linear model, and FMPy's validation of the model description."""

from __future__ import annotations

import zipfile
from pathlib import Path

import minimill as mm
import numpy as np
import pytest
from minimill.fmu import FmuError, export_fmu

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

# The seed's drive with the tuned PID and viscous friction only: the exact-ZOH test below needs a
# linear plant, which the default machine's dry friction is not.
MACHINE = mm.Machine.preset("pid")
TS = 1.0 / MACHINE.servo_rate_hz
HOME = {a: h / 1000.0 for a, h in zip("xyz", MACHINE.home_mm, strict=True)}


def rel_close(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-9) -> None:
    """Agreement to `rtol` of the signal's scale (its largest magnitude)."""
    scale = float(np.max(np.abs(expected)))
    assert scale > 0
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("fmu")
    out = {}
    for name, kw in {
        "closed3": dict(axes=("x",), loop="closed", fmi_version=3),
        "open3": dict(axes=("x",), loop="open", fmi_version=3),
        "machine3": dict(axes=("x", "y", "z"), loop="closed", fmi_version=3),
        "closed2": dict(axes=("x",), loop="closed", fmi_version=2),
        "open2": dict(axes=("x",), loop="open", fmi_version=2),
    }.items():
        out[name] = export_fmu(MACHINE, d / f"{name}.fmu", **kw).path
    return out


@pytest.mark.parametrize("name", ["closed3", "open3", "machine3", "closed2", "open2"])
def test_fmpy_validates_the_model_description(fmus: dict[str, Path], name: str) -> None:
    assert validate_fmu(str(fmus[name])) == []
    md = read_model_description(str(fmus[name]))
    assert md.fmiVersion == ("2.0" if name.endswith("2") else "3.0")
    assert md.coSimulation is not None and md.coSimulation.modelIdentifier == "minimill"
    platform = "linux64" if name.endswith("2") else "x86_64-linux"
    assert f"binaries/{platform}/minimill.so" in zipfile.ZipFile(fmus[name]).namelist()


def test_parameters_carry_the_machine_files_values(fmus: dict[str, Path]) -> None:
    md = read_model_description(str(fmus["closed3"]))
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    ax = MACHINE.axis_dict("x")
    for sec in ("motor", "coupling", "screw", "sled"):
        for key, value in ax[sec].items():
            assert float(start[f"x.{sec}.{key}"]) == float(value), f"{sec}.{key}"
    assert float(start["x.controller.kp"]) == ax["controller"]["kp"]
    assert float(start["servo_rate_hz"]) == MACHINE.servo_rate_hz
    assert float(start["x.initial_position_m"]) == HOME["x"]


@pytest.mark.parametrize("name", ["closed3", "closed2"])
def test_closed_loop_matches_step_response(fmus: dict[str, Path], name: str) -> None:
    d, dur = 1e-3, 0.12
    s = mm.step_response(MACHINE, "x", d, dur)
    r = simulate_fmu(str(fmus[name]), stop_time=dur, output_interval=TS,
                     start_values={"x.position_ref": HOME["x"] + d},
                     output=["x.position", "x.current", "x.velocity", "x.voltage", "x.encoder_counts"])
    assert len(r) == len(s.t)
    np.testing.assert_allclose(r["time"], s.t, rtol=0, atol=1e-12)
    rel_close(r["x.position"] - HOME["x"], s.position)
    rel_close(r["x.current"], s.current)
    # The FMU's voltage output at t_k is the voltage applied over [t_k-1, t_k].
    rel_close(r["x.voltage"][1:], s.voltage[:-1])
    # Noiseless encoder (the default machine): the count is the controller's reading.
    res = MACHINE.axis_dict("x")["screw"]["lead_m"] / MACHINE.axis_dict("x")["encoder"]["counts_per_rev"]
    np.testing.assert_array_equal(r["x.encoder_counts"], np.round((s.position_encoder + HOME["x"]) / res))


def test_communication_step_of_several_servo_periods(fmus: dict[str, Path]) -> None:
    """A step of n·Ts runs n ticks with the inputs held: the same samples, every n-th."""
    d, dur, n = 2e-3, 0.1, 10
    s = mm.step_response(MACHINE, "x", d, dur)
    r = simulate_fmu(str(fmus["closed3"]), stop_time=dur, output_interval=n * TS,
                     start_values={"x.position_ref": HOME["x"] + d}, output=["x.position", "x.current"])
    rel_close(r["x.position"] - HOME["x"], s.position[::n])
    rel_close(r["x.current"], s.current[::n])


def test_step_that_is_not_a_servo_multiple_is_refused(fmus: dict[str, Path]) -> None:
    with pytest.raises(Exception, match="fmi3DoStep"):
        simulate_fmu(str(fmus["closed3"]), stop_time=0.01, output_interval=1.5 * TS,
                     start_values={"x.position_ref": HOME["x"] + 1e-3}, logger=lambda *a: None)


@pytest.mark.parametrize("name", ["open3", "open2"])
def test_open_loop_matches_open_loop(fmus: dict[str, Path], name: str) -> None:
    """Constant inputs: the FMU's held inputs are open_loop's piecewise-linear ones."""
    dur, volts, force = 0.08, 12.0, 30.0
    t = np.arange(round(dur / TS) + 1) * TS
    o = mm.open_loop(MACHINE, "x", t, volts, force)
    r = simulate_fmu(str(fmus[name]), stop_time=dur, output_interval=TS,
                     start_values={"x.voltage": volts, "x.force": force, "x.initial_position_m": 0.0},
                     output=["x.position", "x.velocity", "x.current", "x.encoder_counts"])
    assert len(r) == len(t)
    rel_close(r["x.position"], o.position)
    rel_close(r["x.velocity"], o.velocity)
    rel_close(r["x.current"], o.current)
    counts = MACHINE.axis_dict("x")["encoder"]["counts_per_rev"]
    np.testing.assert_array_equal(r["x.encoder_counts"], np.floor(o.theta_m * counts / (2 * np.pi)))


def _drive(path: Path, inputs: dict[str, np.ndarray], outputs: list[str], h: float,
           start: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    """Run an FMI 3 FMU by hand: inputs[k] set before the step from t_k."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy.extract(str(path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="minimill", instanceName="t")
    fmu.instantiate()
    fmu.enterInitializationMode()
    for k, v in (start or {}).items():
        fmu.setFloat64([vr[k]], [v])
    fmu.exitInitializationMode()
    n = len(next(iter(inputs.values())))
    rec = {o: np.empty(n + 1) for o in outputs}
    for k in range(n + 1):
        for o in outputs:
            rec[o][k] = fmu.getFloat64([vr[o]])[0]
        if k < n:
            for name, values in inputs.items():
                fmu.setFloat64([vr[name]], [float(values[k])])
            fmu.doStep(k * h, h)
    fmu.terminate()
    fmu.freeInstance()
    return rec


def test_open_loop_staircase_is_the_exact_zoh_map(fmus: dict[str, Path]) -> None:
    """Inputs changing every step: the FMU's state is the exact ZOH discretization,
    here scipy's matrix exponential of the linear model (A, B with inputs [V, Ft])."""
    from scipy.signal import cont2discrete

    A, B, C, D = mm.linear_model(MACHINE, "x")
    h, n = 5e-4, 300
    k = np.arange(n)
    volts = 18.0 * np.sin(2 * np.pi * 7.0 * k * h) + 3.0 * np.sign(np.sin(2 * np.pi * 31.0 * k * h))
    force = 40.0 * np.cos(2 * np.pi * 5.0 * k * h)
    Ad, Bd, *_ = cont2discrete((A, B, C, D), h, method="zoh")
    x = np.zeros(A.shape[0])
    current, speed = [0.0], [0.0]
    for j in range(n):
        x = Ad @ x + Bd @ np.array([volts[j], force[j]])
        current.append(x[0])
        speed.append(x[2])
    rec = _drive(fmus["open3"], {"x.voltage": volts, "x.force": force}, ["x.current"], h,
                 start={"x.initial_position_m": 0.0})
    assert A.shape[0] >= 3  # [i, θm, ωm, ...]: the current is state 0
    rel_close(rec["x.current"], np.array(current), rtol=1e-9)


def test_machine_fmu_runs_three_controlled_axes(fmus: dict[str, Path]) -> None:
    d, dur = {"x": 1e-3, "y": -2e-3, "z": -1e-3}, 0.08
    start = {f"{a}.position_ref": HOME[a] + d[a] for a in "xyz"}
    outs = [f"{a}.{s}" for a in "xyz" for s in ("position", "current")]
    r = simulate_fmu(str(fmus["machine3"]), stop_time=dur, output_interval=TS, start_values=start, output=outs)
    md = read_model_description(str(fmus["machine3"]))
    inputs = sorted(v.name for v in md.modelVariables if v.causality == "input")
    assert inputs == sorted(f"{a}.{s}" for a in "xyz"
                            for s in ("position_ref", "velocity_ref", "acceleration_ref", "force"))
    for a in "xyz":
        s = mm.step_response(MACHINE, a, d[a], dur)
        rel_close(r[f"{a}.position"] - HOME[a], s.position)
        rel_close(r[f"{a}.current"], s.current)


def test_bad_parameter_is_refused_at_initialization(fmus: dict[str, Path]) -> None:
    msgs: list[str] = []
    with pytest.raises(Exception, match=r"fmi3(Enter|Exit)InitializationMode"):
        simulate_fmu(str(fmus["closed3"]), stop_time=0.01, output_interval=TS,
                     start_values={"x.sled.mass_kg": -3.0},
                     logger=lambda *a: msgs.append(a[-1].decode() if isinstance(a[-1], bytes) else str(a[-1])))
    assert any("x.sled.mass_kg: must be > 0, got -3" in m for m in msgs), msgs


def test_altered_resources_are_refused(fmus: dict[str, Path], tmp_path: Path) -> None:
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(fmus["closed3"]) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/minimill.txt":
                data = data.replace(b"x.sled.mass_kg 8.0", b"x.sled.mass_kg 9.0")
            dst.writestr(item, data)
    with pytest.raises(Exception, match="instantiate"):
        simulate_fmu(str(bad), stop_time=0.01, output_interval=TS, logger=lambda *a: None)


def test_export_arguments() -> None:
    with pytest.raises(FmuError, match="axis"):
        export_fmu(MACHINE, "/tmp/never.fmu", axes=("w",))
    with pytest.raises(FmuError, match="loop"):
        export_fmu(MACHINE, "/tmp/never.fmu", loop="half")
    with pytest.raises(FmuError, match="fmi-version"):
        export_fmu(MACHINE, "/tmp/never.fmu", fmi_version=1)


@pytest.mark.parametrize("args", [
    ["--axis", "x", "--machine-axes"],
    ["--axis", "w"],
    ["--loop", "half"],
    ["--fmi-version", "1"],
])
def test_cli_bad_arguments_exit_2_with_one_line(tmp_path: Path, args: list[str]) -> None:
    from minimill.cli import app
    from typer.testing import CliRunner

    out = tmp_path / "a.fmu"
    r = CliRunner().invoke(app, ["fmu", *args, "--out", str(out)])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), r.output
    assert not out.exists()


def test_cli_writes_the_fmu(tmp_path: Path) -> None:
    from minimill.cli import app
    from typer.testing import CliRunner

    out = tmp_path / "axis_y.fmu"
    r = CliRunner().invoke(app, ["fmu", "--axis", "y", "--loop", "open", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert validate_fmu(str(out)) == []
    names = {v.name for v in read_model_description(str(out)).modelVariables}
    assert {"y.voltage", "y.force", "y.position", "y.encoder_counts"} <= names
    assert [p.name for p in tmp_path.iterdir()] == ["axis_y.fmu"]  # no temporary left behind
