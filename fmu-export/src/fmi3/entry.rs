//! The FMI 3.0 C entry points, generic over the model. All raw-pointer handling of the FMI 3.0
//! binding is here: pointers are checked before use, arrays of length 0 may be NULL, and every
//! call runs under `catch_unwind`, so a panic becomes `fmi3Fatal` with a logged reason instead
//! of an abort of the importer.

use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::ptr;

use crate::c_args::{out, panic_text, slice, slice_mut, text};
use crate::fmi3::abi::*;
use crate::fmi3::instance::{
    Allowed, CallResult, Failure, INSTANCE_MAGIC, Instance, Interface, Kind, Phase, Snapshot,
    allowed,
};
use crate::fmi3::logger::{LOG_STATUS_ERROR, Logger};
use crate::fmi3::vr;
use crate::model::Model;
use crate::uri::resource_path;

/// Runs `f` on the instance behind `c`, with the uniform error and panic handling.
///
/// # Safety
/// `c` must be NULL or a pointer returned by an `instantiate_*` of this module for the same
/// model and not yet freed.
unsafe fn with<M: Model>(
    c: fmi3Instance,
    func: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi3Status {
    if c.is_null() {
        return fmi3Error; // no instance, hence no logger to tell
    }
    // SAFETY: per the contract above `c` points to a live `Instance<M>` that the importer uses
    // from one thread at a time; the magic check catches the most common misuse (freed pointer).
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.magic != INSTANCE_MAGIC {
        return fmi3Error;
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
fn failed<M: Model>(inst: &mut Instance<M>, func: &str, fail: Failure) -> fmi3Status {
    let status = fail.status;
    inst.logger.log(
        status,
        Logger::category_for(status),
        format_args!("{func}: {}", fail.message),
    );
    if status == fmi3Fatal {
        inst.phase = Phase::Fatal;
    } else if status == fmi3Error && inst.phase != Phase::Fatal {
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
) -> fmi3Status {
    inst.phase = Phase::Fatal;
    inst.logger.log(
        fmi3Fatal,
        Logger::category_for(fmi3Fatal),
        format_args!("{func}: internal error (panic): {}", panic_text(p)),
    );
    fmi3Fatal
}

pub fn version() -> *const c_char {
    c"3.0".as_ptr()
}

/// FMI 3.0 passes the resources as a native path (with a trailing separator); a `file:` URI,
/// which some importers still pass, is read as FMI 2.0 reads it.
fn resources(path: Option<String>) -> Option<PathBuf> {
    let p = path?;
    if p.starts_with("file:") {
        resource_path(&p)
    } else if p.is_empty() {
        None
    } else {
        Some(PathBuf::from(p))
    }
}

/// What the `fmi3Instantiate*` functions share: the logger, the instance name, the token.
///
/// # Safety
/// String arguments NULL or NUL-terminated, valid for the call.
// The C function's arguments, passed on as they are.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate<M: Model>(
    func: &str,
    interface: Interface,
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
    check: impl FnOnce() -> Result<(), String>,
) -> fmi3Instance {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: strings from the importer are NUL-terminated or NULL.
        let name = unsafe { text(instance_name) };
        let logger = Logger::new(
            log,
            env,
            name.as_deref().unwrap_or("?"),
            logging_on != fmi3False,
        );
        let fail = |msg: String| {
            logger.log(fmi3Error, LOG_STATUS_ERROR, format_args!("{func}: {msg}"));
            ptr::null_mut()
        };
        let Some(name) = name else {
            return fail("instanceName is NULL".into());
        };
        let md = M::DESCRIPTION;
        let offered = match interface {
            Interface::ModelExchange => md.model_exchange,
            Interface::CoSimulation => md.co_simulation,
            Interface::ScheduledExecution => M::SAMPLE_PERIOD.is_some(),
        };
        if !offered {
            return fail(format!(
                "{} does not implement {interface:?}",
                md.model_identifier
            ));
        }
        // SAFETY: as above.
        match unsafe { text(token) } {
            Some(g) if g == md.guid => {}
            Some(g) => {
                return fail(format!(
                    "wrong instantiationToken '{g}' for instance '{name}': this FMU is {} with \
                     instantiationToken '{}'",
                    md.model_identifier, md.guid
                ));
            }
            None => return fail("instantiationToken is NULL".into()),
        }
        if let Some(v) = md.variables.iter().find(|v| vr::of(v.ty, v.vr).is_none()) {
            return fail(format!(
                "variable '{}' has value reference {}, beyond the FMI 3.0 numbering's block of {}",
                v.name,
                v.vr,
                vr::BLOCK
            ));
        }
        if md.number_of_event_indicators > vr::MAX_EVENT_INDICATORS {
            return fail(format!(
                "{} event indicators are more than the FMI 3.0 numbering's {}",
                md.number_of_event_indicators,
                vr::MAX_EVENT_INDICATORS
            ));
        }
        if let Err(msg) = check() {
            return fail(msg);
        }
        // SAFETY: as above.
        let res = resources(unsafe { text(resource_path) });
        let inst = Box::new(Instance::<M>::new(interface, logger, res));
        Box::into_raw(inst) as fmi3Instance
    }));
    r.unwrap_or(ptr::null_mut())
}

