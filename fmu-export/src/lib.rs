//! FMI 2.0 and FMI 3.0 export layer, written once for every FMU of this project.
//!
//! A model is a plain Rust type implementing [`Model`]; [`export_fmu!`] emits the complete set of
//! `fmi2*` C symbols for Co-Simulation and Model Exchange, each forwarding to a generic function
//! of the [`fmi2`] binding, where all raw pointers are checked and panics are caught, and where
//! the state machine and the logger live. What does not depend on the FMI version is beside it:
//! the [`Model`] trait, the [`ModelDescription`] table, FMU-state serialization ([`state`]).
//! [`export_fmu3!`] emits the `fmi3*` symbols over the same model through the [`fmi3`]
//! binding; a library exports one version or the other, so each archive ships a binary of
//! its own FMI version.
//! The `harness` feature adds the `harness` module (in-process sessions for benchmarks), which the
//! shipped libraries do not contain.

// The C constants keep the standard's spelling (`fmi2OK`, …), also where they are matched.
#![allow(non_upper_case_globals)]

mod c_args;
pub mod categories;
pub mod description;
pub mod fmi2;
pub mod fmi3;
#[cfg(feature = "harness")]
pub mod harness;
pub mod model;
pub mod state;
mod uri;

pub use fmi2::abi;

pub use description::{Causality, Initial, ModelDescription, VarType, Variability, Variable};
pub use model::{EventUpdate, Model};
pub use state::{StateError, StateReader, StateWriter};

