//! Live status readable from any thread without locks: a set of atomics the loop stores
//! into once per period (`Relaxed`; each field is individually consistent, fields may be
//! one period apart from each other).

use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, Ordering::Relaxed};

use serde::Serialize;

use crate::board::LinkCounters;
use crate::protocol::{RejectCounts, RejectReason};
use crate::stats::{HIST_BINS, LatencyHistogram};

/// Bins of the published lateness histogram: underflow, the regular bins, overflow.
pub const STATUS_HIST_BINS: usize = HIST_BINS + 2;

/// Life cycle of an executive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunState {
    /// Configured, not running.
    Configured,
    /// The loop is running.
    Running,
    /// The loop is running with the plant frozen after a fault.
    Frozen,
    /// The run ended.
    Finished,
}

impl RunState {
    fn code(self) -> u8 {
        self as u8
    }
    fn from_code(c: u8) -> Self {
        match c {
            1 => Self::Running,
            2 => Self::Frozen,
            3 => Self::Finished,
            _ => Self::Configured,
        }
    }
}

/// The atomics. Share it as `Arc<LiveStatus>` (see [`crate::Executive::status`]).
#[derive(Debug, Default)]
pub struct LiveStatus {
    state: AtomicU8,
    sim_time: AtomicU64,
    periods_elapsed: AtomicU64,
    steps_done: AtomicU64,
    periods_skipped: AtomicU64,
    overruns: AtomicU64,
    tet_last_ns: AtomicU64,
    tet_max_ns: AtomicU64,
    late_last_ns: AtomicU64,
    late_max_ns: AtomicU64,
    watchdog_tripped: AtomicBool,
    watchdog_trips: AtomicU64,
    plant_frozen: AtomicBool,
    lockstep_timeouts: AtomicU64,
    rows_pushed: AtomicU64,
    rows_dropped: AtomicU64,
    rx_frames: AtomicU64,
    rx_accepted: AtomicU64,
    rejected: [AtomicU64; RejectReason::COUNT],
    clamped: AtomicU64,
    tx_frames: AtomicU64,
    tx_dropped: AtomicU64,
    tet_sum_ns: AtomicU64,
    tet_count: AtomicU64,
    commands_applied: AtomicU64,
    stream_pushed: AtomicU64,
    stream_dropped: AtomicU64,
    histogram: HistAtomics,
}

#[derive(Debug)]
struct HistAtomics([AtomicU64; STATUS_HIST_BINS]);

impl Default for HistAtomics {
    fn default() -> Self {
        Self(std::array::from_fn(|_| AtomicU64::new(0)))
    }
}

/// A plain copy of the live status.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatusSnapshot {
    /// Life-cycle state.
    pub state: RunState,
    /// Plant time \[s\].
    pub sim_time: f64,
    /// Periods elapsed.
    pub periods_elapsed: u64,
    /// Steps done.
    pub steps_done: u64,
    /// Periods skipped (overrun policy Skip).
    pub periods_skipped: u64,
    /// Overruns.
    pub overruns: u64,
    /// Last task execution time \[ns\].
    pub tet_last_ns: u64,
    /// Largest task execution time \[ns\].
    pub tet_max_ns: u64,
    /// Last wake-up lateness \[ns\].
    pub lateness_last_ns: u64,
    /// Largest wake-up lateness \[ns\].
    pub lateness_max_ns: u64,
    /// The watchdog is tripped now.
    pub watchdog_tripped: bool,
    /// Times the watchdog tripped.
    pub watchdog_trips: u64,
    /// The plant faulted and is frozen.
    pub plant_frozen: bool,
    /// Lockstep waits that timed out.
    pub lockstep_timeouts: u64,
    /// Record rows pushed.
    pub rows_pushed: u64,
    /// Record rows dropped (ring full).
    pub rows_dropped: u64,
    /// Command frames received (valid or not).
    pub rx_frames: u64,
    /// Command frames accepted.
    pub rx_accepted: u64,
    /// Command frames rejected, by reason.
    pub rejected: RejectCounts,
    /// Command volt values clamped.
    pub clamped: u64,
    /// Sensor frames sent.
    pub tx_frames: u64,
    /// Sensor frames not sent.
    pub tx_dropped: u64,
    /// Mean task execution time \[ns\].
    pub tet_mean_ns: u64,
    /// Commands applied at step boundaries (see [`crate::Executive::set_commands`]).
    pub commands_applied: u64,
    /// Live stream rows pushed.
    pub stream_pushed: u64,
    /// Live stream rows dropped (ring full).
    pub stream_dropped: u64,
}

/// Per-period values the loop publishes.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Publish {
    pub sim_time: f64,
    pub periods_elapsed: u64,
    pub steps_done: u64,
    pub periods_skipped: u64,
    pub overruns: u64,
    pub tet_last_ns: u64,
    pub tet_max_ns: u64,
    pub late_last_ns: u64,
    pub late_max_ns: u64,
    pub watchdog_tripped: bool,
    pub watchdog_trips: u64,
    pub plant_frozen: bool,
    pub lockstep_timeouts: u64,
    pub rows_pushed: u64,
    pub rows_dropped: u64,
    pub tet_sum_ns: u64,
    pub tet_count: u64,
    pub commands_applied: u64,
    pub stream_pushed: u64,
    pub stream_dropped: u64,
}

