//! `cargo xtask test`: the project's one test command. Bootstrap, pack the FMUs (the pytest
//! suite and the Rust end-to-end tests use the packed archives), `cargo test --workspace` with
//! the ignored tests included (those need `dist/`), then pytest against `dist/`.
//! Later steps still run after a failed test step so one run reports everything.

use std::io::Write;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{Result, bail};

use super::{Bootstrap, bootstrap, fmus};
use crate::process::{self, Runner, Tally};

/// Which halves of the suite to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    All,
    RustOnly,
    PyOnly,
}

impl Scope {
    pub fn parse(args: &[String]) -> Result<Scope> {
        match args {
            [] => Ok(Scope::All),
            [flag] if flag == "--rust-only" => Ok(Scope::RustOnly),
            [flag] if flag == "--py-only" => Ok(Scope::PyOnly),
            _ => bail!("`test` accepts one of --rust-only, --py-only; got {args:?}"),
        }
    }
}

/// One line of the closing summary.
struct Outcome {
    step: &'static str,
    result: Result<(), String>,
    seconds: f64,
    tally: Option<Tally>,
}

pub fn run(root: &Path, scope: Scope) -> Result<()> {
    let mut outcomes = Vec::new();
    let python = scope != Scope::RustOnly;
    let what = if python {
        Bootstrap::Full
    } else {
        Bootstrap::RustOnly
    };

    let bootstrapped = timed(&mut outcomes, "bootstrap", || {
        bootstrap(root, what).map(|_| None)
    });
    let packed = bootstrapped
        && timed(&mut outcomes, "cargo xtask fmus", || {
            fmus::run(root).map(|_| None)
        });
    if scope != Scope::PyOnly && bootstrapped {
        // Most Rust tests do not need the archives, so they still run when packing failed (the
        // end-to-end ones then fail, naming the missing files).
        timed(&mut outcomes, "cargo test --workspace", || {
            let mut cmd = process::cargo(root);
            // Every test binary runs even after a failure, so one run reports all of them; the
            // tests that need dist/*.fmu are #[ignore]d for a plain `cargo test` and run here.
            cmd.args([
                "test",
                "--workspace",
                "--no-fail-fast",
                "--",
                "--include-ignored",
            ]);
            tests_step(&mut cmd, Runner::CargoTest, &mut std::io::stdout())
        });
    }
    if scope != Scope::PyOnly && packed {
        // The library's runnable example: it must build and run against the packed FMUs.
        timed(&mut outcomes, "example embed", || {
            let mut cmd = process::cargo(root);
            cmd.args(["run", "--quiet", "-p", "hil-runner", "--example", "embed"]);
            process::run(&mut cmd).map(|_| None)
        });
    }
    if python && packed {
        timed(&mut outcomes, "pytest tests", || {
            let mut cmd = Command::new(root.join(".venv/bin/python"));
            cmd.current_dir(root).args(["-m", "pytest", "tests", "-q"]);
            tests_step(&mut cmd, Runner::Pytest, &mut std::io::stdout())
        });
    }
    summarize(&outcomes)
}

/// Runs one step, records its outcome; returns whether it succeeded.
fn timed(
    outcomes: &mut Vec<Outcome>,
    step: &'static str,
    body: impl FnOnce() -> Result<Option<Tally>>,
) -> bool {
    println!("\n==> {step}");
    let start = Instant::now();
    let (result, tally) = match body() {
        Ok(tally) => (Ok(()), tally),
        Err(err) => {
            eprintln!("xtask: {step}: {err:#}");
            (Err(format!("{err:#}")), None)
        }
    };
    let ok = result.is_ok();
    outcomes.push(Outcome {
        step,
        result,
        seconds: start.elapsed().as_secs_f64(),
        tally,
    });
    ok
}

/// A test runner step: fails on a non-zero exit, and also when the runner ran no test at
/// all (pytest's exit 5, or a zero exit with nothing counted).
fn tests_step(cmd: &mut Command, runner: Runner, echo: &mut dyn Write) -> Result<Option<Tally>> {
    let (code, tally) = process::run_tests(cmd, runner, echo)?;
    match code {
        Some(0) if tally.passed > 0 => Ok(Some(tally)),
        Some(0) => bail!("`{}` ran no test", process::describe(cmd)),
        Some(5) if matches!(runner, Runner::Pytest) => {
            bail!("`{}` collected no tests (exit 5)", process::describe(cmd))
        }
        Some(code) => {
            let counts = format!("{} passed, {} failed", tally.passed, tally.failed);
            bail!("`{}` exited with {code} ({counts})", process::describe(cmd))
        }
        None => bail!("`{}` was killed by a signal", process::describe(cmd)),
    }
}

fn summarize(outcomes: &[Outcome]) -> Result<()> {
    println!("\n==> summary");
    let mut total = Tally::default();
    for o in outcomes {
        let status = if o.result.is_ok() { "ok" } else { "FAILED" };
        let counts = o
            .tally
            .map(|t| {
                format!(
                    "  ({} passed, {} failed, {} skipped)",
                    t.passed, t.failed, t.skipped
                )
            })
            .unwrap_or_default();
        println!(
            "  {:<24} {:<7} {:>7.1} s{counts}",
            o.step, status, o.seconds
        );
        if let Some(t) = o.tally {
            total.add(t);
        }
    }
    let failed: Vec<&str> = outcomes
        .iter()
        .filter(|o| o.result.is_err())
        .map(|o| o.step)
        .collect();
    if failed.is_empty() {
        println!("tests: {} passed, {} failed", total.passed, total.failed);
        Ok(())
    } else {
        bail!("failed step(s): {}", failed.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn parses_scope_flags() {
        assert_eq!(Scope::parse(&[]).unwrap(), Scope::All);
        assert_eq!(
            Scope::parse(&args(&["--rust-only"])).unwrap(),
            Scope::RustOnly
        );
        assert_eq!(Scope::parse(&args(&["--py-only"])).unwrap(), Scope::PyOnly);
        let err = Scope::parse(&args(&["--rust-only", "--py-only"])).unwrap_err();
        assert!(err.to_string().contains("--py-only"), "{err}");
    }

    #[test]
    fn a_runner_that_ran_nothing_fails() {
        let mut empty = Command::new("sh");
        empty.arg("-c").arg("echo 'no tests ran in 0.01s'");
        assert!(tests_step(&mut empty, Runner::Pytest, &mut Vec::new()).is_err());

        let mut exit5 = Command::new("sh");
        exit5.arg("-c").arg("echo 'no tests ran in 0.01s'; exit 5");
        let msg = tests_step(&mut exit5, Runner::Pytest, &mut Vec::new())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("exit 5"), "{msg}");

        let mut ok = Command::new("sh");
        ok.arg("-c").arg("echo '3 passed in 0.10s'");
        assert_eq!(
            tests_step(&mut ok, Runner::Pytest, &mut Vec::new()).unwrap(),
            Some(Tally {
                passed: 3,
                failed: 0,
                skipped: 0
            })
        );
    }
}
