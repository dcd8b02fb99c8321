//! `hydrohil controller pd`: the controller under test, a separate process speaking the
//! hydrohil-rt protocol over UDP (docs/protocol.md). It is the stand-in for the paper's
//! op-amp PD boards and the template for your own controller (docs/hil.md).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::ScenarioArgs;
use hydrohil_hil::{PdController, ServeOptions, executive_config};
use hydrohil_rt::{ControllerLink, RejectReason, UdpPeer};

#[derive(clap::Args)]
pub struct ControllerArgs {
    #[command(subcommand)]
    pub kind: ControllerKind,
}

#[derive(clap::Subcommand)]
pub enum ControllerKind {
    /// The scenario's PD position controllers against its references, over the [io]
    /// channel map (binds io.peer, sends to io.bind).
    Pd(PdArgs),
}

#[derive(clap::Args)]
pub struct PdArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Longest wait for the first sensor frame [s].
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    pub wait: f64,
    /// Exit once the target has sent nothing for this long (after the first frame) [s].
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub timeout: f64,
}

/// Why the controller loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkEnd {
    /// SIGINT/SIGTERM (or the owner's stop flag).
    Stopped,
    /// No sensor frame ever arrived within the wait.
    NoFrame,
    /// The target fell silent after sending frames.
    Silent,
}

/// What the controller loop did.
#[derive(Debug, Clone, Copy)]
pub struct LinkSummary {
    pub end: LinkEnd,
    /// Sensor frames answered.
    pub replies: u64,
    /// Replies sent again for a re-sent (already answered) sensor frame.
    pub resent: u64,
    /// Sensor frames superseded by a newer one before they were answered.
    pub superseded: u64,
    /// Last sensor frame answered: (seq, sim time).
    pub last: Option<(u64, f64)>,
    /// Sensor frames carrying the watchdog-tripped flag.
    pub watchdog_flagged: u64,
}

/// Answers sensor frames on `link` until `stop`, or the target stays silent (`wait` before
/// the first frame, `idle` after). Lockstep-aware: the reply to sensor frame k carries
/// sequence k, and a re-sent frame k (seen as a duplicate) is answered again.
pub fn serve_link<L: ControllerLink>(
    link: &mut L,
    ctl: &mut PdController,
    stop: &AtomicBool,
    wait: Duration,
    idle: Duration,
) -> LinkSummary {
    let mut sensor = vec![0f32; ctl.sensor_channels()];
    let mut cmd = vec![0f32; ctl.command_channels()];
    let mut s = LinkSummary {
        end: LinkEnd::Stopped,
        replies: 0,
        resent: 0,
        superseded: 0,
        last: None,
        watchdog_flagged: 0,
    };
    let dup = |l: &L| l.counters().rejected.get(RejectReason::Duplicate);
    let mut dup_seen = dup(link);
    let mut heard = Instant::now();
    loop {
        if stop.load(Ordering::Relaxed) {
            s.end = LinkEnd::Stopped;
            break;
        }
        let limit = if s.last.is_none() { wait } else { idle };
        let quiet = heard.elapsed();
        if quiet >= limit {
            s.end = if s.last.is_none() {
                LinkEnd::NoFrame
            } else {
                LinkEnd::Silent
            };
            break;
        }
        let slice = (limit - quiet).min(Duration::from_millis(10));
        match link.recv_sensor_timeout(&mut sensor, slice) {
            Some(mut h) => {
                // Keep the newest pending frame (decode writes volts only on success).
                while let Some(h2) = link.recv_sensor(&mut sensor) {
                    h = h2;
                    s.superseded += 1;
                }
                heard = Instant::now();
                if h.flags & hydrohil_rt::protocol::flags::WATCHDOG_TRIPPED != 0 {
                    s.watchdog_flagged += 1;
                }
                ctl.update(h.sim_time, &sensor, &mut cmd);
                link.send_command(h.seq, h.sim_time, &cmd);
                s.replies += 1;
                s.last = Some((h.seq, h.sim_time));
                dup_seen = dup(link);
            }
            None => {
                let d = dup(link);
                if d > dup_seen {
                    // The target re-sent a frame we answered: our reply was lost. Again.
                    dup_seen = d;
                    heard = Instant::now();
                    if let Some((seq, t)) = s.last {
                        link.send_command(seq, t, &cmd);
                        s.resent += 1;
                    }
                }
            }
        }
    }
    s
}

pub fn run(a: ControllerArgs) -> anyhow::Result<()> {
    match a.kind {
        ControllerKind::Pd(p) => run_pd(p),
    }
}

fn secs(name: &str, v: f64) -> anyhow::Result<Duration> {
    if !(v.is_finite() && v > 0.0) {
        anyhow::bail!("--{name} {v}: use a positive number of seconds");
    }
    Ok(Duration::from_secs_f64(v))
}

fn run_pd(a: PdArgs) -> anyhow::Result<()> {
    let wait = secs("wait", a.wait)?;
    let idle = secs("timeout", a.timeout)?;
    let exp = a.scenario.load()?;
    let cfg = executive_config(&exp, &ServeOptions::default())?;
    let io = &cfg.io;
    if io.backend != hydrohil_rt::Backend::Udp {
        anyhow::bail!(
            "{}: io.backend is \"loopback\": `hydrohil serve` then runs the PD controller in-process; set io.backend = \"udp\" to use a separate controller process",
            exp.scenario_path.display()
        );
    }
    let file = exp.scenario_path.display().to_string();
    let mut ctl = PdController::new(&exp, io).with_context(|| format!("{file}: [io]"))?;
    let mut link =
        UdpPeer::open(io.peer, io.bind, ctl.sensor_channels()).with_context(|| format!("{file}: io.peer"))?;
    let stop = Arc::new(AtomicBool::new(false));
    let _signals = hydrohil_rt::install_stop_signals(Arc::clone(&stop))?;
    eprintln!(
        "controller pd: listening on {} for the target at {} ({} sensor, {} command channels, {}-bit, {:?} V)",
        io.peer,
        io.bind,
        ctl.sensor_channels(),
        ctl.command_channels(),
        io.bits,
        io.volts
    );
    let s = serve_link(&mut link, &mut ctl, &stop, wait, idle);
    let c = link.counters();
    let last = match s.last {
        Some((seq, t)) => format!("last seq {seq} at t = {t:.6} s"),
        None => "no frame".into(),
    };
    println!(
        "controller pd: replied to {} sensor frames ({last}); {} replies re-sent, {} frames superseded, {} rejected; watchdog flag seen in {} frames",
        s.replies,
        s.resent,
        s.superseded,
        c.rejected.total(),
        s.watchdog_flagged
    );
    match s.end {
        LinkEnd::Stopped => println!("controller pd: stopped on request"),
        LinkEnd::Silent => println!(
            "controller pd: the target sent nothing for {} s; exiting",
            a.timeout
        ),
        LinkEnd::NoFrame => anyhow::bail!(
            "no sensor frame from the target at {} within {} s (is `hydrohil serve` running with io.peer = {}?)",
            io.bind,
            a.wait,
            io.peer
        ),
    }
    Ok(())
}
