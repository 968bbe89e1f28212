#![warn(missing_docs)]

//! `hil-runner sweep SPEC.toml`: the experiment run many times with varied parameters, on every
//! core, each run scored as metrics.json scores it; and `sweep merge` for shards run elsewhere
//! (a Slurm job array, a Kubernetes Indexed Job).
//!
//! The plan is fixed by the spec alone: draw d (grid point g, sample s: d = g·samples + s)
//! gives the same values to every mode (a paired comparison), and run index
//! i = d·modes + m (`plan`, computed per index). A shard `k/N` runs the indices with
//! i mod N = k; its `runs.csv` rows are those a single process writes for them, so merging
//! shards sorts rows back by index and gives the same bytes. Each shard's `sweep.json`
//! carries the fingerprint of what decided its runs (`fingerprint`); merge combines only
//! shards whose fingerprints agree.
//!
//! A spec parsed from text and planned (no FMU needed: the base values and ranges a sweep reads
//! from the experiment and its model descriptions are given by hand here):
//!
//! ```
//! use experiment::config::ModeEntry;
//! use sweep::plan::Plan;
//! use sweep::sample::Param;
//! use sweep::spec::Spec;
//!
//! let spec = Spec::from_toml(
//!     r#"
//!     samples = 2
//!     seed = 7
//!     [[vary]]
//!     name = "plant.a_psi"
//!     dist = "uniform"
//!     spread = 0.3
//!     [[vary]]
//!     name = "plant.T2"
//!     dist = "grid"
//!     values = [0.2, 0.25, 0.3]
//!     "#,
//!     "sweep.toml".as_ref(),
//! )
//! .unwrap();
//! assert_eq!((spec.grid_len(), spec.draws), (3, 6));
//!
//! let params: Vec<Param> = spec
//!     .varied
//!     .iter()
//!     .map(|v| Param { varied: v.clone(), base: 2.0, min: Some(0.0), max: None })
//!     .collect();
//! params.iter().try_for_each(Param::check).unwrap();
//! let modes = ["dob", "pd"].map(|l| ModeEntry { label: l.into(), value: 0 });
//! let plan = Plan::new(&spec, &params, &modes, None).unwrap();
//! assert_eq!(plan.total(), 12); // 3 grid points × 2 samples × 2 modes
//!
//! // Run i = draw·modes + mode: both modes of a draw get the same values (a paired comparison).
//! let (dob, pd) = (plan.run(6), plan.run(7));
//! assert_eq!((dob.draw, dob.mode.label.as_str(), pd.mode.label.as_str()), (3, "dob", "pd"));
//! assert_eq!(dob.values, pd.values);
//! // Draw 3 is grid point 1 (T2 = 0.25); a_psi is within 2 ± 30 %.
//! assert_eq!(dob.values[1], 0.25);
//! assert!((1.4..=2.6).contains(&dob.values[0]));
//!
//! // Shard 1/4 runs indices 1, 5, 9, drawing exactly what the whole sweep draws for them.
//! let shard = sweep::parse_shard("1/4").unwrap();
//! assert_eq!(shard, (1, 4));
//! assert!(sweep::parse_shard("4/4").is_err());
//! let part = Plan::new(&spec, &params, &modes, Some(shard)).unwrap();
//! let indices: Vec<u64> = (0..part.runs()).map(|k| part.get(k).unwrap().index).collect();
//! assert_eq!(indices, [1, 5, 9]);
//! assert_eq!(part.get(1).unwrap().values, plan.run(5).values);
//! ```

pub mod figures;
pub mod fingerprint;
pub mod plan;
pub mod sample;
pub mod spec;
pub mod table;

use anyhow::{Context, Result, anyhow, bail};
use cosim::system::StartValue;
use experiment::config::{Config, ModeEntry};
use experiment::fmi::{CoSimUnit, Fmu, VarInfo};
use experiment::loader::{PathOrigin, instantiate, load_fmu};
use experiment::{RunOptions, Source, UnitLoader};
pub use plan::{Plan, Planned};
use sample::Param;
use spec::Spec;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use table::{Row, Status};

/// A sweep, as `hil-runner sweep SPEC` takes it.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// The sweep spec (TOML): parameters to vary, modes, samples, seed, base experiment.
    pub spec: PathBuf,
    /// Worker threads [default: every core].
    pub jobs: Option<usize>,
    /// Run only the slice `K/N` of the plan (the runs whose index is K modulo N).
    pub shard: Option<String>,
    /// Keep every run's results.csv and metrics.json in OUT/traces/run-INDEX.
    pub keep_traces: bool,
    /// Run the K runs with the largest steady-state errors again, with their results.csv,
    /// metrics.json and figures in OUT/worst/run-INDEX.
    pub keep_worst: usize,
    /// The base experiment, as for simulate (a spec's config or ssp fills `config` or `ssp`).
    pub exp: Source,
    /// Draw the sweep's figures and the worst runs'.
    pub plots: bool,
}

