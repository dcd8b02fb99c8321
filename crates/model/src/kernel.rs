//! One derivative evaluation of the plant (MODEL.md sections 1–5, 7), written once over a
//! [`Lane`] type: `f64` for [`crate::Plant`], [`crate::lane::Lanes<N>`] for
//! [`crate::PlantBatch`]. The scalar plant's `Coeffs` carries an [`Eval<f64>`]; a batch
//! carries one `Eval<Lanes<N>>` whose lane `i` is the `Eval<f64>` of its plant `i`.

use crate::arm::{ArmL, sin_cos_l};
use crate::lane::{Lane, Lanes};
use crate::params::{CylinderParams, VaneParams};
use crate::plant::{Coeffs, Inputs, N_STATES, axis_base, spool_base};
use crate::valve::orifice_root_l;

/// `[f(0), f(1), …, f(K − 1)]` for the array sizes the derivative uses, written out: in a
/// batch a `[zero; K]` filled afterwards is a `memset` of `K` lane arrays on the stack
/// every evaluation (the compiler does not see that every element is overwritten), and
/// `core::array::from_fn`'s closure is not always inlined into the packed code.
macro_rules! by_index {
    ($k:tt, |$i:ident| $body:expr) => {
        by_index!(@ $k, $i, $body)
    };
    (@ 3, $i:ident, $b:expr) => {
        by_index!(@@ $i, $b; 0 1 2)
    };
    (@ 6, $i:ident, $b:expr) => {
        by_index!(@@ $i, $b; 0 1 2 3 4 5)
    };
    (@ 12, $i:ident, $b:expr) => {
        by_index!(@@ $i, $b; 0 1 2 3 4 5 6 7 8 9 10 11)
    };
    (@@ $i:ident, $b:expr; $($n:literal)*) => {
        [$({
            let $i: usize = $n;
            $b
        }),*]
    };
}

/// The two chambers of an actuator and its motion: `VA = VLA + A1·pos`,
/// `VB = VLB + A2·(L − pos)`; a vane has `A1 = A2 = D`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Chambers<T> {
    pub vla: T,
    pub vlb: T,
    pub a1: T,
    pub a2: T,
    pub stroke: T,
    /// Internal leakage conductance.
    pub leak: T,
    /// Viscous friction.
    pub kv: T,
    /// `M·g_x` of the piston (0 for a vane).
    pub mg: T,
}

impl Chambers<f64> {
    #[inline(always)]
    pub fn vane(v: &VaneParams) -> Self {
        Chambers {
            vla: v.dead_volume_a,
            vlb: v.dead_volume_b,
            a1: v.displacement,
            a2: v.displacement,
            stroke: v.stroke,
            leak: v.leakage,
            kv: v.viscous_friction,
            mg: 0.0,
        }
    }

    #[inline(always)]
    pub fn cylinder(c: &CylinderParams) -> Self {
        Chambers {
            vla: c.dead_volume_a,
            vlb: c.dead_volume_b,
            a1: c.area_a,
            a2: c.area_b,
            stroke: c.stroke,
            leak: c.leakage,
            kv: c.viscous_friction,
            mg: c.mass * c.gravity,
        }
    }
}

impl<T: Lane> Chambers<T> {
    /// `(VA, VB)`.
    #[inline(always)]
    pub fn volumes(&self, pos: T) -> (T, T) {
        (self.vla + self.a1 * pos, self.vlb + self.a2 * (self.stroke - pos))
    }

    /// `pA' = βe/VA·(QA − A1·v − q_lk)`, `pB' = βe/VB·(QB + A2·v + q_lk)`,
    /// `q_lk = g_lk·(pA − pB)`.
    #[inline(always)]
    pub fn rates(&self, beta: T, pos: T, vel: T, pa: T, pb: T, qa: T, qb: T) -> (T, T) {
        let (va, vb) = self.volumes(pos);
        let q_lk = self.leak * (pa - pb);
        (
            beta / va * (qa - self.a1 * vel - q_lk),
            beta / vb * (qb + self.a2 * vel + q_lk),
        )
    }

    /// Vane torque `D·(pA − pB) − kv·ω + τ_ext`.
    #[inline(always)]
    pub fn vane_torque(&self, omega: T, pa: T, pb: T, tau_ext: T) -> T {
        self.a1 * (pa - pb) - self.kv * omega + tau_ext
    }

