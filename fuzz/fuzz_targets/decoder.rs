//! The frame decoder of hydrohil-rt (docs/protocol.md) on a stream of arbitrary datagrams.
//!
//! Input: byte 0 picks the decoder (kind, channel count); then chunks of `[len][bytes]`,
//! each one datagram. A chunk whose length byte has the top bit set is instead a frame
//! built by `encode` from its bytes (so the accept paths are reached at once) with one byte
//! then flipped.
//!
//! Invariants, beyond "no panic":
//! - an accepted frame re-encodes, from the decoded header and volts, to the same bytes;
//! - acceptance does not depend on the board range; the clamped volts are the unclamped
//!   ones clamped to it, and the clamp counter counts exactly the values that moved;
//! - accepted sequence numbers increase strictly; accepted + rejected = datagrams.

#![no_main]

use hydrohil_rt::protocol::{FrameDecoder, FrameKind, MAX_CHANNELS, MAX_FRAME_LEN, encode};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, mut rest)) = data.split_first() else {
        return;
    };
    let kind = if sel & 0x80 != 0 {
        FrameKind::Command
    } else {
        FrameKind::Sensor
    };
    let channels = (sel & 0x7f) as usize % (MAX_CHANNELS + 1);
    let (vmin, vmax) = (-10.0f32, 10.0f32);
    let mut open = FrameDecoder::new(kind, channels, f32::NEG_INFINITY, f32::INFINITY);
    let mut board = FrameDecoder::new(kind, channels, vmin, vmax);
    let mut last_seq: Option<u64> = None;
    let mut calls = 0u64;
    let mut clamped = 0u64;
    let mut built = [0u8; MAX_FRAME_LEN];
    while let Some((&len, tail)) = rest.split_first() {
        let n = ((len & 0x7f) as usize).min(tail.len());
        let (chunk, next) = tail.split_at(n);
        rest = next;
        let frame: &[u8] = if len & 0x80 != 0 {
            // a valid frame from the chunk's bytes, then one byte flipped
            let b = |i: usize| chunk.get(i).copied().unwrap_or(0);
            let seq = u64::from_le_bytes([b(0), b(1), b(2), b(3), 0, 0, 0, 0]);
            let volts: Vec<f32> = (0..channels).map(|i| f32::from(b(8 + i) as i8) * 0.1).collect();
            let Ok(l) = encode(
                kind,
                seq,
                f64::from(b(4)) * 1e-3,
                u16::from(b(5)),
                &volts,
                &mut built,
            ) else {
                unreachable!("channels <= MAX_CHANNELS");
            };
            if b(6) != 0 {
                built[b(7) as usize % l] ^= b(6);
            }
            &built[..l]
        } else {
            chunk
        };
        calls += 1;
        let mut out_open = [f32::NAN; MAX_CHANNELS];
        let mut out_board = [f32::NAN; MAX_CHANNELS];
        let a = open.decode(frame, &mut out_open[..channels]);
        let c = board.decode(frame, &mut out_board[..channels]);
        assert_eq!(a.is_ok(), c.is_ok(), "acceptance must not depend on the range");
        match (a, c) {
            (Ok(h), Ok(h2)) => {
                assert_eq!(h, h2);
                assert_eq!(h.kind, kind);
                assert_eq!(h.channels as usize, channels);
                if let Some(s) = last_seq {
                    assert!(h.seq > s, "sequence {} accepted after {s}", h.seq);
                }
                last_seq = Some(h.seq);
                let mut again = [0u8; MAX_FRAME_LEN];
                let l = encode(
                    h.kind,
                    h.seq,
                    h.sim_time,
                    h.flags,
                    &out_open[..channels],
                    &mut again,
                )
                .expect("a decoded frame re-encodes");
                assert_eq!(&again[..l], frame, "re-encoding differs");
                for (o, b) in out_open[..channels].iter().zip(&out_board[..channels]) {
                    assert!(o.is_finite());
                    assert_eq!(o.clamp(vmin, vmax).to_bits(), b.to_bits());
                    if o.clamp(vmin, vmax) != *o {
                        clamped += 1;
                    }
                }
            }
            (Err(r), Err(r2)) => {
                assert_eq!(r, r2);
                assert!(
                    out_open.iter().all(|v| v.is_nan()),
                    "a rejected frame leaves out untouched"
                );
            }
            _ => unreachable!(),
        }
        assert_eq!(board.clamped(), clamped);
        assert_eq!(open.clamped(), 0);
        assert_eq!(open.accepted() + open.rejected().total(), calls);
        assert_eq!(open.last_seq(), last_seq);
    }
});
