"""`minimill bode` on an unstable axis prints no margin and no bandwidth as if it meant
something: the margins of an unstable loop, and of every loop closed around it, are those of
a system that has no stable operating point (the PID at kp 1e6 read −47 deg / +20 dB, its
bandwidth 127 Hz, beside "UNSTABLE"). The loops inside the unstable one keep theirs. The
reference for "unstable" is the linear model's closed-loop pole outside the unit circle
(`minimill.linear.bode`'s ``unstable_loop``), not the text."""

from __future__ import annotations

import re
from pathlib import Path

from typer.testing import CliRunner

from minimill import Machine
from minimill.cli import app
from minimill.linear import bode

NUMBER_MARGIN = re.compile(r"(phase|gain) margin[: ]+-?\d")


def run(tmp_path: Path, yaml: str, axis: str) -> str:
    path = tmp_path / "m.yaml"
    path.write_text(yaml)
    res = CliRunner().invoke(app, ["bode", "--axis", axis, "-m", str(path)])
    assert res.exit_code == 0, res.output
    return res.output


def test_an_unstable_pid_prints_no_margin_and_no_bandwidth(tmp_path: Path) -> None:
    machine = Machine.preset("pid").with_values({"axes.x.controller.kp": 1e6})
    info = bode(machine, "x").info
    assert not info["stable"] and info["unstable_loop"]["pole_abs"] > 1.0
    out = run(tmp_path, "extends: pid\naxes:\n  x:\n    controller:\n      kp: 1000000.0\n", "x")
    assert "UNSTABLE" in out
    assert not NUMBER_MARGIN.search(out), out
    assert "bandwidth:" not in out


def test_a_cascade_s_loops_around_the_unstable_one_are_not_judged(tmp_path: Path) -> None:
    machine = Machine.default().with_values({"axes.z.controller.kv": 5.0})
    info = bode(machine, "z").info
    assert not info["stable"] and info["unstable_loop"]["loop"] == "velocity"
    out = run(tmp_path, "extends: default\naxes:\n  z:\n    controller:\n      kv: 5.0\n", "z")
    lines = {ln.split(":")[0].strip(): ln for ln in out.splitlines() if " loop:" in ln}
    # inside the unstable velocity loop: the current loop's margins stand
    assert re.search(r"phase margin \d", lines["current loop"])
    assert "UNSTABLE" in lines["velocity loop"]
    for outer in ("position loop", "actuator loop"):
        assert "not judged" in lines[outer] and not NUMBER_MARGIN.search(lines[outer])
    assert "bandwidth:" not in out


def test_a_stable_axis_prints_its_margins(tmp_path: Path) -> None:
    assert bode(Machine.default(), "z").info["stable"]
    out = run(tmp_path, "extends: default\n", "z")
    assert len(NUMBER_MARGIN.findall(out)) >= 4 and "bandwidth:" in out
