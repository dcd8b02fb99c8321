//! Static operating points of the four-orifice valve (MODEL.md section 2), evaluated with the
//! model's own regularised flow equations ([`Valve::flows`]), tank at 0 Pa gauge.

use hydrohil_model::Valve;
use hydrohil_model::valve::{orifice_root, orifice_root_slope};

/// The valve with both ports blocked at supply `ps`: chamber pressures and supply flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockedPorts {
    /// Pressure of port A [Pa], the root of `QA(pA) = 0`.
    pub pa: f64,
    /// Pressure of port B [Pa], the root of `QB(pB) = 0`.
    pub pb: f64,
    /// Leakage drawn from the supply, `Qs = Ap·f(Ps − pA) + An·f(Ps − pB)` [m³/s].
    pub qs: f64,
}

/// Solves `a·f(ps − p) − b·f(p) = 0` for `p ∈ [0, ps]`: the pressure between two orifices in
/// series (sections `a` from supply, `b` to tank). Safeguarded Newton from the plain-root
/// solution `ps·a²/(a² + b²)`, converged to machine precision (the residual is then smooth in
/// the sections, which the least-squares fit's numeric Jacobian needs).
pub fn series_pressure(a: f64, b: f64, ps: f64, transition_pressure: f64) -> f64 {
    series_root(a, b, ps, transition_pressure).0
}

/// [`series_pressure`] and the number of steps (Newton or bisection) it took.
fn series_root(a: f64, b: f64, ps: f64, transition_pressure: f64) -> (f64, u32) {
    series_root_from(a, b, ps, transition_pressure, ps * a * a / (a * a + b * b))
}

/// The balance `g(p) = a·f(ps − p) − b·f(p)` of two orifices in series (`tr2 = Δp_tr²`).
fn series_balance(a: f64, b: f64, ps: f64, tr2: f64, p: f64) -> f64 {
    a * orifice_root(ps - p, tr2) - b * orifice_root(p, tr2)
}

/// The Newton step `p − g(p)/g'(p)` of [`series_balance`] from `p`, given `gp = g(p)`.
fn series_newton(a: f64, b: f64, ps: f64, tr2: f64, p: f64, gp: f64) -> f64 {
    let slope = -a * orifice_root_slope(ps - p, tr2) - b * orifice_root_slope(p, tr2);
    p - gp / slope
}

/// [`series_root`] from the start `p` in `[0, ps]` (tests start it at either end).
fn series_root_from(a: f64, b: f64, ps: f64, transition_pressure: f64, mut p: f64) -> (f64, u32) {
    let tr2 = transition_pressure * transition_pressure;
    let (mut lo, mut hi) = (0.0, ps);
    let mut steps = 0;
    for _ in 0..200 {
        let gp = series_balance(a, b, ps, tr2, p);
        if gp > 0.0 {
            lo = p;
        } else if gp < 0.0 {
            hi = p;
        } else {
            return (p, steps);
        }
        let newton = series_newton(a, b, ps, tr2, p, gp);
        let inside = newton > lo && newton < hi;
        steps += 1;
        if (newton - p).abs() <= 4.0 * f64::EPSILON * ps.max(1.0) {
            // converged: the last Newton step is below the resolution of the supply. It
            // may round onto or past the end of the bracket that this iterate has just
            // set, and then the iterate is the root (a bisection from there would start
            // over from half the bracket)
            if inside {
                p = newton;
            }
            break;
        }
        p = if inside { newton } else { 0.5 * (lo + hi) };
    }
    (p, steps)
}

/// Both ports blocked at supply `ps`: `pA` solves `QA = 0`, `pB` solves `QB = 0`.
pub fn blocked_ports(valve: &Valve, xs: f64, ps: f64) -> BlockedPorts {
    let (ap, an) = (valve.sections.ap(xs), valve.sections.an(xs));
    let pa = series_pressure(ap, an, ps, valve.transition_pressure);
    let pb = series_pressure(an, ap, ps, valve.transition_pressure);
    let f = valve.flows(xs, ps, 0.0, pa, pb);
    BlockedPorts { pa, pb, qs: f.qs }
}

