//! Error paths of `hil-runner simulate` with the probe FMU (`tests/fixtures/probe/`): FMUs
//! that cannot be loaded, a model that cannot be built, and runs that fail part-way. Each
//! must say what went wrong and where, exit non-zero, and (for a run that started) leave
//! the results up to the failure.

#[path = "../../tests/fixtures/probe_fmu.rs"]
mod probe_fmu;

use probe_fmu::{Build, fail, scratch, with_probe, zip_dir, zip_dir_without};
use std::path::Path;
use std::process::{Command, Output};

fn hil(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hil-runner"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Writes an experiment with the probe alone at `fmu` (x recorded, no resets: level = -1)
/// plus `extra` TOML lines, and runs it; returns the output and the results directory.
fn simulate(dir: &Path, fmu: &Path, start: &str, extra: &str) -> (Output, std::path::PathBuf) {
    let cfg = dir.join("experiment.toml");
    std::fs::write(
        &cfg,
        format!(
            r#"
stop_time = 1.0
step = 0.01
record = ["probe.x"]
{extra}
[fmus.probe]
path = "{}"
[start]
"probe.level" = -1.0
{start}
"#,
            fmu.display()
        ),
    )
    .unwrap();
    let out_dir = dir.join("out");
    let out = hil(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--no-plot",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    (out, out_dir)
}

/// Time and x of every row of a results file.
fn rows(csv: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("\"time\",\"probe.x\""));
    lines
        .map(|l| {
            let (t, x) = l.split_once(',').unwrap();
            (t.parse().unwrap(), x.parse().unwrap())
        })
        .collect()
}

fn assert_not_started(out: &Output, out_dir: &Path, wants: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    for w in wants {
        assert!(err.contains(w), "missing «{w}» in: {err}");
    }
    assert!(
        !out_dir.join("results.csv").exists(),
        "no results for a run that never started"
    );
}

#[test]
fn a_corrupt_archive_is_named() {
    let dir = scratch("corrupt");
    let fmu = dir.join("corrupt.fmu");
    std::fs::write(&fmu, b"PK\x03\x04 this is not a zip archive").unwrap();
    let (out, out_dir) = simulate(&dir, &fmu, "", "");
    assert_not_started(
        &out,
        &out_dir,
        &[
            "instance 'probe'",
            "corrupt.fmu",
            "is not a valid FMU archive",
        ],
    );
}

#[test]
fn a_missing_model_description_is_named() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("no-md");
        let fmu = dir.join("no_md.fmu");
        zip_dir_without(probe, &fmu, &|name| name == "modelDescription.xml");
        let (out, out_dir) = simulate(&dir, &fmu, "", "");
        assert_not_started(
            &out,
            &out_dir,
            &["no_md.fmu", "contains no modelDescription.xml"],
        );
    });
}

#[test]
fn a_missing_linux64_binary_is_named() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("no-bin");
        let fmu = dir.join("no_bin.fmu");
        zip_dir_without(probe, &fmu, &|name| name.starts_with("binaries/"));
        let (out, out_dir) = simulate(&dir, &fmu, "", "");
        assert_not_started(
            &out,
            &out_dir,
            &[
                "no_bin.fmu",
                "has no binary for this platform",
                "binaries/linux64/probe.so",
            ],
        );
    });
}

#[test]
fn a_missing_symbol_is_named() {
    with_probe(Build::WithoutDoStep, |probe| {
        let dir = scratch("no-symbol");
        let fmu = dir.join("no_do_step.fmu");
        zip_dir(probe, &fmu);
        let (out, out_dir) = simulate(&dir, &fmu, "", "");
        assert_not_started(
            &out,
            &out_dir,
            &[
                "no_do_step.fmu",
                "probe.so",
                "CoSimulation",
                "missing symbol fmi2DoStep",
            ],
        );
    });
}

#[test]
fn an_unknown_variable_in_a_connection_is_named() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("unknown-var");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let extra = r#"
[fmus.second]
path = "probe.fmu"
[[connections]]
from = "probe.x"
to = "second.speed"
[[connections]]
from = "probe.x"
to = "ghost.u"
"#;
        let (out, out_dir) = simulate(&dir, &fmu, "", extra);
        assert_not_started(
            &out,
            &out_dir,
            &[
                "invalid co-simulation model",
                "'second.speed': instance 'second' (Probe) has no variable 'speed'",
                "'ghost.u': unknown instance 'ghost'",
            ],
        );
    });
}

