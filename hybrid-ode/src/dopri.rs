//! Adaptive Dormand–Prince 5(4) with FSAL, dense output and state-event location.

use crate::error::{SolverError, at};
use crate::events::{EventGuard, LocateScratch, time_tolerance};
use crate::rk4::check_finite;
use crate::system::{HybridSystem, Outcome, Stats};

// Butcher tableau (Dormand & Prince 1980); c7 = 1 and row 7 equals the 5th-order weights (FSAL).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error weights: 5th-order minus embedded 4th-order solution.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer, Nørsett & Wanner, "Solving ODE I", DOPRI5 continuous extension).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Step-size controller limits: growth at most 5×, shrink at most 5× per step, safety 0.9.
const FAC_MAX: f64 = 5.0;
const FAC_MIN: f64 = 0.2;
const SAFETY: f64 = 0.9;

/// Adaptive explicit Runge–Kutta 5(4) with error control per component
/// (`|err_i| <= atol + rtol * max(|x_i|, |x_i,new|)`, RMS norm), FSAL, and the 4th-order continuous
/// extension used to locate state events. Steps end exactly at the end time and at time events.
/// The last step size is kept between `integrate` calls so a master stepping in communication
/// intervals does not restart the step-size search each time.
#[derive(Debug, Clone)]
pub struct DormandPrince45 {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Smallest allowed step (an error below it); steps shortened to a stop time are exempt.
    pub h_min: f64,
    /// Largest allowed step.
    pub h_max: f64,
    /// First step; `None` estimates it from the derivatives.
    pub h_init: Option<f64>,
    h_next: Option<f64>,
    time_event: Option<f64>,
    stats: Stats,
    guard: EventGuard,
    s: DpScratch,
    ev: LocateScratch,
}

#[derive(Debug, Clone, Default)]
struct DpScratch {
    k: [Vec<f64>; 7],
    xs: Vec<f64>,
    y: Vec<f64>,
    r5: Vec<f64>,
}

impl Default for DormandPrince45 {
    fn default() -> Self {
        Self::new(1e-6, 1e-9)
    }
}

