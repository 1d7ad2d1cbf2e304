"""The job report: what a controls engineer reads after a simulated job.

`build_report` turns the core's raw metrics (SI) into the JSON report (µm,
A, V, J, s) whose keys DESIGN.md and issue 4 fix; `render_text` prints it as
rich tables. Nothing here computes physics: every figure was accumulated by
the core at the full servo rate.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill.config import AXES, Machine
from minimill.cutters import line_cutters, tool_at_lines
from minimill.gcode.spindle import overspeed_warning
from minimill.hunting import hunting_notes
from minimill.planner.geometry import move_count
from minimill.program import Program
from minimill.verdict import (
    MODEL_RANGE,
    assess,
    cycle_rapid_cut_warning,
    cycle_rapid_cuts,
    helix_depth_warning,
    programmed_cut_lines,
    rapid_cut_warning,
    uncut_passage_warning,
)

if TYPE_CHECKING:
    from collections.abc import Callable

    from rich.console import Console

#: Per-axis report keys and the core's SI key plus the factor to report units.
_AXIS_KEYS: dict[str, tuple[str, float]] = {
    "max_following_error_um": ("max_following_error_m", 1e6),
    "rms_following_error_um": ("rms_following_error_m", 1e6),
    "max_encoder_error_um": ("max_encoder_error_m", 1e6),
    "peak_current_a": ("peak_current_a", 1.0),
    "rms_current_a": ("rms_current_a", 1.0),
    "peak_voltage_v": ("peak_voltage_v", 1.0),
    "saturation_fraction": ("saturation_fraction", 1.0),
    "current_limited_fraction": ("current_limited_fraction", 1.0),
    "energy_j": ("energy_j", 1.0),
}


def _finite(x: Any, digits: int = 6) -> float | None:
    """A float rounded to ``digits`` significant digits, or None if not finite.

    Rounding keeps reports byte-identical across platforms whose last-bit
    floating-point results differ; None keeps NaN/inf out of the JSON.
    """
    if x is None:
        return None
    v = float(x)
    if not math.isfinite(v):
        return None
    return float(f"{v:.{digits}g}")


def _share(fraction: float, duration_s: float | None) -> str:
    """A (small) fraction of the job's time as a reader can use it: the time itself and a
    percentage, never in scientific notation and never "0.00 %" (a few ticks of saturation):
    two significant digits from 0.01 % to 10 %, three above, "<0.01 %" below."""
    p = 100 * fraction
    pct = ("<0.01" if p < 0.01 else f"{p:.2g}" if p < 10 else f"{p:.3g}") + " % of the time"
    if duration_s is None or not math.isfinite(duration_s) or duration_s <= 0:
        return pct
    t = fraction * duration_s
    when = (f"{t * 1e3:.3g} ms" if t < 1.0 else f"{t:.3g} s" if t < 1000 else f"{t:.0f} s")
    return f"{when} ({pct})"


def build_report(raw: dict[str, Any], trajectory: Any, program: Program, machine: Machine,
                 lines: list[str] | None = None,
                 hunting: Callable[[], list[str]] | None = None) -> dict[str, Any]:
    """The JSON report of a job from the core's raw result. ``hunting``: the servo-hunting
    notes begun beside it (:func:`minimill.hunting.hunting_notes_started` on the same
    signals); None: found here."""
    lines = lines or []
    axes: dict[str, dict[str, Any]] = {}
    warnings: list[str] = list(program.warnings)  # what the interpreter assumed or ignored
    overspeed = overspeed_warning(program, machine.section("spindle")["rated_speed_rpm"])
    if overspeed is not None:
        warnings.append(overspeed)
    simulated_s = raw.get("simulated_time_s", raw.get("cycle_time_s"))
    for i, a in enumerate(AXES):
        m = raw["axes"][i]
        entry = {key: _finite(m[core_key] * f) for key, (core_key, f) in _AXIS_KEYS.items()}
        # Past the demagnetization limit: the core's `current_limit` fault says when and where.
        entry["demagnetization_exceeded"] = m.get("demagnetization_time_s") is not None
        if entry["saturation_fraction"]:
            warnings.append(f"axis {a}: voltage saturated "
                            f"{_share(entry['saturation_fraction'], simulated_s)}")
        if entry["current_limited_fraction"]:
            # The drive held at its current limit: the motion the law asked for was cut to
            # what the limit's torque gives (the following error says by how much).
            limit = machine._axis(a)["controller"]["current_limit_a"]
            warnings.append(f"axis {a}: current limited to ±{limit:g} A "
                            f"(axes.{a}.controller.current_limit_a) "
                            f"{_share(entry['current_limited_fraction'], simulated_s)}")
        rated = machine._axis(a)["motor"]["rated_current_a"]
        if entry["rms_current_a"] is not None and entry["rms_current_a"] > rated:
            # The winding's heating is I²R averaged over its thermal time constant (minutes):
            # the run's RMS above the continuous rating heats it past the rating on a job that
            # long, or on a shorter one repeated.
            warnings.append(
                f"axis {a}: RMS current {entry['rms_current_a']:.3g} A over the run is above "
                f"the motor's continuous rating {rated:g} A (axes.{a}.motor.rated_current_a): "
                "its winding heats past its rating on a job longer than the motor's thermal "
                "time constant (minutes), or on this one repeated")
        axes[a] = entry

    faults = [
        {
            "kind": f["kind"],
            "axis": f.get("axis"),
            "time_s": _finite(f.get("time_s")),
            "line": int(f["line"]) if f.get("line") is not None else None,
            "message": f.get("message", f["kind"]),
        }
        for f in raw.get("faults", [])
    ]
    worst_line, source = _source_line(raw.get("max_contour_error_line"), lines)
    # The rapids' largest contour error, where it tops the feed moves' (the headline leaves
    # the G0s out: a positioning, not the part's contour; the core keeps them apart).
    rapid_m = raw.get("max_rapid_contour_error_m")
    rapid_line, rapid_source = _source_line(raw.get("max_rapid_contour_error_line"), lines)
    # No tick off the rapids (a program of G0s only): no feed moves' figure at all.
    feed_m = raw["max_contour_error_m"] if raw.get("max_contour_error_time_s") is not None \
        or rapid_m is None else None
    # The sleds' own contour error: the tool point less the cutting tool's bending. Without a
    # cutting tool mode the tool point is the sleds', and the two figures are one.
    drives_m = raw.get("max_drives_contour_error_m")
    if drives_m is None:
        drives_m, drives_line = feed_m, worst_line
    else:
        drives_line = raw.get("max_drives_contour_error_line")
        drives_line = int(drives_line) if drives_line is not None and drives_line > 0 else None
    cutting, chatter = _cutting_sections(raw.get("cutting"), lines, chatter_assessed(machine))
    if chatter is not None:
        chatter.update(_chatter_assessed(machine))
        per_line = (raw.get("cutting") or {}).get("lines") or {}
        side_cut = side_cutting(per_line)
        cut_any = any(ct > 0 for ct in per_line.get("cutting_time_s", []))
        if chatter["assessed"] and not chatter["windows"] and side_cut:
            # Side cutting (beyond the time the tip only drilled), but never for one whole
            # window (the tool broke, the cuts are short): no spectrum, so the monitor cannot
            # say "no chatter".
            asked = machine.section("cutting")["chatter_window_s"]
            window = chatter["window_s"] or asked
            chatter["note"] = (
                f"{NOT_JUDGED}: {NO_WINDOW}: no cut lasted one monitor window ({window:.3g} s: "
                f"cutting.chatter_window_s = {asked:g} s in whole samples, "
                "16 to 65536), so no spectrum was taken; the lobes (`minimill lobes`) judge "
                "such cuts")
        elif chatter["assessed"] and not chatter["windows"] and cut_any:
            # Only the end edges cut (drilling, plunges): the monitor watches the lateral
            # tool mode fed back through a peripheral chip, which such a job never makes.
            chatter["note"] = (
                f"{NOT_JUDGED}: {END_CUT_ONLY} (drilling, plunges), and the model's chatter "
                "is the lateral bending mode fed back through a peripheral chip; drilling's "
                "torsional–axial chatter is not modelled")
        elif chatter["assessed"] and not cut_any and (raw.get("cutting") or {}).get(
                "removed_volume_m3"):
            # The tool went through stock, but every chip was thinner than an edge cuts.
            chatter["note"] = (f"{NOT_JUDGED}: {NO_CHIP} (every chip was thinner than "
                               "cutting.min_chip_thickness_m), so nothing fed the tool's mode")
    from minimill.ferror import following_error_faults

    faults += following_error_faults(raw["axes"], machine, raw.get("signals"))
    for f in (raw.get("cutting") or {}).get("faults", []):
        faults.append({"kind": f["kind"], "axis": None, "time_s": _finite(f.get("time_s")),
                       "line": int(f["line"]) if f.get("line") is not None else None,
                       "message": f.get("message", f["kind"])})
    if cutting is not None:
        from minimill.cutting_table import LineTable, line_warnings
        from minimill.operations import cycle_lines, operations

        judged = chatter_column_judged(machine, chatter)
        table = LineTable.from_core((raw.get("cutting") or {}).get("lines"), lines,
                                    chatter_assessed=judged)
        if not judged:
            cutting["worst_lines"] = table.worst(10)
        # a cycle line whose rapid crashed is named as a crash, not judged as a cut
        crashed = cycle_rapid_cuts(raw.get("signals") or {}, trajectory, program, machine)
        # each line's chip load against its own tool's range (a table tool of another
        # diameter: its own maximum, ∝ D); not a tapping cycle's (its feed a turn is the tap's
        # pitch, which no chip load changes, and its thread cutting is not modelled: the
        # program's tapping warning says so)
        warnings += line_warnings(table, machine.section("tool"), machine.section("spindle"),
                                  programmed_cut_lines(program) - set(crashed)
                                  - set(program.tap_lines),
                                  line_cutters(program, machine))
        for check in (rapid_cut_warning(table.rows, program),
                      cycle_rapid_cut_warning(crashed),
                      uncut_passage_warning(table.rows, program, machine),
                      helix_depth_warning(table.rows, program)):
            if check is not None:
                warnings.append(check)
        # A tool overload whose force the tool's own swing made (beyond the flank's contact):
        # an upper bound, said in the fault.
        overload_from_vibration(faults, table.rows, program, machine)
        # The per-line figures summed per operation (minimill.operations).
        cutting["operations"] = operations(table.rows, tool_at_lines(program),
                                           cycle_lines(program)).rows
    if chatter and chatter["detected"]:
        warnings.append(chatter_warning(chatter))
        beyond = chatter_beyond_flank_contact(chatter, _tool_on_line(program, machine,
                                                                     chatter.get("start_line")))
        if beyond:
            warnings.append(beyond)
    # Observations a commissioning engineer reads but that are no fault of the job: they never
    # change the verdict (servo hunting within a few counts at standstill).
    notes = list(program.notes) + (hunting() if hunting is not None
                                   else hunting_notes(raw.get("signals"), machine))
    completed = bool(raw.get("completed", True))
    if completed and not raw.get("settled", True):
        tol = machine.section("servo")["in_position_tolerance_m"] * 1e6
        warnings.append(f"the axes were not within {tol:g} µm of the program's end point "
                        f"{machine.section('servo')['settle_timeout_s']:g} s after it")
    stable = completed and not any(f["kind"] in ("divergence", "hard_stop") for f in faults)
    if any(f["kind"] == "divergence" for f in faults):
        from minimill.tuning import count_kick_warnings

        # The core's limit-cycle test says "the loop is unstable"; with gains that one encoder
        # count kicks to the supply it fires on loops the linear model calls stable (the
        # session-28 benchtop file under the default's rule): say which it is.
        diverged = "".join(sorted({str(f.get("axis") or "").lower() for f in faults
                                   if f["kind"] == "divergence"} & set("xyz"))) or "xyz"
        warnings.extend(count_kick_warnings(machine, diverged))
    return _chatter_not_resolved(_chatter_past_the_tool(_chatter_out_of_range(assess({
        "program": program.source,
        "machine": machine.name,
        "material": machine.material,
        "servo_rate_hz": machine.servo_rate_hz,
        "cycle_time_s": _finite(raw.get("cycle_time_s", raw.get("simulated_time_s"))),
        "planned_cycle_time_s": _finite(trajectory.cycle_time_s),
        "settled": bool(raw.get("settled", True)),
        "simulated": True,
        "stable": stable,
        "completed": completed,
        "faults": faults,
        "warnings": warnings,
        "notes": notes,
        "max_contour_error_um": None if feed_m is None else _finite(feed_m * 1e6),
        "worst_line": worst_line,
        "worst_line_source": source,
        "worst_time_s": _finite(raw.get("max_contour_error_time_s")),
        "drives_contour_error_um": None if drives_m is None else _finite(drives_m * 1e6),
        "drives_worst_line": drives_line,
        "rapid_contour_error_um": None if rapid_m is None else _finite(rapid_m * 1e6),
        "rapid_worst_line": rapid_line,
        "rapid_worst_line_source": rapid_source,
        "moves": move_count(program),
        "events": _events(program),
        "axes": axes,
        "cutting": cutting,
        "chatter": chatter,
    }, machine))))


def _withdraw_no_chatter(report: dict[str, Any], reason: str, why: str) -> dict[str, Any]:
    """The quiet monitor's "no chatter" replaced by "chatter not judged: reason: why", and
    the per-operation and per-line chatter columns None (``-``). A detected chatter, a
    rigid tool's report and one already not judged are left as they are."""
    ch = report.get("chatter")
    if not ch or ch["detected"] or not ch.get("assessed", True) or _not_judged(ch):
        return report
    ch["note"] = f"{NOT_JUDGED}: {reason}: {why}"
    cut = report.get("cutting") or {}
    for row in [*cut.get("operations", []), *cut.get("worst_lines", [])]:
        row["chatter"] = None
    return report


