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
    pub start_s: f64,
    pub end_s: f64,
    /// Value before the step: the previous reference, or the output at the start of the run.
    pub from: f64,
    /// The reference held during the segment.
    pub to: f64,
    pub overshoot_pct: f64,
    /// Time from the segment start until |e| stays within 2 % of the step; the segment's
    /// length when it never does (then `settled` is false).
    pub settling_time_s: f64,
    pub settled: bool,
    pub steady_state_error_pct: f64,
    /// Shorter than the axis's shortest assessable segment (the run stopped before this step
    /// could settle): reported, but left out of the axis figures.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub too_short: bool,
}

/// Per-axis figures. IAE and ISE cover the whole run; the others are taken over the segments
/// long enough to assess (`too_short` false), the transient ones as the worst segment's that
/// has a step. A figure with no segment to take it from is `None` (JSON `null`), never 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisMetrics {
    pub iae: f64,
    pub ise: f64,
    pub max_abs_error: Option<f64>,
    pub overshoot_pct: Option<f64>,
    pub settling_time_s: Option<f64>,
    pub steady_state_error_pct: Option<f64>,
    pub segments: Vec<SegmentMetrics>,
}

/// Per-motor figures: "power consumption" ∫u² dt and "motor strain" ∫|du/dt| dt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotorMetrics {
    pub effort: f64,
    pub strain: f64,
}

/// The `metrics.json` document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    pub scenario: String,
    pub mode: String,
    pub stop_time: f64,
    pub step: f64,
    pub wall_time_s: f64,
    pub axes: BTreeMap<String, AxisMetrics>,
    pub motors: BTreeMap<String, MotorMetrics>,
    /// Set when the run stopped early; the figures then cover the part that ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Set when the run ended normally before its stop time (a unit asked to terminate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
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
    let u2: Vec<f64> = u.iter().map(|v| v * v).collect();
    // ∫|du/dt| dt of a sampled signal is its total variation.
    let strain = u.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    MotorMetrics {
        effort: trapezoid(t, &u2),
        strain,
    }
}

/// Axis figures of an output `y(t)` tracking a piecewise-constant reference `r(t)`.
///
/// Segments start at every sample where `r` changes (and at the first sample); the
/// error is e = y − r. Segments shorter than `min_segment_s` are marked `too_short` and
/// their samples left out of every figure but IAE and ISE.
pub fn axis_metrics(t: &[f64], y: &[f64], r: &[f64], min_segment_s: f64) -> AxisMetrics {
    let n = t.len().min(y.len()).min(r.len());
    let (t, y, r) = (&t[..n], &y[..n], &r[..n]);
    let e: Vec<f64> = y.iter().zip(r).map(|(y, r)| y - r).collect();
    let abs_e: Vec<f64> = e.iter().map(|v| v.abs()).collect();
    let sq_e: Vec<f64> = e.iter().map(|v| v * v).collect();
    let (segments, ranges) = segments(t, y, r, &abs_e, min_segment_s);
    let assessed = || segments.iter().zip(&ranges).filter(|(s, _)| !s.too_short);
    let stepped = || assessed().filter(|(s, _)| (s.to - s.from).abs() > MIN_STEP);
    let worst = |f: fn(&SegmentMetrics) -> f64| stepped().map(|(s, _)| f(s)).reduce(f64::max);
    AxisMetrics {
        iae: trapezoid(t, &abs_e),
        ise: trapezoid(t, &sq_e),
        max_abs_error: assessed()
            .flat_map(|(_, range)| abs_e[range.clone()].iter().copied())
            .reduce(f64::max),
        overshoot_pct: worst(|s| s.overshoot_pct),
        settling_time_s: worst(|s| s.settling_time_s),
        steady_state_error_pct: worst(|s| s.steady_state_error_pct),
        segments,
    }
}

/// The segments and the sample range of each.
fn segments(
    t: &[f64],
    y: &[f64],
    r: &[f64],
    abs_e: &[f64],
    min_segment_s: f64,
) -> (Vec<SegmentMetrics>, Vec<std::ops::Range<usize>>) {
    let n = t.len();
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let mut starts: Vec<usize> = vec![0];
    starts.extend((1..n).filter(|&i| r[i] != r[i - 1]));
    let mut out = Vec::with_capacity(starts.len());
    let mut ranges = Vec::with_capacity(starts.len());
    for (k, &a) in starts.iter().enumerate() {
        // Samples [a, b); the last segment keeps the final sample.
        let b = starts.get(k + 1).copied().unwrap_or(n);
        let end_s = if b < n { t[b] } else { t[n - 1] };
        let from = if k == 0 { y[0] } else { r[a - 1] };
        let mut seg = segment(t, y, abs_e, a, b, from, r[a], end_s);
        // A little slack: a segment of exactly the minimum on a sampled grid still counts.
        seg.too_short = seg.end_s - seg.start_s < min_segment_s * (1.0 - 1e-9);
        out.push(seg);
        ranges.push(a..b);
    }
    (out, ranges)
}

#[allow(clippy::too_many_arguments)]
fn segment(
    t: &[f64],
    y: &[f64],
    abs_e: &[f64],
    a: usize,
    b: usize,
    from: f64,
    to: f64,
    end_s: f64,
) -> SegmentMetrics {
    let step = to - from;
    let size = step.abs();
    let start_s = t[a];
    let mut seg = SegmentMetrics {
        start_s,
        end_s,
        from,
        to,
        overshoot_pct: 0.0,
        settling_time_s: 0.0,
        settled: true,
        steady_state_error_pct: 0.0,
        too_short: false,
    };
    if size <= MIN_STEP {
        return seg;
    }
    let dir = step.signum();
    let peak = y[a..b].iter().map(|v| dir * (v - to)).fold(0.0, f64::max);
    seg.overshoot_pct = 100.0 * peak / size;

    let band = SETTLING_BAND * size;
    match (a..b).rev().find(|&i| abs_e[i] > band) {
        None => seg.settling_time_s = 0.0,
        Some(i) if i + 1 < b => seg.settling_time_s = t[i + 1] - start_s,
        Some(_) => {
            seg.settled = false;
            seg.settling_time_s = end_s - start_s;
        }
    }

    let window: Vec<f64> = (a..b)
        .filter(|&i| t[i] >= end_s - STEADY_STATE_WINDOW_S - 1e-12)
        .map(|i| abs_e[i])
        .collect();
    if !window.is_empty() {
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        seg.steady_state_error_pct = 100.0 * mean / size;
    }
    seg
}

#[cfg(test)]
mod tests {
    use super::*;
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
