//! End cutting: the thrust and torque of a tool feeding along its own axis
//! into the stock — a twist drill in a canned cycle (G73, G81–G83, G85, G89),
//! or an end mill plunging.
//!
//! The milling model ([`super::force`]) takes its chip from the tool's
//! advance across its axis (`h = Δp·n`): a tool that feeds straight down has
//! no such chip and feels nothing. The cutting edges at the tool's end do cut
//! then: each of the `N` edges (the lips of a drill, the end teeth of an end
//! mill) takes a chip of thickness `h = (f/N) sin κ_r` from the bottom of the
//! hole, `f` the feed per revolution and `κ_r` the edge's entering angle —
//! half the point angle `σ` of a drill (118° HSS, 135–140° carbide), 90° for a
//! flat end mill (`σ = 180°`).
//!
//! # The published model (Sandvik Coromant, drilling formulas; Kienzle)
//! Specific cutting force (Kienzle, with the mean chip thickness of a drill):
//!
//! ```text
//! k_c = k_c1 · (h_m / 1 mm)^(−m_c),    h_m = (f/2) sin κ_r     (two lips)
//! M_c = k_c f D² / 8                    (torque)
//! F_f ≈ 0.5 k_c (D/2) f sin κ_r         (feed force, thrust)
//! P_c = M_c ω = f v_c D k_c / 4         (net power, v_c = ωD/2)
//! ```
//!
//! Sandvik writes `P_c = f_n v_c D_c k_c/(240·10³)` kW with f_n in mm/r, v_c
//! in m/min, D_c in mm, k_c in N/mm², and `M_c = P_c·30·10³/(π n)` N·m: the
//! same torque `k_c f D²/8` in SI.
//!
//! # Derivation (and why it holds for any `N` and any engaged part of the tip)
//! An edge running from the axis to the periphery, at the entering angle
//! `κ_r`, with the chip `h = (f/N) sin κ_r`, has the chip width
//! `db = dr/sin κ_r` over the radial strip `dr`, so its chip area there is
//! `h db = (f/N) dr` whatever `κ_r`. The cutting force of the strip is
//! `dF_c = k_c h db = k_c (f/N) dr` per edge; `N` edges give
//! `dF_c = k_c f dr`, whose torque is `r dF_c`:
//!
//! ```text
//! M = ∫ k_c f r dr = k_c f (r_o² − r_i²)/2   → k_c f D²/8 for r_i = 0, r_o = D/2.
//! ```
//!
//! Sandvik's feed force is `0.5 sin κ_r` of the total cutting force of the
//! edges (`k_c f D/2`): `dF_f = 0.5 sin κ_r k_c f dr`,
//! `F_f = 0.5 sin κ_r k_c f (r_o − r_i)`. The chisel edge of a twist drill
//! (the web at the centre, which extrudes rather than cuts) is not in this
//! formula (Sandvik's is for drills with cutting edges to the centre); it adds
//! thrust, not torque, on a conventional twist drill (Shaw & Oxford, Trans.
//! ASME 79, 1957, measured about half of the thrust on the chisel edge), so
//! on such a drill the thrust here is the lips' share, a lower bound.
//!
//! When only part of the tip is in material (a pilot hole, the re-entry of a
//! peck, the edge of the block), only the strips over material cut: the job
//! reads the height map at `RINGS` radii (`RING_SAMPLES` angles each) and
//! weights each ring's strip by the fraction of its samples over material.
//! With the whole tip engaged the ring sums are exact (midpoint rule on the
//! linear integrands `r` and `1`): the published formula to rounding.
//!
//! # Coefficients for the default material (machine file `drilling`)
//! Aluminium wrought alloy, age hardened (7075-T6, 6061-T6; VDI 3323 group
//! 22, "Aluminium wrought alloy, cured"): `k_c1 = 800 N/mm²`, `m_c = 0.25`
//! (the material-group table of ISO 513 / VDI 3323 in ISCAR's turning
//! catalogue 2017, "Material groups"; Sandvik's N1.2 group gives the same
//! exponent). Cross-check with the milling coefficients of the same material
//! (Altintas, Al7075-T6): at the sample's chip of 17 µm the milling model's
//! effective specific force `K_T + K_Te/h = 767 + 27.7/0.0167 = 2426 N/mm²`
//! against Kienzle's `800 · 0.0167^−0.25 = 2223 N/mm²` (9 % apart).
//!
//! # Which tool and which moves
//! The job's cutter drills (the machine's `tool` section, or the tool table's
//! entry the job simulates): its diameter, its teeth as the edges `N` and the
//! point angle `drilling.point_angle_deg` (180° for the default end mill, a
//! drill's 118–140° otherwise). No move is marked: whenever the tool tip
//! has gone down its axis with the spindle turning and material under the
//! tip, the end edges cut — the feed legs of every canned cycle, a G1 plunge,
//! the vertical part of a ramp. The peripheral (milling) model and its axial
//! force `K_A` (the helix's pull) act on the lateral chip; this one on the
//! axial chip: a pure plunge has only the latter, a ramp both.
//!
//! # The feed per revolution is what the previous edge left
//! Each edge cuts the material between the bottom the edge before it left,
//! one tooth period `T = 60/(N·n)` ago, and where it is now: the chip of an
//! edge is the tip's descent over that period, `z(t − T) − z(t)`, and the feed
//! per revolution the model takes is `f = N (z(t − T) − z(t))` ([`TipHeights`]:
//! the tip's height at every servo tick, read at the lag `T` by linear
//! interpolation between ticks). For a steady feed `v` that is `f = 60 v/n`,
//! the catalogue's feed per revolution, exactly. It is not `60 v/n` with the
//! tip's instantaneous speed: the Z drive's vibration under a cut (µm at
//! hundreds of Hz, so tens of mm/s) read as a feed at a low spindle speed
//! gave a chip of a millimetre and kilonewtons of thrust for single ticks
//! (a ramp at S1000: 2.7 kN against the few N of its 3 µm descent a tooth),
//! which the edge cannot take — it cuts only what the edge before it left,
//! at most the vibration's peak-to-peak. (Single regeneration: the bottom is
//! the last edge's, not the lowest of all earlier edges'; the height map's
//! material check under the tip keeps an edge out of a hole it has already
//! cut deeper.)
//!
//! # An edge cuts no more than the material below where the tip met it
//! The descent over a tooth period is the chip only where the edge before cut
//! the bottom it starts from. Where the tip has just reached material (the
//! top face, a hole's bottom after a peck or a dwell, a floor a touch-off
//! feeds onto), the material begins at the height the tip met it, and an edge
//! cuts at most from there down to the tip: `f/N ≤ z_contact − z(t)`. So a
//! tool fed onto the face and stopped 1 µm in (the servo's settling) cuts a
//! 1 µm chip, not the 0.25 mm of its last tooth period's descent through the
//! air above, which gave 72 N of thrust for a touch and a 375 N headline peak
//! for a CAM's `G1 Z0` (the session-24 trial). `z_contact` is the highest
//! stock top under the tip at the first tick it found material, kept while the
//! tip stays in material and feeds down ([`Drilling::load`]); it is forgotten
//! when the tip leaves the material, stops or rises.

