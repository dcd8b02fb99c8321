//! Analog channels: one named signal ↔ volts, quantised and clamped like a real ADC/DAC.
//!
//! The signal range `[lo, hi]` maps linearly onto the board range `[vmin, vmax]`
//! (`lo ↦ vmin`, `hi ↦ vmax`; `lo > hi` inverts the polarity). A converter of `bits`
//! resolution has `2^bits` codes `0 ..= 2^bits − 1`; code `c` is the voltage
//! `vmin + c · q` with the **quantisation step `q = (vmax − vmin) / (2^bits − 1)`**, so both
//! range ends are exactly representable (12 bits, ±10 V: q = 4.884 mV). Conversion rounds to
//! the nearest code and clamps to the range, so the round-trip error is at most q/2 in
//! volts, i.e. `|hi − lo| / (2^bits − 1) / 2` in signal units, inside the range.
//! Non-finite inputs: +∞ → top code, −∞ → bottom code, NaN → the code nearest 0 V.

use serde::Deserialize;
use thiserror::Error;

use crate::protocol::MAX_CHANNELS;

/// Default converter resolution \[bits\] (the paper's boards).
pub const DEFAULT_BITS: u32 = 12;
/// Default board voltage range \[V\].
pub const DEFAULT_VOLTS: [f64; 2] = [-10.0, 10.0];

/// One channel as written in the configuration: `{ signal = "theta1", range = [0.0, 4.71] }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// Plant signal name (an output name for analog outputs, an input name for inputs).
    pub signal: String,
    /// Signal values mapped onto the board's `[vmin, vmax]`: `[lo, hi]`.
    pub range: [f64; 2],
    /// Where the channel is on a Comedi board (`backend = "comedi"` only, and required
    /// there): `comedi = { subdevice = 1, channel = 0, range = 0, aref = "ground" }`.
    #[serde(default)]
    pub comedi: Option<crate::comedi::ComediPlace>,
}

/// Direction of a channel, as seen from the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Target → controller (a plant output, "sensor"): the target's DAC.
    Output,
    /// Controller → target (a plant input, "command"): the target's ADC.
    Input,
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Output => "output",
            Self::Input => "input",
        })
    }
}

/// A channel configuration problem.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ChannelError {
    /// The signal named by a channel is not one the plant has.
    #[error("{direction} channel {index}: unknown signal \"{signal}\"; valid {direction} signals: {valid}")]
    UnknownSignal {
        /// Direction of the channel.
        direction: Direction,
        /// Channel position in its list.
        index: usize,
        /// The bad name.
        signal: String,
        /// Comma-separated list of valid names.
        valid: String,
    },
    /// Signal range empty or not finite.
    #[error("channel \"{signal}\": range [{lo}, {hi}] must be two different finite numbers")]
    BadRange {
        /// Signal name.
        signal: String,
        /// Range start.
        lo: f64,
        /// Range end.
        hi: f64,
    },
    /// Board voltage range not increasing or not finite.
    #[error("board volts [{vmin}, {vmax}] must be finite with vmin < vmax")]
    BadVolts {
        /// Lower end.
        vmin: f64,
        /// Upper end.
        vmax: f64,
    },
    /// Unsupported resolution.
    #[error("bits = {bits} is not supported; allowed: 1 ..= 24")]
    BadBits {
        /// Requested resolution.
        bits: u32,
    },
    /// More channels than a frame can carry.
    #[error("{count} {direction} channels configured; at most {max} allowed")]
    TooMany {
        /// Direction.
        direction: Direction,
        /// Channels configured.
        count: usize,
        /// [`MAX_CHANNELS`].
        max: usize,
    },
    /// Two input channels drive the same plant input.
    #[error("plant input \"{signal}\" is driven by more than one input channel; each input may appear once")]
    DuplicateInput {
        /// Signal name.
        signal: String,
    },
}

/// The converter shared by all channels of a board: resolution and voltage range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converter {
    bits: u32,
    vmin: f64,
    vmax: f64,
    top: f64,
}

impl Converter {
    /// A converter of `bits` resolution over `[vmin, vmax]` volts.
    pub fn new(bits: u32, vmin: f64, vmax: f64) -> Result<Self, ChannelError> {
        if !(1..=24).contains(&bits) {
            return Err(ChannelError::BadBits { bits });
        }
        if !(vmin.is_finite() && vmax.is_finite() && vmin < vmax) {
            return Err(ChannelError::BadVolts { vmin, vmax });
        }
        Ok(Self {
            bits,
            vmin,
            vmax,
            top: ((1u32 << bits) - 1) as f64,
        })
    }

