//! The C side, written by hand from `/usr/include/comedi.h` and `comedilib.h` (Comedi
//! 0.11/0.12). The layouts are checked against the headers by `tests/layout.rs` (it
//! compiles a small C program printing `sizeof`/`offsetof`) when a C compiler and the
//! headers are present.

#[cfg(feature = "comedi")]
use std::os::raw::c_char;
use std::os::raw::{c_double, c_int, c_uint};

/// `lsampl_t`: a raw converter code.
pub type Lsampl = c_uint;

/// `struct comedi_insn_struct`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ComediInsn {
    /// `INSN_READ`, `INSN_WRITE`, ….
    pub insn: c_uint,
    /// Length of `data`.
    pub n: c_uint,
    /// Samples read or to write.
    pub data: *mut Lsampl,
    /// Subdevice index.
    pub subdev: c_uint,
    /// `CR_PACK(channel, range, aref)`.
    pub chanspec: c_uint,
    /// Reserved.
    pub unused: [c_uint; 3],
}

/// `struct comedi_insnlist_struct`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ComediInsnlist {
    /// Number of instructions.
    pub n_insns: c_uint,
    /// The instructions.
    pub insns: *mut ComediInsn,
}

/// `comedi_range` (comedilib.h).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComediRange {
    /// Physical value of code 0.
    pub min: c_double,
    /// Physical value of code `maxdata`.
    pub max: c_double,
    /// `UNIT_volt`, `UNIT_mA`, `UNIT_none`.
    pub unit: c_uint,
}

/// `INSN_MASK_READ`.
pub const INSN_MASK_READ: c_uint = 0x0400_0000;
/// `INSN_MASK_WRITE`.
pub const INSN_MASK_WRITE: c_uint = 0x0800_0000;
/// `INSN_READ`: read `n` samples.
pub const INSN_READ: c_uint = INSN_MASK_READ;
/// `INSN_WRITE`: write `n` samples.
pub const INSN_WRITE: c_uint = 1 | INSN_MASK_WRITE;

/// `AREF_GROUND`: single-ended, referenced to analog ground.
pub const AREF_GROUND: c_uint = 0;
/// `AREF_COMMON`: single-ended, referenced to a common (non-referenced single-ended).
pub const AREF_COMMON: c_uint = 1;
/// `AREF_DIFF`: differential.
pub const AREF_DIFF: c_uint = 2;

/// `UNIT_volt`.
pub const UNIT_VOLT: c_uint = 0;
/// `UNIT_mA`.
pub const UNIT_MA: c_uint = 1;
/// `UNIT_none`.
pub const UNIT_NONE: c_uint = 2;

/// `COMEDI_SUBD_AI`.
pub const SUBD_AI: c_int = 1;
/// `COMEDI_SUBD_AO`.
pub const SUBD_AO: c_int = 2;

/// `COMEDI_OOR_NUMBER`: out-of-range codes convert to the range's ends, not NaN.
pub const OOR_NUMBER: c_int = 0;

/// `CR_PACK(chan, rng, aref)`.
pub const fn cr_pack(chan: u32, range: u32, aref: u32) -> c_uint {
    ((aref & 0x3) << 24) | ((range & 0xff) << 16) | (chan & 0xffff)
}

/// `comedi_t`, opaque.
#[repr(C)]
pub struct ComediT {
    _private: [u8; 0],
}

#[cfg(feature = "comedi")]
#[link(name = "comedi")]
unsafe extern "C" {
    /// `comedi_t *comedi_open(const char *fn)`.
    pub fn comedi_open(path: *const c_char) -> *mut ComediT;
    /// `int comedi_close(comedi_t *it)`.
    pub fn comedi_close(it: *mut ComediT) -> c_int;
    /// `int comedi_errno(void)`.
    pub fn comedi_errno() -> c_int;
    /// `const char *comedi_strerror(int errnum)`.
    pub fn comedi_strerror(errnum: c_int) -> *const c_char;
    /// `enum comedi_oor_behavior comedi_set_global_oor_behavior(enum comedi_oor_behavior)`.
    pub fn comedi_set_global_oor_behavior(behavior: c_int) -> c_int;
    /// `int comedi_get_n_subdevices(comedi_t *it)`.
    pub fn comedi_get_n_subdevices(it: *mut ComediT) -> c_int;
    /// `const char *comedi_get_driver_name(comedi_t *it)`.
    pub fn comedi_get_driver_name(it: *mut ComediT) -> *const c_char;
    /// `const char *comedi_get_board_name(comedi_t *it)`.
    pub fn comedi_get_board_name(it: *mut ComediT) -> *const c_char;
    /// `int comedi_get_subdevice_type(comedi_t *it, unsigned int subdevice)`.
    pub fn comedi_get_subdevice_type(it: *mut ComediT, subdevice: c_uint) -> c_int;
    /// `int comedi_get_n_channels(comedi_t *it, unsigned int subdevice)`.
    pub fn comedi_get_n_channels(it: *mut ComediT, subdevice: c_uint) -> c_int;
    /// `lsampl_t comedi_get_maxdata(comedi_t *it, unsigned int subdevice, unsigned int chan)`.
    pub fn comedi_get_maxdata(it: *mut ComediT, subdevice: c_uint, chan: c_uint) -> Lsampl;
    /// `int comedi_get_n_ranges(comedi_t *it, unsigned int subdevice, unsigned int chan)`.
    pub fn comedi_get_n_ranges(it: *mut ComediT, subdevice: c_uint, chan: c_uint) -> c_int;
    /// `comedi_range *comedi_get_range(comedi_t *it, unsigned subdevice, unsigned chan, unsigned range)`.
    pub fn comedi_get_range(
        it: *mut ComediT,
        subdevice: c_uint,
        chan: c_uint,
        range: c_uint,
    ) -> *mut ComediRange;
    /// `int comedi_do_insnlist(comedi_t *it, comedi_insnlist *il)`.
    pub fn comedi_do_insnlist(it: *mut ComediT, il: *mut ComediInsnlist) -> c_int;
    /// `double comedi_to_phys(lsampl_t data, comedi_range *rng, lsampl_t maxdata)`.
    pub fn comedi_to_phys(data: Lsampl, rng: *mut ComediRange, maxdata: Lsampl) -> c_double;
    /// `lsampl_t comedi_from_phys(double data, comedi_range *rng, lsampl_t maxdata)`.
    pub fn comedi_from_phys(data: c_double, rng: *mut ComediRange, maxdata: Lsampl) -> Lsampl;
}
