//! Which figures a run and a comparison produce (the paper's Figs. 4–9 counterparts):
//! each axis against its reference, the motor inputs, the tracking errors and, when
//! the controller exposes it, the disturbance estimate.

use crate::plot::{Panel, PlotError, Series, write_figure};
use cosim::results::Trace;
use experiment::config::{AxisEntry, MotorEntry};
use experiment::products::{COMPARE_PREFIX, CONTROL, DISTURBANCE, ERROR, RECORDED, axis_stem};
use std::path::{Path, PathBuf};

/// A run's figures into `dir` ([`run_figures`], and for an experiment of the user's own every
/// recorded variable by unit, [`recorded_figure`]), titled by its scenario and mode; none for a
/// run without rows.
pub fn draw_run(
    dir: &Path,
    cfg: &experiment::Config,
    mode: &str,
    trace: &Trace,
) -> Result<Vec<PathBuf>, PlotError> {
    if trace.is_empty() {
        return Ok(Vec::new());
    }
    let title = format!("{} ({})", cfg.scenario, mode);
    let mut files = run_figures(dir, &title, &cfg.axes, &cfg.motors, trace)?;
    if !cfg.is_built_in() {
        files.extend(recorded_figure(dir, &title, trace)?);
    }
    Ok(files)
}

/// Most curves one panel of the recorded-variables figure shows (its legend stays legible).
const MAX_SERIES: usize = 12;

/// Factor and unit label to show an axis in.
fn display(axis: &AxisEntry) -> (f64, &'static str) {
    match axis.unit.as_deref() {
        Some("rad") => (180.0 / std::f64::consts::PI, "deg"),
        _ => (1.0, ""),
    }
}

fn scaled(y: &[f64], k: f64) -> Vec<f64> {
    y.iter().map(|v| v * k).collect()
}

fn error(trace: &Trace, axis: &AxisEntry, k: f64) -> Option<Vec<f64>> {
    let y = trace.column(&axis.output)?;
    let r = trace.column(&axis.reference)?;
    Some(y.iter().zip(r).map(|(y, r)| k * (y - r)).collect())
}

/// The column holding an axis' disturbance estimate, if recorded.
fn estimate_column<'a>(trace: &'a Trace, axis: &str) -> Option<&'a str> {
    let suffix = format!(".tau_dis_hat_{axis}");
    trace
        .names()
        .iter()
        .find(|n| n.ends_with(&suffix))
        .map(String::as_str)
}

/// Figures of one run, written as PNG and SVG into `dir`.
pub fn run_figures(
    dir: &Path,
    title: &str,
    axes: &[AxisEntry],
    motors: &[MotorEntry],
    trace: &Trace,
) -> Result<Vec<PathBuf>, PlotError> {
    let t = trace.time();
    let mut files = Vec::new();
    for axis in axes {
        let (k, unit) = display(axis);
        let (Some(y), Some(r)) = (trace.column(&axis.output), trace.column(&axis.reference)) else {
            continue;
        };
        let mut series = vec![
            Series {
                label: axis.output.clone(),
                t,
                y: scaled(y, k),
            },
            Series {
                label: axis.reference.clone(),
                t,
                y: scaled(r, k),
            },
        ];
        // The controller's shaped reference, when it exposes one.
        let shaped = format!(".y_ref_{}", axis.name);
        if let Some(name) = trace.names().iter().find(|n| n.ends_with(&shaped))
            && let Some(col) = trace.column(name)
        {
            series.push(Series {
                label: format!("{name} (shaped)"),
                t,
                y: scaled(col, k),
            });
        }
        let panel = Panel {
            title: format!("{} and reference", axis.output),
            y_label: format!("{} [{unit}]", axis.name),
            x_label: None,
            series,
        };
        files.extend(write_figure(
            dir,
            &axis_stem(&axis.name),
            &format!("{title}: {}", axis.name),
            &[panel],
        )?);
    }
    let panels: Vec<Panel> = motors
        .iter()
        .filter_map(|m| {
            let u = trace.column(&m.signal)?;
            Some(Panel {
                title: format!("control input {}", m.name),
                y_label: format!("{} [MU]", m.name),
                x_label: None,
                series: vec![Series {
                    label: m.signal.clone(),
                    t,
                    y: u.to_vec(),
                }],
            })
        })
        .collect();
    if !panels.is_empty() {
        files.extend(write_figure(
            dir,
            CONTROL,
            &format!("{title}: control inputs"),
            &panels,
        )?);
    }
    let panels: Vec<Panel> = axes
        .iter()
        .filter_map(|a| {
            let (k, unit) = display(a);
            Some(Panel {
                title: format!("tracking error e = {} - {}", a.output, a.reference),
                y_label: format!("e_{} [{unit}]", a.name),
                x_label: None,
                series: vec![Series {
                    label: format!("e_{}", a.name),
                    t,
                    y: error(trace, a, k)?,
                }],
            })
        })
        .collect();
    if !panels.is_empty() {
        files.extend(write_figure(
            dir,
            ERROR,
            &format!("{title}: tracking error"),
            &panels,
        )?);
    }
    let panels: Vec<Panel> = axes
        .iter()
        .filter_map(|a| {
            let col = estimate_column(trace, &a.name)?;
            let mut series = vec![Series {
                label: col.to_string(),
                t,
                y: trace.column(col)?.to_vec(),
            }];
            let applied = format!("d_{}", a.name);
            if let Some(d) = trace.column(&applied) {
                series.push(Series {
                    label: format!("{applied} (applied)"),
                    t,
                    y: d.to_vec(),
                });
            }
            Some(Panel {
                title: format!("disturbance estimate, {}", a.name),
                y_label: "torque [N m]".into(),
                x_label: None,
                series,
            })
        })
        .collect();
    if !panels.is_empty() {
        files.extend(write_figure(
            dir,
            DISTURBANCE,
            &format!("{title}: disturbance estimate"),
            &panels,
        )?);
    }
    Ok(files)
}

