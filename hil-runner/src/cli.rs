//! The `hil-runner` commands: `simulate`, `compare`, `info`, `hil` and `bench`.
//!
//! Exit status: 0 on success, 1 when the experiment could not start (bad file, invalid
//! model, unloadable FMU), 2 when a run stopped early (its partial results are written).

use crate::ce150;
use crate::config::{Config, FmuEntry, InterfaceKind, parse_set};
use crate::figures;
use crate::fmi::{Causality, CoSimUnit, Fmu, Interface, ModelInfo, UnitOptions};
use crate::metrics::RunMetrics;
use crate::output;
use crate::products;
use crate::report;
use crate::run::{self, RunOptions, UnitLoader, write_json};
use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use cosim::system::{Order, StartValue};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Co-simulation master for the CE 150 helicopter FMUs.
#[derive(Debug, Parser)]
#[command(name = "hil-runner", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one experiment (default: CE 150 loop on the paper scenario).
    Simulate(SimulateArgs),
    /// Run the dob, pd and pid controller modes on the same experiment.
    Compare(CompareArgs),
    /// Write the experiment as an SSP 1.0 package: its FMUs, connections, start values
    /// (resources/parameters.ssv) and signals (system inputs, tables in resources/signals.csv).
    ExportSsp {
        #[command(flatten)]
        exp: ExperimentArgs,
        /// The .ssp file to write.
        #[arg(value_name = "SSP")]
        package: PathBuf,
    },
    /// Show an FMU's variables, interfaces and default experiment.
    Info {
        /// Path to a .fmu file or an unpacked FMU directory.
        fmu: PathBuf,
    },
    /// Run the experiment against the MF624 card, real or emulated (hardware in the loop).
    Hil(crate::hil::HilArgs),
    /// Time the closed-loop paper scenario: this master, a direct Rust loop, an FMPy script.
    Bench(crate::bench::BenchArgs),
    /// Run the experiment many times with varied parameters (grid or Monte Carlo) on every
    /// core, and score every run; "sweep merge" combines shards run elsewhere.
    Sweep(crate::sweep::SweepArgs),
    /// Estimate plant parameters from a logged run (CMA-ES on the plant FMU's output error).
    Identify(crate::identify::IdentifyArgs),
    /// (internal) Serve one FMU to the master of --isolate on standard input and output.
    #[command(hide = true)]
    IsolateWorker {
        fmu: PathBuf,
        instance: String,
        interface: String,
        #[arg(long)]
        tolerance: Option<f64>,
    },
}

