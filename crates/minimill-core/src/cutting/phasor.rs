//! The tooth direction `n(θ) = (cos θ, sin θ)` advanced by a complex
//! multiplication per sub-step instead of a `sin_cos` per sub-step.
//!
//! # Rotation and its error
//! Within a servo tick the spindle turns by the same `Δθ` every sub-step, so
//! `e^{i(θ + Δθ)} = e^{iθ} · e^{iΔθ}`: with `(cos Δθ, sin Δθ)` taken once,
//!
//! ```text
//! c⁺ = c cos Δθ − s sin Δθ,    s⁺ = s cos Δθ + c sin Δθ,
//! ```
//!
//! four multiplications and two additions. Each step carries the rounding of
//! `(cos Δθ, sin Δθ)` (≤ 1 ulp each, `sin_cos` is faithfully rounded) and of its
//! own arithmetic (two products and a sum per component, ≤ 2 roundings of `ε = 2⁻⁵³`
//! relative to a unit vector, plus the earlier error carried along, which the
//! rotation neither grows nor shrinks): after `k` steps from an exact start the
//! phasor differs from `e^{i(θ + kΔθ)}` by at most `≈ 6kε` in each component
//! (`k ≤ 4096` sub-steps: `< 3·10⁻¹²`; the default Ø6 mm tool's 27: `1.8·10⁻¹⁴`).
//! The tick starts it afresh from `sin_cos` of the spindle angle the job keeps
//! (accumulated as before), so the error never grows past one tick. A chip is
//! `Δp · n`: the phasor moves it by `|Δp| · 6kε`, femtometres for a 0.1 mm
//! feed, far below the angle's own rounding over a tick (`kε|θ|`, θ up to 2π).
//!
//! # From tick to tick
//! The exact start `sin_cos θ` is needed only where the teeth are evaluated. The quiet
//! test ([`super::quiet`]) needs tooth 0's direction at the tick's start only within
//! its margin (`MARGIN_M` = 10⁻⁹ m on every box edge): [`Heading`] carries it from
//! tick to tick, rotated by the tick's turn `(cos nΔθ, sin nΔθ)` (which the test
//! computes already), and takes `sin_cos θ` afresh when the teeth need it or when the
//! carried one may have drifted too far.
//!
//! What it is compared with is `e^{iθ}` of the angle the tick keeps, `θ ← wrap(θ + Δθ)`
//! a sub-step (the teeth start from its `sin_cos`). Over a tick of `n` sub-steps that
//! turns by `|nΔθ| ≤ π/2` (a longer turn is not carried), the carried unit vector and
//! `e^{iθ}` part by at most
//! - the kept angle's roundings, a sub-step: the sum `θ + Δθ < 8` (`θ < 2π`,
//!   `|Δθ| ≤ π/2`) rounds by `≤ 4ε`; a wrap down `θ − 2π` is exact (Sterbenz), a wrap
//!   up `θ + 2π` (from `θ ≥ −π/2`, into `[4, 8)`) rounds by `≤ 4ε`, and the float `2π`
//!   is `2.45·10⁻¹⁶ ≤ 2.2ε` off `2π`: `≤ 11ε` a sub-step (`ε = 2⁻⁵³`);
//! - the tick's turn against `n` additions of `Δθ`: `fl(n·Δθ)` rounds by
//!   `≤ ε·π/2 ≤ 1.6ε`, its `sin_cos` by `< 1 ulp ≤ ε` a component (`≤ 1.5ε` as a vector);
//! - the rotation's arithmetic, two products and a sum a component: `≤ 2.9ε` as a
//!   vector; the error already carried is rotated along, its length times
//!   `|e^{inΔθ}| ≤ 1 + 1.5ε` (a factor `< 1 + 10⁻¹¹` over every run below).
//!
//! So `6ε` a tick and `11ε` a sub-step, `≤ 17ε·S` after `S` sub-steps since the last
//! `sin_cos` (a tick has at least one). A box edge `ρ·u` (`ρ ≤ ρ₁` the probe's outer
//! radius) moves by at most `ρ₁ · 17ε·S`: with `S·ρ₁ ≤` [`CARRY_BUDGET`] (512 m:
//! 165 000 sub-steps, 9 000 ticks of the default Ø6 mm tool), `≤ 9.7·10⁻¹³` m, a
//! thousandth of the margin. The verdict of the test may then differ from the one of the
//! exact start only where both are conservative: the teeth, where evaluated, start from
//! the exact `sin_cos θ` as before, so the results are the same to the bit.

