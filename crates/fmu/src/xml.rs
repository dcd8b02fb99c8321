//! modelDescription.xml for FMI 2.0 and FMI 3.0 co-simulation.

use crate::vars::{FmuConfig, Kind, Role, Var, variables};
use std::fmt::Write;

/// FMI version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

/// `(name, kg, m, s, rad)` exponents of each unit used (`None`: no SI base unit can be
/// given, the exponents are not integers).
const UNITS: &[(&str, Option<[i32; 4]>)] = &[
    ("s", Some([0, 0, 1, 0])),
    ("rad", Some([0, 0, 0, 1])),
    ("rad/s", Some([0, 0, -1, 1])),
    ("rad/s2", Some([0, 0, -2, 1])),
    ("m", Some([0, 1, 0, 0])),
    ("m/s", Some([0, 1, -1, 0])),
    ("m/s2", Some([0, 1, -2, 0])),
    ("m2", Some([0, 2, 0, 0])),
    ("m3", Some([0, 3, 0, 0])),
    ("m3/rad", Some([0, 3, 0, -1])),
    ("Pa", Some([1, -1, -2, 0])),
    ("N", Some([1, 1, -2, 0])),
    ("N.m", Some([1, 2, -2, 0])),
    ("N.s/m", Some([1, 0, -1, 0])),
    ("N.m.s/rad", Some([1, 2, -1, -1])),
    ("kg", Some([1, 0, 0, 0])),
    ("kg.m2", Some([1, 2, 0, 0])),
    ("Hz", Some([0, 0, -1, 0])),
    ("1/s", Some([0, 0, -1, 0])),
    ("1/s2", Some([0, 0, -2, 0])),
    ("m3/(s.Pa)", Some([-1, 4, 1, 0])),
    ("m6/(s2.Pa)", Some([-1, 7, 0, 0])),
    ("m3/(s.Pa0.5)", None),
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn unit_definitions(x: &mut String) {
    x.push_str("  <UnitDefinitions>\n");
    for (name, base) in UNITS {
        match base {
            Some([kg, m, s, rad]) => {
                let mut attrs = String::new();
                for (n, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
                    if *e != 0 {
                        let _ = write!(attrs, " {n}=\"{e}\"");
                    }
                }
                let _ = writeln!(x, "    <Unit name=\"{}\"><BaseUnit{attrs}/></Unit>", esc(name));
            }
            None => {
                let _ = writeln!(x, "    <Unit name=\"{}\"/>", esc(name));
            }
        }
    }
    x.push_str("  </UnitDefinitions>\n");
}

/// The value of variable `v` in `cfg` as start-value text, if it has a start value.
fn start(v: &Var, cfg: &FmuConfig) -> Option<String> {
    let mut c = *cfg;
    match v.role {
        Role::Time | Role::Output(_) | Role::Mode(_) => None,
        Role::Input(_) => Some("0".into()),
        Role::SpoolEnabled => Some(c.plant.valve.spool.enabled.to_string()),
        Role::Force => Some(c.force.to_string()),
        Role::Param(i) => Some(format!("{}", *(crate::vars::REAL_PARAMS[i].field)(&mut c))),
    }
}

fn causality(v: &Var) -> (&'static str, &'static str) {
    match v.role {
        Role::Time => ("independent", "continuous"),
        Role::Input(_) => ("input", "continuous"),
        Role::Output(_) => ("output", "continuous"),
        Role::Mode(_) => ("output", "discrete"),
        Role::Param(_) | Role::SpoolEnabled | Role::Force => ("parameter", "fixed"),
    }
}

const LOG_CATEGORIES: [(&str, &str); 3] = [
    ("logStatusWarning", "warnings (always logged)"),
    (
        "logStatusError",
        "errors: bad parameters or inputs, numerical faults (always logged)",
    ),
    ("logCalls", "one line per FMI call (only with debug logging on)"),
];

/// The model identifier: name of the shared library (without `.so`) and of the model.
pub const MODEL_IDENTIFIER: &str = "hydrohil_scara";

/// The modelDescription.xml of an FMU with the given start values and token/GUID.
pub fn model_description(version: FmiVersion, cfg: &FmuConfig, token: &str, generated_at: &str) -> String {
    let vars = variables();
    let mut x = String::new();
    let tool = concat!("hydrohil ", env!("CARGO_PKG_VERSION"));
    let desc = "Hydraulic SCARA manipulator (Ferreira, Quinta, Cabral): three servo-solenoid valves, two \
                vane actuators, a 2-link arm and a cylinder, with end stops; fixed-step RK4";
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    match version {
        FmiVersion::Fmi2 => {
            let _ = writeln!(
                x,
                "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{MODEL_IDENTIFIER}\" guid=\"{token}\" \
                 description=\"{desc}\" generationTool=\"{tool}\" generationDateAndTime=\"{generated_at}\" \
                 variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">"
            );
            let _ = writeln!(
                x,
                "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" \
                 canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
                 canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
                 canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"false\" \
                 providesDirectionalDerivative=\"false\"/>"
            );
        }
        FmiVersion::Fmi3 => {
            let _ = writeln!(
                x,
                "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{MODEL_IDENTIFIER}\" instantiationToken=\"{token}\" \
                 description=\"{desc}\" generationTool=\"{tool}\" generationDateAndTime=\"{generated_at}\" \
                 variableNamingConvention=\"structured\">"
            );
            let _ = writeln!(
                x,
                "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" \
                 maxOutputDerivativeOrder=\"0\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
                 canGetAndSetFMUState=\"true\" canSerializeFMUState=\"false\" providesDirectionalDerivatives=\"false\" \
                 providesAdjointDerivatives=\"false\" providesIntermediateUpdate=\"false\" \
                 canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\"/>"
            );
        }
    }
    unit_definitions(&mut x);
    x.push_str("  <LogCategories>\n");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(x, "    <Category name=\"{n}\" description=\"{d}\"/>");
    }
    x.push_str("  </LogCategories>\n");
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"10\" stepSize=\"{}\"/>",
        cfg.step
    );
    x.push_str("  <ModelVariables>\n");
    for v in &vars {
        let (caus, var) = causality(v);
        let s = start(v, cfg);
        let desc = esc(v.description);
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" unit=\"{}\"", esc(v.unit))
        };
        let range = v
            .range
            .map(|(lo, hi)| format!(" min=\"{lo}\" max=\"{hi}\""))
            .unwrap_or_default();
        let start_attr = s.map(|s| format!(" start=\"{s}\"")).unwrap_or_default();
        let name = esc(v.name);
        match version {
            FmiVersion::Fmi2 => {
                let elem = match v.kind {
                    Kind::Real => format!("<Real{unit}{range}{start_attr}/>"),
                    Kind::Integer => format!("<Integer min=\"-1\" max=\"1\"{start_attr}/>"),
                    Kind::Boolean => format!("<Boolean{start_attr}/>"),
                };
                let _ = writeln!(
                    x,
                    "    <ScalarVariable name=\"{name}\" valueReference=\"{}\" description=\"{desc}\" \
                     causality=\"{caus}\" variability=\"{var}\">{elem}</ScalarVariable>",
                    v.vr
                );
            }
            FmiVersion::Fmi3 => {
                let tag = match v.kind {
                    Kind::Real => "Float64",
                    Kind::Integer => "Int32",
                    Kind::Boolean => "Boolean",
                };
                let extra = match v.kind {
                    Kind::Real => format!("{unit}{range}"),
                    Kind::Integer => " min=\"-1\" max=\"1\"".into(),
                    Kind::Boolean => String::new(),
                };
                let _ = writeln!(
                    x,
                    "    <{tag} name=\"{name}\" valueReference=\"{}\" description=\"{desc}\" \
                     causality=\"{caus}\" variability=\"{var}\"{extra}{start_attr}/>",
                    v.vr
                );
            }
        }
    }
    x.push_str("  </ModelVariables>\n");
    x.push_str("  <ModelStructure>\n");
    // Outputs are the end-of-step values: no direct feedthrough from the inputs.
    match version {
        FmiVersion::Fmi2 => {
            x.push_str("    <Outputs>\n");
            for (i, v) in vars.iter().enumerate() {
                if matches!(v.role, Role::Output(_) | Role::Mode(_)) {
                    let _ = writeln!(x, "      <Unknown index=\"{}\" dependencies=\"\"/>", i + 1);
                }
            }
            x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
            // Initially, outputs follow from the parameters (initial state, the plant).
            let params: Vec<String> = vars
                .iter()
                .enumerate()
                .filter(|(_, v)| matches!(v.role, Role::Param(_) | Role::SpoolEnabled))
                .map(|(i, _)| (i + 1).to_string())
                .collect();
            let deps = params.join(" ");
            for (i, v) in vars.iter().enumerate() {
                if matches!(v.role, Role::Output(_) | Role::Mode(_)) {
                    let _ = writeln!(x, "      <Unknown index=\"{}\" dependencies=\"{deps}\"/>", i + 1);
                }
            }
            x.push_str("    </InitialUnknowns>\n");
        }
        FmiVersion::Fmi3 => {
            for v in &vars {
                if matches!(v.role, Role::Output(_) | Role::Mode(_)) {
                    let _ = writeln!(x, "    <Output valueReference=\"{}\" dependencies=\"\"/>", v.vr);
                }
            }
            let params: Vec<String> = vars
                .iter()
                .filter(|v| matches!(v.role, Role::Param(_) | Role::SpoolEnabled))
                .map(|v| v.vr.to_string())
                .collect();
            let deps = params.join(" ");
            for v in &vars {
                if matches!(v.role, Role::Output(_) | Role::Mode(_)) {
                    let _ = writeln!(
                        x,
                        "    <InitialUnknown valueReference=\"{}\" dependencies=\"{deps}\"/>",
                        v.vr
                    );
                }
            }
        }
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