/// Options shared by `simulate` and `compare`.
#[derive(Debug, Clone, Args)]
pub struct ExperimentArgs {
    /// Plant FMU of the built-in loop [default: CE150Plant.fmu in $CE150_FMU_DIR, else in
    /// dist/ of the working directory or of the repository]
    #[arg(long, value_name = "FMU")]
    pub plant: Option<PathBuf>,
    /// Controller FMU of the built-in loop [default: DOBController.fmu, found as the plant]
    #[arg(long, value_name = "FMU")]
    pub controller: Option<PathBuf>,
    /// Experiment file (TOML) replacing the built-in loop.
    #[arg(long, conflicts_with = "ssp")]
    pub config: Option<PathBuf>,
    /// System of FMUs as an SSP 1.0 package (.ssp, or a .ssd file beside its resources)
    /// replacing the built-in loop.
    #[arg(long, value_name = "SSP")]
    pub ssp: Option<PathBuf>,
    /// Start value or parameter, instance.variable=value (repeatable).
    #[arg(long = "set", value_name = "INSTANCE.VAR=VALUE")]
    pub sets: Vec<String>,
    /// A parameter file: a TOML [start] table of "instance.variable" = value (as identify
    /// writes one); --set values win over it.
    #[arg(long, value_name = "TOML")]
    pub params: Option<PathBuf>,
    /// Input file (CSV as FMPy and fmusim read it): a time column, then columns named
    /// instance.variable (or a signal of the experiment, whose table they replace).
    #[arg(long, value_name = "CSV")]
    pub input: Option<PathBuf>,
    /// Stop time in seconds.
    #[arg(long)]
    pub stop: Option<f64>,
    /// Communication step in seconds.
    #[arg(long)]
    pub step: Option<f64>,
    /// Evaluation order of the units.
    #[arg(long, value_parser = ["gauss-seidel", "jacobi"])]
    pub order: Option<String>,
    /// Interface of the plant FMU (me: integrated by the master's solver).
    #[arg(long, value_parser = ["cs", "me"])]
    pub interface: Option<String>,
    /// Controller preset: paper, the paper's pure law (its k, k1, l1, l2 per axis, with every
    /// remedy of the default tuning off).
    #[arg(long, value_parser = ["paper"])]
    pub preset: Option<String>,
    /// Scale the plant's a_psi, a_phi, tau_g, B_*, C_* by (1 + FRACTION).
    #[arg(long, value_name = "FRACTION")]
    pub mismatch: Option<f64>,
    /// Columns of results.csv, comma-separated instance.variable names or glob patterns
    /// ("plant.*", "controller.u?"), and signal names [default: the experiment's own list].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub record: Option<Vec<String>>,
    /// Interval of the rows of results.csv in seconds, a whole number of communication steps
    /// [default: every step]; metrics and figures still use every step.
    #[arg(long, value_name = "SECONDS")]
    pub output_interval: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Also print the metrics JSON on stdout (the table then goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plot: bool,
    /// End the run when a call into an FMU does not return within this many seconds, with
    /// the results so far (every row is then written through at once).
    #[arg(long, value_name = "SECONDS")]
    pub call_timeout: Option<f64>,
    /// Run each FMU in a process of its own: an FMU that crashes is reported with the results
    /// up to then, instead of ending the master.
    #[arg(long)]
    pub isolate: bool,
}

#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub exp: ExperimentArgs,
    /// Pace the run by the wall clock, one communication step per step of time (with a
    /// progress line; --live serves a view of it).
    #[arg(long)]
    pub realtime: bool,
    #[command(flatten)]
    pub live: crate::live::LiveArgs,
}

#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub exp: ExperimentArgs,
}

/// Where an experiment's FMU paths came from: what to suggest when one is missing.
#[derive(Debug, Clone, PartialEq)]
pub enum PathOrigin {
    /// The built-in loop: the defaults or `--plant` / `--controller`.
    BuiltIn,
    /// `[fmus.NAME] path` of this experiment file.
    Config(PathBuf),
}

/// Loads the FMU of `instance`, naming the path once and what to do when it is missing.
pub fn load_fmu(instance: &str, path: &Path, origin: &PathOrigin) -> Result<Fmu> {
    if !path.exists() {
        let hint = match origin {
            PathOrigin::BuiltIn => format!(
                "build the project's FMUs with `cargo xtask fmus`, or give one with --{instance}"
            ),
            PathOrigin::Config(file) => format!(
                "the path of [fmus.{instance}] in {}, taken relative to that file",
                file.display()
            ),
        };
        bail!(
            "instance '{instance}': {} does not exist ({hint})",
            path.display()
        );
    }
    Fmu::load(path).map_err(|e| anyhow::anyhow!("instance '{instance}': {e}"))
}

/// Loads units from FMU files through `fmi-import`.
pub struct FmuLoader {
    pub tolerance: Option<f64>,
    pub origin: PathOrigin,
    /// Each FMU in a process of its own (`--isolate`).
    pub isolate: bool,
}

