//! Tests written for the survivors of the 2026-12-18 mutation run of `statics.rs`
//! (docs/mutants.md, hydrohil-valve-id): the static operating points against their
//! defining equations (crate documentation, MODEL.md section 2), tank at 0.

use hydrohil_model::valve::orifice_root;
use hydrohil_model::{Valve, ValveDataSheet};
use hydrohil_valve_id::statics::{
    blocked_ports, blocked_pressure_plain, load_flow, no_load_flow, series_pressure,
};

fn valve() -> Valve {
    Valve {
        sections: ValveDataSheet::default().fit().unwrap(),
        transition_pressure: 1e4,
    }
}

/// `a·f(ps − p) − b·f(p)`, the balance `series_pressure` solves.
fn balance(a: f64, b: f64, ps: f64, tr: f64, p: f64) -> f64 {
    a * orifice_root(ps - p, tr * tr) - b * orifice_root(p, tr * tr)
}

#[test]
fn equal_sections_put_the_series_pressure_at_exactly_half_the_supply() {
    // the plain-root start ps·a²/(a² + b²) is ps/2, where the balance is exactly 0
    for (a, ps, tr) in [(1e-8, 140e5, 1e4), (3e-9, 1e5, 1e5), (2e-7, 7e6, 1.0)] {
        assert_eq!(
            series_pressure(a, a, ps, tr),
            0.5 * ps,
            "a = {a:e}, ps = {ps:e}, Δp_tr = {tr:e}"
        );
    }
}

#[test]
fn the_series_pressure_is_the_root_of_the_balance_to_the_last_bits() {
    // the balance falls monotonically in p: it must change sign within a few ulps of ps
    // around the returned pressure, for sections from nearly shut to wide open on either
    // side and drops from inside the regularisation region to far outside it (at a ratio of
    // 10^0.3 with Ps = 2 Δp_tr a Newton step with a wrong slope stops 13 Pa off the root)
    let mut n = 0;
    for ratio in [1e-4, 0.01, 0.3, 0.9, 1.1, 2.0, 10f64.powf(0.3), 3.0, 100.0, 1e4] {
        for (ps, tr) in [(140e5, 1e4), (1e5, 1e4), (2e4, 1e4), (140e5, 1e6), (50e5, 1.0)] {
            let (a, b) = (1e-8 * ratio, 1e-8);
            let p = series_pressure(a, b, ps, tr);
            assert!((0.0..=ps).contains(&p), "p = {p} outside [0, {ps}]");
            let d = 8.0 * f64::EPSILON * ps;
            let (lo, hi) = (
                balance(a, b, ps, tr, (p - d).max(0.0)),
                balance(a, b, ps, tr, (p + d).min(ps)),
            );
            assert!(
                lo >= 0.0 && hi <= 0.0,
                "ratio {ratio}, ps {ps:e}, Δp_tr {tr:e}: p = {p}, balance {lo:e} / {hi:e}"
            );
            n += 1;
        }
    }
    assert_eq!(n, 50);
}

#[test]
fn blocked_ports_are_the_series_pressures_and_the_supply_flow_of_both_inlets() {
    let v = valve();
    let (tr2, ps) = (1e8, 140e5);
    for x in [-0.8, -0.05, 0.0, 0.003, 0.4, 1.0] {
        let (ap, an) = (v.sections.ap(x), v.sections.an(x));
        let b = blocked_ports(&v, x, ps);
        assert_eq!(b.pa, series_pressure(ap, an, ps, 1e4));
        assert_eq!(b.pb, series_pressure(an, ap, ps, 1e4));
        let qs = ap * orifice_root(ps - b.pa, tr2) + an * orifice_root(ps - b.pb, tr2);
        assert!((b.qs - qs).abs() <= 1e-15 * qs, "x = {x}: {} vs {qs}", b.qs);
        // with the plain root: pA = Ps·Ap²/(Ap² + An²)
        let plain = ps * ap * ap / (ap * ap + an * an);
        assert!((blocked_pressure_plain(&v, x, ps) - plain).abs() <= 1e-15 * ps);
    }
}

#[test]
fn no_load_and_load_flows_follow_the_orifice_equations() {
    let v = valve();
    let tr2 = 1e8;
    for x in [-1.0, -0.3, 0.0, 0.02, 0.5, 0.9] {
        let (ap, an) = (v.sections.ap(x), v.sections.an(x));
        // no load: supply 2·dp, pA = pB = dp, every orifice drops dp
        for dp in [35e5, 5e3, 70e5] {
            let want = (ap - an) * orifice_root(dp, tr2);
            let q = no_load_flow(&v, x, dp);
            assert!(
                (q - want).abs() <= 1e-14 * (ap + an) * orifice_root(dp, tr2),
                "x = {x}, dp = {dp}: {q:e} vs {want:e}"
            );
        }
        // load pL shared symmetrically: pA = (Ps + pL)/2, pB = (Ps − pL)/2
        let ps = 140e5;
        for pl in [-60e5, 0.0, 30e5, 100e5] {
            let pa = 0.5 * (ps + pl);
            let want = ap * orifice_root(ps - pa, tr2) - an * orifice_root(pa, tr2);
            let q = load_flow(&v, x, ps, pl);
            assert!(
                (q - want).abs() <= 1e-14 * (ap + an) * ps.sqrt(),
                "x = {x}, pL = {pl}: {q:e} vs {want:e}"
            );
        }
    }
}
