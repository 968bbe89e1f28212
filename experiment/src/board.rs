//! What a running loop shows the people watching it (the terminal's progress line, the live
//! page's state): plain atomics the loop stores into and never waits on.

use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};

/// The run's state as the page shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum RunState {
    /// Before the first step (the units loading and initializing).
    Starting = 0,
    /// The loop is stepping.
    Running = 1,
    /// A stop was asked for (STOP, Ctrl-C); the loop is bringing the card to 0 V.
    Stopping = 2,
    /// The loop has ended.
    Finished = 3,
}

impl RunState {
    /// The state's name as the page shows it.
    pub fn label(self) -> &'static str {
        match self {
            RunState::Starting => "starting",
            RunState::Running => "running",
            RunState::Stopping => "stopping",
            RunState::Finished => "finished",
        }
    }
}

/// Most axes a board follows.
pub const MAX_AXES: usize = 4;

/// Latest figures of a run, each a relaxed atomic: a reader may see one of them a period
/// older than another, never a torn value.
#[derive(Debug, Default)]
pub struct Board {
    time_bits: AtomicU64,
    errors: [AtomicU64; MAX_AXES],
    periods: AtomicU64,
    missed: AtomicU64,
    latency_ns: AtomicU64,
    latency_max_ns: AtomicU64,
    state: AtomicU8,
}

/// A consistent-enough copy of a [`Board`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// The latest row's time \[s\].
    pub time: f64,
    /// Each axis's error (output − reference) at that row, in the output's unit; 0 past the
    /// run's axes.
    pub errors: [f64; MAX_AXES],
    /// Paced periods so far.
    pub periods: u64,
    /// Deadlines missed so far.
    pub missed: u64,
    /// The last wake-up's latency \[ns\] (0: not paced by a wall clock).
    pub latency_ns: u64,
    /// The largest wake-up latency so far \[ns\].
    pub latency_max_ns: u64,
    /// Where the run is.
    pub state: RunState,
}

impl Board {
    /// A row's time and axis errors (output − reference, in the output's unit).
    pub fn row(&self, t: f64, errors: &[f64]) {
        self.time_bits.store(t.to_bits(), Ordering::Relaxed);
        for (slot, e) in self.errors.iter().zip(errors) {
            slot.store(e.to_bits(), Ordering::Relaxed);
        }
    }

    /// A paced period: deadlines missed so far and the last wake-up's latency (0: not paced
    /// by a wall clock).
    pub fn period(&self, periods: u64, missed: u64, latency_ns: u64) {
        self.periods.store(periods, Ordering::Relaxed);
        self.missed.store(missed, Ordering::Relaxed);
        self.latency_ns.store(latency_ns, Ordering::Relaxed);
        self.latency_max_ns.fetch_max(latency_ns, Ordering::Relaxed);
    }

    /// The run's state, for the page.
    pub fn set_state(&self, s: RunState) {
        self.state.store(s as u8, Ordering::Relaxed);
    }

    /// The latest figures, each as last stored.
    pub fn read(&self) -> Reading {
        let f = |a: &AtomicU64| f64::from_bits(a.load(Ordering::Relaxed));
        Reading {
            time: f(&self.time_bits),
            errors: std::array::from_fn(|k| f(&self.errors[k])),
            periods: self.periods.load(Ordering::Relaxed),
            missed: self.missed.load(Ordering::Relaxed),
            latency_ns: self.latency_ns.load(Ordering::Relaxed),
            latency_max_ns: self.latency_max_ns.load(Ordering::Relaxed),
            state: match self.state.load(Ordering::Relaxed) {
                1 => RunState::Running,
                2 => RunState::Stopping,
                3 => RunState::Finished,
                _ => RunState::Starting,
            },
        }
    }
}
