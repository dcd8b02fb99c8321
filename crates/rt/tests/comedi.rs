//! `backend = "comedi"` without hardware: the `[io]` keys and their errors, the channels
//! checked against a board description (what `hydrohil io probe` prints), and the board
//! driven by the executive over an in-memory device behind the same `Daq` trait as
//! libcomedi's: one instruction list per period, Comedi's conversion, the board-I/O time
//! in the report, and the safe-output sequence (watchdog trip, plant fault, end of run,
//! drop). With the feature `comedi`, a missing device is a clear error; without it the
//! backend is refused saying the build has no Comedi.

mod common;

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use hydrohil_comedi::daq::{Daq, linear_from_phys, linear_to_phys};
use hydrohil_comedi::ffi::{ComediRange, INSN_READ, INSN_WRITE, Lsampl, UNIT_MA, UNIT_VOLT, cr_pack};
use hydrohil_comedi::plan::{BoardInfo, InsnPlan, SubdeviceInfo};
use hydrohil_rt::comedi::{ComediBoard, resolve};
use hydrohil_rt::{Backend, Executive, ExecutiveConfig, IoBoard, IoConfig, open_board};

use common::{Msd, fast_config};

fn r(min: f64, max: f64) -> ComediRange {
    ComediRange {
        min,
        max,
        unit: UNIT_VOLT,
    }
}

/// A 12-bit multifunction board as a driver describes it: subdevice 0 analog input
/// (8 channels: ±10 V, ±5 V, 4–20 mA), 1 analog output (2 channels: ±10 V, 0…10 V),
/// 2 digital I/O.
fn board() -> BoardInfo {
    BoardInfo {
        device: "/dev/comedi0".into(),
        driver: "fake_pcimio".into(),
        board: "fake-6025".into(),
        subdevices: vec![
            SubdeviceInfo {
                kind: 1,
                channels: 8,
                maxdata: 4095,
                ranges: vec![
                    r(-10.0, 10.0),
                    r(-5.0, 5.0),
                    ComediRange {
                        min: 4.0,
                        max: 20.0,
                        unit: UNIT_MA,
                    },
                ],
            },
            SubdeviceInfo {
                kind: 2,
                channels: 2,
                maxdata: 4095,
                ranges: vec![r(-10.0, 10.0), r(0.0, 10.0)],
            },
            SubdeviceInfo {
                kind: 5,
                channels: 8,
                maxdata: 1,
                ranges: vec![],
            },
        ],
    }
}

/// What the in-memory device saw and will answer.
#[derive(Default)]
struct Log {
    /// Per list: (insn, subdev, chanspec, code written or read).
    lists: Vec<Vec<(u32, u32, u32, Lsampl)>>,
    /// Codes the inputs read, by input index.
    input_codes: Vec<Lsampl>,
    /// The next this many lists stop after the writes (a read fails).
    fail_reads: usize,
    /// Every list from now on fails as a whole with this `errno`.
    fail_errno: Option<i32>,
}

struct Fake {
    info: BoardInfo,
    log: Arc<Mutex<Log>>,
}

impl Daq for Fake {
    fn info(&self) -> &BoardInfo {
        &self.info
    }
    fn do_insnlist(&mut self, plan: &mut InsnPlan) -> Result<usize, i32> {
        let mut log = self.log.lock().unwrap();
        if let Some(e) = log.fail_errno {
            log.lists.push(Vec::new());
            return Err(e);
        }
        let insns: Vec<_> = plan.insns().to_vec();
        let mut rec = Vec::new();
        let mut j = 0;
        for (i, insn) in insns.iter().enumerate() {
            assert_eq!(insn.n, 1);
            if insn.insn == INSN_READ {
                if log.fail_reads > 0 {
                    log.fail_reads -= 1;
                    log.lists.push(rec);
                    return Ok(i);
                }
                plan.store_input(j, log.input_codes[j]);
                j += 1;
            }
            rec.push((insn.insn, insn.subdev, insn.chanspec, plan.sample(i)));
        }
        log.lists.push(rec);
        Ok(insns.len())
    }
    fn strerror(&self, errno: i32) -> String {
        format!("fake error {errno}")
    }
}

fn fake(input_codes: Vec<Lsampl>) -> (Fake, Arc<Mutex<Log>>) {
    fake_on(board(), input_codes)
}