impl UnitLoader for FmuLoader {
    fn load(&mut self, instance: &str, entry: &FmuEntry) -> Result<Box<dyn CoSimUnit>> {
        if self.isolate {
            if !entry.path.exists() {
                load_fmu(instance, &entry.path, &self.origin)?; // names the missing path
            }
            let interface = match entry.interface {
                InterfaceKind::Cs => Interface::CoSimulation,
                InterfaceKind::Me => Interface::ModelExchange,
            };
            let opts = UnitOptions {
                tolerance: self.tolerance,
                ..UnitOptions::default()
            };
            return Ok(Box::new(crate::isolate::IsolatedUnit::spawn(
                &entry.path,
                instance,
                interface,
                &opts,
            )?));
        }
        let fmu = load_fmu(instance, &entry.path, &self.origin)?;
        instantiate(&fmu, instance, entry, self.tolerance)
    }
}

/// A unit of `fmu` as `entry` asks (its interface), with the master's tolerance; the FMU's
/// debug logging follows the `fmu` log target.
pub fn instantiate(
    fmu: &Fmu,
    instance: &str,
    entry: &FmuEntry,
    tolerance: Option<f64>,
) -> Result<Box<dyn CoSimUnit>> {
    let interface = match entry.interface {
        InterfaceKind::Cs => Interface::CoSimulation,
        InterfaceKind::Me => Interface::ModelExchange,
    };
    let opts = UnitOptions {
        logging_on: log::log_enabled!(target: "fmu", log::Level::Debug),
        tolerance,
        max_solver_step: None,
    };
    fmu.instantiate(instance, interface, &opts)
        .map_err(|e| anyhow::anyhow!("instance '{instance}': {e}"))
}

/// A parameter file (`--params`): a TOML `[start]` table of `"instance.variable" = value`, as
/// `identify` writes one.
pub fn read_params(path: &Path) -> Result<Vec<(String, StartValue)>> {
    let text = cosim::file::read_text(path, cosim::file::SETTINGS_LIMIT)
        .with_context(|| format!("reading parameter file {}", path.display()))?;
    let table: toml::Table = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("parameter file {}: {e}", path.display()))?;
    let at = |m: String| anyhow::anyhow!("parameter file {}: {m}", path.display());
    if let Some(k) = table.keys().find(|k| *k != "start") {
        return Err(at(format!(
            "unknown table or key '{k}' (only [start] is read)"
        )));
    }
    let Some(toml::Value::Table(start)) = table.get("start") else {
        return Err(at("no [start] table".into()));
    };
    start
        .iter()
        .map(|(k, v)| {
            if !k.contains('.') {
                return Err(at(format!("'{k}' is not instance.variable")));
            }
            crate::config::start_value(k, v)
                .map(|v| (k.clone(), v))
                .map_err(|e| at(e.to_string()))
        })
        .collect()
}

