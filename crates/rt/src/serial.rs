//! Serial board: the protocol's frames on a byte stream (a UART, or a microcontroller's USB
//! CDC-ACM port such as `/dev/ttyACM0`), framed by `hydrohil-serial-frame`
//! (`COBS(frame ‖ CRC-16/CCITT-FALSE) ‖ 0x00`, docs/protocol.md "Serial framing").
//!
//! The port is opened non-blocking in raw mode (8N1, no flow control, no echo, no line
//! editing) at the configured baud rate. Each period [`IoBoard::receive`] reads whatever
//! has arrived into a fixed buffer (at most [`MAX_READS`] reads), feeds the
//! [`Deframer`] and applies the newest valid command frame; a block with a bad CRC or bad
//! COBS is dropped and counted ([`RejectReason::BadCrc`], [`RejectReason::BadFraming`]),
//! and the next delimiter resynchronises. [`IoBoard::send`] writes one encoded frame
//! without blocking; what the kernel does not take is kept and sent first next time,
//! and a frame that finds the previous one still pending is dropped (counted).

use std::ffi::CString;
use std::io::ErrorKind;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::path::Path;
use std::time::{Duration, Instant};

use hydrohil_serial_frame::serial::{Deframer, MAX_WIRE_LEN, encode_serial, wire_len, wrap_bytes};

use crate::board::{BoardError, ControllerLink, IoBoard, LinkCounters, wait_readable};
use crate::protocol::{FrameDecoder, FrameHeader, FrameKind, RejectReason};
use crate::udp::check_counts;

/// Most `read` calls in one [`IoBoard::receive`] (a flood cannot stall the loop).
pub const MAX_READS: usize = 64;
/// Bytes per `read`.
const RX_CHUNK: usize = 1024;
/// Bits on the line per byte: start bit, 8 data bits, stop bit (8N1).
pub const BITS_PER_BYTE: u64 = 10;

/// Baud rates the serial backend can set (the Linux `termios` `B…` constants).
pub const BAUD_RATES: [u32; 18] = [
    9600, 19200, 38400, 57600, 115_200, 230_400, 460_800, 500_000, 576_000, 921_600, 1_000_000, 1_152_000,
    1_500_000, 2_000_000, 2_500_000, 3_000_000, 3_500_000, 4_000_000,
];

fn speed(baud: u32) -> Option<libc::speed_t> {
    Some(match baud {
        9600 => libc::B9600,
        19200 => libc::B19200,
        38400 => libc::B38400,
        57600 => libc::B57600,
        115_200 => libc::B115200,
        230_400 => libc::B230400,
        460_800 => libc::B460800,
        500_000 => libc::B500000,
        576_000 => libc::B576000,
        921_600 => libc::B921600,
        1_000_000 => libc::B1000000,
        1_152_000 => libc::B1152000,
        1_500_000 => libc::B1500000,
        2_000_000 => libc::B2000000,
        2_500_000 => libc::B2500000,
        3_000_000 => libc::B3000000,
        3_500_000 => libc::B3500000,
        4_000_000 => libc::B4000000,
        _ => return None,
    })
}

/// Line bits of one period's exchange: a sensor frame of `outputs` channels out and a
/// command frame of `inputs` channels back, each at its longest wire length, at
/// [`BITS_PER_BYTE`].
pub fn bits_per_period(outputs: usize, inputs: usize) -> u64 {
    BITS_PER_BYTE * (wire_len(outputs) + wire_len(inputs)) as u64
}

/// The lowest baud rate \[bit/s\] at which a sensor frame and its command reply, one after
/// the other, fit one period of `period` seconds.
pub fn needed_baud(outputs: usize, inputs: usize, period: f64) -> u64 {
    (bits_per_period(outputs, inputs) as f64 / period).ceil() as u64
}

fn os_err(context: String) -> BoardError {
    BoardError::Io {
        context,
        source: std::io::Error::last_os_error(),
    }
}

