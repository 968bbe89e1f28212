//! Co-simulation master for the CE 150 FMUs: model validation and fixed-step stepping
//! ([`system`]), master-side reference and disturbance sources ([`scenario`]),
//! control-quality figures ([`metrics`]), CSV results ([`results`]) and plots ([`plot`]).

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
