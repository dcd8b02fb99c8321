//! Serde configuration of the executive: the `[rt]` table ([`RtConfig`]) and the `[io]`
//! table ([`IoConfig`]), both `deny_unknown_fields`, ready to be embedded in a scenario
//! file.
//!
//! ```toml
//! [rt]
//! period = 0.0005          # s, ≥ 50 µs when paced in real time
//! duration = 10.0          # s; omit to run until stopped
//! pacing = "realtime"      # or "fast" (as fast as possible, e.g. lockstep SIL)
//! overrun = "skip"         # or "catch-up", "stop"
//! spin_us = 0              # final busy-spin before each deadline
//! mlock = true
//! priority = 80            # SCHED_FIFO; omit for the normal scheduler
//! cpu = 1                  # pin the loop thread; omit to leave it free
//! cpu_dma_latency = true   # hold /dev/cpu_dma_latency at 0 µs during the run
//! record = { path = "run.csv", decimation = 1 }
//!
//! [io]
//! backend = "udp"          # or "loopback", "serial", "comedi"
//! bind = "127.0.0.1:5600"
//! peer = "127.0.0.1:5601"
//! device = "/dev/ttyACM0"  # serial backend (comedi: "/dev/comedi0")
//! baud = 115200            # serial backend
//! bits = 12
//! volts = [-10.0, 10.0]
//! outputs = [ { signal = "theta1", range = [0.0, 4.71] } ]
//! inputs  = [ { signal = "u1", range = [-1.0, 1.0] } ]
//! # comedi backend: each channel also says where it is on the board, e.g.
//! # { signal = "u1", range = [-1.0, 1.0], comedi = { subdevice = 0, channel = 0, range = 0, aref = "diff" } }
//! # and a channel on another board than io.device names its device:
//! # { signal = "xp", range = [0.0, 0.2], comedi = { device = "/dev/comedi1", subdevice = 1, channel = 0 } }
//! watchdog = 0.05          # s; 0 disables
//! lockstep = false
//! lockstep_timeout = 1.0   # s
//! on_lockstep_timeout = "hold"   # or "stop"
//! lockstep_resend = 0.05   # s; re-send an unanswered sensor frame; 0 disables
//! ```

use std::net::SocketAddr;
use std::path::PathBuf;

use serde::Deserialize;
use thiserror::Error;

use crate::board::{BoardError, IoBoard};
use crate::channel::{ChannelSpec, DEFAULT_BITS, DEFAULT_VOLTS};
use crate::loopback::{DEFAULT_LOOPBACK_CAPACITY, LoopbackPeer, loopback_pair};
use crate::recorder::RecorderConfig;
use crate::sched::RtSetup;
use crate::serial::{BAUD_RATES, SerialBoard, bits_per_period, needed_baud};
use crate::udp::UdpBoard;

/// Shortest real-time period \[s\] (50 µs).
pub const MIN_REALTIME_PERIOD: f64 = 50e-6;

/// How the loop is paced.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pacing {
    /// Absolute deadlines on the monotonic clock, one period apart.
    #[default]
    Realtime,
    /// No waiting: steps back to back (software-in-the-loop, lockstep, tests).
    Fast,
}

/// What to do when a period's work ends after the next deadline (real-time pacing).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OverrunPolicy {
    /// Drop the missed periods: the deadline grid stays locked to wall time, the skipped
    /// periods are counted and not computed (simulated time falls behind wall time by
    /// `periods_skipped × period`). A period whose work ends in
    /// `(t0 + (n + k)·T, t0 + (n + k + 1)·T]` (`n` its index) skips exactly `k` periods;
    /// the next one runs at its deadline `t0 + (n + k + 1)·T`.
    #[default]
    Skip,
    /// Run the missed steps back to back, without sleeping, until the loop is on time
    /// again; every period still ending after its next deadline counts as an overrun.
    CatchUp,
    /// End the run with [`crate::StopReason::Overrun`].
    Stop,
}

/// What to do when the controller's lockstep reply does not come within the timeout.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LockstepTimeoutPolicy {
    /// Count the timeout and step with the held (last) inputs; the watchdog still applies.
    #[default]
    Hold,
    /// End the run with [`crate::StopReason::LockstepTimeout`].
    Stop,
}

/// I/O backend.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// In-process rings; the controller end is returned by [`open_board`].
    #[default]
    Loopback,
    /// UDP datagrams on `bind`, to and from `peer`.
    Udp,
    /// COBS-framed frames on the serial port `device` at `baud` (a microcontroller I/O
    /// board).
    Serial,
    /// A Comedi DAQ board at `device` (e.g. `/dev/comedi0`), each channel placed by its
    /// `comedi` key ([`crate::comedi`]); needs a build with the cargo feature `comedi`.
    Comedi,
}