    /// Piston force `pA·A1 − pB·A2 − kv·vp + M·g_x + F_ext`.
    #[inline(always)]
    pub fn piston_force(&self, vp: T, pa: T, pb: T, f_ext: T) -> T {
        pa * self.a1 - pb * self.a2 - self.kv * vp + self.mg + f_ext
    }
}

/// [`Inputs`] in lane form, `u` clamped.
#[derive(Debug, Clone, Copy)]
pub(crate) struct InputsL<T> {
    pub u: [T; 3],
    pub tau_ext: [T; 2],
    pub f_ext: T,
}

impl From<&Inputs> for InputsL<f64> {
    #[inline(always)]
    fn from(i: &Inputs) -> Self {
        InputsL {
            u: i.u,
            tau_ext: i.tau_ext,
            f_ext: i.f_ext,
        }
    }
}

/// What the derivative needs that is the same in the four stages of one step: the sine
/// and cosine of `q2 = θ2 − θ2_offset` at the step's start, and the pseudo-sections when
/// no spool moves (algebraic valve or every spool stuck, in every lane).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepConst<T> {
    /// `(q2, sin q2, cos q2)` at the start of the step.
    pub trig: (T, T, T),
    /// The twelve orifices' pseudo-sections, when constant over the step.
    pub sections: Option<[T; 12]>,
}

/// The coefficients of one derivative evaluation, with the plant faults folded in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Eval<T: Lane> {
    pub ps: T,
    pub pt: T,
    pub beta: T,
    pub pmin: T,
    pub tr2: T,
    /// Pseudo-section coefficients k1..k5.
    pub k: [T; 5],
    /// Spool `ωn²`, `2ζωn`, `Lv`, `La`.
    pub spool: [T; 4],
    /// Spool dynamics on.
    pub spool_on: T::Mask,
    /// No spool moves: algebraic valve, or every spool stuck.
    pub fixed: T::Mask,
    /// Per valve: the spool is stuck, and where.
    pub stuck: [T::Mask; 3],
    pub stuck_at: [T; 3],
    /// Vane 1, vane 2, cylinder.
    pub ch: [Chambers<T>; 3],
    pub arm: ArmL<T>,
    pub load: [T; 3],
    pub valve_extra: [T; 3],
    pub ext_leak: [T; 6],
    pub inv_mass: T,
    /// Per chamber (vane 1 A, B, vane 2 A, B, cylinder A, B), from `ch`: the dead volume,
    /// the area, the area signed as the motion enters the rate (A `−A1`, B `+A2`), the
    /// leakage conductance signed likewise (A `−g_lk`, B `+g_lk`). For the scalar
    /// plant's chamber rates in six-wide form.
    pub cv: [[T; 6]; 4],
}

impl Eval<f64> {
    /// All zero (a placeholder until [`Eval::of`]).
    pub const ZERO: Eval<f64> = Eval {
        ps: 0.0,
        pt: 0.0,
        beta: 0.0,
        pmin: 0.0,
        tr2: 0.0,
        k: [0.0; 5],
        spool: [0.0; 4],
        spool_on: false,
        fixed: false,
        stuck: [false; 3],
        stuck_at: [0.0; 3],
        ch: [Chambers {
            vla: 0.0,
            vlb: 0.0,
            a1: 0.0,
            a2: 0.0,
            stroke: 0.0,
            leak: 0.0,
            kv: 0.0,
            mg: 0.0,
        }; 3],
        arm: ArmL {
            a: 0.0,
            b: 0.0,
            d: 0.0,
            offset: 0.0,
        },
        load: [0.0; 3],
        valve_extra: [0.0; 3],
        ext_leak: [0.0; 6],
        inv_mass: 0.0,
        cv: [[0.0; 6]; 4],
    };

