//! The cutter: a flat end mill with `N` equally spaced straight teeth.
//!
//! Tooth `j` sits at the angle `θ_j = θ_0 + j Δ`, `Δ = 2π/N`, of the spindle
//! (measured counter-clockwise from +X, seen from above); its cutting point
//! is on the periphery, at radius `R = D/2` from the tool axis. The flutes
//! reach `flute_length_m` above the tip: material above that is not cut by the
//! teeth (the shank would rub; we do not model it).
//!
//! The seed's eq. (12) is written for straight teeth: the helix angle is not
//! modelled (a helix spreads each tooth's entry over the axial depth, which
//! smooths the force but leaves its mean and the stability limit of the
//! zeroth-order model unchanged).

use crate::error::{Error, Result};
use crate::params::{ComplianceModel, ComplianceParams};
use std::f64::consts::PI;

/// Tool geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tool {
    /// Diameter `D`, m.
    pub diameter_m: f64,
    /// Number of teeth `N` (≥ 1).
    pub teeth: u32,
    /// Length of the flutes above the tip, m.
    pub flute_length_m: f64,
}

impl Tool {
    /// Validated tool. `teeth` is signed so that zero and negative counts from
    /// a configuration are reported, not wrapped. Errors name `tool.<key>`.
    pub fn new(diameter_m: f64, teeth: i64, flute_length_m: f64) -> Result<Self> {
        if !(diameter_m.is_finite() && diameter_m > 0.0) {
            return Err(Error::param(
                "tool.diameter_m",
                format!("must be > 0, got {diameter_m}"),
            ));
        }
        if teeth <= 0 {
            return Err(Error::param(
                "tool.teeth",
                format!("must be >= 1, got {teeth}"),
            ));
        }
        if teeth > 64 {
            return Err(Error::param(
                "tool.teeth",
                format!("must be <= 64, got {teeth}"),
            ));
        }
        if !(flute_length_m.is_finite() && flute_length_m > 0.0) {
            return Err(Error::param(
                "tool.flute_length_m",
                format!("must be > 0, got {flute_length_m}"),
            ));
        }
        Ok(Tool {
            diameter_m,
            teeth: teeth as u32,
            flute_length_m,
        })
    }

    /// Radius `R = D/2`, m.
    #[inline]
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter_m
    }

    /// Tooth pitch `Δ = 2π/N`, rad.
    #[inline]
    pub fn pitch(&self) -> f64 {
        2.0 * PI / self.teeth as f64
    }

    /// Tooth-passing period `T = 60/(N·|rpm|)`, s (DESIGN.md: the seed's
    /// `2π/Ω` is the single-tooth case). Infinite when the spindle stands.
    #[inline]
    pub fn tooth_period(&self, rpm: f64) -> f64 {
        60.0 / (self.teeth as f64 * rpm.abs())
    }
}

/// What the cutter survives: the end mill as a cantilever of its fluted
/// section clamped in the collet, loaded at the tip by the cutting force.
///
/// # Derivation
/// A solid round section of diameter `d` has `I = π d⁴/64`; a cantilever of
/// length `L` (the stick-out) with the force `F` at its tip bends with the
/// moment `M = F L` at the clamp, where the outer fibre carries
/// `σ = M (d/2)/I = 32 F L/(π d³)`, and deflects by `δ = F L³/(3 E I)`
/// (stiffness `k = 3EI/L³`). The flutes cut into the section: a two-flute
/// end mill bends like a round bar of about `0.8 D` (the equivalent diameter
/// of fluted tools, Kops & Vo, CIRP Annals 39, 1990), used here for both.
/// Carbide breaks in bending at its transverse rupture strength `σ_TRS`
/// (WC–10 % Co: ≈ 3.5–4 GPa, ISO 3327 test bars; 3.0 GPa for a margin on the
/// grade); with a safety factor `S` the largest force the tool survives is
///
/// ```text
/// F_max = π d³ σ_TRS / (32 L S),     δ_max = F_max / k.
/// ```
///
/// A Ø6 mm tool at 20 mm stick-out (`d = 4.8 mm`, S = 2): `F_max ≈ 814 N`,
/// `k ≈ 5.9 N/µm`, `δ_max ≈ 0.14 mm`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolStrength {
    /// Stick-out from the collet face to the tip, m.
    pub stick_out_m: f64,
    /// Young's modulus of the tool material, Pa.
    pub youngs_modulus_pa: f64,
    /// Transverse rupture strength, Pa.
    pub rupture_strength_pa: f64,
    /// Safety factor on the rupture strength (≥ 1).
    pub safety_factor: f64,
}

/// Equivalent bending diameter of a fluted end mill over its diameter.
pub const FLUTED_DIAMETER_RATIO: f64 = 0.8;

