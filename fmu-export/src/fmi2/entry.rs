//! The C entry points, generic over the model. All raw-pointer handling of the exported FMUs is
//! here: pointers are checked before use, arrays of length 0 may be NULL, and every call runs
//! under `catch_unwind` so a panic becomes `fmi2Fatal` with a logged reason instead of an abort
//! of the importer.

use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

use crate::c_args::{out, panic_text, slice, slice_mut, text};
use crate::fmi2::abi::*;
use crate::fmi2::instance::{
    CallResult, Failure, INSTANCE_MAGIC, Instance, Interface, Phase, Snapshot, allowed,
};
use crate::fmi2::logger::{LOG_STATUS_ERROR, Logger};
use crate::model::Model;
use crate::uri::resource_path;

#[cfg(panic = "abort")]
compile_error!(
    "fmu-export needs panic = \"unwind\": with panic = \"abort\" catch_unwind cannot keep a \
     model panic from aborting the importer"
);

/// Runs `f` on the instance behind `c`, with the uniform error and panic handling.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] for the same model and not yet freed.
unsafe fn with<M: Model>(
    c: fmi2Component,
    func: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Error; // no instance, hence no logger to tell
    }
    // SAFETY: per the contract above `c` points to a live `Instance<M>` that the importer uses
    // from one thread at a time; the magic check catches the most common misuse (freed pointer).
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.magic != INSTANCE_MAGIC {
        return fmi2Error;
    }
    if inst.logger.log_calls() {
        inst.logger.log_call(func);
    }
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(status)) => status,
        Ok(Err(fail)) => failed(inst, func, fail),
        Err(p) => panicked(inst, func, &*p),
    }
}

/// A call's [`Failure`]: logged, and the instance moved to `Error` or `Fatal`.
#[cold]
fn failed<M: Model>(inst: &mut Instance<M>, func: &str, fail: Failure) -> fmi2Status {
    let status = fail.status;
    inst.logger.log(
        status,
        Logger::category_for(status),
        format_args!("{func}: {}", fail.message),
    );
    if status == fmi2Fatal {
        inst.phase = Phase::Fatal;
    } else if status == fmi2Error && inst.phase != Phase::Fatal {
        inst.phase = Phase::Error;
    }
    status
}

/// A panic caught at the boundary: logged, and the instance is unusable (`Fatal`).
#[cold]
fn panicked<M: Model>(
    inst: &mut Instance<M>,
    func: &str,
    p: &(dyn std::any::Any + Send),
) -> fmi2Status {
    inst.phase = Phase::Fatal;
    inst.logger.log(
        fmi2Fatal,
        Logger::category_for(fmi2Fatal),
        format_args!("{func}: internal error (panic): {}", panic_text(p)),
    );
    fmi2Fatal
}

pub fn types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn version() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// Arguments as for `fmi2Instantiate`.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(|| {
        // SAFETY: a non-NULL callback struct is valid for the duration of this call; we copy it.
        let Some(cb) = (unsafe { functions.as_ref() }).copied() else {
            return ptr::null_mut();
        };
        // SAFETY: strings from the importer are NUL-terminated or NULL.
        let name = unsafe { text(instance_name) };
        let logger = Logger::new(
            cb.logger,
            cb.componentEnvironment,
            name.as_deref().unwrap_or("?"),
            logging_on != fmi2False,
        );
        let fail = |msg: String| {
            logger.log(
                fmi2Error,
                LOG_STATUS_ERROR,
                format_args!("fmi2Instantiate: {msg}"),
            );
            ptr::null_mut()
        };
        if cb.logger.is_none() {
            return ptr::null_mut();
        }
        let Some(name) = name else {
            return fail("instanceName is NULL".into());
        };
        let md = M::DESCRIPTION;
        let interface = match fmu_type {
            fmi2ModelExchange if md.model_exchange => Interface::ModelExchange,
            fmi2CoSimulation if md.co_simulation => Interface::CoSimulation,
            fmi2ModelExchange | fmi2CoSimulation => {
                return fail(format!(
                    "{} does not implement the requested interface (fmuType {fmu_type})",
                    md.model_identifier
                ));
            }
            other => return fail(format!("invalid fmuType {other}")),
        };
        // SAFETY: as above.
        match unsafe { text(guid) } {
            Some(g) if g == md.guid => {}
            Some(g) => {
                return fail(format!(
                    "wrong GUID '{g}' for instance '{name}': this FMU is {} with GUID '{}'",
                    md.model_identifier, md.guid
                ));
            }
            None => return fail("fmuGUID is NULL".into()),
        }
        // SAFETY: as above.
        let resources = unsafe { text(resource_location) }.and_then(|u| resource_path(&u));
        let inst = Box::new(Instance::<M>::new(interface, logger, resources));
        Box::into_raw(inst) as fmi2Component
    });
    r.unwrap_or(ptr::null_mut())
}

