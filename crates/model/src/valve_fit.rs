//! The valve from its static characteristics: k1..k5 from data-sheet figures
//! (MODEL.md section 2, "Valve from static characteristics").
//!
//! The five conditions are solved in closed form. With `a = sqrt(k3)`, `b = sqrt(k5)`:
//! the asymptote conditions give `k1 = s + a`, `k4 = 2a·(k2 − r·A0)`; `Ap(0) = A0` gives
//! `k2 = A0 − b`; `Ap'(0) = A0'` gives `a = c·b` with `c = (A0' − s)/((1 − r)·A0)`; and
//! `Ap(1) = A1`, once squared, is *linear* in `b` (the `b²` terms cancel):
//! `b = R² / (2·(A0' − s − R·(1 − c)))` with `R = A1 − s − A0`.

use crate::valve::PseudoSections;
use core::fmt;

/// A valve's static characteristics as a data sheet gives them (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ValveDataSheet {
    /// Nominal flow Qn at full stroke [m³/s] (default 4 L/min = 6.667e-5).
    pub nominal_flow: f64,
    /// Pressure drop per control edge at which Qn is rated, Δpn [Pa] (default 35 bar).
    pub nominal_pressure_drop: f64,
    /// Null leakage QL, valve centred, ports blocked [m³/s] (default 0.1 L/min = 1.667e-6).
    pub leakage_flow: f64,
    /// Supply pressure of the leakage test, pL [Pa] (default 100 bar).
    pub leakage_supply_pressure: f64,
    /// Relative pressure gain at null, Kp0 = d(ΔpL/Ps)/dxs [-] (default 100).
    pub pressure_gain: f64,
    /// Slope of the closing orifice's asymptote, s_closed [m³ s⁻¹ Pa^-½] (default 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub closed_slope: f64,
    /// Residual pseudo-section of a fully closed orifice relative to Ap(0), r_closed [-]
    /// (default 0.1).
    #[cfg_attr(feature = "serde", serde(default = "default_closed_ratio"))]
    pub closed_ratio: f64,
}

#[cfg(feature = "serde")]
fn default_closed_ratio() -> f64 {
    0.1
}

impl Default for ValveDataSheet {
    /// The default valve of MODEL.md: a small zero-lap servo-solenoid valve, 4 L/min at
    /// 35 bar per edge, 0.1 L/min null leakage at 100 bar, Kp0 = 100.
    fn default() -> Self {
        ValveDataSheet {
            nominal_flow: 4.0e-3 / 60.0,
            nominal_pressure_drop: 35e5,
            leakage_flow: 0.1e-3 / 60.0,
            leakage_supply_pressure: 100e5,
            pressure_gain: 100.0,
            closed_slope: 0.0,
            closed_ratio: 0.1,
        }
    }
}

/// Which condition of the fit could not be met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ValveFitErrorKind {
    /// An input is not a finite number or outside its physical range.
    BadInput,
    /// The five conditions have no solution with `k3, k5 > 0`.
    NoPositiveSolution,
    /// The root's argument `k3·x² + k4·x + k5` becomes negative on [−1, 1].
    NegativeRootArgument,
    /// `Ap(x) ≤ 0` somewhere on [−1, 1].
    NonPositiveSection,
}

/// Why a data sheet does not give a valid valve, and what would fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveFitError {
    /// The failed condition.
    pub kind: ValveFitErrorKind,
    /// What failed, with the numbers.
    pub detail: String,
    /// What the user can change.
    pub fix: String,
}

impl fmt::Display for ValveFitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}\nfix: {}", self.detail, self.fix)
    }
}

impl std::error::Error for ValveFitError {}

fn err(kind: ValveFitErrorKind, detail: String, fix: &str) -> ValveFitError {
    ValveFitError {
        kind,
        detail,
        fix: fix.to_string(),
    }
}

impl ValveDataSheet {
    /// `Ap(0) = QL / sqrt(2·pL)`.
    pub fn null_section(&self) -> f64 {
        self.leakage_flow / (2.0 * self.leakage_supply_pressure).sqrt()
    }

    /// `Ap'(0) = Kp0·Ap(0)/2`.
    pub fn null_slope(&self) -> f64 {
        self.pressure_gain * self.null_section() / 2.0
    }

    /// `Ap(1) = Qn / sqrt(Δpn)`.
    pub fn full_section(&self) -> f64 {
        self.nominal_flow / self.nominal_pressure_drop.sqrt()
    }

