#![warn(missing_docs)]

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
//!
//! A first-order response y = 1 − e^(−t/τ) to the same step: it never overshoots, and it
//! enters the 2 % band for good at t = τ·ln 50 (to within a sample):
//!
//! ```
//! let tau = 0.5;
//! let t: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
//! let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
//! let r = vec![1.0; t.len()];
//! let m = metrics::axis_metrics(&t, &y, &r, metrics::MIN_SEGMENT_S);
//! assert_eq!(m.overshoot_pct, Some(0.0));
//! let settling = m.settling_time_s.unwrap();
//! assert!((settling - tau * 50f64.ln()).abs() <= 0.01, "{settling}");
//! // ∫e² dt = ∫e^(−2t/τ) dt → τ/2 (trapezoidal, so a little above it)
//! assert!((m.ise - tau / 2.0).abs() < 1e-4, "{}", m.ise);
//! ```
//!
//! An experiment's run, scored (needs the packed FMUs): `metrics.json` beside `results.csv`,
//! and the figures returned by axis name:
//!
//! ```no_run
//! use experiment::{Config, FmuLoader, PathOrigin, RunOptions};
//!
//! let cfg = Config::load("examples/paper.toml".as_ref())?;
//! let mut loader = FmuLoader::new(PathOrigin::Config("examples/paper.toml".into()));
//! let out = metrics::run(&cfg, &mut loader, &RunOptions::default(), &mut [])?;
//! out.not_started()?;
//! print!("{}", metrics::report::table(&out.metrics));
//! println!("psi IAE = {}", out.metrics.axes["psi"].iae);
//! # Ok::<(), anyhow::Error>(())
//! ```

mod hook;
pub mod measure;
pub mod report;

pub use hook::{Metrics, RunOutcome, recorder, run};
pub use measure::*;