    /// From the scalar coefficients (faults already folded into `c`).
    pub fn of(c: &Coeffs) -> Self {
        let k = &c.k;
        Eval {
            ps: c.ps,
            pt: c.pt,
            beta: c.beta,
            pmin: c.pmin,
            tr2: c.tr2,
            k: [k.k1, k.k2, k.k3, k.k4, k.k5],
            spool: [c.spool.wn2, c.spool.two_zeta_wn, c.spool.lv, c.spool.la],
            spool_on: c.spool.enabled,
            fixed: !c.spool.enabled || c.stuck.iter().all(Option::is_some),
            stuck: c.stuck.map(|s| s.is_some()),
            stuck_at: c.stuck.map(|s| s.unwrap_or(0.0)),
            ch: [
                Chambers::vane(&c.vanes[0]),
                Chambers::vane(&c.vanes[1]),
                Chambers::cylinder(&c.cyl),
            ],
            arm: ArmL::of(&c.arm),
            load: c.load,
            valve_extra: c.valve_extra,
            ext_leak: c.ext_leak,
            inv_mass: c.inv_mass,
            cv: [[0.0; 6]; 4],
        }
        .with_chamber_vectors()
    }

    /// [`Eval::cv`] from [`Eval::ch`].
    fn with_chamber_vectors(mut self) -> Self {
        for (i, c) in self.ch.iter().enumerate() {
            let [a, b] = [2 * i, 2 * i + 1];
            self.cv[0][a] = c.vla;
            self.cv[0][b] = c.vlb;
            self.cv[1][a] = c.a1;
            self.cv[1][b] = c.a2;
            self.cv[2][a] = -c.a1;
            self.cv[2][b] = c.a2;
            self.cv[3][a] = -c.leak;
            self.cv[3][b] = c.leak;
        }
        self
    }
}

impl<const N: usize> Eval<Lanes<N>> {
    /// Every lane a copy of `e`.
    pub fn splat(e: &Eval<f64>) -> Self {
        let mut b = Eval {
            ps: Lanes::splat(0.0),
            pt: Lanes::splat(0.0),
            beta: Lanes::splat(0.0),
            pmin: Lanes::splat(0.0),
            tr2: Lanes::splat(0.0),
            k: [Lanes::splat(0.0); 5],
            spool: [Lanes::splat(0.0); 4],
            spool_on: [false; N],
            fixed: [false; N],
            stuck: [[false; N]; 3],
            stuck_at: [Lanes::splat(0.0); 3],
            ch: [Chambers {
                vla: Lanes::splat(0.0),
                vlb: Lanes::splat(0.0),
                a1: Lanes::splat(0.0),
                a2: Lanes::splat(0.0),
                stroke: Lanes::splat(0.0),
                leak: Lanes::splat(0.0),
                kv: Lanes::splat(0.0),
                mg: Lanes::splat(0.0),
            }; 3],
            arm: ArmL {
                a: Lanes::splat(0.0),
                b: Lanes::splat(0.0),
                d: Lanes::splat(0.0),
                offset: Lanes::splat(0.0),
            },
            load: [Lanes::splat(0.0); 3],
            valve_extra: [Lanes::splat(0.0); 3],
            ext_leak: [Lanes::splat(0.0); 6],
            inv_mass: Lanes::splat(0.0),
            cv: [[Lanes::splat(0.0); 6]; 4],
        };
        for i in 0..N {
            b.set_lane(i, e);
        }
        b
    }

    /// Lane `i` becomes `e`.
    pub fn set_lane(&mut self, i: usize, e: &Eval<f64>) {
        fn put<const N: usize, const K: usize>(d: &mut [Lanes<N>; K], i: usize, s: &[f64; K]) {
            for k in 0..K {
                d[k].0[i] = s[k];
            }
        }
        put(&mut self.k, i, &e.k);
        put(&mut self.spool, i, &e.spool);
        put(&mut self.stuck_at, i, &e.stuck_at);
        put(&mut self.load, i, &e.load);
        put(&mut self.valve_extra, i, &e.valve_extra);
        put(&mut self.ext_leak, i, &e.ext_leak);
        for k in 0..4 {
            put(&mut self.cv[k], i, &e.cv[k]);
        }
        let s = [
            &mut self.ps,
            &mut self.pt,
            &mut self.beta,
            &mut self.pmin,
            &mut self.tr2,
            &mut self.inv_mass,
        ];
        let v = [e.ps, e.pt, e.beta, e.pmin, e.tr2, e.inv_mass];
        for k in 0..6 {
            s[k].0[i] = v[k];
        }
        self.spool_on[i] = e.spool_on;
        self.fixed[i] = e.fixed;
        for j in 0..3 {
            self.stuck[j][i] = e.stuck[j];
            let (d, c) = (&mut self.ch[j], &e.ch[j]);
            let s = [
                &mut d.vla,
                &mut d.vlb,
                &mut d.a1,
                &mut d.a2,
                &mut d.stroke,
                &mut d.leak,
                &mut d.kv,
                &mut d.mg,
            ];
            let v = [c.vla, c.vlb, c.a1, c.a2, c.stroke, c.leak, c.kv, c.mg];
            for k in 0..8 {
                s[k].0[i] = v[k];
            }
        }
        self.arm.a.0[i] = e.arm.a;
        self.arm.b.0[i] = e.arm.b;
        self.arm.d.0[i] = e.arm.d;
        self.arm.offset.0[i] = e.arm.offset;
    }
}

