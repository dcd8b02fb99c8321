//! Load test (loopback only, bounded in count and time): 50 WebSocket subscribers plus one
//! deliberately slow one while the loop runs at 2 kHz. Asserted on counts and relations, not
//! rates, so that it holds on a loaded machine: the loop's accounting stays exact (steps +
//! skipped = periods elapsed), the hub never makes the loop drop a stream row, the slow
//! subscriber's dropped-frame counter grows while every other subscriber keeps receiving
//! frames, and no client counts more frames than the server queued for it.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use common::*;
use serde_json::Value;

const SUBSCRIBERS: usize = 50;
/// Frames every fast subscriber must receive after the slow one is saturated.
const MORE_FRAMES: u64 = 25;
/// Bound of every wait \[s\] (generous: a loaded 2-core machine).
const WAIT: f64 = 120.0;

/// steps + skipped = periods elapsed, ±1 for a snapshot taken across a period.
fn accounting(st: &Value) {
    let (p, s, k) = (
        st["periods_elapsed"].as_u64().unwrap(),
        st["steps_done"].as_u64().unwrap(),
        st["periods_skipped"].as_u64().unwrap(),
    );
    assert!(
        p.abs_diff(s + k) <= 1,
        "steps {s} + skipped {k} = periods elapsed {p} (±1 for a read across a period)"
    );
}

/// A subscriber that never reads: a 4 KiB receive buffer, all signals at the full rate.
fn slow_subscriber(url: &str, token: &str) -> tungstenite::WebSocket<std::net::TcpStream> {
    use socket2::{Domain, Socket, Type};
    use tungstenite::client::IntoClientRequest;
    let addr: std::net::SocketAddr = url.trim_start_matches("http://").parse().unwrap();
    let s = Socket::new(Domain::IPV4, Type::STREAM, None).unwrap();
    s.set_recv_buffer_size(4096).unwrap();
    s.connect(&addr.into()).unwrap();
    let stream: std::net::TcpStream = s.into();
    let all = hydrohil_sim::COLUMNS[1..].join(",");
    let mut req = format!("ws://{addr}/api/stream?signals={all}&rate=200")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Authorization", format!("Bearer {token}").parse().unwrap());
    let (ws, _) = tungstenite::client(req, stream).unwrap();
    ws
}

fn subscriber(st: &Value, signals: u64) -> Vec<Value> {
    st["stream"]["subscribers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["signals"] == signals)
        .cloned()
        .collect()
}

#[test]
fn fifty_subscribers_and_a_slow_one() {
    let (s, c) = start_with(&["rt.priority=80"], None);
    c.lifecycle("start").unwrap();
    wait_for(WAIT, "the loop running past t = 0.2 s", || {
        (status(&c)["sim_time"].as_f64().unwrap() > 0.2).then_some(())
    });
    let periods_before = status(&c)["periods_elapsed"].as_u64().unwrap();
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
    let slow = slow_subscriber(c.url(), &token(&s));
    wait_for(WAIT, "all subscribers connected", || {
        (status(&c)["stream"]["subscribers"].as_array().unwrap().len() == SUBSCRIBERS + 1).then_some(())
    });
    // The slow one fills its queue and its frames are dropped, counted.
    wait_for(WAIT, "the slow subscriber's dropped counter > 10", || {
        let st = status(&c);
        accounting(&st);
        (subscriber(&st, 27)[0]["dropped"].as_u64().unwrap() > 10).then_some(())
    });
    // Meanwhile every other subscriber keeps receiving.
    let before: Vec<u64> = counts.iter().map(|n| n.load(Ordering::Relaxed)).collect();
    wait_for(WAIT, "every fast subscriber receiving more frames", || {
        counts
            .iter()
            .zip(&before)
            .all(|(n, b)| n.load(Ordering::Relaxed) >= b + MORE_FRAMES)
            .then_some(())
    });
    // No client counted more frames than the server queued for it (the clients' counts
    // are read first: the server's only grow).
    let received: u64 = counts.iter().map(|n| n.load(Ordering::Relaxed)).sum();
    let st = status(&c);
    accounting(&st);
    let fast = subscriber(&st, 12);
    assert_eq!(fast.len(), SUBSCRIBERS);
    let queued: u64 = fast.iter().map(|s| s["sent"].as_u64().unwrap()).sum();
    assert!(received <= queued, "received {received} ≤ queued {queued}");
    let slow_dropped = subscriber(&st, 27)[0]["dropped"].as_u64().unwrap();
    let dropped: Vec<u64> = fast.iter().map(|s| s["dropped"].as_u64().unwrap()).collect();
    eprintln!("slow subscriber dropped {slow_dropped}; fast subscribers dropped {dropped:?}");
    stop.store(true, Ordering::Relaxed);
    for t in threads {
        t.join().unwrap();
    }
    drop(slow);
    // The loop kept running, the hub never made it drop a stream row, and after a stop its
    // accounting is exact.
    c.lifecycle("stop").unwrap();
    let end = status(&c);
    let (p, s, k) = (
        end["periods_elapsed"].as_u64().unwrap(),
        end["steps_done"].as_u64().unwrap(),
        end["periods_skipped"].as_u64().unwrap(),
    );
    eprintln!(
        "periods {p} (steps {s}, skipped {k}), overruns {}, stream rows dropped {}",
        end["overruns"], end["stream"]["rows_dropped"]
    );
    assert!(p > periods_before);
    assert_eq!(s + k, p, "steps + skipped = periods elapsed, once stopped");
    assert_eq!(end["stream"]["rows_dropped"], 0);
    assert_eq!(end["plant_frozen"], false);
}
