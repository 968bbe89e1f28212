//! Master-side sources: signal tables (held or linearly interpolated) feeding unit inputs.
//!
//! References and disturbances are computed by the master rather than by FMUs so a
//! scenario can be changed without rebuilding anything and the same table drives a
//! simulated or a physical plant.

use std::fmt;

/// A signal table. Held (the default), `value(t)` is the value of the last breakpoint at or
/// before `t`; linear, it interpolates between breakpoints. Before the first breakpoint it is
/// the first value, after the last the last. Two breakpoints at one time (a table of
/// [`Signal::with_jumps`]) make a jump there: from that time on the later value holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    times: Vec<f64>,
    values: Vec<f64>,
    interpolation: Interpolation,
}

/// How a signal's value between breakpoints is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// The value of the last breakpoint (piecewise constant).
    Hold,
    /// The straight line between the neighbouring breakpoints.
    Linear,
}

/// How a source's table is to be read: as given, or as its targets' variability requires
/// (FMPy's and fmusim's rule for input files: linear for continuous Real inputs, held for
/// discrete, Integer and Boolean ones).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterpolationRule {
    Given,
    ByTarget,
}

/// Why a signal table was rejected.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalError(pub String);

impl fmt::Display for SignalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SignalError {}

impl Signal {
    /// Builds a held table; times must be finite and strictly increasing, values finite.
    pub fn new(times: Vec<f64>, values: Vec<f64>) -> Result<Signal, SignalError> {
        Signal::checked(times, values, false)
    }

    /// Builds a held table in which two breakpoints may share a time, a jump there (as in
    /// FMPy's input files); a third at the same time is refused.
    pub fn with_jumps(times: Vec<f64>, values: Vec<f64>) -> Result<Signal, SignalError> {
        Signal::checked(times, values, true)
    }

    fn checked(times: Vec<f64>, values: Vec<f64>, jumps: bool) -> Result<Signal, SignalError> {
        if times.is_empty() {
            return Err(SignalError("signal table is empty".into()));
        }
        if times.len() != values.len() {
            return Err(SignalError(format!(
                "signal table has {} times but {} values",
                times.len(),
                values.len()
            )));
        }
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return Err(SignalError(format!("time #{} is not finite", i + 1)));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(SignalError(format!("value #{} is not finite", i + 1)));
        }
        if jumps {
            if let Some(i) = times.windows(2).position(|w| w[1] < w[0]) {
                return Err(SignalError(format!(
                    "times must not decrease: {} follows {}",
                    times[i + 1],
                    times[i]
                )));
            }
            if let Some(i) = times.windows(3).position(|w| w[0] == w[2]) {
                return Err(SignalError(format!(
                    "time {} is given three times (two make a jump; a third is ambiguous)",
                    times[i]
                )));
            }
        } else if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(SignalError(format!(
                "times must increase strictly: {} follows {}",
                times[i + 1],
                times[i]
            )));
        }
        Ok(Signal {
            times,
            values,
            interpolation: Interpolation::Hold,
        })
    }

    /// A signal that never changes.
    pub fn constant(value: f64) -> Signal {
        Signal {
            times: vec![0.0],
            values: vec![value],
            interpolation: Interpolation::Hold,
        }
    }

    /// The same table read with `interpolation`.
    pub fn interpolated(mut self, interpolation: Interpolation) -> Signal {
        self.interpolation = interpolation;
        self
    }

    /// How values between breakpoints are found.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        // Index of the first breakpoint strictly after t: at a jump, the later value.
        self.at(self.times.partition_point(|&ti| ti <= t), t)
    }

    /// [`Signal::value`] for times that mostly advance, as in a run: `hint` holds the index
    /// the previous call found, which is tried (and its successor) before a search.
    #[inline]
    pub fn value_near(&self, t: f64, hint: &mut usize) -> f64 {
        let times = &self.times;
        let brackets = |next: usize| {
            (next == 0 || times[next - 1] <= t) && times.get(next).is_none_or(|&tn| tn > t)
        };
        let next = match *hint {
            h if h <= times.len() && brackets(h) => h,
            h if h < times.len() && brackets(h + 1) => h + 1,
            _ => times.partition_point(|&ti| ti <= t),
        };
        *hint = next;
        self.at(next, t)
    }

    /// The value at `t`, given `next`, the index of the first breakpoint after `t`.
    #[inline]
    fn at(&self, next: usize, t: f64) -> f64 {
        if next == 0 || next == self.times.len() || self.interpolation == Interpolation::Hold {
            return self.values[next.saturating_sub(1)];
        }
        // times[next - 1] <= t < times[next], so the span is positive.
        let (t0, t1) = (self.times[next - 1], self.times[next]);
        let (v0, v1) = (self.values[next - 1], self.values[next]);
        v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
    }

    /// The value just before `t` (the left limit): differs from [`Signal::value`] only where
    /// the signal jumps at `t`.
    pub fn value_before(&self, t: f64) -> f64 {
        // The first breakpoint at or after t.
        let i = self.times.partition_point(|&ti| ti < t);
        match self.interpolation {
            _ if i == 0 => self.values[0],
            Interpolation::Hold => self.values[i - 1],
            Interpolation::Linear if i < self.times.len() && self.times[i] == t => self.values[i],
            Interpolation::Linear => self.value(t),
        }
    }

    /// Breakpoint times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Breakpoint values.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The same table with every value passed through `f` (a unit conversion); the caller
    /// checks that the values stay finite.
    pub fn mapped(&self, f: impl Fn(f64) -> f64) -> Signal {
        Signal {
            times: self.times.clone(),
            values: self.values.iter().map(|&v| f(v)).collect(),
            interpolation: self.interpolation,
        }
    }

    /// The same table with every value multiplied by `factor` (unit conversion).
    pub fn scaled(&self, factor: f64) -> Signal {
        Signal {
            times: self.times.clone(),
            values: self.values.iter().map(|v| v * factor).collect(),
            interpolation: self.interpolation,
        }
    }
}

