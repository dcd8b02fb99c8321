//! The FMU's variables: one table shared by the exporter (modelDescription.xml, the start
//! values file) and by the FMU binary (get/set by value reference).

use hydrohil_model::valve::PseudoSections;
use hydrohil_model::{InitialState, Plant, PlantParams};

/// Value type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `Real` (FMI 2) / `Float64` (FMI 3).
    Real,
    /// `Integer` (FMI 2) / `Int32` (FMI 3).
    Integer,
    /// `Boolean`.
    Boolean,
}

/// What a variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Simulation time (causality independent).
    Time,
    /// Input, continuous, held over each communication step.
    Input(usize),
    /// Real output, continuous: index into [`REAL_OUTPUTS`].
    Output(usize),
    /// Integer output, discrete: end-stop mode of axis `i`.
    Mode(usize),
    /// Parameter, fixed: index into [`REAL_PARAMS`].
    Param(usize),
    /// The Boolean parameter `valve.spool.enabled`.
    SpoolEnabled,
    /// The Boolean parameter `solver.force`: run a `solver.step` above the stability
    /// estimate.
    Force,
}

/// One model variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Var {
    /// Name (structured, dotted as in the plant file).
    pub name: &'static str,
    /// Value reference (unique over all types).
    pub vr: u32,
    /// Type.
    pub kind: Kind,
    /// Causality and where its value lives.
    pub role: Role,
    /// Unit name (a `<Unit>` of the unit definitions), "" for dimensionless.
    pub unit: &'static str,
    /// One line of description.
    pub description: &'static str,
    /// Declared minimum and maximum (inputs u1..u3 only).
    pub range: Option<(f64, f64)>,
}

/// One input: name, unit, description, declared range.
pub type InputSpec = (&'static str, &'static str, &'static str, Option<(f64, f64)>);

/// The inputs.
pub const INPUTS: [InputSpec; 6] = [
    (
        "u1",
        "",
        "valve command of axis 1 (±1 = full spool stroke; clamped)",
        Some((-1.0, 1.0)),
    ),
    (
        "u2",
        "",
        "valve command of axis 2 (±1 = full spool stroke; clamped)",
        Some((-1.0, 1.0)),
    ),
    (
        "u3",
        "",
        "valve command of axis 3, the cylinder (±1 = full spool stroke; clamped)",
        Some((-1.0, 1.0)),
    ),
    ("tau_ext1", "N.m", "external torque on joint 1", None),
    ("tau_ext2", "N.m", "external torque on joint 2", None),
    (
        "F_ext",
        "N",
        "external force on the piston, on top of the load's weight",
        None,
    ),
];

/// The Real outputs, named as in `run.csv`: name, unit, description.
pub const REAL_OUTPUTS: [(&str, &str, &str); 18] = [
    ("theta1", "rad", "joint 1 angle"),
    ("omega1", "rad/s", "joint 1 angular velocity"),
    (
        "alpha1",
        "rad/s2",
        "joint 1 angular acceleration (end of step, inputs of the step)",
    ),
    ("p1a", "Pa", "vane 1 chamber A pressure (gauge)"),
    ("p1b", "Pa", "vane 1 chamber B pressure (gauge)"),
    ("xs1", "", "valve 1 spool position (normalised)"),
    ("theta2", "rad", "joint 2 angle"),
    ("omega2", "rad/s", "joint 2 angular velocity"),
    (
        "alpha2",
        "rad/s2",
        "joint 2 angular acceleration (end of step, inputs of the step)",
    ),
    ("p2a", "Pa", "vane 2 chamber A pressure (gauge)"),
    ("p2b", "Pa", "vane 2 chamber B pressure (gauge)"),
    ("xs2", "", "valve 2 spool position (normalised)"),
    ("xp", "m", "piston position"),
    ("vp", "m/s", "piston velocity"),
    (
        "ap",
        "m/s2",
        "piston acceleration (end of step, inputs of the step)",
    ),
    ("p3a", "Pa", "cylinder chamber A pressure (gauge)"),
    ("p3b", "Pa", "cylinder chamber B pressure (gauge)"),
    ("xs3", "", "valve 3 spool position (normalised)"),
];

/// The Integer outputs.
pub const MODE_OUTPUTS: [(&str, &str); 3] = [
    (
        "mode1",
        "end-stop mode of axis 1: -1 StopLeft, 0 Normal, 1 StopRight",
    ),
    (
        "mode2",
        "end-stop mode of axis 2: -1 StopLeft, 0 Normal, 1 StopRight",
    ),
    (
        "mode3",
        "end-stop mode of axis 3: -1 StopLeft, 0 Normal, 1 StopRight",
    ),
];

/// Everything an FMU instance is parameterised by: the plant, with the valve given by its
/// pseudo-sections and the initial state resolved, and the RK4 step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FmuConfig {
    /// The plant; `valve` and `initial` are overridden by `k` and `init` in
    /// [`FmuConfig::plant_params`].
    pub plant: PlantParams,
    /// Valve pseudo-sections k1..k5.
    pub k: PseudoSections,
    /// Initial θ1, θ2, xp, p1a, p1b, p2a, p2b, p3a, p3b.
    pub init: [f64; 9],
    /// RK4 step `solver.step` [s].
    pub step: f64,
    /// `solver.force`: accept a step above the RK4 stability estimate (like
    /// `hydrohil run --force`).
    pub force: bool,
}

