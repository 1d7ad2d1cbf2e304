"""What the session-33 trial's public programs and machines exposed (tests/corpus/SOURCES.md,
"Session 33 trial").

The programs are written here in the format of the generator that exposed the finding
(``dxf2gcode_plasma_g92.ngc``: rs274's canonical calls committed next to it, with the G54
offset of its ``.var`` file, and compared move for move by ``test_corpus.py``), the INI files
in the layouts of the configurations read (hm2-servo's, tests/test_linuxcnc_ini.py; PathPilot's
base-and-overlay pair); the expectations are rs274's output and figures read off the files.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from minimill.cli import app
from minimill.config import Machine
from minimill.gcode import parse_gcode_file
from minimill.linuxcnc_ini import IniError, imported_machine
from test_gcode_conformance import oracle
from test_linuxcnc_ini import INCH, _hm2, _line_of, _write
from typer.testing import CliRunner

CORPUS = Path(__file__).resolve().parent / "corpus"
SLOT = Path(__file__).resolve().parent.parent / "gcode_samples" / "slot.nc"
runner = CliRunner()


def _cli(*args: str):  # type: ignore[no-untyped-def]
    return runner.invoke(app, list(args))


# -- dxf2gcode's plasma post: G92 X0 Y0 before any move ----------------------------------------


def test_a_g92_zero_before_any_move_pins_the_program_and_the_refusal_names_it() -> None:
    """dxf2gcode's "G-CODE for LinuxCNC" plasma post (mschuldt/cinva_ram's) opens with
    ``G92 X0 Y0``: the tool's position there, the machine's home, becomes the program's zero.
    rs274, started with a G54 offset of X1 Y0.5 in (the .var file), answers with the G92 offset
    that cancels it (its committed output: SET_G92_OFFSET(-25.4000, -12.7000, ...)), so the
    moves are the program's own numbers in machine coordinates: the kerf lead-in at X-0.6 lies
    below the travel's 0 whatever the work offset. --fit refused it naming "machine-coordinate
    moves (G53, G28/G30)" the program has none of; it names the G92 line and the way out, and
    the same program without its G92 word is placed."""
    program = CORPUS / "dxf2gcode_plasma_g92.ngc"
    canon = program.with_suffix(".canon").read_text()
    assert "SET_G5X_OFFSET(1, 25.4000, 12.7000, -25.4000" in canon
    assert "SET_G92_OFFSET(-25.4000, -12.7000, 0.0000" in canon
    theirs = oracle.canon_moves(canon)
    ours = parse_gcode_file(program, work_offset_mm=oracle.work_offset_mm(program))
    assert len(ours.moves) == len(theirs.moves)
    text = program.read_text().splitlines()
    for mine, rs274 in zip(ours.moves, theirs.moves, strict=True):
        assert mine.end == pytest.approx(rs274.end, abs=1e-4)
        if mine.kind != "dwell":
            # X and Y as written on the line (dxf2gcode pads them: "X  -0.600"), modal ones
            # aside: the G54 offset of 25.4, 12.7 mm is gone
            words = dict(re.findall(r"([XY])\s*(-?[\d.]+)", text[mine.line - 1]))
            for i, axis in enumerate("XY"):
                if axis in words:
                    assert mine.end[i] == pytest.approx(float(words[axis]), abs=1e-9)
    r = _cli("simulate", str(program), "--fit")
    assert r.exit_code == 2 and "Traceback" not in r.output, r.output
    message = " ".join(r.output.split())
    g92 = text.index("G92 X0 Y0") + 1
    assert g92 == 9
    assert f"sets its own zero with G92 (line {g92}: G92 X0 Y0)" in message, message
    assert "X -0.6..40.6 mm" in message and "delete the G92 word" in message
    assert "G53" not in message


def test_without_its_g92_the_plasma_program_is_placed(tmp_path: Path) -> None:
    program = tmp_path / "no_g92.ngc"
    program.write_text((CORPUS / "dxf2gcode_plasma_g92.ngc").read_text()
                       .replace("G92 X0 Y0\n", "\n"))
    r = _cli("gcode", str(program), "--fit", "--extents")
    assert r.exit_code == 0, r.output


# -- --fit's cutting box: what the feed moves sweep -------------------------------------------


def test_the_slots_cut_is_placed_over_the_stock_from_its_start() -> None:
    """slot.nc cuts with one line, ``G1 X65`` from the rapid's X-5 at Y20 (its own text): the
    cutting box is X-5..65, Y20, Z-0.3. --fit's extents gave X65..65 (the line's end alone),
    and every --fit run of the sample warned that 0 % of the cuts' XY box lay over the
    X0..60 Y0..50 stock, naming --stock-from-program: the slot runs over the whole block."""
    lines = SLOT.read_text().splitlines()
    assert "G0 X-5 Y20" in lines and "G1 X65 F2100" in lines and "G0 Z-0.3" in lines
    r = _cli("gcode", str(SLOT), "--fit", "--extents")
    assert r.exit_code == 0, r.output
    rows = {row.split()[0]: row.split() for row in r.output.splitlines()
            if row[:1] in "XYZ" and ".." in row}
    assert rows["X"][-3:] == ["-5.000", "..", "65.000"], rows
    assert rows["Y"][-3:] == ["20.000", "..", "20.000"], rows
    assert rows["Z"][-3:] == ["-0.300", "..", "-0.300"], rows
    r = _cli("simulate", str(SLOT), "--fit")
    assert r.exit_code == 0, r.output
    assert "of the cuts' XY box lies over the stock" not in r.output


# -- a LinuxCNC INI under commissioning: P = I = D = 0 -----------------------------------------


def _zero_gains(text: str) -> str:
    text = re.sub(r"(?m)^P =.*$", "P = 0", text)
    text = re.sub(r"(?m)^I =.*$", "I = 0", text)
    return re.sub(r"(?m)^D =.*$", "D = 0", text)


def test_an_ini_whose_pid_gains_are_all_zero_is_no_closed_loop(tmp_path: Path) -> None:
    """agant172/mazak-vqc20-linuxcnc-retrofit's INI, a retrofit under commissioning, holds
    ``P = 0``, ``I = 0``, ``D = 0`` on every joint: pid(9)'s output is P·e + I·∫e + D·ė, zero
    whatever the error, so nothing holds the axes (minimill's run of slot.nc on it: Z fell
    463 mm to its hard stop, "servo loops NOT stable"). The import said "loops stable" and
    `config --check` "ok": the open plant's poles (the position's at |z| = 1) pass the
    stability test. Both name the open loop now and exit 1."""
    ini = _write(tmp_path, _zero_gains(_hm2()))
    assert ini.read_text().count("P = 0\n") == 3
    machine, _ = imported_machine(ini, Machine.default())
    for a in "xyz":
        c = machine.axis_dict(a)["controller"]
        assert (c["type"], c["kp"], c["ki"], c["kd"]) == ("pid", 0.0, 0.0, 0.0)
    r = _cli("config", "--from-linuxcnc", str(ini))
    assert r.exit_code == 1, r.output
    assert "loops stable" not in r.output
    for a in "xyz":
        assert (f"axis {a}: the controller closes no position loop (axes.{a}.controller.kp = "
                "ki = kd = 0)") in " ".join(r.output.split())
    saved = tmp_path / "mill.yaml"
    saved.write_text(machine.to_yaml())
    r = _cli("config", "--check", str(saved))
    assert r.exit_code == 1 and "closes no position loop" in r.output, r.output


def test_one_nonzero_gain_closes_the_loop(tmp_path: Path) -> None:
    """P alone (I = D = 0) is a closed loop: no open-loop sentence for it; a joint without it
    is named alone."""
    text = _zero_gains(_hm2()).replace("P = 0\n", "P = 100\n", 2)
    _write(tmp_path, text)
    r = _cli("config", "--from-linuxcnc", str(tmp_path / "mill.ini"))
    said = " ".join(r.output.split())
    assert "axis z: the controller closes no position loop" in said
    assert "axis x: the controller closes" not in said and "axis y: the controller" not in said


def test_a_cascade_without_a_position_gain_is_named_and_designed(tmp_path: Path) -> None:
    """The cascade's form of the same: kp_pos = 0 leaves the velocity loop holding a speed and
    nothing holding the position. `--check` names it and exits 1; `--design`, which it names,
    gives the axis its position gain (the default's rule, ω_v/3 = 209.44 1/s at 100 Hz) and
    the designed file checks."""
    machine = tmp_path / "kp0.yaml"
    machine.write_text("extends: default\naxes:\n  x:\n    controller: {kp_pos: 0.0}\n")
    r = _cli("config", "--check", str(machine))
    assert r.exit_code == 1, r.output
    said = " ".join(r.output.split())
    assert "axis x: the controller closes no position loop (axes.x.controller.kp_pos = 0)" in said
    assert f"`minimill config --design {machine}`" in said and "axis y:" not in said
    r = _cli("config", "--design", str(machine))
    assert r.exit_code == 0, r.output
    designed = tmp_path / "designed.yaml"
    designed.write_text(r.stdout)
    assert Machine.from_yaml(designed).axis_dict("x")["controller"]["kp_pos"] == pytest.approx(
        2 * 3.141592653589793 * 100 / 3, rel=1e-4)
    assert _cli("config", "--check", str(designed)).exit_code == 0


# -- PathPilot: a machine file overlaying a base INI ---------------------------------------------


def _pathpilot(tmp_path: Path, base_name: str = "mill_base.ini") -> Path:
    """PathPilot's pair (jbarillaro-vt/tormach-pcnc1100's tormach_1100-2_specific.ini on
    tormach_mill_base.ini): the base a whole INI, the machine file only what differs."""
    _write(tmp_path, _hm2(), "mill_base.ini")
    return _write(tmp_path, "\n# These items make the base INI into a 1100-2\n\n"
                  f"[INI_CONFIG]\nBASE_INI_FILE = {base_name}\n\n[EMC]\nMACHINE = 1100-2\n\n"
                  "[AXIS_X]\nMAX_VELOCITY = 0.5\n\n[JOINT_0]\nMAX_VELOCITY = 0.5\n"
                  "MAX_ACCELERATION = 2.0\n", "mill_1100-2_specific.ini")


def test_a_pathpilot_machine_file_is_read_on_its_base(tmp_path: Path) -> None:
    """The machine file has no [TRAJ]: the import refused it ("[TRAJ]LINEAR_UNITS is missing
    ... LinuxCNC refuses to start without it too"), while PathPilot's makeini.py gives LinuxCNC
    the base with the machine file's keys set in it. Read so: the base's inch unit and Y
    joint, the machine file's X velocity and acceleration (0.5 in/s, 2 in/s²; the base's 1.0
    and 4.0), each named at its own file's line."""
    specific = _pathpilot(tmp_path)
    machine, imp = imported_machine(specific, Machine.default())
    x, y = machine.axis_dict("x")["limits"], machine.axis_dict("y")["limits"]
    assert x["max_velocity_m_per_s"] == pytest.approx(0.5 * INCH)
    assert x["max_acceleration_m_per_s2"] == pytest.approx(2.0 * INCH)
    assert y["max_velocity_m_per_s"] == pytest.approx(1.0 * INCH)
    assert y["max_acceleration_m_per_s2"] == pytest.approx(4.0 * INCH)
    base = tmp_path / "mill_base.ini"
    assert machine.axis_dict("y")["sled"]["max_limit_m"] == pytest.approx(10.0 * INCH)
    line = _line_of(specific, "MAX_ACCELERATION = 2.0")
    assert f"(line {line})" in imp.sources["axes.x.limits.max_acceleration_m_per_s2"]
    assert "mill_base.ini line" in imp.sources["axes.y.limits.max_acceleration_m_per_s2"]
    assert any("[INI_CONFIG]BASE_INI_FILE = mill_base.ini" in n and str(base) in n
               for n in imp.notes), imp.notes


