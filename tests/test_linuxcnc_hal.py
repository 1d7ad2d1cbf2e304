"""`minimill config --from-linuxcnc` reads the gains a configuration's HAL files set.

Each INI + HAL pair is written here in the layouts of LinuxCNC's samples (hm2-servo's
`net ... joint.0.motor-pos-cmd => pid.0.command`, etch-servo's signal split over two `net`
lines, `loadrt pid names=pid.x,...`, the 2.7 `axis.0.motor-pos-cmd`), and every converted
gain is computed by hand from the HAL's own number with docs/linuxcnc.md's
kp = P·V_s/(|OUTPUT_SCALE|·u) (V_s = the default machine's 24 V, u = 25.4 mm or 1 mm).
halcmd's syntax (comments from `#`, `\\` continuations, `[SECTION]KEY` and `[SECTION](KEY)`
substitution, the last setp being the running value) is LinuxCNC's halcmd(1) and
src/hal/utils/halcmd.c.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import pytest
import yaml
from minimill.cli import app
from minimill.config import Machine
from minimill.linuxcnc_ini import Imported, IniError, imported_machine, read_ini
from test_linuxcnc_ini import INCH, SAMPLES, _hm2, _line_of, _write
from typer.testing import CliRunner

runner = CliRunner()
V_S = 24.0  # the default machine's supply


def _hal(tmp_path: Path, text: str, name: str = "first.hal") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def _import(tmp_path: Path, ini_text: str | None = None) -> tuple[Machine, Imported, Path]:
    ini = _write(tmp_path, ini_text if ini_text is not None else _hm2())
    m, imp = imported_machine(ini, Machine.default())
    return m, imp, ini


#: hm2-servo's wiring (LinuxCNC 2.8+), the gains left to the INI.
HM2_NETS = textwrap.dedent("""\
    loadrt pid num_chan=3
    net x-pos-cmd joint.0.motor-pos-cmd => pid.0.command
    net y-pos-cmd joint.1.motor-pos-cmd => pid.1.command
    net z-pos-cmd joint.2.motor-pos-cmd => pid.2.command
    net x-output pid.0.output => hm2_5i25.0.pwmgen.00.value
    net y-output pid.1.output => hm2_5i25.0.pwmgen.01.value
    """)


def test_a_literal_setp_replaces_the_ini_key_and_names_its_hal_line(tmp_path: Path) -> None:
    """`setp pid.x.Pgain 150` on pid instances named by `names=`, X's command signal split
    over two `net` lines: the running machine's P is 150, not the INI's 100: kp =
    150·24/(1·0.0254) = 141 732.28 V/m; Y, set through [JOINT_1]P, keeps 100: 94 488.19."""
    hal = _hal(tmp_path, """\
        loadrt pid names=pid.x,pid.y,pid.z
        net xpos-cmd joint.0.motor-pos-cmd
        net xpos-cmd => pid.x.command
        net ypos-cmd joint.1.motor-pos-cmd => pid.y.command
        net zpos-cmd <= joint.2.motor-pos-cmd
        net zpos-cmd => pid.z.command
        setp pid.x.Pgain 150
        setp pid.y.Pgain [JOINT_1]P
        setp pid.z.Igain 2.5
        """)
    m, imp, ini = _import(tmp_path)
    assert m.axis_dict("x")["controller"]["kp"] == pytest.approx(150 * V_S / INCH, rel=1e-8)
    assert m.axis_dict("x")["controller"]["kp"] == pytest.approx(141732.28, rel=1e-7)
    assert m.axis_dict("y")["controller"]["kp"] == pytest.approx(100 * V_S / INCH, rel=1e-8)
    # Z's I from the HAL (2.5 per inch·s), its P still the INI's 100
    assert m.axis_dict("z")["controller"]["ki"] == pytest.approx(2.5 * V_S / INCH, rel=1e-8)
    assert m.axis_dict("z")["controller"]["kp"] == pytest.approx(100 * V_S / INCH, rel=1e-8)
    p_line = _line_of(ini, "P =", after="[JOINT_0]")
    x_src = imp.sources["axes.x.controller.kp"]
    assert x_src.startswith(f"pid.x.Pgain = 150 (first.hal line 7, replacing [JOINT_0]P = 100.0 "
                            f"(line {p_line}))")
    # the note names both lines
    note = next(n for n in imp.notes if "pid.x.Pgain" in n)
    assert note.startswith(f"{hal}:7: setp pid.x.Pgain 150 replaces [JOINT_0]P = 100.0 "
                           f"({ini}:{p_line})")
    # the substitution is the INI's value, its comment naming the HAL line that reads it
    y_line = _line_of(ini, "P =", after="[JOINT_1]")
    assert imp.sources["axes.y.controller.kp"].startswith(
        f"[JOINT_1]P = 100 (line {y_line}, read by first.hal line 8 as pid.y.Pgain)")


def test_the_printed_file_carries_the_hal_lines(tmp_path: Path) -> None:
    """The command's output: the kp comment names first.hal's line, the header the note."""
    _hal(tmp_path, HM2_NETS + "setp pid.0.Pgain 40\n")
    ini = _write(tmp_path, _hm2())
    r = runner.invoke(app, ["config", "--from-linuxcnc", str(ini)])
    assert r.exit_code in (0, 1), r.output
    kp = next(t for t in r.stdout.splitlines() if t.strip().startswith("kp:")
              and "pid.0.Pgain" in t)
    assert yaml.safe_load(kp)["kp"] == pytest.approx(40 * V_S / INCH, rel=1e-8)
    assert "pid.0.Pgain = 40 (first.hal line 7, replacing [JOINT_0]P = 100.0 (line" in kp
    assert f"# note: {tmp_path / 'first.hal'}:7: setp pid.0.Pgain 40 replaces" in r.stdout


def test_a_substitution_of_another_key_is_that_keys_value(tmp_path: Path) -> None:
    """demo_mazak's `setp pid.0.Pgain [JOINT_0]PGAIN`: the running P is PGAIN (250), which
    the INI reader alone would not see; `[JOINT_0](FF1)` is halcmd's parenthesised form."""
    _hal(tmp_path, HM2_NETS + "setp pid.0.Pgain [JOINT_0]PGAIN\nsetp pid.0.FF1 [JOINT_0](FF1X)\n")
    text = _hm2().replace("BIAS =                  0.000",
                          "BIAS =                  0.000\nPGAIN = 250\nFF1X = 0.5", 1)
    m, imp, ini = _import(tmp_path, text)
    c = m.axis_dict("x")["controller"]
    assert c["kp"] == pytest.approx(250 * V_S / INCH, rel=1e-8)
    assert c["kvff"] == pytest.approx(0.5 * V_S / INCH, rel=1e-8)
    assert imp.sources["axes.x.controller.kp"].startswith(
        f"[JOINT_0]PGAIN = 250 (line {_line_of(ini, 'PGAIN')}, read by first.hal line 7 as "
        "pid.0.Pgain)")
    # no "replaces" note: the HAL reads the INI
    assert not any("replaces" in n for n in imp.notes)


