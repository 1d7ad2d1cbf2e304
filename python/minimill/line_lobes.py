"""A job line's stability lobes: the cut it is (its lobe case) and the way out of its chatter.

A line that chatters at every feed (``minimill optimize``) chatters because its axial depth
is beyond the lobe at its spindle speed. The feed moves the lobe only through the edge
force's end-of-cut pulse (docs/cutting.md, "The edge force in the lobes"), and slowly: as
``1/f_z`` in a term of the order of the shear's. What a process engineer can change is the
depth or the speed, so the line's lobe case is read from the
simulation of the job and the lobes (`minimill.chatter`, the semi-discretization of
``minimill lobes``, of the same tool, material and mode: `LobeConfig.from_machine`) give
the critical depth at the line's speed and the speeds, within the spindle's range, at which
the line's depth is below the lobe.

The line's lobe case, from the job's per-line table (`minimill.cutting_table`, the core's
engagement arc: `cutting::lines::EngagedArc`):

- spindle speed: the line's programmed S (its moves' ``spindle_rpm``);
- axial depth: the deepest axial engagement of a cutting tooth on the line (the table's
  ``axial_depth_mm``, read from the stock's height map where the tooth cut: a second
  layer's depth is its own, not the depth below the stock's top);
- tool: the tool in the spindle on the line (`minimill.cutters.own_entry`: a table tool's
  diameter, teeth, stick-out and its beam-scaled mode, or the machine's tool);
- feed per tooth: the line's (the table's ``feed_per_tooth_mm``); with the material's edge
  coefficients it puts the edge force's end-of-cut pulse in the lobes
  (`minimill.chatter.CutParams.has_edge_force`);
- radial immersion and milling direction: from the widest arc of immersion angles a tooth
  cut on the line (the table's ``entry_angle_deg``, ``exit_angle_deg``, Altintas' φ in the
  commanded feed's frame), :func:`arc_cut`. The extremes of the arc, not a mean: a
  chattering tool leaves the cut for part of each vibration, mostly where the chip is thin,
  which biases any mean (the mean force of a chattering slot read as 73 % down milling,
  session 30), while every angle of the arc is still cut on some revolution. So the job is
  read as it ran, without a second simulation with a rigid tool (until session 31 the arc
  was fitted to the mean force of such a re-run).
"""

from __future__ import annotations

import math
import shlex
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from minimill.config import Machine
    from minimill.job import JobResult
    from minimill.program import Tool

#: The lowest spindle speed searched, as a fraction of ``spindle.rated_speed_rpm``: a
#: desktop VFD spindle's usual lowest, 100 of its 400 Hz (the machine file has no key for it).
LOWEST_SPEED_FRACTION = 0.25
#: A speed is advised where its critical depth is at least this much over the line's depth,
#: and a depth at most the critical one over it: the lobes are linear, the job's cut (minimum
#: chip, tool leaving the cut, the entry located to a quarter sub-step) is not quite. With the
#: edge force's end-of-cut pulse in the lobes (session 34) the default tool's job starts to
#: chatter at 0.89–1.18× their critical depth in a/D 0.25 up milling at S10000–S21200 and at
#: 0.98–1.11× in a slot at S21200 (the core's
#: ``job_cutting_chatter_agrees_with_the_lobes_with_the_edge_force``); down milling at a/D
#: 0.25 is quieter than its lobe (from 1.3–1.9×). Until session 33 it was 1.1.
MARGIN = 1.25
#: Speeds of the zero-order diagram the bands are searched on, over the spindle's range.
ZOA_SPEEDS = 4000
#: Half-width (rpm) and speeds of the semi-discretization's search about the zero-order
#: diagram's highest (`way_out`): the zero order places a crest up to ≈ 130 rpm off with the
#: edge force's pulse; 11 speeds 50 rpm apart, ≈ 0.9 s on the default tool's 2-DOF cut.
CREST_SEARCH_RPM = 250.0
CREST_STEPS = 11
#: Lobe cases (tool, speed, direction, a quarter of the diameter) of a chattering job that
#: `chatter_advice` weighs, those that chattered longest first: a critical depth each,
#: 0.07–0.3 s of the default tool's 2-DOF semi-discretization.
ADVICE_CASES = 3


