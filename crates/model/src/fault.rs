//! Faults: one model of what can go wrong on the rig, shared by the offline runner, the
//! real-time target and (where it applies) the FMU.
//!
//! A fault is a [`FaultSpec`]: a [`FaultKind`], what it acts on (a [`FaultTarget`]),
//! when (`start ≤ t < end`) and a value whose meaning depends on the kind. Three classes:
//!
//! - **Sensor** faults change what the controller sees, never the plant's truth:
//!   [`FaultSet::sense`] turns the true [`Outputs`] into the sensed ones.
//! - **Plant** faults change the physics: [`FaultSet::update`] folds the active ones into
//!   one [`PlantFaults`] and hands it to [`Plant::set_faults`].
//! - **Link** faults (frame loss, command delay) act on the I/O link of the real-time
//!   target; [`FaultSet::link`] tells the board path what is active.
//!
//! Everything per step is allocation-free. A fault's buffers (the delay line of
//! `sensor_delay`) are allocated when it is *prepared* ([`PreparedFault::new`]), off the
//! real-time path; [`FaultSet::insert`] and [`FaultSet::remove`] move prepared faults in
//! and out by id without allocating, so a live API can add and remove faults through a
//! lock-free command ring and drop the removed ones on its own thread.

use crate::plant::{Outputs, Plant, spool_base};

/// What a [`FaultSet`] acts on: one [`Plant`], or one lane of a [`crate::PlantBatch`]
/// ([`crate::PlantBatch::lane`]).
pub trait FaultHost {
    /// The supply pressure of the plant's parameters, without faults [Pa] (what a
    /// `supply_pressure` ramp starts from).
    fn base_supply_pressure(&self) -> f64;
    /// The spool position of valve `j` (0..3) now (where `valve_stuck` without a value
    /// freezes it).
    fn spool_position(&self, j: usize) -> f64;
    /// Puts the plant faults `f` in force from the next step on, as [`Plant::set_faults`].
    fn set_faults(&mut self, f: &PlantFaults);
}

impl FaultHost for Plant {
    fn base_supply_pressure(&self) -> f64 {
        self.params().supply.pressure
    }
    fn spool_position(&self, j: usize) -> f64 {
        self.state()[spool_base(j)]
    }
    fn set_faults(&mut self, f: &PlantFaults) {
        Plant::set_faults(self, f)
    }
}
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Most faults one set holds (scripted and live together).
pub const MAX_FAULTS: usize = 32;

/// Longest `sensor_delay` / `link_delay` [s].
pub const MAX_DELAY: f64 = 10.0;

/// The pressure difference at which `external_leak`'s flow is given [Pa] (100 bar).
pub const EXTERNAL_LEAK_REFERENCE_DROP: f64 = 100e5;

/// The sensor signals a sensor fault can act on, named as in `run.csv`; per axis
/// `position, velocity, acceleration, pA, pB`.
pub const SENSOR_SIGNALS: [&str; 15] = [
    "theta1", "omega1", "alpha1", "p1a", "p1b", "theta2", "omega2", "alpha2", "p2a", "p2b", "xp", "vp", "ap",
    "p3a", "p3b",
];

/// The axes a plant fault can act on (as `[axis.*]` in the scenario).
pub const AXIS_NAMES: [&str; 3] = ["theta1", "theta2", "xp"];

/// The valves.
pub const VALVE_NAMES: [&str; 3] = ["valve1", "valve2", "valve3"];

/// The chambers, in state order.
pub const CHAMBER_NAMES: [&str; 6] = ["p1a", "p1b", "p2a", "p2b", "p3a", "p3b"];

/// What kind of fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// The sensor reads `value`, or the value it read when the fault started.
    SensorStuck,
    /// The sensor reads truth + `value`.
    SensorOffset,
    /// The sensor reads truth × `value`.
    SensorGain,
    /// Gaussian noise of σ = `value` added, seeded by `seed`.
    SensorNoise,
    /// The sensor reads truth + `value`·(t − start).
    SensorDrift,
    /// Cable break: the channel reads 0 V (its range's mid-point), or a rail.
    SensorDropout,
    /// The sensor reads the truth of `value` seconds ago.
    SensorDelay,
    /// Supply pressure Ps goes to `value`, over `ramp` seconds (pump failure).
    SupplyPressure,
    /// A valve's spool freezes where it is, or at `value`.
    ValveStuck,
    /// A valve's null leakage is multiplied by `value`.
    ValveLeak,
    /// An actuator's cross-port leakage conductance is multiplied by `value`.
    InternalLeak,
    /// A chamber leaks to tank through an orifice passing `value` m³/s at 100 bar.
    ExternalLeak,
    /// The effective bulk modulus βe is multiplied by `value` (air in the oil).
    BulkModulus,
    /// An external torque [N m] or force [N] of `value` on an axis.
    LoadStep,
    /// Each command frame is lost with probability `value` (real-time target).
    FrameLoss,
    /// Command frames are applied `value` seconds late (real-time target).
    LinkDelay,
}

