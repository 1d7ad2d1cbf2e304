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
/// computed product — [`exp_neg`] within 1.2 ulp, the product rounded once,
/// so a relative error below `4·2⁻⁵³` — stays below `u/2` with a factor 2 to spare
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

/// `2^(j/64)` for `j = 0..64`, correctly rounded (bits; computed to 60
/// digits with Python's `decimal`).
const EXP2_64THS: [u64; 64] = [
    0x3ff0000000000000,
    0x3ff02c9a3e778061,
    0x3ff059b0d3158574,
    0x3ff0874518759bc8,
    0x3ff0b5586cf9890f,
    0x3ff0e3ec32d3d1a2,
    0x3ff11301d0125b51,
    0x3ff1429aaea92de0,
    0x3ff172b83c7d517b,
    0x3ff1a35beb6fcb75,
    0x3ff1d4873168b9aa,
    0x3ff2063b88628cd6,
    0x3ff2387a6e756238,
    0x3ff26b4565e27cdd,
    0x3ff29e9df51fdee1,
    0x3ff2d285a6e4030b,
    0x3ff306fe0a31b715,
    0x3ff33c08b26416ff,
    0x3ff371a7373aa9cb,
    0x3ff3a7db34e59ff7,
    0x3ff3dea64c123422,
    0x3ff4160a21f72e2a,
    0x3ff44e086061892d,
    0x3ff486a2b5c13cd0,
    0x3ff4bfdad5362a27,
    0x3ff4f9b2769d2ca7,
    0x3ff5342b569d4f82,
    0x3ff56f4736b527da,
    0x3ff5ab07dd485429,
    0x3ff5e76f15ad2148,
    0x3ff6247eb03a5585,
    0x3ff6623882552225,
    0x3ff6a09e667f3bcd,
    0x3ff6dfb23c651a2f,
    0x3ff71f75e8ec5f74,
    0x3ff75feb564267c9,
    0x3ff7a11473eb0187,
    0x3ff7e2f336cf4e62,
    0x3ff82589994cce13,
    0x3ff868d99b4492ed,
    0x3ff8ace5422aa0db,
    0x3ff8f1ae99157736,
    0x3ff93737b0cdc5e5,
    0x3ff97d829fde4e50,
    0x3ff9c49182a3f090,
    0x3ffa0c667b5de565,
    0x3ffa5503b23e255d,
    0x3ffa9e6b5579fdbf,
    0x3ffae89f995ad3ad,
    0x3ffb33a2b84f15fb,
    0x3ffb7f76f2fb5e47,
    0x3ffbcc1e904bc1d2,
    0x3ffc199bdd85529c,
    0x3ffc67f12e57d14b,
    0x3ffcb720dcef9069,
    0x3ffd072d4a07897c,
    0x3ffd5818dcfba487,
    0x3ffda9e603db3285,
    0x3ffdfc97337b9b5f,
    0x3ffe502ee78b3ff6,
    0x3ffea4afa2a490da,
    0x3ffefa1bee615a27,
    0x3fff50765b6e4540,
    0x3fffa7c1819e90d8,
];

