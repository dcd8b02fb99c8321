//! hydrohil-serial-frame: the one codec of hydrohil's I/O frames, usable unchanged by
//! microcontroller firmware (`no_std`, no allocator, no panics on malformed input).
//!
//! - [`frame`]: the frame layout (header + f32 volts, little-endian), the encoder and the
//!   validating [`FrameDecoder`](frame::FrameDecoder) with its per-reason reject counters.
//!   The hydrohil-rt executive re-exports it as `hydrohil_rt::protocol`; UDP datagrams and
//!   loopback ring slots carry these frames as they are.
//! - [`crc`]: CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, not reflected, xorout 0;
//!   check value 0x29B1 for `"123456789"`).
//! - [`cobs`]: Consistent Overhead Byte Stuffing, in fixed buffers.
//! - [`serial`]: a frame on a byte stream: `COBS(frame ‖ CRC-16 LE) ‖ 0x00`, the encoder
//!   [`serial::encode_serial`] and the resynchronising stream [`serial::Deframer`].
//!
//! The normative description is `docs/protocol.md` ("Frame layout", "Serial framing").
#![no_std]
#![deny(missing_docs)]

pub mod cobs;
pub mod crc;
pub mod frame;
pub mod serial;
