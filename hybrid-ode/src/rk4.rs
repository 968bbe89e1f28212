//! Classical fixed-step Runge–Kutta 4 with state-event location on an anchored grid.

use crate::error::{SolverError, at};
use crate::events::{EventGuard, LocateScratch, time_tolerance};
use crate::system::{HybridSystem, Outcome, Stats};

/// Fixed-step RK4 whose grid is `t0 + n*h` for each `integrate(t0, t1)` call (computed by
/// multiplication, so there is no accumulated drift); the last step is shortened to hit `t1`
/// exactly. State events are located inside a step by re-running the RK4 step from the step start
/// with a shorter length; the grid continues unchanged after the event.
#[derive(Debug, Clone)]
pub struct FixedStepRk4 {
    h: f64,
    time_event: Option<f64>,
    stats: Stats,
    guard: EventGuard,
    rk: Rk4Scratch,
    ev: LocateScratch,
}

/// Stage vectors of one RK4 step, kept between steps so the hot loop never allocates.
#[derive(Debug, Clone, Default)]
struct Rk4Scratch {
    x0: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    xs: Vec<f64>,
    y: Vec<f64>,
}

impl Rk4Scratch {
    fn resize(&mut self, n: usize) {
        if self.y.len() == n {
            return; // every buffer already has the length (the common case: each step)
        }
        for v in [
            &mut self.x0,
            &mut self.k1,
            &mut self.k2,
            &mut self.k3,
            &mut self.k4,
            &mut self.xs,
            &mut self.y,
        ] {
            v.resize(n, 0.0);
        }
    }

