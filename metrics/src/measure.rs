//! Control-quality figures of a run: tracking integrals, per-step transients, motor use.
//!
//! Everything works on sampled traces with trapezoidal integration, so the figures of a
//! simulated and a hardware run are computed the same way.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The 2 % band of the settling time, as a fraction of the step size.
pub const SETTLING_BAND: f64 = 0.02;
/// Length of the window at the end of each segment for the steady-state error \[s\].
pub const STEADY_STATE_WINDOW_S: f64 = 1.0;
/// Steps smaller than this (in the signal's unit) carry no percentage figures.
const MIN_STEP: f64 = 1e-12;
/// Default shortest segment whose figures count \[s\]: a second of transient before the
/// steady-state window. A run that stops at (or just after) a reference change would otherwise
/// report the new step's unsettled error as its result.
pub const MIN_SEGMENT_S: f64 = 2.0 * STEADY_STATE_WINDOW_S;

/// Figures of one reference step (from one reference change to the next).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentMetrics {
    /// Time of the reference change that opens the segment \[s\].
    pub start_s: f64,
    /// Time of the next reference change, or of the last sample \[s\].
    pub end_s: f64,
    /// Value before the step: the previous reference, or the output at the start of the run.
    pub from: f64,
    /// The reference held during the segment.
    pub to: f64,
    /// Largest excursion of the output past `to`, in the step's direction, as a percentage
    /// of the step size (0 when it never passes `to`, or the segment has no step).
    pub overshoot_pct: f64,
    /// Time from the segment start until |e| stays within 2 % of the step; the segment's
    /// length when it never does (then `settled` is false).
    pub settling_time_s: f64,
    /// Whether |e| was within the band at the segment's end.
    pub settled: bool,
    /// Mean |e| over the last [`STEADY_STATE_WINDOW_S`] of the segment, as a percentage of
    /// the step size.
    pub steady_state_error_pct: f64,
    /// Shorter than the axis's shortest assessable segment (the run stopped before this step
    /// could settle): reported, but left out of the axis figures.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub too_short: bool,
    /// The reference changed at every sample of the segment (a ramp, or a curve sampled at
    /// the step), not once at its start: `from` is the value before it started changing, `to`
    /// the value it reached. A ramp has no step figures: its overshoot, settling time and
    /// steady-state error are 0, `settled` is false, and it is left out of the axis's step
    /// figures (its samples count in max |e|). The held segment after it takes the ramp's
    /// whole change as its step.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub ramp: bool,
}

/// Per-axis figures. IAE and ISE cover the whole run; the others are taken over the segments
/// long enough to assess (`too_short` false), the transient ones as the worst segment's that
/// has a step. A figure with no segment to take it from is `None` (JSON `null`), never 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisMetrics {
    /// Integral of the absolute error ∫|e| dt over the whole run.
    pub iae: f64,
    /// Integral of the squared error ∫e² dt over the whole run.
    pub ise: f64,
    /// Largest |e| of the assessed segments' samples.
    pub max_abs_error: Option<f64>,
    /// The worst assessed step's [`SegmentMetrics::overshoot_pct`].
    pub overshoot_pct: Option<f64>,
    /// The worst assessed step's [`SegmentMetrics::settling_time_s`] \[s\].
    pub settling_time_s: Option<f64>,
    /// The worst assessed step's [`SegmentMetrics::steady_state_error_pct`].
    pub steady_state_error_pct: Option<f64>,
    /// Every segment of the run in time order, the too-short ones included.
    pub segments: Vec<SegmentMetrics>,
    /// Whether the reference was piecewise constant (it changed by steps only). False when it
    /// ramped somewhere ([`SegmentMetrics::ramp`]): the step figures then come from its
    /// held segments alone.
    #[serde(default = "piecewise_constant")]
    pub reference_piecewise_constant: bool,
    /// The axis's unit as the experiment declares it (`[[axes]] unit`): the figures are in it
    /// (`"rad"`: radians, shown in degrees on the terminal); none, the values' own unit,
    /// which the terminal then names not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

/// What a metrics.json written before the field existed had: step references only.
fn piecewise_constant() -> bool {
    true
}

impl AxisMetrics {
    /// The scalar figures' names, as metrics.json keys them, in the order of [`Self::figures`].
    pub const FIGURES: [&str; 6] = [
        "iae",
        "ise",
        "max_abs_error",
        "overshoot_pct",
        "settling_time_s",
        "steady_state_error_pct",
    ];

    /// The scalar figures, in the order of [`Self::FIGURES`].
    pub fn figures(&self) -> [Option<f64>; 6] {
        [
            Some(self.iae),
            Some(self.ise),
            self.max_abs_error,
            self.overshoot_pct,
            self.settling_time_s,
            self.steady_state_error_pct,
        ]
    }
}

