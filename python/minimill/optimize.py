"""Feed optimisation (issue 16): choose each line's feed from the physics, rewrite the program.

Method ``physics``: the input is simulated once; from its per-line cutting table
(`minimill.cutting_table.LineTable`) and contour error each cutting line gets the
largest feed under every limit, by the scaling laws of the cutting model at fixed
engagement (radial/axial depth and spindle speed are fixed by the path):

* chip thickness h = f_z·sin φ (eq. 13) and the shearing force F = K·a·h (eq. 12)
  are ∝ the feed per tooth f_z = F/(N·n), so ∝ the feed F. The edge (rubbing)
  term of eq. 12 does not scale, so the linear law over-predicts the force when
  the feed rises (conservative) and under-predicts it when the feed falls — the
  verification pass catches the latter;
* power P = T·ω with T ∝ F at fixed ω: ∝ feed;
* contour error: ∝ feed as a first estimate (the following error of a type-1
  loop is v/Kv), corrected by the verification pass.

So new feed = feed·min_k(limit_k / value_k), capped by ``max_feed`` and the
machine's velocity limit. A line that does not cut (no tooth engagement) gets
that cap. The chip-load and force limits are those of the tool that cuts the line
(:func:`tool_limits`: a Ø3 mm tool of the table breaks at an eighth of the Ø6 mm
machine tool's force); a user's limit holds for every tool.

Splitting: a long straight feed line (≥ :data:`SPLIT_MIN_LENGTH_D` tool diameters)
whose load changes along it — air then stock, a pass that runs out of a cleared
pocket into fresh material — is cut at its engagement changes. Its recorded
cutting force and contour error are binned in windows of half a tool diameter
along the line; neighbouring windows whose peak force stays within a factor
:data:`SPLIT_RATIO` form one piece; pieces shorter than a tool diameter merge into
a neighbour; each boundary moves one window into the lighter piece (the tool's
engagement ramps in over its radius, so the heavier feed covers the ramp). A
piece's chip, force and power are the line's table values scaled by its share of
the line's peak force (∝ law at fixed speed), its contour error its own windows'
peak. The pieces are written as extra ``G1`` lines on the same segment ahead of
the original line (which stays, with its words and comment, as the last piece).

The search: one simulation of the input gives every line's feed in closed form
(no per-line search); one simulation of the rewritten program verifies all of
them; only the lines the verification finds over a limit are corrected, by a
secant through their two measured (feed, value) points (the edge force and the
contour error's floor are the intercepts the ∝ law misses), for at most
``max_passes`` re-simulations. A line whose value does not fall with the feed
(a contour-error transient at a corner that slowing does not remove, chatter),
or that would need a feed below ``min_feed``, keeps at most its input feed and is
reported as infeasible with the reason: never slowed to a crawl. Chatter does not depend on
the feed in the linear stability model (it is set by the axial depth and the
spindle speed, docs/chatter.md).

Method ``curvature`` is the baseline that scales feed by path curvature alone
(the idea of FreeCAD's PR 24287): straights faster, tight arcs and lines into
sharp corners slower; it is verified by the same simulation but not corrected.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill import workpiece
from minimill.config import Machine, tool_force_limit_n
from minimill.cutters import chip_load_max_m, line_cutters
from minimill.gcode.lexer import source_lines
from minimill.job import JobResult, run_job
from minimill.results import Result, plain

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Limit names, their units and the metric they bound.
LIMIT_KEYS: dict[str, str] = {
    "chip_load_mm": "mm",
    "force_n": "N",
    "power_w": "W",
    "contour_error_um": "µm",
}

#: A line whose feed would change by less than this fraction keeps its feed
#: (a program already at its limits comes back unchanged; 2 %, below the spread
#: of the sub-step peak detection between runs at different feeds).
KEEP_FRACTION = 0.02

#: Straight-line boost of the curvature baseline (×1.5) and the arc radius, in tool
#: diameters, below which it slows down (R/(2D)): a heuristic as in the FreeCAD proposal.
CURVATURE_BOOST = 1.5
CURVATURE_REF_DIAMETERS = 2.0
#: Junction angle (rad) above which a line ends in a "sharp corner" (60°).
SHARP_CORNER_RAD = math.pi / 3

#: A straight line is a candidate for splitting from this length, in tool diameters.
SPLIT_MIN_LENGTH_D = 3.0
#: Smallest piece of a split line, in tool diameters (shorter ones merge).
SPLIT_MIN_PIECE_D = 1.0
#: Windows along a line, in tool diameters (half a diameter: the engagement of an
#: end mill changes over its radius, so finer windows resolve nothing more).
SPLIT_WINDOW_D = 0.5
#: Peak-force ratio between neighbouring windows that starts a new piece, and the
#: feed ratio below which two neighbouring pieces merge again (a split that gains
#: less than 25 % on a piece is not worth a line).
SPLIT_RATIO = 1.5
SPLIT_FEED_RATIO = 1.25
#: A secant through two measurements needs feeds this far apart (20 %): closer, the
#: run-to-run spread of a short line's peaks (up to ~5 %) swamps the slope.
SECANT_MIN_STEP = 0.2
#: Consecutive short lines are measured and fed together until they span this many
#: tool diameters (half a diameter, as the windows of a split line).
GROUP_LENGTH_D = 0.5
#: A correction aims this far under the limit (1 %: the re-run of a program at its
#: limits then keeps every feed, KEEP_FRACTION).
TARGET_MARGIN = 0.01
#: A round that would only speed lines up runs a simulation for a gain of at least
#: this share of the cycle time (1 %).
RAISE_MIN_GAIN = 0.01
#: At most this many pieces per line.
SPLIT_MAX_PIECES = 4
#: A piece whose peak recorded force is below this does not cut (N): well below the
#: edge force K_te·a of any engaged tooth (≈ 20 N/mm × axial depth, docs/cutting.md).
AIR_FORCE_N = 1.0


#: Why a metric does not fall with the feed (the linear laws of the module docstring).
_CAUSE: dict[str, str] = {
    "contour_error_um": "a transient at the line's corner or entry that the feed does not set",
    "force_n": "the load is set by the depth of cut (vibration past the stability lobe, "
               "or the edge force), not by the feed",
    "power_w": "the load is set by the depth of cut (vibration past the stability lobe, "
               "or the edge force), not by the feed",
    "chip_load_mm": "the chip is set by the tool's vibration (regeneration), not by the feed",
}


class OptimizeError(ValueError):
    """Input the optimiser cannot rewrite (one line, for the CLI's exit 2)."""


def _section(d: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    sec = d.get(name)
    return sec if isinstance(sec, Mapping) else {}


def default_limits(machine: Machine, spindle_rpm: float | None = None) -> dict[str, float]:
    """Limits from the tool, the spindle and the machine when the user gives none.

    * ``chip_load_mm``: the tool's ``tool.chip_load_max_m`` (the feed per tooth the
      tool maker recommends at most): the machine file's, else its material's
      reference ∝ ``tool.diameter_m`` (`minimill.config.material_chip_load_max_m`;
      76 µm on the default Ø6 mm tool in 7075), the per-line warnings' limit.
    * ``force_n``: the lateral force at which the tool breaks, with its safety factor
      (the ``tool_overload`` fault: π(0.8D)³σ/(32·L·S), docs/cutting.md) when the
      machine has ``tool.rupture_strength_pa``; otherwise 150 N (keeps the deflection
      of the modal tool, 1.34e6 N/m, near 0.1 mm).
    * ``power_w``: the spindle's ``spindle.rated_power_w``, below its rated speed the
      rated torque times ω (a VFD spindle is torque-limited there:
      P = P_rated·n/n_rated at the program's spindle speed ``spindle_rpm``); no
      default without a spindle section.
    * ``contour_error_um``: 50 µm, ±0.05 mm: ISO 2768-1 class f ("fine"), the
      tightest general tolerance a drawing states without a tolerance note, for
      features of 0.5–6 mm, the scale of a mini mill's parts; a path error beyond
      it shows on the part. A line whose contour error does not fall when its feed
      does (a corner transient) is reported, not slowed to a crawl.

    These are the machine tool's; a tool of the table has its own chip load and force
    (:func:`tool_limits`).
    """
    d = machine.to_dict()
    lim = tool_limits(machine)
    spindle = _section(d, "spindle")
    if "rated_power_w" in spindle:
        p = float(spindle["rated_power_w"])
        n_rated = float(spindle.get("rated_speed_rpm", 0.0))
        if spindle_rpm and n_rated > 0 and spindle_rpm < n_rated:
            p *= spindle_rpm / n_rated
        lim["power_w"] = p
    lim["contour_error_um"] = 50.0
    return lim


def tool_limits(machine: Machine, tool: Mapping[str, Any] | None = None) -> dict[str, float]:
    """``chip_load_mm`` and ``force_n`` of a cutter: ``tool`` its ``tool`` section
    (`minimill.cutters.section`: a table tool's diameter, teeth, flutes and stick-out), None
    the machine's tool (:func:`default_limits` says where they come from).

    A table tool of another diameter gets the machine tool's ``tool.chip_load_max_m`` ∝ its
    D (`minimill.cutters.chip_load_max_m`: Harvey Tool's chip loads for carbide end mills
    in aluminium are ∝ D from 1/8 to 3/4 in) and its own breaking force π(0.8D)³σ/(32·L·S)
    from its own D and stick-out L (σ and S are the machine tool's: the same carbide)."""
    mtool = _section(machine.to_dict(), "tool")
    t = mtool if tool is None else tool
    dia = float(t.get("diameter_m", 0.006))
    # tool.chip_load_max_m is always there: its material's ∝ D where the file sets none
    # (config.material_chip_load_max_m), the per-line warnings' limit too
    lim: dict[str, float] = {"chip_load_mm": chip_load_max_m(mtool, t) * 1e3}
    if all(k in t for k in ("rupture_strength_pa", "stick_out_m", "safety_factor")):
        # Bending of the carbide shank at the collet (config.tool_force_limit_n).
        lim["force_n"] = tool_force_limit_n(dia, float(t["stick_out_m"]),
                                            float(t["rupture_strength_pa"]),
                                            float(t["safety_factor"]))
    else:
        lim["force_n"] = 150.0
    return lim


def machine_max_feed(machine: Machine) -> float:
    """The feed cap from the machine, mm/min: the slowest axis's ``limits.max_velocity_m_per_s``."""
    return min(float(machine.axis_dict(a)["limits"]["max_velocity_m_per_s"]) for a in "xyz") * 60e3


@dataclass
class LineMeasure:
    """What a simulation says about one source line (report units)."""

    line: int
    feed: float
    cutting: bool
    values: dict[str, float]
    chatter: bool
    time_s: float = 0.0


_FEED_KINDS = ("feed", "arc_cw", "arc_ccw")


def _still(m: Any) -> bool:
    """A feed move that goes nowhere: a modal-feed block with no axis words (``G1 F200``),
    or axis words naming the point the tool is at. (An arc that ends where it starts is a
    full circle, not a still move.)"""
    return tuple(m.start) == tuple(m.end) and (
        m.kind == "feed" or m.center is None or tuple(m.center) == tuple(m.start))


def still_lines(program: Any) -> set[int]:
    """The lines whose feed moves all go nowhere (:func:`_still`): their F words are not the
    optimiser's to change, and they are not changed lines."""
    moving: set[int] = set()
    still: set[int] = set()
    for m in program.moves:
        if m.kind in _FEED_KINDS:
            (still if _still(m) else moving).add(m.line)
    return still - moving


def _sorted_samples(result: JobResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The recorded samples grouped by line: (order, unique lines, group starts)."""
    sig_line = np.asarray(result.signals.get("line", np.zeros(0)), dtype=np.int64)
    order = np.argsort(sig_line, kind="stable")
    lines, starts = np.unique(sig_line[order], return_index=True)
    return order, lines, np.append(starts, sig_line.size)


def _lines_after_break(result: JobResult) -> tuple[int | None, set[int]]:
    """The line where the job's tool broke (its first ``tool_broken`` fault) and the source
    lines recorded after the break (none when no tool broke)."""
    broken = [f for f in result.report["faults"] if f["kind"] == "tool_broken"
              and f.get("time_s") is not None]
    if not broken:
        return None, set()
    t = np.asarray(result.signals.get("t", np.zeros(0)), dtype=float)
    sig_line = np.asarray(result.signals.get("line", np.zeros(0)), dtype=np.int64)
    after = sig_line[t > float(broken[0]["time_s"])]
    return broken[0].get("line"), {int(ln) for ln in np.unique(after) if ln > 0}


def measure(result: JobResult) -> dict[int, LineMeasure]:
    """Per-line feed, engagement and limit metrics of a simulated job (O(samples))."""
    feeds: dict[int, float] = {}
    for m in result.program.moves:
        if m.kind in _FEED_KINDS and m.feed_mm_min is not None:
            feeds[m.line] = max(feeds.get(m.line, 0.0), float(m.feed_mm_min))
    ce: dict[int, float] = {}
    sig_line = np.asarray(result.signals.get("line", np.zeros(0)), dtype=np.int64)
    sig_ce = np.abs(np.asarray(result.signals.get("contour_error", np.zeros(0)), dtype=float))
    if sig_line.size and sig_ce.size == sig_line.size:
        lines, inv = np.unique(sig_line, return_inverse=True)
        peak = np.zeros(lines.size)
        np.maximum.at(peak, inv, sig_ce)
        ce = {int(ln): float(v) * 1e6 for ln, v in zip(lines, peak, strict=True)}
    rows = {int(r["line"]): r for r in result.lines.rows}
    out: dict[int, LineMeasure] = {}
    for ln, f in feeds.items():
        r = rows.get(ln)
        cutting = bool(r and r["cutting_time_s"] > 0)
        values: dict[str, float] = {"contour_error_um": ce.get(ln, 0.0)}
        if r is not None:
            # The tool maker's chip load is the feed per tooth (as the cutting table's
            # warning reads it); the thickest chip a tooth really cut (regeneration
            # included) is bounded by the same limit. Both ∝ feed.
            chip = float(r["max_chip_um"]) * 1e-3
            values["thickest_chip_mm"] = chip
            values["feed_per_tooth_mm"] = float(r["feed_per_tooth_mm"])
            values["chip_load_mm"] = max(values["feed_per_tooth_mm"], chip)
            # Resultant of the per-axis peaks: ≥ the true peak resultant (conservative).
            values["force_n"] = math.sqrt(r["peak_force_x_n"] ** 2 + r["peak_force_y_n"] ** 2
                                          + r["peak_force_z_n"] ** 2)
            values["power_w"] = float(r["peak_power_w"])
            # End cutting (drilling, plunges) grows with the feed by another law (EdgeLaw).
            cut_t = float(r["cutting_time_s"])
            values["drilling_fraction"] = (float(r.get("drilling_time_s", 0.0)) / cut_t
                                           if cut_t > 0 else 0.0)
        out[ln] = LineMeasure(ln, f, cutting, values, bool(r and r["chatter"]),
                              float(r["time_s"]) if r is not None else 0.0)
    return out


@dataclass(frozen=True)
class EdgeLaw:
    """How a tooth's force and power grow with its chip: eq. (12) with its edge terms.

    Per unit axial depth a tooth cutting a chip h feels F_t = K_t·h + K_te and
    F_r = K_r·h + K_re, so |F|² = A·h² + B·h + C with A = K_t² + K_r²,
    B = 2(K_t·K_te + K_r·K_re), C = K_te² + K_re². A feed scaled by s scales h by s
    (h = f_z·sin φ), the edge terms not at all, so a line's peak force F₀ at its
    thickest chip h₀ becomes F₀·g(s·h₀)/g(h₀), g = √(A h² + B h + C), and its
    power (∝ Σ F_t) P₀·(K_t·s·h₀ + K_te)/(K_t·h₀ + K_te). Solving those for the
    limit gives the feed factor s; a limit below the edge force alone (s ≤ 0) cannot
    be met at any feed. The peak with several teeth in the cut and the axial force
    are left to the verification.
    """

    kt: float
    kr: float
    kte: float
    kre: float
    #: Kienzle's exponent of the end-cutting model (``drilling.mc``): on a line that
    #: mostly drills (the tool's end edges cut), thrust and torque grow as f^(1 − m_c)
    #: with the feed per revolution f (docs/drilling.md), so a limit L over a value V
    #: allows the feed factor (L/V)^(1/(1 − m_c)).
    drill_mc: float = 0.0

    @classmethod
    def of(cls, machine: Machine) -> EdgeLaw:
        mat = _section(machine.to_dict(), "material")
        drill = _section(machine.to_dict(), "drilling")
        return cls(float(mat.get("kt_n_per_m2", 0.0)), float(mat.get("kr_n_per_m2", 0.0)),
                   float(mat.get("edge_kte_n_per_m", 0.0)),
                   float(mat.get("edge_kre_n_per_m", 0.0)),
                   float(drill.get("mc", 0.0)) if drill.get("enabled", False) else 0.0)

    def force_factor(self, h: float, value: float, limit: float) -> float:
        A = self.kt**2 + self.kr**2
        B = 2.0 * (self.kt * self.kte + self.kr * self.kre)
        C = self.kte**2 + self.kre**2
        if A <= 0 or h <= 0:
            return limit / value
        g2 = (A * h * h + B * h + C) * (limit / value) ** 2  # g(s·h)² at the limit
        if g2 <= C:
            return 0.0
        x = (-B + math.sqrt(B * B - 4.0 * A * (C - g2))) / (2.0 * A)
        return x / h

    def power_factor(self, h: float, value: float, limit: float) -> float:
        if self.kt <= 0 or h <= 0:
            return limit / value
        return ((self.kt * h + self.kte) * limit / value - self.kte) / (self.kt * h)


def _ratio(values: Mapping[str, float], limits: Mapping[str, float],
           law: EdgeLaw | None = None) -> tuple[float, str | None]:
    """Largest feed factor under every limit and the binding limit: chip and contour
    error ∝ feed, force and power by ``law`` (∝ feed without one). A factor ≤ 0: the
    limit cannot be met at any feed."""
    best, which = math.inf, None
    h = values.get("thickest_chip_mm", 0.0) * 1e-3
    for k, lim in limits.items():
        v = values.get(k, 0.0)
        if v <= 0:
            continue
        if law is not None and k in ("force_n", "power_w") and \
                values.get("drilling_fraction", 0.0) > 0.5:
            s = (lim / v) ** (1.0 / (1.0 - law.drill_mc))
        elif law is not None and k == "force_n":
            s = law.force_factor(h, v, lim)
        elif law is not None and k == "power_w":
            s = law.power_factor(h, v, lim)
        else:
            s = lim / v
        if s < best:
            best, which = s, k
    return best, which


# ---------------------------------------------------------------- rewriting


def _split_code(line: str) -> list[tuple[bool, int, int]]:
    """Spans (is_code, start, end) of a line: code outside ``(...)`` and after ``;``."""
    spans: list[tuple[bool, int, int]] = []
    i, start, n = 0, 0, len(line)
    while i < n:
        c = line[i]
        if c == "(":
            if i > start:
                spans.append((True, start, i))
            j = line.find(")", i)
            j = n if j < 0 else j + 1
            spans.append((False, i, j))
            i = start = j
            continue
        if c == ";":
            if i > start:
                spans.append((True, start, i))
            spans.append((False, i, n))
            return spans
        i += 1
    if start < n:
        spans.append((True, start, n))
    return spans


def _code(line: str) -> str:
    """The code of a line without comments, upper case, without blanks."""
    return "".join(line[a:b] for c, a, b in _split_code(line) if c).upper().replace(" ", "") \
        .replace("\t", "")


def _fmt_feed(f: float, digits: int = 1) -> str:
    """A feed rounded down (never past the limit it was chosen for)."""
    q = 10.0**digits
    return f"{math.floor(f * q + 1e-9) / q:.{digits}f}".rstrip("0").rstrip(".")


def _skip_value(seg: str, i: int) -> int:
    """End of the value that starts at ``seg[i]``: a number, ``#n``, ``#<name>``,
    ``#[...]`` or a bracketed expression (nested brackets included)."""
    n = len(seg)
    while i < n and seg[i] in " \t":
        i += 1
    if i < n and seg[i] == "[":
        depth = 0
        while i < n:
            depth += {"[": 1, "]": -1}.get(seg[i], 0)
            i += 1
            if depth == 0:
                return i
        return i
    if i < n and seg[i] == "#":
        i += 1
        while i < n and seg[i] == "#":
            i += 1
        if i < n and seg[i] == "<":
            j = seg.find(">", i)
            return n if j < 0 else j + 1
        if i < n and seg[i] == "[":
            return _skip_value(seg, i)
    while i < n and (seg[i].isdigit() or seg[i] in ".+- \t"):
        i += 1
    return i


def _f_word(seg: str) -> tuple[int, int] | None:
    """Span of the F word of a code segment, found word by word (so the letters of a
    ``#<name>`` or of an expression are never taken for it)."""
    i, n = 0, len(seg)
    while i < n:
        c = seg[i]
        if c == "#" or c == "[":
            i = _skip_value(seg, i)
        elif c.isalpha():
            end = _skip_value(seg, i + 1)
            if c in "Ff":
                while end > i + 1 and seg[end - 1] in " \t":  # the blanks after it stay
                    end -= 1
                return i, end
            i = max(end, i + 1)
        else:
            i += 1
    return None


def set_feed(line: str, feed: float, digits: int = 1) -> str:
    """``line`` with its F word set to ``feed`` (replaced if present, else appended
    before any comment; ``digits`` decimals, rounded down); every other word and
    comment kept."""
    spans = _split_code(line)
    for is_code, a, b in spans:
        if is_code:
            seg = line[a:b]
            span = _f_word(seg)
            if span:
                return (line[:a] + seg[:span[0]] + "F" + _fmt_feed(feed, digits)
                        + seg[span[1]:] + line[b:])
    # No F word: append after the last code span.
    code_end = max((b for is_code, _, b in spans if is_code), default=0)
    head = line[:code_end].rstrip()
    if not head:
        return line
    return head + f" F{_fmt_feed(feed, digits)}" + line[len(head):]


#: A line that may be split: only N, G1, plain-number X/Y/Z and F words (anything
#: else — M, S, T, other G codes, expressions, parameters — runs at a point of the
#: block LinuxCNC fixes, so such a line is kept whole).
_SPLITTABLE = re.compile(r"(?:N\d+)?(?:G0*1(?![0-9.]))?(?:[XYZF][-+]?(?:\d+\.?\d*|\.\d+))+")
_AXIS_WORD = re.compile(r"([XYZ])([-+]?(?:\d+\.?\d*|\.\d+))")


@dataclass
class Piece:
    """One piece of a line: it ends at fraction ``t_end`` of the line; ``feed`` mm/min."""

    t_end: float
    feed: float
    #: The limit that set ``feed`` (a key of :data:`LIMIT_KEYS`, ``max_feed`` for the cap,
    #: None for a feed kept or not chosen by a limit).
    limit: str | None = None


def _split_words(code: str, move: Any, scale: float, t: float, digits: int) -> str:
    """The axis words of the point at fraction ``t`` of a straight line (program units).

    In G90 an axis word is the line's end in program coordinates; its start is that
    less the move's machine-coordinate travel (offsets are constant along a line), so
    the point at t is ``word − (1 − t)·Δ/scale``. Axes without a word do not move.
    """
    words = []
    for ax, value in _AXIS_WORD.findall(code):
        i = "XYZ".index(ax)
        delta = (float(move.end[i]) - float(move.start[i])) / scale
        words.append(f"{ax}{float(value) - (1.0 - t) * delta:.{digits}f}")
    return " ".join(words)


def rewrite(text: str, result: JobResult, plan: Mapping[int, list[Piece]],
            header: list[str]) -> tuple[str, dict[int, tuple[int, int]]]:
    """The program with only F words changed or added, and split lines' pieces inserted.

    Walks the feed moves in execution order: a line whose feed changes gets an
    explicit F; a following line that relied on the modal feed gets its original
    F back. Feeds are mm/min; an inch (G20) program gets inch/min. Returns the text
    and, for every output line that is (a piece of) an input line, its
    ``(input line, piece index)``.
    """
    lines = source_lines(text)
    inch = _is_inch(lines)
    scale = 25.4 if inch else 1.0
    set_on: dict[int, float] = {}
    prev_changed = False
    any_changed = False
    moves_of: dict[int, Any] = {}
    for m in result.program.moves:
        # A move that goes nowhere keeps its line as it is: a `G1 F200` that sets the modal
        # feed of the lines after it is neither given a feed nor given its own back.
        if m.kind not in _FEED_KINDS or m.feed_mm_min is None or _still(m):
            continue
        moves_of.setdefault(m.line, m)
        pieces = plan.get(m.line)
        want = pieces[-1].feed if pieces else m.feed_mm_min
        changed = abs(want - m.feed_mm_min) > 1e-9
        split = pieces is not None and len(pieces) > 1
        any_changed |= changed or split
        if changed or prev_changed or split:
            set_on[m.line] = want
        prev_changed = changed
    if not any_changed:
        return text, {i: (i, 0) for i in range(1, len(lines) + 1)}
    head = [f"({h})" for h in header]
    # A program opened by a `%` line keeps it first (LinuxCNC reads nothing before it).
    first = next((i for i, src in enumerate(lines) if src.strip()), None)
    opened = first is not None and lines[first].strip() == "%"
    out: list[str] = [] if opened else head
    origin: dict[int, tuple[int, int]] = {}
    digits = 5 if inch else 4
    fdig = 2 if inch else 1  # feed decimals: 0.1 mm/min, 0.01 in/min
    for i, src in enumerate(lines, start=1):
        pieces = plan.get(i)
        if pieces is not None and len(pieces) > 1:
            code = _code(src)
            for k, p in enumerate(pieces[:-1]):
                out.append(f"G1 {_split_words(code, moves_of[i], scale, p.t_end, digits)} "
                           f"F{_fmt_feed(p.feed / scale, fdig)}")
                origin[len(out)] = (i, k)
            k = len(pieces) - 1
        else:
            k = 0
        out.append(set_feed(src, set_on[i] / scale, fdig) if i in set_on else src)
        origin[len(out)] = (i, k)
        if opened and first is not None and i == first + 1:
            out.extend(head)
    return "\n".join(out) + "\n", origin


def _is_inch(lines: list[str]) -> bool:
    g20 = g21 = False
    for src in lines:
        code = _code(src)
        g20 |= re.search(r"G0*20(?![0-9.])", code) is not None
        g21 |= re.search(r"G0*21(?![0-9.])", code) is not None
    if g20 and g21:
        raise OptimizeError("the program switches between G20 and G21; the optimiser "
                            "rewrites single-unit programs only")
    return g20


def _check_rewritable(lines: list[str]) -> bool:
    """Refuse what an F rewrite would change the meaning of; say whether lines may be split.

    G93 (inverse time) gives F another meaning; G91 (incremental) or polar words make a
    split point depend on more than the line, so such programs are not split.
    """
    splittable = True
    for i, src in enumerate(lines, start=1):
        code = _code(src)
        if re.search(r"G0*93(?![0-9.])", code):
            raise OptimizeError(f"line {i}: inverse-time feed (G93): the optimiser rewrites "
                                "units-per-minute (G94) feeds only")
        if re.search(r"G0*91(?![0-9.])", code) or "@" in code or "^" in code:
            splittable = False
    return splittable


# ---------------------------------------------------------------- result


@dataclass
class OptimizeResult(Result):
    """The optimised program and the side-by-side figures of input and output.

    ``before``/``after``: cycle time (s), the worst value of each limit and its
    line (``after``: the optimised program's line and the input line it came
    from), chatter lines. ``infeasible``: lines that cannot meet a limit at any
    feed ≥ ``min_feed`` with the reason. ``changes``: per changed input line, old
    and new feed (mm/min; the slowest piece of a split line, ``pieces`` lists
    them), largest change first. ``split``: the input lines split and their
    pieces. ``simulations``: how many times a job was simulated (1 for the input +
    re-simulations); ``timings_s``: wall time of the simulations and of the rest.
    ``limits`` are the machine tool's (and the user's); ``tool_limits`` lists each tool of
    the table whose own chip load or force limit differs (its name, first and last line,
    limits), and then a change names its tool (``tool``); every change names the limit that
    set its feed (``limit``: a limit key, ``max_feed``, or None where a feed was kept).
    """

    method: str
    program_text: str
    limits: dict[str, float]
    before: dict[str, Any]
    after: dict[str, Any]
    changes: list[dict[str, Any]]
    infeasible: list[dict[str, Any]]
    simulations: int
    max_feed: float
    min_feed: float
    split: list[dict[str, Any]] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    tool_limits: list[dict[str, Any]] = field(default_factory=list)

    @property
    def cycle_time_saved(self) -> float:
        """Fraction of the input's cycle time saved (negative: longer)."""
        b = self.before["cycle_time_s"]
        return float((b - self.after["cycle_time_s"]) / b) if b > 0 else 0.0

    @property
    def limits_held(self) -> bool:
        """Every limit holds on every cutting line of the optimised program (within
        :data:`KEEP_FRACTION`), no line was reported infeasible and its verifying
        simulation has no fault. A line that cannot meet a limit at any feed keeps the
        program over it, and a faulted run (a crash, a broken tool) holds nothing."""
        if self.infeasible or self.after.get("faults"):
            return False
        # each worst entry is held to its own line's limit (its tool's)
        return all(v["value"] <= v.get("limit", self.limits[k]) * (1 + KEEP_FRACTION)
                   for k, v in self.after["worst"].items() if k in self.limits)

    def to_dict(self) -> dict[str, Any]:
        """The result as plain JSON-ready data (feeds mm/min, times s, report units)."""
        out = plain({f: getattr(self, f) for f in self.__dataclass_fields__})
        out["cycle_time_saved"] = self.cycle_time_saved
        out["limits_held"] = self.limits_held
        return out

    def plot(self, ax: Axes | None = None, **kw: Any) -> Figure:
        """Input and optimised feed per changed line (the figure is returned)."""
        if ax is None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(8, 3.5), layout="constrained")
            a = fig.subplots()
        else:
            a = ax
            root = ax.get_figure(root=True)
            assert root is not None
            fig = root
        ch = sorted(self.changes, key=lambda c: c["line"])
        a.plot([c["line"] for c in ch], [c["old_mm_min"] for c in ch], "o", label="input", **kw)
        a.plot([c["line"] for c in ch], [c["new_mm_min"] for c in ch], "x", label="optimised",
               **kw)
        a.set_xlabel("source line")
        a.set_ylabel("feed [mm/min]")
        a.set_title(f"optimize --method {self.method}: cycle {self.before['cycle_time_s']:.3f} → "
                    f"{self.after['cycle_time_s']:.3f} s")
        a.legend()
        return fig


def _worse(v: float, limit: float | None, entry: Mapping[str, Any]) -> bool:
    """A value ``v`` at its line's ``limit`` is worse than the worst ``entry`` so far: nearer
    its own limit (the plain values where both lines have one limit, or none)."""
    old = entry.get("limit")
    if limit is None or old is None or limit == old:
        return v > entry["value"]
    return v / limit > entry["value"] / old


def summary(result: JobResult, meas: Mapping[int, LineMeasure],
            origin: Mapping[int, tuple[int, int]] | None = None,
            skip: frozenset[int] = frozenset(),
            lim_of: Callable[[int], Mapping[str, float]] | None = None) -> dict[str, Any]:
    """Cycle time, worst value of each limit metric (cutting lines) and chatter.

    ``worst_feasible`` leaves out the input lines in ``skip`` (those reported
    infeasible), ``worst`` is over every cutting line. With ``lim_of`` (input line → the
    limits of its tool), the worst is the line nearest its own limit, which its entry
    gives (``limit``): a Ø3 mm tool's 90 N is worse than a Ø6 mm tool's 500 N.
    """
    worst: dict[str, dict[str, Any]] = {}
    feas: dict[str, dict[str, Any]] = {}
    for m in meas.values():
        if not m.cutting:
            continue
        src = origin[m.line][0] if origin and m.line in origin else m.line
        for k, v in m.values.items():
            if k not in LIMIT_KEYS:
                continue
            limit = lim_of(src).get(k) if lim_of is not None else None
            entry: dict[str, Any] = {"value": round(v, 6), "line": m.line, "input_line": src}
            if limit is not None:
                entry["limit"] = limit
            if k not in worst or _worse(v, limit, worst[k]):
                worst[k] = entry
            if src not in skip and (k not in feas or _worse(v, limit, feas[k])):
                feas[k] = entry
    return {
        "cycle_time_s": float(result.report["cycle_time_s"] or 0.0),
        "worst": worst,
        "worst_feasible": feas,
        "chatter_lines": sorted(m.line for m in meas.values() if m.chatter),
        # the run's faults (kind, line, message): a program that crashes holds no limit
        "faults": [{"kind": f["kind"], "line": f.get("line"), "message": f["message"]}
                   for f in result.report.get("faults", [])],
    }


# ---------------------------------------------------------------- the search


def _simulate(text: str, machine: Machine, name: str,
              gcode_options: dict[str, Any] | None) -> JobResult:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_text(text, encoding="utf-8", errors="surrogateescape")
        return run_job(path, machine, gcode_options=gcode_options)


def _curvature_feeds(result: JobResult, cap: float, dia_of: Callable[[int], float]
                     ) -> dict[int, float]:
    """Curvature-only scaling: ×boost on straights, R/(2D) on tight arcs (D the diameter
    of the line's tool, ``dia_of``, mm), no boost into a sharp corner."""
    moves = [m for m in result.program.moves if m.kind != "dwell"]
    feeds: dict[int, float] = {}
    for i, m in enumerate(moves):
        if m.kind == "rapid" or m.feed_mm_min is None:
            continue
        if m.kind == "feed":
            s = CURVATURE_BOOST
            nxt = moves[i + 1] if i + 1 < len(moves) else None
            if nxt is not None and nxt.kind == "feed":
                a = np.subtract(m.end, m.start)
                b = np.subtract(nxt.end, nxt.start)
                na, nb = np.linalg.norm(a), np.linalg.norm(b)
                if na > 0 and nb > 0:
                    ang = math.acos(max(-1.0, min(1.0, float(a @ b) / (na * nb))))
                    if ang > SHARP_CORNER_RAD:
                        s = 1.0
        else:
            c = np.asarray(m.center, dtype=float)
            r = float(np.linalg.norm(np.subtract(m.start, c)[:2]))
            s = max(0.5, min(CURVATURE_BOOST, r / (CURVATURE_REF_DIAMETERS * dia_of(m.line))))
        f = min(cap, m.feed_mm_min * s)
        feeds[m.line] = min(feeds.get(m.line, math.inf), f)
    return feeds


def _split_candidates(base: JobResult, lines: list[str], dia_of: Callable[[int], float]
                      ) -> dict[int, Any]:
    """Input lines that may be split: one straight feed move, run once, long (in diameters
    of the line's tool, ``dia_of``, mm), plain words."""
    count: dict[int, int] = {}
    for m in base.program.moves:
        count[m.line] = count.get(m.line, 0) + 1
    out: dict[int, Any] = {}
    for m in base.program.moves:
        if m.kind != "feed" or count[m.line] != 1 or m.feed_mm_min is None:
            continue
        length = float(np.linalg.norm(np.subtract(m.end, m.start)))
        if length < SPLIT_MIN_LENGTH_D * dia_of(m.line):
            continue
        code = _code(lines[m.line - 1]) if 0 < m.line <= len(lines) else ""
        if not _SPLITTABLE.fullmatch(code) or not _AXIS_WORD.search(code):
            continue
        out[m.line] = m
    return out


def _profile(base: JobResult, move: Any, idx: np.ndarray, dia_mm: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Window edges (fractions of the line) and each window's peak force (N) and
    contour error (µm) from the recorded samples ``idx`` of the line."""
    if "cutting_force" not in base.signals or idx.size < 4:
        return None
    s = np.asarray(move.start, dtype=float) * 1e-3
    d = np.asarray(move.end, dtype=float) * 1e-3 - s
    L2 = float(d @ d)
    pos = np.asarray(base.signals["commanded"], dtype=float)[idx]
    t = np.clip((pos - s) @ d / L2, 0.0, 1.0)
    force = np.linalg.norm(np.asarray(base.signals["cutting_force"], dtype=float)[idx], axis=1)
    ce = np.abs(np.asarray(base.signals["contour_error"], dtype=float)[idx]) * 1e6
    n = max(1, int(math.sqrt(L2) * 1e3 / (SPLIT_WINDOW_D * dia_mm)))
    w = np.minimum((t * n).astype(np.int64), n - 1)
    fpk = np.full(n, -1.0)
    cpk = np.full(n, -1.0)
    np.maximum.at(fpk, w, force)
    np.maximum.at(cpk, w, ce)
    filled = fpk >= 0
    if not filled.any():
        return None
    centres = (np.arange(n) + 0.5)[filled]
    # A window the tool crossed between two recorded samples: its neighbours' values.
    fpk = np.interp(np.arange(n) + 0.5, centres, fpk[filled])
    cpk = np.interp(np.arange(n) + 0.5, centres, cpk[filled])
    return np.linspace(0.0, 1.0, n + 1), fpk, cpk


def _segments(fpk: np.ndarray, min_windows: int) -> list[list[int]]:
    """Windows grouped into pieces of similar peak force (see the module docstring)."""
    level = np.maximum(fpk, AIR_FORCE_N)
    segs: list[list[int]] = [[0]]
    lo = hi = level[0]
    for i in range(1, level.size):
        nlo, nhi = min(lo, level[i]), max(hi, level[i])
        if nhi / nlo < SPLIT_RATIO:
            segs[-1].append(i)
            lo, hi = nlo, nhi
        else:
            segs.append([i])
            lo = hi = level[i]

    def peak(seg: list[int]) -> float:
        return float(level[seg].max())

    def merge(j: int) -> None:  # segment j into the neighbour whose level is closer
        if j == 0:
            k = 1
        elif j == len(segs) - 1:
            k = j - 1
        else:
            pj = peak(segs[j])
            k = min((j - 1, j + 1), key=lambda m: abs(math.log(peak(segs[m]) / pj)))
        a, b = sorted((j, k))
        segs[a:b + 1] = [segs[a] + segs[b]]

    while len(segs) > 1:
        short = [j for j, sg in enumerate(segs) if len(sg) < min_windows]
        if short:
            merge(min(short, key=lambda j: len(segs[j])))
        elif len(segs) > SPLIT_MAX_PIECES:
            j = min(range(len(segs) - 1),
                    key=lambda j: abs(math.log(peak(segs[j]) / peak(segs[j + 1]))))
            segs[j:j + 2] = [segs[j] + segs[j + 1]]
        else:
            break
    # Each boundary one window into the lighter piece: the heavier feed covers the ramp.
    for j in range(len(segs) - 1):
        a, b = segs[j], segs[j + 1]
        if peak(a) < peak(b) and len(a) > 1:
            b.insert(0, a.pop())
        elif peak(a) > peak(b) and len(b) > 1:
            a.append(b.pop(0))
    return segs


def _piece_feeds(m: LineMeasure, segs: list[list[int]], fpk: np.ndarray, cpk: np.ndarray,
                 edges: np.ndarray, lim: Mapping[str, float], cap: float, law: EdgeLaw
                 ) -> list[tuple[Piece, dict[str, float]]]:
    """Each piece's feed from its share of the line's peak force (∝ law)."""
    top = float(fpk.max())
    out: list[tuple[Piece, dict[str, float]]] = []
    for seg in segs:
        pk = float(fpk[seg].max())
        rel = pk / top if top > 0 else 0.0
        vals = {k: v * rel for k, v in m.values.items() if k != "contour_error_um"}
        vals["contour_error_um"] = float(cpk[seg].max())
        # The feed per tooth is the line's, whatever the engagement.
        vals["feed_per_tooth_mm"] = m.values.get("feed_per_tooth_mm", 0.0)
        vals["chip_load_mm"] = max(vals["feed_per_tooth_mm"], vals.get("thickest_chip_mm", 0.0))
        which: str | None = "max_feed"
        if pk < AIR_FORCE_N:
            f = cap
        else:
            r, which = _ratio(vals, lim, law)
            f = min(cap, m.feed * r)
            which = "max_feed" if f >= cap else which
        out.append((Piece(float(edges[seg[-1] + 1]), f, which), vals))
    # Neighbours whose feeds differ by less than SPLIT_FEED_RATIO: one piece, the slower feed.
    merged = [out[0]]
    for p, v in out[1:]:
        q, w = merged[-1]
        if max(p.feed, q.feed) / min(p.feed, q.feed) < SPLIT_FEED_RATIO:
            merged[-1] = (Piece(p.t_end, *min((p.feed, p.limit), (q.feed, q.limit),
                                               key=lambda fl: fl[0])),
                          {k: max(v.get(k, 0.0), w.get(k, 0.0)) for k in set(v) | set(w)})
        else:
            merged.append((p, v))
    return merged


def _chatter_way_out(base: JobResult, lines: list[int], cache: dict[Any, Any]
                     ) -> tuple[str, dict[str, Any] | None]:
    """The reason for lines that chatter at every feed, with the lobes' numbers where they
    can be had (`minimill.line_lobes.way_out`: the critical depth at the line's speed and the
    spindle speeds at which its depth is below the lobe) and their ``--json`` form. Of a run
    of lines, the deepest; each line's cut read from the job as it ran (its engagement arc,
    `minimill.line_lobes.line_cut`), one lobe diagram per lobe case (kept in ``cache``)."""
    from minimill import line_lobes

    plain_reason = ("chatter at every feed: the axial depth is beyond the stability lobe at "
                    "this spindle speed")
    cuts = [c for ln in lines if (c := line_lobes.line_cut(base, ln)) is not None]
    if not cuts:
        return plain_reason, None
    try:
        found = line_lobes.way_out(base.machine, max(cuts, key=lambda c: c.depth_m), cache)
    except ValueError:  # no tool mode the lobes can be drawn of
        return plain_reason, None
    return found.text(), found.to_dict()


@dataclass
class _Unit:
    """Input lines that share one feed (a run of short lines, a line, or a piece of a
    split line), with what the simulations measured at each feed."""

    lines: list[int]
    piece: Piece
    feed0: float
    history: list[tuple[float, dict[str, float]]]
    infeasible: str | None = None
    #: The limits of the tool that cuts these lines (:func:`_line_limits`).
    lim: Mapping[str, float] = field(default_factory=dict)
    #: Where the lines chatter at every feed: what the lobes say (`minimill.line_lobes`).
    chatter: dict[str, Any] | None = None


def _merge(ms: list[LineMeasure]) -> tuple[bool, bool, dict[str, float]]:
    """Cutting, chatter and the largest value of each metric over some lines."""
    values: dict[str, float] = {}
    for m in ms:
        for k, v in m.values.items():
            values[k] = max(values.get(k, 0.0), v)
    return any(m.cutting for m in ms), any(m.chatter for m in ms), values


def _groups(base: JobResult, meas: Mapping[int, LineMeasure], dia_of: Callable[[int], float],
            solo: set[int], line_lim: Mapping[int, Any] | None = None) -> list[list[int]]:
    """Consecutive feed lines with one input feed, joined until they span
    :data:`GROUP_LENGTH_D` diameters of their tool (``dia_of``, mm; lines of one group are
    cut by tools of one diameter and one set of limits, ``line_lim``: :func:`_line_limits`).

    A CAM polyline of 0.05 mm segments lasts a few tooth passes per line: its per-line
    peaks are whichever tooth passed, so such lines are measured and fed as a run.
    A line run more than once (a loop, a canned cycle) and a split candidate stay alone.
    """
    count: dict[int, int] = {}
    for m in base.program.moves:
        count[m.line] = count.get(m.line, 0) + 1
    groups: list[list[int]] = []
    seen: set[int] = set()
    cur: list[int] = []
    cur_len, cur_feed = 0.0, None

    def close() -> None:
        nonlocal cur, cur_len, cur_feed
        if cur:
            groups.append(cur)
        cur, cur_len, cur_feed = [], 0.0, None

    for m in base.program.moves:
        ln = m.line
        if m.kind not in _FEED_KINDS or ln not in meas:
            close()
            continue
        if ln in seen:
            continue
        seen.add(ln)
        if count[ln] != 1 or ln in solo:
            close()
            groups.append([ln])
            continue
        if cur and (meas[ln].feed != cur_feed or dia_of(ln) != dia_of(cur[-1]) or (
                line_lim and line_lim.get(ln) is not line_lim.get(cur[-1]))):
            close()
        min_len_mm = GROUP_LENGTH_D * dia_of(ln)
        cur.append(ln)
        cur_feed = meas[ln].feed
        cur_len += float(np.linalg.norm(np.subtract(m.end, m.start))) if m.kind == "feed" \
            else min_len_mm
        if cur_len >= min_len_mm:
            close()
    close()
    # Lines measured but never a feed move in the program order above (none expected).
    for ln in meas:
        if ln not in seen:
            groups.append([ln])
    return groups


def _estimate(u: _Unit, values: Mapping[str, float], lim: Mapping[str, float],
              law: EdgeLaw) -> tuple[float, str | None, str | None]:
    """The feed that puts a unit :data:`TARGET_MARGIN` under its binding limit, the
    limit, and why no feed can (or ``None``).

    Per limit: the law of :func:`_ratio` from the last run; once two runs ≥
    :data:`SECANT_MIN_STEP` apart in feed were measured, the secant through the widest
    span instead (it knows the edge force and the contour error's floor). A metric over
    its limit whose secant does not fall to it cannot be met by the feed.
    """
    best, which = math.inf, None
    feed = u.piece.feed
    for k, limit in lim.items():
        v = values.get(k, 0.0)
        if v <= 0:
            continue
        target = limit * (1 - TARGET_MARGIN)
        s, _ = _ratio(values, {k: target}, law)
        fk = feed * s
        pts = sorted((fe, vals.get(k, 0.0)) for fe, vals in u.history)
        hi, lo = pts[-1], pts[0]
        # The chip is ∝ feed (eq. 13, no intercept): its law needs no secant.
        if k != "chip_load_mm" and len(pts) >= 2 and hi[0] - lo[0] >= SECANT_MIN_STEP * hi[0]:
            fs = _secant([hi, lo], target)
            if fs is not None:
                # Over the limit: the safer of the two; under it: the measured slope.
                fk = min(fk, fs) if v > target else fs
            elif v > limit * (1 + KEEP_FRACTION):
                return feed, k, (f"{k} {v:.4g} does not fall to the limit with the feed "
                                 f"(measured at {hi[0]:.4g} and {lo[0]:.4g} mm/min): {_CAUSE[k]}")
        if fk < best:
            best, which = fk, k
    return best, which, None


def result_cycle(result: JobResult) -> float:
    """The simulated job's cycle time, s."""
    return float(result.report["cycle_time_s"] or 0.0)


def _index_units(units: list[_Unit], plan: Mapping[int, list[Piece]]
                 ) -> dict[tuple[int, int], int]:
    """(input line, piece index) → the unit that sets its feed."""
    out: dict[tuple[int, int], int] = {}
    for uid, u in enumerate(units):
        if not u.lines:
            continue  # merged into a neighbour
        ps = plan[u.lines[0]]
        k = next(i for i, p in enumerate(ps) if p is u.piece)
        for ln in u.lines:
            out[(ln, k)] = uid
    return out


def _merge_pieces(plan: dict[int, list[Piece]], units: list[_Unit]) -> bool:
    """Merge neighbouring pieces whose feeds differ by less than :data:`SPLIT_FEED_RATIO`
    (the slower feed for both: never faster anywhere); ``True`` when any merged."""
    owner = {id(u.piece): u for u in units if u.lines}
    merged = False
    for ps in plan.values():
        k = 0
        while k + 1 < len(ps):
            a, b = ps[k], ps[k + 1]
            if max(a.feed, b.feed) / min(a.feed, b.feed) < SPLIT_FEED_RATIO:
                a.t_end, (a.feed, a.limit) = b.t_end, min(
                    (a.feed, a.limit), (b.feed, b.limit), key=lambda fl: fl[0])
                del ps[k + 1]
                gone, kept = owner.get(id(b)), owner.get(id(a))
                if gone is not None:
                    gone.lines = []
                    if kept is not None and gone.infeasible and not kept.infeasible:
                        kept.infeasible = gone.infeasible
                if kept is not None:
                    kept.history = []  # it spans more of the line now
                merged = True
            else:
                k += 1
    return merged


def _secant(points: list[tuple[float, float]], limit: float) -> float | None:
    """The feed where a metric measured at ``points`` (feed, value) meets ``limit``:
    the line through the two points (value = a + b·feed); ``None`` when the
    metric does not fall with the feed (b ≤ 0) or its floor a is at the limit."""
    (f1, v1), (f2, v2) = points[-2], points[-1]
    if abs(f2 - f1) < 1e-9 * max(f1, f2):
        return None
    b = (v2 - v1) / (f2 - f1)
    a = v2 - b * f2
    if b <= 0 or a >= limit:
        return None
    return (limit - a) / b


def _differs(a: float, b: float) -> bool:
    """Two limits differ beyond the rounding of a diameter read in mm or m."""
    return abs(a - b) > 1e-9 * abs(b)


def own_limits(tool: Mapping[str, Any], lim: Mapping[str, float]) -> dict[str, float]:
    """The limits of an entry of ``OptimizeResult.tool_limits`` that are its own: those that
    differ from the machine tool's ``lim`` (what the summary and the header print)."""
    return {k: v for k, v in tool["limits"].items() if k not in lim or _differs(v, lim[k])}


def _line_limits(cutters: Mapping[int, tuple[str, dict[str, Any]]], machine: Machine,
                 lim: dict[str, float],
                 user: Mapping[str, float]
                 ) -> tuple[dict[int, dict[str, float]], list[dict[str, Any]], dict[int, str]]:
    """The limits of the lines (``cutters``: :func:`minimill.cutters.line_cutters`) cut by a
    tool of the table whose own (:func:`tool_limits`)
    are not the machine tool's ``lim``: per such line its limits (``lim`` with that tool's
    chip load and force; a limit the user gave, ``user``, holds for every tool), and per
    such tool its name, the span of its lines and its limits. A line absent is held to
    ``lim``; each tool's dict is one object shared by its lines. Last, the name of each
    line's tool of the table (`minimill.cutters.short_name`; absent: the machine's tool)."""
    of: dict[str, dict[str, float] | None] = {}
    lines: dict[str, list[int]] = {}
    out: dict[int, dict[str, float]] = {}
    names: dict[int, str] = {}
    for ln, (name, section) in sorted(cutters.items()):
        names[ln] = name
        if name not in of:
            own = {**lim, **{k: v for k, v in tool_limits(machine, section).items()
                             if k not in user}}
            of[name] = own if any(_differs(v, lim[k]) for k, v in own.items()) else None
        t = of[name]
        if t is not None:
            out[ln] = t
            lines.setdefault(name, []).append(ln)
    tools = [{"tool": name, "first_line": ls[0], "last_line": ls[-1], "limits": of[name]}
             for name, ls in lines.items()]
    return out, tools, names


def optimize(
    job: str | os.PathLike[str],
    machine: Machine | None = None,
    *,
    limits: Mapping[str, float] | None = None,
    max_feed: float | None = None,
    min_feed: float = 10.0,
    method: str = "physics",
    max_passes: int = 4,
    split: bool = True,
    gcode_options: dict[str, Any] | None = None,
) -> OptimizeResult:
    """Optimise the feeds of a G-code file; see the module docstring.

    ``limits`` override :func:`default_limits` key by key (keys :data:`LIMIT_KEYS`);
    ``max_feed``/``min_feed`` in mm/min (``max_feed`` is further capped by the
    machine's velocity limit). ``machine`` is the placed machine (its
    ``work_offset_m`` as ``simulate --fit`` sets it); ``gcode_options`` go to the
    interpreter as in `run_job`. ``split``: cut long lines at their engagement
    changes (method ``physics``).
    """
    import time

    t_start = time.perf_counter()
    t_sim = 0.0
    machine = machine or Machine.default()
    if method not in ("physics", "curvature"):
        raise OptimizeError(f"unknown method {method!r} (physics, curvature)")
    for k, v in (limits or {}).items():
        if k not in LIMIT_KEYS:
            raise OptimizeError(f"unknown limit {k!r} ({', '.join(LIMIT_KEYS)})")
        if not (math.isfinite(v) and v > 0):
            raise OptimizeError(f"limit {k} must be a positive number, got {v}")
    cap = machine_max_feed(machine)
    if max_feed is not None:
        cap = min(cap, float(max_feed))
    if not (min_feed > 0 and min_feed <= cap):
        raise OptimizeError(f"--min-feed {min_feed} must be in (0, {cap:g}] mm/min")
    path = Path(job)
    text = path.read_bytes().decode("utf-8", errors="surrogateescape")
    src_lines = source_lines(text)
    can_split = _check_rewritable(src_lines) and split and method == "physics"
    t0 = time.perf_counter()
    base = run_job(path, machine, gcode_options=gcode_options)
    t_sim += time.perf_counter() - t0
    sims = 1
    rpm = [abs(m.spindle_rpm) for m in base.program.moves if m.kind in _FEED_KINDS
           and m.spindle_rpm]
    lim = default_limits(machine, spindle_rpm=max(rpm) if rpm else None)
    user = {k: float(v) for k, v in (limits or {}).items()}
    lim.update(user)
    # Each line is held to the limits of the tool that cuts it (a Ø3 mm tool breaks at an
    # eighth of a Ø6 mm one's force at the same stick-out); lines absent: the machine tool's.
    cutters_of_lines = line_cutters(base.program, machine)
    line_lim, tool_lims, tool_names = _line_limits(cutters_of_lines, machine, lim, user)

    def lim_of(ln: int) -> dict[str, float]:
        return line_lim.get(ln, lim)

    meas0 = measure(base)
    before = summary(base, meas0, lim_of=lim_of)
    plan: dict[int, list[Piece]] = {}
    # Lengths in tool diameters (split candidates, windows, groups, the curvature's radius)
    # are the diameters of the tool that cuts the line (a table tool's, else the machine's).
    dia_mm = float(machine.to_dict()["tool"]["diameter_m"]) * 1e3
    line_dia = {ln: float(sec["diameter_m"]) * 1e3 for ln, (_, sec) in cutters_of_lines.items()}

    def dia_of(ln: int) -> float:
        return line_dia.get(ln, dia_mm)

    law = EdgeLaw.of(machine)
    units: list[_Unit] = []
    way_outs: dict[Any, Any] = {}  # the rigid run and lobe diagrams (_chatter_way_out)
    # Lines without motion (a modal `G1 F200`, a move to where the tool is) are left alone.
    still = still_lines(base.program)
    # Feed moves at a stopped spindle: no chip, so they look like air, but a cut there is a
    # crash (the job's spindle_off_in_cut fault); their feeds are not the optimiser's to set.
    stopped = {m.line for m in base.program.moves
               if m.kind in _FEED_KINDS and m.spindle_rpm == 0.0} - still
    # Cutting moves below the stock's top that miss this set-up's stock (a program whose origin
    # is not the block's corner) cut air here but are meant to cut: at the machine's speed they
    # would feed at 15 m/min into the real part. Their feeds are kept too.
    beside = set(workpiece.lines_beside_the_stock(base.program, machine)) - stopped
    # Lines run after the tool broke in the input's simulation cut nothing there either: what
    # they would cut with a whole tool is not known, so they are not air (a broken tool's
    # job ran at 15 m/min from its break on).
    broken = _lines_after_break(base)
    kept_broken: set[int] = set()
    if method == "curvature":
        plan = {ln: [Piece(1.0, f)] for ln, f in _curvature_feeds(base, cap, dia_of).items()
                if ln not in stopped and ln not in still}
    else:
        cands = _split_candidates(base, src_lines, dia_of) if can_split else {}
        order, sample_lines, starts = _sorted_samples(base)
        group = {int(ln): (int(starts[i]), int(starts[i + 1]))
                 for i, ln in enumerate(sample_lines)}
        for members in _groups(base, meas0, dia_of, set(cands), line_lim):
            members = [ln for ln in members if ln not in still]
            if not members:
                continue
            cutting, chatter, values = _merge([meas0[ln] for ln in members])
            feed0 = meas0[members[0]].feed
            ulim = lim_of(members[0])
            unit = _Unit(members, Piece(1.0, feed0), feed0, [(feed0, values)], lim=ulim)
            if not cutting:
                # air runs at the machine's speed; a feed at a stopped spindle, or after the
                # tool broke, keeps its feed
                after_break = broken[1].intersection(members)
                kept_broken |= after_break
                unit.piece.feed = (feed0 if stopped.intersection(members) or after_break
                                   or beside.intersection(members) else cap)
                unit.piece.limit = "max_feed" if unit.piece.feed == cap else None
            elif chatter:
                unit.infeasible, unit.chatter = _chatter_way_out(
                    base, [ln for ln in members if meas0[ln].chatter], way_outs)
            else:
                r, which = _ratio(values, ulim, law)
                f = min(cap, feed0 * r)
                if which is not None and (r <= 0 or feed0 * r < min_feed):
                    unit.infeasible = (
                        f"{which} {values[which]:.4g}: the edge (rubbing) term of eq. (12) "
                        "alone passes the limit at this depth of cut, at any feed" if r <= 0
                        else f"{which} {values[which]:.4g} needs a feed of {feed0 * r:.3g} "
                        f"mm/min, below --min-feed {min_feed:g}; the line keeps its feed")
                    others = {k: v for k, v in ulim.items() if k != which}
                    r2, _ = _ratio(values, others, law)
                    unit.piece.feed = max(min_feed, min(feed0, feed0 * r2))
                    units.append(unit)
                    for ln in members:
                        plan[ln] = [unit.piece]
                    continue
                ln = members[0]
                if len(members) == 1 and ln in cands and ln in group:
                    a, b = group[ln]
                    prof = _profile(base, cands[ln], order[a:b], dia_of(ln))
                    if prof is not None:
                        edges, fpk, cpk = prof
                        min_w = max(1, round(SPLIT_MIN_PIECE_D / SPLIT_WINDOW_D))
                        cut = _piece_feeds(meas0[ln], _segments(fpk, min_w), fpk, cpk,
                                           edges, ulim, cap, law)
                        if len(cut) > 1:
                            plan[ln] = [p for p, _ in cut]
                            for p in plan[ln]:
                                p.feed = max(p.feed, min_feed)
                                units.append(_Unit([ln], p, feed0, [], lim=ulim))
                            continue
                unit.piece.feed = feed0 if abs(f - feed0) <= KEEP_FRACTION * feed0 else f
                unit.piece.limit = "max_feed" if f >= cap else which
            units.append(unit)
            for ln in members:
                plan[ln] = [unit.piece]
    unit_of = _index_units(units, plan)

    def header() -> list[str]:
        h = [f"minimill optimize --method {method}: feeds rewritten from {path.name}; "
             "only F words changed or added"
             + ("; long lines split at their engagement changes" if any(
                 len(p) > 1 for p in plan.values()) else ""),
             "limits: " + ", ".join(f"{k}={v:g}" for k, v in lim.items())
             + f"; feeds {min_feed:g}..{cap:g} mm/min"]
        # the tools of the table held to their own: only what differs from the line above
        h += [f"{t['tool']} lines {t['first_line']}-{t['last_line']}: " + ", ".join(
            f"{k}={v:g}" for k, v in own_limits(t, lim).items()) for t in tool_lims]
        sp = [f"{ln} into {len(p)}" for ln, p in sorted(plan.items()) if len(p) > 1]
        if sp:
            h.append("split input lines: " + ", ".join(sp))
        # A comment cannot hold parentheses (LinuxCNC: nested comment).
        return [x.replace("(", "[").replace(")", "]") for x in h]

    out_text, origin = rewrite(text, base, plan, header())
    result = base
    if out_text != text:
        t0 = time.perf_counter()
        result = _simulate(out_text, machine, path.name, gcode_options)
        t_sim += time.perf_counter() - t0
        sims += 1
        rounds = max_passes - 1 if method == "physics" else 0
        for rnd in range(rounds):
            # Every round may slow a line; all but the last may also speed one up (the
            # last simulation must verify every raise).
            may_raise = rnd < rounds - 1
            slowed = False
            raises: list[tuple[_Unit, float, str | None]] = []
            gain = 0.0
            by_unit: dict[int, list[LineMeasure]] = {}
            for out_ln, m in measure(result).items():
                owner = unit_of.get(origin.get(out_ln, (0, 0)))
                if owner is not None:
                    by_unit.setdefault(owner, []).append(m)
            for uid, ms in by_unit.items():
                u = units[uid]
                cutting, _, values = _merge(ms)
                if u.infeasible or not cutting:
                    continue
                u.history.append((u.piece.feed, values))
                f, which, bad = _estimate(u, values, u.lim, law)
                if bad is not None:
                    u.infeasible = bad
                    # Back to the input's feed, or what the other limits allow there.
                    r2, _ = _ratio(values, {k: v for k, v in u.lim.items() if k != which}, law)
                    u.piece.feed = max(min_feed, min(u.feed0, u.piece.feed * r2))
                    u.piece.limit = None
                    slowed = True
                    continue
                if which is None:
                    continue
                held: str | None = "max_feed" if f >= cap else which  # what sets the feed
                f = min(f, cap)
                cur = u.piece.feed
                if f < cur * (1 - KEEP_FRACTION):
                    pass
                elif may_raise and f > cur * (1 + KEEP_FRACTION):
                    raises.append((u, f, held))
                    gain += sum(m.time_s for m in ms) * (1 - cur / f)
                    continue
                else:
                    continue
                if f < min_feed:  # reported, not crawled: the input's feed (or the others')
                    u.infeasible = (f"{which} {values[which]:.4g} needs a feed below "
                                    f"--min-feed {min_feed:g} mm/min; the line keeps its feed")
                    r2, _ = _ratio(values, {k: v for k, v in u.lim.items() if k != which}, law)
                    f = max(min_feed, min(u.feed0, cur * r2))
                    held = None
                u.piece.feed, u.piece.limit = f, held
                slowed = True
            # Speeding up is worth a simulation only for ≥ 1 % of the cycle (or when the
            # round simulates anyway).
            if raises and (slowed or gain >= RAISE_MIN_GAIN * result_cycle(result)):
                for u, f, held in raises:
                    u.piece.feed, u.piece.limit = f, held
                slowed = True
            # Pieces of a split line whose feeds came together: one piece, the slower feed.
            if _merge_pieces(plan, units):
                unit_of = _index_units(units, plan)
                slowed = True
            if not slowed:
                break
            out_text, origin = rewrite(text, base, plan, header())
            t0 = time.perf_counter()
            result = _simulate(out_text, machine, path.name, gcode_options)
            t_sim += time.perf_counter() - t0
            sims += 1
        if method == "physics":
            # What the last simulation still finds over a limit is reported, never hidden.
            final: dict[int, list[LineMeasure]] = {}
            for out_ln, m in measure(result).items():
                owner = unit_of.get(origin.get(out_ln, (0, 0)))
                if owner is not None:
                    final.setdefault(owner, []).append(m)
            for owner, ms in final.items():
                u = units[owner]
                cutting, _, values = _merge(ms)
                if u.infeasible or not cutting:
                    continue
                over = [k for k, v in u.lim.items()
                        if values.get(k, 0.0) > v * (1 + KEEP_FRACTION)]
                if over:
                    k = over[0]
                    u.infeasible = (f"{k} {values[k]:.4g} still over the limit at "
                                    f"{u.piece.feed:.4g} mm/min after {sims - 1} simulations of "
                                    f"the rewritten program (max_passes {max_passes})")
    infeasible: list[dict[str, Any]] = [
        {"line": u.lines[0], "lines": u.lines, "reason": u.infeasible, "chatter": u.chatter}
                  for u in units if u.infeasible and u.lines]
    infeasible.sort(key=lambda d: d["line"])
    skip = frozenset(ln for d in infeasible for ln in d["lines"])
    after = summary(result, measure(result), origin, skip, lim_of)
    before["worst_feasible"] = summary(base, meas0, None, skip, lim_of)["worst_feasible"]
    changes = []
    for ln, m in meas0.items():
        pieces = plan.get(ln)
        if not pieces:
            continue
        new = min(p.feed for p in pieces)
        if len(pieces) == 1 and abs(new - m.feed) <= 1e-9:
            continue
        worst = max((p.feed for p in pieces), key=lambda f: abs(math.log(f / m.feed)))
        slowest = min(pieces, key=lambda p: p.feed)
        c: dict[str, Any] = {"line": ln, "old_mm_min": m.feed, "new_mm_min": round(new, 3),
                             "ratio": round(worst / m.feed, 4), "limit": slowest.limit}
        if tool_lims:
            # which tool's limits held it: its own, or the machine tool's
            c["tool"] = tool_names.get(ln, "the machine's tool")
        if len(pieces) > 1:
            c["pieces"] = [{"to": round(p.t_end, 4), "feed_mm_min": round(p.feed, 3)}
                           for p in pieces]
        changes.append(c)
    changes.sort(key=lambda c: abs(math.log(c["ratio"])), reverse=True)
    split_lines = [{"line": c["line"], "pieces": c["pieces"]} for c in
                   sorted(changes, key=lambda c: c["line"]) if "pieces" in c]
    total = time.perf_counter() - t_start
    timings = {"total": round(total, 3), "simulation": round(t_sim, 3),
               "search": round(total - t_sim, 3)}
    notes = []
    if stopped:
        kept = sorted(stopped)
        shown = ", ".join(str(ln) for ln in kept[:5]) + (
            f" and {len(kept) - 5} more" if len(kept) > 5 else "")
        notes.append(f"line{'s' if len(kept) > 1 else ''} {shown} feed with the spindle "
                     "stopped: their feeds are kept (a cut there is a crash, not air)")
    if beside:
        kept = sorted(beside)
        shown = ", ".join(str(ln) for ln in kept[:5]) + (
            f" and {len(kept) - 5} more" if len(kept) > 5 else "")
        notes.append(f"line{'s' if len(kept) > 1 else ''} {shown} cut below the stock's top "
                     "outside the stock (air in this set-up, meant to cut): their feeds are "
                     "kept; --stock-from-program sizes the stock from the program")
    kept_after = sorted(kept_broken)
    if kept_after:
        shown = ", ".join(str(ln) for ln in kept_after[:5]) + (
            f" and {len(kept_after) - 5} more" if len(kept_after) > 5 else "")
        notes.append(f"the tool broke on line {broken[0]} in the input's simulation: "
                     + (f"lines {shown} after it cut nothing there, so they start from their "
                        "input feeds" if len(kept_after) > 1 else f"line {shown} after it cut "
                        "nothing there, so it starts from its input feed")
                     + f", not the machine's {cap:g} mm/min (what a whole tool cuts there is "
                     "not known)")
    return OptimizeResult(method, out_text, lim, before, after, changes, infeasible, sims,
                          cap, min_feed, split_lines, timings, notes, tool_lims)
