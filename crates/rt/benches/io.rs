//! Per-period I/O overhead: protocol encode/decode and one full board exchange (target
//! sends a sensor frame, controller receives it and replies, target drains the command)
//! over UDP on 127.0.0.1 and over the in-process loopback rings.
//!
//! Run: `cargo bench -p hydrohil-rt --bench io`

use std::net::SocketAddr;

use divan::{Bencher, black_box};
use hydrohil_rt::protocol::{FrameDecoder, FrameKind, MAX_FRAME_LEN, encode};
use hydrohil_rt::{ControllerLink, IoBoard, UdpBoard, UdpPeer, loopback_pair};

fn main() {
    divan::main();
}

#[divan::bench(args = [3, 16, 64])]
fn encode_frame(b: Bencher, n: usize) {
    let volts = vec![1.25f32; n];
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut seq = 0u64;
    b.bench_local(|| {
        seq += 1;
        encode(FrameKind::Sensor, seq, 0.5, 0, black_box(&volts), &mut buf).unwrap()
    });
}

#[divan::bench(args = [3, 16, 64])]
fn decode_frame(b: Bencher, n: usize) {
    let volts = vec![1.25f32; n];
    let mut buf = [0u8; MAX_FRAME_LEN];
    let len = encode(FrameKind::Command, 1, 0.5, 0, &volts, &mut buf).unwrap();
    let mut out = vec![0f32; n];
    let mut seq = 0u64;
    let mut dec = FrameDecoder::new(FrameKind::Command, n, -10.0, 10.0);
    b.bench_local(|| {
        seq += 1;
        buf[8..16].copy_from_slice(&seq.to_le_bytes());
        dec.decode(black_box(&buf[..len]), &mut out).unwrap()
    });
}

/// One period of I/O for a board with 12 sensor and 3 command channels.
fn exchange(b: Bencher, board: &mut dyn IoBoard, peer: &mut dyn ControllerLink) {
    let sensors = [0.5f32; 12];
    let mut s = [0f32; 12];
    let mut cmd = [0f32; 3];
    let mut seq = 0u64;
    b.bench_local(|| {
        board.send(seq, 0.0, 0, &sensors).unwrap();
        let h = peer.recv_sensor(&mut s).expect("sensor frame delivered");
        peer.send_command(h.seq, h.sim_time, &[1.0, 2.0, 3.0]);
        let got = board.receive(&mut cmd).unwrap();
        assert!(got.is_some());
        seq += 1;
    });
}

#[divan::bench]
fn udp_exchange(b: Bencher) {
    let lo: SocketAddr = "127.0.0.1:0".parse().unwrap();
    let mut board = UdpBoard::open(lo, lo, 12, 3, [-10.0, 10.0]).unwrap();
    let mut peer = UdpPeer::open(lo, board.local_addr().unwrap(), 12).unwrap();
    board.set_peer(peer.local_addr().unwrap());
    exchange(b, &mut board, &mut peer);
}

#[divan::bench]
fn loopback_exchange(b: Bencher) {
    let (mut board, mut peer) = loopback_pair(12, 3, [-10.0, 10.0], 64).unwrap();
    exchange(b, &mut board, &mut peer);
}
