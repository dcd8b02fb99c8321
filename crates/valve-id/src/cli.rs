//! The `hydrohil valve ...` subcommands. Wire them into the binary with
//! `Valve(hydrohil_valve_id::cli::ValveArgs)` in its subcommand enum and
//! `hydrohil_valve_id::cli::run(args)`.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use hydrohil_model::{PlantParams, SpoolParams, Valve, ValveDataSheet};

use crate::bode::{BodeOptions, frequency_response};
use crate::curves::{CurvesInput, static_curves, write_bode_report, write_static_report};
use crate::fit::{DataSheetText, FitInputs, fit_error, fit_valve};
use crate::plant::load_plant_valve;
use crate::units::{parse_number, parse_pressure};

/// `hydrohil valve`: identify the valve and check its characteristics.
#[derive(Debug, clap::Args)]
pub struct ValveArgs {
    #[command(subcommand)]
    cmd: ValveCmd,
}

#[derive(Debug, clap::Subcommand)]
enum ValveCmd {
    /// Fit k1..k5 from data-sheet figures, or by least squares from measured points (--points).
    Fit(FitArgs),
    /// Write the static characteristics (and the spool frequency response) as PNG, SVG and CSV.
    Curves(CurvesArgs),
    /// Write the spool frequency response (non-linear model) as PNG, SVG and CSV.
    Bode(BodeArgs),
}

/// Data-sheet figures, with units.
#[derive(Debug, Clone, Default, clap::Args)]
struct DataSheetFlags {
    /// Nominal flow at full stroke and its pressure drop per control edge, e.g. 4L/min@35bar.
    #[arg(long, value_name = "FLOW@DP")]
    nominal_flow: Option<String>,
    /// Null leakage (centred, ports blocked) and its supply pressure, e.g. 0.1L/min@100bar.
    #[arg(long, value_name = "FLOW@P")]
    leakage: Option<String>,
    /// Relative pressure gain at null Kp0 = d(ΔpL/Ps)/dxs, e.g. 100.
    #[arg(long, value_name = "KP0")]
    pressure_gain: Option<String>,
    /// Slope of the closing orifice's asymptote [m³ s⁻¹ Pa^-½] (default 0).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    closed_slope: Option<String>,
    /// Residual section of a fully closed orifice relative to Ap(0) (default 0.1).
    #[arg(long, value_name = "R")]
    closed_ratio: Option<String>,
}

impl DataSheetFlags {
    fn text(&self) -> DataSheetText {
        DataSheetText {
            nominal_flow: self.nominal_flow.clone(),
            leakage: self.leakage.clone(),
            pressure_gain: self.pressure_gain.clone(),
            closed_slope: self.closed_slope.clone(),
            closed_ratio: self.closed_ratio.clone(),
        }
    }

    /// The data sheet, if any flag is given (then the three figures are required).
    fn datasheet(&self) -> anyhow::Result<Option<ValveDataSheet>> {
        self.text().datasheet()
    }
}

#[derive(Debug, clap::Args)]
struct FitArgs {
    #[command(flatten)]
    datasheet: DataSheetFlags,
    /// CSV of measured static points (columns kind,xs,dp,value); the data-sheet figures, if
    /// given too, are an extra starting point.
    #[arg(long, value_name = "FILE.csv")]
    points: Option<PathBuf>,
    /// Supply pressure Ps: for Kq0, and the default dp of pressure/leakage points.
    #[arg(long, value_name = "P", default_value = "140bar")]
    supply: String,
    /// Transition pressure Δp_tr of the regularised orifice root used by the points fit.
    #[arg(long, value_name = "P", default_value = "0.1bar")]
    transition_pressure: String,
    /// Write the TOML for the plant file here.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

#[derive(Debug, Clone, clap::Args)]
struct SpoolFlags {
    /// Command amplitudes in % of full stroke, comma-separated.
    #[arg(long, value_name = "LIST", default_value = "5,25,100")]
    amplitudes: String,
    /// Lowest frequency [Hz].
    #[arg(long, value_name = "HZ", default_value_t = 1.0)]
    f_min: f64,
    /// Highest frequency [Hz].
    #[arg(long, value_name = "HZ", default_value_t = 500.0)]
    f_max: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, value_name = "N", default_value_t = 40)]
    frequencies: usize,
    /// Override the spool's natural frequency fn [Hz].
    #[arg(long, value_name = "HZ")]
    natural_frequency: Option<f64>,
    /// Override the spool's damping ratio ζ.
    #[arg(long, value_name = "ZETA")]
    damping: Option<f64>,
    /// Override the spool's velocity limit Lv [1/s].
    #[arg(long, value_name = "LV")]
    velocity_limit: Option<f64>,
    /// Override the spool's acceleration limit La [1/s²].
    #[arg(long, value_name = "LA")]
    acceleration_limit: Option<f64>,
}

