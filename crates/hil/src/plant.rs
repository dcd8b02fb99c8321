//! The manipulator model as the executive's plant.

use hydrohil_config::Experiment;
use hydrohil_control::PdGains;
use hydrohil_model::fault::{CommandLink, FaultEvent, MAX_FAULTS, PreparedFault, default_sensor_range};
use hydrohil_model::{
    FaultSet, FaultSpec, FaultTarget, Inputs, Outputs, Plant, PlantError, PreparedParams, STATE_NAMES,
};
use hydrohil_rt::PlantFault;
use hydrohil_sim::{COLUMNS, Controllers, N_COLUMNS, Row, make_row};

/// Plant inputs, in order: the three valve commands (normalised, ±1 = full stroke; safe
/// value 0 = spool centred) and the external loads (safe value: the scenario's constant
/// `[loads]`). Inputs without an `[io] inputs` channel stay at their safe value.
pub const INPUT_NAMES: [&str; 6] = ["u1", "u2", "u3", "tau_ext1", "tau_ext2", "f_ext"];

/// Plant outputs, in order, named as in `run.csv` (SI units; modes −1, 0, 1).
pub const OUTPUT_NAMES: [&str; 21] = [
    "theta1", "omega1", "alpha1", "p1a", "p1b", "xs1", "theta2", "omega2", "alpha2", "p2a", "p2b", "xs2",
    "xp", "vp", "ap", "p3a", "p3b", "xs3", "mode1", "mode2", "mode3",
];

/// Fault reasons per state index (a `PlantFault` carries a `&'static str`).
const FAULT_REASONS: [&str; 18] = [
    "non-finite state theta1",
    "non-finite state omega1",
    "non-finite state p1a",
    "non-finite state p1b",
    "non-finite state theta2",
    "non-finite state omega2",
    "non-finite state p2a",
    "non-finite state p2b",
    "non-finite state xp",
    "non-finite state vp",
    "non-finite state p3a",
    "non-finite state p3b",
    "non-finite state xs1",
    "non-finite state vs1",
    "non-finite state xs2",
    "non-finite state vs2",
    "non-finite state xs3",
    "non-finite state vs3",
];

/// The simulated manipulator driven by the executive.
///
/// Each [`hydrohil_rt::Plant::step`] samples the inputs, advances the model by one fixed
/// step and publishes [`OUTPUT_NAMES`]. The record row follows the offline runner's
/// convention exactly: the row of time `t` holds the state at `t`, the references at `t`
/// and the command applied over `[t, t + h]` — so it is assembled just *before* the step
/// and the file starts at `t = 0`, like `hydrohil run`'s. The scenario's controllers are
/// used only for the references in the record; control comes from outside.
#[derive(Debug, Clone)]
pub struct HilPlant {
    plant: Plant,
    refs: Controllers,
    safe: [f64; 6],
    row: Row,
    loads: Option<[f64; 3]>,
    last_u: [f64; 3],
    rejected: u64,
    /// Scripted (and, through [`HilPlant::insert_fault`], live) faults.
    faults: FaultSet,
    /// The command link under `frame_loss` / `link_delay`.
    link: CommandLink,
    /// What the controller sees: the outputs with the sensor faults applied.
    sensed: Outputs,
    /// Faults switching on and off, preallocated; `events_dropped` counts the overflow.
    events: Vec<FaultEvent>,
    events_dropped: u64,
}

/// The sum of the `link_delay`s of `specs` [s] (the longest they can add up to).
fn link_delays(specs: &[hydrohil_model::FaultSpec]) -> f64 {
    specs
        .iter()
        .filter(|f| f.kind == hydrohil_model::FaultKind::LinkDelay)
        .filter_map(|f| f.value)
        .sum()
}

