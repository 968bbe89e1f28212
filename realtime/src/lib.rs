//! Periodic real-time loops on Linux: absolute deadlines on CLOCK_MONOTONIC
//! (`clock_nanosleep(TIMER_ABSTIME)`), per-cycle timing statistics, an overrun policy,
//! SCHED_FIFO, mlockall, minimal timer slack and CPU pinning when permitted, an optional
//! busy-wait margin before each deadline, the host's steal time, and a virtual clock for
//! deterministic runs; [`Pacer`], one tick per communication step on either clock; and
//! [`signals`], stop signals as a request a loop polls.
//!
//! ```
//! use std::time::Duration;
//! use realtime::{OverrunPolicy, PeriodicTimer, VirtualClock};
//! let clock = VirtualClock::new(0);
//! let mut timer = PeriodicTimer::with_clock(clock.clone(), Duration::from_millis(1), OverrunPolicy::Count)?;
//! for _ in 0..10 {
//!     let tick = timer.wait_next()?;
//!     assert_eq!(tick.deadline_ns, tick.index * 1_000_000);
//!     clock.advance(Duration::from_micros(200)); // the cycle's work
//! }
//! let stats = timer.finish();
//! assert_eq!((stats.cycles, stats.missed_deadlines), (10, 0));
//! # Ok::<(), realtime::TimerError>(())
//! ```

mod clock;
mod pacer;
mod sched;
pub mod signals;
mod stats;
mod steal;
mod timer;

pub use clock::{Clock, MonotonicClock, VirtualClock};
pub use pacer::{ClockKind, Pacer, parse_overrun};
pub use sched::{
    RealtimeStatus, allowed_cpus, avoid_cpu, helper_thread, normal_scheduling, pin_to_cpu,
    pin_to_cpus, try_realtime,
};
pub use stats::{EXACT_SAMPLES, Histogram, TimingRecorder, TimingStats, percentile};
pub use steal::{parse_steal_ticks, steal_time};
pub use timer::{OverrunPolicy, PeriodicTimer, Tick, TimerError};
