//! Import of FMI 3.0 FMUs, Co-Simulation and Model Exchange, beside the FMI 2.0 importer and
//! behind the same [`CoSimUnit`] interface, so both sit in one system.
//!
//! The master sees an FMI 3.0 model through `fmi_schema::fmi3`'s view: Float32/Float64 as
//! Real, the eight integer types and Enumeration as Integer (a value outside 32 bits is refused
//! naming the variable), Binary as a String of hexadecimal digits, arrays as one entry per
//! element. What this master does not support is refused when the FMU is loaded, before any
//! run, naming the feature and the variable ([`refusal`]): clocks (and the variables they
//! clock), Scheduled Execution as the only interface. It never calls
//! `fmi3GetAdjointDerivative` or `fmi3GetDirectionalDerivative`, never enters configuration
//! mode (structural parameters keep their start values) and instantiates Co-Simulation without
//! event mode, early return or intermediate update, as FMPy does by default.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi_schema::fmi3::{Description, Element, Fmi3Type};

use crate::error::{FmuError, ImportError};
use crate::loaded::Extraction;
use crate::me::MeUnit;
use crate::me_instance::{EventInfo, MeInstance};
use crate::model_info::{ModelInfo, ValueKind, VarType, Variability};
use crate::unit::{CoSimUnit, Interface, StepEnd, UnitOptions};

mod instance;
mod library;

use instance::Raw3;
pub(crate) use library::{Library3, library_relpath};

/// What an FMI 3.0 `Fmu` and all its instances share.
pub(crate) struct Shared3 {
    pub path: PathBuf,
    pub root: PathBuf,
    pub desc: Description,
    /// The master's `(kind, reference)` of every entry of its view: which element it is.
    by_master: HashMap<(ValueKind, u32), Element>,
    // Declared before `_unpacked`: libraries are unloaded before their files are deleted.
    pub cs_lib: Option<Arc<Library3>>,
    pub me_lib: Option<Arc<Library3>>,
    pub _unpacked: Option<Extraction>,
}

impl Shared3 {
    pub fn element(&self, kind: ValueKind, vr: u32) -> Option<Element> {
        self.by_master.get(&(kind, vr)).copied()
    }

    /// The resources folder as FMI 3.0 wants it: a native absolute path with a trailing
    /// separator (not FMI 2.0's URI).
    pub fn resource_path(&self) -> String {
        let dir = self.root.join("resources");
        let dir = std::path::absolute(&dir).unwrap_or(dir);
        let mut s = dir.to_string_lossy().into_owned();
        s.push(std::path::MAIN_SEPARATOR);
        s
    }
}

/// Why this master cannot run the FMU, if it cannot: the feature and the variable named.
pub fn refusal(desc: &Description) -> Option<String> {
    if desc.co_simulation.is_none() && desc.model_exchange.is_none() {
        return Some(
            "Scheduled Execution is not supported by this master, and the FMU offers neither \
             Co-Simulation nor Model Exchange"
                .into(),
        );
    }
    if let Some(v) = desc.variables.iter().find(|v| v.ty == Fmi3Type::Clock) {
        return Some(format!(
            "clocks (variable '{}' is a Clock) are not supported in Co-Simulation or Model \
             Exchange by this master",
            v.name
        ));
    }
    if let Some(v) = desc.variables.iter().find(|v| !v.clocks.is_empty()) {
        return Some(format!(
            "clocked variables ('{}' has clocks=\"...\") are not supported by this master",
            v.name
        ));
    }
    None
}

