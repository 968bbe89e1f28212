//! Loading an FMU's shared library and checking it exports what the importer calls.
//!
//! The `fmi` crate's binding (`fmi::fmi2::binding::Fmi2Binding`, generated from the standard's
//! headers) loads every symbol lazily and panics when a missing one is called; here every
//! symbol the importer uses is checked once at load, so a defective binary is an
//! [`ImportError`] naming the missing functions instead.

use std::collections::BTreeMap;
use std::ffi::CStr;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use fmi::fmi2::binding as b;

use crate::error::ImportError;
use crate::python;

/// The platform folder under `binaries/` (FMI 2.0 §2.1.1, with the usual Linux/aarch64 reuse of
/// `linux64`) and the shared-library suffix.
pub(crate) fn platform_folder() -> Option<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64" | "aarch64") => Some("linux64"),
        ("linux", "x86") => Some("linux32"),
        ("windows", "x86_64") => Some("win64"),
        ("windows", "x86") => Some("win32"),
        ("macos", "x86_64" | "aarch64") => Some("darwin64"),
        _ => None,
    }
}

/// `binaries/<platform>/<model identifier><suffix>`, relative to the FMU root.
pub(crate) fn library_relpath(model_identifier: &str) -> Option<PathBuf> {
    let folder = platform_folder()?;
    let file = format!("{model_identifier}{}", std::env::consts::DLL_SUFFIX);
    Some(Path::new("binaries").join(folder).join(file))
}

/// A loaded FMU library whose required symbols were all found.
pub(crate) struct Library {
    pub binding: b::Fmi2Binding,
    /// The file loaded (canonical): the same file is the same library in this process, so
    /// two FMUs loaded from one unpacked directory share it, and two archives unpacked
    /// apart do not.
    file: PathBuf,
}

/// Per library file: the live instance of an FMU that declares
/// `canBeInstantiatedOnlyOncePerProcess`.
static EXCLUSIVE: Mutex<BTreeMap<PathBuf, String>> = Mutex::new(BTreeMap::new());

/// The claim of a library's one instance in this process, released when dropped.
pub(crate) struct ExclusiveClaim(PathBuf);

impl ExclusiveClaim {
    /// The instance returned fmi2Fatal and is never freed: the library stays taken, and says
    /// why to whoever asks next.
    pub fn keep_after_fatal(self) {
        if let Ok(mut live) = EXCLUSIVE.lock()
            && let Some(who) = live.get_mut(&self.0)
        {
            who.push_str(" (never freed: it returned fmi2Fatal)");
        }
        std::mem::forget(self);
    }
}

impl Drop for ExclusiveClaim {
    fn drop(&mut self) {
        if let Ok(mut live) = EXCLUSIVE.lock() {
            live.remove(&self.0);
        }
    }
}

/// Which symbol set a library must provide.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Needs {
    pub cs: bool,
    pub me: bool,
}

macro_rules! missing {
    ($binding:expr, $out:expr, $($name:ident),+ $(,)?) => {
        $( if $binding.$name.is_err() { $out.push(stringify!($name)); } )+
    };
}

/// The functions the importer calls; an FMU lacking any of them is rejected at load.
fn missing_symbols(binding: &b::Fmi2Binding, needs: Needs) -> Vec<&'static str> {
    let mut out = Vec::new();
    missing!(
        binding,
        out,
        fmi2GetTypesPlatform,
        fmi2GetVersion,
        fmi2Instantiate,
        fmi2FreeInstance,
        fmi2SetupExperiment,
        fmi2EnterInitializationMode,
        fmi2ExitInitializationMode,
        fmi2Terminate,
        fmi2GetReal,
        fmi2GetInteger,
        fmi2GetBoolean,
        fmi2SetReal,
        fmi2SetInteger,
        fmi2SetBoolean,
    );
    if needs.cs {
        missing!(binding, out, fmi2DoStep);
    }
    if needs.me {
        missing!(
            binding,
            out,
            fmi2EnterEventMode,
            fmi2NewDiscreteStates,
            fmi2EnterContinuousTimeMode,
            fmi2CompletedIntegratorStep,
            fmi2SetTime,
            fmi2SetContinuousStates,
            fmi2GetDerivatives,
            fmi2GetEventIndicators,
            fmi2GetContinuousStates,
            fmi2GetNominalsOfContinuousStates,
        );
    }
    out
}

