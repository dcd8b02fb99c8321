//! scenarios/fig9-comedi.toml without hardware: it loads, its channels resolve against the
//! description of the board it names (an NI PCI-6229 as ni_pcimio presents it: what
//! `hydrohil io probe` prints), the model runs against that board in memory with one
//! instruction list per period and no allocation, and the keys that do not apply to a Comedi board are
//! refused naming the file. scenarios/fig9-labpc2.toml, the paper's two Lab-PC+ boards:
//! it loads, each channel resolves against its own board, and the model runs against the
//! two boards in memory: one list per board per period with the exact codes of the
//! paper's wiring, the safe volts on both at the end, no allocation.

use std::path::PathBuf;

use hydrohil_comedi::daq::Daq;
use hydrohil_comedi::ffi::{ComediRange, INSN_READ, UNIT_VOLT};
use hydrohil_comedi::plan::{BoardInfo, InsnPlan, SubdeviceInfo};
use hydrohil_config::{Override, load_experiment};
use hydrohil_hil::{HilPlant, ServeOptions, executive_config};
use hydrohil_rt::alloc_count::{CountingAllocator, count};
use hydrohil_rt::comedi::{ComediBoard, resolve};
use hydrohil_rt::{Backend, Executive, IoBoard, Plant};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn scenario() -> PathBuf {
    scenario_file("fig9-comedi.toml")
}

fn scenario_file(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios")).join(name)
}

/// An NI PCI-6229 (ni_pcimio): 0 = 32 analog inputs, 16 bits, ranges ±10, ±5, ±1, ±0.2 V;
/// 1 = 4 analog outputs, 16 bits, ±10 V; 2 = 32 digital I/O lines.
fn pci_6229() -> BoardInfo {
    let bip = |v: f64| ComediRange {
        min: -v,
        max: v,
        unit: UNIT_VOLT,
    };
    BoardInfo {
        device: "/dev/comedi0".into(),
        driver: "ni_pcimio".into(),
        board: "pci-6229".into(),
        subdevices: vec![
            SubdeviceInfo {
                kind: 1,
                channels: 32,
                maxdata: 65535,
                ranges: vec![bip(10.0), bip(5.0), bip(1.0), bip(0.2)],
            },
            SubdeviceInfo {
                kind: 2,
                channels: 4,
                maxdata: 65535,
                ranges: vec![bip(10.0)],
            },
            SubdeviceInfo {
                kind: 5,
                channels: 32,
                maxdata: 1,
                ranges: vec![],
            },
        ],
    }
}

/// The board in memory: every read gives mid-scale (0 V: valves centred); counts lists.
struct MidScale {
    info: BoardInfo,
    lists: usize,
}

impl Daq for MidScale {
    fn info(&self) -> &BoardInfo {
        &self.info
    }
    fn do_insnlist(&mut self, plan: &mut InsnPlan) -> Result<usize, i32> {
        self.lists += 1;
        let reads = plan.insns().iter().filter(|i| i.insn == INSN_READ).count();
        for j in 0..reads {
            plan.store_input(j, 32768);
        }
        Ok(plan.insns().len())
    }
}

fn load(sets: &[&str]) -> Result<hydrohil_rt::ExecutiveConfig, String> {
    load_file(&scenario(), sets)
}

fn load_file(file: &std::path::Path, sets: &[&str]) -> Result<hydrohil_rt::ExecutiveConfig, String> {
    let o: Vec<_> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let exp = load_experiment(file, &o, false).unwrap();
    executive_config(&exp, &ServeOptions::default()).map_err(|e| e.to_string())
}

