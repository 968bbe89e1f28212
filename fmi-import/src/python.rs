//! FMUs whose binary embeds CPython (pythonfmu builds them) but is not linked against
//! libpython: the Python symbols are meant to come from the host process, as they do inside
//! FMPy. For any other host the importer finds the `python3` on `PATH`, loads its shared
//! libpython with `RTLD_GLOBAL` once (it stays loaded: an interpreter cannot be unloaded) and
//! retries the FMU's binary.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Whether a `dlopen` failure is a missing CPython symbol (`undefined symbol: _Py_NoneStruct`).
pub(crate) fn needs_libpython(reason: &str) -> bool {
    reason
        .split("undefined symbol: ")
        .nth(1)
        .is_some_and(|sym| sym.starts_with("Py") || sym.starts_with("_Py"))
}

/// The libpython that was loaded, or why none could be: computed once per process.
pub(crate) fn load_libpython() -> Result<&'static Path, String> {
    static LOADED: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    LOADED
        .get_or_init(|| {
            let python = python_on_path().ok_or_else(|| {
                "no python3 on PATH; put a python3 with a shared libpython on PATH (the one \
                 whose packages the FMU needs)"
                    .to_string()
            })?;
            let lib = libpython_of(&python)?;
            // SAFETY: loading libpython runs its initialisers, which only set up the library;
            // the interpreter starts when the FMU calls Py_Initialize. RTLD_GLOBAL makes its
            // symbols resolve the FMU binary's undefined ones, which is the purpose here.
            let handle = unsafe {
                libloading::os::unix::Library::open(
                    Some(&lib),
                    libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL,
                )
            }
            .map_err(|e| {
                format!(
                    "cannot load {} (of {}): {e}",
                    lib.display(),
                    python.display()
                )
            })?;
            // Never unloaded: the FMU's interpreter lives as long as the process.
            std::mem::forget(handle);
            log::info!(
                "loaded {} from {} globally: the FMU's binary embeds Python",
                lib.display(),
                python.display()
            );
            Ok(lib)
        })
        .as_deref()
        .map_err(Clone::clone)
}

/// The first `python3` on `PATH` (a pyenv shim or a venv's link is fine: it is run, not read).
fn python_on_path() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join("python3"))
        .find(|p| p.is_file())
}

/// Asks `python` where its shared libpython is.
fn libpython_of(python: &Path) -> Result<PathBuf, String> {
    const ASK: &str = "import sysconfig as s; v = s.get_config_var; \
                       print(v('Py_ENABLE_SHARED') or 0); print(v('LIBDIR') or ''); \
                       print(v('INSTSONAME') or v('LDLIBRARY') or '')";
    let out = Command::new(python)
        .args(["-c", ASK])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} failed: {}",
            python.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines = text.lines();
    let (shared, dir, name) = (lines.next(), lines.next(), lines.next());
    if shared != Some("1") {
        return Err(format!(
            "{} has no shared libpython (built without --enable-shared); use a python3 that \
             has one",
            python.display()
        ));
    }
    let lib = Path::new(dir.unwrap_or_default()).join(name.unwrap_or_default());
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(format!(
            "{} names its libpython {}, which does not exist",
            python.display(),
            lib.display()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_missing_python_symbols_call_for_libpython() {
        let reason = "/tmp/x/binaries/linux64/Osc.so: undefined symbol: _Py_NoneStruct";
        assert!(needs_libpython(reason));
        assert!(needs_libpython("undefined symbol: PyExc_TypeError"));
        assert!(!needs_libpython("/tmp/x.so: undefined symbol: cblas_dgemm"));
        assert!(!needs_libpython(
            "cannot open shared object file: No such file"
        ));
    }
}