/// Emits every FMI 2.0 function for the model type `$model`.
///
/// The optional second argument names the module that provides the C types (default
/// [`fmi2::abi`]); the ABI test instantiates the macro with the official headers' types to prove
/// that each exported signature matches the standard.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::export_fmu!($model, $crate::fmi2::abi);
    };
    ($model:ty, $abi:path) => {
        $crate::__export_fmu_items!($model, $abi);
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu_items {
    ($model:ty, $abi:path) => {
        /// The exported C functions (public so benchmarks and tests can call them in-process).
        #[doc(hidden)]
        #[allow(non_snake_case, unsafe_code, clippy::missing_safety_doc)]
        pub mod __fmi2_exports {
            use super::*;
            use $abi as a;
            use $crate::fmi2::entry as e;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const a::fmi2Char {
                e::types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const a::fmi2Char {
                e::version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: a::fmi2Component,
                on: a::fmi2Boolean,
                n: usize,
                cats: *const a::fmi2String,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_debug_logging::<M>(c, on, n, cats) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: a::fmi2String,
                ty: a::fmi2Type,
                guid: a::fmi2String,
                res: a::fmi2String,
                f: *const a::fmi2CallbackFunctions,
                visible: a::fmi2Boolean,
                logging: a::fmi2Boolean,
            ) -> a::fmi2Component {
                // SAFETY: forwarded unchanged; the two callback structs have one layout (tested).
                unsafe {
                    e::instantiate::<M>(name, ty as _, guid, res, f as *const _, visible, logging)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: a::fmi2Component) {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: a::fmi2Component,
                tol_defined: a::fmi2Boolean,
                tol: a::fmi2Real,
                start: a::fmi2Real,
                stop_defined: a::fmi2Boolean,
                stop: a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(
                c: a::fmi2Component,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::enter_initialization_mode::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(
                c: a::fmi2Component,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::exit_initialization_mode::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: a::fmi2Component) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::terminate::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: a::fmi2Component) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::reset::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *mut a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_real::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *mut a::fmi2Integer,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_integer::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *mut a::fmi2Boolean,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_boolean::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *mut a::fmi2String,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_string::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *const a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_real::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *const a::fmi2Integer,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_integer::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *const a::fmi2Boolean,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_boolean::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: a::fmi2Component,
                vr: *const a::fmi2ValueReference,
                n: usize,
                v: *const a::fmi2String,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_string::<M>(c, vr, n, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: a::fmi2Component,
                s: *mut a::fmi2FMUstate,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_fmu_state::<M>(c, s) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: a::fmi2Component,
                s: a::fmi2FMUstate,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_fmu_state::<M>(c, s) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: a::fmi2Component,
                s: *mut a::fmi2FMUstate,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::free_fmu_state::<M>(c, s) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: a::fmi2Component,
                s: a::fmi2FMUstate,
                size: *mut usize,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::serialized_size::<M>(c, s, size) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: a::fmi2Component,
                s: a::fmi2FMUstate,
                bytes: *mut a::fmi2Byte,
                size: usize,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::serialize::<M>(c, s, bytes, size) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: a::fmi2Component,
                bytes: *const a::fmi2Byte,
                size: usize,
                s: *mut a::fmi2FMUstate,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::deserialize::<M>(c, bytes, size, s) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: a::fmi2Component,
                _unknown: *const a::fmi2ValueReference,
                _n_unknown: usize,
                _known: *const a::fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const a::fmi2Real,
                _dv_unknown: *mut a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::directional_derivative::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: a::fmi2Component) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::enter_event_mode::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: a::fmi2Component,
                info: *mut a::fmi2EventInfo,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; the two event-info structs have one layout (tested).
                unsafe { e::new_discrete_states::<M>(c, info as *mut _) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
                c: a::fmi2Component,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::enter_continuous_time_mode::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: a::fmi2Component,
                no_prior: a::fmi2Boolean,
                enter_event: *mut a::fmi2Boolean,
                terminate: *mut a::fmi2Boolean,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe {
                    e::completed_integrator_step::<M>(c, no_prior, enter_event, terminate) as _
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(
                c: a::fmi2Component,
                t: a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_time::<M>(c, t) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: a::fmi2Component,
                x: *const a::fmi2Real,
                nx: usize,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::set_continuous_states::<M>(c, x, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: a::fmi2Component,
                dx: *mut a::fmi2Real,
                nx: usize,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_derivatives::<M>(c, dx, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: a::fmi2Component,
                z: *mut a::fmi2Real,
                ni: usize,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_event_indicators::<M>(c, z, ni) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: a::fmi2Component,
                x: *mut a::fmi2Real,
                nx: usize,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_continuous_states::<M>(c, x, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: a::fmi2Component,
                x: *mut a::fmi2Real,
                nx: usize,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_nominals::<M>(c, x, nx) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: a::fmi2Component,
                _vr: *const a::fmi2ValueReference,
                _n: usize,
                _order: *const a::fmi2Integer,
                _v: *const a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::io_derivatives::<M>(c, "fmi2SetRealInputDerivatives") as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: a::fmi2Component,
                _vr: *const a::fmi2ValueReference,
                _n: usize,
                _order: *const a::fmi2Integer,
                _v: *mut a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::io_derivatives::<M>(c, "fmi2GetRealOutputDerivatives") as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: a::fmi2Component,
                t: a::fmi2Real,
                h: a::fmi2Real,
                no_prior: a::fmi2Boolean,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::do_step::<M>(c, t, h, no_prior) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: a::fmi2Component) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::cancel_step::<M>(c) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: a::fmi2Component,
                k: a::fmi2StatusKind,
                v: *mut a::fmi2Status,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_status::<M>(c, k as _, v as *mut _) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: a::fmi2Component,
                k: a::fmi2StatusKind,
                v: *mut a::fmi2Real,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_real_status::<M>(c, k as _, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: a::fmi2Component,
                k: a::fmi2StatusKind,
                v: *mut a::fmi2Integer,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_integer_status::<M>(c, k as _, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: a::fmi2Component,
                k: a::fmi2StatusKind,
                v: *mut a::fmi2Boolean,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_boolean_status::<M>(c, k as _, v) as _ }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: a::fmi2Component,
                k: a::fmi2StatusKind,
                v: *mut a::fmi2String,
            ) -> a::fmi2Status {
                // SAFETY: forwarded unchanged; `entry` checks every pointer.
                unsafe { e::get_string_status::<M>(c, k as _, v) as _ }
            }
        }
    };
}