#[test]
fn the_comedi_scenario_loads_and_resolves_against_its_board() {
    let cfg = load(&[]).unwrap();
    assert_eq!(cfg.io.backend, Backend::Comedi);
    assert_eq!(cfg.io.device, PathBuf::from("/dev/comedi0"));
    let layout = resolve(&cfg.io, &pci_6229()).unwrap();
    assert_eq!((layout.outputs.len(), layout.inputs.len()), (3, 3));
    assert_eq!(layout.safe_volts, vec![0.0, 0.0, -10.0]);
    let t = layout.table();
    // 16 bits over 20 V: 0.3052 mV; θ over [0, 4.71] rad on 20 V: 7.19e-5 rad.
    assert!(t.contains("theta1   subdevice 1 channel 0 range 0 [-10, 10] V aref ground, maxdata 65535, LSB 0.3052 mV = 7.187e-5"), "{t}");
    assert!(
        t.contains("u3       subdevice 0 channel 2 range 0 [-10, 10] V aref diff"),
        "{t}"
    );

    // The model against the board in memory: one list per period, valves centred.
    let exp = load_experiment(&scenario(), &[], false).unwrap();
    let dev = MidScale {
        info: pci_6229(),
        lists: 0,
    };
    let board = ComediBoard::new(dev, &cfg.io).unwrap();
    let mut cfg = cfg;
    cfg.rt.pacing = hydrohil_rt::Pacing::Fast;
    cfg.rt.record = None;
    let mut ex = Executive::new(cfg, HilPlant::new(&exp).unwrap(), board).unwrap();
    for _ in 0..20 {
        ex.step_once().unwrap();
    }
    assert_eq!(ex.board().daq().lists, 20);
    // The period's work through the Comedi board allocates nothing.
    let (n, _) = count(|| {
        for _ in 0..200 {
            ex.step_once().unwrap();
        }
    });
    assert_eq!(n, 0, "allocations in 200 periods");
    assert_eq!(count(|| Box::new(1)).0, 1, "the counting allocator is installed");
    assert_eq!(ex.board().daq().lists, 220);
    assert_eq!(ex.board().counters().rx_accepted, 219);
    // Code 32768 of 65535 on ±10 V is +0.153 mV: u = 1.53e-5 after step 0's safe 0.
    for u in ["u1", "u2", "u3"] {
        let i = ex.plant().input_names().iter().position(|n| *n == u).unwrap();
        assert!(
            (ex.inputs()[i] - 10.0 / 65535.0 / 10.0).abs() < 1e-6,
            "{u} {:?}",
            ex.inputs()
        );
    }
    // A board with only two analog outputs (the Lab-PC+) cannot take xp on channel 2.
    let mut two = pci_6229();
    two.subdevices[1].channels = 2;
    let e = resolve(&load(&[]).unwrap().io, &two).err().unwrap().to_string();
    assert!(
        e.contains("io.outputs[2].comedi: channel = 2") && e.contains("0..=1"),
        "{e}"
    );
}

#[test]
fn keys_a_comedi_board_does_not_use_are_refused() {
    for (set, key) in [
        ("io.bits=12", "io.bits"),
        ("io.baud=115200", "io.baud"),
        ("io.bind=\"127.0.0.1:1\"", "io.bind"),
    ] {
        let e = load(&[set]).unwrap_err();
        assert!(
            e.contains("fig9-comedi.toml") && e.contains(key) && e.contains("remove"),
            "{e}"
        );
    }
    let e = load(&["io.lockstep=true"]).unwrap_err();
    assert!(e.contains("io.lockstep") && e.contains("no reply frame"), "{e}");
}

#[path = "../../comedi/tests/common/labpc.rs"]
mod labpc_desc;
use labpc_desc::lab_pc_plus as labpc;

/// Per list: (insn, subdevice, chanspec, code written or read).
type Lists = std::sync::Arc<std::sync::Mutex<Vec<Vec<(u32, u32, u32, u32)>>>>;

/// A board in memory that logs every list and reads `codes` on its inputs.
struct Logged {
    info: BoardInfo,
    codes: Vec<u32>,
    lists: Lists,
}

