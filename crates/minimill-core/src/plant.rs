//! Continuous-time state space of one axis drive: `ẋ = A x + B u`.
//!
//! # States
//! `x = [i, θm, ωm, θs, ωs, xs, vs, q, q̇]` — motor current (A), motor angle
//! (rad), motor speed (rad/s), screw angle (rad), screw speed (rad/s), sled
//! position (m) and velocity (m/s), and the deflection (m) and velocity (m/s)
//! of the tool-side mode (only with `compliance.model: modal`; otherwise those
//! two rows are zero and the states stay at 0).
//!
//! With `axial.model: rigid` the sled rides on the nut, `xs = r θs`,
//! `r = p/2π` (eq. 5, 10): its rows are then copies, `ẋs = r ωs`,
//! `v̇s = r ω̇s`, so `xs`, `vs` stay equal to `r θs`, `r ωs` from a consistent
//! start and every reader takes the sled from the same two states whatever
//! the model. With `elastic` the sled is its own body on eq. (14)'s spring
//! ([`crate::axial`]).
//!
//! # Inputs
//! `u = [V, Ft, Fl, Tfm, Ffs, δ₀]` — terminal voltage (V); external sled force
//! (N, the technological/cutting force, eq. 11 sign: it opposes positive
//! motion); the constant load `sled.load_force_n` (N, same sign); the dry
//! friction torque on the motor (N·m) and force on the sled (N), both acting
//! in the + direction (the friction law of [`crate::friction`] makes them
//! oppose the motion); the nut offset `δ₀` (m: backlash flank and lead error,
//! [`crate::axial`]). Only the cutting force `Ft` drives the tool-side mode.
//!
//! # Equations
//! Electrical, eq. (1):        `L di/dt = V − R i − ke ωm`
//!
//! Coupling torque, eq. (4):   `Tc = kc (θm − θs) + bc (ωm − ωs)`
//!
//! Motor shaft, eq. (9):       `Jm dωm/dt = kt i − Tc − bm ωm + Tfm`
//!
//! Rigid nut — eq. (3) `Js dωs/dt = Tc − r Fs` and eq. (6)/(11)
//! `m ẍ = Fs − bl ẋ − F + Ffs` with `x = r θs`; eliminating the screw–nut force
//! `Fs` (F = Ft + Fl):
//!
//! `(Js + m r²) dωs/dt = Tc − r² bl ωs − r F + r Ffs`.
//!
//! Elastic nut, eq. (14) in `δ = xs − r θs` with `F_a = k_a (δ − δ₀) + c_a δ̇`:
//!
//! `Js dωs/dt = Tc + r F_a`,  `m dvs/dt = −F_a − bl vs − F + Ffs`.
//!
//! Inside the backlash gap `k_a`, `c_a` are 0 ([`Contact::Gap`]).
//!
//! Modal compliance: a tool-side oscillator `m_f q̈ + c_f q̇ + k_f q = −Ft`,
//! driven by the external force with the same sign convention as the sled
//! (a force opposing positive motion deflects the tool towards −x). It does
//! not load the drive; the tool point in the axis coordinate is `xs + q`.
//!
//! # Stuck bodies
//! A body held by static friction ([`crate::friction`]) has its velocity rows
//! zeroed ([`Plant::with_mode`]): it stays exactly at rest.

use crate::error::{Error, Result};
use crate::params::{AxisParams, ComplianceModel};
use nalgebra::{SMatrix, SVector};

/// Number of states.
pub const NX: usize = 9;
/// Number of inputs.
pub const NU: usize = 6;

/// State vector.
pub type State = SVector<f64, NX>;
/// Input vector `[V, Ft, Fl, Tfm, Ffs, δ₀]`.
pub type Input = SVector<f64, NU>;

/// Indices into the state vector.
pub mod idx {
    pub const CURRENT: usize = 0;
    pub const THETA_M: usize = 1;
    pub const OMEGA_M: usize = 2;
    pub const THETA_S: usize = 3;
    pub const OMEGA_S: usize = 4;
    pub const X_SLED: usize = 5;
    pub const V_SLED: usize = 6;
    pub const MODE_Q: usize = 7;
    pub const MODE_QDOT: usize = 8;
}

