//! Tests written for the survivors of the 2026-12-18 mutation run of `measured.rs`
//! (docs/mutants.md, hydrohil-valve-id): the points file's edges, the start guess, the
//! residual scales and the fit-quality figures against their definitions (crate docs).

use hydrohil_model::{PseudoSections, Valve, ValveDataSheet};
use hydrohil_valve_id::lm::LmOptions;
use hydrohil_valve_id::measured::{initial_guess, model_value, synthetic_points};
use hydrohil_valve_id::{FitOptions, Point, PointKind, PointsFit, fit_points, parse_points};

fn valve() -> Valve {
    Valve {
        sections: ValveDataSheet::default().fit().unwrap(),
        transition_pressure: 1e4,
    }
}

/// The synthetic points of `v` (5 per kind, 35 and 140 bar) of the kinds `keep` accepts.
fn points_of(v: &Valve, keep: impl Fn(PointKind) -> bool) -> Vec<Point> {
    synthetic_points(v, 5, 35e5, 140e5)
        .into_iter()
        .filter(|p| keep(p.kind))
        .collect()
}

fn one(row: &str, supply: Option<f64>) -> Result<Point, String> {
    parse_points(&format!("kind,xs,dp,value\n{row}\n"), "p.csv", supply)
        .map(|p| p[0])
        .map_err(|e| e.to_string())
}

#[test]
fn a_points_row_is_accepted_up_to_the_edges_of_its_ranges_and_refused_beyond() {
    // the spool range [-1, 1] includes both ends
    assert_eq!(one("flow,-1,35e5,-1e-4", None).unwrap().xs, -1.0);
    assert_eq!(one("flow,1,35e5,1e-4", None).unwrap().xs, 1.0);
    assert_eq!(one("pressure,-0.25,35e5,-1e5", None).unwrap().xs, -0.25);
    assert!(
        one("flow,-1.000001,35e5,1e-4", None)
            .unwrap_err()
            .contains("outside the spool range")
    );
    // dp must be > 0: 0 is refused, the smallest positive number is not
    assert!(one("flow,0.5,0,1e-4", None).unwrap_err().contains("must be > 0"));
    assert_eq!(one("flow,0.5,5e-324,1e-4", None).unwrap().dp, 5e-324);
    // a leakage flow must be > 0; flows and pressures may have any sign or be 0
    assert!(
        one("leakage,0,100e5,0", None)
            .unwrap_err()
            .contains("leakage flow must be > 0")
    );
    assert!(
        one("leakage,0,100e5,-1e-6", None)
            .unwrap_err()
            .contains("leakage flow must be > 0")
    );
    assert_eq!(one("leakage,0,100e5,1e-300", None).unwrap().value, 1e-300);
    assert_eq!(one("flow,-0.5,35e5,-2e-4", None).unwrap().value, -2e-4);
    assert_eq!(one("flow,0,35e5,0", None).unwrap().value, 0.0);
    assert_eq!(one("pressure,-0.5,140e5,-3e6", None).unwrap().value, -3e6);
}

#[test]
fn only_pressure_and_leakage_rows_take_the_supply_for_an_empty_dp() {
    let s = Some(140e5);
    assert_eq!(one("pressure,0.1,,1e5", s).unwrap().dp, 140e5);
    assert_eq!(one("leakage,0.1,,1e-6", s).unwrap().dp, 140e5);
    // a dp that is given is used, supply or not
    assert_eq!(one("pressure,0.1,100e5,1e5", s).unwrap().dp, 100e5);
    assert_eq!(one("leakage,0.1,100e5,1e-6", s).unwrap().dp, 100e5);
    // a flow row needs its own dp: empty is an error even with a supply
    let e = one("flow,0.1,,1e-4", s).unwrap_err();
    assert!(e.contains("line 2") && e.contains("dp"), "{e}");
    // kinds in any case and with spaces around them
    assert_eq!(one(" FLOW ,0.1,1e5,1e-4", None).unwrap().kind, PointKind::Flow);
    assert_eq!(
        one("Pressure,0.1,1e5,1e4", None).unwrap().kind,
        PointKind::Pressure
    );
    assert_eq!(
        one("leakAGE,0.1,1e5,1e-6", None).unwrap().kind,
        PointKind::Leakage
    );
}