use super::stock::Stock;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Reference chip thickness of Kienzle's `k_c1` (1 mm), m.
pub const H_REF_M: f64 = 1e-3;
/// Radial rings over which the tip's engagement is read.
pub const RINGS: usize = 8;
/// Samples per ring.
pub const RING_SAMPLES: usize = 8;
/// Sandvik's ratio of the feed force to the edges' cutting force over `sin κ_r`.
pub const THRUST_RATIO: f64 = 0.5;

/// The drilling model's coefficients and the cutter's point (machine file `drilling`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrillingParams {
    /// Kienzle's specific cutting force at a 1 mm × 1 mm chip, N/m².
    pub kc1_n_per_m2: f64,
    /// Kienzle's exponent `m_c` (0 ≤ m_c < 1).
    pub mc: f64,
    /// Point angle `σ` of the cutter, degrees (180: flat end mill).
    pub point_angle_deg: f64,
}

impl DrillingParams {
    /// Every value in its range; errors name `drilling.<key>`.
    pub fn validate(&self) -> Result<()> {
        if !(self.kc1_n_per_m2.is_finite() && self.kc1_n_per_m2 > 0.0) {
            return Err(Error::param(
                "drilling.kc1_n_per_m2",
                format!("must be > 0, got {}", self.kc1_n_per_m2),
            ));
        }
        if !(self.mc.is_finite() && (0.0..1.0).contains(&self.mc)) {
            return Err(Error::param(
                "drilling.mc",
                format!("must be in [0, 1), got {}", self.mc),
            ));
        }
        let s = self.point_angle_deg;
        if !(s.is_finite() && (60.0..=180.0).contains(&s)) {
            return Err(Error::param(
                "drilling.point_angle_deg",
                format!("must be in [60, 180] degrees, got {s}"),
            ));
        }
        Ok(())
    }

