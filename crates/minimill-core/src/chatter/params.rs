//! Parameters of the regenerative milling model and their validation.
//!
//! The model is the standard one-degree-of-freedom milling benchmark of
//! Insperger & Stépán (2002, 2004) and Bayly et al. (2003): one flexible mode of
//! the tool in the feed direction `x`, excited by the cutting force of eq. (12)
//! of the seed paper with the regenerative chip thickness of eq. (13).
//!
//! Every constructor checks its numbers and names the offending parameter in
//! the error, so that bad input never turns into NaN further down.

use crate::cutting::force::Material;
use crate::cutting::tool::Tool;
use serde::Deserialize;
use std::f64::consts::PI;

/// A parameter outside its physical range: the crate's one error type
/// ([`crate::error::Error`]), naming the parameter as the Python API spells
/// it (`radial_immersion: must be in (0, 1], got 2`).
pub type ChatterError = crate::error::Error;

pub(crate) fn invalid(param: &'static str, message: String) -> ChatterError {
    crate::error::Error::param(param, message)
}

/// `value` must be finite and strictly positive.
pub(crate) fn check_positive(param: &'static str, value: f64) -> Result<f64, ChatterError> {
    if !value.is_finite() {
        return Err(invalid(param, format!("must be finite, got {value}")));
    }
    if value <= 0.0 {
        return Err(invalid(param, format!("must be > 0, got {value}")));
    }
    Ok(value)
}

/// `value` must be finite and not negative.
pub(crate) fn check_non_negative(param: &'static str, value: f64) -> Result<f64, ChatterError> {
    if !value.is_finite() {
        return Err(invalid(param, format!("must be finite, got {value}")));
    }
    if value < 0.0 {
        return Err(invalid(param, format!("must be >= 0, got {value}")));
    }
    Ok(value)
}

/// One structural mode of the tool in the feed direction:
/// `m ẍ + 2 ζ ω_n m ẋ + ω_n² m x = F_x`.
///
/// Read from Python (`minimill.chatter.ModalParams` as a dict) through its
/// serde derive, then checked by [`ModalParams::validated`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalParams {
    /// Modal mass `m`, kg.
    pub mass_kg: f64,
    /// Undamped natural frequency `f_n = ω_n / 2π`, Hz.
    pub natural_freq_hz: f64,
    /// Relative damping `ζ` (dimensionless).
    pub damping_ratio: f64,
}

impl ModalParams {
    /// Validated mode: mass and frequency finite and > 0, damping finite and >= 0.
    pub fn new(
        mass_kg: f64,
        natural_freq_hz: f64,
        damping_ratio: f64,
    ) -> Result<Self, ChatterError> {
        Ok(Self {
            mass_kg: check_positive("mass_kg", mass_kg)?,
            natural_freq_hz: check_positive("natural_freq_hz", natural_freq_hz)?,
            damping_ratio: check_non_negative("damping_ratio", damping_ratio)?,
        })
    }

    /// The same mode, checked as [`ModalParams::new`] checks it (after serde).
    pub fn validated(self) -> Result<Self, ChatterError> {
        Self::new(self.mass_kg, self.natural_freq_hz, self.damping_ratio)
    }

    /// The benchmark mode of Insperger & Stépán / Bayly et al.:
    /// m = 0.03993 kg, f_n = 922 Hz, ζ = 0.011.
    pub fn benchmark() -> Self {
        Self {
            mass_kg: 0.03993,
            natural_freq_hz: 922.0,
            damping_ratio: 0.011,
        }
    }

    /// Angular natural frequency `ω_n`, rad/s.
    pub fn omega_n(&self) -> f64 {
        2.0 * PI * self.natural_freq_hz
    }

    /// Modal stiffness `k = m ω_n²`, N/m.
    pub fn stiffness(&self) -> f64 {
        self.mass_kg * self.omega_n() * self.omega_n()
    }
}

