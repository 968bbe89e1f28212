//! A Model Exchange FMU as a [`CoSimUnit`], integrated by `hybrid-ode`'s [`DormandPrince45`]
//! (the default) or [`FixedStepRk4`], as [`UnitOptions::solver`] says.
//!
//! FMI 2.0 ME calling sequence (standard §3.2.1):
//! - after `fmi2ExitInitializationMode` the FMU is in event mode: `fmi2NewDiscreteStates` until
//!   `newDiscreteStatesNeeded` is false, `fmi2EnterContinuousTimeMode`, read states and nominals;
//! - the solver evaluates the model through `fmi2SetTime`, `fmi2SetContinuousStates`,
//!   `fmi2GetDerivatives` and `fmi2GetEventIndicators`; state events (an indicator changes
//!   sign, located by the solver) and time events (`nextEventTime`) run the same event
//!   iteration, re-reading the states if `valuesOfContinuousStatesChanged` and the nominals if
//!   `nominalsOfContinuousStatesChanged`;
//! - `fmi2CompletedIntegratorStep` is called at the end of every communication step (the
//!   solver has no per-step hook) and its `enterEventMode` / `terminateSimulation` honoured.
//!
//! Inputs set between steps stay constant over the next step. Continuous Real inputs are set in
//! continuous-time mode; if that makes an indicator change sign (e.g. a friction break-away
//! caused by an input step), the event is handled at the communication point before
//! integrating. Discrete variables and parameters are set in event mode, followed by an event
//! iteration, as the standard requires.

use std::collections::HashSet;
use std::sync::Arc;

use hybrid_ode::{DormandPrince45, EventOutcome, FixedStepRk4, HybridSystem, Outcome, SolverError};

use crate::error::{FmuError, ImportError, Status};
use crate::instance::RawInstance;
use crate::loaded::Shared;
use crate::me_instance::MeInstance;
use crate::model_info::{ModelInfo, VarType, Variability};
use crate::unit::{
    CoSimUnit, EventSample, EventWatch, Interface, MeSolver, StepEnd, UnitOptions, WatchedValues,
};

/// Relative tolerance when neither the master nor the default experiment gives one.
const DEFAULT_TOLERANCE: f64 = 1e-6;

/// Event iterations (`fmi2NewDiscreteStates` calls) at one instant before giving up.
const MAX_EVENT_ITERATIONS: usize = 1000;

/// Label for failures of the master's solver itself (no FMI function failed).
const SOLVER_CALL: &str = "ModelExchange solver";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    ContinuousTime,
    /// The FMU asked to stop (`terminateSimulation`); the time it asked at.
    Stopped,
    Terminated,
}

/// The master's solver of one unit.
enum Solver {
    Dopri(DormandPrince45),
    /// With the longest internal step allowed (the options' or the default experiment's), if
    /// any: each communication step is one RK4 step unless that is shorter.
    Rk4(FixedStepRk4, f64),
}

impl Solver {
    fn integrate<R: MeInstance>(
        &mut self,
        sys: &mut MeModel<R>,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<Outcome, SolverError<FmuError>> {
        match self {
            Solver::Dopri(s) => s.integrate(sys, t0, t1, x),
            Solver::Rk4(s, h_max) => {
                let h = (t1 - t0).min(*h_max);
                if h > 0.0 {
                    s.set_step_size(h);
                }
                s.integrate(sys, t0, t1, x)
            }
        }
    }

    fn set_time_event(&mut self, t: Option<f64>) {
        match self {
            Solver::Dopri(s) => s.set_time_event(t),
            Solver::Rk4(s, _) => s.set_time_event(t),
        }
    }

    /// After a discontinuity: the adaptive solver searches its step size again.
    fn reset_step_size(&mut self) {
        if let Solver::Dopri(s) = self {
            s.reset_step_size();
        }
    }
}

pub(crate) struct MeUnit<R: MeInstance = RawInstance> {
    model: MeModel<R>,
    solver: Solver,
    /// The relative tolerance in force (the solver's, and the one given to the FMU).
    rtol: f64,
    /// Continuous states at `t`.
    x: Vec<f64>,
    t: f64,
    mode: Mode,
    opts: UnitOptions,
    /// Tolerance given to `setup_experiment`, if any.
    setup_tolerance: Option<f64>,
    /// Indicators at `t` before the inputs changed (valid while `inputs_changed`).
    z_before_inputs: Vec<f64>,
    inputs_changed: bool,
    /// Value references of continuous Real variables (settable in continuous-time mode).
    continuous_reals: HashSet<u32>,
    completed_step_needed: bool,
}

/// The FMU seen as a [`HybridSystem`]; caches the (t, x) last sent to it.
struct MeModel<R> {
    raw: R,
    n_x: usize,
    n_z: usize,
    sent_t: Option<f64>,
    /// States last sent (valid if `sent_x_valid`); reused to avoid allocating per evaluation.
    sent_x: Vec<f64>,
    sent_x_valid: bool,
    nominals: Vec<f64>,
    /// What to read either side of each event, when the master asked (see
    /// [`CoSimUnit::watch_events`]), and the events seen since it last took them.
    watch: Option<EventWatch>,
    samples: Vec<EventSample>,
}

impl<R: MeInstance> MeModel<R> {
    fn send(&mut self, t: f64, x: &[f64]) -> Result<(), FmuError> {
        if self.sent_t != Some(t) {
            self.raw.set_time(t)?;
            self.sent_t = Some(t);
        }
        if !self.sent_x_valid || self.sent_x != x {
            self.sent_x_valid = false;
            self.raw.set_continuous_states(x)?;
            self.remember_sent(x);
        }
        Ok(())
    }

