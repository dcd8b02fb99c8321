//! The PD controller and the reference trajectories through their public API: reset,
//! the exact discrete law, every refusal of `Reference::new` and its boundaries, and the
//! reference at segment starts and ends.

use hydrohil_control::{Pd, PdGains, Profile, Reference, Segment};

fn gains(kp: f64, kd: f64, filter: f64, limit: f64) -> PdGains {
    PdGains {
        kp,
        kd,
        filter,
        limit,
    }
}

#[test]
fn pd_follows_its_discrete_law_sample_by_sample() {
    // u_k = sat(Kp·e_k + D_k), D_k = (Tf·D_{k−1} + Kd·(e_k − e_{k−1}))/(Tf + h), e_{−1} = e_0
    let (kp, kd, tf, h, lim) = (2.0, 0.01, 4e-3, 1e-3, 5.0);
    let mut pd = Pd::new(gains(kp, kd, tf, lim), h);
    let errors = [0.7, 0.9, 0.4, -0.2, -0.25, 0.0];
    let (mut d, mut prev) = (0.0, errors[0]);
    for (k, &e) in errors.iter().enumerate() {
        d = (tf * d + kd * (e - prev)) / (tf + h);
        prev = e;
        let expect: f64 = kp * e + d;
        // reference 1 + e, measured 1: only the difference counts
        let u = pd.update(1.0 + e, 1.0);
        assert!((u - expect).abs() < 1e-12, "sample {k}: {u} vs {expect}");
    }
    assert_eq!(pd.gains, gains(kp, kd, tf, lim));
}

#[test]
fn pd_saturates_at_plus_and_minus_its_limit() {
    let mut pd = Pd::new(gains(10.0, 0.0, 0.0, 0.6), 1e-3);
    assert_eq!(pd.update(1.0, 0.0), 0.6);
    assert_eq!(pd.update(-1.0, 0.0), -0.6);
    assert!((pd.update(0.05, 0.0) - 0.5).abs() < 1e-15);
}

#[test]
fn pd_reset_forgets_the_derivative_history() {
    let g = gains(0.0, 1.0, 2e-3, 100.0);
    let mut pd = Pd::new(g, 1e-3);
    pd.update(0.0, 0.0);
    let kicked = pd.update(1.0, 0.0);
    assert!(kicked > 0.0);
    pd.reset();
    // after a reset the next sample is a first sample again: no kick, and no memory of D
    assert_eq!(pd.update(5.0, 0.0), 0.0);
    assert_eq!(pd, {
        let mut fresh = Pd::new(g, 1e-3);
        fresh.update(5.0, 0.0);
        fresh
    });
}

fn seg(target: f64, start: f64, duration: f64, profile: Profile) -> Segment {
    Segment {
        target,
        start,
        duration,
        profile,
    }
}

#[test]
fn every_bad_field_is_refused_by_name_and_boundaries_are_allowed() {
    let q = Profile::Quintic;
    let refused = |segs: Vec<Segment>| Reference::new(0.0, segs).unwrap_err();
    let e = refused(vec![seg(f64::NAN, 0.0, 1.0, q)]);
    assert_eq!((e.segment, e.field), (0, "target"));
    assert_eq!(e.to_string(), "segments[0].target = NaN: must be a finite number");
    let e = refused(vec![seg(1.0, -0.1, 1.0, q)]);
    assert_eq!(
        e.to_string(),
        "segments[0].start = -0.1: must be a finite time ≥ 0 s"
    );
    assert_eq!(refused(vec![seg(1.0, f64::INFINITY, 1.0, q)]).field, "start");
    assert_eq!(refused(vec![seg(1.0, 0.0, f64::NAN, q)]).field, "duration");
    assert_eq!(refused(vec![seg(1.0, 0.0, -1.0, q)]).field, "duration");
    assert_eq!(refused(vec![seg(1.0, 0.0, f64::INFINITY, q)]).field, "duration");
    let e = refused(vec![seg(1.0, 0.0, 1.0, q), seg(2.0, 0.5, 1.0, q)]);
    assert_eq!((e.segment, e.field, e.value), (1, "start", 0.5));
    assert!(e.allowed.contains("previous segment (1 s)"), "{e}");
    for a in [0.0, -0.1, 0.5000001, f64::NAN] {
        let e = refused(vec![seg(1.0, 0.0, 1.0, Profile::Trapezoid { accel_fraction: a })]);
        assert_eq!(e.field, "accel_fraction", "{a}");
    }
    // allowed: start 0, a segment starting exactly when the previous one ends, a = 0.5
    let r = Reference::new(
        0.0,
        vec![
            seg(1.0, 0.0, 1.0, q),
            seg(2.0, 1.0, 1.0, Profile::Trapezoid { accel_fraction: 0.5 }),
        ],
    )
    .unwrap();
    assert_eq!(r.initial(), 0.0);
    assert_eq!(r.segments().len(), 2);
    assert_eq!(r.segments()[1].target, 2.0);
}

