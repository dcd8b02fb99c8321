//! Board descriptions, channel checks and the per-period instruction list.

use std::fmt;

use thiserror::Error;

use crate::ffi::{
    AREF_COMMON, AREF_DIFF, AREF_GROUND, ComediInsn, ComediInsnlist, ComediRange, INSN_READ, INSN_WRITE,
    Lsampl, SUBD_AI, SUBD_AO, UNIT_MA, UNIT_VOLT, cr_pack,
};

/// Analog reference of a channel (`aref`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aref {
    /// Referenced single-ended (`"ground"`, `AREF_GROUND`).
    Ground,
    /// Non-referenced single-ended (`"common"`, `AREF_COMMON`).
    Common,
    /// Differential (`"diff"`, `AREF_DIFF`).
    Diff,
}

impl Aref {
    /// From the configuration word: `"ground"`, `"common"` or `"diff"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "ground" => Some(Self::Ground),
            "common" => Some(Self::Common),
            "diff" => Some(Self::Diff),
            _ => None,
        }
    }

    /// The `AREF_…` code.
    pub const fn code(self) -> u32 {
        match self {
            Self::Ground => AREF_GROUND,
            Self::Common => AREF_COMMON,
            Self::Diff => AREF_DIFF,
        }
    }
}

/// Where one hydrohil channel is on the board.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ComediChannel {
    /// Subdevice index (an analog output subdevice for sensor channels, analog input for
    /// command channels).
    pub subdevice: u32,
    /// Channel index on the subdevice.
    pub channel: u32,
    /// Range index (`comedi_get_range`).
    pub range: u32,
    /// Analog reference.
    pub aref: Aref,
}

/// Direction of a channel, seen from the target (as in hydrohil-rt).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Sensor channel: target → controller, an analog output (`COMEDI_SUBD_AO`).
    Output,
    /// Command channel: controller → target, an analog input (`COMEDI_SUBD_AI`).
    Input,
}

impl Direction {
    fn word(self) -> &'static str {
        match self {
            Self::Output => "outputs",
            Self::Input => "inputs",
        }
    }
    fn subd_type(self) -> i32 {
        match self {
            Self::Output => SUBD_AO,
            Self::Input => SUBD_AI,
        }
    }
}

/// One subdevice of a board.
#[derive(Debug, Clone, PartialEq)]
pub struct SubdeviceInfo {
    /// `COMEDI_SUBD_…` type.
    pub kind: i32,
    /// Number of channels.
    pub channels: u32,
    /// Largest raw code (of channel 0; 4095 for a 12-bit converter).
    pub maxdata: u32,
    /// The ranges (of channel 0), by index.
    pub ranges: Vec<ComediRange>,
}

/// What `comedi_board_info` / `hydrohil io probe` shows: the driver, the board and its
/// subdevices.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardInfo {
    /// Device path, e.g. `/dev/comedi0`.
    pub device: String,
    /// Kernel driver, e.g. `ni_labpc`.
    pub driver: String,
    /// Board name, e.g. `lab-pc+`.
    pub board: String,
    /// Subdevices by index.
    pub subdevices: Vec<SubdeviceInfo>,
}

/// Name of a `COMEDI_SUBD_…` type.
pub fn subdevice_type_name(kind: i32) -> &'static str {
    match kind {
        0 => "unused",
        1 => "analog input",
        2 => "analog output",
        3 => "digital input",
        4 => "digital output",
        5 => "digital I/O",
        6 => "counter",
        7 => "timer",
        8 => "memory",
        9 => "calibration",
        10 => "processor",
        11 => "serial",
        12 => "PWM",
        _ => "unknown",
    }
}

fn unit_name(u: u32) -> &'static str {
    match u {
        UNIT_VOLT => "V",
        UNIT_MA => "mA",
        _ => "",
    }
}

