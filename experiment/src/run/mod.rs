//! One experiment from a [`Config`], in the order its data flow: [`prepare`] loads the units
//! and works out everything the run needs (start values, mode, columns, timing, provenance),
//! refusing what cannot make a run before any file is touched; [`Prepared::run`] opens the
//! results, steps the system and writes `results.csv` and `run.json`.
//!
//! What a run is scored and shown by (metrics, the live view, a progress line) comes in as
//! [`RunHook`]s, so this crate knows none of them: the `metrics` crate's hook writes
//! `metrics.json`, the `live` crate's serve the page. Units come from a [`UnitLoader`], so the
//! pipeline is the same for FMUs, test units and hardware adapters.

mod progress;
mod setup;
mod watchdog;

pub use setup::{start_values, timing};
pub use watchdog::TimeoutWriter;

use crate::board::{Board, RunState};
use crate::config::{Config, FmuEntry, InterfaceKind};
use crate::fmi::{CoSimUnit, DisplayUnit, ModelInfo};
use crate::products;
use crate::provenance::{Provenance, UnitProvenance};
use anyhow::{Context, Result, bail};
use cosim::results::{ResultSink, Trace};
use cosim::system::{Order, RunError, RunStats, StartValue, StepPlan, System, SystemSpec};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Communication step when neither the config, the command line nor the FMU gives one \[s\].
pub const DEFAULT_STEP: f64 = 1e-3;

/// Time slices of the figures' trace: finer than any figure's pixels.
pub const FIGURE_SLICES: usize = 2000;

/// Creates the unit for one `[fmus.NAME]` entry.
pub trait UnitLoader {
    /// The unit of `instance`; the error names the instance and what it was loading.
    fn load(&mut self, instance: &str, entry: &FmuEntry) -> Result<Box<dyn CoSimUnit>>;
}

/// Adjustments to a config (the command line's), and how the run is kept and paced.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Where results.csv and run.json go (and the hooks' files); none: in memory only.
    pub out_dir: Option<PathBuf>,
    /// The stop time, over the config's \[s\].
    pub stop: Option<f64>,
    /// The communication step, over the config's \[s\].
    pub step: Option<f64>,
    /// The stepping order, over the config's.
    pub order: Option<Order>,
    /// `--set` values; they win over the config's.
    pub sets: Vec<(String, StartValue)>,
    /// Show a progress bar on a terminal for runs longer than a second.
    pub progress: bool,
    /// Write every CSV row through to the file at once (HIL: a killed process loses at
    /// most the last period).
    pub flush_each_row: bool,
    /// Keep every row in [`Finished::trace`]; else only the extreme rows of
    /// [`FIGURE_SLICES`] time slices the figures need, so memory does not grow with the run.
    pub keep_trace: bool,
    /// Keep no row in memory at all: the run is scored by its hooks alone (a sweep's runs;
    /// no figures then).
    pub no_trace: bool,
    /// A call into a unit that does not return within this ends the run: the rows so far are
    /// on disk (each is written through), the hooks write what they make of them (metrics.json
    /// names the unit, the call and the time), and the process exits with status 2 (the call
    /// cannot be cancelled).
    pub call_timeout: Option<Duration>,
    /// `--record`: the columns of results.csv, names or glob patterns; the columns the config
    /// and the hooks need are recorded too but stay out of the file.
    pub record: Option<Vec<String>>,
    /// Rows of results.csv only at multiples of this (a whole number of steps) and the last.
    pub output_interval: Option<f64>,
    /// The results file instead of results.csv in `out_dir` (FMPy's `--output-file`); the
    /// other files still go to `out_dir`.
    pub output_file: Option<PathBuf>,
    /// Files the experiment's FMU paths point into (an extracted SSP package): kept until
    /// the run is over.
    pub resources: Option<Arc<tempfile::TempDir>>,
    /// What the command line added, for run.json and metrics.json's provenance.
    pub invocation: crate::provenance::Invocation,
    /// End the run at the next row on SIGINT/SIGTERM (with its results, metrics and the FMUs'
    /// temporary folders cleaned up). Off where a unit handles the signals itself (HIL).
    pub stop_on_signal: bool,
    /// Where a paced run's figures go (the progress line, the live view); HIL's adapter
    /// reports each period's deadlines on it too.
    pub board: Option<Arc<Board>>,
    /// Pace the steps by the wall clock, one communication step per step of time
    /// (`simulate --realtime`).
    pub realtime: bool,
}

