//! `hil-runner identify` against data the plant FMU generated with known, changed parameters
//! (encoder quantization and sensor noise on the angles): the estimates must predict the plant
//! on a fresh input sequence within 0.5°, and `simulate --params` must take the file it writes.

mod common;

use common::{hil, require_fmus, text, workspace};
use experiment::fmi::Fmu;
use identify::{Bounded, Data, simulate};
use std::path::Path;

/// The closed loop on the paper's references (or `input`'s), the plant's parameters changed.
fn closed_loop(dir: &Path, name: &str, changed: &[(&str, f64)], input: Option<&Path>) -> String {
    let out = dir.join(name);
    let mut args: Vec<String> = [
        "simulate",
        "--stop",
        "20",
        "--no-plot",
        "--set",
        "plant.quantize=true",
    ]
    .map(String::from)
    .to_vec();
    for (n, v) in changed {
        args.push("--set".into());
        args.push(format!("plant.{n}={v}"));
    }
    if let Some(i) = input {
        args.push("--input".into());
        args.push(i.to_str().unwrap().into());
    }
    args.push("--out".into());
    args.push(out.to_str().unwrap().into());
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = hil(&a);
    assert!(o.status.success(), "{}", text(&o.stderr));
    out.join("results.csv").to_str().unwrap().to_string()
}

