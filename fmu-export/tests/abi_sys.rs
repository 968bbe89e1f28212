//! Every exported function has exactly the type of the official header's typedef, and our
//! hand-declared structs have the headers' layout. The macro is instantiated with the types of
//! `fmi-sys` (bindgen over the standard's headers), so a signature mismatch fails to compile.

mod common;
use common::Decay;
use fmi_sys::fmi2 as sys;
use std::mem::{align_of, offset_of, size_of};

fmu_export::export_fmu!(Decay, fmi_sys::fmi2);

#[test]
fn exported_signatures_match_the_standard_headers() {
    use __fmi2_exports::*;
    let _: sys::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
    let _: sys::fmi2GetVersionTYPE = Some(fmi2GetVersion);
    let _: sys::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
    let _: sys::fmi2InstantiateTYPE = Some(fmi2Instantiate);
    let _: sys::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
    let _: sys::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
    let _: sys::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
    let _: sys::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
    let _: sys::fmi2TerminateTYPE = Some(fmi2Terminate);
    let _: sys::fmi2ResetTYPE = Some(fmi2Reset);
    let _: sys::fmi2GetRealTYPE = Some(fmi2GetReal);
    let _: sys::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
    let _: sys::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
    let _: sys::fmi2GetStringTYPE = Some(fmi2GetString);
    let _: sys::fmi2SetRealTYPE = Some(fmi2SetReal);
    let _: sys::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
    let _: sys::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
    let _: sys::fmi2SetStringTYPE = Some(fmi2SetString);
    let _: sys::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
    let _: sys::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
    let _: sys::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
    let _: sys::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
    let _: sys::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
    let _: sys::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
    let _: sys::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
    let _: sys::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
    let _: sys::fmi2NewDiscreteStatesTYPE = Some(fmi2NewDiscreteStates);
    let _: sys::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
    let _: sys::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
    let _: sys::fmi2SetTimeTYPE = Some(fmi2SetTime);
    let _: sys::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
    let _: sys::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
    let _: sys::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
    let _: sys::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
    let _: sys::fmi2GetNominalsOfContinuousStatesTYPE = Some(fmi2GetNominalsOfContinuousStates);
    let _: sys::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
    let _: sys::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
    let _: sys::fmi2DoStepTYPE = Some(fmi2DoStep);
    let _: sys::fmi2CancelStepTYPE = Some(fmi2CancelStep);
    let _: sys::fmi2GetStatusTYPE = Some(fmi2GetStatus);
    let _: sys::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
    let _: sys::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
    let _: sys::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
    let _: sys::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
}

#[test]
fn hand_declared_structs_have_the_header_layout() {
    use fmu_export::abi as ours;
    macro_rules! same_layout {
        ($a:ty, $b:ty, $($f:ident),*) => {
            assert_eq!(size_of::<$a>(), size_of::<$b>());
            assert_eq!(align_of::<$a>(), align_of::<$b>());
            $(assert_eq!(offset_of!($a, $f), offset_of!($b, $f), stringify!($f));)*
        };
    }
    same_layout!(
        ours::fmi2CallbackFunctions,
        sys::fmi2CallbackFunctions,
        logger,
        allocateMemory,
        freeMemory,
        stepFinished,
        componentEnvironment
    );
    same_layout!(
        ours::fmi2EventInfo,
        sys::fmi2EventInfo,
        newDiscreteStatesNeeded,
        terminateSimulation,
        nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged,
        nextEventTimeDefined,
        nextEventTime
    );
    assert_eq!(ours::fmi2OK, sys::fmi2Status_fmi2OK);
    assert_eq!(ours::fmi2Error, sys::fmi2Status_fmi2Error);
    assert_eq!(ours::fmi2Fatal, sys::fmi2Status_fmi2Fatal);
    assert_eq!(ours::fmi2Pending, sys::fmi2Status_fmi2Pending);
    assert_eq!(ours::fmi2CoSimulation, sys::fmi2Type_fmi2CoSimulation);
    assert_eq!(ours::fmi2ModelExchange, sys::fmi2Type_fmi2ModelExchange);
    assert_eq!(
        ours::fmi2LastSuccessfulTime,
        sys::fmi2StatusKind_fmi2LastSuccessfulTime
    );
    assert_eq!(ours::fmi2Terminated, sys::fmi2StatusKind_fmi2Terminated);
}
