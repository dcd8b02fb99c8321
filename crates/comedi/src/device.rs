//! A Comedi device through libcomedi (feature `comedi`): open, probe, convert, exchange.

use std::ffi::{CStr, CString};
use thiserror::Error;

use crate::ffi::{self, ComediRange, ComediT, Lsampl, SUBD_AI, SUBD_AO};
use crate::plan::{BoardInfo, InsnPlan, SubdeviceInfo};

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
