//! One FMU instance, independent of the FMI version: parameters, inputs, the plant, the
//! lifecycle and `doStep`. The `fmi2`/`fmi3` modules only translate the C calls.

use crate::vars::{self, FmuConfig, Kind, REAL_PARAMS, Role};
use hydrohil_model::{
    Inputs, Outputs, Plant, PlantError, PlantParams, StabilityEstimate, largest_stable_step,
};
use std::ffi::{CString, c_char, c_int, c_void};

/// FMI status (the same numbering in FMI 2 and FMI 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    #[allow(dead_code)]
    Discard = 2,
    Error = 3,
    #[allow(dead_code)]
    Fatal = 4,
}

/// The FMI 2 logger: `printf`-style and variadic; we always pass `"%s"` and the message.
pub type Fmi2Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);
/// The FMI 3 logger.
pub type Fmi3Logger = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// Where messages go.
pub enum Logger {
    Fmi2(Option<Fmi2Logger>, *mut c_void),
    Fmi3(Option<Fmi3Logger>, *mut c_void),
}

/// Lifecycle state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    Step,
    Terminated,
}

/// The plant and, for a communication step that is not a whole number of internal steps,
/// a second plant with the shorter step for the remainder.
#[derive(Debug, Clone)]
struct Sim {
    plant: Plant,
    partial: Option<Plant>,
}

/// Everything that `reset` restores and `get/setFMUstate` saves.
#[derive(Debug, Clone)]
pub struct Dynamic {
    pub phase: Phase,
    cfg: FmuConfig,
    inputs: Inputs,
    sim: Option<Sim>,
    time: f64,
    out: Outputs,
    /// Set by a numerical fault or an internal error: no more steps until reset.
    faulted: Option<String>,
}

impl Dynamic {
    fn new(cfg: FmuConfig) -> Dynamic {
        Dynamic {
            phase: Phase::Instantiated,
            cfg,
            inputs: Inputs::default(),
            sim: None,
            time: 0.0,
            out: Outputs::default(),
            faulted: None,
        }
    }
}

/// An FMU instance.
pub struct Instance {
    name: CString,
    logger: Logger,
    /// Debug logging (category `logCalls`) on.
    pub log_calls: bool,
    start: FmuConfig,
    pub d: Dynamic,
    /// The last stability estimate and the plant it is for: ~65 ms to compute, so a reset
    /// and rerun with the same parameters does not pay for it again.
    estimate: Option<(PlantParams, f64, StabilityEstimate)>,
}

