//! Per-frame cost of the serial path: encode + CRC + COBS (what the target and the firmware
//! do per sent frame) and deframe + CRC + validate (per received frame), for the Figure 9
//! map (21 sensor channels, 6 command channels) and the largest frame (64 channels).

use criterion::{Criterion, criterion_group, criterion_main};
use hydrohil_serial_frame::frame::{FrameDecoder, FrameKind};
use hydrohil_serial_frame::serial::{Deframer, MAX_WIRE_LEN, encode_serial};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    for n in [6usize, 21, 64] {
        let volts: Vec<f32> = (0..n).map(|i| (i as f32 * 0.37).sin() * 9.0).collect();
        let mut wire = [0u8; MAX_WIRE_LEN];
        c.bench_function(&format!("encode_serial/{n}ch"), |b| {
            let mut seq = 0u64;
            b.iter(|| {
                seq += 1;
                black_box(
                    encode_serial(FrameKind::Sensor, seq, 1.25, 0, black_box(&volts), &mut wire).unwrap(),
                )
            })
        });
        c.bench_function(&format!("deframe_decode/{n}ch"), |b| {
            let mut frames = Vec::new();
            for seq in 1..=1024u64 {
                let k = encode_serial(FrameKind::Sensor, seq, 1.25, 0, &volts, &mut wire).unwrap();
                frames.push(wire[..k].to_vec());
            }
            let mut d = Deframer::new();
            let mut dec = FrameDecoder::new(FrameKind::Sensor, n, -10.0, 10.0);
            let mut out = vec![0f32; n];
            let mut i = 0usize;
            b.iter(|| {
                if i % frames.len() == 0 {
                    dec.reset_sequence();
                }
                let f = &frames[i % frames.len()];
                i += 1;
                let mut ok = false;
                for &byte in f {
                    if let Some(Ok(body)) = d.push(byte) {
                        ok = dec.decode(body, &mut out).is_ok();
                    }
                }
                black_box(ok)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
