//! Bad input gets a clear error naming the file, the key, the value and what is allowed.

use hydrohil_config::{Override, load_experiment, load_plant, parse_plant, parse_scenario};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn plant_text() -> String {
    std::fs::read_to_string(repo().join("plants/scara.toml")).unwrap()
}

fn scenario_text() -> String {
    std::fs::read_to_string(repo().join("scenarios/fig9.toml")).unwrap()
}

fn plant_err(text: &str, overrides: &[&str]) -> String {
    let o: Vec<_> = overrides.iter().map(|s| Override::parse(s).unwrap()).collect();
    parse_plant(Path::new("plants/x.toml"), text, &o)
        .unwrap_err()
        .to_string()
}

#[test]
fn shipped_files_load_and_match_model_md() {
    let p = load_plant(&repo().join("plants/scara.toml"), &[]).unwrap();
    assert_eq!(p, {
        let mut d = hydrohil_model::PlantParams::default();
        d.arm.theta2_offset = 2.355;
        d
    });
    let e = load_experiment(&repo().join("scenarios/fig9.toml"), &[], false).unwrap();
    assert_eq!(e.scenario.duration, 16.0);
    assert_eq!(e.scenario.solver.step, 5e-4);
}

#[test]
fn unknown_key_names_file_and_key() {
    let text = plant_text().replace("damping = 0.7", "damping = 0.7\nenabeld = true");
    let e = plant_err(&text, &[]);
    assert!(e.starts_with("plants/x.toml: valve.spool"), "{e}");
    assert!(
        e.contains("unknown field `enabeld`") && e.contains("expected one of"),
        "{e}"
    );
}

#[test]
fn out_of_range_value_names_key_value_and_range() {
    let text = plant_text().replace("m2 = 33.0", "m2 = -33.0");
    let e = plant_err(&text, &[]);
    assert!(
        e.contains("plants/x.toml: arm.m2 = -33: must be a finite number in (0, 10000) kg"),
        "{e}"
    );
}

#[test]
fn wrong_type_names_key() {
    let text = plant_text().replace("m2 = 33.0", "m2 = \"heavy\"");
    let e = plant_err(&text, &[]);
    assert!(
        e.contains("plants/x.toml: arm.m2: invalid type: string \"heavy\""),
        "{e}"
    );
}

#[test]
fn missing_key_is_named() {
    let text = plant_text().replace("lc2 = 0.3", "");
    let e = plant_err(&text, &[]);
    assert!(e.contains("arm") && e.contains("missing field `lc2`"), "{e}");
}

#[test]
fn syntax_error_gives_line() {
    let text = plant_text().replace("m2 = 33.0", "m2 = = 33.0");
    let e = plant_err(&text, &[]);
    assert!(
        e.starts_with("plants/x.toml: not valid TOML") && e.contains("line"),
        "{e}"
    );
}

#[test]
fn impossible_valve_data_sheet_says_which_condition_failed() {
    let text = plant_text().replace("closed_slope = 0.0 ", "closed_slope = 1e-10 ");
    let e = plant_err(&text, &[]);
    assert!(
        e.contains("valve.datasheet") && e.contains("Ap(") && e.contains("fix:"),
        "{e}"
    );
}

#[test]
fn overrides_apply_with_the_same_validation() {
    let o = |s: &str| Override::parse(s).unwrap();
    let p = parse_plant(
        Path::new("p.toml"),
        &plant_text(),
        &[o("valve.spool.enabled=false"), o("arm.m2=40")],
    )
    .unwrap();
    assert!(!p.valve.spool.enabled);
    assert_eq!(p.arm.m2, 40.0);
    let e = plant_err(&plant_text(), &["valve.spool.damping=-1"]);
    assert!(e.contains("valve.spool.damping = -1: must be"), "{e}");
    let e = plant_err(&plant_text(), &["valve.spool.enabeld=false"]);
    assert!(e.contains("unknown field `enabeld`"), "{e}");
    let e = plant_err(&plant_text(), &["arm.m2.x=1"]);
    assert!(e.contains("`arm.m2` is a value, not a table"), "{e}");
    let s = parse_scenario(Path::new("s.toml"), &scenario_text(), &[o("solver.step=1e-4")]).unwrap();
    assert_eq!(s.solver.step, 1e-4);
}

#[test]
fn scenario_errors_name_the_segment_field() {
    let text = scenario_text().replace("{ target = 45.0,  start = 6.5,", "{ target = 45.0,  start = 4.2,");
    let e = parse_scenario(Path::new("s.toml"), &text, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("s.toml: axis.theta1.reference.segments[2].start = 4.2: must be at or after the end"),
        "{e}"
    );
    let text = scenario_text().replace("unit = \"mm\"", "unit = \"deg\"");
    let e = parse_scenario(Path::new("s.toml"), &text, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("axis.xp.reference.unit = deg: must be \"si\", \"m\" or \"mm\""),
        "{e}"
    );
    let text = scenario_text().replace("unit = \"mm\"", "unit = \"furlong\"");
    let e = parse_scenario(Path::new("s.toml"), &text, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("axis.xp.reference.unit") && e.contains("unknown variant `furlong`"),
        "{e}"
    );
    let text = scenario_text().replace("duration = 16.0", "duration = -1");
    let e = parse_scenario(Path::new("s.toml"), &text, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("duration = -1: must be a time in (0, 1e6] s"), "{e}");
}

