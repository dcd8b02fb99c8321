//! `N` plants stepped together in structure-of-arrays form (issue 14 item 4).
//!
//! The state of lane `i` is `x[s].0[i]`: each of the 18 states is an array of `N` values,
//! so one derivative evaluation of the batch computes the orifice flows, chamber rates and
//! arm dynamics of `N` plants with packed SIMD instructions. The arithmetic is that of the
//! scalar [`Plant`] — the same generic code (`kernel.rs`), applied lane by lane in the same
//! order — so every lane equals its scalar plant bit for bit. The input clamps, the step's
//! start angle, the forces of the stop-exit test, the spool clamps, the cavitation floor,
//! the stop-entry test, the clocks and the numerical-fault check are packed too. What
//! differs per lane runs per lane, on bit masks of the lanes concerned (none, in most
//! steps): the modes' exit rule, and the scalar plant's own rule after the integration for
//! a lane whose free axis reaches a limit (entries, impacts) or whose valve is algebraic
//! or faulted. The outputs are written lane by lane from the lane arrays.

use crate::end_stop::Mode;
use crate::fault::{FaultHost, PlantFaults};
use crate::kernel::{Eval, InputsL, StepConst};
use crate::lane::{Lane, Lanes, clamp_l};
use crate::plant::{
    Coeffs, Inputs, N_STATES, NumericalFault, Outputs, Plant, StateVector, axis_base, clamped,
    first_non_finite, publish_with, spool_base,
};
use crate::rk4::{no_gather, rk4_step_in};
use crate::spool;

/// `N` plants stepped at once; each lane has its own parameters, plant faults, step size,
/// state, end-stop modes, clock and numerical-fault status.
///
/// The lane count is a compile-time constant: the per-lane loops then have a fixed length
/// the compiler unrolls and packs into SIMD registers (`N = 4` fills two SSE2 or one AVX2
/// register per value, `N = 16` two AVX-512 registers: the sweep's width), and the whole
/// batch lives on the stack. A batch is built from
/// scalar plants ([`PlantBatch::new`]) and can be read back into one
/// ([`PlantBatch::copy_lane_to`]); [`PlantBatch::step`] allocates nothing.
///
/// A lane whose state becomes non-finite is reported ([`PlantBatch::fault`]) and frozen:
/// it is no longer advanced, and the other lanes go on exactly as their scalar plants.
#[derive(Debug, Clone)]
pub struct PlantBatch<const N: usize> {
    /// Per lane: the coefficients without faults, and with them (in use).
    base: [Coeffs; N],
    c: [Coeffs; N],
    faults: [PlantFaults; N],
    /// `c` in lane form.
    e: Eval<Lanes<N>>,
    /// `c`'s position limits in lane form: per axis [lo, hi].
    limits: Limits<N>,
    x: [Lanes<N>; N_STATES],
    h: Lanes<N>,
    modes: [[Mode; 3]; N],
    /// Per lane: steps done, as `f64` (exact below 2⁵³ steps), so that the lanes' clocks
    /// advance and their times (`steps × h`, the scalar plant's product) come in packed
    /// instructions.
    steps: Lanes<N>,
    /// Bit `i`: lane `i`'s spool moves and no valve fault acts on it, so the packed spool
    /// clamps are the whole of the scalar rule's spool part (`Coeffs::after_integration`).
    packed_valves: u64,
    out: [Outputs; N],
    fault: [Option<NumericalFault>; N],
    len: usize,
    /// The RK4 stages' working arrays (kept, so that they are not zeroed every step).
    scratch: [[Lanes<N>; N_STATES]; 5],
    /// The step's constants ([`Eval::step_const_into`]), kept for the same reason.
    consts: StepConst<Lanes<N>>,
}

