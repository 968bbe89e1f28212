//! One FMU instance: the FMI 3.0 state machine around a [`Model`], in safe Rust.
//!
//! Every method here corresponds to one FMI function and receives arguments already converted
//! from raw pointers by `entry`. It answers `Ok(status)` or a [`Failure`] whose message the entry
//! layer logs, prefixed by the function name. The model, its variable table and its FMU-state
//! format are the ones the FMI 2.0 binding serves; only the state machine and the numbering of
//! value references ([`crate::fmi3::vr`]) are FMI 3.0's.

use std::path::PathBuf;

use crate::description::{Causality, Initial, VarType, Variability, Variable, VrIndex};
use crate::fmi3::abi::*;
use crate::fmi3::logger::{LOG_EVENTS, Logger};
use crate::fmi3::vr::{self, Target};
use crate::model::{EventUpdate, Model};
use cosim_unit::number_text;

/// States of the FMI 3.0 state machines (§3.2 Model Exchange, §4.2 Co-Simulation, §5.2
/// Scheduled Execution) that these FMUs can be in: no structural parameters (so no
/// configuration modes), Co-Simulation without event mode (`hasEventMode="false"`), so a CS
/// instance goes from initialization straight to step mode and stays there, and Scheduled
/// Execution with one periodic input clock, so an SE instance goes from initialization to clock
/// activation mode and stays there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    /// ME (and CS with event mode, which these FMUs do not offer).
    EventMode = 1 << 2,
    /// ME.
    ContinuousTimeMode = 1 << 3,
    /// CS: between steps.
    StepMode = 1 << 4,
    Terminated = 1 << 5,
    Error = 1 << 6,
    Fatal = 1 << 7,
    /// SE: between (and during) activations of the model partition.
    ClockActivationMode = 1 << 8,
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
            EventMode,
            ContinuousTimeMode,
            StepMode,
            Terminated,
            Error,
            Fatal,
            ClockActivationMode,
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

/// Where each group of functions may be called (the state tables of the standard).
pub mod allowed {
    use super::*;
    pub const ANY_BUT_FATAL: Allowed = phases!(
        Instantiated
            | InitializationMode
            | EventMode
            | ContinuousTimeMode
            | StepMode
            | ClockActivationMode
            | Terminated
            | Error
    );
    pub const INSTANTIATED: Allowed = phases!(Instantiated);
    pub const INIT: Allowed = phases!(InitializationMode);
    pub const TERMINATE: Allowed =
        phases!(EventMode | ContinuousTimeMode | StepMode | ClockActivationMode);
    /// Getters; in Error only for diagnosis, as FMI 2.0 allowed.
    pub const GET: Allowed = phases!(
        InitializationMode
            | EventMode
            | ContinuousTimeMode
            | StepMode
            | ClockActivationMode
            | Terminated
            | Error
    );
    pub const SET: Allowed = phases!(
        Instantiated
            | InitializationMode
            | EventMode
            | ContinuousTimeMode
            | StepMode
            | ClockActivationMode
    );
    pub const CLOCK_ACTIVATION: Allowed = phases!(ClockActivationMode);
    /// `fmi3GetIntervalDecimal`: after initialization, when the importer schedules the clock.
    pub const INTERVAL: Allowed = phases!(EventMode | ClockActivationMode);
    pub const STEP: Allowed = phases!(StepMode);
    pub const ENTER_EVENT: Allowed = phases!(ContinuousTimeMode);
    pub const EVENT: Allowed = phases!(EventMode);
    pub const CONTINUOUS: Allowed = phases!(ContinuousTimeMode);
    pub const SET_TIME: Allowed = phases!(EventMode | ContinuousTimeMode);
    pub const ME_GET: Allowed =
        phases!(InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error);
    pub const NOMINALS: Allowed = phases!(
        Instantiated | InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error
    );
    pub const DERIVATIVES: Allowed =
        phases!(InitializationMode | EventMode | ContinuousTimeMode | StepMode | Terminated);
    pub const OUTPUT_DERIVATIVES: Allowed = phases!(StepMode | Terminated | Error);
    pub const INPUT_DERIVATIVES: Allowed = phases!(Instantiated | InitializationMode | StepMode);
}

