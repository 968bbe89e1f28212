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

/// Samples kept exactly per series (an hour at 1 kHz, 29 MB); later ones go to a histogram,
/// so memory stays bounded however long a run is (a run of 10^9 periods must not reserve
/// terabytes up front).
pub const EXACT_SAMPLES: usize = 3_600_000;

/// Sub-buckets per power of two of [`Histogram`]: values are binned within 1/64 (1.6 %).
const SUB_BITS: u32 = 6;
const SUB: u64 = 1 << SUB_BITS;
const BUCKETS: usize = (SUB + (64 - SUB_BITS as u64) * SUB) as usize;

/// A log-linear histogram of nanosecond values: exact below 64 ns, then 64 buckets per power
/// of two. Percentiles are the upper edge of the bucket that holds the rank, so they never
/// understate (by at most 1/64 of the value).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Histogram {
    counts: Vec<u64>,
    n: u64,
    max: u64,
}

impl Histogram {
    fn bucket(v: u64) -> usize {
        if v < SUB {
            return v as usize;
        }
        let e = 63 - u64::from(v.leading_zeros()); // ≥ SUB_BITS
        let shift = e - u64::from(SUB_BITS);
        (SUB + shift * SUB + ((v >> shift) & (SUB - 1))) as usize
    }

    /// The largest value of bucket `i`.
    fn upper(i: usize) -> u64 {
        let i = i as u64;
        if i < SUB {
            return i;
        }
        let shift = (i - SUB) / SUB;
        let sub = (i - SUB) % SUB;
        // In 128 bits: the top bucket's edge is 2^64 − 1.
        let edge = (u128::from(SUB + sub + 1) << shift) - 1;
        u64::try_from(edge).unwrap_or(u64::MAX)
    }

    pub fn add(&mut self, v: u64) {
        if self.counts.is_empty() {
            self.counts = vec![0; BUCKETS];
        }
        self.counts[Self::bucket(v)] += 1;
        self.n += 1;
        self.max = self.max.max(v);
    }

    pub fn len(&self) -> u64 {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Nearest-rank percentile, as [`percentile`] does on sorted samples, to the bucket's upper
    /// edge (the exact maximum for the top bucket). 0 when empty.
    pub fn percentile(&self, p: f64) -> u64 {
        if self.n == 0 {
            return 0;
        }
        let rank = ((p / 100.0 * self.n as f64).ceil() as u64).clamp(1, self.n);
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Self::upper(i).min(self.max);
            }
        }
        self.max
    }
}

/// Per-cycle samples collected by the timer (nanoseconds): the first [`EXACT_SAMPLES`] of each
/// series exactly, later ones in a histogram.
#[derive(Debug, Clone, Default)]
pub struct TimingRecorder {
    pub latencies_ns: Vec<u64>,
    pub compute_ns: Vec<u64>,
    pub jitter_max_ns: u64,
    pub missed: u64,
    pub later_latencies: Histogram,
    pub later_compute: Histogram,
}

impl TimingRecorder {
    /// Room for `cycles` samples (up to [`EXACT_SAMPLES`]), so that the loop does not
    /// reallocate them.
    pub fn with_capacity(cycles: usize) -> Self {
        let mut r = TimingRecorder::default();
        r.reserve(cycles);
        r
    }

    /// Reserves room for `cycles` more samples of each series, at most [`EXACT_SAMPLES`].
    pub fn reserve(&mut self, cycles: usize) {
        let room = |v: &Vec<u64>| cycles.min(EXACT_SAMPLES.saturating_sub(v.len()));
        let (a, b) = (room(&self.latencies_ns), room(&self.compute_ns));
        self.latencies_ns.reserve(a);
        self.compute_ns.reserve(b);
    }

    pub fn push_latency(&mut self, ns: u64) {
        if self.latencies_ns.len() < EXACT_SAMPLES {
            self.latencies_ns.push(ns);
        } else {
            self.later_latencies.add(ns);
        }
    }

    pub fn push_compute(&mut self, ns: u64) {
        if self.compute_ns.len() < EXACT_SAMPLES {
            self.compute_ns.push(ns);
        } else {
            self.later_compute.add(ns);
        }
    }

