//! Which teeth are in the material, and over what axial depth, read from
//! the height map as the program moves the tool.
//!
//! # Axial depth
//! A tooth whose cutting point is at `(x, y)` with the tool tip at `z_tip`
//! is engaged over `b = clamp(top(x, y) − z_tip, 0, L_flute)`.
//!
//! # Where to probe
//! The cutting process does not lower the map under the tool's *present*
//! disk: it removes material at the tool point of [`LAG_CELLS`] cells of
//! travel ago. The map is read at the radius
//!
//! ```text
//! ρ(α) = R + c (1/20 + ¾ (1 − cos α)),
//! ```
//!
//! `c` the cell size, `α` the angle between the tooth's radial direction
//! `n` and the tool's advance `Δp` over the last tooth period (`cos α = n·Δp/|Δp|`;
//! only teeth with `h > 0` are probed). The cutting process takes `Δp` as it
//! stands at the start of each servo tick and holds its direction over the
//! tick's sub-steps (`CuttingProcess::tick`: the sub-step then does not wait
//! for a square root and a division); in a steady cut the advance's direction
//! is the feed's and nothing moves (the slot sample at 81 sub-steps: every
//! chatter figure the same to 6 digits), a chattering tool's probe radius
//! follows its vibration a tick late, by at most `¾c` (the margin's range).
//! Why: the cell containing the probe
//! point has its centre within `c/√2` of it. Straight ahead (`α = 0`) that
//! centre is at least `R + 2c − c/√2 > R` from the lagging disk, so the edge
//! itself can be read (`c/20` absorbs rounding). Towards the sides the lag
//! helps less and the walls the tool itself is cutting lie at `R`; the
//! margin `¾ c (1 − cos α)` keeps the probe outside them: with it
//! `ρ² + 4cρ cos α + 4c² > (R + c/√2)²` for every `α ≤ 90°`, i.e. the
//! tool's own cut never hides material in front of it. Boundaries left by
//! earlier passes or by the block's faces are then read to within
//! `≈ c (¼ + ¾(1 − cos α))` in radius: the entry/exit angle of side milling
//! at `a_e/D ≥ 0.25` to about `0.1 c/(R sin φ)` (≈ 2 mrad for a 0.05 mm map
//! and a Ø6 mm tool), and low immersions (`α → 90°`) less precisely.
//!
//! # Up and down milling, slots, pockets, plunges
//! No immersion is assumed: the cut history in the map decides. Behind the
//! tool the probe can read material just outside the previous disk (the
//! slot's walls), but there the chip `h = Δp · n < 0` (the tooth moves away
//! from the material), so those teeth carry no force. In front, the probe
//! reads uncut material exactly over the angles where the block still
//! stands: `φ ∈ [0, arccos(1 − 2a_e/D)]` in up milling,
//! `[π − arccos(1 − 2a_e/D), π]` in down milling, `[0, π]` in a slot.
//! A plunge engages every tooth over the plunged depth but gives no radial
//! chip (no XY advance); the end-cutting thrust of a plunge is not part of
//! eq. (12) and is not modelled.

use super::stock::Stock;

/// How far (in cells of travel) the material removal lags the tool.
pub const LAG_CELLS: f64 = 2.0;
use super::tool::Tool;

/// Probing geometry of one tool on one height map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Engagement {
    /// Smallest probe radius (straight ahead), m: `R + c/20`.
    pub probe_radius: f64,
    /// `¾ c`, m.
    side_margin: f64,
    /// Flute length, m.
    pub flute_length: f64,
}

impl Engagement {
    /// For `tool` on `stock`.
    pub fn new(tool: &Tool, stock: &Stock) -> Self {
        Engagement {
            probe_radius: tool.radius() + 0.05 * stock.cell(),
            side_margin: 0.75 * stock.cell(),
            flute_length: tool.flute_length_m,
        }
    }

    /// Largest probe radius (at the sides), m.
    pub fn max_probe_radius(&self) -> f64 {
        self.probe_radius + self.side_margin
    }

