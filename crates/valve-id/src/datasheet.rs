//! k1..k5 from data-sheet figures (the closed-form fit of `hydrohil_model::valve_fit`), the
//! null figures of the fitted valve, and the TOML the plant file accepts.

use std::fmt::Write as _;

use hydrohil_model::{PseudoSections, ValveDataSheet, ValveFitError};

/// The valve's characteristic figures, computed from k1..k5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullFigures {
    /// `Ap(0)` [m³ s⁻¹ Pa^-½].
    pub ap0: f64,
    /// `Ap(1)` [m³ s⁻¹ Pa^-½].
    pub ap1: f64,
    /// `Ap(−1)` [m³ s⁻¹ Pa^-½] (the closed orifice).
    pub ap_m1: f64,
    /// `Ap'(0)` [m³ s⁻¹ Pa^-½].
    pub ap_slope0: f64,
    /// Supply pressure Ps for `kq0` [Pa].
    pub supply: f64,
    /// Supply pressure pL of the leakage test, for `ql` [Pa].
    pub leakage_supply: f64,
    /// Relative pressure gain at null `Kp0 = 2·Ap'(0)/Ap(0)` [-].
    pub kp0: f64,
    /// No-load null flow gain `Kq0 = sqrt(2·Ps)·Ap'(0)` [m³/s per unit stroke].
    pub kq0: f64,
    /// Null leakage `QL = Ap(0)·sqrt(2·pL)` [m³/s].
    pub ql: f64,
    /// The tie `(2·Kq0/QL)·sqrt(pL/Ps)`, which must equal `kp0`.
    pub kp0_tie: f64,
}

impl NullFigures {
    /// The figures of the valve `k` at supply `supply` with the leakage rated at `leakage_supply`.
    pub fn of(k: &PseudoSections, supply: f64, leakage_supply: f64) -> Self {
        let ap0 = k.ap(0.0);
        let ap_slope0 = k.ap_slope(0.0);
        let kq0 = (2.0 * supply).sqrt() * ap_slope0;
        let ql = ap0 * (2.0 * leakage_supply).sqrt();
        NullFigures {
            ap0,
            ap1: k.ap(1.0),
            ap_m1: k.ap(-1.0),
            ap_slope0,
            supply,
            leakage_supply,
            kp0: 2.0 * ap_slope0 / ap0,
            kq0,
            ql,
            kp0_tie: 2.0 * kq0 / ql * (leakage_supply / supply).sqrt(),
        }
    }

    /// Relative mismatch of the tie `Kp0 = (2·Kq0/QL)·sqrt(pL/Ps)` (rounding only).
    pub fn tie_error(&self) -> f64 {
        (self.kp0_tie / self.kp0 - 1.0).abs()
    }
}

/// A data-sheet fit: the inputs, k1..k5 and the figures they give.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataSheetFit {
    /// The data sheet fitted.
    pub datasheet: ValveDataSheet,
    /// The fitted coefficients.
    pub sections: PseudoSections,
    /// Figures of the fitted valve at the given supply.
    pub figures: NullFigures,
}

/// Fits k1..k5 to the data sheet ([`ValveDataSheet::fit`]); `supply` is the Ps at which
/// the no-load null flow gain Kq0 is reported.
pub fn fit_datasheet(ds: &ValveDataSheet, supply: f64) -> Result<DataSheetFit, ValveFitError> {
    let sections = ds.fit()?;
    Ok(DataSheetFit {
        datasheet: *ds,
        sections,
        figures: NullFigures::of(&sections, supply, ds.leakage_supply_pressure),
    })
}

/// A `[valve.pseudo_sections]` table with k1..k5 (shortest round-trip decimal form).
pub fn pseudo_sections_toml(k: &PseudoSections) -> String {
    format!(
        "[valve.pseudo_sections]\nk1 = {:e}\nk2 = {:e}\nk3 = {:e}\nk4 = {:e}\nk5 = {:e}\n",
        k.k1, k.k2, k.k3, k.k4, k.k5
    )
}

/// A `[valve.datasheet]` table (SI units, key names of [`ValveDataSheet`]).
pub fn datasheet_toml(ds: &ValveDataSheet) -> String {
    // `{:?}` is the shortest round-trip form and always a valid TOML float for finite values
    format!(
        "[valve.datasheet]\nnominal_flow = {:?}\nnominal_pressure_drop = {:?}\nleakage_flow = {:?}\n\
         leakage_supply_pressure = {:?}\npressure_gain = {:?}\nclosed_slope = {:?}\nclosed_ratio = {:?}\n",
        ds.nominal_flow,
        ds.nominal_pressure_drop,
        ds.leakage_flow,
        ds.leakage_supply_pressure,
        ds.pressure_gain,
        ds.closed_slope,
        ds.closed_ratio
    )
}

