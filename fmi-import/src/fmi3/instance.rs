//! One FMI 3.0 instance behind checked calls, in the master's value kinds: the master's
//! references (one per scalar or array element, see `fmi_schema::fmi3`) are turned into
//! per-type FMI 3.0 calls by a [`Plan`] made once per reference list, every value converted
//! with its range checked (an Int8 input set to 300 is refused naming it), every status
//! classified, and failures carry the FMU's own last log message.

use std::collections::BTreeMap;
use std::ffi::{CStr, CString, c_char};
use std::sync::Arc;

use fmi_schema::fmi3::Fmi3Type;
use fmi_sys::fmi3 as b;

use super::Shared3;
use super::library::Library3;
use crate::error::{FmuError, ImportError, Status};
use crate::logger::LogEnv;
use crate::model_info::{ModelInfo, ValueKind};
use crate::unit::{Interface, UnitOptions};

/// Calls `$name` of the instance's library with the instance as first argument. The symbol
/// was verified at load, so the `Err` arm is unreachable in practice but still no panic.
macro_rules! ffi {
    ($self:ident, $name:ident($($arg:expr),* $(,)?)) => {{
        $self.log.clear();
        match $self.lib.binding.$name.as_ref() {
            // SAFETY: the function comes from the FMU library kept loaded by `self.lib`, with
            // the signature of the standard's header; `self.instance` is the live instance it
            // created; each caller passes pointers valid for the counts it passes.
            Ok(f) => Ok(unsafe { f($self.instance, $($arg),*) }),
            Err(_) => Err($self.refuse(stringify!($name), "the library does not export it".into())),
        }
    }};
}

/// One FMI 3.0 get or set call of a plan: the variables of one type, each once.
#[derive(Debug, Clone)]
struct Call {
    ty: Fmi3Type,
    /// The FMI 3.0 references, one per variable.
    vrs: Vec<u32>,
    /// Index into the description's variables, per entry of `vrs`.
    vars: Vec<usize>,
    /// Values the call exchanges: the sum of the variables' lengths.
    n_values: usize,
    /// `(position in the master's list, position in the call's values)`.
    picks: Vec<(usize, usize)>,
    /// Whether every value of the call is picked: a set need not read the others first.
    full: bool,
}

/// How one list of the master's references is read or written.
#[derive(Debug, Clone)]
struct Plan {
    calls: Vec<Call>,
    /// One call of scalars in the master's order: the values pass straight through.
    identity: bool,
}

/// A list of the master's references and its plan.
type Cached = (Vec<u32>, Plan);

/// The FMI 3.0 get/set function of a type, for messages.
fn call_name(ty: Fmi3Type, set: bool) -> &'static str {
    use Fmi3Type::*;
    match (ty, set) {
        (Float32, false) => "fmi3GetFloat32",
        (Float32, true) => "fmi3SetFloat32",
        (Float64, false) => "fmi3GetFloat64",
        (Float64, true) => "fmi3SetFloat64",
        (Int8, false) => "fmi3GetInt8",
        (Int8, true) => "fmi3SetInt8",
        (UInt8, false) => "fmi3GetUInt8",
        (UInt8, true) => "fmi3SetUInt8",
        (Int16, false) => "fmi3GetInt16",
        (Int16, true) => "fmi3SetInt16",
        (UInt16, false) => "fmi3GetUInt16",
        (UInt16, true) => "fmi3SetUInt16",
        (Int32, false) => "fmi3GetInt32",
        (Int32, true) => "fmi3SetInt32",
        (UInt32, false) => "fmi3GetUInt32",
        (UInt32, true) => "fmi3SetUInt32",
        (Int64 | Enumeration, false) => "fmi3GetInt64",
        (Int64 | Enumeration, true) => "fmi3SetInt64",
        (UInt64, false) => "fmi3GetUInt64",
        (UInt64, true) => "fmi3SetUInt64",
        (Boolean, false) => "fmi3GetBoolean",
        (Boolean, true) => "fmi3SetBoolean",
        (String, false) => "fmi3GetString",
        (String, true) => "fmi3SetString",
        (Binary, false) => "fmi3GetBinary",
        (Binary, true) => "fmi3SetBinary",
        (Clock, false) => "fmi3GetClock",
        (Clock, true) => "fmi3SetClock",
    }
}

