//! Command watchdog: when no valid command frame has arrived for `timeout`, the plant gets
//! its safe inputs; control returns with the next valid frame.
//!
//! Boundary convention: with the last valid frame (or the start) at `t0`, the watchdog is
//! tripped in a period at time `now` without a valid frame exactly when
//! `now − t0 ≥ timeout` — "no valid command for `timeout`" includes the instant the
//! timeout is reached. Times are integer nanoseconds on any monotonic time base, so the
//! boundary is exact. The executive feeds it wall-clock time when paced in real time and
//! the period count × period when running as fast as possible: with period `h` and a frame
//! accepted in period `j`, periods `j + 1 … j + n − 1` hold the last command and period
//! `j + n` is the first on safe inputs, `n = ⌈timeout / h⌉`.

/// Watchdog state and counters.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Watchdog {
    timeout_ns: Option<u64>,
    last_valid_ns: u64,
    tripped: bool,
    trips: u64,
    recoveries: u64,
}

impl Watchdog {
    /// A watchdog that trips `timeout_ns` after `start_ns` unless fed; `None` disables it.
    pub fn new(timeout_ns: Option<u64>, start_ns: u64) -> Self {
        Self {
            timeout_ns,
            last_valid_ns: start_ns,
            tripped: false,
            trips: 0,
            recoveries: 0,
        }
    }

    /// Restarts the timer at `start_ns` without clearing the counters.
    pub fn rearm(&mut self, start_ns: u64) {
        self.last_valid_ns = start_ns;
    }

    /// One period at time `now_ns`; `frame_arrived` tells whether a valid command frame was
    /// accepted in this period. Returns `true` while tripped (use the safe inputs).
    pub fn update(&mut self, now_ns: u64, frame_arrived: bool) -> bool {
        if frame_arrived {
            self.last_valid_ns = now_ns;
            if self.tripped {
                self.tripped = false;
                self.recoveries += 1;
            }
            return false;
        }
        let expired = self
            .timeout_ns
            .is_some_and(|t| now_ns.saturating_sub(self.last_valid_ns) >= t);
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

    /// The timeout \[ns\], `None` when disabled.
    pub fn timeout_ns(&self) -> Option<u64> {
        self.timeout_ns
    }
}
