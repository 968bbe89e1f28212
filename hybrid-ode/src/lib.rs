//! ODE integrators for hybrid systems (continuous dynamics + discrete modes switched at events).
//!
//! Both integrators work on a caller-owned state vector, allocate their scratch once (resized
//! only if the system's dimensions change), locate state events as sign changes of the
//! indicators to ~1e-12 of the step, step exactly to them, let the system switch mode, and
//! continue. They differ in step control:
//! - [`FixedStepRk4`]: classical RK4 on an anchored grid (`t0 + n*h`), for co-simulation steps
//!   whose results must not depend on the communication pattern's rounding;
//! - [`DormandPrince45`]: adaptive 5(4) pair with dense output, for model-exchange masters.

mod dopri;
mod error;
mod events;
mod rk4;
mod system;

pub use dopri::DormandPrince45;
pub use error::SolverError;
pub use events::MAX_EVENTS_AT_SAME_TIME;
pub use rk4::FixedStepRk4;
pub use system::{EventOutcome, HybridSystem, Outcome, Stats};
