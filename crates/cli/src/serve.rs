//! `hydrohil serve`: the real-time HIL target. The manipulator model in the hydrohil-rt
//! executive, exchanging analog-style frames with a controller process (docs/hil.md).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::ScenarioArgs;
use hydrohil_hil::{HilPlant, InLoopPd, PdController, ServeOptions, executive_config};
use hydrohil_rt::{
    Backend, Executive, LatencyLog, LiveStatus, Pacing, RunState, StatusSnapshot, StopReason, open_board,
};

#[derive(clap::Args)]
pub struct ServeArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Wait for the controller's reply to sensor frame k before step k+1 (io.lockstep).
    #[arg(long)]
    pub lockstep: bool,
    /// Step as fast as possible instead of in real time (rt.pacing = "fast"); with
    /// --lockstep, a deterministic software-in-the-loop run.
    #[arg(long)]
    pub fast: bool,
    /// Run length [s] (default: rt.duration, else the scenario's duration); inf runs until
    /// stopped (SIGINT/SIGTERM).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Output folder for run.csv (and the plots with --plot); created if missing.
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Draw DIR/fig9.png and DIR/fig9.svg from run.csv at the end.
    #[arg(long)]
    pub plot: bool,
    /// Print a live status line to stderr every S seconds (0: only watchdog changes).
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub status: f64,
    /// Serve the control API and the dashboard on ADDR (default 127.0.0.1:8080; port 0
    /// picks a free one) and wait for commands: the target starts idle, runs on `start`
    /// (until `stop`, or for --duration S per start), records on request (docs/api.yaml,
    /// docs/dashboard.md). The address in use is printed as `api: listening on http://…`.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8080")]
    pub api: Option<std::net::SocketAddr>,
    /// API token, required on every request (default: a new random one per start). It is
    /// printed in the dashboard URL and written to the runtime file (mode 0600) that
    /// `hydrohil ctl` reads. Prefer the environment variable: a command line is visible to
    /// every user of the machine.
    #[arg(
        long,
        value_name = "TOKEN",
        env = "HYDROHIL_TOKEN",
        hide_env_values = true,
        requires = "api"
    )]
    pub token: Option<String>,
    /// No token (loopback --api addresses only): any process of any user of this machine
    /// can then control the target and read its recordings. Host and Origin checks stay.
    #[arg(long, requires = "api", conflicts_with = "token")]
    pub no_token: bool,
    /// Also accept this name in the Host header (besides IP addresses and localhost), e.g.
    /// the name a reverse proxy or the lab network uses; `.example.org` accepts its
    /// subdomains too. Repeatable.
    #[arg(long = "allow-host", value_name = "NAME", requires = "api")]
    pub allow_host: Vec<String>,
    /// Directory of the recordings made over the API (created, mode 0700, if missing).
    #[arg(long, value_name = "DIR", default_value = "recordings", requires = "api")]
    pub data_dir: PathBuf,
    /// Directory scenarios may be loaded from over the API (default: the served
    /// scenario's own directory). Repeatable.
    #[arg(long = "scenario-dir", value_name = "DIR", requires = "api")]
    pub scenario_dir: Vec<PathBuf>,
    /// With --api: start the loop right away instead of waiting for `start`.
    #[arg(long, requires = "api")]
    pub start: bool,
    /// Write every period's wake-up lateness [ns], one per line, to FILE at the end (for
    /// exact percentiles, e.g. against cyclictest: scripts/lateness.sh). Holds up to 2^24
    /// samples in memory, allocated before the run.
    #[arg(long, value_name = "FILE", conflicts_with = "api")]
    pub lateness_log: Option<PathBuf>,
}

