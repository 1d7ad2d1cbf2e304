"""Linear analysis of one axis: state space, frequency responses, margins, modes.

The matrices come from the Rust core (``minimill._core.linear_model``, built
by ``plant.rs``); this module evaluates them on the imaginary axis / unit
circle. SI units; frequencies in Hz.

State space (continuous, ``ẋ = A x + B u``, ``y = C x + D u``):

- states ``[i, θm, ωm, θs, ωs]`` (A, rad, rad/s, rad, rad/s), plus the sled
  ``[xs, vs]`` (m, m/s) with ``axial.model: elastic`` (eq. 14 between nut and
  sled), plus ``[q, q̇]`` (m, m/s) of the tool-side mode with
  ``compliance.model: modal``; dry friction and backlash are left out (the
  drive slipping, the nut in contact);
- inputs ``[V, Ft]``: voltage (V) and external sled force (N, opposing +motion);
- outputs ``[x_s, x_m, i, v_s, x_t]``: sled position (m), motor-encoder
  position ``r θm`` (m), current (A), sled velocity (m/s), tool point
  ``x_s + q`` (m); ``r = lead/2π``.

Loop with the discrete controller at ``Ts = 1/servo_rate``:

- plant seen by the controller: the exact ZOH map ``P_d(z) = C_fb (zI − Φ)⁻¹ Γ_V``
  (the voltage computed at tick k is held over [t_k, t_k+1]; the ZOH is the
  loop's only sample delay, about half a tick of phase lag);
- controller ``C(z) = N(z⁻¹)/[(1 − z⁻¹)(1 − β z⁻¹)]`` (PID with the D-term
  low-pass, ``β = e^{−2π f_c Ts}``), from the core;
- loop gain ``L = C P_d``; tracking ``T = P_s (C + F)/(1 + C P_d)`` from the
  reference to the sled, with the feed-forward ``F(jω) = kvff jω − kaff ω²``
  of an exactly differentiated reference; following error ``E = 1 − T``.

With ``controller.type: cascade`` (cascade.rs) the controller is three loops
in z, from the same ZOH maps ``P_y`` (V → encoder) and ``P_i`` (V → current,
read at the tick):

- speed estimate ``F = β/(1 − (1 − β) z⁻¹) · (1 − z⁻¹)/Ts``,
  velocity PI ``Cv = kv + kiv Ts/(1 − z⁻¹)``, current PI
  ``Ci = kpi + kii Ts/(1 − z⁻¹)`` (the integrators add the present error);
- loops, each broken at its own input with the outer loops open and the inner
  ones closed: current ``L_i = Ci P_i``; velocity
  ``L_v = Cv F P_y Ci/(1 + Ci P_i)``; position
  ``L_p = kp P_y Ci Cv/(1 + Ci P_i + Ci Cv F P_y)``; and the actuator loop (all
  closed, broken at V) ``L = Ci [Cv (kp + F) P_y + P_i]``, the one
  :meth:`AxisModel.loop` returns;
- tracking ``T = P_s Ci [Cv (kp + vff jω) − aff ω²]/(1 + L)``.

Margins follow python-control's ``stability_margins`` for the phase margin
(``180° + ∠L`` where ``|L| = 1``, the smallest in magnitude). The gain margin
is the factor by which the gain may *rise*: the smallest ``1/|L| > 1`` where
``L`` crosses the negative real axis (python-control's single figure is the
crossing closest to 1 in log scale, which on a conditionally stable loop can
be one where the gain may only *drop*, a negative dB figure on a stable loop);
the drop margin is reported beside it (``gain_reduction_margin``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from minimill import _core
from minimill.config import AXES, Machine
from minimill.results import Result, panels, plain

if TYPE_CHECKING:
    from matplotlib.figure import Figure

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]

OUTPUTS = ("position", "position_motor", "current", "velocity", "tool_position")
INPUTS = ("voltage", "force")


def _check_axis(axis: str) -> str:
    if axis not in AXES:
        raise ValueError(f"axis: must be one of 'x', 'y', 'z', got {axis!r}")
    return axis


def linear_model(machine: Machine, axis: str) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(A, B, C, D)`` of the axis plant, as ``control.ss(A, B, C, D)`` takes them.

    See the module doc for the state, input and output order.
    """
    m = AxisModel.of(machine, axis)
    return m.a, m.b, m.c, m.d


