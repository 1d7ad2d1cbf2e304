"""The edge force's end-of-cut pulse in the lobes (docs/cutting.md, "The edge force in the
lobes"; the core's ``chatter::engagement::arc_end_jumps``).

Where a tooth's chip is zero (up milling's entry at φ = 0, down milling's exit at φ = π, both
in a slot) the vibration's advance Δ over a tooth period moves the end of the cut inwards by
``n·Δ / f_z`` and the edge force ``b K_E`` acts that much shorter: half of it in the linear
lobes (a half-wave rectifier's fundamental). Checked here against closed forms written from
that statement and against the other method's form of the same term (the zero-order solution
carries its mean, the semi-discretization a Dirac pulse); the core checks it against the job.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from minimill import Machine, chatter, frf
from test_frf import receptance, zero_order_against_the_semi_discretization

KTE, KRE, FZ = 27.7e3, 26.6e3, 5e-5  # the default aluminium's edge terms (config.py), 0.05 mm


def _slot(**edges: float) -> chatter.CutParams:
    return chatter.CutParams(2, 6e8, 2e8, 1.0, "down", **edges)


def test_a_slot_in_y_has_tlustys_minimum_with_the_pulse_in_the_mean() -> None:
    """One mode in Y, slotting: the zero-order minimum is b = 2kζ(1 + ζ)/(−A₀,yy) with
    A₀,yy = −N (K_R/4 + K_RE/(2π f_z)): the shear's −N K_R/4 and, at each tooth's two ends
    (φ = 0: e_y = −K_RE, n_y = 1; φ = π: e_y = K_RE, n_y = −1), the pulse ½ e_y n_y / f_z
    = −K_RE / (2 f_z) once a tooth pitch 2π/N."""
    f = np.linspace(600.0, 1400.0, 80001)
    mode = (922.0, 0.011, 0.03993 * (2 * math.pi * 922.0) ** 2)
    m = frf.MeasuredFrf(f, receptance(f, [mode]))
    k, zeta = mode[2], mode[1]
    speeds = np.arange(5000.0, 25000.0, 5.0)
    for fz in (5e-5, 2e-5):
        cut = _slot(edge_kte_n_per_m=KTE, edge_kre_n_per_m=KRE, feed_per_tooth_m=fz)
        _, b_min = frf.zoa_lobes(cut, speeds, frf_y=m).minimum()
        a_yy = cut.teeth * (cut.kr_n_per_m2 / 4 + KRE / (2 * math.pi * fz))
        assert b_min == pytest.approx(2 * k * zeta * (1 + zeta) / a_yy, rel=1e-3)
    # without a feed the term is off: the shear-only closed form
    plain = _slot(edge_kte_n_per_m=KTE, edge_kre_n_per_m=KRE)
    assert not plain.has_edge_force
    _, b_min = frf.zoa_lobes(plain, speeds, frf_y=m).minimum()
    assert b_min == pytest.approx(2 * k * zeta * (1 + zeta) / (plain.teeth * plain.kr_n_per_m2 / 4),
                                  rel=1e-3)


def test_the_zero_order_mean_and_the_semi_discretizations_pulse_agree() -> None:
    """The benchmark mode in X and Y, slotting, with the edge terms at 0.05 mm a tooth: the
    zero-order lobes (the pulse's mean in A₀) within 4 % of the semi-discretization (the pulse
    a velocity jump at the grid point where the teeth pass φ = 0 and π), as without it
    (test_frf), and both below the shear-only lobes."""
    cut = _slot(edge_kte_n_per_m=KTE, edge_kre_n_per_m=KRE, feed_per_tooth_m=FZ)
    mode = chatter.ModalParams.benchmark()
    speeds = np.array([5000.0, 8000.0, 12000.0])
    sd = zero_order_against_the_semi_discretization(cut, speeds)
    shear = chatter.lobes(mode, _slot(), speeds, modal_y=mode)
    assert np.all(sd.depth_m < 0.95 * shear.depth_m)


def test_one_mode_in_x_feels_no_pulse() -> None:
    """A mode in X alone: at φ = 0 and π the chip normal is along Y, so an advance in X moves
    no end of the cut. The zero order on the X receptance alone (which adds the pulse's mean
    to A₀, whose xx entry must then be 0) gives the shear-only lobes exactly, up and down
    milling and a slot."""
    mode = chatter.ModalParams.benchmark()
    f = np.linspace(500.0, 1500.0, 20001)
    m = frf.MeasuredFrf(f, receptance(f, [(mode.natural_freq_hz, mode.damping_ratio,
                                          mode.stiffness_n_per_m)]))
    speeds = np.array([9000.0, 16000.0])
    for a, milling in ((0.25, "up"), (1.0, "down"), (0.25, "down")):
        plain = chatter.CutParams(2, 6e8, 2e8, a, milling)
        edged = chatter.CutParams(2, 6e8, 2e8, a, milling, edge_kte_n_per_m=KTE,
                                  edge_kre_n_per_m=KRE, feed_per_tooth_m=FZ)
        np.testing.assert_allclose(frf.zoa_lobes(edged, speeds, frf_x=m).depth_m,
                                   frf.zoa_lobes(plain, speeds, frf_x=m).depth_m, rtol=1e-12)
        # and with a Y mode the pulse is there (lowering or, in down milling, raising a lobe)
        with_y = frf.zoa_lobes(edged, speeds, frf_x=m, frf_y=m).depth_m
        assert np.all(np.abs(with_y / frf.zoa_lobes(plain, speeds, frf_x=m, frf_y=m).depth_m
                             - 1) > 0.02)


def test_the_machines_lobes_take_its_edge_terms_and_a_feed() -> None:
    """`LobeConfig.from_machine` carries the material's K_TE, K_RE; a feed turns the pulse on:
    the default tool's a/D 0.25 up-milling pass at S21200 falls from 1.71 to about 1.04 mm
    (the job chatters from 1.10–1.23 mm: the core's
    job_cutting_chatter_agrees_with_the_lobes_with_the_edge_force)."""
    cfg = chatter.LobeConfig.from_machine(Machine.default(), "x").with_cut(
        radial_immersion=0.25, milling="up")
    assert (cfg.cut.edge_kte_n_per_m, cfg.cut.edge_kre_n_per_m) == (KTE, KRE)
    assert not cfg.cut.has_edge_force
    shear = chatter.critical_depth(cfg.modal, cfg.cut, 21200.0, modal_y=cfg.modal_y)
    on = cfg.with_cut(feed_per_tooth_m=FZ)
    edged = chatter.critical_depth(on.modal, on.cut, 21200.0, modal_y=on.modal_y)
    assert shear == pytest.approx(1.711e-3, rel=0.01)
    assert edged == pytest.approx(1.039e-3, rel=0.01)


@pytest.mark.parametrize("field", ["edge_kte_n_per_m", "edge_kre_n_per_m", "feed_per_tooth_m"])
def test_a_bad_edge_value_is_named(field: str) -> None:
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match=f"^{field}: "):
            chatter.CutParams(2, 6e8, 2e8, 1.0, "down", **{field: bad})


def test_the_lobes_command_takes_a_feed_per_tooth() -> None:
    """`minimill lobes --feed-per-tooth MM` draws the lobes with the pulse and says so; without
    it the output says the edge force is left out; a bad value is exit 2 naming the option."""
    base = [sys.executable, "-m", "minimill.cli", "lobes", "--preset", "default",
            "--immersion", "0.25", "--milling", "up", "--rpm", "21000:21400:200"]
    on = subprocess.run([*base, "--feed-per-tooth", "0.05", "--json"], capture_output=True,
                        text=True)
    assert on.returncode == 0, on.stderr
    data = json.loads(on.stdout)
    cfg = chatter.LobeConfig.from_machine(Machine.default(), "x").with_cut(
        radial_immersion=0.25, milling="up", feed_per_tooth_m=FZ)
    want = chatter.critical_depth(cfg.modal, cfg.cut, 21200.0, modal_y=cfg.modal_y)
    assert data["model"]["cut"]["feed_per_tooth_m"] == FZ
    got = data["critical_depth_mm"][data["rpm"].index(21200.0)] * 1e-3
    assert got == pytest.approx(want, rel=0.01)
    text = subprocess.run([*base, "--feed-per-tooth", "0.05"], capture_output=True, text=True)
    assert text.returncode == 0 and "edge force at 0.05 mm a tooth" in text.stdout
    off = subprocess.run(base, capture_output=True, text=True)
    assert off.returncode == 0 and "edge force left out" in off.stdout
    bad = subprocess.run([*base, "--feed-per-tooth", "-0.05"], capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "--feed-per-tooth: must be finite and >= 0, got -0.05" in bad.stderr


def test_a_lobe_study_file_and_a_material_preset_carry_the_edge_terms(tmp_path: Path) -> None:
    """A lobe-study file gives the edge terms and the feed by key; `--material NAME` takes the
    preset's edge coefficients with its K_T and K_R; an unknown or bad key is an error naming
    its path."""
    study = tmp_path / "edge.yaml"
    study.write_text("material: {edge_kte_n_per_m: 27700, edge_kre_n_per_m: 26600}\n"
                     "cut: {feed_per_tooth_m: 5.0e-5}\n")
    cfg = chatter.LobeConfig.from_yaml(study)
    assert (cfg.cut.edge_kte_n_per_m, cfg.cut.edge_kre_n_per_m, cfg.cut.feed_per_tooth_m) == (
        KTE, KRE, FZ)
    assert cfg.cut.has_edge_force
    preset = chatter.LobeConfig.default().with_material("al7075-t6")
    assert (preset.cut.edge_kte_n_per_m, preset.cut.edge_kre_n_per_m) == (KTE, KRE)
    bad = tmp_path / "bad.yaml"
    bad.write_text("cut: {feed_per_tooth: 5.0e-5}\n")
    with pytest.raises(chatter.LobeConfigError, match=r"cut\.feed_per_tooth: unknown key"):
        chatter.LobeConfig.from_yaml(bad)
    neg = tmp_path / "neg.yaml"
    neg.write_text("cut: {feed_per_tooth_m: -1}\n")
    with pytest.raises(chatter.LobeConfigError, match=r"cut\.feed_per_tooth_m: must be >= 0"):
        chatter.LobeConfig.from_yaml(neg)
    out = subprocess.run([sys.executable, "-m", "minimill.cli", "lobes", "--config", str(study),
                          "--rpm", "10000:10000:1", "--verify", "0"], capture_output=True,
                         text=True)
    assert out.returncode == 0 and "edge force at 0.05 mm a tooth" in out.stdout
    # the 1-DOF X model of the file: the pulse does nothing there, and the line says so
    assert "none on a mode in X alone" in out.stdout


def _time_domain_advance_rms(cfg: chatter.LobeConfig, rpm: float, depth_m: float,
                             periods: int = 300, steps: int = 1500) -> float:
    """The cut integrated in time straight from its equations, independent of the core: the
    tool's mode in X and Y (``m ü + c u̇ + k u = F``, symplectic Euler, ``steps`` a tooth
    period), two straight teeth (M3, feed +X, Altintas' φ), the chip the least of the four
    earlier teeth's surfaces, ``min_k(k f_z sin φ + n·(u(t) − u(t − kτ)))`` with
    ``n = (sin φ, cos φ)``, material only at ``0 ≤ φ ≤ φ_ex`` (swept long ago before φ = 0,
    the stock's wall after φ_ex), and eq. (12) with its edge terms where the chip is positive:
    ``F = −F_T (cos φ, −sin φ) − F_R (sin φ, cos φ)``. Returns the RMS of the advance
    ``|u(t) − u(t − τ)|`` over the last fifth of the run, m: 0 for a forced, τ-periodic
    motion; it grows where the cut is unstable."""
    mode, cut = cfg.modal, cfg.cut
    assert mode is not None and cfg.modal_y == mode
    m = mode.mass_kg
    wn = 2 * math.pi * mode.natural_freq_hz
    k_s, c = m * wn * wn, 2 * mode.damping_ratio * m * wn
    fz, b = cut.feed_per_tooth_m, depth_m
    om = 2 * math.pi * rpm / 60
    tau = 60 / (cut.teeth * rpm)
    dt = tau / steps
    phi_ex = math.acos(1 - 2 * cut.radial_immersion)
    memory = 4
    hist = memory * steps + 1
    hx, hy = [0.0] * hist, [0.0] * hist
    x, y, vx, vy = 1e-7, 0.0, 0.0, 0.0
    total = periods * steps
    tail_from = total - total // 5
    acc, count = 0.0, 0
    for i in range(total):
        idx = i % hist
        hx[idx], hy[idx] = x, y
        fx = fy = 0.0
        for j in range(cut.teeth):
            phi = (om * i * dt + 2 * math.pi * j / cut.teeth) % (2 * math.pi)
            if phi > phi_ex:
                continue
            s, co = math.sin(phi), math.cos(phi)
            h = min((kk * fz * s + s * (x - hx[(idx - kk * steps) % hist])
                     + co * (y - hy[(idx - kk * steps) % hist])) for kk in range(1, memory + 1))
            if h <= 0:
                continue
            ft = b * (cut.kt_n_per_m2 * h + cut.edge_kte_n_per_m)
            fr = b * (cut.kr_n_per_m2 * h + cut.edge_kre_n_per_m)
            fx += -ft * co - fr * s
            fy += ft * s - fr * co
        vx += dt * (fx - c * vx - k_s * x) / m
        vy += dt * (fy - c * vy - k_s * y) / m
        x += dt * vx
        y += dt * vy
        if i >= tail_from:
            p = (idx - steps) % hist
            acc += (x - hx[p]) ** 2 + (y - hy[p]) ** 2
            count += 1
    return math.sqrt(acc / count)


def test_the_pulse_lobes_against_a_time_domain_integration_of_the_cut() -> None:
    """The default tool's a/D 0.25 up-milling pass at 0.05 mm a tooth, integrated in time from
    its equations (`_time_domain_advance_rms`), against the semi-discretization with the pulse:
    - at S21200 (a Hopf lobe, 1.04 mm) quiet at 0.9× and chattering at 1.1×, tens of µm;
    - at S21400 (a flip lobe the pulse opens, 0.73 mm) quiet at 0.9×, and at 1.25× a
      period-doubling that saturates at a few µm. That is below the job's detector's level
      (f_z/8 = 6.25 µm), so the job reports no chatter there (docs/cutting.md, "Flip lobes").
    """
    cfg = chatter.LobeConfig.from_machine(Machine.default(), "x").with_cut(
        radial_immersion=0.25, milling="up", feed_per_tooth_m=FZ)
    hopf = chatter.critical_point(cfg.modal, cfg.cut, 21200.0, modal_y=cfg.modal_y)
    assert hopf.crossing == "hopf"
    assert _time_domain_advance_rms(cfg, 21200.0, 0.9 * hopf.depth_m) < 1e-6
    assert _time_domain_advance_rms(cfg, 21200.0, 1.1 * hopf.depth_m) > 20e-6
    flip = chatter.critical_point(cfg.modal, cfg.cut, 21400.0, modal_y=cfg.modal_y)
    assert flip.crossing == "flip" and flip.depth_m < 0.8 * hopf.depth_m
    assert _time_domain_advance_rms(cfg, 21400.0, 0.9 * flip.depth_m) < 0.5e-6
    bounded = _time_domain_advance_rms(cfg, 21400.0, 1.25 * flip.depth_m)
    assert 1e-6 < bounded < 6.25e-6