/// The recorded variables of any experiment: one panel per unit (its `instance.` columns), and
/// one for the master's signals, at most `MAX_SERIES` curves a panel (the title says how
/// many more there are, in results.csv).
pub fn recorded_figure(dir: &Path, title: &str, trace: &Trace) -> Result<Vec<PathBuf>, PlotError> {
    let t = trace.time();
    let mut groups: Vec<(String, Vec<&str>)> = Vec::new();
    for name in &trace.names()[1..] {
        let group = match name.split_once('.') {
            Some((unit, _)) => unit.to_string(),
            None => String::new(),
        };
        match groups.iter_mut().find(|(g, _)| *g == group) {
            Some((_, cols)) => cols.push(name),
            None => groups.push((group, vec![name])),
        }
    }
    // Signals first, then the units in the order their columns first appear.
    groups.sort_by_key(|(g, _)| !g.is_empty());
    let panels: Vec<Panel> = groups
        .iter()
        .map(|(group, cols)| {
            let more = cols.len().saturating_sub(MAX_SERIES);
            let what = if group.is_empty() {
                "signals".to_string()
            } else {
                format!("unit {group}")
            };
            Panel {
                title: if more > 0 {
                    format!("{what} (and {more} more columns in results.csv)")
                } else {
                    what
                },
                y_label: "value".into(),
                x_label: None,
                series: cols
                    .iter()
                    .take(MAX_SERIES)
                    .filter_map(|c| {
                        Some(Series {
                            label: c.to_string(),
                            t,
                            y: trace.column(c)?.to_vec(),
                        })
                    })
                    .collect(),
            }
        })
        .collect();
    if panels.is_empty() {
        return Ok(Vec::new());
    }
    write_figure(
        dir,
        RECORDED,
        &format!("{title}: recorded variables"),
        &panels,
    )
}

/// Overlay figures of several runs (e.g. the controller modes) on the same scenario; `setting`
/// (scenario, preset, …) goes into every title.
pub fn compare_figures(
    dir: &Path,
    setting: &str,
    axes: &[AxisEntry],
    motors: &[MotorEntry],
    runs: &[(&str, &Trace)],
) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    let Some((_, first)) = runs.first() else {
        return Ok(files);
    };
    for axis in axes {
        let (k, unit) = display(axis);
        let Some(r) = first.column(&axis.reference) else {
            continue;
        };
        let mut series = vec![Series {
            label: axis.reference.clone(),
            t: first.time(),
            y: scaled(r, k),
        }];
        for (name, tr) in runs {
            if let Some(y) = tr.column(&axis.output) {
                series.push(Series {
                    label: (*name).to_string(),
                    t: tr.time(),
                    y: scaled(y, k),
                });
            }
        }
        let panel = Panel {
            title: format!("{} by controller", axis.output),
            y_label: format!("{} [{unit}]", axis.name),
            x_label: None,
            series,
        };
        files.extend(write_figure(
            dir,
            &format!("{COMPARE_PREFIX}{}", axis_stem(&axis.name)),
            &format!("comparison: {} ({setting})", axis.name),
            &[panel],
        )?);
    }
    let panels: Vec<Panel> = motors
        .iter()
        .map(|m| Panel {
            title: format!("control input {}", m.name),
            y_label: format!("{} [MU]", m.name),
            x_label: None,
            series: runs
                .iter()
                .filter_map(|(name, tr)| {
                    Some(Series {
                        label: (*name).to_string(),
                        t: tr.time(),
                        y: tr.column(&m.signal)?.to_vec(),
                    })
                })
                .collect(),
        })
        .collect();
    if !panels.is_empty() {
        files.extend(write_figure(
            dir,
            &format!("{COMPARE_PREFIX}{CONTROL}"),
            &format!("comparison: control inputs ({setting})"),
            &panels,
        )?);
    }
    let panels: Vec<Panel> = axes
        .iter()
        .map(|a| {
            let (k, unit) = display(a);
            Panel {
                title: format!("tracking error, {}", a.name),
                y_label: format!("e_{} [{unit}]", a.name),
                x_label: None,
                series: runs
                    .iter()
                    .filter_map(|(name, tr)| {
                        Some(Series {
                            label: (*name).to_string(),
                            t: tr.time(),
                            y: error(tr, a, k)?,
                        })
                    })
                    .collect(),
            }
        })
        .collect();
    if !panels.is_empty() {
        files.extend(write_figure(
            dir,
            &format!("{COMPARE_PREFIX}{ERROR}"),
            &format!("comparison: tracking error ({setting})"),
            &panels,
        )?);
    }
    Ok(files)
}
