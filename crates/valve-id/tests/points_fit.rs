//! Acceptance tests of the least-squares fit to measured points.

use hydrohil_model::{PseudoSections, Valve, ValveDataSheet};
use hydrohil_valve_id::measured::{PointKind, model_value, points_csv, synthetic_points};
use hydrohil_valve_id::{FitOptions, fit_points, parse_points};

fn k_errors(a: &PseudoSections, b: &PseudoSections) -> [f64; 5] {
    let rel = |x: f64, y: f64| ((x - y) / y).abs();
    [
        rel(a.k1, b.k1),
        rel(a.k2, b.k2),
        rel(a.k3, b.k3),
        rel(a.k4, b.k4),
        rel(a.k5, b.k5),
    ]
}

fn valve(ds: ValveDataSheet) -> Valve {
    Valve {
        sections: ds.fit().unwrap(),
        transition_pressure: 1e4,
    }
}

fn valves() -> Vec<(&'static str, ValveDataSheet)> {
    let d = ValveDataSheet::default();
    vec![
        ("default", d),
        (
            "40 L/min",
            ValveDataSheet {
                nominal_flow: 40e-3 / 60.0,
                pressure_gain: 300.0,
                closed_ratio: 0.05,
                closed_slope: 1e-12,
                ..d
            },
        ),
        (
            "12 L/min",
            ValveDataSheet {
                nominal_flow: 12e-3 / 60.0,
                nominal_pressure_drop: 70e5,
                leakage_flow: 0.3e-3 / 60.0,
                leakage_supply_pressure: 210e5,
                pressure_gain: 60.0,
                closed_slope: -2e-11,
                closed_ratio: 0.3,
            },
        ),
    ]
}

/// The fit may not start from the answer: only the guess read off the points.
fn opts() -> FitOptions {
    FitOptions {
        default_start: false,
        ..FitOptions::default()
    }
}

/// Deterministic pseudo-random numbers in [−1, 1) (xorshift64), so the test is reproducible.
fn noise(seed: &mut u64) -> f64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

#[test]
fn noise_free_points_of_all_three_kinds_recover_the_coefficients() {
    for (name, ds) in valves() {
        let v = valve(ds);
        let pts = synthetic_points(&v, 21, 35e5, 140e5);
        let fit = fit_points(&pts, &opts()).unwrap();
        assert_ne!(fit.start, v.sections, "{name}: must not start at the answer");
        let e = k_errors(&fit.sections, &v.sections);
        println!(
            "{name}: k errors {e:?}, rms {:e}, {} iterations",
            fit.rms_relative, fit.iterations
        );
        assert!(e.iter().all(|&x| x < 1e-7), "{name}: {e:?}");
        assert!(
            fit.converged && fit.rms_relative < 1e-9 && fit.max_relative < 1e-8,
            "{name}: {fit:?}"
        );
        assert!(fit.r_squared > 1.0 - 1e-15, "{name}: {}", fit.r_squared);
        fit.sections.check().unwrap();
    }
}

#[test]
fn noisy_points_show_the_noise_in_the_fit_quality() {
    let sigma = 1e-3; // uniform in ±0.1 % of each point's residual scale
    for (name, ds) in valves() {
        let v = valve(ds);
        let mut pts = synthetic_points(&v, 21, 35e5, 140e5);
        let qmax = pts
            .iter()
            .filter(|p| p.kind == PointKind::Flow)
            .map(|p| p.value.abs())
            .fold(0.0, f64::max);
        let mut seed = 0x9e37_79b9_7f4a_7c15;
        for p in &mut pts {
            let scale = match p.kind {
                PointKind::Flow => p.value.abs().max(0.01 * qmax),
                PointKind::Pressure => p.dp,
                PointKind::Leakage => p.value,
            };
            p.value += sigma * scale * noise(&mut seed);
        }
        let fit = fit_points(&pts, &opts()).unwrap();
        // uniform noise of half-width σ has RMS σ/√3; the fit absorbs 5 of the 63 degrees of freedom
        let expect = sigma / 3f64.sqrt();
        let e = k_errors(&fit.sections, &v.sections);
        println!(
            "{name}: rms {:e} (noise {expect:e}), max {:e}, R² {}, k errors {e:?}",
            fit.rms_relative, fit.max_relative, fit.r_squared
        );
        assert!(
            fit.rms_relative > 0.7 * expect && fit.rms_relative < 1.05 * expect,
            "{name}: {}",
            fit.rms_relative
        );
        assert!(
            fit.max_relative <= 1.5 * sigma && fit.max_relative > 0.5 * sigma,
            "{name}"
        );
        assert!(
            fit.r_squared < 1.0 - 1e-9 && fit.r_squared > 0.999,
            "{name}: {}",
            fit.r_squared
        );
        // the sections, what the simulator uses, stay within a few σ of the truth
        for i in -10..=10 {
            let x = i as f64 / 10.0;
            let rel = (fit.sections.ap(x) / v.sections.ap(x) - 1.0).abs();
            assert!(rel < 10.0 * sigma, "{name}: Ap({x}) off by {rel}");
        }
    }
}

#[test]
fn points_file_round_trips_and_accepts_units_and_defaults() {
    let v = valve(ValveDataSheet::default());
    let pts = synthetic_points(&v, 11, 35e5, 140e5);
    let back = parse_points(&points_csv(&pts), "pts.csv", None).unwrap();
    assert_eq!(back, pts);
    let text = "# measured on the bench\nkind, xs, dp, value, note\nflow, 1.0, 35bar, 4L/min, rated\n\
                pressure, 0.001, , 1.5bar, \nleakage, 0, 100bar, 0.1 L/min, null\n";
    let p = parse_points(text, "bench.csv", Some(140e5)).unwrap();
    assert_eq!(p.len(), 3);
    assert_eq!(p[0].kind, PointKind::Flow);
    assert!((p[0].value - 4e-3 / 60.0).abs() < 1e-18 && p[0].dp == 35e5);
    assert_eq!(p[1].dp, 140e5);
    assert!((p[2].value - 1e-4 / 60.0).abs() < 1e-18);
    assert!(model_value(&v, &p[2]) > 0.0);
    // errors name the file, the line and the problem
    let e = parse_points("kind,xs,dp,value\nflux,0,1bar,1\n", "b.csv", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("b.csv, line 2") && e.contains("flux"), "{e}");
    let e = parse_points("kind,xs,value\n", "b.csv", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing column `dp`"), "{e}");
    let e = parse_points("kind,xs,dp,value\nflow,0.5,35 bars,1\n", "b.csv", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 2") && e.contains("dp") && e.contains("\"bars\""),
        "{e}"
    );
    let e = parse_points("kind,xs,dp,value\nleakage,0,,1e-6\n", "b.csv", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--supply"), "{e}");
    let e = parse_points("kind,xs,dp,value\nflow,1.5,35bar,1\n", "b.csv", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside the spool range"), "{e}");
    let e = fit_points(&pts[..4], &FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 5"), "{e}");
}