fn fake_on(info: BoardInfo, input_codes: Vec<Lsampl>) -> (Fake, Arc<Mutex<Log>>) {
    let log = Arc::new(Mutex::new(Log {
        input_codes,
        ..Log::default()
    }));
    (
        Fake {
            info,
            log: Arc::clone(&log),
        },
        log,
    )
}

/// The mock plant's map on the board: x → AO 0, v → AO 1 (safe 1.5 V), u ← AI 2 (diff).
fn comedi_config(period: f64, duration: f64) -> ExecutiveConfig {
    let mut c: ExecutiveConfig = toml::from_str(
        r#"
        [io]
        backend = "comedi"
        device = "/dev/comedi0"
        watchdog = 0.005
        outputs = [
          { signal = "x", range = [-1.0, 1.0], comedi = { subdevice = 1, channel = 0 } },
          { signal = "v", range = [-10.0, 10.0], comedi = { subdevice = 1, channel = 1, range = 0, aref = "ground", safe_volts = 1.5 } },
        ]
        inputs = [
          { signal = "u", range = [-1.0, 1.0], comedi = { subdevice = 0, channel = 2, aref = "diff" } },
        ]
        "#,
    )
    .unwrap();
    let f = fast_config(period, duration);
    c.rt = f.rt;
    c
}

#[test]
fn places_parse_and_bad_keys_are_refused() {
    let c = comedi_config(1e-3, 1.0);
    assert_eq!(c.io.backend, Backend::Comedi);
    c.validate().unwrap();
    let p = c.io.inputs[0].comedi.clone().unwrap();
    assert_eq!((p.subdevice, p.channel, p.range), (0, 2, 0));
    assert_eq!(p.aref, hydrohil_rt::ArefKey::Diff);
    assert_eq!(
        c.io.outputs[0].comedi.as_ref().unwrap().aref,
        hydrohil_rt::ArefKey::Ground
    );

    let parse = |chan: &str| {
        toml::from_str::<ExecutiveConfig>(&format!(
            "[io]\nbackend = \"comedi\"\ninputs = [ {{ signal = \"u\", range = [-1.0, 1.0], {chan} }} ]\n"
        ))
    };
    let e = parse("comedi = { subdevice = 0, channel = 0, gain = 2 }")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown field `gain`") && e.contains("safe_volts"),
        "{e}"
    );
    let e = parse("comedi = { subdevice = 0, channel = 0, aref = \"single\" }")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("single") && e.contains("ground") && e.contains("diff"),
        "{e}"
    );
    let e = parse("comedi = { channel = 0 }").unwrap_err().to_string();
    assert!(e.contains("missing field `subdevice`"), "{e}");

    // Structural checks (no device): a missing place, a place on another backend, a safe
    // value on an input, lockstep.
    let mut m = comedi_config(1e-3, 1.0);
    m.io.outputs[1].comedi = None;
    let e = m.validate().unwrap_err();
    assert_eq!(e.key, "io.outputs[1].comedi");
    assert!(e.to_string().contains("needs every channel's place"), "{e}");
    let mut u = comedi_config(1e-3, 1.0);
    u.io.backend = Backend::Udp;
    let e = u.validate().unwrap_err();
    assert_eq!(e.key, "io.outputs[0].comedi");
    assert!(e.to_string().contains("only for backend = \"comedi\""), "{e}");
    let mut s = comedi_config(1e-3, 1.0);
    s.io.inputs[0].comedi.as_mut().unwrap().safe_volts = Some(0.0);
    let e = s.validate().unwrap_err();
    assert_eq!(e.key, "io.inputs[0].comedi.safe_volts");
    let mut l = comedi_config(1e-3, 1.0);
    l.io.lockstep = true;
    let e = l.validate().unwrap_err();
    assert_eq!(e.key, "io.lockstep");
    assert!(e.to_string().contains("no reply frame"), "{e}");
}