/// Why a call failed; the entry layer logs it and moves the instance to `Error` or `Fatal`.
#[derive(Debug)]
pub struct Failure {
    pub status: fmi3Status,
    pub message: String,
}

impl Failure {
    /// Cold: every caller's failure branch moves out of the per-step path.
    #[cold]
    #[inline(never)]
    pub fn error(message: impl Into<String>) -> Self {
        Failure {
            status: fmi3Error,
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

pub type CallResult = Result<fmi3Status, Failure>;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
    ScheduledExecution,
}

/// An FMU state of this binding.
pub type Snapshot<M> = crate::state::Snapshot<M, Phase>;

impl crate::state::StoredPhase for Phase {
    const FIELD: &'static str = "fmi3_phase";
    fn code(self) -> i64 {
        Phase::code(self)
    }
    fn restorable(code: i64) -> Option<Phase> {
        Phase::from_code(code).filter(|p| !matches!(p, Phase::Error | Phase::Fatal))
    }
}

/// Recognises a live instance behind a `fmi3Instance` (best effort against stale pointers);
/// not the FMI 2.0 binding's, so neither binding takes the other's instances.
pub const INSTANCE_MAGIC: u64 = 0x4345_3135_3046_4d33; // "CE150FM3"

/// The FMI 3.0 type an `fmi3Get*`/`fmi3Set*` function serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    /// Also the access type of Enumerations (FMI 3.0 §2.2.6.2).
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Clock,
}

/// The FMI 3.0 type name of a variable of the (FMI 2.0) model description.
pub fn fmi3_type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Enumeration => "Enumeration",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

/// "a Float64", "an Int32": for messages.
fn with_article(type_name: &str) -> String {
    let vowel = type_name.starts_with(['A', 'E', 'I', 'O', 'U']);
    format!("{} {type_name}", if vowel { "an" } else { "a" })
}

/// The function family that reads a variable of type `ty`.
fn kind_of(ty: VarType) -> Kind {
    match ty {
        VarType::Real => Kind::Float64,
        VarType::Integer => Kind::Int32,
        VarType::Enumeration => Kind::Int64,
        VarType::Boolean => Kind::Boolean,
        VarType::String => Kind::String,
    }
}

/// `a` and `b` are the same communication point up to rounding.
fn same_time(a: f64, b: f64, h: f64) -> bool {
    (a - b).abs() <= 1e-12 + 1e-9 * a.abs().max(b.abs()).max(h.abs())
}

fn describe(v: &Variable) -> String {
    let vr3 = vr::of(v.ty, v.vr).unwrap_or(u32::MAX);
    format!("variable '{}' (vr {vr3})", v.name)
}

/// Refuses a value outside the variable's declared `min`/`max`.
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

/// A value reference answered by a Float64 getter: a Real variable, or one of the variables
/// the FMI 3.0 description adds (`time`, the event indicators).
enum Float64Slot {
    Variable(u32),
    Time,
    EventIndicator(usize),
}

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
    /// Scratch for one event indicator read through `fmi3GetFloat64`.
    indicators: Vec<f64>,
    /// SE: the sample clock's interval was reported since initialization (the next report
    /// says "unchanged").
    interval_reported: bool,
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
            indicators: vec![0.0; M::DESCRIPTION.number_of_event_indicators],
            interval_reported: false,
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
        self.logger.log(fmi3OK, LOG_EVENTS, msg);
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

    /// `fmi3EnterInitializationMode`, which in FMI 3.0 also carries the experiment's times.
    pub fn enter_initialization_mode(&mut self, start: f64, stop: Option<f64>) -> CallResult {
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
        self.phase = Phase::InitializationMode;
        Ok(fmi3OK)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.check(allowed::INIT)?;
        self.model
            .exit_initialization(self.start_time)
            .map_err(Failure::error)?;
        self.phase = match self.interface {
            Interface::CoSimulation => Phase::StepMode,
            Interface::ModelExchange => Phase::EventMode,
            Interface::ScheduledExecution => Phase::ClockActivationMode,
        };
        self.interval_reported = false;
        Ok(fmi3OK)
    }

    pub fn terminate(&mut self) -> CallResult {
        self.check(allowed::TERMINATE)?;
        self.phase = Phase::Terminated;
        Ok(fmi3OK)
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
        self.interval_reported = false;
        Ok(fmi3OK)
    }

