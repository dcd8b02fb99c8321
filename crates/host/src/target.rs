//! The target's life cycle: idle / running / stopped / faulted, on a supervisor thread that
//! owns the executive and *is* the real-time thread while a run is going on. The API side
//! never calls into the loop: it pushes fixed-size [`HilCommand`]s into lock-free SPSC rings
//! (`rtrb`) that the loop drains at a step boundary (and the in-process controller, stepped inside
//! the loop, before each update), and reads the loop's lock-free [`LiveStatus`].

use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use hydrohil_config::Experiment;
use hydrohil_config::FaultEntry;
use hydrohil_hil::{
    HilCommand, HilPlant, InLoopPd, PdController, ServeOptions, executive_config, live_fault_rings,
};
use hydrohil_model::FaultSpec;
use hydrohil_model::PreparedParams;
use hydrohil_model::fault::{MAX_FAULTS, PreparedFault};

use hydrohil_rt::{Backend, Executive, IoBoard, LiveStatus, RunState, StreamReader, open_board};
use rtrb::{Consumer, Producer, RingBuffer};
use serde::Serialize;
use std::cell::RefCell;

use crate::params::{ParamSpec, Tunables, table};

/// Command ring capacity \[commands\].
pub const COMMAND_CAPACITY: usize = 256;
/// Stream ring capacity \[rows\].
pub const STREAM_CAPACITY: usize = 8192;

/// Life-cycle state as the API reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Lifecycle {
    /// Configured, never started since the last load / reset.
    Idle,
    /// The loop runs.
    Running,
    /// The loop ran and was stopped (or completed its duration).
    Stopped,
    /// The plant froze after a numerical fault (running or not); reset clears it.
    Faulted,
}

impl Lifecycle {
    fn from_code(c: u8) -> Self {
        match c {
            1 => Self::Running,
            2 => Self::Stopped,
            3 => Self::Faulted,
            _ => Self::Idle,
        }
    }
}

/// Things only the supervisor thread can do (it owns the non-`Send` executive).
enum SupMsg {
    Start,
    Rebuild(Box<Experiment>, Box<Tunables>, mpsc::Sender<Result<(), String>>),
    Quit,
}

/// Per-session (per executive) handles the API uses.
pub struct SessionHandles {
    /// Plant command ring (drained by the loop at each step boundary).
    pub plant_tx: Producer<HilCommand>,
    /// Controller command ring (in-process controller; None with an external one).
    pub ctl_tx: Option<Producer<HilCommand>>,
    /// The loop's live status.
    pub status: Arc<LiveStatus>,
    /// Steps per stream row and the stream's period.
    pub stream_period: f64,
    /// Live faults prepared for the loop (popped on [`HilCommand::InsertFault`]).
    pub fault_tx: Producer<PreparedFault>,
    /// Faults the loop gives back (removed or refused), dropped here, off the loop.
    pub fault_back: Consumer<PreparedFault>,
    /// The faults of this session, scripted and live, by id.
    pub faults: Vec<FaultRecord>,
    /// The next live fault's id.
    pub next_fault_id: u32,
}

/// One fault of a session as the API lists it.
#[derive(Debug, Clone)]
pub struct FaultRecord {
    /// Its id (scripted: 1, 2, … in scenario order; live: after them).
    pub id: u32,
    /// The table as written, with `start` / `end` as absolute sim times.
    pub entry: FaultEntry,
    /// The validated spec (absolute times).
    pub spec: FaultSpec,
    /// From the scenario's `[[faults]]` (true) or the API (false).
    pub scripted: bool,
}

/// Everything the API reads and changes, behind one mutex that the loop never touches.
pub struct Control {
    /// The loaded experiment.
    pub exp: Experiment,
    /// The tunable parameters of `exp`.
    pub table: Vec<ParamSpec>,
    /// Current values.
    pub tun: Tunables,
    /// Session handles.
    pub session: SessionHandles,
    /// Commands refused because a ring was full.
    pub ring_full: u64,
    /// Commands sent.
    pub commands_sent: u64,
    /// Last run's end.
    pub last_end: Option<String>,
}

