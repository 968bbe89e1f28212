//! Helpers shared by the end-to-end tests of the `hil-runner` binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root, where `dist/` lives.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// The packed FMUs `dist/CE150Plant.fmu` and `dist/DOBController.fmu`. The tests that need
/// them are `#[ignore]`d so a plain `cargo test` says so instead of passing without running;
/// `cargo xtask test` packs them and runs every ignored test. Run by hand without them, a
/// test fails here, naming what is missing.
pub fn require_fmus() -> [PathBuf; 2] {
    let files = ["dist/CE150Plant.fmu", "dist/DOBController.fmu"].map(|f| workspace().join(f));
    for f in &files {
        assert!(
            f.is_file(),
            "{} is missing: run `cargo xtask fmus` (or `cargo xtask test`, which runs this test)",
            f.display()
        );
    }
    files
}

/// The binary, run from the workspace root.
pub fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    c.current_dir(workspace())
        .args(args)
        .env("RUST_BACKTRACE", "0");
    c
}

/// Runs the binary to its end.
pub fn hil(args: &[&str]) -> Output {
    command(args).output().expect("hil-runner runs")
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap()
}
