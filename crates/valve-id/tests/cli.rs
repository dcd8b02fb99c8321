//! The `hydrohil valve` subcommands end to end, through clap as the binary will call them.

use clap::Parser;
use hydrohil_model::{PseudoSections, Valve, ValveDataSheet};
use hydrohil_valve_id::cli::{ValveArgs, run};
use hydrohil_valve_id::measured::{points_csv, synthetic_points};
use hydrohil_valve_id::{DataTable, parse_plant_valve};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    valve: ValveArgs,
}

fn valve(args: &[&str]) -> anyhow::Result<()> {
    let mut v = vec!["hydrohil-valve"];
    v.extend_from_slice(args);
    run(Cli::try_parse_from(v)?.valve)
}

fn plant_file() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../plants/scara.toml")
}

#[test]
fn fit_from_the_data_sheet_writes_a_plant_valve_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("valve.toml");
    valve(&[
        "fit",
        "--nominal-flow",
        "4L/min@35bar",
        "--leakage",
        "0.1L/min@100bar",
        "--pressure-gain",
        "100",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let t: toml::Table = toml::from_str(&text).unwrap();
    let k: PseudoSections = t["valve"]["pseudo_sections"].clone().try_into().unwrap();
    // equal up to the last bits of 0.1·1e-3/60 against 1e-4/60 in the unit conversion
    let d = ValveDataSheet::default().fit().unwrap();
    for (a, b) in [
        (k.k1, d.k1),
        (k.k2, d.k2),
        (k.k3, d.k3),
        (k.k4, d.k4),
        (k.k5, d.k5),
    ] {
        assert!(((a - b) / b).abs() < 1e-12, "{k:?} vs {d:?}");
    }
    // impossible input: the model's error with its fix
    let e = valve(&[
        "fit",
        "--nominal-flow",
        "4L/min@35bar",
        "--leakage",
        "0.1L/min@100bar",
        "--pressure-gain",
        "1",
    ])
    .unwrap_err()
    .to_string();
    assert!(e.contains("NoPositiveSolution") && e.contains("fix:"), "{e}");
    let e = valve(&[
        "fit",
        "--nominal-flow",
        "4L/min@35psu",
        "--leakage",
        "0.1L/min@100bar",
        "--pressure-gain",
        "1",
    ])
    .unwrap_err()
    .to_string();
    assert!(e.contains("--nominal-flow") && e.contains("\"psu\""), "{e}");
}

#[test]
fn fit_from_points_recovers_the_valve_and_writes_its_table() {
    let dir = tempfile::tempdir().unwrap();
    let truth = ValveDataSheet {
        nominal_flow: 12e-3 / 60.0,
        pressure_gain: 80.0,
        ..ValveDataSheet::default()
    }
    .fit()
    .unwrap();
    let v = Valve {
        sections: truth,
        transition_pressure: 1e4,
    };
    let pts = dir.path().join("points.csv");
    std::fs::write(&pts, points_csv(&synthetic_points(&v, 15, 35e5, 140e5))).unwrap();
    let out = dir.path().join("fitted.toml");
    valve(&[
        "fit",
        "--points",
        pts.to_str().unwrap(),
        "--supply",
        "140bar",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("RMS relative residual"), "{text}");
    let t: toml::Table = toml::from_str(&text).unwrap();
    let k: PseudoSections = t["valve"]["pseudo_sections"].clone().try_into().unwrap();
    for (a, b) in [
        (k.k1, truth.k1),
        (k.k2, truth.k2),
        (k.k3, truth.k3),
        (k.k4, truth.k4),
        (k.k5, truth.k5),
    ] {
        assert!(((a - b) / b).abs() < 1e-7, "{k:?} vs {truth:?}");
    }
}

#[test]
fn curves_and_bode_write_their_files_from_the_plant_file_or_flags() {
    let plant = plant_file();
    let text = std::fs::read_to_string(&plant).unwrap();
    let pv = parse_plant_valve(&text, "scara.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    valve(&[
        "curves",
        "--plant",
        plant.to_str().unwrap(),
        "--out",
        d,
        "--frequencies",
        "8",
    ])
    .unwrap();
    for f in ["sections", "flow", "pressure", "leakage", "bode"] {
        assert!(dir.path().join(format!("{f}.png")).exists(), "{f}.png");
        assert!(dir.path().join(format!("{f}.svg")).exists(), "{f}.svg");
        assert!(dir.path().join(format!("{f}.csv")).exists(), "{f}.csv");
    }
    let sec = DataTable::read_csv(&dir.path().join("sections.csv")).unwrap();
    let ds = pv.params.datasheet.unwrap();
    let ap1 = *sec.column("ap").unwrap().last().unwrap();
    assert!((ap1 / ds.full_section() - 1.0).abs() < 1e-9);
    let bode = DataTable::read_csv(&dir.path().join("bode.csv")).unwrap();
    assert_eq!(bode.rows.len(), 3 * 8);
    // bode alone, with an override
    let dir2 = tempfile::tempdir().unwrap();
    valve(&[
        "bode",
        "--out",
        dir2.path().to_str().unwrap(),
        "--amplitudes",
        "10",
        "--frequencies",
        "5",
        "--natural-frequency",
        "40",
    ])
    .unwrap();
    let bode = DataTable::read_csv(&dir2.path().join("bode.csv")).unwrap();
    assert_eq!(bode.rows.len(), 5);
    // the plant flag excludes the data-sheet flags
    assert!(
        valve(&[
            "curves",
            "--plant",
            "p.toml",
            "--pressure-gain",
            "100",
            "--out",
            d
        ])
        .is_err()
    );
    let e = valve(&["curves", "--out", d]).unwrap_err().to_string();
    assert!(e.contains("--plant"), "{e}");
}