/// The experiment the arguments describe, and the command-line adjustments.
pub fn experiment(args: &ExperimentArgs) -> Result<(Config, RunOptions)> {
    let input = match &args.input {
        Some(path) => Some(crate::input::InputFile::read(path).map_err(anyhow::Error::msg)?),
        None => None,
    };
    let mut resources = None;
    let mut cfg = match (&args.config, &args.ssp) {
        (Some(path), _) => Config::load(path)?,
        (None, Some(path)) => {
            let imported = crate::ssp::import(path, input.as_ref()).map_err(anyhow::Error::msg)?;
            resources = imported.dir.map(std::sync::Arc::new);
            imported.config
        }
        (None, None) => ce150::paper_config(
            &args
                .plant
                .clone()
                .unwrap_or_else(|| ce150::default_fmu(ce150::PLANT_FILE)),
            &args
                .controller
                .clone()
                .unwrap_or_else(|| ce150::default_fmu(ce150::CONTROLLER_FILE)),
            InterfaceKind::Cs,
        ),
    };
    if let Some(i) = &args.interface {
        let kind: InterfaceKind = i.parse().map_err(anyhow::Error::msg)?;
        match cfg.fmus.get_mut("plant") {
            Some(p) => p.interface = kind,
            None => bail!(
                "--interface applies to the instance 'plant', which the experiment does not have"
            ),
        }
    }
    if let Some(input) = &input {
        cfg.apply_input(input).map_err(anyhow::Error::msg)?;
    }
    if args.preset.as_deref() == Some("paper") {
        ce150::apply_paper_preset(&mut cfg);
    }
    if let Some(m) = args.mismatch {
        if !m.is_finite() || m <= -1.0 {
            bail!("--mismatch {m}: the fraction must be finite and greater than -1");
        }
        ce150::apply_mismatch(&mut cfg, m);
    }
    // A parameter file first, so that a --set of the same variable wins.
    let mut sets = match &args.params {
        Some(path) => read_params(path)?,
        None => Vec::new(),
    };
    sets.extend(
        args.sets
            .iter()
            .map(|s| parse_set(s))
            .collect::<Result<Vec<_>, _>>()
            .map_err(anyhow::Error::msg)?,
    );
    let order = args
        .order
        .as_deref()
        .map(str::parse::<Order>)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    for (what, v) in [
        ("--stop", args.stop),
        ("--step", args.step),
        ("--output-interval", args.output_interval),
    ] {
        if let Some(v) = v
            && (!v.is_finite() || v <= 0.0)
        {
            bail!("{what} {v}: must be a positive number");
        }
    }
    let call_timeout = match args.call_timeout {
        Some(s) if s.is_finite() && s > 0.0 => Some(std::time::Duration::from_secs_f64(s)),
        Some(s) => bail!("--call-timeout {s}: must be a positive number of seconds"),
        None => None,
    };
    let opts = RunOptions {
        out_dir: Some(args.out.clone()),
        plots: !args.no_plot,
        stop: args.stop,
        step: args.step,
        order,
        sets,
        progress: true,
        flush_each_row: false,
        stop_on_signal: true,
        keep_trace: false,
        no_trace: false,
        call_timeout,
        record: args.record.clone(),
        output_interval: args.output_interval,
        resources,
        invocation: crate::provenance::Invocation {
            command: std::env::args().collect(),
            config: args.config.as_ref().map(|p| p.display().to_string()),
            ssp: args.ssp.as_ref().map(|p| p.display().to_string()),
            preset: args.preset.clone(),
            mismatch: args.mismatch,
            input: args.input.as_ref().map(|p| p.display().to_string()),
            sets: args.sets.clone(),
        },
        live: None,
        board: None,
        realtime: false,
        progress_line: false,
        loop_cpu: None,
    };
    Ok((cfg, opts))
}

/// A run that failed before its first row (during initialization) did not start: its error is
/// the command's error, said once, with no table of figures it never had (metrics.json, already
/// written, records it too).
pub fn not_started(outcome: &run::RunOutcome) -> Result<()> {
    match &outcome.metrics.error {
        Some(e) if outcome.rows == 0 => Err(anyhow::anyhow!("{e}")),
        _ => Ok(()),
    }
}

/// Where the experiment's FMU paths come from.
pub fn origin(args: &ExperimentArgs) -> PathOrigin {
    args.config
        .clone()
        .map_or(PathOrigin::BuiltIn, PathOrigin::Config)
}

fn print_report(json: bool, table: &str, doc: &impl serde::Serialize) -> Result<()> {
    if json {
        eprint!("{table}");
        output::print(&format!("{}\n", serde_json::to_string_pretty(doc)?))?;
    } else {
        output::print(table)?;
    }
    Ok(())
}

