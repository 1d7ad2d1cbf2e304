//! With the `fmu-binary` feature (on in `pyproject.toml`, so every wheel and
//! `pip install` has it), build the FMU binary — the `minimill-fmu` cdylib,
//! which needs no Python where it runs — and embed its bytes in `_core`, so
//! that `minimill fmu` can write a self-contained FMU without cargo on the
//! user's machine. It is a nested `cargo build` into its own target directory
//! (a second build of minimill-core; the outer build holds the lock of the
//! main one), offline-capable: its dependencies are the workspace's own.
//! Without the feature (`cargo test`, `cargo clippy`) nothing is built and
//! `_core.fmu_files(...)["binary"]` is `None`.

use std::env;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if env::var_os("CARGO_FEATURE_FMU_BINARY").is_none() {
        return;
    }
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let workspace = manifest.join("../..");
    for dir in ["crates/minimill-fmu", "crates/minimill-core", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={}", workspace.join(dir).display());
    }
    // The nested build compiles the core through `pgo/rustc-wrapper` as well (it reads the
    // workspace's `.cargo/config.toml`): built again when the core's would be (pgo/README.md).
    println!("cargo:rerun-if-env-changed=MINIMILL_PGO");
    println!("cargo:rerun-if-env-changed=MINIMILL_PGO_DEBUG");
    for file in ["minimill-core.profdata", "rustc-version", "rustc-wrapper"] {
        let path = workspace.join("pgo").join(file);
        if path.exists() {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
    let out = PathBuf::from(env::var("OUT_DIR").expect("set by cargo"));
    // A stable directory (incremental across rebuilds), beside the main target.
    let target_dir = env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("target"))
        .join("fmu-binary");
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.arg("build")
        .arg("--profile")
        .arg("fmu")
        .arg("--lib")
        .arg("-p")
        .arg("minimill-fmu")
        .arg("--manifest-path")
        .arg(workspace.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target_dir)
        // The outer build's flags for the Python extension are not the FMU's.
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("RUSTC_WORKSPACE_WRAPPER");
    let (target, host) = (env::var("TARGET").ok(), env::var("HOST").ok());
    let mut lib_dir = target_dir.clone();
    if let (Some(t), Some(h)) = (&target, &host) {
        if t != h {
            cmd.arg("--target").arg(t);
            lib_dir.push(t);
        }
    }
    lib_dir.push("fmu");
    let status = cmd
        .status()
        .expect("cannot run cargo to build the FMU binary");
    assert!(
        status.success(),
        "building the FMU binary (minimill-fmu) failed"
    );
    let lib = lib_dir.join("libminimill_fmu.so");
    let dest = out.join("minimill_fmu.so");
    std::fs::copy(&lib, &dest)
        .unwrap_or_else(|e| panic!("cannot copy {} to {}: {e}", lib.display(), dest.display()));
}