impl<T: Lane> Eval<T> {
    /// Joint torques and piston force at state `x` with inputs `inp`.
    #[inline(always)]
    pub fn loads(&self, x: &[T; N_STATES], inp: &InputsL<T>) -> [T; 3] {
        [
            self.ch[0].vane_torque(x[1], x[2], x[3], inp.tau_ext[0] + self.load[0]),
            self.ch[1].vane_torque(x[5], x[6], x[7], inp.tau_ext[1] + self.load[1]),
            self.ch[2].piston_force(x[9], x[10], x[11], inp.f_ext + self.load[2]),
        ]
    }

    /// Accelerations of the three axes with the given modes (held axes: 0); `sc` is
    /// `(sin q2, cos q2)` at `x`.
    #[inline(always)]
    pub fn accelerations(
        &self,
        x: &[T; N_STATES],
        inp: &InputsL<T>,
        held: [T::Mask; 3],
        sc: (T, T),
    ) -> [T; 3] {
        let f = self.loads(x, inp);
        let t = self.arm.terms_sc(sc, x[1], x[5]);
        let a = t.accelerations([f[0], f[1]], [held[0], held[1]]);
        let [a2] = T::pick(
            held[2],
            #[inline(always)]
            || [T::splat(0.0)],
            #[inline(always)]
            || [f[2] * self.inv_mass],
        );
        [a[0], a[1], a2]
    }

    /// Generalised forces on the held axes (0 for free axes), for the stop-exit test; `sc`
    /// is `(sin q2, cos q2)` at `x`.
    #[inline(always)]
    pub fn stop_forces(&self, x: &[T; N_STATES], inp: &InputsL<T>, held: [T::Mask; 3], sc: (T, T)) -> [T; 3] {
        let f = self.loads(x, inp);
        let t = self.arm.terms_sc(sc, x[1], x[5]);
        let fa = t.constraint_forces([f[0], f[1]], [held[0], held[1]]);
        // a held piston has vp = 0, so its force is pA·A1 − pB·A2 + F_L
        let [f3] = T::pick(
            held[2],
            #[inline(always)]
            || [f[2]],
            #[inline(always)]
            || [T::splat(0.0)],
        );
        [fa[0], fa[1], f3]
    }

    /// `(sin q2, cos q2)` at `x`, from the step's start values.
    #[inline(always)]
    pub fn sin_cos(&self, x: &[T; N_STATES], k: &StepConst<T>) -> (T, T) {
        let (q0, s0, c0) = k.trig;
        T::sin_cos_near(x[4] - self.arm.offset, q0, s0, c0)
    }

    /// What stays the same over the step from state `x` with inputs `inp` (clamped).
    #[inline(always)]
    pub fn step_const(&self, x: &[T; N_STATES], inp: &InputsL<T>) -> StepConst<T> {
        let zero = T::splat(0.0);
        let mut k = StepConst {
            trig: (zero, zero, zero),
            sections: None,
        };
        self.step_const_into(x, inp, &mut k);
        k
    }

    /// [`Eval::step_const`] written into `k` (a batch keeps its own: returned by value,
    /// its lane arrays would be copied every step).
    #[inline(always)]
    pub fn step_const_into(&self, x: &[T; N_STATES], inp: &InputsL<T>, k: &mut StepConst<T>) {
        let q0 = x[4] - self.arm.offset;
        let (s0, c0) = sin_cos_l(q0);
        k.trig = (q0, s0, c0);
        k.sections = None;
        if T::all(self.fixed) {
            // written out, not `array::from_fn` (see `Lane::spool_accelerations`)
            let xs = [
                self.spool_held_at(0, inp.u[0]),
                self.spool_held_at(1, inp.u[1]),
                self.spool_held_at(2, inp.u[2]),
            ];
            k.sections = Some(self.sections(xs));
        }
    }

