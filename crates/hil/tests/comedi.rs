//! scenarios/fig9-comedi.toml without hardware: it loads, its channels resolve against the
//! description of the board it names (an NI PCI-6229 as ni_pcimio presents it: what
//! `hydrohil io probe` prints), the model runs against that board in memory with one
//! instruction list per period and no allocation, and the keys that do not apply to a Comedi board are
//! refused naming the file.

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
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig9-comedi.toml"
    ))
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
    let o: Vec<_> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let exp = load_experiment(&scenario(), &o, false).unwrap();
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
