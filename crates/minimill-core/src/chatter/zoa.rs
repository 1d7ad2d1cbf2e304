//! Stability lobes straight from measured frequency response functions: Altintas &
//! Budak's zero-order solution ("Analytical prediction of stability lobes in milling",
//! CIRP Annals 44(1), 1995), the method of CutPro and of tap-test practice.
//!
//! A tap test measures the tool tip's receptance `H(ω) = u/F` (m/N) in X and Y, with
//! every mode of tool, holder and spindle in it. The semi-discretization
//! ([`super::two_dof`]) needs modal parameters, one mode per axis; this solution needs
//! only `H` at the chatter frequencies, so a measured FRF is used as it is.
//!
//! # The equation
//!
//! The cut's equation of [`super::two_dof`], `u = H F`, `F = b A(t) (u(t) − u(t − τ))`,
//! with `A(t)` replaced by its mean over the tooth period `A₀` ([`mean_matrix`] over
//! `[0, 2π/N]`: the zeroth Fourier term, hence "zero order"). At the chatter frequency
//! `ω` the vibration is `u e^{iωt}`, so
//!
//! ```text
//! det(I − Λ H(iω) A₀) = 0,    Λ = b (1 − e^{−iωτ}).
//! ```
//!
//! With `μ` an eigenvalue of the 2 × 2 complex matrix `H A₀`, `Λ = 1/μ`. Splitting
//! `b(1 − cos ωτ) = Re Λ`, `b sin ωτ = Im Λ`:
//! - `cot(ωτ/2) = Im Λ/Re Λ = −Im μ/Re μ =: κ`, so with `ωτ/2 ∈ (0, π)` the phase of
//!   the vibration over a tooth period is `ε = π − 2 atan κ`, and `ωτ = ε + 2πk`
//!   (`k = 0, 1, …` whole waves between two teeth: the lobe number);
//! - `1 − cos ωτ = 2 sin²(ωτ/2) = 2/(1 + κ²)`, so
//!   `b = Re Λ (1 + κ²)/2 = |Λ|²/(2 Re Λ) = 1/(2 Re μ)`: a real, positive depth only
//!   where `Re μ > 0`.
//!
//! Each chatter frequency of the measured band thus gives, per eigenvalue and lobe, one
//! point `(n = 60/(N τ), b)` of the boundary; the diagram is the lowest of these curves
//! at each speed. (Altintas' `a_lim = −2π Λ_R (1 + κ²)/(N K_t)` is the same with his `Λ`
//! scaled by `−N K_t/4π` and his `A₀` normalized by `K_t`.)
//!
//! # Where it holds
//! The zeroth term is the whole of `A(t)` only where the force's direction varies little
//! over a tooth pass: full and half immersion, several teeth. At a small radial
//! immersion `A(t)` is a train of short pulses and the flip (period-doubling) lobes of
//! the semi-discretization have no counterpart here (Merdol & Altintas, 2004); the
//! Python side says so beside the diagram. Against the semi-discretization of the same
//! modes the Hopf lobes agree within a few per cent in slotting (`tests/test_frf.py`).

use nalgebra::Complex;
use std::f64::consts::PI;

use super::engagement::{arc_end_mean, pitch};
use super::params::{check_rpm, invalid, ChatterError, CutParams};
use super::two_dof::mean_matrix;

/// A complex receptance value, m/N.
pub type C64 = Complex<f64>;

/// A tool tip's receptance matrix sampled over frequency: `h[i] = [xx, xy, yx, yy]`
/// (m/N) at `freq_hz[i]` (increasing, > 0). An axis not measured is zero: rigid.
#[derive(Debug, Clone, PartialEq)]
pub struct Receptance {
    pub freq_hz: Vec<f64>,
    pub h: Vec<[C64; 4]>,
}

/// The zero-order diagram on a speed grid: at each speed the lowest critical depth
/// (m; `∞` where no boundary point of the measured band falls on that speed), the
/// chatter frequency there (Hz; NaN with `∞`) and its lobe number `k`.
#[derive(Debug, Clone, PartialEq)]
pub struct ZoaLobes {
    pub rpm: Vec<f64>,
    pub depth_m: Vec<f64>,
    pub chatter_freq_hz: Vec<f64>,
    pub lobe: Vec<u32>,
}

