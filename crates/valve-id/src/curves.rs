//! The static characteristics report: the data behind each plot as [`DataTable`]s (SI units),
//! and the PNG/SVG figures drawn from them (display units: L/min, bar).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use hydrohil_model::{Valve, ValveDataSheet};

use crate::bode::BodeCurve;
use crate::chart::{Line, Marker, Panel, short, write_figure};
use crate::datasheet::NullFigures;
use crate::statics::{blocked_ports, blocked_pressure_plain, load_flow, no_load_flow};

const LPM: f64 = 60e3;

/// A numeric table with named columns, written as CSV.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DataTable {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl DataTable {
    /// An empty table with these columns.
    pub fn new<S: Into<String>>(columns: impl IntoIterator<Item = S>) -> Self {
        DataTable {
            columns: columns.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// The values of column `name`, if present.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// Pairs `(x, y)` of two columns (empty if either is missing).
    pub fn xy(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        match (self.column(x), self.column(y)) {
            (Some(a), Some(b)) => a.into_iter().zip(b).collect(),
            _ => Vec::new(),
        }
    }

    /// CSV text (header, then shortest round-trip numbers; NaN as `NaN`).
    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// Parses what [`DataTable::to_csv`] writes.
    pub fn from_csv(text: &str) -> anyhow::Result<Self> {
        let mut lines = text.lines();
        let header = lines.next().context("empty table")?;
        let mut t = DataTable::new(header.split(','));
        for (i, l) in lines.enumerate() {
            let row: Result<Vec<f64>, _> = l.split(',').map(|f| f.trim().parse::<f64>()).collect();
            let row = row.with_context(|| format!("line {}: not a number", i + 2))?;
            anyhow::ensure!(row.len() == t.columns.len(), "line {}: wrong field count", i + 2);
            t.rows.push(row);
        }
        Ok(t)
    }

    /// Reads a CSV file written by [`DataTable::write_csv`].
    pub fn read_csv(path: &Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
        Self::from_csv(&text).with_context(|| path.display().to_string())
    }

    /// Writes the CSV file.
    pub fn write_csv(&self, path: &Path) -> anyhow::Result<()> {
        std::fs::write(path, self.to_csv()).with_context(|| format!("{}: cannot write", path.display()))
    }
}

/// What the static report is computed for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvesInput {
    /// The valve.
    pub valve: Valve,
    /// Supply pressure Ps for the flow, pressure and leakage curves [Pa].
    pub supply: f64,
    /// The data sheet the valve was fitted from, if any: its figures are overlaid.
    pub datasheet: Option<ValveDataSheet>,
    /// Number of spool positions on [−1, 1] (made odd so that 0 is one of them).
    pub n: usize,
}

/// A data-sheet figure overlaid on a plot (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerRow {
    /// The plot (file stem) it belongs to.
    pub plot: String,
    /// What it is.
    pub label: String,
    /// Spool position.
    pub x: f64,
    /// Value, in the unit of the plot's CSV column.
    pub y: f64,
}

/// The load pressures of the flow curves, as fractions of Ps.
pub const LOAD_RATIOS: [f64; 6] = [-0.5, -0.25, 0.0, 0.25, 0.5, 0.75];

/// Column name of the flow curve at load pressure `r·Ps`.
pub fn load_column(r: f64) -> String {
    format!("qa_pl_{r:+.2}ps")
}

/// The data of the static report.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticCurves {
    /// `xs, ap, an` [m³ s⁻¹ Pa^-½].
    pub sections: DataTable,
    /// `xs`, one `qa_pl_±r.rrps` column per load ratio (flow into A at load `pA − pB = r·Ps`,
    /// `pA + pB = Ps`) and, with a data sheet, `qa_noload_dpn` (no-load flow at Δpn per edge) [m³/s].
    pub flow: DataTable,
    /// `xs, pa, pb, pa_plain, dpl_over_ps, dpl_over_ps_plain, kp0_line` over [−1, 1]:
    /// blocked-port pressures [Pa] (regularised model, and the plain-root `Ps·Ap²/(Ap²+An²)`),
    /// relative load pressure `(pA − pB)/Ps` and the null slope line `Kp0·xs`.
    pub pressure: DataTable,
    /// The same columns over `|xs| ≤ min(1, 3/Kp0)`.
    pub pressure_zoom: DataTable,
    /// `xs, qs_at_pl, qs_at_ps`: blocked-port leakage [m³/s] at the leakage-test supply pL (the
    /// data sheet's, else Ps) and at Ps.
    pub leakage: DataTable,
    /// Data-sheet points overlaid on the plots.
    pub markers: Vec<MarkerRow>,
    /// Null figures of the valve (at Ps, leakage at pL).
    pub figures: NullFigures,
}

