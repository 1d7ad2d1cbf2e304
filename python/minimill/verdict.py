"""Whether a simulated job is fit to run: the report's ``verdict``.

A verdict is a claim about the machine, so it is only given over figures a
real machine could produce. :func:`plausibility` checks the report's figures
against physical ceilings that hold for any machine and tool of the configured
size, whatever the controller or the cut (each ceiling's reasoning is beside
it). A figure beyond its ceiling means the model left its valid range (a
linear mode swinging by metres, a chip law applied to a chip thicker than the
tool): it becomes a fault of kind ``model_range`` naming the figure, and the
report no longer calls the job ``stable`` or ``ok``.

``verdict``: ``faults`` if the report holds any fault (hard stop, divergence,
current past the demagnetization limit, tool overload, model out of range,
...), else ``warnings`` if it holds any warning, else ``ok``. The CLI exits 1
on ``faults``. The report's ``notes`` (observations that are no fault of the job, such
as servo hunting within a few counts at standstill) never enter the verdict.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from minimill.config import AXES, Machine
from minimill.program import KIND_CODES, Program

#: Kind of the fault a figure beyond its physical ceiling raises.
MODEL_RANGE = "model_range"

#: Transverse rupture strength above any cemented carbide's, Pa. The strongest
#: ultrafine-grain grades are tabulated at 4-4.5 GPa (ISO 3327 test); 5 GPa bounds them.
CARBIDE_RUPTURE_PA = 5e9


def travel_m(machine: Machine, axis: str) -> float:
    """Length of an axis's travel, m (``sled.max_limit_m`` − ``sled.min_limit_m``)."""
    sled = machine._axis(axis)["sled"]
    return float(sled["max_limit_m"]) - float(sled["min_limit_m"])


def lateral_force_ceiling_n(diameter_m: float, flute_length_m: float) -> float:
    """Largest sideways force any tool of this diameter can carry, N.

    A solid cylinder of the tool's diameter ``D`` (no flutes: stronger than the
    real tool) bent by a force ``F`` at the flute length ``L`` above the holder
    breaks when ``σ = M c / I = F L (D/2) / (π D⁴/64) = 32 F L / (π D³)`` reaches
    the rupture strength, so ``F_max = σ π D³ / (32 L)``: 7.1 kN for a Ø6 mm tool
    with 15 mm flutes at 5 GPa. A reported force above it cannot have been cut.
    """
    return CARBIDE_RUPTURE_PA * math.pi * diameter_m**3 / (32.0 * flute_length_m)


def thickest_chip(cutting: dict[str, Any]) -> tuple[float | None, int | None]:
    """The report's thickest uncut chip (µm, the operations' ``max_chip_um``) and the
    line of the worst line that holds it (``None`` when no listed line does)."""
    chips = [op.get("max_chip_um") for op in cutting.get("operations") or []]
    chips = [c for c in chips if c is not None]
    if not chips:
        return None, None
    chip = max(chips)
    lines = [w.get("line") for w in cutting.get("worst_lines") or []
             if w.get("max_chip_um") == chip]
    return chip, (lines[0] if lines else None)


def _fault(figure: str, value: float, unit: str, bound: float, why: str) -> dict[str, Any]:
    return {
        "kind": MODEL_RANGE,
        "axis": None,
        "time_s": None,
        "line": None,
        "figure": figure,
        "message": f"model left its valid range: {figure} = {value:.4g} {unit} is beyond "
                   f"{bound:.4g} {unit} ({why})",
    }


