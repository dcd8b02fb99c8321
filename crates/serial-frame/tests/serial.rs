//! The serial framing: CRC variant by its catalogue check value, COBS against hand-worked
//! examples and round trips, the stream decoder's resynchronisation after noise.

use hydrohil_serial_frame::cobs::{self, max_encoded_len};
use hydrohil_serial_frame::crc::{CHECK, crc16, update};
use hydrohil_serial_frame::frame::{FrameDecoder, FrameKind, HEADER_LEN, MAX_CHANNELS, RejectReason};
use hydrohil_serial_frame::serial::{
    Deframer, FramingError, MAX_WIRE_LEN, encode_serial, wire_len, wrap_bytes,
};
use proptest::prelude::*;

#[test]
fn crc_is_ccitt_false_by_its_check_value() {
    assert_eq!(crc16(b"123456789"), 0x29B1);
    assert_eq!(CHECK, 0x29B1);
    // Not the other common 0x1021 variants: XMODEM (init 0) is 0x31C3, KERMIT 0x2189.
    assert_ne!(crc16(b"123456789"), 0x31C3);
    assert_eq!(crc16(b""), 0xFFFF, "init 0xFFFF, no final xor");
    // Incremental = one shot.
    assert_eq!(update(update(0xFFFF, b"1234"), b"56789"), 0x29B1);
}

#[test]
fn crc_detects_every_single_bit_flip() {
    let data: Vec<u8> = (0..40u8).map(|i| i.wrapping_mul(37)).collect();
    let good = crc16(&data);
    for bit in 0..data.len() * 8 {
        let mut d = data.clone();
        d[bit / 8] ^= 1 << (bit % 8);
        assert_ne!(crc16(&d), good, "bit {bit}");
    }
}

fn cobs_enc(src: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; max_encoded_len(src.len())];
    let n = cobs::encode(src, &mut out).unwrap();
    out.truncate(n);
    out
}

#[test]
fn cobs_examples() {
    // The examples of Cheshire & Baker / Wikipedia.
    assert_eq!(cobs_enc(&[0x00]), [0x01, 0x01]);
    assert_eq!(cobs_enc(&[0x00, 0x00]), [0x01, 0x01, 0x01]);
    assert_eq!(cobs_enc(&[0x00, 0x11, 0x00]), [0x01, 0x02, 0x11, 0x01]);
    assert_eq!(
        cobs_enc(&[0x11, 0x22, 0x00, 0x33]),
        [0x03, 0x11, 0x22, 0x02, 0x33]
    );
    assert_eq!(
        cobs_enc(&[0x11, 0x22, 0x33, 0x44]),
        [0x05, 0x11, 0x22, 0x33, 0x44]
    );
    assert_eq!(
        cobs_enc(&[0x11, 0x00, 0x00, 0x00]),
        [0x02, 0x11, 0x01, 0x01, 0x01]
    );
    let run: Vec<u8> = (1..=254).collect();
    let e = cobs_enc(&run);
    assert_eq!(e.len(), 256);
    assert_eq!((e[0], e[255]), (0xFF, 0x01));
    assert_eq!(&e[1..255], &run[..]);
    assert!(
        cobs::encode(&run, &mut [0u8; 255]).is_none(),
        "a short output buffer is refused"
    );
}

#[test]
fn cobs_rejects_bad_blocks() {
    let mut b = [0x05, 0x11, 0x22];
    assert_eq!(cobs::decode_in_place(&mut b, 3), Err(cobs::CobsError::Truncated));
    let mut b = [0x02, 0x11, 0x00, 0x01];
    assert_eq!(cobs::decode_in_place(&mut b, 4), Err(cobs::CobsError::ZeroByte));
}

proptest! {
    #[test]
    fn cobs_round_trips_without_zeros(src in proptest::collection::vec(any::<u8>(), 0..700)) {
        let e = cobs_enc(&src);
        prop_assert!(!e.contains(&0));
        prop_assert!(e.len() <= max_encoded_len(src.len()));
        let mut buf = e.clone();
        let n = cobs::decode_in_place(&mut buf, e.len()).unwrap();
        prop_assert_eq!(&buf[..n], &src[..]);
    }

    /// Any byte soup fed to the deframer: no panic, and a good frame after it is received.
    #[test]
    fn deframer_survives_noise_and_resyncs(noise in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut d = Deframer::new();
        for &b in &noise {
            let _ = d.push(b);
        }
        let mut wire = [0u8; MAX_WIRE_LEN];
        let n = encode_serial(FrameKind::Command, 7, 0.25, 0, &[1.0, -2.0], &mut wire).unwrap();
        let mut got = None;
        // A leading delimiter ends whatever the noise left open.
        let _ = d.push(0);
        for &b in &wire[..n] {
            if let Some(r) = d.push(b) {
                got = Some(r.map(|f| f.to_vec()));
            }
        }
        let f = got.expect("a block").expect("valid");
        let mut dec = FrameDecoder::new(FrameKind::Command, 2, -10.0, 10.0);
        let mut v = [0f32; 2];
        prop_assert_eq!(dec.decode(&f, &mut v).unwrap().seq, 7);
        prop_assert_eq!(v, [1.0, -2.0]);
    }
}

