//! The FMI 3.0 co-simulation C API, hand-written (types from `fmi3PlatformTypes.h` and
//! `fmi3FunctionTypes.h`). Every function of the standard is exported; those of model
//! exchange, scheduled execution, clocks, event mode, configuration mode, derivatives and
//! state serialisation log why they are not supported and return `fmi3Error`.

use crate::instance::{Fmi3Logger, Instance, Logger, Status};
use crate::{load_start, slice, slice_mut, with_instance};
use std::ffi::{CStr, c_char, c_int, c_void};
use std::path::PathBuf;

/// `fmi3Instance`.
pub type Fmi3Instance = *mut c_void;
/// `fmi3Status`.
pub type Fmi3Status = c_int;
/// `fmi3ValueReference`.
pub type ValueReference = u32;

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

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    inst: Fmi3Instance,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    with_instance(inst, "fmi3SetDebugLogging", |i| {
        // SAFETY: n strings, by the standard.
        let Some(cats) = (unsafe { slice(categories, n) }) else {
            return i.error("fmi3SetDebugLogging: categories is null");
        };
        let mut calls = n == 0;
        for &p in cats {
            // SAFETY: NUL-terminated, by the standard.
            match unsafe { text(p) }.as_deref() {
                Some("logCalls") => calls = true,
                Some("logStatusError" | "logStatusWarning") => {}
                other => {
                    return i.error(&format!(
                        "fmi3SetDebugLogging: unknown log category {other:?} (known: logStatusWarning, logStatusError, logCalls)"
                    ));
                }
            }
        }
        i.log_calls = logging_on && calls;
        Status::Ok
    })
}

/// Logs through a bare FMI 3 callback (no instance yet).
fn log_bare(cb: Option<Fmi3Logger>, env: *mut c_void, msg: &str) {
    let inst = Instance::new(
        "hydrohil",
        Logger::Fmi3(cb, env),
        false,
        crate::vars::FmuConfig::from_params(&Default::default(), crate::DEFAULT_STEP)
            .expect("the default plant is valid"),
    );
    inst.error(msg);
}

/// Model exchange is not supported: logs and returns null.
///
/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log: Option<Fmi3Logger>,
) -> Fmi3Instance {
    let _ = std::panic::catch_unwind(|| {
        log_bare(
            log,
            env,
            "fmi3InstantiateModelExchange: this FMU supports co-simulation only",
        )
    });
    std::ptr::null_mut()
}

/// Scheduled execution is not supported: logs and returns null.
///
/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log: Option<Fmi3Logger>,
    _clock_update: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> Fmi3Instance {
    let _ = std::panic::catch_unwind(|| {
        log_bare(
            log,
            env,
            "fmi3InstantiateScheduledExecution: this FMU supports co-simulation only",
        )
    });
    std::ptr::null_mut()
}

