//! Tests of the run.csv reader, the Figure 9 data and the PNG/SVG output.

use std::io::Write;
use std::path::{Path, PathBuf};

use hydrohil_plot::{
    FIG9_COLUMNS, Panel, PlotError, RUN_CSV_COLUMNS, RunTable, Series, fig9_series, plot_fig9,
};

/// A full run table: sine trajectories, a few NaN reference samples.
fn synthetic_table(n: usize) -> RunTable {
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let t = i as f64 * 0.01;
            let s = (t * 2.0).sin();
            let lag = (t * 2.0 - 0.15).sin();
            let nan_ref = (n / 10..n / 10 + n / 25).contains(&i);
            RUN_CSV_COLUMNS
                .iter()
                .map(|c| match *c {
                    "t" => t,
                    "theta1_ref" | "xp_ref" if nan_ref => f64::NAN,
                    "theta1_ref" => 0.5 * s,
                    "theta1" => 0.5 * lag,
                    "omega1" => (t * 2.0).cos(),
                    "xp_ref" => 0.1 * s,
                    "xp" => 0.1 * lag,
                    "vp" => 0.2 * (t * 2.0).cos(),
                    "u1" | "u3" => 0.3 * s,
                    "p1a" | "p3a" => 50e5 + 10e5 * s,
                    "p1b" | "p3b" => 50e5 - 10e5 * s,
                    _ => 0.0,
                })
                .collect()
        })
        .collect();
    RunTable::from_columns(&RUN_CSV_COLUMNS, &rows).unwrap()
}

fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::File::create(&path)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    path
}

fn bits_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

#[test]
fn csv_round_trip_with_nan() {
    let table = synthetic_table(40);
    let dir = tempfile::tempdir().unwrap();
    let mut text = RUN_CSV_COLUMNS.join(",");
    text.push('\n');
    for i in 0..table.len() {
        let row: Vec<String> = RUN_CSV_COLUMNS
            .iter()
            .map(|c| format!("{:?}", table.column(c).unwrap()[i]))
            .collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    assert!(text.contains("NaN"));
    let path = write_file(dir.path(), "run.csv", &text);
    let read = RunTable::from_csv_path(&path).unwrap();
    assert_eq!(read.len(), 40);
    assert!(!read.is_empty());
    assert_eq!(read.names().collect::<Vec<_>>(), RUN_CSV_COLUMNS);
    for c in RUN_CSV_COLUMNS {
        assert!(
            bits_eq(read.column(c).unwrap(), table.column(c).unwrap()),
            "column {c}"
        );
    }
    assert!(read.column("theta1_ref").unwrap()[4].is_nan());
    assert!(read.column("theta1").unwrap()[4].is_finite());
    assert!(read.column("nope").is_none());
}

#[test]
fn columns_found_by_name_with_extra_and_reordered_columns() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(
        dir.path(),
        "run.csv",
        "extra, theta1 ,t\n 1, 0.5, 0\n2,nan,0.1\n3,-inf,0.2\n",
    );
    let t = RunTable::from_csv_path(&path).unwrap();
    assert_eq!(t.len(), 3);
    assert_eq!(t.column("t").unwrap(), &[0.0, 0.1, 0.2]);
    let th = t.column("theta1").unwrap();
    assert_eq!(th[0], 0.5);
    assert!(th[1].is_nan());
    assert_eq!(th[2], f64::NEG_INFINITY);
    assert_eq!(t.column("extra").unwrap(), &[1.0, 2.0, 3.0]);
}