@dataclass(frozen=True)
class LineCut:
    """A job line as a lobe case (see the module doc); ``tool`` its table entry (None: the
    machine's tool); ``feed_per_tooth_m`` its feed per tooth (0: the lobes without the edge
    force's pulse)."""

    line: int
    rpm: float
    depth_m: float
    radial_immersion: float
    milling: str
    tool: Tool | None
    feed_per_tooth_m: float = 0.0
    #: where ``tool``'s entry comes from (`Program.tool_sources`): ``table`` (a tool table, the
    #: machine file's ``tools:``), ``declared`` (the program's comments or its G10 L1); and the
    #: program's file (its ``source``), for the diagram's command
    tool_source: str = "table"
    program_file: str = ""


def line_depths(result: JobResult, numbers: np.ndarray) -> np.ndarray:
    """Axial depth of cut per line (the per-line table's ``axial_depth_mm``: the deepest
    axial engagement of a tooth that cut with the feed in XY), m; 0 where none did."""
    depth = {int(r["line"]): float(r.get("axial_depth_mm") or 0.0) * 1e-3
             for r in result.lines.rows}
    return np.array([depth.get(int(n), 0.0) for n in numbers], dtype=float)


#: How far beyond the minimum chip's angle an arc's end still counts as at its limit (0 or
#: π), rad: the chip there is the feed's plus the regeneration's, and the table's angles are
#: within half a sample step (0.4° for the default tool at S10000, 2° for the rigid one's).
END_TOLERANCE_RAD = math.radians(3.0)


def wall_resolution_rad(cell_m: float, radius_m: float) -> float:
    """The angle from the free side's limit (0 or π) within which the height map cannot
    tell the stock from the wall the tool itself is cutting, rad: the probe there lies
    within a cell of that wall until ``R (1 − cos φ) ≥ c``, ``arccos(1 − c/R)`` (10.5° for
    the default 50 µm cells and the Ø6 mm tool: the rigid tool's up milling reads its
    entry at 8° on a 4° grid at S10000)."""
    return math.acos(max(-1.0, 1.0 - cell_m / radius_m)) if radius_m > 0 else 0.0


def arc_cut(entry_rad: float, exit_rad: float, min_chip_m: float = 0.0,
            feed_per_tooth_m: float = 0.0, wall_rad: float = 0.0) -> tuple[float, str]:
    """``(radial immersion a/D, "up" | "down")`` of a cut whose teeth cut from ``entry_rad``
    to ``exit_rad`` (Altintas' φ: up milling ``[0, arccos(1 − 2a)]``, down milling
    ``[π − arccos(1 − 2a), π]``, a slot ``[0, π]``).

    A tooth's chip is about ``f_z sin φ``, so below the minimum chip ``h_min`` it does not
    cut: an end at the stock's free side (up milling's entry, down milling's exit) lies at
    ``arcsin(h_min/f_z)`` from 0 or π, not at it. An end within that (and
    :data:`END_TOLERANCE_RAD`, and of the height map's resolution at the wall, ``wall_rad``,
    :func:`wall_resolution_rad`) of its limit is taken at the limit; the other end is where
    the material is, and gives a/D: ``(1 − cos φ_ex)/2`` in up milling, ``(1 + cos φ_st)/2``
    in down milling. Both at their limits: a slot (a/D 1, "down"). Neither (a tool inside a
    wider face, a corner): the end nearer its limit decides the direction."""
    ratio = min_chip_m / feed_per_tooth_m if feed_per_tooth_m > 0 else 0.0
    slack = max(math.asin(ratio) if ratio < 1.0 else 0.5 * math.pi, wall_rad) + END_TOLERANCE_RAD
    entry_gap, exit_gap = entry_rad, math.pi - exit_rad
    at_entry, at_exit = entry_gap <= slack, exit_gap <= slack
    if at_entry and at_exit:
        return 1.0, "down"
    up = at_entry or (not at_exit and entry_gap <= exit_gap)
    a = (1.0 - math.cos(exit_rad)) / 2.0 if up else (1.0 + math.cos(entry_rad)) / 2.0
    return min(1.0, max(0.01, round(a, 3))), "up" if up else "down"


def programmed_feed_per_tooth_m(program: Any, line: int, teeth: int) -> float:
    """The feed per tooth line ``line`` programs, m: its feed moves' highest F over the teeth
    and its spindle speed, ``F/(N·n)`` (0: no feed move at a turning spindle). The per-line
    table's is the feed the tool had while it cut, lower where it cut only while accelerating
    (a tool broken early in the line)."""
    from minimill.program import KIND_CODES

    if program.move_count() == 0 or teeth <= 0:
        return 0.0
    cols = program.columns()
    rpms = np.abs(np.asarray(program.state_column("spindle_rpm"), dtype=float))
    rows = np.flatnonzero((np.asarray(cols.line) == line) & (cols.code != KIND_CODES["rapid"])
                          & np.isfinite(cols.feed) & (rpms > 0))
    # F mm/min over N teeth at n rev/min: mm a tooth
    return float(max((cols.feed[i] / (teeth * rpms[i]) for i in rows), default=0.0)) * 1e-3