impl RunOptions {
    /// Where the results CSV goes: [`RunOptions::output_file`], else results.csv in the
    /// output directory; none for a run in memory.
    pub fn results_file(&self) -> Option<PathBuf> {
        self.output_file
            .clone()
            .or_else(|| Some(self.out_dir.as_ref()?.join(products::RESULTS_CSV)))
    }
}

/// What the units and the experiment made of a run before it starts, as the hooks see it.
pub struct Built<'a> {
    /// The experiment being run (its adjustments are in `opts`).
    pub cfg: &'a Config,
    /// The units' model descriptions, in the order of `cfg.fmus`.
    pub units: &'a [ModelInfo],
    /// The run's options.
    pub opts: &'a RunOptions,
    /// The mode label of metrics.json.
    pub mode: &'a str,
    /// The start time \[s\].
    pub start: f64,
    /// The stop time \[s\].
    pub stop: f64,
    /// The communication step \[s\].
    pub step: f64,
    /// What made the run, as run.json will record it.
    pub provenance: &'a Provenance,
    /// The board the run reports on ([`RunOptions::board`] or its own).
    pub board: &'a Arc<Board>,
}

impl Built<'_> {
    /// The model description of variable `instance.variable`, if it has one.
    pub fn variable(&self, full: &str) -> Option<&crate::fmi::VarInfo> {
        let (inst, var) = full.split_once('.')?;
        let k = self.cfg.fmus.keys().position(|i| i == inst)?;
        self.units.get(k)?.variable(var)
    }
}

/// How a run ended, as run.json and metrics.json record it; hooks may amend it.
#[derive(Debug, Clone)]
pub struct RunEnd {
    /// The mode label of metrics.json.
    pub mode: String,
    /// The stop time the run was set for \[s\].
    pub stop_time: f64,
    /// The communication step \[s\].
    pub step: f64,
    /// How long the run took on the wall clock \[s\].
    pub wall_time_s: f64,
    /// Why it stopped early (the run's error), if it did.
    pub error: Option<String>,
    /// A unit's terminate request, if it ended the run.
    pub note: Option<String>,
    /// What made the run.
    pub provenance: Provenance,
    /// The recorded rows.
    pub rows: u64,
    /// The time of the last row.
    pub end_time: Option<f64>,
}

/// Something a run is scored or shown by. Every method has a default that does nothing.
pub trait RunHook {
    /// Columns to record beyond the experiment's own (they stay out of a `--record` file).
    fn columns(&self, _cfg: &Config) -> Vec<String> {
        Vec::new()
    }

    /// The system is built and checked; no output file is touched yet, so an error here
    /// leaves an earlier run's files as they were. A hook may steer the system here.
    fn built(&mut self, _run: &Built<'_>, _system: &mut System) -> Result<()> {
        Ok(())
    }

