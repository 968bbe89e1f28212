//! The master is not tied to this project's FMUs: the hand-written C probe FMU
//! (`tests/fixtures/probe/`, no code of this workspace in it) runs through `hil-runner
//! simulate --config` as Co-Simulation and as Model Exchange (state and time events handled
//! by the master's solver) and follows its closed-form solution; and the CE 150 FMUs in the
//! master reproduce the plain Rust composition of the same models step for step.
//! (The comparison with FMPy on a third-party-built FMU is in `tests/test_master.py`.)

#[path = "../benches/support/direct_loop.rs"]
mod direct_loop;
#[path = "../../tests/fixtures/probe_fmu.rs"]
mod probe_fmu;

use cosim::results::Trace;
use experiment::scenario;
use hil_runner::bench;
use probe_fmu::{Build, fail, scratch, with_probe, zip_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Runs `simulate` on an experiment file written to `dir`; returns its output and the results
/// directory.
fn run_simulate(dir: &Path, toml: &str) -> (std::process::Output, PathBuf) {
    let cfg = dir.join("experiment.toml");
    std::fs::write(&cfg, toml).unwrap();
    let out_dir = dir.join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
        .args(["simulate", "--config", cfg.to_str().unwrap(), "--no-plot"])
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    (out, out_dir)
}

/// Runs `simulate` on an experiment file for the probe and reads `results.csv`.
fn simulate(dir: &Path, toml: &str) -> Trace {
    let (out, out_dir) = run_simulate(dir, toml);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    experiment::results::read_csv(&out_dir.join("results.csv")).unwrap()
}

/// The row of communication point `t` (the last one at that time).
fn row_of(trace: &Trace, t: f64) -> usize {
    trace
        .time()
        .iter()
        .rposition(|&ti| (ti - t).abs() < 1e-12)
        .unwrap_or_else(|| panic!("no row at {t}"))
}

fn probe_archive(dir: &Path, probe: &Path) -> PathBuf {
    let fmu = dir.join("probe.fmu");
    zip_dir(probe, &fmu);
    fmu
}

#[test]
fn probe_follows_its_exact_solution_with_an_input_step_in_cs_and_me() {
    with_probe(Build::Full, |probe| {
        for (iface, tol) in [("cs", 1e-12), ("me", 1e-6)] {
            let dir = scratch(&format!("input-step-{iface}"));
            let fmu = probe_archive(&dir, probe);
            // dx/dt = -k (x - u), k = 2, x(0) = 1, no resets (level -1); u: 0, then 3 from 0.5 s.
            let trace = simulate(
                &dir,
                &format!(
                    r#"
stop_time = 1.0
step = 0.01
tolerance = 1e-10
record = ["u_src", "probe.x"]
[fmus.probe]
path = "{}"
interface = "{iface}"
[start]
"probe.k" = 2.0
"probe.level" = -1.0
[[signals]]
name = "u_src"
to = ["probe.u"]
times = [0, 0.5]
values = [0, 3]
"#,
                    fmu.display()
                ),
            );
            // In ME the time event at t_event = 0.25 s (ticked) has a row just before and one
            // just after it, at the same time, as FMPy records events.
            assert_eq!(
                trace.len(),
                if iface == "me" { 102 } else { 101 },
                "{iface}"
            );
            let x = trace.column("probe.x").unwrap();
            for (i, (&t, &xi)) in trace.time().iter().zip(x).enumerate() {
                let want = if t <= 0.5 {
                    (-2.0 * t).exp()
                } else {
                    3.0 + ((-1.0f64).exp() - 3.0) * (-2.0 * (t - 0.5)).exp()
                };
                assert!(
                    (xi - want).abs() < tol,
                    "{iface}: x[{i}] at t = {t}: {xi} vs {want}"
                );
            }
            assert_eq!(
                trace.column("u_src").unwrap()[row_of(&trace, 0.5)],
                3.0,
                "u(0.5) = 3"
            );
        }
    });
}

#[test]
fn a_tunable_parameter_changed_by_an_event_follows_the_exact_solution_in_cs_and_me() {
    with_probe(Build::Full, |probe| {
        for (iface, tol) in [("cs", 1e-12), ("me", 1e-6)] {
            let dir = scratch(&format!("event-{iface}"));
            let fmu = probe_archive(&dir, probe);
            // dx/dt = -k x, x(0) = 1, no resets; k = 1, then 3 from 0.5 s (an event), then
            // 0.5 from 0.8 s.
            let trace = simulate(
                &dir,
                &format!(
                    r#"
stop_time = 1.0
step = 0.01
tolerance = 1e-10
record = ["probe.x", "probe.k"]
[fmus.probe]
path = "{}"
interface = "{iface}"
[start]
"probe.level" = -1.0
[[events]]
at = 0.5
set = {{ "probe.k" = 3.0 }}
[[events]]
at = 0.8
set = {{ "probe.k" = 0.5 }}
"#,
                    fmu.display()
                ),
            );
            assert_eq!(
                trace.len(),
                if iface == "me" { 102 } else { 101 },
                "{iface}"
            );
            let x = trace.column("probe.x").unwrap();
            let k = trace.column("probe.k").unwrap();
            let (x05, x08) = ((-0.5f64).exp(), (-0.5f64).exp() * (-0.9f64).exp());
            for (i, &t) in trace.time().iter().enumerate() {
                let want = if t <= 0.5 + 1e-9 {
                    (-t).exp()
                } else if t <= 0.8 + 1e-9 {
                    x05 * (-3.0 * (t - 0.5)).exp()
                } else {
                    x08 * (-0.5 * (t - 0.8)).exp()
                };
                assert!(
                    (x[i] - want).abs() < tol,
                    "{iface}: x[{i}] at t = {t}: {} vs {want}",
                    x[i]
                );
            }
            // A row ends the step that led to its time, so the row of a change still shows the
            // value before it; the next row, the new one (as with inputs).
            let (at05, at08) = (row_of(&trace, 0.5), row_of(&trace, 0.8));
            assert_eq!(
                (k[at05], k[at05 + 1], k[at08], k[at08 + 1]),
                (1.0, 3.0, 3.0, 0.5),
                "{iface}"
            );
        }
        // After the stop, and (at 0.995 s with 0.01 s steps) on the last communication point,
        // where no step follows to apply it: both refused, not dropped.
        for (i, at) in ["1.5", "0.995"].into_iter().enumerate() {
            let dir = scratch(&format!("event-late-{i}"));
            let fmu = probe_archive(&dir, probe);
            let (out, out_dir) = run_simulate(
                &dir,
                &format!(
                    "stop_time = 1.0\nstep = 0.01\n[fmus.probe]\npath = \"{}\"\n[[events]]\n\
                     at = {at}\nset = {{ \"probe.k\" = 3.0 }}\n",
                    fmu.display()
                ),
            );
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{at}: {err}");
            assert!(
                err.contains(&format!(
                    "the event at {at} s is outside the run from 0 s to 1 s, or applies no \
                     earlier than its last communication point"
                )),
                "{err}"
            );
            assert!(!out_dir.join("results.csv").exists(), "nothing written");
        }
    });
}

#[test]
fn probe_state_and_time_events_in_model_exchange() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("events-me");
        let fmu = probe_archive(&dir, probe);
        // Defaults: k = 1, u = 0, x reset from 0.5 to 1 (period ln 2), ticked from 0.25 s.
        let trace = simulate(
            &dir,
            &format!(
                r#"
stop_time = 2.0
step = 0.01
tolerance = 1e-10
record = ["probe.x", "probe.crossings", "probe.ticked"]
[fmus.probe]
path = "{}"
interface = "me"
"#,
                fmu.display()
            ),
        );
        // A row at each communication point, and one just before and one just after each
        // event, at its time (as FMPy records events): the time event at 0.25 s (a
        // communication point: one row more) and the resets at ln 2 and 2 ln 2 (two more each).
        assert_eq!(trace.len(), 201 + 1 + 2 * 2);
        let period = 2f64.ln();
        let t = trace.time();
        let x = trace.column("probe.x").unwrap();
        let n = trace.column("probe.crossings").unwrap();
        let ticked = trace.column("probe.ticked").unwrap();
        let twice: Vec<f64> = t
            .windows(2)
            .filter(|w| w[0] == w[1])
            .map(|w| w[0])
            .collect();
        assert_eq!(twice.len(), 3, "{twice:?}");
        assert_eq!(twice[0], 0.25);
        for (k, &te) in twice[1..].iter().enumerate() {
            let want = (k + 1) as f64 * period;
            assert!((te - want).abs() < 1e-9, "reset {k} at {te}, not {want}");
        }
        for i in 0..t.len() {
            // The row just before an event: the state and counters of the left limit.
            let before = i + 1 < t.len() && t[i + 1] == t[i];
            let reset_here = before && t[i] != 0.25;
            let resets = ((t[i] + 1e-9) / period).floor() - f64::from(u8::from(reset_here));
            let want = if reset_here {
                0.5
            } else {
                (-(t[i] - resets * period)).exp()
            };
            assert!(
                (x[i] - want).abs() < 1e-6,
                "x({}) = {} vs {want}",
                t[i],
                x[i]
            );
            assert_eq!(n[i], resets, "crossings at row {i}, t = {}", t[i]);
            let on = t[i] > 0.25 || (t[i] == 0.25 && !before);
            assert_eq!(ticked[i], f64::from(u8::from(on)), "ticked at row {i}");
        }
    });
}

