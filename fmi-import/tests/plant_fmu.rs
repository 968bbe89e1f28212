//! The importer against the project's CE 150 plant FMU, `dist/CE150Plant.fmu` (from `cargo
//! xtask fmus`). The tests are `#[ignore]`d for a plain `cargo test`; `cargo xtask test` runs
//! them.

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::scratch;
use fmi_import::{
    Causality, CoSimUnit, Fmu, Initial, Interface, UnitOptions, VarType, Variability,
};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `dist/CE150Plant.fmu`; the tests that need it are `#[ignore]`d, and `cargo xtask test` packs
/// it and runs them. Run by hand without it, a test fails here, naming what is missing.
fn archive() -> PathBuf {
    let p = workspace().join("dist/CE150Plant.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmus` (or `cargo xtask test`, which runs this test)",
        p.display()
    );
    p
}

/// The plant archive extracted with the zip crate (independent of the importer's unpacking).
fn directory() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("plant-unpacked");
        let mut zip = zip::ZipArchive::new(fs::File::open(archive()).unwrap()).unwrap();
        zip.extract(&dir).unwrap();
        dir
    })
}

fn with_plant(f: impl FnOnce(&Fmu)) {
    f(&Fmu::load(directory()).unwrap())
}

fn vr(fmu: &Fmu, name: &str) -> u32 {
    fmu.info()
        .variable(name)
        .unwrap_or_else(|| panic!("variable {name}"))
        .vr
}

fn start(fmu: &Fmu, name: &str, interface: Interface) -> Box<dyn CoSimUnit> {
    start_with(fmu, name, interface, &UnitOptions::default())
}

fn start_with(
    fmu: &Fmu,
    name: &str,
    interface: Interface,
    opts: &UnitOptions,
) -> Box<dyn CoSimUnit> {
    let mut u = fmu.instantiate(name, interface, opts).unwrap();
    u.setup_experiment(0.0, None, None).unwrap();
    u.enter_initialization().unwrap();
    u.exit_initialization().unwrap();
    u
}

/// `(name, valueReference)` of every `<ScalarVariable>`, by plain text scanning (independent
/// of the importer's XML reader).
fn scan_variables(xml: &str) -> Vec<(String, u32)> {
    let attr = |tag: &str, key: &str| -> String {
        let start = tag.find(&format!(" {key}=\"")).unwrap() + key.len() + 3;
        tag[start..start + tag[start..].find('"').unwrap()].to_string()
    };
    xml.split("<ScalarVariable")
        .skip(1)
        .map(|rest| {
            let tag = &rest[..rest.find('>').unwrap()];
            (
                attr(tag, "name"),
                attr(tag, "valueReference").parse().unwrap(),
            )
        })
        .collect()
}

#[test]
#[ignore = "needs dist/CE150Plant.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn plant_archive_and_directory_give_the_xml_variable_table() {
    with_plant(|fmu| {
        assert_eq!(Fmu::load(archive()).unwrap().info(), fmu.info());
        let xml = fs::read_to_string(fmu.directory().join("modelDescription.xml")).unwrap();
        let scanned = scan_variables(&xml);
        let info = fmu.info();
        let read: Vec<_> = info
            .variables
            .iter()
            .map(|v| (v.name.clone(), v.vr))
            .collect();
        assert_eq!(read, scanned);

        assert_eq!(info.model_name, "CE150Plant");
        assert_eq!(info.cs_model_identifier.as_deref(), Some("CE150Plant"));
        assert_eq!(info.me_model_identifier.as_deref(), Some("CE150Plant"));
        // docs/design.md §3: 9 states (ψ, ψ̇, φ, φ̇, ω1, ω̇1, ω2, ω̇2, x_r).
        assert_eq!(info.n_states, 9);
        assert_eq!(
            info.n_event_indicators.to_string(),
            attr_of_root(&xml, "numberOfEventIndicators")
        );
        let u1 = info.variable("u1").unwrap();
        assert_eq!(
            (u1.ty, u1.causality, u1.variability, u1.unit.as_deref()),
            (
                VarType::Real,
                Causality::Input,
                Variability::Continuous,
                Some("MU")
            )
        );
        let psi = info.variable("psi").unwrap();
        assert_eq!(
            (psi.causality, psi.initial, psi.unit.as_deref()),
            (Causality::Output, Some(Initial::Calculated), Some("rad"))
        );
        // Table II start value.
        let a_psi = info.variable("a_psi").unwrap();
        assert_eq!(
            (a_psi.causality, a_psi.variability),
            (Causality::Parameter, Variability::Fixed)
        );
        assert_eq!(
            a_psi.start.as_deref().map(|s| s.parse::<f64>().unwrap()),
            Some(0.005435)
        );
    });
}

fn attr_of_root(xml: &str, key: &str) -> String {
    let root = &xml[xml.find("<fmiModelDescription").unwrap()..];
    let start = root.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
    root[start..start + root[start..].find('"').unwrap()].to_string()
}

/// Runs `secs` seconds in steps of `h` with constant `(u1, u2)`, from step index `from`.
fn hold(
    u: &mut dyn CoSimUnit,
    inputs: [u32; 2],
    values: [f64; 2],
    h: f64,
    from: usize,
    steps: usize,
) {
    u.set_real(&inputs, &values).unwrap();
    for i in from..from + steps {
        u.do_step(i as f64 * h, h).unwrap();
    }
}