/// Most (segment, lobe) pairs a diagram may take: each pair is a few operations, so this
/// is about a second. The lobes a segment reaches are those whose speeds fall on the grid
/// (`k` up to the waves a tooth period holds at the lowest speed, `f τ`), so the count
/// grows as the lowest speed falls: 10 rpm on an 11 kHz mode is 33 000 lobes a segment.
/// Past the bound the diagram is refused, naming the lowest speed, not cut short (a
/// missing lobe would read as a stable speed).
pub const MAX_LOBE_SEGMENTS: f64 = 5e8;

/// The eigenvalues of the complex 2 × 2 matrix `[a, b; c, d]`.
#[inline]
fn eigenvalues(m: [C64; 4]) -> [C64; 2] {
    let half_tr = (m[0] + m[3]) * 0.5;
    let det = m[0] * m[3] - m[1] * m[2];
    let root = (half_tr * half_tr - det).sqrt();
    [half_tr + root, half_tr - root]
}

/// `H A₀` at one frequency (both 2 × 2, row-major).
#[inline]
fn oriented(h: &[C64; 4], a0: &[f64; 4]) -> [C64; 4] {
    [
        h[0] * a0[0] + h[1] * a0[2],
        h[0] * a0[1] + h[1] * a0[3],
        h[2] * a0[0] + h[3] * a0[2],
        h[2] * a0[1] + h[3] * a0[3],
    ]
}

/// One boundary point of an eigenvalue: its depth `b = 1/(2 Re μ)` and phase
/// `ε = π − 2 atan κ`, `κ = −Im μ/Re μ`; `None` where `Re μ ≤ 0` (no positive depth).
#[inline]
fn boundary_point(mu: C64) -> Option<(f64, f64)> {
    // `mu.re > 0` is false for a NaN too.
    if mu.re.is_nan() || mu.re <= 0.0 || !mu.im.is_finite() {
        return None;
    }
    let kappa = -mu.im / mu.re;
    Some((0.5 / mu.re, PI - 2.0 * kappa.atan()))
}

/// Checks the measured receptance: at least two samples, frequencies finite, > 0 and
/// increasing, every value finite.
fn check(frf: &Receptance) -> Result<(), ChatterError> {
    if frf.freq_hz.len() != frf.h.len() {
        return Err(invalid(
            "frf",
            format!(
                "{} frequencies but {} receptance samples",
                frf.freq_hz.len(),
                frf.h.len()
            ),
        ));
    }
    if frf.freq_hz.len() < 2 {
        return Err(invalid("frf", "needs at least two frequencies".into()));
    }
    for (i, f) in frf.freq_hz.iter().enumerate() {
        if !(f.is_finite() && *f > 0.0) {
            return Err(invalid(
                "frf",
                format!("frequency {i} must be finite and > 0, got {f}"),
            ));
        }
        if i > 0 && *f <= frf.freq_hz[i - 1] {
            return Err(invalid(
                "frf",
                format!(
                    "frequencies must increase: {f} Hz after {}",
                    frf.freq_hz[i - 1]
                ),
            ));
        }
    }
    if let Some(i) = frf
        .h
        .iter()
        .position(|h| h.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())))
    {
        return Err(invalid(
            "frf",
            format!("receptance sample {i} is not finite"),
        ));
    }
    Ok(())
}