def _chatter_past_the_tool(report: dict[str, Any]) -> dict[str, Any]:
    """No "no chatter" over a tool loaded past what it survives (``tool_overload``,
    ``tool_broken``): such a tool breaks, and what the monitor saw of its vibration
    after that is not a cut's (the session-24 trial: 1 mm a tooth at S1000 on the Ø6 mm
    tool, 1.2 kN, the tool ringing ±0.95 mm and "no chatter")."""
    past = [f for f in report["faults"] if f["kind"] in ("tool_overload", "tool_broken")]
    if not past:
        return report
    f = past[0]
    where = f" at line {f['line']}" if f.get("line") else ""
    return _withdraw_no_chatter(report, TOOL_OVERLOADED, (
        f"{f['kind']}{where} ({f['message']}); a quiet monitor says nothing about a tool "
        "that breaks"))


#: The tooth-passing harmonics' share of the spectrum past which the monitor cannot tell
#: chatter from the forced vibration: every bin within 2.5 resolution bins of a harmonic counts as
#: forced (``monitor.rs``), 5 bins of every ``f_tp/Δf``.
MAX_HARMONIC_SHARE = 0.5


def _chatter_not_resolved(report: dict[str, Any]) -> dict[str, Any]:
    """No "no chatter" where the tooth-passing harmonics cover most of the spectrum: with
    harmonics every ``f_tp`` Hz and the window's resolution bins ``Δf = 1/W`` apart, the monitor
    counts ``5 Δf`` of every ``f_tp`` as forced vibration, so below ``f_tp = 10/W`` (56 Hz
    at the default 0.18 s: 1670 rpm with two teeth) less than half the spectrum is
    left for chatter to show in."""
    ch = report.get("chatter")
    if not ch:
        return report
    f_tp, w = ch.get("tooth_passing_hz"), ch.get("window_s")
    if not f_tp or not w:
        return report
    share = 5.0 / (w * f_tp)
    if share <= MAX_HARMONIC_SHARE:
        return report
    return _withdraw_no_chatter(report, DENSE_HARMONICS, (
        f"harmonics every {f_tp:.3g} Hz (the tooth-passing frequency) in a {w:.3g} s window "
        f"count {min(share, 1.0):.0%} of the spectrum as forced vibration; at a spindle speed "
        f"that puts it at {10.0 / w:.3g} Hz or more the monitor can tell chatter from it"))


