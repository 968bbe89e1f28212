//! One FMU instance behind checked calls: every argument length and value reference is
//! verified before the FFI call, every status is classified without trusting its range, and
//! failures become [`FmuError`]s carrying the FMU's own last log message.

use std::ffi::CString;
use std::sync::Arc;

use fmi::fmi2::binding as b;

use crate::calls::{Calls, List, Py, Texts, trace};
use crate::error::{FmuError, ImportError, Status};
use crate::library::ExclusiveClaim;
use crate::library::Library;
use crate::loaded::Shared;
use crate::logger::LogEnv;
use crate::model_info::ValueKind;
use crate::unit::{Interface, UnitOptions};

/// Calls `$name` of the instance's library with the component as first argument. The symbol
/// was verified at load, so the `Err` arm is unreachable in practice but still no panic.
macro_rules! ffi {
    ($self:ident, $name:ident($($arg:expr),* $(,)?)) => {{
        $self.log.clear();
        match $self.lib.binding.$name.as_ref() {
            // SAFETY: the function comes from the FMU library kept loaded by `self.lib`, with
            // the signature of the standard's header; `self.component` is the live instance
            // it created; each caller passes pointers valid for the counts it passes.
            Ok(f) => Ok(unsafe { f($self.component, $($arg),*) }),
            Err(_) => Err($self.refuse(stringify!($name), "the library does not export it".into())),
        }
    }};
}

/// A Model Exchange getter of one array whose length the model description fixes.
macro_rules! me_array_getter {
    ($name:ident, $fmi:ident, $what:literal, $len:ident, $args:literal) => {
        pub fn $name(&mut self, out: &mut [f64]) -> Result<(), FmuError> {
            const CALL: &str = stringify!($fmi);
            self.check_len(CALL, $what, out.len(), self.fmu.desc.info.$len)?;
            if out.is_empty() {
                return Ok(());
            }
            let raw = ffi!(self, $fmi(out.as_mut_ptr(), out.len()))?;
            trace!(self, CALL, raw, $args, List(out), out.len());
            self.status(CALL, raw)
        }
    };
}

