//! The rotary vane actuator of joints 1 and 2 (MODEL.md section 3).

use crate::kernel::Chambers;
use crate::params::VaneParams;

impl VaneParams {
    /// Chamber volumes `(VA, VB)` [m³] at angle `theta` [rad]:
    /// `VA = VLA + D·θ`, `VB = VLB + D·(θmax − θ)`.
    #[inline(always)]
    pub fn volumes(&self, theta: f64) -> (f64, f64) {
        Chambers::vane(self).volumes(theta)
    }

    /// Chamber pressure rates `(pA', pB')` [Pa/s] for valve flows `qa`, `qb` into the
    /// chambers [m³/s] and bulk modulus `beta` [Pa] (no cavitation floor here):
    /// `pA' = βe/VA·(QA − D·ω − q_lk)`, `pB' = βe/VB·(QB + D·ω + q_lk)`, `q_lk = g_lk·(pA − pB)`.
    #[inline(always)]
    pub fn pressure_rates(
        &self,
        beta: f64,
        theta: f64,
        omega: f64,
        pa: f64,
        pb: f64,
        qa: f64,
        qb: f64,
    ) -> (f64, f64) {
        Chambers::vane(self).rates(beta, theta, omega, pa, pb, qa, qb)
    }

    /// Torque on the joint [N m]: `D·(pA − pB) − kv·ω + τ_ext` (100 % mechanical efficiency).
    #[inline(always)]
    pub fn torque(&self, omega: f64, pa: f64, pb: f64, tau_ext: f64) -> f64 {
        Chambers::vane(self).vane_torque(omega, pa, pb, tau_ext)
    }
}

#[cfg(test)]
mod tests {
    use crate::params::PlantParams;
    use crate::rk4::rk4_step;

    /// Integrates a blocked vane (no valve flow) against a fixed inertia `j`.
    fn blocked(
        v: &crate::params::VaneParams,
        j: f64,
        x0: [f64; 4],
        h: f64,
        n: usize,
        mut each: impl FnMut(&[f64; 4]),
    ) {
        let beta = 1e9;
        let mut x = x0;
        for _ in 0..n {
            rk4_step(&mut x, h, |x, d| {
                let (pa, pb) = v.pressure_rates(beta, x[0], x[1], x[2], x[3], 0.0, 0.0);
                d[0] = x[1];
                d[1] = v.torque(x[1], x[2], x[3], 0.0) / j;
                d[2] = pa;
                d[3] = pb;
            });
            each(&x);
        }
    }

    #[test]
    fn blocked_vane_oscillates_at_the_hydraulic_natural_frequency() {
        let mut v = PlantParams::default().vane1;
        v.leakage = 0.0;
        v.viscous_friction = 0.0;
        let j = 4.67;
        let beta = 1e9;
        for theta0 in [1.0, 2.355, 4.0] {
            let (va, vb) = v.volumes(theta0);
            let w = (beta * v.displacement.powi(2) * (1.0 / va + 1.0 / vb) / j).sqrt();
            // small push: 1e-3 rad/s, count zero crossings of ω over 20 periods
            let period = 2.0 * core::f64::consts::PI / w;
            let h = period / 400.0;
            let n = (20.0 * period / h) as usize;
            let mut last = 1e-3;
            let mut crossings = Vec::new();
            let mut k = 0;
            blocked(&v, j, [theta0, 1e-3, 7e6, 7e6], h, n, |x| {
                k += 1;
                if last > 0.0 && x[1] <= 0.0 {
                    crossings.push(k as f64 * h - h * x[1] / (x[1] - last));
                }
                last = x[1];
            });
            let measured = (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64;
            let rel = (measured / period - 1.0).abs();
            assert!(rel < 0.02, "theta0 {theta0}: rel {rel}");
            // the linear theory is exact to O(amplitude); with 1e-3 rad/s it is far better than 2 %
            assert!(rel < 1e-3, "theta0 {theta0}: rel {rel}");
        }
    }

    #[test]
    fn blocked_vane_keeps_its_fluid_mass() {
        // Without valve flow and leakage the mass in each chamber, ρ(p)·V with
        // ρ = ρ0·exp(p/βe), is constant; RK4 keeps it to its truncation error.
        let mut v = PlantParams::default().vane1;
        v.leakage = 0.0;
        let beta = 1e9;
        let mass = |x: &[f64; 4]| {
            let (va, vb) = v.volumes(x[0]);
            ((x[2] / beta).exp() * va, (x[3] / beta).exp() * vb)
        };
        let x0 = [2.0, 0.5, 8e6, 6e6];
        let m0 = mass(&x0);
        let mut worst: f64 = 0.0;
        blocked(&v, 4.67, x0, 1e-4, 20000, |x| {
            let m = mass(x);
            worst = worst
                .max(((m.0 - m0.0) / m0.0).abs())
                .max(((m.1 - m0.1) / m0.1).abs());
        });
        assert!(worst < 1e-10, "worst relative mass drift {worst}");
    }
}
