//! Disturbance-observer (DOB) controller of the Humusoft CE 150 helicopter, after
//! Salihbegović et al., with PD and PID baselines, and the linearised loop analysis that
//! gives the default tuning its margins. Plain Rust, no FMI: the `fmu-controller` crate maps
//! its variables onto [`ControllerParams`], [`Measurements`] and [`ControlOutput`], and a
//! master can run the same law directly.

pub mod actuator;
pub mod analysis;
pub mod controller;
pub mod feedforward;
pub mod motor;
pub mod observer;
pub mod outer_loop;
pub mod params;
pub mod pid;
pub mod prefilter;
pub mod velocity;
mod zoh;

pub use controller::{ControlOutput, Controller, Measurements};
pub use params::{AxisParams, ControllerParams, Mode, ParamError};
