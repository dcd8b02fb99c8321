//! How large an explicit RK4 step the plant tolerates: eigenvalues of the linearised model
//! over the operating range (MODEL.md section 9, "Why these volumes").
//!
//! The stiff modes of this plant are the chamber pressures behind a wide-open orifice near
//! zero pressure drop (slope `Ap(1)/sqrt(Δp_tr)`, eigenvalue `βe/V·Ap/sqrt(Δp_tr)`), the
//! hydraulic natural frequencies of the actuators (`βe·A²·(1/VA + 1/VB)/M`, largest near
//! a stroke end) and the spool (ωn). Rather than adding up formulas, the estimate takes
//! the Jacobian of the full state derivative (central differences) at a grid of operating
//! points that covers the extremes of each — positions at both ends and mid-stroke, spool
//! at −1 … 1, chamber pressures at tank, supply and mid-supply — computes its eigenvalues,
//! and finds the largest `h` with `|R(h·λ)| ≤ 1` for every mode, where `R` is RK4's
//! stability function.
//!
//! The spool is sampled half open as well (±0.5), on both sides: RK4's stability boundary
//! is nearest the origin at 120–125° (|z| ≈ 2.62, against 2√2 on the imaginary axis and
//! 2.785 on the real one), so a hydraulic mode that a partly open valve damps towards that
//! angle can set the step there, and the cylinder (A1 ≠ A2) is not mirror-symmetric.

use crate::end_stop::Mode;
use crate::plant::{Inputs, N_STATES, Plant, STATE_NAMES, StateVector, axis_base, spool_base};
use crate::rk4::stability_factor;
use nalgebra::SMatrix;

/// The result of the estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityEstimate {
    /// Largest stable RK4 step over the sampled operating range [s].
    pub largest_step: f64,
    /// The eigenvalue that sets it, (re, im) [1/s].
    pub eigenvalue: (f64, f64),
    /// The operating point where it was found, in words.
    pub at: String,
    /// Number of operating points sampled.
    pub points: usize,
}

impl core::fmt::Display for StabilityEstimate {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "largest stable step {:.3e} s, set by the eigenvalue {:.4e}{:+.4e}i 1/s at {} ({} operating points)",
            self.largest_step, self.eigenvalue.0, self.eigenvalue.1, self.at, self.points
        )
    }
}

/// Why the estimate cannot be made at an operating point of the grid: the state derivative
/// is not finite there (the Jacobian has NaN or infinite entries, and no eigenvalues), or the
/// eigenvalue iteration on its finite Jacobian did not converge within its bound (a matrix
/// so badly scaled that the Schur decomposition stalls). Either way the estimate refuses
/// rather than iterating forever.
#[derive(Debug, Clone, PartialEq)]
pub enum StabilityError {
    /// A Jacobian entry is NaN or infinite.
    NotFinite {
        /// The operating point, in words.
        at: String,
        /// The state whose rate is not finite (the Jacobian's row).
        rate_of: &'static str,
        /// The state it was differentiated by (the Jacobian's column).
        by: &'static str,
        /// The entry `d(rate_of)'/d(by)`.
        value: f64,
    },
    /// The Schur iteration did not converge in [`MAX_SCHUR_ITERATIONS`] iterations.
    NoConvergence {
        /// The operating point, in words.
        at: String,
        /// The largest Jacobian entry in magnitude (what makes the matrix hard).
        largest_entry: f64,
    },
}

/// The bound on the Schur (Francis QR) iterations for one 18×18 Jacobian. A well-posed
/// Jacobian needs a few iterations per eigenvalue (tens in all); the bound only stops a
/// stalled iteration.
pub const MAX_SCHUR_ITERATIONS: usize = 10_000;