def test_the_2_7_layout_axis_pins_and_numbered_channels(tmp_path: Path) -> None:
    """LinuxCNC 2.7: `axis.N.motor-pos-cmd` and [AXIS_N]; pid.1 drives axis 2 (Z), as
    lathe-pluto's pid.1 drives joint 2: its setp is Z's, not Y's. mm units, OUTPUT_SCALE 2:
    kp = 30·24/(2·0.001) = 360 000 V/m."""
    axes = "".join(f"[AXIS_{n}]\nTYPE = LINEAR\nMAX_VELOCITY = 50\nMAX_ACCELERATION = 500\n"
                   f"INPUT_SCALE = 2000\nOUTPUT_SCALE = 2.0\nMIN_LIMIT = -100\nMAX_LIMIT = 0\n"
                   f"P = 50\n\n" for n in range(3))
    text = ("[EMCMOT]\nSERVO_PERIOD = 1000000\n\n[HAL]\nHALFILE = servo.hal\n\n[TRAJ]\n"
            "LINEAR_UNITS = mm\n\n" + axes)
    _hal(tmp_path, """\
        loadrt pid num_chan=3
        net Xpos-cmd axis.0.motor-pos-cmd => pid.0.command
        net Ypos-cmd axis.1.motor-pos-cmd => pid.2.command
        net Zpos-cmd axis.2.motor-pos-cmd => pid.1.command
        setp pid.1.Pgain 30
        """, "servo.hal")
    m, _imp, _ini = _import(tmp_path, text)
    assert m.axis_dict("z")["controller"]["kp"] == pytest.approx(30 * V_S / (2 * 0.001))
    assert m.axis_dict("y")["controller"]["kp"] == pytest.approx(50 * V_S / (2 * 0.001))
    assert m.axis_dict("x")["controller"]["kp"] == pytest.approx(50 * V_S / (2 * 0.001))