/// The three classes of fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultClass {
    /// What the controller sees.
    Sensor,
    /// The physics.
    Plant,
    /// The I/O link of the real-time target.
    Link,
}

/// Whether a kind takes a `value`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueUse {
    /// `value` must be given.
    Required,
    /// `value` may be given.
    Optional,
    /// `value` must not be given.
    None,
}

impl FaultKind {
    /// Every kind, in documentation order.
    pub const ALL: [FaultKind; 16] = [
        FaultKind::SensorStuck,
        FaultKind::SensorOffset,
        FaultKind::SensorGain,
        FaultKind::SensorNoise,
        FaultKind::SensorDrift,
        FaultKind::SensorDropout,
        FaultKind::SensorDelay,
        FaultKind::SupplyPressure,
        FaultKind::ValveStuck,
        FaultKind::ValveLeak,
        FaultKind::InternalLeak,
        FaultKind::ExternalLeak,
        FaultKind::BulkModulus,
        FaultKind::LoadStep,
        FaultKind::FrameLoss,
        FaultKind::LinkDelay,
    ];

    /// The name in scenario files (`type = "…"`).
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::SensorStuck => "sensor_stuck",
            FaultKind::SensorOffset => "sensor_offset",
            FaultKind::SensorGain => "sensor_gain",
            FaultKind::SensorNoise => "sensor_noise",
            FaultKind::SensorDrift => "sensor_drift",
            FaultKind::SensorDropout => "sensor_dropout",
            FaultKind::SensorDelay => "sensor_delay",
            FaultKind::SupplyPressure => "supply_pressure",
            FaultKind::ValveStuck => "valve_stuck",
            FaultKind::ValveLeak => "valve_leak",
            FaultKind::InternalLeak => "internal_leak",
            FaultKind::ExternalLeak => "external_leak",
            FaultKind::BulkModulus => "bulk_modulus",
            FaultKind::LoadStep => "load_step",
            FaultKind::FrameLoss => "frame_loss",
            FaultKind::LinkDelay => "link_delay",
        }
    }

    /// The kind of a name.
    pub fn from_name(name: &str) -> Option<FaultKind> {
        FaultKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Its class.
    pub fn class(self) -> FaultClass {
        use FaultKind::*;
        match self {
            SensorStuck | SensorOffset | SensorGain | SensorNoise | SensorDrift | SensorDropout
            | SensorDelay => FaultClass::Sensor,
            SupplyPressure | ValveStuck | ValveLeak | InternalLeak | ExternalLeak | BulkModulus
            | LoadStep => FaultClass::Plant,
            FrameLoss | LinkDelay => FaultClass::Link,
        }
    }

    /// The names `signal` may take (empty: the kind takes no signal).
    pub fn signals(self) -> &'static [&'static str] {
        use FaultKind::*;
        match self.class() {
            FaultClass::Sensor => &SENSOR_SIGNALS,
            FaultClass::Link => &[],
            FaultClass::Plant => match self {
                ValveStuck | ValveLeak => &VALVE_NAMES,
                InternalLeak | LoadStep => &AXIS_NAMES,
                ExternalLeak => &CHAMBER_NAMES,
                _ => &[],
            },
        }
    }

    /// Whether it takes a value.
    pub fn value_use(self) -> ValueUse {
        use FaultKind::*;
        match self {
            SensorStuck | ValveStuck => ValueUse::Optional,
            SensorDropout => ValueUse::None,
            _ => ValueUse::Required,
        }
    }

    /// What `value` means and may be, for messages and docs; `None` where any finite
    /// number is allowed.
    pub fn value_rule(self) -> &'static str {
        use FaultKind::*;
        match self {
            SensorStuck => "the reading, in the signal's SI unit (any finite number)",
            SensorOffset => "the offset added, in the signal's SI unit (any finite number)",
            SensorGain => "the factor on the truth (any finite number)",
            SensorNoise => "the standard deviation σ in the signal's SI unit, ≥ 0",
            SensorDrift => "the drift rate, signal unit per second (any finite number)",
            SensorDropout => "no value (use rail = \"high\" or \"low\" for a rail, 0 V otherwise)",
            SensorDelay => "the transport delay in s, in (0, 10]",
            SupplyPressure => "the new supply pressure in Pa, in [0, 1e9]",
            ValveStuck => "the frozen spool position, normalised, in [-1, 1]",
            ValveLeak => "the factor on the valve's null leakage, ≥ 0",
            InternalLeak => "the factor on the actuator's leakage conductance, ≥ 0",
            ExternalLeak => "the leak flow in m³/s at 100 bar, ≥ 0",
            BulkModulus => "the factor on the bulk modulus, > 0",
            LoadStep => "the external torque in N m (vanes) or force in N (cylinder), finite",
            FrameLoss => "the probability that a command frame is lost, in [0, 1]",
            LinkDelay => "the delay added to command frames in s, in [0, 10]",
        }
    }

    /// Whether `v` is an allowed value.
    pub fn value_ok(self, v: f64) -> bool {
        use FaultKind::*;
        v.is_finite()
            && match self {
                SensorNoise | ValveLeak | InternalLeak | ExternalLeak => v >= 0.0,
                SensorDelay => v > 0.0 && v <= MAX_DELAY,
                LinkDelay => (0.0..=MAX_DELAY).contains(&v),
                SupplyPressure => (0.0..=1e9).contains(&v),
                ValveStuck => (-1.0..=1.0).contains(&v),
                BulkModulus => v > 0.0,
                FrameLoss => (0.0..=1.0).contains(&v),
                SensorDropout => false,
                _ => true,
            }
    }
}

