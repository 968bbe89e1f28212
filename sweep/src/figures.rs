//! The sweep's figures, drawn from the rows alone: each figure's distribution per mode as box
//! plots (p5–p95 whiskers, quartiles, median, maximum) and as empirical CDFs, the steady-state
//! errors against the 1.5 % criterion in a figure of their own.

use super::table::percentile;
use super::table::{CRITERION_PCT, Columns, Row};
use ::figures::plot::{
    BoxPanel, BoxStats, Panel, PlotError, Series, write_box_figure, write_figure,
};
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

/// Writes `sweep_steady_state` (one panel per axis), `sweep_figures` (every other figure's
/// CDF) and `sweep_boxes` (every figure's box per mode), PNG and SVG; returns the files.
pub fn write(dir: &Path, columns: &Columns, rows: &[Row]) -> Result<Vec<PathBuf>, PlotError> {
    let data: Vec<(String, Cdfs)> = columns
        .metrics
        .iter()
        .enumerate()
        .map(|(k, name)| (name.clone(), cdfs(rows, k)))
        .collect();
    fn panel<'a>(name: &str, d: &'a Cdfs) -> Panel<'a> {
        Panel {
            title: format!("{name}: fraction of runs at or below"),
            y_label: "fraction of runs".into(),
            x_label: Some(name.to_string()),
            series: d
                .iter()
                .map(|(mode, (x, p))| Series {
                    label: mode.clone(),
                    t: x,
                    y: p.clone(),
                })
                .collect(),
        }
    }
    let (ss, other): (Vec<_>, Vec<_>) = data
        .iter()
        .filter(|(_, d)| !d.is_empty())
        .partition(|(n, _)| n.ends_with(".steady_state_error_pct"));
    let mut files = Vec::new();
    if !ss.is_empty() {
        let panels: Vec<Panel> = ss.iter().map(|(n, d)| panel(n, d)).collect();
        files.extend(write_figure(
            dir,
            "sweep_steady_state",
            &format!("steady-state error per mode (criterion {CRITERION_PCT} %)"),
            &panels,
        )?);
    }
    if !other.is_empty() {
        let panels: Vec<Panel> = other.iter().map(|(n, d)| panel(n, d)).collect();
        files.extend(write_figure(
            dir,
            "sweep_figures",
            "figures per mode",
            &panels,
        )?);
    }
    let boxes: Vec<BoxPanel> = data
        .iter()
        .filter(|(_, d)| !d.is_empty())
        .map(|(name, d)| BoxPanel {
            title: name.clone(),
            y_label: name.rsplit('.').next().unwrap_or(name).to_string(),
            boxes: d
                .iter()
                .map(|(mode, (sorted, _))| box_of(mode, sorted))
                .collect(),
        })
        .collect();
    if !boxes.is_empty() {
        files.extend(write_box_figure(
            dir,
            "sweep_boxes",
            "distribution per mode",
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
}