def test_a_missing_pathpilot_base_is_named_at_its_line(tmp_path: Path) -> None:
    specific = _pathpilot(tmp_path, "gone_base.ini")
    with pytest.raises(IniError) as caught:
        imported_machine(specific, Machine.default())
    assert caught.value.line == _line_of(specific, "BASE_INI_FILE")
    assert "[INI_CONFIG]BASE_INI_FILE = gone_base.ini: PathPilot's base INI" in str(caught.value)


# -- Voxelizer 2's material block: the stock it milled in --------------------------------------


def test_voxelizers_material_block_is_the_stock_it_declares() -> None:
    """Voxelizer 2 writes the material in its ``;; { "info": [...] }`` block:
    ``material_size_x/_y/_z`` (mm), pushed to the bed's front left corner (``"material_gravity_x":
    "Left"``, ``"Front"``: the program's zero), its top at Z0 (the public input-voxelizer.gcode
    cuts 2 and 3 mm down from Z0 into its 8.1 mm). The job sized the stock from the cuts, the
    block left unread; it is the declared stock now: X0..60 Y0..50 Z-6..0 from the header's
    own numbers in voxelizer_two_tools.gcode."""
    program = CORPUS / "voxelizer_two_tools.gcode"
    text = program.read_text()
    size = {a: float(v) for a, v in re.findall(r'"material_size_([xyz])": ([\d.]+)', text)}
    assert size == {"x": 60.0, "y": 50.0, "z": 6.0}
    declared = parse_gcode_file(program).declared_stock
    assert declared is not None
    assert declared.lo_mm == (0.0, 0.0, -size["z"]) and declared.hi_mm == (size["x"], size["y"], 0.0)
    lines = text.splitlines()
    assert [lines[n - 1].split('"')[1] for n in declared.lines] == [
        "material_size_x", "material_size_y", "material_size_z"]
    r = _cli("simulate", str(program), "--fit", "--stock-from-program", "--json")
    report = json.loads(r.stdout)
    assert report["stock_mm"] == {"x_min": 0.0, "x_max": 60.0, "y_min": 0.0, "y_max": 50.0,
                                  "z_min": -6.0, "z_max": 0.0}


