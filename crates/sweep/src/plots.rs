//! Summary plots of a sweep (SVG, text in the embedded font of hydrohil-plot): a
//! histogram per metric and a scatter of each metric against each swept key, over the
//! cases with status `ok`.

use crate::SweepError;
use crate::engine::{CaseRow, Status};
use crate::results::Layout;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const SIZE: (u32, u32) = (800, 600);
const BLUE: RGBColor = RGBColor(31, 119, 180);

/// Bins of a histogram of `n` values: √n rounded, between 5 and 50.
pub fn bins(n: usize) -> usize {
    ((n as f64).sqrt().round() as usize).clamp(5, 50)
}

/// Counts of `v` in `bins` equal bins over `[lo, hi]` (the last bin closed).
pub fn histogram(v: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<u32> {
    let mut c = vec![0u32; bins];
    let w = (hi - lo) / bins as f64;
    for &x in v {
        let k = if w > 0.0 {
            ((x - lo) / w).floor() as usize
        } else {
            0
        };
        c[k.min(bins - 1)] += 1;
    }
    c
}

fn range(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo == hi {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        (lo - d, hi + d)
    } else {
        (lo, hi)
    }
}

/// A file name part for a key or metric (`supply.pressure` stays, `/` cannot occur).
fn stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Draws `DIR/plots/hist-METRIC.svg` and `DIR/plots/METRIC-vs-KEY.svg`; returns the files.
pub fn draw_plots(dir: &Path, layout: &Layout, rows: &[CaseRow]) -> Result<Vec<PathBuf>, SweepError> {
    hydrohil_plot::register_embedded_font().map_err(|e| SweepError::Output {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).map_err(|e| SweepError::Output {
        path: out.clone(),
        message: e.to_string(),
    })?;
    let ok: Vec<&CaseRow> = rows.iter().filter(|r| r.status == Status::Ok).collect();
    let font = hydrohil_plot::EMBEDDED_FONT_FAMILY;
    let mut files = Vec::new();
    for (m, name) in layout.metrics.iter().enumerate() {
        let v: Vec<f64> = ok
            .iter()
            .map(|r| r.metrics[m])
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        let p = out.join(format!("hist-{}.svg", stem(name)));
        let (lo, hi) = range(&v);
        let nb = bins(v.len());
        let counts = histogram(&v, lo, hi, nb);
        let top = f64::from(*counts.iter().max().unwrap()) * 1.1;
        let w = (hi - lo) / nb as f64;
        draw(&p, |root| {
            let mut c = ChartBuilder::on(root)
                .caption(format!("{name}: {} ok cases", v.len()), (font, 22))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(lo..hi, 0.0..top)?;
            c.configure_mesh()
                .x_desc(name.as_str())
                .y_desc("cases")
                .label_style((font, 14))
                .draw()?;
            c.draw_series(counts.iter().enumerate().map(|(k, &n)| {
                let x0 = lo + k as f64 * w;
                Rectangle::new([(x0, 0.0), (x0 + w, f64::from(n))], BLUE.filled())
            }))?;
            Ok(())
        })?;
        files.push(p);
        for (k, key) in layout.params.iter().enumerate() {
            let pts: Vec<(f64, f64)> = ok
                .iter()
                .map(|r| (r.values[k], r.metrics[m]))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
            let ((x0, x1), (y0, y1)) = (range(&xs), range(&ys));
            let p = out.join(format!("{}-vs-{}.svg", stem(name), stem(key)));
            draw(&p, |root| {
                let mut c = ChartBuilder::on(root)
                    .caption(format!("{name} against {key}"), (font, 22))
                    .margin(12)
                    .x_label_area_size(40)
                    .y_label_area_size(70)
                    .build_cartesian_2d(x0..x1, y0..y1)?;
                c.configure_mesh()
                    .x_desc(key.as_str())
                    .y_desc(name.as_str())
                    .label_style((font, 14))
                    .draw()?;
                c.draw_series(
                    pts.iter()
                        .map(|&(x, y)| Circle::new((x, y), 3, BLUE.mix(0.6).filled())),
                )?;
                Ok(())
            })?;
            files.push(p);
        }
    }
    Ok(files)
}

type DrawErr = Box<dyn std::error::Error>;

fn draw(
    path: &Path,
    f: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<(), DrawErr>,
) -> Result<(), SweepError> {
    let err = |e: &dyn std::fmt::Display| SweepError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    f(&root).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
