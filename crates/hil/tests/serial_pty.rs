//! The Figure 9 loop closed over a real serial line: the target's serial board opens the
//! slave of a pseudo-terminal pair like `/dev/ttyACM0`, and a separate process
//! (`hydrohil-serial-mcu`, built on the `no_std` framing crate as firmware would be)
//! plays the microcontroller on the master, closing the loop with the PD controller.
//! In lockstep the run equals the in-process loopback run (`InLoopPd`) bit for bit —
//! the frames carry the same f32 volts, so there is not even a quantisation difference
//! to allow for — and line noise injected by the microcontroller (flipped bits, dropped
//! bytes) is caught by the CRC/COBS checks, counted by reason, and recovered from by the
//! lockstep re-send, without a stall or a timeout.
mod common;

use std::io::Read;
use std::process::{Command, Stdio};

use hydrohil_hil::{HilPlant, InLoopPd, ServeOptions, executive_config};
use hydrohil_rt::serial::pty_pair;
use hydrohil_rt::{Executive, IoBoard, RejectReason, open_board};

const STEPS: usize = 4000;

const SETS: [&str; 4] = [
    "io.backend=serial",
    "io.baud=4000000",
    "io.lockstep=true",
    "io.lockstep_resend=0.005",
];

/// Positions after every step of the loopback run with the in-loop PD controller.
fn loopback_positions() -> Vec<[u64; 3]> {
    let exp = common::experiment(&[]);
    let (mut ex, peer, ctl) = common::build(&exp, common::fast_config(&exp));
    InLoopPd::new(ctl, peer).install(&mut ex);
    (0..STEPS)
        .map(|_| {
            ex.step_once().unwrap();
            ex.plant().model().outputs().pos.map(f64::to_bits)
        })
        .collect()
}

struct SerialRun {
    pos: Vec<[u64; 3]>,
    counters: hydrohil_rt::LinkCounters,
    resends: u64,
    timeouts: u64,
    mcu: String,
}

fn serial_run(noise: u64) -> SerialRun {
    let o: Vec<_> = SETS
        .iter()
        .map(|s| hydrohil_config::Override::parse(s).unwrap())
        .collect();
    let exp = hydrohil_config::load_experiment(&common::scenario(), &o, false).unwrap();
    let mut cfg = executive_config(
        &exp,
        &ServeOptions {
            fast: true,
            ..ServeOptions::default()
        },
    )
    .unwrap();
    let (master, slave) = pty_pair().unwrap();
    cfg.io.device = slave;
    // The board opens the slave first (raw mode, before any byte flows).
    let (board, none) = open_board(&cfg.io).unwrap();
    assert!(none.is_none());
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hydrohil-serial-mcu"));
    cmd.arg(common::scenario());
    for s in SETS {
        cmd.args(["--set", s]);
    }
    let mut child = cmd
        .args(["--noise", &noise.to_string(), "--seed", "7"])
        .stdin(Stdio::from(master.try_clone().unwrap()))
        .stdout(Stdio::from(master))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(cmd); // our copies of the master: only the child holds it now
    let mut ex = Executive::new(cfg, HilPlant::new(&exp).unwrap(), board).unwrap();
    let pos = (0..STEPS)
        .map(|_| {
            ex.step_once().unwrap();
            ex.plant().model().outputs().pos.map(f64::to_bits)
        })
        .collect();
    let counters = ex.board().counters();
    let (resends, timeouts) = (ex.stats().lockstep_resends, ex.stats().lockstep_timeouts);
    drop(ex); // closes the slave: the microcontroller sees the line close and exits
    let mut mcu = String::new();
    child.stderr.take().unwrap().read_to_string(&mut mcu).unwrap();
    assert!(child.wait().unwrap().success(), "{mcu}");
    SerialRun {
        pos,
        counters,
        resends,
        timeouts,
        mcu,
    }
}

fn field(line: &str, name: &str) -> u64 {
    line.split(&format!("{name} "))
        .nth(1)
        .and_then(|r| r.split([',', '\n']).next())
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no `{name} N` in {line:?}"))
}

fn first_difference(a: &[[u64; 3]], b: &[[u64; 3]]) -> Option<usize> {
    a.iter().zip(b).position(|(x, y)| x != y)
}

#[test]
fn lockstep_over_a_pty_equals_the_loopback_run() {
    let reference = loopback_positions();
    let r = serial_run(0);
    println!("{}", r.mcu);
    assert_eq!(first_difference(&r.pos, &reference), None, "serial vs loopback");
    assert_eq!(r.timeouts, 0);
    let c = r.counters;
    // No line errors; the only rejections are duplicate replies to a sensor frame the
    // target re-sent because the reply was slow (a loaded machine), at most one per re-send.
    let dup = c.rejected.get(RejectReason::Duplicate);
    assert_eq!(c.rejected.total(), dup, "{c:?}");
    assert!(dup <= r.resends, "{c:?}, {} resends", r.resends);
    assert_eq!(
        c.rx_accepted,
        STEPS as u64 - 1,
        "one reply per sensor frame but the last"
    );
    assert_eq!(c.tx_frames, STEPS as u64 + r.resends);
    assert_eq!(field(&r.mcu, "injected"), 0);
    assert_eq!(field(&r.mcu, "rejected"), 0);
}

#[test]
fn line_noise_is_detected_counted_and_recovered_from() {
    let reference = loopback_positions();
    let r = serial_run(25);
    println!("{}\n{:?}, {} resends", r.mcu, r.counters, r.resends);
    let injected = field(&r.mcu, "injected");
    assert!(injected >= (STEPS as u64 - 1) / 25, "{}", r.mcu);
    let rj = r.counters.rejected;
    let caught = rj.get(RejectReason::BadCrc) + rj.get(RejectReason::BadFraming);
    // Each corrupted block is caught (a flipped bit that makes a 0x00 splits it in two).
    assert!(
        caught >= injected && caught <= 2 * injected,
        "{injected} injected, {rj:?}"
    );
    assert!(rj.get(RejectReason::BadCrc) > 0, "{rj:?}");
    // Nothing corrupted got through: the trajectory is still the loopback one, bit for bit.
    assert_eq!(
        first_difference(&r.pos, &reference),
        None,
        "noisy serial vs loopback"
    );
    // Recovered by re-sending, never by timing out.
    assert_eq!(r.timeouts, 0);
    assert!(
        r.resends >= injected,
        "{} resends for {injected} lost replies",
        r.resends
    );
    assert_eq!(r.counters.rx_accepted, STEPS as u64 - 1);
    assert!(field(&r.mcu, "resent") >= injected, "{}", r.mcu);
}
