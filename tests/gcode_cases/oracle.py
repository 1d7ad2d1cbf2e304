"""LinuxCNC's ``rs274`` as the oracle of the G-code conformance test.

Run as a script to regenerate the committed fixtures::

    python tests/gcode_cases/oracle.py          # all cases and gcode_samples/
    python tests/gcode_cases/oracle.py FILE...  # only these programs

For every program ``NAME.ngc`` / ``NAME.nc`` it writes ``NAME.canon`` next to
the cases (samples get ``samples/NAME.canon``): rs274's canonical calls
(stdout) and, when rs274 refused the program, a last line ``ERROR: message``.

The standalone rs274 works in inches internally: its tool table (``tools.tbl``)
and parameter files (``NAME.var``) hold inches, and its canonical calls print
values in the program's current units with the offsets (G5x, G92, tool length)
passed separately. `canon_moves` turns that into the moves minimill makes:
kind, end point and arc centre in mm machine coordinates, turns and feed.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CASES = Path(__file__).resolve().parent
REPO = CASES.parent.parent
SAMPLES = REPO / "gcode_samples"
TOOL_TABLE = CASES / "tools.tbl"
#: Subroutine files of ``o<name> call`` (rs274's SUBROUTINE_PATH, minimill's subroutine_path).
SUBS = CASES / "subs"
MM_PER_INCH = 25.4

_CALL = re.compile(r"^\s*\d+\s+N[.\d]*\s+([A-Z_0-9]+)\((.*)\)\s*$")
_NUMBER = re.compile(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


@dataclass
class OracleMove:
    kind: str
    end: tuple[float, float, float]
    center: tuple[float, float, float] | None
    turns: int
    feed_mm_min: float | None
    dwell_s: float


@dataclass
class OracleRun:
    moves: list[OracleMove]
    error: str | None
    error_line: str | None = None
    #: tool number -> Z length (mm) last written by G10 L1/L10/L11 (SET_TOOL_TABLE_ENTRY)
    tool_lengths_mm: dict[int, float] = field(default_factory=dict)


def fixture_path(program: Path) -> Path:
    if program.parent == SAMPLES:
        return CASES / "samples" / (program.stem + ".canon")
    return program.with_suffix(".canon")


def var_file(program: Path) -> Path | None:
    candidate = program.with_suffix(".var")
    return candidate if candidate.exists() else None


def tool_table_mm() -> dict[int, Any]:
    """``tools.tbl`` (inches, rs274's machine units) read by minimill's reader, in mm."""
    from minimill.gcode.tools import read_tool_table_file

    return read_tool_table_file(TOOL_TABLE, units_mm=MM_PER_INCH)


def _var_values(program: Path, numbers: tuple[int, ...]) -> list[float]:
    """Parameters ``numbers`` of the program's ``.var`` file (inches; 0 when absent)."""
    path = var_file(program)
    values = dict.fromkeys(numbers, 0.0)
    if path is not None:
        for line in path.read_text().splitlines():
            fields = line.split()
            if len(fields) >= 2 and int(fields[0]) in values:
                values[int(fields[0])] = float(fields[1])
    return [values[n] * MM_PER_INCH for n in numbers]


def work_offset_mm(program: Path) -> tuple[float, float, float]:
    """G54 offset of the program's ``.var`` file (inches) in mm."""
    x, y, z = _var_values(program, (5221, 5222, 5223))
    return (x, y, z)


def stored_positions_mm(program: Path) -> dict[str, tuple[float, float, float]]:
    """G28's and G30's stored positions (parameters 5161-5163, 5181-5183 of the
    ``.var`` file, machine inches) in mm, as `parse_gcode` options."""
    g28 = _var_values(program, (5161, 5162, 5163))
    g30 = _var_values(program, (5181, 5182, 5183))
    return {"g28_position_mm": (g28[0], g28[1], g28[2]),
            "g30_position_mm": (g30[0], g30[1], g30[2])}


def uses_sub_files(program: Path) -> bool:
    """Whether ``program`` calls a subroutine kept in `SUBS` (rs274 then gets an ini file)."""
    names = re.findall(r"o\s*<([^>]+)>\s*call", program.read_text(), re.IGNORECASE)
    return any((SUBS / f"{name.strip().lower()}.ngc").exists() for name in names)


def run_rs274(program: Path) -> str:
    """rs274's output for ``program``: stdout, plus ``ERROR: ...`` if it failed."""
    exe = shutil.which("rs274")
    if exe is None:
        raise RuntimeError("rs274 (Debian package linuxcnc-uspace) is not installed")
    with tempfile.TemporaryDirectory() as tmp:
        args = [exe, "-t", str(TOOL_TABLE)]
        if uses_sub_files(program):
            ini = Path(tmp) / "rs274.ini"
            ini.write_text(f"[RS274NGC]\nSUBROUTINE_PATH = {SUBS}\n")
            args += ["-i", str(ini)]
        source_var = var_file(program)
        if source_var is not None:
            # rs274 rewrites its parameter file on exit: give it a copy
            copy = Path(tmp) / "params.var"
            shutil.copy(source_var, copy)
            args += ["-v", str(copy)]
        args += ["-g", str(program)]
        # rs274 keeps its tool table in $HOME/.tool.mmap, truncated and mapped at start:
        # two runs sharing a HOME crash each other with SIGBUS (exit -7), e.g. two test
        # suites at once. Each run gets its own HOME.
        done = subprocess.run(
            args,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=60,
            cwd=tmp,
            env={**os.environ, "HOME": tmp},
            check=False,
        )
    text = done.stdout
    if done.returncode != 0:
        lines = [
            line
            for line in done.stderr.splitlines()
            if line.strip() and line.strip() != "executing"
        ]
        message = lines[0] if lines else f"exit status {done.returncode}"
        text += f"ERROR: {message}\n"
        if len(lines) >= 2:
            # rs274 echoes the offending block last
            text += f"ERROR-LINE: {lines[-1]}\n"
    return text


def canon_moves(text: str) -> OracleRun:
    """Moves in mm machine coordinates from rs274's canonical calls."""
    units = 1.0
    g5x = [0.0, 0.0, 0.0]
    g92 = [0.0, 0.0, 0.0]
    tool = [0.0, 0.0, 0.0]
    feed = 0.0
    plane = "XY"
    position = [0.0, 0.0, 0.0]
    moves: list[OracleMove] = []
    error = None
    error_line = None
    tool_lengths: dict[int, float] = {}

    def machine(values: list[float]) -> tuple[float, float, float]:
        return tuple(values[i] * units + g5x[i] + g92[i] + tool[i] for i in range(3))  # type: ignore[return-value]

    for line in text.splitlines():
        if line.startswith("ERROR: "):
            error = line[len("ERROR: ") :]
            continue
        if line.startswith("ERROR-LINE: "):
            error_line = line[len("ERROR-LINE: ") :]
            continue
        match = _CALL.match(line)
        if not match:
            continue
        name, args = match.group(1), match.group(2)
        numbers = [float(n) for n in _NUMBER.findall(args)]
        if name == "USE_LENGTH_UNITS":
            units = MM_PER_INCH if "INCHES" in args else 1.0
        elif name == "SET_G5X_OFFSET":
            g5x = [v * units for v in numbers[1:4]]
        elif name == "SET_G92_OFFSET":
            g92 = [v * units for v in numbers[0:3]]
        elif name == "USE_TOOL_LENGTH_OFFSET":
            tool = [v * units for v in numbers[0:3]]
        elif name == "SET_TOOL_TABLE_ENTRY":
            # (pocket, tool, 9 offsets in rs274's machine units: inches, ...); pocket 0 is the spindle
            if numbers[0] != 0:
                tool_lengths[int(numbers[1])] = numbers[4] * MM_PER_INCH
        elif name == "SET_FEED_RATE":
            feed = numbers[0] * units
        elif name == "SELECT_PLANE":
            plane = args.replace("CANON_PLANE_", "").strip()
        elif name in ("STRAIGHT_TRAVERSE", "STRAIGHT_FEED"):
            end = machine(numbers[0:3])
            kind = "rapid" if name == "STRAIGHT_TRAVERSE" else "feed"
            moves.append(
                OracleMove(kind, end, None, 1, None if kind == "rapid" else feed, 0.0)
            )
            position = list(end)
        elif name == "ARC_FEED":
            e1, e2, c1, c2, rotation, normal_end = numbers[0:6]
            first, second, normal = {"XY": (0, 1, 2), "XZ": (2, 0, 1), "YZ": (1, 2, 0)}[
                plane
            ]
            program_end = [0.0, 0.0, 0.0]
            program_center = [0.0, 0.0, 0.0]
            program_end[first], program_end[second], program_end[normal] = (
                e1,
                e2,
                normal_end,
            )
            program_center[first], program_center[second] = c1, c2
            end = machine(program_end)
            center = list(machine(program_center))
            center[normal] = position[normal]
            kind = "arc_ccw" if rotation > 0 else "arc_cw"
            moves.append(
                OracleMove(kind, end, tuple(center), int(abs(rotation)), feed, 0.0)
            )  # type: ignore[arg-type]
            position = list(end)
        elif name == "DWELL":
            moves.append(
                OracleMove("dwell", tuple(position), None, 1, None, numbers[0])
            )  # type: ignore[arg-type]
    return OracleRun(moves, error, error_line, tool_lengths)


def all_programs() -> list[Path]:
    cases = sorted(CASES.glob("*.ngc"))
    samples = sorted(SAMPLES.glob("*.nc"))
    return cases + samples


def main(argv: list[str]) -> int:
    programs = [Path(a).resolve() for a in argv] if argv else all_programs()
    for program in programs:
        target = fixture_path(program)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(run_rs274(program))
        print(f"wrote {os.path.relpath(target, REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
