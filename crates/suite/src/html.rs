//! The HTML report: one self-contained page (no scripts, no external resources) with a
//! summary table and, per case, inline SVG plots of each asserted signal with its
//! reference, the assertion windows and limits drawn, and the active faults shaded.

use crate::junit::xml_escape;
use crate::metrics::{Metric, axis_columns, column, figure};
use crate::runner::{CaseResult, SuiteResult, Verdict};
use hydrohil_model::FaultSpec;
use std::fmt::Write;

const W: f64 = 720.0;
const H: f64 = 220.0;
const L: f64 = 70.0; // left margin
const R: f64 = 12.0;
const T: f64 = 12.0;
const B: f64 = 28.0;

/// The HTML document of `r`.
pub fn html_report(r: &SuiteResult) -> String {
    let mut s = String::new();
    let title = xml_escape(&r.name);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>\n\
body{{font-family:sans-serif;margin:2em;color:#222}}table{{border-collapse:collapse}}\
td,th{{border:1px solid #ccc;padding:3px 8px;text-align:left}}.pass{{color:#1a7f37}}.fail{{color:#c62828}}\
.error{{color:#8e24aa}}svg{{display:block;margin:0.5em 0 1.5em 0}}code{{font-size:90%}}\n</style>\n</head>\n<body>\n"
    );
    let n = r.cases.len();
    let _ = writeln!(
        s,
        "<h1>{title}</h1>\n<p>{} — {} passed, {} failed, {} errors of {n} cases.</p>",
        xml_escape(&r.path.display().to_string()),
        n - r.failures() - r.errors(),
        r.failures(),
        r.errors()
    );
    let _ = writeln!(
        s,
        "<table id=\"summary\">\n<tr><th>case</th><th>verdict</th><th>detail</th></tr>"
    );
    for (i, c) in r.cases.iter().enumerate() {
        let (class, tag, detail) = verdict_cells(c);
        let _ = writeln!(
            s,
            "<tr><td><a href=\"#case{i}\">{}</a></td><td class=\"{class}\">{tag}</td><td>{}</td></tr>",
            xml_escape(&c.name),
            xml_escape(&detail)
        );
    }
    let _ = writeln!(s, "</table>");
    for (i, c) in r.cases.iter().enumerate() {
        case_section(&mut s, i, c);
    }
    let _ = writeln!(s, "</body>\n</html>");
    s
}

fn verdict_cells(c: &CaseResult) -> (&'static str, &'static str, String) {
    match &c.verdict {
        Verdict::Passed => ("pass", "PASS", String::new()),
        Verdict::Failed(m) => ("fail", "FAIL", m.clone()),
        Verdict::Error(m) => ("error", "ERROR", m.clone()),
    }
}

fn case_section(s: &mut String, i: usize, c: &CaseResult) {
    let (class, tag, _) = verdict_cells(c);
    let _ = writeln!(
        s,
        "<section class=\"case\" id=\"case{i}\">\n<h2>{} <span class=\"{class}\">{tag}</span></h2>",
        xml_escape(&c.name)
    );
    if c.expect == crate::spec::Expect::Fail {
        let _ = writeln!(s, "<p>expects an assertion to fail</p>");
    }
    if let Verdict::Error(m) = &c.verdict {
        let _ = writeln!(s, "<p class=\"error\">{}</p>", xml_escape(m));
    }
    if !c.faults.is_empty() {
        let _ = writeln!(s, "<p>faults:</p><ul>");
        for f in &c.faults {
            let _ = writeln!(s, "<li><code>{}</code></li>", xml_escape(&fault_text(f)));
        }
        let _ = writeln!(s, "</ul>");
    }
    if !c.asserts.is_empty() {
        let _ = writeln!(s, "<ul>");
        for a in &c.asserts {
            let (cl, t) = if a.holds { ("pass", "ok") } else { ("fail", "FAIL") };
            let _ = writeln!(
                s,
                "<li><span class=\"{cl}\">{t}</span> <code>{}</code> over [{}, {}] s</li>",
                xml_escape(&a.message()),
                a.assertion.window[0],
                a.assertion.window[1]
            );
        }
        let _ = writeln!(s, "</ul>");
    }
    let mut signals: Vec<&str> = Vec::new();
    for a in &c.asserts {
        if !signals.contains(&a.assertion.signal.as_str()) {
            signals.push(&a.assertion.signal);
        }
    }
    for sig in signals {
        plot(s, c, sig);
    }
    let _ = writeln!(s, "</section>");
}

fn fault_text(f: &FaultSpec) -> String {
    let mut t = format!("{} from {} s", f.label(), f.start);
    if f.end.is_finite() {
        let _ = write!(t, " to {} s", f.end);
    }
    if let Some(v) = f.value {
        let _ = write!(t, ", value {v}");
    }
    t
}

/// Which limits are drawn as horizontal lines: those in the signal's own unit, plus the
/// reference ± limit band of the error metrics.
fn plot(s: &mut String, c: &CaseResult, signal: &str) {
    let Some(col) = column(signal) else { return };
    let rows = &c.rows;
    if rows.is_empty() {
        return;
    }
    let rcol = axis_columns(signal).map(|(r, _)| r);
    let t1 = c.duration.max(rows.last().unwrap()[0]);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for r in rows {
        for v in [Some(r[col]), rcol.map(|k| r[k])].into_iter().flatten() {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    let asserts: Vec<_> = c
        .asserts
        .iter()
        .filter(|a| a.assertion.signal == signal)
        .collect();
    for a in &asserts {
        if matches!(a.assertion.metric, Metric::Max | Metric::Min | Metric::Final) {
            for v in [a.assertion.min, a.assertion.max].into_iter().flatten() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return;
    }
    if hi - lo < 1e-12 * hi.abs().max(1e-12) {
        lo -= 0.5;
        hi += 0.5;
    }
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let x = |t: f64| L + (t / t1) * (W - L - R);
    let y = |v: f64| T + (hi - v) / (hi - lo) * (H - T - B);
    let _ = writeln!(
        s,
        "<svg class=\"plot\" data-signal=\"{signal}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" viewBox=\"0 0 {W} {H}\" role=\"img\" aria-label=\"{signal}\">"
    );
    let _ = writeln!(
        s,
        "<rect x=\"{L}\" y=\"{T}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999\"/>",
        W - L - R,
        H - T - B
    );
    // faults
    for f in &c.faults {
        let (a, b) = (f.start.min(t1), f.end.min(t1));
        let _ = writeln!(
            s,
            "<rect class=\"fault\" x=\"{:.2}\" y=\"{T}\" width=\"{:.2}\" height=\"{}\" fill=\"#e53935\" fill-opacity=\"0.10\"><title>{}</title></rect>",
            x(a),
            (x(b) - x(a)).max(1.0),
            H - T - B,
            xml_escape(&fault_text(f))
        );
    }
    // windows
    for a in &asserts {
        let [w0, w1] = a.assertion.window;
        let _ = writeln!(
            s,
            "<rect class=\"window\" x=\"{:.2}\" y=\"{T}\" width=\"{:.2}\" height=\"{}\" fill=\"#1e88e5\" fill-opacity=\"0.12\" stroke=\"#1e88e5\" stroke-opacity=\"0.5\"><title>{}</title></rect>",
            x(w0),
            (x(w1) - x(w0)).max(1.0),
            H - T - B,
            xml_escape(&a.message())
        );
    }
    // traces
    if let Some(rc) = rcol {
        polyline(s, rows, rc, &x, &y, "#888", "4 3");
    }
    polyline(s, rows, col, &x, &y, "#111", "");
    // limits
    for a in &asserts {
        let [w0, w1] = a.assertion.window;
        let color = if a.holds { "#1a7f37" } else { "#c62828" };
        let m = a.assertion.metric;
        for v in [a.assertion.min, a.assertion.max].into_iter().flatten() {
            if matches!(m, Metric::Max | Metric::Min | Metric::Final) {
                let _ = writeln!(
                    s,
                    "<line class=\"limit\" x1=\"{:.2}\" x2=\"{:.2}\" y1=\"{:.2}\" y2=\"{:.2}\" stroke=\"{color}\" stroke-width=\"1.5\" stroke-dasharray=\"6 3\"/>",
                    x(w0),
                    x(w1),
                    y(v),
                    y(v)
                );
            } else if matches!(m, Metric::MaxAbsError)
                && let Some(rc) = rcol
            {
                // the band ref ± limit over the window
                for sign in [1.0, -1.0] {
                    let pts: Vec<String> = rows
                        .iter()
                        .filter(|r| r[0] >= w0 && r[0] <= w1 && r[rc].is_finite())
                        .map(|r| format!("{:.2},{:.2}", x(r[0]), y((r[rc] + sign * v).clamp(lo, hi))))
                        .collect();
                    let _ = writeln!(
                        s,
                        "<polyline class=\"limit\" points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1\" stroke-dasharray=\"6 3\"/>",
                        pts.join(" ")
                    );
                }
            }
        }
    }
    // axes labels
    for (v, anchor) in [(hi - pad, "start"), (lo + pad, "start")] {
        let _ = writeln!(
            s,
            "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\" text-anchor=\"end\" dominant-baseline=\"middle\" data-anchor=\"{anchor}\">{}</text>",
            L - 4.0,
            y(v),
            figure(v)
        );
    }
    for k in 0..=4 {
        let t = t1 * k as f64 / 4.0;
        let _ = writeln!(
            s,
            "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\" text-anchor=\"middle\">{t} s</text>",
            x(t),
            H - 8.0
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"12\" font-weight=\"bold\">{signal}</text>",
        L + 6.0,
        T + 14.0
    );
    let _ = writeln!(s, "</svg>");
}

fn polyline(
    s: &mut String,
    rows: &[hydrohil_sim::Row],
    col: usize,
    x: &impl Fn(f64) -> f64,
    y: &impl Fn(f64) -> f64,
    color: &str,
    dash: &str,
) {
    // at most ~1500 points per trace
    let step = rows.len().div_ceil(1500).max(1);
    let pts: Vec<String> = rows
        .iter()
        .step_by(step)
        .filter(|r| r[col].is_finite())
        .map(|r| format!("{:.2},{:.2}", x(r[0]), y(r[col])))
        .collect();
    if pts.is_empty() {
        return;
    }
    let dash = if dash.is_empty() {
        String::new()
    } else {
        format!(" stroke-dasharray=\"{dash}\"")
    };
    let _ = writeln!(
        s,
        "<polyline class=\"trace\" points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"1.2\"{dash}/>",
        pts.join(" ")
    );
}