    fn remember_sent(&mut self, x: &[f64]) {
        self.sent_x.clear();
        self.sent_x.extend_from_slice(x);
        self.sent_x_valid = true;
    }

    /// Event iteration in event mode; ends in continuous-time mode unless the FMU asks to stop.
    /// Writes changed states into `x`.
    fn event_iteration(&mut self, x: &mut [f64]) -> Result<EventOutcome, FmuError> {
        let mut outcome = EventOutcome::default();
        let mut nominals_changed = false;
        let mut converged = false;
        for _ in 0..MAX_EVENT_ITERATIONS {
            let info = self.raw.new_discrete_states()?;
            outcome.terminate |= info.terminate_simulation;
            outcome.states_changed |= info.values_changed;
            nominals_changed |= info.nominals_changed;
            outcome.next_time_event = info.next_event_time;
            if !info.new_discrete_states_needed || outcome.terminate {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(self.raw.refuse(
                self.raw.event_call(),
                format!(
                    "newDiscreteStatesNeeded is still true after {MAX_EVENT_ITERATIONS} iterations"
                ),
            ));
        }
        if outcome.terminate {
            return Ok(outcome);
        }
        self.raw.enter_continuous_time_mode()?;
        if outcome.states_changed {
            self.sent_x_valid = false;
            self.raw.get_continuous_states(x)?;
            self.remember_sent(x);
        }
        if nominals_changed {
            self.raw.get_nominals(&mut self.nominals)?;
        }
        Ok(outcome)
    }

    /// Enters event mode at `(t, x)` and runs the event iteration.
    fn event_at(&mut self, t: f64, x: &mut [f64]) -> Result<EventOutcome, FmuError> {
        self.send(t, x)?;
        self.event_here(t, x)
    }

    /// Enters event mode where the FMU is (time `t`, states `x` sent) and runs the event
    /// iteration, reading the watched variables before and after it.
    fn event_here(&mut self, t: f64, x: &mut [f64]) -> Result<EventOutcome, FmuError> {
        let before = self.read_watched()?;
        self.raw.enter_event_mode()?;
        let outcome = self.event_iteration(x)?;
        if let Some(before) = before {
            let after = self.read_watched()?.unwrap_or_default();
            self.samples.push(EventSample {
                time: t,
                before,
                after,
            });
        }
        Ok(outcome)
    }

    /// The watched variables' values now, if any are watched.
    fn read_watched(&mut self) -> Result<Option<WatchedValues>, FmuError> {
        let Some(w) = &self.watch else {
            return Ok(None);
        };
        let mut v = WatchedValues {
            reals: vec![0.0; w.reals.len()],
            integers: vec![0; w.integers.len()],
            booleans: vec![false; w.booleans.len()],
            strings: vec![String::new(); w.strings.len()],
        };
        if !w.reals.is_empty() {
            self.raw.get_real(&w.reals, &mut v.reals)?;
        }
        if !w.integers.is_empty() {
            self.raw.get_integer(&w.integers, &mut v.integers)?;
        }
        if !w.booleans.is_empty() {
            self.raw.get_boolean(&w.booleans, &mut v.booleans)?;
        }
        if !w.strings.is_empty() {
            self.raw.get_string(&w.strings, &mut v.strings)?;
        }
        Ok(Some(v))
    }
}

impl<R: MeInstance> HybridSystem for MeModel<R> {
    type Error = FmuError;

