//! UDP board: a non-blocking `std::net::UdpSocket`; each period drains every pending
//! datagram (at most [`MAX_DRAIN`]) and applies the newest valid command frame.
//! Datagrams from any address but the configured peer are dropped as
//! [`RejectReason::UnknownSource`].

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;
use std::time::{Duration, Instant};

use crate::board::{BoardError, ControllerLink, IoBoard, LinkCounters, wait_readable};
use crate::protocol::{
    FrameDecoder, FrameHeader, FrameKind, MAX_CHANNELS, MAX_FRAME_LEN, RejectReason, encode,
};

/// Most datagrams drained in one [`IoBoard::receive`] call (a flood cannot stall the loop;
/// the rest wait for the next period).
pub const MAX_DRAIN: usize = 256;

/// Receive buffer: one byte longer than the largest valid frame, so an oversized datagram
/// shows up as such instead of being silently cut to a valid length.
const RX_LEN: usize = MAX_FRAME_LEN + 1;

struct Endpoint {
    socket: UdpSocket,
    peer: SocketAddr,
    decoder: FrameDecoder,
    counters: LinkCounters,
    tx: [u8; MAX_FRAME_LEN],
    rx: [u8; RX_LEN],
}

impl Endpoint {
    fn open(bind: SocketAddr, peer: SocketAddr, decoder: FrameDecoder) -> Result<Self, BoardError> {
        let socket = UdpSocket::bind(bind).map_err(|source| BoardError::Io {
            context: format!("binding UDP socket to {bind}"),
            source,
        })?;
        socket.set_nonblocking(true).map_err(|source| BoardError::Io {
            context: "making the UDP socket non-blocking".into(),
            source,
        })?;
        Ok(Self {
            socket,
            peer,
            decoder,
            counters: LinkCounters::default(),
            tx: [0; MAX_FRAME_LEN],
            rx: [0; RX_LEN],
        })
    }

    /// Receives one datagram: `None` when nothing is pending, `Some(result)` otherwise.
    fn recv_one(&mut self, out: &mut [f32]) -> Option<Result<FrameHeader, RejectReason>> {
        let res = loop {
            match self.socket.recv_from(&mut self.rx) {
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                r => break r,
            }
        };
        match res {
            Ok((n, from)) => {
                self.counters.rx_frames += 1;
                let r = if from != self.peer {
                    self.decoder.reject(RejectReason::UnknownSource);
                    Err(RejectReason::UnknownSource)
                } else {
                    self.decoder.decode(&self.rx[..n], out)
                };
                self.sync();
                Some(r)
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => None,
            Err(_) => {
                // e.g. ECONNREFUSED surfaced by an ICMP error: count, keep going.
                self.counters.rx_errors += 1;
                None
            }
        }
    }

    fn send(&mut self, kind: FrameKind, seq: u64, t: f64, flags: u16, volts: &[f32]) -> bool {
        match encode(kind, seq, t, flags, volts, &mut self.tx) {
            Ok(n) => self.send_bytes_from_tx(n),
            Err(_) => {
                self.counters.tx_dropped += 1;
                false
            }
        }
    }

    fn send_bytes_from_tx(&mut self, len: usize) -> bool {
        match self.socket.send_to(&self.tx[..len], self.peer) {
            Ok(_) => {
                self.counters.tx_frames += 1;
                true
            }
            Err(_) => {
                self.counters.tx_dropped += 1;
                false
            }
        }
    }

    fn sync(&mut self) {
        self.counters.rx_accepted = self.decoder.accepted();
        self.counters.rejected = *self.decoder.rejected();
        self.counters.clamped = self.decoder.clamped();
    }

    /// Waits until the socket is readable or `deadline` passes.
    fn wait_readable(&self, deadline: Instant) -> bool {
        wait_readable(self.socket.as_raw_fd(), deadline)
    }
}

/// The target's UDP board.
pub struct UdpBoard {
    ep: Endpoint,
    outputs: usize,
}

impl UdpBoard {
    /// Binds `bind`, sends sensor frames with `outputs` channels to `peer`, accepts command
    /// frames with `inputs` channels from `peer`, clamping volts to `volts`.
    pub fn open(
        bind: SocketAddr,
        peer: SocketAddr,
        outputs: usize,
        inputs: usize,
        volts: [f64; 2],
    ) -> Result<Self, BoardError> {
        check_counts(outputs, inputs)?;
        let dec = FrameDecoder::new(FrameKind::Command, inputs, volts[0] as f32, volts[1] as f32);
        Ok(Self {
            ep: Endpoint::open(bind, peer, dec)?,
            outputs,
        })
    }

