//! Dry friction of one axis: Coulomb, static (breakaway) and Stribeck friction
//! on the sled (guides and ball nut, a force) and in the motor (brushes and
//! bearings, a torque). The viscous parts stay in the linear plant
//! (`sled.viscous_damping_n_s_per_m`, `motor.viscous_damping_nm_s_per_rad`).
//!
//! # The law
//! While a body slips at speed `v ≠ 0` the friction opposes it with
//!
//! `F(v) = −sign(v) · [Fc + (Fs − Fc) · exp(−(v/vs)²)]`
//!
//! (Coulomb level `Fc`, breakaway `Fs ≥ Fc` reached at `v → 0`, the Gaussian
//! Stribeck curve of Armstrong-Hélouvry with Stribeck velocity `vs`). At rest
//! (stuck) friction is whatever force keeps the body at rest, as long as that
//! force is at most `Fs` in magnitude: the body stays stuck while
//! `|F_hold| ≤ Fs` and breaks away, in the direction of `F_hold`, when the
//! force the rest of the drive applies passes `Fs`. A slipping body whose
//! velocity reaches zero sticks if `|F_hold| ≤ Fs` there, otherwise it slips
//! on in the other direction (a reversal driven through breakaway). This is
//! the "stick–slip done right" of issue 12: no `sign(0)` chatter, the state
//! machine is in [`crate::switching`].
//!
//! Sled and motor laws have the same form; the motor's is in N·m and rad/s.

use crate::error::{Error, Result};

/// Friction parameters of one axis (`axes.<a>.friction.*`).
#[derive(Debug, Clone, PartialEq, Default, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    /// Coulomb (kinetic) friction of guides + nut on the sled, N.
    pub sled_coulomb_n: f64,
    /// Breakaway (static) friction of guides + nut, N (≥ Coulomb).
    pub sled_breakaway_n: f64,
    /// Stribeck velocity of the sled's friction, m/s.
    pub sled_stribeck_velocity_m_per_s: f64,
    /// Constant friction torque of the motor's brushes and bearings, N·m.
    pub motor_coulomb_nm: f64,
    /// Breakaway torque of the motor, N·m (≥ its Coulomb torque).
    pub motor_breakaway_nm: f64,
    /// Stribeck velocity of the motor's friction, rad/s.
    pub motor_stribeck_velocity_rad_per_s: f64,
}

impl FrictionParams {
    /// Check the values; errors name the key relative to the axis section.
    pub fn validate(&self) -> Result<()> {
        FrictionLaw::checked(
            "friction.sled",
            self.sled_coulomb_n,
            self.sled_breakaway_n,
            self.sled_stribeck_velocity_m_per_s,
            ("_coulomb_n", "_breakaway_n", "_stribeck_velocity_m_per_s"),
        )?;
        FrictionLaw::checked(
            "friction.motor",
            self.motor_coulomb_nm,
            self.motor_breakaway_nm,
            self.motor_stribeck_velocity_rad_per_s,
            (
                "_coulomb_nm",
                "_breakaway_nm",
                "_stribeck_velocity_rad_per_s",
            ),
        )?;
        Ok(())
    }

    /// The sled's law, `None` when it has no dry friction.
    pub fn sled(&self) -> Option<FrictionLaw> {
        FrictionLaw::new(
            self.sled_coulomb_n,
            self.sled_breakaway_n,
            self.sled_stribeck_velocity_m_per_s,
        )
    }

    /// The motor's law, `None` when it has no dry friction.
    pub fn motor(&self) -> Option<FrictionLaw> {
        FrictionLaw::new(
            self.motor_coulomb_nm,
            self.motor_breakaway_nm,
            self.motor_stribeck_velocity_rad_per_s,
        )
    }
}

/// The feed-forward a controller adds: `amplitude · clamp(ṙ/band, −1, 1)`, in
/// the controller's output unit (V for the PID, A for the cascade).
///
/// The expected friction at the motor is the Coulomb torque
/// `T = gain · (Tc_motor + r Fc_sled)` (N·m, `r = p/2π`; the viscous part is
/// the velocity feed-forward's or the velocity loop's). The cascade feeds the
/// current `T/kt` into its current reference; the voltage-mode PID the voltage
/// `R T/kt` that drives that current (the back-EMF is `kvff`'s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionFeedForward {
    pub amplitude: f64,
    pub inv_band: f64,
}

impl FrictionFeedForward {
    /// Feed-forward at reference velocity `r_dot` (m/s).
    #[inline]
    pub fn at(&self, r_dot: f64) -> f64 {
        self.amplitude * crate::cascade::clamp_sym(r_dot * self.inv_band, 1.0)
    }
}

/// `v²/vs²` past which [`FrictionLaw::slip_magnitude`] drops the Stribeck part
/// at the latest (see [`exact_cutoff`] for where it may drop it earlier).
const STRIBECK_CUTOFF: f64 = 40.0;

