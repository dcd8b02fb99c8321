//! `hydrohil io`: real I/O hardware. `hydrohil io probe DEVICE` lists a Comedi device's
//! driver, board, subdevices, channels and ranges (docs/hardware.md); it needs a build
//! with the cargo feature `comedi` (libcomedi).

#[derive(clap::Args)]
pub struct IoArgs {
    #[command(subcommand)]
    pub cmd: IoCmd,
}

#[derive(clap::Subcommand)]
pub enum IoCmd {
    /// List a Comedi device's subdevices, channels and ranges (e.g. /dev/comedi0); the
    /// subdevice, channel and range indices are what an [io] channel names.
    Probe {
        /// The device, e.g. /dev/comedi0.
        device: String,
    },
}

pub fn run(a: IoArgs) -> anyhow::Result<()> {
    match a.cmd {
        IoCmd::Probe { device } => probe(&device),
    }
}

#[cfg(feature = "comedi")]
fn probe(device: &str) -> anyhow::Result<()> {
    let dev = hydrohil_comedi::device::Device::open(device)?;
    print!("{}", dev.info());
    Ok(())
}

#[cfg(not(feature = "comedi"))]
fn probe(device: &str) -> anyhow::Result<()> {
    anyhow::bail!(
        "cannot probe {device}: this hydrohil was built without Comedi support; install libcomedi-dev and build with `cargo build --release --features comedi` (docs/hardware.md)"
    )
}
