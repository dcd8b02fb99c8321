//! The deframer's visible state between delimiters: `pending` counts the bytes collected
//! since the last delimiter (and stops at the buffer's size on an overlong block), and the
//! `Debug` form shows that count and the overlong flag, never the buffer.
//! (Kills `Deframer::pending` → 0, 1 and `Debug for Deframer` → `Ok(Default)`.)

use hydrohil_serial_frame::frame::FrameKind;
use hydrohil_serial_frame::serial::{Deframer, FramingError, MAX_WIRE_LEN, encode_serial};

#[test]
fn pending_counts_the_bytes_since_the_last_delimiter_and_a_delimiter_clears_it() {
    let mut d = Deframer::new();
    assert_eq!(d.pending(), 0, "a new deframer holds nothing");
    let mut wire = [0u8; MAX_WIRE_LEN];
    let n = encode_serial(FrameKind::Command, 5, 0.5, 0, &[1.0, 2.0], &mut wire).unwrap();
    // every byte before the delimiter is held, one more per byte
    for (k, &b) in wire[..n - 1].iter().enumerate() {
        assert!(d.push(b).is_none(), "byte {k} is inside the block");
        assert_eq!(d.pending(), k + 1, "after byte {k}");
    }
    let r = d.push(wire[n - 1]).map(|r| r.map(<[u8]>::to_vec));
    assert!(matches!(r, Some(Ok(_))), "the delimiter ends a good block: {r:?}");
    assert_eq!(d.pending(), 0, "the delimiter hands the block out and clears it");
    // an empty block (two delimiters) leaves it at 0
    assert!(d.push(0).is_none());
    assert_eq!(d.pending(), 0);
    // an overlong block: the count stops at the buffer's size, the bytes past it are skipped
    for _ in 0..MAX_WIRE_LEN + 7 {
        assert!(d.push(0x55).is_none());
    }
    assert_eq!(d.pending(), MAX_WIRE_LEN);
    assert_eq!(d.push(0), Some(Err(FramingError::Overlong)));
    assert_eq!(d.pending(), 0);
}

#[test]
fn a_deframer_debug_prints_its_pending_count_and_overlong_flag_only() {
    let mut d = Deframer::default();
    assert_eq!(format!("{d:?}"), "Deframer { pending: 0, overlong: false }");
    for b in [0x03, 0x11, 0x22] {
        let _ = d.push(b);
    }
    assert_eq!(format!("{d:?}"), "Deframer { pending: 3, overlong: false }");
    for _ in 0..MAX_WIRE_LEN {
        let _ = d.push(0x44);
    }
    assert_eq!(
        format!("{d:?}"),
        format!("Deframer {{ pending: {MAX_WIRE_LEN}, overlong: true }}")
    );
}
