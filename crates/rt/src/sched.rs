//! Best-effort real-time setup of the calling thread: `mlockall`, `SCHED_FIFO`, CPU
//! pinning, a 1 ns timer slack and a zero `/dev/cpu_dma_latency` request. Each step is
//! used when permitted; when not, one `tracing::warn!` says which step failed and why
//! (once per process for `/dev/cpu_dma_latency`), and the run goes on without it.
//!
//! [`RtGuard`] restores the thread's scheduling policy, CPU affinity and timer slack and
//! closes `/dev/cpu_dma_latency` (which ends the request) when dropped (`mlockall` stays
//! in force for the process: it is harmless and undoing it could fault pages in another
//! real-time thread).
//!
//! Why the last two: a thread sleeping in `clock_nanosleep` is woken late by the timer
//! slack (50 µs by default for normal threads) and by the CPU's exit from an idle state.
//! Writing `0i32` to `/dev/cpu_dma_latency` and keeping the file open asks the kernel's PM
//! QoS to keep every CPU out of deep idle states while the run lasts — exactly what
//! `cyclictest` does, and the reason an empty loop measured by it wakes earlier than one
//! that does not. On a virtual machine it also keeps the vCPU polling instead of halting
//! into the hypervisor.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Deserialize;

/// What to ask of the operating system (the `[rt]` keys `mlock`, `priority`, `cpu`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RtSetup {
    /// Lock all current and future pages in memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`).
    #[serde(default)]
    pub mlock: bool,
    /// `SCHED_FIFO` priority (1..=99) of the loop thread; `None` keeps the normal policy.
    #[serde(default)]
    pub priority: Option<i32>,
    /// Pin the loop thread to this CPU; `None` leaves it free.
    #[serde(default)]
    pub cpu: Option<usize>,
    /// Hold `/dev/cpu_dma_latency` at 0 µs for the run (no deep idle states).
    #[serde(default)]
    pub cpu_dma_latency: bool,
}

/// What was actually applied.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RtApplied {
    /// `mlockall` succeeded.
    pub mlocked: bool,
    /// `SCHED_FIFO` priority in force.
    pub fifo_priority: Option<i32>,
    /// CPU the thread is pinned to.
    pub cpu: Option<usize>,
    /// `/dev/cpu_dma_latency` is held at 0 µs.
    pub dma_latency_zero: bool,
    /// The thread's timer slack \[ns\] during the run (`None`: not changed).
    pub timer_slack_ns: Option<u64>,
}

impl std::fmt::Display for RtApplied {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "mlockall {}, scheduling {}, cpu {}",
            if self.mlocked { "on" } else { "off" },
            match self.fifo_priority {
                Some(p) => format!("SCHED_FIFO {p}"),
                None => "normal".into(),
            },
            match self.cpu {
                Some(c) => c.to_string(),
                None => "any".into(),
            }
        )?;
        if let Some(ns) = self.timer_slack_ns {
            write!(f, ", timer slack {ns} ns")?;
        }
        write!(
            f,
            ", cpu_dma_latency {}",
            if self.dma_latency_zero {
                "0 µs"
            } else {
                "not held"
            }
        )
    }
}

/// Restores the calling thread's scheduling and affinity on drop.
pub struct RtGuard {
    applied: RtApplied,
    prev_sched: Option<(libc::c_int, libc::sched_param)>,
    prev_affinity: Option<libc::cpu_set_t>,
    prev_slack: Option<libc::c_ulong>,
    dma_latency: Option<std::fs::File>,
}

impl RtGuard {
    /// What was applied.
    pub fn applied(&self) -> RtApplied {
        self.applied
    }
}

fn os_err() -> std::io::Error {
    std::io::Error::last_os_error()
}

/// Limits glibc's `malloc` to its main arena (`mallopt(M_ARENA_MAX, 1)`); returns whether
/// it is in force. Call it first thing in `main`, before any other thread exists (a thread
/// that has allocated keeps the arena it has).
///
/// Why: by default glibc gives each thread that allocates an arena of its own (up to 8 per
/// core) and returns little of a thread arena's freed memory. In a target that runs for
/// hours with `mlockall` (every page resident) and API threads whose allocations come and
/// go (WebSocket frames, HTTP bodies), the thread arenas' footprint creeps up as their
/// free memory fragments: the soak test (`scripts/soak.sh`) measured +1.8 MiB of RSS in
/// 3 minutes of fast reconnecting subscribers with ~9.4 MB in use throughout (heaptrack),
/// and +0.36 MiB with one arena. The real-time loop allocates nothing, so the one arena's
/// lock is never taken on the real-time path.
pub fn single_malloc_arena() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only sets a malloc tunable; M_ARENA_MAX takes any positive value.
        unsafe { libc::mallopt(libc::M_ARENA_MAX, 1) == 1 }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

