//! Model of the motor lag ω = u / (T s + 1)², used to tell the observer which torque the
//! propeller really produced.
//!
//! The observer attributes everything it cannot explain to disturbance. Fed with
//! prop(u_sat) directly (the paper), it sees the motor lag as a fast "disturbance" and its
//! estimate fights the lag; fed with prop(ω̂) from this model, the nominal loop no longer
//! depends on the observer poles, so they can be fast. `T = 0` recovers the paper's input.
//! The output is the exact average of ω̂ over the coming sample (the observer holds τ over
//! the sample), computed with an integrator state appended to the ZOH discretisation.

use crate::zoh::discretize;
use nalgebra::DMatrix;

/// Second-order motor model, critically damped with time constant T.
#[derive(Debug, Clone)]
pub struct MotorModel {
    /// None for T = 0 (pass-through).
    disc: Option<Disc>,
    /// (ω̂, ω̂̇).
    x: [f64; 2],
}

#[derive(Debug, Clone)]
struct Disc {
    phi: [[f64; 2]; 2],
    gamma: [f64; 2],
    /// Row of the integral state: average = (avg_x · x + avg_u · u).
    avg_x: [f64; 2],
    avg_u: f64,
}

impl MotorModel {
    /// Model with time constant `t` \[s\] at period `ts` \[s\]; the motor starts at rest.
    pub fn new(t: f64, ts: f64) -> Self {
        if t <= 0.0 {
            return Self {
                disc: None,
                x: [0.0; 2],
            };
        }
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[0.0, 1.0, 0.0, -1.0 / (t * t), -2.0 / t, 0.0, 1.0, 0.0, 0.0],
        );
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 1.0 / (t * t), 0.0]);
        let (phi, gamma) = discretize(&a, &b, ts);
        Self {
            disc: Some(Disc {
                phi: [[phi[(0, 0)], phi[(0, 1)]], [phi[(1, 0)], phi[(1, 1)]]],
                gamma: [gamma[(0, 0)], gamma[(1, 0)]],
                avg_x: [phi[(2, 0)] / ts, phi[(2, 1)] / ts],
                avg_u: gamma[(2, 0)] / ts,
            }),
            x: [0.0; 2],
        }
    }

    /// Motor at steady speed `omega`.
    pub fn initialize(&mut self, omega: f64) {
        self.x = [omega, 0.0];
    }

    /// Average speed over the coming sample when `u` is held; then advances the model.
    pub fn step(&mut self, u: f64) -> f64 {
        match &self.disc {
            None => u,
            Some(d) => {
                let avg = d.avg_x[0] * self.x[0] + d.avg_x[1] * self.x[1] + d.avg_u * u;
                let w = d.phi[0][0] * self.x[0] + d.phi[0][1] * self.x[1] + d.gamma[0] * u;
                let wd = d.phi[1][0] * self.x[0] + d.phi[1][1] * self.x[1] + d.gamma[1] * u;
                self.x = [w, wd];
                avg
            }
        }
    }

    /// Internal state (ω̂, ω̂̇).
    pub fn state(&self) -> [f64; 2] {
        self.x
    }

    /// Restore a state saved by [`Self::state`].
    pub fn set_state(&mut self, s: [f64; 2]) {
        self.x = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_is_critically_damped_lag() {
        // ω(t) = 1 − e^{−t/T}(1 + t/T) for a unit step from rest.
        let (t, ts) = (0.25, 1e-3);
        let mut m = MotorModel::new(t, ts);
        for k in 0..2000 {
            m.step(1.0);
            let tt = (k + 1) as f64 * ts;
            let want = 1.0 - (-tt / t).exp() * (1.0 + tt / t);
            assert!((m.state()[0] - want).abs() < 1e-10);
        }
    }

    #[test]
    fn average_is_the_integral_over_the_sample() {
        // Average over [0, Ts] of the step response: 1 − (T/Ts)[2 − e^{−Ts/T}(2 + Ts/T)].
        let (t, ts) = (0.1, 0.01);
        let mut m = MotorModel::new(t, ts);
        let avg = m.step(1.0);
        let r = ts / t;
        let want = 1.0 - (2.0 - (-r).exp() * (2.0 + r)) / r;
        assert!((avg - want).abs() < 1e-12, "{avg} vs {want}");
    }

    #[test]
    fn zero_time_constant_passes_through() {
        let mut m = MotorModel::new(0.0, 1e-3);
        assert_eq!(m.step(0.37), 0.37);
    }
}