/// `export-ssp`: the experiment the arguments describe, as a package at `package`.
pub fn export_ssp(args: &ExperimentArgs, package: &Path) -> Result<i32> {
    let (cfg, opts) = experiment(args)?;
    let mut infos = std::collections::BTreeMap::new();
    for (name, entry) in &cfg.fmus {
        if !entry.path.exists() {
            load_fmu(name, &entry.path, &origin(args))?; // names the missing path
        }
        let info =
            Fmu::read_info(&entry.path).map_err(|e| anyhow::anyhow!("instance '{name}': {e}"))?;
        infos.insert(name.clone(), info);
    }
    let lookup = |full: &str| {
        let (inst, var) = full.split_once('.')?;
        infos.get(inst)?.variable(var).cloned()
    };
    let starts = run::start_values(&cfg, &opts.sets, &lookup)?;
    let list: Vec<&crate::fmi::ModelInfo> = infos.values().collect();
    let (start_time, stop_time, step) = run::timing(&cfg, &opts, &list)?;
    crate::ssp::export::Export {
        cfg: &cfg,
        starts: &starts,
        infos: &infos,
        start_time,
        stop_time,
        step,
        order: opts.order.unwrap_or_else(|| cfg.order()),
    }
    .write(package)
    .map_err(anyhow::Error::msg)?;
    output::print(&format!("wrote {}\n", package.display()))?;
    Ok(0)
}

/// The stop-signal handler, from before the experiment is loaded: a signal while the
/// FMUs or a package are unpacked ends the command with their temporary folders removed
/// (the run stops at its first row), not the process with them left behind.
fn stop_on_signal() -> Result<()> {
    realtime::signals::install().context("installing the SIGINT/SIGTERM handler")
}

/// `simulate`; returns the exit status.
pub fn simulate(args: &SimulateArgs) -> Result<i32> {
    stop_on_signal()?;
    let (cfg, mut opts) = experiment(&args.exp)?;
    if args.live.live.is_some() && !args.realtime {
        bail!(
            "--live needs --realtime for simulate: a run at full speed is over before a page \
             could follow it"
        );
    }
    if args.realtime {
        opts.realtime = true;
        opts.progress = false;
        opts.progress_line = !args.live.quiet;
        opts.board = Some(Default::default());
        opts.live = args
            .live
            .options("simulate, paced by the wall clock".into())?;
    }
    let mut loader = FmuLoader {
        tolerance: cfg.tolerance,
        origin: origin(&args.exp),
        isolate: args.exp.isolate,
    };
    let outcome = run::run(&cfg, &mut loader, &opts)?;
    not_started(&outcome)?;
    print_report(
        args.exp.json,
        &report::table(&outcome.metrics),
        &outcome.metrics,
    )?;
    if let Some(line) = report::stopped_early(None, &outcome.metrics) {
        eprintln!("{line}");
    }
    eprintln!(
        "wrote {} file(s) to {}",
        outcome.files.len(),
        args.exp.out.display()
    );
    Ok(exit_code(&outcome.metrics))
}

/// 0 for a complete run; 128 + the signal for one a signal stopped (the shell's convention);
/// 2 for any other early stop.
fn exit_code(m: &RunMetrics) -> i32 {
    match (&m.error, realtime::signals::pending()) {
        (None, _) => 0,
        // STOP on the live page: a requested end.
        (Some(_), Some(realtime::signals::LIVE_STOP)) => 0,
        (Some(_), Some(sig)) => 128 + sig,
        (Some(_), None) => 2,
    }
}