fn cstring(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// Smallest and largest internal step accepted [s] (as for a scenario's `solver.step`).
const STEP_RANGE: (f64, f64) = (1e-6, 0.1);

impl Instance {
    pub fn new(name: &str, logger: Logger, log_calls: bool, start: FmuConfig) -> Instance {
        Instance {
            name: cstring(name),
            logger,
            log_calls,
            start,
            d: Dynamic::new(start),
            estimate: None,
        }
    }

    /// Sends a message to the importer's logger (errors and warnings always; `logCalls`
    /// only with debug logging on).
    pub fn log(&self, status: Status, category: &str, msg: &str) {
        if category == "logCalls" && !self.log_calls {
            return;
        }
        let cat = cstring(category);
        let msg = cstring(msg);
        // SAFETY: the callbacks were given by the importer for this instance, with the
        // signatures of the standard; the strings live across the call.
        unsafe {
            match self.logger {
                Logger::Fmi2(Some(cb), env) => cb(
                    env,
                    self.name.as_ptr(),
                    status as c_int,
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                ),
                Logger::Fmi3(Some(cb), env) => cb(env, status as c_int, cat.as_ptr(), msg.as_ptr()),
                _ => {}
            }
        }
    }

    /// A getter or setter of a type this FMU has no variables of: fine for zero values,
    /// an error naming the function and the type otherwise.
    pub fn no_variables(&self, nvr: usize, fname: &str, kind: &str) -> Status {
        if nvr == 0 {
            Status::Ok
        } else {
            self.error(&format!("{fname}: this FMU has no {kind} variables"))
        }
    }

    /// Logs an error and returns [`Status::Error`].
    pub fn error(&self, msg: &str) -> Status {
        self.log(Status::Error, "logStatusError", msg);
        Status::Error
    }

    fn warning(&self, msg: &str) -> Status {
        self.log(Status::Warning, "logStatusWarning", msg);
        Status::Warning
    }

    /// Logs a call (debug logging).
    pub fn trace(&self, what: &str) {
        if self.log_calls {
            self.log(Status::Ok, "logCalls", what);
        }
    }

    /// Marks the instance unusable after a panic caught at the FFI boundary.
    pub fn poison(&mut self, func: &str, what: &str) {
        let m = format!("{func}: internal error ({what}); reset or free the instance");
        self.d.faulted = Some(m.clone());
        self.error(&m);
    }

    /// The FMU's time [s].
    pub fn d_time(&self) -> f64 {
        self.d.time
    }

    // ---- lifecycle ----

    pub fn enter_initialization(&mut self, start_time: f64) -> Status {
        if self.d.phase != Phase::Instantiated {
            return self.error(&format!(
                "enterInitializationMode is allowed only after instantiation or reset (the instance is in {:?} mode)",
                self.d.phase
            ));
        }
        if !start_time.is_finite() {
            return self.error(&format!("start time {start_time} is not a finite number"));
        }
        self.d.time = start_time;
        self.d.phase = Phase::Initialization;
        Status::Ok
    }

    /// Only for FMI 2's `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start_time: f64) -> Status {
        if self.d.phase != Phase::Instantiated {
            return self.error("setupExperiment is allowed only after instantiation or reset");
        }
        if !start_time.is_finite() {
            return self.error(&format!("start time {start_time} is not a finite number"));
        }
        self.d.time = start_time;
        Status::Ok
    }

    pub fn exit_initialization(&mut self) -> Status {
        if self.d.phase != Phase::Initialization {
            return self.error("exitInitializationMode is allowed only in initialization mode");
        }
        let s = self.build();
        if s >= Status::Error {
            return s;
        }
        self.d.phase = Phase::Step;
        s
    }

    /// Builds the plant from the current parameters (validating them), unless built.
    fn build(&mut self) -> Status {
        if self.d.sim.is_some() {
            return Status::Ok;
        }
        let cfg = self.d.cfg;
        let h = cfg.step;
        if !(h.is_finite() && h >= STEP_RANGE.0 && h <= STEP_RANGE.1) {
            return self.error(&format!(
                "bad parameter solver.step = {h}: must be an internal RK4 step in [{:e}, {}] s",
                STEP_RANGE.0, STEP_RANGE.1
            ));
        }
        match Plant::new(&cfg.plant_params(), h) {
            Ok(plant) => {
                let key = (cfg.plant_params(), h);
                let est = match &self.estimate {
                    Some((p, eh, e)) if (*p, *eh) == key => e.clone(),
                    _ => match largest_stable_step(&plant) {
                        Ok(e) => {
                            self.estimate = Some((key.0, key.1, e.clone()));
                            e
                        }
                        Err(e) => return self.error(&e.to_string()),
                    },
                };
                if h > est.largest_step {
                    if !cfg.force {
                        return self.error(&format!(
                            "solver.step = {h} s: too large for explicit RK4 with these parameters: {est}; \
                             fix: set solver.step to {:.1e} s or less, or set solver.force = true to run anyway",
                            0.9 * est.largest_step
                        ));
                    }
                    // Forced: said in the log, but the call succeeds (importers such as
                    // OMSimulator treat any non-OK status here as a failure).
                    self.log(
                        Status::Warning,
                        "logStatusWarning",
                        &format!(
                            "solver.step = {h} s exceeds the RK4 stability estimate ({est}); \
                             running anyway because solver.force = true: the integration may diverge"
                        ),
                    );
                }
                self.d.out = *plant.outputs();
                self.d.sim = Some(Sim { plant, partial: None });
                Status::Ok
            }
            Err(PlantError::Params(violations)) => {
                for v in &violations {
                    self.error(&format!(
                        "bad parameter {} = {}: {}",
                        fmu_key(&v.key),
                        v.value,
                        v.allowed
                    ));
                }
                Status::Error
            }
            Err(e) => self.error(&format!("bad parameters: {e}")),
        }
    }

    pub fn terminate(&mut self) -> Status {
        if !matches!(self.d.phase, Phase::Step | Phase::Initialization) {
            return self.error("terminate is allowed only in initialization or step mode");
        }
        self.d.phase = Phase::Terminated;
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        self.d = Dynamic::new(self.start);
        Status::Ok
    }

    // ---- values ----

    fn settable_param(&self, vr: u32) -> Result<(), String> {
        match self.d.phase {
            Phase::Instantiated | Phase::Initialization => Ok(()),
            _ => Err(format!(
                "{} is a fixed parameter: set it before exitInitializationMode (or after reset)",
                vars::name_of(vr)
            )),
        }
    }

    fn kind_error(vr: u32, want: Kind) -> String {
        match vars::lookup(vr) {
            None => format!("unknown value reference {vr}"),
            Some((k, _)) => format!(
                "{} (value reference {vr}) is of type {k:?}, not {want:?}",
                vars::name_of(vr)
            ),
        }
    }

    pub fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
        let Some((Kind::Real, role)) = vars::lookup(vr) else {
            return Err(Self::kind_error(vr, Kind::Real));
        };
        let name = vars::name_of(vr);
        match role {
            Role::Input(i) => {
                if !v.is_finite() {
                    return Err(format!(
                        "input {name} = {v} refused: inputs must be finite numbers"
                    ));
                }
                match i {
                    0..=2 => self.d.inputs.u[i] = v,
                    3 | 4 => self.d.inputs.tau_ext[i - 3] = v,
                    _ => self.d.inputs.f_ext = v,
                }
                Ok(())
            }
            Role::Param(i) => {
                self.settable_param(vr)?;
                if !v.is_finite() {
                    return Err(format!(
                        "bad parameter {name} = {v} refused: parameters must be finite numbers"
                    ));
                }
                *(REAL_PARAMS[i].field)(&mut self.d.cfg) = v;
                self.d.sim = None;
                Ok(())
            }
            Role::Time => Err("time cannot be set (it is the independent variable)".into()),
            _ => Err(format!("{name} is an output and cannot be set")),
        }
    }

    /// Ensures the outputs are computed (the plant is built lazily before exitInitializationMode).
    fn ensure_outputs(&mut self) -> Result<(), String> {
        if self.d.sim.is_none() {
            if self.d.phase == Phase::Instantiated {
                return Err("outputs can be read from initialization mode on".into());
            }
            if self.build() >= Status::Error {
                return Err(
                    "the outputs cannot be computed: the parameters are not valid (see above)".into(),
                );
            }
        }
        Ok(())
    }

    pub fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        let Some((Kind::Real, role)) = vars::lookup(vr) else {
            return Err(Self::kind_error(vr, Kind::Real));
        };
        Ok(match role {
            Role::Time => self.d.time,
            Role::Input(i) => match i {
                0..=2 => self.d.inputs.u[i],
                3 | 4 => self.d.inputs.tau_ext[i - 3],
                _ => self.d.inputs.f_ext,
            },
            Role::Param(i) => *(REAL_PARAMS[i].field)(&mut self.d.cfg),
            Role::Output(i) => {
                self.ensure_outputs()?;
                let o = &self.d.out;
                let (a, k) = (i / 6, i % 6);
                match k {
                    0 => o.pos[a],
                    1 => o.vel[a],
                    2 => o.acc[a],
                    3 => o.pa[a],
                    4 => o.pb[a],
                    _ => o.xs[a],
                }
            }
            _ => unreachable!("lookup returned a Real role"),
        })
    }

    pub fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        let Some((Kind::Integer, Role::Mode(i))) = vars::lookup(vr) else {
            return Err(Self::kind_error(vr, Kind::Integer));
        };
        self.ensure_outputs()?;
        Ok(self.d.out.mode[i].as_f64() as i32)
    }

    pub fn set_integer(&mut self, vr: u32, _v: i32) -> Result<(), String> {
        match vars::lookup(vr) {
            Some((Kind::Integer, _)) => Err(format!("{} is an output and cannot be set", vars::name_of(vr))),
            _ => Err(Self::kind_error(vr, Kind::Integer)),
        }
    }

    /// The Boolean parameter behind `vr`.
    fn boolean(&mut self, vr: u32) -> Result<&mut bool, String> {
        match vars::lookup(vr) {
            Some((Kind::Boolean, Role::SpoolEnabled)) => Ok(&mut self.d.cfg.plant.valve.spool.enabled),
            Some((Kind::Boolean, Role::Force)) => Ok(&mut self.d.cfg.force),
            _ => Err(Self::kind_error(vr, Kind::Boolean)),
        }
    }

    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        self.boolean(vr).map(|b| *b)
    }

    pub fn set_boolean(&mut self, vr: u32, v: bool) -> Result<(), String> {
        self.boolean(vr)?;
        self.settable_param(vr)?;
        *self.boolean(vr)? = v;
        self.d.sim = None;
        Ok(())
    }

    /// Applies `f` to each `(vr, value)` pair; logs and stops at the first error. A call
    /// with an error takes none of its values (inputs and parameters are restored), so a
    /// setter either sets all its variables or none.
    pub fn each(
        &mut self,
        func: &str,
        vrs: &[u32],
        mut f: impl FnMut(&mut Instance, u32, usize) -> Result<(), String>,
    ) -> Status {
        let (inputs, cfg) = (self.d.inputs, self.d.cfg);
        for (k, &vr) in vrs.iter().enumerate() {
            if let Err(m) = f(self, vr, k) {
                if self.d.cfg != cfg {
                    self.d.cfg = cfg;
                    self.d.sim = None;
                }
                self.d.inputs = inputs;
                let at = if vrs.len() > 1 {
                    format!(" (value {} of {})", k + 1, vrs.len())
                } else {
                    String::new()
                };
                return self.error(&format!("{func}{at}: {m}"));
            }
        }
        Status::Ok
    }

    // ---- stepping ----

    pub fn do_step(&mut self, t: f64, hc: f64) -> Status {
        if self.d.phase != Phase::Step {
            return self.error(&format!(
                "doStep is allowed only in step mode, after exitInitializationMode (the instance is in {:?} mode)",
                self.d.phase
            ));
        }
        if let Some(m) = &self.d.faulted {
            return self.error(&format!(
                "doStep refused after an earlier error: {m}; call reset (or free the instance)"
            ));
        }
        if !(t.is_finite() && hc.is_finite() && hc >= 0.0) {
            return self.error(&format!(
                "doStep(currentCommunicationPoint = {t}, communicationStepSize = {hc}): need finite values and a step >= 0"
            ));
        }
        let mut status = Status::Ok;
        let tol = 1e-9 * t.abs().max(self.d.cfg.step);
        if (t - self.d.time).abs() > tol {
            status = self.warning(&format!(
                "doStep at t = {t} but the FMU is at t = {}; continuing from its state as if it were at t = {t}",
                self.d.time
            ));
        }
        let h = self.d.cfg.step;
        let ratio = hc / h;
        let whole = ratio.round();
        let (n, rem) = if (ratio - whole).abs() <= 1e-9 * whole.max(1.0) {
            (whole as u64, 0.0)
        } else {
            let n = ratio.floor();
            (n as u64, hc - n * h)
        };
        let inputs = self.d.inputs;
        let Some(sim) = self.d.sim.as_mut() else {
            return self.error("doStep: the plant is not built (internal error)");
        };
        for k in 0..n {
            if let Err(f) = sim.plant.step(&inputs) {
                let m = format!("numerical fault at t = {} s: {}", t + (k + 1) as f64 * h, f);
                self.d.faulted = Some(m.clone());
                return self.error(&m);
            }
        }
        if rem > 0.0 {
            // The remainder: one shortened RK4 step, so the FMU ends exactly on t + hc.
            if sim.partial.as_ref().is_none_or(|p| p.step_size() != rem) {
                match Plant::new(sim.plant.params(), rem) {
                    Ok(p) => sim.partial = Some(p),
                    Err(e) => return self.error(&format!("doStep: cannot build the remainder step: {e}")),
                }
            }
            let Some(p) = sim.partial.as_mut() else {
                return self.error("doStep: internal error");
            };
            p.set_state(*sim.plant.state(), sim.plant.modes());
            let r = p.step(&inputs).copied();
            match r {
                Ok(o) => {
                    sim.plant.set_state(*p.state(), p.modes());
                    self.d.out = o;
                }
                Err(f) => {
                    let m = format!("numerical fault at t = {} s: {}", t + hc, f);
                    self.d.faulted = Some(m.clone());
                    return self.error(&m);
                }
            }
        } else if n > 0 {
            self.d.out = *sim.plant.outputs();
        }
        self.d.time = t + hc;
        status
    }
}