    /// `sin κ_r`, `κ_r = σ/2`.
    #[inline]
    pub fn sin_kr(&self) -> f64 {
        (0.5 * self.point_angle_deg.to_radians()).sin()
    }

    /// Kienzle's specific cutting force `k_c = k_c1 (h/1 mm)^(−m_c)` at the chip `h > 0` (m), N/m².
    #[inline]
    pub fn specific_force(&self, h: f64) -> f64 {
        self.kc1_n_per_m2 * (h / H_REF_M).powf(-self.mc)
    }
}

/// The end edges' load at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EndCut {
    /// Feed force along the tool axis, N (on the tool: pushing it out of the hole, +Z).
    pub thrust_n: f64,
    /// Torque on the spindle, N·m.
    pub torque_nm: f64,
    /// Chip thickness of each edge `(f/N) sin κ_r`, m.
    pub chip_m: f64,
    /// Feed per revolution, m.
    pub feed_per_rev_m: f64,
}

/// Thrust and torque of `teeth` edges of a tool of diameter `d` (m) at the
/// feed `f` per revolution (m), with the tip engaged over the rings' fractions
/// `rings[k] ∈ [0, 1]` (ring `k` the strip `kR/K ≤ r < (k+1)R/K`); all ones
/// is the whole tip, the published formula.
#[inline]
pub fn end_cut(p: &DrillingParams, d: f64, teeth: u32, f: f64, rings: &[f64; RINGS]) -> EndCut {
    if f.is_nan() || f <= 0.0 {
        return EndCut::default();
    }
    let sin_kr = p.sin_kr();
    let h = f / teeth.max(1) as f64 * sin_kr;
    let kc = p.specific_force(h);
    let dr = 0.5 * d / RINGS as f64;
    // ∫ w r dr and ∫ w dr by the midpoint rule (exact for w = const per ring).
    let (mut int_r, mut int_1) = (0.0, 0.0);
    for (k, w) in rings.iter().enumerate() {
        int_r += w * (k as f64 + 0.5) * dr * dr;
        int_1 += w * dr;
    }
    EndCut {
        thrust_n: THRUST_RATIO * sin_kr * kc * f * int_1,
        torque_nm: kc * f * int_r,
        chip_m: h,
        feed_per_rev_m: f,
    }
}

/// Most servo ticks [`TipHeights`] holds (≈ 13 s at 5 kHz: a tooth period
/// of one edge at 4.6 rpm); a longer period is read from the oldest height.
pub const MAX_TIP_HEIGHTS: usize = 1 << 16;

/// The tip's height at each of the last servo ticks, m (a ring): the end
/// edges' chip is the descent since the edge before ([`Drilling::feed_per_rev`]).
#[derive(Debug, Clone)]
pub struct TipHeights {
    z: Vec<f64>,
    /// Index of the newest height.
    newest: usize,
    /// Heights held (≤ `z.len()`).
    len: usize,
}

impl TipHeights {
    /// Room for `ticks` heights (at least 2, at most [`MAX_TIP_HEIGHTS`]).
    pub fn new(ticks: usize) -> Self {
        TipHeights {
            z: vec![0.0; ticks.clamp(2, MAX_TIP_HEIGHTS)],
            newest: 0,
            len: 0,
        }
    }

    /// This tick's height (once a tick, at its start).
    #[inline]
    pub fn push(&mut self, z: f64) {
        self.newest = if self.newest + 1 == self.z.len() {
            0
        } else {
            self.newest + 1
        };
        self.z[self.newest] = z;
        self.len = (self.len + 1).min(self.z.len());
    }

    /// The height `j` ticks before the newest (`j < len`). The index without the
    /// remainder `(newest + n − j) mod n` (a division on every call; three a tick near the
    /// stock): `newest − j` where that is not negative, else one wrap.
    #[inline]
    fn back(&self, j: usize) -> f64 {
        let i = if j <= self.newest {
            self.newest - j
        } else {
            self.newest + self.z.len() - j
        };
        self.z[i]
    }

    /// The descent from `lag` ticks ago (fractional, ≥ 0) to the newest height,
    /// m: linear between the ticks. Where the ring does not reach back that far
    /// (the first ticks of a cutter), the descent over what it holds, scaled to
    /// `lag` (the mean speed over that time); 0 with fewer than two heights.
    #[inline]
    pub fn descent(&self, lag: f64) -> f64 {
        if self.len < 2 || lag.is_nan() || lag <= 0.0 {
            return 0.0;
        }
        let now = self.back(0);
        let reach = (self.len - 1) as f64;
        if lag > reach {
            return (self.back(self.len - 1) - now) * lag / reach;
        }
        let j = lag.floor();
        let w = lag - j;
        let j = j as usize;
        let then = if w == 0.0 {
            self.back(j)
        } else {
            self.back(j) + w * (self.back(j + 1) - self.back(j))
        };
        then - now
    }
}

