//! The closed-form valve fit's refusals: every input checked by name, each condition
//! that has no solution reported as its own kind, with the numbers and a fix.

use hydrohil_model::{ValveDataSheet, ValveFitErrorKind};

fn ds(f: impl FnOnce(&mut ValveDataSheet)) -> ValveDataSheet {
    let mut d = ValveDataSheet::default();
    f(&mut d);
    d
}

#[test]
fn every_figure_must_be_a_finite_positive_number_and_is_named() {
    type Set = fn(&mut ValveDataSheet, f64);
    let figures: [(&str, Set); 5] = [
        ("nominal_flow", |d, v| d.nominal_flow = v),
        ("nominal_pressure_drop", |d, v| d.nominal_pressure_drop = v),
        ("leakage_flow", |d, v| d.leakage_flow = v),
        ("leakage_supply_pressure", |d, v| d.leakage_supply_pressure = v),
        ("pressure_gain", |d, v| d.pressure_gain = v),
    ];
    for (name, set) in figures {
        for v in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = ds(|d| set(d, v)).fit().unwrap_err();
            assert_eq!(e.kind, ValveFitErrorKind::BadInput, "{name} = {v}");
            assert_eq!(e.detail, format!("{name} = {v} must be a finite number > 0"));
            assert!(e.to_string().starts_with(&format!("{name} = {v} must be")));
            assert!(
                e.to_string()
                    .contains("\nfix: give the data-sheet figure in SI units"),
                "{e}"
            );
        }
    }
    let e = ds(|d| d.closed_slope = f64::NAN).fit().unwrap_err();
    assert_eq!(
        (e.kind, e.detail.as_str()),
        (ValveFitErrorKind::BadInput, "closed_slope = NaN must be finite")
    );
    for r in [1.0, -0.01, f64::NAN] {
        let e = ds(|d| d.closed_ratio = r).fit().unwrap_err();
        assert_eq!(e.kind, ValveFitErrorKind::BadInput, "closed_ratio = {r}");
    }
    // the ends that are allowed: r_closed = 0, a negative closing slope
    assert!(ds(|d| d.closed_ratio = 0.0).fit().is_ok());
    assert!(ds(|d| d.closed_slope = -1e-12).fit().is_ok());
}

#[test]
fn a_full_stroke_section_not_above_the_null_section_is_refused_with_both_values() {
    // Ap(1) = Qn/sqrt(Δpn) below Ap(0) = QL/sqrt(2·pL), i.e. Qn < QL·sqrt(Δpn/(2·pL))
    let d = ValveDataSheet::default();
    let qn = d.leakage_flow * (d.nominal_pressure_drop / (2.0 * d.leakage_supply_pressure)).sqrt();
    let e = ds(|d| d.nominal_flow = 0.999 * qn).fit().unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NoPositiveSolution);
    assert!(
        e.detail
            .starts_with("the full-stroke section Ap(1) = Qn/sqrt(Δpn) = "),
        "{e}"
    );
    assert!(e.fix.contains("units of nominal_flow"), "{e}");
    // just above: this condition holds and another one decides
    let e = ds(|d| d.nominal_flow = qn * 1.001).fit().unwrap_err();
    assert!(!e.detail.starts_with("the full-stroke section"), "{e}");
}

#[test]
fn each_failed_condition_is_its_own_kind() {
    // too small a null slope for the full-stroke section: no solution with k3, k5 > 0
    let e = ds(|d| d.pressure_gain = 1.0).fit().unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NoPositiveSolution, "{e}");
    assert!(e.fix.contains("raise pressure_gain"));
    // a null slope below the closing slope: c < 0
    let e = ds(|d| d.closed_slope = 1.0).fit().unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NoPositiveSolution, "{e}");
    // a steep null slope: the root's constant k5 becomes too small
    let mut found = None;
    for kp in [1e3, 3e3, 1e4, 3e4, 1e5, 1e6] {
        if let Err(e) = ds(|d| d.pressure_gain = kp).fit() {
            found = Some((kp, e));
            break;
        }
    }
    let (kp, e) = found.expect("some pressure gain is too steep");
    assert_eq!(e.kind, ValveFitErrorKind::NegativeRootArgument, "Kp0 = {kp}: {e}");
    assert!(
        e.detail.contains("k4² = ") && e.fix.contains("lower pressure_gain"),
        "{e}"
    );
    // a positive closing slope that drives Ap(−1) below zero
    let e = ds(|d| d.closed_slope = 1e-10).fit().unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NonPositiveSection, "{e}");
    assert!(
        e.detail.starts_with("Ap(") && e.fix.contains("lower closed_slope"),
        "{e}"
    );
}

#[test]
fn a_data_sheet_read_without_the_closed_orifice_figures_gets_their_defaults() {
    use serde::Deserialize;
    use serde::de::value::{Error, MapDeserializer};
    let d = ValveDataSheet::default();
    let fields = vec![
        ("nominal_flow", d.nominal_flow),
        ("nominal_pressure_drop", d.nominal_pressure_drop),
        ("leakage_flow", d.leakage_flow),
        ("leakage_supply_pressure", d.leakage_supply_pressure),
        ("pressure_gain", d.pressure_gain),
    ];
    let read = ValveDataSheet::deserialize(MapDeserializer::<_, Error>::new(fields.into_iter())).unwrap();
    assert_eq!((read.closed_slope, read.closed_ratio), (0.0, 0.1));
    assert_eq!(read, d);
}

#[test]
fn a_data_sheet_whose_fit_denominator_is_exactly_zero_has_no_positive_solution() {
    // Figures chosen so that every intermediate of the closed form is exact in binary:
    // Ap(0) = QL/sqrt(2·pL) = 2/sqrt(4) = 1, Ap'(0) = Kp0·Ap(0)/2 = 0.75, Ap(1) = Qn/sqrt(Δpn)
    // = 4, s_closed = r_closed = 0. Then c = 0.75, Ap(1) − s − Ap(0) = 3 and the denominator
    // 2·(Ap'(0) − s − 3·(1 − c)) = 0 exactly, so b = 9/0 = +∞ and a = c·b = +∞: of the five
    // conditions of the no-solution test (c > 0, den > 0, b > 0, a > 0, rr + b·(1 − c) ≥ 0)
    // only den > 0 fails. Weakening any `&&` of that test to `||` (or den > 0 to ≥) lets the
    // infinite b through, and the valve is refused later, for the wrong reason (a root
    // argument of ∞ − ∞).
    let sheet = ValveDataSheet {
        nominal_flow: 4.0,
        nominal_pressure_drop: 1.0,
        leakage_flow: 2.0,
        leakage_supply_pressure: 2.0,
        pressure_gain: 1.5,
        closed_slope: 0.0,
        closed_ratio: 0.0,
    };
    assert_eq!(
        (sheet.null_section(), sheet.null_slope(), sheet.full_section()),
        (1.0, 0.75, 4.0)
    );
    let e = sheet.fit().unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NoPositiveSolution, "{e}");
    assert!(
        e.detail
            .starts_with("the five conditions have no solution with k3, k5 > 0")
            && e.detail.contains("Ap'(0) = 7.5e-1"),
        "{e}"
    );
    // a slightly larger null slope makes the denominator positive: a valid, finite fit
    let k = ValveDataSheet {
        pressure_gain: 1.6,
        ..sheet
    }
    .fit()
    .unwrap();
    assert!(k.ap(1.0).is_finite() && (k.ap(1.0) - 4.0).abs() < 1e-12, "{k:?}");
}
