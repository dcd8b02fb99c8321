//! Point-to-point reference trajectories.

use core::fmt;

/// The shape of a point-to-point move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// Minimum-jerk quintic `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`: zero velocity and acceleration at both ends.
    Quintic,
    /// Trapezoidal velocity: constant acceleration for `accel_fraction` of the move time,
    /// cruise, constant deceleration for the same time (`0 < accel_fraction ≤ 0.5`;
    /// 0.5 is a triangular profile).
    Trapezoid {
        /// Fraction of the move time spent accelerating (and again decelerating).
        accel_fraction: f64,
    },
}

impl Profile {
    /// Normalised position and velocity `(s, ds/dτ)` at `τ ∈ [0, 1]`.
    #[inline]
    pub fn shape(self, tau: f64) -> (f64, f64) {
        let t = tau.clamp(0.0, 1.0);
        match self {
            Profile::Quintic => {
                let t2 = t * t;
                let t3 = t2 * t;
                (
                    t3 * (10.0 - 15.0 * t + 6.0 * t2),
                    30.0 * t2 * (1.0 - 2.0 * t + t2),
                )
            }
            Profile::Trapezoid { accel_fraction: a } => {
                let v = 1.0 / (1.0 - a); // cruise speed so that the area is 1
                let acc = v / a;
                if t < a {
                    (0.5 * acc * t * t, acc * t)
                } else if t <= 1.0 - a {
                    (0.5 * v * a + v * (t - a), v)
                } else {
                    let r = 1.0 - t;
                    (1.0 - 0.5 * acc * r * r, acc * r)
                }
            }
        }
    }
}

/// One move: from wherever the reference is to `target`, starting at `start` [s] and
/// lasting `duration` [s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// End position [rad or m].
    pub target: f64,
    /// Start time [s].
    pub start: f64,
    /// Move time [s], > 0.
    pub duration: f64,
    /// Shape of the move.
    pub profile: Profile,
}

/// Why a reference was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceError {
    /// Index of the offending segment.
    pub segment: usize,
    /// The field (`start`, `duration`, `target`, `accel_fraction`).
    pub field: &'static str,
    /// The value.
    pub value: f64,
    /// What is allowed.
    pub allowed: String,
}

impl fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "segments[{}].{} = {}: {}",
            self.segment, self.field, self.value, self.allowed
        )
    }
}

impl std::error::Error for ReferenceError {}

/// A piecewise reference: `initial` until the first segment, each segment moving from the
/// previous target, and the last target held after the last segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    initial: f64,
    segments: Vec<Segment>,
    /// Start value of each segment (the previous target).
    from: Vec<f64>,
}

impl Reference {
    /// Checks that segments are finite, in time order and do not overlap.
    pub fn new(initial: f64, segments: Vec<Segment>) -> Result<Reference, ReferenceError> {
        let mut from = Vec::with_capacity(segments.len());
        let mut prev_end = f64::NEG_INFINITY;
        let mut pos = initial;
        for (i, s) in segments.iter().enumerate() {
            let e = |field, value, allowed: String| ReferenceError {
                segment: i,
                field,
                value,
                allowed,
            };
            if !s.target.is_finite() {
                return Err(e("target", s.target, "must be a finite number".into()));
            }
            if !(s.start.is_finite() && s.start >= 0.0) {
                return Err(e("start", s.start, "must be a finite time ≥ 0 s".into()));
            }
            if s.start < prev_end {
                return Err(e(
                    "start",
                    s.start,
                    format!("must be at or after the end of the previous segment ({prev_end} s)"),
                ));
            }
            if !(s.duration.is_finite() && s.duration > 0.0) {
                return Err(e("duration", s.duration, "must be a finite time > 0 s".into()));
            }
            if let Profile::Trapezoid { accel_fraction } = s.profile
                && !(accel_fraction > 0.0 && accel_fraction <= 0.5)
            {
                return Err(e("accel_fraction", accel_fraction, "must be in (0, 0.5]".into()));
            }
            from.push(pos);
            pos = s.target;
            prev_end = s.start + s.duration;
        }
        Ok(Reference {
            initial,
            segments,
            from,
        })
    }