#[test]
fn channels_are_checked_against_the_board_description() {
    let io = comedi_config(1e-3, 1.0).io;
    let layout = resolve(&io, &board()).unwrap();
    assert_eq!(layout.outputs.len(), 2);
    assert_eq!(layout.inputs[0].maxdata, 4095);
    assert_eq!(layout.safe_volts, vec![0.0, 1.5]);
    let t = layout.table();
    assert!(t.contains("driver fake_pcimio, board fake-6025"), "{t}");
    // The real resolution: 20 V / 4095 = 4.8840 mV; for x ∈ [-1, 1] on ±10 V: 4.884e-4.
    assert!(t.contains("LSB 4.8840 mV = 4.884e-4"), "{t}");
    assert!(t.contains("aref diff") && t.contains("safe 1.5 V"), "{t}");

    let err = |f: &dyn Fn(&mut IoConfig)| {
        let mut c = io.clone();
        f(&mut c);
        resolve(&c, &board()).err().unwrap().to_string()
    };
    let e = err(&|c| c.outputs[0].comedi.as_mut().unwrap().subdevice = 2);
    assert!(
        e.contains("io.outputs[0].comedi: subdevice = 2")
            && e.contains("digital I/O")
            && e.contains("analog output"),
        "{e}"
    );
    let e = err(&|c| c.outputs[0].comedi.as_mut().unwrap().subdevice = 5);
    assert!(e.contains("subdevice = 5") && e.contains("0..=2"), "{e}");
    let e = err(&|c| c.inputs[0].comedi.as_mut().unwrap().channel = 8);
    assert!(
        e.contains("io.inputs[0].comedi: channel = 8") && e.contains("0..=7"),
        "{e}"
    );
    let e = err(&|c| c.inputs[0].comedi.as_mut().unwrap().range = 3);
    assert!(e.contains("range = 3") && e.contains("0..=2"), "{e}");
    let e = err(&|c| c.outputs[1].comedi.as_mut().unwrap().channel = 0);
    assert!(
        e.contains("io.outputs[1]") && e.contains("already io.outputs[0]"),
        "{e}"
    );
    // A range that does not cover io.volts, one not in volts, a safe value outside it.
    let e = err(&|c| c.outputs[0].comedi.as_mut().unwrap().range = 1);
    assert!(
        e.contains("io.outputs[0].comedi.range = 1")
            && e.contains("[0, 10] V")
            && e.contains("does not cover io.volts = [-10, 10]"),
        "{e}"
    );
    let e = err(&|c| c.inputs[0].comedi.as_mut().unwrap().range = 2);
    assert!(
        e.contains("io.inputs[0].comedi.range = 2") && e.contains("not in volts"),
        "{e}"
    );
    let e = err(&|c| c.outputs[1].comedi.as_mut().unwrap().safe_volts = Some(12.0));
    assert!(
        e.contains("io.outputs[1].comedi.safe_volts = 12") && e.contains("[-10, 10] V"),
        "{e}"
    );
    // io.volts inside a narrower range is fine: ±5 V on the ±5 V input range.
    let mut c = io.clone();
    c.volts = [-5.0, 5.0];
    c.outputs[0].comedi.as_mut().unwrap().range = 0;
    c.inputs[0].comedi.as_mut().unwrap().range = 1;
    resolve(&c, &board()).unwrap();
}

fn codes_of(list: &[(u32, u32, u32, Lsampl)], insn: u32) -> Vec<Lsampl> {
    list.iter().filter(|e| e.0 == insn).map(|e| e.3).collect()
}

#[test]
fn one_instruction_list_per_period_with_comedis_conversion() {
    let cfg = comedi_config(1e-3, 1.0);
    let (dev, log) = fake(vec![3000]);
    let board = ComediBoard::new(dev, &cfg.io).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(1e-3), board).unwrap();
    let ai = r(-10.0, 10.0);
    let u_read = linear_to_phys(3000, &ai, 4095) / 10.0;
    for k in 0..50usize {
        let out = ex.step_once().unwrap();
        // Step 0 runs on the safe input exactly; every later one on the code read by the
        // previous period's list, through Comedi's conversion (the executive's converter is
        // 24-bit: ≤ 0.6 µV of 10 V).
        if k == 0 {
            assert_eq!(ex.inputs()[0], 0.0);
            assert!(!out.command);
        } else {
            assert!(out.command);
            assert!(
                (ex.inputs()[0] - u_read).abs() < 1e-6,
                "{} vs {u_read}",
                ex.inputs()[0]
            );
        }
        let log = log.lock().unwrap();
        assert_eq!(log.lists.len(), k + 1, "one list per period");
        let list = log.lists.last().unwrap();
        // Writes first (AO 0 and 1 of subdevice 1), then the read (AI 2 differential).
        assert_eq!(
            list.iter().map(|e| (e.0, e.1, e.2)).collect::<Vec<_>>(),
            vec![
                (INSN_WRITE, 1, cr_pack(0, 0, 0)),
                (INSN_WRITE, 1, cr_pack(1, 0, 0)),
                (INSN_READ, 0, cr_pack(2, 0, 2)),
            ]
        );
        // The sensor codes are comedi_from_phys of the plant's outputs mapped to volts.
        let y = ex.outputs();
        assert_eq!(
            codes_of(list, INSN_WRITE),
            vec![
                linear_from_phys(y[0] * 10.0, &ai, 4095),
                linear_from_phys(y[1], &ai, 4095)
            ]
        );
    }
    let b = ex.board();
    let c = b.counters();
    // 50 lists read the inputs; the last reading waits for the next period's step.
    assert_eq!(
        (c.tx_frames, c.rx_frames, c.rx_accepted, c.rx_errors),
        (50, 50, 49, 0)
    );
    assert_eq!(ex.stats().board_io.count, 50, "every list is timed");
    assert!(format!("{}", ex.stats()).contains("board I/O min"));
    // The plant moved under the command: u ≈ 0.465 pushes x up.
    assert!(ex.outputs()[0] > 0.0);
}

