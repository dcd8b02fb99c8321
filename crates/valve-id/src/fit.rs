//! `hydrohil valve fit` as a library call: the inputs as the command line gives them (text
//! with units), the fitted k1..k5 with the report and the plant-file TOML. The command line
//! ([`crate::cli`]) and the Python package (`hydrohil.valve.fit`) share this one path.

use crate::datasheet::{NullFigures, commented, datasheet_toml, fit_datasheet, pseudo_sections_toml};
use crate::measured::{FitOptions, PointsFit, fit_points, read_points};
use crate::units::{parse_flow_at, parse_number, parse_pressure};
use anyhow::{anyhow, bail};
use hydrohil_model::{PseudoSections, ValveDataSheet};
use std::path::PathBuf;

/// The data-sheet figures as text with units, e.g. `4L/min@35bar` (see [`crate::units`]).
#[derive(Debug, Clone, Default)]
pub struct DataSheetText {
    /// Nominal flow at full stroke and its pressure drop per control edge (`FLOW@DP`).
    pub nominal_flow: Option<String>,
    /// Null leakage and its supply pressure (`FLOW@P`).
    pub leakage: Option<String>,
    /// Relative pressure gain at null Kp0.
    pub pressure_gain: Option<String>,
    /// Slope of the closing orifice's asymptote [m³ s⁻¹ Pa^-½] (default 0).
    pub closed_slope: Option<String>,
    /// Residual section of a fully closed orifice relative to Ap(0) (default 0.1).
    pub closed_ratio: Option<String>,
}

impl DataSheetText {
    /// The data sheet, if any figure is given (then the first three are required).
    pub fn datasheet(&self) -> anyhow::Result<Option<ValveDataSheet>> {
        let any = self.nominal_flow.is_some()
            || self.leakage.is_some()
            || self.pressure_gain.is_some()
            || self.closed_slope.is_some()
            || self.closed_ratio.is_some();
        if !any {
            return Ok(None);
        }
        let need = |v: &Option<String>, name: &str, eg: &str| {
            v.clone()
                .ok_or_else(|| anyhow!("{name} is required with the data-sheet flags, e.g. {name} {eg}"))
        };
        let (qn, dpn) = parse_flow_at(
            "--nominal-flow",
            &need(&self.nominal_flow, "--nominal-flow", "4L/min@35bar")?,
        )?;
        let (ql, pl) = parse_flow_at("--leakage", &need(&self.leakage, "--leakage", "0.1L/min@100bar")?)?;
        let kp0 = parse_number(
            "--pressure-gain",
            &need(&self.pressure_gain, "--pressure-gain", "100")?,
        )?;
        let d = ValveDataSheet::default();
        Ok(Some(ValveDataSheet {
            nominal_flow: qn,
            nominal_pressure_drop: dpn,
            leakage_flow: ql,
            leakage_supply_pressure: pl,
            pressure_gain: kp0,
            closed_slope: match &self.closed_slope {
                Some(s) => parse_number("--closed-slope", s)?,
                None => d.closed_slope,
            },
            closed_ratio: match &self.closed_ratio {
                Some(s) => parse_number("--closed-ratio", s)?,
                None => d.closed_ratio,
            },
        }))
    }
}

/// The inputs of `hydrohil valve fit`.
#[derive(Debug, Clone)]
pub struct FitInputs {
    /// Data-sheet figures (the fit, or with `points` an extra starting point).
    pub datasheet: DataSheetText,
    /// CSV of measured static points (columns kind,xs,dp,value).
    pub points: Option<PathBuf>,
    /// Supply pressure Ps, e.g. `140bar`.
    pub supply: String,
    /// Transition pressure Δp_tr of the points fit, e.g. `0.1bar`.
    pub transition_pressure: String,
}

impl Default for FitInputs {
    fn default() -> Self {
        FitInputs {
            datasheet: DataSheetText::default(),
            points: None,
            supply: "140bar".into(),
            transition_pressure: "0.1bar".into(),
        }
    }
}

/// What a fit found.
#[derive(Debug, Clone)]
pub struct ValveFit {
    /// k1..k5.
    pub sections: PseudoSections,
    /// The data sheet given, if any.
    pub datasheet: Option<ValveDataSheet>,
    /// The least-squares fit, for `points`.
    pub points: Option<PointsFit>,
    /// Points read (0 without `points`).
    pub n_points: usize,
    /// The human-readable report `hydrohil valve fit` prints.
    pub report: String,
    /// The TOML for the plant file `hydrohil valve fit` writes (`--out`).
    pub toml: String,
}

pub(crate) fn fit_error(e: hydrohil_model::ValveFitError) -> anyhow::Error {
    anyhow!("the data sheet gives no valid valve ({:?}): {e}", e.kind)
}

/// Fits k1..k5 from the data sheet, or by least squares from the points file.
pub fn fit_valve(a: &FitInputs) -> anyhow::Result<ValveFit> {
    let supply = parse_pressure("--supply", &a.supply)?;
    let tr = parse_pressure("--transition-pressure", &a.transition_pressure)?;
    let ds = a.datasheet.datasheet()?;
    match (&a.points, ds) {
        (None, None) => bail!(
            "give the data-sheet figures (--nominal-flow FLOW@DP --leakage FLOW@P --pressure-gain KP0) or --points FILE.csv"
        ),
        (None, Some(ds)) => {
            let f = fit_datasheet(&ds, supply).map_err(fit_error)?;
            Ok(ValveFit {
                sections: f.sections,
                datasheet: Some(ds),
                points: None,
                n_points: 0,
                report: f.report(),
                toml: f.toml(),
            })
        }
        (Some(path), ds) => {
            let points = read_points(path, Some(supply))?;
            let initial = match ds {
                Some(ds) => Some(ds.fit().map_err(fit_error)?),
                None => None,
            };
            let opts = FitOptions {
                transition_pressure: tr,
                initial,
                ..FitOptions::default()
            };
            let f = fit_points(&points, &opts)?;
            let report = format!(
                "{} point(s) from {}\n{}{}",
                points.len(),
                path.display(),
                f.report(),
                NullFigures::of(&f.sections, supply, supply).report()
            );
            let mut toml = format!(
                "# Written by `hydrohil valve fit --points {}`: least squares over {} point(s),\n\
                 # RMS relative residual {:.3e}, max {:.3e}, R² = {:.9}.\n\
                 # Paste into the plant file's [valve] table (give no [valve.datasheet] with it).\n",
                path.display(),
                points.len(),
                f.rms_relative,
                f.max_relative,
                f.r_squared
            );
            toml.push_str(&pseudo_sections_toml(&f.sections));
            if let Some(ds) = ds {
                toml.push_str("#\n# The data sheet given as starting point:\n");
                toml.push_str(&commented(&datasheet_toml(&ds)));
            }
            Ok(ValveFit {
                sections: f.sections,
                datasheet: ds,
                n_points: points.len(),
                points: Some(f),
                report,
                toml,
            })
        }
    }
}
