//! Lane types: the arithmetic of one derivative evaluation is written once, generic over
//! [`Lane`], and runs on one plant (`f64`) or on `N` plants side by side ([`Lanes<N>`],
//! used by [`crate::PlantBatch`]).
//!
//! Every operation of `Lanes<N>` is the `f64` operation applied lane by lane, in the same
//! order, so each lane of a batch computes bit for bit what the scalar plant computes (Rust
//! never fuses a multiply and an add on its own). The loops over lanes are fixed-length and
//! branch-free, which the compiler turns into packed SIMD instructions (`sqrtpd`, `divpd`,
//! `mulpd`…); decisions that differ per lane (end-stop modes, limits, stuck spools) go
//! through [`Lane::pick`] (both branches
//! computed only when lanes disagree).

use crate::arm::{SIN_COS_NEAR, sin_cos_near, sin_cos_taylor};
use crate::spool;
use core::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Sub};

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
    /// A batch of 8 lanes or more, whose code takes the forms that suit AVX-512: the
    /// derivative writes its arrays out element by element ([`crate::kernel`]'s
    /// `chamber_rates_wide`), the compares run per lane (`pairwise`) and the RK4 sums are
    /// kept from vectorising across the states (`rk4.rs`, `no_gather`); narrower lane
    /// types keep the forms the compiler packs best for them. Speed only: the bits are
    /// the same either way.
    const WIDE: bool = false;
    /// One boolean per lane.
    type Mask: Copy + core::fmt::Debug + PartialEq;
    /// One comparison result per lane ([`Lane::lt`], [`Lane::le`]), combined with `&` and
    /// `|` and used by [`Lane::select`]: the branch-free form of a per-lane `if`, which
    /// the compiler packs into compare, and and blend instructions.
    type Bits: Copy + BitAnd<Output = Self::Bits> + BitOr<Output = Self::Bits>;
    /// `self < o` per lane (false where either is NaN).
    fn lt(self, o: Self) -> Self::Bits;
    /// `self <= o` per lane (false where either is NaN).
    fn le(self, o: Self) -> Self::Bits;
    /// Per lane, `a` where `m` is set and `b` elsewhere.
    fn select(m: Self::Bits, a: Self, b: Self) -> Self;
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
    /// [`spool::acceleration`] of the three valves, `c = [ωn², 2ζωn, Lv, La]`.
    #[inline(always)]
    fn spool_accelerations(c: [Self; 4], u: [Self; 3], xs: [Self; 3], vs: [Self; 3]) -> [Self; 3] {
        let [wn2, tzw, lv, la] = c;
        // written out, not `array::from_fn`: its wrapper closure is not always inlined, and
        // a call out of `PlantBatch::step_avx2` runs in baseline SSE2
        [
            spool::acceleration(wn2, tzw, lv, la, u[0], xs[0], vs[0]),
            spool::acceleration(wn2, tzw, lv, la, u[1], xs[1], vs[1]),
            spool::acceleration(wn2, tzw, lv, la, u[2], xs[2], vs[2]),
        ]
    }
}

impl Lane for f64 {
    type Mask = bool;
    type Bits = bool;
    #[inline(always)]
    fn lt(self, o: f64) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: f64) -> bool {
        self <= o
    }
    #[inline(always)]
    fn select(m: bool, a: f64, b: f64) -> f64 {
        if m { a } else { b }
    }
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
    /// The three valves side by side in one [`Lanes<4>`] (the last lane repeats the third):
    /// the branch-free limit rule of one spool is some twenty compares, ands and selects,
    /// which then serve all three. Per valve the same operations as one `f64` call.
    #[inline(always)]
    fn spool_accelerations(c: [f64; 4], u: [f64; 3], xs: [f64; 3], vs: [f64; 3]) -> [f64; 3] {
        let l = |v: [f64; 3]| Lanes([v[0], v[1], v[2], v[2]]);
        let [wn2, tzw, lv, la] = c.map(Lanes::<4>::splat);
        let a = spool::acceleration(wn2, tzw, lv, la, l(u), l(xs), l(vs)).0;
        [a[0], a[1], a[2]]
    }
}

/// `v.clamp(lo, hi)` in lane form, written out as `f64::clamp` is: below `lo` → `lo`, then
/// above `hi` → `hi` (the same value for `lo ≤ hi`; NaN stays NaN).
#[inline(always)]
pub(crate) fn clamp_l<T: Lane>(v: T, lo: T, hi: T) -> T {
    let v = T::select(v.lt(lo), lo, v);
    T::select(hi.lt(v), hi, v)
}