def line_cut(result: JobResult, line: int) -> LineCut | None:
    """Line ``line`` of a simulated job as a lobe case (None: no tooth cut there with the
    feed in XY, or at a stopped spindle)."""
    return line_cuts(result, [line]).get(line)


def line_cuts(result: JobResult, lines: list[int]) -> dict[int, LineCut]:
    """:func:`line_cut` of each of ``lines`` (those that are a lobe case), the program's
    columns read once for all of them."""
    from minimill import cutters

    program, machine = result.program, result.machine
    speeds = np.asarray(program.state_column("spindle_rpm"), dtype=float)
    move_line = np.asarray(program.columns().line)
    # the line's last turning move's speed (a line's moves in order)
    turning = speeds != 0.0
    last_rpm: dict[int, float] = dict(zip(move_line[turning].tolist(),
                                          np.abs(speeds[turning]).tolist(), strict=True))
    wanted = set(lines)
    rows = {int(r["line"]): r for r in result.lines.rows if int(r["line"]) in wanted}
    tools = cutters.tool_at_lines(program)
    cell = float(machine.section("stock")["cell_m"])
    min_chip = float(machine.section("cutting")["min_chip_thickness_m"])
    radius: dict[int, float] = {}
    out: dict[int, LineCut] = {}
    for line in lines:
        row = rows.get(line)
        if (line not in last_rpm or row is None or not row.get("axial_depth_mm")
                or not row["feed_per_tooth_mm"]):
            continue
        number = tools.get(line, 0)
        entry = cutters.own_entry(program, number)
        if number not in radius:
            radius[number] = 0.5 * float(cutters.section(machine, entry)["diameter_m"])
        immersion, milling = arc_cut(math.radians(row["entry_angle_deg"]),
                                     math.radians(row["exit_angle_deg"]), min_chip,
                                     float(row["feed_per_tooth_mm"]) * 1e-3,
                                     wall_resolution_rad(cell, radius[number]))
        out[line] = LineCut(line, last_rpm[line], float(row["axial_depth_mm"]) * 1e-3,
                            immersion, milling, entry, float(row["feed_per_tooth_mm"]) * 1e-3,
                            getattr(program, "tool_sources", {}).get(number, "table"),
                            str(getattr(program, "source", "") or ""))
    return out


