//! What the Model Exchange integration ([`crate::me`]) asks of an instance, whichever FMI
//! version backs it: the FMI 2.0 [`RawInstance`] and the FMI 3.0 one implement it, so one
//! solver loop serves both.

use crate::error::FmuError;
use crate::instance::RawInstance;
use crate::model_info::ModelInfo;

/// The result of one event-iteration call (`fmi2NewDiscreteStates`, `fmi3UpdateDiscreteStates`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time: Option<f64>,
}

/// The checked calls of one Model Exchange instance, in the master's value kinds.
pub(crate) trait MeInstance: Send {
    fn name(&self) -> &str;
    fn info(&self) -> &ModelInfo;
    /// Whether `fmi*CompletedIntegratorStep` must be called.
    fn completed_step_needed(&self) -> bool;
    /// The simulation time given in error messages.
    fn set_message_time(&mut self, t: f64);
    /// An error for a call the importer refused to make.
    fn refuse(&self, call: &'static str, reason: String) -> FmuError;
    /// The name of the call that advances time (for refusals): `fmi2DoStep`-like.
    fn step_call(&self) -> &'static str;
    /// The name of the event-iteration call.
    fn event_call(&self) -> &'static str;
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), FmuError>;
    fn enter_initialization_mode(&mut self) -> Result<(), FmuError>;
    fn exit_initialization_mode(&mut self) -> Result<(), FmuError>;
    fn terminate(&mut self) -> Result<(), FmuError>;
    fn set_time(&mut self, t: f64) -> Result<(), FmuError>;
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError>;
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError>;
    fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), FmuError>;
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError>;
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError>;
    fn enter_event_mode(&mut self) -> Result<(), FmuError>;
    fn new_discrete_states(&mut self) -> Result<EventInfo, FmuError>;
    fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError>;
    /// `(enterEventMode, terminateSimulation)`.
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmuError>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError>;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError>;
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError>;
    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError>;
}

impl MeInstance for RawInstance {
    fn name(&self) -> &str {
        RawInstance::name(self)
    }
    fn info(&self) -> &ModelInfo {
        &self.fmu.desc.info
    }
    fn completed_step_needed(&self) -> bool {
        !self.fmu.desc.me_completed_step_not_needed
    }
    fn set_message_time(&mut self, t: f64) {
        self.time = Some(t);
    }
    fn refuse(&self, call: &'static str, reason: String) -> FmuError {
        RawInstance::refuse(self, call, reason)
    }
    fn step_call(&self) -> &'static str {
        "fmi2DoStep"
    }
    fn event_call(&self) -> &'static str {
        "fmi2NewDiscreteStates"
    }
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), FmuError> {
        RawInstance::setup_experiment(self, tolerance, start, stop)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        RawInstance::enter_initialization_mode(self)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        RawInstance::exit_initialization_mode(self)
    }
    fn terminate(&mut self) -> Result<(), FmuError> {
        RawInstance::terminate(self)
    }
    fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        RawInstance::set_time(self, t)
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        RawInstance::set_continuous_states(self, x)
    }
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        RawInstance::get_continuous_states(self, x)
    }
    fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        RawInstance::get_nominals(self, x)
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        RawInstance::get_derivatives(self, dx)
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError> {
        RawInstance::get_event_indicators(self, z)
    }
    fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        RawInstance::enter_event_mode(self)
    }
    fn new_discrete_states(&mut self) -> Result<EventInfo, FmuError> {
        let i = RawInstance::new_discrete_states(self)?;
        Ok(EventInfo {
            new_discrete_states_needed: i.newDiscreteStatesNeeded != 0,
            terminate_simulation: i.terminateSimulation != 0,
            nominals_changed: i.nominalsOfContinuousStatesChanged != 0,
            values_changed: i.valuesOfContinuousStatesChanged != 0,
            next_event_time: (i.nextEventTimeDefined != 0).then_some(i.nextEventTime),
        })
    }
    fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        RawInstance::enter_continuous_time_mode(self)
    }
    fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmuError> {
        RawInstance::completed_integrator_step(self)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        RawInstance::set_real(self, vrs, values)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        RawInstance::get_real(self, vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        RawInstance::set_integer(self, vrs, values)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        RawInstance::get_integer(self, vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        RawInstance::set_boolean(self, vrs, values)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        RawInstance::get_boolean(self, vrs, values)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        RawInstance::set_string(self, vrs, values)
    }
    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        RawInstance::get_string(self, vrs, values)
    }
}
