//! The FMI 2.0 binding of the layer: its C types ([`abi`]), the checked entry points the
//! exported symbols forward to (`entry`), the instance's state machine (`instance`) and the
//! importer's logger (`logger`). A second FMI version gets a folder of its own beside this one,
//! over the same version-free [`crate::Model`], [`crate::ModelDescription`] and FMU state.

pub mod abi;
// Public only for `export_fmu!`, whose expansion in the model's crate calls it.
#[doc(hidden)]
pub mod entry;
pub(crate) mod instance;
pub(crate) mod logger;