/// Indices into the input vector.
pub mod input {
    pub const VOLTAGE: usize = 0;
    pub const FORCE: usize = 1;
    pub const LOAD: usize = 2;
    pub const FRICTION_MOTOR: usize = 3;
    pub const FRICTION_SLED: usize = 4;
    pub const NUT_OFFSET: usize = 5;
}

/// State of the nut's flanks (elastic nut with backlash).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// On the + flank (`δ ≥ b/2`) or preloaded (no backlash).
    Positive,
    /// Inside the gap `|δ| < b/2`: no axial force.
    Gap,
    /// On the − flank (`δ ≤ −b/2`).
    Negative,
}

/// Which bodies are stuck and how the nut touches: one linear piece of the drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mode {
    pub motor_stuck: bool,
    pub sled_stuck: bool,
    pub contact: Contact,
}

impl Mode {
    /// Everything slipping, nut in contact: the plant of [`Plant::new`].
    pub const FREE: Mode = Mode {
        motor_stuck: false,
        sled_stuck: false,
        contact: Contact::Positive,
    };

    /// Index 0..12 of the mode.
    #[inline]
    pub fn index(self) -> usize {
        let c = match self.contact {
            Contact::Positive => 0,
            Contact::Gap => 1,
            Contact::Negative => 2,
        };
        (self.motor_stuck as usize) | (self.sled_stuck as usize) << 1 | c << 2
    }
}

/// `ẋ = A x + B u` for one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    pub a: SMatrix<f64, NX, NX>,
    pub b: SMatrix<f64, NX, NU>,
    /// Screw ratio `r = p/2π`, m/rad.
    pub r: f64,
    /// Whether the sled is its own body (`axial.model: elastic`).
    pub elastic: bool,
}

impl Plant {
    /// A and B with everything slipping and the nut in contact (see the module doc).
    pub fn new(p: &AxisParams) -> Self {
        Self::with_mode(p, Mode::FREE)
    }

