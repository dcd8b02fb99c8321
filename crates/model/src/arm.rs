//! The horizontal two-link arm: Lagrange dynamics, held joints as constraints and the
//! plastic impact of a joint on its stop (MODEL.md sections 4 and 6).

use crate::lane::Lane;
use crate::params::ArmParams;

/// Precomputed arm coefficients: `J11 = a + 2b·cos q2`, `J12 = d + b·cos q2`, `J22 = d`,
/// with `a = m1·lc1² + I1 + m2·(L1² + lc2²) + I2`, `b = m2·L1·lc2`, `d = m2·lc2² + I2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm {
    a: f64,
    b: f64,
    d: f64,
    offset: f64,
}

/// The configuration-dependent terms at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmTerms {
    /// J11 [kg m²].
    pub j11: f64,
    /// J12 = J21 [kg m²].
    pub j12: f64,
    /// J22 [kg m²].
    pub j22: f64,
    /// Coriolis/centrifugal torque h1 [N m].
    pub h1: f64,
    /// Centrifugal torque h2 [N m].
    pub h2: f64,
}

impl Arm {
    /// From the parameters.
    pub fn new(p: &ArmParams) -> Self {
        Arm {
            a: p.m1 * p.lc1 * p.lc1 + p.i1 + p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2) + p.i2,
            b: p.m2 * p.l1 * p.lc2,
            d: p.m2 * p.lc2 * p.lc2 + p.i2,
            offset: p.theta2_offset,
        }
    }

    /// The angle offset `θ2_offset` [rad]: `q2 = θ2 − θ2_offset`.
    #[inline(always)]
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// Inertia matrix `(J11, J12, J22)` at vane-2 angle `theta2` [rad].
    #[inline(always)]
    pub fn inertia(&self, theta2: f64) -> (f64, f64, f64) {
        let c = (theta2 - self.offset).cos();
        (self.a + 2.0 * self.b * c, self.d + self.b * c, self.d)
    }

    /// Inertia and velocity terms at `theta2` with joint rates `w1`, `w2` [rad/s]:
    /// `h1 = −m2·L1·lc2·sin q2·(2·ω1·ω2 + ω2²)`, `h2 = m2·L1·lc2·sin q2·ω1²`.
    #[inline(always)]
    pub fn terms(&self, theta2: f64, w1: f64, w2: f64) -> ArmTerms {
        self.terms_sc((theta2 - self.offset).sin_cos(), w1, w2)
    }

    /// [`terms`](Arm::terms) from `(sin q2, cos q2)`, `q2 = θ2 − θ2_offset`, computed by
    /// the caller (the plant step evaluates the sine once per step, see
    /// [`sin_cos_near`]).
    #[inline(always)]
    pub fn terms_sc(&self, sc: (f64, f64), w1: f64, w2: f64) -> ArmTerms {
        ArmL::of(self).terms_sc(sc, w1, w2).into()
    }

    /// Joint accelerations [rad/s²] for joint torques `tau` [N m], with held joints as
    /// constraints: a held joint's acceleration is 0 and the other obeys its own row.
    #[inline(always)]
    pub fn accelerations(&self, t: &ArmTerms, tau: [f64; 2], held: [bool; 2]) -> [f64; 2] {
        TermsL::from(*t).accelerations(tau, held)
    }

    /// Generalised forces [N m] that the stops carry on held joints (0 on free joints):
    /// with joint 1 held `f1 = τ1 − h1 − J12·θ2''`; with joint 2 held `f2 = τ2 − h2 − J21·θ1''`;
    /// with both held `f_i = τ_i − h_i`. A stop is left when its force points away from it.
    pub fn constraint_forces(&self, t: &ArmTerms, tau: [f64; 2], held: [bool; 2]) -> [f64; 2] {
        TermsL::from(*t).constraint_forces(tau, held)
    }

    /// Joint rates after a plastic impact, at post-step `theta2`: the joint(s) in `newly`
    /// stop; a joint that stays free keeps its generalised momentum through the impulse
    /// (`ω2 ← ω2 + (J21/J22)·ω1` when joint 1 stops, `ω1 ← ω1 + (J12/J11)·ω2` when joint 2
    /// stops); when both end up held both rates are 0. `held` is the modes after the step.
    pub fn impact(&self, theta2: f64, w: [f64; 2], newly: [bool; 2], held: [bool; 2]) -> [f64; 2] {
        if held[0] && held[1] {
            return [0.0, 0.0];
        }
        let (j11, j12, j22) = self.inertia(theta2);
        if newly[0] {
            [0.0, w[1] + j12 / j22 * w[0]]
        } else if newly[1] {
            [w[0] + j12 / j11 * w[1], 0.0]
        } else {
            w
        }
    }

    /// Kinetic energy `½·ωᵀ·J·ω` [J].
    pub fn kinetic_energy(&self, theta2: f64, w: [f64; 2]) -> f64 {
        let (j11, j12, j22) = self.inertia(theta2);
        0.5 * (j11 * w[0] * w[0] + 2.0 * j12 * w[0] * w[1] + j22 * w[1] * w[1])
    }
}

