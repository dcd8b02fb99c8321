//! The whole manipulator: three valves, two vanes, the arm, the cylinder, end stops,
//! cavitation floor, and the fixed-step RK4 step (MODEL.md sections 1–8).

use crate::arm::Arm;
use crate::end_stop::{self, Mode};
use crate::fault::{EXTERNAL_LEAK_REFERENCE_DROP, PlantFaults};
use crate::kernel::{Eval, StepConst};
use crate::params::{CylinderParams, PlantParams, VaneParams};
use crate::rk4::rk4_step;
use crate::spool::Spool;
use crate::valve::{PseudoSections, orifice_root};

/// Number of continuous states: per axis `pos, vel, pA, pB` (12), per valve `xs, vs` (6).
pub const N_STATES: usize = 18;

/// Index of the first state of axis `i` (0, 1: vanes; 2: cylinder): `pos, vel, pA, pB`.
#[inline(always)]
pub const fn axis_base(i: usize) -> usize {
    4 * i
}

/// Index of the spool position of valve `j`; its velocity follows.
#[inline(always)]
pub const fn spool_base(j: usize) -> usize {
    12 + 2 * j
}

/// The continuous state vector (SI units), laid out as
/// `[θ1, ω1, p1a, p1b, θ2, ω2, p2a, p2b, xp, vp, p3a, p3b, xs1, vs1, xs2, vs2, xs3, vs3]`.
pub type StateVector = [f64; N_STATES];

/// The inputs of one step, sampled at its start and held over it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Valve commands u1, u2, u3, normalised (±1 = full stroke); clamped to [−1, 1].
    pub u: [f64; 3],
    /// External torques on joints 1 and 2 [N m] (default 0).
    pub tau_ext: [f64; 2],
    /// External force on the piston [N] (default 0), added to `M·g_x`.
    pub f_ext: f64,
}

/// What the plant publishes after each step: the sensor signals of the real manipulator
/// and the internal valve states. `repr(C)`: the five sensor arrays `pos, vel, acc, pa,
/// pb` are consecutive, so a sensor fault reads and writes sensor `5·a + field` with one
/// index (`fault.rs`, checked there at compile time).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct Outputs {
    /// Simulation time [s].
    pub t: f64,
    /// Positions θ1, θ2 [rad], xp [m].
    pub pos: [f64; 3],
    /// Velocities ω1, ω2 [rad/s], vp [m/s].
    pub vel: [f64; 3],
    /// Accelerations α1, α2 [rad/s²], ap [m/s²]: the state derivatives at the post-step
    /// state, with this step's inputs and the post-step modes.
    pub acc: [f64; 3],
    /// Chamber A pressures p1a, p2a, p3a [Pa].
    pub pa: [f64; 3],
    /// Chamber B pressures p1b, p2b, p3b [Pa].
    pub pb: [f64; 3],
    /// Valve commands of this step, as given (before clamping).
    pub u: [f64; 3],
    /// Spool positions xs1..xs3 (normalised).
    pub xs: [f64; 3],
    /// End-stop modes.
    pub mode: [Mode; 3],
}

/// Why a step could not be trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumericalFault {
    /// Index of the first non-finite state.
    pub state: usize,
    /// Simulation time of the step [s].
    pub t: f64,
}

impl core::fmt::Display for NumericalFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "state {} became non-finite at t = {} s (step too large for the parameters, or parameters changed to extreme values)",
            STATE_NAMES[self.state], self.t
        )
    }
}

impl std::error::Error for NumericalFault {}

/// Names of the states, as in `run.csv`.
pub const STATE_NAMES: [&str; N_STATES] = [
    "theta1", "omega1", "p1a", "p1b", "theta2", "omega2", "p2a", "p2b", "xp", "vp", "p3a", "p3b", "xs1",
    "vs1", "xs2", "vs2", "xs3", "vs3",
];

