//! Plant and scenario TOML with `--set` overrides (hydrohil-config).
//!
//! Input: `plant text \0 scenario text \0 one --set argument per line` (missing parts are
//! empty). Seeds: the shipped `plants/scara.toml` and `scenarios/fig9.toml`.
//!
//! Invariants, beyond "no panic":
//! - a malformed `--set` is an error that starts with `--set <argument>:`;
//! - every error names its source first: the file (`plants/f.toml: `, `scenarios/f.toml: `)
//!   or the `--set` argument;
//! - an accepted plant re-validates (`PlantParams::validate`) and builds a model
//!   (`Plant::new`); parsing the same input again gives the same result.

#![no_main]

use hydrohil_config::{Override, parse_plant, parse_scenario};
use hydrohil_model::Plant;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fn names_its_source(e: &str, file: &str) -> bool {
    let first = e.lines().next().unwrap_or("");
    first.starts_with(&format!("{file}: ")) || first.starts_with("--set ")
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut parts = text.splitn(3, '\0');
    let plant = parts.next().unwrap_or("");
    let scenario = parts.next().unwrap_or("");
    let sets = parts.next().unwrap_or("");
    let mut overrides = Vec::new();
    for line in sets.lines().filter(|l| !l.is_empty()).take(8) {
        match Override::parse(line) {
            Ok(o) => overrides.push(o),
            Err(e) => {
                let e = e.to_string();
                assert!(e.starts_with(&format!("--set {line}:")), "{e:?}");
            }
        }
    }
    let (pf, sf) = ("plants/f.toml", "scenarios/f.toml");
    match parse_plant(Path::new(pf), plant, &overrides) {
        Ok(p) => {
            assert!(p.validate().is_ok(), "an accepted plant must re-validate: {p:?}");
            if let Err(e) = Plant::new(&p, 5e-4) {
                panic!("a validated plant must build: {e}\n{p:?}");
            }
            assert_eq!(parse_plant(Path::new(pf), plant, &overrides).ok(), Some(p));
        }
        Err(e) => {
            let e = e.to_string();
            assert!(names_its_source(&e, pf), "{e:?}");
        }
    }
    match parse_scenario(Path::new(sf), scenario, &overrides) {
        Ok(s) => {
            assert!(s.duration.is_finite() && s.duration > 0.0);
            assert!(s.solver.step.is_finite() && s.solver.step > 0.0);
            for a in s.axis.as_array().into_iter().flatten() {
                let r = a.reference(0.0).expect("an accepted scenario's reference builds");
                let (p, v) = r.at(s.duration * 0.5);
                assert!(p.is_finite() && v.is_finite());
            }
        }
        Err(e) => {
            let e = e.to_string();
            assert!(names_its_source(&e, sf), "{e:?}");
        }
    }
});