/// Applies `setup` to the calling thread, best effort.
pub fn apply_realtime(setup: &RtSetup) -> RtGuard {
    let mut g = RtGuard {
        applied: RtApplied::default(),
        prev_sched: None,
        prev_affinity: None,
        prev_slack: None,
        dma_latency: None,
    };
    // SAFETY: plain prctl calls on the calling thread; PR_GET_TIMERSLACK returns the value.
    unsafe {
        let old = libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0);
        if old >= 0 && libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) == 0 {
            g.prev_slack = Some(old as libc::c_ulong);
            g.applied.timer_slack_ns = Some(1);
        } else {
            tracing::warn!(
                "real-time setup: prctl(PR_SET_TIMERSLACK, 1) failed ({})",
                os_err()
            );
        }
    }
    if setup.cpu_dma_latency {
        g.dma_latency = hold_dma_latency_zero();
        g.applied.dma_latency_zero = g.dma_latency.is_some();
    }
    if setup.mlock {
        // SAFETY: plain syscall.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
            g.applied.mlocked = true;
        } else {
            tracing::warn!(
                "real-time setup: mlockall(MCL_CURRENT|MCL_FUTURE) not permitted ({}); pages may fault during the run (needs CAP_IPC_LOCK or a higher RLIMIT_MEMLOCK)",
                os_err()
            );
        }
    }
    if let Some(prio) = setup.priority {
        // SAFETY: plain syscalls on the calling thread with valid out-pointers.
        unsafe {
            let (lo, hi) = (
                libc::sched_get_priority_min(libc::SCHED_FIFO),
                libc::sched_get_priority_max(libc::SCHED_FIFO),
            );
            if prio < lo || prio > hi {
                tracing::warn!(
                    "real-time setup: SCHED_FIFO priority {prio} out of range {lo}..={hi}; keeping the normal scheduler"
                );
            } else {
                let me = libc::pthread_self();
                let mut pol = 0;
                let mut old: libc::sched_param = std::mem::zeroed();
                let have_old = libc::pthread_getschedparam(me, &mut pol, &mut old) == 0;
                let mut p: libc::sched_param = std::mem::zeroed();
                p.sched_priority = prio;
                let r = libc::pthread_setschedparam(me, libc::SCHED_FIFO, &p);
                if r == 0 {
                    g.applied.fifo_priority = Some(prio);
                    if have_old {
                        g.prev_sched = Some((pol, old));
                    }
                } else {
                    tracing::warn!(
                        "real-time setup: SCHED_FIFO priority {prio} not permitted ({}); running under the normal scheduler (needs CAP_SYS_NICE or an rtprio limit)",
                        std::io::Error::from_raw_os_error(r)
                    );
                }
            }
        }
    }
    if let Some(cpu) = setup.cpu {
        // SAFETY: cpu_set_t is plain data; CPU_SET bounds are checked below.
        unsafe {
            let mut old: libc::cpu_set_t = std::mem::zeroed();
            let have_old = libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut old) == 0;
            let ncpu = libc::sysconf(libc::_SC_NPROCESSORS_ONLN).max(1) as usize;
            if cpu >= ncpu || cpu >= libc::CPU_SETSIZE as usize {
                tracing::warn!(
                    "real-time setup: cannot pin to CPU {cpu}: this machine has CPUs 0..={}; thread left unpinned",
                    ncpu - 1
                );
            } else {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut set);
                if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
                    g.applied.cpu = Some(cpu);
                    if have_old {
                        g.prev_affinity = Some(old);
                    }
                } else {
                    tracing::warn!(
                        "real-time setup: pinning to CPU {cpu} not permitted ({}); thread left unpinned",
                        os_err()
                    );
                }
            }
        }
    }
    g
}

impl Drop for RtGuard {
    fn drop(&mut self) {
        // SAFETY: restoring values read earlier from the same thread.
        unsafe {
            if let Some((pol, p)) = self.prev_sched.take() {
                libc::pthread_setschedparam(libc::pthread_self(), pol, &p);
            }
            if let Some(set) = self.prev_affinity.take() {
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
            }
            if let Some(slack) = self.prev_slack.take() {
                libc::prctl(libc::PR_SET_TIMERSLACK, slack, 0, 0, 0);
            }
        }
        // Closing the file ends the PM QoS request.
        drop(self.dma_latency.take());
    }
}

/// The PM QoS device: while a process keeps it open after writing a latency bound, no CPU
/// enters an idle state whose exit latency exceeds it.
pub const CPU_DMA_LATENCY: &str = "/dev/cpu_dma_latency";

static DMA_WARNED: AtomicBool = AtomicBool::new(false);

/// Opens [`CPU_DMA_LATENCY`] and writes `0i32` (native endian, as the kernel expects);
/// the request lasts while the returned file is open. `None`, with one warning per
/// process, when not permitted (needs root or write access to the device).
pub fn hold_dma_latency_zero() -> Option<std::fs::File> {
    let r = std::fs::OpenOptions::new()
        .write(true)
        .open(CPU_DMA_LATENCY)
        .and_then(|mut f| f.write_all(&0i32.to_ne_bytes()).map(|()| f));
    match r {
        Ok(f) => Some(f),
        Err(e) => {
            if !DMA_WARNED.swap(true, Ordering::Relaxed) {
                tracing::warn!(
                    "real-time setup: cannot hold {CPU_DMA_LATENCY} at 0 µs ({e}); CPUs may enter deep idle states and wake the loop later (needs root or write access to the device; set rt.cpu_dma_latency = false to silence this)"
                );
            }
            None
        }
    }
}