#[test]
fn a_request_to_terminate_ends_the_run_normally_with_its_last_row() {
    with_probe(Build::Full, |probe| {
        for iface in ["cs", "me"] {
            let dir = scratch(&format!("terminate-{iface}"));
            let fmu = probe_archive(&dir, probe);
            // The probe asks to stop at t_event = 0.25 (as the Reference-FMUs' Stair does at 9 s).
            let (out, out_dir) = run_simulate(
                &dir,
                &format!(
                    "stop_time = 1.0\nstep = 0.05\nrecord = [\"probe.x\", \"probe.ticked\"]\n\
                     [fmus.probe]\npath = \"{}\"\ninterface = \"{iface}\"\n\
                     [start]\n\"probe.fail\" = {}\n\"probe.level\" = -1.0\n",
                    fmu.display(),
                    fail::TERMINATE_AT_T_EVENT
                ),
            );
            let stdout = String::from_utf8_lossy(&out.stdout);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(0), "{iface}: {stdout}{stderr}");
            let notes: Vec<&str> = stdout.lines().filter(|l| l.starts_with("note:")).collect();
            assert_eq!(
                notes,
                [
                    "note: instance 'probe' asked to end the simulation at t = 0.25 s \
                  (terminateSimulation)"
                ],
                "{iface}: {stdout}"
            );
            assert!(!stderr.contains("fmi2Discard"), "{iface}: {stderr}");
            let trace = experiment::results::read_csv(&out_dir.join("results.csv")).unwrap();
            // In ME the ending time event has its row just before it (ticked still false)
            // too, as FMPy records events; the last row is the state the FMU ended in.
            let last = if iface == "me" { 6 } else { 5 };
            assert_eq!(trace.len(), last + 1, "{iface}: rows at 0, 0.05, …, 0.25");
            assert_eq!(trace.time()[last], 0.25);
            let x = trace.column("probe.x").unwrap()[last];
            assert!(
                (x - (-0.25f64).exp()).abs() < 1e-7,
                "{iface}: x(0.25) = {x}"
            );
            let ticked = trace.column("probe.ticked").unwrap();
            assert_eq!(ticked[last], 1.0);
            if iface == "me" {
                assert_eq!((trace.time()[5], ticked[5]), (0.25, 0.0));
            }
            let metrics: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out_dir.join("metrics.json")).unwrap(),
            )
            .unwrap();
            assert!(metrics.get("error").is_none(), "{metrics}");
            assert!(metrics["note"].as_str().unwrap().contains("t = 0.25 s"));
        }
    });
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn ce150_fmus_in_the_master_equal_the_direct_rust_loop() {
    let dist = workspace().join("dist");
    let (plant, controller) = (dist.join("CE150Plant.fmu"), dist.join("DOBController.fmu"));
    for f in [&plant, &controller] {
        assert!(
            f.is_file(),
            "{} is missing: run `cargo xtask fmus`",
            f.display()
        );
    }
    // Two seconds of the paper scenario: lift-off from the stop and the first transients.
    let stop = 2.0;
    let sc = scenario::paper();
    let (direct, _) = direct_loop::direct_loop(&sc, stop, sc.step).unwrap();
    let (master, _) =
        bench::master_loop(&bench::bench_config(&plant, &controller, stop), None).unwrap();
    assert_eq!(master.len(), 2001);
    // Not a trivial comparison: the command changes and the body leaves the lower stop.
    let psi = master.column("plant.psi").unwrap();
    let u1 = master.column("controller.u1").unwrap();
    assert!(psi[2000] > psi[0], "psi {} -> {}", psi[0], psi[2000]);
    assert!(
        u1.iter().any(|&u| (u - u1[0]).abs() > 1e-3),
        "u1 stays at {}",
        u1[0]
    );
    for (column, d) in bench::max_differences(&master, &direct).unwrap() {
        assert!(
            d <= 1e-12,
            "{column} differs by {d} between the FMUs and the crates they are built from \
             (dist/ stale? run `cargo xtask fmus`)"
        );
    }
}

