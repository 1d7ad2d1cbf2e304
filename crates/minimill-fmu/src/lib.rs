//! minimill-fmu: minimill's axis drives as FMI co-simulation FMUs.
//!
//! One binary serves every machine file: `minimill fmu` writes the machine's
//! values into the FMU's `resources/minimill.txt` ([`config`]) and its
//! `modelDescription.xml` ([`description`], FMI 3.0 or 2.0); the binary
//! (this crate built as a cdylib, the C entry points of [`ffi`]) reads the
//! resources at instantiation and steps [`model::Model`], which runs
//! `minimill-core`'s own exact discretization and closed loop.
//!
//! Why our own C-ABI layer and not the rust-fmi project's `fmi-export`: that
//! crate fixes the variables at compile time (a `#[derive(FmuModel)]` struct
//! whose fields are the variables) and writes the modelDescription with its
//! `cargo fmi bundle` tool, so each machine file would need its own build —
//! with cargo on the user's machine. Here the variables and their start values
//! come from the machine file at export time, and the one compiled binary
//! ships in the Python wheel. `fmi-export` is also FMI 3.0 only (we export
//! 2.0 as well) and brings its own dependency tree; the FMI C API needed for
//! co-simulation is small.

pub mod config;
pub mod description;
#[cfg(feature = "export")]
pub mod ffi;
pub mod model;

pub use config::{FmuConfig, Loop};
pub use description::{model_description, FmiVersion};
pub use model::Model;