#[test]
fn missing_plant_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s.toml");
    std::fs::write(
        &s,
        scenario_text().replace("../plants/scara.toml", "nowhere.toml"),
    )
    .unwrap();
    let e = load_experiment(&s, &[], false).unwrap_err().to_string();
    assert!(e.contains("nowhere.toml: cannot read"), "{e}");
}

#[test]
fn trapezoid_segments_are_read_with_their_acceleration_fraction() {
    let text = scenario_text().replace(
        "{ target = 225.0, start = 1.0,  duration = 1.0 },",
        "{ target = 225.0, start = 1.0,  duration = 1.0, profile = \"trapezoid\", accel_fraction = 0.2 },",
    );
    let s = parse_scenario(Path::new("s.toml"), &text, &[]).unwrap();
    let r = s.axis.theta1.as_ref().unwrap().reference(0.0).unwrap();
    let deg = std::f64::consts::PI / 180.0;
    // from 135° to 225° in 1 s, 0.2 s of constant acceleration: cruise speed 90°/0.8 s
    let (_, v) = r.at(1.5);
    assert!((v - 90.0 * deg / 0.8).abs() < 1e-12, "{v}");
    let (p, _) = r.at(1.1);
    let acc = 90.0 * deg / 0.8 / 0.2;
    assert!((p - (135.0 * deg + 0.5 * acc * 0.01)).abs() < 1e-12);
    // and the fraction is refused on a quintic segment
    let text = scenario_text().replace(
        "{ target = 225.0, start = 1.0,  duration = 1.0 },",
        "{ target = 225.0, start = 1.0,  duration = 1.0, accel_fraction = 0.2 },",
    );
    let e = parse_scenario(Path::new("s.toml"), &text, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("segments[0].accel_fraction = 0.2: applies to profile = \"trapezoid\" only"),
        "{e}"
    );
}

#[test]
fn a_value_from_set_names_set_as_its_source() {
    assert_eq!(
        plant_err(&plant_text(), &["arm.m2=-3"]),
        "--set arm.m2=-3: arm.m2 = -3: must be a finite number in (0, 10000) kg (overrides plants/x.toml)"
    );
    // the `plant.` prefix and spaces are kept as typed; the last --set of a key wins
    assert_eq!(
        plant_err(&plant_text(), &["arm.m2=-1", "plant.arm.m2 = -2"]),
        "--set plant.arm.m2 = -2: arm.m2 = -2: must be a finite number in (0, 10000) kg (overrides plants/x.toml)"
    );
    // one from the file, one from --set: each names its own source
    let text = plant_text().replace("mass = 15.0", "mass = -15.0");
    assert_eq!(
        plant_err(&text, &["valve.spool.damping=-1"]),
        "--set valve.spool.damping=-1: valve.spool.damping = -1: must be a finite number in (0, 10) (overrides plants/x.toml)\n\
         plants/x.toml: cylinder.mass = -15: must be a finite number in (0, 100000) kg"
    );
}

#[test]
fn a_cross_condition_broken_by_set_names_the_override() {
    // the file's cavitation floor is now above a tank pressure set on the command line
    let text = plant_text().replace("min_pressure = -1e5", "min_pressure = -5e4");
    assert_eq!(
        plant_err(&text, &["supply.tank_pressure=-8e4"]),
        "plants/x.toml: fluid.min_pressure = -50000: must not exceed supply.tank_pressure = -80000 \
         (with --set supply.tank_pressure=-8e4)"
    );
    // a key that merely starts with the overridden one is not it
    assert_eq!(
        plant_err(&text, &["supply.tank_pressure=-8e4", "supply.tank=1"]),
        plant_err(&text, &["supply.tank=1", "supply.tank_pressure=-8e4"])
    );
}

#[test]
fn unknown_keys_and_wrong_types_from_set_name_set() {
    assert_eq!(
        plant_err(&plant_text(), &["arm.m2=heavy"]),
        "--set arm.m2=heavy: arm.m2: invalid type: string \"heavy\", expected f64 (overrides plants/x.toml)"
    );
    let e = parse_scenario(
        Path::new("s.toml"),
        &scenario_text(),
        &[Override::parse("duration=-1").unwrap()],
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        e,
        "--set duration=-1: duration = -1: must be a time in (0, 1e6] s (overrides s.toml)"
    );
}

#[test]
fn an_unstable_step_names_its_source() {
    let s = repo().join("scenarios/fig9.toml");
    let e = load_experiment(&s, &[Override::parse("solver.step=2e-3").unwrap()], false)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("--set solver.step=2e-3: solver.step = 0.002 s: too large for explicit RK4"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(
        &f,
        scenario_text().replace("step = 5e-4", "step = 2e-3").replace(
            "../plants/scara.toml",
            &repo().join("plants/scara.toml").display().to_string(),
        ),
    )
    .unwrap();
    let e = load_experiment(&f, &[], false).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: solver.step = 0.002 s: too large", f.display())),
        "{e}"
    );
}