    /// A constant reference.
    pub fn hold(value: f64) -> Reference {
        Reference {
            initial: value,
            segments: Vec::new(),
            from: Vec::new(),
        }
    }

    /// The initial value.
    pub fn initial(&self) -> f64 {
        self.initial
    }

    /// The segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Reference position and velocity at time `t` [s].
    pub fn at(&self, t: f64) -> (f64, f64) {
        // index of the last segment that has started
        let n = self.segments.partition_point(|s| s.start <= t);
        if n == 0 {
            return (self.initial, 0.0);
        }
        let s = &self.segments[n - 1];
        let from = self.from[n - 1];
        let tau = (t - s.start) / s.duration;
        if tau >= 1.0 {
            return (s.target, 0.0);
        }
        let (p, v) = s.profile.shape(tau);
        (from + (s.target - from) * p, (s.target - from) * v / s.duration)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_start_and_end_at_rest_and_integrate_their_velocity() {
        for p in [
            Profile::Quintic,
            Profile::Trapezoid { accel_fraction: 0.25 },
            Profile::Trapezoid { accel_fraction: 0.5 },
        ] {
            assert_eq!(p.shape(0.0), (0.0, 0.0));
            let (s1, v1) = p.shape(1.0);
            assert!((s1 - 1.0).abs() < 1e-12 && v1.abs() < 1e-12);
            // ∫ ds/dτ dτ = s (trapezoidal rule on a fine grid)
            let n = 20000;
            let mut acc = 0.0;
            for k in 0..n {
                let (a, b) = (
                    p.shape(k as f64 / n as f64).1,
                    p.shape((k + 1) as f64 / n as f64).1,
                );
                acc += 0.5 * (a + b) / n as f64;
                if k == n / 3 {
                    assert!((acc - p.shape((k + 1) as f64 / n as f64).0).abs() < 1e-6);
                }
            }
            assert!((acc - 1.0).abs() < 1e-6);
        }
        // quintic peak velocity is 15/8 of the mean
        assert!((Profile::Quintic.shape(0.5).1 - 1.875).abs() < 1e-12);
    }

    #[test]
    fn segments_chain_from_the_previous_target() {
        let q = Profile::Quintic;
        let r = Reference::new(
            1.0,
            vec![
                Segment {
                    target: 2.0,
                    start: 1.0,
                    duration: 1.0,
                    profile: q,
                },
                Segment {
                    target: -1.0,
                    start: 3.0,
                    duration: 2.0,
                    profile: q,
                },
            ],
        )
        .unwrap();
        assert_eq!(r.at(0.5), (1.0, 0.0));
        assert_eq!(r.at(1.5).0, 1.5);
        assert_eq!(r.at(2.5), (2.0, 0.0));
        assert_eq!(r.at(4.0).0, 0.5);
        assert!(r.at(4.0).1 < 0.0);
        assert_eq!(r.at(100.0), (-1.0, 0.0));
    }

    #[test]
    fn overlapping_or_bad_segments_are_refused() {
        let q = Profile::Quintic;
        let e = Reference::new(
            0.0,
            vec![
                Segment {
                    target: 1.0,
                    start: 1.0,
                    duration: 2.0,
                    profile: q,
                },
                Segment {
                    target: 2.0,
                    start: 2.0,
                    duration: 1.0,
                    profile: q,
                },
            ],
        )
        .unwrap_err();
        assert_eq!((e.segment, e.field), (1, "start"));
        let e = Reference::new(
            0.0,
            vec![Segment {
                target: 1.0,
                start: 0.0,
                duration: 0.0,
                profile: q,
            }],
        )
        .unwrap_err();
        assert_eq!(e.field, "duration");
        let e = Reference::new(
            0.0,
            vec![Segment {
                target: 1.0,
                start: 0.0,
                duration: 1.0,
                profile: Profile::Trapezoid { accel_fraction: 0.7 },
            }],
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("accel_fraction = 0.7: must be in (0, 0.5]")
        );
    }
}