/// The `z = v²/vs²` past which `Fc + (Fs − Fc)·e^{−z}` rounds to `Fc` exactly
/// in `f64`, so that skipping the exponential there changes no bit.
///
/// Let `u` be the spacing of the doubles just above `Fc > 0` and
/// `d = Fs − Fc > 0` (rounded as the formula rounds it). A sum `Fc + t` with
/// `0 ≤ t < u/2` rounds to `Fc` (round to nearest). Take
/// `z_c = ln(4d/u)`: for `z ≥ z_c` the exact `d·e^{−z} ≤ u/4`, and the
/// computed product — `exp` within one ulp, the product rounded once, so a
/// relative error below `3·2⁻⁵³` — stays below `u/2` with a factor 2 to spare
/// (≈ 0.69 in `z`, far above the rounding of `ln` and of `z` itself). The
/// result is capped at [`STRIBECK_CUTOFF`] (the cutoff the law had before, so
/// nothing is skipped that was not before or does not round away); `Fc = 0`
/// (`u` subnormal) keeps the cap.
///
/// For the default sled (10 N / 13 N) `z_c ≈ 36.4`, for the default motor
/// (12 / 15.6 mN·m) ≈ 36.7: a motor at 6.3 rad/s (10 mm/s on the 10 mm
/// lead, F600) sits at `z ≈ 39.5`, inside the band where the exponential was
/// evaluated only to be rounded away.
fn exact_cutoff(fc: f64, fs: f64) -> f64 {
    let d = fs - fc;
    if !(fc > 0.0 && d > 0.0) {
        return STRIBECK_CUTOFF;
    }
    let u = f64::from_bits(fc.to_bits() + 1) - fc;
    (4.0 * d / u).ln().min(STRIBECK_CUTOFF)
}

/// One body's dry-friction law (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionLaw {
    /// Coulomb level `Fc`.
    pub coulomb: f64,
    /// Breakaway level `Fs ≥ Fc`.
    pub breakaway: f64,
    /// `1/vs²` (0 without a Stribeck hump, `Fs = Fc`).
    inv_vs2: f64,
    /// `z = v²/vs²` past which the Stribeck part rounds away ([`exact_cutoff`]);
    /// −1 without a Stribeck hump (every `z ≥ 0` is past it).
    cutoff: f64,
    /// `STRIBECK_TOL · (Fs − Fc)`, the largest change of the Stribeck part
    /// over an accepted step ([`crate::switching`]); +∞ without a hump.
    pub(crate) tolerance: f64,
    /// `10⁻¹² Fs`: the change of the slip magnitude over a trial step past
    /// which the Stribeck corrector runs ([`crate::switching`]); +∞ without a
    /// hump (the magnitude is then constant).
    pub(crate) corrector_eps: f64,
}

impl FrictionLaw {
    /// No dry friction (a placeholder where no law is used).
    pub const ZERO: FrictionLaw = FrictionLaw {
        coulomb: 0.0,
        breakaway: 0.0,
        inv_vs2: 0.0,
        cutoff: -1.0,
        tolerance: f64::INFINITY,
        corrector_eps: f64::INFINITY,
    };

    /// The law for levels `fc ≤ fs` and Stribeck velocity `vs`; `None` if
    /// `fs = 0` (no dry friction). Values must have been validated.
    pub fn new(fc: f64, fs: f64, vs: f64) -> Option<Self> {
        let hump = fs > fc;
        (fs > 0.0).then(|| FrictionLaw {
            coulomb: fc,
            breakaway: fs,
            inv_vs2: if hump { 1.0 / (vs * vs) } else { 0.0 },
            cutoff: if hump { exact_cutoff(fc, fs) } else { -1.0 },
            tolerance: if hump {
                crate::switching::STRIBECK_TOL * (fs - fc)
            } else {
                f64::INFINITY
            },
            corrector_eps: if hump { 1e-12 * fs } else { f64::INFINITY },
        })
    }

    fn checked(prefix: &str, fc: f64, fs: f64, vs: f64, keys: (&str, &str, &str)) -> Result<()> {
        let key = |k: &str| format!("{prefix}{k}");
        if !(fc.is_finite() && fc >= 0.0) {
            return Err(Error::param(key(keys.0), format!("must be >= 0, got {fc}")));
        }
        if !(fs.is_finite() && fs >= fc) {
            return Err(Error::param(
                key(keys.1),
                format!(
                    "must be >= {prefix}{} = {fc} (breakaway is at least the Coulomb level), got {fs}",
                    keys.0
                ),
            ));
        }
        if fs > fc && !(vs.is_finite() && vs > 0.0) {
            return Err(Error::param(
                key(keys.2),
                format!("must be > 0 when breakaway exceeds Coulomb friction, got {vs}"),
            ));
        }
        Ok(())
    }

