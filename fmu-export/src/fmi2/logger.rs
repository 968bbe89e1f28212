//! Logging through the importer's variadic `fmi2CallbackLogger`.

use std::ffi::CString;

use crate::fmi2::abi::*;

/// Categories every FMU of this layer understands, in addition to the model's own.
pub const LOG_EVENTS: &str = "logEvents";
pub const LOG_CALLS: &str = "logCalls";
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
pub const LOG_STATUS_ERROR: &str = "logStatusError";
pub const LOG_STATUS_FATAL: &str = "logStatusFatal";

/// Escape `%` so the text is safe as a printf format string with no arguments.
pub fn escape_percent(s: &str) -> String {
    s.replace('%', "%%")
}

/// A `CString` from any text: interior NULs would truncate the message, so they become `?`.
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "?")).expect("NULs replaced")
}

/// The importer's logger plus the debug-logging settings of one instance.
#[derive(Clone)]
pub struct Logger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    logging_on: bool,
    /// Enabled categories; empty with `logging_on` means all.
    enabled: Vec<String>,
    /// `enabled(LOG_CALLS)`, cached: it is asked on every call.
    log_calls: bool,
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
            logging_on,
            enabled: Vec::new(),
            log_calls: logging_on,
        }
    }

    /// Whether every FMI call is to be logged (category `logCalls`).
    #[inline]
    pub fn log_calls(&self) -> bool {
        self.log_calls
    }

    /// `fmi2SetDebugLogging`: turn debug logging on or off for the given categories (all if none).
    pub fn set_debug_logging(&mut self, on: bool, categories: Vec<String>) {
        if categories.is_empty() {
            self.logging_on = on;
            self.enabled.clear();
        } else if on {
            if !self.logging_on {
                self.enabled.clear();
            }
            self.logging_on = true;
            for c in categories {
                if !self.enabled.contains(&c) {
                    self.enabled.push(c);
                }
            }
        } else {
            self.enabled.retain(|e| !categories.contains(e));
            if self.enabled.is_empty() {
                self.logging_on = false;
            }
        }
        self.log_calls = self.enabled(LOG_CALLS);
    }

    /// Whether a debug message of this category would be emitted.
    pub fn enabled(&self, category: &str) -> bool {
        self.logging_on && (self.enabled.is_empty() || self.enabled.iter().any(|c| c == category))
    }

    /// Emit a message. Warnings, errors and fatal messages always reach the importer; other
    /// categories only when debug logging enables them.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        let always = matches!(status, fmi2Warning | fmi2Discard | fmi2Error | fmi2Fatal);
        if !always && !self.enabled(category) {
            return;
        }
        let Some(cb) = self.callback else { return };
        let cat = c_string(category);
        let msg = c_string(&escape_percent(message));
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

    #[test]
    fn percent_is_doubled_and_nul_replaced() {
        assert_eq!(escape_percent("100% of %s"), "100%% of %%s");
        assert_eq!(c_string("a\0b").as_bytes(), b"a?b");
    }

    #[test]
    fn categories_follow_set_debug_logging() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "i", false);
        assert!(!l.enabled(LOG_EVENTS));
        l.set_debug_logging(true, vec![]);
        assert!(l.enabled(LOG_EVENTS) && l.enabled(LOG_CALLS));
        l.set_debug_logging(true, vec![LOG_EVENTS.into()]);
        // turning a category on while all were on keeps logging on, now for that one only
        assert!(l.enabled(LOG_EVENTS));
        assert!(!l.enabled(LOG_CALLS) && !l.log_calls() && !l.enabled(LOG_STATUS_WARNING));
        l.set_debug_logging(false, vec![LOG_EVENTS.into()]);
        assert!(!l.enabled(LOG_EVENTS));
        // all on again, so that switching everything off has something to switch off
        l.set_debug_logging(true, vec![]);
        assert!(l.enabled(LOG_CALLS) && l.log_calls() && l.enabled(LOG_EVENTS));
        l.set_debug_logging(false, vec![]);
        assert!(!l.enabled(LOG_CALLS) && !l.log_calls() && !l.enabled(LOG_EVENTS));
    }
}
