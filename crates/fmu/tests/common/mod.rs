//! Loads the embedded FMU library with libloading and drives its FMI 2 and FMI 3 C APIs.
#![allow(dead_code)]

use hydrohil_fmu::{FmiVersion, FmuConfig, vars};
use libloading::{Library, Symbol};
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

/// The library, written once per test process from the bytes `hydrohil fmu` embeds.
pub fn library() -> &'static Library {
    static LIB: OnceLock<(tempfile::TempDir, Library)> = OnceLock::new();
    &LIB.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("hydrohil_scara.so");
        let bytes = hydrohil_fmu::library_bytes();
        assert!(!bytes.is_empty(), "no FMU library embedded");
        std::fs::write(&path, bytes).unwrap();
        // SAFETY: our own library; its initialisers are Rust's (none with side effects).
        let lib = unsafe { Library::new(&path) }.unwrap();
        (dir, lib)
    })
    .1
}

pub fn sym<T: Copy>(name: &str) -> T {
    let n = CString::new(name).unwrap();
    // SAFETY: the caller names the symbol with its C signature as T.
    let s: Symbol<T> =
        unsafe { library().get(n.as_bytes_with_nul()) }.unwrap_or_else(|e| panic!("symbol {name}: {e}"));
    *s
}

/// The value reference of a variable.
pub fn vr(name: &str) -> u32 {
    vars::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// A resources folder with the start values of `cfg`; returns it and the token.
pub fn resources(version: FmiVersion, cfg: &FmuConfig) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let token = hydrohil_fmu::token(version, cfg);
    std::fs::write(
        dir.path().join(vars::START_VALUES_FILE),
        vars::start_values_text(cfg, &token),
    )
    .unwrap();
    (dir, token)
}

pub fn default_cfg() -> FmuConfig {
    let p = hydrohil_config::load_plant(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../plants/scara.toml"),
        &[],
    )
    .unwrap();
    FmuConfig::from_params(&p, hydrohil_fmu::DEFAULT_STEP).unwrap()
}

/// Messages received by a logger: (status, category, message).
pub type Log = Mutex<Vec<(i32, String, String)>>;

fn cstr(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

// ---- FMI 2 ----

#[repr(C)]
pub struct Callbacks2 {
    logger: *const c_void,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

/// The FMI 2 logger is variadic, which stable Rust cannot define. The FMU always calls it
/// with message "%s" and one string argument; on x86-64 System V a variadic call passes
/// those in the same registers as a non-variadic one, so this 6-argument function reads
/// them correctly (the suite is for x86-64 Linux, like the FMU).
extern "C" fn logger2(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    fmt: *const c_char,
    arg: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let f = cstr(fmt);
    let msg = if f == "%s" { cstr(arg) } else { f };
    log.lock().unwrap().push((status, cstr(category), msg));
}

type Inst2 = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const Callbacks2,
    c_int,
    c_int,
) -> *mut c_void;
type Fn1 = unsafe extern "C" fn(*mut c_void) -> c_int;
type Setup2 = unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> c_int;
type GetReal2 = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *mut f64) -> c_int;
type SetReal2 = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *const f64) -> c_int;
type GetInt2 = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *mut c_int) -> c_int;
type SetInt2 = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *const c_int) -> c_int;
type DoStep2 = unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int;
type State2 = unsafe extern "C" fn(*mut c_void, *mut *mut c_void) -> c_int;
type SetState2 = unsafe extern "C" fn(*mut c_void, *mut c_void) -> c_int;

/// An FMI 2 co-simulation instance.
pub struct Fmu2 {
    pub c: *mut c_void,
    pub log: Box<Log>,
    _cb: Box<Callbacks2>,
    _res: tempfile::TempDir,
}

impl Fmu2 {
    pub fn new(name: &str, cfg: &FmuConfig) -> Fmu2 {
        Self::try_new(name, cfg, None).expect("fmi2Instantiate")
    }

    pub fn try_new(name: &str, cfg: &FmuConfig, token: Option<&str>) -> Result<Fmu2, Box<Log>> {
        let (res, tok) = resources(FmiVersion::Fmi2, cfg);
        let log: Box<Log> = Box::default();
        let cb = Box::new(Callbacks2 {
            logger: logger2 as *const c_void,
            allocate: std::ptr::null(),
            free: std::ptr::null(),
            step_finished: std::ptr::null(),
            env: &*log as *const Log as *mut c_void,
        });
        let name = CString::new(name).unwrap();
        let guid = CString::new(token.unwrap_or(&tok)).unwrap();
        let uri = CString::new(format!("file://{}/", res.path().display())).unwrap();
        let f: Inst2 = sym("fmi2Instantiate");
        let c = unsafe { f(name.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &*cb, 0, 0) };
        if c.is_null() {
            return Err(log);
        }
        Ok(Fmu2 {
            c,
            log,
            _cb: cb,
            _res: res,
        })
    }