/// Options fixed for the target's life.
#[derive(Debug, Clone, Default)]
pub struct TargetOptions {
    /// Run length per start \[s\] (None: until stopped).
    pub duration: Option<f64>,
    /// Lockstep (`--lockstep`).
    pub lockstep: bool,
    /// Fast pacing (`--fast`).
    pub fast: bool,
}

/// The target: supervisor thread + shared control state.
pub struct Target {
    /// API-side state.
    pub control: Mutex<Control>,
    state: AtomicU8,
    stop: Arc<AtomicBool>,
    sup: Mutex<mpsc::Sender<SupMsg>>,
    /// Where the supervisor puts each new session's stream reader, for the hub.
    pub stream_slot: Arc<Mutex<Option<StreamReader>>>,
    thread: Mutex<Option<JoinHandle<()>>>,
    /// The options.
    pub options: TargetOptions,
}

/// Executive type of a session.
type Exec = Executive<HilPlant, Box<dyn IoBoard>>;

struct Session {
    ex: Exec,
}

fn serve_options(o: &TargetOptions) -> ServeOptions {
    ServeOptions {
        lockstep: o.lockstep,
        fast: o.fast,
        duration: Some(o.duration.unwrap_or(f64::INFINITY)),
        record: None,
    }
}

/// Checks everything that can fail about `exp` before any resource is taken.
pub fn validate_experiment(exp: &Experiment, o: &TargetOptions) -> Result<(), String> {
    let cfg = executive_config(exp, &serve_options(o)).map_err(|e| e.to_string())?;
    HilPlant::new(exp).map_err(|e| e.to_string())?;
    if cfg.io.backend == Backend::Loopback {
        PdController::new(exp, &cfg.io).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Builds a session: executive, command rings (replaying `tun` so a rebuilt target keeps
/// its tuned values), stream, in-process controller stepped in the loop.
fn build(
    exp: &Experiment,
    tun: &Tunables,
    o: &TargetOptions,
) -> Result<(Session, SessionHandles, StreamReader), String> {
    let cfg = executive_config(exp, &serve_options(o)).map_err(|e| e.to_string())?;
    let plant = HilPlant::new(exp).map_err(|e| e.to_string())?;
    let (board, peer) = open_board(&cfg.io).map_err(|e| format!("[io]: cannot open the board: {e}"))?;
    let mut ex: Exec = Executive::new(cfg.clone(), plant, board).map_err(|e| e.to_string())?;
    let (mut plant_tx, plant_rx) = RingBuffer::<HilCommand>::new(COMMAND_CAPACITY);
    // Live faults own buffers (not `Copy`): they travel on rings of their own, announced
    // by a `HilCommand` (docs/hil.md, "Live faults"). The loop is the only user of its
    // ends (a RefCell, not a lock).
    let (faults_tx, port) = live_fault_rings();
    let port = RefCell::new(port);
    ex.set_commands(plant_rx, move |p: &mut HilPlant, c| port.borrow_mut().apply(p, c));
    let decimation = cfg
        .rt
        .record
        .as_ref()
        .map_or(exp.scenario.output.decimation, |r| r.decimation)
        .max(1);
    let reader = ex.attach_stream(decimation, STREAM_CAPACITY);
    let mut ctl_tx = None;
    if let Some(link) = peer {
        // The in-process controller is stepped inside the loop (no thread that could fall
        // behind under load); its commands come through a ring drained before each update.
        let ctl = PdController::new(exp, &cfg.io).map_err(|e| e.to_string())?;
        let (tx, rx) = RingBuffer::<HilCommand>::new(COMMAND_CAPACITY);
        ctl_tx = Some(tx);
        InLoopPd::new(ctl, link).with_commands(rx).install(&mut ex);
    }
    // Replay the tuned values (they are applied before the first step).
    let base = Tunables::from_experiment(exp);
    let mut replay = Vec::new();
    if tun.plant != base.plant {
        let p = PreparedParams::new(&tun.plant).map_err(|e| e.to_string())?;
        replay.push((true, false, HilCommand::SetParams(p)));
    }
    if tun.loads != base.loads {
        replay.push((true, true, HilCommand::SetLoads(tun.loads)));
    }
    for a in 0..3 {
        if let Some(g) = tun.gains[a].filter(|g| Some(*g) != base.gains[a]) {
            replay.push((
                false,
                true,
                HilCommand::SetGains {
                    axis: a as u8,
                    gains: g,
                },
            ));
        }
    }
    for (to_plant, to_ctl, c) in replay {
        if to_plant {
            let _ = plant_tx.push(c);
        }
        if let (true, Some(t)) = (to_ctl, ctl_tx.as_mut()) {
            let _ = t.push(c);
        }
    }
    let faults: Vec<FaultRecord> = exp
        .scenario
        .faults
        .iter()
        .zip(exp.scenario.fault_specs())
        .enumerate()
        .map(|(i, (e, spec))| FaultRecord {
            id: i as u32 + 1,
            entry: e.clone(),
            spec,
            scripted: true,
        })
        .collect();
    let handles = SessionHandles {
        plant_tx,
        ctl_tx,
        status: ex.status(),
        stream_period: cfg.rt.period * f64::from(decimation),
        fault_tx: faults_tx.tx,
        fault_back: faults_tx.back,
        next_fault_id: faults.len() as u32 + 1,
        faults,
    };
    Ok((Session { ex }, handles, reader))
}

impl Target {
    /// Builds the first session of `exp` and starts the supervisor thread (idle).
    pub fn start(exp: Experiment, options: TargetOptions) -> anyhow::Result<Arc<Target>> {
        validate_experiment(&exp, &options).map_err(anyhow::Error::msg)?;
        let tun = Tunables::from_experiment(&exp);
        let (tx, rx) = mpsc::channel::<SupMsg>();
        let (first_tx, first_rx) = mpsc::channel();
        let stream_slot = Arc::new(Mutex::new(None));
        let stop = Arc::new(AtomicBool::new(false));
        let exp2 = exp.clone();
        let opts2 = options.clone();
        let slot2 = Arc::clone(&stream_slot);
        let stop2 = Arc::clone(&stop);
        let target_cell: Arc<Mutex<Option<std::sync::Weak<Target>>>> = Arc::new(Mutex::new(None));
        let cell2 = Arc::clone(&target_cell);
        let handle = std::thread::Builder::new()
            .name("hydrohil-rt".into())
            .spawn(move || {
                let tun = Tunables::from_experiment(&exp2);
                let session = match build(&exp2, &tun, &opts2) {
                    Ok((s, h, r)) => {
                        *slot2.lock().unwrap_or_else(PoisonError::into_inner) = Some(r);
                        let _ = first_tx.send(Ok(h));
                        s
                    }
                    Err(e) => {
                        let _ = first_tx.send(Err(e));
                        return;
                    }
                };
                supervise(Some(session), rx, &stop2, &slot2, &opts2, &cell2);
            })?;
        let handles = first_rx
            .recv()
            .map_err(|_| anyhow::anyhow!("the supervisor thread died"))?
            .map_err(anyhow::Error::msg)?;
        let table = table(&exp);
        let t = Arc::new(Target {
            control: Mutex::new(Control {
                exp,
                table,
                tun,
                session: handles,
                ring_full: 0,
                commands_sent: 0,
                last_end: None,
            }),
            state: AtomicU8::new(0),
            stop,
            sup: Mutex::new(tx),
            stream_slot,
            thread: Mutex::new(Some(handle)),
            options,
        });
        *target_cell.lock().unwrap_or_else(PoisonError::into_inner) = Some(Arc::downgrade(&t));
        Ok(t)
    }

    /// The life-cycle state (faulted when the running plant froze).
    pub fn lifecycle(&self, status: &LiveStatus) -> Lifecycle {
        let s = Lifecycle::from_code(self.state.load(Ordering::Acquire));
        if s == Lifecycle::Running && status.snapshot().state == RunState::Frozen {
            Lifecycle::Faulted
        } else {
            s
        }
    }

    fn raw_state(&self) -> Lifecycle {
        Lifecycle::from_code(self.state.load(Ordering::Acquire))
    }

    fn set_state(&self, s: Lifecycle) {
        self.state.store(s as u8, Ordering::Release);
    }

    /// Starts the loop. Err if it already runs.
    pub fn start_run(&self) -> Result<(), String> {
        let _c = self.control.lock().unwrap_or_else(PoisonError::into_inner);
        if self.raw_state() == Lifecycle::Running {
            return Err("the target is already running".into());
        }
        self.stop.store(false, Ordering::Relaxed);
        self.set_state(Lifecycle::Running);
        self.sup
            .lock()
            .unwrap()
            .send(SupMsg::Start)
            .map_err(|_| "the supervisor thread is gone".to_string())
    }

    /// Asks the loop to stop (returns at once; the loop ends within a period).
    pub fn stop_run(&self) -> bool {
        let running = self.raw_state() == Lifecycle::Running;
        self.stop.store(true, Ordering::Relaxed);
        running
    }

    /// Waits until the loop is not running (up to `timeout`).
    pub fn wait_stopped(&self, timeout: Duration) -> bool {
        let t0 = std::time::Instant::now();
        while self.raw_state() == Lifecycle::Running {
            if t0.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        true
    }

    /// Resets the plant to its initial state: through the rings while running (the loop
    /// goes on), by rebuilding the session otherwise. Tuned parameters and gains are kept,
    /// targets cleared.
    pub fn reset(&self) -> Result<(), String> {
        let mut c = self.control.lock().unwrap_or_else(PoisonError::into_inner);
        c.tun.targets = [f64::NAN; 3];
        if self.raw_state() == Lifecycle::Running {
            send(&mut c, true, true, HilCommand::Reset)
        } else {
            let (exp, tun) = (c.exp.clone(), c.tun.clone());
            drop(c);
            self.rebuild(exp, tun)
        }
    }

    /// Loads a new experiment (target not running): validated first (errors are the usual
    /// config messages), then the session is rebuilt idle.
    pub fn load(&self, exp: Experiment) -> Result<(), String> {
        if self.raw_state() == Lifecycle::Running {
            return Err("stop the target before loading a scenario".into());
        }
        validate_experiment(&exp, &self.options)?;
        let tun = Tunables::from_experiment(&exp);
        self.rebuild(exp, tun)
    }

    fn rebuild(&self, exp: Experiment, tun: Tunables) -> Result<(), String> {
        let (tx, rx) = mpsc::channel();
        self.sup
            .lock()
            .unwrap()
            .send(SupMsg::Rebuild(Box::new(exp), Box::new(tun), tx))
            .map_err(|_| "the supervisor thread is gone".to_string())?;
        rx.recv_timeout(Duration::from_secs(30))
            .map_err(|_| "the supervisor did not answer".to_string())?
    }

    /// Stops the loop and the supervisor thread.
    pub fn shutdown(&self) {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self
            .sup
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .send(SupMsg::Quit);
        if let Some(h) = self.thread.lock().unwrap_or_else(PoisonError::into_inner).take() {
            let _ = h.join();
        }
    }
}

/// Pushes `c` to the plant ring and/or the controller ring; Err when a ring is full.
pub fn send(c: &mut Control, to_plant: bool, to_ctl: bool, cmd: HilCommand) -> Result<(), String> {
    let full = |c: &mut Control| {
        c.ring_full += 1;
        Err("the command ring is full (the loop is not draining it: is it running?); try again".to_string())
    };
    if to_plant && c.session.plant_tx.slots() == 0 {
        return full(c);
    }
    if to_ctl && c.session.ctl_tx.as_ref().is_some_and(|t| t.slots() == 0) {
        return full(c);
    }
    if to_plant {
        let _ = c.session.plant_tx.push(cmd);
    }
    if to_ctl && let Some(t) = c.session.ctl_tx.as_mut() {
        let _ = t.push(cmd);
    }
    c.commands_sent += 1;
    Ok(())
}

/// Why a live-fault request failed.
#[derive(Debug)]
pub enum FaultError {
    /// The body breaks a rule (400).
    Invalid(String),
    /// No fault has that id (404).
    NotFound(u32),
    /// The set holds [`MAX_FAULTS`] faults already (409).
    Full,
    /// A ring is full (503).
    RingFull(String),
}

/// Adds the fault `entry` (its `start` / `end` relative to `now`, the target's sim time)
/// to the session: validated by the scenario file's rules, prepared here, sent to the loop.
pub fn add_fault(
    c: &mut Control,
    mut entry: FaultEntry,
    now: f64,
    duration: f64,
) -> Result<FaultRecord, FaultError> {
    while c.session.fault_back.pop().is_ok() {}
    let spec = hydrohil_config::resolve_faults(
        std::path::Path::new("POST /api/faults"),
        "body",
        std::slice::from_ref(&entry),
        duration,
    )
    .map_err(|e| FaultError::Invalid(e.to_string().replace("body[0].", "")))?
    .pop()
    .ok_or_else(|| FaultError::Invalid("the fault did not resolve".into()))?;
    if c.session.faults.len() >= MAX_FAULTS {
        return Err(FaultError::Full);
    }
    if c.session.fault_tx.slots() == 0 || c.session.plant_tx.slots() == 0 {
        c.ring_full += 1;
        return Err(FaultError::RingFull(
            "the command ring is full (the loop is not draining it: is it running?); try again".into(),
        ));
    }
    let spec = FaultSpec {
        start: now + spec.start,
        end: now + spec.end,
        ..spec
    };
    entry.start = spec.start;
    entry.end = entry.end.map(|_| spec.end);
    let id = c.session.next_fault_id;
    // The fault first, then its announcement (both rings have room: checked above, and
    // the API, under the control mutex, is their only producer).
    let _ = c
        .session
        .fault_tx
        .push(hydrohil_hil::prepare_fault(&c.exp, id, spec));
    send(c, true, false, HilCommand::InsertFault).map_err(FaultError::RingFull)?;
    c.session.next_fault_id += 1;
    let r = FaultRecord {
        id,
        entry,
        spec,
        scripted: false,
    };
    c.session.faults.push(r.clone());
    Ok(r)
}

/// Removes fault `id` (scripted or live) from the session.
pub fn remove_fault(c: &mut Control, id: u32) -> Result<FaultRecord, FaultError> {
    while c.session.fault_back.pop().is_ok() {}
    let i = c
        .session
        .faults
        .iter()
        .position(|f| f.id == id)
        .ok_or(FaultError::NotFound(id))?;
    send(c, true, false, HilCommand::RemoveFault { id }).map_err(FaultError::RingFull)?;
    Ok(c.session.faults.remove(i))
}

fn supervise(
    mut session: Option<Session>,
    rx: mpsc::Receiver<SupMsg>,
    stop: &AtomicBool,
    slot: &Mutex<Option<StreamReader>>,
    opts: &TargetOptions,
    target: &Mutex<Option<std::sync::Weak<Target>>>,
) {
    let get = || {
        target
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_ref()
            .and_then(|w| w.upgrade())
    };
    while let Ok(m) = rx.recv() {
        match m {
            SupMsg::Start => {
                let Some(s) = session.as_mut() else {
                    if let Some(t) = get() {
                        t.set_state(Lifecycle::Faulted);
                    }
                    continue;
                };
                let report = s.ex.run(stop);
                if let Some(t) = get() {
                    let mut c = t.control.lock().unwrap_or_else(PoisonError::into_inner);
                    c.last_end = Some(report.reason.to_string());
                    t.set_state(if report.fault.is_some() {
                        Lifecycle::Faulted
                    } else {
                        Lifecycle::Stopped
                    });
                }
            }
            SupMsg::Rebuild(exp, tun, reply) => {
                // Free the board (a UDP port) before opening the new one.
                session = None;
                match build(&exp, &tun, opts) {
                    Ok((s, h, r)) => {
                        session = Some(s);
                        *slot.lock().unwrap_or_else(PoisonError::into_inner) = Some(r);
                        if let Some(t) = get() {
                            let mut c = t.control.lock().unwrap_or_else(PoisonError::into_inner);
                            c.table = table(&exp);
                            c.exp = *exp;
                            c.tun = *tun;
                            c.session = h;
                            t.set_state(Lifecycle::Idle);
                        }
                        let _ = reply.send(Ok(()));
                    }
                    Err(e) => {
                        let _ = reply.send(Err(e));
                    }
                }
            }
            SupMsg::Quit => break,
        }
    }
}
