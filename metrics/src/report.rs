//! Plain-text metrics tables for the terminal.

use crate::{AxisMetrics, RunMetrics};
use std::fmt::Write;

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// A figure with `decimals` places, or `-` when there was nothing to take it from.
fn figure(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.decimals$}"))
}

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

/// Rows per axis then per motor of `runs`; each run's label (the mode) leads its rows when
/// given. Shared by the one-run table and the comparison.
fn rows(s: &mut String, runs: &[(Option<&str>, &RunMetrics)]) {
    let labelled = runs.iter().any(|(l, _)| l.is_some());
    let lead = |s: &mut String, label: &str| {
        if labelled {
            let _ = write!(s, "{label:<6} ");
        }
    };
    // A table without rows says nothing: an experiment without axes or motors has none.
    let any_axes = runs.iter().any(|(_, m)| !m.axes.is_empty());
    let any_motors = runs.iter().any(|(_, m)| !m.motors.is_empty());
    if any_axes {
        axis_rows(s, runs, &lead);
    }
    if any_motors {
        lead(s, "mode");
        let _ = writeln!(s, "{:<6} {:>12} {:>12}", "motor", "effort", "strain");
        for (label, m) in runs {
            for (name, mo) in &m.motors {
                lead(s, label.unwrap_or(""));
                let _ = writeln!(s, "{:<6} {:>12.4} {:>12.4}", name, mo.effort, mo.strain);
            }
        }
    }
}

fn axis_rows(
    s: &mut String,
    runs: &[(Option<&str>, &RunMetrics)],
    lead: &dyn Fn(&mut String, &str),
) {
    // One table a unit: a header names its figures' units, so axes of other units (or of
    // none) never sit under a header that is wrong for them.
    let mut units: Vec<Option<&str>> = Vec::new();
    for (_, m) in runs {
        for (_, a) in axes_in_order(m) {
            if !units.contains(&a.unit.as_deref()) {
                units.push(a.unit.as_deref());
            }
        }
    }
    for unit in units {
        // Radians are shown in degrees where a reader compares them with a reference.
        let (iae, ise, max, scale) = match unit {
            Some("rad") => (
                "IAE [rad s]".into(),
                "ISE [rad2 s]".into(),
                "max|e| [deg]".into(),
                DEG,
            ),
            Some(u) => (
                format!("IAE [{u} s]"),
                format!("ISE [{u}2 s]"),
                format!("max|e| [{u}]"),
                1.0,
            ),
            None => ("IAE".into(), "ISE".into(), "max|e|".into(), 1.0),
        };
        lead(s, "mode");
        let _ = writeln!(
            s,
            "{:<6} {:>12} {:>12} {:>12} {:>11} {:>11} {:>11}",
            "axis", iae, ise, max, "overshoot%", "settle [s]", "steady %"
        );
        for (label, m) in runs {
            for (name, a) in axes_in_order(m) {
                if a.unit.as_deref() != unit {
                    continue;
                }
                lead(s, label.unwrap_or(""));
                let _ = writeln!(
                    s,
                    "{:<6} {:>12.5} {:>12.6} {:>12} {:>11} {:>11} {:>11}",
                    name,
                    a.iae,
                    a.ise,
                    figure(a.max_abs_error.map(|e| e * scale), 3),
                    figure(a.overshoot_pct, 2),
                    figure(a.settling_time_s, 3),
                    figure(a.steady_state_error_pct, 3)
                );
            }
        }
    }
    for (label, m) in runs {
        let label = label.map_or(String::new(), |l| format!("{l}: "));
        for (name, a) in axes_in_order(m) {
            // One line per axis, however many segments: a reference that changes often (a
            // staircase of short steps) would otherwise print one per step.
            let short: Vec<_> = a.segments.iter().filter(|g| g.too_short).collect();
            let span = |g: &crate::SegmentMetrics| format!("from {} s to {} s", g.start_s, g.end_s);
            let _ = match short[..] {
                [] => Ok(()),
                [one] => writeln!(
                    s,
                    "{label}{name}: the segment {} is too short to settle; not counted",
                    span(one)
                ),
                [first, .., last] => writeln!(
                    s,
                    "{label}{name}: {} segments are too short to settle (the first {}, the last \
                     {}); not counted",
                    short.len(),
                    span(first),
                    span(last)
                ),
            };
        }
    }
}