/// Everything the derivative needs, precomputed from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Coeffs {
    pub ps: f64,
    pub pt: f64,
    pub beta: f64,
    pub pmin: f64,
    pub tr2: f64,
    pub k: PseudoSections,
    pub spool: Spool,
    pub vanes: [VaneParams; 2],
    pub arm: Arm,
    pub cyl: CylinderParams,
    /// Position limits [lo, hi] per axis.
    pub limits: [[f64; 2]; 3],
    /// Plant faults (`fault.rs`): extra external load per axis [N m, N m, N].
    pub load: [f64; 3],
    /// Some valve fault is active (a spool to hold after the step).
    pub valve_faults: bool,
    /// Per valve, pseudo-section added to `Ap` and `An` (a `valve_leak`) [m²-like].
    pub valve_extra: [f64; 3],
    /// Per valve, the frozen spool position (`None`: free).
    pub stuck: [Option<f64>; 3],
    /// Per chamber, the external leak's orifice coefficient: `Q = c·root(p − Pt)`.
    pub ext_leak: [f64; 6],
    /// `1/M` of the piston [1/kg].
    pub inv_mass: f64,
    /// The above in the form the derivative evaluation takes (`kernel.rs`).
    pub e: Eval<f64>,
}

impl Coeffs {
    pub fn new(p: &PlantParams, k: PseudoSections) -> Self {
        Coeffs {
            ps: p.supply.pressure,
            pt: p.supply.tank_pressure,
            beta: p.fluid.bulk_modulus,
            pmin: p.fluid.min_pressure,
            tr2: p.valve.transition_pressure * p.valve.transition_pressure,
            k,
            spool: Spool::new(&p.valve.spool),
            vanes: [p.vane1, p.vane2],
            arm: Arm::new(&p.arm),
            cyl: p.cylinder,
            limits: [
                [0.0, p.vane1.stroke],
                [0.0, p.vane2.stroke],
                [0.0, p.cylinder.stroke],
            ],
            load: [0.0; 3],
            valve_faults: false,
            valve_extra: [0.0; 3],
            stuck: [None; 3],
            ext_leak: [0.0; 6],
            inv_mass: 1.0 / p.cylinder.mass,
            e: Eval::ZERO,
        }
        .refreshed()
    }

    /// With `e` recomputed from the other fields.
    fn refreshed(mut self) -> Self {
        self.e = Eval::of(&self);
        self
    }

    /// These coefficients with the plant faults `f` folded in (`self` has none).
    pub fn with_faults(&self, f: &PlantFaults) -> Self {
        let mut c = *self;
        if let Some(ps) = f.supply_pressure {
            c.ps = ps;
        }
        c.beta *= f.bulk_modulus;
        c.vanes[0].leakage *= f.internal_leak[0];
        c.vanes[1].leakage *= f.internal_leak[1];
        c.cyl.leakage *= f.internal_leak[2];
        c.load = f.load;
        // The null leakage flows through Ap(0) = An(0) = k2 + √k5 on both paths; adding
        // (m − 1)·Ap(0) to both sections multiplies it by m.
        let a0 = self.k.k2 + self.k.k5.sqrt();
        for j in 0..3 {
            c.valve_extra[j] = (f.valve_leak[j] - 1.0) * a0;
            c.stuck[j] = f.valve_stuck[j];
        }
        c.valve_faults = c.valve_extra.iter().any(|&e| e != 0.0) || c.stuck.iter().any(Option::is_some);
        let r = orifice_root(EXTERNAL_LEAK_REFERENCE_DROP, self.tr2);
        for i in 0..6 {
            c.ext_leak[i] = f.external_leak[i] / r;
        }
        c.refreshed()
    }

    /// Accelerations of the three axes with the given modes (held axes: 0); `sc` is
    /// `(sin q2, cos q2)` at `x`.
    #[inline(always)]
    pub fn accelerations(&self, x: &StateVector, inp: &Inputs, held: [bool; 3], sc: (f64, f64)) -> [f64; 3] {
        self.e.accelerations(x, &inp.into(), held, sc)
    }

    /// Generalised forces on the held axes (0 for free axes), for the stop-exit test.
    pub fn stop_forces(&self, x: &StateVector, inp: &Inputs, held: [bool; 3], sc: (f64, f64)) -> [f64; 3] {
        self.e.stop_forces(x, &inp.into(), held, sc)
    }

