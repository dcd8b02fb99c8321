//! The scenario's PD controllers and references, sampled once per step.

use hydrohil_config::Scenario;
use hydrohil_control::{Pd, Reference};
use hydrohil_model::{Outputs, PlantParams};

/// Per axis, an optional reference tracked by a PD controller; axes without one get u = 0.
#[derive(Debug, Clone)]
pub struct Controllers {
    axes: [Option<(Reference, Pd)>; 3],
}

impl Controllers {
    /// From the scenario; references without an initial value start at the plant's
    /// initial position. The references were validated at load.
    pub fn from_scenario(s: &Scenario, plant: &PlantParams, h: f64) -> Controllers {
        let init = [
            plant.initial.theta1.unwrap_or(plant.vane1.stroke / 2.0),
            plant.initial.theta2.unwrap_or(plant.vane2.stroke / 2.0),
            plant.initial.xp.unwrap_or(plant.cylinder.stroke / 2.0),
        ];
        let specs = s.axis.as_array();
        let axes = [0, 1, 2].map(|a| {
            specs[a].map(|spec| {
                (
                    spec.reference(init[a]).expect("validated at load"),
                    spec.controller(h),
                )
            })
        });
        Controllers { axes }
    }

    /// Commands and references for time `t` from the measured positions in `o`.
    /// References are NaN on axes without one.
    pub fn update(&mut self, t: f64, o: &Outputs) -> ([f64; 3], [f64; 3]) {
        let mut u = [0.0; 3];
        let mut r = [f64::NAN; 3];
        for (a, axis) in self.axes.iter_mut().enumerate() {
            if let Some((reference, pd)) = axis {
                r[a] = reference.at(t).0;
                u[a] = pd.update(r[a], o.pos[a]);
            }
        }
        (u, r)
    }

    /// References only (NaN where none), e.g. for recording a run driven from outside.
    pub fn references(&self, t: f64) -> [f64; 3] {
        let mut r = [f64::NAN; 3];
        for (a, axis) in self.axes.iter().enumerate() {
            if let Some((reference, _)) = axis {
                r[a] = reference.at(t).0;
            }
        }
        r
    }

    /// The PD controller of axis `a`, if any (for run-time tuning).
    pub fn pd_mut(&mut self, a: usize) -> Option<&mut Pd> {
        self.axes[a].as_mut().map(|(_, pd)| pd)
    }
}