/// Opens `path` as a raw, non-blocking serial port at `baud`.
pub fn open_port(path: &Path, baud: u32) -> Result<OwnedFd, BoardError> {
    let speed = speed(baud).ok_or_else(|| {
        BoardError::Config(format!(
            "baud = {baud} is not a rate the serial backend can set; use one of {BAUD_RATES:?}"
        ))
    })?;
    let c = CString::new(path.as_os_str().as_encoded_bytes())
        .map_err(|_| BoardError::Config(format!("device {:?} contains a NUL byte", path)))?;
    // SAFETY: a valid NUL-terminated path; the returned fd is owned below.
    let fd = unsafe {
        libc::open(
            c.as_ptr(),
            libc::O_RDWR | libc::O_NOCTTY | libc::O_NONBLOCK | libc::O_CLOEXEC,
        )
    };
    if fd < 0 {
        return Err(os_err(format!("opening serial device {}", path.display())));
    }
    // SAFETY: fd is a fresh, valid descriptor nobody else owns.
    let fd = unsafe { OwnedFd::from_raw_fd(fd) };
    configure(fd.as_raw_fd(), speed).map_err(|e| match e {
        BoardError::Io { context, source } => BoardError::Io {
            context: format!("{}: {context} (is it a serial port?)", path.display()),
            source,
        },
        e => e,
    })?;
    Ok(fd)
}

fn configure(fd: RawFd, speed: libc::speed_t) -> Result<(), BoardError> {
    // SAFETY: termios is plain data; fd is valid for the calls below.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(fd, &mut t) != 0 {
            return Err(os_err("reading the terminal attributes (tcgetattr)".into()));
        }
        libc::cfmakeraw(&mut t);
        t.c_cflag |= libc::CLOCAL | libc::CREAD;
        t.c_cflag &= !(libc::CSTOPB | libc::CRTSCTS | libc::PARENB);
        t.c_iflag &= !(libc::IXON | libc::IXOFF | libc::IXANY);
        t.c_cc[libc::VMIN] = 0;
        t.c_cc[libc::VTIME] = 0;
        if libc::cfsetispeed(&mut t, speed) != 0 || libc::cfsetospeed(&mut t, speed) != 0 {
            return Err(os_err("setting the baud rate".into()));
        }
        if libc::tcsetattr(fd, libc::TCSANOW, &t) != 0 {
            return Err(os_err("setting raw mode (tcsetattr)".into()));
        }
        libc::tcflush(fd, libc::TCIOFLUSH);
    }
    Ok(())
}

/// One end of a serial line: deframer, decoder, counters and fixed buffers.
struct Line {
    fd: OwnedFd,
    deframer: Deframer,
    decoder: FrameDecoder,
    counters: LinkCounters,
    rx: [u8; RX_CHUNK],
    rx_pos: usize,
    rx_len: usize,
    tx: [u8; MAX_WIRE_LEN],
    tx_off: usize,
    tx_len: usize,
}

impl Line {
    fn new(fd: OwnedFd, decoder: FrameDecoder) -> Self {
        Self {
            fd,
            deframer: Deframer::new(),
            decoder,
            counters: LinkCounters::default(),
            rx: [0; RX_CHUNK],
            rx_pos: 0,
            rx_len: 0,
            tx: [0; MAX_WIRE_LEN],
            tx_off: 0,
            tx_len: 0,
        }
    }

    /// Refills the receive buffer with one non-blocking read; `false` if nothing came.
    fn fill(&mut self) -> bool {
        loop {
            // SAFETY: rx is a valid writable buffer of RX_CHUNK bytes.
            let n = unsafe { libc::read(self.fd.as_raw_fd(), self.rx.as_mut_ptr().cast(), RX_CHUNK) };
            if n > 0 {
                self.rx_pos = 0;
                self.rx_len = n as usize;
                return true;
            }
            if n == 0 {
                return false; // no data (VMIN = 0) or the other end closed
            }
            match std::io::Error::last_os_error().kind() {
                ErrorKind::Interrupted => continue,
                ErrorKind::WouldBlock => return false,
                _ => {
                    // e.g. EIO once the far end of a pty has closed: count, keep going.
                    self.counters.rx_errors += 1;
                    return false;
                }
            }
        }
    }

    /// Processes buffered bytes up to the next block; `None` when the buffer is used up.
    fn next_block(&mut self, out: &mut [f32]) -> Option<Result<FrameHeader, RejectReason>> {
        while self.rx_pos < self.rx_len {
            let b = self.rx[self.rx_pos];
            self.rx_pos += 1;
            let r = match self.deframer.push(b) {
                None => continue,
                Some(Ok(body)) => self.decoder.decode(body, out),
                Some(Err(e)) => {
                    self.decoder.reject(e.reason());
                    Err(e.reason())
                }
            };
            self.counters.rx_frames += 1;
            self.sync();
            return Some(r);
        }
        None
    }

