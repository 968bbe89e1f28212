//! Faults injected into the emulated card from the command line, each switched on at a
//! master time: `KIND@T[:ARG[:ARG]]`.
//!
//! | spec | effect on the emulated card | caught by |
//! |---|---|---|
//! | `encoder-stuck@T[:psi\|phi]` | the axis's IRC counter stops counting | stall check |
//! | `encoder-jump@T[:psi\|phi][:N]` | N spurious counts (default 1000) | jump check |
//! | `dac-dead@T[:u1\|u2]` | the motor's DAC output stays at 0 V | DAC read-back |
//! | `adc-timeout@T` | EOLC never clears | ADC timeout |
//! | `delay@T:US` | every register access takes US µs more | overrun policy |
//! | `panic@T` | the control loop panics (tests unwinding) | drop guard |
//!
//! Axis and motor default to psi and u1.

use mf624::{Axis, Motor};
use std::fmt;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// The axis's IRC counter stops counting.
    EncoderStuck(Axis),
    /// The axis's counter jumps by this many spurious counts, once.
    EncoderJump(Axis, i64),
    /// The motor's DAC output stays at 0 V whatever is written.
    DacDead(Motor),
    /// The ADC's end-of-conversion flag never clears.
    AdcTimeout,
    /// Extra latency of every register access \[µs\].
    Delay(f64),
    /// The control loop panics (to test that unwinding zeroes the card).
    Panic,
}

/// A fault and the master time it starts at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultSpec {
    /// What goes wrong.
    pub kind: FaultKind,
    /// The master time it starts at \[s\].
    pub at: f64,
}

/// Default size of an injected encoder jump \[counts\].
pub const DEFAULT_JUMP_COUNTS: i64 = 1000;

impl fmt::Display for FaultSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let motor = |m: Motor| if m == Motor::U1 { "u1" } else { "u2" };
        match self.kind {
            FaultKind::EncoderStuck(a) => write!(f, "encoder-stuck@{}:{a}", self.at),
            FaultKind::EncoderJump(a, n) => write!(f, "encoder-jump@{}:{a}:{n}", self.at),
            FaultKind::DacDead(m) => write!(f, "dac-dead@{}:{}", self.at, motor(m)),
            FaultKind::AdcTimeout => write!(f, "adc-timeout@{}", self.at),
            FaultKind::Delay(us) => write!(f, "delay@{}:{us}", self.at),
            FaultKind::Panic => write!(f, "panic@{}", self.at),
        }
    }
}

impl std::str::FromStr for FaultSpec {
    type Err = String;

    fn from_str(spec: &str) -> Result<FaultSpec, String> {
        let bad = |why: &str| format!("--fault '{spec}': {why}");
        let (kind, rest) = spec
            .split_once('@')
            .ok_or_else(|| bad("expected KIND@TIME[:ARG]"))?;
        let mut parts = rest.split(':');
        let at: f64 = parts
            .next()
            .and_then(|t| t.trim().parse().ok())
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| bad("the time after '@' must be a number >= 0"))?;
        let args: Vec<&str> = parts.map(str::trim).collect();
        let mut axis = Axis::Psi;
        let mut motor = Motor::U1;
        let mut number: Option<f64> = None;
        for a in &args {
            match *a {
                "psi" => axis = Axis::Psi,
                "phi" => axis = Axis::Phi,
                "u1" => motor = Motor::U1,
                "u2" => motor = Motor::U2,
                n => match n.parse::<f64>() {
                    Ok(x) if x.is_finite() && number.is_none() => number = Some(x),
                    _ => return Err(bad(&format!("unknown argument '{n}'"))),
                },
            }
        }
        let kind = match kind.trim() {
            "encoder-stuck" => FaultKind::EncoderStuck(axis),
            "encoder-jump" => {
                let n = number.unwrap_or(DEFAULT_JUMP_COUNTS as f64);
                if n.fract() != 0.0 || n == 0.0 || n.abs() > 1e9 {
                    return Err(bad("the jump must be a non-zero whole number of counts"));
                }
                FaultKind::EncoderJump(axis, n as i64)
            }
            "dac-dead" => FaultKind::DacDead(motor),
            "adc-timeout" => FaultKind::AdcTimeout,
            "delay" => match number {
                Some(us) if us > 0.0 && us <= 1e6 => FaultKind::Delay(us),
                _ => {
                    return Err(bad(
                        "delay needs the extra latency in µs, 0 < US <= 1e6 (delay@T:US)",
                    ));
                }
            },
            "panic" => FaultKind::Panic,
            other => {
                return Err(bad(&format!(
                    "unknown fault '{other}' (encoder-stuck, encoder-jump, dac-dead, adc-timeout, delay, panic)"
                )));
            }
        };
        Ok(FaultSpec { kind, at })
    }
}

