use std::io::Write;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hydrohil_rt::Recorder;

/// A sink that blocks until the gate opens, then appends to a shared buffer.
struct Gated {
    gate: Option<mpsc::Receiver<()>>,
    out: Arc<Mutex<Vec<u8>>>,
}

impl Write for Gated {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        if let Some(g) = self.gate.take() {
            let _ = g.recv();
        }
        self.out.lock().unwrap().extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        if let Some(g) = self.gate.take() {
            let _ = g.recv();
        }
        Ok(())
    }
}

const SPECIAL: [f64; 8] = [
    0.1,
    -0.0,
    1e-300,
    f64::MAX,
    f64::MIN_POSITIVE,
    f64::NAN,
    f64::INFINITY,
    -1.0 / 3.0,
];

#[test]
fn full_ring_drops_and_counts_without_blocking_and_the_csv_is_complete() {
    let (open, gate) = mpsc::channel();
    let out = Arc::new(Mutex::new(Vec::new()));
    let sink = Gated {
        gate: Some(gate),
        out: out.clone(),
    };
    let mut rec = Recorder::spawn(sink, &["k", "a", "b"], 1, 10, 0.05).unwrap();
    let t = Instant::now();
    let mut accepted = 0;
    for k in 0..100 {
        if rec.push(&[k as f64, SPECIAL[k % 8], (k as f64).sqrt()]) {
            accepted += 1;
        }
    }
    let took = t.elapsed();
    assert!(took < Duration::from_millis(50), "pushing never blocks: {took:?}");
    assert_eq!(accepted, 10);
    assert_eq!(rec.dropped(), 90);
    assert_eq!(rec.pushed(), 10);
    open.send(()).unwrap();
    let rep = rec.finish().unwrap();
    assert_eq!(rep.rows_written, 10);
    assert_eq!(rep.rows_dropped, 90);

    let text = String::from_utf8(out.lock().unwrap().clone()).unwrap();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    assert_eq!(rd.headers().unwrap().iter().collect::<Vec<_>>(), ["k", "a", "b"]);
    let rows: Vec<Vec<f64>> = rd
        .records()
        .map(|r| r.unwrap().iter().map(|f| f.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 10);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k as f64);
        let want = SPECIAL[k % 8];
        if want.is_nan() {
            assert!(row[1].is_nan());
        } else {
            assert_eq!(row[1].to_bits(), want.to_bits(), "exact round trip of {want}");
        }
        assert_eq!(row[2], (k as f64).sqrt());
    }
    assert!(text.contains("NaN"));
}

#[test]
fn decimation_and_short_rows() {
    let out = Arc::new(Mutex::new(Vec::new()));
    let sink = Gated {
        gate: None,
        out: out.clone(),
    };
    let mut rec = Recorder::spawn(sink, &["a", "b"], 3, 100, 0.5).unwrap();
    let mut pushed = 0;
    for k in 0..9 {
        if rec.tick() {
            rec.push(&[k as f64]);
            pushed += 1;
        }
    }
    assert_eq!(pushed, 3);
    rec.finish().unwrap();
    let text = String::from_utf8(out.lock().unwrap().clone()).unwrap();
    assert_eq!(text, "a,b\n0.0,NaN\n3.0,NaN\n6.0,NaN\n");
}

#[test]
fn bad_recorder_settings_are_rejected() {
    let sink = || Gated {
        gate: None,
        out: Arc::new(Mutex::new(Vec::new())),
    };
    assert!(
        Recorder::spawn(sink(), &["a"], 0, 10, 0.5)
            .unwrap_err()
            .to_string()
            .contains("decimation = 0")
    );
    assert!(Recorder::spawn(sink(), &[], 1, 10, 0.5).is_err());
    assert!(Recorder::spawn(sink(), &["a"], 1, 0, 0.5).is_err());
}
