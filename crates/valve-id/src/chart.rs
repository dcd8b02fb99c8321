//! Multi-panel XY charts written as PNG and SVG with plotters and the embedded font of
//! `hydrohil-plot`. Log axes are drawn as linear axes of `log10(v)` with labels `10^v`.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use hydrohil_plot::{EMBEDDED_FONT_FAMILY as FONT, register_embedded_font};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// One curve.
pub(crate) struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub dashed: bool,
    pub width: u32,
}

impl Line {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Line {
            label: label.into(),
            points,
            dashed: false,
            width: 2,
        }
    }

    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One highlighted point (a data-sheet figure).
pub(crate) struct Marker {
    pub label: String,
    pub x: f64,
    pub y: f64,
}

/// One chart.
pub(crate) struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    pub lines: Vec<Line>,
    pub markers: Vec<Marker>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_log: false,
            y_log: false,
            lines: Vec::new(),
            markers: Vec::new(),
            x_range: None,
            y_range: None,
        }
    }
}

fn tr(v: f64, log: bool) -> f64 {
    if !log {
        v
    } else if v > 0.0 {
        v.log10()
    } else {
        f64::NAN
    }
}

fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

fn padded(r: Option<(f64, f64)>, top: f64) -> (f64, f64) {
    match r {
        Some((lo, hi)) if hi > lo => {
            let s = hi - lo;
            (lo - 0.04 * s, hi + top * s)
        }
        Some((lo, _)) => (lo - 0.5, lo + 0.5),
        None => (0.0, 1.0),
    }
}

/// Tick text with as many decimals as the spacing needs, no trailing zeros, no `-0`.
fn linear_label(v: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step.is_finite() {
        (1.0 - step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.truncate(s.trim_end_matches('0').trim_end_matches('.').len());
    }
    if s == "-0" { "0".to_string() } else { s }
}

/// A number with at most 6 significant digits in its shortest form (`35`, `0.1`, `1.5e-5`).
pub(crate) fn short(v: f64) -> String {
    let r: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    format!("{r}")
}

fn log_label(v: f64) -> String {
    let x = 10f64.powf(v);
    if (1e-3..1e5).contains(&x) {
        // three significant digits, shortest display
        let sig: f64 = format!("{x:.2e}").parse().unwrap_or(x);
        format!("{sig}")
    } else {
        format!("{x:.1e}").replace(".0e", "e")
    }
}

fn segments(points: &[(f64, f64)], xl: bool, yl: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![];
    let mut cur = vec![];
    for &(x, y) in points {
        let (x, y) = (tr(x, xl), tr(y, yl));
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> DrawResult<DB> {
    let (xl, yl) = (p.x_log, p.y_log);
    let all = || p.lines.iter().flat_map(|l| l.points.iter().copied());
    let x_range = match p.x_range {
        Some((a, b)) => (tr(a, xl), tr(b, xl)),
        None => padded(min_max(all().map(|q| tr(q.0, xl))), 0.04),
    };
    let y_range = match p.y_range {
        Some((a, b)) => (tr(a, yl), tr(b, yl)),
        None => {
            let ys = all()
                .filter(|q| {
                    let x = tr(q.0, xl);
                    x >= x_range.0 && x <= x_range.1
                })
                .map(|q| tr(q.1, yl))
                .chain(p.markers.iter().map(|m| tr(m.y, yl)));
            padded(min_max(ys), 0.25)
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
    let xstep = (x_range.1 - x_range.0) / 8.0;
    let ystep = (y_range.1 - y_range.0) / 8.0;
    let xf = move |v: &f64| {
        if xl {
            log_label(*v)
        } else {
            linear_label(*v, xstep)
        }
    };
    let yf = move |v: &f64| {
        if yl {
            log_label(*v)
        } else {
            linear_label(*v, ystep)
        }
    };
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .x_labels(9)
        .y_labels(9)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    let in_view = |seg: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        seg.into_iter()
            .filter(|q| q.0 >= x_range.0 && q.0 <= x_range.1)
            .collect()
    };
    for (i, line) in p.lines.iter().enumerate() {
        let style = PALETTE[i % PALETTE.len()].stroke_width(line.width);
        let segs: Vec<Vec<(f64, f64)>> = segments(&line.points, xl, yl)
            .into_iter()
            .map(in_view)
            .filter(|s| s.len() > 1)
            .collect();
        if segs.is_empty() {
            continue;
        }
        let dashed = line.dashed;
        let anno = if dashed {
            chart.draw_series(segs.into_iter().map(|s| DashedPathElement::new(s, 8, 5, style)))?
        } else {
            chart.draw_series(segs.into_iter().map(|s| PathElement::new(s, style)))?
        };
        anno.label(line.label.as_str()).legend(move |(x, y)| {
            DashedPathElement::new(
                vec![(x, y), (x + 24, y)],
                if dashed { 6 } else { 24 },
                if dashed { 4 } else { 0 },
                style,
            )
        });
    }
    for m in &p.markers {
        let (x, y) = (tr(m.x, xl), tr(m.y, yl));
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        chart
            .draw_series(std::iter::once(Circle::new((x, y), 6, BLACK.filled())))?
            .label(m.label.as_str())
            .legend(|(x, y)| Circle::new((x + 12, y), 5, BLACK.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

fn draw_all<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    grid: (usize, usize),
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let body = root.titled(title, (FONT, 26))?;
    for (area, panel) in body.split_evenly(grid).iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    Ok(())
}

/// Draws the panels on a `grid` (rows, columns) and writes `base.png` and `base.svg`.
pub(crate) fn write_figure(
    base: &Path,
    title: &str,
    panels: &[Panel],
    grid: (usize, usize),
    size: (u32, u32),
) -> anyhow::Result<Vec<PathBuf>> {
    register_embedded_font().map_err(|e| anyhow!("{e}"))?;
    let png = base.with_extension("png");
    let svg = base.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw_all(&root, title, panels, grid)
            .map_err(|e| anyhow!("{}: drawing failed: {e}", png.display()))?;
        root.present()
            .map_err(|e| anyhow!("{}: writing failed: {e}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw_all(&root, title, panels, grid)
            .map_err(|e| anyhow!("{}: drawing failed: {e}", svg.display()))?;
        root.present()
            .map_err(|e| anyhow!("{}: writing failed: {e}", svg.display()))?;
    }
    Ok(vec![png, svg])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_labels_are_short_and_a_log_series_breaks_at_non_positive_values() {
        assert_eq!(short(35.0), "35");
        assert_eq!(short(140.00000000001), "140");
        assert_eq!(short(0.1234567), "0.123457");
        assert_eq!(log_label(0.0), "1");
        assert_eq!(log_label(2.0), "100");
        assert_eq!(log_label(-10.0), "1e-10");
        assert_eq!(linear_label(-0.0, 0.1), "0");
        assert_eq!(linear_label(0.25, 0.05), "0.25");
        assert_eq!(
            segments(&[(1.0, 1.0), (2.0, -1.0), (3.0, 10.0)], false, true).len(),
            2
        );
    }
}