#[test]
fn fmi2error_mid_run_names_instance_call_and_time_and_keeps_the_rows_before() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("fmi2error");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        // The probe fails from the step starting at t_event = 0.25 s.
        let (out, out_dir) = simulate(
            &dir,
            &fmu,
            &format!("\"probe.fail\" = {}", fail::ERROR_FROM_T_EVENT),
            "",
        );
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let want = "instance 'probe': fmi2DoStep at t = 0.25 s returned fmi2Error: \
                    step failed at t = 0.25";
        assert!(err.contains(want), "missing «{want}» in: {err}");
        // Rows 0, 0.01, …, 0.25, on the decay x = e^{-t} of the probe (k = 1, u = 0).
        let r = rows(&out_dir.join("results.csv"));
        assert_eq!(r.len(), 26);
        let (t_last, x_last) = *r.last().unwrap();
        assert_eq!(t_last, 0.25);
        assert!(
            (x_last - (-0.25f64).exp()).abs() < 1e-12,
            "x(0.25) = {x_last}"
        );
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("metrics.json")).unwrap())
                .unwrap();
        assert!(m["error"].as_str().unwrap().contains(want), "{m}");
    });
}

#[test]
fn a_nan_or_infinite_output_is_named_with_its_time_and_keeps_the_rows_before() {
    with_probe(Build::Full, |probe| {
        for (mode, shown) in [
            (fail::NAN_FROM_T_EVENT, "NaN"),
            (fail::INFINITE_FROM_T_EVENT, "inf"),
        ] {
            let dir = scratch(&format!("non-finite-{mode}"));
            let fmu = dir.join("probe.fmu");
            zip_dir(probe, &fmu);
            // x turns NaN or +inf with the step that reaches t_event = 0.3 s.
            let (out, out_dir) = simulate(
                &dir,
                &fmu,
                &format!("\"probe.fail\" = {mode}\n\"probe.t_event\" = 0.3"),
                "",
            );
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{err}");
            let want = format!("variable 'x' of instance 'probe' is {shown} at t = 0.3 s");
            assert!(err.contains(&want), "missing «{want}» in: {err}");
            let r = rows(&out_dir.join("results.csv"));
            assert_eq!(r.len(), 30, "rows 0 … 0.29");
            let (t_last, x_last) = *r.last().unwrap();
            assert_eq!(t_last, 0.29);
            assert!(
                (x_last - (-0.29f64).exp()).abs() < 1e-12,
                "x(0.29) = {x_last}"
            );
            // Nothing non-finite is written or scored: metrics.json says why the run ended.
            assert_no_non_finite(&out_dir.join("results.csv"));
            let m = metrics(&out_dir);
            assert_eq!(m["error"].as_str(), Some(want.as_str()), "{m}");
        }
    });
}

/// metrics.json of a run.
fn metrics(out_dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out_dir.join("metrics.json")).unwrap()).unwrap()
}

/// No cell of a results file reads as NaN or an infinity.
fn assert_no_non_finite(csv: &Path) {
    let text = std::fs::read_to_string(csv).unwrap();
    for line in text.lines().skip(1) {
        for cell in line.split(',') {
            let x: f64 = cell.parse().unwrap_or_else(|_| panic!("{cell} in {line}"));
            assert!(x.is_finite(), "{cell} in {line}");
        }
    }
}

#[test]
fn a_signal_whose_interpolation_overflows_ends_the_run_naming_it_and_keeps_the_rows_before() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("source-overflow");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        // Finite breakpoints whose linear interpolation overflows from 0.5 s (NaN there, as
        // inf · 0, infinite after): the input it drives would be fed no number.
        let signal = r#"
