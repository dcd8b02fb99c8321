//! k1..k5 from measured static points: a least-squares fit of the four-orifice model to any
//! mix of no-load flow, blocked-port pressure and blocked-port leakage measurements.
//!
//! The points file is CSV with a header naming (at least) the columns `kind,xs,dp,value`;
//! other columns are ignored, lines starting with `#` are comments. `dp` and `value` are SI
//! numbers (Pa, m³/s) or numbers with a unit (`35bar`, `4L/min`); `dp` may be left empty
//! for `pressure` and `leakage` rows, which then use the supply given to [`parse_points`].
//! See the crate documentation for the model equation of each kind.

use std::fmt::Write as _;
use std::path::Path;

use hydrohil_model::{PseudoSections, Valve, ValveDataSheet};

use crate::lm::{LmOptions, levenberg_marquardt};
use crate::statics::{blocked_ports, no_load_flow};
use crate::units::parse_si_or_unit;

/// What a measured point measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PointKind {
    /// No-load flow `QA` [m³/s] at `dp` per control edge (supply 2·dp, pA = pB = dp).
    Flow,
    /// Blocked-port load pressure `pA − pB` [Pa] at supply `dp`.
    Pressure,
    /// Blocked-port leakage `Qs` [m³/s] at supply `dp`.
    Leakage,
}

impl PointKind {
    /// The name used in the points file.
    pub fn name(self) -> &'static str {
        match self {
            PointKind::Flow => "flow",
            PointKind::Pressure => "pressure",
            PointKind::Leakage => "leakage",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "flow" => Some(PointKind::Flow),
            "pressure" => Some(PointKind::Pressure),
            "leakage" => Some(PointKind::Leakage),
            _ => None,
        }
    }
}

/// One measured static point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// What was measured.
    pub kind: PointKind,
    /// Spool position (normalised, −1..1).
    pub xs: f64,
    /// Pressure drop per control edge (`flow`) or supply pressure (`pressure`, `leakage`) [Pa].
    pub dp: f64,
    /// The measured value: m³/s for `flow` and `leakage`, Pa for `pressure`.
    pub value: f64,
}

/// The model's value for the point: the equation of its kind, with the regularised root.
pub fn model_value(valve: &Valve, p: &Point) -> f64 {
    match p.kind {
        PointKind::Flow => no_load_flow(valve, p.xs, p.dp),
        PointKind::Pressure => {
            let b = blocked_ports(valve, p.xs, p.dp);
            b.pa - b.pb
        }
        PointKind::Leakage => blocked_ports(valve, p.xs, p.dp).qs,
    }
}

/// A points file that could not be read, or points that cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
pub struct PointsError {
    /// The file (or `points` for in-memory data).
    pub origin: String,
    /// 1-based line, when the problem is on one line.
    pub line: Option<u64>,
    /// What is wrong.
    pub message: String,
}

/// Reads a points file; see [`parse_points`].
pub fn read_points(path: &Path, default_supply: Option<f64>) -> Result<Vec<Point>, PointsError> {
    let text = std::fs::read_to_string(path).map_err(|e| PointsError {
        origin: path.display().to_string(),
        line: None,
        message: e.to_string(),
    })?;
    parse_points(&text, &path.display().to_string(), default_supply)
}

/// Parses points CSV text (`origin` names it in errors). `default_supply` [Pa] fills empty
/// `dp` fields of `pressure` and `leakage` rows.
pub fn parse_points(
    text: &str,
    origin: &str,
    default_supply: Option<f64>,
) -> Result<Vec<Point>, PointsError> {
    let err = |line: Option<u64>, message: String| PointsError {
        origin: origin.to_string(),
        line,
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| err(None, e.to_string()))?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                err(
                    Some(1),
                    format!(
                        "missing column `{name}`; the header must name the columns kind,xs,dp,value (found: {})",
                        headers.iter().collect::<Vec<_>>().join(",")
                    ),
                )
            })
    };
    let (ck, cx, cd, cv) = (col("kind")?, col("xs")?, col("dp")?, col("value")?);
    let mut points = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| err(e.position().map(|p| p.line()), e.to_string()))?;
        let line = rec.position().map(|p| p.line());
        let field = |i: usize| rec.get(i).unwrap_or("");
        let kind = PointKind::parse(field(ck)).ok_or_else(|| {
            err(
                line,
                format!("kind {:?} is none of flow, pressure, leakage", field(ck)),
            )
        })?;
        let num = |i: usize, name: &str| -> Result<f64, PointsError> {
            parse_si_or_unit(name, field(i)).map_err(|e| err(line, e.to_string()))
        };
        let xs = num(cx, "xs")?;
        if !(-1.0..=1.0).contains(&xs) {
            return Err(err(line, format!("xs = {xs} is outside the spool range [-1, 1]")));
        }
        let dp = if field(cd).is_empty() && kind != PointKind::Flow {
            default_supply.ok_or_else(|| {
                err(
                    line,
                    "dp is empty and no supply pressure was given (--supply)".to_string(),
                )
            })?
        } else {
            num(cd, "dp")?
        };
        // `num` has rejected NaN and infinities already
        if dp <= 0.0 {
            return Err(err(line, format!("dp = {dp} Pa must be > 0")));
        }
        let value = num(cv, "value")?;
        if kind == PointKind::Leakage && value <= 0.0 {
            return Err(err(line, format!("a leakage flow must be > 0, got {value}")));
        }
        points.push(Point { kind, xs, dp, value });
    }
    Ok(points)
}