/// The end-cutting model of a job's cutter: its geometry, the sample
/// offsets at which the tip's engagement is read from the height map, and
/// the tip's recent heights.
#[derive(Debug, Clone)]
pub struct Drilling {
    p: DrillingParams,
    diameter_m: f64,
    teeth: u32,
    /// Thinnest chip an edge cuts, m (`cutting.min_chip_thickness_m`).
    min_chip_m: f64,
    /// (dx, dy) of each ring's samples, m.
    offsets: [[(f64, f64); RING_SAMPLES]; RINGS],
    /// The servo tick, s.
    ts: f64,
    heights: TipHeights,
    /// The stock's top where the tip met material, m (`NaN`: not in material; the
    /// module's "An edge cuts no more than the material below where the tip met it").
    contact_top: f64,
    /// The last speed asked for and its tooth period in ticks, `(rpm's bits, 60/(N|rpm|)/ts)`
    /// ([`Drilling::feed_per_rev`], every tick near the stock: two divisions kept for
    /// the next tick at the same speed).
    lag_at: (u64, f64),
}

impl Drilling {
    /// The model for a cutter of diameter `diameter_m` with `teeth` end edges
    /// that cut no chip thinner than `min_chip_m` (as the periphery: a thinner
    /// chip ploughs over the edge radius; it also keeps the Z servo's µm of
    /// hunting over a bottom already cut out of the thrust), in a job of servo
    /// tick `ts` (s) whose longest tooth period is `tooth_period_max` (s).
    pub fn new(
        p: &DrillingParams,
        diameter_m: f64,
        teeth: u32,
        min_chip_m: f64,
        ts: f64,
        tooth_period_max: f64,
    ) -> Result<Self> {
        p.validate()?;
        if !(ts.is_finite() && ts > 0.0) {
            return Err(Error::input(
                "servo.rate_hz",
                format!("tick must be > 0 s, got {ts}"),
            ));
        }
        let ticks = if tooth_period_max.is_finite() && tooth_period_max > 0.0 {
            (tooth_period_max / ts).ceil().min(MAX_TIP_HEIGHTS as f64) as usize + 2
        } else {
            2
        };
        Ok(Self::build(
            p,
            diameter_m,
            teeth,
            min_chip_m,
            ts,
            TipHeights::new(ticks),
        ))
    }

    /// The same model for another cutter (a tool change): its diameter and end
    /// edges, and no heights yet (its tip is another point).
    pub fn for_cutter(&self, diameter_m: f64, teeth: u32) -> Self {
        let heights = TipHeights::new(self.heights.z.len());
        Self::build(
            &self.p,
            diameter_m,
            teeth,
            self.min_chip_m,
            self.ts,
            heights,
        )
    }

    fn build(
        p: &DrillingParams,
        diameter_m: f64,
        teeth: u32,
        min_chip_m: f64,
        ts: f64,
        heights: TipHeights,
    ) -> Self {
        let r = 0.5 * diameter_m;
        let mut offsets = [[(0.0, 0.0); RING_SAMPLES]; RINGS];
        for (k, ring) in offsets.iter_mut().enumerate() {
            let rk = (k as f64 + 0.5) / RINGS as f64 * r;
            // Each ring turned by half a sample step against the last (no radial alignment).
            let turn = 0.5 * k as f64;
            for (j, o) in ring.iter_mut().enumerate() {
                let a = 2.0 * PI * (j as f64 + turn) / RING_SAMPLES as f64;
                *o = (rk * a.cos(), rk * a.sin());
            }
        }
        Drilling {
            p: *p,
            diameter_m,
            teeth,
            min_chip_m,
            offsets,
            ts,
            heights,
            contact_top: f64::NAN,
            lag_at: (0.0f64.to_bits(), 0.0),
        }
    }

    /// The tip's height at this tick's start, m (once every tick, cutting or not).
    #[inline]
    pub fn record(&mut self, tip_z: f64) {
        self.heights.push(tip_z);
    }

