"""Controller tuning of one axis: gains that meet stated targets, found by
optimisation over fast simulations in the core, and the relay-feedback method
(Åström–Hägglund, as LinuxCNC's ``at_pid``) for comparison.

Both controller laws are tuned (``controller.type``): the PID over ``kp, ki, kd,
derivative_filter_hz``; the cascade over its outer loops ``kp_pos, kv, kiv`` (the
current loop keeps its pole–zero design, the feed-forwards their physics).

Every candidate is judged by

- the linear analysis of :mod:`minimill.linear` (phase and gain margins of the
  sampled loop, closed-loop stability); for the cascade the smallest margins over
  all its loops (current, velocity, position, actuator: each broken at its own
  input, on the plant with the elastic nut, so the axial mode is in them);
- a small closed-loop step (``step_m``, no saturation expected): its overshoot;
- a reference program on the axis alone, simulated in the core (``_core.closed_loop``):
  a dwell (the integrator takes up a constant load such as Z's weight), a move of
  ``move_mm`` at ``feed_mm_min`` and back, planned by :func:`minimill.plan` with the
  machine's limits, with a cutting-force step of ``force_n`` (opposing the first
  move) from halfway through it; its maximum following error (reference minus true
  sled position, after the dwell) and whether the voltage saturated or the current
  reached the drive's current limit (both laws: the cascade's clamp, the PID's amplifier);
- the kick one encoder count of error gives the command: for the PID the voltage
  ``(kp + kd α/Ts)·lead/counts`` (``α`` of the D filter); for the cascade the
  current reference ``(kv + kiv Ts)(kp_pos + β/Ts)·lead/counts`` (one count moves
  the position error by a count and the difference speed by ``β``·count/Ts, ``β`` of
  the speed filter) and the voltage it asks, ``(kpi + kii Ts)`` times that: the
  loop's noise gain on the quantization (targets ``volts_per_count`` for the PID,
  ``amps_per_count`` for the cascade).

The optimiser minimises the maximum following error with the other targets as
penalties (Nelder–Mead over the logarithms of the gains, from the machine's
present gains); the feed-forward gains stay as configured (they come from the
physics, see ``config.py``). The result is never called "met" while a figure it
reports got worse than before (``TuneResult.worse``): reaching the targets at the
cost of the following error, or of a margin, is reported as that trade.

Relay feedback: a relay ``V = ±d`` (``d`` = ``effort_v``) closes the position
loop; the limit cycle sits where the loop's phase is −180°, at the ultimate
period ``Tu``; the describing function of the relay gives the ultimate gain
``Ku = 4d/(π a)`` from the oscillation's amplitude ``a``. The gains follow
Ziegler–Nichols's ultimate-gain rules, as ``at_pid`` applies them:
``kp = 0.6 Ku``, ``ki = kp/(Tu/2)``, ``kd = kp·Tu/8``. In the core the relay is
the PID law with an unbounded proportional gain clamped to ±d. It tunes a PID:
on a cascade axis it is not run (``TuneResult.relay_note`` says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from minimill import _core
from minimill.config import AXES, Machine
from minimill.linear import AxisModel
from minimill.results import Result, panels, plain

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: The gains ``tune`` varies, per ``controller.type``.
GAINS = {"pid": ("kp", "ki", "kd", "derivative_filter_hz"), "cascade": ("kp_pos", "kv", "kiv")}
#: Lower bounds of the search (the logarithm needs > 0).
_FLOOR = {"kp": 1.0, "ki": 1e-3, "kd": 1e-3, "derivative_filter_hz": 1.0,
          "kp_pos": 1e-3, "kv": 1e-3, "kiv": 1e-3}


def count_kick(controller: dict[str, Any], count_m: float, rate_hz: float) -> tuple[float, float]:
    """The command one encoder count (``count_m`` of travel) of error kicks at once: the
    voltage, and for the cascade the current reference (NaN for the PID). PID:
    ``(kp + kd α/Ts)·count`` (``α`` of the D filter). Cascade, one count at tick k:
    ``Δe_v = −(kp_pos + β/Ts)·count``, ``Δi_ref = (kv + kiv Ts) Δe_v``, ``ΔV = (kpi + kii Ts)
    Δi_ref`` (the law in cascade.rs; both integrators add the present error; ``β`` of the
    speed filter)."""
    k, ts = controller, 1.0 / rate_hz
    if k["type"] == "pid":
        fc = k["derivative_filter_hz"]
        alpha = 1 - math.exp(-2 * math.pi * fc * ts) if fc > 0 else 1.0
        return (k["kp"] + k["kd"] * alpha / ts) * count_m, math.nan
    fv = k["speed_filter_hz"]
    beta = 1 - math.exp(-2 * math.pi * fv * ts) if fv > 0 else 1.0
    amps = (k["kv"] + k["kiv"] * ts) * (k["kp_pos"] + beta / ts) * count_m
    return (k["kpi"] + k["kii"] * ts) * amps, amps


def count_kick_warnings(machine: Machine, axes: str = "xyz") -> list[str]:
    """One sentence per axis where a single encoder count of error kicks the voltage to the
    supply (:func:`count_kick`): the loop is linearly stable, but at standstill the count's
    flicker alone drives it rail to rail (a 500-line encoder on a 4 mm lead under the
    default's rule: 35 V a count on a 24 V drive, which a job then stops as a limit cycle).
    An axis whose loop is unstable is left to :func:`minimill.linear.loop_warnings`; a dead
    band (``controller.deadband_m``) takes its width off the count's error."""
    out = []
    for a in axes:
        ad = machine.axis_dict(a)
        k = ad["controller"]
        count = _core.design.derived(ad, axis_name=a)["count_m"]
        error = count - float(k.get("deadband_m", 0.0))
        if error <= 0.0 or AxisModel.of(machine, a).unstable_loop() is not None:
            continue
        volts, amps = count_kick(k, error, machine.servo_rate_hz)
        supply = float(ad["motor"]["supply_voltage_v"])
        if volts < supply:
            continue
        kicked = (f"the current reference by {amps:.3g} A and the voltage by {volts:.3g} V"
                  if math.isfinite(amps) else f"the voltage by {volts:.3g} V")
        cure = ("a finer encoder (axes.{a}.encoder.counts_per_rev), axes.{a}.controller."
                "speed_filter_hz, or minimill tune --machine MACHINE.yaml --axis {a} (its "
                "amps_per_count target)" if math.isfinite(amps) else
                "a finer encoder (axes.{a}.encoder.counts_per_rev), a lower kd or "
                "derivative_filter_hz, or minimill tune --machine MACHINE.yaml --axis {a} "
                "(its volts_per_count target)").format(a=a)
        out.append(f"axes.{a}.controller: one encoder count ({count * 1e6:.3g} µm) of error "
                   f"kicks {kicked}, at or past the {supply:g} V supply: at standstill the "
                   f"count's flicker alone swings the drive rail to rail (a job may stop it "
                   f"as a limit cycle although the loop is stable); {cure}")
    return out


#: Below these a stable loop is thin: the usual floor of servo commissioning, well under
#: ``Targets``' 45° and 8 dB. The default machine's smallest are 34.9° (the pid preset's Z)
#: and 11.9 dB (Y's velocity loop); the default's rule applied to a 2 kW, 300 kg axis whose
#: axial mode sits near its 100 Hz velocity crossover gave 1.9 dB, without a word.
THIN_PHASE_MARGIN_DEG = 30.0
THIN_GAIN_MARGIN_DB = 6.0


def thin_margin_warnings(machine: Machine, axes: str = "xyz") -> list[str]:
    """One sentence per axis whose loops are stable but whose smallest margin is under
    :data:`THIN_GAIN_MARGIN_DB` or :data:`THIN_PHASE_MARGIN_DEG` (every loop of the cascade,
    the PID's one), each margin as ``bode`` prints it; an unstable axis is left to
    :func:`minimill.linear.loop_warnings`."""
    out = []
    for a in axes:
        model = AxisModel.of(machine, a)
        if model.unstable_loop() is not None:
            continue
        loops = model.loop_margins() if model.law == "cascade" else {"position": model.margins()}
        thin = []
        rise = math.inf
        for name, mg in loops.items():
            gm, pm = mg.gain_margin_db, mg.phase_margin_deg
            if math.isfinite(gm) and gm < THIN_GAIN_MARGIN_DB:
                thin.append(f"the {name} loop's gain margin is {gm:.1f} dB at "
                            f"{mg.phase_crossover_hz:.0f} Hz")
                rise = min(rise, mg.gain_margin)
            if math.isfinite(pm) and pm < THIN_PHASE_MARGIN_DEG:
                thin.append(f"the {name} loop's phase margin is {pm:.1f} deg at "
                            f"{mg.gain_crossover_hz:.0f} Hz")
        if not thin:
            continue
        why = (f"its gain may rise only {rise:.2f}× before it oscillates"
               if math.isfinite(rise) else "it rings on every step")
        out.append(f"axes.{a}.controller: the loops are stable, but {'; '.join(thin)} (under "
                   f"{THIN_GAIN_MARGIN_DB:g} dB / {THIN_PHASE_MARGIN_DEG:g} deg): {why}; "
                   f"minimill tune --machine MACHINE.yaml --axis {a} tunes it for "
                   f"{Targets.phase_margin_deg:g} deg and {Targets.gain_margin_db:g} dB")
    return out


@dataclass(frozen=True)
class Targets:
    """What the tuned loop must achieve."""

    phase_margin_deg: float = 45.0
    gain_margin_db: float = 8.0
    overshoot_pct: float = 5.0
    step_m: float = 1e-4
    feed_mm_min: float = 1000.0
    move_mm: float = 20.0
    force_n: float = 20.0
    volts_per_count: float = 2.0
    #: cascade: current-reference kick of one count, A (10 % of the default 10 A limit).
    amps_per_count: float = 1.0

    def check(self) -> None:
        for name in ("phase_margin_deg", "gain_margin_db", "overshoot_pct", "step_m", "feed_mm_min",
                     "move_mm", "force_n", "volts_per_count", "amps_per_count"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"target {name}: must be a finite number > 0, got {v!r}")


@dataclass(frozen=True)
class Evaluation:
    """How one set of gains does against the targets."""

    gains: dict[str, float]
    phase_margin_deg: float
    gain_margin_db: float
    stable: bool
    overshoot_pct: float
    max_following_error_m: float
    saturated: bool
    peak_voltage_v: float
    volts_per_count: float
    t: np.ndarray = field(repr=False)
    following_error: np.ndarray = field(repr=False)
    law: str = "pid"
    #: cascade: current-reference kick of one count, A (NaN for the PID)
    amps_per_count: float = math.nan
    #: (phase margin °, gain margin dB) of every loop (the PID: its one loop, "position")
    loops: dict[str, tuple[float, float]] = field(default_factory=dict)

    def noise(self, targets: Targets) -> tuple[str, float, float]:
        """The noise figure the law is judged by: (name, value, target)."""
        if self.law == "cascade":
            return "amps_per_count", self.amps_per_count, targets.amps_per_count
        return "volts_per_count", self.volts_per_count, targets.volts_per_count

    def meets(self, targets: Targets) -> bool:
        _, noise, limit = self.noise(targets)
        return (self.stable and self.phase_margin_deg >= targets.phase_margin_deg - 1e-9
                and self.gain_margin_db >= targets.gain_margin_db - 1e-9
                and self.overshoot_pct <= targets.overshoot_pct + 1e-9 and not self.saturated
                and noise <= limit + 1e-9)

    def as_dict(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "law": self.law,
            "gains": dict(self.gains),
            "loops": {n: {"phase_margin_deg": num(pm), "gain_margin_db": num(gm)}
                      for n, (pm, gm) in self.loops.items()},
            "phase_margin_deg": num(self.phase_margin_deg),
            "gain_margin_db": num(self.gain_margin_db),
            "stable": self.stable,
            "overshoot_pct": num(self.overshoot_pct),
            "max_following_error_um": self.max_following_error_m * 1e6,
            "saturated": self.saturated,
            "peak_voltage_v": self.peak_voltage_v,
            "volts_per_count": self.volts_per_count,
            **({"amps_per_count": self.amps_per_count} if self.law == "cascade" else {}),
        }


#: The figures a tuning run reports, with the direction that is better (+1: higher).
_FIGURES = (("phase_margin_deg", 1.0), ("gain_margin_db", 1.0), ("overshoot_pct", -1.0),
            ("max_following_error_um", -1.0), ("volts_per_count", -1.0),
            ("amps_per_count", -1.0), ("saturated", -1.0))
#: Changes smaller than these are not "worse" (round-off of the analysis and the core):
#: absolute (°, dB, %-points, µm, V, A) and relative.
_TOLERANCE = {"phase_margin_deg": 0.05, "gain_margin_db": 0.05, "overshoot_pct": 0.05,
              "max_following_error_um": 0.01, "volts_per_count": 1e-3, "amps_per_count": 1e-4,
              "saturated": 0.0}


def compare(before: Evaluation, after: Evaluation) -> list[dict[str, Any]]:
    """Every reported figure before → after, and whether it got worse (by more than its
    tolerance: ``_TOLERANCE`` or 0.1 % of its value). The peak voltage is not one of them:
    it is context for ``saturated``, higher is not worse until the supply clamps."""
    b, a = before.as_dict(), after.as_dict()
    out = []
    for name, better in _FIGURES:
        if name not in b or name not in a:
            continue
        vb, va = b[name], a[name]
        vb = math.inf if vb is None else float(vb)
        va = math.inf if va is None else float(va)
        if vb == va:
            worse = False
        elif math.isinf(vb) or math.isinf(va):
            worse = better * (va - vb) < 0 if not (math.isinf(vb) and math.isinf(va)) else False
        else:
            tol = max(_TOLERANCE[name], 1e-3 * abs(vb))
            worse = better * (va - vb) < -tol
        out.append({"figure": name, "before": b[name], "after": a[name], "worse": bool(worse)})
    return out


class Bench:
    """The fixed tests of one axis (reference trajectory planned once), for many gains."""

    def __init__(self, machine: Machine, axis: str, targets: Targets) -> None:
        if axis not in AXES:
            raise ValueError(f"axis: must be one of x, y, z, got {axis!r}")
        targets.check()
        self.machine, self.axis, self.targets = machine, axis, targets
        self.rate = machine.servo_rate_hz
        i = AXES.index(axis)
        self.x0 = machine.home_mm[i] / 1e3
        sled = machine.axis_dict(axis)["sled"]
        sign = 1.0 if self.x0 < 0.5 * (sled["min_limit_m"] + sled["max_limit_m"]) else -1.0
        self.ref, self.settle = _reference_move(machine, axis, sign * targets.move_mm, targets.feed_mm_min)
        self.step = self.x0 + sign * targets.step_m
        # The cutting-force disturbance: a step of force_n opposing the motion, from
        # the middle of the first move to the end of the program.
        moving = np.flatnonzero(np.abs(self.ref[1]) > 0)
        mid = int(moving[0] + moving[-1]) // 4 if moving.size else 0
        self.force = np.zeros(len(self.ref[0]))
        self.force[mid:] = sign * targets.force_n

    def evaluate(self, gains: dict[str, float]) -> Evaluation:
        changes = {f"axes.{self.axis}.controller.{k}": float(v) for k, v in gains.items()}
        m = self.machine.with_values(changes)
        model = AxisModel.of(m, self.axis)
        law = model.law
        if law == "pid":
            mg = model.margins()
            loops = {"position": (float(mg.phase_margin_deg), float(mg.gain_margin_db))}
            stable = mg.stable
        else:
            lm = model.loop_margins()
            loops = {n: (float(v.phase_margin_deg), float(v.gain_margin_db)) for n, v in lm.items()}
            stable = all(v.stable for v in lm.values())
        # The smallest margins over the loops (a loop without a crossing: infinite margin).
        pm = min(p for p, _ in loops.values())
        gm = min(g for _, g in loops.values())
        ad = m.axis_dict(self.axis)
        n_step = int(0.15 * self.rate)
        s = _core.closed_loop(ad, self.rate, np.full(n_step, self.step), np.zeros(n_step), np.zeros(n_step),
                              seed=m.seed, axis_name=self.axis, initial_position=self.x0)
        dist = self.step - self.x0
        y = (s["position"] - self.x0) / dist
        overshoot = max(0.0, float(np.max(y)) - float(y[-1])) / abs(float(y[-1])) * 100 if y[-1] != 0 else math.inf
        pos, vel, acc = self.ref
        r = _core.closed_loop(ad, self.rate, pos, vel, acc, self.force, seed=m.seed,
                              axis_name=self.axis, initial_position=float(pos[0]))
        k = ad["controller"]
        count = _core.design.derived(ad, axis_name=self.axis)["count_m"]
        fe = pos - r["position"]
        fe[: self.settle] = 0.0
        moving = np.arange(len(pos)) >= self.settle
        if not np.all(np.isfinite(fe)):
            fe = np.nan_to_num(fe, nan=1.0, posinf=1.0, neginf=-1.0)
        saturated = drive_saturated(r, moving)
        volts, amps = count_kick(k, count, self.rate)
        return Evaluation(
            gains=dict(gains), phase_margin_deg=float(pm), gain_margin_db=float(gm), stable=stable,
            overshoot_pct=float(overshoot), max_following_error_m=float(np.max(np.abs(fe))),
            saturated=saturated, peak_voltage_v=float(np.max(np.abs(r["voltage"][moving]))),
            volts_per_count=float(volts), t=r["t"], following_error=fe, law=law,
            amps_per_count=float(amps), loops=loops)

    def cost(self, e: Evaluation) -> float:
        """Following error (µm) plus penalties for every target missed."""
        t = self.targets
        pen = 0.0
        if not e.stable or not math.isfinite(e.phase_margin_deg):
            pen += 1e6
        pen += 50.0 * max(0.0, t.phase_margin_deg - e.phase_margin_deg)
        # The gain margin is the factor the gain may rise by (minimill.linear): > 0 dB on a
        # stable loop, infinite without a phase crossover.
        gm = e.gain_margin_db if math.isfinite(e.gain_margin_db) else 100.0
        pen += 50.0 * max(0.0, t.gain_margin_db - gm)
        pen += 200.0 * max(0.0, e.overshoot_pct - t.overshoot_pct) if math.isfinite(e.overshoot_pct) else 1e6
        pen += 200.0 if e.saturated else 0.0
        _, noise, limit = e.noise(t)
        pen += 400.0 * max(0.0, noise - limit) / limit  # 200 per volt over the PID's 2 V
        return e.max_following_error_m * 1e6 + pen


def drive_saturated(run: Any, ticks: np.ndarray) -> bool:
    """Whether the drive held the law back on any of ``ticks`` of a ``_core.closed_loop``
    run: the command past the supply (``saturated``) or cut by the current limit
    (``current_limited``: the cascade's clamped current reference, the PID's amplifier
    window that keeps the next tick's current within ``current_limit_a``). The core's flags
    of each tick, not the current's closeness to the limit: a current at 99 % of it that the
    limit never touched is a loop still acting linearly, and a candidate held at the limit
    is one whether or not the lagging current has reached it yet."""
    return bool(np.any(run["saturated"][ticks]) or np.any(run["current_limited"][ticks]))


def _reference_move(machine: Machine, axis: str, move_mm: float, feed: float
                    ) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], int]:
    """Dwell 1 s, ``G1`` by ``move_mm`` on the axis at ``feed`` and back, dwell 0.2 s;
    the axis's setpoints and the tick where the first move starts."""
    from minimill import plan
    from minimill.gcode import parse_gcode

    word = axis.upper()
    text = (f"G21 G91 G94\nG4 P1.0\nG1 {word}{move_mm:.6f} F{feed:.6f}\n"
            f"G1 {word}{-move_mm:.6f}\nG4 P0.2\nM2\n")
    prog = parse_gcode(text, work_offset_mm=machine.work_offset_mm, initial_position_mm=machine.home_mm)
    traj = plan(prog, machine)
    i = AXES.index(axis)
    pos = np.ascontiguousarray(traj.position[:, i])
    vel = np.ascontiguousarray(traj.velocity[:, i])
    acc = np.ascontiguousarray(traj.acceleration[:, i])
    moving = np.flatnonzero(np.abs(vel) > 0)
    settle = int(moving[0]) if moving.size else len(pos)
    return (pos, vel, acc), settle


