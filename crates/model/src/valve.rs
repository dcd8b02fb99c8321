//! The servo-solenoid proportional valve: four matched orifices with pseudo-sections
//! `Ap(x)`, `An(x)` and regularised turbulent flow (MODEL.md section 2).

use crate::lane::Lane;

/// Pseudo-section coefficients k1..k5 of `Ap(x) = k1·x + k2 + sqrt(k3·x² + k4·x + k5)`
/// (units m³ s⁻¹ Pa^-½ and its powers: k1, k2 in m³ s⁻¹ Pa^-½; k3, k4, k5 in their squares).
///
/// `Ap` is the pseudo-section of orifices supply→A and B→tank; `An(x) = Ap(−x)` that of
/// supply→B and A→tank. A pseudo-section is an orifice's flow per square root of its
/// pressure drop: it folds the discharge coefficient and fluid density into the area.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PseudoSections {
    /// Linear coefficient [m³ s⁻¹ Pa^-½].
    pub k1: f64,
    /// Constant coefficient [m³ s⁻¹ Pa^-½].
    pub k2: f64,
    /// Quadratic coefficient under the root [m⁶ s⁻² Pa⁻¹].
    pub k3: f64,
    /// Linear coefficient under the root [m⁶ s⁻² Pa⁻¹].
    pub k4: f64,
    /// Constant under the root [m⁶ s⁻² Pa⁻¹].
    pub k5: f64,
}

impl PseudoSections {
    /// `Ap(x)` [m³ s⁻¹ Pa^-½], pseudo-section of orifices supply→A and B→tank at spool
    /// position `x` (normalised, −1..1).
    #[inline(always)]
    pub fn ap(&self, x: f64) -> f64 {
        self.k1 * x + self.k2 + (self.k3 * x * x + self.k4 * x + self.k5).sqrt()
    }

    /// `An(x) = Ap(−x)` [m³ s⁻¹ Pa^-½], pseudo-section of orifices supply→B and A→tank.
    #[inline(always)]
    pub fn an(&self, x: f64) -> f64 {
        self.ap(-x)
    }

    /// `dAp/dx` [m³ s⁻¹ Pa^-½].
    pub fn ap_slope(&self, x: f64) -> f64 {
        let r = (self.k3 * x * x + self.k4 * x + self.k5).sqrt();
        self.k1 + (2.0 * self.k3 * x + self.k4) / (2.0 * r)
    }

    /// Checks the conditions every valve must meet on the spool range [−1, 1]: the root's
    /// argument stays positive (`k4² < 4·k3·k5`, `k3, k5 > 0`) and `Ap(x) > 0`.
    /// Returns the first condition that fails, as a sentence.
    pub fn check(&self) -> Result<(), String> {
        let k = [self.k1, self.k2, self.k3, self.k4, self.k5];
        if let Some(i) = k.iter().position(|v| !v.is_finite()) {
            return Err(format!("k{} = {} is not a finite number", i + 1, k[i]));
        }
        if self.k3 <= 0.0 || self.k5 <= 0.0 {
            return Err(format!(
                "k3 = {:e} and k5 = {:e} must both be > 0 so that the root is real for every spool position",
                self.k3, self.k5
            ));
        }
        if self.k4 * self.k4 >= 4.0 * self.k3 * self.k5 {
            return Err(format!(
                "k4² = {:e} must be < 4·k3·k5 = {:e} so that the root's argument is positive for every spool position",
                self.k4 * self.k4,
                4.0 * self.k3 * self.k5
            ));
        }
        // Ap is convex (a line plus the root of a positive quadratic), so its minimum on
        // [−1, 1] is at an end or at the single stationary point; sample densely to be safe.
        let n = 2000;
        for i in 0..=n {
            let x = -1.0 + 2.0 * i as f64 / n as f64;
            let a = self.ap(x);
            if a.is_nan() || a <= 0.0 {
                return Err(format!(
                    "Ap({x:.4}) = {a:e} must be > 0 on the whole spool range [-1, 1]"
                ));
            }
        }
        Ok(())
    }
}

/// The regularised signed square root `f(Δp) = Δp / (Δp² + Δp_tr²)^(1/4)` [Pa^½].
///
/// Equals `sign(Δp)·sqrt(|Δp|)` for `|Δp| ≫ Δp_tr` and has the finite slope
/// `Δp_tr^(-1/2)` at 0 (the plain root would make the ODE infinitely stiff there).
#[inline(always)]
pub fn orifice_root(dp: f64, dp_tr2: f64) -> f64 {
    orifice_root_l(dp, dp_tr2)
}