impl MotorMetrics {
    /// The figures' names, as metrics.json keys them, in the order of [`Self::figures`].
    pub const FIGURES: [&str; 2] = ["effort", "strain"];

    /// The figures, in the order of [`Self::FIGURES`].
    pub fn figures(&self) -> [f64; 2] {
        [self.effort, self.strain]
    }
}

/// Per-motor figures: "power consumption" ∫u² dt and "motor strain" ∫|du/dt| dt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotorMetrics {
    /// ∫u² dt, trapezoidal (in the input's unit squared times seconds).
    pub effort: f64,
    /// ∫|du/dt| dt, the sampled input's total variation (in the input's unit).
    pub strain: f64,
}

/// The `metrics.json` document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// The experiment's scenario name.
    pub scenario: String,
    /// The run's mode label (the experiment's `mode`, or the label its mode variable selects).
    pub mode: String,
    /// The stop time the run was set for \[s\].
    pub stop_time: f64,
    /// The communication step \[s\].
    pub step: f64,
    /// How long the run took on the wall clock \[s\].
    pub wall_time_s: f64,
    /// The figures of each axis of the experiment, by name.
    pub axes: BTreeMap<String, AxisMetrics>,
    /// The figures of each motor of the experiment, by name.
    pub motors: BTreeMap<String, MotorMetrics>,
    /// Set when the run stopped early; the figures then cover the part that ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Set when the run ended normally before its stop time (a unit asked to terminate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// What made the run (tool, FMUs, settings); also in run.json.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<experiment::provenance::Provenance>,
}

impl RunMetrics {
    /// The first figure that is not a number, as `figure of axis 'name' is inf`: finite
    /// recorded values can still overflow a sum or square (an error of 1e200 has no ISE), and
    /// metrics.json would write such a figure as `null`, which means "nothing to take it from".
    pub fn non_finite_figure(&self) -> Option<String> {
        for (name, a) in &self.axes {
            let scalars = AxisMetrics::FIGURES.iter().zip(a.figures());
            let segments = a.segments.iter().flat_map(|s| {
                [
                    ("a segment's overshoot_pct", s.overshoot_pct),
                    ("a segment's settling_time_s", s.settling_time_s),
                    (
                        "a segment's steady_state_error_pct",
                        s.steady_state_error_pct,
                    ),
                ]
            });
            for (figure, v) in scalars.filter_map(|(f, v)| Some((*f, v?))).chain(segments) {
                if !v.is_finite() {
                    return Some(format!("{figure} of axis '{name}' is {v}"));
                }
            }
        }
        for (name, m) in &self.motors {
            for (figure, v) in MotorMetrics::FIGURES.iter().zip(m.figures()) {
                if !v.is_finite() {
                    return Some(format!("{figure} of motor '{name}' is {v}"));
                }
            }
        }
        None
    }
}

/// ∫ f dt by the trapezoidal rule over the samples.
pub fn trapezoid(t: &[f64], f: &[f64]) -> f64 {
    t.windows(2)
        .zip(f.windows(2))
        .map(|(tw, fw)| 0.5 * (tw[1] - tw[0]) * (fw[0] + fw[1]))
        .sum()
}

/// Motor figures of a sampled input `u(t)`.
pub fn motor_metrics(t: &[f64], u: &[f64]) -> MotorMetrics {
    let mut acc = MotorAccumulator::default();
    t.iter().zip(u).for_each(|(&t, &u)| acc.add(t, u));
    acc.finish()
}

/// [`MotorMetrics`] computed sample by sample, in constant memory.
#[derive(Debug, Clone, Default)]
pub struct MotorAccumulator {
    prev: Option<(f64, f64)>,
    effort: f64,
    strain: f64,
}

impl MotorAccumulator {
    /// One sample of the input `u` at time `t` (times increasing).
    pub fn add(&mut self, t: f64, u: f64) {
        if let Some((t0, u0)) = self.prev {
            self.effort += 0.5 * (t - t0) * (u0 * u0 + u * u);
            // ∫|du/dt| dt of a sampled signal is its total variation.
            self.strain += (u - u0).abs();
        }
        self.prev = Some((t, u));
    }

    /// The figures of the samples so far.
    pub fn finish(&self) -> MotorMetrics {
        MotorMetrics {
            effort: self.effort,
            strain: self.strain,
        }
    }
}