/// `e^{−z}` for `0 ≤ z ≤ 700` (the Stribeck part's `z ≤` [`STRIBECK_CUTOFF`]),
/// within 1.2 ulp of the exact value: libm's `exp` without its call, its
/// special cases (NaN, overflow, subnormal results) and its `errno` wrapper.
///
/// Range reduction by `ln 2/64`: `k = round(−z·64/ln 2)` (the `1.5·2⁵²`
/// shift rounds to the nearest integer and leaves `k` in the low bits),
/// `r = −z − k·ln 2/64` with `ln 2/64 = C_hi + C_lo`, `C_hi` of 32
/// significant bits, so that `k·C_hi` (`|k| < 2¹⁴` for `z ≤ 700`) and the
/// difference `−z − k·C_hi` (Sterbenz: the two are within a factor of 2, or
/// `k = 0`) are exact and only `k·C_lo`, 10⁻¹¹ of `r`'s scale, rounds:
/// `|r| ≤ ln 2/128 ≈ 0.00542` to within 10⁻¹⁹. Then
/// `e^{−z} = 2^{⌊k/64⌋} · 2^{(k mod 64)/64} · e^r`: the power of two goes into
/// the exponent bits of the table entry `t` (normal for `z ≤ 700`), and
/// `e^r = 1 + p`, `p = r + r²(1/2 + r(1/6 + r(1/24 + r/120)))`, whose
/// truncation is below `r⁶/720 ≤ 3.4·10⁻¹⁷` (0.15 ulp). The result `t + t·p`:
/// `t` within 0.5 ulp, `t·p` (≤ 0.0055 t) rounded within 0.003 ulp, the
/// sum within 0.5 ulp, `p`'s own rounding ≤ 0.01 ulp: 1.2 ulp in all. The test
/// `exp_neg_within_two_ulps_of_libm` holds it within 2 ulp of `f64::exp`
/// (itself within 1 ulp) on a dense grid.
#[inline(always)]
fn exp_neg(z: f64) -> f64 {
    const SHIFT: f64 = 6755399441055744.0; // 1.5·2⁵²
    const INV_C: f64 = 92.33248261689366; // 64/ln 2
    const C_HI: f64 = 0.01083042469326756; // ln 2/64 to 32 bits (0x1.62e42feep-7)
    const C_LO: f64 = 2.9815858269852933e-12; // ln 2/64 − C_HI
    let kd = -z * INV_C + SHIFT;
    let k = kd.to_bits().wrapping_sub(SHIFT.to_bits()) as i64;
    let kf = kd - SHIFT;
    let r = (-z - kf * C_HI) - kf * C_LO;
    let p = r + r * r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0))));
    let t = EXP2_64THS[(k & 63) as usize].wrapping_add(((k >> 6) as u64) << 52);
    let t = f64::from_bits(t);
    t + t * p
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
            self.coulomb + (self.breakaway - self.coulomb) * exp_neg(z)
        } else {
            self.coulomb
        }
    }

    /// [`FrictionLaw::slip_magnitude`] at `v`, from its value `s_near` at a
    /// velocity `v_near` close by, to first order:
    /// `S(v) ≈ S(v_n) + S'(v_n)(v − v_n)`, `S'(v) = −2v/vs² · (S(v) − Fc)`.
    /// The remainder is `S''(ξ)(v − v_n)²/2` and `|S''| ≤ 2(Fs − Fc)/vs²`, so
    /// the value is within `(Fs − Fc)·(v − v_n)²/vs²` of `S(v)` (the test
    /// `slip_magnitude_near_within_its_bound` holds it so); the Stribeck
    /// corrector's end (`v − v_n` the correction, ~10⁻³ vs) is within
    /// 10⁻⁶ (Fs − Fc) this way, without a second exponential.
    #[inline]
    pub fn slip_magnitude_near(&self, v: f64, v_near: f64, s_near: f64) -> f64 {
        s_near - 2.0 * v_near * self.inv_vs2 * (s_near - self.coulomb) * (v - v_near)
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

    /// [`exp_neg`] within 2 ulp of libm's `exp(−z)` (its own bound 1.2 ulp
    /// of the exact value, libm's < 1 ulp): on a grid of 4·10⁶ points over
    /// [0, 40] (the Stribeck part's range), at every multiple of ln 2/128
    /// (the ends of the reduced range) and its neighbours, and at 0 (exactly 1).
    #[test]
    fn exp_neg_within_two_ulps_of_libm() {
        let ulp = |y: f64| f64::from_bits(y.to_bits() + 1) - y;
        let check = |z: f64| {
            let (got, want) = (exp_neg(z), (-z).exp());
            assert!(
                (got - want).abs() <= 2.0 * ulp(want),
                "z {z}: {got:e} vs {want:e}"
            );
        };
        assert_eq!(exp_neg(0.0), 1.0);
        let n = 4_000_000;
        for k in 0..=n {
            check(40.0 * k as f64 / n as f64);
        }
        let c = std::f64::consts::LN_2 / 128.0;
        for m in 0..(40.0 / c) as usize {
            let z = m as f64 * c;
            for d in [-2i64, -1, 0, 1, 2] {
                check(f64::from_bits((z.to_bits() as i64 + d).max(0) as u64));
            }
        }
    }

    /// [`FrictionLaw::slip_magnitude_near`] within its bound
    /// `(Fs − Fc)(v − v_n)²/vs²` of the formula (evaluated here with
    /// `f64::exp`), plus rounding: for the default sled and motor laws, at
    /// speeds over the whole Stribeck range and steps from 10⁻⁶ to 10⁻¹ vs.
    #[test]
    fn slip_magnitude_near_within_its_bound() {
        for (fc, fs, vs) in [(10.0, 13.0, 2e-3), (0.012, 0.0156, 1.0)] {
            let l = FrictionLaw::new(fc, fs, vs).unwrap();
            let exact = |v: f64| fc + (fs - fc) * (-(v / vs) * (v / vs)).exp();
            let mut rng = crate::rng::Rng::new(3);
            for _ in 0..100_000 {
                let vn = vs * 6.0 * rng.normal().abs().min(1.0) * rng.normal().signum();
                let dv = vs * 10f64.powf(-1.0 - 5.0 * rng.normal().abs().min(1.0)) * rng.normal();
                let got = l.slip_magnitude_near(vn + dv, vn, exact(vn));
                let bound = (fs - fc) * (dv / vs) * (dv / vs) + 4.0 * f64::EPSILON * fs;
                let err = (got - exact(vn + dv)).abs();
                assert!(err <= bound, "v {vn} dv {dv}: {err:e} > {bound:e}");
            }
        }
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
