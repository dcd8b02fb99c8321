//! hydrohil-comedi: real DAQ boards through the Linux Comedi drivers (`ni_labpc` for the
//! paper's Lab-PC+, `ni_pcimio`, `cb_pcidas`, `adv_pci1710`, …).
//!
//! - [`ffi`]: the C layouts of `comedi_insn`, `comedi_insnlist`, `comedi_range` and the
//!   constants used (always compiled; no library needed), and, with the cargo feature
//!   `comedi`, the handful of libcomedi functions hydrohil calls.
//! - [`plan`]: board descriptions ([`plan::BoardInfo`]), channel specs checked against them
//!   with errors naming the subdevice/channel/range, and the [`plan::InsnPlan`]: every
//!   read and write of one period as one instruction list over fixed buffers.
//! - [`daq`]: the [`daq::Daq`] trait, what an I/O board needs of a device (the real one,
//!   or one in memory for tests), and comedilib's linear conversion in Rust.
//! - [`device`] (feature `comedi`): opening a device, probing it (`hydrohil io probe`),
//!   conversion raw ↔ volts with Comedi's own `comedi_to_phys`/`comedi_from_phys`, and
//!   [`device::ComediDaq`], the real device behind the [`daq::Daq`] trait (one
//!   `comedi_do_insnlist` per call).
//!
//! The `backend = "comedi"` board of the `[io]` table (its period, safe outputs on a
//! watchdog trip, a fault, the end of a run and close) is hydrohil-rt's `ComediBoard`, over
//! any [`daq::Daq`] (docs/hardware.md).
#![deny(missing_docs)]

pub mod daq;
pub mod ffi;
pub mod plan;

#[cfg(feature = "comedi")]
pub mod device;