/// Default internal step [s] (MODEL.md section 8).
pub const DEFAULT_STEP: f64 = 5e-4;

impl FmuConfig {
    /// From plant parameters (validated here): fits the valve if given by its data sheet
    /// and resolves the default initial state.
    pub fn from_params(p: &PlantParams, step: f64) -> Result<FmuConfig, String> {
        let plant = Plant::new(p, step).map_err(|e| e.to_string())?;
        let x = plant.state();
        Ok(FmuConfig {
            plant: *p,
            k: plant.pseudo_sections(),
            init: [x[0], x[4], x[8], x[2], x[3], x[6], x[7], x[10], x[11]],
            step,
            force: false,
        })
    }

    /// The plant parameters: valve by pseudo-sections, explicit initial state.
    pub fn plant_params(&self) -> PlantParams {
        let mut p = self.plant;
        p.valve.pseudo_sections = Some(self.k);
        p.valve.datasheet = None;
        let i = &self.init;
        p.initial = InitialState {
            theta1: Some(i[0]),
            theta2: Some(i[1]),
            xp: Some(i[2]),
            pressures: Some([i[3], i[4], i[5], i[6], i[7], i[8]]),
        };
        p
    }
}

/// A Real parameter: name, unit, description, and where it lives.
pub struct RealParam {
    /// Dotted name, as in the plant file (`arm.m2`).
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Description.
    pub description: &'static str,
    /// The field.
    pub field: fn(&mut FmuConfig) -> &mut f64,
}

macro_rules! params {
    ($( $name:literal, $unit:literal, $desc:literal, |$c:ident| $e:expr; )*) => {
        /// Every Real parameter of the plant (MODEL.md section 9), the initial state and
        /// `solver.step`.
        pub const REAL_PARAMS: &[RealParam] = &[
            $( RealParam { name: $name, unit: $unit, description: $desc, field: |$c: &mut FmuConfig| &mut $e }, )*
        ];
    };
}

