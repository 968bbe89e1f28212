//! Classical PID baseline with torque output.
//!
//! τ = −(K_p e + K_i ∫e dt + K_d v̂), e = q − y_ref, derivative on the filtered measured
//! velocity (no derivative kick from reference steps). The output is a torque, turned into a
//! motor command by the same inverse propeller map as the DOB law, so both baselines differ
//! only in the control law. Anti-windup by conditional integration: while the actuator is
//! saturated the integral is frozen if integrating would push further into saturation.

/// PID gains in torque units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// [N·m/rad]
    pub kp: f64,
    /// [N·m/(rad·s)]
    pub ki: f64,
    /// [N·m·s/rad]
    pub kd: f64,
}

/// PID state: the error integral.
#[derive(Debug, Clone, Default)]
pub struct Pid {
    integral: f64,
}

impl Pid {
    /// Torque demand from error `e` and measured velocity `v`.
    pub fn output(&self, g: &PidGains, e: f64, v: f64) -> f64 {
        -(g.kp * e + g.ki * self.integral + g.kd * v)
    }

    /// Integrate `e` over `ts` unless that deepens a saturation. `excess` is the demanded
    /// minus the applied torque (> 0: demand above the upper limit, < 0: below the lower).
    pub fn integrate(&mut self, g: &PidGains, e: f64, ts: f64, excess: f64) {
        // The integral enters with −K_i: integrating e moves τ in the direction of −K_i e.
        let dir = -g.ki * e;
        let blocked = (excess > 0.0 && dir > 0.0) || (excess < 0.0 && dir < 0.0);
        if !blocked {
            self.integral += e * ts;
        }
    }

    /// Clear the integral.
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// Internal state (the integral).
    pub fn state(&self) -> f64 {
        self.integral
    }

    /// Restore a state saved by [`Self::state`].
    pub fn set_state(&mut self, x: f64) {
        self.integral = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: PidGains = PidGains {
        kp: 2.0,
        ki: 0.5,
        kd: 0.1,
    };

    #[test]
    fn output_is_the_textbook_sum() {
        let mut p = Pid::default();
        p.integrate(&G, 0.2, 1.0, 0.0);
        assert!((p.output(&G, 0.1, -0.3) - -(0.2 + 0.5 * 0.2 - 0.03)).abs() < 1e-15);
    }

    #[test]
    fn conditional_integration_stops_windup() {
        let mut p = Pid::default();
        // Demand above the upper limit and e < 0 (wants more torque): frozen.
        for _ in 0..1000 {
            p.integrate(&G, -0.5, 0.01, 0.3);
        }
        assert_eq!(p.state(), 0.0);
        // Error reverses: integrating now leaves saturation, so it is allowed.
        p.integrate(&G, 0.5, 0.01, 0.3);
        assert!((p.state() - 0.005).abs() < 1e-15);
        // Lower saturation and e > 0 (wants less torque): frozen.
        p.integrate(&G, 0.5, 0.01, -0.1);
        assert!((p.state() - 0.005).abs() < 1e-15);
    }

    #[test]
    fn integral_removes_constant_load_on_a_mass() {
        // m ẍ = τ − d: PID with a constant d must reach e = 0 (integral action).
        let (m, d, ts) = (0.005, 0.03, 1e-3);
        let g = PidGains {
            kp: m * 27.0,
            ki: m * 27.0,
            kd: m * 9.0,
        }; // (s + 3)³
        let mut p = Pid::default();
        let (mut x, mut v) = (0.0, 0.0);
        for _ in 0..20_000 {
            let tau = p.output(&g, x, v);
            p.integrate(&g, x, ts, 0.0);
            let acc = (tau - d) / m;
            x += v * ts + 0.5 * acc * ts * ts;
            v += acc * ts;
        }
        assert!(x.abs() < 1e-6, "{x}");
    }
}