@dataclass(frozen=True)
class WayOut:
    """What the lobes say of a chattering line (:func:`way_out`); depths m, speeds rpm."""

    cut: LineCut
    model: str
    material: str
    critical_depth_m: float
    #: the speed ranges, nearest the line's first, at which its depth is below the lobe
    #: (with :data:`MARGIN`), each ``(from, to, best)``: ``best`` the grid speed nearest its
    #: middle, the farthest from both its edges (a lobe's crest is a cusp: beside it the
    #: depth falls steeply, and the job's lobes sit a little off the linear ones)
    stable: list[tuple[float, float, float]]
    #: critical depth at each range's best speed
    stable_depth_m: list[float]
    spindle_rpm: tuple[float, float]
    #: the deepest stable cut found over the range (the zero-order diagram's highest, the
    #: line's own speed, each band's best, by the semi-discretization), and its speed
    deepest: tuple[float, float]
    #: the job's other chattering cases beyond their lobes, each with its critical depth, m
    #: (`chatter_advice`; the simulate note names them)
    others: tuple[tuple[LineCut, float], ...] = ()
    #: how many more chattering lines the cut's case holds (`chatter_advice`: ``cut`` is the
    #: case's longest line with its deepest depth and widest immersion), and its lines
    alike: int = 0
    case_lines: frozenset[int] = frozenset()

    @property
    def basis(self) -> str:
        """What the lobes can advise: ``"lobes"`` (the cut is beyond its lobe: their speeds and
        depth), ``"below_lobe"`` (they put it below: its chatter is one they leave out)."""
        return _basis(self.cut, self.critical_depth_m)

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` form (docs/optimize.md, "Chatter at every feed"). Where the lobes
        advise nothing (:attr:`basis` not ``"lobes"``) the speeds and depths they would give are
        null (``max_depth_mm``, ``suggested_rpm``, ``deepest_stable``) or empty
        (``stable_rpm``)."""
        c = self.cut
        advised = self.basis == "lobes"
        return {
            "rpm": c.rpm, "axial_depth_mm": c.depth_m * 1e3,
            "radial_immersion": c.radial_immersion, "milling": c.milling,
            "feed_per_tooth_mm": c.feed_per_tooth_m * 1e3,
            "tool": None if c.tool is None else c.tool.number,
            "model": self.model, "material": self.material,
            "critical_depth_mm": self.critical_depth_m * 1e3,
            "max_depth_mm": self.critical_depth_m / MARGIN * 1e3 if advised else None,
            "stable_rpm": [{"from": lo, "to": hi, "best": best, "critical_depth_mm": d * 1e3}
                           for (lo, hi, best), d in zip(self.stable, self.stable_depth_m,
                                                        strict=True)] if advised else [],
            "suggested_rpm": self.stable[0][2] if self.stable and advised else None,
            "spindle_rpm": list(self.spindle_rpm),
            "deepest_stable": ({"rpm": self.deepest[1], "depth_mm": self.deepest[0] * 1e3}
                               if advised else None),
            "basis": self.basis,
            "others": [{"line": o.line, "rpm": o.rpm, "axial_depth_mm": o.depth_m * 1e3,
                        "radial_immersion": o.radial_immersion, "milling": o.milling,
                        "feed_per_tooth_mm": o.feed_per_tooth_m * 1e3,
                        "critical_depth_mm": d * 1e3, "basis": _basis(o, d),
                        "max_depth_mm": d / MARGIN * 1e3 if _basis(o, d) == "lobes" else None}
                       for o, d in self.others],
        }

    def text(self) -> str:
        """The reason `minimill optimize` prints for the line."""
        c = self.cut
        s = f"S{c.rpm:.0f}"
        crit = f"{self.critical_depth_m * 1e3:.3g} mm ({self.model}, {_cut_text(c)}, {self.material})"
        if self.basis == "below_lobe":
            return (f"chatter at every feed: the lobes put the axial depth {c.depth_m * 1e3:.3g} "
                    f"mm below the stability lobe at {s}, whose critical depth is {crit}: a "
                    "chatter they leave out (docs/cutting.md, \"What the lobes advise a "
                    "chattering job\"), so no speed is advised")
        head = (f"chatter at every feed: the axial depth {c.depth_m * 1e3:.3g} mm is beyond "
                f"the stability lobe at {s}, whose critical depth is {crit}")
        where = f"stable {self._speeds()}" if self.stable else self._speeds()
        tail = (f"{'or ' if self.stable else ''}cut at most "
                f"{self.critical_depth_m / MARGIN * 1e3:.3g} mm deep at {s}")
        return f"{head}; {where}; {tail}"

    def _speeds(self) -> str:
        """The stable speed bands (at most two), or that none holds the depth and the highest
        lobe found: the part `text` and `advice_text` share."""
        if self.stable:
            return " or ".join(f"from S{a:.0f} to S{b:.0f} (S{best:.0f}: {d * 1e3:.3g} mm)"
                               for (a, b, best), d in zip(self.stable[:2],
                                                          self.stable_depth_m[:2], strict=True))
        lo, hi = self.spindle_rpm
        return (f"no speed from S{lo:.0f} to S{hi:.0f} puts the lobe {MARGIN:g}× above "
                f"{self.cut.depth_m * 1e3:.3g} mm (the highest found: "
                f"{self.deepest[0] * 1e3:.3g} mm at S{self.deepest[1]:.0f})")

    def advice_text(self, chattering: int, started: int | None = None) -> str:
        """The note `minimill simulate` prints (:meth:`minimill.JobResult.advise_chatter`):
        what the lobes say of the job's chattering cut (its case), ``chattering`` the number
        of lines that chattered, ``started`` the line the chatter started on; then the other
        cases beyond their lobes. Speeds and a depth only where :attr:`basis` is
        ``"lobes"``."""
        c = self.cut
        s = f"S{c.rpm:.0f}"
        count = f"{chattering} lines" if chattering > 1 else "1 line"
        began = started in self.case_lines
        alike = (f" and {self.alike} more of its kind"
                 f"{' (the chatter started on one of them)' if began else ''}, up to"
                 if self.alike else f"{', where it started' if began else ''},")
        head = (f"chatter ({count}): line {c.line}'s cut{alike} {c.depth_m * 1e3:.3g} mm deep, "
                f"{_cut_text(c)} at {s},")
        verb = "are" if self.alike else "is"
        lobes = (f"{'their' if self.alike else 'its'} stability lobe ({self.model}, "
                 f"{self.material}), whose critical depth there is "
                 f"{self.critical_depth_m * 1e3:.3g} mm")
        others = "".join(f"; {_other_text(o, d)}" for o, d in self.others)
        if self.basis == "below_lobe":
            return (f"{head} {verb} below {lobes}: a chatter the linear lobes leave out (once "
                    "started, a vibration whose teeth leave the cut can go on below the lobe; "
                    "docs/cutting.md), so no speed is advised"
                    f"{others}")
        return f"{head} {verb} beyond {lobes}; {self._way()}{others}"

    def overload_text(self, kind: str) -> str:
        """The note `minimill simulate` prints for a tool overload (``kind``: the fault's,
        ``tool_overload`` or ``tool_broken``) on the cut's line whose force the tool's own
        swing made (`minimill.report.overload_from_vibration`), where the monitor had no
        window to judge the chatter in: what the lobes say of that cut (:attr:`basis`
        ``"lobes"`` only)."""
        c = self.cut
        what = "break" if kind == "tool_broken" else "overload"
        return (f"the tool's {what} on line {c.line} comes from chatter, which the monitor had "
                f"no window to judge (its force came from the tool's swing, the fault says): "
                f"the line's cut, {c.depth_m * 1e3:.3g} mm deep, "
                f"{_cut_text(c)} at S{c.rpm:.0f}, is beyond its stability lobe ({self.model}, "
                f"{self.material}), whose critical depth there is "
                f"{self.critical_depth_m * 1e3:.3g} mm; {self._way()}")

    def _way(self) -> str:
        """The speeds and the depth the lobes advise, and the diagram's command: the part
        :meth:`advice_text` and :meth:`overload_text` share."""
        c = self.cut
        speeds = (f"stable {self._speeds()}; or cut at most" if self.stable
                  else f"{self._speeds()}; cut at most")
        if c.tool is None:
            tool = ""
        elif c.tool_source == "table":
            tool = f", and --tool {c.tool.number}"
        elif c.program_file and c.program_file != "<string>":
            # (a tool the program's comments declare: `lobes` reads them from the program)
            tool = f", and --program {shlex.quote(c.program_file)} --tool {c.tool.number}"
        else:
            tool = (f", and --program FILE --tool {c.tool.number}: the program declares "
                    f"T{c.tool.number}")
        return (f"{speeds} {self.critical_depth_m / MARGIN * 1e3:.3g} mm deep at S{c.rpm:.0f} "
                f"(the diagram: `minimill lobes --immersion {c.radial_immersion:g} --milling "
                f"{c.milling}"
                + (f" --feed-per-tooth {c.feed_per_tooth_m * 1e3:.3g}" if c.feed_per_tooth_m > 0
                   else "") + f"` with this machine's --machine or --preset{tool})")