/// The arm coefficients of [`Arm`] in lane form (one plant or a batch, `crate::lane`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArmL<T> {
    pub a: T,
    pub b: T,
    pub d: T,
    pub offset: T,
}

/// [`ArmTerms`] in lane form.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TermsL<T> {
    pub j11: T,
    pub j12: T,
    pub j22: T,
    pub h1: T,
    pub h2: T,
}

impl ArmL<f64> {
    #[inline(always)]
    pub fn of(a: &Arm) -> Self {
        ArmL {
            a: a.a,
            b: a.b,
            d: a.d,
            offset: a.offset,
        }
    }
}

impl<T: Lane> ArmL<T> {
    /// See [`Arm::terms_sc`]: `J11 = a + 2b·cos q2`, `J12 = d + b·cos q2`, `J22 = d`,
    /// `h1 = −b·sin q2·(2·ω1·ω2 + ω2²)`, `h2 = b·sin q2·ω1²`.
    #[inline(always)]
    pub fn terms_sc(&self, (s, c): (T, T), w1: T, w2: T) -> TermsL<T> {
        let bs = self.b * s;
        TermsL {
            j11: self.a + T::splat(2.0) * self.b * c,
            j12: self.d + self.b * c,
            j22: self.d,
            h1: -bs * (T::splat(2.0) * w1 * w2 + w2 * w2),
            h2: bs * w1 * w1,
        }
    }
}

impl<T: Lane> TermsL<T> {
    /// See [`Arm::accelerations`].
    #[inline(always)]
    pub fn accelerations(&self, tau: [T; 2], held: [T::Mask; 2]) -> [T; 2] {
        let t = self;
        let r1 = tau[0] - t.h1;
        let r2 = tau[1] - t.h2;
        let zero = T::splat(0.0);
        T::pick(
            held[0],
            #[inline(always)]
            || {
                T::pick(
                    held[1],
                    #[inline(always)]
                    || [zero, zero],
                    #[inline(always)]
                    || [zero, r2 / t.j22],
                )
            },
            #[inline(always)]
            || {
                T::pick(
                    held[1],
                    #[inline(always)]
                    || [r1 / t.j11, zero],
                    #[inline(always)]
                    || {
                        let inv_det = T::splat(1.0) / (t.j11 * t.j22 - t.j12 * t.j12);
                        [
                            (t.j22 * r1 - t.j12 * r2) * inv_det,
                            (-t.j12 * r1 + t.j11 * r2) * inv_det,
                        ]
                    },
                )
            },
        )
    }

    /// See [`Arm::constraint_forces`].
    #[inline(always)]
    pub fn constraint_forces(&self, tau: [T; 2], held: [T::Mask; 2]) -> [T; 2] {
        let t = self;
        let acc = t.accelerations(tau, held);
        let r1 = tau[0] - t.h1;
        let r2 = tau[1] - t.h2;
        let zero = T::splat(0.0);
        let [f1] = T::pick(
            held[0],
            #[inline(always)]
            || [r1 - t.j12 * acc[1]],
            #[inline(always)]
            || [zero],
        );
        let [f2] = T::pick(
            held[1],
            #[inline(always)]
            || [r2 - t.j12 * acc[0]],
            #[inline(always)]
            || [zero],
        );
        [f1, f2]
    }
}

