//! Open-loop valve commands from a CSV table (`--valve-input`).

use std::path::{Path, PathBuf};

/// Why a valve table was refused.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct ValveTableError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong (with line and column where it applies).
    pub message: String,
}

/// Valve commands `u1, u2, u3` against time: linearly interpolated between rows, the first
/// value before the first row, the last value held after the last.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveTable {
    t: Vec<f64>,
    u: Vec<[f64; 3]>,
}

impl ValveTable {
    /// From rows `(t, [u1, u2, u3])`; times must increase strictly and values be finite.
    pub fn new(rows: Vec<(f64, [f64; 3])>) -> Result<ValveTable, String> {
        if rows.is_empty() {
            return Err("the table has no rows".into());
        }
        for (i, (t, u)) in rows.iter().enumerate() {
            if !t.is_finite() || u.iter().any(|v| !v.is_finite()) {
                return Err(format!("row {}: values must be finite numbers", i + 1));
            }
            if i > 0 && *t <= rows[i - 1].0 {
                return Err(format!(
                    "row {}: t = {t} must be greater than the previous t = {}",
                    i + 1,
                    rows[i - 1].0
                ));
            }
        }
        let (t, u) = rows.into_iter().unzip();
        Ok(ValveTable { t, u })
    }

    /// Reads a CSV with a header naming the columns `t, u1, u2, u3` (any order; extra
    /// columns ignored). Commands outside [−1, 1] are allowed and clamped by the valve.
    pub fn from_csv_path(path: &Path) -> Result<ValveTable, ValveTableError> {
        let err = |message: String| ValveTableError {
            path: path.to_path_buf(),
            message,
        };
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| err(e.to_string()))?;
        let headers = r.headers().map_err(|e| err(e.to_string()))?.clone();
        let idx = |name: &str| headers.iter().position(|h| h == name);
        let cols: Vec<Option<usize>> = ["t", "u1", "u2", "u3"].iter().map(|n| idx(n)).collect();
        let missing: Vec<_> = ["t", "u1", "u2", "u3"]
            .iter()
            .zip(&cols)
            .filter(|(_, c)| c.is_none())
            .map(|(n, _)| *n)
            .collect();
        if !missing.is_empty() {
            return Err(err(format!(
                "missing column(s) {}; the header must name t,u1,u2,u3 (found: {})",
                missing.join(", "),
                headers.iter().collect::<Vec<_>>().join(",")
            )));
        }
        let cols: Vec<usize> = cols.into_iter().map(Option::unwrap).collect();
        let mut rows = Vec::new();
        for (n, rec) in r.records().enumerate() {
            let line = n + 2;
            let rec = rec.map_err(|e| err(format!("line {line}: {e}")))?;
            let mut v = [0.0; 4];
            for (k, &c) in cols.iter().enumerate() {
                let s = rec.get(c).unwrap_or("");
                v[k] = s.parse().map_err(|_| {
                    err(format!(
                        "line {line}, column {}: {s:?} is not a number",
                        ["t", "u1", "u2", "u3"][k]
                    ))
                })?;
            }
            rows.push((v[0], [v[1], v[2], v[3]]));
        }
        ValveTable::new(rows).map_err(err)
    }

    /// Commands at time `t`.
    pub fn at(&self, t: f64) -> [f64; 3] {
        let i = self.t.partition_point(|&ti| ti <= t);
        if i == 0 {
            return self.u[0];
        }
        if i == self.t.len() {
            return self.u[i - 1];
        }
        let w = (t - self.t[i - 1]) / (self.t[i] - self.t[i - 1]);
        let (a, b) = (self.u[i - 1], self.u[i]);
        [0, 1, 2].map(|k| {
            let d = b[k] - a[k];
            if d.is_finite() {
                a[k] + w * d
            } else {
                // finite ends whose difference overflows (±1e308): weigh them instead,
                // which stays between them (found by fuzzing: 0 · ∞ gave NaN)
                a[k] * (1.0 - w) + b[k] * w
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn huge_finite_commands_interpolate_to_finite_values() {
        // regression (fuzz target valve_csv): the difference of ±1e308 overflows
        let t = ValveTable::new(vec![(0.0, [-1e308, 1e308, 0.0]), (1.0, [1e308, -1e308, 1.0])]).unwrap();
        for x in [0.0, 0.25, 0.5, 1.0 - 1e-16, 1.0] {
            let u = t.at(x);
            assert!(u.iter().all(|v| v.is_finite()), "at({x}) = {u:?}");
        }
        assert_eq!(t.at(0.0), [-1e308, 1e308, 0.0]);
        assert_eq!(t.at(0.5), [0.0, 0.0, 0.5]);
    }

    #[test]
    fn interpolates_and_holds() {
        let t = ValveTable::new(vec![(0.0, [0.0, 1.0, -1.0]), (1.0, [1.0, 1.0, 1.0])]).unwrap();
        assert_eq!(t.at(-1.0), [0.0, 1.0, -1.0]);
        assert_eq!(t.at(0.25), [0.25, 1.0, -0.5]);
        assert_eq!(t.at(5.0), [1.0, 1.0, 1.0]);
    }

    #[test]
    fn file_errors_name_line_and_column() {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        writeln!(f, "t,u1,u2,u3\n0,0,0,0\n0.1,0.5,x,0").unwrap();
        let e = ValveTable::from_csv_path(f.path()).unwrap_err().to_string();
        assert!(e.contains("line 3, column u2: \"x\" is not a number"), "{e}");
        let mut f = tempfile::NamedTempFile::new().unwrap();
        writeln!(f, "time,u1,u2\n0,0,0").unwrap();
        let e = ValveTable::from_csv_path(f.path()).unwrap_err().to_string();
        assert!(e.contains("missing column(s) t, u3"), "{e}");
        let mut f = tempfile::NamedTempFile::new().unwrap();
        writeln!(f, "t,u1,u2,u3\n0,0,0,0\n0,1,1,1").unwrap();
        let e = ValveTable::from_csv_path(f.path()).unwrap_err().to_string();
        assert!(e.contains("row 2: t = 0 must be greater"), "{e}");
    }
}
