//! A straightforward reference implementation of the model's step, written directly from
//! MODEL.md: the cost yardstick of issue 14 ("single step ≤ 0.25× a straightforward
//! implementation of the same model"), used by the `step` bench and `examples/step_cost.rs`,
//! and checked against [`hydrohil_model::Plant`] by `tests/straightforward.rs`.
//!
//! It is **deliberately naive**: what a competent engineer writes from the spec without
//! thinking about speed. Plain `f64`; `sqrt` and `powf` where MODEL.md writes roots and
//! powers; divisions as written; `sin`/`cos` of the joint angle and the inertia matrix from
//! its full formulas in every derivative evaluation; a `derivative` that returns a fresh
//! array; classic RK4 with four stage arrays; then the per-step rules of MODEL.md sections
//! 2, 6, 7 and 8 (stop exits, spool clamps, cavitation floor, stop entries and impacts,
//! published accelerations). No SIMD, no precomputed reciprocals, nothing of
//! `hydrohil_model` but the numbers of `PlantParams::default()` (the valve's k1..k5 are
//! solved here from its data sheet). Default plant only: spool dynamics on, no faults, no
//! external loads. It does the plant step's work and no more: the published accelerations
//! come from the mechanics alone (not a fifth full derivative), and the state is checked
//! for non-finite values (the plant reports them; this one panics).

// Index loops over the axes, as the spec numbers them (the model crate allows them too).
#![allow(clippy::needless_range_loop)]

use hydrohil_model::PlantParams;

/// End-stop mode of one axis (MODEL.md section 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// Held at the lower limit.
    Left,
    /// Free.
    Free,
    /// Held at the upper limit.
    Right,
}

impl Stop {
    /// −1, 0, 1 (as `hydrohil_model::Mode::as_f64`).
    pub fn as_f64(self) -> f64 {
        match self {
            Stop::Left => -1.0,
            Stop::Free => 0.0,
            Stop::Right => 1.0,
        }
    }

    fn held(self) -> bool {
        self != Stop::Free
    }
}

/// One actuator's chambers and friction: a vane (`a1 = a2 = D`, stroke θmax) or the
/// cylinder (`a1 = A1`, `a2 = A2`, stroke L).
#[derive(Debug, Clone, Copy)]
struct Actuator {
    a1: f64,
    a2: f64,
    stroke: f64,
    kv: f64,
    g_lk: f64,
    vla: f64,
    vlb: f64,
}

/// The plant, stepped by [`Straightforward::step`].
#[derive(Debug, Clone)]
pub struct Straightforward {
    ps: f64,
    pt: f64,
    beta: f64,
    p_min: f64,
    dp_tr: f64,
    k1: f64,
    k2: f64,
    k3: f64,
    k4: f64,
    k5: f64,
    wn: f64,
    zeta: f64,
    lv: f64,
    la: f64,
    /// Vane 1, vane 2, cylinder.
    act: [Actuator; 3],
    m1: f64,
    i1: f64,
    lc1: f64,
    l1: f64,
    m2: f64,
    i2: f64,
    lc2: f64,
    theta2_offset: f64,
    mass: f64,
    g_x: f64,
    h: f64,
    x: [f64; 18],
    modes: [Stop; 3],
    acc: [f64; 3],
    steps: u64,
}

impl Straightforward {
    /// The default plant of MODEL.md at its initial state, RK4 step `h` [s].
    pub fn new(h: f64) -> Self {
        let p = PlantParams::default();
        let (k1, k2, k3, k4, k5) = fit_valve(
            &p.valve
                .datasheet
                .expect("the default valve is given by its data sheet"),
        );
        let vane = |v: &hydrohil_model::VaneParams| Actuator {
            a1: v.displacement,
            a2: v.displacement,
            stroke: v.stroke,
            kv: v.viscous_friction,
            g_lk: v.leakage,
            vla: v.dead_volume_a,
            vlb: v.dead_volume_b,
        };
        let c = &p.cylinder;
        let s = &p.valve.spool;
        let ps = p.supply.pressure;
        let mut x = [0.0; 18];
        x[0] = p.vane1.stroke / 2.0;
        x[2] = ps / 2.0;
        x[3] = ps / 2.0;
        x[4] = p.vane2.stroke / 2.0;
        x[6] = ps / 2.0;
        x[7] = ps / 2.0;
        x[8] = c.stroke / 2.0;
        x[11] = ps / 2.0;
        x[10] = (x[11] * c.area_b - c.mass * c.gravity) / c.area_a;
        Straightforward {
            ps,
            pt: p.supply.tank_pressure,
            beta: p.fluid.bulk_modulus,
            p_min: p.fluid.min_pressure,
            dp_tr: p.valve.transition_pressure,
            k1,
            k2,
            k3,
            k4,
            k5,
            wn: 2.0 * std::f64::consts::PI * s.natural_frequency,
            zeta: s.damping,
            lv: s.velocity_limit,
            la: s.acceleration_limit,
            act: [
                vane(&p.vane1),
                vane(&p.vane2),
                Actuator {
                    a1: c.area_a,
                    a2: c.area_b,
                    stroke: c.stroke,
                    kv: c.viscous_friction,
                    g_lk: c.leakage,
                    vla: c.dead_volume_a,
                    vlb: c.dead_volume_b,
                },
            ],
            m1: p.arm.m1,
            i1: p.arm.i1,
            lc1: p.arm.lc1,
            l1: p.arm.l1,
            m2: p.arm.m2,
            i2: p.arm.i2,
            lc2: p.arm.lc2,
            theta2_offset: p.arm.theta2_offset,
            mass: c.mass,
            g_x: c.gravity,
            h,
            x,
            modes: [Stop::Free; 3],
            acc: [0.0; 3],
            steps: 0,
        }
    }

