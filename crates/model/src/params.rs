//! Plant parameters (MODEL.md section 9): plain structs with public fields, SI units,
//! defaults from MODEL.md, validated once by [`PlantParams::validate`] and then trusted.

use crate::valve::PseudoSections;
use crate::valve_fit::ValveDataSheet;

#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};

/// Constant-pressure supply and tank.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Supply {
    /// Supply pressure Ps [Pa] (default 140e5 = 140 bar).
    pub pressure: f64,
    /// Tank pressure Pt [Pa] (default 0).
    pub tank_pressure: f64,
}

/// Hydraulic fluid.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Fluid {
    /// Effective bulk modulus βe [Pa] (default 1.0e9).
    pub bulk_modulus: f64,
    /// Cavitation floor p_min, the lowest chamber pressure [Pa gauge] (default −1e5,
    /// about absolute vacuum).
    pub min_pressure: f64,
}

/// Spool dynamics of the servo-solenoid valve (MODEL.md section 2).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SpoolParams {
    /// Second-order spool dynamics on (default true); off gives the paper's algebraic
    /// valve, `xs = clamp(u, −1, 1)`.
    pub enabled: bool,
    /// Natural frequency fn = ωn/2π [Hz] (default 80).
    pub natural_frequency: f64,
    /// Damping ratio ζ [-] (default 0.7).
    pub damping: f64,
    /// Velocity limit Lv [1/s] (default 200: full stroke in 5 ms).
    pub velocity_limit: f64,
    /// Acceleration limit La [1/s²] (default 1e5).
    pub acceleration_limit: f64,
}

/// The valve: one model serves all three axes.
///
/// Give exactly one of `pseudo_sections` (k1..k5) or `datasheet` (the static
/// characteristics, fitted at load by [`ValveDataSheet::fit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ValveParams {
    /// Transition pressure drop Δp_tr of the regularised orifice root [Pa] (default 1e4).
    pub transition_pressure: f64,
    /// Pseudo-section coefficients k1..k5, if given directly.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub pseudo_sections: Option<PseudoSections>,
    /// Data-sheet figures to fit k1..k5 from, if given instead.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub datasheet: Option<ValveDataSheet>,
    /// Spool dynamics.
    pub spool: SpoolParams,
}

impl ValveParams {
    /// The pseudo-sections, given or fitted. Errors are sentences naming the condition.
    pub fn sections(&self) -> Result<PseudoSections, String> {
        match (&self.pseudo_sections, &self.datasheet) {
            (Some(k), None) => k.check().map(|_| *k),
            (None, Some(ds)) => ds.fit().map_err(|e| e.to_string()),
            (Some(_), Some(_)) => {
                Err("both pseudo_sections and datasheet are given; give exactly one".to_string())
            }
            (None, None) => {
                Err("neither pseudo_sections nor datasheet is given; give exactly one".to_string())
            }
        }
    }
}

/// A rotary vane actuator (axes 1 and 2, MODEL.md section 3).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct VaneParams {
    /// Volumetric displacement D [m³/rad] (default 3.0e-5).
    pub displacement: f64,
    /// Angular stroke θmax [rad] (default 4.71 ≈ 270°); the range is [0, θmax].
    pub stroke: f64,
    /// Viscous friction kv [N m s/rad] (default 10).
    pub viscous_friction: f64,
    /// Internal leakage conductance g_lk [m³/(s Pa)] (default 1e-12).
    pub leakage: f64,
    /// Dead volume of chamber A, VLA [m³] (default 1e-4).
    pub dead_volume_a: f64,
    /// Dead volume of chamber B, VLB [m³] (default 1e-4).
    pub dead_volume_b: f64,
}

/// The horizontal two-link arm (MODEL.md section 4).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ArmParams {
    /// Mass of link 1, m1 [kg] (default 7.0).
    pub m1: f64,
    /// Inertia of link 1 about its centre of mass, I1 [kg m²] (default 0.675).
    pub i1: f64,
    /// Distance of link 1's centre of mass from joint 1, lc1 [m] (default 0.31).
    pub lc1: f64,
    /// Length of link 1, L1 [m] (default 0.417).
    pub l1: f64,
    /// Total mass of link 2, the linear axis and the load, m2 [kg] (default 33.0).
    pub m2: f64,
    /// Inertia of link 2 about its centre of mass, I2 [kg m²] (default 1.7).
    pub i2: f64,
    /// Distance of link 2's centre of mass from joint 2, lc2 [m] (default 0.3).
    pub lc2: f64,
    /// Vane-2 angle at which the arm is straight, θ2_offset [rad] (default θmax/2 = 2.355).
    pub theta2_offset: f64,
}

