//! Runs docs/protocol_client.py against a UDP target in lockstep (skipped without python3).
mod common;

use std::net::{SocketAddr, UdpSocket};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;

use common::{Msd, fast_config};
use hydrohil_rt::{Executive, LockstepTimeoutPolicy, StopReason, UdpBoard};

#[test]
fn python_client_closes_the_loop_in_lockstep() {
    if Command::new("python3").arg("--version").output().is_err() {
        eprintln!("python3 not found: skipped");
        return;
    }
    const N: u64 = 3000;
    let lo: SocketAddr = "127.0.0.1:0".parse().unwrap();
    // A free port for the client (bound and released; racy only in theory on loopback).
    let client = UdpSocket::bind(lo).unwrap().local_addr().unwrap();
    let board = UdpBoard::open(lo, client, 2, 1, [-10.0, 10.0]).unwrap();
    let target = board.local_addr().unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/protocol_client.py");
    let child = Command::new("python3")
        .arg(script)
        .args(["--target", &target.to_string(), "--bind", &client.to_string()])
        .args(["--steps", &N.to_string(), "--timeout", "10"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Give the interpreter time to bind before the first sensor frame; lockstep absorbs it.
    let mut cfg = fast_config(1e-3, N as f64 * 1e-3);
    cfg.io.lockstep = true;
    cfg.io.lockstep_timeout = 10.0;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    let mut ex = Executive::new(cfg, Msd::new(1e-3), board).unwrap();
    // Sensor frame 0 may go out before the interpreter has bound its socket: the lockstep
    // re-send (io.lockstep_resend) repeats it until the client answers.
    use hydrohil_rt::IoBoard;
    let r = ex.run(&AtomicBool::new(false));
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{r}\n{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(r.reason, StopReason::Completed);
    assert_eq!(r.stats.steps_done, N);
    assert_eq!(r.link.rx_accepted, N - 1);
    assert!(out.status.success());
    assert!(
        stdout.contains(&format!("replied to {N} sensor frames")),
        "{stdout}"
    );
    let x = ex.plant().x;
    assert!((x - 1.0 / 6.0).abs() < 0.02, "closed loop settled: x = {x}");
    let _ = ex.board().counters();
}
