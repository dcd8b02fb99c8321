//! The closed-form fit's last no-solution condition, `R + b·(1 − c) ≥ 0` with
//! `R = Ap(1) − s − Ap(0)`: the full-stroke condition `Ap(1) = A1` is solved after squaring
//! it, and squaring admits a root where `sqrt(k3 + k4 + k5)` would have to be negative.
//! That happens when the closing asymptote's slope `s` exceeds `Ap(1) − Ap(0)` (so `R < 0`)
//! while the null slope is steeper still (`c > 0`): the fit must refuse such a sheet as
//! having no positive solution, not hand the spurious root on. (Kills `b·(1 − c)` →
//! `b / (1 − c)`, `1 − c` → `1 + c` and `1 − c` → `1 / c` in that condition.)

use hydrohil_model::{ValveDataSheet, ValveFitErrorKind};

/// Ap(0) = QL/sqrt(2·pL) = 2/sqrt(4) = 1, Ap(1) = Qn/sqrt(Δpn) = 4, r_closed = 0:
/// `R = 3 − s`, `c = Ap'(0) − s` (binary-exact intermediates).
fn sheet(pressure_gain: f64, closed_slope: f64) -> ValveDataSheet {
    ValveDataSheet {
        nominal_flow: 4.0,
        nominal_pressure_drop: 1.0,
        leakage_flow: 2.0,
        leakage_supply_pressure: 2.0,
        pressure_gain,
        closed_slope,
        closed_ratio: 0.0,
    }
}

#[test]
fn a_sheet_whose_squared_full_stroke_condition_has_only_a_spurious_root_is_refused() {
    // (Kp0, s): Ap'(0) = Kp0/2, c = Ap'(0) − s, R = 3 − s < 0, den = 2·(c − R·(1 − c)) > 0,
    // b = R²/den > 0, a = c·b > 0 — every other condition holds — and R + b·(1 − c) < 0:
    // (10, 4): c = 1, R = −1, b = 1/2: −1 + 0 = −1;
    // (7.5, 3.5): c = 1/4, R = −1/2, b = 1/5: −1/2 + 3/20 = −0.35;
    // (12, 4): c = 2, R = −1, b = 1/2: −1 − 1/2 = −1.5.
    for (kp, s) in [(10.0, 4.0), (7.5, 3.5), (12.0, 4.0)] {
        let d = sheet(kp, s);
        assert_eq!(d.null_section(), 1.0);
        assert_eq!(d.full_section(), 4.0);
        let e = d.fit().unwrap_err();
        assert_eq!(
            e.kind,
            ValveFitErrorKind::NoPositiveSolution,
            "Kp0 = {kp}, s = {s}: {e}"
        );
        assert!(
            e.detail
                .starts_with("the five conditions have no solution with k3, k5 > 0"),
            "Kp0 = {kp}, s = {s}: {e}"
        );
    }
    // with R ≥ 0 (s = 0: R = 3) and a moderate null slope (Kp0 = 4, c = 2, b = 9/10) the
    // same shape of sheet has its real solution, meeting Ap(0) = 1 and Ap(1) = 4
    let k = sheet(4.0, 0.0).fit().unwrap();
    assert!(
        (k.ap(1.0) - 4.0).abs() < 1e-12 && (k.ap(0.0) - 1.0).abs() < 1e-12,
        "{k:?}"
    );
}