def plausibility(report: dict[str, Any], machine: Machine) -> list[dict[str, Any]]:
    """``model_range`` faults for the report's figures that no real machine can produce."""
    if not report.get("simulated", True):
        return []
    out: list[dict[str, Any]] = []
    sq = 0.0
    for a in AXES:
        m = report["axes"][a]
        for key in ("max_following_error_um", "peak_current_a", "peak_voltage_v"):
            if m.get(key) is None:
                out.append({**_fault(f"axes.{a}.{key}", math.nan, "", math.nan, ""),
                            "message": f"model left its valid range: axes.{a}.{key} is not a "
                                       "finite number"})
        fe = m.get("max_following_error_um")
        if fe is not None:
            sq += fe * fe
            # The sled stays inside its travel (the hard stop ends the run otherwise) and so
            # does the setpoint: they cannot be further apart than the travel.
            t = travel_m(machine, a) * 1e6
            if fe > t:
                out.append(_fault(f"axes.{a}.max_following_error_um", fe, "µm", t,
                                  "the axis's travel: sled and setpoint both lie inside it"))
        v, supply = m.get("peak_voltage_v"), machine._axis(a)["motor"]["supply_voltage_v"]
        if v is not None and v > supply * (1 + 1e-9):
            out.append(_fault(f"axes.{a}.peak_voltage_v", v, "V", supply,
                              "the supply: the drive clamps its output to it"))
    tool = machine.section("tool")
    if tool is not None:
        radius_um = 0.5 * tool["diameter_m"] * 1e6
        # contour error <= |sled - setpoint| + |tool deflection| and |sled - setpoint| <=
        # sqrt(sum of the axes' max following errors squared): what is left is deflection.
        # The rapids' figure too: the bound holds on every tick, G0 or not.
        ce, key = max(((report.get(k), k) for k in ("max_contour_error_um",
                                                     "rapid_contour_error_um")),
                      key=lambda vk: -math.inf if vk[0] is None else vk[0])
        if ce is not None and ce - math.sqrt(sq) > radius_um:
            out.append(_fault(key, ce, "µm", math.sqrt(sq) + radius_um,
                              "the sleds' largest following error plus the tool radius: the "
                              "tool point would be deflected further than its own radius"))
        ch = report.get("chatter") or {}
        amp = ch.get("vibration_amplitude_um")
        if amp is not None and amp > radius_um:
            out.append(_fault("chatter.vibration_amplitude_um", amp, "µm", radius_um,
                              "the tool radius: a tool swinging further leaves the cut on every "
                              "swing, outside the chip-thickness law of eq. (13)"))
        cut = report.get("cutting") or {}
        chip, line = thickest_chip(cut)
        if chip is not None and chip > radius_um:
            out.append({**_fault("cutting.operations.max_chip_um", chip, "µm", radius_um,
                                 "the tool radius: a chip that thick is wider than an end "
                                 "mill's flutes are deep, so the tool's body meets the "
                                 "material, outside the chip-thickness law of eqs. (12)-(13); "
                                 "its forces, torque and power are not a cut's"),
                        "line": line})
        ceiling = lateral_force_ceiling_n(tool["diameter_m"], tool["flute_length_m"])
        for a in ("x", "y"):
            f = (cut.get("peak_force_n") or {}).get(a)
            if f is not None and f > ceiling:
                out.append(_fault(f"cutting.peak_force_n.{a}", f, "N", ceiling,
                                  f"a solid carbide rod of the tool's {tool['diameter_m'] * 1e3:g} mm "
                                  "diameter breaks there"))
    return out


#: Rapid lines named in the warning; the rest are counted.
_SHOWN = 5


def _straight_up(cols: Any) -> np.ndarray:
    """Per move of ``cols`` (`Program.columns`), whether it goes straight up (Z up, no X or
    Y): a retract, on which the tool leaves the cut it made."""
    step = np.asarray(cols.end) - np.asarray(cols.start)
    return (step[:, 2] > 0) & (np.abs(step[:, :2]).max(axis=1) == 0)


def programmed_cut_lines(program: Program) -> set[int]:
    """The lines with a move that can cut as programmed: a feed or an arc (G1, G2, G3, a
    canned cycle's feed) that is not a straight retract. The per-line chip-load, rubbing and
    spindle warnings judge these lines only: a G0 runs at the traverse rate (in the stock
    `rapid_cut_warning` names it as the crash it is), and on a retract the tool rises out of
    its cut (what cuts on such a line is the sleds still catching up with the line before,
    judged on that line), so a feed per tooth of the rapid or the retract is no chip load."""
    if program.move_count() == 0:
        return set()
    cols = program.columns()
    feeds = ((cols.code == KIND_CODES["feed"]) | (cols.code == KIND_CODES["arc_cw"])
             | (cols.code == KIND_CODES["arc_ccw"]))
    return set(np.asarray(cols.line)[feeds & ~_straight_up(cols)].tolist())