/// Up milling (the tooth enters at zero chip thickness, φ_en = 0) or down
/// milling (the tooth exits at zero chip thickness, φ_ex = π).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Milling {
    /// Conventional milling: cut from φ = 0 to φ_ex = arccos(1 − 2 a/D).
    Up,
    /// Climb milling: cut from φ_en = arccos(2 a/D − 1) to φ = π.
    Down,
}

impl Milling {
    /// Parses `"up"` or `"down"` (the Python spelling).
    pub fn parse(text: &str) -> Result<Self, ChatterError> {
        match text {
            "up" => Ok(Milling::Up),
            "down" => Ok(Milling::Down),
            other => Err(invalid(
                "milling",
                format!("must be \"up\" or \"down\", got {other:?}"),
            )),
        }
    }
}

/// Tool and material of the cut: `N` equally spaced straight teeth, the
/// mechanistic coefficients of eq. (12) and the radial immersion `a/D`.
///
/// Read from Python (`minimill.chatter.CutParams` as a dict) through its
/// serde derive, then checked by [`CutParams::validated`].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CutParams {
    /// Number of teeth `N` (>= 1).
    pub teeth: u32,
    /// Tangential cutting coefficient `K_t`, N/m².
    pub kt_n_per_m2: f64,
    /// Radial (normal) cutting coefficient `K_r = K_n`, N/m².
    pub kr_n_per_m2: f64,
    /// Radial immersion `a/D` in (0, 1].
    pub radial_immersion: f64,
    /// Up or down milling.
    pub milling: Milling,
    /// Process-damping coefficient `C`, N/m
    /// ([`crate::cutting::force::process_damping_force`]); 0 (the default): none.
    #[serde(default)]
    pub process_damping_n_per_m: f64,
    /// Cutter diameter `D`, m: sets the cutting speed `V_c = π D n / 60` of the
    /// process damping (needed only when `process_damping_n_per_m > 0`; 0: unset).
    #[serde(default)]
    pub diameter_m: f64,
    /// Tangential edge coefficient `K_Te` of eq. (12)'s edge terms, N/m (0, the
    /// default: none). See [`CutParams::with_edge_force`].
    #[serde(default)]
    pub edge_kte_n_per_m: f64,
    /// Radial edge coefficient `K_Re`, N/m (0: none).
    #[serde(default)]
    pub edge_kre_n_per_m: f64,
    /// Feed per tooth `f_z`, m: sets how far the vibration moves a tooth's end of
    /// cut at zero chip (0, the default: the edge terms left out).
    #[serde(default)]
    pub feed_per_tooth_m: f64,
}

impl CutParams {
    /// Validated cut. `teeth` is taken as a signed integer so that zero and
    /// negative counts from Python are reported, not wrapped.
    pub fn new(
        teeth: i64,
        kt_n_per_m2: f64,
        kr_n_per_m2: f64,
        radial_immersion: f64,
        milling: Milling,
    ) -> Result<Self, ChatterError> {
        if teeth <= 0 {
            return Err(invalid("teeth", format!("must be >= 1, got {teeth}")));
        }
        if teeth > 1000 {
            return Err(invalid("teeth", format!("must be <= 1000, got {teeth}")));
        }
        if !radial_immersion.is_finite() || radial_immersion <= 0.0 || radial_immersion > 1.0 {
            return Err(invalid(
                "radial_immersion",
                format!("must be in (0, 1], got {radial_immersion}"),
            ));
        }
        Ok(Self {
            teeth: teeth as u32,
            kt_n_per_m2: check_positive("kt_n_per_m2", kt_n_per_m2)?,
            kr_n_per_m2: check_non_negative("kr_n_per_m2", kr_n_per_m2)?,
            radial_immersion,
            milling,
            process_damping_n_per_m: 0.0,
            diameter_m: 0.0,
            edge_kte_n_per_m: 0.0,
            edge_kre_n_per_m: 0.0,
            feed_per_tooth_m: 0.0,
        })
    }

