//! The `run.csv` format: one row per output sample, SI units.

use hydrohil_model::Outputs;
use std::io::Write;

/// Number of `run.csv` columns.
pub const N_COLUMNS: usize = 28;

/// The `run.csv` columns, in order. `*_ref` is NaN where an axis has no reference; `mode`
/// is −1 StopLeft, 0 Normal, 1 StopRight; `u` is the command, `xs` the spool position.
pub const COLUMNS: [&str; N_COLUMNS] = [
    "t",
    "theta1_ref",
    "theta1",
    "omega1",
    "alpha1",
    "p1a",
    "p1b",
    "u1",
    "xs1",
    "theta2_ref",
    "theta2",
    "omega2",
    "alpha2",
    "p2a",
    "p2b",
    "u2",
    "xs2",
    "xp_ref",
    "xp",
    "vp",
    "ap",
    "p3a",
    "p3b",
    "u3",
    "xs3",
    "mode1",
    "mode2",
    "mode3",
];

/// One `run.csv` row.
pub type Row = [f64; N_COLUMNS];

/// The row for time `t`: the plant's outputs at `t`, the references at `t` and the
/// commands `u` computed at `t` (applied over the next step).
pub fn make_row(t: f64, refs: [f64; 3], u: [f64; 3], o: &Outputs) -> Row {
    let mut r = [0.0; N_COLUMNS];
    r[0] = t;
    for a in 0..3 {
        let b = 1 + 8 * a;
        r[b] = refs[a];
        r[b + 1] = o.pos[a];
        r[b + 2] = o.vel[a];
        r[b + 3] = o.acc[a];
        r[b + 4] = o.pa[a];
        r[b + 5] = o.pb[a];
        r[b + 6] = u[a];
        r[b + 7] = o.xs[a];
        r[25 + a] = o.mode[a].as_f64();
    }
    r
}

/// Writes rows to a `run.csv` (header first; values in the shortest form that reads back
/// exactly; NaN as `NaN`). Buffered: call [`CsvSink::finish`] to flush.
pub struct CsvSink<W: Write> {
    w: csv::Writer<W>,
    rows: u64,
}

impl<W: Write> CsvSink<W> {
    /// Starts a file with the header.
    pub fn new(out: W) -> csv::Result<CsvSink<W>> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(COLUMNS)?;
        Ok(CsvSink { w, rows: 0 })
    }

    /// Appends a row.
    pub fn write(&mut self, row: &Row) -> csv::Result<()> {
        let mut buf = [const { String::new() }; N_COLUMNS];
        for (s, v) in buf.iter_mut().zip(row) {
            use std::fmt::Write as _;
            let _ = write!(s, "{v}");
        }
        self.rows += 1;
        self.w.write_record(&buf)
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes and returns the writer.
    pub fn finish(self) -> std::io::Result<W> {
        self.w.into_inner().map_err(|e| e.into_error())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_read_back_exactly_including_nan() {
        let mut o = Outputs::default();
        o.pos = [0.1, 1.0 / 3.0, 2e-7];
        o.pa = [1.4e7, 7e6 + 0.123456789, -1e5];
        let row = make_row(0.005, [f64::NAN, 2.0, 0.1], [1.0, -0.25, 0.5], &o);
        let mut sink = CsvSink::new(Vec::new()).unwrap();
        sink.write(&row).unwrap();
        let text = String::from_utf8(sink.finish().unwrap()).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), COLUMNS.join(","));
        let back: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(back[1].is_nan());
        for (a, b) in back.iter().zip(row.iter()).skip(2) {
            assert_eq!(a, b);
        }
    }
}