/// The `[lo, hi]` range `sensor_dropout` reads on `target`: the `[io]` map's channel range
/// if the signal has a channel, else the default sensor range (unused by other faults).
pub fn sensor_range(exp: &Experiment, target: FaultTarget) -> [f64; 2] {
    match target {
        FaultTarget::Sensor(i) => crate::config::executive_config(exp, &crate::ServeOptions::default())
            .ok()
            .and_then(|c| {
                c.io.outputs
                    .iter()
                    .find(|c| c.signal == target.name())
                    .map(|c| c.range)
            })
            .unwrap_or_else(|| default_sensor_range(&exp.plant, i as usize)),
        _ => [0.0, 0.0],
    }
}

/// `spec` prepared under `id` for the plant of `exp` (off the real-time path: it may
/// allocate a delay line), ready for [`HilPlant::insert_fault`].
pub fn prepare_fault(exp: &Experiment, id: u32, spec: FaultSpec) -> PreparedFault {
    PreparedFault::new(id, spec, exp.scenario.solver.step, sensor_range(exp, spec.target))
}

/// The API's ends of the live-fault rings: prepared faults to the loop, and the faults the
/// loop gives back (removed, or refused by a full set) to be dropped off the loop.
pub struct LiveFaultSender {
    /// Prepared faults, each announced by a [`HilCommand::InsertFault`] pushed after it.
    pub tx: rtrb::Producer<PreparedFault>,
    /// Faults back from the loop: pop and drop them.
    pub back: rtrb::Consumer<PreparedFault>,
}

/// The loop's ends of the live-fault rings; [`LiveFaultPort::apply`] is the plant's
/// command handler (`Executive::set_commands`) with live faults.
pub struct LiveFaultPort {
    rx: rtrb::Consumer<PreparedFault>,
    back: rtrb::Producer<PreparedFault>,
}

/// A pair of live-fault rings (room for [`MAX_FAULTS`] faults in flight each way, twice
/// that back).
pub fn live_fault_rings() -> (LiveFaultSender, LiveFaultPort) {
    let (tx, rx) = rtrb::RingBuffer::new(MAX_FAULTS);
    let (back_tx, back) = rtrb::RingBuffer::new(2 * MAX_FAULTS);
    (LiveFaultSender { tx, back }, LiveFaultPort { rx, back: back_tx })
}

impl LiveFaultPort {
    /// Applies `c` to `p` between two steps: [`HilCommand::InsertFault`] pops the next
    /// prepared fault and inserts it, [`HilCommand::RemoveFault`] removes one and sends it
    /// back (nothing is freed here), the rest is [`HilPlant::apply_command`].
    /// Allocation-free. Returns `true` on a reset.
    pub fn apply(&mut self, p: &mut HilPlant, c: HilCommand) -> bool {
        match c {
            HilCommand::InsertFault => {
                if let Ok(f) = self.rx.pop()
                    && let Err(f) = p.insert_fault(f)
                {
                    let _ = self.back.push(f);
                }
                false
            }
            HilCommand::RemoveFault { id } => {
                if let Some(f) = p.remove_fault(id) {
                    let _ = self.back.push(f);
                }
                false
            }
            c => p.apply_command(c),
        }
    }
}

/// Room for fault switches kept for `faults.csv` (each scripted fault switches ≤ 2 times).
const EVENT_CAPACITY: usize = 8 * MAX_FAULTS;