# --------------------------------------------------------------------------
# Relay feedback
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class RelayResult:
    """The relay experiment: ultimate gain and period, and the Ziegler–Nichols gains."""

    effort_v: float
    amplitude_m: float
    ultimate_period_s: float
    ultimate_gain: float
    gains: dict[str, float]
    t: np.ndarray = field(repr=False)
    position: np.ndarray = field(repr=False)
    voltage: np.ndarray = field(repr=False)


def relay_autotune(machine: Machine, axis: str, effort_v: float | None = None, duration_s: float = 1.0,
                   cycles: int = 10) -> RelayResult:
    """Relay feedback on the position loop (see the module doc); the amplitude and
    period are averaged over the last ``cycles`` oscillations, read from the encoder.
    The default effort is 2 V or three times the voltage that holds the axis's
    constant load at stall (``R r F/kt``: Z's weight), whichever is larger."""
    if axis not in AXES:
        raise ValueError(f"axis: must be one of x, y, z, got {axis!r}")
    p = machine.axis_dict(axis)
    supply = p["motor"]["supply_voltage_v"]
    if effort_v is None:
        hold = _core.design.derived(p, axis_name=axis)["stall_v_per_n"] * abs(p["sled"]["load_force_n"])
        effort_v = min(supply, max(2.0, 3.0 * hold))
    if not (math.isfinite(effort_v) and 0 < effort_v <= supply):
        raise ValueError(f"effort_v: must be in (0, {supply}] V, got {effort_v!r}")
    c = f"axes.{axis}.controller."
    # The PID law (whatever the axis's controller.type) as the relay: the plant's experiment,
    # so nothing of the axis's own law stays in it: its dead band above all, which over half a
    # count hides the half-count error the relay switches on (an imported LinuxCNC DEADBAND).
    relay = machine.with_values({c + "type": "pid", c + "friction_compensation": 0.0,
                                 c + "deadband_m": 0.0,
                                 c + "kp": 1e15, c + "ki": 0.0, c + "kd": 0.0, c + "kvff": 0.0,
                                 c + "kaff": 0.0, c + "derivative_filter_hz": 0.0,
                                 f"axes.{axis}.motor.supply_voltage_v": effort_v})
    rate = machine.servo_rate_hz
    i = AXES.index(axis)
    x0 = machine.home_mm[i] / 1e3
    ad = machine.axis_dict(axis)
    count = _core.design.derived(ad, axis_name=axis)["count_m"]
    target = (math.floor(x0 / count) + 0.5) * count  # between two counts: the error is never 0
    n = int(duration_s * rate)
    r = _core.closed_loop(relay.axis_dict(axis), rate, np.full(n, target), np.zeros(n), np.zeros(n),
                          seed=machine.seed, axis_name=axis, initial_position=x0)
    v, y = r["voltage"], r["position_encoder"]
    switches = np.flatnonzero(np.diff(np.sign(v)) != 0) + 1
    if len(switches) < 2 * cycles + 3:
        raise ValueError(f"relay: only {len(switches)} switchings in {duration_s} s; "
                         "lengthen the experiment or raise the effort")
    last = switches[-(2 * cycles + 1):]
    tu = float(last[-1] - last[0]) / rate / cycles
    seg = y[last[0]:last[-1]]
    a = 0.5 * float(np.max(seg) - np.min(seg))
    ku = 4 * effort_v / (math.pi * a)
    kp = 0.6 * ku
    gains = {"kp": kp, "ki": kp / (tu / 2), "kd": kp * tu / 8,
             "derivative_filter_hz": float(ad["controller"]["derivative_filter_hz"])}
    return RelayResult(effort_v, a, tu, ku, gains, r["t"], y, v)


