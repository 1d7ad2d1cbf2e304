"""Issue 2, tests 2-4: the open-loop axis against independent references.

2. A high-accuracy scipy solution (DOP853, rtol 1e-12) of the seed's
   equations, written out below from DESIGN.md, for a trapezoidal 0→24 V
   voltage and a 0→50 N force pulse: current and position agree to 1e-6 of
   their peaks.
3. Energy balance: electrical energy in = resistive + viscous losses +
   stored energy + work against the force, to 1e-6 relative.
4. Exactness: halving the grid step changes no state by more than 1e-9 of
   its peak at the common times (the inputs are the same piecewise-linear
   functions, so an exact integrator cannot see the grid).
"""

from __future__ import annotations

import itertools
import math

import minimill
import numpy as np
import pytest
from minimill.config import Machine
from reference_law import without_dry_friction
from scipy.integrate import simpson, solve_ivp

# Trapezoidal voltage: 0 → 24 V in 20 ms, held, back to 0 by 220 ms.
V_KNOTS = ([0.0, 0.02, 0.20, 0.22, 0.30], [0.0, 24.0, 24.0, 0.0, 0.0])
# Force pulse on the sled: 0 → 50 N between 50 and 60 ms, held to 120 ms, off by 130 ms.
F_KNOTS = ([0.0, 0.05, 0.06, 0.12, 0.13, 0.30], [0.0, 0.0, 50.0, 50.0, 0.0, 0.0])
BREAKS = sorted(set(V_KNOTS[0]) | set(F_KNOTS[0]))


def voltage(t: np.ndarray | float) -> np.ndarray:
    return np.interp(t, *V_KNOTS)


def force(t: np.ndarray | float) -> np.ndarray:
    return np.interp(t, *F_KNOTS)


def grid(h: float) -> np.ndarray:
    """Uniform grid on [0, 0.3] s that contains every breakpoint."""
    return np.linspace(0.0, 0.3, round(0.3 / h) + 1)


def rhs(p: dict, model: str):
    """The seed's eqs. (1), (4), (9) and (3)+(6)+(11) combined with Js kept,
    (eq. 14 is the nut–sled stiffness now, tested in test_friction.py); states
    [i, θm, ωm, θs, ωs] (+ [q, q̇] of the tool-side mode for `modal`)."""
    mo, co, sc, sl, cm = p["motor"], p["coupling"], p["screw"], p["sled"], p["compliance"]
    R, L = mo["resistance_ohm"], mo["inductance_h"]
    kt, ke = mo["torque_constant_nm_per_a"], mo["back_emf_v_s_per_rad"]
    Jm, bm = mo["rotor_inertia_kg_m2"], mo["viscous_damping_nm_s_per_rad"]
    kc, bc = co["stiffness_nm_per_rad"], co["damping_nm_s_per_rad"]
    r = sc["lead_m"] / (2 * math.pi)
    Jeq = sc["inertia_kg_m2"] + sl["mass_kg"] * r**2
    bl, Fl = sl["viscous_damping_n_s_per_m"], sl["load_force_n"]
    kf = cf = 0.0

    def f(t: float, x: np.ndarray) -> list[float]:
        i, thm, wm, ths, ws = x[:5]
        V, F = float(voltage(t)), float(force(t))
        Tc = kc * (thm - ths) + bc * (wm - ws)
        d = [
            (V - R * i - ke * wm) / L,
            wm,
            (kt * i - Tc - bm * wm) / Jm,
            ws,
            (Tc - r**2 * (bl + cf) * ws - r**2 * kf * ths - r * (F + Fl)) / Jeq,
        ]
        if model == "modal":
            q, qd = x[5:]
            mf, kq, cq = cm["mass_kg"], cm["stiffness_n_per_m"], cm["damping_n_s_per_m"]
            d += [qd, (-F - cq * qd - kq * q) / mf]
        return d

    return f


def scipy_reference(p: dict, model: str, t: np.ndarray) -> np.ndarray:
    """DOP853 at rtol 1e-12, restarted at every input breakpoint (the inputs'
    kinks), sampled on `t`. Returns states × len(t)."""
    n = 7 if model == "modal" else 5
    x = np.zeros(n)
    out = np.empty((n, len(t)))
    out[:, 0] = x
    f = rhs(p, model)
    for a, b in itertools.pairwise(BREAKS):
        sel = np.flatnonzero((t > a) & (t <= b + 1e-15))
        sol = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-12, atol=1e-14,
                        t_eval=t[sel], dense_output=False)
        assert sol.success
        out[:, sel] = sol.y
        x = sol.y[:, -1]
    return out


