//! One FMU instance: the FMI 2.0 state machine around a [`Model`], in safe Rust.
//!
//! Every method here corresponds to one FMI function and receives arguments already converted
//! from raw pointers by `entry`. It answers `Ok(status)` or a [`Failure`] whose
//! message the entry layer logs, prefixed by the function name.

use std::path::PathBuf;

use crate::description::{Causality, Initial, VarType, Variability, Variable, VrIndex};
use crate::fmi2::abi::*;
use crate::fmi2::logger::{LOG_EVENTS, Logger};
use crate::model::{EventUpdate, Model};
use cosim_unit::number_text;

/// States of the FMI 2.0 state machines (CS section 4.2.4, ME section 3.2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    /// CS: between steps.
    StepComplete = 1 << 2,
    /// ME: event mode.
    EventMode = 1 << 3,
    /// ME: continuous-time mode.
    ContinuousTimeMode = 1 << 4,
    Terminated = 1 << 5,
    Error = 1 << 6,
    Fatal = 1 << 7,
}

impl Phase {
    fn code(self) -> i64 {
        self as i64
    }
    fn from_code(c: i64) -> Option<Phase> {
        use Phase::*;
        [
            Instantiated,
            InitializationMode,
            StepComplete,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
            Fatal,
        ]
        .into_iter()
        .find(|p| p.code() == c)
    }
}

/// A set of phases in which a function may be called.
#[derive(Clone, Copy)]
pub struct Allowed(u16);

macro_rules! phases {
    ($($p:ident)|*) => { Allowed(0 $(| Phase::$p as u16)*) };
}

/// Where each group of functions may be called (the tables of the standard).
pub mod allowed {
    use super::*;
    pub const ANY_BUT_FATAL: Allowed = phases!(
        Instantiated
            | InitializationMode
            | StepComplete
            | EventMode
            | ContinuousTimeMode
            | Terminated
            | Error
    );
    pub const INSTANTIATED: Allowed = phases!(Instantiated);
    pub const INIT: Allowed = phases!(InitializationMode);
    pub const TERMINATE: Allowed = phases!(StepComplete | EventMode | ContinuousTimeMode);
    pub const GET: Allowed = phases!(
        InitializationMode | StepComplete | EventMode | ContinuousTimeMode | Terminated | Error
    );
    pub const SET: Allowed =
        phases!(Instantiated | InitializationMode | StepComplete | EventMode | ContinuousTimeMode);
    pub const STEP: Allowed = phases!(StepComplete);
    pub const CS_STATUS: Allowed = phases!(StepComplete | Terminated);
    pub const INPUT_DERIVATIVES: Allowed =
        phases!(Instantiated | InitializationMode | StepComplete);
    pub const OUTPUT_DERIVATIVES: Allowed = phases!(StepComplete | Terminated | Error);
    pub const ENTER_EVENT: Allowed = phases!(EventMode | ContinuousTimeMode);
    pub const EVENT: Allowed = phases!(EventMode);
    pub const CONTINUOUS: Allowed = phases!(ContinuousTimeMode);
    pub const SET_TIME: Allowed = phases!(EventMode | ContinuousTimeMode);
    pub const ME_GET: Allowed =
        phases!(InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error);
    pub const NOMINALS: Allowed = phases!(
        Instantiated | InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error
    );
}

/// Why a call failed; the entry layer logs it and moves the instance to `Error` or `Fatal`.
#[derive(Debug)]
pub struct Failure {
    pub status: fmi2Status,
    pub message: String,
}

impl Failure {
    /// Cold: every caller's failure branch moves out of the per-step path.
    #[cold]
    #[inline(never)]
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: fmi2Error,
            message: message.into(),
        }
    }
}

impl From<crate::c_args::BadArgument> for Failure {
    #[cold]
    fn from(e: crate::c_args::BadArgument) -> Self {
        Failure::error(e.0)
    }
}

pub type CallResult = Result<fmi2Status, Failure>;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

/// An FMU state of this binding.
pub type Snapshot<M> = crate::state::Snapshot<M, Phase>;

impl crate::state::StoredPhase for Phase {
    const FIELD: &'static str = "phase";
    fn code(self) -> i64 {
        Phase::code(self)
    }
    fn restorable(code: i64) -> Option<Phase> {
        Phase::from_code(code).filter(|p| !matches!(p, Phase::Error | Phase::Fatal))
    }
}