fn positions(n: usize, half_width: f64) -> Vec<f64> {
    let n = (n.max(3) / 2) * 2 + 1;
    (0..n)
        .map(|i| half_width * (-1.0 + 2.0 * i as f64 / (n - 1) as f64))
        .collect()
}

fn pressure_table(input: &CurvesInput, kp0: f64, half_width: f64) -> DataTable {
    let (v, ps) = (&input.valve, input.supply);
    let mut t = DataTable::new([
        "xs",
        "pa",
        "pb",
        "pa_plain",
        "dpl_over_ps",
        "dpl_over_ps_plain",
        "kp0_line",
    ]);
    for x in positions(input.n, half_width) {
        let b = blocked_ports(v, x, ps);
        let pa_plain = blocked_pressure_plain(v, x, ps);
        let pb_plain = blocked_pressure_plain(v, -x, ps);
        t.rows.push(vec![
            x,
            b.pa,
            b.pb,
            pa_plain,
            (b.pa - b.pb) / ps,
            (pa_plain - pb_plain) / ps,
            kp0 * x,
        ]);
    }
    t
}

/// Computes the static characteristics of the valve.
pub fn static_curves(input: &CurvesInput) -> StaticCurves {
    let v = &input.valve;
    let k = &v.sections;
    let ps = input.supply;
    let pl = input.datasheet.map(|d| d.leakage_supply_pressure).unwrap_or(ps);
    let figures = NullFigures::of(k, ps, pl);
    let xs = positions(input.n, 1.0);

    let mut sections = DataTable::new(["xs", "ap", "an"]);
    for &x in &xs {
        sections.rows.push(vec![x, k.ap(x), k.an(x)]);
    }

    let mut cols: Vec<String> = vec!["xs".into()];
    cols.extend(LOAD_RATIOS.iter().map(|&r| load_column(r)));
    if input.datasheet.is_some() {
        cols.push("qa_noload_dpn".into());
    }
    let mut flow = DataTable::new(cols);
    for &x in &xs {
        let mut row = vec![x];
        row.extend(LOAD_RATIOS.iter().map(|&r| load_flow(v, x, ps, r * ps)));
        if let Some(ds) = &input.datasheet {
            row.push(no_load_flow(v, x, ds.nominal_pressure_drop));
        }
        flow.rows.push(row);
    }

    let pressure = pressure_table(input, figures.kp0, 1.0);
    let pressure_zoom = pressure_table(input, figures.kp0, (3.0 / figures.kp0).min(1.0));

    let mut leakage = DataTable::new(["xs", "qs_at_pl", "qs_at_ps"]);
    for &x in &xs {
        leakage
            .rows
            .push(vec![x, blocked_ports(v, x, pl).qs, blocked_ports(v, x, ps).qs]);
    }

    let mut markers = Vec::new();
    let mut mark = |plot: &str, label: String, x: f64, y: f64| {
        markers.push(MarkerRow {
            plot: plot.into(),
            label,
            x,
            y,
        })
    };
    if let Some(ds) = &input.datasheet {
        mark("sections", "Ap(0) = QL/√(2·pL)".into(), 0.0, ds.null_section());
        mark("sections", "Ap(1) = Qn/√Δpn".into(), 1.0, ds.full_section());
        mark(
            "flow",
            format!(
                "Qn at Δpn = {} bar per edge",
                short(ds.nominal_pressure_drop * 1e-5)
            ),
            1.0,
            ds.nominal_flow,
        );
        mark(
            "leakage",
            format!("QL at pL = {} bar", short(ds.leakage_supply_pressure * 1e-5)),
            0.0,
            ds.leakage_flow,
        );
    } else {
        mark("sections", "Ap(0)".into(), 0.0, figures.ap0);
        mark(
            "leakage",
            format!("QL at {} bar", short(pl * 1e-5)),
            0.0,
            figures.ql,
        );
    }
    mark("pressure_zoom", "null (slope Kp0)".into(), 0.0, 0.0);

    StaticCurves {
        sections,
        flow,
        pressure,
        pressure_zoom,
        leakage,
        markers,
        figures,
    }
}

