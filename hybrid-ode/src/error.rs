//! Integration errors.

use std::fmt;

/// Why an integration stopped before its end time.
#[derive(Debug, Clone, PartialEq)]
pub enum SolverError<E> {
    /// The model reported an error at time `t`.
    System { t: f64, source: E },
    /// A vector has the wrong length.
    DimensionMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A solver setting or an argument is unusable; the message names it.
    InvalidArgument(String),
    /// Events kept firing at the same time (a mode cycle in the model).
    TooManyEvents { t: f64, count: usize },
    /// The adaptive step size fell below `h_min`.
    StepSizeTooSmall { t: f64, h: f64 },
    /// A state became NaN or infinite.
    NonFinite { t: f64, index: usize },
}

impl<E: fmt::Display> fmt::Display for SolverError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::System { t, source } => write!(f, "model error at t = {t}: {source}"),
            Self::DimensionMismatch {
                what,
                expected,
                got,
            } => {
                write!(f, "{what} has length {got}, expected {expected}")
            }
            Self::InvalidArgument(msg) => write!(f, "invalid argument: {msg}"),
            Self::TooManyEvents { t, count } => {
                write!(
                    f,
                    "{count} events at t = {t} without time advancing (mode cycle)"
                )
            }
            Self::StepSizeTooSmall { t, h } => {
                write!(f, "step size {h} below h_min at t = {t}")
            }
            Self::NonFinite { t, index } => write!(f, "state x[{index}] is not finite at t = {t}"),
        }
    }
}

impl<E: fmt::Debug + fmt::Display> std::error::Error for SolverError<E> {}

/// Wraps a model error with the time of the failing call.
pub(crate) fn at<E>(t: f64) -> impl FnOnce(E) -> SolverError<E> {
    move |source| SolverError::System { t, source }
}
