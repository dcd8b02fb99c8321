//! The executive: configure once (allocates everything), then run the periodic loop.
//!
//! Each period: wait for the absolute deadline → read the newest command frame from the
//! board (zero-order hold: the last accepted volts stay until a newer frame) → watchdog →
//! `plant.step` → write the sensor frame → step the in-loop controller, if any → push the
//! record row → update statistics and the live status.
//!
//! Inputs before the first command: until the first valid command frame is accepted the
//! plant gets exactly its safe inputs (not their image through the converter: a 12-bit
//! ±10 V ADC has no code at 0 V), so the outputs before any command are those of the
//! safe-input trajectory, bit for bit. From the first command on, the zero-order hold and
//! the watchdog apply.
//!
//! Time: the executive reads time only through its [`Clock`] (`CLOCK_MONOTONIC` by
//! default; [`crate::clock::FakeClock`] in tests), so the deadline grid, overrun policies
//! and the watchdog are testable exactly.
//!
//! Deadline grid and overruns (real-time pacing): period `n` of a run has the deadline
//! `t0 + n·T`. When period `n`'s work ends at `end > t0 + (n + 1)·T`, that is an overrun;
//! the deadlines strictly before `end` have been missed. Under `skip` they are dropped
//! and counted: a stall ending in `(t0 + (n + k)·T, t0 + (n + k + 1)·T]` skips exactly
//! `k` periods and the next period's deadline is `t0 + (n + k + 1)·T`, the next boundary
//! (on time). Under `catch-up` nothing is dropped: the following periods run without
//! sleeping (each still late is another overrun) until one starts before its deadline.
//! Under `stop` the run ends with [`StopReason::Overrun`].
//!
//! Sequence numbers: the sensor frame sent in the period that did step `k` (0-based period
//! index of this executive) carries sequence `k`. In lockstep mode, before step `k + 1` the
//! executive waits (up to `lockstep_timeout`) until it has accepted a command frame with
//! sequence ≥ `k`, the controller's reply to sensor frame `k`; step 0 runs on the held
//! inputs, which are the plant's safe inputs. On timeout the wait is counted and, by
//! [`LockstepTimeoutPolicy`], the step runs on held inputs (`hold`) or the run ends
//! (`stop`).

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use thiserror::Error;

use crate::board::{BoardError, IoBoard, LinkCounters};
use crate::channel::{AnalogChannel, ChannelError, Converter, Direction, resolve_channels};
use crate::clock::{Clock, MonotonicClock, secs_to_ns};
use crate::config::{Backend, ConfigError, ExecutiveConfig, LockstepTimeoutPolicy, OverrunPolicy, Pacing};
use crate::plant::{Plant, PlantFault};
use crate::protocol::flags;
use crate::recorder::{Recorder, RecorderError, RecorderReport};
use crate::sched::{RtApplied, RtSetup, apply_realtime};
use crate::stats::{TimingStats, fmt_ns};
use crate::status::{LiveStatus, Publish, RunState};
use crate::stream::{StreamReader, StreamWriter, stream};
use crate::watchdog::Watchdog;

/// A configuration problem found by [`Executive::new`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ExecError {
    /// A value out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A channel map problem (e.g. an unknown signal name).
    #[error(transparent)]
    Channel(#[from] ChannelError),
    /// The board could not be used.
    #[error(transparent)]
    Board(#[from] BoardError),
    /// The recorder could not start.
    #[error(transparent)]
    Recorder(#[from] RecorderError),
    /// The board's channel counts differ from the configured channel lists.
    #[error(
        "the board has {board_outputs} outputs and {board_inputs} inputs but io.outputs lists {outputs} and io.inputs {inputs}; they must match"
    )]
    ChannelCount {
        /// Board outputs.
        board_outputs: usize,
        /// Board inputs.
        board_inputs: usize,
        /// Configured outputs.
        outputs: usize,
        /// Configured inputs.
        inputs: usize,
    },
    /// The plant's safe inputs or names are inconsistent.
    #[error("plant: {0}")]
    Plant(String),
}

