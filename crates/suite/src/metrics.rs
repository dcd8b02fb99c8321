//! Metrics over recorded `run.csv` rows: the one place they are computed (a test
//! suite's assertions today, a parameter sweep's figures tomorrow).
//!
//! Every metric reads the rows with `window[0] ≤ t ≤ window[1]`; `*_error` metrics compare
//! the signal with its `*_ref` column row by row.

use hydrohil_sim::{COLUMNS, Row};

/// A figure of merit of one signal over a time window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// max |y − r| over the window.
    MaxAbsError,
    /// √(mean (y − r)²) over the window's rows.
    RmsError,
    /// max y.
    Max,
    /// min y.
    Min,
    /// y at the window's end (the last row with t ≤ window[1]).
    Final,
    /// How far y goes beyond the reference's step, as a fraction of the step: with r0 the
    /// reference at the window's first row and r1 at its last, max(0, max (y − r1)·sgn(r1 − r0)) / |r1 − r0|.
    Overshoot,
    /// Time from the window's start until y enters the band |y − r1| ≤ band for good
    /// (r1: the reference at the window's last row) [s]; +∞ if it is outside at the end.
    SettlingTime,
    /// Entries into an end stop (the axis's mode going from 0 to ±1) within the window.
    StopHits,
}

impl Metric {
    /// Every metric, in documentation order.
    pub const ALL: [Metric; 8] = [
        Metric::MaxAbsError,
        Metric::RmsError,
        Metric::Max,
        Metric::Min,
        Metric::Final,
        Metric::Overshoot,
        Metric::SettlingTime,
        Metric::StopHits,
    ];

    /// Its name in suite files.
    pub fn name(self) -> &'static str {
        match self {
            Metric::MaxAbsError => "max_abs_error",
            Metric::RmsError => "rms_error",
            Metric::Max => "max",
            Metric::Min => "min",
            Metric::Final => "final",
            Metric::Overshoot => "overshoot",
            Metric::SettlingTime => "settling_time",
            Metric::StopHits => "stop_hits",
        }
    }

    /// The metric of a name.
    pub fn from_name(s: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == s)
    }

    /// Whether it compares with the signal's reference (`*_ref` column).
    pub fn needs_reference(self) -> bool {
        matches!(
            self,
            Metric::MaxAbsError | Metric::RmsError | Metric::Overshoot | Metric::SettlingTime
        )
    }

    /// Whether it needs an axis (an end-stop mode).
    pub fn needs_axis(self) -> bool {
        self == Metric::StopHits
    }
}

/// The axes with a reference and a mode column.
pub const AXES: [&str; 3] = ["theta1", "theta2", "xp"];

/// The column index of a `run.csv` signal.
pub fn column(signal: &str) -> Option<usize> {
    COLUMNS.iter().position(|c| *c == signal)
}

/// The `*_ref` and `mode*` columns of an axis signal.
pub fn axis_columns(signal: &str) -> Option<(usize, usize)> {
    let a = AXES.iter().position(|s| *s == signal)?;
    Some((
        column(&format!("{signal}_ref"))?,
        column(&format!("mode{}", a + 1))?,
    ))
}

/// Why a metric has no value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    /// No row inside the window.
    #[error("no recorded row inside the window [{0}, {1}] s")]
    EmptyWindow(f64, f64),
    /// The reference does not move inside the window (overshoot, settling time).
    #[error(
        "the reference does not step inside the window (r = {0} at both ends); give band = … or pick a window with a step"
    )]
    NoStep(f64),
    /// The reference is NaN (the axis has no reference).
    #[error("the signal has no reference in this run")]
    NoReference,
    /// The signal has no column, or no reference or mode column where the metric needs it.
    #[error("{0}")]
    Signal(String),
}

