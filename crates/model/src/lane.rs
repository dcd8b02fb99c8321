//! Lane types: the arithmetic of one derivative evaluation is written once, generic over
//! [`Lane`], and runs on one plant (`f64`) or on `N` plants side by side ([`Lanes<N>`],
//! used by [`crate::PlantBatch`]).
//!
//! Every operation of `Lanes<N>` is the `f64` operation applied lane by lane, in the same
//! order, so each lane of a batch computes bit for bit what the scalar plant computes (Rust
//! never fuses a multiply and an add on its own). The loops over lanes are fixed-length and
//! branch-free, which the compiler turns into packed SIMD instructions (`sqrtpd`, `divpd`,
//! `mulpd`…); decisions that differ per lane (end-stop modes, limits, stuck spools) go
//! through [`Lane::lanewise`] (a scalar function per lane) or [`Lane::pick`] (both branches
//! computed only when lanes disagree).

use crate::arm::{SIN_COS_NEAR, sin_cos_near, sin_cos_taylor};
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A number, or `N` numbers of `N` independent plants.
pub(crate) trait Lane:
    Copy
    + core::fmt::Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// One boolean per lane.
    type Mask: Copy + core::fmt::Debug + PartialEq;
    /// The same value in every lane.
    fn splat(v: f64) -> Self;
    /// Square root per lane.
    fn sqrt(self) -> Self;
    /// Per lane, the first guess of `s^(−1/4)` from the bits of `s`
    /// ([`crate::valve::inv_fourth_root`]).
    fn inv_fourth_root_guess(self) -> Self;
    /// Square roots of six values (the pseudo-sections' roots).
    #[inline(always)]
    fn sqrt6(v: &mut [Self; 6]) {
        for x in v.iter_mut() {
            *x = x.sqrt();
        }
    }
    /// `f` applied to each lane's values: `K` inputs, `M` outputs.
    fn lanewise<const K: usize, const M: usize>(
        args: [Self; K],
        f: impl Fn([f64; K]) -> [f64; M],
    ) -> [Self; M];
    /// Per lane, `a()` where the mask is set and `b()` elsewhere; a branch not taken by
    /// any lane is not evaluated.
    fn pick<const K: usize>(
        m: Self::Mask,
        a: impl FnOnce() -> [Self; K],
        b: impl FnOnce() -> [Self; K],
    ) -> [Self; K];
    /// True when the mask is set in every lane.
    fn all(m: Self::Mask) -> bool;
    /// [`sin_cos_near`] per lane.
    fn sin_cos_near(q: Self, q0: Self, s0: Self, c0: Self) -> (Self, Self);
}

impl Lane for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn inv_fourth_root_guess(self) -> f64 {
        inv_fourth_root_guess(self)
    }
    #[inline(always)]
    fn sqrt6(v: &mut [f64; 6]) {
        sqrt_pairs(v)
    }
    #[inline(always)]
    fn lanewise<const K: usize, const M: usize>(
        args: [f64; K],
        f: impl Fn([f64; K]) -> [f64; M],
    ) -> [f64; M] {
        f(args)
    }
    #[inline(always)]
    fn pick<const K: usize>(m: bool, a: impl FnOnce() -> [f64; K], b: impl FnOnce() -> [f64; K]) -> [f64; K] {
        if m { a() } else { b() }
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn sin_cos_near(q: f64, q0: f64, s0: f64, c0: f64) -> (f64, f64) {
        sin_cos_near(q, q0, s0, c0)
    }
}

/// `M − bits(s)/4` as an `f64`: within 3.2 % of `s^(−1/4)` for positive normal `s`.
#[inline(always)]
fn inv_fourth_root_guess(s: f64) -> f64 {
    const M: u64 = 0x4feb_0bfb_15b5_7400;
    f64::from_bits(M.wrapping_sub(s.to_bits() >> 2))
}

/// Square roots of six values, two per instruction. The divide/square-root unit is what
/// bounds the step; the compiler packs the orifice roots by itself but not these, so they
/// are packed by hand (SSE2 is part of every x86-64; `sqrtpd` rounds exactly as `sqrtsd`).
#[inline(always)]
fn sqrt_pairs(v: &mut [f64; 6]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_loadu_pd, _mm_sqrt_pd, _mm_storeu_pd};
        for pair in v.chunks_exact_mut(2) {
            // SAFETY: SSE2 is always present on x86_64; the pointers address two f64 each.
            unsafe { _mm_storeu_pd(pair.as_mut_ptr(), _mm_sqrt_pd(_mm_loadu_pd(pair.as_ptr()))) }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    for x in v.iter_mut() {
        *x = x.sqrt();
    }
}

/// `N` values, one per plant of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub(crate) struct Lanes<const N: usize>(pub [f64; N]);

