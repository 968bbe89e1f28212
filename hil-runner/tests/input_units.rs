//! Input files as a user meets them (`simulate --input in.csv`): a column in the unit of what
//! it names or the unit its header gives, every value checked against its input's range
//! before the run, and a ramped reference scored as one segment that says it ramps.

mod common;
use common::{hil, json, require_fmus, text, workspace};
use std::path::Path;

/// A results.csv column by name.
fn column(dir: &Path, name: &str) -> Vec<f64> {
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.trim_matches('"').to_string())
        .collect();
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

/// `simulate --no-plot --out OUT --input CSV` with `args` before them.
fn simulate(args: &[&str], csv: &Path, out: &Path) -> std::process::Output {
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend([
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
        "--input",
        csv.to_str().unwrap(),
    ]);
    hil(&all)
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_signal_column_is_in_the_signals_unit_unless_its_header_names_one() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("in.csv");
    // paper.toml declares psi_ref in degrees (unit = "deg"): the file's -20 is -20°, as the
    // live page shows it; a repeated time is a step (FMPy's convention).
    for (header, rows, want) in [
        (
            "time,psi_ref",
            "0,-20\n1,-20\n1,10\n",
            [-20f64.to_radians(), 10f64.to_radians()],
        ),
        (
            "time,psi_ref [deg]",
            "0,-20\n1,-20\n1,10\n",
            [-20f64.to_radians(), 10f64.to_radians()],
        ),
        ("time,psi_ref [rad]", "0,-0.3\n1,-0.3\n1,0.1\n", [-0.3, 0.1]),
    ] {
        std::fs::write(&csv, format!("{header}\n{rows}")).unwrap();
        let out = dir.path().join("out");
        let record = ["--record", "psi_ref,controller.psi_ref"];
        let o = simulate(&[&["--stop", "2"][..], &record].concat(), &csv, &out);
        assert_eq!(o.status.code(), Some(0), "{header}: {}", text(&o.stderr));
        let (t, r) = (column(&out, "time"), column(&out, "psi_ref"));
        for (ti, ri) in t.iter().zip(&r) {
            let expect = if *ti < 1.0 - 1e-9 { want[0] } else { want[1] };
            assert_eq!(*ri, expect, "{header}: psi_ref({ti})");
        }
        // The controller holds it as its input (the last row: the value set at 1.999 s).
        let held = column(&out, "controller.psi_ref");
        assert_eq!(held[held.len() - 1], want[1], "{header}");
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_value_out_of_its_inputs_range_fails_before_the_run_once_naming_file_column_and_line() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("in.csv");
    let file = csv.display().to_string();
    // controller.psi_ref takes [-45°, 45°] (its model description's min and max in rad).
    for (content, want) in [
        (
            "time,psi_ref\n0,-20\n15,-60\n",
            format!(
                "input file {file}: column 'psi_ref', line 3 (t = 15 s): 'controller.psi_ref' = \
                 -60 deg is outside its range [-45, 45] deg ([-0.7853981633974483, \
                 0.7853981633974483] rad)"
            ),
        ),
        // Read as the header says: -20 rad.
        (
            "time,psi_ref [rad]\n0,-20\n",
            format!(
                "input file {file}: column 'psi_ref [rad]', line 2 (t = 0 s): \
                 'controller.psi_ref' = -20 rad is outside its range [-0.7853981633974483, \
                 0.7853981633974483] rad (-1145.9155902616465 deg, outside [-45, 45] deg)"
            ),
        ),
    ] {
        std::fs::write(&csv, content).unwrap();
        let out = dir.path().join("refused");
        let o = simulate(&["--stop", "20"], &csv, &out);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{content}: {err}");
        assert_eq!(err.matches(&want).count(), 1, "{content}: {err}");
        // Said once, by the master: no second copy from the FMU at t = 0.
        assert_eq!(
            err.matches("is outside its range").count(),
            1,
            "{content}: {err}"
        );
        assert!(!out.join("results.csv").exists(), "refused before the run");
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn instance_variable_columns_take_the_variables_unit_or_one_it_declares() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("in.csv");
    let controller = workspace().join("dist/DOBController.fmu");
    let controller = controller.to_str().unwrap();
    // The controller alone: its inputs are in rad with the display unit deg.
    std::fs::write(
        &csv,
        "time,psi_ref [deg],phi_ref [rad],psi,phi [deg]\n0,10,0.2,-0.1,30\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let record = ["--record", "psi_ref,phi_ref,psi,phi"];
    let o = simulate(
        &[&[controller, "--stop", "0.1"][..], &record].concat(),
        &csv,
        &out,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for (name, want) in [
        ("psi_ref", 10f64.to_radians()),
        ("phi_ref", 0.2),
        ("psi", -0.1),
        ("phi", 30f64.to_radians()),
    ] {
        // The instance is named after the model (`simulate X.fmu`, as FMPy names it).
        let v = column(&out, &format!("DOBController.{name}"));
        // The display unit's factor (57.29577951308232) against Rust's own degrees.
        assert!(v.iter().all(|x| (x - want).abs() < 1e-15), "{name}: {v:?}");
    }
    // A unit the variable does not have is refused, naming the column and its units.
    let file = csv.display().to_string();
    for (header, want) in [
        (
            "time,psi [mm]",
            format!(
                "input file {file}: column 'psi [mm]': 'DOBController.psi' cannot be given in \
                 'mm': it is a Real in rad (or deg)"
            ),
        ),
        (
            "time,mode [deg]",
            format!(
                "input file {file}: column 'mode [deg]': 'DOBController.mode' cannot be given in \
                 'deg': it is an Enumeration, which has no unit"
            ),
        ),
    ] {
        std::fs::write(&csv, format!("{header}\n0,1\n")).unwrap();
        let o = simulate(&[controller, "--stop", "0.1"], &csv, &dir.path().join("no"));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{header}: {err}");
        assert!(err.contains(&want), "{header}: {err}");
    }
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn a_ramped_reference_is_one_segment_said_once_without_a_flood_or_a_nonsense_overshoot() {
    require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("in.csv");
    // Two rows: FMPy's linear interpolation of a continuous input makes a ramp from -20° at
    // 0 s to 10° at 15 s, held after it.
    std::fs::write(&csv, "time,psi_ref\n0,-20\n15,10\n").unwrap();
    let out = dir.path().join("out");
    let o = simulate(&["--stop", "20"], &csv, &out);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(!stdout.contains("too short"), "{stdout}");
    assert_eq!(
        stderr
            .matches("the reference is not piecewise constant")
            .count(),
        1,
        "{stderr}"
    );
    assert!(
        stderr.contains(
            "axis 'psi': the reference is not piecewise constant: it ramps from 0 s to 15"
        ),
        "{stderr}"
    );
    let m = json(&out.join("metrics.json"));
    let psi = &m["axes"]["psi"];
    assert_eq!(psi["reference_piecewise_constant"], false, "{psi}");
    assert_eq!(m["axes"]["phi"]["reference_piecewise_constant"], true);
    let segments = psi["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 2, "{psi}");
    let (ramp, hold) = (&segments[0], &segments[1]);
    assert_eq!(ramp["ramp"], true);
    assert_eq!(ramp["to"].as_f64().unwrap(), 10f64.to_radians());
    // The hold takes the whole ramp as its step: from where the run started (the output at
    // rest on the lower stop, -45°) to 10°.
    assert!(
        hold.get("ramp").is_none() && hold["too_short"].is_null(),
        "{hold}"
    );
    assert_eq!(hold["to"].as_f64().unwrap(), 10f64.to_radians());
    assert!(
        (hold["from"].as_f64().unwrap() - (-45f64).to_radians()).abs() < 1e-9,
        "{hold}"
    );
    // The axis's overshoot is the hold's (a percentage of a 55° step), nothing of the ramp.
    let overshoot = psi["overshoot_pct"].as_f64().unwrap();
    assert_eq!(overshoot, hold["overshoot_pct"].as_f64().unwrap());
    assert!((0.0..50.0).contains(&overshoot), "{overshoot}");
}