/// Axis figures of an output `y(t)` tracking a piecewise-constant reference `r(t)`.
///
/// Segments start at every sample where `r` changes (and at the first sample); the
/// error is e = y − r. Segments shorter than `min_segment_s` are marked `too_short` and
/// their samples left out of every figure but IAE and ISE.
pub fn axis_metrics(t: &[f64], y: &[f64], r: &[f64], min_segment_s: f64) -> AxisMetrics {
    let mut acc = AxisAccumulator::new(min_segment_s);
    for ((&t, &y), &r) in t.iter().zip(y).zip(r) {
        acc.add(t, y, r);
    }
    acc.finish()
}

/// [`AxisMetrics`] computed sample by sample (as a run records them), in memory that does not
/// grow with the run: a segment keeps running figures and the samples of the last
/// steady-state window only.
#[derive(Debug, Clone)]
pub struct AxisAccumulator {
    min_segment_s: f64,
    /// The previous sample's time, |e| and e², and reference.
    prev: Option<(f64, f64, f64, f64)>,
    iae: f64,
    ise: f64,
    open: Option<OpenSegment>,
    /// Closed segments with the largest |e| of their samples.
    done: Vec<(SegmentMetrics, f64)>,
}

/// The segment being recorded.
#[derive(Debug, Clone)]
struct OpenSegment {
    start_s: f64,
    from: f64,
    to: f64,
    /// The samples added so far.
    samples: usize,
    /// The reference has changed at every sample since the second (see
    /// [`SegmentMetrics::ramp`]).
    ramp: bool,
    /// Largest dir·(y − to) (overshoot), largest |e|.
    peak: f64,
    max_abs_e: f64,
    /// Whether any sample, and the latest one, was outside the settling band; the time of
    /// the first sample back inside after the last excursion.
    any_out: bool,
    last_out: bool,
    back_in_s: f64,
    /// (t, |e|) of the samples that can still fall in the steady-state window.
    window: std::collections::VecDeque<(f64, f64)>,
}

impl OpenSegment {
    fn new(start_s: f64, from: f64, to: f64) -> Self {
        OpenSegment {
            start_s,
            from,
            to,
            samples: 0,
            ramp: false,
            peak: 0.0,
            max_abs_e: 0.0,
            any_out: false,
            last_out: false,
            back_in_s: start_s,
            window: std::collections::VecDeque::new(),
        }
    }

    fn add(&mut self, t: f64, y: f64, abs_e: f64) {
        self.samples += 1;
        let step = self.to - self.from;
        self.max_abs_e = self.max_abs_e.max(abs_e);
        self.peak = self.peak.max(step.signum() * (y - self.to));
        if abs_e > SETTLING_BAND * step.abs() {
            self.any_out = true;
            self.last_out = true;
        } else if self.last_out {
            self.last_out = false;
            self.back_in_s = t;
        }
        // Only samples within a window of the newest one can be in the window of the end.
        while self
            .window
            .front()
            .is_some_and(|&(ts, _)| ts < t - STEADY_STATE_WINDOW_S - 1e-12)
        {
            self.window.pop_front();
        }
        self.window.push_back((t, abs_e));
    }

    /// The segment's figures, ending at `end_s` (the next segment's start, or the last sample).
    fn close(self, end_s: f64, min_segment_s: f64) -> (SegmentMetrics, f64) {
        let size = (self.to - self.from).abs();
        let mut seg = SegmentMetrics {
            start_s: self.start_s,
            end_s,
            from: self.from,
            to: self.to,
            overshoot_pct: 0.0,
            settling_time_s: 0.0,
            settled: true,
            steady_state_error_pct: 0.0,
            // A little slack: a segment of exactly the minimum on a sampled grid still counts.
            too_short: end_s - self.start_s < min_segment_s * (1.0 - 1e-9),
            ramp: self.ramp,
        };
        if self.ramp {
            seg.settled = false;
        } else if size > MIN_STEP {
            seg.overshoot_pct = 100.0 * self.peak / size;
            if self.last_out {
                seg.settled = false;
                seg.settling_time_s = end_s - self.start_s;
            } else if self.any_out {
                seg.settling_time_s = self.back_in_s - self.start_s;
            }
            let window: Vec<f64> = self
                .window
                .iter()
                .filter(|&&(t, _)| t >= end_s - STEADY_STATE_WINDOW_S - 1e-12)
                .map(|&(_, e)| e)
                .collect();
            if !window.is_empty() {
                let mean = window.iter().sum::<f64>() / window.len() as f64;
                seg.steady_state_error_pct = 100.0 * mean / size;
            }
        }
        (seg, self.max_abs_e)
    }
}