/// # Safety
/// Arguments as for `fmi3InstantiateModelExchange`.
pub unsafe fn instantiate_model_exchange<M: Model>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    // SAFETY: forwarded per contract.
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateModelExchange",
            Interface::ModelExchange,
            instance_name,
            token,
            resource_path,
            logging_on,
            env,
            log,
            || Ok(()),
        )
    }
}

/// `requiredIntermediateVariables` and the `intermediateUpdate` callback are never used: the
/// FMU declares `providesIntermediateUpdate="false"`, so it never calls back during a step and
/// needs neither (they are not even read). `earlyReturnAllowed` changes nothing either: a step
/// always completes. Event mode is refused, as `hasEventMode="false"` says.
///
/// # Safety
/// Arguments as for `fmi3InstantiateCoSimulation`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    // SAFETY: forwarded per contract.
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateCoSimulation",
            Interface::CoSimulation,
            instance_name,
            token,
            resource_path,
            logging_on,
            env,
            log,
            || {
                if event_mode_used != fmi3False {
                    Err(
                        "eventModeUsed is true, but this FMU's Co-Simulation has no event mode \
                         (hasEventMode=\"false\"): it handles its events inside fmi3DoStep"
                            .into(),
                    )
                } else {
                    Ok(())
                }
            },
        )
    }
}

/// Scheduled Execution, for a model that names its sample period
/// ([`Model::SAMPLE_PERIOD`]); NULL with the reason logged for any other. The clock-update and
/// preemption callbacks are never called: the one clock is an input clock the importer
/// schedules, and the partition runs to its end.
///
/// # Safety
/// Arguments as for `fmi3InstantiateScheduledExecution`.
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    // SAFETY: forwarded per contract.
    unsafe {
        instantiate::<M>(
            "fmi3InstantiateScheduledExecution",
            Interface::ScheduledExecution,
            instance_name,
            token,
            resource_path,
            logging_on,
            env,
            log,
            || Ok(()),
        )
    }
}

/// # Safety
/// Arguments as for `fmi3ActivateModelPartition`.
pub unsafe fn activate_model_partition<M: Model>(
    c: fmi3Instance,
    clock: fmi3ValueReference,
    t: fmi3Float64,
) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi3ActivateModelPartition", |i| {
            i.activate_model_partition(clock, t)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3GetIntervalDecimal`.
pub unsafe fn get_interval_decimal<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    intervals: *mut fmi3Float64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    // SAFETY: `c` per contract; the three arrays hold `n` elements.
    unsafe {
        with::<M>(c, "fmi3GetIntervalDecimal", |i| {
            let vrs = slice(vr, n, "valueReferences")?;
            let out = slice_mut(intervals, n, "intervals")?;
            let q = slice_mut(qualifiers, n, "qualifiers")?;
            i.interval(vrs, out, q)
        })
    }
}

/// # Safety
/// `c` as for `with`.
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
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
/// Arguments as for `fmi3SetDebugLogging`.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: `c` per contract; `categories` holds `n` strings.
    unsafe {
        with::<M>(c, "fmi3SetDebugLogging", |i| {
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
            i.logger.set_debug_logging(on != fmi3False, &cats);
            Ok(fmi3OK)
        })
    }
}

macro_rules! simple {
    ($name:ident, $fmi:literal, $method:ident) => {
        /// # Safety
        /// `c` as for the FMI function.
        pub unsafe fn $name<M: Model>(c: fmi3Instance) -> fmi3Status {
            // SAFETY: `c` per contract.
            unsafe { with::<M>(c, $fmi, |i| i.$method()) }
        }
    };
}

simple!(
    exit_initialization_mode,
    "fmi3ExitInitializationMode",
    exit_initialization_mode
);
simple!(terminate, "fmi3Terminate", terminate);
simple!(reset, "fmi3Reset", reset);
simple!(enter_event_mode, "fmi3EnterEventMode", enter_event_mode);
simple!(
    enter_continuous_time_mode,
    "fmi3EnterContinuousTimeMode",
    enter_continuous_time_mode
);

/// # Safety
/// Arguments as for `fmi3EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi3EnterInitializationMode", |i| {
            i.enter_initialization_mode(start, (stop_defined != fmi3False).then_some(stop))
        })
    }
}

