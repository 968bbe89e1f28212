//! FMPy's simulate options as a user of `fmpy simulate` meets them here: `--solver`,
//! `--fmi-logging`, `--debug-logging`, and `validate X.fmu`, judged against FMPy itself where
//! it has the same thing (its call log, `fmpy.validate_fmu`).

mod common;
#[path = "../../tests/fixtures/probe_fmu.rs"]
mod probe_fmu;

use common::{hil, require_fmus, text, workspace};
use probe_fmu::{Build, scratch, zip_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

fn python() -> PathBuf {
    workspace().join(".venv/bin/python")
}

/// The probe as an archive of its own.
fn probe_fmu(name: &str) -> PathBuf {
    let dir = scratch(name);
    let fmu = dir.join("probe.fmu");
    zip_dir(probe_fmu::probe_dir(Build::Full), &fmu);
    fmu
}

#[test]
fn solver_is_refused_for_a_run_without_model_exchange_and_chooses_rk4_with_it() {
    let fmu = probe_fmu("solver");
    let out = fmu.with_file_name("out");
    let o = hil(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--solver",
        "rk4",
        "--no-plot",
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--solver rk4") && err.contains("'Probe'") && err.contains("--interface me"),
        "{err}"
    );
    // With --interface me: x = e^-t (k = 1, u = 0; the reset at x = 0.5 would come at
    // t = ln 2, after the run), integrated by RK4.
    let o = hil(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--interface",
        "me",
        "--solver",
        "rk4",
        "--stop",
        "0.5",
        "--step",
        "0.1",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| h.trim_matches('"') == "Probe.x")
        .unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    let x: f64 = last[col].parse().unwrap();
    // The default experiment's stepSize 0.01 bounds RK4's step: 50 steps of R(-0.01).
    let h: f64 = 0.01;
    let r = 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
    assert!(
        (x - r.powi(50)).abs() < 1e-13,
        "x(0.5) = {x}, R^50 = {}",
        r.powi(50)
    );
    let help = text(&hil(&["simulate", "--help"]).stdout);
    assert!(
        help.contains("dopri") && help.contains("rk4") && help.contains("[default: dopri]"),
        "{help}"
    );
}

/// The call lines of a log with the component address and the instance prefix taken out.
fn calls(log: &str, prefix: &str) -> Vec<String> {
    log.lines()
        .filter_map(|l| l.strip_prefix(prefix))
        .filter(|l| l.starts_with("fmi2") && !l.starts_with("fmi2Instantiate"))
        .map(|l| match l.find("(c=") {
            Some(i) => {
                let rest = &l[i + 3..];
                let end = rest.find([',', ')']).unwrap_or(rest.len());
                format!("{}(c=C{}", &l[..i], &rest[end..])
            }
            None => l.to_string(),
        })
        .collect()
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn fmi_logging_writes_every_call_as_fmpy_logs_it() {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let args = ["--stop", "0.003", "--step", "0.001", "--no-plot"];
    let o = hil(&[
        &[
            "simulate",
            plant.to_str().unwrap(),
            "--fmi-logging",
            "--out",
            out.to_str().unwrap(),
        ],
        &args[..],
    ]
    .concat());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let ours = std::fs::read_to_string(out.join("fmi_calls.log")).unwrap();
    let fmpy = Command::new(python())
        .args(["-m", "fmpy.cli", "simulate"])
        .arg(&plant)
        .args([
            "--stop-time",
            "0.003",
            "--step-size",
            "0.001",
            "--fmi-logging",
        ])
        .current_dir(dir.path())
        .output()
        .expect("FMPy runs");
    let theirs = text(&fmpy.stdout);
    assert!(fmpy.status.success(), "{theirs}{}", text(&fmpy.stderr));
    let (ours, theirs) = (calls(&ours, "[CE150Plant] "), calls(&theirs, "[FMI] "));
    // The same lines for the calls both make: the steps and the lifecycle.
    for wanted in [
        "fmi2DoStep",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2FreeInstance",
    ] {
        let a: Vec<&String> = ours.iter().filter(|l| l.starts_with(wanted)).collect();
        let b: Vec<&String> = theirs.iter().filter(|l| l.starts_with(wanted)).collect();
        assert!(
            !a.is_empty() && a == b,
            "{wanted}: ours {a:#?}\nFMPy {b:#?}"
        );
    }
    // Every call of ours is logged with its status.
    assert!(
        ours.iter()
            .all(|l| l.ends_with("-> OK") || l.starts_with("fmi2FreeInstance")),
        "{ours:#?}"
    );
}

#[test]
fn fmi_logging_works_with_isolate_and_names_its_file() {
    let fmu = probe_fmu("fmi-logging-isolate");
    let out = fmu.with_file_name("out");
    let log = fmu.with_file_name("iso.log");
    let o = hil(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--stop",
        "0.3",
        "--step",
        "0.1",
        "--no-plot",
        "--isolate",
        &format!("--fmi-logging={}", log.display()),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let isolated = calls(&std::fs::read_to_string(&log).unwrap(), "[Probe] ");
    let steps: Vec<&String> = isolated
        .iter()
        .filter(|c| c.starts_with("fmi2DoStep"))
        .collect();
    assert_eq!(steps.len(), 3, "{isolated:#?}");
    assert_eq!(
        steps[2],
        "fmi2DoStep(c=C, currentCommunicationPoint=0.2, communicationStepSize=0.1, \
         noSetFMUStatePriorToCurrentPoint=1) -> OK"
    );
    assert!(
        !out.join("fmi_calls.log").exists(),
        "the file given, not the default one"
    );
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn debug_logging_turns_every_category_on_and_prints_the_messages() {
    let [plant, _] = require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            plant.to_str().unwrap(),
            "--stop",
            "0.003",
            "--no-plot",
            "--out",
        ];
        let out = dir.path().join("out");
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        let o = hil(&args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        text(&o.stderr)
    };
    let quiet = run(&[]);
    assert!(!quiet.contains("[logCalls]"), "{quiet}");
    let loud = run(&["--debug-logging"]);
    // fmi2SetDebugLogging with no category turns logCalls on too (FMI 2.0 §2.1.5): every
    // call after it is logged, 3 steps of 1 ms included.
    assert!(loud.matches("[logCalls] fmi2DoStep").count() >= 3, "{loud}");
}

/// Line numbers of the problems FMPy's `validate_fmu` reports for `fmu`.
fn fmpy_problem_lines(fmu: &Path) -> (Vec<usize>, String) {
    let o = Command::new(python())
        .args([
            "-c",
            "import sys\nfrom fmpy.validation import validate_fmu\nfor p in validate_fmu(sys.argv[1]): print(p.replace('\\n', ' '))",
        ])
        .arg(fmu)
        .output()
        .expect("FMPy runs");
    let t = text(&o.stdout);
    assert!(o.status.success(), "{t}{}", text(&o.stderr));
    let lines = t
        .lines()
        .filter_map(|l| {
            let at = l.find("(line ")? + 6;
            l[at..].split([',', ')']).next()?.trim().parse().ok()
        })
        .collect();
    (lines, t)
}

/// A copy of the plant whose model description gets `edit`, without its binary if `strip`.
fn broken_plant(dir: &Path, name: &str, edit: &dyn Fn(String) -> String, strip: bool) -> PathBuf {
    let [plant, _] = require_fmus();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&plant).unwrap()).unwrap();
    let out = dir.join(name);
    let mut w = zip::ZipWriter::new(std::fs::File::create(&out).unwrap());
    for i in 0..zip.len() {
        let mut e = zip.by_index(i).unwrap();
        let entry = e.name().unwrap().into_owned();
        if e.is_dir() || (strip && entry.starts_with("binaries/")) {
            continue;
        }
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut e, &mut bytes).unwrap();
        if entry == "modelDescription.xml" {
            bytes = edit(String::from_utf8(bytes).unwrap()).into_bytes();
        }
        w.start_file(entry, zip::write::SimpleFileOptions::default())
            .unwrap();
        std::io::Write::write_all(&mut w, &bytes).unwrap();
    }
    w.finish().unwrap();
    out
}

