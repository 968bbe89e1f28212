//! The DOB controller of the CE 150 as an FMI 2.0 Co-Simulation FMU (FMI 3.0 with the `fmi3`
//! feature): the FMI binding
//! ([`fmi`]) of the `dob-control` law, which is re-exported here.

pub use dob_control::*;

pub mod fmi;