@dataclass(frozen=True)
class AxisModel:
    """Continuous plant, its ZOH map at the servo rate and the discrete PID of one axis."""

    axis: str
    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray
    states: tuple[str, ...]
    feedback_output: int
    ts: float
    phi: FloatArray
    gamma: FloatArray
    pid_num: tuple[float, float, float]
    pid_den: tuple[float, float, float]
    kvff: float
    kaff: float
    params: dict[str, Any] = field(repr=False)
    law: str = "pid"
    #: cascade gains (law == "cascade"): kp_pos, vff, aff, kv, kiv, beta, kpi, kii
    cascade: dict[str, float] = field(default_factory=dict, repr=False)

    @classmethod
    def of(cls, machine: Machine, axis: str) -> AxisModel:
        _check_axis(axis)
        ad = machine.axis_dict(axis)
        kind = str(ad["controller"].get("type", "pid"))
        rate = machine.servo_rate_hz
        k = ad["controller"]
        cascade: dict[str, float] = {}
        if kind == "cascade":
            fv = float(k["speed_filter_hz"])
            cascade = {g: float(k[g]) for g in ("kp_pos", "vff", "aff", "kv", "kiv", "kpi", "kii")}
            cascade["beta"] = 1.0 - math.exp(-2 * math.pi * fv / rate) if fv > 0 else 1.0
        lm = _core.linear_model(ad, axis_name=axis)
        phi, gamma = _core.zoh_model(ad, rate, axis_name=axis)
        num, den = _core.pid_transfer(ad, rate, axis_name=axis)
        return cls(
            axis=axis, a=np.asarray(lm["a"]), b=np.asarray(lm["b"]), c=np.asarray(lm["c"]),
            d=np.asarray(lm["d"]), states=tuple(lm["states"]),
            feedback_output=int(lm["feedback_output"]), ts=1.0 / rate,
            phi=np.asarray(phi), gamma=np.asarray(gamma),
            pid_num=(num[0], num[1], num[2]), pid_den=(den[0], den[1], den[2]),
            kvff=float(ad["controller"]["kvff"]), kaff=float(ad["controller"]["kaff"]),
            params=ad, law=kind, cascade=cascade,
        )

    # -- frequency responses ------------------------------------------------
    def plant(self, freqs_hz: FloatArray, output: str = "position", input: str = "voltage") -> ComplexArray:
        """Continuous ``C_o (jωI − A)⁻¹ B_i + D_oi`` at ``freqs_hz``."""
        o, i = OUTPUTS.index(output), INPUTS.index(input)
        s = 2j * math.pi * np.asarray(freqs_hz, dtype=float)
        return _resolvent(self.a, self.b[:, i], self.c[o], s) + self.d[o, i]

    def plant_zoh(self, freqs_hz: FloatArray, output: str | None = None) -> ComplexArray:
        """ZOH map from the held voltage to ``output`` (default: the feedback)
        at the ticks, ``C_o (zI − Φ)⁻¹ Γ_V``, ``z = e^{jωTs}``."""
        o = self.feedback_output if output is None else OUTPUTS.index(output)
        z = np.exp(2j * math.pi * np.asarray(freqs_hz, dtype=float) * self.ts)
        return _resolvent(self.phi, self.gamma[:, 0], self.c[o], z)

    def controller(self, freqs_hz: FloatArray) -> ComplexArray:
        """The PID law ``C(e^{jωTs})`` (PID axes only)."""
        if self.law != "pid":
            raise ValueError(f"axes.{self.axis}.controller.type: {self.law!r} has no single "
                             "controller transfer function; see loops()")
        w: ComplexArray = np.exp(-2j * math.pi * np.asarray(freqs_hz, dtype=float) * self.ts)  # z⁻¹
        n, q = self.pid_num, self.pid_den
        return (n[0] + n[1] * w + n[2] * w * w) / (q[0] + q[1] * w + q[2] * w * w)

    def feedforward(self, freqs_hz: FloatArray) -> ComplexArray:
        """``kvff jω − kaff ω²``: the feed-forward of an exactly differentiated reference."""
        w = 2 * math.pi * np.asarray(freqs_hz, dtype=float)
        # complex128 spelled out: numpy's stubs widen a Python complex to complexfloating[Any, Any]
        return np.complex128(self.kvff * 1j) * w - self.kaff * w * w

    def _cascade_parts(self, freqs_hz: FloatArray) -> dict[str, ComplexArray]:
        """``F, Cv, Ci, P_y, P_i`` of the cascade at ``freqs_hz`` (module doc)."""
        k = self.cascade
        zi: ComplexArray = np.exp(-2j * math.pi * np.asarray(freqs_hz, dtype=float) * self.ts)
        integ = self.ts / (1.0 - zi)
        return {
            "F": k["beta"] / (1.0 - (1.0 - k["beta"]) * zi) * (1.0 - zi) / self.ts,
            "Cv": k["kv"] + k["kiv"] * integ,
            "Ci": k["kpi"] + k["kii"] * integ,
            "Py": self.plant_zoh(freqs_hz),
            "Pi": self.plant_zoh(freqs_hz, "current"),
        }

    def loops(self, freqs_hz: FloatArray) -> dict[str, ComplexArray]:
        """Every loop of the controller, each broken at its own input (module doc):
        ``position`` for the PID; ``current``, ``velocity``, ``position`` and
        ``actuator`` (all closed, broken at the voltage) for the cascade."""
        if self.law == "pid":
            return {"position": self.controller(freqs_hz) * self.plant_zoh(freqs_hz)}
        c = self._cascade_parts(freqs_hz)
        kp = self.cascade["kp_pos"]
        f, cv, ci, py, pi = c["F"], c["Cv"], c["Ci"], c["Py"], c["Pi"]
        return {
            "current": ci * pi,
            "velocity": cv * f * py * ci / (1.0 + ci * pi),
            "position": kp * py * ci * cv / (1.0 + ci * pi + ci * cv * f * py),
            "actuator": ci * (cv * (kp + f) * py + pi),
        }

    def loop(self, freqs_hz: FloatArray) -> ComplexArray:
        """Loop gain: ``L = C P_d`` (PID), the actuator loop (cascade)."""
        if self.law == "pid":
            return self.controller(freqs_hz) * self.plant_zoh(freqs_hz)
        return self.loops(freqs_hz)["actuator"]

    def tracking(self, freqs_hz: FloatArray, output: str = "position") -> ComplexArray:
        """Reference → ``output`` at the ticks: ``P_o (C + F)/(1 + L)`` (PID) or
        ``P_o Ci [Cv (kp + vff jω) − aff ω²]/(1 + L)`` (cascade)."""
        if self.law == "pid":
            c = self.controller(freqs_hz)
            return self.plant_zoh(freqs_hz, output) * (c + self.feedforward(freqs_hz)) / (
                1.0 + c * self.plant_zoh(freqs_hz))
        k = self.cascade
        p = self._cascade_parts(freqs_hz)
        w = 2 * math.pi * np.asarray(freqs_hz, dtype=float)
        drive = p["Ci"] * (p["Cv"] * (k["kp_pos"] + np.complex128(k["vff"] * 1j) * w) - k["aff"] * w * w)
        return self.plant_zoh(freqs_hz, output) * drive / (1.0 + self.loop(freqs_hz))

    # -- poles, modes, margins -------------------------------------------------
    def closed_loop_poles(self) -> ComplexArray:
        """Eigenvalues of the sampled loop (plant ZOH map + PID, saturation ignored).

        The PID runs in observer form ``u = n0 e + s1``, ``s1' = n1 e − q1 u + s2``,
        ``s2' = n2 e − q2 u`` with ``e = −C_fb x`` (regulation).
        """
        if self.law == "cascade":
            return self._cascade_poles()
        n, q = self.pid_num, self.pid_den
        cf = self.c[self.feedback_output]
        nx = self.phi.shape[0]
        g = self.gamma[:, 0]
        u_x = -n[0] * cf  # u = u_x·x + s1
        m = np.zeros((nx + 2, nx + 2))
        m[:nx, :nx] = self.phi + np.outer(g, u_x)
        m[:nx, nx] = g
        m[nx, :nx] = -n[1] * cf - q[1] * u_x
        m[nx, nx] = -q[1]
        m[nx, nx + 1] = 1.0
        m[nx + 1, :nx] = -n[2] * cf - q[2] * u_x
        m[nx + 1, nx] = -q[2]
        # eigvals gives a real array when every pole is real; the poles are complex128 always
        return np.linalg.eigvals(m).astype(np.complex128, copy=False)

    def unstable_loop(self) -> tuple[str, float] | None:
        """The innermost loop that is unstable with the others open, and its largest
        closed-loop pole magnitude ``|z|``; None when the whole loop is stable.

        The cascade's loops close from the inside: the current loop alone (``kv = kiv =
        kp_pos = 0``: ``i_ref = 0``), then the velocity loop around it (``kp_pos = 0``),
        then the position loop (:meth:`closed_loop_poles`). An open outer loop leaves its
        integrators at ``z = 1`` (the motor angle with the position loop open), so only
        ``|z| > 1 + 1e-6`` counts. The PID law has the one loop, ``position``.
        """
        def worst(poles: ComplexArray) -> float:
            return float(np.max(np.abs(poles))) if poles.size else 0.0

        if self.law == "cascade":
            k = self.cascade
            stages = (("current", {**k, "kv": 0.0, "kiv": 0.0, "kp_pos": 0.0}),
                      ("velocity", {**k, "kp_pos": 0.0}))
            for name, gains in stages:
                z = worst(AxisModel._cascade_poles(dataclasses.replace(self, cascade=gains)))
                if z > 1.0 + 1e-6:
                    return name, z
        z = worst(self.closed_loop_poles())
        return ("position", z) if z > 1.0 + 1e-6 else None

    def _cascade_poles(self) -> ComplexArray:
        """Eigenvalues of the sampled cascade loop (regulation, clamps ignored).

        State ``z_k = [x_k, y_{k−1}, v_{k−1}, Iv_{k−1}, Ii_{k−1}]``; per tick
        (cascade.rs): ``y = C_fb x``, ``i = C_i x``,
        ``v = (1 − β) v_{k−1} + β (y − y_{k−1})/Ts``, ``e_v = −kp y − v``,
        ``Iv = Iv_{k−1} + e_v Ts``, ``i_ref = kv e_v + kiv Iv``,
        ``e_i = i_ref − i``, ``Ii = Ii_{k−1} + e_i Ts``, ``V = kpi e_i + kii Ii``,
        ``x_{k+1} = Φ x + Γ V``: every quantity is a row vector on ``z_k``.
        """
        k, ts = self.cascade, self.ts
        nx = self.phi.shape[0]
        n = nx + 4
        cy = np.zeros(n)
        cy[:nx] = self.c[self.feedback_output]
        ci = np.zeros(n)
        ci[:nx] = self.c[OUTPUTS.index("current")]
        unit = np.eye(n)
        y_prev, v_prev, iv_prev, ii_prev = (unit[nx + j] for j in range(4))
        v = (1 - k["beta"]) * v_prev + k["beta"] * (cy - y_prev) / ts
        e_v = -k["kp_pos"] * cy - v
        iv = iv_prev + e_v * ts
        e_i = k["kv"] * e_v + k["kiv"] * iv - ci
        ii = ii_prev + e_i * ts
        volt = k["kpi"] * e_i + k["kii"] * ii
        m = np.zeros((n, n))
        m[:nx, :nx] = self.phi
        m[:nx] += np.outer(self.gamma[:, 0], volt)
        m[nx], m[nx + 1], m[nx + 2], m[nx + 3] = cy, v, iv, ii
        return np.linalg.eigvals(m).astype(np.complex128, copy=False)

    def loop_margins(self, f_lo: float = 1e-3) -> dict[str, Margins]:
        """Margins of every loop of :meth:`loops`; ``stable`` is the whole loop's."""
        stable = bool(np.all(np.abs(self.closed_loop_poles()) < 1.0))
        names = list(self.loops(np.array([1.0])))
        dense = self._near_modes()
        return {nm: _margins(lambda f, nm=nm: self.loops(f)[nm], 0.5 / self.ts, f_lo, stable, dense)
                for nm in names}

    def modes(self) -> list[Mode]:
        """Lightly damped oscillatory modes of the open-loop plant (complex pole pairs)."""
        lam, vec = np.linalg.eig(self.a)
        out: list[Mode] = []
        names = list(self.states)
        for k in np.flatnonzero(lam.imag > 1e-9):
            v = vec[:, k]
            wn = abs(lam[k])
            zeta = -lam[k].real / wn
            out.append(Mode(_classify(names, v, self.params), wn / (2 * math.pi), zeta))
        return sorted(out, key=lambda m: m.frequency_hz)

    def margins(self, f_lo: float = 1e-3) -> Margins:
        """Gain and phase margins of ``L`` (:meth:`loop`) between ``f_lo`` and the Nyquist frequency."""
        stable = bool(np.all(np.abs(self.closed_loop_poles()) < 1.0))
        return _margins(self.loop, 0.5 / self.ts, f_lo, stable, self._near_modes())

    def _near_modes(self) -> FloatArray:
        """Frequencies within ±10 % of every oscillatory plant pole, 0.01 % apart."""
        lam = np.linalg.eigvals(self.a)
        fm = np.abs(lam[lam.imag > 1e-9]) / (2 * math.pi)
        if fm.size == 0:
            return np.zeros(0)
        return np.concatenate([np.geomspace(0.9 * x, 1.1 * x, 2000) for x in fm])