def rapid_cut_warning(rows: list[dict[str, Any]], program: Program) -> str | None:
    """The warning naming the lines whose moves are all rapids (G0, no canned cycle) on
    which a tooth cut (``cutting_time_s`` > 0 in the per-line table ``rows``), or None.

    A G0 runs at the machine's traverse rate whatever the material: no CAM program cuts
    with one, so a rapid in the stock is a crash on the machine (a clearance or retract
    height below the stock top, a work offset's Z too low), whatever the simulated
    forces say. A straight retract (up in Z, no X or Y) is not named: the tool leaves
    the cut there, and what cuts on its line is the sleds still catching up with the
    line before (a drive that trails by millimetres, the paper's gains).
    """
    if not rows or program.move_count() == 0:
        return None
    cols = program.columns()
    line = np.asarray(cols.line)
    rapid = cols.code == KIND_CODES["rapid"]
    retract = _straight_up(cols)
    only_rapid = set(line[rapid & ~retract].tolist()) - set(line[~rapid | retract].tolist())
    hits = [r for r in rows if r["line"] in only_rapid and r["cutting_time_s"] > 0]
    if not hits:
        return None
    named = ", ".join(f"{r['line']} ({r['cutting_time_s']:.3g} s in the cut, "
                      f"{r['removed_volume_mm3']:.3g} mm³)" for r in hits[:_SHOWN])
    more = f" and {len(hits) - _SHOWN} more" if len(hits) > _SHOWN else ""
    return (f"rapid moves (G0) cut the stock on line {named}{more}: a G0 runs at the "
            "traverse rate, so on the machine this is a crash (check the clearance and "
            "retract heights against the stock top, and the work offset's Z: program Z0 on "
            "the stock top)")


def cycle_rapid_cuts(signals: dict[str, Any], plan: Any, program: Program,
                     machine: Machine) -> dict[int, tuple[float, float]]:
    """The canned-cycle lines (G73, G81-G89: rapids and feeds on one line) whose rapids,
    other than the straight retracts, ran with the tool in the stock: line -> (seconds in
    the cut, how far below the stock top the deepest such rapid ended, mm).

    `rapid_cut_warning` judges lines of rapids alone; a cycle's line also feeds, so its
    per-line figures cannot tell the drilling from the rapid to R. The recorded
    ``cutting_force`` (a tooth cut a chip over the recorded tick) inside the planned time of
    each such rapid can: an R plane below the stock top (a Z0 set on the table, an R copied
    from another job) rapids the drill into the material, and at G99 the moves between holes
    at R run through it; on the machine both are crashes. An R below the stock top over a
    pocket already cut is no crash and is not named."""
    from minimill import workpiece
    from minimill.operations import cycle_lines
    from minimill.planner.geometry import KIND_DWELL

    force, t = signals.get("cutting_force"), signals.get("t")
    if force is None or t is None or len(t) < 2 or program.move_count() == 0:
        return {}
    cycles = cycle_lines(program)
    geo, profiles = plan.geometry, plan.profiles
    if not cycles or len(geo) == 0:
        return {}
    cols = program.columns()
    index = np.asarray(geo.move_index, dtype=np.int64)
    line = np.asarray(cols.line)[index]
    judged = ((cols.code[index] == KIND_CODES["rapid"]) & ~_straight_up(cols)[index]
              & np.isin(line, sorted(cycles)) & (np.asarray(geo.kind) != KIND_DWELL))
    if not judged.any():
        return {}
    t = np.asarray(t, dtype=np.float64)
    cutting = np.linalg.norm(np.asarray(force, dtype=np.float64), axis=1) > 0.0
    counted = np.concatenate([[0], np.cumsum(cutting)])
    start = np.searchsorted(t, np.asarray(profiles.t_start)[judged], side="left")
    stop = np.searchsorted(t, np.asarray(profiles.t_end)[judged], side="left")
    ticks = counted[stop] - counted[start]
    if not ticks.any():
        return {}
    interval = float(t[1] - t[0])
    top = float(workpiece.stock_work_mm(machine, program)[1][2]) + machine.work_offset_mm[2]
    end_z = np.asarray(geo.p1)[judged, 2] * 1e3
    hits: dict[int, tuple[float, float]] = {}
    for number, n, z in zip(line[judged].tolist(), ticks.tolist(), end_z.tolist(), strict=True):
        if n > 0:
            seconds, depth = hits.get(number, (0.0, -math.inf))
            hits[number] = (seconds + n * interval, max(depth, top - z))
    return hits


def cycle_rapid_cut_warning(hits: dict[int, tuple[float, float]]) -> str | None:
    """The warning naming the lines of `cycle_rapid_cuts`, or None."""
    if not hits:
        return None
    shown = ", ".join(
        f"{number} ({seconds:.3g} s in the cut"
        + (f", down to {depth:.3g} mm below the stock top" if depth > 0 else "") + ")"
        for number, (seconds, depth) in list(hits.items())[:_SHOWN])
    more = f" and {len(hits) - _SHOWN} more" if len(hits) > _SHOWN else ""
    return (f"canned-cycle rapids cut the stock on line {shown}{more}: the rapid to the R "
            "plane, or between holes at R (G99), runs in the material, so on the machine "
            "this is a crash (put R above the stock top: an absolute Z in G90, measured from "
            "the cycle's start Z in G91; check the work offset's Z: program Z0 on the stock "
            "top)")


