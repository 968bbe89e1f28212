//! Test fixtures: the probe FMU of the workspace's `tests/fixtures/` (built with the system C
//! compiler), shared with the master's tests.
#![allow(dead_code, unused_imports)]

#[path = "../../../tests/fixtures/probe_fmu.rs"]
mod probe_fmu;

use std::path::Path;

pub use probe_fmu::{Build, copy_dir, scratch, zip_dir};

/// The complete probe FMU, unpacked.
pub fn probe_dir() -> &'static Path {
    probe_fmu::probe_dir(Build::Full)
}

/// Runs `f` with the complete probe FMU.
pub fn with_probe(f: impl FnOnce(&Path)) {
    probe_fmu::with_probe(Build::Full, f)
}