    pub fn call(&self, name: &str) -> c_int {
        let f: Fn1 = sym(name);
        unsafe { f(self.c) }
    }
    pub fn setup(&self, t0: f64) -> c_int {
        let f: Setup2 = sym("fmi2SetupExperiment");
        unsafe { f(self.c, 0, 0.0, t0, 0, 0.0) }
    }
    /// setupExperiment, enter and exit initialization mode; returns the last status.
    pub fn init(&self) -> c_int {
        assert_eq!(self.setup(0.0), 0);
        assert_eq!(self.call("fmi2EnterInitializationMode"), 0);
        self.call("fmi2ExitInitializationMode")
    }
    pub fn set(&self, name: &str, v: f64) -> c_int {
        let f: SetReal2 = sym("fmi2SetReal");
        let r = vr(name);
        unsafe { f(self.c, &r, 1, &v) }
    }
    pub fn get(&self, name: &str) -> f64 {
        let f: GetReal2 = sym("fmi2GetReal");
        let r = vr(name);
        let mut v = f64::NAN;
        assert_eq!(unsafe { f(self.c, &r, 1, &mut v) }, 0, "get {name}");
        v
    }
    pub fn get_int(&self, name: &str) -> c_int {
        let f: GetInt2 = sym("fmi2GetInteger");
        let r = vr(name);
        let mut v = 99;
        assert_eq!(unsafe { f(self.c, &r, 1, &mut v) }, 0, "get {name}");
        v
    }
    pub fn set_int(&self, name: &str, v: c_int) -> c_int {
        let f: SetInt2 = sym("fmi2SetInteger");
        let r = vr(name);
        unsafe { f(self.c, &r, 1, &v) }
    }
    pub fn do_step(&self, t: f64, h: f64) -> c_int {
        let f: DoStep2 = sym("fmi2DoStep");
        unsafe { f(self.c, t, h, 1) }
    }
    pub fn get_state(&self, s: &mut *mut c_void) -> c_int {
        let f: State2 = sym("fmi2GetFMUstate");
        unsafe { f(self.c, s) }
    }
    pub fn set_state(&self, s: *mut c_void) -> c_int {
        let f: SetState2 = sym("fmi2SetFMUstate");
        unsafe { f(self.c, s) }
    }
    pub fn free_state(&self, s: &mut *mut c_void) -> c_int {
        let f: State2 = sym("fmi2FreeFMUstate");
        unsafe { f(self.c, s) }
    }
    pub fn messages(&self) -> Vec<(i32, String, String)> {
        self.log.lock().unwrap().clone()
    }
    /// `fmi2GetReal` of several value references at once.
    pub fn get_reals(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let f: GetReal2 = sym("fmi2GetReal");
        let mut v = vec![f64::NAN; vrs.len()];
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    /// `fmi2SetReal` of several value references at once.
    pub fn set_reals(&self, vrs: &[u32], v: &[f64]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        let f: SetReal2 = sym("fmi2SetReal");
        unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }
    /// `fmi2GetInteger` of several value references at once.
    pub fn get_ints(&self, vrs: &[u32]) -> (c_int, Vec<i32>) {
        let f: GetInt2 = sym("fmi2GetInteger");
        let mut v = vec![99; vrs.len()];
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    /// `fmi2GetBoolean` of several value references at once (fmi2Boolean is a C int).
    pub fn get_bools(&self, vrs: &[u32]) -> (c_int, Vec<c_int>) {
        let f: GetInt2 = sym("fmi2GetBoolean");
        let mut v = vec![99; vrs.len()];
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    /// `fmi2SetBoolean` of several value references at once.
    pub fn set_bools(&self, vrs: &[u32], v: &[c_int]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        let f: SetInt2 = sym("fmi2SetBoolean");
        unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }
    /// `fmi2GetString` / `fmi2SetString` with `n` value references (the FMU has no String
    /// variables).
    pub fn strings(&self, set: bool, vrs: &[u32]) -> c_int {
        type Str2 = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *mut *const c_char) -> c_int;
        let mut v = vec![c"x".as_ptr(); vrs.len()];
        let f: Str2 = sym(if set { "fmi2SetString" } else { "fmi2GetString" });
        unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) }
    }
}