def _chatter_out_of_range(report: dict[str, Any]) -> dict[str, Any]:
    """A quiet monitor's "no chatter" withdrawn where a figure left the model's range.

    A ``model_range`` fault (``minimill.verdict``) says some figure no real machine produces
    (kilonewtons from a 6 mm tool, a chip thicker than the tool): the cut was outside the force
    and chip laws the monitor's vibration comes from, so its silence claims nothing. The summary
    then says "chatter not judged (model out of its range)", and the per-operation and per-line
    columns are None (``-``). A detected chatter stays reported (its figures are upper bounds:
    ``chatter_beyond_flank_contact``)."""
    out = [f for f in report["faults"] if f["kind"] == MODEL_RANGE]
    if not out:
        return report
    return _withdraw_no_chatter(report, OUT_OF_RANGE, (
        f"{out[0]['message']}; the monitor's vibration comes from the force and chip laws "
        "that figure left"))


def no_motion_report(program: Program, machine: Machine) -> dict[str, Any]:
    """The report of a program that moves no axis: nothing to simulate, a warning, no fault.

    Its figures are ``None`` (not simulated, so no claim about them) and ``stable``
    is ``None``: the loop was not exercised.
    """
    empty = {key: None for key in _AXIS_KEYS}
    n = move_count(program)
    what = "has no moves" if n == 0 else f"has {n} move(s) but none moves an axis"
    return assess({
        "program": program.source,
        "machine": machine.name,
        "material": machine.material,
        "servo_rate_hz": machine.servo_rate_hz,
        "cycle_time_s": 0.0,
        "planned_cycle_time_s": 0.0,
        "settled": True,
        "simulated": False,
        "stable": None,
        "completed": True,
        "faults": [],
        "warnings": [*program.warnings, f"the program {what}: nothing was simulated"],
        "notes": list(program.notes),
        "max_contour_error_um": None,
        "worst_line": None,
        "worst_line_source": None,
        "worst_time_s": None,
        "drives_contour_error_um": None,
        "rapid_contour_error_um": None,
        "rapid_worst_line": None,
        "rapid_worst_line_source": None,
        "drives_worst_line": None,
        "moves": n,
        "events": _events(program),
        "axes": {a: {**empty, "demagnetization_exceeded": False} for a in AXES},
        "cutting": None,
        "chatter": None,
    }, machine)