impl AxisAccumulator {
    /// An empty accumulator; segments shorter than `min_segment_s` \[s\] are marked
    /// `too_short` (see [`axis_metrics`]).
    pub fn new(min_segment_s: f64) -> Self {
        AxisAccumulator {
            min_segment_s,
            prev: None,
            iae: 0.0,
            ise: 0.0,
            open: None,
            done: Vec::new(),
        }
    }

    /// One sample of the output `y` and the reference `r` at time `t`.
    pub fn add(&mut self, t: f64, y: f64, r: f64) {
        let e = y - r;
        let (abs_e, sq_e) = (e.abs(), e * e);
        match self.prev {
            None => self.open = Some(OpenSegment::new(t, y, r)),
            Some((t0, abs0, sq0, r0)) => {
                self.iae += 0.5 * (t - t0) * (abs0 + abs_e);
                self.ise += 0.5 * (t - t0) * (sq0 + sq_e);
                match self.open.as_mut() {
                    // A change one sample after the segment opened, or during a ramp: the
                    // reference is moving, and the segment is (still) a ramp towards `r`.
                    Some(seg) if r != r0 && (seg.ramp || seg.samples == 1) => {
                        seg.ramp = true;
                        seg.to = r;
                    }
                    // A ramp that stops: the hold after it takes the whole ramp as its step.
                    Some(seg) if r == r0 && seg.ramp => {
                        let from = seg.from;
                        let seg = self.open.take().expect("matched");
                        self.done.push(seg.close(t, self.min_segment_s));
                        self.open = Some(OpenSegment::new(t, from, r));
                    }
                    _ if r != r0 => {
                        if let Some(seg) = self.open.take() {
                            self.done.push(seg.close(t, self.min_segment_s));
                        }
                        self.open = Some(OpenSegment::new(t, r0, r));
                    }
                    _ => {}
                }
            }
        }
        if let Some(seg) = self.open.as_mut() {
            seg.add(t, y, abs_e);
        }
        self.prev = Some((t, abs_e, sq_e, r));
    }

    /// The figures of the samples so far (the last segment ends at the last sample).
    pub fn finish(&self) -> AxisMetrics {
        let mut done = self.done.clone();
        if let (Some(seg), Some((t_last, ..))) = (self.open.clone(), self.prev) {
            done.push(seg.close(t_last, self.min_segment_s));
        }
        let assessed = || done.iter().filter(|(s, _)| !s.too_short);
        let stepped = || assessed().filter(|(s, _)| !s.ramp && (s.to - s.from).abs() > MIN_STEP);
        let worst = |f: fn(&SegmentMetrics) -> f64| stepped().map(|(s, _)| f(s)).reduce(f64::max);
        AxisMetrics {
            iae: self.iae,
            ise: self.ise,
            max_abs_error: assessed().map(|&(_, m)| m).reduce(f64::max),
            overshoot_pct: worst(|s| s.overshoot_pct),
            settling_time_s: worst(|s| s.settling_time_s),
            steady_state_error_pct: worst(|s| s.steady_state_error_pct),
            reference_piecewise_constant: !done.iter().any(|(s, _)| s.ramp),
            segments: done.into_iter().map(|(s, _)| s).collect(),
            unit: None,
        }
    }
}

/// The axis and motor figures of a run, fed one recorded row at a time: memory does not grow
/// with the run's length.
#[derive(Debug, Clone, Default)]
pub struct MetricsRecorder {
    /// Name, output column, reference column (indices into a row), the accumulator and the
    /// axis's unit.
    axes: Vec<(String, usize, usize, AxisAccumulator, Option<String>)>,
    /// Name, input column, accumulator.
    motors: Vec<(String, usize, MotorAccumulator)>,
}

impl MetricsRecorder {
    /// An axis whose output and reference are columns `y` and `r` of a row (time is column 0),
    /// in `unit` (see [`AxisMetrics::unit`]).
    pub fn axis(&mut self, name: &str, y: usize, r: usize, min_segment_s: f64, unit: Option<&str>) {
        let acc = AxisAccumulator::new(min_segment_s);
        self.axes
            .push((name.into(), y, r, acc, unit.map(str::to_string)));
    }

    /// A motor whose input is column `u` of a row.
    pub fn motor(&mut self, name: &str, u: usize) {
        self.motors
            .push((name.into(), u, MotorAccumulator::default()));
    }

    /// One recorded row (`time` first).
    pub fn add(&mut self, row: &[f64]) {
        let t = row[0];
        for (_, y, r, acc, _) in &mut self.axes {
            acc.add(t, row[*y], row[*r]);
        }
        for (_, u, acc) in &mut self.motors {
            acc.add(t, row[*u]);
        }
    }

