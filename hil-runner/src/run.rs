//! One experiment from a [`Config`]: load the units, apply start values, scaling and
//! overrides, validate, run, and write `results.csv`, `metrics.json` and the figures.
//!
//! Units come from a [`UnitLoader`], so the pipeline is the same for FMUs, test units
//! and, later, hardware adapters.

use crate::config::{Config, FmuEntry};
use crate::figures;
use crate::fmi::CoSimUnit;
use crate::metrics::{MIN_SEGMENT_S, MetricsRecorder, RunMetrics};
use crate::products;
use crate::provenance::{Provenance, UnitProvenance};
use anyhow::{Context, Result, anyhow, bail};
use cosim::results::{ResultSink, Trace};
use cosim::system::{CallWatch, Order, StartValue, System, SystemSpec};
use std::cell::RefCell;
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Communication step when neither the config, the command line nor the FMU gives one \[s\].
pub const DEFAULT_STEP: f64 = 1e-3;

/// Creates the unit for one `[fmus.NAME]` entry.
pub trait UnitLoader {
    fn load(&mut self, instance: &str, entry: &FmuEntry) -> Result<Box<dyn CoSimUnit>>;
}

/// Command-line adjustments to a config.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub out_dir: Option<PathBuf>,
    pub plots: bool,
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub order: Option<Order>,
    /// `--set` values; they win over the config's.
    pub sets: Vec<(String, StartValue)>,
    /// Show a progress bar on a terminal for runs longer than a second.
    pub progress: bool,
    /// Write every CSV row through to the file at once (HIL: a killed process loses at
    /// most the last period).
    pub flush_each_row: bool,
    /// Keep every row in [`RunOutcome::trace`]; else only the extreme rows of 2000 time slices
    /// the figures need, so memory does not grow with the run.
    pub keep_trace: bool,
    /// Keep no row in memory at all: the run is scored by its metrics alone (a sweep's runs;
    /// no figures then).
    pub no_trace: bool,
    /// A call into a unit that does not return within this ends the run: the rows so far are
    /// on disk (each is written through), metrics.json covers them and names the unit, the
    /// call and the time, and the process exits with status 2 (the call cannot be cancelled).
    pub call_timeout: Option<Duration>,
    /// `--record`: the columns of results.csv, names or glob patterns; the metrics' and
    /// figures' columns are recorded too but stay out of the file.
    pub record: Option<Vec<String>>,
    /// Rows of results.csv only at multiples of this (a whole number of steps) and the last.
    pub output_interval: Option<f64>,
    /// Files the experiment's FMU paths point into (an extracted SSP package): kept until
    /// the run is over.
    pub resources: Option<Arc<tempfile::TempDir>>,
    /// What the command line added, for run.json and metrics.json's provenance.
    pub invocation: crate::provenance::Invocation,
    /// End the run at the next row on SIGINT/SIGTERM (with its results, metrics and the FMUs'
    /// temporary folders cleaned up). Off where a unit handles the signals itself (HIL).
    pub stop_on_signal: bool,
    /// Serve the live view (`--live`).
    pub live: Option<crate::live::LiveOptions>,
    /// Where a paced run's figures go (the progress line, the live view); HIL's adapter
    /// reports each period's deadlines on it too.
    pub board: Option<Arc<crate::live::board::Board>>,
    /// Pace the steps by the wall clock, one communication step per step of time
    /// (`simulate --realtime`).
    pub realtime: bool,
    /// Draw the progress line of a wall-clock run on standard error.
    pub progress_line: bool,
    /// The real-time loop's CPU (`hil --cpu`): the helper threads stay off it.
    pub loop_cpu: Option<usize>,
}

/// What a run produced. `metrics.error` is set when it stopped early.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub metrics: RunMetrics,
    /// Every row with [`RunOptions::keep_trace`], else the extreme rows the figures need.
    pub trace: Trace,
    /// Rows the run recorded.
    pub rows: u64,
    pub files: Vec<PathBuf>,
}

fn numeric(v: &StartValue) -> Option<f64> {
    match v {
        StartValue::Real(x) => Some(*x),
        StartValue::Integer(i) => Some(*i as f64),
        StartValue::Text(s) => s.trim().parse().ok(),
        StartValue::Boolean(_) => None,
    }
}

fn find_var<'a>(units: &'a [Box<dyn CoSimUnit>], full: &str) -> Option<&'a crate::fmi::VarInfo> {
    let (inst, var) = full.split_once('.')?;
    units
        .iter()
        .find(|u| u.instance_name() == inst)?
        .info()
        .variable(var)
}