def test_pwmgen_scale_replaces_output_scale(tmp_path: Path) -> None:
    """`setp hm2_5i25.0.pwmgen.00.scale 2.0` on the pwmgen X's pid drives: the duty is
    output/2, so every X gain halves against OUTPUT_SCALE 1: kp = 100·24/(2·0.0254) =
    47 244.09 V/m; MAX_OUTPUT 1 now clamps at 24·1/2 = 12 V. Y's pwmgen has no setp: its
    OUTPUT_SCALE stays the INI's."""
    _hal(tmp_path, HM2_NETS + "setp hm2_5i25.0.pwmgen.00.scale 2.0\n")
    m, imp, ini = _import(tmp_path)
    x = m.axis_dict("x")
    assert x["controller"]["kp"] == pytest.approx(100 * V_S / (2 * INCH), rel=1e-8)
    assert x["controller"]["kd"] == pytest.approx(0.1 * V_S / (2 * INCH), rel=1e-8)
    assert x["motor"]["supply_voltage_v"] == pytest.approx(12.0)
    assert imp.sources["axes.x.controller.kp"].endswith(
        "× 24 V / (|hm2_5i25.0.pwmgen.00.scale| 2 (first.hal line 7, replacing "
        f"[JOINT_0]OUTPUT_SCALE = -1.000 (line {_line_of(ini, 'OUTPUT_SCALE')})) × 0.0254 m)")
    assert m.axis_dict("y")["controller"]["kp"] == pytest.approx(100 * V_S / INCH, rel=1e-8)
    scale_line = _line_of(ini, "OUTPUT_SCALE", after="[JOINT_0]")
    assert any(n.startswith(f"{tmp_path / 'first.hal'}:7: setp hm2_5i25.0.pwmgen.00.scale 2.0 "
                            f"replaces [JOINT_0]OUTPUT_SCALE = -1.000 ({ini}:{scale_line})")
               for n in imp.notes)


def test_pid_parameters_are_treated_as_the_ini_keys(tmp_path: Path) -> None:
    """maxoutput, deadband, FF0 and bias set in the HAL: the same conversions and warnings
    as MAX_OUTPUT, DEADBAND, FF0 and BIAS in the INI, at the HAL's line. maxoutput 0.25 at
    OUTPUT_SCALE 1 clamps at 6 V; deadband 0.0001 in = 2.54 µm."""
    hal = _hal(tmp_path, HM2_NETS + textwrap.dedent("""\
        setp pid.0.maxoutput 0.25
        setp pid.0.deadband 0.0001
        setp pid.0.FF0 0.2
        setp pid.0.bias 0.01
        """))
    m, imp, _ini = _import(tmp_path)
    x = m.axis_dict("x")
    assert x["motor"]["supply_voltage_v"] == pytest.approx(V_S * 0.25)
    assert x["controller"]["deadband_m"] == pytest.approx(0.0001 * INCH)
    assert imp.sources["axes.x.controller.deadband_m"].startswith("pid.0.deadband = 0.0001 "
                                                                  "(first.hal line 8")
    assert any(w.startswith(f"{hal}:9: pid.0.FF0 = 0.2 not imported: position feed-forward")
               for w in imp.warnings)
    assert any(w.startswith(f"{hal}:10: pid.0.bias = 0.01 not imported") for w in imp.warnings)


