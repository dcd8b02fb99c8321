//! JUnit XML: one `<testsuite>` per suite, one `<testcase>` per case named by the case's
//! name, a failing case's first failing assertion in `<failure message=…>` and every
//! assertion's figure in its text. Nothing that varies from run to run (no timings, no
//! host names, no paths outside the suite's folder).

use crate::runner::{SuiteResult, Verdict};

/// Escapes text for XML attributes and content.
pub fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\t' | '\r') => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// The JUnit XML document of `r`.
pub fn junit_xml(r: &SuiteResult) -> String {
    use std::fmt::Write;
    let n = r.cases.len();
    let (f, e) = (r.failures(), r.errors());
    let name = xml_escape(&r.name);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<testsuites name=\"{name}\" tests=\"{n}\" failures=\"{f}\" errors=\"{e}\">"
    );
    let _ = writeln!(
        s,
        "  <testsuite name=\"{name}\" tests=\"{n}\" failures=\"{f}\" errors=\"{e}\" skipped=\"0\">"
    );
    for c in &r.cases {
        let cn = xml_escape(&c.name);
        let details: Vec<String> = c
            .asserts
            .iter()
            .map(|a| format!("{} {}", if a.holds { "ok  " } else { "FAIL" }, a.message()))
            .collect();
        let details = xml_escape(&details.join("\n"));
        match &c.verdict {
            Verdict::Passed => {
                let _ = writeln!(s, "    <testcase name=\"{cn}\" classname=\"{name}\">");
                if !details.is_empty() {
                    let _ = writeln!(s, "      <system-out>{details}</system-out>");
                }
                let _ = writeln!(s, "    </testcase>");
            }
            Verdict::Failed(m) => {
                let _ = writeln!(s, "    <testcase name=\"{cn}\" classname=\"{name}\">");
                let _ = writeln!(
                    s,
                    "      <failure message=\"{}\" type=\"assertion\">{details}</failure>",
                    xml_escape(m)
                );
                let _ = writeln!(s, "    </testcase>");
            }
            Verdict::Error(m) => {
                let _ = writeln!(s, "    <testcase name=\"{cn}\" classname=\"{name}\">");
                let _ = writeln!(
                    s,
                    "      <error message=\"{}\" type=\"run\">{}</error>",
                    xml_escape(m),
                    xml_escape(m)
                );
                let _ = writeln!(s, "    </testcase>");
            }
        }
    }
    let _ = writeln!(s, "  </testsuite>");
    let _ = writeln!(s, "</testsuites>");
    s
}
