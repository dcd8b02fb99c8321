//! Acceptance tests of the data-sheet fit: the five conditions, the errors, the TOML output.

use hydrohil_model::{PseudoSections, ValveDataSheet, ValveFitErrorKind, ValveParams};
use hydrohil_valve_id::datasheet::{commented, datasheet_toml};
use hydrohil_valve_id::fit_datasheet;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn valves() -> Vec<ValveDataSheet> {
    let d = ValveDataSheet::default();
    vec![
        d,
        // a 40 L/min valve with a stiffer null and a tighter closed orifice
        ValveDataSheet {
            nominal_flow: 40e-3 / 60.0,
            pressure_gain: 300.0,
            closed_ratio: 0.05,
            closed_slope: 1e-12,
            ..d
        },
        // 12 L/min at 70 bar, 0.3 L/min at 210 bar, Kp0 = 60, negative closing slope
        ValveDataSheet {
            nominal_flow: 12e-3 / 60.0,
            nominal_pressure_drop: 70e5,
            leakage_flow: 0.3e-3 / 60.0,
            leakage_supply_pressure: 210e5,
            pressure_gain: 60.0,
            closed_slope: -2e-11,
            closed_ratio: 0.3,
        },
        // a small proportional valve: 1 L/min at 5 bar, Kp0 = 500, r_closed = 0
        ValveDataSheet {
            nominal_flow: 1e-3 / 60.0,
            nominal_pressure_drop: 5e5,
            leakage_flow: 0.02e-3 / 60.0,
            pressure_gain: 500.0,
            closed_ratio: 0.0,
            ..d
        },
    ]
}

#[test]
fn data_sheet_fit_meets_its_five_conditions_for_several_valves() {
    for ds in valves() {
        let f = fit_datasheet(&ds, 140e5).unwrap_or_else(|e| panic!("{ds:?}: {e}"));
        let k = f.sections;
        k.check().unwrap();
        // the five conditions, each to 1e-9 relative
        assert!(
            rel(
                k.ap(0.0),
                ds.leakage_flow / (2.0 * ds.leakage_supply_pressure).sqrt()
            ) < 1e-9
        );
        assert!(rel(k.ap_slope(0.0), ds.pressure_gain * k.ap(0.0) / 2.0) < 1e-9);
        assert!(rel(k.ap(1.0), ds.nominal_flow / ds.nominal_pressure_drop.sqrt()) < 1e-9);
        // s_closed may be 0: compare to the scale of k1
        assert!(
            ((k.k1 - k.k3.sqrt()) - ds.closed_slope).abs() < 1e-9 * k.k1,
            "{ds:?}"
        );
        let r = k.k2 - k.k4 / (2.0 * k.k3.sqrt());
        assert!(
            (r - ds.closed_ratio * k.ap(0.0)).abs() < 1e-9 * k.ap(0.0),
            "{ds:?}"
        );
        // the reported null figures are those of the data sheet, and the tie holds
        assert!(rel(f.figures.kp0, ds.pressure_gain) < 1e-9);
        assert!(rel(f.figures.ql, ds.leakage_flow) < 1e-9);
        assert!(rel(f.figures.kq0, (2.0 * 140e5f64).sqrt() * k.ap_slope(0.0)) < 1e-15);
        assert!(f.figures.tie_error() < 1e-12);
        let report = f.report();
        for s in [
            "k1 =", "k5 =", "Ap(0)", "Ap(1)", "Ap(-1)", "Kp0", "Kq0", "QL", "tie",
        ] {
            assert!(report.contains(s), "{s} missing from\n{report}");
        }
    }
}

#[test]
fn emitted_toml_is_accepted_by_the_plant_valve_table() {
    for ds in valves() {
        let f = fit_datasheet(&ds, 140e5).unwrap();
        let text = f.toml();
        // the snippet alone: [valve.pseudo_sections] into PseudoSections, bit-exact
        let t: toml::Table = toml::from_str(&text).unwrap();
        let ps: PseudoSections = t["valve"]["pseudo_sections"].clone().try_into().unwrap();
        assert_eq!(ps, f.sections);
        // pasted into a [valve] table, it deserialises into ValveParams and resolves
        let valve = format!(
            "[valve]\ntransition_pressure = 1e4\n[valve.spool]\nenabled = true\nnatural_frequency = 80.0\n\
             damping = 0.7\nvelocity_limit = 200.0\nacceleration_limit = 1e5\n{text}"
        );
        let t: toml::Table = toml::from_str(&valve).unwrap();
        let vp: ValveParams = t["valve"].clone().try_into().unwrap();
        assert_eq!(vp.sections().unwrap(), f.sections);
        // the commented data-sheet form, uncommented instead, gives the same valve
        let uncommented: String = text
            .lines()
            .skip_while(|l| *l != "# [valve.datasheet]")
            .take_while(|l| !l.is_empty())
            .map(|l| format!("{}\n", l.strip_prefix("# ").unwrap()))
            .collect();
        assert_eq!(uncommented, datasheet_toml(&ds), "{text}");
        let t: toml::Table = toml::from_str(&uncommented).unwrap();
        let back: ValveDataSheet = t["valve"]["datasheet"].clone().try_into().unwrap();
        assert_eq!(back, ds);
        assert_eq!(commented("a\nb"), "# a\n# b\n");
    }
}

#[test]
fn impossible_inputs_say_which_condition_failed_and_how_to_fix_it() {
    let d = ValveDataSheet::default();
    // no positive solution: the nominal flow does not exceed the leakage
    let e = fit_datasheet(
        &ValveDataSheet {
            nominal_flow: 1e-9,
            ..d
        },
        140e5,
    )
    .unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NoPositiveSolution);
    assert!(e.to_string().contains("fix:"), "{e}");
    // no positive solution: the null slope is too small for the full-stroke section
    let e = fit_datasheet(
        &ValveDataSheet {
            pressure_gain: 1.0,
            ..d
        },
        140e5,
    )
    .unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NoPositiveSolution, "{e}");
    assert!(e.detail.contains("no solution with k3, k5 > 0") && e.fix.contains("pressure_gain"));
    // negative root argument: a null gain so high that (1 − r)·Ap(0) ≥ 2·√k5
    let e = fit_datasheet(
        &ValveDataSheet {
            pressure_gain: 250.0,
            ..d
        },
        140e5,
    )
    .unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NegativeRootArgument, "{e}");
    assert!(
        e.detail.contains("root's argument") && e.detail.contains("negative"),
        "{e}"
    );
    assert!(e.fix.contains("closed_ratio"), "{e}");
    // Ap ≤ 0: a positive closing slope drives Ap(−1) below zero
    let e = fit_datasheet(
        &ValveDataSheet {
            closed_slope: 1e-10,
            ..d
        },
        140e5,
    )
    .unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::NonPositiveSection);
    assert!(e.detail.contains("Ap(") && e.detail.contains("> 0"), "{e}");
    assert!(e.fix.contains("closed_slope"), "{e}");
    // bad input names the field
    let e = fit_datasheet(
        &ValveDataSheet {
            leakage_flow: -1.0,
            ..d
        },
        140e5,
    )
    .unwrap_err();
    assert_eq!(e.kind, ValveFitErrorKind::BadInput);
    assert!(e.detail.contains("leakage_flow"), "{e}");
}