fn angles(u: &mut dyn CoSimUnit, vrs: [u32; 2]) -> [f64; 2] {
    let mut v = [f64::NAN; 2];
    u.get_real(&vrs, &mut v).unwrap();
    v
}

#[test]
#[ignore = "needs dist/CE150Plant.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn plant_at_rest_stays_on_the_lower_stop() {
    with_plant(|fmu| {
        let (inputs, outputs) = (
            [vr(fmu, "u1"), vr(fmu, "u2")],
            [vr(fmu, "psi"), vr(fmu, "phi")],
        );
        let mut u = start(fmu, "rest", Interface::CoSimulation);
        assert!(
            (angles(&mut *u, outputs)[0] + 45.0 * DEG).abs() < 1e-12,
            "starts at -45°"
        );
        hold(&mut *u, inputs, [0.0, 0.0], 0.01, 0, 200);
        let [psi, phi] = angles(&mut *u, outputs);
        // Gravity presses the body onto the stop; nothing drives the azimuth.
        assert!((psi + 45.0 * DEG).abs() < 1e-9, "psi = {} deg", psi / DEG);
        assert!(phi.abs() < 1e-12, "phi = {} deg", phi / DEG);
        u.terminate().unwrap();
    });
}

#[test]
#[ignore = "needs dist/CE150Plant.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn plant_lifts_off_with_constant_main_motor_input() {
    with_plant(|fmu| {
        let (inputs, outputs) = (
            [vr(fmu, "u1"), vr(fmu, "u2")],
            [vr(fmu, "psi"), vr(fmu, "phi")],
        );
        let mut u = start(fmu, "lift", Interface::CoSimulation);
        // u1 = 0.7: τ1 = 0.047·0.49 + 0.089·0.7 ≈ 0.085 N·m exceeds the largest gravity torque
        // τ_g = 0.071 N·m, so the body rises off the lower stop (and no level holds it).
        hold(&mut *u, inputs, [0.7, 0.0], 0.01, 0, 100);
        let psi_1s = angles(&mut *u, outputs)[0];
        assert!(psi_1s > -44.0 * DEG, "psi(1 s) = {} deg", psi_1s / DEG);
        hold(&mut *u, inputs, [0.7, 0.0], 0.01, 100, 400);
        let psi_5s = angles(&mut *u, outputs)[0];
        assert!(
            psi_5s > psi_1s && psi_5s > 0.0,
            "psi(5 s) = {} deg",
            psi_5s / DEG
        );
        assert!(
            psi_5s <= 45.0 * DEG + 1e-9,
            "the upper stop holds: {} deg",
            psi_5s / DEG
        );
    });
}

#[test]
#[ignore = "needs dist/CE150Plant.fmu (cargo xtask fmus); cargo xtask test runs it"]
fn model_exchange_and_co_simulation_agree_within_a_hundredth_degree() {
    with_plant(|fmu| {
        let (inputs, outputs) = (
            [vr(fmu, "u1"), vr(fmu, "u2")],
            [vr(fmu, "psi"), vr(fmu, "phi")],
        );
        let mut cs = start(fmu, "cs", Interface::CoSimulation);
        let h = 0.01;
        // Steps up to the communication step: the adaptive solver, not a 1 ms grid like CS's.
        let opts = UnitOptions {
            max_solver_step: Some(h),
            ..Default::default()
        };
        let mut me = start_with(fmu, "me", Interface::ModelExchange, &opts);
        let mut worst = [0.0f64; 2];
        // Lift-off, hover near ψ ≈ -27°, then a step of both inputs.
        let schedule = [([0.55, 0.05], 300), ([0.6, -0.05], 300)];
        let mut i = 0;
        for (values, steps) in schedule {
            cs.set_real(&inputs, &values).unwrap();
            me.set_real(&inputs, &values).unwrap();
            for _ in 0..steps {
                cs.do_step(i as f64 * h, h).unwrap();
                me.do_step(i as f64 * h, h).unwrap();
                i += 1;
                let (a, b) = (angles(&mut *cs, outputs), angles(&mut *me, outputs));
                for k in 0..2 {
                    worst[k] = worst[k].max((a[k] - b[k]).abs());
                }
            }
        }
        let final_psi = angles(&mut *cs, outputs)[0];
        assert!(
            final_psi > -40.0 * DEG,
            "the run left the stop: psi = {} deg",
            final_psi / DEG
        );
        let [psi_me, phi_me] = angles(&mut *me, outputs);
        eprintln!(
            "t = 6 s: ME psi {:.4} deg, phi {:.4} deg; max |ME - CS|: psi {:.2e} deg, phi {:.2e} deg",
            psi_me / DEG,
            phi_me / DEG,
            worst[0] / DEG,
            worst[1] / DEG
        );
        assert!(
            worst[0] < 0.01 * DEG && worst[1] < 0.01 * DEG,
            "psi {} deg, phi {} deg",
            worst[0] / DEG,
            worst[1] / DEG
        );
    });
}