def test_halcmd_syntax_comments_continuations_and_the_last_setp(tmp_path: Path) -> None:
    """`#` anywhere outside quotes ends the line (`100#x` is 100), a trailing `\\` joins the
    next line, and of two setp of one pin (in two files, run in order) the last one is the
    running value: P 60, I 3 (continued over two lines), D 0.5."""
    _hal(tmp_path, HM2_NETS + textwrap.dedent("""\
        # setp pid.0.Pgain 999 (a comment)
        setp pid.0.Pgain 20#first
        setp pid.0.Igain \\
            3
        """))
    _hal(tmp_path, "setp pid.0.Pgain 60   # the later file wins\nsetp pid.0.Dgain 0.5\n"
         "pid.1.Pgain = 5\nparport.0.pin-03-out-invert = 1\n", "second.hal")
    m, imp, _ini = _import(tmp_path)
    c = m.axis_dict("x")["controller"]
    assert c["kp"] == pytest.approx(60 * V_S / INCH, rel=1e-8)
    assert c["ki"] == pytest.approx(3 * V_S / INCH, rel=1e-8)
    assert c["kd"] == pytest.approx(0.5 * V_S / INCH, rel=1e-8)
    assert imp.sources["axes.x.controller.kp"].startswith("pid.0.Pgain = 60 (second.hal line 1")
    # a continued setp is counted at its first line
    assert imp.sources["axes.x.controller.ki"].startswith("pid.0.Igain = 3 (first.hal line 9")
    # halcmd's `NAME = VALUE` is its setp by another spelling (halcmd_parse_cmd: a second
    # word "=" is do_setp_cmd of the first and third): Y's P is 5, kp = 5·24/0.0254 = 4724.41
    assert m.axis_dict("y")["controller"]["kp"] == pytest.approx(4724.41, rel=1e-6)
    assert imp.sources["axes.y.controller.kp"].startswith("pid.1.Pgain = 5 (second.hal line 3")
    assert not [w for w in imp.warnings if "NAME = VALUE" in w]


def test_bad_values_are_warnings_at_line_and_column(tmp_path: Path) -> None:
    """A setp that is no number, or whose [SECTION]KEY the INI lacks (halcmd stops LinuxCNC
    there), is a warning at FILE:LINE:COL of the value; the INI's key is taken."""
    hal = _hal(tmp_path, HM2_NETS + "setp pid.0.Pgain 1OO\nsetp  pid.1.Pgain   [JOINT_1]PGAIN\n"
               "setp pid.2.Dgain \\\n  $NO_SUCH_MINIMILL_VAR\n")
    m, imp, _ini = _import(tmp_path)
    assert m.axis_dict("x")["controller"]["kp"] == pytest.approx(100 * V_S / INCH, rel=1e-8)
    assert m.axis_dict("y")["controller"]["kp"] == pytest.approx(100 * V_S / INCH, rel=1e-8)
    assert m.axis_dict("z")["controller"]["kd"] == pytest.approx(0.1 * V_S / INCH, rel=1e-8)
    assert any(w.startswith(f"{hal}:7:18: setp pid.0.Pgain 1OO: '1OO' is not a number: not "
                            "read, [JOINT_0]P is taken from the INI") for w in imp.warnings)
    assert any(w.startswith(f"{hal}:8:21: setp pid.1.Pgain [JOINT_1]PGAIN: the INI has no "
                            "[JOINT_1]PGAIN") for w in imp.warnings)
    assert any(w.startswith(f"{hal}:10:3: setp pid.2.Dgain $NO_SUCH_MINIMILL_VAR: the "
                            "environment variable NO_SUCH_MINIMILL_VAR is not set")
               for w in imp.warnings)


def test_a_hal_gain_the_machine_refuses_names_the_hal_line(tmp_path: Path) -> None:
    """GM6-PCI's D = -0.02, set in the HAL: refused in one line at first.hal:7, exit 2."""
    hal = _hal(tmp_path, HM2_NETS + "setp pid.0.Dgain -0.02\n")
    ini = _write(tmp_path, _hm2())
    r = runner.invoke(app, ["config", "--from-linuxcnc", str(ini)])
    assert r.exit_code == 2 and r.stdout == "", r.output
    assert len(r.stderr.strip().splitlines()) == 1
    assert r.stderr.startswith(f"{hal}:7: error: pid.0.Dgain = -0.02 gives "
                               "axes.x.controller.kd: must be >= 0")
    # and a zero pwmgen scale divides by zero: refused at its HAL line
    _hal(tmp_path, HM2_NETS + "setp hm2_5i25.0.pwmgen.00.scale 0\n")
    with pytest.raises(IniError) as e:
        imported_machine(ini, Machine.default())
    assert str(e.value).startswith(f"{hal}:7: error: hm2_5i25.0.pwmgen.00.scale = 0: the "
                                   "output would be divided by zero")


