//! The PD position controller (the paper's op-amp PD boards).

/// PD gains and limits. Units follow the axis: for a vane axis `kp` is in 1/rad and `kd`
/// in s/rad; for the cylinder 1/m and s/m (the output is a normalised valve command).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PdGains {
    /// Proportional gain Kp [1/rad or 1/m].
    pub kp: f64,
    /// Derivative gain Kd [s/rad or s/m].
    pub kd: f64,
    /// Time constant Tf of the derivative's first-order filter [s] (default 1e-3; 0 = none).
    #[cfg_attr(feature = "serde", serde(default = "default_filter"))]
    pub filter: f64,
    /// Output saturation: the command is clamped to ±limit (default 1, full stroke).
    #[cfg_attr(feature = "serde", serde(default = "default_limit"))]
    pub limit: f64,
}

#[cfg(feature = "serde")]
fn default_filter() -> f64 {
    1e-3
}
#[cfg(feature = "serde")]
fn default_limit() -> f64 {
    1.0
}

/// A discrete PD controller sampled every `h` seconds:
/// `u = sat(Kp·e + D)`, with `Tf·D' + D = Kd·ė` discretised by backward Euler,
/// `D_k = (Tf·D_{k−1} + Kd·(e_k − e_{k−1}))/(Tf + h)`, and `e = reference − measured`.
/// The first update takes `e_{−1} = e_0`, so a start with an error gives no derivative kick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pd {
    /// The gains.
    pub gains: PdGains,
    h: f64,
    prev_e: Option<f64>,
    d: f64,
}

impl Pd {
    /// A controller at rest, sampled every `h` [s].
    pub fn new(gains: PdGains, h: f64) -> Pd {
        Pd {
            gains,
            h,
            prev_e: None,
            d: 0.0,
        }
    }

    /// Forgets the derivative's history.
    pub fn reset(&mut self) {
        self.prev_e = None;
        self.d = 0.0;
    }

    /// One sample: returns the saturated command for this reference and measurement.
    #[inline]
    pub fn update(&mut self, reference: f64, measured: f64) -> f64 {
        let g = &self.gains;
        let e = reference - measured;
        let de = e - self.prev_e.unwrap_or(e);
        self.prev_e = Some(e);
        self.d = (g.filter * self.d + g.kd * de) / (g.filter + self.h);
        (g.kp * e + self.d).clamp(-g.limit, g.limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_is_kp_times_the_error_clamped_to_the_limit() {
        let mut pd = Pd::new(
            PdGains {
                kp: 2.0,
                kd: 0.0,
                filter: 0.0,
                limit: 1.0,
            },
            1e-3,
        );
        assert!((pd.update(0.3, 0.1) - 0.4).abs() < 1e-15);
        assert_eq!(pd.update(5.0, 0.0), 1.0);
        assert_eq!(pd.update(-5.0, 0.0), -1.0);
    }

    #[test]
    fn derivative_of_a_ramp_settles_to_kd_times_slope() {
        // e = t: the filtered derivative tends to Kd·1 with time constant Tf
        let (h, tf, kd) = (1e-3, 5e-3, 0.2);
        let mut pd = Pd::new(
            PdGains {
                kp: 0.0,
                kd,
                filter: tf,
                limit: 10.0,
            },
            h,
        );
        let mut u = 0.0;
        for k in 0..200 {
            u = pd.update(k as f64 * h, 0.0);
        }
        assert!((u - kd).abs() < 1e-9, "{u}");
        // after one filter time constant of the ramp, about 1 − e^{-1} of the way there
        let mut pd = Pd::new(
            PdGains {
                kp: 0.0,
                kd,
                filter: tf,
                limit: 10.0,
            },
            h,
        );
        let mut u = 0.0;
        for k in 0..=5 {
            u = pd.update(k as f64 * h, 0.0);
        }
        let expect = kd * (1.0 - (1.0 / (1.0 + h / tf)).powi(5));
        assert!((u - expect).abs() < 1e-12);
        assert!((u / kd - (1.0 - (-1.0f64).exp())).abs() < 0.05);
    }

    #[test]
    fn no_derivative_kick_on_the_first_sample() {
        let mut pd = Pd::new(
            PdGains {
                kp: 0.0,
                kd: 1.0,
                filter: 0.0,
                limit: 10.0,
            },
            1e-3,
        );
        assert_eq!(pd.update(1.0, 0.0), 0.0);
    }
}
