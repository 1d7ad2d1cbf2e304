"""Running a whole G-code job: parse, plan, simulate the three axes, report.

The job is streamed: the planner's per-move profiles (``MotionPlan``) go to
the Rust core once (``MotionPlan.sampler``), and the core's ``JobSimulator``
samples and simulates them a few seconds of motion at a time
(``JobSimulator.feed_plan``: no setpoint arrays in Python); it holds the axes'
state, the full-rate metrics and the decimated recording. Memory is bounded by
one chunk plus the recording, whatever the length of the program. The physics
runs in the core; this module only wires the stages together and shapes the
result.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill import _core, cutters, workpiece
from minimill.config import AXES, Machine
from minimill.cutting_table import LineTable
from minimill.hunting import hunting_notes_started
from minimill.planner.feed_limits import feed_clamp_warning
from minimill.planner.sampling import CHUNK
from minimill.program import Program
from minimill.report import build_report, chatter_column_judged
from minimill.results import Result, panels, plain

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.figure import Figure

#: Names of the recorded signals (all SI; arrays of shape (n,) or (n, 3)).
SIGNALS = ("t", "commanded", "actual", "encoder", "current", "voltage", "contour_error", "line")


@dataclass
class JobResult(Result):
    """The outcome of a simulated job.

    Attributes:
        report: the JSON report as a dict (see :func:`minimill.report.build_report`).
        signals: recorded signals at the recording rate: ``t`` (s), ``commanded``,
            ``actual`` (true sled positions) and ``encoder`` (what the controller
            sees) as (n, 3) arrays in m, ``current`` (A) and ``voltage`` (V) as
            (n, 3), ``contour_error`` (n,) in m; with cutting, ``cutting_force``
            (n, 3) in N: the mean force on the tool over each recorded tick.
        program: the interpreted program.
        plan: the motion plan (``minimill.planner.MotionPlan``: per-move profiles,
            ``cycle_time_s``, ``path``); the servo-rate setpoints are sampled from it
            on demand (:attr:`trajectory`).
        machine: the machine it ran on.
        lines: the per-line cutting table (:class:`minimill.cutting_table.LineTable`:
            feed per tooth, chip, MRR, peak force, spindle torque and power, chatter per
            source line; ``lines.csv`` in :meth:`save`).
    """

    report: dict[str, Any]
    signals: dict[str, np.ndarray]
    program: Program
    plan: Any
    machine: Machine
    source_lines: list[str] = field(default_factory=list)
    #: The per-line cutting table (empty without cutting; docs/INTERFACES.md).
    lines: LineTable = field(default_factory=lambda: LineTable([]))
    #: The stock's final height map (``top_m`` (ny, nx) m, ``origin_m`` [x, y], ``cell_m``
    #: [dx, dy]); None without cutting.
    stock: dict[str, Any] | None = None
    #: :meth:`_advise_overload`'s answer once asked (a tuple of it), None before
    _overload_advice: tuple[str | None] | None = field(default=None, init=False, repr=False,
                                                       compare=False)

    @property
    def trajectory(self) -> Any:
        """The whole planned trajectory at the servo rate, sampled now from :attr:`plan`
        (≈ 100 bytes per servo tick: 1.8 GB for an hour at 5 kHz; prefer
        ``plan.chunks()`` or ``plan.sample(start, stop)`` for long jobs)."""
        return self.plan.trajectory()

    @property
    def stable(self) -> bool:
        return bool(self.report["stable"])

    def advise_chatter(self) -> str | None:
        """When the job chattered, what the lobes say of it: the critical depth of its main
        chattering cut (the lobe case its lines cut longest) at its speed, the spindle speeds
        at which that cut is stable and the depth that is at its own, then its other cases
        beyond their lobes (:func:`minimill.line_lobes.chatter_advice`). The text is added
        first to the report's ``notes`` and its numbers as ``report["chatter"]["advice"]``
        (the ``--json`` form of docs/optimize.md, "Chatter at every feed", with ``line``,
        ``chattering_lines``, ``text``; docs/cutting.md); returns the text, or None (no
        chatter, or no line the lobes can be drawn for). It costs a lobe diagram and a few
        semi-discretizations (≈ 0.5–1.5 s):
        `minimill simulate` asks for it, :func:`run_job` does not (a sweep's or the
        optimiser's runs need no advice). Asked again, it returns the first answer."""
        chatter = self.report.get("chatter")
        if not chatter or not chatter.get("detected"):
            return self._advise_overload()
        if "advice" in chatter:
            return chatter["advice"]["text"] if chatter["advice"] else None
        from minimill.line_lobes import chatter_advice

        found = chatter_advice(self)
        if found is None:
            chatter["advice"] = None
            return None
        way, lines = found
        text = way.advice_text(lines, started=chatter.get("start_line"))
        # (what the text does not advise, the numbers do not either: WayOut.to_dict)
        chatter["advice"] = {**_rounded_advice(way.to_dict()), "line": way.cut.line,
                             "chattering_lines": lines, "text": text}
        # first of the notes: they follow the warnings, this one the chatter warning's
        self.report.setdefault("notes", []).insert(0, text)
        return text

    def _advise_overload(self) -> str | None:
        """:meth:`advise_chatter` for a job the monitor judged no chatter in but whose tool
        overloaded or broke by its own swing (`minimill.report.overload_from_vibration`, the
        tool broken before a monitor window filled): what the lobes say of that line's cut
        (`minimill.line_lobes.WayOut.overload_text`), first of the report's notes; None where
        no such fault, no lobe case, or the lobes put the cut below its lobe. Asked again, the
        first answer."""
        from minimill.report import FROM_VIBRATION

        if self._overload_advice is not None:
            return self._overload_advice[0]
        self._overload_advice = (None,)
        fault = next((f for f in self.report.get("faults") or []
                      if f.get("kind") in ("tool_overload", "tool_broken")
                      and FROM_VIBRATION in str(f.get("message")) and f.get("line")), None)
        if fault is None:
            return None
        from dataclasses import replace

        from minimill import cutters
        from minimill.line_lobes import line_cut, programmed_feed_per_tooth_m, way_out

        cut = line_cut(self, int(fault["line"]))
        if cut is None:
            return None
        # the lobes of the cut as programmed: the table's feed is the one the tool had until
        # it broke, in the line's acceleration where it broke early
        teeth = int(cutters.section(self.machine, cut.tool)["teeth"])
        cut = replace(cut, feed_per_tooth_m=max(cut.feed_per_tooth_m, programmed_feed_per_tooth_m(
            self.program, cut.line, teeth)))
        try:
            way = way_out(self.machine, cut)
        except ValueError:  # no tool mode the lobes can be drawn of
            return None
        if way.basis != "lobes":
            return None
        text = way.overload_text(str(fault["kind"]))
        self.report.setdefault("notes", []).insert(0, text)
        self._overload_advice = (text,)
        return text

    def to_dict(self) -> dict[str, Any]:
        """The JSON report (:attr:`report`) as plain data; the signals are in
        :meth:`save`'s ``signals.npz``."""
        out = plain(self.report)
        assert isinstance(out, dict)
        return out

    def to_json(self, **kw: Any) -> str:
        """The report as JSON text (deterministic: sorted keys, fixed precision;
        ``kw`` to :func:`json.dumps`)."""
        import json

        return json.dumps(self.to_dict(), **{"indent": 2, "sort_keys": True, "allow_nan": False,
                                             **kw}) + "\n"

    def plot(self, ax: Any = None, **kw: Any) -> Figure:
        """Following error (true and as the encoder sees it), current and voltage of
        every axis against time (seed Fig. 4) into three axes or a new bare figure;
        returns the figure (``minimill.results``'s convention; ``kw`` to the lines).
        The run folder's PNGs are :meth:`save`'s."""
        from minimill.plots import draw_axis_signals

        fig, rows = panels(ax, 3, figsize=(10, 8))
        draw_axis_signals(self, rows, **kw)
        fig.suptitle(f"{self.report['program']}: axis signals")
        return fig

    def save(self, out_dir: str | os.PathLike[str], plots: bool = True,
             html: bool = True) -> list[Path]:
        """Write the run folder (:mod:`minimill.run_folder`): ``report.json``, ``signals.npz``,
        ``scene.npz``, ``machine.yaml`` and (optionally) ``report.html`` and the PNG plots.

        The folder is written as a unit (:func:`minimill.files.atomic_dir`): into a
        temporary folder beside ``out_dir``, renamed into place when complete; an
        existing run folder there is replaced whole. Returns the final paths.
        """
        from pathlib import Path

        from minimill import run_folder
        from minimill.files import atomic_dir

        out = Path(out_dir)
        with atomic_dir(out) as tmp:
            names = [p.name for p in run_folder.write(self, tmp, plots, html)]
        return [out / n for n in names]


def _rounded_advice(d: Any, key: str = "") -> Any:
    """`WayOut.to_dict`'s numbers as the report gives its own: speeds to 0.1 rpm, depths to
    0.1 µm, the immersion to 0.001 (the lobes' grid is finer than any of them means)."""
    if isinstance(d, dict):
        return {k: _rounded_advice(v, k) for k, v in d.items()}
    if isinstance(d, list):
        return [_rounded_advice(v, key) for v in d]
    if isinstance(d, float):
        return round(d, 4 if key.endswith("_mm") else 3 if key == "radial_immersion" else 1)
    return d


def cutting_config(machine: Machine, program: Program | None = None) -> dict[str, Any]:
    """The machine sections the core's cutting process reads (docs/cutting.md).

    The machine file gives the stock in work coordinates (it moves with the work
    offset, as a part clamped where the program expects it) or sizes it from the
    program (``stock.from_program``, see :func:`minimill.workpiece.stock_work_mm`);
    the core takes it in machine coordinates: the faces plus the G54 offset.
    ``cutters`` holds the program's cutters (:func:`minimill.cutters.cutter_set`; the first
    is in the spindle at the start): the per-tick ``cutter`` of ``JobSimulator.feed``
    (:func:`move_columns`) indexes them. ``tool`` stays the machine's own tool, the one whose
    bending mode ``axes.*.compliance`` is: the core scales each cutter's mode from it by
    the beam formulas (``Cutter::scaled_mode`` in ``cutting/tool.rs``).
    """
    out = {k: machine.section(k) for k in ("tool", "material", "stock", "cutting", "drilling",
                                           "spindle")}
    # The program's cutters (minimill.cutters): the per-tick ``cutter`` indexes them.
    cutter_set = cutters.cutter_set(machine, program)
    out["cutters"] = cutter_set.config()
    lo, hi = workpiece.stock_work_mm(machine, program)
    w = machine.work_offset_mm
    stock = dict(out["stock"])
    for i, a in enumerate(AXES):
        stock[f"{a}_min_m"] = (lo[i] + w[i]) * 1e-3
        stock[f"{a}_max_m"] = (hi[i] + w[i]) * 1e-3
    out["stock"] = stock
    return out


def move_columns(machine: Machine, program: Program) -> dict[str, np.ndarray]:
    """Per program move, what the core takes per tick besides the setpoints
    (``JobSimulator.feed``'s keyword arrays, indexed by each tick's move):
    ``spindle_rpm`` (signed rpm) and ``cutter`` (index into ``cutting_config``'s
    ``cutters``). One row ([0]) for an empty program."""
    per_move = cutters.cutter_set(machine, program).per_move
    return {"spindle_rpm": _move_rpm(program),
            "cutter": np.ascontiguousarray(per_move if len(per_move) else [0], dtype=np.int32)}


def _move_rpm(program: Program) -> np.ndarray:
    """Spindle speed of every program move (rpm, signed), [0] for an empty program."""
    rpm = program.state_column("spindle_rpm")
    return np.asarray(rpm if len(rpm) else [0.0], dtype=np.float64)


def spindle_rpm(program: Program, trajectory: Any) -> np.ndarray:
    """Spindle speed (rpm, signed: + M3, − M4, 0 stopped) at every servo sample
    of ``trajectory`` (anything with ``move_index``: a whole trajectory or a chunk)."""
    return np.ascontiguousarray(_move_rpm(program)[np.asarray(trajectory.move_index)], dtype=np.float64)


def sampled_moves(plan: Any) -> np.ndarray:
    """Indices in ``program.moves`` of the moves at least one servo sample falls on.

    Exactly the moves of ``plan.trajectory().move_index``, from the segment end
    times alone: sample ``k`` (at ``t = k/rate``) lies on segment
    ``min(searchsorted(t_end, t, "right"), L − 1)``, so the samples before the
    end of segment ``j`` are the ``k`` with ``k/rate < t_end[j]``.
    """
    geo = plan.geometry
    if len(geo) == 0:
        return np.zeros(1, dtype=np.int64)
    n, rate = plan.n_samples, plan.limits.servo_rate_hz
    t_end = np.asarray(plan.profiles.t_end[:-1], dtype=np.float64)
    # First k with k/rate >= t_end: ceil(t_end·rate), corrected for rounding.
    c = np.clip(np.ceil(t_end * rate), 0, n).astype(np.int64)
    for _ in range(2):
        c -= (c > 0) & ((c - 1) / rate >= t_end)
        c += (c < n) & (c / rate < t_end)
    before = np.concatenate([[0], c, [n]])
    has_samples = np.diff(before) > 0
    return np.asarray(geo.move_index, dtype=np.int64)[has_samples]


def spindle_rpm_range(program: Program, plan: Any) -> tuple[float, float] | None:
    """(lowest nonzero, highest) |rpm| over the job's servo samples; None if the
    spindle never turns. The core sizes the cutting sub-steps and delay line with it."""
    rpm = np.abs(_move_rpm(program)[sampled_moves(plan)])
    turning = rpm[rpm != 0.0]
    return (float(turning.min()), float(turning.max())) if len(turning) else None


def load_program(source: str | os.PathLike[str] | Program, machine: Machine,
                 **gcode_options: Any) -> tuple[Program, list[str]]:
    """Interpret a G-code file (or take an already interpreted program).

    ``gcode_options`` go to `parse_gcode` (``default_units``, ``tool_table``,
    ``subroutine_path``, ``spindle_rpm``; the CLI's ``--units``, ``--tool-table``,
    ``--subroutine-path``, ``--spindle-rpm``).
    """
    if isinstance(source, Program):
        return source, []
    from minimill.gcode import parse_gcode
    from minimill.gcode.lexer import source_lines

    path = os.fspath(source)
    with open(path, "rb") as f:
        raw = f.read()
    text = raw.decode("utf-8", errors="surrogateescape")
    options = {**workpiece.parse_options(machine), **gcode_options}
    program = parse_gcode(text, source=path, **options)
    return program, source_lines(text)


def _feed_args(part: Any, per_move: dict[str, np.ndarray]
               ) -> tuple[tuple[np.ndarray, ...], dict[str, np.ndarray]]:
    """``JobSimulator.feed`` arguments of one sampled chunk: the setpoints, and the
    per-move columns (:func:`move_columns`) at each tick's move."""
    move = np.asarray(part.move_index)
    return ((np.ascontiguousarray(part.position, dtype=np.float64),
             np.ascontiguousarray(part.velocity, dtype=np.float64),
             np.ascontiguousarray(part.acceleration, dtype=np.float64),
             np.ascontiguousarray(part.line, dtype=np.int32),
             np.ascontiguousarray(part.path_index, dtype=np.int32)),
            {k: np.ascontiguousarray(v[move]) for k, v in per_move.items()})


def _feed_plan(sim: Any, sampler: Any, start: int, stop: int,
               per_move: dict[str, np.ndarray]) -> int:
    """Simulate the plan's ticks ``start ≤ k < stop``, sampled by the core
    (``JobSimulator.feed_plan``) with the per-move columns (:func:`move_columns`)."""
    return int(sim.feed_plan(sampler, start, stop, **per_move))


def recording_interval(machine: Machine, total_ticks: int) -> int:
    """Ticks between recorded samples: the recording rate, coarsened when a job
    would record more than ``recording.max_samples`` rows (a long job keeps its
    memory bounded; the metrics are taken at every tick regardless)."""
    rec = machine.section("recording")
    every = max(1, round(machine.servo_rate_hz / rec["rate_hz"]))
    return max(every, math.ceil(total_ticks / rec["max_samples"]))


def _hold_args(last: tuple[tuple[np.ndarray, ...], dict[str, np.ndarray]], ticks: int
               ) -> tuple[tuple[np.ndarray, ...], dict[str, np.ndarray]]:
    """Feed arguments that hold the last setpoint still for ``ticks`` ticks (same
    line, path segment, spindle speed and cutter as the program's last sample)."""
    pos, _vel, _acc, line, path_index = (a[-1:] for a in last[0])
    hold = np.repeat(pos, ticks, axis=0)
    zeros = np.zeros_like(hold)
    return ((hold, zeros, zeros.copy(), np.repeat(line, ticks), np.repeat(path_index, ticks)),
            {k: np.repeat(v[-1:], ticks) for k, v in last[1].items()})


def _never_started(report: dict[str, Any]) -> None:
    """Say why the spindle was stopped where a program that never starts it crashed.

    The interpreter does not warn about feed moves before any M3/M4 (a test snippet or a
    plotter's program never starts a spindle: `stopped_feed_warning`); where such a
    program's tool reaches the stock, the ``spindle_off_in_cut`` fault is the place to say
    that the program itself never started it, and what a router whose spindle is switched
    on by hand needs to be simulated cutting.
    """
    # A program that starts it and then stops it (M3 before M6, S0, M5) has the
    # interpreter's warning naming each run and its cause: the fault needs no more.
    from minimill.gcode.spindle import STOPPED_FEED_WARNING

    if any(w.startswith(STOPPED_FEED_WARNING) for w in report["warnings"]):
        return
    for f in report["faults"]:
        if f["kind"] == "spindle_off_in_cut":
            f["message"] += ("; the program never starts the spindle (no M3 or M4 at a "
                             "nonzero S): for a spindle switched on by hand, simulate it "
                             "turning with --spindle-rpm <rpm> (spindle_rpm= in the API) or "
                             "put S<rpm> M3 at the program's start")


#: How the interpreter's stopped-spindle warning ends (`minimill.gcode.spindle`), said before
#: the run: the hazard it names, which the run then shows or not.
_STOPPED_CRASH_TAIL = "; a cut there crashes the tool into the stock"


#: The depth a stopped tool may graze the stock's top by and not crash, mm: the core's
#: ``FLOOR_SKIM_M`` (cutting/mod.rs), below which it raises no ``spindle_off_in_cut``.
GRAZE_MM = 5e-3
#: The cutting faults the core keeps at most (cutting/mod.rs: ``faults.len() < 100``): past
#: them a stopped tool's crash is raised no more.
CORE_CUT_FAULTS_KEPT = 100
_CUT_FAULTS = ("spindle_off_in_cut", "tool_overload", "tool_broken")


def _largest_radius_mm(program: Program, machine: Machine) -> float:
    """The largest radius of a tool the job may cut with, mm: the machine's tool's and every
    diameter the program's tool table gives."""
    return 0.5 * max([float(machine.section("tool")["diameter_m"]) * 1e3]
                     + [float(d) for tl in program.tools.values()
                        if (d := tl.diameter_mm) is not None])


def _stopped_runs(program: Program) -> int:
    """How many times the program's moves stop the spindle: the stretches of consecutive
    moves at speed 0."""
    stopped = [m.spindle_rpm == 0.0 for m in program.moves]
    return sum(1 for k, s in enumerate(stopped) if s and (k == 0 or not stopped[k - 1]))


def _stopped_feeds_met_no_stock(report: dict[str, Any], program: Program, machine: Machine,
                                core_cut_faults: int) -> None:
    """The interpreter's warning of feed moves at a stopped spindle, made a note where the
    run shows none of them went into the stock.

    It is said from the program alone: the moves could cut. pcb-gcode's tool change (``M05``,
    ``M06 T01``, ``G01 Z0.0000 F12`` to the stock's top, ``M06``: the operator sets the new
    drill's length there) is such a feed on every drill, and it touches the top, no more: the
    warning's "a cut there crashes the tool into the stock" read as a crash on a drill file
    that removes nothing. The simulation knows: a stopped tool deeper in the stock than a graze
    of its top (the core's ``FLOOR_SKIM_M``, 5 µm) is the ``spindle_off_in_cut`` fault. With
    none, the stock simulated and the job run to its end, the moves are a note saying so
    (and that on a higher stock or another work offset they would crash); with one, the
    warning stands beside the fault, which names the line.

    The fault's absence shows no crash only where the core could have raised it, so the
    warning also stands where:

    - the stopped tool took more stock than a graze (``removed_stopped_mm3`` above
      :data:`GRAZE_MM` × π R² per stop of the spindle, the largest tool's R): the points a
      stopped tool reached last are removed when the spindle starts (up to two of the
      height map's cells behind it), unchecked; a stopped ``G1 Z-0.05`` into the stock
      followed by ``M3`` where the tool stands takes π·3²·0.05 = 1.4 mm³ with no fault. A
      graze of the top by the Z drive's micrometres takes less than its disk 5 µm deep (a
      stopped tool scraping along the top past that is kept a warning too: conservative);
    - the tool broke (``tool_broken``): a broken tool removes nothing, so never faults;
    - the core kept its :data:`CORE_CUT_FAULTS_KEPT` cutting faults (``core_cut_faults``,
      before any was read as a spring-back), past which it raises none."""
    from minimill.gcode.spindle import STOPPED_FEED_WARNING

    cut = report.get("cutting")
    if cut is None or not report.get("completed") or core_cut_faults >= CORE_CUT_FAULTS_KEPT:
        return
    if any(f["kind"] in ("spindle_off_in_cut", "tool_broken") for f in report["faults"]):
        return
    graze = GRAZE_MM * math.pi * _largest_radius_mm(program, machine) ** 2
    if float(cut.get("removed_stopped_mm3") or 0.0) > graze * max(1, _stopped_runs(program)):
        return
    k = next((k for k, w in enumerate(report["warnings"])
              if w.startswith(STOPPED_FEED_WARNING) and w.endswith(_STOPPED_CRASH_TAIL)), None)
    if k is None:
        return
    report.setdefault("notes", []).append(
        report["warnings"].pop(k)[: -len(_STOPPED_CRASH_TAIL)]
        + "; in this run the stopped tool went into no stock there (no deeper than a 5 µm "
        "graze: a tool change's feed down to the stock's top to set the tool's length, as "
        "pcb-gcode writes one, touches it and no more), so nothing crashed; on a higher stock "
        "or with another work offset such a feed would crash the stopped tool into it")
    from minimill.verdict import verdict_of

    report["verdict"] = verdict_of(report["faults"], report["warnings"])


#: Moves this far apart (mm) or this far from collinear (1 − |cos|) are one straight path.
_SAME_POINT_MM = 1e-6
_COLLINEAR = 1e-9


def _retraces_own_hole(program: Program, index: int) -> bool:
    """Whether ``program.moves[index]``, a straight move at a stopped spindle, backs out of
    the hole the tool just fed: over its whole length it retraces the straight path the tool
    came in by at a turning spindle, a feed first (G86's rapid out of its bore; ``G1 Z-5``
    ``M5`` ``G0 Z5``), and no other move follows before the spindle turns again (one that
    might reach new stock in the same stop, whose one fault this is)."""
    moves = program.moves
    out = moves[index]
    if out.kind not in ("rapid", "feed") or out.spindle_rpm != 0.0:
        return False
    if _stopped_run_continues(moves, index):
        return False
    d_out = np.subtract(out.end, out.start)
    length = float(np.linalg.norm(d_out))
    if length == 0.0:
        return False
    back = -d_out / length
    covered, at, fed = 0.0, np.asarray(out.start), False
    for m in reversed(moves[:index]):
        if m.kind == "dwell":
            continue
        d_in = np.subtract(m.end, m.start)
        n = float(np.linalg.norm(d_in))
        if (m.kind not in ("rapid", "feed") or m.spindle_rpm == 0.0 or n == 0.0
                or np.abs(np.subtract(m.end, at)).max() > _SAME_POINT_MM
                or float(d_in @ back) / n < 1.0 - _COLLINEAR):
            return False
        if not fed and m.kind != "feed":
            return False  # the hole is what the tool fed down
        fed = True
        covered += n
        at = np.asarray(m.start)
        if covered >= length - _SAME_POINT_MM:
            return True
    return False


def _stopped_run_continues(moves: list[Any], index: int) -> bool:
    """Whether a move other than a dwell follows ``moves[index]`` before the spindle turns."""
    for m in moves[index + 1:]:
        if m.spindle_rpm != 0.0:
            return False
        if m.kind != "dwell":
            return True
    return False


#: The most a stopped tool may sink past its hole's bottom and still be read as the Z drive's
#: spring-back, µm: twice the 49 µm the sample G86 cycle sank (S800 F120, the default
#: machine); deeper is a drive that lets go, not a spring-back, and stays a fault.
SPRING_BACK_MAX_UM = 100.0


def _spring_back_in_own_hole(report: dict[str, Any], program: Program, motion: Any,
                             signals: dict[str, np.ndarray], machine: Machine) -> None:
    """Read the ``spindle_off_in_cut`` faults of a tool backing out of its own hole as the
    spring-back they are, a note rather than a crash.

    The simulation stops the spindle at once. Where it stops at the bottom of a hole with
    no dwell (G86 P0, or ``M5`` right after the plunge), the tool is still pushing on the
    floor with the drilling thrust, which vanishes with the spindle; the Z drive, holding
    against it, springs the tool into the floor (12.6 µm for the Ø6 mm tool at S3000 F100 on
    the default machine, 125 N of thrust) and the core sees a stopped tool remove stock. A
    real spindle coasts down its drive's ramp while the tool lifts off, and a stopped one
    would only press on the floor (the core models no contact of a stopped tool). The fault
    is read so only when the stopped move retraces the straight path the turning tool came
    in by and nothing else moves before the spindle turns again, so the only new stock it
    could meet is the floor under it: a stopped tool moved anywhere else (a G0 into the
    stock, a retract sideways or past the hole's top) keeps the fault. Bounded besides: the
    retrace is along Z (a hole's, not a slot's), the tool sank at most
    :data:`SPRING_BACK_MAX_UM` past the bottom, and the stock the stopped tool took is at
    most the floor's disk that deep (π R² times the depth, the largest tool's R, twice over
    for the map's cells); else the fault stands.
    """
    rate = 1.0 / float(motion.limits.servo_rate_hz)
    t, actual = signals["t"], signals["actual"]
    kept: list[dict[str, Any]] = []
    sprang: list[tuple[int, float]] = []  # (line, µm past the bottom) of each read so
    for f in report["faults"]:
        index = None
        if f["kind"] == "spindle_off_in_cut" and f.get("time_s") is not None:
            k = min(max(0, round(f["time_s"] / rate)), motion.n_samples - 1)
            index = int(motion.sample(k, k + 1).move_index[0])
        if index is None or not _retraces_own_hole(program, index):
            kept.append(f)
            continue
        out = program.moves[index]
        down = -np.subtract(out.end, out.start) / np.linalg.norm(np.subtract(out.end, out.start))
        if abs(float(down[2])) < 0.999:  # a slot's retrace, not a hole's
            kept.append(f)
            continue
        # How far past the hole's bottom (where the move starts) the recorded tool went while
        # it backed out.
        seg = np.flatnonzero(np.asarray(motion.geometry.move_index) == index)
        t_end = np.asarray(motion.profiles.t_end, dtype=np.float64)
        seen = (t >= (t_end[seg[0] - 1] if seg[0] > 0 else 0.0)) & (t <= t_end[seg[-1]])
        past = ((actual[seen] * 1e3 - np.asarray(out.start)) @ down).max(initial=0.0) * 1e3
        if past > SPRING_BACK_MAX_UM:
            kept.append(f)
            continue
        sprang.append((int(f["line"]), float(past)))
    if not sprang:
        return
    # The stock the stopped tool took: at most the floor's disk of the deepest spring-back.
    radius_mm = _largest_radius_mm(program, machine)
    took = float((report.get("cutting") or {}).get("removed_stopped_mm3") or 0.0)
    if took > 2.0 * math.pi * radius_mm ** 2 * max(p for _, p in sprang) * 1e-3:
        return
    lines = sorted({ln for ln, _ in sprang})
    shown = ", ".join(map(str, lines[:5])) + (f" and {len(lines) - 5} more" if len(lines) > 5
                                               else "")
    lo, hi = min(p for _, p in sprang), max(p for _, p in sprang)
    depth = f"{hi:.1f} µm" if hi - lo < 0.05 else f"{lo:.1f}-{hi:.1f} µm"
    report.setdefault("notes", []).append(
        f"line{'s' if len(lines) > 1 else ''} {shown}: the spindle stopped at the bottom of a "
        "hole the tool had just fed, with no dwell, the tool still pushing on the floor, and "
        f"the Z drive sprang it {depth} into the floor as the thrust let go: the simulation "
        "stops a spindle at once, where a real one coasts down while the tool lifts off, and "
        "the tool backed out of its own hole, so this is not a spindle_off_in_cut crash; a "
        "short dwell at the bottom (G86 P0.05 was enough for the Ø6 mm tool at S3000 F100 on "
        "the default machine) lets the tool cut the floor clean before the spindle stops")
    report["faults"] = kept
    cut = report.get("cutting") or {}
    if cut.get("removed_stopped_mm3") and not any(
            f["kind"] == "spindle_off_in_cut" for f in kept):
        # That volume is the floor the spring-back took, not a crash's path.
        cut["removed_stopped_mm3"] = 0.0
    from minimill.verdict import verdict_of

    report["verdict"] = verdict_of(report["faults"], report["warnings"])


def _unbook_the_wait(raw: dict[str, Any], last_line: int | None, rate_hz: float) -> None:
    """Take the settle timeout's idle tail off the last line's time in the per-line table.

    The hold after the program (`_hold_args`) runs ``servo.settle_timeout_s`` whatever
    happens, and its ticks are the last line's. Until the axes are in position (the cycle
    time, :func:`settling`) the machine really is still finishing that line; the rest of the
    timeout is the simulation waiting, and booked to the line it made a final ``G0`` take
    a second longer, and its operation, and the optimiser's estimate of what a faster feed
    there saves. A tool that cuts while it waits (a program that ends in the stock with the
    spindle on) keeps the time it cut.
    """
    lines = (raw.get("cutting") or {}).get("lines")
    if last_line is None or not lines or not raw.get("settled"):
        return
    idle = raw["ticks"] / rate_hz - float(raw["cycle_time_s"])
    try:
        r = list(lines["line"]).index(last_line)
    except ValueError:
        return
    time_s = list(lines["time_s"])
    time_s[r] -= max(0.0, min(idle, time_s[r] - float(lines["cutting_time_s"][r])))
    lines["time_s"] = time_s


def settling(raw: dict[str, Any], machine: Machine, planned_s: float) -> dict[str, Any]:
    """When the machine really finished: the first recorded instant after which every
    axis stays within ``servo.in_position_tolerance_m`` of its setpoint.

    The cycle time is that instant (never before the planned end); if the axes are
    still out of position when the settle timeout runs out, ``settled`` is False
    and the cycle time is the end of the simulated run.
    """
    s = raw["signals"]
    tol = machine.section("servo")["in_position_tolerance_m"]
    t = np.asarray(s["t"])
    end = float(raw["simulated_time_s"])
    if not raw.get("completed", True) or len(t) == 0:
        return {"cycle_time_s": end, "settled": False}
    # Only the samples from the planned end on count; the recorded times rise, so they
    # are the tail from `first` (the settling time, not the whole recording).
    first = int(np.searchsorted(t, planned_s, side="left"))
    tail = slice(first, None)
    out = np.max(np.abs(np.asarray(s["commanded"])[tail] - np.asarray(s["actual"])[tail]),
                 axis=1) > tol
    late = np.flatnonzero(out)
    if len(late) == 0:
        return {"cycle_time_s": max(planned_s, 0.0), "settled": True}
    k = first + int(late[-1])
    if k + 1 >= len(t):
        return {"cycle_time_s": end, "settled": False}
    return {"cycle_time_s": float(t[k + 1]), "settled": True}


def has_motion(plan: Any) -> bool:
    """Whether the planned path moves any axis (an empty program, or one of dwells
    and moves to where the tool already is, does not)."""
    path = np.asarray(plan.path, dtype=np.float64)
    return plan.n_samples > 0 and len(path) > 1 and bool(np.ptp(path, axis=0).max() > 0.0)


def _placement_keys(report: dict[str, Any], program: Program, machine: Machine) -> None:
    """Where the job ran: ``work_offset_mm`` (G54) and ``stock_mm`` (the block's faces in
    work coordinates, as placed or sized from the program)."""
    report["work_offset_mm"] = {a: round(v, 6) for a, v in zip(AXES, machine.work_offset_mm,
                                                               strict=True)}
    lo, hi = workpiece.stock_work_mm(machine, program)
    report["stock_mm"] = {f"{a}_{end}": round(float(v[i]), 6)
                          for i, a in enumerate(AXES) for end, v in (("min", lo), ("max", hi))}
    declared = program.declared_stock
    if declared is not None and machine.section("stock").get("from_program"):
        report.setdefault("notes", []).append(
            f"stock from the program: the block its header declares, {declared.describe()}")
    report["tools"] = cutters.report_rows(program, machine)
    at_line = cutters.tool_at_lines(program)
    for row in (report.get("cutting") or {}).get("worst_lines", []):
        row["tool"] = at_line.get(row["line"])


def _not_simulated(program: Program, plan: Any, machine: Machine, lines: list[str]) -> JobResult:
    """The result of a program without motion: a warning, no simulation, empty signals."""
    from minimill.report import no_motion_report

    signals: dict[str, np.ndarray] = {name: np.zeros((0, 3)) for name in (
        "commanded", "actual", "encoder", "current", "voltage")}
    signals.update(t=np.zeros(0), contour_error=np.zeros(0), line=np.zeros(0, dtype=np.int32))
    report = no_motion_report(program, machine)
    _placement_keys(report, program, machine)
    return JobResult(report, signals, program, plan, machine, lines)


def run_job(
    source: str | os.PathLike[str] | Program,
    machine: Machine | None = None,
    *,
    progress: Callable[[float], None] | None = None,
    chunk_s: float = 2.0,
    gcode_options: dict[str, Any] | None = None,
    max_hours: float | None = None,
    notice: Callable[[str], None] | None = None,
) -> JobResult:
    """Simulate a G-code job on a machine (the default machine when ``None``).

    The setpoints are sampled and simulated ``chunk_s`` seconds of motion at a
    time (at most 2¹⁷ ticks, 26 s at 5 kHz; the chunking does not change the
    results); ``progress(fraction)`` is
    called after every chunk. ``gcode_options`` go to the interpreter
    (`load_program`). With ``max_hours``, a program whose planned cycle time is longer is
    refused before it is simulated (:func:`minimill.cycle_bound.check_cycle_time`); one
    planned longer than a third of it gets a warning
    (:func:`minimill.cycle_bound.long_cycle_warning`), in the report's warnings and, before
    the simulation starts, through ``notice(text)`` (the CLI prints it on stderr).

    Raises :class:`minimill.GCodeError` for a bad program, a planner error for a
    path that leaves the travel, :class:`minimill.ConfigError` for a bad
    machine. Numerical trouble during the run is not an exception: it is
    reported as ``stable: false`` with its faults.
    """
    from minimill.planner import PlanError, plan_moves

    machine = machine or Machine.default()
    program, lines = load_program(source, machine, **(gcode_options or {}))
    try:
        motion = plan_moves(program, machine)
    except PlanError:
        if not isinstance(source, Program):
            from minimill.placement import explain_soft_limit

            # Say why in terms of the whole program: its extents, the travel, the fix.
            explain_soft_limit(source, machine, gcode_options)
        raise
    if max_hours is not None:
        from minimill.cycle_bound import check_cycle_time, long_cycle_warning

        check_cycle_time(motion, max_hours, lines, program.source)
        long = long_cycle_warning(motion, max_hours, lines)
        if long is not None and long not in program.warnings:
            program.warnings.append(long)
            if notice is not None:
                notice(long)
    clamped = feed_clamp_warning(motion)
    if clamped is not None and clamped not in program.warnings:
        program.warnings.append(clamped)
    if not has_motion(motion):
        return _not_simulated(program, motion, machine, lines)
    n = motion.n_samples
    # After the program the setpoint holds still while the axes settle into position.
    tail = max(1, round(machine.section("servo")["settle_timeout_s"] * machine.servo_rate_hz))
    total = n + tail
    record_every = recording_interval(machine, total)
    per_move = move_columns(machine, program)
    sim = _core.JobSimulator(
        [machine._axis(a) for a in AXES],  # read only: the core copies what it takes
        machine.servo_rate_hz,
        np.ascontiguousarray(motion.path, dtype=np.float64),
        total,
        record_every,
        machine.seed,
        tuple(float(v) for v in motion.sample(0, 1).position[0]),
        cutting=cutting_config(machine, program),
        spindle_rpm_range=(rpm_range := spindle_rpm_range(program, motion)),
        rapid_segments=motion.rapid_segments,
    )
    # The core samples and simulates chunk after chunk (GIL released; Ctrl-C
    # between its sub-chunks of 0.1 s with cutting, 2 s without).
    # At most CHUNK ticks a call whatever chunk_s asks (the core samples at most 2**22 a call:
    # a chunk_s of minutes on a long job was refused naming the binding's `stop`).
    step = min(max(1, round(chunk_s * machine.servo_rate_hz)), CHUNK)
    sampler = motion.sampler
    for start in range(0, n, step):
        _feed_plan(sim, sampler, start, min(start + step, n), per_move)
        if progress is not None:
            progress(sim.ticks_done / total)
        if sim.finished:
            break
    last_line = None
    if not sim.finished:
        hold = _hold_args(_feed_args(motion.sample(n - 1, n), per_move), tail)
        last_line = int(hold[0][3][0])
        sim.feed(*hold[0], **hold[1])
        if progress is not None:
            progress(sim.ticks_done / total)
    # The core's JobDict (_core.pyi), extended with the settling figures below.
    raw: dict[str, Any] = {**sim.result()}
    # The hunting analysis reads only the recording: on a thread while the report is built.
    hunting = hunting_notes_started(raw.get("signals"), machine)
    raw.update(settling(raw, machine, motion.cycle_time_s))
    _unbook_the_wait(raw, last_line, machine.servo_rate_hz)
    signals = {name: np.asarray(raw["signals"][name]) for name in SIGNALS}
    if raw["signals"]["cutting_force"] is not None:
        signals["cutting_force"] = np.asarray(raw["signals"]["cutting_force"])
    report = build_report(raw, motion, program, machine, lines, hunting=hunting)
    if rpm_range is None:
        _never_started(report)
    else:
        _spring_back_in_own_hole(report, program, motion, signals, machine)
    _stopped_feeds_met_no_stock(report, program, machine,
                                len((raw.get("cutting") or {}).get("faults") or []))
    _placement_keys(report, program, machine)
    more = workpiece.stock_warnings(program, machine) + cutters.warnings(program, machine)
    more += [w for w in (machine.chip_load_warning(), machine.cutting_speed_warning())
             if w is not None]
    if report["stable"] is False:
        from minimill.linear import loop_warnings

        # An unstable loop's run ends in a divergence fault; this names the loop and the fix
        # (only then: the linear model costs ~8 ms, ~1 % of a six-minute job's run).
        more += loop_warnings(machine)
    if more:
        from minimill.verdict import verdict_of

        report["warnings"].extend(more)
        report["verdict"] = verdict_of(report["faults"], report["warnings"])
    table = LineTable.from_core((raw.get("cutting") or {}).get("lines"), lines,
                                chatter_assessed=chatter_column_judged(machine,
                                                                       report["chatter"]))
    return JobResult(report, signals, program, motion, machine, lines, table,
                     stock=raw.get("stock"))