fn is_safe(list: &[(u32, u32, u32, Lsampl)]) -> bool {
    let ai = r(-10.0, 10.0);
    codes_of(list, INSN_WRITE) == vec![linear_from_phys(0.0, &ai, 4095), linear_from_phys(1.5, &ai, 4095)]
}

#[test]
fn outputs_go_safe_on_watchdog_trip_fault_end_of_run_and_drop() {
    let cfg = comedi_config(1e-3, 1.0);
    let (dev, log) = fake(vec![3000]);
    let mut plant = Msd::new(1e-3);
    plant.fault_at = Some(40);
    let board = ComediBoard::new(dev, &cfg.io).unwrap();
    let mut ex = Executive::new(cfg, plant, board).unwrap();
    for _ in 0..10 {
        assert!(!ex.step_once().unwrap().watchdog_tripped);
    }
    assert!(!is_safe(log.lock().unwrap().lists.last().unwrap()));
    // The board stops answering the reads for 10 lists: the inputs are held, the watchdog
    // (5 ms = 5 periods) trips, and from then on the lists write the safe volts.
    log.lock().unwrap().fail_reads = 10;
    let mut tripped_at = None;
    for k in 10..20 {
        let o = ex.step_once().unwrap();
        let log = log.lock().unwrap();
        let last = log.lists.last().unwrap();
        assert_eq!(codes_of(last, INSN_READ).len(), 0, "the read failed");
        if o.watchdog_tripped {
            tripped_at.get_or_insert(k);
            assert!(is_safe(last), "period {k}: tripped, so the safe volts");
        } else {
            assert!(!is_safe(last), "period {k}");
        }
    }
    assert_eq!(tripped_at, Some(15), "5 periods after the last read");
    assert_eq!(ex.board().counters().rx_errors, 10);
    // Reads again: control returns, and the plant's values are written again.
    for _ in 20..30 {
        ex.step_once().unwrap();
    }
    assert!(!ex.watchdog().is_tripped());
    assert!(!is_safe(log.lock().unwrap().lists.last().unwrap()));
    // The plant faults at its step 40: frozen, the lists write the safe volts.
    for _ in 30..45 {
        ex.step_once().unwrap();
    }
    assert!(ex.fault().is_some());
    assert!(is_safe(log.lock().unwrap().lists.last().unwrap()));
    // A run that ends (here: stop requested at once) leaves the safe volts with one more
    // list; dropping the board then adds none (they are already there).
    let n = log.lock().unwrap().lists.len();
    let r = ex.run(&AtomicBool::new(true));
    assert_eq!(r.reason, hydrohil_rt::StopReason::StopRequested);
    assert_eq!(log.lock().unwrap().lists.len(), n + 1);
    assert!(is_safe(log.lock().unwrap().lists.last().unwrap()));
    drop(ex);
    assert_eq!(log.lock().unwrap().lists.len(), n + 1);
}

#[test]
fn a_dropped_board_writes_the_safe_volts_and_saturated_inputs_are_counted() {
    let cfg = comedi_config(1e-3, 1.0);
    let (dev, log) = fake(vec![4095]);
    let mut board = ComediBoard::new(dev, &cfg.io).unwrap();
    let mut volts = [0f32];
    board.send(0, 0.0, 0, &[2.0, -3.0]).unwrap();
    assert!(board.take_exchange_ns().is_some());
    assert_eq!(board.take_exchange_ns(), None, "taken once");
    assert!(board.receive(&mut volts).unwrap().is_some());
    assert_eq!(volts[0], 10.0, "code 4095 is the range's top");
    assert!(
        board.receive(&mut volts).unwrap().is_none(),
        "one reading per list"
    );
    assert_eq!(board.counters().clamped, 1, "a saturated input");
    board.send(1, 0.0, 0, &[11.0, -3.0]).unwrap();
    assert_eq!(
        board.counters().clamped,
        3,
        "an output beyond the range, and the input again"
    );
    assert_eq!(
        codes_of(log.lock().unwrap().lists.last().unwrap(), INSN_WRITE)[0],
        4095
    );
    assert!(!is_safe(log.lock().unwrap().lists.last().unwrap()));
    drop(board);
    let log = log.lock().unwrap();
    assert_eq!(log.lists.len(), 3);
    assert!(is_safe(log.lists.last().unwrap()));
}

