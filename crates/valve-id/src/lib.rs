//! Identifies the servo-solenoid valve's pseudo-sections k1..k5 from data-sheet figures or
//! measured static points, and reports its static characteristics and spool frequency response.
//!
//! # Model (MODEL.md section 2)
//!
//! ```text
//! Ap(x) = k1·x + k2 + √(k3·x² + k4·x + k5),   An(x) = Ap(−x)
//! q_s1 = Ap·f(Ps − pA)   q_s2 = An·f(Ps − pB)   q_1t = An·f(pA − Pt)   q_2t = Ap·f(pB − Pt)
//! QA = q_s1 − q_1t   QB = q_s2 − q_2t   Qs = q_s1 + q_s2
//! f(Δp) = Δp/(Δp² + Δp_tr²)^¼      (Pt = 0 throughout this crate)
//! ```
//!
//! # From a data sheet ([`datasheet`])
//!
//! The closed form of `hydrohil_model::valve_fit` solves the five conditions
//! `Ap(0) = QL/√(2·pL)`, `Ap'(0) = Kp0·Ap(0)/2`, `Ap(1) = Qn/√Δpn`, `k1 − √k3 = s_closed`,
//! `k2 − k4/(2√k3) = r_closed·Ap(0)`. The report adds the null figures of the result:
//! `Kp0 = 2·Ap'(0)/Ap(0)`, `Kq0 = √(2·Ps)·Ap'(0)`, `QL = Ap(0)·√(2·pL)` and the tie
//! `Kp0 = (2·Kq0/QL)·√(pL/Ps)`.
//!
//! # From measured points ([`measured`])
//!
//! Each point is one static measurement; its model value is computed with the regularised
//! root above (so points inside the regularisation region are modelled as the simulator
//! sees them):
//!
//! | kind | test | model value |
//! |---|---|---|
//! | `flow` | no-load flow at `dp` per control edge: supply `2·dp`, load short-circuited so `pA = pB = dp` | `QA = (Ap(x) − An(x))·f(dp)` [m³/s] |
//! | `pressure` | both ports blocked, supply `Ps = dp` | `pA − pB` [Pa], `pA` the root of `QA = Ap·f(Ps − pA) − An·f(pA) = 0`, `pB` of `QB = 0` (so `pB(x) = pA(−x)`); with the plain root `pA = Ps·Ap²/(Ap² + An²)` |
//! | `leakage` | both ports blocked, supply `Ps = dp` | `Qs = Ap·f(Ps − pA) + An·f(Ps − pB)` at those pressures [m³/s]; with the plain root `Qs = 2·Ap·An·√(Ps/(Ap² + An²))`, `= Ap(0)·√(2·Ps)` at null |
//!
//! The blocked-port pressures are found by safeguarded Newton iteration to machine precision.
//! The fit minimises `Σ rᵢ²` with relative residuals `rᵢ = (model − value)/scaleᵢ`, where the
//! scale is `max(|value|, 1 % of the largest |flow|)` for `flow`, the supply `dp` for
//! `pressure` (the error in `ΔpL/Ps`) and `|value|` for `leakage`. Levenberg–Marquardt
//! ([`lm`]) runs in the parameters `θ = [k1/A, k2/A, ln(√k3/A), atanh(k4/(2√(k3·k5))), ln(√k5/A)]`
//! (`A = Ap(1)` of the start), which keep `k3, k5 > 0` and `k4² < 4·k3·k5` by construction;
//! every trial step must also pass `PseudoSections::check` (`Ap > 0` on [−1, 1]). It starts
//! from a data-sheet fit of figures read off the points (and from the user's data sheet and
//! the default valve) and keeps the best result. Quality: RMS and max relative residual, and
//! `R² = 1 − Σr²/Σd²` with `d` each value's deviation from its kind's mean, scaled like `r`.
//!
//! # Static report ([`curves`]) and spool frequency response ([`bode`])
//!
//! Flow curves use `pA = (Ps + pL)/2`, `pB = (Ps − pL)/2` at several load pressures `pL`.
//! The spool is the non-linear second order of `hydrohil_model::spool` (velocity and
//! acceleration limits), driven by `u = A·sin(2πft)`, integrated with RK4 to the periodic
//! steady state; the gain and phase are those of the first Fourier harmonic of `xs`:
//! `X1 = (2/N)·Σ xs(tₖ)·e^(−iωtₖ)` over whole periods, divided by the same projection of `u`.
//!
//! # Command line ([`cli`])
//!
//! `hydrohil valve fit`, `hydrohil valve curves`, `hydrohil valve bode`; see the README.
#![deny(missing_docs)]

pub mod bode;
mod chart;
pub mod cli;
pub mod curves;
pub mod datasheet;
pub mod fit;
pub mod lm;
pub mod measured;
pub mod plant;
pub mod statics;
pub mod units;

pub use bode::{BodeCurve, BodeOptions, BodePoint, frequency_response};
pub use curves::{
    CurvesInput, DataTable, StaticCurves, static_curves, write_bode_report, write_static_report,
};
pub use datasheet::{DataSheetFit, NullFigures, fit_datasheet};
pub use fit::{DataSheetText, FitInputs, ValveFit, fit_valve};
pub use measured::{FitOptions, Point, PointKind, PointsFit, fit_points, parse_points, read_points};
pub use plant::{PlantValve, load_plant_valve, parse_plant_valve};
pub use units::{QuantityError, parse_flow, parse_flow_at, parse_number, parse_pressure};