impl<const N: usize> PlantBatch<N> {
    /// A batch whose lane `i` is a copy of `plants[i]` (parameters, plant faults, step
    /// size, state, modes, clock, last outputs). With fewer than `N` plants (a partial
    /// batch) the remaining lanes repeat the last plant; [`PlantBatch::len`] counts the
    /// given ones.
    ///
    /// # Panics
    /// If `plants` is empty or has more than `N` plants.
    pub fn new(plants: &[Plant]) -> PlantBatch<N> {
        assert!(
            !plants.is_empty() && plants.len() <= N,
            "a PlantBatch<{N}> takes 1 to {N} plants, not {}",
            plants.len()
        );
        let p0 = &plants[0];
        let (base, h, steps) = p0.parts();
        let mut b = PlantBatch {
            base: [*base; N],
            c: [*p0.coeffs(); N],
            faults: [*p0.faults(); N],
            e: Eval::splat(&p0.coeffs().e),
            limits: [[Lanes([0.0; N]); 2]; 3],
            x: [Lanes([0.0; N]); N_STATES],
            h: Lanes([h; N]),
            modes: [p0.modes(); N],
            steps: Lanes([steps as f64; N]),
            packed_valves: 0,
            out: [*p0.outputs(); N],
            fault: [None; N],
            len: plants.len(),
            scratch: [[Lanes([0.0; N]); N_STATES]; 5],
            consts: StepConst {
                trig: (Lanes([0.0; N]), Lanes([0.0; N]), Lanes([0.0; N])),
                sections: None,
            },
        };
        for i in 0..N {
            b.set_lane(i, &plants[i.min(plants.len() - 1)]);
        }
        b
    }

    /// Lane `i` becomes a copy of `plant` (its fault status cleared). Allocation-free.
    pub fn set_lane(&mut self, i: usize, plant: &Plant) {
        let (base, h, steps) = plant.parts();
        self.base[i] = *base;
        self.faults[i] = *plant.faults();
        self.set_coeffs(i, plant.coeffs());
        self.set_state(i, plant.state(), plant.modes());
        self.h.0[i] = h;
        self.steps.0[i] = steps as f64;
        self.out[i] = *plant.outputs();
        self.fault[i] = None;
    }

    /// Writes lane `i`'s state, modes, clock and outputs into `plant` (which should be the
    /// plant the lane was built from: its parameters and faults are not copied).
    pub fn copy_lane_to(&self, i: usize, plant: &mut Plant) {
        plant.set_parts(self.state(i), self.modes[i], self.steps.0[i] as u64, &self.out[i]);
    }

    /// The number of plants given to [`PlantBatch::new`] (≤ `N`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a batch has at least one plant.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Lane `i`'s continuous state.
    pub fn state(&self, i: usize) -> StateVector {
        core::array::from_fn(|s| self.x[s].0[i])
    }

    /// Sets lane `i`'s state and modes (positions not re-checked, as [`Plant::set_state`]).
    pub fn set_state(&mut self, i: usize, x: &StateVector, modes: [Mode; 3]) {
        for s in 0..N_STATES {
            self.x[s].0[i] = x[s];
        }
        self.modes[i] = modes;
    }

    /// Lane `i`'s end-stop modes.
    pub fn modes(&self, i: usize) -> [Mode; 3] {
        self.modes[i]
    }

    /// Lane `i`'s simulation time [s] (its steps × its h).
    pub fn time(&self, i: usize) -> f64 {
        self.steps.0[i] * self.h.0[i]
    }

    /// The outputs lane `i` published last.
    pub fn outputs(&self, i: usize) -> &Outputs {
        &self.out[i]
    }

    /// The numerical fault that froze lane `i`, if any.
    pub fn fault(&self, i: usize) -> Option<NumericalFault> {
        self.fault[i]
    }

    /// Puts the plant faults `f` in force on lane `i` from the next step on, as
    /// [`Plant::set_faults`]. Allocation-free.
    pub fn set_faults(&mut self, i: usize, f: &PlantFaults) {
        self.faults[i] = *f;
        self.set_coeffs(i, &self.base[i].with_faults(f));
    }

    /// Lane `i`'s coefficients in use, and their lane forms.
    fn set_coeffs(&mut self, i: usize, c: &Coeffs) {
        self.c[i] = *c;
        let bit = 1u64 << i;
        self.packed_valves &= !bit;
        if c.spool.enabled && !c.valve_faults {
            self.packed_valves |= bit;
        }
        self.e.set_lane(i, &c.e);
        for a in 0..3 {
            for k in 0..2 {
                self.limits[a][k].0[i] = c.limits[a][k];
            }
        }
    }

