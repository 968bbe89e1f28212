//! The progress line of a wall-clock run: time, each axis's error, missed deadlines and the
//! last wake-up latency, redrawn on a terminal (a line every few seconds otherwise), from a
//! thread of its own reading the loop's [`Board`].

use experiment::board::Board;
use experiment::fmi::DisplayUnit;
use std::io::{IsTerminal, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A running progress line; [`ProgressLine::finish`] clears it.
pub struct ProgressLine {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// The line's text.
pub fn text(board: &Board, stop_time: f64, axes: &[(String, DisplayUnit)], paced: bool) -> String {
    let r = board.read();
    let mut s = format!("t = {:.2} / {stop_time} s", r.time);
    for ((name, scale), e) in axes.iter().zip(r.errors) {
        s.push_str(&format!(
            ", {name} error {:+.3} {}",
            e * scale.factor,
            scale.name
        ));
    }
    s.push_str(&format!(", {} missed deadline(s)", r.missed));
    if paced && r.latency_max_ns > 0 {
        s.push_str(&format!(
            ", wake-up latency {:.0} µs (max {:.0} µs)",
            r.latency_ns as f64 / 1e3,
            r.latency_max_ns as f64 / 1e3
        ));
    }
    s
}

impl ProgressLine {
    /// Starts drawing to standard error (normal scheduling, off CPU `avoid`).
    pub fn start(
        board: Arc<Board>,
        stop_time: f64,
        axes: Vec<(String, DisplayUnit)>,
        avoid: Option<usize>,
    ) -> ProgressLine {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let tty = std::io::stderr().is_terminal();
        let thread = std::thread::Builder::new()
            .name("progress".into())
            .spawn(move || {
                realtime::helper_thread(avoid);
                let every = if tty {
                    Duration::from_millis(250)
                } else {
                    Duration::from_secs(5)
                };
                let mut last = Instant::now();
                while !flag.load(Ordering::Relaxed) {
                    std::thread::sleep(Duration::from_millis(50));
                    if last.elapsed() < every {
                        continue;
                    }
                    last = Instant::now();
                    let line = text(&board, stop_time, &axes, true);
                    let mut err = std::io::stderr().lock();
                    let _ = if tty {
                        write!(err, "\r\x1b[K{line}")
                    } else {
                        writeln!(err, "{line}")
                    };
                    let _ = err.flush();
                }
                if tty {
                    let _ = write!(std::io::stderr(), "\r\x1b[K");
                }
            })
            .ok();
        ProgressLine { stop, thread }
    }

    /// Stops the drawing thread and clears the line.
    pub fn finish(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_shows_time_errors_in_display_units_and_deadlines() {
        let b = Board::default();
        b.row(12.5, &[0.01, -0.02]);
        b.period(12_500, 3, 42_000);
        let deg = DisplayUnit {
            name: "deg".into(),
            factor: 180.0 / std::f64::consts::PI,
            offset: 0.0,
        };
        let axes = vec![("psi".to_string(), deg.clone()), ("phi".to_string(), deg)];
        let s = text(&b, 60.0, &axes, true);
        assert_eq!(
            s,
            "t = 12.50 / 60 s, psi error +0.573 deg, phi error -1.146 deg, 3 missed deadline(s), \
             wake-up latency 42 µs (max 42 µs)"
        );
        assert!(!text(&b, 60.0, &axes, false).contains("latency"));
    }
}
