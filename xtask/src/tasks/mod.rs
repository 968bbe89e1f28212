//! The top-level commands. Each is a sequence of steps from the modules above it.

pub mod fmus;
pub mod main_job;
pub mod suite;

use std::path::Path;
use std::process::Command;

use anyhow::Result;

use crate::process;

/// Where `scripts/bootstrap.sh` installs the build tools of `scripts/build-tools.txt`
/// (cargo-zigbuild and zig, for the FMU binaries' glibc 2.17 baseline).
pub const TOOLS_BIN: &str = ".tools/bin";

/// What `scripts/bootstrap.sh` installs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bootstrap {
    /// The Debian packages the Rust build needs, and the build tools.
    RustOnly,
    /// Those plus the pinned Python environment of the pytest suite.
    Full,
}

/// Runs the bootstrap script (idempotent: it installs only what is missing).
pub fn bootstrap(root: &Path, what: Bootstrap) -> Result<()> {
    let mut cmd = Command::new("bash");
    cmd.current_dir(root).arg(root.join("scripts/bootstrap.sh"));
    if what == Bootstrap::RustOnly {
        cmd.arg("--rust-only");
    }
    process::run(&mut cmd)
}