pub(crate) struct RawInstance {
    component: b::fmi2Component,
    lib: Arc<Library>,
    log: Box<LogEnv>,
    /// Boxed so its address stays fixed: some FMUs keep the pointer instead of a copy.
    _callbacks: Box<b::fmi2CallbackFunctions>,
    pub fmu: Arc<Shared>,
    name: String,
    /// Simulation time for error messages (start time, then the latest step or event time).
    pub time: Option<f64>,
    /// Set after fmi2Error/fmi2Fatal (or an unusable status): the standard then allows no
    /// further calls but fmi2FreeInstance (and not even that after fmi2Fatal).
    broken: Option<(Status, &'static str)>,
    /// Per value kind and direction (get, set), the references last found valid: a master
    /// passes the same lists every step, and comparing one is cheaper than looking each
    /// reference up again.
    checked: [[Vec<u32>; 2]; 4],
    /// Held while the instance lives, for an FMU that allows one instance per process.
    exclusive: Option<ExclusiveClaim>,
    /// Every call written here (`--fmi-logging`); `None` costs one test per call.
    calls: Option<Box<Calls>>,
}

// SAFETY: an FMI 2.0 instance may be called from any thread as long as calls do not overlap;
// every call here goes through `&mut self`, so moving the instance to another thread is sound.
// The logger environment is Sync (its mutable part is behind a Mutex).
unsafe impl Send for RawInstance {}

impl RawInstance {
    pub fn new(
        fmu: Arc<Shared>,
        name: &str,
        interface: Interface,
        opts: &UnitOptions,
    ) -> Result<RawInstance, ImportError> {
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
        let info = &fmu.desc.info;
        let guid = CString::new(info.guid.as_str())
            .map_err(|_| bad_arg("the GUID contains a NUL byte".into()))?;
        let resources = CString::new(fmu.resource_uri())
            .map_err(|_| bad_arg("the FMU path contains a NUL byte".into()))?;
        // FMI 2.0 §2.2.1 canBeInstantiatedOnlyOncePerProcess: the binary keeps global state,
        // so a second instance of the same loaded library would corrupt the first.
        let exclusive = if fmu.desc.info.once_per_process {
            Some(lib.claim_exclusive(name).map_err(|live| {
                bad_arg(format!(
                    "it declares canBeInstantiatedOnlyOncePerProcess and its instance {live} \
                     holds this process's copy of it (each load of an FMU archive unpacks a \
                     copy of its own, which can hold another instance)"
                ))
            })?)
        } else {
            None
        };
        let calls = opts.call_log.clone().map(|log| {
            Box::new(Calls {
                log,
                instance: name.to_owned(),
            })
        });
        let log = LogEnv::new(name, opts.debug_logging, opts.call_log.clone());
        let callbacks = Box::new(log.callbacks());
        let fmu_type = match interface {
            Interface::CoSimulation => b::fmi2Type_fmi2CoSimulation,
            Interface::ModelExchange => b::fmi2Type_fmi2ModelExchange,
        };
        let instantiate =
            lib.binding
                .fmi2Instantiate
                .as_ref()
                .map_err(|e| ImportError::LoadLibrary {
                    fmu: fmu.path.clone(),
                    library: "fmi2Instantiate".into(),
                    reason: e.to_string(),
                })?;
        // SAFETY: all strings are NUL-terminated CStrings alive during the call; `callbacks`
        // and the `log` it points to are boxed and owned by the instance until after
        // fmi2FreeInstance.
        let component = unsafe {
            instantiate(
                c_name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                logging_on as b::fmi2Boolean,
            )
        };
        if let Some(calls) = &calls {
            calls.text(format_args!(
                "fmi2Instantiate(instanceName={name:?}, fmuType={fmu_type}, guid={:?}, \
                 resourceLocation={:?}, callbacks=fmi2CallbackFunctions(logger={:#x}, \
                 allocateMemory={:#x}, freeMemory={:#x}, stepFinished=0x0, \
                 componentEnvironment={:#x}), visible=0, loggingOn={}) -> {:#x}",
                info.guid,
                fmu.resource_uri(),
                callbacks.logger.map_or(0, |f| f as usize),
                callbacks.allocateMemory.map_or(0, |f| f as usize),
                callbacks.freeMemory.map_or(0, |f| f as usize),
                callbacks.componentEnvironment as usize,
                logging_on as i32,
                component as usize,
            ));
        }
        if component.is_null() {
            let message = log.take_problem().unwrap_or_else(|| {
                "it returned NULL without a message (a GUID that differs from the one compiled \
                 into the binary is a common cause)"
                    .into()
            });
            return Err(ImportError::Instantiation {
                path: fmu.path.clone(),
                instance: name.to_owned(),
                interface: interface.name(),
                message: format!("{message} [GUID in modelDescription.xml: {}]", info.guid),
            });
        }
        let mut instance = RawInstance {
            component,
            lib,
            log,
            _callbacks: callbacks,
            fmu,
            name: name.to_owned(),
            time: None,
            broken: None,
            checked: Default::default(),
            exclusive,
            calls,
        };
        if opts.debug_logging {
            instance.debug_logging_on();
        }
        Ok(instance)
    }

    /// `fmi2SetDebugLogging(loggingOn = true)` with no category named, which turns on every
    /// category (FMI 2.0 §2.1.5). An FMU that lacks the function or refuses is warned about:
    /// its messages still reach the logger, as `loggingOn` at instantiation allows.
    fn debug_logging_on(&mut self) {
        const CALL: &str = "fmi2SetDebugLogging";
        let raw = match ffi!(self, fmi2SetDebugLogging(1, 0, std::ptr::null())) {
            Ok(raw) => raw,
            Err(_) => {
                log::warn!(
                    "instance '{}': --debug-logging: the FMU does not export {CALL}",
                    self.name
                );
                return;
            }
        };
        trace!(self, CALL, raw, "loggingOn=1, nCategories=0, categories=[]");
        if let Err(e) = self.status(CALL, raw) {
            log::warn!("instance '{}': --debug-logging: {e}", self.name);
        }
    }