    /// The results are open: attach row observers. A row is the time, then the values of
    /// `columns` (the system's, as the hooks left it).
    fn observe(&mut self, _run: &Built<'_>, _columns: &[String], _sink: &mut ResultSink) {}

    /// Writes what the rows on disk make when a call into a unit hangs (`--call-timeout`).
    fn on_timeout(&self, _run: &Built<'_>) -> Option<TimeoutWriter> {
        None
    }

    /// The run is over and its units released: amend `end` (a hook's own failure), write
    /// into `dir`, and return the files written.
    fn finish(&mut self, _end: &mut RunEnd, _dir: Option<&Path>) -> Result<Vec<PathBuf>> {
        Ok(Vec::new())
    }
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Finished {
    /// How the run ended.
    pub end: RunEnd,
    /// Every row with [`RunOptions::keep_trace`], else the extreme rows the figures need.
    pub trace: Trace,
    /// The files written: results.csv, the hooks', run.json.
    pub files: Vec<PathBuf>,
    /// The unit each column of `trace` is shown in ([`column_units`]): what a figure groups
    /// curves by and labels its axes with.
    pub units: BTreeMap<String, DisplayUnit>,
}

/// The unit each of `columns` (`instance.variable`, or a signal's name) is shown in: its
/// variable's display unit if it declares one (rad shown in deg), else the variable's own
/// unit (factor 1); a signal takes the unit of the first input it drives, else deg for a
/// signal given in deg (the master keeps it in rad). A column of no known unit is absent.
pub fn column_units(
    cfg: &Config,
    infos: &[ModelInfo],
    columns: &[String],
) -> BTreeMap<String, DisplayUnit> {
    let var = |full: &str| {
        let (inst, name) = full.split_once('.')?;
        let k = cfg.fmus.keys().position(|i| i == inst)?;
        infos.get(k)?.variable(name)
    };
    let shown = |v: &crate::fmi::VarInfo| {
        let own = v.unit.clone().filter(|u| !u.is_empty())?;
        Some(
            v.display_unit
                .as_deref()
                .and_then(|d| v.display(d))
                .cloned()
                .unwrap_or(DisplayUnit {
                    name: own,
                    factor: 1.0,
                    offset: 0.0,
                }),
        )
    };
    let mut out = BTreeMap::new();
    for c in columns {
        let unit = match cfg.signals.iter().find(|s| s.name == *c) {
            Some(s) => {
                s.to.iter()
                    .filter_map(|t| var(t))
                    .find_map(shown)
                    .or_else(|| {
                        (s.unit.as_deref() == Some("deg")).then(|| DisplayUnit {
                            name: "deg".into(),
                            factor: 180.0 / std::f64::consts::PI,
                            offset: 0.0,
                        })
                    })
            }
            None => var(c).and_then(shown),
        };
        if let Some(u) = unit {
            out.insert(c.clone(), u);
        }
    }
    out
}

/// A run ready to start: its units loaded into a checked system, and what it records.
pub struct Prepared<'a> {
    cfg: &'a Config,
    opts: &'a RunOptions,
    system: System,
    plan: StepPlan,
    /// Start, stop and communication step.
    timing: (f64, f64, f64),
    infos: Vec<ModelInfo>,
    mode: String,
    provenance: Provenance,
    /// The names `--record` chose for results.csv, if it did.
    chosen: Option<Vec<String>>,
}

/// Loads the units of `cfg` and builds the checked system; `extra` are columns to record
/// beyond the experiment's own (the hooks'). Nothing is written.
pub fn prepare<'a>(
    cfg: &'a Config,
    loader: &mut dyn UnitLoader,
    opts: &'a RunOptions,
    extra: &[String],
) -> Result<Prepared<'a>> {
    let mut units = Vec::new();
    for (name, entry) in &cfg.fmus {
        // The loader's error names the instance and what it was loading (an FMU, a card).
        units.push(loader.load(name, entry)?);
    }
    let starts = start_values(cfg, &opts.sets, &|full| {
        setup::find_var(&units, full).cloned()
    })?;
    let mode = setup::mode_label(cfg, &starts, &units)?;
    let (record, chosen) = setup::record_list(cfg, opts, &units, extra)?;
    // The FMUs' default experiments in the order the file declares the instances.
    let mut info_refs: Vec<(usize, &ModelInfo)> = cfg
        .fmus
        .keys()
        .zip(&units)
        .map(|(name, u)| {
            let at = cfg.declared.iter().position(|d| d == name);
            (at.unwrap_or(usize::MAX), u.info())
        })
        .collect();
    info_refs.sort_by_key(|&(at, _)| at);
    let info_refs: Vec<&ModelInfo> = info_refs.into_iter().map(|(_, i)| i).collect();
    let (t0, stop, h) = timing(cfg, opts, &info_refs)?;
    if opts.call_timeout.is_some() && (chosen.is_some() || opts.output_interval.is_some()) {
        bail!(
            "--call-timeout takes the metrics of a stopped run from results.csv, which \
             --record and --output-interval thin: use one or the other"
        );
    }
    if let Some(dt) = opts.output_interval {
        let n = (dt / h).round();
        if !(n >= 1.0 && (dt - n * h).abs() <= 1e-9 * dt) {
            bail!(
                "the output interval {dt} s is not a whole number of communication steps of \
                 {h} s: give a multiple of the step (--step sets it)"
            );
        }
    }
    let order = opts.order.unwrap_or_else(|| cfg.order());
    let infos: Vec<ModelInfo> = units.iter().map(|u| u.info().clone()).collect();
    let starts_given = starts.clone();
    let events: Arc<[cosim::system::TimedSet]> = cfg.events().into();
    // The tables in their inputs' units and ranges, checked with the rest of the model: every
    // problem is said at once, before the run.
    let (sources, mut problems) = cfg.sources_for(&|full| setup::find_var(&units, full));
    let system = System::new(SystemSpec {
        units,
        connections: cfg
            .connections
            .iter()
            .map(|c| (c.from.clone(), c.to.clone()))
            .collect(),
        sources,
        start_values: starts,
        order,
        sequence: cfg.sequence.clone(),
        record,
        tolerance: cfg.tolerance,
        events: events.clone(),
    });
    let system = match system {
        Ok(system) if problems.is_empty() => system,
        Ok(_) => return Err(cosim::system::ModelError { problems }.into()),
        Err(e) => {
            problems.extend(e.problems);
            return Err(cosim::system::ModelError { problems }.into());
        }
    };
    for cycle in system.algebraic_loops() {
        log::warn!(
            "algebraic loop: {} (an output depends at the same instant on an input that \
             depends on it); the master does not iterate it: each step uses the values of the \
             loop it has at that point (Gauss-Seidel: this step's where already computed)",
            cycle.join(", ")
        );
    }
    let plan = system.plan(t0, stop, h);
    check_events(&system, &plan, t0, h)?;
    let provenance = Provenance {
        tool: crate::provenance::tool(),
        invocation: opts.invocation.clone(),
        units: cfg
            .fmus
            .iter()
            .zip(&infos)
            .map(|((name, entry), info)| (name.clone(), unit_provenance(entry, info)))
            .collect(),
        order: order.as_str().into(),
        sequence: system.sequence().iter().map(|s| s.to_string()).collect(),
        start_time: t0,
        stop_time: stop,
        step: h,
        tolerance: cfg.tolerance,
        output_interval: opts.output_interval,
        start_values: starts_given
            .iter()
            .map(|(n, v)| (n.clone(), v.as_given()))
            .collect(),
        algebraic_loops: system.algebraic_loops().to_vec(),
        events: crate::provenance::Events(events),
    };
    Ok(Prepared {
        cfg,
        opts,
        system,
        plan,
        timing: (t0, stop, h),
        infos,
        mode,
        provenance,
        chosen,
    })
}