/// # Safety
/// `c` as for `with`.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: `c` came from `instantiate::<M>` (checked by the magic) and is freed once:
        // the magic is cleared before the box is dropped.
        unsafe {
            let p = c as *mut Instance<M>;
            if (*p).magic != INSTANCE_MAGIC {
                return;
            }
            (*p).magic = 0;
            for s in std::mem::take(&mut (*p).states) {
                drop(Box::from_raw(s as *mut Snapshot<M>));
            }
            drop(Box::from_raw(p));
        }
    });
}

/// # Safety
/// Arguments as for `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` per contract; `categories` holds `n` strings.
    unsafe {
        with::<M>(c, "fmi2SetDebugLogging", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let mut cats = Vec::with_capacity(n);
            for (k, &p) in slice(categories, n, "categories")?.iter().enumerate() {
                let cat = text(p).ok_or_else(|| Failure::error(format!("category {k} is NULL")))?;
                let known = M::DESCRIPTION.log_categories.contains(&cat.as_str());
                if !known {
                    return Err(Failure::error(format!("unknown log category '{cat}'")));
                }
                cats.push(cat);
            }
            i.logger.set_debug_logging(on != fmi2False, &cats);
            Ok(fmi2OK)
        })
    }
}

macro_rules! simple {
    ($(#[$m:meta])* $name:ident, $fmi:literal, $method:ident) => {
        $(#[$m])*
        /// # Safety
        /// `c` as for the FMI function.
        pub unsafe fn $name<M: Model>(c: fmi2Component) -> fmi2Status {
            // SAFETY: `c` per contract.
            unsafe { with::<M>(c, $fmi, |i| i.$method()) }
        }
    };
}

simple!(
    enter_initialization_mode,
    "fmi2EnterInitializationMode",
    enter_initialization_mode
);
simple!(
    exit_initialization_mode,
    "fmi2ExitInitializationMode",
    exit_initialization_mode
);
simple!(terminate, "fmi2Terminate", terminate);
simple!(reset, "fmi2Reset", reset);
simple!(enter_event_mode, "fmi2EnterEventMode", enter_event_mode);
simple!(
    enter_continuous_time_mode,
    "fmi2EnterContinuousTimeMode",
    enter_continuous_time_mode
);

/// # Safety
/// Arguments as for `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2SetupExperiment", |i| {
            i.setup_experiment(start, (stop_defined != fmi2False).then_some(stop))
        })
    }
}

macro_rules! getset {
    ($get:ident, $set:ident, $fget:literal, $fset:literal, $t:ty, $iget:ident, $iset:ident) => {
        /// # Safety
        /// Arguments as for the FMI getter.
        pub unsafe fn $get<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *mut $t,
        ) -> fmi2Status {
            // SAFETY: `c` per contract; both arrays hold `n` elements.
            unsafe {
                with::<M>(c, $fget, |i| {
                    let vrs = slice(vr, n, "vr")?;
                    let out = slice_mut(value, n, "value")?;
                    i.$iget(vrs, out)
                })
            }
        }

        /// # Safety
        /// Arguments as for the FMI setter.
        pub unsafe fn $set<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *const $t,
        ) -> fmi2Status {
            // SAFETY: `c` per contract; both arrays hold `n` elements.
            unsafe {
                with::<M>(c, $fset, |i| {
                    let vrs = slice(vr, n, "vr")?;
                    let vals = slice(value, n, "value")?;
                    i.$iset(vrs, vals)
                })
            }
        }
    };
}

getset!(
    get_real,
    set_real,
    "fmi2GetReal",
    "fmi2SetReal",
    fmi2Real,
    get_real,
    set_real
);
getset!(
    get_integer,
    set_integer,
    "fmi2GetInteger",
    "fmi2SetInteger",
    fmi2Integer,
    get_integer,
    set_integer
);
getset!(
    get_boolean,
    set_boolean,
    "fmi2GetBoolean",
    "fmi2SetBoolean",
    fmi2Boolean,
    get_boolean,
    set_boolean
);

