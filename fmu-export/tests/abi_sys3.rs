//! Every exported FMI 3.0 function has exactly the type of the official `fmi3FunctionTypes.h`
//! typedef: the macro is instantiated with the types of `fmi-sys` (bindgen over the standard's
//! headers), so a signature mismatch fails to compile, and each function is then assigned to
//! its header typedef.

mod common;
use common::Decay;
use fmi_sys::fmi3 as sys;
use std::mem::{align_of, size_of};

fmu_export::export_fmu3!(Decay, fmi_sys::fmi3);

#[test]
fn exported_signatures_match_the_standard_headers() {
    use __fmi3_exports::*;
    let _: sys::fmi3GetVersionTYPE = Some(fmi3GetVersion);
    let _: sys::fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
    let _: sys::fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
    let _: sys::fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
    let _: sys::fmi3InstantiateScheduledExecutionTYPE = Some(fmi3InstantiateScheduledExecution);
    let _: sys::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
    let _: sys::fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
    let _: sys::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
    let _: sys::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
    let _: sys::fmi3TerminateTYPE = Some(fmi3Terminate);
    let _: sys::fmi3ResetTYPE = Some(fmi3Reset);
    let _: sys::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
    let _: sys::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
    let _: sys::fmi3GetInt8TYPE = Some(fmi3GetInt8);
    let _: sys::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
    let _: sys::fmi3GetInt16TYPE = Some(fmi3GetInt16);
    let _: sys::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
    let _: sys::fmi3GetInt32TYPE = Some(fmi3GetInt32);
    let _: sys::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
    let _: sys::fmi3GetInt64TYPE = Some(fmi3GetInt64);
    let _: sys::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
    let _: sys::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
    let _: sys::fmi3GetStringTYPE = Some(fmi3GetString);
    let _: sys::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
    let _: sys::fmi3GetClockTYPE = Some(fmi3GetClock);
    let _: sys::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
    let _: sys::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
    let _: sys::fmi3SetInt8TYPE = Some(fmi3SetInt8);
    let _: sys::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
    let _: sys::fmi3SetInt16TYPE = Some(fmi3SetInt16);
    let _: sys::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
    let _: sys::fmi3SetInt32TYPE = Some(fmi3SetInt32);
    let _: sys::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
    let _: sys::fmi3SetInt64TYPE = Some(fmi3SetInt64);
    let _: sys::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
    let _: sys::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
    let _: sys::fmi3SetStringTYPE = Some(fmi3SetString);
    let _: sys::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
    let _: sys::fmi3SetClockTYPE = Some(fmi3SetClock);
    let _: sys::fmi3GetNumberOfVariableDependenciesTYPE = Some(fmi3GetNumberOfVariableDependencies);
    let _: sys::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
    let _: sys::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
    let _: sys::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
    let _: sys::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
    let _: sys::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
    let _: sys::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
    let _: sys::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
    let _: sys::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
    let _: sys::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
    let _: sys::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
    let _: sys::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
    let _: sys::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
    let _: sys::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
    let _: sys::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
    let _: sys::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
    let _: sys::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
    let _: sys::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
    let _: sys::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
    let _: sys::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
    let _: sys::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
    let _: sys::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
    let _: sys::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
    let _: sys::fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
    let _: sys::fmi3SetTimeTYPE = Some(fmi3SetTime);
    let _: sys::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
    let _: sys::fmi3GetContinuousStateDerivativesTYPE = Some(fmi3GetContinuousStateDerivatives);
    let _: sys::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
    let _: sys::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
    let _: sys::fmi3GetNominalsOfContinuousStatesTYPE = Some(fmi3GetNominalsOfContinuousStates);
    let _: sys::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
    let _: sys::fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
    let _: sys::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
    let _: sys::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
    let _: sys::fmi3DoStepTYPE = Some(fmi3DoStep);
    let _: sys::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);
}

#[test]
fn hand_declared_types_have_the_header_layout() {
    use fmu_export::fmi3::abi as ours;
    // C `bool` and our byte: same size and alignment, so a `bool*` is a `u8*` to us.
    assert_eq!(
        size_of::<ours::fmi3Boolean>(),
        size_of::<sys::fmi3Boolean>()
    );
    assert_eq!(
        align_of::<ours::fmi3Boolean>(),
        align_of::<sys::fmi3Boolean>()
    );
    assert_eq!(size_of::<ours::fmi3Clock>(), size_of::<sys::fmi3Clock>());
    assert_eq!(ours::fmi3OK, sys::fmi3Status_fmi3OK);
    assert_eq!(ours::fmi3Warning, sys::fmi3Status_fmi3Warning);
    assert_eq!(ours::fmi3Discard, sys::fmi3Status_fmi3Discard);
    assert_eq!(ours::fmi3Error, sys::fmi3Status_fmi3Error);
    assert_eq!(ours::fmi3Fatal, sys::fmi3Status_fmi3Fatal);
    assert_eq!(
        ours::fmi3IntervalNotYetKnown,
        sys::fmi3IntervalQualifier_fmi3IntervalNotYetKnown
    );
    assert_eq!(
        ours::fmi3IntervalUnchanged,
        sys::fmi3IntervalQualifier_fmi3IntervalUnchanged
    );
    assert_eq!(
        ours::fmi3IntervalChanged,
        sys::fmi3IntervalQualifier_fmi3IntervalChanged
    );
    // Our logger type is the header's, so the macro passes it on unchanged (this line would
    // not compile otherwise).
    let header: sys::fmi3LogMessageCallback = None;
    let _: ours::fmi3LogMessageCallback = header;
}