#[test]
fn synthetic_points_sit_at_cubically_spaced_positions_in_kind_order() {
    let v = valve();
    let pts = synthetic_points(&v, 5, 35e5, 140e5);
    // u = −1, −½, 0, ½, 1 → xs = 0.9·u³ + 0.1·u
    let xs = [-1.0, -0.1625, 0.0, 0.1625, 1.0];
    assert_eq!(pts.len(), 15);
    for (i, p) in pts.iter().enumerate() {
        let (kind, dp) = [
            (PointKind::Flow, 35e5),
            (PointKind::Pressure, 140e5),
            (PointKind::Leakage, 140e5),
        ][i / 5];
        assert_eq!((p.kind, p.dp), (kind, dp), "{i}");
        assert!((p.xs - xs[i % 5]).abs() <= 1e-16, "{i}: {}", p.xs);
        assert_eq!(p.value, model_value(&v, p));
    }
    // one point per kind sits at −1
    let pts = synthetic_points(&v, 1, 35e5, 140e5);
    assert_eq!(pts.iter().map(|p| p.xs).collect::<Vec<_>>(), [-1.0; 3]);
}

#[test]
fn the_start_guess_reads_ap0_ap1_and_kp0_off_the_points_as_documented() {
    let v = valve();
    let mut pts = synthetic_points(&v, 21, 35e5, 140e5);
    // the grid's pressure points next to null are saturated already (ΔpL/Ps > 0.5): add three
    // inside the linear region
    for xs in [0.001, -0.0015, 0.002] {
        let mut p = Point {
            kind: PointKind::Pressure,
            xs,
            dp: 140e5,
            value: 0.0,
        };
        p.value = model_value(&v, &p);
        pts.push(p);
    }
    let g = initial_guess(&pts).unwrap();
    // Ap(0) from the leakage point nearest null: QL = Ap(0)·√(2·pL)
    let leak = pts
        .iter()
        .filter(|p| p.kind == PointKind::Leakage)
        .min_by(|a, b| a.xs.abs().total_cmp(&b.xs.abs()))
        .unwrap();
    let a0 = leak.value / (2.0 * leak.dp).sqrt();
    assert!((g.ap(0.0) / a0 - 1.0).abs() < 1e-12, "{} vs {a0}", g.ap(0.0));
    // Ap(1) from the flow point farthest from null: Q ≈ x·Ap(1)·√dp — also when that point
    // is not at full stroke
    let inner: Vec<Point> = pts
        .iter()
        .copied()
        .filter(|p| p.kind != PointKind::Flow || p.xs.abs() <= 0.5)
        .collect();
    let far = inner
        .iter()
        .filter(|p| p.kind == PointKind::Flow)
        .max_by(|a, b| a.xs.abs().total_cmp(&b.xs.abs()))
        .unwrap();
    assert!(far.xs.abs() < 0.5 && far.xs.abs() > 0.1, "{far:?}");
    let a1 = (far.value.abs() / far.dp.sqrt() / far.xs.abs()).max(2.0 * a0);
    let gi = initial_guess(&inner).unwrap();
    assert!((gi.ap(1.0) / a1 - 1.0).abs() < 1e-12, "{} vs {a1}", gi.ap(1.0));
    let flow = pts
        .iter()
        .filter(|p| p.kind == PointKind::Flow && p.xs != 0.0)
        .max_by(|a, b| a.xs.abs().total_cmp(&b.xs.abs()))
        .unwrap();
    let a1 = (flow.value.abs() / flow.dp.sqrt() / flow.xs.abs()).max(2.0 * a0);
    assert!((g.ap(1.0) / a1 - 1.0).abs() < 1e-12, "{} vs {a1}", g.ap(1.0));
    // Kp0 the least-squares slope of ΔpL/Ps over x inside the linear region, raised by
    // factors of 1.5 only if the closed form has no solution
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for p in pts
        .iter()
        .filter(|p| p.kind == PointKind::Pressure && p.xs != 0.0)
    {
        if (p.value / p.dp).abs() < 0.5 {
            sxy += p.xs * p.value / p.dp;
            sxx += p.xs * p.xs;
        }
    }
    let kp0 = 2.0 * g.ap_slope(0.0) / g.ap(0.0);
    let i = (kp0 / (sxy / sxx)).ln() / 1.5f64.ln();
    assert!(
        (i - i.round()).abs() < 1e-9 && i.round() >= 0.0,
        "Kp0 {kp0} vs slope {}: 1.5^{i}",
        sxy / sxx
    );
    // and this data needs no raise: the fitted valve's own Kp0 region
    assert!((kp0 / (sxy / sxx) - 1.0).abs() < 1e-9, "{kp0} vs {}", sxy / sxx);
}