def uncut_passage_warning(rows: list[dict[str, Any]], program: Program,
                          machine: Machine) -> str | None:
    """The warning naming the lines where the tool went through stock (``removed_volume_mm3``
    > 0 in the per-line table ``rows``) at a programmed feed per tooth ``F/(n·z)`` thinner
    than the thinnest chip an edge cuts (``cutting.min_chip_thickness_m``), or None. The
    model removes that material with no force (a tooth cuts only where the sleds' jitter
    thickens its chip past the minimum, or nowhere: the summary then showed no cut at
    all); on the machine the edge rubs (ploughs) there and burns."""
    from minimill import cutters

    h_min_mm = float(machine.section("cutting")["min_chip_thickness_m"]) * 1e3
    passed = {r["line"]: r for r in rows if r["removed_volume_mm3"] > 0}
    if not passed or h_min_mm <= 0:
        return None
    cols = program.columns()
    rpm = np.abs(program.state_column("spindle_rpm").astype(float))
    feed = np.asarray(cols.feed, dtype=float)
    # Per line, its fastest feed and spindle speed over the feed moves at a turning spindle
    # (rapids and moves at a stopped spindle, the spindle_off_in_cut fault's, have none).
    fed = (rpm > 0) & np.isfinite(feed)
    lines, at = np.unique(np.asarray(cols.line)[fed], return_inverse=True)
    top_feed, top_rpm = np.zeros(lines.size), np.zeros(lines.size)
    np.maximum.at(top_feed, at, feed[fed])
    np.maximum.at(top_rpm, at, rpm[fed])
    row_of = {ln: k for k, ln in enumerate(lines.tolist())}  # Python ints in bulk
    tools = cutters.tool_at_lines(program)
    teeth_of: dict[int, int] = {}
    named: list[tuple[int, float, float, int, float, float]] = []
    for number, row in passed.items():
        k = row_of.get(number)
        if k is None:
            continue
        f, n = float(top_feed[k]), float(top_rpm[k])
        tool = tools.get(number) or 0
        if tool not in teeth_of:
            teeth_of[tool] = int(cutters.section(machine, cutters.own_entry(program, tool))["teeth"])
        teeth = teeth_of[tool]
        fz = f / (n * teeth)
        if fz < h_min_mm:
            named.append((number, f, n, teeth, fz, row["removed_volume_mm3"]))
    if not named:
        return None
    more = f" and {len(named) - _SHOWN} more" if len(named) > _SHOWN else ""
    shown = ", ".join(f"{number} (F{f:g} at S{n:g}, {teeth} teeth: {fz:.3g} mm a tooth; "
                      f"{v:.3g} mm³ passed)" for number, f, n, teeth, fz, v in named[:_SHOWN])
    return (f"feed per tooth below the {h_min_mm * 1e3:g} µm chip an edge cuts "
            f"(cutting.min_chip_thickness_m) through the stock on line "
            f"{shown}{more}: the programmed chip is too thin to cut (a tooth "
            "cuts only where vibration thickens it), so the model removes that material with "
            "little or no force; on the machine the edge rubs and burns (raise the feed)")


def verdict_of(faults: list[Any], warnings: list[Any]) -> str:
    """``faults``, ``warnings`` or ``ok`` (the report's ``notes`` do not count)."""
    return "faults" if faults else "warnings" if warnings else "ok"


def assess(report: dict[str, Any], machine: Machine) -> dict[str, Any]:
    """Add the plausibility faults and the ``verdict`` to a report (in place; returned)."""
    implausible = plausibility(report, machine)
    report["faults"].extend(implausible)
    if implausible:
        report["stable"] = False
    report["verdict"] = verdict_of(report["faults"], report["warnings"])
    return report


#: How far a helical line's axial depth may exceed its pitch before the warning: the
#: engagement is read on a 0.05 mm map and a turn's floor is the Z drive's, so a turn reads
#: its pitch within a few cells; past 1.5 pitches the bore's wall is being read.
HELIX_DEPTH_RATIO = 1.5


