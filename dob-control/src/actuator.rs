//! Propeller characteristic, its inverse, and actuator saturation.
//!
//! In steady state the motor speed equals its input (ω = u, unit DC gain in MU), so the
//! static map τ(u) is the propeller curve and the controller turns a torque demand into a
//! motor command by inverting it.

/// Static propeller characteristic τ = a·u·|u| + b·u (odd) or τ = a·u² + b·u (main rotor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Propeller {
    /// Quadratic coefficient [N·m/MU²].
    pub a: f64,
    /// Linear coefficient [N·m/MU].
    pub b: f64,
    /// Odd extension for reversing rotors (side rotor); the main rotor only runs forward.
    pub odd: bool,
}

impl Propeller {
    /// Main rotor: τ1 = a1 ω² + b1 ω (the plant's literal curve; the inverse never asks ω < 0).
    pub fn main(a: f64, b: f64) -> Self {
        Self { a, b, odd: false }
    }

    /// Side rotor: τ2 = a2 ω|ω| + b2 ω, symmetric for both directions.
    pub fn side(a: f64, b: f64) -> Self {
        Self { a, b, odd: true }
    }

    /// Torque produced at steady speed `u` \[MU\].
    pub fn torque(&self, u: f64) -> f64 {
        if self.odd {
            self.a * u * u.abs() + self.b * u
        } else {
            self.a * u * u + self.b * u
        }
    }

    /// Command that produces torque `tau` in steady state.
    ///
    /// Main rotor: the non-negative root of a u² + b u = τ, and 0 for τ ≤ 0 (it cannot pull).
    /// Side rotor: the odd inverse. Written as 2τ/(b + √(b² + 4aτ)) so that a = 0 or b = 0
    /// need no special case and small τ loses no digits.
    pub fn inverse(&self, tau: f64) -> f64 {
        let positive_root = |t: f64| {
            let den = self.b + (self.b * self.b + 4.0 * self.a * t).sqrt();
            if den > 0.0 { 2.0 * t / den } else { 0.0 }
        };
        if tau >= 0.0 {
            positive_root(tau)
        } else if self.odd {
            -positive_root(-tau)
        } else {
            0.0
        }
    }

    /// Slope dτ/du at `u` (linearisation for loop analysis).
    pub fn slope(&self, u: f64) -> f64 {
        if self.odd {
            2.0 * self.a * u.abs() + self.b
        } else {
            2.0 * self.a * u + self.b
        }
    }
}

/// Clamp a command to the actuator range `[min, max]`.
pub fn saturate(u: f64, min: f64, max: f64) -> f64 {
    u.clamp(min, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAIN: Propeller = Propeller {
        a: 0.047,
        b: 0.089,
        odd: false,
    };
    const SIDE: Propeller = Propeller {
        a: 0.268,
        b: 0.0408,
        odd: true,
    };

    #[test]
    fn main_rotor_round_trip_and_quadratic_formula() {
        for &tau in &[1e-6, 0.01, 0.0502, 0.071, 0.136] {
            let u = MAIN.inverse(tau);
            // Textbook root (−b + √(b² + 4aτ)) / 2a.
            let textbook =
                (-MAIN.b + (MAIN.b * MAIN.b + 4.0 * MAIN.a * tau).sqrt()) / (2.0 * MAIN.a);
            assert!((u - textbook).abs() < 1e-12, "tau {tau}");
            assert!((MAIN.torque(u) - tau).abs() < 1e-14, "tau {tau}");
        }
        assert_eq!(MAIN.inverse(-0.02), 0.0);
        assert_eq!(MAIN.inverse(0.0), 0.0);
    }

    #[test]
    fn design_sanity_values() {
        // docs/design.md §3: u1 ≈ 0.455 holds ψ = −45° (τ_g cos 45°), u1 ≈ 0.605 holds level flight.
        let tau_g = 0.071;
        assert!((MAIN.inverse(tau_g * std::f64::consts::FRAC_1_SQRT_2) - 0.455).abs() < 0.002);
        assert!((MAIN.inverse(tau_g) - 0.605).abs() < 0.002);
    }

    #[test]
    fn side_rotor_is_odd_and_round_trips() {
        for &tau in &[-0.3, -0.02, -1e-5, 0.0, 1e-5, 0.02, 0.3] {
            let u = SIDE.inverse(tau);
            assert!((SIDE.torque(u) - tau).abs() < 1e-14, "tau {tau}");
            assert_eq!(SIDE.inverse(-tau), -u);
        }
        // u2 = −0.3 must pull, not push (the literal a2 u² + b2 u would give +0.012 N·m).
        assert!(SIDE.torque(-0.3) < 0.0);
    }

    #[test]
    fn degenerate_coefficients() {
        let linear = Propeller::side(0.0, 0.5);
        assert!((linear.inverse(0.1) - 0.2).abs() < 1e-15);
        let square = Propeller::main(0.25, 0.0);
        assert!((square.inverse(0.04) - 0.4).abs() < 1e-15);
        assert_eq!(square.inverse(0.0), 0.0);
    }

    #[test]
    fn slope_matches_finite_difference() {
        for p in [MAIN, SIDE] {
            for &u in &[0.1, 0.455, 0.9] {
                let h = 1e-6;
                let fd = (p.torque(u + h) - p.torque(u - h)) / (2.0 * h);
                assert!((p.slope(u) - fd).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn saturation_clamps_both_sides() {
        assert_eq!(saturate(1.7, 0.0, 1.0), 1.0);
        assert_eq!(saturate(-0.2, 0.0, 1.0), 0.0);
        assert_eq!(saturate(0.3, -1.0, 1.0), 0.3);
    }
}
