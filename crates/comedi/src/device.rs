//! A Comedi device through libcomedi (feature `comedi`): open, probe, convert, exchange.

use std::ffi::{CStr, CString};
use std::time::Instant;

use thiserror::Error;

use crate::ffi::{self, ComediRange, ComediT, Lsampl, SUBD_AI, SUBD_AO};
use crate::plan::{BoardInfo, ComediChannel, Direction, InsnPlan, PlanError, Resolved, SubdeviceInfo};

/// A Comedi failure.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ComediError {
    /// `comedi_open` failed.
    #[error(
        "cannot open Comedi device {device}: {message} (is the driver loaded and configured? see docs/hardware.md)"
    )]
    Open {
        /// Device path.
        device: String,
        /// `comedi_strerror`.
        message: String,
    },
    /// A channel the board does not have.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// `comedi_do_insnlist` failed or did fewer instructions.
    #[error("{device}: comedi_do_insnlist did {done} of {want} instructions: {message}")]
    Exchange {
        /// Device path.
        device: String,
        /// Instructions done (−1: error).
        done: i32,
        /// Instructions in the list.
        want: usize,
        /// `comedi_strerror`.
        message: String,
    },
}

fn last_error() -> String {
    // SAFETY: comedi_strerror returns a static string for any errno.
    unsafe {
        let p = ffi::comedi_strerror(ffi::comedi_errno());
        if p.is_null() {
            "unknown error".into()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    }
}

/// Comedi's own conversion of a raw code to a physical value (`comedi_to_phys`), with
/// out-of-range codes converting to the range's ends (not NaN).
pub fn to_phys(code: Lsampl, range: &ComediRange, maxdata: Lsampl) -> f64 {
    let mut r = *range;
    // SAFETY: a valid range; the library only reads it.
    unsafe {
        ffi::comedi_set_global_oor_behavior(ffi::OOR_NUMBER);
        ffi::comedi_to_phys(code, &mut r, maxdata)
    }
}

/// Comedi's own conversion of a physical value to a raw code (`comedi_from_phys`); values
/// outside the range give its end codes.
pub fn from_phys(value: f64, range: &ComediRange, maxdata: Lsampl) -> Lsampl {
    let mut r = *range;
    // SAFETY: a valid range; the library only reads it.
    unsafe { ffi::comedi_from_phys(value, &mut r, maxdata) }
}

/// An open Comedi device.
pub struct Device {
    it: *mut ComediT,
    path: String,
}

// SAFETY: a comedi_t is used by one thread at a time (the owner).
unsafe impl Send for Device {}

impl Device {
    /// Opens `path` (e.g. `/dev/comedi0`).
    pub fn open(path: &str) -> Result<Self, ComediError> {
        let c = CString::new(path).map_err(|_| ComediError::Open {
            device: path.into(),
            message: "the path contains a NUL byte".into(),
        })?;
        // SAFETY: a valid C string.
        let it = unsafe {
            ffi::comedi_set_global_oor_behavior(ffi::OOR_NUMBER);
            ffi::comedi_open(c.as_ptr())
        };
        if it.is_null() {
            return Err(ComediError::Open {
                device: path.into(),
                message: last_error(),
            });
        }
        Ok(Self {
            it,
            path: path.into(),
        })
    }

    /// The driver, board and subdevices (what `hydrohil io probe` prints).
    pub fn info(&self) -> BoardInfo {
        let s = |p: *const std::os::raw::c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: the library returns NUL-terminated strings it owns.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        // SAFETY: `it` is open; indices come from the library's own counts.
        unsafe {
            let n = ffi::comedi_get_n_subdevices(self.it).max(0) as u32;
            let subdevices = (0..n)
                .map(|i| {
                    let kind = ffi::comedi_get_subdevice_type(self.it, i);
                    let channels = ffi::comedi_get_n_channels(self.it, i).max(0) as u32;
                    let analog = kind == SUBD_AI || kind == SUBD_AO;
                    let maxdata = if channels > 0 {
                        ffi::comedi_get_maxdata(self.it, i, 0)
                    } else {
                        0
                    };
                    let nr = if analog && channels > 0 {
                        ffi::comedi_get_n_ranges(self.it, i, 0).max(0) as u32
                    } else {
                        0
                    };
                    let ranges = (0..nr)
                        .filter_map(|r| ffi::comedi_get_range(self.it, i, 0, r).as_ref().copied())
                        .collect();
                    SubdeviceInfo {
                        kind,
                        channels,
                        maxdata,
                        ranges,
                    }
                })
                .collect();
            BoardInfo {
                device: self.path.clone(),
                driver: s(ffi::comedi_get_driver_name(self.it)),
                board: s(ffi::comedi_get_board_name(self.it)),
                subdevices,
            }
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: `it` is open and closed once.
        unsafe {
            ffi::comedi_close(self.it);
        }
    }
}

/// The period's I/O on a Comedi device: sensor volts out through analog outputs,
/// command volts in from analog inputs, in **one** `comedi_do_insnlist`; on drop the
/// outputs are written to their safe volts (one more list) before the device closes.
pub struct ComediIo {
    dev: Device,
    plan: InsnPlan,
    outs: Vec<Resolved>,
    ins: Vec<Resolved>,
    safe: Vec<f32>,
    /// Duration of the last `comedi_do_insnlist` \[ns\].
    pub last_insn_ns: u64,
}

impl ComediIo {
    /// Opens `device` and checks every channel against the board (errors name the list
    /// entry, the subdevice/channel/range and what the board has). `safe_out` are the
    /// outputs' volts written on close.
    pub fn open(
        device: &str,
        outputs: &[ComediChannel],
        inputs: &[ComediChannel],
        safe_out: &[f32],
    ) -> Result<Self, ComediError> {
        let dev = Device::open(device)?;
        let info = dev.info();
        let outs = info.resolve(Direction::Output, outputs)?;
        let ins = info.resolve(Direction::Input, inputs)?;
        Ok(Self {
            dev,
            plan: InsnPlan::new(outputs, inputs),
            outs,
            ins,
            safe: safe_out.to_vec(),
            last_insn_ns: 0,
        })
    }

    /// The board's description.
    pub fn info(&self) -> BoardInfo {
        self.dev.info()
    }

    /// Writes `volts_out`, reads `volts_in`: one instruction list. Allocation-free.
    pub fn exchange(&mut self, volts_out: &[f32], volts_in: &mut [f32]) -> Result<(), ComediError> {
        for (i, (r, v)) in self.outs.iter().zip(volts_out).enumerate() {
            self.plan
                .set_output(i, from_phys(f64::from(*v), &r.range, r.maxdata));
        }
        let mut list = self.plan.as_list();
        let t0 = Instant::now();
        // SAFETY: the list's pointers are valid (the plan owns them) for the call.
        let done = unsafe { ffi::comedi_do_insnlist(self.dev.it, &mut list) };
        self.last_insn_ns = t0.elapsed().as_nanos() as u64;
        let want = self.plan.insns().len();
        if done < 0 || done as usize != want {
            return Err(ComediError::Exchange {
                device: self.dev.path.clone(),
                done,
                want,
                message: last_error(),
            });
        }
        for (i, (r, v)) in self.ins.iter().zip(volts_in.iter_mut()).enumerate() {
            *v = to_phys(self.plan.input(i), &r.range, r.maxdata) as f32;
        }
        Ok(())
    }
}

impl Drop for ComediIo {
    fn drop(&mut self) {
        let safe = std::mem::take(&mut self.safe);
        let mut sink = vec![0f32; self.ins.len()];
        if let Err(e) = self.exchange(&safe, &mut sink) {
            eprintln!("warning: could not write the safe output values before closing: {e}");
        }
    }
}

/// An open device and its description: the [`crate::daq::Daq`] of hydrohil-rt's
/// `backend = "comedi"` board. Conversion is libcomedi's own
/// (`comedi_to_phys`/`comedi_from_phys`).
pub struct ComediDaq {
    dev: Device,
    info: BoardInfo,
}

impl ComediDaq {
    /// Opens `path` and reads its description.
    pub fn open(path: &str) -> Result<Self, ComediError> {
        let dev = Device::open(path)?;
        let info = dev.info();
        Ok(Self { dev, info })
    }
}

impl crate::daq::Daq for ComediDaq {
    fn info(&self) -> &BoardInfo {
        &self.info
    }

    fn do_insnlist(&mut self, plan: &mut InsnPlan) -> Result<usize, i32> {
        let mut list = plan.as_list();
        // SAFETY: the list's pointers point into the plan, alive and unborrowed for the call.
        let done = unsafe { ffi::comedi_do_insnlist(self.dev.it, &mut list) };
        if done < 0 {
            // SAFETY: no arguments.
            Err(unsafe { ffi::comedi_errno() })
        } else {
            Ok(done as usize)
        }
    }

    fn to_phys(&self, code: Lsampl, range: &ComediRange, maxdata: Lsampl) -> f64 {
        to_phys(code, range, maxdata)
    }

    fn from_phys(&self, value: f64, range: &ComediRange, maxdata: Lsampl) -> Lsampl {
        from_phys(value, range, maxdata)
    }

    fn strerror(&self, errno: i32) -> String {
        // SAFETY: comedi_strerror returns a static string for any errno.
        unsafe {
            let p = ffi::comedi_strerror(errno);
            if p.is_null() {
                format!("errno {errno}")
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        }
    }
}
