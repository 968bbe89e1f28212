//! The sweep's figures, drawn from the rows alone: each figure's distribution per mode as box
//! plots (p5–p95 whiskers, quartiles, median, maximum) and as empirical CDFs, the steady-state
//! errors against the 1.5 % criterion in a figure of their own (log axis, the criterion drawn
//! as a line, each mode's share of runs meeting it in the legend).
//!
//! Units as the terminal's table gives them: the axes' errors in rad (IAE, ISE) and degrees
//! (max |e|), as runs.csv holds them for the CE 150's angle axes (rad); the motors' in MU.

use super::table::percentile;
use super::table::{CRITERION_PCT, Columns, Row};
use ::figures::plot::{
    BoxPanel, BoxStats, Marker, PALETTE, Panel, PlotError, Series, Style, write_box_figure,
    write_figure_grid,
};
use ::figures::run::{motor_symbol, symbol};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Per mode: sorted values and their CDF.
type Cdfs = BTreeMap<String, (Vec<f64>, Vec<f64>)>;

/// Sorted values and their empirical CDF (k/n) of metric `k`, per mode, from the runs that
/// gave it.
fn cdfs(rows: &[Row], k: usize) -> Cdfs {
    let mut by_mode: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for r in rows {
        if let Some(v) = r.metrics.get(k).copied().flatten() {
            by_mode.entry(r.mode.clone()).or_default().push(v);
        }
    }
    by_mode
        .into_iter()
        .map(|(m, mut v)| {
            v.sort_by(f64::total_cmp);
            let n = v.len() as f64;
            let p = (1..=v.len()).map(|i| i as f64 / n).collect();
            (m, (v, p))
        })
        .collect()
}

/// How a figure of runs.csv is shown: its label with unit, the factor from runs.csv's unit,
/// and whether a log axis shows it (errors spread over decades between the modes).
#[derive(Debug, Clone, PartialEq)]
pub struct Shown {
    /// The quantity in words, symbol and unit (`max |e_ψ| [deg]`).
    pub label: String,
    /// Shown = factor × runs.csv's value.
    pub factor: f64,
    /// On a logarithmic axis.
    pub log: bool,
}

/// How metric column `name` (`axis.figure` or `motor.figure`) is shown.
pub fn shown(name: &str) -> Shown {
    let (who, figure) = name.rsplit_once('.').unwrap_or(("", name));
    let (a, u) = (symbol(who), motor_symbol(who));
    let deg = 180.0 / std::f64::consts::PI;
    let (label, factor, log) = match figure {
        "iae" => (format!("IAE ∫|e_{a}|dt [rad·s]"), 1.0, true),
        "ise" => (format!("ISE ∫e_{a}²dt [rad²·s]"), 1.0, true),
        "max_abs_error" => (format!("max |e_{a}| [deg]"), deg, true),
        "overshoot_pct" => (format!("overshoot of {a} [%]"), 1.0, false),
        "settling_time_s" => (format!("settling time of {a} [s]"), 1.0, false),
        "steady_state_error_pct" => (format!("steady-state error of {a} [%]"), 1.0, true),
        "effort" => (format!("effort ∫{u}²dt [MU²·s]"), 1.0, false),
        "strain" => (format!("strain ∫|d{u}/dt|dt [MU]"), 1.0, false),
        other => (format!("{who} {other}"), 1.0, false),
    };
    Shown { label, factor, log }
}