/// What a fault acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultTarget {
    /// Nothing in particular (supply, fluid, link).
    None,
    /// A sensor signal, an index into [`SENSOR_SIGNALS`].
    Sensor(u8),
    /// An axis: 0 θ1, 1 θ2, 2 xp.
    Axis(u8),
    /// A valve 0..3.
    Valve(u8),
    /// A chamber, an index into [`CHAMBER_NAMES`].
    Chamber(u8),
}

impl FaultTarget {
    /// The target of `kind` named `signal`, if `kind` takes that signal.
    pub fn resolve(kind: FaultKind, signal: Option<&str>) -> Option<FaultTarget> {
        let names = kind.signals();
        match signal {
            None => names.is_empty().then_some(FaultTarget::None),
            Some(s) => {
                let i = names.iter().position(|n| *n == s)? as u8;
                Some(match kind.class() {
                    FaultClass::Sensor => FaultTarget::Sensor(i),
                    _ => match kind {
                        FaultKind::ValveStuck | FaultKind::ValveLeak => FaultTarget::Valve(i),
                        FaultKind::ExternalLeak => FaultTarget::Chamber(i),
                        _ => FaultTarget::Axis(i),
                    },
                })
            }
        }
    }

    /// Its name (`""` for none).
    pub fn name(self) -> &'static str {
        match self {
            FaultTarget::None => "",
            FaultTarget::Sensor(i) => SENSOR_SIGNALS[i as usize],
            FaultTarget::Axis(i) => AXIS_NAMES[i as usize],
            FaultTarget::Valve(i) => VALVE_NAMES[i as usize],
            FaultTarget::Chamber(i) => CHAMBER_NAMES[i as usize],
        }
    }
}

/// What a dropped-out channel reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Rail {
    /// 0 V: the mid-point of the channel's range.
    #[default]
    Zero,
    /// The positive rail: the top of the range.
    High,
    /// The negative rail: the bottom of the range.
    Low,
}

/// One fault, validated, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultSpec {
    /// The kind.
    pub kind: FaultKind,
    /// What it acts on.
    pub target: FaultTarget,
    /// Activation time [s].
    pub start: f64,
    /// Deactivation time [s] (`f64::INFINITY`: to the end of the run).
    pub end: f64,
    /// The value (meaning per kind).
    pub value: Option<f64>,
    /// `supply_pressure` only: time to go from Ps to `value` [s] (0: a step).
    pub ramp: f64,
    /// `sensor_noise` and `frame_loss`: the random seed.
    pub seed: u64,
    /// `sensor_dropout` only: what the broken channel reads.
    pub rail: Rail,
}

impl FaultSpec {
    /// A fault of `kind` on `target` from `start` on, with `value` and defaults elsewhere.
    pub fn new(kind: FaultKind, target: FaultTarget, start: f64, value: Option<f64>) -> FaultSpec {
        FaultSpec {
            kind,
            target,
            start,
            end: f64::INFINITY,
            value,
            ramp: 0.0,
            seed: 0,
            rail: Rail::Zero,
        }
    }

    /// The same, ending at `end`.
    pub fn until(mut self, end: f64) -> FaultSpec {
        self.end = end;
        self
    }

    /// Its label in `faults.csv` and reports: `type` or `type:signal`.
    pub fn label(&self) -> FaultLabel {
        FaultLabel {
            kind: self.kind,
            target: self.target,
        }
    }

    /// Whether the fault is active at `t` (`start ≤ t < end`, to a millionth of `h`).
    #[inline]
    pub fn active_at(&self, t: f64, h: f64) -> bool {
        let eps = 1e-6 * h;
        t + eps >= self.start && t + eps < self.end
    }
}

