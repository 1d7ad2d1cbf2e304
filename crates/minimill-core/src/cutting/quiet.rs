//! Whether any tooth can reach material within a servo tick, decided before the
//! tick from the height map's tile bounds ([`super::stock::Stock::clear_below`]):
//! a tick in which none can is stepped without evaluating the teeth.
//!
//! # Why it is exact
//! A tooth carries force only where its probe ([`super::engagement`]) reads material
//! above the tool's tip: `b = clamp(top − z_tip, 0, L) > 0`. Suppose the tick starts
//! with no force in the tool modes' hold (the last two sub-steps' forces zero) and
//! no tooth cuts up to sub-step `k`: the modes then vibrate freely, and a free
//! damped mode's energy `½k q² + ½m q̇²` does not grow, so
//!
//! ```text
//! |q(t)| ≤ A = √(q₀² + q̇₀²/ω_n²)          (ω_n² = k/m; ToolMode::free_reach)
//! ```
//!
//! over the tick (the discrete map is the exact exponential to rounding; `A` carries
//! a relative margin of 10⁻⁹). The tool point `p = x_sled + v_sled τ + q` is then in
//! the box of the sleds' segment over the tick widened by `A` per axis, the tip no
//! lower than the lowest end of the Z sled's segment minus `A_z`, and tooth `j`'s
//! probe point `p + ρ n(θ)` at a radius `ρ ∈ [R + c/20, R + c/20 + ¾c]` and an angle
//! on the arc tooth `j` sweeps over the tick. If every cell that such a point falls
//! in is at or below that lowest tip, the tooth at sub-step `k + 1` (and at any
//! mini-step of a split) reads no material: no force, and by induction none in the
//! whole tick. The tick's forces, torque and chip figures are then the zeros the
//! teeth would have given, the same to the bit; only the work is skipped (the teeth,
//! the delay line's reads).
//!
//! # Or no chip
//! A tooth carries force only where its chip is at least the minimum chip, too:
//! `h = min_j [p(t) − p(t − jT)] · n(θ) ≥ h_min` (and `> 0`), and `h` is at most its
//! first term ([`super::CuttingProcess::teeth`]). So a tooth whose first-period chip
//! `h₁ = [p(t) − p(t − T)] · n(θ)` stays below `h_min` (or below 0 when `h_min = 0`)
//! over the tick cuts nothing either, whatever its probe reads: the teeth at the back of
//! a tool feeding past a wall it has cut, whose probe reads the uncut material beyond
//! the wall (`h₁ = f_z n · u < 0` there). With `p` in the box above and the delayed
//! point `p(t − T)` in the box of the delay line's reads over the tick
//! ([`super::regeneration::History::delayed_box`]), `d = p − p(t − T)` lies in their
//! difference box, and over the arc's box of `n` (below) `h₁ ≤ max(n_x d_x) + max(n_y
//! d_y)` taken over the boxes' corners. A tooth is clear when either bound holds: the
//! same induction over the sub-steps, the same zeros.
//!
//! # The arc's box
//! Over a sweep `σ` (`|σ| < π/2`) from the direction `a` to `b`, the unit arc lies
//! within `1 − cos(σ/2)` (its sagitta) of the chord `ab`, so inside the chord's box
//! widened by that much; a longer sweep takes the whole circle's box. Scaled by
//! `ρ ∈ [ρ₀, ρ₁]` (positive), each coordinate `u ∈ [u_lo, u_hi]` gives
//! `ρu ∈ [min(ρ₀u_lo, ρ₁u_lo), max(ρ₀u_hi, ρ₁u_hi)]`.

use super::stock::Stock;

/// Absolute margin on every box edge, m (far above the rounding of the phasor's
/// angle, `6kε`, and of the positions; far below a cell).
const MARGIN_M: f64 = 1e-9;
/// Absolute margin on the tip, m: far above the rounding of a tip height (`ε` of a
/// machine coordinate, ≈ 10⁻¹⁷ m), far below the following error that sets the tip
/// against the floor an earlier pass left (which the margin must not hide).
const TIP_MARGIN_M: f64 = 1e-12;
/// Absolute margin on the delayed point's box, m: far above the rounding of a
/// delay-line read (`≈ 4ε Λ` of a machine coordinate, 10⁻¹⁶ m), far below a µm chip.
pub const DELAY_MARGIN_M: f64 = 1e-12;

