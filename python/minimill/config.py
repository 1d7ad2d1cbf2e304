"""Machine configuration: the YAML file that describes a mini mill.

The keys are the core's: its Rust parameter types (crates/minimill-core/src/
params.rs, machine.rs) are the schema, listed by ``_core.schema.keys()`` with
the kind of each value, and ``_core.schema.validate`` is the one check of every
value. The tables below give every key its unit, its default (per axis where
the axes differ) and the reasoning or source of that default
(tests/test_schema.py holds them to the core's keys; docs/adding-a-parameter.md).
`minimill config --default` prints them as commented YAML; `Machine.from_yaml`
validates a file and names the key path of anything wrong
(``axes.y.sled.mass_kg: must be > 0, got -3``).

A file is complete by default: every key must be present, so that a machine
description never silently depends on our defaults. A file that starts with
``extends: default`` (or ``extends: paper``) only lists what it changes.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import os
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from typing import Any

from minimill import _core
from minimill.program import Tool
from minimill.results import AXES

# --------------------------------------------------------------------------
# Derived defaults (seed Table 1, Dunkermotoren GR63x25)
# --------------------------------------------------------------------------

#: No-load speed of Table 1, rad/s (3600 rpm).
_OMEGA_NO_LOAD = 3600.0 * 2.0 * math.pi / 60.0
#: Terminal resistance, Ω (Table 1).
_R = 1.33
#: Torque constant, N·m/A (Table 1).
_KT = 0.06
#: Nominal voltage, V (Table 1).
_V_NOM = 24.0
#: No-load current, A (Table 1).
_I_NO_LOAD = 0.36
#: Back-EMF constant from the no-load point: V = R·i0 + ke·ω0 (DESIGN.md).
_KE = (_V_NOM - _R * _I_NO_LOAD) / _OMEGA_NO_LOAD
#: Motor viscous damping from the no-load point if all of it were viscous: kt·i0 = bm·ω0
#: (DESIGN.md; the seed's reading, kept by the ``paper`` preset).
_BM = _KT * _I_NO_LOAD / _OMEGA_NO_LOAD
#: Constant (Coulomb) part of the motor's no-load torque, N·m: the brushes and the ball
#: bearings of a 63 mm brushed motor drag about kt·0.2 A whatever the speed; the rest of
#: Table 1's 0.36 A at 3600 rpm (0.16 A: iron losses, air) is speed-proportional.
_TC_MOTOR = _KT * 0.20
#: Motor viscous damping beside it, N·m·s/rad: kt·i0 = Tc + bm·ω0 keeps Table 1's no-load
#: point exact, so bm = (kt·0.36 A − Tc)/ω0.
_BM_VISCOUS = (_KT * _I_NO_LOAD - _TC_MOTOR) / _OMEGA_NO_LOAD
#: Rotor inertia, kg·m² (Table 1: 400 g·cm²).
_JM = 400e-7
#: Screw lead, m (the seed: 10 mm/rev).
_LEAD = 0.010
#: Screw inertia of a Ø12 mm × 250 mm steel screw: ½·ρ·π·r⁴·L, kg·m².
_JS = 0.5 * 7850.0 * math.pi * 0.006**4 * 0.250
#: Moving masses, kg: X carries the table and the vice (8 kg), Y carries X
#: (15 kg), Z carries the spindle head and its motor (6 kg). Estimates for a
#: benchtop mill of this size (the seed gives none).
_MASS = {"x": 8.0, "y": 15.0, "z": 6.0}
#: Linear-guide viscous friction, N·s/m: ~4 N at 0.1 m/s, typical of
#: preloaded miniature profile rails (the seed models friction as viscous).
_BL = 40.0


# The commissioned cascade (controller.type: cascade; the law and the formulas in
# crates/minimill-core/src/cascade.rs and design.rs; the choice of every number is
# derived in docs/tuning.md, "The commissioned default machine"), designed at the
# default 5 kHz servo rate.

#: Servo period the cascade's current gains are designed for, s (servo.rate_hz default).
_TS_DESIGN = 1.0 / 5000.0
#: Current-loop closed-loop pole, Hz: what the current loop of a small PWM servo amplifier
#: reaches (1–3 kHz); its lag at the velocity loop's resonant crossing (~440–520 Hz, the
#: axial mode lifting |L|) decides that loop's phase margin (docs/tuning.md).
_F_CURRENT = 1500.0
#: Velocity-loop crossover on the rigid inertia, Hz: a quarter of the lowest axial mode
#: (Y, 375 Hz); a cutting-force step F then peaks near F/(m ω_v²) (docs/tuning.md).
_F_VELOCITY = 100.0
#: The velocity integrator's zero and the position gain, both ω_v/3 (docs/tuning.md: the
#: stiffness against a force that builds up over a tool entry, < 10 % overshoot on a bare
#: 1 mm step that saturates the current).
_VELOCITY_ZERO_RATIO = 3.0
_POSITION_RATIO = 3.0

#: The seed's drive (the ``paper`` preset keeps it): 500 Hz current pole, 50 Hz velocity
#: crossover, the integrator zero at ω_v/5 and the position gain ω_v/4 (design.rs).
_SEED_F_CURRENT = 500.0
_SEED_F_VELOCITY = 50.0

# Axial (nut–sled) stiffness of the default drive, eq. (14) (docs/tuning.md).
#: Young's modulus of the screw steel, Pa.
_E_STEEL = 210e9
#: Root (core) diameter of a rolled Ø12 × 10 mm ball screw, m: its EA.
_D_ROOT = 9.6e-3
#: Span between the two fixed bearing blocks, m (the 250 mm screw of ``screw.inertia_kg_m2``).
_SPAN = 0.250
#: Axial stiffness of one fixed end (a preloaded pair of 7000-series angular-contact
#: bearings), N/m.
_K_BEARING = 100e6
#: Axial stiffness of a preloaded 1210 ball nut, N/m (catalogue: 150–200 N/µm).
_K_NUT = 170e6


def _axial_stiffness() -> float:
    """Worst-case axial stiffness at the nut, N/m: fixed–fixed, pre-tensioned screw.

    Each screw segment (length a, EA/a) is in series with its own fixed end; the two
    segments push the nut in parallel; the nut is in series with both:
    k = 1/(1/[1/(a/EA + 1/kb) + 1/((S − a)/EA + 1/kb)] + 1/k_nut). The sum over the two
    segments is smallest at mid-span (a = S/2, 110 N/µm), giving 67 N/µm."""
    ea = _E_STEEL * math.pi / 4.0 * _D_ROOT**2
    half = 1.0 / (0.5 * _SPAN / ea + 1.0 / _K_BEARING)
    return 1.0 / (1.0 / (2.0 * half) + 1.0 / _K_NUT)


#: Axial stiffness, N/m (≈ 6.67e7).
_K_AXIAL = _axial_stiffness()
#: Damping ratio of the axial mode: ball-screw drives measure 0.02–0.08 (nut, bearings,
#: rails); 0.03, the low end, is what the servo must not rely on.
_ZETA_AXIAL = 0.03
#: Effective mass of the axial mode, kg: the sled against the reflected motor+screw
#: inertia (Jm + Js)/r² ≈ 17 kg in series, 5.5 kg on X (4.4–8 kg over the axes).
_M_AXIAL = 5.0


#: Placeholder of a default derived from the plant, filled in by ``_fill_derived``.
_DERIVED = 0.0


# --------------------------------------------------------------------------
# Schema
# --------------------------------------------------------------------------

def _core_keys() -> dict[str, tuple[str, tuple[str, ...]]]:
    """``{path: (kind, choices)}`` of every key the core reads (``_core.schema``): the
    Rust parameter types are the schema; this module adds defaults, units and reasons."""
    return {path: (kind, tuple(choices)) for path, kind, choices in _core.schema.keys()}


#: What the core expects of each key (``axes.x.`` paths stand for every axis).
CORE_KEYS = _core_keys()


@dataclass(frozen=True)
class Param:
    """One leaf of the configuration: its default, unit and the reason for the default.

    Its type (number, integer, flag, one of some names) and its valid range are the
    core's (``CORE_KEYS``, checked by ``_core.schema.validate``). ``optional`` (with
    default None): the key may be left out or given as null, and is then None (a
    ``tools:`` entry's ``stick_out_m``: the machine tool's); a default None without it
    is a key that must be given.
    """

    default: Any  # a value, or a mapping axis -> value for per-axis defaults
    unit: str
    doc: str
    optional: bool = False

    def default_for(self, axis: str | None) -> Any:
        if isinstance(self.default, Mapping):
            assert axis is not None
            return self.default[axis]
        # A table's default is a fresh list for every machine (never one shared object).
        return copy.deepcopy(self.default) if isinstance(self.default, list) else self.default


# The default tool's bending mode (compliance.* of X and Y): a Ø6 mm carbide end mill,
# 20 mm out of the collet, as a clamped–free beam of its fluted section (d = 0.8 D).
_TOOL_D, _TOOL_L, _TOOL_E, _TOOL_RHO, _TOOL_ZETA = 0.006, 0.020, 600e9, 14.5e3, 0.02


def tool_bending_mode(diameter_m: float, stick_out_m: float,
                      youngs_modulus_pa: float = _TOOL_E) -> tuple[float, float, float]:
    """``(k N/m, m kg, c N·s/m)`` of an end mill's first bending mode at its tip: a
    clamped–free beam of its fluted section (equivalent diameter ``d = 0.8 D``, Kops & Vo),
    ``k = 3EI/L³`` with ``I = πd⁴/64`` (tip load on a cantilever); Rayleigh's tip mass
    ``(33/140)·ρAL`` of the static deflection shape, ``ρ = 14.5 g/cm³`` (WC–10 % Co);
    ``c = 2ζ√(km)`` with ``ζ = 0.02``. The default ``compliance`` of X and Y is this of the
    default tool; a tap test of the real tool in its holder is better where there is one."""
    d = 0.8 * diameter_m
    k = 3 * youngs_modulus_pa * math.pi * d ** 4 / 64 / stick_out_m ** 3
    m = 33 / 140 * _TOOL_RHO * math.pi * d ** 2 / 4 * stick_out_m
    return k, m, 2 * _TOOL_ZETA * math.sqrt(k * m)


def tool_force_limit_n(diameter_m: float, stick_out_m: float, rupture_strength_pa: float,
                       safety_factor: float) -> float:
    """The largest lateral tip force an end mill survives, N: bending of its fluted section
    at the holder, ``σ = 32 F L / (π d³)`` with ``d = 0.8 D`` (as :func:`tool_bending_mode`),
    at the rupture strength over the safety factor, ``F = π d³ σ / (32 L S)`` (the core's
    ``ToolStrength::force_limit_n``, whose ``tool_overload`` fault it is)."""
    d = 0.8 * diameter_m
    return math.pi * d ** 3 * rupture_strength_pa / (32.0 * stick_out_m * safety_factor)


_TOOL_K = round(tool_bending_mode(_TOOL_D, _TOOL_L)[0], -2)
_TOOL_M = round(tool_bending_mode(_TOOL_D, _TOOL_L)[1], 7)
# c = 2ζ√(km) of the rounded k and m.
_TOOL_C = round(2 * _TOOL_ZETA * math.sqrt(_TOOL_K * _TOOL_M), 3)


#: Schema of one axis, in the order the YAML shows it.
AXIS_SCHEMA: dict[str, dict[str, Param]] = {
    "motor": {
        "resistance_ohm": Param(_R, "Ω", "terminal resistance, seed Table 1"),
        "inductance_h": Param(2.9e-3, "H", "terminal inductance, seed Table 1 (2.9 mH; a datasheet's mH × 0.001)"),
        "torque_constant_nm_per_a": Param(_KT, "N·m/A", "seed Table 1 (a datasheet's mN·m/A × 0.001, N·cm/A × 0.01, oz·in/A × 0.00706)"),
        "back_emf_v_s_per_rad": Param(
            round(_KE, 6), "V·s/rad",
            "from Table 1's no-load point: (24 V − 1.33 Ω·0.36 A)/3600 rpm (a datasheet's "
            "V/krpm × 0.00955; in SI it equals the torque constant within a few %)"),
        "rotor_inertia_kg_m2": Param(_JM, "kg·m²", "seed Table 1 (400 g·cm²; a datasheet's g·cm² × 1e-7, kg·cm² × 1e-4)"),
        "viscous_damping_nm_s_per_rad": Param(
            float(f"{_BM_VISCOUS:.4g}"), "N·m·s/rad",
            "the speed-proportional part of Table 1's no-load point: 0.06 N·m/A·(0.36 − 0.20) A "
            "/ 3600 rpm, friction.motor_coulomb_nm the constant part (the paper preset: all "
            "0.36 A viscous, 5.73e-5)"),
        "supply_voltage_v": Param(_V_NOM, "V", "nominal voltage, seed Table 1"),
        "demagnetization_current_a": Param(
            24.0, "A", "seed Table 1 (≥ 24 A): currents above it are reported"),
        "rated_current_a": Param(
            2.7, "A", "nominal (continuous) current, seed Table 1: a run whose RMS current "
            "passes it heats the winding past its rating (a warning)"),
    },
    "coupling": {
        "stiffness_nm_per_rad": Param(
            300.0, "N·m/rad",
            "elastomer-spider jaw coupling for Ø8–10 mm shafts (catalogue range 100–1000); "
            "puts the motor–screw mode near 700 Hz"),
        "damping_nm_s_per_rad": Param(
            0.005, "N·m·s/rad", "about 7 % damping of that mode, typical of elastomer inserts"),
    },
    "screw": {
        "lead_m": Param(_LEAD, "m", "ball-screw lead, the seed: 10 mm/rev"),
        "inertia_kg_m2": Param(
            float(f"{_JS:.4g}"), "kg·m²", "Ø12 mm × 250 mm steel screw: ½·ρπr⁴L"),
    },
    "sled": {
        "mass_kg": Param(
            _MASS, "kg", "moving mass: X table+vice 8, Y carries X 15, Z spindle head 6 "
            "(estimates; the seed gives none)"),
        "viscous_damping_n_s_per_m": Param(
            _BL, "N·s/m", "profile-rail friction as viscous (seed's assumption), ~4 N at 0.1 m/s"),
        # The machine frame, as LinuxCNC's INI has it ([AXIS_*] MIN_LIMIT, MAX_LIMIT, HOME):
        # every axis homes at machine 0, X and Y at the low end of their travel, Z at the
        # top with the travel below it, so G53 G0 Z0 (and G28 to its default 0) is the
        # safe retract it is on a real mill.
        "min_limit_m": Param({"x": 0.0, "y": 0.0, "z": -0.110}, "m",
                             "soft limit, machine coordinates (LinuxCNC MIN_LIMIT): the seed's "
                             "110 mm travel, Z below its home at the top"),
        "max_limit_m": Param({"x": 0.110, "y": 0.110, "z": 0.0}, "m",
                             "soft limit, machine coordinates (LinuxCNC MAX_LIMIT)"),
        "home_m": Param(0.0, "m", "machine position after homing, where every job starts "
                        "(LinuxCNC HOME): machine zero on every axis, Z at the top"),
        "overtravel_m": Param(0.002, "m", "travel past a soft limit to the hard stop (limit "
                              "switch and end stop sit a few mm beyond the soft limits)"),
        "load_force_n": Param(
            {"x": 0.0, "y": 0.0, "z": round(_MASS["z"] * 9.81, 2)}, "N",
            "constant force opposing +motion (eq. 11 sign): the spindle head's weight on Z, "
            "no counterbalance"),
    },
    "encoder": {
        "counts_per_rev": Param(
            65536, "counts/rev", "16-bit rotary encoder (e.g. a 4096-line sin/cos encoder "
            "interpolated ×16): 0.15 µm per count through the 10 mm lead, so the velocity loop "
            "runs on the raw difference speed (no filter) and one count kicks the current "
            "reference by ≤ 0.4 A (docs/tuning.md); the seed's 1024-line ×4 (4096) stays in "
            "the paper preset"),
        "mount": Param(
            "motor", "", "motor (semi-closed loop, the seed's abstract) or sled (linear scale)"),
        "noise_std_counts": Param(
            0.0, "counts", "standard deviation of added Gaussian noise (seeded)"),
    },
    "controller": {
        "type": Param("cascade", "", "cascade (the commissioned default): position P → "
                      "velocity PI → current PI with feed-forwards, gains kp_pos..kii, the "
                      "structure of industrial servo drives (docs/tuning.md); pid: the seed's "
                      "PID law (DESIGN.md, controller semantics; the paper preset), gains "
                      "kp..derivative_filter_hz"),
        "kp": Param(35000.0, "V/m", "proportional gain, 35 V/mm: with kd, 35–40° phase margin "
                    "and 16–17 dB gain margin at a 55–70 Hz crossover (docs/tuning.md)"),
        "ki": Param(3.0e5, "V/(m·s)", "integral gain: stiffness against the cutting force as it "
                    "builds up over a tool entry (docs/tuning.md); costs ~1° of phase margin"),
        "kd": Param(400.0, "V·s/m", "derivative gain: its zero kp/kd ≈ 10 Hz lifts the phase of "
                    "the integrator + mechanical pole at the crossover"),
        "kvff": Param(_DERIVED, "V/(m/s)",
                      "velocity feed-forward = [ke + R(bm + r²bl)/kt]/r, r = lead/2π"),
        "kaff": Param(_DERIVED, "V/(m/s²)",
                      "acceleration feed-forward = R·(Jm + Js + m r²)/(kt·r)"),
        "derivative_filter_hz": Param(
            1000.0, "Hz", "first-order low-pass on the D term (0 = none): costs 2–3° at the "
            "crossover; one encoder count kicks the voltage by 2.9 V instead of 4 V"),
        "friction_compensation": Param(
            1.0, "", "friction feed-forward, the fraction of the model's Coulomb friction "
            "(friction.motor_coulomb_nm + r·friction.sled_coulomb_n) fed forward from the "
            "reference velocity, pid and cascade (0 = off): all of it, as a commissioning "
            "engineer sets it from the measured drag (docs/tuning.md)"),
        "friction_band_m_per_s": Param(
            5e-4, "m/s", "the friction feed-forward ramps through |ṙ| < band instead of jumping "
            "at a reversal: a quarter of a 2 mm/s Stribeck velocity"),
        "deadband_m": Param(
            0.0, "m", "position error counted as none, pid and cascade (LinuxCNC's pid "
            "deadband: past it, only what passes the band counts): 0 = none, as LinuxCNC's "
            "default; 0.6 encoder count (pid(9): 'slightly more than one-half count'; a count is "
            "screw.lead_m/encoder.counts_per_rev with the encoder on the motor: 0.15 µm on the "
            "default axes) stops the hunting at standstill of an integrating loop, for a steady "
            "error of up to half a count (docs/tuning.md)"),
        # cascade only (controller.type: cascade); the PID keys above are then unused
        "kp_pos": Param(_DERIVED, "1/s", "cascade: position gain (velocity "
                        "reference per metre of error) = ω_v/3, a third of the 100 Hz velocity "
                        "loop (docs/tuning.md)"),
        "vff": Param(1.0, "", "cascade: velocity feed-forward, fraction of the reference speed "
                     "added to the velocity reference (1 = all of it)"),
        "aff": Param(_DERIVED, "A/(m/s²)", "cascade: acceleration feed-forward "
                     "into the current reference = (Jm + Js + m r²)/(kt·r)"),
        "kv": Param(_DERIVED, "A/(m/s)", "cascade: velocity P gain = ω_v·J/(kt·r), "
                    "crossover ω_v = 2π·100 Hz on the rigid inertia J = Jm + Js + m r², a "
                    "quarter of the lowest axial mode (Y, 375 Hz; docs/tuning.md)"),
        "kiv": Param(_DERIVED, "A/m",
                     "cascade: velocity integral gain = kv·ω_v/3 (its zero at 33 Hz): rejects a "
                     "constant force, and the force of a tool entry as it builds up"),
        "speed_filter_hz": Param(0.0, "Hz", "cascade: first-order low-pass on the encoder "
                                 "difference speed (0 = none): none, as the 16-bit encoder's count "
                                 "(0.76 mm/s of raw speed for one tick) kicks the current "
                                 "reference ≤ 0.4 A; a 1.5 kHz filter would cost 5° of the "
                                 "velocity loop's margin at the axial mode"),
        "current_limit_a": Param(10.0, "A", "the drive's current limit, both laws (the cascade "
                                 "clamps its current reference to it; the pid's voltage-mode "
                                 "PWM amplifier limits its current to it, as a Gecko G320X's "
                                 "LIMIT trimpot does, docs/tuning.md): below the 18 A stall and "
                                 "the 24 A demagnetization current (Table 1)"),
        "kpi": Param(_DERIVED, "V/A", "cascade: current P gain, "
                     "PI zero on the R–L pole (discrete pole–zero cancellation of L/R) and "
                     "closed-loop pole at 1.5 kHz for 5 kHz ticks (a small PWM amplifier's "
                     "current loop; docs/tuning.md)"),
        "kii": Param(_DERIVED, "V/(A·s)", "cascade: current "
                     "integral gain = R(1 − e^(−ω_c·Ts))/Ts, ω_c = 2π·1.5 kHz"),
    },
    "compliance": {
        "model": Param(
            {"x": "modal", "y": "modal", "z": "none"}, "",
            "none | modal (the tool's bending mode below, driven by the cutting force: "
            "regenerative chatter; eq. 14 itself is the nut–sled stiffness, axes.*.axial). "
            "modal on X and Y: the Ø6 mm end mill bends in both directions and the tangential "
            "force couples them (the 2-DOF lobes of `minimill lobes`); the samples cut inside "
            "its stable lobes (docs/cutting.md). Z never: along its axis the tool is ~10⁴× "
            "stiffer (EA/L against 3EI/L³). --preset rigid (none on X and Y): the drives' "
            "figures without the tool's deflection, chatter not assessed"),
        "stiffness_n_per_m": Param(
            _TOOL_K, "N/m", "modal: 3EI/L³ of the default tool, E = 600 GPa (tool.youngs_modulus_pa), "
            "L = 20 mm (tool.stick_out_m), I = π(0.8D)⁴/64 of the fluted section (equivalent "
            "diameter 0.8D, Kops & Vo) = 5.86 N/µm"),
        "damping_n_s_per_m": Param(
            _TOOL_C, "N·s/m", "modal: 2ζ√(km) with ζ = 0.02 (tap tests of end mills in collet "
            "holders give 0.01–0.05, the collet joint supplying most of it)"),
        "mass_kg": Param(
            _TOOL_M, "kg", "modal: the cantilever's tip mass (33/140)·ρAL (Rayleigh's "
            "first-mode mass of a uniform clamped–free beam), ρ = 14.5 g/cm³ (WC–10 % Co), "
            "A = π(0.8D)²/4, L = 20 mm: 1.24 g, so f_n = √(k/m)/2π = 10.96 kHz"),
    },
    "limits": {
        "max_velocity_m_per_s": Param(
            0.25, "m/s", "15 m/min: 1500 rpm of the motor, leaves ~half the 24 V for the loop "
            "(back-EMF 9.8 V at this speed)"),
        "max_acceleration_m_per_s2": Param(
            1.0, "m/s²", "≈0.1 g, usual for benchtop mills; ~1 A on Y (15 kg) and a following "
            "error ≤ 16 µm on every sample with the default gains (docs/tuning.md)"),
        "max_jerk_m_per_s3": Param(100.0, "m/s³", "S-curve profiles (0 = none, the seed's "
                                   "trapezoid, kept by the paper preset): the acceleration "
                                   "ramps over 10 ms instead of stepping, which the current "
                                   "loop follows; +0.2–2.6 % cycle time on the samples "
                                   "(docs/tuning.md)"),
        "ferror_m": Param(1e-3, "m", "following-error limit at max_velocity_m_per_s, "
                          "LinuxCNC's [JOINT_n]FERROR (1 mm, as metric LinuxCNC configurations "
                          "set it): past max(min_ferror_m, ferror_m·|v|/v_max) a LinuxCNC "
                          "machine stops with 'joint n following error'; here a "
                          "following_error fault"),
        "min_ferror_m": Param(2.5e-4, "m", "following-error limit at rest, LinuxCNC's "
                              "[JOINT_n]MIN_FERROR (0.25 mm, as metric configurations set it)"),
    },
    "friction": {
        "sled_coulomb_n": Param(10.0, "N", "Coulomb friction of guides + ball nut on the sled: "
                                "four preloaded miniature carriages (~1 N each) and the preloaded "
                                "nut's drag torque (~0.01 N·m, 6 N through r) (0 = none, the "
                                "seed's viscous-only friction, the paper preset)"),
        "sled_breakaway_n": Param(13.0, "N", "breakaway (static) friction, >= Coulomb: 1.3 × "
                                  "(rolling guides and nuts: 1.2–1.5 × Coulomb)"),
        "sled_stribeck_velocity_m_per_s": Param(
            2e-3, "m/s", "Stribeck velocity of lubricated rolling contacts (Armstrong-Hélouvry: "
            "0.1–10 mm/s)"),
        "motor_coulomb_nm": Param(round(_TC_MOTOR, 6), "N·m", "constant friction torque of "
                                  "brushes and bearings: kt·0.2 A of Table 1's 0.36 A no-load "
                                  "current (motor.viscous_damping takes the rest, so the no-load "
                                  "point stays exact; 0 = all viscous, the seed's reading)"),
        "motor_breakaway_nm": Param(round(1.3 * _TC_MOTOR, 6), "N·m", "breakaway torque of the "
                                    "motor, >= its Coulomb torque: 1.3 ×, as the sled's"),
        "motor_stribeck_velocity_rad_per_s": Param(
            1.0, "rad/s", "motor Stribeck speed, ≈ the sled's 2 mm/s through the lead"),
    },
    "axial": {
        "model": Param("elastic", "", "elastic: eq. 14 between nut and sled (screw EA/L, nut and "
                       "bearings in series), the sled its own body, axial modes 375–500 Hz; "
                       "rigid: x = r·θs (the seed, the paper preset)"),
        "stiffness_n_per_m": Param(float(f"{_K_AXIAL:.3g}"), "N/m", "elastic: Ø12 screw "
                                   "(root Ø9.6 mm) fixed at both ends 250 mm apart, each end a "
                                   "preloaded angular-contact pair (100 N/µm): the two segments "
                                   "EA/a in series with their bearings push in parallel, weakest "
                                   "at mid-span (110 N/µm), in series with a preloaded 1210 nut "
                                   "(170 N/µm): 67 N/µm. Fixed–supported (EA/L to the far end, "
                                   "40 N/µm) puts the modes at 310–420 Hz across the samples' "
                                   "333 Hz tooth passing (docs/tuning.md)"),
        "damping_n_s_per_m": Param(float(f"{2 * _ZETA_AXIAL * math.sqrt(_K_AXIAL * _M_AXIAL):.3g}"),
                                   "N·s/m", "elastic: ζ = 0.03 of the axial mode (ball-screw "
                                   "drives 0.02–0.08): 2ζ√(k·m_eff), m_eff ≈ 5 kg"),
        "backlash_m": Param(0.0, "m", "elastic: backlash of the nut (0: preloaded)"),
        "lead_error": Param([], "m", "elastic: the screw's lead error, rows [nut position m, "
                            "error m] by rising position, linear between them and constant "
                            "beyond (ISO 3408 class C5, a ground screw: within 18 µm over any "
                            "300 mm); [] = none, the nominal lead"),
    },
}

def _design_axis(a: str) -> dict[str, dict[str, Any]]:
    """Axis ``a`` as the core's design functions take it: the schema's defaults at the
    exact Table 1 values (the schema shows ke, bm and Js rounded)."""
    axis = {s: {k: p.default_for(a) for k, p in ps.items()} for s, ps in AXIS_SCHEMA.items()}
    axis["motor"].update(back_emf_v_s_per_rad=_KE, viscous_damping_nm_s_per_rad=_BM_VISCOUS)
    axis["screw"]["inertia_kg_m2"] = _JS
    return axis


def _fill_derived() -> None:
    """Fill in the controller defaults derived from the plant, computed by the core
    (``_core.design``, minimill_core::design, where each formula is derived): the
    PID's feed-forwards and the cascade designed at ``_TS_DESIGN`` for a ``_F_CURRENT``
    current pole and a ``_F_VELOCITY`` velocity crossover, its integrator zero and
    position gain at ω_v/3 (docs/tuning.md), at the exact Table 1 values (`_design_axis`)."""
    ctrl = AXIS_SCHEMA["controller"]
    derived: dict[str, dict[str, float]] = {}
    for a in AXES:
        gains = design_gains(_design_axis(a), a, 1.0 / _TS_DESIGN)
        for key in ("kvff", "kaff", "aff", "kv", "kiv"):
            derived.setdefault(key, {})[a] = gains[key]
        # Axis-independent: the current loop sees only R and L, kp_pos only ω_v.
        single = {key: gains[key] for key in ("kpi", "kii", "kp_pos")}
    for key, per_axis in derived.items():
        ctrl[key] = dataclasses.replace(ctrl[key], default=per_axis)
    for key, value in single.items():
        ctrl[key] = dataclasses.replace(ctrl[key], default=value)


def design_targets(rate_hz: float) -> tuple[float, float]:
    """The current pole and the velocity crossover, Hz, that the default's rule designs for
    at the servo rate ``rate_hz``: 1.5 kHz and 100 Hz at the default's 5 kHz, the same
    fractions of the rate below it (0.3 and 0.02: the velocity crossover 15 times under the
    current pole, whose lag the velocity loop's margin pays). At 1 kHz the default's fixed
    targets left Y's velocity loop unstable (|z| = 1.09)."""
    f_current = min(_F_CURRENT, _F_CURRENT * _TS_DESIGN * rate_hz)
    return f_current, f_current * _F_VELOCITY / _F_CURRENT


def design_gains(axis: dict[str, Any], axis_name: str, rate_hz: float) -> dict[str, float]:
    """The default machine's design rule applied to the plant ``axis`` (one axis's
    sections) at the servo rate ``rate_hz``: the PID's feed-forwards and the cascade with
    the current pole and velocity crossover of :func:`design_targets`, its integrator
    zero and position gain at ω_v/3 (docs/tuning.md; each formula is derived in
    minimill_core::design). Rounded as the schema's defaults are."""
    f_current, f_velocity = design_targets(rate_hz)
    w_v = 2.0 * math.pi * f_velocity
    d = _core.design.derived(axis, axis_name=axis_name)
    c = _core.design.cascade(axis, rate_hz, f_current, f_velocity, axis_name=axis_name)
    out = {key: float(f"{value:.6g}") for key, value in (
        ("kvff", d["kvff"]), ("kaff", d["kaff"]), ("aff", d["cascade_aff"]), ("kv", c["kv"]),
        ("kiv", c["kv"] * w_v / _VELOCITY_ZERO_RATIO))}
    out.update(kpi=round(c["kpi"], 4), kii=round(c["kii"], 1),
               kp_pos=round(w_v / _POSITION_RATIO, 3))
    return out


_fill_derived()

#: A physics feed-forward counts as another plant's when it is this far (relative) from the
#: one its own axis gives: the default's own are within 0.1 % of theirs (rounded to six
#: digits); a motor or screw changed under inherited gains puts them 30–300 % off.
FEEDFORWARD_TOLERANCE = 0.05

#: The physics feed-forwards each law reads: key -> (the core's derived name, unit, formula).
_FEEDFORWARDS = {
    "pid": {"kvff": ("kvff", "V/(m/s)", "[ke + R(bm + r²bl)/kt]/r"),
            "kaff": ("kaff", "V/(m/s²)", "R(Jm + Js + m r²)/(kt r)")},
    "cascade": {"aff": ("cascade_aff", "A/(m/s²)", "(Jm + Js + m r²)/(kt r)")},
}


def feedforward_mismatches(machine: Machine, axes: str = "xyz") -> list[str]:
    """One sentence per physics feed-forward (the PID's ``kvff``, ``kaff``; the cascade's
    ``aff``) that is not the one its axis's own motor, screw and sled give: the gains a
    machine file inherits (``extends: default``) were derived for the default's plant, and
    with another motor or lead they feed forward the wrong voltage or current, which the
    loop then has to close as following error (a 5 mm-lead, 0.123 N·m/A PID axis with the
    default's kvff: 0.29 mm on the samples' rapids). A zero is a choice (the seed's PID has
    none) and is left alone."""
    out = []
    for a in axes:
        ad = machine.axis_dict(a)
        ctrl = ad["controller"]
        d = _core.design.derived(ad, axis_name=a)
        derived = {"kvff": d["kvff"], "kaff": d["kaff"], "cascade_aff": d["cascade_aff"]}
        for key, (name, unit, formula) in _FEEDFORWARDS.get(ctrl["type"], {}).items():
            have, own = float(ctrl[key]), float(derived[name])
            if have == 0.0 or abs(have - own) <= FEEDFORWARD_TOLERANCE * abs(own):
                continue
            out.append(f"axes.{a}.controller.{key} = {have:.6g} {unit} is {100 * have / own:.0f} % "
                       f"of the {own:.6g} its own plant gives ({formula}): set for another "
                       f"plant (inherited with extends:, or imported with the gains of another "
                       f"machine), it leaves the difference to the loop as following error; set "
                       f"{own:.6g}, or run minimill config --design MACHINE.yaml")
    return out


def current_limit_warnings(machine: Machine, axes: str = "xyz") -> list[str]:
    """One sentence per axis whose current limit lets the drive push its motor past the
    demagnetization current: the limit is the drive's one protection of the magnets (the
    default's 10 A sits under its 24 A), and a file that gives a smaller motor keeps the
    default's limit unless it says otherwise. Both laws: the cascade clamps its current
    reference to ``controller.current_limit_a``, the PID's voltage-mode amplifier its
    current."""
    out = []
    for a in axes:
        ad = machine.axis_dict(a)
        clamp = float(ad["controller"]["current_limit_a"])
        demag = float(ad["motor"]["demagnetization_current_a"])
        if clamp > demag:
            out.append(f"axes.{a}.controller.current_limit_a = {clamp:g} A is above "
                       f"axes.{a}.motor.demagnetization_current_a = {demag:g} A: the drive may "
                       f"command a current that demagnetizes the motor (a job reports it as a "
                       f"current_limit fault); set the clamp below {demag:g} A")
    return out



@functools.cache
def _seed_drive_keys(a: str) -> dict[str, Any]:
    """The seed's drive of axis ``a``, that the ``paper`` preset keeps: ``{"section.key":
    value}`` for every drive key whose default the commissioning changed. Table 1's
    no-load torque all viscous, no dry friction, rigid nut, 1024-line encoder, the PID
    law, no jerk limit, the cascade of design.rs at 500/50 Hz. Designed on first use:
    only the ``paper`` and ``pid`` presets read it, not a job on the default machine."""
    axis = _design_axis(a)
    axis["motor"]["viscous_damping_nm_s_per_rad"] = _BM
    seed_d = _core.design.derived(axis, axis_name=a)
    seed_c = _core.design.cascade(axis, 1.0 / _TS_DESIGN, _SEED_F_CURRENT, _SEED_F_VELOCITY,
                                  axis_name=a)
    return {
        "motor.viscous_damping_nm_s_per_rad": float(f"{_BM:.4g}"),
        "encoder.counts_per_rev": 4096,
        "controller.type": "pid",
        "controller.kvff": float(f"{seed_d['kvff']:.6g}"),
        "controller.kaff": float(f"{seed_d['kaff']:.6g}"),
        "controller.friction_compensation": 0.0,
        "controller.kp_pos": round(seed_c["kp_pos"], 3),
        "controller.kv": float(f"{seed_c['kv']:.6g}"),
        "controller.kiv": float(f"{seed_c['kiv']:.6g}"),
        "controller.speed_filter_hz": 250.0,
        "controller.kpi": round(seed_c["kpi"], 4),
        "controller.kii": round(seed_c["kii"], 1),
        "limits.max_jerk_m_per_s3": 0.0,
        "friction.sled_coulomb_n": 0.0,
        "friction.sled_breakaway_n": 0.0,
        "friction.motor_coulomb_nm": 0.0,
        "friction.motor_breakaway_nm": 0.0,
        "axial.model": "rigid",
        "axial.stiffness_n_per_m": 4.0e7,
        "axial.damping_n_s_per_m": 800.0,
    }


#: Schema of the machine-level sections.
MACHINE_SCHEMA: dict[str, dict[str, Param]] = {
    "servo": {
        "rate_hz": Param(5000.0, "Hz", "rate of every control loop (the cascade's position, "
                         "velocity and current loops tick together): 200 µs ticks, as in small "
                         "servo drives (LinuxCNC's default servo thread runs at 1 kHz); 10 kHz "
                         "would buy ~5° of margin for half the simulation speed "
                         "(docs/tuning.md)"),
        "in_position_tolerance_m": Param(
            1e-5, "m", "an axis is in position within 10 µm of its setpoint (a few encoder "
            "counts; below any drawing tolerance of a mini-mill part): the cycle time ends "
            "when every axis is"),
        "settle_timeout_s": Param(
            1.0, "s", "how long the setpoint holds still after the program while the axes "
            "settle; still out of position then: a warning"),
    },
    "recording": {
        "rate_hz": Param(1000.0, "Hz", "rate of the recorded signals (metrics are always taken "
                         "at the full servo rate)"),
        "max_samples": Param(1_000_000, "", "at most this many recorded rows (~160 MB): a longer "
                             "job records at a lower rate"),
    },
    "simulation": {
        "seed": Param(0, "", "seed of the encoder noise and any other randomness"),
    },
    "work_offset_m": {
        "x": Param(0.025, "m", "G54: program X0 25 mm from the X home"),
        "y": Param(0.025, "m", "G54: program Y0 25 mm from the Y home"),
        "z": Param(-0.035, "m", "G54: program Z0 (the stock top) 35 mm below the Z home"),
    },
    "planner": {
        "arc_tolerance_m": Param(1e-6, "m", "max chord deviation of sampled arcs (1 µm)"),
        "blend_tolerance_m": Param(1e-5, "m", "G64 path tolerance when P is not given (10 µm)"),
    },
    "gcode": {
        "default_units": Param("mm", "", "units of a program with no G20/G21 before its "
                               "first move (mm or inch; a warning names the assumption): "
                               "LinuxCNC starts in its machine's units, mm here"),
        # LinuxCNC keeps G28's and G30's stored positions in parameters 5161-5163 and
        # 5181-5183, absolute machine coordinates (its var file); G28.1/G30.1 overwrite
        # them for the rest of the program.
        "g28_x_m": Param(0.0, "m", "G28 stored position (#5161), machine coordinates: "
                         "machine zero, the home of every axis (Z at its top), rs274's default"),
        "g28_y_m": Param(0.0, "m", "G28 stored position Y (#5162), machine coordinates"),
        "g28_z_m": Param(0.0, "m", "G28 stored position Z (#5163): machine Z0, the top of "
                         "the travel, so G28 retracts up"),
        "g30_x_m": Param(0.0, "m", "G30 stored position (#5181), machine coordinates: "
                         "machine zero, as rs274's default"),
        "g30_y_m": Param(0.0, "m", "G30 stored position Y (#5182), machine coordinates"),
        "g30_z_m": Param(0.0, "m", "G30 stored position Z (#5183): machine Z0, the top"),
    },
    # Cutting process (issue 5, docs/cutting.md): tool, material, stock block, options.
    "tool": {
        "diameter_m": Param(_TOOL_D, "m", "6 mm end mill, as in gcode_samples/slot.nc"),
        "teeth": Param(2, "", "number of (straight) teeth N; two flutes for aluminium"),
        "flute_length_m": Param(0.015, "m", "cutting length above the tip of a Ø6 mm end mill "
                                "(catalogue 13-20 mm)"),
        "stick_out_m": Param(_TOOL_L, "m", "collet face to tip: a Ø6 × 50 mm end mill with 15 mm "
                             "flutes held 3.3 D out of an ER16 collet (the flutes and 5 mm of "
                             "shank); bending lever of tool_overload"),
        "youngs_modulus_pa": Param(_TOOL_E, "Pa", "cemented carbide WC–10 % Co, 580–630 GPa "
                                   "(tool makers' grade sheets): k = 3EI/L³ of the tool"),
        "rupture_strength_pa": Param(3.0e9, "Pa", "transverse rupture strength of a K20/K30 "
                                     "carbide grade, 3.0–4.0 GPa (ISO 3327 bars): the lower end"),
        "safety_factor": Param(2.0, "", "on the rupture strength: tool_overload where the lateral "
                               "force reaches π(0.8D)³σ/(32·L·S) (814 N for the default tool)"),
        "chip_load_min_m": Param(10e-6, "m", "thinnest chip worth cutting: ~2× the 3–10 µm edge "
                                 "radius of a sharp carbide end mill; a line whose thickest chip "
                                 "is thinner rubs (a warning)"),
        "chip_load_max_m": Param(76e-6, "m", "largest feed per tooth recommended for a Ø6 mm "
                                 "2-flute carbide end mill in aluminium (0.003 in/tooth, "
                                 "speeds-and-feeds tables of Harvey Tool); above: a warning. "
                                 "Not set: the material's ∝ tool.diameter_m"),
        "cutting_speed_max_m_per_s": Param(7.62, "m/s", "highest cutting speed π·D·n "
                                           "recommended for a carbide end mill in aluminium: "
                                           "1500 SFM = 457 m/min, the top of the 800–1500 SFM "
                                           "of Harvey Tool's General Machining Guidelines for "
                                           "7075-T6 (gcode_samples/README.md); above: a warning "
                                           "(wear and heat; a material preset sets its own)"),
    },
    "material": {
        "kt_n_per_m2": Param(767e6, "N/m²", "tangential shearing coefficient K_T (eq. 12): "
                             "Al7075-T6, carbide, dry (Altintas' data, tabulated in Chin. J. Mech. "
                             "Eng. 34:114 (2021) Tab. 5)"),
        "kr_n_per_m2": Param(168.8e6, "N/m²", "radial shearing coefficient K_R, same source"),
        "ka_n_per_m2": Param(222e6, "N/m²", "axial shearing coefficient K_A (only with "
                             "cutting.axial_force), same source"),
        "edge_kte_n_per_m": Param(27.7e3, "N/m", "tangential edge (rubbing) coefficient, same "
                                  "source; 0 gives eq. 12 exactly"),
        "edge_kre_n_per_m": Param(26.6e3, "N/m", "radial edge coefficient, same source"),
        "edge_kae_n_per_m": Param(0.7e3, "N/m", "axial edge coefficient, same source"),
        "process_damping_n_per_m": Param(
            0.0, "N/m", "process damping C: a cutting tooth's flank indenting the wavy "
            "surface pushes back with −C·b·v_n/V_c along its chip normal (v_n the tool mode's "
            "vibration velocity, V_c = πDn/60; Altintas, Eynian & Onozuka, CIRP Annals 57 "
            "(2008); Schmitz & Smith, Machining Dynamics eq. 4.108, whose milling problem "
            "4.17 uses C = 2·10⁴ N/m). In the indentation form C = K_sp·l_w²/2 (Budak & "
            "Tunç, CIRP Annals 59 (2010)) it is K_sp = 1.6·10¹³ N/m³ over l_w = 50 µm of "
            "flank contact behind a new, sharp carbide edge; C ∝ l_w²: 25 µm gives 5·10³, "
            "a 0.1 mm wear land 8·10⁴ N/m. Not identified for this tool (docs/cutting.md). "
            "Default 0 (off) until the samples are placed on the damped lobes: 2·10⁴ is the "
            "value to set for a new sharp tool"),
    },
    "stock": {
        "x_min_m": Param(0.0, "m", "stock block in work coordinates (it moves with the work "
                         "offset): program X0..X60"),
        "x_max_m": Param(0.060, "m", "upper X face of the block (program X60)"),
        "y_min_m": Param(0.0, "m", "work Y: program Y0..Y50"),
        "y_max_m": Param(0.050, "m", "upper Y face of the block (program Y50)"),
        "z_min_m": Param(-0.020, "m", "work Z: a 20 mm thick block whose top is program Z0, so "
                         "only moves below Z0 cut"),
        "z_max_m": Param(0.0, "m", "top face of the block (program Z0)"),
        "from_program": Param(False, "", "true (or `stock: from_program`): take the block from "
                              "the program instead of the faces above: the one its header declares "
                              "(Carbide Create's stockMin/stockMax, an APT STOCK/BLOCK, Voxelizer "
                              "2's material_size), else the "
                              "box of its cutting moves grown by the tool radius and margin_m, from "
                              "program Z0 down to the deepest cut less margin_m"),
        "margin_m": Param(0.002, "m", "from_program: stock left around the cuts (2 mm: the tool "
                          "enters material, not the block's edge)"),
        "cell_m": Param(5e-5, "m", "height-map cell (0.05 mm: 1.2 M cells, 4.8 MB; entry/exit "
                        "angles to ~10 mrad on a Ø6 mm tool)"),
    },
    "cutting": {
        "enabled": Param(True, "", "compute cutting forces where the tool meets the stock"),
        "substeps_per_tooth": Param(40, "", "minimum sub-steps per tooth period at the "
                                    "program's fastest spindle speed"),
        "axial_force": Param(True, "", "apply the axial component F_A = K_A b h + K_Ae b of "
                             "every cutting tooth on Z: the material's K_A, K_Ae are measured "
                             "on helical end mills, whose helix loads the spindle axis (side "
                             "cuts, ramps and helical entries load Z); false gives the seed's "
                             "straight-tooth eq. (12), which has none"),
        "min_chip_thickness_m": Param(
            1e-6, "m", "a tooth with a thinner uncut chip does not cut (ploughing over the edge "
            "radius, ~3–10 µm on carbide end mills; minimum chip ≈ 0.2–0.4 of it); also keeps "
            "µm of vibration against walls already cut (a plunged hole) out of the force. "
            "0 = eq. (12)–(13) exactly"),
        "chatter_window_s": Param(0.18, "s", "sliding window of the chatter test (spectrum of "
                                  "the vibration vs the tooth-passing harmonics), in whole "
                                  "monitor samples; 0.18 s: the window the detector's levels "
                                  "were calibrated on (the default tool's 8192 samples at "
                                  "45 kHz until session 30), long enough to hold an entry's "
                                  "ringing with steady cut around it"),
        "chatter_threshold_m": Param(0.5e-6, "m", "non-harmonic RMS vibration below which "
                                     "nothing is called chatter (0.5 µm)"),
        "chatter_min_frequency_hz": Param(300.0, "Hz", "lowest frequency counted as chatter: "
                                          "keeps the servo's own dynamics out (its crossover "
                                          "is 50–63 Hz and its phase crossover ~117 Hz, where "
                                          "the cutting force rings it), well below tool modes"),
        "chatter_level_of_feed": Param(
            0.125, "", "chatter level as a fraction of the feed per tooth: a window whose "
            "non-harmonic RMS vibration dominates the forced one is chatter only above "
            "max(chatter_threshold_m, this × f_z). Regenerative chatter grows until the teeth "
            "leave the cut, so it reaches the order of the chip (0.18–0.74 f_z at 1.25× the "
            "lobes' critical depth in the 19 lobe-agreement cases, ≤ 0.065 f_z at 0.8×); a "
            "stable cut's forced residue where its engagement drifts stays ≤ 0.098 f_z on the "
            "samples (cutting/monitor.rs). 0: the absolute threshold alone"),
    },
    "spindle": {
        "rated_power_w": Param(800.0, "W", "an 800 W ER11/ER16 air- or water-cooled spindle, "
                               "the usual one on desktop mills (makers' data: 800 W at 24 000 "
                               "rpm, 400 Hz VFD); a line cutting with more: a warning"),
        "rated_speed_rpm": Param(24000.0, "rpm", "its rated speed, the top of its range (the "
                                 "400 Hz of a two-pole VFD spindle: 24 000 rpm): below it the "
                                 "VFD gives the rated torque P/ω = 0.32 N·m; an S word above "
                                 "it is a warning naming its line (a drive runs no faster)"),
        "speed_drop_at_rated_torque_rpm": Param(
            0.0, "rpm", "speed the spindle loses at its rated torque: the slope of the "
            "speed–torque line n = S − drop·M/M_rated of a DC/BLDC spindle without a speed loop "
            "(its no-load minus its rated speed) or an open-loop V/f induction spindle (its "
            "rated slip, 3–5 % of the rated speed); 0: a speed loop holds S (the default)"),
    },
    # End cutting (docs/drilling.md, crates/minimill-core/src/cutting/drilling.rs): the
    # thrust and torque of the tool's end edges wherever it feeds down into the stock.
    "drilling": {
        "enabled": Param(True, "", "thrust on Z and torque on the spindle from the end edges "
                         "wherever the tool tip feeds down into material (canned cycles "
                         "G73/G81-G83/G85/G89, G1 plunges, ramps): Sandvik's drilling formulas "
                         "M = k_c f D²/8, F_f = 0.5 k_c (D/2) f sin κ_r"),
        "point_angle_deg": Param(180.0, "°", "point angle σ of the job's cutter (κ_r = σ/2): "
                                 "180 for the default flat end mill, 118 for an HSS twist "
                                 "drill, 135-140 for a carbide drill; the end edges are the "
                                 "tool's teeth"),
        "kc1_n_per_m2": Param(800e6, "N/m²", "Kienzle's specific cutting force at a 1 mm × 1 "
                              "mm chip, k_c = k_c1 (h/1 mm)^-m_c: aluminium wrought alloy, age "
                              "hardened (7075-T6, 6061-T6; VDI 3323 group 22, ISO 513 material "
                              "table of ISCAR's turning catalogue 2017); at the 17 µm chip of "
                              "gcode_samples/drilling.nc it gives 2223 N/mm² against the milling "
                              "coefficients' K_T + K_Te/h = 2426 N/mm²"),
        "mc": Param(0.25, "", "Kienzle's exponent m_c of the same table (0.25 for every "
                    "aluminium group)"),
    },
}


#: One entry of ``tools:``, the machine file's tool table (the alternative to
#: ``--tool-table``), keyed by tool number: ``tools: {1: {diameter_m: 0.005, teeth: 2,
#: flute_length_m: 0.012}}``. A key with default None must be given, unless optional.
TOOL_ENTRY_SCHEMA: dict[str, Param] = {
    "diameter_m": Param(None, "m", "cutting diameter (a .tbl file's D)"),
    "teeth": Param(None, "", "number of teeth"),
    "flute_length_m": Param(None, "m", "cutting length above the tip"),
    # A table tool's strength π(0.8D)³σ/(32·L·S) and bending mode 3EI/L³ are those of its
    # stick-out L: a Ø3 mm tool held 12 mm out is 15 times as stiff as at 30 mm.
    "stick_out_m": Param(None, "m", "collet face to tip, >= flute_length_m: the lever of its "
                         "strength and bending mode (null: the machine tool's tool.stick_out_m, "
                         "or its flutes plus the machine tool's exposed shank)", optional=True),
    "corner_radius_m": Param(0.0, "m", "corner radius: 0 for a square end mill, diameter_m/2 "
                             "for a ball end mill (recorded; the cutting model's tool is flat)"),
    "length_m": Param(0.0, "m", "tool length offset that G43 adds to Z (a .tbl file's Z): 0 "
                      "when every tool is touched off at the same height"),
}


# --------------------------------------------------------------------------
# Work-material presets
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class MaterialPreset:
    """A named work material: every coefficient the cutting models read of it, each with
    the source it was typed from (``sources``, by the same key path).

    ``values``: ``section.key`` -> SI value, over :data:`MATERIAL_PRESET_KEYS`: the six
    milling coefficients of eq. 12 (and the axial pair) and Kienzle's k_c1 and m_c of the
    end-cutting model. A preset never sets ``material.process_damping_n_per_m`` (it belongs
    to the tool's flank, not the alloy).

    ``chip_load_max_ref_m``: the largest feed per tooth a tool maker gives for this material
    with the default Ø6 mm end mill (``chip_load_source`` says whose), ∝ D on another tool;
    it becomes ``tool.chip_load_max_m`` wherever the machine file sets none itself
    (:func:`material_chip_load_max_m`, the default material's included). ``cutting_speed_max_m_per_s``: the
    highest cutting speed ``π D n`` the tool makers give for a carbide end mill in it
    (``cutting_speed_source``), whatever the diameter; it becomes
    ``tool.cutting_speed_max_m_per_s`` the same way."""

    title: str
    values: Mapping[str, float]
    sources: Mapping[str, str]
    chip_load_max_ref_m: float
    chip_load_source: str
    cutting_speed_max_m_per_s: float
    cutting_speed_source: str


#: The keys a material preset sets (docs/cutting.md, "Work materials").
MATERIAL_PRESET_KEYS = (
    "material.kt_n_per_m2", "material.kr_n_per_m2", "material.ka_n_per_m2",
    "material.edge_kte_n_per_m", "material.edge_kre_n_per_m", "material.edge_kae_n_per_m",
    "drilling.kc1_n_per_m2", "drilling.mc",
)
# The chip-load range is the tool's, but its largest feed per tooth is also the material's:
# the tool makers tabulate it per material group (76 µm on Ø6 mm in aluminium, 24 µm in
# titanium). A preset carries that one number (MaterialPreset.chip_load_max_ref_m), not the
# thinnest chip (chip_load_min_m, twice the edge radius: the tool's alone).

#: The table every milling coefficient of the presets is typed from: "Milling Force Model for
#: Aviation Aluminum Alloy: Academic Insight and Perspective Analysis", Chin. J. Mech. Eng.
#: 34:114 (2021), Table 5 "Model coefficients of milling force
#: for aerospace aluminum alloy" (https://cjme.springeropen.com/articles/10.1186/
#: s10033-021-00536-9/tables/5). Its edge columns say "N·mm"; they are N/mm (force per
#: length of edge), as the 7075-T6 row the default takes shows against eq. 12.
_CJME_TAB5 = "Chin. J. Mech. Eng. 34:114 (2021) Tab. 5"
#: The Kienzle table of both presets: ISCAR turning catalogue 2017, "Material groups
#: according to DIN/ISO 513 and VDI 3323", p. 558
#: (https://docs.steelcam.org/iscar/katalog-tokarnyj-instrument-2017-page558).
_ISCAR_2017 = "ISCAR turning catalogue 2017 p. 558 (ISO 513 / VDI 3323 material groups)"
#: The chip loads of the harder materials: ISCAR's solid carbide end mill catalogue 2022,
#: "Recommended Cutting Parameters to Start with (Metric)", p. 92, f_z as a fraction of D by
#: the same material groups (https://docs.steelcam.org/iscar/
#: katalog-iscar-monolitnye-frezy-2022-page92).
_ISCAR_2022_ENDMILLS = "ISCAR solid carbide end mills 2022 p. 92 (f_z by material group)"
#: The aluminium presets' chip load: the schema's default, Harvey Tool's for a Ø6 mm 2-flute
#: carbide end mill in aluminium (tool.chip_load_max_m).
_HARVEY_AL = ("0.003 in = 76 µm for a Ø6 mm 2-flute carbide end mill in aluminium "
              "(Harvey Tool's speeds and feeds; the schema's tool.chip_load_max_m)")
#: The aluminium presets' cutting speed: the schema's default, the top of Harvey Tool's
#: 800–1500 SFM for a carbide end mill in 7075-T6 (tool.cutting_speed_max_m_per_s); 6082-T6,
#: a softer wrought alloy, is cut at least as fast.
_HARVEY_AL_SPEED = ("1500 SFM = 457 m/min, the top of Harvey Tool's 800–1500 SFM for carbide "
                    "in 7075-T6 (the schema's tool.cutting_speed_max_m_per_s)")


def _schema_material(key_path: str) -> Param:
    section, key = key_path.split(".")
    return MACHINE_SCHEMA[section][key]


def _al6082_t6() -> MaterialPreset:
    row = f"{_CJME_TAB5}, row of its ref. [189]: Al6082-T6, cemented carbide, dry"
    values = {"material.kt_n_per_m2": 631e6, "material.kr_n_per_m2": 99e6,
              "material.ka_n_per_m2": 273e6, "material.edge_kte_n_per_m": 13e3,
              "material.edge_kre_n_per_m": 10e3, "material.edge_kae_n_per_m": 2.8e3,
              "drilling.kc1_n_per_m2": 800e6, "drilling.mc": 0.25}
    kienzle = (f"{_ISCAR_2017}, group 22 'aluminium wrought alloy, cured' (6082-T6 is "
               "solution treated and aged)")
    sources = {
        "material.kt_n_per_m2": f"K_tc = 631 N/mm², {row}",
        "material.kr_n_per_m2": f"K_rc = 99 N/mm², {row}",
        "material.ka_n_per_m2": f"K_ac = 273 N/mm², {row}",
        "material.edge_kte_n_per_m": f"K_te = 13 N/mm, {row}",
        "material.edge_kre_n_per_m": f"K_re = 10 N/mm, {row}",
        "material.edge_kae_n_per_m": f"K_ae = 2.8 N/mm, {row}",
        "drilling.kc1_n_per_m2": f"k_c1 = 800 N/mm², {kienzle}",
        "drilling.mc": f"m_c = 0.25, {kienzle}",
    }
    return MaterialPreset("Al 6082-T6 (carbide, dry)", values, sources,
                          _schema_material("tool.chip_load_max_m").default, _HARVEY_AL,
                          _schema_material("tool.cutting_speed_max_m_per_s").default,
                          _HARVEY_AL_SPEED)


def _al7075_t6() -> MaterialPreset:
    """The default material: the schema's own defaults and their sources."""
    return MaterialPreset(
        "Al 7075-T6 (carbide, dry; the default)",
        {k: _schema_material(k).default for k in MATERIAL_PRESET_KEYS},
        {k: _schema_material(k).doc for k in MATERIAL_PRESET_KEYS},
        _schema_material("tool.chip_load_max_m").default, _HARVEY_AL,
        _schema_material("tool.cutting_speed_max_m_per_s").default, _HARVEY_AL_SPEED)


#: Budak, Altintas & Armarego, "Prediction of milling force coefficients from orthogonal
#: cutting data", ASME J. Manuf. Sci. Eng. 118:216 (1996): the orthogonal cutting database of
#: Ti6Al4V (rake α in degrees, h in mm): shear stress τ_s = 613 MPa, friction angle
#: β_a = 19.1 + 0.29 α°, chip ratio r_c = (1.755 − 0.028 α) h^(0.331 − 0.0082 α), edge forces
#: 24 N/mm (tangential) and 43 N/mm (feed). The paper itself was not read here: these are
#: its numbers as two public force models reproduce them, alike: a C# ball-end model whose
#: ocm_Ti/ccm_Ti hold them "only for the titanium alloy", crediting Lee & Altintas,
#: "Prediction of ball-end milling forces from orthogonal cutting data", Int. J. Mach. Tools
#: Manuf. 36 (1996) (a titanium alloy workpiece), and github.com/OsmanAks22/
#: cnc-reverse-digital-twin, matlab/MillingSimulation.m (a Sabancı University project, which
#: does not name the material), both on the end mill of Altintas' worked example: 30° helix,
#: 12° rake.
_BUDAK_1996 = ("Budak, Altintas & Armarego, ASME J. Manuf. Sci. Eng. 118:216 (1996), Ti6Al4V "
               "orthogonal database (τ_s 613 MPa, β_a = 19.1 + 0.29 α°, r_c = (1.755 − 0.028 α)"
               "h^(0.331 − 0.0082 α)) as reproduced in github.com/OsmanAks22/"
               "cnc-reverse-digital-twin matlab/MillingSimulation.m")
#: The end mill and chip the database is turned into eq. (12)'s constants at: Altintas' 30°
#: helix and 12° rake, and h = 20 µm, the 0.003 D start feed ISCAR gives Ti alloys on Ø6 mm
#: (18 µm) rounded up to the thinnest chip the checks use; over ISCAR's 12–24 µm K_T spans
#: 1751–1639 N/mm² (+5.3 %, −1.5 %).
_TI_CHIP = ("oblique transformation (φ_n = φ_c, β_n = β_a, chip flow η_c = i) at i = 30°, "
            "α_n = 12°, h = 20 µm")


def _ti6al4v() -> MaterialPreset:
    values = {"material.kt_n_per_m2": 1663e6, "material.kr_n_per_m2": 317e6,
              "material.ka_n_per_m2": 518e6, "material.edge_kte_n_per_m": 24e3,
              "material.edge_kre_n_per_m": 43e3, "material.edge_kae_n_per_m": 0.0,
              "drilling.kc1_n_per_m2": 2110e6, "drilling.mc": 0.22}
    kienzle = f"{_ISCAR_2017}, group 37 'titanium alloys, alpha+beta alloys, cured'"
    sources = {
        "material.kt_n_per_m2": f"K_tc = 1663 N/mm², {_BUDAK_1996}, {_TI_CHIP}",
        "material.kr_n_per_m2": f"K_rc = 317 N/mm², {_BUDAK_1996}, {_TI_CHIP}",
        "material.ka_n_per_m2": f"K_ac = 518 N/mm², {_BUDAK_1996}, {_TI_CHIP}",
        "material.edge_kte_n_per_m": f"K_te = 24 N/mm (tangential edge force), {_BUDAK_1996}",
        "material.edge_kre_n_per_m": f"K_re = 43 N/mm (feed edge force), {_BUDAK_1996}",
        "material.edge_kae_n_per_m": f"K_ae = 0: an orthogonal test has no axial edge force, "
                                     f"and the reproductions of {_BUDAK_1996} take 0",
        "drilling.kc1_n_per_m2": f"k_c1 = 2110 N/mm², {kienzle}",
        "drilling.mc": f"m_c = 0.22, {kienzle}",
    }
    return MaterialPreset(
        "Ti6Al4V (orthogonal database of Budak, Altintas & Armarego 1996; 30° helix, "
        "12° rake)", values, sources, 0.004 * _TOOL_D,
        f"f_z = 0.002–0.004 D (12–24 µm on Ø6 mm), group 37 Ti alpha+beta alloys, "
        f"{_ISCAR_2022_ENDMILLS}", 90.0 / 60.0,
        f"V_c = 60–90 m/min, group 37 Ti alpha+beta alloys, {_ISCAR_2022_ENDMILLS}")


#: The chips at which a set's milling and drilling coefficients must agree: a Ø6 mm end mill's
#: feed per tooth on a mini mill, 20–50 µm.
SANITY_CHIPS_M = (20e-6, 50e-6)
#: How far the two specific cutting forces may lie apart at those chips. Eq. (12)'s
#: K_T + K_Te/h and Kienzle's k_c1 (h/1 mm)^-m_c are two fits of one tangential force per
#: chip area; the sourced presets lie at 0.53–1.01 of Kienzle's, the 6061-T6 row left out
#: (docs/cutting.md) at 0.23–0.29: a factor of two keeps the first and refuses the second.
SANITY_FACTOR = 2.0


def specific_cutting_forces(values: Mapping[str, float], h_m: float) -> tuple[float, float]:
    """The tangential force per chip area (N/m²) at chip ``h_m`` of a preset's ``values``: of
    the milling coefficients, K_T + K_Te/h, and of Kienzle's pair, k_c1 (h/1 mm)^-m_c."""
    milling = values["material.kt_n_per_m2"] + values["material.edge_kte_n_per_m"] / h_m
    kienzle = values["drilling.kc1_n_per_m2"] * (h_m / 1e-3) ** -values["drilling.mc"]
    return milling, kienzle


def material_inconsistencies(values: Mapping[str, float]) -> list[str]:
    """Why a set of preset values (``section.key`` -> SI, over :data:`MATERIAL_PRESET_KEYS`)
    is not one material, one message a fault; ``[]`` for a set that passes.

    A set is refused where K_T + K_Te/h and Kienzle's k_c differ by more than
    :data:`SANITY_FACTOR` at a chip of :data:`SANITY_CHIPS_M` (the milling coefficients and
    the drilling pair would cut two different materials), where K_R is not between 0 and K_T
    (a sharp carbide edge pushes off less than it cuts: 0.16–0.60 K_T in every carbide row of
    the table the presets come from), where K_T or k_c1 is not positive, or where the
    tangential or radial edge coefficient is negative (the edge rubs against the cut). The
    axial pair is not checked: its sign follows the helix and the rake. Every preset passes
    it (tests/test_material_presets.py)."""
    out = []
    for key in ("material.kt_n_per_m2", "drilling.kc1_n_per_m2"):
        if not values[key] > 0:
            out.append(f"{key}: {values[key] * 1e-6:g} N/mm² is not positive")
    for key in ("material.edge_kte_n_per_m", "material.edge_kre_n_per_m"):
        if values[key] < 0:
            out.append(f"{key}: {values[key] * 1e-3:g} N/mm is negative")
    if out:
        return out
    kt, kr = values["material.kt_n_per_m2"], values["material.kr_n_per_m2"]
    if not 0 < kr < kt:
        out.append(f"material.kr_n_per_m2: K_R = {kr * 1e-6:g} N/mm² is not between 0 and "
                   f"K_T = {kt * 1e-6:g} N/mm²")
    for h in SANITY_CHIPS_M:
        milling, kienzle = specific_cutting_forces(values, h)
        ratio = milling / kienzle
        if not 1 / SANITY_FACTOR <= ratio <= SANITY_FACTOR:
            out.append(
                f"material.kt_n_per_m2: K_T + K_Te/h = {milling * 1e-6:.0f} N/mm² at h = "
                f"{h * 1e6:g} µm is {ratio:.2f} of Kienzle's k_c = {kienzle * 1e-6:.0f} N/mm² "
                f"(drilling.kc1_n_per_m2, drilling.mc), outside {1 / SANITY_FACTOR:g}–"
                f"{SANITY_FACTOR:g}: the milling and the drilling coefficients are not of one "
                "material")
    return out


#: The work materials by name (``material: NAME``, ``--material NAME``). Only materials whose
#: every coefficient was found in a source, and whose set passes
#: :func:`material_inconsistencies`, are here (docs/cutting.md, "Work materials", lists those
#: whose Kienzle values alone were found, steel and brass, and the search for the rest).
MATERIAL_PRESETS: dict[str, MaterialPreset] = {
    "al7075-t6": _al7075_t6(),
    "al6082-t6": _al6082_t6(),
    "ti6al4v": _ti6al4v(),
}

#: The material of the default machine.
DEFAULT_MATERIAL = "al7075-t6"


def material_preset(name: Any) -> MaterialPreset:
    """The preset ``name``; anything else is a :class:`ConfigError` on ``material`` that
    lists the names."""
    if not isinstance(name, str) or name not in MATERIAL_PRESETS:
        hint = _did_you_mean(name, list(MATERIAL_PRESETS)) if isinstance(name, str) else ""
        raise ConfigError("material", f"unknown material preset {name!r}{hint}; choose one of "
                          f"{', '.join(MATERIAL_PRESETS)} (in a machine file the "
                          "coefficients may be given instead: material.kt_n_per_m2, ...)")
    return MATERIAL_PRESETS[name]


def _material_match(cfg: Mapping[str, Any]) -> tuple[str | None, list[str]]:
    """The preset a configuration's material is (``(name, [])``), or the one it shares the
    most milling coefficients with (four of the six at least) and the preset keys it changed;
    ``(None, [])`` where none is that close."""
    best: tuple[str | None, list[str]] = (None, [])
    best_kept = 0
    for name, p in MATERIAL_PRESETS.items():
        changed = [k for k, v in p.values.items()
                   if cfg[k.split(".")[0]][k.split(".")[1]] != v]
        if not changed:
            return name, []
        kept = sum(1 for k in p.values if k.startswith("material.") and k not in changed)
        # A preset with a key or two changed, not a material that shares one number with it.
        if kept > best_kept and kept >= 4:
            best, best_kept = (name, changed), kept
    return best


def material_name(cfg: Mapping[str, Any]) -> str:
    """Which material a configuration cuts: the preset whose every value it holds; else the
    preset that shares the most milling coefficients with it and the keys changed
    (``al6082-t6 (material.kt_n_per_m2 changed)``), where it keeps four of the six at least;
    ``custom`` otherwise."""
    name, changed = _material_match(cfg)
    if name is None:
        return "custom"
    return name + (f" ({', '.join(changed)} changed)" if changed else "")


def _material_section(part: Any, base: dict[str, Any] | None) -> tuple[Any, MaterialPreset | None]:
    """``material:`` as given, its shorthands resolved: ``material: NAME`` or ``material:
    {preset: NAME, key: value, ...}`` is the preset's section (``process_damping_n_per_m``
    from the base, else its default: a preset does not set it) with the keys given over it."""
    if isinstance(part, str):
        part = {"preset": part}
    if not isinstance(part, Mapping):
        raise ConfigError("material", f"must be a preset name ({', '.join(MATERIAL_PRESETS)}) "
                          f"or a mapping of coefficients, got {part!r}")
    if "preset" not in part:
        return part, None
    preset = material_preset(part["preset"])
    section: dict[str, Any] = {
        "process_damping_n_per_m": (base["material"]["process_damping_n_per_m"] if base
                                    else MACHINE_SCHEMA["material"]["process_damping_n_per_m"]
                                    .default)}
    section.update({k.split(".")[1]: v for k, v in preset.values.items()
                    if k.startswith("material.")})
    section.update({k: v for k, v in part.items() if k != "preset"})
    return section, preset


def _material_chip_load(tool: Mapping[str, Any], preset: MaterialPreset) -> float:
    """``preset``'s largest feed per tooth on ``tool`` (a ``tool`` section): its Ø6 mm value
    ∝ the tool's diameter (as minimill.cutters scales it to a table's tools), exactly the
    Ø6 mm value on the default tool."""
    return preset.chip_load_max_ref_m * (float(tool["diameter_m"]) / _TOOL_D)


def material_chip_load_max_m(cfg: Mapping[str, Any]) -> float:
    """The largest feed per tooth of configuration ``cfg``'s material on its tool, m: the
    material's Ø6 mm reference (``chip_load_max_ref_m``) ∝ ``tool.diameter_m``. The material
    is the preset ``cfg`` cuts (:func:`material_name`, a preset with a key changed included);
    coefficients of no preset's take the default material's (76 µm on Ø6 mm: the reference
    of an aluminium, which is what such a file gave before it named none). This is
    ``tool.chip_load_max_m`` wherever the machine file does not set it itself."""
    name = _material_match(cfg)[0] or DEFAULT_MATERIAL
    return _material_chip_load(cfg["tool"], MATERIAL_PRESETS[name])


def material_cutting_speed_m_per_s(cfg: Mapping[str, Any]) -> float:
    """The highest cutting speed of configuration ``cfg``'s material, m/s: its preset's
    (:func:`material_name`'s match; coefficients of no preset's take the default material's,
    the schema's 7.62 m/s), whatever the diameter. This is ``tool.cutting_speed_max_m_per_s``
    wherever the machine's sources do not set it themselves."""
    name = _material_match(cfg)[0] or DEFAULT_MATERIAL
    return MATERIAL_PRESETS[name].cutting_speed_max_m_per_s


def _follows_by_value(path: str, cfg: Mapping[str, Any]) -> bool:
    """Whether configuration ``cfg``'s value at ``path`` (one of :data:`FOLLOWERS`) is the one
    its *own* tool and material give it (``FOLLOWERS[path](cfg)``), read from its value: only
    for a bare configuration, whose sources are not known (``Machine(cfg)`` of a
    ``to_dict()`` handed over without its record). Another material's number is not its own:
    a titanium configuration at the aluminium's 7.62 m/s (what
    :meth:`Machine.cutting_speed_warning` is for) is judged set, so it stands and is warned
    of. Judged on the machine before a change (a new material's follower is then derived
    from the old material's, which it equalled). A machine read from its files or changed
    by key path knows which keys were set (:attr:`Machine.given`); a file that sets exactly
    its material's value is indistinguishable from one that left it unset here."""
    now = float(cfg["tool"][path.split(".")[1]])
    return math.isclose(now, FOLLOWERS[path](cfg), rel_tol=1e-9)


def preset_changes(preset: MaterialPreset,
                   cfg: Mapping[str, Any] | None = None) -> dict[str, float]:
    """The values that make a configuration cut ``preset``: its milling coefficients and
    drilling pair (``preset.values``). The tool's chip load and cutting speed are not among
    them: :meth:`Machine.with_values` derives them from the new material wherever the
    machine's sources do not set them (aluminium feeds and speeds must not pass unwarned in
    titanium; a value the machine set itself stays, :data:`FOLLOWERS`). ``cfg`` is ignored:
    the changes no longer depend on the configuration, and the parameter stays so that a
    caller of the documented ``preset_changes(preset, cfg)`` keeps working."""
    return dict(preset.values)


def preset_notes(preset: MaterialPreset | None, cfg: Mapping[str, Any]) -> dict[str, str]:
    """The sources to print beside a configuration's values that are ``preset``'s: its
    ``sources``, and its chip load's where the tool has it and it is not the schema's own
    default (whose reason already says it)."""
    if preset is None:
        return {}
    notes = dict(preset.sources)
    now = float(cfg["tool"]["chip_load_max_m"])
    if (math.isclose(now, _material_chip_load(cfg["tool"], preset), rel_tol=1e-9)
            and now != _schema_material("tool.chip_load_max_m").default):
        notes["tool.chip_load_max_m"] = f"{preset.title}: {preset.chip_load_source}"
    speed = float(cfg["tool"].get("cutting_speed_max_m_per_s", 0.0))
    if (math.isclose(speed, preset.cutting_speed_max_m_per_s, rel_tol=1e-9)
            and speed != _schema_material("tool.cutting_speed_max_m_per_s").default):
        notes["tool.cutting_speed_max_m_per_s"] = f"{preset.title}: {preset.cutting_speed_source}"
    return notes


def _by_material(out: dict[str, Any], own_tool: Any, base: Mapping[str, Any] | None,
                 base_given: frozenset[str] | None) -> None:
    """The :data:`FOLLOWERS` by the one rule: where the file does not set one itself, its
    material's (``tool.chip_load_max_m``: the reference ∝ D, :func:`material_chip_load_max_m`:
    a Ø10 mm tool in the default 7075 gets 76 × 10/6 = 127 µm, as ``--material al7075-t6``
    gives it; ``tool.cutting_speed_max_m_per_s``: the preset's speed); a value the file sets
    (a key of ``own_tool``) stands, whatever it is, and so does one a base machine
    (``extends:``) or its own bases set; one none of them set follows this file's tool and
    material. ``base_given``: the keys the base's sources set (``None``: not known, read
    from the base's value, :func:`_follows_by_value`)."""
    for path, follow in FOLLOWERS.items():
        if isinstance(own_tool, Mapping) and path.split(".")[1] in own_tool:
            continue
        if base is not None and (path in base_given if base_given is not None
                                 else not _follows_by_value(path, base)):
            continue
        out["tool"][path.split(".")[1]] = follow(out)


#: The key paths of the tool's largest chip load and highest cutting speed, the keys that
#: follow others (the tool's diameter and the material) wherever no source of the machine
#: sets them.
CHIP_LOAD = "tool.chip_load_max_m"
CUTTING_SPEED = "tool.cutting_speed_max_m_per_s"
#: Each such key → what it follows to: its value where no source sets it.
FOLLOWERS: dict[str, Callable[[Mapping[str, Any]], float]] = {
    CHIP_LOAD: material_chip_load_max_m, CUTTING_SPEED: material_cutting_speed_m_per_s}
#: What each such key follows, as the written file's comment says it.
_FOLLOWS_WHAT = {CHIP_LOAD: "the tool and material", CUTTING_SPEED: "the material"}


def _given_paths(given: Any, prefix: str = "") -> frozenset[str]:
    """The key paths a machine file's mapping sets itself, sections and keys alike:
    ``tool`` and ``tool.chip_load_max_m`` for ``tool: {chip_load_max_m: ..}``."""
    if not isinstance(given, Mapping):
        return frozenset()
    out: set[str] = set()
    for key, value in given.items():
        path = f"{prefix}{key}"
        out.add(path)
        if isinstance(value, Mapping):
            out |= _given_paths(value, f"{path}.")
    return frozenset(out)


def _apply_preset_extras(out: dict[str, Any], given: Mapping[str, Any],
                         preset: MaterialPreset) -> None:
    """The preset's keys outside ``material`` (drilling's Kienzle pair), where the file does
    not give them itself (a base machine's own pair is replaced: it is the material named
    that is cut). Its chip load and speed are :func:`_by_material`'s, as every material's."""
    for path, value in preset_changes(preset).items():
        section, key = path.split(".")
        if section == "material":
            continue
        own = given.get(section)
        if not (isinstance(own, Mapping) and key in own):
            out[section][key] = value


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------


class ConfigError(ValueError):
    """A configuration value is wrong. ``path`` is the key path (``axes.x.motor.kp``)."""

    def __init__(self, path: str, message: str, source: str | None = None) -> None:
        self.path = path
        self.source = source
        self.message = message
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{path}: {message}" if path else f"{where}{message}")


# --------------------------------------------------------------------------
# Building, validating, dumping
# --------------------------------------------------------------------------


def _defaults() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for section, params in MACHINE_SCHEMA.items():
        out[section] = {k: p.default_for(None) for k, p in params.items()}
    out["tools"] = {}
    out["axes"] = {
        a: {s: {k: p.default_for(a) for k, p in ps.items()} for s, ps in AXIS_SCHEMA.items()}
        for a in AXES
    }
    return out


def _seed_drive(d: dict[str, Any]) -> dict[str, Any]:
    """The seed's drive (`_seed_drive_keys`) with the tuned PID gains of the schema: the
    default machine as it was before its drive was commissioned (docs/tuning.md, "The
    PID")."""
    for a in AXES:
        for path, value in _seed_drive_keys(a).items():
            section, key = path.split(".")
            d["axes"][a][section][key] = value
    return d


def _paper(d: dict[str, Any]) -> dict[str, Any]:
    """The seed's machine: its drive (`_seed_drive_keys`: the PID law, viscous-only friction, a
    rigid nut, the 1024-line encoder, trapezoids) and its controller: Kp = 140 V/m,
    Ki = 9 V/(m·s), Kd = 10 V·s/m, no feed-forward."""
    _seed_drive(d)
    for a in AXES:
        c = d["axes"][a]["controller"]
        c.update(kp=140.0, ki=9.0, kd=10.0, kvff=0.0, kaff=0.0, derivative_filter_hz=0.0)
    # The seed models no tool mode (its eq. 14 is the drive's stiffness): a rigid tool.
    return _rigid(d)


def _flexible(d: dict[str, Any]) -> dict[str, Any]:
    """The default machine with its tool's bending mode on X and Y (chatter): since session 7
    the default itself; kept as a name for machine files that say ``extends: flexible``."""
    for a in ("x", "y"):
        d["axes"][a]["compliance"]["model"] = "modal"
    return d


def _rigid(d: dict[str, Any]) -> dict[str, Any]:
    """The default machine with a rigid tool (``compliance.model: none`` on X and Y): the
    drives' own figures without the tool's deflection; chatter is not assessed."""
    for a in ("x", "y"):
        d["axes"][a]["compliance"]["model"] = "none"
    return d


PRESETS: dict[str, Callable[[], dict[str, Any]]] = {
    "default": _defaults,
    "paper": lambda: _paper(_defaults()),
    # The default machine before its drive was commissioned, and before its tool carried
    # its mode (both came later): the seed's drive, the tuned PID, a rigid tool.
    "pid": lambda: _rigid(_seed_drive(_defaults())),
    "flexible": lambda: _flexible(_defaults()),
    "rigid": lambda: _rigid(_defaults()),
}


def _copy_plain(value: Any) -> Any:
    """A deep copy of plain configuration data (dicts, lists and tuples of numbers,
    strings, booleans and None) — what ``copy.deepcopy`` gives, without its memo and
    dispatch (≈ 10× faster on a machine); anything else goes to ``copy.deepcopy``."""
    if isinstance(value, dict):
        return {k: _copy_plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy_plain(v) for v in value]
    if value is None or isinstance(value, (str, int, float)):  # bool is an int
        return value
    if isinstance(value, tuple):
        return tuple(_copy_plain(v) for v in value)
    return copy.deepcopy(value)


def _did_you_mean(key: str, options: list[str]) -> str:
    import difflib  # only on an error: not at import time

    close = difflib.get_close_matches(key, options, n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _kind_path(path: str) -> str:
    """The ``CORE_KEYS`` path of a key path (axis keys are listed under ``axes.x``,
    tool table keys under ``tools.*``)."""
    parts = path.split(".")
    if len(parts) > 2 and parts[0] == "axes":
        parts[1] = "x"
    if len(parts) > 2 and parts[0] == "tools":
        parts[1] = "*"
    return ".".join(parts)


def _coerce(path: str, value: Any) -> Any:
    """Check the type of one leaf (as the core reads it) and return it normalised:
    YAML's numbers-as-strings read as numbers, whole floats as ints where an integer
    is wanted. Non-finite numbers are refused here (a file never means them); value
    ranges are the core's, checked by :func:`validate` for the whole file at once."""
    kind, choices = CORE_KEYS[_kind_path(path)]
    if kind == "table":
        rows = value if isinstance(value, (list, tuple)) else None
        if rows is None or not all(isinstance(r, (list, tuple)) and len(r) == 2 for r in rows):
            raise ConfigError(path, f"must be a list of [position, value] rows, got {value!r}")
        return [[_coerce_number(f"{path}.{i}.{j}", x) for j, x in enumerate(r)]
                for i, r in enumerate(rows)]
    if kind in ("str", "choice"):
        if not isinstance(value, str):
            raise ConfigError(path, f"must be a string, got {value!r}")
        if choices and value not in choices:
            raise ConfigError(path, f"must be one of {', '.join(choices)}, got {value!r}")
    elif kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(path, f"must be true or false, got {value!r}")
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(path, f"must be an integer, got {value!r}")
    else:
        value = _coerce_number(path, value)
    return value


def _coerce_number(path: str, value: Any) -> float:
    """A finite number as a float (see :func:`_coerce`)."""
    if isinstance(value, str):
        # PyYAML (YAML 1.1) reads 1e-6 without a dot as a string; accept it.
        try:
            value = float(value)
        except ValueError:
            raise ConfigError(path, f"must be a number, got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(path, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(path, f"must be finite, got {value!r}")
    return value


def _merge_section(
    path: str, given: Any, schema: dict[str, Param], base: dict[str, Any] | None
) -> dict[str, Any]:
    if not isinstance(given, Mapping):
        raise ConfigError(path, f"must be a mapping, got {given!r}")
    for key in given:
        if key not in schema:
            raise ConfigError(f"{path}.{key}", "unknown key" + _did_you_mean(str(key), list(schema)))
    out: dict[str, Any] = {}
    for key, p in schema.items():
        if p.optional and given.get(key) is None and (key in given or base is None):
            out[key] = None  # left out or null: not given (the core reads it as absent)
        elif key in given:
            out[key] = _coerce(f"{path}.{key}", given[key])
        elif base is not None:
            out[key] = base[key]
        else:
            raise ConfigError(f"{path}.{key}", f"missing key ({p.unit or 'value'}: {p.doc})")
    return out


def _tool_number(key: Any) -> str:
    """A ``tools:`` key as the core reads it: the tool number as a string (``1`` or ``"1"``)."""
    if isinstance(key, bool) or not isinstance(key, (int, str)) or not str(key).isdigit() \
            or int(key) < 1:
        raise ConfigError(f"tools.{key}", "a tool number must be a whole number >= 1 (T1, T2, ...)")
    return str(int(key))


def _merge_tools(given: Any, base: dict[str, Any] | None) -> dict[str, Any]:
    """``tools:``: entries by tool number; given entries replace the base's of that number.
    Within an entry, keys with a default may be left out."""
    if given is None:
        given = {}
    if not isinstance(given, Mapping):
        raise ConfigError("tools", f"must be a mapping of tool numbers to tools, got {given!r}")
    out = copy.deepcopy(base) if base else {}
    for key, entry in given.items():
        number = _tool_number(key)
        path = f"tools.{number}"
        if not isinstance(entry, Mapping):
            raise ConfigError(path, f"must be a mapping (diameter_m, teeth, ...), got {entry!r}")
        filled = {k: p.default for k, p in TOOL_ENTRY_SCHEMA.items()
                  if p.default is not None and k not in entry}
        out[number] = _merge_section(path, {**entry, **filled}, TOOL_ENTRY_SCHEMA, None)
    return dict(sorted(out.items(), key=lambda item: int(item[0])))


#: Said with every section a whole machine file lacks: most files mean to change a few keys.
_WHOLE_FILE_HINT = ("missing section (a machine file without `extends:` is a whole machine; "
                    "start it with `extends: default` to give only what it changes)")


#: Axis keys added after complete machine files were written (``config --default`` of an
#: earlier version, a run folder's ``machine.yaml``): absent from a complete file, they take
#: their default instead of being "missing" (section, key).
AXIS_KEYS_ADDED_LATER = (("limits", "ferror_m"), ("limits", "min_ferror_m"),
                         ("motor", "rated_current_a"))


def _with_added_later(given: Mapping[str, Any]) -> Mapping[str, Any]:
    """``given`` with the :data:`AXIS_KEYS_ADDED_LATER` it lacks set to their defaults."""
    axes = given.get("axes")
    if not isinstance(axes, Mapping):
        return given
    out = dict(given)
    out["axes"] = dict(axes)
    for a, axis in axes.items():
        if a not in AXES or not isinstance(axis, Mapping):
            continue
        for section, key in AXIS_KEYS_ADDED_LATER:
            part = axis.get(section)
            if isinstance(part, Mapping) and key not in part:
                out["axes"][a] = {**out["axes"][a],
                                  section: {**part, key: AXIS_SCHEMA[section][key].default_for(a)}}
                axis = out["axes"][a]
    return out


def _every_axis(axes_given: Mapping[str, Any]) -> dict[str, Any]:
    """``axes: {"*": {...}, x: {...}}``: the ``*`` entry's sections and keys for every axis,
    what an axis gives itself over them (a mill with one motor type on all three axes)."""
    star = axes_given["*"]
    if not isinstance(star, Mapping):
        raise ConfigError("axes.*", f"must be a mapping of sections, got {star!r}")
    # Names are checked here, so that a typo under `*` is named there, not on axis x.
    for section, part in star.items():
        if section not in AXIS_SCHEMA:
            raise ConfigError(f"axes.*.{section}", "unknown key"
                              + _did_you_mean(str(section), list(AXIS_SCHEMA)))
        for key in part if isinstance(part, Mapping) else ():
            if key not in AXIS_SCHEMA[section]:
                raise ConfigError(f"axes.*.{section}.{key}", "unknown key"
                                  + _did_you_mean(str(key), list(AXIS_SCHEMA[section])))
    out: dict[str, Any] = {}
    for a in AXES:
        own = axes_given.get(a, {})
        if not isinstance(own, Mapping):
            raise ConfigError(f"axes.{a}", f"must be a mapping of sections, got {own!r}")
        merged: dict[str, Any] = {}
        for section in [*star, *(k for k in own if k not in star)]:
            s_star, s_own = star.get(section), own.get(section)
            if isinstance(s_star, Mapping) and isinstance(s_own, Mapping):
                merged[section] = {**s_star, **s_own}
            else:
                merged[section] = s_own if section in own else s_star
        out[a] = merged
    out.update({k: v for k, v in axes_given.items() if k not in AXES and k != "*"})
    return out


def validate(given: Mapping[str, Any], base: dict[str, Any] | None = None,
             base_given: frozenset[str] | None = None) -> dict[str, Any]:
    """Validate a configuration mapping; with ``base``, missing keys come from it
    (``base_given``: the key paths the base's own sources set, ``Machine``'s record; None
    when not known).

    Returns a new, complete, normalised configuration dict.
    """
    if not isinstance(given, Mapping):
        raise ConfigError("", f"a machine file must be a mapping of sections, got {given!r}")
    if isinstance(given.get("axes"), Mapping) and "*" in given["axes"]:
        # First: the keys added later are filled per axis after `*` has given its own.
        starred = _starred_keys(given["axes"])
        given = {**given, "axes": _every_axis(given["axes"])}
        try:
            return _validate(given, base, base_given)
        except ConfigError as e:
            raise _as_starred(e, starred) from None
    return _validate(given, base, base_given)


def _starred_keys(axes_given: Mapping[str, Any]) -> set[str]:
    """``axes.x.motor.resistance_ohm`` for every key an axis takes from ``axes.*`` (not one
    it gives itself): where the file wrote it."""
    star = axes_given["*"]
    out = set()
    for section, part in (star.items() if isinstance(star, Mapping) else ()):
        for key in part if isinstance(part, Mapping) else ():
            for a in AXES:
                own = axes_given.get(a)
                own_part = own.get(section) if isinstance(own, Mapping) else None
                if not (isinstance(own_part, Mapping) and key in own_part):
                    out.add(f"axes.{a}.{section}.{key}")
    return out


def _as_starred(e: ConfigError, starred: set[str]) -> ConfigError:
    """``e`` named where the file wrote the value: a bad value given under ``axes.*`` is
    ``axes.*.screw.lead_m``, not the first axis's ``axes.x.screw.lead_m``, which the file
    does not have (the message's own mentions of the path too: ``unchecked:`` takes the
    ``*`` path)."""
    if e.path not in starred:
        return e
    star = "axes.*." + e.path.split(".", 2)[2]
    return ConfigError(star, e.message.replace(e.path, star), e.source)


def _validate(given: Mapping[str, Any], base: dict[str, Any] | None,
              base_given: frozenset[str] | None = None) -> dict[str, Any]:
    """:func:`validate` once ``axes.*`` is spread over the axes."""
    own_tool = given.get("tool")
    if base is None:
        given = _with_added_later(given)
        if isinstance(own_tool, Mapping):
            # A whole file may leave the chip load and the speed out (`to_yaml` does where
            # they follow the material): the schema's values hold the place, the material's
            # replace them below (_by_material).
            given = {**given, "tool": {**{p.split(".")[1]: _schema_material(p).default
                                          for p in FOLLOWERS}, **own_tool}}
    top = [*MACHINE_SCHEMA, "tools", "axes", "unchecked"]
    for key in given:
        if key not in top:
            raise ConfigError(str(key), "unknown key" + _did_you_mean(str(key), top))
    out: dict[str, Any] = {}
    preset = None
    for section, params in MACHINE_SCHEMA.items():
        if section in given:
            part = given[section]
            if section == "stock" and part == "from_program":
                part = {"from_program": True}  # the shorthand `stock: from_program`
            if section == "material":  # `material: NAME`, `material: {preset: NAME, ...}`
                part, preset = _material_section(part, base)
            out[section] = _merge_section(section, part, params,
                                          base[section] if base else None)
        elif base is not None:
            out[section] = copy.deepcopy(base[section])
        else:
            raise ConfigError(section, _WHOLE_FILE_HINT)
    if preset is not None:
        _apply_preset_extras(out, given, preset)
    _by_material(out, own_tool, base, base_given)
    out["tools"] = _merge_tools(given.get("tools"), base["tools"] if base else None)
    axes_given = given.get("axes")
    if axes_given is None:
        if base is None:
            raise ConfigError("axes", _WHOLE_FILE_HINT)
        axes_given = {}
    if not isinstance(axes_given, Mapping):
        raise ConfigError("axes", f"must be a mapping of x, y, z, got {axes_given!r}")
    for a in axes_given:
        if a not in AXES:
            raise ConfigError(f"axes.{a}", "unknown axis" + _did_you_mean(str(a), list(AXES)))
    out["axes"] = {}
    for a in AXES:
        if a not in axes_given and base is None:
            raise ConfigError(f"axes.{a}", _WHOLE_FILE_HINT.replace("section", "axis", 1))
        ag = axes_given.get(a, {})
        if not isinstance(ag, Mapping):
            raise ConfigError(f"axes.{a}", f"must be a mapping of sections, got {ag!r}")
        for s in ag:
            if s not in AXIS_SCHEMA:
                raise ConfigError(f"axes.{a}.{s}",
                                  "unknown key" + _did_you_mean(str(s), list(AXIS_SCHEMA)))
        axis_out: dict[str, Any] = {}
        for s, ps in AXIS_SCHEMA.items():
            b = base["axes"][a][s] if base else None
            if s in ag:
                axis_out[s] = _merge_section(f"axes.{a}.{s}", ag[s], ps, b)
            elif b is not None:
                axis_out[s] = copy.deepcopy(b)
            else:
                raise ConfigError(f"axes.{a}.{s}", _WHOLE_FILE_HINT)
        out["axes"][a] = axis_out
    from minimill.plausible import unchecked_keys

    given_unchecked = given.get("unchecked", base.get("unchecked") if base else None)
    if given_unchecked:
        out["unchecked"] = unchecked_keys(given_unchecked)
    _check_core({k: v for k, v in out.items() if k != "unchecked"})
    _check_cross(out)
    return out


def _check_core(cfg: dict[str, Any]) -> None:
    """The core's validator (``MachineParams::validate``): the range of every value."""
    try:
        _core.schema.validate(cfg)
    except ValueError as e:
        path, _, message = str(e).partition(": ")
        raise ConfigError(path, message) from None


def _check_cross(cfg: dict[str, Any]) -> None:
    """Checks that involve more than one key, and the physical range of the values a
    unit slip puts out of it (:mod:`minimill.plausible`)."""
    from minimill.plausible import check as out_of_range

    bad = out_of_range(cfg, cfg.get("unchecked", ()))
    if bad is not None:
        raise ConfigError(*bad)
    for a in AXES:
        sled = cfg["axes"][a]["sled"]
        lo, hi, home = sled["min_limit_m"], sled["max_limit_m"], sled["home_m"]
        if not hi > lo:
            raise ConfigError(f"axes.{a}.sled.max_limit_m",
                              f"must be > axes.{a}.sled.min_limit_m = {lo}, got {hi}")
        if not lo <= home <= hi:
            raise ConfigError(f"axes.{a}.sled.home_m",
                              f"must lie inside the limits [{lo}, {hi}] m, got {home}")
    stock = cfg["stock"]
    for a in AXES:
        if not stock[f"{a}_max_m"] > stock[f"{a}_min_m"]:
            raise ConfigError(f"stock.{a}_max_m", f"must be > stock.{a}_min_m = "
                              f"{stock[f'{a}_min_m']}, got {stock[f'{a}_max_m']}")
    tool = cfg["tool"]
    # An end mill is held by its shank, never on its flutes: the flutes stand wholly out
    # of the collet. A longer flute would put the cutting edge inside the collet and the
    # exposed shank (stick-out less flutes, cutters.py) below zero.
    if tool["flute_length_m"] > tool["stick_out_m"]:
        raise ConfigError("tool.flute_length_m",
                          f"must be <= tool.stick_out_m = {tool['stick_out_m']} m (an end mill "
                          f"is held by its shank, not its flutes), got {tool['flute_length_m']}")
    # The engagement (entry and exit angles, the chip) is read from the height-map cells
    # under the tool. Fewer than four across its diameter resolve no angle at all: the
    # radial immersion is then an artefact of the grid. A cell in mm typed as m is the
    # usual cause (0.05 mm is 5e-05 m).
    smallest = min([tool["diameter_m"]] + [float(e["diameter_m"])
                                           for e in (cfg.get("tools") or {}).values()])
    if stock["cell_m"] > smallest / 4:
        raise ConfigError("stock.cell_m",
                          f"must be <= a quarter of the smallest tool's diameter, "
                          f"{smallest / 4:g} m (fewer cells across the tool resolve no "
                          f"engagement angle; 0.05 mm is 5e-05 m), got {stock['cell_m']}")


def _fmt(v: Any) -> str:
    if isinstance(v, (list, tuple)):  # a table: YAML flow style, rows of numbers
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, str):
        return v
    if v is None:  # an optional key not given (Param.optional)
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    text = repr(float(v))
    # YAML 1.1 (PyYAML) reads "1e-06" as a string: the mantissa needs a dot.
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text if ("." in text or "inf" in text or "nan" in text) else text + ".0"


def _dump_section(lines: list[str], indent: str, values: dict[str, Any],
                  schema: dict[str, Param], prefix: str = "",
                  notes: Mapping[str, str] | None = None,
                  derived: Collection[str] = ()) -> None:
    width = max(len(k) for k in schema) + 2
    for key, p in schema.items():
        unit = f"[{p.unit}] " if p.unit else ""
        doc = (notes or {}).get(f"{prefix}{key}", p.doc)
        if f"{prefix}{key}" in derived:
            # Left unset, it follows the others (the chip load: the material ∝ D; the speed:
            # the material); a value written here would be read as the file's own and stand.
            lines.append(f"{indent}# {(key + ':').ljust(width)} {_fmt(values[key]):<12} # "
                         f"{unit}(not set, so it follows {_FOLLOWS_WHAT[prefix + key]}; a "
                         f"value given here stands) {doc}")
            continue
        lines.append(f"{indent}{(key + ':').ljust(width)} {_fmt(values[key]):<12} # {unit}{doc}")


def dump_yaml(cfg: dict[str, Any], header: str | None = None,
              notes: Mapping[str, str] | None = None, derived: Collection[str] = ()) -> str:
    """Commented YAML of a complete configuration (unit and reason on every value).

    ``notes``: key path → the comment to print instead of the schema's reason, for values
    that no longer come from it (``minimill tune``'s gains: the default's derivation beside
    a tuned number would mislead whoever reads the file as documentation). ``derived``: key
    paths written as comments (those of :data:`FOLLOWERS` no source set: read back, they
    are derived again)."""
    lines: list[str] = []
    if header:
        lines += [f"# {h}" if h else "#" for h in header.splitlines()]
    # A preset's values carry its sources, not the schema's (the default material's) reasons;
    # a value changed from it, that it is the file's own.
    match, changed = _material_match(cfg)
    preset = MATERIAL_PRESETS[match] if match else None
    own = {k: "this machine's own value, not the preset's" for k in changed}
    notes = {**preset_notes(preset, cfg), **own, **(notes or {})}
    for section, schema in MACHINE_SCHEMA.items():
        if section == "material":
            lines.append(f"material:  # {material_name(cfg)}"
                         + (f": {preset.title}" if preset else "")
                         + " (material: NAME takes a preset: "
                         + ", ".join(MATERIAL_PRESETS) + ")")
        else:
            lines.append(f"{section}:")
        _dump_section(lines, "  ", cfg[section], schema, f"{section}.", notes, derived)
    tools = cfg.get("tools") or {}
    lines.append("tools:" if tools else "tools: {}  # tool table by number: "
                 "{1: {diameter_m: .., teeth: .., flute_length_m: ..}} (--tool-table replaces it)")
    for number, entry in tools.items():
        lines.append(f"  {number}:")
        _dump_section(lines, "    ", entry, TOOL_ENTRY_SCHEMA)
    if cfg.get("unchecked"):
        lines.append(f"unchecked: [{', '.join(cfg['unchecked'])}]  # values deliberately "
                     "outside a mini mill's physical range (minimill.plausible)")
    lines.append("axes:")
    for a in AXES:
        lines.append(f"  {a}:")
        for s, ps in AXIS_SCHEMA.items():
            lines.append(f"    {s}:")
            _dump_section(lines, "      ", cfg["axes"][a][s], ps, f"axes.{a}.{s}.", notes)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# The Machine
# --------------------------------------------------------------------------


def read_yaml(path: str | os.PathLike[str]) -> Any:
    """The data of a YAML file; unreadable, non-UTF-8, invalid (with line and column)
    or empty files are a :class:`ConfigError` naming the file."""
    import yaml  # loads on first use, so that importing minimill stays cheap

    src = os.fspath(path)
    try:
        with open(src, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as e:
        raise ConfigError("", f"cannot read the file: {e.strerror}", src) from None
    except UnicodeDecodeError:
        raise ConfigError("", "not a UTF-8 text file", src) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError("", f"{where}invalid YAML: {problem}", src) from None
    if data is None:
        raise ConfigError("", "the file is empty", src)
    return data


class Machine:
    """A validated machine description (all values SI).

    Build one with :meth:`default`, :meth:`preset`, :meth:`from_yaml` or
    :meth:`from_dict`; read the values with :meth:`to_dict` /
    :meth:`axis_dict`; derive variants with :meth:`with_values`.

    ``given``: the key paths its sources set themselves (the machine file, the files it
    extends, the changes of :meth:`with_values`; a preset sets none it derives), so that
    a value that follows others where it is not set (:data:`FOLLOWERS`: the chip load, the
    cutting speed) is told from one set to the same number. ``None`` for a bare
    configuration (``Machine(cfg)``), whose sources are not known: whether those follow is
    then read from their values (equal to what the configuration's own tool and material
    give: follows), and a :meth:`with_values` copy of it starts its record from that reading.
    (A sweep hands its workers the record with the configuration,
    :class:`minimill.sweep.SweepSpec`'s ``given``.)
    """

    __slots__ = ("_cfg", "_given", "name")

    def __init__(self, cfg: dict[str, Any], name: str = "custom",
                 given: frozenset[str] | None = None) -> None:
        self._cfg = cfg
        self.name = name
        self._given = given

    def _sets(self, path: str) -> bool:
        """Whether a source of this machine set ``path`` (one of :data:`FOLLOWERS`) itself."""
        if self._given is None:
            return not _follows_by_value(path, self._cfg)
        return path in self._given

    # -- construction ------------------------------------------------------
    @classmethod
    def default(cls) -> Machine:
        """The machine a user gets: the seed's motors, a tuned controller."""
        return cls(_defaults(), "default", frozenset())

    @classmethod
    def preset(cls, name: str) -> Machine:
        """A named machine: ``default`` (the commissioned cascade), ``paper`` (the seed's
        machine: Kp=140, Ki=9, Kd=10) or ``pid`` (the seed's drive with the tuned PID, the
        default before commissioning)."""
        if name not in PRESETS:
            raise ConfigError("preset", f"unknown preset {name!r}" + _did_you_mean(name, list(PRESETS))
                              + f"; choose one of {', '.join(PRESETS)}")
        return cls(PRESETS[name](), name, frozenset())

    @classmethod
    def from_dict(cls, given: Mapping[str, Any], source: str | None = None,
                  _chain: tuple[str, ...] = ()) -> Machine:
        """Validate a mapping (as read from YAML). ``extends: NAME`` (a preset) or
        ``extends: FILE.yaml`` (another machine file, relative to ``source``'s folder)
        makes it partial: it lists only what it changes."""
        try:
            data = dict(given) if isinstance(given, Mapping) else given
            base = None
            base_given: frozenset[str] = frozenset()
            name = "custom"
            if isinstance(data, dict) and "extends" in data:
                parent = data.pop("extends")
                if isinstance(parent, str) and parent.endswith((".yaml", ".yml")):
                    base_machine = cls._parent_file(parent, source, _chain)
                    stem = os.path.splitext(os.path.basename(parent))[0]
                    base, name = base_machine._cfg, f"{stem}+changes"
                    base_given = base_machine._given or frozenset()
                elif not isinstance(parent, str) or parent not in PRESETS:
                    raise ConfigError("extends", f"must be one of {', '.join(PRESETS)} or a "
                                      f"machine file (.yaml), got {parent!r}")
                else:
                    base = PRESETS[parent]()
                    name = f"{parent}+changes"
            return cls(validate(data, base, base_given), name, base_given | _given_paths(data))
        except ConfigError as e:
            if source and not e.source:
                raise ConfigError(e.path, e.message, source) from None
            raise

    @classmethod
    def _parent_file(cls, parent: str, source: str | None, chain: tuple[str, ...]) -> Machine:
        """The machine file ``extends:`` names, read relative to the extending file."""
        folder = os.path.dirname(source) if source else os.getcwd()
        path = os.path.normpath(os.path.join(folder, os.path.expanduser(parent)))
        full = (*chain, os.path.normpath(source) if source else "<mapping>")
        if path in full:
            raise ConfigError("extends", "the machine files extend each other in a loop: "
                              + " -> ".join((*full, path)))
        if len(full) > 8:
            raise ConfigError("extends", "more than 8 machine files extend each other")
        if not os.path.isfile(path):
            stem = os.path.splitext(os.path.basename(parent))[0]
            hint = f" (the preset is `extends: {stem}`)" if stem in PRESETS else ""
            raise ConfigError("extends", f"no machine file {path}{hint}")
        return cls.from_dict(read_yaml(path), source=path, _chain=full)

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> Machine:
        """Read and validate a machine file."""
        src = os.fspath(path)
        return cls.from_dict(read_yaml(src), source=src)

    def with_values(self, changes: Mapping[str, Any]) -> Machine:
        """A copy with some values changed, by key path: ``{"axes.x.controller.kp": 3e4}``.

        ``axes.*.key`` changes the key on every axis; ``material: NAME`` cuts that preset as
        :meth:`with_material` does (:meth:`_material_named`). A section and a key inside it
        changed together: the key is set over the new section, whatever their order.
        """
        changes = self._material_named(changes)
        cfg = _copy_plain(self._cfg)
        # Shallower paths first (stable otherwise): a whole section changed (a swept
        # ``material``, spelt out as its preset's section) must not replace a key of it
        # changed beside it (``material.kt_n_per_m2``), whichever order the changes list them in.
        for path, value in sorted(changes.items(), key=lambda kv: kv[0].count(".")):
            if path == "unchecked":  # the list of keys whose physical range is not checked
                cfg["unchecked"] = value
                continue
            parts = path.split(".")
            targets = [parts]
            if len(parts) > 1 and parts[0] == "axes" and parts[1] == "*":
                targets = [["axes", a, *parts[2:]] for a in AXES]
            for t in targets:
                node: Any = cfg
                for i, p in enumerate(t[:-1]):
                    if not isinstance(node, dict) or p not in node:
                        where = ".".join(t[: i + 1])
                        opts = list(node) if isinstance(node, dict) else []
                        raise ConfigError(where, "unknown key" + _did_you_mean(p, opts))
                    node = node[p]
                if not isinstance(node, dict) or t[-1] not in node:
                    opts = list(node) if isinstance(node, dict) else []
                    raise ConfigError(".".join(t), "unknown key" + _did_you_mean(t[-1], opts))
                node[t[-1]] = value
        out = validate(cfg)
        # The chip load and the speed follow the tool and material they were derived from
        # (_by_material): a new diameter or material keeps them theirs, where neither the
        # changes nor the machine's sources set them (``cfg`` is the whole machine: validate
        # takes it as given).
        followed = False
        for path, follow in FOLLOWERS.items():
            key = path.split(".")[1]
            if path not in changes and not self._sets(path):
                value = follow(out)
                if not math.isclose(value, out["tool"][key], rel_tol=1e-12):
                    out["tool"][key], followed = value, True
        if followed:
            out = validate(out)
        # A bare machine's record starts as what its values said (the followers judged set
        # on it, before the change): seeded with the changes alone, a follower the values had
        # judged set would count as unset from here on (and follow the next material).
        seed = self._given if self._given is not None else frozenset(
            p for p in FOLLOWERS if self._sets(p))
        return Machine(out, self.name + "+changes", seed | frozenset(changes))

    def _material_named(self, changes: Mapping[str, Any]) -> Mapping[str, Any]:
        """``changes`` with a ``material`` that names a preset (``"ti6al4v"``, ``{preset:
        ti6al4v, ...}``, a sweep's material) spelt out as the file's ``material:`` is: the
        preset's section over this machine's process damping, and its drilling pair where the
        changes do not give one, so that a material swept cuts what ``--material`` cuts."""
        part = changes.get("material")
        if not (isinstance(part, str) or (isinstance(part, Mapping) and "preset" in part)):
            return changes
        section, preset = _material_section(part, self._cfg)
        assert preset is not None
        extras = {k: v for k, v in preset_changes(preset).items() if not k.startswith("material.")}
        return {**extras, **changes, "material": section}

    def with_material(self, name: str) -> Machine:
        """A copy cutting the work material ``name`` (:data:`MATERIAL_PRESETS`): every key of
        the preset (the milling coefficients and Kienzle's drilling pair) set, this machine's
        own drilling pair included (it is the material asked for that is cut), under this
        machine's name (``--material``, as ``--stock-from-program``, is the job's). The tool's
        largest chip load and highest cutting speed become the material's where no source of
        the machine set them, and stay where one did, even to the number a material gives
        (:meth:`with_values`)."""
        changed = self.with_values(preset_changes(material_preset(name)))
        changed.name = self.name
        return changed

    @property
    def given(self) -> frozenset[str] | None:
        """The key paths this machine's sources set themselves (its record; ``None`` for a
        bare configuration): what a copy of its configuration needs beside ``to_dict()`` to
        be judged as this machine is (``Machine(cfg, name, given)``)."""
        return self._given

    @property
    def material(self) -> str:
        """The work material's name (:func:`material_name`): a preset's, or ``custom``."""
        return material_name(self._cfg)

    def chip_load_warning(self) -> str | None:
        """A warning where a source set ``tool.chip_load_max_m`` to exactly another
        material's reference on this tool (a machine file written by an earlier
        ``config --default``, which wrote the default's 76 µm as a value, then cut in
        titanium): the set value stands (:meth:`with_values`), and the job's chip-load
        warnings judge the cut by it, so say so and what follows instead. None where no
        source set it, or it is this material's, or no preset's."""
        tool = self._cfg["tool"]
        now, own = float(tool["chip_load_max_m"]), material_chip_load_max_m(self._cfg)
        name = self._set_to_another_material(CHIP_LOAD, now, own,
                                             lambda p: _material_chip_load(tool, p))
        if name is None:
            return None
        return (f"tool.chip_load_max_m is {now * 1e6:.3g} µm, set by the machine's "
                f"file: {name}'s reference for this tool, but the job cuts "
                f"{self.material}, whose reference is {own * 1e6:.3g} µm; the set value "
                "stands and the chip-load warnings judge the cut by it (remove the key "
                "from the machine file to follow the material)")

    def cutting_speed_warning(self) -> str | None:
        """As :meth:`chip_load_warning`, for ``tool.cutting_speed_max_m_per_s``: a speed a
        source set to exactly another material's (an earlier ``config --default`` wrote the
        aluminium's 457 m/min as a value; cut in titanium, whose 90 m/min it then no longer
        became) is warned of, with both speeds and the fix."""
        now = float(self._cfg["tool"]["cutting_speed_max_m_per_s"])
        own = material_cutting_speed_m_per_s(self._cfg)
        name = self._set_to_another_material(CUTTING_SPEED, now, own,
                                             lambda p: p.cutting_speed_max_m_per_s)
        if name is None:
            return None
        return (f"tool.cutting_speed_max_m_per_s is {now * 60:.0f} m/min, set by the "
                f"machine's file: {name}'s, but the job cuts {self.material}, whose "
                f"highest is {own * 60:.0f} m/min; the set value stands and the "
                "cutting-speed warnings judge the cut by it (remove the key from the "
                "machine file to follow the material)")

    def _set_to_another_material(self, path: str, now: float, own: float,
                                 of_preset: Callable[[MaterialPreset], float]) -> str | None:
        """The preset whose value ``of_preset`` gives the follower ``path`` its value ``now``,
        where a source set it and it is not this material's ``own``; else None (the two
        warnings above)."""
        if not self._sets(path) or math.isclose(now, own, rel_tol=1e-9):
            return None
        return next((name for name, preset in MATERIAL_PRESETS.items()
                     if math.isclose(now, of_preset(preset), rel_tol=1e-9)), None)

    def with_designed_gains(self, axes: str = "xyz") -> Machine:
        """A copy whose controller gains on ``axes`` follow their own plant: the default
        machine's design rule (:func:`design_gains`: current pole, velocity crossover,
        feed-forwards) applied to each axis's motor, screw, coupling and sled at this
        machine's servo rate. A PID axis keeps its gains, and its feed-forwards ``kvff``,
        ``kaff`` follow the plant only where they are not zero. The default's gains were designed for its own motor; kept
        with another motor's R and L the current loop can be unstable (a 0.25 Ω, 0.35 mH
        motor puts its pole at |z| = 5.9)."""
        changes: dict[str, Any] = {}
        for a in axes:
            if a not in AXES:
                raise ValueError(f"axes: each must be one of x, y, z, got {a!r}")
            ad = self.axis_dict(a)
            gains = design_gains(ad, a, self.servo_rate_hz)
            if ad["controller"]["type"] == "pid":
                # The PID's own gains are tuned (`minimill tune`), not designed by the rule;
                # its physics feed-forwards follow the plant where the file uses them (a
                # zero, as the seed's PID has, is a choice the file keeps).
                gains = {k: gains[k] for k in ("kvff", "kaff") if ad["controller"][k] != 0.0}
            for key, value in gains.items():
                changes[f"axes.{a}.controller.{key}"] = value
        designed = self.with_values(changes)
        return Machine(designed._cfg, f"{self.name}+designed", designed._given)

    # -- access ------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The complete configuration as plain Python data (a copy)."""
        return _copy_plain(self._cfg)

    def section(self, name: str) -> Any:
        """One top-level section (``"servo"``, ``"tool"``, ...) as plain Python data (a
        copy): ``to_dict()[name]`` without copying the rest of the machine (a job reads a
        dozen sections a value or two at a time; the whole copy is ≈ 360 nodes)."""
        return _copy_plain(self._cfg[name])

    def axis_dict(self, axis: str) -> dict[str, Any]:
        """One axis's sections (motor, coupling, ...), as the core's binding takes them."""
        if axis not in AXES:
            raise ValueError(f"axis must be one of x, y, z, got {axis!r}")
        return _copy_plain(self._cfg["axes"][axis])

    def _axis(self, axis: str) -> dict[str, Any]:
        """One axis's sections as stored, not a copy: for the package's own readers, which
        only read them (a job read an axis 31 times, each :meth:`axis_dict` a copy of ≈ 100
        nodes). A machine's configuration never changes once built (:meth:`with_values`
        copies it), so what they read is the machine's."""
        return self._cfg["axes"][axis]

    @property
    def servo_rate_hz(self) -> float:
        return float(self._cfg["servo"]["rate_hz"])

    @property
    def recording_rate_hz(self) -> float:
        return float(self._cfg["recording"]["rate_hz"])

    @property
    def seed(self) -> int:
        return int(self._cfg["simulation"]["seed"])

    @property
    def default_units(self) -> str:
        """``gcode.default_units``: ``"mm"`` or ``"inch"``."""
        return str(self._cfg["gcode"]["default_units"])

    @property
    def tools(self) -> dict[int, Tool]:
        """``tools:``, the machine file's tool table, as the interpreter takes it (mm)."""
        return {int(n): Tool(int(n), length_mm=e["length_m"] * 1e3,
                             diameter_mm=e["diameter_m"] * 1e3, teeth=int(e["teeth"]),
                             flute_length_mm=e["flute_length_m"] * 1e3,
                             corner_radius_mm=e["corner_radius_m"] * 1e3,
                             stick_out_mm=(None if e.get("stick_out_m") is None
                                           else e["stick_out_m"] * 1e3))
                for n, e in self._cfg["tools"].items()}

    def stored_position_mm(self, code: str) -> tuple[float, float, float]:
        """G28's or G30's stored position (``code`` "g28"/"g30"), mm machine coordinates."""
        g = self._cfg["gcode"]
        return (g[f"{code}_x_m"] * 1e3, g[f"{code}_y_m"] * 1e3, g[f"{code}_z_m"] * 1e3)

    @property
    def work_offset_mm(self) -> tuple[float, float, float]:
        w = self._cfg["work_offset_m"]
        return (w["x"] * 1e3, w["y"] * 1e3, w["z"] * 1e3)

    @property
    def home_mm(self) -> tuple[float, float, float]:
        """Where every job starts: each axis's ``sled.home_m``, mm machine coordinates."""
        h = [self._cfg["axes"][a]["sled"]["home_m"] * 1e3 for a in AXES]
        return (h[0], h[1], h[2])

    def to_yaml(self, notes: Mapping[str, str] | None = None) -> str:
        """Commented YAML that :meth:`from_yaml` reads back to an equal machine; ``notes``
        (key path → comment) replace the schema's reasons where a value has another source.
        A chip load or cutting speed no source set (:data:`FOLLOWERS`) is written as a
        comment, so that the file read back (a run folder's ``machine.yaml``, ``config
        --default`` edited) still follows its tool and material, and one set is written as a
        value, which then stands."""
        return dump_yaml(self._cfg, header=f"minimill machine ({self.name}). SI units; "
                         "each value: [unit] and where it comes from.", notes=notes,
                         derived=tuple(p for p in FOLLOWERS if not self._sets(p)))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Machine) and self._cfg == other._cfg

    def __hash__(self) -> int:  # pragma: no cover - machines are mutable-free but unhashable dicts
        import yaml

        return hash(yaml.safe_dump(self._cfg, sort_keys=True))

    def __repr__(self) -> str:
        return f"Machine(name={self.name!r})"
