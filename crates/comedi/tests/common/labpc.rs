//! The Lab-PC+ as the ni_labpc driver presents it (what `hydrohil io probe` prints for
//! one): subdevice 0 analog input (8 channels, 12 bits, 16 ranges: ±5 V … ±0.05 V, then
//! 0…10 V … 0…0.1 V), 1 analog output (2 channels, ±5 V or 0…10 V), 2 the 8255's 24
//! digital I/O lines. Shared by the tests of hydrohil-comedi, hydrohil-rt and hydrohil-hil
//! (`#[path]`), so every test checks against the same description.
#![allow(dead_code)] // each test uses its part

use hydrohil_comedi::ffi::{ComediRange, UNIT_VOLT};
use hydrohil_comedi::plan::{BoardInfo, SubdeviceInfo};

pub fn bip(v: f64) -> ComediRange {
    ComediRange {
        min: -v,
        max: v,
        unit: UNIT_VOLT,
    }
}

pub fn uni(v: f64) -> ComediRange {
    ComediRange {
        min: 0.0,
        max: v,
        unit: UNIT_VOLT,
    }
}

/// A Lab-PC+ attached to `device` (e.g. `/dev/comedi1`).
pub fn lab_pc_plus(device: &str) -> BoardInfo {
    let ai: Vec<ComediRange> = [5.0, 4.0, 2.5, 1.0, 0.5, 0.25, 0.1, 0.05]
        .map(bip)
        .into_iter()
        .chain([10.0, 8.0, 5.0, 2.0, 1.0, 0.5, 0.2, 0.1].map(uni))
        .collect();
    BoardInfo {
        device: device.into(),
        driver: "ni_labpc".into(),
        board: "lab-pc+".into(),
        subdevices: vec![
            SubdeviceInfo {
                kind: 1,
                channels: 8,
                maxdata: 4095,
                ranges: ai,
            },
            SubdeviceInfo {
                kind: 2,
                channels: 2,
                maxdata: 4095,
                ranges: vec![bip(5.0), uni(10.0)],
            },
            SubdeviceInfo {
                kind: 5,
                channels: 24,
                maxdata: 1,
                ranges: vec![],
            },
        ],
    }
}
