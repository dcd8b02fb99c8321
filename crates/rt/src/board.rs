//! The I/O board abstraction: the target's side (`IoBoard`) and the controller's side
//! (`ControllerLink`) of an analog link carried by protocol frames.

use std::time::{Duration, Instant};

use thiserror::Error;

use crate::protocol::{FrameHeader, RejectCounts};

/// A fatal board problem (construction or an unusable link). Transient problems (a
/// malformed frame, a full send buffer) are counted in [`LinkCounters`], never returned.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BoardError {
    /// An operating-system call failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done, e.g. "binding UDP socket to 127.0.0.1:5600".
        context: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A configuration value the board cannot use.
    #[error("board configuration: {0}")]
    Config(String),
}

/// Counters of one link end.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkCounters {
    /// Datagrams (or ring slots) received, valid or not.
    pub rx_frames: u64,
    /// Frames accepted (valid, newer than the last accepted one).
    pub rx_accepted: u64,
    /// Frames rejected, by reason.
    pub rejected: RejectCounts,
    /// Volt values clamped to the board range.
    pub clamped: u64,
    /// Receive errors from the OS (other than "would block").
    pub rx_errors: u64,
    /// Frames sent.
    pub tx_frames: u64,
    /// Frames that could not be sent (send buffer or ring full, OS error).
    pub tx_dropped: u64,
}

/// The target's I/O board: one sensor frame out and the newest command frame in per
/// period. Implementations must not allocate and must not block, except
/// [`IoBoard::receive_until`], which waits at most its timeout.
pub trait IoBoard: Send {
    /// Number of analog outputs (target → controller: sensor channels).
    fn output_channels(&self) -> usize;
    /// Number of analog inputs (controller → target: command channels).
    fn input_channels(&self) -> usize;
    /// Drains every pending command frame without blocking. If at least one was valid,
    /// writes the newest one's volts into `analog_in` and returns its header; otherwise
    /// `analog_in` keeps its values (zero-order hold) and `None` is returned.
    fn receive(&mut self, analog_in: &mut [f32]) -> Result<Option<FrameHeader>, BoardError>;
    /// Like [`IoBoard::receive`], but waits up to `timeout` until a command frame with
    /// sequence ≥ `min_seq` has been accepted (lockstep). Returns the newest frame accepted
    /// during the call, which has a lower sequence if the wait timed out.
    fn receive_until(
        &mut self,
        min_seq: u64,
        timeout: Duration,
        analog_in: &mut [f32],
    ) -> Result<Option<FrameHeader>, BoardError> {
        let deadline = Instant::now() + timeout;
        let mut newest = None;
        let mut spins = 0u32;
        loop {
            if let Some(h) = self.receive(analog_in)? {
                newest = Some(h);
                if h.seq >= min_seq {
                    return Ok(newest);
                }
            }
            if Instant::now() >= deadline {
                return Ok(newest);
            }
            spins += 1;
            if spins < 64 {
                std::hint::spin_loop();
            } else if spins < 256 {
                std::thread::yield_now();
            } else {
                std::thread::sleep(Duration::from_micros(20));
            }
        }
    }
    /// Sends one sensor frame (sequence, plant time, status flags, volts) without blocking.
    fn send(&mut self, seq: u64, sim_time: f64, flags: u16, analog_out: &[f32]) -> Result<(), BoardError>;
    /// The link counters.
    fn counters(&self) -> LinkCounters;
    /// The duration of the hardware exchange done since the last call \[ns\] (a DAQ
    /// board's instruction list), taken once; the executive records it in the timing
    /// report's `board I/O` line. `None` for boards without one (the default).
    fn take_exchange_ns(&mut self) -> Option<u64> {
        None
    }
    /// Puts the outputs to their safe values; the executive calls it when a run ends
    /// (duration reached, stop requested, board error). Boards whose outputs are frames
    /// have nothing to do (the default).
    fn go_safe(&mut self) -> Result<(), BoardError> {
        Ok(())
    }
    /// A channel table for the start-up banner (e.g. a DAQ board's real resolution);
    /// `None` (the default) when the configuration says it all.
    fn describe(&self) -> Option<String> {
        None
    }
}

impl<B: IoBoard + ?Sized> IoBoard for Box<B> {
    fn output_channels(&self) -> usize {
        (**self).output_channels()
    }
    fn input_channels(&self) -> usize {
        (**self).input_channels()
    }
    fn receive(&mut self, analog_in: &mut [f32]) -> Result<Option<FrameHeader>, BoardError> {
        (**self).receive(analog_in)
    }
    fn receive_until(
        &mut self,
        min_seq: u64,
        timeout: Duration,
        analog_in: &mut [f32],
    ) -> Result<Option<FrameHeader>, BoardError> {
        (**self).receive_until(min_seq, timeout, analog_in)
    }
    fn send(&mut self, seq: u64, sim_time: f64, flags: u16, analog_out: &[f32]) -> Result<(), BoardError> {
        (**self).send(seq, sim_time, flags, analog_out)
    }
    fn counters(&self) -> LinkCounters {
        (**self).counters()
    }
    fn take_exchange_ns(&mut self) -> Option<u64> {
        (**self).take_exchange_ns()
    }
    fn go_safe(&mut self) -> Result<(), BoardError> {
        (**self).go_safe()
    }
    fn describe(&self) -> Option<String> {
        (**self).describe()
    }
}

/// The controller's end of a link (tests, benchmarks, an in-process controller).
pub trait ControllerLink {
    /// The next valid sensor frame in arrival order, without blocking; its volts go to
    /// `volts`. Invalid frames are skipped and counted.
    fn recv_sensor(&mut self, volts: &mut [f32]) -> Option<FrameHeader>;
    /// Like [`ControllerLink::recv_sensor`] but waits up to `timeout`.
    fn recv_sensor_timeout(&mut self, volts: &mut [f32], timeout: Duration) -> Option<FrameHeader> {
        let deadline = Instant::now() + timeout;
        let mut spins = 0u32;
        loop {
            if let Some(h) = self.recv_sensor(volts) {
                return Some(h);
            }
            if Instant::now() >= deadline {
                return None;
            }
            spins += 1;
            if spins < 64 {
                std::hint::spin_loop();
            } else if spins < 256 {
                std::thread::yield_now();
            } else {
                std::thread::sleep(Duration::from_micros(20));
            }
        }
    }
    /// Sends a command frame; `false` if it could not be sent.
    fn send_command(&mut self, seq: u64, sim_time: f64, volts: &[f32]) -> bool;
    /// Sends arbitrary bytes as one frame (fault injection); `false` if not sent.
    fn send_raw(&mut self, bytes: &[u8]) -> bool;
    /// The counters of this end.
    fn counters(&self) -> LinkCounters;
}

/// Waits until `fd` is readable (or hung up) or `deadline` passes; `true` if readable.
pub(crate) fn wait_readable(fd: std::os::fd::RawFd, deadline: Instant) -> bool {
    let now = Instant::now();
    if now >= deadline {
        return false;
    }
    let rem = deadline - now;
    let ts = libc::timespec {
        tv_sec: rem.as_secs() as libc::time_t,
        tv_nsec: rem.subsec_nanos() as libc::c_long,
    };
    let mut pfd = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: one valid pollfd, a valid timespec, no signal mask change.
    let r = unsafe { libc::ppoll(&mut pfd, 1, &ts, std::ptr::null()) };
    r > 0
}
