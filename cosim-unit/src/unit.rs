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

/// The master's solver for a Model Exchange unit (`--solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeSolver {
    /// Adaptive Dormand–Prince 5(4) with dense output and event location, under the
    /// relative tolerance: the default.
    #[default]
    Dopri,
    /// Classical fixed-step Runge–Kutta 4 with event location: one step per communication
    /// step (or per `max_solver_step`, or the default experiment's `stepSize`, whichever is
    /// shortest); the tolerance only bounds event location.
    Rk4,
}

impl MeSolver {
    /// Every solver, by its command-line name.
    pub const ALL: [MeSolver; 2] = [MeSolver::Dopri, MeSolver::Rk4];

    /// The command-line name (`dopri`, `rk4`).
    pub fn name(self) -> &'static str {
        match self {
            MeSolver::Dopri => "dopri",
            MeSolver::Rk4 => "rk4",
        }
    }

    /// The solver of that name.
    pub fn from_name(name: &str) -> Option<MeSolver> {
        MeSolver::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Where every FMI call of a unit is written, one line each, as FMPy's `fmi_call_logger`
/// receives them (`fmi2DoStep(c=0x…, currentCommunicationPoint=0.0, …) -> OK`). Shared by the
/// units of one run (one file, calls in the order they were made); a failed write is ignored,
/// since a log must not end a run.
#[derive(Clone)]
pub struct CallLog(std::sync::Arc<std::sync::Mutex<Box<dyn std::io::Write + Send>>>);

impl CallLog {
    /// A log writing to `out` (a file, standard error).
    pub fn new(out: impl std::io::Write + Send + 'static) -> CallLog {
        CallLog(std::sync::Arc::new(std::sync::Mutex::new(Box::new(out))))
    }

    /// Writes one line (the newline added) and flushes it: a crash keeps the calls up to it.
    pub fn line(&self, text: &str) {
        use std::io::Write;
        let mut out = self.0.lock().unwrap_or_else(|p| p.into_inner());
        // One write per line: processes that append to one file (--isolate) never split one.
        let mut line = String::with_capacity(text.len() + 1);
        line.push_str(text);
        line.push('\n');
        let _ = out.write_all(line.as_bytes()).and_then(|()| out.flush());
    }
}

impl std::fmt::Debug for CallLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("CallLog")
    }
}

impl PartialEq for CallLog {
    fn eq(&self, other: &CallLog) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Per-instance settings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnitOptions {
    /// Passed to `fmi2Instantiate`: lets the FMU log debug messages.
    pub logging_on: bool,
    /// `fmi2SetDebugLogging(loggingOn = true)` for every category right after instantiation,
    /// and every message the FMU's logger callback receives written to standard error
    /// (`--debug-logging`), whatever `RUST_LOG` says.
    pub debug_logging: bool,
    /// Relative tolerance: for ME the master's solver tolerance, for CS the value handed to
    /// `fmi2SetupExperiment` when the master gives none. Falls back to the default experiment.
    pub tolerance: Option<f64>,
    /// Largest step of the master's ME solver (falls back to the default experiment's
    /// `stepSize`). A CS FMU chooses its own internal step, so CS ignores it.
    pub max_solver_step: Option<f64>,
    /// The ME solver (CS ignores it).
    pub solver: MeSolver,
    /// Every FMI call logged here (`--fmi-logging`); `None` costs one test per call.
    pub call_log: Option<CallLog>,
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