impl SpoolFlags {
    fn apply(&self, mut s: SpoolParams) -> anyhow::Result<(SpoolParams, BodeOptions)> {
        if let Some(v) = self.natural_frequency {
            s.natural_frequency = v;
        }
        if let Some(v) = self.damping {
            s.damping = v;
        }
        if let Some(v) = self.velocity_limit {
            s.velocity_limit = v;
        }
        if let Some(v) = self.acceleration_limit {
            s.acceleration_limit = v;
        }
        for (name, v) in [
            ("natural frequency", s.natural_frequency),
            ("damping", s.damping),
            ("velocity limit", s.velocity_limit),
            ("acceleration limit", s.acceleration_limit),
        ] {
            if !(v.is_finite() && v > 0.0) {
                bail!("spool {name} = {v} must be a finite number > 0");
            }
        }
        let amplitudes = self
            .amplitudes
            .split(',')
            .map(|a| {
                let v = parse_number("--amplitudes", a)?;
                if !(v > 0.0 && v <= 100.0) {
                    bail!("--amplitudes: {v} % is not in (0, 100]");
                }
                Ok(v / 100.0)
            })
            .collect::<anyhow::Result<Vec<f64>>>()?;
        if !(self.f_min > 0.0 && self.f_max > self.f_min && self.frequencies >= 2) {
            bail!("need 0 < --f-min < --f-max and --frequencies ≥ 2");
        }
        let opts = BodeOptions {
            amplitudes,
            f_min: self.f_min,
            f_max: self.f_max,
            n_freq: self.frequencies,
            ..BodeOptions::default()
        };
        Ok((s, opts))
    }
}

#[derive(Debug, clap::Args)]
struct CurvesArgs {
    /// Plant file whose [valve] (and [supply]) tables to use.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["nominal_flow", "leakage", "pressure_gain", "closed_slope", "closed_ratio"])]
    plant: Option<PathBuf>,
    #[command(flatten)]
    datasheet: DataSheetFlags,
    /// Supply pressure Ps (default: the plant file's, else 140bar).
    #[arg(long, value_name = "P")]
    supply: Option<String>,
    /// Transition pressure Δp_tr (default: the plant file's, else 0.1bar).
    #[arg(long, value_name = "P")]
    transition_pressure: Option<String>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Number of spool positions on [-1, 1].
    #[arg(long, value_name = "N", default_value_t = 401)]
    positions: usize,
    /// Skip the spool frequency response.
    #[arg(long)]
    no_bode: bool,
    #[command(flatten)]
    spool: SpoolFlags,
}

#[derive(Debug, clap::Args)]
struct BodeArgs {
    /// Plant file whose [valve.spool] table to use (default: MODEL.md's spool).
    #[arg(long, value_name = "FILE")]
    plant: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    spool: SpoolFlags,
}

/// Runs a `hydrohil valve` subcommand.
pub fn run(args: ValveArgs) -> anyhow::Result<()> {
    match args.cmd {
        ValveCmd::Fit(a) => fit(a),
        ValveCmd::Curves(a) => curves(a),
        ValveCmd::Bode(a) => bode(a),
    }
}

fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn fit(a: FitArgs) -> anyhow::Result<()> {
    let f = fit_valve(&FitInputs {
        datasheet: a.datasheet.text(),
        points: a.points.clone(),
        supply: a.supply.clone(),
        transition_pressure: a.transition_pressure.clone(),
    })?;
    print!("{}", f.report);
    match &a.out {
        Some(out) => write_text(out, &f.toml)?,
        None => println!("\n{}", f.toml),
    }
    Ok(())
}

