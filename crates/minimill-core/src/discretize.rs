//! Exact discretization of the LTI plant over one interval of length `h`.
//!
//! # Derivation
//! Over `[0, h]` let the input be linear, `u(τ) = u0 + (u1 − u0) τ/h`
//! (first-order hold; zero-order hold is the case `u1 = u0`). Variation of
//! constants gives
//!
//! `x(h) = e^{Ah} x0 + ∫₀ʰ e^{A(h−τ)} B u(τ) dτ = Φ x0 + Γ0 u0 + Γ1 (u1 − u0)`
//!
//! with `Φ = e^{Ah}`, `Γ0 = ∫₀ʰ e^{As} ds B` and
//! `Γ1 = (1/h) ∫₀ʰ e^{As} (h − s) ds B`.
//!
//! All three come out of one matrix exponential (Van Loan's construction):
//! with the scaled time `s = τ/h` the augmented state `z = [x; u; w]`,
//! `w = u1 − u0` (constant), obeys `dz/ds = M z`,
//!
//! ```text
//!     ⎡ A h   B h   0 ⎤                ⎡ Φ   Γ0   Γ1 ⎤
//! M = ⎢  0     0    I ⎥ ,   e^{M}  =   ⎢ 0   I    I  ⎥
//!     ⎣  0     0    0 ⎦                ⎣ 0   0    I  ⎦
//! ```
//!
//! because `du/ds = w` makes `u(s) = u0 + s w`, exactly the FOH input. The
//! exponential is nalgebra's scaling-and-squaring Padé approximant (Higham
//! 2005), accurate to a few ulps for the well-scaled `M` here, so the discrete
//! map is exact to rounding: no step-size error, however stiff the coupling.

use crate::error::{Error, Result};
use crate::plant::{Input, Plant, State, NU, NX};
use nalgebra::{DMatrix, SMatrix};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// `(Φ, Γ0, Γ1)` of `ẋ = A x + B u` over an interval `h` with a first-order
/// hold on `u` (see the module documentation): the one Van Loan exponential
/// that every exact discretization in the crate uses — the axis plant
/// ([`Discrete`]), the tool mode of the cutting process and of the chatter
/// analysis ([`crate::cutting::mode`]). `a` is `n × n`, `b` is `n × m`.
pub fn foh_blocks(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (nx, nu) = (a.nrows(), b.ncols());
    let n = nx + 2 * nu;
    let mut m = DMatrix::<f64>::zeros(n, n);
    m.view_mut((0, 0), (nx, nx)).copy_from(&(a * h));
    m.view_mut((0, nx), (nx, nu)).copy_from(&(b * h));
    for k in 0..nu {
        m[(nx + k, nx + nu + k)] = 1.0;
    }
    // nalgebra's scaling and squaring takes log2 of norms of powers of M up to
    // M¹⁰: past ‖M‖ ≈ 1e30 they overflow to ∞ and the squaring count saturates
    // (2⁶⁴ squarings: a hang, found by the binding fuzz at servo_rate_hz =
    // 1.4e-45). An interval of more than 1e20 of the plant's time constants has
    // no use; the blocks come back as NaN, which every caller refuses.
    let norm1 = m
        .column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if norm1.is_nan() || norm1 > 1e20 {
        let nan = |r, c| DMatrix::<f64>::from_element(r, c, f64::NAN);
        return (nan(nx, nx), nan(nx, nu), nan(nx, nu));
    }
    let e = m.exp();
    (
        e.view((0, 0), (nx, nx)).into_owned(),
        e.view((0, nx), (nx, nu)).into_owned(),
        e.view((0, nx + nu), (nx, nu)).into_owned(),
    )
}

/// The exact one-interval map `x1 = Φ x0 + Γ0 u0 + Γ1 (u1 − u0)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// Interval length, s.
    pub h: f64,
    /// `e^{Ah}`.
    pub phi: SMatrix<f64, NX, NX>,
    /// Response to a held input.
    pub gamma0: SMatrix<f64, NX, NU>,
    /// Response to the input's increment over the interval (ramp part of FOH).
    pub gamma1: SMatrix<f64, NX, NU>,
}

/// Discretizations computed so far in this process, by the bits of `(h, A, B)`
/// ([`Discrete::new`]): the exponential is a deterministic function of those
/// bits, so a kept map is the one a new computation would give, to the bit.
/// Each job builds its axes' maps (one per switching mode and sub-step level
/// on first use, ≈ 150 exponentials of 21 × 21 for three axes, ≈ 12 ms); the
/// next job on the same machine in the process (a sweep, an optimisation, the
/// tests) takes them from here. At most [`CACHE_MAX`] are kept (≈ 2.7 kB
/// each); when full the cache starts over.
static CACHE: OnceLock<Mutex<HashMap<Vec<u64>, Discrete>>> = OnceLock::new();

/// Entries of [`CACHE`] before it is emptied.
const CACHE_MAX: usize = 1024;

