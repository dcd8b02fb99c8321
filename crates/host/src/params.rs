//! The table of run-time tunable parameters: name, unit, range, description and how to
//! read and change it. Built once per loaded experiment and used both to list the
//! parameters and to validate a change; the ranges agree with `PlantParams::validate` and
//! the scenario checks, and `PreparedParams::new` (full validation, the valve fit) is the
//! final gate, off the real-time thread.

use hydrohil_config::Experiment;
use hydrohil_control::PdGains;
use hydrohil_model::PlantParams;
use serde::Serialize;

/// The axes, in order.
pub const AXES: [&str; 3] = ["theta1", "theta2", "xp"];

/// What the server believes the target runs with (its shadow of the loop's values).
#[derive(Debug, Clone, PartialEq)]
pub struct Tunables {
    /// Plant parameters.
    pub plant: PlantParams,
    /// PD gains of the in-process controller, per axis (None: no controller on the axis).
    pub gains: [Option<PdGains>; 3],
    /// External loads `[tau_ext1, tau_ext2, f_ext]`.
    pub loads: [f64; 3],
    /// Last point-to-point target set per axis (NaN: the scenario's reference).
    pub targets: [f64; 3],
    /// Duration of the next point-to-point move per axis \[s\].
    pub move_time: [f64; 3],
}

impl Tunables {
    /// The values of `exp`.
    pub fn from_experiment(exp: &Experiment) -> Tunables {
        let s = &exp.scenario;
        let specs = s.axis.as_array();
        Tunables {
            plant: exp.plant,
            gains: [0, 1, 2].map(|a| specs[a].map(|x| x.controller)),
            loads: [s.loads.tau_ext1, s.loads.tau_ext2, s.loads.f_ext],
            targets: [f64::NAN; 3],
            move_time: [1.0; 3],
        }
    }
}

/// Which value a parameter is.
#[derive(Debug, Clone, Copy)]
pub enum Field {
    /// A plant parameter (`None` from `get`/`false` from `set`: not applicable to this plant).
    Plant {
        /// Reads it.
        get: fn(&PlantParams) -> Option<f64>,
        /// Writes it.
        set: fn(&mut PlantParams, f64) -> bool,
    },
    /// A PD gain: 0 kp, 1 kd, 2 filter, 3 limit.
    Gain {
        /// Axis.
        axis: usize,
        /// Which gain.
        which: usize,
    },
    /// An external load (0 tau_ext1, 1 tau_ext2, 2 f_ext).
    Load(usize),
    /// A new point-to-point target of the axis's reference.
    Target(usize),
    /// The duration of the axis's next point-to-point move.
    MoveTime(usize),
}

/// One tunable parameter.
#[derive(Debug, Clone, Serialize)]
pub struct ParamSpec {
    /// Dotted name (plant keys as in the plant file).
    pub name: String,
    /// SI unit.
    pub unit: &'static str,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// The lower bound itself is excluded.
    pub min_exclusive: bool,
    /// The upper bound itself is excluded.
    pub max_exclusive: bool,
    /// What it is.
    pub description: String,
    /// Which group: "plant", "valve", "loads", "controller", "reference".
    pub group: &'static str,
    #[serde(skip)]
    /// How to read and write it.
    pub field: Field,
}

impl ParamSpec {
    /// The range as text, e.g. `(0, 1e9) Pa`.
    pub fn range_text(&self) -> String {
        format!(
            "{}{}, {}{}{}{}",
            if self.min_exclusive { "(" } else { "[" },
            num(self.min),
            num(self.max),
            if self.max_exclusive { ")" } else { "]" },
            if self.unit.is_empty() { "" } else { " " },
            self.unit
        )
    }

    /// Whether `v` is in range.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.min_exclusive {
                v > self.min
            } else {
                v >= self.min
            })
            && (if self.max_exclusive {
                v < self.max
            } else {
                v <= self.max
            })
    }

    /// The current value (None: not applicable / not set).
    pub fn get(&self, t: &Tunables) -> Option<f64> {
        match self.field {
            Field::Plant { get, .. } => get(&t.plant),
            Field::Gain { axis, which } => t.gains[axis].map(|g| match which {
                0 => g.kp,
                1 => g.kd,
                2 => g.filter,
                _ => g.limit,
            }),
            Field::Load(i) => Some(t.loads[i]),
            Field::Target(a) => Some(t.targets[a]).filter(|v| v.is_finite()),
            Field::MoveTime(a) => Some(t.move_time[a]),
        }
    }

    /// Writes `v` into `t`; `false` when the parameter does not apply to this plant.
    pub fn set(&self, t: &mut Tunables, v: f64) -> bool {
        match self.field {
            Field::Plant { set, .. } => set(&mut t.plant, v),
            Field::Gain { axis, which } => match t.gains[axis].as_mut() {
                Some(g) => {
                    *[&mut g.kp, &mut g.kd, &mut g.filter, &mut g.limit][which.min(3)] = v;
                    true
                }
                None => false,
            },
            Field::Load(i) => {
                t.loads[i] = v;
                true
            }
            Field::Target(a) => {
                t.targets[a] = v;
                true
            }
            Field::MoveTime(a) => {
                t.move_time[a] = v;
                true
            }
        }
    }
}

