//! `backend = "comedi"`: a Comedi DAQ board (Linux `comedi` drivers through libcomedi) as
//! the target's [`IoBoard`].
//!
//! Each channel of `io.outputs` / `io.inputs` says where it is on the board with
//! `comedi = { subdevice, channel, range, aref, safe_volts }` ([`ComediPlace`]); the
//! engineering-unit map (`signal`, `range`, `io.volts`) stays the executive's. Opening
//! checks every place against the device's description ([`resolve`]: subdevice type,
//! channel and range indices, that the Comedi range covers `io.volts`, that a safe value
//! is inside it), so a wrong configuration fails at load naming the key, the value and
//! what the board has — testable without hardware by resolving against a
//! [`BoardInfo`] written by hand, the data `hydrohil io probe` prints.
//!
//! Per period the board does **one** `comedi_do_insnlist` ([`Daq::do_insnlist`]) in
//! [`IoBoard::send`]: it writes the step's sensor volts (converted by the device's
//! `comedi_from_phys`, so the board's real resolution applies) and then reads the command
//! channels, which [`IoBoard::receive`] hands to the next step (`comedi_to_phys`). Its
//! duration goes to the run report's `board I/O` line. Step 0 runs on the plant's safe
//! inputs (nothing read yet), as with every backend.
//!
//! Safe outputs: while the watchdog is tripped or the plant is frozen (the sensor frame's
//! `WATCHDOG_TRIPPED` / `PLANT_FROZEN` flags), the list writes each output's `safe_volts`
//! instead of the plant's value; at the end of a run ([`IoBoard::go_safe`]: duration
//! reached, SIGINT/SIGTERM, board error) and when the board is dropped, one more list
//! writes them. A failed list is counted (`rx_errors`; `tx_dropped` when the writes did not
//! happen) and the inputs are held, so a board that stops answering trips the watchdog.

use std::time::Instant;

use serde::Deserialize;

use hydrohil_comedi::daq::Daq;
use hydrohil_comedi::ffi::{Lsampl, UNIT_VOLT};
use hydrohil_comedi::plan::{Aref, BoardInfo, ComediChannel, Direction, InsnPlan, Resolved};

use crate::board::{BoardError, IoBoard, LinkCounters};
use crate::channel::ChannelSpec;
use crate::config::{Backend, ConfigError, IoConfig};
use crate::protocol::{FrameHeader, FrameKind, flags};

/// Analog reference of a Comedi channel, as written: `"ground"`, `"common"`, `"diff"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArefKey {
    /// `AREF_GROUND`: single-ended, referenced to the board's analog ground (default).
    #[default]
    Ground,
    /// `AREF_COMMON`: single-ended, referenced to a common sense line.
    Common,
    /// `AREF_DIFF`: differential.
    Diff,
}

impl ArefKey {
    fn aref(self) -> Aref {
        match self {
            Self::Ground => Aref::Ground,
            Self::Common => Aref::Common,
            Self::Diff => Aref::Diff,
        }
    }
    fn word(self) -> &'static str {
        match self {
            Self::Ground => "ground",
            Self::Common => "common",
            Self::Diff => "diff",
        }
    }
}

/// Where a channel is on a Comedi board: the `comedi` key of an `io.outputs` /
/// `io.inputs` entry.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComediPlace {
    /// Subdevice index: an analog output subdevice for `io.outputs`, analog input for
    /// `io.inputs` (`hydrohil io probe` lists them).
    pub subdevice: u32,
    /// Channel index on the subdevice.
    pub channel: u32,
    /// Comedi range index on the subdevice (default 0); it must cover `io.volts`.
    #[serde(default)]
    pub range: u32,
    /// Analog reference (default `"ground"`).
    #[serde(default)]
    pub aref: ArefKey,
    /// Outputs only: the volts written while the watchdog is tripped or the plant is
    /// frozen, and at the end of the run; default 0 V (or the range end nearest to it).
    #[serde(default)]
    pub safe_volts: Option<f64>,
}