/// Writes points as CSV (`kind,xs,dp,value`, SI units).
pub fn points_csv(points: &[Point]) -> String {
    let mut s = String::from("kind,xs,dp,value\n");
    for p in points {
        let _ = writeln!(s, "{},{:e},{:e},{:e}", p.kind.name(), p.xs, p.dp, p.value);
    }
    s
}

/// Settings of [`fit_points`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Δp_tr of the regularised root used in the model equations [Pa] (default 1e4).
    pub transition_pressure: f64,
    /// An extra starting point (e.g. a data-sheet fit), tried besides the guess from the data.
    pub initial: Option<PseudoSections>,
    /// Also start from the default valve of MODEL.md (default true).
    pub default_start: bool,
    /// Solver settings.
    pub lm: LmOptions,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            transition_pressure: 1e4,
            initial: None,
            default_start: true,
            lm: LmOptions::default(),
        }
    }
}

/// One point after the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointResidual {
    /// The measurement.
    pub point: Point,
    /// The fitted model's value.
    pub model: f64,
    /// The scale the residual is divided by (see the crate documentation).
    pub scale: f64,
    /// `(model − value)/scale`.
    pub relative: f64,
}

/// The result of [`fit_points`].
#[derive(Debug, Clone, PartialEq)]
pub struct PointsFit {
    /// The fitted coefficients (they pass [`PseudoSections::check`]).
    pub sections: PseudoSections,
    /// The starting point that led to them.
    pub start: PseudoSections,
    /// Every point with its residual, in input order.
    pub residuals: Vec<PointResidual>,
    /// RMS of the relative residuals.
    pub rms_relative: f64,
    /// Largest |relative residual|.
    pub max_relative: f64,
    /// `1 − Σr²/Σd²`, with `d` the deviation of each value from its kind's mean, scaled like `r`.
    pub r_squared: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Whether the solver stopped on a convergence test.
    pub converged: bool,
}

/// Residual scales: flow `max(|v|, 1 % of the largest |flow|)`, pressure the supply `dp`
/// (the residual is then the error in `ΔpL/Ps`), leakage `|v|`.
fn scales(points: &[Point]) -> Vec<f64> {
    let qmax = points
        .iter()
        .filter(|p| p.kind == PointKind::Flow)
        .map(|p| p.value.abs())
        .fold(0.0, f64::max);
    points
        .iter()
        .map(|p| match p.kind {
            PointKind::Flow => p.value.abs().max(0.01 * qmax).max(f64::MIN_POSITIVE),
            PointKind::Pressure => p.dp,
            PointKind::Leakage => p.value.abs(),
        })
        .collect()
}

