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


#: Carbide's transverse rupture strength and the safety factor (tool.*, the default's).
SIGMA, SAFETY = 3.0e9, 2.0


def _strength_n(d_m: float, stick_out_m: float) -> float:
    return math.pi * (0.8 * d_m) ** 3 * SIGMA / (32 * stick_out_m * SAFETY)


def test_a_table_tool_of_another_diameter_is_said_to_cut_at_the_machine_tools_stick_out():
    """The trial's Ø0.2 mm engraver from a .tbl: simulated at the Ø6 mm tool's 20 mm, it
    survives π·0.16³·3000/(32·20·2) = 0.0302 N, has 3EI/L³ = 7.24e-6 N/µm and, its mode the
    default tool's scaled as a beam, bends at f ∝ D/L²: 1/30 of the Ø6 mm tool's
    √(k/m)/2π (k = 3EI/L³, m = (33/140)ρAL, ρ = 14.5 g/cm³). The warning says so with
    significant digits (the fault's "0 N" is the core's, crates/)."""
    from minimill.config import Machine
    from minimill.cutters import warnings
    from minimill.gcode import parse_gcode
    from minimill.program import Tool

    prog = parse_gcode("G21 G90\nT1 M6\nS10000 M3\nG0 X5 Y5 Z1\nG1 Z-0.1 F50\nG1 X10\nM5\nM2\n",
                       tool_table={1: Tool(1, diameter_mm=0.2)})
    found = [w for w in warnings(prog, Machine.default()) if w.startswith("T1 (Ø0.2 mm)")]
    assert len(found) == 1, warnings(prog, Machine.default())
    w = found[0]
    assert "machine tool's 20 mm stick-out" in w and "tool.stick_out_m" in w
    f = float(re.search(r"survives ([0-9.e+-]+) N", w).group(1))
    assert math.isclose(f, _strength_n(0.2e-3, 0.020), rel_tol=2e-3) and f == 0.0302
    k = float(re.search(r"has ([0-9.e+-]+) N/µm", w).group(1))
    assert math.isclose(k * 1e6, _beam_k(0.2e-3, 0.020), rel_tol=2e-3)
    khz = float(re.search(r"at ([0-9.e+-]+) kHz", w).group(1))
    d6 = 0.8 * 6e-3
    f6 = math.sqrt(_beam_k(6e-3, 0.020) / (33 / 140 * 14.5e3 * math.pi * d6 ** 2 / 4 * 0.020))
    assert math.isclose(khz * 1e3, f6 / (2 * math.pi) / 30, rel_tol=5e-3), (khz, w)
    assert "set tool.diameter_m: 0.0002" in w


def test_config_check_warns_of_the_machine_files_table_tools(tmp_path):
    """A machine file's tools: entry of Ø1 mm: `config --check` gives the same warning, the
    strength at 20 mm π·0.8³·3000/(32·20·2) = 3.77 N; a Ø6 mm entry (the machine tool's
    diameter) gets none. Warnings exit 0."""
    code, out, err = _check(tmp_path, "extends: default\ntools:\n  1: {diameter_m: 0.001, "
                                      "teeth: 2, flute_length_m: 0.003}\n  2: {diameter_m: 0.006, "
                                      "teeth: 3, flute_length_m: 0.015}\n")
    assert code == 0, err
    assert "1 warning" in out and "T2" not in err
    f = float(re.search(r"T1 \(Ø1 mm\).* survives ([0-9.e+-]+) N", err).group(1))
    assert math.isclose(f, _strength_n(1e-3, 0.020), rel_tol=2e-3), err
