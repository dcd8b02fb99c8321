//! `hydrohil bench`: can this machine keep up? Times the model step.

use crate::ScenarioArgs;
use hydrohil_model::{Inputs, Plant};
use std::time::Instant;

#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Steps to time.
    #[arg(long, default_value_t = 2_000_000)]
    pub steps: u64,
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    let exp = a.scenario.load()?;
    let h = exp.scenario.solver.step;
    let mut plant = Plant::new(&exp.plant, h)?;
    // A slowly varying open-loop command that sweeps every valve through its range and
    // drives the axes into and out of their stops, like the Figure 9 experiment.
    let mut inputs = Inputs::default();
    let warm = (a.steps / 10).max(1000);
    let mut drive = |k: u64, plant: &mut Plant| -> anyhow::Result<()> {
        let t = k as f64 * h;
        inputs.u = [(0.7 * t).sin(), 0.5 * (1.1 * t).sin(), (0.9 * t).sin()];
        plant.step(&inputs)?;
        Ok(())
    };
    for k in 0..warm {
        drive(k, &mut plant)?;
    }
    let start = Instant::now();
    for k in 0..a.steps {
        drive(warm + k, &mut plant)?;
    }
    let elapsed = start.elapsed().as_secs_f64();
    let ns = elapsed * 1e9 / a.steps as f64;
    println!(
        "model step ({} states, spool dynamics {}): {ns:.1} ns/step over {} steps",
        if exp.plant.valve.spool.enabled { 18 } else { 12 },
        if exp.plant.valve.spool.enabled {
            "on"
        } else {
            "off"
        },
        a.steps
    );
    println!(
        "real-time factor at h = {h} s: {:.0}x (one core)",
        h / (ns * 1e-9)
    );
    Ok(())
}