    pub fn name(&self) -> &str {
        &self.name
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
                format!("the instance is unusable after {earlier} returned {status}"),
            )),
        }
    }

    /// Maps a returned status: Ok for fmi2OK, a logged warning for fmi2Warning, else an error.
    #[inline]
    fn status(&mut self, call: &'static str, raw: b::fmi2Status) -> Result<(), FmuError> {
        if raw == b::fmi2Status_fmi2OK {
            return Ok(());
        }
        self.status_not_ok(call, raw)
    }

    #[cold]
    fn status_not_ok(&mut self, call: &'static str, raw: b::fmi2Status) -> Result<(), FmuError> {
        let Some(status) = Status::from_raw(raw as i32) else {
            return Ok(());
        };
        let message = self.log.take_problem();
        if !status.is_failure() {
            let at = self
                .time
                .map(|t| format!(" at t = {t} s"))
                .unwrap_or_default();
            let msg = message.unwrap_or_default();
            log::warn!(
                "instance '{}': {call}{at} returned fmi2Warning: {msg}",
                self.name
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
            message: message.unwrap_or_else(|| match status {
                Status::Pending => "asynchronous stepping was never requested".into(),
                _ => "the FMU logged no message".into(),
            }),
        })
    }

    fn check_args(
        &mut self,
        call: &'static str,
        kind: ValueKind,
        vrs: &[u32],
        n_values: usize,
    ) -> Result<(), FmuError> {
        self.usable(call)?;
        if vrs.len() != n_values {
            return Err(self.refuse(
                call,
                format!("{} value references but {n_values} values", vrs.len()),
            ));
        }
        // "fmi2Get…" or "fmi2Set…": the two directions keep separate caches.
        let dir = (call.as_bytes().get(4) == Some(&b'S')) as usize;
        let slot = &self.checked[kind as usize][dir];
        // Element by element: these lists are short, and a library memcmp costs more here.
        if slot.len() == vrs.len() && slot.iter().zip(vrs).all(|(a, b)| a == b) {
            return Ok(());
        }
        if let Some(vr) = vrs.iter().find(|&&vr| !self.fmu.vrs.contains(kind, vr)) {
            return Err(self.refuse(
                call,
                format!("no {kind:?} variable has value reference {vr}"),
            ));
        }
        let slot = &mut self.checked[kind as usize][dir];
        slot.clear();
        slot.extend_from_slice(vrs);
        Ok(())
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

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), FmuError> {
        const CALL: &str = "fmi2SetupExperiment";
        self.usable(CALL)?;
        self.time = Some(start);
        let raw = ffi!(
            self,
            fmi2SetupExperiment(
                tolerance.is_some() as b::fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as b::fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        )?;
        trace!(
            self,
            CALL,
            raw,
            "toleranceDefined={}, tolerance={}, startTime={}, stopTimeDefined={}, stopTime={}",
            tolerance.is_some() as i32,
            Py(tolerance.unwrap_or(0.0)),
            Py(start),
            stop.is_some() as i32,
            Py(stop.unwrap_or(0.0))
        );
        self.status(CALL, raw)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi2EnterInitializationMode";
        self.usable(CALL)?;
        let raw = ffi!(self, fmi2EnterInitializationMode())?;
        trace!(self, CALL, raw);
        self.status(CALL, raw)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi2ExitInitializationMode";
        self.usable(CALL)?;
        let raw = ffi!(self, fmi2ExitInitializationMode())?;
        trace!(self, CALL, raw);
        self.status(CALL, raw)
    }

    /// Terminates; after an earlier failure there is nothing left to terminate, so it is a no-op.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        if self.broken.is_some() {
            return Ok(());
        }
        let raw = ffi!(self, fmi2Terminate())?;
        trace!(self, "fmi2Terminate", raw);
        self.status("fmi2Terminate", raw)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        const CALL: &str = "fmi2DoStep";
        self.usable(CALL)?;
        self.time = Some(t);
        // noSetFMUStatePriorToCurrentPoint = true: this master never rolls back.
        let raw = ffi!(self, fmi2DoStep(t, h, 1))?;
        trace!(
            self,
            CALL,
            raw,
            "currentCommunicationPoint={}, communicationStepSize={}, \
             noSetFMUStatePriorToCurrentPoint=1",
            Py(t),
            Py(h)
        );
        self.status(CALL, raw)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: whether a slave that discarded a step wants the
    /// simulation to end. Allowed after fmi2Discard (the instance stays usable then).
    pub fn terminated_status(&mut self) -> Result<bool, FmuError> {
        const CALL: &str = "fmi2GetBooleanStatus";
        self.usable(CALL)?;
        let mut value: b::fmi2Boolean = 0;
        let raw = ffi!(
            self,
            fmi2GetBooleanStatus(b::fmi2StatusKind_fmi2Terminated, &mut value)
        )?;
        trace!(self, CALL, raw, "s=fmi2Terminated, value={value}");
        self.status(CALL, raw)?;
        Ok(value != 0)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`: up to when a slave computed.
    pub fn last_successful_time(&mut self) -> Result<f64, FmuError> {
        const CALL: &str = "fmi2GetRealStatus";
        self.usable(CALL)?;
        let mut value: f64 = f64::NAN;
        let raw = ffi!(
            self,
            fmi2GetRealStatus(b::fmi2StatusKind_fmi2LastSuccessfulTime, &mut value)
        )?;
        trace!(
            self,
            CALL,
            raw,
            "s=fmi2LastSuccessfulTime, value={}",
            Py(value)
        );
        self.status(CALL, raw)?;
        Ok(value)
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2SetReal";
        self.check_args(CALL, ValueKind::Real, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let raw = ffi!(self, fmi2SetReal(vrs.as_ptr(), vrs.len(), values.as_ptr()))?;
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            List(values)
        );
        self.status(CALL, raw)
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2GetReal";
        self.check_args(CALL, ValueKind::Real, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let raw = ffi!(
            self,
            fmi2GetReal(vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        )?;
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            List(&*values)
        );
        self.status(CALL, raw)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2SetInteger";
        self.check_args(CALL, ValueKind::Integer, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let raw = ffi!(
            self,
            fmi2SetInteger(vrs.as_ptr(), vrs.len(), values.as_ptr())
        )?;
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            List(values)
        );
        self.status(CALL, raw)
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2GetInteger";
        self.check_args(CALL, ValueKind::Integer, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let raw = ffi!(
            self,
            fmi2GetInteger(vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        )?;
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            List(&*values)
        );
        self.status(CALL, raw)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2SetBoolean";
        self.check_args(CALL, ValueKind::Boolean, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let ints: Vec<b::fmi2Boolean> = values.iter().map(|&v| v as b::fmi2Boolean).collect();
        let raw = ffi!(self, fmi2SetBoolean(vrs.as_ptr(), vrs.len(), ints.as_ptr()))?;
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            List(&ints[..])
        );
        self.status(CALL, raw)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2GetBoolean";
        self.check_args(CALL, ValueKind::Boolean, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let mut ints: Vec<b::fmi2Boolean> = vec![0; vrs.len()];
        let raw = ffi!(
            self,
            fmi2GetBoolean(vrs.as_ptr(), vrs.len(), ints.as_mut_ptr())
        )?;
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            List(&ints[..])
        );
        self.status(CALL, raw)?;
        for (v, i) in values.iter_mut().zip(ints) {
            *v = i != 0;
        }
        Ok(())
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2SetString";
        self.check_args(CALL, ValueKind::String, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let owned = values
            .iter()
            .map(|v| CString::new(*v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| self.refuse(CALL, "a value contains a NUL byte".into()))?;
        let ptrs: Vec<b::fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let raw = ffi!(self, fmi2SetString(vrs.as_ptr(), vrs.len(), ptrs.as_ptr()))?;
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            Texts(values)
        );
        self.status(CALL, raw)
    }

    /// The values, copied at once: the FMU's pointers are valid only until its next call.
    pub fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2GetString";
        self.check_args(CALL, ValueKind::String, vrs, values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let mut ptrs: Vec<b::fmi2String> = vec![std::ptr::null(); vrs.len()];
        let raw = ffi!(
            self,
            fmi2GetString(vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr())
        )?;
        if raw != b::fmi2Status_fmi2OK {
            trace!(self, CALL, raw, "vr={}, nvr={}", List(vrs), vrs.len());
        }
        self.status(CALL, raw)?;
        for (v, p) in values.iter_mut().zip(ptrs) {
            if p.is_null() {
                return Err(self.refuse(CALL, "the FMU returned a NULL string".into()));
            }
            // SAFETY: the FMU returned a NUL-terminated string it keeps valid until its next
            // call; it is copied before any other call.
            let text = unsafe { std::ffi::CStr::from_ptr(p) };
            *v = text.to_string_lossy().into_owned();
        }
        trace!(
            self,
            CALL,
            raw,
            "vr={}, nvr={}, value={}",
            List(vrs),
            vrs.len(),
            Texts(&*values)
        );
        Ok(())
    }

    // ---- Model Exchange ----

    pub fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        const CALL: &str = "fmi2SetTime";
        self.usable(CALL)?;
        self.time = Some(t);
        let raw = ffi!(self, fmi2SetTime(t))?;
        trace!(self, CALL, raw, "time={}", Py(t));
        self.status(CALL, raw)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        const CALL: &str = "fmi2SetContinuousStates";
        self.check_len(
            CALL,
            "the state vector",
            x.len(),
            self.fmu.desc.info.n_states,
        )?;
        if x.is_empty() {
            return Ok(());
        }
        let raw = ffi!(self, fmi2SetContinuousStates(x.as_ptr(), x.len()))?;
        trace!(self, CALL, raw, "x={}, nx={}", List(x), x.len());
        self.status(CALL, raw)
    }

    me_array_getter!(
        get_continuous_states,
        fmi2GetContinuousStates,
        "the state vector",
        n_states,
        "x={}, nx={}"
    );
    me_array_getter!(
        get_nominals,
        fmi2GetNominalsOfContinuousStates,
        "the nominal vector",
        n_states,
        "x_nominal={}, nx={}"
    );
    me_array_getter!(
        get_derivatives,
        fmi2GetDerivatives,
        "the derivative vector",
        n_states,
        "derivatives={}, nx={}"
    );
    me_array_getter!(
        get_event_indicators,
        fmi2GetEventIndicators,
        "the indicator vector",
        n_event_indicators,
        "eventIndicators={}, ni={}"
    );

    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi2EnterEventMode";
        self.usable(CALL)?;
        let raw = ffi!(self, fmi2EnterEventMode())?;
        trace!(self, CALL, raw);
        self.status(CALL, raw)
    }

    pub fn new_discrete_states(&mut self) -> Result<b::fmi2EventInfo, FmuError> {
        const CALL: &str = "fmi2NewDiscreteStates";
        self.usable(CALL)?;
        let mut info = b::fmi2EventInfo::default();
        let raw = ffi!(self, fmi2NewDiscreteStates(&mut info))?;
        trace!(
            self,
            CALL,
            raw,
            "eventInfo=fmi2EventInfo(newDiscreteStatesNeeded={}, terminateSimulation={}, \
             nominalsOfContinuousStatesChanged={}, valuesOfContinuousStatesChanged={}, \
             nextEventTimeDefined={}, nextEventTime={})",
            info.newDiscreteStatesNeeded,
            info.terminateSimulation,
            info.nominalsOfContinuousStatesChanged,
            info.valuesOfContinuousStatesChanged,
            info.nextEventTimeDefined,
            Py(info.nextEventTime)
        );
        self.status(CALL, raw)?;
        Ok(info)
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        const CALL: &str = "fmi2EnterContinuousTimeMode";
        self.usable(CALL)?;
        let raw = ffi!(self, fmi2EnterContinuousTimeMode())?;
        trace!(self, CALL, raw);
        self.status(CALL, raw)
    }

    /// Returns `(enterEventMode, terminateSimulation)`.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmuError> {
        const CALL: &str = "fmi2CompletedIntegratorStep";
        self.usable(CALL)?;
        let (mut enter, mut terminate) = (0, 0);
        let raw = ffi!(
            self,
            fmi2CompletedIntegratorStep(1, &mut enter, &mut terminate)
        )?;
        trace!(
            self,
            CALL,
            raw,
            "noSetFMUStatePriorToCurrentPoint=1, enterEventMode={enter}, \
             terminateSimulation={terminate}"
        );
        self.status(CALL, raw)?;
        Ok((enter != 0, terminate != 0))
    }
}

impl Drop for RawInstance {
    fn drop(&mut self) {
        if let Some((Status::Fatal, call)) = self.broken {
            // FMI 2.0 §2.1.3: after fmi2Fatal no function may be called, not even this one.
            log::warn!(
                "instance '{}': not freed because {call} returned fmi2Fatal",
                self.name
            );
            // Never freed, so the library's one instance stays taken.
            if let Some(claim) = self.exclusive.take() {
                claim.keep_after_fatal();
            }
            return;
        }
        if let Ok(free) = self.lib.binding.fmi2FreeInstance.as_ref() {
            // SAFETY: the component is live and freed exactly once; the callbacks it may use
            // while freeing are still owned by `self`.
            unsafe { free(self.component) };
            if let Some(calls) = &self.calls {
                calls.call(self.component, "fmi2FreeInstance", None, format_args!(""));
            }
        }
    }
}