macro_rules! lanes_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for Lanes<N> {
            type Output = Lanes<N>;
            #[inline(always)]
            fn $f(self, o: Lanes<N>) -> Lanes<N> {
                let mut r = self.0;
                for i in 0..N {
                    r[i] = r[i] $op o.0[i];
                }
                Lanes(r)
            }
        }
    };
}
lanes_op!(Add, add, +);
lanes_op!(Sub, sub, -);
lanes_op!(Mul, mul, *);
lanes_op!(Div, div, /);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Lanes<N>;
    #[inline(always)]
    fn neg(self) -> Lanes<N> {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = -*v;
        }
        Lanes(r)
    }
}

impl<const N: usize> Lane for Lanes<N> {
    type Mask = [bool; N];
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; N])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = v.sqrt();
        }
        Lanes(r)
    }
    #[inline(always)]
    fn inv_fourth_root_guess(self) -> Self {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = inv_fourth_root_guess(*v);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn lanewise<const K: usize, const M: usize>(
        args: [Self; K],
        f: impl Fn([f64; K]) -> [f64; M],
    ) -> [Self; M] {
        let mut out = [Lanes([0.0; N]); M];
        for i in 0..N {
            let r = f(core::array::from_fn(
                #[inline(always)]
                |k| args[k].0[i],
            ));
            for m in 0..M {
                out[m].0[i] = r[m];
            }
        }
        out
    }
    #[inline(always)]
    fn pick<const K: usize>(
        m: [bool; N],
        a: impl FnOnce() -> [Self; K],
        b: impl FnOnce() -> [Self; K],
    ) -> [Self; K] {
        if m.iter().all(|&v| v) {
            a()
        } else if !m.iter().any(|&v| v) {
            b()
        } else {
            let (a, mut r) = (a(), b());
            for k in 0..K {
                for i in 0..N {
                    if m[i] {
                        r[k].0[i] = a[k].0[i];
                    }
                }
            }
            r
        }
    }
    #[inline(always)]
    fn all(m: [bool; N]) -> bool {
        m.iter().all(|&v| v)
    }
    /// The series in every lane (packed), then `sin_cos` for the lanes too far from `q0`
    /// (none, in a step: θ2 moves by `|ω2|·h`): per lane what [`sin_cos_near`] gives.
    #[inline(always)]
    fn sin_cos_near(q: Self, q0: Self, s0: Self, c0: Self) -> (Self, Self) {
        let (mut s, mut c, mut far) = ([0.0; N], [0.0; N], false);
        for i in 0..N {
            let d = q.0[i] - q0.0[i];
            (s[i], c[i]) = sin_cos_taylor(d, s0.0[i], c0.0[i]);
            far |= d.abs() > SIN_COS_NEAR;
        }
        if far {
            for i in 0..N {
                (s[i], c[i]) = sin_cos_near(q.0[i], q0.0[i], s0.0[i], c0.0[i]);
            }
        }
        (Lanes(s), Lanes(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_compute_what_f64_computes_in_each_lane() {
        let a = Lanes([1.5, -2.0, 3.25, 1e-300]);
        let b = Lanes([0.1, 7.0, -0.3, 3.0]);
        for (i, (&x, &y)) in a.0.iter().zip(&b.0).enumerate() {
            assert_eq!((a + b).0[i], x + y);
            assert_eq!((a - b).0[i], x - y);
            assert_eq!((a * b).0[i], x * y);
            assert_eq!((a / b).0[i], x / y);
            assert_eq!((-a).0[i], -x);
            assert_eq!(b.sqrt().0[i].to_bits(), y.sqrt().to_bits());
        }
        let mut six = [2.0, 3.0, 5.0, 7.0, 11.0, 13.0];
        let want = six.map(f64::sqrt);
        <f64 as Lane>::sqrt6(&mut six);
        assert_eq!(six, want);
    }

    #[test]
    fn pick_takes_each_lanes_branch_and_skips_a_branch_no_lane_takes() {
        let r = Lanes::<3>::pick([true, false, true], || [Lanes([1.0; 3])], || [Lanes([2.0; 3])]);
        assert_eq!(r[0].0, [1.0, 2.0, 1.0]);
        let r = Lanes::<3>::pick([false; 3], || panic!("not taken"), || [Lanes([2.0; 3])]);
        assert_eq!(r[0].0, [2.0; 3]);
        let r = Lanes::<3>::pick([true; 3], || [Lanes([1.0; 3])], || panic!("not taken"));
        assert_eq!(r[0].0, [1.0; 3]);
        assert_eq!(f64::pick(true, || [1.0], || [2.0]), [1.0]);
        let w = Lanes::<2>::lanewise([Lanes([1.0, 4.0]), Lanes([2.0, 3.0])], |[a, b]| [a.max(b), a - b]);
        assert_eq!((w[0].0, w[1].0), ([2.0, 4.0], [-1.0, 1.0]));
        assert!(Lanes::<2>::all([true, true]) && !Lanes::<2>::all([true, false]));
    }
}