    /// One RK4 step of length `dt` from `(t, self.x0)` into `self.y`. `k1` must already hold
    /// `f(t, x0)` (it is reused by every trial step of an event search).
    fn step<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        stats: &mut Stats,
        t: f64,
        dt: f64,
    ) -> Result<(), SolverError<S::Error>> {
        let half = 0.5 * dt;
        let Self {
            x0,
            k1,
            k2,
            k3,
            k4,
            xs,
            y,
        } = self;
        for i in 0..x0.len() {
            xs[i] = x0[i] + half * k1[i];
        }
        sys.derivatives(t + half, xs, k2).map_err(at(t + half))?;
        for i in 0..x0.len() {
            xs[i] = x0[i] + half * k2[i];
        }
        sys.derivatives(t + half, xs, k3).map_err(at(t + half))?;
        for i in 0..x0.len() {
            xs[i] = x0[i] + dt * k3[i];
        }
        sys.derivatives(t + dt, xs, k4).map_err(at(t + dt))?;
        let sixth = dt / 6.0;
        for i in 0..x0.len() {
            y[i] = x0[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        stats.rhs_evaluations += 3;
        Ok(())
    }
}

impl FixedStepRk4 {
    /// A solver with internal step `h` (checked by `integrate`).
    pub fn new(h: f64) -> Self {
        Self {
            h,
            time_event: None,
            stats: Stats::default(),
            guard: EventGuard::default(),
            rk: Rk4Scratch::default(),
            ev: LocateScratch::default(),
        }
    }

    /// The internal step.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Changes the internal step (takes effect at the next `integrate`).
    pub fn set_step_size(&mut self, h: f64) {
        self.h = h;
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

    /// Integrates `x` (caller-owned, length `n_states`) from `t0` to `t1`, handling state events
    /// and the pending time event on the way. A time event at or before `t0` is handled first.
    pub fn integrate<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<Outcome, SolverError<S::Error>> {
        let h = self.h;
        if !(h.is_finite() && h > 0.0) {
            return Err(SolverError::InvalidArgument(format!(
                "step size h = {h} must be finite and > 0"
            )));
        }
        if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
            return Err(SolverError::InvalidArgument(format!(
                "time interval [{t0}, {t1}] must be finite with t1 >= t0"
            )));
        }
        let n = sys.n_states();
        if x.len() != n {
            return Err(SolverError::DimensionMismatch {
                what: "x",
                expected: n,
                got: x.len(),
            });
        }
        self.rk.resize(n);
        self.ev.resize(sys.n_indicators());

        // Grid t0 + k*h, k = 1..n_steps, the last point replaced by t1. A ratio within 1e-9 of an
        // integer counts as that integer so rounding does not add a sliver step.
        let ratio = (t1 - t0) / h;
        let nearest = ratio.round();
        let n_steps = if (ratio - nearest).abs() <= 1e-9 * nearest.max(1.0) {
            nearest
        } else {
            ratio.ceil()
        } as u64;
        let grid = |k: u64| if k >= n_steps { t1 } else { t0 + k as f64 * h };

        let mut t = t0;
        sys.indicators(t, x, &mut self.ev.z0).map_err(at(t))?;
        self.stats.indicator_evaluations += 1;
        if self.time_event_due(t) {
            self.stats.time_events += 1;
            if self.handle(sys, t, x)? {
                return Ok(Outcome {
                    t,
                    terminated: true,
                });
            }
        }

        let mut k = 0_u64;
        while k < n_steps {
            let target = grid(k + 1);
            let t_stop = match self.time_event {
                Some(te) if te > t && te < target - time_tolerance(t, h) => te,
                _ => target,
            };
            let dt = t_stop - t;
            self.rk.x0.copy_from_slice(x);
            sys.derivatives(t, x, &mut self.rk.k1).map_err(at(t))?;
            self.stats.rhs_evaluations += 1;
            self.rk.step(sys, &mut self.stats, t, dt)?;
            x.copy_from_slice(&self.rk.y);
            sys.indicators(t_stop, x, &mut self.ev.z1)
                .map_err(at(t_stop))?;
            self.stats.indicator_evaluations += 1;
            self.stats.accepted_steps += 1;

            let mut found = None;
            if self.ev.needs_search() {
                let tol = time_tolerance(t, h);
                let Self { rk, ev, stats, .. } = self;
                found = ev.search(dt, tol, |th, z| {
                    rk.step(sys, stats, t, th)?;
                    stats.indicator_evaluations += 1;
                    sys.indicators(t + th, &rk.y, z).map_err(at(t + th))
                })?;
            }
            if let Some(theta) = found {
                // Commit the state at exactly the offset whose indicators were seen crossed, so
                // the next step starts on the far side of the event.
                let t_event = if theta >= dt {
                    t_stop
                } else {
                    (t + theta).min(t_stop)
                };
                if theta < dt {
                    self.rk.step(sys, &mut self.stats, t, theta)?;
                    x.copy_from_slice(&self.rk.y);
                }
                t = t_event;
                check_finite(t, x)?;
                self.stats.state_events += 1;
                if self.handle(sys, t, x)? {
                    return Ok(Outcome {
                        t,
                        terminated: true,
                    });
                }
            } else {
                t = t_stop;
                check_finite(t, x)?;
                std::mem::swap(&mut self.ev.z0, &mut self.ev.z1);
            }
            if t >= target {
                t = target;
                k += 1;
            }
            if self.time_event_due(t) {
                self.stats.time_events += 1;
                if self.handle(sys, t, x)? {
                    return Ok(Outcome {
                        t,
                        terminated: true,
                    });
                }
            }
        }
        Ok(Outcome {
            t: t1,
            terminated: false,
        })
    }

    fn time_event_due(&self, t: f64) -> bool {
        self.time_event
            .is_some_and(|te| te <= t + time_tolerance(t, self.h))
    }

    /// Calls the event handler and refreshes the indicators; returns "terminate".
    fn handle<S: HybridSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        x: &mut [f64],
    ) -> Result<bool, SolverError<S::Error>> {
        self.guard
            .record(t, 2.0 * time_tolerance(t, self.h))
            .map_err(|count| SolverError::TooManyEvents { t, count })?;
        let outcome = sys.handle_event(t, x).map_err(at(t))?;
        self.time_event = outcome.next_time_event;
        check_finite(t, x)?;
        sys.indicators(t, x, &mut self.ev.z0).map_err(at(t))?;
        self.stats.indicator_evaluations += 1;
        Ok(outcome.terminate)
    }
}

/// Rejects NaN/inf states so a diverging model fails loudly instead of propagating garbage.
pub(crate) fn check_finite<E>(t: f64, x: &[f64]) -> Result<(), SolverError<E>> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SolverError::NonFinite { t, index }),
        None => Ok(()),
    }
}
