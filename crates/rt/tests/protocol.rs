use hydrohil_rt::protocol::{
    FrameDecoder, FrameKind, HEADER_LEN, MAGIC, MAX_FRAME_LEN, RejectReason, encode,
};
use proptest::prelude::*;

fn frame(kind: FrameKind, seq: u64, volts: &[f32]) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let n = encode(kind, seq, 0.5, 0, volts, &mut buf).unwrap();
    buf[..n].to_vec()
}

fn dec() -> FrameDecoder {
    FrameDecoder::new(FrameKind::Command, 3, -10.0, 10.0)
}

#[test]
fn round_trip() {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let v = [1.5f32, -2.25, 9.999];
    let n = encode(FrameKind::Command, 42, 1.25, 0x5, &v, &mut buf).unwrap();
    assert_eq!(n, HEADER_LEN + 12);
    assert_eq!(&buf[0..4], &MAGIC);
    let mut d = dec();
    let mut out = [0f32; 3];
    let h = d.decode(&buf[..n], &mut out).unwrap();
    assert_eq!(h.seq, 42);
    assert_eq!(h.sim_time, 1.25);
    assert_eq!(h.flags, 5);
    assert_eq!(h.channels, 3);
    assert_eq!(h.kind, FrameKind::Command);
    assert_eq!(out, v);
    assert_eq!(d.accepted(), 1);
    assert_eq!(d.rejected().total(), 0);
}

#[test]
fn layout_is_little_endian_and_fixed() {
    let b = frame(FrameKind::Sensor, 0x0102030405060708, &[1.0]);
    assert_eq!(&b[4..6], &1u16.to_le_bytes());
    assert_eq!(&b[6..8], &1u16.to_le_bytes());
    assert_eq!(&b[8..16], &0x0102030405060708u64.to_le_bytes());
    assert_eq!(&b[16..24], &0.5f64.to_le_bytes());
    assert_eq!(&b[26..28], &1u16.to_le_bytes());
    assert_eq!(&b[28..32], &1.0f32.to_le_bytes());
}

fn expect(d: &mut FrameDecoder, bytes: &[u8], reason: RejectReason) {
    let mut out = [7f32; 3];
    let before = d.rejected().get(reason);
    assert_eq!(d.decode(bytes, &mut out), Err(reason));
    assert_eq!(d.rejected().get(reason), before + 1, "{reason:?} counted");
    assert_eq!(out, [7.0; 3], "output untouched on reject");
}

#[test]
fn each_malformed_kind_is_dropped_and_counted() {
    let mut d = dec();
    let good = frame(FrameKind::Command, 10, &[0.0, 1.0, 2.0]);

    let mut b = good.clone();
    b[0] = b'X';
    expect(&mut d, &b, RejectReason::BadMagic);

    let mut b = good.clone();
    b[4] = 9;
    expect(&mut d, &b, RejectReason::BadVersion);

    expect(
        &mut d,
        &frame(FrameKind::Sensor, 10, &[0.0, 1.0, 2.0]),
        RejectReason::WrongKind,
    );
    let mut b = good.clone();
    b[6] = 77;
    expect(&mut d, &b, RejectReason::WrongKind);

    expect(&mut d, &good[..10], RejectReason::Truncated);
    expect(&mut d, &good[..2], RejectReason::Truncated);
    expect(&mut d, &good[..good.len() - 1], RejectReason::Truncated);

    let mut b = good.clone();
    b.extend_from_slice(&[0, 0]);
    expect(&mut d, &b, RejectReason::Oversized);

    expect(
        &mut d,
        &frame(FrameKind::Command, 10, &[0.0, 1.0]),
        RejectReason::ChannelCount,
    );

    expect(
        &mut d,
        &frame(FrameKind::Command, 10, &[0.0, f32::NAN, 2.0]),
        RejectReason::NonFinite,
    );
    expect(
        &mut d,
        &frame(FrameKind::Command, 10, &[f32::INFINITY, 0.0, 2.0]),
        RejectReason::NonFinite,
    );
    let mut b = good.clone();
    b[16..24].copy_from_slice(&f64::NAN.to_le_bytes());
    expect(&mut d, &b, RejectReason::NonFinite);

    // Nothing accepted so far; now a good one, then duplicate and stale.
    let mut out = [0f32; 3];
    d.decode(&good, &mut out).unwrap();
    expect(&mut d, &good, RejectReason::Duplicate);
    expect(
        &mut d,
        &frame(FrameKind::Command, 9, &[0.0, 1.0, 2.0]),
        RejectReason::Stale,
    );
    d.decode(&frame(FrameKind::Command, 11, &[0.0, 1.0, 2.0]), &mut out)
        .unwrap();

    let r = d.rejected();
    assert_eq!(r.get(RejectReason::BadMagic), 1);
    assert_eq!(r.get(RejectReason::BadVersion), 1);
    assert_eq!(r.get(RejectReason::WrongKind), 2);
    assert_eq!(r.get(RejectReason::Truncated), 3);
    assert_eq!(r.get(RejectReason::Oversized), 1);
    assert_eq!(r.get(RejectReason::ChannelCount), 1);
    assert_eq!(r.get(RejectReason::NonFinite), 3);
    assert_eq!(r.get(RejectReason::Duplicate), 1);
    assert_eq!(r.get(RejectReason::Stale), 1);
    assert_eq!(r.total(), 14);
    assert_eq!(d.accepted(), 2);
}

