//! End-to-end runs of `hil-runner hil` on the emulated card: tracking against the
//! co-simulation, the wall-clock timing summary, and the safe stop on every injected fault
//! and on SIGINT/SIGTERM. They need the packed FMUs (`cargo xtask fmus`), so they are
//! `#[ignore]`d; `cargo xtask test` runs them.

mod common;
#[path = "../../tests/fixtures/probe_fmu.rs"]
mod probe_fmu;

use common::{command, hil as run, require_fmus, text};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const H: f64 = 1e-3;

fn json(path: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&s).unwrap()
}

/// The CSV's header and rows.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = s.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i]).collect()
}

/// `card_final.json` says both the data registers and the outputs are at 0 V and DACEN is
/// clear; returns the document.
fn assert_card_safe(dir: &Path) -> serde_json::Value {
    let doc = json(&dir.join("card_final.json"));
    let card = &doc["card"];
    assert_eq!(card["dacen"], false, "{doc}");
    for d in card["dac"].as_array().unwrap() {
        // 0x2000 is 0 V in the DAC's offset binary.
        assert_eq!(d["code"], 0x2000, "{doc}");
        assert_eq!(d["volts"], 0.0, "{doc}");
        assert_eq!(d["output_volts"], 0.0, "{doc}");
    }
    doc
}

/// The CSV holds one row per period, t = k·h, from 0 up to the last sample the adapter
/// delivered before the stop.
fn assert_rows_up_to_the_stop(dir: &Path, last_sample_time: f64) {
    let (header, rows) = csv(&dir.join("results.csv"));
    let t = column(&header, &rows, "time");
    for (k, &tk) in t.iter().enumerate() {
        assert!((tk - k as f64 * H).abs() < 1e-9, "row {k} has t = {tk}");
    }
    let last = *t.last().unwrap();
    assert!(
        (last - last_sample_time).abs() < 1e-9,
        "CSV ends at {last}, the loop at {last_sample_time}"
    );
}

/// Mean of `y` over the last second of each 15 s reference segment of the paper scenario.
fn segment_ends(t: &[f64], y: &[f64]) -> Vec<f64> {
    (1..=4)
        .map(|seg| {
            let (lo, hi) = (15.0 * seg as f64 - 1.0, 15.0 * seg as f64);
            let v: Vec<f64> = t
                .iter()
                .zip(y)
                .filter(|(t, _)| **t >= lo && **t < hi)
                .map(|(_, y)| *y)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        })
        .collect()
}