params! {
    "supply.pressure", "Pa", "supply pressure Ps", |c| c.plant.supply.pressure;
    "supply.tank_pressure", "Pa", "tank pressure Pt", |c| c.plant.supply.tank_pressure;
    "fluid.bulk_modulus", "Pa", "effective bulk modulus", |c| c.plant.fluid.bulk_modulus;
    "fluid.min_pressure", "Pa", "cavitation floor p_min (gauge)", |c| c.plant.fluid.min_pressure;
    "valve.transition_pressure", "Pa", "transition pressure drop of the regularised orifice root", |c| c.plant.valve.transition_pressure;
    "valve.pseudo_sections.k1", "m3/(s.Pa0.5)", "pseudo-section coefficient k1", |c| c.k.k1;
    "valve.pseudo_sections.k2", "m3/(s.Pa0.5)", "pseudo-section coefficient k2", |c| c.k.k2;
    "valve.pseudo_sections.k3", "m6/(s2.Pa)", "pseudo-section coefficient k3", |c| c.k.k3;
    "valve.pseudo_sections.k4", "m6/(s2.Pa)", "pseudo-section coefficient k4", |c| c.k.k4;
    "valve.pseudo_sections.k5", "m6/(s2.Pa)", "pseudo-section coefficient k5", |c| c.k.k5;
    "valve.spool.natural_frequency", "Hz", "spool natural frequency fn", |c| c.plant.valve.spool.natural_frequency;
    "valve.spool.damping", "", "spool damping ratio", |c| c.plant.valve.spool.damping;
    "valve.spool.velocity_limit", "1/s", "spool velocity limit Lv", |c| c.plant.valve.spool.velocity_limit;
    "valve.spool.acceleration_limit", "1/s2", "spool acceleration limit La", |c| c.plant.valve.spool.acceleration_limit;
    "vane1.displacement", "m3/rad", "vane 1 displacement D", |c| c.plant.vane1.displacement;
    "vane1.stroke", "rad", "vane 1 stroke thetamax", |c| c.plant.vane1.stroke;
    "vane1.viscous_friction", "N.m.s/rad", "vane 1 viscous friction kv", |c| c.plant.vane1.viscous_friction;
    "vane1.leakage", "m3/(s.Pa)", "vane 1 internal leakage conductance", |c| c.plant.vane1.leakage;
    "vane1.dead_volume_a", "m3", "vane 1 chamber A dead volume", |c| c.plant.vane1.dead_volume_a;
    "vane1.dead_volume_b", "m3", "vane 1 chamber B dead volume", |c| c.plant.vane1.dead_volume_b;
    "vane2.displacement", "m3/rad", "vane 2 displacement D", |c| c.plant.vane2.displacement;
    "vane2.stroke", "rad", "vane 2 stroke thetamax", |c| c.plant.vane2.stroke;
    "vane2.viscous_friction", "N.m.s/rad", "vane 2 viscous friction kv", |c| c.plant.vane2.viscous_friction;
    "vane2.leakage", "m3/(s.Pa)", "vane 2 internal leakage conductance", |c| c.plant.vane2.leakage;
    "vane2.dead_volume_a", "m3", "vane 2 chamber A dead volume", |c| c.plant.vane2.dead_volume_a;
    "vane2.dead_volume_b", "m3", "vane 2 chamber B dead volume", |c| c.plant.vane2.dead_volume_b;
    "arm.m1", "kg", "mass of link 1", |c| c.plant.arm.m1;
    "arm.i1", "kg.m2", "inertia of link 1 about its centre of mass", |c| c.plant.arm.i1;
    "arm.lc1", "m", "joint 1 to link 1 centre of mass", |c| c.plant.arm.lc1;
    "arm.l1", "m", "length of link 1", |c| c.plant.arm.l1;
    "arm.m2", "kg", "mass of link 2, the linear axis and the load", |c| c.plant.arm.m2;
    "arm.i2", "kg.m2", "inertia of link 2 about its centre of mass", |c| c.plant.arm.i2;
    "arm.lc2", "m", "joint 2 to link 2 centre of mass", |c| c.plant.arm.lc2;
    "arm.theta2_offset", "rad", "vane 2 angle of a straight arm", |c| c.plant.arm.theta2_offset;
    "cylinder.area_a", "m2", "piston area A1", |c| c.plant.cylinder.area_a;
    "cylinder.area_b", "m2", "annulus area A2", |c| c.plant.cylinder.area_b;
    "cylinder.stroke", "m", "cylinder stroke L", |c| c.plant.cylinder.stroke;
    "cylinder.mass", "kg", "moving mass M", |c| c.plant.cylinder.mass;
    "cylinder.viscous_friction", "N.s/m", "cylinder viscous friction kv", |c| c.plant.cylinder.viscous_friction;
    "cylinder.leakage", "m3/(s.Pa)", "cylinder internal leakage conductance", |c| c.plant.cylinder.leakage;
    "cylinder.dead_volume_a", "m3", "cylinder chamber A dead volume", |c| c.plant.cylinder.dead_volume_a;
    "cylinder.dead_volume_b", "m3", "cylinder chamber B dead volume", |c| c.plant.cylinder.dead_volume_b;
    "cylinder.gravity", "m/s2", "gravity along the rod g_x (negative: extension lifts the load)", |c| c.plant.cylinder.gravity;
    "initial.theta1", "rad", "initial joint 1 angle", |c| c.init[0];
    "initial.theta2", "rad", "initial joint 2 angle", |c| c.init[1];
    "initial.xp", "m", "initial piston position", |c| c.init[2];
    "initial.p1a", "Pa", "initial pressure p1a (initial.pressures[0] of the plant file)", |c| c.init[3];
    "initial.p1b", "Pa", "initial pressure p1b (initial.pressures[1])", |c| c.init[4];
    "initial.p2a", "Pa", "initial pressure p2a (initial.pressures[2])", |c| c.init[5];
    "initial.p2b", "Pa", "initial pressure p2b (initial.pressures[3])", |c| c.init[6];
    "initial.p3a", "Pa", "initial pressure p3a (initial.pressures[4])", |c| c.init[7];
    "initial.p3b", "Pa", "initial pressure p3b (initial.pressures[5])", |c| c.init[8];
    "solver.step", "s", "internal RK4 step h; each communication step is integrated with steps of h", |c| c.step;
}

