//! Rendering of Figure 9 with plotters (PNG or SVG, text from an embedded font).

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::fig9::{Panel, Subplot, TIME_LABEL, fig9_series};
use crate::{PlotError, RunTable};

/// Size in pixels of the figure written by [`plot_fig9`].
pub const FIG9_SIZE: (u32, u32) = (1600, 1200);

/// Title of the figure when [`plot_fig9`] is given none (the paper's Figure 9 caption).
pub const FIG9_DEFAULT_TITLE: &str = "Hardware-in-the-loop experiment with PD position control";

/// Maximum number of tick labels on the time axis.
const X_LABELS: usize = 10;
/// Maximum number of tick labels on a value axis.
const Y_LABELS: usize = 6;

/// Font family name under which the embedded font is registered.
const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans, see `assets/README.md` for its source and license.
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Curve colours (a colour-blind-friendly subset of the Tableau palette); references are black.
const PALETTE: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];

/// Font family name under which [`register_embedded_font`] registers the embedded DejaVu Sans;
/// pass it to plotters' text styles, e.g. `(EMBEDDED_FONT_FAMILY, 16)`.
pub const EMBEDDED_FONT_FAMILY: &str = FONT_FAMILY;

/// Registers the embedded DejaVu Sans with plotters under [`EMBEDDED_FONT_FAMILY`], once per
/// process (later calls are free), so other crates can draw text without system fonts.
pub fn register_embedded_font() -> Result<(), PlotError> {
    ensure_font()
}

/// Registers the embedded font with plotters once per process.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Writes Figure 9 ("Hardware-in-the-loop experiment with PD position control") for `table`.
///
/// The format follows the extension of `out` (`.png` or `.svg`, any case); any other
/// extension is an error. `title` replaces [`FIG9_DEFAULT_TITLE`]. The drawn curves are
/// exactly those returned by [`fig9_series`]; `NaN` samples break the lines.
pub fn plot_fig9(table: &RunTable, out: &Path, title: Option<&str>) -> Result<(), PlotError> {
    let extension = out.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    let svg = match extension.as_deref() {
        Some("png") => false,
        Some("svg") => true,
        _ => {
            return Err(PlotError::UnsupportedFormat {
                path: out.to_path_buf(),
                extension,
            });
        }
    };
    let subplots = fig9_series(table)?;
    ensure_font()?;
    let title = title.unwrap_or(FIG9_DEFAULT_TITLE);
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: out.to_path_buf(),
        message: e.to_string(),
    };
    if svg {
        let root = SVGBackend::new(out, FIG9_SIZE).into_drawing_area();
        draw_fig9(&root, &subplots, title).map_err(|e| draw_err(&e))?;
        root.present().map_err(|e| draw_err(&e))?;
    } else {
        let root = BitMapBackend::new(out, FIG9_SIZE).into_drawing_area();
        draw_fig9(&root, &subplots, title).map_err(|e| draw_err(&e))?;
        root.present().map_err(|e| draw_err(&e))?;
    }
    Ok(())
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_fig9<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    subplots: &[Subplot],
    title: &str,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let body = root.margin(10, 6, 0, 0).titled(title, (FONT_FAMILY, 32))?;
    let x_range = time_range(subplots);
    for (column, panel) in body
        .split_evenly((1, 2))
        .iter()
        .zip([Panel::FirstArm, Panel::LinearArm])
    {
        let column = column.margin(4, 0, 8, 16);
        let inner = column.titled(panel.title(), (FONT_FAMILY, 26))?;
        let rows: Vec<&Subplot> = subplots.iter().filter(|s| s.panel == panel).collect();
        for (i, (area, subplot)) in inner.split_evenly((rows.len(), 1)).iter().zip(&rows).enumerate() {
            draw_subplot(area, subplot, x_range, i + 1 == rows.len())?;
        }
    }
    Ok(())
}