/// `type` or `type:signal`, printable without allocating.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaultLabel {
    kind: FaultKind,
    target: FaultTarget,
}

impl core::fmt::Display for FaultLabel {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.target {
            FaultTarget::None => f.write_str(self.kind.name()),
            t => write!(f, "{}:{}", self.kind.name(), t.name()),
        }
    }
}

/// The plant faults active at one moment, folded together: what [`Plant::set_faults`]
/// takes. The default changes nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantFaults {
    /// Supply pressure in place of the parameters' [Pa].
    pub supply_pressure: Option<f64>,
    /// Factor on βe.
    pub bulk_modulus: f64,
    /// Factor on each actuator's leakage conductance.
    pub internal_leak: [f64; 3],
    /// Factor on each valve's null leakage.
    pub valve_leak: [f64; 3],
    /// Frozen spool position of each valve (normalised).
    pub valve_stuck: [Option<f64>; 3],
    /// External leak of each chamber to tank: flow at 100 bar [m³/s].
    pub external_leak: [f64; 6],
    /// Extra external torque/force on each axis [N m, N m, N].
    pub load: [f64; 3],
}

impl PlantFaults {
    /// No fault.
    pub const NONE: PlantFaults = PlantFaults {
        supply_pressure: None,
        bulk_modulus: 1.0,
        internal_leak: [1.0; 3],
        valve_leak: [1.0; 3],
        valve_stuck: [None; 3],
        external_leak: [0.0; 6],
        load: [0.0; 3],
    };
}

impl Default for PlantFaults {
    fn default() -> Self {
        PlantFaults::NONE
    }
}

/// The link faults active at one moment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkFaults {
    /// Probability that a command frame is lost.
    pub frame_loss: f64,
    /// Delay added to command frames [s].
    pub delay: f64,
}

/// A fault switching on or off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultEvent {
    /// The time [s].
    pub t: f64,
    /// The fault's id.
    pub id: u32,
    /// Its label.
    pub label: FaultLabel,
    /// On (`true`) or off.
    pub on: bool,
}

impl FaultEvent {
    /// `on` or `off`, as in `faults.csv`.
    pub fn state(&self) -> &'static str {
        if self.on { "on" } else { "off" }
    }
}

/// A fault ready to enter a [`FaultSet`]: its spec, id and buffers.
#[derive(Debug, Clone)]
pub struct PreparedFault {
    id: u32,
    spec: FaultSpec,
    /// The channel range of the sensor (for `sensor_dropout`).
    range: [f64; 2],
    delay: Box<[f64]>,
}

impl PreparedFault {
    /// Prepares `spec` under `id` for a plant stepping every `h` seconds; `range` is the
    /// sensor channel's `[lo, hi]` (read by `sensor_dropout`; otherwise unused).
    /// Allocates the delay line of a `sensor_delay`: do it off the real-time path.
    pub fn new(id: u32, spec: FaultSpec, h: f64, range: [f64; 2]) -> PreparedFault {
        let n = match spec.kind {
            FaultKind::SensorDelay => (spec.value.unwrap_or(0.0) / h).round().max(1.0) as usize + 1,
            _ => 0,
        };
        PreparedFault {
            id,
            spec,
            range,
            delay: vec![f64::NAN; n].into_boxed_slice(),
        }
    }

    /// Its id.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// Its spec.
    pub fn spec(&self) -> &FaultSpec {
        &self.spec
    }
}

#[derive(Debug, Clone)]
struct Slot {
    f: PreparedFault,
    active: bool,
    /// Stuck reading / frozen spool, captured at activation (NaN until then).
    held: f64,
    /// Time of activation [s].
    since: f64,
    rng: ChaCha8Rng,
    /// Delay line: next write index, samples written.
    head: usize,
    filled: usize,
    /// A sensor target decoded once: its index in [`sensors`] (`3·field + axis`), and
    /// the value.
    at: u8,
    value: f64,
}

/// The faults of one run: scripted ones and, later, live ones, by id. Stepped once per
/// plant step; allocation-free after construction.
#[derive(Debug, Clone)]
pub struct FaultSet {
    slots: Vec<Slot>,
    h: f64,
    plant: PlantFaults,
    link: LinkFaults,
    link_rng: ChaCha8Rng,
    /// Some plant fault changes with time (a supply ramp): recompute each step.
    ramping: bool,
    /// Time of the last full pass of [`update`](FaultSet::update) and the earliest start
    /// or end after it (−∞: none yet, or the set changed since): until `t` passes it no
    /// fault can switch, so `update` returns at once (a fault set costs ~0 between
    /// switches).
    last_pass: f64,
    next_switch: f64,
    /// Indices of the slots with a sensor target, in slot order (`sense` visits only these).
    sensor_slots: [u8; MAX_FAULTS],
    n_sensor: usize,
}

