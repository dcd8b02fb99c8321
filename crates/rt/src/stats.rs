//! Timing statistics like a real target's: task execution time (TET), wake-up lateness
//! with a fixed log-spaced histogram, overruns and period accounting. Updates never
//! allocate.

use std::fmt;

/// Histogram bins per decade.
pub const BINS_PER_DECADE: usize = 10;
/// Lower edge of the first regular bin \[ns\] (1 µs).
pub const HIST_MIN_NS: u64 = 1_000;
/// Upper edge of the last regular bin \[ns\] (100 ms).
pub const HIST_MAX_NS: u64 = 100_000_000;
/// Regular bins (1 µs … 100 ms, 5 decades).
pub const HIST_BINS: usize = 5 * BINS_PER_DECADE;

/// Fixed log-spaced histogram of latencies: an underflow bin (< 1 µs), 50 bins of 10 per
/// decade from 1 µs to 100 ms, and an overflow bin (≥ 100 ms).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LatencyHistogram {
    edges: [u64; HIST_BINS + 1],
    underflow: u64,
    bins: [u64; HIST_BINS],
    overflow: u64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    /// An empty histogram.
    pub fn new() -> Self {
        let mut edges = [0u64; HIST_BINS + 1];
        for (i, e) in edges.iter_mut().enumerate() {
            *e = (HIST_MIN_NS as f64 * 10f64.powf(i as f64 / BINS_PER_DECADE as f64)).round() as u64;
        }
        edges[HIST_BINS] = HIST_MAX_NS;
        Self {
            edges,
            underflow: 0,
            bins: [0; HIST_BINS],
            overflow: 0,
        }
    }

    /// Counts one sample of `ns` nanoseconds.
    pub fn record(&mut self, ns: u64) {
        if ns < self.edges[0] {
            self.underflow += 1;
        } else if ns >= self.edges[HIST_BINS] {
            self.overflow += 1;
        } else {
            let i = self.edges.partition_point(|e| *e <= ns) - 1;
            self.bins[i] += 1;
        }
    }

    /// Samples counted.
    pub fn total(&self) -> u64 {
        self.underflow + self.overflow + self.bins.iter().sum::<u64>()
    }

    /// Samples below 1 µs.
    pub fn underflow(&self) -> u64 {
        self.underflow
    }

    /// Samples of 100 ms or more.
    pub fn overflow(&self) -> u64 {
        self.overflow
    }

    /// Every bin as `(lower edge ns, upper edge ns, count)`, underflow first (`0, 1 µs`) and
    /// overflow last (`100 ms, u64::MAX`).
    pub fn bins(&self) -> impl Iterator<Item = (u64, u64, u64)> + '_ {
        std::iter::once((0, self.edges[0], self.underflow))
            .chain((0..HIST_BINS).map(|i| (self.edges[i], self.edges[i + 1], self.bins[i])))
            .chain(std::iter::once((self.edges[HIST_BINS], u64::MAX, self.overflow)))
    }

    /// Upper bin edge below which at least fraction `q` (0..=1) of the samples lie \[ns\];
    /// `None` when empty.
    pub fn quantile_upper(&self, q: f64) -> Option<u64> {
        let total = self.total();
        if total == 0 {
            return None;
        }
        let want = (q.clamp(0.0, 1.0) * total as f64).ceil().max(1.0) as u64;
        let mut acc = 0;
        for (_, hi, c) in self.bins() {
            acc += c;
            if acc >= want {
                return Some(hi);
            }
        }
        Some(u64::MAX)
    }

    /// Adds another histogram's counts.
    pub fn merge(&mut self, other: &Self) {
        self.underflow += other.underflow;
        self.overflow += other.overflow;
        for (a, b) in self.bins.iter_mut().zip(other.bins.iter()) {
            *a += *b;
        }
    }
}

/// Formats nanoseconds human-readably (ns, µs, ms, s).
pub fn fmt_ns(ns: u64) -> String {
    if ns == u64::MAX {
        "inf".into()
    } else if ns < 1_000 {
        format!("{ns} ns")
    } else if ns < 1_000_000 {
        format!("{:.2} µs", ns as f64 / 1e3)
    } else if ns < 1_000_000_000 {
        format!("{:.2} ms", ns as f64 / 1e6)
    } else {
        format!("{:.3} s", ns as f64 / 1e9)
    }
}

