//! `hydrohil fmu`: the plant as an FMI 2.0 / 3.0 co-simulation FMU (docs/fmu.md).

use anyhow::Context;
use hydrohil_fmu::{FmiVersion, FmuConfig};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct FmuArgs {
    /// Plant file whose values become the FMU's parameter start values.
    #[arg(long, default_value = "plants/scara.toml")]
    pub plant: PathBuf,
    /// FMI version: 3 (FMI 3.0) or 2 (FMI 2.0).
    #[arg(long, default_value = "3", value_parser = ["2", "3"])]
    pub fmi: String,
    /// Internal RK4 step, the start value of the `solver.step` parameter [s].
    #[arg(long, default_value_t = hydrohil_fmu::DEFAULT_STEP)]
    pub step: f64,
    /// Override a plant key before export, e.g. --set arm.m2=40 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The FMU file to write.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: FmuArgs) -> anyhow::Result<()> {
    let overrides = a
        .set
        .iter()
        .map(|s| hydrohil_config::Override::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(o) = overrides
        .iter()
        .find(|o| o.target != hydrohil_config::Target::Plant)
    {
        anyhow::bail!(
            "--set {}: only plant keys can be set here (use --step for the solver step)",
            o.text
        );
    }
    let params = hydrohil_config::load_plant(&a.plant, &overrides)?;
    if !(a.step.is_finite() && (1e-6..=0.1).contains(&a.step)) {
        anyhow::bail!("--step {}: must be a step in [1e-6, 0.1] s", a.step);
    }
    let cfg = FmuConfig::from_params(&params, a.step).map_err(|e| anyhow::anyhow!("{e}"))?;
    let version = if a.fmi == "2" {
        FmiVersion::Fmi2
    } else {
        FmiVersion::Fmi3
    };
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    hydrohil_fmu::write_fmu(version, &cfg, &a.out).with_context(|| format!("{}", a.out.display()))?;
    println!(
        "wrote {} (FMI {}, co-simulation, x86_64 Linux; parameters from {}, solver.step = {} s)",
        a.out.display(),
        if version == FmiVersion::Fmi2 { "2.0" } else { "3.0" },
        a.plant.display(),
        a.step
    );
    Ok(())
}