/// Why a run ended.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum StopReason {
    /// The configured duration elapsed.
    Completed,
    /// The stop flag was set (e.g. SIGINT/SIGTERM).
    StopRequested,
    /// Overrun policy `stop`: period `period`'s work ended `late_ns` after the next deadline.
    Overrun {
        /// Period index (0-based, this run's count of elapsed periods before it).
        period: u64,
        /// How far past the next deadline the work ended \[ns\].
        late_ns: u64,
    },
    /// `on_lockstep_timeout = "stop"`: no reply to sensor frame `seq` in time.
    LockstepTimeout {
        /// The sensor frame left unanswered.
        seq: u64,
    },
    /// The board failed.
    BoardError(String),
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Completed => f.write_str("completed (duration reached)"),
            Self::StopRequested => f.write_str("stopped on request"),
            Self::Overrun { period, late_ns } => write!(
                f,
                "stopped by overrun policy: period {period} ended {} after the next deadline",
                fmt_ns(*late_ns)
            ),
            Self::LockstepTimeout { seq } => {
                write!(
                    f,
                    "stopped: no lockstep reply to sensor frame {seq} within the timeout"
                )
            }
            Self::BoardError(e) => write!(f, "stopped by a board error: {e}"),
        }
    }
}

/// What one [`Executive::step_once`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// The plant stepped (false when frozen).
    pub stepped: bool,
    /// A valid command frame was accepted this period.
    pub command: bool,
    /// The watchdog is tripped (safe inputs used).
    pub watchdog_tripped: bool,
    /// Task execution time \[ns\].
    pub tet_ns: u64,
}

/// The final report of a run; `Display` prints the timing report.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Why it ended.
    pub reason: StopReason,
    /// Pacing used.
    pub pacing: Pacing,
    /// Period \[s\].
    pub period: f64,
    /// Overrun policy.
    pub overrun: OverrunPolicy,
    /// Lockstep mode.
    pub lockstep: bool,
    /// Real-time setup actually in force.
    pub realtime: RtApplied,
    /// Wall-clock length of the run \[s\].
    pub wall_time: f64,
    /// Plant time at the end \[s\].
    pub sim_time: f64,
    /// Timing statistics (cumulative over the executive's life).
    pub stats: TimingStats,
    /// Board counters.
    pub link: LinkCounters,
    /// Watchdog trips.
    pub watchdog_trips: u64,
    /// Watchdog tripped when the run ended.
    pub watchdog_tripped: bool,
    /// The plant fault, if the plant froze.
    pub fault: Option<PlantFault>,
    /// Recorder figures, if recording.
    pub recorder: Option<RecorderReport>,
    /// Recorder error, if the writer failed.
    pub recorder_error: Option<String>,
}

impl fmt::Display for RunReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "hydrohil-rt run report")?;
        writeln!(f, "ended: {}", self.reason)?;
        writeln!(
            f,
            "pacing {:?}, period {}, overrun policy {:?}, lockstep {}; {}",
            self.pacing,
            fmt_ns(secs_to_ns(self.period)),
            self.overrun,
            if self.lockstep { "on" } else { "off" },
            self.realtime
        )?;
        writeln!(
            f,
            "wall time {:.6} s, sim time {:.6} s",
            self.wall_time, self.sim_time
        )?;
        write!(f, "{}", self.stats)?;
        let l = &self.link;
        write!(
            f,
            "link: rx {} frames, {} accepted, {} rejected",
            l.rx_frames,
            l.rx_accepted,
            l.rejected.total()
        )?;
        if l.rejected.total() > 0 {
            let parts: Vec<String> = l
                .rejected
                .iter()
                .filter(|(_, c)| *c > 0)
                .map(|(r, c)| format!("{} {c}", r.name()))
                .collect();
            write!(f, " ({})", parts.join(", "))?;
        }
        writeln!(
            f,
            ", {} values clamped, {} rx errors; tx {} frames, {} dropped",
            l.clamped, l.rx_errors, l.tx_frames, l.tx_dropped
        )?;
        writeln!(
            f,
            "watchdog: {} trips, {}",
            self.watchdog_trips,
            if self.watchdog_tripped {
                "TRIPPED at the end"
            } else {
                "not tripped at the end"
            }
        )?;
        match &self.fault {
            Some(fault) => writeln!(f, "plant: FROZEN, {fault}")?,
            None => writeln!(f, "plant: ok")?,
        }
        if let Some(r) = &self.recorder {
            writeln!(
                f,
                "recorder: {} rows written ({} pushed, {} dropped){}",
                r.rows_written,
                r.rows_pushed,
                r.rows_dropped,
                r.path
                    .as_ref()
                    .map(|p| format!(" to {}", p.display()))
                    .unwrap_or_default()
            )?;
        }
        if let Some(e) = &self.recorder_error {
            writeln!(f, "recorder ERROR: {e}")?;
        }
        Ok(())
    }
}