    /// Bit `i` set where lane `i`'s spool moves and no valve fault acts on it: the lanes
    /// whose step needs the scalar after-integration rule only when a free axis reaches a
    /// limit. Which lanes take the scalar rule changes the speed, not the bits, so tests
    /// check this by name.
    #[doc(hidden)]
    pub fn packed_valve_lanes(&self) -> u64 {
        self.packed_valves
    }

    /// The plant faults in force on lane `i`.
    pub fn faults(&self, i: usize) -> &PlantFaults {
        &self.faults[i]
    }

    /// Lane `i` as what a [`crate::FaultSet`] acts on, so that one fault set per lane
    /// drives that lane's plant faults exactly as it drives a scalar [`Plant`].
    pub fn lane(&mut self, i: usize) -> BatchLane<'_, N> {
        assert!(i < N, "lane {i} of a PlantBatch<{N}>");
        BatchLane { batch: self, i }
    }

    /// One step of every lane with its inputs, as [`Plant::step`] does for one plant;
    /// returns the lanes' numerical faults (a lane that faulted before stays frozen).
    /// Allocates nothing.
    ///
    /// On an x86-64 CPU with AVX2 (detected at run time) the batch runs in 256-bit
    /// registers (four lanes per instruction), elsewhere in SSE2's 128-bit ones; from 8
    /// lanes on a CPU with AVX-512F its packed arithmetic (start angle, stop forces, RK4
    /// integration, published accelerations: [`Kernels`]) runs in 512-bit registers (eight
    /// lanes per instruction) and the per-lane rest in AVX2 code.
    /// All are the same IEEE operations in the same order (no fused multiply-add), so the
    /// results are identical ([`PlantBatch::step_baseline`]).
    pub fn step(&mut self, inputs: &[Inputs; N]) -> &[Option<NumericalFault>; N] {
        match Self::instruction_set() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: AVX-512F, and so AVX2, is present (`instruction_set` checked).
            BatchIsa::Avx512 => unsafe { self.step_avx2(inputs, avx512::kernels()) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: AVX2 is present (`instruction_set` checked).
            BatchIsa::Avx2 => unsafe { self.step_avx2(inputs, avx2::kernels()) },
            // SAFETY: baseline code needs no feature.
            _ => self.step_lanes(inputs, unsafe { baseline::kernels() }),
        }
        &self.fault
    }

    /// The code [`PlantBatch::step`] runs on this CPU: from 8 lanes the AVX-512 kernels
    /// where the CPU has AVX-512F, else AVX2 where it has AVX2, else the baseline code
    /// (`is_x86_feature_detected!`: a cached flag, no lock, no allocation).
    #[doc(hidden)]
    pub fn instruction_set() -> BatchIsa {
        #[cfg(target_arch = "x86_64")]
        {
            if N >= 8 && std::arch::is_x86_feature_detected!("avx512f") {
                return BatchIsa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return BatchIsa::Avx2;
            }
        }
        BatchIsa::Baseline
    }

    /// [`PlantBatch::step`] without the run-time choice of instructions: the baseline
    /// x86-64 (SSE2) code on every CPU. For tests (equal to `step` bit for bit) and for
    /// counting the baseline code's instructions under valgrind.
    #[doc(hidden)]
    pub fn step_baseline(&mut self, inputs: &[Inputs; N]) -> &[Option<NumericalFault>; N] {
        // SAFETY: baseline code needs no feature.
        self.step_lanes(inputs, unsafe { baseline::kernels() });
        &self.fault
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(&mut self, inputs: &[Inputs; N], kernels: Kernels<N>) {
        self.step_lanes(inputs, kernels)
    }

    #[inline(always)]
    fn step_lanes(&mut self, inputs: &[Inputs; N], kernels: Kernels<N>) {
        let il = lane_inputs(inputs);
        (kernels.step_const)(&self.e, &self.x, &il, &mut self.consts);
        let k = &self.consts;
        let live = lane_mask::<N>(|i| self.fault[i].is_none());
        // Stop exits, per lane in a stop, from the state and modes at the start.
        let mut held = [[false; N]; 3];
        for i in 0..N {
            for a in 0..3 {
                held[a][i] = self.modes[i][a].is_held();
            }
        }
        // (`Coeffs::exit_stops` per lane, the forces of all lanes packed)
        let stopped = live & in_stop(&held);
        if stopped != 0 {
            let f = (kernels.stop_forces)(&self.e, &self.x, &il, held, k);
            for i in lanes_in(stopped) {
                for a in 0..3 {
                    let m = self.modes[i][a].after_exit_test(f[a].0[i]);
                    self.modes[i][a] = m;
                    held[a][i] = m.is_held();
                }
            }
        }
        // A lane that faulted keeps its state: the packed rules step it with the others,
        // and it is put back. (`then`, not `then_some`: `then_some(self.x)` would copy the
        // state, 2.3 KiB at 16 lanes, every step.)
        let faulted = lane_mask::<N>(|_| true) & !live;
        #[allow(clippy::unnecessary_lazy_evaluations)]
        let frozen = (faulted != 0).then(|| self.x);
        let (e, h) = (&self.e, self.h);
        let reached = (kernels.integrate)(e, &self.limits, &mut self.x, h, &il, held, k, &mut self.scratch);
        self.after_integration(inputs, &mut held, live, reached);
        if let Some(before) = frozen {
            for i in lanes_in(faulted) {
                for s in 0..N_STATES {
                    self.x[s].0[i] = before[s].0[i];
                }
            }
        }
        // The clocks of the lanes that go on (a frozen lane's stays).
        let mut advance = Lanes([0.0; N]);
        for i in lanes_in(live) {
            advance.0[i] = 1.0;
        }
        self.steps = self.steps + advance;
        let t = self.steps * self.h;
        // The published accelerations, at the post-step state and modes, in lane form, and
        // NaN in the lanes whose state is not all finite.
        let (acc, finite) = (kernels.publish)(&self.e, &self.x, &il, held, &self.consts);
        for i in lanes_in(live) {
            if finite.0[i].is_nan()
                && let Some(state) = first_non_finite(&self.state(i))
            {
                self.fault[i] = Some(NumericalFault { state, t: t.0[i] });
                continue;
            }
            let x = &self.x;
            publish_with(
                #[inline(always)]
                |s| x[s].0[i],
                self.modes[i],
                t.0[i],
                &inputs[i],
                // indexed, not `acc.map`: that would copy each lane array to take one value
                [acc[0].0[i], acc[1].0[i], acc[2].0[i]],
                &mut self.out[i],
            );
        }
    }

    /// What follows the integration, per lane as [`Coeffs::after_integration`], after its
    /// packed part ([`packed_after_integration`], in the integration kernel): the scalar
    /// rule for the lanes that need more (a free axis at or beyond a limit, from `reached`
    /// per axis; an algebraic or faulted valve). The scalar rule leaves the packed
    /// clamps' values as they are, so each lane gets exactly what its scalar plant
    /// computes. `held` becomes the modes after the step.
    #[inline(always)]
    fn after_integration(&mut self, inputs: &[Inputs; N], held: &mut Held<N>, live: u64, reached: [u64; 3]) {
        // `held` is the modes of the step (after the exit test) until changed here; only a
        // free axis at or beyond a limit enters a stop (the rule leaves a held one as it is).
        let entering = (0..3).fold(0, |m, a| m | (reached[a] & !lane_mask::<N>(|i| held[a][i])));
        // A lane with a held axis and none entering: the scalar rule only zeroes the rates
        // of held axes (`Arm::impact` with both joints held, the held piston), which the
        // step keeps at 0 anyway unless they were set otherwise (`set_state`).
        for i in lanes_in(live & self.packed_valves & !entering & in_stop(held)) {
            if held[0][i] && held[1][i] {
                self.x[1].0[i] = 0.0;
                self.x[5].0[i] = 0.0;
            }
            if held[2][i] {
                self.x[9].0[i] = 0.0;
            }
        }
        for i in lanes_in(live & (!self.packed_valves | entering)) {
            let mut xi = self.state(i);
            self.c[i].after_integration(&mut xi, &clamped(&inputs[i]), &mut self.modes[i]);
            let modes = self.modes[i];
            self.set_state(i, &xi, modes);
            for a in 0..3 {
                held[a][i] = modes[a].is_held();
            }
        }
    }
}