/// A run-time command for the target, fixed-size and `Copy` so it crosses a lock-free
/// ring by value (see [`hydrohil_rt::Executive::set_commands`]). The same type feeds the
/// in-process controller ([`PdController::apply`](crate::PdController::apply)); each side
/// ignores what is not its own.
// By design one fixed-size value (~900 bytes for SetParams): boxing would allocate.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HilCommand {
    /// New plant parameters, validated and precomputed off the real-time thread
    /// (strokes cannot change; such a command is refused and counted).
    SetParams(PreparedParams),
    /// External loads `[tau_ext1 N m, tau_ext2 N m, f_ext N]`, replacing the load inputs.
    SetLoads([f64; 3]),
    /// PD gains of axis 0..3 (theta1, theta2, xp); controller only.
    SetGains {
        /// Axis index.
        axis: u8,
        /// New gains.
        gains: PdGains,
    },
    /// A point-to-point move of axis `axis` from its current reference to `target`
    /// (rad or m) over `duration` seconds, starting now.
    SetReference {
        /// Axis index.
        axis: u8,
        /// Target (SI).
        target: f64,
        /// Duration \[s\].
        duration: f64,
    },
    /// Back to the initial state at t = 0, scenario references, controllers at rest.
    Reset,
    /// Insert the next [`PreparedFault`] of the live-fault ring (its owner pops it and
    /// calls [`HilPlant::insert_fault`]; `PreparedFault` owns buffers, so it travels on a
    /// ring of its own). Plant only.
    InsertFault,
    /// Remove fault `id` ([`HilPlant::remove_fault`]). Plant only.
    RemoveFault {
        /// The fault's id.
        id: u32,
    },
}

impl HilPlant {
    /// The plant and references of `exp` at its initial state.
    pub fn new(exp: &Experiment) -> Result<HilPlant, PlantError> {
        let s = &exp.scenario;
        let h = s.solver.step;
        let plant = Plant::new(&exp.plant, h)?;
        let refs = Controllers::from_scenario(s, &exp.plant, h);
        let l = s.loads;
        let specs = s.fault_specs();
        let faults = FaultSet::scripted(h, &specs, |t| sensor_range(exp, t));
        let mut p = HilPlant {
            plant,
            refs,
            safe: [0.0, 0.0, 0.0, l.tau_ext1, l.tau_ext2, l.f_ext],
            row: [f64::NAN; N_COLUMNS],
            loads: None,
            last_u: [0.0; 3],
            rejected: 0,
            faults,
            // room for the scripted link delays, and for live ones up to 1 s
            link: CommandLink::new(h, link_delays(&specs).max(1.0), [0.0; 3]),
            sensed: Outputs::default(),
            events: Vec::with_capacity(EVENT_CAPACITY),
            events_dropped: 0,
        };
        p.update_faults();
        p.row = p.row_now([0.0; 3]);
        Ok(p)
    }

    /// Switches the faults for the current time and computes the sensed outputs.
    fn update_faults(&mut self) {
        let (events, dropped) = (&mut self.events, &mut self.events_dropped);
        self.faults.update(self.plant.time(), &mut self.plant, |e| {
            if events.len() < events.capacity() {
                events.push(e);
            } else {
                *dropped += 1;
            }
        });
        self.sensed = self.faults.sense(self.plant.outputs());
    }

    /// The faults, scripted and live, with whether each is active.
    pub fn faults(&self) -> &FaultSet {
        &self.faults
    }

    /// Faults switched on and off so far, in time order (for `faults.csv` and reports);
    /// switches beyond the preallocated room are counted by [`HilPlant::fault_events_dropped`].
    pub fn fault_events(&self) -> &[FaultEvent] {
        &self.events
    }

    /// Fault switches not kept.
    pub fn fault_events_dropped(&self) -> u64 {
        self.events_dropped
    }

    /// Command frames lost to `frame_loss` so far.
    pub fn frames_lost(&self) -> u64 {
        self.link.lost()
    }

    /// The live-fault hook: adds a fault prepared off the real-time path (its buffers
    /// allocated by [`PreparedFault::new`]) between two steps; allocation-free. A live
    /// API carries `PreparedFault`s to the loop through a lock-free ring of its own (they
    /// own buffers, so they are not `Copy` like [`HilCommand`]) and gets refused ones back.
    pub fn insert_fault(&mut self, f: PreparedFault) -> Result<(), PreparedFault> {
        self.faults.insert(f)
    }

    /// The live-fault hook: removes fault `id` between two steps; the caller sends it
    /// back to be dropped off the real-time path. Allocation-free.
    pub fn remove_fault(&mut self, id: u32) -> Option<PreparedFault> {
        self.faults.remove(id)
    }