/// Computes `metric` of `signal` over the rows inside `window`; `band` is the settling
/// band (absolute, SI; default 2 % of the step).
pub fn compute(
    rows: &[Row],
    signal: &str,
    metric: Metric,
    window: [f64; 2],
    band: Option<f64>,
) -> Result<f64, MetricError> {
    let y = column(signal).ok_or_else(|| MetricError::Signal(format!("{signal} is not a run.csv column")))?;
    let axis = axis_columns(signal);
    let need = |what: &str| MetricError::Signal(format!("{} needs {what}; {signal} has none", metric.name()));
    let inside: Vec<&Row> = rows
        .iter()
        .filter(|r| r[0] >= window[0] && r[0] <= window[1])
        .collect();
    if inside.is_empty() {
        return Err(MetricError::EmptyWindow(window[0], window[1]));
    }
    let n = inside.len() as f64;
    let reference = || -> Result<usize, MetricError> {
        let (r, _) = axis.ok_or_else(|| need("a reference (theta1, theta2 or xp)"))?;
        if inside.iter().any(|row| row[r].is_nan()) {
            return Err(MetricError::NoReference);
        }
        Ok(r)
    };
    Ok(match metric {
        Metric::MaxAbsError => {
            let r = reference()?;
            inside
                .iter()
                .map(|row| (row[y] - row[r]).abs())
                .fold(0.0, f64::max)
        }
        Metric::RmsError => {
            let r = reference()?;
            (inside.iter().map(|row| (row[y] - row[r]).powi(2)).sum::<f64>() / n).sqrt()
        }
        Metric::Max => inside.iter().map(|row| row[y]).fold(f64::NEG_INFINITY, f64::max),
        Metric::Min => inside.iter().map(|row| row[y]).fold(f64::INFINITY, f64::min),
        Metric::Final => inside.last().unwrap()[y],
        Metric::Overshoot => {
            let r = reference()?;
            let (r0, r1) = (inside[0][r], inside.last().unwrap()[r]);
            let step = r1 - r0;
            if step == 0.0 {
                return Err(MetricError::NoStep(r1));
            }
            let s = step.signum();
            let beyond = inside.iter().map(|row| (row[y] - r1) * s).fold(0.0, f64::max);
            beyond / step.abs()
        }
        Metric::SettlingTime => {
            let r = reference()?;
            let (r0, r1) = (inside[0][r], inside.last().unwrap()[r]);
            let band = match band {
                Some(b) => b,
                None if r1 != r0 => 0.02 * (r1 - r0).abs(),
                None => return Err(MetricError::NoStep(r1)),
            };
            // the last row outside the band; settled from the next row on
            match inside.iter().rposition(|row| (row[y] - r1).abs() > band) {
                None => 0.0,
                Some(i) if i + 1 == inside.len() => f64::INFINITY,
                Some(i) => inside[i + 1][0] - window[0],
            }
        }
        Metric::StopHits => {
            let (_, m) = axis.ok_or_else(|| need("an axis (theta1, theta2 or xp)"))?;
            // an entry is a row in a stop whose predecessor (inside or just before the
            // window) was not
            let first = rows.iter().position(|row| row[0] >= window[0]).unwrap_or(0);
            let mut prev = if first > 0 {
                rows[first - 1][m]
            } else {
                inside[0][m]
            };
            let mut hits = 0u32;
            for row in &inside {
                if prev == 0.0 && row[m] != 0.0 {
                    hits += 1;
                }
                prev = row[m];
            }
            f64::from(hits)
        }
    })
}

