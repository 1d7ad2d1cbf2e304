//! minimill-core: the physics of a three-axis mini milling centre.
//!
//! Pure Rust, no Python types. Every axis is the seed paper's closed-loop
//! electromechanical drive (DC motor, elastic coupling, ball screw, sled,
//! encoder, controller); see `shared/DESIGN.md` for the conventions.

/// Crate version, exposed so the binding can report it.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub mod axial;
pub mod cascade;
pub mod chatter;
pub mod closed_loop;
pub mod contour;
pub mod controller;
pub mod cutting;
pub mod design;
pub mod discretize;
pub mod encoder;
pub mod error;
pub mod friction;
pub mod hunting;
pub mod job;
pub mod linear;
pub mod machine;
pub mod metrics;
pub mod motion_sampling;
pub mod open_loop;
pub mod oscillation;
pub mod params;
pub mod plant;
pub mod prefault;
pub mod rng;
pub mod schema;
pub mod switching;
pub mod threads;
pub mod tree;

pub use error::{Error, Result};
pub use machine::MachineParams;
pub use params::AxisParams;