/// # Safety
/// The standard's contract for `fmi3InstantiateCoSimulation`.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const ValueReference,
    _n_required_intermediate: usize,
    env: *mut c_void,
    log: Option<Fmi3Logger>,
    _intermediate_update: *const c_void,
) -> Fmi3Instance {
    let r = std::panic::catch_unwind(|| {
        // SAFETY: NUL-terminated strings or null, by the standard.
        let name = unsafe { text(name) }.unwrap_or_else(|| "hydrohil".into());
        let token = unsafe { text(token) }.unwrap_or_default();
        let res = unsafe { text(resource_path) };
        if event_mode_used {
            log_bare(
                log,
                env,
                "fmi3InstantiateCoSimulation: this FMU has no event mode (hasEventMode=false); instantiate with eventModeUsed=false",
            );
            return std::ptr::null_mut();
        }
        let Some(res) = res else {
            log_bare(
                log,
                env,
                "fmi3InstantiateCoSimulation: no resourcePath; the start values are in the FMU's resources/ folder",
            );
            return std::ptr::null_mut();
        };
        match load_start(&PathBuf::from(res), &token) {
            Ok(cfg) => {
                let inst = Instance::new(&name, Logger::Fmi3(log, env), logging_on, cfg);
                inst.trace("fmi3InstantiateCoSimulation");
                Box::into_raw(Box::new(inst)) as Fmi3Instance
            }
            Err(m) => {
                log_bare(log, env, &format!("fmi3InstantiateCoSimulation: {m}"));
                std::ptr::null_mut()
            }
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `inst` must be null or an instance from `fmi3InstantiateCoSimulation`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(inst: Fmi3Instance) {
    if !inst.is_null() {
        let _ = std::panic::catch_unwind(|| {
            // SAFETY: we created it with Box::into_raw.
            drop(unsafe { Box::from_raw(inst as *mut Instance) });
        });
    }
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    inst: Fmi3Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> Fmi3Status {
    with_instance(inst, "fmi3EnterInitializationMode", |i| {
        i.enter_initialization(start_time)
    })
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(inst: Fmi3Instance) -> Fmi3Status {
    with_instance(inst, "fmi3ExitInitializationMode", |i| i.exit_initialization())
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(inst: Fmi3Instance) -> Fmi3Status {
    with_instance(inst, "fmi3Terminate", |i| i.terminate())
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(inst: Fmi3Instance) -> Fmi3Status {
    with_instance(inst, "fmi3Reset", |i| i.reset())
}

macro_rules! getset {
    ($get:ident, $set:ident, $t:ty, $getm:ident, $setm:ident, $to:expr, $from:expr) => {
        /// # Safety
        /// The standard's contract: `vr` holds `nvr`, `values` `n_values` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            inst: Fmi3Instance,
            vr: *const ValueReference,
            nvr: usize,
            values: *mut $t,
            n_values: usize,
        ) -> Fmi3Status {
            with_instance(inst, stringify!($get), |i| {
                if n_values != nvr {
                    return i.error(concat!(
                        stringify!($get),
                        ": all variables are scalars, nValues must equal nValueReferences"
                    ));
                }
                // SAFETY: sizes by the standard.
                let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(values, nvr) })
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
        /// The standard's contract: `vr` holds `nvr`, `values` `n_values` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            inst: Fmi3Instance,
            vr: *const ValueReference,
            nvr: usize,
            values: *const $t,
            n_values: usize,
        ) -> Fmi3Status {
            with_instance(inst, stringify!($set), |i| {
                if n_values != nvr {
                    return i.error(concat!(
                        stringify!($set),
                        ": all variables are scalars, nValues must equal nValueReferences"
                    ));
                }
                // SAFETY: sizes by the standard.
                let (Some(vrs), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice(values, nvr) })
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

getset!(
    fmi3GetFloat64,
    fmi3SetFloat64,
    f64,
    get_real,
    set_real,
    |v| v,
    |v| v
);
getset!(
    fmi3GetInt32,
    fmi3SetInt32,
    i32,
    get_integer,
    set_integer,
    |v| v,
    |v| v
);
// fmi3Boolean is C `bool`; read and written as bytes so no foreign byte can be an invalid `bool`.
getset!(
    fmi3GetBoolean,
    fmi3SetBoolean,
    u8,
    get_boolean,
    set_boolean,
    |v: bool| v as u8,
    |v: u8| v != 0
);

/// Getters and setters of types this FMU has no variables of: fine for zero values, an
/// error otherwise.
macro_rules! no_vars {
    ($get:ident, $set:ident, $t:ty, $what:literal) => {
        /// No variables of this type.
        ///
        /// # Safety
        /// The standard's contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            inst: Fmi3Instance,
            _vr: *const ValueReference,
            nvr: usize,
            _values: *mut $t,
            _n_values: usize,
        ) -> Fmi3Status {
            with_instance(inst, stringify!($get), |i| {
                i.no_variables(nvr, stringify!($get), $what)
            })
        }

        /// No variables of this type.
        ///
        /// # Safety
        /// The standard's contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            inst: Fmi3Instance,
            _vr: *const ValueReference,
            nvr: usize,
            _values: *const $t,
            _n_values: usize,
        ) -> Fmi3Status {
            with_instance(inst, stringify!($set), |i| {
                i.no_variables(nvr, stringify!($set), $what)
            })
        }
    };
}

no_vars!(fmi3GetFloat32, fmi3SetFloat32, f32, "Float32");
no_vars!(fmi3GetInt8, fmi3SetInt8, i8, "Int8");
no_vars!(fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8");
no_vars!(fmi3GetInt16, fmi3SetInt16, i16, "Int16");
no_vars!(fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16");
no_vars!(fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32");
no_vars!(fmi3GetInt64, fmi3SetInt64, i64, "Int64");
no_vars!(fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64");
no_vars!(fmi3GetString, fmi3SetString, *const c_char, "String");

/// No Binary variables.
///
/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBinary(
    inst: Fmi3Instance,
    _vr: *const ValueReference,
    nvr: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n_values: usize,
) -> Fmi3Status {
    with_instance(inst, "fmi3GetBinary", |i| {
        i.no_variables(nvr, "fmi3GetBinary", "Binary")
    })
}

/// No Binary variables.
///
/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBinary(
    inst: Fmi3Instance,
    _vr: *const ValueReference,
    nvr: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n_values: usize,
) -> Fmi3Status {
    with_instance(inst, "fmi3SetBinary", |i| {
        i.no_variables(nvr, "fmi3SetBinary", "Binary")
    })
}

/// # Safety
/// The standard's contract: `state` points to a state pointer (null or from us).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(inst: Fmi3Instance, state: *mut *mut c_void) -> Fmi3Status {
    // SAFETY: forwarded under the same contract.
    with_instance(inst, "fmi3GetFMUState", |i| unsafe {
        crate::instance::get_fmu_state(i, state, "fmi3GetFMUState")
    })
}

/// # Safety
/// The standard's contract: `state` is a snapshot from `fmi3GetFMUState`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(inst: Fmi3Instance, state: *mut c_void) -> Fmi3Status {
    // SAFETY: forwarded under the same contract.
    with_instance(inst, "fmi3SetFMUState", |i| unsafe {
        crate::instance::set_fmu_state(i, state, "fmi3SetFMUState")
    })
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(inst: Fmi3Instance, state: *mut *mut c_void) -> Fmi3Status {
    // SAFETY: forwarded under the same contract.
    with_instance(inst, "fmi3FreeFMUState", |_| unsafe {
        crate::instance::free_fmu_state(state)
    })
}

/// # Safety
/// The standard's contract.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    inst: Fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    with_instance(inst, "fmi3DoStep", |i| {
        let s = i.do_step(current_communication_point, communication_step_size);
        // SAFETY: output arguments, written only where given.
        unsafe {
            for p in [event_handling_needed, terminate_simulation, early_return] {
                if !p.is_null() {
                    *p = false;
                }
            }
            if !last_successful_time.is_null() {
                *last_successful_time = i.d_time();
            }
        }
        s
    })
}

macro_rules! unsupported {
    ($name:ident, $msg:literal, ($($arg:ident : $t:ty),*)) => {
        /// Not supported: logs why and returns `fmi3Error`.
        ///
        /// # Safety
        /// The standard's contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(inst: Fmi3Instance, $($arg: $t),*) -> Fmi3Status {
            $(let _ = $arg;)*
            with_instance(inst, stringify!($name), |i| i.error(concat!(stringify!($name), ": ", $msg)))
        }
    };
}

type P = *const c_void;
type M = *mut c_void;

unsupported!(
    fmi3EnterEventMode,
    "this FMU has no event mode (hasEventMode=false)",
    ()
);
unsupported!(
    fmi3EnterStepMode,
    "step mode follows exitInitializationMode directly (no event mode)",
    ()
);
unsupported!(
    fmi3EnterConfigurationMode,
    "this FMU has no structural parameters",
    ()
);
unsupported!(
    fmi3ExitConfigurationMode,
    "this FMU has no structural parameters",
    ()
);
unsupported!(fmi3GetClock, "this FMU has no clocks", (_v: P, _n: usize, _x: M));
unsupported!(fmi3SetClock, "this FMU has no clocks", (_v: P, _n: usize, _x: P));
unsupported!(fmi3GetNumberOfVariableDependencies,
    "not provided; see <ModelStructure> in modelDescription.xml (outputs have no direct feedthrough)",
    (_vr: ValueReference, _n: *mut usize));
unsupported!(fmi3GetVariableDependencies,
    "not provided; see <ModelStructure> in modelDescription.xml (outputs have no direct feedthrough)",
    (_vr: ValueReference, _a: M, _b: M, _c: M, _d: M, _n: usize));
unsupported!(fmi3SerializedFMUStateSize, "FMU states cannot be serialised (canSerializeFMUState=false)",
    (_s: M, _size: *mut usize));
unsupported!(fmi3SerializeFMUState, "FMU states cannot be serialised (canSerializeFMUState=false)",
    (_s: M, _b: M, _size: usize));
unsupported!(fmi3DeserializeFMUState, "FMU states cannot be serialised (canSerializeFMUState=false)",
    (_b: P, _size: usize, _s: M));
unsupported!(fmi3GetDirectionalDerivative, "not provided (providesDirectionalDerivatives=false)",
    (_u: P, _nu: usize, _k: P, _nk: usize, _s: P, _ns: usize, _o: M, _no: usize));
unsupported!(fmi3GetAdjointDerivative, "not provided (providesAdjointDerivatives=false)",
    (_u: P, _nu: usize, _k: P, _nk: usize, _s: P, _ns: usize, _o: M, _no: usize));
unsupported!(fmi3GetIntervalDecimal, "this FMU has no clocks", (_v: P, _n: usize, _a: M, _b: M));
unsupported!(fmi3GetIntervalFraction, "this FMU has no clocks", (_v: P, _n: usize, _a: M, _b: M, _c: M));
unsupported!(fmi3GetShiftDecimal, "this FMU has no clocks", (_v: P, _n: usize, _a: M));
unsupported!(fmi3GetShiftFraction, "this FMU has no clocks", (_v: P, _n: usize, _a: M, _b: M));
unsupported!(fmi3SetIntervalDecimal, "this FMU has no clocks", (_v: P, _n: usize, _a: P));
unsupported!(fmi3SetIntervalFraction, "this FMU has no clocks", (_v: P, _n: usize, _a: P, _b: P));
unsupported!(fmi3SetShiftDecimal, "this FMU has no clocks", (_v: P, _n: usize, _a: P));
unsupported!(fmi3SetShiftFraction, "this FMU has no clocks", (_v: P, _n: usize, _a: P, _b: P));
unsupported!(fmi3EvaluateDiscreteStates, "this FMU has no event mode", ());
unsupported!(fmi3UpdateDiscreteStates, "this FMU has no event mode",
    (_a: M, _b: M, _c: M, _d: M, _e: M, _f: M));
unsupported!(fmi3EnterContinuousTimeMode, "model exchange is not supported", ());
unsupported!(fmi3CompletedIntegratorStep, "model exchange is not supported", (_a: bool, _b: M, _c: M));
unsupported!(fmi3SetTime, "model exchange is not supported", (_t: f64));
unsupported!(fmi3SetContinuousStates, "model exchange is not supported", (_x: P, _n: usize));
unsupported!(fmi3GetContinuousStateDerivatives, "model exchange is not supported", (_x: M, _n: usize));
unsupported!(fmi3GetEventIndicators, "model exchange is not supported", (_x: M, _n: usize));
unsupported!(fmi3GetContinuousStates, "model exchange is not supported", (_x: M, _n: usize));
unsupported!(fmi3GetNominalsOfContinuousStates, "model exchange is not supported", (_x: M, _n: usize));
unsupported!(fmi3GetNumberOfEventIndicators, "model exchange is not supported", (_n: *mut usize));
unsupported!(fmi3GetNumberOfContinuousStates, "model exchange is not supported", (_n: *mut usize));
unsupported!(fmi3GetOutputDerivatives, "no output derivatives (maxOutputDerivativeOrder=0)",
    (_v: P, _n: usize, _o: P, _x: M, _nx: usize));
unsupported!(fmi3ActivateModelPartition, "scheduled execution is not supported",
    (_clock: ValueReference, _t: f64));