/// [`orifice_root`] in lane form (one plant or a batch, `crate::lane`): `Δp·s^(−1/4)`
/// with `s = Δp² + Δp_tr²` and `s^(−1/4)` from [`inv_fourth_root`].
#[inline(always)]
pub(crate) fn orifice_root_l<T: Lane>(dp: T, dp_tr2: T) -> T {
    dp * inv_fourth_root(dp * dp + dp_tr2)
}

/// `s^(−1/4)` for a positive `s` in the normal range of `f64`, within about one unit in
/// the last place (as `1/√√s`, which rounds three times), from multiplications and
/// additions alone: the twelve orifices of a derivative evaluation would otherwise take 24
/// square roots and 12 divisions, and the divide/square-root unit is what bounds the
/// step (issue 14 item 5).
///
/// The first guess reads `s`'s bits: `M − bits(s)/4` halves the exponent twice and
/// interpolates the mantissa linearly, within 3.2 % of `s^(−1/4)` for `M = 0x4feb0bfb15b57400`
/// (the constant that minimises that error). Two corrections of fourth order follow: with
/// `r = 1 − s·y⁴`, `s^(−1/4) = y·(1 − r)^(−1/4) = y·(1 + r/4 + 5r²/32 + 15r³/128 + …)`, so
/// truncating after `r³` leaves `0.095·r⁴`; from |r| ≤ 0.13 the first gives 2.3·10⁻⁵ and the
/// second 6·10⁻¹⁸, below rounding. Each correction adds `(y·r)/4 + (y·r²)·(5/32 + 15r/128)`
/// to `y`: the terms start side by side (a shorter chain than Horner's `y + y·p`) and meet
/// `y` in one last rounding. `s = 0`, `+∞` and NaN give a non-finite value (so
/// [`orifice_root`]`(0, 0)` is NaN, as `0/0` was).
#[inline(always)]
pub(crate) fn inv_fourth_root<T: Lane>(s: T) -> T {
    let mut y = s.inv_fourth_root_guess();
    for _ in 0..2 {
        let y2 = y * y;
        let r = T::splat(1.0) - s * (y2 * y2);
        // y·(1 + r/4 + 5r²/32 + 15r³/128) = y + ((y·r)/4 + (y·r·r)·(5/32 + (15/128)·r))
        let yr = y * r;
        let b = (yr * r) * (T::splat(5.0 / 32.0) + T::splat(15.0 / 128.0) * r);
        y = y + (T::splat(0.25) * yr + b);
    }
    y
}

/// Slope `df/dΔp` of [`orifice_root`] [Pa^-½].
pub fn orifice_root_slope(dp: f64, dp_tr2: f64) -> f64 {
    let s = dp * dp + dp_tr2;
    // d/dΔp [Δp·s^(-1/4)] = s^(-1/4) − Δp²/2·s^(-5/4)
    s.powf(-0.25) - 0.5 * dp * dp * s.powf(-1.25)
}

/// Flows through one valve [m³/s] for given port pressures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveFlows {
    /// Flow into chamber A: `q_s1 − q_1t`.
    pub qa: f64,
    /// Flow into chamber B: `q_s2 − q_2t`.
    pub qb: f64,
    /// Flow drawn from the supply: `q_s1 + q_s2`.
    pub qs: f64,
    /// Flow returned to tank: `q_1t + q_2t`.
    pub qt: f64,
}

/// The valve of one axis: pseudo-sections and the orifice regularisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Valve {
    /// Pseudo-section coefficients.
    pub sections: PseudoSections,
    /// Transition pressure drop of the regularised root, Δp_tr [Pa] (default 1e4).
    pub transition_pressure: f64,
}

