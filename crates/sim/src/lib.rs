//! The offline experiment runner of hydrohil: the plant driven by the scenario's PD
//! controllers or by a recorded valve-command table, sampled into `run.csv` rows.
//!
//! - [`Run`]: one experiment, stepped to its end ([`Run::run`]) or one step at a time;
//!   [`Harness`]: all of it but the plant, for a batch engine.
//! - [`ValveTable`]: `t,u1,u2,u3` commands, linearly interpolated, last value held.
//! - [`Controllers`]: the scenario's references and PD controllers.
//! - [`COLUMNS`], [`Row`], [`CsvSink`]: the `run.csv` format; [`write_faults_csv`]: `faults.csv`.
#![deny(missing_docs)]

mod controllers;
mod faults_csv;
mod record;
mod run;
mod valve_table;

pub use controllers::{Controllers, Move};
pub use faults_csv::{FAULTS_HEADER, write_faults_csv};
pub use record::{COLUMNS, CsvSink, N_COLUMNS, Row, make_row};
pub use run::{Drive, Harness, Run, RunError};
pub use valve_table::{ValveTable, ValveTableError};