/// `hil-runner validate`'s problems: (location, message) lines of its report.
fn our_problems(fmu: &Path) -> (i32, Vec<String>, String) {
    let o = hil(&["validate", fmu.to_str().unwrap()]);
    let t = text(&o.stdout);
    let lines = t.lines().skip(1).map(|l| l.trim().to_string()).collect();
    (o.status.code().unwrap(), lines, t)
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn validate_reports_every_planted_fault_and_at_least_what_fmpy_finds() {
    let [plant, controller] = require_fmus();
    // The project's FMUs are clean, for FMPy too.
    for fmu in [&plant, &controller] {
        let (code, problems, report) = our_problems(fmu);
        assert_eq!((code, problems.len()), (0, 0), "{report}");
        assert!(report.contains(": valid (model '"), "{report}");
        assert_eq!(fmpy_problem_lines(fmu).0, Vec::<usize>::new());
    }
    let dir = tempfile::tempdir().unwrap();
    // Schema faults (FMPy's XSD check) and a missing binary, in one copy.
    let schema = broken_plant(
        dir.path(),
        "schema.fmu",
        &|x| {
            x.replacen("causality=\"input\"", "causality=\"sometimes\"", 1)
                .replacen("valueReference=\"1\"", "valueReference=\"one\"", 1)
                .replacen("startTime=\"0", "startTime=\"soon", 1)
        },
        true,
    );
    let (code, ours, report) = our_problems(&schema);
    assert_eq!(code, 1, "{report}");
    for planted in [
        "causality=\"sometimes\"",
        "valueReference=\"one\"",
        "startTime=\"soon",
        "binaries/linux64/CE150Plant.so: missing",
    ] {
        assert!(
            ours.iter().any(|l| l.contains(planted)),
            "{planted} in {report}"
        );
    }
    let (fmpy_lines, fmpy_report) = fmpy_problem_lines(&schema);
    assert!(
        fmpy_lines.len() >= 3,
        "FMPy finds the schema faults: {fmpy_report}"
    );
    for line in &fmpy_lines {
        let at = format!("modelDescription.xml:{line}:");
        assert!(
            ours.iter().any(|l| l.starts_with(&at)),
            "FMPy's line {line} ({fmpy_report}) in ours: {report}"
        );
    }
    // The standard's rules (FMPy's checks after the schema), in another copy.
    let rules = broken_plant(
        dir.path(),
        "rules.fmu",
        &|x| {
            // A second variable named as the first output, an undefined unit, an input
            // without start value.
            let first_output = x.split("causality=\"output\"").next().unwrap();
            let name_at = first_output.rfind("name=\"").unwrap() + 6;
            let name = &first_output[name_at..name_at + first_output[name_at..].find('"').unwrap()];
            let x = x.replacen("name=\"u2\"", &format!("name=\"{name}\""), 1);
            let x = x.replacen("unit=\"N.m\" start", "unit=\"furlong\" start", 1);
            let input = x.find("causality=\"input\"").unwrap();
            let start = input + x[input..].find(" start=\"").unwrap();
            let end = start + 8 + x[start + 8..].find('"').unwrap() + 1;
            format!("{}{}", &x[..start], &x[end..])
        },
        false,
    );
    let (code, ours, report) = our_problems(&rules);
    assert_eq!(code, 1, "{report}");
    for planted in [
        "the name is not unique",
        "unit \"furlong\" is not defined",
        "has no start value",
    ] {
        assert!(
            ours.iter().any(|l| l.contains(planted)),
            "{planted} in {report}"
        );
    }
    let (fmpy_lines, fmpy_report) = fmpy_problem_lines(&rules);
    assert!(
        fmpy_lines.len() >= 3,
        "FMPy finds the rule faults: {fmpy_report}"
    );
    for line in &fmpy_lines {
        let at = format!("modelDescription.xml:{line}:");
        assert!(
            ours.iter().any(|l| l.starts_with(&at)),
            "FMPy's line {line} ({fmpy_report}) in ours: {report}"
        );
    }
}