/// `compare`; returns the exit status.
pub fn compare(args: &CompareArgs) -> Result<i32> {
    stop_on_signal()?;
    let (base, opts) = experiment(&args.exp)?;
    let Some(variable) = base
        .mode_variable
        .as_deref()
        .filter(|_| !base.modes.is_empty())
    else {
        bail!(
            "compare runs the experiment's modes, and it declares none: give a mode_variable \
             and [[modes]] (label, value) in the experiment file"
        );
    };
    let labels: Vec<&str> = base.modes.iter().map(|m| m.label.as_str()).collect();
    if let Some((name, value)) = opts.sets.iter().find(|(n, _)| n == variable) {
        bail!(
            "--set {name}={value}: compare runs every controller mode itself ({}); \
             drop the --set, or run one mode with `simulate --set {name}={value}`",
            labels.join(", ")
        );
    }
    let mut loader = FmuLoader {
        tolerance: base.tolerance,
        origin: origin(&args.exp),
        isolate: args.exp.isolate,
    };
    let mut results = Vec::new();
    for mode in &base.modes {
        let label = mode.label.as_str();
        let mut cfg = base.clone();
        cfg.select_mode(mode).map_err(anyhow::Error::msg)?;
        let mut o = opts.clone();
        o.out_dir = Some(args.exp.out.join(label));
        o.plots = false;
        eprintln!("running mode {label} ...");
        let outcome = run::run(&cfg, &mut loader, &o).with_context(|| format!("mode {label}"))?;
        not_started(&outcome).with_context(|| format!("mode {label}"))?;
        if results.is_empty() {
            // The first mode has passed validation: the comparison of an earlier run goes.
            products::clear(&args.exp.out, products::is_compare_product)?;
        }
        results.push((label, outcome));
        if realtime::signals::pending().is_some() {
            break; // the modes that ran are written; the rest are not started
        }
    }
    let doc: BTreeMap<&str, &RunMetrics> = results.iter().map(|(l, o)| (*l, &o.metrics)).collect();
    std::fs::create_dir_all(&args.exp.out)?;
    write_json(&args.exp.out.join(products::COMPARE_JSON), &doc)?;
    if !args.exp.no_plot {
        let runs: Vec<(&str, &cosim::results::Trace)> =
            results.iter().map(|(l, o)| (*l, &o.trace)).collect();
        // Figures of different settings must not look alike: the title says which one this is.
        let mut setting = vec![format!("scenario {}", base.scenario)];
        setting.push(match &args.exp.preset {
            Some(p) => format!("preset {p}"),
            None => "default tuning".into(),
        });
        if let Some(m) = args.exp.mismatch {
            setting.push(format!("plant mismatch {m:+}"));
        }
        figures::compare_figures(
            &args.exp.out,
            &setting.join(", "),
            &base.axes,
            &base.motors,
            &runs,
        )?;
    }
    let rows: Vec<(&str, &RunMetrics)> = results.iter().map(|(l, o)| (*l, &o.metrics)).collect();
    print_report(args.exp.json, &report::compare_table(&rows), &doc)?;
    for (label, m) in &rows {
        if let Some(line) = report::stopped_early(Some(label), m) {
            eprintln!("{line}");
        }
    }
    Ok(results
        .iter()
        .map(|(_, o)| exit_code(&o.metrics))
        .max()
        .unwrap_or(0))
}

/// A human-readable summary of a model description.
pub fn describe(info: &ModelInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "model      {}", info.model_name);
    let _ = writeln!(s, "FMI        {}", info.fmi_version);
    let _ = writeln!(s, "GUID       {}", info.guid);
    if let Some(d) = &info.description {
        let _ = writeln!(s, "about      {d}");
    }
    if let Some(g) = &info.generation_tool {
        let _ = writeln!(s, "generator  {g}");
    }
    let iface = |id: &Option<String>| {
        id.as_deref()
            .map_or("no".to_string(), |i| format!("yes ({i})"))
    };
    let _ = writeln!(s, "CoSim      {}", iface(&info.cs_model_identifier));
    let _ = writeln!(s, "ModelExch  {}", iface(&info.me_model_identifier));
    let _ = writeln!(
        s,
        "states     {}   event indicators {}",
        info.n_states, info.n_event_indicators
    );
    match &info.default_experiment {
        Some(d) => {
            let f = |v: Option<f64>| v.map_or("-".to_string(), |v| v.to_string());
            let _ = writeln!(
                s,
                "default    start {}  stop {}  step {}  tolerance {}",
                f(d.start),
                f(d.stop),
                f(d.step),
                f(d.tolerance)
            );
        }
        None => {
            let _ = writeln!(s, "default    (no default experiment)");
        }
    }
    let _ = writeln!(
        s,
        "\n{:<22} {:>5} {:<11} {:<12} {:<11} {:>14} {:<8} {:<22} description",
        "variable", "vr", "type", "causality", "variability", "start", "unit", "range"
    );
    let order = |c: Causality| match c {
        Causality::Input => 0,
        Causality::Output => 1,
        Causality::Parameter => 2,
        Causality::CalculatedParameter => 3,
        Causality::Local => 4,
        Causality::Independent => 5,
    };
    let mut vars: Vec<_> = info.variables.iter().collect();
    vars.sort_by_key(|v| (order(v.causality), v.vr));
    for v in vars {
        let (start, range) = shown(v);
        let _ = writeln!(
            s,
            "{:<22} {:>5} {:<11} {:<12} {:<11} {:>14} {:<8} {:<22} {}",
            v.name,
            v.vr,
            format!("{:?}", v.ty),
            format!("{:?}", v.causality),
            format!("{:?}", v.variability),
            start,
            v.unit.as_deref().unwrap_or(""),
            range,
            v.description.as_deref().unwrap_or("")
        );
    }
    s
}