#[test]
fn missing_column_error_names_the_columns() {
    let names: Vec<&str> = RUN_CSV_COLUMNS
        .iter()
        .copied()
        .filter(|c| *c != "xp_ref" && *c != "p3b")
        .collect();
    let rows = vec![vec![0.0; names.len()]];
    let table = RunTable::from_columns(&names, &rows).unwrap();
    let err = fig9_series(&table).unwrap_err();
    match &err {
        PlotError::MissingColumns { missing, .. } => assert_eq!(missing, &["xp_ref", "p3b"]),
        other => panic!("unexpected error {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("`xp_ref`") && msg.contains("`p3b`"), "{msg}");

    // The same from a file: the message names the file too.
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "short.csv", "t,theta1\n0,0\n");
    let table = RunTable::from_csv_path(&path).unwrap();
    let msg = fig9_series(&table).unwrap_err().to_string();
    assert!(msg.contains("short.csv"), "{msg}");
    assert!(msg.contains("`theta1_ref`") && msg.contains("`p1a`"), "{msg}");
    assert!(!msg.contains("`theta1`,"), "{msg}");
}

#[test]
fn malformed_value_error_names_file_line_column_and_value() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(
        dir.path(),
        "bad.csv",
        "t,theta1,u1\n0,0,0\n0.1,0.2,0.3\n0.2,abc,0.1\n",
    );
    let err = RunTable::from_csv_path(&path).unwrap_err();
    match &err {
        PlotError::BadValue {
            line, column, value, ..
        } => {
            assert_eq!(*line, 4);
            assert_eq!(column, "theta1");
            assert_eq!(value, "abc");
        }
        other => panic!("unexpected error {other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("bad.csv") && msg.contains("line 4") && msg.contains("theta1") && msg.contains("abc"),
        "{msg}"
    );

    // An empty field is malformed too.
    let path = write_file(dir.path(), "empty_field.csv", "t,u1\n0,\n");
    let msg = RunTable::from_csv_path(&path).unwrap_err().to_string();
    assert!(msg.contains("line 2") && msg.contains("`u1`"), "{msg}");
}

#[test]
fn wrong_field_count_and_other_file_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "short_row.csv", "t,theta1,u1\n0,0,0\n0.1,0.2\n");
    let err = RunTable::from_csv_path(&path).unwrap_err();
    assert!(
        matches!(
            err,
            PlotError::FieldCount {
                line: 3,
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("short_row.csv, line 3"), "{err}");

    let path = write_file(dir.path(), "dup.csv", "t,u1,t\n0,0,0\n");
    let err = RunTable::from_csv_path(&path).unwrap_err();
    assert!(
        matches!(&err, PlotError::DuplicateColumn { name, .. } if name == "t"),
        "{err:?}"
    );

    let path = write_file(dir.path(), "empty.csv", "");
    let err = RunTable::from_csv_path(&path).unwrap_err();
    assert!(matches!(err, PlotError::NoHeader { .. }), "{err:?}");

    let missing = dir.path().join("does_not_exist.csv");
    let err = RunTable::from_csv_path(&missing).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("does_not_exist.csv"), "{err}");

    let err = RunTable::from_columns(&["a", "b"], &[vec![1.0]]).unwrap_err();
    assert!(
        matches!(
            err,
            PlotError::FieldCount {
                line: 1,
                expected: 2,
                found: 1,
                ..
            }
        ),
        "{err:?}"
    );
}

fn find<'a>(subplots: &'a [hydrohil_plot::Subplot], label: &str) -> &'a Series {
    subplots
        .iter()
        .flat_map(|s| &s.series)
        .find(|s| s.label == label)
        .unwrap_or_else(|| panic!("no series {label}"))
}

