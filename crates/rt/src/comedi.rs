//! `backend = "comedi"`: one or several Comedi DAQ boards (Linux `comedi` drivers through
//! libcomedi) as the target's [`IoBoard`].
//!
//! Each channel of `io.outputs` / `io.inputs` says where it is with
//! `comedi = { device, subdevice, channel, range, aref, safe_volts }` ([`ComediPlace`]);
//! `device` defaults to `io.device`, so a rig of several boards (the paper's two Lab-PC+,
//! two analog outputs each) names the second board's device on its channels. The
//! engineering-unit map (`signal`, `range`, `io.volts`) stays the executive's. Opening
//! opens each distinct device once ([`device_paths`]: in order of first use, outputs then
//! inputs) and checks every place against its device's description ([`resolve_on`]:
//! subdevice type, channel and range indices, that the Comedi range covers `io.volts`,
//! that a safe value is inside it), so a wrong configuration fails at load naming the key,
//! the value and what the board has — testable without hardware by resolving against
//! [`BoardInfo`]s written by hand, the data `hydrohil io probe` prints.
//!
//! Per period the board does **one** `comedi_do_insnlist` per device
//! ([`Daq::do_insnlist`]) in [`IoBoard::send`], the devices one after another in
//! [`device_paths`] order: each list writes the step's sensor volts of that device
//! (converted by the device's `comedi_from_phys`, so the board's real resolution applies)
//! and then reads its command channels, which [`IoBoard::receive`] hands to the next step
//! (`comedi_to_phys`). The duration of all the lists together goes to the run report's
//! `board I/O` line. Step 0 runs on the plant's safe inputs (nothing read yet), as with
//! every backend.
//!
//! Safe outputs: while the watchdog is tripped or the plant is frozen (the sensor frame's
//! `WATCHDOG_TRIPPED` / `PLANT_FROZEN` flags), the lists write each output's `safe_volts`
//! instead of the plant's value; at the end of a run ([`IoBoard::go_safe`]: duration
//! reached, SIGINT/SIGTERM, board error) and when the board is dropped, one more list per
//! device writes them, on every device before any device closes. A list that stops early
//! (fewer instructions done) is counted (`rx_errors`, once per period; `tx_dropped` when
//! some writes did not happen) and the period's inputs are held, so a board that stops
//! answering trips the watchdog. A list the driver refuses as a whole
//! (`comedi_do_insnlist` returns −1) is a board error naming that device and its
//! `comedi_strerror`: the run stops, and its end writes the safe volts on every device.