impl FaultSet {
    /// An empty set for a plant stepping every `h` seconds (room for [`MAX_FAULTS`]).
    pub fn new(h: f64) -> FaultSet {
        FaultSet {
            slots: Vec::with_capacity(MAX_FAULTS),
            h,
            plant: PlantFaults::NONE,
            link: LinkFaults::default(),
            link_rng: ChaCha8Rng::seed_from_u64(0),
            ramping: false,
            last_pass: f64::NEG_INFINITY,
            next_switch: f64::NEG_INFINITY,
            sensor_slots: [0; MAX_FAULTS],
            n_sensor: 0,
        }
    }

    /// A set of scripted faults, ids 1, 2, … in order; `range(signal)` gives each sensor's
    /// channel range. At most [`MAX_FAULTS`] (the rest are refused: the config layer
    /// checks the count).
    pub fn scripted(h: f64, specs: &[FaultSpec], range: impl Fn(FaultTarget) -> [f64; 2]) -> FaultSet {
        let mut set = FaultSet::new(h);
        for (i, s) in specs.iter().enumerate() {
            let _ = set.insert(PreparedFault::new(i as u32 + 1, *s, h, range(s.target)));
        }
        set
    }

    /// Adds a prepared fault (allocation-free); gives it back if the set is full or the id
    /// is taken. It takes effect at the next [`update`](FaultSet::update).
    pub fn insert(&mut self, f: PreparedFault) -> Result<(), PreparedFault> {
        if self.slots.len() >= MAX_FAULTS || self.slots.iter().any(|s| s.f.id == f.id) {
            return Err(f);
        }
        let seed = f.spec.seed;
        let i = match f.spec.target {
            FaultTarget::Sensor(i) => i as usize,
            _ => 0,
        };
        let value = f.spec.value.unwrap_or(0.0);
        self.slots.push(Slot {
            at: sensor_at(i) as u8,
            value,
            f,
            active: false,
            held: f64::NAN,
            since: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            head: 0,
            filled: 0,
        });
        self.next_switch = f64::NEG_INFINITY; // the next update makes a full pass
        self.index_sensor_slots();
        Ok(())
    }

    /// Rebuilds the list of sensor slots (after an insert or a removal).
    fn index_sensor_slots(&mut self) {
        self.n_sensor = 0;
        for (i, s) in self.slots.iter().enumerate() {
            if let FaultTarget::Sensor(_) = s.f.spec.target {
                self.sensor_slots[self.n_sensor] = i as u8;
                self.n_sensor += 1;
            }
        }
    }

    /// Removes the fault `id` (allocation-free; the caller drops it, off the real-time
    /// path). Call [`update`](FaultSet::update) after to restore the plant.
    pub fn remove(&mut self, id: u32) -> Option<PreparedFault> {
        let i = self.slots.iter().position(|s| s.f.id == id)?;
        let s = self.slots.remove(i);
        self.ramping = true; // force a recompute of the plant faults
        self.next_switch = f64::NEG_INFINITY; // the next update makes a full pass
        self.index_sensor_slots();
        Some(s.f)
    }

    /// Back to the start of a run (t = 0): every fault inactive, delay lines empty,
    /// generators reseeded; `plant`'s faults cleared. Allocation-free.
    pub fn reset(&mut self, plant: &mut (impl FaultHost + ?Sized)) {
        for s in self.slots.iter_mut() {
            s.active = false;
            s.held = f64::NAN;
            s.since = 0.0;
            s.rng = ChaCha8Rng::seed_from_u64(s.f.spec.seed);
            s.head = 0;
            s.filled = 0;
        }
        self.link = LinkFaults::default();
        self.ramping = false;
        self.next_switch = f64::NEG_INFINITY; // the next update makes a full pass
        self.plant = PlantFaults::NONE;
        plant.set_faults(&PlantFaults::NONE);
    }