def _basis(c: LineCut, critical_m: float) -> str:
    """:attr:`WayOut.basis` of a cut whose critical depth is ``critical_m``."""
    return "below_lobe" if critical_m > c.depth_m else "lobes"


def _other_text(o: LineCut, critical_m: float) -> str:
    """Another chattering case beyond its lobe, in the simulate note."""
    head = (f"line {o.line}'s cut, {o.depth_m * 1e3:.3g} mm deep, {_cut_text(o)} at "
            f"S{o.rpm:.0f}, is beyond its lobe too (critical {critical_m * 1e3:.3g} mm")
    return f"{head}: at most {critical_m / MARGIN * 1e3:.3g} mm deep there)"


def chatter_advice(result: JobResult, diagrams: dict[tuple[Any, ...], Any] | None = None
                   ) -> tuple[WayOut, int] | None:
    """What the lobes say of a job that chattered: :func:`way_out` of its main chattering
    case, and how many lines chattered; None when no line chattered, or none is a lobe case
    (:func:`line_cut`), or the machine has no tool mode to draw lobes of.

    The chattering lines are the per-line table's (``chatter`` true), less the helical lines
    whose axial depth the height map overstates (`minimill.verdict.helix_depth_lines`: it
    reads the bore's whole depth on a turn past the first). They are grouped by lobe case
    (:func:`_case_key`: tool, speed, direction, a quarter of the diameter) and the cases
    ranked by the time their lines cut: a pocket's passes outweigh its entries (a ramp, a
    helix's first turn into the floor), which are deep for a moment. A case is advised as its
    longest line, named, with the case's deepest depth and widest immersion (the least
    critical depth, and the bands that hold its every line) and its feed per tooth weighted
    by cutting time. Of the first
    :data:`ADVICE_CASES` cases the first the lobes put beyond its lobe is advised on, else
    the first; the others beyond theirs are named with their critical depth
    (:attr:`WayOut.others`)."""
    from minimill.verdict import helix_depth_lines

    rows = result.lines.rows
    chattering = [r for r in rows if r.get("chatter")]
    if not chattering:
        return None
    overstated = {line for line, _, _ in helix_depth_lines(rows, result.program)}
    cuts = line_cuts(result, [int(r["line"]) for r in chattering
                              if int(r["line"]) not in overstated])
    time_s = {int(r["line"]): float(r["cutting_time_s"]) for r in chattering}
    cases: dict[tuple[Any, ...], list[LineCut]] = {}
    for c in cuts.values():
        cases.setdefault(_case_key(c), []).append(c)
    if not cases:
        return None

    def case_cut(members: list[LineCut]) -> LineCut:
        longest = max(members, key=lambda x: time_s[x.line])
        # the feed: the members' mean weighted by their cutting time (a short ramp's slow
        # feed would otherwise set the whole case's 1/f_z pulse)
        time = sum(time_s[x.line] for x in members)
        feed = (sum(x.feed_per_tooth_m * time_s[x.line] for x in members) / time if time > 0
                else longest.feed_per_tooth_m)
        return replace(longest, depth_m=max(x.depth_m for x in members),
                       radial_immersion=max(x.radial_immersion for x in members),
                       feed_per_tooth_m=feed)
    ranked = sorted(cases.values(), key=lambda m: -sum(time_s[x.line] for x in m))
    ranked = ranked[:ADVICE_CASES]
    stand = [case_cut(m) for m in ranked]
    try:
        crit = [critical_depth_of(result.machine, c) for c in stand]
        bases = [_basis(c, d) for c, d in zip(stand, crit, strict=True)]
        k = next((i for i, b in enumerate(bases) if b == "lobes"), 0)
        found = way_out(result.machine, stand[k], diagrams, critical_m=crit[k])
    except ValueError:  # no tool mode the lobes can be drawn of
        return None
    others = tuple((c, d) for i, (c, d, b) in enumerate(zip(stand, crit, bases, strict=True))
                   if i != k and b != "below_lobe")
    return replace(found, others=others, alike=len(ranked[k]) - 1,
                   case_lines=frozenset(x.line for x in ranked[k])), len(chattering)


