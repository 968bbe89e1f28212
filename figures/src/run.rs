//! Which figures a run and a comparison produce (the paper's Figs. 4–9 counterparts):
//! each axis against its reference, the motor inputs, the tracking errors and, when
//! the controller exposes it, the disturbance estimate; for an experiment of the user's own,
//! every recorded variable grouped by unit.
//!
//! Figures speak the reader's language: ψ and φ with the axis's name in words, units on every
//! axis (angles in degrees), the columns' internal names only in a small note. Colours are
//! fixed per signal ([`SignalColors`]) in a run and per controller in a comparison (the
//! experiment's mode order), so a curve keeps its colour from figure to figure.

use crate::plot::{PALETTE, Panel, PlotError, Rgb, Series, Style, write_figure};
use cosim::results::Trace;
use experiment::config::{AxisEntry, MotorEntry};
use experiment::fmi::DisplayUnit;
use experiment::products::{COMPARE_PREFIX, CONTROL, DISTURBANCE, ERROR, RECORDED, axis_stem};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The unit each recorded column is shown in (`experiment::run::column_units`).
pub type Units = BTreeMap<String, DisplayUnit>;

/// A run's figures into `dir` ([`run_figures`], and for an experiment of the user's own every
/// recorded variable by unit, [`recorded_figure`]), titled by its scenario and mode; none for a
/// run without rows.
pub fn draw_run(
    dir: &Path,
    cfg: &experiment::Config,
    mode: &str,
    trace: &Trace,
    units: &Units,
) -> Result<Vec<PathBuf>, PlotError> {
    if trace.is_empty() {
        return Ok(Vec::new());
    }
    let title = format!("{} ({})", cfg.scenario, mode);
    let mut files = run_figures(dir, &title, &cfg.axes, &cfg.motors, trace)?;
    if !cfg.is_built_in() {
        files.extend(recorded_figure(dir, &title, trace, units)?);
    }
    Ok(files)
}

/// Most curves one panel of the recorded-variables figure shows (its legend stays legible).
const MAX_SERIES: usize = 12;

/// The fixed colour of each signal of a run's figures.
#[derive(Debug, Clone, Copy)]
pub struct SignalColors;

impl SignalColors {
    /// Axis `k`'s measured output and its error against the reference.
    pub fn measured(k: usize) -> Rgb {
        [PALETTE[0], PALETTE[2], PALETTE[9], PALETTE[8]][k % 4]
    }
    /// The controller's shaped reference (every axis).
    pub const SHAPED: Rgb = PALETTE[1];
    /// The controller's own error, against the shaped reference.
    pub const CONTROLLER_ERROR: Rgb = PALETTE[6];
    /// The disturbance estimate.
    pub const ESTIMATE: Rgb = PALETTE[4];
    /// The applied disturbance.
    pub const APPLIED: Rgb = PALETTE[10];
    /// Motor `k`'s input.
    pub fn motor(k: usize) -> Rgb {
        [PALETTE[3], PALETTE[5], PALETTE[11], PALETTE[7]][k % 4]
    }
}

/// The colour of controller (mode) `k` of a comparison: `k` in the experiment's mode order.
pub fn mode_color(k: usize) -> Rgb {
    PALETTE[k % PALETTE.len()]
}

/// The symbol of an axis: ψ and φ for the CE 150's, else its name.
pub fn symbol(axis: &str) -> String {
    match axis {
        "psi" => "ψ".into(),
        "phi" => "φ".into(),
        other => other.into(),
    }
}

/// The axis in words and symbol: `elevation ψ`, `azimuth φ`, else `axis NAME`.
pub fn quantity(axis: &str) -> String {
    match axis {
        "psi" => "elevation ψ".into(),
        "phi" => "azimuth φ".into(),
        other => format!("axis {other}"),
    }
}

/// A motor's symbol: a trailing number as a subscript (`u1` → `u₁`).
pub fn motor_symbol(name: &str) -> String {
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (stem, num) = name.split_at(name.len() - digits);
    if stem.is_empty() || num.is_empty() {
        return name.into();
    }
    let sub: String = num
        .chars()
        .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
        .collect();
    format!("{stem}{sub}")
}

