//! Live signal stream: the loop hands one record row per decimated step to a non-real-time
//! reader (e.g. a network hub) through a lock-free SPSC ring (`rtrb`), like the
//! [`crate::Recorder`] but without a writer thread: the reader pops rows when it likes.
//! A full ring drops the row and counts it; pushing never blocks or allocates.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use rtrb::{Consumer, RingBuffer};

/// The loop's end of the stream.
pub type StreamWriter = crate::row_ring::RowWriter;

/// The reader's end of the stream: rows of `names().len()` values.
#[derive(Debug)]
pub struct StreamReader {
    consumer: Consumer<f64>,
    names: Vec<String>,
    decimation: u32,
    popped: Arc<AtomicU64>,
    row: Vec<f64>,
}

/// Creates a stream of rows with columns `names`, one row every `decimation` steps
/// (≥ 1), buffering up to `capacity_rows` rows (≥ 1).
pub fn stream(names: &[&str], decimation: u32, capacity_rows: usize) -> (StreamWriter, StreamReader) {
    let width = names.len().max(1);
    let (producer, consumer) = RingBuffer::new(capacity_rows.max(1) * width);
    (
        StreamWriter::new(producer, width, decimation),
        StreamReader {
            consumer,
            names: names.iter().map(|s| (*s).to_owned()).collect(),
            decimation: decimation.max(1),
            popped: Arc::new(AtomicU64::new(0)),
            row: vec![0.0; width],
        },
    )
}

impl StreamReader {
    /// Column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Steps per row.
    pub fn decimation(&self) -> u32 {
        self.decimation
    }

    /// Rows popped so far.
    pub fn popped(&self) -> u64 {
        self.popped.load(Relaxed)
    }

    /// Pops every complete row available now, calling `f` with each; returns the count.
    /// Allocation-free.
    pub fn drain(&mut self, mut f: impl FnMut(&[f64])) -> usize {
        let width = self.names.len().max(1);
        let n = self.consumer.slots() / width;
        if n == 0 {
            return 0;
        }
        let chunk = self
            .consumer
            .read_chunk(n * width)
            .expect("slots() reported enough values");
        let (a, b) = chunk.as_slices();
        let mut it = a.iter().chain(b.iter());
        for _ in 0..n {
            for v in self.row.iter_mut() {
                *v = *it.next().expect("chunk holds n rows");
            }
            f(&self.row);
        }
        chunk.commit_all();
        self.popped.fetch_add(n as u64, Relaxed);
        n
    }

    /// The loop end was dropped (its executive is gone).
    pub fn is_abandoned(&self) -> bool {
        self.consumer.is_abandoned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimates_drops_when_full_and_drains_in_order() {
        let (mut w, mut r) = stream(&["t", "x"], 2, 3);
        let due: Vec<bool> = (0..5).map(|_| w.tick()).collect();
        assert_eq!(due, [true, false, true, false, true]);
        for k in 0..5 {
            w.push(&[k as f64, 10.0 * k as f64]);
        }
        assert_eq!(
            (w.pushed(), w.dropped()),
            (3, 2),
            "capacity 3 rows: the rest dropped, counted"
        );
        let mut got = Vec::new();
        assert_eq!(r.drain(|row| got.push(row.to_vec())), 3);
        assert_eq!(got, [[0.0, 0.0], [1.0, 10.0], [2.0, 20.0]]);
        assert_eq!(r.popped(), 3);
        // Short rows are padded with NaN; room again after the drain.
        assert!(w.push(&[7.0]));
        r.drain(|row| got.push(row.to_vec()));
        assert!(got[3][1].is_nan());
        assert_eq!(r.names(), ["t", "x"]);
        assert_eq!(r.decimation(), 2);
        drop(w);
        assert!(r.is_abandoned());
    }
}