    /// The same cut with the process damping `C` (N/m) of a cutter of diameter
    /// `diameter_m` (m); `C` finite and >= 0, the diameter > 0 when `C > 0`.
    pub fn with_process_damping(
        self,
        process_damping_n_per_m: f64,
        diameter_m: f64,
    ) -> Result<Self, ChatterError> {
        let c = check_non_negative("process_damping_n_per_m", process_damping_n_per_m)?;
        if !(diameter_m.is_finite() && diameter_m >= 0.0) {
            return Err(invalid(
                "diameter_m",
                format!("must be finite and >= 0, got {diameter_m}"),
            ));
        }
        if c > 0.0 && diameter_m <= 0.0 {
            return Err(invalid(
                "diameter_m",
                format!(
                    "must be > 0 with process_damping_n_per_m = {c} (it sets the cutting speed), \
                     got {diameter_m}"
                ),
            ));
        }
        Ok(Self {
            process_damping_n_per_m: c,
            diameter_m,
            ..self
        })
    }

    /// The same cut with eq. (12)'s edge terms `K_Te b`, `K_Re b` (N/m) at the
    /// feed per tooth `feed_per_tooth_m` (m), all finite and `>= 0`. A feed of 0
    /// leaves the term out (the classical lobes, which do not depend on the feed).
    ///
    /// # Why the lobes need the feed
    /// The edge force does not grow with the chip, so it drops out of the
    /// linearised force inside the cut. It acts at the end of the cut where the
    /// chip is zero (φ = 0 in up milling, φ = π in down milling, both in a
    /// slot): the tooth cuts while `h = f_z sin φ + n·Δ > 0`, so the vibration's
    /// advance over a tooth period `Δ` moves that end by `n·Δ / (f_z |cos φ|)`
    /// and the edge force `b e(φ)` acts that much longer. Over a tooth pass this
    /// is the impulse `(b / (f_z Ω)) e nᵀ Δ`, of which half acts (the end can
    /// only move inwards: [`super::engagement::arc_end_jumps`]), of the order of
    /// the shear term's `K_T b Δ τ` when `K_Te / f_z` is of the order of `K_T`:
    /// the default aluminium's 27.7 N/mm over 0.04 mm is 0.9 of its 767 N/mm².
    /// The wall's end of the cut (the stock's edge) moves with the vibration
    /// itself, not with `Δ`: left out (about 0.04 of the pulse at a/D 0.25 and
    /// 0.05 mm a tooth; see `arc_end_jumps`).
    pub fn with_edge_force(
        self,
        edge_kte_n_per_m: f64,
        edge_kre_n_per_m: f64,
        feed_per_tooth_m: f64,
    ) -> Result<Self, ChatterError> {
        let kte = check_non_negative("edge_kte_n_per_m", edge_kte_n_per_m)?;
        let kre = check_non_negative("edge_kre_n_per_m", edge_kre_n_per_m)?;
        let fz = check_non_negative("feed_per_tooth_m", feed_per_tooth_m)?;
        Ok(Self {
            edge_kte_n_per_m: kte,
            edge_kre_n_per_m: kre,
            feed_per_tooth_m: fz,
            ..self
        })
    }

    /// `true` when the edge force's end-of-cut term is on (an edge coefficient and a feed).
    pub fn has_edge_force(&self) -> bool {
        (self.edge_kte_n_per_m > 0.0 || self.edge_kre_n_per_m > 0.0) && self.feed_per_tooth_m > 0.0
    }

    /// `C / V_c` at `rpm` (N·s/m²), the gain of the process damping
    /// ([`crate::cutting::force::process_damping_force`]); 0 without it.
    pub fn process_damping_gain(&self, rpm: f64) -> f64 {
        if self.process_damping_n_per_m > 0.0 {
            self.process_damping_n_per_m
                / crate::cutting::force::cutting_speed(self.diameter_m, rpm)
        } else {
            0.0
        }
    }

