//! Units from FMU files: each `[fmus.NAME]` entry loaded through `fmi-import` (or, with
//! `isolate`, in a process of its own), with a message that names the instance and says what to
//! do when its file is missing.

use crate::config::{FmuEntry, InterfaceKind};
use crate::fmi::{CoSimUnit, Fmu, Interface, UnitOptions};
use crate::run::UnitLoader;
use anyhow::{Context, Result, bail};
use cosim::system::StartValue;
use std::path::{Path, PathBuf};

/// Where an experiment's FMU paths came from: what to suggest when one is missing.
#[derive(Debug, Clone, PartialEq)]
pub enum PathOrigin {
    /// The built-in loop: the defaults or `--plant` / `--controller`.
    BuiltIn,
    /// `[fmus.NAME] path` of this experiment file.
    Config(PathBuf),
    /// Given on the command line as it is.
    Given,
}

/// Loads the FMU of `instance`, naming the path once and what to do when it is missing.
pub fn load_fmu(instance: &str, path: &Path, origin: &PathOrigin) -> Result<Fmu> {
    if !path.exists() {
        let hint = match origin {
            PathOrigin::BuiltIn => format!(
                "build the project's FMUs with `cargo xtask fmus`, or give one with --{instance}"
            ),
            PathOrigin::Given => "as given on the command line".to_string(),
            PathOrigin::Config(file) => format!(
                "the path of [fmus.{instance}] in {}, taken relative to that file",
                file.display()
            ),
        };
        bail!(
            "instance '{instance}': {} does not exist ({hint})",
            path.display()
        );
    }
    Fmu::load(path).map_err(|e| anyhow::anyhow!("instance '{instance}': {e}"))
}

/// Loads units from FMU files through `fmi-import`.
#[derive(Debug, Clone)]
pub struct FmuLoader {
    /// The master's tolerance for ME units.
    pub tolerance: Option<f64>,
    /// Where the paths came from (what to suggest when one is missing).
    pub origin: PathOrigin,
    /// Each FMU in a process of its own (`--isolate`).
    pub isolate: bool,
}

impl FmuLoader {
    /// Loads the FMUs of an experiment whose paths came from `origin`, in this process.
    pub fn new(origin: PathOrigin) -> FmuLoader {
        FmuLoader {
            tolerance: None,
            origin,
            isolate: false,
        }
    }
}

impl UnitLoader for FmuLoader {
    fn load(&mut self, instance: &str, entry: &FmuEntry) -> Result<Box<dyn CoSimUnit>> {
        if self.isolate {
            if !entry.path.exists() {
                load_fmu(instance, &entry.path, &self.origin)?; // names the missing path
            }
            let interface = match entry.interface {
                InterfaceKind::Cs => Interface::CoSimulation,
                InterfaceKind::Me => Interface::ModelExchange,
            };
            let opts = UnitOptions {
                tolerance: self.tolerance,
                ..UnitOptions::default()
            };
            return Ok(Box::new(crate::isolate::IsolatedUnit::spawn(
                &entry.path,
                instance,
                interface,
                &opts,
            )?));
        }
        let fmu = load_fmu(instance, &entry.path, &self.origin)?;
        instantiate(&fmu, instance, entry, self.tolerance)
    }
}

/// A unit of `fmu` as `entry` asks (its interface), with the master's tolerance; the FMU's
/// debug logging follows the `fmu` log target.
pub fn instantiate(
    fmu: &Fmu,
    instance: &str,
    entry: &FmuEntry,
    tolerance: Option<f64>,
) -> Result<Box<dyn CoSimUnit>> {
    let interface = match entry.interface {
        InterfaceKind::Cs => Interface::CoSimulation,
        InterfaceKind::Me => Interface::ModelExchange,
    };
    let opts = UnitOptions {
        logging_on: log::log_enabled!(target: "fmu", log::Level::Debug),
        tolerance,
        max_solver_step: None,
    };
    fmu.instantiate(instance, interface, &opts)
        .map_err(|e| anyhow::anyhow!("instance '{instance}': {e}"))
}

/// A parameter file (`--params`): a TOML `[start]` table of `"instance.variable" = value`, as
/// `identify` writes one.
pub fn read_params(path: &Path) -> Result<Vec<(String, StartValue)>> {
    let text = cosim::file::read_text(path, cosim::file::SETTINGS_LIMIT)
        .with_context(|| format!("reading parameter file {}", path.display()))?;
    let table: toml::Table = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("parameter file {}: {e}", path.display()))?;
    let at = |m: String| anyhow::anyhow!("parameter file {}: {m}", path.display());
    if let Some(k) = table.keys().find(|k| *k != "start") {
        return Err(at(format!(
            "unknown table or key '{k}' (only [start] is read)"
        )));
    }
    let Some(toml::Value::Table(start)) = table.get("start") else {
        return Err(at("no [start] table".into()));
    };
    start
        .iter()
        .map(|(k, v)| {
            if !k.contains('.') {
                return Err(at(format!("'{k}' is not instance.variable")));
            }
            crate::config::start_value(k, v)
                .map(|v| (k.clone(), v))
                .map_err(|e| at(e.to_string()))
        })
        .collect()
}
