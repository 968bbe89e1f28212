//! The master's real scenario and its metric definitions, reproduced without FMUs.
//!
//! Scenario (hil-runner `scenario::paper`): plant at rest on the lower stop (ψ = −45°,
//! φ = 0); references ψ_ref −20°, 10°, −30°, 0° and φ_ref 45°, −45°, 20°, 0° from t = 0,
//! 15, 30, 45 s; disturbance torques d_ψ = 0.01 N·m from 37 s and d_φ = 0.005 N·m from
//! 52 s; 60 s at 1 ms. Gauss–Seidel, controller first: the command computed from the
//! measurement at t is held over [t, t + h); one row is recorded at t = 0 and after every
//! step (60 001 rows).
//!
//! Metrics (hil-runner `metrics.rs`, docs/design.md §5): a segment starts at every sample where the
//! reference changes and at the first sample; its step runs from the previous reference (the
//! first segment: from the output at t = 0) to the new one. Steady-state error = mean |y − r|
//! over the segment's last second as % of the step, overshoot = largest excursion beyond the
//! new reference as % of the step, IAE = ∫|y − r| dt by the trapezoidal rule.

#![allow(dead_code)]

use ce150_physics::{Params, Plant};
use dob_control::{Controller, ControllerParams, Measurements};

pub const TS: f64 = 1e-3;
pub const STOP: f64 = 60.0;
const STEPS_AT: [f64; 4] = [0.0, 15.0, 30.0, 45.0];
const PSI_REF_DEG: [f64; 4] = [-20.0, 10.0, -30.0, 0.0];
const PHI_REF_DEG: [f64; 4] = [45.0, -45.0, 20.0, 0.0];

/// Piecewise-constant table value at `t` (the value of the last breakpoint at or before t).
fn table(times: &[f64], values: &[f64], t: f64) -> f64 {
    let next = times.partition_point(|&ti| ti <= t);
    values[next.saturating_sub(1)]
}

pub fn psi_ref(t: f64) -> f64 {
    table(&STEPS_AT, &PSI_REF_DEG, t).to_radians()
}

pub fn phi_ref(t: f64) -> f64 {
    table(&STEPS_AT, &PHI_REF_DEG, t).to_radians()
}

pub fn d_psi(t: f64) -> f64 {
    table(&[0.0, 37.0], &[0.0, 0.01], t)
}

pub fn d_phi(t: f64) -> f64 {
    table(&[0.0, 52.0], &[0.0, 0.005], t)
}

/// Recorded trace, one row per communication point.
#[derive(Debug, Default)]
pub struct Trace {
    pub t: Vec<f64>,
    pub psi: Vec<f64>,
    pub phi: Vec<f64>,
    pub psi_ref: Vec<f64>,
    pub phi_ref: Vec<f64>,
    pub u1: Vec<f64>,
    pub u2: Vec<f64>,
    /// Controller outputs of each sample (the last row repeats the last sample).
    pub out: Vec<dob_control::ControlOutput>,
    /// Plant signals of each row.
    pub plant: Vec<ce150_physics::Outputs>,
}

/// Runs the scenario with controller `c` on a plant with parameters `plant`.
pub fn simulate(c: ControllerParams, plant: Params) -> Trace {
    let mut law = Controller::new(c).expect("valid controller parameters");
    let mut plant = Plant::new(plant);
    let n = (STOP / TS).round() as usize;
    let mut tr = Trace::default();
    let record =
        |tr: &mut Trace, t: f64, y: &ce150_physics::Outputs, o: &dob_control::ControlOutput| {
            tr.t.push(t);
            tr.psi.push(y.psi);
            tr.phi.push(y.phi);
            tr.psi_ref.push(psi_ref(t));
            tr.phi_ref.push(phi_ref(t));
            tr.u1.push(o.u1);
            tr.u2.push(o.u2);
            tr.out.push(*o);
            tr.plant.push(*y);
        };
    for i in 0..n {
        let t = i as f64 * TS;
        let y = plant.outputs();
        let out = law.sample(&Measurements {
            psi_ref: psi_ref(t),
            phi_ref: phi_ref(t),
            psi: y.psi,
            phi: y.phi,
        });
        assert!(
            out.u1.is_finite() && out.u2.is_finite(),
            "non-finite command at t = {t}"
        );
        record(&mut tr, t, &y, &out);
        plant.inputs.u1 = out.u1;
        plant.inputs.u2 = out.u2;
        plant.inputs.d_psi = d_psi(t);
        plant.inputs.d_phi = d_phi(t);
        plant.step(t, TS).expect("plant step");
    }
    let y = plant.outputs();
    let last = *tr.out.last().expect("at least one sample");
    record(&mut tr, n as f64 * TS, &y, &last);
    tr
}