    /// Number of faults in the set.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The faults, with whether each is active now.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &FaultSpec, bool)> {
        self.slots.iter().map(|s| (s.f.id, &s.f.spec, s.active))
    }

    /// The active faults' labels.
    pub fn active(&self) -> impl Iterator<Item = FaultLabel> + '_ {
        self.slots.iter().filter(|s| s.active).map(|s| s.f.spec.label())
    }

    /// The link faults active now.
    pub fn link(&self) -> LinkFaults {
        self.link
    }

    /// Draws whether the command frame arriving now is lost (seeded by the active
    /// `frame_loss` fault; never lost without one).
    pub fn lose_frame(&mut self) -> bool {
        self.link.frame_loss > 0.0 && self.link_rng.random::<f64>() < self.link.frame_loss
    }

    /// The plant faults in force.
    pub fn plant_faults(&self) -> &PlantFaults {
        &self.plant
    }

    /// Switches faults on and off for time `t` (the start of the next step), captures
    /// what activation freezes, and updates `plant`'s physics when the plant faults
    /// change. `event` hears each switch. Allocation-free.
    pub fn update(
        &mut self,
        t: f64,
        plant: &mut (impl FaultHost + ?Sized),
        mut event: impl FnMut(FaultEvent),
    ) {
        // Between two switch times nothing can change (`active_at` only flips where
        // t + ε crosses a start or an end), so the pass over the slots is skipped.
        let eps = 1e-6 * self.h;
        if !self.ramping && t >= self.last_pass && t + eps < self.next_switch {
            return;
        }
        self.last_pass = t;
        self.next_switch = self
            .slots
            .iter()
            .flat_map(|s| [s.f.spec.start, s.f.spec.end])
            .filter(|&b| b > t + eps)
            .fold(f64::INFINITY, f64::min);
        let mut changed = self.ramping;
        for s in self.slots.iter_mut() {
            let on = s.f.spec.active_at(t, self.h);
            if on == s.active {
                continue;
            }
            s.active = on;
            if on {
                s.since = t;
                s.held = match (s.f.spec.kind, s.f.spec.target) {
                    (FaultKind::ValveStuck, FaultTarget::Valve(j)) => {
                        s.f.spec.value.unwrap_or(plant.spool_position(j as usize))
                    }
                    _ => f64::NAN,
                };
                if s.f.spec.kind == FaultKind::FrameLoss {
                    self.link_rng = ChaCha8Rng::seed_from_u64(s.f.spec.seed);
                }
            }
            if s.f.spec.kind.class() != FaultClass::Sensor {
                changed = true;
            }
            event(FaultEvent {
                t,
                id: s.f.id,
                label: s.f.spec.label(),
                on,
            });
        }
        if !changed {
            return;
        }
        let base_ps = plant.base_supply_pressure();
        let mut p = PlantFaults::NONE;
        let mut link = LinkFaults::default();
        let mut ramping = false;
        for s in self.slots.iter().filter(|s| s.active) {
            let spec = &s.f.spec;
            let v = spec.value.unwrap_or(0.0);
            match (spec.kind, spec.target) {
                (FaultKind::SupplyPressure, _) => {
                    let from = p.supply_pressure.unwrap_or(base_ps);
                    let frac = if spec.ramp > 0.0 {
                        ((t - s.since) / spec.ramp).clamp(0.0, 1.0)
                    } else {
                        1.0
                    };
                    ramping |= frac < 1.0;
                    p.supply_pressure = Some(from + (v - from) * frac);
                }
                (FaultKind::BulkModulus, _) => p.bulk_modulus *= v,
                (FaultKind::InternalLeak, FaultTarget::Axis(a)) => p.internal_leak[a as usize] *= v,
                (FaultKind::ValveLeak, FaultTarget::Valve(j)) => p.valve_leak[j as usize] *= v,
                (FaultKind::ValveStuck, FaultTarget::Valve(j)) => p.valve_stuck[j as usize] = Some(s.held),
                (FaultKind::ExternalLeak, FaultTarget::Chamber(c)) => p.external_leak[c as usize] += v,
                (FaultKind::LoadStep, FaultTarget::Axis(a)) => p.load[a as usize] += v,
                (FaultKind::FrameLoss, _) => link.frame_loss = 1.0 - (1.0 - link.frame_loss) * (1.0 - v),
                (FaultKind::LinkDelay, _) => link.delay += v,
                _ => {}
            }
        }
        self.ramping = ramping;
        self.link = link;
        if p != self.plant {
            self.plant = p;
            plant.set_faults(&p);
        }
    }

    /// The sensor readings: `truth` with the active sensor faults applied, in the order
    /// the faults were added (each acts on the reading the previous ones left; a delay
    /// reads the delayed truth). Call once per step, in step order: it feeds the delay
    /// lines and the noise generators. Allocation-free.
    pub fn sense(&mut self, truth: &Outputs) -> Outputs {
        let mut o = *truth;
        let t = truth.t;
        for &k in &self.sensor_slots[..self.n_sensor] {
            let s = &mut self.slots[k as usize];
            let at = s.at as usize;
            if s.f.spec.kind == FaultKind::SensorDelay {
                // a ring without divisions: head wraps by comparison
                let n = s.f.delay.len();
                s.f.delay[s.head] = sensors(truth)[at];
                s.head += 1;
                if s.head == n {
                    s.head = 0;
                }
                if s.filled < n {
                    s.filled += 1;
                }
            }
            if !s.active {
                continue;
            }
            let reading = &mut sensors_mut(&mut o)[at];
            let x = *reading;
            let v = s.value;
            *reading = match s.f.spec.kind {
                FaultKind::SensorStuck => {
                    if s.held.is_nan() {
                        s.held = s.f.spec.value.unwrap_or(x);
                    }
                    s.held
                }
                FaultKind::SensorOffset => x + v,
                FaultKind::SensorGain => x * v,
                FaultKind::SensorNoise => {
                    let z: f64 = s.rng.sample(StandardNormal);
                    x + v * z
                }
                FaultKind::SensorDrift => x + v * (t - s.since),
                FaultKind::SensorDropout => {
                    let [lo, hi] = s.f.range;
                    match s.f.spec.rail {
                        Rail::Zero => 0.5 * (lo + hi),
                        Rail::High => hi,
                        Rail::Low => lo,
                    }
                }
                FaultKind::SensorDelay => {
                    // the oldest sample in the line is n−1 steps old (the newest is now)
                    // (until the line is full it has not wrapped: the oldest is at 0)
                    if s.filled < s.f.delay.len() {
                        s.f.delay[0]
                    } else {
                        s.f.delay[s.head]
                    }
                }
                _ => x,
            };
        }
        o
    }
}

