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
}

/// Per-axis figures; the transient ones are the worst segment's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisMetrics {
    pub iae: f64,
    pub ise: f64,
    pub max_abs_error: f64,
    pub overshoot_pct: f64,
    pub settling_time_s: f64,
    pub steady_state_error_pct: f64,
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
/// error is e = y − r.
pub fn axis_metrics(t: &[f64], y: &[f64], r: &[f64]) -> AxisMetrics {
    let n = t.len().min(y.len()).min(r.len());
    let (t, y, r) = (&t[..n], &y[..n], &r[..n]);
    let e: Vec<f64> = y.iter().zip(r).map(|(y, r)| y - r).collect();
    let abs_e: Vec<f64> = e.iter().map(|v| v.abs()).collect();
    let sq_e: Vec<f64> = e.iter().map(|v| v * v).collect();
    let segments = segments(t, y, r, &abs_e);
    let stepped = || segments.iter().filter(|s| (s.to - s.from).abs() > MIN_STEP);
    let worst = |f: fn(&SegmentMetrics) -> f64| stepped().map(f).fold(0.0, f64::max);
    AxisMetrics {
        iae: trapezoid(t, &abs_e),
        ise: trapezoid(t, &sq_e),
        max_abs_error: abs_e.iter().copied().fold(0.0, f64::max),
        overshoot_pct: worst(|s| s.overshoot_pct),
        settling_time_s: worst(|s| s.settling_time_s),
        steady_state_error_pct: worst(|s| s.steady_state_error_pct),
        segments,
    }
}

fn segments(t: &[f64], y: &[f64], r: &[f64], abs_e: &[f64]) -> Vec<SegmentMetrics> {
    let n = t.len();
    if n == 0 {
        return Vec::new();
    }
    let mut starts: Vec<usize> = vec![0];
    starts.extend((1..n).filter(|&i| r[i] != r[i - 1]));
    let mut out = Vec::with_capacity(starts.len());
    for (k, &a) in starts.iter().enumerate() {
        // Samples [a, b); the last segment keeps the final sample.
        let b = starts.get(k + 1).copied().unwrap_or(n);
        let end_s = if b < n { t[b] } else { t[n - 1] };
        let from = if k == 0 { y[0] } else { r[a - 1] };
        out.push(segment(t, y, abs_e, a, b, from, r[a], end_s));
    }
    out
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
        let m = axis_metrics(&t, &y, &r);
        assert!(close(m.iae, amp * tau, 1e-6), "iae {}", m.iae);
        assert!(close(m.ise, amp * amp * tau / 2.0, 1e-6), "ise {}", m.ise);
        assert!(close(m.max_abs_error, amp, 1e-12));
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
        let m = axis_metrics(&t, &y, &r);
        let want_os = 100.0 * (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            close(m.overshoot_pct, want_os, 1e-3),
            "overshoot {} vs {want_os}",
            m.overshoot_pct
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
        assert!(
            close(m.settling_time_s, t_last, 2.0 * h),
            "settling {} vs {t_last}",
            m.settling_time_s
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
        let m = axis_metrics(&t, &y0, &r);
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
        assert!(close(m.steady_state_error_pct, 5.0, 1e-9));
        assert!(close(m.settling_time_s, 5.0, 1e-12));
        assert!(close(m.overshoot_pct, 0.5, 1e-9));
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
        let m = axis_metrics(&[], &[], &[]);
        assert_eq!(m.iae, 0.0);
        assert!(m.segments.is_empty());
        let t = grid(1.0, 0.1);
        let flat = vec![1.0; t.len()];
        let m = axis_metrics(&t, &flat, &flat);
        assert_eq!(
            (m.overshoot_pct, m.settling_time_s, m.steady_state_error_pct),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn json_has_the_fixed_keys() {
        let t = grid(1.0, 0.1);
        let z = vec![0.0; t.len()];
        let mut axes = BTreeMap::new();
        axes.insert("psi".to_string(), axis_metrics(&t, &z, &z));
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
        assert!(v["motors"]["u1"]["effort"].is_number() && v["motors"]["u1"]["strain"].is_number());
    }
}