/// Name of the Boolean parameter switching the spool dynamics.
pub const SPOOL_ENABLED: &str = "valve.spool.enabled";

/// Name of the Boolean parameter that accepts an unstable step.
pub const FORCE: &str = "solver.force";

/// First value reference of the Real parameters.
pub const VR_PARAMS: u32 = 100;

/// All variables, in modelDescription order (FMI 2 index = position + 1).
pub fn variables() -> Vec<Var> {
    let mut v = vec![Var {
        name: "time",
        vr: 0,
        kind: Kind::Real,
        role: Role::Time,
        unit: "s",
        description: "simulation time",
        range: None,
    }];
    for (i, (name, unit, description, range)) in INPUTS.iter().enumerate() {
        v.push(Var {
            name,
            vr: 1 + i as u32,
            kind: Kind::Real,
            role: Role::Input(i),
            unit,
            description,
            range: *range,
        });
    }
    for (i, (name, unit, description)) in REAL_OUTPUTS.iter().enumerate() {
        v.push(Var {
            name,
            vr: 10 + i as u32,
            kind: Kind::Real,
            role: Role::Output(i),
            unit,
            description,
            range: None,
        });
    }
    for (i, (name, description)) in MODE_OUTPUTS.iter().enumerate() {
        v.push(Var {
            name,
            vr: 30 + i as u32,
            kind: Kind::Integer,
            role: Role::Mode(i),
            unit: "",
            description,
            range: None,
        });
    }
    v.push(Var {
        name: SPOOL_ENABLED,
        vr: 99,
        kind: Kind::Boolean,
        role: Role::SpoolEnabled,
        unit: "",
        description: "spool dynamics on (false: the paper's algebraic valve)",
        range: None,
    });
    v.push(Var {
        name: FORCE,
        vr: 98,
        kind: Kind::Boolean,
        role: Role::Force,
        unit: "",
        description: "run a solver.step above the RK4 stability estimate (refused at exitInitializationMode otherwise)",
        range: None,
    });
    for (i, p) in REAL_PARAMS.iter().enumerate() {
        v.push(Var {
            name: p.name,
            vr: VR_PARAMS + i as u32,
            kind: Kind::Real,
            role: Role::Param(i),
            unit: p.unit,
            description: p.description,
            range: None,
        });
    }
    v
}

/// The role and kind of value reference `vr`, if it is one of ours.
pub fn lookup(vr: u32) -> Option<(Kind, Role)> {
    match vr {
        0 => Some((Kind::Real, Role::Time)),
        1..=6 => Some((Kind::Real, Role::Input(vr as usize - 1))),
        10..=27 => Some((Kind::Real, Role::Output(vr as usize - 10))),
        30..=32 => Some((Kind::Integer, Role::Mode(vr as usize - 30))),
        98 => Some((Kind::Boolean, Role::Force)),
        99 => Some((Kind::Boolean, Role::SpoolEnabled)),
        _ if vr >= VR_PARAMS && ((vr - VR_PARAMS) as usize) < REAL_PARAMS.len() => {
            Some((Kind::Real, Role::Param((vr - VR_PARAMS) as usize)))
        }
        _ => None,
    }
}

/// Name of value reference `vr` (for messages).
pub fn name_of(vr: u32) -> String {
    match lookup(vr) {
        Some((_, Role::Time)) => "time".into(),
        Some((_, Role::Input(i))) => INPUTS[i].0.into(),
        Some((_, Role::Output(i))) => REAL_OUTPUTS[i].0.into(),
        Some((_, Role::Mode(i))) => MODE_OUTPUTS[i].0.into(),
        Some((_, Role::SpoolEnabled)) => SPOOL_ENABLED.into(),
        Some((_, Role::Force)) => FORCE.into(),
        Some((_, Role::Param(i))) => REAL_PARAMS[i].name.into(),
        None => format!("(unknown value reference {vr})"),
    }
}

