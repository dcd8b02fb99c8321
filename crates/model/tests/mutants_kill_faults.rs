//! The fault model's small contracts, each at its edges, written against mutants of
//! `fault.rs` that no other model test pinned (see docs/mutants.md): the allowed value of
//! each fault kind (its `value_rule`), the activation window, the default sensor ranges,
//! the sensor index and the command link's longest delay.

use hydrohil_model::fault::{CommandLink, MAX_DELAY, SENSOR_SIGNALS, default_sensor_range, sensor};
use hydrohil_model::{FaultKind, FaultSpec, FaultTarget, Outputs, PlantParams};

/// The next double above and below `v`.
fn up(v: f64) -> f64 {
    v + v.abs().max(f64::MIN_POSITIVE) * f64::EPSILON
}
fn down(v: f64) -> f64 {
    v - v.abs().max(f64::MIN_POSITIVE) * f64::EPSILON
}

#[test]
fn each_fault_value_is_allowed_exactly_as_its_rule_says() {
    use FaultKind::*;
    // (kind, allowed, refused): the edges of each rule in `value_rule`
    let cases: [(FaultKind, &[f64], &[f64]); 16] = [
        (SensorStuck, &[-1e300, 0.0, 1e300], &[]),
        (SensorOffset, &[-1e300, 0.0, 1e300], &[]),
        (SensorGain, &[-1e300, 0.0, 1e300], &[]),
        (SensorDrift, &[-1e300, 0.0, 1e300], &[]),
        (LoadStep, &[-1e300, 0.0, 1e300], &[]),
        (SensorNoise, &[0.0, 1e300], &[down(0.0), -1.0]),
        (ValveLeak, &[0.0, 1e300], &[down(0.0), -1.0]),
        (InternalLeak, &[0.0, 1e300], &[down(0.0), -1.0]),
        (ExternalLeak, &[0.0, 1e300], &[down(0.0), -1.0]),
        (
            SensorDelay,
            &[up(0.0), 1e-3, MAX_DELAY],
            &[0.0, -1.0, up(MAX_DELAY)],
        ),
        (LinkDelay, &[0.0, 1e-3, MAX_DELAY], &[down(0.0), up(MAX_DELAY)]),
        (SupplyPressure, &[0.0, 140e5, 1e9], &[down(0.0), up(1e9)]),
        (ValveStuck, &[-1.0, 0.0, 1.0], &[down(-1.0), up(1.0)]),
        (BulkModulus, &[up(0.0), 1.0, 1e300], &[0.0, -1.0]),
        (FrameLoss, &[0.0, 0.5, 1.0], &[down(0.0), up(1.0)]),
        (SensorDropout, &[], &[0.0, 1.0, -1.0]),
    ];
    assert_eq!(cases.len(), FaultKind::ALL.len());
    for (kind, allowed, refused) in cases {
        for &v in allowed {
            assert!(
                kind.value_ok(v),
                "{}: {v:e} is allowed ({})",
                kind.name(),
                kind.value_rule()
            );
        }
        for &v in refused
            .iter()
            .chain(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY])
        {
            assert!(
                !kind.value_ok(v),
                "{}: {v:e} is refused ({})",
                kind.name(),
                kind.value_rule()
            );
        }
    }
}

#[test]
fn a_fault_is_active_from_its_start_to_before_its_end_to_a_millionth_of_the_step() {
    let h = 1e-3;
    let f = FaultSpec::new(FaultKind::LoadStep, FaultTarget::Axis(0), 0.5, Some(1.0)).until(0.7);
    assert!(!f.active_at(0.5 - 2e-6 * h, h), "before the start");
    assert!(
        f.active_at(0.5 - 0.5e-6 * h, h),
        "a rounding error below the start"
    );
    assert!(f.active_at(0.5, h) && f.active_at(0.6, h));
    assert!(f.active_at(0.7 - 2e-6 * h, h), "just before the end");
    assert!(
        !f.active_at(0.7 - 0.5e-6 * h, h),
        "a rounding error below the end is the end"
    );
    assert!(!f.active_at(0.7, h) && !f.active_at(0.8, h));
    let forever = FaultSpec::new(FaultKind::LoadStep, FaultTarget::Axis(0), 0.0, Some(1.0));
    assert!(forever.active_at(1e9, h));
}

