//! `cargo xtask <command>`: the project's build, pack and test tasks in plain Rust, so that the
//! same steps run on a developer machine and in CI without a separate build system.

mod catalog;
mod fmi3_description;
mod glibc;
mod logging_doc;
mod model_identifier;
mod pack;
mod process;
mod symbols;
mod tasks;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

const USAGE: &str = "\
usage: cargo xtask <command> [options]

commands:
  fmus                 build the FMU libraries (release, glibc 2.17 baseline) and pack dist/*.fmu
  test [--rust-only | --py-only]
                       bootstrap, pack the FMUs, run `cargo test --workspace` and the pytest suite
  run [ARGS...]        bootstrap, pack the FMUs, run the paper's scenario into out/paper
                       (ARGS are passed to `hil-runner simulate`)
  help                 print this text";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = project_root();
    let result = match args.first().map(String::as_str) {
        Some("fmus") if args.len() == 1 => tasks::bootstrap(&root, tasks::Bootstrap::RustOnly)
            .and_then(|()| tasks::fmus::run(&root))
            .map(|_| ()),
        Some("fmus") => Err(anyhow::anyhow!(
            "`fmus` takes no arguments, got {:?}",
            &args[1..]
        )),
        Some("test") => {
            tasks::suite::Scope::parse(&args[1..]).and_then(|scope| tasks::suite::run(&root, scope))
        }
        Some("run") => tasks::main_job::run(&root, &args[1..]),
        Some("help" | "-h" | "--help") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(anyhow::anyhow!("unknown command `{other}`\n\n{USAGE}")),
        None => Err(anyhow::anyhow!("no command given\n\n{USAGE}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("xtask: error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace root: xtask always lives one level below it.
fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}