impl Drop for Fmu2 {
    fn drop(&mut self) {
        let f: unsafe extern "C" fn(*mut c_void) = sym("fmi2FreeInstance");
        unsafe { f(self.c) };
    }
}

// ---- FMI 3 ----

extern "C" fn logger3(env: *mut c_void, status: c_int, category: *const c_char, msg: *const c_char) {
    let log = unsafe { &*(env as *const Log) };
    log.lock().unwrap().push((status, cstr(category), cstr(msg)));
}

type Inst3 = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    bool,
    bool,
    bool,
    bool,
    *const u32,
    usize,
    *mut c_void,
    *const c_void,
    *const c_void,
) -> *mut c_void;
type Init3 = unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> c_int;
type GetF64 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> c_int;
type SetF64 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> c_int;
type GetI32 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut i32, usize) -> c_int;
type DoStep3 =
    unsafe extern "C" fn(*mut c_void, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int;

/// An FMI 3 co-simulation instance.
pub struct Fmu3 {
    pub c: *mut c_void,
    pub log: Box<Log>,
    _res: tempfile::TempDir,
}

impl Fmu3 {
    pub fn new(name: &str, cfg: &FmuConfig) -> Fmu3 {
        Self::try_new(name, cfg, None).expect("fmi3InstantiateCoSimulation")
    }

    pub fn try_new(name: &str, cfg: &FmuConfig, token: Option<&str>) -> Result<Fmu3, Box<Log>> {
        let (res, tok) = resources(FmiVersion::Fmi3, cfg);
        let log: Box<Log> = Box::default();
        let name = CString::new(name).unwrap();
        let token = CString::new(token.unwrap_or(&tok)).unwrap();
        let path = CString::new(format!("{}/", res.path().display())).unwrap();
        let f: Inst3 = sym("fmi3InstantiateCoSimulation");
        let c = unsafe {
            f(
                name.as_ptr(),
                token.as_ptr(),
                path.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                &*log as *const Log as *mut c_void,
                logger3 as *const c_void,
                std::ptr::null(),
            )
        };
        if c.is_null() {
            return Err(log);
        }
        Ok(Fmu3 { c, log, _res: res })
    }

    pub fn call(&self, name: &str) -> c_int {
        let f: Fn1 = sym(name);
        unsafe { f(self.c) }
    }
    pub fn enter_init(&self, t0: f64) -> c_int {
        let f: Init3 = sym("fmi3EnterInitializationMode");
        unsafe { f(self.c, false, 0.0, t0, false, 0.0) }
    }
    pub fn init(&self) -> c_int {
        assert_eq!(self.enter_init(0.0), 0);
        self.call("fmi3ExitInitializationMode")
    }
    pub fn set(&self, name: &str, v: f64) -> c_int {
        let f: SetF64 = sym("fmi3SetFloat64");
        let r = vr(name);
        unsafe { f(self.c, &r, 1, &v, 1) }
    }
    pub fn get(&self, name: &str) -> f64 {
        let f: GetF64 = sym("fmi3GetFloat64");
        let r = vr(name);
        let mut v = f64::NAN;
        assert_eq!(unsafe { f(self.c, &r, 1, &mut v, 1) }, 0, "get {name}");
        v
    }
    pub fn get_int(&self, name: &str) -> i32 {
        let f: GetI32 = sym("fmi3GetInt32");
        let r = vr(name);
        let mut v = 99;
        assert_eq!(unsafe { f(self.c, &r, 1, &mut v, 1) }, 0, "get {name}");
        v
    }
    pub fn do_step(&self, t: f64, h: f64) -> c_int {
        let f: DoStep3 = sym("fmi3DoStep");
        let (mut a, mut b, mut c, mut last) = (true, true, true, f64::NAN);
        let s = unsafe { f(self.c, t, h, true, &mut a, &mut b, &mut c, &mut last) };
        if s == 0 {
            assert!(!a && !b && !c);
            assert_eq!(last, t + h);
        }
        s
    }
    pub fn get_state(&self, s: &mut *mut c_void) -> c_int {
        let f: State2 = sym("fmi3GetFMUState");
        unsafe { f(self.c, s) }
    }
    pub fn set_state(&self, s: *mut c_void) -> c_int {
        let f: SetState2 = sym("fmi3SetFMUState");
        unsafe { f(self.c, s) }
    }
    pub fn free_state(&self, s: &mut *mut c_void) -> c_int {
        let f: State2 = sym("fmi3FreeFMUState");
        unsafe { f(self.c, s) }
    }
    pub fn messages(&self) -> Vec<(i32, String, String)> {
        self.log.lock().unwrap().clone()
    }
    /// `fmi3GetFloat64` with `nvr` value references and `n` values.
    pub fn get_reals_n(&self, vrs: &[u32], n: usize) -> (c_int, Vec<f64>) {
        let f: GetF64 = sym("fmi3GetFloat64");
        let mut v = vec![f64::NAN; n.max(vrs.len())];
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n) };
        (s, v)
    }
    /// `fmi3SetFloat64` with `vrs.len()` value references and `v.len()` values.
    pub fn set_reals_n(&self, vrs: &[u32], v: &[f64]) -> c_int {
        let f: SetF64 = sym("fmi3SetFloat64");
        unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len()) }
    }
    pub fn get_reals(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        self.get_reals_n(vrs, vrs.len())
    }
    pub fn set_reals(&self, vrs: &[u32], v: &[f64]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        self.set_reals_n(vrs, v)
    }
    pub fn get_ints(&self, vrs: &[u32]) -> (c_int, Vec<i32>) {
        let f: GetI32 = sym("fmi3GetInt32");
        let mut v = vec![99; vrs.len()];
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), vrs.len()) };
        (s, v)
    }
    /// `fmi3GetBoolean` (fmi3Boolean is a C bool, read as bytes).
    pub fn get_bools(&self, vrs: &[u32]) -> (c_int, Vec<u8>) {
        type GetB = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut u8, usize) -> c_int;
        let f: GetB = sym("fmi3GetBoolean");
        let mut v = vec![99u8; vrs.len()];
        let s = unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), vrs.len()) };
        (s, v)
    }
    pub fn set_bools(&self, vrs: &[u32], v: &[u8]) -> c_int {
        type SetB = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const u8, usize) -> c_int;
        let f: SetB = sym("fmi3SetBoolean");
        unsafe { f(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len()) }
    }
    /// A getter or setter of a type the FMU has no variables of (`fmi3GetInt8`, …),
    /// called with `vrs` and as many values (a zeroed buffer of 8-byte elements).
    pub fn no_vars(&self, func: &str, vrs: &[u32]) -> c_int {
        type Any3 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut u64, usize) -> c_int;
        let mut buf = vec![0u64; vrs.len()];
        let f: Any3 = sym(func);
        unsafe { f(self.c, vrs.as_ptr(), vrs.len(), buf.as_mut_ptr(), vrs.len()) }
    }
    /// `fmi3GetBinary` / `fmi3SetBinary`.
    pub fn binary(&self, set: bool, vrs: &[u32]) -> c_int {
        type Bin3 =
            unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut usize, *mut *const u8, usize) -> c_int;
        let mut sizes = vec![0usize; vrs.len()];
        let mut vals = vec![std::ptr::null::<u8>(); vrs.len()];
        let f: Bin3 = sym(if set { "fmi3SetBinary" } else { "fmi3GetBinary" });
        unsafe {
            f(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                sizes.as_mut_ptr(),
                vals.as_mut_ptr(),
                vrs.len(),
            )
        }
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        let f: unsafe extern "C" fn(*mut c_void) = sym("fmi3FreeInstance");
        unsafe { f(self.c) };
    }
}