/// Hexadecimal digits of bytes (Binary values as the master's Strings).
pub(crate) fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(2 * bytes.len());
    for b in bytes {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// Bytes of hexadecimal digits (either case); `None` if odd in length or not hexadecimal.
pub(crate) fn unhex(text: &str) -> Option<Vec<u8>> {
    let t = text.trim();
    if !t.len().is_multiple_of(2) {
        return None;
    }
    (0..t.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(t.get(i..i + 2)?, 16).ok())
        .collect()
}

pub(crate) struct Raw3 {
    instance: b::fmi3Instance,
    lib: Arc<Library3>,
    /// Boxed so its address, the instance environment, stays fixed.
    log: Box<LogEnv>,
    pub fmu: Arc<Shared3>,
    name: String,
    /// Simulation time for error messages.
    pub time: Option<f64>,
    /// Set after fmi3Error/fmi3Fatal: the standard then allows no further calls but
    /// fmi3FreeInstance (and not even that after fmi3Fatal).
    broken: Option<(Status, &'static str)>,
    /// Per value kind and direction (get, set): the last list of references and its plan.
    plans: [[Option<Cached>; 2]; 4],
    /// `tolerance, start, stop` for fmi3EnterInitializationMode (FMI 3.0 has no setup call).
    experiment: (Option<f64>, f64, Option<f64>),
}

// SAFETY: an FMI 3.0 instance may be called from any thread as long as calls do not overlap
// (§2.2.1); every call here goes through `&mut self`. The logger environment is Sync.
unsafe impl Send for Raw3 {}

/// The log callback: FMI 3.0's is not variadic, so it is Rust, into the FMI 2.0 logger's
/// environment.
unsafe extern "C" fn log_message(
    env: b::fmi3InstanceEnvironment,
    status: b::fmi3Status,
    category: b::fmi3String,
    message: b::fmi3String,
) {
    // A panic must not unwind into C; a lost log line is the lesser evil.
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: the environment is the `LogEnv` given at instantiation, kept alive by the
        // instance until after fmi3FreeInstance; it is only accessed through `&`.
        let env = unsafe { &*(env as *const LogEnv) };
        // SAFETY: the FMU passes NULL or NUL-terminated strings valid during the callback.
        let (category, message) = unsafe { (text(category), text(message)) };
        env.record(status as i32, &category, &message);
    });
}

/// Copies a C string; NULL becomes "".
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the duration of the call.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-NULL and NUL-terminated per this function's contract.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

