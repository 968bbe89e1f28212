//! Running the commands a task is made of: every failure names the command line, and test
//! runners' output is passed through while their result lines are tallied for the summary.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};

/// `program args...` as a shell would show it, for messages.
pub fn describe(cmd: &Command) -> String {
    std::iter::once(cmd.get_program())
        .chain(cmd.get_args())
        .map(|s| s.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

/// A `cargo` command run from the workspace root (the same cargo that runs xtask).
pub fn cargo(root: &Path) -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(root);
    cmd
}

/// Runs with inherited stdio; a non-zero exit is an error naming the command.
pub fn run(cmd: &mut Command) -> Result<()> {
    println!("$ {}", describe(cmd));
    let status = cmd
        .status()
        .with_context(|| format!("could not start `{}`", describe(cmd)))?;
    if !status.success() {
        bail!("`{}` failed ({status})", describe(cmd));
    }
    Ok(())
}

/// Test counts read from a runner's result lines.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Tally {
    pub passed: u64,
    pub failed: u64,
    pub skipped: u64,
}

impl Tally {
    pub fn add(&mut self, other: Tally) {
        self.passed += other.passed;
        self.failed += other.failed;
        self.skipped += other.skipped;
    }

    /// Adds every `<count> <label>` pair of one result line (cargo's `test result: ok. 3 passed;
    /// 0 failed; 1 ignored; ...` or pytest's `3 passed, 1 failed, 2 skipped in 1.2s`).
    fn add_line(&mut self, line: &str) {
        let words: Vec<&str> = line
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .filter(|w| !w.is_empty())
            .collect();
        for pair in words.windows(2) {
            let Ok(count) = pair[0].parse::<u64>() else {
                continue;
            };
            match pair[1] {
                "passed" => self.passed += count,
                "failed" | "error" | "errors" => self.failed += count,
                "skipped" | "ignored" | "deselected" => self.skipped += count,
                _ => {}
            }
        }
    }
}

/// Which lines of a runner's stdout carry its results.
#[derive(Debug, Clone, Copy)]
pub enum Runner {
    /// Every `test result:` line (one per test binary).
    CargoTest,
    /// The last non-empty line (`pytest -q`).
    Pytest,
}

/// Runs a test runner, echoing its stdout to `echo`, and returns its exit code (None if killed
/// by a signal) and the tally of its result lines.
pub fn run_tests(
    cmd: &mut Command,
    runner: Runner,
    echo: &mut dyn Write,
) -> Result<(Option<i32>, Tally)> {
    println!("$ {}", describe(cmd));
    let mut child = cmd
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("could not start `{}`", describe(cmd)))?;
    let mut tally = Tally::default();
    let mut last = String::new();
    if let Some(stdout) = child.stdout.take() {
        for line in BufReader::new(stdout).lines() {
            let line = line.with_context(|| format!("reading output of `{}`", describe(cmd)))?;
            // A closed stdout (e.g. piped into `head`) must not stop the runner early.
            let _ = writeln!(echo, "{line}");
            if matches!(runner, Runner::CargoTest) && line.trim_start().starts_with("test result:")
            {
                tally.add_line(&line);
            }
            if !line.trim().is_empty() {
                last = line;
            }
        }
        let _ = echo.flush();
    }
    if matches!(runner, Runner::Pytest) {
        tally.add_line(&last);
    }
    let status = child
        .wait()
        .with_context(|| format!("waiting for `{}`", describe(cmd)))?;
    Ok((status.code(), tally))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tally(lines: &[&str]) -> Tally {
        let mut t = Tally::default();
        lines.iter().for_each(|l| t.add_line(l));
        t
    }

    #[test]
    fn reads_cargo_result_lines() {
        let t = tally(&[
            "test result: ok. 12 passed; 0 failed; 2 ignored; 0 measured; 0 filtered out; finished in 0.31s",
            "test result: FAILED. 3 passed; 1 failed; 0 ignored; 0 measured; 5 filtered out; finished in 1.00s",
        ]);
        assert_eq!(
            t,
            Tally {
                passed: 15,
                failed: 1,
                skipped: 2
            }
        );
    }

    #[test]
    fn reads_pytest_summary_lines() {
        assert_eq!(
            tally(&["2 failed, 30 passed, 1 skipped, 3 warnings in 41.20s"]),
            Tally {
                passed: 30,
                failed: 2,
                skipped: 1
            }
        );
        assert_eq!(
            tally(&["1 error in 0.50s"]),
            Tally {
                passed: 0,
                failed: 1,
                skipped: 0
            }
        );
        assert_eq!(tally(&["no tests ran in 0.01s"]), Tally::default());
    }

    #[test]
    fn run_tests_echoes_and_tallies_a_real_process() {
        let mut cmd = Command::new("sh");
        cmd.arg("-c")
            .arg("echo 'test result: ok. 4 passed; 1 failed; 0 ignored'; exit 3");
        let mut echoed = Vec::new();
        let (code, t) = run_tests(&mut cmd, Runner::CargoTest, &mut echoed).unwrap();
        assert_eq!(code, Some(3));
        assert_eq!(echoed, b"test result: ok. 4 passed; 1 failed; 0 ignored\n");
        assert_eq!(
            t,
            Tally {
                passed: 4,
                failed: 1,
                skipped: 0
            }
        );
    }

    #[test]
    fn failing_command_error_names_it() {
        let err = run(Command::new("sh").arg("-c").arg("exit 7")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("sh -c exit 7") && msg.contains('7'), "{msg}");
        // The status itself, as std shows an exit code on Unix (not the '7' of the command).
        assert_eq!(msg, "`sh -c exit 7` failed (exit status: 7)");
    }
}