impl From<TermsL<f64>> for ArmTerms {
    #[inline(always)]
    fn from(t: TermsL<f64>) -> ArmTerms {
        ArmTerms {
            j11: t.j11,
            j12: t.j12,
            j22: t.j22,
            h1: t.h1,
            h2: t.h2,
        }
    }
}

impl From<ArmTerms> for TermsL<f64> {
    #[inline(always)]
    fn from(t: ArmTerms) -> TermsL<f64> {
        TermsL {
            j11: t.j11,
            j12: t.j12,
            j22: t.j22,
            h1: t.h1,
            h2: t.h2,
        }
    }
}

/// `(sin q, cos q)` from those of a nearby `q0`, `(s0, c0)`, by the angle-addition
/// formulas with `sin δ`, `cos δ` of `δ = q − q0` from their Taylor series (`|δ| ≤ 0.02`,
/// the bound included; farther away `q.sin_cos()`): `sin δ` to δ⁷, truncated below 2e-21
/// relative; `1 − cos δ` to δ⁶, truncated below δ⁸/8! ≤ 6.4e-19 absolute, 0.6 % of an ulp
/// of `cos δ ≈ 1` (a δ⁸ term would change a result's bits only where it rounds). Within a
/// few units in the last place of `q.sin_cos()` at a fraction of its cost: the RK4 stages
/// and the published accelerations of a step move θ2 by `|ω2|·h`, far less than 0.02 rad.
#[inline(always)]
pub fn sin_cos_near(q: f64, q0: f64, s0: f64, c0: f64) -> (f64, f64) {
    let d = q - q0;
    if d.abs() > SIN_COS_NEAR {
        return q.sin_cos();
    }
    sin_cos_taylor(d, s0, c0)
}

/// `(sin q, cos q)` of the step's start, in lane form (one plant or a batch: the same
/// operations per lane, so that a batch's lanes equal their scalar plants bit for bit and
/// the batch computes eight lanes an instruction instead of calling libm per lane).
///
/// fdlibm's method (FreeBSD `e_rem_pio2.c`, `k_sin.c`, `k_cos.c`): `q = n·π/2 + y` with
/// `n` the nearest integer to `q·2/π` and `y` as a head and tail, π/2 subtracted in three
/// rounds of 33 bits and a tail (`n` times a 33-bit part exact for `|n| < 2²⁰`), then the
/// kernels' minimax polynomials on `|y| ≤ π/4` and the quadrant `n mod 4`. Within an ulp of
/// libm's (`tests`: ±8 rad and around every multiple of π/4). Beyond `|q| ≈ 2²⁰·π/2`
/// (never for a joint angle) the reduction loses accuracy; non-finite `q` gives NaN, as
/// libm's.
#[inline(always)]
pub(crate) fn sin_cos_l<T: Lane>(q: T) -> (T, T) {
    const INV_PIO2: f64 = 6.366_197_723_675_813_824_33e-1;
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
    const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
    // 1.5·2⁵²: adding and subtracting it rounds to the nearest integer (ties to even)
    const TOINT: f64 = 6_755_399_441_055_744.0;
    let c = T::splat;
    let n = (q * c(INV_PIO2) + c(TOINT)) - c(TOINT);
    // three rounds (fdlibm takes the second and third only where the first cancels; taken
    // always, branch-free: as accurate or more), good to ≈ 151 bits of π/2
    let t = q - n * c(PIO2_1);
    let w = n * c(PIO2_2);
    let r = t - w;
    let t = r;
    let w3 = n * c(PIO2_3);
    let r = t - w3;
    let w = n * c(PIO2_3T) - ((t - r) - w3);
    let y0 = r - w;
    let y1 = (r - y0) - w;
    // k_sin.c with its tail: sin(y0 + y1)
    let z = y0 * y0;
    let v = z * y0;
    let p = c(8.333_333_333_322_489_461_24e-3)
        + z * (c(-1.984_126_982_985_794_931_34e-4)
            + z * (c(2.755_731_370_707_006_767_89e-6)
                + z * (c(-2.505_076_025_340_686_341_95e-8) + z * c(1.589_690_995_211_550_102_21e-10))));
    let sin_y = y0 - ((z * (c(0.5) * y1 - v * p) - y1) - v * c(-1.666_666_666_666_663_243_48e-1));
    // k_cos.c with its tail: cos(y0 + y1)
    let zz = z * z;
    let pc = z
        * (c(4.166_666_666_666_660_190_37e-2)
            + z * (c(-1.388_888_888_887_410_957_49e-3) + z * c(2.480_158_728_947_672_941_78e-5)))
        + zz * zz
            * (c(-2.755_731_435_139_066_330_35e-7)
                + z * (c(2.087_572_321_298_174_827_90e-9) + z * c(-1.135_964_755_778_819_482_65e-11)));
    let hz = c(0.5) * z;
    let one_hz = c(1.0) - hz;
    let cos_y = one_hz + (((c(1.0) - one_hz) - hz) + (z * pc - y0 * y1));
    // the quadrant n mod 4 = n − 4·⌊n/4⌋
    let m = n * c(0.25);
    let rm = (m + c(TOINT)) - c(TOINT);
    let fl = T::select(m.lt(rm), rm - c(1.0), rm);
    let k = n - c(4.0) * fl;
    let odd = c(0.5).lt(k) & k.lt(c(1.5)) | c(2.5).lt(k);
    let sin_neg = c(1.5).lt(k);
    let cos_neg = c(0.5).lt(k) & k.lt(c(2.5));
    let (s, co) = (T::select(odd, cos_y, sin_y), T::select(odd, sin_y, cos_y));
    (T::select(sin_neg, -s, s), T::select(cos_neg, -co, co))
}

