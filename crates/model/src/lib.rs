//! Physics of the hydraulic SCARA manipulator of Ferreira, Quintã and Cabral, as specified
//! in MODEL.md: no time, threads, files or sockets — just the model and its integrator.
//!
//! - [`valve`]: pseudo-sections `Ap`, `An` and the four-orifice flows; [`valve_fit`]: k1..k5
//!   from the valve's static characteristics; [`spool`]: spool dynamics.
//! - [`vane`], [`cylinder`]: the actuators' chambers and forces; [`arm`]: the 2-DOF arm.
//! - [`end_stop`]: the per-axis end-stop state machine; [`rk4`]: the fixed-step integrator.
//! - [`Plant`]: all of it together, stepped with [`Plant::step`] (allocation-free);
//!   [`PlantBatch`]: `N` plants stepped together in SIMD lanes, each equal to its `Plant`.
//! - [`stability`]: the largest RK4 step the parameters tolerate.
//! - [`fault`]: sensor, plant and link faults ([`FaultSet`]), scripted or live.
//!
//! ```
//! use hydrohil_model::{Inputs, Plant, PlantParams};
//! let mut plant = Plant::new(&PlantParams::default(), 5e-4).unwrap();
//! let out = plant.step(&Inputs { u: [0.0, 0.0, 0.5], ..Inputs::default() }).unwrap();
//! assert!(out.vel[2] > 0.0); // a positive command extends the cylinder
//! ```
#![deny(missing_docs)]
#![allow(clippy::too_many_arguments, clippy::needless_range_loop)]

pub mod arm;
mod batch;
pub mod cylinder;
pub mod end_stop;
pub mod fault;
mod kernel;
mod lane;
pub mod params;
mod plant;
pub mod rk4;
pub mod spool;
pub mod stability;
pub mod valve;
pub mod valve_fit;
pub mod vane;

pub use batch::{BatchIsa, BatchLane, PlantBatch};
pub use end_stop::Mode;
pub use fault::{FaultHost, FaultKind, FaultSet, FaultSpec, FaultTarget, PlantFaults};
pub use params::{
    ArmParams, CylinderParams, Fluid, InitialState, ParamViolation, PlantParams, SpoolParams, Supply,
    ValveParams, VaneParams,
};
pub use plant::{
    Inputs, N_STATES, NumericalFault, Outputs, Plant, PlantError, PreparedParams, STATE_NAMES, StateVector,
    axis_base, spool_base,
};
pub use stability::{StabilityError, StabilityEstimate, largest_stable_step};
pub use valve::{PseudoSections, Valve, ValveFlows};
pub use valve_fit::{ValveDataSheet, ValveFitError, ValveFitErrorKind};
