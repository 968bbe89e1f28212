//! Clocks the periodic timer runs on: the real CLOCK_MONOTONIC, and a virtual clock for
//! deterministic runs that never sleeps.

use std::io;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// A monotonic time source that can sleep until an absolute time.
pub trait Clock {
    /// Current time in nanoseconds (arbitrary epoch, never decreasing).
    fn now_ns(&mut self) -> u64;
    /// Returns at or after `deadline_ns` (immediately if it has passed).
    fn sleep_until_ns(&mut self, deadline_ns: u64) -> io::Result<()>;
}

/// CLOCK_MONOTONIC with `clock_nanosleep(TIMER_ABSTIME)`: sleeping to an absolute deadline
/// does not accumulate the error a relative sleep would.
///
/// With a spin margin the clock sleeps only until `deadline − margin` and busy-waits the rest:
/// the wake-up latency of the kernel timer (interrupt, scheduler, on a VM the hypervisor) is
/// then hidden up to the margin, at the cost of one core busy for that long every period.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonotonicClock {
    spin_ns: u64,
}

const NS_PER_S: u64 = 1_000_000_000;

impl MonotonicClock {
    /// Sleeps all the way to each deadline.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sleeps to `margin` before each deadline, then busy-waits to it.
    pub fn with_spin(margin: Duration) -> Self {
        Self {
            spin_ns: margin.as_nanos().min(u128::from(u64::MAX)) as u64,
        }
    }

    /// The busy-wait margin before each deadline.
    pub fn spin(&self) -> Duration {
        Duration::from_nanos(self.spin_ns)
    }
}

/// Current CLOCK_MONOTONIC time \[ns\].
fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * NS_PER_S + ts.tv_nsec as u64
}

impl Clock for MonotonicClock {
    fn now_ns(&mut self) -> u64 {
        monotonic_ns()
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) -> io::Result<()> {
        if self.spin_ns > 0 {
            sleep_until(deadline_ns.saturating_sub(self.spin_ns))?;
            while monotonic_ns() < deadline_ns {
                std::hint::spin_loop();
            }
            return Ok(());
        }
        sleep_until(deadline_ns)
    }
}

/// `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)` to `deadline_ns`, retried on signals.
fn sleep_until(deadline_ns: u64) -> io::Result<()> {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / NS_PER_S) as libc::time_t,
        tv_nsec: (deadline_ns % NS_PER_S) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with
        // TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        match rc {
            0 => return Ok(()),
            // A signal interrupted the sleep; the deadline is absolute, so just retry.
            libc::EINTR => continue,
            err => return Err(io::Error::from_raw_os_error(err)),
        }
    }
}

#[derive(Debug, Default)]
struct VirtualState {
    now_ns: u64,
    wake_latency_ns: u64,
    sleeps: u64,
}

/// A clock that only moves when told to. Sleeping jumps to the deadline (plus an optional
/// simulated wake-up latency) at once. Clones share the same time, so a test or a simulation
/// can hold one handle and advance it by the "compute time" while the timer owns another.
#[derive(Debug, Clone, Default)]
pub struct VirtualClock {
    state: Arc<Mutex<VirtualState>>,
}

impl VirtualClock {
    /// A clock reading `start_ns`.
    pub fn new(start_ns: u64) -> Self {
        let clock = VirtualClock::default();
        clock.lock().now_ns = start_ns;
        clock
    }

    fn lock(&self) -> MutexGuard<'_, VirtualState> {
        // The state is plain numbers, valid even if a holder panicked.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Moves time forward, e.g. by the simulated compute time of a cycle.
    pub fn advance(&self, by: Duration) {
        let mut s = self.lock();
        s.now_ns = s
            .now_ns
            .saturating_add(by.as_nanos().min(u128::from(u64::MAX)) as u64);
    }

    /// Every later sleep wakes this long after its deadline.
    pub fn set_wake_latency(&self, latency: Duration) {
        self.lock().wake_latency_ns = latency.as_nanos().min(u128::from(u64::MAX)) as u64;
    }

    pub fn now(&self) -> u64 {
        self.lock().now_ns
    }

    /// Number of sleeps so far.
    pub fn sleeps(&self) -> u64 {
        self.lock().sleeps
    }
}

impl Clock for VirtualClock {
    fn now_ns(&mut self) -> u64 {
        self.now()
    }

    fn sleep_until_ns(&mut self, deadline_ns: u64) -> io::Result<()> {
        let mut s = self.lock();
        s.sleeps += 1;
        if deadline_ns > s.now_ns {
            s.now_ns = deadline_ns.saturating_add(s.wake_latency_ns);
        }
        Ok(())
    }
}
