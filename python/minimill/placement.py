"""Placing a job in the machine: the program's extents, the work offset that fits
them into the travel, and the checks that say when nothing can.

The machine frame is LinuxCNC's: per axis a soft-limit range ``[min, max]`` in
machine coordinates (its INI ``[AXIS_*] MIN_LIMIT/MAX_LIMIT``) and a home
position. A program's coordinates are *work* coordinates; the G54 offset
``w`` (machine coordinates of the program zero) carries them to machine
coordinates, ``machine = work + w`` (plus G92 and tool length, which the
interpreter applies and which move with the work too).

Not every coordinate follows the offset: ``G53`` moves, ``G28``/``G30`` to their
stored machine positions, and the axes a move leaves where the machine stood
(the home, before the program's first move on that axis) stay where they are in
machine coordinates. The interpreter does not mark them, so `program_extents`
finds them by interpreting the program twice, at offset 0 and at a probe
offset: a coordinate that did not move with the offset is fixed. What follows
the offset (the *floating* extents) is what ``--fit`` places.

What every job needs (the interpreter's options of a machine, the stock block, the
cuts against it) is `minimill.workpiece`'s, importable from here as well: a job
imports this module only to place a program or to explain a soft-limit refusal, and
does not build its dataclasses at every start.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from minimill.gcode.lexer import source_lines
from minimill.program import Program

# What a job needs of the placement lives in minimill.workpiece (its module doc); the
# names stay importable from here (`X as X`: re-exported).
from minimill.workpiece import AXES, lines_text, parse_options, swept_boxes
from minimill.workpiece import stock_warnings as stock_warnings
from minimill.workpiece import stock_work_mm as stock_work_mm

#: The probe offset of the second interpretation, mm (any non-zero value works;
#: distinct per axis so that a swapped axis would show).
_PROBE_MM = np.array([1.0, 2.0, 3.0])
#: A coordinate moved with the offset if it moved by the probe to within this, mm
#: (the interpreter's arithmetic is exact to ~1e-12 mm at these magnitudes).
_FOLLOW_TOL_MM = 1e-6
#: Comments of a G-code line (``( ... )`` and ``;`` to the end).
_COMMENT = re.compile(r"\([^)]*\)|;.*")
#: A G10 L2 / L20 block once comments and blanks are gone: it writes a work offset.
_G10_L2 = re.compile(r"G0*10(?![\d.]).*L0*20?(?![\d.])|L0*20?(?![\d.]).*G0*10(?![\d.])")
#: An L2 or L20 word anywhere in a text (blanks allowed inside it, as in any word).
_ANY_L2 = re.compile(r"[lL][\s0]*2")
#: The words that make a move stay in machine coordinates.
_MACHINE_WORDS = re.compile(r"G0*(53|28|30)(?![\d])")
#: A G92 block (not G92.1/.2/.3) once comments and blanks are gone: it sets the program's
#: coordinates at the tool's position, a machine position where nothing moved it before.
_G92_WORD = re.compile(r"G0*92(?![\d.])")
#: The same in a raw text (blanks allowed inside a word), to skip the scan where there is none.
_ANY_G92 = re.compile(r"[gG][\s0]*9\s*2")
#: A G55..G59.3 word once comments and blanks are gone: a coordinate system other than G54.
_SYSTEM_WORDS = re.compile(r"G0*(5[5-8]|59(\.[123])?)(?![\d.])")
#: The same in a raw text (blanks allowed inside a word), to skip the scan where there is none.
_ANY_SYSTEM = re.compile(r"[gG][\s0]*5\s*[5-9]")


class PlacementError(ValueError):
    """A job that cannot be placed in the travel (the message is one line).

    Attributes:
        line, col: the source line of the first move past the travel (col 1),
            or None when no single line is to blame.
    """

    def __init__(self, message: str, line: int | None = None) -> None:
        super().__init__(message)
        self.line = line
        self.col = 1 if line is not None else None


@dataclass(frozen=True)
class Frame:
    """The travel of each axis in machine coordinates, mm (x, y, z).

    Attributes:
        min_mm, max_mm: soft limits (LinuxCNC's MIN_LIMIT / MAX_LIMIT).
        home_mm: where the machine stands when a job starts (LinuxCNC's HOME).
    """

    min_mm: tuple[float, float, float]
    max_mm: tuple[float, float, float]
    home_mm: tuple[float, float, float]

    @classmethod
    def from_machine(cls, machine: Any) -> Frame:
        """The frame of a :class:`minimill.config.Machine`."""
        lo, hi = [], []
        for a in AXES:
            sled = machine.axis_dict(a)["sled"]
            lo.append(float(sled["min_limit_m"]) * 1e3)
            hi.append(float(sled["max_limit_m"]) * 1e3)
        return cls(tuple(lo), tuple(hi), tuple(machine.home_mm))  # type: ignore[arg-type]

    def travel_text(self, axis: int) -> str:
        return f"[{self.min_mm[axis]:g}, {self.max_mm[axis]:g}]"


@dataclass(frozen=True)
class Extents:
    """Bounding boxes of a program, mm.

    Attributes:
        work_min, work_max: (3,) extents of the coordinates that follow the work
            offset, in work coordinates (offset 0); NaN on an axis no move of
            the program moves with the offset.
        fixed_min, fixed_max: (3,) extents of the coordinates that stay in
            machine coordinates (G53, G28/G30, the home), NaN where there are none.
        cut_min, cut_max: (3,) extents of the feed and arc moves (G1/G2/G3 and
            the feed legs of cycles), work coordinates, NaN without any.
        lines: (3, 2) source lines of the floating minimum and maximum per axis.
        fixed_lines: (3, 2) source lines of the fixed minimum and maximum per
            axis (0: none).
    """

    work_min: np.ndarray
    work_max: np.ndarray
    fixed_min: np.ndarray
    fixed_max: np.ndarray
    cut_min: np.ndarray
    cut_max: np.ndarray
    lines: np.ndarray
    fixed_lines: np.ndarray | None = None
    #: the program's lines that write work offsets (G10 L2/L20), 1-based
    offset_lines: tuple[int, ...] = ()
    #: the program's lines that move in machine coordinates (G53, G28, G30), 1-based
    machine_lines: tuple[int, ...] = ()
    #: the program's lines that select G55..G59.3 (with their words), and its G53/G28/G30
    #: lines, where it selects any (a G55 move stays at G55's offset whatever G54's)
    system_lines: tuple[tuple[int, str], ...] = ()
    system_machine_lines: tuple[int, ...] = ()
    #: the program's G92 lines (with their text, comments dropped) and its G53/G28/G30
    #: lines, where it has any G92 (its coordinates then count from the tool's position)
    g92_lines: tuple[tuple[int, str], ...] = ()
    g92_machine_lines: tuple[int, ...] = ()

    def machine(self, offset_mm: Any) -> tuple[np.ndarray, np.ndarray]:
        """Machine-coordinate extents at work offset ``offset_mm``: the floating
        box moved by the offset, joined with the fixed one."""
        w = np.asarray(offset_mm, dtype=float)
        lo = np.fmin(self.work_min + w, self.fixed_min)
        hi = np.fmax(self.work_max + w, self.fixed_max)
        return lo, hi

    def to_dict(self, offset_mm: Any) -> dict[str, Any]:
        """Both boxes per axis (mm; ``None`` where an axis has none)."""
        lo, hi = self.machine(offset_mm)

        def pair(a: np.ndarray, b: np.ndarray, i: int) -> list[float] | None:
            return None if math.isnan(a[i]) else [round(float(a[i]), 6), round(float(b[i]), 6)]

        return {
            "work_offset_mm": [round(float(v), 6) for v in offset_mm],
            "work_mm": {a: pair(self.work_min, self.work_max, i) for i, a in enumerate(AXES)},
            "machine_mm": {a: pair(lo, hi, i) for i, a in enumerate(AXES)},
            "cutting_mm": {a: pair(self.cut_min, self.cut_max, i) for i, a in enumerate(AXES)},
        }


def program_extents(text: str | bytes, parse: Any, options: Mapping[str, Any]) -> Extents:
    """Extents of a program (see the module doc for floating and fixed).

    Args:
        text: the program.
        parse: ``minimill.gcode.parse_gcode``.
        options: its keyword arguments (``work_offset_mm`` is replaced).
    """
    opts = dict(options)
    opts["work_offset_mm"] = (0.0, 0.0, 0.0)
    base: Program = parse(text, **opts)
    opts["work_offset_mm"] = tuple(float(v) for v in _PROBE_MM)
    probe: Program = parse(text, **opts)
    moves = [m for m in base.moves if m.kind != "dwell"]
    shifted = [m for m in probe.moves if m.kind != "dwell"]
    nan3 = np.full(3, np.nan)
    if not moves:
        return Extents(nan3, nan3, nan3, nan3, nan3, nan3, np.zeros((3, 2), dtype=int))
    lo, hi = swept_boxes(moves)
    ends = np.array([m.end for m in moves])
    ends_p = np.array([m.end for m in shifted])
    # Lines are convex and start where the previous move ended (or at the home,
    # inside the travel): their end points bound them. Arcs float as a whole.
    floats = np.abs(ends_p - ends - _PROBE_MM) < _FOLLOW_TOL_MM
    is_arc = np.array([m.kind in ("arc_cw", "arc_ccw") for m in moves])
    cutting = np.array([m.kind != "rapid" for m in moves])
    line = np.array([m.line for m in moves])
    work_lo = np.where(floats, np.where(is_arc[:, None], lo, ends), np.nan)
    work_hi = np.where(floats, np.where(is_arc[:, None], hi, ends), np.nan)
    fixed = np.where(floats, np.nan, ends)
    lines = np.zeros((3, 2), dtype=int)
    for ax in range(3):
        if not np.all(np.isnan(work_lo[:, ax])):
            lines[ax, 0] = line[int(np.nanargmin(work_lo[:, ax]))]
            lines[ax, 1] = line[int(np.nanargmax(work_hi[:, ax]))]

    def nanmin(a: np.ndarray) -> np.ndarray:
        return np.array([np.nan if np.all(np.isnan(c)) else np.nanmin(c) for c in a.T])

    def nanmax(a: np.ndarray) -> np.ndarray:
        return np.array([np.nan if np.all(np.isnan(c)) else np.nanmax(c) for c in a.T])

    fixed_lines = np.zeros((3, 2), dtype=int)
    for ax in range(3):
        if not np.all(np.isnan(fixed[:, ax])):
            fixed_lines[ax] = line[int(np.nanargmin(fixed[:, ax]))], line[int(np.nanargmax(
                fixed[:, ax]))]
    # A cut's XY box is what it sweeps, from its start (the previous move's end) to its end:
    # a slot's G1 X65 from X-5 cuts X-5..65, not X65 alone (the line's end point, which
    # bounds the whole program only because the previous move's end is in it too). Its
    # start floats where the previous move's end did (the first move starts at the home:
    # fixed). In Z a line's ends stay the box: a plunge from the clearance height cuts only
    # at the depth it reaches.
    start_floats = np.vstack([np.zeros((1, 3), dtype=bool), floats[:-1]])
    start_floats[:, 2] = False
    swept = (is_arc[:, None] | start_floats) & floats
    cut_lo = np.where(cutting[:, None], np.where(swept, lo, work_lo), np.nan)
    cut_hi = np.where(cutting[:, None], np.where(swept, hi, work_hi), np.nan)
    offset_lines, machine_lines = _offset_and_machine_lines(text)
    system_lines, system_machine_lines = _system_lines(text) if fixed_lines.any() else ((), ())
    g92_lines, g92_machine_lines = _g92_lines(text) if fixed_lines.any() else ((), ())
    return Extents(nanmin(work_lo), nanmax(work_hi), nanmin(fixed), nanmax(fixed),
                   nanmin(cut_lo), nanmax(cut_hi), lines, fixed_lines, offset_lines,
                   machine_lines, system_lines, system_machine_lines, g92_lines,
                   g92_machine_lines)


def _g92_lines(text: str | bytes) -> tuple[tuple[tuple[int, str], ...], tuple[int, ...]]:
    """The lines (1-based) that hold a G92 (each with its words, comments dropped), and
    those that move in machine coordinates (G53, G28, G30); both empty where the program
    has no G92. A G92 before any move on its axes (dxf2gcode's and svg2gcode's ``G92 X0
    Y0`` header) makes the tool's position there, the machine's home, the program's zero:
    what follows stays where it is in machine coordinates whatever the work offset."""
    return _word_lines(text, _ANY_G92, lambda bare, words: " ".join(bare.split())
                       if _G92_WORD.search(words) else None)


def _system_lines(text: str | bytes) -> tuple[tuple[tuple[int, str], ...], tuple[int, ...]]:
    """The lines (1-based) that select a coordinate system other than G54 (G55..G59.3),
    each with its word, and the lines that move in machine coordinates (G53, G28, G30);
    both empty where the program selects none of G55..G59.3."""
    return _word_lines(text, _ANY_SYSTEM, lambda bare, words: f"G{m.group(1)}"
                       if (m := _SYSTEM_WORDS.search(words)) is not None else None)


def _word_lines(text: str | bytes, quick: re.Pattern[str],
                pick: Callable[[str, str], str | None]
                ) -> tuple[tuple[tuple[int, str], ...], tuple[int, ...]]:
    """The lines (1-based) for which ``pick(bare, words)`` names something (``bare`` the line
    without comments, ``words`` that without blanks, upper case), each with it, and the lines
    that move in machine coordinates (G53, G28, G30); both empty where ``quick`` finds nothing
    in the raw text (most programs: the scan skipped)."""
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    if not quick.search(text):
        return (), ()
    found: list[tuple[int, str]] = []
    machine: list[int] = []
    for number, raw in enumerate(source_lines(text), 1):
        bare = _COMMENT.sub("", raw).strip()
        words = "".join(bare.split()).upper()
        if (what := pick(bare, words)) is not None:
            found.append((number, what))
        if _MACHINE_WORDS.search(words):
            machine.append(number)
    return tuple(found), tuple(machine)


def _offset_and_machine_lines(text: str | bytes) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The lines (1-based) that write work offsets (G10 L2/L20) and those that move in
    machine coordinates (G53, G28, G30), found in the text: what makes a move stay where
    it is whatever the work offset (the program read once already, so it is valid)."""
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    offsets: list[int] = []
    machine: list[int] = []
    if not _ANY_L2.search(text):  # no G10 L2/L20 anywhere: nothing to name (the usual case)
        return (), ()
    for number, raw in enumerate(source_lines(text), 1):
        words = "".join(_COMMENT.sub("", raw).split()).upper()
        if _G10_L2.search(words):
            offsets.append(number)
        elif _MACHINE_WORDS.search(words):
            machine.append(number)
    return tuple(offsets), tuple(machine)


def _span_text(ext: Extents, frame: Frame, offset: np.ndarray | None) -> str:
    parts = []
    lo, hi = ext.machine(offset if offset is not None else np.zeros(3))
    for i, a in enumerate(AXES):
        if math.isnan(ext.work_min[i]):
            continue
        size = ext.work_max[i] - ext.work_min[i]
        text = f"{a.upper()} {ext.work_min[i]:g}..{ext.work_max[i]:g} ({size:g})"
        if offset is not None:
            text += f" = machine {lo[i]:g}..{hi[i]:g}"
        parts.append(text + f" in {frame.travel_text(i)}")
    return ", ".join(parts)


def fit_offset(ext: Extents, frame: Frame, default_mm: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
    """The work offset (mm) that centres the program's floating extents in the
    travel on every axis: the XY bounding box in the middle of the table, and
    the Z range (program Z0 is the stock top) in the middle of the Z travel, as
    far from both ends as it can be.

    An axis the program never moves in work coordinates keeps ``default_mm``.

    Raises:
        PlacementError: the program is larger than the travel on some axis, or
            its fixed moves (G53, G28/G30) leave the travel: no offset helps.
    """
    offset = np.array(default_mm, dtype=float)
    too_big: list[str] = []
    longer: dict[str, float] = {}  # axis -> the limit (m) that gives the travel it needs
    for i in range(3):
        if math.isnan(ext.work_min[i]):
            continue
        size = ext.work_max[i] - ext.work_min[i]
        travel = frame.max_mm[i] - frame.min_mm[i]
        if size > travel + 1e-9:
            too_big.append(f"{AXES[i].upper()} spans {size:g} mm in a travel of {travel:g} mm")
            longer[AXES[i]] = _longer_limit_m(frame, i, size)
        centre = 0.5 * (frame.min_mm[i] + frame.max_mm[i])
        offset[i] = centre - 0.5 * (ext.work_min[i] + ext.work_max[i])
    if too_big:
        raise PlacementError(
            f"the program does not fit the machine: {'; '.join(too_big)} "
            f"({_span_text(ext, frame, None)}); no work offset can fix that: the part is "
            f"larger than the machine's travel; {_larger_machine_hint(frame, longer)}")
    _check_fixed(ext, frame)
    return offset


def _limit_key(axis: str) -> str:
    """The soft limit that lengthens an axis's travel: X and Y home at the low end of their
    travel and Z at the top, so X and Y grow at their maximum, Z at its minimum (the home
    stays where it is, inside the limits)."""
    return "min_limit_m" if axis == "z" else "max_limit_m"


def _longer_limit_m(frame: Frame, i: int, size_mm: float) -> float:
    """The limit (`_limit_key`, m) that gives axis ``i`` a travel of ``size_mm``, rounded
    outwards to a whole mm."""
    if AXES[i] == "z":
        return math.floor(frame.max_mm[i] - size_mm + 1e-9) / 1e3
    return math.ceil(frame.min_mm[i] + size_mm - 1e-9) / 1e3


def _larger_machine_hint(frame: Frame, longer: Mapping[str, float]) -> str:
    """How to simulate the program on a machine with the travel it needs: the keys, their
    values now and the ones it needs, and the machine file line that sets them."""
    now = {"min_limit_m": frame.min_mm, "max_limit_m": frame.max_mm}
    changes = ", ".join(
        f"{'lower' if a == 'z' else 'raise'} axes.{a}.sled.{_limit_key(a)} "
        f"({now[_limit_key(a)][AXES.index(a)] / 1e3:g} m now) to {v:g} m"
        for a, v in longer.items())
    yaml = ", ".join(f"{a}: {{sled: {{{_limit_key(a)}: {v:g}}}}}" for a, v in longer.items())
    return (f"to simulate it on a larger machine, {changes} in the machine file (a new one "
            f"can hold only `extends: default` and `axes: {{{yaml}}}`) and run it with -m "
            "FILE --fit")


def _check_fixed(ext: Extents, frame: Frame) -> None:
    for i, a in enumerate(AXES):
        lo, hi = ext.fixed_min[i], ext.fixed_max[i]
        if math.isnan(lo):
            continue
        below = lo < frame.min_mm[i] - 1e-9
        if below or hi > frame.max_mm[i] + 1e-9:
            line = None
            if ext.fixed_lines is not None:
                line = int(ext.fixed_lines[i, 0 if below else 1]) or None
            if ext.offset_lines and line is not None and line not in ext.machine_lines:
                raise PlacementError(
                    f"the program sets its own work offsets (G10 L2/L20 on line"
                    f"{'s' if len(ext.offset_lines) > 1 else ''} "
                    f"{lines_text(list(ext.offset_lines), 3)}), so its moves stay where it "
                    f"puts them whatever --fit or --work-offset say: they reach "
                    f"{a.upper()} {lo:g}..{hi:g} mm (line {line}) in machine coordinates, "
                    f"outside the travel {frame.travel_text(i)} mm; remove those G10 lines "
                    "(or give them this machine's offset) to place the program", line)
            if ext.system_lines and line is not None and line not in ext.system_machine_lines:
                first, word = ext.system_lines[0]
                raise PlacementError(
                    f"the program moves in {word} (line {first}), and --fit and --work-offset "
                    f"set G54 only: {word}'s offset is the controller's own (0 here, as in a "
                    "fresh LinuxCNC var file), so its moves reach "
                    f"{a.upper()} {lo:g}..{hi:g} mm (line {line}) in machine coordinates, "
                    f"outside the travel {frame.travel_text(i)} mm; select G54 instead, or set "
                    f"{word}'s offset in the program (G10 L2 P{_system_number(word)} X.. Y.. Z..)",
                    line)
            g92 = [(n, t) for n, t in ext.g92_lines if line is not None and n < line]
            if g92 and line is not None and line not in ext.g92_machine_lines:
                first, words = g92[-1]
                raise PlacementError(
                    f"the program sets its own zero with G92 (line {first}: {words}): from "
                    "there its coordinates count from the tool's position at that line, a machine "
                    "position (the home, where no move came before it), as in LinuxCNC, whatever "
                    f"--fit or --work-offset say: they reach {a.upper()} {lo:g}..{hi:g} mm "
                    f"(line {line}) in machine coordinates, outside the travel "
                    f"{frame.travel_text(i)} mm; on the machine the operator jogs to the part's "
                    "zero before the program runs; to simulate that, delete the G92 word and "
                    "place the program with --fit or --work-offset", line)
            raise PlacementError(
                f"the program's machine-coordinate moves (G53, G28/G30) reach {a.upper()} "
                f"{lo:g}..{hi:g} mm" + (f" (line {line})" if line else "") + ", outside the "
                f"travel {frame.travel_text(i)} mm; no work offset moves them: they are "
                "positions of this machine (G28/G30 go to gcode.g28_*_m/g30_*_m)", line)


def _system_number(word: str) -> int:
    """G10 L2's P of a coordinate system word: G54 1 … G59 6, G59.1 7, G59.2 8, G59.3 9."""
    major, _, minor = word[1:].partition(".")
    return int(major) - 53 + (int(minor) if minor else 0)


def check_fits(ext: Extents, frame: Frame, offset_mm: Any, how: str) -> None:
    """Refuse a program that leaves the travel at ``offset_mm`` (mm), naming its
    extents per axis, the travel and the option that fixes it.

    Args:
        how: where the offset came from, for the message (``"--work-offset"``,
            ``"the machine's work_offset_m"``).
    """
    offset = np.asarray(offset_mm, dtype=float)
    _check_fixed(ext, frame)
    lo, hi = ext.machine(offset)
    out = [i for i in range(3) if not math.isnan(ext.work_min[i])
           and (ext.work_min[i] + offset[i] < frame.min_mm[i] - 1e-9
                or ext.work_max[i] + offset[i] > frame.max_mm[i] + 1e-9)]
    if not out:
        return
    first = {i: int(ext.lines[i, 0] if ext.work_min[i] + offset[i] < frame.min_mm[i]
                    else ext.lines[i, 1]) for i in out}
    line = min(first.values())
    try:
        fix = fit_offset(ext, frame, offset)
    except PlacementError as e:
        raise PlacementError(f"at work offset {_vec(offset)} mm ({how}): {e}", line) from None
    where = "; ".join(f"{AXES[i].upper()} reaches machine {lo[i]:g}..{hi[i]:g} (line {first[i]})"
                      for i in out)
    raise PlacementError(
        f"the program leaves the travel at work offset {_vec(offset)} mm ({how}): {where}; "
        f"program {_span_text(ext, frame, None)} mm; it fits with --fit "
        f"(--work-offset {_vec(fix, sep=',')})", line)


def _vec(v: Any, sep: str = ", ") -> str:
    return sep.join(f"{float(x):.6g}" for x in v)


def parse_offset(text: str) -> tuple[float, float, float]:
    """``--work-offset X,Y,Z`` (mm) as three finite numbers."""
    parts = [p.strip() for p in text.split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise PlacementError(f"--work-offset: expected X,Y,Z in mm (three numbers), got {text!r}")
    return values[0], values[1], values[2]


@dataclass(frozen=True)
class Placement:
    """Where a job runs: the machine with its G54 set, and how it was chosen.

    Attributes:
        machine: the machine, ``work_offset_m`` set to ``offset_mm``.
        offset_mm: the G54 offset used, mm machine coordinates of the program zero.
        how: ``"--fit"``, ``"--work-offset"`` or ``"machine file"``.
        extents: the program's extents (None when neither ``fit`` nor a check needed them).
        stock_note: ``--fit`` placed the program where its cuts mostly miss the machine's
            stock (`stock_miss_note`), else None.
    """

    machine: Any
    offset_mm: tuple[float, float, float]
    how: str
    extents: Extents | None = None
    stock_note: str | None = None


def read_program(source: Any) -> bytes:
    with open(source, "rb") as f:
        return f.read()


def place(source: Any, machine: Any, *, work_offset_mm: Any = None, fit: bool = False,
          extents: bool = False, gcode_options: Mapping[str, Any] | None = None) -> Placement:
    """Choose the work offset of a job.

    Args:
        source: the program's path.
        machine: the machine (its ``work_offset_m`` is the default).
        work_offset_mm: G54 (mm) to use instead of the machine's.
        fit: centre the program in the travel (see `fit_offset`).
        extents: compute the extents even when not fitting.
        gcode_options: more `parse_gcode` options (``tool_table``, ``default_units``...).

    Raises:
        PlacementError: both an offset and ``fit``; a program that cannot be
            placed, or does not fit at ``work_offset_mm`` (one line: its
            extents, the travel, what would fix it).
        minimill.GCodeError: a bad program.
    """
    from minimill.gcode import parse_gcode

    if fit and work_offset_mm is not None:
        raise PlacementError("give either --fit or --work-offset, not both")
    ext = None
    if fit or extents or work_offset_mm is not None:
        ext = program_extents(read_program(source), parse_gcode,
                              {**parse_options(machine), **(gcode_options or {})})
    if fit:
        assert ext is not None
        offset = tuple(float(v) for v in fit_offset(ext, Frame.from_machine(machine),
                                                    machine.work_offset_mm))
        how = "--fit"
    elif work_offset_mm is not None:
        offset = tuple(float(v) for v in work_offset_mm)
        how = "--work-offset"
        assert ext is not None
        check_fits(ext, Frame.from_machine(machine), offset, how)
    else:
        return Placement(machine, tuple(machine.work_offset_mm), "machine file", ext)
    placed = machine.with_values({f"work_offset_m.{a}": v / 1e3 for a, v in zip(AXES, offset,
                                                                               strict=True)})
    placed.name = machine.name  # the same machine; the report gives the offset
    note = stock_miss_note(ext, placed) if fit and ext is not None else None
    return Placement(placed, offset, how, ext, note)  # type: ignore[arg-type]


#: ``--fit`` says where the stock is when less than this share of the cuts' XY box lies over it.
STOCK_MISS_SHARE = 0.5


def _share_over(lo: float, hi: float, s_lo: float, s_hi: float) -> float:
    """The share of ``[lo, hi]`` inside ``[s_lo, s_hi]`` (a point: 1 inside, 0 outside)."""
    if hi - lo <= 0.0:
        return 1.0 if s_lo <= lo <= s_hi else 0.0
    return max(0.0, min(hi, s_hi) - max(lo, s_lo)) / (hi - lo)


def stock_miss_note(ext: Extents, machine: Any) -> str | None:
    """What ``--fit`` tells when it placed a program whose cuts mostly miss the stock: the
    offset moves the program and the stock together (the stock is given in work
    coordinates), so a program drawn away from the stock's corner (centred on its zero, or
    at negative X) still misses it. None when the stock is sized from the program, the
    program has no cuts, or at least `STOCK_MISS_SHARE` of the cuts' XY box (the tool
    centre's path) lies over the stock."""
    if machine.section("stock").get("from_program") or math.isnan(ext.cut_min[0]):
        return None
    from minimill.workpiece import stock_work_mm

    s_lo, s_hi = stock_work_mm(machine)
    share = (_share_over(ext.cut_min[0], ext.cut_max[0], s_lo[0], s_hi[0])
             * _share_over(ext.cut_min[1], ext.cut_max[1], s_lo[1], s_hi[1]))
    if share >= STOCK_MISS_SHARE:
        return None
    w = np.array(machine.work_offset_mm)

    def box(lo: np.ndarray, hi: np.ndarray, axes: int) -> str:
        return " ".join(f"{AXES[i].upper()}{lo[i]:.6g}..{hi[i]:.6g}" for i in range(axes))

    return (f"--fit placed the program's cuts at {box(ext.cut_min, ext.cut_max, 2)} mm in work "
            f"coordinates (machine {box(ext.cut_min + w, ext.cut_max + w, 2)}), but the stock "
            f"stays where the machine file puts it in work coordinates, at "
            f"{box(s_lo, s_hi, 3)} mm (machine {box(s_lo + w, s_hi + w, 3)}; stock.*_m, "
            f"which move with the work offset): only {100 * share:.0f} % of the cuts' XY box "
            "lies over the stock, and the rest cuts air; add --stock-from-program to size the "
            "stock from the program")


def explain_soft_limit(source: Any, machine: Any,
                       gcode_options: Mapping[str, Any] | None = None) -> None:
    """After the planner refused a job (a soft limit, say): raise the one-line
    `PlacementError` of `check_fits` if the program leaves the travel at the
    machine's work offset; return quietly if it does not (the planner's own
    error stands then)."""
    from minimill.gcode import parse_gcode

    try:
        ext = program_extents(read_program(source), parse_gcode,
                              {**parse_options(machine), **(gcode_options or {})})
    except (OSError, ValueError):
        return
    check_fits(ext, Frame.from_machine(machine), machine.work_offset_mm, "the machine's G54")