#[test]
fn out_of_range_volts_are_clamped_and_counted() {
    let mut d = dec();
    let mut out = [0f32; 3];
    d.decode(&frame(FrameKind::Command, 1, &[12.0, -30.0, 3.0]), &mut out)
        .unwrap();
    assert_eq!(out, [10.0, -10.0, 3.0]);
    assert_eq!(d.clamped(), 2);
    assert_eq!(d.rejected().total(), 0);
}

#[test]
fn too_many_channels_cannot_be_encoded() {
    let mut buf = [0u8; MAX_FRAME_LEN];
    assert!(encode(FrameKind::Sensor, 0, 0.0, 0, &[0.0; 65], &mut buf).is_err());
}

proptest! {
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let mut d = dec();
        let mut out = [0f32; 3];
        let _ = d.decode(&bytes, &mut out);
        prop_assert_eq!(d.accepted() + d.rejected().total(), 1);
    }

    #[test]
    fn mutated_valid_frames_never_panic(pos in 0usize..40, val in any::<u8>(), cut in 0usize..41) {
        let mut b = frame(FrameKind::Command, 3, &[1.0, 2.0, 3.0]);
        if pos < b.len() { b[pos] = val; }
        b.truncate(cut);
        let mut d = dec();
        let mut out = [0f32; 3];
        if d.decode(&b, &mut out).is_ok() {
            prop_assert!(out.iter().all(|v| v.is_finite() && v.abs() <= 10.0));
        }
    }
}

/// A link direction without channels (e.g. a rig that only reads sensors) still carries
/// frames: a frame with no values is exactly the 28-byte header and is accepted; one byte
/// less is truncated.
#[test]
fn a_frame_without_channels_is_exactly_the_header_and_is_accepted() {
    let mut d = FrameDecoder::new(FrameKind::Command, 0, -10.0, 10.0);
    let b = frame(FrameKind::Command, 5, &[]);
    assert_eq!(b.len(), HEADER_LEN);
    let mut out: [f32; 0] = [];
    let h = d.decode(&b, &mut out).unwrap();
    assert_eq!((h.seq, h.channels), (5, 0));
    assert_eq!(d.accepted(), 1);
    let mut out = [7f32; 3];
    assert_eq!(
        d.decode(&b[..HEADER_LEN - 1], &mut out),
        Err(RejectReason::Truncated)
    );
}

/// The decoder's accessors report what it was built with and what it accepted; a reset
/// forgets the sequence, so a restarted peer counting from 0 again is accepted.
#[test]
fn the_decoder_reports_its_channels_and_last_sequence_and_a_reset_forgets_it() {
    assert_eq!(dec().channels(), 3);
    assert_eq!(FrameDecoder::new(FrameKind::Sensor, 0, -1.0, 1.0).channels(), 0);
    let mut d = dec();
    let mut out = [0f32; 3];
    assert_eq!(d.last_seq(), None, "nothing accepted yet");
    d.decode(&frame(FrameKind::Command, 42, &[0.0; 3]), &mut out)
        .unwrap();
    assert_eq!(d.last_seq(), Some(42));
    // a rejected frame leaves it
    expect(
        &mut d,
        &frame(FrameKind::Command, 7, &[0.0; 3]),
        RejectReason::Stale,
    );
    assert_eq!(d.last_seq(), Some(42));
    // the peer restarts at 0: stale until the sequence is reset, accepted after
    let restart = frame(FrameKind::Command, 0, &[1.0; 3]);
    expect(&mut d, &restart, RejectReason::Stale);
    d.reset_sequence();
    assert_eq!(d.last_seq(), None);
    d.decode(&restart, &mut out).unwrap();
    assert_eq!((d.last_seq(), out), (Some(0), [1.0; 3]));
    assert_eq!(d.accepted(), 2, "the counters survive the reset");
}

/// A raw frame prints its length only (not its 1 kB buffer).
#[test]
fn a_raw_frame_debug_prints_its_length_only() {
    use hydrohil_rt::protocol::RawFrame;
    let f = RawFrame::from_bytes(&[1, 2, 3]);
    assert_eq!(format!("{f:?}"), "RawFrame { len: 3 }");
    assert_eq!(f.as_bytes(), &[1, 2, 3]);
}
