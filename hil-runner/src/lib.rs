//! The CE 150 experiments, their file formats and the command line, on the [`cosim`] master.
//!
//! - [`config`] / [`ssp`] / [`input`]: a system described by a TOML experiment file, an SSP
//!   package or an FMPy-style input file; [`run::run`] loads, validates, runs and writes it as
//!   the CLI does (the master itself, `cosim::system`, is built and stepped there);
//! - [`ce150`], [`scenario`]: the paper's experiment as data (`examples/*.toml`, built in);
//! - [`metrics`], [`report`], [`plot`], [`figures`]: what a run is scored and drawn by;
//! - [`hil`]: the hardware-in-the-loop run on the MF624 (supervisor, real-time loop, safety);
//! - [`cli`]: the commands.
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
//! use cosim::results::ResultSink;
//! use cosim::system::{Order, System, SystemSpec};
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
//!     events: Default::default(),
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
pub mod hil;
pub mod identify;
pub mod input;
pub mod isolate;
pub mod live;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod products;
pub mod provenance;
pub mod report;
pub mod run;
pub mod scenario;
pub mod ssp;
pub mod sweep;
