//! Timing statistics of a periodic loop.

/// Summary of a run. Latency is wake-up time minus deadline; compute time is from wake-up to
/// the next call of the timer; jitter is the deviation of the wake-to-wake interval from the
/// period. All in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingStats {
    pub period_s: f64,
    pub cycles: u64,
    /// Cycles whose compute finished after the next deadline.
    pub missed_deadlines: u64,
    pub latency_p50_us: f64,
    pub latency_p99_us: f64,
    pub latency_max_us: f64,
    pub compute_p50_us: f64,
    pub compute_max_us: f64,
    /// Largest |interval − period| between consecutive wake-ups.
    pub jitter_max_us: f64,
}

/// Nearest-rank percentile of ascending `sorted` values: the smallest value with at least
/// `p` % of the samples at or below it, i.e. `sorted[ceil(p/100 · n) − 1]`. 0 when empty.
pub fn percentile(sorted: &[u64], p: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let rank = (p / 100.0 * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1000.0
}

/// Per-cycle samples collected by the timer (nanoseconds).
#[derive(Debug, Clone, Default)]
pub struct TimingRecorder {
    pub latencies_ns: Vec<u64>,
    pub compute_ns: Vec<u64>,
    pub jitter_max_ns: u64,
    pub missed: u64,
}

impl TimingRecorder {
    /// Room for `cycles` samples, so that a run of known length never reallocates inside the
    /// loop.
    pub fn with_capacity(cycles: usize) -> Self {
        TimingRecorder {
            latencies_ns: Vec::with_capacity(cycles),
            compute_ns: Vec::with_capacity(cycles),
            ..Default::default()
        }
    }

    /// The summary over all samples so far; `cycles` is the number of wake-ups.
    pub fn summary(&self, period_ns: u64) -> TimingStats {
        let mut lat = self.latencies_ns.clone();
        lat.sort_unstable();
        let mut comp = self.compute_ns.clone();
        comp.sort_unstable();
        TimingStats {
            period_s: period_ns as f64 * 1e-9,
            cycles: lat.len() as u64,
            missed_deadlines: self.missed,
            latency_p50_us: us(percentile(&lat, 50.0)),
            latency_p99_us: us(percentile(&lat, 99.0)),
            latency_max_us: us(lat.last().copied().unwrap_or(0)),
            compute_p50_us: us(percentile(&comp, 50.0)),
            compute_max_us: us(comp.last().copied().unwrap_or(0)),
            jitter_max_us: us(self.jitter_max_ns),
        }
    }
}
