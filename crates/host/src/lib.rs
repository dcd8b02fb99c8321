//! hydrohil-host: host–target control of the real-time target.
//!
//! - [`target`]: the life cycle (idle / running / stopped / faulted) on a supervisor
//!   thread that owns the executive; commands reach the loop through lock-free SPSC rings
//!   of fixed-size [`hydrohil_hil::HilCommand`]s drained at step boundaries.
//! - [`params`]: the tunable parameter table (listing and validation).
//! - [`hub`]: the stream hub (the loop's stream ring → per-subscriber bounded queues,
//!   recording to CSV).
//! - [`server`]: the HTTP/JSON + WebSocket API and the dashboard (docs/api.yaml).
//! - [`client`]: the `hydrohil ctl` client library.
//! - [`files`]: recordings by name in their directory, scenarios from allowed directories.
//! - [`runtime`]: the runtime file (URL and token, mode 0600) clients find the token in.
#![deny(missing_docs)]

pub mod client;
pub mod files;
pub mod hub;
pub mod params;
pub mod runtime;
pub mod server;
pub mod target;

pub use client::{ApiError, Client};
pub use server::{Server, ServerConfig};
pub use target::{Lifecycle, Target, TargetOptions};