    fn n_states(&self) -> usize {
        self.n_x
    }

    fn n_indicators(&self) -> usize {
        self.n_z
    }

    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), FmuError> {
        self.send(t, x)?;
        self.raw.get_derivatives(dx)
    }

    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), FmuError> {
        self.send(t, x)?;
        self.raw.get_event_indicators(z)
    }

    fn handle_event(&mut self, t: f64, x: &mut [f64]) -> Result<EventOutcome, FmuError> {
        self.event_at(t, x)
    }
}

/// Whether an indicator changed sign from `z0` to `z1`, by `hybrid-ode`'s crossing rule (zero
/// counts as positive when leaving it upwards).
fn crossed(z0: f64, z1: f64) -> bool {
    if z0 > 0.0 {
        z1 <= 0.0
    } else if z0 < 0.0 {
        z1 >= 0.0
    } else {
        z1 < 0.0
    }
}

impl MeUnit<RawInstance> {
    pub fn new(fmu: Arc<Shared>, name: &str, opts: &UnitOptions) -> Result<MeUnit, ImportError> {
        let info = &fmu.desc.info;
        let (n_x, n_z) = (info.n_states, info.n_event_indicators);
        let continuous_reals = info
            .variables
            .iter()
            .filter(|v| v.ty == VarType::Real && v.variability == Variability::Continuous)
            .map(|v| v.vr)
            .collect();
        let raw = RawInstance::new(fmu, name, Interface::ModelExchange, opts)?;
        Ok(MeUnit::with_instance(raw, n_x, n_z, continuous_reals, opts))
    }
}

impl<R: MeInstance> MeUnit<R> {
    /// The unit over an instantiated `raw` with `n_x` states and `n_z` event indicators;
    /// `continuous_reals` are the references settable in continuous-time mode.
    pub fn with_instance(
        raw: R,
        n_x: usize,
        n_z: usize,
        continuous_reals: HashSet<u32>,
        opts: &UnitOptions,
    ) -> MeUnit<R> {
        let completed_step_needed = raw.completed_step_needed();
        MeUnit {
            model: MeModel {
                raw,
                n_x,
                n_z,
                sent_t: None,
                sent_x: Vec::with_capacity(n_x),
                sent_x_valid: false,
                nominals: vec![1.0; n_x],
                watch: None,
                samples: Vec::new(),
            },
            solver: match opts.solver {
                MeSolver::Dopri => Solver::Dopri(DormandPrince45::default()),
                MeSolver::Rk4 => Solver::Rk4(FixedStepRk4::new(1.0), f64::INFINITY),
            },
            rtol: DEFAULT_TOLERANCE,
            x: vec![0.0; n_x],
            t: 0.0,
            mode: Mode::Instantiated,
            opts: opts.clone(),
            setup_tolerance: None,
            z_before_inputs: vec![0.0; n_z],
            inputs_changed: false,
            continuous_reals,
            completed_step_needed,
        }
    }

    fn raw(&mut self) -> &mut R {
        &mut self.model.raw
    }

    /// Marks the unit stopped at its current time (the FMU asked for `terminateSimulation`).
    fn stop(&mut self) -> StepEnd {
        self.mode = Mode::Stopped;
        log::info!(
            "instance '{}': the FMU asked to end the simulation (terminateSimulation) at t = {} s",
            self.model.raw.name(),
            self.t
        );
        StepEnd::Terminated { time: self.t }
    }

