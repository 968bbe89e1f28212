//! The sweep's files: `runs.csv` (one row per run: index, draw, seed, mode, the drawn values,
//! the axis and motor figures of metrics.json, status, message), `summary.json` (per mode and
//! figure: n, mean, std, p5, p50, p95, max; the fraction of runs meeting the 1.5 %
//! steady-state criterion and the fraction that failed) and `sweep.json` (what was planned).
//!
//! Rows reach `runs.csv.partial` as they finish (nothing is lost to an interruption) and
//! `runs.csv` sorted by index at the end. Numbers are written in their shortest round-trip
//! form, so `summary.json` computed from a re-read `runs.csv` (as `merge` does) is the same.

use super::Planned;
use super::sample::Param;
use crate::config::{AxisEntry, MotorEntry};
use crate::metrics::{AxisMetrics, MotorMetrics, RunMetrics};
use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

pub const RUNS_CSV: &str = "runs.csv";
pub const SUMMARY_JSON: &str = "summary.json";
pub const SWEEP_JSON: &str = "sweep.json";
const PARTIAL: &str = "runs.csv.partial";
/// The paper's steady-state criterion (its Fig. 8: "about 1.5 %").
pub const CRITERION_PCT: f64 = 1.5;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ok,
    Failed,
}

/// One run's line.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub index: u64,
    pub draw: u64,
    pub mode: String,
    pub values: Vec<f64>,
    /// In [`Columns::metrics`] order; `None` where the run gave none.
    pub metrics: Vec<Option<f64>>,
    pub status: Status,
    pub message: String,
}

impl Row {
    pub fn failed(p: &Planned, message: String) -> Row {
        Row {
            index: p.index,
            draw: p.draw,
            mode: p.mode.label.clone(),
            values: p.values.clone(),
            metrics: Vec::new(),
            status: Status::Failed,
            message,
        }
    }

    pub fn from_metrics(
        p: &Planned,
        m: &RunMetrics,
        axes: &[AxisEntry],
        motors: &[MotorEntry],
    ) -> Row {
        let mut metrics = Vec::new();
        for a in axes {
            match m.axes.get(&a.name) {
                Some(x) => metrics.extend(x.figures()),
                None => metrics.extend([None; AxisMetrics::FIGURES.len()]),
            }
        }
        for u in motors {
            match m.motors.get(&u.name) {
                Some(x) => metrics.extend(x.figures().map(Some)),
                None => metrics.extend([None; MotorMetrics::FIGURES.len()]),
            }
        }
        // A run that stopped early (an FMU error, a non-finite value) is a failure; its
        // figures cover only the part that ran and stay out of the statistics.
        let (status, message) = match &m.error {
            Some(e) => (Status::Failed, e.clone()),
            None => (Status::Ok, String::new()),
        };
        Row {
            index: p.index,
            draw: p.draw,
            mode: p.mode.label.clone(),
            values: p.values.clone(),
            metrics: if status == Status::Ok {
                metrics
            } else {
                Vec::new()
            },
            status,
            message,
        }
    }

    /// Every assessed axis within the criterion (a failed run never is).
    fn meets_criterion(&self, columns: &Columns) -> bool {
        self.status == Status::Ok
            && columns.steady_state.iter().all(|&k| {
                self.metrics
                    .get(k)
                    .copied()
                    .flatten()
                    .is_some_and(|e| e <= CRITERION_PCT)
            })
    }
}

/// The column layout of one sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    pub varied: Vec<String>,
    pub metrics: Vec<String>,
    /// Positions in `metrics` of each axis's steady-state error.
    steady_state: Vec<usize>,
}

impl Columns {
    pub fn new(params: &[Param], axes: &[AxisEntry], motors: &[MotorEntry]) -> Columns {
        let mut metrics = Vec::new();
        let mut steady_state = Vec::new();
        for a in axes {
            for f in AxisMetrics::FIGURES {
                if f == "steady_state_error_pct" {
                    steady_state.push(metrics.len());
                }
                metrics.push(format!("{}.{f}", a.name));
            }
        }
        for u in motors {
            metrics.extend(
                MotorMetrics::FIGURES
                    .iter()
                    .map(|f| format!("{}.{f}", u.name)),
            );
        }
        Columns {
            varied: params.iter().map(|p| p.varied.name.clone()).collect(),
            metrics,
            steady_state,
        }
    }

