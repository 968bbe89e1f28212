//! Known parts of the disturbance, compensated by model instead of by the observer.
//!
//! Elevation: gravity τ_g cos ψ (docs/design.md §3). Without it the observer must learn ≈ 0.05 N·m
//! at lift-off through its slow poles. Azimuth: the main-rotor reaction
//! τ_r = K (T_z s + 1)/(T_p s + 1) u1, driven by the controller's own u1, whose lead
//! K T_z/T_p ≈ 3.6× the static value kicks the azimuth at every u1 change. The observer
//! then only estimates the residual (friction, coupling, model error).

/// Coulomb-friction compensation C·tanh(v_des / (k1 e_band)) with the desired velocity
/// v_des = ẏ_ref − k1 e of the sliding surface σ = ė + k1 e (eq. 15).
///
/// While the axis follows the loop, v_des has the sign of the motion, so the term cancels
/// the sliding friction C·sgn(q̇) for the whole approach (compensating by sgn q̈_des instead
/// brakes with 2C while the loop decelerates, and the axis sticks short of the target).
/// At rest with the reference settled it pushes with C towards the target, so a body stuck
/// with |e| > e_band breaks away at once instead of waiting for the observer to creep out of
/// the stiction band C/(a k k1); inside ±e_band it fades smoothly to 0.
pub fn coulomb(c: f64, v_des: f64, k1: f64, e_band: f64) -> f64 {
    if c == 0.0 {
        return 0.0;
    }
    if e_band <= 0.0 {
        return c * v_des.signum() * f64::from(u8::from(v_des != 0.0));
    }
    c * (v_des / (k1 * e_band)).tanh()
}

/// Nominal gravity torque on the elevation axis, `tau_g · cos ψ` [N·m].
pub fn gravity(tau_g: f64, psi: f64) -> f64 {
    tau_g * psi.cos()
}

/// Lead filter K (T_z s + 1)/(T_p s + 1) from u1 to the reaction torque, discretised
/// exactly with u1 held over the sample: x⁺ = e^{−Ts/T_p} x + (1 − e^{−Ts/T_p}) u1,
/// τ_r = K [(T_z/T_p) u1 + (1 − T_z/T_p) x].
#[derive(Debug, Clone)]
pub struct ReactionModel {
    k: f64,
    ratio: f64,
    alpha: f64,
    x: f64,
}

impl ReactionModel {
    /// Model with gain `k` [N·m/MU], zero `tz` \[s\], pole `tp` \[s\] at period `ts`.
    /// `tp <= 0` makes it static (τ_r = K u1).
    pub fn new(k: f64, tz: f64, tp: f64, ts: f64) -> Self {
        if tp > 0.0 {
            Self {
                k,
                ratio: tz / tp,
                alpha: (-ts / tp).exp(),
                x: 0.0,
            }
        } else {
            Self {
                k,
                ratio: 1.0,
                alpha: 0.0,
                x: 0.0,
            }
        }
    }

    /// Steady state for a constant `u1`.
    pub fn initialize(&mut self, u1: f64) {
        self.x = u1;
    }

    /// Reaction torque during the coming sample for `u1`; then advances the filter.
    pub fn step(&mut self, u1: f64) -> f64 {
        let tau = self.k * (self.ratio * u1 + (1.0 - self.ratio) * self.x);
        self.x = self.alpha * self.x + (1.0 - self.alpha) * u1;
        tau
    }

    /// Internal lag state.
    pub fn state(&self) -> f64 {
        self.x
    }

    /// Restore a state saved by [`Self::state`].
    pub fn set_state(&mut self, x: f64) {
        self.x = x;
    }
}

/// Lead (T s + 1)²/(T_c s + 1)² that advances a torque feed-forward through the motor lag
/// 1/(T s + 1)², so that it reaches the body with the faster lag 1/(T_c s + 1)². Realised as
/// r² + (c1 s + c0)/(T_c s + 1)² with r = T/T_c, c1 = 2T(1 − r), c0 = 1 − r², discretised
/// exactly under ZOH. `tc <= 0` or `t <= 0` is a pass-through.
#[derive(Debug, Clone)]
pub struct LagCompensator {
    pass: bool,
    r2: f64,
    c: [f64; 2],
    phi: [[f64; 2]; 2],
    gamma: [f64; 2],
    x: [f64; 2],
}