impl Discrete {
    /// Discretize `plant` over an interval of length `h` (> 0, finite); a
    /// discretization of the same `(h, A, B)` made before in the process is
    /// reused ([`CACHE`]).
    pub fn new(plant: &Plant, h: f64) -> Result<Self> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::input(
                "h",
                format!("interval must be finite and > 0, got {h}"),
            ));
        }
        let key: Vec<u64> = std::iter::once(h)
            .chain(plant.a.iter().copied())
            .chain(plant.b.iter().copied())
            .map(f64::to_bits)
            .collect();
        let cache = CACHE.get_or_init(Default::default);
        // A panic elsewhere while holding the lock leaves the map whole
        // (inserts and clears only): take it as it is.
        let lock = || cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(d) = lock().get(&key) {
            return Ok(d.clone());
        }
        let d = Self::compute(plant, h)?;
        let mut c = lock();
        if c.len() >= CACHE_MAX {
            c.clear();
        }
        c.insert(key, d.clone());
        Ok(d)
    }

    /// [`Discrete::new`] without the cache.
    fn compute(plant: &Plant, h: f64) -> Result<Self> {
        let (phi, gamma0, gamma1) = foh_blocks(
            &DMatrix::from_column_slice(NX, NX, plant.a.as_slice()),
            &DMatrix::from_column_slice(NX, NU, plant.b.as_slice()),
            h,
        );
        if [&phi, &gamma0, &gamma1]
            .iter()
            .any(|m| m.iter().any(|v| !v.is_finite()))
        {
            return Err(Error::input(
                "h",
                format!(
                    "matrix exponential is not finite for h = {h} (an interval beyond 1e20 of \
                     the plant's fastest time constant)"
                ),
            ));
        }
        Ok(Discrete {
            h,
            phi: SMatrix::from_column_slice(phi.as_slice()),
            gamma0: SMatrix::from_column_slice(gamma0.as_slice()),
            gamma1: SMatrix::from_column_slice(gamma1.as_slice()),
        })
    }

    /// One FOH interval: inputs `u0` at the start and `u1` at the end.
    #[inline]
    pub fn step_foh(&self, x: &State, u0: &Input, u1: &Input) -> State {
        self.phi * x + self.gamma0 * u0 + self.gamma1 * (u1 - u0)
    }

    /// One ZOH interval: input `u` held.
    #[inline]
    pub fn step_zoh(&self, x: &State, u: &Input) -> State {
        self.phi * x + self.gamma0 * u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::fixtures;
    use approx::assert_relative_eq;

    /// Scalar check against the closed form: for `ẋ = a x + b u`,
    /// `Φ = e^{ah}`, `Γ0 = b (e^{ah} − 1)/a`, `Γ1 = b (e^{ah} − 1 − a h)/(a² h)`.
    /// The electrical row with the motor locked (huge inertia) is such a system.
    #[test]
    fn locked_rotor_matches_first_order_closed_form() {
        let mut p = fixtures::axis();
        p.motor.rotor_inertia_kg_m2 = 1e30;
        p.coupling.stiffness_nm_per_rad = 0.0;
        p.coupling.damping_nm_s_per_rad = 0.0;
        let pl = Plant::new(&p);
        let h = 1e-3;
        let d = Discrete::new(&pl, h).unwrap();
        let a = -p.motor.resistance_ohm / p.motor.inductance_h;
        let b = 1.0 / p.motor.inductance_h;
        let e = (a * h).exp();
        assert_relative_eq!(d.phi[(0, 0)], e, max_relative = 1e-13);
        assert_relative_eq!(d.gamma0[(0, 0)], b * (e - 1.0) / a, max_relative = 1e-12);
        assert_relative_eq!(
            d.gamma1[(0, 0)],
            b * (e - 1.0 - a * h) / (a * a * h),
            max_relative = 1e-10
        );
    }

    /// An absurd interval (a servo rate of 1.4e-45 Hz) is an error, not a hang in
    /// the exponential's squaring loop.
    #[test]
    fn absurd_interval_is_an_error() {
        let pl = Plant::new(&fixtures::axis());
        for h in [1e30, 1.0 / 1.401298464324817e-45, f64::MAX] {
            assert!(Discrete::new(&pl, h).is_err(), "h = {h}");
        }
    }

    /// A discretization taken from the cache is the one computed afresh, to
    /// the bit (every mode of the default-like drive, three intervals).
    #[test]
    fn cached_discretization_equals_a_fresh_one() {
        use crate::plant::{Contact, Mode};
        let p = fixtures::dry_elastic_axis();
        let bits = |d: &Discrete| {
            let m = [d.phi.as_slice(), d.gamma0.as_slice(), d.gamma1.as_slice()];
            m.concat().iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        for motor_stuck in [false, true] {
            for sled_stuck in [false, true] {
                let mode = Mode {
                    motor_stuck,
                    sled_stuck,
                    contact: Contact::Positive,
                };
                let pl = Plant::with_mode(&p, mode);
                for h in [2e-4, 1e-4, 2e-4 / 4096.0] {
                    let fresh = Discrete::compute(&pl, h).unwrap();
                    let (first, again) = (
                        Discrete::new(&pl, h).unwrap(),
                        Discrete::new(&pl, h).unwrap(),
                    );
                    assert_eq!(bits(&first), bits(&fresh));
                    assert_eq!(bits(&again), bits(&fresh));
                }
            }
        }
    }

    /// Composition: two half intervals of a ZOH map equal one full interval.
    #[test]
    fn semigroup_property() {
        let pl = Plant::new(&fixtures::axis());
        let full = Discrete::new(&pl, 2e-4).unwrap();
        let half = Discrete::new(&pl, 1e-4).unwrap();
        let x0 = State::from_column_slice(&[1.0, 0.3, -20.0, 0.2, 10.0, 0.002, 0.1, 0.0, 0.0]);
        let u = Input::from_column_slice(&[12.0, 30.0, 5.0, 0.01, -2.0, 0.0]);
        let a = full.step_zoh(&x0, &u);
        let b = half.step_zoh(&half.step_zoh(&x0, &u), &u);
        for k in 0..NX {
            assert!(
                (a[k] - b[k]).abs() <= 1e-12 * (1.0 + a[k].abs()),
                "state {k}: {} vs {}",
                a[k],
                b[k]
            );
        }
    }
}