/// The reading of sensor `i` (an index into [`SENSOR_SIGNALS`]).
#[inline]
pub fn sensor(o: &Outputs, i: usize) -> f64 {
    sensors(o)[sensor_at(i)]
}

/// Where sensor `i` of [`SENSOR_SIGNALS`] (axis `i / 5`, field `i % 5`: 0 position … 4 pB)
/// is in [`sensors`]: field-major, `3·field + axis`.
#[inline(always)]
fn sensor_at(i: usize) -> usize {
    3 * (i % 5) + i / 5
}

// `Outputs` is `repr(C)` with `pos, vel, acc, pa, pb` five consecutive `[f64; 3]`: the
// fifteen sensor readings are one `[f64; 15]` from `pos` on.
const _: () = {
    use core::mem::offset_of;
    let p = offset_of!(Outputs, pos);
    assert!(offset_of!(Outputs, vel) == p + 24);
    assert!(offset_of!(Outputs, acc) == p + 48);
    assert!(offset_of!(Outputs, pa) == p + 72);
    assert!(offset_of!(Outputs, pb) == p + 96);
};

/// The fifteen sensor readings of `o`, field-major: `pos, vel, acc, pa, pb`.
#[inline(always)]
fn sensors(o: &Outputs) -> &[f64; 15] {
    // SAFETY: `Outputs` is `repr(C)` and the assertions above place `pos, vel, acc, pa, pb`
    // contiguously: 15 initialised, aligned f64 from `pos` on, borrowed with `o`.
    // (The pointer is derived from the whole `o`, not from `o.pos`, so it may span it.)
    unsafe {
        &*((o as *const Outputs as *const u8).add(core::mem::offset_of!(Outputs, pos)) as *const [f64; 15])
    }
}

/// [`sensors`], mutable.
#[inline(always)]
fn sensors_mut(o: &mut Outputs) -> &mut [f64; 15] {
    // SAFETY: as in `sensors`, borrowed mutably with `o`.
    unsafe {
        &mut *((o as *mut Outputs as *mut u8).add(core::mem::offset_of!(Outputs, pos)) as *mut [f64; 15])
    }
}

/// The default channel range of a sensor for `sensor_dropout` when no `[io]` channel map
/// gives one: positions over their stroke, velocities ±5 rad/s and ±0.25 m/s,
/// accelerations ±100 rad/s² and ±10 m/s², pressures 0..200 bar — the ranges of
/// `scenarios/fig9-hil.toml`.
pub fn default_sensor_range(params: &crate::PlantParams, i: usize) -> [f64; 2] {
    let a = i / 5;
    let rotary = a < 2;
    match i % 5 {
        0 => [
            0.0,
            [params.vane1.stroke, params.vane2.stroke, params.cylinder.stroke][a],
        ],
        1 => {
            if rotary {
                [-5.0, 5.0]
            } else {
                [-0.25, 0.25]
            }
        }
        2 => {
            if rotary {
                [-100.0, 100.0]
            } else {
                [-10.0, 10.0]
            }
        }
        _ => [0.0, 2e7],
    }
}

/// The command link between controller and plant under `frame_loss` and `link_delay`:
/// each period one command frame enters; a lost frame never arrives (the plant keeps the
/// last command it received), a delayed one arrives `delay` later. The delay line is
/// allocated once ([`CommandLink::new`]); [`CommandLink::pass`] allocates nothing.
#[derive(Debug, Clone)]
pub struct CommandLink {
    /// Frames sent, newest last: the command, or `None` if lost.
    ring: Box<[Option<[f64; 3]>]>,
    head: usize,
    filled: usize,
    h: f64,
    delivered: [f64; 3],
    lost: u64,
}