impl Daq for Logged {
    fn info(&self) -> &BoardInfo {
        &self.info
    }
    fn do_insnlist(&mut self, plan: &mut InsnPlan) -> Result<usize, i32> {
        let mut j = 0;
        let mut rec = Vec::with_capacity(plan.insns().len());
        for i in 0..plan.insns().len() {
            let insn = plan.insns()[i];
            if insn.insn == INSN_READ {
                plan.store_input(j, self.codes[j]);
                j += 1;
            }
            rec.push((insn.insn, insn.subdev, insn.chanspec, plan.sample(i)));
        }
        self.lists.lock().unwrap().push(rec);
        Ok(plan.insns().len())
    }
}

#[test]
fn the_two_labpc_scenario_runs_on_two_boards_with_the_papers_wiring() {
    use hydrohil_comedi::daq::{linear_from_phys, linear_to_phys};
    use hydrohil_comedi::ffi::{INSN_WRITE, cr_pack};
    use hydrohil_rt::{Converter, Direction, resolve_channels};

    let file = scenario_file("fig9-labpc2.toml");
    let cfg = load_file(&file, &[]).unwrap();
    assert_eq!(cfg.io.backend, Backend::Comedi);
    assert_eq!(cfg.io.volts, [-5.0, 5.0]);
    assert_eq!(
        hydrohil_rt::comedi::device_paths(&cfg.io),
        [PathBuf::from("/dev/comedi0"), PathBuf::from("/dev/comedi1")]
    );
    let boards = [labpc("/dev/comedi0"), labpc("/dev/comedi1")];
    let layout = hydrohil_rt::comedi::resolve_on(&cfg.io, &boards).unwrap();
    assert_eq!(
        layout.output_device,
        [0, 0, 1],
        "θ1, θ2 on board 0; xp on board 1"
    );
    assert_eq!(layout.input_device, [0, 0, 0], "u1…u3 on board 0");
    assert_eq!(layout.safe_volts, [0.0, 0.0, -5.0]);
    let t = layout.table();
    // 12 bits over 10 V: 2.4420 mV; xp over [0, 0.2] m on 10 V: 4.884e-5 m.
    assert!(
        t.contains("comedi /dev/comedi1: driver ni_labpc, board lab-pc+")
            && t.contains("out xp       /dev/comedi1 subdevice 1 channel 0 range 0 [-5, 5] V aref ground, maxdata 4095, LSB 2.4420 mV = 4.884e-5 signal units, safe -5 V"),
        "{t}"
    );
    // Board 1 has two analog outputs: xp on its channel 2 is refused naming the key.
    let mut c = cfg.clone();
    c.io.outputs[2].comedi.as_mut().unwrap().channel = 2;
    let e = hydrohil_rt::comedi::resolve_on(&c.io, &boards)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("io.outputs[2].comedi: channel = 2, but subdevice 1 of /dev/comedi1 has channels 0..=1"),
        "{e}"
    );
    // A ±10 V full scale does not fit the Lab-PC+'s ±5 V ranges.
    let c = load_file(&file, &["io.volts=[-10.0, 10.0]"]).unwrap();
    let e = hydrohil_rt::comedi::resolve_on(&c.io, &boards)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("io.outputs[0].comedi.range = 0") && e.contains("of /dev/comedi0 is [-5, 5] V"),
        "{e}"
    );

    // The model against the two boards in memory.
    let exp = load_experiment(&file, &[], false).unwrap();
    // The logs are reserved for every list of the test, so that a period's only
    // allocations below are the two records the logs keep.
    let log = || Lists::new(std::sync::Mutex::new(Vec::with_capacity(200)));
    let (l0, l1) = (log(), log());
    let codes = vec![2048 + 409, 2048 - 205, 2048];
    let dev = |info: &BoardInfo, codes: Vec<u32>, lists: &Lists| Logged {
        info: info.clone(),
        codes,
        lists: lists.clone(),
    };
    let board = ComediBoard::with_devices(
        vec![dev(&boards[0], codes.clone(), &l0), dev(&boards[1], vec![], &l1)],
        &cfg.io,
    )
    .unwrap();
    let mut cfg = cfg;
    cfg.rt.pacing = hydrohil_rt::Pacing::Fast;
    cfg.rt.record = None;
    let plant = HilPlant::new(&exp).unwrap();
    let conv = Converter::new(24, -5.0, 5.0).unwrap();
    let out_ch = resolve_channels(&cfg.io.outputs, plant.output_names(), conv, Direction::Output).unwrap();
    let mut ex = Executive::new(cfg, plant, board).unwrap();
    let ao = ComediRange {
        min: -5.0,
        max: 5.0,
        unit: UNIT_VOLT,
    };
    let code_of = |ex: &Executive<HilPlant, ComediBoard<Logged>>, k: usize| {
        let ch = &out_ch[k];
        linear_from_phys(f64::from(ch.to_volts(ex.outputs()[ch.index])), &ao, 4095)
    };
    for k in 0..100usize {
        ex.step_once().unwrap();
        let (a, b) = (l0.lock().unwrap(), l1.lock().unwrap());
        assert_eq!(
            (a.len(), b.len()),
            (k + 1, k + 1),
            "one list per board per period"
        );
        let (a, b) = (a.last().unwrap(), b.last().unwrap());
        // Board 0: θ1 → AO 0, θ2 → AO 1, then u1…u3 ← AI 0…2 differential (aref 2).
        let want0 = vec![
            (INSN_WRITE, 1, cr_pack(0, 0, 0), code_of(&ex, 0)),
            (INSN_WRITE, 1, cr_pack(1, 0, 0), code_of(&ex, 1)),
            (INSN_READ, 0, cr_pack(0, 0, 2), codes[0]),
            (INSN_READ, 0, cr_pack(1, 0, 2), codes[1]),
            (INSN_READ, 0, cr_pack(2, 0, 2), codes[2]),
        ];
        assert_eq!(*a, want0, "period {k}");
        // Board 1: xp → AO 0.
        assert_eq!(
            *b,
            vec![(INSN_WRITE, 1, cr_pack(0, 0, 0), code_of(&ex, 2))],
            "period {k}"
        );
    }
    // The commands read reach the plant: u = comedi_to_phys(code) / 5 V.
    for (u, code) in ["u1", "u2", "u3"].into_iter().zip(&codes) {
        let i = ex.plant().input_names().iter().position(|n| *n == u).unwrap();
        let want = linear_to_phys(*code, &ao, 4095) / 5.0;
        assert!(
            (ex.inputs()[i] - want).abs() < 1e-6,
            "{u}: {} vs {want}",
            ex.inputs()[i]
        );
    }
    // Valve 1 open: θ1 moved; its code on board 0 follows (≈ 135° of [0, 4.71] rad).
    let theta1 = ex.outputs()[out_ch[0].index];
    assert!((theta1 - 135f64.to_radians()).abs() > 1e-4, "{theta1}");
    // The period's work on two boards allocates nothing of its own: the only allocations
    // are the records the two in-memory boards keep, one per list.
    let (n, _) = count(|| {
        for _ in 0..50 {
            ex.step_once().unwrap();
        }
    });
    assert_eq!(n, 2 * 50, "allocations in 50 periods: only the two logs' records");
    // The end of the run: one more list on each board, the safe volts on both.
    let r = ex.run(&std::sync::atomic::AtomicBool::new(true));
    assert_eq!(r.reason, hydrohil_rt::StopReason::StopRequested);
    let (a, b) = (l0.lock().unwrap(), l1.lock().unwrap());
    assert_eq!((a.len(), b.len()), (151, 151));
    let safe = |v: f64| linear_from_phys(v, &ao, 4095);
    let writes = |l: &[(u32, u32, u32, u32)]| {
        l.iter()
            .filter(|e| e.0 == INSN_WRITE)
            .map(|e| e.3)
            .collect::<Vec<_>>()
    };
    assert_eq!(writes(a.last().unwrap()), [safe(0.0), safe(0.0)]);
    assert_eq!(writes(b.last().unwrap()), [safe(-5.0)]);
    assert_eq!(safe(-5.0), 0);
}
