//! Proves the loop body (board exchange + watchdog + plant step + record push + stats +
//! live status) allocates nothing after configure.
mod common;

use hydrohil_rt::alloc_count::{CountingAllocator, count};
use std::net::SocketAddr;

use common::{Msd, fast_config};
use hydrohil_rt::{ControllerLink, Executive, RecorderConfig, UdpBoard, UdpPeer, loopback_pair};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn counter_works() {
    let (n, v) = count(|| vec![1u8; 10]);
    assert_eq!(n, 1);
    drop(v);
}

#[test]
fn loopback_loop_body_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = fast_config(1e-3, 10.0);
    cfg.rt.record = Some(RecorderConfig::new(dir.path().join("r.csv")));
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(1e-3), board).unwrap();
    let mut s = [0f32; 2];
    let (n, ()) = count(|| {
        for k in 0..3000u64 {
            // Commands for 1000 steps, silence (watchdog trips), commands again.
            if !(1000..2000).contains(&k) {
                peer.send_command(k, 0.0, &[3.0]);
            }
            ex.step_once().unwrap();
            while peer.recv_sensor(&mut s).is_some() {}
            let _ = ex.status().snapshot();
        }
    });
    assert_eq!(n, 0, "allocations in 3000 loop iterations");
    assert_eq!(ex.stats().steps_done, 3000);
    assert_eq!(ex.watchdog().trips(), 1);
    let rep = ex.finish_recorder().unwrap().unwrap();
    assert_eq!(rep.rows_written + rep.rows_dropped, 3000);
}

#[test]
fn udp_loop_body_does_not_allocate() {
    let lo: SocketAddr = "127.0.0.1:0".parse().unwrap();
    let mut board = UdpBoard::open(lo, lo, 2, 1, [-10.0, 10.0]).unwrap();
    let mut peer = UdpPeer::open(lo, board.local_addr().unwrap(), 2).unwrap();
    board.set_peer(peer.local_addr().unwrap());
    let mut ex = Executive::new(fast_config(1e-3, 10.0), Msd::new(1e-3), board).unwrap();
    let mut s = [0f32; 2];
    let (n, ()) = count(|| {
        for k in 0..2000u64 {
            peer.send_command(k, 0.0, &[3.0]);
            peer.send_raw(b"garbage");
            ex.step_once().unwrap();
            while peer.recv_sensor(&mut s).is_some() {}
        }
    });
    assert_eq!(n, 0, "allocations in 2000 UDP loop iterations");
    assert_eq!(ex.stats().steps_done, 2000);
}

#[test]
fn serial_loop_body_does_not_allocate() {
    let (master, slave) = hydrohil_rt::serial::pty_pair().unwrap();
    let board = hydrohil_rt::SerialBoard::open(&slave, 115_200, 2, 1, [-10.0, 10.0]).unwrap();
    let mut peer = hydrohil_rt::SerialPeer::from_fd(master, 2);
    let mut ex = Executive::new(fast_config(1e-3, 10.0), Msd::new(1e-3), board).unwrap();
    let mut s = [0f32; 2];
    let (n, ()) = count(|| {
        for k in 0..2000u64 {
            peer.send_command(k, 0.0, &[3.0]);
            peer.send_raw(&[0x13, 0x37, 0x00]); // line noise: a bad block
            ex.step_once().unwrap();
            while peer.recv_sensor(&mut s).is_some() {}
        }
    });
    assert_eq!(n, 0, "allocations in 2000 serial loop iterations");
    assert_eq!(ex.stats().steps_done, 2000);
    let c = hydrohil_rt::IoBoard::counters(ex.board());
    assert!(c.rejected.get(hydrohil_rt::RejectReason::BadFraming) > 0);
}
