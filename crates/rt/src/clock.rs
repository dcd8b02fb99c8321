//! The monotonic clock and absolute-deadline sleeping.
//!
//! Deadlines are absolute `CLOCK_MONOTONIC` times in nanoseconds; sleeping uses
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, …)` so that lateness never accumulates,
//! optionally ending with a busy-spin of `spin_ns` to shave off the wake-up latency.

/// Nanoseconds per second.
pub const NS_PER_S: u64 = 1_000_000_000;

/// The current `CLOCK_MONOTONIC` time \[ns\].
pub fn now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * NS_PER_S + ts.tv_nsec as u64
}

/// Sleeps until the absolute monotonic time `deadline_ns`. If `spin_ns > 0`, sleeps until
/// `deadline_ns − spin_ns` and busy-waits the rest. Returns at once if the deadline has
/// passed. Interrupted sleeps (EINTR) are resumed.
pub fn sleep_until(deadline_ns: u64, spin_ns: u64) {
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
    if spin_ns > 0 {
        while now_ns() < deadline_ns {
            std::hint::spin_loop();
        }
    }
}

/// Converts seconds to nanoseconds (rounded; negative → 0).
pub fn secs_to_ns(s: f64) -> u64 {
    if s.is_finite() && s > 0.0 {
        (s * NS_PER_S as f64).round() as u64
    } else {
        0
    }
}