/// The faults of a run, each applied once when the master time reaches it.
#[derive(Debug, Clone, Default)]
pub struct FaultSchedule {
    pending: Vec<FaultSpec>,
}

impl FaultSchedule {
    /// The schedule of `faults`, in time order.
    pub fn new(mut faults: Vec<FaultSpec>) -> Self {
        faults.sort_by(|a, b| a.at.total_cmp(&b.at));
        FaultSchedule { pending: faults }
    }

    /// Removes and returns the faults due at master time `t`.
    pub fn due(&mut self, t: f64) -> Vec<FaultSpec> {
        let n = self.pending.partition_point(|f| f.at <= t + 1e-12);
        self.pending.drain(..n).collect()
    }

    /// Whether every fault has been handed out.
    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_kind_with_defaults() {
        let p = |s: &str| s.parse::<FaultSpec>().unwrap();
        assert_eq!(
            p("encoder-stuck@2.5"),
            FaultSpec {
                kind: FaultKind::EncoderStuck(Axis::Psi),
                at: 2.5
            }
        );
        assert_eq!(
            p("encoder-stuck@1:phi").kind,
            FaultKind::EncoderStuck(Axis::Phi)
        );
        assert_eq!(
            p("encoder-jump@3").kind,
            FaultKind::EncoderJump(Axis::Psi, 1000)
        );
        assert_eq!(
            p("encoder-jump@3:phi:-200").kind,
            FaultKind::EncoderJump(Axis::Phi, -200)
        );
        assert_eq!(p("dac-dead@0:u2").kind, FaultKind::DacDead(Motor::U2));
        assert_eq!(p("adc-timeout@4").kind, FaultKind::AdcTimeout);
        assert_eq!(p("delay@1:250").kind, FaultKind::Delay(250.0));
        assert_eq!(p("panic@0.1").kind, FaultKind::Panic);
        // Display is parseable back.
        for s in ["encoder-jump@3:phi:-200", "dac-dead@0:u2", "delay@1:250"] {
            assert_eq!(p(&p(s).to_string()), p(s));
        }
    }

    #[test]
    fn bad_specs_name_the_problem() {
        let e = |s: &str| s.parse::<FaultSpec>().unwrap_err();
        assert!(e("encoder-stuck").contains("KIND@TIME"));
        assert!(e("encoder-stuck@-1").contains("time"));
        assert!(e("warp@1").contains("unknown fault 'warp'"));
        assert!(e("delay@1").contains("delay needs"));
        assert!(e("encoder-jump@1:0.5").contains("whole number"));
        assert!(e("encoder-stuck@1:theta").contains("'theta'"));
    }

    #[test]
    fn schedule_releases_faults_in_time_order_once() {
        let mut s = FaultSchedule::new(vec![
            "adc-timeout@2".parse().unwrap(),
            "panic@1".parse().unwrap(),
        ]);
        assert!(s.due(0.999).is_empty());
        assert_eq!(
            s.due(1.0).iter().map(|f| f.kind).collect::<Vec<_>>(),
            vec![FaultKind::Panic]
        );
        assert!(s.due(1.5).is_empty());
        assert_eq!(s.due(10.0).len(), 1);
        assert!(s.is_empty());
    }
}
