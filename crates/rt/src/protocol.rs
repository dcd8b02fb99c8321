//! The wire protocol between the target (this executive) and an external controller: the
//! frame codec of the `no_std` crate `hydrohil-serial-frame` (one codec for the target,
//! the tests and microcontroller firmware), plus [`RawFrame`], the loopback rings' slot.
//!
//! See `docs/protocol.md` for the normative description; the layout is:
//!
//! | offset | size | field      | type      |
//! |-------:|-----:|------------|-----------|
//! | 0      | 4    | magic      | `b"HHIL"` |
//! | 4      | 2    | version    | u16 = 1   |
//! | 6      | 2    | kind       | u16: 1 sensor (target→controller), 2 command (controller→target) |
//! | 8      | 8    | sequence   | u64       |
//! | 16     | 8    | sim_time   | f64 \[s\]   |
//! | 24     | 2    | flags      | u16       |
//! | 26     | 2    | count      | u16 (≤ 64)|
//! | 28     | 4·n  | volts      | f32 × n   |
//!
//! Encoding and decoding never allocate and never panic on malformed input.

pub use hydrohil_serial_frame::frame::*;

/// A frame in a fixed buffer: what the loopback rings carry (no allocation, `Copy`).
#[derive(Clone, Copy)]
pub struct RawFrame {
    /// Valid bytes in `bytes`.
    pub len: usize,
    /// Frame bytes; one byte longer than [`MAX_FRAME_LEN`] so oversize is representable.
    pub bytes: [u8; MAX_FRAME_LEN + 1],
}

impl RawFrame {
    /// An empty frame.
    pub const fn empty() -> Self {
        Self {
            len: 0,
            bytes: [0; MAX_FRAME_LEN + 1],
        }
    }

    /// A frame holding a copy of `data` (cut at `MAX_FRAME_LEN + 1` bytes).
    pub fn from_bytes(data: &[u8]) -> Self {
        let mut f = Self::empty();
        let n = data.len().min(f.bytes.len());
        f.bytes[..n].copy_from_slice(&data[..n]);
        f.len = n;
        f
    }

    /// The valid bytes.
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

impl std::fmt::Debug for RawFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RawFrame").field("len", &self.len).finish()
    }
}
