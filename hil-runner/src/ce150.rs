//! The built-in CE 150 loop: the plant and controller FMUs wired as in the paper, the
//! paper scenario as sources, the recorded columns, and the `compare` variations
//! (controller modes, the paper's gains, plant-parameter mismatch).
//!
//! Column names are `instance.variable` (`plant.psi`, `controller.u1`); the master's
//! sources keep their plain names (`psi_ref`, `d_psi`).

use crate::config::{
    AxisEntry, Config, ConnectionEntry, FmuEntry, InterfaceKind, MotorEntry, SignalEntry,
};
use crate::scenario;
use std::path::{Path, PathBuf};

/// File of the plant FMU that `cargo xtask fmus` packs into `dist/`.
pub const PLANT_FILE: &str = "CE150Plant.fmu";
/// File of the controller FMU that `cargo xtask fmus` packs into `dist/`.
pub const CONTROLLER_FILE: &str = "DOBController.fmu";
/// Environment variable naming the directory of the default FMUs.
pub const FMU_DIR_ENV: &str = "CE150_FMU_DIR";

/// Where a default FMU is looked for: in `$CE150_FMU_DIR` when set; else in `dist/` of the
/// working directory when it is there; else in `dist/` of the repository this program was
/// built from (so the commands work from any directory of a checkout, or outside it).
pub fn default_fmu(file: &str) -> PathBuf {
    if let Some(dir) = std::env::var_os(FMU_DIR_ENV) {
        return PathBuf::from(dir).join(file);
    }
    let here = Path::new("dist").join(file);
    if here.is_file() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or(here.clone(), |repo| repo.join("dist").join(file))
}

/// The controller parameter that selects the mode.
pub const MODE_VARIABLE: &str = "controller.mode";

/// Controller modes of the `mode` parameter, in `compare` order.
pub const MODES: [(&str, i64); 3] = [("dob", 1), ("pd", 2), ("pid", 3)];

/// The paper's pure law (`ControllerParams::paper()`: the published k, k1, l1, l2 per axis —
/// elevation 4, 6, 0.6, 1.7; azimuth 5, 20, 1.2, 1.7 — and every remedy of the default tuning
/// off), as the controller parameters that differ from the FMU's defaults.
pub fn paper_preset() -> Vec<(&'static str, f64)> {
    use dob_control::ControllerParams;
    let default = ControllerParams::default().named_values();
    ControllerParams::paper()
        .named_values()
        .into_iter()
        .zip(default)
        .filter(|((_, p), (_, d))| p != d)
        .map(|(p, _)| p)
        .collect()
}

/// Plant parameters scaled by `--mismatch` so the controller's nominal model is wrong.
pub const MISMATCH_PARAMS: [&str; 7] = [
    "a_psi", "a_phi", "tau_g", "B_psi", "B_phi", "C_psi", "C_phi",
];

/// Recorded columns after `time`; the built-in loop drops (with a warning) those an FMU lacks.
pub const RECORD: [&str; 20] = [
    "psi_ref",
    "phi_ref",
    "d_psi",
    "d_phi",
    "plant.psi",
    "plant.phi",
    "plant.psi_dot",
    "plant.phi_dot",
    "plant.omega1",
    "plant.omega2",
    "controller.u1",
    "controller.u2",
    "controller.tau_psi",
    "controller.tau_phi",
    "controller.tau_dis_hat_psi",
    "controller.tau_dis_hat_phi",
    "controller.e_psi",
    "controller.e_phi",
    "controller.y_ref_psi",
    "controller.y_ref_phi",
];

/// The label of a controller mode value.
pub fn mode_label(mode: i64) -> Option<&'static str> {
    MODES.iter().find(|(_, v)| *v == mode).map(|(n, _)| *n)
}