    /// The same cut, checked as [`CutParams::new`] checks it (after serde).
    pub fn validated(self) -> Result<Self, ChatterError> {
        Self::new(
            i64::from(self.teeth),
            self.kt_n_per_m2,
            self.kr_n_per_m2,
            self.radial_immersion,
            self.milling,
        )?
        .with_process_damping(self.process_damping_n_per_m, self.diameter_m)?
        .with_edge_force(
            self.edge_kte_n_per_m,
            self.edge_kre_n_per_m,
            self.feed_per_tooth_m,
        )
    }

    /// The benchmark cut: two teeth, K_t = 6e8 N/m², K_n = 2e8 N/m².
    pub fn benchmark(radial_immersion: f64, milling: Milling) -> Self {
        Self {
            teeth: 2,
            kt_n_per_m2: 6e8,
            kr_n_per_m2: 2e8,
            radial_immersion,
            milling,
            process_damping_n_per_m: 0.0,
            diameter_m: 0.0,
            edge_kte_n_per_m: 0.0,
            edge_kre_n_per_m: 0.0,
            feed_per_tooth_m: 0.0,
        }
    }

    /// Entry and exit angles `(φ_en, φ_ex)` of a tooth, rad, measured from the
    /// direction normal to the feed so that a tooth at `φ` removes a chip of
    /// thickness `f_z sin φ`.
    pub fn engagement_angles(&self) -> (f64, f64) {
        let a = self.radial_immersion;
        match self.milling {
            Milling::Up => (0.0, (1.0 - 2.0 * a).clamp(-1.0, 1.0).acos()),
            Milling::Down => ((2.0 * a - 1.0).clamp(-1.0, 1.0).acos(), PI),
        }
    }

    /// Tooth-passing period `τ = 60 / (N · rpm)`, s (rpm already validated):
    /// the job's cutter's ([`Tool::tooth_period`]).
    pub fn tooth_period(&self, rpm: f64) -> f64 {
        self.tool().tooth_period(rpm)
    }

    /// The cutter of the job's cutting process with these teeth (the
    /// diameter and flute length do not enter the 1-DOF model).
    pub fn tool(&self) -> Tool {
        Tool {
            diameter_m: 1.0,
            teeth: self.teeth,
            flute_length_m: 1.0,
        }
    }

    /// The eq. (12) coefficients as the job's cutting process holds them
    /// (shearing terms only: inside the cut the lobes are linear in the chip;
    /// the edge terms act at the cut's end, [`CutParams::edge_material`]), with
    /// the process damping.
    pub fn material(&self) -> Material {
        Material {
            kt_n_per_m2: self.kt_n_per_m2,
            kr_n_per_m2: self.kr_n_per_m2,
            ka_n_per_m2: 0.0,
            edge_kte_n_per_m: 0.0,
            edge_kre_n_per_m: 0.0,
            edge_kae_n_per_m: 0.0,
            process_damping_n_per_m: self.process_damping_n_per_m,
        }
    }

    /// The edge terms alone as the job's material (`K_Te`, `K_Re`; every
    /// shearing coefficient 0): `tooth_force` of it at a unit chip and depth is
    /// the edge force `e(φ)` per unit depth.
    pub fn edge_material(&self) -> Material {
        Material {
            kt_n_per_m2: 0.0,
            kr_n_per_m2: 0.0,
            ka_n_per_m2: 0.0,
            edge_kte_n_per_m: self.edge_kte_n_per_m,
            edge_kre_n_per_m: self.edge_kre_n_per_m,
            edge_kae_n_per_m: 0.0,
            process_damping_n_per_m: 0.0,
        }
    }
}

/// Spindle speed must be finite and > 0 (a stopped spindle has no lobes).
pub fn check_rpm(rpm: f64) -> Result<f64, ChatterError> {
    check_positive("rpm", rpm)
}

/// Axial depth of cut must be finite and >= 0.
pub fn check_depth(depth_m: f64) -> Result<f64, ChatterError> {
    check_non_negative("depth", depth_m)
}