/// How far [`sin_cos_near`] uses the series [rad].
pub(crate) const SIN_COS_NEAR: f64 = 0.02;

/// The series branch of [`sin_cos_near`], `δ = q − q0` with `|δ| ≤ 0.02` (branch-free, so
/// that the lanes of a batch compute it in packed instructions).
#[inline(always)]
pub(crate) fn sin_cos_taylor(d: f64, s0: f64, c0: f64) -> (f64, f64) {
    let d2 = d * d;
    // sin δ = δ − δ³/3! + δ⁵/5! − δ⁷/7!;  1 − cos δ = δ²/2! − δ⁴/4! + δ⁶/6!
    let sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
    let e = d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
    // sin(q0 + δ) = s0 + (c0·sin δ − s0·(1 − cos δ)), cos likewise: the small corrections
    // are added last so that δ = 0 gives (s0, c0) exactly
    (s0 + (c0 * sd - s0 * e), c0 - (s0 * sd + c0 * e))
}

#[cfg(test)]
mod tests {
    #[test]
    fn sin_cos_near_agrees_with_sin_cos_to_a_few_ulps() {
        for i in 0..2000 {
            let q0 = -3.0 + 6.0 * (i as f64 / 2000.0);
            let (s0, c0) = q0.sin_cos();
            assert_eq!(super::sin_cos_near(q0, q0, s0, c0), (s0, c0));
            for d in [1e-9, -3e-6, 1e-4, -2.5e-3, 0.0199, -0.02, 0.05, -1.0] {
                let q = q0 + d;
                let (s, c) = super::sin_cos_near(q, q0, s0, c0);
                let (ws, wc) = q.sin_cos();
                assert!(
                    (s - ws).abs() <= 4.0 * f64::EPSILON && (c - wc).abs() <= 4.0 * f64::EPSILON,
                    "q0 {q0}, δ {d}: ({s}, {c}) vs ({ws}, {wc})"
                );
            }
        }
    }

