//! Tests written for the survivors of the 2026-12-18 mutation run of `lm.rs`
//! (docs/mutants.md, hydrohil-valve-id): the solver's documented contracts.

use hydrohil_valve_id::lm::{LmOptions, levenberg_marquardt};

fn opts(max_iterations: usize) -> LmOptions {
    LmOptions {
        max_iterations,
        ..LmOptions::default()
    }
}

/// r = A·θ − b, 6 residuals in 3 parameters, and its least-squares solution from the
/// normal equations (solved here by Cramer's rule).
const A: [[f64; 3]; 6] = [
    [1.0, 2.0, -1.0],
    [0.5, -1.0, 3.0],
    [2.0, 0.25, 1.0],
    [-1.0, 1.5, 0.5],
    [3.0, -2.0, 0.0],
    [0.0, 1.0, 4.0],
];
const B: [f64; 6] = [1.0, -2.0, 3.5, 0.25, 2.0, -1.0];

fn linear(t: &[f64; 3], r: &mut [f64]) -> bool {
    for (i, ri) in r.iter_mut().enumerate() {
        *ri = A[i][0] * t[0] + A[i][1] * t[1] + A[i][2] * t[2] - B[i];
    }
    true
}

fn det3(m: [[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

fn least_squares() -> [f64; 3] {
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for i in 0..6 {
        for a in 0..3 {
            atb[a] += A[i][a] * B[i];
            for b in 0..3 {
                ata[a][b] += A[i][a] * A[i][b];
            }
        }
    }
    let d = det3(ata);
    let mut x = [0.0; 3];
    for (c, xc) in x.iter_mut().enumerate() {
        let mut m = ata;
        for r in 0..3 {
            m[r][c] = atb[r];
        }
        *xc = det3(m) / d;
    }
    x
}

fn half_sum_of_squares(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

#[test]
fn no_iterations_return_the_start_and_its_cost_unconverged() {
    let t0 = [0.5, -0.25, 2.0];
    let res = levenberg_marquardt(t0, 6, &opts(0), linear);
    let mut r = [0.0; 6];
    linear(&t0, &mut r);
    assert_eq!(res.theta, t0);
    assert_eq!(res.cost, half_sum_of_squares(&r));
    assert_eq!((res.iterations, res.converged), (0, false));
}

#[test]
fn the_iteration_limit_ends_the_run_after_exactly_that_many_unconverged() {
    // Rosenbrock from (−1.2, 1) needs a few dozen iterations
    for n in [1, 2, 3] {
        let res = levenberg_marquardt([-1.2, 1.0], 2, &opts(n), |t, r| {
            r[0] = 10.0 * (t[1] - t[0] * t[0]);
            r[1] = 1.0 - t[0];
            true
        });
        assert_eq!((res.iterations, res.converged), (n, false), "{res:?}");
        // each iteration accepted a step or raised the damping: the cost never rises
        assert!(res.cost <= 0.5 * (4.4f64.powi(2) + 2.2f64.powi(2)), "{res:?}");
    }
}

#[test]
fn a_start_whose_cost_is_at_the_floor_is_returned_at_once_as_converged() {
    let t0 = [0.5, -0.25, 2.0];
    let mut r = [0.0; 6];
    linear(&t0, &mut r);
    let c0 = half_sum_of_squares(&r);
    let o = LmOptions {
        cost_floor: c0,
        ..LmOptions::default()
    };
    let res = levenberg_marquardt(t0, 6, &o, linear);
    assert_eq!(res.theta, t0);
    assert_eq!((res.iterations, res.converged, res.cost), (1, true, c0));
    // just above the floor the solver moves
    let o = LmOptions {
        cost_floor: c0 * (1.0 - 1e-15),
        ..LmOptions::default()
    };
    let res = levenberg_marquardt(t0, 6, &o, linear);
    assert!(res.cost < 0.5 * c0 && res.iterations > 1, "{res:?}");
}

#[test]
fn a_linear_least_squares_problem_converges_to_the_normal_equations_solution() {
    let x = least_squares();
    let mut r = [0.0; 6];
    linear(&x, &mut r);
    let cmin = half_sum_of_squares(&r);
    for t0 in [[0.0; 3], [10.0, -5.0, 3.0], [-1e3, 2e3, 1e-3]] {
        let res = levenberg_marquardt(t0, 6, &LmOptions::default(), linear);
        assert!(res.converged, "{res:?}");
        for k in 0..3 {
            assert!(
                (res.theta[k] - x[k]).abs() <= 1e-9 * (1.0 + x[k].abs()),
                "{res:?} vs {x:?}"
            );
        }
        assert!((res.cost - cmin).abs() <= 1e-12 * cmin, "{} vs {cmin}", res.cost);
        // the damping starts at 1e-3 and falls threefold per accepted step: a linear
        // problem is solved in a few iterations
        assert!(res.iterations <= 8, "{res:?}");
        println!("{t0:?}: {} iterations", res.iterations);
    }
}

/// Twelve points of `2·exp(−0.7·t)`, t = 0, 0.25, …, 2.75, point `i` off by `noise(i)`.
fn decay_points(noise: impl Fn(usize) -> f64) -> (Vec<f64>, Vec<f64>) {
    let ts: Vec<f64> = (0..12).map(|i| i as f64 * 0.25).collect();
    let ys = ts
        .iter()
        .enumerate()
        .map(|(i, &t)| 2.0 * (-0.7 * t).exp() + noise(i))
        .collect();
    (ts, ys)
}

/// The gradient of ½·Σ(a·exp(b·tᵢ) − yᵢ)² in (a, b), and the scale of its terms.
fn decay_gradient(ts: &[f64], ys: &[f64], a: f64, b: f64) -> (f64, f64, f64) {
    let (mut ga, mut gb, mut scale) = (0.0, 0.0, 0.0);
    for (&t, &y) in ts.iter().zip(ys) {
        let e = (b * t).exp();
        let r = a * e - y;
        ga += r * e;
        gb += r * a * t * e;
        scale += r.abs() * (e + a.abs() * t * e);
    }
    (ga, gb, scale)
}

/// y = a·exp(b·t) through points it does not pass through exactly: a non-zero residual at
/// the optimum, where the exact gradient Σ rᵢ·∂rᵢ/∂θ vanishes — and only with an accurate
/// Jacobian does the solver stop there.
#[test]
fn a_nonlinear_fit_with_residual_left_ends_where_the_exact_gradient_vanishes() {
    let (ts, ys) = decay_points(|i| if i % 2 == 0 { 0.05 } else { -0.03 });
    let res = levenberg_marquardt([1.0, 0.0], ts.len(), &LmOptions::default(), |p, r| {
        for ((ri, &t), &y) in r.iter_mut().zip(&ts).zip(&ys) {
            *ri = p[0] * (p[1] * t).exp() - y;
        }
        true
    });
    assert!(res.converged, "{res:?}");
    let [a, b] = res.theta;
    let (ga, gb, scale) = decay_gradient(&ts, &ys, a, b);
    assert!(res.cost > 1e-3, "{res:?}");
    assert!(
        ga.abs() <= 1e-9 * scale && gb.abs() <= 1e-9 * scale,
        "gradient ({ga:e}, {gb:e}) of scale {scale:e}: {res:?}"
    );
}

/// The unconstrained minimum θ = 2 lies outside the feasible θ ≤ 1: the solver must walk up
/// to the boundary (steps beyond it are rejected, the Jacobian is taken one-sided there).
#[test]
fn a_minimum_beyond_the_feasible_set_is_approached_up_to_its_boundary() {
    for t0 in [0.0, 0.9, 0.999_999_9] {
        let res = levenberg_marquardt([t0], 1, &LmOptions::default(), |t, r| {
            r[0] = t[0] - 2.0;
            t[0] <= 1.0
        });
        assert!(res.converged, "{res:?}");
        assert!(res.theta[0] <= 1.0 && res.theta[0] > 1.0 - 1e-12, "{res:?}");
        assert_eq!(res.cost, 0.5 * (res.theta[0] - 2.0).powi(2));
    }
    // and from the other side (feasible θ ≥ 1, minimum at 0)
    for t0 in [2.0, 1.1, 1.000_000_1] {
        let res = levenberg_marquardt([t0], 1, &LmOptions::default(), |t, r| {
            r[0] = t[0];
            t[0] >= 1.0
        });
        assert!(res.converged, "{res:?}");
        assert!(res.theta[0] >= 1.0 && res.theta[0] < 1.0 + 1e-12, "{res:?}");
    }
}

/// A Jacobian column of 1e160 makes the normal matrix's diagonal overflow (1e320 = ∞): the
/// linear solve must refuse it as singular, whatever the damping, so the solver stops where
/// it started instead of taking a step assembled from an infinite pivot (which would move
/// the other parameter alone).
#[test]
fn a_normal_matrix_that_overflows_stops_the_solver_at_its_start() {
    let res = levenberg_marquardt([0.0, 0.0], 2, &LmOptions::default(), |t, r| {
        r[0] = 1e160 * t[0] - 1.0;
        r[1] = t[1] - 1.0;
        true
    });
    assert_eq!(res.theta, [0.0, 0.0], "{res:?}");
    assert_eq!(
        (res.cost, res.iterations, res.converged),
        (1.0, 1, true),
        "{res:?}"
    );
}

/// The Jacobian's step is `1e-6·(|θ| + 1e-6)`, relative to each parameter: a fit whose
/// parameter lives at the scale 1e-3 (here the decay rate b = 1000·θ₁) gets the exact
/// gradient to vanish at the end as well as one at the scale 1.
#[test]
fn a_parameter_at_a_small_scale_gets_a_relative_jacobian_step() {
    let (ts, ys) = decay_points(|i| if i % 3 == 0 { 0.04 } else { -0.02 });
    let res = levenberg_marquardt([1.0, -1e-4], ts.len(), &LmOptions::default(), |p, r| {
        for ((ri, &t), &y) in r.iter_mut().zip(&ts).zip(&ys) {
            *ri = p[0] * (1e3 * p[1] * t).exp() - y;
        }
        true
    });
    assert!(res.converged, "{res:?}");
    let (a, b) = (res.theta[0], 1e3 * res.theta[1]);
    assert!((b + 0.7).abs() < 0.05, "{res:?}");
    let (ga, gb, scale) = decay_gradient(&ts, &ys, a, b);
    assert!(
        ga.abs() <= 1e-9 * scale && gb.abs() <= 1e-9 * scale,
        "gradient ({ga:e}, {gb:e}) of scale {scale:e}: {res:?}"
    );
}

/// A parameter starting at exactly 1e-6 still gets a non-zero Jacobian step (`|θ| + 1e-6`,
/// not `|θ| − 1e-6`, which is 0 there and makes the Jacobian 0/0).
#[test]
fn a_parameter_starting_at_one_millionth_is_fitted_like_any_other() {
    let res = levenberg_marquardt([1e-6, 0.5, 1e-6], 6, &LmOptions::default(), linear);
    let x = least_squares();
    assert!(res.converged, "{res:?}");
    for k in 0..3 {
        assert!(
            (res.theta[k] - x[k]).abs() <= 1e-9 * (1.0 + x[k].abs()),
            "{res:?} vs {x:?}"
        );
    }
}

/// r = [θ − 1, θ − 3]: the minimum θ = 2 lies 1e-7 inside the feasible set, closer than
/// the Jacobian step 2e-6, so the Jacobian there is one-sided — forward with the lower side
/// infeasible, backward with the upper one. For linear residuals either is exact, and the
/// solver must end on the minimum.
#[test]
fn a_minimum_closer_to_the_boundary_than_the_jacobian_step_is_found_exactly() {
    for (t0, lower) in [(3.0, true), (2.5, true), (1.0, false), (1.5, false)] {
        let res = levenberg_marquardt([t0], 2, &LmOptions::default(), |t, r| {
            r[0] = t[0] - 1.0;
            r[1] = t[0] - 3.0;
            if lower {
                t[0] >= 2.0 - 1e-7
            } else {
                t[0] <= 2.0 + 1e-7
            }
        });
        assert!(res.converged, "{res:?}");
        // the cost is 1 + (θ − 2)²: the run ends where it stops falling by 1e-15 of itself
        assert!((res.theta[0] - 2.0).abs() <= 1e-9, "from {t0}: {res:?}");
        assert!((res.cost - 1.0).abs() <= 1e-18, "from {t0}: {res:?}");
    }
}

/// Marquardt's scaling damps each parameter by its own diagonal `λ·(JᵀJ)ₖₖ`, so the
/// iterates do not depend on the parameters' units: the linear problem solved in
/// θ' = θ/s (s = 1e-3, 1, 1e2) takes the same steps, iteration by iteration.
#[test]
fn the_damped_steps_do_not_depend_on_the_parameters_units() {
    let s = [1e-3, 1.0, 1e2];
    let scaled = |t: &[f64; 3], r: &mut [f64]| linear(&[s[0] * t[0], s[1] * t[1], s[2] * t[2]], r);
    let t0 = [10.0, -5.0, 3.0];
    let t0s = [t0[0] / s[0], t0[1] / s[1], t0[2] / s[2]];
    for n in 1..=3 {
        let a = levenberg_marquardt(t0, 6, &opts(n), linear);
        let b = levenberg_marquardt(t0s, 6, &opts(n), scaled);
        for k in 0..3 {
            let (x, y) = (a.theta[k], s[k] * b.theta[k]);
            assert!(
                (x - y).abs() <= 1e-8 * (1.0 + x.abs()),
                "after {n}: {a:?} vs {b:?} scaled back"
            );
        }
        assert!(
            (a.cost - b.cost).abs() <= 1e-8 * a.cost,
            "after {n}: {a:?} vs {b:?}"
        );
    }
}

/// A step smaller than `step_tolerance·(|θ| + 1e-6)` in every parameter ends the run as
/// converged — at θ = 0 (where the 1e-6 sets the scale) and at |θ| = 1000.
#[test]
fn a_step_below_the_relative_step_tolerance_ends_the_run() {
    let o = LmOptions {
        step_tolerance: 1e-3,
        ..LmOptions::default()
    };
    // from 0 the first step is 5e-10/(1 + 1e-3) ≤ 1e-3·1e-6
    let res = levenberg_marquardt([0.0], 1, &o, |t, r| {
        r[0] = t[0] - 5e-10;
        true
    });
    assert_eq!((res.iterations, res.converged), (1, true), "{res:?}");
    assert!((res.theta[0] - 5e-10 / 1.001).abs() <= 1e-22, "{res:?}");
    // from 1000 the first step is 0.5/(1 + 1e-3) ≤ 1e-3·1000
    let res = levenberg_marquardt([1000.0], 1, &o, |t, r| {
        r[0] = t[0] - 1000.5;
        true
    });
    assert_eq!((res.iterations, res.converged), (1, true), "{res:?}");
    // a step just above the tolerance does not end it: 2e-9 from 0
    let res = levenberg_marquardt([0.0], 1, &o, |t, r| {
        r[0] = t[0] - 2e-9;
        true
    });
    assert!(res.iterations > 1 && res.converged, "{res:?}");
}

/// Without a step tolerance the run ends at the first accepted step that lowers the cost by
/// at most 1e-15 of it (or when no step is accepted): a run limited to k iterations is the
/// first k iterations of the full run, so the cost after each one can be read off.
#[test]
fn without_a_step_tolerance_the_run_ends_when_the_cost_stops_falling() {
    for scale in [1.0, 1e9] {
        let f = |t: &[f64; 3], r: &mut [f64]| {
            linear(&[t[0] / scale, t[1] / scale, t[2] / scale], r);
            r.iter_mut().for_each(|v| *v *= scale);
            true
        };
        let o = |n| LmOptions {
            max_iterations: n,
            step_tolerance: 0.0,
            ..LmOptions::default()
        };
        let t0 = [scale, -scale, scale];
        let full = levenberg_marquardt(t0, 6, &o(500), f);
        assert!(full.converged && full.iterations < 100, "{full:?}");
        let costs: Vec<f64> = (0..=full.iterations)
            .map(|n| levenberg_marquardt(t0, 6, &o(n), f).cost)
            .collect();
        let n = full.iterations;
        for k in 1..n {
            assert!(
                costs[k - 1] - costs[k] > 1e-15 * costs[k - 1],
                "scale {scale}: stopped late at {n}: {costs:?}"
            );
        }
        assert!(
            costs[n - 1] - costs[n] <= 1e-15 * costs[n - 1],
            "scale {scale}: {costs:?}"
        );
        assert_eq!(costs[n], full.cost);
        let x = least_squares();
        for k in 0..3 {
            assert!(
                (full.theta[k] / scale - x[k]).abs() <= 1e-9 * (1.0 + x[k].abs()),
                "{full:?}"
            );
        }
    }
}

/// The Jacobian overflows only where the solver has moved to (θ near 0.5, where the residual
/// turns steep): the damping is then off the powers of ten (λ was divided by 3 and
/// multiplied by 4 on the way), and raising it tenfold per refused solve must still end the
/// run once it passes 1e16 — at the last accepted point, below 0.5.
#[test]
fn a_jacobian_that_overflows_after_some_steps_ends_the_run_there() {
    let res = levenberg_marquardt([0.0], 1, &LmOptions::default(), |t, r| {
        r[0] = if t[0] <= 0.5 {
            t[0] - 1.0
        } else {
            1e160 * (t[0] - 0.5) - 0.5
        };
        true
    });
    assert!(res.converged && res.iterations > 1, "{res:?}");
    assert!(res.theta[0] < 0.5 && res.theta[0] > 0.5 - 1e-5, "{res:?}");
}

/// Each parameter is damped by `λ·max((JᵀJ)ₖₖ, 1e-12·max diagonal)`: a parameter whose
/// Jacobian column is 1e7 times weaker than another's (diagonals 1e4 and 1e-10) is damped
/// as if its diagonal were 1e-8. For r = [100·(θ₀ − 1), 1e-5·(θ₁ − 1)] from 0 the first
/// step from ½ is therefore ½/(1 + λ) in θ₀ and ½/(1 + λ·1e-8/1e-10) in θ₁, λ = 1e-3.
#[test]
fn a_weakly_determined_parameter_is_damped_at_a_floor_of_1e_minus_12_of_the_largest_diagonal() {
    let res = levenberg_marquardt([0.5, 0.5], 2, &opts(1), |t, r| {
        r[0] = 100.0 * (t[0] - 1.0);
        r[1] = 1e-5 * (t[1] - 1.0);
        true
    });
    assert_eq!(res.iterations, 1);
    assert!((res.theta[0] - (0.5 + 0.5 / 1.001)).abs() <= 1e-9, "{res:?}");
    assert!((res.theta[1] - (0.5 + 0.5 / 1.1)).abs() <= 1e-6, "{res:?}");
}

/// A trial step is taken only if it lowers the cost strictly: started on the least-squares
/// solution (or a few ulps off it), where every step's cost change is rounding, the solver
/// either finds a strictly lower cost or returns the start itself — never another point of
/// the same cost.
#[test]
fn a_point_of_the_same_cost_is_never_taken_for_a_step() {
    let x = least_squares();
    let o = LmOptions {
        step_tolerance: 0.0,
        ..LmOptions::default()
    };
    let mut same = 0;
    for i in 0..40 {
        let t0 = [
            f64::from_bits(x[0].to_bits() + i % 5),
            f64::from_bits(x[1].to_bits() + i / 5 % 3),
            f64::from_bits(x[2].to_bits() + i / 15),
        ];
        let mut r = [0.0; 6];
        linear(&t0, &mut r);
        let c0 = half_sum_of_squares(&r);
        let res = levenberg_marquardt(t0, 6, &o, linear);
        assert!(
            res.cost < c0 || (res.cost == c0 && res.theta == t0),
            "from {t0:?} (cost {c0:e}): {res:?}"
        );
        if res.theta == t0 {
            same += 1;
        }
    }
    println!("{same} of 40 starts returned unchanged");
}

#[test]
fn a_step_too_large_for_a_float_is_refused_and_the_damping_raised_until_it_is_not() {
    // r = J·θ − y with J = 1e-155 from θ0 = 1e305, where the central-difference step
    // h = 1e299 resolves J (J·h = 1e144 against an ulp of r of 2e138), and r(θ0) = −1e154:
    // the Gauss–Newton step r/J = 1e309 is beyond f64. JᵀJ = 1e-310 is below the floor
    // f64::MIN_POSITIVE of the damping, so the damped step 0.1/(1e-310 + λ·2.2e-308)
    // overflows for λ = 1e-3 and 1e-2 and is 4.3e307 for λ = 0.1: the solve is refused
    // twice and the damping raised tenfold each time, then the step is taken.
    let (j, t0) = (1e-155, 1e305);
    let y = j * t0 + 1e154;
    let res = levenberg_marquardt([t0], 1, &opts(1), |t, r| {
        r[0] = j * t[0] - y;
        true
    });
    let cost0 = 0.5 * (j * t0 - y).powi(2);
    assert!(
        res.theta[0] > 1e307 && res.cost < 0.95 * cost0,
        "{res:?} from {cost0:e}"
    );
    assert_eq!((res.iterations, res.converged), (1, false), "{res:?}");
}