/// The part of [`Coeffs::after_integration`] that every lane does alike, packed: the spool
/// clamps and the cavitation floor (the scalar ones lane by lane). Returns per axis the
/// lanes with its position at or beyond a limit (`limits`: per axis `[lo, hi]`): where the
/// axis is free, it enters a stop.
#[inline(always)]
fn packed_after_integration<const N: usize>(
    e: &Eval<Lanes<N>>,
    limits: &Limits<N>,
    x: &mut State<N>,
) -> [u64; 3] {
    // (each loop along the lanes, not across the states: `no_gather`)
    for j in 0..3 {
        let b = spool_base(j);
        (x[b], x[b + 1]) = spool::clamp(e.spool[2], x[b], x[b + 1]);
        no_gather::<Lanes<N>>();
    }
    // Cavitation floor.
    let pmin = e.pmin;
    for a in 0..3 {
        for s in 2..4 {
            let i = axis_base(a) + s;
            x[i] = Lanes::select(x[i].lt(pmin), pmin, x[i]);
            no_gather::<Lanes<N>>();
        }
    }
    // Positions at or beyond a limit (the stop entries' test).
    let mut reached = [0; 3];
    for a in 0..3 {
        let pos = x[axis_base(a)];
        let [lo, hi] = limits[a];
        let r = pos.le(lo) | hi.le(pos);
        reached[a] = lane_mask::<N>(|i| r.0[i].to_bits() != 0);
        no_gather::<Lanes<N>>();
    }
    reached
}