    /// Configures the solver from the options, the setup tolerance and the default experiment.
    fn configure_solver(&mut self) {
        let de = self.model.raw.info().default_experiment.unwrap_or_default();
        let rtol = [self.opts.tolerance, self.setup_tolerance, de.tolerance]
            .into_iter()
            .flatten()
            .find(|t| t.is_finite() && *t > 0.0)
            .unwrap_or(DEFAULT_TOLERANCE);
        let h_max = [self.opts.max_solver_step, de.step]
            .into_iter()
            .flatten()
            .find(|h| h.is_finite() && *h > 0.0)
            .unwrap_or(f64::INFINITY);
        self.rtol = rtol;
        let atol = rtol * self.nominal_scale();
        match &mut self.solver {
            Solver::Dopri(s) => {
                s.rtol = rtol;
                s.atol = atol;
                s.h_max = h_max;
                s.h_min = s.h_min.min(h_max);
            }
            Solver::Rk4(_, longest) => *longest = h_max,
        }
    }

    /// The solver has one absolute tolerance: `rtol` times the smallest state nominal, so the
    /// smallest-scaled state still gets `rtol` relative accuracy near zero.
    fn nominal_scale(&self) -> f64 {
        self.model
            .nominals
            .iter()
            .copied()
            .filter(|n| n.is_finite() && *n > 0.0)
            .fold(f64::INFINITY, f64::min)
            .clamp(1e-6, 1.0)
    }

    /// After an event iteration the master ran (not the solver): sync the solver's time event.
    /// Returns whether the FMU asked to terminate (the unit is then stopped).
    fn after_master_event(&mut self, outcome: EventOutcome) -> bool {
        if outcome.terminate {
            self.stop();
            return true;
        }
        self.solver.set_time_event(outcome.next_time_event);
        self.solver.reset_step_size();
        self.configure_solver(); // the nominals may have changed
        false
    }

    /// Indicators at the current point, kept to detect sign changes caused by new inputs.
    fn remember_indicators(&mut self) -> Result<(), FmuError> {
        if !self.inputs_changed {
            let (t, x) = (self.t, std::mem::take(&mut self.x));
            let r = self.model.indicators(t, &x, &mut self.z_before_inputs);
            self.x = x;
            r?;
            self.inputs_changed = true;
        }
        Ok(())
    }

    /// Sets values in event mode with an event iteration (discrete variables, parameters).
    fn set_in_event_mode(
        &mut self,
        set: impl FnOnce(&mut R) -> Result<(), FmuError>,
    ) -> Result<(), FmuError> {
        let (t, mut x) = (self.t, std::mem::take(&mut self.x));
        let r = (|| {
            self.model.send(t, &x)?;
            self.model.raw.enter_event_mode()?;
            set(&mut self.model.raw)?;
            self.model.event_iteration(&mut x)
        })();
        self.x = x;
        // A request to terminate here ends the run at the next step, at this time.
        self.after_master_event(r?);
        self.inputs_changed = false;
        Ok(())
    }

    /// Sets values: directly, except discrete ones in continuous-time mode.
    fn set_values(
        &mut self,
        all_continuous: bool,
        set: impl FnOnce(&mut R) -> Result<(), FmuError>,
    ) -> Result<(), FmuError> {
        match self.mode {
            Mode::ContinuousTime if all_continuous => {
                self.remember_indicators()?;
                set(self.raw())
            }
            Mode::ContinuousTime => self.set_in_event_mode(set),
            _ => set(self.raw()),
        }
    }

    fn solver_error(&self, e: SolverError<FmuError>) -> FmuError {
        let time = match &e {
            SolverError::TooManyEvents { t, .. }
            | SolverError::StepSizeTooSmall { t, .. }
            | SolverError::NonFinite { t, .. } => Some(*t),
            _ => Some(self.t),
        };
        match e {
            SolverError::System { source, .. } => source,
            other => FmuError {
                instance: self.model.raw.name().to_owned(),
                call: SOLVER_CALL,
                time,
                status: Status::Error,
                message: other.to_string(),
            },
        }
    }