impl Raw3 {
    pub fn new(
        fmu: Arc<Shared3>,
        name: &str,
        interface: Interface,
        opts: &UnitOptions,
    ) -> Result<Raw3, ImportError> {
        if opts.call_log.is_some() {
            // A dropped setting would be a silent gap in the log the user asked for.
            return Err(ImportError::UnsupportedFeature {
                path: fmu.path.clone(),
                feature: format!(
                    "--fmi-logging does not log FMI 3.0 calls yet (instance '{name}' is FMI 3.0; \
                     --debug-logging shows its messages)"
                ),
            });
        }
        // With loggingOn the FMU logs every category (FMI 3.0 §2.3.1), as --debug-logging asks.
        let logging_on = opts.logging_on || opts.debug_logging;
        let lib = match interface {
            Interface::CoSimulation => fmu.cs_lib.clone(),
            Interface::ModelExchange => fmu.me_lib.clone(),
        }
        .ok_or_else(|| ImportError::UnsupportedInterface {
            path: fmu.path.clone(),
            interface: interface.name(),
        })?;
        let bad_arg = |reason: String| ImportError::InvalidArgument {
            path: fmu.path.clone(),
            reason,
        };
        let c_name = CString::new(name)
            .map_err(|_| bad_arg(format!("instance name {name:?} contains a NUL byte")))?;
        let token = CString::new(fmu.desc.info.guid.as_str())
            .map_err(|_| bad_arg("the instantiationToken contains a NUL byte".into()))?;
        let resources = CString::new(fmu.resource_path())
            .map_err(|_| bad_arg("the FMU path contains a NUL byte".into()))?;
        let log = LogEnv::new(name, opts.debug_logging, None);
        let env = &*log as *const LogEnv as b::fmi3InstanceEnvironment;
        let instance = match interface {
            Interface::CoSimulation => {
                let f = lib
                    .binding
                    .fmi3InstantiateCoSimulation
                    .as_ref()
                    .map_err(|e| ImportError::LoadLibrary {
                        fmu: fmu.path.clone(),
                        library: "fmi3InstantiateCoSimulation".into(),
                        reason: e.to_string(),
                    })?;
                // SAFETY: the strings are NUL-terminated CStrings alive during the call; the
                // environment is the boxed `log`, owned by the instance until after
                // fmi3FreeInstance. No event mode, no early return, no intermediate update:
                // the master steps on its grid, as FMPy does by default.
                unsafe {
                    f(
                        c_name.as_ptr(),
                        token.as_ptr(),
                        resources.as_ptr(),
                        false,
                        logging_on,
                        false,
                        false,
                        std::ptr::null(),
                        0,
                        env,
                        Some(log_message),
                        None,
                    )
                }
            }
            Interface::ModelExchange => {
                let f = lib
                    .binding
                    .fmi3InstantiateModelExchange
                    .as_ref()
                    .map_err(|e| ImportError::LoadLibrary {
                        fmu: fmu.path.clone(),
                        library: "fmi3InstantiateModelExchange".into(),
                        reason: e.to_string(),
                    })?;
                // SAFETY: as above.
                unsafe {
                    f(
                        c_name.as_ptr(),
                        token.as_ptr(),
                        resources.as_ptr(),
                        false,
                        logging_on,
                        env,
                        Some(log_message),
                    )
                }
            }
        };
        if instance.is_null() {
            let message = log.take_problem().unwrap_or_else(|| {
                "it returned NULL without a message (an instantiationToken that differs from \
                 the one compiled into the binary is a common cause)"
                    .into()
            });
            return Err(ImportError::Instantiation {
                path: fmu.path.clone(),
                instance: name.to_owned(),
                interface: interface.name(),
                message: format!(
                    "{message} [instantiationToken in modelDescription.xml: {}]",
                    fmu.desc.info.guid
                ),
            });
        }
        Ok(Raw3 {
            instance,
            lib,
            log,
            fmu,
            name: name.to_owned(),
            time: None,
            broken: None,
            plans: Default::default(),
            experiment: (None, 0.0, None),
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn info(&self) -> &ModelInfo {
        &self.fmu.desc.info
    }

    /// An error for a call the importer refused to make.
    #[cold]
    pub fn refuse(&self, call: &'static str, reason: String) -> FmuError {
        FmuError {
            instance: self.name.clone(),
            call,
            time: self.time,
            status: Status::Error,
            message: format!("not called: {reason}"),
        }
    }

    #[inline]
    fn usable(&self, call: &'static str) -> Result<(), FmuError> {
        match self.broken {
            None => Ok(()),
            Some((status, earlier)) => Err(self.refuse(
                call,
                format!(
                    "the instance is unusable after {earlier} returned {}",
                    status.spelled_for(earlier)
                ),
            )),
        }
    }

    /// Maps a returned status: Ok for fmi3OK, a logged warning for fmi3Warning, else an error.
    #[inline]
    fn status(&mut self, call: &'static str, raw: b::fmi3Status) -> Result<(), FmuError> {
        if raw == b::fmi3Status_fmi3OK {
            return Ok(());
        }
        self.status_not_ok(call, raw)
    }

    #[cold]
    fn status_not_ok(&mut self, call: &'static str, raw: b::fmi3Status) -> Result<(), FmuError> {
        // FMI 3.0 has no pending status: 5 is as invalid as any other code past fmi3Fatal.
        let status = match raw as i32 {
            5 => Status::Invalid(5),
            code => match Status::from_raw(code) {
                None => return Ok(()),
                Some(s) => s,
            },
        };
        let message = self.log.take_problem();
        if status == Status::Warning {
            let at = self
                .time
                .map(|t| format!(" at t = {t} s"))
                .unwrap_or_default();
            log::warn!(
                "instance '{}': {call}{at} returned fmi3Warning: {}",
                self.name,
                message.unwrap_or_default()
            );
            return Ok(());
        }
        if status != Status::Discard {
            self.broken = Some((status, call));
        }
        Err(FmuError {
            instance: self.name.clone(),
            call,
            time: self.time,
            status,
            // The status itself is named by the error's display, in FMI 3.0's spelling.
            message: message.unwrap_or_else(|| "the FMU logged no message".into()),
        })
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) {
        self.time = Some(start);
        self.experiment = (tolerance, start, stop);
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi3EnterInitializationMode";
        self.usable(CALL)?;
        let (tolerance, start, stop) = self.experiment;
        let raw = ffi!(
            self,
            fmi3EnterInitializationMode(
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        )?;
        self.status(CALL, raw)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi3ExitInitializationMode";
        self.usable(CALL)?;
        let raw = ffi!(self, fmi3ExitInitializationMode())?;
        self.status(CALL, raw)
    }

    /// Terminates; after an earlier failure there is nothing left to terminate.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        if self.broken.is_some() {
            return Ok(());
        }
        let raw = ffi!(self, fmi3Terminate())?;
        self.status("fmi3Terminate", raw)
    }

    /// `fmi3DoStep`: `(eventHandlingNeeded, terminateSimulation, earlyReturn,
    /// lastSuccessfulTime)`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(bool, bool, bool, f64), FmuError> {
        const CALL: &str = "fmi3DoStep";
        self.usable(CALL)?;
        self.time = Some(t);
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
        // noSetFMUStatePriorToCurrentPoint = true: this master never rolls back.
        let raw = ffi!(
            self,
            fmi3DoStep(
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last
            )
        )?;
        match self.status(CALL, raw) {
            Ok(()) => Ok((event, terminate, early, last)),
            // A discarded step with terminateSimulation is the FMU asking to stop.
            Err(e) if e.status == Status::Discard && terminate => Ok((event, true, early, last)),
            Err(e) => Err(e),
        }
    }

    // ---- Model Exchange ----

    pub fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        const CALL: &str = "fmi3SetTime";
        self.usable(CALL)?;
        self.time = Some(t);
        let raw = ffi!(self, fmi3SetTime(t))?;
        self.status(CALL, raw)
    }