impl DormandPrince45 {
    /// A solver with the given tolerances, `h_min = 1e-12`, no `h_max`.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            h_min: 1e-12,
            h_max: f64::INFINITY,
            h_init: None,
            h_next: None,
            time_event: None,
            stats: Stats::default(),
            guard: EventGuard::default(),
            s: DpScratch::default(),
            ev: LocateScratch::default(),
        }
    }

    /// Sets the step-size limits.
    pub fn with_step_limits(mut self, h_min: f64, h_max: f64) -> Self {
        self.h_min = h_min;
        self.h_max = h_max;
        self
    }

    /// Pending time event, if any.
    pub fn time_event(&self) -> Option<f64> {
        self.time_event
    }

    /// Sets the pending time event (e.g. the first one, before integrating).
    pub fn set_time_event(&mut self, t: Option<f64>) {
        self.time_event = t;
    }

    /// Work counters since construction or the last reset.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Resets the work counters.
    pub fn reset_stats(&mut self) {
        self.stats = Stats::default();
    }

    /// Forgets the step size carried over from the previous call (after a discontinuity).
    pub fn reset_step_size(&mut self) {
        self.h_next = None;
    }

    fn validate<E>(&self, t0: f64, t1: f64) -> Result<(), SolverError<E>> {
        let bad = |m: String| Err(SolverError::InvalidArgument(m));
        if !(self.rtol >= 0.0 && self.atol >= 0.0 && self.rtol + self.atol > 0.0) {
            return bad(format!(
                "tolerances rtol = {}, atol = {} must be >= 0 and not both 0",
                self.rtol, self.atol
            ));
        }
        if !(self.h_min >= 0.0 && self.h_max > 0.0 && self.h_min <= self.h_max) {
            return bad(format!(
                "step limits h_min = {}, h_max = {} need 0 <= h_min <= h_max, h_max > 0",
                self.h_min, self.h_max
            ));
        }
        if let Some(h) = self.h_init
            && !(h.is_finite() && h > 0.0)
        {
            return bad(format!("h_init = {h} must be finite and > 0"));
        }
        if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
            return bad(format!(
                "time interval [{t0}, {t1}] must be finite with t1 >= t0"
            ));
        }
        Ok(())
    }

    /// Integrates `x` (caller-owned, length `n_states`) from `t0` to `t1`, handling state events
    /// and the pending time event on the way. A time event at or before `t0` is handled first.
    pub fn integrate<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<Outcome, SolverError<S::Error>> {
        self.validate(t0, t1)?;
        let n = sys.n_states();
        if x.len() != n {
            return Err(SolverError::DimensionMismatch {
                what: "x",
                expected: n,
                got: x.len(),
            });
        }
        for v in self
            .s
            .k
            .iter_mut()
            .chain([&mut self.s.xs, &mut self.s.y, &mut self.s.r5])
        {
            v.resize(n, 0.0);
        }
        self.ev.resize(sys.n_indicators());

        let mut t = t0;
        sys.indicators(t, x, &mut self.ev.z0).map_err(at(t))?;
        self.stats.indicator_evaluations += 1;
        if self.time_event_due(t) {
            self.stats.time_events += 1;
            if self.handle(sys, t, x, time_tolerance(t, 0.0))? {
                return Ok(Outcome {
                    t,
                    terminated: true,
                });
            }
        }
        if t1 == t0 {
            return Ok(Outcome {
                t,
                terminated: false,
            });
        }
        self.eval_k1(sys, t, x)?;
        let mut h = match (self.h_next, self.h_init) {
            (Some(h), _) | (None, Some(h)) => h,
            (None, None) => self.initial_step(sys, t, t1, x)?,
        };

        while t < t1 {
            let t_stop = match self.time_event {
                Some(te) if te > t && te < t1 => te,
                _ => t1,
            };
            let remaining = t_stop - t;
            let mut dt = h.min(self.h_max);
            let hits_stop = 1.01 * dt >= remaining;
            if hits_stop {
                dt = remaining;
            } else if dt < self.h_min {
                return Err(SolverError::StepSizeTooSmall { t, h: dt });
            }
            let err = self.trial_step(sys, t, dt, x)?;

            if err > 1.0 {
                self.stats.rejected_steps += 1;
                let fac = if err.is_finite() {
                    (SAFETY * err.powf(-0.2)).max(FAC_MIN)
                } else {
                    FAC_MIN
                };
                h = dt * fac;
                if h < self.h_min {
                    return Err(SolverError::StepSizeTooSmall { t, h });
                }
                continue;
            }

            self.stats.accepted_steps += 1;
            let fac = if err == 0.0 {
                FAC_MAX
            } else {
                (SAFETY * err.powf(-0.2)).clamp(FAC_MIN, FAC_MAX)
            };
            // A step shortened to a stop time says little about the step size the solution allows.
            h = if hits_stop { h.max(dt * fac) } else { dt * fac };
            let t_new = if hits_stop { t_stop } else { t + dt };
            sys.indicators(t_new, &self.s.y, &mut self.ev.z1)
                .map_err(at(t_new))?;
            self.stats.indicator_evaluations += 1;

            let mut found = None;
            if self.ev.needs_search() {
                self.prepare_dense(dt);
                let tol = time_tolerance(t, dt);
                let Self { s, ev, stats, .. } = self;
                let x0: &[f64] = x;
                found = ev.search(dt, tol, |th, z| {
                    s.dense(x0, th / dt, dt);
                    stats.indicator_evaluations += 1;
                    sys.indicators(t + th, &s.xs, z).map_err(at(t + th))
                })?;
            }
            if let Some(theta) = found {
                // Commit the state at exactly the offset whose indicators were seen crossed, so
                // the next step starts on the far side of the event.
                let t_event = if theta >= dt {
                    t_new
                } else {
                    (t + theta).min(t_new)
                };
                if theta >= dt {
                    x.copy_from_slice(&self.s.y);
                } else {
                    self.s.dense(x, theta / dt, dt);
                    x.copy_from_slice(&self.s.xs);
                }
                t = t_event;
                check_finite(t, x)?;
                self.stats.state_events += 1;
                if self.handle(sys, t, x, time_tolerance(t, dt))? {
                    self.h_next = Some(h);
                    return Ok(Outcome {
                        t,
                        terminated: true,
                    });
                }
                // The mode (and maybe x) changed: the FSAL derivative is stale.
                self.eval_k1(sys, t, x)?;
            } else {
                x.copy_from_slice(&self.s.y);
                t = t_new;
                check_finite(t, x)?;
                self.s.k.swap(0, 6);
                std::mem::swap(&mut self.ev.z0, &mut self.ev.z1);
            }
            if self.time_event_due(t) {
                self.stats.time_events += 1;
                if self.handle(sys, t, x, time_tolerance(t, dt))? {
                    self.h_next = Some(h);
                    return Ok(Outcome {
                        t,
                        terminated: true,
                    });
                }
                self.eval_k1(sys, t, x)?;
            }
        }
        self.h_next = Some(h);
        Ok(Outcome {
            t: t1,
            terminated: false,
        })
    }

    fn eval_k1<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        x: &[f64],
    ) -> Result<(), SolverError<S::Error>> {
        self.stats.rhs_evaluations += 1;
        sys.derivatives(t, x, &mut self.s.k[0]).map_err(at(t))
    }

    /// One DP5(4) step of length `dt` from `(t, x)` with `k[0] = f(t, x)`; the 5th-order result
    /// goes to `y`, `k[6] = f(t + dt, y)`. Returns the scaled RMS error (`> 1` rejects;
    /// NaN maps to infinity so a diverging trial is rejected rather than accepted).
    fn trial_step<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        dt: f64,
        x: &[f64],
    ) -> Result<f64, SolverError<S::Error>> {
        let DpScratch { k, xs, y, .. } = &mut self.s;
        let [k1, k2, k3, k4, k5, k6, k7] = k;
        let n = x.len();
        for i in 0..n {
            xs[i] = x[i] + dt * A21 * k1[i];
        }
        sys.derivatives(t + C2 * dt, xs, k2)
            .map_err(at(t + C2 * dt))?;
        for i in 0..n {
            xs[i] = x[i] + dt * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.derivatives(t + C3 * dt, xs, k3)
            .map_err(at(t + C3 * dt))?;
        for i in 0..n {
            xs[i] = x[i] + dt * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.derivatives(t + C4 * dt, xs, k4)
            .map_err(at(t + C4 * dt))?;
        for i in 0..n {
            xs[i] = x[i] + dt * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.derivatives(t + C5 * dt, xs, k5)
            .map_err(at(t + C5 * dt))?;
        for i in 0..n {
            xs[i] =
                x[i] + dt * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.derivatives(t + dt, xs, k6).map_err(at(t + dt))?;
        for i in 0..n {
            y[i] =
                x[i] + dt * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.derivatives(t + dt, y, k7).map_err(at(t + dt))?;
        self.stats.rhs_evaluations += 6;

        let mut sum = 0.0;
        for i in 0..n {
            let e =
                dt * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = self.atol + self.rtol * x[i].abs().max(y[i].abs());
            sum += (e / sc).powi(2);
        }
        let err = if n == 0 { 0.0 } else { (sum / n as f64).sqrt() };
        Ok(if err.is_nan() { f64::INFINITY } else { err })
    }

    /// Computes the only dense-output coefficient that needs the stages; the rest are formed
    /// on the fly from `x`, `y`, `k1`, `k7` in [`DpScratch::dense`].
    fn prepare_dense(&mut self, dt: f64) {
        let DpScratch { k, r5, .. } = &mut self.s;
        for (i, r) in r5.iter_mut().enumerate() {
            *r = dt
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }

    /// Hairer's starting-step heuristic: a step whose Euler error estimate is ~1 % of the
    /// tolerance, bounded by 100× the derivative-based guess, `h_max` and the interval.
    fn initial_step<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        t1: f64,
        x: &[f64],
    ) -> Result<f64, SolverError<S::Error>> {
        let n = x.len().max(1) as f64;
        let sc = |v: f64| self.atol + self.rtol * v.abs();
        let (mut d0, mut d1) = (0.0, 0.0);
        for (xi, fi) in x.iter().zip(&self.s.k[0]) {
            d0 += (xi / sc(*xi)).powi(2);
            d1 += (fi / sc(*xi)).powi(2);
        }
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(self.h_max).min(t1 - t);
        let DpScratch { k, xs, .. } = &mut self.s;
        for i in 0..x.len() {
            xs[i] = x[i] + h0 * k[0][i];
        }
        sys.derivatives(t + h0, xs, &mut k[1]).map_err(at(t + h0))?;
        self.stats.rhs_evaluations += 1;
        let mut d2 = 0.0;
        for i in 0..x.len() {
            d2 += ((k[1][i] - k[0][i]) / sc(x[i])).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        let dmax = d1.max(d2);
        let h1 = if dmax <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dmax).powf(0.2)
        };
        Ok((100.0 * h0).min(h1).min(self.h_max).max(self.h_min))
    }

    fn time_event_due(&self, t: f64) -> bool {
        self.time_event
            .is_some_and(|te| te <= t + time_tolerance(t, 0.0))
    }

    /// Calls the event handler and refreshes the indicators; returns "terminate".
    /// `tol` is the event-location tolerance of the current step (twice it for the guard: a
    /// re-fired event is located at most one tolerance after the previous one).
    fn handle<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        x: &mut [f64],
        tol: f64,
    ) -> Result<bool, SolverError<S::Error>> {
        self.guard
            .record(t, 2.0 * tol)
            .map_err(|count| SolverError::TooManyEvents { t, count })?;
        let outcome = sys.handle_event(t, x).map_err(at(t))?;
        self.time_event = outcome.next_time_event;
        check_finite(t, x)?;
        sys.indicators(t, x, &mut self.ev.z0).map_err(at(t))?;
        self.stats.indicator_evaluations += 1;
        Ok(outcome.terminate)
    }
}

impl DpScratch {
    /// Continuous extension at `theta ∈ [0, 1]` of the step of length `dt` from `x0` to `y`,
    /// into `xs`. Needs `r5` from `prepare_dense`.
    fn dense(&mut self, x0: &[f64], theta: f64, dt: f64) {
        let th1 = 1.0 - theta;
        for (i, &x0i) in x0.iter().enumerate() {
            let ydiff = self.y[i] - x0i;
            let bspl = dt * self.k[0][i] - ydiff;
            let r4 = ydiff - dt * self.k[6][i] - bspl;
            self.xs[i] = x0i + theta * (ydiff + th1 * (bspl + theta * (r4 + th1 * self.r5[i])));
        }
    }
}
