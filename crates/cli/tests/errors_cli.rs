//! The exact text `hydrohil` prints for bad input: the source of each error is named once
//! (the file, or the `--set` argument), and no cause is printed twice.

mod common;
use common::{hydrohil, repo};

/// Runs `hydrohil run ARGS --out TMP` and returns its stderr, asserting exit code 2.
fn run_err(args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let mut a = vec!["run"];
    a.extend(args);
    a.extend(["--no-plot", "--out", dir.path().to_str().unwrap()]);
    let o = hydrohil(&a);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    err
}

#[test]
fn a_missing_scenario_prints_the_os_error_once() {
    assert_eq!(
        run_err(&["nosuch.toml"]),
        "error: nosuch.toml: cannot read: No such file or directory (os error 2)\n"
    );
}

#[test]
fn a_bad_value_from_set_names_set_as_its_source() {
    assert_eq!(
        run_err(&["--set", "arm.m2=-3"]),
        "error: --set arm.m2=-3: arm.m2 = -3: must be a finite number in (0, 10000) kg (overrides plants/scara.toml)\n"
    );
    // the same value in the file names the file
    let dir = tempfile::tempdir().unwrap();
    let plant = dir.path().join("p.toml");
    let text = std::fs::read_to_string(repo().join("plants/scara.toml")).unwrap();
    std::fs::write(&plant, text.replace("m2 = 33.0", "m2 = -3.0")).unwrap();
    let err = run_err(&["--set", &format!("plant={}", plant.display())]);
    assert_eq!(
        err,
        format!(
            "error: {}: arm.m2 = -3: must be a finite number in (0, 10000) kg\n",
            plant.display()
        )
    );
}

#[test]
fn unknown_keys_and_unstable_steps_from_set_name_set() {
    assert_eq!(
        run_err(&["--set", "valve.spool.enabeld=false"]),
        "error: --set valve.spool.enabeld=false: valve.spool.enabeld: unknown field `enabeld`, expected one of \
         `enabled`, `natural_frequency`, `damping`, `velocity_limit`, `acceleration_limit` (overrides plants/scara.toml)\n"
    );
    let err = run_err(&["--set", "solver.step=2e-3"]);
    assert!(
        err.starts_with(
            "error: --set solver.step=2e-3: solver.step = 0.002 s: too large for explicit RK4 with these plant parameters: largest stable step "
        ),
        "{err}"
    );
    assert!(
        err.ends_with("fix: use --set solver.step=7.0e-4 (or smaller), or pass --force to run anyway\n"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 2, "{err}");
}
