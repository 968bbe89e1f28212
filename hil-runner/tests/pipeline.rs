//! The pipeline of `simulate` on fake CE 150 units with hand-derived results: loading,
//! start values, mode labels, timing checks, results.csv, metrics.json and the figures.

use anyhow::Result;
use cosim::system::StartValue;
use cosim::testing::{fake_controller, fake_plant};
use cosim_unit::CoSimUnit;
use experiment::ce150;
use experiment::config::{Config, FmuEntry, InterfaceKind};
use experiment::run::start_values;
use experiment::{RunOptions, UnitLoader};
use metrics::{RunOutcome, run as scored};
use std::path::Path;

/// Builds the fake CE 150 units; remembers the mode each controller was started with.
struct FakeLoader {
    fail_plant_at: Option<f64>,
}

impl UnitLoader for FakeLoader {
    fn load(&mut self, instance: &str, entry: &FmuEntry) -> Result<Box<dyn CoSimUnit>> {
        assert_eq!(entry.interface, InterfaceKind::Cs);
        match entry.path.to_str() {
            Some("plant.fmu") => {
                let mut p = fake_plant(instance);
                if let Some(tf) = self.fail_plant_at {
                    p.step = Box::new(move |v, t, h| {
                        if t >= tf {
                            return Err("end stop model failed".into());
                        }
                        v[0] += h * v[2];
                        v[1] += h * v[3];
                        Ok(())
                    });
                }
                Ok(Box::new(p))
            }
            Some("controller.fmu") => Ok(Box::new(fake_controller(instance))),
            other => anyhow::bail!("no such test FMU {other:?}"),
        }
    }
}

fn config() -> Config {
    let mut c = ce150::paper_config(
        Path::new("plant.fmu"),
        Path::new("controller.fmu"),
        InterfaceKind::Cs,
    );
    c.stop_time = Some(4.0);
    c.step = Some(1e-3);
    // Steps at 0 and 2 s only.
    for s in &mut c.signals {
        if s.name.ends_with("_ref") {
            s.times = vec![0.0, 2.0];
            s.unit = None; // the values below are in rad
            s.values = if s.name == "psi_ref" {
                vec![-0.5, 0.0]
            } else {
                vec![0.4, -0.2]
            };
        }
    }
    c
}

