//! `hydrohil-serial-mcu`: a host program playing the microcontroller of the serial bridge
//! (docs/hardware.md): it speaks the serial framing on its stdin/stdout (give it the master
//! of a pseudo-terminal whose slave is the target's `io.device`) with the `no_std` crate
//! `hydrohil-serial-frame`, exactly as firmware would, and in place of DACs, wires and
//! ADCs closes the loop with the scenario's PD controller.
//!
//! ```text
//! hydrohil-serial-mcu SCENARIO [--set KEY=VALUE]... [--noise N] [--seed S]
//! ```
//!
//! `--noise N` corrupts every N-th frame it sends — alternately one flipped bit and one
//! dropped byte, at positions drawn from a generator seeded by `--seed` (deterministic)
//! — to test that the target detects, counts and recovers from line noise. It answers a
//! re-sent (duplicate) sensor frame with its last reply again. It exits when the line
//! closes and prints one summary line on stderr:
//! `serial-mcu: replied R, resent D, injected I, rejected X`.

use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::FromRawFd;
use std::path::PathBuf;
use std::process::ExitCode;

use hydrohil_config::{Override, load_experiment};
use hydrohil_hil::{PdController, ServeOptions, executive_config};
use hydrohil_serial_frame::frame::{FrameDecoder, FrameKind, RejectReason};
use hydrohil_serial_frame::serial::{Deframer, MAX_WIRE_LEN, encode_serial};

struct Args {
    scenario: PathBuf,
    sets: Vec<Override>,
    noise: u64,
    seed: u64,
}

fn args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut a = Args {
        scenario: PathBuf::new(),
        sets: Vec::new(),
        noise: 0,
        seed: 1,
    };
    let num = |flag: &str, v: Option<String>| -> Result<u64, String> {
        let v = v.ok_or(format!("{flag} needs a value"))?;
        v.parse().map_err(|_| format!("{flag} {v}: not a whole number"))
    };
    while let Some(x) = it.next() {
        match x.as_str() {
            "--set" => {
                let v = it.next().ok_or("--set needs KEY=VALUE")?;
                a.sets.push(Override::parse(&v).map_err(|e| e.to_string())?);
            }
            "--noise" => a.noise = num("--noise", it.next())?,
            "--seed" => a.seed = num("--seed", it.next())?,
            _ if x.starts_with('-') => return Err(format!("unknown option {x}")),
            _ => a.scenario = PathBuf::from(x),
        }
    }
    if a.scenario.as_os_str().is_empty() {
        return Err("usage: hydrohil-serial-mcu SCENARIO [--set KEY=VALUE]... [--noise N] [--seed S]".into());
    }
    Ok(a)
}

/// xorshift64*: a small deterministic generator for the noise positions.
struct Rng(u64);
impl Rng {
    fn next(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 33) as usize % n
    }
}

struct Tx {
    out: File,
    wire: [u8; MAX_WIRE_LEN],
    sent: u64,
    noise: u64,
    injected: u64,
    rng: Rng,
}

impl Tx {
    fn reply(&mut self, seq: u64, t: f64, cmd: &[f32]) -> std::io::Result<()> {
        let n = encode_serial(FrameKind::Command, seq, t, 0, cmd, &mut self.wire)
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        self.sent += 1;
        let body = n - 1; // never corrupt the delimiter: one bad block per injection
        if self.noise > 0 && self.sent % self.noise == 0 {
            self.injected += 1;
            if self.injected % 2 == 1 {
                let bit = self.rng.next(body * 8);
                self.wire[bit / 8] ^= 1 << (bit % 8);
                self.out.write_all(&self.wire[..n])?;
            } else {
                let i = self.rng.next(body);
                self.out.write_all(&self.wire[..i])?;
                self.out.write_all(&self.wire[i + 1..n])?;
            }
        } else {
            self.out.write_all(&self.wire[..n])?;
        }
        Ok(())
    }
}

fn run() -> Result<String, String> {
    let a = args()?;
    let exp = load_experiment(&a.scenario, &a.sets, false).map_err(|e| e.to_string())?;
    let cfg = executive_config(&exp, &ServeOptions::default()).map_err(|e| e.to_string())?;
    let mut ctl = PdController::new(&exp, &cfg.io).map_err(|e| e.to_string())?;
    let mut sensor = vec![0f32; ctl.sensor_channels()];
    let mut cmd = vec![0f32; ctl.command_channels()];
    let mut deframer = Deframer::new();
    let mut dec = FrameDecoder::new(FrameKind::Sensor, ctl.sensor_channels(), f32::MIN, f32::MAX);
    // SAFETY: fd 0 and 1 are this process's line; the Files own them until exit.
    let (mut input, out) = unsafe { (File::from_raw_fd(0), File::from_raw_fd(1)) };
    let mut tx = Tx {
        out,
        wire: [0; MAX_WIRE_LEN],
        sent: 0,
        noise: a.noise,
        injected: 0,
        rng: Rng(a.seed.max(1)),
    };
    let (mut replied, mut resent, mut rejected) = (0u64, 0u64, 0u64);
    let mut last: Option<(u64, f64)> = None;
    let mut buf = [0u8; 1024];
    loop {
        let n = match input.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(_) => break, // EIO: the target closed the line
        };
        for &b in &buf[..n] {
            let r = match deframer.push(b) {
                None => continue,
                Some(Ok(body)) => dec.decode(body, &mut sensor),
                Some(Err(e)) => Err(e.reason()),
            };
            match r {
                Ok(h) => {
                    ctl.update(h.sim_time, &sensor, &mut cmd);
                    last = Some((h.seq, h.sim_time));
                    tx.reply(h.seq, h.sim_time, &cmd).map_err(|e| e.to_string())?;
                    replied += 1;
                }
                Err(RejectReason::Duplicate) => {
                    // The target re-sent a frame we answered: our reply was lost.
                    if let Some((seq, t)) = last {
                        tx.reply(seq, t, &cmd).map_err(|e| e.to_string())?;
                        resent += 1;
                    }
                }
                Err(_) => rejected += 1,
            }
        }
    }
    Ok(format!(
        "serial-mcu: replied {replied}, resent {resent}, injected {}, rejected {rejected}",
        tx.injected
    ))
}

fn main() -> ExitCode {
    match run() {
        Ok(s) => {
            eprintln!("{s}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("hydrohil-serial-mcu: {e}");
            ExitCode::FAILURE
        }
    }
}
