//! The sweep's files: `runs.csv` (one row per run: index, draw, seed, mode, the drawn values,
//! the axis and motor figures of metrics.json, status, message), `summary.json` (per mode and
//! figure: n, mean, std, p5, p50, p95, max; the fraction of runs meeting the 1.5 %
//! steady-state criterion and the fraction that failed) and `sweep.json` (what was planned).
//!
//! Rows reach `runs.csv.partial` as they finish (nothing is lost to an interruption) and
//! `runs.csv` sorted by index at the end. Numbers are written in their shortest round-trip
//! form, so `summary.json` computed from a re-read `runs.csv` (as `merge` does) is the same.

use super::Planned;
use super::fingerprint::Fingerprint;
use super::sample::Param;
use anyhow::{Context, Result, anyhow, bail};
use experiment::config::{AxisEntry, MotorEntry};
use metrics::{AxisMetrics, MotorMetrics, RunMetrics};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

/// One row per run, sorted by index.
pub const RUNS_CSV: &str = "runs.csv";
/// The statistics per mode and figure ([`ModeSummary`]).
pub const SUMMARY_JSON: &str = "summary.json";
/// What was planned and ran ([`SweepMeta`]).
pub const SWEEP_JSON: &str = "sweep.json";
const PARTIAL: &str = "runs.csv.partial";
/// The paper's steady-state criterion (its Fig. 8: "about 1.5 %").
pub const CRITERION_PCT: f64 = 1.5;

/// How a run ended, as runs.csv's `status` column says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// It ran to its end and was scored.
    Ok,
    /// It could not be built or stopped early; its figures stay out of the statistics.
    Failed,
}

/// One run's line.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The run index ([`Planned::index`]).
    pub index: u64,
    /// The draw ([`Planned::draw`]).
    pub draw: u64,
    /// The mode's label.
    pub mode: String,
    /// The drawn values, in [`Columns::varied`] order.
    pub values: Vec<f64>,
    /// In [`Columns::metrics`] order; `None` where the run gave none.
    pub metrics: Vec<Option<f64>>,
    /// How the run ended.
    pub status: Status,
    /// Why a failed run failed; empty for one that did not.
    pub message: String,
}

impl Row {
    /// The row of a planned run that failed without figures: it could not be set up or run,
    /// or its figures could not be drawn.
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

    /// The row of a scored run: its figures in the order of [`Columns::new`] of the same
    /// `axes` and `motors`; a run that stopped early (metrics' `error`) is a failure without
    /// figures.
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
    /// The varied parameters' names.
    pub varied: Vec<String>,
    /// The figures' names, `axis.figure` per axis then `motor.figure` per motor.
    pub metrics: Vec<String>,
    /// Positions in `metrics` of each axis's steady-state error.
    steady_state: Vec<usize>,
}

impl Columns {
    /// The layout of a sweep of `params` scored on `axes` and `motors`.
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
    /// The spec file's path.
    pub spec: String,
    /// The spec's seed.
    pub seed: u64,
    /// Draws per grid point.
    pub samples: u64,
    /// The labels of the modes run, in run-index order.
    pub modes: Vec<String>,
    /// The varied parameters' names (the first columns after `mode` in runs.csv).
    pub varied: Vec<String>,
    /// Runs of the whole plan, every shard's together.
    pub planned_runs: u64,
    /// `K/N` when this directory holds one shard's runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<String>,
    /// Rows in runs.csv.
    pub runs: u64,
    /// The sweep was stopped by a signal before every run of its plan finished.
    pub interrupted: bool,
    /// Runs of this directory's plan (its shard's, or the whole) have no row.
    #[serde(default)]
    pub partial: bool,
    /// How many runs of this directory's plan have no row.
    #[serde(default)]
    pub missing_runs: u64,
    /// What decides the runs; `None` only in a file of a version that wrote none.
    #[serde(default)]
    pub fingerprint: Option<Fingerprint>,
    /// Per instance, where its FMU was read (for reading only: cluster nodes may differ).
    #[serde(default)]
    pub fmu_paths: BTreeMap<String, String>,
}

/// `runs.csv.partial`, a row per finished run, flushed at once.
pub struct Sink {
    writer: csv::Writer<File>,
    seed: u64,
    columns: Columns,
}

