//! Spool dynamics of the servo-solenoid valve: non-linear second order with velocity and
//! acceleration limits (MODEL.md section 2; Ferreira et al., Proc. IMechE Part I, 2002).

use crate::lane::{Lane, clamp_l};
use crate::params::SpoolParams;

/// Precomputed spool coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spool {
    /// Dynamics on; off means `xs = clamp(u, −1, 1)` (the paper's algebraic valve).
    pub enabled: bool,
    /// ωn² [1/s²].
    pub wn2: f64,
    /// 2·ζ·ωn [1/s].
    pub two_zeta_wn: f64,
    /// Velocity limit Lv [1/s].
    pub lv: f64,
    /// Acceleration limit La [1/s²].
    pub la: f64,
}

impl Spool {
    /// From the parameters.
    pub fn new(p: &SpoolParams) -> Self {
        let wn = 2.0 * core::f64::consts::PI * p.natural_frequency;
        Spool {
            enabled: p.enabled,
            wn2: wn * wn,
            two_zeta_wn: 2.0 * p.damping * wn,
            lv: p.velocity_limit,
            la: p.acceleration_limit,
        }
    }

    /// Spool acceleration `vs'` for command `u` (already clamped to [−1, 1]), position `xs`
    /// and velocity `vs`: `ωn²(u − xs) − 2ζωn·vs`, clamped to ±La, zero while the velocity
    /// limit is reached and `a` pushes further, zero while at a stroke end pushing outward.
    #[inline(always)]
    pub fn acceleration(&self, u: f64, xs: f64, vs: f64) -> f64 {
        acceleration(self.wn2, self.two_zeta_wn, self.lv, self.la, u, xs, vs)
    }

    /// After a step: `vs` clamped to ±Lv, `xs` to [−1, 1] with the velocity zeroed at the stop.
    #[inline(always)]
    pub fn clamp(&self, xs: &mut f64, vs: &mut f64) {
        (*xs, *vs) = clamp(self.lv, *xs, *vs);
    }
}

/// [`Spool::clamp`] in lane form: `vs.clamp(−Lv, Lv)` written out (the same value for
/// Lv ≥ 0), then `xs` beyond ±1 put on the stroke end with `vs = 0`.
#[inline(always)]
pub(crate) fn clamp<T: Lane>(lv: T, xs: T, vs: T) -> (T, T) {
    let (zero, one) = (T::splat(0.0), T::splat(1.0));
    let vs = clamp_l(vs, -lv, lv);
    let (hi, lo) = (one.lt(xs), xs.lt(-one));
    (
        T::select(hi, one, T::select(lo, -one, xs)),
        T::select(hi | lo, zero, vs),
    )
}

/// [`Spool::acceleration`] in lane form (one plant or a batch, `crate::lane`).
#[inline(always)]
pub(crate) fn acceleration<T: Lane>(wn2: T, two_zeta_wn: T, lv: T, la: T, u: T, xs: T, vs: T) -> T {
    let a = wn2 * (u - xs) - two_zeta_wn * vs;
    // branch-free (comparisons, `&`, `|`, selects), so that the lanes of a batch compute
    // it in packed instructions; the limit is `a.clamp(−La, La)` written out (the same
    // value for La ≥ 0, NaN kept)
    let (zero, one) = (T::splat(0.0), T::splat(1.0));
    let a = clamp_l(a, -la, la);
    let (up, down) = (zero.lt(a), a.lt(zero));
    let at_speed = (lv.le(vs) & up) | (vs.le(-lv) & down);
    let at_end = (one.le(xs) & up) | (xs.le(-one) & down);
    T::select(at_speed | at_end, zero, a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::PlantParams;
    use crate::rk4::rk4_step;

    fn spool() -> Spool {
        Spool::new(&PlantParams::default().valve.spool)
    }

    fn run(s: &Spool, u: f64, t_end: f64, h: f64) -> (f64, f64, f64) {
        let mut x = [0.0, 0.0];
        let mut vmax: f64 = 0.0;
        for _ in 0..(t_end / h).round() as usize {
            rk4_step(&mut x, h, |x, d| {
                d[0] = x[1];
                d[1] = s.acceleration(u, x[0], x[1]);
            });
            let (mut a, mut b) = (x[0], x[1]);
            s.clamp(&mut a, &mut b);
            x = [a, b];
            vmax = vmax.max(x[1].abs());
        }
        (x[0], x[1], vmax)
    }

    #[test]
    fn small_steps_settle_with_the_second_order_overshoot() {
        // 1 % step: no limit is reached; overshoot of a ζ = 0.7 second order is 4.6 %.
        let s = spool();
        let h = 1e-5;
        let mut x = [0.0, 0.0];
        let mut peak: f64 = 0.0;
        for _ in 0..5000 {
            rk4_step(&mut x, h, |x, d| {
                d[0] = x[1];
                d[1] = s.acceleration(0.01, x[0], x[1]);
            });
            peak = peak.max(x[0]);
        }
        let zeta: f64 = 0.7;
        let os = (-zeta * core::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
        assert!((peak / 0.01 - 1.0 - os).abs() < 1e-3, "peak {peak}");
        assert!((x[0] - 0.01).abs() < 1e-6);
    }

    #[test]
    fn full_stroke_moves_at_the_velocity_limit_and_stops_at_the_end() {
        let s = spool();
        let (xs, vs, vmax) = run(&s, 1.0, 0.05, 1e-5);
        assert!(vmax <= s.lv + 1e-9, "vmax {vmax}");
        assert!(vmax > 0.99 * s.lv);
        assert!((xs - 1.0).abs() < 1e-3 && vs.abs() < 1.0, "{xs} {vs}");
        assert!(xs <= 1.0);
    }

    #[test]
    fn spool_stops_at_full_stroke() {
        let s = spool();
        let (mut xs, mut vs) = (1.02, 150.0);
        s.clamp(&mut xs, &mut vs);
        assert_eq!((xs, vs), (1.0, 0.0));
        assert_eq!(s.acceleration(1.0, 1.0, 0.0), 0.0);
        // pushing back inward is allowed at the end
        assert!(s.acceleration(0.0, 1.0, 0.0) < 0.0);
    }
}
