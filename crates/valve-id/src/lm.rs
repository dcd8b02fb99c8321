//! A small Levenberg–Marquardt least-squares solver: dense, numeric central-difference
//! Jacobian, Marquardt's diagonal scaling, and a feasibility test that rejects steps.

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Maximum number of accepted-or-rejected outer iterations.
    pub max_iterations: usize,
    /// Stop when a step changes every parameter by less than this, relative to
    /// `|θ| + 1e-6`.
    pub step_tolerance: f64,
    /// Stop when the cost falls below this (a perfect fit).
    pub cost_floor: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            max_iterations: 500,
            step_tolerance: 1e-13,
            cost_floor: 1e-30,
        }
    }
}

/// What the solver returns.
#[derive(Debug, Clone, PartialEq)]
pub struct LmResult<const N: usize> {
    /// The parameters at the end.
    pub theta: [f64; N],
    /// Half the sum of squared residuals there.
    pub cost: f64,
    /// Outer iterations used.
    pub iterations: usize,
    /// True if a stopping test (not the iteration limit) ended the run.
    pub converged: bool,
}

/// Solves `A·x = b` (N×N) by Gaussian elimination with partial pivoting; `None` if a pivot
/// is zero or not finite (a singular or overflowed system) or the solution is not finite.
fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c] == 0.0 || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            let pivot = a[c];
            for (ark, pk) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *ark -= f * pk;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for r in (0..N).rev() {
        let mut s = b[r];
        for k in r + 1..N {
            s -= a[r][k] * x[k];
        }
        x[r] = s / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Minimises `½·Σ rᵢ(θ)²` from `theta0`.
///
/// `residuals(θ, r)` fills `r` (length `m`) and returns false if θ is infeasible (then the
/// step is rejected and the damping raised). `theta0` must be feasible.
pub fn levenberg_marquardt<const N: usize>(
    theta0: [f64; N],
    m: usize,
    opts: &LmOptions,
    mut residuals: impl FnMut(&[f64; N], &mut [f64]) -> bool,
) -> LmResult<N> {
    let mut theta = theta0;
    let mut r = vec![0.0; m];
    let mut rt = vec![0.0; m];
    let mut jac = vec![[0.0; N]; m];
    let cost_of = |r: &[f64]| 0.5 * r.iter().map(|v| v * v).sum::<f64>();
    assert!(residuals(&theta, &mut r), "the initial guess must be feasible");
    let mut cost = cost_of(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
    'outer: while iterations < opts.max_iterations {
        iterations += 1;
        if cost <= opts.cost_floor {
            converged = true;
            break;
        }
        // central-difference Jacobian (one-sided where a side is infeasible)
        for j in 0..N {
            let h = 1e-6 * (theta[j].abs() + 1e-6);
            let mut tp = theta;
            tp[j] += h;
            let mut tm = theta;
            tm[j] -= h;
            let okp = residuals(&tp, &mut rp);
            let okm = residuals(&tm, &mut rm);
            for i in 0..m {
                jac[i][j] = match (okp, okm) {
                    (true, true) => (rp[i] - rm[i]) / (2.0 * h),
                    (true, false) => (rp[i] - r[i]) / h,
                    (false, true) => (r[i] - rm[i]) / h,
                    (false, false) => 0.0,
                };
            }
        }
        let mut jtj = [[0.0; N]; N];
        let mut g = [0.0; N];
        for i in 0..m {
            for a in 0..N {
                g[a] += jac[i][a] * r[i];
                for b in 0..N {
                    jtj[a][b] += jac[i][a] * jac[i][b];
                }
            }
        }
        let dmax = (0..N).map(|a| jtj[a][a]).fold(0.0, f64::max);
        loop {
            let mut a = jtj;
            for (k, row) in a.iter_mut().enumerate() {
                row[k] += lambda * jtj[k][k].max(1e-12 * dmax).max(f64::MIN_POSITIVE);
            }
            let neg_g = g.map(|v| -v);
            let Some(delta) = solve(a, neg_g) else {
                lambda *= 10.0;
                if lambda > 1e16 {
                    converged = true;
                    break 'outer;
                }
                continue;
            };
            let mut trial = theta;
            for k in 0..N {
                trial[k] += delta[k];
            }
            let small = (0..N).all(|k| delta[k].abs() <= opts.step_tolerance * (theta[k].abs() + 1e-6));
            if residuals(&trial, &mut rt) {
                let c = cost_of(&rt);
                if c.is_finite() && c < cost {
                    theta = trial;
                    std::mem::swap(&mut r, &mut rt);
                    let old = cost;
                    cost = c;
                    lambda = (lambda / 3.0).max(1e-15);
                    if small || old - c <= 1e-15 * old {
                        converged = true;
                        break 'outer;
                    }
                    break;
                }
            }
            if small {
                converged = true;
                break 'outer;
            }
            lambda *= 4.0;
            if lambda > 1e16 {
                converged = true;
                break 'outer;
            }
        }
    }
    LmResult {
        theta,
        cost,
        iterations,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_system_with_a_non_finite_pivot_is_refused() {
        // an infinite pivot would otherwise divide its column to 0 and return a finite
        // "solution" ([0, 1] here); a zero or NaN one, likewise refused
        for p in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.0] {
            assert_eq!(solve([[p, 0.0], [0.0, 1.0]], [1.0, 1.0]), None, "pivot {p}");
        }
        assert_eq!(solve([[2.0, 0.0], [0.0, 1.0]], [1.0, 1.0]), Some([0.5, 1.0]));
    }

    #[test]
    fn fits_rosenbrock_and_an_exponential() {
        // Rosenbrock as least squares: r = (10(y − x²), 1 − x)
        let res = levenberg_marquardt([-1.2, 1.0], 2, &LmOptions::default(), |t, r| {
            r[0] = 10.0 * (t[1] - t[0] * t[0]);
            r[1] = 1.0 - t[0];
            true
        });
        assert!(
            (res.theta[0] - 1.0).abs() < 1e-9 && (res.theta[1] - 1.0).abs() < 1e-9,
            "{res:?}"
        );
        // y = a·exp(b·t), with a > 0 enforced by the feasibility test
        let ts: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
        let res = levenberg_marquardt([1.0, 0.0], ts.len(), &LmOptions::default(), |t, r| {
            for (ri, &x) in r.iter_mut().zip(&ts) {
                *ri = t[0] * (t[1] * x).exp() - 2.5 * (-1.3 * x).exp();
            }
            t[0] > 0.0
        });
        assert!(
            (res.theta[0] - 2.5).abs() < 1e-9 && (res.theta[1] + 1.3).abs() < 1e-9,
            "{res:?}"
        );
    }
}
