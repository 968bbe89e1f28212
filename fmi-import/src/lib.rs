//! Import of any FMI 2.0 FMU, Co-Simulation and Model Exchange, for the `hil-runner` master.
//!
//! Built on the `fmi` crate's bindings to the standard's headers, with that crate's defects
//! contained: statuses are classified without `unreachable!` (`fmi2Pending`, codes out of
//! range), every slice length and value reference is checked before a call, FMU log messages
//! go through an own logger that tolerates NULL strings, units are `Send`, and an unpacked FMU
//! directory loads as well as a `.fmu` archive. Model Exchange FMUs are integrated with the
//! `hybrid-ode` solver behind the same [`CoSimUnit`] interface as Co-Simulation FMUs.
//!
//! FMU log messages go to the `log` crate with target `"fmu"` as `"[instance] [category] text"`;
//! `fmi2Warning` results are logged with `log::warn!` and are not errors.
//!
//! ```no_run
//! use fmi_import::{Fmu, Interface, UnitOptions};
//! let fmu = Fmu::load("dist/CE150Plant.fmu")?;
//! let u1 = fmu.info().variable("u1").expect("input u1").vr;
//! let mut plant = fmu.instantiate("plant", Interface::CoSimulation, &UnitOptions::default())?;
//! plant.setup_experiment(0.0, Some(10.0), None)?;
//! plant.enter_initialization()?;
//! plant.exit_initialization()?;
//! plant.set_real(&[u1], &[0.5])?;
//! plant.do_step(0.0, 0.01)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

/// The unit crate's variable information, under the name the modules here use.
pub(crate) use cosim_unit::model_info;
/// The unit crate's trait, under the name the modules here use.
pub(crate) use cosim_unit::unit;

mod calls;
mod cs;
mod error;
mod fmi3;
mod fmu;
mod instance;
mod library;
mod loaded;
mod logger;
mod me;
mod me_instance;
mod python;
mod validate;

pub use cosim_unit;
pub use error::{FmuError, ImportError, Status};
pub use fmi_schema;
pub use fmi3::refusal as fmi3_refusal;
pub use fmu::{Fmu, read_model_description, unpack_archive};
pub use loaded::extractions;
pub use model_info::{
    Causality, DefaultExperiment, DisplayUnit, EnumItem, Initial, ModelInfo, OutputDependencies,
    VarInfo, VarType, Variability,
};
pub use unit::{CallLog, CoSimUnit, Interface, MeSolver, StepEnd, UnitOptions};
pub use validate::{Finding, Report, validate};