// ---- variables ----

/// # Safety
/// Arguments as for `fmi3GetFloat64`.
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: `c` per contract; the arrays hold the lengths given.
    unsafe {
        with::<M>(c, "fmi3GetFloat64", |i| {
            let vrs = slice(vr, n, "valueReferences")?;
            let out = slice_mut(values, n_values, "values")?;
            i.get_float64(vrs, out)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3SetFloat64`.
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: `c` per contract; the arrays hold the lengths given.
    unsafe {
        with::<M>(c, "fmi3SetFloat64", |i| {
            let vrs = slice(vr, n, "valueReferences")?;
            let vals = slice(values, n_values, "values")?;
            i.set_float64(vrs, vals)
        })
    }
}

macro_rules! integers {
    ($get:ident, $set:ident, $fget:literal, $fset:literal, $t:ty, $kind:ident) => {
        /// # Safety
        /// Arguments as for the FMI getter.
        pub unsafe fn $get<M: Model>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            n: usize,
            values: *mut $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: `c` per contract; the arrays hold the lengths given.
            unsafe {
                with::<M>(c, $fget, |i| {
                    let vrs = slice(vr, n, "valueReferences")?;
                    let out = slice_mut(values, n_values, "values")?;
                    i.get_integer(Kind::$kind, vrs, out)
                })
            }
        }

        /// # Safety
        /// Arguments as for the FMI setter.
        pub unsafe fn $set<M: Model>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            n: usize,
            values: *const $t,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: `c` per contract; the arrays hold the lengths given.
            unsafe {
                with::<M>(c, $fset, |i| {
                    let vrs = slice(vr, n, "valueReferences")?;
                    let vals = slice(values, n_values, "values")?;
                    i.set_integer(Kind::$kind, vrs, vals)
                })
            }
        }
    };
}

integers!(
    get_int32,
    set_int32,
    "fmi3GetInt32",
    "fmi3SetInt32",
    fmi3Int32,
    Int32
);
integers!(
    get_int64,
    set_int64,
    "fmi3GetInt64",
    "fmi3SetInt64",
    fmi3Int64,
    Int64
);

/// # Safety
/// Arguments as for `fmi3GetBoolean`.
pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: `c` per contract; the arrays hold the lengths given.
    unsafe {
        with::<M>(c, "fmi3GetBoolean", |i| {
            let vrs = slice(vr, n, "valueReferences")?;
            let out = slice_mut(values, n_values, "values")?;
            i.get_boolean(vrs, out)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3SetBoolean`.
pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: `c` per contract; the arrays hold the lengths given.
    unsafe {
        with::<M>(c, "fmi3SetBoolean", |i| {
            let vrs = slice(vr, n, "valueReferences")?;
            let vals = slice(values, n_values, "values")?;
            i.set_boolean(vrs, vals)
        })
    }
}

/// A getter or setter of a type the model has no variable of (`kind`); the value arrays are
/// not touched.
///
/// # Safety
/// `c` per contract; `vr` holds `n` references.
pub unsafe fn absent_type<M: Model>(
    c: fmi3Instance,
    func: &'static str,
    kind: Kind,
    set: bool,
    vr: *const fmi3ValueReference,
    n: usize,
) -> fmi3Status {
    // SAFETY: `c` per contract; `vr` holds `n` references.
    unsafe {
        with::<M>(c, func, |i| {
            let vrs = slice(vr, n, "valueReferences")?;
            let phases = if set { allowed::SET } else { allowed::GET };
            i.absent_type(kind, vrs, phases)
        })
    }
}

/// A function of a feature this FMU does not offer: answered `fmi3Error` with the reason,
/// after the usual checks of the instance and the call order.
///
/// # Safety
/// `c` per contract.
pub unsafe fn not_provided<M: Model>(
    c: fmi3Instance,
    func: &'static str,
    phases: Allowed,
    reason: &'static str,
) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, func, |i| {
            i.check(phases)?;
            Err(Failure::error(format!("not provided: {reason}")))
        })
    }
}