/// Prefixes every line with `# `.
pub fn commented(text: &str) -> String {
    text.lines().map(|l| format!("# {l}\n")).collect()
}

impl DataSheetFit {
    /// The TOML snippet for the plant file: the `[valve.pseudo_sections]` table, with the
    /// equivalent `[valve.datasheet]` table commented out above it (give one of the two).
    pub fn toml(&self) -> String {
        let mut s = String::new();
        s.push_str("# Written by `hydrohil valve fit`. Paste into the plant file next to its [valve]\n");
        s.push_str("# table (which keeps transition_pressure and [valve.spool]). Give exactly one of\n");
        s.push_str("# [valve.datasheet] (fitted at load) and [valve.pseudo_sections] (used as is).\n");
        s.push_str("#\n");
        s.push_str(&commented(&datasheet_toml(&self.datasheet)));
        s.push('\n');
        s.push_str(&pseudo_sections_toml(&self.sections));
        s
    }

    /// A human-readable report: inputs, k1..k5, sections and null figures.
    pub fn report(&self) -> String {
        let ds = &self.datasheet;
        let f = &self.figures;
        let lpm = 60e3;
        let mut s = String::new();
        let _ = writeln!(s, "data sheet:");
        let _ = writeln!(
            s,
            "  Qn  = {:.6} L/min at {:.6} bar per edge",
            ds.nominal_flow * lpm,
            ds.nominal_pressure_drop * 1e-5
        );
        let _ = writeln!(
            s,
            "  QL  = {:.6} L/min at {:.6} bar supply",
            ds.leakage_flow * lpm,
            ds.leakage_supply_pressure * 1e-5
        );
        let _ = writeln!(
            s,
            "  Kp0 = {}   s_closed = {:e}   r_closed = {}",
            ds.pressure_gain, ds.closed_slope, ds.closed_ratio
        );
        s.push_str(&sections_report(&self.sections));
        s.push_str(&f.report());
        s
    }
}

/// k1..k5 as text, one per line.
pub fn sections_report(k: &PseudoSections) -> String {
    format!(
        "pseudo-sections (m³ s⁻¹ Pa^-½ and its powers):\n  k1 = {:e}\n  k2 = {:e}\n  k3 = {:e}\n  k4 = {:e}\n  k5 = {:e}\n",
        k.k1, k.k2, k.k3, k.k4, k.k5
    )
}

impl NullFigures {
    /// The figures as text.
    pub fn report(&self) -> String {
        let lpm = 60e3;
        let mut s = String::new();
        let _ = writeln!(s, "sections:");
        let _ = writeln!(s, "  Ap(0)  = {:e}", self.ap0);
        let _ = writeln!(
            s,
            "  Ap(1)  = {:e}   (Ap(1)/Ap(0) = {:.4})",
            self.ap1,
            self.ap1 / self.ap0
        );
        let _ = writeln!(
            s,
            "  Ap(-1) = {:e}   (Ap(-1)/Ap(0) = {:.4})",
            self.ap_m1,
            self.ap_m1 / self.ap0
        );
        let _ = writeln!(s, "null figures:");
        let _ = writeln!(s, "  Kp0 = 2·Ap'(0)/Ap(0) = {:.6}", self.kp0);
        let _ = writeln!(
            s,
            "  Kq0 = sqrt(2·Ps)·Ap'(0) = {:.6} L/min per unit stroke at Ps = {:.6} bar",
            self.kq0 * lpm,
            self.supply * 1e-5
        );
        let _ = writeln!(
            s,
            "  QL  = Ap(0)·sqrt(2·pL) = {:.6} L/min at pL = {:.6} bar",
            self.ql * lpm,
            self.leakage_supply * 1e-5
        );
        let _ = writeln!(
            s,
            "  tie: (2·Kq0/QL)·sqrt(pL/Ps) = {:.6} = Kp0 (relative mismatch {:.1e})",
            self.kp0_tie,
            self.tie_error()
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_round_trips_the_coefficients_exactly() {
        let fit = fit_datasheet(&ValveDataSheet::default(), 140e5).unwrap();
        #[derive(serde::Deserialize)]
        struct File {
            valve: Valve,
        }
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Valve {
            pseudo_sections: PseudoSections,
        }
        let f: File = toml::from_str(&fit.toml()).unwrap();
        assert_eq!(f.valve.pseudo_sections, fit.sections);
        assert!(fit.figures.tie_error() < 1e-14);
    }
}
