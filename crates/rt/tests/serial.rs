//! The serial backend over a real pseudo-terminal pair: the board opens the slave like a
//! serial port (termios raw mode at the configured baud), the test plays the far end on
//! the master with the same codec.

use std::time::Duration;

use hydrohil_rt::protocol::{FrameKind, MAX_FRAME_LEN, RejectReason, encode};
use hydrohil_rt::serial::{
    BAUD_RATES, SerialBoard, SerialPeer, bits_per_period, framed, needed_baud, pty_pair,
};
use hydrohil_rt::{Backend, ChannelSpec, ControllerLink, ExecutiveConfig, IoBoard, Pacing};

fn pair(outputs: usize, inputs: usize) -> (SerialBoard, SerialPeer) {
    let (master, slave) = pty_pair().unwrap();
    let board = SerialBoard::open(&slave, 115_200, outputs, inputs, [-10.0, 10.0]).unwrap();
    (board, SerialPeer::from_fd(master, outputs))
}

fn wait_cmd(board: &mut SerialBoard, min_seq: u64, v: &mut [f32]) -> Option<u64> {
    board
        .receive_until(min_seq, Duration::from_secs(5), v)
        .unwrap()
        .map(|h| h.seq)
}

#[test]
fn frames_cross_the_pty_both_ways() {
    let (mut board, mut peer) = pair(3, 2);
    for k in 1..=50u64 {
        let out = [k as f32 * 0.1, -1.0, 0.0];
        board.send(k, k as f64 * 1e-3, 0, &out).unwrap();
        let mut s = [0f32; 3];
        let h = peer
            .recv_sensor_timeout(&mut s, Duration::from_secs(5))
            .expect("sensor frame");
        assert_eq!((h.seq, h.kind), (k, FrameKind::Sensor));
        assert_eq!(s, out);
        assert!(peer.send_command(k, h.sim_time, &[s[0] * 2.0, 20.0]));
        let mut c = [0f32; 2];
        assert_eq!(wait_cmd(&mut board, k, &mut c), Some(k));
        assert_eq!(c, [out[0] * 2.0, 10.0], "clamped to the board range");
    }
    let c = board.counters();
    assert_eq!(
        (c.rx_frames, c.rx_accepted, c.clamped, c.rejected.total()),
        (50, 50, 50, 0)
    );
    assert_eq!((c.tx_frames, c.tx_dropped), (50, 0));
}

#[test]
fn line_noise_is_counted_by_reason_and_the_board_resyncs() {
    let (mut board, mut peer) = pair(1, 2);
    let mut frame = [0u8; MAX_FRAME_LEN];
    let n = encode(FrameKind::Command, 1, 0.5, 0, &[1.0, 2.0], &mut frame).unwrap();
    let (good, gl) = framed(&frame[..n]);
    // A flipped bit in the body: bad CRC.
    let mut flipped = good;
    flipped[10] ^= 0x04;
    assert!(peer.send_raw(&flipped[..gl]));
    // A dropped byte: bad CRC (or COBS) too.
    let mut torn = good[..gl].to_vec();
    torn.remove(20);
    assert!(peer.send_raw(&torn));
    // A COBS code byte pointing past the delimiter: bad framing.
    assert!(peer.send_raw(&[0x30, 0x11, 0x22, 0x00]));
    // Garbage without any delimiter, longer than a frame, then the delimiter.
    assert!(peer.send_raw(&[0x77; 300]));
    assert!(peer.send_raw(&[0x00]));
    // A correct block holding a malformed frame: the frame decoder's reason.
    let mut bad_magic = frame;
    bad_magic[0] = b'X';
    let (b, bl) = framed(&bad_magic[..n]);
    assert!(peer.send_raw(&b[..bl]));
    // And the good frame: accepted.
    assert!(peer.send_raw(&good[..gl]));
    let mut v = [0f32; 2];
    assert_eq!(wait_cmd(&mut board, 1, &mut v), Some(1));
    assert_eq!(v, [1.0, 2.0]);
    let c = board.counters();
    let r = c.rejected;
    assert_eq!(
        r.get(RejectReason::BadCrc) + r.get(RejectReason::BadFraming),
        4,
        "{r:?}"
    );
    assert!(
        r.get(RejectReason::BadCrc) >= 1 && r.get(RejectReason::BadFraming) >= 2,
        "{r:?}"
    );
    assert_eq!(r.get(RejectReason::BadMagic), 1);
    assert_eq!((c.rx_accepted, c.rx_frames), (1, 6));
}

#[test]
fn a_long_burst_arrives_whole_through_back_pressure() {
    let (mut board, mut peer) = pair(1, 1);
    // More bytes than the pty buffers: the writer's partial writes are completed on its
    // next send (nothing torn), the board reads in bounded chunks per call.
    for k in 1..=2000u64 {
        while !peer.send_command(k, 0.0, &[k as f32 * 1e-3]) {
            std::thread::sleep(Duration::from_millis(1));
            // drain the board so the pty buffer has room
            let mut v = [0f32; 1];
            board.receive(&mut v).unwrap();
        }
    }
    let mut v = [0f32; 1];
    let mut last = 0;
    for _ in 0..10_000 {
        if let Some(h) = board.receive(&mut v).unwrap() {
            last = h.seq;
        }
        if last == 2000 {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(last, 2000);
    assert_eq!(
        board.counters().rejected.total(),
        0,
        "no block torn by a partial write"
    );
    assert_eq!(peer.counters().tx_frames, 2000);
}

#[test]
fn opening_errors_name_the_device() {
    let e = SerialBoard::open("/nonexistent/ttyACM7".as_ref(), 115_200, 1, 1, [-10.0, 10.0])
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("/nonexistent/ttyACM7") && e.contains("No such file"),
        "{e}"
    );
    let e = SerialBoard::open("/dev/null".as_ref(), 115_200, 1, 1, [-10.0, 10.0])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("/dev/null") && e.contains("serial port"), "{e}");
    let (_m, slave) = pty_pair().unwrap();
    let e = SerialBoard::open(&slave, 12345, 1, 1, [-10.0, 10.0])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("12345") && e.contains("115200"), "{e}");
}