/// The `[rt]` table: pacing, duration, real-time setup, recording.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RtConfig {
    /// Period \[s\]; must equal the plant's fixed step for sim time to track wall time.
    #[serde(default = "default_period")]
    pub period: f64,
    /// Run length \[s\] (rounded to whole periods); `None` runs until stopped.
    #[serde(default)]
    pub duration: Option<f64>,
    /// Real-time or as fast as possible.
    #[serde(default)]
    pub pacing: Pacing,
    /// Overrun policy.
    #[serde(default)]
    pub overrun: OverrunPolicy,
    /// Busy-spin before each deadline \[µs\] (0 = sleep only).
    #[serde(default)]
    pub spin_us: u32,
    /// `mlockall` (real-time pacing only).
    #[serde(default)]
    pub mlock: bool,
    /// `SCHED_FIFO` priority (real-time pacing only).
    #[serde(default)]
    pub priority: Option<i32>,
    /// CPU to pin the loop thread to (real-time pacing only).
    #[serde(default)]
    pub cpu: Option<usize>,
    /// Hold `/dev/cpu_dma_latency` at 0 µs while the loop runs (real-time pacing only; no
    /// deep CPU idle states, like `cyclictest`); when not permitted, one warning.
    #[serde(default = "default_true")]
    pub cpu_dma_latency: bool,
    /// CSV recording; `None` records nothing.
    #[serde(default)]
    pub record: Option<RecorderConfig>,
}

fn default_period() -> f64 {
    1e-3
}
fn default_true() -> bool {
    true
}

impl Default for RtConfig {
    fn default() -> Self {
        Self {
            period: default_period(),
            duration: None,
            pacing: Pacing::Realtime,
            overrun: OverrunPolicy::Skip,
            spin_us: 0,
            mlock: false,
            priority: None,
            cpu: None,
            cpu_dma_latency: true,
            record: None,
        }
    }
}

impl RtConfig {
    /// The real-time setup part.
    pub fn setup(&self) -> RtSetup {
        RtSetup {
            mlock: self.mlock,
            priority: self.priority,
            cpu: self.cpu,
            cpu_dma_latency: self.cpu_dma_latency,
        }
    }
}

/// The `[io]` table: board backend, converter and channel maps, watchdog, lockstep.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IoConfig {
    /// Backend.
    #[serde(default)]
    pub backend: Backend,
    /// Local UDP address of the target.
    #[serde(default = "default_bind")]
    pub bind: SocketAddr,
    /// UDP address of the controller.
    #[serde(default = "default_peer")]
    pub peer: SocketAddr,
    /// Serial port of the serial backend, or the Comedi device of the comedi backend.
    #[serde(default = "default_device")]
    pub device: PathBuf,
    /// Baud rate of the serial backend \[bit/s\], one of [`BAUD_RATES`].
    #[serde(default = "default_baud")]
    pub baud: u32,
    /// Converter resolution \[bits\], 1..=24.
    #[serde(default = "default_bits")]
    pub bits: u32,
    /// Board voltage range \[V\].
    #[serde(default = "default_volts")]
    pub volts: [f64; 2],
    /// Analog outputs (target → controller: sensor signals), in channel order.
    #[serde(default)]
    pub outputs: Vec<ChannelSpec>,
    /// Analog inputs (controller → target: command signals), in channel order.
    #[serde(default)]
    pub inputs: Vec<ChannelSpec>,
    /// Command watchdog timeout \[s\]; 0 disables it.
    #[serde(default = "default_watchdog")]
    pub watchdog: f64,
    /// Wait for the controller's reply to sensor frame k before step k+1.
    #[serde(default)]
    pub lockstep: bool,
    /// Longest lockstep wait \[s\].
    #[serde(default = "default_lockstep_timeout")]
    pub lockstep_timeout: f64,
    /// What a lockstep timeout does.
    #[serde(default)]
    pub on_lockstep_timeout: LockstepTimeoutPolicy,
    /// While waiting for a lockstep reply, re-send the unanswered sensor frame every this
    /// many seconds (a lost datagram, or a controller that started late, then does not
    /// stall the loop); 0 disables re-sending.
    #[serde(default = "default_lockstep_resend")]
    pub lockstep_resend: f64,
    /// Loopback ring capacity \[frames\].
    #[serde(default = "default_loopback_capacity")]
    pub loopback_capacity: usize,
}

fn default_bind() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 5600))
}
fn default_peer() -> SocketAddr {
    SocketAddr::from(([127, 0, 0, 1], 5601))
}
fn default_device() -> PathBuf {
    PathBuf::from("/dev/ttyACM0")
}
fn default_baud() -> u32 {
    115_200
}
fn default_bits() -> u32 {
    DEFAULT_BITS
}
fn default_volts() -> [f64; 2] {
    DEFAULT_VOLTS
}
fn default_watchdog() -> f64 {
    0.05
}
fn default_lockstep_timeout() -> f64 {
    1.0
}
fn default_lockstep_resend() -> f64 {
    0.05
}
fn default_loopback_capacity() -> usize {
    DEFAULT_LOOPBACK_CAPACITY
}

