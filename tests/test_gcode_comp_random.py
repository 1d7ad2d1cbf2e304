"""Cutter radius compensation on generated programs, against LinuxCNC's rs274 run live.

Each program cuts a random closed star-shaped outline (so that it does not
cross itself) of straight and arc edges (G2/G3, R or I/J, bulging either way)
with G41 or G42, from the tool table (D1-D3) or G41.1/G42.1 with a diameter,
in mm or inches, with Z-only moves and dwells mixed in. Many outlines are too
tight for the tool somewhere: then both interpreters must refuse the same
block. Otherwise both must make the same moves (kinds, end points, arc
centres and turns, feeds) within the conformance test's tolerance. The
programs come from fixed seeds, so a failure names a program that can be
rebuilt with `program_text`.
"""

from __future__ import annotations

import math
import random
import shutil
from pathlib import Path

import pytest
import test_gcode_conformance as conformance
from test_gcode_conformance import _compare, oracle

#: 60 seeds: about 5 s with rs274. Of the first 400, 9 differ from rs274 (s24: 111, 114,
#: 173, 202, 223, 316, 362, 373, 374; see docs/gcode.md); none of these 60.
SEEDS = range(60)
#: rs274 prints four decimals of the program's unit: in an inch program that is
#: 0.0001 inch, so its figures are within half of that, 1.27 µm, of the exact ones
INCH_TOLERANCE_MM = 0.0000501 * 25.4

pytestmark = pytest.mark.skipif(
    shutil.which("rs274") is None, reason="rs274 (linuxcnc-uspace) not installed"
)


def _fmt(value: float) -> str:
    return f"{value:.4f}"


def program_text(seed: int) -> str:
    """The G-code of generated program ``seed``."""
    rng = random.Random(seed)
    inch = rng.random() < 0.25
    scale = 1 / 25.4 if inch else 1.0
    corners = rng.randint(3, 7)
    angles = sorted(rng.uniform(0, 2 * math.pi) for _ in range(corners))
    size = rng.uniform(15, 40)
    points = [(size * rng.uniform(0.5, 1.0) * math.cos(a) * scale,
               size * rng.uniform(0.5, 1.0) * math.sin(a) * scale) for a in angles]
    clockwise = rng.random() < 0.5
    if clockwise:
        points.reverse()
    lines = ["(generated cutter compensation outline)",
             f"{'G20' if inch else 'G21'} G17 G90 G94",
             f"T{rng.randint(1, 3)} M6",
             f"G0 X{_fmt(0.0)} Y{_fmt(0.0)} Z{_fmt(2 * scale)}",
             f"G1 Z{_fmt(-1 * scale)} F{_fmt(300 * scale)}"]
    side = rng.choice(["G41", "G42"])
    if rng.random() < 0.3:
        lines.append(f"{side}.1 D{_fmt(rng.uniform(-6, 8) * scale)}")
    else:
        lines.append(f"{side} D{rng.choice([0, 1, 2, 3])}")
    start = points[0]
    lines.append(f"G1 X{_fmt(start[0])} Y{_fmt(start[1])} F{_fmt(500 * scale)}")
    for index in range(1, corners + 1):
        x, y = points[index % corners]
        px, py = points[index - 1]
        kind = rng.random()
        if kind < 0.45:
            lines.append(f"G1 X{_fmt(x)} Y{_fmt(y)}")
        else:
            chord = math.hypot(x - px, y - py)
            code = rng.choice(["G2", "G3"])
            radius = chord / 2 * rng.uniform(1.02, 3.0)
            if rng.random() < 0.5:
                lines.append(f"{code} X{_fmt(x)} Y{_fmt(y)} R{_fmt(radius)}")
            else:
                # centre on the chord's bisector, the side the R format would choose
                mx, my = (px + x) / 2, (py + y) / 2
                offset = math.sqrt(max(radius**2 - (chord / 2) ** 2, 0.0))
                nx, ny = -(y - py) / chord, (x - px) / chord
                sign = -1 if code == "G2" else 1
                cx, cy = mx + sign * offset * nx, my + sign * offset * ny
                lines.append(f"{code} X{_fmt(x)} Y{_fmt(y)} I{_fmt(cx - px)} J{_fmt(cy - py)}")
        extra = rng.random()
        if extra < 0.1:
            lines.append(f"G1 Z{_fmt(-2 * scale)}")
        elif extra < 0.15:
            lines.append("G4 P0.2")
    lines += ["G40", f"G1 X{_fmt(0.0)} Y{_fmt(0.0)}", f"G0 Z{_fmt(2 * scale)}", "M2"]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("seed", SEEDS)
def test_generated_outline_matches_rs274(
    seed: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    program = tmp_path / f"comp_random_{seed}.ngc"
    text = program_text(seed)
    program.write_text(text)
    if "G20" in text:
        monkeypatch.setattr(conformance, "TOLERANCE_MM", INCH_TOLERANCE_MM)
    _compare(program, oracle.canon_moves(oracle.run_rs274(program)))