impl Sink {
    /// Starts `dir`'s partial file with the header of `columns`, after removing every file an
    /// earlier sweep left in `dir`.
    pub fn create(dir: &Path, columns: &Columns, seed: u64) -> Result<Sink> {
        // Nothing of an earlier sweep in this directory may pass for this one's.
        for stale in [RUNS_CSV, SUMMARY_JSON, SWEEP_JSON, PARTIAL] {
            let _ = std::fs::remove_file(dir.join(stale));
        }
        for stem in ["sweep_steady_state", "sweep_figures", "sweep_boxes"] {
            for ext in ::figures::FORMATS {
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

    /// Writes one finished run's row and flushes it.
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

/// The statistics of one figure over a mode's runs (summary.json).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// How many runs gave the figure.
    pub n: usize,
    /// The mean.
    pub mean: f64,
    /// The sample standard deviation (n − 1; 0 for a single value).
    pub std: f64,
    /// The 5th percentile (linear interpolation, as numpy's default).
    pub p5: f64,
    /// The median.
    pub p50: f64,
    /// The 95th percentile.
    pub p95: f64,
    /// The largest value.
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

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// One mode's part of summary.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeSummary {
    /// The mode's rows.
    pub runs: usize,
    /// The rows with status `failed`.
    pub failed: usize,
    /// `null` for a mode none of whose runs is there (a partial merge).
    pub failed_fraction: Option<f64>,
    /// Runs (of all, failed ones included) whose every axis settles within 1.5 %.
    pub meets_criterion_fraction: Option<f64>,
    /// The steady-state criterion applied \[%\] ([`CRITERION_PCT`]).
    pub criterion_pct: f64,
    /// Per figure over the runs that gave it; `null` when none did.
    pub metrics: BTreeMap<String, Option<Stats>>,
    /// Planned runs of this mode have no row: the statistics are of the others only.
    #[serde(skip_serializing_if = "is_false")]
    pub partial: bool,
    /// How many planned runs of this mode have no row.
    #[serde(skip_serializing_if = "is_zero")]
    pub missing_runs: u64,
}

/// Per mode, the planned runs (`planned`, in the order of `modes`) that `rows` lack.
pub fn missing_by_mode(modes: &[String], planned: &[u64], rows: &[Row]) -> BTreeMap<String, u64> {
    modes
        .iter()
        .zip(planned)
        .map(|(m, &n)| {
            let have = rows.iter().filter(|r| &r.mode == m).count() as u64;
            (m.clone(), n.saturating_sub(have))
        })
        .collect()
}

/// The summary of `rows`, per mode; `missing` (per mode, the planned runs without a row) marks
/// the modes whose statistics cover only part of the plan, and adds those with no row at all.
pub fn summary(
    rows: &[Row],
    columns: &Columns,
    missing: &BTreeMap<String, u64>,
) -> BTreeMap<String, ModeSummary> {
    let mut by_mode: BTreeMap<&str, Vec<&Row>> = BTreeMap::new();
    for (mode, _) in missing.iter().filter(|(_, n)| **n > 0) {
        by_mode.entry(mode).or_default();
    }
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
            let fraction = |k: usize| (n > 0).then(|| k as f64 / n as f64);
            let missing_runs = missing.get(mode).copied().unwrap_or(0);
            (
                mode.to_string(),
                ModeSummary {
                    runs: n,
                    failed,
                    failed_fraction: fraction(failed),
                    meets_criterion_fraction: fraction(meets),
                    criterion_pct: CRITERION_PCT,
                    metrics,
                    partial: missing_runs > 0,
                    missing_runs,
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

/// Writes runs.csv (sorted rows), summary.json (`missing` as for [`summary`]) and sweep.json,
/// and removes the partial file.
pub fn finish(
    dir: &Path,
    columns: &Columns,
    rows: &[Row],
    meta: &SweepMeta,
    missing: &BTreeMap<String, u64>,
) -> Result<()> {
    let path = dir.join(RUNS_CSV);
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("creating {}", path.display()))?;
    w.write_record(columns.header())?;
    for r in rows {
        w.write_record(record(r, meta.seed, columns))?;
    }
    w.flush()?;
    write_json(&dir.join(SUMMARY_JSON), &summary(rows, columns, missing))?;
    write_json(&dir.join(SWEEP_JSON), meta)?;
    let _ = std::fs::remove_file(dir.join(PARTIAL));
    Ok(())
}

/// One row of a runs.csv as read back: where it is and the seed it names.
struct ReadRow {
    line: u64,
    seed: u64,
    row: Row,
}

/// Reads a runs.csv back; `n_varied` as in `Columns::from_header`.
pub fn read(path: &Path, n_varied: usize) -> Result<(Columns, Vec<Row>, u64)> {
    let (columns, rows) = read_lines(path, n_varied)?;
    let seed = rows.last().map_or(0, |r| r.seed);
    Ok((columns, rows.into_iter().map(|r| r.row).collect(), seed))
}

fn read_lines(path: &Path, n_varied: usize) -> Result<(Columns, Vec<ReadRow>)> {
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
        rows.push(ReadRow {
            line,
            seed: int(2)?,
            row: Row {
                index: int(0)?,
                draw: int(1)?,
                mode: rec[3].to_string(),
                values: (0..nv).map(|k| num(4 + k)).collect::<Result<_>>()?,
                metrics,
                status,
                message: rec[5 + nv + nm].to_string(),
            },
        });
    }
    Ok((columns, rows))
}

/// A shard's sweep.json.
fn read_meta(dir: &Path) -> Result<SweepMeta> {
    let path = dir.join(SWEEP_JSON);
    let text = cosim::file::read_text(&path, cosim::file::SETTINGS_LIMIT)
        .map_err(|e| anyhow!("reading {}: {e}", path.display()))?;
    let meta: SweepMeta =
        serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))?;
    if meta.modes.is_empty() {
        bail!("{}: the sweep names no mode", path.display());
    }
    Ok(meta)
}

/// Each row of a shard's runs.csv is the planned run of its index (index = draw × modes +
/// mode), of the shard's slice, under the sweep's seed; refused naming the file and line.
fn check_rows(csv: &Path, meta: &SweepMeta, rows: &[ReadRow]) -> Result<()> {
    let shard = meta
        .shard
        .as_deref()
        .map(|s| {
            super::parse_shard(s).map_err(|_| {
                anyhow!(
                    "{}: shard '{s}' is not K/N",
                    csv.with_file_name(SWEEP_JSON).display()
                )
            })
        })
        .transpose()?;
    let m = meta.modes.len() as u64;
    for ReadRow { line, seed, row } in rows {
        let at = |what: String| anyhow!("{} line {line}: {what}", csv.display());
        let i = row.index;
        if i >= meta.planned_runs {
            return Err(at(format!(
                "run {i} is outside the plan of {} runs (indices 0 to {})",
                meta.planned_runs,
                meta.planned_runs.saturating_sub(1)
            )));
        }
        if row.draw != i / m {
            return Err(at(format!(
                "run {i} is draw {} of the plan (index = draw × {m} modes + mode), not draw {}",
                i / m,
                row.draw
            )));
        }
        let mode = &meta.modes[(i % m) as usize];
        if &row.mode != mode {
            return Err(at(format!(
                "run {i} is in mode '{mode}' in the plan, not '{}'",
                row.mode
            )));
        }
        if *seed != meta.seed {
            return Err(at(format!(
                "run {i} names seed {seed}, the sweep's is {}",
                meta.seed
            )));
        }
        if let Some((k, n)) = shard
            && i % n != k
        {
            return Err(at(format!(
                "run {i} is not of shard {k}/{n} (its index modulo {n} is {})",
                i % n
            )));
        }
    }
    if rows.len() as u64 != meta.runs {
        bail!(
            "{} has {} runs, its {SWEEP_JSON} says {}",
            csv.display(),
            rows.len(),
            meta.runs
        );
    }
    Ok(())
}

/// `sweep merge`: the shards of one sweep into the files one process writes. Refuses shards
/// whose fingerprints or plans differ (naming what differs), rows that are not the planned
/// run of their index, a run present twice, and an interrupted shard or runs no shard has
/// unless `partial`: then summary.json and sweep.json say how many runs are missing.
pub fn merge(dirs: &[PathBuf], out: &Path, partial: bool) -> Result<()> {
    let mut all: Option<(&Path, Columns, SweepMeta)> = None;
    let mut rows: Vec<(Row, usize)> = Vec::new();
    let mut interrupted = false;
    for (k, d) in dirs.iter().enumerate() {
        let meta = read_meta(d)?;
        let Some(fp) = &meta.fingerprint else {
            bail!(
                "{} records no fingerprint of what decided its runs (an older hil-runner \
                 wrote it): run that shard again",
                d.join(SWEEP_JSON).display()
            );
        };
        let csv = d.join(RUNS_CSV);
        let (columns, r) = read_lines(&csv, meta.varied.len())?;
        check_rows(&csv, &meta, &r)?;
        match &all {
            None => all = Some((d, columns, meta.clone())),
            Some((d0, c0, m0)) => {
                let (a, b) = (d0.display().to_string(), d.display().to_string());
                let mut diffs = m0
                    .fingerprint
                    .as_ref()
                    .map(|f0| f0.differences(&a, fp, &b))
                    .unwrap_or_default();
                let plan = |m: &SweepMeta| {
                    format!(
                        "{} planned runs of the modes {:?} varying {:?}, seed {}, {} samples",
                        m.planned_runs, m.modes, m.varied, m.seed, m.samples
                    )
                };
                if plan(m0) != plan(&meta) {
                    diffs.push(format!("{b} has {}, {a} {}", plan(&meta), plan(m0)));
                }
                if *c0 != columns {
                    diffs.push(format!("{b}'s {RUNS_CSV} has other columns than {a}'s"));
                }
                if !diffs.is_empty() {
                    bail!(
                        "sweep merge: {b} is not a shard of the sweep {a} is: {}",
                        diffs.join("; ")
                    );
                }
            }
        }
        if meta.interrupted && !partial {
            bail!(
                "sweep merge: {} was interrupted ({} of its runs missing): run that shard \
                 again, or give --partial to merge the runs there are",
                d.display(),
                meta.missing_runs
            );
        }
        interrupted |= meta.interrupted;
        rows.extend(r.into_iter().map(|r| (r.row, k)));
    }
    let (_, columns, first) = all.ok_or_else(|| anyhow!("sweep merge: no directory given"))?;
    rows.sort_by_key(|(r, _)| r.index);
    if let Some(w) = rows.windows(2).find(|w| w[0].0.index == w[1].0.index) {
        let (i, a, b) = (w[0].0.index, dirs[w[0].1].display(), dirs[w[1].1].display());
        if w[0].1 == w[1].1 {
            bail!("sweep merge: run {i} is in {a} twice");
        }
        bail!("sweep merge: run {i} is in {a} and in {b}");
    }
    let rows: Vec<Row> = rows.into_iter().map(|(r, _)| r).collect();
    // Every row is a distinct planned index (checked above): the rest are missing.
    let missing = first.planned_runs - rows.len() as u64;
    if missing > 0 && !partial {
        let first_missing: Vec<u64> = (0..first.planned_runs)
            .filter(|i| rows.binary_search_by_key(i, |r| r.index).is_err())
            .take(10)
            .collect();
        bail!(
            "sweep merge: the shards lack planned runs ({missing} of {}; first missing: \
             {first_missing:?}); merge every shard, or give --partial to merge the runs there \
             are",
            first.planned_runs
        );
    }
    let by_mode = missing_by_mode(
        &first.modes,
        &super::plan::runs_per_mode(first.planned_runs, first.modes.len(), None),
        &rows,
    );
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let meta = SweepMeta {
        shard: None,
        runs: rows.len() as u64,
        interrupted,
        partial: missing > 0,
        missing_runs: missing,
        ..first
    };
    finish(out, &columns, &rows, &meta, &by_mode)?;
    // The distributions from the rows (the worst run's trajectory needs the FMUs: `sweep`
    // draws it).
    super::figures::write(out, &columns, &rows)?;
    if missing > 0 {
        eprintln!(
            "sweep merge: partial: {missing} of the {} planned runs missing; summary.json and \
             sweep.json say so (\"partial\": true)",
            meta.planned_runs
        );
    }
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

    fn row(index: u64, mode: &str, sse: f64) -> Row {
        Row {
            index,
            draw: index / 2,
            mode: mode.into(),
            values: vec![],
            metrics: vec![Some(sse)],
            status: Status::Ok,
            message: String::new(),
        }
    }

    #[test]
    fn a_summary_with_runs_missing_says_so_per_mode() {
        let columns = Columns {
            varied: vec![],
            metrics: vec!["psi.steady_state_error_pct".into()],
            steady_state: vec![0],
        };
        // 3 draws in dob and pd; runs 0 and 2 (dob) came back, no pd run did.
        let rows = [row(0, "dob", 1.0), row(2, "dob", 2.0)];
        let modes = ["dob".to_string(), "pd".to_string()];
        let missing = missing_by_mode(&modes, &[3, 3], &rows);
        assert_eq!(missing, [("dob".into(), 1), ("pd".into(), 3)].into());
        let s = serde_json::to_value(summary(&rows, &columns, &missing)).unwrap();
        assert_eq!(s["dob"]["partial"], true);
        assert_eq!(s["dob"]["missing_runs"], 1);
        assert_eq!(s["dob"]["runs"], 2);
        assert_eq!(s["dob"]["meets_criterion_fraction"], 0.5);
        assert_eq!(s["pd"]["runs"], 0);
        assert_eq!(s["pd"]["missing_runs"], 3);
        assert!(s["pd"]["failed_fraction"].is_null());
        assert!(s["pd"]["metrics"]["psi.steady_state_error_pct"].is_null());
        // Complete: neither key is written.
        let all = [row(0, "dob", 1.0), row(1, "pd", 1.0)];
        let none = missing_by_mode(&modes, &[1, 1], &all);
        let s = serde_json::to_value(summary(&all, &columns, &none)).unwrap();
        assert!(s["dob"].get("partial").is_none() && s["dob"].get("missing_runs").is_none());
    }
}
