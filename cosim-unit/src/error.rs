//! [`FmuError`] for calls into a running unit, and [`Status`], the non-OK status codes
//! (FMI 2.0's; FMI 3.0 has the same numbers without `Pending`).

use std::fmt;

/// A non-OK status returned by an FMI 2.0 function.
///
/// `fmi2OK` is not a variant: a call that returned it succeeded. Codes outside the standard's
/// range are kept as [`Status::Invalid`] instead of being trusted or panicking.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    Invalid(i32),
}

/// `fmi2Status` values of the standard header (`fmi2FunctionTypes.h`).
pub mod code {
    pub const OK: i32 = 0;
    pub const WARNING: i32 = 1;
    pub const DISCARD: i32 = 2;
    pub const ERROR: i32 = 3;
    pub const FATAL: i32 = 4;
    pub const PENDING: i32 = 5;
}

impl Status {
    /// Classifies a raw `fmi2Status`: `None` for `fmi2OK`, otherwise the status.
    pub fn from_raw(raw: i32) -> Option<Status> {
        match raw {
            code::OK => None,
            code::WARNING => Some(Status::Warning),
            code::DISCARD => Some(Status::Discard),
            code::ERROR => Some(Status::Error),
            code::FATAL => Some(Status::Fatal),
            code::PENDING => Some(Status::Pending),
            other => Some(Status::Invalid(other)),
        }
    }

    /// The status as the standard of `call` spells it: `fmi3Error` for an `fmi3…` call (FMI 3.0
    /// has the same codes under its own names), `fmi2Error` otherwise, so that a message never
    /// names a status the function it quotes cannot return.
    pub fn spelled_for(self, call: &str) -> String {
        if !call.starts_with("fmi3") {
            return self.to_string();
        }
        match self {
            Status::Warning => "fmi3Warning".into(),
            Status::Discard => "fmi3Discard".into(),
            Status::Error => "fmi3Error".into(),
            Status::Fatal => "fmi3Fatal".into(),
            // FMI 3.0 has no pending status: its code 5 is an invalid one.
            Status::Pending => "the invalid status code 5".into(),
            Status::Invalid(code) => format!("the invalid status code {code}"),
        }
    }

    /// Whether the call failed. Only `fmi2Warning` lets the computation continue; `fmi2Pending`
    /// is a failure too, because this importer never requests asynchronous steps.
    pub fn is_failure(self) -> bool {
        !matches!(self, Status::Warning)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Warning => f.write_str("fmi2Warning"),
            Status::Discard => f.write_str("fmi2Discard"),
            Status::Error => f.write_str("fmi2Error"),
            Status::Fatal => f.write_str("fmi2Fatal"),
            Status::Pending => f.write_str("fmi2Pending"),
            Status::Invalid(code) => write!(f, "the invalid status code {code}"),
        }
    }
}

/// A failed call into an FMU instance. Names the instance, the FMI call and the simulation time.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuError {
    pub instance: String,
    pub call: &'static str,
    pub time: Option<f64>,
    pub status: Status,
    /// The last message the FMU logged during the call, or the reason the importer gives.
    pub message: String,
}

impl FmuError {
    /// Whether the failure is a call into the FMU (an `fmi2…` or `fmi3…` function), rather
    /// than the master's own part of a unit (its ME solver, a hardware adapter).
    pub fn is_fmi_call(&self) -> bool {
        self.call.starts_with("fmi2") || self.call.starts_with("fmi3")
    }
}

impl fmt::Display for FmuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = self
            .time
            .map(|t| format!(" at t = {t} s"))
            .unwrap_or_default();
        if self.is_fmi_call() {
            write!(
                f,
                "instance '{}': {}{at} returned {}: {}",
                self.instance,
                self.call,
                self.status.spelled_for(self.call),
                self.message
            )
        } else {
            // No FMI status to report: `call` names the part of the unit that stopped.
            write!(
                f,
                "instance '{}'{at}: {}: {}",
                self.instance, self.call, self.message
            )
        }
    }
}

impl std::error::Error for FmuError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_status_codes_map_per_the_standard_header() {
        // Values from fmi2FunctionTypes.h: fmi2OK = 0 ... fmi2Pending = 5.
        assert_eq!(Status::from_raw(0), None);
        assert_eq!(Status::from_raw(1), Some(Status::Warning));
        assert_eq!(Status::from_raw(2), Some(Status::Discard));
        assert_eq!(Status::from_raw(3), Some(Status::Error));
        assert_eq!(Status::from_raw(4), Some(Status::Fatal));
        assert_eq!(Status::from_raw(5), Some(Status::Pending));
        assert_eq!(Status::from_raw(6), Some(Status::Invalid(6)));
        assert_eq!(Status::from_raw(-1), Some(Status::Invalid(-1)));
        assert_eq!(Status::from_raw(i32::MAX), Some(Status::Invalid(i32::MAX)));
    }

    #[test]
    fn only_warning_is_not_a_failure() {
        assert!(!Status::Warning.is_failure());
        for s in [
            Status::Discard,
            Status::Error,
            Status::Fatal,
            Status::Pending,
            Status::Invalid(9),
        ] {
            assert!(s.is_failure(), "{s:?}");
        }
    }

    #[test]
    fn fmu_error_display_follows_the_agreed_format() {
        let e = FmuError {
            instance: "plant".into(),
            call: "fmi2DoStep",
            time: Some(12.345),
            status: Status::Error,
            message: "solver diverged".into(),
        };
        assert_eq!(
            e.to_string(),
            "instance 'plant': fmi2DoStep at t = 12.345 s returned fmi2Error: solver diverged"
        );
        let e = FmuError {
            time: None,
            status: Status::Invalid(42),
            call: "fmi2Terminate",
            ..e
        };
        assert_eq!(
            e.to_string(),
            "instance 'plant': fmi2Terminate returned the invalid status code 42: solver diverged"
        );
        // An FMI 3.0 call: its status in FMI 3.0's names.
        let e3 = FmuError {
            call: "fmi3DoStep",
            time: Some(0.5),
            status: Status::Error,
            ..e.clone()
        };
        assert_eq!(
            e3.to_string(),
            "instance 'plant': fmi3DoStep at t = 0.5 s returned fmi3Error: solver diverged"
        );
        for (s, name) in [
            (Status::Warning, "fmi3Warning"),
            (Status::Discard, "fmi3Discard"),
            (Status::Fatal, "fmi3Fatal"),
            (Status::Pending, "the invalid status code 5"),
        ] {
            assert_eq!(s.spelled_for("fmi3Terminate"), name);
            assert!(s.spelled_for("fmi2Terminate").starts_with("fmi2"), "{s:?}");
        }
        // Not an FMI call: no status to claim.
        let e = FmuError {
            time: Some(2.0),
            call: "MF624 card",
            message: "safety stop: psi outside its envelope".into(),
            ..e
        };
        assert!(!e.is_fmi_call());
        assert_eq!(
            e.to_string(),
            "instance 'plant' at t = 2 s: MF624 card: safety stop: psi outside its envelope"
        );
    }
}