#[test]
fn built_in_pipeline_writes_csv_metrics_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out_dir: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    let out = run(
        &config(),
        &mut FakeLoader {
            fail_plant_at: None,
        },
        &opts,
    )
    .unwrap();
    let m = &out.metrics;
    assert_eq!(
        (m.scenario.as_str(), m.mode.as_str()),
        ("paper", "dob"),
        "mode from the controller's start value 1"
    );
    assert!(m.error.is_none());
    assert_eq!((m.stop_time, m.step), (4.0, 1e-3));

    // Closed loop ẏ = k (r − y), k = 2 (continuous limit of the 1 ms sample-and-hold
    // loop): per segment of length T starting from error e0, IAE = |e0|/k (1 − e^{−kT}).
    let (k, seg) = (2.0f64, 2.0f64);
    let e0 = -std::f64::consts::FRAC_PI_4 + 0.5;
    let e1 = -0.5 + e0 * (-k * seg).exp(); // error right after the step to 0 at 2 s
    let want_iae = (e0.abs() + e1.abs()) / k * (1.0 - (-k * seg).exp());
    let psi = &m.axes["psi"];
    assert!(
        (psi.iae - want_iae).abs() < 3e-3 * want_iae,
        "iae {} vs {want_iae}",
        psi.iae
    );
    assert_eq!(psi.segments.len(), 2);
    assert!(
        psi.overshoot_pct.unwrap() < 1e-9,
        "first-order loop does not overshoot"
    );
    // 2 % settling of the second step (size 0.5): |e1| e^{−kt} = 0.01.
    let want_ts = (e1.abs() / 0.01).ln() / k;
    assert!(
        (psi.segments[1].settling_time_s - want_ts).abs() < 3e-3,
        "{} vs {want_ts}",
        psi.segments[1].settling_time_s
    );
    let u1 = &m.motors["u1"];
    assert!(u1.effort > 0.0 && u1.strain > 0.0);

    // Files: FMPy-style CSV, the fixed metrics.json schema, PNG + SVG figures.
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with(
            "\"time\",\"psi_ref\",\"phi_ref\",\"d_psi\",\"d_phi\",\"plant.psi\",\"plant.phi\""
        ),
        "{header}"
    );
    assert!(
        !header.contains("plant.omega1"),
        "columns the FMU lacks are dropped"
    );
    assert_eq!(csv.lines().count(), 1 + 4001);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("metrics.json")).unwrap())
            .unwrap();
    for k in ["scenario", "mode", "stop_time", "step", "wall_time_s"] {
        assert!(json.get(k).is_some(), "metrics.json lacks {k}");
    }
    for axis in ["psi", "phi"] {
        for k in [
            "iae",
            "ise",
            "max_abs_error",
            "overshoot_pct",
            "settling_time_s",
            "steady_state_error_pct",
        ] {
            assert!(json["axes"][axis][k].is_number(), "axes.{axis}.{k}");
        }
    }
    for motor in ["u1", "u2"] {
        assert!(
            json["motors"][motor]["effort"].is_number()
                && json["motors"][motor]["strain"].is_number()
        );
    }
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
fn sets_scales_and_mode_labels() {
    let mut cfg = config();
    // The mode parameter alone (no label in the config): the label comes from its value.
    cfg.start
        .insert("controller.mode".into(), toml::Value::Integer(2));
    assert_eq!(cfg.mode, None);
    cfg.scale.insert("plant.tau_g".into(), 1.3);
    cfg.scale.insert("controller.k".into(), 2.0);
    // The file's k is overridden by --set, then scaled.
    cfg.start
        .insert("controller.k".into(), toml::Value::Float(1.0));
    let opts = RunOptions {
        sets: vec![("controller.k".into(), StartValue::Real(4.0))],
        stop: Some(1.0),
        ..Default::default()
    };
    let mut loader = FakeLoader {
        fail_plant_at: None,
    };
    let units: Vec<Box<dyn CoSimUnit>> = cfg
        .fmus
        .iter()
        .map(|(n, e)| loader.load(n, e).unwrap())
        .collect();
    let find_var = |full: &str| {
        let (inst, var) = full.split_once('.')?;
        let unit = units.iter().find(|u| u.instance_name() == inst)?;
        unit.info().variable(var).cloned()
    };
    let starts = start_values(&cfg, &opts.sets, &find_var).unwrap();
    let last = |n: &str| {
        starts
            .iter()
            .rev()
            .find(|(k, _)| k == n)
            .map(|(_, v)| v.clone())
    };
    // tau_g from the model description start 0.071; k from --set 4 (which wins over the file), doubled.
    assert_eq!(last("plant.tau_g"), Some(StartValue::Real(0.071 * 1.3)));
    assert_eq!(last("controller.k"), Some(StartValue::Real(8.0)));
    assert_eq!(last("controller.mode"), Some(StartValue::Integer(2)));
    let out = run(&cfg, &mut loader, &opts).unwrap();
    assert_eq!(out.metrics.mode, "pd");
    assert_eq!(out.metrics.stop_time, 1.0);
    cfg.scale.insert("plant.nothing".into(), 2.0);
    let err = run(&cfg, &mut loader, &opts).unwrap_err().to_string();
    assert!(err.contains("cannot scale 'plant.nothing'"), "{err}");
}

