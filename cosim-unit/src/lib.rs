//! The master's view of a simulation unit, independent of what backs it: the [`CoSimUnit`]
//! trait (the FMI 2.0 co-simulation call sequence), the variable information a master needs
//! ([`ModelInfo`], read from a model description), and the errors of calls ([`FmuError`]).
//! The FMU importer (`fmi-import`) and the MF624 hardware adapter implement it; the master
//! (`hil-runner`) steps anything that does.

pub mod error;
pub mod model_info;
pub mod number;
pub mod unit;

pub use error::{FmuError, Status};
pub use model_info::{
    Causality, DefaultExperiment, DisplayUnit, EnumItem, Initial, ModelInfo, OutputDependencies,
    ValueKind, VarInfo, VarType, Variability, reading,
};
pub use number::number_text;
pub use unit::{
    CallLog, CoSimUnit, EventSample, EventWatch, Interface, MeSolver, StepEnd, UnitOptions,
    WatchedValues,
};
