"""The tools a CAM program declares in its comments, for a job run without a tool table.

A CAM post that knows its tools names them in comments: Fusion 360's posts list every tool
of the program in the header, ``(T1 D=6. CR=0. - ZMIN=-3. - FLAT END MILL)``, in the
program's units; Carbide Create writes the APT statement ``(TOOL/MILL,6.00, 0.00, 0.00,
0.00)`` (diameter, corner radius, …) before each ``M6 Tn`` that loads it; pcb-gcode (Eagle's
ULP) heads a drill file with its rack, ``( T01 | 0.800mm 0.0315in | 0.0000in | 0.0000in |
0 )``, each drill's size in mm and in inches. Without a tool
table (``--tool-table``, the machine file's ``tools:``) the interpreter accepts every T word
and every tool would cut as the machine's own; a declared diameter is what the program was
made for, so the job cuts with it (``minimill.cutters``: teeth, flutes and stick-out stay the
machine tool's, and the report says so).

A hand-written program's header may list its tools in prose, as a Haas training program
does (donpayne/cnc, ``turners_cube_o3001.cnc``): ``(Tools: T04 1/2" Endmill, Square, 3 Flute,
1.75" LOC, 4" Offset H#)``: the number, the diameter with its unit (``"`` inches, ``mm``;
none: the program's units; ``1/2`` a fraction), the kind, ``N Flute`` the teeth and ``L LOC``
the length of cut (the flute length). The ``Offset H#`` length is the holder's gauge length
the operator measures, not a stick-out: not read.

Voxelizer 2 (ZMorph's CAM) writes no T word at all: its header says ``; Generated with
Voxelizer 2``, and each operation opens with ``; Operation: Contour``, ``; Tool shape:
Cylindrical``, ``; Tool diameter: 2.000000``. The diameter is in the moves' units: Voxelizer
writes no G20/G21 and works in mm (ZMorph's firmware; its ``material_size_x: 250.0`` of a
250 mm bed; a Ø5 mm operation's outline runs 2.5 = D/2 outside its 50 mm square, a Ø2 mm
one's 1 inside its pocket), so it is read as the moves are, in the program's units: its
first G20/G21, else ``default_units``. :func:`operation_tools` gives each operation's tool;
the interpreter has every move after an operation's header cut by it
(`minimill.gcode.interpreter`), as no M6 says which tool the operator put in. Only a
``Cylindrical`` (or flat) shape is a tool here: the cutting model's cutter is a straight end
mill, and a V-bit's or a ball's diameter taken for one would cut with a cutter the program
was not made for; such an operation is cut with the machine's tool, and a warning names its
shape line. (The public file read, `martinpavlas/cncstep-tools` ``input-voxelizer.gcode``,
has ``Cylindrical`` only; Voxelizer's other shape names were not found, so every other one is
treated alike.)

Nothing here reaches the moves: the interpreter's own table stays empty (G43 lengths 0,
cutter compensation as ``rs274`` without a table), so the moves are ``rs274``'s whatever the
comments say.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from minimill.gcode.stock_header import HEADER_LINES, program_units
from minimill.program import Tool

_NUM = r"([-+]?(?:\d+\.?\d*|\.\d+))"
#: Fusion 360: ``(T1 D=6. CR=0. - ZMIN=-3. - FLAT END MILL)``; the text after the last
#: `` - `` is the tool's kind.
_FUSION = re.compile(r"\(\s*T(\d+)\s+D\s*=\s*" + _NUM + r"(?:\s+CR\s*=\s*" + _NUM + r")?"
                     r"[^)]*?(?:-\s*([A-Za-z][A-Za-z ]*?))?\s*\)\s*$", re.IGNORECASE)
#: APT: ``(TOOL/MILL,D,R,L,A,...)`` (diameter, corner radius, length, taper angle), then the
#: ``T`` word of the next ``M6`` line.
_APT = re.compile(r"\(\s*TOOL\s*/\s*MILL\s*,\s*" + _NUM + r"(?:\s*,\s*" + _NUM
                  + r"(?:\s*,\s*" + _NUM + r"(?:\s*,\s*" + _NUM + r")?)?)?", re.IGNORECASE)
#: pcb-gcode's drill rack: ``( T01 | 0.800mm 0.0315in | 0.0000in | 0.0000in | 0 )`` (tool,
#: size in mm and in inches, the sizes it stands for, the hole count); the mm size is taken.
_PCB_GCODE = re.compile(r"\(\s*T(\d+)\s*\|\s*" + _NUM + r"\s*mm\s+" + _NUM + r"\s*in\s*\|",
                        re.IGNORECASE)
#: A number of the prose list: ``1.5``, ``.375``, ``1/2``, ``1-1/2`` (a whole and a fraction).
_PROSE_NUM = r"(\d+\s*-\s*\d+\s*/\s*\d+|\d+\s*/\s*\d+|\d+\.?\d*|\.\d+)"
_PROSE_UNIT = r'\s*("|in\b|inch\b|mm\b)?'
#: A prose tool list: ``(Tools: T02 2" Facemill, 4 Flute, 1.5" LOC, 2" Offset H#)``.
_PROSE = re.compile(r"\(\s*Tools?\s*:\s*T\s*(\d+)\s+" + _PROSE_NUM + _PROSE_UNIT
                    + r"\s*([^)]*)\)", re.IGNORECASE)
_PROSE_FLUTES = re.compile(r"(?<![\d.])(\d+)\s*Flutes?\b", re.IGNORECASE)
_PROSE_LOC = re.compile(_PROSE_NUM + _PROSE_UNIT + r"\s*LOC\b", re.IGNORECASE)
#: Fusion's ``TAPER=45DEG`` on a tool other than a drill: a V-bit or an engraver.
_TAPER = re.compile(r"\bTAPER\s*=\s*" + _NUM, re.IGNORECASE)
#: Voxelizer 2's file header and its operations' tool lines.
_VOXELIZER = re.compile(r";\s*Generated with Voxelizer\b", re.IGNORECASE)
_VOXELIZER_TOOL = re.compile(r";\s*Tool diameter\s*:\s*" + _NUM + r"\s*$", re.IGNORECASE)
_VOXELIZER_SHAPE = re.compile(r";\s*Tool shape\s*:\s*(.*?)\s*$", re.IGNORECASE)
_VOXELIZER_OPERATION = re.compile(r";\s*Operation\s*:", re.IGNORECASE)
#: The shapes that are the cutting model's straight end mill.
_FLAT_SHAPES = re.compile(r"cylindrical|cylinder|flat(?: end mill)?|end mill", re.IGNORECASE)
_T_WORD = re.compile(r"(?<![A-Z])T\s*(\d+)", re.IGNORECASE)
_M6 = re.compile(r"(?<![A-Z])M\s*0*6(?![0-9.])", re.IGNORECASE)
_COMMENT = re.compile(r"\([^)]*\)|;.*$")
#: How far down the Voxelizer line may stand (the file's first line; a blank or two before).
_VOXELIZER_LINES = 5


def _first_lines(text: str, count: int) -> list[str]:
    """``text.splitlines()[:count]`` without splitting the rest: the header readers look at a
    program's first lines, and a 100 000-line raster's whole split costs them more than the
    search (the cut falls after a newline, so the lines before it are split as in the whole)."""
    end = -1
    for _ in range(count):
        end = text.find("\n", end + 1)
        if end < 0:
            return text.splitlines()[:count]
    return text[:end + 1].splitlines()[:count]


def _prose_mm(number: str, unit: str | None, scale: float) -> float:
    """A prose list's length in mm: ``1-1/2``, ``1/2``, ``1.5`` with its unit (``"``, ``in``,
    ``inch``, ``mm``; none: the program's units, ``scale`` mm a unit)."""
    text = "".join(number.split())
    whole, _, frac = text.rpartition("-") if "/" in text else ("", "", text)
    if "/" in frac:
        top, _, bottom = frac.partition("/")
        value = float(whole or 0) + float(top) / float(bottom) if float(bottom) else 0.0
    else:
        value = float(frac)
    if unit is None:
        return value * scale
    return value * (1.0 if unit.lower() == "mm" else 25.4)