    fn step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        match self.mode {
            Mode::ContinuousTime => {}
            Mode::Stopped => return Ok(StepEnd::Terminated { time: self.t }),
            other => {
                return Err(self.model.raw.refuse(
                    self.model.raw.step_call(),
                    format!(
                        "illegal call sequence: the unit is in mode {other:?}, not after \
                         exit_initialization"
                    ),
                ));
            }
        }
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(self.model.raw.refuse(
                SOLVER_CALL,
                format!("step [{t}, {t} + {h}] is not a finite step with h > 0"),
            ));
        }
        // Masters compute t = t0 + i*h, which may differ from our t + h by rounding only.
        if (t - self.t).abs() > 1e-6 * h + 4.0 * f64::EPSILON * t.abs() {
            return Err(self.model.raw.refuse(
                SOLVER_CALL,
                format!(
                    "the step starts at t = {t} s but the unit is at t = {} s",
                    self.t
                ),
            ));
        }
        self.t = t;
        self.model.raw.set_message_time(t);
        let mut x = std::mem::take(&mut self.x);
        let r = self.step_inner(t, t + h, &mut x);
        self.x = x;
        r
    }

    fn step_inner(&mut self, t0: f64, t1: f64, x: &mut [f64]) -> Result<StepEnd, FmuError> {
        if self.inputs_changed {
            self.inputs_changed = false;
            let mut z = vec![0.0; self.model.n_z];
            self.model.indicators(t0, x, &mut z)?;
            if self
                .z_before_inputs
                .iter()
                .zip(&z)
                .any(|(&a, &b)| crossed(a, b))
            {
                let outcome = self.model.event_at(t0, x)?;
                if self.after_master_event(outcome) {
                    return Ok(StepEnd::Terminated { time: t0 });
                }
            }
        }
        let outcome = self
            .solver
            .integrate(&mut self.model, t0, t1, x)
            .map_err(|e| self.solver_error(e))?;
        self.t = outcome.t;
        if outcome.terminated {
            return Ok(self.stop());
        }
        self.t = t1;
        self.model.send(t1, x)?;
        if self.completed_step_needed {
            let (enter_event, terminate) = self.model.raw.completed_integrator_step()?;
            if terminate {
                return Ok(self.stop());
            }
            if enter_event {
                let outcome = self.model.event_here(t1, x)?;
                if self.after_master_event(outcome) {
                    return Ok(StepEnd::Terminated { time: t1 });
                }
            }
        }
        Ok(StepEnd::Completed)
    }

    fn finish_initialization(&mut self) -> Result<(), FmuError> {
        let mut x = std::mem::take(&mut self.x);
        let r = (|| {
            let outcome = self.model.event_iteration(&mut x)?;
            if outcome.terminate {
                return Ok(outcome);
            }
            self.model.raw.get_continuous_states(&mut x)?;
            self.model.raw.get_nominals(&mut self.model.nominals)?;
            self.model.sent_t = Some(self.t);
            self.model.remember_sent(&x);
            Ok(outcome)
        })();
        self.x = x;
        let outcome = r?;
        self.mode = Mode::ContinuousTime;
        // Asked to stop at once: the first step reports it, at the start time.
        self.after_master_event(outcome);
        Ok(())
    }
}

impl<R: MeInstance> CoSimUnit for MeUnit<R> {
    fn instance_name(&self) -> &str {
        self.model.raw.name()
    }

    fn info(&self) -> &ModelInfo {
        self.model.raw.info()
    }

    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        self.t = start;
        self.setup_tolerance = tolerance;
        self.configure_solver();
        let rtol = self.rtol;
        self.raw().setup_experiment(Some(rtol), start, stop)
    }

    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.raw().enter_initialization_mode()?;
        self.mode = Mode::Initialization;
        Ok(())
    }

    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.raw().exit_initialization_mode()?;
        self.finish_initialization()
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        let all_continuous = vrs.iter().all(|vr| self.continuous_reals.contains(vr));
        self.set_values(all_continuous, |raw| raw.set_real(vrs, values))
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.raw().get_real(vrs, values)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        self.set_values(vrs.is_empty(), |raw| raw.set_integer(vrs, values))
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        self.raw().get_integer(vrs, values)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        // A String is never continuous: in continuous-time mode it is set in event mode.
        self.set_values(false, |raw| raw.set_string(vrs, values))
    }

    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        self.raw().get_string(vrs, values)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        self.set_values(vrs.is_empty(), |raw| raw.set_boolean(vrs, values))
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        self.raw().get_boolean(vrs, values)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        self.step(t, h)
    }

    fn watch_events(&mut self, watch: &EventWatch) -> Result<(), FmuError> {
        self.model.watch = (!watch.is_empty()).then(|| watch.clone());
        Ok(())
    }

    fn take_events(&mut self) -> Vec<EventSample> {
        std::mem::take(&mut self.model.samples)
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.mode = Mode::Terminated;
        self.raw().terminate()
    }

    /// The master's solver integrates any interval.
    fn can_vary_step(&self) -> bool {
        true
    }
}
