//! The import types the master is written against, from `fmi-import`; the rest of the
//! crate names `crate::fmi::…` only, so the import layer is swapped in one place.

pub use fmi_import::{
    Causality, CoSimUnit, DefaultExperiment, Fmu, FmuError, ImportError, Initial, Interface,
    ModelInfo, OutputDependencies, Status, StepEnd, UnitOptions, VarInfo, VarType, Variability,
    extractions,
};
