//! The FMU's C API, in process: arbitrary sequences of FMI 2 or FMI 3 calls — setters and
//! getters of every type with arbitrary references and values, the lifecycle in any order,
//! doStep with arbitrary times, FMU states — on one instance per version, reset before
//! each input (the instance's stability-estimate cache makes repeated initialisations
//! cheap; everything else starts afresh).
//!
//! Invariants, beyond "no panic" (a panic inside the library is caught at the C boundary
//! and becomes an Error status; the logged "internal error" fails the target):
//! - every Error status is explained: at least one message with status Error is logged by
//!   the call that returned it;
//! - after an OK `exitInitializationMode` or `doStep`, every output is finite (no NaN state
//!   after OK statuses), and time is the last communication point plus the step;
//! - no status other than OK, Warning or Error; Warning only from doStep.

#![no_main]

use arbitrary::Arbitrary;
use hydrohil_fmu::{FmiVersion, fmi2, fmi3, vars};
use libfuzzer_sys::fuzz_target;
use std::ffi::{CString, c_char, c_int, c_void};
use std::sync::Mutex;

#[derive(Arbitrary, Debug)]
enum Op {
    SetReal(Vec<(Ref, Val)>),
    GetReal(Vec<Ref>),
    SetInt(Vec<(Ref, i32)>),
    GetInt(Vec<Ref>),
    SetBool(Vec<(Ref, u8)>),
    GetBool(Vec<Ref>),
    /// FMI 3 only: nValues != nValueReferences.
    SetRealMismatch(Ref, u8),
    NoVars(u8, bool, u8),
    EnterInit(Val),
    ExitInit,
    DoStep(Val, Step),
    Terminate,
    Reset,
    GetState,
    SetState(u8),
    FreeState(u8),
}

/// A value reference: mostly the FMU's own.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Ref {
    Known(u8),
    Any(u32),
}

/// A number: mostly ordinary, sometimes anything.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Val {
    Small(i8),
    Unit(u16),
    Bits(u64),
}

impl Val {
    fn get(self) -> f64 {
        match self {
            Val::Small(k) => f64::from(k) * 0.125,
            Val::Unit(u) => f64::from(u) / 65535.0,
            Val::Bits(b) => f64::from_bits(b),
        }
    }
}

/// A communication step, bounded so that one input stays fast.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Step {
    /// k internal steps of the default 0.5 ms.
    Multiple(u8),
    /// Up to 10 ms.
    Fraction(u16),
    /// Anything (negative, NaN, huge: refused; bounded below).
    Bits(u64),
}

impl Step {
    fn get(self) -> f64 {
        match self {
            Step::Multiple(k) => f64::from(k % 40) * 5e-4,
            Step::Fraction(u) => f64::from(u) / 65535.0 * 0.01,
            Step::Bits(b) => {
                let x = f64::from_bits(b);
                if x.is_finite() && x > 0.02 { 0.02 } else { x }
            }
        }
    }
}

fn vr(r: Ref) -> u32 {
    match r {
        Ref::Known(k) => {
            let v = vars::variables();
            v[k as usize % v.len()].vr
        }
        Ref::Any(x) => x,
    }
}

/// Messages logged since the last check: (status, text).
static LOG: Mutex<Vec<(c_int, String)>> = Mutex::new(Vec::new());

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        unsafe { std::ffi::CStr::from_ptr(p) }
            .to_string_lossy()
            .into_owned()
    }
}

/// FMI 2's logger is variadic; the FMU always passes "%s" and one string, which on x86-64
/// arrive in the registers of this six-argument function.
extern "C" fn log2(
    _: *mut c_void,
    _: *const c_char,
    s: c_int,
    _: *const c_char,
    f: *const c_char,
    m: *const c_char,
) {
    let t = unsafe { if text(f) == "%s" { text(m) } else { text(f) } };
    LOG.lock().unwrap().push((s, t));
}

extern "C" fn log3(_: *mut c_void, s: c_int, _: *const c_char, m: *const c_char) {
    LOG.lock().unwrap().push((s, unsafe { text(m) }));
}

struct Instances {
    i2: usize,
    i3: usize,
    _dir: std::path::PathBuf,
    /// The FMI 2 callbacks (valid for the instance's life, as the standard asks; kept here
    /// so that LeakSanitizer sees them referenced).
    _cb: usize,
}

