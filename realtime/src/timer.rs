//! A periodic timer with absolute deadlines: tick n is due at `start + n · period`, computed
//! from n (never by adding periods up), so the schedule cannot drift.

use std::fmt;
use std::io;
use std::time::Duration;

use crate::clock::{Clock, MonotonicClock};
use crate::stats::{TimingRecorder, TimingStats};

/// What to do when a cycle's compute finishes after the next deadline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OverrunPolicy {
    /// Count it and carry on (the next cycle starts late, on the same schedule).
    Count,
    /// Stop with [`TimerError::Overrun`] after this many consecutive missed deadlines.
    StopAfter(u32),
}

/// Why the timer could not deliver the next tick.
#[derive(Debug)]
pub enum TimerError {
    /// The period is zero or does not fit in 64-bit nanoseconds.
    InvalidPeriod(Duration),
    /// The overrun policy stopped the loop.
    Overrun { cycle: u64, consecutive: u32 },
    /// The clock failed to sleep.
    Clock(io::Error),
}

impl fmt::Display for TimerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TimerError::InvalidPeriod(p) => {
                write!(f, "timer period {p:?} must be > 0 and < 2^64 ns")
            }
            TimerError::Overrun { cycle, consecutive } => {
                write!(
                    f,
                    "cycle {cycle}: {consecutive} consecutive missed deadlines, stopping"
                )
            }
            TimerError::Clock(e) => write!(f, "clock_nanosleep failed: {e}"),
        }
    }
}

impl std::error::Error for TimerError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            TimerError::Clock(e) => Some(e),
            _ => None,
        }
    }
}

/// One wake-up of the timer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// 0 for the first tick.
    pub index: u64,
    pub deadline_ns: u64,
    pub wake_ns: u64,
}

impl Tick {
    /// Wake-up latency (0 if the clock woke early, which CLOCK_MONOTONIC does not).
    pub fn latency_ns(&self) -> u64 {
        self.wake_ns.saturating_sub(self.deadline_ns)
    }
}

/// A periodic loop timer. Usage: call [`PeriodicTimer::wait_next`] at the top of every cycle;
/// the time between two calls is the cycle's compute time. [`PeriodicTimer::finish`] closes
/// the last cycle and returns the statistics.
#[derive(Debug)]
pub struct PeriodicTimer<C: Clock = MonotonicClock> {
    clock: C,
    period_ns: u64,
    policy: OverrunPolicy,
    start_ns: Option<u64>,
    next: u64,
    /// Wake time of the cycle in progress, if any.
    open_since: Option<u64>,
    prev_wake: Option<u64>,
    consecutive: u32,
    rec: TimingRecorder,
}

impl PeriodicTimer<MonotonicClock> {
    /// A timer on CLOCK_MONOTONIC.
    pub fn new(period: Duration, policy: OverrunPolicy) -> Result<Self, TimerError> {
        Self::with_clock(MonotonicClock::new(), period, policy)
    }
}

impl<C: Clock> PeriodicTimer<C> {
    pub fn with_clock(
        clock: C,
        period: Duration,
        policy: OverrunPolicy,
    ) -> Result<Self, TimerError> {
        let period_ns = u64::try_from(period.as_nanos()).ok().filter(|&p| p > 0);
        let Some(period_ns) = period_ns else {
            return Err(TimerError::InvalidPeriod(period));
        };
        Ok(PeriodicTimer {
            clock,
            period_ns,
            policy,
            start_ns: None,
            next: 0,
            open_since: None,
            prev_wake: None,
            consecutive: 0,
            rec: TimingRecorder::default(),
        })
    }

    /// Pre-allocates the statistics for `cycles` cycles (no allocation inside the loop).
    pub fn reserve(&mut self, cycles: usize) {
        self.rec.reserve(cycles);
    }

    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Deadlines missed so far (cheap: for a live display, unlike [`PeriodicTimer::stats`]).
    pub fn missed(&self) -> u64 {
        self.rec.missed
    }

    /// Fixes the schedule's origin at the current time: tick 0 is due now. Called by the first
    /// `wait_next` if not called before.
    pub fn start(&mut self) {
        self.start_ns = Some(self.clock.now_ns());
        self.next = 0;
        self.open_since = None;
        self.prev_wake = None;
        self.consecutive = 0;
    }

    /// Deadline of tick `n`: `start + n · period` (saturating; `start` is 0 before `start`).
    pub fn deadline_ns(&self, n: u64) -> u64 {
        self.start_ns
            .unwrap_or(0)
            .saturating_add(n.saturating_mul(self.period_ns))
    }

    /// Closes the cycle in progress (compute time, missed-deadline check, overrun policy),
    /// sleeps until the next deadline and returns the tick.
    pub fn wait_next(&mut self) -> Result<Tick, TimerError> {
        if self.start_ns.is_none() {
            self.start();
        }
        self.close_cycle()?;
        let deadline_ns = self.deadline_ns(self.next);
        self.clock
            .sleep_until_ns(deadline_ns)
            .map_err(TimerError::Clock)?;
        let wake_ns = self.clock.now_ns();
        self.rec.push_latency(wake_ns.saturating_sub(deadline_ns));
        if let Some(prev) = self.prev_wake {
            let interval = wake_ns.saturating_sub(prev);
            self.rec.jitter_max_ns = self
                .rec
                .jitter_max_ns
                .max(interval.abs_diff(self.period_ns));
        }
        self.prev_wake = Some(wake_ns);
        self.open_since = Some(wake_ns);
        let tick = Tick {
            index: self.next,
            deadline_ns,
            wake_ns,
        };
        self.next += 1;
        Ok(tick)
    }

    /// Ends the last cycle and returns the statistics of the run.
    pub fn finish(&mut self) -> TimingStats {
        // The policy's verdict is irrelevant once the run is over; the miss is still counted.
        let _ = self.close_cycle();
        self.stats()
    }

    /// Statistics of the cycles closed so far.
    pub fn stats(&self) -> TimingStats {
        self.rec.summary(self.period_ns)
    }

    fn close_cycle(&mut self) -> Result<(), TimerError> {
        let Some(wake) = self.open_since.take() else {
            return Ok(());
        };
        let now = self.clock.now_ns();
        self.rec.push_compute(now.saturating_sub(wake));
        if now > self.deadline_ns(self.next) {
            self.rec.missed += 1;
            self.consecutive += 1;
            if let OverrunPolicy::StopAfter(limit) = self.policy
                && self.consecutive >= limit
            {
                return Err(TimerError::Overrun {
                    cycle: self.next - 1,
                    consecutive: self.consecutive,
                });
            }
        } else {
            self.consecutive = 0;
        }
        Ok(())
    }
}