#[test]
fn the_start_guess_falls_back_to_its_defaults_without_flow_or_pressure_points() {
    let v = valve();
    let leak = points_of(&v, |k| k == PointKind::Leakage);
    // no leakage point: no guess
    let no_leak = points_of(&v, |k| k != PointKind::Leakage);
    assert_eq!(initial_guess(&no_leak), None);
    // leakage alone: Ap(1) = 100·Ap(0), Kp0 = 100 (raised by 1.5^i until the form solves)
    let g = initial_guess(&leak).unwrap();
    let a0 = leak[2].value / (2.0 * leak[2].dp).sqrt();
    assert_eq!(leak[2].xs, 0.0);
    assert!((g.ap(0.0) / a0 - 1.0).abs() < 1e-12);
    assert!((g.ap(1.0) / (100.0 * a0) - 1.0).abs() < 1e-12);
    let kp0 = 2.0 * g.ap_slope(0.0) / g.ap(0.0);
    let i = (kp0 / 100.0).ln() / 1.5f64.ln();
    assert!((i - i.round()).abs() < 1e-9 && i.round() >= 0.0, "Kp0 = {kp0}");
    // pressure points outside the linear region (|ΔpL/Ps| ≥ 0.5) or at null do not count
    let mut pts = leak.clone();
    pts.push(Point {
        kind: PointKind::Pressure,
        xs: 0.5,
        dp: 140e5,
        value: 0.9 * 140e5,
    });
    pts.push(Point {
        kind: PointKind::Pressure,
        xs: 0.0,
        dp: 140e5,
        value: 1e5,
    });
    assert_eq!(initial_guess(&pts), initial_guess(&leak));
    // a flow point at null does not count either
    let mut pts = leak.clone();
    pts.push(Point {
        kind: PointKind::Flow,
        xs: 0.0,
        dp: 35e5,
        value: 1e-3,
    });
    assert_eq!(initial_guess(&pts), initial_guess(&leak));
}

#[test]
fn the_fit_reports_its_residuals_scales_and_quality_by_their_definitions() {
    let v = valve();
    let mut pts = synthetic_points(&v, 9, 35e5, 140e5);
    // a few per cent of error on some points, so that the fit leaves residuals
    for (i, p) in pts.iter_mut().enumerate() {
        p.value *= 1.0 + 0.02 * ((i % 5) as f64 - 2.0) / 2.0;
    }
    let fit = fit_points(&pts, &FitOptions::default()).unwrap();
    let fitted = Valve {
        sections: fit.sections,
        transition_pressure: 1e4,
    };
    let qmax = pts
        .iter()
        .filter(|p| p.kind == PointKind::Flow)
        .map(|p| p.value.abs())
        .fold(0.0, f64::max);
    let (mut ss_res, mut max) = (0.0, 0.0f64);
    assert_eq!(fit.residuals.len(), pts.len());
    for (r, p) in fit.residuals.iter().zip(&pts) {
        assert_eq!(r.point, *p);
        let scale = match p.kind {
            PointKind::Flow => p.value.abs().max(0.01 * qmax),
            PointKind::Pressure => p.dp,
            PointKind::Leakage => p.value.abs(),
        };
        assert_eq!(r.scale, scale, "{p:?}");
        assert_eq!(r.model, model_value(&fitted, p));
        assert_eq!(r.relative, (r.model - p.value) / scale);
        ss_res += r.relative * r.relative;
        max = max.max(r.relative.abs());
    }
    // the flow at null (value ≈ 0) is scaled by 1 % of the largest flow
    assert!(
        fit.residuals
            .iter()
            .any(|r| r.point.kind == PointKind::Flow && r.scale == 0.01 * qmax)
    );
    let mut ss_tot = 0.0;
    for kind in [PointKind::Flow, PointKind::Pressure, PointKind::Leakage] {
        let of: Vec<_> = fit.residuals.iter().filter(|r| r.point.kind == kind).collect();
        let mean = of.iter().map(|r| r.point.value).sum::<f64>() / of.len() as f64;
        ss_tot += of
            .iter()
            .map(|r| ((r.point.value - mean) / r.scale).powi(2))
            .sum::<f64>();
    }
    assert!(ss_res > 1e-6, "the fit must leave residuals: {ss_res}");
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(
        close(fit.rms_relative, (ss_res / pts.len() as f64).sqrt()),
        "{} vs {}",
        fit.rms_relative,
        (ss_res / pts.len() as f64).sqrt()
    );
    assert_eq!(fit.max_relative, max);
    assert!(
        close(fit.r_squared, 1.0 - ss_res / ss_tot),
        "{} vs {}",
        fit.r_squared,
        1.0 - ss_res / ss_tot
    );
}

