//! `cargo xtask run`: the main job. Pack the FMUs and run the paper's scenario with the
//! co-simulation master, writing results to `out/paper` unless `--out` is given.

use std::path::Path;

use anyhow::Result;

use super::{Bootstrap, bootstrap, fmus};
use crate::process;

pub fn run(root: &Path, extra: &[String]) -> Result<()> {
    bootstrap(root, Bootstrap::RustOnly)?;
    fmus::run(root)?;
    let mut cmd = process::cargo(root);
    cmd.args(["run", "--release", "-p", "hil-runner", "--", "simulate"]);
    if !extra
        .iter()
        .any(|a| a == "--out" || a.starts_with("--out="))
    {
        cmd.args(["--out", "out/paper"]);
    }
    cmd.args(extra);
    process::run(&mut cmd)
}
