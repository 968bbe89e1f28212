//! Disturbance observer of the paper (eqs. 25–32), discretised exactly.
//!
//! Model (eq. 12): a_N q̈ + τ_dis = τ, with ϑ = −τ_dis / a_N taken as constant. With
//! z1 = ϑ − l1 q and z2 = q̇ − l2 q the observer is
//!   ż1 = −l1 (z2 + l2 q),   ż2 = z1 − l2 z2 + (l1 − l2²) q + τ / a_N,
//! and τ̂_dis = −a_N (z1 + l1 q) = l1 / (s² + l2 s + l1) · τ_dis (eq. 32). Only q and τ enter,
//! so no velocity measurement is needed. Both inputs are held over a sample (ZOH) and the
//! update uses the exact matrix exponential, so any pole placement is exact at any Ts.

use crate::zoh::discretize;
use nalgebra::{DMatrix, Matrix2, Vector2};

/// Discrete disturbance observer for one axis.
#[derive(Debug, Clone)]
pub struct DisturbanceTorqueObserver {
    l1: f64,
    l2: f64,
    a_n: f64,
    phi: Matrix2<f64>,
    /// Columns: input q, input τ.
    gamma: Matrix2<f64>,
    z: Vector2<f64>,
}

impl DisturbanceTorqueObserver {
    /// Number of state values in [`Self::state`].
    pub const STATE_LEN: usize = 2;