    /// Axial depth (m) of the tooth at `(cos θ, sin θ)` of a tool with its
    /// axis at `(x, y)` and tip at `z_tip`; `cos_a = cos α` (see above).
    // The tool position, tooth direction and engagement angle are the inputs of
    // the probe geometry; bundling them would only add a struct on the hot path.
    // Always inlined: the teeth of `CuttingProcess::split_avx2` called it (a call
    // for each tooth of each sub-step that cuts).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn depth(
        &self,
        stock: &Stock,
        x: f64,
        y: f64,
        z_tip: f64,
        cos_t: f64,
        sin_t: f64,
        cos_a: f64,
    ) -> f64 {
        let rho = self.probe_radius + self.side_margin * (1.0 - cos_a.clamp(0.0, 1.0));
        let top = stock.top_at(x + rho * cos_t, y + rho * sin_t);
        (top - z_tip).clamp(0.0, self.flute_length)
    }
}

#[cfg(test)]
mod tests {
    use super::super::stock::StockParams;
    use super::*;
    use std::f64::consts::PI;

    /// Feed the tool along +X from outside the block to its middle, removing
    /// material as it goes; then return the Altintas immersion angles
    /// `φ = π/2 − θ` (M3) of the teeth that are engaged *and* advance into the
    /// material (`n · feed > 0`), on a 0.1° grid.
    fn engaged_angles(y_centre: f64, block_y: (f64, f64)) -> Vec<f64> {
        let cell = 2e-5;
        let mut s = Stock::new(&StockParams {
            min_m: [0.0, block_y.0, 0.0],
            max_m: [0.03, block_y.1, 0.01],
            cell_m: cell,
        })
        .unwrap();
        let tool = Tool::new(6e-3, 2, 0.02).unwrap();
        let z = 0.008;
        let x = 0.015;
        // Removal lags the tool by LAG_CELLS cells, as in the cutting process.
        let mut xr = -0.004;
        while xr < x - LAG_CELLS * cell {
            s.remove_disk(xr, y_centre, tool.radius(), z);
            xr += 1e-5;
        }
        let e = Engagement::new(&tool, &s);
        (0..3600)
            .filter_map(|k| {
                let phi = k as f64 * PI / 1800.0;
                let theta = PI / 2.0 - phi;
                // Feed +X: cos α = n · x̂ = cos θ.
                let b = e.depth(&s, x, y_centre, z, theta.cos(), theta.sin(), theta.cos());
                (b > 0.0 && theta.cos() > 0.0).then_some(phi)
            })
            .collect()
    }

    fn tolerance(phi: f64) -> f64 {
        // Radius uncertainty c(¼ + ¾(1 − cos α)) + a cell for the block face
        // (c = 20 µm), over R sin φ (R = 3 mm; α = |π/2 − φ|), plus the 0.1° grid.
        let cos_a = phi.sin();
        let dr = 2e-5 * (0.25 + 0.75 * (1.0 - cos_a)) + 2e-5;
        dr / (3e-3 * phi.sin().max(0.2)) + PI / 1800.0
    }

    #[test]
    fn up_milling_engages_from_zero_to_arccos() {
        // M3, feed +X, material on the +Y side: up milling. a_e/D = 0.25.
        let (r, a_e) = (3e-3, 1.5e-3);
        let yc = 0.01 - r + a_e; // tool edge a_e into the block y ∈ [0.01, 0.03]
        let a = engaged_angles(yc, (0.01, 0.03));
        let ex = (1.0 - 2.0 * a_e / (2.0 * r)).acos();
        let (lo, hi) = (a[0], *a.last().unwrap());
        assert!(lo < tolerance(0.3), "entry {lo}");
        assert!((hi - ex).abs() < tolerance(ex), "exit {hi} vs {ex}");
    }

    #[test]
    fn down_milling_engages_from_pi_minus_arccos_to_pi() {
        let (r, a_e) = (3e-3, 1.5e-3);
        let yc = 0.01 + r - a_e; // block y ∈ [−0.01, 0.01], tool on its +Y edge
        let a = engaged_angles(yc, (-0.01, 0.01));
        let st = PI - (1.0 - 2.0 * a_e / (2.0 * r)).acos();
        let (lo, hi) = (a[0], *a.last().unwrap());
        assert!((lo - st).abs() < tolerance(st), "entry {lo} vs {st}");
        assert!(PI - hi < tolerance(PI - 0.3), "exit {hi}");
    }

    #[test]
    fn slot_engages_the_front_half() {
        let a = engaged_angles(0.0, (-0.01, 0.01));
        assert!(a[0] < tolerance(0.3) && PI - a.last().unwrap() < tolerance(0.3));
        // Contiguous: every grid angle in between is engaged.
        assert_eq!(
            a.len(),
            ((a.last().unwrap() - a[0]) / (PI / 1800.0)).round() as usize + 1
        );
    }
}