#[test]
fn with_no_spread_in_any_kind_r_squared_is_not_a_number() {
    let pts: Vec<Point> = [-0.5, -0.2, 0.0, 0.2, 0.5]
        .iter()
        .map(|&xs| Point {
            kind: PointKind::Leakage,
            xs,
            dp: 100e5,
            value: 1e-5,
        })
        .collect();
    let fit = fit_points(&pts, &FitOptions::default()).unwrap();
    assert!(fit.r_squared.is_nan(), "{}", fit.r_squared);
}

#[test]
fn five_points_are_enough_to_fit_and_four_are_refused() {
    let pts: Vec<Point> = synthetic_points(&valve(), 5, 35e5, 140e5);
    let five = [pts[0], pts[4], pts[6], pts[8], pts[12]];
    assert!(fit_points(&five, &FitOptions::default()).is_ok());
    let e = fit_points(&five[..4], &FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("4 point(s)") && e.contains("at least 5"), "{e}");
}

#[test]
fn without_a_start_from_the_data_the_default_valve_is_the_start_unless_switched_off() {
    // no leakage point: no guess from the data
    let pts: Vec<Point> = synthetic_points(&valve(), 5, 35e5, 140e5)
        .into_iter()
        .filter(|p| p.kind != PointKind::Leakage)
        .collect();
    let fit = fit_points(&pts, &FitOptions::default()).unwrap();
    assert_eq!(fit.start, ValveDataSheet::default().fit().unwrap());
    let off = FitOptions {
        default_start: false,
        ..FitOptions::default()
    };
    let e = fit_points(&pts, &off).unwrap_err().to_string();
    assert!(e.contains("no feasible starting point"), "{e}");
    // a given start is used
    let given = FitOptions {
        initial: Some(ValveDataSheet::default().fit().unwrap()),
        ..off
    };
    assert_eq!(fit_points(&pts, &given).unwrap().start, given.initial.unwrap());
}

#[test]
fn each_kind_of_point_is_modelled_by_its_documented_equation() {
    use hydrohil_valve_id::statics::{blocked_ports, no_load_flow};
    let v = valve();
    for xs in [-1.0, -0.02, 0.0, 0.005, 0.3, 1.0] {
        let at = |kind, dp| {
            model_value(
                &v,
                &Point {
                    kind,
                    xs,
                    dp,
                    value: 0.0,
                },
            )
        };
        let b = blocked_ports(&v, xs, 140e5);
        // pressure: the blocked-port load pressure pA − pB
        assert_eq!(at(PointKind::Pressure, 140e5), b.pa - b.pb, "xs = {xs}");
        // leakage: the supply flow Qs at those pressures
        assert_eq!(at(PointKind::Leakage, 140e5), b.qs, "xs = {xs}");
        // flow: the no-load flow QA at dp per edge
        assert_eq!(at(PointKind::Flow, 35e5), no_load_flow(&v, xs, 35e5), "xs = {xs}");
    }
    // pB(x) = pA(−x): the load pressure is odd in x, 0 at null and ±Ps at the ends
    let lp = |xs| {
        model_value(
            &v,
            &Point {
                kind: PointKind::Pressure,
                xs,
                dp: 140e5,
                value: 0.0,
            },
        )
    };
    assert_eq!(lp(0.0), 0.0);
    assert!(
        lp(1.0) > 0.99 * 140e5 && lp(-1.0) < -0.99 * 140e5,
        "{} {}",
        lp(1.0),
        lp(-1.0)
    );
}