/// The single-rod double-acting cylinder of the linear axis (MODEL.md section 5).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct CylinderParams {
    /// Piston area of chamber A, A1 [m²] (default 8.04e-4: 32 mm bore).
    pub area_a: f64,
    /// Annulus area of chamber B, A2 [m²] (default 5.50e-4: 18 mm rod).
    pub area_b: f64,
    /// Stroke L [m] (default 0.2); the range is [0, L].
    pub stroke: f64,
    /// Moving mass M [kg] (default 15).
    pub mass: f64,
    /// Viscous friction kv [N s/m] (default 1000).
    pub viscous_friction: f64,
    /// Internal leakage conductance g_lk [m³/(s Pa)] (default 1e-12).
    pub leakage: f64,
    /// Dead volume of chamber A, VLA [m³] (default 1e-4).
    pub dead_volume_a: f64,
    /// Dead volume of chamber B, VLB [m³] (default 1e-4).
    pub dead_volume_b: f64,
    /// Gravity along the rod g_x [m/s²] (default −9.81: extension lifts the load).
    pub gravity: f64,
}

/// The initial state. Velocities are 0 and spools centred; pressures left out take the
/// MODEL.md values (vane chambers at Ps/2; cylinder `pB = Ps/2`, `pA` from force balance).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct InitialState {
    /// θ1 [rad] (default: mid-stroke).
    #[cfg_attr(feature = "serde", serde(default))]
    pub theta1: Option<f64>,
    /// θ2 [rad] (default: mid-stroke).
    #[cfg_attr(feature = "serde", serde(default))]
    pub theta2: Option<f64>,
    /// xp [m] (default: mid-stroke).
    #[cfg_attr(feature = "serde", serde(default))]
    pub xp: Option<f64>,
    /// Chamber pressures [Pa], in the order p1a, p1b, p2a, p2b, p3a, p3b (default: see above).
    #[cfg_attr(feature = "serde", serde(default))]
    pub pressures: Option<[f64; 6]>,
}

/// Every parameter of the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PlantParams {
    /// Supply and tank.
    pub supply: Supply,
    /// Fluid.
    pub fluid: Fluid,
    /// Valve (the same for all three axes).
    pub valve: ValveParams,
    /// Vane actuator of joint 1.
    pub vane1: VaneParams,
    /// Vane actuator of joint 2.
    pub vane2: VaneParams,
    /// Arm.
    pub arm: ArmParams,
    /// Cylinder.
    pub cylinder: CylinderParams,
    /// Initial state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub initial: InitialState,
}

impl Default for PlantParams {
    /// The default plant of MODEL.md section 9.
    fn default() -> Self {
        let vane = VaneParams {
            displacement: 3.0e-5,
            stroke: 4.71,
            viscous_friction: 10.0,
            leakage: 1e-12,
            dead_volume_a: 1e-4,
            dead_volume_b: 1e-4,
        };
        PlantParams {
            supply: Supply {
                pressure: 140e5,
                tank_pressure: 0.0,
            },
            fluid: Fluid {
                bulk_modulus: 1.0e9,
                min_pressure: -1e5,
            },
            valve: ValveParams {
                transition_pressure: 1e4,
                pseudo_sections: None,
                datasheet: Some(ValveDataSheet::default()),
                spool: SpoolParams {
                    enabled: true,
                    natural_frequency: 80.0,
                    damping: 0.7,
                    velocity_limit: 200.0,
                    acceleration_limit: 1e5,
                },
            },
            vane1: vane,
            vane2: vane,
            arm: ArmParams {
                m1: 7.0,
                i1: 0.675,
                lc1: 0.31,
                l1: 0.417,
                m2: 33.0,
                i2: 1.7,
                lc2: 0.3,
                theta2_offset: 4.71 / 2.0,
            },
            cylinder: CylinderParams {
                area_a: 8.04e-4,
                area_b: 5.50e-4,
                stroke: 0.2,
                mass: 15.0,
                viscous_friction: 1000.0,
                leakage: 1e-12,
                dead_volume_a: 1e-4,
                dead_volume_b: 1e-4,
                gravity: -9.81,
            },
            initial: InitialState::default(),
        }
    }
}