    /// Magnitude of the friction while slipping at velocity `v`:
    /// `Fc + (Fs − Fc) exp(−v²/vs²)`.
    ///
    /// Past `v²/vs² = 40` (|v| > 6.3 vs) the Stribeck part is below
    /// `e^{−40} (Fs − Fc) ≈ 4e-18 (Fs − Fc)`, under the rounding of `Fc` for
    /// any `Fs < 20 Fc`: it is dropped there, which spares the exponential on
    /// every tick of a moving axis. Where the sum rounds to `Fc` exactly from
    /// a smaller `z` on ([`exact_cutoff`]: ≈ 36.5 for the default laws) it is
    /// dropped from there, with the same result to the bit. A law without a
    /// hump has the cutoff −1 (one compare for both cases; a NaN `v` gives
    /// `Fc`, a diverged state that the callers' finiteness checks report).
    #[inline]
    pub fn slip_magnitude(&self, v: f64) -> f64 {
        let z = v * v * self.inv_vs2;
        if z <= self.cutoff {
            self.coulomb + (self.breakaway - self.coulomb) * (-z).exp()
        } else {
            self.coulomb
        }
    }

    /// Whether the Stribeck curve varies with speed (`Fs > Fc`).
    #[inline]
    pub fn has_stribeck(&self) -> bool {
        self.inv_vs2 > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stribeck_curve_limits() {
        let l = FrictionLaw::new(10.0, 13.0, 2e-3).unwrap();
        assert_eq!(l.slip_magnitude(0.0), 13.0);
        assert!((l.slip_magnitude(2e-3) - (10.0 + 3.0 / std::f64::consts::E)).abs() < 1e-12);
        assert!((l.slip_magnitude(1.0) - 10.0).abs() < 1e-12);
        assert!(FrictionLaw::new(0.0, 0.0, 0.0).is_none());
    }

    /// The early cutoff changes no bit: past it the formula itself, evaluated
    /// in full, rounds to `Fc` — on a dense grid of `z` from the cutoff to 40
    /// for the default sled and motor laws and for the laws of other scales
    /// and ratios whose cutoff is below 40 (`Fs/Fc` from 1 + 1e-9 to 20, `Fc`
    /// from 1e-6 to 1e4, powers of two among them, where the spacing above `Fc`
    /// is the larger one; a law whose cutoff stays at 40 skips nothing new);
    /// and one below the cutoff the formula no longer rounds to `Fc` (so the
    /// cutoff is not far below where it could be).
    #[test]
    fn early_cutoff_rounds_to_coulomb() {
        let full = |l: &FrictionLaw, z: f64| l.coulomb + (l.breakaway - l.coulomb) * (-z).exp();
        let mut laws = vec![
            (10.0, 13.0),
            (0.012, 0.0156),
            (0.06 * 0.2, 1.3 * 0.06 * 0.2),
        ];
        for fc in [1e-6, 3.7e-3, 0.5, 1.0, 2.0, 8.0, 12.0, 1e4] {
            for ratio in [1.0 + 1e-9, 1.01, 1.3, 2.0, 5.0, 20.0] {
                laws.push((fc, fc * ratio));
            }
        }
        let mut tried = 0;
        for (k, (fc, fs)) in laws.into_iter().enumerate() {
            let l = FrictionLaw::new(fc, fs, 1.0).unwrap();
            // The default laws come first: their cutoff is below 40.
            assert!(k >= 3 || l.cutoff < 37.0, "{fc} {fs}: {}", l.cutoff);
            assert!(
                l.cutoff <= STRIBECK_CUTOFF && l.cutoff > 0.0,
                "{fc} {fs}: {}",
                l.cutoff
            );
            if l.cutoff == STRIBECK_CUTOFF {
                // Nothing is skipped that was not skipped before.
                continue;
            }
            tried += 1;
            let n = 20_000;
            for k in 0..=n {
                let z = l.cutoff + (STRIBECK_CUTOFF - l.cutoff) * k as f64 / n as f64;
                let z = if k == 0 {
                    f64::from_bits(z.to_bits() + 1)
                } else {
                    z
                };
                assert_eq!(full(&l, z).to_bits(), fc.to_bits(), "{fc} {fs} z {z}");
                assert_eq!(l.slip_magnitude(z.sqrt()).to_bits(), fc.to_bits());
            }
            let below = (0..1000).any(|k| full(&l, l.cutoff - 1.0 - k as f64 * 1e-3) != fc);
            assert!(
                below,
                "{fc} {fs}: the cutoff {} is conservative by > 1",
                l.cutoff
            );
        }
        assert!(tried > 30, "{tried}");
    }

    #[test]
    fn breakaway_below_coulomb_names_the_key() {
        let p = FrictionParams {
            sled_coulomb_n: 10.0,
            sled_breakaway_n: 5.0,
            ..Default::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(
            e.starts_with("friction.sled_breakaway_n: must be >= "),
            "{e}"
        );
    }
}
