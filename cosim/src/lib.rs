//! A co-simulation master for FMI 2.0 units.
//!
//! The master steps anything that implements [`unit::CoSimUnit`] (the FMI 2.0 call sequence of
//! `cosim-unit`): an FMU imported by `fmi-import` in Co-Simulation, or in Model Exchange behind
//! its solver, or a hardware adapter. It knows nothing of what the units model.
//!
//! - [`system`]: a validated system of units, connections, sources and start values, stepped
//!   Gauss–Seidel (in an order from the dependency [`graph`]; an algebraic loop is found and
//!   reported, not iterated: each step uses the values the loop has at that point) or Jacobi,
//!   with timed parameter changes; [`steer`]: changes asked for while it runs;
//! - [`signal`]: the master's own sources (tables held or interpolated); [`input`]: FMPy-style
//!   input files;
//! - [`results`]: what a run records, in memory and as a CSV file in FMPy's conventions, with
//!   row observers.
//!
//! A system built in code, with one scripted unit standing in for an FMU (the `testing`
//! feature's fakes; any `Box<dyn CoSimUnit>` goes here):
//!
//! ```
//! # #[cfg(feature = "testing")] {
//! use cosim::results::ResultSink;
//! use cosim::signal::{InterpolationRule, Signal, Source};
//! use cosim::system::{Order, System, SystemSpec};
//! use std::ops::ControlFlow;
//!
//! let mut system = System::new(SystemSpec {
//!     units: vec![Box::new(cosim::testing::integrator("int"))],
//!     connections: vec![],
//!     sources: vec![Source {
//!         name: "rate".into(),
//!         signal: Signal::new(vec![0.0], vec![2.0]).unwrap(),
//!         targets: vec!["int.u".into()],
//!         rule: InterpolationRule::Given,
//!     }],
//!     start_values: vec![],
//!     order: Order::GaussSeidel,
//!     sequence: vec![],
//!     record: vec!["int.y".into()],
//!     tolerance: None,
//!     events: Default::default(),
//! })
//! .unwrap();
//! let mut sink = ResultSink::in_memory(system.column_names());
//! let plan = system.plan(0.0, 1.0, 0.25);
//! system.run(plan, &mut sink, &mut |_| ControlFlow::Continue(())).unwrap();
//! // y' = 2 from y(0) = 0: y(1) = 2.
//! let y = sink.trace.column("int.y").unwrap();
//! assert!((y[y.len() - 1] - 2.0).abs() < 1e-12);
//! # }
//! ```

pub use cosim_unit as unit;

pub mod file;
pub mod graph;
pub mod input;
pub mod results;
pub mod signal;
pub mod steer;
pub mod suggest;
pub mod system;
#[cfg(any(test, feature = "testing"))]
#[doc(hidden)]
pub mod testing;