    fn check_len(
        &self,
        call: &'static str,
        what: &str,
        got: usize,
        expected: usize,
    ) -> Result<(), FmuError> {
        self.usable(call)?;
        if got != expected {
            return Err(self.refuse(
                call,
                format!("{what} has length {got}, the model declares {expected}"),
            ));
        }
        Ok(())
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi3SetContinuousStates";
        self.check_len(CALL, "the state vector", x.len(), self.info().n_states)?;
        if x.is_empty() {
            return Ok(());
        }
        let raw = ffi!(self, fmi3SetContinuousStates(x.as_ptr(), x.len()))?;
        self.status(CALL, raw)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi3GetContinuousStates";
        self.check_len(CALL, "the state vector", x.len(), self.info().n_states)?;
        if x.is_empty() {
            return Ok(());
        }
        let raw = ffi!(self, fmi3GetContinuousStates(x.as_mut_ptr(), x.len()))?;
        self.status(CALL, raw)
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi3GetNominalsOfContinuousStates";
        self.check_len(CALL, "the nominal vector", x.len(), self.info().n_states)?;
        if x.is_empty() {
            return Ok(());
        }
        let raw = ffi!(
            self,
            fmi3GetNominalsOfContinuousStates(x.as_mut_ptr(), x.len())
        )?;
        self.status(CALL, raw)
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi3GetContinuousStateDerivatives";
        self.check_len(
            CALL,
            "the derivative vector",
            dx.len(),
            self.info().n_states,
        )?;
        if dx.is_empty() {
            return Ok(());
        }
        let raw = ffi!(
            self,
            fmi3GetContinuousStateDerivatives(dx.as_mut_ptr(), dx.len())
        )?;
        self.status(CALL, raw)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi3GetEventIndicators";
        self.check_len(
            CALL,
            "the indicator vector",
            z.len(),
            self.info().n_event_indicators,
        )?;
        if z.is_empty() {
            return Ok(());
        }
        let raw = ffi!(self, fmi3GetEventIndicators(z.as_mut_ptr(), z.len()))?;
        self.status(CALL, raw)
    }

    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi3EnterEventMode";
        self.usable(CALL)?;
        let raw = ffi!(self, fmi3EnterEventMode())?;
        self.status(CALL, raw)
    }

    pub fn update_discrete_states(&mut self) -> Result<crate::me_instance::EventInfo, FmuError> {
        const CALL: &str = "fmi3UpdateDiscreteStates";
        self.usable(CALL)?;
        let (mut need, mut term, mut nominals, mut values, mut defined, mut next) =
            (false, false, false, false, false, 0.0);
        let raw = ffi!(
            self,
            fmi3UpdateDiscreteStates(
                &mut need,
                &mut term,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next
            )
        )?;
        self.status(CALL, raw)?;
        Ok(crate::me_instance::EventInfo {
            new_discrete_states_needed: need,
            terminate_simulation: term,
            nominals_changed: nominals,
            values_changed: values,
            next_event_time: defined.then_some(next),
        })
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi3EnterContinuousTimeMode";
        self.usable(CALL)?;
        let raw = ffi!(self, fmi3EnterContinuousTimeMode())?;
        self.status(CALL, raw)
    }

    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmuError> {
        const CALL: &str = "fmi3CompletedIntegratorStep";
        self.usable(CALL)?;
        let (mut enter, mut terminate) = (false, false);
        let raw = ffi!(
            self,
            fmi3CompletedIntegratorStep(true, &mut enter, &mut terminate)
        )?;
        self.status(CALL, raw)?;
        Ok((enter, terminate))
    }

    // ---- values ----

    /// The plan for `vrs` of `kind` (the cached one when the list is the last one).
    fn plan(
        &mut self,
        kind: ValueKind,
        set: bool,
        vrs: &[u32],
        n_values: usize,
        call: &'static str,
    ) -> Result<Plan, FmuError> {
        self.usable(call)?;
        if vrs.len() != n_values {
            return Err(self.refuse(
                call,
                format!("{} value references but {n_values} values", vrs.len()),
            ));
        }
        let slot = &mut self.plans[kind as usize][set as usize];
        if let Some((last, plan)) = slot
            && last.as_slice() == vrs
        {
            return Ok(plan.clone());
        }
        let plan = self.make_plan(kind, vrs, call)?;
        self.plans[kind as usize][set as usize] = Some((vrs.to_vec(), plan.clone()));
        Ok(plan)
    }

    fn make_plan(
        &self,
        kind: ValueKind,
        vrs: &[u32],
        call: &'static str,
    ) -> Result<Plan, FmuError> {
        let desc = &self.fmu.desc;
        // per FMI 3.0 type: per variable, its offset in the call's values
        let mut calls: BTreeMap<u8, (Call, BTreeMap<usize, usize>)> = BTreeMap::new();
        for (p, &vr) in vrs.iter().enumerate() {
            let Some(el) = self.fmu.element(kind, vr) else {
                return Err(self.refuse(
                    call,
                    format!("no {kind:?} variable has value reference {vr}"),
                ));
            };
            let var = &desc.variables[el.variable];
            let (c, offsets) = calls.entry(var.ty as u8).or_insert_with(|| {
                (
                    Call {
                        ty: var.ty,
                        vrs: Vec::new(),
                        vars: Vec::new(),
                        n_values: 0,
                        picks: Vec::new(),
                        full: false,
                    },
                    BTreeMap::new(),
                )
            });
            let offset = *offsets.entry(el.variable).or_insert_with(|| {
                let o = c.n_values;
                c.vrs.push(var.vr);
                c.vars.push(el.variable);
                c.n_values += var.len();
                o
            });
            c.picks.push((p, offset + el.index));
        }
        let mut calls: Vec<Call> = calls.into_values().map(|(c, _)| c).collect();
        for c in &mut calls {
            let mut seen = vec![false; c.n_values];
            for &(_, o) in &c.picks {
                seen[o] = true;
            }
            c.full = seen.iter().all(|&s| s);
        }
        let identity = calls.len() == 1
            && calls[0].n_values == vrs.len()
            && calls[0].picks.iter().all(|&(p, o)| p == o);
        Ok(Plan { calls, identity })
    }

    /// A value's name for messages: the element of the call's values at `offset`.
    fn value_name(&self, c: &Call, offset: usize) -> String {
        let mut o = offset;
        for &v in &c.vars {
            let var = &self.fmu.desc.variables[v];
            if o < var.len() {
                return var.element_name(o);
            }
            o -= var.len();
        }
        "?".into()
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        let plan = self.plan(ValueKind::Real, false, vrs, values.len(), "fmi3GetFloat64")?;
        if vrs.is_empty() {
            return Ok(());
        }
        if plan.identity && plan.calls[0].ty == Fmi3Type::Float64 {
            let c = &plan.calls[0];
            let raw = ffi!(
                self,
                fmi3GetFloat64(
                    c.vrs.as_ptr(),
                    c.vrs.len(),
                    values.as_mut_ptr(),
                    values.len()
                )
            )?;
            return self.status("fmi3GetFloat64", raw);
        }
        for c in &plan.calls {
            let buf = self.get_floats(c)?;
            for &(p, o) in &c.picks {
                values[p] = buf[o];
            }
        }
        Ok(())
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        let plan = self.plan(ValueKind::Real, true, vrs, values.len(), "fmi3SetFloat64")?;
        if vrs.is_empty() {
            return Ok(());
        }
        if plan.identity && plan.calls[0].ty == Fmi3Type::Float64 {
            let c = &plan.calls[0];
            let raw = ffi!(
                self,
                fmi3SetFloat64(c.vrs.as_ptr(), c.vrs.len(), values.as_ptr(), values.len())
            )?;
            return self.status("fmi3SetFloat64", raw);
        }
        for c in &plan.calls {
            let mut buf = if c.full {
                vec![0.0; c.n_values]
            } else {
                self.get_floats(c)?
            };
            for &(p, o) in &c.picks {
                buf[o] = values[p];
            }
            self.set_floats(c, &buf)?;
        }
        Ok(())
    }

    fn get_floats(&mut self, c: &Call) -> Result<Vec<f64>, FmuError> {
        let call = call_name(c.ty, false);
        match c.ty {
            Fmi3Type::Float64 => {
                let mut buf = vec![0.0f64; c.n_values];
                let raw = ffi!(
                    self,
                    fmi3GetFloat64(c.vrs.as_ptr(), c.vrs.len(), buf.as_mut_ptr(), buf.len())
                )?;
                self.status(call, raw)?;
                Ok(buf)
            }
            Fmi3Type::Float32 => {
                let mut buf = vec![0.0f32; c.n_values];
                let raw = ffi!(
                    self,
                    fmi3GetFloat32(c.vrs.as_ptr(), c.vrs.len(), buf.as_mut_ptr(), buf.len())
                )?;
                self.status(call, raw)?;
                Ok(buf.into_iter().map(f64::from).collect())
            }
            other => Err(self.refuse(call, format!("a {} is not a Real", other.name()))),
        }
    }

    fn set_floats(&mut self, c: &Call, buf: &[f64]) -> Result<(), FmuError> {
        let call = call_name(c.ty, true);
        match c.ty {
            Fmi3Type::Float64 => {
                let raw = ffi!(
                    self,
                    fmi3SetFloat64(c.vrs.as_ptr(), c.vrs.len(), buf.as_ptr(), buf.len())
                )?;
                self.status(call, raw)
            }
            Fmi3Type::Float32 => {
                // Rounded to the nearest Float32, as the FMU's type holds it.
                let narrow: Vec<f32> = buf.iter().map(|&x| x as f32).collect();
                let raw = ffi!(
                    self,
                    fmi3SetFloat32(c.vrs.as_ptr(), c.vrs.len(), narrow.as_ptr(), narrow.len())
                )?;
                self.status(call, raw)
            }
            other => Err(self.refuse(call, format!("a {} is not a Real", other.name()))),
        }
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        let plan = self.plan(ValueKind::Integer, false, vrs, values.len(), "fmi3GetInt32")?;
        if vrs.is_empty() {
            return Ok(());
        }
        if plan.identity && plan.calls[0].ty == Fmi3Type::Int32 {
            let c = &plan.calls[0];
            let raw = ffi!(
                self,
                fmi3GetInt32(
                    c.vrs.as_ptr(),
                    c.vrs.len(),
                    values.as_mut_ptr(),
                    values.len()
                )
            )?;
            return self.status("fmi3GetInt32", raw);
        }
        for c in &plan.calls {
            let buf = self.get_ints(c)?;
            for &(p, o) in &c.picks {
                values[p] = i32::try_from(buf[o]).map_err(|_| {
                    self.refuse(
                        call_name(c.ty, false),
                        format!(
                            "{} '{}' is {}, beyond the master's 32-bit Integer",
                            c.ty.name(),
                            self.value_name(c, o),
                            buf[o]
                        ),
                    )
                })?;
            }
        }
        Ok(())
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        let plan = self.plan(ValueKind::Integer, true, vrs, values.len(), "fmi3SetInt32")?;
        if vrs.is_empty() {
            return Ok(());
        }
        for c in &plan.calls {
            let (lo, hi) = c.ty.integer_range().unwrap_or((i128::MIN, i128::MAX));
            for &(p, o) in &c.picks {
                let x = i128::from(values[p]);
                if x < lo || x > hi {
                    return Err(self.refuse(
                        call_name(c.ty, true),
                        format!(
                            "{} '{}' cannot hold {x} (its range is {lo} to {hi})",
                            c.ty.name(),
                            self.value_name(c, o)
                        ),
                    ));
                }
            }
            let mut buf = if c.full {
                vec![0i128; c.n_values]
            } else {
                self.get_ints(c)?
            };
            for &(p, o) in &c.picks {
                buf[o] = i128::from(values[p]);
            }
            self.set_ints(c, &buf)?;
        }
        Ok(())
    }

    fn get_ints(&mut self, c: &Call) -> Result<Vec<i128>, FmuError> {
        let call = call_name(c.ty, false);
        macro_rules! get {
            ($f:ident, $t:ty) => {{
                let mut buf: Vec<$t> = vec![0; c.n_values];
                let raw = ffi!(
                    self,
                    $f(c.vrs.as_ptr(), c.vrs.len(), buf.as_mut_ptr(), buf.len())
                )?;
                self.status(call, raw)?;
                Ok(buf.into_iter().map(i128::from).collect())
            }};
        }
        use Fmi3Type::*;
        match c.ty {
            Int8 => get!(fmi3GetInt8, i8),
            UInt8 => get!(fmi3GetUInt8, u8),
            Int16 => get!(fmi3GetInt16, i16),
            UInt16 => get!(fmi3GetUInt16, u16),
            Int32 => get!(fmi3GetInt32, i32),
            UInt32 => get!(fmi3GetUInt32, u32),
            Int64 | Enumeration => get!(fmi3GetInt64, i64),
            UInt64 => get!(fmi3GetUInt64, u64),
            other => Err(self.refuse(call, format!("a {} is not an Integer", other.name()))),
        }
    }

    /// Values already checked against the type's range.
    fn set_ints(&mut self, c: &Call, buf: &[i128]) -> Result<(), FmuError> {
        let call = call_name(c.ty, true);
        macro_rules! set {
            ($f:ident, $t:ty) => {{
                let narrow: Vec<$t> = buf
                    .iter()
                    .map(|&x| <$t>::try_from(x).unwrap_or_default())
                    .collect();
                let raw = ffi!(
                    self,
                    $f(c.vrs.as_ptr(), c.vrs.len(), narrow.as_ptr(), narrow.len())
                )?;
                self.status(call, raw)
            }};
        }
        use Fmi3Type::*;
        match c.ty {
            Int8 => set!(fmi3SetInt8, i8),
            UInt8 => set!(fmi3SetUInt8, u8),
            Int16 => set!(fmi3SetInt16, i16),
            UInt16 => set!(fmi3SetUInt16, u16),
            Int32 => set!(fmi3SetInt32, i32),
            UInt32 => set!(fmi3SetUInt32, u32),
            Int64 | Enumeration => set!(fmi3SetInt64, i64),
            UInt64 => set!(fmi3SetUInt64, u64),
            other => Err(self.refuse(call, format!("a {} is not an Integer", other.name()))),
        }
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        const CALL: &str = "fmi3GetBoolean";
        let plan = self.plan(ValueKind::Boolean, false, vrs, values.len(), CALL)?;
        if vrs.is_empty() {
            return Ok(());
        }
        for c in &plan.calls {
            let buf = self.get_bools(c)?;
            for &(p, o) in &c.picks {
                values[p] = buf[o];
            }
        }
        Ok(())
    }

    fn get_bools(&mut self, c: &Call) -> Result<Vec<bool>, FmuError> {
        const CALL: &str = "fmi3GetBoolean";
        // Read as bytes: a C `bool` other than 0 or 1 would be undefined behaviour as a Rust
        // bool, and any nonzero byte means true.
        let mut buf: Vec<u8> = vec![0; c.n_values];
        let raw = ffi!(
            self,
            fmi3GetBoolean(
                c.vrs.as_ptr(),
                c.vrs.len(),
                buf.as_mut_ptr().cast::<bool>(),
                buf.len()
            )
        )?;
        self.status(CALL, raw)?;
        Ok(buf.into_iter().map(|b| b != 0).collect())
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        const CALL: &str = "fmi3SetBoolean";
        let plan = self.plan(ValueKind::Boolean, true, vrs, values.len(), CALL)?;
        if vrs.is_empty() {
            return Ok(());
        }
        for c in &plan.calls {
            let mut buf = if c.full {
                vec![false; c.n_values]
            } else {
                self.get_bools(c)?
            };
            for &(p, o) in &c.picks {
                buf[o] = values[p];
            }
            let raw = ffi!(
                self,
                fmi3SetBoolean(c.vrs.as_ptr(), c.vrs.len(), buf.as_ptr(), buf.len())
            )?;
            self.status(CALL, raw)?;
        }
        Ok(())
    }

    pub fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        let plan = self.plan(ValueKind::String, false, vrs, values.len(), "fmi3GetString")?;
        if vrs.is_empty() {
            return Ok(());
        }
        for c in &plan.calls {
            let buf = self.get_texts(c)?;
            for &(p, o) in &c.picks {
                values[p] = buf[o].clone();
            }
        }
        Ok(())
    }

    /// String values, or Binary ones as hexadecimal digits; copied at once (the FMU's
    /// pointers are valid only until its next call).
    fn get_texts(&mut self, c: &Call) -> Result<Vec<String>, FmuError> {
        let call = call_name(c.ty, false);
        match c.ty {
            Fmi3Type::String => {
                let mut ptrs: Vec<b::fmi3String> = vec![std::ptr::null(); c.n_values];
                let raw = ffi!(
                    self,
                    fmi3GetString(c.vrs.as_ptr(), c.vrs.len(), ptrs.as_mut_ptr(), ptrs.len())
                )?;
                self.status(call, raw)?;
                ptrs.iter()
                    .map(|&p| {
                        if p.is_null() {
                            return Err(self.refuse(call, "the FMU returned a NULL string".into()));
                        }
                        // SAFETY: a NUL-terminated string the FMU keeps valid until its next
                        // call; copied before any other call.
                        Ok(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
                    })
                    .collect()
            }
            Fmi3Type::Binary => {
                let mut sizes: Vec<usize> = vec![0; c.n_values];
                let mut ptrs: Vec<b::fmi3Binary> = vec![std::ptr::null(); c.n_values];
                let raw = ffi!(
                    self,
                    fmi3GetBinary(
                        c.vrs.as_ptr(),
                        c.vrs.len(),
                        sizes.as_mut_ptr(),
                        ptrs.as_mut_ptr(),
                        ptrs.len()
                    )
                )?;
                self.status(call, raw)?;
                sizes
                    .iter()
                    .zip(&ptrs)
                    .map(|(&n, &p)| {
                        if n == 0 {
                            return Ok(String::new());
                        }
                        if p.is_null() {
                            return Err(self.refuse(call, format!("the FMU returned NULL for a value of {n} bytes")));
                        }
                        if n > fmi_schema::MAX_ARRAY * 64 {
                            return Err(self.refuse(call, format!("the FMU returned a value of {n} bytes, more than this importer reads")));
                        }
                        // SAFETY: the FMU returned `n` bytes at `p`, valid until its next call;
                        // copied before any other call.
                        Ok(hex(unsafe { std::slice::from_raw_parts(p, n) }))
                    })
                    .collect()
            }
            other => Err(self.refuse(call, format!("a {} is not a String", other.name()))),
        }
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        let plan = self.plan(ValueKind::String, true, vrs, values.len(), "fmi3SetString")?;
        if vrs.is_empty() {
            return Ok(());
        }
        for c in &plan.calls {
            let call = call_name(c.ty, true);
            let mut buf = if c.full {
                vec![String::new(); c.n_values]
            } else {
                self.get_texts(c)?
            };
            for &(p, o) in &c.picks {
                buf[o] = values[p].to_owned();
            }
            match c.ty {
                Fmi3Type::String => {
                    let owned = buf
                        .iter()
                        .map(|v| CString::new(v.as_str()))
                        .collect::<Result<Vec<_>, _>>()
                        .map_err(|_| self.refuse(call, "a value contains a NUL byte".into()))?;
                    let ptrs: Vec<b::fmi3String> = owned.iter().map(|s| s.as_ptr()).collect();
                    let raw = ffi!(
                        self,
                        fmi3SetString(c.vrs.as_ptr(), c.vrs.len(), ptrs.as_ptr(), ptrs.len())
                    )?;
                    self.status(call, raw)?;
                }
                Fmi3Type::Binary => {
                    let mut bytes = Vec::with_capacity(buf.len());
                    for (o, text) in buf.iter().enumerate() {
                        bytes.push(unhex(text).ok_or_else(|| {
                            self.refuse(
                                call,
                                format!(
                                    "Binary '{}' is given \"{text}\", not hexadecimal digits in pairs",
                                    self.value_name(c, o)
                                ),
                            )
                        })?);
                    }
                    let sizes: Vec<usize> = bytes.iter().map(Vec::len).collect();
                    let ptrs: Vec<b::fmi3Binary> = bytes.iter().map(|v| v.as_ptr()).collect();
                    let raw = ffi!(
                        self,
                        fmi3SetBinary(
                            c.vrs.as_ptr(),
                            c.vrs.len(),
                            sizes.as_ptr(),
                            ptrs.as_ptr(),
                            ptrs.len()
                        )
                    )?;
                    self.status(call, raw)?;
                }
                other => {
                    return Err(self.refuse(call, format!("a {} is not a String", other.name())));
                }
            }
        }
        Ok(())
    }
}

impl Drop for Raw3 {
    fn drop(&mut self) {
        if let Some((Status::Fatal, call)) = self.broken {
            // FMI 3.0 §2.2.3: after fmi3Fatal no function may be called, not even this one.
            log::warn!(
                "instance '{}': not freed because {call} returned fmi3Fatal",
                self.name
            );
            return;
        }
        if let Ok(free) = self.lib.binding.fmi3FreeInstance.as_ref() {
            // SAFETY: the instance is live and freed exactly once; the environment it may use
            // while freeing is still owned by `self`.
            unsafe { free(self.instance) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_values_are_hexadecimal_text_both_ways() {
        assert_eq!(hex(&[0x0a, 0xff, 0x00]), "0aff00");
        assert_eq!(unhex("0aFF00"), Some(vec![0x0a, 0xff, 0x00]));
        assert_eq!(unhex(""), Some(vec![]));
        assert_eq!(unhex("abc"), None);
        assert_eq!(unhex("zz"), None);
        assert_eq!(unhex("é1"), None);
    }
}