/// Start values in order: config, then `sets` (`--set`), then scaled entries (whose base,
/// when not given, is the variable's start in its model description, found by `lookup`).
pub fn start_values(
    cfg: &Config,
    sets: &[(String, StartValue)],
    lookup: &dyn Fn(&str) -> Option<crate::fmi::VarInfo>,
) -> Result<Vec<(String, StartValue)>> {
    let mut starts = cfg.start_values()?;
    starts.extend(sets.iter().cloned());
    for (full, factor) in &cfg.scale {
        let given = starts
            .iter()
            .rev()
            .find(|(n, _)| n == full)
            .and_then(|(_, v)| numeric(v));
        let base = match given {
            Some(b) => b,
            None => {
                let var = lookup(full)
                    .ok_or_else(|| anyhow!("cannot scale '{full}': no such variable"))?;
                var.start
                    .as_deref()
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .ok_or_else(|| {
                        anyhow!("cannot scale '{full}': it has no numeric start value")
                    })?
            }
        };
        starts.push((full.clone(), StartValue::Real(base * factor)));
    }
    Ok(starts)
}

/// The mode label of metrics.json: the config's `mode`, else the label of the effective value
/// of its `mode_variable`, else "custom". A config label naming one mode while the variable
/// selects another is refused: the rows of a comparison would be mislabelled.
fn mode_label(
    cfg: &Config,
    starts: &[(String, StartValue)],
    units: &[Box<dyn CoSimUnit>],
) -> Result<String> {
    let variable = cfg.mode_variable.as_deref().unwrap_or_default();
    // A value given by an Enumeration item's name (`--set controller.mode=pd`) is its value.
    let item = |v: &StartValue| match v {
        StartValue::Text(s) => Some(find_var(units, variable)?.item(s.trim())? as f64),
        _ => None,
    };
    let given = starts
        .iter()
        .rev()
        .find(|(n, _)| n == variable)
        .and_then(|(_, v)| numeric(v).or_else(|| item(v)));
    let xml =
        || find_var(units, variable).and_then(|v| v.start.as_deref()?.trim().parse::<f64>().ok());
    let value = given.or_else(xml);
    let effective = value.and_then(|m| cfg.mode_label(m as i64));
    match (&cfg.mode, effective) {
        (Some(label), Some(actual))
            if cfg.modes.iter().any(|m| &m.label == label) && label != actual =>
        {
            bail!(
                "the experiment is labelled mode '{label}' but {variable} = {} selects '{actual}'",
                value.unwrap_or_default()
            )
        }
        (Some(label), _) => Ok(label.clone()),
        (None, Some(actual)) => Ok(actual.to_string()),
        (None, None) => Ok("custom".to_string()),
    }
}

/// The names `patterns` stand for: each name as it is, each glob pattern (`*`, `?`, `[…]`) as
/// every signal and `instance.variable` it matches, in declaration order. A pattern that
/// matches nothing is an error naming it; String variables are left out of a pattern's matches
/// (they go to text columns only when named).
fn expand_patterns(
    patterns: &[String],
    cfg: &Config,
    units: &[Box<dyn CoSimUnit>],
) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for p in patterns {
        if !p.contains(['*', '?', '[']) {
            out.push(p.clone());
            continue;
        }
        let pattern = glob::Pattern::new(p).map_err(|e| anyhow!("record pattern '{p}': {e}"))?;
        let signals = cfg.signals.iter().map(|s| s.name.clone());
        let variables = units.iter().flat_map(|u| {
            u.info()
                .variables
                .iter()
                .filter(|v| v.ty != crate::fmi::VarType::String)
                .map(|v| format!("{}.{}", u.instance_name(), v.name))
        });
        let before = out.len();
        out.extend(signals.chain(variables).filter(|n| pattern.matches(n)));
        if out.len() == before {
            bail!("record pattern '{p}' matches no signal or variable");
        }
    }
    Ok(out)
}

/// The recorded columns, and the names `--record` chose for results.csv, if it did.
fn record_list(
    cfg: &Config,
    opts: &RunOptions,
    units: &[Box<dyn CoSimUnit>],
) -> Result<(Vec<String>, Option<Vec<String>>)> {
    let chosen = match &opts.record {
        Some(r) => Some(expand_patterns(r, cfg, units)?),
        None => None,
    };
    let mut list: Vec<String> = match (&chosen, &cfg.record) {
        (Some(c), _) => c.clone(),
        (None, Some(r)) => expand_patterns(r, cfg, units)?,
        (None, None) => cfg
            .signals
            .iter()
            .map(|s| s.name.clone())
            .chain(cfg.connections.iter().map(|c| c.from.clone()))
            .collect(),
    };
    // The live view's plots are recorded too when it is on (they stay out of a --record file).
    let live: &[crate::config::LivePlotEntry] = match opts.live {
        Some(_) => &cfg.live,
        None => &[],
    };
    let needed = cfg
        .axes
        .iter()
        .flat_map(|a| [a.output.clone(), a.reference.clone()])
        .chain(cfg.motors.iter().map(|m| m.signal.clone()))
        .chain(live.iter().flat_map(|p| p.columns.iter().cloned()));
    for n in needed {
        if !list.contains(&n) {
            list.push(n);
        }
    }
    let mut seen = std::collections::HashSet::new();
    list.retain(|n| seen.insert(n.clone()));
    if cfg.record_optional && chosen.is_none() {
        list.retain(|n| {
            let keep = !n.contains('.') || find_var(units, n).is_some();
            if !keep {
                log::warn!("not recording '{n}': the FMU has no such variable");
            }
            keep
        });
    }
    Ok((list, chosen))
}

