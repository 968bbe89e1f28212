//! The run's metrics as a hook of the experiment's run: every row fed to a recorder, and
//! `metrics.json` written at the end (or, when a call hangs, from the rows on disk).

use crate::{MIN_SEGMENT_S, MetricsRecorder, RunMetrics};
use anyhow::Result;
use cosim::results::ResultSink;
use experiment::products;
use experiment::run::{Built, RunEnd, RunHook, TimeoutWriter};
use experiment::{Config, Finished, RunOptions, UnitLoader};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Scores a run by the config's axes and motors.
#[derive(Default)]
pub struct Metrics {
    recorder: Rc<RefCell<MetricsRecorder>>,
    scenario: String,
    metrics: Option<RunMetrics>,
}

/// The config's axes and motors, as columns of the recorded rows (time is column 0).
pub fn recorder(cfg: &Config, columns: &[String]) -> MetricsRecorder {
    let col = |name: &str| columns.iter().position(|c| c == name).map(|i| i + 1);
    let mut m = MetricsRecorder::default();
    for a in &cfg.axes {
        if let (Some(y), Some(r)) = (col(&a.output), col(&a.reference)) {
            let min = a.min_segment_s.unwrap_or(MIN_SEGMENT_S);
            m.axis(&a.name, y, r, min, a.unit.as_deref());
        }
    }
    for mo in &cfg.motors {
        if let Some(u) = col(&mo.signal) {
            m.motor(&mo.name, u);
        }
    }
    m
}

impl Metrics {
    /// The metrics of the run, once it is over.
    pub fn take(&mut self) -> Option<RunMetrics> {
        self.metrics.take()
    }
}

impl RunHook for Metrics {
    fn observe(&mut self, run: &Built<'_>, columns: &[String], sink: &mut ResultSink) {
        self.scenario = run.cfg.scenario.clone();
        *self.recorder.borrow_mut() = recorder(run.cfg, columns);
        let feed = Rc::clone(&self.recorder);
        sink.observe(move |row| feed.borrow_mut().add(row));
    }

    fn on_timeout(&self, run: &Built<'_>) -> Option<TimeoutWriter> {
        let dir = run.opts.out_dir.clone()?;
        let csv = run.opts.results_file()?;
        let cfg = run.cfg.clone();
        let (mode, stop, h) = (run.mode.to_string(), run.stop, run.step);
        let provenance = run.provenance.clone();
        let started = std::time::Instant::now();
        Some(Box::new(move |why: &str| {
            // The rows on disk give the figures (the hung thread keeps its own).
            let trace = match experiment::results::read_csv(&csv) {
                Ok(t) => t,
                Err(e) => return eprintln!("error: reading the results back: {e:#}"),
            };
            let mut recorder = recorder(&cfg, &trace.names()[1..]);
            let columns: Vec<&[f64]> = trace
                .names()
                .iter()
                .filter_map(|n| trace.column(n))
                .collect();
            let mut row = vec![0.0; columns.len()];
            for i in 0..trace.len() {
                for (v, col) in row.iter_mut().zip(&columns) {
                    *v = col[i];
                }
                recorder.add(&row);
            }
            let (axes, motors) = recorder.finish();
            let metrics = RunMetrics {
                scenario: cfg.scenario.clone(),
                mode,
                stop_time: stop,
                step: h,
                wall_time_s: started.elapsed().as_secs_f64(),
                axes,
                motors,
                error: Some(why.to_string()),
                note: None,
                provenance: Some(provenance),
            };
            if let Err(e) = products::write_json(&dir.join(products::METRICS_JSON), &metrics) {
                eprintln!("error: {e:#}");
            }
        }))
    }

    fn finish(&mut self, end: &mut RunEnd, dir: Option<&Path>) -> Result<Vec<PathBuf>> {
        let (axes, motors) = self.recorder.borrow().finish();
        for (name, a) in &axes {
            if let Some(note) = crate::report::ramp_note(a) {
                log::warn!("axis '{name}': {note}");
            }
        }
        let mut metrics = RunMetrics {
            scenario: self.scenario.clone(),
            mode: end.mode.clone(),
            stop_time: end.stop_time,
            step: end.step,
            wall_time_s: end.wall_time_s,
            axes,
            motors,
            error: end.error.clone(),
            note: end.note.clone(),
            provenance: Some(end.provenance.clone()),
        };
        // A figure is a number or the run is not scored: it ends as failed, saying which.
        if metrics.error.is_none()
            && let Some(what) = metrics.non_finite_figure()
        {
            metrics.error = Some(format!(
                "the recorded values are finite but too large to score: {what}"
            ));
            end.error = metrics.error.clone();
        }
        let mut files = Vec::new();
        if let Some(dir) = dir {
            files.push(products::write_json(
                &dir.join(products::METRICS_JSON),
                &metrics,
            )?);
        }
        self.metrics = Some(metrics);
        Ok(files)
    }
}

/// What a scored run produced. `metrics.error` is set when it stopped early.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The run's figures, as metrics.json holds them.
    pub metrics: RunMetrics,
    /// Every row with [`RunOptions::keep_trace`], else the extreme rows the figures need.
    pub trace: cosim::results::Trace,
    /// Rows the run recorded.
    pub rows: u64,
    /// results.csv, metrics.json, run.json (in that order), where written.
    pub files: Vec<PathBuf>,
    /// The unit each column of `trace` is shown in (`experiment::run::column_units`).
    pub units: std::collections::BTreeMap<String, experiment::fmi::DisplayUnit>,
}

impl RunOutcome {
    /// A run that failed before its first row (during initialization) did not start: its
    /// error is the command's error, said once, with no table of figures it never had
    /// (metrics.json, already written, records it too).
    pub fn not_started(&self) -> Result<()> {
        match &self.metrics.error {
            Some(e) if self.rows == 0 => Err(anyhow::anyhow!("{e}")),
            _ => Ok(()),
        }
    }
}

/// Runs `cfg` as [`experiment::run()`] does, scored: metrics.json beside results.csv, and the
/// metrics returned. `hooks` show it besides (the live view).
pub fn run(
    cfg: &Config,
    loader: &mut dyn UnitLoader,
    opts: &RunOptions,
    hooks: &mut [&mut dyn RunHook],
) -> Result<RunOutcome> {
    let mut metrics = Metrics::default();
    let mut all: Vec<&mut dyn RunHook> = Vec::with_capacity(hooks.len() + 1);
    for h in hooks.iter_mut() {
        all.push(&mut **h);
    }
    all.push(&mut metrics);
    let Finished {
        end,
        trace,
        files,
        units,
    } = experiment::run(cfg, loader, opts, &mut all)?;
    let metrics = metrics
        .take()
        .expect("the metrics hook finishes with every run that returns");
    Ok(RunOutcome {
        metrics,
        trace,
        rows: end.rows,
        files,
        units,
    })
}