#[path = "../../comedi/tests/common/labpc.rs"]
mod labpc_desc;

fn labpc(device: &str) -> BoardInfo {
    labpc_desc::lab_pc_plus(device)
}

/// The mock plant on two Lab-PC+ boards: x → board 0 AO 1, v → board 1 AO 0 (safe
/// −2 V), u ← board 0 AI 0 (diff); ±5 V.
fn two_board_config() -> ExecutiveConfig {
    let mut c: ExecutiveConfig = toml::from_str(
        r#"
        [io]
        backend = "comedi"
        device = "/dev/comedi0"
        volts = [-5.0, 5.0]
        watchdog = 0.005
        outputs = [
          { signal = "x", range = [-1.0, 1.0], comedi = { subdevice = 1, channel = 1 } },
          { signal = "v", range = [-10.0, 10.0], comedi = { device = "/dev/comedi1", subdevice = 1, channel = 0, safe_volts = -2.0 } },
        ]
        inputs = [
          { signal = "u", range = [-1.0, 1.0], comedi = { subdevice = 0, channel = 0, aref = "diff" } },
        ]
        "#,
    )
    .unwrap();
    c.rt = fast_config(1e-3, 1.0).rt;
    c
}

type Logs = (Arc<Mutex<Log>>, Arc<Mutex<Log>>);

fn two_boards(cfg: &ExecutiveConfig) -> (ComediBoard<Fake>, Logs) {
    let (d0, l0) = fake_on(labpc("/dev/comedi0"), vec![3000]);
    let (d1, l1) = fake_on(labpc("/dev/comedi1"), vec![]);
    // Given in the other order: the board matches them to the channels by path.
    let b = ComediBoard::with_devices(vec![d1, d0], &cfg.io).unwrap();
    (b, (l0, l1))
}

fn is_safe_two(l0: &[(u32, u32, u32, Lsampl)], l1: &[(u32, u32, u32, Lsampl)]) -> bool {
    let ao = r(-5.0, 5.0);
    codes_of(l0, INSN_WRITE) == vec![linear_from_phys(0.0, &ao, 4095)]
        && codes_of(l1, INSN_WRITE) == vec![linear_from_phys(-2.0, &ao, 4095)]
}