/// Positions of the chosen names among the system's numeric columns (String variables go to
/// the file's text columns whatever is chosen).
fn selection_of(chosen: &[String], columns: &[String]) -> Vec<usize> {
    let mut seen = std::collections::HashSet::new();
    chosen
        .iter()
        .filter(|n| seen.insert(n.as_str()))
        .filter_map(|n| columns.iter().position(|c| c == n))
        .collect()
}

/// Shows an indicatif bar once a run has taken more than a second, on a terminal only.
struct Progress {
    bar: indicatif::ProgressBar,
    started: Instant,
    enabled: bool,
    shown: bool,
    t0: f64,
    h: f64,
    rows: u64,
}

impl Progress {
    fn new(enabled: bool, steps: usize, t0: f64, h: f64) -> Progress {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(steps as u64),
            indicatif::ProgressDrawTarget::hidden(),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} steps, {elapsed} elapsed, ETA {eta}",
        ) {
            bar.set_style(style);
        }
        Progress {
            bar,
            started: Instant::now(),
            enabled: enabled && std::io::stderr().is_terminal(),
            shown: false,
            t0,
            h,
            rows: 0,
        }
    }

    /// Called every row; draws every thousandth (a clock read per step would cost more than
    /// the master's own work).
    fn update(&mut self, t: f64) {
        self.rows += 1;
        if !self.rows.is_multiple_of(1000) {
            return;
        }
        if self.enabled && !self.shown && self.started.elapsed() > Duration::from_secs(1) {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar
            .set_position(((t - self.t0) / self.h).round().max(0.0) as u64);
    }
}

/// Start time, stop time and communication step of a run: the command line, else the
/// experiment, else the first FMU's default experiment (else t0 = 0 and [`DEFAULT_STEP`]);
/// refused when they cannot make a run.
pub fn timing(
    cfg: &Config,
    opts: &RunOptions,
    infos: &[&crate::fmi::ModelInfo],
) -> Result<(f64, f64, f64)> {
    let default_exp = infos.iter().find_map(|i| i.default_experiment);
    let t0 = cfg
        .start_time
        .or(default_exp.as_ref().and_then(|d| d.start))
        .unwrap_or(0.0);
    let stop = opts
        .stop
        .or(cfg.stop_time)
        .or(default_exp.as_ref().and_then(|d| d.stop))
        .ok_or_else(|| anyhow!("no stop time: give stop_time in the config or --stop"))?;
    let h = opts
        .step
        .or(cfg.step)
        .or(default_exp.as_ref().and_then(|d| d.step))
        .unwrap_or(DEFAULT_STEP);
    let step_ok = h > 0.0 && h.is_finite();
    if !step_ok {
        bail!("the communication step must be positive and finite, got {h}");
    }
    let stop_ok = stop > t0 && stop.is_finite();
    if !stop_ok {
        bail!("the stop time {stop} s must be finite and after the start time {t0} s");
    }
    if h > stop - t0 {
        bail!(
            "the communication step {h} s is longer than the run from {t0} s to {stop} s: \
             give a shorter --step or a later --stop"
        );
    }
    Ok((t0, stop, h))
}

