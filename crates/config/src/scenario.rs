//! The scenario file: what to run, for how long, and how each axis is driven.

use hydrohil_control::{Pd, PdGains, Profile, Reference, Segment};
use serde::{Deserialize, Serialize};

/// A scenario (see `docs/config.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text, shown in plot titles.
    #[serde(default)]
    pub description: Option<String>,
    /// Simulated time [s].
    pub duration: f64,
    /// Plant file, relative to the scenario file.
    pub plant: String,
    /// Integrator settings.
    #[serde(default)]
    pub solver: Solver,
    /// Output settings.
    #[serde(default)]
    pub output: OutputSpec,
    /// Constant external loads.
    #[serde(default)]
    pub loads: Loads,
    /// Per-axis controllers and references; an axis left out has its valve held at 0.
    #[serde(default)]
    pub axis: Axes,
    /// Scripted faults, `[[faults]]` tables (see [`crate::faults`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<crate::faults::FaultEntry>,
    /// I/O board of the real-time target (`hydrohil serve`); ignored offline.
    #[serde(default)]
    pub io: Option<toml::Table>,
    /// Real-time executive settings of the target (`hydrohil serve`); ignored offline.
    #[serde(default)]
    pub rt: Option<toml::Table>,
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// RK4 step h [s] (default 5e-4, as in the paper).
    #[serde(default = "default_step")]
    pub step: f64,
}

fn default_step() -> f64 {
    5e-4
}

impl Default for Solver {
    fn default() -> Self {
        Solver { step: default_step() }
    }
}

/// Output settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write one `run.csv` row every `decimation` steps (default 10: every 5 ms at 0.5 ms).
    #[serde(default = "default_decimation")]
    pub decimation: u32,
}

fn default_decimation() -> u32 {
    10
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            decimation: default_decimation(),
        }
    }
}

/// Constant external loads.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Loads {
    /// External torque on joint 1 [N m] (default 0).
    #[serde(default)]
    pub tau_ext1: f64,
    /// External torque on joint 2 [N m] (default 0).
    #[serde(default)]
    pub tau_ext2: f64,
    /// External force on the piston [N] (default 0), on top of the load's weight.
    #[serde(default)]
    pub f_ext: f64,
}

/// The three axes.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// Joint 1 (vane 1).
    #[serde(default)]
    pub theta1: Option<AxisSpec>,
    /// Joint 2 (vane 2).
    #[serde(default)]
    pub theta2: Option<AxisSpec>,
    /// Linear axis (cylinder).
    #[serde(default)]
    pub xp: Option<AxisSpec>,
}

impl Axes {
    /// The axes in order (θ1, θ2, xp).
    pub fn as_array(&self) -> [Option<&AxisSpec>; 3] {
        [self.theta1.as_ref(), self.theta2.as_ref(), self.xp.as_ref()]
    }
}

/// One axis under PD control tracking a reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// PD gains in SI units (per rad or per m), whatever the reference's unit.
    pub controller: PdGains,
    /// The reference trajectory.
    #[serde(default)]
    pub reference: ReferenceSpec,
}

/// Unit of a reference's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    /// SI: rad for vanes, m for the cylinder (default).
    #[default]
    Si,
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
    /// Metres.
    M,
    /// Millimetres.
    Mm,
}

impl Unit {
    /// Factor to SI.
    pub fn to_si(self) -> f64 {
        match self {
            Unit::Si | Unit::Rad | Unit::M => 1.0,
            Unit::Deg => core::f64::consts::PI / 180.0,
            Unit::Mm => 1e-3,
        }
    }

    /// Whether the unit fits a rotary (`true`) or linear axis.
    pub fn fits(self, rotary: bool) -> bool {
        match self {
            Unit::Si => true,
            Unit::Rad | Unit::Deg => rotary,
            Unit::M | Unit::Mm => !rotary,
        }
    }
}

/// A reference trajectory: an initial value and point-to-point segments.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Unit of `initial` and the targets: "si" (default), "rad", "deg", "m", "mm".
    #[serde(default)]
    pub unit: Unit,
    /// Value before the first segment (default: the plant's initial position).
    #[serde(default)]
    pub initial: Option<f64>,
    /// Moves, in time order, not overlapping.
    #[serde(default)]
    pub segments: Vec<SegmentSpec>,
}

/// One move of a reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// End position, in the reference's unit.
    pub target: f64,
    /// Start time [s].
    pub start: f64,
    /// Move time [s].
    pub duration: f64,
    /// "quintic" (default) or "trapezoid".
    #[serde(default)]
    pub profile: ProfileSpec,
    /// Trapezoid only: fraction of the move spent accelerating, (0, 0.5] (default 0.25).
    #[serde(default)]
    pub accel_fraction: Option<f64>,
}

/// Profile names in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProfileSpec {
    /// Minimum-jerk quintic.
    #[default]
    Quintic,
    /// Trapezoidal velocity.
    Trapezoid,
}

impl Scenario {
    /// The scripted faults as the model's specs (validated when the scenario was loaded).
    pub fn fault_specs(&self) -> Vec<hydrohil_model::FaultSpec> {
        crate::faults::resolve_faults(
            std::path::Path::new("(scenario)"),
            "faults",
            &self.faults,
            self.duration,
        )
        .expect("faults are validated at load")
    }
}

impl AxisSpec {
    /// The reference in SI units, starting from `default_initial` if none is given.
    pub fn reference(&self, default_initial: f64) -> Result<Reference, hydrohil_control::ReferenceError> {
        let r = &self.reference;
        let k = r.unit.to_si();
        let segs = r
            .segments
            .iter()
            .map(|s| Segment {
                target: s.target * k,
                start: s.start,
                duration: s.duration,
                profile: match s.profile {
                    ProfileSpec::Quintic => Profile::Quintic,
                    ProfileSpec::Trapezoid => Profile::Trapezoid {
                        accel_fraction: s.accel_fraction.unwrap_or(0.25),
                    },
                },
            })
            .collect();
        Reference::new(r.initial.map(|v| v * k).unwrap_or(default_initial), segs)
    }

    /// The PD controller sampled every `h` seconds.
    pub fn controller(&self, h: f64) -> Pd {
        Pd::new(self.controller, h)
    }
}
