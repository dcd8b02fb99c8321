//! Best-effort real-time setup of the calling thread: `mlockall`, `SCHED_FIFO`, CPU
//! pinning. Each step is used when permitted; when not, exactly one `tracing::warn!` says
//! which step failed and why, and the run goes on without it.
//!
//! [`RtGuard`] restores the thread's scheduling policy and CPU affinity when dropped
//! (`mlockall` stays in force for the process: it is harmless and undoing it could fault
//! pages in another real-time thread).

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
        )
    }
}

/// Restores the calling thread's scheduling and affinity on drop.
pub struct RtGuard {
    applied: RtApplied,
    prev_sched: Option<(libc::c_int, libc::sched_param)>,
    prev_affinity: Option<libc::cpu_set_t>,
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

/// Applies `setup` to the calling thread, best effort.
pub fn apply_realtime(setup: &RtSetup) -> RtGuard {
    let mut g = RtGuard {
        applied: RtApplied::default(),
        prev_sched: None,
        prev_affinity: None,
    };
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
        }
    }
}
