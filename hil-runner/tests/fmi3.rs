//! FMI 3.0 FMUs in the master's systems, against the FMI 2.0 archives of the same models as
//! the expectation: the paper loop with the FMI 3.0 plant (Co-Simulation and Model Exchange)
//! and the FMI 2.0 controller, and with both FMI 3.0, writes the very bytes of the all-FMI 2.0
//! loop; what the master cannot run is refused before the run. Needs `cargo xtask fmus`.

mod common;

use common::{hil, text, workspace};

fn dist(rel: &str) -> String {
    let p = workspace().join("dist").join(rel);
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmus`",
        p.display()
    );
    p.to_string_lossy().into_owned()
}

/// The results CSV of the paper loop over 5 s with `plant` and `controller`.
fn paper_loop(plant: &str, controller: &str, interface: &str) -> Vec<u8> {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    let run = hil(&[
        "simulate",
        "--stop",
        "5",
        "--no-plot",
        "--interface",
        interface,
        "--out",
        dir,
        "--plant",
        plant,
        "--controller",
        controller,
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    std::fs::read(out.path().join("results.csv")).unwrap()
}

#[test]
#[ignore = "needs dist/ and dist/fmi3/ (cargo xtask fmus)"]
fn a_mixed_system_gives_the_paper_loop_bit_for_bit() {
    let (p2, c2) = (dist("CE150Plant.fmu"), dist("DOBController.fmu"));
    let (p3, c3) = (dist("fmi3/CE150Plant.fmu"), dist("fmi3/DOBController.fmu"));
    for interface in ["cs", "me"] {
        let all2 = paper_loop(&p2, &c2, interface);
        assert!(all2.len() > 10_000, "a real trace");
        assert!(
            all2 == paper_loop(&p3, &c2, interface),
            "FMI 3.0 plant ({interface})"
        );
        assert!(
            all2 == paper_loop(&p3, &c3, interface),
            "both FMI 3.0 ({interface})"
        );
    }
}

#[test]
#[ignore = "needs dist/fmi3/ (cargo xtask fmus)"]
fn info_shows_the_fmi3_types_and_clocks_and_what_is_refused() {
    let out = hil(&["info", &dist("fmi3/CE150Plant.fmu")]);
    let s = text(&out.stdout);
    assert!(
        s.contains("FMI        3.0") && s.contains("FMI 3.0 interfaces"),
        "{s}"
    );
    assert!(s.contains("runs here          yes"), "{s}");
    let out = hil(&["info", &dist("fmi3/DOBControllerSE.fmu")]);
    let s = text(&out.stdout);
    assert!(s.contains("ScheduledExecution  DOBController"), "{s}");
    assert!(s.contains("sample               vr 50000"), "{s}");
    assert!(
        s.contains("runs here          no: Scheduled Execution is not supported"),
        "{s}"
    );
}

#[test]
#[ignore = "needs dist/fmi3/ (cargo xtask fmus)"]
fn scheduled_execution_is_refused_before_the_run_naming_it() {
    let out = tempfile::tempdir().unwrap();
    let run = hil(&[
        "simulate",
        "--stop",
        "1",
        "--no-plot",
        "--out",
        out.path().to_str().unwrap(),
        "--controller",
        &dist("fmi3/DOBControllerSE.fmu"),
    ]);
    assert!(!run.status.success());
    let e = text(&run.stderr);
    assert!(e.contains("Scheduled Execution is not supported"), "{e}");
    assert!(!out.path().join("results.csv").exists(), "nothing ran");
}

#[test]
#[ignore = "needs dist/ and dist/fmi3/ (cargo xtask fmus)"]
fn fmi_logging_of_an_fmi3_instance_is_refused_naming_it() {
    let out = tempfile::tempdir().unwrap();
    let run = hil(&[
        "simulate",
        "--stop",
        "0.01",
        "--no-plot",
        "--fmi-logging",
        "--out",
        out.path().to_str().unwrap(),
        "--plant",
        &dist("fmi3/CE150Plant.fmu"),
        "--controller",
        &dist("DOBController.fmu"),
    ]);
    let err = text(&run.stderr);
    assert!(!run.status.success(), "{err}");
    assert!(
        err.contains("--fmi-logging does not log FMI 3.0 calls")
            && err.contains("instance 'plant'"),
        "{err}"
    );
    assert!(
        !out.path().join("results.csv").exists(),
        "refused before the run"
    );
}