/// The plain-root (`Δp_tr → 0`) blocked-port pressure `pA = Ps·Ap²/(Ap² + An²)`.
pub fn blocked_pressure_plain(valve: &Valve, xs: f64, ps: f64) -> f64 {
    let (ap, an) = (valve.sections.ap(xs), valve.sections.an(xs));
    ps * ap * ap / (ap * ap + an * an)
}

/// No-load flow at `dp` per control edge: supply `2·dp`, `pA = pB = dp`, so every orifice
/// drops `dp` and `QA = (Ap(x) − An(x))·f(dp)` [m³/s].
pub fn no_load_flow(valve: &Valve, xs: f64, dp: f64) -> f64 {
    valve.flows(xs, 2.0 * dp, 0.0, dp, dp).qa
}

/// Flow into port A at supply `ps` with load pressure `pl = pA − pB` shared symmetrically,
/// `pA = (ps + pl)/2`, `pB = (ps − pl)/2` (the steady state of a symmetric actuator) [m³/s].
pub fn load_flow(valve: &Valve, xs: f64, ps: f64, pl: f64) -> f64 {
    valve.flows(xs, ps, 0.0, 0.5 * (ps + pl), 0.5 * (ps - pl)).qa
}

#[cfg(test)]
mod tests {
    use super::*;
    use hydrohil_model::ValveDataSheet;

    /// Sections `(a, b)` with `b/a` from 1e-4 to 1e4, supplies from 10 mbar to 140 bar,
    /// transition pressures from 1 Pa to 10 bar: 2430 cases.
    fn series_cases() -> impl Iterator<Item = (f64, f64, f64, f64)> {
        (0..81).flat_map(|i| {
            let a = 1e-8 * 10f64.powf(-4.0 + 0.1 * i as f64);
            [140e5, 50e5, 1e6, 1e5, 2e4, 1e3].into_iter().flat_map(move |ps| {
                [1.0, 1e2, 1e4, 1e5, 1e6]
                    .into_iter()
                    .map(move |tr| (a, 1e-8, ps, tr))
            })
        })
    }

    #[test]
    fn from_the_plain_root_start_newton_converges_quadratically() {
        // The plain-root start is within a factor of 2 of the root, and each Newton step
        // squares the relative error: 2^-(2^k) < ε after k = 6 steps. A bisection from
        // the bracket's end (what a converged iterate on the bracket's end used to cause)
        // takes ~52 steps, a loop that runs to its limit 200.
        let (mut n, mut exact) = (0, 0);
        for (a, b, ps, tr) in series_cases() {
            let (p, steps) = series_root(a, b, ps, tr);
            assert!(
                steps <= 6,
                "{steps} steps for a = {a:e}, Ps = {ps:e}, Δp_tr = {tr:e}"
            );
            assert_eq!(p, series_pressure(a, b, ps, tr));
            // no step only where the start is the root exactly: a = b, where the start
            // `(ps·a)·a/(a² + a²)` rounds to Ps/2 for 22 of the 30 pairs (Ps, Δp_tr)
            let start = ps * a * a / (a * a + b * b);
            let g0 = series_balance(a, b, ps, tr * tr, start);
            assert_eq!(steps == 0, g0 == 0.0, "{steps} steps from a balance of {g0:e}");
            exact += usize::from(g0 == 0.0);
            n += 1;
        }
        assert_eq!((n, exact), (2430, 22));
    }

