//! Distributions and counter-based draws: the value of parameter `j` in Monte Carlo draw
//! `d` is a function of (seed, d, j) alone — a ChaCha8 stream keyed by the three — so a
//! case gets the same values whatever the thread, the shard or the order it runs in.

use hydrohil_config::ConfigError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, LogNormal, Normal};
use std::path::Path;

/// Smallest probability of the truncation range `[min, max]` a sweep accepts: below it
/// the range is refused as impossible (rejection sampling would rarely hit it).
pub const MIN_RANGE_PROBABILITY: f64 = 1e-3;

/// Rejection attempts per draw. With the range's probability ≥ [`MIN_RANGE_PROBABILITY`]
/// all of them miss with probability ≤ (1 − 1e-3)^100000 ≈ e^-100.
pub const MAX_ATTEMPTS: u32 = 100_000;

/// A distribution of a swept key.
#[derive(Debug, Clone, PartialEq)]
pub enum Dist {
    /// Uniform on `[min, max)`.
    Uniform {
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// Normal, truncated to `[min, max]` (either side optional).
    Normal {
        /// Mean (before truncation).
        mean: f64,
        /// Standard deviation (before truncation).
        sd: f64,
        /// Lower truncation.
        min: f64,
        /// Upper truncation.
        max: f64,
    },
    /// Lognormal with this mean and standard deviation of the value itself (before
    /// truncation), truncated to `[min, max]`.
    LogNormal {
        /// Mean of the value (> 0).
        mean: f64,
        /// Standard deviation of the value.
        sd: f64,
        /// Lower truncation.
        min: f64,
        /// Upper truncation.
        max: f64,
    },
}

/// Φ, the standard normal distribution function.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

impl Dist {
    /// The distribution named `dist` with the given fields, checked (`index`: the
    /// parameter's index in the file, for messages).
    pub fn from_fields(
        path: &Path,
        index: usize,
        dist: &str,
        mean: Option<f64>,
        sd: Option<f64>,
        min: Option<f64>,
        max: Option<f64>,
    ) -> Result<Dist, ConfigError> {
        let bad = |k: &str, value: String, allowed: &str| ConfigError::Value {
            path: path.to_path_buf(),
            key: format!("sweep.param[{index}].{k}"),
            value,
            allowed: allowed.to_string(),
        };
        for (k, v) in [("mean", mean), ("sd", sd), ("min", min), ("max", max)] {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(bad(k, v.to_string(), "must be a finite number"));
            }
        }
        let (lo, hi) = (min.unwrap_or(f64::NEG_INFINITY), max.unwrap_or(f64::INFINITY));
        if lo >= hi {
            return Err(bad(
                "min",
                lo.to_string(),
                &format!("must be below max = {hi} (an impossible range)"),
            ));
        }
        let need = |k: &str, v: Option<f64>| {
            v.ok_or_else(|| bad(k, "(missing)".into(), &format!("dist = \"{dist}\" needs {k}")))
        };
        let positive_sd = |sd: f64| {
            if sd > 0.0 {
                Ok(sd)
            } else {
                Err(bad("sd", sd.to_string(), "must be > 0"))
            }
        };
        let d = match dist {
            "uniform" => {
                for (k, v) in [("mean", mean), ("sd", sd)] {
                    if let Some(v) = v {
                        return Err(bad(
                            k,
                            v.to_string(),
                            "does not apply to dist = \"uniform\" (give min and max)",
                        ));
                    }
                }
                Dist::Uniform {
                    min: need("min", min)?,
                    max: need("max", max)?,
                }
            }
            "normal" => Dist::Normal {
                mean: need("mean", mean)?,
                sd: positive_sd(need("sd", sd)?)?,
                min: lo,
                max: hi,
            },
            "lognormal" => {
                let m = need("mean", mean)?;
                if m <= 0.0 {
                    return Err(bad("mean", m.to_string(), "must be > 0 for dist = \"lognormal\""));
                }
                Dist::LogNormal {
                    mean: m,
                    sd: positive_sd(need("sd", sd)?)?,
                    min: lo,
                    max: hi,
                }
            }
            other => {
                return Err(bad(
                    "dist",
                    format!("\"{other}\""),
                    "must be \"uniform\" (min, max), \"normal\" (mean, sd, optional min/max) or \"lognormal\" (mean, sd of the value, optional min/max)",
                ));
            }
        };
        let p = d.range_probability();
        if p < MIN_RANGE_PROBABILITY {
            return Err(bad(
                if min.is_some() { "min" } else { "max" },
                format!("[{}, {}]", lo, hi),
                &format!(
                    "an impossible range: [min, max] holds a fraction {p:.3e} of the distribution; at least {MIN_RANGE_PROBABILITY:e} is needed"
                ),
            ));
        }
        Ok(d)
    }

    /// (μ, σ) of ln X for a lognormal of mean `m` and sd `s`.
    fn log_params(m: f64, s: f64) -> (f64, f64) {
        let s2 = (1.0 + (s / m).powi(2)).ln();
        (m.ln() - 0.5 * s2, s2.sqrt())
    }

    /// The probability of the truncation range under the untruncated distribution.
    pub fn range_probability(&self) -> f64 {
        match *self {
            Dist::Uniform { .. } => 1.0,
            Dist::Normal { mean, sd, min, max } => {
                normal_cdf((max - mean) / sd) - normal_cdf((min - mean) / sd)
            }
            Dist::LogNormal { mean, sd, min, max } => {
                if max <= 0.0 {
                    return 0.0;
                }
                let (mu, sigma) = Dist::log_params(mean, sd);
                let lo = if min <= 0.0 {
                    f64::NEG_INFINITY
                } else {
                    (min.ln() - mu) / sigma
                };
                normal_cdf((max.ln() - mu) / sigma) - normal_cdf(lo)
            }
        }
    }

    /// A value inside the range (for checking the key at load time).
    pub fn typical(&self) -> f64 {
        match *self {
            Dist::Uniform { min, max } => 0.5 * (min + max),
            Dist::Normal { mean, min, max, .. } | Dist::LogNormal { mean, min, max, .. } => {
                mean.clamp(min, max)
            }
        }
    }

    /// The value of parameter `param` in draw `draw` of a sweep seeded `seed`.
    pub fn sample(&self, seed: u64, draw: u64, param: u64) -> Result<f64, String> {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        key[8..16].copy_from_slice(&draw.to_le_bytes());
        key[16..24].copy_from_slice(&param.to_le_bytes());
        let mut rng = ChaCha8Rng::from_seed(key);
        let (lo, hi, x): (f64, f64, Box<dyn Fn(&mut ChaCha8Rng) -> f64>) = match *self {
            Dist::Uniform { min, max } => return Ok(rng.random_range(min..max)),
            Dist::Normal { mean, sd, min, max } => {
                let n = Normal::new(mean, sd).map_err(|e| e.to_string())?;
                (min, max, Box::new(move |r| n.sample(r)))
            }
            Dist::LogNormal { mean, sd, min, max } => {
                let (mu, sigma) = Dist::log_params(mean, sd);
                let n = LogNormal::new(mu, sigma).map_err(|e| e.to_string())?;
                (min, max, Box::new(move |r| n.sample(r)))
            }
        };
        for _ in 0..MAX_ATTEMPTS {
            let v = x(&mut rng);
            if (lo..=hi).contains(&v) {
                return Ok(v);
            }
        }
        Err(format!("no draw inside [{lo}, {hi}] in {MAX_ATTEMPTS} attempts"))
    }
}