impl fmt::Display for BoardInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}: driver {}, board {}", self.device, self.driver, self.board)?;
        for (i, s) in self.subdevices.iter().enumerate() {
            write!(f, "  subdevice {i}: {}", subdevice_type_name(s.kind))?;
            if s.kind == SUBD_AI || s.kind == SUBD_AO {
                writeln!(f, ", {} channels, maxdata {}, ranges:", s.channels, s.maxdata)?;
                for (r, g) in s.ranges.iter().enumerate() {
                    writeln!(f, "    range {r}: [{}, {}] {}", g.min, g.max, unit_name(g.unit))?;
                }
            } else {
                writeln!(f, ", {} channels", s.channels)?;
            }
        }
        Ok(())
    }
}

/// A channel the board does not have.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The subdevice index is beyond the board's.
    #[error(
        "io.{list}[{index}].comedi: subdevice = {subdevice}, but {device} ({board}) has subdevices 0..={last}"
    )]
    NoSubdevice {
        /// `outputs` or `inputs`.
        list: &'static str,
        /// Position in the list.
        index: usize,
        /// The configured subdevice.
        subdevice: u32,
        /// Device path.
        device: String,
        /// Board name.
        board: String,
        /// The last subdevice index.
        last: usize,
    },
    /// The subdevice is not of the kind the direction needs.
    #[error(
        "io.{list}[{index}].comedi: subdevice = {subdevice} of {device} is {found}; {list} need an {want} subdevice"
    )]
    WrongKind {
        /// `outputs` or `inputs`.
        list: &'static str,
        /// Position in the list.
        index: usize,
        /// The configured subdevice.
        subdevice: u32,
        /// Device path.
        device: String,
        /// What it is.
        found: &'static str,
        /// What it must be.
        want: &'static str,
    },
    /// The channel index is beyond the subdevice's.
    #[error(
        "io.{list}[{index}].comedi: channel = {channel}, but subdevice {subdevice} of {device} has channels 0..={last}"
    )]
    NoChannel {
        /// `outputs` or `inputs`.
        list: &'static str,
        /// Position in the list.
        index: usize,
        /// The configured channel.
        channel: u32,
        /// Its subdevice.
        subdevice: u32,
        /// Device path.
        device: String,
        /// The last channel index.
        last: u32,
    },
    /// The range index is beyond the subdevice's.
    #[error(
        "io.{list}[{index}].comedi: range = {range}, but subdevice {subdevice} of {device} has ranges 0..={last} (`hydrohil io probe {device}` lists them)"
    )]
    NoRange {
        /// `outputs` or `inputs`.
        list: &'static str,
        /// Position in the list.
        index: usize,
        /// The configured range.
        range: u32,
        /// Its subdevice.
        subdevice: u32,
        /// Device path.
        device: String,
        /// The last range index.
        last: usize,
    },
    /// The same board channel twice in one direction.
    #[error(
        "io.{list}[{index}].comedi: subdevice {subdevice} channel {channel} of {device} is already io.{list}[{first}]"
    )]
    Twice {
        /// `outputs` or `inputs`.
        list: &'static str,
        /// Position in the list.
        index: usize,
        /// Position of the first use.
        first: usize,
        /// Device path.
        device: String,
        /// Subdevice.
        subdevice: u32,
        /// Channel.
        channel: u32,
    },
}

/// A checked channel: where it is, its range and largest code.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolved {
    /// The channel.
    pub at: ComediChannel,
    /// Its range.
    pub range: ComediRange,
    /// Its largest code.
    pub maxdata: u32,
}

impl BoardInfo {
    /// Checks `channels` of `dir` against the board; their ranges and largest codes.
    pub fn resolve(&self, dir: Direction, channels: &[ComediChannel]) -> Result<Vec<Resolved>, PlanError> {
        let indexed: Vec<_> = channels.iter().copied().enumerate().collect();
        self.resolve_indexed(dir, &indexed)
    }

