//! Why a HIL run stopped, and the run-time checks that stop it beyond the wiring's envelope
//! and encoder-jump limits: a stalled axis (stuck encoder) and a DAC read-back mismatch.

use mf624::{Axis, Motor};
use realtime::signals;
use serde::Serialize;
use std::fmt;

/// The reason the loop ended. Every variant except [`StopReason::Completed`] and a SIGINT
/// ends the process with a non-zero status.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", content = "detail", rename_all = "snake_case")]
pub enum StopReason {
    /// The scenario ran to its stop time.
    Completed,
    /// SIGINT or SIGTERM.
    Signal(i32),
    /// A safety limit: envelope, encoder jump, stall, DAC read-back.
    Safety(String),
    /// A card access failed (e.g. ADC timeout).
    Card(String),
    /// The overrun policy stopped the loop.
    Overrun(String),
    /// The emulated world failed.
    World(String),
    /// The master ended the run without finishing it (another unit failed, or a panic
    /// unwound through the loop).
    Aborted(String),
}

impl StopReason {
    /// The process exit status: 0 for a completed run or Ctrl-C, 128 + 15 for SIGTERM, 2 for
    /// every other early stop (the code `simulate` uses for a run that stopped early).
    pub fn exit_code(&self) -> i32 {
        match self {
            StopReason::Completed => 0,
            StopReason::Signal(s) if *s == libc::SIGINT || *s == signals::LIVE_STOP => 0,
            StopReason::Signal(s) => 128 + s,
            _ => 2,
        }
    }
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::Completed => f.write_str("completed"),
            StopReason::Signal(s) => write!(f, "stopped by {}", signals::name(*s)),
            StopReason::Safety(m) => write!(f, "safety stop: {m}"),
            StopReason::Card(m) => write!(f, "card error: {m}"),
            StopReason::Overrun(m) => write!(f, "overrun policy: {m}"),
            StopReason::World(m) => write!(f, "emulated plant: {m}"),
            StopReason::Aborted(m) => write!(f, "aborted: {m}"),
        }
    }
}

/// Detects an axis that does not move although its motor is at full thrust.
#[derive(Debug, Clone)]
pub struct StallMonitor {
    axis: Axis,
    motor: Motor,
    limit_s: f64,
    threshold_v: f64,
    /// Since when the motor has been saturated, and the count then.
    since: Option<(f64, i64)>,
}

impl StallMonitor {
    /// `threshold_v`: the |voltage| from which the motor counts as saturated.
    pub fn new(axis: Axis, motor: Motor, limit_s: f64, threshold_v: f64) -> Self {
        StallMonitor {
            axis,
            motor,
            limit_s,
            threshold_v,
            since: None,
        }
    }

    /// One period: the voltage held on the motor and the axis's count afterwards at time `t`.
    pub fn check(&mut self, t: f64, volts: f64, count: i64) -> Result<(), String> {
        if volts.abs() < self.threshold_v {
            self.since = None;
            return Ok(());
        }
        match self.since {
            Some((_, c0)) if (count - c0).abs() > 1 => self.since = Some((t, count)),
            Some((t0, _)) if t - t0 >= self.limit_s => {
                let motor = if self.motor == Motor::U1 { "u1" } else { "u2" };
                return Err(format!(
                    "{} encoder shows no motion for {:.2} s while {motor} is at {volts:.2} V (stuck encoder or blocked axis)",
                    self.axis,
                    t - t0
                ));
            }
            Some(_) => {}
            None => self.since = Some((t, count)),
        }
        Ok(())
    }
}

/// Detects an elevation that does not move although the main motor's command cannot hold the
/// body where the encoder says: below the band of commands that can hold it anywhere, the body
/// must sink (unless it rests on the lower stop, where it started); above it, it must rise.
/// A frozen encoder under a controller that never saturates (pid) is caught this way. A body
/// that never leaves the lower stop (pd, with no gravity compensation) shows nothing a stuck
/// encoder would change: no check can tell the two apart.
#[derive(Debug, Clone)]
pub struct HoldMonitor {
    band: [f64; 2],
    limit_s: f64,
    /// The count of the starting rest on the lower stop.
    rest: Option<i64>,
    since: Option<(f64, i64)>,
}

impl HoldMonitor {
    /// `band`: the main-motor commands \[MU\] between which the body can hold still.
    pub fn new(band: [f64; 2], limit_s: f64) -> Self {
        HoldMonitor {
            band,
            limit_s,
            rest: None,
            since: None,
        }
    }

