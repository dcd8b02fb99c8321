//! The plant as the executive sees it.

use thiserror::Error;

/// The plant state became invalid; the executive freezes the plant and reports this.
///
/// Carries only `Copy` data so that [`Plant::step`] can return it without allocating.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("plant fault at t = {time} s: {reason}")]
#[non_exhaustive]
pub struct PlantFault {
    /// Simulation time at which the fault was detected \[s\].
    pub time: f64,
    /// What went wrong, e.g. "non-finite state in theta1".
    pub reason: &'static str,
}

impl PlantFault {
    /// A fault at `time` for `reason`.
    pub const fn new(time: f64, reason: &'static str) -> Self {
        Self { time, reason }
    }
}

/// The plant as the executive sees it. Implemented by the simulator crate.
pub trait Plant {
    /// Names of the signals the plant reads each step (e.g. "u1","u2","u3"), fixed for its life.
    fn input_names(&self) -> &[&'static str];
    /// Names of the signals it publishes each step (e.g. "theta1","omega1","p1a",...).
    fn output_names(&self) -> &[&'static str];
    /// Safe value of each input (used by the watchdog; e.g. 0.0 = spool centred).
    fn safe_inputs(&self, out: &mut [f64]);
    /// One period: read `inputs`, advance by the fixed step, write `outputs`. Must not
    /// allocate, lock or block.
    ///
    /// Returns `Err` if the plant state became invalid (non-finite); the loop then freezes
    /// the plant (keeps the loop and I/O alive, inputs ignored, outputs held) and reports it.
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<(), PlantFault>;
    /// Simulation time after the last step \[s\].
    fn time(&self) -> f64;
    /// The record row written to the recorder after each step (may contain more columns
    /// than outputs, e.g. references); names fixed.
    fn record_names(&self) -> &[&'static str];
    /// Fills the record row (length `record_names().len()`).
    fn record(&self, row: &mut [f64]);
}

impl<P: Plant + ?Sized> Plant for Box<P> {
    fn input_names(&self) -> &[&'static str] {
        (**self).input_names()
    }
    fn output_names(&self) -> &[&'static str] {
        (**self).output_names()
    }
    fn safe_inputs(&self, out: &mut [f64]) {
        (**self).safe_inputs(out)
    }
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<(), PlantFault> {
        (**self).step(inputs, outputs)
    }
    fn time(&self) -> f64 {
        (**self).time()
    }
    fn record_names(&self) -> &[&'static str] {
        (**self).record_names()
    }
    fn record(&self, row: &mut [f64]) {
        (**self).record(row)
    }
}
