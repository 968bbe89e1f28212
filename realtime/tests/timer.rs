//! Timer logic on the virtual clock (deterministic, hand-computed expectations), the
//! statistics on synthetic samples, and a short real run that checks structure only.

use std::time::Duration;

use realtime::{
    Clock, MonotonicClock, OverrunPolicy, PeriodicTimer, TimerError, TimingRecorder, VirtualClock,
    allowed_cpus, percentile, pin_to_cpu, try_realtime,
};

const MS: u64 = 1_000_000;

#[test]
fn nearest_rank_percentiles() {
    let s = [15, 20, 35, 40, 50];
    assert_eq!(percentile(&s, 50.0), 35); // rank ceil(2.5) = 3
    assert_eq!(percentile(&s, 99.0), 50); // rank ceil(4.95) = 5
    assert_eq!(percentile(&s, 20.0), 15); // rank 1
    assert_eq!(percentile(&s, 0.0), 15);
    assert_eq!(percentile(&s, 100.0), 50);
    let hundred: Vec<u64> = (1..=100).collect();
    assert_eq!(percentile(&hundred, 50.0), 50);
    assert_eq!(percentile(&hundred, 99.0), 99);
    assert_eq!(percentile(&[], 50.0), 0);
}

#[test]
fn summary_of_synthetic_samples() {
    // 10 latencies (ns, unsorted): sorted = 1,2,2,3,4,5,8,9,12,40 µs.
    let rec = TimingRecorder {
        latencies_ns: vec![
            4000, 2000, 40_000, 1000, 9000, 3000, 2000, 12_000, 5000, 8000,
        ],
        compute_ns: vec![100_000, 300_000, 200_000],
        jitter_max_ns: 7_500,
        missed: 2,
        ..Default::default()
    };
    let s = rec.summary(MS);
    assert_eq!(s.cycles, 10);
    assert_eq!(s.missed_deadlines, 2);
    assert_eq!(s.latency_p50_us, 4.0); // rank 5
    assert_eq!(s.latency_p99_us, 40.0); // rank ceil(9.9) = 10
    assert_eq!(s.latency_max_us, 40.0);
    assert_eq!(s.compute_p50_us, 200.0);
    assert_eq!(s.compute_max_us, 300.0);
    assert_eq!(s.jitter_max_us, 7.5);
    assert_eq!(s.period_s, 1e-3);
}

#[test]
fn deadlines_stay_on_the_grid_despite_latency() {
    // Every wake-up is 50 µs late and every cycle computes 30 µs. A timer that slept one
    // period *relative* to its wake-up would drift by 80 µs per cycle; absolute deadlines
    // must not move.
    let clock = VirtualClock::new(7 * MS);
    clock.set_wake_latency(Duration::from_micros(50));
    let period = Duration::from_nanos(333_333);
    let mut t = PeriodicTimer::with_clock(clock.clone(), period, OverrunPolicy::Count).unwrap();
    for n in 0..3000u64 {
        let tick = t.wait_next().unwrap();
        assert_eq!(tick.index, n);
        assert_eq!(tick.deadline_ns, 7 * MS + n * 333_333);
        // Tick 0 is due at the start itself (no sleep); every later one wakes 50 µs late.
        let late = if n == 0 { 0 } else { 50_000 };
        assert_eq!(tick.wake_ns, tick.deadline_ns + late);
        clock.advance(Duration::from_micros(30));
    }
    assert_eq!(
        t.deadline_ns(3_000_000_000),
        7 * MS + 3_000_000_000 * 333_333
    );
    let s = t.finish();
    assert_eq!((s.cycles, s.missed_deadlines), (3000, 0));
    assert_eq!((s.latency_p50_us, s.latency_max_us), (50.0, 50.0));
    // Only the first interval (tick 0 on time, tick 1 late) deviates from the period.
    assert_eq!(s.jitter_max_us, 50.0);
}

/// Runs `computes_us` cycles of a 1 ms timer on a virtual clock from t = 0.
fn run(
    policy: OverrunPolicy,
    computes_us: &[u64],
) -> (
    Result<(), TimerError>,
    PeriodicTimer<VirtualClock>,
    Vec<u64>,
) {
    let clock = VirtualClock::new(0);
    let mut t = PeriodicTimer::with_clock(clock.clone(), Duration::from_millis(1), policy).unwrap();
    let mut wakes = Vec::new();
    for &c in computes_us {
        match t.wait_next() {
            Ok(tick) => wakes.push(tick.wake_ns),
            Err(e) => return (Err(e), t, wakes),
        }
        clock.advance(Duration::from_micros(c));
    }
    (Ok(()), t, wakes)
}