impl Default for IoConfig {
    fn default() -> Self {
        Self {
            backend: Backend::Loopback,
            bind: default_bind(),
            peer: default_peer(),
            device: default_device(),
            baud: default_baud(),
            bits: DEFAULT_BITS,
            volts: DEFAULT_VOLTS,
            outputs: Vec::new(),
            inputs: Vec::new(),
            watchdog: default_watchdog(),
            lockstep: false,
            lockstep_timeout: default_lockstep_timeout(),
            on_lockstep_timeout: LockstepTimeoutPolicy::Hold,
            lockstep_resend: default_lockstep_resend(),
            loopback_capacity: DEFAULT_LOOPBACK_CAPACITY,
        }
    }
}

/// Both tables, as `[rt]` and `[io]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutiveConfig {
    /// `[rt]`.
    #[serde(default)]
    pub rt: RtConfig,
    /// `[io]`.
    #[serde(default)]
    pub io: IoConfig,
}

/// A configuration value that is out of range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{key} = {value} is not allowed; {allowed}")]
#[non_exhaustive]
pub struct ConfigError {
    /// The key, e.g. "rt.period" or "io.outputs[0].comedi".
    pub key: String,
    /// The bad value.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

fn bad(key: &'static str, value: impl ToString, allowed: impl Into<String>) -> ConfigError {
    ConfigError {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

impl ExecutiveConfig {
    /// Checks every numeric value (channel names are checked against the plant later).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let rt = &self.rt;
        if !(rt.period.is_finite() && rt.period > 0.0) {
            return Err(bad("rt.period", rt.period, "use a positive number of seconds"));
        }
        if rt.pacing == Pacing::Realtime && rt.period < MIN_REALTIME_PERIOD {
            return Err(bad(
                "rt.period",
                rt.period,
                "real-time pacing needs at least 50e-6 s (50 µs); use pacing = \"fast\" for shorter steps",
            ));
        }
        if let Some(d) = rt.duration.filter(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(bad(
                "rt.duration",
                d,
                "use a positive number of seconds, or omit it to run until stopped",
            ));
        }
        if f64::from(rt.spin_us) * 1e-6 >= rt.period {
            return Err(bad(
                "rt.spin_us",
                rt.spin_us,
                "the busy-spin must be shorter than the period",
            ));
        }
        let io = &self.io;
        if !(io.watchdog.is_finite() && io.watchdog >= 0.0) {
            return Err(bad(
                "io.watchdog",
                io.watchdog,
                "use a timeout ≥ 0 s (0 disables the watchdog)",
            ));
        }
        if !(io.lockstep_timeout.is_finite() && io.lockstep_timeout > 0.0) {
            return Err(bad(
                "io.lockstep_timeout",
                io.lockstep_timeout,
                "use a positive number of seconds",
            ));
        }
        if !(io.lockstep_resend.is_finite() && io.lockstep_resend >= 0.0) {
            return Err(bad(
                "io.lockstep_resend",
                io.lockstep_resend,
                "use a period ≥ 0 s (0 disables re-sending)",
            ));
        }
        if io.loopback_capacity == 0 {
            return Err(bad("io.loopback_capacity", 0, "use at least 1 frame"));
        }
        crate::comedi::validate_places(io)?;
        if io.backend == Backend::Serial {
            if !BAUD_RATES.contains(&io.baud) {
                return Err(bad("io.baud", io.baud, format!("use one of {BAUD_RATES:?}")));
            }
            let (o, i) = (io.outputs.len(), io.inputs.len());
            let need = needed_baud(o, i, rt.period);
            if u64::from(io.baud) < need {
                let next = BAUD_RATES.iter().find(|b| u64::from(**b) >= need);
                return Err(bad(
                    "io.baud",
                    io.baud,
                    format!(
                        "a {o}-channel sensor frame and a {i}-channel command frame take {} bits on the line (10 bits per byte, CRC, COBS, delimiters), so a period of {} s needs at least {need} baud{}",
                        bits_per_period(o, i),
                        rt.period,
                        match next {
                            Some(b) => format!(" (baud = {b})"),
                            None => format!(
                                "; more than the fastest rate {}: lengthen rt.period or use fewer channels",
                                BAUD_RATES[BAUD_RATES.len() - 1]
                            ),
                        }
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Opens the board `io` describes: a UDP, serial or Comedi board, or a loopback board plus
/// its controller end. A Comedi board is checked against the device
/// ([`crate::comedi::resolve`]); a build without the cargo feature `comedi` refuses it.
pub fn open_board(io: &IoConfig) -> Result<(Box<dyn IoBoard>, Option<LoopbackPeer>), BoardError> {
    match io.backend {
        Backend::Udp => Ok((
            Box::new(UdpBoard::open(
                io.bind,
                io.peer,
                io.outputs.len(),
                io.inputs.len(),
                io.volts,
            )?),
            None,
        )),
        Backend::Serial => Ok((
            Box::new(SerialBoard::open(
                &io.device,
                io.baud,
                io.outputs.len(),
                io.inputs.len(),
                io.volts,
            )?),
            None,
        )),
        Backend::Comedi => Ok((crate::comedi::open(io)?, None)),
        Backend::Loopback => {
            let (b, p) = loopback_pair(io.outputs.len(), io.inputs.len(), io.volts, io.loopback_capacity)?;
            Ok((Box::new(b), Some(p)))
        }
    }
}
