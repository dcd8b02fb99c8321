//! The FMI 2.0 co-simulation C API, hand-written (types from `fmi2TypesPlatform.h` and
//! `fmi2FunctionTypes.h`). Every function is exported; the ones this FMU does not support
//! (string variables, directional derivatives, input interpolation, asynchronous steps,
//! state serialisation) log why and return `fmi2Error`.

use crate::instance::{Fmi2Logger, Instance, Logger, Status};
use crate::{load_start, slice, slice_mut, with_instance};
use std::ffi::{CStr, c_char, c_int, c_uint, c_void};
use std::path::PathBuf;

/// `fmi2Component`.
pub type Component = *mut c_void;
/// `fmi2Status`.
pub type Fmi2Status = c_int;
/// `fmi2Boolean`.
pub type Fmi2Boolean = c_int;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// The logger.
    pub logger: Option<Fmi2Logger>,
    /// `allocateMemory` (unused: `canNotUseMemoryManagementFunctions`).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (unused: no asynchronous steps).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// The environment passed back to the logger.
    pub component_environment: *mut c_void,
}

/// `fmi2CoSimulation`.
const FMI2_COSIMULATION: c_int = 1;

/// # Safety
/// `s` must be null or a NUL-terminated string.
unsafe fn text(s: *const c_char) -> Option<String> {
    if s.is_null() {
        None
    } else {
        // SAFETY: by the caller's contract.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
    }
}