/// NaN in the lanes whose state is not all finite, 0 elsewhere (`0·x` is 0 for finite `x`,
/// NaN else).
#[inline(always)]
fn non_finite<const N: usize>(x: &State<N>) -> Lanes<N> {
    let mut finite = Lanes([0.0; N]);
    for v in x {
        finite = finite + *v * Lanes([0.0; N]);
        no_gather::<Lanes<N>>();
    }
    finite
}

/// Bit `i` set where `f(i)`, for the lanes `0..N` of a batch (at most 64).
#[inline(always)]
fn lane_mask<const N: usize>(f: impl Fn(usize) -> bool) -> u64 {
    const { assert!(N <= 64, "a PlantBatch has at most 64 lanes") };
    let mut m = 0;
    for i in 0..N {
        m |= (f(i) as u64) << i;
    }
    m
}

/// The lanes with at least one axis held in a stop.
#[inline(always)]
fn in_stop<const N: usize>(held: &Held<N>) -> u64 {
    lane_mask::<N>(|i| held[0][i] | held[1][i] | held[2][i])
}

/// The lanes whose bits are set in `m`, in order.
#[inline(always)]
fn lanes_in(mut m: u64) -> impl Iterator<Item = usize> {
    core::iter::from_fn(move || {
        (m != 0).then(|| {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            i
        })
    })
}

/// The lanes' inputs in lane form, the valve commands clamped to [−1, 1] as [`clamped`]
/// clamps one plant's (the same compares lane by lane: NaN stays NaN).
#[inline(always)]
fn lane_inputs<const N: usize>(inputs: &[Inputs; N]) -> InputsL<Lanes<N>> {
    let mut il = InputsL {
        u: [Lanes([0.0; N]); 3],
        tau_ext: [Lanes([0.0; N]); 2],
        f_ext: Lanes([0.0; N]),
    };
    for i in 0..N {
        for j in 0..3 {
            il.u[j].0[i] = inputs[i].u[j];
        }
        for j in 0..2 {
            il.tau_ext[j].0[i] = inputs[i].tau_ext[j];
        }
        il.f_ext.0[i] = inputs[i].f_ext;
    }
    let (lo, hi) = (Lanes([-1.0; N]), Lanes([1.0; N]));
    for u in &mut il.u {
        *u = clamp_l(*u, lo, hi);
    }
    il
}

