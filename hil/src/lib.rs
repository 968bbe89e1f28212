//! Hardware in the loop: the controller FMU against the CE 150 through an MF624 card, real
//! or emulated, paced by an absolute-deadline real-time loop.
//!
//! The plant is an interface with two implementations, both [`experiment::fmi::CoSimUnit`]s with
//! the same variables: the plant FMU, and [`Mf624Plant`] over any [`CardBackend`] — the
//! mmapped card ([`mf624::uio::UioBus`]) or [`EmulatedBackend`], the register-faithful
//! emulated card with the plant FMU behind it ([`PlantWorld`]). The master's loop runs
//! unchanged against either; the adapter paces it (one period per communication step) and
//! owns the safety shutdown.
//!
//! - [`adapter`]: the unit, the period (DAC → wait → read → checks) and the shutdown;
//! - [`device`]: real vs. emulated card, fault injection, the final register snapshot;
//! - [`world`]: the plant FMU behind the emulated card;
//! - [`safety`]: stop reasons and exit codes, stall and DAC read-back checks;
//! - [`faults`]: `--fault` specs; [`config`]: the `--wiring` TOML file;
//! - [`command`]: `hil-runner hil` (pacing and stop signals are `realtime`'s);
//! - [`supervisor`]: the process that outlives the loop and zeroes the card when it dies.

pub mod adapter;
pub mod command;
pub mod config;
pub mod device;
pub mod faults;
pub mod safety;
pub mod supervisor;
pub mod world;

pub use adapter::{HilReport, Mf624Plant, SharedReport};
pub use command::{HilOptions, hil};
pub use config::HilConfig;
pub use device::{CardBackend, CardSnapshot, EmulatedBackend, LatencyClock};
pub use realtime::{ClockKind, Pacer};
pub use safety::StopReason;
pub use world::{HilWorld, PlantWorld};
