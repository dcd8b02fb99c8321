//! The frame codec against docs/protocol.md, value by value: the frame size, the flag
//! bits, the kind codes, the reject reasons' names and counter order, the counters, and
//! the `clamped` counter of the decoder (it counts values, not frames). Written for the
//! mutants of `frame.rs` that the codec round-trip tests did not see (docs/mutants.md).

use hydrohil_serial_frame::frame::{
    EncodeError, FrameDecoder, FrameKind, HEADER_LEN, MAX_CHANNELS, MAX_FRAME_LEN, RejectCounts,
    RejectReason, encode, flags,
};

#[test]
fn a_frame_is_28_plus_4n_bytes_and_at_most_284() {
    // docs/protocol.md: "A frame is exactly 28 + 4·n bytes (largest: 284 bytes)", n ≤ 64.
    assert_eq!(HEADER_LEN, 28);
    assert_eq!(MAX_CHANNELS, 64);
    assert_eq!(MAX_FRAME_LEN, 284);
    let mut buf = [0u8; MAX_FRAME_LEN];
    for n in [0, 1, 3, 64] {
        let volts = vec![0.5f32; n];
        assert_eq!(
            encode(FrameKind::Command, 1, 0.0, 0, &volts, &mut buf),
            Ok(28 + 4 * n)
        );
    }
}

#[test]
fn the_sensor_flags_are_bits_0_1_and_2() {
    // docs/protocol.md, "Sensor-frame flags": values 1, 2, 4.
    assert_eq!(flags::WATCHDOG_TRIPPED, 1);
    assert_eq!(flags::PLANT_FROZEN, 2);
    assert_eq!(flags::LOCKSTEP, 4);
}

#[test]
fn kind_codes_are_1_for_sensor_and_2_for_command_and_nothing_else() {
    assert_eq!(FrameKind::Sensor.code(), 1);
    assert_eq!(FrameKind::Command.code(), 2);
    assert_eq!(FrameKind::from_code(1), Some(FrameKind::Sensor));
    assert_eq!(FrameKind::from_code(2), Some(FrameKind::Command));
    for c in [0, 3, 256, u16::MAX] {
        assert_eq!(FrameKind::from_code(c), None, "{c}");
    }
}

#[test]
fn too_many_channels_is_refused_saying_how_many_and_the_limit() {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let volts = [0.0f32; 65];
    let e = encode(FrameKind::Sensor, 0, 0.0, 0, &volts, &mut buf).unwrap_err();
    assert_eq!(e, EncodeError::TooManyChannels { count: 65, max: 64 });
    assert_eq!(
        e.to_string(),
        "cannot encode 65 channels: a frame carries at most 64"
    );
}

/// The documented order of the counters and their names (docs/protocol.md: "in the order
/// bad_magic bad_version wrong_kind truncated oversized channel_count stale duplicate
/// non_finite unknown_source bad_framing bad_crc").
const DOCUMENTED: [&str; 12] = [
    "bad_magic",
    "bad_version",
    "wrong_kind",
    "truncated",
    "oversized",
    "channel_count",
    "stale",
    "duplicate",
    "non_finite",
    "unknown_source",
    "bad_framing",
    "bad_crc",
];

#[test]
fn reject_reasons_have_their_documented_names_in_counter_order() {
    assert_eq!(RejectReason::COUNT, DOCUMENTED.len());
    for (i, r) in RejectReason::ALL.iter().enumerate() {
        assert_eq!(r.index(), i, "{r:?}");
        assert_eq!(r.name(), DOCUMENTED[i], "{r:?}");
    }
}

#[test]
fn each_bump_counts_one_on_its_own_reason_and_the_total_is_the_sum() {
    let mut c = RejectCounts::default();
    assert_eq!(c.total(), 0);
    // reason i bumped i + 1 times: every counter distinct, so a swapped index shows
    for (i, r) in RejectReason::ALL.iter().enumerate() {
        for _ in 0..=i {
            c.bump(*r);
        }
    }
    for (i, r) in RejectReason::ALL.iter().enumerate() {
        assert_eq!(c.get(*r), i as u64 + 1, "{r:?}");
        assert_eq!(c.0[i], i as u64 + 1, "{r:?}");
    }
    assert_eq!(c.total(), (1..=12).sum::<u64>());
    let pairs: Vec<(RejectReason, u64)> = c.iter().collect();
    assert_eq!(pairs.len(), 12);
    assert!(
        pairs
            .iter()
            .enumerate()
            .all(|(i, (r, n))| *r == RejectReason::ALL[i] && *n == i as u64 + 1)
    );
}