def machine_with(model: str) -> Machine:
    return without_dry_friction(Machine.preset("pid")).with_values({"axes.x.compliance.model": model})


@pytest.mark.parametrize("model", ["none", "modal"])
def test_open_loop_matches_scipy(model: str) -> None:
    m = machine_with(model)
    t = grid(1e-4)
    res = minimill.open_loop(m, "x", t, voltage(t), force(t))
    ref = scipy_reference(m.axis_dict("x"), model, t)
    r = m.axis_dict("x")["screw"]["lead_m"] / (2 * math.pi)
    pos_ref = r * ref[3]
    for name, got, want in [("current", res.current, ref[0]), ("position", res.position, pos_ref),
                            ("omega_m", res.omega_m, ref[2])]:
        err = np.max(np.abs(got - want)) / np.max(np.abs(want))
        assert err <= 1e-6, f"{name}: max error {err:.2e} of peak"
    if model == "modal":
        err = np.max(np.abs(res.mode_deflection - ref[5])) / np.max(np.abs(ref[5]))
        assert err <= 1e-6, f"mode deflection: {err:.2e}"


@pytest.mark.parametrize("model", ["none"])
def test_energy_balance(model: str) -> None:
    """∫V i dt = ∫R i² + ∫bm ωm² + ∫bc (ωm−ωs)² + ∫r²(bl + c_f) ωs² dt
    + ∫(ke − kt) i ωm dt
    + [½L i² + ½Jm ωm² + ½kc (θm−θs)² + ½(Js + m r²) ωs² + ½k_f (r θs)²]
    + ∫ r (Ft + Fl) ωs dt.

    The (ke − kt) term: Table 1 gives kt = 0.06 N·m/A while the no-load point
    fixes ke ≈ 0.0624 V·s/rad (DESIGN.md), so of the power ke·i·ωm taken from
    the circuit only kt·i·ωm reaches the shaft; the rest is a conversion loss
    of the model (summing i·eq.(1) + ωm·eq.(9) + ωs·screw equation leaves
    exactly this term). Integrals by composite Simpson on a 10 µs grid whose
    even points hold every input kink (quadrature error ~ (hω)⁴/180 < 1e-7)."""
    m = machine_with(model)
    p = m.axis_dict("x")
    mo, co, sc, sl, cm = p["motor"], p["coupling"], p["screw"], p["sled"], p["compliance"]
    t = grid(1e-5)
    V, F = voltage(t), force(t)
    res = minimill.open_loop(m, "x", t, V, F)
    i, wm, ws, thm, ths = res.current, res.omega_m, res.omega_s, res.theta_m, res.theta_s
    r = sc["lead_m"] / (2 * math.pi)
    kf = cf = 0.0
    e_in = simpson(V * i, x=t)
    losses = simpson(
        mo["resistance_ohm"] * i**2
        + mo["viscous_damping_nm_s_per_rad"] * wm**2
        + co["damping_nm_s_per_rad"] * (wm - ws) ** 2
        + r**2 * (sl["viscous_damping_n_s_per_m"] + cf) * ws**2
        + (mo["back_emf_v_s_per_rad"] - mo["torque_constant_nm_per_a"]) * i * wm,
        x=t,
    )
    jeq = sc["inertia_kg_m2"] + sl["mass_kg"] * r**2
    stored = 0.5 * (
        mo["inductance_h"] * i[-1] ** 2
        + mo["rotor_inertia_kg_m2"] * wm[-1] ** 2
        + co["stiffness_nm_per_rad"] * (thm[-1] - ths[-1]) ** 2
        + jeq * ws[-1] ** 2
        + kf * (r * ths[-1]) ** 2
    )
    work = simpson(r * (F + sl["load_force_n"]) * ws, x=t)
    assert e_in > 1.0  # a real run: joules, not round-off
    assert abs(e_in - (losses + stored + work)) <= 1e-6 * e_in, (e_in, losses, stored, work)


def test_halving_the_grid_changes_nothing() -> None:
    m = without_dry_friction(Machine.preset("pid"))
    coarse, fine = grid(1e-4), grid(0.5e-4)
    a = minimill.open_loop(m, "x", coarse, voltage(coarse), force(coarse))
    b = minimill.open_loop(m, "x", fine, voltage(fine), force(fine))
    assert np.array_equal(b.t[::2], a.t)
    for name in ["current", "theta_m", "omega_m", "theta_s", "omega_s", "position", "velocity"]:
        x, y = getattr(a, name), getattr(b, name)[::2]
        rel = np.max(np.abs(x - y)) / np.max(np.abs(x))
        assert rel <= 1e-9, f"{name}: {rel:.2e}"