/// A named source feeding one or more unit inputs (`instance.variable`).
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    pub name: String,
    pub signal: Signal,
    pub targets: Vec<String>,
    /// [`InterpolationRule::ByTarget`]: the master chooses the signal's interpolation from
    /// its targets when it validates the system.
    pub rule: InterpolationRule,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_near_agrees_with_value_whatever_the_hint() {
        let hold = Signal::with_jumps(vec![0.0, 1.0, 1.0, 2.5], vec![3.0, -1.0, 4.0, 7.0]).unwrap();
        let linear = hold.clone().interpolated(Interpolation::Linear);
        // Forward in small steps (the run's pattern), then backwards, then jumps: each call
        // keeps the hint of the one before, so stale hints of every kind are exercised.
        let mut ts: Vec<f64> = (-10..=300).map(|k| k as f64 * 0.01).collect();
        ts.extend(ts.clone().iter().rev());
        ts.extend([2.5, 0.0, 1.0, -1.0, 9.0, 1.0, 0.999, 2.4999]);
        for s in [&hold, &linear] {
            let mut hint = 0;
            for &t in &ts {
                assert_eq!(
                    s.value_near(t, &mut hint).to_bits(),
                    s.value(t).to_bits(),
                    "t = {t}"
                );
            }
            let mut wild = usize::MAX;
            assert_eq!(s.value_near(1.5, &mut wild), s.value(1.5));
        }
    }

    #[test]
    fn value_holds_last_breakpoint() {
        let s = Signal::new(vec![0.0, 1.0, 2.5], vec![3.0, -1.0, 7.0]).unwrap();
        assert_eq!(s.value(-1.0), 3.0);
        assert_eq!(s.value(0.0), 3.0);
        assert_eq!(s.value(0.999), 3.0);
        assert_eq!(s.value(1.0), -1.0);
        assert_eq!(s.value(2.4999), -1.0);
        assert_eq!(s.value(2.5), 7.0);
        assert_eq!(s.value(1e9), 7.0);
    }

    #[test]
    fn rejects_bad_tables() {
        assert!(Signal::new(vec![], vec![]).is_err());
        assert!(
            Signal::new(vec![0.0, 1.0], vec![1.0])
                .unwrap_err()
                .0
                .contains("2 times but 1 values")
        );
        assert!(
            Signal::new(vec![0.0, 0.0], vec![1.0, 2.0])
                .unwrap_err()
                .0
                .contains("increase")
        );
        assert!(
            Signal::new(vec![0.0, f64::NAN], vec![1.0, 2.0])
                .unwrap_err()
                .0
                .contains("time #2")
        );
        assert!(
            Signal::new(vec![0.0], vec![f64::INFINITY])
                .unwrap_err()
                .0
                .contains("value #1")
        );
    }
}
