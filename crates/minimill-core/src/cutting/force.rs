//! Mechanistic cutting force of one tooth, the seed's eq. (12), with the
//! optional edge (rubbing) terms and axial component.
//!
//! # Per tooth
//! A tooth engaged over the axial depth `b` with uncut chip thickness `h > 0`
//! feels
//!
//! ```text
//! F_T = K_T b h + K_Te b     (tangential, opposes the tooth's velocity)
//! F_R = K_R b h + K_Re b     (radial, pushes the tool away from the work)
//! F_A = K_A b h + K_Ae b     (axial, only if configured)
//! ```
//!
//! (`K_Te = K_Re = K_A = K_Ae = 0` is eq. 12 exactly). `h ≤ 0` means the tooth
//! is out of the cut: no force (DESIGN.md).
//!
//! # Projection on the machine axes
//! Let the tooth sit at angle `θ` (counter-clockwise from +X, seen from
//! above), radial unit vector `n = (cos θ, sin θ)`. The spindle turns with
//! sign `s` (`s = −1` for M3, clockwise seen from above; `+1` for M4), so the
//! tooth moves along `t = s (−sin θ, cos θ)`. The force on the tool is
//!
//! ```text
//! F = −F_T t − F_R n − F_A e_z.
//! ```
//!
//! The axial force of a right-hand helix cutting right-hand pulls the tool
//! into the work (−Z on the tool). Check against Altintas' convention
//! (immersion angle `φ` clockwise from +Y, M3, feed +X): `θ = π/2 − φ`,
//! `n = (sin φ, cos φ)`, `t = (cos φ, −sin φ)`, so
//! `F_x = −F_T cos φ − F_R sin φ`, `F_y = F_T sin φ − F_R cos φ`: his eq. (2.7).

use crate::error::{Error, Result};

/// Cutting coefficients of the tool–material pair.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Tangential shearing coefficient `K_T`, N/m².
    pub kt_n_per_m2: f64,
    /// Radial shearing coefficient `K_R`, N/m².
    pub kr_n_per_m2: f64,
    /// Axial shearing coefficient `K_A`, N/m².
    pub ka_n_per_m2: f64,
    /// Tangential edge coefficient `K_Te`, N/m.
    pub edge_kte_n_per_m: f64,
    /// Radial edge coefficient `K_Re`, N/m.
    pub edge_kre_n_per_m: f64,
    /// Axial edge coefficient `K_Ae`, N/m.
    pub edge_kae_n_per_m: f64,
}

fn check(path: &str, v: f64, strictly_positive: bool) -> Result<()> {
    if !v.is_finite() {
        return Err(Error::param(path, format!("must be finite, got {v}")));
    }
    if strictly_positive && v <= 0.0 {
        return Err(Error::param(path, format!("must be > 0, got {v}")));
    }
    if v < 0.0 {
        return Err(Error::param(path, format!("must be >= 0, got {v}")));
    }
    Ok(())
}

impl Material {
    /// Every coefficient finite and `>= 0`, `K_T > 0`; errors name `material.<key>`.
    pub fn validate(&self) -> Result<()> {
        check("material.kt_n_per_m2", self.kt_n_per_m2, true)?;
        check("material.kr_n_per_m2", self.kr_n_per_m2, false)?;
        check("material.ka_n_per_m2", self.ka_n_per_m2, false)?;
        check("material.edge_kte_n_per_m", self.edge_kte_n_per_m, false)?;
        check("material.edge_kre_n_per_m", self.edge_kre_n_per_m, false)?;
        check("material.edge_kae_n_per_m", self.edge_kae_n_per_m, false)?;
        Ok(())
    }
}

/// The tangential force `F_T = K_T b h + K_Te b` of eq. (12) (N) of a
/// cutting tooth (`h > 0`, `b > 0`): it sets the spindle torque `F_T R`.
#[inline]
pub fn tangential_force(m: &Material, b: f64, h: f64) -> f64 {
    b * (m.kt_n_per_m2 * h + m.edge_kte_n_per_m)
}

/// Force on the tool (N, machine axes) of one tooth at `(cos θ, sin θ)`,
/// engaged over `b` (m) with chip `h` (m), spindle sense `s` (±1). Zero when
/// `h ≤ 0` or `b ≤ 0`. `axial` switches the Z component on.
#[inline]
pub fn tooth_force(
    m: &Material,
    b: f64,
    h: f64,
    cos_t: f64,
    sin_t: f64,
    s: f64,
    axial: bool,
) -> [f64; 3] {
    if h <= 0.0 || b <= 0.0 {
        return [0.0; 3];
    }
    let ft = tangential_force(m, b, h);
    let fr = b * (m.kr_n_per_m2 * h + m.edge_kre_n_per_m);
    let fz = if axial {
        -b * (m.ka_n_per_m2 * h + m.edge_kae_n_per_m)
    } else {
        0.0
    };
    // −F_T t − F_R n with t = s(−sin θ, cos θ), n = (cos θ, sin θ)
    [
        ft * s * sin_t - fr * cos_t,
        -ft * s * cos_t - fr * sin_t,
        fz,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat() -> Material {
        Material {
            kt_n_per_m2: 796e6,
            kr_n_per_m2: 168e6,
            ka_n_per_m2: 222e6,
            edge_kte_n_per_m: 27.7e3,
            edge_kre_n_per_m: 29.2e3,
            edge_kae_n_per_m: 7e3,
        }
    }

    /// Altintas' projection written in his immersion angle φ (clockwise
    /// from +Y, M3): F_x = −F_T cos φ − F_R sin φ, F_y = F_T sin φ − F_R cos φ.
    #[test]
    fn matches_altintas_projection_for_m3() {
        let m = mat();
        let (b, h) = (1e-3, 5e-5);
        let ft = m.kt_n_per_m2 * b * h + m.edge_kte_n_per_m * b;
        let fr = m.kr_n_per_m2 * b * h + m.edge_kre_n_per_m * b;
        for k in 0..36 {
            let phi = k as f64 * 0.17;
            let theta = std::f64::consts::FRAC_PI_2 - phi;
            let f = tooth_force(&m, b, h, theta.cos(), theta.sin(), -1.0, true);
            assert!((f[0] - (-ft * phi.cos() - fr * phi.sin())).abs() < 1e-9);
            assert!((f[1] - (ft * phi.sin() - fr * phi.cos())).abs() < 1e-9);
            assert!((f[2] + (m.ka_n_per_m2 * b * h + m.edge_kae_n_per_m * b)).abs() < 1e-9);
        }
    }

    #[test]
    fn no_chip_no_force_and_bad_coefficients_named() {
        let m = mat();
        assert_eq!(tooth_force(&m, 1e-3, -1e-6, 1.0, 0.0, -1.0, true), [0.0; 3]);
        let mut bad = mat();
        bad.edge_kre_n_per_m = f64::INFINITY;
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("material.edge_kre_n_per_m: must be finite"));
        bad = mat();
        bad.kt_n_per_m2 = 0.0;
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("material.kt_n_per_m2: must be > 0"));
    }
}