def _margins(loop: Any, nyq: float, f_lo: float, stable: bool,
             dense: FloatArray | None = None) -> Margins:
    """Margins of the loop ``loop(f)`` on ``[f_lo, nyq)`` (module doc for the definitions).

    ``dense``: extra frequencies (around the plant's lightly damped modes, where a
    pole–zero pair can lift ``|L|`` above 1 over a band narrower than the log grid)."""
    f = np.geomspace(f_lo, nyq * (1 - 1e-9), 4000)
    if dense is not None:
        f = np.unique(np.concatenate([f, dense[(dense > f_lo) & (dense < nyq * (1 - 1e-9))]]))
    ll = loop(f)

    def at(x: float) -> complex:
        return complex(loop(np.array([x]))[0])

    gm, f_pc, gm_down = math.inf, math.nan, math.nan
    for k in np.flatnonzero(np.sign(ll.imag[:-1]) != np.sign(ll.imag[1:])):
        fk = _bisect(lambda x: at(x).imag, f[k], f[k + 1])
        lk = at(fk)
        if lk.real >= 0:
            continue
        g = 1.0 / abs(lk)
        if g > 1.0 and g < gm:
            gm, f_pc = g, fk
        elif g <= 1.0 and not g <= gm_down:
            gm_down = g
    pm, f_gc = math.inf, math.nan
    mag = np.abs(ll) - 1.0
    for k in np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:])):
        fk = _bisect(lambda x: abs(at(x)) - 1.0, f[k], f[k + 1])
        p = math.degrees(np.angle(at(fk))) % 360.0 - 180.0
        if abs(p) < abs(pm):
            pm, f_gc = p, fk
    return Margins(gm, f_pc, pm, f_gc, stable, gm_down)