fn command(seq: u64, volts: &[f32]) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let n = encode(FrameKind::Command, seq, 0.0, 0, volts, &mut buf).unwrap();
    buf[..n].to_vec()
}

#[test]
fn clamped_counts_values_outside_the_range_not_frames() {
    let mut d = FrameDecoder::new(FrameKind::Command, 3, -10.0, 10.0);
    let mut out = [0f32; 3];
    // in range, edges included: nothing clamped
    d.decode(&command(1, &[-10.0, 0.0, 10.0]), &mut out).unwrap();
    assert_eq!((d.clamped(), out), (0, [-10.0, 0.0, 10.0]));
    // two values out of range in one frame: two counted, both clamped to the edge
    d.decode(&command(2, &[12.0, 1.0, -11.0]), &mut out).unwrap();
    assert_eq!((d.clamped(), out), (2, [10.0, 1.0, -10.0]));
    // one more in the next frame: three in all
    d.decode(&command(3, &[0.0, 10.5, 0.0]), &mut out).unwrap();
    assert_eq!((d.clamped(), out), (3, [0.0, 10.0, 0.0]));
    assert_eq!(d.accepted(), 3);
    assert_eq!(d.rejected().total(), 0);
}

#[test]
fn a_rejected_frame_counts_its_reason_once_and_leaves_the_output_alone() {
    let mut d = FrameDecoder::new(FrameKind::Command, 1, -10.0, 10.0);
    let mut out = [7f32; 1];
    let mut bad = command(1, &[1.0]);
    bad[0] = b'X';
    assert_eq!(d.decode(&bad, &mut out), Err(RejectReason::BadMagic));
    assert_eq!(d.decode(&bad, &mut out), Err(RejectReason::BadMagic));
    assert_eq!(d.rejected().get(RejectReason::BadMagic), 2);
    assert_eq!(d.rejected().total(), 2);
    assert_eq!((out, d.accepted(), d.clamped()), ([7.0], 0, 0));
}

/// docs/protocol.md's table of reasons, one malformed frame each, in the documented order
/// of the checks.
#[test]
fn each_malformed_frame_is_rejected_with_its_documented_reason() {
    let good = command(5, &[1.0, 2.0]);
    let with = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        f(&mut b);
        b
    };
    let sensor = {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = encode(FrameKind::Sensor, 5, 0.0, 0, &[1.0, 2.0], &mut buf).unwrap();
        buf[..n].to_vec()
    };
    let cases: Vec<(&str, Vec<u8>, RejectReason)> = vec![
        // bad_magic needs ≥ 4 bytes; fewer is truncated
        ("magic", with(&|b| b[3] = b'X'), RejectReason::BadMagic),
        ("magic, 4 bytes", b"HHIX".to_vec(), RejectReason::BadMagic),
        ("3 bytes", b"HHI".to_vec(), RejectReason::Truncated),
        ("27 bytes", good[..27].to_vec(), RejectReason::Truncated),
        ("version 2", with(&|b| b[4] = 2), RejectReason::BadVersion),
        ("version 0", with(&|b| b[4] = 0), RejectReason::BadVersion),
        ("sensor at the target", sensor, RejectReason::WrongKind),
        ("kind 3", with(&|b| b[6] = 3), RejectReason::WrongKind),
        ("count 3", with(&|b| b[26] = 3), RejectReason::ChannelCount),
        ("count 1", with(&|b| b[26] = 1), RejectReason::ChannelCount),
        (
            "one volt short",
            good[..good.len() - 4].to_vec(),
            RejectReason::Truncated,
        ),
        (
            "one byte short",
            good[..good.len() - 1].to_vec(),
            RejectReason::Truncated,
        ),
        ("one byte over", with(&|b| b.push(0)), RejectReason::Oversized),
        (
            "NaN time",
            with(&|b| b[16..24].copy_from_slice(&f64::NAN.to_le_bytes())),
            RejectReason::NonFinite,
        ),
        (
            "infinite first volt",
            with(&|b| b[28..32].copy_from_slice(&f32::INFINITY.to_le_bytes())),
            RejectReason::NonFinite,
        ),
        (
            "NaN last volt",
            with(&|b| b[32..36].copy_from_slice(&f32::NAN.to_le_bytes())),
            RejectReason::NonFinite,
        ),
    ];
    for (what, bytes, reason) in &cases {
        let mut d = FrameDecoder::new(FrameKind::Command, 2, -10.0, 10.0);
        let mut out = [0f32; 2];
        assert_eq!(d.decode(bytes, &mut out), Err(*reason), "{what}");
        assert_eq!(d.rejected().get(*reason), 1, "{what}");
        assert_eq!((d.rejected().total(), d.accepted()), (1, 0), "{what}");
        // and the good frame is still accepted after it
        assert!(d.decode(&good, &mut out).is_ok(), "{what}");
        assert_eq!(
            (out, d.accepted(), d.last_seq()),
            ([1.0, 2.0], 1, Some(5)),
            "{what}"
        );
    }
}

