//! Channel plans and instruction lists, without hardware and without libcomedi: checks of
//! configured channels against a board description (the Lab-PC+ as ni_labpc describes it),
//! the chanspec packing of comedi.h, and the one-list-per-period layout.

use hydrohil_comedi::ffi::{AREF_DIFF, INSN_READ, INSN_WRITE, cr_pack};
use hydrohil_comedi::plan::{Aref, BoardInfo, ComediChannel, Direction, InsnPlan, PlanError};

#[path = "common/labpc.rs"]
mod labpc;
use labpc::{bip, uni};

fn lab_pc_plus() -> BoardInfo {
    labpc::lab_pc_plus("/dev/comedi0")
}

fn ch(subdevice: u32, channel: u32, range: u32, aref: Aref) -> ComediChannel {
    ComediChannel {
        subdevice,
        channel,
        range,
        aref,
    }
}

#[test]
fn the_papers_wiring_resolves() {
    let b = lab_pc_plus();
    let outs = [ch(1, 0, 0, Aref::Ground), ch(1, 1, 0, Aref::Ground)];
    let ins = [
        ch(0, 0, 0, Aref::Diff),
        ch(0, 1, 0, Aref::Diff),
        ch(0, 2, 8, Aref::Ground),
    ];
    let o = b.resolve(Direction::Output, &outs).unwrap();
    let i = b.resolve(Direction::Input, &ins).unwrap();
    assert_eq!(o[0].range, bip(5.0));
    assert_eq!(i[2].range, uni(10.0));
    assert!(o.iter().chain(&i).all(|r| r.maxdata == 4095));
}

#[test]
fn bad_channels_are_refused_naming_what_the_board_has() {
    let b = lab_pc_plus();
    let e = |dir, c: ComediChannel| b.resolve(dir, &[c]).unwrap_err();
    let m = e(Direction::Output, ch(7, 0, 0, Aref::Ground));
    assert!(matches!(m, PlanError::NoSubdevice { last: 2, .. }), "{m}");
    assert!(
        m.to_string().contains("subdevice = 7") && m.to_string().contains("lab-pc+"),
        "{m}"
    );
    let m = e(Direction::Output, ch(0, 0, 0, Aref::Ground)).to_string();
    assert!(
        m.contains("io.outputs[0]") && m.contains("analog input") && m.contains("need an analog output"),
        "{m}"
    );
    let m = e(Direction::Input, ch(0, 8, 0, Aref::Ground)).to_string();
    assert!(m.contains("channel = 8") && m.contains("0..=7"), "{m}");
    let m = e(Direction::Output, ch(1, 0, 2, Aref::Ground)).to_string();
    assert!(
        m.contains("range = 2") && m.contains("0..=1") && m.contains("io probe"),
        "{m}"
    );
    let m = b
        .resolve(
            Direction::Input,
            &[ch(0, 3, 0, Aref::Ground), ch(0, 3, 1, Aref::Diff)],
        )
        .unwrap_err()
        .to_string();
    assert!(m.contains("io.inputs[1]") && m.contains("io.inputs[0]"), "{m}");
    assert_eq!(Aref::parse("diff"), Some(Aref::Diff));
    assert_eq!(Aref::parse("differential"), None);
}

#[test]
fn chanspec_is_cr_pack() {
    // CR_PACK(chan, rng, aref) = (aref & 3) << 24 | (rng & 0xff) << 16 | chan.
    assert_eq!(cr_pack(3, 2, AREF_DIFF), 0x0202_0003);
    assert_eq!(cr_pack(0, 0, 0), 0);
    assert_eq!(cr_pack(0xffff, 0xff, 3), 0x03ff_ffff);
}

#[test]
fn one_list_writes_then_reads_over_fixed_buffers() {
    let outs = [ch(1, 0, 0, Aref::Ground), ch(1, 1, 1, Aref::Ground)];
    let ins = [
        ch(0, 0, 0, Aref::Diff),
        ch(0, 1, 0, Aref::Diff),
        ch(0, 2, 8, Aref::Common),
    ];
    let mut p = InsnPlan::new(&outs, &ins);
    let kinds: Vec<u32> = p.insns().iter().map(|i| i.insn).collect();
    assert_eq!(kinds, [INSN_WRITE, INSN_WRITE, INSN_READ, INSN_READ, INSN_READ]);
    assert!(p.insns().iter().all(|i| i.n == 1 && i.unused == [0; 3]));
    assert_eq!(p.insns()[1].chanspec, cr_pack(1, 1, 0));
    assert_eq!(p.insns()[4].chanspec, cr_pack(2, 8, 1));
    assert_eq!(p.insns()[2].subdev, 0);
    // Each instruction's data pointer is its own slot: what the driver writes there is
    // what input() returns, and set_output() lands where the driver reads.
    p.set_output(1, 4000);
    p.store_input(2, 1234);
    for (k, insn) in p.insns().iter().enumerate() {
        // SAFETY: the plan owns the slots.
        assert_eq!(unsafe { *insn.data }, p.sample(k));
    }
    assert_eq!(p.sample(1), 4000);
    assert_eq!(p.input(2), 1234);
    let l = p.as_list();
    assert_eq!(l.n_insns, 5);
    // Moving the plan keeps the pointers valid (the buffers are on the heap).
    let moved = Box::new(p);
    assert_eq!(unsafe { *moved.insns()[4].data }, 1234);
}

#[test]
fn probe_listing() {
    let s = lab_pc_plus().to_string();
    assert!(
        s.starts_with("/dev/comedi0: driver ni_labpc, board lab-pc+\n"),
        "{s}"
    );
    assert!(
        s.contains(
            "  subdevice 0: analog input, 8 channels, maxdata 4095, ranges:\n    range 0: [-5, 5] V\n"
        ),
        "{s}"
    );
    assert!(s.contains("  subdevice 1: analog output, 2 channels, maxdata 4095, ranges:\n    range 0: [-5, 5] V\n    range 1: [0, 10] V\n"), "{s}");
    assert!(s.contains("  subdevice 2: digital I/O, 24 channels\n"), "{s}");
}