#[test]
fn two_devices_one_list_each_per_period() {
    let cfg = two_board_config();
    assert_eq!(
        hydrohil_rt::comedi::device_paths(&cfg.io),
        vec![std::path::PathBuf::from("/dev/comedi0"), "/dev/comedi1".into()]
    );
    let (board, (l0, l1)) = two_boards(&cfg);
    let names: Vec<_> = board.daqs().map(|d| d.info.device.clone()).collect();
    assert_eq!(names, ["/dev/comedi0", "/dev/comedi1"], "lists in device order");
    let t = board.layout().table();
    assert!(
        t.starts_with(
            "comedi /dev/comedi0: driver ni_labpc, board lab-pc+\ncomedi /dev/comedi1: driver ni_labpc, board lab-pc+\n"
        ),
        "{t}"
    );
    assert!(
        t.contains("out v        /dev/comedi1 subdevice 1 channel 0 range 0 [-5, 5] V")
            && t.contains("in  u        /dev/comedi0 subdevice 0 channel 0"),
        "{t}"
    );
    let mut ex = Executive::new(cfg, Msd::new(1e-3), board).unwrap();
    let ao = r(-5.0, 5.0);
    let u_read = linear_to_phys(3000, &ao, 4095) / 5.0;
    for k in 0..30usize {
        ex.step_once().unwrap();
        if k > 0 {
            assert!((ex.inputs()[0] - u_read).abs() < 1e-6, "{}", ex.inputs()[0]);
        }
        let (a, b) = (l0.lock().unwrap(), l1.lock().unwrap());
        assert_eq!(
            (a.lists.len(), b.lists.len()),
            (k + 1, k + 1),
            "one list per device per period"
        );
        let (a, b) = (a.lists.last().unwrap(), b.lists.last().unwrap());
        // Board 0: x written on AO 1, then u read differentially on AI 0; board 1: v on AO 0.
        assert_eq!(
            a.iter().map(|e| (e.0, e.1, e.2)).collect::<Vec<_>>(),
            vec![
                (INSN_WRITE, 1, cr_pack(1, 0, 0)),
                (INSN_READ, 0, cr_pack(0, 0, 2))
            ]
        );
        assert_eq!(
            b.iter().map(|e| (e.0, e.1, e.2)).collect::<Vec<_>>(),
            vec![(INSN_WRITE, 1, cr_pack(0, 0, 0))]
        );
        let y = ex.outputs();
        assert_eq!(
            codes_of(a, INSN_WRITE),
            vec![linear_from_phys(y[0] * 5.0, &ao, 4095)]
        );
        assert_eq!(
            codes_of(b, INSN_WRITE),
            vec![linear_from_phys(y[1] / 2.0, &ao, 4095)]
        );
    }
    let c = ex.board().counters();
    assert_eq!(
        (c.tx_frames, c.rx_frames, c.rx_accepted, c.rx_errors),
        (30, 30, 29, 0)
    );
    assert_eq!(
        ex.stats().board_io.count,
        30,
        "one board I/O time per period, both lists"
    );
    // The end of the run: the safe volts on both boards, one more list each.
    let r = ex.run(&AtomicBool::new(true));
    assert_eq!(r.reason, hydrohil_rt::StopReason::StopRequested);
    let (a, b) = (l0.lock().unwrap(), l1.lock().unwrap());
    assert_eq!((a.lists.len(), b.lists.len()), (31, 31));
    assert!(is_safe_two(a.lists.last().unwrap(), b.lists.last().unwrap()));
}

#[test]
fn a_watchdog_trip_puts_both_devices_safe() {
    let cfg = two_board_config();
    let (board, (l0, l1)) = two_boards(&cfg);
    let mut ex = Executive::new(cfg, Msd::new(1e-3), board).unwrap();
    for _ in 0..5 {
        ex.step_once().unwrap();
    }
    // Board 0's read stops answering: the watchdog (5 periods) trips, and both boards
    // then write their safe volts (board 1's list itself is fine).
    l0.lock().unwrap().fail_reads = 100;
    let mut tripped = 0;
    for _ in 0..10 {
        let o = ex.step_once().unwrap();
        let (a, b) = (l0.lock().unwrap(), l1.lock().unwrap());
        let safe = is_safe_two(a.lists.last().unwrap(), b.lists.last().unwrap());
        assert_eq!(safe, o.watchdog_tripped);
        tripped += usize::from(o.watchdog_tripped);
    }
    assert_eq!(tripped, 5);
    assert_eq!(
        ex.board().counters().rx_errors,
        10,
        "one per period whose lists failed"
    );
}

#[test]
fn a_device_failing_mid_run_is_a_board_error_naming_it_and_both_go_safe() {
    let cfg = two_board_config();
    let (board, (l0, l1)) = two_boards(&cfg);
    let mut ex = Executive::new(cfg, Msd::new(1e-3), board).unwrap();
    for _ in 0..5 {
        ex.step_once().unwrap();
    }
    l1.lock().unwrap().fail_errno = Some(19);
    let e = match ex.step_once() {
        Err(hydrohil_rt::StopReason::BoardError(e)) => e,
        other => panic!("{other:?}"),
    };
    assert!(
        e.contains("Comedi device /dev/comedi1 (ni_labpc lab-pc+)")
            && e.contains("fake error 19")
            && !e.contains("/dev/comedi0"),
        "{e}"
    );
    assert_eq!(ex.board().last_errno(), Some(19));
    // Board 0 still did its list in that period.
    assert_eq!(l0.lock().unwrap().lists.len(), 6);
    // The run ends on it: the end writes the safe volts on board 0, and tries board 1.
    let rep = ex.run(&AtomicBool::new(false));
    match &rep.reason {
        hydrohil_rt::StopReason::BoardError(e) => assert!(e.contains("/dev/comedi1"), "{e}"),
        other => panic!("{other:?}"),
    }
    let a = l0.lock().unwrap();
    let ao = r(-5.0, 5.0);
    assert_eq!(
        codes_of(a.lists.last().unwrap(), INSN_WRITE),
        vec![linear_from_phys(0.0, &ao, 4095)]
    );
    let n1 = l1.lock().unwrap().lists.len();
    assert!(
        n1 >= 8,
        "board 1 tried in the failing period, the run's period and go_safe: {n1}"
    );
    drop(a);
    // Dropping the board tries once more (the safe volts were not confirmed on board 1),
    // on both boards before either closes.
    let n0 = l0.lock().unwrap().lists.len();
    drop(ex);
    assert_eq!(l0.lock().unwrap().lists.len(), n0 + 1);
    assert_eq!(l1.lock().unwrap().lists.len(), n1 + 1);
    // A board that recovers: the safe lists on both, once.
    let cfg = two_board_config();
    let (mut board, (l0, l1)) = two_boards(&cfg);
    l1.lock().unwrap().fail_errno = Some(5);
    let e = board.go_safe().unwrap_err().to_string();
    assert!(
        e.contains("/dev/comedi1")
            && e.contains("writing the safe output values")
            && e.contains("0 of 1 instructions"),
        "{e}"
    );
    l1.lock().unwrap().fail_errno = None;
    board.go_safe().unwrap();
    assert!(is_safe_two(
        l0.lock().unwrap().lists.last().unwrap(),
        l1.lock().unwrap().lists.last().unwrap()
    ));
}