#[test]
fn pressure_points_set_the_start_gain_only_with_a_positive_slope_inside_the_linear_region() {
    let v = valve();
    let leak = points_of(&v, |k| k == PointKind::Leakage);
    let base = initial_guess(&leak).unwrap();
    let with = |extra: &[(f64, f64)]| {
        let mut pts = leak.clone();
        for &(xs, ratio) in extra {
            pts.push(Point {
                kind: PointKind::Pressure,
                xs,
                dp: 140e5,
                value: ratio * 140e5,
            });
        }
        initial_guess(&pts)
    };
    // |ΔpL/Ps| = 0.5 exactly is outside the linear region
    assert_eq!(with(&[(0.5, 0.5)]), Some(base));
    // a zero or negative slope, or a slope over x² = 0 (x = 1e-170 squares to 0), falls back to 100
    assert_eq!(with(&[(0.1, 0.0)]), Some(base));
    assert_eq!(with(&[(0.1, -0.2), (0.2, -0.3)]), Some(base));
    assert_eq!(with(&[(1e-170, 0.2)]), Some(base));
    // a positive slope inside the region is used
    assert_ne!(with(&[(0.001, 0.15)]), Some(base));
}

#[test]
fn a_start_gain_without_a_closed_form_solution_is_raised_until_there_is_one() {
    // Ap(1)/Ap(0) = 1000 with Kp0 = 1 from the pressure points: the data-sheet form has no
    // solution (the null slope is too small for the full-stroke section); the guess raises
    // Kp0 by factors of 1.5 until it has one
    let a0 = 1e-10;
    let pts = vec![
        Point {
            kind: PointKind::Leakage,
            xs: 0.0,
            dp: 100e5,
            value: a0 * (2.0 * 100e5f64).sqrt(),
        },
        Point {
            kind: PointKind::Flow,
            xs: 1.0,
            dp: 35e5,
            value: 1000.0 * a0 * 35e5f64.sqrt(),
        },
        Point {
            kind: PointKind::Pressure,
            xs: 0.01,
            dp: 140e5,
            value: 0.01 * 140e5,
        },
        Point {
            kind: PointKind::Pressure,
            xs: 0.02,
            dp: 140e5,
            value: 0.02 * 140e5,
        },
    ];
    let raw = ValveDataSheet {
        nominal_flow: 1000.0 * a0,
        nominal_pressure_drop: 1.0,
        leakage_flow: a0,
        leakage_supply_pressure: 0.5,
        pressure_gain: 1.0,
        ..ValveDataSheet::default()
    };
    assert!(raw.fit().is_err(), "the unraised gain must have no solution");
    let g = initial_guess(&pts).expect("a raised gain");
    let kp0 = 2.0 * g.ap_slope(0.0) / g.ap(0.0);
    let i = (kp0 / 1.0).ln() / 1.5f64.ln();
    assert!(
        (i - i.round()).abs() < 1e-9 && i.round() >= 1.0,
        "Kp0 = {kp0}: 1.5^{i}"
    );
}

/// The default valve's sections and those of another data sheet: two starts for a fit.
fn two_starts() -> (PseudoSections, PseudoSections) {
    let default = ValveDataSheet::default().fit().unwrap();
    let other = ValveDataSheet {
        nominal_flow: 40e-3 / 60.0,
        pressure_gain: 300.0,
        closed_ratio: 0.05,
        ..ValveDataSheet::default()
    }
    .fit()
    .unwrap();
    (default, other)
}

/// The fits of `pts` from the start `given` alone, from the default valve (whose sections
/// are `default`) alone, and from both (the given one first); checks that each lone fit
/// reports its own start.
fn alone_and_together(
    pts: &[Point],
    (default, given): (PseudoSections, PseudoSections),
    lm: LmOptions,
) -> (PointsFit, PointsFit, PointsFit) {
    let run = |initial: Option<_>, default_start| {
        fit_points(
            pts,
            &FitOptions {
                initial,
                default_start,
                lm,
                ..FitOptions::default()
            },
        )
        .unwrap()
    };
    let (a, d) = (run(Some(given), false), run(None, true));
    assert_eq!((a.start, d.start), (given, default));
    let both = run(Some(given), true);
    (a, d, both)
}