/// Whether every lane of `m`, and whether any, is set: one pass without early exits, which
/// the compiler packs, where `iter().all()` and `any()` test the lanes one by one (in
/// AVX-512 code, mask bit by mask bit: a 16-lane derivative evaluation was 12 % longer).
#[inline(always)]
fn all_any<const N: usize>(m: &[bool; N]) -> (bool, bool) {
    let (mut all, mut any) = (true, false);
    for &v in m {
        all &= v;
        any |= v;
    }
    (all, any)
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

/// One comparison result per lane of a [`Lanes<N>`] ([`Lane::Bits`]): per lane the bits
/// of an `f64`, all ones for true and zero for false, as the packed compare instructions
/// leave them, so that `&`, `|` and [`Lane::select`] stay in SIMD registers. Never used
/// as numbers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneBits<const N: usize>(pub [f64; N]);

impl<const N: usize> BitAnd for LaneBits<N> {
    type Output = LaneBits<N>;
    #[inline(always)]
    fn bitand(self, o: LaneBits<N>) -> LaneBits<N> {
        LaneBits(pairwise(self.0, o.0, |a, b| a & b, pair::and))
    }
}

impl<const N: usize> BitOr for LaneBits<N> {
    type Output = LaneBits<N>;
    #[inline(always)]
    fn bitor(self, o: LaneBits<N>) -> LaneBits<N> {
        LaneBits(pairwise(self.0, o.0, |a, b| a | b, pair::or))
    }
}

/// `f` on each pair of lanes of `a` and `b` (on x86-64 one packed SSE2 instruction: SSE2
/// is part of every x86-64), `g` on the bits of a last odd lane. Inside the long
/// derivative the compiler packs plain per-lane compares and selects only now and then,
/// so the batch's branch-free rules (spool limits, cavitation floor) say it explicitly.
/// From 8 lanes ([`Lane::WIDE`]) `g` runs on every lane instead: the compiler packs that
/// into full-width compares in the AVX-512 kernels, where 128-bit pairs would have to be
/// split out of and inserted back into 512-bit registers (8 lanes: 231 → 214 ns per
/// plant-step, 16 lanes: 171 → 138).
#[inline(always)]
fn pairwise<const N: usize>(
    a: [f64; N],
    b: [f64; N],
    g: impl Fn(u64, u64) -> u64,
    f: impl Fn([f64; 2], [f64; 2]) -> [f64; 2],
) -> [f64; N] {
    let mut r = [0.0; N];
    if <Lanes<N> as Lane>::WIDE {
        for i in 0..N {
            r[i] = f64::from_bits(g(a[i].to_bits(), b[i].to_bits()));
        }
        return r;
    }
    let mut i = 0;
    while i + 2 <= N {
        [r[i], r[i + 1]] = f([a[i], a[i + 1]], [b[i], b[i + 1]]);
        i += 2;
    }
    while i < N {
        r[i] = f64::from_bits(g(a[i].to_bits(), b[i].to_bits()));
        i += 1;
    }
    r
}

/// Operations on two lanes (masks: the bits of an `f64`, all ones or zero): SSE2
/// instructions on x86-64, [`portable`]'s elsewhere.
mod pair {
    #[cfg(not(target_arch = "x86_64"))]
    pub(super) use super::portable::{and, andnot, le, lt, or};

    #[cfg(target_arch = "x86_64")]
    pub(super) use sse2::{and, andnot, le, lt, or};

    #[cfg(target_arch = "x86_64")]
    mod sse2 {
        use std::arch::x86_64::{
            __m128d, _mm_and_pd, _mm_andnot_pd, _mm_cmple_pd, _mm_cmplt_pd, _mm_loadu_pd, _mm_or_pd,
            _mm_storeu_pd,
        };

        #[inline(always)]
        fn op(a: [f64; 2], b: [f64; 2], f: impl Fn(__m128d, __m128d) -> __m128d) -> [f64; 2] {
            let mut r = [0.0; 2];
            // SAFETY: SSE2 is part of every x86-64; the pointers address two f64 each.
            unsafe {
                _mm_storeu_pd(
                    r.as_mut_ptr(),
                    f(_mm_loadu_pd(a.as_ptr()), _mm_loadu_pd(b.as_ptr())),
                )
            };
            r
        }
        macro_rules! packed {
            ($($name:ident => $intrinsic:ident),*) => {$(
                #[inline(always)]
                pub fn $name(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
                    // SAFETY: SSE2 is part of every x86-64.
                    op(a, b, |a, b| unsafe { $intrinsic(a, b) })
                }
            )*};
        }
        packed!(and => _mm_and_pd, or => _mm_or_pd, andnot => _mm_andnot_pd, lt => _mm_cmplt_pd, le => _mm_cmple_pd);
    }
}

/// The two-lane operations of [`pair`] in plain Rust (used off x86-64; compiled and
/// tested everywhere).
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
mod portable {
    use super::bits;

    #[inline(always)]
    fn op(a: [f64; 2], b: [f64; 2], f: impl Fn(u64, u64) -> u64) -> [f64; 2] {
        [0, 1].map(|i| f64::from_bits(f(a[i].to_bits(), b[i].to_bits())))
    }
    #[inline(always)]
    pub fn and(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        op(a, b, |a, b| a & b)
    }
    #[inline(always)]
    pub fn or(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        op(a, b, |a, b| a | b)
    }
    /// `!a & b`.
    #[inline(always)]
    pub fn andnot(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        op(a, b, |a, b| !a & b)
    }
    #[inline(always)]
    pub fn lt(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [0, 1].map(|i| f64::from_bits(bits(a[i] < b[i])))
    }
    #[inline(always)]
    pub fn le(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [0, 1].map(|i| f64::from_bits(bits(a[i] <= b[i])))
    }
}

/// All ones for true, zero for false.
#[inline(always)]
fn bits(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

impl<const N: usize> Lane for Lanes<N> {
    const WIDE: bool = N >= 8;
    type Mask = [bool; N];
    type Bits = LaneBits<N>;
    #[inline(always)]
    fn lt(self, o: Self) -> LaneBits<N> {
        LaneBits(pairwise(
            self.0,
            o.0,
            |a, b| bits(f64::from_bits(a) < f64::from_bits(b)),
            pair::lt,
        ))
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneBits<N> {
        LaneBits(pairwise(
            self.0,
            o.0,
            |a, b| bits(f64::from_bits(a) <= f64::from_bits(b)),
            pair::le,
        ))
    }
    #[inline(always)]
    fn select(m: LaneBits<N>, a: Self, b: Self) -> Self {
        // (m & a) | (!m & b), two lanes per instruction
        let ma = pairwise(m.0, a.0, |m, a| m & a, pair::and);
        let nb = pairwise(m.0, b.0, |m, b| !m & b, pair::andnot);
        Lanes(pairwise(ma, nb, |a, b| a | b, pair::or))
    }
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
    /// Written out: as a loop over the six, the compiler vectorises the AVX-512 kernel
    /// across the six arrays with 64 `vgatherdpd` (slow on AMD cores), not along each.
    #[inline(always)]
    fn sqrt6(v: &mut [Self; 6]) {
        let [a, b, c, d, e, f] = *v;
        *v = [a.sqrt(), b.sqrt(), c.sqrt(), d.sqrt(), e.sqrt(), f.sqrt()];
    }
    #[inline(always)]
    fn pick<const K: usize>(
        m: [bool; N],
        a: impl FnOnce() -> [Self; K],
        b: impl FnOnce() -> [Self; K],
    ) -> [Self; K] {
        let (all, any) = all_any(&m);
        if all {
            a()
        } else if !any {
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
        all_any(&m).0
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
    fn wide_lanes_start_at_eight() {
        // the batch widths that take the written-out derivative and per-lane compares
        // (the choice changes the code's speed, never its bits: tests/batch.rs)
        let wide = [
            <f64 as Lane>::WIDE,
            Lanes::<4>::WIDE,
            Lanes::<7>::WIDE,
            Lanes::<8>::WIDE,
            Lanes::<16>::WIDE,
        ];
        assert_eq!(wide, [false, false, false, true, true]);
    }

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
    fn compares_and_selects_give_per_lane_what_f64_gives_nan_and_signed_zeros_included() {
        let v = [
            -2.0,
            -0.0,
            0.0,
            1.0,
            1.0 + f64::EPSILON,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let pairs: Vec<(f64, f64)> = v.iter().flat_map(|&a| v.iter().map(move |&b| (a, b))).collect();
        // lane widths 1 to 5: packed pairs and the odd last lane
        fn check<const N: usize>(pairs: &[(f64, f64)]) {
            for c in pairs.chunks(N).filter(|c| c.len() == N) {
                let a = Lanes::<N>(core::array::from_fn(|i| c[i].0));
                let b = Lanes::<N>(core::array::from_fn(|i| c[i].1));
                let (lt, le) = (a.lt(b), a.le(b));
                let (and, or) = (lt & le, lt | a.lt(-b));
                let sel = Lanes::select(lt, a, b);
                let sel2 = Lanes::select(or, b, a);
                for i in 0..N {
                    let (x, y) = c[i];
                    let bit = |m: LaneBits<N>| match m.0[i].to_bits() {
                        0 => false,
                        u64::MAX => true,
                        other => panic!("a mask lane is all ones or zero, not {other:#x}"),
                    };
                    assert_eq!(bit(lt), <f64 as Lane>::lt(x, y), "{x} < {y}");
                    assert_eq!(bit(le), <f64 as Lane>::le(x, y), "{x} <= {y}");
                    assert_eq!(bit(and), (x < y) & (x <= y));
                    assert_eq!(bit(or), (x < y) | (x < -y));
                    let want = <f64 as Lane>::select(x < y, x, y);
                    assert_eq!(sel.0[i].to_bits(), want.to_bits(), "select({x} < {y}, {x}, {y})");
                    let want2 = <f64 as Lane>::select((x < y) | (x < -y), y, x);
                    assert_eq!(sel2.0[i].to_bits(), want2.to_bits());
                }
            }
        }
        check::<1>(&pairs);
        check::<2>(&pairs);
        check::<3>(&pairs);
        check::<4>(&pairs);
        check::<5>(&pairs);
    }

    #[test]
    fn the_portable_pair_operations_compute_the_sse2_ones_bits() {
        let v = [
            -2.0,
            -0.0,
            0.0,
            1.0,
            f64::INFINITY,
            f64::NAN,
            f64::from_bits(u64::MAX),
            3.5e-310,
        ];
        for &a0 in &v {
            for &b0 in &v {
                let (a, b) = ([a0, b0], [b0, a0]);
                let ops: [(
                    fn([f64; 2], [f64; 2]) -> [f64; 2],
                    fn([f64; 2], [f64; 2]) -> [f64; 2],
                ); 5] = [
                    (pair::and, portable::and),
                    (pair::or, portable::or),
                    (pair::andnot, portable::andnot),
                    (pair::lt, portable::lt),
                    (pair::le, portable::le),
                ];
                for (k, (p, q)) in ops.iter().enumerate() {
                    assert_eq!(
                        p(a, b).map(f64::to_bits),
                        q(a, b).map(f64::to_bits),
                        "op {k} on {a:?}, {b:?}"
                    );
                }
            }
        }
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
        assert!(Lanes::<2>::all([true, true]) && !Lanes::<2>::all([true, false]));
    }

    #[test]
    fn sin_cos_near_per_lane_is_the_scalar_rule_with_far_lanes_exact() {
        // `sin_cos_near` per lane: within 0.02 rad of `q0` the series (bit for bit the
        // scalar function), farther away `q.sin_cos()` itself, whether all lanes are far,
        // some, or none; the last case near 0, where q + q0 and q / q0 are near too
        let (big, small) = ([0.7, -1.3, 2.1, 0.4], [0.01, -0.01, 0.008, 0.012]);
        for (q0, q) in [
            (big, [1.2, -2.3, 5.1, 0.43]),
            (big, [1.2, -1.299, 2.085, 0.4]),
            (big, [0.701, -1.319, 2.1, 0.412]),
            (small, [0.0001, -0.0001, 0.0001, 0.0002]),
        ] {
            let (s0, c0) = (q0.map(|q: f64| q.sin_cos().0), q0.map(|q: f64| q.sin_cos().1));
            let (s, c) = Lanes::sin_cos_near(Lanes(q), Lanes(q0), Lanes(s0), Lanes(c0));
            for i in 0..4 {
                let dq = q[i] - q0[i];
                let want = sin_cos_near(q[i], q0[i], s0[i], c0[i]);
                assert_eq!(
                    (s.0[i].to_bits(), c.0[i].to_bits()),
                    (want.0.to_bits(), want.1.to_bits()),
                    "lane {i}, d {dq}"
                );
                if dq.abs() > SIN_COS_NEAR {
                    assert_eq!((s.0[i], c.0[i]), q[i].sin_cos(), "lane {i}, d {dq}");
                } else {
                    let (st, ct) = q[i].sin_cos();
                    assert!(
                        (s.0[i] - st).abs() < 1e-15 && (c.0[i] - ct).abs() < 1e-15,
                        "lane {i}, d {dq}"
                    );
                }
            }
        }
    }
}