def side_cutting(per_line: dict[str, Any]) -> bool:
    """Whether any line of the core's per-line table cut with the tool's periphery: time in
    the cut beyond what the tip alone drilled, or a lateral force (the end edges' model has
    none: only the periphery's chip pushes the tool sideways). The second is what a side
    cut shows while the Z drive dips under the helix's pull and the end edges cut the floor
    at the same ticks, so that its cutting and drilling times agree (the session-24 trial:
    a tool broken in such a cut was said to have cut only with its end edges)."""
    return any(
        ct > dt or (ct > 0 and max(abs(fx), abs(fy)) > 0)
        for ct, dt, fx, fy in zip(per_line.get("cutting_time_s", []),
                                  per_line.get("drilling_time_s", []),
                                  per_line.get("peak_force_x_n", []),
                                  per_line.get("peak_force_y_n", []), strict=True))


def chatter_assessed(machine: Machine) -> bool:
    """Whether a job on this machine can show chatter (a tool mode on X or Y)."""
    return bool(_chatter_assessed(machine)["assessed"])


def _chatter_assessed(machine: Machine) -> dict[str, Any]:
    """Whether the job could show chatter at all: regenerative chatter is the tool's own
    mode (``axes.x|y.compliance.model: modal``) fed back through the chip; a rigid tool has
    none, so a quiet monitor then says nothing about the cut (never "no chatter")."""
    flexible = [a for a in ("x", "y") if machine._axis(a)["compliance"]["model"] == "modal"]
    if len(flexible) == 2:
        return {"assessed": True, "note": None}
    if flexible:
        return {"assessed": True, "note": (
            f"chatter assessed with the tool's mode on {flexible[0].upper()} only "
            "(the other axis's tool is rigid, so a limit lower than the real two-direction one "
            "may be missed)")}
    return {"assessed": False, "note": (
        "chatter not assessed: the tool is rigid (axes.x|y.compliance.model: none), so the "
        "tool's bending mode, where milling chatter arises, is not in this simulation; the "
        "monitor still sees the sleds' own vibration under the cutting force (the drives "
        "feed back through the chip), reported as drive vibration, not tool chatter; set "
        "compliance.model: modal on X and Y (the default machine: the tool's bending mode) to "
        "assess it")}


#: How ``chatter.note`` begins when the monitor took no spectrum of the job's cuts, then one
#: of the reasons below (the text and HTML reports print the reason).
NOT_JUDGED = "chatter not judged"
NO_WINDOW = "no cut as long as one monitor window"
END_CUT_ONLY = "the tool cut only with its end edges"
NO_CHIP = "no tooth cut a chip"
OUT_OF_RANGE = "model out of its range"
TOOL_OVERLOADED = "the tool was loaded past what it survives"
DENSE_HARMONICS = "the tooth-passing harmonics cover the spectrum"


def not_judged_reason(chatter: dict[str, Any]) -> str:
    """The short reason of a ``chatter.note`` that says chatter was not judged."""
    note = chatter.get("note") or ""
    for reason in (END_CUT_ONLY, OUT_OF_RANGE, NO_CHIP, TOOL_OVERLOADED, DENSE_HARMONICS):
        if note.startswith(f"{NOT_JUDGED}: {reason}"):
            return reason
    return NO_WINDOW

#: Primary clearance angle of a two-flute carbide end mill for aluminium, degrees (makers'
#: catalogues give 8–14°): the flank meets the surface it just cut once the tool moves toward
#: it faster than V_c·tan of this angle.
FLANK_CLEARANCE_DEG = 10.0


def chatter_beyond_flank_contact(chatter: dict[str, Any], tool: dict[str, Any]) -> str | None:
    """The warning that a detected chatter swings the tool faster than its flank clears.

    A tool vibrating with amplitude ``A`` at ``f`` moves up to ``2πfA`` normal to the surface;
    past ``V_c tan γ`` (``V_c = πD·f_tp/N`` the cutting speed, ``γ`` the flank's clearance) the
    flank runs into the wavy surface it just cut. That contact (process damping) is what bounds
    real chatter at high frequencies (Tlusty), and the job's force law leaves it out (or keeps
    only its linear part, ``material.process_damping_n_per_m``), so the amplitude, the forces,
    the surface error and any tool overload past it are upper bounds, not predictions; that
    the cut chatters stays the lobes' verdict. ``None`` when within it or not assessed."""
    if not chatter.get("assessed", True):
        return None
    amp, f_c, f_tp = (chatter.get(k) for k in ("vibration_amplitude_um", "chatter_frequency_hz",
                                                "tooth_passing_hz"))
    if not (amp and f_c and f_tp):
        return None
    v = 2 * math.pi * f_c * amp * 1e-6
    v_c = math.pi * tool["diameter_m"] * f_tp / tool["teeth"]
    limit = v_c * math.tan(math.radians(FLANK_CLEARANCE_DEG))
    if v <= limit:
        return None
    a_max = limit / (2 * math.pi * f_c) * 1e6
    return (f"chatter past the flank's contact: {amp:.3g} µm at {f_c:.0f} Hz moves the tool at "
            f"{v:.2g} m/s, beyond V_c·tan {FLANK_CLEARANCE_DEG:g}° = {limit:.2g} m/s "
            f"(V_c = {v_c:.2g} m/s), where the flank rubs the surface it cut; real chatter "
            f"saturates near {a_max:.2g} µm there (process damping, outside this model), so the "
            "amplitude, forces, surface error and tool overload beyond it are upper bounds")


#: Tooth periods of surface the job's chip is cut from (the core's ``REGEN_PERIODS``): a tooth
#: that vibrated out of the cut leaves its chip to the next, so without vibration a chip is
#: at most this many feeds per tooth thick.
REGEN_PERIODS = 4
#: The words `overload_from_vibration` adds to a fault's message (what
#: `minimill.JobResult.advise_chatter` looks for).
FROM_VIBRATION = "this force comes from the tool's vibration"


