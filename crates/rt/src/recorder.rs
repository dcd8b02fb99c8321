//! Recorder: the loop hands record rows to a non-real-time writer thread through a
//! lock-free SPSC ring (`rtrb`). A full ring drops the row and counts it; pushing never
//! blocks or allocates. The writer writes CSV (header = the plant's record names; f64 in
//! shortest round-trip form, so values parse back exactly; NaN as `NaN`, ±∞ as `inf`/`-inf`),
//! flushes at least every `flush_interval` seconds and on stop, and returns the row count.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::row_ring::RowWriter;
use rtrb::{Consumer, RingBuffer};
use serde::Deserialize;
use thiserror::Error;

/// Default ring capacity \[rows\].
pub const DEFAULT_CAPACITY: usize = 1 << 16;

/// The `[rt.record]` table: `{ path = "run.csv", decimation = 1, capacity = 65536, flush_interval = 0.5 }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderConfig {
    /// CSV file to write.
    pub path: PathBuf,
    /// Record every `decimation`-th step (1 = every step).
    #[serde(default = "one")]
    pub decimation: u32,
    /// Ring capacity \[rows\]; rows beyond it are dropped (counted) while the writer lags.
    #[serde(default = "default_capacity")]
    pub capacity: usize,
    /// Longest time between flushes of the file \[s\].
    #[serde(default = "half")]
    pub flush_interval: f64,
}

fn one() -> u32 {
    1
}
fn default_capacity() -> usize {
    DEFAULT_CAPACITY
}
fn half() -> f64 {
    0.5
}

impl RecorderConfig {
    /// Every step to `path`, default capacity and flush interval.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            decimation: 1,
            capacity: DEFAULT_CAPACITY,
            flush_interval: 0.5,
        }
    }
}

