//! Tests written for the survivors of the 2026-12-18 mutation run of `datasheet.rs`
//! (docs/mutants.md, hydrohil-valve-id): the null figures' contracts.

use hydrohil_model::ValveDataSheet;
use hydrohil_valve_id::{NullFigures, fit_datasheet};

#[test]
fn the_tie_error_is_the_relative_mismatch_of_the_tie_on_either_side() {
    let f = fit_datasheet(&ValveDataSheet::default(), 140e5).unwrap().figures;
    // binary-exact ratios: 125/100 = 1.25 and 75/100 = 0.75 round to themselves
    for (tie, want) in [(125.0, 0.25), (75.0, 0.25), (100.0, 0.0), (300.0, 2.0)] {
        let g = NullFigures {
            kp0: 100.0,
            kp0_tie: tie,
            ..f
        };
        assert_eq!(g.tie_error(), want, "Kp0 = 100, tie {tie}");
    }
}

#[test]
fn the_figures_hold_the_sections_at_null_full_stroke_and_the_closed_end() {
    let d = ValveDataSheet::default();
    for ds in [
        d,
        ValveDataSheet {
            closed_ratio: 0.3,
            closed_slope: -2e-11,
            ..d
        },
    ] {
        let fit = fit_datasheet(&ds, 100e5).unwrap();
        let (k, f) = (fit.sections, fit.figures);
        assert_eq!(f.ap0, k.ap(0.0));
        assert_eq!(f.ap1, k.ap(1.0));
        assert_eq!(f.ap_m1, k.ap(-1.0));
        assert_eq!(f.ap_slope0, k.ap_slope(0.0));
        assert_eq!((f.supply, f.leakage_supply), (100e5, ds.leakage_supply_pressure));
        // the closed end is the small one: an orifice nearly shut, far below null and full stroke
        assert!(f.ap_m1 < f.ap0 && f.ap0 < f.ap1, "{f:?}");
    }
}
