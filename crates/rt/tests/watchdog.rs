use hydrohil_rt::Watchdog;

const MS: u64 = 1_000_000;

#[test]
fn trips_after_timeout_and_recovers_when_frames_resume() {
    let mut w = Watchdog::new(Some(50 * MS), 0);
    // Frames every period (1 ms) for 100 ms; the last at t = 99 ms.
    for k in 0..100 {
        assert!(!w.update(k * MS, true));
    }
    // Silent from 100 ms on: held while elapsed < 50 ms, tripped from 99 + 50 = 149 ms.
    let mut tripped_at = None;
    for k in 100..300 {
        if w.update(k * MS, false) && tripped_at.is_none() {
            tripped_at = Some(k);
        }
    }
    assert_eq!(tripped_at, Some(149));
    assert!(w.is_tripped());
    assert_eq!(w.trips(), 1, "one trip per outage, however long");
    // Frames resume: control returns at once.
    assert!(!w.update(300 * MS, true));
    assert!(!w.is_tripped());
    assert_eq!(w.recoveries(), 1);
    // A second outage counts a second trip.
    assert!(w.update(400 * MS, false));
    assert_eq!(w.trips(), 2);
    assert_eq!(w.recoveries(), 1);
}

/// The boundary convention: tripped exactly when `now − last valid ≥ timeout`.
#[test]
fn trips_exactly_at_the_timeout_not_a_nanosecond_before() {
    for start in [0, 7, 1_000 * MS] {
        let mut w = Watchdog::new(Some(50 * MS), start);
        assert!(
            !w.update(start + 50 * MS - 1, false),
            "1 ns before the timeout: held"
        );
        assert!(!w.is_tripped());
        assert_eq!(w.trips(), 0);
        assert!(w.update(start + 50 * MS, false), "at the timeout: tripped");
        assert_eq!(w.trips(), 1);
    }
    // Fed at 10 ms: the timer restarts from there.
    let mut w = Watchdog::new(Some(50 * MS), 0);
    assert!(!w.update(10 * MS, true));
    assert!(!w.update(60 * MS - 1, false));
    assert!(w.update(60 * MS, false));
    // Re-arming moves the start without clearing the counters.
    w.rearm(100 * MS);
    assert!(!w.update(100 * MS, true));
    assert_eq!(w.recoveries(), 1);
    w.rearm(200 * MS);
    assert!(!w.update(250 * MS - 1, false));
    assert!(w.update(250 * MS, false));
    assert_eq!(w.trips(), 2);
}

#[test]
fn trips_if_no_frame_ever_arrives_and_disabled_never_trips() {
    let mut w = Watchdog::new(Some(10 * MS), 0);
    assert!(!w.update(5 * MS, false));
    assert!(w.update(20 * MS, false));
    assert_eq!(w.timeout_ns(), Some(10 * MS));
    let mut off = Watchdog::new(None, 0);
    assert!(!off.update(u64::MAX, false));
    assert_eq!(off.trips(), 0);
    assert_eq!(off.timeout_ns(), None);
}

/// Time going backwards (a clock that is not monotonic) does not trip it.
#[test]
fn an_earlier_time_does_not_trip() {
    let mut w = Watchdog::new(Some(10 * MS), 100 * MS);
    assert!(!w.update(0, false));
    assert!(!w.is_tripped());
}

/// `recoveries` counts returns of control after a trip, one per outage: none before the
/// first trip (frames on a healthy link are not recoveries), then exactly one per trip.
#[test]
fn recoveries_count_one_per_outage_and_none_on_a_healthy_link() {
    let mut w = Watchdog::new(Some(10 * MS), 0);
    for k in 0..5 {
        assert!(!w.update(k * MS, true));
    }
    assert_eq!((w.trips(), w.recoveries()), (0, 0), "frames on a healthy link");
    for outage in 1..=3u64 {
        let t0 = outage * 100 * MS;
        assert!(w.update(t0, false), "outage {outage} trips");
        assert!(w.update(t0 + MS, false), "and stays tripped");
        assert!(!w.update(t0 + 2 * MS, true), "a frame returns control");
        assert!(
            !w.update(t0 + 3 * MS, true),
            "the next frame is not another recovery"
        );
        assert_eq!((w.trips(), w.recoveries()), (outage, outage));
    }
}
