//! The frame codec of the wire protocol between the target (the hydrohil-rt executive) and
//! an external controller.
//!
//! Little-endian binary frames, one per UDP datagram (or loopback ring slot, or COBS
//! block on a serial line, see [`crate::serial`]).
//! See `docs/protocol.md` for the normative description; the layout is:
//!
//! | offset | size | field      | type      |
//! |-------:|-----:|------------|-----------|
//! | 0      | 4    | magic      | `b"HHIL"` |
//! | 4      | 2    | version    | u16 = 1   |
//! | 6      | 2    | kind       | u16: 1 sensor (target→controller), 2 command (controller→target) |
//! | 8      | 8    | sequence   | u64       |
//! | 16     | 8    | sim_time   | f64 \[s\]   |
//! | 24     | 2    | flags      | u16       |
//! | 26     | 2    | count      | u16 (≤ 64)|
//! | 28     | 4·n  | volts      | f32 × n   |
//!
//! Encoding and decoding never allocate and never panic on malformed input.

/// Frame magic, the first four bytes of every frame.
pub const MAGIC: [u8; 4] = *b"HHIL";
/// Protocol version carried in every frame.
pub const VERSION: u16 = 1;
/// Length of the fixed header in bytes.
pub const HEADER_LEN: usize = 28;
/// Largest number of analog channels a frame can carry.
pub const MAX_CHANNELS: usize = 64;
/// Largest valid frame in bytes.
pub const MAX_FRAME_LEN: usize = HEADER_LEN + 4 * MAX_CHANNELS;

/// Bits of the `flags` header field.
pub mod flags {
    /// Sensor frame: the watchdog is tripped (the plant runs on safe inputs).
    pub const WATCHDOG_TRIPPED: u16 = 1 << 0;
    /// Sensor frame: the plant faulted and is frozen (outputs held).
    pub const PLANT_FROZEN: u16 = 1 << 1;
    /// Sensor frame: the target runs in lockstep and waits for the reply to this frame.
    pub const LOCKSTEP: u16 = 1 << 2;
}

/// Direction of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u16)]
pub enum FrameKind {
    /// Target → controller: the plant's sensor signals, sent every period.
    Sensor = 1,
    /// Controller → target: the plant's command signals.
    Command = 2,
}

impl FrameKind {
    /// The wire code of this kind.
    pub const fn code(self) -> u16 {
        self as u16
    }

    /// The kind with wire code `code`, if any.
    pub const fn from_code(code: u16) -> Option<Self> {
        match code {
            1 => Some(Self::Sensor),
            2 => Some(Self::Command),
            _ => None,
        }
    }
}

/// The header fields of a frame (everything but the volts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameHeader {
    /// Direction.
    pub kind: FrameKind,
    /// Sequence number. Sensor frame `k` carries the outputs after step `k`; a command
    /// frame carries the sequence of the sensor frame it was computed from.
    pub seq: u64,
    /// Simulation time \[s\] (sensor: plant time after the step; command: echoed).
    pub sim_time: f64,
    /// Status bits, see [`flags`]. Unknown bits are ignored by receivers.
    pub flags: u16,
    /// Number of f32 volt values following the header.
    pub channels: u16,
}

/// Why a frame could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// More channels than a frame can carry.
    TooManyChannels {
        /// Channels requested.
        count: usize,
        /// [`MAX_CHANNELS`].
        max: usize,
    },
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooManyChannels { count, max } => {
                write!(f, "cannot encode {count} channels: a frame carries at most {max}")
            }
        }
    }
}

impl core::error::Error for EncodeError {}

/// Encodes a frame into `buf`; returns the frame length. The channel count is
/// `volts.len()`. Values are written as given (the encoder does not validate
/// them, so tests can build malformed frames).
pub fn encode(
    kind: FrameKind,
    seq: u64,
    sim_time: f64,
    flags: u16,
    volts: &[f32],
    buf: &mut [u8; MAX_FRAME_LEN],
) -> Result<usize, EncodeError> {
    if volts.len() > MAX_CHANNELS {
        return Err(EncodeError::TooManyChannels {
            count: volts.len(),
            max: MAX_CHANNELS,
        });
    }
    buf[0..4].copy_from_slice(&MAGIC);
    buf[4..6].copy_from_slice(&VERSION.to_le_bytes());
    buf[6..8].copy_from_slice(&kind.code().to_le_bytes());
    buf[8..16].copy_from_slice(&seq.to_le_bytes());
    buf[16..24].copy_from_slice(&sim_time.to_le_bytes());
    buf[24..26].copy_from_slice(&flags.to_le_bytes());
    buf[26..28].copy_from_slice(&(volts.len() as u16).to_le_bytes());
    for (i, v) in volts.iter().enumerate() {
        let o = HEADER_LEN + 4 * i;
        buf[o..o + 4].copy_from_slice(&v.to_le_bytes());
    }
    Ok(HEADER_LEN + 4 * volts.len())
}

