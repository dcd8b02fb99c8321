//! Configuration errors: each names the file, and where it can, the key, value and rule.

use std::path::PathBuf;

/// Why a plant or scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("{}: not valid TOML: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A key is unknown, missing, or of the wrong type.
    #[error("{}: {key}: {message}", path.display())]
    Key {
        /// The file.
        path: PathBuf,
        /// Dotted key path.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A value breaks its rule.
    #[error("{}: {key} = {value}: {allowed}", path.display())]
    Value {
        /// The file.
        path: PathBuf,
        /// Dotted key path.
        key: String,
        /// The value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A value given by `--set` breaks its rule.
    #[error("--set {text}: {key} = {value}: {allowed} (overrides {})", path.display())]
    SetValue {
        /// The `--set` argument as given.
        text: String,
        /// The file whose key it overrides.
        path: PathBuf,
        /// Dotted key path.
        key: String,
        /// The value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A key given by `--set` is unknown or its value of the wrong type.
    #[error("--set {text}: {key}: {message} (overrides {})", path.display())]
    SetKey {
        /// The `--set` argument as given.
        text: String,
        /// The file whose key it overrides.
        path: PathBuf,
        /// Dotted key path.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Several values break their rules.
    #[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    Many(Vec<ConfigError>),
    /// A `--set` argument is malformed.
    #[error(
        "--set {text}: {message}\nfix: write --set dotted.key=value, e.g. --set solver.step=1e-4 or --set valve.spool.enabled=false"
    )]
    Override {
        /// The argument.
        text: String,
        /// What is wrong.
        message: String,
    },
    /// The solver step is larger than the integrator tolerates for these parameters.
    #[error(
        "{origin}: solver.step = {step} s: too large for explicit RK4 with these plant parameters: {estimate}\nfix: use --set solver.step={suggest:.1e} (or smaller), or pass --force to run anyway"
    )]
    Unstable {
        /// The scenario file.
        path: PathBuf,
        /// Where the step was given: the scenario file, or `--set solver.step=…`.
        origin: String,
        /// The requested step.
        step: f64,
        /// The estimate, in words.
        estimate: String,
        /// A safe step to suggest.
        suggest: f64,
    },
}
