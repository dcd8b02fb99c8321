//! Command watchdog: when no valid command frame has arrived for `timeout` seconds, the
//! plant gets its safe inputs; control returns with the next valid frame.
//!
//! The watchdog is driven by explicit times (seconds on any monotonic time base), so it is
//! deterministic under test. The executive feeds it wall-clock time when paced in real
//! time and simulation time when running as fast as possible.

/// Watchdog state and counters.
#[derive(Debug, Clone, PartialEq)]
pub struct Watchdog {
    timeout: Option<f64>,
    last_valid: f64,
    tripped: bool,
    trips: u64,
    recoveries: u64,
}

impl Watchdog {
    /// A watchdog that trips `timeout` seconds after `start` unless fed; `None` disables it.
    pub fn new(timeout: Option<f64>, start: f64) -> Self {
        Self {
            timeout,
            last_valid: start,
            tripped: false,
            trips: 0,
            recoveries: 0,
        }
    }

    /// Restarts the timer at `start` without clearing the counters.
    pub fn rearm(&mut self, start: f64) {
        self.last_valid = start;
    }

    /// One period at time `now`; `frame_arrived` tells whether a valid command frame was
    /// accepted in this period. Returns `true` while tripped (use the safe inputs).
    pub fn update(&mut self, now: f64, frame_arrived: bool) -> bool {
        if frame_arrived {
            self.last_valid = now;
            if self.tripped {
                self.tripped = false;
                self.recoveries += 1;
            }
            return false;
        }
        let expired = self.timeout.is_some_and(|t| now - self.last_valid > t);
        if expired && !self.tripped {
            self.tripped = true;
            self.trips += 1;
        }
        self.tripped
    }

    /// Currently tripped.
    pub fn is_tripped(&self) -> bool {
        self.tripped
    }

    /// Times it tripped.
    pub fn trips(&self) -> u64 {
        self.trips
    }

    /// Times control returned after a trip.
    pub fn recoveries(&self) -> u64 {
        self.recoveries
    }

    /// The timeout \[s\], `None` when disabled.
    pub fn timeout(&self) -> Option<f64> {
        self.timeout
    }
}