#[test]
fn channels_are_checked_against_their_own_device() {
    let io = two_board_config().io;
    let infos = [labpc("/dev/comedi0"), labpc("/dev/comedi1")];
    let l = hydrohil_rt::comedi::resolve_on(&io, &infos).unwrap();
    assert_eq!(
        (l.output_device.clone(), l.input_device.clone()),
        (vec![0, 1], vec![0])
    );
    assert_eq!(l.safe_volts, vec![0.0, -2.0]);
    let err = |f: &dyn Fn(&mut IoConfig), infos: &[BoardInfo]| {
        let mut c = io.clone();
        f(&mut c);
        hydrohil_rt::comedi::resolve_on(&c, infos)
            .err()
            .unwrap()
            .to_string()
    };
    // Channel 2 of board 1's two analog outputs.
    let e = err(&|c| c.outputs[1].comedi.as_mut().unwrap().channel = 2, &infos);
    assert!(
        e.contains("io.outputs[1].comedi: channel = 2, but subdevice 1 of /dev/comedi1 has channels 0..=1"),
        "{e}"
    );
    // The same place on two boards is two channels; twice on one board is an error.
    let mut c = io.clone();
    c.outputs[1].comedi.as_mut().unwrap().channel = 1;
    hydrohil_rt::comedi::resolve_on(&c, &infos).unwrap();
    let e = err(
        &|c| {
            c.outputs[1].comedi.as_mut().unwrap().channel = 1;
            c.outputs[1].comedi.as_mut().unwrap().device = None;
        },
        &infos,
    );
    assert!(
        e.contains("io.outputs[1].comedi: subdevice 1 channel 1 of /dev/comedi0 is already io.outputs[0]"),
        "{e}"
    );
    // A device with no description, and an empty path.
    let e = err(
        &|c| c.outputs[1].comedi.as_mut().unwrap().device = Some("/dev/comedi7".into()),
        &infos,
    );
    assert!(
        e.contains("io.outputs[1].comedi.device = \"/dev/comedi7\"")
            && e.contains("/dev/comedi0, /dev/comedi1"),
        "{e}"
    );
    let e = err(&|_| {}, &infos[..1]);
    assert!(
        e.contains("io.outputs[1].comedi.device = \"/dev/comedi1\""),
        "{e}"
    );
    let e = err(
        &|c| c.outputs[1].comedi.as_mut().unwrap().device = Some("".into()),
        &infos,
    );
    assert!(
        e.contains("io.outputs[1].comedi.device = \"\"") && e.contains("omit it"),
        "{e}"
    );
    // io.device's channels name io.device when theirs is missing.
    let mut c = io.clone();
    c.device = "/dev/comedi5".into();
    let e = hydrohil_rt::comedi::resolve_on(&c, &infos)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("io.device = \"/dev/comedi5\""), "{e}");
    // Opening: each device once, in order; one that does not open is named by its key.
    let mut opened = Vec::new();
    let e = hydrohil_rt::comedi::open_devices(&io, |p: &str| {
        opened.push(p.to_string());
        if p == "/dev/comedi1" {
            Err("cannot open Comedi device /dev/comedi1: No such device".to_string())
        } else {
            Ok(fake_on(labpc(p), vec![0]).0)
        }
    })
    .err()
    .unwrap()
    .to_string();
    assert_eq!(opened, ["/dev/comedi0", "/dev/comedi1"]);
    assert!(
        e.contains("io.outputs[1].comedi.device = \"/dev/comedi1\": cannot open Comedi device /dev/comedi1"),
        "{e}"
    );
    let b = hydrohil_rt::comedi::open_devices(&io, |p: &str| Ok::<_, String>(fake_on(labpc(p), vec![0]).0))
        .unwrap();
    assert_eq!(b.daqs().count(), 2);
    // A device given twice, or used by no channel, is refused.
    let (a, _) = fake_on(labpc("/dev/comedi0"), vec![0]);
    let (b, _) = fake_on(labpc("/dev/comedi1"), vec![]);
    let (x, _) = fake_on(labpc("/dev/comedi2"), vec![]);
    let e = ComediBoard::with_devices(vec![a, b, x], &io)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("/dev/comedi2 is given twice or used by no channel"),
        "{e}"
    );
}