def _case_key(c: LineCut) -> tuple[Any, ...]:
    """A chattering line's lobe case for :func:`chatter_advice`: its tool, speed, direction,
    and its immersion's quarter of the diameter (a slot apart): a pocket's passes of
    0.26–0.45 of the diameter are one case."""
    slot = c.radial_immersion >= 0.995
    return (c.tool, c.rpm, c.milling, 4 if slot else min(3, int(c.radial_immersion * 4)))


def _cut_text(c: LineCut) -> str:
    """``a slot`` or ``a/D 0.25 up milling``: the line's cut in words."""
    # (a slot's two directions are the same cut)
    return "a slot" if c.radial_immersion >= 0.995 else (
        f"a/D {c.radial_immersion:.2f} {c.milling} milling")


def _receptance(mode: Any, freq: np.ndarray) -> Any:
    """A mode's receptance 1/(k − mω² + icω), m/N (e^{iωt}), as `minimill.frf` takes one."""
    from minimill.frf import MeasuredFrf

    w = 2 * math.pi * freq
    k = mode.stiffness_n_per_m
    c = 2 * mode.damping_ratio * math.sqrt(k * mode.mass_kg)
    return MeasuredFrf(freq, 1.0 / (k - mode.mass_kg * w ** 2 + 1j * c * w), "mode")


def _edge(rpm: np.ndarray, depth: np.ndarray, out: int, inside: int, level: float) -> float:
    """Where the critical depth crosses ``level`` between grid points ``out`` (below it, or
    off the grid) and ``inside`` (above it): linear between the two."""
    if out < 0 or out >= len(rpm) or not np.isfinite(depth[inside]):
        return float(rpm[inside])
    d0, d1 = float(depth[out]), float(depth[inside])
    return float(rpm[out] + (rpm[inside] - rpm[out]) * (level - d0) / (d1 - d0))