impl Valve {
    /// Flows for spool position `xs`, supply `ps`, tank `pt` and chamber pressures `pa`, `pb`
    /// (all pressures gauge, Pa).
    pub fn flows(&self, xs: f64, ps: f64, pt: f64, pa: f64, pb: f64) -> ValveFlows {
        let tr2 = self.transition_pressure * self.transition_pressure;
        let ap = self.sections.ap(xs);
        let an = self.sections.an(xs);
        let q_s1 = ap * orifice_root(ps - pa, tr2);
        let q_s2 = an * orifice_root(ps - pb, tr2);
        let q_1t = an * orifice_root(pa - pt, tr2);
        let q_2t = ap * orifice_root(pb - pt, tr2);
        ValveFlows {
            qa: q_s1 - q_1t,
            qb: q_s2 - q_2t,
            qs: q_s1 + q_s2,
            qt: q_1t + q_2t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lane::Lanes;
    use crate::valve_fit::ValveDataSheet;

    /// `s` with a pseudo-random mantissa and exponent in [−1000, 1000) (an LCG: no
    /// dependence on a crate's generator).
    fn spread(n: usize) -> Vec<f64> {
        let mut z: u64 = 0x9e37_79b9_7f4a_7c15;
        (0..n)
            .map(|_| {
                z = z
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let m = 1.0 + (z >> 11) as f64 / (1u64 << 53) as f64;
                m * 2f64.powi((z >> 3) as i32 % 1000 * if z & 4 == 0 { 1 } else { -1 })
            })
            .collect()
    }

    #[test]
    fn the_inverse_fourth_root_is_within_rounding_of_one_over_root_root() {
        // 1/√√s rounds three times (≤ 1.5 units in the last place); the iteration ends
        // within about one: their ratio stays within a few 1.1e-16
        let mut worst: f64 = 0.0;
        for s in spread(200_000)
            .into_iter()
            .chain([1.0, 4.0, 16.0, 1e8, 1e-8, f64::MIN_POSITIVE, f64::MAX])
        {
            let y = inv_fourth_root(s);
            let want = 1.0 / s.sqrt().sqrt();
            worst = worst.max((y / want - 1.0).abs());
            // the guess alone: within 3.2 % (what the two corrections are sized for)
            let g = s.inv_fourth_root_guess();
            assert!((g / want - 1.0).abs() < 0.0313, "guess {g:e} for s = {s:e}");
        }
        assert!(worst <= 4.5e-16, "worst relative difference {worst:e}");
        // exact where the answer is a power of two
        assert_eq!(inv_fourth_root(16.0), 0.5);
        assert_eq!(inv_fourth_root(1.0), 1.0);
        assert_eq!(inv_fourth_root(2f64.powi(-400)), 2f64.powi(100));
        // non-finite in, non-finite out (a diverged state is caught, not hidden); s = 0
        // (only with Δp = 0 and Δp_tr² = 0, which validation excludes) is NaN, as 0/0 was
        assert!(inv_fourth_root(0.0).is_nan() && orifice_root(0.0, 0.0).is_nan());
        assert!(!inv_fourth_root(f64::INFINITY).is_finite());
        assert!(inv_fourth_root(f64::NAN).is_nan());
        assert!(orifice_root(f64::NAN, 1e8).is_nan());
        // lanes compute the scalar's bits
        let s = Lanes([3.0, 7e9, 1e-20, 4e14]);
        let l = inv_fourth_root(s);
        for i in 0..4 {
            assert_eq!(l.0[i].to_bits(), inv_fourth_root(s.0[i]).to_bits());
        }
    }

    #[test]
    fn the_orifice_root_is_the_regularised_signed_root_to_rounding() {
        // Δp/(Δp² + Δp_tr²)^(1/4) against the plain formula (two roots and a division),
        // over the pressure drops of the rig and far beyond, both signs: odd, and equal to
        // within rounding
        for tr in [1.0, 1e4, 3e5] {
            let tr2 = tr * tr;
            for i in 0..20_000 {
                // |Δp| from 1 mPa to 100 MPa, logarithmically, both signs
                let dp = if i % 2 == 0 { 1.0 } else { -1.0 } * 10f64.powf(-3.0 + 11.0 * i as f64 / 20_000.0);
                let plain = dp / (dp * dp + tr2).sqrt().sqrt();
                let r = orifice_root(dp, tr2);
                assert_eq!(r, -orifice_root(-dp, tr2), "odd at {dp:e}");
                assert!(
                    (r - plain).abs() <= 4.5e-16 * plain.abs(),
                    "{r:e} vs {plain:e} at Δp = {dp:e}"
                );
            }
        }
    }

    fn valve() -> Valve {
        Valve {
            sections: ValveDataSheet::default().fit().unwrap(),
            transition_pressure: 1e4,
        }
    }

    /// Solves QA(pA) = 0 for a blocked port A by bisection (QA falls monotonically in pA).
    fn blocked_pressure(v: &Valve, xs: f64, ps: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, ps);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if v.flows(xs, ps, 0.0, mid, 0.0).qa > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn an_is_ap_mirrored() {
        let s = valve().sections;
        for i in -10..=10 {
            let x = i as f64 / 10.0;
            assert_eq!(s.an(x), s.ap(-x));
        }
    }

    #[test]
    fn orifice_root_matches_signed_root_away_from_zero() {
        let tr2 = 1e8;
        for dp in [1e6_f64, 1e7, -3e6, 1.4e7] {
            let exact = dp.signum() * dp.abs().sqrt();
            // f/exact = (1 + (tr/dp)²)^(-1/4) ≈ 1 − (tr/dp)²/4
            let rel = (orifice_root(dp, tr2) / exact - 1.0).abs();
            assert!(rel <= 0.25 * tr2 / (dp * dp) * 1.01, "dp={dp} rel={rel}");
        }
    }

    #[test]
    fn orifice_root_has_finite_slope_at_zero() {
        let tr = 1e4_f64;
        let slope = orifice_root_slope(0.0, tr * tr);
        assert!((slope - 1.0 / tr.sqrt()).abs() < 1e-12);
        // and the numerical slope agrees
        let d = 1e-3;
        let num = (orifice_root(d, tr * tr) - orifice_root(-d, tr * tr)) / (2.0 * d);
        assert!((num - slope).abs() / slope < 1e-9);
        assert_eq!(orifice_root(0.0, tr * tr), 0.0);
    }

    #[test]
    fn blocked_port_pressure_follows_the_area_ratio() {
        // With a vanishing transition pressure the regularised root is the plain root and the
        // blocked pressure is exactly Ps·Ap²/(Ap²+An²) for every spool position.
        let mut v = valve();
        v.transition_pressure = 1e-3;
        let ps = 140e5;
        for i in -20..=20 {
            let x = i as f64 / 20.0;
            let (ap, an) = (v.sections.ap(x), v.sections.an(x));
            let expect = ps * ap * ap / (ap * ap + an * an);
            let got = blocked_pressure(&v, x, ps);
            assert!((got - expect).abs() < 1e-6 * ps, "x={x}: {got} vs {expect}");
        }
        // With the default Δp_tr = 0.1 bar the formula still holds near null, where both
        // orifices see a drop ≫ Δp_tr (relative error ~ (Δp_tr/Δp)² / 4 < 1e-5).
        let v = valve();
        for i in -10..=10 {
            let x = i as f64 * 1e-3;
            let (ap, an) = (v.sections.ap(x), v.sections.an(x));
            let expect = ps * ap * ap / (ap * ap + an * an);
            let got = blocked_pressure(&v, x, ps);
            assert!((got - expect).abs() < 1e-4 * ps, "x={x}: {got} vs {expect}");
        }
    }

    #[test]
    fn null_leakage_equals_the_data_sheet_figure() {
        let v = valve();
        let ds = ValveDataSheet::default();
        let pl = ds.leakage_supply_pressure;
        // ports blocked, centred: each chamber at pL/2
        let f = v.flows(0.0, pl, 0.0, pl / 2.0, pl / 2.0);
        assert!(f.qa.abs() < 1e-20 && f.qb.abs() < 1e-20);
        // regularisation error (Δp_tr/(pL/2))²/4 = (1e4/5e6)²/4 = 1e-6
        assert!((f.qs - ds.leakage_flow).abs() / ds.leakage_flow < 1.01e-6);
        assert!((f.qt - f.qs).abs() / f.qs < 1e-12);
    }

    #[test]
    fn flow_signs_in_all_four_quadrants() {
        let v = valve();
        let ps = 140e5;
        // Q1: opening to A with pA below supply → flow into A, out of B
        let f = v.flows(0.5, ps, 0.0, 0.5 * ps, 0.5 * ps);
        assert!(f.qa > 0.0 && f.qb < 0.0);
        // Q3: opening to B → flow into B, out of A
        let f = v.flows(-0.5, ps, 0.0, 0.5 * ps, 0.5 * ps);
        assert!(f.qa < 0.0 && f.qb > 0.0);
        // Q2: opening to A but an overrunning load drives pA above supply → flow back out of A
        let f = v.flows(0.5, ps, 0.0, 1.2 * ps, 0.5 * ps);
        assert!(f.qa < 0.0);
        // Q4: opening to B with pB above supply → flow back out of B
        let f = v.flows(-0.5, ps, 0.0, 0.5 * ps, 1.2 * ps);
        assert!(f.qb < 0.0);
        // symmetry: mirrored spool and swapped pressures swap the flows
        let a = v.flows(0.3, ps, 0.0, 0.2 * ps, 0.7 * ps);
        let b = v.flows(-0.3, ps, 0.0, 0.7 * ps, 0.2 * ps);
        assert!((a.qa - b.qb).abs() < 1e-18 && (a.qb - b.qa).abs() < 1e-18);
    }

    #[test]
    fn check_rejects_a_complex_root_and_a_negative_section() {
        let mut s = valve().sections;
        s.k4 = 3.0 * (s.k3 * s.k5).sqrt();
        assert!(s.check().unwrap_err().contains("k4²"));
        let mut s = valve().sections;
        s.k2 = -1e-8;
        assert!(s.check().unwrap_err().contains("Ap("));
        assert!(valve().sections.check().is_ok());
    }
}
