//! hydrohil-rt: the real-time executive of the hydrohil hardware-in-the-loop simulator.
//!
//! It knows nothing about hydraulics: it drives any [`Plant`] through analog channel maps
//! and an [`IoBoard`] (UDP, serial line or in-process loopback) speaking the frame [`protocol`], paces
//! the loop on absolute monotonic deadlines, guards the commands with a [`Watchdog`],
//! records through a lock-free ring to a CSV writer thread, and keeps target-style timing
//! statistics and a lock-free live status.
//!
//! Table of contents:
//! - [`plant`]: the [`Plant`] trait and [`PlantFault`].
//! - [`channel`]: signal ↔ volts maps with ADC/DAC quantisation.
//! - [`protocol`]: frame layout, encoder, validating decoder.
//! - [`board`]: the [`IoBoard`] and [`ControllerLink`] traits; [`udp`], [`serial`],
//!   [`comedi`] and [`loopback`] backends.
//! - [`clock`], [`stats`], [`sched`]: deadlines, statistics, real-time setup.
//! - [`watchdog`], [`recorder`], [`status`], [`signals`], [`stream`] (live rows for a
//!   network hub).
//! - [`config`]: the serde `[rt]` / `[io]` tables.
//! - [`executive`]: [`Executive`], [`RunReport`].
#![deny(missing_docs)]

pub mod alloc_count;
pub mod board;
pub mod channel;
pub mod clock;
pub mod comedi;
pub mod config;
pub mod executive;
pub mod loopback;
pub mod plant;
pub mod protocol;
pub mod recorder;
pub mod row_ring;
pub mod sched;
pub mod serial;
pub mod signals;
pub mod stats;
pub mod status;
pub mod stream;
pub mod udp;
pub mod watchdog;

pub use board::{BoardError, ControllerLink, IoBoard, LinkCounters};
pub use channel::{AnalogChannel, ChannelError, ChannelSpec, Converter, Direction, resolve_channels};
pub use clock::{Clock, FakeClock, LatencyLog, MonotonicClock, now_ns, sleep_until};
pub use comedi::{ArefKey, ComediBoard, ComediLayout, ComediPlace};
pub use config::{
    Backend, ConfigError, ExecutiveConfig, IoConfig, LockstepTimeoutPolicy, OverrunPolicy, Pacing, RtConfig,
    open_board,
};
pub use executive::{ExecError, Executive, HookAction, RunReport, StepOutcome, StopReason};
pub use loopback::{LoopbackBoard, LoopbackPeer, loopback_pair};
pub use plant::{Plant, PlantFault};
pub use protocol::{FrameDecoder, FrameHeader, FrameKind, RawFrame, RejectCounts, RejectReason};
pub use recorder::{Recorder, RecorderConfig, RecorderError, RecorderReport};
pub use row_ring::RowWriter;
pub use sched::{RtApplied, RtGuard, RtSetup, apply_realtime, single_malloc_arena};
pub use serial::{SerialBoard, SerialPeer};
pub use signals::{StopSignals, install_stop_signals};
pub use stats::{LatencyHistogram, Summary, TimingStats};
pub use status::{LiveStatus, RunState, StatusSnapshot};
pub use stream::{StreamReader, StreamWriter, stream};
pub use udp::{UdpBoard, UdpPeer};
pub use watchdog::Watchdog;