/// # Safety
/// Arguments as for `fmi2GetString`.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` per contract; arrays hold `n` elements.
    unsafe {
        with::<M>(c, "fmi2GetString", |i| {
            let vrs = slice(vr, n, "vr")?;
            slice_mut(value, n, "value")?;
            i.string_access(vrs, allowed::GET)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2SetString`.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` per contract; arrays hold `n` elements.
    unsafe {
        with::<M>(c, "fmi2SetString", |i| {
            let vrs = slice(vr, n, "vr")?;
            slice(value, n, "value")?;
            i.string_access(vrs, allowed::SET)
        })
    }
}

// ---- FMU state ----

fn registered<M: Model>(i: &Instance<M>, s: fmi2FMUstate) -> Result<*mut Snapshot<M>, Failure> {
    if s.is_null() {
        return Err(Failure::error("FMUstate is NULL"));
    }
    if !i.states.contains(&(s as usize)) {
        return Err(Failure::error(
            "FMUstate was not created by this instance or was already freed",
        ));
    }
    Ok(s as *mut Snapshot<M>)
}

/// Stores `snap` in `*slot`: reuses the state already there if it is ours, else allocates one.
fn store<M: Model>(i: &mut Instance<M>, slot: &mut fmi2FMUstate, snap: Snapshot<M>) {
    if !slot.is_null() && i.states.contains(&(*slot as usize)) {
        // SAFETY: registered pointers are live boxes owned by this instance.
        unsafe { *(*slot as *mut Snapshot<M>) = snap };
    } else {
        let p = Box::into_raw(Box::new(snap));
        i.states.push(p as usize);
        *slot = p as fmi2FMUstate;
    }
}

/// # Safety
/// Arguments as for `fmi2GetFMUstate`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2GetFMUstate", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let slot = out(state, "FMUstate")?;
            let snap = i.snapshot();
            store(i, slot, snap);
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2SetFMUstate`.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2SetFMUstate", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let p = registered(i, state)?;
            // SAFETY: registered pointers are live boxes owned by this instance.
            let snap = (*p).clone();
            let cs_phase = matches!(snap.phase, Phase::StepComplete);
            let me_phase = matches!(snap.phase, Phase::EventMode | Phase::ContinuousTimeMode);
            if (cs_phase && i.interface != Interface::CoSimulation)
                || (me_phase && i.interface != Interface::ModelExchange)
            {
                return Err(Failure::error(format!(
                    "FMUstate in state {:?} does not fit a {:?} instance",
                    snap.phase, i.interface
                )));
            }
            i.restore(&snap);
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2FreeFMUstate`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2FreeFMUstate", |i| {
            let slot = out(state, "FMUstate")?;
            if slot.is_null() {
                return Ok(fmi2OK);
            }
            let p = registered(i, *slot)?;
            i.states.retain(|&s| s != p as usize);
            // SAFETY: registered, hence a live box owned by this instance, now unregistered.
            drop(Box::from_raw(p));
            *slot = ptr::null_mut();
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2SerializedFMUstateSize", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let p = registered(i, state)?;
            let o = out(size, "size")?;
            // SAFETY: registered pointers are live boxes owned by this instance.
            *o = (*p).serialize().len();
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2SerializeFMUstate`.
pub unsafe fn serialize<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: `c` per contract; `bytes` holds `size` bytes.
    unsafe {
        with::<M>(c, "fmi2SerializeFMUstate", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let p = registered(i, state)?;
            let data = (*p).serialize();
            if size < data.len() {
                return Err(Failure::error(format!(
                    "buffer of {size} bytes is smaller than the state's {} bytes",
                    data.len()
                )));
            }
            let buf = slice_mut(bytes as *mut u8, size, "serializedState")?;
            buf[..data.len()].copy_from_slice(&data);
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2DeSerializeFMUstate`.
pub unsafe fn deserialize<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` per contract; `bytes` holds `size` bytes.
    unsafe {
        with::<M>(c, "fmi2DeSerializeFMUstate", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let data = slice(bytes as *const u8, size, "serializedState")?;
            let slot = out(state, "FMUstate")?;
            let snap = Snapshot::<M>::deserialize(data).map_err(|e| Failure::error(e.0))?;
            store(i, slot, snap);
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2GetDirectionalDerivative`.
pub unsafe fn directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2GetDirectionalDerivative", |i| {
            i.check(allowed::GET)?;
            Err(Failure::error(
                "not provided: providesDirectionalDerivative is false",
            ))
        })
    }
}

// ---- Model Exchange ----

