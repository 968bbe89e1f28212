#![warn(missing_docs)]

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
//!
//! The command line's faults and the HIL configuration file, parsed and checked before a run:
//!
//! ```
//! use hil::HilConfig;
//! use hil::faults::{FaultKind, FaultSpec};
//! use mf624::{Axis, Motor};
//!
//! let jump: FaultSpec = "encoder-jump@2.5:phi:-40".parse().unwrap();
//! assert_eq!(jump, FaultSpec { kind: FaultKind::EncoderJump(Axis::Phi, -40), at: 2.5 });
//! assert_eq!(jump.to_string(), "encoder-jump@2.5:phi:-40");
//! // Axis and motor default to psi and u1.
//! let dead: FaultSpec = "dac-dead@1".parse().unwrap();
//! assert_eq!(dead.kind, FaultKind::DacDead(Motor::U1));
//! assert!("delay@1".parse::<FaultSpec>().is_err()); // the extra latency in µs is needed
//!
//! let cfg = HilConfig::from_toml(
//!     "[safety]\nstall_time_s = 0.5\n[card]\nadc_timeout_us = 500\n",
//!     "hil.toml",
//! )
//! .unwrap();
//! assert_eq!((cfg.safety.stall_time_s, cfg.card.adc_timeout_us), (0.5, 500));
//! // What the file leaves out keeps its default: the wiring, the other checks.
//! assert_eq!(cfg.wiring, mf624::WiringConfig::default());
//! assert_eq!(cfg.safety.hold_u1, [0.2, 0.9]);
//! let bad = HilConfig::from_toml("[safety]\nstall_fraction = 1.5\n", "hil.toml");
//! assert!(bad.unwrap_err().starts_with("hil.toml: safety.stall_fraction = 1.5"));
//! ```
//!
//! A run of the built-in loop against the emulated card on the virtual clock (needs the packed
//! FMUs). Without `no_supervisor`, [`hil()`] runs the loop in a child process of the current
//! executable and supervises it, as `hil-runner hil` does:
//!
//! ```no_run
//! let opts = hil::HilOptions {
//!     device: "emulated".into(),
//!     clock: Some("virtual".into()),
//!     overrun: "count".into(),
//!     no_supervisor: true,
//!     exp: experiment::Source { out: "out/hil".into(), ..Default::default() },
//!     ..Default::default()
//! };
//! let status = hil::hil(&opts, &mut |text| Ok(print!("{text}")))?;
//! assert_eq!(status, 0, "the run completed and the card is at 0 V");
//! # Ok::<(), anyhow::Error>(())
//! ```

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