    fn header(&self) -> Vec<String> {
        let mut h = vec!["index".into(), "draw".into(), "seed".into(), "mode".into()];
        h.extend(self.varied.iter().cloned());
        h.extend(self.metrics.iter().cloned());
        h.extend(["status".into(), "message".into()]);
        h
    }

    /// The layout of a runs.csv header whose first `n_varied` middle columns are the drawn
    /// values (sweep.json says how many).
    fn from_header(h: &[String], n_varied: usize) -> Result<Columns> {
        let n = h.len();
        if n < 6 + n_varied
            || h[..4] != ["index", "draw", "seed", "mode"]
            || h[n - 2..] != ["status", "message"]
        {
            bail!("not a sweep's runs.csv header: {}", h.join(","));
        }
        let metrics: Vec<String> = h[4 + n_varied..n - 2].to_vec();
        let steady_state = metrics
            .iter()
            .enumerate()
            .filter(|(_, c)| c.ends_with(".steady_state_error_pct"))
            .map(|(k, _)| k)
            .collect();
        Ok(Columns {
            varied: h[4..4 + n_varied].to_vec(),
            metrics,
            steady_state,
        })
    }
}

fn number(x: f64) -> String {
    zmij::Buffer::new().format(x).to_string()
}

fn record(row: &Row, seed: u64, columns: &Columns) -> Vec<String> {
    let mut r = vec![
        row.index.to_string(),
        row.draw.to_string(),
        seed.to_string(),
        row.mode.clone(),
    ];
    r.extend(row.values.iter().map(|&v| number(v)));
    for k in 0..columns.metrics.len() {
        r.push(
            row.metrics
                .get(k)
                .copied()
                .flatten()
                .map(number)
                .unwrap_or_default(),
        );
    }
    r.push(
        match row.status {
            Status::Ok => "ok",
            Status::Failed => "failed",
        }
        .into(),
    );
    r.push(row.message.clone());
    r
}

/// What a sweep planned and ran (`sweep.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    pub spec: String,
    pub seed: u64,
    pub samples: usize,
    pub modes: Vec<String>,
    pub varied: Vec<String>,
    pub planned_runs: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<String>,
    pub runs: u64,
    pub interrupted: bool,
}

/// `runs.csv.partial`, a row per finished run, flushed at once.
pub struct Sink {
    writer: csv::Writer<File>,
    seed: u64,
    columns: Columns,
}

impl Sink {
    pub fn create(dir: &Path, columns: &Columns, seed: u64) -> Result<Sink> {
        // Nothing of an earlier sweep in this directory may pass for this one's.
        for stale in [RUNS_CSV, SUMMARY_JSON, SWEEP_JSON, PARTIAL] {
            let _ = std::fs::remove_file(dir.join(stale));
        }
        for stem in ["sweep_steady_state", "sweep_figures", "sweep_boxes"] {
            for ext in crate::plot::FORMATS {
                let _ = std::fs::remove_file(dir.join(format!("{stem}.{ext}")));
            }
        }
        let _ = std::fs::remove_dir_all(dir.join("worst"));
        let _ = std::fs::remove_dir_all(dir.join("traces"));
        let path = dir.join(PARTIAL);
        let mut writer = csv::Writer::from_path(&path)
            .with_context(|| format!("creating {}", path.display()))?;
        writer.write_record(columns.header())?;
        writer.flush()?;
        Ok(Sink {
            writer,
            seed,
            columns: columns.clone(),
        })
    }

    pub fn append(&mut self, row: &Row) -> Result<()> {
        self.writer
            .write_record(record(row, self.seed, &self.columns))?;
        self.writer.flush()?;
        Ok(())
    }
}

/// Linear-interpolation percentile of sorted data (numpy's default).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    let pos = q / 100.0 * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    pub p5: f64,
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
}

