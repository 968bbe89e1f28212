//! The terminal's progress bar of a long run.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Shows an indicatif bar once a run has taken more than a second, on a terminal only.
pub(super) struct Progress {
    pub(super) bar: indicatif::ProgressBar,
    started: Instant,
    enabled: bool,
    shown: bool,
    t0: f64,
    h: f64,
    rows: u64,
}

impl Progress {
    pub(super) fn new(enabled: bool, steps: usize, t0: f64, h: f64) -> Progress {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(steps as u64),
            indicatif::ProgressDrawTarget::hidden(),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} steps, {elapsed} elapsed, ETA {eta}",
        ) {
            bar.set_style(style);
        }
        Progress {
            bar,
            started: Instant::now(),
            enabled: enabled && std::io::stderr().is_terminal(),
            shown: false,
            t0,
            h,
            rows: 0,
        }
    }

    /// Called every row; draws every thousandth (a clock read per step would cost more than
    /// the master's own work).
    pub(super) fn update(&mut self, t: f64) {
        self.rows += 1;
        if !self.rows.is_multiple_of(1000) {
            return;
        }
        if self.enabled && !self.shown && self.started.elapsed() > Duration::from_secs(1) {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar
            .set_position(((t - self.t0) / self.h).round().max(0.0) as u64);
    }
}
