//! In-process loopback board: two lock-free SPSC rings (`rtrb`) carrying encoded frames,
//! so the loopback path validates frames exactly like the UDP one.

use rtrb::{Consumer, Producer, RingBuffer};

use crate::board::{BoardError, ControllerLink, IoBoard, LinkCounters};
use crate::protocol::{FrameDecoder, FrameHeader, FrameKind, MAX_CHANNELS, MAX_FRAME_LEN, RawFrame, encode};

/// Default ring capacity \[frames\] of [`loopback_pair`].
pub const DEFAULT_LOOPBACK_CAPACITY: usize = 64;

/// The target's end of a loopback link.
pub struct LoopbackBoard {
    tx: Producer<RawFrame>,
    rx: Consumer<RawFrame>,
    decoder: FrameDecoder,
    outputs: usize,
    counters: LinkCounters,
    buf: [u8; MAX_FRAME_LEN],
}

/// The controller's end of a loopback link.
pub struct LoopbackPeer {
    tx: Producer<RawFrame>,
    rx: Consumer<RawFrame>,
    decoder: FrameDecoder,
    counters: LinkCounters,
    buf: [u8; MAX_FRAME_LEN],
}

/// Creates a connected pair: the board (target side, `outputs` sensor channels out,
/// `inputs` command channels in, volts clamped to `volts`) and its controller end. Each
/// direction buffers `capacity` frames; a full ring drops the newest frame (counted).
pub fn loopback_pair(
    outputs: usize,
    inputs: usize,
    volts: [f64; 2],
    capacity: usize,
) -> Result<(LoopbackBoard, LoopbackPeer), BoardError> {
    if outputs > MAX_CHANNELS || inputs > MAX_CHANNELS {
        return Err(BoardError::Config(format!(
            "{outputs} outputs / {inputs} inputs requested; at most {MAX_CHANNELS} each"
        )));
    }
    if capacity == 0 {
        return Err(BoardError::Config("loopback capacity must be at least 1".into()));
    }
    let (t2c_tx, t2c_rx) = RingBuffer::new(capacity);
    let (c2t_tx, c2t_rx) = RingBuffer::new(capacity);
    let (vmin, vmax) = (volts[0] as f32, volts[1] as f32);
    Ok((
        LoopbackBoard {
            tx: t2c_tx,
            rx: c2t_rx,
            decoder: FrameDecoder::new(FrameKind::Command, inputs, vmin, vmax),
            outputs,
            counters: LinkCounters::default(),
            buf: [0; MAX_FRAME_LEN],
        },
        LoopbackPeer {
            tx: c2t_tx,
            rx: t2c_rx,
            decoder: FrameDecoder::new(FrameKind::Sensor, outputs, f32::MIN, f32::MAX),
            counters: LinkCounters::default(),
            buf: [0; MAX_FRAME_LEN],
        },
    ))
}

fn sync(c: &mut LinkCounters, d: &FrameDecoder) {
    c.rx_accepted = d.accepted();
    c.rejected = *d.rejected();
    c.clamped = d.clamped();
}

impl IoBoard for LoopbackBoard {
    fn output_channels(&self) -> usize {
        self.outputs
    }

    fn input_channels(&self) -> usize {
        self.decoder.channels()
    }

    fn receive(&mut self, analog_in: &mut [f32]) -> Result<Option<FrameHeader>, BoardError> {
        let mut newest = None;
        while let Ok(f) = self.rx.pop() {
            self.counters.rx_frames += 1;
            if let Ok(h) = self.decoder.decode(f.as_bytes(), analog_in) {
                newest = Some(h);
            }
        }
        sync(&mut self.counters, &self.decoder);
        Ok(newest)
    }

    fn send(&mut self, seq: u64, sim_time: f64, flags: u16, analog_out: &[f32]) -> Result<(), BoardError> {
        let n = encode(FrameKind::Sensor, seq, sim_time, flags, analog_out, &mut self.buf)
            .map_err(|e| BoardError::Config(e.to_string()))?;
        if self.tx.push(RawFrame::from_bytes(&self.buf[..n])).is_ok() {
            self.counters.tx_frames += 1;
        } else {
            self.counters.tx_dropped += 1;
        }
        Ok(())
    }

    fn counters(&self) -> LinkCounters {
        self.counters
    }
}

impl ControllerLink for LoopbackPeer {
    fn recv_sensor(&mut self, volts: &mut [f32]) -> Option<FrameHeader> {
        while let Ok(f) = self.rx.pop() {
            self.counters.rx_frames += 1;
            let r = self.decoder.decode(f.as_bytes(), volts);
            sync(&mut self.counters, &self.decoder);
            if let Ok(h) = r {
                return Some(h);
            }
        }
        None
    }

    fn send_command(&mut self, seq: u64, sim_time: f64, volts: &[f32]) -> bool {
        match encode(FrameKind::Command, seq, sim_time, 0, volts, &mut self.buf) {
            Ok(n) => {
                let f = RawFrame::from_bytes(&self.buf[..n]);
                self.push(f)
            }
            Err(_) => false,
        }
    }

    fn send_raw(&mut self, bytes: &[u8]) -> bool {
        self.push(RawFrame::from_bytes(bytes))
    }

    fn counters(&self) -> LinkCounters {
        self.counters
    }
}

impl LoopbackPeer {
    fn push(&mut self, f: RawFrame) -> bool {
        if self.tx.push(f).is_ok() {
            self.counters.tx_frames += 1;
            true
        } else {
            self.counters.tx_dropped += 1;
            false
        }
    }
}
