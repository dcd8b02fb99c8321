//! `hydrohil test SUITE.toml`: run a test suite's cases, print the verdicts, write JUnit
//! XML and an HTML report; exit 0 only if every case passed (docs/testing.md).

use anyhow::Context;
use hydrohil_suite::{Suite, case_dir_name, html_report, junit_xml, run_suite, run_suite_with, summary};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct TestArgs {
    /// The suite file (TOML; see docs/testing.md).
    pub suite: PathBuf,
    /// Write a JUnit XML report here.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write a self-contained HTML report here.
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
    /// Cases run in parallel (default: one per core).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub jobs: usize,
    /// Folder for each case's run.csv and faults.csv (one sub-folder per case).
    #[arg(long, value_name = "DIR", default_value = "out/test")]
    pub out: PathBuf,
}

/// Runs the suite; `Ok(false)` when some case did not pass.
pub fn run(a: TestArgs) -> anyhow::Result<bool> {
    let suite = Suite::load(&a.suite)?;
    let result = match &suite.controller {
        None => run_suite(&suite, a.jobs, Some(&a.out)),
        Some(cmd) => {
            // two processes per case: by default one case per two cores
            let jobs = if a.jobs > 0 {
                a.jobs
            } else {
                std::thread::available_parallelism().map_or(1, |n| n.get().div_ceil(2))
            };
            run_suite_with(&suite, jobs, |i, c| {
                let dir = a.out.join(case_dir_name(i, &c.name));
                crate::test_lockstep::run_case(c, cmd, &suite.scenario, &dir)
            })
        }
    };
    print!("{}", summary(&result));
    println!("run.csv and faults.csv of each case in {}", a.out.display());
    for (path, text) in [(&a.junit, junit_xml(&result)), (&a.html, html_report(&result))] {
        if let Some(p) = path {
            if let Some(d) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(d)
                    .with_context(|| format!("{}: cannot create the folder", d.display()))?;
            }
            std::fs::write(p, text).with_context(|| format!("{}: cannot write", p.display()))?;
            println!("wrote {}", p.display());
        }
    }
    Ok(result.passed())
}