/// Builds the shared part of an FMI 3.0 FMU from its description, unpacked at `root`.
pub(crate) fn load(
    path: PathBuf,
    root: PathBuf,
    desc: Description,
    unpacked: Option<Extraction>,
) -> Result<Shared3, ImportError> {
    if let Some(feature) = refusal(&desc) {
        return Err(ImportError::UnsupportedFeature {
            path: path.clone(),
            feature,
        });
    }
    let mut by_master = HashMap::new();
    for (v, el) in desc.info.variables.iter().zip(&desc.elements) {
        by_master.insert((v.ty.value_kind(), v.vr), *el);
    }
    let relpath = |id: &str| {
        library_relpath(id).ok_or_else(|| ImportError::LoadLibrary {
            fmu: path.clone(),
            library: PathBuf::from(format!("binaries/?/{id}")),
            reason: format!(
                "FMI 3.0 defines no binaries folder for {}/{}",
                std::env::consts::OS,
                std::env::consts::ARCH
            ),
        })
    };
    let cs_id = desc.info.cs_model_identifier.clone();
    let me_id = desc.info.me_model_identifier.clone();
    let (cs_lib, me_lib) = if cs_id.is_some() && cs_id == me_id {
        let id = cs_id.unwrap_or_default();
        let lib = Arc::new(Library3::load(
            &path,
            &root,
            &relpath(&id)?,
            &desc,
            true,
            true,
        )?);
        (Some(lib.clone()), Some(lib))
    } else {
        let load = |id: Option<String>, cs: bool| -> Result<Option<Arc<Library3>>, ImportError> {
            match id {
                None => Ok(None),
                Some(id) => Ok(Some(Arc::new(Library3::load(
                    &path,
                    &root,
                    &relpath(&id)?,
                    &desc,
                    cs,
                    !cs,
                )?))),
            }
        };
        (load(cs_id, true)?, load(me_id, false)?)
    };
    Ok(Shared3 {
        path,
        root,
        desc,
        by_master,
        cs_lib,
        me_lib,
        _unpacked: unpacked,
    })
}

/// Whether the archive entry `name` is needed to run the FMU (its description, this
/// platform's binaries folder, `resources/`).
pub(crate) fn needed(name: &str, info: &ModelInfo) -> bool {
    let folders: Vec<PathBuf> = [&info.cs_model_identifier, &info.me_model_identifier]
        .into_iter()
        .flatten()
        .filter_map(|id| library_relpath(id))
        .filter_map(|p| p.parent().map(Path::to_owned))
        .collect();
    name == "modelDescription.xml"
        || name.starts_with("resources/")
        || folders
            .iter()
            .any(|f| Path::new(name).parent() == Some(f.as_path()))
}

/// Instantiates `interface` of an FMI 3.0 FMU.
pub(crate) fn instantiate(
    shared: Arc<Shared3>,
    name: &str,
    interface: Interface,
    opts: &UnitOptions,
) -> Result<Box<dyn CoSimUnit + Send>, ImportError> {
    let raw = Raw3::new(shared.clone(), name, interface, opts)?;
    Ok(match interface {
        Interface::CoSimulation => Box::new(Cs3Unit {
            raw,
            tolerance: opts.tolerance,
            warned_events: false,
        }),
        Interface::ModelExchange => {
            let info = &shared.desc.info;
            let continuous_reals = info
                .variables
                .iter()
                .filter(|v| v.ty == VarType::Real && v.variability == Variability::Continuous)
                .map(|v| v.vr)
                .collect();
            Box::new(MeUnit::with_instance(
                raw,
                info.n_states,
                info.n_event_indicators,
                continuous_reals,
                opts,
            ))
        }
    })
}

/// A Co-Simulation FMU as a [`CoSimUnit`].
struct Cs3Unit {
    raw: Raw3,
    tolerance: Option<f64>,
    /// Whether the FMU was already told off for asking for event handling it was not offered.
    warned_events: bool,
}

/// Early returns within one communication step before the master gives up.
const MAX_EARLY_RETURNS: usize = 1000;

impl CoSimUnit for Cs3Unit {
    fn instance_name(&self) -> &str {
        self.raw.name()
    }