/// Recognises a live instance behind a `fmi2Component` (best effort against stale pointers).
pub const INSTANCE_MAGIC: u64 = 0x4345_3135_3046_4d49; // "CE150FMI"

pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub model: M,
    pub phase: Phase,
    pub interface: Interface,
    pub logger: Logger,
    index: VrIndex,
    /// Per variable (in description order): the phases in which it may be set.
    settable: Vec<u16>,
    pub time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// FMU states handed out and not yet freed: only these pointers are ever dereferenced.
    pub(crate) states: Vec<usize>,
    /// The `resources/` directory, handed to the model again after a reset.
    resources: Option<PathBuf>,
}

/// `a` and `b` are the same communication point up to rounding.
fn same_time(a: f64, b: f64, h: f64) -> bool {
    (a - b).abs() <= 1e-12 + 1e-9 * a.abs().max(b.abs()).max(h.abs())
}

fn describe(v: &Variable) -> String {
    format!("variable '{}' (vr {})", v.name, v.vr)
}

/// Refuses a value outside the variable's declared `min`/`max` (the standard lets an FMU
/// answer fmi2Error; clamping would hide the importer's mistake).
#[inline]
fn in_range(v: &Variable, x: f64) -> Result<(), Failure> {
    if v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m) {
        return Ok(());
    }
    Err(out_of_range(v, x))
}

#[cold]
fn out_of_range(v: &Variable, x: f64) -> Failure {
    let bound = |b: Option<f64>, none: &str| b.map_or(none.to_string(), number_text);
    Failure::error(format!(
        "cannot set {} to {}: outside its range [{}, {}]",
        describe(v),
        number_text(x),
        bound(v.min, "-inf"),
        bound(v.max, "inf")
    ))
}

impl<M: Model> Instance<M> {
    pub fn new(interface: Interface, logger: Logger, resources: Option<PathBuf>) -> Self {
        let mut model = M::new();
        if let Some(dir) = &resources {
            model.set_resources(dir);
        }
        Instance {
            magic: INSTANCE_MAGIC,
            model,
            phase: Phase::Instantiated,
            interface,
            logger,
            index: VrIndex::new(M::DESCRIPTION),
            settable: M::DESCRIPTION
                .variables
                .iter()
                .map(Self::settable_mask)
                .collect(),
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            states: Vec::new(),
            resources,
        }
    }

