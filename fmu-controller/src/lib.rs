//! Disturbance-observer (DOB) controller of the Humusoft CE 150 helicopter, after
//! Salihbegović et al., with PD and PID baselines. Plain Rust: the FMI binding maps
//! its variables onto [`ControllerParams`], [`Measurements`] and [`ControlOutput`].

pub mod actuator;
pub mod analysis;
pub mod controller;
pub mod feedforward;
pub mod fmi;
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