/// The zero-order lobes of `cut` on the tool tip's measured receptance `frf`, at every
/// speed of `rpm` (rpm, any order). The process damping of `cut` is not in this solution
/// (an error if set: the diagram would silently leave it out).
pub fn zoa_lobes(cut: &CutParams, frf: &Receptance, rpm: &[f64]) -> Result<ZoaLobes, ChatterError> {
    let cut = cut.validated()?;
    if cut.process_damping_n_per_m > 0.0 {
        return Err(invalid(
            "process_damping_n_per_m",
            "the zero-order solution has no process damping; set it to 0 or use the modal \
             lobes (semi-discretization)"
                .into(),
        ));
    }
    check(frf)?;
    for &r in rpm {
        check_rpm(r)?;
    }
    let n_teeth = cut.teeth as f64;
    // With the edge force, its end-of-cut pulses' mean too (engagement::arc_end_mean).
    let edges = arc_end_mean(&cut);
    let mut a0 = mean_matrix(&cut, 0.0, pitch(&cut));
    for (a, e) in a0.iter_mut().zip(edges) {
        *a += e;
    }
    // Per frequency, the two eigenvalues' (depth, phase), paired with the previous
    // frequency's by the nearer eigenvalue so that a branch is one curve.
    let mut points: Vec<[Option<(f64, f64)>; 2]> = Vec::with_capacity(frf.h.len());
    let mut prev: Option<[C64; 2]> = None;
    for h in &frf.h {
        let mut mu = eigenvalues(oriented(h, &a0));
        if let Some(p) = prev {
            let kept = (mu[0] - p[0]).norm() + (mu[1] - p[1]).norm();
            let swapped = (mu[0] - p[1]).norm() + (mu[1] - p[0]).norm();
            if swapped < kept {
                mu.swap(0, 1);
            }
        }
        prev = Some(mu);
        points.push([boundary_point(mu[0]), boundary_point(mu[1])]);
    }
    let n_min = rpm.iter().copied().fold(f64::INFINITY, f64::min);
    let n_max = rpm.iter().copied().fold(0.0f64, f64::max);
    let f_max = *frf.freq_hz.last().expect("checked: two samples at least");
    // The tooth period at the lowest speed holds f_max·τ waves: the lobes up to that, over
    // every segment of both branches at most.
    let work = 2.0 * frf.h.len() as f64 * (f_max * 60.0 / (n_teeth * n_min) + 2.0);
    if !rpm.is_empty() && work > MAX_LOBE_SEGMENTS {
        return Err(invalid(
            "rpm",
            format!(
                "the grid reaches down to {n_min} rpm, where a tooth period holds {:.0} waves \
                 of the measured band's {f_max} Hz: too many lobes to search over its {} \
                 samples; start the grid higher",
                f_max * 60.0 / (n_teeth * n_min),
                frf.h.len()
            ),
        ));
    }
    // The lobe numbers whose speeds n = 60 f/(N (ε/2π + k)) reach [n_min, n_max].
    let wave = |f: f64, e: f64, n: f64| 60.0 * f / (n_teeth * n) - e / (2.0 * PI);
    let mut order: Vec<usize> = (0..rpm.len()).collect();
    order.sort_by(|&a, &b| rpm[a].total_cmp(&rpm[b]));
    let sorted: Vec<f64> = order.iter().map(|&i| rpm[i]).collect();
    let mut out = ZoaLobes {
        rpm: rpm.to_vec(),
        depth_m: vec![f64::INFINITY; rpm.len()],
        chatter_freq_hz: vec![f64::NAN; rpm.len()],
        lobe: vec![0; rpm.len()],
    };
    // Speed of a boundary point: τ = (ε + 2πk)/ω, n = 60/(N τ).
    let speed =
        |f: f64, eps: f64, k: usize| 60.0 * 2.0 * PI * f / (n_teeth * (eps + 2.0 * PI * k as f64));
    for i in 1..points.len() {
        let (f0, f1) = (frf.freq_hz[i - 1], frf.freq_hz[i]);
        for (p0, p1) in points[i - 1].iter().zip(&points[i]) {
            let (Some((b0, e0)), Some((b1, e1))) = (*p0, *p1) else {
                continue;
            };
            let first = wave(f0, e0, n_max)
                .min(wave(f1, e1, n_max))
                .floor()
                .max(0.0) as usize;
            let last = wave(f0, e0, n_min).max(wave(f1, e1, n_min)).ceil().max(0.0) as usize;
            for k in first..=last {
                // The segment between two measured frequencies, linear in the speed:
                // each grid speed inside it gets the depth and frequency there.
                let (n0, n1) = (speed(f0, e0, k), speed(f1, e1, k));
                let (lo, hi) = if n0 <= n1 { (n0, n1) } else { (n1, n0) };
                let start = sorted.partition_point(|&v| v < lo);
                for (j, &n) in sorted.iter().enumerate().skip(start) {
                    if n > hi {
                        break;
                    }
                    let s = if n1 == n0 { 0.0 } else { (n - n0) / (n1 - n0) };
                    let b = b0 + s * (b1 - b0);
                    let slot = order[j];
                    if b < out.depth_m[slot] {
                        out.depth_m[slot] = b;
                        out.chatter_freq_hz[slot] = f0 + s * (f1 - f0);
                        out.lobe[slot] = k as u32;
                    }
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chatter::params::{Milling, ModalParams};
    use crate::chatter::{critical_depth, SdOptions, ToolModes};

    /// Receptance of one mode, `1/(k − mω² + icω)`.
    fn mode_frf(m: &ModalParams, f: f64) -> C64 {
        let w = 2.0 * PI * f;
        let k = m.stiffness();
        let c = 2.0 * m.damping_ratio * m.omega_n() * m.mass_kg;
        C64::new(k - m.mass_kg * w * w, c * w).inv()
    }

    fn sampled(
        x: Option<ModalParams>,
        y: Option<ModalParams>,
        f_lo: f64,
        f_hi: f64,
        n: usize,
    ) -> Receptance {
        let zero = C64::new(0.0, 0.0);
        let freq_hz: Vec<f64> = (0..n)
            .map(|i| f_lo + (f_hi - f_lo) * i as f64 / (n - 1) as f64)
            .collect();
        let h = freq_hz
            .iter()
            .map(|&f| {
                [
                    x.map_or(zero, |m| mode_frf(&m, f)),
                    zero,
                    zero,
                    y.map_or(zero, |m| mode_frf(&m, f)),
                ]
            })
            .collect();
        Receptance { freq_hz, h }
    }

    /// 1-DOF closed form (Tlusty): the lowest boundary of one mode lies where `−Re H`
    /// peaks, `max(−Re H) = 1/(4kζ(1 + ζ))` at `ω = ω_n √(1 + 2ζ)`, so
    /// `b_min = 2kζ(1 + ζ)/w̄`, `w̄ = −A₀,xx` the mean directional factor. In slotting it
    /// is `(N/2π) ∫₀^π (K_T sin φ cos φ + K_R sin² φ) dφ = N K_R/4`, written here from
    /// that integral, not from the code's antiderivatives.
    #[test]
    fn one_mode_slot_minimum_is_the_closed_form() {
        let m = ModalParams::benchmark();
        let cut = CutParams::benchmark(1.0, Milling::Down);
        let frf = sampled(Some(m), None, 600.0, 1400.0, 80_001);
        let rpm: Vec<f64> = (0..4001).map(|i| 5000.0 + 5.0 * i as f64).collect();
        let z = zoa_lobes(&cut, &frf, &rpm).unwrap();
        let b_min = z.depth_m.iter().copied().fold(f64::INFINITY, f64::min);
        let w_bar = cut.teeth as f64 * cut.kr_n_per_m2 / 4.0;
        let zeta = m.damping_ratio;
        let closed = 2.0 * m.stiffness() * zeta * (1.0 + zeta) / w_bar;
        assert!(
            (b_min / closed - 1.0).abs() < 1e-3,
            "{b_min} against {closed}"
        );
    }

    /// `(zoa, semi-discretization)` depth (m) and chatter frequency (Hz) of `cut` with the
    /// mode `m` in X and Y, its receptance sampled at `n` points over `band`, at `speeds`.
    fn against_sd(
        m: ModalParams,
        cut: &CutParams,
        band: (f64, f64),
        n: usize,
        speeds: &[f64],
    ) -> Vec<[(f64, f64); 2]> {
        let z = zoa_lobes(cut, &sampled(Some(m), Some(m), band.0, band.1, n), speeds).unwrap();
        let modes = ToolModes::new(Some(m), Some(m)).unwrap();
        speeds
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                let sd = critical_depth(&modes, cut, r, &SdOptions::default()).unwrap();
                [
                    (z.depth_m[i], z.chatter_freq_hz[i]),
                    (sd.depth_m, sd.chatter_freq_hz),
                ]
            })
            .collect()
    }

    /// Against the semi-discretization of the same two modes (slotting, 2-DOF): the
    /// literature benchmark's mode in X and Y, whose half-power band (20 Hz) is far
    /// narrower than the tooth-passing frequency: the Hopf lobes' depths agree within
    /// 4 % at speeds across three lobes (measured: +0.9, −0.8, −3.5 %), the chatter
    /// frequency within 1 %.
    #[test]
    fn two_modes_slot_agree_with_the_semi_discretization() {
        let cut = CutParams::benchmark(1.0, Milling::Down);
        let speeds = [5000.0, 8000.0, 12000.0];
        let pairs = against_sd(
            ModalParams::benchmark(),
            &cut,
            (500.0, 1500.0),
            40_001,
            &speeds,
        );
        for (r, [(b, f), (b_sd, f_sd)]) in speeds.iter().zip(pairs) {
            assert!((b / b_sd - 1.0).abs() < 0.04, "{r} rpm: zoa {b} sd {b_sd}");
            assert!(
                (f / f_sd - 1.0).abs() < 0.01,
                "{r} rpm: chatter at {f} against {f_sd}"
            );
        }
    }

    /// The default tool's mode (10.96 kHz, ζ = 0.02: a half-power band of 440 Hz, as wide
    /// as the 330–800 Hz tooth passing of a mini mill's speeds): the zero order drops the
    /// force's harmonics, whose sidebands `ω ± 2π N n/60` then fall inside the resonance,
    /// and it comes out below the semi-discretization, on the safe side (measured 0.832,
    /// 0.917, 0.959 of it: 4–17 % below, the figure docs/chatter.md gives).
    #[test]
    fn a_wide_resonance_comes_out_on_the_safe_side() {
        let m = ModalParams::new(0.001237, 10957.1, 0.02).unwrap();
        let mut cut = CutParams::benchmark(1.0, Milling::Down);
        cut.kt_n_per_m2 = 767e6;
        cut.kr_n_per_m2 = 168.8e6;
        let speeds = [9800.0, 14600.0, 21200.0];
        for (r, [(b, _), (b_sd, _)]) in
            speeds
                .iter()
                .zip(against_sd(m, &cut, (8000.0, 14000.0), 24_001, &speeds))
        {
            assert!(
                (0.82..=0.97).contains(&(b / b_sd)),
                "{r} rpm: zoa {b} sd {b_sd}"
            );
        }
    }

    /// At speeds of a few rpm the lobe numbers run to thousands: the boundary there is
    /// still the closed form's envelope (it was left at ∞, "stable", past 5000 lobes).
    #[test]
    fn low_speeds_are_searched_over_every_lobe_they_reach() {
        let m = ModalParams::benchmark();
        let cut = CutParams::benchmark(1.0, Milling::Down);
        let frf = sampled(Some(m), None, 600.0, 1400.0, 8001);
        let z = zoa_lobes(&cut, &frf, &[10.0, 20.0, 50.0]).unwrap();
        let w_bar = cut.teeth as f64 * cut.kr_n_per_m2 / 4.0;
        let zeta = m.damping_ratio;
        let closed = 2.0 * m.stiffness() * zeta * (1.0 + zeta) / w_bar;
        for d in &z.depth_m {
            assert!(
                d.is_finite() && (d / closed - 1.0).abs() < 0.01,
                "{d} against {closed}"
            );
        }
        assert!(zoa_lobes(&cut, &frf, &[1e-6]).is_err());
    }

    #[test]
    fn refuses_what_it_cannot_read() {
        let cut = CutParams::benchmark(1.0, Milling::Down);
        let mut frf = sampled(Some(ModalParams::benchmark()), None, 600.0, 1400.0, 11);
        frf.freq_hz[3] = frf.freq_hz[2];
        assert!(zoa_lobes(&cut, &frf, &[10_000.0]).is_err());
        let frf = sampled(Some(ModalParams::benchmark()), None, 600.0, 1400.0, 11);
        let damped = cut.with_process_damping(2e4, 0.006).unwrap();
        assert!(zoa_lobes(&damped, &frf, &[10_000.0]).is_err());
        assert!(zoa_lobes(&cut, &frf, &[-1.0]).is_err());
    }
}
