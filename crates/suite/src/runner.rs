//! Running cases: offline in parallel (rayon), each to its own `run.csv` and
//! `faults.csv`, and judging their assertions.

use crate::metrics::{MetricError, compute, figure};
use crate::spec::{Assertion, Case, Expect, Suite};
use hydrohil_model::FaultSpec;
use hydrohil_model::fault::FaultEvent;
use hydrohil_sim::{CsvSink, Drive, Row, Run, write_faults_csv};
use rayon::prelude::*;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// One assertion's measured figure and verdict.
#[derive(Debug, Clone)]
pub struct AssertResult {
    /// The assertion.
    pub assertion: Assertion,
    /// The measured figure, or why there is none (a failed assertion).
    pub measured: Result<f64, MetricError>,
    /// Whether it holds.
    pub holds: bool,
}

impl AssertResult {
    /// Judges `a` over `rows`.
    pub fn judge(a: &Assertion, rows: &[Row]) -> AssertResult {
        let measured = compute(rows, &a.signal, a.metric, a.window, a.band);
        let holds = match &measured {
            Ok(v) => !v.is_nan() && a.min.is_none_or(|m| *v >= m) && a.max.is_none_or(|m| *v <= m),
            Err(_) => false,
        };
        AssertResult {
            assertion: a.clone(),
            measured,
            holds,
        }
    }

    /// `theta1 max_abs_error 0.7830 > max 0.01`: the signal, the metric, the measured
    /// figure (4 significant digits) and the limit it breaks or keeps, in SI units.
    pub fn message(&self) -> String {
        let a = &self.assertion;
        let head = format!("{} {}", a.signal, a.metric.name());
        let v = match &self.measured {
            Ok(v) => *v,
            Err(e) => return format!("{head}: {e}"),
        };
        let f = figure(v);
        let lim = |x: f64| {
            let s = format!("{x}");
            if s.len() > 10 { format!("{x:e}") } else { s }
        };
        match (a.min, a.max) {
            (Some(lo), _) if v < lo || v.is_nan() => format!("{head} {f} < min {}", lim(lo)),
            (_, Some(hi)) if v > hi || v.is_nan() => format!("{head} {f} > max {}", lim(hi)),
            (Some(lo), Some(hi)) => format!("{head} {f} in [min {}, max {}]", lim(lo), lim(hi)),
            (Some(lo), None) => format!("{head} {f} ≥ min {}", lim(lo)),
            (None, Some(hi)) => format!("{head} {f} ≤ max {}", lim(hi)),
            (None, None) => format!("{head} {f}"),
        }
    }
}

/// A case's verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// It passed.
    Passed,
    /// It failed: the first failing assertion's message (or, for `expect = "fail"`,
    /// why it did not fail).
    Failed(String),
    /// It could not run to the end (the simulation diverged, a file could not be written).
    Error(String),
}

/// What one case did.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The case's name.
    pub name: String,
    /// What it expected.
    pub expect: Expect,
    /// Its verdict.
    pub verdict: Verdict,
    /// Each assertion's figure and verdict.
    pub asserts: Vec<AssertResult>,
    /// The recorded rows.
    pub rows: Vec<Row>,
    /// The faults it ran with.
    pub faults: Vec<FaultSpec>,
    /// The faults switching on and off.
    pub events: Vec<FaultEvent>,
    /// The folder with its run.csv and faults.csv, if written.
    pub dir: Option<PathBuf>,
    /// The run's duration [s].
    pub duration: f64,
}

impl CaseResult {
    /// Whether it passed.
    pub fn passed(&self) -> bool {
        self.verdict == Verdict::Passed
    }
}

/// A suite's results, in case order.
#[derive(Debug, Clone)]
pub struct SuiteResult {
    /// The suite's name.
    pub name: String,
    /// The suite file.
    pub path: PathBuf,
    /// Per case.
    pub cases: Vec<CaseResult>,
}

impl SuiteResult {
    /// Whether every case passed.
    pub fn passed(&self) -> bool {
        self.cases.iter().all(CaseResult::passed)
    }

    /// Cases that failed (not counting errors).
    pub fn failures(&self) -> usize {
        self.cases
            .iter()
            .filter(|c| matches!(c.verdict, Verdict::Failed(_)))
            .count()
    }

    /// Cases that could not run.
    pub fn errors(&self) -> usize {
        self.cases
            .iter()
            .filter(|c| matches!(c.verdict, Verdict::Error(_)))
            .count()
    }
}

/// A folder name for case `i` named `name`: `03-pump-loses-half-its-pressure`.
pub fn case_dir_name(i: usize, name: &str) -> String {
    let mut s = format!("{:02}-", i + 1);
    let mut dash = false;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(c.to_ascii_lowercase());
            dash = false;
        } else if !dash {
            s.push('-');
            dash = true;
        }
    }
    s.trim_end_matches('-').to_string()
}

/// The verdict of a case from its assertions.
pub fn verdict(expect: Expect, asserts: &[AssertResult]) -> Verdict {
    let failing = asserts.iter().find(|a| !a.holds);
    match (expect, failing) {
        (Expect::Pass, None) => Verdict::Passed,
        (Expect::Pass, Some(a)) => Verdict::Failed(a.message()),
        (Expect::Fail, Some(_)) => Verdict::Passed,
        (Expect::Fail, None) => Verdict::Failed(format!(
            "expected an assertion to fail, all held: {}",
            asserts
                .iter()
                .map(AssertResult::message)
                .collect::<Vec<_>>()
                .join("; ")
        )),
    }
}

