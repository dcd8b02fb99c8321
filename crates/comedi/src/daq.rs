//! The device behind a Comedi I/O board, as a trait: what the board needs of it (its
//! description, one instruction list, raw ↔ physical conversion). The real device
//! ([`crate::device::ComediDaq`], feature `comedi`) implements it through libcomedi;
//! tests implement it in memory, so the board's sequence (plans, conversion, safe
//! outputs) is tested without hardware.

use crate::ffi::{ComediRange, Lsampl};
use crate::plan::{BoardInfo, InsnPlan};

/// A Comedi device as the I/O board uses it. The per-period calls
/// ([`Daq::do_insnlist`], [`Daq::to_phys`], [`Daq::from_phys`]) must not allocate.
pub trait Daq: Send {
    /// The board: driver, board name, subdevices with channel counts, maxdata and ranges
    /// (what `hydrohil io probe` prints).
    fn info(&self) -> &BoardInfo;
    /// Runs every instruction of `plan` as **one** `comedi_do_insnlist`: the outputs'
    /// codes are in the plan, the inputs' codes are stored into it. Returns the number of
    /// instructions done (fewer than the list's on a partial failure), or the `errno`
    /// when the call failed as a whole.
    fn do_insnlist(&mut self, plan: &mut InsnPlan) -> Result<usize, i32>;
    /// `comedi_to_phys` with out-of-range codes converting to the range's ends.
    fn to_phys(&self, code: Lsampl, range: &ComediRange, maxdata: Lsampl) -> f64 {
        linear_to_phys(code, range, maxdata)
    }
    /// `comedi_from_phys`: the nearest code, values outside the range giving its ends.
    fn from_phys(&self, value: f64, range: &ComediRange, maxdata: Lsampl) -> Lsampl {
        linear_from_phys(value, range, maxdata)
    }
    /// A text for errors: `comedi_strerror` of `errno`.
    fn strerror(&self, errno: i32) -> String {
        format!("errno {errno}")
    }
}

impl<D: Daq + ?Sized> Daq for Box<D> {
    fn info(&self) -> &BoardInfo {
        (**self).info()
    }
    fn do_insnlist(&mut self, plan: &mut InsnPlan) -> Result<usize, i32> {
        (**self).do_insnlist(plan)
    }
    fn to_phys(&self, code: Lsampl, range: &ComediRange, maxdata: Lsampl) -> f64 {
        (**self).to_phys(code, range, maxdata)
    }
    fn from_phys(&self, value: f64, range: &ComediRange, maxdata: Lsampl) -> Lsampl {
        (**self).from_phys(value, range, maxdata)
    }
    fn strerror(&self, errno: i32) -> String {
        (**self).strerror(errno)
    }
}

/// comedilib's `comedi_to_phys` for a linear range (`range.c`, `COMEDI_OOR_NUMBER`):
/// `min + code / maxdata · (max − min)`; `maxdata = 0` gives NaN, as the library does.
/// Checked against the library over every 12-bit code by `tests/library.rs`.
pub fn linear_to_phys(code: Lsampl, range: &ComediRange, maxdata: Lsampl) -> f64 {
    if maxdata == 0 {
        return f64::NAN;
    }
    let mut x = f64::from(code);
    x /= f64::from(maxdata);
    x *= range.max - range.min;
    x + range.min
}

/// comedilib's `comedi_from_phys` for a linear range: `⌊(v − min)/(max − min)·maxdata +
/// ½⌋`, clamped to `0 ..= maxdata`; NaN gives the code nearest 0 V (the library's result
/// for NaN is undefined). Checked against the library by `tests/library.rs`.
pub fn linear_from_phys(value: f64, range: &ComediRange, maxdata: Lsampl) -> Lsampl {
    if maxdata == 0 {
        return 0;
    }
    let v = if value.is_nan() { 0.0 } else { value };
    let s = (v - range.min) / (range.max - range.min) * f64::from(maxdata);
    if s < 0.0 {
        0
    } else if s > f64::from(maxdata) {
        maxdata
    } else {
        (s + 0.5).floor() as Lsampl
    }
}
