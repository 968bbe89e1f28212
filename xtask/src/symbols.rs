//! Checks that a library exports every function of its FMI version that its interfaces require,
//! and none of the other version's. Importers such as FMPy resolve all of them when loading, so
//! one missing export makes the FMU unusable; and each archive ships a binary of its own version
//! (the FMI 2.0 one exactly what it was before FMI 3.0 was added).

use std::path::Path;
use std::process::Command;

use anyhow::{Result, bail};

use crate::model_identifier::Interfaces;

const COMMON: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
];

const CO_SIMULATION: &[&str] = &[
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

const MODEL_EXCHANGE: &[&str] = &[
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

/// Every function of `fmi3Functions.h` (FMI 3.0.x): the FMI 3.0 binding exports them all,
/// whatever the interfaces, since FMPy's FMI 3.0 classes resolve the common ones and those of
/// their interface at load, and an FMU that offers a function's feature nowhere answers
/// `fmi3Error` from it.
pub const FMI3: &[&str] = &[
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// The FMI version of a library's exports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

impl Version {
    /// The prefix every function of the version has.
    fn prefix(self) -> &'static str {
        match self {
            Version::Fmi2 => "fmi2",
            Version::Fmi3 => "fmi3",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Version::Fmi2 => "FMI 2.0",
            Version::Fmi3 => "FMI 3.0",
        }
    }

    /// The functions a library of this version must export for `interfaces`.
    pub fn required(self, interfaces: &Interfaces) -> Vec<&'static str> {
        match self {
            Version::Fmi2 => required(interfaces),
            Version::Fmi3 => FMI3.to_vec(),
        }
    }
}

/// Defined symbols of the other FMI version (`fmi2…` in an FMI 3.0 library and the reverse).
pub fn foreign(nm_output: &str, version: Version) -> Vec<&str> {
    let other = match version {
        Version::Fmi2 => Version::Fmi3,
        Version::Fmi3 => Version::Fmi2,
    };
    nm_output
        .lines()
        .filter_map(|line| line.split_whitespace().last())
        .filter(|name| name.starts_with(other.prefix()))
        .collect()
}

/// The FMI 2.0 functions the declared interfaces require, in the standard's order.
pub fn required(interfaces: &Interfaces) -> Vec<&'static str> {
    let mut names = COMMON.to_vec();
    if interfaces.co_simulation.is_some() {
        names.extend_from_slice(CO_SIMULATION);
    }
    if interfaces.model_exchange.is_some() {
        names.extend_from_slice(MODEL_EXCHANGE);
    }
    names
}

/// Required functions absent from `nm -D --defined-only` output.
pub fn missing<'a>(nm_output: &str, required: &[&'a str]) -> Vec<&'a str> {
    let defined: std::collections::HashSet<&str> = nm_output
        .lines()
        .filter_map(|line| line.split_whitespace().last())
        .collect();
    required
        .iter()
        .copied()
        .filter(|name| !defined.contains(name))
        .collect()
}

/// Runs the check with `nm`. Returns `Ok(false)` when `nm` is not installed (the check is then
/// skipped), an error naming the library and the missing functions when exports are missing,
/// or the other version's when it exports any.
pub fn check(library: &Path, interfaces: &Interfaces, version: Version) -> Result<bool> {
    let output = match Command::new("nm")
        .arg("-D")
        .arg("--defined-only")
        .arg(library)
        .output()
    {
        Ok(output) => output,
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(err) => bail!("running nm on {}: {err}", library.display()),
    };
    if !output.status.success() {
        bail!(
            "nm -D {} failed: {}",
            library.display(),
            String::from_utf8_lossy(&output.stderr).trim()
        );
    }
    let nm = String::from_utf8_lossy(&output.stdout);
    let absent = missing(&nm, &version.required(interfaces));
    if !absent.is_empty() {
        bail!(
            "{} does not export {} required {} function(s): {}",
            library.display(),
            absent.len(),
            version.name(),
            absent.join(", ")
        );
    }
    let other = foreign(&nm, version);
    if !other.is_empty() {
        bail!(
            "{} is an {} library but exports {}",
            library.display(),
            version.name(),
            other.join(", ")
        );
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `#define fmi2… fmi2FullName(…)` lines of fmi2Functions.h (FMI 2.0.x), per section.
    const HEADER_COMMON: [&str; 25] = [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2SetDebugLogging",
        "fmi2Instantiate",
        "fmi2FreeInstance",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetReal",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetDirectionalDerivative",
    ];
    const HEADER_ME: [&str; 10] = [
        "fmi2EnterEventMode",
        "fmi2NewDiscreteStates",
        "fmi2EnterContinuousTimeMode",
        "fmi2CompletedIntegratorStep",
        "fmi2SetTime",
        "fmi2SetContinuousStates",
        "fmi2GetDerivatives",
        "fmi2GetEventIndicators",
        "fmi2GetContinuousStates",
        "fmi2GetNominalsOfContinuousStates",
    ];
    const HEADER_CS: [&str; 9] = [
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2DoStep",
        "fmi2CancelStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
    ];

    #[test]
    fn counts_match_the_fmi2_headers() {
        // fmi2Functions.h: 25 common functions, 9 for Co-Simulation, 10 for Model Exchange.
        let cs = Interfaces {
            co_simulation: Some("A".into()),
            model_exchange: None,
        };
        let both = Interfaces {
            co_simulation: Some("A".into()),
            model_exchange: Some("A".into()),
        };
        assert_eq!(required(&cs).len(), 25 + 9);
        assert_eq!(required(&both).len(), 25 + 9 + 10);
        // Which names, not their order: sorted against the header's, with no duplicates.
        let me = Interfaces {
            co_simulation: None,
            model_exchange: Some("A".into()),
        };
        let cases = [
            (cs, HEADER_CS.to_vec()),
            (me, HEADER_ME.to_vec()),
            (both, [HEADER_CS.as_slice(), &HEADER_ME].concat()),
        ];
        for (interfaces, extra) in cases {
            let mut got = required(&interfaces);
            got.sort_unstable();
            let before = got.len();
            got.dedup();
            assert_eq!(got.len(), before, "duplicates in {got:?}");
            let mut want = [HEADER_COMMON.to_vec(), extra].concat();
            want.sort_unstable();
            assert_eq!(got, want, "{interfaces:?}");
        }
    }

    #[test]
    fn fmi3_list_is_the_header_once_each() {
        // fmi3Functions.h (FMI 3.0.x) defines 75 functions.
        let mut names = FMI3.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), FMI3.len());
        assert_eq!(FMI3.len(), 75);
        assert!(FMI3.iter().all(|n| n.starts_with("fmi3")));
    }

    #[test]
    fn the_other_versions_symbols_are_found() {
        let nm = "0000000000012340 T fmi2DoStep\n0000000000012350 T fmi3GetVersion\n";
        assert_eq!(foreign(nm, Version::Fmi3), ["fmi2DoStep"]);
        assert_eq!(foreign(nm, Version::Fmi2), ["fmi3GetVersion"]);
    }

    #[test]
    fn finds_missing_exports_in_nm_output() {
        let nm = "0000000000012340 T fmi2DoStep\n0000000000012350 T fmi2GetVersion\n";
        assert_eq!(
            missing(nm, &["fmi2DoStep", "fmi2GetVersion", "fmi2CancelStep"]),
            ["fmi2CancelStep"]
        );
    }
}