    /// The state `[θ1, ω1, p1a, p1b, θ2, ω2, p2a, p2b, xp, vp, p3a, p3b, xs1, vs1, xs2,
    /// vs2, xs3, vs3]`.
    pub fn state(&self) -> &[f64; 18] {
        &self.x
    }

    /// The end-stop modes.
    pub fn modes(&self) -> [Stop; 3] {
        self.modes
    }

    /// The published accelerations α1, α2, ap of the last step.
    pub fn acc(&self) -> [f64; 3] {
        self.acc
    }

    /// Simulation time [s].
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.h
    }

    /// `Ap(x) = k1·x + k2 + sqrt(k3·x² + k4·x + k5)`.
    fn ap(&self, x: f64) -> f64 {
        self.k1 * x + self.k2 + (self.k3 * x * x + self.k4 * x + self.k5).sqrt()
    }

    /// `An(x) = Ap(−x)`.
    fn an(&self, x: f64) -> f64 {
        self.ap(-x)
    }

    /// The regularised signed root `f(Δp) = Δp / (Δp² + Δp_tr²)^(1/4)`.
    fn f(&self, dp: f64) -> f64 {
        dp / (dp * dp + self.dp_tr * self.dp_tr).powf(0.25)
    }

    /// Flows into chambers A and B of a valve at spool position `xs`.
    fn valve_flows(&self, xs: f64, pa: f64, pb: f64) -> (f64, f64) {
        let (ap, an) = (self.ap(xs), self.an(xs));
        let q_s1 = ap * self.f(self.ps - pa);
        let q_s2 = an * self.f(self.ps - pb);
        let q_1t = an * self.f(pa - self.pt);
        let q_2t = ap * self.f(pb - self.pt);
        (q_s1 - q_1t, q_s2 - q_2t)
    }

    /// Spool acceleration with its limits (MODEL.md section 2).
    fn spool_acceleration(&self, u: f64, xs: f64, vs: f64) -> f64 {
        let mut a = self.wn * self.wn * (u.clamp(-1.0, 1.0) - xs) - 2.0 * self.zeta * self.wn * vs;
        a = a.clamp(-self.la, self.la);
        if (vs >= self.lv && a > 0.0) || (vs <= -self.lv && a < 0.0) {
            a = 0.0;
        }
        if (xs >= 1.0 && a > 0.0) || (xs <= -1.0 && a < 0.0) {
            a = 0.0;
        }
        a
    }

    /// Joint torques τ1, τ2 and the piston force (no external loads).
    fn loads(&self, x: &[f64; 18]) -> [f64; 3] {
        let [v1, v2, c] = &self.act;
        let tau1 = v1.a1 * (x[2] - x[3]) - v1.kv * x[1];
        let tau2 = v2.a1 * (x[6] - x[7]) - v2.kv * x[5];
        let f_l = self.mass * self.g_x;
        let force = x[10] * c.a1 - x[11] * c.a2 - c.kv * x[9] + f_l;
        [tau1, tau2, force]
    }

    /// Inertia matrix `(J11, J12, J22)` and velocity terms `(h1, h2)` at `x`.
    fn arm_terms(&self, x: &[f64; 18]) -> (f64, f64, f64, f64, f64) {
        let (m1, m2, l1, lc1, lc2) = (self.m1, self.m2, self.l1, self.lc1, self.lc2);
        let q2 = x[4] - self.theta2_offset;
        let (s, c) = (q2.sin(), q2.cos());
        let (w1, w2) = (x[1], x[5]);
        let j11 = m1 * lc1 * lc1 + self.i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c) + self.i2;
        let j12 = m2 * l1 * lc2 * c + m2 * lc2 * lc2 + self.i2;
        let j22 = m2 * lc2 * lc2 + self.i2;
        let h1 = -m2 * l1 * lc2 * s * (2.0 * w1 * w2 + w2 * w2);
        let h2 = m2 * l1 * lc2 * s * w1 * w1;
        (j11, j12, j22, h1, h2)
    }

    /// Accelerations of the three axes at `x` with the current modes (held axes: 0).
    fn accelerations(&self, x: &[f64; 18]) -> [f64; 3] {
        let [tau1, tau2, force] = self.loads(x);
        let (j11, j12, j22, h1, h2) = self.arm_terms(x);
        let j21 = j12;
        let (a1, a2) = match (self.modes[0].held(), self.modes[1].held()) {
            (false, false) => {
                let det = j11 * j22 - j12 * j21;
                (
                    (j22 * (tau1 - h1) - j12 * (tau2 - h2)) / det,
                    (-j21 * (tau1 - h1) + j11 * (tau2 - h2)) / det,
                )
            }
            (true, false) => (0.0, (tau2 - h2) / j22),
            (false, true) => ((tau1 - h1) / j11, 0.0),
            (true, true) => (0.0, 0.0),
        };
        let a3 = if self.modes[2].held() {
            0.0
        } else {
            force / self.mass
        };
        [a1, a2, a3]
    }

    /// The generalised forces on the held axes (MODEL.md section 6), 0 on free ones.
    fn stop_forces(&self, x: &[f64; 18]) -> [f64; 3] {
        let [tau1, tau2, _] = self.loads(x);
        let (j11, j12, j22, h1, h2) = self.arm_terms(x);
        let j21 = j12;
        let (f1, f2) = match (self.modes[0].held(), self.modes[1].held()) {
            (false, false) => (0.0, 0.0),
            (true, false) => {
                let acc2 = (tau2 - h2) / j22;
                (tau1 - h1 - j12 * acc2, 0.0)
            }
            (false, true) => {
                let acc1 = (tau1 - h1) / j11;
                (0.0, tau2 - h2 - j21 * acc1)
            }
            (true, true) => (tau1 - h1, tau2 - h2),
        };
        let c = &self.act[2];
        let f3 = if self.modes[2].held() {
            x[10] * c.a1 - x[11] * c.a2 + self.mass * self.g_x
        } else {
            0.0
        };
        [f1, f2, f3]
    }

    /// The state derivative at `x` with valve commands `u`, modes held fixed.
    pub fn derivative(&self, x: &[f64; 18], u: &[f64; 3]) -> [f64; 18] {
        let mut dx = [0.0; 18];
        // Spools.
        for j in 0..3 {
            let (xs, vs) = (x[12 + 2 * j], x[13 + 2 * j]);
            dx[12 + 2 * j] = vs;
            dx[13 + 2 * j] = self.spool_acceleration(u[j], xs, vs);
        }
        // Chambers: VA = VLA + A1·pos, VB = VLB + A2·(L − pos).
        for i in 0..3 {
            let a = &self.act[i];
            let (pos, vel, pa, pb) = (x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]);
            let (qa, qb) = self.valve_flows(x[12 + 2 * i], pa, pb);
            let va = a.vla + a.a1 * pos;
            let vb = a.vlb + a.a2 * (a.stroke - pos);
            let q_lk = a.g_lk * (pa - pb);
            let mut dpa = self.beta / va * (qa - a.a1 * vel - q_lk);
            let mut dpb = self.beta / vb * (qb + a.a2 * vel + q_lk);
            // Cavitation floor.
            if pa <= self.p_min && dpa < 0.0 {
                dpa = 0.0;
            }
            if pb <= self.p_min && dpb < 0.0 {
                dpb = 0.0;
            }
            dx[4 * i + 2] = dpa;
            dx[4 * i + 3] = dpb;
        }
        // Mechanics.
        let acc = self.accelerations(x);
        for i in 0..3 {
            dx[4 * i] = if self.modes[i].held() { 0.0 } else { x[4 * i + 1] };
            dx[4 * i + 1] = acc[i];
        }
        dx
    }

    /// One step of h with valve commands `u` (held over the step); returns the new state.
    pub fn step(&mut self, u: [f64; 3]) -> [f64; 18] {
        let h = self.h;
        // Stop exits, from the state and modes at the start of the step.
        if self.modes.iter().any(|m| m.held()) {
            let f = self.stop_forces(&self.x);
            for i in 0..3 {
                if (self.modes[i] == Stop::Left && f[i] > 0.0) || (self.modes[i] == Stop::Right && f[i] < 0.0)
                {
                    self.modes[i] = Stop::Free;
                }
            }
        }
        // RK4 with the modes fixed.
        let x = self.x;
        let k1 = self.derivative(&x, &u);
        let mut s = [0.0; 18];
        for i in 0..18 {
            s[i] = x[i] + h / 2.0 * k1[i];
        }
        let k2 = self.derivative(&s, &u);
        for i in 0..18 {
            s[i] = x[i] + h / 2.0 * k2[i];
        }
        let k3 = self.derivative(&s, &u);
        for i in 0..18 {
            s[i] = x[i] + h * k3[i];
        }
        let k4 = self.derivative(&s, &u);
        let mut x = x;
        for i in 0..18 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        // Spool clamps.
        for j in 0..3 {
            let (ix, iv) = (12 + 2 * j, 13 + 2 * j);
            x[iv] = x[iv].clamp(-self.lv, self.lv);
            if x[ix] > 1.0 {
                x[ix] = 1.0;
                x[iv] = 0.0;
            } else if x[ix] < -1.0 {
                x[ix] = -1.0;
                x[iv] = 0.0;
            }
        }
        // Cavitation floor.
        for i in 0..3 {
            for k in [4 * i + 2, 4 * i + 3] {
                if x[k] < self.p_min {
                    x[k] = self.p_min;
                }
            }
        }
        // Stop entries.
        let mut entered = [false; 3];
        for i in 0..3 {
            if self.modes[i] == Stop::Free {
                let stroke = self.act[i].stroke;
                if x[4 * i] <= 0.0 {
                    x[4 * i] = 0.0;
                    self.modes[i] = Stop::Left;
                    entered[i] = true;
                } else if x[4 * i] >= stroke {
                    x[4 * i] = stroke;
                    self.modes[i] = Stop::Right;
                    entered[i] = true;
                }
            }
        }
        // Impacts: plastic; the joint still free keeps its generalised momentum.
        if self.modes[0].held() && self.modes[1].held() {
            x[1] = 0.0;
            x[5] = 0.0;
        } else if entered[0] || entered[1] {
            let (j11, j12, j22, _, _) = self.arm_terms(&x);
            let j21 = j12;
            if entered[0] {
                x[5] += j21 / j22 * x[1];
                x[1] = 0.0;
            } else {
                x[1] += j12 / j11 * x[5];
                x[5] = 0.0;
            }
        }
        if self.modes[2].held() {
            x[9] = 0.0;
        }
        assert!(
            x.iter().all(|v| v.is_finite()),
            "non-finite state at t = {}",
            self.time()
        );
        self.x = x;
        self.steps += 1;
        // Published accelerations: the derivative's, at the post-step state and modes.
        self.acc = self.accelerations(&self.x);
        self.x
    }
}