/// A recorder problem.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecorderError {
    /// The CSV file could not be created.
    #[error("cannot create record file {path}: {source}")]
    Create {
        /// The path.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Writing the CSV failed.
    #[error("writing the record file failed: {0}")]
    Write(#[from] csv::Error),
    /// Flushing the CSV failed.
    #[error("flushing the record file failed: {0}")]
    Flush(#[from] std::io::Error),
    /// A configuration value is unusable.
    #[error("recorder: {what} = {value} is not allowed; {allowed}")]
    Config {
        /// Key.
        what: &'static str,
        /// Bad value.
        value: String,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The writer thread panicked.
    #[error("the recorder writer thread panicked")]
    WriterPanicked,
}

/// Final recorder figures.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecorderReport {
    /// Rows the writer wrote to the file.
    pub rows_written: u64,
    /// Rows the loop pushed into the ring.
    pub rows_pushed: u64,
    /// Rows dropped because the ring was full.
    pub rows_dropped: u64,
    /// The file, if the recorder wrote one.
    pub path: Option<PathBuf>,
}

/// The loop's end of the recorder.
pub struct Recorder {
    rows: RowWriter,
    path: Option<PathBuf>,
    handle: Option<JoinHandle<Result<u64, RecorderError>>>,
}

impl Recorder {
    /// Creates `cfg.path` and starts the writer with `names` as header.
    pub fn create(cfg: &RecorderConfig, names: &[&str]) -> Result<Self, RecorderError> {
        let f = File::create(&cfg.path).map_err(|source| RecorderError::Create {
            path: cfg.path.clone(),
            source,
        })?;
        let mut r = Self::spawn(
            BufWriter::with_capacity(1 << 16, f),
            names,
            cfg.decimation,
            cfg.capacity,
            cfg.flush_interval,
        )?;
        r.path = Some(cfg.path.clone());
        Ok(r)
    }

    /// Starts a writer thread writing CSV to any sink.
    pub fn spawn<W: Write + Send + 'static>(
        sink: W,
        names: &[&str],
        decimation: u32,
        capacity: usize,
        flush_interval: f64,
    ) -> Result<Self, RecorderError> {
        if names.is_empty() {
            return Err(RecorderError::Config {
                what: "record_names",
                value: "[]".into(),
                allowed: "the plant must name at least one record column",
            });
        }
        if decimation == 0 {
            return Err(RecorderError::Config {
                what: "decimation",
                value: "0".into(),
                allowed: "use 1 or more (1 = every step)",
            });
        }
        if capacity == 0 {
            return Err(RecorderError::Config {
                what: "capacity",
                value: "0".into(),
                allowed: "use at least 1 row",
            });
        }
        if !(flush_interval.is_finite() && flush_interval > 0.0) {
            return Err(RecorderError::Config {
                what: "flush_interval",
                value: flush_interval.to_string(),
                allowed: "use a positive number of seconds",
            });
        }
        let width = names.len();
        let (producer, consumer) = RingBuffer::new(capacity * width);
        let header: Vec<String> = names.iter().map(|s| (*s).to_owned()).collect();
        let flush = Duration::from_secs_f64(flush_interval);
        let handle = std::thread::Builder::new()
            .name("hydrohil-recorder".into())
            .spawn(move || writer(consumer, sink, header, flush))
            .map_err(RecorderError::Flush)?;
        Ok(Self {
            rows: RowWriter::new(producer, width, decimation),
            path: None,
            handle: Some(handle),
        })
    }

    /// Columns per row.
    pub fn width(&self) -> usize {
        self.rows.width()
    }

    /// Advances the decimation counter; `true` when this step's row should be pushed.
    pub fn tick(&mut self) -> bool {
        self.rows.tick()
    }

    /// Pushes one row (the first `width` values of `row`; missing values are NaN).
    /// Never blocks or allocates; returns `false` (and counts) when the ring is full.
    pub fn push(&mut self, row: &[f64]) -> bool {
        self.rows.push(row)
    }

    /// Rows pushed so far.
    pub fn pushed(&self) -> u64 {
        self.rows.pushed()
    }

    /// Rows dropped so far.
    pub fn dropped(&self) -> u64 {
        self.rows.dropped()
    }

    /// The file path, when writing to a file.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Stops the writer after it has written every pushed row, flushes and joins it.
    pub fn finish(mut self) -> Result<RecorderReport, RecorderError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<RecorderReport, RecorderError> {
        self.rows.close(); // abandons the ring: the writer drains it and ends
        let rows = match self.handle.take() {
            Some(h) => h.join().map_err(|_| RecorderError::WriterPanicked)??,
            None => 0,
        };
        Ok(RecorderReport {
            rows_written: rows,
            rows_pushed: self.rows.pushed(),
            rows_dropped: self.rows.dropped(),
            path: self.path.clone(),
        })
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if self.handle.is_some() {
            let _ = self.finish_inner();
        }
    }
}

fn writer<W: Write>(
    mut cons: Consumer<f64>,
    sink: W,
    header: Vec<String>,
    flush: Duration,
) -> Result<u64, RecorderError> {
    let width = header.len();
    let mut wtr = csv::WriterBuilder::new().has_headers(false).from_writer(sink);
    wtr.write_record(&header)?;
    wtr.flush()?;
    let mut row = vec![0.0f64; width];
    let mut rows = 0u64;
    let mut last_flush = Instant::now();
    let mut dirty = false;
    loop {
        let abandoned = cons.is_abandoned();
        let n = cons.slots() / width;
        if n > 0 {
            let chunk = cons
                .read_chunk(n * width)
                .expect("slots() reported enough values");
            let (a, b) = chunk.as_slices();
            let mut it = a.iter().chain(b.iter());
            for _ in 0..n {
                for v in row.iter_mut() {
                    *v = *it.next().expect("chunk holds n rows");
                }
                wtr.serialize(&row[..])?;
                rows += 1;
            }
            chunk.commit_all();
            dirty = true;
        } else if abandoned {
            // The producer is gone and, checked after that, nothing is left.
            break;
        } else {
            std::thread::sleep(Duration::from_millis(2));
        }
        if dirty && last_flush.elapsed() >= flush {
            wtr.flush()?;
            last_flush = Instant::now();
            dirty = false;
        }
    }
    wtr.flush()?;
    Ok(rows)
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("rows", &self.rows)
            .field("path", &self.path)
            .finish()
    }
}