/// A `file:` URI as a path (percent-decoded).
pub fn uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        r.strip_prefix("localhost").unwrap_or(r)
    } else {
        uri.strip_prefix("file:")?
    };
    if !rest.starts_with('/') {
        return None;
    }
    let b = rest.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    use std::os::unix::ffi::OsStringExt;
    Some(PathBuf::from(std::ffi::OsString::from_vec(out)))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The standard's contract for `fmi2Instantiate`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Component {
    let r = std::panic::catch_unwind(|| {
        // SAFETY: the importer passes a valid callback struct or null.
        let Some(f) = (unsafe { functions.as_ref() }) else {
            return std::ptr::null_mut();
        };
        // SAFETY: NUL-terminated strings or null, by the standard.
        let name = unsafe { text(instance_name) }.unwrap_or_else(|| "hydrohil".into());
        let guid = unsafe { text(guid) }.unwrap_or_default();
        let res = unsafe { text(resource_location) };
        let logger = Logger::Fmi2(f.logger, f.component_environment);
        let cfg = crate::vars::FmuConfig::from_params(&Default::default(), crate::DEFAULT_STEP)
            .expect("the default plant is valid");
        let inst = Instance::new(&name, logger, logging_on != 0, cfg);
        if fmu_type != FMI2_COSIMULATION {
            inst.error(
                "fmi2Instantiate: this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)",
            );
            return std::ptr::null_mut();
        }
        let Some(res) = res else {
            inst.error("fmi2Instantiate: no fmuResourceLocation; the start values are in the FMU's resources/ folder");
            return std::ptr::null_mut();
        };
        let Some(dir) = uri_to_path(&res) else {
            inst.error(&format!(
                "fmi2Instantiate: fmuResourceLocation {res:?} is not a file: URI of a local folder"
            ));
            return std::ptr::null_mut();
        };
        match load_start(&dir, &guid) {
            Ok(cfg) => {
                let inst = Instance::new(
                    &name,
                    Logger::Fmi2(f.logger, f.component_environment),
                    logging_on != 0,
                    cfg,
                );
                inst.trace("fmi2Instantiate");
                Box::into_raw(Box::new(inst)) as Component
            }
            Err(m) => {
                inst.error(&format!("fmi2Instantiate: {m}"));
                std::ptr::null_mut()
            }
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` must be null or an instance from `fmi2Instantiate`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    if !c.is_null() {
        let _ = std::panic::catch_unwind(|| {
            // SAFETY: we created it with Box::into_raw.
            drop(unsafe { Box::from_raw(c as *mut Instance) });
        });
    }
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    with_instance(c, "fmi2SetDebugLogging", |i| {
        // SAFETY: n strings, by the standard.
        let Some(cats) = (unsafe { slice(categories, n) }) else {
            return i.error("fmi2SetDebugLogging: categories is null");
        };
        let mut calls = n == 0;
        for &p in cats {
            // SAFETY: NUL-terminated, by the standard.
            match unsafe { text(p) }.as_deref() {
                Some("logCalls") => calls = true,
                Some("logStatusError" | "logStatusWarning") => {}
                other => {
                    return i.error(&format!(
                        "fmi2SetDebugLogging: unknown log category {other:?} (known: logStatusWarning, logStatusError, logCalls)"
                    ));
                }
            }
        }
        i.log_calls = logging_on != 0 && calls;
        Status::Ok
    })
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: Fmi2Boolean,
    _stop_time: f64,
) -> Fmi2Status {
    with_instance(c, "fmi2SetupExperiment", |i| i.setup_experiment(start_time))
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> Fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", |i| {
        let t = i.d_time();
        i.enter_initialization(t)
    })
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> Fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", |i| i.exit_initialization())
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: Component) -> Fmi2Status {
    with_instance(c, "fmi2Terminate", |i| i.terminate())
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: Component) -> Fmi2Status {
    with_instance(c, "fmi2Reset", |i| i.reset())
}

macro_rules! getset {
    ($get:ident, $set:ident, $t:ty, $getm:ident, $setm:ident, $to:expr, $from:expr) => {
        /// # Safety
        /// The standard's contract: `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: Component,
            vr: *const ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> Fmi2Status {
            with_instance(c, stringify!($get), |i| {
                // SAFETY: nvr elements each, by the standard.
                let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
                else {
                    return i.error(concat!(stringify!($get), ": null array"));
                };
                i.each(stringify!($get), vrs, |i, r, k| {
                    vals[k] = ($to)(i.$getm(r)?);
                    Ok(())
                })
            })
        }

        /// # Safety
        /// The standard's contract: `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: Component,
            vr: *const ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> Fmi2Status {
            with_instance(c, stringify!($set), |i| {
                // SAFETY: nvr elements each, by the standard.
                let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
                else {
                    return i.error(concat!(stringify!($set), ": null array"));
                };
                i.each(stringify!($set), vrs, |i, r, k| {
                    i.$setm(r, ($from)(vals[k]))
                })
            })
        }
    };
}

getset!(fmi2GetReal, fmi2SetReal, f64, get_real, set_real, |v| v, |v| v);
getset!(
    fmi2GetInteger,
    fmi2SetInteger,
    c_int,
    get_integer,
    set_integer,
    |v| v,
    |v| v
);
getset!(
    fmi2GetBoolean,
    fmi2SetBoolean,
    Fmi2Boolean,
    get_boolean,
    set_boolean,
    |v: bool| v as Fmi2Boolean,
    |v: Fmi2Boolean| v != 0
);

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: Component,
    _vr: *const ValueReference,
    nvr: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    with_instance(c, "fmi2GetString", |i| {
        i.no_variables(nvr, "fmi2GetString", "String")
    })
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: Component,
    _vr: *const ValueReference,
    nvr: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    with_instance(c, "fmi2SetString", |i| {
        i.no_variables(nvr, "fmi2SetString", "String")
    })
}

/// # Safety
/// The standard's contract: `state` points to a state pointer (null or from us).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: forwarded under the same contract.
    with_instance(c, "fmi2GetFMUstate", |i| unsafe {
        crate::instance::get_fmu_state(i, state, "fmi2GetFMUstate")
    })
}