fn draw_subplot<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    subplot: &Subplot,
    (x0, x1): (f64, f64),
    bottom: bool,
) -> DrawResult<DB> {
    let (y0, y1) = value_range(subplot);
    let mut chart = ChartBuilder::on(area)
        .caption(&subplot.title, (FONT_FAMILY, 19))
        .margin_top(2)
        .margin_bottom(6)
        .margin_right(12)
        .x_label_area_size(if bottom { 52 } else { 28 })
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, y0..y1)?;

    let x_format = tick_formatter(x0, x1, X_LABELS);
    let y_format = tick_formatter(y0, y1, Y_LABELS);
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(subplot.y_label.as_str())
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style((FONT_FAMILY, 15))
        .axis_desc_style((FONT_FAMILY, 17))
        .x_labels(X_LABELS)
        .y_labels(Y_LABELS)
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12));
    if bottom {
        mesh.x_desc(TIME_LABEL);
    }
    mesh.draw()?;

    let mut colour = PALETTE.iter().cycle();
    // Measured curves first, then the dashed references on top so they stay visible
    // where tracking is good.
    let ordered = subplot
        .series
        .iter()
        .filter(|s| !s.is_reference())
        .chain(subplot.series.iter().filter(|s| s.is_reference()));
    for series in ordered {
        let segments = series.segments();
        let reference = series.is_reference();
        let style = if reference {
            BLACK.stroke_width(2)
        } else {
            colour.next().expect("cycle").stroke_width(2)
        };
        if segments.is_empty() {
            // Nothing finite to draw (e.g. an axis without reference): no legend entry either.
            continue;
        }
        let annotation = if reference {
            chart.draw_series(
                segments
                    .into_iter()
                    .map(|seg| DashedPathElement::new(seg, 10, 6, style)),
            )?
        } else {
            chart.draw_series(segments.into_iter().map(|seg| PathElement::new(seg, style)))?
        };
        annotation.label(series.label.as_str()).legend(move |(x, y)| {
            DashedPathElement::new(
                vec![(x, y), (x + 24, y)],
                if reference { 8 } else { 24 },
                if reference { 4 } else { 0 },
                style,
            )
        });
    }

    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT_FAMILY, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

/// Formats tick values with as many decimals as the tick spacing needs (at most `n` ticks
/// over `lo..hi`), without trailing zeros and without `-0`.
fn tick_formatter(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let step = (hi - lo).abs() / n.max(1) as f64;
    let decimals = if step > 0.0 && step.is_finite() {
        (1.0 - step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        3
    };
    move |v: &f64| {
        let mut s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.truncate(s.trim_end_matches('0').trim_end_matches('.').len());
        }
        if s == "-0" { "0".to_string() } else { s }
    }
}

/// The common time range of all sub-plots (finite samples only).
fn time_range(subplots: &[Subplot]) -> (f64, f64) {
    let xs = subplots
        .iter()
        .flat_map(|s| &s.series)
        .flat_map(|s| &s.points)
        .map(|p| p.0);
    match finite_min_max(xs) {
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((lo, _)) => (lo - 0.5, lo + 0.5),
        None => (0.0, 1.0),
    }
}

/// The y range of a sub-plot: its finite data, padded a little below and enough above to
/// leave room for the legend in the upper right corner.
fn value_range(subplot: &Subplot) -> (f64, f64) {
    let ys = subplot
        .series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|p| p.0.is_finite())
        .map(|p| p.1);
    let (lo, hi) = match finite_min_max(ys) {
        Some(r) => r,
        None => return (-1.0, 1.0),
    };
    let span = hi - lo;
    if span <= 1e-9 * hi.abs().max(lo.abs()).max(1e-300) {
        let pad = (hi.abs() * 0.1).max(1e-3);
        return (lo - pad, hi + 2.0 * pad);
    }
    (lo - 0.06 * span, hi + 0.3 * span)
}

fn finite_min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_enough_but_no_spurious_decimals() {
        let f = tick_formatter(40.0, 65.0, 6);
        assert_eq!(f(&45.0), "45");
        assert_eq!(f(&47.5), "47.5");
        let f = tick_formatter(-1.0, 1.0, 6);
        assert_eq!(f(&0.25), "0.25");
        assert_eq!(f(&-0.0), "0");
        assert_eq!(f(&-1e-17), "0");
        let f = tick_formatter(0.0, 1e-5, 6);
        assert_eq!(f(&2e-6), "0.000002");
        let f = tick_formatter(0.0, 100.0, 10);
        assert_eq!(f(&90.0), "90");
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        let sp = |ys: &[f64]| Subplot {
            panel: Panel::FirstArm,
            title: String::new(),
            y_label: String::new(),
            series: vec![crate::Series {
                label: "a".into(),
                unit: "-".into(),
                points: ys.iter().enumerate().map(|(i, &y)| (i as f64, y)).collect(),
            }],
        };
        let (lo, hi) = value_range(&sp(&[0.0, 1.0, f64::NAN]));
        assert!(lo < 0.0 && hi > 1.2, "{lo} {hi}");
        let (lo, hi) = value_range(&sp(&[5.0, 5.0]));
        assert!(lo < 5.0 && hi > 5.0);
        assert_eq!(value_range(&sp(&[f64::NAN])), (-1.0, 1.0));
        assert_eq!(time_range(&[sp(&[1.0])]), (-0.5, 0.5));
        assert_eq!(time_range(&[sp(&[1.0, 2.0, 3.0])]), (0.0, 2.0));
    }
}