def critical_depth_of(machine: Machine, cut: LineCut) -> float:
    """The semi-discretization's critical depth of the line's cut at its speed, m, on the
    machine's tool mode as the job simulates it (`LobeConfig.from_machine`, the cut's own tool;
    ``ValueError``: no tool mode to draw lobes of)."""
    from minimill import chatter

    cfg = chatter.LobeConfig.from_machine(machine, "x", tool=cut.tool).with_cut(
        radial_immersion=cut.radial_immersion, milling=cut.milling,
        feed_per_tooth_m=cut.feed_per_tooth_m)
    return chatter.critical_depth(cfg.modal, cfg.cut, cut.rpm, modal_y=cfg.modal_y,
                                  rel_tol=1e-4)


def way_out(machine: Machine, cut: LineCut,
            diagrams: dict[tuple[Any, ...], Any] | None = None,
            critical_m: float | None = None) -> WayOut:
    """The critical depth at the line's speed and the speed ranges within the spindle's
    (:data:`LOWEST_SPEED_FRACTION` of ``spindle.rated_speed_rpm``, or the line's own speed
    where lower, to it) where the line's
    depth is below the lobe, nearest first (``ValueError``: no tool mode to draw lobes of).
    ``diagrams`` keeps each lobe case's diagram for the next line of the same case;
    ``critical_m``: the cut's critical depth at its speed where the caller has it already
    (:func:`critical_depth_of`)."""
    from minimill import chatter

    cfg = chatter.LobeConfig.from_machine(machine, "x", tool=cut.tool).with_cut(
        radial_immersion=cut.radial_immersion, milling=cut.milling,
        feed_per_tooth_m=cut.feed_per_tooth_m)
    model = {"x": "1-DOF X mode", "y": "2-DOF, Y mode", "xy": "2-DOF, X and Y modes"}[cfg.axes]
    top = float(machine.section("spindle")["rated_speed_rpm"])
    f_n = max(m.natural_freq_hz for m in cfg.modes)
    # the semi-discretization's lowest speed: 20 intervals a mode period while a tooth cuts,
    # at most 4000 a tooth period (as the report's lobe figure)
    sd_min = 1.05 * 60.0 * 20 * f_n / (cfg.cut.teeth * 4000)
    # (down to the line's own speed where it runs slower: the spindle runs what the program
    # commands, and a band or a highest found there is one the note may name)
    lo = max(min(LOWEST_SPEED_FRACTION * top, cut.rpm), sd_min)
    hi = max(top, lo)
    here = critical_depth_of(machine, cut) if critical_m is None else critical_m
    # The bands are searched on the zero-order lobes (Altintas & Budak; the core's
    # chatter::zoa, `minimill frf`'s), of the same modes and cut: analytic, so a dense grid
    # over the whole spindle range costs milliseconds where the semi-discretization of 400
    # speeds of the default tool's 2-DOF cut took a minute. Every number given is then the
    # semi-discretization's (the line's speed, each advised speed), and a band whose middle
    # it does not confirm is dropped (the zero order misses a small immersion's flip lobes).
    # (the feed in 2 % bins: a program's lines at one F and S differ by 1–2 % of mean feed
    # per tooth, their ramps; in a diagram of the zero order and the crest search that moves
    # band edges and the crest by well under 1 %, so such lines share one. Each critical depth
    # given, the line's own and every band's best, is still of the line's own feed.)
    fz = cut.feed_per_tooth_m
    key = (cut.tool, cut.radial_immersion, cut.milling,
           round(math.log(fz) / math.log(1.02)) if fz > 0 else None)
    diagram = None if diagrams is None else diagrams.get(key)
    if diagram is None:
        from minimill.frf import zoa_lobes

        f_lo = min(m.natural_freq_hz for m in cfg.modes)
        freq = np.linspace(0.05 * f_lo, 5.0 * f_n, 20000)
        diagram = zoa_lobes(cfg.cut, np.linspace(lo, hi, ZOA_SPEEDS),
                            None if cfg.modal is None else _receptance(cfg.modal, freq),
                            None if cfg.modal_y is None else _receptance(cfg.modal_y, freq))
        if diagrams is not None:
            diagrams[key] = diagram
    rpm, depth = diagram.rpm, np.where(np.isfinite(diagram.depth_m), diagram.depth_m, 0.0)
    level = cut.depth_m * MARGIN
    ranges = [band for band, _ in _bands(rpm, depth, level)]
    # nearest the line's speed first (its distance to the range)
    ranges.sort(key=lambda r: 0.0 if r[0] <= cut.rpm <= r[1] else min(abs(r[0] - cut.rpm),
                                                                       abs(r[1] - cut.rpm)))
    kept: list[tuple[float, float, float]] = []
    depths: list[float] = []
    for r in ranges[:6]:
        d = chatter.critical_depth(cfg.modal, cfg.cut, r[2], modal_y=cfg.modal_y, rel_tol=1e-4)
        if d > level:
            kept.append(r)
            depths.append(d)
        if len(kept) == 2:
            break
    # The zero-order diagram's highest, searched again by the semi-discretization within
    # CREST_SEARCH_RPM of it: the zero order keeps only the pulse's mean, whose harmonics are
    # as large (the default tool's slot at 0.05 mm a tooth: its crest at S23532, 0.397 mm,
    # where the semi-discretization's is at S23407, 0.496 mm). A band there that the zero
    # order missed is taken from that search. The line's own speed and the bands' best are
    # semi-discretizations already.
    near, sd = _crest_search(cfg, rpm, depth, lo, hi, diagrams, key)
    if not kept:
        band = _band_around_best(near, sd, level)
        if band is not None:
            kept.append(band[0])
            depths.append(band[1])
    deepest = max([(float(d), float(r)) for r, d in zip(near, sd, strict=True)]
                  + [(here, cut.rpm)] + [(d, r[2]) for r, d in zip(kept, depths, strict=True)])
    return WayOut(cut, model, cfg.material, here, kept, depths, (lo, hi), deepest)