def declared_tools(text: str, default_units: str = "mm") -> dict[int, tuple[Tool, int]]:
    """Tool number → (its entry, the line that declares it), from Fusion's header list and
    pcb-gcode's drill rack (the first :data:`HEADER_LINES` lines) and Carbide Create's
    ``TOOL/MILL`` statements (each for the T of the next ``M6`` line, anywhere). The first
    declaration of a number wins. Diameters in mm (Fusion's and the APT's in the program's
    units: its first G20/G21, else ``default_units``; pcb-gcode's rack gives mm itself); a
    diameter of 0 or less is not a declaration, nor is a tapered tool (an APT taper angle, a
    Fusion ``TAPER=`` on anything but a drill): a V-bit's D is its tip, 0.03 mm, which the
    cutting model's straight end mill would take for its whole cutter; such a tool stays
    undeclared (the no-table warning names it)."""
    head = _first_lines(text, HEADER_LINES)
    scale = 25.4 if program_units(head, default_units) == "inch" else 1.0
    out: dict[int, tuple[Tool, int]] = {}

    def add(number: int, d: str, cr: str | None, kind: str | None, line: int,
            in_mm: bool = False) -> None:
        diameter = float(d) * (1.0 if in_mm else scale)
        if number <= 0 or diameter <= 0.0 or number in out:
            return
        corner = float(cr) * scale if cr is not None else None
        out[number] = (Tool(number, diameter_mm=diameter, corner_radius_mm=corner,
                            comment=(kind or "").strip().lower()), line)

    for number, line in enumerate(head, 1):
        m = _FUSION.search(line)
        if m:
            taper = _TAPER.search(line)
            if taper and float(taper.group(1)) != 0.0 and "drill" not in (m.group(4) or "").lower():
                continue
            add(int(m.group(1)), m.group(2), m.group(3), m.group(4), number)
        elif (rack := _PCB_GCODE.search(line)) is not None:
            add(int(rack.group(1)), rack.group(2), None, "drill", number, in_mm=True)
        elif (prose := _PROSE.search(line)) is not None:
            tool = int(prose.group(1))
            diameter = _prose_mm(prose.group(2), prose.group(3), scale)
            if tool <= 0 or diameter <= 0.0 or tool in out:
                continue
            rest = prose.group(4)
            kind = rest.split(",", 1)[0].strip().lower()
            flutes = _PROSE_FLUTES.search(rest)
            loc = _PROSE_LOC.search(rest)
            length = _prose_mm(loc.group(1), loc.group(2), scale) if loc else None
            out[tool] = (Tool(tool, diameter_mm=diameter,
                              teeth=int(flutes.group(1)) if flutes and int(flutes.group(1)) > 0
                              else None,
                              flute_length_mm=length if length and length > 0.0 else None,
                              comment=kind), number)
    pending: tuple[str, str | None, int] | None = None
    # (one search of the whole text first: a program without the statement, the usual
    # case, is not read line by line; a 180 000-line relief would take ~0.2 s)
    for number, line in enumerate(text.splitlines() if _APT.search(text) else (), 1):
        a = _APT.search(line)
        if a:
            tapered = a.group(4) is not None and float(a.group(4)) != 0.0
            pending = None if tapered else (a.group(1), a.group(2), number)
            continue
        code = _COMMENT.sub(" ", line)
        if pending is not None and _M6.search(code):
            t = _T_WORD.search(code)
            if t:
                add(int(t.group(1)), pending[0], pending[1], None, pending[2])
            pending = None
    return out