def overload_from_vibration(faults: list[dict[str, Any]], rows: list[dict[str, Any]],
                            program: Program, machine: Machine) -> None:
    """Say where a ``tool_overload`` or ``tool_broken`` fault's force came from the tool's own
    vibration beyond the flank's contact (:func:`chatter_beyond_flank_contact`'s bound), in
    its message.

    Without vibration a tooth's chip is at most :data:`REGEN_PERIODS` feeds per tooth (a
    tooth that left the cut leaves its chip to the next); a thicker one is cut by the tool's
    swing, whose amplitude is then at least half the excess, ``A ≥ (h − 4 f_z)/2``. At the
    tool's bending mode ``f`` its tip moves at ``2πfA``; past ``V_c tan γ`` the flank rubs the
    surface it cut, which damps real chatter there (process damping) and which the force law
    leaves out. Such a force is an upper bound of a cut that chatters (the lobes' verdict),
    and so is the break; the fault stays (the cut is beyond what the tool can take steadily),
    its message says so (in full once a line: a second fault there, the break after the
    overload, says it in a clause). A fault on a line without a turning spindle, a rigid
    tool's, or one on a line whose chip is within a few feeds (the overload of a cut too
    deep) is left as it is."""
    if not any(f["kind"] in ("tool_overload", "tool_broken") for f in faults):
        return  # (the usual job: no column of the program read)
    from minimill import cutters
    from minimill.line_lobes import programmed_feed_per_tooth_m

    by_line = {int(r["line"]): r for r in rows}
    move_line = np.asarray(program.columns().line)
    speeds = np.abs(np.asarray(program.state_column("spindle_rpm"), dtype=float))

    def rpm_on(line: int) -> float:
        """The line's last turning move's speed (0: none turns)."""
        turning = np.flatnonzero((move_line == line) & (speeds > 0))
        return float(speeds[turning[-1]]) if len(turning) else 0.0
    said: set[int] = set()
    for f in faults:
        if f["kind"] not in ("tool_overload", "tool_broken") or f.get("line") is None:
            continue
        if int(f["line"]) in said:
            f["message"] += (f"; {FROM_VIBRATION}, as the line's first fault says: an upper "
                             "bound")
            continue
        row = by_line.get(int(f["line"]))
        rpm = rpm_on(int(f["line"]))
        if row is None or not rpm:
            continue
        tool = _tool_on_line(program, machine, f["line"])
        h = float(row.get("max_chip_um") or 0.0) * 1e-6
        # the feed the line programs where the tool cut less (it broke accelerating): the
        # larger feed bounds the chip more loosely, so the swing is read from no less
        fz = max(float(row.get("feed_per_tooth_mm") or 0.0) * 1e-3,
                 programmed_feed_per_tooth_m(program, int(f["line"]), int(tool["teeth"])))
        if fz <= 0 or h < (REGEN_PERIODS + 2) * fz:
            continue
        comp = machine.axis_dict("x")["compliance"]
        if comp["model"] != "modal":
            comp = machine.axis_dict("y")["compliance"]
        if comp["model"] != "modal":
            continue
        mode = cutters.scaled_mode(machine, tool, comp)
        f_n = math.sqrt(mode["stiffness_n_per_m"] / mode["mass_kg"]) / (2 * math.pi)
        amp = 0.5 * (h - REGEN_PERIODS * fz)
        v = 2 * math.pi * f_n * amp
        v_c = math.pi * tool["diameter_m"] * rpm / 60.0
        limit = v_c * math.tan(math.radians(FLANK_CLEARANCE_DEG))
        if v <= limit:
            continue
        f["message"] += (
            f"; {FROM_VIBRATION}: the line's thickest chip, "
            f"{h * 1e6:.4g} µm, is {h / fz:.3g}× its feed per tooth ({fz * 1e3:.3g} mm), so on "
            f"that line the tool swung by at "
            f"least {amp * 1e6:.3g} µm at its {f_n:.0f} Hz bending mode, its tip at {v:.2g} m/s, "
            f"beyond V_c·tan {FLANK_CLEARANCE_DEG:g}° = {limit:.2g} m/s (V_c = {v_c:.2g} m/s), "
            "where the flank rubs the surface it cut and damps real chatter (process damping, "
            "outside this model): "
            + ("the force and the break are upper bounds" if f["kind"] == "tool_broken"
               else "the force is an upper bound")
            + " of a cut that chatters (what its lobes advise: `minimill simulate`'s chatter "
            "note)")
        said.add(int(f["line"]))


def _stick_out_text(row: dict[str, Any]) -> str:
    """``, at 12 mm stick-out (its own)`` for a report's tool row (nothing for an older
    report without the stick-out)."""
    if row.get("stick_out_mm") is None:
        return ""
    source = str(row.get("stick_out_from"))
    whose = ("its own, " if source.startswith("tools.") else "" if row.get("stick_out_own")
             else "the machine tool's, not its own: ")
    return f", at {row['stick_out_mm']:g} mm stick-out ({whose}{source})"


def _tool_on_line(program: Program, machine: Machine, line: int | None) -> dict[str, Any]:
    """The ``tool`` section (SI) of the cutter in the spindle on source line ``line``: the
    tool table's geometry where the program's tool has an entry, else the machine's tool."""
    from minimill import cutters

    number = cutters.tool_at_lines(program).get(int(line)) if line is not None else None
    return cutters.section(machine, cutters.own_entry(program, number or 0))


def _source_line(line: int | None, lines: list[str]) -> tuple[int | None, str | None]:
    """A core's source line (None, or ≤ 0 for none) and its text in the program."""
    if line is None or line <= 0:
        return None, None
    return int(line), lines[line - 1].strip() if line <= len(lines) else None


def rapid_contour_text(report: dict[str, Any]) -> str | None:
    """The rapids' largest contour error where it tops the feed moves' (None otherwise).

    A G0 is a positioning: LinuxCNC plans it with no path tolerance, and the tool should be
    clear of the stock on it, so its corner-cutting is not a contour error of the part (a
    real-program trial, session 24: a drilling job's headline was a G0's 3.7 µm, a G81
    positioning's 17.9 µm). It is still a distance the tool ran off the programmed line,
    which matters near clamps, so it is said apart."""
    rapid = report.get("rapid_contour_error_um")
    if rapid is None:
        return None
    line, src = report.get("rapid_worst_line"), report.get("rapid_worst_line_source")
    return (f"  on rapids (positioning, left out above) up to {rapid:.2f} µm"
            + (f" at line {line}" + (f": {src}" if src else "") if line else ""))


