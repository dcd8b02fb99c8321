//! `hydrohil run`: an offline experiment to run.csv and the Figure 9 plots.

use crate::ScenarioArgs;
use anyhow::Context;
use hydrohil_sim::{CsvSink, Drive, Run, ValveTable};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output folder for run.csv, fig9.png and fig9.svg (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Drive the valves open loop from a CSV with columns t,u1,u2,u3 (linearly
    /// interpolated, sampled at the start of each step, last value held) instead of the
    /// scenario's controllers.
    #[arg(long, value_name = "U.csv")]
    pub valve_input: Option<PathBuf>,
    /// Do not draw the plots.
    #[arg(long)]
    pub no_plot: bool,
}

pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let exp = a.scenario.load()?;
    let drive = match &a.valve_input {
        Some(p) => Drive::Table(ValveTable::from_csv_path(p)?),
        None => Drive::Controllers,
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create the folder", a.out.display()))?;
    let csv_path = a.out.join("run.csv");
    let file = File::create(&csv_path).with_context(|| format!("{}: cannot create", csv_path.display()))?;
    let mut sink = CsvSink::new(BufWriter::new(file))?;

    // Ctrl-C / SIGTERM: finish the current step, flush the file, say so.
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }

    let mut run = Run::new(&exp, drive)?;
    let total = run.total_steps();
    // The readiness line: from here on SIGINT/SIGTERM stop the run with complete rows.
    eprintln!(
        "run: simulating {} s ({total} steps); Ctrl-C/SIGTERM stop it and keep the rows so far",
        exp.scenario.duration
    );
    let started = Instant::now();
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed}/{duration} simulating").unwrap(),
    );
    let mut write_err = None;
    let result = run.run(
        |row| {
            if let Err(e) = sink.write(row) {
                write_err.get_or_insert(e);
            }
        },
        |k| {
            // show a progress bar only for runs that take longer than a second
            if bar.is_hidden() && started.elapsed() > Duration::from_secs(1) {
                bar.set_draw_target(ProgressDrawTarget::stderr());
            }
            bar.set_position(k);
        },
        || stop.load(Ordering::Relaxed),
    );
    bar.finish_and_clear();
    let rows = sink.rows();
    sink.finish()
        .with_context(|| format!("{}: cannot write", csv_path.display()))?;
    if let Some(e) = write_err {
        return Err(e).with_context(|| format!("{}: cannot write", csv_path.display()));
    }
    let interrupted = stop.load(Ordering::Relaxed);
    let sim_t = run.plant().time();
    println!(
        "{}: {} steps of {} s ({:.3} s simulated) in {:.3} s; {rows} rows in {}",
        exp.scenario_path.display(),
        run.steps_done(),
        exp.scenario.solver.step,
        sim_t,
        started.elapsed().as_secs_f64(),
        csv_path.display()
    );
    if !run.faults().is_empty() {
        let p = a.out.join("faults.csv");
        let f = File::create(&p).with_context(|| format!("{}: cannot create", p.display()))?;
        hydrohil_sim::write_faults_csv(BufWriter::new(f), run.fault_events())
            .with_context(|| format!("{}: cannot write", p.display()))?;
        for e in run.fault_events() {
            println!("  t = {:>8.4} s  {} {}", e.t, e.label, e.state());
        }
        println!("wrote {}", p.display());
    }
    result?;
    if !a.no_plot {
        let table = hydrohil_plot::RunTable::from_csv_path(&csv_path)?;
        let title = exp.scenario.description.clone();
        for ext in ["png", "svg"] {
            let p = a.out.join(format!("fig9.{ext}"));
            hydrohil_plot::plot_fig9(&table, &p, title.as_deref())?;
            println!("wrote {}", p.display());
        }
    }
    if interrupted {
        anyhow::bail!(
            "interrupted at t = {sim_t:.3} s; {} holds the complete rows up to there",
            csv_path.display()
        );
    }
    Ok(())
}