#[test]
fn a_mode_label_contradicting_the_mode_parameter_is_refused() {
    let mut cfg = config();
    cfg.select_mode(&cfg.modes[0].clone()).unwrap();
    let mut loader = FakeLoader {
        fail_plant_at: None,
    };
    let opts = |mode: i64| RunOptions {
        sets: vec![("controller.mode".into(), StartValue::Integer(mode))],
        stop: Some(0.01),
        ..Default::default()
    };
    let err = run(&cfg, &mut loader, &opts(2)).unwrap_err().to_string();
    assert!(
        err.contains("labelled mode 'dob' but controller.mode = 2 selects 'pd'"),
        "{err}"
    );
    // A label of its own is the user's; an agreeing one is fine.
    assert_eq!(
        run(&cfg, &mut loader, &opts(1)).unwrap().metrics.mode,
        "dob"
    );
    cfg.mode = Some("tuned".into());
    assert_eq!(
        run(&cfg, &mut loader, &opts(2)).unwrap().metrics.mode,
        "tuned"
    );
    cfg.mode = None;
    assert_eq!(
        run(&cfg, &mut loader, &opts(3)).unwrap().metrics.mode,
        "pid"
    );
}

#[test]
fn a_failing_run_still_writes_partial_results_and_names_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out_dir: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    let out = run(
        &config(),
        &mut FakeLoader {
            fail_plant_at: Some(1.5),
        },
        &opts,
    )
    .unwrap();
    let err = out.metrics.error.as_deref().expect("stopped early");
    assert!(
        err.contains("instance 'plant'") && err.contains("fmi2DoStep") && err.contains("t = 1.5"),
        "{err}"
    );
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 1501, "rows up to t = 1.5 s");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("metrics.json")).unwrap())
            .unwrap();
    assert!(json["error"].as_str().unwrap().contains("fmi2DoStep"));
}

#[test]
fn times_that_cannot_make_a_run_are_refused_by_name() {
    let mut loader = FakeLoader {
        fail_plant_at: None,
    };
    let dir = tempfile::tempdir().unwrap();
    for (stop, step, want) in [
        (
            1e-300,
            1e-3,
            "the communication step 0.001 s is longer than the run",
        ),
        (
            1.0,
            2.0,
            "the communication step 2 s is longer than the run from 0 s to 1 s",
        ),
        (f64::NAN, 1e-3, "must be finite"),
        (-1.0, 1e-3, "must be finite and after the start time 0 s"),
        (1.0, 0.0, "the communication step must be positive"),
    ] {
        let opts = RunOptions {
            out_dir: Some(dir.path().join("out")),
            stop: Some(stop),
            step: Some(step),
            ..Default::default()
        };
        let e = run(&config(), &mut loader, &opts).unwrap_err().to_string();
        assert!(e.contains(want), "stop {stop}, step {step}: {e}");
        assert!(!dir.path().join("out").exists(), "nothing written");
    }
}

#[test]
fn invalid_configs_fail_before_running() {
    let mut cfg = config();
    cfg.connections.push(experiment::config::ConnectionEntry {
        from: "plant.psi".into(),
        to: "plant.u1".into(),
    });
    let err = run(
        &cfg,
        &mut FakeLoader {
            fail_plant_at: None,
        },
        &RunOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("input 'plant.u1' has 2 drivers: controller.u1, plant.psi"),
        "{err}"
    );
    let mut cfg = config();
    cfg.fmus.get_mut("plant").unwrap().path = "missing.fmu".into();
    let err = format!(
        "{:#}",
        run(
            &cfg,
            &mut FakeLoader {
                fail_plant_at: None
            },
            &RunOptions::default()
        )
        .unwrap_err()
    );
    assert!(
        err.contains("no such test FMU Some(\"missing.fmu\")"),
        "{err}"
    );
}

/// One scored run, with its figures drawn as simulate draws them.
fn run(cfg: &Config, loader: &mut dyn UnitLoader, opts: &RunOptions) -> Result<RunOutcome> {
    let mut out = scored(cfg, loader, opts, &mut [])?;
    if let Some(dir) = &opts.out_dir {
        out.files.extend(figures::draw_run(
            dir,
            cfg,
            &out.metrics.mode,
            &out.trace,
            &out.units,
        )?);
    }
    Ok(out)
}