impl ToolStrength {
    /// Every value finite and positive, the safety factor ≥ 1; errors name `tool.<key>`.
    pub fn validate(&self) -> Result<()> {
        for (key, v) in [
            ("tool.stick_out_m", self.stick_out_m),
            ("tool.youngs_modulus_pa", self.youngs_modulus_pa),
            ("tool.rupture_strength_pa", self.rupture_strength_pa),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::param(key, format!("must be > 0, got {v}")));
            }
        }
        if !(self.safety_factor.is_finite() && self.safety_factor >= 1.0) {
            return Err(Error::param(
                "tool.safety_factor",
                format!("must be >= 1, got {}", self.safety_factor),
            ));
        }
        Ok(())
    }

    /// Second moment of area of the equivalent section, m⁴.
    fn inertia(&self, tool: &Tool) -> f64 {
        let d = FLUTED_DIAMETER_RATIO * tool.diameter_m;
        PI * d.powi(4) / 64.0
    }

    /// Bending stiffness at the tip `k = 3EI/L³`, N/m.
    pub fn stiffness_n_per_m(&self, tool: &Tool) -> f64 {
        3.0 * self.youngs_modulus_pa * self.inertia(tool) / self.stick_out_m.powi(3)
    }

    /// Largest tip force the tool survives, `π d³ σ_TRS/(32 L S)`, N.
    pub fn force_limit_n(&self, tool: &Tool) -> f64 {
        let d = FLUTED_DIAMETER_RATIO * tool.diameter_m;
        PI * d.powi(3) * self.rupture_strength_pa / (32.0 * self.stick_out_m * self.safety_factor)
    }

    /// Tip deflection at the force limit, m.
    pub fn deflection_limit_m(&self, tool: &Tool) -> f64 {
        self.force_limit_n(tool) / self.stiffness_n_per_m(tool)
    }
}

/// One cutter of a job's set (the tool in the spindle between two tool
/// changes): its geometry, what it survives, and its length `L` (the tool
/// table's, what `G43 H` adds to Z), m. The machine positions the spindle;
/// the tool's tip is `L` below it (the machine's own `tool` has `L = 0`: its
/// tip is the spindle's reference point), so a cutter cuts at the sled's Z
/// less its length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cutter {
    pub tool: Tool,
    pub strength: ToolStrength,
    pub length_m: f64,
}