    /// The feed per revolution the end edges cut at `rpm`, m: `N` times the
    /// tip's descent over the last tooth period `60/(N·|rpm|)` (the module's
    /// doc); 0 with the spindle standing. Always inlined: every tick near the
    /// stock calls it, drilling or not, and as a call of its own (compiled
    /// without the AVX2 of its caller) its `floor` was a call into libm.
    #[inline(always)]
    pub fn feed_per_rev(&mut self, rpm: f64) -> f64 {
        if rpm == 0.0 || !rpm.is_finite() {
            return 0.0;
        }
        let n = self.teeth.max(1) as f64;
        if self.lag_at.0 != rpm.to_bits() {
            self.lag_at = (rpm.to_bits(), 60.0 / (n * rpm.abs()) / self.ts);
        }
        n * self.heights.descent(self.lag_at.1)
    }

    /// The coefficients.
    pub fn params(&self) -> &DrillingParams {
        &self.p
    }

    /// The load on the tool whose tip is at `tip` (m) feeding `f` (m) a
    /// revolution down its axis (> 0 into the work; [`Drilling::feed_per_rev`])
    /// with the spindle at `rpm`: each ring cuts over the fraction of its
    /// samples where the stock's top is above the tip, at the feed `f` or, where
    /// the tip met the material less than `f/N` ago, at `N` times its depth below
    /// where it met it (the module's doc). Zero when the tool does not feed down,
    /// its chip is under the minimum, or the spindle stands.
    #[inline]
    pub fn load(&mut self, stock: &Stock, tip: &[f64; 3], f: f64, rpm: f64) -> EndCut {
        if f.is_nan() || f <= 0.0 || rpm == 0.0 {
            self.contact_top = f64::NAN;
            return EndCut::default();
        }
        let n_edges = self.teeth.max(1) as f64;
        if f / n_edges * self.p.sin_kr() < self.min_chip_m {
            return EndCut::default();
        }
        let mut rings = [0.0; RINGS];
        let mut any = false;
        for (w, ring) in rings.iter_mut().zip(&self.offsets) {
            let n = ring
                .iter()
                .filter(|(dx, dy)| stock.top_at(tip[0] + dx, tip[1] + dy) > tip[2])
                .count();
            *w = n as f64 / RING_SAMPLES as f64;
            any |= n > 0;
        }
        if !any {
            self.contact_top = f64::NAN;
            return EndCut::default();
        }
        // Met now, or met where the tip now is above (a stale contact from
        // elsewhere): the material starts at the highest top under the tip. Read
        // again only then (the first tick of a contact), not on every tick in the
        // cut: a running max over the samples is a chain of dependent operations
        // the count above does not have.
        if self.contact_top.is_nan() || self.contact_top < tip[2] {
            self.contact_top = self.highest_top(stock, tip);
        }
        let f = f.min(n_edges * (self.contact_top - tip[2]));
        if f / n_edges * self.p.sin_kr() < self.min_chip_m {
            return EndCut::default();
        }
        end_cut(&self.p, self.diameter_m, self.teeth, f, &rings)
    }

