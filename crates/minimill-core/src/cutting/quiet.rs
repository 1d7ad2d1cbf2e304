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

/// Whether no tooth can read material above the tip anywhere on its arc over the
/// tick (see the module documentation); `false` also when not known.
#[inline]
pub fn teeth_clear(stock: &Stock, t: &TickSweep) -> bool {
    let (r0, r1) = t.rho;
    // The unit arc's half-box: the sagitta, or the whole circle.
    let full = t.sweep.abs() >= 0.5 * std::f64::consts::PI || t.sweep.is_nan();
    let sag = if full {
        0.0
    } else {
        1.0 - (0.5 * (1.0 + t.sweep_dir.0)).sqrt() + 1e-12
    };
    let (mut c, mut s) = t.start;
    for _ in 0..t.teeth {
        let (ux, uy) = if full {
            ((-1.0, 1.0), (-1.0, 1.0))
        } else {
            let (bc, bs) = t.sweep_dir;
            let (ec, es) = (c * bc - s * bs, s * bc + c * bs);
            (
                (c.min(ec) - sag, c.max(ec) + sag),
                (s.min(es) - sag, s.max(es) + sag),
            )
        };
        let scale = |(lo, hi): (f64, f64)| ((r0 * lo).min(r1 * lo), (r0 * hi).max(r1 * hi));
        let (sx, sy) = (scale(ux), scale(uy));
        let lo = [
            t.centre_lo[0] + sx.0 - MARGIN_M,
            t.centre_lo[1] + sy.0 - MARGIN_M,
        ];
        let hi = [
            t.centre_hi[0] + sx.1 + MARGIN_M,
            t.centre_hi[1] + sy.1 + MARGIN_M,
        ];
        if !stock.clear_below(lo, hi, t.tip_low - TIP_MARGIN_M) {
            return false;
        }
        let (pc, ps) = t.pitch;
        (c, s) = (c * pc - s * ps, s * pc + c * ps);
    }
    true
}
