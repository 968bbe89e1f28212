//! Reference prefilter: a critically damped third-order filter ω³/(s + ω)³ per axis.
//!
//! It turns a step reference into a smooth y_ref with continuous ẏ_ref and ÿ_ref, so the
//! feed-forward ÿ_ref of eq. 24 never becomes an impulse and the error e = q − y_ref never
//! jumps. States are (y, ẏ, ÿ); the reference is held over a sample and the update is
//! exact. A step of size Δ peaks at ÿ = 0.2306·ω²·Δ (at t = (2 − √2)/ω) and ẏ = 0.2707·ω·Δ.

use crate::zoh::discretize;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Shaped reference: position, velocity and acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapedReference {
    pub y: f64,
    pub yd: f64,
    pub ydd: f64,
}

/// Third-order reference filter; `omega <= 0` passes the reference through unfiltered
/// (the paper's raw steps, with ẏ_ref = ÿ_ref = 0).
#[derive(Debug, Clone)]
pub struct Prefilter {
    bypass: bool,
    phi: Matrix3<f64>,
    gamma: Vector3<f64>,
    x: Vector3<f64>,
}

impl Prefilter {
    /// Filter with bandwidth `omega` [rad/s] sampled at `ts` \[s\].
    pub fn new(omega: f64, ts: f64) -> Self {
        if omega <= 0.0 {
            return Self {
                bypass: true,
                phi: Matrix3::identity(),
                gamma: Vector3::zeros(),
                x: Vector3::zeros(),
            };
        }
        let w = omega;
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                1.0,
                -w * w * w,
                -3.0 * w * w,
                -3.0 * w,
            ],
        );
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, w * w * w]);
        let (phi, gamma) = discretize(&a, &b, ts);
        Self {
            bypass: false,
            phi: Matrix3::from_iterator(phi.iter().copied()),
            gamma: Vector3::from_iterator(gamma.iter().copied()),
            x: Vector3::zeros(),
        }
    }

    /// Rest at `y0` (bumpless start from the first measurement).
    pub fn initialize(&mut self, y0: f64) {
        self.x = Vector3::new(y0, 0.0, 0.0);
    }

    /// Output at the current sample given the current raw reference `r`.
    pub fn output(&self, r: f64) -> ShapedReference {
        if self.bypass {
            ShapedReference {
                y: r,
                yd: 0.0,
                ydd: 0.0,
            }
        } else {
            ShapedReference {
                y: self.x[0],
                yd: self.x[1],
                ydd: self.x[2],
            }
        }
    }

    /// Advance one period with `r` held.
    pub fn update(&mut self, r: f64) {
        if !self.bypass {
            self.x = self.phi * self.x + self.gamma * r;
        }
    }

    /// Internal state (y, ẏ, ÿ).
    pub fn state(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }

    /// Restore a state saved by [`Self::state`].
    pub fn set_state(&mut self, s: [f64; 3]) {
        self.x = Vector3::new(s[0], s[1], s[2]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_matches_analytic_triple_pole() {
        // y(t) = Δ [1 − e^{−ωt}(1 + ωt + (ωt)²/2)], ẏ = Δ ω e^{−ωt} (ωt)²/2,
        // ÿ = Δ ω² e^{−ωt} (ωt − (ωt)²/2), starting at rest at y0.
        let (w, ts, y0, r) = (3.0, 1e-3, -0.785, -0.349);
        let d = r - y0;
        let mut f = Prefilter::new(w, ts);
        f.initialize(y0);
        for k in 0..5000 {
            let x = w * k as f64 * ts;
            let e = (-x).exp();
            let s = f.output(r);
            assert!((s.y - (y0 + d * (1.0 - e * (1.0 + x + x * x / 2.0)))).abs() < 1e-10);
            assert!((s.yd - d * w * e * x * x / 2.0).abs() < 1e-9);
            assert!((s.ydd - d * w * w * e * (x - x * x / 2.0)).abs() < 1e-8);
            f.update(r);
        }
    }

    #[test]
    fn step_gives_no_jump_and_bounded_acceleration() {
        let (w, ts) = (2.0, 1e-3);
        let mut f = Prefilter::new(w, ts);
        f.initialize(0.0);
        let mut peak = 0.0_f64;
        let mut prev = f.output(1.0);
        for _ in 0..10_000 {
            f.update(1.0);
            let s = f.output(1.0);
            assert!(
                (s.ydd - prev.ydd).abs() < w * w * w * ts * 1.01,
                "acceleration must be continuous"
            );
            peak = peak.max(s.ydd.abs());
            prev = s;
        }
        assert!((peak - 0.2306 * w * w).abs() < 0.001 * w * w);
        assert!((prev.y - 1.0).abs() < 1e-6);
    }

    #[test]
    fn bypass_passes_reference() {
        let mut f = Prefilter::new(0.0, 1e-3);
        f.initialize(5.0);
        f.update(1.0);
        assert_eq!(
            f.output(1.0),
            ShapedReference {
                y: 1.0,
                yd: 0.0,
                ydd: 0.0
            }
        );
    }
}