    #[test]
    fn the_series_is_used_up_to_and_including_its_bound_and_sin_cos_beyond() {
        // |δ| = SIN_COS_NEAR exactly (δ = q − q0 recomputed as the function does): the
        // series; the next f64 beyond: `q.sin_cos()`. Not vacuous: at some of these points
        // the series and `q.sin_cos()` differ in their last bits.
        let mut at_bound = 0;
        let mut differ = 0;
        for i in 0..4000 {
            let q0 = -3.0 + 6.0 * (i as f64 / 4000.0);
            let (s0, c0) = q0.sin_cos();
            for q in [q0 + SIN_COS_NEAR, q0 - SIN_COS_NEAR] {
                let d = q - q0;
                if d.abs() == SIN_COS_NEAR {
                    at_bound += 1;
                    let series = super::sin_cos_taylor(d, s0, c0);
                    assert_eq!(super::sin_cos_near(q, q0, s0, c0), series, "q0 {q0}, δ {d}");
                    differ += usize::from(series != q.sin_cos());
                }
                let beyond = q0 + (d.abs().next_up()).copysign(d);
                if (beyond - q0).abs() > SIN_COS_NEAR {
                    assert_eq!(
                        super::sin_cos_near(beyond, q0, s0, c0),
                        beyond.sin_cos(),
                        "q0 {q0}"
                    );
                }
            }
        }
        assert!(
            at_bound >= 50 && differ >= 20,
            "{at_bound} points at the bound, {differ} differ"
        );
    }

    use super::*;

    #[test]
    fn sin_cos_l_is_within_an_ulp_of_libm_and_takes_every_quadrant() {
        use crate::lane::Lanes;
        let ulp = |v: f64| (f64::from_bits(v.abs().to_bits() + 1) - v.abs()).max(f64::MIN_POSITIVE);
        let mut worst = 0.0f64;
        let (mut points, mut exact) = (0usize, 0usize);
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for i in 0..200_000 {
            // deterministic points: 8 rad either side, plus the multiples of π/4 and their
            // neighbours, where quadrants and the reduction's cancellation change
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let q = if i % 4 == 0 {
                let k = (i / 4) as f64 % 41.0 - 20.0;
                let b = k * core::f64::consts::FRAC_PI_4;
                f64::from_bits(b.to_bits().wrapping_add(x % 5).wrapping_sub(2))
            } else {
                (x >> 11) as f64 / (1u64 << 53) as f64 * 16.0 - 8.0
            };
            if !q.is_finite() {
                continue; // 0's neighbour below, as bits
            }
            let (s, c) = sin_cos_l(q);
            let (ws, wc) = q.sin_cos();
            let e = ((s - ws).abs() / ulp(ws)).max((c - wc).abs() / ulp(wc));
            worst = worst.max(e);
            points += 1;
            exact += usize::from(s == ws && c == wc);
            assert!(
                e <= 1.0,
                "q = {q:e}: ({s:e}, {c:e}) against libm ({ws:e}, {wc:e})"
            );
        }
        assert!(
            worst > 0.0,
            "differs from libm somewhere (else the test shows nothing)"
        );
        eprintln!("sin_cos_l: {exact} of {points} points equal to libm's bits, worst {worst} ulp");
        // exact points and non-finite input
        assert_eq!(sin_cos_l(0.0), (0.0, 1.0));
        assert!(sin_cos_l(f64::NAN).0.is_nan() && sin_cos_l(f64::INFINITY).1.is_nan());
        // the batch's lanes compute the scalar bits
        let q = Lanes([-7.5, -3.0, -1.6, -0.7, 0.3, 1.7, 3.2, 6.0]);
        let (s, c) = sin_cos_l(q);
        for i in 0..8 {
            assert_eq!((s.0[i].to_bits(), c.0[i].to_bits()), {
                let (a, b) = sin_cos_l(q.0[i]);
                (a.to_bits(), b.to_bits())
            });
        }
    }
    use crate::params::PlantParams;
    use crate::rk4::rk4_step;

    fn arm() -> (ArmParams, Arm) {
        let p = PlantParams::default().arm;
        (p, Arm::new(&p))
    }

    #[test]
    fn inertia_is_symmetric_positive_definite_over_the_whole_range() {
        let (_, arm) = arm();
        for i in 0..=470 {
            let th2 = i as f64 * 0.01;
            let (j11, j12, j22) = arm.inertia(th2);
            // 2×2 symmetric by construction (J21 is J12); positive definite ⇔ leading minors > 0
            assert!(j11 > 0.0 && j22 > 0.0);
            assert!(j11 * j22 - j12 * j12 > 0.0, "θ2 = {th2}");
        }
    }