@dataclass(frozen=True)
class Mode:
    """An oscillatory pole pair: what moves, its undamped frequency and damping ratio."""

    #: "coupling" (motor against screw), "axial" (sled against nut), "structure" (tool),
    #: "electromechanical" (the winding's inductance against the drive's inertia)
    name: str
    frequency_hz: float
    damping: float


@dataclass(frozen=True)
class Margins:
    """Stability margins of the sampled loop (python-control's definitions)."""

    gain_margin: float  # factor the gain may rise by (inf if no such crossing)
    phase_crossover_hz: float
    phase_margin_deg: float
    gain_crossover_hz: float
    stable: bool  # all closed-loop poles inside the unit circle
    #: factor (< 1) the gain may drop to on a conditionally stable loop (NaN if none)
    gain_reduction_margin: float = math.nan

    @property
    def gain_margin_db(self) -> float:
        return 20 * math.log10(self.gain_margin) if math.isfinite(self.gain_margin) else math.inf


def _classify(names: list[str], v: ComplexArray, params: dict[str, Any]) -> str:
    """Name a mode from its eigenvector: "axial" (eq. 14) or "structure" (the tool
    mode) where the nut–sled spring ``ka |xs − r θs|²`` or the tool mode
    ``k_f |q|²`` holds more potential energy than the coupling ``kc |θm − θs|²``;
    "electromechanical" where the winding's magnetic energy ``L |i|²`` outweighs every
    spring's (the whole drive swinging on its inductance, with no spring stretched: the
    pole pair of ``1/(τe τm s² + τm s + 1)`` when ``τe > τm/4``, at ``1/(2π√(τe τm))``; a
    large motor with a high inductance and a light load has it at tens of Hz);
    otherwise "coupling" where motor and screw swing against each other, else
    "structure"."""
    r = _core.design.derived(params)["screw_ratio_m_per_rad"]
    tm, ts = v[names.index("theta_m")], v[names.index("theta_s")]
    energy = {"coupling": params["coupling"]["stiffness_nm_per_rad"] * abs(tm - ts) ** 2}
    if "x_sled" in names:
        energy["axial"] = params["axial"]["stiffness_n_per_m"] * abs(v[names.index("x_sled")] - r * ts) ** 2
    if "mode_q" in names:
        energy["structure"] = params["compliance"]["stiffness_n_per_m"] * abs(v[names.index("mode_q")]) ** 2
    if "current" in names:
        energy["electromechanical"] = (params["motor"]["inductance_h"]
                                       * abs(v[names.index("current")]) ** 2)
    best = max(energy, key=lambda k: energy[k])
    if best != "coupling":
        return best
    # Coupling mode: motor and screw swing against each other (opposite phase).
    return "coupling" if (tm * np.conj(ts)).real < 0 else "structure"


