//! The types the master is written against: the unit trait and variable information from
//! `cosim-unit` (what the master steps), and the FMU importer from `fmi-import` (one kind of
//! unit). The rest of the crate names `crate::fmi::…` only, so either is swapped in one place.

pub use cosim_unit::{
    CallLog, Causality, CoSimUnit, DefaultExperiment, DisplayUnit, EnumItem, FmuError, Initial,
    Interface, MeSolver, ModelInfo, OutputDependencies, Status, StepEnd, UnitOptions, VarInfo,
    VarType, Variability,
};
pub use fmi_import::{
    Finding, Fmu, ImportError, Report, extractions, fmi_schema, fmi3_refusal,
    validate as validate_fmu,
};