/// Adds sensor noise (uniform, ±0.05°, a fixed LCG) to the angle columns of a results.csv.
fn with_noise(src: &str, dst: &Path) {
    let mut r = csv::Reader::from_path(src).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut w = csv::Writer::from_path(dst).unwrap();
    w.write_record(&h).unwrap();
    let mut state = 12345u64;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.1f64.to_radians()
    };
    for rec in r.records() {
        let rec = rec.unwrap();
        let row: Vec<String> = rec
            .iter()
            .zip(&h)
            .map(|(v, c)| match c.as_str() {
                "plant.psi" | "plant.phi" => (v.parse::<f64>().unwrap() + noise()).to_string(),
                _ => v.to_string(),
            })
            .collect();
        w.write_record(&row).unwrap();
    }
    w.flush().unwrap();
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn identified_parameters_predict_a_fresh_run_within_half_a_degree() {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    // Table II values changed by up to 25 %.
    let truth = [
        ("a_psi", 0.005435 * 1.2),
        ("tau_g", 0.071 * 0.85),
        ("a_phi", 0.002 * 1.25),
        ("B_phi", 0.006 * 0.8),
    ];
    let logged = closed_loop(dir.path(), "logged", &truth, None);
    let noisy = dir.path().join("noisy.csv");
    with_noise(&logged, &noisy);
    let fit = dir.path().join("fit");
    let mut args = vec![
        "identify".to_string(),
        "--data".into(),
        noisy.to_str().unwrap().into(),
        "--restarts".into(),
        "2".into(),
        "--max-evals".into(),
        "500".into(),
        "--no-plot".into(),
        "--out".into(),
        fit.to_str().unwrap().into(),
    ];
    for (n, nominal) in [
        ("a_psi", 0.005435),
        ("tau_g", 0.071),
        ("a_phi", 0.002),
        ("B_phi", 0.006),
    ] {
        args.push("--param".into());
        args.push(format!("{n}={}:{}", nominal * 0.6, nominal * 1.4));
    }
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = hil(&a);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fit.join("identify.json")).unwrap()).unwrap();
    // The fit explains the data to about the noise and the quantization (±0.05°, ±0.09°).
    assert!(report["rms_deg"].as_f64().unwrap() < 0.1, "{report}");
    let estimate: Vec<f64> = truth
        .iter()
        .map(|(n, _)| {
            report["params"][format!("plant.{n}")]["estimate"]
                .as_f64()
                .unwrap()
        })
        .collect();

    // A fresh input sequence: the loop (true plant) on other references; the plant with the
    // true and with the identified parameters, open loop on its logged commands.
    let refs = dir.path().join("refs.csv");
    std::fs::write(
        &refs,
        "time,psi_ref [rad],phi_ref [rad]\n0,-0.2,0.3\n8,-0.2,0.3\n8,0.05,-0.4\n20,0.05,-0.4\n",
    )
    .unwrap();
    let fresh = Data::read(Path::new(&closed_loop(
        dir.path(),
        "fresh",
        &truth,
        Some(&refs),
    )))
    .unwrap();
    let fmu = Fmu::load(&plant).unwrap();
    let params: Vec<Bounded> = truth
        .iter()
        .map(|(n, _)| Bounded {
            name: n.to_string(),
            lo: 0.0,
            hi: 1.0,
        })
        .collect();
    let exact = simulate(&fmu, &fresh, &params, &truth.map(|(_, v)| v)).unwrap();
    let predicted = simulate(&fmu, &fresh, &params, &estimate).unwrap();
    for axis in 0..2 {
        let worst = exact[axis]
            .iter()
            .zip(&predicted[axis])
            .map(|(a, b)| (a - b).abs().to_degrees())
            .fold(0.0, f64::max);
        assert!(
            worst < 0.5,
            "axis {axis}: the identified plant is {worst}° off; {estimate:?}"
        );
    }
    // The parameter file is what simulate --params takes.
    let o = hil(&[
        "simulate",
        "--stop",
        "1",
        "--params",
        fit.join("params.toml").to_str().unwrap(),
        "--no-plot",
        "--out",
        dir.path().join("check").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn bad_data_and_bounds_are_refused_naming_them() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, body: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let rows: String = (0..20)
        .map(|i| format!("{},0.4,0,-0.78,0\n", i as f64 * 0.01))
        .collect();
    let good = write("good.csv", &format!("time,u1,u2,psi,phi\n{rows}"));
    for (data, param, want) in [
        (
            write("nou2.csv", "time,u1,psi,phi\n0,0,0,0\n"),
            "a_psi=0.001:0.01",
            "no column 'u2'",
        ),
        (
            write(
                "back.csv",
                &format!("time,u1,u2,psi,phi\n{rows}0.05,0,0,0,0\n"),
            ),
            "a_psi=0.001:0.01",
            "time 0.05 does not increase",
        ),
        (
            good.clone(),
            "mass=0.1:1",
            "--param mass: the plant FMU has no such parameter",
        ),
        (
            good.clone(),
            "a_psi=-0.1:0.01",
            "leave the parameter's range [0, inf]",
        ),
        (good.clone(), "a_psi=0.01:0.001", "LO < HI"),
        // 1e-12 s internal steps over 0.19 s of log: 1.9e11 steps an evaluation.
        (
            good.clone(),
            "solver_step=1e-12:1e-11",
            "--param solver_step=1e-12:1e-11: at 1e-12 s the plant takes 1.900e11 steps over \
             the log's 0.19 s in every evaluation, more than the 1e7 identify takes: raise the \
             lower bound (the log's median step is 0.01 s)",
        ),
    ] {
        let o = hil(&[
            "identify",
            "--data",
            &data,
            "--param",
            param,
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{param}");
        assert!(
            text(&o.stderr).contains(want),
            "{want}: {}",
            text(&o.stderr)
        );
    }
    let _ = workspace();
}

/// A gap in the log would be simulated as one interval on held inputs, in every evaluation
/// (the fit of a log with a 10^6 s gap never ended): refused, naming the line and the times.
#[test]
fn a_time_step_far_above_the_logs_median_is_refused_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("gap.csv");
    // Steps of 1 s, then one of 999 991 s (line 12: the header is line 1).
    let mut csv = String::from("time,u1,u2,psi,phi\n");
    for t in (0..10).chain(1_000_000..1_000_010) {
        csv.push_str(&format!("{t},0,0,0,0\n"));
    }
    std::fs::write(&data, csv).unwrap();
    let o = hil(&[
        "identify",
        "--data",
        data.to_str().unwrap(),
        "--param",
        "a_psi=0.003:0.009",
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let want = format!(
        "data {}: line 12: time 1000000 is 999991 s after the previous row's 9, more than 100 \
         times the log's median step of 1 s",
        data.display()
    );
    assert!(err.contains(&want), "{err}");
    assert!(!dir.path().join("o").exists(), "nothing written");
}
