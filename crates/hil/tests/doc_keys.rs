//! docs/hil.md lists every `[rt]`, `[rt.record]` and `[io]` key: the list and the parser
//! agree both ways, every listed key is accepted by `hydrohil serve`'s configuration path,
//! and every literal default in the list is the parser's default. The same for the keys
//! of a channel's `comedi` table.

use std::collections::BTreeSet;

use hydrohil_config::{Override, load_experiment};
use hydrohil_hil::{ServeOptions, executive_config};
use hydrohil_rt::ExecutiveConfig;

fn doc() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/hil.md")).unwrap()
}

/// (key, default cell) of every row of the key table.
fn doc_rows() -> Vec<(String, String)> {
    doc()
        .lines()
        .filter(|l| l.starts_with("| `rt.") || l.starts_with("| `io."))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells[1].trim_matches('`').to_string(), cells[4].to_string())
        })
        .collect()
}

/// The fields serde accepts in a table, read from its unknown-field error.
fn accepted(toml_text: &str) -> Vec<String> {
    let e = toml::from_str::<ExecutiveConfig>(toml_text)
        .unwrap_err()
        .to_string();
    let list = e
        .split("expected one of")
        .nth(1)
        .or_else(|| e.split("expected").nth(1))
        .unwrap_or_else(|| panic!("no field list in: {e}"));
    let list = list.lines().next().unwrap();
    list.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

fn parser_keys() -> BTreeSet<String> {
    let mut k = BTreeSet::new();
    for f in accepted("[rt]\nzz_probe = 1\n") {
        k.insert(format!("rt.{f}"));
    }
    for f in accepted("[rt.record]\npath = \"x\"\nzz_probe = 1\n") {
        k.insert(format!("rt.record.{f}"));
    }
    for f in accepted("[io]\nzz_probe = 1\n") {
        k.insert(format!("io.{f}"));
    }
    k
}

#[test]
fn the_key_list_matches_the_parser_both_ways() {
    let doc: BTreeSet<String> = doc_rows().into_iter().map(|r| r.0).collect();
    let parser = parser_keys();
    assert!(parser.len() > 20, "{parser:?}");
    let missing: Vec<_> = parser.difference(&doc).collect();
    let extra: Vec<_> = doc.difference(&parser).collect();
    assert!(missing.is_empty(), "accepted but not in docs/hil.md: {missing:?}");
    assert!(extra.is_empty(), "in docs/hil.md but not accepted: {extra:?}");
}

/// A literal default cell: a TOML value in backticks.
fn literal(cell: &str) -> Option<String> {
    let v = cell.strip_prefix('`')?.strip_suffix('`')?;
    toml::from_str::<toml::Table>(&format!("x = {v}")).ok()?;
    Some(v.to_string())
}

#[test]
fn literal_defaults_are_the_parser_defaults() {
    let mut checked = 0;
    for (key, cell) in doc_rows() {
        let Some(v) = literal(&cell) else { continue };
        if key == "rt.record" {
            continue; // a table; its keys are checked one by one
        }
        let (table, field) = key.rsplit_once('.').unwrap();
        let (with, without) = if table == "rt.record" {
            (
                format!("[rt.record]\npath = \"p\"\n{field} = {v}\n"),
                "[rt.record]\npath = \"p\"\n".to_string(),
            )
        } else {
            (format!("[{table}]\n{field} = {v}\n"), String::new())
        };
        let a: ExecutiveConfig = toml::from_str(&with).unwrap_or_else(|e| panic!("{key} = {v}: {e}"));
        let b: ExecutiveConfig = toml::from_str(&without).unwrap();
        assert_eq!(a, b, "docs/hil.md says {key} defaults to {v}");
        checked += 1;
    }
    assert!(checked >= 18, "{checked} literal defaults checked");
}

#[test]
fn every_listed_key_is_accepted_by_serve() {
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/fig9-hil.toml");
    for (key, cell) in doc_rows() {
        // A value to set: the literal default, or a valid example for the others.
        let value = literal(&cell).unwrap_or_else(|| {
            match key.as_str() {
                "rt.period" => "5e-4",
                "rt.duration" => "2.0",
                "rt.priority" => "10",
                "rt.cpu" => "0",
                "rt.record.decimation" => "5",
                "rt.record.path" => "\"elsewhere.csv\"",
                _ => panic!("{key}: no literal default ({cell}) and no example value"),
            }
            .to_string()
        });
        let o = Override::parse(&format!("{key}={value}")).unwrap_or_else(|e| panic!("{key}={value}: {e}"));
        let exp = load_experiment(std::path::Path::new(scenario), &[o], false)
            .unwrap_or_else(|e| panic!("{key}={value}: {e}"));
        let r = executive_config(
            &exp,
            &ServeOptions {
                record: Some("run.csv".into()),
                ..ServeOptions::default()
            },
        );
        if key == "rt.record.path" {
            let e = r.unwrap_err().to_string();
            assert!(e.contains("rt.record.path") && e.contains("--out"), "{e}");
        } else {
            r.unwrap_or_else(|e| panic!("{key} = {value} refused: {e}"));
        }
    }
}

/// A `[io]` table of one Comedi input channel with `extra` in its `comedi` table.
fn comedi_channel(extra: &str) -> String {
    format!(
        "[io]\nbackend = \"comedi\"\ninputs = [ {{ signal = \"u\", range = [-1.0, 1.0], comedi = {{ subdevice = 0, channel = 0{extra} }} }} ]\n"
    )
}

#[test]
fn the_comedi_key_list_matches_the_parser_both_ways_with_its_defaults() {
    let rows: Vec<(String, String)> = doc()
        .lines()
        .filter(|l| l.starts_with("| `comedi."))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells[1].trim_matches('`').to_string(), cells[4].to_string())
        })
        .collect();
    let doc: BTreeSet<String> = rows.iter().map(|r| r.0.clone()).collect();
    let parser: BTreeSet<String> = accepted(&comedi_channel(", zz_probe = 1"))
        .into_iter()
        .map(|f| format!("comedi.{f}"))
        .collect();
    assert!(
        parser.contains("comedi.device") && parser.len() >= 6,
        "{parser:?}"
    );
    assert_eq!(doc, parser, "docs/hil.md's comedi keys vs the parser's");
    let mut checked = 0;
    for (key, cell) in &rows {
        let Some(v) = literal(cell) else { continue };
        let field = key.strip_prefix("comedi.").unwrap();
        if field == "subdevice" || field == "channel" {
            continue;
        }
        let a: ExecutiveConfig = toml::from_str(&comedi_channel(&format!(", {field} = {v}"))).unwrap();
        let b: ExecutiveConfig = toml::from_str(&comedi_channel("")).unwrap();
        assert_eq!(a, b, "docs/hil.md says {key} defaults to {v}");
        checked += 1;
    }
    assert_eq!(checked, 2, "comedi.range and comedi.aref");
    // comedi.device defaults to io.device: a channel naming io.device's path is the same
    // board as one naming none.
    let c: ExecutiveConfig = toml::from_str(&comedi_channel(", device = \"/dev/comedi0\"")).unwrap();
    let paths = hydrohil_rt::comedi::device_paths(&c.io);
    let d: ExecutiveConfig = toml::from_str(&comedi_channel("")).unwrap();
    let mut d = d;
    d.io.device = "/dev/comedi0".into();
    assert_eq!(paths, hydrohil_rt::comedi::device_paths(&d.io));
}
