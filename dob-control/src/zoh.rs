//! Exact zero-order-hold discretisation shared by every linear block.
//!
//! For ẋ = A x + B u with u held constant over one period Ts, the exact update is
//! x⁺ = Φ x + Γ u with `exp([[A, B], [0, 0]] Ts) = [[Φ, Γ], [0, I]]` (Van Loan). One
//! matrix exponential gives both, without inverting A (which is singular for integrators).

use nalgebra::DMatrix;

/// Discrete pair (Φ, Γ) of a continuous system (A, B) under ZOH at period `ts`.
pub(crate) fn discretize(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ts: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * ts));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * ts));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_lag_matches_closed_form() {
        // ẋ = −x/τ + u/τ: Φ = e^{−Ts/τ}, Γ = 1 − e^{−Ts/τ}.
        let tau = 0.3;
        let ts = 0.01;
        let (phi, gam) = discretize(
            &DMatrix::from_element(1, 1, -1.0 / tau),
            &DMatrix::from_element(1, 1, 1.0 / tau),
            ts,
        );
        let expect = (-ts / tau).exp();
        assert!((phi[(0, 0)] - expect).abs() < 1e-14);
        assert!((gam[(0, 0)] - (1.0 - expect)).abs() < 1e-14);
    }

    #[test]
    fn double_integrator_matches_closed_form() {
        // ẍ = u: Φ = [[1, Ts], [0, 1]], Γ = [Ts²/2, Ts].
        let ts = 0.05;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (phi, gam) = discretize(&a, &b, ts);
        let want_phi = [1.0, ts, 0.0, 1.0];
        for (i, w) in want_phi.iter().enumerate() {
            assert!((phi[(i / 2, i % 2)] - w).abs() < 1e-14);
        }
        assert!((gam[(0, 0)] - ts * ts / 2.0).abs() < 1e-14);
        assert!((gam[(1, 0)] - ts).abs() < 1e-14);
    }
}