def drives_contour_text(report: dict[str, Any]) -> str | None:
    """The drives' share of the contour error, where the cutting tool's bending makes the tool
    point's figure larger than the sleds' (None where they are one figure).

    A commissioning engineer judges the servo by the sleds; the rest of the tool point's error is
    the tool bending and ringing under the cutting force, which no drive tuning removes. Its
    static bending (force over stiffness) is often the smaller part: a short cut's entry rings
    the mode at tens of µm, which "bending" alone misnamed (a real-program trial, session 22:
    123 µm beside 150 N on a 5.9 N/µm tool, 26 µm of static bending)."""
    tool, drives = report.get("max_contour_error_um"), report.get("drives_contour_error_um")
    if tool is None or drives is None or not tool - drives >= 0.005:
        return None
    line = report.get("drives_worst_line")
    return (f"  drives alone {drives:.2f} µm" + (f" at line {line}" if line else "")
            + "; the rest is the tool bending and vibrating")


def servo_loops_text(report: dict[str, Any]) -> str:
    """The bracket after the verdict: the report key ``stable``, the drives' own stability.
    ``stable`` is false both when a loop diverged (or a sled hit its stop) and when a figure
    left the model's range (``model_range``: the stability is then not claimed); only the
    first says the loops are unstable."""
    if report["stable"] is None:
        return "not simulated"
    if report["stable"]:
        return "servo loops stable"
    kinds = {f["kind"] for f in report.get("faults", [])}
    if "model_range" in kinds and not kinds & {"divergence", "hard_stop"} \
            and report.get("completed", True):
        return "servo loops not judged: model out of its range"
    return "servo loops NOT stable"


def chatter_column_judged(machine: Machine, chatter: dict[str, Any] | None) -> bool:
    """Whether the per-line and per-operation chatter column may say yes or no: the tool
    carries a mode that can chatter, and the monitor took a spectrum. Where the tool cut
    sideways but never for one window (``chatter.note`` "chatter not judged"), the column is
    None ("-"), never a "no" over cuts that were not looked at."""
    return chatter_assessed(machine) and not (chatter is not None and _not_judged(chatter))


def _not_judged(chatter: dict[str, Any]) -> bool:
    """Whether the tool cut sideways but the monitor took no spectrum (``chatter.note``)."""
    return (chatter.get("note") or "").startswith(NOT_JUDGED)


def chatter_warning(chatter: dict[str, Any]) -> str:
    """The warning of a detected vibration: tool chatter when the tool carries its mode,
    otherwise the drives' own vibration under the cut (a rigid tool cannot chatter here,
    so the report never calls it chatter)."""
    where = (f"from t = {chatter['start_time_s']} s (line {chatter['start_line']}): "
             f"{chatter['vibration_amplitude_um']} µm at {chatter['chatter_frequency_hz']} Hz")
    if chatter.get("assessed", True):
        return f"chatter {where}"
    return (f"drive vibration under the cut {where} (the tool is rigid: not tool chatter, "
            "which is not assessed; see chatter.note)")


def _events(program: Program) -> list[dict[str, Any]]:
    """The program's events (M0, M6, M8, M62 ...) as the report lists them."""
    return [{"kind": e.kind, "line": e.line, "code": e.code, "detail": e.detail}
            for e in program.events]


def _line_source(lines: list[str], line: int | None) -> str | None:
    return lines[line - 1].strip() if line is not None and 0 < line <= len(lines) else None


def _cutting_sections(c: dict[str, Any] | None, lines: list[str], assessed: bool
                      ) -> tuple[dict[str, Any] | None, dict[str, Any] | None]:
    """The report's ``cutting`` and ``chatter`` sections from the core's cutting summary
    (both ``None`` when the machine has cutting disabled)."""
    if c is None:
        return None, None
    peaks = c["peak_force_n"]
    cutting: dict[str, Any] = {
        "cutting_time_s": _finite(c["cutting_time_s"]),
        "removed_volume_mm3": _finite(c["removed_volume_m3"] * 1e9),
        # Of it, where the tool went with the spindle stopped: a crash, not a cut.
        "removed_stopped_mm3": _finite(c["removed_stopped_m3"] * 1e9),
        "peak_force_n": {a: _finite(peaks[i]) for i, a in enumerate(AXES)},
        "substeps_per_tick": int(c["substeps_per_tick"]),
    }
    ch = c["chatter"]
    f_dom, f_tp = ch.get("dominant_frequency_hz"), ch.get("tooth_passing_hz")
    harmonic = offset = ratio = None
    if f_dom is not None and f_tp:
        ratio = f_dom / f_tp
        harmonic = max(1, round(ratio))
        offset = f_dom - harmonic * f_tp
    start_line = ch.get("start_line")
    chatter = {
        "detected": bool(ch["detected"]),
        "start_time_s": _finite(ch.get("start_time_s")),
        "start_line": int(start_line) if start_line is not None else None,
        "start_line_source": _line_source(lines, start_line),
        "vibration_amplitude_um": _finite(ch["amplitude_m"] * 1e6),
        "nonharmonic_rms_um": _finite(ch["nonharmonic_rms_m"] * 1e6),
        "dominant_frequency_hz": _finite(f_dom),
        "tooth_passing_hz": _finite(f_tp),
        "frequency_over_tooth_passing": _finite(ratio),
        "nearest_harmonic": harmonic,
        "offset_from_harmonic_hz": _finite(offset),
        "nonharmonic_fraction": _finite(ch["nonharmonic_fraction"]),
        "surface_error_um": _finite(c["surface_error_m"] * 1e6),
        "surface_error_line": c.get("surface_error_line"),
        "chatter_frequency_hz": _finite(ch.get("chatter_frequency_hz")),
        # The level the worst window's non-harmonic RMS was held against (m -> µm).
        "chatter_level_um": _finite(ch["level_m"] * 1e6),
        # Spectra the monitor took, half overlapping, each window_s long: the whole samples
        # at the monitor's rate that cover cutting.chatter_window_s (16 to 65536 of them).
        "windows": int(ch.get("windows", 0)),
        "window_s": _finite(ch["window_s"]),
    }
    # The ten worst lines of the per-line table (minimill.cutting_table, docs/INTERFACES.md).
    from minimill.cutting_table import LineTable

    cutting["worst_lines"] = LineTable.from_core(c.get("lines"), lines,
                                                 chatter_assessed=assessed).worst(10)
    return cutting, chatter


