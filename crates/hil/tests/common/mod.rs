//! Shared helpers: the Figure 9 HIL scenario on the in-process loopback board.
#![allow(dead_code)]

use std::path::PathBuf;

use hydrohil_config::{Experiment, Override, load_experiment};
use hydrohil_hil::{HilPlant, PdController, ServeOptions, executive_config};
use hydrohil_rt::{ControllerLink, Executive, ExecutiveConfig, IoBoard, LoopbackPeer, open_board};
use hydrohil_sim::{Drive, Run};

pub fn scenario() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig9-hil.toml"
    ))
}

pub fn experiment(sets: &[&str]) -> Experiment {
    let mut o: Vec<Override> = vec![Override::parse("io.backend=loopback").unwrap()];
    o.extend(sets.iter().map(|s| Override::parse(s).unwrap()));
    load_experiment(&scenario(), &o, false).unwrap()
}

pub fn fast_config(exp: &Experiment) -> ExecutiveConfig {
    executive_config(
        exp,
        &ServeOptions {
            fast: true,
            ..ServeOptions::default()
        },
    )
    .unwrap()
}

pub type Exec = Executive<HilPlant, Box<dyn IoBoard>>;

pub fn build(exp: &Experiment, cfg: ExecutiveConfig) -> (Exec, LoopbackPeer, PdController) {
    let (board, peer) = open_board(&cfg.io).unwrap();
    let ctl = PdController::new(exp, &cfg.io).unwrap();
    let ex = Executive::new(cfg, HilPlant::new(exp).unwrap(), board).unwrap();
    (ex, peer.unwrap(), ctl)
}

/// Largest |HIL − offline| of θ1, θ2, xp over the run, and the final positions of both.
#[derive(Debug)]
pub struct Compare {
    pub max_err: [f64; 3],
    pub at: [f64; 3],
    pub hil_final: [f64; 3],
    pub off_final: [f64; 3],
    pub mode_mismatch_steps: u64,
    pub hil_modes: [f64; 3],
    pub off_modes: [f64; 3],
}

/// Closes the loop in-process: after step k the controller reads sensor frame k and, with
/// `delay = 0`, replies at once (applied at step k + 1: what lockstep does); with
/// `delay = d` its reply is held back d periods (a transport delay of d steps, as in
/// free-running real time). Compares against the offline runner step by step.
pub fn closed_loop(sets: &[&str], delay: usize) -> Compare {
    let exp = experiment(sets);
    let cfg = fast_config(&exp);
    let (mut ex, mut peer, mut ctl) = build(&exp, cfg);
    let mut off = Run::new(&exp, Drive::Controllers).unwrap();
    let n = off.total_steps();
    let mut s = vec![0f32; ctl.sensor_channels()];
    let mut queue: std::collections::VecDeque<(u64, f64, Vec<f32>)> = Default::default();
    let mut c = Compare {
        max_err: [0.0; 3],
        at: [0.0; 3],
        hil_final: [0.0; 3],
        off_final: [0.0; 3],
        mode_mismatch_steps: 0,
        hil_modes: [0.0; 3],
        off_modes: [0.0; 3],
    };
    for _ in 0..n {
        ex.step_once().unwrap();
        assert!(off.advance(&mut |_| {}).unwrap());
        let h = peer.recv_sensor(&mut s).expect("a sensor frame per step");
        let mut cmd = vec![0f32; ctl.command_channels()];
        ctl.update(h.sim_time, &s, &mut cmd);
        queue.push_back((h.seq, h.sim_time, cmd));
        if queue.len() > delay {
            let (seq, t, cmd) = queue.pop_front().unwrap();
            assert!(peer.send_command(seq, t, &cmd));
        }
        let a = ex.plant().model().outputs();
        let b = off.plant().outputs();
        for i in 0..3 {
            let e = (a.pos[i] - b.pos[i]).abs();
            if e > c.max_err[i] {
                c.max_err[i] = e;
                c.at[i] = a.t;
            }
        }
        if a.mode != b.mode {
            c.mode_mismatch_steps += 1;
        }
    }
    let a = ex.plant().model().outputs();
    let b = off.plant().outputs();
    c.hil_final = a.pos;
    c.off_final = b.pos;
    c.hil_modes = a.mode.map(|m| m.as_f64());
    c.off_modes = b.mode.map(|m| m.as_f64());
    assert_eq!(ex.stats().steps_done, n);
    assert_eq!(ex.watchdog().trips(), 0, "commands every period: no trip");
    c
}
