//! Logging through the importer's variadic `fmi2CallbackLogger`, under the categories policy of
//! [`crate::categories`].

use std::ffi::CString;
use std::fmt;

use crate::categories::{DebugCategories, LOG_CALLS_C};
pub use crate::categories::{LOG_EVENTS, LOG_STATUS_ERROR, LOG_STATUS_FATAL, LOG_STATUS_WARNING};
use crate::fmi2::abi::*;

/// Escape `%` so the text is safe as a printf format string with no arguments.
pub fn escape_percent(s: &str) -> String {
    s.replace('%', "%%")
}

/// A `CString` from any text: interior NULs would truncate the message, so they become `?`.
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "?")).expect("NULs replaced")
}

/// Whether a message of `status` reaches the importer whatever the debug settings: FMI 2.0
/// §2.1.3 expects the logger to have shown the message behind a warning, error or fatal
/// status, and one behind `fmi2Discard` only in debug mode.
pub(crate) fn always_fmi2(status: fmi2Status) -> bool {
    matches!(status, fmi2Warning | fmi2Error | fmi2Fatal)
}

/// The importer's logger plus the debug-logging settings of one instance.
#[derive(Clone)]
pub struct Logger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    debug: DebugCategories,
}

// SAFETY: the environment pointer is opaque to us and only handed back to the importer's
// logger; the standard lets an instance be used from any one thread at a time.
unsafe impl Send for Logger {}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            callback,
            env,
            instance_name: c_string(instance_name),
            debug: DebugCategories::at_instantiation(logging_on),
        }
    }

    /// Whether every FMI call is to be logged (category `logCalls`).
    #[inline]
    pub fn log_calls(&self) -> bool {
        self.debug.calls()
    }

    /// `fmi2SetDebugLogging`: `on` for the given categories, for all if none is given.
    pub fn set_debug_logging<S: AsRef<str>>(&mut self, on: bool, categories: &[S]) {
        self.debug.set(on, categories);
    }

    /// Emit a message. Warnings, errors and fatal messages always reach the importer; other
    /// categories only when debug logging enables them, and only then is the text formatted.
    pub fn log(&self, status: fmi2Status, category: &str, message: fmt::Arguments<'_>) {
        if !always_fmi2(status) && !self.debug.enabled(category) {
            return;
        }
        let Some(cb) = self.callback else { return };
        let text = match message.as_str() {
            Some(s) => escape_percent(s),
            None => escape_percent(&message.to_string()),
        };
        let cat = c_string(category);
        let msg = c_string(&text);
        // SAFETY: `cb` is the importer's logger copied at instantiation; all strings are valid
        // NUL-terminated C strings that outlive the call, and the format string has no
        // conversion specifications left, so no variadic arguments are read.
        unsafe {
            cb(
                self.env,
                self.instance_name.as_ptr(),
                status,
                cat.as_ptr(),
                msg.as_ptr(),
            )
        };
    }

    /// The message of category `logCalls` for a call of `func`, when [`Logger::log_calls`]
    /// says so. Out of line, so the check is all an untraced call pays; `func` is one of the
    /// layer's function names, which hold neither `%` nor NUL.
    #[cold]
    #[inline(never)]
    pub fn log_call(&self, func: &'static str) {
        let Some(cb) = self.callback else { return };
        debug_assert!(!func.contains(['%', '\0']), "{func}");
        let msg = c_string(func);
        // SAFETY: as in `log`; the format string is a function name, without conversions.
        unsafe {
            cb(
                self.env,
                self.instance_name.as_ptr(),
                fmi2OK,
                LOG_CALLS_C.as_ptr(),
                msg.as_ptr(),
            )
        };
    }

    /// Category that carries a message of the given status.
    pub fn category_for(status: fmi2Status) -> &'static str {
        match status {
            fmi2Warning => LOG_STATUS_WARNING,
            fmi2Fatal => LOG_STATUS_FATAL,
            fmi2Error | fmi2Discard => LOG_STATUS_ERROR,
            _ => LOG_EVENTS,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::categories::LOG_CALLS;
    use std::collections::HashMap;
    use std::ffi::c_void;
    use std::sync::Mutex;

    #[test]
    fn percent_is_doubled_and_nul_replaced() {
        assert_eq!(escape_percent("100% of %s"), "100%% of %%s");
        assert_eq!(c_string("a\0b").as_bytes(), b"a?b");
    }

    /// Messages the C logger of `fmi-sys` (a real variadic function that formats with
    /// vsnprintf) received, counted per (instance, level).
    static SEEN: Mutex<Option<HashMap<(String, log::Level), usize>>> = Mutex::new(None);
    struct Count;
    impl log::Log for Count {
        fn enabled(&self, _: &log::Metadata) -> bool {
            true
        }
        fn log(&self, r: &log::Record) {
            *SEEN
                .lock()
                .unwrap()
                .get_or_insert_default()
                .entry((r.target().to_string(), r.level()))
                .or_default() += 1;
        }
        fn flush(&self) {}
    }

    fn counting_logger(instance: &str, logging_on: bool) -> Logger {
        static INIT: std::sync::Once = std::sync::Once::new();
        INIT.call_once(|| {
            log::set_logger(&Count).unwrap();
            log::set_max_level(log::LevelFilter::Trace);
        });
        // SAFETY: the C shim has the fmi2CallbackLogger signature; only the pointer type differs.
        let cb = unsafe {
            std::mem::transmute::<
                *const c_void,
                unsafe extern "C" fn(*mut c_void, *const i8, u32, *const i8, *const i8, ...),
            >(fmi_sys::fmi2::logger::callback_logger_handler as *const c_void)
        };
        Logger::new(Some(cb), std::ptr::null_mut(), instance, logging_on)
    }

    fn seen(instance: &str, level: log::Level) -> usize {
        let s = SEEN.lock().unwrap();
        s.as_ref()
            .and_then(|m| m.get(&(instance.to_string(), level)))
            .copied()
            .unwrap_or(0)
    }

    /// A `Display` that counts how often it was formatted.
    struct Counted<'a>(&'a std::cell::Cell<usize>);
    impl fmt::Display for Counted<'_> {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            self.0.set(self.0.get() + 1);
            f.write_str("fmi2DoStep")
        }
    }

    #[test]
    fn disabled_debug_messages_are_neither_formatted_nor_passed_on() {
        let l = counting_logger("unit-off", true);
        let formatted = std::cell::Cell::new(0);
        l.log(fmi2OK, LOG_CALLS, format_args!("{}", Counted(&formatted)));
        assert_eq!(formatted.get(), 0);
        assert_eq!(seen("unit-off", log::Level::Info), 0);
        // an enabled category is formatted once and passed on once
        l.log(fmi2OK, LOG_EVENTS, format_args!("{}", Counted(&formatted)));
        assert_eq!(formatted.get(), 1);
        assert_eq!(seen("unit-off", log::Level::Info), 1);
    }

    #[test]
    fn warnings_and_errors_pass_with_debug_logging_off() {
        let l = counting_logger("unit-quiet", false);
        l.log(fmi2Warning, LOG_STATUS_WARNING, format_args!("w"));
        l.log(fmi2Error, LOG_STATUS_ERROR, format_args!("e"));
        l.log(fmi2Fatal, LOG_STATUS_FATAL, format_args!("f"));
        l.log(fmi2Discard, LOG_STATUS_ERROR, format_args!("d"));
        l.log(fmi2OK, LOG_EVENTS, format_args!("event"));
        assert_eq!(seen("unit-quiet", log::Level::Warn), 1);
        assert_eq!(seen("unit-quiet", log::Level::Error), 2);
        // a discard is a debug-mode message in FMI 2.0, as events are
        assert_eq!(seen("unit-quiet", log::Level::Trace), 0);
        assert_eq!(seen("unit-quiet", log::Level::Info), 0);
    }
}