impl LagCompensator {
    /// Compensator of motor lag `t` to the lag `tc` at period `ts`.
    pub fn new(t: f64, tc: f64, ts: f64) -> Self {
        let mut s = Self {
            pass: true,
            r2: 1.0,
            c: [0.0; 2],
            phi: [[1.0, 0.0], [0.0, 1.0]],
            gamma: [0.0; 2],
            x: [0.0; 2],
        };
        if t > 0.0 && tc > 0.0 {
            let r = t / tc;
            let a =
                nalgebra::DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0 / (tc * tc), -2.0 / tc]);
            let b = nalgebra::DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / (tc * tc)]);
            let (phi, gamma) = crate::zoh::discretize(&a, &b, ts);
            s = Self {
                pass: false,
                r2: r * r,
                c: [1.0 - r * r, 2.0 * t * (1.0 - r)],
                phi: [[phi[(0, 0)], phi[(0, 1)]], [phi[(1, 0)], phi[(1, 1)]]],
                gamma: [gamma[(0, 0)], gamma[(1, 0)]],
                x: [0.0; 2],
            };
        }
        s
    }

    /// Steady state for a constant input `u`.
    pub fn initialize(&mut self, u: f64) {
        self.x = [u, 0.0];
    }

    /// Output for input `u` held over the coming sample; then advances.
    pub fn step(&mut self, u: f64) -> f64 {
        if self.pass {
            return u;
        }
        let y = self.r2 * u + self.c[0] * self.x[0] + self.c[1] * self.x[1];
        let x0 = self.phi[0][0] * self.x[0] + self.phi[0][1] * self.x[1] + self.gamma[0] * u;
        let x1 = self.phi[1][0] * self.x[0] + self.phi[1][1] * self.x[1] + self.gamma[1] * u;
        self.x = [x0, x1];
        y
    }

    /// Internal state.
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
    fn gravity_holds_published_hover_points() {
        // u1 = 0.455 holds −45°: τ1(0.455) = 0.047·0.455² + 0.089·0.455 ≈ τ_g cos 45°.
        let tau1 = 0.047 * 0.455f64.powi(2) + 0.089 * 0.455;
        assert!((gravity(0.071, -std::f64::consts::FRAC_PI_4) - tau1).abs() < 2e-4);
        assert_eq!(gravity(0.071, 0.0), 0.071);
    }

    #[test]
    fn coulomb_compensation_saturates_at_c_and_fades_inside_band() {
        assert!((coulomb(0.001, 100.0, 3.0, 0.001) - 0.001).abs() < 1e-9);
        assert!((coulomb(0.001, -100.0, 3.0, 0.001) + 0.001).abs() < 1e-9);
        // At rest with error e = −e_band (v_des = k1 e_band) the compensation is C tanh(1).
        assert!((coulomb(0.002, 3.0 * 0.01, 3.0, 0.01) - 0.002 * 1f64.tanh()).abs() < 1e-15);
        assert_eq!(coulomb(0.0, 5.0, 3.0, 0.01), 0.0);
        assert_eq!(coulomb(0.002, -0.5, 3.0, 0.0), -0.002);
    }

    #[test]
    fn lag_compensator_in_series_with_motor_lag_gives_fast_lag() {
        // (T s+1)²/(T_c s+1)² followed by 1/(T s+1)² must have the unit-step response of
        // 1/(T_c s+1)²: 1 − e^{−t/T_c}(1 + t/T_c).
        let (t, tc, ts) = (0.25, 0.05, 1e-4);
        let mut comp = LagCompensator::new(t, tc, ts);
        let mut motor = crate::motor::MotorModel::new(t, ts);
        for k in 0..20_000 {
            let u = comp.step(1.0);
            motor.step(u);
            let tt = (k + 1) as f64 * ts;
            let want = 1.0 - (-tt / tc).exp() * (1.0 + tt / tc);
            // Both blocks hold their input over a sample: agreement to O(Ts/T_c).
            assert!(
                (motor.state()[0] - want).abs() < 5e-3,
                "t={tt}: {} vs {want}",
                motor.state()[0]
            );
        }
    }

    #[test]
    fn reaction_step_has_lead_then_settles_to_k() {
        // Step response K[1 + (T_z/T_p − 1) e^{−t/T_p}]: 3.6 K at t = 0⁺, K at t → ∞.
        let (k, tz, tp, ts) = (0.0352, 2.7, 0.75, 1e-3);
        let mut m = ReactionModel::new(k, tz, tp, ts);
        m.initialize(0.0);
        let first = m.step(1.0);
        assert!((first - k * tz / tp).abs() < 1e-12);
        let mut last = first;
        for i in 1..=1500 {
            last = m.step(1.0);
            let t = i as f64 * ts;
            let want = k * (1.0 + (tz / tp - 1.0) * (-t / tp).exp());
            assert!((last - want).abs() < 1e-12);
        }
        assert!(last > k && last < first);
    }
}