fn scaled(pts: Vec<(f64, f64)>, f: f64) -> Vec<(f64, f64)> {
    pts.into_iter().map(|(x, y)| (x, y * f)).collect()
}

fn markers_for(c: &StaticCurves, plot: &str, f: f64) -> Vec<Marker> {
    c.markers
        .iter()
        .filter(|m| m.plot == plot)
        .map(|m| Marker {
            label: m.label.clone(),
            x: m.x,
            y: m.y * f,
        })
        .collect()
}

fn markers_csv(markers: &[MarkerRow]) -> String {
    let mut s = String::from("plot,label,x,y\n");
    for m in markers {
        let _ = writeln!(
            s,
            "{},\"{}\",{:e},{:e}",
            m.plot,
            m.label.replace('"', "'"),
            m.x,
            m.y
        );
    }
    s
}

/// Writes the static report into `dir` (created if needed): `sections`, `flow`, `pressure`
/// (full range and zoom), `leakage` as PNG + SVG, their data as CSV (`sections.csv`,
/// `flow.csv`, `pressure.csv`, `pressure_zoom.csv`, `leakage.csv`, `markers.csv`), SI units.
/// Returns the files written.
pub fn write_static_report(
    c: &StaticCurves,
    input: &CurvesInput,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let mut files = Vec::new();
    for (name, t) in [
        ("sections", &c.sections),
        ("flow", &c.flow),
        ("pressure", &c.pressure),
        ("pressure_zoom", &c.pressure_zoom),
        ("leakage", &c.leakage),
    ] {
        let p = dir.join(format!("{name}.csv"));
        t.write_csv(&p)?;
        files.push(p);
    }
    let p = dir.join("markers.csv");
    std::fs::write(&p, markers_csv(&c.markers)).with_context(|| format!("{}: cannot write", p.display()))?;
    files.push(p);

    let ps_bar = input.supply * 1e-5;
    let ps_txt = short(ps_bar);
    let x_label = "spool position xs [-]";

    let mut sec = Panel::new(
        "Pseudo-sections Ap(x) = k1·x + k2 + √(k3·x² + k4·x + k5), An(x) = Ap(−x)",
        x_label,
        "pseudo-section [m³ s⁻¹ Pa^-½]",
    );
    sec.y_log = true;
    sec.lines.push(Line::new("Ap(xs)", c.sections.xy("xs", "ap")));
    sec.lines.push(Line::new("An(xs)", c.sections.xy("xs", "an")));
    sec.markers = markers_for(c, "sections", 1.0);
    files.extend(write_figure(
        &dir.join("sections"),
        "Valve pseudo-sections",
        &[sec],
        (1, 1),
        (1100, 800),
    )?);

    let mut fl = Panel::new(
        format!("Flow into port A at Ps = {ps_txt} bar, pA + pB = Ps"),
        x_label,
        "QA [L/min]",
    );
    for &r in &LOAD_RATIOS {
        fl.lines.push(Line::new(
            format!("pL = pA − pB = {:+.0} bar", r * ps_bar),
            scaled(c.flow.xy("xs", &load_column(r)), LPM),
        ));
    }
    if let Some(ds) = &input.datasheet {
        fl.lines.push(
            Line::new(
                format!(
                    "no load, Δpn = {} bar per edge (supply 2·Δpn)",
                    short(ds.nominal_pressure_drop * 1e-5)
                ),
                scaled(c.flow.xy("xs", "qa_noload_dpn"), LPM),
            )
            .dashed(),
        );
    }
    fl.markers = markers_for(c, "flow", LPM);
    files.extend(write_figure(
        &dir.join("flow"),
        "Flow vs spool position at several load pressures",
        &[fl],
        (1, 1),
        (1100, 800),
    )?);

    let pressure_panel = |t: &DataTable, title: String, zoom: bool| {
        let mut p = Panel::new(title, x_label, "ΔpL/Ps = (pA − pB)/Ps [-]");
        p.lines
            .push(Line::new("blocked ports (model)", t.xy("xs", "dpl_over_ps")));
        p.lines.push(
            Line::new(
                "plain root: (Ap² − An²)/(Ap² + An²)",
                t.xy("xs", "dpl_over_ps_plain"),
            )
            .dashed(),
        );
        let kp = t
            .xy("xs", "kp0_line")
            .into_iter()
            .map(|(x, y)| (x, if y.abs() <= 1.1 { y } else { f64::NAN }))
            .collect();
        p.lines
            .push(Line::new(format!("Kp0·xs, Kp0 = {}", short(c.figures.kp0)), kp).dashed());
        if zoom {
            p.markers = markers_for(c, "pressure_zoom", 1.0);
        }
        p.y_range = Some((-1.15, 1.4));
        p
    };
    let zoom_w = (3.0 / c.figures.kp0).min(1.0);
    files.extend(write_figure(
        &dir.join("pressure"),
        &format!("Blocked-port load pressure gain at Ps = {ps_txt} bar"),
        &[
            pressure_panel(&c.pressure, "full stroke".into(), false),
            pressure_panel(
                &c.pressure_zoom,
                format!("near null, |xs| ≤ {}", short(zoom_w)),
                true,
            ),
        ],
        (1, 2),
        (1600, 750),
    )?);

    let mut lk = Panel::new(
        "Leakage with both ports blocked, Qs = Ap·f(Ps − pA) + An·f(Ps − pB)",
        x_label,
        "Qs [L/min]",
    );
    lk.lines.push(Line::new(
        format!(
            "supply {} bar (leakage test)",
            short(c.figures.leakage_supply * 1e-5)
        ),
        scaled(c.leakage.xy("xs", "qs_at_pl"), LPM),
    ));
    lk.lines.push(
        Line::new(
            format!("supply Ps = {ps_txt} bar"),
            scaled(c.leakage.xy("xs", "qs_at_ps"), LPM),
        )
        .dashed(),
    );
    lk.markers = markers_for(c, "leakage", LPM);
    files.extend(write_figure(
        &dir.join("leakage"),
        "Leakage vs spool position",
        &[lk],
        (1, 1),
        (1100, 800),
    )?);
    Ok(files)
}

