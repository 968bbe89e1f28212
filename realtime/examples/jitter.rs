//! Measures the timer on this machine: `cargo run -p realtime --example jitter -- [cycles]
//! [period_us] [priority] [spin_us]`; priority 0 keeps normal scheduling, spin_us busy-waits
//! that long before each deadline. Prints what real-time treatment was granted and the
//! statistics.

use std::time::Duration;

use realtime::{MonotonicClock, OverrunPolicy, PeriodicTimer, try_realtime};

fn main() {
    let mut args = std::env::args().skip(1).map(|a| a.parse::<u64>());
    let mut next = |default: u64, name: &str| match args.next() {
        None => default,
        Some(Ok(v)) => v,
        Some(Err(e)) => {
            eprintln!("invalid {name}: {e}");
            std::process::exit(2);
        }
    };
    let cycles = next(2000, "cycles");
    let period_us = next(1000, "period_us");
    let priority = next(80, "priority") as i32;
    let spin_us = next(0, "spin_us");

    if priority > 0 {
        let status = try_realtime(priority, None);
        if let Some(w) = &status.warning {
            eprintln!("warning: {w}");
        }
        println!(
            "SCHED_FIFO {} (priority {}), mlockall {}",
            status.sched_fifo, status.priority, status.memory_locked
        );
    }
    let clock = MonotonicClock::with_spin(Duration::from_micros(spin_us));
    let mut timer = match PeriodicTimer::with_clock(
        clock,
        Duration::from_micros(period_us),
        OverrunPolicy::Count,
    ) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    timer.reserve(cycles as usize);
    for _ in 0..cycles {
        if let Err(e) = timer.wait_next() {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
    let s = timer.finish();
    println!(
        "{} cycles at {} µs: latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; jitter max {:.1} µs; missed {}",
        s.cycles,
        period_us,
        s.latency_p50_us,
        s.latency_p99_us,
        s.latency_max_us,
        s.jitter_max_us,
        s.missed_deadlines
    );
}
