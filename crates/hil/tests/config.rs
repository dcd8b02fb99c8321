//! The scenario's [rt] / [io] tables: defaults, overrides and errors naming file and key.
mod common;

use hydrohil_config::{Override, load_experiment};
use hydrohil_hil::{ServeOptions, executive_config};
use hydrohil_rt::{Backend, Pacing};

fn cfg_err(sets: &[&str]) -> String {
    let o: Vec<_> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let exp = load_experiment(&common::scenario(), &o, false).unwrap();
    executive_config(&exp, &ServeOptions::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn the_fig9_hil_scenario_reads_as_documented() {
    let exp = common::experiment(&["io.backend=udp"]);
    let opts = ServeOptions {
        lockstep: true,
        fast: true,
        duration: None,
        record: Some("x/run.csv".into()),
    };
    let c = executive_config(&exp, &opts).unwrap();
    assert_eq!(c.rt.period, exp.scenario.solver.step);
    assert_eq!(c.rt.duration, Some(16.0));
    assert_eq!(c.rt.pacing, Pacing::Fast);
    assert!(c.io.lockstep);
    assert_eq!(c.io.backend, Backend::Udp);
    assert_eq!((c.io.bits, c.io.volts, c.io.watchdog), (12, [-10.0, 10.0], 0.05));
    assert_eq!(c.io.bind.port(), 5600);
    assert_eq!(c.io.peer.port(), 5601);
    let outs: Vec<_> = c.io.outputs.iter().map(|c| c.signal.as_str()).collect();
    assert_eq!(&outs[..3], ["theta1", "theta2", "xp"]);
    assert_eq!(c.io.outputs[0].range, [0.0, 4.71]);
    assert_eq!(c.io.outputs[2].range, [0.0, 0.2]);
    let ins: Vec<_> = c.io.inputs.iter().map(|c| c.signal.as_str()).collect();
    assert_eq!(ins, ["u1", "u2", "u3"]);
    let r = c.rt.record.unwrap();
    assert_eq!((r.path.to_str().unwrap(), r.decimation), ("x/run.csv", 10));
    // --duration inf runs until stopped; without a record path nothing is recorded.
    let c = executive_config(
        &exp,
        &ServeOptions {
            duration: Some(f64::INFINITY),
            ..ServeOptions::default()
        },
    )
    .unwrap();
    assert_eq!((c.rt.duration, c.rt.record), (None, None));
}

#[test]
fn errors_name_the_file_and_the_key() {
    let e = cfg_err(&["rt.period=1e-3"]);
    assert!(
        e.contains("fig9-hil.toml") && e.contains("rt.period = 0.001") && e.contains("solver.step"),
        "{e}"
    );
    let e = cfg_err(&["io.bogus=1"]);
    assert!(
        e.contains("fig9-hil.toml") && e.contains("io") && e.contains("bogus"),
        "{e}"
    );
    let e = cfg_err(&["rt.pacing=sideways"]);
    assert!(e.contains("rt.pacing"), "{e}");
    let e = cfg_err(&["io.outputs=[{ signal = \"theta1\", range = [0.0] }]"]);
    assert!(e.contains("io.outputs[0].range"), "{e}");
    let e = cfg_err(&["rt.record.path=\"a.csv\""]);
    assert!(e.contains("rt.record.path"), "{e}");
    let e = cfg_err(&["rt.record.decimation=\"ten\""]);
    assert!(e.contains("rt.record.decimation"), "{e}");
    let e = cfg_err(&["io.watchdog=-1"]);
    assert!(e.contains("fig9-hil.toml") && e.contains("io.watchdog"), "{e}");
    // The period follows the solver step when omitted.
    let o: Vec<_> = ["solver.step=2.5e-4"]
        .iter()
        .map(|s| Override::parse(s).unwrap())
        .collect();
    let exp = load_experiment(&common::scenario(), &o, false).unwrap();
    assert_eq!(
        executive_config(&exp, &ServeOptions::default())
            .unwrap()
            .rt
            .period,
        2.5e-4
    );
}

#[test]
fn the_controller_needs_its_sensor_and_valve_channels() {
    let exp = common::experiment(&["io.outputs=[{ signal = \"theta1\", range = [0.0, 4.71] }]"]);
    let cfg = executive_config(&exp, &ServeOptions::default()).unwrap();
    let e = hydrohil_hil::PdController::new(&exp, &cfg.io)
        .unwrap_err()
        .to_string();
    assert!(e.contains("axis.theta2") && e.contains("io.outputs"), "{e}");
    let exp = common::experiment(&["io.outputs=[{ signal = \"thetaX\", range = [0.0, 4.71] }]"]);
    let cfg = executive_config(&exp, &ServeOptions::default()).unwrap();
    let e = hydrohil_hil::PdController::new(&exp, &cfg.io)
        .unwrap_err()
        .to_string();
    assert!(e.contains("thetaX") && e.contains("theta1, omega1"), "{e}");
}