    /// A and B of one linear piece: stuck bodies' velocity rows zeroed, the
    /// axial spring removed inside the backlash gap.
    pub fn with_mode(p: &AxisParams, mode: Mode) -> Self {
        use idx::*;
        let m = &p.motor;
        let (kc, bc) = (
            p.coupling.stiffness_nm_per_rad,
            p.coupling.damping_nm_s_per_rad,
        );
        let r = p.screw_ratio();
        let bl = p.sled.viscous_damping_n_s_per_m;
        let elastic = p.axial.elastic();

        let mut a = SMatrix::<f64, NX, NX>::zeros();
        let mut b = SMatrix::<f64, NX, NU>::zeros();

        // L di/dt = V − R i − ke ωm
        a[(CURRENT, CURRENT)] = -m.resistance_ohm / m.inductance_h;
        a[(CURRENT, OMEGA_M)] = -m.back_emf_v_s_per_rad / m.inductance_h;
        b[(CURRENT, input::VOLTAGE)] = 1.0 / m.inductance_h;

        a[(THETA_M, OMEGA_M)] = 1.0;

        // Jm dωm/dt = kt i − kc(θm − θs) − bc(ωm − ωs) − bm ωm + Tfm
        let jm = m.rotor_inertia_kg_m2;
        a[(OMEGA_M, CURRENT)] = m.torque_constant_nm_per_a / jm;
        a[(OMEGA_M, THETA_M)] = -kc / jm;
        a[(OMEGA_M, THETA_S)] = kc / jm;
        a[(OMEGA_M, OMEGA_M)] = -(bc + m.viscous_damping_nm_s_per_rad) / jm;
        a[(OMEGA_M, OMEGA_S)] = bc / jm;
        b[(OMEGA_M, input::FRICTION_MOTOR)] = 1.0 / jm;

        a[(THETA_S, OMEGA_S)] = 1.0;

        if elastic {
            let js = p.screw.inertia_kg_m2;
            let ms = p.sled.mass_kg;
            let (ka, ca) = if mode.contact == Contact::Gap {
                (0.0, 0.0)
            } else {
                (p.axial.stiffness_n_per_m, p.axial.damping_n_s_per_m)
            };
            // Js dωs/dt = kc(θm − θs) + bc(ωm − ωs) + r[k_a(xs − r θs − δ₀) + c_a(vs − r ωs)]
            a[(OMEGA_S, THETA_M)] = kc / js;
            a[(OMEGA_S, THETA_S)] = -(kc + r * r * ka) / js;
            a[(OMEGA_S, OMEGA_M)] = bc / js;
            a[(OMEGA_S, OMEGA_S)] = -(bc + r * r * ca) / js;
            a[(OMEGA_S, X_SLED)] = r * ka / js;
            a[(OMEGA_S, V_SLED)] = r * ca / js;
            b[(OMEGA_S, input::NUT_OFFSET)] = -r * ka / js;
            a[(X_SLED, V_SLED)] = 1.0;
            // m dvs/dt = −k_a(xs − r θs − δ₀) − c_a(vs − r ωs) − bl vs − Ft − Fl + Ffs
            a[(V_SLED, X_SLED)] = -ka / ms;
            a[(V_SLED, THETA_S)] = r * ka / ms;
            a[(V_SLED, V_SLED)] = -(ca + bl) / ms;
            a[(V_SLED, OMEGA_S)] = r * ca / ms;
            b[(V_SLED, input::FORCE)] = -1.0 / ms;
            b[(V_SLED, input::LOAD)] = -1.0 / ms;
            b[(V_SLED, input::FRICTION_SLED)] = 1.0 / ms;
            b[(V_SLED, input::NUT_OFFSET)] = ka / ms;
        } else {
            // (Js + m r²) dωs/dt = kc(θm − θs) + bc(ωm − ωs) − r² bl ωs − r (Ft + Fl) + r Ffs
            let jeq = p.screw_side_inertia();
            a[(OMEGA_S, THETA_M)] = kc / jeq;
            a[(OMEGA_S, THETA_S)] = -kc / jeq;
            a[(OMEGA_S, OMEGA_M)] = bc / jeq;
            a[(OMEGA_S, OMEGA_S)] = -(bc + r * r * bl) / jeq;
            b[(OMEGA_S, input::FORCE)] = -r / jeq;
            b[(OMEGA_S, input::LOAD)] = -r / jeq;
            b[(OMEGA_S, input::FRICTION_SLED)] = r / jeq;
            // The sled copies the nut: ẋs = r ωs, v̇s = r ω̇s.
            a[(X_SLED, OMEGA_S)] = r;
            for j in 0..NX {
                a[(V_SLED, j)] = r * a[(OMEGA_S, j)];
            }
            for j in 0..NU {
                b[(V_SLED, j)] = r * b[(OMEGA_S, j)];
            }
        }

        if p.compliance.model == ComplianceModel::Modal {
            // m_f q̈ = −Ft − c_f q̇ − k_f q
            let c = &p.compliance;
            a[(MODE_Q, MODE_QDOT)] = 1.0;
            a[(MODE_QDOT, MODE_Q)] = -c.stiffness_n_per_m / c.mass_kg;
            a[(MODE_QDOT, MODE_QDOT)] = -c.damping_n_s_per_m / c.mass_kg;
            b[(MODE_QDOT, input::FORCE)] = -1.0 / c.mass_kg;
        }

        let mut zero_row = |k: usize| {
            a.row_mut(k).fill(0.0);
            b.row_mut(k).fill(0.0);
        };
        if mode.motor_stuck {
            zero_row(OMEGA_M);
        }
        if mode.sled_stuck {
            zero_row(V_SLED);
            if !elastic {
                zero_row(OMEGA_S);
            }
        }
        Plant { a, b, r, elastic }
    }

    /// Sled position, m.
    #[inline]
    pub fn position(&self, x: &State) -> f64 {
        x[idx::X_SLED]
    }

    /// Sled velocity, m/s.
    #[inline]
    pub fn velocity(&self, x: &State) -> f64 {
        x[idx::V_SLED]
    }

    /// Rest state with the sled at `position` (coupling and nut unloaded, no current).
    pub fn rest_at(&self, position: f64) -> State {
        let mut x = State::zeros();
        x[idx::THETA_S] = position / self.r;
        x[idx::THETA_M] = position / self.r;
        x[idx::X_SLED] = position;
        x
    }