/// Sub-steps since the last `sin_cos` times the probe's outer radius (m) up to which
/// [`Heading::near`] gives the carried direction (see the module documentation).
pub const CARRY_BUDGET: f64 = 512.0;

/// Tooth 0's direction at a tick's start carried from tick to tick (see the module
/// documentation).
#[derive(Debug, Clone, Copy)]
pub struct Heading {
    /// `≈ (cos θ, sin θ)` of the kept angle `θ`.
    dir: (f64, f64),
    /// Sub-steps since `dir` was `sin_cos θ` (0: it is), `∞`: no direction held.
    since: f64,
}

impl Heading {
    /// No direction held.
    pub const NONE: Heading = Heading {
        dir: (1.0, 0.0),
        since: f64::INFINITY,
    };

    /// `(cos θ, sin θ)` of the kept angle `theta` within `17ε·S` (the carried one while
    /// `S·rho ≤ CARRY_BUDGET`, `rho` the probe's outer radius; else `sin_cos θ`).
    #[inline]
    pub fn near(&mut self, theta: f64, rho: f64) -> (f64, f64) {
        // A NaN radius (or `∞ · 0`) is not within: the exact direction.
        let within = self.since * rho <= CARRY_BUDGET;
        if !within {
            self.since = f64::INFINITY;
        }
        self.exact_if_not_held(theta)
    }

    /// `(cos θ, sin θ)` of `theta`, exactly `sin_cos` (taken once a tick).
    #[inline]
    pub fn exact(&mut self, theta: f64) -> (f64, f64) {
        if self.since != 0.0 {
            self.since = f64::INFINITY;
        }
        self.exact_if_not_held(theta)
    }

    #[inline]
    fn exact_if_not_held(&mut self, theta: f64) -> (f64, f64) {
        if self.since == f64::INFINITY {
            let (s, c) = theta.sin_cos();
            *self = Heading {
                dir: (c, s),
                since: 0.0,
            };
        }
        self.dir
    }

    /// After a tick of `n` sub-steps that turned the kept angle by `n·Δθ` (`|n·Δθ| ≤
    /// π/2`), `turn` its `(cos, sin)`.
    #[inline]
    pub fn advance(&mut self, turn: (f64, f64), n: usize) {
        let ((c, s), (cd, sd)) = (self.dir, turn);
        self.dir = (c * cd - s * sd, s * cd + c * sd);
        self.since += n as f64;
    }

    /// Hold no direction (the tick turned by a turn not known).
    #[inline]
    pub fn forget(&mut self) {
        *self = Heading::NONE;
    }
}

/// A unit vector `(cos θ, sin θ)` and its rotation per step `(cos Δθ, sin Δθ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phasor {
    /// `(cos θ, sin θ)`.
    pub dir: (f64, f64),
    /// `(cos Δθ, sin Δθ)`.
    step: (f64, f64),
}

impl Phasor {
    /// In the direction `dir` (`(cos θ, sin θ)`, [`Heading::exact`]), turning by
    /// `step` (`(cos Δθ, sin Δθ)`) per step.
    #[inline]
    pub fn new(dir: (f64, f64), step: (f64, f64)) -> Self {
        Phasor { dir, step }
    }

    /// `(cos Δθ, sin Δθ)` of a step `dtheta`.
    #[inline]
    pub fn step_of(dtheta: f64) -> (f64, f64) {
        let (s, c) = dtheta.sin_cos();
        (c, s)
    }