@dataclass(frozen=True)
class Operation:
    """One Voxelizer 2 operation's tool: ``line`` is its ``; Tool diameter:`` line (its
    moves follow), ``tool`` the tool it declares, numbered 1, 2, ..., or number 0 (the
    machine's tool cuts it) for a shape the cutting model has not, ``shape_line`` the line of
    its ``; Tool shape:`` (0: it has none) and ``shape`` that line's shape as written."""

    line: int
    tool: Tool
    shape_line: int = 0
    shape: str = ""

    @property
    def declared(self) -> bool:
        return self.tool.number > 0


def operation_tools(text: str, default_units: str = "mm") -> list[Operation]:
    """Voxelizer 2's operations, in file order, for a program whose first lines say
    ``; Generated with Voxelizer`` (none for any other). Each distinct diameter of a flat
    shape (``Cylindrical``: the module doc) is one tool, numbered 1, 2, ... in order of first
    use (the file has no T words to number them); its kind is the operation's ``; Tool
    shape:`` (``cylindrical``), an operation without one taken as flat, the file's own shape
    (no Voxelizer file read writes an operation without it). Any other shape is the machine's
    tool, number 0, its diameter and shape kept for the warning. The diameter is in the
    program's units. A diameter of 0 or less is no tool: its operation is not listed."""
    if not any(_VOXELIZER.match(line.strip()) for line in _first_lines(text, _VOXELIZER_LINES)):
        return []
    lines = text.splitlines()
    scale = 25.4 if program_units(lines, default_units) == "inch" else 1.0
    numbers: dict[float, int] = {}
    out: list[Operation] = []
    shape, shape_line = "", 0
    for number, line in enumerate(lines, 1):
        if not line.startswith(";"):
            continue
        if _VOXELIZER_OPERATION.match(line):
            # each operation says its own shape: one's shape is not the next one's
            shape, shape_line = "", 0
        elif (m := _VOXELIZER_SHAPE.match(line)) is not None:
            shape, shape_line = m.group(1), number
        elif (m := _VOXELIZER_TOOL.match(line)) is not None:
            diameter = float(m.group(1)) * scale
            if diameter <= 0.0:
                continue
            flat = not shape or _FLAT_SHAPES.fullmatch(shape) is not None
            tool = numbers.setdefault(diameter, len(numbers) + 1) if flat else 0
            out.append(Operation(number, Tool(tool, diameter_mm=diameter, comment=shape.lower()),
                                 shape_line, shape))
    return out