/// An event applies before the step from the first communication point at or after it: one
/// that would fall on the run's last point (or after it) never would, so it is refused.
fn check_events(system: &System, plan: &StepPlan, t0: f64, h: f64) -> Result<()> {
    let end = plan.end();
    for at in system.event_times() {
        let k = ((at - t0) / h - 1e-9).ceil();
        let applies = (t0 + k * h).min(end);
        if !(at > t0 && applies < end - 1e-9 * h) {
            bail!(
                "the event at {at} s is outside the run from {t0} s to {end} s, or applies no \
                 earlier than its last communication point (an event at the start is a start \
                 value)"
            );
        }
        if (applies - at).abs() > 1e-9 * h {
            log::warn!(
                "the event at {at} s is not on a communication point; it applies at {applies} s"
            );
        }
    }
    Ok(())
}

fn unit_provenance(entry: &FmuEntry, info: &ModelInfo) -> UnitProvenance {
    let path = std::fs::canonicalize(&entry.path).unwrap_or(entry.path.clone());
    UnitProvenance {
        path: path.display().to_string(),
        model_name: info.model_name.clone(),
        guid: info.guid.clone(),
        interface: match entry.interface {
            InterfaceKind::Cs => "cs".into(),
            InterfaceKind::Me => "me".into(),
        },
        generation_tool: info.generation_tool.clone(),
    }
}

