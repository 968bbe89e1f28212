//! Logging through the importer's `fmi3LogMessageCallback` (not variadic: the text goes as it is).

use std::ffi::CString;

use crate::fmi2::logger::c_string;
pub use crate::fmi2::logger::{
    LOG_CALLS, LOG_EVENTS, LOG_STATUS_ERROR, LOG_STATUS_FATAL, LOG_STATUS_WARNING,
};
use crate::fmi3::abi::*;

/// The importer's logger plus the debug-logging settings of one instance.
#[derive(Clone)]
pub struct Logger {
    /// NULL is allowed by FMI 3.0: the instance then logs nothing.
    callback: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    logging_on: bool,
    /// Enabled categories; empty with `logging_on` means all.
    enabled: Vec<String>,
    /// `enabled(LOG_CALLS)`, cached: it is asked on every call.
    log_calls: bool,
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
            logging_on,
            enabled: Vec::new(),
            log_calls: logging_on,
            prefix: format!("{instance_name}: "),
        }
    }

    #[inline]
    pub fn log_calls(&self) -> bool {
        self.log_calls
    }

    /// `fmi3SetDebugLogging`: on or off for the given categories (all if none), as in FMI 2.0.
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

    pub fn enabled(&self, category: &str) -> bool {
        self.logging_on && (self.enabled.is_empty() || self.enabled.iter().any(|c| c == category))
    }

    /// Emit a message. Warnings, errors and fatal messages always reach the importer; other
    /// categories only when debug logging enables them.
    pub fn log(&self, status: fmi3Status, category: &str, message: &str) {
        let always = matches!(status, fmi3Warning | fmi3Discard | fmi3Error | fmi3Fatal);
        if !always && !self.enabled(category) {
            return;
        }
        let Some(cb) = self.callback else { return };
        let cat: CString = c_string(category);
        let msg = c_string(&format!("{}{message}", self.prefix));
        // SAFETY: `cb` is the importer's callback given at instantiation; both strings are valid
        // NUL-terminated C strings that outlive the call.
        unsafe { cb(self.env, status, cat.as_ptr(), msg.as_ptr()) };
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