/// What an axis whose reference is not piecewise constant says, once (the run's warning):
/// which of its segments ramp, and that they have no step figures.
pub fn ramp_note(a: &AxisMetrics) -> Option<String> {
    if a.reference_piecewise_constant {
        return None;
    }
    let ramps: Vec<_> = a.segments.iter().filter(|g| g.ramp).collect();
    let spans: Vec<String> = ramps
        .iter()
        .take(3)
        .map(|g| format!("{} s to {} s", g.start_s, g.end_s))
        .collect();
    let more = match ramps.len() {
        n if n > 3 => format!(" and {} more", n - 3),
        _ => String::new(),
    };
    Some(format!(
        "the reference is not piecewise constant: it ramps from {}{more}; a ramp is one \
         segment without step figures (overshoot, settling, steady-state error come from the \
         held segments only)",
        spans.join(", ")
    ))
}

/// The line for standard error when a run (of `label`) stopped early: the figures then cover
/// the part that ran, and the table alone would not say so.
pub fn stopped_early(label: Option<&str>, m: &RunMetrics) -> Option<String> {
    let label = label.map_or(String::new(), |l| format!("{l}: "));
    m.error
        .as_ref()
        .map(|e| format!("error: {label}the run stopped early: {e}"))
}

/// One run: a row per axis and per motor.
pub fn table(m: &RunMetrics) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {} | mode {} | stop {} s | step {} s | wall {:.3} s",
        m.scenario, m.mode, m.stop_time, m.step, m.wall_time_s
    );
    if let Some(n) = &m.note {
        let _ = writeln!(s, "note: {n}");
    }
    rows(&mut s, &[(None, m)]);
    s
}