def cutting_time_text(report: dict[str, Any]) -> str:
    """The job's time in the cut for the summary: seconds, or milliseconds below 0.1 s (a
    tool that broke at its first contact cut for a few ticks, which "0.00 s" beside the
    volume it removed contradicted), and the line where the tool broke, if it did; where
    stock went but no tooth cut (chips thinner than an edge cuts), it says so."""
    t = report["cutting"]["cutting_time_s"]
    if t == 0:  # material went, but no tooth cut a chip (a feed per tooth below the thinnest)
        return f"0 s ({NO_CHIP})"
    text = f"{_cell(t, '.2f')} s" if t is None or t >= 0.1 else f"{t * 1e3:.3g} ms"
    broken = [f for f in report["faults"] if f["kind"] == "tool_broken"]
    if broken:
        at = f" on line {broken[0]['line']}" if broken[0].get("line") is not None else ""
        text += f" (the tool broke{at})"
    return text


def no_cut_text(report: dict[str, Any]) -> str:
    """The summary's cutting line where cutting is on but nothing was cut: said, so that an air
    cut (a program beside the stock block; the warnings say where) never reads as a clean run;
    a run that stopped early says when, not that the tool never met the stock."""
    if report.get("completed") is False:
        return (f"cutting none before the run stopped at t = "
                f"{_cell(report.get('cycle_time_s'), '.3f')} s")
    return "cutting none: the tool never met the stock"


def removed_text(cut: dict[str, Any], fmt: Callable[[Any], str] | None = None) -> str:
    """The volume removed for the summary, mm³, and how much of it the tool went through
    with the spindle stopped: no tooth cut that (no force acted, "no tooth cut a chip"), the
    height map only records where the crashing tool went (the ``spindle_off_in_cut``
    fault). ``fmt`` formats the figures (the text table's 0.1 mm³ by default)."""
    total = cut["removed_volume_mm3"]
    # A tool that only touches the stock's top (a program's Z0 on the face, the Z drive's
    # micrometres of following error) removes hundredths of a mm³ over seconds "in the cut":
    # "0.0 mm³" beside them read as a contradiction (the session-32 trial), so three
    # significant figures below the table's 0.05 mm³.
    small = fmt is None and total is not None and 0 < total < 0.05
    text = f"{format(total, '.3g') if small else fmt(total) if fmt else _cell(total, '.1f')} mm³"
    stopped = cut.get("removed_stopped_mm3") or 0.0
    if round(stopped, 1) > 0:
        share = ("all" if total is not None and stopped >= 0.9995 * total
                 else f"{fmt(stopped) if fmt else format(stopped, '.1f')} mm³")
        text += f" ({share} of it by the tool with the spindle stopped: a crash, not a cut)"
    return text


def _cell(v: Any, fmt: str) -> str:
    """A figure for the text table, 8 characters at most (past that in scientific
    notation, -1.2e+12) so that the table keeps to 80 columns whatever the figures."""
    if v is None:
        return "—"
    text = format(v, fmt)
    return text if len(text) <= 8 else format(v, ".1e")


#: Faults of one kind printed in full by the text report; the rest of that kind share one
#: line that names their source lines (report.json keeps every one).
FAULTS_SHOWN_PER_KIND = 3

#: The per-axis table's columns: two-line header (name, unit), report key, format.
_TABLE_COLUMNS = (
    ("max err\nµm", "max_following_error_um", ".2f"),
    ("rms err\nµm", "rms_following_error_um", ".2f"),
    ("encoder\nerr µm", "max_encoder_error_um", ".2f"),
    ("peak\nA", "peak_current_a", ".2f"),
    ("rms\nA", "rms_current_a", ".2f"),
    ("peak\nV", "peak_voltage_v", ".1f"),
    ("satur.\n%", "saturation_pct", ".2f"),
    ("energy\nJ", "energy_j", ".1f"),
)

_VERDICT_STYLE = {"ok": "[green]ok[/]", "warnings": "[yellow]warnings[/]",
                  "faults": "[bold red]FAULTS[/]"}