[[signals]]
name = "u_src"
to = ["probe.u"]
times = [0.0, 0.5, 1.0]
values = [0.0, -1.7e308, 1.7e308]
interpolation = "linear"
"#;
        let (out, out_dir) = simulate(&dir, &fmu, "", signal);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let want = "source 'u_src' (driving probe.u) is NaN at t = 0.5 s";
        assert!(err.contains(want), "missing «{want}» in: {err}");
        // The rows up to the step that would have taken it: 0, 0.01, …, 0.5.
        let r = rows(&out_dir.join("results.csv"));
        assert_eq!(r.len(), 51);
        assert_eq!(r.last().unwrap().0, 0.5);
        assert_no_non_finite(&out_dir.join("results.csv"));
        assert_eq!(metrics(&out_dir)["error"].as_str(), Some(want));
    });
}

#[test]
fn finite_values_too_large_to_score_fail_the_run_instead_of_a_null_figure() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("too-large-to-score");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        // x = 1e200 e^{-t} tracks a reference 0: its IAE is a number, its ISE (≈ 4e399) none.
        let axis = r#"
[[signals]]
name = "r"
to = []
times = [0.0]
values = [0.0]
[[axes]]
name = "x"
output = "probe.x"
reference = "r"
"#;
        let (out, out_dir) = simulate(&dir, &fmu, "\"probe.x0\" = 1e200", axis);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let want = "the recorded values are finite but too large to score: ise of axis 'x' is inf";
        assert!(err.contains(want), "missing «{want}» in: {err}");
        let m = metrics(&out_dir);
        assert_eq!(m["error"].as_str(), Some(want));
        let iae = m["axes"]["x"]["iae"].as_f64().unwrap();
        let exact = 1e200 * (1.0 - (-1.0f64).exp());
        assert!((iae - exact).abs() < 1e-3 * exact, "{iae} vs {exact}");
        let csv = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 101, "the whole run is kept");
    });
}

#[test]
fn a_failed_initialization_is_said_once_without_a_table() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("init-fails");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let (out, out_dir) = simulate(
            &dir,
            &fmu,
            &format!("\"probe.fail\" = {}", fail::EXIT_INITIALIZATION),
            "",
        );
        let err = stderr(&out);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(1), "{err}");
        let want = "instance 'probe': fmi2ExitInitializationMode at t = 0 s returned fmi2Error: \
                    x0 = 1 is out of range";
        let lines: Vec<&str> = err.lines().filter(|l| l.contains("out of range")).collect();
        // The FMU's own log line (at warn level here) and the error, nothing more.
        assert_eq!(lines.len(), 2, "{err}");
        assert_eq!(lines[1], format!("error: {want}"), "{err}");
        assert!(stdout.is_empty(), "no metrics table: {stdout}");
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m["error"], want, "metrics.json still says what happened");
    });
}

#[test]
fn the_fmus_reason_logged_as_info_reaches_the_user() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("reason-as-info");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let (out, _) = simulate(
            &dir,
            &fmu,
            &format!("\"probe.fail\" = {}", fail::REASON_LOGGED_AS_OK),
            "",
        );
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let want = "instance 'probe': fmi2DoStep at t = 0 s returned fmi2Error: the reason: \
                    k = 1 is out of range";
        assert!(err.contains(want) || String::from_utf8_lossy(&out.stdout).contains(want));
    });
}

#[test]
fn a_closed_standard_output_ends_the_command_quietly() {
    with_probe(Build::Full, |probe| {
        // The reader is gone before the command writes (`hil-runner info … | head -0`): a pipe
        // whose read end is closed before the command starts.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .arg("info")
            .arg(probe)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(141), "{err}");
        assert!(err.is_empty(), "no panic, no message: {err}");
    });
}

#[test]
fn info_reads_the_model_description_only() {
    with_probe(Build::Full, |probe| {
        // No binary at all: `info` still describes the FMU, since it never loads one.
        let dir = scratch("info-no-bin");
        let fmu = dir.join("no_bin.fmu");
        zip_dir_without(probe, &fmu, &|name| name.starts_with("binaries/"));
        let out = hil(&["info", fmu.to_str().unwrap()]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("model      Probe") && text.contains("crossings"),
            "{text}"
        );
    });
}