#[test]
fn count_policy_counts_and_keeps_the_schedule() {
    // Wakes: 0, 1.2, 2.0, 3.2, 4.0 ms; cycles 0, 2, 4 end after the next deadline.
    let (r, mut t, wakes) = run(OverrunPolicy::Count, &[1200, 100, 1200, 100, 1200]);
    r.unwrap();
    assert_eq!(wakes, [0, 1_200_000, 2 * MS, 3_200_000, 4 * MS]);
    let s = t.finish();
    assert_eq!((s.cycles, s.missed_deadlines), (5, 3));
    // Latencies 0, 200, 0, 200, 0 µs: nearest-rank p50 = 0, p99 = max = 200.
    assert_eq!(
        (s.latency_p50_us, s.latency_p99_us, s.latency_max_us),
        (0.0, 200.0, 200.0)
    );
    // Intervals 1.2, 0.8, 1.2, 0.8 ms.
    assert_eq!(s.jitter_max_us, 200.0);
    assert_eq!((s.compute_p50_us, s.compute_max_us), (1200.0, 1200.0));
}

#[test]
fn stop_after_needs_consecutive_misses() {
    // Alternating misses never reach 2 in a row.
    let (r, mut t, _) = run(OverrunPolicy::StopAfter(2), &[1200, 100, 1200, 100, 1200]);
    r.unwrap();
    assert_eq!(t.finish().missed_deadlines, 3);

    // 0.5 ms, then 1.2 ms cycles that start later and later: misses at cycles 1, 2, 3.
    let (r, t, wakes) = run(
        OverrunPolicy::StopAfter(3),
        &[500, 1200, 1200, 1200, 1200, 1200],
    );
    match r {
        Err(TimerError::Overrun { cycle, consecutive }) => assert_eq!((cycle, consecutive), (3, 3)),
        other => panic!("expected an overrun, got {other:?}"),
    }
    assert_eq!(wakes, [0, MS, 2_200_000, 3_400_000]);
    let s = t.stats();
    assert_eq!((s.cycles, s.missed_deadlines), (4, 3));
}

#[test]
fn invalid_period_is_rejected() {
    let r = PeriodicTimer::with_clock(VirtualClock::new(0), Duration::ZERO, OverrunPolicy::Count);
    assert!(matches!(r, Err(TimerError::InvalidPeriod(_))));
    let r = PeriodicTimer::with_clock(VirtualClock::new(0), Duration::MAX, OverrunPolicy::Count);
    assert!(matches!(r, Err(TimerError::InvalidPeriod(_))));
}

#[test]
fn virtual_clock_does_not_add_latency_to_a_passed_deadline() {
    let clock = VirtualClock::new(5 * MS);
    clock.set_wake_latency(Duration::from_micros(10));
    let mut c = clock.clone();
    realtime::Clock::sleep_until_ns(&mut c, 4 * MS).unwrap();
    assert_eq!(clock.now(), 5 * MS);
    realtime::Clock::sleep_until_ns(&mut c, 6 * MS).unwrap();
    assert_eq!(clock.now(), 6 * MS + 10_000);
    assert_eq!(clock.sleeps(), 2);
}

/// Busy-waits on CLOCK_MONOTONIC until `until_ns`: a compute time with a guaranteed minimum.
fn spin_until(until_ns: u64) {
    let mut clock = MonotonicClock::new();
    while clock.now_ns() < until_ns {
        std::hint::spin_loop();
    }
}

#[test]
fn real_run_of_200_cycles() {
    // Every cycle computes at least 100 µs; cycle 100 computes past the next deadline by
    // 200 µs, so that deadline is missed and tick 101 wakes ≥ 200 µs late, whatever the
    // machine. Only lower bounds are asserted: a loaded machine may miss more.
    let mut t = PeriodicTimer::new(Duration::from_millis(1), OverrunPolicy::Count).unwrap();
    t.reserve(200);
    let first = t.wait_next().unwrap();
    let mut latencies = vec![first.latency_ns()];
    spin_until(first.wake_ns + 100_000);
    for n in 1..200u64 {
        let tick = t.wait_next().unwrap();
        assert_eq!(tick.index, n);
        assert_eq!(tick.deadline_ns, first.deadline_ns + n * MS);
        assert!(
            tick.wake_ns >= tick.deadline_ns,
            "clock_nanosleep returned early"
        );
        if n == 101 {
            assert!(tick.latency_ns() >= 200_000, "{tick:?}");
        }
        latencies.push(tick.latency_ns());
        // From a wake-up at or after deadline n, 1.2 ms of compute ends past deadline n + 1.
        let compute = if n == 100 { 1_200_000 } else { 100_000 };
        spin_until(tick.wake_ns + compute);
    }
    let s = t.finish();
    assert_eq!(s.cycles, 200);
    assert!(s.missed_deadlines >= 1, "{s:?}");
    assert!(s.compute_p50_us >= 100.0, "{s:?}");
    assert!(s.compute_max_us >= 1200.0, "{s:?}");
    // The statistics are those of the ticks handed out: nearest rank of 200 sorted values,
    // p50 = 100th, p99 = 198th.
    latencies.sort_unstable();
    assert_eq!(s.latency_p50_us, latencies[99] as f64 / 1000.0, "{s:?}");
    assert_eq!(s.latency_p99_us, latencies[197] as f64 / 1000.0, "{s:?}");
    assert_eq!(s.latency_max_us, latencies[199] as f64 / 1000.0, "{s:?}");
}