    /// Resolution \[bits\].
    pub fn bits(&self) -> u32 {
        self.bits
    }

    /// Voltage range `[vmin, vmax]`.
    pub fn volts(&self) -> [f64; 2] {
        [self.vmin, self.vmax]
    }

    /// The quantisation step `q = (vmax − vmin) / (2^bits − 1)` \[V\].
    pub fn lsb(&self) -> f64 {
        (self.vmax - self.vmin) / self.top
    }

    /// The code nearest `volts` (clamped to `0 ..= 2^bits − 1`).
    pub fn code(&self, volts: f64) -> u32 {
        let v = if volts.is_nan() { 0.0 } else { volts };
        let c = ((v - self.vmin) / self.lsb()).round();
        c.clamp(0.0, self.top) as u32
    }

    /// The voltage of `code`.
    pub fn volts_of(&self, code: u32) -> f64 {
        self.vmin + code as f64 * self.lsb()
    }

    /// `volts` rounded to the nearest code and clamped.
    pub fn quantise(&self, volts: f64) -> f64 {
        self.volts_of(self.code(volts))
    }
}

/// A resolved channel: signal index plus linear map and converter.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogChannel {
    /// Signal name.
    pub signal: String,
    /// Index of the signal in the plant's output (or input) names.
    pub index: usize,
    lo: f64,
    hi: f64,
    conv: Converter,
}

impl AnalogChannel {
    /// Builds a channel mapping signal `[lo, hi]` onto the converter's range.
    pub fn new(signal: &str, index: usize, range: [f64; 2], conv: Converter) -> Result<Self, ChannelError> {
        let [lo, hi] = range;
        if !(lo.is_finite() && hi.is_finite() && lo != hi) {
            return Err(ChannelError::BadRange {
                signal: signal.to_owned(),
                lo,
                hi,
            });
        }
        Ok(Self {
            signal: signal.to_owned(),
            index,
            lo,
            hi,
            conv,
        })
    }

    /// Signal range `[lo, hi]`.
    pub fn range(&self) -> [f64; 2] {
        [self.lo, self.hi]
    }

    /// The converter.
    pub fn converter(&self) -> &Converter {
        &self.conv
    }

    /// Quantisation step in signal units: `|hi − lo| / (2^bits − 1)`.
    pub fn lsb_signal(&self) -> f64 {
        (self.hi - self.lo).abs() / self.conv.top
    }

    /// Signal value → volts (clamped, quantised): what the target's DAC puts out.
    pub fn to_volts(&self, value: f64) -> f32 {
        let [vmin, vmax] = self.conv.volts();
        let v = if value.is_nan() {
            0.0
        } else {
            vmin + (value - self.lo) / (self.hi - self.lo) * (vmax - vmin)
        };
        self.conv.quantise(v) as f32
    }

    /// Volts → signal value (clamped, quantised): what the target's ADC reads.
    pub fn to_value(&self, volts: f32) -> f64 {
        let [vmin, vmax] = self.conv.volts();
        let v = self.conv.quantise(volts as f64);
        self.lo + (v - vmin) / (vmax - vmin) * (self.hi - self.lo)
    }
}

/// Resolves channel specs against the plant's signal names.
pub fn resolve_channels(
    specs: &[ChannelSpec],
    names: &[&str],
    conv: Converter,
    direction: Direction,
) -> Result<Vec<AnalogChannel>, ChannelError> {
    if specs.len() > MAX_CHANNELS {
        return Err(ChannelError::TooMany {
            direction,
            count: specs.len(),
            max: MAX_CHANNELS,
        });
    }
    let mut out: Vec<AnalogChannel> = Vec::with_capacity(specs.len());
    for (i, s) in specs.iter().enumerate() {
        let index = names
            .iter()
            .position(|n| *n == s.signal)
            .ok_or_else(|| ChannelError::UnknownSignal {
                direction,
                index: i,
                signal: s.signal.clone(),
                valid: if names.is_empty() {
                    "(none)".into()
                } else {
                    names.join(", ")
                },
            })?;
        if direction == Direction::Input && out.iter().any(|c| c.index == index) {
            return Err(ChannelError::DuplicateInput {
                signal: s.signal.clone(),
            });
        }
        out.push(AnalogChannel::new(&s.signal, index, s.range, conv)?);
    }
    Ok(out)
}
