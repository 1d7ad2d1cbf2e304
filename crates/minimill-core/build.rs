//! Nothing to generate: this tells cargo when to rebuild the crate for its profile-guided
//! optimisation. The flags come from `pgo/rustc-wrapper` (`.cargo/config.toml`), which cargo
//! does not fingerprint; so a new profile or a change of `MINIMILL_PGO` (instrument, use, off)
//! reruns this script, and that rebuilds the crate (pgo/README.md).

use std::path::Path;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=MINIMILL_PGO");
    println!("cargo:rerun-if-env-changed=MINIMILL_PGO_DEBUG");
    // Only files that exist: cargo reruns for a missing one every time (an sdist has no
    // `pgo/`, and builds without the profile).
    for file in ["minimill-core.profdata", "rustc-version", "rustc-wrapper"] {
        let path = Path::new("../../pgo").join(file);
        if path.exists() {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
}