impl CommandLink {
    /// A link for a plant stepping every `h` seconds, able to delay frames by up to
    /// `max_delay` seconds (longer delays are cut to it). `initial` is the command the
    /// plant holds before the first frame arrives.
    pub fn new(h: f64, max_delay: f64, initial: [f64; 3]) -> CommandLink {
        let n = (max_delay.clamp(0.0, MAX_DELAY) / h).round() as usize + 1;
        CommandLink {
            ring: vec![None; n].into_boxed_slice(),
            head: 0,
            filled: 0,
            h,
            delivered: initial,
            lost: 0,
        }
    }

    /// The command the plant applies this period when the controller sends `u`.
    pub fn pass(&mut self, faults: &mut FaultSet, u: [f64; 3]) -> [f64; 3] {
        let link = faults.link();
        if link.frame_loss == 0.0 && link.delay == 0.0 && self.filled == 0 {
            self.delivered = u;
            return u;
        }
        let lost = faults.lose_frame();
        self.lost += lost as u64;
        let n = self.ring.len();
        self.ring[self.head] = (!lost).then_some(u);
        self.head = (self.head + 1) % n;
        self.filled = (self.filled + 1).min(n);
        let age = ((link.delay / self.h).round() as usize).min(n - 1);
        if age < self.filled
            && let Some(u) = self.ring[(self.head + n - 1 - age) % n]
        {
            self.delivered = u;
        }
        self.delivered
    }

    /// Frames lost so far.
    pub fn lost(&self) -> u64 {
        self.lost
    }

    /// Back to the start: no frame in flight, `initial` held.
    pub fn reset(&mut self, initial: [f64; 3]) {
        self.head = 0;
        self.filled = 0;
        self.delivered = initial;
        self.lost = 0;
    }

    /// Longest delay the link can apply [s].
    pub fn max_delay(&self) -> f64 {
        (self.ring.len() - 1) as f64 * self.h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outputs whose fifteen sensor readings are all different (and t, u, xs besides).
    fn distinct() -> Outputs {
        let mut o = Outputs {
            t: -1.0,
            u: [-2.0, -3.0, -4.0],
            xs: [-5.0, -6.0, -7.0],
            ..Outputs::default()
        };
        for a in 0..3 {
            let b = 10.0 * (a as f64 + 1.0);
            o.pos[a] = b + 0.1;
            o.vel[a] = b + 0.2;
            o.acc[a] = b + 0.3;
            o.pa[a] = b + 0.4;
            o.pb[a] = b + 0.5;
        }
        o
    }

    /// The field named `SENSOR_SIGNALS[i]`, read by name (not by index arithmetic).
    fn by_name(o: &Outputs, i: usize) -> f64 {
        let name = SENSOR_SIGNALS[i];
        let a = match name {
            "theta1" | "omega1" | "alpha1" | "p1a" | "p1b" => 0,
            "theta2" | "omega2" | "alpha2" | "p2a" | "p2b" => 1,
            _ => 2,
        };
        match name {
            "theta1" | "theta2" | "xp" => o.pos[a],
            "omega1" | "omega2" | "vp" => o.vel[a],
            "alpha1" | "alpha2" | "ap" => o.acc[a],
            "p1a" | "p2a" | "p3a" => o.pa[a],
            _ => o.pb[a],
        }
    }

    #[test]
    fn every_sensor_index_reads_and_a_fault_writes_its_named_signal_only() {
        let truth = distinct();
        for i in 0..SENSOR_SIGNALS.len() {
            assert_eq!(sensor(&truth, i), by_name(&truth, i), "{}", SENSOR_SIGNALS[i]);
            let target = FaultTarget::resolve(FaultKind::SensorOffset, Some(SENSOR_SIGNALS[i])).unwrap();
            let spec = FaultSpec::new(FaultKind::SensorOffset, target, 0.0, Some(1000.0));
            let mut set = FaultSet::scripted(1e-3, &[spec], |_| [0.0, 1.0]);
            let mut plant = Plant::new(&crate::PlantParams::default(), 1e-3).unwrap();
            set.update(0.0, &mut plant, |_| {});
            let s = set.sense(&truth);
            for j in 0..SENSOR_SIGNALS.len() {
                let want = by_name(&truth, j) + if j == i { 1000.0 } else { 0.0 };
                assert_eq!(
                    by_name(&s, j),
                    want,
                    "offset on {}: {}",
                    SENSOR_SIGNALS[i],
                    SENSOR_SIGNALS[j]
                );
            }
            assert_eq!((s.t, s.u, s.xs, s.mode), (truth.t, truth.u, truth.xs, truth.mode));
        }
    }
}
