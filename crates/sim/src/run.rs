//! One offline experiment, stepped to its end.

use crate::controllers::Controllers;
use crate::record::{Row, make_row};
use crate::valve_table::ValveTable;
use hydrohil_config::Experiment;
use hydrohil_model::fault::{CommandLink, FaultEvent, default_sensor_range};
use hydrohil_model::{
    FaultHost, FaultKind, FaultSet, FaultSpec, FaultTarget, Inputs, NumericalFault, Outputs, Plant,
    PlantError,
};

/// What drives the valves.
#[derive(Debug, Clone)]
pub enum Drive {
    /// The scenario's PD controllers.
    Controllers,
    /// A recorded command table, open loop (`--valve-input`).
    Table(ValveTable),
}

/// Why a run could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The plant could not be built.
    #[error("{0}")]
    Plant(#[from] PlantError),
    /// The integration failed.
    #[error("the simulation diverged: {0}\nfix: reduce solver.step (see `hydrohil check`), or drop --force")]
    Diverged(#[from] NumericalFault),
}

/// An experiment in progress: its plant and its [`Harness`].
pub struct Run {
    plant: Plant,
    harness: Harness,
}

/// Everything of a run but the plant: what drives the valves (controllers or a table),
/// the loads, the faults and the emulated command link, the output cadence and the step
/// count. [`Run`] steps it with its own [`Plant`]; a batch engine steps one harness per
/// lane of a [`hydrohil_model::PlantBatch`] (each lane as a [`FaultHost`]), with the same
/// calls in the same order, so that a lane computes exactly what its `Run` would.
pub struct Harness {
    controllers: Controllers,
    drive: Drive,
    loads: Inputs,
    decimation: u64,
    total: u64,
    k: u64,
    faults: FaultSet,
    link: CommandLink,
    events: Vec<FaultEvent>,
}

/// The longest `link_delay` among `specs` [s].
pub(crate) fn max_link_delay(specs: &[FaultSpec]) -> f64 {
    specs
        .iter()
        .filter(|f| f.kind == FaultKind::LinkDelay)
        .map(|f| f.value.unwrap_or(0.0))
        .sum()
}

impl Run {
    /// Builds the plant and controllers of `exp`, with the scenario's scripted faults.
    pub fn new(exp: &Experiment, drive: Drive) -> Result<Run, RunError> {
        Run::with_faults(exp, drive, &exp.scenario.fault_specs())
    }

    /// Builds the plant and controllers of `exp` with the faults `specs` (in place of the
    /// scenario's). Offline, the controllers' commands reach the valves through an
    /// emulated command link, so `frame_loss` and `link_delay` act as on the target;
    /// `sensor_dropout` reads the mid-point or a rail of the default sensor ranges
    /// ([`default_sensor_range`]).
    pub fn with_faults(exp: &Experiment, drive: Drive, specs: &[FaultSpec]) -> Result<Run, RunError> {
        let s = &exp.scenario;
        let h = s.solver.step;
        let plant = Plant::new(&exp.plant, h)?;
        let params = exp.plant;
        let faults = FaultSet::scripted(h, specs, |t| match t {
            FaultTarget::Sensor(i) => default_sensor_range(&params, i as usize),
            _ => [0.0, 0.0],
        });
        let controllers = Controllers::from_scenario(s, &exp.plant, h);
        Ok(Run {
            plant,
            harness: Harness {
                controllers,
                drive,
                loads: Inputs {
                    u: [0.0; 3],
                    tau_ext: [s.loads.tau_ext1, s.loads.tau_ext2],
                    f_ext: s.loads.f_ext,
                },
                decimation: s.output.decimation as u64,
                total: (s.duration / h).round() as u64,
                k: 0,
                faults,
                link: CommandLink::new(h, max_link_delay(specs), [0.0; 3]),
                events: Vec::new(),
            },
        })
    }

    /// The plant and the harness, apart (for a batch engine).
    pub fn into_parts(self) -> (Plant, Harness) {
        (self.plant, self.harness)
    }

    /// A run of `plant` and `harness` (as [`Run::into_parts`] gave them).
    pub fn from_parts(plant: Plant, harness: Harness) -> Run {
        Run { plant, harness }
    }

    /// The faults switched on and off so far, in time order (for `faults.csv`).
    pub fn fault_events(&self) -> &[FaultEvent] {
        self.harness.fault_events()
    }

    /// The run's faults.
    pub fn faults(&self) -> &FaultSet {
        &self.harness.faults
    }

    /// Steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        self.harness.total
    }

    /// Steps done.
    pub fn steps_done(&self) -> u64 {
        self.harness.k
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Whether the run has reached its duration.
    pub fn finished(&self) -> bool {
        self.harness.finished()
    }

    /// Samples inputs at the current time, records a row if this is an output sample
    /// (passed to `sink`), and, unless finished, advances one step. Returns whether a step
    /// was taken.
    pub fn advance(&mut self, sink: &mut impl FnMut(&Row)) -> Result<bool, RunError> {
        let t = self.plant.time();
        self.harness.update_faults(t, &mut self.plant);
        let Some(inputs) = self.harness.inputs(t, self.plant.outputs(), sink) else {
            return Ok(false);
        };
        self.plant.step(&inputs)?;
        self.harness.stepped();
        Ok(true)
    }

    /// Runs to the end, passing each output row to `sink` and calling `progress(steps)`
    /// every 4096 steps; stops early (cleanly, after the current step) when `stop()` says so.
    pub fn run(
        &mut self,
        mut sink: impl FnMut(&Row),
        mut progress: impl FnMut(u64),
        stop: impl Fn() -> bool,
    ) -> Result<(), RunError> {
        while self.advance(&mut sink)? {
            if self.harness.k.is_multiple_of(4096) {
                progress(self.harness.k);
                if stop() {
                    break;
                }
            }
        }
        Ok(())
    }
}

impl Harness {
    /// The faults switched on and off so far, in time order.
    pub fn fault_events(&self) -> &[FaultEvent] {
        &self.events
    }

    /// Steps done.
    pub fn steps_done(&self) -> u64 {
        self.k
    }

    /// Whether the run has reached its duration.
    pub fn finished(&self) -> bool {
        self.k >= self.total
    }

    /// First call of a period: switches the faults for time `t` (the plant's time) on
    /// `plant`, the run's plant or its batch lane.
    pub fn update_faults(&mut self, t: f64, plant: &mut (impl FaultHost + ?Sized)) {
        let events = &mut self.events;
        self.faults.update(t, plant, |e| events.push(e));
    }

    /// Second call: from the plant's `outputs` at time `t`, the sensed values, the valve
    /// commands (controllers or table) through the command link, the output row if this
    /// is an output sample (to `sink`); then the inputs of the next step, or `None` when
    /// the run has reached its duration. After the step, call [`Harness::stepped`].
    pub fn inputs(&mut self, t: f64, outputs: &Outputs, sink: &mut impl FnMut(&Row)) -> Option<Inputs> {
        let sensed = self.faults.sense(outputs);
        let (u, refs) = match &self.drive {
            Drive::Controllers => self.controllers.update(t, &sensed),
            Drive::Table(table) => (table.at(t), self.controllers.references(t)),
        };
        let u = self.link.pass(&mut self.faults, u);
        if self.k.is_multiple_of(self.decimation) {
            sink(&make_row(t, refs, u, outputs));
        }
        if self.finished() {
            return None;
        }
        Some(Inputs { u, ..self.loads })
    }

    /// The plant took the step [`Harness::inputs`] asked for.
    pub fn stepped(&mut self) {
        self.k += 1;
    }
}
