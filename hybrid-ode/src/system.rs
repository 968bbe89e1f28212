//! The interface between a hybrid model and the integrators.

/// A hybrid ODE: continuous dynamics `dx/dt = f(t, x)` in the current mode, event indicators
/// whose sign changes mark state events, and an event handler that switches modes.
///
/// Indicators must be continuous in `x` while the mode is fixed; the integrators locate the
/// time at which one of them changes sign and then call [`HybridSystem::handle_event`].
pub trait HybridSystem {
    /// Error reported by the model; the integrators wrap it with the time of the failing call.
    type Error;

    /// Number of continuous states.
    fn n_states(&self) -> usize;

    /// Number of event indicators (may be zero).
    fn n_indicators(&self) -> usize;

    /// Writes the derivatives at `(t, x)` into `dx` (same length as `x`).
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error>;

    /// Writes the event indicators at `(t, x)` into `z` (length [`Self::n_indicators`]).
    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Self::Error>;

    /// Called at a located state event or a due time event. May re-initialise `x` and must
    /// leave the system in its post-event mode.
    fn handle_event(&mut self, t: f64, x: &mut [f64]) -> Result<EventOutcome, Self::Error>;
}

/// What an event changed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventOutcome {
    /// The handler re-initialised some continuous state.
    pub states_changed: bool,
    /// The next pending time event; replaces the integrator's pending time event (return the
    /// same value again if an earlier state event left it pending, `None` for none).
    pub next_time_event: Option<f64>,
    /// Stop the integration at this time.
    pub terminate: bool,
}

/// How an `integrate` call ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Time reached: the requested end time, or the event time if the system asked to stop.
    pub t: f64,
    /// The system requested termination.
    pub terminated: bool,
}

/// Work counters, cumulative over `integrate` calls until reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Accepted steps (including steps shortened to an event, a time event or the end time).
    pub accepted_steps: u64,
    /// Rejected steps (adaptive solver only).
    pub rejected_steps: u64,
    /// Located state events.
    pub state_events: u64,
    /// Handled time events.
    pub time_events: u64,
    /// Calls of [`HybridSystem::derivatives`].
    pub rhs_evaluations: u64,
    /// Calls of [`HybridSystem::indicators`].
    pub indicator_evaluations: u64,
}