/// The batch's packed arithmetic, in four functions, each compiled for one instruction
/// set: the step's constants ([`Eval::step_const_into`]: the start angle's sine and
/// cosine), the forces of the stop-exit test ([`Eval::stop_forces`], when a lane is in a
/// stop), the RK4 step (four [`Eval::derivative`]s, themselves out of line, the stage
/// sums and [`packed_after_integration`]) and, at the step's end, the published
/// [`Eval::accelerations`] with the finiteness test. Kept out of line so that the step's
/// code stays small enough for the instruction cache (four inlined derivatives of a wide
/// batch are ~100 KiB), and so that a wide batch can run them in 512-bit registers while
/// the per-lane bookkeeping around them stays in 256-bit code (AVX-512 code for that
/// bookkeeping is slower: the compiler turns its per-lane copies into gathers and
/// scatters).
struct Kernels<const N: usize> {
    /// [`Eval::step_const_into`].
    step_const: StepConstFn<N>,
    /// The forces on the held axes for the stop-exit test ([`Eval::stop_forces`]).
    stop_forces: StopForces<N>,
    /// One RK4 step of the batch's state with its working arrays ([`rk4_step_in`]), then
    /// [`packed_after_integration`]; returns per axis the lanes that reached a limit.
    integrate: Integrate<N>,
    /// The published accelerations at the step's end ([`Eval::accelerations`]) and
    /// [`non_finite`].
    publish: Publish<N>,
}

/// [`Kernels::step_const`]: coefficients, state, inputs, the constants to write.
type StepConstFn<const N: usize> =
    fn(&Eval<Lanes<N>>, &State<N>, &InputsL<Lanes<N>>, &mut StepConst<Lanes<N>>);
/// [`Kernels::stop_forces`]: coefficients, state, inputs, held axes, the step's constants.
type StopForces<const N: usize> =
    fn(&Eval<Lanes<N>>, &State<N>, &InputsL<Lanes<N>>, Held<N>, &StepConst<Lanes<N>>) -> [Lanes<N>; 3];
/// [`Kernels::integrate`]: coefficients, position limits, state, step sizes, inputs, held
/// axes, the step's constants, working arrays.
type Integrate<const N: usize> = fn(
    &Eval<Lanes<N>>,
    &Limits<N>,
    &mut State<N>,
    Lanes<N>,
    &InputsL<Lanes<N>>,
    Held<N>,
    &StepConst<Lanes<N>>,
    &mut [State<N>; 5],
) -> [u64; 3];
/// [`Kernels::publish`]: the accelerations and [`non_finite`].
type Publish<const N: usize> = fn(
    &Eval<Lanes<N>>,
    &State<N>,
    &InputsL<Lanes<N>>,
    Held<N>,
    &StepConst<Lanes<N>>,
) -> ([Lanes<N>; 3], Lanes<N>);
/// A batch's state in lane form.
type State<const N: usize> = [Lanes<N>; N_STATES];
/// Per axis and lane: held in an end stop.
type Held<const N: usize> = [[bool; N]; 3];
/// Per axis the position limits `[lo, hi]` in lane form.
type Limits<const N: usize> = [[Lanes<N>; 2]; 3];

