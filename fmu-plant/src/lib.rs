//! The CE 150 plant as an FMI 2.0 Co-Simulation and Model Exchange FMU (model identifier
//! `CE150Plant`; FMI 3.0 with the `fmi3` feature): the binding of [`ce150_physics`] to `fmu-export`. Crates that want the
//! equations without the exported C symbols depend on `ce150-physics` directly.

pub mod fmi;

pub use ce150_physics::*;