    // ---- variables ----

    /// The standard's rules for which variables `fmi3Set*` may change in `phase` (§2.2.6.2).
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
            (Phase::StepMode | Phase::EventMode | Phase::ClockActivationMode, C::Input, _) => true,
            (
                Phase::StepMode | Phase::EventMode | Phase::ClockActivationMode,
                C::Parameter,
                V::Tunable,
            ) => true,
            (Phase::ContinuousTimeMode, C::Input, V::Continuous) => true,
            _ => false,
        }
    }

    /// The phases in which `v` may be set, as a mask of `Phase` bits.
    fn settable_mask(v: &Variable) -> u16 {
        use Phase::*;
        [
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            StepMode,
            ClockActivationMode,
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

    /// The index (in description order) of the variable an `fmi3Get/Set<kind>` reference names.
    #[inline]
    fn variable(&self, kind: Kind, vr3: u32) -> Result<usize, Failure> {
        if let Target::Variable(access, vr2) = vr::decode(vr3)
            && let Some(i) = self.index.get(access, vr2)
            && kind_of(M::DESCRIPTION.variables[i].ty) == kind
        {
            return Ok(i);
        }
        Err(self.wrong_reference(kind, vr3))
    }

    /// Why `vr3` is no variable of type `kind`: unknown, or of another type (named).
    #[cold]
    fn wrong_reference(&self, kind: Kind, vr3: u32) -> Failure {
        let found = match vr::decode(vr3) {
            Target::Variable(access, vr2) => self
                .index
                .get(access, vr2)
                .map(|i| &M::DESCRIPTION.variables[i])
                .map(|v| format!("'{}' is {}", v.name, with_article(fmi3_type_name(v.ty)))),
            Target::Time => Some("'time' is a Float64".into()),
            Target::EventIndicator(k) if k < M::DESCRIPTION.number_of_event_indicators => {
                Some(format!("event indicator {} is a Float64", k + 1))
            }
            Target::SampleClock if M::SAMPLE_PERIOD.is_some() => {
                Some("the sample clock is a Clock".into())
            }
            _ => None,
        };
        match found {
            Some(what) => Failure::error(format!(
                "value reference {vr3}: {what} variable, not {kind:?}"
            )),
            None => Failure::error(format!("unknown value reference {vr3}")),
        }
    }

    #[inline]
    fn float64_slot(&self, vr3: u32) -> Result<Float64Slot, Failure> {
        match vr::decode(vr3) {
            Target::Time => Ok(Float64Slot::Time),
            Target::EventIndicator(k) if k < M::DESCRIPTION.number_of_event_indicators => {
                Ok(Float64Slot::EventIndicator(k))
            }
            _ => {
                let i = self.variable(Kind::Float64, vr3)?;
                Ok(Float64Slot::Variable(M::DESCRIPTION.variables[i].vr))
            }
        }
    }

    /// The scalar functions take as many values as references (the models have no arrays).
    fn check_counts(n_refs: usize, n_values: usize) -> Result<(), Failure> {
        if n_refs == n_values {
            Ok(())
        } else {
            Err(Failure::error(format!(
                "nValues {n_values} differs from nValueReferences {n_refs}: every variable \
                 of this FMU is a scalar"
            )))
        }
    }

    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> CallResult {
        self.check(allowed::GET)?;
        Self::check_counts(vrs.len(), out.len())?;
        for (&vr3, o) in vrs.iter().zip(out.iter_mut()) {
            *o = match self.float64_slot(vr3)? {
                Float64Slot::Variable(vr2) => self.model.get_real(vr2),
                Float64Slot::Time => self.time,
                Float64Slot::EventIndicator(k) => {
                    self.model.event_indicators(&mut self.indicators);
                    self.indicators[k]
                }
            };
        }
        Ok(fmi3OK)
    }

    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> CallResult {
        self.check(allowed::SET)?;
        Self::check_counts(vrs.len(), values.len())?;
        for (&vr3, &x) in vrs.iter().zip(values) {
            let i = match vr::decode(vr3) {
                Target::Time => {
                    return Err(Failure::error(
                        "cannot set 'time' through fmi3SetFloat64: it is the independent \
                         variable (fmi3SetTime sets it in Model Exchange)",
                    ));
                }
                Target::EventIndicator(k) if k < M::DESCRIPTION.number_of_event_indicators => {
                    return Err(Failure::error(format!(
                        "cannot set event indicator {} (vr {vr3}): it is calculated",
                        k + 1
                    )));
                }
                _ => self.variable(Kind::Float64, vr3)?,
            };
            let v = self.check_settable(i)?;
            if !x.is_finite() {
                return Err(Failure::error(format!(
                    "non-finite value {x} for {}",
                    describe(v)
                )));
            }
            in_range(v, x)?;
            self.model
                .set_real(v.vr, x)
                .map_err(|e| Failure::error(format!("cannot set {} to {x}: {e}", describe(v))))?;
        }
        Ok(fmi3OK)
    }

    /// `fmi3GetInt32` (Integer variables) and `fmi3GetInt64` (Enumerations).
    pub fn get_integer<T: From<i32>>(
        &mut self,
        kind: Kind,
        vrs: &[u32],
        out: &mut [T],
    ) -> CallResult {
        self.check(allowed::GET)?;
        Self::check_counts(vrs.len(), out.len())?;
        for (&vr3, o) in vrs.iter().zip(out.iter_mut()) {
            let v = &M::DESCRIPTION.variables[self.variable(kind, vr3)?];
            *o = T::from(self.model.get_integer(v.vr));
        }
        Ok(fmi3OK)
    }

    /// `fmi3SetInt32` and `fmi3SetInt64`; an Int64 beyond the model's 32 bits is refused.
    pub fn set_integer<T: Copy + Into<i64>>(
        &mut self,
        kind: Kind,
        vrs: &[u32],
        values: &[T],
    ) -> CallResult {
        self.check(allowed::SET)?;
        Self::check_counts(vrs.len(), values.len())?;
        for (&vr3, &x) in vrs.iter().zip(values) {
            let v = self.check_settable(self.variable(kind, vr3)?)?;
            let wide: i64 = x.into();
            let x = i32::try_from(wide).map_err(|_| {
                Failure::error(format!(
                    "cannot set {} to {wide}: outside the model's 32-bit integers",
                    describe(v)
                ))
            })?;
            in_range(v, x.into())?;
            self.model
                .set_integer(v.vr, x)
                .map_err(|e| Failure::error(format!("cannot set {} to {x}: {e}", describe(v))))?;
        }
        Ok(fmi3OK)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [fmi3Boolean]) -> CallResult {
        self.check(allowed::GET)?;
        Self::check_counts(vrs.len(), out.len())?;
        for (&vr3, o) in vrs.iter().zip(out.iter_mut()) {
            let v = &M::DESCRIPTION.variables[self.variable(Kind::Boolean, vr3)?];
            *o = self.model.get_boolean(v.vr) as fmi3Boolean;
        }
        Ok(fmi3OK)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[fmi3Boolean]) -> CallResult {
        self.check(allowed::SET)?;
        Self::check_counts(vrs.len(), values.len())?;
        for (&vr3, &x) in vrs.iter().zip(values) {
            let v = self.check_settable(self.variable(Kind::Boolean, vr3)?)?;
            self.model
                .set_boolean(v.vr, x != fmi3False)
                .map_err(|e| Failure::error(format!("cannot set {} to {x}: {e}", describe(v))))?;
        }
        Ok(fmi3OK)
    }

    /// A getter or setter of a type these models have no variable of (Float32, the other
    /// integer widths, String, Binary, Clock): an empty call is fine, any reference is wrong,
    /// and the message says what the reference is.
    pub fn absent_type(&self, kind: Kind, vrs: &[u32], allowed: Allowed) -> CallResult {
        self.check(allowed)?;
        match vrs.first() {
            Some(&vr3) => Err(self.wrong_reference(kind, vr3)),
            None => Ok(fmi3OK),
        }
    }

    // ---- Co-Simulation ----

    /// `fmi3DoStep`: the step is always completed to `t + h` (no early return, no event to
    /// hand over), so the answer is `lastSuccessfulTime = t + h`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<f64, Failure> {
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
        Ok(self.time)
    }

    // ---- Scheduled Execution ----

    /// The sample clock's period: the value of the model's period parameter.
    fn sample_period(&mut self) -> Result<f64, Failure> {
        let p = M::SAMPLE_PERIOD.ok_or_else(|| Failure::error("the FMU has no clocks"))?;
        Ok(self.model.get_real(p))
    }

    fn check_clock(&self, vr3: u32) -> Result<(), Failure> {
        if vr::decode(vr3) == Target::SampleClock && M::SAMPLE_PERIOD.is_some() {
            Ok(())
        } else {
            Err(self.wrong_reference(Kind::Clock, vr3))
        }
    }

    /// `fmi3GetIntervalDecimal` of the sample clock: its period, "changed" the first time after
    /// initialization and "unchanged" after (the period is a fixed parameter).
    pub fn interval(
        &mut self,
        vrs: &[u32],
        intervals: &mut [f64],
        qualifiers: &mut [u32],
    ) -> CallResult {
        self.check(allowed::INTERVAL)?;
        for (k, &vr3) in vrs.iter().enumerate() {
            self.check_clock(vr3)?;
            intervals[k] = self.sample_period()?;
            qualifiers[k] = if self.interval_reported {
                fmi3IntervalUnchanged
            } else {
                fmi3IntervalChanged
            };
        }
        self.interval_reported = true;
        Ok(fmi3OK)
    }

    /// `fmi3ActivateModelPartition`: one tick of the sample clock at `t`, which must be the
    /// instance's time (the start, then each previous tick plus the period). The partition is
    /// one step of the period, as a CS step of one sample computes it.
    pub fn activate_model_partition(&mut self, clock: u32, t: f64) -> CallResult {
        self.require(Interface::ScheduledExecution)?;
        self.check(allowed::CLOCK_ACTIVATION)?;
        self.check_clock(clock)?;
        let h = self.sample_period()?;
        if !t.is_finite() || !same_time(t, self.time, h) {
            return Err(Failure::error(format!(
                "activationTime {t} is not the sample clock's next tick {} (period {h})",
                self.time
            )));
        }
        // The importer's time, as a CS step takes it, so both interfaces compute the same bits.
        self.model.do_step(t, h).map_err(|e| {
            Failure::error(format!("partition at t = {t} (period {h}) failed: {e}"))
        })?;
        self.time = t + h;
        Ok(fmi3OK)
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
        if self.interface == Interface::CoSimulation {
            return Err(Failure::error(
                "Illegal call sequence: this FMU's Co-Simulation has no event mode \
                 (hasEventMode=\"false\"; events are handled inside fmi3DoStep)",
            ));
        }
        self.check(allowed::ENTER_EVENT)?;
        self.phase = Phase::EventMode;
        Ok(fmi3OK)
    }

    /// `fmi3UpdateDiscreteStates`: one step of the event iteration.
    pub fn update_discrete_states(&mut self) -> Result<EventUpdate, Failure> {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::EVENT)?;
        let u = self.model.update_discrete();
        if u.states_changed {
            self.log_event(format_args!(
                "event at t = {}: states re-initialised",
                self.time
            ));
        }
        Ok(u)
    }

    pub fn enter_continuous_time_mode(&mut self) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::EVENT)?;
        self.phase = Phase::ContinuousTimeMode;
        Ok(fmi3OK)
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
        Ok(fmi3OK)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::CONTINUOUS)?;
        self.check_len("continuousStates", x.len(), self.n_states())?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Failure::error(format!(
                "non-finite value {} for continuous state {i}",
                x[i]
            )));
        }
        self.model.set_states(x);
        Ok(fmi3OK)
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
        Ok(fmi3OK)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::ME_GET)?;
        self.check_len("eventIndicators", z.len(), self.n_indicators())?;
        self.model.event_indicators(z);
        Ok(fmi3OK)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::ME_GET)?;
        self.check_len("continuousStates", x.len(), self.n_states())?;
        self.model.get_states(x);
        Ok(fmi3OK)
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> CallResult {
        self.require(Interface::ModelExchange)?;
        self.check(allowed::NOMINALS)?;
        self.check_len("nominals", x.len(), self.n_states())?;
        self.model.nominals(x);
        Ok(fmi3OK)
    }
}
