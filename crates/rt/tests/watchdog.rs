use hydrohil_rt::Watchdog;

#[test]
fn trips_after_timeout_and_recovers_when_frames_resume() {
    let mut w = Watchdog::new(Some(0.05), 0.0);
    let dt = 0.001;
    // Frames every period for 100 ms.
    for k in 0..100 {
        assert!(!w.update(k as f64 * dt, true));
    }
    // Frames stop after t = 0.099; still fine until 0.149, tripped after.
    let mut tripped_at = None;
    for k in 100..300 {
        let t = k as f64 * dt;
        if w.update(t, false) && tripped_at.is_none() {
            tripped_at = Some(t);
        }
    }
    let t = tripped_at.expect("tripped");
    assert!((t - 0.150).abs() < 1.5 * dt, "tripped at {t}");
    assert!(w.is_tripped());
    assert_eq!(w.trips(), 1);
    // Frames resume: control returns at once.
    assert!(!w.update(0.300, true));
    assert!(!w.is_tripped());
    assert_eq!(w.recoveries(), 1);
    // A second outage counts a second trip.
    assert!(w.update(0.400, false));
    assert_eq!(w.trips(), 2);
}

#[test]
fn trips_if_no_frame_ever_arrives_and_disabled_never_trips() {
    let mut w = Watchdog::new(Some(0.01), 0.0);
    assert!(!w.update(0.005, false));
    assert!(w.update(0.02, false));
    let mut off = Watchdog::new(None, 0.0);
    assert!(!off.update(1e9, false));
    assert_eq!(off.trips(), 0);
}
