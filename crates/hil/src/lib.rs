//! hydrohil-hil: closes the loop between the manipulator model and the real-time executive.
//!
//! - [`HilPlant`]: the [`hydrohil_model::Plant`] as a [`hydrohil_rt::Plant`], with the
//!   signal table [`INPUT_NAMES`] / [`OUTPUT_NAMES`] and `run.csv` records
//!   ([`hydrohil_sim::COLUMNS`]) identical in format to the offline runner's.
//! - [`executive_config`]: the scenario's `[rt]` and `[io]` tables as a
//!   [`hydrohil_rt::ExecutiveConfig`], with errors naming the file and the key.
//! - [`HilCommand`]: fixed-size run-time commands (parameters, loads, gains, references,
//!   reset) for [`HilPlant::apply_command`] and [`PdController::apply`], carried by
//!   lock-free rings (`hydrohil_rt::Executive::set_commands`).
//! - [`PdController`]: the controller under test (sensor volts → valve volts) driven by the
//!   scenario's references and PD gains; `hydrohil controller pd` puts it on UDP, and
//!   [`InLoopPd`] steps it inside the loop on the loopback board.
#![deny(missing_docs)]

mod config;
mod controller;
mod plant;

pub use config::{ServeOptions, executive_config};
pub use controller::{ControllerError, InLoopPd, PdController};
pub use plant::{
    HilCommand, HilPlant, INPUT_NAMES, LiveFaultPort, LiveFaultSender, OUTPUT_NAMES, live_fault_rings,
    prepare_fault, sensor_range,
};