def _crest_search(cfg: Any, rpm: np.ndarray, depth: np.ndarray, lo: float, hi: float,
                  diagrams: dict[tuple[Any, ...], Any] | None, key: tuple[Any, ...]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The semi-discretization's critical depths (m) at :data:`CREST_STEPS` speeds within
    :data:`CREST_SEARCH_RPM` of the zero-order diagram's highest (clipped to ``lo..hi``), kept
    in ``diagrams`` beside the diagram."""
    from minimill import chatter

    crest_key = (*key, "crest")
    cached = None if diagrams is None else diagrams.get(crest_key)
    if cached is not None:
        return cached
    top = float(rpm[int(np.argmax(depth))])
    near = np.unique(np.clip(np.linspace(top - CREST_SEARCH_RPM, top + CREST_SEARCH_RPM,
                                         CREST_STEPS), lo, hi))
    scan = chatter.lobes(cfg.modal, cfg.cut, near, modal_y=cfg.modal_y, rel_tol=1e-4)
    found = (near, np.where(np.isfinite(scan.depth_m), scan.depth_m, 0.0))
    if diagrams is not None:
        diagrams[crest_key] = found
    return found


def _bands(rpm: np.ndarray, depth: np.ndarray, level: float
           ) -> list[tuple[tuple[float, float, float], int]]:
    """The speed bands of a diagram where the critical depth passes ``level``: each
    ``((from, to, best), index of best)``, ``best`` the grid speed nearest the band's middle
    (a lobe's crest is a cusp with steep flanks: the middle is the farthest from both
    edges), the edges interpolated (:func:`_edge`)."""
    ok = depth > level
    out: list[tuple[tuple[float, float, float], int]] = []
    i = 0
    while i < len(rpm):
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(rpm) and ok[j + 1]:
            j += 1
        mid = 0.5 * (rpm[i] + rpm[j])
        best = i + int(np.argmin(np.abs(rpm[i:j + 1] - mid)))
        out.append(((_edge(rpm, depth, i - 1, i, level), _edge(rpm, depth, j + 1, j, level),
                     float(rpm[best])), best))
        i = j + 1
    return out


def _band_around_best(near: np.ndarray, sd: np.ndarray, level: float
                      ) -> tuple[tuple[float, float, float], float] | None:
    """The band of the crest search (:func:`_bands`) that holds its highest point:
    ``((from, to, best), critical depth at best)``; None if no depth passes ``level``."""
    top = int(np.argmax(sd))
    for band, best in _bands(near, sd, level):
        if band[0] <= near[top] <= band[1]:
            return band, float(sd[best])
    return None