/// The outputs compared by the tests, in run.csv order.
pub const SIGNALS: [&str; 18] = [
    "theta1", "omega1", "alpha1", "p1a", "p1b", "xs1", "theta2", "omega2", "alpha2", "p2a", "p2b", "xs2",
    "xp", "vp", "ap", "p3a", "p3b", "xs3",
];

/// Either version, for tests that run on both.
pub trait Drive {
    fn set(&self, name: &str, v: f64) -> c_int;
    fn get(&self, name: &str) -> f64;
    fn get_int(&self, name: &str) -> i32;
    fn do_step(&self, t: f64, h: f64) -> c_int;
    fn init(&self) -> c_int;
    fn reset(&self) -> c_int;
    fn messages(&self) -> Vec<(i32, String, String)>;
    fn get_reals(&self, vrs: &[u32]) -> (c_int, Vec<f64>);
    fn set_reals(&self, vrs: &[u32], v: &[f64]) -> c_int;
    fn get_ints(&self, vrs: &[u32]) -> (c_int, Vec<i32>);
    /// Boolean getter, values as 0/1 whatever the C type.
    fn get_bools(&self, vrs: &[u32]) -> (c_int, Vec<i64>);
    fn set_bools(&self, vrs: &[u32], v: &[bool]) -> c_int;
    fn set_bool(&self, name: &str, v: bool) -> c_int {
        self.set_bools(&[vr(name)], &[v])
    }
    fn get_bool(&self, name: &str) -> bool {
        let (s, v) = self.get_bools(&[vr(name)]);
        assert_eq!(s, 0, "get {name}");
        assert!(v[0] == 0 || v[0] == 1, "{name}: {}", v[0]);
        v[0] == 1
    }
    /// The FMI version, 2 or 3.
    fn version(&self) -> u32;
    /// A function of the instance alone (`fmi2Terminate`, …).
    fn call(&self, name: &str) -> c_int;
    /// Into initialization mode at time 0 (FMI 2: setupExperiment first).
    fn enter_initialization(&self) -> c_int;
    fn snapshot(&self) -> Vec<f64> {
        let mut v: Vec<f64> = SIGNALS.iter().map(|s| self.get(s)).collect();
        v.extend(["mode1", "mode2", "mode3"].iter().map(|m| self.get_int(m) as f64));
        v.push(self.get("time"));
        v
    }
}