/// One parameter that breaks its rule.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamViolation {
    /// Dotted key, as in the plant file (`valve.spool.damping`).
    pub key: String,
    /// The offending value, as text.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl core::fmt::Display for ParamViolation {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} = {}: {}", self.key, self.value, self.allowed)
    }
}

/// Collects rule checks with their keys.
struct Checker {
    out: Vec<ParamViolation>,
}

/// A bound as a person writes it: `0`, `10000`, `1e-6`, `∞`.
fn num(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "∞".into() } else { "-∞".into() }
    } else if v == 0.0 || (1e-3..=1e5).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl Checker {
    /// `lo < v < hi` (open bounds; use infinities for none).
    fn open(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if !(v.is_finite() && v > lo && v < hi) {
            self.push(
                key,
                v,
                format!("must be a finite number in ({}, {}) {unit}", num(lo), num(hi)),
            );
        }
    }
    /// `lo <= v <= hi`.
    fn closed(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.push(
                key,
                v,
                format!("must be a finite number in [{}, {}] {unit}", num(lo), num(hi)),
            );
        }
    }
    fn push(&mut self, key: &str, v: f64, allowed: String) {
        self.out.push(ParamViolation {
            key: key.to_string(),
            value: format!("{v}"),
            allowed,
        });
    }
}

