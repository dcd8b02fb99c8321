//! The paper's Figure 9 experiment and the step-size check, end to end from the files.

use hydrohil_config::{Override, load_experiment};
use hydrohil_sim::{COLUMNS, Drive, Row, Run, ValveTable};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(overrides: &[&str], force: bool, drive: Drive) -> Result<Vec<Row>, String> {
    let o: Vec<_> = overrides.iter().map(|s| Override::parse(s).unwrap()).collect();
    let exp = load_experiment(&repo().join("scenarios/fig9.toml"), &o, force).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    Run::new(&exp, drive)
        .unwrap()
        .run(|r| rows.push(*r), |_| {}, || false)
        .map_err(|e| e.to_string())?;
    Ok(rows)
}

fn col(name: &str) -> usize {
    COLUMNS.iter().position(|c| *c == name).unwrap()
}

fn at(rows: &[Row], t: f64) -> &Row {
    rows.iter()
        .min_by(|a, b| (a[0] - t).abs().total_cmp(&(b[0] - t).abs()))
        .unwrap()
}

/// Holding still needs a spool offset, and the PD's proportional term leaves the error
/// e = |xs_hold|/Kp (the derivative term is ~0 at rest). The offset has two parts:
/// - the load pressure: near null the blocked-port ratio pA/pB = (Ap/An)² moves by Kp0
///   per unit xs, so holding a load pressure ratio r needs |xs| ≈ |1 − sqrt(r)|·2/Kp0;
/// - the internal leakage g_lk·(pA − pB), which the valve must make up at its null flow
///   gain Kq0 = sqrt(2·Ps)·Ap'(0): |xs| ≈ g_lk·|pA − pB|/Kq0.
///
/// For the vanes at rest there is no load (ΔpL ≈ 0), so the bound is the pressure-gain
/// band alone, |xs| < 2/Kp0. For the cylinder the weight sets pA·A1 − pB·A2 = −M·g_x with
/// pA + pB ≈ Ps. The tolerance is 1.5 times the estimate (linearisation, slow creep).
fn tolerances() -> (f64, f64) {
    let p = hydrohil_model::PlantParams::default();
    let ds = p.valve.datasheet.unwrap();
    let kp0 = ds.pressure_gain;
    let vane = 1.5 * (2.0 / kp0) / 3.0;
    let c = &p.cylinder;
    let ps = p.supply.pressure;
    let pa = (-c.mass * c.gravity + ps * c.area_b) / (c.area_a + c.area_b);
    let pb = ps - pa;
    let kq0 = (2.0 * ps).sqrt() * ds.null_slope();
    let xs = (1.0 - (pa / pb).sqrt()).abs() * 2.0 / kp0 + c.leakage * (pb - pa).abs() / kq0;
    (vane, 1.5 * xs / 150.0)
}