    /// What stays the same over the step from state `x` with inputs `inp` (clamped).
    #[inline(always)]
    pub fn step_const(&self, x: &StateVector, inp: &Inputs) -> StepConst<f64> {
        self.e.step_const(x, &inp.into())
    }

    /// The state derivative with inputs held (`u` already clamped) and modes fixed;
    /// `k` from [`Coeffs::step_const`] at the step's start.
    #[inline(always)]
    pub fn derivative(
        &self,
        x: &StateVector,
        inp: &Inputs,
        held: [bool; 3],
        k: &StepConst<f64>,
        dx: &mut StateVector,
    ) {
        self.e.derivative(x, &inp.into(), held, k, dx)
    }

    /// The stop-exit test at the start of a step (all axes together, from the state and
    /// modes at the start): a held axis leaves its stop when its force points away.
    /// `sc` is `(sin q2, cos q2)` at `x`.
    #[inline(always)]
    pub fn exit_stops(&self, x: &StateVector, inp: &Inputs, modes: &mut [Mode; 3], sc: (f64, f64)) {
        let held0 = modes.map(Mode::is_held);
        if held0.iter().any(|&h| h) {
            let f = self.stop_forces(x, inp, held0, sc);
            for a in 0..3 {
                modes[a] = modes[a].after_exit_test(f[a]);
            }
        }
    }

    /// What follows the integration of a step (inputs `inp` clamped): spool clamps,
    /// stuck spools, cavitation floor, stop entries and impacts.
    #[inline(always)]
    pub fn after_integration(&self, x: &mut StateVector, inp: &Inputs, modes: &mut [Mode; 3]) {
        let c = self;
        // Spool clamps.
        if c.spool.enabled {
            for j in 0..3 {
                let b = spool_base(j);
                let (mut xs, mut vs) = (x[b], x[b + 1]);
                c.spool.clamp(&mut xs, &mut vs);
                x[b] = xs;
                x[b + 1] = vs;
            }
        } else {
            for j in 0..3 {
                x[spool_base(j)] = inp.u[j];
                x[spool_base(j) + 1] = 0.0;
            }
        }
        if c.valve_faults {
            for j in 0..3 {
                if let Some(stuck) = c.stuck[j] {
                    x[spool_base(j)] = stuck;
                    x[spool_base(j) + 1] = 0.0;
                }
            }
        }
        // Cavitation floor.
        for a in 0..3 {
            for s in 2..4 {
                let i = axis_base(a) + s;
                if x[i] < c.pmin {
                    x[i] = c.pmin;
                }
            }
        }
        // Stop entries.
        let mut newly = [false; 3];
        for a in 0..3 {
            let [lo, hi] = c.limits[a];
            let (m, n) = end_stop::enter(modes[a], &mut x[axis_base(a)], lo, hi);
            modes[a] = m;
            newly[a] = n;
        }
        let held = modes.map(Mode::is_held);
        if newly[0] || newly[1] || (held[0] && held[1]) {
            let w = c
                .arm
                .impact(x[4], [x[1], x[5]], [newly[0], newly[1]], [held[0], held[1]]);
            x[1] = w[0];
            x[5] = w[1];
        }
        if held[2] {
            x[9] = 0.0;
        }
    }

    /// The outputs at state `x` with `modes`, after `steps` steps of `h`; `sc` is
    /// `(sin q2, cos q2)` at `x`, `inputs` as given (before clamping).
    #[inline(always)]
    pub fn publish(
        &self,
        x: &StateVector,
        modes: [Mode; 3],
        t: f64,
        inputs: &Inputs,
        sc: (f64, f64),
        o: &mut Outputs,
    ) {
        let inp = clamped(inputs);
        let held = modes.map(Mode::is_held);
        let acc = self.accelerations(x, &inp, held, sc);
        publish_with(|s| x[s], modes, t, inputs, acc, o);
    }
}