#[test]
fn sequence_numbers_must_rise_lower_is_stale_equal_is_duplicate() {
    let mut d = FrameDecoder::new(FrameKind::Command, 1, -10.0, 10.0);
    let mut out = [0f32; 1];
    for (seq, want) in [
        (10, Ok(())),
        (10, Err(RejectReason::Duplicate)),
        (9, Err(RejectReason::Stale)),
        (0, Err(RejectReason::Stale)),
        (11, Ok(())),
        (1000, Ok(())),
        (999, Err(RejectReason::Stale)),
    ] {
        let got = d.decode(&command(seq, &[0.0]), &mut out).map(|h| {
            assert_eq!(h.seq, seq);
        });
        assert_eq!(got, want, "seq {seq}");
    }
    assert_eq!(d.accepted(), 3);
    assert_eq!(d.last_seq(), Some(1000));
    assert_eq!(d.rejected().get(RejectReason::Stale), 3);
    assert_eq!(d.rejected().get(RejectReason::Duplicate), 1);
    // the first frame of a fresh decoder is accepted at any sequence, 0 included
    let mut fresh = FrameDecoder::new(FrameKind::Command, 1, -10.0, 10.0);
    assert!(fresh.decode(&command(0, &[0.0]), &mut out).is_ok());
}

#[test]
fn volts_decode_bit_exactly_on_every_channel() {
    // values whose four bytes all differ, so a byte read from the wrong offset shows
    let volts: Vec<f32> = (0..8).map(|i| 1.234_567_8 + 0.876_543_2 * i as f32).collect();
    for v in &volts {
        let b = v.to_le_bytes();
        assert!(
            b.iter().enumerate().all(|(i, x)| !b[..i].contains(x)),
            "{v}: {b:?}"
        );
    }
    let mut d = FrameDecoder::new(FrameKind::Command, volts.len(), -10.0, 10.0);
    assert_eq!(d.channels(), 8);
    let mut out = [0f32; 8];
    d.decode(&command(1, &volts), &mut out).unwrap();
    for (o, v) in out.iter().zip(&volts) {
        assert_eq!(o.to_bits(), v.to_bits());
    }
    assert_eq!(d.clamped(), 0);
}

#[test]
fn outside_rejections_are_counted_and_a_sequence_reset_accepts_a_restarted_peer() {
    let mut d = FrameDecoder::new(FrameKind::Command, 1, -10.0, 10.0);
    assert_eq!((d.channels(), d.last_seq(), d.accepted()), (1, None, 0));
    d.reject(RejectReason::UnknownSource);
    d.reject(RejectReason::UnknownSource);
    assert_eq!(d.rejected().get(RejectReason::UnknownSource), 2);
    assert_eq!(d.rejected().total(), 2);
    let mut out = [0f32; 1];
    d.decode(&command(7, &[0.0]), &mut out).unwrap();
    d.decode(&command(8, &[0.0]), &mut out).unwrap();
    assert_eq!((d.last_seq(), d.accepted()), (Some(8), 2));
    assert_eq!(d.decode(&command(2, &[0.0]), &mut out), Err(RejectReason::Stale));
    d.reset_sequence();
    assert_eq!(d.last_seq(), None);
    d.decode(&command(2, &[0.0]), &mut out).unwrap();
    assert_eq!((d.last_seq(), d.accepted()), (Some(2), 3));
}

#[test]
fn a_frame_of_no_channels_is_exactly_the_28_byte_header_and_is_accepted() {
    let f = command(1, &[]);
    assert_eq!(f.len(), 28);
    let mut d = FrameDecoder::new(FrameKind::Command, 0, -10.0, 10.0);
    let h = d.decode(&f, &mut []).unwrap();
    assert_eq!((h.seq, h.channels, d.accepted()), (1, 0, 1));
    assert_eq!(d.decode(&f[..27], &mut []), Err(RejectReason::Truncated));
}