/// The Bode data in long form: `amplitude, frequency_hz, gain_db, phase_deg`.
pub fn bode_table(curves: &[BodeCurve]) -> DataTable {
    let mut t = DataTable::new(["amplitude", "frequency_hz", "gain_db", "phase_deg"]);
    for c in curves {
        for p in &c.points {
            t.rows
                .push(vec![c.amplitude, p.frequency, p.gain_db, p.phase_deg]);
        }
    }
    t
}

/// Writes `bode.csv`, `bode.png` and `bode.svg` into `dir`; `natural_frequency` [Hz] is marked.
pub fn write_bode_report(
    curves: &[BodeCurve],
    natural_frequency: f64,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let p = dir.join("bode.csv");
    bode_table(curves).write_csv(&p)?;
    let mut files = vec![p];
    let label = |c: &BodeCurve| format!("A = {} % of stroke", short(c.amplitude * 100.0));
    // earlier (smaller-amplitude) curves wider, so coinciding linear curves stay visible
    let n = curves.len() as u32;
    let mut gain = Panel::new("Amplitude ratio |Xs1|/A", "frequency [Hz]", "gain [dB]");
    gain.x_log = true;
    let mut phase = Panel::new("Phase of Xs1 against u", "frequency [Hz]", "phase [deg]");
    phase.x_log = true;
    for (i, c) in curves.iter().enumerate() {
        let w = 2 + 2 * (n - 1 - i as u32).min(3);
        gain.lines.push(
            Line::new(
                label(c),
                c.points.iter().map(|p| (p.frequency, p.gain_db)).collect(),
            )
            .width(w),
        );
        phase.lines.push(
            Line::new(
                label(c),
                c.points.iter().map(|p| (p.frequency, p.phase_deg)).collect(),
            )
            .width(w),
        );
    }
    phase.markers.push(Marker {
        label: format!("fn = {} Hz, −90° (linear model)", short(natural_frequency)),
        x: natural_frequency,
        y: -90.0,
    });
    files.extend(write_figure(
        &dir.join("bode"),
        "Spool frequency response (non-linear model, first harmonic)",
        &[gain, phase],
        (2, 1),
        (1100, 1100),
    )?);
    Ok(files)
}