/// The outputs at the state whose `s`-th value is `x(s)`, with `modes` and accelerations
/// `acc`, at time `t`; `inputs` as given (before clamping). (A batch lane's state is read
/// where it lies in the lane arrays, not copied out first.)
#[inline(always)]
pub(crate) fn publish_with(
    x: impl Fn(usize) -> f64,
    modes: [Mode; 3],
    t: f64,
    inputs: &Inputs,
    acc: [f64; 3],
    o: &mut Outputs,
) {
    {
        o.t = t;
        for a in 0..3 {
            let b = axis_base(a);
            o.pos[a] = x(b);
            o.vel[a] = x(b + 1);
            o.acc[a] = acc[a];
            o.pa[a] = x(b + 2);
            o.pb[a] = x(b + 3);
            o.xs[a] = x(spool_base(a));
        }
        o.u = inputs.u;
        o.mode = modes;
    }
}

/// `inputs` with the valve commands clamped to [−1, 1].
#[inline(always)]
pub(crate) fn clamped(inputs: &Inputs) -> Inputs {
    let mut inp = *inputs;
    for u in inp.u.iter_mut() {
        *u = u.clamp(-1.0, 1.0);
    }
    inp
}

/// Index of the first non-finite state, if any.
#[inline(always)]
pub(crate) fn first_non_finite(x: &StateVector) -> Option<usize> {
    // one pass over the bits without an early exit (packed), the position only when needed
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    let bad = x
        .iter()
        .fold(0u64, |a, v| a | ((v.to_bits() & EXP) == EXP) as u64);
    if bad == 0 {
        None
    } else {
        x.iter().position(|v| !v.is_finite())
    }
}

/// The simulated manipulator: state, modes, clock and the fixed-step integrator.
///
/// Construct it once (validating and fitting), then call [`Plant::step`] each period:
/// the step allocates nothing, does no I/O and is deterministic.
#[derive(Debug, Clone)]
pub struct Plant {
    /// In use: `base` with the plant faults folded in.
    c: Coeffs,
    /// From the parameters alone.
    base: Coeffs,
    faults: PlantFaults,
    params: PlantParams,
    x: StateVector,
    modes: [Mode; 3],
    h: f64,
    steps: u64,
    out: Outputs,
}

/// Why a plant could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantError {
    /// Parameters break their rules.
    Params(Vec<crate::params::ParamViolation>),
    /// The step is not a positive finite number.
    Step(f64),
    /// A running plant was given new strokes.
    StrokeChange,
}

/// Plant parameters validated, fitted and precomputed, ready to build a plant or to swap
/// into a running one with [`Plant::apply`]. Building one allocates (validation messages);
/// do it off the real-time path. It is `Copy`, so it can cross a lock-free ring by value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedParams {
    c: Coeffs,
    params: PlantParams,
}

impl PreparedParams {
    /// Validates `params` and fits the valve.
    pub fn new(params: &PlantParams) -> Result<PreparedParams, PlantError> {
        params.validate().map_err(PlantError::Params)?;
        let k = params.valve.sections().expect("validated");
        Ok(PreparedParams {
            c: Coeffs::new(params, k),
            params: *params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }
}

impl core::fmt::Display for PlantError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlantError::Params(v) => {
                for (i, e) in v.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    write!(f, "{e}")?;
                }
                Ok(())
            }
            PlantError::Step(h) => write!(f, "solver step {h} must be a finite number > 0 s"),
            PlantError::StrokeChange => {
                write!(
                    f,
                    "the strokes of a running plant cannot change; stop, change the plant file and start again"
                )
            }
        }
    }
}

impl std::error::Error for PlantError {}

impl Plant {
    /// Validates the parameters, fits the valve if given by its data sheet, and builds the
    /// plant at its initial state with RK4 step `h` [s]. The step's numerical stability is
    /// checked separately by [`crate::stability::largest_stable_step`].
    pub fn new(params: &PlantParams, h: f64) -> Result<Plant, PlantError> {
        let prepared = PreparedParams::new(params)?;
        if !(h.is_finite() && h > 0.0) {
            return Err(PlantError::Step(h));
        }
        let mut p = Plant {
            c: prepared.c,
            base: prepared.c,
            faults: PlantFaults::NONE,
            params: prepared.params,
            x: [0.0; N_STATES],
            modes: [Mode::Normal; 3],
            h,
            steps: 0,
            out: Outputs::default(),
        };
        p.reset();
        Ok(p)
    }

