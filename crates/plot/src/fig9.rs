//! The data behind Figure 9, after unit conversion.

use crate::{PlotError, RunTable};

/// Degrees per radian.
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;
/// Millimetres per metre.
pub const MM_PER_M: f64 = 1e3;
/// (dm/s) per (m/s).
pub const DMPS_PER_MPS: f64 = 10.0;
/// Bar per pascal.
pub const BAR_PER_PA: f64 = 1e-5;

/// The columns that [`fig9_series`] (and so [`crate::plot_fig9`]) needs.
pub const FIG9_COLUMNS: [&str; 13] = [
    "t",
    "theta1_ref",
    "theta1",
    "u1",
    "omega1",
    "p1a",
    "p1b",
    "xp_ref",
    "xp",
    "u3",
    "vp",
    "p3a",
    "p3b",
];

/// Which half of Figure 9 a sub-plot belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Panel {
    /// The first (revolute) arm: θ1, u1, ω1, p1A, p1B.
    FirstArm,
    /// The linear (prismatic) arm: xp, u3, vp, p3A, p3B.
    LinearArm,
}

impl Panel {
    /// The panel's title as drawn.
    pub fn title(self) -> &'static str {
        match self {
            Panel::FirstArm => "First arm",
            Panel::LinearArm => "Linear arm",
        }
    }
}

/// One curve of a sub-plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text, e.g. `θ1 ref`.
    pub label: String,
    /// Unit of the y values, e.g. `deg` (`-` for dimensionless).
    pub unit: String,
    /// `(t [s], y)` samples in the converted unit, one per table row. A non-finite `y`
    /// (a `NaN` reference) is kept as a break in the line: it is never drawn.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// The runs of consecutive finite points: what is actually drawn, one polyline each.
    pub fn segments(&self) -> Vec<Vec<(f64, f64)>> {
        let mut out = Vec::new();
        let mut current = Vec::new();
        for &(x, y) in &self.points {
            if x.is_finite() && y.is_finite() {
                current.push((x, y));
            } else if !current.is_empty() {
                out.push(std::mem::take(&mut current));
            }
        }
        if !current.is_empty() {
            out.push(current);
        }
        out
    }

    /// Whether this curve is a reference (drawn dashed).
    pub fn is_reference(&self) -> bool {
        self.label.ends_with(" ref")
    }
}

/// One sub-plot of Figure 9: a few curves against time sharing a y axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Subplot {
    /// The panel (arm) this sub-plot belongs to.
    pub panel: Panel,
    /// Sub-plot caption, e.g. `Position`.
    pub title: String,
    /// y-axis label with units, e.g. `θ1 [deg]`.
    pub y_label: String,
    /// The curves, in legend order.
    pub series: Vec<Series>,
}

/// x-axis label of every sub-plot.
pub const TIME_LABEL: &str = "t [s]";

/// The data series behind each sub-plot of Figure 9, after unit conversion
/// (rad→deg, m→mm, m/s→dm/s, Pa→bar).
///
/// Returns six sub-plots: for [`Panel::FirstArm`] then [`Panel::LinearArm`], the position with its
/// reference, the valve command with the velocity, and the two chamber pressures.
/// Errors if a needed column (see [`FIG9_COLUMNS`]) is missing, naming all missing ones,
/// or if the table has no samples.
pub fn fig9_series(table: &RunTable) -> Result<Vec<Subplot>, PlotError> {
    let cols = table.require(&FIG9_COLUMNS)?;
    if table.is_empty() {
        return Err(PlotError::NoSamples {
            origin: table.origin().to_string(),
        });
    }
    let t = cols[0];
    let col = |name: &str| cols[FIG9_COLUMNS.iter().position(|c| *c == name).expect("known")];
    let series = |label: &str, unit: &str, name: &str, scale: f64| Series {
        label: label.to_string(),
        unit: unit.to_string(),
        points: t.iter().zip(col(name)).map(|(&t, &y)| (t, y * scale)).collect(),
    };

    Ok(vec![
        Subplot {
            panel: Panel::FirstArm,
            title: "Joint angle".into(),
            y_label: "θ1 [deg]".into(),
            series: vec![
                series("θ1 ref", "deg", "theta1_ref", DEG_PER_RAD),
                series("θ1", "deg", "theta1", DEG_PER_RAD),
            ],
        },
        Subplot {
            panel: Panel::FirstArm,
            title: "Valve command and angular velocity".into(),
            y_label: "u1 [-], ω1 [rad/s]".into(),
            series: vec![series("u1", "-", "u1", 1.0), series("ω1", "rad/s", "omega1", 1.0)],
        },
        Subplot {
            panel: Panel::FirstArm,
            title: "Chamber pressures".into(),
            y_label: "p1A, p1B [bar]".into(),
            series: vec![
                series("p1A", "bar", "p1a", BAR_PER_PA),
                series("p1B", "bar", "p1b", BAR_PER_PA),
            ],
        },
        Subplot {
            panel: Panel::LinearArm,
            title: "Piston position".into(),
            y_label: "xp [mm]".into(),
            series: vec![
                series("xp ref", "mm", "xp_ref", MM_PER_M),
                series("xp", "mm", "xp", MM_PER_M),
            ],
        },
        Subplot {
            panel: Panel::LinearArm,
            title: "Valve command and piston velocity".into(),
            y_label: "u3 [-], vp [dm/s]".into(),
            series: vec![
                series("u3", "-", "u3", 1.0),
                series("vp", "dm/s", "vp", DMPS_PER_MPS),
            ],
        },
        Subplot {
            panel: Panel::LinearArm,
            title: "Chamber pressures".into(),
            y_label: "p3A, p3B [bar]".into(),
            series: vec![
                series("p3A", "bar", "p3a", BAR_PER_PA),
                series("p3B", "bar", "p3b", BAR_PER_PA),
            ],
        },
    ])
}
