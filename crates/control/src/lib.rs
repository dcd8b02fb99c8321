//! Reference trajectories and the PD position controller of the paper's Figure 9
//! experiment: what the op-amp PD boards did, as a deterministic, allocation-free update.
//!
//! - [`Reference`]: point-to-point segments with [`Profile::Quintic`] or
//!   [`Profile::Trapezoid`] velocity profiles.
//! - [`Pd`]: `u = Kp·e + Kd·ė` with a first-order derivative filter and output saturation.
//!
//! ```
//! use hydrohil_control::{Pd, PdGains, Profile, Reference, Segment};
//! let r = Reference::new(0.0, vec![Segment { target: 1.0, start: 0.0, duration: 1.0, profile: Profile::Quintic }]).unwrap();
//! assert_eq!(r.at(0.5).0, 0.5);
//! let mut pd = Pd::new(PdGains { kp: 3.0, kd: 0.1, filter: 1e-3, limit: 1.0 }, 5e-4);
//! assert_eq!(pd.update(1.0, 0.0), 1.0); // saturated
//! ```
#![deny(missing_docs)]

mod pd;
mod reference;

pub use pd::{Pd, PdGains};
pub use reference::{Profile, Reference, ReferenceError, Segment};
