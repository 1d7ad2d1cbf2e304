"""Bad machine files on the command line: `minimill simulate JOB --machine bad.yaml`
exits 2 with one line on stderr that names the file and the key path, never a
traceback. One case per class of mistake (tests/test_config.py checks the
library's ConfigError for the same classes; this checks what the user sees).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from minimill import Machine

PROGRAM = "G21 G90\nG0 X5 Y5\nG1 X10 F600\nM2\n"


def _complete_without(path: list[str]) -> str:
    cfg = Machine.default().to_dict()
    node = cfg
    for key in path[:-1]:
        node = node[key]
    del node[path[-1]]
    return yaml.safe_dump(cfg)


CASES = {
    "unknown key": ("extends: default\naxes:\n  y:\n    sled: {mas_kg: 3}\n",
                    "axes.y.sled.mas_kg", "did you mean 'mass_kg'"),
    "unknown section": ("extends: default\nservos: {rate_hz: 1000}\n", "servos",
                        "did you mean 'servo'"),
    "missing key": (_complete_without(["axes", "z", "coupling", "damping_nm_s_per_rad"]),
                    "axes.z.coupling.damping_nm_s_per_rad", "missing"),
    "missing section": (_complete_without(["recording"]), "recording", "missing"),
    # A partial file without `extends:` (the first machine file a user writes): the error
    # says how to make it partial, not only what is missing.
    "partial without extends": ("stock: from_program\ntools:\n  4: {diameter_m: 0.002}\n",
                                "servo", "start it with `extends: default`"),
    "wrong type": ("extends: default\naxes:\n  x:\n    motor: {inductance_h: fast}\n",
                   "axes.x.motor.inductance_h", "must be a number"),
    "not a mapping": ("extends: default\naxes:\n  x:\n    sled: 3\n", "axes.x.sled", "mapping"),
    "NaN": ("extends: default\naxes:\n  x:\n    motor: {resistance_ohm: .nan}\n",
            "axes.x.motor.resistance_ohm", "finite"),
    "inf": ("extends: default\naxes:\n  x:\n    controller: {kp: .inf}\n",
            "axes.x.controller.kp", "finite"),
    "negative mass": ("extends: default\naxes:\n  y:\n    sled: {mass_kg: -3}\n",
                      "axes.y.sled.mass_kg", "must be > 0"),
    "negative kd": ("extends: default\naxes:\n  x:\n    controller: {kd: -5}\n",
                    "axes.x.controller.kd", ">= 0"),
    "home outside travel": ("extends: default\naxes:\n  x:\n    sled: {home_m: 0.5}\n",
                            "axes.x.sled.home_m", "limits"),
    # Values that passed the checks once and then crashed deep inside (tracebacks):
    "seed beyond 64 bits": ("extends: default\nsimulation: {seed: 1180591620717411303424}\n",
                            "simulation.seed", "must be in"),
    "absurd servo rate": ("extends: default\nservo: {rate_hz: 1.0e+300}\n", "servo.rate_hz",
                          "must be in"),
    "tiny servo rate": ("extends: default\nservo: {rate_hz: 1.0e-300}\n", "servo.rate_hz",
                        "must be in"),
    "tiny arc tolerance": ("extends: default\nplanner: {arc_tolerance_m: 1.0e-300}\n",
                           "planner.arc_tolerance_m", "must be in"),
}


@pytest.fixture(scope="module")
def job(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("cfg") / "job.nc"
    p.write_text(PROGRAM)
    return p


def simulate(job: Path, machine: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "minimill", "simulate", str(job), "--machine",
                           str(machine)], capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_machine_file_exits_2_naming_the_key_path(tmp_path: Path, job: Path, case: str) -> None:
    text, path, words = CASES[case]
    machine = tmp_path / "bad.yaml"
    machine.write_text(text)
    r = simulate(job, machine)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert str(machine) in lines[0] and f"{path}:" in lines[0] and words in lines[0]
    assert r.stdout == ""


@pytest.mark.parametrize(("content", "words"), [
    (b"servo: {rate_hz: 1000\n", "line"),  # YAML syntax: line and column
    (b"\xff\xfe: 1\n", "UTF-8"),
    (b"", "empty"),
    (b"[1, 2]\n", "mapping"),
])
def test_unreadable_machine_file_exits_2(tmp_path: Path, job: Path, content: bytes,
                                         words: str) -> None:
    machine = tmp_path / "bad.yaml"
    machine.write_bytes(content)
    r = simulate(job, machine)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and words in r.stderr, r.stderr