def _resolvent(a: FloatArray, b: FloatArray, c: FloatArray, s: ComplexArray) -> ComplexArray:
    """``c (sI − a)⁻¹ b`` for every ``s`` (one batched solve)."""
    n = a.shape[0]
    m = s[:, None, None] * np.eye(n)[None] - a[None]
    x = np.linalg.solve(m, np.broadcast_to(b.astype(complex), (len(s), n))[..., None])[..., 0]
    return x @ c


def _bisect(fn: Any, lo: float, hi: float, iters: int = 60) -> float:
    """Root of a sign-changing scalar function on ``[lo, hi]`` (geometric bisection)."""
    flo = fn(lo)
    for _ in range(iters):
        mid = math.sqrt(lo * hi)
        fm = fn(mid)
        if (fm < 0) == (flo < 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return math.sqrt(lo * hi)


def coupling_resonance_hz(machine: Machine, axis: str) -> float:
    """Closed form of the two-inertia mode, ``ω = √(kc (1/Jm + 1/Jl))``, ``Jl = Js + m r²``, Hz."""
    p = machine.axis_dict(_check_axis(axis))
    jm = p["motor"]["rotor_inertia_kg_m2"]
    jl = _core.design.derived(p, axis_name=axis)["reflected_inertia_kg_m2"] - jm
    kc = p["coupling"]["stiffness_nm_per_rad"]
    return math.sqrt(kc * (1 / jm + 1 / jl)) / (2 * math.pi)


# --------------------------------------------------------------------------
# The Bode analysis
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class BodeResult(Result):
    """Frequency responses and stability figures of one axis.

    ``plant_position`` / ``plant_motor`` are V → sled / motor-encoder position
    (m/V, continuous); ``loop`` is ``L`` and ``tracking`` the reference → sled
    response at the ticks (up to the Nyquist frequency; NaN above it).
    """

    axis: str
    freqs_hz: FloatArray
    plant_position: ComplexArray
    plant_motor: ComplexArray
    loop: ComplexArray
    tracking: ComplexArray
    margins: Margins
    modes: list[Mode]
    coupling_closed_form_hz: float
    servo_rate_hz: float
    feedback: str
    #: margins of every loop of the controller (AxisModel.loops)
    loop_margins: dict[str, Margins] = field(default_factory=dict)
    law: str = "pid"
    #: the innermost unstable loop and its largest closed-loop |z| (AxisModel.unstable_loop)
    unstable_loop: tuple[str, float] | None = None

    @property
    def info(self) -> dict[str, Any]:
        """Metrics as plain data (the ``--json`` report)."""
        m = self.margins

        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        coupling = [md for md in self.modes if md.name == "coupling"]
        structure = [md for md in self.modes if md.name == "structure"]
        axial = [md for md in self.modes if md.name == "axial"]
        return {
            "controller": self.law,
            "unstable_loop": (None if self.unstable_loop is None else
                              {"loop": self.unstable_loop[0], "pole_abs": self.unstable_loop[1]}),
            "loops": {name: {"phase_margin_deg": num(lm.phase_margin_deg),
                             "gain_crossover_hz": num(lm.gain_crossover_hz),
                             "gain_margin_db": num(lm.gain_margin_db),
                             "phase_crossover_hz": num(lm.phase_crossover_hz)}
                      for name, lm in self.loop_margins.items()},
            "axial_mode_hz": axial[0].frequency_hz if axial else None,
            "axial_mode_damping": axial[0].damping if axial else None,
            "axis": self.axis,
            "servo_rate_hz": self.servo_rate_hz,
            "feedback": self.feedback,
            "stable": m.stable,
            "gain_margin": num(m.gain_margin),
            "gain_margin_db": num(m.gain_margin_db),
            "phase_crossover_hz": num(m.phase_crossover_hz),
            "phase_margin_deg": num(m.phase_margin_deg),
            "gain_crossover_hz": num(m.gain_crossover_hz),
            "coupling_resonance_hz": coupling[0].frequency_hz if coupling else None,
            "coupling_resonance_closed_form_hz": self.coupling_closed_form_hz,
            "structural_mode_hz": structure[0].frequency_hz if structure else None,
            "modes": [{"name": md.name, "frequency_hz": md.frequency_hz, "damping": md.damping}
                      for md in self.modes],
            "tracking_bandwidth_hz": num(self.bandwidth_hz()),
        }

    def bandwidth_hz(self) -> float:
        """First frequency where ``|T|`` drops 3 dB below 1."""
        below = np.flatnonzero(np.abs(self.tracking) < 10 ** (-3 / 20))
        return float(self.freqs_hz[below[0]]) if below.size else math.nan

    def table(self) -> list[dict[str, float | None]]:
        """The responses as rows (magnitude and phase in degrees)."""
        rows: list[dict[str, float | None]] = []
        for k, f in enumerate(self.freqs_hz):
            row: dict[str, float | None] = {"freq_hz": float(f)}
            for name, h in (("plant_position", self.plant_position), ("plant_motor", self.plant_motor),
                            ("loop", self.loop), ("tracking", self.tracking)):
                ok = bool(np.isfinite(h[k]))
                row[f"{name}_mag"] = float(abs(h[k])) if ok else None
                row[f"{name}_deg"] = float(np.degrees(np.angle(h[k]))) if ok else None
            rows.append(row)
        return rows

    def to_dict(self) -> dict[str, Any]:
        """:attr:`info` and the responses (:meth:`table`) as plain data."""
        out = plain({**self.info, "response": self.table()})
        assert isinstance(out, dict)
        return out

    def plot(self, ax: Any = None, **kw: Any) -> Figure:
        """Bode plots: the plant (left) and the loop with its margins (right), into
        2 × 2 axes (row-major) or a new bare figure; returns the figure
        (``minimill.results``'s convention; ``kw`` to the response lines)."""
        fig, flat = panels(ax, 2, 2, figsize=(11, 6.5), sharex="col")
        ax = np.array(flat, dtype=object).reshape(2, 2)
        f = self.freqs_hz
        for h, label in ((self.plant_position, "V → sled"), (self.plant_motor, "V → motor encoder")):
            ax[0, 0].loglog(f, np.abs(h) * 1e6, label=label, **kw)
            ax[1, 0].semilogx(f, np.degrees(np.unwrap(np.angle(h))), label=label, **kw)
        for md in self.modes:
            for a in ax[:, 0]:
                a.axvline(md.frequency_hz, color="grey", ls=":", lw=0.8)
            ax[0, 0].annotate(f"{md.name} {md.frequency_hz:.0f} Hz", (md.frequency_hz, 1e-6),
                              rotation=90, fontsize=7, color="grey")
        ax[0, 0].set_ylabel("|P| (µm/V)")
        ax[1, 0].set_ylabel("phase (deg)")
        ax[0, 0].set_title(f"plant, axis {self.axis}")
        ok = np.isfinite(self.loop)
        loop_label = "loop L = C·P" if self.law == "pid" else "actuator loop L (all closed)"
        for h, label in ((self.loop, loop_label), (self.tracking, "tracking T")):
            ax[0, 1].loglog(f[ok], np.abs(h[ok]), label=label, **kw)
            ax[1, 1].semilogx(f[ok], np.degrees(np.unwrap(np.angle(h[ok]))), label=label, **kw)
        m = self.margins
        ax[0, 1].axhline(1.0, color="k", lw=0.6)
        ax[1, 1].axhline(-180.0, color="k", lw=0.6)
        if math.isfinite(m.gain_crossover_hz):
            ax[1, 1].axvline(m.gain_crossover_hz, color="tab:red", ls="--", lw=0.8)
        if math.isfinite(m.phase_crossover_hz):
            ax[0, 1].axvline(m.phase_crossover_hz, color="tab:purple", ls="--", lw=0.8)
        ax[0, 1].set_title(f"loop at {self.servo_rate_hz:g} Hz: PM {m.phase_margin_deg:.1f}° at "
                           f"{m.gain_crossover_hz:.1f} Hz, GM {m.gain_margin_db:.1f} dB")
        for a in ax.flat:
            a.grid(True, which="both", alpha=0.3)
            a.legend(fontsize=8)
        for a in ax[1]:
            a.set_xlabel("frequency (Hz)")
        return fig


def bode(machine: Machine, axis: str, freqs_hz: FloatArray | None = None) -> BodeResult:
    """Frequency responses, margins and modes of ``axis`` on ``machine``."""
    model = AxisModel.of(machine, axis)
    nyq = 0.5 / model.ts
    f = np.geomspace(0.5, 4 * nyq, 600) if freqs_hz is None else np.asarray(freqs_hz, dtype=float)
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("freqs_hz: must be a non-empty 1-D array of positive frequencies")
    below = f < nyq
    disc = np.full(f.shape, np.nan, dtype=complex)
    loop, track = disc.copy(), disc.copy()
    loop[below] = model.loop(f[below])
    track[below] = model.tracking(f[below])
    mount = "motor" if model.feedback_output == 1 else "sled"
    return BodeResult(
        axis=axis, freqs_hz=f,
        plant_position=model.plant(f, "position"), plant_motor=model.plant(f, "position_motor"),
        loop=loop, tracking=track, margins=model.margins(), modes=model.modes(),
        coupling_closed_form_hz=coupling_resonance_hz(machine, axis),
        servo_rate_hz=machine.servo_rate_hz, feedback=mount,
        loop_margins=model.loop_margins(), law=model.law, unstable_loop=model.unstable_loop(),
    )


#: What to do about an unstable loop, by control law.
_REDESIGN = {
    "cascade": ("the gains come from another plant (the default's were designed for its own "
                "motor and mechanics): `minimill config --design MACHINE.yaml` prints the "
                "machine with every gain designed for this plant (docs/tuning.md)"),
    "pid": ("`minimill tune --machine MACHINE.yaml --axis {axis}` tunes the PID for this "
            "plant (docs/tuning.md)"),
}


#: What to say when the gains were designed by the rule and a loop is still unstable.
_RULE_FAILS = ("the default's design rule (its current pole and velocity crossover at this "
               "servo rate, docs/tuning.md) does not fit this plant: design or tune the "
               "gains by hand (`minimill bode` shows each loop)")


def unstable_loop_text(axis: str, law: str, loop: str, pole_abs: float,
                       designed: bool = False) -> str:
    """The sentence that names an axis's unstable loop and what to do about it (``designed``:
    the gains came from :meth:`Machine.with_designed_gains` already)."""
    fix = _RULE_FAILS if designed and law == "cascade" else _REDESIGN[law].format(axis=axis)
    return (f"axis {axis}: the {loop} loop is unstable (linear model: a closed-loop pole at "
            f"|z| = {pole_abs:.4g} > 1); " + fix)


def open_loop_text(axis: str, controller: Mapping[str, Any]) -> str | None:
    """The sentence for an axis whose controller closes no loop on the position (a PID with
    kp = ki = kd = 0, a cascade with kp_pos = 0: a LinuxCNC INI under commissioning holds
    ``P = I = D = 0``), else None. Its closed-loop poles are the plant's, the position's at
    ``|z| = 1``, which :meth:`AxisModel.unstable_loop` does not count: nothing brings the
    axis back, so it holds no position (the Z head falls under its weight)."""
    k = controller
    if str(k.get("type", "pid")) == "cascade":
        if float(k["kp_pos"]) != 0.0:
            return None
        gains = f"axes.{axis}.controller.kp_pos = 0"
        fix = "`minimill config --design MACHINE.yaml` designs the cascade's gains for this plant"
    else:
        if any(float(k[g]) != 0.0 for g in ("kp", "ki", "kd")):
            return None
        gains = f"axes.{axis}.controller.kp = ki = kd = 0"
        fix = f"`minimill tune --machine MACHINE.yaml --axis {axis}` tunes the PID for this plant"
    return (f"axis {axis}: the controller closes no position loop ({gains}): nothing brings "
            "the axis back to its setpoint, so it holds no position (any load moves it, the "
            "Z head's weight most; linear model: the open plant's pole at |z| = 1); give "
            f"the gains, or {fix} (docs/tuning.md)")


def loop_warnings(machine: Machine, axes: str = "xyz", designed: bool = False) -> list[str]:
    """One :func:`unstable_loop_text` per axis whose loops are not all stable, or
    :func:`open_loop_text` where its controller closes no position loop."""
    out = []
    for a in axes:
        opened = open_loop_text(a, machine.axis_dict(a)["controller"])
        if opened is not None:
            out.append(opened)
            continue
        model = AxisModel.of(machine, a)
        bad = model.unstable_loop()
        if bad is not None:
            out.append(unstable_loop_text(a, model.law, *bad, designed=designed))
    return out