#[cfg(not(feature = "comedi"))]
#[test]
fn a_build_without_the_feature_refuses_the_comedi_backend() {
    let e = open_board(&comedi_config(1e-3, 1.0).io)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("built without Comedi support")
            && e.contains("--features comedi")
            && e.contains("/dev/comedi0"),
        "{e}"
    );
}

#[cfg(feature = "comedi")]
#[test]
fn a_missing_device_is_a_clear_error() {
    let mut io = comedi_config(1e-3, 1.0).io;
    io.device = "/dev/comedi_hydrohil_none".into();
    let e = open_board(&io).err().unwrap().to_string();
    assert!(
        e.contains("cannot open Comedi device /dev/comedi_hydrohil_none") && e.contains("docs/hardware.md"),
        "{e}"
    );
}

/// Where a Comedi device exists (e.g. the kernel's `comedi_test` driver configured on
/// /dev/comedi0): one output and one input on channel 0, range 0 of the first analog
/// output and analog input subdevices, exchanged through the real library; the outputs
/// go safe at the end.
#[cfg(feature = "comedi")]
#[test]
fn a_real_device_where_there_is_one() {
    use hydrohil_comedi::device::ComediDaq;
    use hydrohil_rt::{ArefKey, ChannelSpec, ComediPlace};
    let Some(path) = (0..4)
        .map(|i| format!("/dev/comedi{i}"))
        .find(|p| std::path::Path::new(p).exists())
    else {
        println!("SKIPPED: no /dev/comedi* device on this machine (the hardware test needs one)");
        return;
    };
    let daq = ComediDaq::open(&path).unwrap();
    let info = daq.info().clone();
    println!("{info}");
    let find = |kind: i32| {
        info.subdevices
            .iter()
            .position(|s| s.kind == kind && s.channels > 0)
    };
    let (Some(ao), Some(ai)) = (find(2), find(1)) else {
        println!("SKIPPED: {path} has no analog output and analog input subdevice");
        return;
    };
    let g = info.subdevices[ao].ranges[0];
    let h = info.subdevices[ai].ranges[0];
    let place = |subdevice: usize| ComediPlace {
        device: None,
        subdevice: subdevice as u32,
        channel: 0,
        range: 0,
        aref: ArefKey::Ground,
        safe_volts: None,
    };
    let io = IoConfig {
        backend: Backend::Comedi,
        device: path.clone().into(),
        volts: [g.min.max(h.min), g.max.min(h.max)],
        outputs: vec![ChannelSpec {
            signal: "x".into(),
            range: [-1.0, 1.0],
            comedi: Some(place(ao)),
        }],
        inputs: vec![ChannelSpec {
            signal: "u".into(),
            range: [-1.0, 1.0],
            comedi: Some(place(ai)),
        }],
        ..IoConfig::default()
    };
    let mut board = ComediBoard::new(daq, &io).unwrap();
    let mut v = [0f32];
    for k in 0..10 {
        board.send(k, 0.0, 0, &[0.5 * io.volts[1] as f32]).unwrap();
        assert!(
            board.receive(&mut v).unwrap().is_some(),
            "list {k} failed: {:?}",
            board.last_errno()
        );
        assert!(v[0] >= h.min as f32 && v[0] <= h.max as f32);
    }
    println!("{path}: 10 lists, last input {} V", v[0]);
    board.go_safe().unwrap();
}