#[test]
fn an_experiment_file_run_draws_its_recorded_variables_one_panel_per_unit_or_instance() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("recorded-figure");
        let fmu = probe_archive(&dir, probe);
        let cfg = dir.join("experiment.toml");
        std::fs::write(
            &cfg,
            format!(
                r#"
stop_time = 1.0
step = 0.01
record = ["u_src", "a.x", "b.x", "b.crossings"]
[fmus.a]
path = "{0}"
[fmus.b]
path = "{0}"
[[connections]]
from = "a.x"
to = "b.u"
[[signals]]
name = "u_src"
to = ["a.u"]
times = [0, 0.5]
values = [0, 3]
"#,
                fmu.display()
            ),
        )
        .unwrap();
        let out_dir = dir.join("out");
        let out = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .args(["simulate", "--config", cfg.to_str().unwrap(), "--out"])
            .arg(&out_dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out_dir.join("recorded.png").is_file());
        let svg = std::fs::read_to_string(out_dir.join("recorded.svg")).unwrap();
        // The probe declares no units: one panel per instance and one for the signals, and
        // every recorded column in a legend.
        for text in [
            "signals (no unit declared)",
            "instance a (no unit declared)",
            "instance b (no unit declared)",
            "value (no unit)",
            "u_src",
            "a.x",
            "b.x",
            "b.crossings",
        ] {
            assert!(
                svg.contains(&format!(">\n{text}\n<")),
                "{text} not in the figure"
            );
        }
    });
}