    /// Where spool `j` of an algebraic valve commanded to `u` is: `u`, or where a
    /// `valve_stuck` fault froze it.
    #[inline(always)]
    fn spool_held_at(&self, j: usize, u: T) -> T {
        T::pick(
            self.stuck[j],
            #[inline(always)]
            || [self.stuck_at[j]],
            #[inline(always)]
            || [u],
        )[0]
    }

    /// The pseudo-sections of the twelve orifices at spool positions `xs`, in the order of
    /// the roots in [`Eval::derivative`] (per valve supply→A, A→tank, supply→B, B→tank:
    /// `Ap, An, An, Ap`), with the faults folded in: a `valve_leak` adds to all four, an
    /// `external_leak` of a chamber to its tank orifice (it passes `c·root(p − Pt)` too).
    /// Without faults the additions are of 0 and change nothing.
    #[inline(always)]
    pub fn sections(&self, xs: [T; 3]) -> [T; 12] {
        let [k1, k2, k3, k4, k5] = self.k;
        // the six roots in one array, so that they vectorise: per valve [Ap's, An's]
        let mut root = [T::splat(0.0); 6];
        for j in 0..3 {
            let q = k3 * xs[j] * xs[j] + k5;
            let l = k4 * xs[j];
            root[2 * j] = q + l;
            root[2 * j + 1] = q - l;
        }
        T::sqrt6(&mut root);
        let mut g = [T::splat(0.0); 12];
        for j in 0..3 {
            let ap = k1 * xs[j] + k2 + root[2 * j];
            let an = -k1 * xs[j] + k2 + root[2 * j + 1];
            let e = self.valve_extra[j];
            g[4 * j] = ap + e;
            g[4 * j + 1] = an + e + self.ext_leak[2 * j];
            g[4 * j + 2] = an + e;
            g[4 * j + 3] = ap + e + self.ext_leak[2 * j + 1];
        }
        g
    }

    /// The six chamber pressure rates (per axis A, B) from the orifice flows through the
    /// sections `g`, before the cavitation floor: per chamber `c` (vane 1 A, B, vane 2 A, B,
    /// cylinder A, B), in six-wide arrays the compiler packs, `βe/V·((Q + s_A·v) + s_g·Δp)`
    /// with the signed area `s_A` and leakage `s_g` of [`Eval::cv`]: [`Chambers::rates`]'
    /// operations exactly (a negated product is the product of the negated factor, and
    /// `a − b` is `a + (−b)`, in IEEE arithmetic).
    #[inline(always)]
    fn chamber_rates(&self, x: &[T; N_STATES], g: &[T; 12]) -> [T; 6] {
        let zero = T::splat(0.0);
        let [vl, area, sarea, sleak] = &self.cv;
        // the chamber pressures, the axes' positions and velocities
        let p = [x[2], x[3], x[6], x[7], x[10], x[11]];
        // The twelve orifice roots, laid out for the compiler to vectorise: per chamber
        // [Ps − p, p − Pt].
        let mut r = [zero; 12];
        for c in 0..6 {
            r[2 * c] = self.ps - p[c];
            r[2 * c + 1] = p[c] - self.pt;
        }
        // The twelve orifice flows, each section times its root.
        let mut q = [zero; 12];
        for i in 0..12 {
            q[i] = g[i] * orifice_root_l(r[i], self.tr2);
        }
        // per chamber: the position term of its volume (A `pos`, B `L − pos`), its axis'
        // velocity and pressure difference pA − pB
        let mut ext = [zero; 6];
        let mut vel = [zero; 6];
        let mut dpab = [zero; 6];
        for i in 0..3 {
            let b = axis_base(i);
            ext[2 * i] = x[b];
            ext[2 * i + 1] = self.ch[i].stroke - x[b];
            vel[2 * i] = x[b + 1];
            vel[2 * i + 1] = x[b + 1];
            let d = p[2 * i] - p[2 * i + 1];
            dpab[2 * i] = d;
            dpab[2 * i + 1] = d;
        }
        let mut dp = [zero; 6];
        for c in 0..6 {
            let v = vl[c] + area[c] * ext[c];
            let net = ((q[2 * c] - q[2 * c + 1]) + sarea[c] * vel[c]) + sleak[c] * dpab[c];
            dp[c] = self.beta / v * net;
        }
        dp
    }