def helix_depth_warning(rows: list[dict[str, Any]], program: Program) -> str | None:
    """The warning naming the helical lines (a G2/G3 in XY whose Z changes, on a second or
    later turn around its circle) whose cut read an axial depth past `HELIX_DEPTH_RATIO`
    times the helix's pitch (its Z a turn), or None (the lines: :func:`helix_depth_lines`).

    Each turn of a helix cuts the layer the last turn left, one pitch deep. The height map is
    2.5-D: it keeps the bore's wall uncut above the last turn, and the engagement probe, just
    outside the tool at its sides (docs/cutting.md, "Where to probe"), reads that wall, so the
    teeth there engage the bore's whole depth below the top. Those lines' forces, power and
    chatter are then upper bounds (a rigid Ø6 mm tool in a Ø9 mm helix of 0.5 mm pitch: the
    lateral peak force reads 38 N on the second turn and 163 N at 4 mm, where a layer one
    pitch deep takes 19.5 N on every turn, docs/cutting.md "Helical entries")."""
    named = helix_depth_lines(rows, program)
    if not named:
        return None
    more = f" and {len(named) - _SHOWN} more" if len(named) > _SHOWN else ""
    shown = ", ".join(f"{line} ({b:.3g} mm deep at a {pitch:.3g} mm pitch)"
                      for line, b, pitch in named[:_SHOWN])
    return (f"helical lines read deeper than their pitch: {shown}{more}. The 2.5-D height map "
            "keeps the bore's wall above the last turn, and the teeth at the tool's sides read "
            "it as engaged over the bore's whole depth: these lines' forces, power and chatter "
            "are upper bounds (docs/cutting.md, \"Helical entries\")")


def helix_depth_lines(rows: list[dict[str, Any]], program: Program
                      ) -> list[tuple[int, float, float]]:
    """The helical lines of :func:`helix_depth_warning`, each as (line, axial depth read mm,
    pitch mm), in the program's order."""
    depth = {r["line"]: float(r.get("axial_depth_mm") or 0.0) for r in rows}
    named: list[tuple[int, float, float]] = []
    seen: set[int] = set()
    # The angle each circle (centre and radius, to a micrometre) has turned through so far:
    # only a turn past the first passes over its own bore (a CAM post writes a helix as
    # one arc a turn, or as quarter arcs; a single arc descending along a 3-D contour, or a
    # ramp's first turn into the top, reads its true depth).
    turned: dict[tuple[float, float, float], float] = {}
    for kind, start, end, center, turns, line in _xy_arcs(program):
        a0 = math.atan2(start[1] - center[1], start[0] - center[0])
        a1 = math.atan2(end[1] - center[1], end[0] - center[0])
        sweep = ((a0 - a1) if kind == "arc_cw" else (a1 - a0)) % (2 * math.pi)
        if sweep <= 1e-9:
            sweep = 2 * math.pi  # a full circle (end = start)
        sweep += 2 * math.pi * (max(int(turns), 1) - 1)
        radius = math.hypot(start[0] - center[0], start[1] - center[1])
        key = (round(center[0], 3), round(center[1], 3), round(radius, 3))
        before = turned.get(key, 0.0)
        turned[key] = before + sweep
        dz = abs(end[2] - start[2])
        if dz <= 0.0 or line in seen or before + sweep <= 2 * math.pi * (1 + 1e-9):
            continue
        pitch = dz * 2 * math.pi / sweep
        b = depth.get(line, 0.0)
        if b > HELIX_DEPTH_RATIO * pitch:
            seen.add(line)
            named.append((line, b, pitch))
    return named


def _xy_arcs(program: Program) -> list[tuple[str, Any, Any, Any, int, int]]:
    """The program's arcs in the XY plane as (kind, start, end, centre, turns, line), mm: from
    a table program's arcs alone (``move_table.extras``) without building a `Move` per line,
    else from its moves."""
    table = getattr(program, "move_table", None)
    if table is None:
        return [(m.kind, m.start, m.end, m.center, m.turns, m.line) for m in program.moves
                if m.kind in ("arc_cw", "arc_ccw") and m.plane == "XY" and m.center is not None]
    from bisect import bisect_right

    from minimill.gcode.moves import KINDS, RECORD

    rec = table.records
    out: list[tuple[str, Any, Any, Any, int, int]] = []
    for i, (center, turns, _dwell) in sorted(table.extras.items()):
        kind = KINDS[int(rec[i * RECORD])]
        if center is None or kind not in ("arc_cw", "arc_ccw"):
            continue
        run = bisect_right(table.run_starts, i) - 1
        if run >= 0 and table.run_states[run].plane != "XY":
            continue
        end = tuple(rec[i * RECORD + 1:i * RECORD + 4])
        start = table.start if i == 0 else tuple(rec[(i - 1) * RECORD + 1:(i - 1) * RECORD + 4])
        out.append((kind, start, end, center, turns, int(rec[i * RECORD + 5])))
    return out
