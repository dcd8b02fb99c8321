//! The single-rod double-acting cylinder of the linear axis (MODEL.md section 5).

use crate::kernel::Chambers;
use crate::params::CylinderParams;

impl CylinderParams {
    /// Chamber volumes `(VA, VB)` [m³] at position `xp` [m]:
    /// `VA = VLA + A1·xp`, `VB = VLB + A2·(L − xp)`.
    #[inline(always)]
    pub fn volumes(&self, xp: f64) -> (f64, f64) {
        Chambers::cylinder(self).volumes(xp)
    }

    /// Chamber pressure rates `(pA', pB')` [Pa/s] (no cavitation floor here):
    /// `pA' = βe/VA·(QA − A1·vp − q_lk)`, `pB' = βe/VB·(QB + A2·vp + q_lk)`.
    #[inline(always)]
    pub fn pressure_rates(
        &self,
        beta: f64,
        xp: f64,
        vp: f64,
        pa: f64,
        pb: f64,
        qa: f64,
        qb: f64,
    ) -> (f64, f64) {
        Chambers::cylinder(self).rates(beta, xp, vp, pa, pb, qa, qb)
    }

    /// Net force on the piston [N]: `pA·A1 − pB·A2 − kv·vp + F_L`, `F_L = M·g_x + F_ext`.
    #[inline(always)]
    pub fn force(&self, vp: f64, pa: f64, pb: f64, f_ext: f64) -> f64 {
        Chambers::cylinder(self).piston_force(vp, pa, pb, f_ext)
    }
}

#[cfg(test)]
mod tests {
    use crate::params::{CylinderParams, PlantParams};
    use crate::rk4::rk4_step;

    fn blocked(c: &CylinderParams, x0: [f64; 4], h: f64, n: usize, mut each: impl FnMut(&[f64; 4])) {
        let beta = 1e9;
        let mut x = x0;
        for _ in 0..n {
            rk4_step(&mut x, h, |x, d| {
                let (pa, pb) = c.pressure_rates(beta, x[0], x[1], x[2], x[3], 0.0, 0.0);
                d[0] = x[1];
                d[1] = c.force(x[1], x[2], x[3], 0.0) / c.mass;
                d[2] = pa;
                d[3] = pb;
            });
            each(&x);
        }
    }

    /// Period of small oscillations about the force balance, by zero crossings of vp.
    fn measured_period(c: &CylinderParams, xp0: f64, w: f64) -> f64 {
        let pb = 7e6;
        let pa = (pb * c.area_b - c.mass * c.gravity) / c.area_a;
        let period = 2.0 * core::f64::consts::PI / w;
        let h = period / 400.0;
        let (mut last, mut k, mut crossings) = (1e-4, 0, Vec::new());
        blocked(c, [xp0, 1e-4, pa, pb], h, (20.0 * period / h) as usize, |x| {
            k += 1;
            if last > 0.0 && x[1] <= 0.0 {
                crossings.push(k as f64 * h - h * x[1] / (x[1] - last));
            }
            last = x[1];
        });
        (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64
    }

    #[test]
    fn blocked_symmetric_cylinder_matches_the_textbook_frequency() {
        // A symmetric cylinder, A1 = A2 = A: ωh = sqrt(βe·A²·(1/VA + 1/VB)/M).
        let mut c = PlantParams::default().cylinder;
        c.leakage = 0.0;
        c.viscous_friction = 0.0;
        c.area_b = c.area_a;
        for xp0 in [0.02, 0.1, 0.18] {
            let (va, vb) = c.volumes(xp0);
            let w = (1e9 * c.area_a.powi(2) * (1.0 / va + 1.0 / vb) / c.mass).sqrt();
            let rel = (measured_period(&c, xp0, w) * w / (2.0 * core::f64::consts::PI) - 1.0).abs();
            // the issue asks for 2 %; small-amplitude linear theory holds far better
            assert!(rel < 1e-3, "xp0 {xp0}: rel {rel}");
        }
    }

    #[test]
    fn blocked_single_rod_cylinder_matches_its_frequency() {
        // Single rod: the two chambers are springs βe·A1²/VA and βe·A2²/VB in parallel.
        let mut c = PlantParams::default().cylinder;
        c.leakage = 0.0;
        c.viscous_friction = 0.0;
        for xp0 in [0.02, 0.1, 0.18] {
            let (va, vb) = c.volumes(xp0);
            let w = (1e9 * (c.area_a.powi(2) / va + c.area_b.powi(2) / vb) / c.mass).sqrt();
            let rel = (measured_period(&c, xp0, w) * w / (2.0 * core::f64::consts::PI) - 1.0).abs();
            assert!(rel < 1e-3, "xp0 {xp0}: rel {rel}");
        }
    }

    #[test]
    fn blocked_cylinder_keeps_its_fluid_mass() {
        let mut c = PlantParams::default().cylinder;
        c.leakage = 0.0;
        let beta = 1e9;
        let mass = |x: &[f64; 4]| {
            let (va, vb) = c.volumes(x[0]);
            ((x[2] / beta).exp() * va, (x[3] / beta).exp() * vb)
        };
        let x0 = [0.1, 0.05, 5e6, 7e6];
        let m0 = mass(&x0);
        let mut worst: f64 = 0.0;
        blocked(&c, x0, 2e-5, 20000, |x| {
            let m = mass(x);
            worst = worst
                .max(((m.0 - m0.0) / m0.0).abs())
                .max(((m.1 - m0.1) / m0.1).abs());
        });
        assert!(worst < 1e-10, "worst relative mass drift {worst}");
    }
}
