//! Shared by the criterion bench `step` and `examples/step_cost.rs` (included by path).

// The naive reference step of issue 14's target (its bench and `step_cost straightforward`
// use only `new` and `step`; `tests/straightforward.rs` checks it against the plant).
#[allow(dead_code)]
pub mod straightforward;

use hydrohil_model::{FaultKind as K, FaultSpec, FaultTarget, Inputs, Plant, PlantParams};

/// Steps per period of [`commands`].
pub const PERIOD: usize = 8192;

/// A table of valve commands, precomputed so that the timed loops measure the plant step
/// alone (three `sin` per step would add ~30–50 ns): slow sweeps through the whole valve
/// range, one period of `PERIOD` steps (4.1 s at h = 0.5 ms), so the plant moves, hits
/// its stops and leaves them. Lane or case `i` reads it from `(k + 1000·i) % PERIOD`.
pub fn commands() -> Vec<Inputs> {
    (0..PERIOD)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / PERIOD as f64;
            Inputs {
                u: [a.sin(), 0.5 * (2.0 * a + 1.0).sin(), (3.0 * a + 2.0).sin()],
                ..Inputs::default()
            }
        })
        .collect()
}

/// The `N` plants of the batch variants: the default plant with the arm mass 5 % larger
/// per lane, so the lanes differ.
pub fn batch_plants<const N: usize>(h: f64) -> hydrohil_model::PlantBatch<N> {
    let plants: Vec<Plant> = (0..N)
        .map(|i| {
            let mut p = PlantParams::default();
            p.arm.m2 *= 1.0 + 0.05 * i as f64;
            Plant::new(&p, h).unwrap()
        })
        .collect();
    hydrohil_model::PlantBatch::<N>::new(&plants)
}

/// The nine faults of the `step+faults` variant (issue 13: ≤ 5 % extra): one plant fault
/// of each kind that changes the derivative, and sensor faults on the positions (an
/// offset, seeded noise, a delay line), all active from t = 0.
pub fn nine_faults() -> [FaultSpec; 9] {
    let f = |kind: K, signal: Option<&str>, value: f64| {
        FaultSpec::new(
            kind,
            FaultTarget::resolve(kind, signal).unwrap(),
            0.0,
            Some(value),
        )
    };
    [
        f(K::SupplyPressure, None, 120e5),
        f(K::BulkModulus, None, 0.5),
        f(K::ValveLeak, Some("valve2"), 3.0),
        f(K::InternalLeak, Some("theta1"), 4.0),
        f(K::ExternalLeak, Some("p3a"), 1e-6),
        f(K::LoadStep, Some("theta2"), 10.0),
        f(K::SensorOffset, Some("theta1"), 0.01),
        f(K::SensorNoise, Some("xp"), 1e-4),
        f(K::SensorDelay, Some("theta2"), 0.002),
    ]
}
