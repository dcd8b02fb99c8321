//! HIL test suites (`hydrohil test`): a suite file names a scenario and lists cases, each
//! with parameter overrides, faults and assertions over the recorded signals; cases run
//! offline in parallel and are judged into verdicts, a terminal summary, JUnit XML and a
//! self-contained HTML report. Formats: `docs/testing.md`.
//!
//! - [`Suite`]: the suite file, validated ([`Suite::load`]).
//! - [`metrics`]: the metrics over `run.csv` rows — the one implementation, for suites and
//!   any other consumer (a sweep).
//! - [`run_suite`], [`run_case`]: running and judging; [`summary`], [`junit_xml`],
//!   [`html_report`]: the reports.
#![deny(missing_docs)]

mod html;
mod junit;
pub mod metrics;
mod runner;
mod spec;

pub use html::html_report;
pub use junit::{junit_xml, xml_escape};
pub use runner::{
    AssertResult, CaseResult, SuiteResult, Verdict, case_dir_name, judge_case, read_run_csv, run_case,
    run_suite, run_suite_with, summary, verdict,
};
pub use spec::{Assertion, Case, Expect, Suite, SuiteError, check_metric};