/// The FMU variable name of a plant-file key reported by validation.
fn fmu_key(key: &str) -> String {
    if let Some(rest) = key.strip_prefix("initial.pressures[")
        && let Some(i) = rest.strip_suffix(']').and_then(|s| s.parse::<usize>().ok())
        && i < 6
    {
        return format!("initial.{}", ["p1a", "p1b", "p2a", "p2b", "p3a", "p3b"][i]);
    }
    key.to_string()
}

/// `get…FMUState` for both FMI versions: allocates a snapshot of the dynamic state into a
/// null `*state`, or overwrites the snapshot it points to.
///
/// # Safety
/// `state` is null or points to a state pointer that is null or came from this function.
pub unsafe fn get_fmu_state(i: &mut Instance, state: *mut *mut c_void, fname: &str) -> Status {
    if state.is_null() {
        return i.error(&format!("{fname}: the state pointer is null"));
    }
    // SAFETY: checked non-null; its value is null or a snapshot we allocated.
    unsafe {
        let slot = &mut *state;
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(i.d.clone())) as *mut c_void;
        } else {
            *(*slot as *mut Dynamic) = i.d.clone();
        }
    }
    Status::Ok
}

/// `set…FMUState` for both FMI versions: restores a snapshot.
///
/// # Safety
/// `state` is null or a snapshot from [`get_fmu_state`] not yet freed.
pub unsafe fn set_fmu_state(i: &mut Instance, state: *mut c_void, fname: &str) -> Status {
    if state.is_null() {
        return i.error(&format!("{fname}: the state is null"));
    }
    // SAFETY: a snapshot we allocated and the importer has not freed.
    i.d = unsafe { &*(state as *const Dynamic) }.clone();
    Status::Ok
}

/// `free…FMUState` for both FMI versions: frees a snapshot and nulls the pointer.
///
/// # Safety
/// `state` is null or points to a state pointer that is null or came from [`get_fmu_state`].
pub unsafe fn free_fmu_state(state: *mut *mut c_void) -> Status {
    if !state.is_null() {
        // SAFETY: checked non-null; its value is null or a snapshot we allocated.
        unsafe {
            if !(*state).is_null() {
                drop(Box::from_raw(*state as *mut Dynamic));
            }
            *state = std::ptr::null_mut();
        }
    }
    Status::Ok
}
