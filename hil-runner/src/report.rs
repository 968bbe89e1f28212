//! Plain-text metrics tables for the terminal.

use crate::metrics::{AxisMetrics, RunMetrics};
use std::fmt::Write;

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Axes in display order: elevation, azimuth, then any others by name.
fn axes_in_order(m: &RunMetrics) -> Vec<(&String, &AxisMetrics)> {
    let rank = |n: &str| match n {
        "psi" => 0,
        "phi" => 1,
        _ => 2,
    };
    let mut v: Vec<_> = m.axes.iter().collect();
    v.sort_by_key(|(n, _)| rank(n));
    v
}

/// One run: a row per axis and per motor.
pub fn table(m: &RunMetrics) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {} | mode {} | stop {} s | step {} s | wall {:.3} s",
        m.scenario, m.mode, m.stop_time, m.step, m.wall_time_s
    );
    if let Some(e) = &m.error {
        let _ = writeln!(s, "STOPPED EARLY: {e}");
    }
    let _ = writeln!(
        s,
        "{:<6} {:>12} {:>12} {:>12} {:>11} {:>11} {:>11}",
        "axis",
        "IAE [rad s]",
        "ISE [rad2 s]",
        "max|e| [deg]",
        "overshoot%",
        "settle [s]",
        "steady %"
    );
    for (name, a) in axes_in_order(m) {
        let _ = writeln!(
            s,
            "{:<6} {:>12.5} {:>12.6} {:>12.3} {:>11.2} {:>11.3} {:>11.3}",
            name,
            a.iae,
            a.ise,
            a.max_abs_error * DEG,
            a.overshoot_pct,
            a.settling_time_s,
            a.steady_state_error_pct
        );
    }
    let _ = writeln!(s, "{:<6} {:>12} {:>12}", "motor", "effort", "strain");
    for (name, mo) in &m.motors {
        let _ = writeln!(s, "{:<6} {:>12.4} {:>12.4}", name, mo.effort, mo.strain);
    }
    s
}

/// Several runs side by side: one row per run and axis, then per run and motor.
pub fn compare_table(runs: &[(&str, &RunMetrics)]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<6} {:<6} {:>12} {:>12} {:>12} {:>11} {:>11} {:>11}",
        "mode",
        "axis",
        "IAE [rad s]",
        "ISE [rad2 s]",
        "max|e| [deg]",
        "overshoot%",
        "settle [s]",
        "steady %"
    );
    for (mode, m) in runs {
        for (name, a) in axes_in_order(m) {
            let _ = writeln!(
                s,
                "{:<6} {:<6} {:>12.5} {:>12.6} {:>12.3} {:>11.2} {:>11.3} {:>11.3}",
                mode,
                name,
                a.iae,
                a.ise,
                a.max_abs_error * DEG,
                a.overshoot_pct,
                a.settling_time_s,
                a.steady_state_error_pct
            );
        }
    }
    let _ = writeln!(
        s,
        "{:<6} {:<6} {:>12} {:>12}",
        "mode", "motor", "effort", "strain"
    );
    for (mode, m) in runs {
        for (name, mo) in &m.motors {
            let _ = writeln!(
                s,
                "{:<6} {:<6} {:>12.4} {:>12.4}",
                mode, name, mo.effort, mo.strain
            );
        }
        if let Some(e) = &m.error {
            let _ = writeln!(s, "{mode}: STOPPED EARLY: {e}");
        }
    }
    s
}