/// Writes `sweep_steady_state` (one panel per axis), `sweep_figures` (every other figure's
/// CDF, four to a row) and `sweep_boxes` (every figure's box per mode), PNG and SVG; returns
/// the files. Mode k (in name order) takes palette colour k in all three.
pub fn write(dir: &Path, columns: &Columns, rows: &[Row]) -> Result<Vec<PathBuf>, PlotError> {
    let data: Vec<(String, Shown, Cdfs)> = columns
        .metrics
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let s = shown(name);
            let mut d = cdfs(rows, k);
            for (v, _) in d.values_mut() {
                v.iter_mut().for_each(|x| *x *= s.factor);
            }
            (name.clone(), s, d)
        })
        .collect();
    let modes: Vec<String> = data
        .iter()
        .flat_map(|(_, _, d)| d.keys().cloned())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let color = |mode: &str| {
        let k = modes.iter().position(|m| m == mode).unwrap_or(0);
        Style::solid(PALETTE[k % PALETTE.len()])
    };
    fn panel<'a>(
        shown: &Shown,
        d: &'a Cdfs,
        criterion: bool,
        color: &dyn Fn(&str) -> Style,
    ) -> Panel<'a> {
        let label = |mode: &str, x: &[f64]| {
            if !criterion {
                return mode.to_string();
            }
            let met = x.iter().filter(|v| **v <= CRITERION_PCT).count();
            format!(
                "{mode}: {:.0} % ≤ {CRITERION_PCT} %",
                100.0 * met as f64 / x.len().max(1) as f64
            )
        };
        Panel {
            title: shown
                .label
                .rsplit_once(" [")
                .map_or(shown.label.clone(), |(q, _)| q.into()),
            y_label: "fraction of runs ≤ x".into(),
            x_label: Some(shown.label.clone()),
            series: d
                .iter()
                .map(|(mode, (x, p))| Series {
                    label: label(mode, x),
                    t: x,
                    y: p.clone(),
                    style: color(mode),
                })
                .collect(),
            markers: if criterion {
                vec![Marker {
                    label: format!("criterion {CRITERION_PCT} %"),
                    at: CRITERION_PCT,
                    vertical: true,
                }]
            } else {
                Vec::new()
            },
            x_log: shown.log,
            y_range: Some((0.0, 1.0)),
            ..Panel::default()
        }
    }
    let (ss, other): (Vec<_>, Vec<_>) = data
        .iter()
        .filter(|(_, _, d)| !d.is_empty())
        .partition(|(n, _, _)| n.ends_with(".steady_state_error_pct"));
    let mut files = Vec::new();
    if !ss.is_empty() {
        let panels: Vec<Panel> = ss
            .iter()
            .map(|(_, s, d)| panel(s, d, true, &color))
            .collect();
        files.extend(write_figure_grid(
            dir,
            "sweep_steady_state",
            &format!("steady-state error per controller mode (criterion {CRITERION_PCT} %)"),
            &panels,
            2,
        )?);
    }
    if !other.is_empty() {
        let panels: Vec<Panel> = other
            .iter()
            .map(|(_, s, d)| panel(s, d, false, &color))
            .collect();
        files.extend(write_figure_grid(
            dir,
            "sweep_figures",
            "performance figures per controller mode: fraction of runs at or below a value",
            &panels,
            4,
        )?);
    }
    let boxes: Vec<BoxPanel> = data
        .iter()
        .filter(|(_, _, d)| !d.is_empty())
        .map(|(name, s, d)| {
            let ss = name.ends_with(".steady_state_error_pct");
            // Box k takes palette colour k: the modes present, in name order, as above.
            let mut boxes: Vec<BoxStats> = d
                .iter()
                .map(|(mode, (sorted, _))| box_of(mode, sorted))
                .collect();
            boxes.sort_by_key(|b| modes.iter().position(|m| *m == b.label));
            BoxPanel {
                title: {
                    let q = s.label.rsplit_once(" [").map_or(&*s.label, |(q, _)| q);
                    if ss {
                        format!("{q} (dashed: {CRITERION_PCT} %)")
                    } else {
                        q.to_string()
                    }
                },
                y_label: s.label.clone(),
                boxes,
                markers: if ss { vec![CRITERION_PCT] } else { Vec::new() },
                y_log: s.log,
            }
        })
        .collect();
    if !boxes.is_empty() {
        files.extend(write_box_figure(
            dir,
            "sweep_boxes",
            "per mode: box quartiles and median, whiskers p5–p95, × the worst run",
            &boxes,
        )?);
    }
    Ok(files)
}

