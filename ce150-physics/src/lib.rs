//! CE 150 helicopter (Humusoft) in plain Rust: the equations of the model (paper eqs. 1–11,
//! Table II, with the interpretation choices of `docs/design.md` §3), a hybrid model with
//! stiction and end stops, stepped by `hybrid-ode` for co-simulation and exposing derivatives,
//! event indicators and event iteration for model exchange. `fmu-plant` serves it as an FMU.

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