#[test]
fn of_several_starts_the_fit_keeps_the_one_that_ends_lowest() {
    // points without leakage (no guess from the data), three solver iterations per start:
    // the given start and the default valve end at different costs; each wins once — the
    // one the points were made from
    let (default, other) = two_starts();
    let lm = LmOptions {
        max_iterations: 3,
        ..LmOptions::default()
    };
    let mut winners = Vec::new();
    for truth in [default, other] {
        let v = Valve {
            sections: truth,
            transition_pressure: 1e4,
        };
        let pts: Vec<Point> = synthetic_points(&v, 9, 35e5, 140e5)
            .into_iter()
            .filter(|p| p.kind != PointKind::Leakage)
            .collect();
        let (a, d, both) = alone_and_together(&pts, (default, other), lm);
        assert_ne!(a.rms_relative, d.rms_relative);
        let best = if a.rms_relative < d.rms_relative { &a } else { &d };
        assert_eq!(both.start, best.start, "{} vs {}", a.rms_relative, d.rms_relative);
        assert_eq!(both.sections, best.sections);
        winners.push(best.start == default);
    }
    // the default valve (the later start) wins once, the given start once
    assert_eq!(winners, [true, false], "{winners:?}");
}

#[test]
fn on_a_tie_of_final_costs_the_fit_keeps_the_earlier_start() {
    // Flow and pressure points at null say nothing about the sections: with Ap(0) = An(0)
    // bit for bit, the no-load flow `(Ap − An)·f(dp)` and the pressure difference of the
    // blocked ports (one series root, twice) are exactly 0 for every valve. Every start
    // then ends where it began, at the same cost, and the earlier start is kept: the given
    // one before the default valve (no leakage point, so no guess from the data).
    let (default, other) = two_starts();
    let pts: Vec<Point> = [
        (PointKind::Flow, 35e5, 2e-7),
        (PointKind::Flow, 70e5, -3e-7),
        (PointKind::Pressure, 140e5, 1.5e5),
        (PointKind::Pressure, 100e5, -0.5e5),
        (PointKind::Flow, 140e5, 5e-7),
    ]
    .map(|(kind, dp, value)| Point {
        kind,
        xs: 0.0,
        dp,
        value,
    })
    .to_vec();
    assert_eq!(initial_guess(&pts), None);
    for truth in [default, other] {
        let v = Valve {
            sections: truth,
            transition_pressure: 1e4,
        };
        assert!(pts.iter().all(|p| model_value(&v, p) == 0.0));
    }
    let (a, d, both) = alone_and_together(&pts, (default, other), LmOptions::default());
    assert_eq!(a.rms_relative, d.rms_relative);
    assert_ne!(a.sections, d.sections);
    assert_eq!((both.start, both.sections), (a.start, a.sections));
}

#[test]
fn the_fit_report_names_the_coefficients_the_quality_the_solver_and_every_point() {
    let pts = synthetic_points(&valve(), 5, 35e5, 140e5);
    let fit = fit_points(&pts, &FitOptions::default()).unwrap();
    let text = fit.report();
    for s in [
        "k1 = ",
        "k5 = ",
        "RMS relative residual",
        "max |relative residual|",
        "R² = ",
        "residuals (relative",
    ] {
        assert!(text.contains(s), "{s:?} missing from\n{text}");
    }
    assert!(
        text.contains(&format!("solver: {} iteration(s), converged", fit.iterations)),
        "{text}"
    );
    // one line per point, numbered from 1, with its kind
    for (i, r) in fit.residuals.iter().enumerate() {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(&(i + 1).to_string()))
            .unwrap_or_else(|| panic!("no line {}\n{text}", i + 1));
        assert!(line.contains(r.point.kind.name()), "{line}");
    }
    let unconverged = hydrohil_valve_id::PointsFit {
        converged: false,
        ..fit
    };
    assert!(unconverged.report().contains("iteration limit reached"));
}