    /// Like [`BoardInfo::resolve`], for the channels of a list that are on this board:
    /// each with its position in the whole list, which the errors name (several boards
    /// share one `io.outputs` list).
    pub fn resolve_indexed(
        &self,
        dir: Direction,
        channels: &[(usize, ComediChannel)],
    ) -> Result<Vec<Resolved>, PlanError> {
        let list = dir.word();
        let mut out: Vec<Resolved> = Vec::with_capacity(channels.len());
        for &(index, ref c) in channels {
            let s = self
                .subdevices
                .get(c.subdevice as usize)
                .ok_or_else(|| PlanError::NoSubdevice {
                    list,
                    index,
                    subdevice: c.subdevice,
                    device: self.device.clone(),
                    board: self.board.clone(),
                    last: self.subdevices.len().saturating_sub(1),
                })?;
            if s.kind != dir.subd_type() {
                return Err(PlanError::WrongKind {
                    list,
                    index,
                    subdevice: c.subdevice,
                    device: self.device.clone(),
                    found: subdevice_type_name(s.kind),
                    want: subdevice_type_name(dir.subd_type()),
                });
            }
            if c.channel >= s.channels {
                return Err(PlanError::NoChannel {
                    list,
                    index,
                    channel: c.channel,
                    subdevice: c.subdevice,
                    device: self.device.clone(),
                    last: s.channels.saturating_sub(1),
                });
            }
            let range = *s.ranges.get(c.range as usize).ok_or_else(|| PlanError::NoRange {
                list,
                index,
                range: c.range,
                subdevice: c.subdevice,
                device: self.device.clone(),
                last: s.ranges.len().saturating_sub(1),
            })?;
            if let Some(first) = out
                .iter()
                .position(|r| r.at.subdevice == c.subdevice && r.at.channel == c.channel)
            {
                return Err(PlanError::Twice {
                    list,
                    index,
                    first: channels[first].0,
                    device: self.device.clone(),
                    subdevice: c.subdevice,
                    channel: c.channel,
                });
            }
            out.push(Resolved {
                at: *c,
                range,
                maxdata: s.maxdata,
            });
        }
        Ok(out)
    }
}

/// Every write and read of one period as one instruction list: one `INSN_WRITE` of one
/// sample per output, then one `INSN_READ` of one sample per input, over fixed buffers
/// (built once; the per-period path only stores and loads codes).
pub struct InsnPlan {
    insns: Box<[ComediInsn]>,
    data: Box<[Lsampl]>,
    outputs: usize,
}

// SAFETY: the raw pointers point into `data`, owned by the plan and moved with it.
unsafe impl Send for InsnPlan {}

impl InsnPlan {
    /// The list for `outputs` (written first) and `inputs` (read after).
    pub fn new(outputs: &[ComediChannel], inputs: &[ComediChannel]) -> Self {
        let n = outputs.len() + inputs.len();
        let mut data = vec![0 as Lsampl; n].into_boxed_slice();
        let base = data.as_mut_ptr();
        let insns: Box<[ComediInsn]> = outputs
            .iter()
            .map(|c| (INSN_WRITE, c))
            .chain(inputs.iter().map(|c| (INSN_READ, c)))
            .enumerate()
            .map(|(i, (insn, c))| ComediInsn {
                insn,
                n: 1,
                // SAFETY: i < n = data.len().
                data: unsafe { base.add(i) },
                subdev: c.subdevice,
                chanspec: cr_pack(c.channel, c.range, c.aref.code()),
                unused: [0; 3],
            })
            .collect();
        Self {
            insns,
            data,
            outputs: outputs.len(),
        }
    }

    /// The instructions, in list order.
    pub fn insns(&self) -> &[ComediInsn] {
        &self.insns
    }

    /// Sets the code output `i` writes.
    pub fn set_output(&mut self, i: usize, code: Lsampl) {
        self.data[i] = code;
    }

    /// The code input `i` read in the last exchange.
    pub fn input(&self, i: usize) -> Lsampl {
        self.data[self.outputs + i]
    }

    /// The code of instruction `i`'s sample (outputs first, then inputs).
    pub fn sample(&self, i: usize) -> Lsampl {
        self.data[i]
    }

    /// Stores `code` as input `i`'s sample, as the driver does (for tests).
    pub fn store_input(&mut self, i: usize, code: Lsampl) {
        self.data[self.outputs + i] = code;
    }

    /// The `comedi_insnlist` to hand to `comedi_do_insnlist`; valid while `self` lives
    /// and is not otherwise borrowed.
    pub fn as_list(&mut self) -> ComediInsnlist {
        ComediInsnlist {
            n_insns: self.insns.len() as u32,
            insns: self.insns.as_mut_ptr(),
        }
    }
}
