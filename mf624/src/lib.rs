//! Humusoft MF624 PCI I/O card: register-level driver, the real UIO bus, and an emulated card
//! with the same register semantics.
//!
//! Layering: [`card::Mf624`] speaks only to a [`bus::RegisterBus`]. On hardware that is
//! [`uio::UioBus`] (mmapped BARs of `uio_mf624`); without hardware it is
//! [`emulated::EmulatedCard`], which also drives a simulated plant ([`emulated::AnalogWorld`]).
//! [`config::WiringConfig`] says how the CE 150 is wired to the card.
//!
//! A control cycle on either bus: read the encoders (unwrap them with [`EncoderTracker`],
//! check [`WiringConfig::check_jump`] and [`WiringConfig::check_envelope`]), compute, then
//! [`Mf624::write_dacs_synchronous`]. With the emulated card, call
//! [`EmulatedCard::advance`] once per period first: the world sees the DAC voltages held
//! over the step (zero-order hold), on whatever clock the caller keeps. On every exit path
//! call [`Mf624::safe_shutdown`]; dropping an initialised driver does it as a last resort.
//!
//! ```
//! use mf624::{Mf624, emulated::{EmulatedCard, IntegratorWorld}};
//! let card = EmulatedCard::with_world(IntegratorWorld::new([100.0; 4]));
//! let mut dev = Mf624::new(card);
//! dev.init()?;
//! dev.write_dacs_synchronous(&[(0, 2.0), (1, -1.0)])?;
//! dev.bus_mut().advance(0.5)?; // 2 V for 0.5 s at 100 counts/(V·s)
//! assert_eq!(dev.read_encoder(0)?, 100);
//! dev.safe_shutdown()?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bus;
pub mod card;
pub mod config;
pub mod emulated;
pub mod encoder;
pub mod regs;
pub mod uio;

pub use bus::{Bar, BusError, RegisterBus};
pub use card::{CardError, CardOptions, IrcCountMode, IrcSetup, Mf624};
pub use config::{Axis, AxisWiring, ConfigError, Motor, SafetyViolation, WiringConfig};
pub use emulated::{AnalogWorld, EmulatedCard, Faults, Sensors};
pub use encoder::EncoderTracker;