/// `x` with at least 4 significant digits, in plain notation between 1e-3 and 1e5 and in
/// scientific notation outside (`0.7830`, `12.35`, `7.283e6`); `inf`, `NaN` as such.
pub fn figure(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0.0000".into();
    }
    let e = x.abs().log10().floor();
    if (-3.0..5.0).contains(&e) {
        let decimals = (3.0 - e).max(0.0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hydrohil_sim::N_COLUMNS;

    /// Rows every 0.1 s of theta1 = `y(t)`, theta1_ref = `r(t)`, mode1 = `m(t)`.
    fn rows(y: impl Fn(f64) -> f64, r: impl Fn(f64) -> f64, m: impl Fn(f64) -> f64) -> Vec<Row> {
        (0..=100)
            .map(|k| {
                let t = k as f64 * 0.1;
                let mut row = [0.0; N_COLUMNS];
                row[0] = t;
                row[column("theta1").unwrap()] = y(t);
                row[column("theta1_ref").unwrap()] = r(t);
                row[column("mode1").unwrap()] = m(t);
                row
            })
            .collect()
    }

    #[test]
    fn metrics_match_hand_calculations() {
        let rs = rows(
            |t| t,
            |_| 1.0,
            |t| {
                if (2.0..3.0).contains(&t) || t >= 7.0 {
                    1.0
                } else {
                    0.0
                }
            },
        );
        let c = |m, w| compute(&rs, "theta1", m, w, None).unwrap();
        // rows t = 1.0, 1.1, …, 2.0 (floating point: 1.0 and 2.0 included as 10·0.1, 20·0.1)
        assert!((c(Metric::MaxAbsError, [1.0, 2.0]) - 1.0).abs() < 1e-12);
        assert!((c(Metric::Max, [1.0, 2.0]) - 2.0).abs() < 1e-12);
        assert!((c(Metric::Min, [1.0, 2.0]) - 1.0).abs() < 1e-12);
        assert!((c(Metric::Final, [1.0, 2.05]) - 2.0).abs() < 1e-12);
        // rms of e = 0, 0.1, …, 1.0: √(Σk²/100 / 11) = √(385/1100)
        assert!((c(Metric::RmsError, [1.0, 2.0]) - (385.0f64 / 1100.0).sqrt()).abs() < 1e-12);
        assert_eq!(c(Metric::StopHits, [0.0, 10.0]), 2.0);
        assert_eq!(c(Metric::StopHits, [2.5, 10.0]), 1.0); // already in the stop at 2.5
        assert_eq!(c(Metric::StopHits, [2.0, 2.5]), 1.0); // the entry at 2.0 itself
    }

    #[test]
    fn overshoot_and_settling_time_of_a_damped_step() {
        // first-order-plus-oscillation step response to a step at 0 from 0 to 2
        let z: f64 = 0.3;
        let wn = 4.0;
        let wd = wn * (1.0 - z * z).sqrt();
        let y = |t: f64| 2.0 * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin()));
        let rs: Vec<Row> = (0..=4000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let mut row = [0.0; N_COLUMNS];
                row[0] = t;
                row[column("theta1").unwrap()] = y(t);
                row[column("theta1_ref").unwrap()] = if k == 0 { 0.0 } else { 2.0 };
                row
            })
            .collect();
        let os = compute(&rs, "theta1", Metric::Overshoot, [0.0, 4.0], None).unwrap();
        let want = (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        assert!((os - want).abs() < 1e-4, "overshoot {os} want {want}");
        // settling to ±2 %: the envelope bound e^(−ζωn t)/√(1−ζ²)·2 ≤ 0.04 gives an upper bound
        let ts = compute(&rs, "theta1", Metric::SettlingTime, [0.0, 4.0], None).unwrap();
        let bound = -((0.02 * (1.0 - z * z).sqrt()).ln()) / (z * wn);
        assert!(
            ts > 0.5 * bound && ts <= bound + 1e-3,
            "settling {ts} bound {bound}"
        );
        // and the response is inside the band from ts on, outside just before
        let band = 0.04;
        assert!(
            rs.iter()
                .filter(|r| r[0] >= ts)
                .all(|r| (r[column("theta1").unwrap()] - 2.0).abs() <= band)
        );
        let before = rs.iter().rfind(|r| r[0] < ts).unwrap();
        assert!((before[column("theta1").unwrap()] - 2.0).abs() > band);
    }

    #[test]
    fn figures_have_four_significant_digits() {
        assert_eq!(figure(0.783), "0.7830");
        assert_eq!(figure(12.3456), "12.35");
        assert_eq!(figure(7.2e6), "7.200e6");
        assert_eq!(figure(0.0012346), "0.001235");
        assert_eq!(figure(3.0), "3.000");
        assert_eq!(figure(f64::INFINITY), "inf");
    }
}