    /// Kinetic energy from first principles: the links' centre-of-mass velocities in the plane.
    fn kinetic_energy_from_kinematics(p: &ArmParams, q: [f64; 2], w: [f64; 2]) -> f64 {
        let phi2 = q[0] + (q[1] - p.theta2_offset);
        let w2abs = w[0] + w[1];
        // centre of mass of link 1 and link 2, velocity by differentiation of the positions
        let v1 = [-p.lc1 * q[0].sin() * w[0], p.lc1 * q[0].cos() * w[0]];
        let v2 = [
            -p.l1 * q[0].sin() * w[0] - p.lc2 * phi2.sin() * w2abs,
            p.l1 * q[0].cos() * w[0] + p.lc2 * phi2.cos() * w2abs,
        ];
        0.5 * p.m1 * (v1[0] * v1[0] + v1[1] * v1[1])
            + 0.5 * p.i1 * w[0] * w[0]
            + 0.5 * p.m2 * (v2[0] * v2[0] + v2[1] * v2[1])
            + 0.5 * p.i2 * w2abs * w2abs
    }

    #[test]
    fn accelerations_match_a_finite_difference_euler_lagrange_evaluation() {
        // d/dt ∂T/∂q̇ − ∂T/∂q = τ with T from the kinematics, derivatives by central
        // differences: M·q̈ = τ − C where M = ∂²T/∂q̇², C = (∂²T/∂q̇∂q)·q̇ − ∂T/∂q.
        let (p, arm) = arm();
        let e = 1e-4;
        for (q, w, tau) in [
            ([1.0, 0.7], [0.8, -1.3], [20.0, -5.0]),
            ([2.3, 3.9], [-2.0, 2.5], [-10.0, 15.0]),
            ([0.4, 2.355], [1.0, 1.0], [0.0, 0.0]),
        ] {
            let t = |q: [f64; 2], w: [f64; 2]| kinetic_energy_from_kinematics(&p, q, w);
            let add = |v: [f64; 2], i: usize, d: f64| {
                let mut v = v;
                v[i] += d;
                v
            };
            let dt_dw =
                |q: [f64; 2], w: [f64; 2], i: usize| (t(q, add(w, i, e)) - t(q, add(w, i, -e))) / (2.0 * e);
            let mut m = [[0.0; 2]; 2];
            let mut c = [0.0; 2];
            for i in 0..2 {
                for j in 0..2 {
                    m[i][j] = (dt_dw(q, add(w, j, e), i) - dt_dw(q, add(w, j, -e), i)) / (2.0 * e);
                    c[i] += (dt_dw(add(q, j, e), w, i) - dt_dw(add(q, j, -e), w, i)) / (2.0 * e) * w[j];
                }
                c[i] -= (t(add(q, i, e), w) - t(add(q, i, -e), w)) / (2.0 * e);
            }
            let r = [tau[0] - c[0], tau[1] - c[1]];
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            let expect = [
                (m[1][1] * r[0] - m[0][1] * r[1]) / det,
                (-m[1][0] * r[0] + m[0][0] * r[1]) / det,
            ];
            let got = arm.accelerations(&arm.terms(q[1], w[0], w[1]), tau, [false, false]);
            for k in 0..2 {
                assert!(
                    (got[k] - expect[k]).abs() < 1e-5 * (1.0 + expect[k].abs()),
                    "{got:?} vs {expect:?}"
                );
            }
            // and the inertia matrix is the Hessian of T
            let (j11, j12, j22) = arm.inertia(q[1]);
            assert!(
                (j11 - m[0][0]).abs() < 1e-5 && (j12 - m[0][1]).abs() < 1e-5 && (j22 - m[1][1]).abs() < 1e-5
            );
        }
    }

    fn free_flight(arm: &Arm, h: f64, t_end: f64) -> (f64, [f64; 4]) {
        let mut x = [1.0, 2.0, 2.0, -1.5];
        let e0 = arm.kinetic_energy(x[2], [x[1], x[3]]);
        for _ in 0..(t_end / h).round() as usize {
            rk4_step(&mut x, h, |x, d| {
                let a = arm.accelerations(&arm.terms(x[2], x[1], x[3]), [0.0, 0.0], [false, false]);
                *d = [x[1], a[0], x[3], a[1]];
            });
        }
        ((arm.kinetic_energy(x[2], [x[1], x[3]]) - e0) / e0, x)
    }