/// A tick's tool geometry for [`teeth_clear`].
#[derive(Debug, Clone, Copy)]
pub struct TickSweep {
    /// The box of the tool axis's XY over the tick, vibration included: `lo`, `hi`, m.
    pub centre_lo: [f64; 2],
    pub centre_hi: [f64; 2],
    /// The lowest the tool tip goes over the tick, m.
    pub tip_low: f64,
    /// Tooth 0's direction `(cos θ, sin θ)` at the tick's start.
    pub start: (f64, f64),
    /// `(cos, sin)` of the angle between neighbouring teeth.
    pub pitch: (f64, f64),
    pub teeth: u32,
    /// The spindle's turn over the tick, rad (signed), and its `(cos, sin)`.
    pub sweep: f64,
    pub sweep_dir: (f64, f64),
    /// The probe's radii `ρ₀ ≤ ρ₁`, m.
    pub rho: (f64, f64),
}

/// The delayed tool point's box over a tick and the minimum chip, for the chip bound
/// of [`teeth_clear`] (see the module documentation).
#[derive(Debug, Clone, Copy)]
pub struct ChipBound {
    /// The box of `p(t − T)`'s XY over the tick, m.
    pub old_lo: [f64; 2],
    pub old_hi: [f64; 2],
    /// The minimum chip `h_min ≥ 0`, m.
    pub min_chip: f64,
}

impl ChipBound {
    /// Whether the first-period chip of a tooth whose direction lies in the box `ux × uy`
    /// stays below the minimum over the tick, the tool point in `centre_lo..centre_hi`.
    #[inline]
    fn below(&self, ux: (f64, f64), uy: (f64, f64), t: &TickSweep) -> bool {
        let d_lo = [
            t.centre_lo[0] - self.old_hi[0] - MARGIN_M,
            t.centre_lo[1] - self.old_hi[1] - MARGIN_M,
        ];
        let d_hi = [
            t.centre_hi[0] - self.old_lo[0] + MARGIN_M,
            t.centre_hi[1] - self.old_lo[1] + MARGIN_M,
        ];
        // The largest product of two intervals is at one of their corners (a select a
        // `max`: it passes a NaN over, as `f64::max` does, so the inputs themselves must
        // be finite).
        let max = |a: f64, b: f64| if a > b { a } else { b };
        let most =
            |(a, b): (f64, f64), lo: f64, hi: f64| max(max(max(a * lo, a * hi), b * lo), b * hi);
        let h = most(ux, d_lo[0], d_hi[0]) + most(uy, d_lo[1], d_hi[1]) + MARGIN_M;
        let finite = [ux.0, ux.1, uy.0, uy.1, d_lo[0], d_lo[1], d_hi[0], d_hi[1]]
            .iter()
            .all(|v| v.is_finite());
        finite && h < self.min_chip
    }
}

