//! The scenario's PD controllers and references, sampled once per step.

use hydrohil_config::Scenario;
use hydrohil_control::{Pd, Profile, Reference};
use hydrohil_model::{Outputs, PlantParams};

/// Per axis, an optional reference tracked by a PD controller; axes without one get u = 0.
#[derive(Debug, Clone)]
pub struct Controllers {
    axes: [Option<(Reference, Pd)>; 3],
    moves: [Option<Move>; 3],
}

/// A point-to-point move set at run time: from `from` at `start` to `target` over
/// `duration` (quintic profile), then held. It replaces the axis's scenario reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Start value.
    pub from: f64,
    /// End value.
    pub target: f64,
    /// Start time \[s\].
    pub start: f64,
    /// Duration \[s\] (0: a step).
    pub duration: f64,
}

impl Move {
    /// The value at `t`.
    pub fn at(&self, t: f64) -> f64 {
        if self.duration <= 0.0 || t >= self.start + self.duration {
            return self.target;
        }
        let tau = ((t - self.start) / self.duration).max(0.0);
        self.from + (self.target - self.from) * Profile::Quintic.shape(tau).0
    }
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
        Controllers {
            axes,
            moves: [None; 3],
        }
    }

    fn reference_at(&self, a: usize, reference: &Reference, t: f64) -> f64 {
        match &self.moves[a] {
            Some(m) => m.at(t),
            None => reference.at(t).0,
        }
    }

    /// Replaces axis `a`'s reference, from time `t` on, by a move from its current value to
    /// `target` over `duration` seconds. `false` (nothing changed) if the axis has no
    /// controller. Allocation-free.
    pub fn set_move(&mut self, a: usize, target: f64, duration: f64, t: f64) -> bool {
        let Some((reference, _)) = self.axes.get(a).and_then(|x| x.as_ref()) else {
            return false;
        };
        let from = self.reference_at(a, reference, t);
        self.moves[a] = Some(Move {
            from,
            target,
            start: t,
            duration: duration.max(0.0),
        });
        true
    }

    /// Back to the scenario's references, controllers at rest (gains kept).
    pub fn reset(&mut self) {
        self.moves = [None; 3];
        for (_, pd) in self.axes.iter_mut().flatten() {
            pd.reset();
        }
    }

    /// Axis `a` has a controller.
    pub fn has_axis(&self, a: usize) -> bool {
        self.axes.get(a).is_some_and(|x| x.is_some())
    }

    /// The PD controller of axis `a`, if any.
    pub fn pd(&self, a: usize) -> Option<&Pd> {
        self.axes[a].as_ref().map(|(_, pd)| pd)
    }

    /// Commands and references for time `t` from the measured positions in `o`.
    /// References are NaN on axes without one.
    pub fn update(&mut self, t: f64, o: &Outputs) -> ([f64; 3], [f64; 3]) {
        let mut u = [0.0; 3];
        let mut r = [f64::NAN; 3];
        for a in 0..3 {
            if let Some((reference, _)) = &self.axes[a] {
                r[a] = self.reference_at(a, reference, t);
            }
            if let Some((_, pd)) = &mut self.axes[a] {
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
                r[a] = self.reference_at(a, reference, t);
            }
        }
        r
    }

    /// The PD controller of axis `a`, if any (for run-time tuning).
    pub fn pd_mut(&mut self, a: usize) -> Option<&mut Pd> {
        self.axes[a].as_mut().map(|(_, pd)| pd)
    }
}