pub use table::merge;

/// `K/N` → (K, N).
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let bad = || format!("--shard {s}: expected K/N with 0 <= K < N, e.g. 0/4");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Loads each FMU of an experiment once; every worker instantiates from these.
#[derive(Clone)]
struct SharedFmus {
    fmus: BTreeMap<PathBuf, Arc<Fmu>>,
    tolerance: Option<f64>,
}

impl SharedFmus {
    /// The FMUs that allow one instance per loaded copy (`canBeInstantiatedOnlyOncePerProcess`).
    fn exclusive(&self) -> Vec<&Path> {
        self.fmus
            .iter()
            .filter(|(_, f)| f.info().once_per_process)
            .map(|(p, _)| p.as_path())
            .collect()
    }

    /// The set for one more worker: the exclusive FMUs loaded again (each archive unpacks to
    /// a copy of its own, whose library holds that worker's instance), the others shared.
    fn for_another_worker(&self, origin: &PathOrigin) -> Result<SharedFmus> {
        let mut set = self.clone();
        for path in self.exclusive() {
            let fmu = load_fmu("sweep worker", path, origin)?;
            set.fmus.insert(path.to_path_buf(), Arc::new(fmu));
        }
        Ok(set)
    }
}

impl UnitLoader for &SharedFmus {
    fn load(
        &mut self,
        instance: &str,
        entry: &experiment::config::FmuEntry,
    ) -> Result<Box<dyn CoSimUnit>> {
        let fmu = self
            .fmus
            .get(&entry.path)
            .ok_or_else(|| anyhow!("instance '{instance}': {} not loaded", entry.path.display()))?;
        instantiate(fmu, instance, entry, self.tolerance)
    }
}

/// The variable `instance.variable` of the loaded FMUs.
fn variable<'a>(cfg: &Config, fmus: &'a SharedFmus, full: &str) -> Option<&'a VarInfo> {
    let (inst, var) = full.split_once('.')?;
    let entry = cfg.fmus.get(inst)?;
    fmus.fmus.get(&entry.path)?.info().variable(var)
}

/// The varied parameters with their base values and ranges; every problem names the item.
fn params(
    spec: &Spec,
    cfg: &Config,
    fmus: &SharedFmus,
    sets: &[(String, StartValue)],
) -> Result<Vec<Param>> {
    let lookup = |n: &str| variable(cfg, fmus, n).cloned();
    let starts = experiment::run::start_values(cfg, sets, &lookup)?;
    let mut out = Vec::new();
    for v in &spec.varied {
        let var = variable(cfg, fmus, &v.name).ok_or_else(|| {
            anyhow!(
                "sweep spec {}: '{}' is no variable of the experiment",
                spec.path.display(),
                v.name
            )
        })?;
        if var.ty != experiment::fmi::VarType::Real
            || var.causality != experiment::fmi::Causality::Parameter
        {
            bail!(
                "sweep spec {}: '{}' is a {:?} {:?}; only Real parameters are varied",
                spec.path.display(),
                v.name,
                var.ty,
                var.causality
            );
        }
        let given = starts
            .iter()
            .rev()
            .find(|(n, _)| *n == v.name)
            .map(|(_, s)| s.clone());
        let base = match given {
            Some(s) => cosim::system::convert(var, &v.name, &s)
                .map_err(|e| anyhow!("sweep spec {}: {e}", spec.path.display()))?
                .as_f64(),
            None => var
                .start
                .as_deref()
                .and_then(|s| s.trim().parse::<f64>().ok())
                .ok_or_else(|| anyhow!("'{}' has no numeric start value to vary", v.name))?,
        };
        let p = Param {
            varied: v.clone(),
            base,
            min: var.min,
            max: var.max,
        };
        p.check()
            .map_err(|e| anyhow!("sweep spec {}: {e}", spec.path.display()))?;
        out.push(p);
    }
    Ok(out)
}

