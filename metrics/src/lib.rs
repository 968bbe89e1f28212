//! What a run is scored by: tracking integrals, per-step transients and motor use
//! ([`measure`]), the terminal's tables of them ([`report`]), and the hook that scores an
//! experiment's run and writes `metrics.json` ([`Metrics`], [`run`]).
//!
//! Everything works on sampled traces with trapezoidal integration, so the figures of a
//! simulated and a hardware run are computed the same way.
//!
//! ```
//! // A unit step at t = 0 followed exactly: no error, settled at once.
//! let t: Vec<f64> = (0..=400).map(|i| i as f64 * 0.01).collect();
//! let r = vec![1.0; t.len()];
//! let m = metrics::axis_metrics(&t, &r, &r, metrics::MIN_SEGMENT_S);
//! assert_eq!(m.ise, 0.0);
//! ```

mod hook;
pub mod measure;
pub mod report;

pub use hook::{Metrics, RunOutcome, recorder, run};
pub use measure::*;