    /// The address the socket is bound to (useful with port 0).
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.ep.socket.local_addr()
    }

    /// Changes the peer address (e.g. once an ephemeral controller port is known).
    pub fn set_peer(&mut self, peer: SocketAddr) {
        self.ep.peer = peer;
    }
}

pub(crate) fn check_counts(outputs: usize, inputs: usize) -> Result<(), BoardError> {
    if outputs > MAX_CHANNELS || inputs > MAX_CHANNELS {
        return Err(BoardError::Config(format!(
            "{outputs} outputs / {inputs} inputs requested; at most {MAX_CHANNELS} each"
        )));
    }
    Ok(())
}

impl IoBoard for UdpBoard {
    fn output_channels(&self) -> usize {
        self.outputs
    }

    fn input_channels(&self) -> usize {
        self.ep.decoder.channels()
    }

    fn receive(&mut self, analog_in: &mut [f32]) -> Result<Option<FrameHeader>, BoardError> {
        let mut newest = None;
        for _ in 0..MAX_DRAIN {
            match self.ep.recv_one(analog_in) {
                None => break,
                Some(Ok(h)) => newest = Some(h),
                Some(Err(_)) => {}
            }
        }
        Ok(newest)
    }

    fn receive_until(
        &mut self,
        min_seq: u64,
        timeout: Duration,
        analog_in: &mut [f32],
    ) -> Result<Option<FrameHeader>, BoardError> {
        let deadline = Instant::now() + timeout;
        let mut newest = None;
        loop {
            if let Some(h) = self.receive(analog_in)? {
                newest = Some(h);
                if h.seq >= min_seq {
                    return Ok(newest);
                }
            }
            if !self.ep.wait_readable(deadline) && Instant::now() >= deadline {
                return Ok(newest);
            }
        }
    }

    fn send(&mut self, seq: u64, sim_time: f64, flags: u16, analog_out: &[f32]) -> Result<(), BoardError> {
        self.ep.send(FrameKind::Sensor, seq, sim_time, flags, analog_out);
        Ok(())
    }

    fn counters(&self) -> LinkCounters {
        self.ep.counters
    }
}

/// The controller's UDP end (tests, benchmarks, a Rust controller).
pub struct UdpPeer {
    ep: Endpoint,
}

impl UdpPeer {
    /// Binds `bind`, talks to the target at `target`; sensor frames carry `sensors`
    /// channels.
    pub fn open(bind: SocketAddr, target: SocketAddr, sensors: usize) -> Result<Self, BoardError> {
        check_counts(sensors, 0)?;
        let dec = FrameDecoder::new(FrameKind::Sensor, sensors, f32::MIN, f32::MAX);
        Ok(Self {
            ep: Endpoint::open(bind, target, dec)?,
        })
    }

    /// The address the socket is bound to.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.ep.socket.local_addr()
    }
}

impl ControllerLink for UdpPeer {
    fn recv_sensor(&mut self, volts: &mut [f32]) -> Option<FrameHeader> {
        loop {
            match self.ep.recv_one(volts) {
                None => return None,
                Some(Ok(h)) => return Some(h),
                Some(Err(_)) => {}
            }
        }
    }

    fn recv_sensor_timeout(&mut self, volts: &mut [f32], timeout: Duration) -> Option<FrameHeader> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(h) = self.recv_sensor(volts) {
                return Some(h);
            }
            if !self.ep.wait_readable(deadline) && Instant::now() >= deadline {
                return None;
            }
        }
    }

    fn send_command(&mut self, seq: u64, sim_time: f64, volts: &[f32]) -> bool {
        self.ep.send(FrameKind::Command, seq, sim_time, 0, volts)
    }

    fn send_raw(&mut self, bytes: &[u8]) -> bool {
        let n = bytes.len().min(MAX_FRAME_LEN);
        if bytes.len() > MAX_FRAME_LEN {
            // Oversized raw frames go out directly (not through the fixed tx buffer).
            return match self.ep.socket.send_to(bytes, self.ep.peer) {
                Ok(_) => {
                    self.ep.counters.tx_frames += 1;
                    true
                }
                Err(_) => {
                    self.ep.counters.tx_dropped += 1;
                    false
                }
            };
        }
        self.ep.tx[..n].copy_from_slice(&bytes[..n]);
        self.ep.send_bytes_from_tx(n)
    }

    fn counters(&self) -> LinkCounters {
        self.ep.counters
    }
}