impl Stats {
    /// `None` for no values: a figure with no value has no statistics (never a 0).
    pub fn of(values: &[f64]) -> Option<Stats> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Stats {
            n,
            mean,
            std,
            p5: percentile(&v, 5.0),
            p50: percentile(&v, 50.0),
            p95: percentile(&v, 95.0),
            max: v[n - 1],
        })
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeSummary {
    pub runs: usize,
    pub failed: usize,
    pub failed_fraction: f64,
    /// Runs (of all, failed ones included) whose every axis settles within 1.5 %.
    pub meets_criterion_fraction: f64,
    pub criterion_pct: f64,
    /// Per figure over the runs that gave it; `null` when none did.
    pub metrics: BTreeMap<String, Option<Stats>>,
}

/// The summary of `rows`, per mode.
pub fn summary(rows: &[Row], columns: &Columns) -> BTreeMap<String, ModeSummary> {
    let mut by_mode: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
    for r in rows {
        by_mode.entry(&r.mode).or_default().push(r);
    }
    by_mode
        .into_iter()
        .map(|(mode, rs)| {
            let failed = rs.iter().filter(|r| r.status == Status::Failed).count();
            let meets = rs.iter().filter(|r| r.meets_criterion(columns)).count();
            let metrics = columns
                .metrics
                .iter()
                .enumerate()
                .map(|(k, name)| {
                    let v: Vec<f64> = rs
                        .iter()
                        .filter_map(|r| r.metrics.get(k).copied().flatten())
                        .collect();
                    (name.clone(), Stats::of(&v))
                })
                .collect();
            let n = rs.len();
            (
                mode.to_string(),
                ModeSummary {
                    runs: n,
                    failed,
                    failed_fraction: failed as f64 / n as f64,
                    meets_criterion_fraction: meets as f64 / n as f64,
                    criterion_pct: CRITERION_PCT,
                    metrics,
                },
            )
        })
        .collect()
}

/// The indices of the `k` finished runs with the largest steady-state error over the axes,
/// worst first (ties: the lower index first).
pub fn worst(rows: &[Row], columns: &Columns, k: usize) -> Vec<u64> {
    let mut scored: Vec<(f64, u64)> = rows
        .iter()
        .filter(|r| r.status == Status::Ok)
        .filter_map(|r| {
            let e = columns
                .steady_state
                .iter()
                .filter_map(|&k| r.metrics.get(k).copied().flatten())
                .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))))?;
            Some((e, r.index))
        })
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    scored.into_iter().take(k).map(|(_, i)| i).collect()
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(v)?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))
}

/// Writes runs.csv (sorted rows), summary.json and sweep.json, and removes the partial file.
pub fn finish(dir: &Path, columns: &Columns, rows: &[Row], meta: &SweepMeta) -> Result<()> {
    let path = dir.join(RUNS_CSV);
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("creating {}", path.display()))?;
    w.write_record(columns.header())?;
    for r in rows {
        w.write_record(record(r, meta.seed, columns))?;
    }
    w.flush()?;
    write_json(&dir.join(SUMMARY_JSON), &summary(rows, columns))?;
    write_json(&dir.join(SWEEP_JSON), meta)?;
    let _ = std::fs::remove_file(dir.join(PARTIAL));
    Ok(())
}