    fn info(&self) -> &ModelInfo {
        self.raw.info()
    }

    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        self.raw
            .setup_experiment(tolerance.or(self.tolerance), start, stop);
        Ok(())
    }

    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.raw.enter_initialization_mode()
    }

    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.raw.exit_initialization_mode()
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.raw.set_real(vrs, values)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.raw.get_real(vrs, values)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        self.raw.set_integer(vrs, values)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        self.raw.get_integer(vrs, values)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        self.raw.set_boolean(vrs, values)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        self.raw.get_boolean(vrs, values)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        self.raw.set_string(vrs, values)
    }

    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        self.raw.get_string(vrs, values)
    }

    /// `fmi3DoStep` over `[t, t + h]`: a terminate request ends the run at its
    /// `lastSuccessfulTime`; an early return (which the FMU was not offered, but may do) is
    /// continued from where it returned until `t + h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        const CALL: &str = "fmi3DoStep";
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(self.raw.refuse(
                CALL,
                format!("step [{t}, {t} + {h}] is not a finite step with h > 0"),
            ));
        }
        let end = t + h;
        let mut now = t;
        for _ in 0..MAX_EARLY_RETURNS {
            let (event, terminate, early, last) = self.raw.do_step(now, end - now)?;
            if event && !self.warned_events {
                self.warned_events = true;
                log::warn!(
                    "instance '{}': fmi3DoStep at t = {now} s set eventHandlingNeeded though \
                     the instance was made without event mode; ignored",
                    self.raw.name()
                );
            }
            let in_step = last.is_finite() && last >= now - 1e-9 * h && last <= end + 1e-9 * h;
            if terminate {
                let time = if in_step { last } else { end };
                log::info!(
                    "instance '{}': the FMU asked to end the simulation (terminateSimulation) \
                     at t = {time} s",
                    self.raw.name()
                );
                return Ok(StepEnd::Terminated { time });
            }
            if !early {
                return Ok(StepEnd::Completed);
            }
            if !in_step || last <= now {
                return Err(self.raw.refuse(
                    CALL,
                    format!(
                        "the FMU returned early at lastSuccessfulTime = {last} s, which is not \
                         past the step's start {now} s nor within it (end {end} s)"
                    ),
                ));
            }
            if last >= end {
                return Ok(StepEnd::Completed);
            }
            now = last;
        }
        Err(self.raw.refuse(
            CALL,
            format!("the FMU returned early {MAX_EARLY_RETURNS} times within one step"),
        ))
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.raw.terminate()
    }

    fn can_vary_step(&self) -> bool {
        self.raw.info().cs_variable_step
    }
}

impl MeInstance for Raw3 {
    fn name(&self) -> &str {
        Raw3::name(self)
    }
    fn info(&self) -> &ModelInfo {
        Raw3::info(self)
    }
    fn completed_step_needed(&self) -> bool {
        self.fmu
            .desc
            .model_exchange
            .as_ref()
            .is_some_and(|m| m.needs_completed_integrator_step)
    }
    fn set_message_time(&mut self, t: f64) {
        self.time = Some(t);
    }
    fn refuse(&self, call: &'static str, reason: String) -> FmuError {
        Raw3::refuse(self, call, reason)
    }
    fn step_call(&self) -> &'static str {
        "ModelExchange step"
    }
    fn event_call(&self) -> &'static str {
        "fmi3UpdateDiscreteStates"
    }
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), FmuError> {
        Raw3::setup_experiment(self, tolerance, start, stop);
        Ok(())
    }
    fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        Raw3::enter_initialization_mode(self)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        Raw3::exit_initialization_mode(self)
    }
    fn terminate(&mut self) -> Result<(), FmuError> {
        Raw3::terminate(self)
    }
    fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        Raw3::set_time(self, t)
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        Raw3::set_continuous_states(self, x)
    }
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        Raw3::get_continuous_states(self, x)
    }
    fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        Raw3::get_nominals(self, x)
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        Raw3::get_derivatives(self, dx)
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError> {
        Raw3::get_event_indicators(self, z)
    }
    fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        Raw3::enter_event_mode(self)
    }
    fn new_discrete_states(&mut self) -> Result<EventInfo, FmuError> {
        Raw3::update_discrete_states(self)
    }
    fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        Raw3::enter_continuous_time_mode(self)
    }
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmuError> {
        Raw3::completed_integrator_step(self)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        Raw3::set_real(self, vrs, values)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        Raw3::get_real(self, vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        Raw3::set_integer(self, vrs, values)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        Raw3::get_integer(self, vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        Raw3::set_boolean(self, vrs, values)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        Raw3::get_boolean(self, vrs, values)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        Raw3::set_string(self, vrs, values)
    }
    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        Raw3::get_string(self, vrs, values)
    }
}
