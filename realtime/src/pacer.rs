//! Pacing of the HIL loop: one absolute-deadline tick per communication step, on the wall
//! clock (CLOCK_MONOTONIC, `clock_nanosleep(TIMER_ABSTIME)`) or on a virtual clock that
//! never sleeps, so that an emulated run is deterministic and as fast as the host allows.

use crate::{MonotonicClock, OverrunPolicy, PeriodicTimer, TimerError, TimingStats, VirtualClock};
use std::time::Duration;

/// Which clock paces the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockKind {
    Virtual,
    Wall,
}

impl ClockKind {
    /// The name `--clock` takes and metrics.json records.
    pub fn as_str(self) -> &'static str {
        match self {
            ClockKind::Virtual => "virtual",
            ClockKind::Wall => "wall",
        }
    }
}

impl std::str::FromStr for ClockKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "virtual" => Ok(ClockKind::Virtual),
            "wall" => Ok(ClockKind::Wall),
            _ => Err(format!("unknown clock '{s}' (expected virtual or wall)")),
        }
    }
}

/// Parses `--overrun`: `count`, or `stop:N` (stop after N consecutive missed deadlines).
pub fn parse_overrun(s: &str) -> Result<OverrunPolicy, String> {
    if s == "count" {
        return Ok(OverrunPolicy::Count);
    }
    match s.strip_prefix("stop:").map(str::parse::<u32>) {
        Some(Ok(n)) if n > 0 => Ok(OverrunPolicy::StopAfter(n)),
        _ => Err(format!(
            "--overrun '{s}': expected count or stop:N with N >= 1"
        )),
    }
}

enum Timer {
    Virtual(PeriodicTimer<VirtualClock>),
    Wall(PeriodicTimer<MonotonicClock>),
}

/// The loop's timer. [`Pacer::start`] opens period 0 at once; every [`Pacer::wait`] then
/// sleeps to the next deadline and returns how much time the period lasted.
pub struct Pacer {
    timer: Timer,
    period_s: f64,
    last_wake_ns: u64,
    last_latency_ns: u64,
}

impl Pacer {
    /// A pacer with period `h` \[s\]. With [`ClockKind::Virtual`] it runs on `clock`.
    pub fn new(
        kind: ClockKind,
        h: f64,
        policy: OverrunPolicy,
        clock: VirtualClock,
        spin: Duration,
        cycles: usize,
    ) -> Result<Pacer, String> {
        if !(h.is_finite() && h > 0.0 && h < 1e6) {
            return Err(format!("HIL period {h} s must be positive and finite"));
        }
        let period = Duration::from_nanos((h * 1e9).round() as u64);
        if kind == ClockKind::Wall && spin >= period {
            // A margin of a whole period never sleeps: Linux then throttles the SCHED_FIFO
            // thread (by default 50 ms in every second), the opposite of what spinning is for.
            return Err(format!(
                "--spin-us {} must be shorter than the period {} µs",
                spin.as_micros(),
                period.as_micros()
            ));
        }
        let err = |e: TimerError| e.to_string();
        let timer = match kind {
            ClockKind::Virtual => {
                Timer::Virtual(PeriodicTimer::with_clock(clock, period, policy).map_err(err)?)
            }
            ClockKind::Wall => Timer::Wall(
                PeriodicTimer::with_clock(MonotonicClock::with_spin(spin), period, policy)
                    .map_err(err)?,
            ),
        };
        let mut pacer = Pacer {
            timer,
            period_s: h,
            last_wake_ns: 0,
            last_latency_ns: 0,
        };
        match &mut pacer.timer {
            Timer::Virtual(t) => t.reserve(cycles + 1),
            Timer::Wall(t) => t.reserve(cycles + 1),
        }
        Ok(pacer)
    }

    pub fn kind(&self) -> ClockKind {
        match self.timer {
            Timer::Virtual(_) => ClockKind::Virtual,
            Timer::Wall(_) => ClockKind::Wall,
        }
    }

    /// Fixes the schedule's origin now and opens period 0 (its tick is due at once).
    pub fn start(&mut self) -> Result<(), TimerError> {
        let tick = match &mut self.timer {
            Timer::Virtual(t) => {
                t.start();
                t.wait_next()?
            }
            Timer::Wall(t) => {
                t.start();
                t.wait_next()?
            }
        };
        self.last_wake_ns = tick.wake_ns;
        Ok(())
    }

