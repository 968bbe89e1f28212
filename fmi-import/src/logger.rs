//! FMU log messages → the `log` crate, and the callback struct handed to `fmi2Instantiate`.
//!
//! The variadic `fmi2CallbackLogger` is `fmi_import_logger` in `csrc/logger.c`; it formats the
//! message and calls [`sink`] with the component environment, which points at the instance's
//! [`LogEnv`]. Unlike the `fmi` crate's logger shim, NULL strings and any status code are fine.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use fmi::fmi2::binding as b;

use crate::calls::status_text;
use crate::error::code;
use crate::unit::CallLog;

unsafe extern "C" {
    /// Defined in `csrc/logger.c`.
    fn fmi_import_logger(
        env: b::fmi2ComponentEnvironment,
        instance: b::fmi2String,
        status: b::fmi2Status,
        category: b::fmi2String,
        message: b::fmi2String,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(ptr: *mut c_void);
}

type Sink = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

/// Per-instance logging state; its address is the FMU's component environment.
///
/// `#[repr(C)]` with `sink` first: `logger.c` reads that field through the environment pointer.
#[repr(C)]
pub(crate) struct LogEnv {
    sink: Sink,
    instance: String,
    log: Mutex<Messages>,
    /// Whether `log.this_call` holds something: lets `clear` skip the lock on every call.
    has_messages: AtomicBool,
    /// `--debug-logging`: every message printed to standard error (instead of the `log`
    /// crate, which would print warnings twice).
    echo: bool,
    /// `--fmi-logging`: every message also written into the call log, where it falls
    /// between the calls that caused it.
    calls: Option<CallLog>,
}

/// What the FMU logged, kept to explain a failed call.
#[derive(Default)]
struct Messages {
    /// `(status, text)` of the messages since [`LogEnv::clear`] (the current call), at most
    /// [`KEPT_MESSAGES`].
    this_call: Vec<(i32, String)>,
    /// The latest message at fmi2Warning or worse, from any earlier call.
    earlier_problem: Option<String>,
}

/// Messages of one call kept for its error message.
const KEPT_MESSAGES: usize = 8;

impl LogEnv {
    /// The logger of `instance`; `echo` prints every message on standard error, `calls`
    /// writes them into the call log too.
    pub fn new(instance: &str, echo: bool, calls: Option<CallLog>) -> Box<LogEnv> {
        Box::new(LogEnv {
            sink,
            instance: instance.to_owned(),
            log: Mutex::new(Messages::default()),
            has_messages: AtomicBool::new(false),
            echo,
            calls,
        })
    }

    /// The callbacks for `fmi2Instantiate`. The returned struct points at `self`, so `self`
    /// must outlive the instance (both are owned by it, the environment boxed).
    pub fn callbacks(&self) -> b::fmi2CallbackFunctions {
        b::fmi2CallbackFunctions {
            logger: Some(fmi_import_logger),
            allocateMemory: Some(calloc),
            freeMemory: Some(free),
            stepFinished: None,
            componentEnvironment: self as *const LogEnv as *mut c_void,
        }
    }

    /// Starts a new call: its messages are collected afresh.
    #[inline]
    pub fn clear(&self) {
        // a plain load first: the flag is almost always clear, and a swap is a locked instruction
        if self.has_messages.load(Ordering::Acquire)
            && self.has_messages.swap(false, Ordering::AcqRel)
            && let Ok(mut log) = self.log.lock()
        {
            log.this_call.clear();
        }
    }

    /// Why the current call failed, in the FMU's words: the problems (fmi2Warning or worse)
    /// it logged during the call; else whatever it logged during the call, at any status (some
    /// FMUs log the reason as an info message); else its latest problem of an earlier call,
    /// said as such. `None` when the FMU never logged anything that could explain it.
    pub fn take_problem(&self) -> Option<String> {
        let mut log = self.log.lock().ok()?;
        let messages = std::mem::take(&mut log.this_call);
        let problems: Vec<&str> = messages
            .iter()
            .filter(|(status, _)| *status != code::OK)
            .map(|(_, m)| m.as_str())
            .collect();
        let chosen: Vec<&str> = if problems.is_empty() {
            messages.iter().map(|(_, m)| m.as_str()).collect()
        } else {
            problems
        };
        if !chosen.is_empty() {
            return Some(chosen.join("; "));
        }
        log.earlier_problem
            .take()
            .map(|m| format!("no message in this call; the FMU's last problem before it: {m}"))
    }

    pub(crate) fn record(&self, status: i32, category: &str, message: &str) {
        let level = match status {
            code::OK | code::PENDING => log::Level::Info,
            code::ERROR | code::FATAL => log::Level::Error,
            _ => log::Level::Warn,
        };
        if self.echo || self.calls.is_some() {
            let line = format!(
                "[{}] [{}] [{category}] {message}",
                self.instance,
                status_text(status)
            );
            if let Some(calls) = &self.calls {
                calls.line(&line);
            }
            if self.echo {
                eprintln!("{line}");
            }
        }
        if !self.echo {
            log::log!(target: "fmu", level, "[{}] [{}] {}", self.instance, category, message);
        }
        if let Ok(mut log) = self.log.lock() {
            if log.this_call.len() == KEPT_MESSAGES {
                log.this_call.remove(0);
            }
            log.this_call.push((status, message.to_owned()));
            if status != code::OK {
                log.earlier_problem = Some(message.to_owned());
            }
            self.has_messages.store(true, Ordering::Release);
        }
    }
}

/// Copies a C string the FMU passed; NULL becomes "".
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the duration of the call.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-NULL and NUL-terminated per this function's contract.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Receives each formatted message from `logger.c`.
unsafe extern "C" fn sink(
    env: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // A panic must not unwind into C; a lost log line is the lesser evil.
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `logger.c` only calls the sink with a non-NULL environment, which is the
        // `LogEnv` given to `fmi2Instantiate`; the instance keeps it alive until after
        // `fmi2FreeInstance`, and `LogEnv` is only accessed through `&` (its mutable part is
        // behind a Mutex), so concurrent callbacks are fine.
        let env = unsafe { &*(env as *const LogEnv) };
        // SAFETY: the FMU passes NULL or NUL-terminated strings valid during the callback.
        let (category, message) = unsafe { (text(category), text(message)) };
        env.record(status, &category, &message);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    #[test]
    fn formats_printf_arguments_and_records_problems() {
        let env = LogEnv::new("plant", false, None);
        let cb = env.callbacks();
        let logger = cb.logger.unwrap();
        let fmt = CString::new("value %d of '%s' is %.2f").unwrap();
        let arg = CString::new("u1").unwrap();
        let cat = CString::new("logStatusError").unwrap();
        // SAFETY: valid environment and strings; the format matches the arguments.
        unsafe {
            logger(
                cb.componentEnvironment,
                std::ptr::null(),
                3,
                cat.as_ptr(),
                fmt.as_ptr(),
                7,
                arg.as_ptr(),
                1.5f64,
            )
        };
        assert_eq!(
            env.take_problem().as_deref(),
            Some("value 7 of 'u1' is 1.50")
        );
        assert!(
            env.take_problem()
                .is_some_and(|m| m.starts_with("no message in this call")),
            "taken once for its own call"
        );
    }

    #[test]
    fn a_failed_call_is_explained_by_what_the_fmu_logged() {
        let env = LogEnv::new("x", false, None);
        let cb = env.callbacks();
        let logger = cb.logger.unwrap();
        let say = |status: u32, text: &str| {
            let text = CString::new(text).unwrap();
            // SAFETY: valid environment; the message has no conversion specifications.
            unsafe {
                logger(
                    cb.componentEnvironment,
                    std::ptr::null(),
                    status,
                    std::ptr::null(),
                    text.as_ptr(),
                )
            }
        };
        // The reason logged as an info message (status fmi2OK) still explains the failure.
        env.clear();
        say(0, "k = 7 is out of range");
        assert_eq!(env.take_problem().as_deref(), Some("k = 7 is out of range"));
        // Problems win over info messages of the same call; all of them are kept, in order.
        env.clear();
        say(0, "stepping");
        say(1, "step size reduced");
        say(3, "solver failed");
        assert_eq!(
            env.take_problem().as_deref(),
            Some("step size reduced; solver failed")
        );
        // A call that logged nothing points at the latest earlier problem, saying so.
        env.clear();
        assert_eq!(
            env.take_problem().as_deref(),
            Some("no message in this call; the FMU's last problem before it: solver failed")
        );
        env.clear();
        assert_eq!(env.take_problem(), None, "told once");
        // A flood of messages keeps the latest few.
        env.clear();
        for i in 0..100 {
            say(3, &format!("e{i}"));
        }
        let text = env.take_problem().unwrap();
        assert!(text.starts_with("e92;") && text.ends_with("e99"), "{text}");
    }

    #[test]
    fn survives_null_strings_and_invalid_status() {
        let env = LogEnv::new("x", false, None);
        let cb = env.callbacks();
        let logger = cb.logger.unwrap();
        let long = CString::new("y".repeat(2000)).unwrap();
        // SAFETY: NULL category/instance/message are exactly what is being tested; the sink
        // must treat them as empty.
        unsafe {
            logger(
                cb.componentEnvironment,
                std::ptr::null(),
                99,
                std::ptr::null(),
                std::ptr::null(),
            );
            assert_eq!(env.take_problem().as_deref(), Some(""));
            env.clear();
            logger(
                cb.componentEnvironment,
                std::ptr::null(),
                1,
                std::ptr::null(),
                long.as_ptr(),
            );
        }
        assert_eq!(
            env.take_problem().map(|s| s.len()),
            Some(2000),
            "long messages are not truncated"
        );
        // SAFETY: a NULL environment must be ignored by the C shim.
        unsafe {
            logger(
                std::ptr::null_mut(),
                std::ptr::null(),
                0,
                std::ptr::null(),
                long.as_ptr(),
            )
        };
    }
}