/// Whether no tooth can read material above the tip anywhere on its arc over the
/// tick, or cut a chip of the minimum there (`chip`: the delayed point's box, `None`
/// if not known; see the module documentation); `false` also when not known (as for a
/// geometry that is not finite).
#[inline]
pub fn teeth_clear(
    stock: &Stock,
    t: &TickSweep,
    mut chip: impl FnMut() -> Option<ChipBound>,
) -> bool {
    // The arc's numbers finite (`v · 0 = ±0`; a NaN or an infinity gives a NaN), so that
    // every `min` and `max` below compares finite numbers: one instruction each, no NaN
    // case (a NaN corner of the tool point's box or tip carries over to the boxes, which
    // are then not known to be clear: [`Stock::clear_below`], [`ChipBound::below`]).
    let zero = |(a, b): (f64, f64)| a * 0.0 + b * 0.0;
    if (zero(t.start) + zero(t.sweep_dir)) + (zero(t.pitch) + zero(t.rho)) != 0.0 {
        return false;
    }
    let min = |a: f64, b: f64| if a < b { a } else { b };
    let max = |a: f64, b: f64| if a > b { a } else { b };
    // The chip bound's delayed box, read once and only if a tooth needs it.
    let mut bound: Option<Option<ChipBound>> = None;
    let (r0, r1) = t.rho;
    // The unit arc's half-box: the sagitta, or the whole circle.
    let full = t.sweep.abs() >= 0.5 * std::f64::consts::PI || t.sweep.is_nan();
    let sag = if full {
        0.0
    } else {
        1.0 - (0.5 * (1.0 + t.sweep_dir.0)).sqrt() + 1e-12
    };
    let tip = t.tip_low - TIP_MARGIN_M;
    let (mut c, mut s) = t.start;
    for _ in 0..t.teeth {
        let (ux, uy) = if full {
            ((-1.0, 1.0), (-1.0, 1.0))
        } else {
            let (bc, bs) = t.sweep_dir;
            let (ec, es) = (c * bc - s * bs, s * bc + c * bs);
            (
                (min(c, ec) - sag, max(c, ec) + sag),
                (min(s, es) - sag, max(s, es) + sag),
            )
        };
        let scale = |(lo, hi): (f64, f64)| (min(r0 * lo, r1 * lo), max(r0 * hi, r1 * hi));
        let (sx, sy) = (scale(ux), scale(uy));
        let lo = [
            t.centre_lo[0] + sx.0 - MARGIN_M,
            t.centre_lo[1] + sy.0 - MARGIN_M,
        ];
        let hi = [
            t.centre_hi[0] + sx.1 + MARGIN_M,
            t.centre_hi[1] + sy.1 + MARGIN_M,
        ];
        if !stock.clear_below(lo, hi, tip) {
            let b = *bound.get_or_insert_with(&mut chip);
            if !b.is_some_and(|b| b.below(ux, uy, t)) {
                return false;
            }
        }
        let (pc, ps) = t.pitch;
        (c, s) = (c * pc - s * ps, s * pc + c * ps);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::super::stock::StockParams;
    use super::*;

    /// The chip bound against brute force: a one-tooth tool deep in a block (every
    /// probe reads material, so only the chip can clear a tooth), feeding +X at 30 µm a
    /// tooth period with ±0.5 µm of vibration now and then. Over every start angle, a
    /// tick called clear has no direction on the tooth's arc and no pair of points in
    /// the two boxes with a chip of the minimum (1 µm); and every tick whose largest chip
    /// is 3 µm below the minimum is called clear (the boxes' corners cost ≤ 1 µm of
    /// vibration across the feed and a 12° arc's sagitta 0.2 µm along it).
    #[test]
    fn a_tooth_without_a_chip_is_clear_and_only_then() {
        let stock = Stock::new(&StockParams {
            min_m: [-0.01, -0.01, -0.01],
            max_m: [0.01, 0.01, 0.0],
            cell_m: 5e-5,
        })
        .unwrap();
        let (min_chip, fz, vib) = (1e-6, 30e-6, 0.5e-6);
        let sweep = -12f64.to_radians();
        let bound = ChipBound {
            old_lo: [-fz - vib, -vib],
            old_hi: [-fz + 2e-6 + vib, vib],
            min_chip,
        };
        let (mut clear, mut not) = (0, 0);
        for deg in 0..360 {
            let a = (deg as f64).to_radians();
            let t = TickSweep {
                centre_lo: [-vib, -vib],
                centre_hi: [2e-6 + vib, vib],
                tip_low: -1e-3,
                start: (a.cos(), a.sin()),
                pitch: (-1.0, 0.0),
                teeth: 1,
                sweep,
                sweep_dir: (sweep.cos(), sweep.sin()),
                rho: (3e-3 + 2.5e-6, 3e-3 + 4e-5),
            };
            // The largest chip over the arc and the boxes' corners (the chip is linear in
            // the points, so largest at a corner of their difference box).
            let mut largest = f64::NEG_INFINITY;
            for i in 0..=400 {
                let th = a + sweep * i as f64 / 400.0;
                for px in [t.centre_lo[0], t.centre_hi[0]] {
                    for py in [t.centre_lo[1], t.centre_hi[1]] {
                        for ox in [bound.old_lo[0], bound.old_hi[0]] {
                            for oy in [bound.old_lo[1], bound.old_hi[1]] {
                                let h = chip(px - ox, py - oy, th);
                                largest = largest.max(h);
                            }
                        }
                    }
                }
            }
            let verdict = teeth_clear(&stock, &t, || Some(bound));
            assert!(
                !verdict || largest < min_chip,
                "{deg}°: clear with a {largest:e} m chip"
            );
            assert!(
                verdict || largest >= min_chip - 3e-6,
                "{deg}°: {largest:e} m not clear"
            );
            // Without the delayed box (not known) nothing is clear in the block.
            assert!(!teeth_clear(&stock, &t, || None));
            if verdict {
                clear += 1;
            } else {
                not += 1;
            }
        }
        // The back half of the tool (≈ 180° of start angles, less the arc) is clear.
        assert!(
            (150..=200).contains(&clear) && not > 150,
            "{clear} clear, {not} not"
        );
        // A NaN in the delayed box is not known to be clear.
        let t = TickSweep {
            centre_lo: [-vib, -vib],
            centre_hi: [2e-6 + vib, vib],
            tip_low: -1e-3,
            start: (-1.0, 0.0),
            pitch: (-1.0, 0.0),
            teeth: 1,
            sweep,
            sweep_dir: (sweep.cos(), sweep.sin()),
            rho: (3e-3, 3e-3 + 4e-5),
        };
        assert!(teeth_clear(&stock, &t, || Some(bound)));
        let nan = ChipBound {
            old_lo: [f64::NAN, -vib],
            ..bound
        };
        assert!(!teeth_clear(&stock, &t, || Some(nan)));
    }

    /// Eq. (13)'s chip for the advance `(dx, dy)` and the tooth at `θ`.
    fn chip(dx: f64, dy: f64, theta: f64) -> f64 {
        dx * theta.cos() + dy * theta.sin()
    }
}
