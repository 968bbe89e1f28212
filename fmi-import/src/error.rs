//! [`ImportError`] for loading and instantiating; the errors of running units
//! ([`FmuError`], [`Status`]) are the unit crate's.

pub use cosim_unit::error::code;
pub use cosim_unit::{FmuError, Status};
use std::path::PathBuf;

/// Loading an FMU or creating an instance failed. Every variant names the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("cannot read '{}': {cause}", path.display())]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },

    #[error("'{}' is not a valid FMU archive (zip): {reason}", path.display())]
    CorruptArchive { path: PathBuf, reason: String },

    #[error("'{}' contains no modelDescription.xml", path.display())]
    MissingModelDescription { path: PathBuf },

    #[error("modelDescription.xml of '{}' is invalid: {reason}", path.display())]
    InvalidModelDescription { path: PathBuf, reason: String },

    #[error("'{}': {}", path.display(), unsupported_version(version.as_deref()))]
    UnsupportedFmiVersion {
        path: PathBuf,
        /// The `fmiVersion` attribute, if any.
        version: Option<String>,
    },

    #[error("'{}' does not provide {interface}", path.display())]
    UnsupportedInterface {
        path: PathBuf,
        interface: &'static str,
    },

    #[error("'{}' has no binary for this platform: {} is missing", fmu.display(), expected.display())]
    MissingBinary { fmu: PathBuf, expected: PathBuf },

    #[error("'{}': cannot load {}: {reason}", fmu.display(), library.display())]
    LoadLibrary {
        fmu: PathBuf,
        library: PathBuf,
        reason: String,
    },

    #[error("'{}': {} lacks {} required for {interface}: missing symbol {}",
        fmu.display(),
        library.display(),
        if symbols.len() == 1 { "an FMI 2.0 function" } else { "FMI 2.0 functions" },
        symbols.join(", "))]
    MissingSymbols {
        fmu: PathBuf,
        library: PathBuf,
        interface: &'static str,
        symbols: Vec<&'static str>,
    },

    #[error("'{}': {} reports {what} \"{found}\", expected \"{expected}\"", fmu.display(), library.display())]
    PlatformMismatch {
        fmu: PathBuf,
        library: PathBuf,
        what: &'static str,
        found: String,
        expected: &'static str,
    },

    #[error("fmi2Instantiate of '{instance}' ({interface}) from '{}' failed: {message}", path.display())]
    Instantiation {
        path: PathBuf,
        instance: String,
        interface: &'static str,
        message: String,
    },

    #[error("'{}': {feature}", path.display())]
    UnsupportedFeature { path: PathBuf, feature: String },

    #[error("invalid argument for '{}': {reason}", path.display())]
    InvalidArgument { path: PathBuf, reason: String },
}

/// Why a model description of another FMI version is refused, named by its major version.
fn unsupported_version(version: Option<&str>) -> String {
    const ONLY: &str = "this master imports FMI 2.0 and FMI 3.0";
    match version {
        Some(v @ "1.0") => format!("FMI {v} is not supported ({ONLY})"),
        Some(v) => format!("fmiVersion \"{v}\" is neither FMI 2.0 (\"2.0\") nor 3.0; {ONLY}"),
        None => format!("the model description declares no fmiVersion; {ONLY}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn another_fmi_version_is_named_by_its_major_version() {
        let msg = |v: Option<&str>| {
            ImportError::UnsupportedFmiVersion {
                path: "/x/Stair.fmu".into(),
                version: v.map(String::from),
            }
            .to_string()
        };
        assert_eq!(
            msg(Some("1.0")),
            "'/x/Stair.fmu': FMI 1.0 is not supported (this master imports FMI 2.0 and FMI 3.0)"
        );
        assert!(msg(Some("2.banana")).contains("fmiVersion \"2.banana\" is neither FMI 2.0"));
        assert!(msg(None).contains("declares no fmiVersion"));
    }

    #[test]
    fn missing_symbol_message_names_file_and_symbol() {
        let e = ImportError::MissingSymbols {
            fmu: "/x/M.fmu".into(),
            library: "binaries/linux64/M.so".into(),
            interface: "CoSimulation",
            symbols: vec!["fmi2DoStep"],
        };
        let s = e.to_string();
        assert!(
            s.contains("'/x/M.fmu'") && s.contains("binaries/linux64/M.so"),
            "{s}"
        );
        assert!(s.contains("missing symbol fmi2DoStep"), "{s}");
    }
}