impl Drive for Fmu2 {
    fn set(&self, n: &str, v: f64) -> c_int {
        Fmu2::set(self, n, v)
    }
    fn get(&self, n: &str) -> f64 {
        Fmu2::get(self, n)
    }
    fn get_int(&self, n: &str) -> i32 {
        Fmu2::get_int(self, n)
    }
    fn do_step(&self, t: f64, h: f64) -> c_int {
        Fmu2::do_step(self, t, h)
    }
    fn init(&self) -> c_int {
        Fmu2::init(self)
    }
    fn reset(&self) -> c_int {
        self.call("fmi2Reset")
    }
    fn messages(&self) -> Vec<(i32, String, String)> {
        Fmu2::messages(self)
    }
    fn get_reals(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        Fmu2::get_reals(self, vrs)
    }
    fn set_reals(&self, vrs: &[u32], v: &[f64]) -> c_int {
        Fmu2::set_reals(self, vrs, v)
    }
    fn get_ints(&self, vrs: &[u32]) -> (c_int, Vec<i32>) {
        Fmu2::get_ints(self, vrs)
    }
    fn get_bools(&self, vrs: &[u32]) -> (c_int, Vec<i64>) {
        let (s, v) = Fmu2::get_bools(self, vrs);
        (s, v.into_iter().map(i64::from).collect())
    }
    fn set_bools(&self, vrs: &[u32], v: &[bool]) -> c_int {
        let v: Vec<c_int> = v.iter().map(|&b| b as c_int).collect();
        Fmu2::set_bools(self, vrs, &v)
    }
    fn version(&self) -> u32 {
        2
    }
    fn call(&self, name: &str) -> c_int {
        Fmu2::call(self, name)
    }
    fn enter_initialization(&self) -> c_int {
        assert_eq!(self.setup(0.0), 0);
        self.call("fmi2EnterInitializationMode")
    }
}

impl Drive for Fmu3 {
    fn set(&self, n: &str, v: f64) -> c_int {
        Fmu3::set(self, n, v)
    }
    fn get(&self, n: &str) -> f64 {
        Fmu3::get(self, n)
    }
    fn get_int(&self, n: &str) -> i32 {
        Fmu3::get_int(self, n)
    }
    fn do_step(&self, t: f64, h: f64) -> c_int {
        Fmu3::do_step(self, t, h)
    }
    fn init(&self) -> c_int {
        Fmu3::init(self)
    }
    fn reset(&self) -> c_int {
        self.call("fmi3Reset")
    }
    fn messages(&self) -> Vec<(i32, String, String)> {
        Fmu3::messages(self)
    }
    fn get_reals(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        Fmu3::get_reals(self, vrs)
    }
    fn set_reals(&self, vrs: &[u32], v: &[f64]) -> c_int {
        Fmu3::set_reals(self, vrs, v)
    }
    fn get_ints(&self, vrs: &[u32]) -> (c_int, Vec<i32>) {
        Fmu3::get_ints(self, vrs)
    }
    fn get_bools(&self, vrs: &[u32]) -> (c_int, Vec<i64>) {
        let (s, v) = Fmu3::get_bools(self, vrs);
        (s, v.into_iter().map(i64::from).collect())
    }
    fn set_bools(&self, vrs: &[u32], v: &[bool]) -> c_int {
        let v: Vec<u8> = v.iter().map(|&b| b as u8).collect();
        Fmu3::set_bools(self, vrs, &v)
    }
    fn version(&self) -> u32 {
        3
    }
    fn call(&self, name: &str) -> c_int {
        Fmu3::call(self, name)
    }
    fn enter_initialization(&self) -> c_int {
        self.enter_init(0.0)
    }
}
