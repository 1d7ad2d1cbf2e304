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
    /// The sleds' XY travel over the tick, m (where [`ClearCache`] reaches ahead).
    pub travel: [f64; 2],
    /// Tooth 0's direction `(cos θ, sin θ)` at the tick's start (within `10⁻¹²` m of
    /// `e^{iθ}` at the probe's radius, [`super::phasor::Heading`]), and the spindle angle
    /// `θ` the tick keeps (rad, in `[0, 2π)`; the teeth, where evaluated, start from its
    /// `sin_cos`).
    pub start: (f64, f64),
    pub angle: f64,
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
    cache: &mut ClearCache,
    mut chip: impl FnMut() -> Option<ChipBound>,
) -> bool {
    let tip = t.tip_low - TIP_MARGIN_M;
    // The teeth the cache clears ([`ClearCache`]), before anything else: in most quiet
    // ticks, all of them.
    let full = t.sweep.abs() >= 0.5 * std::f64::consts::PI || t.sweep.is_nan();
    let mut open = !0u64;
    if let Some(ext) = cache.extension(t, full) {
        for j in 0..t.teeth.min(64) {
            if cache.clear(stock, t, ext, j, tip) {
                open &= !(1 << j);
            }
        }
        // (A tool has 1 to 64 teeth, [`super::tool::Tool::new`].)
        if (1..=64).contains(&t.teeth) && open & (u64::MAX >> (64 - t.teeth)) == 0 {
            return true;
        }
    }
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
    let sag = if full {
        0.0
    } else {
        1.0 - (0.5 * (1.0 + t.sweep_dir.0)).sqrt() + 1e-12
    };
    let (mut c, mut s) = t.start;
    for j in 0..t.teeth {
        if j < 64 && open & (1 << j) == 0 {
            let (pc, ps) = t.pitch;
            (c, s) = (c * pc - s * ps, s * pc + c * ps);
            continue;
        }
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

/// Sectors of the circle by which [`ClearCache`] keeps its regions (a power of two).
const SECTORS: usize = 256;
/// How far a cached region reaches beyond the tool axis's box of the tick that made it,
/// m: ahead along each axis the sleds travel on ([`CACHE_AHEAD_M`]: 15 ticks of a 2-flute
/// tool at F600 — the tool returns to a sector every half turn, 30 µm on — thirteen
/// times), and on the other sides ([`CACHE_SLACK_M`]: the vibration's reach growing).
const CACHE_AHEAD_M: f64 = 4e-4;
const CACHE_SLACK_M: f64 = 5e-5;

/// Height verdicts of the tooth regions of earlier ticks, by the sector of the circle a
/// tooth's start angle is in, for [`teeth_clear`]: successive ticks look at nearly the
/// same places, and the map only goes down.
///
/// # What an entry says
/// Entry `k` holds a box `C` of the tool axis's XY, the sweep's extension `e` (signed,
/// in sectors) and a height `M`: when it was made, every tile bound over the region
/// `R = C ⊕ ρ·A_k ± MARGIN_M` was at or below `M` ([`Stock::highest_bound`]), `A_k`
/// the unit arc from the angle `kw` to `(k + 1 + e)w` (`e ≥ 0`; from `(k − |e|)w` to
/// `(k + 1)w` for a negative sweep; `w = 2π/SECTORS`), `ρ ∈ [ρ₀, ρ₁]` the probe's radii
/// of the cache's key (`ρ·A_k` taken as in "The arc's box" above: the chord between the
/// arc's ends widened by its sagitta, scaled by `ρ₀` and `ρ₁`). A bound stays a bound as the map goes down (the tiles are only
/// ever lowered, [`super::stock`]'s `tiles`, and [`Stock::top_at`], pending removals
/// behind the tick included, reads at or below them), so every cell a point of `R`
/// falls in is at or below `M` at every later instant.
///
/// # When it clears a tooth
/// Tooth `j` starts the tick at `θ_j = θ + 2πj/N` and sweeps `σ` (`|σ| ≤ |e|w`, the
/// same sign): if `θ_j` is in sector `k` its arc is within `A_k` (the sector index is
/// computed from `θ_j` in floats, rounding by `≤ 10⁻¹⁵` rad, and the teeth's phasor
/// starts from `sin_cos θ` and stays within `6kε ≤ 3·10⁻¹²` rad of the arc,
/// [`super::phasor`]: `≤ 10⁻¹³` m at a 1 cm radius against `MARGIN_M` = 10⁻⁹ m). With
/// the tick's axis box inside `C`, every probe point of the tooth over the tick is then
/// in `R`, and with the lowest tip at or above `M` the
/// tooth reads no material above the tip: clear by the module's induction, as the
/// uncached test would have it from the tooth's own (smaller) box. A NaN anywhere fails a
/// comparison, so is not clear by the cache; a tooth not cleared by it takes the
/// uncached test. An entry that does not hold the tick's axis box is made afresh around
/// it (widened by [`CACHE_AHEAD_M`] or [`CACHE_SLACK_M`]); one whose `M` is above the tip leaves the tooth to
/// the uncached test.
#[derive(Debug, Clone)]
pub struct ClearCache {
    /// `(cos kw, sin kw)`, `k = 0..SECTORS`.
    edges: Box<[(f64, f64); SECTORS]>,
    /// The probe's radii the entries were made with.
    rho: (f64, f64),
    /// The last sweep seen and its extension in sectors (`None`: not cached, the arc
    /// with the sector reaches a quarter turn or more).
    sweep: (f64, Option<i32>),
    entries: Box<[Entry; SECTORS]>,
    /// Tests only: no tooth cleared by the cache (the uncached test).
    #[cfg(test)]
    off: bool,
}

/// A region's verdict ([`ClearCache`]): the axis box `lo..hi`, the sweep's extension
/// `ext`, the highest bound `top` over the region.
#[derive(Debug, Clone, Copy)]
struct Entry {
    lo: [f64; 2],
    hi: [f64; 2],
    top: f64,
    ext: i32,
}

impl Entry {
    /// Holds no axis box.
    const NONE: Entry = Entry {
        lo: [f64::INFINITY; 2],
        hi: [f64::NEG_INFINITY; 2],
        top: f64::NAN,
        ext: 0,
    };
}

impl Default for ClearCache {
    fn default() -> Self {
        let w = 2.0 * std::f64::consts::PI / SECTORS as f64;
        ClearCache {
            edges: Box::new(std::array::from_fn(|k| {
                let (s, c) = (k as f64 * w).sin_cos();
                (c, s)
            })),
            rho: (f64::NAN, f64::NAN),
            sweep: (f64::NAN, None),
            entries: Box::new([Entry::NONE; SECTORS]),
            #[cfg(test)]
            off: false,
        }
    }
}

impl ClearCache {
    /// The sweep's extension in sectors for the tick `t`, if its teeth may be cached
    /// (a finite angle, a sweep under a quarter turn with a sector); the entries made for
    /// other radii are dropped.
    #[inline]
    fn extension(&mut self, t: &TickSweep, full: bool) -> Option<i32> {
        #[cfg(test)]
        if self.off {
            return None;
        }
        if self.rho != t.rho {
            self.entries.fill(Entry::NONE);
            self.rho = t.rho;
        }
        // Radii `0 < ρ₀ ≤ ρ₁`, finite (not NaN).
        let (r0, r1) = t.rho;
        if !(0.0 < r0 && r0 <= r1 && r1 < f64::INFINITY) {
            return None;
        }
        if self.sweep.0 != t.sweep {
            let sectors = (t.sweep.abs() * (SECTORS as f64 / (2.0 * std::f64::consts::PI))).ceil();
            let e = (!full && sectors + 1.0 < SECTORS as f64 / 4.0).then(|| {
                let e = sectors as i32;
                if t.sweep < 0.0 {
                    -e
                } else {
                    e
                }
            });
            self.sweep = (t.sweep, e);
        }
        self.sweep
            .1
            .filter(|_| (0.0..2.0 * std::f64::consts::PI).contains(&t.angle))
    }

    /// Whether tooth `j` of the tick `t` is clear below `tip` by its sector's entry,
    /// made afresh if it does not hold the tick's axis box (see [`ClearCache`]).
    #[inline]
    fn clear(&mut self, stock: &Stock, t: &TickSweep, ext: i32, j: u32, tip: f64) -> bool {
        let per_rad = SECTORS as f64 / (2.0 * std::f64::consts::PI);
        let u = t.angle * per_rad + j as f64 * (SECTORS as f64 / t.teeth as f64);
        let k = u as i32 as usize & (SECTORS - 1);
        let e = &mut self.entries[k];
        let holds = e.ext == ext
            && t.centre_lo[0] >= e.lo[0]
            && t.centre_lo[1] >= e.lo[1]
            && t.centre_hi[0] <= e.hi[0]
            && t.centre_hi[1] <= e.hi[1];
        if !holds {
            *e = Self::region(&self.edges, stock, t, ext, k);
        }
        tip >= e.top
    }

    /// The entry of sector `k` around the tick `t`'s axis box (see [`ClearCache`]).
    #[inline(never)]
    fn region(
        edges: &[(f64, f64); SECTORS],
        stock: &Stock,
        t: &TickSweep,
        ext: i32,
        k: usize,
    ) -> Entry {
        let n = ext.unsigned_abs() as usize;
        let (a, b) = if ext >= 0 {
            (k, k + 1 + n)
        } else {
            (k + SECTORS - n, k + 1)
        };
        let ((ca, sa), (cb, sb)) = (edges[a % SECTORS], edges[b % SECTORS]);
        // The arc of `1 + n` sectors within its sagitta of the chord (the module
        // documentation), `cos` of the arc from the table.
        let sag = 1.0 - (0.5 * (1.0 + edges[1 + n].0)).sqrt() + 1e-12;
        let ux = (ca.min(cb) - sag, ca.max(cb) + sag);
        let uy = (sa.min(sb) - sag, sa.max(sb) + sag);
        let (r0, r1) = t.rho;
        let scale = |(lo, hi): (f64, f64)| ((r0 * lo).min(r1 * lo), (r0 * hi).max(r1 * hi));
        let (sx, sy) = (scale(ux), scale(uy));
        let ahead = |d: f64| {
            if d > 0.0 {
                CACHE_AHEAD_M
            } else {
                CACHE_SLACK_M
            }
        };
        let lo = [
            t.centre_lo[0] - ahead(-t.travel[0]),
            t.centre_lo[1] - ahead(-t.travel[1]),
        ];
        let hi = [
            t.centre_hi[0] + ahead(t.travel[0]),
            t.centre_hi[1] + ahead(t.travel[1]),
        ];
        let top = stock.highest_bound(
            [lo[0] + sx.0 - MARGIN_M, lo[1] + sy.0 - MARGIN_M],
            [hi[0] + sx.1 + MARGIN_M, hi[1] + sy.1 + MARGIN_M],
        );
        Entry { lo, hi, top, ext }
    }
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
                travel: [2e-6, 0.0],
                start: (a.cos(), a.sin()),
                angle: a,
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
            let verdict = teeth_clear(&stock, &t, &mut ClearCache::default(), || Some(bound));
            assert!(
                !verdict || largest < min_chip,
                "{deg}°: clear with a {largest:e} m chip"
            );
            assert!(
                verdict || largest >= min_chip - 3e-6,
                "{deg}°: {largest:e} m not clear"
            );
            // Without the delayed box (not known) nothing is clear in the block.
            assert!(!teeth_clear(&stock, &t, &mut ClearCache::default(), || {
                None
            }));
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
            travel: [2e-6, 0.0],
            start: (-1.0, 0.0),
            angle: std::f64::consts::PI,
            pitch: (-1.0, 0.0),
            teeth: 1,
            sweep,
            sweep_dir: (sweep.cos(), sweep.sin()),
            rho: (3e-3, 3e-3 + 4e-5),
        };
        assert!(teeth_clear(
            &stock,
            &t,
            &mut ClearCache::default(),
            || Some(bound)
        ));
        let nan = ChipBound {
            old_lo: [f64::NAN, -vib],
            ..bound
        };
        assert!(!teeth_clear(&stock, &t, &mut ClearCache::default(), || {
            Some(nan)
        }));
    }

    /// The cache ([`ClearCache`]) against the uncached test and brute force, on random
    /// trajectories over a map cut by a raster as they run (the map goes down under the
    /// held entries; removals inline and behind a worker that falls behind): the tool's
    /// axis wanders at 0–4 µm a tick in random directions with ±2 µm of vibration, its
    /// tip within ±4 µm of the floors, 2 to 4 teeth turning by up to ±20° a tick (the
    /// speed changed now and then). Every tick the cache calls clear is clear by the
    /// uncached height test, or no probe point of its teeth (sampled over the arcs, the
    /// radii and the axis box) reads material above the tip; and the cache alone clears
    /// most of the ticks the uncached test clears.
    #[test]
    fn the_cache_clears_only_what_is_clear() {
        let mut rng = crate::rng::Rng::new(1317);
        let mut u = move || rng.uniform_open();
        for behind in [false, true] {
            let mut stock = Stock::new(&StockParams {
                min_m: [-0.01, -0.01, -0.01],
                max_m: [0.01, 0.01, 0.0],
                cell_m: 5e-5,
            })
            .unwrap();
            if behind {
                assert!(stock.set_behind_late(std::time::Duration::from_micros(300)));
            }
            let floor = -3e-4;
            let (r, teeth_r) = (3e-3, (3e-3 + 2.5e-6, 3e-3 + 4e-5));
            let mut cut: [f64; 3] = [-0.008, -0.006, floor];
            let mut prev = None;
            let mut cache = ClearCache::default();
            let mut plain = ClearCache {
                off: true,
                ..ClearCache::default()
            };
            let (mut p, mut v) = ([-0.004, -0.004], [2e-6, 0.0]);
            let (mut angle, mut sweep, mut teeth) = (0.0f64, -0.2f64, 2u32);
            let (mut cached_clear, mut plain_clear, mut ticks) = (0, 0, 0);
            for tick in 0..60_000 {
                // The raster ahead of the wandering tool: rows along X, 0.5 mm apart.
                for _ in 0..2 {
                    cut[0] += 2e-5;
                    if cut[0] > 0.008 {
                        (cut[0], cut[1]) = (-0.008, cut[1] + 5e-4);
                        prev = None;
                    }
                    let q = [cut[0], cut[1], floor + 1e-6 * (cut[0] * 3e3).sin()];
                    stock.queue_removal(prev, q, r, 0);
                    prev = Some(q);
                }
                if tick % 500 == 0 {
                    let a = 2.0 * std::f64::consts::PI * u();
                    let speed = 4e-6 * u();
                    v = [speed * a.cos(), speed * a.sin()];
                    sweep = (2.0 * u() - 1.0) * 0.35;
                    teeth = 2 + (u() * 3.0) as u32;
                }
                if tick % 3000 == 0 {
                    // Somewhere else on the map.
                    p = [-0.009 + 0.018 * u(), -0.009 + 0.018 * u()];
                }
                p = [p[0] + v[0], p[1] + v[1]];
                let vib = 2e-6 * u();
                let pitch = 2.0 * std::f64::consts::PI / teeth as f64;
                let t = TickSweep {
                    centre_lo: [p[0].min(p[0] + v[0]) - vib, p[1].min(p[1] + v[1]) - vib],
                    centre_hi: [p[0].max(p[0] + v[0]) + vib, p[1].max(p[1] + v[1]) + vib],
                    tip_low: floor + 4e-6 * (2.0 * u() - 1.0),
                    travel: v,
                    start: (angle.cos(), angle.sin()),
                    angle,
                    pitch: (pitch.cos(), pitch.sin()),
                    teeth,
                    sweep,
                    sweep_dir: (sweep.cos(), sweep.sin()),
                    rho: teeth_r,
                };
                // Every tooth by the cache alone (as `teeth_clear` asks it first).
                let tip = t.tip_low - TIP_MARGIN_M;
                let full = sweep.abs() >= 0.5 * std::f64::consts::PI;
                let by_cache = cache
                    .extension(&t, full)
                    .is_some_and(|e| (0..teeth).all(|j| cache.clear(&stock, &t, e, j, tip)));
                let cached = teeth_clear(&stock, &t, &mut cache, || None);
                let uncached = teeth_clear(&stock, &t, &mut plain, || None);
                assert!(cached || !by_cache, "tick {tick}");
                if cached && !uncached {
                    // Brute force: no probe point above the tip.
                    for j in 0..teeth {
                        for i in 0..=64 {
                            let th = angle + j as f64 * pitch + sweep * i as f64 / 64.0;
                            for k in 0..=4 {
                                let rho = teeth_r.0 + (teeth_r.1 - teeth_r.0) * k as f64 / 4.0;
                                for cx in [t.centre_lo[0], t.centre_hi[0]] {
                                    for cy in [t.centre_lo[1], t.centre_hi[1]] {
                                        let top =
                                            stock.top_at(cx + rho * th.cos(), cy + rho * th.sin());
                                        assert!(
                                            top <= t.tip_low,
                                            "tick {tick}: clear by the cache, {top} above {}",
                                            t.tip_low
                                        );
                                    }
                                }
                            }
                        }
                    }
                }
                cached_clear += u64::from(by_cache);
                plain_clear += u64::from(uncached);
                ticks += 1;
                angle = (angle + sweep).rem_euclid(2.0 * std::f64::consts::PI);
            }
            // The cache clears most of what the uncached test clears, and not everything
            // is clear.
            assert!(
                cached_clear * 10 > plain_clear * 5 && plain_clear < ticks * 9 / 10,
                "behind {behind}: {cached_clear} by the cache, {plain_clear} uncached of {ticks}"
            );
            eprintln!(
                "behind {behind}: {cached_clear} by the cache, {plain_clear} uncached of {ticks}"
            );
        }
    }

    /// Eq. (13)'s chip for the advance `(dx, dy)` and the tooth at `θ`.
    fn chip(dx: f64, dy: f64, theta: f64) -> f64 {
        dx * theta.cos() + dy * theta.sin()
    }
}