#[test]
fn sigint_ends_a_simulation_with_its_results_and_no_leftovers() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("sigint");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        // Its own temporary folder, to see that the unpacked FMU is removed.
        let tmp = dir.join("tmp");
        std::fs::create_dir_all(&tmp).unwrap();
        let cfg = dir.join("long.toml");
        std::fs::write(
            &cfg,
            format!(
                "stop_time = 100000.0\nstep = 0.001\nrecord = [\"probe.x\"]\n[fmus.probe]\npath = \"{}\"\n",
                fmu.display()
            ),
        )
        .unwrap();
        let out_dir = dir.join("out");
        let child = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .args([
                "simulate",
                "--config",
                cfg.to_str().unwrap(),
                "--no-plot",
                "--out",
            ])
            .arg(&out_dir)
            .env("TMPDIR", &tmp)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let csv = out_dir.join("results.csv");
        let started = std::time::Instant::now();
        while std::fs::metadata(&csv).map_or(0, |m| m.len()) < 100_000 {
            assert!(started.elapsed().as_secs() < 60, "the run never got going");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let sent = Command::new("kill")
            .args(["-s", "INT", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(130), "128 + SIGINT: {err}");
        assert!(
            err.contains("the run stopped early: stopped by SIGINT at t = "),
            "{err}"
        );
        // Every row is whole (the last one too), and metrics.json covers what ran.
        let r = rows(&csv);
        let (t_last, _) = *r.last().unwrap();
        assert!(t_last > 0.0 && t_last < 100000.0);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("metrics.json")).unwrap())
                .unwrap();
        let e = m["error"].as_str().unwrap();
        assert_eq!(e, format!("stopped by SIGINT at t = {t_last} s"));
        let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
        assert!(left.is_empty(), "temporary folders left: {left:?}");
    });
}

#[test]
fn a_full_disk_is_reported_once_with_what_was_written() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("full-disk");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        // results.csv leads to /dev/full, which answers every write with ENOSPC.
        let out_dir = dir.join("out");
        std::fs::create_dir_all(&out_dir).unwrap();
        std::os::unix::fs::symlink("/dev/full", out_dir.join("results.csv")).unwrap();
        let (out, _) = simulate(&dir, &fmu, "", "");
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{err}");
        let want = "results.csv: No space left on device (os error 28); nothing was written";
        assert_eq!(err.matches("No space left").count(), 1, "{err}");
        assert!(err.contains(want), "{err}");
    });
}

#[test]
fn memory_does_not_grow_with_the_run() {
    use std::os::unix::process::CommandExt;
    with_probe(Build::Full, |probe| {
        let dir = scratch("long-run");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let cfg = dir.join("long.toml");
        // 10^7 rows: held in memory, their two columns alone would take 160 MB.
        std::fs::write(
            &cfg,
            format!(
                "stop_time = 10000.0\nstep = 0.001\nrecord = [\"probe.x\"]\n[fmus.probe]\npath = \"{}\"\n",
                fmu.display()
            ),
        )
        .unwrap();
        let out_dir = dir.join("out");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
        cmd.args(["simulate", "--config", cfg.to_str().unwrap(), "--out"])
            .arg(&out_dir);
        // SAFETY: setrlimit is async-signal-safe and only limits the child's data segment
        // (heap and anonymous mappings) to 64 MB.
        unsafe {
            cmd.pre_exec(|| {
                let limit = libc::rlimit {
                    rlim_cur: 64 << 20,
                    rlim_max: 64 << 20,
                };
                if libc::setrlimit(libc::RLIMIT_DATA, &limit) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            });
        }
        let out = cmd.output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        // Every row is in the CSV.
        let csv = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 10_000_001);
    });
}