    /// Solves the five conditions for k1..k5 and checks the result on [−1, 1].
    pub fn fit(&self) -> Result<PseudoSections, ValveFitError> {
        use ValveFitErrorKind::*;
        let positive = [
            ("nominal_flow", self.nominal_flow),
            ("nominal_pressure_drop", self.nominal_pressure_drop),
            ("leakage_flow", self.leakage_flow),
            ("leakage_supply_pressure", self.leakage_supply_pressure),
            ("pressure_gain", self.pressure_gain),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(
                    BadInput,
                    format!("{name} = {v} must be a finite number > 0"),
                    "give the data-sheet figure in SI units (m³/s, Pa)",
                ));
            }
        }
        if !self.closed_slope.is_finite() {
            return Err(err(
                BadInput,
                format!("closed_slope = {} must be finite", self.closed_slope),
                "use 0 (the default) unless the closed orifice is known to keep a slope",
            ));
        }
        if !(self.closed_ratio.is_finite() && (0.0..1.0).contains(&self.closed_ratio)) {
            return Err(err(
                BadInput,
                format!("closed_ratio = {} must be in [0, 1)", self.closed_ratio),
                "use 0.1 (the default): a closed orifice keeps a tenth of the null section",
            ));
        }
        let (s, r) = (self.closed_slope, self.closed_ratio);
        let a0 = self.null_section();
        let a0p = self.null_slope();
        let a1 = self.full_section();
        if a1 <= a0 {
            return Err(err(
                NoPositiveSolution,
                format!(
                    "the full-stroke section Ap(1) = Qn/sqrt(Δpn) = {a1:e} is not larger than the null section Ap(0) = QL/sqrt(2·pL) = {a0:e}"
                ),
                "check the units of nominal_flow and leakage_flow: the nominal flow must far exceed the leakage",
            ));
        }
        let c = (a0p - s) / ((1.0 - r) * a0);
        let rr = a1 - s - a0;
        let den = 2.0 * (a0p - s - rr * (1.0 - c));
        let b = rr * rr / den;
        let a = c * b;
        if !(c > 0.0 && den > 0.0 && b > 0.0 && a > 0.0 && rr + b * (1.0 - c) >= 0.0) {
            return Err(err(
                NoPositiveSolution,
                format!(
                    "the five conditions have no solution with k3, k5 > 0 (Ap(0) = {a0:e}, Ap'(0) = {a0p:e}, Ap(1) = {a1:e}, s_closed = {s:e}, r_closed = {r})"
                ),
                "raise pressure_gain (the null slope must exceed s_closed and be large enough for the full-stroke section), or lower closed_slope",
            ));
        }
        let k = PseudoSections {
            k1: s + a,
            k2: a0 - b,
            k3: a * a,
            k4: 2.0 * a * ((1.0 - r) * a0 - b),
            k5: b * b,
        };
        if k.k4 * k.k4 >= 4.0 * k.k3 * k.k5 {
            return Err(err(
                NegativeRootArgument,
                format!(
                    "the root's argument k3·x² + k4·x + k5 becomes negative (k4² = {:e} ≥ 4·k3·k5 = {:e}): (1 − r_closed)·Ap(0) = {:e} must lie in (0, 2·sqrt(k5) = {:e})",
                    k.k4 * k.k4,
                    4.0 * k.k3 * k.k5,
                    (1.0 - r) * a0,
                    2.0 * b
                ),
                "lower pressure_gain (a steep null slope leaves too small a root constant k5), or raise closed_ratio",
            ));
        }
        if let Err(e) = k.check() {
            return Err(err(
                NonPositiveSection,
                e,
                "lower closed_slope (a positive slope of the closing asymptote drives Ap(-1) below zero) or raise closed_ratio",
            ));
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn default_fit_reproduces_model_md_coefficients() {
        let k = ValveDataSheet::default().fit().unwrap();
        // MODEL.md prints them rounded to 10 digits
        assert!(rel(k.k1, 1.778201257e-8) < 1e-8);
        assert!(rel(k.k2, 5.260176992e-11) < 1e-8);
        assert!(rel(k.k3, 3.161999712e-16) < 1e-8);
        assert!(rel(k.k4, 5.453377051e-19) < 1e-8);
        assert!(rel(k.k5, 1.024487907e-19) < 1e-8);
        let ratio = k.ap(1.0) / k.ap(0.0);
        assert!((ratio - 95.6).abs() < 0.2, "{ratio}");
        assert!((k.ap(-1.0) / k.ap(0.0) - 0.11).abs() < 0.01);
    }

    #[test]
    fn fit_meets_its_five_conditions() {
        for ds in [
            ValveDataSheet::default(),
            ValveDataSheet {
                nominal_flow: 40e-3 / 60.0,
                pressure_gain: 300.0,
                closed_ratio: 0.05,
                closed_slope: 1e-12,
                ..ValveDataSheet::default()
            },
        ] {
            let k = ds.fit().unwrap();
            let a0 = ds.null_section();
            assert!(rel(k.ap(0.0), a0) < 1e-9);
            assert!(rel(k.ap_slope(0.0), ds.null_slope()) < 1e-9);
            assert!(rel(k.ap(1.0), ds.full_section()) < 1e-9);
            let s = k.k1 - k.k3.sqrt();
            assert!((s - ds.closed_slope).abs() < 1e-9 * k.k1);
            let r = k.k2 - k.k4 / (2.0 * k.k3.sqrt());
            assert!(rel(r, ds.closed_ratio * a0) < 1e-9);
        }
    }

    #[test]
    fn impossible_inputs_say_which_condition_failed() {
        let e = ValveDataSheet {
            nominal_flow: 1e-9,
            ..Default::default()
        }
        .fit()
        .unwrap_err();
        assert_eq!(e.kind, ValveFitErrorKind::NoPositiveSolution);
        let e = ValveDataSheet {
            pressure_gain: 1.0,
            ..Default::default()
        }
        .fit()
        .unwrap_err();
        assert!(matches!(
            e.kind,
            ValveFitErrorKind::NoPositiveSolution | ValveFitErrorKind::NegativeRootArgument
        ));
        let e = ValveDataSheet {
            closed_ratio: 1.5,
            ..Default::default()
        }
        .fit()
        .unwrap_err();
        assert_eq!(e.kind, ValveFitErrorKind::BadInput);
        assert!(e.to_string().contains("closed_ratio = 1.5"));
        let e = ValveDataSheet {
            closed_slope: 1e-10,
            ..Default::default()
        }
        .fit()
        .unwrap_err();
        assert_eq!(e.kind, ValveFitErrorKind::NonPositiveSection, "{e}");
    }
}
