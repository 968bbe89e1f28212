//! Which debug-logging categories an instance emits: the one policy of both FMI bindings.
//!
//! - `loggingOn = true` at instantiation turns on every category **but** [`LOG_CALLS`]: a
//!   message per FMI call costs the importer more than the call itself (libcosim instantiates
//!   every FMU with `loggingOn = true`, and formatting and passing on those messages once took
//!   two thirds of a co-simulation step), so an importer asks for that trace by name.
//! - `SetDebugLogging(on, n > 0, categories)` sets each named category to `on` and leaves the
//!   others as they are (FMI 2.0 §2.1.5 and FMI 3.0 on `fmi3SetDebugLogging`: "debug logging is
//!   enabled for the log categories specified in categories, otherwise it is disabled").
//! - `SetDebugLogging(on, 0, NULL)` sets every category to `on`, [`LOG_CALLS`] included (the
//!   same texts: "if nCategories = 0, loggingOn applies to all log categories").
//! - Errors and fatal errors reach the importer's logger whatever the settings, and in FMI 2.0
//!   warnings too (each binding's `log` says which statuses, after its standard): they explain
//!   a status the importer sees, which debug logging does not govern.
//!
//! A disabled category costs one test of a bit: its messages are never formatted.

/// Mode changes and other events of the model.
pub const LOG_EVENTS: &str = "logEvents";
/// One message per FMI call, naming the function (this project's category, not the standard's).
pub const LOG_CALLS: &str = "logCalls";
/// [`LOG_CALLS`] as the C string the per-call messages pass (built once, not per message).
pub const LOG_CALLS_C: &std::ffi::CStr = c"logCalls";
/// The reason behind a warning status.
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
/// The reason behind an error (or discard) status: the function, and the variable if any.
pub const LOG_STATUS_ERROR: &str = "logStatusError";
/// The reason behind a fatal status, such as a panic caught at the boundary.
pub const LOG_STATUS_FATAL: &str = "logStatusFatal";

/// The categories the layer logs in, in the order of their bits.
const LAYER: [&str; 5] = [
    LOG_EVENTS,
    LOG_CALLS,
    LOG_STATUS_WARNING,
    LOG_STATUS_ERROR,
    LOG_STATUS_FATAL,
];
const ALL: u8 = (1 << LAYER.len()) - 1;
const CALLS: u8 = 1 << 1;

fn bit(category: &str) -> u8 {
    LAYER
        .iter()
        .position(|c| *c == category)
        .map_or(0, |i| 1 << i)
}

/// The debug categories that are on, one bit per category the layer logs in. A category the
/// model description declares but the layer never logs in has no bit: setting it is accepted
/// and changes nothing, since no message of it exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DebugCategories(u8);

impl DebugCategories {
    /// The settings after `fmi2Instantiate`/`fmi3Instantiate*` with this `loggingOn`.
    pub fn at_instantiation(logging_on: bool) -> Self {
        DebugCategories(if logging_on { ALL & !CALLS } else { 0 })
    }

    /// `SetDebugLogging(on, categories)`; an empty list means every category.
    pub fn set<S: AsRef<str>>(&mut self, on: bool, categories: &[S]) {
        let mask = if categories.is_empty() {
            ALL
        } else {
            categories.iter().fold(0, |m, c| m | bit(c.as_ref()))
        };
        if on {
            self.0 |= mask;
        } else {
            self.0 &= !mask;
        }
    }

    /// Whether [`LOG_CALLS`] is on: asked on every call, so one AND.
    #[inline]
    pub fn calls(self) -> bool {
        self.0 & CALLS != 0
    }

    /// Whether a debug message of `category` is to be emitted.
    #[inline]
    pub fn enabled(self, category: &str) -> bool {
        self.0 & bit(category) != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on(d: DebugCategories) -> Vec<&'static str> {
        LAYER.into_iter().filter(|c| d.enabled(c)).collect()
    }

    #[test]
    fn the_c_name_of_the_call_trace_is_its_name() {
        assert_eq!(LOG_CALLS_C.to_str(), Ok(LOG_CALLS));
    }

    #[test]
    fn logging_on_at_instantiation_leaves_the_call_trace_off() {
        let d = DebugCategories::at_instantiation(true);
        assert!(!d.calls());
        assert_eq!(
            on(d),
            [
                LOG_EVENTS,
                LOG_STATUS_WARNING,
                LOG_STATUS_ERROR,
                LOG_STATUS_FATAL
            ]
        );
        assert!(on(DebugCategories::at_instantiation(false)).is_empty());
    }

    #[test]
    fn named_categories_change_alone_and_none_named_means_all() {
        let mut d = DebugCategories::at_instantiation(true);
        d.set(true, &[LOG_CALLS]);
        assert!(d.calls() && d.enabled(LOG_EVENTS));
        d.set(false, &[LOG_EVENTS]);
        assert!(d.calls() && !d.enabled(LOG_EVENTS) && d.enabled(LOG_STATUS_ERROR));
        d.set(false, &[] as &[&str]);
        assert!(on(d).is_empty());
        d.set(true, &[] as &[&str]);
        assert_eq!(on(d), LAYER);
        // a declared category the layer does not log in changes nothing
        let before = d;
        d.set(false, &["logSomethingElse"]);
        assert_eq!(d, before);
        assert!(!DebugCategories::at_instantiation(true).enabled("logSomethingElse"));
    }
}