#[test]
fn the_reference_is_continuous_across_segment_starts_and_lands_exactly_on_targets() {
    // targets whose differences round (0.1 → 0.3): the end of a move is the target exactly
    for profile in [Profile::Quintic, Profile::Trapezoid { accel_fraction: 0.3 }] {
        let r = Reference::new(
            0.1,
            vec![seg(0.3, 1.0, 0.5, profile), seg(-0.7, 2.0, 0.25, profile)],
        )
        .unwrap();
        assert_eq!(r.at(0.0), (0.1, 0.0));
        assert_eq!(r.at(1.0), (0.1, 0.0));
        assert_eq!(r.at(1.5), (0.3, 0.0));
        assert_eq!(r.at(2.0).0, 0.3);
        assert_eq!(r.at(2.25), (-0.7, 0.0));
        assert_eq!(r.at(10.0), (-0.7, 0.0));
        // halfway through a symmetric profile: halfway there, moving at the peak speed
        let (p, v) = r.at(1.25);
        assert!((p - 0.2).abs() < 1e-15, "{p}");
        let peak = match profile {
            Profile::Quintic => 1.875,
            Profile::Trapezoid { accel_fraction } => 1.0 / (1.0 - accel_fraction),
        };
        assert!((v - 0.2 / 0.5 * peak).abs() < 1e-12, "{v}");
        // velocity is the derivative of position
        let e = 1e-6;
        for t in [1.05, 1.2, 1.4, 2.1] {
            let num = (r.at(t + e).0 - r.at(t - e).0) / (2.0 * e);
            assert!((num - r.at(t).1).abs() < 1e-6, "t = {t}: {num} vs {}", r.at(t).1);
        }
    }
    let r = Reference::hold(0.42);
    assert_eq!((r.initial(), r.segments().len()), (0.42, 0));
    assert_eq!(r.at(0.0), (0.42, 0.0));
    assert_eq!(r.at(1e6), (0.42, 0.0));
}

#[test]
fn trapezoid_accelerates_uniformly_cruises_and_decelerates_uniformly() {
    let a = 0.2;
    let p = Profile::Trapezoid { accel_fraction: a };
    let v = 1.0 / (1.0 - a);
    let acc = v / a;
    for t in [0.0, 0.05, 0.1, 0.19] {
        let (s, ds) = p.shape(t);
        assert!(
            (s - 0.5 * acc * t * t).abs() < 1e-15 && (ds - acc * t).abs() < 1e-12,
            "{t}"
        );
    }
    for t in [0.2, 0.5, 0.8] {
        assert!((p.shape(t).1 - v).abs() < 1e-12, "{t}");
    }
    for t in [0.81, 0.9, 1.0] {
        let r = 1.0 - t;
        let (s, ds) = p.shape(t);
        assert!(
            (s - (1.0 - 0.5 * acc * r * r)).abs() < 1e-12 && (ds - acc * r).abs() < 1e-12,
            "{t}"
        );
    }
    // outside [0, 1] the shape is held at its ends
    assert_eq!(p.shape(-1.0), (0.0, 0.0));
    assert_eq!(p.shape(2.0), p.shape(1.0));
    assert_eq!(Profile::Quintic.shape(2.0), (1.0, 0.0));
}

#[test]
fn gains_read_from_a_file_default_to_a_1_ms_filter_and_full_stroke() {
    use serde::Deserialize;
    use serde::de::value::{Error, MapDeserializer};
    let read = |fields: Vec<(&'static str, f64)>| {
        PdGains::deserialize(MapDeserializer::<_, Error>::new(fields.into_iter()))
    };
    let g = read(vec![("kp", 3.0), ("kd", 0.1)]).unwrap();
    assert_eq!(g, gains(3.0, 0.1, 1e-3, 1.0));
    let g = read(vec![("kp", 3.0), ("kd", 0.1), ("filter", 0.0), ("limit", 0.5)]).unwrap();
    assert_eq!(g, gains(3.0, 0.1, 0.0, 0.5));
    // unknown keys are errors
    assert!(read(vec![("kp", 3.0), ("kd", 0.1), ("gain", 1.0)]).is_err());
}
