#![warn(missing_docs)]

//! Experiments over the [`cosim`] master: what `hil-runner simulate` does, as a library.
//!
//! - [`config`] / [`ssp`] / [`input`]: a system described by a TOML experiment file, an SSP
//!   package or an FMPy-style input file; [`source`] resolves the command line's way of naming
//!   one (the built-in loop, `--config`, `--ssp`, `--input`, `--set`, …) into a [`Config`];
//! - [`loader`]: FMUs loaded through `fmi-import` ([`fmi`] holds the types), or each in a
//!   process of its own ([`isolate`]);
//! - [`mod@run`]: loads, checks and runs one experiment, writes `results.csv` and `run.json`, and
//!   takes what scores or shows the run (metrics, the live view) as [`run::RunHook`]s;
//! - [`results`]: a results CSV read back; [`products`]: the names of the files a run writes;
//!   [`provenance`]: what made a run; [`board`]: the figures a paced run shows;
//! - [`ce150`], [`scenario`]: the paper's experiment as data (`examples/*.toml`, built in).
//!
//! An experiment from text, its signals read by name:
//!
//! ```
//! use experiment::Config;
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
//! A run takes its units from a [`UnitLoader`]: [`FmuLoader`] loads FMUs, and any other
//! [`cosim::unit::CoSimUnit`] serves as well (here `cosim`'s scripted integrator, y' = u, so
//! no FMU is needed). Without an output directory the run stays in memory:
//!
//! ```
//! use experiment::config::FmuEntry;
//! use experiment::fmi::CoSimUnit;
//! use experiment::{Config, RunOptions, UnitLoader};
//!
//! struct Scripted;
//! impl UnitLoader for Scripted {
//!     fn load(&mut self, instance: &str, _: &FmuEntry) -> anyhow::Result<Box<dyn CoSimUnit>> {
//!         Ok(Box::new(cosim::testing::integrator(instance)))
//!     }
//! }
//!
//! let cfg = Config::from_toml(
//!     r#"
//!     stop_time = 1.0
//!     step = 0.25
//!     [fmus.int]
//!     path = "unused.fmu"
//!     [[signals]]
//!     name = "rate"
//!     to = ["int.u"]
//!     times = [0.0, 0.5]
//!     values = [2.0, 4.0]
//!     "#,
//!     "inline",
//! )
//! .unwrap();
//! let done = experiment::run(&cfg, &mut Scripted, &RunOptions::default(), &mut []).unwrap();
//! assert_eq!(done.end.error, None);
//! // y(1) = 2·0.5 + 4·0.5, the rate held over each step.
//! let y = done.trace.column("int.y").expect("every unit output is recorded");
//! assert_eq!((done.end.rows, y[y.len() - 1]), (5, 3.0));
//! ```
//!
//! And a run of the paper's experiment file (needs the packed FMUs), its results read by column
//! name:
//!
//! ```no_run
//! use experiment::{Config, FmuLoader, PathOrigin, RunOptions};
//!
//! let cfg = Config::load("examples/paper.toml".as_ref())?;
//! let opts = RunOptions { stop: Some(5.0), ..RunOptions::default() };
//! let mut loader = FmuLoader::new(PathOrigin::Config("examples/paper.toml".into()));
//! let done = experiment::run(&cfg, &mut loader, &opts, &mut [])?;
//! let psi = done.trace.column("plant.psi").expect("recorded");
//! println!("psi({}) = {}", done.end.end_time.unwrap_or_default(), psi[psi.len() - 1]);
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod board;
pub mod ce150;
pub mod config;
pub mod fmi;
pub mod input;
pub mod isolate;
pub mod loader;
pub mod products;
pub mod provenance;
pub mod results;
pub mod run;
pub mod scenario;
pub mod source;
pub mod ssp;

pub use config::Config;
pub use loader::{FmuLoader, PathOrigin};
pub use run::{Finished, RunEnd, RunHook, RunOptions, UnitLoader, run};
pub use source::{Source, resolve};
