//! Units from FMU files: each `[fmus.NAME]` entry loaded through `fmi-import` (or, with
//! `isolate`, in a process of its own), with a message that names the instance and says what to
//! do when its file is missing.

use crate::config::{FmuEntry, InterfaceKind};
use crate::fmi::{CallLog, CoSimUnit, Fmu, Interface, MeSolver, UnitOptions};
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
    /// The ME solver, debug logging and FMI call log of every unit.
    pub calls: CallSettings,
}

/// How every unit of a run is integrated and logged: `simulate`'s `--solver`,
/// `--debug-logging` and `--fmi-logging`.
#[derive(Debug, Clone, Default)]
pub struct CallSettings {
    /// The master's solver of Model Exchange units.
    pub solver: MeSolver,
    /// Every category of every FMU on, and each message the logger callback receives printed
    /// on standard error.
    pub debug_logging: bool,
    /// Every FMI call of every unit written here.
    pub call_log: Option<CallLogTarget>,
    /// The open log, shared by the units this process loads (opened at the first).
    open: Option<CallLog>,
}

/// Where the FMI call log goes.
#[derive(Debug, Clone, PartialEq)]
pub enum CallLogTarget {
    /// Standard error, as FMPy prints it (its lines prefixed `[FMI]` there, the instance here).
    Stderr,
    /// A file, written anew by each run.
    File(PathBuf),
}

impl CallLogTarget {
    /// The worker's command-line form of it (`-` for standard error).
    pub fn arg(&self) -> std::ffi::OsString {
        match self {
            CallLogTarget::Stderr => "-".into(),
            CallLogTarget::File(p) => p.clone().into_os_string(),
        }
    }

    /// The target that [`CallLogTarget::arg`] wrote.
    pub fn from_arg(arg: &Path) -> CallLogTarget {
        if arg == Path::new("-") {
            CallLogTarget::Stderr
        } else {
            CallLogTarget::File(arg.to_owned())
        }
    }

    /// Opens the log: a file is truncated unless `append` (a worker process of `--isolate`
    /// appends to the file its master created).
    pub fn open(&self, append: bool) -> Result<CallLog> {
        match self {
            CallLogTarget::Stderr => Ok(CallLog::new(std::io::stderr())),
            CallLogTarget::File(path) => {
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir)
                        .with_context(|| format!("creating {}", dir.display()))?;
                }
                let file = std::fs::OpenOptions::new()
                    .create(true)
                    .write(true)
                    .append(append)
                    .truncate(!append)
                    .open(path)
                    .with_context(|| format!("opening the FMI call log {}", path.display()))?;
                Ok(CallLog::new(file))
            }
        }
    }
}

impl CallSettings {
    /// These settings, the log not opened yet.
    pub fn new(
        solver: MeSolver,
        debug_logging: bool,
        call_log: Option<CallLogTarget>,
    ) -> CallSettings {
        CallSettings {
            solver,
            debug_logging,
            call_log,
            open: None,
        }
    }

    /// The unit options these give, with the master's `tolerance`; the call log opened (and a
    /// file truncated) at the first call.
    pub fn unit_options(&mut self, tolerance: Option<f64>) -> Result<UnitOptions> {
        if self.open.is_none()
            && let Some(target) = &self.call_log
        {
            self.open = Some(target.open(false)?);
        }
        Ok(UnitOptions {
            logging_on: log::log_enabled!(target: "fmu", log::Level::Debug),
            debug_logging: self.debug_logging,
            tolerance,
            max_solver_step: None,
            solver: self.solver,
            call_log: self.open.clone(),
        })
    }
}

impl FmuLoader {
    /// Loads the FMUs of an experiment whose paths came from `origin`, in this process.
    pub fn new(origin: PathOrigin) -> FmuLoader {
        FmuLoader {
            tolerance: None,
            origin,
            isolate: false,
            calls: CallSettings::default(),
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
            if self.calls.call_log.is_some() {
                // The file created (truncated) here, appended to by the workers.
                self.calls.unit_options(None)?;
            }
            return Ok(Box::new(crate::isolate::IsolatedUnit::spawn(
                &entry.path,
                instance,
                interface,
                self.tolerance,
                &self.calls,
            )?));
        }
        let fmu = load_fmu(instance, &entry.path, &self.origin)?;
        let opts = self.calls.unit_options(self.tolerance)?;
        instantiate_with(&fmu, instance, entry, &opts)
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
    let opts = UnitOptions {
        logging_on: log::log_enabled!(target: "fmu", log::Level::Debug),
        tolerance,
        ..UnitOptions::default()
    };
    instantiate_with(fmu, instance, entry, &opts)
}

/// A unit of `fmu` as `entry` asks (its interface), with these options.
pub fn instantiate_with(
    fmu: &Fmu,
    instance: &str,
    entry: &FmuEntry,
    opts: &UnitOptions,
) -> Result<Box<dyn CoSimUnit>> {
    let interface = match entry.interface {
        InterfaceKind::Cs => Interface::CoSimulation,
        InterfaceKind::Me => Interface::ModelExchange,
    };
    fmu.instantiate(instance, interface, opts)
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