fn serial_cfg(period: f64, baud: u32, outputs: usize, inputs: usize) -> ExecutiveConfig {
    let mut c = ExecutiveConfig::default();
    c.rt.period = period;
    c.rt.pacing = Pacing::Fast;
    c.io.backend = Backend::Serial;
    c.io.baud = baud;
    let ch = |i: usize| ChannelSpec {
        signal: format!("s{i}"),
        range: [0.0, 1.0],
        comedi: None,
    };
    c.io.outputs = (0..outputs).map(ch).collect();
    c.io.inputs = (0..inputs).map(ch).collect();
    c
}

#[test]
fn a_baud_rate_that_cannot_keep_up_is_refused_naming_the_needed_rate() {
    // The Figure 9 map: 21 sensor channels (116 bytes on the wire), 6 command channels
    // (56 bytes): 1720 bits per period.
    assert_eq!(bits_per_period(21, 6), 1720);
    // scenarios/fig9-hil.toml: 12 sensor channels (80 bytes), 3 command channels (44).
    assert_eq!(bits_per_period(12, 3), 1240);
    assert_eq!(needed_baud(12, 3, 5e-4), 2_480_000);
    assert_eq!(needed_baud(21, 6, 1e-3), 1_720_000);
    let e = serial_cfg(1e-3, 1_500_000, 21, 6).validate().unwrap_err();
    let m = e.to_string();
    assert_eq!(e.key, "io.baud");
    assert!(
        m.contains("1500000") && m.contains("1720000") && m.contains("baud = 2000000"),
        "{m}"
    );
    serial_cfg(1e-3, 2_000_000, 21, 6).validate().unwrap();
    // At 0.5 ms only 4 Mbaud is enough; at 0.1 ms nothing is.
    serial_cfg(5e-4, 4_000_000, 21, 6).validate().unwrap();
    let m = serial_cfg(1e-4, 4_000_000, 21, 6)
        .validate()
        .unwrap_err()
        .to_string();
    assert!(m.contains("17200000") && m.contains("lengthen rt.period"), "{m}");
    // The boundary is exact: 1720 bits in 1720 µs at 1 Mbaud fits, 1 µs less does not.
    serial_cfg(1720e-6, 1_000_000, 21, 6).validate().unwrap();
    assert!(serial_cfg(1719e-6, 1_000_000, 21, 6).validate().is_err());
    // Only settable rates.
    let m = serial_cfg(1e-2, 100_000, 1, 1)
        .validate()
        .unwrap_err()
        .to_string();
    assert!(m.contains("io.baud = 100000") && m.contains("115200"), "{m}");
    assert!(BAUD_RATES.windows(2).all(|w| w[0] < w[1]));
    // Other backends do not care about the baud rate.
    let mut c = serial_cfg(1e-4, 9600, 21, 6);
    c.io.backend = Backend::Udp;
    c.validate().unwrap();
}

#[test]
fn serial_keys_parse_with_their_defaults() {
    let c: ExecutiveConfig = toml::from_str("[io]\nbackend = \"serial\"\n").unwrap();
    assert_eq!(c.io.backend, Backend::Serial);
    assert_eq!(c.io.device, std::path::PathBuf::from("/dev/ttyACM0"));
    assert_eq!(c.io.baud, 115_200);
    let c: ExecutiveConfig =
        toml::from_str("[io]\nbackend = \"serial\"\ndevice = \"/dev/ttyUSB3\"\nbaud = 921600\n").unwrap();
    assert_eq!(
        (c.io.device.to_str().unwrap(), c.io.baud),
        ("/dev/ttyUSB3", 921_600)
    );
}

/// docs/hardware.md's serial `[io]` example parses, and its line-rate figures are the
/// check's: 44 + 44 bytes, 880 bits, 1.76 Mbaud at 0.5 ms, 115200 baud from 7.7 ms.
#[test]
fn the_hardware_doc_example_and_its_figures() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/hardware.md")).unwrap();
    let start = doc
        .find("```toml\n[io]\nbackend = \"serial\"")
        .expect("the example")
        + 8;
    let end = start + doc[start..].find("```").unwrap();
    let mut c: ExecutiveConfig = toml::from_str(&doc[start..end]).unwrap();
    assert_eq!(
        (c.io.backend, c.io.baud, c.io.outputs.len(), c.io.inputs.len()),
        (Backend::Serial, 2_000_000, 3, 3)
    );
    c.rt.period = 5e-4;
    c.validate().unwrap();
    assert_eq!(bits_per_period(3, 3), 880);
    assert_eq!(needed_baud(3, 3, 5e-4), 1_760_000);
    c.io.baud = 1_500_000;
    assert!(c.validate().is_err());
    c.io.baud = 115_200;
    c.rt.period = 7.7e-3;
    c.validate().unwrap();
    c.rt.period = 7.6e-3;
    assert!(c.validate().is_err());
    for figure in ["44 bytes", "880 bits", "1.76", "7.7 ms", "0x29B1"] {
        assert!(doc.contains(figure), "{figure}");
    }
}