use std::path::{Path, PathBuf};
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
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComediPlace {
    /// The Comedi device the channel is on, e.g. `/dev/comedi1`; default `io.device`.
    #[serde(default)]
    pub device: Option<PathBuf>,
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
                (Some(p), true) if p.device.as_ref().is_some_and(|d| d.as_os_str().is_empty()) => {
                    return Err(bad(
                        format!("io.{list}[{i}].comedi.device"),
                        "\"\"",
                        "name the channel's Comedi device, e.g. device = \"/dev/comedi1\", or omit it to use io.device",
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

/// The device of a channel: its `comedi.device`, else `io.device`.
fn device_of<'a>(io: &'a IoConfig, c: &'a ChannelSpec) -> &'a Path {
    c.comedi
        .as_ref()
        .and_then(|p| p.device.as_deref())
        .unwrap_or(&io.device)
}

/// The distinct devices of `io`'s channels, in order of first use (outputs, then inputs):
/// the order the board opens them and runs their instruction lists in.
pub fn device_paths(io: &IoConfig) -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = Vec::new();
    for c in io.outputs.iter().chain(&io.inputs) {
        let d = device_of(io, c);
        if !paths.iter().any(|p| p == d) {
            paths.push(d.to_path_buf());
        }
    }
    paths
}

/// The key that names `path` first: `io.outputs[i].comedi.device` of its first channel,
/// or `io.device` when that channel takes the default.
pub fn device_key(io: &IoConfig, path: &Path) -> String {
    for (list, chans) in lists(io) {
        for (i, c) in chans.iter().enumerate() {
            if device_of(io, c) == path {
                return match c.comedi.as_ref().and_then(|p| p.device.as_ref()) {
                    Some(_) => format!("io.{list}[{i}].comedi.device"),
                    None => "io.device".into(),
                };
            }
        }
    }
    "io.device".into()
}

/// Every channel resolved against its board: the board, its range, largest code, safe
/// volts.
#[derive(Debug, Clone, PartialEq)]
pub struct ComediLayout {
    /// The board descriptions the channels were checked against, in [`device_paths`]
    /// order.
    pub devices: Vec<BoardInfo>,
    /// `io.outputs`, in order.
    pub outputs: Vec<Resolved>,
    /// `io.inputs`, in order.
    pub inputs: Vec<Resolved>,
    /// Each output's device: an index into [`ComediLayout::devices`].
    pub output_device: Vec<usize>,
    /// Each input's device: an index into [`ComediLayout::devices`].
    pub input_device: Vec<usize>,
    /// Each output's safe volts.
    pub safe_volts: Vec<f32>,
    /// Signal names and ranges, outputs then inputs (for [`ComediLayout::table`]).
    names: Vec<(String, [f64; 2])>,
    volts: [f64; 2],
}

fn place(p: &ComediPlace) -> ComediChannel {
    ComediChannel {
        subdevice: p.subdevice,
        channel: p.channel,
        range: p.range,
        aref: p.aref.aref(),
    }
}

fn config_err(e: ConfigError) -> BoardError {
    BoardError::Config(e.to_string())
}

/// Checks `io`'s channels against the one board `info` (every channel on `io.device`, or
/// on the device `info` describes): [`resolve_on`] with one description.
pub fn resolve(io: &IoConfig, info: &BoardInfo) -> Result<ComediLayout, BoardError> {
    resolve_on(io, std::slice::from_ref(info))
}

/// Checks `io`'s channels against the boards `infos` (the devices' descriptions, or ones
/// written by hand in a test), each channel against the description whose `device` is
/// the channel's device: [`validate_places`], then subdevice type, channel and range
/// indices, the same board channel twice, a range in volts that covers `io.volts`, a safe
/// value inside the output's range. Errors name the key, the value and what the board
/// has; a channel whose device has no description is an error naming its
/// `comedi.device` (or `io.device`) key. [`ComediLayout::devices`] are in
/// [`device_paths`] order.
pub fn resolve_on(io: &IoConfig, infos: &[BoardInfo]) -> Result<ComediLayout, BoardError> {
    validate_places(io).map_err(config_err)?;
    let plan_err = |e: hydrohil_comedi::plan::PlanError| BoardError::Config(e.to_string());
    let paths = device_paths(io);
    let mut devices = Vec::with_capacity(paths.len());
    for p in &paths {
        let info = infos.iter().find(|i| Path::new(&i.device) == p).ok_or_else(|| {
            config_err(bad(
                device_key(io, p),
                format!("\"{}\"", p.display()),
                format!(
                    "no such Comedi device here; the devices are: {}",
                    infos
                        .iter()
                        .map(|i| i.device.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        })?;
        devices.push(info.clone());
    }
    let resolve_list =
        |chans: &[ChannelSpec], dir: Direction| -> Result<(Vec<Resolved>, Vec<usize>), BoardError> {
            let dev: Vec<usize> = chans
                .iter()
                .map(|c| paths.iter().position(|p| p == device_of(io, c)).unwrap_or(0))
                .collect();
            let mut res: Vec<Option<Resolved>> = vec![None; chans.len()];
            for (d, info) in devices.iter().enumerate() {
                let on: Vec<(usize, ComediChannel)> = chans
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| dev[*i] == d)
                    .filter_map(|(i, c)| c.comedi.as_ref().map(|p| (i, place(p))))
                    .collect();
                let r = info.resolve_indexed(dir, &on).map_err(plan_err)?;
                for ((i, _), r) in on.iter().zip(r) {
                    res[*i] = Some(r);
                }
            }
            Ok((res.into_iter().flatten().collect(), dev))
        };
    let (outputs, output_device) = resolve_list(&io.outputs, Direction::Output)?;
    let (inputs, input_device) = resolve_list(&io.inputs, Direction::Input)?;
    let [vmin, vmax] = io.volts;
    for (list, rs, ds) in [
        ("outputs", &outputs, &output_device),
        ("inputs", &inputs, &input_device),
    ] {
        for (i, (r, &d)) in rs.iter().zip(ds).enumerate() {
            let g = r.range;
            let dev = &devices[d].device;
            let key = format!("io.{list}[{i}].comedi.range");
            if g.unit != UNIT_VOLT {
                return Err(config_err(bad(
                    key,
                    r.at.range,
                    format!(
                        "range {} of subdevice {} of {dev} is not in volts; choose a voltage range (`hydrohil io probe {dev}`)",
                        r.at.range, r.at.subdevice
                    ),
                )));
            }
            let tol = 1e-9 * (g.max - g.min).abs().max(1.0);
            if vmin < g.min - tol || vmax > g.max + tol {
                return Err(config_err(bad(
                    key,
                    r.at.range,
                    format!(
                        "range {} of subdevice {} of {dev} is [{}, {}] V, which does not cover io.volts = [{vmin}, {vmax}]; choose a range that does (`hydrohil io probe {dev}`) or narrow io.volts",
                        r.at.range, r.at.subdevice, g.min, g.max
                    ),
                )));
            }
        }
    }
    let mut safe_volts = Vec::with_capacity(outputs.len());
    for (i, (r, c)) in outputs.iter().zip(&io.outputs).enumerate() {
        let g = r.range;
        let v = match c.comedi.as_ref().and_then(|p| p.safe_volts) {
            Some(v) if v < g.min || v > g.max => {
                return Err(config_err(bad(
                    format!("io.outputs[{i}].comedi.safe_volts"),
                    v,
                    format!("use a value inside the channel's range [{}, {}] V", g.min, g.max),
                )));
            }
            Some(v) => v,
            None => 0.0f64.clamp(g.min, g.max),
        };
        safe_volts.push(v as f32);
    }
    Ok(ComediLayout {
        devices,
        outputs,
        inputs,
        output_device,
        input_device,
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

    /// The channel table of the start-up banner: one line per device (its driver and
    /// board), then each channel's place (with its device when there are several), Comedi
    /// range, maxdata and quantisation step in volts and in signal units.
    pub fn table(&self) -> String {
        let mut s = String::new();
        for info in &self.devices {
            s.push_str(&format!(
                "comedi {}: driver {}, board {}\n",
                info.device, info.driver, info.board
            ));
        }
        let span = self.volts[1] - self.volts[0];
        let rows = self
            .outputs
            .iter()
            .zip(&self.output_device)
            .map(|r| ("out", r))
            .chain(self.inputs.iter().zip(&self.input_device).map(|r| ("in ", r)));
        for (k, ((dir, (r, &d)), (name, [lo, hi]))) in rows.zip(&self.names).enumerate() {
            let lsb = Self::lsb_volts(r);
            let aref = match r.at.aref {
                Aref::Ground => ArefKey::Ground,
                Aref::Common => ArefKey::Common,
                Aref::Diff => ArefKey::Diff,
            };
            let on = if self.devices.len() > 1 {
                format!("{} ", self.devices[d].device)
            } else {
                String::new()
            };
            s.push_str(&format!(
                "  {dir} {name:<8} {on}subdevice {} channel {} range {} [{}, {}] V aref {}, maxdata {}, LSB {:.4} mV = {:.3e} signal units",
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

/// One device of a board: the device, its period's list, and which of `io.outputs` /
/// `io.inputs` its list's writes and reads are.
struct Unit<D> {
    daq: D,
    plan: InsnPlan,
    outputs: Box<[usize]>,
    inputs: Box<[usize]>,
    /// The last list's result.
    done: Result<usize, i32>,
}

/// A failed list: the device (index), the instructions done, the `errno` if the call
/// failed as a whole.
#[derive(Debug, Clone, Copy)]
struct Failure {
    unit: usize,
    done: usize,
    errno: Option<i32>,
}

/// A Comedi board of one or several devices as the executive's [`IoBoard`], over any
/// device `D` (libcomedi's [`hydrohil_comedi::device::ComediDaq`], or one in memory in
/// tests).
pub struct ComediBoard<D: Daq> {
    units: Vec<Unit<D>>,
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
    /// One device for every channel: [`ComediBoard::with_devices`] with `daq` alone.
    pub fn new(daq: D, io: &IoConfig) -> Result<Self, BoardError> {
        Self::with_devices(vec![daq], io)
    }

    /// Checks `io`'s channels against the devices' descriptions ([`resolve_on`]: each
    /// channel against the device whose description's `device` is the channel's device)
    /// and builds each device's instruction list. Every device must be used by a channel,
    /// and no path given twice.
    pub fn with_devices(daqs: Vec<D>, io: &IoConfig) -> Result<Self, BoardError> {
        let infos: Vec<BoardInfo> = daqs.iter().map(|d| d.info().clone()).collect();
        let layout = resolve_on(io, &infos)?;
        let mut slots: Vec<Option<D>> = daqs.into_iter().map(Some).collect();
        let mut units = Vec::with_capacity(layout.devices.len());
        for (d, info) in layout.devices.iter().enumerate() {
            let at = infos.iter().position(|i| i.device == info.device).unwrap_or(0);
            let daq = slots[at].take().ok_or_else(|| {
                BoardError::Config(format!("the Comedi device {} is given twice", info.device))
            })?;
            let pick = |devs: &[usize]| -> Box<[usize]> {
                devs.iter()
                    .enumerate()
                    .filter(|(_, e)| **e == d)
                    .map(|(i, _)| i)
                    .collect()
            };
            let (outputs, inputs) = (pick(&layout.output_device), pick(&layout.input_device));
            let plan = InsnPlan::new(
                &outputs.iter().map(|&i| layout.outputs[i].at).collect::<Vec<_>>(),
                &inputs.iter().map(|&i| layout.inputs[i].at).collect::<Vec<_>>(),
            );
            units.push(Unit {
                daq,
                plan,
                outputs,
                inputs,
                done: Ok(0),
            });
        }
        if let Some(unused) = slots.iter().flatten().next() {
            return Err(BoardError::Config(format!(
                "the Comedi device {} is given twice or used by no channel",
                unused.info().device
            )));
        }
        Ok(Self {
            volts_in: vec![0.0; layout.inputs.len()],
            units,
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

    /// The first device (the only one of a one-device board).
    pub fn daq(&self) -> &D {
        &self.units[0].daq
    }

    /// The devices, in [`device_paths`] order (the order of their lists).
    pub fn daqs(&self) -> impl Iterator<Item = &D> {
        self.units.iter().map(|u| &u.daq)
    }

    /// The resolved channels.
    pub fn layout(&self) -> &ComediLayout {
        &self.layout
    }

    /// The `errno` of the last list that failed as a whole, if any did.
    pub fn last_errno(&self) -> Option<i32> {
        self.last_errno
    }

    /// One list per device, in order: the outputs' codes (`out`, or the safe volts for
    /// `None`), then the inputs read. Every device's list runs even when an earlier one
    /// failed; `Err` names the first that failed. Allocation-free.
    fn exchange(&mut self, out: Option<&[f32]>) -> Result<(), Failure> {
        let layout = &self.layout;
        for u in &mut self.units {
            for (j, &i) in u.outputs.iter().enumerate() {
                let r = &layout.outputs[i];
                let v = f64::from(out.map_or(layout.safe_volts[i], |o| o[i]));
                if !(r.range.min..=r.range.max).contains(&v) {
                    self.counters.clamped += 1;
                }
                u.plan.set_output(j, u.daq.from_phys(v, &r.range, r.maxdata));
            }
        }
        let t0 = Instant::now();
        for u in &mut self.units {
            u.done = u.daq.do_insnlist(&mut u.plan);
        }
        self.exchange_ns = Some(t0.elapsed().as_nanos() as u64);
        let mut failure = None;
        let mut writes_done = true;
        for (k, u) in self.units.iter().enumerate() {
            let want = u.plan.insns().len();
            match u.done {
                Ok(n) if n == want => {
                    for (j, &i) in u.inputs.iter().enumerate() {
                        let r = &layout.inputs[i];
                        let code: Lsampl = u.plan.input(j);
                        if code == 0 || code >= r.maxdata {
                            self.counters.clamped += 1;
                        }
                        self.volts_in[i] = u.daq.to_phys(code, &r.range, r.maxdata) as f32;
                    }
                }
                Ok(n) => {
                    writes_done &= n >= u.outputs.len();
                    failure.get_or_insert(Failure {
                        unit: k,
                        done: n,
                        errno: None,
                    });
                }
                Err(errno) => {
                    writes_done = false;
                    self.last_errno = Some(errno);
                    failure.get_or_insert(Failure {
                        unit: k,
                        done: 0,
                        errno: Some(errno),
                    });
                }
            }
        }
        if writes_done {
            self.counters.tx_frames += 1;
        } else {
            self.counters.tx_dropped += 1;
        }
        match failure {
            None => {
                if !layout.inputs.is_empty() {
                    self.counters.rx_frames += 1;
                }
                self.fresh = true;
                Ok(())
            }
            Some(f) => {
                self.counters.rx_errors += 1;
                Err(f)
            }
        }
    }

    /// The board error of a failed list: the device, its driver and board, what was
    /// being done, the instructions done, `comedi_strerror`.
    fn failure_error(&self, f: Failure, what: &str) -> BoardError {
        let u = &self.units[f.unit];
        let info = u.daq.info();
        BoardError::Io {
            context: format!(
                "Comedi device {} ({} {}): {what} ({} of {} instructions done)",
                info.device,
                info.driver,
                info.board,
                f.done,
                u.plan.insns().len()
            ),
            source: match f.errno {
                Some(e) => std::io::Error::other(u.daq.strerror(e)),
                None => std::io::Error::other("the instruction list stopped early"),
            },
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

    /// The command volts read by the last period's lists (once per period): a "frame" per
    /// period whose lists all succeeded, so the watchdog trips only when lists fail.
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

    /// The period's lists, one per device: the sensor volts (the safe volts while `flags`
    /// has `WATCHDOG_TRIPPED` or `PLANT_FROZEN`), then the command channels read. A list
    /// the driver refuses as a whole is a board error naming the device.
    fn send(&mut self, seq: u64, sim_time: f64, fl: u16, analog_out: &[f32]) -> Result<(), BoardError> {
        self.last_seq = seq;
        self.last_time = sim_time;
        let safe = fl & (flags::WATCHDOG_TRIPPED | flags::PLANT_FROZEN) != 0;
        match self.exchange(if safe { None } else { Some(analog_out) }) {
            Ok(()) => {
                self.safe_done = safe;
                Ok(())
            }
            Err(f) => {
                self.safe_done = false;
                match f.errno {
                    Some(_) => Err(self.failure_error(f, "the period's instruction list failed")),
                    None => Ok(()),
                }
            }
        }
    }

    fn counters(&self) -> LinkCounters {
        self.counters
    }

    fn take_exchange_ns(&mut self) -> Option<u64> {
        self.exchange_ns.take()
    }

    /// One more list per device writes the safe volts (every device's, even when one
    /// fails); the error names the first device that failed.
    fn go_safe(&mut self) -> Result<(), BoardError> {
        match self.exchange(None) {
            Ok(()) => {
                self.safe_done = true;
                Ok(())
            }
            Err(f) => Err(self.failure_error(f, "writing the safe output values")),
        }
    }

    fn describe(&self) -> Option<String> {
        Some(self.layout.table())
    }
}

impl<D: Daq> Drop for ComediBoard<D> {
    /// The outputs of every device go to their safe volts before any device closes
    /// (unless the last lists already wrote them).
    fn drop(&mut self) {
        if !self.safe_done
            && let Err(e) = self.go_safe()
        {
            eprintln!("warning: {e}");
        }
    }
}

/// Opens each device of `io`'s channels once, in [`device_paths`] order, with `open`
/// (libcomedi's `comedi_open`, or an in-memory device in tests), and checks the channels
/// against them ([`ComediBoard::with_devices`]). A device that cannot be opened is an
/// error naming the key that names it (`io.device`, or the first channel's
/// `io.outputs[i].comedi.device`), its path and `open`'s message.
pub fn open_devices<D: Daq, E: std::fmt::Display>(
    io: &IoConfig,
    mut open: impl FnMut(&str) -> Result<D, E>,
) -> Result<ComediBoard<D>, BoardError> {
    let mut daqs = Vec::new();
    for p in device_paths(io) {
        let daq = open(&p.to_string_lossy())
            .map_err(|e| BoardError::Config(format!("{} = \"{}\": {e}", device_key(io, &p), p.display())))?;
        daqs.push(daq);
    }
    ComediBoard::with_devices(daqs, io)
}

/// Opens the devices of `io`'s channels through libcomedi ([`open_devices`]).
#[cfg(feature = "comedi")]
pub fn open(io: &IoConfig) -> Result<Box<dyn IoBoard>, BoardError> {
    Ok(Box::new(open_devices(
        io,
        hydrohil_comedi::device::ComediDaq::open,
    )?))
}

/// This build has no libcomedi: refuses, saying how to get one that has.
#[cfg(not(feature = "comedi"))]
pub fn open(io: &IoConfig) -> Result<Box<dyn IoBoard>, BoardError> {
    let devices: Vec<String> = device_paths(io).iter().map(|p| p.display().to_string()).collect();
    Err(BoardError::Config(format!(
        "io.backend = \"comedi\" (device {}): this hydrohil was built without Comedi support; install libcomedi-dev and build with `cargo build --release --features comedi` (docs/hardware.md)",
        if devices.is_empty() {
            io.device.display().to_string()
        } else {
            devices.join(", ")
        }
    )))
}
