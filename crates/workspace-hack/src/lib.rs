//! No code: this crate only unifies the features of dependencies shared by the CLI and
//! the Python extension (see its Cargo.toml), so both release builds share one
//! `target/release` instead of rebuilding half of it.
