//! The FMI call log (`--fmi-logging`): each call of an instance as one line in the style of
//! FMPy's `fmi_call_logger`, `fmi2DoStep(c=0x…, currentCommunicationPoint=0.0,
//! communicationStepSize=0.001, noSetFMUStatePriorToCurrentPoint=1) -> OK`, with the argument
//! names of the standard's header and numbers as Python prints them, so a log of this master
//! and one of FMPy compare line by line. Each line starts with the instance name in brackets,
//! since one log holds every unit of a run.
//!
//! Formatting happens only when a log is attached: the instance holds an `Option` and the
//! [`trace!`] macro tests it before building anything.

use std::ffi::c_void;
use std::fmt::{self, Display, Write as _};

use crate::unit::CallLog;

/// The log of one instance.
pub(crate) struct Calls {
    pub log: CallLog,
    pub instance: String,
}

impl Calls {
    /// Writes `name(c=<component>, args) -> status`; `status` `None` for a call that returns
    /// nothing (fmi2FreeInstance).
    #[cold]
    pub fn call(
        &self,
        component: *mut c_void,
        name: &str,
        status: Option<i32>,
        args: fmt::Arguments<'_>,
    ) {
        let mut line = format!("[{}] {name}(c={:#x}", self.instance, component as usize);
        let args = args.to_string();
        if !args.is_empty() {
            line.push_str(", ");
            line.push_str(&args);
        }
        line.push(')');
        if let Some(s) = status {
            let _ = write!(line, " -> {}", status_text(s));
        }
        self.log.line(&line);
    }

    /// Writes a line of its own (fmi2Instantiate, whose component is its result).
    #[cold]
    pub fn text(&self, text: fmt::Arguments<'_>) {
        self.log.line(&format!("[{}] {text}", self.instance));
    }
}

/// An fmi2Status as FMPy names it (`OK`, `WARNING`, …; an unknown code as its number).
pub(crate) fn status_text(code: i32) -> String {
    match code {
        0 => "OK".into(),
        1 => "WARNING".into(),
        2 => "DISCARD".into(),
        3 => "ERROR".into(),
        4 => "FATAL".into(),
        5 => "PENDING".into(),
        other => other.to_string(),
    }
}

/// Logs one call of `$self` (a `RawInstance`) when it has a call log; nothing is evaluated
/// otherwise. `$status` is the raw `fmi2Status`.
macro_rules! trace {
    ($self:ident, $call:expr, $status:expr) => {
        if let Some(calls) = &$self.calls {
            calls.call($self.component, $call, Some($status as i32), format_args!(""));
        }
    };
    ($self:ident, $call:expr, $status:expr, $($fmt:tt)+) => {
        if let Some(calls) = &$self.calls {
            calls.call($self.component, $call, Some($status as i32), format_args!($($fmt)+));
        }
    };
}
pub(crate) use trace;

/// A number as Python's `repr` prints it (`0.0`, `0.001`, `1e-06`, `-0.7853981633974483`),
/// which is what FMPy's log shows.
pub(crate) struct Py(pub f64);

impl Display for Py {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_nan() {
            return f.write_str("nan");
        }
        if x.is_infinite() {
            return f.write_str(if x > 0.0 { "inf" } else { "-inf" });
        }
        // Rust's `{:e}` is the shortest round-trip digits, as Python's repr.
        let sci = format!("{x:e}");
        let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
        let exp: i32 = exp.parse().unwrap_or(0);
        if x == 0.0 || (-4..16).contains(&exp) {
            let plain = format!("{x}");
            if plain.contains('.') {
                f.write_str(&plain)
            } else {
                write!(f, "{plain}.0")
            }
        } else {
            let sign = if exp < 0 { '-' } else { '+' };
            write!(f, "{mantissa}e{sign}{:02}", exp.abs())
        }
    }
}

/// A list as Python prints one: `[1, 2]`, numbers by `Py`.
pub(crate) struct List<'a, T>(pub &'a [T]);

impl Display for List<'_, f64> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_char('[')?;
        for (i, v) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{}", Py(*v))?;
        }
        f.write_char(']')
    }
}

macro_rules! plain_list {
    ($($t:ty),+) => {$(
        impl Display for List<'_, $t> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_char('[')?;
                for (i, v) in self.0.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{v}")?;
                }
                f.write_char(']')
            }
        }
    )+};
}
plain_list!(u32, i32);

/// Strings as a list of quoted texts: `["a", "b"]`.
pub(crate) struct Texts<'a, S>(pub &'a [S]);

impl<S: AsRef<str>> Display for Texts<'_, S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_char('[')?;
        for (i, v) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{:?}", v.as_ref())?;
        }
        f.write_char(']')
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_python_prints_them() {
        // Python 3: repr of each value.
        for (x, py) in [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (0.001, "0.001"),
            (1e-6, "1e-06"),
            (1e-4, "0.0001"),
            (-std::f64::consts::FRAC_PI_4, "-0.7853981633974483"),
            (60.0, "60.0"),
            (1e16, "1e+16"),
            (1.5e20, "1.5e+20"),
            (123456789012345.6, "123456789012345.6"),
            (2.2e-308, "2.2e-308"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(Py(x).to_string(), py, "{x:e}");
        }
        assert_eq!(List(&[0.5, 1e-7][..]).to_string(), "[0.5, 1e-07]");
        assert_eq!(List(&[4u32, 5][..]).to_string(), "[4, 5]");
        assert_eq!(Texts(&["a", "b\"c"][..]).to_string(), r#"["a", "b\"c"]"#);
    }

    #[test]
    fn a_call_is_one_line_with_its_instance_arguments_and_status() {
        #[derive(Clone, Default)]
        struct Buf(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);
        impl std::io::Write for Buf {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                self.0.lock().unwrap().extend_from_slice(b);
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let buf = Buf::default();
        let calls = Calls {
            log: CallLog::new(buf.clone()),
            instance: "plant".into(),
        };
        let c = 0x1234 as *mut c_void;
        calls.call(
            c,
            "fmi2DoStep",
            Some(0),
            format_args!(
                "currentCommunicationPoint={}, communicationStepSize={}, \
                 noSetFMUStatePriorToCurrentPoint=1",
                Py(0.0),
                Py(0.001)
            ),
        );
        calls.call(c, "fmi2Terminate", Some(3), format_args!(""));
        calls.call(c, "fmi2FreeInstance", None, format_args!(""));
        let text = String::from_utf8(buf.0.lock().unwrap().clone()).unwrap();
        assert_eq!(
            text,
            "[plant] fmi2DoStep(c=0x1234, currentCommunicationPoint=0.0, \
             communicationStepSize=0.001, noSetFMUStatePriorToCurrentPoint=1) -> OK\n\
             [plant] fmi2Terminate(c=0x1234) -> ERROR\n\
             [plant] fmi2FreeInstance(c=0x1234)\n"
        );
    }
}
