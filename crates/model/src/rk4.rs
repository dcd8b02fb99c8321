//! Classic fourth-order Runge–Kutta with a fixed step, on fixed-size state arrays.

use crate::lane::Lane;

/// Advances `x` by one RK4 step of size `h` [s] for `dx/dt = f(x)`.
///
/// `f(x, dx)` writes the derivative of `x` into `dx`. Nothing is allocated: the four stage
/// derivatives live on the stack. The right-hand side must not depend on time explicitly
/// (inputs are held over the step, the way a real-time target holds its ADC samples).
#[inline(always)]
pub fn rk4_step<const N: usize>(x: &mut [f64; N], h: f64, f: impl FnMut(&[f64; N], &mut [f64; N])) {
    rk4_step_l(x, h, f)
}

/// [`rk4_step`] in lane form (one plant or a batch, `crate::lane`): per lane the same
/// operations in the same order.
#[inline(always)]
pub(crate) fn rk4_step_l<T: Lane, const N: usize>(x: &mut [T; N], h: T, f: impl FnMut(&[T; N], &mut [T; N])) {
    let zero = T::splat(0.0);
    rk4_step_in(x, h, f, &mut [[zero; N]; 5])
}

/// [`rk4_step_l`] with its four stage derivatives and the stage state in `scratch` (any
/// values: each is written before it is read), so that a large state (a batch's) is not
/// zeroed on the stack every step.
#[inline(always)]
pub(crate) fn rk4_step_in<T: Lane, const N: usize>(
    x: &mut [T; N],
    h: T,
    mut f: impl FnMut(&[T; N], &mut [T; N]),
    scratch: &mut [[T; N]; 5],
) {
    let [k1, k2, k3, k4, s] = scratch;
    let half = T::splat(0.5) * h;
    f(x, k1);
    for i in 0..N {
        s[i] = x[i] + half * k1[i];
        no_gather::<T>();
    }
    f(s, k2);
    for i in 0..N {
        s[i] = x[i] + half * k2[i];
        no_gather::<T>();
    }
    f(s, k3);
    for i in 0..N {
        s[i] = x[i] + h * k3[i];
        no_gather::<T>();
    }
    f(s, k4);
    let h6 = h / T::splat(6.0);
    let two = T::splat(2.0);
    for i in 0..N {
        x[i] = x[i] + h6 * (k1[i] + two * (k2[i] + k3[i]) + k4[i]);
        no_gather::<T>();
    }
}

/// In a wide batch's loop over the states, keeps the compiler from vectorising the loop
/// across the states (with gathers, slow on AMD cores) instead of along each state's lanes:
/// an empty `asm!` cannot be vectorised, and costs nothing.
#[inline(always)]
pub(crate) fn no_gather<T: Lane>() {
    #[cfg(target_arch = "x86_64")]
    if T::WIDE {
        // SAFETY: an empty asm block with no operands touches nothing.
        unsafe { core::arch::asm!("", options(nomem, nostack, preserves_flags)) }
    }
}

/// The RK4 stability function `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`: one step multiplies
/// the mode `e^{λt}` by `R(hλ)`; the step is stable for that mode when `|R(hλ)| ≤ 1`.
pub fn stability_factor(re: f64, im: f64) -> f64 {
    // Horner in complex arithmetic: ((((z/24 + 1/6) z + 1/2) z + 1) z + 1)
    let (mut ar, mut ai) = (1.0 / 24.0, 0.0);
    for c in [1.0 / 6.0, 0.5, 1.0, 1.0] {
        let (nr, ni) = (ar * re - ai * im + c, ar * im + ai * re);
        ar = nr;
        ai = ni;
    }
    (ar * ar + ai * ai).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_exponential_with_fourth_order_error() {
        // x' = −x, exact e^{−t}; the global error at t = 1 scales as h⁴.
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = [1.0];
            for _ in 0..n {
                rk4_step(&mut x, h, |x, d| d[0] = -x[0]);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(10) / err(20);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    #[test]
    fn stability_boundary_is_where_the_textbook_puts_it() {
        // real axis: −2.785; imaginary axis: 2√2
        assert!(stability_factor(-2.78, 0.0) < 1.0 && stability_factor(-2.79, 0.0) > 1.0);
        assert!(stability_factor(0.0, 2.82) <= 1.0 && stability_factor(0.0, 2.84) > 1.0);
        assert!((stability_factor(0.0, 0.0) - 1.0).abs() < 1e-15);
    }
}