#[test]
fn string_variables_take_start_values_travel_on_connections_and_are_recorded() {
    with_probe(Build::Full, |probe| {
        for (order, b_row1) in [("gauss-seidel", "probe:left:"), ("jacobi", "probe:")] {
            let dir = scratch(&format!("strings-{order}"));
            let fmu = probe_archive(&dir, probe);
            // tag_out = "label:tag_in" after each step; a's tag_out drives b's tag_in.
            let (out, out_dir) = run_simulate(
                &dir,
                &format!(
                    r#"
stop_time = 0.03
step = 0.01
order = "{order}"
record = ["a.x", "a.tag_out", "b.tag_out"]
[fmus.a]
path = "{0}"
[fmus.b]
path = "{0}"
[start]
"a.label" = "left"
"a.level" = -1.0
[[connections]]
from = "a.tag_out"
to = "b.tag_in"
"#,
                    fmu.display()
                ),
            );
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let csv = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
            let lines: Vec<&str> = csv.lines().collect();
            assert_eq!(
                lines[0], r#""time","a.x","a.tag_out","b.tag_out""#,
                "{order}"
            );
            let texts: Vec<Vec<&str>> = lines[1..]
                .iter()
                .map(|l| l.splitn(3, ',').nth(2).unwrap().split(',').collect())
                .collect();
            assert_eq!(texts[0], [r#""""#, r#""""#], "{order}: nothing stepped yet");
            assert_eq!(
                texts[1],
                [r#""left:""#, &format!("\"{b_row1}\"")[..]],
                "{order}"
            );
            assert_eq!(texts[3], [r#""left:""#, r#""probe:left:""#], "{order}");
        }
        // A String meets only a String, and takes text.
        let dir = scratch("strings-bad");
        let fmu = probe_archive(&dir, probe);
        let (out, _) = run_simulate(
            &dir,
            &format!(
                "stop_time = 0.1\n[fmus.a]\npath = \"{0}\"\n[fmus.b]\npath = \"{0}\"\n\
                 [start]\n\"a.label\" = 3\n[[connections]]\nfrom = \"a.tag_out\"\nto = \"b.u\"\n",
                fmu.display()
            ),
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("'a.label' is a String; 3 is not text"),
            "{err}"
        );
        assert!(
            err.contains(
                "connection a.tag_out -> b.u: 'b.u' is Real; a String connects only to a String"
            ),
            "{err}"
        );
    });
}

#[test]
fn the_direct_loop_starts_on_the_stop_and_follows_the_grid() {
    let (tr, _) = direct_loop::direct_loop(&scenario::paper(), 0.5, 1e-3).unwrap();
    assert_eq!(tr.len(), 501);
    assert_eq!(tr.time()[500], 0.5);
    let psi = tr.column("plant.psi").unwrap();
    assert!((psi[0] + std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    // The command moves the body off the stop towards -20 deg within half a second.
    assert!(tr.column("controller.u1").unwrap()[1] > 0.0);
}

#[test]
fn string_variables_cross_the_isolation_boundary_unchanged() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("strings-isolate");
        let fmu = probe_archive(&dir, probe);
        let cfg = dir.join("experiment.toml");
        std::fs::write(
            &cfg,
            format!(
                "stop_time = 0.05\nstep = 0.01\nrecord = [\"a.x\", \"a.tag_out\", \"b.tag_out\"]\n\
                 [fmus.a]\npath = \"{0}\"\n[fmus.b]\npath = \"{0}\"\n[start]\n\
                 \"a.label\" = \"left \\\"quoted\\\"\"\n[[connections]]\nfrom = \"a.tag_out\"\n\
                 to = \"b.tag_in\"\n",
                fmu.display()
            ),
        )
        .unwrap();
        let run = |isolate: bool| {
            let out_dir = dir.join(if isolate { "isolated" } else { "direct" });
            let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
            cmd.args([
                "simulate",
                "--config",
                cfg.to_str().unwrap(),
                "--no-plot",
                "--out",
            ])
            .arg(&out_dir);
            if isolate {
                cmd.arg("--isolate");
            }
            let out = cmd.output().unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            std::fs::read_to_string(out_dir.join("results.csv")).unwrap()
        };
        let (direct, isolated) = (run(false), run(true));
        assert_eq!(direct, isolated);
        // The label's quotes are doubled in the CSV, as in FMPy's files.
        assert!(direct.contains(r#""probe:left ""quoted"":""#), "{direct}");
    });
}

/// The rows at events are kept with `--output-interval` (FMPy records every event whatever
/// its output interval), come the same from an FMU in a process of its own (`--isolate`), and
/// go with the others to the file `--output-file` names, the rest staying in `--out`.
#[test]
fn me_event_rows_with_an_output_interval_isolated_and_in_the_output_file() {
    with_probe(Build::Full, |probe| {
        let dir = scratch("events-me-options");
        let fmu = probe_archive(&dir, probe);
        let run = |name: &str, extra: &[&str]| {
            let file = dir.join(name).join("r.csv");
            let out = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
                .arg("simulate")
                .arg(&fmu)
                .args(["--interface", "me", "--stop", "1", "--step", "0.01"])
                .args(["--relative-tolerance", "1e-10", "--no-plot"])
                .args(["--output-interval", "0.1", "--out"])
                .arg(dir.join(name).join("out"))
                .arg("--output-file")
                .arg(&file)
                .args(extra)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let out_dir = dir.join(name).join("out");
            assert!(!out_dir.join("results.csv").exists(), "{name}");
            assert!(out_dir.join("metrics.json").is_file(), "{name}");
            assert!(out_dir.join("run.json").is_file(), "{name}");
            std::fs::read_to_string(file).unwrap()
        };
        let plain = run("plain", &[]);
        let isolated = run("isolated", &["--isolate"]);
        assert_eq!(plain, isolated, "the same file under --isolate");
        let trace = experiment::results::read_csv(&dir.join("plain/r.csv")).unwrap();
        let t = trace.time();
        // 0, 0.1, …, 1, and the rows either side of the time event at 0.25 s and of the reset
        // at ln 2.
        let period = 2f64.ln();
        let mut want: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
        want.extend([0.25, 0.25, period, period]);
        want.sort_by(f64::total_cmp);
        assert_eq!(t.len(), want.len(), "{t:?}");
        for (a, b) in t.iter().zip(&want) {
            assert!((a - b).abs() < 1e-9, "{t:?}");
        }
        let x = trace.column("Probe.x").unwrap();
        let k = t.iter().position(|&ti| (ti - period).abs() < 1e-9).unwrap();
        assert!((x[k] - 0.5).abs() < 1e-9 && (x[k + 1] - 1.0).abs() < 1e-12);
    });
}