_VOXELIZER_RIGHT = """; Generated with Voxelizer 2
;; { "info": [
;;         { "toolhead": "CNC" },
;;         { "material_gravity_x": "Right" },
;;         { "material_gravity_y": "Front" },
;;         { "material_size_x": 100.0 },
;;         { "material_size_y": 80.0 },
;;         { "material_size_z": 5.0 }
;;     ] }
; Tool shape: Cylindrical
; Tool diameter: 3.000000
G1 X10.000 Y10.000 Z5.000 F6000.000
G1 X10.000 Y10.000 Z-1.000 F600.000
G1 X30.000 Y10.000 Z-1.000 F600.000
M2
"""


def test_a_voxelizer_material_pushed_elsewhere_is_not_taken_at_the_zero() -> None:
    """``"material_gravity_x": "Right"``: the block's corner is not at the program's zero and
    the header does not say where it is: a warning naming the line, no declared stock."""
    from minimill.gcode import parse_gcode

    parsed = parse_gcode(_VOXELIZER_RIGHT)
    assert parsed.declared_stock is None
    said = [w for w in parsed.warnings if "material_gravity_x" in w]
    assert said and said[0].startswith("line 4: ") and '"Right"' in said[0], parsed.warnings


# -- a hand-written Haas program's prose tool list ----------------------------------------------