    /// Swaps in new parameters between two steps, keeping the state, modes and clock:
    /// run-time tuning of a running plant (supply pressure, masses, valve, friction…).
    /// `prepared` was validated and precomputed off the real-time path by
    /// [`PreparedParams::new`]; this copy allocates nothing. The strokes cannot change
    /// while running (the state is defined on them): a change of any stroke is refused
    /// and the plant is left as it was.
    pub fn apply(&mut self, prepared: &PreparedParams) -> Result<(), PlantError> {
        if prepared.c.limits != self.c.limits {
            return Err(PlantError::StrokeChange);
        }
        self.base = prepared.c;
        self.c = self.base.with_faults(&self.faults);
        self.params = prepared.params;
        Ok(())
    }

    /// Puts the plant faults `f` in force from the next step on (replacing those before;
    /// [`PlantFaults::NONE`] clears them). Parameters applied later keep them.
    /// Allocation-free; [`crate::fault::FaultSet::update`] calls it.
    pub fn set_faults(&mut self, f: &PlantFaults) {
        self.faults = *f;
        self.c = self.base.with_faults(f);
    }

    /// The plant faults in force.
    pub fn faults(&self) -> &PlantFaults {
        &self.faults
    }

    /// Returns to the initial state of the parameters, at t = 0.
    pub fn reset(&mut self) {
        let p = &self.params;
        let i = &p.initial;
        let ps = p.supply.pressure;
        let mut x = [0.0; N_STATES];
        x[0] = i.theta1.unwrap_or(p.vane1.stroke / 2.0);
        x[4] = i.theta2.unwrap_or(p.vane2.stroke / 2.0);
        x[8] = i.xp.unwrap_or(p.cylinder.stroke / 2.0);
        let cy = &p.cylinder;
        let p3b = ps / 2.0;
        let p3a = (p3b * cy.area_b - cy.mass * cy.gravity) / cy.area_a;
        let pr = i
            .pressures
            .unwrap_or([ps / 2.0, ps / 2.0, ps / 2.0, ps / 2.0, p3a, p3b]);
        for a in 0..3 {
            x[axis_base(a) + 2] = pr[2 * a];
            x[axis_base(a) + 3] = pr[2 * a + 1];
        }
        self.x = x;
        self.modes = [Mode::Normal; 3];
        // An axis that starts on a limit starts in its stop.
        for a in 0..3 {
            let [lo, hi] = self.c.limits[a];
            let pos = self.x[axis_base(a)];
            self.modes[a] = if pos <= lo {
                Mode::StopLeft
            } else if pos >= hi {
                Mode::StopRight
            } else {
                Mode::Normal
            };
        }
        self.steps = 0;
        let sc = (self.x[4] - self.c.arm.offset()).sin_cos();
        self.publish(&Inputs::default(), sc);
    }

    /// The parameters the plant was built from.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The pseudo-sections in use (given or fitted).
    pub fn pseudo_sections(&self) -> PseudoSections {
        self.c.k
    }