/// The real-time executive driving plant `P` through board `B`, timed by clock `C`.
pub struct Executive<P: Plant, B: IoBoard, C: Clock = MonotonicClock> {
    plant: P,
    board: B,
    clock: C,
    period: f64,
    period_ns: u64,
    duration_periods: Option<u64>,
    pacing: Pacing,
    overrun: OverrunPolicy,
    spin_ns: u64,
    setup: RtSetup,
    lockstep: bool,
    lockstep_timeout: Duration,
    lockstep_resend: Option<Duration>,
    last_flags: u16,
    on_lockstep_timeout: LockstepTimeoutPolicy,
    out_ch: Vec<AnalogChannel>,
    in_ch: Vec<AnalogChannel>,
    safe: Vec<f64>,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    scratch: Vec<f64>,
    volts_in: Vec<f32>,
    volts_out: Vec<f32>,
    row: Vec<f64>,
    watchdog: Watchdog,
    stats: TimingStats,
    status: Arc<LiveStatus>,
    recorder: Option<Recorder>,
    seq: u64,
    last_cmd: Option<u64>,
    fault: Option<PlantFault>,
    t0_ns: u64,
    dt_checked: bool,
    late_last: u64,
    hook: Option<StepHook<P>>,
    commands_applied: u64,
    stream: Option<StreamWriter>,
    in_loop: Option<InLoopController>,
}

/// The controller stepped inside the loop, installed by [`Executive::set_in_loop_controller`].
type InLoopController = Box<dyn FnMut() + Send>;

/// The step-boundary hook installed by [`Executive::set_commands`].
type StepHook<P> = Box<dyn FnMut(&mut P) -> HookAction>;

/// What a step-boundary hook (see [`Executive::set_commands`]) did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct HookAction {
    /// Commands applied this time.
    pub applied: u32,
    /// The plant was re-initialised: a frozen plant (after a fault) may step again.
    pub clear_fault: bool,
}

impl<P: Plant, B: IoBoard> Executive<P, B> {
    /// Configures: validates `config`, resolves the channel maps against the plant's
    /// names, starts the recorder (if `config.rt.record` is set) and allocates every
    /// buffer the loop uses. Timed by `CLOCK_MONOTONIC`.
    pub fn new(config: ExecutiveConfig, plant: P, board: B) -> Result<Self, ExecError> {
        Self::with_clock(config, plant, board, MonotonicClock)
    }
}