/// Runs the paper scenario in co-simulation and on the emulated card (virtual clock, twice)
/// and checks `axis`: each segment settles within 0.5° of where the co-simulation settles,
/// and the steady-state error stays below 1.5 %.
fn tracks_the_cosimulation(axis: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (sim, hil, again) = (
        dir.path().join("sim"),
        dir.path().join("hil"),
        dir.path().join("again"),
    );
    let out = run(&["simulate", "--no-plot", "--out", sim.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    for d in [&hil, &again] {
        let out = run(&[
            "hil",
            "--device",
            "emulated",
            "--clock",
            "virtual",
            "--no-plot",
            "--out",
            d.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    }
    // Deterministic: a second run writes the same samples.
    assert_eq!(
        std::fs::read(hil.join("results.csv")).unwrap(),
        std::fs::read(again.join("results.csv")).unwrap()
    );

    let m = json(&hil.join("metrics.json"));
    assert_eq!(m["timing"]["cycles"], 60_001);
    assert_eq!(m["timing"]["missed_deadlines"], 0);
    assert_eq!(m["hil"]["stop_reason"], "completed");
    assert_card_safe(&hil);
    assert_rows_up_to_the_stop(&hil, 60.0);

    let (hs, rs) = csv(&sim.join("results.csv"));
    let (hh, rh) = csv(&hil.join("results.csv"));
    let name = format!("plant.{axis}");
    let ends_sim = segment_ends(&column(&hs, &rs, "time"), &column(&hs, &rs, &name));
    let ends_hil = segment_ends(&column(&hh, &rh, "time"), &column(&hh, &rh, &name));
    for (k, (s, h)) in ends_sim.iter().zip(&ends_hil).enumerate() {
        let diff = (h - s).abs().to_degrees();
        assert!(
            diff <= 0.5,
            "{axis}, segment {}: HIL settles {diff:.3}° from the co-simulation",
            k + 1
        );
    }
    let sse = m["axes"][axis]["steady_state_error_pct"].as_f64().unwrap();
    assert!(sse < 1.5, "{axis}: steady-state error {sse} %");
    // Samples are whole encoder counts from the power-up zero (ψ −45°, 0.167°/count; φ 0,
    // 0.176°/count).
    let (zero, res) = if axis == "psi" {
        (-45.0, 0.167)
    } else {
        (0.0, 0.176)
    };
    for y in column(&hh, &rh, &name) {
        let counts = (y.to_degrees() - zero) / res;
        assert!(
            (counts - counts.round()).abs() < 1e-6,
            "{axis} = {y} rad is not on the count grid"
        );
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn elevation_on_the_virtual_clock_tracks_the_cosimulation_within_quantization() {
    require_fmus();
    tracks_the_cosimulation("psi");
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn azimuth_on_the_virtual_clock_tracks_the_cosimulation_within_quantization() {
    require_fmus();
    tracks_the_cosimulation("phi");
}

/// `hil --clock wall --stop STOP` with `extra` options; checks the exit status, the card's
/// final state and the CSV, and returns the stdout and metrics.json.
fn wall_run(stop: &str, extra: &[&str]) -> (String, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let mut args = vec![
        "hil",
        "--clock",
        "wall",
        "--stop",
        stop,
        "--no-plot",
        "--out",
        d,
    ];
    args.extend_from_slice(extra);
    let out = run(&args);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_card_safe(dir.path());
    assert_rows_up_to_the_stop(dir.path(), stop.parse().unwrap());
    (text(&out.stdout), json(&dir.path().join("metrics.json")))
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn wall_clock_run_produces_the_timing_summary() {
    require_fmus();
    let (stdout, m) = wall_run("10", &["--overrun", "count"]);
    let t = &m["timing"];
    for k in [
        "period_s",
        "latency_p50_us",
        "latency_p99_us",
        "latency_max_us",
        "missed_deadlines",
        "cycles",
    ] {
        assert!(t[k].is_number(), "timing.{k} in {m}");
    }
    assert_eq!(t["period_s"], 0.001);
    assert_eq!(t["cycles"], 10_001, "one wake-up per period plus the first");
    assert_eq!(m["hil"]["clock"], "wall");
    for k in ["sched_fifo", "memory_locked"] {
        assert!(
            m["hil"]["realtime"][k].is_boolean(),
            "hil.realtime.{k} in {m}"
        );
    }
    assert_eq!(m["hil"]["realtime"]["spin_us"], 0);
    let steal = m["hil"]["realtime"]["host_steal_ms"].as_f64();
    assert!(steal.is_some_and(|s| s.is_finite() && s >= 0.0), "{m}");
    assert!(stdout.contains("wake-up latency p50") && stdout.contains("host steal time"));
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn wall_clock_run_reports_spin_pinning_and_timer_slack() {
    require_fmus();
    let (_, m) = wall_run("1", &["--spin-us", "200", "--cpu", "0"]);
    let rt = &m["hil"]["realtime"];
    assert_eq!(rt["spin_us"], 200, "{rt}");
    assert!(rt["timer_slack_ns"].is_u64(), "{rt}");
    // CPU 0 is granted unless a cpuset excludes it, which the warning then says.
    let warning = rt["warning"].as_str().unwrap_or("");
    assert!(
        rt["cpu"] == 0 || (rt["cpu"].is_null() && warning.contains("could not pin")),
        "{rt}"
    );
    assert_eq!(m["timing"]["cycles"], 1001);
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn every_injected_fault_stops_with_the_card_safe() {
    require_fmus();
    let wiring = tempfile::NamedTempFile::new().unwrap();
    let narrow = "[wiring.psi]\nencoder = 0\nsign = 1\ndeg_per_count = 0.167\nzero_deg = -45.0\nmin_deg = -50.0\nmax_deg = -30.0\n";
    std::fs::write(wiring.path(), narrow).unwrap();
    let w = wiring.path().to_str().unwrap();
    // A frozen encoder is only observable through its effect: the controller winds up to full
    // scale against an axis that "does not move". It is injected during the climb of the second
    // segment (on the stop, or holding still in hover, it is indistinguishable from stiction).
    let cases: [(&[&str], i32, &str); 7] = [
        (
            &["--fault", "encoder-stuck@16", "--stop", "22"],
            2,
            "psi encoder shows no motion",
        ),
        (
            &["--fault", "encoder-jump@1", "--stop", "8"],
            2,
            "jumped 1000 counts",
        ),
        (
            &["--fault", "dac-dead@1", "--stop", "8"],
            2,
            "DAC read-back of u1",
        ),
        (
            &["--fault", "adc-timeout@1", "--stop", "8"],
            2,
            "ADC conversion (mask 0x03) did not finish",
        ),
        (
            &[
                "--fault",
                "delay@1:300",
                "--overrun",
                "stop:5",
                "--stop",
                "8",
            ],
            2,
            "5 consecutive missed deadlines",
        ),
        (
            &["--fault", "panic@1", "--stop", "8"],
            101,
            "a panic unwound through the control loop",
        ),
        (&["--wiring", w, "--stop", "8"], 2, "left the safe envelope"),
    ];
    for (extra, code, reason) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut args = vec!["hil", "--no-plot", "--out", dir.path().to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = run(&args);
        assert_eq!(
            out.status.code(),
            Some(code),
            "{extra:?}: {}",
            text(&out.stderr)
        );
        let doc = assert_card_safe(dir.path());
        assert!(
            doc["stop_reason"].as_str().unwrap().contains(reason),
            "{extra:?}: {doc}"
        );
        // The card stopped the run; no FMI call failed, and the cause is said once.
        let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
        if code == 2 {
            let m = common::json(&dir.path().join("metrics.json"));
            let error = m["error"].as_str().unwrap();
            assert!(
                error.starts_with("instance 'plant' at t = ") && error.contains(": MF624 card: "),
                "{extra:?}: {error}"
            );
            assert!(!error.contains("fmi2"), "{extra:?}: {error}");
            assert_eq!(
                stdout.matches(reason).count() + stderr.matches(reason).count(),
                1,
                "{extra:?}: once, in the safe-stop line:\n{stdout}{stderr}"
            );
            let last = stderr.lines().last().unwrap_or("");
            assert!(
                last.starts_with("hil: ")
                    && last.contains(reason)
                    && last.contains("card at 0 V, DACEN cleared"),
                "{extra:?}: {last}"
            );
        }
        let last = doc["last_sample_time_s"].as_f64().unwrap();
        let stop: f64 = extra[extra.iter().position(|a| *a == "--stop").unwrap() + 1]
            .parse()
            .unwrap();
        assert!(last >= 1.0 && last < stop, "{extra:?} stopped at {last}");
        assert_rows_up_to_the_stop(dir.path(), last);
    }
}

/// Starts a wall-clock run, waits until it has logged `rows` samples, sends `signal`
/// (`times` times in a row).
fn interrupt(signal: &str, rows: usize, times: usize) -> (Option<i32>, tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let child = command(&[
        "hil",
        "--clock",
        "wall",
        "--stop",
        "30",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let csv = dir.path().join("results.csv");
    let started = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < rows {
        assert!(
            started.elapsed() < Duration::from_secs(25),
            "the run never logged {rows} rows"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    for _ in 0..times {
        let sent = Command::new("kill")
            .args(["-s", signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success(), "kill -s {signal}");
    }
    let out = child.wait_with_output().unwrap();
    (out.status.code(), dir, text(&out.stderr))
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn every_stop_signal_stops_a_running_loop_safely() {
    require_fmus();
    // Ctrl-C, kill, a closed terminal, Ctrl-\\, a timer, a user signal; and Ctrl-C twice in a
    // row, whose second one must not kill the process before the card is at 0 V.
    let cases = [
        ("INT", 1, 0, "SIGINT"),
        ("TERM", 1, 143, "SIGTERM"),
        ("HUP", 1, 129, "SIGHUP"),
        ("QUIT", 1, 131, "SIGQUIT"),
        ("ALRM", 1, 142, "SIGALRM"),
        ("USR1", 1, 138, "SIGUSR1"),
        ("INT", 2, 0, "SIGINT"),
    ];
    for (signal, times, code, name) in cases {
        let (status, dir, stderr) = interrupt(signal, 300, times);
        if times > 1 {
            // The second one ends the process at once, but only once the card is safe and
            // card_final.json written (it arrives while the first is being handled, or after).
            assert!(
                status.is_none() || status == Some(code),
                "{name} ×{times}: {stderr}"
            );
        } else {
            assert_eq!(status, Some(code), "{name}: {stderr}");
        }
        let doc = assert_card_safe(dir.path());
        if doc["written_by"] != "supervisor" {
            assert_eq!(doc["stop_reason"], format!("stopped by {name}"));
        }
        let last = doc["last_sample_time_s"].as_f64().unwrap();
        assert!(last > 0.2 && last < 30.0, "{name} at {last}");
        assert_rows_up_to_the_stop(dir.path(), last);
        // The loop's own safe stop writes the metrics; a second signal that came while the
        // card was live made the supervisor stop the loop and the card at once instead.
        if doc["written_by"] == "supervisor" {
            assert!(times > 1, "{name}: {doc}");
            assert_eq!(
                doc["stop_reason"],
                "supervisor: a second stop signal (SIGINT)"
            );
        } else if times == 1 || dir.path().join("metrics.json").exists() {
            let m = json(&dir.path().join("metrics.json"));
            assert!(m["timing"]["cycles"].as_u64().unwrap() > 200, "{m}");
        }
        // Else the second signal came once the loop had the card safe: it made the exit
        // immediate, before the metrics (the rows up to the stop are on disk, checked above).
    }
}

/// The state letter of a process (`R`, `S`, `T` for stopped, …) from /proc, if it exists.
fn process_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The state follows the command name's closing parenthesis.
    stat.rsplit_once(')')?.1.trim_start().chars().next()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn job_control_signals_to_the_process_group_stop_the_run_instead_of_freezing_the_card() {
    require_fmus();
    // Ctrl-Z sends SIGTSTP to the terminal's foreground process group: the supervisor and
    // the loop alike. SIGTTIN and SIGTTOU come to a background job that uses the terminal.
    use std::os::unix::process::CommandExt;
    // And Ctrl-Z twice: the second, while the run ends, must not suspend it either.
    for (signal, number, times) in [
        ("TSTP", libc::SIGTSTP, 1),
        ("TTIN", libc::SIGTTIN, 1),
        ("TTOU", libc::SIGTTOU, 1),
        ("TSTP", libc::SIGTSTP, 2),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let mut child = command(&[
            "hil",
            "--clock",
            "wall",
            "--stop",
            "30",
            "--no-plot",
            "--out",
            dir.path().to_str().unwrap(),
        ])
        .process_group(0)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
        let csv = dir.path().join("results.csv");
        let started = Instant::now();
        while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 300 {
            assert!(
                started.elapsed() < Duration::from_secs(25),
                "the run never got going"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let group = format!("-{}", child.id());
        for k in 0..times {
            if k > 0 {
                std::thread::sleep(Duration::from_millis(5));
            }
            assert!(
                Command::new("kill")
                    .args(["-s", signal, "--", &group])
                    .status()
                    .unwrap()
                    .success()
            );
        }
        // Nothing of the job may stay stopped (state T) with the card live: the run ends.
        let deadline = Instant::now() + Duration::from_secs(20);
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            let stopped = process_state(child.id()) == Some('T');
            if Instant::now() > deadline || stopped {
                let _ = Command::new("kill")
                    .args(["-s", "CONT", "--", &group])
                    .status();
                let _ = child.kill();
                panic!("SIG{signal}: the job was suspended (or never ended) with the card live");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut stderr = String::new();
        std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
        assert_eq!(status.code(), Some(128 + number), "SIG{signal}: {stderr}");
        let doc = assert_card_safe(dir.path());
        let reason = doc["stop_reason"].as_str().unwrap();
        if doc["written_by"] == "supervisor" {
            // A second one while the card was live: the supervisor stopped it at once.
            assert!(times > 1, "{doc}");
            assert!(
                reason.starts_with("supervisor: a second stop signal (SIGTSTP"),
                "{doc}"
            );
        } else {
            assert!(
                reason.starts_with(&format!("stopped by SIG{signal}")),
                "{doc}"
            );
        }
        let last = doc["last_sample_time_s"].as_f64().unwrap();
        assert!(last > 0.2 && last < 30.0, "SIG{signal} at {last}");
        assert_rows_up_to_the_stop(dir.path(), last);
    }
}

/// Every command that runs FMUs also runs under a profiler: valgrind keeps a real-time signal
/// for itself, which the stop-signal handlers must leave alone instead of failing.
#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus) and valgrind; cargo xtask test runs it"]
fn simulate_hil_and_sweep_run_under_valgrind() {
    require_fmus();
    let valgrind = ["/usr/bin/valgrind", "/usr/local/bin/valgrind"]
        .into_iter()
        .find(|p| Path::new(p).is_file())
        .expect("valgrind is missing: run scripts/bootstrap.sh (Debian package valgrind)");
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("sweep.toml");
    std::fs::write(
        &spec,
        "modes = [\"dob\"]\nsamples = 1\nseed = 1\n[[vary]]\nname = \"plant.a_psi\"\n\
         dist = \"uniform\"\nspread = 0.1\n",
    )
    .unwrap();
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let bin = env!("CARGO_BIN_EXE_hil-runner");
    let runs: [Vec<String>; 3] = [
        vec![
            "simulate".into(),
            "--stop".into(),
            "0.05".into(),
            "--no-plot".into(),
            "--out".into(),
            out("sim"),
        ],
        vec![
            "hil".into(),
            "--device".into(),
            "emulated".into(),
            "--stop".into(),
            "0.05".into(),
            "--no-plot".into(),
            "--out".into(),
            out("hil"),
        ],
        vec![
            "sweep".into(),
            spec.to_str().unwrap().into(),
            "--stop".into(),
            "0.05".into(),
            "--jobs".into(),
            "1".into(),
            "--keep-worst".into(),
            "0".into(),
            "--no-plot".into(),
            "--out".into(),
            out("sweep"),
        ],
    ];
    for args in runs {
        let o = Command::new(valgrind)
            .args(["--tool=none", "--trace-children=yes", "-q", bin])
            .args(&args)
            .current_dir(common::workspace())
            .output()
            .unwrap();
        let stderr = text(&o.stderr);
        assert!(o.status.success(), "{} under valgrind: {stderr}", args[0]);
        assert!(!stderr.contains("handler"), "{}: {stderr}", args[0]);
    }
    // Each wrote its results: 51 rows of 1 ms for the runs, one row for the sweep.
    for d in ["sim", "hil"] {
        let (_, rows) = csv(&dir.path().join(d).join("results.csv"));
        assert_eq!(rows.len(), 51, "{d}");
    }
    let runs = std::fs::read_to_string(dir.path().join("sweep/runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 2, "{runs}");
}

/// A HIL experiment whose controller is the probe FMU in `fail` mode from t = 1 s (x drives
/// u1, ψ feeds its input), on the emulated card over the wall clock.
fn crashing_controller(
    fail: i64,
    extra_env: Option<(&str, &str)>,
) -> (std::process::Child, tempfile::TempDir) {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let probe = dir.path().join("probe.fmu");
    probe_fmu::zip_dir(probe_fmu::probe_dir(probe_fmu::Build::Full), &probe);
    let cfg = dir.path().join("hil.toml");
    std::fs::write(
        &cfg,
        format!(
            r#"
stop_time = 30.0
step = 0.001
[fmus.plant]
path = "{}"
[fmus.controller]
path = "{}"
[[connections]]
from = "controller.x"
to = "plant.u1"
[[connections]]
from = "plant.psi"
to = "controller.u"
[start]
"controller.fail" = {fail}
"controller.t_event" = 1.0
"controller.level" = -10.0
"#,
            plant.display(),
            probe.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let mut cmd = command(&[
        "hil",
        "--config",
        cfg.to_str().unwrap(),
        "--clock",
        "wall",
        "--watchdog-ms",
        "200",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    if let Some((k, v)) = extra_env {
        cmd.env(k, v);
    }
    let child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, dir)
}

/// The supervisor's report and the card's state after the end.
fn supervised_end(
    child: std::process::Child,
    dir: &tempfile::TempDir,
) -> (Option<i32>, String, serde_json::Value) {
    let out = child.wait_with_output().unwrap();
    let doc = assert_card_safe(&dir.path().join("out"));
    (out.status.code(), text(&out.stderr), doc)
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_crashing_or_hanging_controller_leaves_the_card_at_zero() {
    use probe_fmu::fail;
    for (mode, code, why) in [
        (
            fail::SEGFAULT_FROM_T_EVENT,
            139,
            "the loop process was killed by SIGSEGV with the card live",
        ),
        (
            fail::ABORT_FROM_T_EVENT,
            134,
            "the loop process was killed by SIGABRT with the card live",
        ),
        (
            fail::HANG_FROM_T_EVENT,
            2,
            "watchdog: the loop's heartbeat stopped for 200 ms (a hung FMU call?)",
        ),
    ] {
        let (child, dir) = crashing_controller(mode, None);
        let (status, stderr, doc) = supervised_end(child, &dir);
        assert_eq!(status, Some(code), "mode {mode}: {stderr}");
        assert_eq!(doc["written_by"], "supervisor", "mode {mode}: {doc}");
        assert_eq!(
            doc["stop_reason"],
            format!("supervisor: {why}"),
            "mode {mode}"
        );
        let last = doc["last_sample_time_s"].as_f64().unwrap();
        assert!(
            (0.9..=1.1).contains(&last),
            "mode {mode}: the loop died at t = 1 s, not {last}"
        );
        assert!(
            stderr.contains("hil: supervisor: ") && stderr.contains("card at 0 V"),
            "{stderr}"
        );
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_killed_loop_or_a_hang_before_the_card_starts_is_handled_by_the_supervisor() {
    // SIGKILL of the loop process (the supervisor's child) with the card live.
    let (child, dir) = crashing_controller(0, None);
    let csv = dir.path().join("out/results.csv");
    let started = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 300 {
        assert!(
            started.elapsed() < Duration::from_secs(25),
            "the run never got going"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let children =
        std::fs::read_to_string(format!("/proc/{0}/task/{0}/children", child.id())).unwrap();
    let loop_pid = children
        .split_whitespace()
        .next()
        .expect("the loop process");
    assert!(
        Command::new("kill")
            .args(["-s", "KILL", loop_pid])
            .status()
            .unwrap()
            .success()
    );
    let (status, stderr, doc) = supervised_end(child, &dir);
    assert_eq!(status, Some(128 + 9), "{stderr}");
    assert_eq!(
        doc["stop_reason"],
        "supervisor: the loop process was killed by SIGKILL with the card live"
    );

    // A controller that hangs in fmi2Instantiate: the card never starts; two Ctrl-C end it.
    let (child, dir) = crashing_controller(0, Some(("PROBE_HANG_IN_INSTANTIATE", "1")));
    std::thread::sleep(Duration::from_millis(500));
    for _ in 0..2 {
        assert!(
            Command::new("kill")
                .args(["-s", "INT", &child.id().to_string()])
                .status()
                .unwrap()
                .success()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let (status, stderr, doc) = supervised_end(child, &dir);
    assert_eq!(status, Some(0), "Ctrl-C: {stderr}");
    assert_eq!(doc["written_by"], "supervisor", "{doc}");
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_stuck_encoder_trips_the_command_vs_motion_check_in_pid_mode_too() {
    // pid never saturates, so the full-thrust stall check cannot see a frozen encoder; once the
    // reference moves (30 s) it commands a thrust that cannot hold the body where the frozen
    // reading says it is. (pd never lifts the body off the stop: nothing to tell apart there.)
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let out = run(&[
        "hil",
        "--set",
        "controller.mode=3",
        "--fault",
        "encoder-stuck@20",
        "--stop",
        "60",
        "--no-plot",
        "--out",
        d,
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let doc = assert_card_safe(dir.path());
    let reason = doc["stop_reason"].as_str().unwrap();
    assert!(
        reason.contains("outside the commands that can hold the body"),
        "{reason}"
    );
    let last = doc["last_sample_time_s"].as_f64().unwrap();
    assert!((30.0..33.0).contains(&last), "tripped at {last} s");
    // Without the fault the same run completes: the check does not trip on a healthy loop.
    let healthy = tempfile::tempdir().unwrap();
    let out = run(&[
        "hil",
        "--set",
        "controller.mode=3",
        "--stop",
        "60",
        "--no-plot",
        "--out",
        healthy.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_hil_run_takes_an_input_file_a_record_list_and_an_output_interval() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("refs.csv");
    std::fs::write(&input, "time,psi_ref [rad]\n0,-0.3\n1,-0.3\n1,0.1\n").unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "hil",
        "--device",
        "emulated",
        "--clock",
        "virtual",
        "--stop",
        "2",
        "--input",
        input.to_str().unwrap(),
        "--record",
        "plant.psi,psi_ref,controller.u?",
        "--output-interval",
        "0.1",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_card_safe(&out);
    let (header, rows) = csv(&out.join("results.csv"));
    assert_eq!(
        header,
        [
            "time",
            "plant.psi",
            "psi_ref",
            "controller.u1",
            "controller.u2"
        ]
    );
    let t = column(&header, &rows, "time");
    assert_eq!(t.len(), 21);
    let r = column(&header, &rows, "psi_ref");
    for (ti, ri) in t.iter().zip(&r) {
        let want = if *ti < 1.0 - 1e-9 { -0.3 } else { 0.1 };
        assert_eq!(*ri, want, "psi_ref({ti})");
    }
    let run_json = json(&out.join("run.json"));
    assert_eq!(run_json["input"], input.to_str().unwrap());
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_hil_run_retunes_the_controller_at_an_event() {
    // The paper's experiment on the emulated card, once as shipped and once with the main
    // motor's limit lowered to 0.35 at 3 s: the runs agree row for row before the event and
    // u1 stays within the new limit from the first sample after it (the unchanged run needs
    // more to lift the body towards −20°).
    let [plant, controller] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let paper = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/paper.toml"
    ))
    .unwrap()
    .replace("../dist/CE150Plant.fmu", plant.to_str().unwrap())
    .replace("../dist/DOBController.fmu", controller.to_str().unwrap());
    let runs: Vec<(Vec<String>, Vec<Vec<f64>>)> = [
        "",
        "[[events]]\nat = 3.0\nset = { \"controller.u1_max\" = 0.35 }\n",
    ]
    .iter()
    .enumerate()
    .map(|(k, events)| {
        let cfg = dir.path().join(format!("paper{k}.toml"));
        std::fs::write(&cfg, format!("{paper}\n{events}")).unwrap();
        let out = dir.path().join(format!("out{k}"));
        let o = run(&[
            "hil",
            "--config",
            cfg.to_str().unwrap(),
            "--device",
            "emulated",
            "--clock",
            "virtual",
            "--stop",
            "6",
            // the card measures no rotor speeds
            "--record",
            "psi_ref,plant.psi,plant.phi,controller.u?",
            "--no-plot",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert_card_safe(&out);
        csv(&out.join("results.csv"))
    })
    .collect();
    let (header, plain) = &runs[0];
    let (header_e, tuned) = &runs[1];
    assert_eq!(header, header_e);
    let t = column(header, plain, "time");
    let (u_plain, u_tuned) = (
        column(header, plain, "controller.u1"),
        column(header, tuned, "controller.u1"),
    );
    let first_after = t.iter().position(|&ti| ti > 3.0 + 1e-9).unwrap();
    assert_eq!(
        plain[..first_after],
        tuned[..first_after],
        "the runs differ before the event"
    );
    assert!(
        u_plain[first_after..].iter().any(|&u| u > 0.4),
        "the unchanged run never needs more than the new limit"
    );
    let worst = u_tuned[first_after..]
        .iter()
        .cloned()
        .fold(f64::MIN, f64::max);
    assert!(
        worst <= 0.35,
        "u1 reaches {worst} after the limit was lowered to 0.35"
    );
}