def render_text(report: dict[str, Any], console: Console | None = None) -> None:
    """Print the report as a summary line and a per-axis table (80 columns wide at most)."""
    # rich loads here, not with the module: a job run that prints no text never needs it.
    from rich import box
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    # Every text that comes from the program, the machine file or a message is escaped: rich
    # reads [..] as markup, so a comment "(feed [/min])" raised a MarkupError after the run and a
    # LinuxCNC expression "F[#5/1.5]" was printed as "F".
    console = console or Console()
    verdict = _VERDICT_STYLE.get(report.get("verdict", ""), str(report.get("verdict")))
    # The servo loops' stability (report key ``stable``), named so: beside a chatter warning a bare
    # "stable" reads as a verdict on the cut.
    loop = servo_loops_text(report)
    if report["stable"] is False and not loop.startswith("servo loops not judged"):
        loop = f"[bold red]{loop}[/]"
    console.print(
        f"[bold]{escape(str(report['program']))}[/] on [bold]{escape(str(report['machine']))}[/] "
        f"machine: {verdict} "
        f"({loop}), cycle time {_cell(report['cycle_time_s'], '.3f')} s "
        f"(planned {_cell(report['planned_cycle_time_s'], '.3f')} s), {report['moves']} moves"
        # A report written before the material was recorded has none to name.
        + (f", material {escape(str(report['material']))}" if report.get("material") else ""))
    console.print(
        f"max contour error [bold]{_cell(report['max_contour_error_um'], '.2f')} µm[/]"
        + (f" at line {report['worst_line']}: {escape(report['worst_line_source'] or '')}"
           if report["worst_line"] else ""))
    for more in (drives_contour_text(report), rapid_contour_text(report)):
        if more:
            console.print(escape(more))
    # No vertical rules, the box's one space between columns, cells of 8 characters at most:
    # 4 + 8·8 + 8 = 76 columns.
    table = Table(title="per axis", title_justify="left", box=box.SIMPLE_HEAD, show_edge=False,
                  pad_edge=False, padding=(0, 0))
    table.add_column("axis", no_wrap=True)
    for head, _key, _fmt in _TABLE_COLUMNS:
        table.add_column(head, justify="right", no_wrap=True, min_width=7)
    for a, m in report["axes"].items():
        sat = m["saturation_fraction"]
        row = {**m, "saturation_pct": None if sat is None else 100 * sat}
        cells = [_cell(row[key], fmt) for _h, key, fmt in _TABLE_COLUMNS]
        if sat and 100 * sat < 0.005:  # a few ticks: never a "0.00" beside its warning
            cells[[k for _h, k, _f in _TABLE_COLUMNS].index("saturation_pct")] = "<0.01"
        table.add_row(a.upper(), *cells)
    console.print(table)
    cut, ch = report.get("cutting"), report.get("chatter")
    if cut and (cut["cutting_time_s"] or cut["removed_volume_mm3"]):
        assert ch is not None  # _cutting_sections builds both sections or neither
        pk = cut["peak_force_n"]
        console.print(
            f"cutting {cutting_time_text(report)}, removed {removed_text(cut)}, peak force X/Y/Z "
            f"{_cell(pk['x'], '.1f')}/{_cell(pk['y'], '.1f')}/{_cell(pk['z'], '.1f')} N; "
            + ((("[bold red]chatter[/]" if ch.get("assessed", True) else "[yellow]drive "
                 "vibration[/] (tool chatter not assessed: rigid tool)")
                + f" from t = {_cell(ch['start_time_s'], '.3f')} s (line "
               f"{ch['start_line']}): {_cell(ch['vibration_amplitude_um'], '.1f')} µm at "
               f"{_cell(ch['dominant_frequency_hz'], '.0f')} Hz")
               if ch["detected"] else (
                   "[green]no chatter[/] (non-harmonic "
                   f"{_cell(ch['nonharmonic_rms_um'], '.1f')} µm RMS, chatter level "
                   f"{_cell(ch.get('chatter_level_um'), '.1f')} µm)"
                   if not _not_judged(ch) else
                   f"[yellow]chatter not judged[/] ({escape(not_judged_reason(ch))})")
               if ch.get("assessed", True)
               else "[yellow]chatter not assessed[/] (rigid tool)")
            + f", surface error {_cell(ch['surface_error_um'], '.2f')} µm")
    elif cut:
        console.print(no_cut_text(report))
    ops = (cut or {}).get("operations") or []
    if cut and cut["cutting_time_s"] and ops:
        from minimill.operations import TEXT_COLUMNS, text_cells

        # The columns' widths and the box's single spaces: 80 columns at most.
        table = Table(title="per operation", title_justify="left", box=box.SIMPLE_HEAD,
                      show_edge=False, pad_edge=False, padding=(0, 0))
        for head, _key, _fmt, width in TEXT_COLUMNS:
            table.add_column(head, justify="right", no_wrap=True, min_width=width,
                             max_width=width)
        for op in ops[:20]:
            table.add_row(*text_cells(op))
        console.print(table)
        if len(ops) > 20:
            console.print(f"... and {len(ops) - 20} more operations (report.json)")
    # The first faults of each kind in full; the rest of a kind on one line (a tool
    # overloaded on 78 lines printed 78 paragraphs that differed in time, line and force).
    printed: dict[str, int] = {}
    unprinted: dict[str, list[dict[str, Any]]] = {}
    for f in report["faults"]:
        if printed.get(f["kind"], 0) >= FAULTS_SHOWN_PER_KIND:
            unprinted.setdefault(f["kind"], []).append(f)
            continue
        printed[f["kind"]] = printed.get(f["kind"], 0) + 1
        where = f" (line {f['line']})" if f["line"] else ""
        when = f" at t = {_cell(f['time_s'], '.4f')} s" if f.get("time_s") is not None else ""
        console.print(f"[bold red]fault[/] {escape(f['kind'])}{when}{where}: "
                      f"{escape(f['message'])}")
    for kind, rest in unprinted.items():
        lines = list(dict.fromkeys(str(f["line"]) for f in rest if f["line"]))
        on = f" on line {', '.join(lines[:8])}" if lines else ""
        if len(lines) > 8:
            on += f" and {len(lines) - 8} more lines"
        console.print(f"[bold red]fault[/] {escape(kind)}: {len(rest)} more{on} (all in report.json)")
    for w in report["warnings"]:
        console.print(f"[yellow]warning[/] {escape(w)}")
    # Notes: observations that leave the verdict alone (older run folders have none).
    for n in report.get("notes") or []:
        console.print(f"[dim]note[/] {escape(n)}")
    # The tools with an entry: the table's and those the program declares (which cut with
    # their declared diameter, so the reader needs them as much; they are marked, as no
    # table vouches for them). A tool without an entry cut as the machine's tool, which the
    # interpreter's warning names. (An older report has no source: in_table was both.)
    tools = [t for t in report.get("tools") or []
             if t.get("source", "table" if t["in_table"] else "machine") != "machine"]
    if tools:
        console.print("tools: " + escape(", ".join(
            f"T{t['number']} Ø{_cell(t['diameter_mm'], 'g')} mm"
            f"{' (declared by the program)' if t.get('source') == 'declared' else ''} "
            f"(lines {t['first_line']}-"
            f"{t['last_line']}, {t['cuts']} cuts, simulated as {t['simulated_as']}"
            f"{_stick_out_text(t)})" for t in tools)))
    events = report.get("events") or []
    if events:
        shown = ", ".join(f"{e['code']} (line {e['line']})" for e in events[:8])
        more = f" and {len(events) - 8} more" if len(events) > 8 else ""
        console.print(f"events: {escape(shown)}{more}")
