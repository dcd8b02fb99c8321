//! `hydrohil`: the command-line front-end (run, plot, bench, check).

mod bench;
mod check;
mod controller;
mod ctl;
mod fmu;
mod io;
mod plot;
mod run;
mod serve;
mod sweep;
mod test;
mod test_lockstep;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Real-time simulator of a hydraulic SCARA manipulator for hardware-in-the-loop testing.
#[derive(Parser)]
#[command(name = "hydrohil", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// Options shared by the commands that load a scenario.
#[derive(clap::Args, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML; see docs/config.md).
    #[arg(default_value = "scenarios/fig9.toml")]
    pub scenario: PathBuf,
    /// Override any plant or scenario key, e.g. --set solver.step=1e-4 or
    /// --set valve.spool.enabled=false (repeatable; same validation as the files).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run even if the step exceeds the estimated stability limit of RK4.
    #[arg(long)]
    pub force: bool,
}

impl ScenarioArgs {
    /// Loads and validates the experiment.
    pub fn load(&self) -> anyhow::Result<hydrohil_config::Experiment> {
        let overrides = self
            .set
            .iter()
            .map(|s| hydrohil_config::Override::parse(s))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(hydrohil_config::load_experiment(
            &self.scenario,
            &overrides,
            self.force,
        )?)
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario offline; write DIR/run.csv and the Figure 9 plots DIR/fig9.png, DIR/fig9.svg.
    Run(run::RunArgs),
    /// Re-plot a run.csv as the Figure 9 panels (PNG or SVG by extension).
    Plot(plot::PlotArgs),
    /// Time the model step on this machine: ns per step and real-time factor.
    Bench(bench::BenchArgs),
    /// Validate a scenario and its plant and print the step-size stability estimate.
    Check(ScenarioArgs),
    /// Run the real-time HIL target: the manipulator in the hydrohil-rt loop, exchanging
    /// analog-style frames with a controller over the scenario's [io] board (docs/hil.md).
    Serve(serve::ServeArgs),
    /// Run a controller under test against a `hydrohil serve` target (docs/hil.md).
    Controller(controller::ControllerArgs),
    /// Valve identification: k1..k5 from a data sheet or measured points, static
    /// characteristics and the spool's frequency response (see crates/valve-id/README.md).
    Valve(Box<hydrohil_valve_id::cli::ValveArgs>),
    /// Export the plant as an FMI 3.0 or 2.0 co-simulation FMU with the plant file's values (docs/fmu.md).
    Fmu(fmu::FmuArgs),
    /// Run a test suite: cases with faults and assertions, verdicts, JUnit XML and HTML
    /// reports; exit code 0 only if every case passed (docs/testing.md).
    Test(test::TestArgs),
    /// Control a running `hydrohil serve --api` target: status, start/stop/reset, parameters,
    /// signals, live values, recordings (docs/api.yaml).
    Ctl(ctl::CtlArgs),
    /// Real I/O hardware: `io probe DEVICE` lists a Comedi device's subdevices, channels
    /// and ranges (docs/hardware.md; needs a build with `--features comedi`).
    Io(io::IoArgs),
    /// Sweep a grid or a seeded Monte Carlo sample over plant and scenario keys, scored with
    /// the metrics of `hydrohil test`: DIR/results.csv, results.parquet, plots (docs/sweep.md);
    /// `--shard I/N` and `sweep merge` for clusters (docs/scaling.md).
    Sweep(sweep::SweepArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Run(a) => run::run(a),
        Cmd::Plot(a) => plot::run(a),
        Cmd::Bench(a) => bench::run(a),
        Cmd::Check(a) => check::run(a),
        Cmd::Serve(a) => serve::run(a),
        Cmd::Controller(a) => controller::run(a),
        Cmd::Valve(a) => hydrohil_valve_id::cli::run(*a),
        Cmd::Fmu(a) => fmu::run(a),
        Cmd::Ctl(a) => ctl::run(a),
        Cmd::Io(a) => io::run(a),
        Cmd::Sweep(a) => sweep::run(a),
        Cmd::Test(a) => match test::run(a) {
            Ok(true) => Ok(()),
            Ok(false) => std::process::exit(1),
            Err(e) => Err(e),
        },
    };
    if let Err(e) = result {
        eprint!("{}", error_report(&e));
        std::process::exit(2);
    }
}

/// `error: …` and one `caused by: …` line per cause in the chain, leaving out a cause
/// whose text an earlier message already shows (errors such as `cannot read: {os error}`
/// both print their source and return it from `source()`).
fn error_report(e: &anyhow::Error) -> String {
    let mut shown = e.to_string();
    let mut out = format!("error: {shown}\n");
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !shown.contains(&c) {
            out.push_str(&format!("  caused by: {c}\n"));
            shown.push('\n');
            shown.push_str(&c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::error_report;
    use anyhow::Context;

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory");
        let e = hydrohil_config::ConfigError::Io {
            path: "nosuch.toml".into(),
            source: io,
        };
        assert_eq!(
            error_report(&anyhow::Error::from(e)),
            "error: nosuch.toml: cannot read: No such file or directory\n"
        );
        // a context that does not repeat its cause keeps it
        let e = Err::<(), _>(std::io::Error::other("disk full"))
            .context("out/run.csv")
            .unwrap_err();
        assert_eq!(error_report(&e), "error: out/run.csv\n  caused by: disk full\n");
    }
}
