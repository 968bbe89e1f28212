//! End-to-end runs of the `hil-runner` binary. Those needing the packed FMUs
//! (`dist/CE150Plant.fmu`, `dist/DOBController.fmu`, built by `cargo xtask fmus`) are
//! `#[ignore]`d; `cargo xtask test` packs the FMUs and runs them.

mod common;

use common::{hil, json, require_fmus, text};

const M_KEYS: [&str; 6] = [
    "iae",
    "ise",
    "max_abs_error",
    "overshoot_pct",
    "settling_time_s",
    "steady_state_error_pct",
];

fn assert_metrics_schema(v: &serde_json::Value) {
    for k in ["scenario", "mode", "stop_time", "step", "wall_time_s"] {
        assert!(v.get(k).is_some(), "metrics lack {k}: {v}");
    }
    for axis in ["psi", "phi"] {
        for k in M_KEYS {
            assert!(v["axes"][axis][k].is_number(), "axes.{axis}.{k} in {v}");
        }
    }
    for m in ["u1", "u2"] {
        assert!(v["motors"][m]["effort"].is_number() && v["motors"][m]["strain"].is_number());
    }
}

#[test]
fn missing_config_is_an_error_naming_the_file() {
    let out = hil(&["simulate", "--config", "/nonexistent/exp.toml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("/nonexistent/exp.toml"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn compare_refuses_to_set_the_mode_it_varies() {
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "compare",
        "--set",
        "controller.mode=2",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("--set controller.mode=2: compare runs every controller mode itself"),
        "{err}"
    );
    assert!(
        !dir.path().join("compare.json").exists(),
        "nothing is written"
    );
}

#[test]
fn missing_fmu_is_an_error_naming_it_once_with_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let out = hil(&[
        "simulate",
        "--plant",
        "/nonexistent/P.fmu",
        "--controller",
        "/nonexistent/C.fmu",
        "--out",
        d,
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert_eq!(
        err.trim(),
        "error: instance 'controller': /nonexistent/C.fmu does not exist (build the project's \
         FMUs with `cargo xtask fmus`, or give one with --controller)"
    );
    // From an experiment file, the hint points at the file.
    let cfg = dir.path().join("exp.toml");
    std::fs::write(&cfg, "stop_time = 1.0\n[fmus.plant]\npath = \"P.fmu\"\n").unwrap();
    let out = hil(&["simulate", "--config", cfg.to_str().unwrap(), "--out", d]);
    let err = text(&out.stderr);
    assert_eq!(err.matches("P.fmu").count(), 1, "{err}");
    assert!(
        err.contains("does not exist (the path of [fmus.plant] in ")
            && err.contains("exp.toml, taken relative to that file)"),
        "{err}"
    );
    let out = hil(&["info", "/nonexistent/P.fmu"]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert_eq!(err.matches("/nonexistent/P.fmu").count(), 1, "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn default_fmus_follow_the_environment_variable() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::command(&["simulate", "--out", dir.path().to_str().unwrap()])
        .env("CE150_FMU_DIR", "/nowhere")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("'controller': /nowhere/DOBController.fmu does not exist"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn default_fmus_are_found_from_any_working_directory() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = common::command(&["simulate", "--stop", "0.1", "--no-plot", "--out", "out"])
        .current_dir(dir.path())
        .env_remove("CE150_FMU_DIR")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(dir.path().join("out/results.csv").is_file());
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn info_lists_variables_and_interfaces() {
    require_fmus();
    let out = hil(&["info", "dist/CE150Plant.fmu"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    for want in ["CoSim      yes", "ModelExch  yes", "psi", "u1", "a_psi"] {
        assert!(s.contains(want), "missing {want} in\n{s}");
    }
    // A start in its display unit says so once, the base unit beside it, never mixed.
    let psi_min = s.lines().find(|l| l.starts_with("psi_min ")).unwrap();
    assert!(psi_min.contains(" -45 deg (rad) "), "{psi_min}");
    assert!(!s.contains("deg rad") && !s.contains("] deg"), "{s}");
    // Every row's columns where the header's are.
    let header = s.lines().find(|l| l.starts_with("variable")).unwrap();
    let at = header.find("causality").unwrap();
    for row in s.lines().skip_while(|l| !l.starts_with("variable")).skip(1) {
        assert_eq!(&row[at - 1..at], " ", "{row}");
        assert!(
            row[at..].starts_with(|c: char| c.is_ascii_uppercase()),
            "{row}"
        );
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn simulate_writes_results_metrics_and_figures() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let out = hil(&["simulate", "--stop", "3", "--out", d, "--json"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("stdout is the metrics JSON");
    assert_metrics_schema(&stdout);
    let m = json(&dir.path().join("metrics.json"));
    assert_metrics_schema(&m);
    assert_eq!(m["mode"], "dob");
    assert_eq!(m["scenario"], "paper");
    assert_eq!(m["stop_time"], 3.0);
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("\"time\","), "{header}");
    for col in [
        "\"psi_ref\"",
        "\"plant.psi\"",
        "\"plant.phi\"",
        "\"controller.u1\"",
        "\"controller.u2\"",
    ] {
        assert!(header.contains(col), "{col} in {header}");
    }
    assert_eq!(csv.lines().count(), 1 + 3001);
    // The plant starts at rest on the lower stop.
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let names: Vec<&str> = header.split(',').collect();
    let psi = names.iter().position(|n| *n == "\"plant.psi\"").unwrap();
    assert!(
        (first[psi] + std::f64::consts::FRAC_PI_4).abs() < 1e-9,
        "psi(0) = {}",
        first[psi]
    );
    for stem in ["elevation", "azimuth", "control", "error"] {
        for ext in ["png", "svg"] {
            assert!(
                dir.path().join(format!("{stem}.{ext}")).is_file(),
                "{stem}.{ext}"
            );
        }
    }
}

/// A column's values at the communication points of step `h` only: without the rows a Model
/// Exchange FMU adds at events (inside a step, or the second row of a point's time).
fn grid_column(dir: &std::path::Path, name: &str, h: f64) -> Vec<f64> {
    let trace = experiment::results::read_csv(&dir.join("results.csv")).unwrap();
    let (t, v) = (trace.time(), trace.column(name).unwrap());
    (0..t.len())
        .filter(|&i| ((t[i] / h).round() * h - t[i]).abs() < 1e-9 * h.max(t[i]))
        .filter(|&i| i == 0 || t[i - 1] != t[i])
        .map(|i| v[i])
        .collect()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn simulate_model_exchange_and_jacobi() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    // The default (plant CS, Gauss–Seidel), the plant through ME, and the Jacobi order.
    let mut psi = Vec::new();
    for (name, extra) in [
        ("default", &[][..]),
        ("me", &["--interface", "me"][..]),
        ("jacobi", &["--order", "jacobi"][..]),
    ] {
        let out_dir = dir.path().join(name);
        let mut args = vec!["simulate", "--stop", "3", "--no-plot", "--out"];
        args.push(out_dir.to_str().unwrap());
        args.extend_from_slice(extra);
        let out = hil(&args);
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
        assert_metrics_schema(&json(&out_dir.join("metrics.json")));
        psi.push(grid_column(&out_dir, "plant.psi", 1e-3));
    }
    let max_diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            .to_degrees()
    };
    // Each option took effect (different trajectories), and each changes little: the ME solver
    // and the CS internal RK4 agree to a hundredth of a degree; Jacobi delays the command by
    // one 1 ms step.
    let me = max_diff(&psi[0], &psi[1]);
    let jacobi = max_diff(&psi[0], &psi[2]);
    assert!(me > 0.0 && me < 0.01, "ME vs CS: {me}°");
    assert!(
        jacobi > 1e-4 && jacobi < 1.0,
        "Jacobi vs Gauss–Seidel: {jacobi}°"
    );
    assert!(psi[0][3000] > psi[0][0] + 0.1, "the body lifted off");
}

/// One column of `DIR/results.csv`.
fn results_column(dir: &std::path::Path, name: &str) -> Vec<f64> {
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let quoted = format!("\"{name}\"");
    let i = header
        .iter()
        .position(|h| *h == quoted)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn compare_writes_all_modes() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "compare",
        "--stop",
        "3",
        "--mismatch",
        "0.3",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let c = json(&dir.path().join("compare.json"));
    for mode in ["dob", "pd", "pid"] {
        assert_metrics_schema(&c[mode]);
        assert_eq!(c[mode]["mode"], mode);
        // Each row is its own run: the per-mode results directory holds the same figures.
        let own = json(&dir.path().join(mode).join("metrics.json"));
        assert_eq!(
            own["axes"]["psi"]["iae"], c[mode]["axes"]["psi"]["iae"],
            "{mode}"
        );
    }
    // The labels are true: the modes behave differently. pd has no gravity compensation and
    // never leaves the stop, so its ψ error stays the first step's 25° for the 3 s.
    let iae = |m: &str| c[m]["axes"]["psi"]["iae"].as_f64().unwrap();
    let on_the_stop = 25f64.to_radians() * 3.0;
    assert!((iae("pd") - on_the_stop).abs() < 1e-9, "pd {}", iae("pd"));
    assert!(iae("dob") < on_the_stop - 1e-3, "dob {}", iae("dob"));
    // and each mode commands the motor its own way
    let effort = |m: &str| c[m]["motors"]["u1"]["effort"].as_f64().unwrap();
    let (d, p, i) = (effort("dob"), effort("pd"), effort("pid"));
    assert!(
        d != p && p != i && d != i,
        "u1 effort: dob {d}, pd {p}, pid {i}"
    );
    for stem in [
        "compare_elevation",
        "compare_azimuth",
        "compare_control",
        "compare_error",
    ] {
        assert!(
            dir.path().join(format!("{stem}.png")).is_file(),
            "{stem}.png"
        );
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn bad_set_names_the_variable() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "simulate",
        "--set",
        "plant.nope=1",
        "--stop",
        "1",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("plant.nope"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn plant_only_config_in_cs_and_me() {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("open_loop.toml");
    // u1 = 0 for a second (the body stays on the lower stop), then 0.62 MU: more than the
    // ≈ 0.605 MU that holds level flight, so the body lifts off and climbs.
    std::fs::write(
        &cfg,
        format!(
            r#"
scenario = "open-loop"
stop_time = 4.0
step = 0.001
record = ["u1_src", "plant.psi"]
[fmus.plant]
path = "{}"
[[signals]]
name = "u1_src"
to = ["plant.u1"]
times = [0, 1]
values = [0.0, 0.62]
"#,
            plant.display()
        ),
    )
    .unwrap();
    let mut end = Vec::new();
    for iface in ["cs", "me"] {
        let out_dir = dir.path().join(iface);
        let out = hil(&[
            "simulate",
            "--config",
            cfg.to_str().unwrap(),
            "--interface",
            iface,
            "--no-plot",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{iface}: {}", text(&out.stderr));
        let csv = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
        assert_eq!(
            csv.lines().next().unwrap(),
            "\"time\",\"u1_src\",\"plant.psi\""
        );
        let rows: Vec<Vec<f64>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        // In ME a row just before and one just after each event (as FMPy records them): the
        // input step at 1 s, on a communication point (one row more: the point's row holds
        // the values before), and the lift-off from the stop, inside a step. psi is
        // continuous: the stop's angle in both rows of each.
        let twice: Vec<&Vec<f64>> = rows
            .windows(2)
            .filter(|w| w[0][0] == w[1][0])
            .map(|w| &w[1])
            .collect();
        if iface == "cs" {
            assert_eq!(rows.len(), 4001);
            assert!(twice.is_empty(), "{iface}: {twice:?}");
        } else {
            assert_eq!(rows.len(), 4001 + 1 + 2, "{iface}");
            assert_eq!(twice.len(), 2, "{iface}: {twice:?}");
            assert_eq!(twice[0][0], 1.0);
            assert!(
                twice[1][0] > 1.0 && twice[1][0] < 4.0,
                "lift-off at {}",
                twice[1][0]
            );
            for r in &twice {
                assert!((r[2] + std::f64::consts::FRAC_PI_4).abs() < 1e-9, "{r:?}");
            }
        }
        let at_1s = &rows[1000];
        assert_eq!(at_1s[0], 1.0);
        assert!(
            (at_1s[2] + std::f64::consts::FRAC_PI_4).abs() < 1e-6,
            "{iface}: on the stop at 1 s, psi = {}",
            at_1s[2]
        );
        let last = rows.last().unwrap()[2];
        assert!(
            last > -std::f64::consts::FRAC_PI_4 + 0.1,
            "{iface}: lifted off, psi(4) = {last}"
        );
        end.push(last);
    }
    assert!((end[0] - end[1]).abs() < 1e-2, "CS and ME agree: {end:?}");
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn settings_of_different_types_sharing_a_value_reference_all_apply_in_any_order() {
    require_fmus();
    // plant.quantize (Boolean) and plant.u1 (Real) both have value reference 0.
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (name, sets) in [
        ("a", ["plant.quantize=true", "plant.u1=0.3"]),
        ("b", ["plant.u1=0.3", "plant.quantize=true"]),
    ] {
        let out_dir = dir.path().join(name);
        let out = hil(&[
            "simulate",
            "--stop",
            "4",
            "--set",
            sets[0],
            "--set",
            sets[1],
            "--no-plot",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
        runs.push(std::fs::read_to_string(out_dir.join("results.csv")).unwrap());
        // Quantized: ψ in whole counts of 0.167° from the lower stop, φ of 0.176° from 0.
        let psi = results_column(&out_dir, "plant.psi");
        let phi = results_column(&out_dir, "plant.phi");
        assert!(psi[4000] > psi[0] + 0.1, "{name}: the body lifted off");
        for (values, zero, per_count) in [(psi, -45.0, 0.167), (phi, 0.0, 0.176)] {
            for v in values {
                let counts = (v.to_degrees() - zero) / per_count;
                assert!(
                    (counts - counts.round()).abs() < 1e-6,
                    "{name}: {v} rad is not a whole count"
                );
            }
        }
    }
    assert_eq!(
        runs[0], runs[1],
        "the order of the --set options does not matter"
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_stop_time_on_a_reference_change_leaves_the_new_step_out_of_the_figures() {
    require_fmus();
    // The paper scenario's references change at 15 s: --stop 15 leaves the new step one sample.
    let dir = tempfile::tempdir().unwrap();
    let mut figures = Vec::new();
    for stop in ["15", "14.999"] {
        let out_dir = dir.path().join(stop);
        let out = hil(&[
            "simulate",
            "--stop",
            stop,
            "--no-plot",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let m = json(&out_dir.join("metrics.json"));
        let psi = &m["axes"]["psi"];
        let segments = psi["segments"].as_array().unwrap();
        if stop == "15" {
            assert_eq!(segments.len(), 2, "{psi}");
            assert_eq!(segments[1]["too_short"], true, "{psi}");
            assert!(segments[1]["steady_state_error_pct"].as_f64().unwrap() > 90.0);
            assert!(
                text(&out.stdout).contains(
                    "psi: the segment from 15 s to 15 s is too short to settle; not counted"
                ),
                "{}",
                text(&out.stdout)
            );
        } else {
            assert_eq!(segments.len(), 1, "{psi}");
        }
        figures.push(
            ["max_abs_error", "steady_state_error_pct", "overshoot_pct"]
                .map(|k| psi[k].as_f64().unwrap()),
        );
    }
    // The figures are those of the run without the cut step: max |e| is the first step's
    // 25°, not the second's 30°, and the steady-state error is the settled one (its window
    // ends one sample later with the stop at 15 s).
    let [a, b] = [figures[0], figures[1]];
    assert_eq!((a[0], a[2]), (b[0], b[2]), "{figures:?}");
    assert!((a[1] - b[1]).abs() < 0.01 * b[1].max(0.01), "{figures:?}");
    assert!((a[0].to_degrees() - 25.0).abs() < 1e-9, "{figures:?}");
    assert!(a[1] < 1.5, "{figures:?}");
}

/// Worst steady-state error over the segments of one axis of a metrics object, in %.
fn worst_steady_state(m: &serde_json::Value, axis: &str) -> f64 {
    m["axes"][axis]["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["steady_state_error_pct"].as_f64().unwrap())
        .fold(0.0, f64::max)
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn paper_scenario_settles_every_segment_within_the_papers_figure() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "simulate",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let m = json(&dir.path().join("metrics.json"));
    assert_eq!(m["stop_time"], 60.0);
    for axis in ["psi", "phi"] {
        assert_eq!(
            m["axes"][axis]["segments"].as_array().unwrap().len(),
            4,
            "{axis}"
        );
        // the paper's experiments report about 1.5 % steady-state error
        let worst = worst_steady_state(&m, axis);
        assert!(worst <= 1.5, "{axis}: worst segment {worst} %");
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn with_plant_mismatch_the_observer_beats_both_baselines() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "compare",
        "--mismatch",
        "0.3",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let c = json(&dir.path().join("compare.json"));
    for axis in ["psi", "phi"] {
        let iae = |mode: &str| c[mode]["axes"][axis]["iae"].as_f64().unwrap();
        assert!(
            iae("dob") < iae("pd") && iae("dob") < iae("pid"),
            "{axis}: {c}"
        );
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn paper_preset_runs_the_papers_own_gains() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "simulate",
        "--preset",
        "paper",
        "--stop",
        "5",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let rows = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    assert_eq!(
        rows.lines().count(),
        5001 + 1,
        "header + t = 0 … 5 s at 1 ms"
    );
    // the paper's azimuth gains are unstable with the side-motor lag: the azimuth never settles
    let m = json(&dir.path().join("metrics.json"));
    assert!(worst_steady_state(&m, "phi") > 20.0, "{m}");
}

#[test]
fn help_texts_are_plain_text() {
    for command in [
        "", "simulate", "compare", "info", "hil", "bench", "sweep", "identify",
    ] {
        let args: Vec<&str> = [command, "--help"]
            .into_iter()
            .filter(|a| !a.is_empty())
            .collect();
        let out = hil(&args);
        assert!(out.status.success(), "{command}: {}", text(&out.stderr));
        let help = text(&out.stdout);
        assert!(help.contains("Usage: hil-runner"), "{command}: {help}");
        // No rustdoc escapes, Markdown code marks or Rust paths leak into the terminal.
        for bad in ["\\", "`", "::"] {
            assert!(
                !help.contains(bad),
                "{command} --help shows {bad:?}:\n{help}"
            );
        }
    }
}

fn names_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_rerun_leaves_no_file_of_the_earlier_run_and_a_refused_one_changes_nothing() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    let d = p.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["simulate", "--out", d];
        args.extend_from_slice(extra);
        hil(&args)
    };
    let out = run(&["--stop", "1"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(p.join("disturbance.svg").is_file() && p.join("elevation.png").is_file());
    // The user's own files, and another command's, are not this command's to remove.
    std::fs::write(p.join("notes.txt"), "mine").unwrap();
    std::fs::write(p.join("compare.json"), "{}").unwrap();

    // A refused run removes and writes nothing.
    let before: Vec<(String, Vec<u8>)> = names_in(p)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(p.join(&n)).unwrap()))
        .collect();
    let out = run(&["--stop", "0.5", "--no-plot", "--set", "plant.nope=1"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    let after: Vec<(String, Vec<u8>)> = names_in(p)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(p.join(&n)).unwrap()))
        .collect();
    assert!(before == after, "a refused run changed {d}");

    // Without figures, the 1 s run's figures go: none stays beside the 0.5 s results.
    let out = run(&["--stop", "0.5", "--no-plot"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(
        names_in(p),
        [
            "compare.json",
            "metrics.json",
            "notes.txt",
            "results.csv",
            "run.json"
        ]
    );
    let csv = std::fs::read_to_string(p.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 501);
    assert_eq!(json(&p.join("metrics.json"))["stop_time"], 0.5);
    assert_eq!(json(&p.join("run.json"))["stop_time"], 0.5);
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_comparison_without_figures_removes_the_earlier_comparisons_figures() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    for f in [
        "compare_elevation.png",
        "compare_error.svg",
        "elevation.png",
    ] {
        std::fs::write(p.join(f), "an earlier run's").unwrap();
    }
    let out = hil(&[
        "compare",
        "--stop",
        "0.2",
        "--no-plot",
        "--out",
        p.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // A top-level run figure belongs to `simulate`, not to `compare`: it stays.
    assert_eq!(
        names_in(p),
        ["compare.json", "dob", "elevation.png", "pd", "pid"]
    );
    assert_eq!(json(&p.join("compare.json"))["pd"]["stop_time"], 0.2);
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn start_values_in_display_units_and_ranges_from_the_model_description() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let csv_of = |set: &str| {
        let out_dir = dir.path().join(set.replace(['=', ' ', '.'], "_"));
        let out = hil(&[
            "simulate",
            "--stop",
            "0.5",
            "--no-plot",
            "--set",
            set,
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{set}: {}", text(&out.stderr));
        std::fs::read_to_string(out_dir.join("results.csv")).unwrap()
    };
    // The plant's XML gives rad the display unit deg (factor 180/π).
    let rad = -30f64.to_radians();
    let in_deg = csv_of("plant.psi0=-30deg");
    assert_eq!(in_deg, csv_of("plant.psi0=-30 deg"));
    assert_eq!(in_deg, csv_of(&format!("plant.psi0={rad:?}")));
    let header: Vec<&str> = in_deg.lines().next().unwrap().split(',').collect();
    let psi = header.iter().position(|n| *n == "\"plant.psi\"").unwrap();
    let first: f64 = in_deg
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(psi)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(first, rad);

    // controller.mode is an Enumeration (dob = 1, pd = 2, pid = 3): an item's name selects
    // it as its value does, and what is neither is refused before the run, naming the items.
    let by_name = dir.path().join("by-name");
    let by_value = dir.path().join("by-value");
    for (out_dir, mode) in [
        (&by_name, "controller.mode=pd"),
        (&by_value, "controller.mode=2"),
    ] {
        let out = hil(&[
            "simulate",
            "--stop",
            "1",
            "--set",
            mode,
            "--no-plot",
            "--out",
            d_str(out_dir),
        ]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        assert_eq!(json(&out_dir.join("metrics.json"))["mode"], "pd");
    }
    assert_eq!(
        std::fs::read(by_name.join("results.csv")).unwrap(),
        std::fs::read(by_value.join("results.csv")).unwrap()
    );
    for (bad, want) in [
        (
            "controller.mode=4",
            "4 is none of its items' values: dob = 1, pd = 2, pid = 3",
        ),
        (
            "controller.mode=lqr",
            "'lqr' is none of dob = 1, pd = 2, pid = 3",
        ),
    ] {
        let out_dir = dir.path().join("refused");
        let out = hil(&[
            "simulate",
            "--stop",
            "0.5",
            "--set",
            bad,
            "--out",
            d_str(&out_dir),
        ]);
        assert_eq!(out.status.code(), Some(1));
        let err = text(&out.stderr);
        assert!(
            err.contains(&format!("'controller.mode' is an Enumeration; {want}")),
            "{err}"
        );
        assert!(!out_dir.exists(), "nothing written for a refused run");
    }
    let out = hil(&[
        "simulate",
        "--set",
        "plant.psi0=-30degs",
        "--out",
        d_str(&dir.path().join("refused")),
    ]);
    assert!(
        text(&out.stderr).contains("nor a number followed by rad or deg"),
        "{}",
        text(&out.stderr)
    );
}

fn d_str(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn an_input_file_replaces_a_signal_by_name_and_refuses_a_second_driver() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("refs.csv");
    // psi_ref by name, in the signal's degrees: a ramp from -20° to 0° over 2 s
    // (controller.psi_ref is continuous).
    let (a, b) = ((-20f64).to_radians(), 0.0);
    std::fs::write(&csv, "time,psi_ref\n0,-20\n2,0\n").unwrap();
    let out_dir = dir.path().join("out");
    let args = |extra: &[&str]| {
        let mut v = vec![
            "simulate",
            "--stop",
            "3",
            "--no-plot",
            "--out",
            out_dir.to_str().unwrap(),
            "--input",
        ];
        v.extend_from_slice(extra);
        v.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| hil(&args(extra).iter().map(String::as_str).collect::<Vec<_>>());
    let out = run(&[csv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let t = results_column(&out_dir, "time");
    let r = results_column(&out_dir, "psi_ref");
    for (ti, ri) in t.iter().zip(&r) {
        let want = a + (b - a) * (ti / 2.0).min(1.0);
        assert!(
            (ri - want).abs() < 1e-12,
            "psi_ref({ti}) = {ri}, want {want}"
        );
    }
    // The metrics follow the file's reference: the ramp is one segment, then the hold.
    let m = json(&out_dir.join("metrics.json"));
    let psi = &m["axes"]["psi"];
    assert_eq!(psi["reference_piecewise_constant"], false, "{psi}");
    let segments = psi["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 2, "{psi}");
    assert_eq!(
        (&segments[0]["ramp"], segments[0]["start_s"].as_f64()),
        (&true.into(), Some(0.0))
    );

    // A column on an input a signal drives, one on a connected input, one naming nothing.
    for (header, want) in [
        (
            "controller.psi_ref",
            "drives 'controller.psi_ref', which signal 'psi_ref' drives already; name the \
             column 'psi_ref'",
        ),
        (
            "plant.u1",
            "drives 'plant.u1', which the connection from 'controller.u1' drives already",
        ),
        (
            "psi_reff",
            "column 'psi_reff' names neither a signal of the experiment (psi_ref, phi_ref, \
             d_psi, d_phi) nor instance.variable (instances: controller, plant)",
        ),
    ] {
        std::fs::write(&csv, format!("time,{header}\n0,0\n")).unwrap();
        let out = run(&[csv.to_str().unwrap()]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(csv.to_str().unwrap()) && err.contains(want),
            "{err}"
        );
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn record_selects_the_columns_and_output_interval_the_rows_of_results_csv_only() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let (full, thin) = (dir.path().join("full"), dir.path().join("thin"));
    let base = ["simulate", "--stop", "1.2", "--no-plot", "--out"];
    let out = hil(&[&base[..], &[full.to_str().unwrap()]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let out = hil(&[
        &base[..],
        &[
            thin.to_str().unwrap(),
            "--record",
            "controller.u?,plant.phi,psi_ref",
            "--output-interval",
            "0.05",
        ],
    ]
    .concat());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(thin.join("results.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        r#""time","controller.u1","controller.u2","plant.phi","psi_ref""#
    );
    // Rows at 0, 0.05, …, 1.2: each the full run's row of that time.
    let t = results_column(&thin, "time");
    assert_eq!(t.len(), 25);
    let full_t = results_column(&full, "time");
    for name in ["controller.u1", "controller.u2", "plant.phi", "psi_ref"] {
        let (a, b) = (results_column(&thin, name), results_column(&full, name));
        for (k, tk) in t.iter().enumerate() {
            assert!((tk - 0.05 * k as f64).abs() < 1e-12, "row {k} at {tk}");
            let i = full_t.iter().position(|x| x == tk).expect("a full-run row");
            assert_eq!(a[k], b[i], "{name} at {tk}");
        }
    }
    // The metrics still come from every step, so they are the full run's.
    let (m_full, m_thin) = (
        json(&full.join("metrics.json")),
        json(&thin.join("metrics.json")),
    );
    assert_eq!(m_full["axes"], m_thin["axes"]);
    assert_eq!(m_full["motors"], m_thin["motors"]);

    for (args, want) in [
        (
            vec!["--record", "plant.nothing*"],
            "record pattern 'plant.nothing*' matches no signal or variable",
        ),
        (
            vec!["--output-interval", "0.0015"],
            "the output interval 0.0015 s is not a whole number of communication steps of 0.001 s",
        ),
    ] {
        let out = hil(&[&base[..], &[thin.to_str().unwrap()], &args[..]].concat());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains(want), "{err}");
    }
}

/// The `guid` attribute of a model description in the repository's `modelDescription/`.
fn guid_in_xml(model: &str) -> String {
    let xml = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../modelDescription")
            .join(format!("{model}.xml")),
    )
    .unwrap();
    let at = xml.find("guid=\"").unwrap() + 6;
    xml[at..at + xml[at..].find('"').unwrap()].to_string()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn run_json_and_metrics_name_the_tool_the_fmus_and_every_setting() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = hil(&[
        "simulate",
        "--stop",
        "0.5",
        "--set",
        "plant.psi0=-30deg",
        "--set",
        "controller.mode=2",
        "--mismatch",
        "0.1",
        "--interface",
        "me",
        "--order",
        "jacobi",
        "--no-plot",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let run = json(&out_dir.join("run.json"));
    let metrics = json(&out_dir.join("metrics.json"));
    assert_eq!(metrics["provenance"]["units"], run["units"]);
    assert_eq!(
        run["tool"],
        format!("hil-runner {}", env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(
        run["sets"],
        serde_json::json!(["plant.psi0=-30deg", "controller.mode=2"])
    );
    assert_eq!(run["mismatch"], 0.1);
    assert_eq!(run["order"], "jacobi");
    assert_eq!(run["units"]["plant"]["interface"], "me");
    assert_eq!(run["units"]["controller"]["interface"], "cs");
    for (instance, model) in [("plant", "CE150Plant"), ("controller", "DOBController")] {
        assert_eq!(run["units"][instance]["guid"], guid_in_xml(model));
        let path = run["units"][instance]["path"].as_str().unwrap();
        assert!(path.ends_with(&format!("dist/{model}.fmu")), "{path}");
    }
    // The start values applied: the given text, and the mismatch's scaled parameters.
    assert_eq!(run["start_values"]["plant.psi0"], "-30deg");
    assert_eq!(run["start_values"]["controller.mode"], "2");
    // --mismatch 0.1: 1.1 × the start the plant's XML gives a_psi.
    let xml = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/CE150Plant.xml"),
    )
    .unwrap();
    let at = xml.find("name=\"a_psi\"").unwrap();
    let start = &xml[at + xml[at..].find("start=\"").unwrap() + 7..];
    let nominal: f64 = start[..start.find('"').unwrap()].parse().unwrap();
    let a_psi: f64 = run["start_values"]["plant.a_psi"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (a_psi - 1.1 * nominal).abs() < 1e-15 * nominal,
        "{a_psi} vs 1.1 × {nominal}"
    );
    // The rows of results.csv: 501 communication points, and the ME plant's rows at events.
    let lines = std::fs::read_to_string(out_dir.join("results.csv"))
        .unwrap()
        .lines()
        .count() as u64;
    assert_eq!(
        (run["stop_time"].as_f64(), run["rows"].as_u64()),
        (Some(0.5), Some(lines - 1))
    );
    assert!(
        lines - 1 > 501,
        "{lines} lines: the plant's events have rows"
    );
    assert!(run.get("error").is_none());
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn the_paper_loop_exported_as_ssp_runs_back_identically() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("paper.ssp");
    let base = [
        "--stop",
        "16",
        "--mismatch",
        "0.2",
        "--set",
        "plant.psi0=-40deg",
    ];
    let out = hil(&[&["export-ssp"][..], &base[..], &[ssp.to_str().unwrap()]].concat());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let run = |extra: &[&str], out_dir: &std::path::Path| {
        let o = hil(&[
            &["simulate", "--no-plot", "--out", out_dir.to_str().unwrap()][..],
            extra,
        ]
        .concat());
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    };
    run(&base, &a);
    run(&["--ssp", ssp.to_str().unwrap()], &b);
    // Through the reference change at 15 s, with the mismatch and the display-unit start
    // carried as parameters: every shared column bit for bit.
    for name in [
        "time",
        "psi_ref",
        "plant.psi",
        "plant.phi",
        "controller.u1",
        "controller.u2",
    ] {
        assert_eq!(results_column(&a, name), results_column(&b, name), "{name}");
    }
    let psi = results_column(&b, "plant.psi");
    assert!(
        (psi[0] - (-40f64).to_radians()).abs() < 1e-15,
        "psi0 = {}",
        psi[0]
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn the_shipped_paper_experiment_file_is_the_built_in_run() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/paper.toml");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for (extra, out_dir) in [(vec![], &a), (vec!["--config", file.to_str().unwrap()], &b)] {
        let o = hil(&[
            &[
                "simulate",
                "--stop",
                "2",
                "--no-plot",
                "--out",
                out_dir.to_str().unwrap(),
            ][..],
            &extra[..],
        ]
        .concat());
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    }
    assert_eq!(
        std::fs::read_to_string(a.join("results.csv")).unwrap(),
        std::fs::read_to_string(b.join("results.csv")).unwrap()
    );
    assert_eq!(
        json(&a.join("metrics.json"))["axes"],
        json(&b.join("metrics.json"))["axes"]
    );
}

/// An input file of 10^5 columns is matched to the experiment column by column in constant
/// time each (it took minutes when every column was compared with every signal and input
/// before it): the column that cannot be taken, after all of them, is named as for a short
/// file. The experiment is the built-in loop, refused before any FMU is loaded.
#[test]
fn a_wide_input_file_is_read_and_refused_at_its_last_column() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("wide.csv");
    let n = 100_000;
    for (last, want) in [
        (
            "controller.psi_ref",
            "column 'controller.psi_ref' drives 'controller.psi_ref', which signal 'psi_ref' \
             drives already",
        ),
        (
            "plant.u1",
            "column 'plant.u1' drives 'plant.u1', which the connection from 'controller.u1' \
             drives already",
        ),
        // Driven by the first of the file's own columns.
        ("plant.c0", "line 1: two columns are named 'plant.c0'"),
    ] {
        let mut header = String::from("time");
        for i in 0..n {
            header.push_str(&format!(",plant.c{i}"));
        }
        let row = format!("{}\n", vec!["0"; n + 2].join(","));
        std::fs::write(&csv, format!("{header},{last}\n{row}{row}")).unwrap();
        let out = hil(&[
            "simulate",
            "--input",
            csv.to_str().unwrap(),
            "--out",
            dir.path().join("out").to_str().unwrap(),
        ]);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{}", &err[..err.len().min(500)]);
        let want = format!("input file {}: {want}", csv.display());
        assert!(err.contains(&want), "{}", &err[..err.len().min(500)]);
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn values_outside_the_controllers_declared_ranges_are_refused_before_the_run() {
    // A gain that destabilises the error dynamics, observer coefficients that overflow the
    // discretisation to NaN or to a finite, absurd estimate (a run once reported success on
    // it): each refused before anything runs, naming the event or option and the range.
    let [plant, controller] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let paper = std::fs::read_to_string(common::workspace().join("examples/paper.toml"))
        .unwrap()
        .replace("../dist/CE150Plant.fmu", plant.to_str().unwrap())
        .replace("../dist/DOBController.fmu", controller.to_str().unwrap());
    for (k, (name, value, range)) in [
        ("k_psi", "-5.0", "[0.1, 100] 1/s"),
        ("l1_psi", "1e300", "[0.01, 10000] 1/s2"),
        ("l1_psi", "1e308", "[0.01, 10000] 1/s2"),
    ]
    .into_iter()
    .enumerate()
    {
        let cfg = dir.path().join(format!("paper{k}.toml"));
        std::fs::write(
            &cfg,
            format!("{paper}\n[[events]]\nat = 2.0\nset = {{ \"controller.{name}\" = {value} }}\n"),
        )
        .unwrap();
        let out_dir = dir.path().join(format!("out{k}"));
        let args = ["--no-plot", "--out", out_dir.to_str().unwrap()];
        let out = hil(&[&["simulate", "--config", cfg.to_str().unwrap()][..], &args].concat());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("the event at 2 s: 'controller.{name}' = "))
                && err.contains(&format!("is outside its range {range}")),
            "{err}"
        );
        assert!(!out_dir.join("results.csv").exists(), "nothing ran");
        // The same value as a start value.
        let set = format!("controller.{name}={value}");
        let out = hil(&[&["simulate", "--stop", "0.1", "--set", &set][..], &args].concat());
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("is outside its range {range}")),
            "{err}"
        );
    }
}

/// A negative number is an option's value, as a user types it (`--stop -1`, `--mismatch
/// -0.3`), not an unknown option: refused by the option's own rule, or taken.
#[test]
fn negative_numbers_are_option_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (option, value) in [
        ("--stop", "-1"),
        ("--step", "-0.001"),
        ("--output-interval", "-2"),
    ] {
        let o = hil(&["simulate", option, value, "--out", out.to_str().unwrap()]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("{option} {value}: must be a positive number")),
            "{err}"
        );
    }
    let o = hil(&[
        "simulate",
        "--mismatch",
        "-1.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert!(
        err.contains("--mismatch -1.5: the fraction must be finite and greater than -1"),
        "{err}"
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_negative_mismatch_runs_as_the_plant_scaled_down() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let o = hil(&[
        "simulate",
        "--stop",
        "0.2",
        "--mismatch",
        "-0.3",
        "--no-plot",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let run = json(&out_dir.join("run.json"));
    assert_eq!(run["mismatch"], -0.3);
    // The plant's inertia applied at 0.7 of its model-description start (0.005435 kg m2).
    let a_psi: f64 = run["start_values"]["plant.a_psi"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!((a_psi - 0.7 * 0.005435).abs() < 1e-15, "{a_psi}");
}

/// `bench` checks the FMPy interpreter before it measures anything (a missing one costs no
/// measurement), and its help states each default once, without a machine's path.
#[test]
fn bench_checks_its_python_first_and_says_its_defaults_once() {
    let o = hil(&["bench", "--python", "/nonexistent/python", "--runs", "1"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("/nonexistent/python cannot import fmpy") && !err.contains("run 1/1"),
        "{err}"
    );
    let help = text(&hil(&["bench", "--help"]).stdout);
    let plant = help.lines().find(|l| l.contains("--plant")).unwrap();
    assert_eq!(plant.matches("default").count(), 1, "{plant}");
    assert!(!plant.contains(".fmu]"), "{plant}");
}
