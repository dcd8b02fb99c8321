//! `hydrohil plot`: re-plot a run.csv.

use anyhow::Context;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct PlotArgs {
    /// The run.csv to plot.
    pub csv: PathBuf,
    /// Output file; .png or .svg.
    #[arg(long)]
    pub out: PathBuf,
    /// Figure title.
    #[arg(long)]
    pub title: Option<String>,
}

pub fn run(a: PlotArgs) -> anyhow::Result<()> {
    let table = hydrohil_plot::RunTable::from_csv_path(&a.csv)?;
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    hydrohil_plot::plot_fig9(&table, &a.out, a.title.as_deref())?;
    println!("wrote {}", a.out.display());
    Ok(())
}