/// File name of the start values inside the FMU's `resources/`.
pub const START_VALUES_FILE: &str = "start-values.txt";

/// The start values file: `token = …`, then `name = value` per parameter (values in the
/// shortest form that reads back exactly).
pub fn start_values_text(cfg: &FmuConfig, token: &str) -> String {
    let mut c = *cfg;
    let mut s = String::from(
        "# Start values of the hydrohil FMU's parameters, written by `hydrohil fmu`.\n\
         # The FMU reads this file at instantiation; modelDescription.xml declares the same values.\n",
    );
    s.push_str(&format!("token = {token}\n"));
    s.push_str(&format!("{SPOOL_ENABLED} = {}\n", c.plant.valve.spool.enabled));
    s.push_str(&format!("{FORCE} = {}\n", c.force));
    for p in REAL_PARAMS {
        s.push_str(&format!("{} = {}\n", p.name, *(p.field)(&mut c)));
    }
    s
}

/// Parses [`start_values_text`]: returns the token and the configuration. Every parameter
/// must be given.
pub fn parse_start_values(text: &str) -> Result<(String, FmuConfig), String> {
    let mut cfg = FmuConfig::from_params(&PlantParams::default(), DEFAULT_STEP)?;
    let mut token = None;
    let mut seen = vec![false; REAL_PARAMS.len()];
    let (mut spool, mut force) = (false, false);
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (k, v) = line
            .split_once('=')
            .ok_or_else(|| format!("line {}: expected name = value", n + 1))?;
        let (k, v) = (k.trim(), v.trim());
        if k == "token" {
            token = Some(v.to_string());
        } else if k == SPOOL_ENABLED || k == FORCE {
            let b = match v {
                "true" => true,
                "false" => false,
                _ => return Err(format!("line {}: {k} must be true or false", n + 1)),
            };
            if k == FORCE {
                cfg.force = b;
                force = true;
            } else {
                cfg.plant.valve.spool.enabled = b;
                spool = true;
            }
        } else if let Some(i) = REAL_PARAMS.iter().position(|p| p.name == k) {
            *(REAL_PARAMS[i].field)(&mut cfg) = v
                .parse()
                .map_err(|_| format!("line {}: {k} = {v:?} is not a number", n + 1))?;
            seen[i] = true;
        } else {
            return Err(format!("line {}: unknown parameter {k}", n + 1));
        }
    }
    let token = token.ok_or("no token line")?;
    if let Some(i) = seen.iter().position(|s| !s) {
        return Err(format!("parameter {} is missing", REAL_PARAMS[i].name));
    }
    if !spool {
        return Err(format!("parameter {SPOOL_ENABLED} is missing"));
    }
    if !force {
        return Err(format!("parameter {FORCE} is missing"));
    }
    Ok((token, cfg))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_are_unique_and_looked_up() {
        let vars = variables();
        let mut vrs: Vec<u32> = vars.iter().map(|v| v.vr).collect();
        vrs.sort();
        vrs.dedup();
        assert_eq!(vrs.len(), vars.len());
        for v in &vars {
            assert_eq!(lookup(v.vr), Some((v.kind, v.role)), "{}", v.name);
            assert_eq!(name_of(v.vr), v.name);
        }
        assert_eq!(lookup(97), None);
        assert_eq!(lookup(33), None);
    }

    #[test]
    fn start_values_round_trip_exactly() {
        let mut p = PlantParams::default();
        p.arm.m2 = 1.0 / 3.0;
        p.valve.spool.enabled = false;
        let mut cfg = FmuConfig::from_params(&p, 2.5e-4).unwrap();
        cfg.force = true;
        let (tok, back) = parse_start_values(&start_values_text(&cfg, "{abc}")).unwrap();
        assert_eq!(tok, "{abc}");
        assert_eq!(back.plant_params(), cfg.plant_params());
        assert_eq!(back.step, 2.5e-4);
        assert!(back.force);
        // the resolved plant starts where the original does
        let a = Plant::new(&p, 5e-4).unwrap();
        let b = Plant::new(&cfg.plant_params(), 5e-4).unwrap();
        assert_eq!(a.state(), b.state());
    }
}