/// Judges `case` from its recorded `rows` (`ran`: whether the run finished, else why not).
pub fn judge_case(
    case: &Case,
    rows: Vec<Row>,
    events: Vec<FaultEvent>,
    dir: Option<&Path>,
    ran: Result<(), String>,
) -> CaseResult {
    let mut result = CaseResult {
        name: case.name.clone(),
        expect: case.expect,
        verdict: Verdict::Passed,
        asserts: Vec::new(),
        rows,
        faults: case.faults.clone(),
        events,
        dir: dir.map(Path::to_path_buf),
        duration: case.experiment.scenario.duration,
    };
    match ran {
        Err(e) => result.verdict = Verdict::Error(e),
        Ok(()) => {
            result.asserts = case
                .asserts
                .iter()
                .map(|a| AssertResult::judge(a, &result.rows))
                .collect();
            result.verdict = verdict(case.expect, &result.asserts);
        }
    }
    result
}

/// Reads a `run.csv` (as written by `hydrohil run` or `hydrohil serve`) into rows.
pub fn read_run_csv(path: &Path) -> Result<Vec<Row>, String> {
    let ctx = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut r = csv::Reader::from_path(path).map_err(|e| ctx(&e))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| ctx(&e))?
        .iter()
        .map(str::to_string)
        .collect();
    if header != hydrohil_sim::COLUMNS {
        return Err(ctx(&"not a run.csv: unexpected columns"));
    }
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| ctx(&e))?;
        let mut row = [0.0; hydrohil_sim::N_COLUMNS];
        for (v, s) in row.iter_mut().zip(rec.iter()) {
            *v = s.parse().map_err(|e| ctx(&e))?;
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Simulates `case` offline; writes `dir/run.csv` and `dir/faults.csv` when `dir` is given.
pub fn run_case(case: &Case, dir: Option<&Path>) -> CaseResult {
    let mut rows = Vec::new();
    let mut events = Vec::new();
    let ran = Run::with_faults(&case.experiment, Drive::Controllers, &case.faults)
        .map_err(|e| e.to_string())
        .and_then(|mut run| {
            let r = run.run(|row| rows.push(*row), |_| {}, || false);
            events = run.fault_events().to_vec();
            r.map_err(|e| e.to_string())
        });
    let written = match dir {
        Some(dir) => write_files(dir, &rows, &events),
        None => Ok(()),
    };
    judge_case(case, rows, events, dir, written.and(ran))
}

fn write_files(dir: &Path, rows: &[Row], events: &[FaultEvent]) -> Result<(), String> {
    let ctx = |p: &Path, e: &dyn std::fmt::Display| format!("{}: {e}", p.display());
    std::fs::create_dir_all(dir).map_err(|e| ctx(dir, &e))?;
    let p = dir.join("run.csv");
    let f = File::create(&p).map_err(|e| ctx(&p, &e))?;
    let mut sink = CsvSink::new(BufWriter::new(f)).map_err(|e| ctx(&p, &e))?;
    for r in rows {
        sink.write(r).map_err(|e| ctx(&p, &e))?;
    }
    sink.finish().map_err(|e| ctx(&p, &e))?;
    let p = dir.join("faults.csv");
    let f = File::create(&p).map_err(|e| ctx(&p, &e))?;
    write_faults_csv(BufWriter::new(f), events).map_err(|e| ctx(&p, &e))?;
    Ok(())
}

/// Runs every case offline on `jobs` threads (0: one per core), writing each case's files
/// under `out` when given. Results are in case order whatever the scheduling.
pub fn run_suite(suite: &Suite, jobs: usize, out: Option<&Path>) -> SuiteResult {
    run_suite_with(suite, jobs, |i, c| {
        let dir = out.map(|o| o.join(case_dir_name(i, &c.name)));
        run_case(c, dir.as_deref())
    })
}

/// Runs every case with `run(index, case)` on `jobs` threads (0: one per core); results
/// in case order.
pub fn run_suite_with(
    suite: &Suite,
    jobs: usize,
    run: impl Fn(usize, &Case) -> CaseResult + Sync,
) -> SuiteResult {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .expect("a thread pool");
    let cases = pool.install(|| {
        suite
            .cases
            .par_iter()
            .enumerate()
            .map(|(i, c)| run(i, c))
            .collect()
    });
    SuiteResult {
        name: suite.name.clone(),
        path: suite.path.clone(),
        cases,
    }
}

/// The terminal summary: one line per case, then the totals.
pub fn summary(r: &SuiteResult) -> String {
    use std::fmt::Write;
    let label = |c: &CaseResult| match c.expect {
        Expect::Fail => format!("{} (expect fail)", c.name),
        Expect::Pass => c.name.clone(),
    };
    let w = r
        .cases
        .iter()
        .map(|c| label(c).chars().count())
        .max()
        .unwrap_or(4);
    let mut s = String::new();
    let _ = writeln!(s, "{}: {}", r.path.display(), r.name);
    for c in &r.cases {
        let (tag, detail) = match &c.verdict {
            Verdict::Passed => ("PASS", String::new()),
            Verdict::Failed(m) => ("FAIL", m.clone()),
            Verdict::Error(m) => ("ERROR", m.replace('\n', " ")),
        };
        let l = label(c);
        let line = format!("  {tag:<5}  {l}{}  {detail}", " ".repeat(w - l.chars().count()));
        let _ = writeln!(s, "{}", line.trim_end());
    }
    let n = r.cases.len();
    let _ = writeln!(
        s,
        "{} passed, {} failed, {} errors of {n} cases",
        n - r.failures() - r.errors(),
        r.failures(),
        r.errors()
    );
    s
}
