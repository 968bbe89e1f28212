//! FMI 3.0 FMUs in the master's systems, against the FMI 2.0 archives of the same models as
//! the expectation: the paper loop with the FMI 3.0 plant (Co-Simulation and Model Exchange)
//! and the FMI 2.0 controller, and with both FMI 3.0, writes the very bytes of the all-FMI 2.0
//! loop; so do SSP packages with the FMI 3.0 plant as a component, and `bench` times the FMI
//! 3.0 loop beside the FMI 2.0 one on the same trace; what the master cannot run is refused
//! before the run. Needs `cargo xtask fmus`.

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

/// `export-ssp` of the paper loop over 3 s with `plant`, then `simulate --ssp` of the package:
/// the package's bytes of `results.csv`.
fn ssp_round_trip(plant: &str, controller: &str, dir: &std::path::Path) -> Vec<u8> {
    let ssp = dir.join("paper.ssp");
    let o = hil(&[
        "export-ssp",
        "--stop",
        "3",
        "--plant",
        plant,
        "--controller",
        controller,
        ssp.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = dir.join("out");
    let o = hil(&[
        "simulate",
        "--ssp",
        ssp.to_str().unwrap(),
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    std::fs::read(out.join("results.csv")).unwrap()
}

#[test]
#[ignore = "needs dist/ and dist/fmi3/ (cargo xtask fmus)"]
fn an_ssp_package_with_the_fmi3_plant_runs_back_as_the_fmi2_package() {
    let (p2, c2, p3) = (
        dist("CE150Plant.fmu"),
        dist("DOBController.fmu"),
        dist("fmi3/CE150Plant.fmu"),
    );
    let (d2, d3) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let all2 = ssp_round_trip(&p2, &c2, d2.path());
    let mixed = ssp_round_trip(&p3, &c2, d3.path());
    assert!(all2.len() > 10_000, "a real trace");
    // the package carries the FMI 3.0 archive itself, and the master runs it as such
    let package = std::fs::read(d3.path().join("paper.ssp")).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(package)).unwrap();
    let mut plant = Vec::new();
    std::io::Read::read_to_end(&mut zip.by_name("resources/plant.fmu").unwrap(), &mut plant)
        .unwrap();
    assert_eq!(plant, std::fs::read(&p3).unwrap());
    assert!(all2 == mixed, "the FMI 3.0 package's results differ");
}

#[test]
#[ignore = "needs dist/ and dist/fmi3/ (cargo xtask fmus)"]
fn bench_times_the_fmi3_loop_beside_the_fmi2_one_on_the_same_trace() {
    let o = hil(&[
        "bench",
        "--no-fmpy",
        "--runs",
        "1",
        "--stop",
        "0.5",
        "--plant",
        &dist("CE150Plant.fmu"),
        "--controller",
        &dist("DOBController.fmu"),
        "--plant3",
        &dist("fmi3/CE150Plant.fmu"),
        "--controller3",
        &dist("fmi3/DOBController.fmu"),
    ]);
    let s = text(&o.stdout);
    assert!(o.status.success(), "{s}{}", text(&o.stderr));
    const LABEL: &str = "hil-runner, FMI 3.0 (in memory)";
    let row = s
        .lines()
        .find_map(|l| l.strip_prefix(LABEL))
        .unwrap_or_else(|| panic!("no FMI 3.0 row: {s}"));
    // best, median, per step and relative: four figures
    let figures: Vec<f64> = row
        .split_whitespace()
        .filter_map(|w| w.trim_end_matches('x').parse().ok())
        .collect();
    assert_eq!(figures.len(), 4, "{row}");
    assert!(figures.iter().all(|f| f.is_finite() && *f > 0.0), "{row}");
    assert!(s.contains("FMI 3.0 loop / FMI 2.0 loop time = "), "{s}");
    assert!(
        s.contains("max |difference| FMI 2.0 vs FMI 3.0 FMUs: plant.psi 0.0e0, plant.phi 0.0e0"),
        "{s}"
    );
}
