//! A co-simulation master for FMI 2.0 FMUs, and the CE 150 experiments on top of it.
//!
//! - [`system`]: a validated system of units (any [`fmi::CoSimUnit`]: a CS FMU, an ME FMU
//!   behind the master's solver, the MF624 adapter), stepped Gauss–Seidel or Jacobi.
//! - [`config`] / [`ssp`]: a system described by a TOML experiment file or an SSP package;
//!   [`run::run`] loads, validates, runs and writes it as the CLI does.
//! - [`scenario`], [`input`]: the master's signal tables and FMPy-style input files;
//!   [`results`] (CSV and memory, with a row observer), [`metrics`], [`plot`], [`figures`].
//!
//! `cargo run -p hil-runner --example embed` builds a system in code, runs it with a row
//! observer and reads the results, then runs an experiment file. An experiment from text:
//!
//! ```
//! use hil_runner::config::Config;
//!
//! let cfg = Config::from_toml(
//!     r#"
//!     stop_time = 2.0
//!     [fmus.plant]
//!     path = "dist/CE150Plant.fmu"
//!     [[signals]]
//!     name = "u1"
//!     to = ["plant.u1"]
//!     times = [0.0, 1.0]
//!     values = [0.0, 0.6]
//!     "#,
//!     "inline",
//! )
//! .unwrap();
//! let u1 = &cfg.sources().unwrap()[0];
//! assert_eq!((u1.signal.value(0.5), u1.signal.value(1.5)), (0.0, 0.6));
//! ```
//!
//! And one run in code (needs the packed FMU):
//!
//! ```no_run
//! use hil_runner::fmi::{Fmu, Interface, UnitOptions};
//! use hil_runner::results::ResultSink;
//! use hil_runner::system::{Order, System, SystemSpec};
//!
//! let fmu = Fmu::load("dist/CE150Plant.fmu")?;
//! let unit = fmu.instantiate("plant", Interface::ModelExchange, &UnitOptions::default())?;
//! let mut system = System::new(SystemSpec {
//!     units: vec![unit],
//!     connections: vec![],
//!     sources: vec![],
//!     start_values: vec![],
//!     order: Order::GaussSeidel,
//!     sequence: vec![],
//!     record: vec!["plant.psi".into()],
//!     tolerance: Some(1e-8),
//!     events: vec![],
//! })?;
//! let mut sink = ResultSink::in_memory(system.column_names());
//! sink.observe(|row| println!("{row:?}"));
//! let plan = system.plan(0.0, 1.0, 1e-3);
//! system.run(plan, &mut sink, &mut |_| std::ops::ControlFlow::Continue(()))?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bench;
pub mod ce150;
pub mod cli;
pub mod config;
pub mod figures;
pub mod fmi;
pub mod graph;
pub mod hil;
pub mod input;
pub mod isolate;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod products;
pub mod provenance;
pub mod report;
pub mod results;
pub mod run;
pub mod scenario;
pub mod ssp;
pub mod system;
#[cfg(test)]
pub(crate) mod testing;
