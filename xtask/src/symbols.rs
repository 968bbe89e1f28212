//! Checks that a library exports every FMI 2.0 function its interfaces require. Importers such
//! as FMPy resolve all of them when loading, so one missing export makes the FMU unusable.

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

/// The functions the declared interfaces require, in the standard's order.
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
/// skipped), an error naming the library and the missing functions when exports are missing.
pub fn check(library: &Path, interfaces: &Interfaces) -> Result<bool> {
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
    let absent = missing(
        &String::from_utf8_lossy(&output.stdout),
        &required(interfaces),
    );
    if !absent.is_empty() {
        bail!(
            "{} does not export {} required FMI 2.0 function(s): {}",
            library.display(),
            absent.len(),
            absent.join(", ")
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
    fn finds_missing_exports_in_nm_output() {
        let nm = "0000000000012340 T fmi2DoStep\n0000000000012350 T fmi2GetVersion\n";
        assert_eq!(
            missing(nm, &["fmi2DoStep", "fmi2GetVersion", "fmi2CancelStep"]),
            ["fmi2CancelStep"]
        );
    }
}
