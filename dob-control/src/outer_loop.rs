//! Outer loop of the paper (eq. 24): desired acceleration of a double integrator.
//!
//! q̈_des = ÿ_ref − (k1 + k) ė − k k1 e with e = q − y_ref. If the inner loop makes the axis
//! behave as q̈ = q̈_des, the error obeys ë + (k + k1) ė + k k1 e = 0: poles −k and −k1
//! (σ = ė + k1 e decays with rate k, eqs. 15–22).

/// Desired acceleration [rad/s²] from the error `e`, its rate `e_dot` and the reference
/// acceleration `ydd_ref`.
pub fn desired_acceleration(k: f64, k1: f64, e: f64, e_dot: f64, ydd_ref: f64) -> f64 {
    ydd_ref - (k1 + k) * e_dot - k * k1 * e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_decays_with_poles_minus_k_and_minus_k1() {
        // Ideal double integrator q̈ = q̈_des (perfect cancellation), reference at 0, exact
        // ZOH integration at 1 ms, velocity known. Analytic error for e(0) = e0, ė(0) = 0:
        // e(t) = e0 (k1 e^{−k t} − k e^{−k1 t}) / (k1 − k).
        let (k, k1, ts, e0) = (3.0, 4.0, 1e-4, 0.4);
        let (mut q, mut v) = (e0, 0.0);
        for i in 0..=30_000 {
            let t = i as f64 * ts;
            let want = e0 * (k1 * (-k * t).exp() - k * (-k1 * t).exp()) / (k1 - k);
            assert!((q - want).abs() < 2e-3 * e0, "t={t}: {q} vs {want}");
            let acc = desired_acceleration(k, k1, q, v, 0.0);
            q += v * ts + 0.5 * acc * ts * ts;
            v += acc * ts;
        }
    }

    #[test]
    fn reference_acceleration_is_fed_forward() {
        assert_eq!(desired_acceleration(4.0, 6.0, 0.0, 0.0, 1.25), 1.25);
        assert!((desired_acceleration(4.0, 6.0, 0.1, 0.0, 0.0) - -2.4).abs() < 1e-15);
        assert!((desired_acceleration(4.0, 6.0, 0.0, 0.1, 0.0) - -1.0).abs() < 1e-15);
    }
}
