//! Logging through the importer's `fmi3LogMessageCallback` (not variadic: the text goes as it is),
//! under the categories policy of [`crate::categories`].

use std::fmt;
use std::fmt::Write as _;

use crate::categories::{DebugCategories, LOG_CALLS_C};
pub use crate::categories::{LOG_EVENTS, LOG_STATUS_ERROR, LOG_STATUS_FATAL, LOG_STATUS_WARNING};
use crate::fmi2::logger::c_string;
use crate::fmi3::abi::*;

/// Whether a message of `status` reaches the importer whatever the debug settings: FMI 3.0.3
/// ("Status Returned by Functions and Logging Mechanism", §2.2.4) asks for errors and fatal
/// errors always and lets warnings and discards respect the logging settings ("if loggingOn is false [...] the FMU must not call logMessage, except for
/// fmi3Error and fmi3Fatal").
pub(crate) fn always_fmi3(status: fmi3Status) -> bool {
    matches!(status, fmi3Error | fmi3Fatal)
}

/// The importer's logger plus the debug-logging settings of one instance.
#[derive(Clone)]
pub struct Logger {
    /// NULL is allowed by FMI 3.0: the instance then logs nothing.
    callback: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    debug: DebugCategories,
    /// The instance name, prefixed to every message: FMI 3.0's callback has no argument for it.
    prefix: String,
}

// SAFETY: the environment pointer is opaque to us and only handed back to the importer's
// logger; the standard lets an instance be used from any one thread at a time.
unsafe impl Send for Logger {}

impl Logger {
    pub fn new(
        callback: fmi3LogMessageCallback,
        env: fmi3InstanceEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            callback,
            env,
            debug: DebugCategories::at_instantiation(logging_on),
            prefix: format!("{instance_name}: "),
        }
    }

    /// Whether every FMI call is to be logged (category `logCalls`).
    #[inline]
    pub fn log_calls(&self) -> bool {
        self.debug.calls()
    }

    /// `fmi3SetDebugLogging`: `on` for the given categories, for all if none is given.
    pub fn set_debug_logging<S: AsRef<str>>(&mut self, on: bool, categories: &[S]) {
        self.debug.set(on, categories);
    }

    /// Emit a message. Errors and fatal messages always reach the importer; other statuses and
    /// categories only when debug logging enables them, and only then is the text formatted.
    pub fn log(&self, status: fmi3Status, category: &str, message: fmt::Arguments<'_>) {
        if !always_fmi3(status) && !self.debug.enabled(category) {
            return;
        }
        let Some(cb) = self.callback else { return };
        let mut text = self.prefix.clone();
        let _ = text.write_fmt(message);
        let cat = c_string(category);
        let msg = c_string(&text);
        // SAFETY: `cb` is the importer's callback given at instantiation; both strings are valid
        // NUL-terminated C strings that outlive the call.
        unsafe { cb(self.env, status, cat.as_ptr(), msg.as_ptr()) };
    }

    /// The message of category `logCalls` for a call of `func`, when [`Logger::log_calls`]
    /// says so. Out of line, so the check is all an untraced call pays.
    #[cold]
    #[inline(never)]
    pub fn log_call(&self, func: &'static str) {
        let Some(cb) = self.callback else { return };
        let mut text = String::with_capacity(self.prefix.len() + func.len() + 1);
        text.push_str(&self.prefix);
        text.push_str(func);
        let msg = c_string(&text);
        // SAFETY: as in `log`.
        unsafe { cb(self.env, fmi3OK, LOG_CALLS_C.as_ptr(), msg.as_ptr()) };
    }

    /// Category that carries a message of the given status.
    pub fn category_for(status: fmi3Status) -> &'static str {
        match status {
            fmi3Warning => LOG_STATUS_WARNING,
            fmi3Fatal => LOG_STATUS_FATAL,
            fmi3Error | fmi3Discard => LOG_STATUS_ERROR,
            _ => LOG_EVENTS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::categories::LOG_CALLS;
    use std::ffi::{CStr, c_char, c_void};

    /// What one logger received: (status, category, message), through the environment pointer.
    type Seen = Vec<(fmi3Status, String, String)>;

    unsafe extern "C" fn counting(
        env: *mut c_void,
        status: fmi3Status,
        category: *const c_char,
        message: *const c_char,
    ) {
        // SAFETY: the tests pass a live `Seen` as the environment, and valid C strings.
        unsafe {
            (*(env as *mut Seen)).push((
                status,
                CStr::from_ptr(category).to_string_lossy().into_owned(),
                CStr::from_ptr(message).to_string_lossy().into_owned(),
            ))
        };
    }

    #[test]
    fn with_logging_off_only_errors_pass_and_debug_text_is_not_formatted() {
        let mut seen = Seen::new();
        let env = &mut seen as *mut Seen as *mut c_void;
        let l = Logger::new(Some(counting), env, "i", false);
        struct Panics;
        impl fmt::Display for Panics {
            fn fmt(&self, _: &mut fmt::Formatter<'_>) -> fmt::Result {
                panic!("a disabled message was formatted")
            }
        }
        l.log(fmi3OK, LOG_CALLS, format_args!("{Panics}"));
        l.log(fmi3OK, LOG_EVENTS, format_args!("{Panics}"));
        l.log(fmi3Warning, LOG_STATUS_WARNING, format_args!("{Panics}"));
        l.log(fmi3Discard, LOG_STATUS_ERROR, format_args!("{Panics}"));
        l.log(fmi3Error, LOG_STATUS_ERROR, format_args!("bad {}", 1));
        l.log(fmi3Fatal, LOG_STATUS_FATAL, format_args!("worse"));
        assert_eq!(
            seen,
            [
                (fmi3Error, LOG_STATUS_ERROR.into(), "i: bad 1".into()),
                (fmi3Fatal, LOG_STATUS_FATAL.into(), "i: worse".into()),
            ]
        );
    }

    #[test]
    fn with_logging_on_warnings_pass_and_calls_wait_to_be_named() {
        let mut seen = Seen::new();
        let env = &mut seen as *mut Seen as *mut c_void;
        let mut l = Logger::new(Some(counting), env, "i", true);
        l.log(fmi3OK, LOG_CALLS, format_args!("fmi3DoStep"));
        l.log(fmi3Warning, LOG_STATUS_WARNING, format_args!("w"));
        l.set_debug_logging(true, &[LOG_CALLS]);
        l.log(fmi3OK, LOG_CALLS, format_args!("fmi3DoStep"));
        let got: Vec<_> = seen.iter().map(|(s, c, _)| (*s, c.as_str())).collect();
        assert_eq!(
            got,
            [(fmi3Warning, LOG_STATUS_WARNING), (fmi3OK, LOG_CALLS)]
        );
    }

    #[test]
    fn a_null_callback_logs_nothing() {
        let l = Logger::new(None, std::ptr::null_mut(), "i", true);
        l.log(
            fmi3Error,
            LOG_STATUS_ERROR,
            format_args!("nobody hears this"),
        );
    }
}