/// A variable's start and range as a user gives them: a Real in its display unit (`-45 deg`,
/// `[-90, 90] deg`), an Enumeration's start with its item's name and its items as the range.
fn shown(v: &crate::fmi::VarInfo) -> (String, String) {
    let display = v.display_unit.as_deref().and_then(|d| v.display(d));
    let num = |x: f64| match display {
        Some(d) => format!("{}", (d.show(x) * 1e9).round() / 1e9),
        None => format!("{x}"),
    };
    let suffix = display.map_or(String::new(), |d| format!(" {}", d.name));
    if !v.items.is_empty() {
        let start = v.start.as_deref().unwrap_or("-");
        let name = start.trim().parse().ok().and_then(|i| v.item_name(i));
        let items: Vec<String> = v
            .items
            .iter()
            .map(|i| format!("{}={}", i.name, i.value))
            .collect();
        return (
            name.map_or(start.to_string(), |n| format!("{start} ({n})")),
            items.join(" "),
        );
    }
    let start = match (v.start.as_deref(), v.ty) {
        (None, _) => "-".to_string(),
        (Some(t), crate::fmi::VarType::Real) => match t.trim().parse::<f64>() {
            Ok(x) => format!("{}{suffix}", num(x)),
            Err(_) => t.to_string(),
        },
        (Some(t), _) => t.to_string(),
    };
    let range = match (v.min, v.max) {
        (None, None) => String::new(),
        (lo, hi) => format!(
            "[{}, {}]{suffix}",
            lo.map_or("-inf".to_string(), num),
            hi.map_or("inf".to_string(), num)
        ),
    };
    (start, range)
}

/// `info`.
pub fn info(path: &Path) -> Result<i32> {
    // The model description only: no binary is loaded (a library's constructor runs code).
    let info = Fmu::read_info(path)?;
    output::print(&describe(&info))?;
    Ok(0)
}

/// Runs a parsed command line; returns the exit status.
pub fn main_with(cli: &Cli) -> Result<i32> {
    match &cli.command {
        Command::Simulate(a) => simulate(a),
        Command::Compare(a) => compare(a),
        Command::Info { fmu } => info(fmu),
        Command::ExportSsp { exp, package } => export_ssp(exp, package),
        Command::Hil(a) => crate::hil::hil(a),
        Command::Bench(a) => crate::bench::bench(a),
        Command::Sweep(a) => crate::sweep::sweep(a),
        Command::Identify(a) => crate::identify::command(a),
        Command::IsolateWorker {
            fmu,
            instance,
            interface,
            tolerance,
        } => Ok(crate::isolate::worker(fmu, instance, interface, *tolerance)),
    }
}