/// # Safety
/// The standard's contract: `state` is a snapshot from `fmi2GetFMUstate`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, state: *mut c_void) -> Fmi2Status {
    // SAFETY: forwarded under the same contract.
    with_instance(c, "fmi2SetFMUstate", |i| unsafe {
        crate::instance::set_fmu_state(i, state, "fmi2SetFMUstate")
    })
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: forwarded under the same contract.
    with_instance(c, "fmi2FreeFMUstate", |_| unsafe {
        crate::instance::free_fmu_state(state)
    })
}

macro_rules! unsupported {
    ($name:ident, $msg:literal, ($($arg:ident : $t:ty),*)) => {
        /// Not supported: logs why and returns `fmi2Error`.
        ///
        /// # Safety
        /// The standard's contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: Component, $($arg: $t),*) -> Fmi2Status {
            $(let _ = $arg;)*
            with_instance(c, stringify!($name), |i| i.error(concat!(stringify!($name), ": ", $msg)))
        }
    };
}

unsupported!(fmi2SerializedFMUstateSize, "FMU states cannot be serialised (canSerializeFMUstate=false)",
    (_s: *mut c_void, _size: *mut usize));
unsupported!(fmi2SerializeFMUstate, "FMU states cannot be serialised (canSerializeFMUstate=false)",
    (_s: *mut c_void, _b: *mut c_char, _size: usize));
unsupported!(fmi2DeSerializeFMUstate, "FMU states cannot be serialised (canSerializeFMUstate=false)",
    (_b: *const c_char, _size: usize, _s: *mut *mut c_void));
unsupported!(fmi2GetDirectionalDerivative, "not provided (providesDirectionalDerivative=false)",
    (_u: *const ValueReference, _nu: usize, _k: *const ValueReference, _nk: usize, _dk: *const f64, _du: *mut f64));
unsupported!(fmi2SetRealInputDerivatives, "inputs are held over each step (canInterpolateInputs=false)",
    (_vr: *const ValueReference, _n: usize, _o: *const c_int, _v: *const f64));
unsupported!(fmi2GetRealOutputDerivatives, "no output derivatives (maxOutputDerivativeOrder=0)",
    (_vr: *const ValueReference, _n: usize, _o: *const c_int, _v: *mut f64));
unsupported!(
    fmi2CancelStep,
    "doStep always completes synchronously; nothing to cancel",
    ()
);
unsupported!(fmi2GetStatus, "doStep always completes synchronously; no pending status",
    (_k: c_int, _v: *mut c_int));
unsupported!(fmi2GetIntegerStatus, "no integer status is provided", (_k: c_int, _v: *mut c_int));
unsupported!(fmi2GetStringStatus, "doStep always completes synchronously; no pending status",
    (_k: c_int, _v: *mut *const c_char));

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, "fmi2DoStep", |i| {
        i.do_step(current_communication_point, communication_step_size)
    })
}

/// `fmi2LastSuccessfulTime` (the only real status): the FMU's time.
///
/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: c_int, value: *mut f64) -> Fmi2Status {
    with_instance(c, "fmi2GetRealStatus", |i| {
        if kind != 2 || value.is_null() {
            return i.error("fmi2GetRealStatus: only fmi2LastSuccessfulTime is provided");
        }
        // SAFETY: checked non-null.
        unsafe { *value = i.d_time() };
        Status::Ok
    })
}

/// `fmi2Terminated`: always false (the FMU never ends a simulation by itself).
///
/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, "fmi2GetBooleanStatus", |i| {
        if kind != 3 || value.is_null() {
            return i.error("fmi2GetBooleanStatus: only fmi2Terminated is provided");
        }
        // SAFETY: checked non-null.
        unsafe { *value = 0 };
        Status::Ok
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris() {
        assert_eq!(
            uri_to_path("file:///tmp/a%20b/res"),
            Some(PathBuf::from("/tmp/a b/res"))
        );
        assert_eq!(uri_to_path("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(
            uri_to_path("file://localhost/tmp/x/"),
            Some(PathBuf::from("/tmp/x/"))
        );
        assert_eq!(uri_to_path("http://x/y"), None);
    }
}