impl PlantParams {
    /// Checks every parameter against its physical range and the cross conditions
    /// (initial state within the strokes, supply above tank, a valid valve). Returns every
    /// violation found, each naming its dotted key, value and allowed range.
    pub fn validate(&self) -> Result<(), Vec<ParamViolation>> {
        let mut c = Checker { out: Vec::new() };
        c.open("supply.pressure", self.supply.pressure, 0.0, 1e9, "Pa");
        c.closed("supply.tank_pressure", self.supply.tank_pressure, -1e5, 1e8, "Pa");
        if self.supply.tank_pressure >= self.supply.pressure {
            c.push(
                "supply.tank_pressure",
                self.supply.tank_pressure,
                format!("must be below supply.pressure = {}", self.supply.pressure),
            );
        }
        c.open("fluid.bulk_modulus", self.fluid.bulk_modulus, 1e6, 1e11, "Pa");
        c.closed(
            "fluid.min_pressure",
            self.fluid.min_pressure,
            -1.01325e5,
            0.0,
            "Pa gauge",
        );
        if self.fluid.min_pressure > self.supply.tank_pressure {
            c.push(
                "fluid.min_pressure",
                self.fluid.min_pressure,
                format!(
                    "must not exceed supply.tank_pressure = {}",
                    self.supply.tank_pressure
                ),
            );
        }
        let v = &self.valve;
        c.open("valve.transition_pressure", v.transition_pressure, 0.0, 1e7, "Pa");
        if let Err(e) = v.sections() {
            let key = if v.datasheet.is_some() && v.pseudo_sections.is_none() {
                "valve.datasheet"
            } else {
                "valve.pseudo_sections"
            };
            c.out.push(ParamViolation {
                key: key.to_string(),
                value: "(the valve)".to_string(),
                allowed: e,
            });
        }
        let s = &v.spool;
        c.open(
            "valve.spool.natural_frequency",
            s.natural_frequency,
            0.0,
            1e4,
            "Hz",
        );
        c.open("valve.spool.damping", s.damping, 0.0, 10.0, "");
        c.open("valve.spool.velocity_limit", s.velocity_limit, 0.0, 1e6, "1/s");
        c.open(
            "valve.spool.acceleration_limit",
            s.acceleration_limit,
            0.0,
            1e10,
            "1/s²",
        );
        for (name, vane) in [("vane1", &self.vane1), ("vane2", &self.vane2)] {
            c.open(
                &format!("{name}.displacement"),
                vane.displacement,
                0.0,
                1e-1,
                "m³/rad",
            );
            c.open(
                &format!("{name}.stroke"),
                vane.stroke,
                0.0,
                2.0 * core::f64::consts::PI,
                "rad",
            );
            c.closed(
                &format!("{name}.viscous_friction"),
                vane.viscous_friction,
                0.0,
                1e6,
                "N m s/rad",
            );
            c.closed(&format!("{name}.leakage"), vane.leakage, 0.0, 1e-6, "m³/(s Pa)");
            c.open(
                &format!("{name}.dead_volume_a"),
                vane.dead_volume_a,
                0.0,
                1.0,
                "m³",
            );
            c.open(
                &format!("{name}.dead_volume_b"),
                vane.dead_volume_b,
                0.0,
                1.0,
                "m³",
            );
        }
        let a = &self.arm;
        c.open("arm.m1", a.m1, 0.0, 1e4, "kg");
        c.closed("arm.i1", a.i1, 0.0, 1e4, "kg m²");
        c.closed("arm.lc1", a.lc1, 0.0, 10.0, "m");
        c.open("arm.l1", a.l1, 0.0, 10.0, "m");
        c.open("arm.m2", a.m2, 0.0, 1e4, "kg");
        c.closed("arm.i2", a.i2, 0.0, 1e4, "kg m²");
        c.closed("arm.lc2", a.lc2, 0.0, 10.0, "m");
        if a.m2 * a.lc2 * a.lc2 + a.i2 <= 0.0 || a.m1 * a.lc1 * a.lc1 + a.i1 + a.i2 <= 0.0 {
            c.push(
                "arm.i2",
                a.i2,
                "the arm's inertia matrix must be positive definite: give i1, i2 or lc1, lc2 > 0".into(),
            );
        }
        c.closed(
            "arm.theta2_offset",
            a.theta2_offset,
            0.0,
            self.vane2.stroke,
            "rad (within vane2.stroke)",
        );
        let cy = &self.cylinder;
        c.open("cylinder.area_a", cy.area_a, 0.0, 1.0, "m²");
        c.open("cylinder.area_b", cy.area_b, 0.0, 1.0, "m²");
        c.open("cylinder.stroke", cy.stroke, 0.0, 10.0, "m");
        c.open("cylinder.mass", cy.mass, 0.0, 1e5, "kg");
        c.closed(
            "cylinder.viscous_friction",
            cy.viscous_friction,
            0.0,
            1e8,
            "N s/m",
        );
        c.closed("cylinder.leakage", cy.leakage, 0.0, 1e-6, "m³/(s Pa)");
        c.open("cylinder.dead_volume_a", cy.dead_volume_a, 0.0, 1.0, "m³");
        c.open("cylinder.dead_volume_b", cy.dead_volume_b, 0.0, 1.0, "m³");
        c.closed("cylinder.gravity", cy.gravity, -100.0, 100.0, "m/s²");
        let i = &self.initial;
        if let Some(t) = i.theta1 {
            c.closed(
                "initial.theta1",
                t,
                0.0,
                self.vane1.stroke,
                "rad (within vane1.stroke)",
            );
        }
        if let Some(t) = i.theta2 {
            c.closed(
                "initial.theta2",
                t,
                0.0,
                self.vane2.stroke,
                "rad (within vane2.stroke)",
            );
        }
        if let Some(x) = i.xp {
            c.closed("initial.xp", x, 0.0, cy.stroke, "m (within cylinder.stroke)");
        }
        if let Some(p) = i.pressures {
            for (k, v) in p.iter().enumerate() {
                c.closed(
                    &format!("initial.pressures[{k}]"),
                    *v,
                    self.fluid.min_pressure,
                    1e9,
                    "Pa (at or above fluid.min_pressure)",
                );
            }
        }
        if c.out.is_empty() { Ok(()) } else { Err(c.out) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        PlantParams::default().validate().unwrap();
    }

    #[test]
    fn violations_name_key_value_and_range() {
        let mut p = PlantParams::default();
        p.arm.m2 = -3.0;
        p.valve.spool.damping = f64::NAN;
        p.initial.xp = Some(0.5);
        let e = p.validate().unwrap_err();
        let keys: Vec<_> = e.iter().map(|v| v.key.as_str()).collect();
        assert_eq!(keys, ["valve.spool.damping", "arm.m2", "initial.xp"]);
        assert_eq!(e[1].value, "-3");
        assert!(e[1].allowed.contains("(0, 10000) kg"), "{}", e[1]);
        assert!(e[2].allowed.contains("cylinder.stroke"));
    }

    #[test]
    fn valve_needs_exactly_one_description() {
        let mut p = PlantParams::default();
        p.valve.pseudo_sections = Some(p.valve.sections().unwrap());
        let e = p.validate().unwrap_err();
        assert!(e[0].allowed.contains("exactly one"));
        p.valve.datasheet = None;
        p.validate().unwrap();
    }
}