/// The modes the spec asks for, from the experiment's `[[modes]]` (one unlabelled mode when
/// the experiment declares none).
fn modes(spec: &Spec, cfg: &Config) -> Result<Vec<ModeEntry>> {
    match &spec.modes {
        None if cfg.modes.is_empty() => Ok(vec![ModeEntry {
            label: cfg.mode.clone().unwrap_or_else(|| "custom".into()),
            value: i64::MIN,
        }]),
        None => Ok(cfg.modes.clone()),
        Some(names) => names
            .iter()
            .map(|n| {
                cfg.modes
                    .iter()
                    .find(|m| &m.label == n)
                    .cloned()
                    .ok_or_else(|| {
                        let known: Vec<&str> = cfg.modes.iter().map(|m| m.label.as_str()).collect();
                        anyhow!(
                            "sweep spec {}: mode '{n}' is not one of the experiment's ({})",
                            spec.path.display(),
                            if known.is_empty() {
                                "it declares none".to_string()
                            } else {
                                known.join(", ")
                            }
                        )
                    })
            })
            .collect(),
    }
}

/// One run: the base experiment in `mode` with the drawn values set.
/// Where a run's files go.
#[derive(Clone, Copy)]
enum Files<'a> {
    /// Nowhere: the run is scored by its metrics alone.
    None,
    /// `run-INDEX` under this folder (`--keep-traces`): results.csv, metrics.json, run.json.
    Traces(&'a Path),
    /// This folder, with the figures when `plots` (the worst runs again).
    Dir { dir: &'a Path, plots: bool },
}

/// One planned run, scored, its files as `files` says.
fn run_one(
    base: &Config,
    opts: &RunOptions,
    loader: &SharedFmus,
    params: &[Param],
    p: &Planned,
    files: Files<'_>,
) -> Row {
    let mut cfg = base.clone();
    if p.mode.value != i64::MIN
        && let Err(e) = cfg.select_mode(&p.mode)
    {
        return Row::failed(p, e);
    }
    let mut o = opts.clone();
    o.out_dir = match files {
        Files::None => None,
        Files::Traces(d) => Some(d.join(format!("run-{}", p.index))),
        Files::Dir { dir, .. } => Some(dir.to_path_buf()),
    };
    for (param, v) in params.iter().zip(&p.values) {
        o.sets
            .push((param.varied.name.clone(), StartValue::Real(*v)));
    }
    let mut l = loader;
    let out = match metrics::run(&cfg, &mut l, &o, &mut []) {
        Ok(out) => out,
        Err(e) => return Row::failed(p, format!("{e:#}")),
    };
    if let Files::Dir { dir, plots: true } = files
        && let Err(e) = ::figures::draw_run(dir, &cfg, &out.metrics.mode, &out.trace, &out.units)
    {
        return Row::failed(p, format!("{e:#}"));
    }
    Row::from_metrics(p, &out.metrics, &base.axes, &base.motors)
}

/// `sweep SPEC`; returns the exit status (130 when interrupted, with every finished run
/// written).
pub fn sweep(args: &SweepOptions) -> Result<i32> {
    let spec = Spec::load(&args.spec).map_err(anyhow::Error::msg)?;
    let shard = args
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let mut exp = args.exp.clone();
    if exp.config.is_none() && exp.ssp.is_none() {
        exp.config.clone_from(&spec.config);
        exp.ssp.clone_from(&spec.ssp);
    }
    if exp.stop.is_none() {
        exp.stop = spec.stop_time;
    }
    let (cfg, mut opts) = experiment::resolve(&exp)?;
    opts.progress = false;
    opts.out_dir = None;
    opts.stop_on_signal = false;
    opts.keep_trace = false;
    opts.no_trace = true;
    // Record only what the metrics read (every run is scored, none is plotted), unless the
    // runs' results files are kept: fewer values to fetch from the FMUs each step.
    let full_record = opts.record.clone();
    if !args.keep_traces && opts.record.is_none() {
        opts.record = Some(Vec::new());
    }
    // Each FMU once: the workers instantiate from these.
    let origin = match &exp.config {
        Some(p) => PathOrigin::Config(p.clone()),
        None => PathOrigin::BuiltIn,
    };
    let mut fmus = SharedFmus {
        fmus: BTreeMap::new(),
        tolerance: cfg.tolerance,
    };
    for (instance, entry) in &cfg.fmus {
        if !fmus.fmus.contains_key(&entry.path) {
            let fmu = load_fmu(instance, &entry.path, &origin)?;
            fmus.fmus.insert(entry.path.clone(), Arc::new(fmu));
        }
    }
    let params = params(&spec, &cfg, &fmus, &opts.sets)?;
    let modes = modes(&spec, &cfg)?;
    let plan = Plan::new(&spec, &params, &modes, shard).map_err(anyhow::Error::msg)?;
    let (fingerprint, fmu_paths) = fingerprint::Fingerprint::new(
        &spec.sha256,
        &args.exp,
        exp.config.as_deref(),
        exp.ssp.as_deref(),
        &cfg,
        &opts,
    )?;
    realtime::signals::install().context("installing the SIGINT/SIGTERM handler")?;
    std::fs::create_dir_all(&exp.out)
        .with_context(|| format!("creating output directory {}", exp.out.display()))?;
    let columns = table::Columns::new(&params, &cfg.axes, &cfg.motors);
    let mut sink = table::Sink::create(&exp.out, &columns, spec.seed)?;
    let traces = args.keep_traces.then(|| exp.out.join("traces"));
    let mut jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
        .min(usize::try_from(plan.runs()).unwrap_or(usize::MAX).max(1));
    // An FMU unpacked in place (a directory) is one library, whatever the loads: with a
    // single instance per process, one worker.
    if let Some(dir) = fmus.exclusive().into_iter().find(|p| p.is_dir())
        && jobs > 1
    {
        eprintln!(
            "note: {} declares canBeInstantiatedOnlyOncePerProcess and is a directory (one \
             copy of its library in this process): 1 worker instead of {jobs}; give its \
             archive for parallel workers",
            dir.display()
        );
        jobs = 1;
    }
    let worker_fmus: Vec<SharedFmus> = (0..jobs)
        .map(|k| {
            if k == 0 {
                Ok(fmus.clone())
            } else {
                fmus.for_another_worker(&origin)
            }
        })
        .collect::<Result<_>>()?;
    let bar = progress(plan.runs());
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<Row>();
    let mut rows = Vec::new();
    std::thread::scope(|scope| -> Result<()> {
        for fmus in &worker_fmus {
            let tx = tx.clone();
            let (cfg, opts, params, plan, next) = (&cfg, &opts, &params, &plan, &next);
            let files = traces.as_deref().map_or(Files::None, Files::Traces);
            scope.spawn(move || {
                while realtime::signals::pending().is_none() {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(p) = plan.get(k as u64) else { break };
                    if tx
                        .send(run_one(cfg, opts, fmus, params, &p, files))
                        .is_err()
                    {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for row in rx {
            sink.append(&row)?;
            bar.inc(1);
            rows.push(row);
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    let interrupted = realtime::signals::pending().is_some() && (rows.len() as u64) < plan.runs();
    rows.sort_by_key(|r| r.index);
    let labels: Vec<String> = modes.iter().map(|m| m.label.clone()).collect();
    let missing = table::missing_by_mode(&labels, &plan.runs_per_mode(), &rows);
    let meta = table::SweepMeta {
        spec: spec.path.display().to_string(),
        seed: spec.seed,
        samples: spec.samples,
        modes: labels,
        varied: params.iter().map(|p| p.varied.name.clone()).collect(),
        planned_runs: plan.total(),
        shard: shard.map(|(k, n)| format!("{k}/{n}")),
        runs: rows.len() as u64,
        interrupted,
        partial: missing.values().any(|&n| n > 0),
        missing_runs: missing.values().sum(),
        fingerprint: Some(fingerprint),
        fmu_paths,
    };
    table::finish(&exp.out, &columns, &rows, &meta, &missing)?;
    if args.plots {
        figures::write(&exp.out, &columns, &rows)?;
    }
    // The worst finished runs (largest steady-state error over the axes) again, each with its
    // trajectory, metrics and (unless --no-plot) figures.
    for (rank, worst) in table::worst(&rows, &columns, args.keep_worst)
        .into_iter()
        .enumerate()
    {
        let p = plan.run(worst);
        let mut o = opts.clone();
        o.no_trace = false;
        o.record.clone_from(&full_record);
        let dir = exp.out.join("worst").join(format!("run-{worst}"));
        let row = run_one(
            &cfg,
            &o,
            &fmus,
            &params,
            &p,
            Files::Dir {
                dir: &dir,
                plots: args.plots,
            },
        );
        if row.status == Status::Failed {
            eprintln!(
                "warning: worst run #{} (run {worst}) failed when run again: {}",
                rank + 1,
                row.message
            );
        }
    }
    let failed = rows.iter().filter(|r| r.status == Status::Failed).count();
    eprintln!(
        "sweep: {} run(s){}, {failed} failed; wrote {}",
        rows.len(),
        if interrupted { " (interrupted)" } else { "" },
        exp.out.display()
    );
    Ok(if interrupted { 130 } else { 0 })
}

fn progress(n: u64) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let target = if std::io::stderr().is_terminal() {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::hidden()
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(n), target);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed}, ETA {eta}")
    {
        bar.set_style(style);
    }
    bar
}
