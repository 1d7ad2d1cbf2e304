"""The stock a CAM program declares in its header comments.

CAM posts that know the stock write it before the first move, in work coordinates (the
program's zero):

* Carbide Create: ``(stockMin:0.00mm, 0.00mm, -12.70mm)`` and ``(stockMax:100.00mm,
  80.00mm, 0.00mm)``, each value with its unit (``mm`` or ``in``);
* the APT/CL-data block that Carbide Create writes beside them and other generators
  (gcodepreview) alone: ``(STOCK/BLOCK,L, W, H, X0, Y0, Z0)``: the block's size and where the
  program's zero lies in it from its lower corner, in the program's units, so that the block
  runs from ``−(X0, Y0, Z0)`` to ``(L, W, H) − (X0, Y0, Z0)``;
* Voxelizer 2 (ZMorph), in its ``;; { "info": [ ... ] }`` block: ``{ "material_size_x":
  250.0 }``, ``_y``, ``_z`` (mm: Voxelizer writes no G20/G21 and works in mm), with
  ``"material_gravity_x": "Left"`` and ``"material_gravity_y": "Front"``: the material pushed
  to the bed's front left corner, the program's zero, and its top at Z0 (its cuts go 2–3 mm
  down from Z0 into 8.1 mm of material, its travel at Z5: martinpavlas/cncstep-tools'
  input-voxelizer.gcode). So the block is X0..size_x, Y0..size_y, Z−size_z..0, and so is a
  block that gives no gravity (tests/corpus/voxelizer_two_tools.gcode, written here). Another
  gravity (Right, Back, Center) puts the corner elsewhere, where the block does not say: a
  warning, not used.

The job uses it where the stock is sized from the program (``stock.from_program``,
``--stock-from-program``): the block the CAM cut its toolpaths in, rather than the box of
the cuts (``minimill.workpiece.stock_work_mm``). A comment is no G-code, so nothing here is
an error: a declaration that cannot be read is a warning and is not used.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

#: Header lines read for a declaration: posts write it before the first move, within the
#: first 10–40 lines in the corpus (Fusion's tool list grows by a line a tool); 200 leaves a
#: long tool list room without reading a large program's body for comments.
HEADER_LINES = 200

_NUM = r"([-+]?(?:\d+\.?\d*|\.\d+))"
_UNIT_NUM = _NUM + r"\s*(mm|in|inch)?"
_MINMAX = re.compile(r"\(\s*stock(min|max)\s*:\s*" + r"\s*,\s*".join([_UNIT_NUM] * 3) + r"\s*\)",
                     re.IGNORECASE)
_BLOCK = re.compile(r"\(\s*stock\s*/\s*block\s*,\s*" + r"\s*,\s*".join([_NUM] * 6) + r"\s*\)",
                    re.IGNORECASE)
#: Voxelizer 2's material block: ``;;  { "material_size_x": 250.0 },`` and its gravity.
_VOX_SIZE = re.compile(r'^\s*;;.*"material_size_([xyz])"\s*:\s*' + _NUM, re.IGNORECASE)
_VOX_GRAVITY = re.compile(r'^\s*;;.*"material_gravity_([xy])"\s*:\s*"([^"]*)"', re.IGNORECASE)
#: The gravity that puts the material's corner at the program's zero, per axis.
_VOX_AT_ZERO = {"x": "left", "y": "front"}
#: The program's units word outside comments (the first one sets the block's units).
_UNITS_WORD = re.compile(r"(?<![A-Z])G\s*0*2([01])(?![0-9.])", re.IGNORECASE)
_COMMENT = re.compile(r"\([^)]*\)|;.*$")


@dataclass(frozen=True)
class DeclaredStock:
    """A stock block in work coordinates, mm: ``lo`` and ``hi`` corners, the source lines
    that declare it and the form they used."""

    lo_mm: tuple[float, float, float]
    hi_mm: tuple[float, float, float]
    lines: tuple[int, ...]
    form: str  # "stockMin/stockMax" | "STOCK/BLOCK" | "Voxelizer material_size"

    def describe(self) -> str:
        """``X0..100 Y0..80 Z-12.7..0 mm (lines 2–3, stockMin/stockMax)``."""
        box = " ".join(f"{a}{lo:.6g}..{hi:.6g}" for a, lo, hi
                       in zip("XYZ", self.lo_mm, self.hi_mm, strict=True))
        where = (f"line {self.lines[0]}" if len(self.lines) == 1
                 else f"lines {self.lines[0]}–{self.lines[-1]}")
        return f"{box} mm ({where}, {self.form})"


def program_units(lines: list[str], default_units: str) -> str:
    """The units of a program's header numbers: those of its first G20/G21 word outside a
    comment (``"inch"`` or ``"mm"``), else ``default_units``."""
    for line in lines[:HEADER_LINES]:
        m = _UNITS_WORD.search(_COMMENT.sub(" ", line))
        if m:
            return "inch" if m.group(1) == "0" else "mm"
    return default_units


def _mm(value: str, unit: str | None, units: str) -> float:
    inch = (unit or ("in" if units == "inch" else "mm")).lower() != "mm"
    return float(value) * (25.4 if inch else 1.0)


def declared_stock(text: str, default_units: str = "mm") -> tuple[DeclaredStock | None, list[str]]:
    """The stock ``text`` declares in its first :data:`HEADER_LINES` lines (None if none),
    and a warning for each declaration that was found but not used."""
    head = text.splitlines()[:HEADER_LINES]
    units = program_units(head, default_units)
    corners: dict[str, tuple[tuple[float, float, float], int]] = {}
    block: tuple[tuple[float, ...], int] | None = None
    vox: dict[str, tuple[float, int]] = {}
    gravity: dict[str, tuple[str, int]] = {}
    for number, line in enumerate(head, 1):
        if line.lstrip().startswith(";;"):
            if (size_m := _VOX_SIZE.match(line)) is not None:
                vox.setdefault(size_m.group(1).lower(), (float(size_m.group(2)), number))
            if (side_m := _VOX_GRAVITY.match(line)) is not None:
                gravity.setdefault(side_m.group(1).lower(), (side_m.group(2), number))
            continue
        for m in _MINMAX.finditer(line):
            g = m.groups()
            corners.setdefault(g[0].lower(), (
                (_mm(g[1], g[2], units), _mm(g[3], g[4], units), _mm(g[5], g[6], units)), number))
        if block is None:
            b = _BLOCK.search(line)
            if b:
                block = (tuple(float(v) * (25.4 if units == "inch" else 1.0) for v in b.groups()),
                         number)
    warnings: list[str] = []
    found: DeclaredStock | None = None
    if "min" in corners and "max" in corners:
        (lo, l0), (hi, l1) = corners["min"], corners["max"]
        found = DeclaredStock(lo, hi, tuple(sorted({l0, l1})), "stockMin/stockMax")
    elif block is not None:
        v, line_no = block
        lo = (-v[3], -v[4], -v[5])
        hi = (v[0] - v[3], v[1] - v[4], v[2] - v[5])
        found = DeclaredStock(lo, hi, (line_no,), "STOCK/BLOCK")
    elif len(vox) == 3:
        off = [(a, word, n) for a, (word, n) in sorted(gravity.items())
               if word.strip().lower() != _VOX_AT_ZERO[a]]
        if off:
            a, word, n = off[0]
            warnings.append(f'line {n}: the header\'s material block puts the material at '
                            f'"material_gravity_{a}": "{word}", not at the program\'s zero '
                            f"({_VOX_AT_ZERO[a].capitalize()}), and does not say where that is: "
                            "its material_size not used")
        else:
            # mm whatever the program says: Voxelizer's numbers are mm (it writes no G20)
            sx, sy, sz = (vox[a][0] for a in "xyz")
            found = DeclaredStock((0.0, 0.0, -sz), (sx, sy, 0.0),
                                  tuple(sorted(n for _, n in vox.values())),
                                  "Voxelizer material_size")
    elif vox:
        (_, line_no), *_ = sorted(vox.values(), key=lambda v: v[1])
        warnings.append(f"line {line_no}: the header's material block gives "
                        f"material_size_{'/'.join(sorted(vox))} only: not used")
    elif corners:
        (_, line_no), = corners.values()
        warnings.append(f"line {line_no}: the header declares one corner of the stock "
                        "(stockMin or stockMax) without the other: not used")
    if found is not None and not all(h > lo for lo, h in zip(found.lo_mm, found.hi_mm, strict=True)):
        warnings.append(f"the stock the header declares, {found.describe()}, is empty on an "
                        "axis: not used")
        found = None
    return found, warnings
