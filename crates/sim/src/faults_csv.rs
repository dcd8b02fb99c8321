//! `faults.csv`, beside `run.csv`: one row per fault switching on or off.
//!
//! ```text
//! t,fault,state
//! 5,sensor_stuck:theta1,on
//! 8,sensor_stuck:theta1,off
//! ```
//!
//! `fault` is the type, and `:signal` for faults that name one; `state` is `on` or `off`.

use hydrohil_model::fault::FaultEvent;
use std::io::Write;

/// The header of `faults.csv`.
pub const FAULTS_HEADER: [&str; 3] = ["t", "fault", "state"];

/// Writes `events` as `faults.csv` (header first, even when there are none).
pub fn write_faults_csv<W: Write>(out: W, events: &[FaultEvent]) -> csv::Result<W> {
    let mut w = csv::Writer::from_writer(out);
    w.write_record(FAULTS_HEADER)?;
    for e in events {
        w.write_record([e.t.to_string(), e.label.to_string(), e.state().to_string()])?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}
