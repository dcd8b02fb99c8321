//! Against libcomedi itself (feature `comedi`): the conversion raw ↔ volts is Comedi's own
//! (`comedi_to_phys`/`comedi_from_phys`, which need no device given a range and maxdata),
//! a missing device is a clear error, and — only where /dev/comedi* exists — probing and
//! one exchange on the real board.
#![cfg(feature = "comedi")]

use hydrohil_comedi::device::{ComediDaq, Device, from_phys, to_phys};
use hydrohil_comedi::ffi::{ComediRange, UNIT_VOLT};

#[test]
fn conversion_is_comedis_linear_map_over_every_12_bit_code() {
    for r in [
        ComediRange {
            min: -5.0,
            max: 5.0,
            unit: UNIT_VOLT,
        },
        ComediRange {
            min: 0.0,
            max: 10.0,
            unit: UNIT_VOLT,
        },
        ComediRange {
            min: -10.0,
            max: 10.0,
            unit: UNIT_VOLT,
        },
    ] {
        let lsb = (r.max - r.min) / 4095.0;
        for code in 0..=4095u32 {
            let v = to_phys(code, &r, 4095);
            let want = r.min + f64::from(code) * lsb;
            assert!(
                (v - want).abs() <= 1e-12 * r.max.abs().max(1.0),
                "{code}: {v} vs {want}"
            );
            // Round trip: every code's value converts back to the code.
            assert_eq!(from_phys(v, &r, 4095), code, "{r:?} code {code}");
            // A value a third of an LSB off still gives the nearest code.
            assert_eq!(from_phys(v + lsb / 3.0, &r, 4095), code);
        }
        // Out-of-range values give the end codes, and the end codes are finite (not NaN).
        assert_eq!(from_phys(r.max + 1.0, &r, 4095), 4095);
        assert_eq!(from_phys(r.min - 1.0, &r, 4095), 0);
        assert!(to_phys(0, &r, 4095).is_finite() && to_phys(4095, &r, 4095).is_finite());
    }
}

#[test]
fn a_missing_device_is_a_clear_error() {
    let e = Device::open("/dev/comedi_hydrohil_none")
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("/dev/comedi_hydrohil_none") && e.contains("docs/hardware.md"),
        "{e}"
    );
    let e = ComediDaq::open("/dev/comedi_hydrohil_none")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("cannot open Comedi device"), "{e}");
}

fn device() -> Option<String> {
    let d = (0..4)
        .map(|i| format!("/dev/comedi{i}"))
        .find(|p| std::path::Path::new(p).exists());
    if d.is_none() {
        println!("SKIPPED: no /dev/comedi* device on this machine (the hardware tests need one)");
    }
    d
}

#[test]
fn probe_a_real_device_where_there_is_one() {
    let Some(d) = device() else { return };
    let dev = Device::open(&d).unwrap();
    let info = dev.info();
    println!("{info}");
    assert!(!info.driver.is_empty() && !info.subdevices.is_empty());
}

/// The Rust conversion that in-memory devices (and hydrohil-rt's tests) use is the
/// library's own, code for code: every 12-bit code and a sweep of values over three ranges
/// and a 16-bit converter, including values beyond the range.
#[test]
fn the_rust_linear_conversion_is_comedilibs() {
    use hydrohil_comedi::daq::{linear_from_phys, linear_to_phys};
    let ranges = [(-5.0, 5.0), (0.0, 10.0), (-10.0, 10.0), (-0.2, 0.2)].map(|(min, max)| ComediRange {
        min,
        max,
        unit: UNIT_VOLT,
    });
    for r in &ranges {
        for maxdata in [4095u32, 65535] {
            for code in (0..=maxdata).step_by(if maxdata == 4095 { 1 } else { 7 }) {
                assert_eq!(
                    linear_to_phys(code, r, maxdata),
                    to_phys(code, r, maxdata),
                    "{r:?} {code}"
                );
            }
            let span = r.max - r.min;
            for k in -2000..=12000 {
                let v = r.min + span * f64::from(k) / 10000.0 + 1e-7 * f64::from(k % 7);
                assert_eq!(
                    linear_from_phys(v, r, maxdata),
                    from_phys(v, r, maxdata),
                    "{r:?} maxdata {maxdata} value {v}"
                );
            }
        }
    }
}
