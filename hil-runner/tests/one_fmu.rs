//! An FMU run alone, as `fmpy simulate X.fmu` runs it: `simulate X.fmu`, its default
//! experiment, every output recorded, its variables named alone, and "did you mean" for a
//! name that is not there.

mod common;
use common::{hil, json, require_fmus, text, workspace};

/// The names of the variables of `causality` in a model description (read here with plain
/// string search, independently of the importer).
fn variables_of(xml: &str, causality: &str) -> Vec<String> {
    xml.split("<ScalarVariable")
        .skip(1)
        .filter(|v| v.contains(&format!("causality=\"{causality}\"")))
        .map(|v| {
            let at = v.find("name=\"").unwrap() + 6;
            v[at..at + v[at..].find('"').unwrap()].to_string()
        })
        .collect()
}

fn header(csv: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).unwrap();
    let line = text.lines().next().unwrap().to_string();
    line.split(',')
        .map(|h| h.trim_matches('"').to_string())
        .collect()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn one_fmu_runs_alone_with_its_default_experiment_and_every_output() {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = hil(&[
        "simulate",
        plant.to_str().unwrap(),
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let xml = std::fs::read_to_string(workspace().join("modelDescription/CE150Plant.xml")).unwrap();
    let mut want = vec!["time".to_string()];
    want.extend(
        variables_of(&xml, "output")
            .into_iter()
            .map(|v| format!("CE150Plant.{v}")),
    );
    assert_eq!(header(&out.join("results.csv")), want);
    // The model description's default experiment: 0 to 30 s at 1 ms.
    let run = json(&out.join("run.json"));
    assert_eq!(
        (
            run["start_time"].as_f64(),
            run["stop_time"].as_f64(),
            run["step"].as_f64()
        ),
        (Some(0.0), Some(30.0), Some(0.001))
    );
    assert_eq!(run["rows"], 30_001);
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn with_one_fmu_variables_are_named_alone() {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let path = plant.to_str().unwrap();
    let o = hil(&[
        "simulate",
        path,
        "--stop",
        "0.01",
        "--set",
        "psi0=-30deg",
        "--record",
        "psi*,omega1",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        header(&out.join("results.csv")),
        [
            "time",
            "CE150Plant.psi",
            "CE150Plant.psi_dot",
            "CE150Plant.psi_min",
            "CE150Plant.psi_max",
            "CE150Plant.psi0",
            "CE150Plant.omega1"
        ]
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (first[1] - (-30f64).to_radians()).abs() < 1e-12,
        "psi starts at psi0: {first:?}"
    );

    // A slip of the name: the closest variables are offered.
    let o = hil(&[
        "simulate",
        path,
        "--stop",
        "0.01",
        "--record",
        "omeg",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("has no variable 'omeg'; did you mean 'omega1'"),
        "{err}"
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn with_two_fmus_a_bare_name_is_refused_naming_who_has_it() {
    let [plant, controller] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = hil(&[
        "simulate",
        plant.to_str().unwrap(),
        controller.to_str().unwrap(),
        "--stop",
        "0.01",
        "--record",
        "u1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot record 'u1': no source of that name: did you mean CE150Plant.u1, DOBController.u1?"),
        "{err}"
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn start_time_and_relative_tolerance_as_fmpy_takes_them() {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let path = plant.to_str().unwrap();
    let o = hil(&[
        "simulate",
        path,
        "--interface",
        "me",
        "--start-time",
        "5",
        "--stop",
        "6",
        "--relative-tolerance",
        "1e-9",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    // --interface applies to the one FMU.
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        json(&out.join("run.json"))["units"]["CE150Plant"]["interface"],
        "me"
    );
    let o = hil(&[
        "simulate",
        path,
        "--start-time",
        "5",
        "--stop",
        "6",
        "--relative-tolerance",
        "1e-9",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let run = json(&out.join("run.json"));
    assert_eq!(run["start_time"], 5.0);
    assert_eq!(run["tolerance"], 1e-9);
    assert_eq!(
        run["rows"], 1001,
        "5 s to 6 s at the default experiment's 1 ms"
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(
        csv.lines().nth(1).unwrap().starts_with("5.0,"),
        "{}",
        csv.lines().nth(1).unwrap()
    );
    for bad in ["0", "2", "-0.5"] {
        let o = hil(&[
            "simulate",
            path,
            "--relative-tolerance",
            bad,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            text(&o.stderr).contains(&format!(
                "--relative-tolerance {bad}: must be a number between 0 and 1"
            )),
            "{}",
            text(&o.stderr)
        );
    }
}

/// The stop time of an experiment file of the two FMUs declared in `order` (instance names
/// chosen so that alphabetical order is the other one), run without a stop time of its own.
fn stop_of_declared(order: [(&str, &std::path::Path); 2]) -> (f64, String) {
    let dir = tempfile::tempdir().unwrap();
    let mut toml = String::new();
    for (name, path) in order {
        toml.push_str(&format!(
            "[fmus.{name}]\npath = {:?}\n",
            path.display().to_string()
        ));
    }
    let cfg = dir.path().join("two.toml");
    std::fs::write(&cfg, toml).unwrap();
    let out = dir.path().join("out");
    let o = hil(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--step",
        "0.5",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let m = json(&out.join("metrics.json"));
    (m["stop_time"].as_f64().unwrap(), text(&o.stderr))
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_system_takes_the_default_experiment_of_its_first_declared_instance_and_says_so_once() {
    // The plant's default experiment stops at 30 s, the controller's at 60 s (read from
    // their model descriptions here, not assumed).
    let [plant, controller] = require_fmus();
    let stop = |model: &str| {
        let xml =
            std::fs::read_to_string(workspace().join(format!("modelDescription/{model}.xml")))
                .unwrap();
        let at = xml.find("<DefaultExperiment").unwrap();
        let attr = &xml[at..][xml[at..].find("stopTime=\"").unwrap() + 10..];
        attr[..attr.find('"').unwrap()].parse::<f64>().unwrap()
    };
    let (p, c) = (stop("CE150Plant"), stop("DOBController"));
    assert_ne!(p, c);
    // "zz" declared first is not the first by name.
    let (got, err) = stop_of_declared([("zz", &plant), ("aa", &controller)]);
    assert_eq!(got, p, "{err}");
    assert_eq!(
        err.matches("default experiments differ").count(),
        1,
        "{err}"
    );
    let (got, _) = stop_of_declared([("zz", &controller), ("aa", &plant)]);
    assert_eq!(got, c);
}