/// A module of [`Kernels`] compiled with the target features `$features` (none: baseline).
macro_rules! kernels {
    ($name:ident, $doc:literal $(, $features:literal)?) => {
        #[doc = $doc]
        mod $name {
            use super::*;

            $(#[target_feature(enable = $features)])?
            #[inline(never)]
            fn derivative<const N: usize>(
                e: &Eval<Lanes<N>>,
                x: &State<N>,
                il: &InputsL<Lanes<N>>,
                held: Held<N>,
                k: &StepConst<Lanes<N>>,
                dx: &mut State<N>,
            ) {
                e.derivative(x, il, held, k, dx)
            }

            $(#[target_feature(enable = $features)])?
            #[inline(never)]
            pub(super) fn step_const<const N: usize>(
                e: &Eval<Lanes<N>>,
                x: &State<N>,
                il: &InputsL<Lanes<N>>,
                k: &mut StepConst<Lanes<N>>,
            ) {
                e.step_const_into(x, il, k)
            }

            $(#[target_feature(enable = $features)])?
            #[inline(never)]
            pub(super) fn stop_forces<const N: usize>(
                e: &Eval<Lanes<N>>,
                x: &State<N>,
                il: &InputsL<Lanes<N>>,
                held: Held<N>,
                k: &StepConst<Lanes<N>>,
            ) -> [Lanes<N>; 3] {
                e.stop_forces(x, il, held, (k.trig.1, k.trig.2))
            }

            $(#[target_feature(enable = $features)])?
            #[inline(never)]
            #[allow(clippy::too_many_arguments)]
            pub(super) fn integrate<const N: usize>(
                e: &Eval<Lanes<N>>,
                limits: &Limits<N>,
                x: &mut State<N>,
                h: Lanes<N>,
                il: &InputsL<Lanes<N>>,
                held: Held<N>,
                k: &StepConst<Lanes<N>>,
                scratch: &mut [State<N>; 5],
            ) -> [u64; 3] {
                rk4_step_in(
                    x,
                    h,
                    #[inline(always)]
                    |x, dx| derivative(e, x, il, held, k, dx),
                    scratch,
                );
                packed_after_integration(e, limits, x)
            }

            $(#[target_feature(enable = $features)])?
            #[inline(never)]
            pub(super) fn publish<const N: usize>(
                e: &Eval<Lanes<N>>,
                x: &State<N>,
                il: &InputsL<Lanes<N>>,
                held: Held<N>,
                k: &StepConst<Lanes<N>>,
            ) -> ([Lanes<N>; 3], Lanes<N>) {
                (e.accelerations(x, il, held, e.sin_cos(x, k)), non_finite(x))
            }

            /// The kernels, callable once the features are known to be present.
            ///
            /// # Safety
            /// The CPU has `$features`.
            #[allow(unused_unsafe)]
            pub(super) unsafe fn kernels<const N: usize>() -> Kernels<N> {
                Kernels {
                    // SAFETY (all four): the caller checked the features.
                    step_const: |e, x, il, k| unsafe { step_const(e, x, il, k) },
                    stop_forces: |e, x, il, held, k| unsafe { stop_forces(e, x, il, held, k) },
                    integrate: |e, limits, x, h, il, held, k, scratch| unsafe {
                        integrate(e, limits, x, h, il, held, k, scratch)
                    },
                    publish: |e, x, il, held, k| unsafe { publish(e, x, il, held, k) },
                }
            }
        }
    };
}

kernels!(baseline, "The batch kernels in baseline code (SSE2 on x86-64).");
#[cfg(target_arch = "x86_64")]
kernels!(avx2, "The batch kernels in AVX2 code.", "avx2");
#[cfg(target_arch = "x86_64")]
kernels!(avx512, "The batch kernels in AVX-512 code.", "avx512f");

/// The instructions of a batch step ([`PlantBatch::instruction_set`]).
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatchIsa {
    /// The packed arithmetic ([`Kernels`]) in AVX-512F code, the rest of the step in AVX2.
    Avx512,
    /// The whole step in AVX2 code.
    Avx2,
    /// Baseline code (SSE2 on x86-64).
    Baseline,
}

/// One lane of a [`PlantBatch`], borrowed ([`PlantBatch::lane`]).
#[derive(Debug)]
pub struct BatchLane<'a, const N: usize> {
    batch: &'a mut PlantBatch<N>,
    i: usize,
}

impl<const N: usize> FaultHost for BatchLane<'_, N> {
    fn base_supply_pressure(&self) -> f64 {
        self.batch.base[self.i].ps
    }
    fn spool_position(&self, j: usize) -> f64 {
        self.batch.x[spool_base(j)].0[self.i]
    }
    fn set_faults(&mut self, f: &PlantFaults) {
        self.batch.set_faults(self.i, f)
    }
}