    /// The highest stock top above the tip among the rings' samples, m.
    #[cold]
    fn highest_top(&self, stock: &Stock, tip: &[f64; 3]) -> f64 {
        self.offsets
            .iter()
            .flatten()
            .map(|(dx, dy)| stock.top_at(tip[0] + dx, tip[1] + dy))
            .filter(|&h| h > tip[2])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The tip is away from the stock this tick (no [`Drilling::load`]): the
    /// material it met is forgotten.
    #[inline]
    pub fn away(&mut self) {
        self.contact_top = f64::NAN;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cutting::stock::StockParams;

    fn al() -> DrillingParams {
        DrillingParams {
            kc1_n_per_m2: 800e6,
            mc: 0.25,
            point_angle_deg: 118.0,
        }
    }

    /// Sandvik's drilling formulas in their catalogue units (mm, m/min, kW,
    /// N/mm²), written out independently of the SI code: Ø8 mm HSS drill
    /// (118°) at 0.12 mm/r and 4000 rpm in aged wrought aluminium.
    #[test]
    fn full_tip_matches_sandvik_catalogue_formulas() {
        let (dc, fn_, n) = (8.0_f64, 0.12_f64, 4000.0_f64);
        let kr = 59.0_f64.to_radians();
        let kc = 800.0 * (fn_ * kr.sin() / 2.0).powf(-0.25); // N/mm²
        let vc = PI * dc * n / 1000.0; // m/min
        let pc_kw = fn_ * vc * dc * kc / 240e3;
        let mc_nm = pc_kw * 30e3 / (PI * n);
        let ff_n = 0.5 * kc * (dc / 2.0) * fn_ * kr.sin();
        let e = end_cut(&al(), dc * 1e-3, 2, fn_ * 1e-3, &[1.0; RINGS]);
        assert!(
            (e.torque_nm - mc_nm).abs() < 1e-9 * mc_nm,
            "{} vs {mc_nm}",
            e.torque_nm
        );
        assert!(
            (e.thrust_n - ff_n).abs() < 1e-9 * ff_n,
            "{} vs {ff_n}",
            e.thrust_n
        );
        assert!((e.chip_m - fn_ / 2.0 * kr.sin() * 1e-3).abs() < 1e-15);
        // Magnitudes: h_m = 51 µm, k_c = 1680 N/mm², 1.61 N·m, 346 N, 676 W.
        assert!((kc - 1679.9).abs() < 0.1, "{kc}");
        assert!((e.torque_nm - 1.6127).abs() < 1e-4, "{}", e.torque_nm);
        assert!((e.thrust_n - 345.59).abs() < 0.01, "{}", e.thrust_n);
        assert!((pc_kw - 0.6755).abs() < 1e-4, "{pc_kw}");
    }

    /// A flat end mill (σ = 180°) of N teeth: chip f/N, torque still k_c f D²/8
    /// (the chip area per revolution is f·D/2 whatever N), thrust 0.5 k_c f D/2.
    #[test]
    fn flat_end_mill_plunge() {
        let p = DrillingParams {
            point_angle_deg: 180.0,
            ..al()
        };
        let (d, f) = (6e-3, 200.0 / 6000.0 * 1e-3);
        for n in [2u32, 3, 4] {
            let e = end_cut(&p, d, n, f, &[1.0; RINGS]);
            let kc = 800e6 * (f / n as f64 / 1e-3).powf(-0.25);
            assert!((e.torque_nm - kc * f * d * d / 8.0).abs() < 1e-12);
            assert!((e.thrust_n - 0.5 * kc * f * d / 2.0).abs() < 1e-9);
        }
        // The sample's Ø6 mm 2-flute end mill at F200 S6000: 111 N, 0.33 N·m.
        let e = end_cut(&p, d, 2, f, &[1.0; RINGS]);
        assert!((e.thrust_n - 111.2).abs() < 0.5, "{}", e.thrust_n);
        assert!((e.torque_nm - 0.334).abs() < 0.002, "{}", e.torque_nm);
    }

    /// An annulus `r_i..r_o` (a pilot hole of radius r_i): torque
    /// k_c f (r_o² − r_i²)/2, thrust 0.5 sin κ_r k_c f (r_o − r_i).
    #[test]
    fn partial_tip_is_the_annulus_integral() {
        let (d, f) = (8e-3, 1e-4);
        let mut rings = [1.0; RINGS];
        rings[..2].fill(0.0); // pilot of radius R/4
        let e = end_cut(&al(), d, 2, f, &rings);
        let (ro, ri) = (4e-3, 1e-3);
        let kc = al().specific_force(f / 2.0 * al().sin_kr());
        assert!((e.torque_nm - kc * f * (ro * ro - ri * ri) / 2.0).abs() < 1e-12);
        assert!((e.thrust_n - 0.5 * al().sin_kr() * kc * f * (ro - ri)).abs() < 1e-9);
        assert_eq!(end_cut(&al(), d, 2, 0.0, &rings), EndCut::default());
        assert_eq!(end_cut(&al(), d, 2, -1e-4, &rings), EndCut::default());
    }

    /// Read from a height map: the whole tip over solid stock is the closed
    /// form; over a drilled hole of the same diameter, nothing; half the tip
    /// over the block's edge, half the thrust.
    #[test]
    fn load_reads_the_tip_engagement_from_the_stock() {
        let mut stock = Stock::new(&StockParams {
            min_m: [0.0, 0.0, -0.01],
            max_m: [0.02, 0.02, 0.0],
            cell_m: 5e-5,
        })
        .unwrap();
        let p = al();
        let mut dr = Drilling::new(&p, 6e-3, 2, 1e-6, 2e-4, 0.01).unwrap();
        let rpm = 6000.0;
        let f = 200.0 / rpm * 1e-3; // F200 S6000: mm a revolution
        let full = end_cut(&p, 6e-3, 2, f, &[1.0; RINGS]);
        let e = dr.load(&stock, &[0.01, 0.01, -0.001], f, rpm);
        assert_eq!(e, full);
        assert_eq!(
            dr.load(&stock, &[0.01, 0.01, -0.001], -f, rpm),
            EndCut::default()
        );
        assert_eq!(
            dr.load(&stock, &[0.01, 0.01, -0.001], f, 0.0),
            EndCut::default()
        );
        // A chip under the minimum (µm of servo hunting) ploughs: nothing.
        assert_eq!(
            dr.load(&stock, &[0.01, 0.01, -0.001], 1e-6, rpm),
            EndCut::default()
        );
        dr.away();
        stock.remove_disk(0.01, 0.01, 3.2e-3, -0.002);
        assert_eq!(
            dr.load(&stock, &[0.01, 0.01, -0.0015], f, rpm),
            EndCut::default()
        );
        // Centred on the block's X = 0 face: half of every ring over material.
        dr.away();
        let e = dr.load(&stock, &[0.0, 0.015, -0.001], f, rpm);
        assert!((e.thrust_n - 0.5 * full.thrust_n).abs() < 1e-9 * full.thrust_n);
        // Another cutter (a tool change): Ø4 mm, 3 edges.
        let e = dr
            .for_cutter(4e-3, 3)
            .load(&stock, &[0.015, 0.005, -0.001], f, rpm);
        assert_eq!(e, end_cut(&p, 4e-3, 3, f, &[1.0; RINGS]));
    }

    /// A tip fed onto the top face and stopped `d` below it: each edge cuts `d`,
    /// the closed form at the feed `N·d` a revolution, however fast it came down
    /// (F500 S1000: 0.5 mm a revolution through the air); as it feeds on, the
    /// chip grows with its depth below the face until it is the feed's `f/N`;
    /// once away, the next contact starts again from the top it finds.
    #[test]
    fn an_edge_cuts_only_below_where_the_tip_met_the_material() {
        let stock = Stock::new(&StockParams {
            min_m: [0.0, 0.0, -0.01],
            max_m: [0.02, 0.02, 0.0],
            cell_m: 5e-5,
        })
        .unwrap();
        let p = al();
        let mut dr = Drilling::new(&p, 6e-3, 2, 1e-6, 2e-4, 0.1).unwrap();
        let f = 0.5e-3;
        let at = |z: f64| [0.01, 0.01, z];
        let touch = dr.load(&stock, &at(-1.5e-6), f, 1000.0);
        let closed = end_cut(&p, 6e-3, 2, 2.0 * 1.5e-6, &[1.0; RINGS]);
        assert!((touch.thrust_n - closed.thrust_n).abs() < 1e-9 * closed.thrust_n);
        assert!((touch.chip_m - 1.5e-6 * p.sin_kr()).abs() < 1e-15);
        // 0.1 mm in: 0.1 mm an edge (< 0.25 mm); 0.3 mm in: the feed's 0.25 mm.
        let e = dr.load(&stock, &at(-1e-4), f, 1000.0);
        assert!(
            (e.feed_per_rev_m - 2e-4).abs() < 1e-12,
            "{}",
            e.feed_per_rev_m
        );
        let e = dr.load(&stock, &at(-3e-4), f, 1000.0);
        assert_eq!(e, end_cut(&p, 6e-3, 2, f, &[1.0; RINGS]));
        // Rising forgets the contact; so does leaving the stock.
        assert_eq!(dr.load(&stock, &at(-3e-4), -f, 1000.0), EndCut::default());
        let again = dr.load(&stock, &at(-1.5e-6), f, 1000.0);
        assert_eq!(again, touch);
        // A contact left from a lower floor elsewhere (a hole's bottom 5 mm down,
        // not forgotten) is not the top found on the face.
        let mut holed = stock.clone();
        holed.remove_disk(0.005, 0.005, 3.2e-3, -5e-3);
        dr.away();
        let bottom = dr.load(&holed, &[0.005, 0.005, -5e-3 - 1.5e-6], f, 1000.0);
        // The map holds heights as f32: the bottom is −5 mm to 10⁻¹⁰ m.
        let depth = (-5e-3f32) as f64 + 5e-3 + 1.5e-6;
        let at_bottom = end_cut(&p, 6e-3, 2, 2.0 * depth, &[1.0; RINGS]);
        assert!((bottom.thrust_n - at_bottom.thrust_n).abs() < 1e-9 * at_bottom.thrust_n);
        let e = dr.load(&holed, &[0.015, 0.015, -1.5e-6], f, 1000.0);
        assert!((e.thrust_n - closed.thrust_n).abs() < 1e-9 * closed.thrust_n);
    }

    /// A steady descent at `v` (m/s) gives the catalogue's feed per revolution
    /// `60 v/n` whatever the tooth period's fraction of a tick; a vibration
    /// gives at most `N` times its peak-to-peak, not `60 v̂/n` of its speed.
    #[test]
    fn feed_per_rev_is_the_descent_over_a_tooth_period() {
        let ts = 2e-4;
        for (rpm, teeth) in [(6000.0, 2u32), (1000.0, 2), (7321.0, 3), (24000.0, 4)] {
            let mut dr =
                Drilling::new(&al(), 6e-3, teeth, 1e-6, ts, 60.0 / (teeth as f64 * rpm)).unwrap();
            let v = 3.3e-3; // F200
            for k in 0..400 {
                dr.record(-v * k as f64 * ts);
            }
            let f = dr.feed_per_rev(rpm);
            let want = 60.0 * v / rpm;
            assert!(
                (f - want).abs() < 1e-12 * want.max(1e-9),
                "{rpm} {teeth}: {f} vs {want}"
            );
            assert_eq!(dr.feed_per_rev(0.0), 0.0);
            assert!((dr.feed_per_rev(-rpm) - want).abs() < 1e-12 * want);
        }
        // The Z drive vibrating ±2 µm at 716.7 Hz about a standing tip, S1000, two
        // edges (tooth period 30 ms = 150 ticks, 21.5 vibration periods): its speed
        // peaks at 9.0 mm/s, a "feed" of 0.54 mm a revolution read from the speed;
        // the descent over a tooth period is at most the 4 µm peak-to-peak (reached
        // here, half a period apart), so f ≤ 8 µm.
        let (a, w, rpm) = (2e-6, 2.0 * PI * 716.7, 1000.0);
        let mut dr = Drilling::new(&al(), 6e-3, 2, 1e-6, ts, 0.03).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let t = k as f64 * ts;
            dr.record(a * (w * t).sin());
            if k > 200 {
                worst = worst.max(dr.feed_per_rev(rpm));
            }
        }
        assert!(worst <= 2.0 * 2.0 * a * (1.0 + 1e-12), "{worst}");
        assert!(worst > 2.0 * a, "{worst}"); // it does see the vibration
        assert!(60.0 * a * w / rpm > 0.5e-3);
    }

    /// The first ticks of a cutter: with fewer heights than a tooth period the
    /// descent over what the ring holds, scaled to the period (the mean speed);
    /// none with one height. A tool change starts the ring again.
    #[test]
    fn a_short_ring_scales_its_descent() {
        let (ts, rpm) = (2e-4, 1000.0); // two edges: 150 ticks a tooth
        let mut dr = Drilling::new(&al(), 6e-3, 2, 1e-6, ts, 0.03).unwrap();
        assert_eq!(dr.feed_per_rev(rpm), 0.0);
        dr.record(0.0);
        assert_eq!(dr.feed_per_rev(rpm), 0.0);
        let v = 1e-3;
        for k in 1..11 {
            dr.record(-v * k as f64 * ts);
        }
        let want = 60.0 * v / rpm;
        assert!((dr.feed_per_rev(rpm) - want).abs() < 1e-12 * want);
        let mut other = dr.for_cutter(4e-3, 3);
        assert_eq!(other.feed_per_rev(rpm), 0.0);
        // A period longer than the ring holds (held to MAX_TIP_HEIGHTS ticks):
        // the oldest height, scaled.
        let mut slow = Drilling::new(&al(), 6e-3, 1, 1e-6, ts, 1e9).unwrap();
        assert_eq!(slow.heights.z.len(), MAX_TIP_HEIGHTS);
        for k in 0..MAX_TIP_HEIGHTS + 10 {
            slow.record(-v * k as f64 * ts);
        }
        let rpm = 0.1; // 600 s a revolution
        let want = 60.0 * v / rpm;
        assert!((slow.feed_per_rev(rpm) - want).abs() < 1e-9 * want);
    }

    #[test]
    fn bad_values_name_the_key() {
        for (bad, key) in [
            (
                DrillingParams {
                    kc1_n_per_m2: 0.0,
                    ..al()
                },
                "drilling.kc1_n_per_m2: must be > 0",
            ),
            (
                DrillingParams { mc: 1.0, ..al() },
                "drilling.mc: must be in [0, 1)",
            ),
            (
                DrillingParams {
                    point_angle_deg: 200.0,
                    ..al()
                },
                "drilling.point_angle_deg: must be in [60, 180]",
            ),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.starts_with(key), "{e}");
        }
    }
}
