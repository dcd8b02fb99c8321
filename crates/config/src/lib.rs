//! The plant and scenario files of hydrohil: their TOML formats, `--set key=value`
//! overrides, and validation that names the file, the key, the value and what is allowed.
//!
//! - [`load_experiment`]: a scenario file, the plant file it names, overrides, and the
//!   step-size check against [`hydrohil_model::largest_stable_step`].
//! - [`load_plant`]: a plant file alone.
//! - [`faults`]: `[[faults]]` tables, validated into the model's fault specs.
//! - [`Scenario`]: duration, solver, output, loads and per-axis controllers and references.
//!
//! The formats are documented in `docs/config.md`.
#![deny(missing_docs)]

mod error;
pub mod faults;
mod load;
mod overrides;
mod scenario;

pub use error::ConfigError;
pub use faults::{FaultEntry, resolve_faults};
pub use load::{
    Experiment, load_experiment, load_experiment_with, load_plant, parse_plant, parse_scenario, parse_toml,
    read,
};
pub use overrides::{Override, Target};
pub use scenario::{
    Axes, AxisSpec, Loads, OutputSpec, ProfileSpec, ReferenceSpec, Scenario, SegmentSpec, Solver, Unit,
};
