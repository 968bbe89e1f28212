//! Loading an FMI 3.0 FMU's shared library and checking it exports what the importer calls,
//! as [`crate::library`] does for FMI 2.0: a missing function is an [`ImportError`] at load
//! naming it, never a panic at the first call.

use std::ffi::CStr;
use std::path::{Path, PathBuf};

use fmi_schema::fmi3::{Description, Fmi3Type};
use fmi_sys::fmi3 as b;

use crate::error::ImportError;
use crate::python;

/// A loaded FMI 3.0 library whose required symbols were all found.
pub(crate) struct Library3 {
    pub binding: b::Fmi3Binding,
}

macro_rules! missing {
    ($binding:expr, $out:expr, $($name:ident),+ $(,)?) => {
        $( if $binding.$name.is_err() { $out.push(stringify!($name)); } )+
    };
}

/// The getter and setter of each type the model uses.
fn missing_accessors(binding: &b::Fmi3Binding, desc: &Description, out: &mut Vec<&'static str>) {
    use Fmi3Type::*;
    let used = |t: Fmi3Type| desc.variables.iter().any(|v| v.ty == t);
    let mut check = |t: Fmi3Type, get: (&'static str, bool), set: (&'static str, bool)| {
        if used(t) {
            for (name, found) in [get, set] {
                if !found {
                    out.push(name);
                }
            }
        }
    };
    macro_rules! pair {
        ($t:expr, $get:ident, $set:ident) => {
            check(
                $t,
                (stringify!($get), binding.$get.is_ok()),
                (stringify!($set), binding.$set.is_ok()),
            )
        };
    }
    pair!(Float32, fmi3GetFloat32, fmi3SetFloat32);
    pair!(Float64, fmi3GetFloat64, fmi3SetFloat64);
    pair!(Int8, fmi3GetInt8, fmi3SetInt8);
    pair!(UInt8, fmi3GetUInt8, fmi3SetUInt8);
    pair!(Int16, fmi3GetInt16, fmi3SetInt16);
    pair!(UInt16, fmi3GetUInt16, fmi3SetUInt16);
    pair!(Int32, fmi3GetInt32, fmi3SetInt32);
    pair!(UInt32, fmi3GetUInt32, fmi3SetUInt32);
    pair!(Int64, fmi3GetInt64, fmi3SetInt64);
    pair!(Enumeration, fmi3GetInt64, fmi3SetInt64);
    pair!(UInt64, fmi3GetUInt64, fmi3SetUInt64);
    pair!(Boolean, fmi3GetBoolean, fmi3SetBoolean);
    pair!(String, fmi3GetString, fmi3SetString);
    pair!(Binary, fmi3GetBinary, fmi3SetBinary);
}

fn missing_symbols(
    binding: &b::Fmi3Binding,
    desc: &Description,
    cs: bool,
    me: bool,
) -> Vec<&'static str> {
    let mut out = Vec::new();
    missing!(
        binding,
        out,
        fmi3GetVersion,
        fmi3FreeInstance,
        fmi3EnterInitializationMode,
        fmi3ExitInitializationMode,
        fmi3Terminate,
    );
    missing_accessors(binding, desc, &mut out);
    if cs {
        missing!(binding, out, fmi3InstantiateCoSimulation, fmi3DoStep);
    }
    if me {
        missing!(
            binding,
            out,
            fmi3InstantiateModelExchange,
            fmi3EnterEventMode,
            fmi3UpdateDiscreteStates,
            fmi3EnterContinuousTimeMode,
            fmi3CompletedIntegratorStep,
            fmi3SetTime,
            fmi3SetContinuousStates,
            fmi3GetContinuousStateDerivatives,
            fmi3GetEventIndicators,
            fmi3GetContinuousStates,
            fmi3GetNominalsOfContinuousStates,
        );
    }
    out.dedup();
    out
}

impl Library3 {
    /// Loads `root/relpath` and validates it for the interfaces asked (`cs`, `me`); `fmu` is
    /// the path the user gave (for messages).
    pub fn load(
        fmu: &Path,
        root: &Path,
        relpath: &Path,
        desc: &Description,
        cs: bool,
        me: bool,
    ) -> Result<Library3, ImportError> {
        let full = root.join(relpath);
        if !full.is_file() {
            return Err(ImportError::MissingBinary {
                fmu: fmu.to_owned(),
                expected: relpath.to_owned(),
            });
        }
        let load_error = |reason: String| ImportError::LoadLibrary {
            fmu: fmu.to_owned(),
            library: relpath.to_owned(),
            reason,
        };
        // SAFETY: loading a library runs its initialisers; executing the FMU's code is the
        // purpose of importing it, and nothing else in this process depends on that library.
        let binding = match unsafe { b::Fmi3Binding::new(&full) } {
            Ok(binding) => binding,
            Err(e) if python::needs_libpython(&e.to_string()) => {
                let first = e.to_string();
                python::load_libpython().map_err(|why| {
                    load_error(format!("{first} (the binary embeds Python: {why})"))
                })?;
                // SAFETY: as above; libpython now provides the symbols the binary lacked.
                unsafe { b::Fmi3Binding::new(&full) }.map_err(|e| load_error(e.to_string()))?
            }
            Err(e) => return Err(load_error(e.to_string())),
        };
        let symbols = missing_symbols(&binding, desc, cs, me);
        if !symbols.is_empty() {
            return Err(ImportError::MissingSymbols {
                fmu: fmu.to_owned(),
                library: relpath.to_owned(),
                interface: match (cs, me) {
                    (true, true) => "CoSimulation and ModelExchange",
                    (true, false) => "CoSimulation",
                    _ => "ModelExchange",
                },
                symbols,
            });
        }
        let lib = Library3 { binding };
        let version = lib.version();
        if !version.as_deref().is_some_and(|v| v.starts_with("3.")) {
            return Err(ImportError::PlatformMismatch {
                fmu: fmu.to_owned(),
                library: relpath.to_owned(),
                what: "fmi3GetVersion",
                found: version.unwrap_or_else(|| "NULL".into()),
                expected: "3.x",
            });
        }
        Ok(lib)
    }

    /// `fmi3GetVersion()`, copied.
    fn version(&self) -> Option<String> {
        let f = self.binding.fmi3GetVersion.as_ref().ok()?;
        // SAFETY: a symbol of the loaded library with the header's signature, no arguments.
        let p = unsafe { f() };
        if p.is_null() {
            return None;
        }
        // SAFETY: non-NULL; the standard requires a static NUL-terminated string.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// The library file of one interface, relative to the FMU root (FMI 3.0 names the platform
/// folders `x86_64-linux`, `aarch64-darwin`, ...).
pub(crate) fn library_relpath(model_identifier: &str) -> Option<PathBuf> {
    let arch = match std::env::consts::ARCH {
        "x86_64" => "x86_64",
        "x86" => "x86",
        "aarch64" => "aarch64",
        _ => return None,
    };
    let os = match std::env::consts::OS {
        "linux" => "linux",
        "windows" => "windows",
        "macos" => "darwin",
        _ => return None,
    };
    let file = format!("{model_identifier}{}", std::env::consts::DLL_SUFFIX);
    Some(
        Path::new("binaries")
            .join(format!("{arch}-{os}"))
            .join(file),
    )
}