/// Why a received frame was dropped. Each reason has its own counter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum RejectReason {
    /// The first four bytes are not [`MAGIC`].
    BadMagic,
    /// The version field is not [`VERSION`].
    BadVersion,
    /// The kind field is not the kind this end expects (or not a kind at all).
    WrongKind,
    /// Shorter than the header, or than the header plus the announced channels.
    Truncated,
    /// Longer than the header plus the announced channels (extra bytes).
    Oversized,
    /// The channel count differs from the configured number of channels.
    ChannelCount,
    /// Sequence lower than the last accepted frame's.
    Stale,
    /// Sequence equal to the last accepted frame's.
    Duplicate,
    /// A volt value (or the time) is NaN or infinite.
    NonFinite,
    /// The datagram came from an address other than the configured peer.
    UnknownSource,
    /// (Serial) not a valid COBS block between two `0x00` delimiters, longer than the
    /// largest frame, or too short to hold the CRC.
    BadFraming,
    /// (Serial) the CRC-16/CCITT-FALSE of the decoded block does not match.
    BadCrc,
}

impl RejectReason {
    /// Number of reasons (the length of [`RejectCounts`]).
    pub const COUNT: usize = 12;
    /// Every reason, in counter order.
    pub const ALL: [RejectReason; Self::COUNT] = [
        Self::BadMagic,
        Self::BadVersion,
        Self::WrongKind,
        Self::Truncated,
        Self::Oversized,
        Self::ChannelCount,
        Self::Stale,
        Self::Duplicate,
        Self::NonFinite,
        Self::UnknownSource,
        Self::BadFraming,
        Self::BadCrc,
    ];

    /// Position of this reason's counter.
    pub const fn index(self) -> usize {
        match self {
            Self::BadMagic => 0,
            Self::BadVersion => 1,
            Self::WrongKind => 2,
            Self::Truncated => 3,
            Self::Oversized => 4,
            Self::ChannelCount => 5,
            Self::Stale => 6,
            Self::Duplicate => 7,
            Self::NonFinite => 8,
            Self::UnknownSource => 9,
            Self::BadFraming => 10,
            Self::BadCrc => 11,
        }
    }

    /// Short snake_case name (used in reports and status JSON).
    pub const fn name(self) -> &'static str {
        match self {
            Self::BadMagic => "bad_magic",
            Self::BadVersion => "bad_version",
            Self::WrongKind => "wrong_kind",
            Self::Truncated => "truncated",
            Self::Oversized => "oversized",
            Self::ChannelCount => "channel_count",
            Self::Stale => "stale",
            Self::Duplicate => "duplicate",
            Self::NonFinite => "non_finite",
            Self::UnknownSource => "unknown_source",
            Self::BadFraming => "bad_framing",
            Self::BadCrc => "bad_crc",
        }
    }
}

/// Rejected-frame counters, one per [`RejectReason`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RejectCounts(pub [u64; RejectReason::COUNT]);

impl RejectCounts {
    /// Counter of `reason`.
    pub fn get(&self, reason: RejectReason) -> u64 {
        self.0[reason.index()]
    }

    /// Adds one to the counter of `reason`.
    pub fn bump(&mut self, reason: RejectReason) {
        self.0[reason.index()] += 1;
    }

    /// Sum of all counters.
    pub fn total(&self) -> u64 {
        self.0.iter().sum()
    }

    /// `(reason, count)` pairs in counter order.
    pub fn iter(&self) -> impl Iterator<Item = (RejectReason, u64)> + '_ {
        RejectReason::ALL.iter().map(|r| (*r, self.get(*r)))
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for RejectCounts {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(RejectReason::COUNT))?;
        for (r, c) in self.iter() {
            m.serialize_entry(r.name(), &c)?;
        }
        m.end()
    }
}