impl<P: Plant, B: IoBoard, C: Clock> Executive<P, B, C> {
    /// Like [`Executive::new`], timed by `clock` (e.g. a [`crate::clock::FakeClock`]).
    pub fn with_clock(config: ExecutiveConfig, plant: P, board: B, clock: C) -> Result<Self, ExecError> {
        config.validate()?;
        let (rt, io) = (&config.rt, &config.io);
        if board.output_channels() != io.outputs.len() || board.input_channels() != io.inputs.len() {
            return Err(ExecError::ChannelCount {
                board_outputs: board.output_channels(),
                board_inputs: board.input_channels(),
                outputs: io.outputs.len(),
                inputs: io.inputs.len(),
            });
        }
        // A Comedi board quantises with its own resolution (comedi_from_phys/to_phys):
        // the executive's emulated converter is then 24-bit, transparent next to it.
        let bits = if io.backend == Backend::Comedi {
            24
        } else {
            io.bits
        };
        let conv = Converter::new(bits, io.volts[0], io.volts[1])?;
        let out_ch = resolve_channels(&io.outputs, plant.output_names(), conv, Direction::Output)?;
        let in_ch = resolve_channels(&io.inputs, plant.input_names(), conv, Direction::Input)?;
        let n_in = plant.input_names().len();
        let n_out = plant.output_names().len();
        let mut safe = vec![0.0; n_in];
        plant.safe_inputs(&mut safe);
        if let Some(i) = safe.iter().position(|v| !v.is_finite()) {
            return Err(ExecError::Plant(format!(
                "safe value of input \"{}\" is {}; safe inputs must be finite",
                plant.input_names()[i],
                safe[i]
            )));
        }
        let volts_in = in_ch.iter().map(|c| c.to_volts(safe[c.index])).collect();
        let recorder = match &rt.record {
            Some(rc) => Some(Recorder::create(rc, plant.record_names())?),
            None => None,
        };
        let row = vec![0.0; plant.record_names().len()];
        let period_ns = secs_to_ns(rt.period).max(1);
        let duration_periods = rt.duration.map(|d| ((d / rt.period).round() as u64).max(1));
        let watchdog = Watchdog::new((io.watchdog > 0.0).then(|| secs_to_ns(io.watchdog).max(1)), 0);
        let status = Arc::new(LiveStatus::new());
        status.set_state(RunState::Configured);
        Ok(Self {
            period: rt.period,
            period_ns,
            duration_periods,
            pacing: rt.pacing,
            overrun: rt.overrun,
            spin_ns: u64::from(rt.spin_us) * 1000,
            setup: rt.setup(),
            lockstep: io.lockstep,
            lockstep_timeout: Duration::from_secs_f64(io.lockstep_timeout),
            lockstep_resend: (io.lockstep_resend > 0.0).then(|| Duration::from_secs_f64(io.lockstep_resend)),
            last_flags: 0,
            on_lockstep_timeout: io.on_lockstep_timeout,
            inputs: safe.clone(),
            safe,
            outputs: vec![0.0; n_out],
            scratch: vec![0.0; n_out],
            volts_out: vec![0.0; out_ch.len()],
            volts_in,
            out_ch,
            in_ch,
            row,
            watchdog,
            stats: TimingStats::default(),
            status,
            recorder,
            seq: 0,
            last_cmd: None,
            fault: None,
            t0_ns: clock.now_ns(),
            clock,
            dt_checked: false,
            late_last: 0,
            hook: None,
            commands_applied: 0,
            stream: None,
            in_loop: None,
            plant,
            board,
        })
    }

    /// Replaces the recorder (e.g. one writing to a custom sink via [`Recorder::spawn`]).
    pub fn set_recorder(&mut self, recorder: Option<Recorder>) {
        self.recorder = recorder;
    }