/// A bound as a person writes it (as in `PlantParams::validate`).
fn num(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "∞".into() } else { "-∞".into() }
    } else if v == 0.0 || (1e-3..=1e5).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

struct B(Vec<ParamSpec>);

impl B {
    #[allow(clippy::too_many_arguments)]
    fn p(
        &mut self,
        group: &'static str,
        name: &str,
        unit: &'static str,
        (min, max): (f64, f64),
        (min_exclusive, max_exclusive): (bool, bool),
        description: &str,
        field: Field,
    ) {
        // Bounds as a person writes them (1.5 × 4.71 is 7.065, not 7.0649999999999995).
        let tidy = |v: f64| {
            if v.is_finite() {
                format!("{v:.9e}").parse().unwrap_or(v)
            } else {
                v
            }
        };
        self.0.push(ParamSpec {
            name: name.to_string(),
            unit,
            min: tidy(min),
            max: tidy(max),
            min_exclusive,
            max_exclusive,
            description: description.to_string(),
            group,
            field,
        });
    }
}

const OPEN: (bool, bool) = (true, true);
const CLOSED: (bool, bool) = (false, false);

macro_rules! plant {
    ($($f:ident).+) => {
        Field::Plant {
            get: |p| Some(p.$($f).+),
            set: |p, v| {
                p.$($f).+ = v;
                true
            },
        }
    };
}

macro_rules! sheet {
    ($f:ident) => {
        Field::Plant {
            get: |p| p.valve.datasheet.map(|d| d.$f),
            set: |p, v| match p.valve.datasheet.as_mut() {
                Some(d) => {
                    d.$f = v;
                    true
                }
                None => false,
            },
        }
    };
}

