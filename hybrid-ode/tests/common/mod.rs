//! Small analytic test systems.
#![allow(dead_code)]

use hybrid_ode::{EventOutcome, HybridSystem};
use std::convert::Infallible;

/// dx/dt = f(t, x) without events.
pub struct Ode<F: FnMut(f64, &[f64], &mut [f64])> {
    pub n: usize,
    pub f: F,
    /// Every time at which the derivatives were requested.
    pub calls: Vec<f64>,
    pub record: bool,
}

impl<F: FnMut(f64, &[f64], &mut [f64])> Ode<F> {
    pub fn new(n: usize, f: F) -> Self {
        Self {
            n,
            f,
            calls: Vec::new(),
            record: false,
        }
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64])> HybridSystem for Ode<F> {
    type Error = Infallible;
    fn n_states(&self) -> usize {
        self.n
    }
    fn n_indicators(&self) -> usize {
        0
    }
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Infallible> {
        if self.record {
            self.calls.push(t);
        }
        (self.f)(t, x, dx);
        Ok(())
    }
    fn indicators(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> Result<(), Infallible> {
        Ok(())
    }
    fn handle_event(&mut self, _: f64, _: &mut [f64]) -> Result<EventOutcome, Infallible> {
        Ok(EventOutcome::default())
    }
}

/// Ball dropped from height `h0` at rest; bounces with restitution `e` (x = [height, velocity]).
/// The handler clamps the height to 0 so the indicator restarts from exactly zero.
pub struct Ball {
    pub g: f64,
    pub e: f64,
    pub bounces: Vec<f64>,
    pub stop_after: usize,
    pub deriv_times: Vec<f64>,
}

impl Ball {
    pub fn new(e: f64) -> Self {
        Self {
            g: 9.81,
            e,
            bounces: Vec::new(),
            stop_after: usize::MAX,
            deriv_times: Vec::new(),
        }
    }

    /// Analytic bounce times for a drop from `h0`: t1 = sqrt(2 h0 / g), then flights of
    /// 2 e^j v1 / g.
    pub fn analytic_times(&self, h0: f64, k: usize) -> Vec<f64> {
        let t1 = (2.0 * h0 / self.g).sqrt();
        let v1 = self.g * t1;
        let mut t = t1;
        let mut out = vec![t1];
        for j in 1..k {
            t += 2.0 * self.e.powi(j as i32) * v1 / self.g;
            out.push(t);
        }
        out
    }
}

impl HybridSystem for Ball {
    type Error = Infallible;
    fn n_states(&self) -> usize {
        2
    }
    fn n_indicators(&self) -> usize {
        1
    }
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Infallible> {
        self.deriv_times.push(t);
        dx[0] = x[1];
        dx[1] = -self.g;
        Ok(())
    }
    fn indicators(&mut self, _: f64, x: &[f64], z: &mut [f64]) -> Result<(), Infallible> {
        z[0] = x[0];
        Ok(())
    }
    fn handle_event(&mut self, t: f64, x: &mut [f64]) -> Result<EventOutcome, Infallible> {
        self.bounces.push(t);
        x[0] = 0.0;
        x[1] *= -self.e;
        Ok(EventOutcome {
            states_changed: true,
            next_time_event: None,
            terminate: self.bounces.len() >= self.stop_after,
        })
    }
}

/// dx/dt = rate, with the rate switching from +1 to -2 at a time event.
pub struct RateSwitch {
    pub rate: f64,
    pub switch_at: f64,
    pub handled_at: Vec<f64>,
}

impl HybridSystem for RateSwitch {
    type Error = Infallible;
    fn n_states(&self) -> usize {
        1
    }
    fn n_indicators(&self) -> usize {
        0
    }
    fn derivatives(&mut self, _: f64, _: &[f64], dx: &mut [f64]) -> Result<(), Infallible> {
        dx[0] = self.rate;
        Ok(())
    }
    fn indicators(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> Result<(), Infallible> {
        Ok(())
    }
    fn handle_event(&mut self, t: f64, _: &mut [f64]) -> Result<EventOutcome, Infallible> {
        self.handled_at.push(t);
        self.rate = -2.0;
        Ok(EventOutcome::default())
    }
}

/// x'' = -w^2 x with the indicator x; records its zero crossings without changing the state.
pub struct Oscillator {
    pub w: f64,
    pub crossings: Vec<f64>,
}

impl HybridSystem for Oscillator {
    type Error = Infallible;
    fn n_states(&self) -> usize {
        2
    }
    fn n_indicators(&self) -> usize {
        1
    }
    fn derivatives(&mut self, _: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Infallible> {
        dx[0] = x[1];
        dx[1] = -self.w * self.w * x[0];
        Ok(())
    }
    fn indicators(&mut self, _: f64, x: &[f64], z: &mut [f64]) -> Result<(), Infallible> {
        z[0] = x[0];
        Ok(())
    }
    fn handle_event(&mut self, t: f64, _: &mut [f64]) -> Result<EventOutcome, Infallible> {
        self.crossings.push(t);
        Ok(EventOutcome::default())
    }
}

/// x' = 1; every event resets x to just below 1, so the event re-fires without time advancing.
pub struct Cycle;

impl HybridSystem for Cycle {
    type Error = Infallible;
    fn n_states(&self) -> usize {
        1
    }
    fn n_indicators(&self) -> usize {
        1
    }
    fn derivatives(&mut self, _: f64, _: &[f64], dx: &mut [f64]) -> Result<(), Infallible> {
        dx[0] = 1.0;
        Ok(())
    }
    fn indicators(&mut self, _: f64, x: &[f64], z: &mut [f64]) -> Result<(), Infallible> {
        z[0] = 1.0 - x[0];
        Ok(())
    }
    fn handle_event(&mut self, _: f64, x: &mut [f64]) -> Result<EventOutcome, Infallible> {
        x[0] = 1.0 - 1e-15;
        Ok(EventOutcome {
            states_changed: true,
            ..Default::default()
        })
    }
}
