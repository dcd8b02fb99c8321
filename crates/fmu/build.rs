//! Builds this crate's own `cdylib` (the FMU binary) in a nested, release-mode cargo
//! invocation and leaves it at `$OUT_DIR/hydrohil_fmu.so`, where `src/lib.rs` embeds it
//! with `include_bytes!`. So `cargo build --release` of the CLI on a fresh clone yields a
//! `hydrohil` executable that can write complete FMUs with no other file next to it.
//!
//! - Recursion: the nested build sets `HYDROHIL_FMU_INNER=1`; this script then writes an
//!   empty placeholder instead (the inner library needs no embedded copy of itself).
//! - Locks: the nested cargo uses its own target dir (`<target>/hydrohil-fmu-cdylib`), so it
//!   never waits on the outer build's target-dir lock; it runs `--offline` against the
//!   workspace `Cargo.lock` (the outer cargo has already fetched every crate it needs).
//! - `HYDROHIL_FMU_SO=/path/to/lib.so` skips the nested build and embeds that file (for
//!   packagers and cross builds).

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let out_dir = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    let dest = out_dir.join("hydrohil_fmu.so");
    println!("cargo:rerun-if-env-changed=HYDROHIL_FMU_INNER");
    println!("cargo:rerun-if-env-changed=HYDROHIL_FMU_SO");
    if env::var_os("HYDROHIL_FMU_INNER").is_some() {
        std::fs::write(&dest, b"").expect("write placeholder");
        return;
    }
    if let Some(so) = env::var_os("HYDROHIL_FMU_SO") {
        println!("cargo:rerun-if-changed={}", Path::new(&so).display());
        std::fs::copy(&so, &dest).expect("copy HYDROHIL_FMU_SO");
        return;
    }
    let manifest_dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let workspace = manifest_dir.join("../..");
    for p in [
        "crates/fmu/src",
        "crates/fmu/Cargo.toml",
        "crates/model/src",
        "crates/model/Cargo.toml",
        "Cargo.lock",
    ] {
        println!("cargo:rerun-if-changed={}", workspace.join(p).display());
    }
    let target = env::var("TARGET").expect("TARGET");
    if target != "x86_64-unknown-linux-gnu" {
        println!(
            "cargo:warning=hydrohil-fmu: FMUs are built for x86_64-linux only; target {target} gets no FMU binary"
        );
        std::fs::write(&dest, b"").expect("write placeholder");
        return;
    }
    // <target-dir>/<profile>/build/hydrohil-fmu-<hash>/out → <target-dir>/hydrohil-fmu-cdylib,
    // shared by debug and release outer builds.
    let inner_target = out_dir
        .ancestors()
        .nth(4)
        .map(|t| t.join("hydrohil-fmu-cdylib"))
        .unwrap_or_else(|| out_dir.join("cdylib-target"));
    let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(&workspace)
        .args([
            "build",
            "--offline",
            "--locked",
            "--release",
            "--lib",
            "-p",
            "hydrohil-fmu",
        ])
        .arg("--target")
        .arg(&target)
        .arg("--target-dir")
        .arg(&inner_target)
        .env("HYDROHIL_FMU_INNER", "1")
        // a small, self-contained binary: no debug info, unwinding kept for catch_unwind
        .env("CARGO_PROFILE_RELEASE_DEBUG", "0")
        .env("CARGO_PROFILE_RELEASE_STRIP", "debuginfo")
        .env("CARGO_PROFILE_RELEASE_PANIC", "unwind")
        // not clippy/check wrappers of the outer invocation
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .env_remove("RUSTC_WRAPPER")
        .env_remove("CLIPPY_ARGS")
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET_DIR");
    let status = cmd
        .status()
        .expect("run the nested cargo build of the FMU library");
    assert!(
        status.success(),
        "nested cargo build of the hydrohil-fmu cdylib failed"
    );
    let so = inner_target
        .join(&target)
        .join("release")
        .join("libhydrohil_fmu.so");
    std::fs::copy(&so, &dest).unwrap_or_else(|e| panic!("copy {}: {e}", so.display()));
}