/// A starting guess from the data: `Ap(0)` from the leakage point nearest null
/// (`QL = Ap(0)·sqrt(2·pL)`), `Ap(1)` from the flow point farthest from null
/// (`Q ≈ x·Ap(1)·sqrt(dp)`), `Kp0` from the pressure points inside the linear region
/// (`ΔpL/Ps ≈ Kp0·x`); then the closed-form data-sheet fit of those three figures.
pub fn initial_guess(points: &[Point]) -> Option<PseudoSections> {
    let leak = points
        .iter()
        .filter(|p| p.kind == PointKind::Leakage)
        .min_by(|a, b| a.xs.abs().total_cmp(&b.xs.abs()))?;
    let a0 = leak.value / (2.0 * leak.dp).sqrt();
    let flow = points
        .iter()
        .filter(|p| p.kind == PointKind::Flow && p.xs != 0.0)
        .max_by(|a, b| a.xs.abs().total_cmp(&b.xs.abs()));
    let a1 = match flow {
        Some(p) => (p.value.abs() / p.dp.sqrt() / p.xs.abs()).max(2.0 * a0),
        None => 100.0 * a0,
    };
    let (sxy, sxx) = points
        .iter()
        .filter(|p| p.kind == PointKind::Pressure && p.xs != 0.0 && (p.value / p.dp).abs() < 0.5)
        .fold((0.0, 0.0), |(sxy, sxx), p| {
            (sxy + p.xs * p.value / p.dp, sxx + p.xs * p.xs)
        });
    let kp0 = if sxx > 0.0 && sxy > 0.0 { sxy / sxx } else { 100.0 };
    let ds = ValveDataSheet {
        nominal_flow: a1,
        nominal_pressure_drop: 1.0,
        leakage_flow: a0,
        leakage_supply_pressure: 0.5,
        pressure_gain: kp0,
        ..ValveDataSheet::default()
    };
    // Raise the gain until the closed form has a solution (a low Kp0 with a large Ap(1)/Ap(0)
    // has none); the solver corrects it.
    (0..12).find_map(|i| {
        ValveDataSheet {
            pressure_gain: ds.pressure_gain * 1.5f64.powi(i),
            ..ds
        }
        .fit()
        .ok()
    })
}

/// The fit parametrisation: `θ = [k1/A, k2/A, ln(√k3/A), atanh(k4/(2√(k3·k5))), ln(√k5/A)]`,
/// which keeps `k3, k5 > 0` and `k4² < 4·k3·k5` by construction (`A` fixes the scale).
fn to_theta(k: &PseudoSections, a: f64) -> [f64; 5] {
    let (r3, r5) = (k.k3.sqrt(), k.k5.sqrt());
    [
        k.k1 / a,
        k.k2 / a,
        (r3 / a).ln(),
        (k.k4 / (2.0 * r3 * r5)).atanh(),
        (r5 / a).ln(),
    ]
}

fn from_theta(t: &[f64; 5], a: f64) -> PseudoSections {
    let (r3, r5) = (a * t[2].exp(), a * t[4].exp());
    PseudoSections {
        k1: a * t[0],
        k2: a * t[1],
        k3: r3 * r3,
        k4: 2.0 * r3 * r5 * t[3].tanh(),
        k5: r5 * r5,
    }
}

fn evaluate(k: &PseudoSections, tr: f64, points: &[Point], scales: &[f64], r: &mut [f64]) -> bool {
    if k.check().is_err() {
        return false;
    }
    let valve = Valve {
        sections: *k,
        transition_pressure: tr,
    };
    for ((ri, p), s) in r.iter_mut().zip(points).zip(scales) {
        *ri = (model_value(&valve, p) - p.value) / s;
    }
    r.iter().all(|v| v.is_finite())
}