# --------------------------------------------------------------------------
# Optimisation and the result
# --------------------------------------------------------------------------


@dataclass
class TuneResult(Result):
    """Before/after of a tuning run, with the relay method's result beside it."""

    axis: str
    targets: Targets
    before: Evaluation
    after: Evaluation
    relay: Evaluation | None
    relay_experiment: RelayResult | None
    machine: Machine
    evaluations: int
    #: why the relay experiment was not run (a cascade axis), else None
    relay_note: str | None = None

    @property
    def targets_reached(self) -> bool:
        """The tuned gains meet every target."""
        return self.after.meets(self.targets)

    @property
    def changes(self) -> list[dict[str, Any]]:
        """Every reported figure before → after (:func:`compare`)."""
        return compare(self.before, self.after)

    @property
    def worse(self) -> list[dict[str, Any]]:
        """The reported figures that got worse."""
        return [c for c in self.changes if c["worse"]]

    @property
    def met(self) -> bool:
        """Targets reached and no reported figure worse than before."""
        return self.targets_reached and not self.worse

    @property
    def verdict(self) -> str:
        """One line: ``targets met``, the trade when a figure got worse, or ``targets NOT met``."""
        worse = "; ".join(f"{c['figure']} {_fmt(c['before'])} → {_fmt(c['after'])}" for c in self.worse)
        if self.met:
            return "targets met"
        if self.targets_reached:
            return f"targets reached, but worse than before: {worse}"
        return "targets NOT met" + (f"; worse than before: {worse}" if worse else "")

    @property
    def report(self) -> dict[str, Any]:
        out: dict[str, Any] = {"axis": self.axis, "law": self.after.law, "targets": self.targets.__dict__,
                               "met": self.met, "targets_reached": self.targets_reached,
                               "verdict": self.verdict, "worse": self.worse,
                               "evaluations": self.evaluations, "before": self.before.as_dict(),
                               "after": self.after.as_dict()}
        if self.relay_note is not None:
            out["relay_note"] = self.relay_note
        if self.relay is not None and self.relay_experiment is not None:
            ex = self.relay_experiment
            out["relay"] = {**self.relay.as_dict(), "effort_v": ex.effort_v,
                            "ultimate_gain": ex.ultimate_gain, "ultimate_period_s": ex.ultimate_period_s,
                            "amplitude_um": ex.amplitude_m * 1e6}
        return out

    def to_dict(self) -> dict[str, Any]:
        """:attr:`report` as plain data."""
        out = plain(self.report)
        assert isinstance(out, dict)
        return out

    def plot(self, ax: Any = None, **kw: Any) -> Figure:
        """Following error on the reference program and the loop's Bode magnitude,
        before/after, into two axes or a new bare figure; returns the figure
        (``minimill.results``'s convention; ``kw`` to the lines)."""
        from minimill.linear import bode

        fig, ax = panels(ax, 2, figsize=(10, 7), sharex=False)
        runs = [("before", self.before), ("after", self.after)]
        if self.relay is not None:
            runs.append(("relay (Z–N)", self.relay))
        for label, e in runs:
            ax[0].plot(e.t, e.following_error * 1e6, **{"lw": 0.8, **kw},
                       label=f"{label}: max {e.max_following_error_m * 1e6:.1f} µm, "
                             f"PM {e.phase_margin_deg:.0f}°")
            m = self.machine.with_values({f"axes.{self.axis}.controller.{k}": v for k, v in e.gains.items()})
            b = bode(m, self.axis, np.geomspace(1, 0.499 * m.servo_rate_hz, 400))
            ax[1].loglog(b.freqs_hz, np.abs(b.tracking), **{"lw": 0.9, **kw}, label=f"{label}: |T|")
        ax[0].set_xlabel("time (s)")
        ax[0].set_ylabel("following error (µm)")
        ax[0].set_title(f"axis {self.axis}: reference move {self.targets.move_mm:g} mm at "
                        f"{self.targets.feed_mm_min:g} mm/min and back")
        ax[1].set_xlabel("frequency (Hz)")
        ax[1].set_ylabel("reference → sled")
        for a in ax:
            a.grid(True, which="both", alpha=0.3)
            a.legend(fontsize=8)
        return fig


