//! Helpers shared by the model's integration tests that read CSV fixtures.

use std::path::Path;

/// A CSV file's column names and rows of numbers.
pub fn read(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let names = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (names, rows)
}

/// Linear interpolation of the golden valve table (`t,u1,u2,u3`) at `t`, last value held.
pub fn valve_at(table: &[Vec<f64>], t: f64) -> [f64; 3] {
    let i = table.partition_point(|r| r[0] <= t);
    if i == 0 {
        return [table[0][1], table[0][2], table[0][3]];
    }
    if i >= table.len() {
        let r = table.last().unwrap();
        return [r[1], r[2], r[3]];
    }
    let (a, b) = (&table[i - 1], &table[i]);
    let w = (t - a[0]) / (b[0] - a[0]);
    [0, 1, 2].map(|k| a[k + 1] + w * (b[k + 1] - a[k + 1]))
}

/// Full-stroke square waves of different periods on the three valves at `t`: driven by
/// them (and, in `frozen.rs`, external loads) every axis enters and leaves both stops.
#[allow(dead_code)] // golden.rs reads the fixtures only
pub fn square_waves(t: f64) -> [f64; 3] {
    let sq = |t: f64, period: f64| if (t / period).fract() < 0.5 { 1.0 } else { -1.0 };
    [sq(t, 5.0), -sq(t + 0.4, 4.4), sq(t + 0.3, 4.0)]
}