def test_a_pid_that_drives_no_joint_is_not_taken(tmp_path: Path) -> None:
    """smithy's pid.0 closes the spindle's loop (`limit2.0.out pid.0.command`); its gains
    are no joint's."""
    _hal(tmp_path, "loadrt pid num_chan=1\nnet scmd limit2.0.out pid.0.command\n"
         "setp pid.0.Pgain 0.1\n")
    m, _imp, _ini = _import(tmp_path)
    assert m.axis_dict("x")["controller"]["kp"] == pytest.approx(100 * V_S / INCH, rel=1e-8)


def test_unread_hal_files_are_warnings(tmp_path: Path) -> None:
    """LIB: files and Tcl scripts are not read, nor a file not beside the INI (LinuxCNC then
    takes it from its HAL library), nor a binary one; each a warning naming its HALFILE line,
    and the INI's gains are taken. An empty HALFILE ends the list, as LinuxCNC's script
    stops at it."""
    text = _hm2().replace("HALFILE = first.hal\nHALFILE = second.hal\n",
                          "HALFILE = LIB:basic_sim.tcl -no_sim_spindle\nHALFILE = custom.tcl\n"
                          "HALFILE = core_servo.hal\nHALFILE = bin.hal\nHALFILE =\n"
                          "HALFILE = first.hal\n")
    (tmp_path / "bin.hal").write_bytes(b"\x7fELF\x00\x01")
    _hal(tmp_path, HM2_NETS + "setp pid.0.Pgain 7\n")  # after the empty HALFILE: not run
    m, imp, ini = _import(tmp_path, text)
    assert m.axis_dict("x")["controller"]["kp"] == pytest.approx(100 * V_S / INCH, rel=1e-8)
    line = _line_of(ini, "LIB:basic_sim.tcl")
    said = [w for w in imp.warnings if "[HAL]HALFILE" in w]
    assert said[0].startswith(f"{ini}:{line}: [HAL]HALFILE = LIB:basic_sim.tcl: a file of "
                              "LinuxCNC's HAL library, not read")
    assert said[1].startswith(f"{ini}:{line + 1}: [HAL]HALFILE = custom.tcl: a Tcl script, not read")
    assert said[2].startswith(f"{ini}:{line + 2}: [HAL]HALFILE = core_servo.hal: not in the "
                              "INI's folder")
    assert said[3].startswith(f"{ini}:{line + 3}: [HAL]HALFILE = bin.hal: not a text file")
    assert said[4].startswith(f"{ini}:{line + 4}: [HAL]HALFILE with no file name")
    assert len(said) == 5
    # and through the command: warnings, no traceback
    r = runner.invoke(app, ["config", "--from-linuxcnc", str(ini)])
    assert r.exit_code in (0, 1) and "Traceback" not in r.output
    assert f"warning: {ini}:{line + 3}: [HAL]HALFILE = bin.hal: not a text file" in r.stderr


# --------------------------------------------------------------------------
# LinuxCNC's sample configurations (skipped where linuxcnc-uspace is not installed)
# --------------------------------------------------------------------------

needs_samples = pytest.mark.skipif(not SAMPLES.is_dir(), reason="LinuxCNC's sample "
                                   "configurations are not installed (linuxcnc-uspace)")

#: A literal setp of a pid(9) or PWM-generator parameter the import reads.
_LITERAL = re.compile(r"^\s*setp\s+(\S+\.(?:Pgain|Igain|Dgain|FF[0-3]|bias|deadband|maxoutput"
                      r"|scale))\s+(-?[0-9][0-9.eE+-]*)", re.M)