/// The phases of the functions answered by [`not_provided`].
pub mod phases {
    pub use crate::fmi3::instance::allowed::*;
}

// ---- FMU state ----

fn registered<M: Model>(i: &Instance<M>, s: fmi3FMUState) -> Result<*mut Snapshot<M>, Failure> {
    if s.is_null() {
        return Err(Failure::error("FMUState is NULL"));
    }
    if !i.states.contains(&(s as usize)) {
        return Err(Failure::error(
            "FMUState was not created by this instance or was already freed",
        ));
    }
    Ok(s as *mut Snapshot<M>)
}

/// Stores `snap` in `*slot`: reuses the state already there if it is ours, else allocates one.
fn store<M: Model>(i: &mut Instance<M>, slot: &mut fmi3FMUState, snap: Snapshot<M>) {
    if !slot.is_null() && i.states.contains(&(*slot as usize)) {
        // SAFETY: registered pointers are live boxes owned by this instance.
        unsafe { *(*slot as *mut Snapshot<M>) = snap };
    } else {
        let p = Box::into_raw(Box::new(snap));
        i.states.push(p as usize);
        *slot = p as fmi3FMUState;
    }
}

/// # Safety
/// Arguments as for `fmi3GetFMUState`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi3GetFMUState", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let slot = out(state, "FMUState")?;
            let snap = i.snapshot();
            store(i, slot, snap);
            Ok(fmi3OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3SetFMUState`.
pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi3SetFMUState", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let p = registered(i, state)?;
            // SAFETY: registered pointers are live boxes owned by this instance.
            let snap = (*p).clone();
            let fits = match snap.phase {
                Phase::StepMode => i.interface == Interface::CoSimulation,
                Phase::EventMode | Phase::ContinuousTimeMode => {
                    i.interface == Interface::ModelExchange
                }
                Phase::ClockActivationMode => i.interface == Interface::ScheduledExecution,
                _ => true,
            };
            if !fits {
                return Err(Failure::error(format!(
                    "FMUState in state {:?} does not fit a {:?} instance",
                    snap.phase, i.interface
                )));
            }
            i.restore(&snap);
            Ok(fmi3OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3FreeFMUState`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi3FreeFMUState", |i| {
            let slot = out(state, "FMUState")?;
            if slot.is_null() {
                return Ok(fmi3OK);
            }
            let p = registered(i, *slot)?;
            i.states.retain(|&s| s != p as usize);
            // SAFETY: registered, hence a live box owned by this instance, now unregistered.
            drop(Box::from_raw(p));
            *slot = ptr::null_mut();
            Ok(fmi3OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3SerializedFMUStateSize`.
pub unsafe fn serialized_size<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi3SerializedFMUStateSize", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let p = registered(i, state)?;
            let o = out(size, "size")?;
            // SAFETY: registered pointers are live boxes owned by this instance.
            *o = (*p).serialize().len();
            Ok(fmi3OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3SerializeFMUState`.
pub unsafe fn serialize<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: `c` per contract; `bytes` holds `size` bytes.
    unsafe {
        with::<M>(c, "fmi3SerializeFMUState", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let p = registered(i, state)?;
            let data = (*p).serialize();
            if size < data.len() {
                return Err(Failure::error(format!(
                    "buffer of {size} bytes is smaller than the state's {} bytes",
                    data.len()
                )));
            }
            let buf = slice_mut(bytes, size, "serializedState")?;
            buf[..data.len()].copy_from_slice(&data);
            Ok(fmi3OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3DeserializeFMUState`.
pub unsafe fn deserialize<M: Model>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: `c` per contract; `bytes` holds `size` bytes.
    unsafe {
        with::<M>(c, "fmi3DeserializeFMUState", |i| {
            i.check(allowed::ANY_BUT_FATAL)?;
            let data = slice(bytes, size, "serializedState")?;
            let slot = out(state, "FMUState")?;
            let snap = Snapshot::<M>::deserialize(data).map_err(|e| Failure::error(e.0))?;
            store(i, slot, snap);
            Ok(fmi3OK)
        })
    }
}

// ---- Model Exchange ----

/// Writes a C `bool` output.
fn flag(o: &mut fmi3Boolean, v: bool) {
    *o = if v { fmi3True } else { fmi3False };
}

/// # Safety
/// Arguments as for `fmi3UpdateDiscreteStates`.
pub unsafe fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: `c` per contract; each output is checked before it is written.
    unsafe {
        with::<M>(c, "fmi3UpdateDiscreteStates", |i| {
            let need = out(discrete_states_need_update, "discreteStatesNeedUpdate")?;
            let term = out(terminate_simulation, "terminateSimulation")?;
            let nominals = out(nominals_changed, "nominalsOfContinuousStatesChanged")?;
            let values = out(values_changed, "valuesOfContinuousStatesChanged")?;
            let defined = out(next_event_time_defined, "nextEventTimeDefined")?;
            let next = out(next_event_time, "nextEventTime")?;
            let u = i.update_discrete_states()?;
            flag(need, u.new_discrete_states_needed);
            flag(term, u.terminate);
            flag(nominals, u.nominals_changed);
            flag(values, u.states_changed);
            flag(defined, u.next_time_event.is_some());
            *next = u.next_time_event.unwrap_or(0.0);
            Ok(fmi3OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3CompletedIntegratorStep`.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi3Instance,
    _no_set_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, "fmi3CompletedIntegratorStep", |i| {
            let e = out(enter_event_mode, "enterEventMode")?;
            let t = out(terminate, "terminateSimulation")?;
            flag(e, i.completed_integrator_step()?);
            flag(t, false);
            Ok(fmi3OK)
        })
    }
}

/// # Safety
/// Arguments as for `fmi3SetTime`.
pub unsafe fn set_time<M: Model>(c: fmi3Instance, t: fmi3Float64) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe { with::<M>(c, "fmi3SetTime", |i| i.set_time(t)) }
}

/// # Safety
/// Arguments as for `fmi3SetContinuousStates`.
pub unsafe fn set_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *const fmi3Float64,
    nx: usize,
) -> fmi3Status {
    // SAFETY: `c` per contract; `x` holds `nx` values.
    unsafe {
        with::<M>(c, "fmi3SetContinuousStates", |i| {
            i.set_continuous_states(slice(x, nx, "continuousStates")?)
        })
    }
}