    /// Applies a run-time command between two steps. Allocation-free. Returns `true` when
    /// the plant was re-initialised (a reset).
    pub fn apply_command(&mut self, c: HilCommand) -> bool {
        match c {
            HilCommand::SetParams(p) => {
                if self.plant.apply(&p).is_err() {
                    self.rejected += 1;
                }
                false
            }
            HilCommand::SetLoads(l) => {
                self.loads = Some(l);
                false
            }
            // carried out by the ring's owner, which holds the live-fault rings
            HilCommand::SetGains { .. } | HilCommand::InsertFault => false,
            HilCommand::RemoveFault { id } => {
                let _ = self.remove_fault(id);
                false
            }
            HilCommand::SetReference {
                axis,
                target,
                duration,
            } => {
                let t = self.plant.time();
                if !self.refs.set_move(usize::from(axis), target, duration, t) {
                    self.rejected += 1;
                }
                self.row = self.row_now(self.last_u);
                false
            }
            HilCommand::Reset => {
                self.plant.reset();
                self.faults.reset(&mut self.plant);
                self.link.reset([0.0; 3]);
                self.events.clear();
                self.update_faults();
                self.refs.reset();
                self.last_u = [0.0; 3];
                self.row = self.row_now([0.0; 3]);
                true
            }
        }
    }

    /// Commands refused so far (a stroke change, a reference for an axis without one).
    pub fn rejected_commands(&self) -> u64 {
        self.rejected
    }

    /// The model.
    pub fn model(&self) -> &Plant {
        &self.plant
    }

    /// Writes the current outputs as the controller sees them — the plant's, with the
    /// active sensor faults applied (before any step: the initial state) — into `out`
    /// (length [`OUTPUT_NAMES`]`.len()`).
    pub fn outputs_into(&self, out: &mut [f64]) {
        let o = &self.sensed;
        for a in 0..3 {
            let b = 6 * a;
            out[b] = o.pos[a];
            out[b + 1] = o.vel[a];
            out[b + 2] = o.acc[a];
            out[b + 3] = o.pa[a];
            out[b + 4] = o.pb[a];
            out[b + 5] = o.xs[a];
            out[18 + a] = o.mode[a].as_f64();
        }
    }

    fn row_now(&self, u: [f64; 3]) -> Row {
        let t = self.plant.time();
        make_row(t, self.refs.references(t), u, self.plant.outputs())
    }
}

impl hydrohil_rt::Plant for HilPlant {
    fn input_names(&self) -> &[&'static str] {
        &INPUT_NAMES
    }

    fn output_names(&self) -> &[&'static str] {
        &OUTPUT_NAMES
    }

    fn safe_inputs(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.safe);
    }

    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<(), PlantFault> {
        let u = self
            .link
            .pass(&mut self.faults, [inputs[0], inputs[1], inputs[2]]);
        self.last_u = u;
        self.row = self.row_now(u);
        let l = self.loads.unwrap_or([inputs[3], inputs[4], inputs[5]]);
        let inp = Inputs {
            u,
            tau_ext: [l[0], l[1]],
            f_ext: l[2],
        };
        match self.plant.step(&inp) {
            Ok(_) => {
                self.update_faults();
                self.outputs_into(outputs);
                Ok(())
            }
            Err(f) => Err(PlantFault::new(
                f.t,
                FAULT_REASONS.get(f.state).copied().unwrap_or("non-finite state"),
            )),
        }
    }

    fn time(&self) -> f64 {
        self.plant.time()
    }

    fn record_names(&self) -> &[&'static str] {
        &COLUMNS
    }

    fn record(&self, row: &mut [f64]) {
        row.copy_from_slice(&self.row);
    }
}

// The fault table follows the model's state order.
const _: () = assert!(FAULT_REASONS.len() == STATE_NAMES.len());