#[test]
fn default_sensor_ranges_are_the_documented_ones() {
    let mut p = PlantParams::default();
    p.vane1.stroke = 4.0;
    p.vane2.stroke = 3.0;
    p.cylinder.stroke = 0.3;
    let expect = |name: &str| -> [f64; 2] {
        match name {
            "theta1" => [0.0, 4.0],
            "theta2" => [0.0, 3.0],
            "xp" => [0.0, 0.3],
            "omega1" | "omega2" => [-5.0, 5.0],
            "vp" => [-0.25, 0.25],
            "alpha1" | "alpha2" => [-100.0, 100.0],
            "ap" => [-10.0, 10.0],
            _ => {
                assert!(name.starts_with('p'), "{name}");
                [0.0, 200e5]
            }
        }
    };
    for (i, name) in SENSOR_SIGNALS.iter().enumerate() {
        assert_eq!(default_sensor_range(&p, i), expect(name), "{name}");
    }
}

#[test]
fn sensor_i_reads_the_signal_named_i() {
    let o = Outputs {
        pos: [1.0, 2.0, 3.0],
        vel: [4.0, 5.0, 6.0],
        acc: [7.0, 8.0, 9.0],
        pa: [10.0, 11.0, 12.0],
        pb: [13.0, 14.0, 15.0],
        ..Outputs::default()
    };
    let expect = [
        1.0, 4.0, 7.0, 10.0, 13.0, 2.0, 5.0, 8.0, 11.0, 14.0, 3.0, 6.0, 9.0, 12.0, 15.0,
    ];
    for (i, name) in SENSOR_SIGNALS.iter().enumerate() {
        assert_eq!(sensor(&o, i), expect[i], "{name}");
    }
}

#[test]
fn a_command_link_delays_by_at_most_its_whole_periods_up_to_ten_seconds() {
    let h = 1e-3;
    assert!((CommandLink::new(h, 0.05, [0.0; 3]).max_delay() - 0.05).abs() < 1e-12);
    assert!(
        (CommandLink::new(h, 0.0504, [0.0; 3]).max_delay() - 0.05).abs() < 1e-12,
        "rounded to periods"
    );
    assert_eq!(CommandLink::new(h, 0.0, [0.0; 3]).max_delay(), 0.0);
    assert_eq!(CommandLink::new(h, -1.0, [0.0; 3]).max_delay(), 0.0);
    assert!((CommandLink::new(h, 60.0, [0.0; 3]).max_delay() - MAX_DELAY).abs() < 1e-9);
}

#[test]
fn every_fault_kind_is_found_by_its_name_and_no_other_name_is() {
    for kind in FaultKind::ALL {
        assert_eq!(FaultKind::from_name(kind.name()), Some(kind), "{}", kind.name());
    }
    for name in ["", "sensor", "Sensor_stuck", "valve_stuck ", "leak"] {
        assert_eq!(FaultKind::from_name(name), None, "{name:?}");
    }
}

#[test]
fn each_fault_kind_says_whether_it_takes_a_value_and_what_it_may_be() {
    use hydrohil_model::fault::ValueUse;
    for kind in FaultKind::ALL {
        let expect = match kind {
            FaultKind::SensorStuck | FaultKind::ValveStuck => ValueUse::Optional,
            FaultKind::SensorDropout => ValueUse::None,
            _ => ValueUse::Required,
        };
        assert_eq!(kind.value_use(), expect, "{}", kind.name());
    }
    // every rule is its own sentence and names its bounds
    let rules: Vec<&str> = FaultKind::ALL.iter().map(|k| k.value_rule()).collect();
    for (i, r) in rules.iter().enumerate() {
        assert!(r.len() > 10 && !rules[..i].contains(r), "{r:?}");
    }
    assert!(FaultKind::ValveStuck.value_rule().contains("[-1, 1]"));
    assert!(FaultKind::SensorDelay.value_rule().contains("(0, 10]"));
    assert!(FaultKind::FrameLoss.value_rule().contains("[0, 1]"));
}