impl Library {
    /// Loads `root/relpath` and validates it; `fmu` is the path the user gave (for messages).
    pub fn load(
        fmu: &Path,
        root: &Path,
        relpath: &Path,
        needs: Needs,
    ) -> Result<Library, ImportError> {
        let full = root.join(relpath);
        if !full.is_file() {
            return Err(ImportError::MissingBinary {
                fmu: fmu.to_owned(),
                expected: relpath.to_owned(),
            });
        }
        let interface = match (needs.cs, needs.me) {
            (true, true) => "CoSimulation and ModelExchange",
            (true, false) => "CoSimulation",
            _ => "ModelExchange",
        };
        let load_error = |reason: String| ImportError::LoadLibrary {
            fmu: fmu.to_owned(),
            library: relpath.to_owned(),
            reason,
        };
        // SAFETY: loading a library runs its initialisers; executing the FMU's code is the
        // purpose of importing it, and nothing else in this process depends on that library.
        let binding = match unsafe { b::Fmi2Binding::new(&full) } {
            Ok(binding) => binding,
            Err(e) if python::needs_libpython(&e.to_string()) => {
                let first = e.to_string();
                python::load_libpython().map_err(|why| {
                    load_error(format!("{first} (the binary embeds Python: {why})"))
                })?;
                // SAFETY: as above; libpython now provides the symbols the binary lacked.
                unsafe { b::Fmi2Binding::new(&full) }.map_err(|e| load_error(e.to_string()))?
            }
            Err(e) => return Err(load_error(e.to_string())),
        };
        let symbols = missing_symbols(&binding, needs);
        if !symbols.is_empty() {
            return Err(ImportError::MissingSymbols {
                fmu: fmu.to_owned(),
                library: relpath.to_owned(),
                interface,
                symbols,
            });
        }
        let lib = Library {
            binding,
            file: full.canonicalize().unwrap_or(full),
        };
        let mismatch = |what, found: String, expected| ImportError::PlatformMismatch {
            fmu: fmu.to_owned(),
            library: relpath.to_owned(),
            what,
            found,
            expected,
        };
        let version = lib.static_string(|bd| bd.fmi2GetVersion.as_ref().ok().copied());
        if version.as_deref() != Some("2.0") {
            return Err(mismatch(
                "fmi2GetVersion",
                version.unwrap_or_else(|| "NULL".into()),
                "2.0",
            ));
        }
        let platform = lib.static_string(|bd| bd.fmi2GetTypesPlatform.as_ref().ok().copied());
        if platform.as_deref() != Some("default") {
            return Err(mismatch(
                "fmi2GetTypesPlatform",
                platform.unwrap_or_else(|| "NULL".into()),
                "default",
            ));
        }
        Ok(lib)
    }

    /// Claims the library's one instance for `instance`; `Err` names the live one.
    pub fn claim_exclusive(&self, instance: &str) -> Result<ExclusiveClaim, String> {
        let mut live = EXCLUSIVE.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(other) = live.get(&self.file) {
            return Err(other.clone());
        }
        live.insert(self.file.clone(), format!("'{instance}'"));
        Ok(ExclusiveClaim(self.file.clone()))
    }

    /// Calls a `const char* f(void)` of the library and copies the result.
    fn static_string(
        &self,
        f: impl FnOnce(&b::Fmi2Binding) -> Option<unsafe extern "C" fn() -> *const std::ffi::c_char>,
    ) -> Option<String> {
        let f = f(&self.binding)?;
        // SAFETY: a symbol of the loaded library with the header's signature, no arguments.
        let p = unsafe { f() };
        if p.is_null() {
            return None;
        }
        // SAFETY: non-NULL; the standard requires a static NUL-terminated string.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}