/// k1..k5 of the default valve from its static characteristics (MODEL.md section 2): the
/// five conditions with `a = sqrt(k3)`, `b = sqrt(k5)` leave one equation, `Ap(1) = Qn /
/// sqrt(Δpn)`, in `b`, solved by bisection.
fn fit_valve(ds: &hydrohil_model::ValveDataSheet) -> (f64, f64, f64, f64, f64) {
    let a0 = ds.leakage_flow / (2.0 * ds.leakage_supply_pressure).sqrt(); // Ap(0)
    let a0_slope = ds.pressure_gain * a0 / 2.0; // Ap'(0)
    let a1 = ds.nominal_flow / ds.nominal_pressure_drop.sqrt(); // Ap(1)
    let (s, r) = (ds.closed_slope, ds.closed_ratio);
    // k1 = s + a, k2 = A0 − b (Ap(0)); k4 = 2a·(k2 − r·A0) (residual); Ap'(0) = s + a·(1 −
    // r)·A0/b gives a = c·b.
    let c = (a0_slope - s) / ((1.0 - r) * a0);
    let ks = |b: f64| {
        let a = c * b;
        (s + a, a0 - b, a * a, 2.0 * a * (a0 - b - r * a0), b * b)
    };
    let g = |b: f64| {
        let (k1, k2, k3, k4, k5) = ks(b);
        k1 + k2 + (k3 + k4 + k5).sqrt() - a1
    };
    let (mut lo, mut hi) = (0.0, a0);
    while g(hi) <= 0.0 {
        hi *= 2.0;
    }
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    ks(0.5 * (lo + hi))
}