    /// Static equilibrium holding the constant load `Fl` with the position
    /// the encoder reads at `position` (the motor angle `θm = position/r` for a
    /// motor encoder, the sled `xs = position` for a linear scale); returns
    /// the state and the voltage that holds it.
    ///
    /// With every speed zero and no friction force needed (the drive holds the
    /// load), the sled row gives the nut force `F_a = −Fl`, i.e.
    /// `δ = δ₀ − Fl/k_a` (elastic; `δ₀ = ∓b/2 + e_lead` on the flank the load
    /// presses, `δ = 0` rigid); the screw row `kc (θm − θs) = −r F_a = r Fl`;
    /// the motor row `kt i = kc (θm − θs)`, the electrical row `V = R i`.
    ///
    /// Errors: no equilibrium when the motor is uncoupled (`kc = 0`) under a
    /// load, and a holding voltage beyond the supply (the axis would slide).
    /// Without a load and with `kc = 0` it is the plain rest state, 0 V.
    pub fn holding_at(&self, position: f64, p: &AxisParams) -> Result<(State, f64)> {
        use crate::params::EncoderMount;
        let kc = p.coupling.stiffness_nm_per_rad;
        let fl = p.sled.load_force_n;
        let mut x = self.rest_at(position);
        if kc <= 0.0 {
            if fl != 0.0 {
                return Err(Error::param(
                    "sled.load_force_n",
                    format!("{fl} N cannot be held at rest: the motor is uncoupled (coupling.stiffness_nm_per_rad = 0)"),
                ));
            }
            return Ok((x, 0.0));
        }
        let r = self.r;
        let delta = if self.elastic {
            let b = p.axial.backlash_m;
            // The load presses the sled towards −x for Fl > 0: the − flank carries it.
            let flank = if fl > 0.0 {
                -0.5 * b
            } else if fl < 0.0 {
                0.5 * b
            } else {
                0.0
            };
            flank + p.axial.lead_error_at(position) - fl / p.axial.stiffness_n_per_m
        } else {
            0.0
        };
        let wind = r * fl / kc; // θm − θs
        let (theta_m, theta_s, xs) = match p.encoder.mount {
            EncoderMount::Motor => {
                let tm = position / r;
                let ts = tm - wind;
                (tm, ts, r * ts + delta)
            }
            EncoderMount::Sled => {
                let ts = (position - delta) / r;
                (ts + wind, ts, position)
            }
        };
        let i = kc * (theta_m - theta_s) / p.motor.torque_constant_nm_per_a;
        let v = p.motor.resistance_ohm * i;
        let supply = p.motor.supply_voltage_v;
        if v.is_nan() || v.abs() > supply {
            return Err(Error::param(
                "sled.load_force_n",
                format!(
                    "{fl} N cannot be held: it takes {i:.3} A, {v:.2} V at rest, beyond the {supply} V supply"
                ),
            ));
        }
        x[idx::THETA_M] = theta_m;
        x[idx::THETA_S] = theta_s;
        x[idx::X_SLED] = xs;
        x[idx::CURRENT] = i;
        Ok((x, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::fixtures;

    /// Bare motor (coupling removed) at constant V: the steady state of the
    /// electrical and motor rows solves `R i + ke ω = V`, `kt i = bm ω`, which
    /// by construction of ke and bm from Table 1 is 3600 rpm at 0.36 A.
    #[test]
    fn bare_motor_steady_state_is_table_1_no_load_point() {
        let mut p = fixtures::axis();
        p.coupling.stiffness_nm_per_rad = 0.0;
        p.coupling.damping_nm_s_per_rad = 0.0;
        let pl = Plant::new(&p);
        // Solve the 2×2 block [A_ii A_iω; A_ωi A_ωω] [i ω]ᵀ = −[V/L 0]ᵀ.
        let a = pl.a;
        let m = nalgebra::Matrix2::new(a[(0, 0)], a[(0, 2)], a[(2, 0)], a[(2, 2)]);
        let rhs = nalgebra::Vector2::new(-24.0 * pl.b[(0, 0)], 0.0);
        let s = m.lu().solve(&rhs).unwrap();
        let rpm = s[1] * 60.0 / (2.0 * std::f64::consts::PI);
        approx::assert_relative_eq!(s[0], 0.36, max_relative = 1e-12);
        approx::assert_relative_eq!(rpm, 3600.0, max_relative = 1e-12);
    }

    fn elastic_axis() -> AxisParams {
        let mut p = fixtures::axis();
        p.axial = crate::axial::AxialParams {
            model: crate::axial::AxialModel::Elastic,
            stiffness_n_per_m: 3e7,
            damping_n_s_per_m: 800.0,
            backlash_m: 0.0,
            lead_error: vec![],
        };
        p
    }

    /// The holding state is an equilibrium: A x + B u = 0 with u = [V, 0, Fl, 0, 0, δ₀],
    /// for both nut models and both encoder mounts, and the encoder's shaft
    /// (motor angle or sled) sits at the requested position.
    #[test]
    fn holding_state_is_an_equilibrium() {
        use crate::params::EncoderMount;
        for (elastic, mount, backlash) in [
            (false, EncoderMount::Motor, 0.0),
            (true, EncoderMount::Motor, 0.0),
            (true, EncoderMount::Sled, 0.0),
            (true, EncoderMount::Sled, 20e-6),
        ] {
            let mut p = if elastic {
                elastic_axis()
            } else {
                fixtures::axis()
            };
            p.axial.backlash_m = backlash;
            p.sled.load_force_n = 58.86;
            p.encoder.mount = mount;
            let pl = Plant::with_mode(
                &p,
                Mode {
                    contact: if backlash > 0.0 {
                        Contact::Negative
                    } else {
                        Contact::Positive
                    },
                    ..Mode::FREE
                },
            );
            let (x, v) = pl.holding_at(0.05, &p).unwrap();
            let u =
                Input::from_column_slice(&[v, 0.0, p.sled.load_force_n, 0.0, 0.0, -0.5 * backlash]);
            let dx = pl.a * x + pl.b * u;
            // Round-off scale of each row: the sum of its terms' magnitudes.
            let scale = pl.a.abs() * x.abs() + pl.b.abs() * u.abs();
            for k in 0..NX {
                assert!(
                    dx[k].abs() <= 1e-13 * scale[k],
                    "{elastic} {mount:?} row {k}: {} of {}",
                    dx[k],
                    scale[k]
                );
            }
            let read = match mount {
                EncoderMount::Motor => x[idx::THETA_M] * pl.r,
                EncoderMount::Sled => x[idx::X_SLED],
            };
            assert!((read - 0.05).abs() < 1e-15);
            // The equilibrium of an elastic nut: the spring carries the load, 58.86 N / 3e7 N/m.
            if elastic {
                let delta = x[idx::X_SLED] - pl.r * x[idx::THETA_S];
                assert!((delta - (-0.5 * backlash - 58.86 / 3e7)).abs() < 1e-15);
            }
        }
    }

    /// A load the supply cannot hold is refused with the key and the figures.
    #[test]
    fn holding_beyond_the_supply_is_an_error() {
        let mut p = fixtures::axis();
        p.sled.load_force_n = 5000.0;
        let e = Plant::new(&p).holding_at(0.05, &p).unwrap_err().to_string();
        assert!(
            e.starts_with("sled.load_force_n: 5000 N cannot be held"),
            "{e}"
        );
        assert!(e.contains("beyond the 24 V supply"), "{e}");
    }

    /// Rigid nut: the sled rows copy r θs, r ωs exactly (A row V_SLED = r × row ω_s).
    #[test]
    fn rigid_sled_rows_copy_the_screw() {
        let p = fixtures::axis();
        let pl = Plant::new(&p);
        let x = State::from_column_slice(&[
            1.0,
            0.3,
            -20.0,
            0.2,
            10.0,
            0.2 * pl.r,
            10.0 * pl.r,
            0.0,
            0.0,
        ]);
        let u = Input::from_column_slice(&[12.0, 30.0, 5.0, 0.01, -3.0, 0.0]);
        let dx = pl.a * x + pl.b * u;
        assert!((dx[idx::X_SLED] - pl.r * dx[idx::THETA_S]).abs() < 1e-15);
        assert!((dx[idx::V_SLED] - pl.r * dx[idx::OMEGA_S]).abs() < 1e-12 * dx[idx::V_SLED].abs());
    }
}