/// Loads, validates and runs one experiment with `hooks`, writing its files into
/// `opts.out_dir`: [`prepare`], then [`Prepared::run`].
///
/// Problems before the run (loading, validation) are errors; a run that stops early still
/// writes everything it has and reports the cause in [`RunEnd::error`].
pub fn run(
    cfg: &Config,
    loader: &mut dyn UnitLoader,
    opts: &RunOptions,
    hooks: &mut [&mut dyn RunHook],
) -> Result<Finished> {
    let extra: Vec<String> = hooks.iter().flat_map(|h| h.columns(cfg)).collect();
    prepare(cfg, loader, opts, &extra)?.run(hooks)
}

impl Prepared<'_> {
    /// The system as built (its columns, its units).
    pub fn system(&self) -> &System {
        &self.system
    }

    /// Runs it: the hooks attach, the results open (an earlier run's files cleared first),
    /// the system steps to the end, and results.csv, the hooks' files and run.json are
    /// written.
    pub fn run(mut self, hooks: &mut [&mut dyn RunHook]) -> Result<Finished> {
        let (cfg, opts) = (self.cfg, self.opts);
        let (t0, stop, h) = self.timing;
        let board = opts.board.clone().unwrap_or_default();
        let built = Built {
            cfg,
            units: &self.infos,
            opts,
            mode: &self.mode,
            start: t0,
            stop,
            step: h,
            provenance: &self.provenance,
            board: &board,
        };
        for hook in hooks.iter_mut() {
            hook.built(&built, &mut self.system)?;
        }
        let mut sink = self.open_sink()?;
        for hook in hooks.iter_mut() {
            hook.observe(&built, self.system.column_names(), &mut sink);
        }
        if opts.no_trace {
            sink.keep_no_rows();
        } else if !opts.keep_trace {
            // The figures plot each axis's error too: keep the rows of its extremes.
            let col = |name: &str| self.system.column_names().iter().position(|c| c == name);
            let errors = cfg
                .axes
                .iter()
                .filter_map(|a| Some((col(&a.output)? + 1, col(&a.reference)? + 1)))
                .collect();
            sink.keep_envelope(t0, self.plan.end(), FIGURE_SLICES, errors);
        }
        let watchdog = match (opts.call_timeout, &opts.out_dir) {
            (Some(limit), Some(_)) => {
                let names = (0..cfg.fmus.len())
                    .map(|u| self.system.instance(u).to_string())
                    .collect();
                let writers = hooks.iter().filter_map(|h| h.on_timeout(&built)).collect();
                Some(watchdog::Watchdog::start(
                    self.system.watch_calls(),
                    limit,
                    names,
                    writers,
                ))
            }
            (Some(_), None) => bail!("a call timeout needs an output directory for its results"),
            (None, _) => None,
        };
        // With a call timeout every row must be on disk before a call that may never return.
        sink.flush_each_row = opts.flush_each_row || opts.call_timeout.is_some();
        if opts.stop_on_signal {
            realtime::signals::install().context("installing the stop-signal handlers")?;
        }
        // simulate --realtime: one communication step per step of wall-clock time.
        let pacer = match opts.realtime {
            true => Some(
                realtime::Pacer::new(
                    realtime::ClockKind::Wall,
                    h,
                    realtime::OverrunPolicy::Count,
                    realtime::VirtualClock::default(),
                    Duration::ZERO,
                    self.plan.steps(),
                )
                .map_err(anyhow::Error::msg)?,
            ),
            false => None,
        };
        let progress = progress::Progress::new(opts.progress, self.plan.steps(), t0, h);
        let started = Instant::now();
        let stepping = Stepping {
            progress,
            pacer,
            stop_on_signal: opts.stop_on_signal,
            board: &board,
        };
        let result = stepping.run(&mut self.system, self.plan, &mut sink);
        // Release the units (FMU instances, hardware) at once: a hardware unit's safe state
        // must not wait for metrics and plots.
        drop(self.system);
        drop(watchdog);
        board.set_state(RunState::Finished);
        let mut end = RunEnd {
            mode: self.mode,
            stop_time: stop,
            step: h,
            wall_time_s: started.elapsed().as_secs_f64(),
            // Reported once, by the caller (its standard error, metrics.json).
            error: result.as_ref().err().map(|e| e.to_string()),
            note: result
                .ok()
                .and_then(|stats| stats.terminated)
                .map(|t| t.to_string()),
            provenance: self.provenance,
            rows: sink.rows(),
            end_time: sink.trace.time().last().copied(),
        };
        let dir = opts.out_dir.as_deref();
        let mut files: Vec<PathBuf> = opts.results_file().into_iter().collect();
        for hook in hooks.iter_mut() {
            files.extend(hook.finish(&mut end, dir)?);
        }
        if let Some(dir) = dir {
            files.push(write_run_json(dir, &end)?);
        }
        let units = column_units(self.cfg, &self.infos, sink.trace.names());
        Ok(Finished {
            end,
            trace: sink.trace,
            files,
            units,
        })
    }

    /// results.csv in the output directory (an earlier run's files cleared first: the
    /// experiment is valid), or rows in memory only.
    fn open_sink(&self) -> Result<ResultSink> {
        let columns = self.system.column_names();
        let Some(path) = self.opts.results_file() else {
            return Ok(ResultSink::in_memory(columns));
        };
        if let Some(dir) = &self.opts.out_dir {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating output directory {}", dir.display()))?;
            products::clear(dir, products::is_run_product)?;
        }
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating directory {}", parent.display()))?;
        }
        let selection = self
            .chosen
            .as_ref()
            .map(|c| setup::selection_of(c, columns));
        let mut sink = ResultSink::with_csv_columns(
            columns,
            &path,
            selection.as_deref(),
            self.system.text_column_names(),
        )?;
        sink.set_column_formats(&self.system.column_formats())?;
        if let Some(dt) = self.opts.output_interval {
            sink.set_output_interval(self.timing.0, dt);
        }
        Ok(sink)
    }
}

