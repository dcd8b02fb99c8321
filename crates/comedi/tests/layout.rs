//! The hand-written `repr(C)` structs against the C headers: a small C program prints
//! `sizeof` and `offsetof` of comedi_insn, comedi_insnlist and comedi_range and the
//! constants used, compiled with the system's `cc`. Runs where the headers
//! (`libcomedi-dev`) and a C compiler exist, and says so when skipped.

use std::mem::{offset_of, size_of};
use std::process::Command;

use hydrohil_comedi::ffi::{
    AREF_COMMON, AREF_DIFF, AREF_GROUND, ComediInsn, ComediInsnlist, ComediRange, INSN_READ, INSN_WRITE,
    OOR_NUMBER, SUBD_AI, SUBD_AO, UNIT_MA, UNIT_NONE, UNIT_VOLT, cr_pack,
};

const PROGRAM: &str = r#"
#include <stdio.h>
#include <stddef.h>
#include <comedilib.h>
int main(void) {
    printf("insn %zu %zu %zu %zu %zu %zu %zu\n", sizeof(comedi_insn), offsetof(comedi_insn, insn),
        offsetof(comedi_insn, n), offsetof(comedi_insn, data), offsetof(comedi_insn, subdev),
        offsetof(comedi_insn, chanspec), offsetof(comedi_insn, unused));
    printf("insnlist %zu %zu %zu\n", sizeof(comedi_insnlist), offsetof(comedi_insnlist, n_insns),
        offsetof(comedi_insnlist, insns));
    printf("range %zu %zu %zu %zu\n", sizeof(comedi_range), offsetof(comedi_range, min),
        offsetof(comedi_range, max), offsetof(comedi_range, unit));
    printf("const %u %u %u %u %u %u %u %u %d %d %d %u\n", INSN_READ, INSN_WRITE, AREF_GROUND, AREF_COMMON,
        AREF_DIFF, UNIT_volt, UNIT_mA, UNIT_none, COMEDI_SUBD_AI, COMEDI_SUBD_AO, COMEDI_OOR_NUMBER,
        CR_PACK(5, 3, AREF_DIFF));
    return 0;
}
"#;

#[test]
fn structs_and_constants_match_the_c_headers() {
    if !std::path::Path::new("/usr/include/comedilib.h").exists() {
        println!("SKIPPED: /usr/include/comedilib.h not found (apt-get install libcomedi-dev)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("hydrohil-comedi-layout-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("layout.c");
    let exe = dir.join("layout");
    std::fs::write(&src, PROGRAM).unwrap();
    let cc = match Command::new("cc").arg(&src).arg("-o").arg(&exe).output() {
        Ok(o) => o,
        Err(e) => {
            println!("SKIPPED: no C compiler `cc` ({e})");
            return;
        }
    };
    assert!(cc.status.success(), "{}", String::from_utf8_lossy(&cc.stderr));
    let out = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let line = |tag: &str| -> Vec<u64> {
        out.lines()
            .find_map(|l| l.strip_prefix(&format!("{tag} ")))
            .unwrap_or_else(|| panic!("{tag} in {out}"))
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let us = |v: &[usize]| v.iter().map(|x| *x as u64).collect::<Vec<_>>();
    assert_eq!(
        line("insn"),
        us(&[
            size_of::<ComediInsn>(),
            offset_of!(ComediInsn, insn),
            offset_of!(ComediInsn, n),
            offset_of!(ComediInsn, data),
            offset_of!(ComediInsn, subdev),
            offset_of!(ComediInsn, chanspec),
            offset_of!(ComediInsn, unused),
        ])
    );
    assert_eq!(
        line("insnlist"),
        us(&[
            size_of::<ComediInsnlist>(),
            offset_of!(ComediInsnlist, n_insns),
            offset_of!(ComediInsnlist, insns)
        ])
    );
    assert_eq!(
        line("range"),
        us(&[
            size_of::<ComediRange>(),
            offset_of!(ComediRange, min),
            offset_of!(ComediRange, max),
            offset_of!(ComediRange, unit),
        ])
    );
    let c = line("const");
    let ours = [
        u64::from(INSN_READ),
        u64::from(INSN_WRITE),
        u64::from(AREF_GROUND),
        u64::from(AREF_COMMON),
        u64::from(AREF_DIFF),
        u64::from(UNIT_VOLT),
        u64::from(UNIT_MA),
        u64::from(UNIT_NONE),
        SUBD_AI as u64,
        SUBD_AO as u64,
        OOR_NUMBER as u64,
        u64::from(cr_pack(5, 3, AREF_DIFF)),
    ];
    assert_eq!(c, ours);
}