#[test]
fn figure9_reaches_each_reachable_target_and_ends_unreachable_ones_at_their_stop() {
    let (vane_tol, cyl_tol) = tolerances();
    assert!(vane_tol <= 0.01 && cyl_tol < 3e-4, "{vane_tol} {cyl_tol}");
    let rows = run(&[], false, Drive::Controllers).unwrap();
    assert_eq!(rows.len(), 16 * 200 + 1); // 16 s, a row every 5 ms, both ends
    let deg = std::f64::consts::PI / 180.0;
    let theta_max = 4.71;
    // (time just before the next move, target) for θ1, from scenarios/fig9.toml
    for (t, target) in [(3.99, 225.0 * deg), (9.99, 45.0 * deg), (15.99, 135.0 * deg)] {
        let r = at(&rows, t);
        let e = (r[col("theta1")] - target).abs();
        assert!(e < vane_tol, "θ1 at t = {t}: error {e} rad");
        assert_eq!(r[col("mode1")], 0.0);
    }
    for (t, limit, mode) in [(6.49, theta_max, 1.0), (12.49, 0.0, -1.0)] {
        let r = at(&rows, t);
        assert_eq!(
            (r[col("theta1")], r[col("omega1")], r[col("mode1")]),
            (limit, 0.0, mode),
            "θ1 at t = {t}"
        );
    }
    for (t, target) in [(3.99, 0.15), (9.99, 0.05), (15.99, 0.10)] {
        let r = at(&rows, t);
        let e = (r[col("xp")] - target).abs();
        assert!(e < cyl_tol, "xp at t = {t}: error {e} m");
        assert_eq!(r[col("mode3")], 0.0);
    }
    for (t, limit, mode) in [(6.49, 0.2, 1.0), (12.49, 0.0, -1.0)] {
        let r = at(&rows, t);
        assert_eq!(
            (r[col("xp")], r[col("vp")], r[col("mode3")]),
            (limit, 0.0, mode),
            "xp at t = {t}"
        );
    }
    // θ2 is held at mid-stroke by its controller despite the coupling torques
    let worst = rows
        .iter()
        .map(|r| (r[col("theta2")] - 2.355).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.2, "θ2 strayed {worst} rad");
    let r = at(&rows, 15.99);
    assert!((r[col("theta2")] - 2.355).abs() < vane_tol);
    // the 90° moves saturate the valve and the axis lags its reference
    let sat = rows
        .iter()
        .filter(|r| (1.0..2.0).contains(&r[0]) && r[col("u1")].abs() >= 1.0)
        .count();
    assert!(sat > 0, "u1 never saturated during the first 90° move");
}

#[test]
fn default_step_is_accepted_and_a_step_that_blows_up_is_refused() {
    assert!(run(&[], false, Drive::Controllers).is_ok());
    let e = run(&["solver.step=6e-3"], false, Drive::Controllers).unwrap_err();
    assert!(e.contains("solver.step = 0.006 s: too large"), "{e}");
    assert!(e.contains("largest stable step 7.8"), "{e}");
    assert!(e.contains("--force"), "{e}");
    // forced, it really does blow up: pressures leave any physical range (or go non-finite)
    match run(&["solver.step=6e-3"], true, Drive::Controllers) {
        Err(e) => assert!(e.contains("diverged"), "{e}"),
        Ok(rows) => {
            let worst = rows
                .iter()
                .map(|r| r[col("p1a")].abs().max(r[col("p3a")].abs()))
                .fold(0.0, f64::max);
            assert!(worst.is_nan() || worst >= 1e9, "pressures stayed at {worst} Pa");
        }
    }
}

#[test]
fn the_estimate_marks_where_rk4_starts_to_settle_on_a_false_pressure() {
    // The stiffest mode: a stopped vane whose chamber B drains through the fully open
    // tank edge to Δp ≈ 0 (internal leakage off so nothing holds it away from 0).
    // Below the estimated limit (7.8e-4 s) RK4 finds the same equilibrium pressure as a
    // fine step; above it, the unstable mode settles on a false pressure instead.
    let table = ValveTable::new(vec![(0.0, [1.0, 0.0, 1.0])]).unwrap();
    let p1b_end = |h: &str| {
        let rows = run(
            &[
                &format!("solver.step={h}"),
                "vane1.leakage=0",
                "duration=3",
                "output.decimation=1",
            ],
            true,
            Drive::Table(table.clone()),
        )
        .unwrap();
        assert_eq!(rows.last().unwrap()[col("mode1")], 1.0);
        rows.last().unwrap()[col("p1b")]
    };
    let reference = p1b_end("1e-4");
    let below = p1b_end("7.5e-4");
    let above = p1b_end("8.5e-4");
    assert!(
        (below - reference).abs() < 1e-3 * reference.abs().max(1.0),
        "{below} vs {reference}"
    );
    assert!(
        (above - reference).abs() > reference.abs(),
        "{above} vs {reference}"
    );
}
