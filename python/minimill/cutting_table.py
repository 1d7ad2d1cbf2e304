"""The per-line cutting table a process engineer reads (``lines.csv``).

The core accumulates, for every source line the job ran on, the chip, force,
spindle torque/power and removal figures at the sub-step rate
(``crates/minimill-core/src/cutting/lines.rs``); this module turns them into
report units, derives the material removal rate, picks the worst lines and
writes the CSV. Column names and units: docs/INTERFACES.md ("Per-line cutting
table").
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from minimill.cutters import chip_load_max_m

#: CSV columns in order: (name, unit).
COLUMNS: tuple[tuple[str, str], ...] = (
    ("line", ""),
    ("source", ""),
    ("time_s", "s"),
    ("cutting_time_s", "s"),
    ("feed_per_tooth_mm", "mm"),
    ("max_chip_um", "µm"),
    ("mean_chip_um", "µm"),
    ("mrr_mm3_per_s", "mm³/s"),
    ("removed_volume_mm3", "mm³"),
    ("peak_force_x_n", "N"),
    ("peak_force_y_n", "N"),
    ("peak_force_z_n", "N"),
    ("peak_torque_nm", "N·m"),
    ("peak_power_w", "W"),
    ("mean_power_w", "W"),
    ("energy_j", "J"),
    ("chatter", ""),
    ("chatter_rms_um", "µm"),
    ("drilling_time_s", "s"),
    ("mean_thrust_n", "N"),
    ("min_spindle_rpm", "rpm"),
    ("axial_depth_mm", "mm"),
    ("entry_angle_deg", "°"),
    ("exit_angle_deg", "°"),
)


#: ``10**j`` as doubles for ``0 ≤ j ≤ 22``, each exact (``10**j = 2**j · 5**j`` and
#: ``5**22 < 2**53``; an int's conversion is correctly rounded, so exact when it can be).
_POW10 = np.array([float(10**j) for j in range(23)])


def _rounded(values: Sequence[float] | np.ndarray) -> list[float]:
    """Each value rounded to 6 significant digits (deterministic reports); never NaN.

    A zero is kept as it is (most of a table's cells: a rapid's, a line that did not cut;
    the sign kept as the format would give it, without the string), a non-finite value
    becomes 0, any other value ``v`` becomes ``float('%.6g' % v)``: the double nearest the
    decimal of ``v`` rounded to six significant digits (``'%.6g' % v`` is CPython's
    ``PyOS_double_to_string(v, 'g', 6)``, the same as ``format(v, '.6g')``).

    A whole column at once in numpy, exact: with ``e = ⌊log₁₀|v|⌋`` and ``k = 5 − e``,
    ``y = v·10^k`` (``v / 10^−k`` for ``k < 0``: one correctly rounded operation on exact
    operands, ``10^j`` being exact for ``j ≤ 22``) is within half an ulp of the real
    ``v·10^k``, at most ``2⁻³⁴ ≈ 5.8e-11`` below ``10⁶ < 2²⁰``. So where
    ``10⁵ ≤ |y| < 10⁶`` (the six digits are ``y``'s integer part) and ``y``'s fraction is
    more than ``1e-9`` from ½ (no tie nor near-tie to decide), ``N = rint(y)`` is the
    real value rounded to its six digits, the format's digits, and ``N / 10^k`` (``N·10^−k``),
    again one correctly rounded operation on exact operands, is the double nearest
    ``N·10⁻ᵏ``: the parsed string's value. Everywhere else (a near-tie, ``log₁₀`` off by one
    at a power of ten, ``|k| > 22``: subnormals, magnitudes above 10²⁷) the value takes the
    format itself, a handful of a table's cells. The per-value format was a third of the
    table's time (the six-minute pocket's 1865 lines × 18 columns)."""
    a = np.asarray(values, dtype=np.float64)
    v = np.where(np.isfinite(a), a, 0.0)
    mag = np.abs(v)
    nonzero = mag > 0.0
    with np.errstate(divide="ignore"):
        k = 5.0 - np.floor(np.log10(np.where(nonzero, mag, 1.0)))
    cand = nonzero & (np.abs(k) <= 22.0)
    p = _POW10[np.where(cand, np.abs(k), 0.0).astype(np.intp)]
    up = k >= 0.0
    y = np.where(up, v * p, v / p)
    n = np.rint(y)
    ay = np.abs(y)
    exact = cand & (ay >= 1e5) & (ay < 1e6) & (np.abs(y - np.floor(y) - 0.5) > 1e-9)
    out: list[float] = np.where(exact, np.where(up, n / p, n * p), v).tolist()
    for i in np.flatnonzero(nonzero & ~exact).tolist():
        # printf-style on purpose: the cheaper spelling of the same conversion (docstring).
        out[i] = float("%.6g" % out[i])  # noqa: UP031
    return out


#: The last table's rows before the chatter column, with each row's (chatter, judged):
#: ``(lines, source_lines, rows, flags)``. A job's report reads the table three times (its
#: cutting section, its warnings, the result's table), each time with its own
#: ``chatter_assessed``; the rows are built once (0.1 s of the six-minute pocket's
#: 1864 lines). Keyed by the identity of the core's dict and of the source, which it
#: holds, so that an object's id cannot be reused for another while it is cached.
_LAST: tuple[Any, Any, list[dict[str, Any]], list[tuple[bool, bool]]] | None = None


@dataclass
class LineTable:
    """One row per source line the job ran on (in order of first appearance).

    ``rows`` are dicts keyed by :data:`COLUMNS` (report units: mm, µm, N, W, J, s).
    ``chatter`` is None on every row when the job could not assess chatter (a rigid
    tool: report ``chatter.assessed`` false), and on a row no detector window looked at
    (``chatter_rms_um`` too): never a "no" the model cannot claim.
    """

    rows: list[dict[str, Any]]

    @classmethod
    def from_core(cls, lines: dict[str, Any] | None, source_lines: list[str], *,
                  chatter_assessed: bool) -> LineTable:
        """From the core's column dict (``raw["cutting"]["lines"]``, SI).

        ``chatter_assessed``: whether the tool carries a mode that can chatter
        (``minimill.report.chatter_assessed``); without one the chatter column is None.
        """
        if not lines:
            return cls([])
        global _LAST
        last = _LAST
        if last is not None and last[0] is lines and last[1] is source_lines:
            base, flags = last[2], last[3]
        else:
            base, flags = _base_rows(lines, source_lines)
            _LAST = (lines, source_lines, base, flags)
        rows = []
        for row, (chatter, judged) in zip(base, flags, strict=True):
            r = dict(row)
            r["chatter"] = chatter if chatter_assessed and judged else None
            rows.append(r)
        return cls(rows)

    def cutting_rows(self) -> list[dict[str, Any]]:
        """The rows of lines on which a tooth cut."""
        return [r for r in self.rows if r["cutting_time_s"] > 0]

    def worst(self, n: int = 10) -> list[dict[str, Any]]:
        """The ``n`` worst cutting lines: chattering lines first, then by peak
        resultant force, then by peak power."""
        def key(r: dict[str, Any]) -> tuple[bool, float, float]:
            f = math.sqrt(r["peak_force_x_n"] ** 2 + r["peak_force_y_n"] ** 2
                          + r["peak_force_z_n"] ** 2)
            return (bool(r["chatter"]), f, r["peak_power_w"])
        # `sorted(..., reverse=True)[:n]` (ties in the table's order), without sorting all
        # the lines: heapq documents nlargest as exactly that.
        return heapq.nlargest(n, self.cutting_rows(), key=key)

    def to_csv(self) -> str:
        """The table as CSV text, a header of ``name [unit]`` columns."""
        import csv
        import io

        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        w.writerow([f"{name} [{unit}]" if unit else name for name, unit in COLUMNS])
        for r in self.rows:
            w.writerow([r[name] for name, _ in COLUMNS])
        return out.getvalue()

    def to_dict(self) -> dict[str, Any]:
        return {"columns": [name for name, _ in COLUMNS], "rows": self.rows}


#: A run of consecutive cutting lines is judged when it cut this long together, s: a graze
#: of a few servo ticks says nothing about the cut, 10 ms (8 tooth passes of a two-flute
#: tool at 24 000 rpm) does.
MIN_JUDGED_CUT_S = 0.01


def judged_runs(rows: list[dict[str, Any]], cut_lines: Collection[int] | None = None
                ) -> list[list[dict[str, Any]]]:
    """The runs of consecutive cutting rows (no line without cutting between them) that cut
    at least `MIN_JUDGED_CUT_S` together: what the per-line warnings judge. A dense path
    cuts a few ms per line (0.2 mm segments at 3 m/min: 4 ms): its lines are one cut,
    judged as the one long line they replace would be; an isolated graze is not. With
    ``cut_lines`` (`minimill.verdict.programmed_cut_lines`: lines with a feed move that is
    not a straight retract), a cutting row is one of those lines that removed material; the
    rest (G0 lines, retracts) cut nothing as programmed and end a run."""
    out: list[list[dict[str, Any]]] = []
    run: list[dict[str, Any]] = []
    run_s = 0.0
    for r in [*rows, None]:
        if r is not None and r["cutting_time_s"] > 0 and (
                cut_lines is None or (r["line"] in cut_lines and r["removed_volume_mm3"] > 0)):
            run.append(r)
            run_s += r["cutting_time_s"]
            continue
        if run_s >= MIN_JUDGED_CUT_S:
            out.append(run)
        run, run_s = [], 0.0
    return out


#: Most torque a spindle's motor gives, as a multiple of its rated torque: an induction
#: motor's breakdown (pull-out) torque is typically 2-3x its rated torque, and a spindle's VFD
#: limits its current to 1.5-2x rated for seconds. A line whose torque averaged over its cut
#: passes this stalls the spindle; the simulation holds the programmed speed
#: (``spindle.speed_drop_at_rated_torque_rpm`` only slows it, to half at most), so that line's
#: forces are those of a cut the machine cannot make. The mean, not the peak: the rotor's
#: inertia carries it through a tooth's peak. The mean is the line's mean power over its lowest
#: loaded speed: exact where the speed is held (the default), an upper bound (by at most 2x)
#: with a speed drop.
SPINDLE_STALL_TORQUE_FACTOR = 3.0


def _judge(r: dict[str, Any], hi: tuple[float, str, int], lo: float, rubs: bool, p_rated: float,
           t_rated: float, kinds: dict[str, list[str]]) -> None:
    """One judged row's chip-load (``hi``: its tool's largest feed per tooth, mm, the
    warning's words for it and the tool's teeth), rubbing (``rubs``: its run's) and spindle warnings."""
    ln = r["line"]
    rpm = r["min_spindle_rpm"]
    mean_torque = r["mean_power_w"] / (rpm * math.pi / 30) if rpm > 0 else 0.0
    if mean_torque > SPINDLE_STALL_TORQUE_FACTOR * t_rated:
        kinds.setdefault(
            f"mean spindle torque over the cut above {SPINDLE_STALL_TORQUE_FACTOR:g}× the rated "
            f"{t_rated:.3g} N·m, more than a spindle's motor gives: it stalls there, while the "
            "simulation holds the programmed speed, so these lines' forces are those of a cut "
            "the machine cannot make (raise S or take a lighter cut)", []
        ).append(f"{ln} ({mean_torque:.3g} N·m, {mean_torque / t_rated:.3g}×)")
    if r["feed_per_tooth_mm"] > hi[0]:
        # With the feed that keeps the lines at that chip load, F = f_z · z · n, once for the
        # lines at one speed.
        f_max = (f" (at S{rpm:.0f}: F ≤ {hi[0] * hi[2] * rpm:.0f} mm/min)"
                 if rpm > 0 and hi[2] > 0 else "")
        kinds.setdefault(hi[1] + f_max, []).append(f"{ln} ({r['feed_per_tooth_mm']:.4g})")
    elif rubs:
        kinds.setdefault(f"thickest chip below {lo * 1e3:.3g} µm: the edge rubs (raise the "
                         "feed per tooth)", []).append(f"{ln} ({r['max_chip_um']:.3g} µm)")
    if r["peak_torque_nm"] > t_rated:
        kinds.setdefault(f"peak spindle torque above the rated {t_rated:.3g} N·m", []
                         ).append(f"{ln} ({r['peak_torque_nm']:.3g} N·m)")
    elif r["peak_power_w"] > p_rated:
        kinds.setdefault(f"cutting power above the spindle's rated {p_rated:.4g} W", []
                         ).append(f"{ln} ({r['peak_power_w']:.4g} W)")


def _judge_speed(r: dict[str, Any], diameter_m: float, v_max: float,
                 kinds: dict[str, list[str]]) -> None:
    """One judged row's cutting speed ``V_c = π D n`` (its cutter's diameter, the spindle's
    speed on the line) against ``tool.cutting_speed_max_m_per_s``, with the S that keeps it
    there: a tool run past the tool makers' speed for its material wears and burns in minutes
    (titanium at an aluminium job's 441 m/min: five times ISCAR's 90)."""
    rpm = r["min_spindle_rpm"]
    v = math.pi * diameter_m * rpm / 60.0
    if rpm > 0 and v > v_max:
        s_max = v_max * 60.0 / (math.pi * diameter_m)
        kinds.setdefault(f"cutting speed above the {v_max * 60:.0f} m/min recommended for the "
                         "tool in this material (tool.cutting_speed_max_m_per_s): it wears and "
                         "burns; lower S", []
                         ).append(f"{r['line']} ({v * 60:.0f} m/min at S{rpm:.0f} on Ø"
                                  f"{diameter_m * 1e3:.3g} mm: S ≤ {s_max:.0f})")


def line_warnings(table: LineTable, tool: dict[str, Any], spindle: dict[str, Any],
                  cut_lines: Collection[int] | None = None,
                  cutters_of: Mapping[int, tuple[str, dict[str, Any]]] | None = None
                  ) -> list[str]:
    """Warnings a process engineer acts on, one per kind listing the lines:

    The lines judged are those of `judged_runs` (a dense path is judged as the line it
    replaces, a graze of a few ticks is not; with ``cut_lines``, only feed lines that
    removed material: no G0 line, no straight retract).

    - chip load: the commanded feed per tooth above ``tool.chip_load_max_m`` (``tool``: the
      machine's tool; a line in ``cutters_of``, `minimill.cutters.line_cutters`, is judged
      against its own tool's, ∝ its diameter, `minimill.cutters.chip_load_max_m`, and the
      warning names that tool), or the
      thickest chip a tooth really cut below ``tool.chip_load_min_m`` (on a line shorter
      than `MIN_JUDGED_CUT_S`, the thickest of its run; a low radial
      immersion thins the chip below the feed per tooth; the edge then rubs instead of
      shearing: heat, wear, poor finish); a line with no chip counted (thickest chip 0:
      its teeth only skimmed, under 5 µm axially) is not said to rub;
    - spindle: a line's peak torque ``Σ F_T R`` above the rated torque
      ``P_rated/ω_rated``, or its peak power above the rated power (a VFD spindle
      gives constant torque below its rated speed, constant power above it).
    """
    lo, hi = tool["chip_load_min_m"] * 1e3, tool["chip_load_max_m"] * 1e3  # mm
    own = (hi, f"chip load above the tool's recommended {hi:.4g} mm/tooth",
           int(tool.get("teeth", 0)))
    his: dict[str, tuple[float, str, int]] = {}  # by tool name

    def hi_of(line: int) -> tuple[float, str, int]:
        cut = cutters_of.get(line) if cutters_of else None
        # (a diameter read in mm or in m: equal within its rounding)
        if cut is None or abs(cut[1]["diameter_m"] - tool["diameter_m"]) <= 1e-9 * tool[
                "diameter_m"]:
            return own
        name, section = cut
        if name not in his:
            h = chip_load_max_m(tool, section) * 1e3
            his[name] = (h, f"chip load above the recommended {h:.4g} mm/tooth of {name} "
                            f"(tool.chip_load_max_m × its D/{tool['diameter_m'] * 1e3:g} mm)",
                         int(section["teeth"]))
        return his[name]
    p_rated = spindle["rated_power_w"]
    t_rated = p_rated / (spindle["rated_speed_rpm"] * 2 * math.pi / 60)
    kinds: dict[str, list[str]] = {}
    v_max = float(tool.get("cutting_speed_max_m_per_s", math.inf))

    def diameter_of(line: int) -> float:
        cut = cutters_of.get(line) if cutters_of else None
        return float(cut[1]["diameter_m"] if cut is not None else tool.get("diameter_m", 0.0))
    for run in judged_runs(table.rows, cut_lines):
        # A line that cut 10 ms on its own is judged by its own chip; a shorter one by its
        # run's thickest: where a dense path enters or leaves the stock its segments cut
        # slivers of the one cut, they do not rub on their own. A line whose thickest chip
        # is 0 counted no chip at all: every tooth that touched the stock there engaged
        # less than the core's FLOOR_SKIM_M (5 µm) axially (the tool's end following the
        # floor a pass left, a wall already cut), so there is no chip to call too thin: it
        # is not judged for rubbing, nor does it make its run's chip look thin. (A feed per
        # tooth too thin to cut at all is `verdict.uncut_passage_warning`'s, by the
        # programmed F/(S·z).)
        chips = [r["max_chip_um"] for r in run if r["max_chip_um"] > 0]
        run_rubs = bool(chips) and max(chips) * 1e-3 < lo
        for r in run:
            rubs = 0 < r["max_chip_um"] * 1e-3 < lo and (
                run_rubs or r["cutting_time_s"] >= MIN_JUDGED_CUT_S)
            _judge(r, hi_of(r["line"]), lo, rubs, p_rated, t_rated, kinds)
            _judge_speed(r, diameter_of(r["line"]), v_max, kinds)
    out = []
    for what, where in kinds.items():
        more = f" and {len(where) - 5} more" if len(where) > 5 else ""
        out.append(f"{what} on line {', '.join(where[:5])}{more}")
    return out


def _base_rows(lines: dict[str, Any], source_lines: list[str]
               ) -> tuple[list[dict[str, Any]], list[tuple[bool, bool]]]:
    """The table's rows from the core's columns with the chatter column None, and each
    row's (chatter, judged) to fill it with (:meth:`LineTable.from_core`)."""
    rows: list[dict[str, Any]] = []
    flags: list[tuple[bool, bool]] = []
    n_src = len(source_lines)
    # Run folders of earlier versions lack the column: every line was "judged" then.
    judged_col = lines["chatter_judged"] if "chatter_judged" in lines else [True] * len(lines["line"])
    # Whole columns in report units, then rounded (`_rounded`): the core's columns are lists
    # of floats, which the arithmetic and the rounding take as they are.
    cut_t = lines["cutting_time_s"]
    drill_t = lines["drilling_time_s"]
    energy = lines["energy_j"]
    removed = [v * 1e9 for v in lines["removed_volume_m3"]]
    # MRR over the time the line cut (volume the height map lost / cutting time).
    mrr = [v / t if t > 0 else 0.0 for v, t in zip(removed, cut_t, strict=True)]
    mean_power = [e / t if t > 0 else 0.0 for e, t in zip(energy, cut_t, strict=True)]
    # End cutting (drilling, plunges): its time and mean thrust over it.
    mean_thrust = [j / t if t > 0 else 0.0
                   for j, t in zip(lines["thrust_impulse_ns"], drill_t, strict=True)]
    r = _rounded
    # The engagement arc (core's `EngagedArc`); run folders of earlier versions lack it.
    n_rows = len(lines["line"])
    depth_mm = r([v * 1e3 for v in lines.get("axial_depth_m", [0.0] * n_rows)])
    # (to 1e-4°: an arc's end at 0 or π comes out of acos within rounding of it)
    entry_deg = r([round(math.degrees(v), 4) for v in lines.get("entry_angle_rad", [0.0] * n_rows)])
    exit_deg = r([round(math.degrees(v), 4) for v in lines.get("exit_angle_rad", [0.0] * n_rows)])
    for (line, time_s, cut_s, fz_mm, chip_max_um, chip_mean_um, mrr_mm3_s, removed_mm3, fx, fy,
         fz, torque, power, mean_power_w, energy_j, chatter, judged, rms_um, drill_s, thrust_n,
         rpm, depth, entry, exit_) in zip(
            lines["line"], r(lines["time_s"]), r(cut_t),
            r([v * 1e3 for v in lines["feed_per_tooth_m"]]),
            r([v * 1e6 for v in lines["max_chip_m"]]), r([v * 1e6 for v in lines["mean_chip_m"]]),
            r(mrr), r(removed), r(lines["peak_force_x_n"]), r(lines["peak_force_y_n"]),
            r(lines["peak_force_z_n"]), r(lines["peak_torque_nm"]), r(lines["peak_power_w"]),
            r(mean_power), r(energy), lines["chatter"], judged_col,
            r([v * 1e6 for v in lines["chatter_rms_m"]]), r(drill_t), r(mean_thrust),
            r(lines["min_rpm"]), depth_mm, entry_deg, exit_deg, strict=True):
        line = int(line)
        judged = bool(judged)
        flags.append((bool(chatter), judged))
        rows.append({
            "line": line,
            "source": source_lines[line - 1].strip() if 0 < line <= n_src else "",
            "time_s": time_s,
            "cutting_time_s": cut_s,
            "feed_per_tooth_mm": fz_mm,
            "max_chip_um": chip_max_um,
            "mean_chip_um": chip_mean_um,
            "mrr_mm3_per_s": mrr_mm3_s,
            "removed_volume_mm3": removed_mm3,
            "peak_force_x_n": fx,
            "peak_force_y_n": fy,
            "peak_force_z_n": fz,
            "peak_torque_nm": torque,
            "peak_power_w": power,
            "mean_power_w": mean_power_w,
            "energy_j": energy_j,
            # None where no detector window looked at the line (a rapid, a cut too
            # short or too interrupted for a spectrum), as for a rigid tool.
            # Set per table (``chatter_assessed``): LineTable.from_core.
            "chatter": None,
            "chatter_rms_um": rms_um if judged else None,
            "drilling_time_s": drill_s,
            "mean_thrust_n": thrust_n,
            # The lowest loaded spindle speed while cutting (spindle.speed_drop_*).
            "min_spindle_rpm": rpm,
            # The widest arc a tooth cut (immersion angles from the feed's left normal,
            # M3) and its deepest axial engagement: the line's lobe case (`arc_cut`).
            "axial_depth_mm": depth,
            "entry_angle_deg": entry,
            "exit_angle_deg": exit_,
        })
    return rows, flags
