//! The FMI 3.0 importer against the project's FMI 3.0 archives (`dist/fmi3/*.fmu`, from
//! `cargo xtask fmus`), with the FMI 2.0 archives of the same models as the independent
//! expectation: one plain-Rust model behind both bindings, so the same inputs must give the
//! same outputs, bit for bit in Co-Simulation and through the master's one solver in Model
//! Exchange. `#[ignore]`d for a plain `cargo test`, as the other archive tests are.

use std::path::{Path, PathBuf};

use fmi_import::{CoSimUnit, Fmu, Interface, UnitOptions, VarType};

fn dist(rel: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../dist")
        .join(rel);
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmus`",
        p.display()
    );
    p
}

fn vrs(fmu: &Fmu, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| fmu.info().variable(n).unwrap_or_else(|| panic!("{n}")).vr)
        .collect()
}

/// Runs the plant open loop for `steps` of `h` with a staircase on both motors, returning
/// `[psi, phi, psi_dot, phi_dot]` after every step.
fn run_plant(fmu: &Fmu, interface: Interface, steps: usize, h: f64) -> Vec<[f64; 4]> {
    let mut u: Box<dyn CoSimUnit> = fmu
        .instantiate("plant", interface, &UnitOptions::default())
        .unwrap();
    let inputs = vrs(fmu, &["u1", "u2"]);
    let outputs = vrs(fmu, &["psi", "phi", "psi_dot", "phi_dot"]);
    u.setup_experiment(0.0, Some(steps as f64 * h), None)
        .unwrap();
    u.enter_initialization().unwrap();
    u.exit_initialization().unwrap();
    let mut out = Vec::with_capacity(steps);
    for i in 0..steps {
        let t = i as f64 * h;
        let (u1, u2) = match i * 4 / steps {
            0 => (0.6, 0.0),
            1 => (0.9, 0.3),
            2 => (0.2, -0.4),
            _ => (0.0, 0.0),
        };
        u.set_real(&inputs, &[u1, u2]).unwrap();
        u.do_step(t, h).unwrap();
        let mut y = [0.0; 4];
        u.get_real(&outputs, &mut y).unwrap();
        out.push(y);
    }
    u.terminate().unwrap();
    out
}

#[test]
#[ignore = "needs dist/fmi3/CE150Plant.fmu (cargo xtask fmus)"]
fn the_fmi3_plant_in_co_simulation_equals_the_fmi2_one_bit_for_bit() {
    let v2 = Fmu::load(dist("CE150Plant.fmu")).unwrap();
    let v3 = Fmu::load(dist("fmi3/CE150Plant.fmu")).unwrap();
    assert_eq!(v3.info().fmi_version, "3.0");
    assert!(v3.fmi3_description().is_some() && v2.fmi3_description().is_none());
    let a = run_plant(&v2, Interface::CoSimulation, 2000, 0.005);
    let b = run_plant(&v3, Interface::CoSimulation, 2000, 0.005);
    // the plant moved: the comparison is not of two resting states
    assert!(a.iter().any(|y| y[0].abs() > 0.1), "{:?}", a.last());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(
            x.map(f64::to_bits),
            y.map(f64::to_bits),
            "step {i}: {x:?} vs {y:?}"
        );
    }
}

#[test]
#[ignore = "needs dist/fmi3/CE150Plant.fmu (cargo xtask fmus)"]
fn the_fmi3_plant_in_model_exchange_equals_the_fmi2_one_through_the_same_solver() {
    let v2 = Fmu::load(dist("CE150Plant.fmu")).unwrap();
    let v3 = Fmu::load(dist("fmi3/CE150Plant.fmu")).unwrap();
    assert_eq!(v3.info().n_states, v2.info().n_states);
    assert_eq!(v3.info().n_event_indicators, v2.info().n_event_indicators);
    let a = run_plant(&v2, Interface::ModelExchange, 1000, 0.01);
    let b = run_plant(&v3, Interface::ModelExchange, 1000, 0.01);
    assert!(a.iter().any(|y| y[0].abs() > 0.1));
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(
            x.map(f64::to_bits),
            y.map(f64::to_bits),
            "step {i}: {x:?} vs {y:?}"
        );
    }
}

#[test]
#[ignore = "needs dist/fmi3/DOBController.fmu (cargo xtask fmus)"]
fn the_fmi3_controller_equals_the_fmi2_one_with_every_value_kind() {
    let v2 = Fmu::load(dist("DOBController.fmu")).unwrap();
    let v3 = Fmu::load(dist("fmi3/DOBController.fmu")).unwrap();
    // the same variables by name and master type, other value references (FMI 3.0 makes
    // them unique across types)
    for v in &v2.info().variables {
        let w = v3
            .info()
            .variable(&v.name)
            .unwrap_or_else(|| panic!("{}", v.name));
        assert_eq!((w.ty, w.causality), (v.ty, v.causality), "{}", v.name);
    }
    let run = |fmu: &Fmu| {
        let mut u = fmu
            .instantiate("ctl", Interface::CoSimulation, &UnitOptions::default())
            .unwrap();
        let info = fmu.info().clone();
        let reals: Vec<&fmi_import::VarInfo> = info
            .variables
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == fmi_import::Causality::Input)
            .collect();
        let outs: Vec<u32> = info
            .variables
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == fmi_import::Causality::Output)
            .map(|v| v.vr)
            .collect();
        let ints: Vec<u32> = info
            .variables
            .iter()
            .filter(|v| v.ty.access() == VarType::Integer)
            .map(|v| v.vr)
            .collect();
        let bools: Vec<u32> = info
            .variables
            .iter()
            .filter(|v| v.ty == VarType::Boolean)
            .map(|v| v.vr)
            .collect();
        u.setup_experiment(0.0, None, None).unwrap();
        u.enter_initialization().unwrap();
        u.exit_initialization().unwrap();
        let in_vrs: Vec<u32> = reals.iter().map(|v| v.vr).collect();
        let mut trace = Vec::new();
        for i in 0..500 {
            let t = i as f64 * 0.01;
            let x: Vec<f64> = (0..in_vrs.len())
                .map(|k| (t * (k + 1) as f64).sin() * 0.3)
                .collect();
            u.set_real(&in_vrs, &x).unwrap();
            u.do_step(t, 0.01).unwrap();
            let mut y = vec![0.0; outs.len()];
            u.get_real(&outs, &mut y).unwrap();
            let mut n = vec![0; ints.len()];
            u.get_integer(&ints, &mut n).unwrap();
            let mut b = vec![false; bools.len()];
            u.get_boolean(&bools, &mut b).unwrap();
            trace.push((y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), n, b));
        }
        trace
    };
    let a = run(&v2);
    let b = run(&v3);
    assert!(
        a.iter()
            .any(|(y, _, _)| y.iter().any(|&v| f64::from_bits(v) != 0.0))
    );
    assert_eq!(a, b);
}

#[test]
#[ignore = "needs dist/fmi3/CE150Plant.fmu (cargo xtask fmus)"]
fn unknown_references_and_wrong_lengths_are_refused_naming_them() {
    let v3 = Fmu::load(dist("fmi3/CE150Plant.fmu")).unwrap();
    let mut u = v3
        .instantiate("plant", Interface::CoSimulation, &UnitOptions::default())
        .unwrap();
    u.setup_experiment(0.0, None, None).unwrap();
    u.enter_initialization().unwrap();
    let e = u.set_real(&[123_456], &[1.0]).unwrap_err();
    assert!(
        e.message
            .contains("no Real variable has value reference 123456"),
        "{e}"
    );
    let e = u.set_real(&[0, 1], &[1.0]).unwrap_err();
    assert!(e.message.contains("2 value references but 1 values"), "{e}");
    let e = u.get_integer(&vrs(&v3, &["psi"]), &mut [0]).unwrap_err();
    assert!(e.message.contains("no Integer variable"), "{e}");
    u.exit_initialization().unwrap();
    let e = u.do_step(0.0, -1.0).unwrap_err();
    assert!(e.message.contains("not a finite step"), "{e}");
}
