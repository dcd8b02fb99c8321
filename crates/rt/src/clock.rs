//! The monotonic clock and absolute-deadline sleeping, behind the [`Clock`] trait so the
//! executive's bookkeeping can be tested exactly on a [`FakeClock`].
//!
//! Deadlines are absolute `CLOCK_MONOTONIC` times in nanoseconds; sleeping uses
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, …)` so that lateness never accumulates,
//! optionally ending with a busy-spin of `spin_ns` to shave off the wake-up latency.
//!
//! The executive is generic over its clock (`Executive<P, B, C = MonotonicClock>`), so the
//! real path is static dispatch on a zero-sized type: no cost over calling the functions
//! directly.

use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Nanoseconds per second.
pub const NS_PER_S: u64 = 1_000_000_000;

/// The executive's time source: a monotonic nanosecond clock and an absolute sleep.
pub trait Clock {
    /// The current time \[ns\] on this clock's monotonic time base.
    fn now_ns(&self) -> u64;
    /// Sleeps until `deadline_ns` (returns at once if it has passed), the last `spin_ns`
    /// busy-waiting, and returns the time of waking — read immediately after the sleep
    /// returned, with no other work in between, so `wake − deadline` is the wake-up
    /// lateness.
    fn sleep_until(&mut self, deadline_ns: u64, spin_ns: u64) -> u64;
}

/// The real clock: `CLOCK_MONOTONIC` and `clock_nanosleep(TIMER_ABSTIME)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    #[inline]
    fn now_ns(&self) -> u64 {
        now_ns()
    }
    #[inline]
    fn sleep_until(&mut self, deadline_ns: u64, spin_ns: u64) -> u64 {
        sleep_until(deadline_ns, spin_ns)
    }
}

/// A clock for tests: time moves only when told ([`FakeClock::advance`], typically from a
/// test plant's step to model its execution time) or when the executive sleeps to a
/// deadline in the future (it then jumps to the deadline plus the configured wake-up
/// lateness). Clones share the same time and log. Every `sleep_until` deadline is logged
/// ([`FakeClock::deadlines`]); the log allocates, which is fine for a test double.
#[derive(Debug, Clone, Default)]
pub struct FakeClock {
    now: Arc<AtomicU64>,
    wake_late: Arc<AtomicU64>,
    log: Arc<Mutex<Vec<u64>>>,
}

impl FakeClock {
    /// A fake clock at time `start_ns`.
    pub fn new(start_ns: u64) -> Self {
        let c = Self::default();
        c.now.store(start_ns, Ordering::Relaxed);
        c
    }
    /// Moves time forward by `ns`.
    pub fn advance(&self, ns: u64) {
        self.now.fetch_add(ns, Ordering::Relaxed);
    }
    /// Sets the lateness of every later wake-up from a sleep to a future deadline \[ns\].
    pub fn set_wake_lateness(&self, ns: u64) {
        self.wake_late.store(ns, Ordering::Relaxed);
    }
    /// The deadlines passed to `sleep_until` so far, in order.
    pub fn deadlines(&self) -> Vec<u64> {
        self.log.lock().map(|l| l.clone()).unwrap_or_default()
    }
}

impl Clock for FakeClock {
    fn now_ns(&self) -> u64 {
        self.now.load(Ordering::Relaxed)
    }
    fn sleep_until(&mut self, deadline_ns: u64, _spin_ns: u64) -> u64 {
        if let Ok(mut l) = self.log.lock() {
            l.push(deadline_ns);
        }
        let now = self.now_ns();
        if deadline_ns > now {
            let wake = deadline_ns + self.wake_late.load(Ordering::Relaxed);
            self.now.store(wake, Ordering::Relaxed);
            wake
        } else {
            now
        }
    }
}

/// The current `CLOCK_MONOTONIC` time \[ns\].
#[inline]
pub fn now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * NS_PER_S + ts.tv_nsec as u64
}

/// Sleeps until the absolute monotonic time `deadline_ns` and returns the time of waking
/// (read right after `clock_nanosleep` returns). If `spin_ns > 0`, sleeps until
/// `deadline_ns − spin_ns` and busy-waits the rest; the returned time is then the first
/// reading at or after the deadline. Returns at once if the deadline has passed.
/// Interrupted sleeps (EINTR) are resumed.
#[inline]
pub fn sleep_until(deadline_ns: u64, spin_ns: u64) -> u64 {
    let wake = deadline_ns.saturating_sub(spin_ns);
    let ts = libc::timespec {
        tv_sec: (wake / NS_PER_S) as libc::time_t,
        tv_nsec: (wake % NS_PER_S) as libc::c_long,
    };
    loop {
        // SAFETY: valid timespec; TIMER_ABSTIME ignores the remainder pointer.
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR {
            break;
        }
    }
    let mut t = now_ns();
    if spin_ns > 0 {
        while t < deadline_ns {
            std::hint::spin_loop();
            t = now_ns();
        }
    }
    t
}

/// Converts seconds to nanoseconds (rounded; negative → 0).
pub fn secs_to_ns(s: f64) -> u64 {
    if s.is_finite() && s > 0.0 {
        (s * NS_PER_S as f64).round() as u64
    } else {
        0
    }
}

/// The real clock, also keeping every wake-up lateness (`wake − deadline` of each
/// `sleep_until`, in ns, saturated at `u32::MAX`) in a buffer allocated up front: the
/// samples of a run for exact statistics (e.g. a p99 to compare with `cyclictest`). Once
/// `capacity` samples are stored, further ones are only counted. No allocation, no lock.
#[derive(Debug, Clone, Default)]
pub struct LatencyLog {
    samples: Vec<u32>,
    lost: u64,
}

impl LatencyLog {
    /// A log with room for `capacity` samples.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            samples: Vec::with_capacity(capacity),
            lost: 0,
        }
    }
    /// The stored samples \[ns\], in order.
    pub fn samples(&self) -> &[u32] {
        &self.samples
    }
    /// Samples not stored because the buffer was full.
    pub fn lost(&self) -> u64 {
        self.lost
    }
}

impl Clock for LatencyLog {
    #[inline]
    fn now_ns(&self) -> u64 {
        now_ns()
    }
    #[inline]
    fn sleep_until(&mut self, deadline_ns: u64, spin_ns: u64) -> u64 {
        let t = sleep_until(deadline_ns, spin_ns);
        let late = u32::try_from(t.saturating_sub(deadline_ns)).unwrap_or(u32::MAX);
        if self.samples.len() < self.samples.capacity() {
            self.samples.push(late);
        } else {
            self.lost += 1;
        }
        t
    }
}