def tapered_tools(text: str, default_units: str = "mm") -> list[tuple[int, str]]:
    """(line, description) of each tapered tool the program's comments declare, which
    :func:`declared_tools` leaves undeclared: an APT ``TOOL/MILL`` with a taper angle
    (anywhere), a Fusion 360 header tool with ``TAPER=`` that is no drill (the first
    :data:`HEADER_LINES` lines). For the warning of a program with no T word, where no
    no-table warning names them (session 32: a V-carving with ``(TOOL/MILL,0.0250,0,10.0000,
    30.0)`` and no M6 was cut by the machine's end mill without a word)."""
    head = _first_lines(text, HEADER_LINES)
    scale = 25.4 if program_units(head, default_units) == "inch" else 1.0
    out = []
    # (the APT statements may stand anywhere, but a program without one, the usual case, is
    # not read line by line: one search of the whole text first, as in declared_tools)
    lines = text.splitlines() if _APT.search(text) else head
    for number, line in enumerate(lines, 1):
        a = _APT.search(line)
        if a and a.group(4) is not None and float(a.group(4)) != 0.0:
            out.append((number, f"TOOL/MILL Ø{float(a.group(1)) * scale:.4g} mm at the tip, "
                                f"{float(a.group(4)):g}° taper"))
        elif number <= HEADER_LINES and (m := _FUSION.search(line)) is not None:
            taper = _TAPER.search(line)
            if taper and float(taper.group(1)) != 0.0 and "drill" not in (m.group(4) or "").lower():
                out.append((number, f"T{m.group(1)} Ø{float(m.group(2)) * scale:.4g} mm, "
                                    f"TAPER={float(taper.group(1)):g}°"))
    return out
