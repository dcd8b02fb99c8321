use hydrohil_rt::{AnalogChannel, ChannelError, ChannelSpec, Converter, Direction, resolve_channels};

fn ch(range: [f64; 2]) -> AnalogChannel {
    AnalogChannel::new("theta1", 0, range, Converter::new(12, -10.0, 10.0).unwrap()).unwrap()
}

#[test]
fn twelve_bit_step_is_documented_value() {
    let c = Converter::new(12, -10.0, 10.0).unwrap();
    assert!((c.lsb() - 20.0 / 4095.0).abs() < 1e-15);
    assert_eq!(c.code(-10.0), 0);
    assert_eq!(c.code(10.0), 4095);
    assert_eq!(c.code(0.0), 2048); // 2047.5 rounds up
    assert_eq!(c.quantise(10.0), 10.0);
    assert_eq!(c.quantise(-10.0), -10.0);
}

#[test]
fn round_trip_error_is_at_most_half_an_lsb_in_signal_units() {
    let c = ch([0.0, 4.71]);
    let half = c.lsb_signal() / 2.0;
    assert!((c.lsb_signal() - 4.71 / 4095.0).abs() < 1e-15);
    let mut worst: f64 = 0.0;
    for i in 0..=100_000 {
        let x = 4.71 * i as f64 / 100_000.0;
        let back = c.to_value(c.to_volts(x));
        let err = (back - x).abs();
        worst = worst.max(err);
        assert!(
            err <= half * (1.0 + 1e-6),
            "x = {x}: error {err} > half LSB {half}"
        );
    }
    // Quantisation really happens (the error reaches close to half an LSB).
    assert!(worst > 0.9 * half, "worst {worst}");
}

#[test]
fn values_are_clamped_at_the_range_ends() {
    let c = ch([-1.0, 1.0]);
    assert_eq!(c.to_volts(5.0), 10.0);
    assert_eq!(c.to_volts(-5.0), -10.0);
    assert_eq!(c.to_volts(f64::INFINITY), 10.0);
    assert_eq!(c.to_volts(f64::NEG_INFINITY), -10.0);
    assert!(c.to_volts(f64::NAN).abs() < 0.01);
    assert_eq!(c.to_value(25.0), 1.0);
    assert_eq!(c.to_value(-25.0), -1.0);
}

#[test]
fn inverted_range_flips_polarity() {
    let c = ch([1.0, -1.0]);
    assert_eq!(c.to_volts(1.0), -10.0);
    assert_eq!(c.to_volts(-1.0), 10.0);
}

#[test]
fn unknown_signal_names_it_and_lists_valid_names() {
    let conv = Converter::new(12, -10.0, 10.0).unwrap();
    let specs = [ChannelSpec {
        signal: "theta9".into(),
        range: [0.0, 1.0],
    }];
    let err = resolve_channels(&specs, &["theta1", "omega1"], conv, Direction::Output).unwrap_err();
    assert!(matches!(err, ChannelError::UnknownSignal { .. }));
    let msg = err.to_string();
    assert!(msg.contains("\"theta9\""), "{msg}");
    assert!(msg.contains("theta1, omega1"), "{msg}");
}

#[test]
fn bad_values_are_rejected_with_the_value_in_the_message() {
    assert!(
        Converter::new(0, -10.0, 10.0)
            .unwrap_err()
            .to_string()
            .contains("bits = 0")
    );
    assert!(Converter::new(12, 10.0, -10.0).is_err());
    let conv = Converter::new(12, -10.0, 10.0).unwrap();
    let e = AnalogChannel::new("x", 0, [1.0, 1.0], conv).unwrap_err();
    assert!(e.to_string().contains("[1, 1]"), "{e}");
    let dup = [
        ChannelSpec {
            signal: "u".into(),
            range: [0.0, 1.0],
        },
        ChannelSpec {
            signal: "u".into(),
            range: [0.0, 2.0],
        },
    ];
    assert!(matches!(
        resolve_channels(&dup, &["u"], conv, Direction::Input),
        Err(ChannelError::DuplicateInput { .. })
    ));
}
