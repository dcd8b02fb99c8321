//! The streaming hub: a non-real-time thread pops the loop's stream rows (see
//! [`hydrohil_rt::StreamReader`]) every few milliseconds, writes them to the recording
//! CSV if one is active, and fans them out to the WebSocket subscribers. Each subscriber
//! has its own bounded queue: when it is full the frame is dropped and counted for that
//! subscriber only, so a slow subscriber slows nobody else (and never the loop, which only
//! sees its own ring).

use std::fs::File;
use std::io::BufWriter;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use hydrohil_rt::StreamReader;
use serde::Serialize;
use tokio::sync::mpsc;

/// Frames a subscriber may have queued before new ones are dropped.
pub const SUBSCRIBER_QUEUE: usize = 16;
/// The hub's tick \[ms\].
pub const TICK_MS: u64 = 20;

/// Frame encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `{"type":"data","seq":n,"dropped":d,"rows":[[t, v1, …], …]}` (NaN as null).
    Json,
    /// Binary: `u64 seq, u64 dropped, u32 rows, u32 width` then `rows × width` f64, all
    /// little-endian; the first value of a row is t.
    Compact,
}

/// A frame for a subscriber's socket.
#[derive(Debug, Clone)]
pub enum Frame {
    /// Text frame.
    Text(String),
    /// Binary frame.
    Binary(Vec<u8>),
}

/// Per-subscriber counters, shared with its socket task and the status.
#[derive(Debug, Default)]
pub struct SubCounters {
    /// Frames queued.
    pub sent: AtomicU64,
    /// Frames dropped (queue full).
    pub dropped: AtomicU64,
    /// The socket is gone.
    pub closed: AtomicBool,
}

struct Sub {
    id: u64,
    cols: Vec<usize>,
    every: u32,
    phase: u32,
    format: Format,
    pending: Vec<f64>,
    rows: u32,
    seq: u64,
    tx: mpsc::Sender<Frame>,
    counters: Arc<SubCounters>,
}

struct Recording {
    name: String,
    out: csv::Writer<BufWriter<File>>,
    rows: u64,
    started: Instant,
}

/// Subscriber figures for the status.
#[derive(Debug, Clone, Serialize)]
pub struct SubInfo {
    /// Id.
    pub id: u64,
    /// Signals.
    pub signals: usize,
    /// Frames queued.
    pub sent: u64,
    /// Frames dropped.
    pub dropped: u64,
}

/// Recording figures.
#[derive(Debug, Clone, Serialize)]
pub struct RecordInfo {
    /// Active.
    pub active: bool,
    /// The file's name in the recordings directory (the active one, else the last one).
    pub name: Option<String>,
    /// Rows written.
    pub rows: u64,
    /// Seconds since it started.
    pub seconds: f64,
}

#[derive(Default)]
struct HubState {
    subs: Vec<Sub>,
    next_id: u64,
    recording: Option<Recording>,
    last_record: Option<(String, u64)>,
    names: Vec<String>,
    rows_in: u64,
}

/// The hub.
pub struct Hub {
    state: Arc<Mutex<HubState>>,
    quit: Arc<AtomicBool>,
    thread: Mutex<Option<JoinHandle<()>>>,
}

impl Hub {
    /// Starts the hub thread on `slot` (where the supervisor puts each session's reader).
    pub fn start(slot: Arc<Mutex<Option<StreamReader>>>, names: Vec<String>) -> Hub {
        let state = Arc::new(Mutex::new(HubState {
            names,
            ..Default::default()
        }));
        let quit = Arc::new(AtomicBool::new(false));
        let (s2, q2) = (Arc::clone(&state), Arc::clone(&quit));
        let h = std::thread::Builder::new()
            .name("hydrohil-hub".into())
            .spawn(move || {
                let mut reader: Option<StreamReader> = None;
                let mut rows: Vec<f64> = Vec::new();
                while !q2.load(Relaxed) {
                    std::thread::sleep(Duration::from_millis(TICK_MS));
                    if let Some(r) = slot.lock().unwrap_or_else(PoisonError::into_inner).take() {
                        reader = Some(r);
                    }
                    let Some(r) = reader.as_mut() else { continue };
                    rows.clear();
                    let width = r.names().len();
                    let n = r.drain(|row| rows.extend_from_slice(row));
                    if n == 0 {
                        continue;
                    }
                    let mut st = s2.lock().unwrap_or_else(PoisonError::into_inner);
                    st.rows_in += n as u64;
                    st.fan_out(&rows, width);
                }
            })
            .expect("spawning the hub thread");
        Hub {
            state,
            quit,
            thread: Mutex::new(Some(h)),
        }
    }

    /// Column names of the stream (t first).
    pub fn names(&self) -> Vec<String> {
        self.state
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .names
            .clone()
    }

    /// Registers a subscriber to columns `cols` (t is always first), one row in `every`.
    pub fn subscribe(
        &self,
        cols: Vec<usize>,
        every: u32,
        format: Format,
    ) -> (u64, mpsc::Receiver<Frame>, Arc<SubCounters>) {
        let (tx, rx) = mpsc::channel(SUBSCRIBER_QUEUE);
        let counters = Arc::new(SubCounters::default());
        let mut st = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        st.next_id += 1;
        let id = st.next_id;
        st.subs.push(Sub {
            id,
            cols,
            every: every.max(1),
            phase: 0,
            format,
            pending: Vec::new(),
            rows: 0,
            seq: 0,
            tx,
            counters: Arc::clone(&counters),
        });
        (id, rx, counters)
    }