/// # Safety
/// Arguments as for `fmi2NewDiscreteStates`.
pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2NewDiscreteStates", |i| {
            let o = out(info, "eventInfo")?;
            let u = i.new_discrete_states()?;
            *o = fmi2EventInfo {
                newDiscreteStatesNeeded: u.new_discrete_states_needed as fmi2Boolean,
                terminateSimulation: u.terminate as fmi2Boolean,
                nominalsOfContinuousStatesChanged: u.nominals_changed as fmi2Boolean,
                valuesOfContinuousStatesChanged: u.states_changed as fmi2Boolean,
                nextEventTimeDefined: u.next_time_event.is_some() as fmi2Boolean,
                nextEventTime: u.next_time_event.unwrap_or(0.0),
            };
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2CompletedIntegratorStep`.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2CompletedIntegratorStep", |i| {
            let e = out(enter_event_mode, "enterEventMode")?;
            let t = out(terminate, "terminateSimulation")?;
            *e = i.completed_integrator_step()? as fmi2Boolean;
            *t = fmi2False;
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2SetTime`.
pub unsafe fn set_time<M: Model>(c: fmi2Component, t: fmi2Real) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe { with::<M>(c, "fmi2SetTime", |i| i.set_time(t)) }
}

/// # Safety
/// Arguments as for `fmi2SetContinuousStates`.
pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: `c` per contract; `x` holds `nx` values.
    unsafe {
        with::<M>(c, "fmi2SetContinuousStates", |i| {
            i.set_continuous_states(slice(x, nx, "x")?)
        })
    }
}

macro_rules! me_array {
    ($name:ident, $fmi:literal, $what:literal, $method:ident) => {
        /// # Safety
        /// Arguments as for the FMI function.
        pub unsafe fn $name<M: Model>(c: fmi2Component, a: *mut fmi2Real, n: usize) -> fmi2Status {
            // SAFETY: `c` per contract; `a` holds `n` values.
            unsafe { with::<M>(c, $fmi, |i| i.$method(slice_mut(a, n, $what)?)) }
        }
    };
}

me_array!(
    get_derivatives,
    "fmi2GetDerivatives",
    "derivatives",
    get_derivatives
);
me_array!(
    get_event_indicators,
    "fmi2GetEventIndicators",
    "eventIndicators",
    get_event_indicators
);
me_array!(
    get_continuous_states,
    "fmi2GetContinuousStates",
    "x",
    get_continuous_states
);
me_array!(
    get_nominals,
    "fmi2GetNominalsOfContinuousStates",
    "x_nominal",
    get_nominals
);

// ---- Co-Simulation ----

/// # Safety
/// Arguments as for `fmi2DoStep`.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe { with::<M>(c, "fmi2DoStep", |i| i.do_step(t, h)) }
}

/// # Safety
/// `c` as for the FMI function.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi2CancelStep", |i| {
            i.require(Interface::CoSimulation)?;
            Err(Failure::error(
                "Illegal call sequence: no asynchronous step is in progress",
            ))
        })
    }
}

/// # Safety
/// `c` as for the FMI function.
pub unsafe fn io_derivatives<M: Model>(c: fmi2Component, func: &'static str) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, func, |i| {
            i.require(Interface::CoSimulation)?;
            i.check(allowed::OUTPUT_DERIVATIVES)
                .or_else(|_| i.check(allowed::INPUT_DERIVATIVES))?;
            Err(Failure::error(
                "not provided: canInterpolateInputs is false and maxOutputDerivativeOrder is 0",
            ))
        })
    }
}

/// Shared body of the `fmi2Get*Status` functions: steps never run asynchronously here, so
/// only "step done", "last successful time" and "not terminated" have answers.
///
/// # Safety
/// `c` per contract.
unsafe fn status_query<M: Model, T>(
    c: fmi2Component,
    func: &'static str,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, func, |i| {
            i.require(Interface::CoSimulation)?;
            i.check(allowed::CS_STATUS)?;
            let o = out(value, "value")?;
            *o = answer(i, kind).ok_or_else(|| {
                Failure::error(format!(
                    "status kind {kind} is not available through {func}"
                ))
            })?;
            Ok(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2GetStatus`.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        status_query::<M, _>(c, "fmi2GetStatus", kind, value, |_, k| {
            (k == fmi2DoStepStatus).then_some(fmi2OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2GetRealStatus`.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        status_query::<M, _>(c, "fmi2GetRealStatus", kind, value, |i, k| {
            (k == fmi2LastSuccessfulTime).then_some(i.time)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2GetIntegerStatus`.
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe { status_query::<M, _>(c, "fmi2GetIntegerStatus", kind, value, |_, _| None) }
}

/// # Safety
/// Arguments as for `fmi2GetBooleanStatus`.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        status_query::<M, _>(c, "fmi2GetBooleanStatus", kind, value, |_, k| {
            (k == fmi2Terminated).then_some(fmi2False)
        })
    }
}

/// # Safety
/// Arguments as for `fmi2GetStringStatus`.
pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        status_query::<M, _>(c, "fmi2GetStringStatus", kind, value, |_, k| {
            (k == fmi2PendingStatus).then_some(c"no step pending".as_ptr())
        })
    }
}