    /// RK4 step h [s].
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Simulation time [s] (steps done × h).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.h
    }

    /// The continuous state.
    pub fn state(&self) -> &StateVector {
        &self.x
    }

    /// The end-stop modes.
    pub fn modes(&self) -> [Mode; 3] {
        self.modes
    }

    /// Sets state and modes (e.g. to restore a snapshot). Positions are not re-checked.
    pub fn set_state(&mut self, x: StateVector, modes: [Mode; 3]) {
        self.x = x;
        self.modes = modes;
    }

    /// The outputs published by the last step (or by construction/reset).
    pub fn outputs(&self) -> &Outputs {
        &self.out
    }

    /// One step of h: sample inputs → test stop exits → RK4 with the modes fixed → floors,
    /// clamps and stop entries → publish outputs. Allocates nothing.
    ///
    /// A non-finite state is reported as a fault; the state is then untrustworthy and
    /// the caller should stop stepping (or [`reset`](Plant::reset)).
    ///
    /// On an x86-64 CPU with AVX2 (detected at run time, a cached flag: no lock, no
    /// allocation) the step runs in 256-bit registers, elsewhere in SSE2's; both are the
    /// same IEEE operations in the same order (no fused multiply-add), so the results are
    /// identical ([`Plant::step_baseline`]).
    pub fn step(&mut self, inputs: &Inputs) -> Result<&Outputs, NumericalFault> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked just above).
            unsafe { self.step_avx2(inputs)? };
            return Ok(&self.out);
        }
        self.step_any(inputs)?;
        Ok(&self.out)
    }

    /// [`Plant::step`] without the run-time choice of instructions: the baseline x86-64
    /// (SSE2) code on every CPU. For tests (equal to `step` bit for bit) and for
    /// counting the baseline code's instructions under valgrind.
    #[doc(hidden)]
    pub fn step_baseline(&mut self, inputs: &Inputs) -> Result<&Outputs, NumericalFault> {
        self.step_any(inputs)?;
        Ok(&self.out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(&mut self, inputs: &Inputs) -> Result<(), NumericalFault> {
        self.step_any(inputs)
    }

    #[inline(always)]
    fn step_any(&mut self, inputs: &Inputs) -> Result<(), NumericalFault> {
        let c = &self.c;
        let inp = clamped(inputs);
        let k = c.step_const(&self.x, &inp);
        c.exit_stops(&self.x, &inp, &mut self.modes, (k.trig.1, k.trig.2));
        let held = self.modes.map(Mode::is_held);
        rk4_step(
            &mut self.x,
            self.h,
            #[inline(always)]
            |x, dx| c.derivative(x, &inp, held, &k, dx),
        );
        c.after_integration(&mut self.x, &inp, &mut self.modes);
        self.steps += 1;
        if let Some(i) = first_non_finite(&self.x) {
            return Err(NumericalFault {
                state: i,
                t: self.time(),
            });
        }
        let sc = self.c.e.sin_cos(&self.x, &k);
        self.publish(inputs, sc);
        Ok(())
    }

    /// Publishes the outputs at the current state; `sc` is `(sin q2, cos q2)` there.
    fn publish(&mut self, inputs: &Inputs, sc: (f64, f64)) {
        let t = self.steps as f64 * self.h;
        self.c.publish(&self.x, self.modes, t, inputs, sc, &mut self.out);
    }

    /// The state derivative at `x` with `inputs` and `modes` (for analysis and tests).
    pub fn derivative(&self, x: &StateVector, inputs: &Inputs, modes: [Mode; 3]) -> StateVector {
        let inp = clamped(inputs);
        let mut dx = [0.0; N_STATES];
        let k = self.c.step_const(x, &inp);
        self.c.derivative(x, &inp, modes.map(Mode::is_held), &k, &mut dx);
        dx
    }

    /// Fluid mass in each chamber relative to its mass at zero gauge pressure,
    /// `exp(p/βe)·V` [m³] (the model's `p' = βe/V·(Q − V')` is `ρ = ρ0·exp(p/βe)`).
    pub fn chamber_masses(&self, x: &StateVector) -> [f64; 6] {
        let beta = self.c.beta;
        let (v1a, v1b) = self.c.vanes[0].volumes(x[0]);
        let (v2a, v2b) = self.c.vanes[1].volumes(x[4]);
        let (v3a, v3b) = self.c.cyl.volumes(x[8]);
        let vols = [v1a, v1b, v2a, v2b, v3a, v3b];
        let mut m = [0.0; 6];
        for a in 0..3 {
            for s in 0..2 {
                m[2 * a + s] = (x[axis_base(a) + 2 + s] / beta).exp() * vols[2 * a + s];
            }
        }
        m
    }

    pub(crate) fn coeffs(&self) -> &Coeffs {
        &self.c
    }

    /// The coefficients without faults, the step size and the step count (for
    /// [`crate::PlantBatch`]).
    pub(crate) fn parts(&self) -> (&Coeffs, f64, u64) {
        (&self.base, self.h, self.steps)
    }

    /// Sets state, modes, step count and published outputs (from a [`crate::PlantBatch`]
    /// lane).
    pub(crate) fn set_parts(&mut self, x: StateVector, modes: [Mode; 3], steps: u64, out: &Outputs) {
        self.x = x;
        self.modes = modes;
        self.steps = steps;
        self.out = *out;
    }
}