/// How the system is stepped: paced by the wall clock with a pacer, ended at the next row by
/// a stop signal when asked to.
struct Stepping<'a> {
    progress: progress::Progress,
    pacer: Option<realtime::Pacer>,
    stop_on_signal: bool,
    board: &'a Board,
}

impl Stepping<'_> {
    fn run(
        mut self,
        system: &mut System,
        plan: StepPlan,
        sink: &mut ResultSink,
    ) -> Result<RunStats, RunError> {
        self.board.set_state(RunState::Running);
        let mut periods = 0u64;
        let result = system.run(plan, sink, &mut |t| {
            self.progress.update(t);
            if let Some(p) = self.pacer.as_mut() {
                // The schedule starts after the first step, not before the units'
                // initialization (which no deadline covers). A late step is counted, never
                // skipped.
                if periods == 0 {
                    let _ = p.start();
                }
                let _ = p.wait();
                periods += 1;
                let (missed, latency_ns) = p.progress();
                self.board.period(periods, missed, latency_ns);
            }
            match realtime::signals::pending() {
                Some(sig) if self.stop_on_signal => {
                    ControlFlow::Break(format!("stopped by {}", realtime::signals::name(sig)))
                }
                _ => ControlFlow::Continue(()),
            }
        });
        if let Some(p) = self.pacer.as_mut() {
            p.finish();
        }
        self.progress.bar.finish_and_clear();
        result
    }
}

/// run.json: what made the run, and how it ended.
#[derive(serde::Serialize)]
struct RunRecord<'a> {
    #[serde(flatten)]
    provenance: &'a Provenance,
    rows: u64,
    end_time: Option<f64>,
    wall_time_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    note: Option<&'a str>,
}

fn write_run_json(dir: &Path, end: &RunEnd) -> Result<PathBuf> {
    let record = RunRecord {
        provenance: &end.provenance,
        rows: end.rows,
        end_time: end.end_time,
        wall_time_s: end.wall_time_s,
        error: end.error.as_deref(),
        note: end.note.as_deref(),
    };
    products::write_json(&dir.join(products::RUN_JSON), &record)
}
