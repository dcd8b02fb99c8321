//! `hydrohil valve ...` as a stand-alone program, until the `hydrohil` binary wires it in:
//! `cargo run -p hydrohil-valve-id --example valve -- fit --nominal-flow 4L/min@35bar ...`

use clap::Parser;

/// Valve identification (the `hydrohil valve` subcommands).
#[derive(Parser)]
#[command(name = "hydrohil valve")]
struct Cli {
    #[command(flatten)]
    valve: hydrohil_valve_id::cli::ValveArgs,
}

fn main() -> anyhow::Result<()> {
    hydrohil_valve_id::cli::run(Cli::parse().valve)
}