    /// The next block from the line, reading at most `reads` times; `None` when nothing
    /// (more) has arrived.
    fn recv_one(&mut self, out: &mut [f32], reads: &mut usize) -> Option<Result<FrameHeader, RejectReason>> {
        loop {
            if let Some(r) = self.next_block(out) {
                return Some(r);
            }
            if *reads == 0 || !self.fill() {
                return None;
            }
            *reads -= 1;
        }
    }

    fn sync(&mut self) {
        self.counters.rx_accepted = self.decoder.accepted();
        self.counters.rejected = *self.decoder.rejected();
        self.counters.clamped = self.decoder.clamped();
    }

    /// Writes what is pending without blocking; `true` when nothing is left.
    fn flush(&mut self) -> bool {
        while self.tx_off < self.tx_len {
            let rest = &self.tx[self.tx_off..self.tx_len];
            // SAFETY: rest is a valid readable buffer.
            let n = unsafe { libc::write(self.fd.as_raw_fd(), rest.as_ptr().cast(), rest.len()) };
            if n > 0 {
                self.tx_off += n as usize;
                continue;
            }
            match std::io::Error::last_os_error().kind() {
                ErrorKind::Interrupted => continue,
                ErrorKind::WouldBlock => return false,
                _ => {
                    // The line is gone: forget the frame (counted by the caller).
                    self.tx_off = 0;
                    self.tx_len = 0;
                    return false;
                }
            }
        }
        self.tx_off = 0;
        self.tx_len = 0;
        true
    }

    /// Queues `n` encoded bytes already in `tx` (after a successful flush) and starts
    /// sending them.
    fn start(&mut self, n: usize) -> bool {
        self.tx_off = 0;
        self.tx_len = n;
        self.counters.tx_frames += 1;
        let _ = self.flush();
        true
    }

    fn send(&mut self, kind: FrameKind, seq: u64, t: f64, flags: u16, volts: &[f32]) -> bool {
        if !self.flush() {
            self.counters.tx_dropped += 1;
            return false;
        }
        match encode_serial(kind, seq, t, flags, volts, &mut self.tx) {
            Ok(n) => self.start(n),
            Err(_) => {
                self.counters.tx_dropped += 1;
                false
            }
        }
    }

    /// Drains every block that has arrived (at most [`MAX_READS`] reads); the newest
    /// accepted frame's header, its volts in `out`.
    fn drain(&mut self, out: &mut [f32]) -> Option<FrameHeader> {
        let mut newest = None;
        let mut reads = MAX_READS;
        while let Some(r) = self.recv_one(out, &mut reads) {
            if let Ok(h) = r {
                newest = Some(h);
            }
        }
        newest
    }

    /// The next accepted frame in arrival order, without blocking.
    fn next_accepted(&mut self, out: &mut [f32]) -> Option<FrameHeader> {
        let mut reads = MAX_READS;
        while let Some(r) = self.recv_one(out, &mut reads) {
            if let Ok(h) = r {
                return Some(h);
            }
        }
        None
    }

    /// Waits until the line is readable or `deadline` passes; `false` once it has passed.
    fn wait(&self, deadline: Instant) -> bool {
        wait_readable(self.fd.as_raw_fd(), deadline) || Instant::now() < deadline
    }
}

/// The target's serial board.
pub struct SerialBoard {
    line: Line,
    outputs: usize,
}

impl SerialBoard {
    /// Opens `device` at `baud`; sends sensor frames with `outputs` channels, accepts
    /// command frames with `inputs` channels, clamping volts to `volts`.
    pub fn open(
        device: &Path,
        baud: u32,
        outputs: usize,
        inputs: usize,
        volts: [f64; 2],
    ) -> Result<Self, BoardError> {
        check_counts(outputs, inputs)?;
        let fd = open_port(device, baud)?;
        Ok(Self::from_fd(fd, outputs, inputs, volts))
    }

    /// A board on an already open (and configured) byte-stream descriptor.
    pub fn from_fd(fd: OwnedFd, outputs: usize, inputs: usize, volts: [f64; 2]) -> Self {
        let dec = FrameDecoder::new(FrameKind::Command, inputs, volts[0] as f32, volts[1] as f32);
        Self {
            line: Line::new(fd, dec),
            outputs,
        }
    }
}

impl IoBoard for SerialBoard {
    fn output_channels(&self) -> usize {
        self.outputs
    }

    fn input_channels(&self) -> usize {
        self.line.decoder.channels()
    }