def test_a_prose_tool_list_gives_the_tools_their_diameters_teeth_and_flutes() -> None:
    """donpayne/cnc's Haas programs list their tools in prose, ``(Tools: T04 1/2" Endmill,
    Square, 3 Flute, 1.75" LOC, 4" Offset H#)``; not read, every cut was the machine's Ø6 mm
    tool's. haas_prose_tools.nc (that form, rs274's moves: test_corpus.py) declares T1 1/2"
    with 3 flutes and 1" of cut, T2 1/8" with 2 flutes and .375": 12.7 mm, 3, 25.4 mm and
    3.175 mm, 2, 9.525 mm, from the header's own words; the report's tool rows say so."""
    program = CORPUS / "haas_prose_tools.nc"
    lines = program.read_text().splitlines()
    assert lines[7] == '(Tools: T01 1/2" Endmill, Square, 3 Flute, 1" LOC, 3" Offset H#);'
    assert lines[8] == '(Tools: T02 1/8" Endmill, Square, 2 Flute, .375" LOC, 2" Offset H#);'
    parsed = parse_gcode_file(program)
    got = {n: (t.diameter_mm, t.teeth, t.flute_length_mm, t.comment) for n, t in parsed.tools.items()}
    assert got[1] == pytest.approx((0.5 * 25.4, 3, 1.0 * 25.4, "endmill"))
    assert got[2] == pytest.approx((0.125 * 25.4, 2, 0.375 * 25.4, "endmill"))
    r = _cli("simulate", str(program), "--fit", "--stock-from-program", "--json")
    rows = {row["number"]: row for row in json.loads(r.stdout)["tools"]}
    assert rows[1]["diameter_mm"] == pytest.approx(12.7) and rows[1]["teeth"] == 3
    assert rows[2]["diameter_mm"] == pytest.approx(3.175) and rows[2]["teeth"] == 2


@pytest.mark.parametrize(("prose", "expected"), [
    ('(Tools: T02 2" Facemill, 4 Flute, 1.5" LOC, 2" Offset H#)', (50.8, 4, 38.1)),
    ('(Tools: T03 1-1/2" Endmill, 4 Flute)', (38.1, 4, None)),
    ("(Tools: T04 6mm Endmill, 2 Flute, 15mm LOC)", (6.0, 2, 15.0)),
    ("(Tools: T05 .25 Drill)", (6.35, None, None)),  # no unit: the program's (G20 below)
])
def test_prose_tool_forms(prose: str, expected: tuple) -> None:  # type: ignore[type-arg]
    from minimill.gcode import parse_gcode

    parsed = parse_gcode(f"{prose}\nG20\nG0 X0 Y0 Z0.1\nM2\n")
    (_number, tool), = parsed.tools.items()
    assert (tool.diameter_mm, tool.teeth, tool.flute_length_mm) == pytest.approx(expected)


def test_a_prose_list_without_a_size_declares_nothing() -> None:
    """donpayne/cnc's gauge programs say ``(Tools: T02);``: no diameter, no tool."""
    from minimill.gcode import parse_gcode

    assert parse_gcode("(Tools: T02);\nG21\nG0 X0 Y0\nM2\n").tools == {}