    /// Observer with characteristic polynomial s² + l2 s + l1, nominal inertia `a_n`,
    /// sampled at `ts`; the state starts at zero (call [`Self::initialize`]).
    pub fn new(l1: f64, l2: f64, a_n: f64, ts: f64) -> Self {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, -l1, 1.0, -l2]);
        let b = DMatrix::from_row_slice(2, 2, &[-l1 * l2, 0.0, l1 - l2 * l2, 1.0 / a_n]);
        let (phi, gamma) = discretize(&a, &b, ts);
        Self {
            l1,
            l2,
            a_n,
            phi: Matrix2::from_iterator(phi.iter().copied()),
            gamma: Matrix2::from_iterator(gamma.iter().copied()),
            z: Vector2::zeros(),
        }
    }

    /// Place the observer at rest (q̇ = 0) at position `q` with estimate `tau_dis`.
    pub fn initialize(&mut self, q: f64, tau_dis: f64) {
        let theta = -tau_dis / self.a_n;
        self.z = Vector2::new(theta - self.l1 * q, -self.l2 * q);
    }

    /// Disturbance estimate τ̂_dis at the current sample, given the measured position.
    pub fn estimate(&self, q: f64) -> f64 {
        -self.a_n * (self.z[0] + self.l1 * q)
    }

    /// Velocity estimate q̂̇ = ẑ2 + l2 q (by-product of the observer).
    pub fn velocity(&self, q: f64) -> f64 {
        self.z[1] + self.l2 * q
    }

    /// Advance one period with `q` and the torque `tau` applied during it.
    pub fn update(&mut self, q: f64, tau: f64) {
        self.z = self.phi * self.z + self.gamma * Vector2::new(q, tau);
    }

    /// Hold the estimate while the body rests on an end stop: the stop's reaction is not a
    /// disturbance to learn. Shifts z1 so that τ̂_dis at `q` equals its value at `q_prev`
    /// and sets the velocity estimate to zero; call instead of [`Self::update`].
    pub fn hold(&mut self, q_prev: f64, q: f64) {
        self.z[0] += self.l1 * (q_prev - q);
        self.z[1] = -self.l2 * q;
    }

    /// Internal state (z1, z2).
    pub fn state(&self) -> [f64; 2] {
        [self.z[0], self.z[1]]
    }

    /// Restore the internal state saved by [`Self::state`].
    pub fn set_state(&mut self, s: [f64; 2]) {
        self.z = Vector2::new(s[0], s[1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Analytic unit-step response of l1/(s² + l2 s + l1) with real poles p1 ≠ p2.
    fn step_response(p1: f64, p2: f64, t: f64) -> f64 {
        1.0 + (p2 * (p1 * t).exp() - p1 * (p2 * t).exp()) / (p1 - p2)
    }

    #[test]
    fn tracks_constant_disturbance_like_eq_32() {
        // Ideal double integrator a q̈ = τ − d with a constant d from t = 0 and τ = 0:
        // q = −d t² / (2a). τ̂_dis must follow d · step response of l1/(s² + l2 s + l1),
        // poles −0.5 and −1.2 for l1 = 0.6, l2 = 1.7.
        let (a, d, ts) = (0.005435, 0.03, 1e-3);
        let mut obs = DisturbanceTorqueObserver::new(0.6, 1.7, a, ts);
        obs.initialize(0.0, 0.0);
        let mut worst = 0.0_f64;
        for k in 0..=12_000 {
            let t = k as f64 * ts;
            let q = -d * t * t / (2.0 * a);
            let want = d * step_response(-0.5, -1.2, t);
            worst = worst.max((obs.estimate(q) - want).abs());
            obs.update(q, 0.0);
        }
        assert!(worst <= 0.01 * d, "max deviation {worst} vs 1 % of {d}");
    }

    #[test]
    fn sign_convention_follows_eq_12() {
        // A disturbance opposing the torque (a q̈ + τ_dis = τ) with τ = τ_dis keeps the body
        // at rest; the estimate must converge to +τ_dis (here gravity-like 0.05 N·m).
        let (a, ts) = (0.005435, 1e-3);
        let mut obs = DisturbanceTorqueObserver::new(100.0, 20.0, a, ts);
        obs.initialize(-0.7, 0.0);
        for _ in 0..3000 {
            obs.update(-0.7, 0.05);
        }
        assert!((obs.estimate(-0.7) - 0.05).abs() < 1e-9);
        assert!(obs.velocity(-0.7).abs() < 1e-9);
    }

    #[test]
    fn estimates_velocity_of_a_ramp() {
        // q = v t with no torque and no disturbance: ϑ = 0 and ẑ2 + l2 q → v.
        let (a, ts, v) = (0.002, 1e-3, 0.4);
        let mut obs = DisturbanceTorqueObserver::new(100.0, 20.0, a, ts);
        obs.initialize(0.0, 0.0);
        for k in 0..4000 {
            obs.update(v * k as f64 * ts, 0.0);
        }
        let q = v * 4000.0 * ts;
        // ZOH on q delays the ramp by Ts/2 inside the observer, so ẑ2 = v − l2 v (t − Ts/2)
        // and the estimate reads v (1 + l2 Ts/2).
        let want = v * (1.0 + 20.0 * ts / 2.0);
        assert!(
            (obs.velocity(q) - want).abs() < 1e-4 * v,
            "{}",
            obs.velocity(q)
        );
        assert!(obs.estimate(q).abs() < 1e-4);
    }

    #[test]
    fn hold_keeps_estimate_and_zeroes_velocity() {
        let mut obs = DisturbanceTorqueObserver::new(100.0, 20.0, 0.005, 1e-3);
        obs.initialize(-0.78, 0.02);
        obs.hold(-0.78, -0.781);
        assert!((obs.estimate(-0.781) - 0.02).abs() < 1e-15);
        assert!(obs.velocity(-0.781).abs() < 1e-15);
    }

    #[test]
    fn initialize_sets_estimate_and_state_round_trips() {
        let mut obs = DisturbanceTorqueObserver::new(0.6, 1.7, 0.002, 1e-3);
        obs.initialize(0.3, 0.017);
        assert!((obs.estimate(0.3) - 0.017).abs() < 1e-15);
        let s = obs.state();
        let mut other = DisturbanceTorqueObserver::new(0.6, 1.7, 0.002, 1e-3);
        other.set_state(s);
        assert_eq!(other.estimate(0.3), obs.estimate(0.3));
    }
}