#[test]
fn a_call_that_never_returns_ends_the_run_with_its_results() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("call-timeout");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let tmp = dir.join("tmp");
        std::fs::create_dir_all(&tmp).unwrap();
        let cfg = dir.join("hang.toml");
        std::fs::write(
            &cfg,
            format!(
                "stop_time = 1.0\nstep = 0.01\nrecord = [\"probe.x\"]\n[fmus.probe]\npath = \"{}\"\n\
                 [start]\n\"probe.level\" = -1.0\n\"probe.fail\" = {}\n",
                fmu.display(),
                fail::HANG_FROM_T_EVENT
            ),
        )
        .unwrap();
        let out_dir = dir.join("out");
        let out = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .args(["simulate", "--config", cfg.to_str().unwrap(), "--no-plot"])
            .args(["--call-timeout", "0.5", "--out"])
            .arg(&out_dir)
            .env("TMPDIR", &tmp)
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let want = "instance 'probe': fmi2DoStep at t = 0.25 s did not return within 0.5 s \
                    (--call-timeout)";
        assert!(
            err.contains(&format!("the run stopped early: {want}")),
            "{err}"
        );
        // The rows before the hung step are all on disk, and metrics.json names the cause.
        let r = rows(&out_dir.join("results.csv"));
        assert_eq!(r.len(), 26, "rows 0 … 0.25");
        assert!((r[25].1 - (-0.25f64).exp()).abs() < 1e-12);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m["error"], want);
        let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
        assert!(left.is_empty(), "temporary folders left: {left:?}");
    });
}

#[test]
fn an_isolated_fmu_that_crashes_is_reported_with_the_results_up_to_then() {
    with_probe(Build::Full, |probe| {
        for (mode, how) in [
            (
                fail::SEGFAULT_FROM_T_EVENT,
                "returned fmi2Fatal: the FMU's process crashed with SIGSEGV",
            ),
            (
                fail::ABORT_FROM_T_EVENT,
                "returned fmi2Fatal: the FMU's process crashed with SIGABRT (abort)",
            ),
            // An FMU error crosses the process boundary unchanged.
            (
                fail::ERROR_FROM_T_EVENT,
                "returned fmi2Error: step failed at t = 0.25",
            ),
        ] {
            let dir = scratch(&format!("isolate-{mode}"));
            let fmu = dir.join("probe.fmu");
            zip_dir(probe, &fmu);
            let cfg = dir.join("crash.toml");
            std::fs::write(
                &cfg,
                format!(
                    "stop_time = 1.0\nstep = 0.01\nrecord = [\"probe.x\"]\n[fmus.probe]\npath = \"{}\"\n\
                     [start]\n\"probe.level\" = -1.0\n\"probe.fail\" = {mode}\n",
                    fmu.display()
                ),
            )
            .unwrap();
            let out_dir = dir.join("out");
            let out = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
                .args([
                    "simulate",
                    "--config",
                    cfg.to_str().unwrap(),
                    "--no-plot",
                    "--isolate",
                ])
                .arg("--out")
                .arg(&out_dir)
                .output()
                .unwrap();
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "the master survives: {err}");
            let want = format!("instance 'probe': fmi2DoStep at t = 0.25 s {how}");
            assert!(err.contains(&want), "missing «{want}» in: {err}");
            let r = rows(&out_dir.join("results.csv"));
            assert_eq!(r.len(), 26, "rows 0 … 0.25");
            assert!((r[25].1 - (-0.25f64).exp()).abs() < 1e-12);
            let m: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out_dir.join("metrics.json")).unwrap(),
            )
            .unwrap();
            assert_eq!(m["error"], want);
        }
    });
}

/// Without --isolate a crash in an FMU ends the master, with a word on what happened and how
/// to contain it (not a bare "Segmentation fault"); the rows before it are on disk.
#[test]
fn a_crash_in_an_fmu_without_isolate_says_how_to_contain_it() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("crash-unisolated");
        let fmu = dir.join("probe.fmu");
        zip_dir(probe, &fmu);
        let cfg = dir.join("crash.toml");
        std::fs::write(
            &cfg,
            format!(
                "stop_time = 1.0\nstep = 0.01\nrecord = [\"probe.x\"]\n[fmus.probe]\npath = \"{}\"\n\
                 [start]\n\"probe.level\" = -1.0\n\"probe.fail\" = {}\n",
                fmu.display(),
                fail::SEGFAULT_FROM_T_EVENT
            ),
        )
        .unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .args([
                "simulate",
                "--config",
                cfg.to_str().unwrap(),
                "--no-plot",
                "--out",
            ])
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let err = stderr(&out);
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(out.status.signal(), Some(libc::SIGSEGV), "{err}");
        assert!(err.contains("most likely in the code of an FMU"), "{err}");
        assert!(
            err.contains("--isolate runs each FMU in a process of its own"),
            "{err}"
        );
    });
}