#[test]
fn try_realtime_reports_instead_of_failing() {
    // In a thread of its own, so a granted SCHED_FIFO ends with it.
    let status = std::thread::spawn(|| try_realtime(1000, None))
        .join()
        .unwrap();
    assert_eq!(
        status.priority, 99,
        "Linux SCHED_FIFO priorities are 1..=99"
    );
    let w = status
        .warning
        .expect("an out-of-range priority is always reported");
    assert!(w.contains("outside 1..=99"), "{w}");
    assert_eq!(
        !status.sched_fifo,
        w.contains("SCHED_FIFO not permitted"),
        "{w}"
    );
    assert_eq!(
        !status.memory_locked,
        w.contains("mlockall not permitted"),
        "{w}"
    );
}

#[test]
fn spinning_clock_never_returns_before_the_deadline() {
    let mut clock = MonotonicClock::with_spin(Duration::from_micros(300));
    assert_eq!(clock.spin(), Duration::from_micros(300));
    let mut timer =
        PeriodicTimer::with_clock(clock, Duration::from_micros(500), OverrunPolicy::Count).unwrap();
    for _ in 0..100 {
        let tick = timer.wait_next().unwrap();
        assert!(tick.wake_ns >= tick.deadline_ns, "{tick:?}");
    }
    // A deadline in the past (or inside the margin) returns at once, without sleeping to it.
    let now = clock.now_ns();
    clock.sleep_until_ns(now.saturating_sub(1_000_000)).unwrap();
    // Deadlines closer to the epoch than the margin: sleep target clamped at 0, not wrapped.
    clock.sleep_until_ns(0).unwrap();
    clock.sleep_until_ns(100_000).unwrap();
    let d = clock.now_ns() + 100_000; // 100 µs ahead: entirely inside the 300 µs margin
    clock.sleep_until_ns(d).unwrap();
    assert!(clock.now_ns() >= d);
    // A cycle that computes past the next deadline: that deadline is reported missed and the
    // late tick keeps its place on the schedule (no skipped index, deadline already past).
    let late = timer.deadline_ns(100) + 200_000;
    while clock.now_ns() < late {
        std::hint::spin_loop();
    }
    let before = timer.stats().missed_deadlines;
    let tick = timer.wait_next().unwrap();
    assert_eq!(timer.stats().missed_deadlines, before + 1);
    assert_eq!(tick.index, 100);
    assert_eq!(tick.deadline_ns, timer.deadline_ns(100));
    assert!(tick.wake_ns >= late, "{tick:?}");
    assert_eq!(timer.finish().cycles, 101);
}

/// The calling thread's timer slack as the kernel reports it \[ns\].
fn thread_timer_slack() -> i32 {
    // SAFETY: PR_GET_TIMERSLACK takes no pointer.
    unsafe { libc::prctl(libc::PR_GET_TIMERSLACK) }
}

#[test]
fn try_realtime_sets_the_smallest_timer_slack() {
    let before = thread_timer_slack();
    let (status, after) = std::thread::spawn(|| (try_realtime(10, None), thread_timer_slack()))
        .join()
        .unwrap();
    // 1 ns as asked; a SCHED_FIFO thread has none at all on recent kernels.
    let want: &[u64] = if status.sched_fifo { &[0, 1] } else { &[1] };
    let slack = status.timer_slack_ns.expect("PR_GET_TIMERSLACK answers");
    assert!(want.contains(&slack), "{status:?}");
    assert_eq!(u64::try_from(after), Ok(slack));
    assert_eq!(status.cpu, None);
    // Only the loop's thread changed.
    assert_eq!(thread_timer_slack(), before);
}

#[test]
fn pinning_restricts_the_thread_to_one_cpu() {
    let cpus = allowed_cpus().unwrap();
    assert!(!cpus.is_empty());
    let last = *cpus.last().unwrap();
    let (status, now) = std::thread::spawn(move || {
        let s = try_realtime(10, Some(last));
        (s, allowed_cpus().unwrap())
    })
    .join()
    .unwrap();
    assert_eq!(status.cpu, Some(last), "{status:?}");
    assert_eq!(now, vec![last]);
    // The test thread keeps its own set.
    assert_eq!(allowed_cpus().unwrap(), cpus);
}

#[test]
fn pinning_to_a_cpu_that_is_not_there_is_reported() {
    let e = std::thread::spawn(|| pin_to_cpu(1 << 20))
        .join()
        .unwrap()
        .unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput, "{e}");
    // A CPU number the set can hold but this machine does not have (the last bit).
    let absent = 8 * 128 - 1;
    if !allowed_cpus().unwrap().contains(&absent) {
        let s = std::thread::spawn(move || try_realtime(10, Some(absent)))
            .join()
            .unwrap();
        assert_eq!(s.cpu, None);
        let w = s.warning.expect("a refused CPU is reported");
        assert!(
            w.contains(&format!("could not pin the loop to CPU {absent}")),
            "{w}"
        );
    }
}
