//! The valve as the plant step runs it (MODEL.md section 2), observed through the
//! plant's outputs and derivative rather than through the valve's own functions: the
//! spool's velocity limit, and `An(x) = Ap(−x)` in the flows the step integrates.

use hydrohil_model::{Inputs, Mode, Plant, PlantParams, StateVector, axis_base, spool_base};

/// Largest spool travel in one RK4 step of `h`. At the start of a step |vs| ≤ Lv (the
/// step clamps it), and a stage's velocity exceeds Lv only by the acceleration of the
/// stages before it (≤ La, and 0 once a stage is at the limit): stages 2, 3 reach at most
/// Lv + La·h/2, stage 4 Lv + La·h, so Δxs = h/6·(v1 + 2v2 + 2v3 + v4) ≤ Lv·h + La·h²/2.
fn max_travel(p: &PlantParams, h: f64) -> f64 {
    let s = &p.valve.spool;
    s.velocity_limit * h + 0.5 * s.acceleration_limit * h * h
}

#[test]
fn spool_moves_at_most_lv_times_h_per_step_in_full_stroke_moves() {
    // Full-stroke reversals of all three valves: the spool runs at its velocity limit
    // across most of each stroke. At h = 10 µs the acceleration allowance La·h²/2 is
    // 0.25 % of Lv·h.
    let params = PlantParams::default();
    let h = 1e-5;
    let lv_h = params.valve.spool.velocity_limit * h;
    let bound = max_travel(&params, h);
    let mut p = Plant::new(&params, h).unwrap();
    let sp = params.valve.spool;
    let wn = 2.0 * std::f64::consts::PI * sp.natural_frequency;
    let mut xs = p.outputs().xs;
    let mut vs = [0.0; 3];
    let mut fastest: f64 = 0.0;
    let mut at_limit = 0;
    let mut cruising = 0;
    for k in 0..8000 {
        // +1 for 20 ms, −1 for 20 ms (the spool needs 10 ms per full stroke at Lv)
        let u = if (k / 2000) % 2 == 0 { 1.0 } else { -1.0 };
        let o = p
            .step(&Inputs {
                u: [u, -u, u],
                ..Inputs::default()
            })
            .unwrap();
        for j in 0..3 {
            let d = (o.xs[j] - xs[j]).abs();
            assert!(d <= bound, "step {k}, valve {}: Δxs = {d} > {bound}", j + 1);
            fastest = fastest.max(d);
            if d > 0.999 * lv_h {
                at_limit += 1;
            }
            // a spool that starts the step at the velocity limit, pushed further through
            // the whole step and not reaching its end, cruises: no stage accelerates it,
            // so it moves Lv·h exactly. "Pushed": the unlimited acceleration
            // ωn²·(u − xs) − 2ζωn·vs points along vs by more than it can change in one step
            // (ωn²·Lv·h, with a factor 10).
            let uj = u * [1.0, -1.0, 1.0][j];
            let a = wn * wn * (uj - xs[j]) - 2.0 * sp.damping * wn * vs[j];
            let pushed = a * vs[j].signum() > 10.0 * wn * wn * sp.velocity_limit * h;
            if vs[j].abs() == sp.velocity_limit && pushed && o.xs[j].abs() < 1.0 {
                assert!(
                    (d - lv_h).abs() <= 1e-12,
                    "step {k}, valve {}: cruising Δxs = {d} vs Lv·h = {lv_h}",
                    j + 1
                );
                cruising += 1;
            }
        }
        xs = o.xs;
        for j in 0..3 {
            vs[j] = p.state()[spool_base(j) + 1];
        }
    }
    // the limit was reached, and held for most of each stroke (2 strokes × 3 valves ×
    // ~1000 steps of 10 µs each at Lv)
    assert!(fastest > 0.999 * lv_h, "fastest {fastest} vs Lv·h = {lv_h}");
    assert!(at_limit > 4000, "only {at_limit} steps at the velocity limit");
    assert!(cruising > 4000, "only {cruising} cruising steps");
}

/// A plant state with every valve at spool position `xs`, every axis mid-stroke and at
/// rest, and chamber pressures `(pa, pb)`.
fn state(p: &Plant, xs: f64, pa: f64, pb: f64) -> StateVector {
    let mut x = *p.state();
    for a in 0..3 {
        x[axis_base(a) + 1] = 0.0;
        x[axis_base(a) + 2] = pa;
        x[axis_base(a) + 3] = pb;
        x[spool_base(a)] = xs;
        x[spool_base(a) + 1] = 0.0;
    }
    x
}

#[test]
fn mirrored_spool_and_swapped_ports_mirror_the_pressure_rates_of_the_step() {
    // At rest with pA = Ps, pB = Pt the orifices supply→A and B→tank see no drop, so
    //   QA = −An(xs)·f(Ps − Pt),  QB = An(xs)·f(Ps − Pt);
    // with the ports swapped (pA = Pt, pB = Ps) at −xs,
    //   QA = Ap(−xs)·f(Ps − Pt),  QB = −Ap(−xs)·f(Ps − Pt).
    // The leakage g·(pA − pB) changes sign with the swap and the volumes are the same, so
    // An(x) = Ap(−x) in the flows the step integrates ⇔ the two states' pressure rates
    // are exact opposites. The same derivative is what RK4 calls in `Plant::step`. Both
    // valve forms: spool dynamics (xs from the state) and the algebraic valve (xs = u).
    for spool in [true, false] {
        let mut params = PlantParams::default();
        params.valve.spool.enabled = spool;
        let (ps, pt) = (params.supply.pressure, params.supply.tank_pressure);
        let p = Plant::new(&params, 5e-4).unwrap();
        let modes = [Mode::Normal; 3];
        let k = p.pseudo_sections();
        for i in -20..=20 {
            let xs = i as f64 / 20.0;
            let u = |x: f64| Inputs {
                u: if spool { [0.0; 3] } else { [x; 3] },
                ..Inputs::default()
            };
            let d1 = p.derivative(&state(&p, xs, ps, pt), &u(xs), modes);
            let d2 = p.derivative(&state(&p, -xs, pt, ps), &u(-xs), modes);
            for a in 0..3 {
                for s in [2, 3] {
                    let (r1, r2) = (d1[axis_base(a) + s], d2[axis_base(a) + s]);
                    assert!(
                        (r1 + r2).abs() <= 1e-12 * r1.abs(),
                        "spool {spool}, xs = {xs}, axis {}, state {s}: {r1} vs {r2}",
                        a + 1
                    );
                }
            }
            // and the step's An is the valve's tested `an`: the rate of pB in the first
            // state is βe/VB·(An(xs)·f(Ps − Pt) + g·(Ps − Pt)) on the vane of joint 1
            let v = &params.vane1;
            let (_, vb) = v.volumes(state(&p, xs, ps, pt)[0]);
            let tr2 = params.valve.transition_pressure.powi(2);
            let f = (ps - pt) / ((ps - pt).powi(2) + tr2).sqrt().sqrt();
            let qb = d1[3] * vb / params.fluid.bulk_modulus - v.leakage * (ps - pt);
            let an = qb / f;
            assert!(
                (an - k.an(xs)).abs() <= 1e-9 * k.an(xs),
                "xs = {xs}: step An {an:e} vs PseudoSections::an {:e}",
                k.an(xs)
            );
        }
    }
}