impl core::fmt::Display for StabilityError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StabilityError::NotFinite {
                at,
                rate_of,
                by,
                value,
            } => write!(
                f,
                "no stability estimate: the Jacobian of the state derivative is not finite at {at}: \
                 d({rate_of})'/d({by}) = {value}; the derivative is NaN or infinite there, so the largest stable \
                 RK4 step is undefined; fix: the parameters pass validation, so this is a fault of \
                 the model's derivative at that point (report it with the plant file)"
            ),
            StabilityError::NoConvergence { at, largest_entry } => write!(
                f,
                "no stability estimate: the eigenvalues of the Jacobian at {at} did not converge in \
                 {MAX_SCHUR_ITERATIONS} Schur iterations (largest entry {largest_entry:e}); the \
                 parameters make the linearised model too badly scaled to estimate the largest stable \
                 RK4 step; fix: check the plant's parameters for extreme values"
            ),
        }
    }
}

impl std::error::Error for StabilityError {}

type Jacobian = SMatrix<f64, N_STATES, N_STATES>;

/// The eigenvalues of `j`, or the first non-finite entry (row by row), or the iteration's
/// failure to converge, as an error; `at` describes the operating point for the message.
fn eigenvalues(
    j: &Jacobian,
    at: impl FnOnce() -> String,
) -> Result<nalgebra::SVector<nalgebra::Complex<f64>, N_STATES>, StabilityError> {
    eigenvalues_within(j, at, MAX_SCHUR_ITERATIONS)
}

/// [`eigenvalues`] with the Schur iteration bounded by `max_iterations`.
fn eigenvalues_within(
    j: &Jacobian,
    at: impl FnOnce() -> String,
    max_iterations: usize,
) -> Result<nalgebra::SVector<nalgebra::Complex<f64>, N_STATES>, StabilityError> {
    for row in 0..N_STATES {
        for col in 0..N_STATES {
            let value = j[(row, col)];
            if !value.is_finite() {
                return Err(StabilityError::NotFinite {
                    at: at(),
                    rate_of: STATE_NAMES[row],
                    by: STATE_NAMES[col],
                    value,
                });
            }
        }
    }
    // Balanced first (a diagonal similarity by powers of two, exact, eigenvalues unchanged):
    // the entries span ~20 decades (βe/V·A against A/M, with small dead volumes), and
    // without balancing the Schur iteration's rounding, ε·‖J‖, is amplified by the
    // eigenvalues' condition: the cylinder's hydraulic frequency came out 13 % off.
    let mut b = *j;
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
    match nalgebra::linalg::Schur::try_new(b, f64::EPSILON, max_iterations) {
        Some(schur) => Ok(schur.complex_eigenvalues()),
        None => Err(StabilityError::NoConvergence {
            at: at(),
            largest_entry: j.amax(),
        }),
    }
}

/// Every `z` with `|z| ≤ STABLE_RADIUS` in the closed left half-plane has `|R(z)| ≤ 1`:
/// the boundary of RK4's stability region comes nearest the origin at `|z| ≈ 2.616`,
/// `arg z ≈ 0.678π` (the test `rk4_is_stable_on_the_left_half_disk_of_the_stable_radius`
/// checks the half-disk point by point). [`largest_stable_step_for`] starts its march there:
/// marching from 0 spent three quarters of a load-time estimate's 6.9 × 10⁸ instructions
/// on the part of each ray that cannot be unstable.
pub const STABLE_RADIUS: f64 = 2.5;

/// Largest `h` for which `|R(h·λ)| ≤ 1` holds on the whole segment `(0, h]`.
/// Modes with a positive real part are physical instabilities, not numerical ones, and
/// give `∞`; so does `λ = 0`.
pub fn largest_stable_step_for(re: f64, im: f64) -> f64 {
    let mag = (re * re + im * im).sqrt();
    if mag == 0.0 || re > 1e-9 * mag {
        return f64::INFINITY;
    }
    let re = re.min(0.0);
    let (ur, ui) = (re / mag, im / mag);
    let unstable = |s: f64| stability_factor(s * ur, s * ui) > 1.0 + 1e-12;
    // March along the ray in |z| = k·ds from STABLE_RADIUS (stable up to there in every
    // direction of the left half-plane), then bisect the first crossing.
    const DS: f64 = 1e-3;
    const K_END: u32 = 10_000; // |z| < 10
    let k_start = (STABLE_RADIUS / DS) as u32;
    for k in k_start + 1..K_END {
        let s = f64::from(k) * DS;
        if unstable(s) {
            let (mut lo, mut hi) = (s - DS, s);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if unstable(mid) { hi = mid } else { lo = mid }
            }
            return lo / mag;
        }
    }
    f64::from(K_END) * DS / mag
}

