"""What a machine file's tools imply before any program runs (trial s24 F4, F5).

Checked against the beam's closed forms, worked here by hand from the machine file's own
numbers: the tip stiffness of a clamped–free end mill k = 3EI/L³, I = π(0.8D)⁴/64 (Kops & Vo's
fluted section), and its strength π(0.8D)³σ/(32 L S), so ∝ D³/L.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from minimill.cli import app
from typer.testing import CliRunner

#: Carbide's Young's modulus, the default tool's (tool.youngs_modulus_pa).
E_CARBIDE = 600e9


def _beam_k(d_m: float, stick_out_m: float, e_pa: float = E_CARBIDE) -> float:
    d = 0.8 * d_m
    return 3 * e_pa * (math.pi * d ** 4 / 64) / stick_out_m ** 3


def _check(tmp_path: Path, text: str) -> tuple[int, str, str]:
    p = tmp_path / "m.yaml"
    p.write_text(text)
    r = CliRunner().invoke(app, ["config", "--check", str(p)])
    return r.exit_code, r.stdout, r.stderr


def test_config_check_warns_of_the_default_tools_bending_mode(tmp_path):
    """A 1/8" tool at 18 mm with the default (Ø6 mm at 20 mm) mode: `simulate` warns, and
    `config --check` -- where a new machine is validated -- says the same, with the beam's
    stiffness to set. A warning, not a failure: the check exits 0 (1 is an unstable loop)."""
    code, out, err = _check(tmp_path, "extends: default\ntool:\n  diameter_m: 0.003175\n"
                                      "  flute_length_m: 0.012\n  stick_out_m: 0.018\n")
    assert code == 0, err
    assert "ok (" in out and "1 warning" in out
    assert "warning: the tool's bending mode" in err and "is still the default tool's" in err
    assert "axes.x.compliance and axes.y.compliance" in err
    k = float(re.search(r"set stiffness_n_per_m: ([0-9.e+]+)", err).group(1))
    assert math.isclose(k, _beam_k(0.003175, 0.018), rel_tol=1e-3), (k, err)
    assert math.isclose(k, 6.306e5, rel_tol=1e-3)  # 3·600e9·π·0.00254⁴/64/0.018³


def test_config_check_is_quiet_for_a_tool_with_its_own_mode(tmp_path):
    """The same tool with its bending mode given (a tap test's, here the beam's): ok, no
    warning; and the default machine itself is ok."""
    k = _beam_k(0.003175, 0.018)
    code, out, err = _check(tmp_path, (
        "extends: default\ntool:\n  diameter_m: 0.003175\n  flute_length_m: 0.012\n"
        "  stick_out_m: 0.018\naxes:\n  '*':\n    compliance:\n"
        f"      stiffness_n_per_m: {k:.6g}\n      mass_kg: 0.0003117\n"
        "      damping_n_s_per_m: 0.5608\n"))
    assert code == 0 and "warning" not in err and "warning" not in out, (out, err)
    code, out, err = _check(tmp_path, "extends: default\n")
    assert code == 0 and "warning" not in out + err, (out, err)