/// A worked example, also printed in docs/protocol.md ("Serial framing").
#[test]
fn documented_example() {
    let mut wire = [0u8; MAX_WIRE_LEN];
    let n = encode_serial(FrameKind::Command, 1, 0.0, 0, &[1.0], &mut wire).unwrap();
    let hex: Vec<String> = wire[..n].iter().map(|b| format!("{b:02X}")).collect();
    let hex = hex.join(" ");
    println!("{hex}");
    assert_eq!(
        n, 36,
        "32-byte frame + 2 CRC + COBS + delimiter, with zeros: no 254-runs"
    );
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/protocol.md")).unwrap();
    assert!(doc.contains(&hex), "docs/protocol.md shows the wire bytes {hex}");
    let mut f = [0u8; hydrohil_serial_frame::frame::MAX_FRAME_LEN];
    let m = hydrohil_serial_frame::frame::encode(FrameKind::Command, 1, 0.0, 0, &[1.0], &mut f).unwrap();
    let frame_hex: Vec<String> = f[..m].iter().map(|b| format!("{b:02X}")).collect();
    assert!(
        doc.contains(&frame_hex.join(" ")),
        "docs/protocol.md shows the frame bytes"
    );
    let crc = crc16(&f[..m]);
    assert!(
        doc.contains(&format!("0x{crc:04X}")),
        "docs/protocol.md names the CRC 0x{crc:04X}"
    );
}

#[test]
fn wire_length_bound_is_exact_for_zero_free_frames_and_holds_for_all() {
    assert_eq!(wire_len(0), HEADER_LEN + 2 + 1 + 1);
    assert_eq!(MAX_WIRE_LEN, wire_len(MAX_CHANNELS));
    assert_eq!(wire_len(64), 284 + 2 + 1 + 1 + 1);
    let mut wire = [0u8; MAX_WIRE_LEN];
    // Frames with no zero bytes at all (worst case for COBS: the 254-runs).
    let volts = [f32::from_bits(0x3F80_0101); MAX_CHANNELS];
    for n in [0, 1, 6, 21, 56, 57, 64] {
        let k = encode_serial(
            FrameKind::Sensor,
            0x0101_0101_0101_0101,
            f64::from_bits(0x4101_0101_0101_0101),
            0x0101,
            &volts[..n],
            &mut wire,
        )
        .unwrap();
        assert!(k <= wire_len(n), "{n} channels: {k} > {}", wire_len(n));
    }
}

#[test]
fn noise_is_dropped_by_reason_and_the_next_frame_gets_through() {
    let mut wire = [0u8; MAX_WIRE_LEN];
    let n = encode_serial(FrameKind::Command, 3, 1.5, 0, &[0.5, 0.25, -1.0], &mut wire).unwrap();
    let good = wire[..n].to_vec();
    let feed = |d: &mut Deframer, bytes: &[u8]| -> Vec<Result<Vec<u8>, FramingError>> {
        bytes
            .iter()
            .filter_map(|&b| d.push(b).map(|r| r.map(<[u8]>::to_vec)))
            .collect()
    };
    let mut d = Deframer::new();
    // Every single-bit flip of the block body (not the delimiter) is caught.
    for bit in 0..(n - 1) * 8 {
        let mut w = good.clone();
        w[bit / 8] ^= 1 << (bit % 8);
        let r = feed(&mut d, &w);
        assert!(!r.is_empty() && r.iter().all(|x| x.is_err()), "bit {bit}: {r:?}");
        // Back in step at once.
        let r = feed(&mut d, &good);
        assert_eq!(r.len(), 1);
        assert!(r[0].is_ok(), "after bit {bit}");
    }
    // Every dropped byte, too (dropping the delimiter merges two blocks: both lost).
    for i in 0..n {
        let mut w = good.clone();
        w.remove(i);
        let mut r = feed(&mut d, &w);
        r.extend(feed(&mut d, &good));
        let ok = r.iter().filter(|x| x.is_ok()).count();
        assert_eq!(ok, if i == n - 1 { 0 } else { 1 }, "byte {i} dropped: {r:?}");
        if i == n - 1 {
            assert!(feed(&mut d, &good)[0].is_ok());
        }
    }
    // Too long without a delimiter: one Overlong, then in step.
    let r = feed(&mut d, &[0x55; 2 * MAX_WIRE_LEN]);
    assert!(r.is_empty());
    assert_eq!(feed(&mut d, &[0]), vec![Err(FramingError::Overlong)]);
    assert!(feed(&mut d, &good)[0].is_ok());
    // A block decoding to two bytes: too short for a CRC.
    assert_eq!(
        feed(&mut d, &[0x03, 0x11, 0x22, 0x00]),
        vec![Err(FramingError::Short)]
    );
    assert_eq!(FramingError::Crc.reason(), RejectReason::BadCrc);
    assert_eq!(FramingError::Cobs.reason(), RejectReason::BadFraming);
    // Arbitrary bytes wrapped with a correct CRC pass the framing and meet the decoder.
    let mut w = [0u8; MAX_WIRE_LEN];
    let k = wrap_bytes(b"not a frame", &mut w);
    let r = feed(&mut d, &w[..k]);
    assert_eq!(r, vec![Ok(b"not a frame".to_vec())]);
}