    /// [`Eval::chamber_rates`] for a wide batch ([`Lane::WIDE`]): the same operations, the
    /// arrays written out element by element ([`by_index`]) instead of zeroed and filled.
    /// For a wide batch that saves a `memset` of 30 lane arrays per evaluation and lets
    /// the values stay in registers (batch of 8: 205 → 135 ns per plant-step on a Zen 5
    /// class machine); for one plant it would stop the compiler packing the twelve roots
    /// into 256-bit instructions (+12 % instructions), so the scalar plant keeps the loops.
    #[inline(always)]
    fn chamber_rates_wide(&self, x: &[T; N_STATES], g: &[T; 12]) -> [T; 6] {
        let r = by_index!(12, |i| {
            // the chamber of valve i/4: A for its first two orifices, B for the others
            let p = x[4 * (i / 4) + 2 + (i % 4) / 2];
            if i.is_multiple_of(2) {
                self.ps - p
            } else {
                p - self.pt
            }
        });
        let q = by_index!(12, |i| g[i] * orifice_root_l(r[i], self.tr2));
        let rates = by_index!(3, |i| {
            let b = axis_base(i);
            let qa = q[4 * i] - q[4 * i + 1];
            let qb = q[4 * i + 2] - q[4 * i + 3];
            self.ch[i].rates(self.beta, x[b], x[b + 1], x[b + 2], x[b + 3], qa, qb)
        });
        by_index!(6, |i| if i.is_multiple_of(2) {
            rates[i / 2].0
        } else {
            rates[i / 2].1
        })
    }

    /// The state derivative with inputs held (`u` already clamped) and modes fixed;
    /// `k` from [`Eval::step_const`] at the step's start.
    #[inline(always)]
    pub fn derivative(
        &self,
        x: &[T; N_STATES],
        inp: &InputsL<T>,
        held: [T::Mask; 3],
        k: &StepConst<T>,
        dx: &mut [T; N_STATES],
    ) {
        let zero = T::splat(0.0);
        // Spools and pseudo-sections.
        let mut xs = [zero; 3];
        // the three spools' accelerations together (used where a spool moves)
        let acc = T::spool_accelerations(
            self.spool,
            inp.u,
            core::array::from_fn(|j| x[spool_base(j)]),
            core::array::from_fn(|j| x[spool_base(j) + 1]),
        );
        for j in 0..3 {
            let b = spool_base(j);
            // valve_stuck: the spool held where the fault froze it; an algebraic valve
            // follows its command
            let [p, v, a] = T::pick(
                self.stuck[j],
                #[inline(always)]
                || [self.stuck_at[j], zero, zero],
                #[inline(always)]
                || {
                    T::pick(
                        self.spool_on,
                        #[inline(always)]
                        || [x[b], x[b + 1], acc[j]],
                        #[inline(always)]
                        || [inp.u[j], zero, zero],
                    )
                },
            );
            xs[j] = p;
            dx[b] = v;
            dx[b + 1] = a;
        }
        let g = match k.sections {
            Some(g) => g,
            None => self.sections(xs),
        };
        // The twelve orifice flows and the six chamber rates.
        let dp = if T::WIDE {
            self.chamber_rates_wide(x, &g)
        } else {
            self.chamber_rates(x, &g)
        };
        // Cavitation floor: a pressure at or below p_min does not fall further.
        for i in 0..3 {
            for s in 0..2 {
                let idx = 4 * i + 2 + s;
                let d = dp[2 * i + s];
                dx[idx] = T::select(x[idx].le(self.pmin) & d.lt(zero), zero, d);
            }
        }
        // Mechanics.
        let acc = self.accelerations(x, inp, held, self.sin_cos(x, k));
        for i in 0..3 {
            let b = axis_base(i);
            [dx[b]] = T::pick(
                held[i],
                #[inline(always)]
                || [zero],
                #[inline(always)]
                || [x[b + 1]],
            );
            dx[b + 1] = acc[i];
        }
    }
}