fn instances() -> &'static Instances {
    static I: std::sync::OnceLock<Instances> = std::sync::OnceLock::new();
    I.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("hydrohil-fuzz-fmu-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cfg =
            hydrohil_fmu::FmuConfig::from_params(&Default::default(), hydrohil_fmu::DEFAULT_STEP).unwrap();
        let t2 = hydrohil_fmu::token(FmiVersion::Fmi2, &cfg);
        let t3 = hydrohil_fmu::token(FmiVersion::Fmi3, &cfg);
        let d2 = dir.join("r2");
        let d3 = dir.join("r3");
        for (d, t) in [(&d2, &t2), (&d3, &t3)] {
            std::fs::create_dir_all(d).unwrap();
            std::fs::write(d.join(vars::START_VALUES_FILE), vars::start_values_text(&cfg, t)).unwrap();
        }
        // lives as long as the process, like the instance that keeps a copy of it
        let cb: &'static fmi2::CallbackFunctions = Box::leak(Box::new(fmi2::CallbackFunctions {
            logger: Some(unsafe { std::mem::transmute::<*const c_void, Logger2>(log2 as *const c_void) }),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        }));
        let name = CString::new("fuzz").unwrap();
        let g2 = CString::new(t2).unwrap();
        let u2 = CString::new(format!("file://{}/", d2.display())).unwrap();
        let i2 = unsafe { fmi2::fmi2Instantiate(name.as_ptr(), 1, g2.as_ptr(), u2.as_ptr(), cb, 0, 0) };
        assert!(!i2.is_null());
        let g3 = CString::new(t3).unwrap();
        let p3 = CString::new(format!("{}/", d3.display())).unwrap();
        let i3 = unsafe {
            fmi3::fmi3InstantiateCoSimulation(
                name.as_ptr(),
                g3.as_ptr(),
                p3.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(log3),
                std::ptr::null(),
            )
        };
        assert!(!i3.is_null());
        Instances {
            i2: i2 as usize,
            i3: i3 as usize,
            _dir: dir,
            _cb: cb as *const fmi2::CallbackFunctions as usize,
        }
    })
}

type Logger2 = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

const OK: c_int = 0;
const WARNING: c_int = 1;
const ERROR: c_int = 3;