/// `serve --api`: the target under the control API until SIGINT/SIGTERM.
fn run_api(a: ServeArgs, addr: std::net::SocketAddr) -> anyhow::Result<()> {
    let exp = a.scenario.load()?;
    let duration = match a.duration {
        Some(d) if d.is_infinite() && d > 0.0 => None,
        Some(d) if d.is_finite() && d > 0.0 => Some(d),
        Some(d) => anyhow::bail!("--duration {d}: use a positive number of seconds, or inf"),
        None => None,
    };
    let opts = hydrohil_host::TargetOptions {
        duration,
        lockstep: a.lockstep,
        fast: a.fast,
    };
    let file = exp.scenario_path.display().to_string();
    let target = hydrohil_host::Target::start(exp, opts).with_context(|| format!("{file}: the target"))?;
    let mut cfg = if a.no_token {
        hydrohil_host::ServerConfig::without_token(addr).map_err(anyhow::Error::msg)?
    } else {
        if a.token
            .as_ref()
            .is_some_and(|t| t.len() < 16 || t.contains(char::is_whitespace))
        {
            anyhow::bail!(
                "--token: use at least 16 characters without spaces (or leave it out: one is generated)"
            );
        }
        hydrohil_host::ServerConfig::new(addr, a.token.clone())
    };
    cfg.allowed_hosts = a.allow_host.clone();
    cfg.data_dir = a.data_dir.clone();
    cfg.scenario_dirs = a.scenario_dir.clone();
    let server =
        hydrohil_host::Server::start(target, cfg).with_context(|| format!("--api {addr}: cannot serve"))?;
    let app = std::sync::Arc::clone(&server.app);
    let url = format!("http://{}", server.addr);
    let info = hydrohil_host::runtime::RuntimeInfo {
        url: url.clone(),
        port: server.addr.port(),
        pid: std::process::id(),
        token: app.config.token.clone(),
        scenario: file.clone(),
    };
    let runtime_file = hydrohil_host::runtime::write(&info).with_context(|| {
        format!(
            "{}: cannot write the runtime file",
            hydrohil_host::runtime::runtime_dir().display()
        )
    })?;
    // Printed once the runtime file is there: clients that wait for this line find it.
    eprintln!("api: listening on {url}");
    match &app.config.token {
        Some(t) => eprintln!("dashboard: {url}/?token={t}"),
        None => {
            eprintln!("dashboard: {url}/");
            eprintln!(
                "api: --no-token: any process of any user of this machine can control this target and read its recordings"
            );
        }
    }
    eprintln!(
        "api: token and URL in {} (read by `hydrohil ctl`); recordings in {}; scenarios from {}",
        runtime_file.display(),
        app.config.data_dir.display(),
        app.config
            .scenario_dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if a.start {
        app.target.start_run().map_err(anyhow::Error::msg)?;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let _signals = hydrohil_rt::install_stop_signals(Arc::clone(&stop))?;
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
    eprintln!("api: shutting down");
    let port = server.addr.port();
    server.shutdown();
    hydrohil_host::runtime::remove(port);
    Ok(())
}

pub fn run(a: ServeArgs) -> anyhow::Result<()> {
    // Before any thread exists: one malloc arena keeps a long, memory-locked run's
    // footprint from creeping up (hydrohil_rt::single_malloc_arena; docs/hil.md).
    hydrohil_rt::single_malloc_arena();
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
    if let Some(addr) = a.api {
        return run_api(a, addr);
    }
    let exp = a.scenario.load()?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create the folder", a.out.display()))?;
    let csv_path = a.out.join("run.csv");
    let opts = ServeOptions {
        lockstep: a.lockstep,
        fast: a.fast,
        duration: a.duration,
        record: Some(csv_path.clone()),
    };
    let cfg = executive_config(&exp, &opts)?;
    let (rt, io) = (&cfg.rt, &cfg.io);
    if rt.pacing == Pacing::Fast && !io.lockstep && io.backend != Backend::Loopback {
        eprintln!(
            "warning: pacing \"fast\" without lockstep steps ahead of any external controller; add --lockstep for a software-in-the-loop run"
        );
    }
    let file = exp.scenario_path.display().to_string();
    let plant = HilPlant::new(&exp)?;
    let (board, peer) = open_board(io).with_context(|| format!("{file}: [io]: cannot open the board"))?;
    // Loopback: the scenario's PD controller runs in-process on the other end.
    let local = match peer {
        Some(p) => Some((
            p,
            PdController::new(&exp, io)
                .with_context(|| format!("{file}: [io]: the in-process PD controller (loopback backend)"))?,
        )),
        None => None,
    };
    let log_capacity = match (&a.lateness_log, rt.duration) {
        (None, _) => 0,
        (Some(_), Some(d)) => ((d / rt.period).ceil() as usize + 1).min(1 << 24),
        (Some(_), None) => 1 << 24,
    };
    let mut ex = Executive::with_clock(cfg.clone(), plant, board, LatencyLog::with_capacity(log_capacity))
        .with_context(|| format!("{file}: the [rt] / [io] tables"))?;
    // The in-process controller is stepped inside the loop, right after each sensor frame.
    if let Some((link, ctl)) = local {
        InLoopPd::new(ctl, link).install(&mut ex);
    }
    eprintln!(
        "serve {}: period {} s, {}, {}{}; {} board {}, {} sensor / {} command channels, {} {:?} V, watchdog {} s; recording to {}",
        exp.scenario_path.display(),
        rt.period,
        match rt.duration {
            Some(d) => format!("{d} s"),
            None => "until stopped".into(),
        },
        match rt.pacing {
            Pacing::Realtime => "real time",
            Pacing::Fast => "as fast as possible",
        },
        if io.lockstep { ", lockstep" } else { "" },
        match io.backend {
            Backend::Udp => "UDP",
            Backend::Serial => "serial",
            Backend::Comedi => "Comedi",
            Backend::Loopback => "loopback",
        },
        match io.backend {
            Backend::Udp => format!("{} ⇄ {}", io.bind, io.peer),
            Backend::Serial => format!("{} at {} baud", io.device.display(), io.baud),
            Backend::Comedi => hydrohil_rt::comedi::device_paths(io)
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(" + "),
            Backend::Loopback => "with the in-process PD controller stepped in the loop".into(),
        },
        io.outputs.len(),
        io.inputs.len(),
        match io.backend {
            Backend::Comedi => "the board's own resolution over".to_string(),
            _ => format!("{}-bit", io.bits),
        },
        io.volts,
        io.watchdog,
        csv_path.display()
    );
    if let Some(t) = ex.board().describe() {
        eprint!("{t}");
    }
    let stop = Arc::new(AtomicBool::new(false));
    let _signals = hydrohil_rt::install_stop_signals(Arc::clone(&stop))?;
    let done = Arc::new(AtomicBool::new(false));
    let monitor = {
        let status = ex.status();
        let done = Arc::clone(&done);
        let every = (a.status > 0.0).then(|| Duration::from_secs_f64(a.status));
        std::thread::Builder::new()
            .name("hydrohil-status".into())
            .spawn(move || monitor(&status, &done, every))
            .expect("spawning the status thread")
    };
    // The readiness line (docs/hil.md): from here on SIGINT/SIGTERM end the run cleanly.
    eprintln!("serve: running; SIGINT/SIGTERM stop the run and write the report");
    let report = ex.run(&stop);
    done.store(true, Ordering::Relaxed);
    let _ = monitor.join();
    println!("{report}");
    fault_report(ex.plant(), &a.out)?;
    if let Some(p) = &a.lateness_log {
        use std::io::Write;
        let log = ex.clock();
        let f = std::fs::File::create(p).with_context(|| format!("{}: cannot create", p.display()))?;
        let mut w = std::io::BufWriter::new(f);
        for v in log.samples() {
            writeln!(w, "{v}").with_context(|| format!("{}: cannot write", p.display()))?;
        }
        w.flush()
            .with_context(|| format!("{}: cannot write", p.display()))?;
        println!(
            "lateness log: {} samples [ns] in {}{}",
            log.samples().len(),
            p.display(),
            if log.lost() > 0 {
                format!(" ({} more not kept)", log.lost())
            } else {
                String::new()
            }
        );
    }
    if let Some(e) = &report.recorder_error {
        anyhow::bail!("{}: {e}", csv_path.display());
    }
    if let StopReason::BoardError(e) = &report.reason {
        anyhow::bail!("the I/O board failed: {e}");
    }
    if a.plot {
        let table = hydrohil_plot::RunTable::from_csv_path(&csv_path)?;
        let title = exp.scenario.description.clone();
        for ext in ["png", "svg"] {
            let p = a.out.join(format!("fig9.{ext}"));
            hydrohil_plot::plot_fig9(&table, &p, title.as_deref())?;
            println!("wrote {}", p.display());
        }
    }
    if let Some(f) = report.fault {
        anyhow::bail!(
            "the plant froze: {f}; fix: reduce solver.step (see `hydrohil check`); {} holds the rows up to the fault",
            csv_path.display()
        );
    }
    Ok(())
}

/// The run report's faults (switches, frames lost) and DIR/faults.csv, when the scenario
/// has faults.
fn fault_report(plant: &HilPlant, out: &std::path::Path) -> anyhow::Result<()> {
    if plant.faults().is_empty() {
        return Ok(());
    }
    println!("faults:");
    for e in plant.fault_events() {
        println!("  t = {:>8.4} s  {} {}", e.t, e.label, e.state());
    }
    let active: Vec<String> = plant.faults().active().map(|l| l.to_string()).collect();
    println!(
        "  active at the end: {}; command frames lost to frame_loss: {}{}",
        if active.is_empty() {
            "none".to_string()
        } else {
            active.join(", ")
        },
        plant.frames_lost(),
        match plant.fault_events_dropped() {
            0 => String::new(),
            n => format!("; {n} switches not kept (more than the room for them)"),
        }
    );
    let p = out.join("faults.csv");
    let f = std::fs::File::create(&p).with_context(|| format!("{}: cannot create", p.display()))?;
    hydrohil_sim::write_faults_csv(std::io::BufWriter::new(f), plant.fault_events())
        .with_context(|| format!("{}: cannot write", p.display()))?;
    println!("wrote {}", p.display());
    Ok(())
}

/// Prints watchdog changes (and, every `every`, a status line) until `done`.
fn monitor(status: &LiveStatus, done: &AtomicBool, every: Option<Duration>) {
    let mut tripped = false;
    let mut trips = 0;
    let mut last_line = Instant::now();
    while !done.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(20));
        let s = status.snapshot();
        if s.state != RunState::Running && s.state != RunState::Frozen {
            continue;
        }
        if s.watchdog_trips > trips || (s.watchdog_tripped && !tripped) {
            eprintln!(
                "status: watchdog TRIPPED at t = {:.3} s: no valid command frame; valves centred",
                s.sim_time
            );
        } else if tripped && !s.watchdog_tripped {
            eprintln!(
                "status: watchdog recovered at t = {:.3} s: commands applied again",
                s.sim_time
            );
        }
        tripped = s.watchdog_tripped;
        trips = s.watchdog_trips;
        if every.is_some_and(|e| last_line.elapsed() >= e) {
            last_line = Instant::now();
            eprintln!("{}", status_line(&s));
        }
    }
}

/// The `--status` line (format in docs/hil.md).
fn status_line(s: &StatusSnapshot) -> String {
    let mut rejected = s.rejected.total().to_string();
    let parts: Vec<String> = s
        .rejected
        .iter()
        .filter(|(_, c)| *c > 0)
        .map(|(r, c)| format!("{} {c}", r.name()))
        .collect();
    if !parts.is_empty() {
        rejected.push_str(&format!(" ({})", parts.join(", ")));
    }
    format!(
        "status: t = {:.3} s, periods {} (steps {}, skipped {}), overruns {}, TET last {} µs max {} µs, lateness max {} µs, rx {} accepted {} rejected {}, {} values clamped, watchdog {}{}",
        s.sim_time,
        s.periods_elapsed,
        s.steps_done,
        s.periods_skipped,
        s.overruns,
        s.tet_last_ns / 1000,
        s.tet_max_ns / 1000,
        s.lateness_max_ns / 1000,
        s.rx_frames,
        s.rx_accepted,
        rejected,
        s.clamped,
        if s.watchdog_tripped { "TRIPPED" } else { "ok" },
        if s.plant_frozen { ", plant FROZEN" } else { "" }
    )
}