fn curves(a: CurvesArgs) -> anyhow::Result<()> {
    let defaults = PlantParams::default();
    let (sections, datasheet, mut supply, mut tr, spool) = match &a.plant {
        Some(p) => {
            let v = load_plant_valve(p)?;
            (
                v.sections,
                v.params.datasheet,
                v.supply.map(|s| s.pressure).unwrap_or(defaults.supply.pressure),
                v.params.transition_pressure,
                v.params.spool,
            )
        }
        None => {
            let ds = a.datasheet.datasheet()?.ok_or_else(|| {
                anyhow!(
                    "give --plant FILE or the data-sheet figures (--nominal-flow, --leakage, --pressure-gain)"
                )
            })?;
            (
                ds.fit().map_err(fit_error)?,
                Some(ds),
                defaults.supply.pressure,
                defaults.valve.transition_pressure,
                defaults.valve.spool,
            )
        }
    };
    if let Some(s) = &a.supply {
        supply = parse_pressure("--supply", s)?;
    }
    if let Some(s) = &a.transition_pressure {
        tr = parse_pressure("--transition-pressure", s)?;
    }
    let input = CurvesInput {
        valve: Valve {
            sections,
            transition_pressure: tr,
        },
        supply,
        datasheet,
        n: a.positions,
    };
    let c = static_curves(&input);
    print!("{}", crate::datasheet::sections_report(&sections));
    print!("{}", c.figures.report());
    let mut files = write_static_report(&c, &input, &a.out)?;
    if !a.no_bode {
        files.extend(run_bode(spool, &a.spool, &a.out)?);
    }
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

fn run_bode(spool: SpoolParams, flags: &SpoolFlags, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let (spool, opts) = flags.apply(spool)?;
    if !spool.enabled {
        println!("note: spool dynamics are disabled in the plant file (xs = clamp(u)): the response is flat");
    }
    let curves = frequency_response(&spool, &opts);
    for c in &curves {
        let bw = c
            .bandwidth_3db()
            .map(|f| format!("{f:.1} Hz"))
            .unwrap_or_else(|| format!("> {} Hz", opts.f_max));
        let p90 = c
            .phase_90()
            .map(|f| format!("{f:.1} Hz"))
            .unwrap_or_else(|| format!("> {} Hz", opts.f_max));
        println!(
            "spool, amplitude {} %: -3 dB at {bw}, -90° at {p90}",
            crate::chart::short(c.amplitude * 100.0)
        );
    }
    write_bode_report(&curves, spool.natural_frequency, out)
}

fn bode(a: BodeArgs) -> anyhow::Result<()> {
    let spool = match &a.plant {
        Some(p) => load_plant_valve(p)?.params.spool,
        None => PlantParams::default().valve.spool,
    };
    for f in run_bode(spool, &a.spool, &a.out)? {
        println!("wrote {}", f.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Top {
        #[command(subcommand)]
        cmd: TopCmd,
    }

    #[derive(Debug, clap::Subcommand)]
    enum TopCmd {
        Valve(ValveArgs),
    }

    fn parse(args: &[&str]) -> Result<ValveArgs, clap::Error> {
        let mut v = vec!["hydrohil", "valve"];
        v.extend_from_slice(args);
        Top::try_parse_from(v).map(|t| match t.cmd {
            TopCmd::Valve(a) => a,
        })
    }

    #[test]
    fn command_line_is_consistent() {
        use clap::CommandFactory;
        Top::command().debug_assert();
        let a = parse(&[
            "fit",
            "--nominal-flow",
            "4L/min@35bar",
            "--leakage",
            "0.1L/min@100bar",
            "--pressure-gain",
            "100",
            "--closed-slope",
            "-1e-12",
        ])
        .unwrap();
        let ValveCmd::Fit(f) = a.cmd else { panic!() };
        let ds = f.datasheet.datasheet().unwrap().unwrap();
        assert_eq!(ds.pressure_gain, 100.0);
        assert_eq!(ds.closed_slope, -1e-12);
        assert_eq!(ds.closed_ratio, 0.1);
        let e = parse(&[
            "curves",
            "--plant",
            "p.toml",
            "--leakage",
            "1L/min@1bar",
            "--out",
            "d",
        ])
        .unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::ArgumentConflict);
    }

    #[test]
    fn missing_and_bad_data_sheet_flags_are_named() {
        let f = DataSheetFlags {
            nominal_flow: Some("4L/min@35bar".into()),
            ..Default::default()
        };
        let e = f.datasheet().unwrap_err().to_string();
        assert!(e.contains("--leakage is required"), "{e}");
        let f = DataSheetFlags {
            nominal_flow: Some("4 L/min at 35 bar".into()),
            leakage: Some("0.1L/min@100bar".into()),
            pressure_gain: Some("100".into()),
            ..Default::default()
        };
        let e = f.datasheet().unwrap_err().to_string();
        assert!(e.contains("--nominal-flow") && e.contains("'@'"), "{e}");
    }
}