/// A unit as print writes it: `N.m` → `N·m`, `rad/s2` → `rad/s²`.
pub fn unit_text(unit: &str) -> String {
    let mut s = unit.replace('.', "·");
    for (a, b) in [("2", "²"), ("3", "³")] {
        if s.ends_with(a)
            && s.len() > 1
            && !s[..s.len() - 1].ends_with(|c: char| c.is_ascii_digit())
        {
            s = format!("{}{b}", &s[..s.len() - 1]);
        }
    }
    s
}

/// Factor and unit to show an axis in: radians in degrees.
fn display(axis: &AxisEntry) -> (f64, String) {
    match axis.unit.as_deref() {
        Some("rad") => (180.0 / std::f64::consts::PI, "deg".into()),
        Some(u) => (1.0, unit_text(u)),
        None => (1.0, String::new()),
    }
}

fn with_unit(what: &str, unit: &str) -> String {
    if unit.is_empty() {
        what.to_string()
    } else {
        format!("{what} [{unit}]")
    }
}

fn scaled(y: &[f64], k: f64) -> Vec<f64> {
    y.iter().map(|v| v * k).collect()
}

/// The output minus the (unshaped) reference: the error the metrics score.
fn error(trace: &Trace, axis: &AxisEntry, k: f64) -> Option<Vec<f64>> {
    let y = trace.column(&axis.output)?;
    let r = trace.column(&axis.reference)?;
    Some(y.iter().zip(r).map(|(y, r)| k * (y - r)).collect())
}

/// The column of the controller's value `stem` for `axis` (`controller.y_ref_psi`), if
/// recorded.
fn controller_column<'a>(trace: &'a Trace, stem: &str, axis: &str) -> Option<&'a str> {
    let suffix = format!(".{stem}_{axis}");
    trace
        .names()
        .iter()
        .find(|n| n.ends_with(&suffix))
        .map(String::as_str)
}

