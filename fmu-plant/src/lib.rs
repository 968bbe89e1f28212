//! CE 150 helicopter plant (Humusoft): the equations of DESIGN.md §3 in plain Rust, a hybrid
//! model with stiction and end stops, stepped by `hybrid-ode` for co-simulation and exposing
//! derivatives, event indicators and event iteration for model exchange.

pub mod fmi;
mod io;
mod modes;
mod params;
pub mod physics;
mod plant;

pub use io::{Inputs, Outputs};
pub use modes::{AxisMode, Modes};
pub use params::{DEFAULT_SOLVER_STEP, K_PHI_DEG, K_PSI_DEG, Params};
pub use physics::{N_EVENT_INDICATORS, N_STATES, idx};
pub use plant::Plant;