/// Figures of one reference step.
#[derive(Debug, Clone, Copy)]
pub struct Segment {
    pub start_s: f64,
    pub from: f64,
    pub to: f64,
    pub overshoot_pct: f64,
    pub steady_state_error_pct: f64,
    /// Largest |y − from| against the direction of the step \[rad\] (undershoot).
    pub wrong_way: f64,
}

/// Figures of one axis.
#[derive(Debug, Clone)]
pub struct Axis {
    pub iae: f64,
    pub min: f64,
    pub max: f64,
    pub segments: Vec<Segment>,
}

impl Axis {
    pub fn worst_sse(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| s.steady_state_error_pct)
            .fold(0.0, f64::max)
    }

    pub fn sse(&self) -> Vec<f64> {
        self.segments
            .iter()
            .map(|s| s.steady_state_error_pct)
            .collect()
    }

    pub fn overshoot(&self) -> Vec<f64> {
        self.segments.iter().map(|s| s.overshoot_pct).collect()
    }
}

/// The master's per-axis metrics of output `y` tracking reference `r`.
pub fn axis(t: &[f64], y: &[f64], r: &[f64]) -> Axis {
    let n = t.len();
    let abs_e: Vec<f64> = y.iter().zip(r).map(|(y, r)| (y - r).abs()).collect();
    let iae = t
        .windows(2)
        .zip(abs_e.windows(2))
        .map(|(tw, ew)| 0.5 * (tw[1] - tw[0]) * (ew[0] + ew[1]))
        .sum();
    let mut starts = vec![0];
    starts.extend((1..n).filter(|&i| r[i] != r[i - 1]));
    let mut segments = Vec::new();
    for (k, &a) in starts.iter().enumerate() {
        let b = starts.get(k + 1).copied().unwrap_or(n);
        let end_s = if b < n { t[b] } else { t[n - 1] };
        let from = if k == 0 { y[0] } else { r[a - 1] };
        let to = r[a];
        let size = (to - from).abs();
        let dir = (to - from).signum();
        let peak = y[a..b].iter().map(|v| dir * (v - to)).fold(0.0, f64::max);
        let wrong_way = y[a..b]
            .iter()
            .map(|v| -dir * (v - from))
            .fold(0.0, f64::max);
        let window: Vec<f64> = (a..b)
            .filter(|&i| t[i] >= end_s - 1.0 - 1e-12)
            .map(|i| abs_e[i])
            .collect();
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        segments.push(Segment {
            start_s: t[a],
            from,
            to,
            overshoot_pct: 100.0 * peak / size,
            steady_state_error_pct: 100.0 * mean / size,
            wrong_way,
        });
    }
    let min = y.iter().copied().fold(f64::INFINITY, f64::min);
    let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Axis {
        iae,
        min,
        max,
        segments,
    }
}

/// Both axes' figures of a run.
#[derive(Debug, Clone)]
pub struct Figures {
    pub psi: Axis,
    pub phi: Axis,
}

pub fn figures(tr: &Trace) -> Figures {
    Figures {
        psi: axis(&tr.t, &tr.psi, &tr.psi_ref),
        phi: axis(&tr.t, &tr.phi, &tr.phi_ref),
    }
}

/// Largest azimuth swing against its first step (towards negative φ) \[deg\]: the lift-off
/// kick of the main rotor's reaction.
pub fn liftoff_phi_excursion_deg(f: &Figures) -> f64 {
    f.phi.segments[0].wrong_way.to_degrees()
}

/// One line per axis for test logs.
pub fn summary(name: &str, f: &Figures) -> String {
    let fmt = |v: Vec<f64>| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{name}: psi sse [{}] os [{}] iae {:.4} range [{:.1}, {:.1}]°\n{name}: phi sse [{}] os [{}] iae {:.4} range [{:.1}, {:.1}]°",
        fmt(f.psi.sse()),
        fmt(f.psi.overshoot()),
        f.psi.iae,
        f.psi.min.to_degrees(),
        f.psi.max.to_degrees(),
        fmt(f.phi.sse()),
        fmt(f.phi.overshoot()),
        f.phi.iae,
        f.phi.min.to_degrees(),
        f.phi.max.to_degrees(),
    )
}