    #[test]
    fn from_either_end_of_the_supply_the_safeguarded_newton_finds_the_same_root() {
        // From p = 0 or p = Ps a Newton step can leave [0, Ps] (by 2·Ps from 0 when
        // a ≫ b); the step is then a bisection of the bracket, so the iteration ends at
        // the root, within the 8ε·Ps of the bracket test, in at most 52 bisections
        // (Ps → ε·Ps) and a few Newton steps.
        for (a, b, ps, tr) in series_cases() {
            let (root, _) = series_root(a, b, ps, tr);
            for start in [0.0, ps] {
                let (p, steps) = series_root_from(a, b, ps, tr, start);
                assert!(
                    (p - root).abs() <= 8.0 * f64::EPSILON * ps && steps <= 60,
                    "from {start:e}: {p} after {steps} steps, root {root}: a = {a:e}, Ps = {ps:e}, Δp_tr = {tr:e}"
                );
            }
        }
    }

    /// The value next to `x0`, `k` units in the last place away (`x0 > 0`).
    fn ulps_away(x0: f64, k: i64) -> f64 {
        f64::from_bits((x0.to_bits() as i64 + k) as u64)
    }

    #[test]
    fn a_newton_step_exactly_onto_the_end_of_the_bracket_is_a_bisection() {
        // The bracket is open: a Newton step that lands exactly on 0 or on Ps lands on a
        // point whose sign is known, so the step is a bisection instead. The tangent at
        // p = Ps passes through p = 0 where a·f'(0) = b·(f(Ps)/Ps − f'(Ps)); sections
        // (a, b) near that line are searched, ulp by ulp, for a first step of exactly
        // 0 — and, mirrored, for a step from 0 of exactly Ps.
        let (ps, tr) = (140e5, 1e4);
        let tr2 = tr * tr;
        let tangent = |s: f64| {
            s * (orifice_root(ps, tr2) / ps - orifice_root_slope(ps, tr2)) / orifice_root_slope(0.0, tr2)
        };
        for (from, onto) in [(ps, 0.0), (0.0, ps)] {
            // from Ps the section from supply is the small one, from 0 the one to tank
            let sections = |s: f64, x: f64| if from == ps { (x, s) } else { (s, x) };
            let (a, b) = (0..64)
                .map(|j| ulps_away(1e-8, j))
                .flat_map(|s| (-8..=8).map(move |i| sections(s, ulps_away(tangent(s), i))))
                .find(|&(a, b)| {
                    let gp = series_balance(a, b, ps, tr2, from);
                    series_newton(a, b, ps, tr2, from, gp) == onto
                })
                .unwrap_or_else(|| panic!("no sections whose first step from {from:e} is {onto:e}"));
            // after the first step the bracket is [0, Ps] either way, so the rest is
            // the iteration from the midpoint; from the end the step lands on, it would
            // be another
            let (p, steps) = series_root_from(a, b, ps, tr, from);
            let mid = series_root_from(a, b, ps, tr, 0.5 * ps);
            assert_eq!(
                (p, steps),
                (mid.0, mid.1 + 1),
                "from {from:e}, a = {a:e}, b = {b:e}"
            );
            assert_ne!(series_root_from(a, b, ps, tr, onto), mid, "from {onto:e}");
        }
    }

    #[test]
    fn blocked_ports_balance_the_flows_and_mirror() {
        let v = Valve {
            sections: ValveDataSheet::default().fit().unwrap(),
            transition_pressure: 1e4,
        };
        let ps = 140e5;
        for i in -20..=20 {
            let x = i as f64 / 20.0;
            let b = blocked_ports(&v, x, ps);
            let f = v.flows(x, ps, 0.0, b.pa, b.pb);
            // limited by the resolution of a pressure near Ps (ulp(140 bar) ≈ 2e-9 Pa) times
            // the steep slope of a nearly closed drop inside the regularisation region
            assert!(f.qa.abs() <= 1e-10 * f.qs, "x={x} {f:?}");
            assert!(f.qb.abs() <= 1e-10 * f.qs, "x={x} {f:?}");
            let m = blocked_ports(&v, -x, ps);
            assert!((m.pa - b.pb).abs() < 1e-6 && (m.qs - b.qs).abs() <= 1e-12 * b.qs);
        }
    }
}
