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
        comedi: None,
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
            comedi: None,
        },
        ChannelSpec {
            signal: "u".into(),
            range: [0.0, 2.0],
            comedi: None,
        },
    ];
    assert!(matches!(
        resolve_channels(&dup, &["u"], conv, Direction::Input),
        Err(ChannelError::DuplicateInput { .. })
    ));
}

#[test]
fn converter_reports_its_resolution_and_range() {
    for bits in [1, 12, 24] {
        let c = Converter::new(bits, -5.0, 10.0).unwrap();
        assert_eq!(c.bits(), bits);
        assert_eq!(c.volts(), [-5.0, 10.0]);
        assert_eq!(c.code(10.0), (1u32 << bits) - 1);
    }
}

#[test]
fn channel_errors_name_the_direction() {
    assert_eq!(Direction::Output.to_string(), "output");
    assert_eq!(Direction::Input.to_string(), "input");
    let conv = Converter::new(12, -10.0, 10.0).unwrap();
    let spec = |s: &str| ChannelSpec {
        signal: s.into(),
        range: [0.0, 1.0],
        comedi: None,
    };
    let e = resolve_channels(&[spec("nope")], &["u"], conv, Direction::Input)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("input channel 0: unknown signal \"nope\"; valid input signals: u"),
        "{e}"
    );
    let e = resolve_channels(&[spec("x"), spec("y")], &["x"], conv, Direction::Output)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("output channel 1"), "{e}");
}

#[test]
fn channel_reports_its_range_and_lsb_in_signal_units() {
    let conv = Converter::new(12, -10.0, 10.0).unwrap();
    let c = AnalogChannel::new("p", 3, [2.0e6, 2.0e7], conv).unwrap();
    assert_eq!(c.range(), [2.0e6, 2.0e7]);
    assert_eq!(c.converter(), &conv);
    assert_eq!(c.lsb_signal(), 1.8e7 / 4095.0);
    // A falling map (hi < lo) has the same step size.
    let d = AnalogChannel::new("p", 3, [1.0, -3.0], conv).unwrap();
    assert_eq!(d.lsb_signal(), 4.0 / 4095.0);
}

#[test]
fn at_most_64_channels_each_way() {
    let conv = Converter::new(12, -10.0, 10.0).unwrap();
    let names: Vec<String> = (0..65).map(|i| format!("s{i}")).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let specs: Vec<ChannelSpec> = names
        .iter()
        .map(|n| ChannelSpec {
            signal: n.clone(),
            range: [0.0, 1.0],
            comedi: None,
        })
        .collect();
    assert_eq!(
        resolve_channels(&specs[..64], &refs, conv, Direction::Output)
            .unwrap()
            .len(),
        64
    );
    let e = resolve_channels(&specs, &refs, conv, Direction::Output).unwrap_err();
    assert!(
        matches!(
            e,
            ChannelError::TooMany {
                count: 65,
                max: 64,
                ..
            }
        ),
        "{e}"
    );
}
