//! The FMI 3.0 binding of the layer, beside [`crate::fmi2`] over the same [`crate::Model`],
//! [`crate::ModelDescription`] and FMU-state format: its C types ([`abi`]), the numbering of
//! value references ([`vr`]), the checked entry points the exported symbols forward to
//! (`entry`), the instance's state machine (`instance`) and the importer's logger (`logger`).
//!
//! What it offers, as the generated modelDescription.xml declares it: Co-Simulation (no event
//! mode, no early return, no intermediate update) and Model Exchange with state events,
//! `Float64`/`Int32`/`Boolean`/`Enumeration` variables, FMU state get/set/serialize, and for a
//! model that names its sample period ([`crate::Model::SAMPLE_PERIOD`]) Scheduled Execution
//! with one periodic input clock. What it does not (answered `fmi3Error` with the reason):
//! other clocks, directional and adjoint derivatives, configuration modes,
//! `fmi3EvaluateDiscreteStates`, output derivatives.

pub mod abi;
// Public only for `export_fmu3!`, whose expansion in the model's crate calls it.
#[doc(hidden)]
pub mod entry;
pub mod instance;
pub(crate) mod logger;
pub mod vr;

/// Emits every FMI 3.0 function for the model type `$model` (all of `fmi3Functions.h`: the
/// ones of features the FMU lacks answer `fmi3Error` with a logged reason, since importers
/// such as FMPy resolve every symbol when they load the library).
///
/// The optional second argument names the module that provides the C types (default
/// [`fmi3::abi`](crate::fmi3::abi)); the ABI test instantiates the macro with the official
/// headers' types (`fmi_sys::fmi3`) to prove that each exported signature matches the standard.
#[macro_export]
macro_rules! export_fmu3 {
    ($model:ty) => {
        $crate::export_fmu3!($model, $crate::fmi3::abi);
    };
    ($model:ty, $abi:path) => {
        $crate::__export_fmu3_items!($model, $abi);
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu3_items {
    ($model:ty, $abi:path) => {
        /// The exported FMI 3.0 C functions (public so tests can call them in-process).
        #[doc(hidden)]
        #[allow(
            non_snake_case,
            unsafe_code,
            clippy::missing_safety_doc,
            clippy::unnecessary_cast,
            clippy::too_many_arguments
        )]
        pub mod __fmi3_exports {
            use super::*;
            use $abi as a;
            use $crate::fmi3::entry as e;
            use $crate::fmi3::entry::phases as p;
            use $crate::fmi3::instance::Kind;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const a::fmi3Char {
                e::version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: a::fmi3Instance,
                on: a::fmi3Boolean,
                n: usize,
                cats: *const a::fmi3String,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_debug_logging::<M>(c, on as u8, n, cats) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: a::fmi3String,
                token: a::fmi3String,
                res: a::fmi3String,
                visible: a::fmi3Boolean,
                logging: a::fmi3Boolean,
                env: a::fmi3InstanceEnvironment,
                log: a::fmi3LogMessageCallback,
            ) -> a::fmi3Instance {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::instantiate_model_exchange::<M>(
                        name,
                        token,
                        res,
                        visible as u8,
                        logging as u8,
                        env,
                        log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: a::fmi3String,
                token: a::fmi3String,
                res: a::fmi3String,
                visible: a::fmi3Boolean,
                logging: a::fmi3Boolean,
                event_mode_used: a::fmi3Boolean,
                early_return_allowed: a::fmi3Boolean,
                _required: *const a::fmi3ValueReference,
                _n_required: usize,
                env: a::fmi3InstanceEnvironment,
                log: a::fmi3LogMessageCallback,
                _intermediate_update: a::fmi3IntermediateUpdateCallback,
            ) -> a::fmi3Instance {
                // SAFETY: forwarded unchanged; `entry` checks every pointer. The intermediate
                // variables and the callback are never used (providesIntermediateUpdate="false").
                unsafe {
                    e::instantiate_co_simulation::<M>(
                        name,
                        token,
                        res,
                        visible as u8,
                        logging as u8,
                        event_mode_used as u8,
                        early_return_allowed as u8,
                        env,
                        log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: a::fmi3String,
                token: a::fmi3String,
                res: a::fmi3String,
                _visible: a::fmi3Boolean,
                logging: a::fmi3Boolean,
                env: a::fmi3InstanceEnvironment,
                log: a::fmi3LogMessageCallback,
                _clock_update: a::fmi3ClockUpdateCallback,
                _lock: a::fmi3LockPreemptionCallback,
                _unlock: a::fmi3UnlockPreemptionCallback,
            ) -> a::fmi3Instance {
                // SAFETY: forwarded unchanged; `entry` checks every pointer. The callbacks are
                // never called (one input clock, partitions run to their end).
                unsafe {
                    e::instantiate_scheduled_execution::<M>(
                        name,
                        token,
                        res,
                        logging as u8,
                        env,
                        log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: a::fmi3Instance) {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: a::fmi3Instance,
                tol_defined: a::fmi3Boolean,
                tol: a::fmi3Float64,
                start: a::fmi3Float64,
                stop_defined: a::fmi3Boolean,
                stop: a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::enter_initialization_mode::<M>(
                        c,
                        tol_defined as u8,
                        tol,
                        start,
                        stop_defined as u8,
                        stop,
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(
                c: a::fmi3Instance,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::exit_initialization_mode::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: a::fmi3Instance) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::enter_event_mode::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: a::fmi3Instance) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::terminate::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: a::fmi3Instance) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::reset::<M>(c) as _ }
            }

            // ---- variables: the types the models have ----

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *mut a::fmi3Float64,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_float64::<M>(c, vr, n, v, nv) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *const a::fmi3Float64,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_float64::<M>(c, vr, n, v, nv) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *mut a::fmi3Int32,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_int32::<M>(c, vr, n, v, nv) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *const a::fmi3Int32,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_int32::<M>(c, vr, n, v, nv) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *mut a::fmi3Int64,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_int64::<M>(c, vr, n, v, nv) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *const a::fmi3Int64,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_int64::<M>(c, vr, n, v, nv) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *mut a::fmi3Boolean,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged (C `bool` is one byte, written 0 or 1).
                unsafe { e::get_boolean::<M>(c, vr, n, v as *mut u8, nv) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                v: *const a::fmi3Boolean,
                nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged (C `bool` is one byte, read as a byte).
                unsafe { e::set_boolean::<M>(c, vr, n, v as *const u8, nv) as _ }
            }

            // ---- variables: types the models have none of ----

            $crate::__fmi3_absent!(fmi3GetFloat32, Float32, false, *mut a::fmi3Float32);
            $crate::__fmi3_absent!(fmi3SetFloat32, Float32, true, *const a::fmi3Float32);
            $crate::__fmi3_absent!(fmi3GetInt8, Int8, false, *mut a::fmi3Int8);
            $crate::__fmi3_absent!(fmi3SetInt8, Int8, true, *const a::fmi3Int8);
            $crate::__fmi3_absent!(fmi3GetUInt8, UInt8, false, *mut a::fmi3UInt8);
            $crate::__fmi3_absent!(fmi3SetUInt8, UInt8, true, *const a::fmi3UInt8);
            $crate::__fmi3_absent!(fmi3GetInt16, Int16, false, *mut a::fmi3Int16);
            $crate::__fmi3_absent!(fmi3SetInt16, Int16, true, *const a::fmi3Int16);
            $crate::__fmi3_absent!(fmi3GetUInt16, UInt16, false, *mut a::fmi3UInt16);
            $crate::__fmi3_absent!(fmi3SetUInt16, UInt16, true, *const a::fmi3UInt16);
            $crate::__fmi3_absent!(fmi3GetUInt32, UInt32, false, *mut a::fmi3UInt32);
            $crate::__fmi3_absent!(fmi3SetUInt32, UInt32, true, *const a::fmi3UInt32);
            $crate::__fmi3_absent!(fmi3GetUInt64, UInt64, false, *mut a::fmi3UInt64);
            $crate::__fmi3_absent!(fmi3SetUInt64, UInt64, true, *const a::fmi3UInt64);
            $crate::__fmi3_absent!(fmi3GetString, String, false, *mut a::fmi3String);
            $crate::__fmi3_absent!(fmi3SetString, String, true, *const a::fmi3String);

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _sizes: *mut usize,
                _v: *mut a::fmi3Binary,
                _nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::absent_type::<M>(c, "fmi3GetBinary", Kind::Binary, false, vr, n) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _sizes: *const usize,
                _v: *const a::fmi3Binary,
                _nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::absent_type::<M>(c, "fmi3SetBinary", Kind::Binary, true, vr, n) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _v: *mut a::fmi3Clock,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::absent_type::<M>(c, "fmi3GetClock", Kind::Clock, false, vr, n) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _v: *const a::fmi3Clock,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::absent_type::<M>(c, "fmi3SetClock", Kind::Clock, true, vr, n) as _ }
            }

            // ---- clocks ----

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                intervals: *mut a::fmi3Float64,
                qualifiers: *mut a::fmi3IntervalQualifier,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer (the qualifier is a
                // C enum, an unsigned int in both declarations).
                unsafe {
                    e::get_interval_decimal::<M>(c, vr, n, intervals, qualifiers as *mut _) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _counters: *mut a::fmi3UInt64,
                _resolutions: *mut a::fmi3UInt64,
                _qualifiers: *mut a::fmi3IntervalQualifier,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::absent_type::<M>(c, "fmi3GetIntervalFraction", Kind::Clock, false, vr, n)
                        as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _shifts: *mut a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::absent_type::<M>(c, "fmi3GetShiftDecimal", Kind::Clock, false, vr, n) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _counters: *mut a::fmi3UInt64,
                _resolutions: *mut a::fmi3UInt64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::absent_type::<M>(c, "fmi3GetShiftFraction", Kind::Clock, false, vr, n) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _intervals: *const a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::absent_type::<M>(c, "fmi3SetIntervalDecimal", Kind::Clock, true, vr, n) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _counters: *const a::fmi3UInt64,
                _resolutions: *const a::fmi3UInt64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::absent_type::<M>(c, "fmi3SetIntervalFraction", Kind::Clock, true, vr, n)
                        as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _shifts: *const a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::absent_type::<M>(c, "fmi3SetShiftDecimal", Kind::Clock, true, vr, n) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                c: a::fmi3Instance,
                vr: *const a::fmi3ValueReference,
                n: usize,
                _counters: *const a::fmi3UInt64,
                _resolutions: *const a::fmi3UInt64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::absent_type::<M>(c, "fmi3SetShiftFraction", Kind::Clock, true, vr, n) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                c: a::fmi3Instance,
                clock: a::fmi3ValueReference,
                t: a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::activate_model_partition::<M>(c, clock, t) as _ }
            }

            // ---- dependencies, derivatives, configuration ----

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: a::fmi3Instance,
                _vr: a::fmi3ValueReference,
                _n: *mut usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3GetNumberOfVariableDependencies",
                        p::ANY_BUT_FATAL,
                        "the dependencies are those of the ModelStructure in modelDescription.xml",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: a::fmi3Instance,
                _dependent: a::fmi3ValueReference,
                _element_of_dependent: *mut usize,
                _independents: *mut a::fmi3ValueReference,
                _element_of_independents: *mut usize,
                _kinds: *mut a::fmi3DependencyKind,
                _n: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3GetVariableDependencies",
                        p::ANY_BUT_FATAL,
                        "the dependencies are those of the ModelStructure in modelDescription.xml",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: a::fmi3Instance,
                _unknowns: *const a::fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const a::fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const a::fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut a::fmi3Float64,
                _n_sensitivity: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3GetDirectionalDerivative",
                        p::DERIVATIVES,
                        "providesDirectionalDerivatives is false",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: a::fmi3Instance,
                _unknowns: *const a::fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const a::fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const a::fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut a::fmi3Float64,
                _n_sensitivity: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3GetAdjointDerivative",
                        p::DERIVATIVES,
                        "providesAdjointDerivatives is false",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(
                c: a::fmi3Instance,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3EnterConfigurationMode",
                        p::ANY_BUT_FATAL,
                        "the FMU has no structural parameters",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(
                c: a::fmi3Instance,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3ExitConfigurationMode",
                        p::ANY_BUT_FATAL,
                        "the FMU has no structural parameters, so it is never in configuration mode",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(
                c: a::fmi3Instance,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3EvaluateDiscreteStates",
                        p::ANY_BUT_FATAL,
                        "providesEvaluateDiscreteStates is false",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: a::fmi3Instance,
                need_update: *mut a::fmi3Boolean,
                terminate: *mut a::fmi3Boolean,
                nominals_changed: *mut a::fmi3Boolean,
                values_changed: *mut a::fmi3Boolean,
                next_defined: *mut a::fmi3Boolean,
                next: *mut a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::update_discrete_states::<M>(
                        c,
                        need_update as *mut u8,
                        terminate as *mut u8,
                        nominals_changed as *mut u8,
                        values_changed as *mut u8,
                        next_defined as *mut u8,
                        next,
                    ) as _
                }
            }

            // ---- FMU state ----

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: a::fmi3Instance,
                s: *mut a::fmi3FMUState,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_fmu_state::<M>(c, s) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(
                c: a::fmi3Instance,
                s: a::fmi3FMUState,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_fmu_state::<M>(c, s) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: a::fmi3Instance,
                s: *mut a::fmi3FMUState,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::free_fmu_state::<M>(c, s) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: a::fmi3Instance,
                s: a::fmi3FMUState,
                size: *mut usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::serialized_size::<M>(c, s, size) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: a::fmi3Instance,
                s: a::fmi3FMUState,
                bytes: *mut a::fmi3Byte,
                size: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::serialize::<M>(c, s, bytes, size) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: a::fmi3Instance,
                bytes: *const a::fmi3Byte,
                size: usize,
                s: *mut a::fmi3FMUState,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::deserialize::<M>(c, bytes, size, s) as _ }
            }

            // ---- Model Exchange ----

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(
                c: a::fmi3Instance,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::enter_continuous_time_mode::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: a::fmi3Instance,
                no_prior: a::fmi3Boolean,
                enter_event: *mut a::fmi3Boolean,
                terminate: *mut a::fmi3Boolean,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::completed_integrator_step::<M>(
                        c,
                        no_prior as u8,
                        enter_event as *mut u8,
                        terminate as *mut u8,
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(
                c: a::fmi3Instance,
                t: a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_time::<M>(c, t) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: a::fmi3Instance,
                x: *const a::fmi3Float64,
                nx: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_continuous_states::<M>(c, x, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: a::fmi3Instance,
                dx: *mut a::fmi3Float64,
                nx: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_derivatives::<M>(c, dx, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: a::fmi3Instance,
                z: *mut a::fmi3Float64,
                nz: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_event_indicators::<M>(c, z, nz) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: a::fmi3Instance,
                x: *mut a::fmi3Float64,
                nx: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_continuous_states::<M>(c, x, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: a::fmi3Instance,
                x: *mut a::fmi3Float64,
                nx: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_nominals::<M>(c, x, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: a::fmi3Instance,
                n: *mut usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_number::<M>(c, "fmi3GetNumberOfEventIndicators", true, n) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: a::fmi3Instance,
                n: *mut usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_number::<M>(c, "fmi3GetNumberOfContinuousStates", false, n) as _ }
            }

            // ---- Co-Simulation ----

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: a::fmi3Instance) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3EnterStepMode",
                        p::ANY_BUT_FATAL,
                        "without event mode (hasEventMode=\"false\") a Co-Simulation instance \
                         enters step mode from fmi3ExitInitializationMode and never leaves it",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: a::fmi3Instance,
                _vr: *const a::fmi3ValueReference,
                _n: usize,
                _orders: *const a::fmi3Int32,
                _v: *mut a::fmi3Float64,
                _nv: usize,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::not_provided::<M>(
                        c,
                        "fmi3GetOutputDerivatives",
                        p::OUTPUT_DERIVATIVES,
                        "maxOutputDerivativeOrder is 0",
                    ) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: a::fmi3Instance,
                t: a::fmi3Float64,
                h: a::fmi3Float64,
                no_prior: a::fmi3Boolean,
                event_handling_needed: *mut a::fmi3Boolean,
                terminate: *mut a::fmi3Boolean,
                early_return: *mut a::fmi3Boolean,
                last_successful_time: *mut a::fmi3Float64,
            ) -> a::fmi3Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::do_step::<M>(
                        c,
                        t,
                        h,
                        no_prior as u8,
                        event_handling_needed as *mut u8,
                        terminate as *mut u8,
                        early_return as *mut u8,
                        last_successful_time,
                    ) as _
                }
            }
        }
    };
}

/// One getter or setter of a type the models have no variable of.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_absent {
    ($name:ident, $kind:ident, $set:literal, $values:ty) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: a::fmi3Instance,
            vr: *const a::fmi3ValueReference,
            n: usize,
            _v: $values,
            _nv: usize,
        ) -> a::fmi3Status {
            // SAFETY: forwarded unchanged; `entry` checks every pointer.
            unsafe { e::absent_type::<M>(c, stringify!($name), Kind::$kind, $set, vr, n) as _ }
        }
    };
}
