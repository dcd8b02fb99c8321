//! Frequency response of the non-linear spool model (MODEL.md section 2, "Spool dynamics")
//! by simulation: a sine command `u = A·sin(2πft)` is integrated with RK4 until the periodic
//! steady state, then the first harmonic of `xs` is taken by Fourier projection over whole
//! periods. The amplitude ratio and phase are those of `xs` against `u`, so the velocity and
//! acceleration limits show up as an amplitude-dependent loss of bandwidth.

use std::f64::consts::PI;

use hydrohil_model::SpoolParams;
use hydrohil_model::rk4::rk4_step;
use hydrohil_model::spool::Spool;

/// Settings of [`frequency_response`].
#[derive(Debug, Clone, PartialEq)]
pub struct BodeOptions {
    /// Command amplitudes as fractions of full stroke (default 0.05, 0.25, 1.0).
    pub amplitudes: Vec<f64>,
    /// Lowest frequency [Hz] (default 1).
    pub f_min: f64,
    /// Highest frequency [Hz] (default 500).
    pub f_max: f64,
    /// Number of log-spaced frequencies (default 40).
    pub n_freq: usize,
    /// Largest RK4 step [s] (default 1e-5: 200 steps per period at 500 Hz, hωn = 0.005).
    pub h_max: f64,
    /// Minimum time simulated before the measurement [s] (default 0.1 s, 35 time constants
    /// 1/(ζωn) of the default spool).
    pub settle_time: f64,
}

impl Default for BodeOptions {
    fn default() -> Self {
        BodeOptions {
            amplitudes: vec![0.05, 0.25, 1.0],
            f_min: 1.0,
            f_max: 500.0,
            n_freq: 40,
            h_max: 1e-5,
            settle_time: 0.1,
        }
    }
}

/// One frequency of one curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodePoint {
    /// Frequency [Hz].
    pub frequency: f64,
    /// First-harmonic amplitude ratio |Xs1|/A [dB].
    pub gain_db: f64,
    /// Phase of Xs1 against u [deg], unwrapped along the curve (0 at low frequency).
    pub phase_deg: f64,
}

/// The response at one command amplitude.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeCurve {
    /// Command amplitude (fraction of full stroke).
    pub amplitude: f64,
    /// Points in increasing frequency.
    pub points: Vec<BodePoint>,
}

impl BodeCurve {
    /// The lowest frequency at which the gain has fallen to −3 dB (log-interpolated), if any.
    pub fn bandwidth_3db(&self) -> Option<f64> {
        self.points.windows(2).find_map(|w| {
            let (a, b) = (w[0], w[1]);
            (a.gain_db > -3.0 && b.gain_db <= -3.0).then(|| {
                let t = (-3.0 - a.gain_db) / (b.gain_db - a.gain_db);
                (a.frequency.ln() + t * (b.frequency.ln() - a.frequency.ln())).exp()
            })
        })
    }

    /// The frequency at which the phase first reaches −90° (log-interpolated), if any.
    pub fn phase_90(&self) -> Option<f64> {
        self.points.windows(2).find_map(|w| {
            let (a, b) = (w[0], w[1]);
            (a.phase_deg > -90.0 && b.phase_deg <= -90.0).then(|| {
                let t = (-90.0 - a.phase_deg) / (b.phase_deg - a.phase_deg);
                (a.frequency.ln() + t * (b.frequency.ln() - a.frequency.ln())).exp()
            })
        })
    }
}

/// First harmonic of the spool's steady-state response to `u = amplitude·sin(2π·f·t)`:
/// returns (amplitude ratio, phase [rad] in (−π, π]).
///
/// The step is `h = T/N` with `N = ceil(T/h_max)` so that whole periods are sampled exactly;
/// the command is held over each step at its mid-step value (which removes the half-step
/// delay of a zero-order hold to first order). With the dynamics disabled, `xs = clamp(u)`.
pub fn first_harmonic(spool: &SpoolParams, amplitude: f64, f: f64, opts: &BodeOptions) -> (f64, f64) {
    let s = Spool::new(spool);
    let period = 1.0 / f;
    let n = (period / opts.h_max).ceil().max(8.0) as usize;
    let h = period / n as f64;
    let w = 2.0 * PI * f;
    let settle_periods = ((opts.settle_time / period).ceil() as usize).max(2);
    let measure_periods = 2;
    let mut x = [0.0, 0.0];
    let (mut xr, mut xi, mut ur, mut ui) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..(settle_periods + measure_periods) * n {
        let t_mid = (k as f64 + 0.5) * h;
        let u = (amplitude * (w * t_mid).sin()).clamp(-1.0, 1.0);
        if spool.enabled {
            rk4_step(&mut x, h, |x, d| {
                d[0] = x[1];
                d[1] = s.acceleration(u, x[0], x[1]);
            });
            let (mut a, mut b) = (x[0], x[1]);
            s.clamp(&mut a, &mut b);
            x = [a, b];
        }
        if k >= settle_periods * n {
            let t = (k + 1) as f64 * h;
            let uk = (amplitude * (w * t).sin()).clamp(-1.0, 1.0);
            let xk = if spool.enabled { x[0] } else { uk };
            let (c, sn) = ((w * t).cos(), (w * t).sin());
            xr += xk * c;
            xi -= xk * sn;
            ur += uk * c;
            ui -= uk * sn;
        }
    }
    let (xm, um) = ((xr * xr + xi * xi).sqrt(), (ur * ur + ui * ui).sqrt());
    // phase of X/U
    let phase = (xi * ur - xr * ui).atan2(xr * ur + xi * ui);
    (xm / um, phase)
}

/// The log-spaced frequencies of `opts`.
pub fn frequencies(opts: &BodeOptions) -> Vec<f64> {
    let n = opts.n_freq.max(2);
    (0..n)
        .map(|i| opts.f_min * (opts.f_max / opts.f_min).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// Frequency response of the spool at every amplitude of `opts`.
pub fn frequency_response(spool: &SpoolParams, opts: &BodeOptions) -> Vec<BodeCurve> {
    let fs = frequencies(opts);
    opts.amplitudes
        .iter()
        .map(|&amplitude| {
            let mut prev = 0.0;
            let points = fs
                .iter()
                .map(|&f| {
                    let (g, p) = first_harmonic(spool, amplitude, f, opts);
                    // unwrap against the previous frequency
                    let mut deg = p.to_degrees();
                    while deg - prev > 180.0 {
                        deg -= 360.0;
                    }
                    while deg - prev < -180.0 {
                        deg += 360.0;
                    }
                    prev = deg;
                    BodePoint {
                        frequency: f,
                        gain_db: 20.0 * g.log10(),
                        phase_deg: deg,
                    }
                })
                .collect();
            BodeCurve { amplitude, points }
        })
        .collect()
}