macro_rules! me_array {
    ($name:ident, $fmi:literal, $what:literal, $method:ident) => {
        /// # Safety
        /// Arguments as for the FMI function.
        pub unsafe fn $name<M: Model>(
            c: fmi3Instance,
            a: *mut fmi3Float64,
            n: usize,
        ) -> fmi3Status {
            // SAFETY: `c` per contract; `a` holds `n` values.
            unsafe { with::<M>(c, $fmi, |i| i.$method(slice_mut(a, n, $what)?)) }
        }
    };
}

me_array!(
    get_derivatives,
    "fmi3GetContinuousStateDerivatives",
    "derivatives",
    get_derivatives
);
me_array!(
    get_event_indicators,
    "fmi3GetEventIndicators",
    "eventIndicators",
    get_event_indicators
);
me_array!(
    get_continuous_states,
    "fmi3GetContinuousStates",
    "continuousStates",
    get_continuous_states
);
me_array!(
    get_nominals,
    "fmi3GetNominalsOfContinuousStates",
    "nominals",
    get_nominals
);

/// # Safety
/// Arguments as for `fmi3GetNumberOfContinuousStates` / `fmi3GetNumberOfEventIndicators`.
pub unsafe fn get_number<M: Model>(
    c: fmi3Instance,
    func: &'static str,
    indicators: bool,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: `c` per contract.
    unsafe {
        with::<M>(c, func, |i| {
            i.require(Interface::ModelExchange)?;
            i.check(allowed::ANY_BUT_FATAL)?;
            *out(n, "n")? = if indicators {
                i.n_indicators()
            } else {
                i.n_states()
            };
            Ok(fmi3OK)
        })
    }
}

// ---- Co-Simulation ----

/// # Safety
/// Arguments as for `fmi3DoStep`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: `c` per contract; each output is checked before it is written.
    unsafe {
        with::<M>(c, "fmi3DoStep", |i| {
            let event = out(event_handling_needed, "eventHandlingNeeded")?;
            let term = out(terminate_simulation, "terminateSimulation")?;
            let early = out(early_return, "earlyReturn")?;
            let last = out(last_successful_time, "lastSuccessfulTime")?;
            // Events (stick, slip, the stops) are located and handled inside the step; none is
            // left to the importer, the step never ends early and never asks to terminate.
            flag(event, false);
            flag(term, false);
            flag(early, false);
            *last = i.time;
            *last = i.do_step(t, h)?;
            Ok(fmi3OK)
        })
    }
}
