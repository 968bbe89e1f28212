//! End-to-end runs of the `hil-runner` binary. Those needing the packed FMUs
//! (`dist/CE150Plant.fmu`, `dist/DOBController.fmu`, built by `cargo xtask fmus`) are
//! skipped with a note when the files are missing.

mod common;

use common::{fmus_present, hil, json, text, workspace};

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
fn missing_fmu_is_an_error_naming_it() {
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
    assert!(
        err.contains("/nonexistent/P.fmu") || err.contains("/nonexistent/C.fmu"),
        "{err}"
    );
    let out = hil(&["info", "/nonexistent/P.fmu"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("/nonexistent/P.fmu"));
}

#[test]
fn info_lists_variables_and_interfaces() {
    if !fmus_present() {
        return;
    }
    let out = hil(&["info", "dist/CE150Plant.fmu"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    for want in ["CoSim      yes", "ModelExch  yes", "psi", "u1", "a_psi"] {
        assert!(s.contains(want), "missing {want} in\n{s}");
    }
}

#[test]
fn simulate_writes_results_metrics_and_figures() {
    if !fmus_present() {
        return;
    }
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

#[test]
fn simulate_model_exchange_and_jacobi() {
    if !fmus_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "simulate",
        "--interface",
        "me",
        "--order",
        "jacobi",
        "--stop",
        "1",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_metrics_schema(&json(&dir.path().join("metrics.json")));
}

#[test]
fn compare_writes_all_modes() {
    if !fmus_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = hil(&[
        "compare",
        "--stop",
        "2",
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
    }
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
fn bad_set_names_the_variable() {
    if !fmus_present() {
        return;
    }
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
fn plant_only_config_in_cs_and_me() {
    let plant = workspace().join("dist/CE150Plant.fmu");
    if !plant.is_file() {
        eprintln!("note: dist/CE150Plant.fmu missing (run `cargo xtask fmus`); skipping");
        return;
    }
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
        assert_eq!(rows.len(), 4001);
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
fn paper_scenario_settles_every_segment_within_the_papers_figure() {
    if !fmus_present() {
        return;
    }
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
fn with_plant_mismatch_the_observer_beats_both_baselines() {
    if !fmus_present() {
        return;
    }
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
fn paper_preset_runs_the_papers_own_gains() {
    if !fmus_present() {
        return;
    }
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