impl Cutter {
    /// This cutter's bending mode in one direction, given `mode`, the mode of
    /// the machine's own tool `reference` (its `compliance` section: computed
    /// from the beam formulas by default, or measured by a tap test).
    ///
    /// Both are clamped–free beams of their fluted section `d = 0.8 D` at
    /// their stick-out `L`, in the same holder, so the ratios follow from the
    /// beam alone and a measured mode of the machine's tool stays exact:
    /// - stiffness at the tip `k = 3EI/L³`, `I = πd⁴/64`: `k'/k` is the ratio
    ///   of [`ToolStrength::stiffness_n_per_m`];
    /// - modal mass, Rayleigh's tip mass of the static deflection shape
    ///   `m = (33/140) ρ A L`, `A = πd²/4`, the same carbide: `m'/m = (d'/d)² L'/L`;
    /// - the damping ratio `ζ = c/(2√(km))` stays (the collet joint supplies
    ///   most of it): `c' = c √(k'm'/(km))`.
    ///
    /// So `f_n ∝ √(k/m) ∝ d/L²`: a Ø2 mm tool at the Ø6 mm tool's 20 mm
    /// bends at a third of its 11 kHz, with 1/81 of its stiffness. For the
    /// reference itself every ratio is exactly 1 and the mode is `mode`, bit
    /// for bit. A model other than `modal` is returned as it is.
    pub fn scaled_mode(&self, mode: &ComplianceParams, reference: &Cutter) -> ComplianceParams {
        if mode.model != ComplianceModel::Modal {
            return mode.clone();
        }
        let k_ratio = self.strength.stiffness_n_per_m(&self.tool)
            / reference.strength.stiffness_n_per_m(&reference.tool);
        let (d, d_ref) = (self.tool.diameter_m, reference.tool.diameter_m);
        let m_ratio =
            (d * d * self.strength.stick_out_m) / (d_ref * d_ref * reference.strength.stick_out_m);
        ComplianceParams {
            model: mode.model,
            stiffness_n_per_m: mode.stiffness_n_per_m * k_ratio,
            damping_n_s_per_m: mode.damping_n_s_per_m * (k_ratio * m_ratio).sqrt(),
            mass_kg: mode.mass_kg * m_ratio,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strength_of_a_6mm_tool_matches_the_beam_formulas() {
        // σ = M c / I at the clamp with M = F L, c = d/2, I = π d⁴/64; δ = F L³/(3EI).
        let t = Tool::new(6e-3, 2, 0.015).unwrap();
        let s = ToolStrength {
            stick_out_m: 0.02,
            youngs_modulus_pa: 600e9,
            rupture_strength_pa: 3.0e9,
            safety_factor: 2.0,
        };
        let d: f64 = 4.8e-3;
        let i = PI * d.powi(4) / 64.0;
        let f = s.force_limit_n(&t);
        let sigma = f * 0.02 * (d / 2.0) / i;
        assert!((sigma - 1.5e9).abs() < 1e-6 * 1.5e9, "{sigma}");
        assert!((f - 814.3).abs() < 0.5, "{f}");
        let k = s.stiffness_n_per_m(&t);
        assert!((f / k - f * 0.02f64.powi(3) / (3.0 * 600e9 * i)).abs() < 1e-15);
        assert!(s.validate().is_ok());
        let bad = ToolStrength {
            safety_factor: 0.5,
            ..s
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("tool.safety_factor: must be >= 1"));
    }

    #[test]
    fn a_cutters_mode_scales_from_the_machine_tools_by_the_beam_formulas() {
        let strength = ToolStrength {
            stick_out_m: 0.02,
            youngs_modulus_pa: 600e9,
            rupture_strength_pa: 3.0e9,
            safety_factor: 2.0,
        };
        let cutter = |d: f64, l: f64| Cutter {
            tool: Tool::new(d, 2, 0.01).unwrap(),
            strength: ToolStrength {
                stick_out_m: l,
                ..strength
            },
            length_m: 0.0,
        };
        // The default tool's mode (config.py): 3EI/L³, (33/140)ρAL, ζ = 0.02.
        let (rho, zeta, e) = (14.5e3, 0.02, 600e9);
        let beam = |d: f64, l: f64| {
            let df = 0.8 * d;
            let k = 3.0 * e * PI * df.powi(4) / 64.0 / l.powi(3);
            let m = 33.0 / 140.0 * rho * PI * df * df / 4.0 * l;
            (k, m, 2.0 * zeta * (k * m).sqrt())
        };
        let (k, m, c) = beam(6e-3, 0.02);
        let mode = ComplianceParams {
            model: ComplianceModel::Modal,
            stiffness_n_per_m: k,
            damping_n_s_per_m: c,
            mass_kg: m,
        };
        let reference = cutter(6e-3, 0.02);
        // The reference is its own mode, to the bit.
        assert_eq!(reference.scaled_mode(&mode, &reference), mode);
        // Other tools: the beam formulas evaluated for them, and f_n ∝ d/L².
        for (d, l) in [(2e-3, 0.02), (3e-3, 0.012), (10e-3, 0.035), (6e-3, 0.03)] {
            let s = cutter(d, l).scaled_mode(&mode, &reference);
            let (k2, m2, c2) = beam(d, l);
            for (got, want) in [
                (s.stiffness_n_per_m, k2),
                (s.mass_kg, m2),
                (s.damping_n_s_per_m, c2),
            ] {
                assert!(
                    (got - want).abs() < 1e-12 * want,
                    "{d} {l}: {got} vs {want}"
                );
            }
            let f = |k: f64, m: f64| (k / m).sqrt();
            let ratio = f(s.stiffness_n_per_m, s.mass_kg) / f(k, m);
            let want = (d / 6e-3) / (l / 0.02).powi(2);
            assert!((ratio - want).abs() < 1e-12 * want, "{ratio} vs {want}");
        }
        // A rigid direction stays rigid.
        let none = ComplianceParams {
            model: ComplianceModel::None,
            ..mode.clone()
        };
        assert_eq!(cutter(2e-3, 0.02).scaled_mode(&none, &reference), none);
    }

    #[test]
    fn bad_teeth_name_the_key() {
        for n in [0, -3] {
            let e = Tool::new(6e-3, n, 0.015).unwrap_err();
            assert!(e.to_string().starts_with("tool.teeth: must be >= 1"), "{e}");
        }
        let e = Tool::new(f64::NAN, 2, 0.015).unwrap_err();
        assert!(e.to_string().starts_with("tool.diameter_m"), "{e}");
    }

    #[test]
    fn tooth_period_is_60_over_n_rpm() {
        let t = Tool::new(6e-3, 4, 0.015).unwrap();
        // 4 teeth at 12 000 rpm pass 800 times a second.
        assert!((t.tooth_period(12_000.0) - 1.0 / 800.0).abs() < 1e-15);
        assert!((t.tooth_period(-12_000.0) - 1.0 / 800.0).abs() < 1e-15);
    }
}