    /// Subscriber figures.
    pub fn subscribers(&self) -> Vec<SubInfo> {
        let st = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        st.subs
            .iter()
            .map(|s| SubInfo {
                id: s.id,
                signals: s.cols.len(),
                sent: s.counters.sent.load(Relaxed),
                dropped: s.counters.dropped.load(Relaxed),
            })
            .collect()
    }

    /// Frames dropped over all current subscribers.
    pub fn rows_in(&self) -> u64 {
        self.state.lock().unwrap_or_else(PoisonError::into_inner).rows_in
    }

    /// Starts recording every stream row (run.csv format) to `file`, already created as
    /// `name` in the recordings directory ([`crate::files::create_recording`]). Err if one
    /// is active (the file is then left untouched by the caller's create: see there).
    pub fn record_start(&self, name: String, file: File) -> Result<(), String> {
        let mut st = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(r) = &st.recording {
            return Err(format!("already recording to {}; stop it first", r.name));
        }
        let mut out = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(BufWriter::new(file));
        out.write_record(&st.names).map_err(|e| e.to_string())?;
        st.recording = Some(Recording {
            name,
            out,
            rows: 0,
            started: Instant::now(),
        });
        Ok(())
    }

    /// Whether a recording is active.
    pub fn recording(&self) -> bool {
        self.state
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .recording
            .is_some()
    }

    /// Stops the recording, flushes the file; returns (name, rows).
    pub fn record_stop(&self) -> Result<(String, u64), String> {
        let mut st = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        let Some(mut r) = st.recording.take() else {
            return Err("no recording is active".into());
        };
        r.out.flush().map_err(|e| e.to_string())?;
        let res = (r.name.clone(), r.rows);
        st.last_record = Some(res.clone());
        Ok(res)
    }

    /// Recording figures.
    pub fn record_info(&self) -> RecordInfo {
        let st = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        match &st.recording {
            Some(r) => RecordInfo {
                active: true,
                name: Some(r.name.clone()),
                rows: r.rows,
                seconds: r.started.elapsed().as_secs_f64(),
            },
            None => RecordInfo {
                active: false,
                name: st.last_record.as_ref().map(|l| l.0.clone()),
                rows: st.last_record.as_ref().map_or(0, |l| l.1),
                seconds: 0.0,
            },
        }
    }

    /// Stops the hub thread (flushing a recording).
    pub fn shutdown(&self) {
        self.quit.store(true, Relaxed);
        if let Some(h) = self.thread.lock().unwrap_or_else(PoisonError::into_inner).take() {
            let _ = h.join();
        }
        let _ = self.record_stop();
    }
}

impl HubState {
    fn fan_out(&mut self, rows: &[f64], width: usize) {
        if let Some(r) = self.recording.as_mut() {
            for row in rows.chunks_exact(width) {
                if r.out.serialize(row).is_ok() {
                    r.rows += 1;
                }
            }
            let _ = r.out.flush();
        }
        self.subs
            .retain(|s| !s.counters.closed.load(Relaxed) && !s.tx.is_closed());
        for s in self.subs.iter_mut() {
            for row in rows.chunks_exact(width) {
                let due = s.phase == 0;
                s.phase += 1;
                if s.phase >= s.every {
                    s.phase = 0;
                }
                if due {
                    s.pending.push(row[0]);
                    s.pending.extend(s.cols.iter().map(|&c| row[c]));
                    s.rows += 1;
                }
            }
            if s.rows == 0 {
                continue;
            }
            let w = s.cols.len() + 1;
            let dropped = s.counters.dropped.load(Relaxed);
            let frame = match s.format {
                Format::Json => {
                    let rows: Vec<&[f64]> = s.pending.chunks_exact(w).collect();
                    let v =
                        serde_json::json!({"type": "data", "seq": s.seq, "dropped": dropped, "rows": rows});
                    Frame::Text(v.to_string())
                }
                Format::Compact => {
                    let mut b = Vec::with_capacity(24 + 8 * s.pending.len());
                    b.extend_from_slice(&s.seq.to_le_bytes());
                    b.extend_from_slice(&dropped.to_le_bytes());
                    b.extend_from_slice(&s.rows.to_le_bytes());
                    b.extend_from_slice(&(w as u32).to_le_bytes());
                    for v in &s.pending {
                        b.extend_from_slice(&v.to_le_bytes());
                    }
                    Frame::Binary(b)
                }
            };
            s.pending.clear();
            s.rows = 0;
            s.seq += 1;
            match s.tx.try_send(frame) {
                Ok(()) => {
                    s.counters.sent.fetch_add(1, Relaxed);
                }
                Err(mpsc::error::TrySendError::Full(_)) => {
                    s.counters.dropped.fetch_add(1, Relaxed);
                }
                Err(mpsc::error::TrySendError::Closed(_)) => {
                    s.counters.closed.store(true, Relaxed);
                }
            }
        }
    }
}
