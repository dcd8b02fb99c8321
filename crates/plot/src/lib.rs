//! Reads the hydrohil simulator's `run.csv` output and draws the paper's Figure 9
//! ("Hardware-in-the-loop experiment with PD position control") to PNG or SVG.
//!
//! * [`RunTable`] reads the CSV into columns found by header name.
//! * [`fig9_series`] returns the data behind every sub-plot, already converted to display
//!   units (rad→deg, m→mm, m/s→dm/s, Pa→bar), so it can be tested without looking at pixels.
//! * [`plot_fig9`] draws exactly those series with `plotters`. Text is rendered with an
//!   embedded copy of DejaVu Sans, so no system fonts or fontconfig are needed.
//!
//! ```no_run
//! use std::path::Path;
//! let table = hydrohil_plot::RunTable::from_csv_path(Path::new("run.csv"))?;
//! hydrohil_plot::plot_fig9(&table, Path::new("fig9.png"), None)?;
//! # Ok::<(), hydrohil_plot::PlotError>(())
//! ```
#![deny(missing_docs)]

mod draw;
mod error;
mod fig9;
mod table;

pub use draw::{EMBEDDED_FONT_FAMILY, FIG9_DEFAULT_TITLE, FIG9_SIZE, plot_fig9, register_embedded_font};
pub use error::PlotError;
pub use fig9::{
    BAR_PER_PA, DEG_PER_RAD, DMPS_PER_MPS, FIG9_COLUMNS, MM_PER_M, Panel, Series, Subplot, TIME_LABEL,
    fig9_series,
};
pub use table::{RUN_CSV_COLUMNS, RunTable};