/// Reads a runs.csv back; `n_varied` as in [`Columns::from_header`].
pub fn read(path: &Path, n_varied: usize) -> Result<(Columns, Vec<Row>, u64)> {
    let at = |e: String| anyhow!("{}: {e}", path.display());
    let mut r = csv::Reader::from_path(path).map_err(|e| at(e.to_string()))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| at(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    let columns = Columns::from_header(&header, n_varied).map_err(|e| at(e.to_string()))?;
    let (nv, nm) = (columns.varied.len(), columns.metrics.len());
    let mut rows = Vec::new();
    let mut seed = 0;
    for rec in r.records() {
        let rec = rec.map_err(|e| at(e.to_string()))?;
        let line = rec.position().map_or(0, |p| p.line());
        let num = |k: usize| -> Result<f64> {
            rec[k]
                .parse::<f64>()
                .map_err(|_| at(format!("line {line}: '{}' is not a number", &rec[k])))
        };
        let int = |k: usize| -> Result<u64> {
            rec[k]
                .parse::<u64>()
                .map_err(|_| at(format!("line {line}: '{}' is not an index", &rec[k])))
        };
        seed = int(2)?;
        let status = match &rec[4 + nv + nm] {
            "ok" => Status::Ok,
            "failed" => Status::Failed,
            s => return Err(at(format!("line {line}: status '{s}'"))),
        };
        let metrics = if status == Status::Ok {
            (0..nm)
                .map(|k| {
                    let cell = &rec[4 + nv + k];
                    if cell.is_empty() {
                        Ok(None)
                    } else {
                        num(4 + nv + k).map(Some)
                    }
                })
                .collect::<Result<_>>()?
        } else {
            Vec::new()
        };
        rows.push(Row {
            index: int(0)?,
            draw: int(1)?,
            mode: rec[3].to_string(),
            values: (0..nv).map(|k| num(4 + k)).collect::<Result<_>>()?,
            metrics,
            status,
            message: rec[5 + nv + nm].to_string(),
        });
    }
    Ok((columns, rows, seed))
}

/// `sweep merge`: the shards of one sweep into the files one process writes. Refuses shards
/// of different sweeps, a run present twice, and (naming them) runs no shard has.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let mut all: Option<(Columns, SweepMeta)> = None;
    let mut rows: Vec<Row> = Vec::new();
    let mut interrupted = false;
    for d in dirs {
        let meta_path = d.join(SWEEP_JSON);
        let meta: SweepMeta = serde_json::from_str(
            &std::fs::read_to_string(&meta_path)
                .with_context(|| format!("reading {}", meta_path.display()))?,
        )
        .with_context(|| format!("reading {}", meta_path.display()))?;
        let (columns, mut r, _) = read(&d.join(RUNS_CSV), meta.varied.len())?;
        interrupted |= meta.interrupted;
        match &all {
            None => all = Some((columns, meta)),
            Some((c, m)) => {
                let same = |a: &SweepMeta, b: &SweepMeta| {
                    (
                        a.seed,
                        a.samples,
                        &a.modes,
                        &a.varied,
                        a.planned_runs,
                        &a.spec,
                    ) == (
                        b.seed,
                        b.samples,
                        &b.modes,
                        &b.varied,
                        b.planned_runs,
                        &b.spec,
                    )
                };
                if *c != columns || !same(m, &meta) {
                    bail!(
                        "{} is a shard of another sweep than {} (spec, seed, modes, varied \
                         parameters or columns differ)",
                        d.display(),
                        dirs[0].display()
                    );
                }
            }
        }
        rows.append(&mut r);
    }
    let (columns, first) = all.ok_or_else(|| anyhow!("sweep merge: no directory given"))?;
    rows.sort_by_key(|r| r.index);
    if let Some(w) = rows.windows(2).find(|w| w[0].index == w[1].index) {
        bail!("sweep merge: run {} is in two shards", w[0].index);
    }
    let missing: Vec<u64> = (0..first.planned_runs)
        .filter(|i| rows.binary_search_by_key(i, |r| r.index).is_err())
        .take(10)
        .collect();
    if !missing.is_empty() && !interrupted {
        bail!(
            "sweep merge: the shards lack planned runs (first missing: {:?}); merge every shard",
            missing
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let meta = SweepMeta {
        shard: None,
        runs: rows.len() as u64,
        interrupted,
        ..first
    };
    finish(out, &columns, &rows, &meta)?;
    // The distributions from the rows (the worst run's trajectory needs the FMUs: `sweep`
    // draws it).
    super::figures::write(out, &columns, &rows)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_moments_match_numpy() {
        // numpy.percentile([3, 1, 4, 1, 5], [5, 50, 95]) = [1, 3, 4.8]; std(ddof=1) = √3.2
        let s = Stats::of(&[3.0, 1.0, 4.0, 1.0, 5.0]).unwrap();
        assert_eq!((s.p5, s.p50, s.p95, s.max, s.n), (1.0, 3.0, 4.8, 5.0, 5));
        assert!((s.mean - 2.8).abs() < 1e-15);
        assert!((s.std - 1.7888543819998317).abs() < 1e-12);
        assert_eq!(Stats::of(&[]), None);
    }
}
