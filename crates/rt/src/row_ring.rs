//! The loop's end of a lock-free row ring: fixed-width `f64` rows pushed into an `rtrb`
//! SPSC ring every `decimation` steps, dropped and counted when the ring is full. Shared by
//! the [`crate::Recorder`] (a writer thread on the other end) and the
//! [`crate::StreamWriter`] (a reader that pops when it likes).

use rtrb::Producer;

/// Pushes decimated rows into a ring; never blocks or allocates.
#[derive(Debug)]
pub struct RowWriter {
    producer: Option<Producer<f64>>,
    width: usize,
    decimation: u32,
    phase: u32,
    pushed: u64,
    dropped: u64,
}

impl RowWriter {
    /// Rows of `width` values, one every `decimation` steps (at least 1).
    pub(crate) fn new(producer: Producer<f64>, width: usize, decimation: u32) -> Self {
        RowWriter {
            producer: Some(producer),
            width,
            decimation: decimation.max(1),
            phase: 0,
            pushed: 0,
            dropped: 0,
        }
    }

    /// Columns per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Advances the decimation counter; `true` when this step's row should be pushed.
    pub fn tick(&mut self) -> bool {
        let due = self.phase == 0;
        self.phase += 1;
        if self.phase >= self.decimation {
            self.phase = 0;
        }
        due
    }

    /// Pushes one row (the first `width` values of `row`; missing values are NaN).
    /// Never blocks or allocates; returns `false` (and counts) when the ring is full, and
    /// `false` (not counted) once closed.
    pub fn push(&mut self, row: &[f64]) -> bool {
        let Some(p) = self.producer.as_mut() else {
            return false;
        };
        match p.write_chunk_uninit(self.width) {
            Ok(chunk) => {
                let it = row.iter().copied().chain(std::iter::repeat(f64::NAN));
                chunk.fill_from_iter(it.take(self.width));
                self.pushed += 1;
                true
            }
            Err(_) => {
                self.dropped += 1;
                false
            }
        }
    }

    /// Abandons the ring: the other end sees it closed once it has drained it.
    pub(crate) fn close(&mut self) {
        self.producer = None;
    }

    /// Rows pushed so far.
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Rows dropped because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}
