//! The built-in CE 150 loop, as data: the paper's experiment (`examples/paper.toml`: the
//! FMUs wired as in the paper, the scenario as signals, the recorded columns, the controller
//! modes) and the paper's gains (`examples/preset-paper.toml`), both built into the program,
//! plus the plant-parameter mismatch of `compare`.
//!
//! Column names are `instance.variable` (`plant.psi`, `controller.u1`); the master's
//! sources keep their plain names (`psi_ref`, `d_psi`).

use crate::config::{Config, FmuEntry, InterfaceKind};
use std::path::{Path, PathBuf};

/// File of the plant FMU that `cargo xtask fmus` packs into `dist/`.
pub const PLANT_FILE: &str = "CE150Plant.fmu";
/// File of the controller FMU that `cargo xtask fmus` packs into `dist/`.
pub const CONTROLLER_FILE: &str = "DOBController.fmu";
/// Environment variable naming the directory of the default FMUs.
pub const FMU_DIR_ENV: &str = "CE150_FMU_DIR";

/// Where a default FMU is looked for: in `$CE150_FMU_DIR` when set; else in `dist/` of the
/// working directory when it is there; else in `dist/` of the checkout this program runs from
/// (`<checkout>/target/<profile>/hil-runner`), so the commands work from any directory of a
/// checkout. Not the checkout it was built in: a binary copied elsewhere finds no stale FMUs.
pub fn default_fmu(file: &str) -> PathBuf {
    if let Some(dir) = std::env::var_os(FMU_DIR_ENV) {
        return PathBuf::from(dir).join(file);
    }
    let here = Path::new("dist").join(file);
    if here.is_file() {
        return here;
    }
    let exe = std::env::current_exe().ok();
    exe.iter()
        .flat_map(|e| e.ancestors().skip(1).take(4))
        .map(|dir| dir.join("dist").join(file))
        .find(|p| p.is_file())
        .unwrap_or(here)
}

/// The paper's experiment, as shipped in `examples/paper.toml`.
pub const PAPER_TOML: &str = include_str!("../../examples/paper.toml");
/// The paper's pure control law (`--preset paper`), as shipped in `examples/preset-paper.toml`.
pub const PAPER_PRESET_TOML: &str = include_str!("../../examples/preset-paper.toml");

/// Plant parameters scaled by `--mismatch` so the controller's nominal model is wrong.
pub const MISMATCH_PARAMS: [&str; 7] = [
    "a_psi", "a_phi", "tau_g", "B_psi", "B_phi", "C_psi", "C_phi",
];

/// The built-in experiment: the paper's (`examples/paper.toml`) with these FMUs; the plant
/// through `interface`. Columns the FMUs lack are dropped with a warning.
pub fn paper_config(plant: &Path, controller: &Path, interface: InterfaceKind) -> Config {
    let mut cfg = Config::from_toml(PAPER_TOML, "examples/paper.toml")
        .expect("the built-in experiment is valid (tested)");
    cfg.fmus.insert(
        "plant".to_string(),
        FmuEntry {
            path: plant.to_path_buf(),
            interface,
        },
    );
    cfg.fmus.insert(
        "controller".to_string(),
        FmuEntry {
            path: controller.to_path_buf(),
            interface: InterfaceKind::Cs,
        },
    );
    cfg.record_optional = true;
    cfg
}

/// Sets the controller to the paper's pure law (`examples/preset-paper.toml`).
pub fn apply_paper_preset(cfg: &mut Config) {
    let preset: toml::Table =
        toml::from_str(PAPER_PRESET_TOML).expect("the built-in preset is valid (tested)");
    if let Some(toml::Value::Table(start)) = preset.get("start") {
        for (name, v) in start {
            cfg.start.insert(name.clone(), v.clone());
        }
    }
}

/// Scales the mismatch parameters of the plant by (1 + fraction).
pub fn apply_mismatch(cfg: &mut Config, fraction: f64) {
    for name in MISMATCH_PARAMS {
        cfg.scale.insert(format!("plant.{name}"), 1.0 + fraction);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::system::StartValue;

    #[test]
    fn built_in_loop_wiring_and_scenario() {
        let c = paper_config(Path::new("p.fmu"), Path::new("c.fmu"), InterfaceKind::Me);
        assert_eq!(c.fmus["plant"].interface, InterfaceKind::Me);
        assert_eq!(c.fmus["controller"].interface, InterfaceKind::Cs);
        assert_eq!(c.fmus["plant"].path, Path::new("p.fmu"));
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
        assert_eq!((c.stop_time, c.step), (Some(60.0), Some(0.001)));
        assert!(c.is_built_in());
    }

    #[test]
    fn the_shipped_experiment_is_the_papers_scenario() {
        // The file's signals, read through its units, against the scenario written in code.
        let c = paper_config(Path::new("p"), Path::new("c"), InterfaceKind::Cs);
        let shipped = c.sources().unwrap();
        let paper = crate::scenario::paper();
        assert_eq!(shipped.len(), paper.sources.len());
        for (a, b) in shipped.iter().zip(&paper.sources) {
            assert_eq!((&a.name, &a.targets), (&b.name, &b.targets));
            assert_eq!(a.signal.times(), b.signal.times(), "{}", a.name);
            assert_eq!(a.signal.values(), b.signal.values(), "{}", a.name);
        }
        assert_eq!(
            (c.stop_time, c.step),
            (Some(paper.stop_time), Some(paper.step))
        );
    }

    #[test]
    fn the_shipped_preset_is_the_controllers_paper_law() {
        use dob_control::ControllerParams;
        // Every parameter in which ControllerParams::paper() differs from the defaults, with
        // its value, and nothing else.
        let default = ControllerParams::default().named_values();
        let want: Vec<(String, StartValue)> = ControllerParams::paper()
            .named_values()
            .into_iter()
            .zip(default)
            .filter(|((_, p), (_, d))| p != d)
            .map(|((n, p), _)| (format!("controller.{n}"), StartValue::Real(p)))
            .collect();
        let mut c = paper_config(Path::new("p"), Path::new("c"), InterfaceKind::Cs);
        apply_paper_preset(&mut c);
        let mut got = c.start_values().unwrap();
        let mut want = want;
        got.sort_by(|a, b| a.0.cmp(&b.0));
        want.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(got, want);
    }

    #[test]
    fn compare_variations() {
        let mut c = paper_config(Path::new("p"), Path::new("c"), InterfaceKind::Cs);
        apply_mismatch(&mut c, 0.3);
        let pd = c.modes[1].clone();
        c.select_mode(&pd).unwrap();
        let starts = c.start_values().unwrap();
        assert!(starts.contains(&("controller.mode".into(), StartValue::Integer(2))));
        assert_eq!(c.scale.len(), 7);
        assert!((c.scale["plant.tau_g"] - 1.3).abs() < 1e-15);
        assert_eq!(c.mode.as_deref(), Some("pd"));
        let labels: Vec<&str> = c.modes.iter().map(|m| m.label.as_str()).collect();
        assert_eq!(labels, ["dob", "pd", "pid"]);
        assert_eq!(c.mode_label(3), Some("pid"));
        assert_eq!(c.mode_label(9), None);
    }
}