/// The box of sorted values (numpy's linear percentiles).
fn box_of(label: &str, sorted: &[f64]) -> BoxStats {
    BoxStats {
        label: label.to_string(),
        p5: percentile(sorted, 5.0),
        p25: percentile(sorted, 25.0),
        p50: percentile(sorted, 50.0),
        p75: percentile(sorted, 75.0),
        p95: percentile(sorted, 95.0),
        max: sorted[sorted.len() - 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Status;

    #[test]
    fn the_cdf_counts_each_mode_s_runs_that_gave_the_figure() {
        let row = |mode: &str, v: Option<f64>| Row {
            index: 0,
            draw: 0,
            mode: mode.into(),
            values: vec![],
            metrics: vec![v],
            status: if v.is_some() {
                Status::Ok
            } else {
                Status::Failed
            },
            message: String::new(),
        };
        let rows = [
            row("dob", Some(0.3)),
            row("dob", Some(0.1)),
            row("pd", Some(9.0)),
            row("dob", None),
        ];
        let c = cdfs(&rows, 0);
        assert_eq!(c["dob"], (vec![0.1, 0.3], vec![0.5, 1.0]));
        assert_eq!(c["pd"], (vec![9.0], vec![1.0]));
        // numpy.percentile([1, 2, 3, 4, 5], [5, 25, 50, 75, 95]) = [1.2, 2, 3, 4, 4.8]
        let b = box_of("dob", &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(
            (b.p5, b.p25, b.p50, b.p75, b.p95, b.max),
            (1.2, 2.0, 3.0, 4.0, 4.8, 5.0)
        );
    }

    #[test]
    fn the_figures_have_units_the_criterion_line_and_one_colour_per_mode() {
        use ::figures::plot::svg::Svg;
        use experiment::config::{AxisEntry, MotorEntry};
        let axes: Vec<AxisEntry> = [("psi", "plant.psi"), ("phi", "plant.phi")]
            .map(|(n, o)| AxisEntry {
                name: n.into(),
                output: o.into(),
                reference: format!("{n}_ref"),
                unit: Some("rad".into()),
                min_segment_s: None,
            })
            .to_vec();
        let motors = vec![MotorEntry {
            name: "u1".into(),
            signal: "controller.u1".into(),
        }];
        let columns = Columns::new(&[], &axes, &motors);
        // dob's errors a decade below pd's: 0.1 .. 3 % and 3 .. 90 %; 2 of dob's 8 above 1.5 %.
        let mut rows = Vec::new();
        for (mode, scale) in [("dob", 1.0), ("pd", 30.0), ("pid", 10.0)] {
            for i in 0..8 {
                let v = scale * [0.1, 0.2, 0.3, 0.5, 0.8, 1.2, 2.0, 3.0][i];
                rows.push(Row {
                    index: rows.len() as u64,
                    draw: i as u64,
                    mode: mode.into(),
                    values: vec![],
                    // every figure v, the max |e| in rad (0.01 rad = 0.573 deg) times v
                    metrics: columns
                        .metrics
                        .iter()
                        .map(|m| {
                            Some(if m.ends_with("max_abs_error") {
                                0.01 * v
                            } else {
                                v
                            })
                        })
                        .collect(),
                    status: Status::Ok,
                    message: String::new(),
                });
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let files = write(dir.path(), &columns, &rows).unwrap();
        let names: Vec<String> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "sweep_steady_state.png",
                "sweep_steady_state.svg",
                "sweep_figures.png",
                "sweep_figures.svg",
                "sweep_boxes.png",
                "sweep_boxes.svg"
            ]
        );
        // Compact: 1600 px wide, the 12 other figures in 3 rows of 4.
        let png = std::fs::read(dir.path().join("sweep_figures.png")).unwrap();
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 1600);
        assert!(h < 1500, "{h} px high");
        if !::figures::fonts_available() {
            return;
        }
        let ss = Svg::read(&dir.path().join("sweep_steady_state.svg"));
        let other = Svg::read(&dir.path().join("sweep_figures.svg"));
        let boxes = Svg::read(&dir.path().join("sweep_boxes.svg"));
        for t in [
            "steady-state error of ψ [%]",
            "steady-state error of φ [%]",
            "criterion 1.5 %",
            "fraction of runs ≤ x",
            // 6 of dob's 8 runs meet the criterion
            "dob: 75 % ≤ 1.5 %",
            "pd: 0 % ≤ 1.5 %",
        ] {
            assert!(ss.has_text(t), "{t:?} in {:?}", ss.texts);
        }
        // A log axis: decades from 0.1 to 100.
        for t in ["0.1", "1", "10"] {
            assert!(ss.has_text(t), "tick {t} in {:?}", ss.texts);
        }
        for t in [
            "max |e_ψ| [deg]",
            "IAE ∫|e_φ|dt [rad·s]",
            "settling time of ψ [s]",
            "effort ∫u₁²dt [MU²·s]",
        ] {
            assert!(other.has_text(t), "{t:?} in {:?}", other.texts);
        }
        for svg in [&ss, &other, &boxes] {
            assert_eq!(svg.signed_zeros(), Vec::<&str>::new());
        }
        for (k, mode) in ["dob", "pd", "pid"].iter().enumerate() {
            let want = PALETTE[k].hex();
            assert_eq!(other.legend_color(mode).as_deref(), Some(want.as_str()));
            assert!(ss.curve_colors(3).contains(&want), "{mode} in the CDF");
            assert!(
                boxes.strokes.iter().any(|(c, _, _)| *c == want),
                "{mode}'s boxes"
            );
        }
        // The criterion is drawn: dashes of the reference colour in the CDF and the boxes.
        let dashed = ::figures::plot::REFERENCE.hex();
        assert!(ss.strokes.iter().filter(|(c, _, _)| *c == dashed).count() > 10);
        assert!(
            boxes
                .strokes
                .iter()
                .filter(|(c, _, _)| *c == dashed)
                .count()
                > 10
        );
    }
}