    /// One period: the command `u1` held and the elevation's count afterwards at time `t`.
    pub fn check(&mut self, t: f64, u1: f64, count: i64) -> Result<(), String> {
        let rest = *self.rest.get_or_insert(count);
        let sinking = u1 < self.band[0] && (count - rest).abs() > 1;
        let rising = u1 > self.band[1];
        if !(sinking || rising) {
            self.since = None;
            return Ok(());
        }
        match self.since {
            Some((_, c0)) if (count - c0).abs() > 1 => self.since = Some((t, count)),
            Some((t0, _)) if t - t0 >= self.limit_s => {
                let [lo, hi] = self.band;
                return Err(format!(
                    "psi encoder shows no motion for {:.2} s while u1 = {u1:.3} MU, outside the \
                     commands that can hold the body ({lo}..{hi} MU): stuck encoder or blocked axis",
                    t - t0
                ));
            }
            Some(_) => {}
            None => self.since = Some((t, count)),
        }
        Ok(())
    }
}

/// Compares the read-back voltages of the motor DACs with those written.
pub fn check_loopback(written: [f64; 2], read: [f64; 2], tolerance_v: f64) -> Result<(), String> {
    for (k, (w, r)) in written.iter().zip(read).enumerate() {
        let diff = (w - r).abs();
        if diff.is_nan() || diff > tolerance_v {
            return Err(format!(
                "DAC read-back of u{}: wrote {w:.3} V, the ADC reads {r:.3} V (dead DAC channel or amplifier input)",
                k + 1
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes() {
        assert_eq!(StopReason::Completed.exit_code(), 0);
        assert_eq!(StopReason::Signal(libc::SIGINT).exit_code(), 0);
        assert_eq!(StopReason::Signal(libc::SIGTERM).exit_code(), 143);
        assert_eq!(StopReason::Safety("x".into()).exit_code(), 2);
        assert_eq!(StopReason::Aborted("x".into()).exit_code(), 2);
        assert_eq!(
            StopReason::Signal(libc::SIGTERM).to_string(),
            "stopped by SIGTERM"
        );
    }

    #[test]
    fn stall_needs_saturation_and_no_motion_for_the_whole_time() {
        let mut m = StallMonitor::new(Axis::Psi, Motor::U1, 1.0, 9.5);
        // Saturated but moving: fine.
        for i in 0..3000 {
            m.check(i as f64 * 1e-3, 10.0, i / 10).unwrap();
        }
        // Not saturated and not moving: fine.
        let mut m = StallMonitor::new(Axis::Psi, Motor::U1, 1.0, 9.5);
        for i in 0..3000 {
            m.check(i as f64 * 1e-3, 9.0, 7).unwrap();
        }
        // Saturated, one count of noise, no motion: trips after 1 s.
        let mut m = StallMonitor::new(Axis::Psi, Motor::U1, 1.0, 9.5);
        let mut tripped = None;
        for i in 0..3000 {
            if m.check(i as f64 * 1e-3, -9.8, 7 + (i % 2)).is_err() {
                tripped = Some(i);
                break;
            }
        }
        assert_eq!(tripped, Some(1000));
        let e = m.check(1.0, 10.0, 7).unwrap_err();
        assert!(
            e.starts_with("psi encoder shows no motion") && e.contains("u1"),
            "{e}"
        );
    }

    #[test]
    fn a_command_that_cannot_hold_the_body_needs_motion() {
        let band = [0.2, 0.9];
        // On the lower stop where it started, no thrust and no motion is right.
        let mut m = HoldMonitor::new(band, 1.0);
        for i in 0..3000 {
            m.check(i as f64 * 1e-3, 0.0, 0).unwrap();
        }
        // Within the band the body may hold still anywhere.
        let mut m = HoldMonitor::new(band, 1.0);
        m.check(0.0, 0.5, 0).unwrap();
        for i in 0..3000 {
            m.check(i as f64 * 1e-3, 0.5, 340).unwrap();
        }
        // Held in the air (340 counts above the start) with no thrust: trips after 1 s.
        let mut m = HoldMonitor::new(band, 1.0);
        m.check(0.0, 0.5, 0).unwrap();
        let trip = (1..3000).find(|&i| m.check(i as f64 * 1e-3, 0.0, 340).is_err());
        assert_eq!(trip, Some(1001));
        // Full thrust with no motion trips too, even on the stop.
        let mut m = HoldMonitor::new(band, 1.0);
        let e = (0..3000)
            .find_map(|i| m.check(i as f64 * 1e-3, 0.95, 0).err())
            .unwrap();
        assert!(
            e.contains("u1 = 0.950 MU") && e.contains("stuck encoder"),
            "{e}"
        );
        // Moving, the command may be anything.
        let mut m = HoldMonitor::new(band, 1.0);
        for i in 0..3000 {
            m.check(i as f64 * 1e-3, 0.0, 340 - i / 10).unwrap();
        }
    }

    #[test]
    fn loopback_tolerance() {
        assert!(check_loopback([5.0, -2.0], [5.1, -2.1], 0.2).is_ok());
        let e = check_loopback([5.0, -2.0], [5.0, 0.0], 0.2).unwrap_err();
        assert!(e.contains("u2") && e.contains("-2.000"), "{e}");
        assert!(check_loopback([0.0, 0.0], [f64::NAN, 0.0], 0.2).is_err());
    }
}
