//! Load test (loopback only, bounded in count and time): 50 WebSocket subscribers plus one
//! deliberately slow one while the loop runs at 2 kHz. The loop's accounting stays
//! consistent (steps + skipped = periods elapsed), its overruns do not grow beyond a
//! baseline run without subscribers (with a noise allowance: counts, not latency), the slow
//! subscriber's dropped-frame counter grows, and the others keep receiving.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use common::*;
use serde_json::Value;

const SUBSCRIBERS: usize = 50;
const SECONDS: f64 = 4.0;

#[derive(Debug, Clone, Copy)]
#[allow(dead_code)] // printed
struct Window {
    periods: u64,
    steps: u64,
    skipped: u64,
    overruns: u64,
    tet_mean_ns: u64,
    tet_max_ns: u64,
}

fn window(c: &hydrohil_host::Client, secs: f64) -> Window {
    let a = status(c);
    std::thread::sleep(Duration::from_secs_f64(secs));
    let b = status(c);
    let d = |k: &str| b[k].as_u64().unwrap() - a[k].as_u64().unwrap();
    // Whole-run accounting, at the end of the window.
    let (p, s, k) = (
        b["periods_elapsed"].as_u64().unwrap(),
        b["steps_done"].as_u64().unwrap(),
        b["periods_skipped"].as_u64().unwrap(),
    );
    assert!(
        p - (s + k) <= 1,
        "steps {s} + skipped {k} = periods elapsed {p} (±1 for a read across a period)"
    );
    Window {
        periods: d("periods_elapsed"),
        steps: d("steps_done"),
        skipped: d("periods_skipped"),
        overruns: d("overruns"),
        tet_mean_ns: b["tet_mean_ns"].as_u64().unwrap(),
        tet_max_ns: b["tet_max_ns"].as_u64().unwrap(),
    }
}

/// A subscriber that never reads: a 4 KiB receive buffer, all signals at the full rate.
fn slow_subscriber(url: &str) -> tungstenite::WebSocket<std::net::TcpStream> {
    use socket2::{Domain, Socket, Type};
    let addr: std::net::SocketAddr = url.trim_start_matches("http://").parse().unwrap();
    let s = Socket::new(Domain::IPV4, Type::STREAM, None).unwrap();
    s.set_recv_buffer_size(4096).unwrap();
    s.connect(&addr.into()).unwrap();
    let stream: std::net::TcpStream = s.into();
    let all = hydrohil_sim::COLUMNS[1..].join(",");
    let req = format!("ws://{addr}/api/stream?signals={all}&rate=200");
    let (ws, _) = tungstenite::client(req, stream).unwrap();
    ws
}

#[test]
fn fifty_subscribers_and_a_slow_one() {
    let (_s, c) = start_with(&["rt.priority=80"], None);
    c.lifecycle("start").unwrap();
    std::thread::sleep(Duration::from_millis(500)); // start-up transient
    let base = window(&c, SECONDS);
    // 50 subscribers of the dashboard's twelve signals at 50 rows/s, each counting frames.
    let stop = Arc::new(AtomicBool::new(false));
    let signals = "theta1_ref,theta1,xp_ref,xp,u1,u3,omega1,vp,p1a,p1b,p3a,p3b";
    let counts: Vec<Arc<AtomicU64>> = (0..SUBSCRIBERS).map(|_| Arc::new(AtomicU64::new(0))).collect();
    let threads: Vec<_> = counts
        .iter()
        .map(|n| {
            let (n, stop, c) = (Arc::clone(n), Arc::clone(&stop), c.clone());
            std::thread::spawn(move || {
                let _ = c.watch(signals, 50.0, |v: &Value| {
                    if v["type"] == "data" {
                        n.fetch_add(1, Ordering::Relaxed);
                    }
                    !stop.load(Ordering::Relaxed)
                });
            })
        })
        .collect();
    let slow = slow_subscriber(c.url());
    wait_for(10.0, "all subscribers connected", || {
        (status(&c)["stream"]["subscribers"].as_array().unwrap().len() == SUBSCRIBERS + 1).then_some(())
    });
    let t0 = Instant::now();
    let before: Vec<u64> = counts.iter().map(|n| n.load(Ordering::Relaxed)).collect();
    let loaded = window(&c, SECONDS);
    let elapsed = t0.elapsed().as_secs_f64();
    let after: Vec<u64> = counts.iter().map(|n| n.load(Ordering::Relaxed)).collect();
    let st = status(&c);
    let subs = st["stream"]["subscribers"].as_array().unwrap().clone();
    stop.store(true, Ordering::Relaxed);
    for t in threads {
        t.join().unwrap();
    }
    drop(slow);
    eprintln!("baseline (no subscribers): {base:?}");
    eprintln!("with {SUBSCRIBERS} + 1 slow subscribers: {loaded:?}");
    eprintln!(
        "stream rows dropped in the loop's ring: {}",
        st["stream"]["rows_dropped"]
    );
    // The loop's accounting is consistent and it kept running at 2 kHz.
    for w in [base, loaded] {
        assert!(
            w.steps + w.skipped >= w.periods.saturating_sub(2) && w.steps + w.skipped <= w.periods + 2,
            "{w:?}"
        );
        assert!(
            w.periods as f64 >= 0.9 * SECONDS * 2000.0,
            "periods elapsed in {SECONDS} s: {w:?}"
        );
    }
    // Overruns do not grow beyond the baseline's (noise allowance: 3× + 50 per 8000-period window).
    assert!(
        loaded.overruns <= 3 * base.overruns + 50,
        "overruns: baseline {} vs loaded {}",
        base.overruns,
        loaded.overruns
    );
    assert!(
        loaded.skipped <= 3 * base.skipped + 200,
        "skipped: baseline {} vs loaded {}",
        base.skipped,
        loaded.skipped
    );
    // The hub never made the loop drop stream rows.
    assert_eq!(st["stream"]["rows_dropped"], 0);
    // Everyone but the slow subscriber got about 50 frames per second (the hub ticks at 50 Hz).
    let expect = elapsed * 1000.0 / hydrohil_host::hub::TICK_MS as f64;
    for (i, (a, b)) in before.iter().zip(&after).enumerate() {
        let got = (b - a) as f64;
        assert!(
            got >= 0.6 * expect,
            "subscriber {i}: {got} frames in {elapsed:.1} s (expected ≈ {expect:.0})"
        );
    }
    // The slow one lost frames (counted), the fast ones none or few.
    let dropped: Vec<u64> = subs.iter().map(|s| s["dropped"].as_u64().unwrap()).collect();
    let slow_dropped = subs
        .iter()
        .find(|s| s["signals"] == 27)
        .map(|s| s["dropped"].as_u64().unwrap())
        .unwrap();
    eprintln!("dropped frames per subscriber: {dropped:?}");
    assert!(
        slow_dropped > 10,
        "the slow subscriber's dropped-frame counter grows: {slow_dropped}"
    );
    let fast_dropped: u64 = subs
        .iter()
        .filter(|s| s["signals"] == 12)
        .map(|s| s["dropped"].as_u64().unwrap())
        .sum();
    assert!(
        fast_dropped < SUBSCRIBERS as u64 * 5,
        "fast subscribers dropped {fast_dropped}"
    );
}