impl fmt::Display for LatencyHistogram {
    /// Prints the non-empty bins with a bar.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let total = self.total().max(1);
        let peak = self.bins().map(|b| b.2).max().unwrap_or(0).max(1);
        for (lo, hi, c) in self.bins().filter(|b| b.2 > 0) {
            let bar = "#".repeat(((c as f64 / peak as f64) * 40.0).ceil() as usize);
            writeln!(
                f,
                "  [{:>10}, {:>10})  {:>9}  {:>6.2}%  {}",
                fmt_ns(lo),
                fmt_ns(hi),
                c,
                100.0 * c as f64 / total as f64,
                bar
            )?;
        }
        Ok(())
    }
}

/// Running min / mean / max of a nanosecond quantity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Summary {
    /// Samples.
    pub count: u64,
    /// Sum of samples \[ns\].
    pub sum: u128,
    /// Smallest sample \[ns\] (0 when empty).
    pub min: u64,
    /// Largest sample \[ns\].
    pub max: u64,
    /// Last sample \[ns\].
    pub last: u64,
}

impl Summary {
    /// Adds a sample.
    pub fn record(&mut self, ns: u64) {
        if self.count == 0 || ns < self.min {
            self.min = ns;
        }
        self.max = self.max.max(ns);
        self.count += 1;
        self.sum += ns as u128;
        self.last = ns;
    }

    /// Mean \[ns\] (0 when empty).
    pub fn mean(&self) -> u64 {
        if self.count == 0 {
            0
        } else {
            (self.sum / self.count as u128) as u64
        }
    }
}

/// What a run did with its time.
///
/// Accounting invariant: every elapsed period was either stepped, skipped (overrun policy
/// `Skip`) or spent frozen (plant fault): `steps_done + periods_skipped + periods_frozen ==
/// periods_elapsed`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TimingStats {
    /// Task execution time per step (board I/O + plant step + record + stats).
    pub tet: Summary,
    /// Wake-up lateness (actual wake time − deadline), real-time pacing only.
    pub lateness: Summary,
    /// Histogram of the wake-up lateness.
    pub histogram: LatencyHistogram,
    /// Periods whose deadline has passed and that were handled.
    pub periods_elapsed: u64,
    /// Plant steps taken.
    pub steps_done: u64,
    /// Periods dropped by the `Skip` policy.
    pub periods_skipped: u64,
    /// Periods spent with the plant frozen after a fault.
    pub periods_frozen: u64,
    /// Periods whose work ended after the next deadline.
    pub overruns: u64,
    /// Lockstep waits that timed out.
    pub lockstep_timeouts: u64,
    /// Sensor frames re-sent while waiting for a lockstep reply.
    pub lockstep_resends: u64,
    /// The board's hardware exchange per period (a Comedi board's `comedi_do_insnlist`,
    /// part of the TET); empty for frame boards.
    pub board_io: Summary,
}

/// `LABEL     min …  mean …  max …` (no newline).
fn min_mean_max(f: &mut fmt::Formatter<'_>, label: &str, s: &Summary) -> fmt::Result {
    write!(
        f,
        "{label:<9} min {:>10}  mean {:>10}  max {:>10}",
        fmt_ns(s.min),
        fmt_ns(s.mean()),
        fmt_ns(s.max)
    )
}

impl fmt::Display for TimingStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "periods elapsed {}  steps done {}  skipped {}  frozen {}  overruns {}  lockstep timeouts {} (re-sends {})",
            self.periods_elapsed,
            self.steps_done,
            self.periods_skipped,
            self.periods_frozen,
            self.overruns,
            self.lockstep_timeouts,
            self.lockstep_resends
        )?;
        min_mean_max(f, "TET", &self.tet)?;
        writeln!(f)?;
        if self.board_io.count > 0 {
            min_mean_max(f, "board I/O", &self.board_io)?;
            writeln!(f, "  (one instruction list per period)")?;
        }
        if self.lateness.count > 0 {
            writeln!(
                f,
                "lateness  min {:>10}  mean {:>10}  max {:>10}  p99 < {}  p99.9 < {}",
                fmt_ns(self.lateness.min),
                fmt_ns(self.lateness.mean()),
                fmt_ns(self.lateness.max),
                fmt_ns(self.histogram.quantile_upper(0.99).unwrap_or(0)),
                fmt_ns(self.histogram.quantile_upper(0.999).unwrap_or(0)),
            )?;
            writeln!(f, "wake-up lateness histogram:")?;
            write!(f, "{}", self.histogram)?;
        }
        Ok(())
    }
}