    /// The figures of the rows so far.
    pub fn finish(
        &self,
    ) -> (
        BTreeMap<String, AxisMetrics>,
        BTreeMap<String, MotorMetrics>,
    ) {
        (
            self.axes
                .iter()
                .map(|(n, _, _, a, unit)| {
                    let m = AxisMetrics {
                        unit: unit.clone(),
                        ..a.finish()
                    };
                    (n.clone(), m)
                })
                .collect(),
            self.motors
                .iter()
                .map(|(n, _, m)| (n.clone(), m.finish()))
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_figure_lists_name_each_value_as_metrics_json_does() {
        let a = AxisMetrics {
            iae: 1.0,
            ise: 2.0,
            max_abs_error: Some(3.0),
            overshoot_pct: Some(4.0),
            settling_time_s: None,
            steady_state_error_pct: Some(6.0),
            segments: vec![],
            reference_piecewise_constant: true,
            unit: None,
        };
        let json = serde_json::to_value(&a).unwrap();
        for (name, value) in AxisMetrics::FIGURES.iter().zip(a.figures()) {
            assert_eq!(json[name].as_f64(), value, "{name}");
        }
        let m = MotorMetrics {
            effort: 7.0,
            strain: 8.0,
        };
        let json = serde_json::to_value(m).unwrap();
        for (name, value) in MotorMetrics::FIGURES.iter().zip(m.figures()) {
            assert_eq!(json[name].as_f64(), Some(value), "{name}");
        }
        // Every scalar key of the JSON is listed.
        let keys = serde_json::to_value(&a).unwrap();
        let scalars = keys
            .as_object()
            .unwrap()
            .keys()
            .filter(|k| !["segments", "reference_piecewise_constant"].contains(&k.as_str()))
            .count();
        assert_eq!(scalars, AxisMetrics::FIGURES.len());
    }
    use std::f64::consts::PI;

    fn grid(t_end: f64, h: f64) -> Vec<f64> {
        let n = (t_end / h).round() as usize;
        (0..=n).map(|i| i as f64 * h).collect()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn exponential_error_integrals() {
        // e = A e^{-t/τ} on a long horizon: IAE = Aτ, ISE = A²τ/2, max |e| = A.
        let (amp, tau) = (0.5, 0.8);
        let t = grid(20.0, 1e-4);
        let r = vec![0.0; t.len()];
        let y: Vec<f64> = t.iter().map(|t| amp * (-t / tau).exp()).collect();
        let m = axis_metrics(&t, &y, &r, MIN_SEGMENT_S);
        assert!(close(m.iae, amp * tau, 1e-6), "iae {}", m.iae);
        assert!(close(m.ise, amp * amp * tau / 2.0, 1e-6), "ise {}", m.ise);
        assert_eq!(m.max_abs_error, Some(amp));
    }

    #[test]
    fn second_order_step_overshoot_and_settling() {
        // Underdamped unit step response y = 1 − e^{-ζωt}(cos ωd t + ζ/√(1−ζ²) sin ωd t):
        // overshoot = exp(−πζ/√(1−ζ²)), peak at π/ωd.
        let (zeta, wn) = (0.3_f64, 4.0_f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let h = 1e-4;
        let t = grid(10.0, h);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                1.0 - (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
            })
            .collect();
        let r = vec![1.0; t.len()];
        let m = axis_metrics(&t, &y, &r, MIN_SEGMENT_S);
        let overshoot = m.overshoot_pct.unwrap();
        let want_os = 100.0 * (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            close(overshoot, want_os, 1e-3),
            "overshoot {overshoot} vs {want_os}"
        );
        // Independent settling time: last crossing of the 2 % band found by bisection on the
        // analytic envelope-crossing condition |y − 1| = 0.02.
        let e = |t: f64| {
            ((-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
            .abs()
        };
        let mut t_last = 0.0;
        let mut tt = 0.0;
        while tt < 10.0 {
            if e(tt) > 0.02 {
                t_last = tt;
            }
            tt += 1e-5;
        }
        let settling = m.settling_time_s.unwrap();
        assert!(
            close(settling, t_last, 2.0 * h),
            "settling {settling} vs {t_last}"
        );
        assert_eq!(m.segments.len(), 1);
        assert!(m.segments[0].settled);
        assert_eq!(m.segments[0].from, 0.0);
    }

    #[test]
    fn segments_and_steady_state_error() {
        // Reference 0 → 2 at t = 0 … 5 s, then 2 → −2 at 5 s. The output reaches each
        // reference instantly but keeps a constant offset: +0.01 in the first, +0.2 in the second.
        let h = 1e-3;
        let t = grid(10.0, h);
        let r: Vec<f64> = t
            .iter()
            .map(|&t| if t < 5.0 { 2.0 } else { -2.0 })
            .collect();
        let y: Vec<f64> = t
            .iter()
            .zip(&r)
            .map(|(&t, r)| r + if t < 5.0 { 0.01 } else { 0.2 })
            .collect();
        let mut y0 = y.clone();
        y0[0] = 0.0; // starts from rest at 0
        let m = axis_metrics(&t, &y0, &r, MIN_SEGMENT_S);
        assert_eq!(m.segments.len(), 2);
        let (s1, s2) = (&m.segments[0], &m.segments[1]);
        assert_eq!((s1.from, s1.to, s1.start_s, s1.end_s), (0.0, 2.0, 0.0, 5.0));
        assert_eq!(
            (s2.from, s2.to, s2.start_s, s2.end_s),
            (2.0, -2.0, 5.0, 10.0)
        );
        assert!(close(s1.steady_state_error_pct, 100.0 * 0.01 / 2.0, 1e-9));
        assert!(close(s2.steady_state_error_pct, 100.0 * 0.2 / 4.0, 1e-9));
        // First segment: offset 0.01 is inside 2 % of 2 (0.04) after the first sample.
        assert!(close(s1.settling_time_s, h, 1e-12));
        assert!(s1.settled);
        // Second segment: 0.2 > 2 % of 4 (0.08) until the end: never settles.
        assert!(!s2.settled);
        assert!(close(s2.settling_time_s, 5.0, 1e-12));
        // A downward step overshoots when y goes below the target: here y is above, so 0.
        assert_eq!(s2.overshoot_pct, 0.0);
        assert!(close(s1.overshoot_pct, 100.0 * 0.01 / 2.0, 1e-9));
        // Run figures are the worst segment's.
        assert!(close(m.steady_state_error_pct.unwrap(), 5.0, 1e-9));
        assert!(close(m.settling_time_s.unwrap(), 5.0, 1e-12));
        assert!(close(m.overshoot_pct.unwrap(), 0.5, 1e-9));
        // max |e|: the initial offset 2 − 0 of the first sample.
        assert_eq!(m.max_abs_error, Some(2.0));
    }

    #[test]
    fn a_segment_cut_short_by_the_stop_time_is_reported_but_not_counted() {
        // Reference 0 → 1 held for 10 s (y tracks it with an offset of 0.003), then a step to
        // 4 at t = 10 s. Stopping at 10 s leaves the new step one sample; at 11 s one second.
        let h = 1e-3;
        for (stop, min_len) in [(10.0, MIN_SEGMENT_S), (11.0, MIN_SEGMENT_S), (11.0, 0.5)] {
            let t = grid(stop, h);
            let r: Vec<f64> = t
                .iter()
                .map(|&t| if t < 10.0 { 1.0 } else { 4.0 })
                .collect();
            // From rest at 0.
            let y: Vec<f64> = t
                .iter()
                .map(|&t| match t {
                    0.0 => 0.0,
                    t if t < 10.0 => 1.003,
                    t => 1.003 + 0.1 * (t - 10.0),
                })
                .collect();
            let m = axis_metrics(&t, &y, &r, min_len);
            assert_eq!(m.segments.len(), 2);
            let last = &m.segments[1];
            let cut = stop - 10.0 < min_len;
            assert_eq!(last.too_short, cut, "stop {stop}, minimum {min_len}");
            assert!(!m.segments[0].too_short);
            if cut {
                // Only the settled first segment counts: 0.3 % error, max |e| 1 at t = 0.
                assert!(close(m.steady_state_error_pct.unwrap(), 0.3, 1e-9));
                assert_eq!(m.max_abs_error, Some(1.0));
                assert!(
                    last.steady_state_error_pct > 50.0,
                    "the cut step is still reported"
                );
            } else {
                // The second step counts: |e| = 3 − 0.1 τ, mean over its last second ~ 2.95.
                let want = 100.0 * (3.0 - 0.1 * 0.5 - 0.003) / 3.0;
                let got = m.steady_state_error_pct.unwrap();
                assert!(close(got, want, 0.01), "{got} vs {want}");
                assert!(close(m.max_abs_error.unwrap(), 2.997, 1e-12));
            }
        }
        // Nothing long enough to assess: the figures are absent, not zero.
        let t = grid(1.0, h);
        let r = vec![1.0; t.len()];
        let m = axis_metrics(&t, &vec![0.5; t.len()], &r, MIN_SEGMENT_S);
        assert!(m.segments[0].too_short);
        assert_eq!(
            (
                m.max_abs_error,
                m.overshoot_pct,
                m.settling_time_s,
                m.steady_state_error_pct
            ),
            (None, None, None, None)
        );
        assert!((m.iae - 0.5).abs() < 1e-12, "IAE still covers the run");
        let json = serde_json::to_value(&m).unwrap();
        assert!(json["steady_state_error_pct"].is_null());
        assert_eq!(json["segments"][0]["too_short"], true);
    }

    #[test]
    fn a_ramped_reference_is_one_segment_without_step_figures() {
        // r ramps from 0 to 1 over 5 s (a two-row input file read linearly), then holds 1 to
        // 10 s; y follows the ramp exactly and holds 0.01 above 1. Sampled at 1 ms, every sample
        // of the ramp is a change: one ramp segment, then a hold whose step is the whole ramp.
        let h = 1e-3;
        let t = grid(10.0, h);
        let r: Vec<f64> = t.iter().map(|&t| (t / 5.0).min(1.0)).collect();
        let y: Vec<f64> = t
            .iter()
            .zip(&r)
            .map(|(&t, &r)| if t <= 5.0 { r } else { r + 0.01 })
            .collect();
        let m = axis_metrics(&t, &y, &r, MIN_SEGMENT_S);
        assert!(!m.reference_piecewise_constant);
        assert_eq!(
            m.segments.len(),
            2,
            "{:?}",
            &m.segments[..3.min(m.segments.len())]
        );
        let (ramp, hold) = (&m.segments[0], &m.segments[1]);
        assert!(ramp.ramp && !ramp.too_short && !ramp.settled);
        assert_eq!((ramp.start_s, ramp.from, ramp.to), (0.0, 0.0, 1.0));
        // The first sample on the held value after the ramp (t = 5 s reaches 1) opens the hold.
        assert!(close(ramp.end_s, 5.0 + h, 1e-9), "{}", ramp.end_s);
        assert_eq!(
            (
                ramp.overshoot_pct,
                ramp.settling_time_s,
                ramp.steady_state_error_pct
            ),
            (0.0, 0.0, 0.0)
        );
        assert!(!hold.ramp && hold.start_s == ramp.end_s && hold.end_s == 10.0);
        assert_eq!((hold.from, hold.to), (0.0, 1.0));
        // 0.01 above the target of a step of 1: 1 % overshoot and steady-state error, inside
        // the 2 % band throughout.
        assert!(close(m.overshoot_pct.unwrap(), 1.0, 1e-9));
        assert!(close(m.steady_state_error_pct.unwrap(), 1.0, 1e-9));
        assert_eq!(m.settling_time_s, Some(0.0));
        assert!(close(m.max_abs_error.unwrap(), 0.01, 1e-12));
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(json["reference_piecewise_constant"], false);
        assert_eq!(json["segments"][0]["ramp"], true);
        assert!(json["segments"][1].get("ramp").is_none());

        // A ramp over the whole run: no step figures at all, tracking figures still.
        let t = grid(3.0, h);
        let r: Vec<f64> = t.iter().map(|&t| -0.35 + 0.1 * t).collect();
        let y: Vec<f64> = r.iter().map(|r| r - 0.02).collect();
        let m = axis_metrics(&t, &y, &r, MIN_SEGMENT_S);
        assert_eq!(m.segments.len(), 1);
        assert!(m.segments[0].ramp && !m.reference_piecewise_constant);
        assert_eq!(
            (m.overshoot_pct, m.settling_time_s, m.steady_state_error_pct),
            (None, None, None)
        );
        assert!(close(m.max_abs_error.unwrap(), 0.02, 1e-12));
        assert!(close(m.iae, 0.02 * 3.0, 1e-12));

        // Steps stay steps: the paper's kind of reference is piecewise constant.
        let t = grid(10.0, h);
        let r: Vec<f64> = t.iter().map(|&t| if t < 5.0 { 1.0 } else { 2.0 }).collect();
        let m = axis_metrics(&t, &r, &r, MIN_SEGMENT_S);
        assert!(m.reference_piecewise_constant && m.segments.iter().all(|g| !g.ramp));
        assert_eq!(m.segments.len(), 2);
        // An old metrics.json, without the field, had step references only.
        let mut old = serde_json::to_value(&m).unwrap();
        old.as_object_mut()
            .unwrap()
            .remove("reference_piecewise_constant");
        let back: AxisMetrics = serde_json::from_value(old).unwrap();
        assert!(back.reference_piecewise_constant);
    }

    #[test]
    fn motor_effort_and_strain_of_a_sine() {
        // u = sin t over one period: ∫u² = π, ∫|du/dt| = ∫|cos t| = 4.
        let t = grid(2.0 * PI, 2.0 * PI / 100_000.0);
        let u: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let m = motor_metrics(&t, &u);
        assert!(close(m.effort, PI, 1e-6), "effort {}", m.effort);
        assert!(close(m.strain, 4.0, 1e-6), "strain {}", m.strain);
    }

    #[test]
    fn empty_and_flat_inputs_do_not_panic() {
        let m = axis_metrics(&[], &[], &[], MIN_SEGMENT_S);
        assert_eq!(m.iae, 0.0);
        assert!(m.segments.is_empty());
        assert_eq!(m.max_abs_error, None);
        // A flat reference has no step: no transient figures, but max |e| of the regulation.
        let t = grid(3.0, 0.1);
        let flat = vec![1.0; t.len()];
        let mut y: Vec<f64> = flat.iter().map(|v| v + 0.25).collect();
        y[0] = 1.0; // starts on the reference: the first segment is no step either
        let m = axis_metrics(&t, &y, &flat, MIN_SEGMENT_S);
        assert_eq!(
            (m.overshoot_pct, m.settling_time_s, m.steady_state_error_pct),
            (None, None, None)
        );
        assert_eq!(m.max_abs_error, Some(0.25));
        let s = &m.segments[0];
        assert_eq!((s.overshoot_pct, s.steady_state_error_pct), (0.0, 0.0));
        assert!(s.overshoot_pct.is_finite() && s.settling_time_s.is_finite());
    }

    #[test]
    fn a_figure_that_overflows_from_finite_samples_is_named() {
        let t = grid(3.0, 0.1);
        let doc = |y: f64, u: f64| {
            let (ys, us, r) = (vec![y; t.len()], vec![u; t.len()], vec![0.0; t.len()]);
            RunMetrics {
                scenario: "s".into(),
                mode: "m".into(),
                stop_time: 3.0,
                step: 0.1,
                wall_time_s: 0.0,
                axes: BTreeMap::from([("x".to_string(), axis_metrics(&t, &ys, &r, MIN_SEGMENT_S))]),
                motors: BTreeMap::from([("u".to_string(), motor_metrics(&t, &us))]),
                error: None,
                note: None,
                provenance: None,
            }
        };
        assert_eq!(doc(1.0, 1.0).non_finite_figure(), None);
        // |e| = 1e200 integrates to 3e200, e² to 3e400: beyond any number, JSON would say null.
        let big = doc(1e200, 1.0);
        assert!((big.axes["x"].iae - 3e200).abs() < 1e-12 * 3e200);
        assert_eq!(
            big.non_finite_figure().as_deref(),
            Some("ise of axis 'x' is inf")
        );
        assert_eq!(
            doc(1.0, 1e160).non_finite_figure().as_deref(),
            Some("effort of motor 'u' is inf")
        );
    }

    #[test]
    fn json_has_the_fixed_keys() {
        // A unit step the output never follows: every figure has a segment to come from.
        let t = grid(3.0, 0.1);
        let z = vec![0.0; t.len()];
        let one = vec![1.0; t.len()];
        let mut axes = BTreeMap::new();
        axes.insert("psi".to_string(), axis_metrics(&t, &z, &one, MIN_SEGMENT_S));
        let mut motors = BTreeMap::new();
        motors.insert("u1".to_string(), motor_metrics(&t, &z));
        let doc = RunMetrics {
            scenario: "paper".into(),
            mode: "dob".into(),
            stop_time: 1.0,
            step: 0.1,
            wall_time_s: 0.5,
            axes,
            motors,
            error: None,
            note: None,
            provenance: None,
        };
        let v: serde_json::Value = serde_json::to_value(&doc).unwrap();
        for k in [
            "scenario",
            "mode",
            "stop_time",
            "step",
            "wall_time_s",
            "axes",
            "motors",
        ] {
            assert!(v.get(k).is_some(), "missing {k}");
        }
        assert!(v.get("error").is_none());
        for k in [
            "iae",
            "ise",
            "max_abs_error",
            "overshoot_pct",
            "settling_time_s",
            "steady_state_error_pct",
        ] {
            assert!(v["axes"]["psi"][k].is_number(), "missing axes.psi.{k}");
        }
        // |e| = 1 throughout 3 s: IAE 3, ISE 3, max 1, 100 % steady-state error, unsettled.
        let psi = &v["axes"]["psi"];
        assert!((psi["iae"].as_f64().unwrap() - 3.0).abs() < 1e-12);
        assert!((psi["ise"].as_f64().unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(psi["max_abs_error"], 1.0);
        assert_eq!(psi["steady_state_error_pct"], 100.0);
        assert_eq!(psi["settling_time_s"], 3.0);
        assert!(v["motors"]["u1"]["effort"].is_number() && v["motors"]["u1"]["strain"].is_number());
    }
}