/// Least-squares fit of k1..k5 to the points (relative residuals, see the crate docs).
///
/// Levenberg–Marquardt from every feasible start among [`FitOptions::initial`],
/// [`initial_guess`] and (with [`FitOptions::default_start`]) the default data-sheet valve;
/// the best result is kept (on a tie of final costs, the earlier start in that order). Every trial
/// step must pass [`PseudoSections::check`].
pub fn fit_points(points: &[Point], opts: &FitOptions) -> Result<PointsFit, PointsError> {
    let err = |message: String| PointsError {
        origin: "points".to_string(),
        line: None,
        message,
    };
    if points.len() < 5 {
        return Err(err(format!(
            "{} point(s) cannot determine the five coefficients k1..k5; give at least 5, best of all three kinds",
            points.len()
        )));
    }
    let sc = scales(points);
    let tr = opts.transition_pressure;
    let mut starts: Vec<PseudoSections> = opts.initial.into_iter().collect();
    starts.extend(initial_guess(points));
    if opts.default_start {
        starts.extend(ValveDataSheet::default().fit().ok());
    }
    let mut best: Option<(f64, PseudoSections, PseudoSections, usize, bool)> = None;
    let mut r = vec![0.0; points.len()];
    for start in starts {
        if !evaluate(&start, tr, points, &sc, &mut r) {
            continue;
        }
        let scale = start.ap(1.0);
        let res = levenberg_marquardt(to_theta(&start, scale), points.len(), &opts.lm, |t, r| {
            evaluate(&from_theta(t, scale), tr, points, &sc, r)
        });
        if best.as_ref().is_none_or(|b| res.cost < b.0) {
            best = Some((
                res.cost,
                from_theta(&res.theta, scale),
                start,
                res.iterations,
                res.converged,
            ));
        }
    }
    let Some((_, sections, start, iterations, converged)) = best else {
        return Err(err(
            "no feasible starting point: give data-sheet figures (--nominal-flow, --leakage, --pressure-gain) to start from"
                .to_string(),
        ));
    };
    let valve = Valve {
        sections,
        transition_pressure: tr,
    };
    let residuals: Vec<PointResidual> = points
        .iter()
        .zip(&sc)
        .map(|(p, &scale)| {
            let model = model_value(&valve, p);
            PointResidual {
                point: *p,
                model,
                scale,
                relative: (model - p.value) / scale,
            }
        })
        .collect();
    let n = residuals.len() as f64;
    let ss_res: f64 = residuals.iter().map(|r| r.relative * r.relative).sum();
    let mut ss_tot = 0.0;
    for kind in [PointKind::Flow, PointKind::Pressure, PointKind::Leakage] {
        let of_kind: Vec<&PointResidual> = residuals.iter().filter(|r| r.point.kind == kind).collect();
        if of_kind.is_empty() {
            continue;
        }
        let mean = of_kind.iter().map(|r| r.point.value).sum::<f64>() / of_kind.len() as f64;
        ss_tot += of_kind
            .iter()
            .map(|r| ((r.point.value - mean) / r.scale).powi(2))
            .sum::<f64>();
    }
    Ok(PointsFit {
        sections,
        start,
        rms_relative: (ss_res / n).sqrt(),
        max_relative: residuals.iter().map(|r| r.relative.abs()).fold(0.0, f64::max),
        r_squared: if ss_tot > 0.0 {
            1.0 - ss_res / ss_tot
        } else {
            f64::NAN
        },
        residuals,
        iterations,
        converged,
    })
}

impl PointsFit {
    /// A human-readable report: k1..k5, the fit quality and the residual of every point.
    pub fn report(&self) -> String {
        let mut s = crate::datasheet::sections_report(&self.sections);
        let _ = writeln!(
            s,
            "fit quality: RMS relative residual {:.3e}, max |relative residual| {:.3e}, R² = {:.9}",
            self.rms_relative, self.max_relative, self.r_squared
        );
        let _ = writeln!(
            s,
            "solver: {} iteration(s), {}",
            self.iterations,
            if self.converged {
                "converged"
            } else {
                "iteration limit reached"
            }
        );
        let _ = writeln!(s, "residuals (relative = (model − value)/scale):");
        let _ = writeln!(
            s,
            "  {:>4} {:<8} {:>9} {:>12} {:>13} {:>13} {:>11}",
            "#", "kind", "xs", "dp [bar]", "value", "model", "relative"
        );
        for (i, r) in self.residuals.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {:>4} {:<8} {:>9.5} {:>12.4} {:>13.6e} {:>13.6e} {:>11.3e}",
                i + 1,
                r.point.kind.name(),
                r.point.xs,
                r.point.dp * 1e-5,
                r.point.value,
                r.model,
                r.relative
            );
        }
        s
    }
}

/// Synthetic measurements of `valve`: `n` positions per kind spread over [−1, 1] (denser
/// near null), flow at `flow_dp` per edge, pressure and leakage at `supply`. Used by the
/// tests and handy for trying the fit.
pub fn synthetic_points(valve: &Valve, n: usize, flow_dp: f64, supply: f64) -> Vec<Point> {
    let positions: Vec<f64> = (0..n)
        .map(|i| {
            let u = -1.0 + 2.0 * i as f64 / (n - 1).max(1) as f64;
            // cubic spacing: dense near null where the pressure gain lives
            u * u * u * 0.9 + 0.1 * u
        })
        .collect();
    let mut pts = Vec::new();
    for (kind, dp) in [
        (PointKind::Flow, flow_dp),
        (PointKind::Pressure, supply),
        (PointKind::Leakage, supply),
    ] {
        for &xs in &positions {
            let mut p = Point {
                kind,
                xs,
                dp,
                value: 0.0,
            };
            p.value = model_value(valve, &p);
            pts.push(p);
        }
    }
    pts
}
