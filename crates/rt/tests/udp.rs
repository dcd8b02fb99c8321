mod common;

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::AtomicBool;
use std::thread;
use std::time::Duration;

use common::{Msd, fast_config, p_control};
use hydrohil_rt::protocol::{FrameKind, MAX_FRAME_LEN, encode};
use hydrohil_rt::{
    ControllerLink, Executive, LockstepTimeoutPolicy, RejectReason, StopReason, UdpBoard, UdpPeer,
};

fn lo() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

#[test]
fn udp_lockstep_loop_survives_injected_garbage() {
    const N: u64 = 2000;
    let mut board = UdpBoard::open(lo(), lo(), 2, 1, [-10.0, 10.0]).unwrap();
    let target = board.local_addr().unwrap();
    let mut peer = UdpPeer::open(lo(), target, 2).unwrap();
    board.set_peer(peer.local_addr().unwrap());
    let stranger = UdpSocket::bind(lo()).unwrap();

    let mut cfg = fast_config(1e-3, N as f64 * 1e-3);
    cfg.io.lockstep = true;
    cfg.io.lockstep_timeout = 5.0;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    cfg.io.backend = hydrohil_rt::Backend::Udp;

    let ctl = thread::spawn(move || {
        let mut s = [0f32; 2];
        let mut injected = 0u64;
        let mut buf = [0u8; MAX_FRAME_LEN];
        while let Some(h) = peer.recv_sensor_timeout(&mut s, Duration::from_secs(2)) {
            let u = [p_control(&s, 5.0)];
            if h.seq % 100 == 50 && h.seq < N - 1 {
                // Seven malformed datagrams before the real reply, each of a different kind.
                let n = encode(FrameKind::Command, h.seq, 0.0, 0, &u, &mut buf).unwrap();
                let good = buf[..n].to_vec();
                let mut bad_magic = good.clone();
                bad_magic[1] = b'?';
                peer.send_raw(&bad_magic);
                peer.send_raw(&good[..n - 3]); // truncated
                let mut extra = good.clone();
                extra.push(0);
                peer.send_raw(&extra); // oversized
                peer.send_raw(b"hello, target"); // bad magic (plain text)
                peer.send_command(h.seq - 1, 0.0, &u); // duplicate of the last applied
                peer.send_command(h.seq - 2, 0.0, &u); // stale
                peer.send_command(h.seq, 0.0, &[f32::NAN]); // non-finite
                stranger.send_to(&good, target).unwrap(); // unknown source
                injected += 1;
            }
            assert!(peer.send_command(h.seq, h.sim_time, &u));
        }
        injected
    });

    let mut ex = Executive::new(cfg, Msd::new(1e-3), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    println!("{r}");
    let x_end = ex.plant().x;
    drop(ex);
    let injected = ctl.join().unwrap();
    assert_eq!(injected, 20);
    assert_eq!(r.reason, StopReason::Completed);
    assert_eq!(r.stats.steps_done, N);
    assert_eq!(r.stats.lockstep_timeouts, 0);
    assert_eq!(r.link.rx_accepted, N - 1);
    let rej = r.link.rejected;
    assert_eq!(rej.get(RejectReason::BadMagic), 2 * injected);
    assert_eq!(rej.get(RejectReason::Truncated), injected);
    assert_eq!(rej.get(RejectReason::Oversized), injected);
    assert_eq!(rej.get(RejectReason::Duplicate), injected);
    assert_eq!(rej.get(RejectReason::Stale), injected);
    assert_eq!(rej.get(RejectReason::NonFinite), injected);
    assert_eq!(rej.get(RejectReason::UnknownSource), injected);
    assert_eq!(rej.total(), 8 * injected);
    assert_eq!(r.watchdog_trips, 0);
    assert!((r.sim_time - N as f64 * 1e-3).abs() < 1e-9);
    assert!(
        (x_end - 1.0 / 6.0).abs() < 0.01,
        "closed loop settled: x = {x_end}"
    );
}

#[test]
fn udp_board_drains_and_applies_only_the_newest_frame() {
    let mut board = UdpBoard::open(lo(), lo(), 1, 1, [-10.0, 10.0]).unwrap();
    let target = board.local_addr().unwrap();
    let mut peer = UdpPeer::open(lo(), target, 1).unwrap();
    board.set_peer(peer.local_addr().unwrap());
    use hydrohil_rt::IoBoard;
    let mut v = [0f32; 1];
    assert!(board.receive(&mut v).unwrap().is_none());
    for i in 0..10 {
        peer.send_command(i, 0.0, &[i as f32]);
    }
    thread::sleep(Duration::from_millis(5));
    let h = board.receive(&mut v).unwrap().unwrap();
    assert_eq!(h.seq, 9);
    assert_eq!(v[0], 9.0);
    assert_eq!(board.counters().rx_accepted, 10);
    // Nothing pending: held.
    assert!(board.receive(&mut v).unwrap().is_none());
    assert_eq!(v[0], 9.0);
    // Sending to a peer that is not listening does not fail the board.
    drop(peer);
    board.send(0, 0.0, 0, &[1.0]).unwrap();
    board.send(1, 0.0, 0, &[1.0]).unwrap();
    assert!(board.receive(&mut v).unwrap().is_none());
}
