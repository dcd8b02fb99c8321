//! A frame on a byte stream (UART, USB CDC-ACM): the frame of [`crate::frame`], its
//! CRC-16/CCITT-FALSE appended little-endian, COBS-encoded, and ended by one `0x00`:
//!
//! ```text
//! wire = COBS( frame ‖ crc16(frame) as 2 bytes LE ) ‖ 0x00
//! ```
//!
//! The receiver collects bytes up to each `0x00` (a fixed buffer of [`MAX_WIRE_LEN`]
//! bytes), so after any line noise it is back in step at the next delimiter: a corrupted
//! block costs that block only. [`Deframer`] does this one byte at a time, never
//! allocating and never blocking.

use crate::cobs;
use crate::crc::crc16;
use crate::frame::{EncodeError, FrameKind, HEADER_LEN, MAX_FRAME_LEN, RejectReason, encode};

/// The delimiter ending every block on the wire.
pub const DELIMITER: u8 = 0x00;
/// Length of the CRC appended to the frame before COBS.
pub const CRC_LEN: usize = 2;
/// Longest block on the wire, delimiter included (a frame of 64 channels).
pub const MAX_WIRE_LEN: usize = wire_len(crate::frame::MAX_CHANNELS);

/// Longest wire length \[bytes\] of a frame of `channels` volt values, delimiter included:
/// `L + L / 254 + 2` with `L = 28 + 4·channels + 2` (frame and CRC).
pub const fn wire_len(channels: usize) -> usize {
    cobs::max_encoded_len(HEADER_LEN + 4 * channels + CRC_LEN) + 1
}

/// Encodes one frame for the wire into `out`; returns the number of bytes to send
/// (delimiter included).
pub fn encode_serial(
    kind: FrameKind,
    seq: u64,
    sim_time: f64,
    flags: u16,
    volts: &[f32],
    out: &mut [u8; MAX_WIRE_LEN],
) -> Result<usize, EncodeError> {
    let mut frame = [0u8; MAX_FRAME_LEN];
    let n = encode(kind, seq, sim_time, flags, volts, &mut frame)?;
    Ok(wrap_bytes(&frame[..n], out))
}

/// Wraps the frame bytes `frame` (any bytes, for tests and fault injection: at most
/// [`MAX_FRAME_LEN`] are taken) for the wire; returns the number of bytes to send.
pub fn wrap_bytes(frame: &[u8], out: &mut [u8; MAX_WIRE_LEN]) -> usize {
    let mut plain = [0u8; MAX_FRAME_LEN + CRC_LEN];
    let n = frame.len().min(MAX_FRAME_LEN);
    plain[..n].copy_from_slice(&frame[..n]);
    let crc = crc16(&plain[..n]);
    plain[n..n + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    // MAX_WIRE_LEN covers the largest frame: encode cannot fail.
    let m = cobs::encode(&plain[..n + CRC_LEN], &mut out[..MAX_WIRE_LEN - 1]).unwrap_or(0);
    out[m] = DELIMITER;
    m + 1
}

/// Why a block between two delimiters was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FramingError {
    /// Not valid COBS (a code byte running past the block's end).
    Cobs,
    /// More than [`MAX_WIRE_LEN`] bytes without a delimiter (the rest, up to the next
    /// delimiter, was skipped).
    Overlong,
    /// Decoded to fewer than [`CRC_LEN`]` + 1` bytes.
    Short,
    /// The CRC does not match.
    Crc,
}

impl FramingError {
    /// The decoder's reject reason for this error: [`RejectReason::BadCrc`] for a CRC
    /// mismatch, [`RejectReason::BadFraming`] for the others.
    pub const fn reason(self) -> RejectReason {
        match self {
            Self::Crc => RejectReason::BadCrc,
            Self::Cobs | Self::Overlong | Self::Short => RejectReason::BadFraming,
        }
    }
}

/// Stream decoder: feed it received bytes; at each delimiter it yields the frame bytes
/// (CRC checked and removed, ready for [`crate::frame::FrameDecoder::decode`]) or the
/// reason the block was dropped. Empty blocks (two delimiters in a row) are ignored.
#[derive(Clone)]
pub struct Deframer {
    buf: [u8; MAX_WIRE_LEN],
    len: usize,
    overlong: bool,
}

impl Default for Deframer {
    fn default() -> Self {
        Self::new()
    }
}

impl core::fmt::Debug for Deframer {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Deframer")
            .field("pending", &self.len)
            .field("overlong", &self.overlong)
            .finish()
    }
}

impl Deframer {
    /// An empty deframer (waiting for the first delimiter-ended block).
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_WIRE_LEN],
            len: 0,
            overlong: false,
        }
    }

    /// Bytes collected since the last delimiter.
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Takes one received byte. Returns `None` inside a block, and at a delimiter the
    /// block's frame bytes or why it was dropped.
    ///
    /// Inline: the per-byte path (store, count) is a few instructions in the caller's
    /// receive loop; only the delimiter calls out to [`Deframer::end_block`].
    #[inline]
    pub fn push(&mut self, byte: u8) -> Option<Result<&[u8], FramingError>> {
        if byte != DELIMITER {
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = byte;
                self.len += 1;
            } else {
                self.overlong = true;
            }
            return None;
        }
        self.end_block()
    }

    /// The delimiter: decode, check and hand out the block collected since the last one.
    #[inline(never)]
    fn end_block(&mut self) -> Option<Result<&[u8], FramingError>> {
        let (len, overlong) = (self.len, self.overlong);
        self.len = 0;
        self.overlong = false;
        if overlong {
            return Some(Err(FramingError::Overlong));
        }
        if len == 0 {
            return None;
        }
        let n = match cobs::decode_in_place(&mut self.buf, len) {
            Ok(n) => n,
            Err(_) => return Some(Err(FramingError::Cobs)),
        };
        if n <= CRC_LEN {
            return Some(Err(FramingError::Short));
        }
        let body = n - CRC_LEN;
        let want = u16::from_le_bytes([self.buf[body], self.buf[body + 1]]);
        if crc16(&self.buf[..body]) != want {
            return Some(Err(FramingError::Crc));
        }
        Some(Ok(&self.buf[..body]))
    }
}