    /// The direction one step on.
    #[inline(always)]
    pub fn next(&self) -> Self {
        let ((c, s), (cd, sd)) = (self.dir, self.step);
        Phasor {
            dir: (c * cd - s * sd, s * cd + c * sd),
            step: self.step,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The carried heading against `sin_cos` of the angle kept as the tick keeps it
    /// (`θ ← wrap(θ + Δθ)` a sub-step), as the tick uses it: for the quiet test at the
    /// tick's start ([`Heading::near`]), exact at one tick in `exact_every` (the teeth),
    /// carried to the next tick by `sin_cos(n·Δθ)`, forgotten after a speed change
    /// (one tick in 50 or 1000, or none; the spindle's load), over 2·10⁵ ticks of 6, 18 and 4096 sub-steps,
    /// both senses, up to a quarter turn a tick and the default tool's radius (ρ₁ = 3.1
    /// mm, the budget then 165 000 sub-steps): within `17ε·S` per component, `S` the
    /// sub-steps since the last `sin_cos`, and `S·ρ₁` within the budget.
    #[test]
    fn carried_heading_stays_within_its_bound() {
        let eps = f64::EPSILON / 2.0;
        let rho = 3.1e-3;
        let mut rng = crate::rng::Rng::new(17);
        let never = u64::MAX;
        for &(n, max_tick_turn, exact_every, change_every) in &[
            (18usize, 0.21, 7u64, 50u64),
            (18, 0.21, never, 50),
            (18, 0.21, never, never),
            (6, 0.5 * PI, never, 1000),
            (4096, 1.5, 3, 50),
            (4096, 1e-3, never, never),
        ] {
            let mut heading = Heading::NONE;
            let mut theta = 0.0f64;
            let (mut worst, mut since, mut longest) = (0.0f64, 0.0f64, 0.0f64);
            let mut dtheta = 0.0f64;
            for tick in 0..200_000u64 {
                if tick % change_every == 0 {
                    let turn = max_tick_turn * (2.0 * rng.uniform_open() - 1.0);
                    dtheta = turn / n as f64;
                    heading.forget();
                }
                let (s, c) = theta.sin_cos();
                let dir = if tick % exact_every == 0 {
                    since = 0.0;
                    heading.exact(theta)
                } else {
                    let d = heading.near(theta, rho);
                    // Taken afresh (or carried to the bit): no error to bound.
                    if d == (c, s) {
                        since = 0.0;
                    }
                    d
                };
                let err = (dir.0 - c).abs().max((dir.1 - s).abs());
                assert!(
                    err <= 17.0 * eps * since.max(1.0),
                    "n={n} tick {tick}: {err:e} after {since} sub-steps"
                );
                assert!(since * rho <= CARRY_BUDGET, "{since} sub-steps");
                worst = worst.max(err / (eps * since.max(1.0)));
                longest = longest.max(since);
                for _ in 0..n {
                    theta = super::super::wrap_angle(theta + dtheta);
                }
                let (ts, tc) = (n as f64 * dtheta).sin_cos();
                heading.advance((tc, ts), n);
                since += n as f64;
            }
            // Carried up to the budget where nothing else takes `sin_cos` afresh.
            if exact_every == never && change_every == never {
                assert!(longest * rho > CARRY_BUDGET - n as f64 * rho, "{longest}");
            }
            eprintln!("n={n}: worst {worst:.2}ε a sub-step, {longest} sub-steps carried");
        }
    }

    /// Against `cos`/`sin` of the angle `θ + kΔθ` itself, over the longest tick
    /// (4096 sub-steps) and over 36 (the default tool's sub-steps with the ramp hold of session 6), for both spindle senses,
    /// tiny and large steps: within `6kε` per component.
    #[test]
    fn rotation_stays_within_its_bound() {
        let eps = f64::EPSILON / 2.0;
        for &(theta, dtheta, n) in &[
            (0.0f64, -2.0 * PI * 10_000.0 / 60.0 * 200e-6 / 36.0, 36usize),
            (5.9, 2.0 * PI * 24_000.0 / 60.0 * 200e-6 / 36.0, 36),
            (1.3, -1e-7, 4096),
            (3.0, 0.05, 4096),
            (6.2, -0.7, 4096),
        ] {
            let (s, c) = theta.sin_cos();
            let mut p = Phasor::new((c, s), Phasor::step_of(dtheta));
            for k in 1..=n {
                p = p.next();
                let exact = (theta + k as f64 * dtheta).sin_cos();
                // The reference angle's own rounding (k·Δθ and the sum) is part of
                // what is compared: |θ + kΔθ| ε on top of the bound.
                let slack = (theta.abs() + (k as f64 * dtheta).abs() + 1.0) * 2.0 * eps;
                let bound = 6.0 * k as f64 * eps + slack;
                assert!(
                    (p.dir.0 - exact.1).abs() <= bound && (p.dir.1 - exact.0).abs() <= bound,
                    "θ={theta} Δθ={dtheta} k={k}: {:?} vs ({}, {})",
                    p.dir,
                    exact.1,
                    exact.0
                );
            }
        }
    }
}