fn bad(key: String, value: impl ToString, allowed: impl Into<String>) -> ConfigError {
    ConfigError {
        key,
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

fn lists(io: &IoConfig) -> [(&'static str, &[ChannelSpec]); 2] {
    [("outputs", &io.outputs), ("inputs", &io.inputs)]
}

/// The checks that need no device: with `backend = "comedi"` every channel has its
/// `comedi` place, `safe_volts` only on outputs and finite, no lockstep (an analog board
/// has no reply to wait for); with any other backend no channel has a `comedi` place.
pub fn validate_places(io: &IoConfig) -> Result<(), ConfigError> {
    let comedi = io.backend == Backend::Comedi;
    for (list, chans) in lists(io) {
        for (i, c) in chans.iter().enumerate() {
            match (&c.comedi, comedi) {
                (None, true) => {
                    return Err(bad(
                        format!("io.{list}[{i}].comedi"),
                        "(missing)",
                        "backend = \"comedi\" needs every channel's place on the board, e.g. comedi = { subdevice = 1, channel = 0, range = 0, aref = \"ground\" } (`hydrohil io probe DEVICE` lists the subdevices)",
                    ));
                }
                (Some(_), false) => {
                    return Err(bad(
                        format!("io.{list}[{i}].comedi"),
                        "{ … }",
                        "a channel's comedi place is only for backend = \"comedi\"; remove it",
                    ));
                }
                (Some(p), true) => match p.safe_volts {
                    Some(v) if list == "inputs" => {
                        return Err(bad(
                            format!("io.{list}[{i}].comedi.safe_volts"),
                            v,
                            "safe_volts is for outputs only: a command channel's safe value is the plant's safe input",
                        ));
                    }
                    Some(v) if !v.is_finite() => {
                        return Err(bad(
                            format!("io.{list}[{i}].comedi.safe_volts"),
                            v,
                            "use a finite number of volts",
                        ));
                    }
                    _ => {}
                },
                (None, false) => {}
            }
        }
    }
    if comedi && io.lockstep {
        return Err(bad(
            "io.lockstep".into(),
            true,
            "backend = \"comedi\" exchanges voltages, it has no reply frame to wait for; use lockstep = false (and real-time pacing)",
        ));
    }
    Ok(())
}

/// Every channel resolved against the board: its range, largest code, safe volts.
#[derive(Debug, Clone, PartialEq)]
pub struct ComediLayout {
    /// The board description the channels were checked against.
    pub info: BoardInfo,
    /// `io.outputs`, in order.
    pub outputs: Vec<Resolved>,
    /// `io.inputs`, in order.
    pub inputs: Vec<Resolved>,
    /// Each output's safe volts.
    pub safe_volts: Vec<f32>,
    /// Signal names and ranges, outputs then inputs (for [`ComediLayout::table`]).
    names: Vec<(String, [f64; 2])>,
    volts: [f64; 2],
}

fn places(chans: &[ChannelSpec]) -> Vec<ComediChannel> {
    chans
        .iter()
        .filter_map(|c| c.comedi)
        .map(|p| ComediChannel {
            subdevice: p.subdevice,
            channel: p.channel,
            range: p.range,
            aref: p.aref.aref(),
        })
        .collect()
}

/// Checks `io`'s channels against the board `info` (the device's description, or one
/// written by hand in a test): [`validate_places`], then subdevice type, channel and range
/// indices, the same board channel twice, a range in volts that covers `io.volts`, a safe
/// value inside the output's range. Errors name the key, the value and what the board has.
pub fn resolve(io: &IoConfig, info: &BoardInfo) -> Result<ComediLayout, BoardError> {
    validate_places(io).map_err(|e| BoardError::Config(e.to_string()))?;
    let plan_err = |e: hydrohil_comedi::plan::PlanError| BoardError::Config(e.to_string());
    let outputs = info
        .resolve(Direction::Output, &places(&io.outputs))
        .map_err(plan_err)?;
    let inputs = info
        .resolve(Direction::Input, &places(&io.inputs))
        .map_err(plan_err)?;
    let [vmin, vmax] = io.volts;
    for (list, rs) in [("outputs", &outputs), ("inputs", &inputs)] {
        for (i, r) in rs.iter().enumerate() {
            let g = r.range;
            let key = format!("io.{list}[{i}].comedi.range");
            if g.unit != UNIT_VOLT {
                return Err(BoardError::Config(
                    bad(
                        key,
                        r.at.range,
                        format!(
                            "range {} of subdevice {} of {} is not in volts; choose a voltage range (`hydrohil io probe {}`)",
                            r.at.range, r.at.subdevice, info.device, info.device
                        ),
                    )
                    .to_string(),
                ));
            }
            let tol = 1e-9 * (g.max - g.min).abs().max(1.0);
            if vmin < g.min - tol || vmax > g.max + tol {
                return Err(BoardError::Config(
                    bad(
                        key,
                        r.at.range,
                        format!(
                            "range {} of subdevice {} of {} is [{}, {}] V, which does not cover io.volts = [{vmin}, {vmax}]; choose a range that does (`hydrohil io probe {}`) or narrow io.volts",
                            r.at.range, r.at.subdevice, info.device, g.min, g.max, info.device
                        ),
                    )
                    .to_string(),
                ));
            }
        }
    }
    let mut safe_volts = Vec::with_capacity(outputs.len());
    for (i, (r, c)) in outputs.iter().zip(&io.outputs).enumerate() {
        let g = r.range;
        let v = match c.comedi.and_then(|p| p.safe_volts) {
            Some(v) if v < g.min || v > g.max => {
                return Err(BoardError::Config(
                    bad(
                        format!("io.outputs[{i}].comedi.safe_volts"),
                        v,
                        format!("use a value inside the channel's range [{}, {}] V", g.min, g.max),
                    )
                    .to_string(),
                ));
            }
            Some(v) => v,
            None => 0.0f64.clamp(g.min, g.max),
        };
        safe_volts.push(v as f32);
    }
    Ok(ComediLayout {
        info: info.clone(),
        outputs,
        inputs,
        safe_volts,
        names: io
            .outputs
            .iter()
            .chain(&io.inputs)
            .map(|c| (c.signal.clone(), c.range))
            .collect(),
        volts: io.volts,
    })
}

impl ComediLayout {
    /// The quantisation step of a resolved channel \[V\]: `(max − min) / maxdata`.
    pub fn lsb_volts(r: &Resolved) -> f64 {
        (r.range.max - r.range.min) / f64::from(r.maxdata.max(1))
    }

    /// The channel table of the start-up banner: each channel's place, Comedi range,
    /// maxdata and quantisation step in volts and in signal units.
    pub fn table(&self) -> String {
        let mut s = format!(
            "comedi {}: driver {}, board {}\n",
            self.info.device, self.info.driver, self.info.board
        );
        let span = self.volts[1] - self.volts[0];
        let rows = self
            .outputs
            .iter()
            .map(|r| ("out", r))
            .chain(self.inputs.iter().map(|r| ("in ", r)));
        for (k, ((dir, r), (name, [lo, hi]))) in rows.zip(&self.names).enumerate() {
            let lsb = Self::lsb_volts(r);
            let aref = match r.at.aref {
                Aref::Ground => ArefKey::Ground,
                Aref::Common => ArefKey::Common,
                Aref::Diff => ArefKey::Diff,
            };
            s.push_str(&format!(
                "  {dir} {name:<8} subdevice {} channel {} range {} [{}, {}] V aref {}, maxdata {}, LSB {:.4} mV = {:.3e} signal units",
                r.at.subdevice,
                r.at.channel,
                r.at.range,
                r.range.min,
                r.range.max,
                aref.word(),
                r.maxdata,
                lsb * 1e3,
                lsb * (hi - lo).abs() / span
            ));
            if let Some(v) = self.safe_volts.get(k).filter(|_| dir == "out") {
                s.push_str(&format!(", safe {v} V"));
            }
            s.push('\n');
        }
        s
    }
}

/// A Comedi board as the executive's [`IoBoard`], over any device `D` (libcomedi's
/// [`hydrohil_comedi::device::ComediDaq`], or one in memory in tests).
pub struct ComediBoard<D: Daq> {
    daq: D,
    plan: InsnPlan,
    layout: ComediLayout,
    volts_in: Vec<f32>,
    fresh: bool,
    last_seq: u64,
    last_time: f64,
    counters: LinkCounters,
    exchange_ns: Option<u64>,
    safe_done: bool,
    last_errno: Option<i32>,
}

impl<D: Daq> ComediBoard<D> {
    /// Checks `io`'s channels against `daq`'s description ([`resolve`]) and builds the
    /// period's instruction list.
    pub fn new(daq: D, io: &IoConfig) -> Result<Self, BoardError> {
        let layout = resolve(io, daq.info())?;
        let at = |r: &Vec<Resolved>| r.iter().map(|r| r.at).collect::<Vec<_>>();
        let plan = InsnPlan::new(&at(&layout.outputs), &at(&layout.inputs));
        Ok(Self {
            volts_in: vec![0.0; layout.inputs.len()],
            daq,
            plan,
            layout,
            fresh: false,
            last_seq: 0,
            last_time: 0.0,
            counters: LinkCounters::default(),
            exchange_ns: None,
            safe_done: false,
            last_errno: None,
        })
    }

    /// The device.
    pub fn daq(&self) -> &D {
        &self.daq
    }

    /// The resolved channels.
    pub fn layout(&self) -> &ComediLayout {
        &self.layout
    }

    /// The `errno` of the last failed list, if any failed.
    pub fn last_errno(&self) -> Option<i32> {
        self.last_errno
    }

    /// One list: the outputs' codes (`out`, or the safe volts for `None`), then the
    /// inputs read. `Err` with the instructions done and the `errno` when it failed.
    /// Allocation-free.
    fn exchange(&mut self, out: Option<&[f32]>) -> Result<(), (usize, Option<i32>)> {
        for (i, r) in self.layout.outputs.iter().enumerate() {
            let v = f64::from(out.map_or(self.layout.safe_volts[i], |o| o[i]));
            if !(r.range.min..=r.range.max).contains(&v) {
                self.counters.clamped += 1;
            }
            self.plan
                .set_output(i, self.daq.from_phys(v, &r.range, r.maxdata));
        }
        let t0 = Instant::now();
        let done = self.daq.do_insnlist(&mut self.plan);
        self.exchange_ns = Some(t0.elapsed().as_nanos() as u64);
        let want = self.plan.insns().len();
        let n_out = self.layout.outputs.len();
        match done {
            Ok(n) if n == want => {
                self.counters.tx_frames += 1;
                if !self.layout.inputs.is_empty() {
                    self.counters.rx_frames += 1;
                }
                for (i, r) in self.layout.inputs.iter().enumerate() {
                    let code: Lsampl = self.plan.input(i);
                    if code == 0 || code >= r.maxdata {
                        self.counters.clamped += 1;
                    }
                    self.volts_in[i] = self.daq.to_phys(code, &r.range, r.maxdata) as f32;
                }
                self.fresh = true;
                Ok(())
            }
            Ok(n) => {
                if n >= n_out {
                    self.counters.tx_frames += 1;
                } else {
                    self.counters.tx_dropped += 1;
                }
                self.counters.rx_errors += 1;
                Err((n, None))
            }
            Err(errno) => {
                self.counters.tx_dropped += 1;
                self.counters.rx_errors += 1;
                self.last_errno = Some(errno);
                Err((0, Some(errno)))
            }
        }
    }
}

impl<D: Daq> IoBoard for ComediBoard<D> {
    fn output_channels(&self) -> usize {
        self.layout.outputs.len()
    }

    fn input_channels(&self) -> usize {
        self.layout.inputs.len()
    }

    /// The command volts read by the last period's list (once per list): a "frame" per
    /// successful list, so the watchdog trips only when lists fail.
    fn receive(&mut self, analog_in: &mut [f32]) -> Result<Option<FrameHeader>, BoardError> {
        if !self.fresh {
            return Ok(None);
        }
        self.fresh = false;
        for (d, s) in analog_in.iter_mut().zip(&self.volts_in) {
            *d = *s;
        }
        self.counters.rx_accepted += 1;
        Ok(Some(FrameHeader {
            kind: FrameKind::Command,
            seq: self.last_seq,
            sim_time: self.last_time,
            flags: 0,
            channels: self.volts_in.len() as u16,
        }))
    }

    /// The period's one list: the sensor volts (the safe volts while `flags` has
    /// `WATCHDOG_TRIPPED` or `PLANT_FROZEN`), then the command channels read.
    fn send(&mut self, seq: u64, sim_time: f64, fl: u16, analog_out: &[f32]) -> Result<(), BoardError> {
        self.last_seq = seq;
        self.last_time = sim_time;
        let safe = fl & (flags::WATCHDOG_TRIPPED | flags::PLANT_FROZEN) != 0;
        let ok = self.exchange(if safe { None } else { Some(analog_out) }).is_ok();
        self.safe_done = safe && ok;
        Ok(())
    }

    fn counters(&self) -> LinkCounters {
        self.counters
    }

    fn take_exchange_ns(&mut self) -> Option<u64> {
        self.exchange_ns.take()
    }

    fn go_safe(&mut self) -> Result<(), BoardError> {
        match self.exchange(None) {
            Ok(()) => {
                self.safe_done = true;
                Ok(())
            }
            Err((done, errno)) => Err(BoardError::Io {
                context: format!(
                    "{}: writing the safe output values ({done} of {} instructions done)",
                    self.layout.info.device,
                    self.plan.insns().len()
                ),
                source: match errno {
                    Some(e) => std::io::Error::other(self.daq.strerror(e)),
                    None => std::io::Error::other("the instruction list stopped early"),
                },
            }),
        }
    }

    fn describe(&self) -> Option<String> {
        Some(self.layout.table())
    }
}

impl<D: Daq> Drop for ComediBoard<D> {
    /// The outputs go to their safe volts before the device closes (unless the last list
    /// already wrote them).
    fn drop(&mut self) {
        if !self.safe_done
            && let Err(e) = self.go_safe()
        {
            eprintln!("warning: {e}");
        }
    }
}

/// Opens the device `io.device` and checks the channels against it.
#[cfg(feature = "comedi")]
pub fn open(io: &IoConfig) -> Result<Box<dyn IoBoard>, BoardError> {
    let path = io.device.to_string_lossy();
    let daq =
        hydrohil_comedi::device::ComediDaq::open(&path).map_err(|e| BoardError::Config(e.to_string()))?;
    Ok(Box::new(ComediBoard::new(daq, io)?))
}

/// This build has no libcomedi: refuses, saying how to get one that has.
#[cfg(not(feature = "comedi"))]
pub fn open(io: &IoConfig) -> Result<Box<dyn IoBoard>, BoardError> {
    Err(BoardError::Config(format!(
        "io.backend = \"comedi\" (device {}): this hydrohil was built without Comedi support; install libcomedi-dev and build with `cargo build --release --features comedi` (docs/hardware.md)",
        io.device.display()
    )))
}