    /// Connects a command ring: at every step boundary (before the board input and the
    /// step) the loop pops every pending command from `consumer` and calls `apply` with
    /// each, so a batch of commands takes effect atomically between two steps. Popping is
    /// lock-free and never waits; `apply` must not allocate, lock or block. `apply`
    /// returns `true` when the command re-initialised the plant (a reset), which clears a
    /// frozen plant's fault.
    pub fn set_commands<K: Copy + Send + 'static>(
        &mut self,
        mut consumer: rtrb::Consumer<K>,
        apply: impl Fn(&mut P, K) -> bool + 'static,
    ) {
        self.hook = Some(Box::new(move |plant: &mut P| {
            let mut a = HookAction::default();
            while let Ok(c) = consumer.pop() {
                a.applied += 1;
                a.clear_fault |= apply(plant, c);
            }
            a
        }));
    }

    /// Starts a live stream of the plant's record rows (one every `decimation` steps,
    /// ring of `capacity_rows` rows) and returns its reader. Replaces any earlier stream.
    pub fn attach_stream(&mut self, decimation: u32, capacity_rows: usize) -> StreamReader {
        let (w, r) = stream(self.plant.record_names(), decimation, capacity_rows);
        self.stream = Some(w);
        r
    }

    /// Installs a controller that runs inside the loop, synchronously: `exchange` is called
    /// once per period right after the sensor frame has been sent, and is expected to read
    /// that frame at the controller's end of the board (e.g. a [`crate::LoopbackPeer`])
    /// and send its command frame, which the loop applies at the next step — the lockstep
    /// timing (command from the state at `t` applied over `[t, t + h]`), without a thread
    /// that could fall behind. It runs on the loop's thread and time (counted in the TET):
    /// it must not allocate, lock or block.
    pub fn set_in_loop_controller(&mut self, exchange: impl FnMut() + Send + 'static) {
        self.in_loop = Some(Box::new(exchange));
    }

    /// Commands applied through [`Executive::set_commands`] so far.
    pub fn commands_applied(&self) -> u64 {
        self.commands_applied
    }

    /// The live status, shareable with other threads.
    pub fn status(&self) -> Arc<LiveStatus> {
        Arc::clone(&self.status)
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant, mutably (between runs).
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// The board.
    pub fn board(&self) -> &B {
        &self.board
    }

    /// Statistics so far.
    pub fn stats(&self) -> &TimingStats {
        &self.stats
    }

    /// The watchdog.
    pub fn watchdog(&self) -> &Watchdog {
        &self.watchdog
    }

    /// The plant fault, if frozen.
    pub fn fault(&self) -> Option<PlantFault> {
        self.fault
    }

    /// The plant inputs used in the last step.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// The plant outputs after the last step.
    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }

    /// Takes the recorder out and finishes it (flush + join). `run` does this itself.
    pub fn finish_recorder(&mut self) -> Option<Result<RecorderReport, RecorderError>> {
        self.recorder.take().map(Recorder::finish)
    }

    /// The watchdog's time base \[ns\]: wall time since the run's start (real-time pacing)
    /// or the period count × period (fast pacing, deterministic).
    fn wd_now(&self) -> u64 {
        match self.pacing {
            Pacing::Realtime => self.clock.now_ns().saturating_sub(self.t0_ns),
            Pacing::Fast => self.seq * self.period_ns,
        }
    }

    /// The clock.
    pub fn clock(&self) -> &C {
        &self.clock
    }

    /// One period's work without waiting for a deadline: board input, watchdog, plant
    /// step, board output, record row, statistics, live status. Allocation-free.
    /// `run` calls this after each deadline; tests call it directly.
    pub fn step_once(&mut self) -> Result<StepOutcome, StopReason> {
        let out = self.period_work()?;
        self.stats.periods_elapsed += 1;
        self.publish();
        Ok(out)
    }

    fn period_work(&mut self) -> Result<StepOutcome, StopReason> {
        let k = self.seq;
        let mut t_start = self.clock.now_ns();
        if let Some(h) = self.hook.as_mut() {
            let a = h(&mut self.plant);
            self.commands_applied += u64::from(a.applied);
            if a.clear_fault && self.fault.is_some() {
                self.fault = None;
                self.status.set_state(RunState::Running);
            }
        }
        let rx = if self.lockstep && k > 0 {
            let want = k - 1;
            let r = self.lockstep_wait(want)?;
            if self.last_cmd.is_none_or(|s| s < want) {
                self.stats.lockstep_timeouts += 1;
                if self.on_lockstep_timeout == LockstepTimeoutPolicy::Stop {
                    return Err(StopReason::LockstepTimeout { seq: want });
                }
            }
            t_start = self.clock.now_ns();
            r
        } else {
            let r = self
                .board
                .receive(&mut self.volts_in)
                .map_err(|e| StopReason::BoardError(e.to_string()))?;
            if let Some(h) = r {
                self.last_cmd = Some(h.seq);
            }
            r
        };
        let now = self.wd_now();
        let tripped = self.watchdog.update(now, rx.is_some());
        self.inputs.copy_from_slice(&self.safe);
        // Safe inputs, exactly, until the first valid command and while tripped.
        if !tripped && self.last_cmd.is_some() {
            for (ch, v) in self.in_ch.iter().zip(self.volts_in.iter()) {
                self.inputs[ch.index] = ch.to_value(*v);
            }
        }
        let stepped = if self.fault.is_none() {
            let t_before = self.plant.time();
            self.scratch.copy_from_slice(&self.outputs);
            match self.plant.step(&self.inputs, &mut self.scratch) {
                Ok(()) => {
                    self.outputs.copy_from_slice(&self.scratch);
                    self.stats.steps_done += 1;
                    if !self.dt_checked {
                        self.dt_checked = true;
                        let dt = self.plant.time() - t_before;
                        if (dt - self.period).abs() > 1e-9 + 1e-6 * self.period {
                            tracing::warn!(
                                "the plant advanced {dt} s in one step but the period is {} s; simulated time will not track wall time",
                                self.period
                            );
                        }
                    }
                    true
                }
                Err(f) => {
                    tracing::error!("{f}; plant frozen (loop and I/O keep running, outputs held)");
                    self.fault = Some(f);
                    self.status.set_state(RunState::Frozen);
                    self.stats.periods_frozen += 1;
                    false
                }
            }
        } else {
            self.stats.periods_frozen += 1;
            false
        };
        for (ch, v) in self.out_ch.iter().zip(self.volts_out.iter_mut()) {
            *v = ch.to_volts(self.outputs[ch.index]);
        }
        let mut fl = 0;
        if tripped {
            fl |= flags::WATCHDOG_TRIPPED;
        }
        if self.fault.is_some() {
            fl |= flags::PLANT_FROZEN;
        }
        if self.lockstep {
            fl |= flags::LOCKSTEP;
        }
        self.last_flags = fl;
        self.board
            .send(k, self.plant.time(), fl, &self.volts_out)
            .map_err(|e| StopReason::BoardError(e.to_string()))?;
        if let Some(ns) = self.board.take_exchange_ns() {
            self.stats.board_io.record(ns);
        }
        if let Some(c) = self.in_loop.as_mut() {
            c();
        }
        let record = stepped && self.recorder.as_mut().is_some_and(Recorder::tick);
        if let (true, Some(r)) = (record, self.recorder.as_mut()) {
            self.plant.record(&mut self.row);
            r.push(&self.row);
        }
        if let Some(s) = self.stream.as_mut()
            && stepped
            && s.tick()
        {
            if !record {
                self.plant.record(&mut self.row);
            }
            s.push(&self.row);
        }
        self.seq += 1;
        let tet = self.clock.now_ns().saturating_sub(t_start);
        self.stats.tet.record(tet);
        Ok(StepOutcome {
            stepped,
            command: rx.is_some(),
            watchdog_tripped: tripped,
            tet_ns: tet,
        })
    }

    /// Waits for the reply to sensor frame `want`, re-sending that frame every
    /// `lockstep_resend` while none comes.
    fn lockstep_wait(&mut self, want: u64) -> Result<Option<crate::protocol::FrameHeader>, StopReason> {
        let start = std::time::Instant::now();
        let mut newest = None;
        loop {
            let left = self.lockstep_timeout.saturating_sub(start.elapsed());
            let slice = self.lockstep_resend.map_or(left, |r| r.min(left));
            let r = self
                .board
                .receive_until(want, slice, &mut self.volts_in)
                .map_err(|e| StopReason::BoardError(e.to_string()))?;
            if let Some(h) = r {
                self.last_cmd = Some(h.seq);
                newest = Some(h);
            }
            if self.last_cmd.is_some_and(|s| s >= want) || start.elapsed() >= self.lockstep_timeout {
                return Ok(newest);
            }
            self.stats.lockstep_resends += 1;
            self.board
                .send(want, self.plant.time(), self.last_flags, &self.volts_out)
                .map_err(|e| StopReason::BoardError(e.to_string()))?;
        }
    }

    fn publish(&self) {
        let s = &self.stats;
        let p = Publish {
            sim_time: self.plant.time(),
            periods_elapsed: s.periods_elapsed,
            steps_done: s.steps_done,
            periods_skipped: s.periods_skipped,
            overruns: s.overruns,
            tet_last_ns: s.tet.last,
            tet_max_ns: s.tet.max,
            late_last_ns: self.late_last,
            late_max_ns: s.lateness.max,
            watchdog_tripped: self.watchdog.is_tripped(),
            watchdog_trips: self.watchdog.trips(),
            plant_frozen: self.fault.is_some(),
            lockstep_timeouts: s.lockstep_timeouts,
            rows_pushed: self.recorder.as_ref().map_or(0, |r| r.pushed()),
            rows_dropped: self.recorder.as_ref().map_or(0, |r| r.dropped()),
            tet_sum_ns: s.tet.sum.min(u128::from(u64::MAX)) as u64,
            tet_count: s.tet.count,
            commands_applied: self.commands_applied,
            stream_pushed: self.stream.as_ref().map_or(0, |w| w.pushed()),
            stream_dropped: self.stream.as_ref().map_or(0, |w| w.dropped()),
        };
        self.status.publish(&p, &self.board.counters());
        self.status.publish_histogram(&s.histogram);
    }

    /// Runs until the configured duration has elapsed (counted from this call) or `stop`
    /// is set, then finishes the recorder (the file is complete when this returns) and
    /// reports. Real-time pacing applies the best-effort real-time setup to the calling
    /// thread for the length of the run.
    pub fn run(&mut self, stop: &AtomicBool) -> RunReport {
        let realtime = self.pacing == Pacing::Realtime;
        let guard = realtime.then(|| apply_realtime(&self.setup));
        self.status.set_state(if self.fault.is_some() {
            RunState::Frozen
        } else {
            RunState::Running
        });
        let wall0 = self.clock.now_ns();
        if realtime {
            self.t0_ns = wall0;
            self.watchdog.rearm(0);
        }
        let target = self.duration_periods.map(|n| self.stats.periods_elapsed + n);
        let p = self.period_ns;
        let mut next: u64 = 0;
        let reason = loop {
            if stop.load(Ordering::Relaxed) {
                break StopReason::StopRequested;
            }
            if target.is_some_and(|t| self.stats.periods_elapsed >= t) {
                break StopReason::Completed;
            }
            if realtime {
                let d = wall0 + next * p;
                let woke = self.clock.sleep_until(d, self.spin_ns);
                let late = woke.saturating_sub(d);
                self.late_last = late;
                self.stats.lateness.record(late);
                self.stats.histogram.record(late);
            }
            if let Err(r) = self.period_work() {
                break r;
            }
            self.stats.periods_elapsed += 1;
            next += 1;
            if realtime {
                let end = self.clock.now_ns();
                let dn = wall0 + next * p;
                if end > dn {
                    self.stats.overruns += 1;
                    match self.overrun {
                        OverrunPolicy::Skip => {
                            // Deadlines next ..= m are strictly before `end`: drop them.
                            let m = (end - wall0 - 1) / p;
                            let mut missed = m + 1 - next;
                            if let Some(t) = target {
                                missed = missed.min(t.saturating_sub(self.stats.periods_elapsed));
                            }
                            self.stats.periods_skipped += missed;
                            self.stats.periods_elapsed += missed;
                            next += missed;
                        }
                        OverrunPolicy::CatchUp => {}
                        OverrunPolicy::Stop => {
                            self.publish();
                            break StopReason::Overrun {
                                period: self.stats.periods_elapsed - 1,
                                late_ns: end - dn,
                            };
                        }
                    }
                }
            }
            self.publish();
        };
        // Outputs to their safe values (a DAQ board's; frame boards do nothing).
        if let Err(e) = self.board.go_safe() {
            tracing::error!("the outputs could not be set to their safe values: {e}");
        }
        let wall_time = self.clock.now_ns().saturating_sub(wall0) as f64 * 1e-9;
        let applied = guard.as_ref().map(|g| g.applied()).unwrap_or_default();
        drop(guard);
        self.publish();
        let (recorder, recorder_error) = match self.finish_recorder() {
            Some(Ok(r)) => (Some(r), None),
            Some(Err(e)) => (None, Some(e.to_string())),
            None => (None, None),
        };
        self.status.set_state(RunState::Finished);
        RunReport {
            reason,
            pacing: self.pacing,
            period: self.period,
            overrun: self.overrun,
            lockstep: self.lockstep,
            realtime: applied,
            wall_time,
            sim_time: self.plant.time(),
            stats: self.stats.clone(),
            link: self.board.counters(),
            watchdog_trips: self.watchdog.trips(),
            watchdog_tripped: self.watchdog.is_tripped(),
            fault: self.fault,
            recorder,
            recorder_error,
        }
    }
}