/// The built-in experiment: CE 150 loop on the paper scenario.
pub fn paper_config(plant: &Path, controller: &Path, interface: InterfaceKind) -> Config {
    let sc = scenario::paper();
    let mut fmus = std::collections::BTreeMap::new();
    fmus.insert(
        "plant".to_string(),
        FmuEntry {
            path: plant.to_path_buf(),
            interface,
        },
    );
    fmus.insert(
        "controller".to_string(),
        FmuEntry {
            path: controller.to_path_buf(),
            interface: InterfaceKind::Cs,
        },
    );
    let conn = |from: &str, to: &str| ConnectionEntry {
        from: from.into(),
        to: to.into(),
    };
    Config {
        scenario: sc.name.clone(),
        mode: None,
        stop_time: Some(sc.stop_time),
        step: Some(sc.step),
        start_time: Some(0.0),
        tolerance: None,
        order: "gauss-seidel".into(),
        sequence: vec!["controller".into(), "plant".into()],
        fmus,
        connections: vec![
            conn("controller.u1", "plant.u1"),
            conn("controller.u2", "plant.u2"),
            conn("plant.psi", "controller.psi"),
            conn("plant.phi", "controller.phi"),
        ],
        start: Default::default(),
        scale: Default::default(),
        signals: sc
            .sources
            .iter()
            .map(|s| SignalEntry {
                name: s.name.clone(),
                to: s.targets.clone(),
                times: s.signal.times().to_vec(),
                values: s.signal.values().to_vec(),
                unit: None,
                interpolation: Default::default(),
            })
            .collect(),
        record: Some(RECORD.iter().map(|s| s.to_string()).collect()),
        record_optional: true,
        events: Vec::new(),
        axes: vec![
            AxisEntry {
                name: "psi".into(),
                output: "plant.psi".into(),
                reference: "psi_ref".into(),
                unit: Some("rad".into()),
                min_segment_s: None,
            },
            AxisEntry {
                name: "phi".into(),
                output: "plant.phi".into(),
                reference: "phi_ref".into(),
                unit: Some("rad".into()),
                min_segment_s: None,
            },
        ],
        motors: vec![
            MotorEntry {
                name: "u1".into(),
                signal: "controller.u1".into(),
            },
            MotorEntry {
                name: "u2".into(),
                signal: "controller.u2".into(),
            },
        ],
    }
}

/// Sets the controller to the paper's pure law.
pub fn apply_paper_preset(cfg: &mut Config) {
    for (name, v) in paper_preset() {
        cfg.start
            .insert(format!("controller.{name}"), toml::Value::Float(v));
    }
}

/// Scales the mismatch parameters of the plant by (1 + fraction).
pub fn apply_mismatch(cfg: &mut Config, fraction: f64) {
    for name in MISMATCH_PARAMS {
        cfg.scale.insert(format!("plant.{name}"), 1.0 + fraction);
    }
}

/// Selects a controller mode.
pub fn set_mode(cfg: &mut Config, label: &str, value: i64) {
    cfg.start
        .insert(MODE_VARIABLE.into(), toml::Value::Integer(value));
    cfg.mode = Some(label.into());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::StartValue;

    #[test]
    fn built_in_loop_wiring_and_scenario() {
        let c = paper_config(Path::new("p.fmu"), Path::new("c.fmu"), InterfaceKind::Me);
        assert_eq!(c.fmus["plant"].interface, InterfaceKind::Me);
        assert_eq!(c.fmus["controller"].interface, InterfaceKind::Cs);
        let pairs: Vec<(&str, &str)> = c
            .connections
            .iter()
            .map(|c| (c.from.as_str(), c.to.as_str()))
            .collect();
        for want in [
            ("controller.u1", "plant.u1"),
            ("controller.u2", "plant.u2"),
            ("plant.psi", "controller.psi"),
            ("plant.phi", "controller.phi"),
        ] {
            assert!(pairs.contains(&want), "missing {want:?}");
        }
        assert_eq!(c.sequence[0], "controller", "controller first");
        let src = c.sources().unwrap();
        let psi = src.iter().find(|s| s.name == "psi_ref").unwrap();
        assert_eq!(psi.targets, vec!["controller.psi_ref"]);
        assert!((psi.signal.value(20.0) - 10f64.to_radians()).abs() < 1e-15);
        assert_eq!((c.stop_time, c.step), (Some(60.0), Some(0.001)));
    }

    #[test]
    fn compare_variations() {
        let mut c = paper_config(Path::new("p"), Path::new("c"), InterfaceKind::Cs);
        apply_paper_preset(&mut c);
        apply_mismatch(&mut c, 0.3);
        set_mode(&mut c, "pd", 2);
        let starts = c.start_values().unwrap();
        assert!(starts.contains(&("controller.k1_phi".into(), StartValue::Real(20.0))));
        assert!(starts.contains(&("controller.l1_psi".into(), StartValue::Real(0.6))));
        assert!(starts.contains(&("controller.mode".into(), StartValue::Integer(2))));
        assert_eq!(c.scale.len(), 7);
        assert!((c.scale["plant.tau_g"] - 1.3).abs() < 1e-15);
        assert_eq!(c.mode.as_deref(), Some("pd"));
        assert_eq!(mode_label(3), Some("pid"));
        assert_eq!(mode_label(9), None);
    }
}