    #[test]
    fn kinetic_energy_is_conserved_without_friction_or_torque() {
        let (_, arm) = arm();
        let (d1, _) = free_flight(&arm, 1e-3, 5.0);
        let (d2, _) = free_flight(&arm, 5e-4, 5.0);
        // RK4: energy drift is of the truncation order; halving h divides it by ~16
        assert!(d1.abs() < 1e-8, "drift {d1}");
        assert!(d1.abs() / d2.abs() > 10.0, "{d1} / {d2}");
    }

    #[test]
    fn the_free_joint_keeps_its_generalised_momentum_when_the_other_stops() {
        let (_, arm) = arm();
        let th2 = 1.7;
        let w = [1.5, -0.4];
        let (_, j12, j22) = arm.inertia(th2);
        let after = arm.impact(th2, w, [true, false], [true, false]);
        assert_eq!(after[0], 0.0);
        // generalised momentum of joint 2: p2 = J21·ω1 + J22·ω2
        assert!((j12 * w[0] + j22 * w[1] - j22 * after[1]).abs() < 1e-12);
        let (j11, j12, _) = arm.inertia(th2);
        let after = arm.impact(th2, w, [false, true], [false, true]);
        assert!((j11 * w[0] + j12 * w[1] - j11 * after[0]).abs() < 1e-12 && after[1] == 0.0);
        assert_eq!(arm.impact(th2, w, [true, false], [true, true]), [0.0, 0.0]);
    }

    #[test]
    fn kinetic_energy_is_that_of_the_links_moving_in_the_plane() {
        let (p, arm) = arm();
        for (q, w) in [
            ([0.3, 0.5], [1.2, -0.7]),
            ([2.0, 4.0], [-0.4, 2.2]),
            ([1.0, 2.355], [0.0, 1.5]),
        ] {
            let expect = kinetic_energy_from_kinematics(&p, q, w);
            let got = arm.kinetic_energy(q[1], w);
            assert!((got - expect).abs() < 1e-12 * expect, "{got} vs {expect}");
        }
    }

    #[test]
    fn constraint_forces_with_joint2_or_both_held_balance_their_rows() {
        let (_, arm) = arm();
        let t = arm.terms(0.9, 1.1, 0.0);
        let tau = [-4.0, 6.0];
        // joint 2 held: θ1'' = (τ1 − h1)/J11 and f2 = τ2 − h2 − J21·θ1''
        let a = arm.accelerations(&t, tau, [false, true]);
        let f = arm.constraint_forces(&t, tau, [false, true]);
        assert_eq!(a[1], 0.0);
        assert!((t.j11 * a[0] + t.h1 - tau[0]).abs() < 1e-12);
        assert!((t.j12 * a[0] + t.h2 - (tau[1] - f[1])).abs() < 1e-12);
        assert!((f[1] - (tau[1] - t.h2 - t.j12 * a[0])).abs() < 1e-12 && f[0] == 0.0);
        // both held: no motion, each stop carries τ − h
        let t = arm.terms(0.9, 0.0, 0.0);
        assert_eq!(arm.accelerations(&t, tau, [true, true]), [0.0, 0.0]);
        let f = arm.constraint_forces(&t, tau, [true, true]);
        assert_eq!(f, [tau[0] - t.h1, tau[1] - t.h2]);
        // free: no constraint force
        assert_eq!(arm.constraint_forces(&t, tau, [false, false]), [0.0, 0.0]);
    }

    #[test]
    fn constraint_force_of_a_held_joint_balances_its_row() {
        let (_, arm) = arm();
        let t = arm.terms(1.2, 0.0, 0.8);
        let tau = [3.0, 2.0];
        let a = arm.accelerations(&t, tau, [true, false]);
        let f = arm.constraint_forces(&t, tau, [true, false]);
        // row 1 of J·q̈ + h = τ − f holds with q̈1 = 0, row 2 holds with no constraint
        assert!((t.j12 * a[1] + t.h1 - (tau[0] - f[0])).abs() < 1e-12);
        assert!((t.j22 * a[1] + t.h2 - tau[1]).abs() < 1e-12);
        assert_eq!(f[1], 0.0);
    }
}