/// Several runs side by side: one row per run and axis, then per run and motor.
pub fn compare_table(runs: &[(&str, &RunMetrics)]) -> String {
    let mut s = String::new();
    let labelled: Vec<_> = runs.iter().map(|(l, m)| (Some(*l), *m)).collect();
    rows(&mut s, &labelled);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MotorMetrics;

    fn run(iae: f64) -> RunMetrics {
        let axis = AxisMetrics {
            iae,
            ise: 0.25,
            max_abs_error: Some(0.5),
            overshoot_pct: Some(12.5),
            settling_time_s: Some(3.0),
            steady_state_error_pct: Some(0.4),
            segments: vec![],
            reference_piecewise_constant: true,
            unit: Some("rad".into()),
        };
        RunMetrics {
            scenario: "paper".into(),
            mode: "dob".into(),
            stop_time: 60.0,
            step: 1e-3,
            wall_time_s: 0.25,
            axes: [("phi".to_string(), axis.clone()), ("psi".to_string(), axis)].into(),
            motors: [(
                "u1".to_string(),
                MotorMetrics {
                    effort: 2.0,
                    strain: 0.5,
                },
            )]
            .into(),
            error: None,
            note: None,
            provenance: None,
        }
    }

    #[test]
    fn one_run_lists_psi_first_with_the_error_in_degrees() {
        let t = table(&run(1.5));
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[0].starts_with("scenario paper | mode dob | stop 60 s"));
        assert!(lines[1].starts_with("axis "), "{t}");
        // 0.5 rad = 28.648°.
        let psi: Vec<&str> = lines[2].split_whitespace().collect();
        assert_eq!(
            psi,
            [
                "psi", "1.50000", "0.250000", "28.648", "12.50", "3.000", "0.400"
            ]
        );
        assert!(lines[3].starts_with("phi "));
        assert_eq!(
            lines[5].split_whitespace().collect::<Vec<_>>(),
            ["u1", "2.0000", "0.5000"]
        );
    }

    #[test]
    fn an_axis_of_another_unit_or_none_gets_a_header_of_its_own_and_no_degrees() {
        // A generic loop's axis (no unit) beside a radian one and one in metres: 0.5 stays 0.5
        // where it is not in radians, under a header that names no wrong unit.
        let mut m = run(1.5);
        let rad = m.axes["psi"].clone();
        let plain = AxisMetrics {
            unit: None,
            ..rad.clone()
        };
        let metres = AxisMetrics {
            unit: Some("m".into()),
            ..rad
        };
        m.axes = [
            ("psi".to_string(), m.axes["psi"].clone()),
            ("y".to_string(), plain),
            ("x".to_string(), metres),
        ]
        .into();
        let t = table(&m);
        let lines: Vec<Vec<&str>> = t.lines().map(|l| l.split_whitespace().collect()).collect();
        let at = |name: &str| lines.iter().position(|l| l.first() == Some(&name)).unwrap();
        let header_of = |name: &str| {
            let i = at(name);
            lines[..i]
                .iter()
                .rposition(|l| l.first() == Some(&"axis"))
                .unwrap()
        };
        assert_eq!(lines[at("psi")][3], "28.648", "{t}");
        assert!(lines[header_of("psi")].contains(&"[deg]"), "{t}");
        assert_eq!(lines[at("y")][3], "0.500", "{t}");
        assert_eq!(
            lines[header_of("y")][..4],
            ["axis", "IAE", "ISE", "max|e|"],
            "{t}"
        );
        assert_eq!(lines[at("x")][3], "0.500", "{t}");
        assert!(lines[header_of("x")].contains(&"[m]"), "{t}");
        assert_eq!(
            lines.iter().filter(|l| l.first() == Some(&"axis")).count(),
            3,
            "{t}"
        );
    }

    #[test]
    fn short_segments_are_one_line_per_axis_and_a_ramp_one_note() {
        // A staircase of 0.5 s steps over 3 s: six segments, each too short to settle.
        let t: Vec<f64> = (0..=3000).map(|i| f64::from(i) / 1000.0).collect();
        let r: Vec<f64> = t.iter().map(|&t| (t / 0.5).floor().min(5.0)).collect();
        let mut m = run(1.0);
        m.axes = [(
            "psi".to_string(),
            crate::axis_metrics(&t, &r, &r, crate::MIN_SEGMENT_S),
        )]
        .into();
        let text = table(&m);
        let short: Vec<&str> = text.lines().filter(|l| l.contains("too short")).collect();
        assert_eq!(
            short,
            [
                "psi: 6 segments are too short to settle (the first from 0 s to 0.5 s, the last \
              from 2.5 s to 3 s); not counted"
            ]
        );
        assert_eq!(ramp_note(&m.axes["psi"]), None);
        // A ramp from 0 to 3 s: said once, with where it ramps.
        let ramp: Vec<f64> = t.clone();
        let a = crate::axis_metrics(&t, &ramp, &ramp, crate::MIN_SEGMENT_S);
        let note = ramp_note(&a).unwrap();
        assert!(
            note.starts_with("the reference is not piecewise constant: it ramps from 0 s to 3 s;"),
            "{note}"
        );
    }

    #[test]
    fn a_run_without_axes_or_motors_prints_no_empty_tables() {
        let mut m = run(1.0);
        m.axes.clear();
        m.motors.clear();
        m.note = Some("instance 'x' asked to end the simulation at t = 9 s".into());
        let t = table(&m);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 2, "{t}");
        assert!(lines[0].starts_with("scenario paper"));
        assert_eq!(
            lines[1],
            "note: instance 'x' asked to end the simulation at t = 9 s"
        );
    }

    #[test]
    fn comparison_leads_every_row_with_its_mode() {
        let (a, mut b) = (run(1.0), run(2.0));
        b.error = Some("step 7 failed".into());
        let t = compare_table(&[("dob", &a), ("pd", &b)]);
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[0].starts_with("mode   axis "), "{t}");
        let firsts: Vec<(&str, &str)> = lines[1..5]
            .iter()
            .map(|l| {
                let mut w = l.split_whitespace();
                (w.next().unwrap(), w.next().unwrap())
            })
            .collect();
        assert_eq!(
            firsts,
            [("dob", "psi"), ("dob", "phi"), ("pd", "psi"), ("pd", "phi")]
        );
        assert!(lines[1].contains("1.00000") && lines[3].contains("2.00000"));
        assert!(lines[5].starts_with("mode   motor "));
        assert_eq!(
            stopped_early(Some("pd"), &b),
            Some("error: pd: the run stopped early: step 7 failed".into())
        );
        assert_eq!(stopped_early(None, &a), None);
        assert!(!t.contains("step 7"), "the error is no row of the table");
    }
}