/// Loads, validates and runs one experiment and writes its files into `opts.out_dir`.
///
/// Problems before the run (loading, validation) are errors; a run that stops early
/// still writes everything it has and reports the cause in `metrics.error`.
pub fn run(cfg: &Config, loader: &mut dyn UnitLoader, opts: &RunOptions) -> Result<RunOutcome> {
    let mut units = Vec::new();
    for (name, entry) in &cfg.fmus {
        // The loader's error names the instance and what it was loading (an FMU, a card).
        units.push(loader.load(name, entry)?);
    }
    let starts = start_values(cfg, &opts.sets, &|full| find_var(&units, full).cloned())?;
    let mode = mode_label(cfg, &starts, &units)?;
    let (record, selection) = record_list(cfg, opts, &units)?;
    let infos: Vec<&crate::fmi::ModelInfo> = units.iter().map(|u| u.info()).collect();
    let (t0, stop, h) = timing(cfg, opts, &infos)?;
    if opts.call_timeout.is_some() && (selection.is_some() || opts.output_interval.is_some()) {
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
    let unit_infos: Vec<crate::fmi::ModelInfo> = units.iter().map(|u| u.info().clone()).collect();
    let starts_given = starts.clone();
    let events: std::sync::Arc<[cosim::system::TimedSet]> = cfg.events().into();
    let spec = SystemSpec {
        units,
        connections: cfg
            .connections
            .iter()
            .map(|c| (c.from.clone(), c.to.clone()))
            .collect(),
        sources: cfg.sources()?,
        start_values: starts,
        order,
        sequence: cfg.sequence.clone(),
        record,
        tolerance: cfg.tolerance,
        events: events.clone(),
    };
    let mut system = System::new(spec)?;
    for cycle in system.algebraic_loops() {
        log::warn!(
            "algebraic loop: {} (an output depends at the same instant on an input that \
             depends on it); the master does not iterate it: each step uses the values of the \
             loop it has at that point (Gauss-Seidel: this step's where already computed)",
            cycle.join(", ")
        );
    }
    let plan = system.plan(t0, stop, h);
    // An event applies before the step from the first communication point at or after it: one
    // that would fall on the run's last point (or after it) never would, so it is refused.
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
    let provenance = Provenance {
        tool: crate::provenance::tool(),
        invocation: opts.invocation.clone(),
        units: cfg
            .fmus
            .iter()
            .zip(&unit_infos)
            .map(|((name, entry), info)| {
                let path = std::fs::canonicalize(&entry.path).unwrap_or(entry.path.clone());
                let unit = UnitProvenance {
                    path: path.display().to_string(),
                    model_name: info.model_name.clone(),
                    guid: info.guid.clone(),
                    interface: match entry.interface {
                        crate::config::InterfaceKind::Cs => "cs".into(),
                        crate::config::InterfaceKind::Me => "me".into(),
                    },
                    generation_tool: info.generation_tool.clone(),
                };
                (name.clone(), unit)
            })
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

    // The live view: its page from the system as built, its changes through the master's
    // steering (each in the change column, which must exist before the file does).
    let board = opts.board.clone().unwrap_or_default();
    // The axis errors' row indices (time at 0), for the board.
    let axis_columns: Vec<(usize, usize)> = cfg
        .axes
        .iter()
        .filter_map(|a| {
            let col = |n: &str| system.column_names().iter().position(|c| c == n);
            Some((col(&a.output)? + 1, col(&a.reference)? + 1))
        })
        .collect();
    let live_link = match &opts.live {
        Some(lo) => {
            if opts.output_interval.is_some() {
                bail!(
                    "--live logs each change in the row after it, which --output-interval may \
                     leave out of results.csv: use one or the other"
                );
            }
            let spec = crate::live::spec::build(
                cfg,
                &unit_infos,
                system.column_names(),
                lo.about.clone(),
                h,
                stop,
            )?;
            let (loop_end, server_end) =
                crate::live::link::channel(spec.row_indices(), axis_columns.clone(), board.clone());
            system.set_steering(Box::new(loop_end.steering));
            system.add_change_column(crate::live::CHANGE_COLUMN);
            // Bound before the output directory is touched: an address that cannot be
            // served leaves an earlier run's files as they were.
            let listener = crate::live::server::bind(&lo.addr)?;
            let server = crate::live::server::start(
                listener,
                lo.access.clone(),
                spec,
                server_end,
                board.clone(),
                opts.loop_cpu,
            )?;
            Some((loop_end.tap, server))
        }
        None => None,
    };
    let mut sink = match &opts.out_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating output directory {}", dir.display()))?;
            // The experiment is valid: files of an earlier run go before any is written.
            products::clear(dir, products::is_run_product)?;
            let path = dir.join(products::RESULTS_CSV);
            let selection = selection
                .as_ref()
                .map(|c| selection_of(c, system.column_names()));
            let mut sink = ResultSink::with_csv_columns(
                system.column_names(),
                &path,
                selection.as_deref(),
                system.text_column_names(),
            )?;
            if let Some(dt) = opts.output_interval {
                sink.set_output_interval(t0, dt);
            }
            sink
        }
        None => ResultSink::in_memory(system.column_names()),
    };
    let mut live_server = None;
    match live_link {
        Some((tap, server)) => {
            let mut tap = tap;
            sink.observe(move |row| tap.row(row));
            // The token is the run's secret: it goes to the operator's terminal only.
            eprintln!("live view: {}", server.url());
            live_server = Some(server);
        }
        None if opts.progress_line || opts.board.is_some() => {
            let b = board.clone();
            let axes = axis_columns.clone();
            let mut errors = Vec::new();
            sink.observe(move |row| {
                errors.clear();
                errors.extend(axes.iter().map(|&(y, r)| row[y] - row[r]));
                b.row(row[0], &errors);
            });
        }
        None => {}
    }
    if opts.no_trace {
        sink.keep_no_rows();
    } else if !opts.keep_trace {
        // The figures plot each axis's error too: keep the rows of its extremes.
        let col = |name: &str| system.column_names().iter().position(|c| c == name);
        let errors = cfg
            .axes
            .iter()
            .filter_map(|a| Some((col(&a.output)? + 1, col(&a.reference)? + 1)))
            .collect();
        sink.keep_envelope(t0, plan.end(), FIGURE_SLICES, errors);
    }
    let recorder = Rc::new(RefCell::new(metrics_recorder(cfg, system.column_names())));
    let feed = Rc::clone(&recorder);
    sink.observe(move |row| feed.borrow_mut().add(row));
    let watchdog = match (opts.call_timeout, &opts.out_dir) {
        (Some(limit), Some(dir)) => {
            let names = (0..cfg.fmus.len())
                .map(|u| system.instance(u).to_string())
                .collect();
            Some(Watchdog::start(
                system.watch_calls(),
                limit,
                names,
                TimeoutReport {
                    dir: dir.clone(),
                    cfg: cfg.clone(),
                    mode: mode.clone(),
                    stop,
                    h,
                    started: Instant::now(),
                    provenance: provenance.clone(),
                },
            ))
        }
        (Some(_), None) => bail!("a call timeout needs an output directory for its results"),
        (None, _) => None,
    };
    let mut progress = Progress::new(opts.progress, plan.steps(), t0, h);
    let started = Instant::now();
    // With a call timeout every row must be on disk before a call that may never return.
    sink.flush_each_row = opts.flush_each_row || opts.call_timeout.is_some();
    if opts.stop_on_signal {
        realtime::signals::install().context("installing the stop-signal handlers")?;
    }
    // simulate --realtime: one communication step per step of wall-clock time.
    let mut pacer = if opts.realtime {
        let p = realtime::Pacer::new(
            realtime::ClockKind::Wall,
            h,
            realtime::OverrunPolicy::Count,
            realtime::VirtualClock::default(),
            Duration::ZERO,
            plan.steps(),
        )
        .map_err(anyhow::Error::msg)?;
        Some(p)
    } else {
        None
    };
    let line = opts.progress_line.then(|| {
        // The axes the board's errors are of (those whose columns the run has), in order.
        let has = |n: &str| system.column_names().iter().any(|c| c == n);
        let axes = cfg
            .axes
            .iter()
            .filter(|a| has(&a.output) && has(&a.reference))
            .map(|a| {
                let scale = crate::live::spec::display_of(a.output.split_once('.').and_then(
                    |(inst, var)| {
                        let k = cfg.fmus.keys().position(|i| i == inst)?;
                        unit_infos.get(k)?.variable(var)
                    },
                ));
                (a.name.clone(), scale)
            })
            .collect();
        crate::live::terminal::ProgressLine::start(board.clone(), stop, axes, opts.loop_cpu)
    });
    board.set_state(crate::live::board::RunState::Running);
    let mut periods = 0u64;
    let result = system.run(plan, &mut sink, &mut |t| {
        progress.update(t);
        if let Some(p) = pacer.as_mut() {
            // The schedule starts after the first step, not before the units' initialization
            // (which no deadline covers). A late step is counted, never skipped.
            if periods == 0 {
                let _ = p.start();
            }
            let _ = p.wait();
            periods += 1;
            let (missed, latency_ns) = p.progress();
            board.period(periods, missed, latency_ns);
        }
        match realtime::signals::pending() {
            Some(sig) if opts.stop_on_signal => {
                ControlFlow::Break(format!("stopped by {}", realtime::signals::name(sig)))
            }
            _ => ControlFlow::Continue(()),
        }
    });
    // Release the units (FMU instances, hardware) at once: a hardware unit's safe state
    // must not wait for metrics and plots.
    drop(system);
    drop(watchdog);
    board.set_state(crate::live::board::RunState::Finished);
    if let Some(l) = line {
        l.finish();
    }
    if let Some(p) = pacer.as_mut() {
        p.finish();
    }
    if let Some(server) = live_server {
        let note = match &result {
            Ok(_) => "the run is complete".to_string(),
            Err(e) => e.to_string(),
        };
        server.finish(&note);
    }
    let wall = started.elapsed().as_secs_f64();
    progress.bar.finish_and_clear();
    // Reported once, by the caller (its standard error, metrics.json).
    let error = result.as_ref().err().map(|e| e.to_string());

    let (axes, motors) = recorder.borrow().finish();
    let rows = sink.rows();
    let trace = sink.trace;
    let mut metrics = RunMetrics {
        scenario: cfg.scenario.clone(),
        mode: mode.clone(),
        stop_time: stop,
        step: h,
        wall_time_s: wall,
        axes,
        motors,
        error,
        note: None,
        provenance: Some(provenance.clone()),
    };
    metrics.note = result
        .ok()
        .and_then(|stats| stats.terminated)
        .map(|t| t.to_string());
    // A figure is a number or the run is not scored: it ends as failed, saying which.
    if metrics.error.is_none()
        && let Some(what) = metrics.non_finite_figure()
    {
        metrics.error = Some(format!(
            "the recorded values are finite but too large to score: {what}"
        ));
    }
    let mut files = Vec::new();
    if let Some(dir) = &opts.out_dir {
        files.push(dir.join(products::RESULTS_CSV));
        files.push(write_json(&dir.join(products::METRICS_JSON), &metrics)?);
        let record = RunRecord {
            provenance: &provenance,
            rows,
            end_time: trace.time().last().copied(),
            wall_time_s: wall,
            error: metrics.error.as_deref(),
            note: metrics.note.as_deref(),
        };
        files.push(write_json(&dir.join(products::RUN_JSON), &record)?);
        if opts.plots && !trace.is_empty() {
            let title = format!("{} ({})", cfg.scenario, mode);
            files.extend(figures::run_figures(
                dir,
                &title,
                &cfg.axes,
                &cfg.motors,
                &trace,
            )?);
            // An experiment of the user's own: every recorded variable, by unit.
            if !cfg.is_built_in() {
                files.extend(figures::recorded_figure(dir, &title, &trace)?);
            }
        }
    }
    Ok(RunOutcome {
        metrics,
        trace,
        rows,
        files,
    })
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

/// The thread that ends the process when a call into a unit does not return in time.
struct Watchdog {
    done: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// What the watchdog writes before it ends the process.
struct TimeoutReport {
    dir: PathBuf,
    cfg: Config,
    mode: String,
    stop: f64,
    h: f64,
    started: Instant,
    provenance: Provenance,
}

impl Watchdog {
    fn start(
        watch: Arc<CallWatch>,
        limit: Duration,
        names: Vec<String>,
        report: TimeoutReport,
    ) -> Watchdog {
        let done = Arc::new(AtomicBool::new(false));
        let stop = done.clone();
        let thread = std::thread::Builder::new()
            .name("call-timeout".into())
            .spawn(move || {
                while !stop.load(Ordering::Acquire) {
                    if let Some((u, call, t)) = watch.overdue(limit) {
                        let name = names.get(u).map_or("?", String::as_str);
                        let why = format!(
                            "instance '{name}': {call} at t = {t} s did not return within {} s \
                             (--call-timeout)",
                            limit.as_secs_f64()
                        );
                        report.write_and_exit(&why);
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
            })
            .ok();
        Watchdog { done, thread }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl TimeoutReport {
    /// The rows on disk give the figures (the hung thread keeps its own); then the FMUs'
    /// temporary folders go, and the process ends: a call cannot be cancelled.
    fn write_and_exit(&self, why: &str) -> ! {
        eprintln!("error: the run stopped early: {why}");
        let csv = self.dir.join(products::RESULTS_CSV);
        match crate::bench::read_csv(&csv) {
            Ok(trace) => {
                let mut recorder = metrics_recorder(&self.cfg, &trace.names()[1..]);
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
                    scenario: self.cfg.scenario.clone(),
                    mode: self.mode.clone(),
                    stop_time: self.stop,
                    step: self.h,
                    wall_time_s: self.started.elapsed().as_secs_f64(),
                    axes,
                    motors,
                    error: Some(why.to_string()),
                    note: None,
                    provenance: Some(self.provenance.clone()),
                };
                if let Err(e) = write_json(&self.dir.join(products::METRICS_JSON), &metrics) {
                    eprintln!("error: {e:#}");
                }
            }
            Err(e) => eprintln!("error: reading the results back: {e:#}"),
        }
        for dir in crate::fmi::extractions() {
            let _ = std::fs::remove_dir_all(dir);
        }
        std::process::exit(2)
    }
}

/// Time slices of the figures' trace: finer than any figure's pixels.
const FIGURE_SLICES: usize = 2000;

/// The config's axes and motors, as columns of the recorded rows (time is column 0).
fn metrics_recorder(cfg: &Config, columns: &[String]) -> MetricsRecorder {
    let col = |name: &str| columns.iter().position(|c| c == name).map(|i| i + 1);
    let mut m = MetricsRecorder::default();
    for a in &cfg.axes {
        if let (Some(y), Some(r)) = (col(&a.output), col(&a.reference)) {
            m.axis(&a.name, y, r, a.min_segment_s.unwrap_or(MIN_SEGMENT_S));
        }
    }
    for mo in &cfg.motors {
        if let Some(u) = col(&mo.signal) {
            m.motor(&mo.name, u);
        }
    }
    m
}

/// Writes a JSON document (pretty, trailing newline) and returns its path.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<PathBuf> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ce150;
    use crate::config::InterfaceKind;
    use cosim::testing::{fake_controller, fake_plant};

    /// Builds the fake CE 150 units; remembers the mode each controller was started with.
    struct FakeLoader {
        fail_plant_at: Option<f64>,
    }

    impl UnitLoader for FakeLoader {
        fn load(&mut self, instance: &str, entry: &FmuEntry) -> Result<Box<dyn CoSimUnit>> {
            assert_eq!(entry.interface, InterfaceKind::Cs);
            match entry.path.to_str() {
                Some("plant.fmu") => {
                    let mut p = fake_plant(instance);
                    if let Some(tf) = self.fail_plant_at {
                        p.step = Box::new(move |v, t, h| {
                            if t >= tf {
                                return Err("end stop model failed".into());
                            }
                            v[0] += h * v[2];
                            v[1] += h * v[3];
                            Ok(())
                        });
                    }
                    Ok(Box::new(p))
                }
                Some("controller.fmu") => Ok(Box::new(fake_controller(instance))),
                other => anyhow::bail!("no such test FMU {other:?}"),
            }
        }
    }

    fn config() -> Config {
        let mut c = ce150::paper_config(
            Path::new("plant.fmu"),
            Path::new("controller.fmu"),
            InterfaceKind::Cs,
        );
        c.stop_time = Some(4.0);
        c.step = Some(1e-3);
        // Steps at 0 and 2 s only.
        for s in &mut c.signals {
            if s.name.ends_with("_ref") {
                s.times = vec![0.0, 2.0];
                s.unit = None; // the values below are in rad
                s.values = if s.name == "psi_ref" {
                    vec![-0.5, 0.0]
                } else {
                    vec![0.4, -0.2]
                };
            }
        }
        c
    }

    #[test]
    fn built_in_pipeline_writes_csv_metrics_and_figures() {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            out_dir: Some(dir.path().to_path_buf()),
            plots: true,
            ..Default::default()
        };
        let out = run(
            &config(),
            &mut FakeLoader {
                fail_plant_at: None,
            },
            &opts,
        )
        .unwrap();
        let m = &out.metrics;
        assert_eq!(
            (m.scenario.as_str(), m.mode.as_str()),
            ("paper", "dob"),
            "mode from the controller's start value 1"
        );
        assert!(m.error.is_none());
        assert_eq!((m.stop_time, m.step), (4.0, 1e-3));

        // Closed loop ẏ = k (r − y), k = 2 (continuous limit of the 1 ms sample-and-hold
        // loop): per segment of length T starting from error e0, IAE = |e0|/k (1 − e^{−kT}).
        let (k, seg) = (2.0f64, 2.0f64);
        let e0 = -std::f64::consts::FRAC_PI_4 + 0.5;
        let e1 = -0.5 + e0 * (-k * seg).exp(); // error right after the step to 0 at 2 s
        let want_iae = (e0.abs() + e1.abs()) / k * (1.0 - (-k * seg).exp());
        let psi = &m.axes["psi"];
        assert!(
            (psi.iae - want_iae).abs() < 3e-3 * want_iae,
            "iae {} vs {want_iae}",
            psi.iae
        );
        assert_eq!(psi.segments.len(), 2);
        assert!(
            psi.overshoot_pct.unwrap() < 1e-9,
            "first-order loop does not overshoot"
        );
        // 2 % settling of the second step (size 0.5): |e1| e^{−kt} = 0.01.
        let want_ts = (e1.abs() / 0.01).ln() / k;
        assert!(
            (psi.segments[1].settling_time_s - want_ts).abs() < 3e-3,
            "{} vs {want_ts}",
            psi.segments[1].settling_time_s
        );
        let u1 = &m.motors["u1"];
        assert!(u1.effort > 0.0 && u1.strain > 0.0);

        // Files: FMPy-style CSV, the fixed metrics.json schema, PNG + SVG figures.
        let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
        let header = csv.lines().next().unwrap();
        assert!(
            header.starts_with(
                "\"time\",\"psi_ref\",\"phi_ref\",\"d_psi\",\"d_phi\",\"plant.psi\",\"plant.phi\""
            ),
            "{header}"
        );
        assert!(
            !header.contains("plant.omega1"),
            "columns the FMU lacks are dropped"
        );
        assert_eq!(csv.lines().count(), 1 + 4001);
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("metrics.json")).unwrap(),
        )
        .unwrap();
        for k in ["scenario", "mode", "stop_time", "step", "wall_time_s"] {
            assert!(json.get(k).is_some(), "metrics.json lacks {k}");
        }
        for axis in ["psi", "phi"] {
            for k in [
                "iae",
                "ise",
                "max_abs_error",
                "overshoot_pct",
                "settling_time_s",
                "steady_state_error_pct",
            ] {
                assert!(json["axes"][axis][k].is_number(), "axes.{axis}.{k}");
            }
        }
        for motor in ["u1", "u2"] {
            assert!(
                json["motors"][motor]["effort"].is_number()
                    && json["motors"][motor]["strain"].is_number()
            );
        }
        for stem in ["elevation", "azimuth", "control", "error"] {
            for ext in ["png", "svg"] {
                assert!(
                    dir.path().join(format!("{stem}.{ext}")).is_file(),
                    "{stem}.{ext}"
                );
            }
        }
    }

    #[test]
    fn sets_scales_and_mode_labels() {
        let mut cfg = config();
        // The mode parameter alone (no label in the config): the label comes from its value.
        cfg.start
            .insert("controller.mode".into(), toml::Value::Integer(2));
        assert_eq!(cfg.mode, None);
        cfg.scale.insert("plant.tau_g".into(), 1.3);
        cfg.scale.insert("controller.k".into(), 2.0);
        // The file's k is overridden by --set, then scaled.
        cfg.start
            .insert("controller.k".into(), toml::Value::Float(1.0));
        let opts = RunOptions {
            sets: vec![("controller.k".into(), StartValue::Real(4.0))],
            stop: Some(1.0),
            ..Default::default()
        };
        let mut loader = FakeLoader {
            fail_plant_at: None,
        };
        let units: Vec<Box<dyn CoSimUnit>> = cfg
            .fmus
            .iter()
            .map(|(n, e)| loader.load(n, e).unwrap())
            .collect();
        let starts =
            start_values(&cfg, &opts.sets, &|full| find_var(&units, full).cloned()).unwrap();
        let last = |n: &str| {
            starts
                .iter()
                .rev()
                .find(|(k, _)| k == n)
                .map(|(_, v)| v.clone())
        };
        // tau_g from the model description start 0.071; k from --set 4 (which wins over the file), doubled.
        assert_eq!(last("plant.tau_g"), Some(StartValue::Real(0.071 * 1.3)));
        assert_eq!(last("controller.k"), Some(StartValue::Real(8.0)));
        assert_eq!(last("controller.mode"), Some(StartValue::Integer(2)));
        let out = run(&cfg, &mut loader, &opts).unwrap();
        assert_eq!(out.metrics.mode, "pd");
        assert_eq!(out.metrics.stop_time, 1.0);
        cfg.scale.insert("plant.nothing".into(), 2.0);
        let err = run(&cfg, &mut loader, &opts).unwrap_err().to_string();
        assert!(err.contains("cannot scale 'plant.nothing'"), "{err}");
    }

    #[test]
    fn a_mode_label_contradicting_the_mode_parameter_is_refused() {
        let mut cfg = config();
        cfg.select_mode(&cfg.modes[0].clone()).unwrap();
        let mut loader = FakeLoader {
            fail_plant_at: None,
        };
        let opts = |mode: i64| RunOptions {
            sets: vec![("controller.mode".into(), StartValue::Integer(mode))],
            stop: Some(0.01),
            ..Default::default()
        };
        let err = run(&cfg, &mut loader, &opts(2)).unwrap_err().to_string();
        assert!(
            err.contains("labelled mode 'dob' but controller.mode = 2 selects 'pd'"),
            "{err}"
        );
        // A label of its own is the user's; an agreeing one is fine.
        assert_eq!(
            run(&cfg, &mut loader, &opts(1)).unwrap().metrics.mode,
            "dob"
        );
        cfg.mode = Some("tuned".into());
        assert_eq!(
            run(&cfg, &mut loader, &opts(2)).unwrap().metrics.mode,
            "tuned"
        );
        cfg.mode = None;
        assert_eq!(
            run(&cfg, &mut loader, &opts(3)).unwrap().metrics.mode,
            "pid"
        );
    }

    #[test]
    fn a_failing_run_still_writes_partial_results_and_names_the_cause() {
        let dir = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            out_dir: Some(dir.path().to_path_buf()),
            plots: false,
            ..Default::default()
        };
        let out = run(
            &config(),
            &mut FakeLoader {
                fail_plant_at: Some(1.5),
            },
            &opts,
        )
        .unwrap();
        let err = out.metrics.error.as_deref().expect("stopped early");
        assert!(
            err.contains("instance 'plant'")
                && err.contains("fmi2DoStep")
                && err.contains("t = 1.5"),
            "{err}"
        );
        let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 1501, "rows up to t = 1.5 s");
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("metrics.json")).unwrap(),
        )
        .unwrap();
        assert!(json["error"].as_str().unwrap().contains("fmi2DoStep"));
    }

    #[test]
    fn times_that_cannot_make_a_run_are_refused_by_name() {
        let mut loader = FakeLoader {
            fail_plant_at: None,
        };
        let dir = tempfile::tempdir().unwrap();
        for (stop, step, want) in [
            (
                1e-300,
                1e-3,
                "the communication step 0.001 s is longer than the run",
            ),
            (
                1.0,
                2.0,
                "the communication step 2 s is longer than the run from 0 s to 1 s",
            ),
            (f64::NAN, 1e-3, "must be finite"),
            (-1.0, 1e-3, "must be finite and after the start time 0 s"),
            (1.0, 0.0, "the communication step must be positive"),
        ] {
            let opts = RunOptions {
                out_dir: Some(dir.path().join("out")),
                stop: Some(stop),
                step: Some(step),
                ..Default::default()
            };
            let e = run(&config(), &mut loader, &opts).unwrap_err().to_string();
            assert!(e.contains(want), "stop {stop}, step {step}: {e}");
            assert!(!dir.path().join("out").exists(), "nothing written");
        }
    }

    #[test]
    fn invalid_configs_fail_before_running() {
        let mut cfg = config();
        cfg.connections.push(crate::config::ConnectionEntry {
            from: "plant.psi".into(),
            to: "plant.u1".into(),
        });
        let err = run(
            &cfg,
            &mut FakeLoader {
                fail_plant_at: None,
            },
            &RunOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("input 'plant.u1' has 2 drivers: controller.u1, plant.psi"),
            "{err}"
        );
        let mut cfg = config();
        cfg.fmus.get_mut("plant").unwrap().path = "missing.fmu".into();
        let err = format!(
            "{:#}",
            run(
                &cfg,
                &mut FakeLoader {
                    fail_plant_at: None
                },
                &RunOptions::default()
            )
            .unwrap_err()
        );
        assert!(
            err.contains("no such test FMU Some(\"missing.fmu\")"),
            "{err}"
        );
    }
}