    /// Checks the call order; the message names the state, for "Illegal call sequence" logs.
    #[inline]
    pub fn check(&self, allowed: Allowed) -> Result<(), Failure> {
        if allowed.0 & self.phase as u16 != 0 {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "Illegal call sequence: not allowed in state {:?}",
                self.phase
            )))
        }
    }

    #[inline]
    pub fn require(&self, interface: Interface) -> Result<(), Failure> {
        if self.interface == interface {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "Illegal call sequence: the instance was created for {:?}",
                self.interface
            )))
        }
    }

    /// Formatted only when `logEvents` is on.
    fn log_event(&self, msg: std::fmt::Arguments<'_>) {
        self.logger.log(fmi2OK, LOG_EVENTS, msg);
    }

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            phase: self.phase,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
        }
    }

    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.model = s.model.clone();
        self.phase = s.phase;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
    }

    // ---- lifecycle ----

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> CallResult {
        self.check(allowed::INSTANTIATED)?;
        if !start.is_finite() {
            return Err(Failure::error(format!("startTime {start} is not finite")));
        }
        if let Some(s) = stop
            && (!s.is_finite() || s < start)
        {
            return Err(Failure::error(format!(
                "stopTime {s} is not a finite time after startTime {start}"
            )));
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.check(allowed::INSTANTIATED)?;
        self.phase = Phase::InitializationMode;
        Ok(fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.check(allowed::INIT)?;
        self.model
            .exit_initialization(self.start_time)
            .map_err(Failure::error)?;
        self.phase = match self.interface {
            Interface::CoSimulation => Phase::StepComplete,
            Interface::ModelExchange => Phase::EventMode,
        };
        Ok(fmi2OK)
    }

    pub fn terminate(&mut self) -> CallResult {
        self.check(allowed::TERMINATE)?;
        self.phase = Phase::Terminated;
        Ok(fmi2OK)
    }

    pub fn reset(&mut self) -> CallResult {
        self.check(allowed::ANY_BUT_FATAL)?;
        self.model = M::new();
        if let Some(dir) = &self.resources {
            self.model.set_resources(dir);
        }
        self.phase = Phase::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        Ok(fmi2OK)
    }

    // ---- variables ----

    #[inline]
    fn lookup(&self, access: VarType, vr: u32) -> Result<&'static Variable, Failure> {
        self.index_of(access, vr)
            .map(|i| &M::DESCRIPTION.variables[i])
    }

    /// The standard's rules for which variables `fmi2Set*` may change in `phase`.
    fn settable_in(phase: Phase, v: &Variable) -> bool {
        use Causality as C;
        use Variability as V;
        match (phase, v.causality, v.variability) {
            (_, _, V::Constant) => false,
            (_, C::CalculatedParameter | C::Output | C::Independent, _) => false,
            (Phase::Instantiated, _, _) => {
                matches!(v.initial, Initial::Exact | Initial::Approx)
                    && matches!(v.causality, C::Parameter | C::Input | C::Local)
            }
            (Phase::InitializationMode, C::Input, _) => true,
            (Phase::InitializationMode, C::Parameter, _) => v.initial == Initial::Exact,
            (Phase::StepComplete | Phase::EventMode, C::Input, _) => true,
            (Phase::StepComplete | Phase::EventMode, C::Parameter, V::Tunable) => true,
            (Phase::ContinuousTimeMode, C::Input, V::Continuous) => true,
            _ => false,
        }
    }

    /// The phases in which `v` may be set, as a mask of `Phase` bits (computed once per
    /// instance, so the check on the hot path is one AND).
    pub(crate) fn settable_mask(v: &Variable) -> u16 {
        use Phase::*;
        [
            Instantiated,
            InitializationMode,
            StepComplete,
            EventMode,
            ContinuousTimeMode,
        ]
        .into_iter()
        .filter(|&p| Self::settable_in(p, v))
        .fold(0, |m, p| m | p as u16)
    }

    #[inline]
    fn check_settable(&self, i: usize) -> Result<&'static Variable, Failure> {
        let v = &M::DESCRIPTION.variables[i];
        if self.settable[i] & self.phase as u16 != 0 {
            return Ok(v);
        }
        Err(Self::not_settable(v, self.phase))
    }

    #[cold]
    fn not_settable(v: &Variable, phase: Phase) -> Failure {
        use Causality as C;
        use Variability as V;
        let why = match (v.causality, v.variability) {
            (_, V::Constant) => "it is a constant".to_string(),
            (C::Parameter, V::Fixed) => {
                "it is a fixed parameter and initialization is over".to_string()
            }
            (c, _) => format!(
                "its causality is {c:?} and variability {:?} in state {phase:?}",
                v.variability
            ),
        };
        Failure::error(format!("cannot set {}: {why}", describe(v)))
    }

    #[inline]
    fn index_of(&self, access: VarType, vr: u32) -> Result<usize, Failure> {
        self.index.get(access, vr).ok_or_else(|| {
            Failure::error(format!("unknown value reference {vr} for type {access:?}"))
        })
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> CallResult {
        self.check(allowed::GET)?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            self.lookup(VarType::Real, *vr)?;
            *o = self.model.get_real(*vr);
        }
        Ok(fmi2OK)
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> CallResult {
        self.check(allowed::SET)?;
        for (vr, &x) in vrs.iter().zip(values) {
            let v = self.check_settable(self.index_of(VarType::Real, *vr)?)?;
            if !x.is_finite() {
                return Err(Failure::error(format!(
                    "non-finite value {x} for {}",
                    describe(v)
                )));
            }
            in_range(v, x)?;
            self.model
                .set_real(*vr, x)
                .map_err(|e| Failure::error(format!("cannot set {} to {x}: {e}", describe(v))))?;
        }
        Ok(fmi2OK)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        self.check(allowed::GET)?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            self.lookup(VarType::Integer, *vr)?;
            *o = self.model.get_integer(*vr);
        }
        Ok(fmi2OK)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> CallResult {
        self.check(allowed::SET)?;
        for (vr, &x) in vrs.iter().zip(values) {
            let v = self.check_settable(self.index_of(VarType::Integer, *vr)?)?;
            in_range(v, x.into())?;
            self.model
                .set_integer(*vr, x)
                .map_err(|e| Failure::error(format!("cannot set {} to {x}: {e}", describe(v))))?;
        }
        Ok(fmi2OK)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [fmi2Boolean]) -> CallResult {
        self.check(allowed::GET)?;
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            self.lookup(VarType::Boolean, *vr)?;
            *o = self.model.get_boolean(*vr) as fmi2Boolean;
        }
        Ok(fmi2OK)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> CallResult {
        self.check(allowed::SET)?;
        for (vr, &x) in vrs.iter().zip(values) {
            let v = self.check_settable(self.index_of(VarType::Boolean, *vr)?)?;
            self.model
                .set_boolean(*vr, x != fmi2False)
                .map_err(|e| Failure::error(format!("cannot set {} to {x}: {e}", describe(v))))?;
        }
        Ok(fmi2OK)
    }

    /// The models of this layer have no string variables, so every reference is unknown.
    pub fn string_access(&self, vrs: &[u32], allowed: Allowed) -> CallResult {
        self.check(allowed)?;
        match vrs.first() {
            Some(&vr) => self.lookup(VarType::String, vr).map(|_| fmi2OK),
            None => Ok(fmi2OK),
        }
    }

    // ---- Co-Simulation ----

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        self.require(Interface::CoSimulation)?;
        self.check(allowed::STEP)?;
        if h.is_nan() || h <= 0.0 || !h.is_finite() {
            return Err(Failure::error(format!(
                "communicationStepSize {h} must be positive and finite"
            )));
        }
        if !t.is_finite() || !same_time(t, self.time, h) {
            return Err(Failure::error(format!(
                "currentCommunicationPoint {t} does not match the FMU time {}",
                self.time
            )));
        }
        if let Some(stop) = self.stop_time
            && t + h > stop
            && !same_time(t + h, stop, h)
        {
            return Err(Failure::error(format!(
                "step to t = {} goes past the stop time {stop}",
                t + h
            )));
        }
        self.model
            .do_step(t, h)
            .map_err(|e| Failure::error(format!("step from t = {t} with h = {h} failed: {e}")))?;
        self.time = t + h;
        Ok(fmi2OK)
    }

    // ---- Model Exchange ----

    fn check_len(&self, what: &str, n: usize, expected: usize) -> Result<(), Failure> {
        if n == expected {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "{what}: array length {n} does not match the model's {expected}"
            )))
        }
    }

    pub fn n_states(&self) -> usize {
        M::DESCRIPTION.number_of_continuous_states
    }

    pub fn n_indicators(&self) -> usize {
        M::DESCRIPTION.number_of_event_indicators
    }

    pub fn enter_event_mode(&mut self) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::ENTER_EVENT)?;
        self.phase = Phase::EventMode;
        Ok(fmi2OK)
    }

    pub fn new_discrete_states(&mut self) -> Result<EventUpdate, Failure> {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::EVENT)?;
        let u = self.model.update_discrete();
        if u.states_changed {
            self.log_event(format_args!(
                "event at t = {}: states re-initialised",
                self.time
            ));
        }
        if u.terminate {
            self.phase = Phase::Terminated;
        }
        Ok(u)
    }

    pub fn enter_continuous_time_mode(&mut self) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::EVENT)?;
        self.phase = Phase::ContinuousTimeMode;
        Ok(fmi2OK)
    }

    pub fn completed_integrator_step(&mut self) -> Result<bool, Failure> {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::CONTINUOUS)?;
        Ok(self.model.completed_integrator_step())
    }

    pub fn set_time(&mut self, t: f64) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::SET_TIME)?;
        if !t.is_finite() {
            return Err(Failure::error(format!("time {t} is not finite")));
        }
        self.time = t;
        self.model.set_time(t);
        Ok(fmi2OK)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::CONTINUOUS)?;
        self.check_len("states", x.len(), self.n_states())?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Failure::error(format!(
                "non-finite value {} for continuous state {i}",
                x[i]
            )));
        }
        self.model.set_states(x);
        Ok(fmi2OK)
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::ME_GET)?;
        self.check_len("derivatives", dx.len(), self.n_states())?;
        self.model.derivatives(dx);
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            return Err(Failure::error(format!(
                "derivative {i} is not finite at t = {}",
                self.time
            )));
        }
        Ok(fmi2OK)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::ME_GET)?;
        self.check_len("event indicators", z.len(), self.n_indicators())?;
        self.model.event_indicators(z);
        Ok(fmi2OK)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::ME_GET)?;
        self.check_len("states", x.len(), self.n_states())?;
        self.model.get_states(x);
        Ok(fmi2OK)
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::NOMINALS)?;
        self.check_len("nominals", x.len(), self.n_states())?;
        self.model.nominals(x);
        Ok(fmi2OK)
    }
}