/// Validating decoder for one direction of the link. Keeps the last accepted sequence
/// number and per-reason counters.
#[derive(Debug, Clone)]
pub struct FrameDecoder {
    kind: FrameKind,
    channels: usize,
    vmin: f32,
    vmax: f32,
    last_seq: Option<u64>,
    accepted: u64,
    clamped: u64,
    rejected: RejectCounts,
}

impl FrameDecoder {
    /// A decoder accepting frames of `kind` with exactly `channels` values; volts outside
    /// `[vmin, vmax]` are clamped (and counted).
    ///
    /// # Panics
    /// If `channels > MAX_CHANNELS` (configuration code checks this first).
    pub fn new(kind: FrameKind, channels: usize, vmin: f32, vmax: f32) -> Self {
        assert!(channels <= MAX_CHANNELS, "at most {MAX_CHANNELS} channels");
        Self {
            kind,
            channels,
            vmin,
            vmax,
            last_seq: None,
            accepted: 0,
            clamped: 0,
            rejected: RejectCounts::default(),
        }
    }

    /// Validates `bytes`; on success writes the (clamped) volts into `out[..channels]`,
    /// remembers the sequence and returns the header. On failure `out` is untouched and the
    /// reason is counted.
    pub fn decode(&mut self, bytes: &[u8], out: &mut [f32]) -> Result<FrameHeader, RejectReason> {
        match self.check(bytes) {
            Ok(h) => {
                for (i, o) in out.iter_mut().take(self.channels).enumerate() {
                    let v = read_f32(bytes, HEADER_LEN + 4 * i);
                    let c = v.clamp(self.vmin, self.vmax);
                    if c != v {
                        self.clamped += 1;
                    }
                    *o = c;
                }
                self.last_seq = Some(h.seq);
                self.accepted += 1;
                Ok(h)
            }
            Err(r) => {
                self.rejected.bump(r);
                Err(r)
            }
        }
    }

    fn check(&self, b: &[u8]) -> Result<FrameHeader, RejectReason> {
        if b.len() >= 4 && b[0..4] != MAGIC {
            return Err(RejectReason::BadMagic);
        }
        if b.len() < HEADER_LEN {
            return Err(RejectReason::Truncated);
        }
        if u16::from_le_bytes([b[4], b[5]]) != VERSION {
            return Err(RejectReason::BadVersion);
        }
        let kind = FrameKind::from_code(u16::from_le_bytes([b[6], b[7]]))
            .filter(|k| *k == self.kind)
            .ok_or(RejectReason::WrongKind)?;
        let count = u16::from_le_bytes([b[26], b[27]]) as usize;
        if count != self.channels {
            return Err(RejectReason::ChannelCount);
        }
        let want = HEADER_LEN + 4 * count;
        if b.len() < want {
            return Err(RejectReason::Truncated);
        }
        if b.len() > want {
            return Err(RejectReason::Oversized);
        }
        let sim_time = f64::from_le_bytes(b[16..24].try_into().unwrap_or([0; 8]));
        if !sim_time.is_finite() || (0..count).any(|i| !read_f32(b, HEADER_LEN + 4 * i).is_finite()) {
            return Err(RejectReason::NonFinite);
        }
        let seq = u64::from_le_bytes(b[8..16].try_into().unwrap_or([0; 8]));
        match self.last_seq {
            Some(last) if seq < last => return Err(RejectReason::Stale),
            Some(last) if seq == last => return Err(RejectReason::Duplicate),
            _ => {}
        }
        Ok(FrameHeader {
            kind,
            seq,
            sim_time,
            flags: u16::from_le_bytes([b[24], b[25]]),
            channels: count as u16,
        })
    }

    /// Counts a rejection decided outside the decoder (e.g. [`RejectReason::UnknownSource`]).
    pub fn reject(&mut self, reason: RejectReason) {
        self.rejected.bump(reason);
    }

    /// Forgets the last sequence number (a restarted peer may begin again at 0).
    pub fn reset_sequence(&mut self) {
        self.last_seq = None;
    }

    /// Sequence of the last accepted frame.
    pub fn last_seq(&self) -> Option<u64> {
        self.last_seq
    }

    /// Frames accepted so far.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    /// Volt values clamped to the board range so far (counted per value).
    pub fn clamped(&self) -> u64 {
        self.clamped
    }

    /// Rejected frames by reason.
    pub fn rejected(&self) -> &RejectCounts {
        &self.rejected
    }

    /// Number of channels a valid frame carries.
    pub fn channels(&self) -> usize {
        self.channels
    }
}

fn read_f32(b: &[u8], o: usize) -> f32 {
    f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}