#[test]
fn fig9_series_converts_units_and_breaks_nan_refs() {
    let mut rows = Vec::new();
    for i in 0..4 {
        let mut row = vec![0.0; FIG9_COLUMNS.len()];
        for (c, v) in FIG9_COLUMNS.iter().zip(row.iter_mut()) {
            *v = match *c {
                "t" => i as f64 * 0.5,
                "theta1" | "theta1_ref" => 1.0,
                "xp" | "xp_ref" => 0.25,
                "vp" => 0.1,
                "omega1" => 2.0,
                "u1" | "u3" => -0.5,
                "p1a" | "p3b" => 1e5,
                "p1b" | "p3a" => 2.5e7,
                _ => unreachable!(),
            };
        }
        rows.push(row);
    }
    // Reference missing at the second sample: a break in the line.
    rows[1][1] = f64::NAN; // theta1_ref
    rows[1][7] = f64::NAN; // xp_ref
    let table = RunTable::from_columns(&FIG9_COLUMNS, &rows).unwrap();
    let subplots = fig9_series(&table).unwrap();

    assert_eq!(subplots.len(), 6);
    assert_eq!(subplots.iter().filter(|s| s.panel == Panel::FirstArm).count(), 3);
    assert_eq!(subplots.iter().filter(|s| s.panel == Panel::LinearArm).count(), 3);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);

    let theta = find(&subplots, "θ1");
    assert_eq!(theta.unit, "deg");
    assert!(theta.points.iter().all(|p| close(p.1, 57.29577951308232)));
    assert_eq!(
        theta.points.iter().map(|p| p.0).collect::<Vec<_>>(),
        [0.0, 0.5, 1.0, 1.5]
    );
    assert!(close(find(&subplots, "xp").points[0].1, 250.0));
    assert_eq!(find(&subplots, "xp").unit, "mm");
    assert!(close(find(&subplots, "vp").points[0].1, 1.0));
    assert_eq!(find(&subplots, "vp").unit, "dm/s");
    assert!(close(find(&subplots, "ω1").points[0].1, 2.0));
    assert!(close(find(&subplots, "u1").points[0].1, -0.5));
    assert!(close(find(&subplots, "u3").points[0].1, -0.5));
    assert!(close(find(&subplots, "p1A").points[0].1, 1.0));
    assert!(close(find(&subplots, "p1B").points[0].1, 250.0));
    assert!(close(find(&subplots, "p3A").points[0].1, 250.0));
    assert!(close(find(&subplots, "p3B").points[0].1, 1.0));
    assert_eq!(find(&subplots, "p3B").unit, "bar");

    for label in ["θ1 ref", "xp ref"] {
        let r = find(&subplots, label);
        assert!(r.is_reference());
        assert_eq!(r.points.len(), 4);
        assert!(r.points[1].1.is_nan(), "{label}: NaN must stay NaN, not 0");
        let segs = r.segments();
        assert_eq!(segs.len(), 2, "{label}");
        assert_eq!(segs[0].len(), 1);
        assert_eq!(segs[1].len(), 2);
        assert!(segs.iter().flatten().all(|p| p.1.is_finite()));
    }
    assert_eq!(find(&subplots, "θ1").segments().len(), 1);

    let labels: Vec<&str> = subplots.iter().map(|s| s.y_label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "θ1 [deg]",
            "u1 [-], ω1 [rad/s]",
            "p1A, p1B [bar]",
            "xp [mm]",
            "u3 [-], vp [dm/s]",
            "p3A, p3B [bar]"
        ]
    );
}

#[test]
fn fig9_series_of_empty_table_is_an_error() {
    let table = RunTable::from_columns(&FIG9_COLUMNS, &[]).unwrap();
    assert!(matches!(fig9_series(&table), Err(PlotError::NoSamples { .. })));
}

#[test]
fn plot_fig9_writes_png_and_svg() {
    let table = synthetic_table(300);
    let dir = tempfile::tempdir().unwrap();

    let png = dir.path().join("fig9.png");
    plot_fig9(&table, &png, None).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.len() > 10_000, "png is {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");

    let svg = dir.path().join("fig9.SVG");
    plot_fig9(&table, &svg, Some("My run")).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"), "{}", &text[..text.len().min(200)]);
    for label in [
        "t [s]",
        "θ1 [deg]",
        "u1 [-], ω1 [rad/s]",
        "p1A, p1B [bar]",
        "xp [mm]",
        "u3 [-], vp [dm/s]",
        "p3A, p3B [bar]",
        "First arm",
        "Linear arm",
        "My run",
        "θ1 ref",
        "xp ref",
    ] {
        assert!(text.contains(label), "SVG lacks text {label:?}");
    }
    assert!(!text.contains("NaN"), "NaN leaked into the SVG");
}

#[test]
fn plot_fig9_rejects_unknown_extension() {
    let table = synthetic_table(10);
    let dir = tempfile::tempdir().unwrap();
    for name in ["fig9.pdf", "fig9"] {
        let out = dir.path().join(name);
        let err = plot_fig9(&table, &out, None).unwrap_err();
        assert!(matches!(err, PlotError::UnsupportedFormat { .. }), "{err:?}");
        assert!(err.to_string().contains(name), "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn plot_fig9_reports_missing_columns_before_drawing() {
    let table = RunTable::from_columns(&["t"], &[vec![0.0]]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig9.png");
    let err = plot_fig9(&table, &out, None).unwrap_err();
    assert!(matches!(err, PlotError::MissingColumns { .. }), "{err:?}");
    assert!(!out.exists());
}

/// Renders a sample figure for a person to look at (`HYDROHIL_PLOT_SAMPLE=/tmp/x.png cargo test`).
#[test]
fn render_sample_when_asked() {
    if let Some(out) = std::env::var_os("HYDROHIL_PLOT_SAMPLE") {
        plot_fig9(&synthetic_table(1000), Path::new(&out), None).unwrap();
    }
}
