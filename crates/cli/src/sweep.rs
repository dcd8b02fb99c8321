//! `hydrohil sweep`: a parameter sweep or Monte Carlo study, a shard of one, and
//! `hydrohil sweep merge` (docs/sweep.md, docs/scaling.md).

use hydrohil_sweep::{Options, Sweep, manifest, merge_dirs, parse_shard, run_sweep, write_outputs};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    merge: Option<SweepCmd>,
    /// Sweep file (TOML; see docs/sweep.md).
    #[arg(required = true)]
    sweep: Option<PathBuf>,
    /// Output folder for results.csv, results.parquet, shard.toml and plots/ (created if missing).
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Run only the cases with index % N == I (one task of a cluster array), e.g. 3/64.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Write each case's run.csv to DIR/runs/NNNNNN/.
    #[arg(long)]
    keep_runs: bool,
    /// Do not draw the summary plots.
    #[arg(long)]
    no_plot: bool,
}

#[derive(clap::Subcommand)]
enum SweepCmd {
    /// Merge shard folders of one sweep into the result one machine would have produced.
    Merge {
        /// The shards' output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Do not draw the summary plots.
        #[arg(long)]
        no_plot: bool,
    },
}

pub fn run(a: SweepArgs) -> anyhow::Result<()> {
    if let Some(SweepCmd::Merge { dirs, out, no_plot }) = a.merge {
        let (m, files) = merge_dirs(&dirs, &out, !no_plot)?;
        println!(
            "sweep merge: {} folders, {} cases of {} into {}",
            dirs.len(),
            m.rows,
            m.sweep,
            out.display()
        );
        for f in files {
            println!("wrote {}", f.display());
        }
        return Ok(());
    }
    let (path, out) = (a.sweep.expect("required"), a.out.expect("required"));
    let shard = match &a.shard {
        Some(s) => parse_shard(s)?,
        None => [0, 1],
    };
    let sweep = Sweep::load(&path)?;
    let n = hydrohil_sweep::shard_indices(sweep.n_cases(), shard).len() as u64;

    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(n), target);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} cases {elapsed} elapsed, ETA {eta}").unwrap(),
    );
    eprintln!(
        "sweep: {} cases ({} grid points × {} samples){}; Ctrl-C/SIGTERM stop it and keep the cases done",
        sweep.n_cases(),
        sweep.grid_points(),
        sweep.samples,
        if shard[1] > 1 {
            format!(", shard {}/{}: {n} of them", shard[0], shard[1])
        } else {
            String::new()
        }
    );
    let started = Instant::now();
    let keep = out.clone();
    let outcome = run_sweep(
        &sweep,
        &Options {
            jobs: a.jobs,
            shard,
            keep_runs: a.keep_runs.then_some(keep.as_path()),
            stop: &stop,
            progress: &|| bar.inc(1),
        },
    )?;
    bar.finish_and_clear();
    let secs = started.elapsed().as_secs_f64();
    let m = manifest(&sweep, shard, outcome.rows.len(), outcome.complete);
    let files = write_outputs(&out, &m, &outcome.rows, !a.no_plot)?;
    let mut counts = std::collections::BTreeMap::new();
    for r in &outcome.rows {
        *counts.entry(r.status.name()).or_insert(0u64) += 1;
    }
    let counts: Vec<String> = counts.iter().map(|(k, v)| format!("{v} {k}")).collect();
    println!(
        "{}: {} cases in {secs:.3} s ({}); {} plant steps ({:.3e} steps/s); {} stability estimates",
        path.display(),
        outcome.rows.len(),
        counts.join(", "),
        outcome.steps,
        outcome.steps as f64 / secs.max(1e-9),
        outcome.estimates
    );
    for f in files {
        println!("wrote {}", f.display());
    }
    if stop.load(Ordering::Relaxed) || !outcome.complete {
        anyhow::bail!(
            "interrupted: {} of {n} cases done; {} holds them (shard.toml says complete = false)",
            outcome.rows.len(),
            out.join("results.csv").display()
        );
    }
    Ok(())
}