impl LiveStatus {
    /// A fresh status in state `Configured`.
    pub fn new() -> Self {
        Self::default()
    }

    pub(crate) fn set_state(&self, s: RunState) {
        self.state.store(s.code(), Relaxed);
    }

    pub(crate) fn publish(&self, p: &Publish, link: &LinkCounters) {
        self.sim_time.store(p.sim_time.to_bits(), Relaxed);
        self.periods_elapsed.store(p.periods_elapsed, Relaxed);
        self.steps_done.store(p.steps_done, Relaxed);
        self.periods_skipped.store(p.periods_skipped, Relaxed);
        self.overruns.store(p.overruns, Relaxed);
        self.tet_last_ns.store(p.tet_last_ns, Relaxed);
        self.tet_max_ns.store(p.tet_max_ns, Relaxed);
        self.late_last_ns.store(p.late_last_ns, Relaxed);
        self.late_max_ns.store(p.late_max_ns, Relaxed);
        self.watchdog_tripped.store(p.watchdog_tripped, Relaxed);
        self.watchdog_trips.store(p.watchdog_trips, Relaxed);
        self.plant_frozen.store(p.plant_frozen, Relaxed);
        self.lockstep_timeouts.store(p.lockstep_timeouts, Relaxed);
        self.rows_pushed.store(p.rows_pushed, Relaxed);
        self.rows_dropped.store(p.rows_dropped, Relaxed);
        self.rx_frames.store(link.rx_frames, Relaxed);
        self.rx_accepted.store(link.rx_accepted, Relaxed);
        for (a, v) in self.rejected.iter().zip(link.rejected.0.iter()) {
            a.store(*v, Relaxed);
        }
        self.clamped.store(link.clamped, Relaxed);
        self.tx_frames.store(link.tx_frames, Relaxed);
        self.tx_dropped.store(link.tx_dropped, Relaxed);
        self.tet_sum_ns.store(p.tet_sum_ns, Relaxed);
        self.tet_count.store(p.tet_count, Relaxed);
        self.commands_applied.store(p.commands_applied, Relaxed);
        self.stream_pushed.store(p.stream_pushed, Relaxed);
        self.stream_dropped.store(p.stream_dropped, Relaxed);
    }

    pub(crate) fn publish_histogram(&self, h: &LatencyHistogram) {
        for (a, (_, _, c)) in self.histogram.0.iter().zip(h.bins()) {
            a.store(c, Relaxed);
        }
    }

    /// Reads every field.
    pub fn snapshot(&self) -> StatusSnapshot {
        let mut rejected = RejectCounts::default();
        for (o, a) in rejected.0.iter_mut().zip(self.rejected.iter()) {
            *o = a.load(Relaxed);
        }
        StatusSnapshot {
            state: RunState::from_code(self.state.load(Relaxed)),
            sim_time: f64::from_bits(self.sim_time.load(Relaxed)),
            periods_elapsed: self.periods_elapsed.load(Relaxed),
            steps_done: self.steps_done.load(Relaxed),
            periods_skipped: self.periods_skipped.load(Relaxed),
            overruns: self.overruns.load(Relaxed),
            tet_last_ns: self.tet_last_ns.load(Relaxed),
            tet_max_ns: self.tet_max_ns.load(Relaxed),
            lateness_last_ns: self.late_last_ns.load(Relaxed),
            lateness_max_ns: self.late_max_ns.load(Relaxed),
            watchdog_tripped: self.watchdog_tripped.load(Relaxed),
            watchdog_trips: self.watchdog_trips.load(Relaxed),
            plant_frozen: self.plant_frozen.load(Relaxed),
            lockstep_timeouts: self.lockstep_timeouts.load(Relaxed),
            rows_pushed: self.rows_pushed.load(Relaxed),
            rows_dropped: self.rows_dropped.load(Relaxed),
            rx_frames: self.rx_frames.load(Relaxed),
            rx_accepted: self.rx_accepted.load(Relaxed),
            rejected,
            clamped: self.clamped.load(Relaxed),
            tx_frames: self.tx_frames.load(Relaxed),
            tx_dropped: self.tx_dropped.load(Relaxed),
            tet_mean_ns: self.tet_sum_ns.load(Relaxed) / self.tet_count.load(Relaxed).max(1),
            commands_applied: self.commands_applied.load(Relaxed),
            stream_pushed: self.stream_pushed.load(Relaxed),
            stream_dropped: self.stream_dropped.load(Relaxed),
        }
    }

    /// The wake-up lateness histogram's counts: underflow (< 1 µs), 50 log bins (10 per
    /// decade, 1 µs … 100 ms; edges from [`crate::LatencyHistogram::bins`]), overflow.
    /// Allocation-free, like [`LiveStatus::snapshot`].
    pub fn lateness_histogram(&self) -> [u64; STATUS_HIST_BINS] {
        std::array::from_fn(|i| self.histogram.0[i].load(Relaxed))
    }
}