    /// The summary over all samples so far; `cycles` is the number of wake-ups.
    pub fn summary(&self, period_ns: u64) -> TimingStats {
        let (lat_n, lat_p50, lat_p99, lat_max) = series(&self.latencies_ns, &self.later_latencies);
        let (_, comp_p50, _, comp_max) = series(&self.compute_ns, &self.later_compute);
        TimingStats {
            period_s: period_ns as f64 * 1e-9,
            cycles: lat_n,
            missed_deadlines: self.missed,
            latency_p50_us: us(lat_p50),
            latency_p99_us: us(lat_p99),
            latency_max_us: us(lat_max),
            compute_p50_us: us(comp_p50),
            compute_max_us: us(comp_max),
            jitter_max_us: us(self.jitter_max_ns),
        }
    }
}

/// Count, p50, p99 and max of one series: exact while it fits, else from the histogram of all
/// its samples.
fn series(exact: &[u64], later: &Histogram) -> (u64, u64, u64, u64) {
    if later.is_empty() {
        let mut sorted = exact.to_vec();
        sorted.sort_unstable();
        let max = sorted.last().copied().unwrap_or(0);
        return (
            sorted.len() as u64,
            percentile(&sorted, 50.0),
            percentile(&sorted, 99.0),
            max,
        );
    }
    let mut all = later.clone();
    for &v in exact {
        all.add(v);
    }
    (
        all.len(),
        all.percentile(50.0),
        all.percentile(99.0),
        all.max,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_histogram_bins_within_a_sixty_fourth_and_never_understates() {
        // Every bucket's range is contiguous and its upper edge bounds what it holds.
        for v in (0..200_000u64).chain([u64::MAX, u64::MAX / 3, 1 << 40, (1 << 40) - 1]) {
            let b = Histogram::bucket(v);
            let up = Histogram::upper(b);
            assert!(up >= v, "{v} in bucket {b} with upper edge {up}");
            assert!(
                up - v <= v / 64,
                "{v}: upper edge {up} is more than 1/64 above"
            );
            if b > 0 {
                assert!(
                    Histogram::upper(b - 1) < v,
                    "{v} also fits the bucket below"
                );
            }
        }
        // Percentiles against the exact ones of a skewed series.
        let samples: Vec<u64> = (0..100_000u64).map(|i| 1000 + (i * i) % 997_003).collect();
        let mut h = Histogram::default();
        samples.iter().for_each(|&v| h.add(v));
        let mut sorted = samples.clone();
        sorted.sort_unstable();
        for p in [50.0, 90.0, 99.0, 100.0] {
            let (exact, binned) = (percentile(&sorted, p), h.percentile(p));
            assert!(
                binned >= exact && binned - exact <= exact / 64,
                "p{p}: {binned} vs {exact}"
            );
        }
        assert_eq!(
            h.percentile(100.0),
            *sorted.last().unwrap(),
            "the maximum is exact"
        );
    }

    #[test]
    fn a_very_long_run_keeps_bounded_memory_and_counts_every_cycle() {
        // Reserving for 10^9 cycles takes the exact part only.
        let mut r = TimingRecorder::with_capacity(1_000_000_000);
        assert!(r.latencies_ns.capacity() <= EXACT_SAMPLES + 1024);
        for i in 0..(EXACT_SAMPLES as u64 + 1000) {
            r.push_latency(if i % 100 == 0 { 90_000 } else { 2_000 });
            r.push_compute(1_000);
        }
        assert_eq!(r.latencies_ns.len(), EXACT_SAMPLES);
        assert_eq!(r.later_latencies.len(), 1000);
        let s = r.summary(1_000_000);
        assert_eq!(s.cycles, EXACT_SAMPLES as u64 + 1000);
        // 1 % of the samples are 90 µs: p99 is the 2 µs bucket, p100 the exact 90 µs.
        assert!((s.latency_p50_us - 2.0).abs() <= 2.0 / 64.0, "{s:?}");
        assert!((s.latency_p99_us - 2.0).abs() <= 2.0 / 64.0, "{s:?}");
        assert_eq!(s.latency_max_us, 90.0);
        assert_eq!(s.compute_max_us, 1.0);
    }
}