fn names_note(cols: &[&str]) -> Option<String> {
    Some(format!("columns: {}", cols.join(", ")))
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
    for (i, axis) in axes.iter().enumerate() {
        let (k, unit) = display(axis);
        let (Some(y), Some(r)) = (trace.column(&axis.output), trace.column(&axis.reference)) else {
            continue;
        };
        let sym = symbol(&axis.name);
        // Beneath the measured curve: the reference, then the controller's shaped one.
        let mut series = vec![Series {
            label: format!("reference {sym}_ref"),
            t,
            y: scaled(r, k),
            style: Style::reference(),
        }];
        let mut cols = vec![axis.output.as_str(), axis.reference.as_str()];
        if let Some(name) = controller_column(trace, "y_ref", &axis.name)
            && let Some(col) = trace.column(name)
        {
            series.push(Series {
                label: "shaped reference (controller)".into(),
                t,
                y: scaled(col, k),
                style: Style {
                    width: 2,
                    ..Style::solid(SignalColors::SHAPED)
                },
            });
            cols.push(name);
        }
        series.push(Series {
            label: format!("measured {sym}"),
            t,
            y: scaled(y, k),
            style: Style::solid(SignalColors::measured(i)),
        });
        let panel = Panel {
            title: format!("{}: measured and reference", quantity(&axis.name)),
            y_label: with_unit(&quantity(&axis.name), &unit),
            series,
            note: names_note(&cols),
            ..Panel::default()
        };
        files.extend(write_figure(
            dir,
            &axis_stem(&axis.name),
            &format!("{title}: {}", quantity(&axis.name)),
            &[panel],
        )?);
    }
    let panels: Vec<Panel> = motors
        .iter()
        .enumerate()
        .filter_map(|(j, m)| {
            let u = trace.column(&m.signal)?;
            let sym = motor_symbol(&m.name);
            Some(Panel {
                title: format!("control input {sym}"),
                y_label: format!("{sym} [MU]"),
                series: vec![Series {
                    label: format!("input {sym}"),
                    t,
                    y: u.to_vec(),
                    style: Style::solid(SignalColors::motor(j)),
                }],
                note: names_note(&[&m.signal]),
                ..Panel::default()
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
        .enumerate()
        .filter_map(|(i, a)| {
            let (k, unit) = display(a);
            let sym = symbol(&a.name);
            let mut series = vec![Series {
                label: format!("{sym} − {sym}_ref (reference as given)"),
                t,
                y: error(trace, a, k)?,
                style: Style::solid(SignalColors::measured(i)),
            }];
            let mut cols = vec![a.output.as_str(), a.reference.as_str()];
            if let Some(name) = controller_column(trace, "e", &a.name)
                && let Some(col) = trace.column(name)
            {
                series.push(Series {
                    label: format!("{sym} − shaped reference (controller's error)"),
                    t,
                    y: scaled(col, k),
                    style: Style {
                        width: 2,
                        ..Style::solid(SignalColors::CONTROLLER_ERROR)
                    },
                });
                cols.push(name);
            }
            Some(Panel {
                title: format!("tracking error, {}", quantity(&a.name)),
                y_label: with_unit(&format!("error e_{sym}"), &unit),
                series,
                note: names_note(&cols),
                ..Panel::default()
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
            let col = controller_column(trace, "tau_dis_hat", &a.name)?;
            let sym = symbol(&a.name);
            let applied = format!("d_{}", a.name);
            let mut series = Vec::new();
            let mut cols = vec![col];
            if let Some(d) = trace.column(&applied) {
                series.push(Series {
                    label: format!("applied disturbance d_{sym}"),
                    t,
                    y: d.to_vec(),
                    style: Style {
                        width: 2,
                        ..Style::solid(SignalColors::APPLIED)
                    },
                });
                cols.push(&applied);
            }
            series.push(Series {
                label: format!("estimate of τ_dis,{sym} (disturbance + model error)"),
                t,
                y: trace.column(col)?.to_vec(),
                style: Style::solid(SignalColors::ESTIMATE),
            });
            let note = format!(
                "The estimate lumps the applied torque with every torque the controller's \
                 nominal model leaves out (model error: friction, gravity, rotor mismatch), so \
                 it need not equal the applied disturbance.\n{}",
                names_note(&cols).unwrap_or_default()
            );
            Some(Panel {
                title: format!("disturbance torque, {}", quantity(&a.name)),
                y_label: "torque τ [N·m]".into(),
                series,
                note: Some(note),
                ..Panel::default()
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

/// A panel of the recorded figure: a unit's name, and for columns of no declared unit their
/// instance (`Some("")`: the master's signals).
type Group<'a> = (String, Option<&'a str>);

/// The recorded variables of any experiment, one panel per unit (so an axis has one unit;
/// the columns of no declared unit one panel per instance, and one for the signals),
/// each column in its display unit ([`Units`]; radians in degrees), at most `MAX_SERIES`
/// curves a panel (the title says how many more there are, in results.csv). Colours run
/// through the palette over the whole figure: no two of its first twelve curves share one.
pub fn recorded_figure(
    dir: &Path,
    title: &str,
    trace: &Trace,
    units: &Units,
) -> Result<Vec<PathBuf>, PlotError> {
    let t = trace.time();
    // (unit, and for a column of no declared unit its instance: such values of different
    // units need not be alike) → columns.
    let mut groups: Vec<(Group, Vec<&str>)> = Vec::new();
    for name in &trace.names()[1..] {
        let key = match units.get(name) {
            Some(u) => (u.name.clone(), None),
            None => (
                String::new(),
                Some(name.split_once('.').map_or("", |(i, _)| i)),
            ),
        };
        match groups.iter_mut().find(|(g, _)| *g == key) {
            Some((_, cols)) => cols.push(name),
            None => groups.push((key, vec![name])),
        }
    }
    // Units in the order their columns first appear; the columns of no unit last.
    groups.sort_by_key(|((_, inst), _)| inst.is_some());
    let panels: Vec<Panel> = groups
        .iter()
        .map(|((unit, inst), cols)| {
            let more = cols.len().saturating_sub(MAX_SERIES);
            let (what, y_label) = match inst {
                None => {
                    let u = unit_text(unit);
                    (format!("variables in {u}"), format!("value [{u}]"))
                }
                Some("") => (
                    "signals (no unit declared)".to_string(),
                    "value (no unit)".to_string(),
                ),
                Some(i) => (
                    format!("instance {i} (no unit declared)"),
                    "value (no unit)".to_string(),
                ),
            };
            Panel {
                title: if more > 0 {
                    format!("{what} (and {more} more columns in results.csv)")
                } else {
                    what
                },
                y_label,
                series: cols
                    .iter()
                    .take(MAX_SERIES)
                    .filter_map(|c| {
                        let y = trace.column(c)?;
                        let y = match units.get(*c) {
                            Some(u) => y.iter().map(|v| u.show(*v)).collect(),
                            None => y.to_vec(),
                        };
                        Some(Series {
                            label: c.to_string(),
                            t,
                            y,
                            style: Style::default(),
                        })
                    })
                    .collect(),
                ..Panel::default()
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

/// Overlay figures of several runs (e.g. the controller modes, in the experiment's order) on
/// the same scenario; `setting` (scenario, preset, …) goes into every title. Run `k` is drawn
/// in [`mode_color`]`(k)` in every figure.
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
    let style = |k: usize| Style::solid(mode_color(k));
    for axis in axes {
        let (k, unit) = display(axis);
        let Some(r) = first.column(&axis.reference) else {
            continue;
        };
        let sym = symbol(&axis.name);
        let mut series = vec![Series {
            label: format!("reference {sym}_ref"),
            t: first.time(),
            y: scaled(r, k),
            style: Style::reference(),
        }];
        for (j, (name, tr)) in runs.iter().enumerate() {
            if let Some(y) = tr.column(&axis.output) {
                series.push(Series {
                    label: (*name).to_string(),
                    t: tr.time(),
                    y: scaled(y, k),
                    style: style(j),
                });
            }
        }
        let panel = Panel {
            title: format!("{} by controller", quantity(&axis.name)),
            y_label: with_unit(&quantity(&axis.name), &unit),
            series,
            note: names_note(&[&axis.output, &axis.reference]),
            ..Panel::default()
        };
        files.extend(write_figure(
            dir,
            &format!("{COMPARE_PREFIX}{}", axis_stem(&axis.name)),
            &format!("comparison: {} ({setting})", quantity(&axis.name)),
            &[panel],
        )?);
    }
    let panels: Vec<Panel> = motors
        .iter()
        .map(|m| {
            let sym = motor_symbol(&m.name);
            Panel {
                title: format!("control input {sym} by controller"),
                y_label: format!("{sym} [MU]"),
                series: runs
                    .iter()
                    .enumerate()
                    .filter_map(|(j, (name, tr))| {
                        Some(Series {
                            label: (*name).to_string(),
                            t: tr.time(),
                            y: tr.column(&m.signal)?.to_vec(),
                            style: style(j),
                        })
                    })
                    .collect(),
                note: names_note(&[&m.signal]),
                ..Panel::default()
            }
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
            let sym = symbol(&a.name);
            Panel {
                title: format!(
                    "tracking error {sym} − {sym}_ref (reference as given), {}",
                    quantity(&a.name)
                ),
                y_label: with_unit(&format!("error e_{sym}"), &unit),
                series: runs
                    .iter()
                    .enumerate()
                    .filter_map(|(j, (name, tr))| {
                        Some(Series {
                            label: (*name).to_string(),
                            t: tr.time(),
                            y: error(tr, a, k)?,
                            style: style(j),
                        })
                    })
                    .collect(),
                note: names_note(&[&a.output, &a.reference]),
                ..Panel::default()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::svg::Svg;
    use crate::plot::{REFERENCE, fonts_available};

    fn axis(name: &str, output: &str, reference: &str) -> AxisEntry {
        AxisEntry {
            name: name.into(),
            output: output.into(),
            reference: reference.into(),
            unit: Some("rad".into()),
            min_segment_s: None,
        }
    }

    /// A run of the CE 150's columns: steps of the reference, a first-order response, the
    /// shaped reference between, a disturbance estimate.
    fn trace(gain: f64) -> Trace {
        // Trace::new puts the time first.
        let names: Vec<String> = [
            "psi_ref",
            "phi_ref",
            "d_psi",
            "plant.psi",
            "plant.phi",
            "controller.u1",
            "controller.u2",
            "controller.y_ref_psi",
            "controller.e_psi",
            "controller.tau_dis_hat_psi",
        ]
        .map(String::from)
        .to_vec();
        let mut tr = Trace::new(&names);
        for i in 0..=600 {
            let t = i as f64 * 0.1;
            let r = if t < 30.0 { 0.2 } else { -0.3 };
            let y = r * (1.0 - (-(t % 30.0) * gain).exp());
            let shaped = r * (1.0 - (-(t % 30.0) * 2.0 * gain).exp());
            let d = if t > 37.0 { 0.01 } else { 0.0 };
            tr.push(&[
                t,
                r,
                -r,
                d,
                y,
                -y,
                0.3 * gain,
                -0.2,
                shaped,
                y - shaped,
                d + 0.05,
            ])
            .unwrap();
        }
        tr
    }

    fn axes() -> Vec<AxisEntry> {
        vec![
            axis("psi", "plant.psi", "psi_ref"),
            axis("phi", "plant.phi", "phi_ref"),
        ]
    }

    fn motors() -> Vec<MotorEntry> {
        ["u1", "u2"]
            .map(|n| MotorEntry {
                name: n.into(),
                signal: format!("controller.{n}"),
            })
            .to_vec()
    }

    fn svgs(files: &[PathBuf]) -> BTreeMap<String, Svg> {
        files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "svg"))
            .map(|f| {
                let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
                (stem, Svg::read(f))
            })
            .collect()
    }

    #[test]
    fn a_run_s_figures_name_axes_with_symbols_and_units() {
        let dir = tempfile::tempdir().unwrap();
        let tr = trace(1.0);
        let files = run_figures(dir.path(), "paper (dob)", &axes(), &motors(), &tr).unwrap();
        let s = svgs(&files);
        let stems: Vec<&str> = s.keys().map(String::as_str).collect();
        assert_eq!(
            stems,
            ["azimuth", "control", "disturbance", "elevation", "error"]
        );
        if !fonts_available() {
            return;
        }
        let e = &s["elevation"];
        for text in [
            "paper (dob): elevation ψ",
            "elevation ψ [deg]",
            "time t [s]",
            "reference ψ_ref",
            "shaped reference (controller)",
            "measured ψ",
        ] {
            assert!(e.has_text(text), "{text:?} in {:?}", e.texts);
        }
        assert!(s["azimuth"].has_text("azimuth φ [deg]"));
        assert!(s["control"].has_text("u₁ [MU]") && s["control"].has_text("u₂ [MU]"));
        // The error figure says which reference each error is against.
        let err = &s["error"];
        assert!(err.has_text("error e_ψ [deg]"), "{:?}", err.texts);
        assert!(err.has_text("ψ − ψ_ref (reference as given)"));
        // (a long entry wraps onto a second line)
        let all = err.texts.join(" ");
        assert!(
            all.contains("ψ − shaped reference (controller's error)"),
            "{all}"
        );
        // The disturbance figure says the estimate lumps model error in.
        let d = &s["disturbance"];
        assert!(d.has_text("torque τ [N·m]"));
        assert!(d.has_text("applied disturbance d_ψ"));
        assert!(
            d.texts.iter().any(|t| t.contains("model error")),
            "{:?}",
            d.texts
        );
        for (stem, svg) in &s {
            assert_eq!(svg.signed_zeros(), Vec::<&str>::new(), "{stem}");
            // Internal names only in the note, never as a title or legend entry.
            assert!(!svg.has_text("plant.psi and reference"), "{stem}");
        }
        // The reference beneath the measured curve: it is drawn first.
        let measured = SignalColors::measured(0).hex();
        let dash = e
            .strokes
            .iter()
            .position(|(c, _, _)| *c == REFERENCE.hex())
            .unwrap();
        let curve = e
            .strokes
            .iter()
            .position(|(c, n, _)| *c == measured && *n > 50)
            .unwrap();
        assert!(dash < curve, "reference drawn before the measured curve");
        // ψ has one colour everywhere it is drawn (elevation and its error).
        assert_eq!(e.legend_color("measured ψ"), Some(measured.clone()));
        assert_eq!(
            err.legend_color("ψ − ψ_ref (reference as given)"),
            Some(measured)
        );
    }

    #[test]
    fn each_controller_keeps_its_colour_in_every_figure_of_a_comparison() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b, c) = (trace(1.0), trace(0.5), trace(2.0));
        let runs = [("dob", &a), ("pd", &b), ("pid", &c)];
        let files =
            compare_figures(dir.path(), "scenario paper", &axes(), &motors(), &runs).unwrap();
        let s = svgs(&files);
        assert_eq!(s.len(), 4, "{:?}", s.keys());
        if !fonts_available() {
            return;
        }
        for (k, mode) in ["dob", "pd", "pid"].iter().enumerate() {
            let want = mode_color(k).hex();
            for (stem, svg) in &s {
                assert_eq!(
                    svg.legend_color(mode).as_deref(),
                    Some(want.as_str()),
                    "{mode} in {stem}"
                );
                assert!(
                    svg.curve_colors(50).contains(&want),
                    "{mode}'s curve in {stem}"
                );
            }
        }
        // Three distinct colours, none the reference's.
        let c: std::collections::BTreeSet<_> = (0..3).map(|k| mode_color(k).hex()).collect();
        assert_eq!(c.len(), 3);
        assert!(!c.contains(&REFERENCE.hex()));
        assert!(s["compare_elevation"].has_text("elevation ψ [deg]"));
        assert!(s["compare_error"].has_text("error e_φ [deg]"));
        for svg in s.values() {
            assert_eq!(svg.signed_zeros(), Vec::<&str>::new());
        }
    }

    #[test]
    fn recorded_variables_are_grouped_by_unit_in_distinct_colours() {
        let dir = tempfile::tempdir().unwrap();
        let tr = trace(1.0);
        let u = |name: &str, factor: f64| DisplayUnit {
            name: name.into(),
            factor,
            offset: 0.0,
        };
        let deg = 180.0 / std::f64::consts::PI;
        let units: Units = [
            ("psi_ref", u("deg", deg)),
            ("phi_ref", u("deg", deg)),
            ("d_psi", u("N.m", 1.0)),
            ("plant.psi", u("deg", deg)),
            ("plant.phi", u("deg", deg)),
            ("controller.u1", u("MU", 1.0)),
            ("controller.u2", u("MU", 1.0)),
            ("controller.y_ref_psi", u("deg", deg)),
            ("controller.e_psi", u("deg", deg)),
            ("controller.tau_dis_hat_psi", u("N.m", 1.0)),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        let files = recorded_figure(dir.path(), "mine", &tr, &units).unwrap();
        let svg = Svg::read(&files[1]);
        if !fonts_available() {
            return;
        }
        // One panel per unit, its axis labelled with it.
        for label in ["value [deg]", "value [N·m]", "value [MU]"] {
            assert!(svg.has_text(label), "{label} in {:?}", svg.texts);
        }
        let names = &tr.names()[1..];
        let colours: std::collections::BTreeSet<String> = names
            .iter()
            .map(|n| {
                svg.legend_color(n)
                    .unwrap_or_else(|| panic!("{n} in the legend"))
            })
            .collect();
        assert_eq!(colours.len(), names.len(), "ten curves, ten colours");
        // Shown in degrees: the reference of 0.2 rad reads 11.46 deg, so a tick above 10.
        assert!(svg.texts.iter().any(|t| t == "10"), "{:?}", svg.texts);
    }

    #[test]
    fn symbols_and_units_read_as_print_writes_them() {
        assert_eq!(motor_symbol("u1"), "u₁");
        assert_eq!(motor_symbol("u12"), "u₁₂");
        assert_eq!(motor_symbol("main"), "main");
        assert_eq!(unit_text("N.m"), "N·m");
        assert_eq!(unit_text("rad/s2"), "rad/s²");
        assert_eq!(unit_text("kg.m2"), "kg·m²");
        assert_eq!(unit_text("MU"), "MU");
        assert_eq!(quantity("psi"), "elevation ψ");
        assert_eq!(quantity("x"), "axis x");
    }
}
