//! FMU log messages → the `log` crate, and the callback struct handed to `fmi2Instantiate`.
//!
//! The variadic `fmi2CallbackLogger` is `fmi_import_logger` in `csrc/logger.c`; it formats the
//! message and calls [`sink`] with the component environment, which points at the instance's
//! [`LogEnv`]. Unlike the `fmi` crate's logger shim, NULL strings and any status code are fine.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use fmi::fmi2::binding as b;

use crate::error::code;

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
    /// The latest message at fmi2Warning or worse since [`LogEnv::clear`]: the explanation
    /// attached to an [`crate::FmuError`].
    last_problem: Mutex<Option<String>>,
    /// Whether `last_problem` holds something: lets `clear` skip the lock on every call.
    has_problem: AtomicBool,
}

impl LogEnv {
    pub fn new(instance: &str) -> Box<LogEnv> {
        Box::new(LogEnv {
            sink,
            instance: instance.to_owned(),
            last_problem: Mutex::new(None),
            has_problem: AtomicBool::new(false),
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

    /// Forgets the previous problem; called before each FMI call.
    pub fn clear(&self) {
        // a plain load first: the flag is almost always clear, and a swap is a locked instruction
        if self.has_problem.load(Ordering::Acquire)
            && self.has_problem.swap(false, Ordering::AcqRel)
            && let Ok(mut last) = self.last_problem.lock()
        {
            *last = None;
        }
    }

    /// The latest problem logged since [`LogEnv::clear`].
    pub fn take_problem(&self) -> Option<String> {
        self.last_problem
            .lock()
            .ok()
            .and_then(|mut last| last.take())
    }

    fn record(&self, status: i32, category: &str, message: &str) {
        let level = match status {
            code::OK | code::PENDING => log::Level::Info,
            code::ERROR | code::FATAL => log::Level::Error,
            _ => log::Level::Warn,
        };
        log::log!(target: "fmu", level, "[{}] [{}] {}", self.instance, category, message);
        if status != code::OK
            && let Ok(mut last) = self.last_problem.lock()
        {
            *last = Some(message.to_owned());
            self.has_problem.store(true, Ordering::Release);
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
        let env = LogEnv::new("plant");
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
        assert_eq!(env.take_problem(), None, "taken once");
    }

    #[test]
    fn survives_null_strings_and_invalid_status() {
        let env = LogEnv::new("x");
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
            logger(
                cb.componentEnvironment,
                std::ptr::null(),
                0,
                std::ptr::null(),
                long.as_ptr(),
            );
            assert_eq!(env.take_problem(), None, "an OK message is no problem");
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