/// Outputs, read in one call; panics unless all are finite.
fn outputs_finite(v3: bool, c: *mut c_void, after: &str) {
    let outs: Vec<u32> = vars::variables()
        .iter()
        .filter(|v| matches!(v.role, vars::Role::Output(_)))
        .map(|v| v.vr)
        .collect();
    let mut x = vec![f64::NAN; outs.len()];
    let s = unsafe {
        if v3 {
            fmi3::fmi3GetFloat64(c, outs.as_ptr(), outs.len(), x.as_mut_ptr(), x.len())
        } else {
            fmi2::fmi2GetReal(c, outs.as_ptr(), outs.len(), x.as_mut_ptr())
        }
    };
    assert_eq!(s, OK, "outputs after an OK {after}: {:?}", LOG.lock().unwrap());
    assert!(
        x.iter().all(|v| v.is_finite()),
        "non-finite output after an OK {after}: {x:?}"
    );
}

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let Ok(ops) = Vec::<Op>::arbitrary_take_rest(arbitrary::Unstructured::new(rest)) else {
        return;
    };
    let v3 = sel & 1 == 1;
    let inst = instances();
    let c = (if v3 { inst.i3 } else { inst.i2 }) as *mut c_void;
    let reset = unsafe {
        if v3 {
            fmi3::fmi3Reset(c)
        } else {
            fmi2::fmi2Reset(c)
        }
    };
    assert_eq!(reset, OK);
    LOG.lock().unwrap().clear();
    let mut states: Vec<*mut c_void> = Vec::new();
    let mut steps = 0;
    for op in ops.into_iter().take(64) {
        let mut what = "";
        let s: c_int = unsafe {
            match &op {
                Op::SetReal(xs) => {
                    let r: Vec<u32> = xs.iter().map(|p| vr(p.0)).collect();
                    let v: Vec<f64> = xs.iter().map(|p| p.1.get()).collect();
                    if v3 {
                        fmi3::fmi3SetFloat64(c, r.as_ptr(), r.len(), v.as_ptr(), v.len())
                    } else {
                        fmi2::fmi2SetReal(c, r.as_ptr(), r.len(), v.as_ptr())
                    }
                }
                Op::GetReal(rs) => {
                    let r: Vec<u32> = rs.iter().map(|&p| vr(p)).collect();
                    let mut v = vec![0.0; r.len()];
                    if v3 {
                        fmi3::fmi3GetFloat64(c, r.as_ptr(), r.len(), v.as_mut_ptr(), v.len())
                    } else {
                        fmi2::fmi2GetReal(c, r.as_ptr(), r.len(), v.as_mut_ptr())
                    }
                }
                Op::SetInt(xs) => {
                    let r: Vec<u32> = xs.iter().map(|p| vr(p.0)).collect();
                    let v: Vec<i32> = xs.iter().map(|p| p.1).collect();
                    if v3 {
                        fmi3::fmi3SetInt32(c, r.as_ptr(), r.len(), v.as_ptr(), v.len())
                    } else {
                        fmi2::fmi2SetInteger(c, r.as_ptr(), r.len(), v.as_ptr())
                    }
                }
                Op::GetInt(rs) => {
                    let r: Vec<u32> = rs.iter().map(|&p| vr(p)).collect();
                    let mut v = vec![0; r.len()];
                    if v3 {
                        fmi3::fmi3GetInt32(c, r.as_ptr(), r.len(), v.as_mut_ptr(), v.len())
                    } else {
                        fmi2::fmi2GetInteger(c, r.as_ptr(), r.len(), v.as_mut_ptr())
                    }
                }
                Op::SetBool(xs) => {
                    let r: Vec<u32> = xs.iter().map(|p| vr(p.0)).collect();
                    if v3 {
                        let v: Vec<u8> = xs.iter().map(|p| p.1).collect();
                        fmi3::fmi3SetBoolean(c, r.as_ptr(), r.len(), v.as_ptr(), v.len())
                    } else {
                        let v: Vec<c_int> = xs.iter().map(|p| c_int::from(p.1)).collect();
                        fmi2::fmi2SetBoolean(c, r.as_ptr(), r.len(), v.as_ptr())
                    }
                }
                Op::GetBool(rs) => {
                    let r: Vec<u32> = rs.iter().map(|&p| vr(p)).collect();
                    if v3 {
                        let mut v = vec![0u8; r.len()];
                        fmi3::fmi3GetBoolean(c, r.as_ptr(), r.len(), v.as_mut_ptr(), v.len())
                    } else {
                        let mut v = vec![0; r.len()];
                        fmi2::fmi2GetBoolean(c, r.as_ptr(), r.len(), v.as_mut_ptr())
                    }
                }
                Op::SetRealMismatch(r, n) => {
                    if !v3 {
                        continue;
                    }
                    let r = [vr(*r)];
                    let v = vec![0.5; usize::from(*n % 4)];
                    fmi3::fmi3SetFloat64(c, r.as_ptr(), 1, v.as_ptr(), v.len())
                }
                Op::NoVars(which, set, n) => {
                    let r: Vec<u32> = (0..u32::from(*n % 3)).collect();
                    let mut buf = vec![0u64; r.len()];
                    if v3 {
                        type Any3 =
                            unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut u64, usize) -> c_int;
                        let fs: [(Any3, Any3); 3] = [
                            (
                                std::mem::transmute(fmi3::fmi3GetInt8 as *const ()),
                                std::mem::transmute(fmi3::fmi3SetInt8 as *const ()),
                            ),
                            (
                                std::mem::transmute(fmi3::fmi3GetUInt64 as *const ()),
                                std::mem::transmute(fmi3::fmi3SetUInt64 as *const ()),
                            ),
                            (
                                std::mem::transmute(fmi3::fmi3GetString as *const ()),
                                std::mem::transmute(fmi3::fmi3SetString as *const ()),
                            ),
                        ];
                        let (g, s) = fs[usize::from(*which) % 3];
                        (if *set { s } else { g })(c, r.as_ptr(), r.len(), buf.as_mut_ptr(), r.len())
                    } else {
                        let mut p = vec![std::ptr::null::<c_char>(); r.len()];
                        if *set {
                            fmi2::fmi2SetString(c, r.as_ptr(), r.len(), p.as_ptr())
                        } else {
                            fmi2::fmi2GetString(c, r.as_ptr(), r.len(), p.as_mut_ptr())
                        }
                    }
                }
                Op::EnterInit(t0) => {
                    if v3 {
                        fmi3::fmi3EnterInitializationMode(c, false, 0.0, t0.get(), false, 0.0)
                    } else {
                        let s = fmi2::fmi2SetupExperiment(c, 0, 0.0, t0.get(), 0, 0.0);
                        if s != OK {
                            s
                        } else {
                            fmi2::fmi2EnterInitializationMode(c)
                        }
                    }
                }
                Op::ExitInit => {
                    what = "exitInitializationMode";
                    if v3 {
                        fmi3::fmi3ExitInitializationMode(c)
                    } else {
                        fmi2::fmi2ExitInitializationMode(c)
                    }
                }
                Op::DoStep(t, h) => {
                    steps += 1;
                    if steps > 16 {
                        continue;
                    }
                    what = "doStep";
                    let (t, h) = (t.get(), h.get());
                    let s = if v3 {
                        let (mut a, mut b, mut e, mut last) = (true, true, true, f64::NAN);
                        let s = fmi3::fmi3DoStep(c, t, h, true, &mut a, &mut b, &mut e, &mut last);
                        if s <= WARNING {
                            assert!(!a && !b && !e);
                            assert_eq!(last, t + h);
                        }
                        s
                    } else {
                        fmi2::fmi2DoStep(c, t, h, 1)
                    };
                    if s <= WARNING {
                        let mut now = f64::NAN;
                        let r = [0u32];
                        let g = if v3 {
                            fmi3::fmi3GetFloat64(c, r.as_ptr(), 1, &mut now, 1)
                        } else {
                            fmi2::fmi2GetReal(c, r.as_ptr(), 1, &mut now)
                        };
                        assert_eq!(g, OK);
                        assert_eq!(now, t + h, "time after doStep({t}, {h})");
                    }
                    s
                }
                Op::Terminate => {
                    if v3 {
                        fmi3::fmi3Terminate(c)
                    } else {
                        fmi2::fmi2Terminate(c)
                    }
                }
                Op::Reset => {
                    if v3 {
                        fmi3::fmi3Reset(c)
                    } else {
                        fmi2::fmi2Reset(c)
                    }
                }
                Op::GetState => {
                    let mut st = std::ptr::null_mut();
                    let s = if v3 {
                        fmi3::fmi3GetFMUState(c, &mut st)
                    } else {
                        fmi2::fmi2GetFMUstate(c, &mut st)
                    };
                    if s == OK {
                        assert!(!st.is_null());
                        states.push(st);
                    }
                    s
                }
                Op::SetState(k) => {
                    if states.is_empty() {
                        continue;
                    }
                    let st = states[usize::from(*k) % states.len()];
                    if v3 {
                        fmi3::fmi3SetFMUState(c, st)
                    } else {
                        fmi2::fmi2SetFMUstate(c, st)
                    }
                }
                Op::FreeState(k) => {
                    if states.is_empty() {
                        continue;
                    }
                    let mut st = states.swap_remove(usize::from(*k) % states.len());
                    let s = if v3 {
                        fmi3::fmi3FreeFMUState(c, &mut st)
                    } else {
                        fmi2::fmi2FreeFMUstate(c, &mut st)
                    };
                    assert!(st.is_null());
                    s
                }
            }
        };
        let log: Vec<(c_int, String)> = std::mem::take(&mut *LOG.lock().unwrap());
        assert!(
            log.iter().all(|m| !m.1.contains("internal error")),
            "a panic inside the FMU: {op:?}: {log:?}"
        );
        assert!(matches!(s, OK | WARNING | ERROR), "status {s} from {op:?}");
        if s == ERROR {
            assert!(
                log.iter().any(|m| m.0 == ERROR && !m.1.is_empty()),
                "an unexplained Error from {op:?}"
            );
        }
        if s == WARNING {
            assert_eq!(what, "doStep", "Warning from {op:?}: {log:?}");
        }
        if s == OK && !what.is_empty() {
            outputs_finite(v3, c, what);
        }
        LOG.lock().unwrap().clear();
    }
    for mut st in states {
        unsafe {
            if v3 {
                fmi3::fmi3FreeFMUState(c, &mut st);
            } else {
                fmi2::fmi2FreeFMUstate(c, &mut st);
            }
        }
    }
});