fn jacobian(plant: &Plant, x: &StateVector, inp: &Inputs) -> Jacobian {
    let modes = [Mode::Normal; 3];
    let mut j = Jacobian::zeros();
    for col in 0..N_STATES {
        let scale: f64 = match col % 4 {
            _ if col >= 12 => {
                if col % 2 == 0 {
                    1e-7
                } else {
                    1e-5
                }
            }
            0 => 1e-7,
            1 => 1e-6,
            _ => 1.0,
        };
        let d = scale.max(1e-7 * x[col].abs());
        let mut xp = *x;
        let mut xm = *x;
        xp[col] += d;
        xm[col] -= d;
        let fp = plant.derivative(&xp, inp, modes);
        let fm = plant.derivative(&xm, inp, modes);
        for row in 0..N_STATES {
            j[(row, col)] = (fp[row] - fm[row]) / (2.0 * d);
        }
    }
    j
}

/// Estimates the largest stable RK4 step of `plant` over its operating range; refuses
/// (rather than iterating forever) when the derivative is not finite at a grid point.
pub fn largest_stable_step(plant: &Plant) -> Result<StabilityEstimate, StabilityError> {
    let c = plant.coeffs();
    let (ps, pt) = (c.ps, c.pt);
    let fr = [1e-6, 0.5, 1.0 - 1e-6];
    let spools = [-0.999, -0.5, 0.0, 0.5, 0.999];
    let pressures = [
        (0.5 * (ps + pt), 0.5 * (ps + pt), "pA = pB = (Ps+Pt)/2"),
        (pt, ps, "pA = Pt, pB = Ps"),
        (ps, pt, "pA = Ps, pB = Pt"),
        (pt, pt, "pA = pB = Pt"),
        (ps, ps, "pA = pB = Ps"),
    ];
    let mut best = StabilityEstimate {
        largest_step: f64::INFINITY,
        eigenvalue: (0.0, 0.0),
        at: String::new(),
        points: 0,
    };
    for &f13 in &fr {
        for &f2 in &fr {
            for &u in &spools {
                for &(pa, pb, pdesc) in &pressures {
                    let mut x = [0.0; N_STATES];
                    for a in 0..3 {
                        let [lo, hi] = c.limits[a];
                        let f = if a == 1 { f2 } else { f13 };
                        x[axis_base(a)] = lo + f * (hi - lo);
                        x[axis_base(a) + 2] = pa;
                        x[axis_base(a) + 3] = pb;
                        x[spool_base(a)] = u;
                    }
                    let inp = Inputs {
                        u: [u; 3],
                        ..Inputs::default()
                    };
                    let at = || {
                        format!(
                            "{} = {:.4}, {} = {:.4}, {} = {:.4}, xs = {u}, {pdesc}",
                            STATE_NAMES[0], x[0], STATE_NAMES[4], x[4], STATE_NAMES[8], x[8]
                        )
                    };
                    let eig = eigenvalues(&jacobian(plant, &x, &inp), at)?;
                    best.points += 1;
                    for l in eig.iter() {
                        let h = largest_stable_step_for(l.re, l.im);
                        if h < best.largest_step {
                            best.largest_step = h;
                            best.eigenvalue = (l.re, l.im);
                            best.at = at();
                        }
                    }
                }
            }
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::PlantParams;

    #[test]
    fn ray_bound_matches_the_real_and_imaginary_axis_limits() {
        assert!((largest_stable_step_for(-1000.0, 0.0) * 1000.0 - 2.785).abs() < 1e-3);
        assert!((largest_stable_step_for(0.0, 1000.0) * 1000.0 - 2.0 * 2f64.sqrt()).abs() < 1e-3);
        assert_eq!(largest_stable_step_for(5.0, 0.0), f64::INFINITY);
    }

    #[test]
    fn rk4_is_stable_on_the_left_half_disk_of_the_stable_radius() {
        // Polar grid over {|z| ≤ STABLE_RADIUS, Re z ≤ 0}: 2001 directions × 2500 radii.
        // Between grid points |R| cannot rise by more than max|R'|·(grid spacing) ≤
        // 9.2 × 1.6e-3 ≈ 0.015, so also require a margin where the grid is away from the
        // imaginary axis (on it, |R(iy)|² = 1 − y⁶/72 + y⁸/576 ≤ 1 exactly for y² ≤ 8).
        let (n_dir, n_rad) = (2001, 2500);
        for i in 0..n_dir {
            let theta = core::f64::consts::FRAC_PI_2 * (1.0 + i as f64 / (n_dir - 1) as f64);
            let (c, sn) = (theta.cos(), theta.sin());
            for k in 1..=n_rad {
                let r = STABLE_RADIUS * k as f64 / n_rad as f64;
                let f = stability_factor(r * c, r * sn);
                assert!(f <= 1.0 + 1e-12, "|R| = {f} at r = {r}, theta = {theta}");
                if r * c < -0.1 {
                    assert!(
                        f < 1.0 - 0.015,
                        "|R| = {f} at r = {r}, theta = {theta}: no margin"
                    );
                }
            }
        }
        // and the radius is below the nearest unstable point by a margin
        let nearest = (0..2001)
            .map(|i| {
                let theta = core::f64::consts::FRAC_PI_2 * (1.0 + i as f64 / 2000.0);
                largest_stable_step_for(theta.cos(), theta.sin())
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (2.6..2.63).contains(&nearest) && nearest > STABLE_RADIUS + 0.1,
            "{nearest}"
        );
    }

    #[test]
    fn the_march_from_the_stable_radius_finds_what_a_march_from_zero_finds() {
        fn from_zero(re: f64, im: f64) -> f64 {
            let mag = (re * re + im * im).sqrt();
            let re = re.min(0.0);
            let (ur, ui) = (re / mag, im / mag);
            let unstable = |s: f64| stability_factor(s * ur, s * ui) > 1.0 + 1e-12;
            let mut k = 1;
            while k < 10_000 {
                let s = k as f64 * 1e-3;
                if unstable(s) {
                    let (mut lo, mut hi) = (s - 1e-3, s);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if unstable(mid) { hi = mid } else { lo = mid }
                    }
                    return lo / mag;
                }
                k += 1;
            }
            10.0 / mag
        }
        for i in 0..=400 {
            let theta = core::f64::consts::FRAC_PI_2 * (1.0 + i as f64 / 400.0);
            for mag in [1.0, 3.7e3, 2.2e5] {
                let (re, im) = (mag * theta.cos(), mag * theta.sin());
                let (a, b) = (largest_stable_step_for(re, im), from_zero(re, im));
                assert!((a - b).abs() <= 1e-12 * b, "theta {theta}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn default_plant_accepts_half_a_millisecond() {
        let plant = Plant::new(&PlantParams::default(), 5e-4).unwrap();
        let est = largest_stable_step(&plant).unwrap();
        assert!(est.largest_step > 5e-4, "{est}");
        // MODEL.md: the stiffest mode is a chamber at its dead volume behind a fully open
        // tank edge, λ = βe/VL·Ap(1)/sqrt(Δp_tr) ≈ 3.6e3 1/s → h < 2.785/λ ≈ 0.78 ms.
        let k = plant.pseudo_sections();
        let lambda = 1e9 / 1e-4 * k.ap(1.0) / 1e4f64.sqrt();
        let h_formula = 2.785 / lambda;
        assert!(
            est.largest_step <= h_formula * 1.01,
            "{est} vs formula {h_formula:e}"
        );
        assert!(
            est.largest_step >= h_formula * 0.8,
            "{est} vs formula {h_formula:e}"
        );
    }

    #[test]
    fn a_non_finite_jacobian_is_refused_naming_the_entry_and_the_point() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut j = Jacobian::identity() * -3.0;
            j[(5, 7)] = bad;
            let e = eigenvalues(&j, || "the test point".into()).unwrap_err();
            let StabilityError::NotFinite {
                rate_of, by, value, ..
            } = e.clone()
            else {
                panic!("{e}")
            };
            assert_eq!((rate_of, by), (STATE_NAMES[5], STATE_NAMES[7]), "{e}");
            assert!(value.is_nan() == bad.is_nan() && (value.is_nan() || value == bad));
            let msg = e.to_string();
            for part in [
                "the test point",
                STATE_NAMES[5],
                STATE_NAMES[7],
                "not finite",
                "fix:",
            ] {
                assert!(msg.contains(part), "{part:?} missing in {msg}");
            }
        }
        // the first entry in row order is named, also in the last row and column
        let mut j = Jacobian::zeros();
        j[(N_STATES - 1, N_STATES - 1)] = f64::NAN;
        j[(N_STATES - 1, 0)] = f64::INFINITY;
        let e = eigenvalues(&j, String::new).unwrap_err();
        let StabilityError::NotFinite { rate_of, by, .. } = e else {
            panic!("{e}")
        };
        assert_eq!((rate_of, by), (STATE_NAMES[N_STATES - 1], STATE_NAMES[0]));
    }

    #[test]
    fn a_stalled_eigenvalue_iteration_is_refused_naming_the_point_not_looped_on() {
        // A full, non-symmetric matrix needs more than one Francis step: with the bound at 1
        // the iteration stops unconverged, and the estimate must say so instead of looping
        // (a fuzzed FMU parameter set made nalgebra's unbounded iteration run for minutes).
        let mut j = Jacobian::zeros();
        for r in 0..N_STATES {
            for c in 0..N_STATES {
                j[(r, c)] = ((r * 7 + c * 13) % 17) as f64 - 8.0;
            }
        }
        let e = eigenvalues_within(&j, || "the test point".into(), 1).unwrap_err();
        let StabilityError::NoConvergence { at, largest_entry } = e.clone() else {
            panic!("{e}")
        };
        assert_eq!((at.as_str(), largest_entry), ("the test point", 8.0));
        let msg = e.to_string();
        for part in [
            "the test point",
            "did not converge",
            "10000 Schur iterations",
            "fix:",
        ] {
            assert!(msg.contains(part), "{part:?} missing in {msg}");
        }
        // the same matrix with the real bound converges
        assert!(eigenvalues(&j, || unreachable!()).is_ok());
    }

    #[test]
    fn a_finite_jacobian_gives_its_eigenvalues() {
        let mut j = Jacobian::zeros();
        for i in 0..N_STATES {
            j[(i, i)] = -(i as f64 + 1.0);
        }
        // one rotation block: eigenvalues −1 ± 2i
        j[(0, 0)] = -1.0;
        j[(1, 1)] = -1.0;
        j[(0, 1)] = 2.0;
        j[(1, 0)] = -2.0;
        let mut eig: Vec<(f64, f64)> = eigenvalues(&j, || unreachable!())
            .unwrap()
            .iter()
            .map(|l| (l.re, l.im))
            .collect();
        eig.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let mut want: Vec<(f64, f64)> = (3..=N_STATES).map(|i| (-(i as f64), 0.0)).collect();
        want.extend([(-1.0, -2.0), (-1.0, 2.0)]);
        want.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for (g, w) in eig.iter().zip(&want) {
            assert!(
                (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9,
                "{eig:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn the_estimate_reads_with_its_step_eigenvalue_point_and_count() {
        let e = StabilityEstimate {
            largest_step: 7.8e-4,
            eigenvalue: (-3571.0, 12.5),
            at: "theta1 = 0.0000".into(),
            points: 225,
        };
        assert_eq!(
            e.to_string(),
            "largest stable step 7.800e-4 s, set by the eigenvalue -3.5710e3+1.2500e1i 1/s at theta1 = 0.0000 (225 operating points)"
        );
    }

    #[test]
    fn the_step_found_on_a_ray_is_the_first_crossing_of_the_stability_boundary() {
        // whichever direction of the left half plane: |R(z)| ≤ 1 on the whole segment up to
        // h·λ, and > 1 just beyond it
        for deg in [90.0f64, 95.0, 120.0, 135.0, 150.0, 170.0, 180.0] {
            let (re, im) = (1000.0 * deg.to_radians().cos(), 1000.0 * deg.to_radians().sin());
            let re = if deg == 90.0 { 0.0 } else { re };
            let h = largest_stable_step_for(re, im);
            assert!(h.is_finite() && h > 0.0, "{deg}°: {h}");
            for k in 1..=1000 {
                let f = k as f64 / 1000.0 * (1.0 - 1e-9);
                assert!(
                    stability_factor(f * h * re, f * h * im) <= 1.0 + 1e-12,
                    "{deg}°: unstable at {f}·h"
                );
            }
            let beyond = 1.0 + 1e-6;
            assert!(
                stability_factor(beyond * h * re, beyond * h * im) > 1.0 + 1e-12,
                "{deg}°: h = {h} is not the edge"
            );
        }
        // scale: the step is inversely proportional to |λ|
        let r = largest_stable_step_for(-10.0, 0.0) / largest_stable_step_for(-1e4, 0.0);
        assert!((r - 1e3).abs() < 1e-9 * 1e3, "{r}");
    }

    #[test]
    fn a_mode_counts_as_oscillating_up_to_a_relative_real_part_of_1e_9() {
        // a purely imaginary mode computed with a rounding error of +1e-10·|λ|: still the
        // imaginary-axis bound 2√2/|λ|
        let h = largest_stable_step_for(1e-7, 1000.0);
        assert!((h * 1000.0 - 2.0 * 2f64.sqrt()).abs() < 1e-3, "{h}");
        // a real growth of 1e-3·|λ| is a physical instability: no step bound
        assert_eq!(largest_stable_step_for(1.0, 1000.0), f64::INFINITY);
        assert_eq!(largest_stable_step_for(0.0, 0.0), f64::INFINITY);
    }

    /// The Jacobian by Richardson-extrapolated central differences with increments of our
    /// own (independent of the ones `jacobian` uses), error O(d⁴).
    fn reference_jacobian(plant: &Plant, x: &StateVector, inp: &Inputs) -> Jacobian {
        let modes = [Mode::Normal; 3];
        let mut j = Jacobian::zeros();
        for col in 0..N_STATES {
            let d = match STATE_NAMES[col].chars().next().unwrap() {
                'p' if col % 4 >= 2 && col < 12 => 20.0, // pressures [Pa]
                'o' | 'v' => 1e-4,                       // velocities
                _ => 1e-5,                               // positions
            };
            let diff = |d: f64| {
                let (mut xp, mut xm) = (*x, *x);
                xp[col] += d;
                xm[col] -= d;
                let (fp, fm) = (
                    plant.derivative(&xp, inp, modes),
                    plant.derivative(&xm, inp, modes),
                );
                core::array::from_fn::<f64, N_STATES, _>(|r| (fp[r] - fm[r]) / (2.0 * d))
            };
            let (a, b) = (diff(d), diff(0.5 * d));
            for row in 0..N_STATES {
                j[(row, col)] = (4.0 * b[row] - a[row]) / 3.0;
            }
        }
        j
    }

    #[test]
    fn the_jacobian_agrees_with_an_extrapolated_reference_in_every_column() {
        let plant = Plant::new(&PlantParams::default(), 5e-4).unwrap();
        let c = plant.coeffs();
        for (f, u, pa, pb) in [
            (0.5, 0.5, 0.5, 0.5),
            (0.3, -0.7, 0.8, 0.25),
            (0.9, 0.2, 0.35, 0.6),
        ] {
            let mut x = [0.0; N_STATES];
            for a in 0..3 {
                let [lo, hi] = c.limits[a];
                x[axis_base(a)] = lo + f * (hi - lo);
                x[axis_base(a) + 1] = 0.05 * (a as f64 + 1.0);
                x[axis_base(a) + 2] = c.pt + pa * (c.ps - c.pt);
                x[axis_base(a) + 3] = c.pt + pb * (c.ps - c.pt);
                x[spool_base(a)] = u;
                x[spool_base(a) + 1] = 0.1;
            }
            let inp = Inputs {
                u: [u; 3],
                ..Inputs::default()
            };
            let (j, r) = (jacobian(&plant, &x, &inp), reference_jacobian(&plant, &x, &inp));
            for col in 0..N_STATES {
                let scale = (0..N_STATES).map(|row| r[(row, col)].abs()).fold(0.0, f64::max);
                for row in 0..N_STATES {
                    let err = (j[(row, col)] - r[(row, col)]).abs();
                    assert!(
                        err <= 1e-5 * scale + 1e-9,
                        "d({})'/d({}) = {:e}, reference {:e} (column scale {scale:e}) at f = {f}, u = {u}",
                        STATE_NAMES[row],
                        STATE_NAMES[col],
                        j[(row, col)],
                        r[(row, col)]
                    );
                }
            }
        }
    }

    #[test]
    fn the_estimate_samples_225_operating_points() {
        let plant = Plant::new(&PlantParams::default(), 5e-4).unwrap();
        assert_eq!(largest_stable_step(&plant).unwrap().points, 3 * 3 * 5 * 5);
    }

    #[test]
    fn a_fast_spool_sets_the_estimate_through_its_own_mode() {
        // a 3 kHz spool (ζ = 0.7): eigenvalues −ζωn ± iωn·sqrt(1 − ζ²), |λ| = ωn ≈ 1.9e4 1/s,
        // far stiffer than the chambers (3.6e3 1/s)
        let mut p = PlantParams::default();
        p.valve.spool.natural_frequency = 3000.0;
        p.valve.spool.damping = 0.7;
        let wn = 2.0 * core::f64::consts::PI * 3000.0;
        let (re, im) = (-0.7 * wn, wn * (1.0f64 - 0.49).sqrt());
        let want = largest_stable_step_for(re, im);
        let est = largest_stable_step(&Plant::new(&p, 1e-4).unwrap()).unwrap();
        assert!((est.largest_step / want - 1.0).abs() < 1e-4, "{est} vs {want:e}");
        assert!(
            (est.eigenvalue.0 / re - 1.0).abs() < 1e-4 && (est.eigenvalue.1.abs() / im - 1.0).abs() < 1e-4,
            "{est}"
        );
    }

    #[test]
    fn the_stiff_chamber_is_found_on_either_side_and_at_either_stroke_end() {
        // one small dead volume at a time, on vane 1: its chamber behind a fully open tank
        // edge sets the step, λ = βe/V·Ap(1)/sqrt(Δp_tr); the grid must reach it whichever
        // chamber (spool sign) and stroke end it is
        let base = largest_stable_step(&Plant::new(&PlantParams::default(), 5e-4).unwrap())
            .unwrap()
            .largest_step;
        for side in ["a", "b"] {
            let mut p = PlantParams::default();
            let v = 1e-5;
            if side == "a" {
                p.vane1.dead_volume_a = v;
            } else {
                p.vane1.dead_volume_b = v;
            }
            let plant = Plant::new(&p, 1e-4).unwrap();
            let est = largest_stable_step(&plant).unwrap();
            let lambda = p.fluid.bulk_modulus / v * plant.pseudo_sections().ap(1.0)
                / p.valve.transition_pressure.sqrt();
            let h = 2.785 / lambda;
            assert!(est.largest_step < 0.5 * base, "chamber {side}: {est}");
            assert!(
                est.largest_step <= 1.01 * h && est.largest_step >= 0.8 * h,
                "chamber {side}: {est} vs formula {h:e}"
            );
        }
    }
}
