//! Velocity estimate from position samples: a first-order filtered derivative s/(T_f s + 1).
//!
//! With an internal low-pass state x (ẋ = (q − x)/T_f, discretised exactly under ZOH) the
//! estimate is v̂ = (q − x)/T_f: a filtered difference whose noise gain on encoder steps is
//! bounded by 1/T_f and whose phase lag at ω is atan(ω T_f). `t_f = 0` gives the plain
//! backward difference (q_k − q_{k−1})/Ts.

/// Filtered-difference velocity estimator.
#[derive(Debug, Clone)]
pub struct VelocityFilter {
    /// Divisor of (q − x): T_f, or Ts for the plain difference.
    gain_div: f64,
    /// Discrete pole e^{−Ts/T_f} (0 for the plain difference: x becomes the last sample).
    alpha: f64,
    x: f64,
}

impl VelocityFilter {
    /// Filter with time constant `t_f` \[s\] at sample period `ts` \[s\].
    pub fn new(t_f: f64, ts: f64) -> Self {
        if t_f > 0.0 {
            Self {
                gain_div: t_f,
                alpha: (-ts / t_f).exp(),
                x: 0.0,
            }
        } else {
            Self {
                gain_div: ts,
                alpha: 0.0,
                x: 0.0,
            }
        }
    }

    /// Rest at position `q0` (zero velocity).
    pub fn initialize(&mut self, q0: f64) {
        self.x = q0;
    }

    /// Estimate at the current sample `q`; then advances the internal state.
    pub fn estimate(&mut self, q: f64) -> f64 {
        let v = (q - self.x) / self.gain_div;
        self.x = self.alpha * self.x + (1.0 - self.alpha) * q;
        v
    }

    /// Internal low-pass state.
    pub fn state(&self) -> f64 {
        self.x
    }

    /// Restore a state saved by [`Self::state`].
    pub fn set_state(&mut self, x: f64) {
        self.x = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_converges_to_slope_with_lag_t_f() {
        // For q = v t the filtered derivative settles to v (the low-pass lags by T_f).
        let (tf, ts, v) = (0.02, 1e-3, 0.7);
        let mut f = VelocityFilter::new(tf, ts);
        f.initialize(0.0);
        let mut est = 0.0;
        for k in 0..500 {
            est = f.estimate(v * k as f64 * ts);
        }
        // Steady state of x⁺ = αx + (1 − α)q on a ramp: q − x = v Ts/(1 − α), so the
        // estimate is v Ts / (T_f (1 − α)) (≈ 1.025 v here: the ZOH half-sample lead).
        let a: f64 = (-ts / tf).exp();
        let exact = v * ts / (tf * (1.0 - a));
        assert!((est - exact).abs() < 1e-9 * v, "{est} vs {exact}");
        assert!((est - v).abs() < 0.03 * v);
    }

    #[test]
    fn plain_difference_when_t_f_is_zero() {
        let mut f = VelocityFilter::new(0.0, 0.01);
        f.initialize(1.0);
        assert_eq!(f.estimate(1.0), 0.0);
        assert!((f.estimate(1.02) - 2.0).abs() < 1e-12);
        assert!((f.estimate(1.05) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn sinusoid_amplitude_follows_discrete_transfer_function() {
        // V(z) = (z − 1) / (T_f (z − α)), α = e^{−Ts/T_f}: at z = e^{jωTs} the gain is
        // |e^{jωTs} − 1| / (T_f |e^{jωTs} − α|) (≈ ω/√(1 + (ωT_f)²) with a 1 % ZOH lead).
        let (tf, ts, w) = (0.05, 1e-3, 10.0);
        let mut f = VelocityFilter::new(tf, ts);
        f.initialize(0.0);
        let mut peak = 0.0_f64;
        for k in 0..6000 {
            let v = f.estimate((w * k as f64 * ts).sin());
            if k > 3000 {
                peak = peak.max(v.abs());
            }
        }
        let (c, s) = ((w * ts).cos(), (w * ts).sin());
        let alpha = (-ts / tf).exp();
        let want = ((c - 1.0).hypot(s)) / (tf * (c - alpha).hypot(s));
        assert!((peak - want).abs() < 2e-3 * want, "{peak} vs {want}");
        let continuous = w / (1.0 + (w * tf).powi(2)).sqrt();
        assert!((peak - continuous).abs() < 0.02 * continuous);
    }
}
