//! The trait a model implements. It never sees the C ABI: value references arrive already
//! checked against the model description, values already checked for finiteness, and the call
//! order already checked against the FMI state machine.

use crate::description::ModelDescription;
use crate::state::{StateError, StateReader, StateWriter};

/// Result of an event iteration step (`fmi2NewDiscreteStates`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// Another iteration is needed before continuous-time mode.
    pub new_discrete_states_needed: bool,
    /// The continuous states were re-initialised (e.g. a velocity set to zero at a stop).
    pub states_changed: bool,
    pub nominals_changed: bool,
    pub next_time_event: Option<f64>,
    pub terminate: bool,
}

/// Plain-Rust model served through FMI 2.0 by this crate.
///
/// `Clone` is the in-memory FMU state (`fmi2GetFMUstate`); `save`/`restore` the serialized one.
pub trait Model: Clone + Send + 'static {
    /// Generated from `modelDescription.xml` by `fmu-build`.
    const DESCRIPTION: &'static ModelDescription;

    /// FMI 3.0 Scheduled Execution: the (FMI 2.0) value reference of the Real parameter whose
    /// value is the period of the model's one periodic input clock, whose partition is one
    /// [`Model::do_step`] of that period. `None` (the default): no Scheduled Execution.
    const SAMPLE_PERIOD: Option<u32> = None;

    /// A model with every variable at its start value.
    fn new() -> Self;

    /// The FMU's `resources/` directory, when the importer gave a usable `file:` URI; called
    /// once after [`Model::new`]. Models without resource files ignore it.
    fn set_resources(&mut self, _dir: &std::path::Path) {}

    fn get_real(&mut self, vr: u32) -> f64;
    /// `value` is finite. Return `Err(reason)` to reject it (e.g. out of range).
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;
    fn get_integer(&mut self, _vr: u32) -> i32 {
        0
    }
    fn set_integer(&mut self, _vr: u32, _value: i32) -> Result<(), String> {
        Err("the model has no integer variables".into())
    }
    fn get_boolean(&mut self, _vr: u32) -> bool {
        false
    }
    fn set_boolean(&mut self, _vr: u32, _value: bool) -> Result<(), String> {
        Err("the model has no boolean variables".into())
    }

    /// End of initialization: validate parameters (name the offending one in the error) and
    /// compute everything derived from them. `t0` is the start time.
    fn exit_initialization(&mut self, t0: f64) -> Result<(), String>;

    /// Co-Simulation: advance from `t` to `t + h` with the inputs held.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String>;

    // ---- Model Exchange (only called when the description declares it) ----

    fn set_time(&mut self, _t: f64) {}
    fn get_states(&self, _x: &mut [f64]) {}
    fn set_states(&mut self, _x: &[f64]) {}
    fn derivatives(&mut self, _dx: &mut [f64]) {}
    fn event_indicators(&mut self, _z: &mut [f64]) {}
    fn nominals(&self, n: &mut [f64]) {
        n.fill(1.0);
    }
    /// One step of the event iteration at the current time and states.
    fn update_discrete(&mut self) -> EventUpdate {
        EventUpdate::default()
    }
    /// Called by `fmi2CompletedIntegratorStep`; return `true` to request event mode.
    fn completed_integrator_step(&mut self) -> bool {
        false
    }

    // ---- Serialized FMU state ----

    /// Write every quantity the model's future depends on, by name.
    fn save(&self, w: &mut StateWriter);
    /// Read what `save` wrote, in the same order.
    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError>;
}