    /// Closes the current period (the overrun policy may stop here), sleeps to the next
    /// deadline and returns the length of the period that passed \[s\]: exactly `h` on the
    /// virtual clock, the measured wake-to-wake time on the wall clock.
    pub fn wait(&mut self) -> Result<f64, TimerError> {
        let tick = match &mut self.timer {
            Timer::Virtual(t) => t.wait_next()?,
            Timer::Wall(t) => t.wait_next()?,
        };
        let elapsed = tick.wake_ns.saturating_sub(self.last_wake_ns);
        self.last_wake_ns = tick.wake_ns;
        self.last_latency_ns = tick.latency_ns();
        Ok(match self.timer {
            Timer::Virtual(_) => self.period_s,
            Timer::Wall(_) => elapsed as f64 * 1e-9,
        })
    }

    /// Deadlines missed so far, and the last wake-up's latency \[ns\] (0 on the virtual clock,
    /// where it means nothing).
    pub fn progress(&self) -> (u64, u64) {
        match &self.timer {
            Timer::Virtual(t) => (t.missed(), 0),
            Timer::Wall(t) => (t.missed(), self.last_latency_ns),
        }
    }

    /// Ends the run and returns its statistics.
    pub fn finish(&mut self) -> TimingStats {
        match &mut self.timer {
            Timer::Virtual(t) => t.finish(),
            Timer::Wall(t) => t.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrun_policies_parse() {
        assert_eq!(parse_overrun("count"), Ok(OverrunPolicy::Count));
        assert_eq!(parse_overrun("stop:3"), Ok(OverrunPolicy::StopAfter(3)));
        assert!(parse_overrun("stop:0").unwrap_err().contains("stop:N"));
        assert!(parse_overrun("halt").is_err());
    }

    #[test]
    fn virtual_pacer_counts_periods_and_detects_overruns() {
        let clock = VirtualClock::new(5_000);
        let mut p = Pacer::new(
            ClockKind::Virtual,
            1e-3,
            OverrunPolicy::StopAfter(2),
            clock.clone(),
            Duration::ZERO,
            10,
        )
        .unwrap();
        p.start().unwrap();
        for _ in 0..3 {
            assert_eq!(p.wait().unwrap(), 1e-3);
        }
        assert_eq!(
            clock.now(),
            5_000 + 3_000_000,
            "the virtual clock sits on deadline 3"
        );
        // Two periods whose work takes 1.5 ms each miss two deadlines in a row.
        clock.advance(Duration::from_micros(1500));
        p.wait().unwrap();
        clock.advance(Duration::from_micros(1500));
        let e = p.wait().unwrap_err();
        assert!(
            matches!(e, TimerError::Overrun { consecutive: 2, .. }),
            "{e}"
        );
        let s = p.finish();
        assert_eq!(s.missed_deadlines, 2);
        assert_eq!(s.period_s, 1e-3);
    }

    #[test]
    fn wall_pacer_sleeps_one_period() {
        let mut p = Pacer::new(
            ClockKind::Wall,
            2e-3,
            OverrunPolicy::Count,
            VirtualClock::default(),
            Duration::from_micros(500),
            4,
        )
        .unwrap();
        let before = std::time::Instant::now();
        p.start().unwrap();
        let dt = p.wait().unwrap();
        // An absolute-deadline sleep never returns before its deadline, one period after the
        // start (a guarantee, not a timing measurement: no upper bound is asserted). The
        // wake-to-wake time `dt` is shorter by the first tick's wake-up latency.
        assert!(
            before.elapsed().as_secs_f64() >= 2e-3,
            "{:?}",
            before.elapsed()
        );
        assert!(dt > 0.0 && dt.is_finite(), "{dt}");
        assert_eq!(p.finish().cycles, 2, "tick 0 and tick 1");
        let e = Pacer::new(
            ClockKind::Wall,
            1e-3,
            OverrunPolicy::Count,
            VirtualClock::default(),
            Duration::from_micros(1000),
            1,
        )
        .err()
        .expect("a spin margin of a whole period is refused");
        assert!(e.contains("--spin-us 1000") && e.contains("1000 µs"), "{e}");
        assert!(
            Pacer::new(
                ClockKind::Wall,
                0.0,
                OverrunPolicy::Count,
                VirtualClock::default(),
                Duration::ZERO,
                1
            )
            .is_err()
        );
    }
}