/// The table for `exp` (controller and reference entries only for axes with a controller).
pub fn table(exp: &Experiment) -> Vec<ParamSpec> {
    let mut b = B(Vec::new());
    let pl = "plant";
    b.p(
        pl,
        "supply.pressure",
        "Pa",
        (0.0, 1e9),
        OPEN,
        "Supply pressure Ps (must stay above the tank pressure)",
        plant!(supply.pressure),
    );
    b.p(
        pl,
        "cylinder.mass",
        "kg",
        (0.0, 1e5),
        OPEN,
        "Moving mass of the linear axis and its load",
        plant!(cylinder.mass),
    );
    b.p(
        pl,
        "arm.m2",
        "kg",
        (0.0, 1e4),
        OPEN,
        "Total mass of link 2, the linear axis and the load",
        plant!(arm.m2),
    );
    b.p(
        pl,
        "arm.m1",
        "kg",
        (0.0, 1e4),
        OPEN,
        "Mass of link 1",
        plant!(arm.m1),
    );
    b.p(
        pl,
        "cylinder.viscous_friction",
        "N s/m",
        (0.0, 1e8),
        CLOSED,
        "Viscous friction of the cylinder",
        plant!(cylinder.viscous_friction),
    );
    b.p(
        pl,
        "vane1.viscous_friction",
        "N m s/rad",
        (0.0, 1e6),
        CLOSED,
        "Viscous friction of vane 1",
        plant!(vane1.viscous_friction),
    );
    b.p(
        pl,
        "vane2.viscous_friction",
        "N m s/rad",
        (0.0, 1e6),
        CLOSED,
        "Viscous friction of vane 2",
        plant!(vane2.viscous_friction),
    );
    b.p(
        pl,
        "fluid.bulk_modulus",
        "Pa",
        (1e6, 1e11),
        OPEN,
        "Effective bulk modulus of the fluid",
        plant!(fluid.bulk_modulus),
    );
    let va = "valve";
    b.p(
        va,
        "valve.transition_pressure",
        "Pa",
        (0.0, 1e7),
        OPEN,
        "Transition pressure drop of the regularised orifice root",
        plant!(valve.transition_pressure),
    );
    b.p(
        va,
        "valve.spool.natural_frequency",
        "Hz",
        (0.0, 1e4),
        OPEN,
        "Spool natural frequency fn",
        plant!(valve.spool.natural_frequency),
    );
    b.p(
        va,
        "valve.spool.damping",
        "",
        (0.0, 10.0),
        OPEN,
        "Spool damping ratio ζ",
        plant!(valve.spool.damping),
    );
    b.p(
        va,
        "valve.spool.velocity_limit",
        "1/s",
        (0.0, 1e6),
        OPEN,
        "Spool velocity limit",
        plant!(valve.spool.velocity_limit),
    );
    b.p(
        va,
        "valve.spool.acceleration_limit",
        "1/s²",
        (0.0, 1e10),
        OPEN,
        "Spool acceleration limit",
        plant!(valve.spool.acceleration_limit),
    );
    if exp.plant.valve.datasheet.is_some() {
        let inf = f64::INFINITY;
        b.p(
            va,
            "valve.datasheet.nominal_flow",
            "m³/s",
            (0.0, inf),
            OPEN,
            "Data sheet: nominal flow Qn at full stroke (k1..k5 refitted)",
            sheet!(nominal_flow),
        );
        b.p(
            va,
            "valve.datasheet.nominal_pressure_drop",
            "Pa",
            (0.0, inf),
            OPEN,
            "Data sheet: pressure drop per edge at which Qn is rated",
            sheet!(nominal_pressure_drop),
        );
        b.p(
            va,
            "valve.datasheet.leakage_flow",
            "m³/s",
            (0.0, inf),
            OPEN,
            "Data sheet: null leakage QL",
            sheet!(leakage_flow),
        );
        b.p(
            va,
            "valve.datasheet.leakage_supply_pressure",
            "Pa",
            (0.0, inf),
            OPEN,
            "Data sheet: supply pressure of the leakage test",
            sheet!(leakage_supply_pressure),
        );
        b.p(
            va,
            "valve.datasheet.pressure_gain",
            "",
            (0.0, inf),
            OPEN,
            "Data sheet: relative pressure gain at null Kp0",
            sheet!(pressure_gain),
        );
    }
    let lo = "loads";
    b.p(
        lo,
        "loads.tau_ext1",
        "N m",
        (-1e4, 1e4),
        CLOSED,
        "External torque on joint 1",
        Field::Load(0),
    );
    b.p(
        lo,
        "loads.tau_ext2",
        "N m",
        (-1e4, 1e4),
        CLOSED,
        "External torque on joint 2",
        Field::Load(1),
    );
    b.p(
        lo,
        "loads.f_ext",
        "N",
        (-1e6, 1e6),
        CLOSED,
        "External force on the linear axis (on top of the load's weight)",
        Field::Load(2),
    );
    let specs = exp.scenario.axis.as_array();
    let strokes = [
        exp.plant.vane1.stroke,
        exp.plant.vane2.stroke,
        exp.plant.cylinder.stroke,
    ];
    for (a, name) in AXES.iter().enumerate() {
        if specs[a].is_none() {
            continue;
        }
        let (pu, du) = if a < 2 { ("1/rad", "s/rad") } else { ("1/m", "s/m") };
        let c = "controller";
        b.p(
            c,
            &format!("axis.{name}.kp"),
            pu,
            (0.0, 1e6),
            CLOSED,
            &format!("PD proportional gain of {name}"),
            Field::Gain { axis: a, which: 0 },
        );
        b.p(
            c,
            &format!("axis.{name}.kd"),
            du,
            (0.0, 1e4),
            CLOSED,
            &format!("PD derivative gain of {name}"),
            Field::Gain { axis: a, which: 1 },
        );
        b.p(
            c,
            &format!("axis.{name}.filter"),
            "s",
            (0.0, 10.0),
            CLOSED,
            &format!("Derivative filter time constant of {name} (0 = none)"),
            Field::Gain { axis: a, which: 2 },
        );
        b.p(
            c,
            &format!("axis.{name}.limit"),
            "",
            (0.0, 1.0),
            (true, false),
            &format!("Output saturation of {name}'s valve command (1 = full stroke)"),
            Field::Gain { axis: a, which: 3 },
        );
        let r = "reference";
        let s = strokes[a];
        let unit = if a < 2 { "rad" } else { "m" };
        b.p(r, &format!("axis.{name}.target"), unit, (-0.5 * s, 1.5 * s), CLOSED, &format!("New point-to-point target of {name} (moves from the current reference over move_time; the stroke is [0, {s}] {unit})"), Field::Target(a));
        b.p(
            r,
            &format!("axis.{name}.move_time"),
            "s",
            (0.0, 100.0),
            CLOSED,
            &format!("Duration of {name}'s next point-to-point move (0 = a step)"),
            Field::MoveTime(a),
        );
    }
    b.0
}
