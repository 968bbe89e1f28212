//! Changes asked for while a run goes on (a live view, a test harness): a [`Steering`] is
//! polled at every communication point, before the step, and each [`Change`] is checked as a
//! `[[events]]` entry or a source is, then applied or refused with a reason. A refusal leaves
//! the run going; an FMU that fails to take a checked value ends it, as any failing call does.

/// One change.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// `instance.variable` = `value`: a tunable parameter (as `[[events]]` may set).
    Set { variable: String, value: f64 },
    /// The source `name` (a reference) goes from its value at the point of the change to `to`:
    /// at once when `ramp_s` is 0, else linearly over `ramp_s` seconds; then it holds `to` for
    /// the rest of the run, its table's later breakpoints set aside.
    Source { name: String, to: f64, ramp_s: f64 },
}

impl std::fmt::Display for Change {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Change::Set { variable, value } => write!(f, "{variable} = {value}"),
            Change::Source { name, to, ramp_s } if *ramp_s > 0.0 => {
                write!(f, "{name} ramps to {to} over {ramp_s} s")
            }
            Change::Source { name, to, .. } => write!(f, "{name} steps to {to}"),
        }
    }
}

/// Where a run's changes come from, and where their outcomes go.
pub trait Steering {
    /// The next change to apply at communication point `t`, if any; called until `None`.
    fn next(&mut self, t: f64) -> Option<Change>;
    /// What became of `change` at `t`: applied (the text logged in the change column), or
    /// refused and why.
    fn outcome(&mut self, t: f64, change: &Change, result: &Result<String, String>);
}

/// A source taken over by a [`Change::Source`] at `t0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ramp {
    pub t0: f64,
    pub from: f64,
    pub to: f64,
    pub ramp_s: f64,
}

impl Ramp {
    pub fn value(&self, t: f64) -> f64 {
        if self.ramp_s <= 0.0 || t >= self.t0 + self.ramp_s {
            return self.to;
        }
        let f = ((t - self.t0) / self.ramp_s).clamp(0.0, 1.0);
        self.from + (self.to - self.from) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_goes_linearly_then_holds_and_a_step_is_at_once() {
        let r = Ramp {
            t0: 2.0,
            from: 1.0,
            to: 3.0,
            ramp_s: 4.0,
        };
        assert_eq!(r.value(2.0), 1.0);
        assert_eq!(r.value(3.0), 1.5);
        assert_eq!(r.value(6.0), 3.0);
        assert_eq!(r.value(60.0), 3.0);
        let s = Ramp { ramp_s: 0.0, ..r };
        assert_eq!(s.value(2.0), 3.0);
        assert_eq!(
            Change::Source {
                name: "psi_ref".into(),
                to: 0.2,
                ramp_s: 1.5
            }
            .to_string(),
            "psi_ref ramps to 0.2 over 1.5 s"
        );
    }
}
