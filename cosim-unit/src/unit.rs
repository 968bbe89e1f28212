//! The master's view of one simulation unit, whatever FMI interface backs it.

use crate::error::FmuError;
use crate::model_info::ModelInfo;

/// Which FMI interface of the FMU to instantiate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "CoSimulation",
            Interface::ModelExchange => "ModelExchange",
        }
    }
}

/// Per-instance settings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UnitOptions {
    /// Passed to `fmi2Instantiate`: lets the FMU log debug messages.
    pub logging_on: bool,
    /// Relative tolerance: for ME the master's solver tolerance, for CS the value handed to
    /// `fmi2SetupExperiment` when the master gives none. Falls back to the default experiment.
    pub tolerance: Option<f64>,
    /// Largest step of the master's ME solver (falls back to the default experiment's
    /// `stepSize`). A CS FMU chooses its own internal step, so CS ignores it.
    pub max_solver_step: Option<f64>,
}

/// How a communication step ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepEnd {
    /// The unit reached `t + h`.
    Completed,
    /// The unit asked to end the simulation (FMI 2.0 `terminateSimulation`; in Co-Simulation an
    /// `fmi2Discard` with `fmi2GetBooleanStatus(fmi2Terminated)` true) at `time` ≤ t + h. Its
    /// outputs are those of `time`; only getters and `terminate` may follow. A normal end.
    Terminated { time: f64 },
}

/// The variables a unit reads just before and just after each event inside its steps (Model
/// Exchange), so that the results hold a row either side of the event, as FMPy records them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EventWatch {
    pub reals: Vec<u32>,
    pub integers: Vec<u32>,
    pub booleans: Vec<u32>,
    pub strings: Vec<u32>,
}

impl EventWatch {
    /// Nothing to read.
    pub fn is_empty(&self) -> bool {
        self.reals.is_empty()
            && self.integers.is_empty()
            && self.booleans.is_empty()
            && self.strings.is_empty()
    }
}

/// The values of an [`EventWatch`]'s variables, in its order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WatchedValues {
    pub reals: Vec<f64>,
    pub integers: Vec<i32>,
    pub booleans: Vec<bool>,
    pub strings: Vec<String>,
}

/// One event inside a step: when, and the watched values just before it (the left limit, the
/// FMU still in its old mode) and just after it (the event iteration done).
#[derive(Debug, Clone, PartialEq)]
pub struct EventSample {
    pub time: f64,
    pub before: WatchedValues,
    pub after: WatchedValues,
}

/// One co-simulation unit: a CS FMU, or an ME FMU integrated by the master's own solver.
///
/// The call sequence is FMI 2.0 co-simulation's: `setup_experiment`, `enter_initialization`,
/// set start values, `exit_initialization`, then set inputs / `do_step` / get outputs, and
/// `terminate`. Dropping the unit frees the instance.
pub trait CoSimUnit {
    fn instance_name(&self) -> &str;
    fn info(&self) -> &ModelInfo;
    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError>;
    fn enter_initialization(&mut self) -> Result<(), FmuError>;
    fn exit_initialization(&mut self) -> Result<(), FmuError>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError>;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError>;
    /// Sets String variables. Units without String variables need not implement it.
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        let _ = values;
        Err(no_strings(self.instance_name(), "fmi2SetString", vrs))
    }
    /// Reads String variables.
    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        let _ = values;
        Err(no_strings(self.instance_name(), "fmi2GetString", vrs))
    }
    /// Advances over the communication step `[t, t + h]`, or less when the unit asks to end
    /// the simulation.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError>;
    fn terminate(&mut self) -> Result<(), FmuError>;
    /// Reads `watch` just before and just after every event inside the steps that follow
    /// (for Model Exchange: state, time and step events), for [`CoSimUnit::take_events`]. A
    /// unit whose steps hold no events the master could see (Co-Simulation) ignores it.
    fn watch_events(&mut self, watch: &EventWatch) -> Result<(), FmuError> {
        let _ = watch;
        Ok(())
    }
    /// The events inside the steps since the last call, oldest first.
    fn take_events(&mut self) -> Vec<EventSample> {
        Vec::new()
    }
    /// Whether communication steps may differ in length (a CS FMU's
    /// `canHandleVariableCommunicationStepSize`; always for ME behind the master's solver). A
    /// master then may shorten the last step to end exactly at the stop time.
    fn can_vary_step(&self) -> bool {
        false
    }
}

fn no_strings(instance: &str, call: &'static str, vrs: &[u32]) -> FmuError {
    FmuError {
        instance: instance.to_string(),
        call,
        time: None,
        status: crate::error::Status::Error,
        message: format!(
            "not called: this unit exchanges no String variables (value references {vrs:?})"
        ),
    }
}