def _literal_samples() -> list[str]:
    """Every sample INI whose HAL files (beside it) set a pid gain or a PWM scale literally."""
    if not SAMPLES.is_dir():
        return []
    out = []
    for ini in sorted(SAMPLES.rglob("*.ini")):
        names = re.findall(r"^\s*HALFILE\s*=\s*(\S+)", ini.read_text(errors="replace"), re.M)
        for n in names:
            hal = ini.parent / n
            if hal.is_file() and any("pid" in m.group(1) or "pwm" in m.group(1)
                                     for m in _LITERAL.finditer(hal.read_text(errors="replace"))):
                out.append(str(ini.relative_to(SAMPLES)))
                break
    return out


_SET_AT = re.compile(r"([\w.\-]+)\|? (?:= )?(-?[0-9][0-9.e+\-]*) \(([\w.\-]+\.hal) line (\d+)")
_READ_AT = re.compile(r"read by ([\w.\-]+\.hal) line (\d+) as ([\w.\-]+)")


@needs_samples
@pytest.mark.parametrize("name", _literal_samples() or ["none"])
def test_samples_with_literal_hal_gains_import_and_take_them(name: str) -> None:
    """No traceback; every printed value or note that names a HAL line is what that line
    sets, read back from the file here: `PIN = VALUE (file.hal line N)` is a `setp PIN
    VALUE` on line N, `read by file.hal line N as PIN` a `setp PIN [SECTION]KEY` there."""
    if name == "none":
        pytest.skip("no sample sets a pid gain in its HAL")
    ini = SAMPLES / name
    r = runner.invoke(app, ["config", "--from-linuxcnc", str(ini)])
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    assert r.exit_code in (0, 1, 2), r.output
    if r.exit_code == 2:
        assert r.stdout == "" and len(r.stderr.strip().splitlines()) == 1
        return

    def line_of(hal: str, number: str) -> str:
        return _strip((ini.parent / hal).read_text().splitlines()[int(number) - 1])

    for pin, value, hal, number in _SET_AT.findall(r.stdout):
        words = line_of(hal, number).split()
        assert words[:2] == ["setp", pin] and float(words[2]) == float(value), (pin, words)
    for hal, number, pin in _READ_AT.findall(r.stdout):
        words = line_of(hal, number).split()
        assert words[:2] == ["setp", pin] and words[2].startswith("["), (pin, words)


def _strip(line: str) -> str:
    return line.split("#")[0]


@needs_samples
def test_lathe_pluto_takes_its_hal_pwm_scale() -> None:
    """lathe-pluto.hal: `setp pluto-servo.pwm.0.scale 26 # volts supply` and `setp
    pid.0.maxoutput 26`, its INI's OUTPUT_SCALE 1.0 unused by the HAL: the pid's output is
    in volts of a 26 V supply, so X's kp = 1000·24/(26·0.001) = 923 076.9 V/m (the INI
    alone gave 1000·24/0.001 = 2.4·10⁷), and maxoutput 26 at scale 26 is 100 % duty: no
    clamp below the supply. Z's pid is pid.1 (`joint.2.motor-pos-cmd => pid.1.command`)."""
    ini = SAMPLES / "by_interface/pluto/lathe-pluto/lathe-pluto.ini"
    hal = (ini.parent / "lathe-pluto.hal").read_text()
    assert "setp pluto-servo.pwm.0.scale 26" in hal and "setp pluto-servo.pwm.1.scale 26" in hal
    p = read_ini(ini).number("JOINT_0", "P")[0]  # type: ignore[index]
    assert p == 1000.0
    m, imp = imported_machine(ini, Machine.default())
    for a in "xz":
        assert m.axis_dict(a)["controller"]["kp"] == pytest.approx(p * V_S / (26 * 0.001),
                                                                   rel=1e-8)
        assert m.axis_dict(a)["motor"]["supply_voltage_v"] == V_S
    assert imp.sources["axes.z.controller.kp"].endswith(
        "× 24 V / (|pluto-servo.pwm.1.scale| 26 (lathe-pluto.hal line 34, replacing "
        "[JOINT_2]OUTPUT_SCALE = 1.000 (line 112)) × 0.001 m)")
