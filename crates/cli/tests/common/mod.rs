//! Helpers shared by the CLI's integration tests: where the repository is, and running the
//! `hydrohil` binary from it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (scenario and plant paths in the tests are relative to it).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `hydrohil ARGS` in the repository root and waits for it.
pub fn hydrohil(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hydrohil"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap()
}