    fn receive(&mut self, analog_in: &mut [f32]) -> Result<Option<FrameHeader>, BoardError> {
        Ok(self.line.drain(analog_in))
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
            if let Some(h) = self.line.drain(analog_in) {
                newest = Some(h);
                if h.seq >= min_seq {
                    return Ok(newest);
                }
            }
            if !self.line.wait(deadline) {
                return Ok(newest);
            }
        }
    }

    fn send(&mut self, seq: u64, sim_time: f64, flags: u16, analog_out: &[f32]) -> Result<(), BoardError> {
        self.line
            .send(FrameKind::Sensor, seq, sim_time, flags, analog_out);
        Ok(())
    }

    fn counters(&self) -> LinkCounters {
        self.line.counters
    }
}

/// The controller's (or the microcontroller's) end of a serial line: tests, and a Rust
/// controller on the far side of a serial port or a pseudo-terminal's master.
pub struct SerialPeer {
    line: Line,
}

impl SerialPeer {
    /// Opens `device` at `baud`; sensor frames carry `sensors` channels.
    pub fn open(device: &Path, baud: u32, sensors: usize) -> Result<Self, BoardError> {
        check_counts(sensors, 0)?;
        Ok(Self::from_fd(open_port(device, baud)?, sensors))
    }

    /// A peer on an already open byte-stream descriptor (made non-blocking here).
    pub fn from_fd(fd: OwnedFd, sensors: usize) -> Self {
        // SAFETY: fcntl on a valid descriptor.
        unsafe {
            let fl = libc::fcntl(fd.as_raw_fd(), libc::F_GETFL);
            libc::fcntl(fd.as_raw_fd(), libc::F_SETFL, fl | libc::O_NONBLOCK);
        }
        let dec = FrameDecoder::new(FrameKind::Sensor, sensors, f32::MIN, f32::MAX);
        Self {
            line: Line::new(fd, dec),
        }
    }
}

impl ControllerLink for SerialPeer {
    fn recv_sensor(&mut self, volts: &mut [f32]) -> Option<FrameHeader> {
        self.line.next_accepted(volts)
    }

    fn recv_sensor_timeout(&mut self, volts: &mut [f32], timeout: Duration) -> Option<FrameHeader> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(h) = self.recv_sensor(volts) {
                return Some(h);
            }
            if !self.line.wait(deadline) {
                return None;
            }
        }
    }

    fn send_command(&mut self, seq: u64, sim_time: f64, volts: &[f32]) -> bool {
        self.line.send(FrameKind::Command, seq, sim_time, 0, volts)
    }

    /// Sends `bytes` as the *wire* bytes as they are (no framing added): fault injection
    /// of noise, torn blocks and bad CRCs. Use [`wrap_bytes`] to frame arbitrary payloads.
    fn send_raw(&mut self, bytes: &[u8]) -> bool {
        if !self.line.flush() {
            self.line.counters.tx_dropped += 1;
            return false;
        }
        let n = bytes.len().min(MAX_WIRE_LEN);
        self.line.tx[..n].copy_from_slice(&bytes[..n]);
        self.line.start(n)
    }

    fn counters(&self) -> LinkCounters {
        self.line.counters
    }
}

/// Frames arbitrary `payload` bytes (a malformed frame, say) with a correct CRC and COBS,
/// for [`SerialPeer::send_raw`].
pub fn framed(payload: &[u8]) -> ([u8; MAX_WIRE_LEN], usize) {
    let mut out = [0u8; MAX_WIRE_LEN];
    let n = wrap_bytes(payload, &mut out);
    (out, n)
}

/// A pseudo-terminal pair for tests and emulators: the master's descriptor and the path
/// of the slave (`/dev/pts/N`), which [`SerialBoard::open`] opens like any serial port.
/// Whatever the master writes the slave reads, and back.
pub fn pty_pair() -> std::io::Result<(OwnedFd, std::path::PathBuf)> {
    // SAFETY: posix_openpt returns a fresh descriptor we own; grantpt/unlockpt/ptsname_r
    // act on it; the name buffer is valid for its length.
    unsafe {
        let m = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY | libc::O_CLOEXEC);
        if m < 0 {
            return Err(std::io::Error::last_os_error());
        }
        let master = OwnedFd::from_raw_fd(m);
        if libc::grantpt(m) != 0 || libc::unlockpt(m) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        let mut name = [0 as libc::c_char; 128];
        let r = libc::ptsname_r(m, name.as_mut_ptr(), name.len());
        if r != 0 {
            return Err(std::io::Error::from_raw_os_error(r));
        }
        let path = std::ffi::CStr::from_ptr(name.as_ptr())
            .to_string_lossy()
            .into_owned();
        Ok((master, path.into()))
    }
}
