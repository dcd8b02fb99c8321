//! Shared test helpers: a mass–spring–damper mock plant.
#![allow(dead_code)]

use hydrohil_rt::{ChannelSpec, ExecutiveConfig, IoConfig, Pacing, Plant, PlantFault, RtConfig};

/// m ẍ = F·u − k x − c ẋ, semi-implicit Euler with fixed step `dt`.
pub struct Msd {
    pub dt: f64,
    pub t: f64,
    pub x: f64,
    pub v: f64,
    pub u: f64,
    pub steps: u64,
    /// Return a fault at this step (0-based) and afterwards.
    pub fault_at: Option<u64>,
}

impl Msd {
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            t: 0.0,
            x: 0.0,
            v: 0.0,
            u: 0.0,
            steps: 0,
            fault_at: None,
        }
    }
}

impl Plant for Msd {
    fn input_names(&self) -> &[&'static str] {
        &["u"]
    }
    fn output_names(&self) -> &[&'static str] {
        &["x", "v"]
    }
    fn safe_inputs(&self, out: &mut [f64]) {
        out[0] = 0.0;
    }
    fn step(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<(), PlantFault> {
        if self.fault_at.is_some_and(|k| self.steps >= k) {
            outputs[0] = f64::NAN;
            return Err(PlantFault::new(self.t, "injected fault"));
        }
        let (m, k, c, f) = (1.0, 40.0, 4.0, 10.0);
        self.u = inputs[0];
        let a = (f * self.u - k * self.x - c * self.v) / m;
        self.v += a * self.dt;
        self.x += self.v * self.dt;
        self.steps += 1;
        self.t = self.steps as f64 * self.dt;
        outputs[0] = self.x;
        outputs[1] = self.v;
        Ok(())
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn record_names(&self) -> &[&'static str] {
        &["t", "u", "x", "v"]
    }
    fn record(&self, row: &mut [f64]) {
        row.copy_from_slice(&[self.t, self.u, self.x, self.v]);
    }
}

/// Inside `impl Plant for W`, where `W` wraps the mock as `self.inner: Msd`: the methods
/// such a wrapper passes through unchanged (names, safe inputs, the record). The wrapper
/// writes `step` and `time` itself, which is where wrappers differ.
#[macro_export]
macro_rules! delegate_to_inner_msd {
    () => {
        fn input_names(&self) -> &[&'static str] {
            self.inner.input_names()
        }
        fn output_names(&self) -> &[&'static str] {
            self.inner.output_names()
        }
        fn safe_inputs(&self, out: &mut [f64]) {
            self.inner.safe_inputs(out)
        }
        fn record_names(&self) -> &[&'static str] {
            self.inner.record_names()
        }
        fn record(&self, row: &mut [f64]) {
            self.inner.record(row)
        }
    };
}

/// Channel config for the mock: outputs x ∈ [-1, 1], v ∈ [-10, 10]; input u ∈ [-1, 1].
pub fn io_config() -> IoConfig {
    IoConfig {
        outputs: vec![
            ChannelSpec {
                signal: "x".into(),
                range: [-1.0, 1.0],
                comedi: None,
            },
            ChannelSpec {
                signal: "v".into(),
                range: [-10.0, 10.0],
                comedi: None,
            },
        ],
        inputs: vec![ChannelSpec {
            signal: "u".into(),
            range: [-1.0, 1.0],
            comedi: None,
        }],
        ..IoConfig::default()
    }
}

pub fn fast_config(period: f64, duration: f64) -> ExecutiveConfig {
    ExecutiveConfig {
        rt: RtConfig {
            period,
            duration: Some(duration),
            pacing: Pacing::Fast,
            ..RtConfig::default()
        },
        io: io_config(),
    }
}

/// Proportional position controller in volts: u = kp (ref − x), channel 0 = x.
pub fn p_control(sensor_volts: &[f32], reference_volts: f32) -> f32 {
    (2.0 * (reference_volts - sensor_volts[0])).clamp(-10.0, 10.0)
}