def _fmt(v: Any) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    return f"{v:.4g}"


def tune(machine: Machine, axis: str, targets: Targets | None = None, *, relay: bool = True,
         max_evaluations: int = 160) -> TuneResult:
    """Optimise the gains of ``axis`` (``GAINS`` of its ``controller.type``) for ``targets``."""
    try:
        from scipy.optimize import minimize
    except ImportError:  # pragma: no cover - depends on the installed extras
        raise ValueError("minimill tune needs scipy: pip install 'minimill[tune]'") from None
    targets = targets or Targets()
    bench = Bench(machine, axis, targets)
    k0 = machine.axis_dict(axis)["controller"]
    law = str(k0.get("type", "pid"))
    names = GAINS[law]
    start = {g: float(k0[g]) for g in names}
    before = bench.evaluate(start)
    nyq = 0.5 * machine.servo_rate_hz
    seen: dict[tuple[float, ...], tuple[float, Evaluation]] = {}

    def gains_of(z: np.ndarray) -> dict[str, float]:
        g = {k: float(math.exp(v)) for k, v in zip(names, z, strict=True)}
        if "derivative_filter_hz" in g:
            g["derivative_filter_hz"] = min(g["derivative_filter_hz"], 0.9 * nyq)
        return g

    def objective(z: np.ndarray) -> float:
        key = tuple(np.round(z, 12))
        if key not in seen:
            e = bench.evaluate(gains_of(z))
            seen[key] = (bench.cost(e), e)
        return seen[key][0]

    n = len(names)
    z0 = np.array([math.log(max(start[k], _FLOOR[k])) for k in names])
    minimize(objective, z0, method="Nelder-Mead",
             options={"maxfev": max_evaluations, "xatol": 1e-3, "fatol": 1e-3,
                      "initial_simplex": z0 + np.vstack([np.zeros(n), 0.4 * np.eye(n)])})
    best = min(seen.values(), key=lambda ce: ce[0])[1]
    after = before
    if bench.cost(best) < bench.cost(before):
        # The gains as the machine file holds them (6 digits), judged again as such.
        after = bench.evaluate({k: float(f"{v:.6g}") for k, v in best.gains.items()})
        if bench.cost(after) >= bench.cost(before):
            after = before
    rel_eval = rel_ex = None
    note = None
    if relay and law == "pid":
        rel_ex = relay_autotune(machine, axis)
        rel_eval = bench.evaluate(rel_ex.gains)
    elif relay:
        note = ("the relay experiment (at_pid, Ziegler–Nichols) gives PID gains: not run on a "
                f"{law} axis (its loops' ultimate points lie 6–25 servo ticks apart with limit "
                "cycles a few encoder counts high: a relay measures the sampling and the "
                "quantization there, docs/tuning.md)")
    tuned = machine.with_values({f"axes.{axis}.controller.{k}": v for k, v in after.gains.items()})
    return TuneResult(axis, targets, before, after, rel_eval, rel_ex, tuned, len(seen), note)
