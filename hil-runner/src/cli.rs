//! The `hil-runner` commands: `simulate`, `compare`, `info`, `hil` and `bench`.
//!
//! Exit status: 0 on success, 1 when the experiment could not start (bad file, invalid
//! model, unloadable FMU), 2 when a run stopped early (its partial results are written).

use crate::args::{Cli, Command, CompareArgs, ExperimentArgs, SimulateArgs};
use crate::output;
use anyhow::{Context, Result};
use experiment::fmi::{Causality, Fmu, ModelInfo};
use experiment::loader::load_fmu;
use experiment::products::{self, write_json};
use experiment::run::{start_values, timing};
use metrics::{RunMetrics, report};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

fn print_report(json: bool, table: &str, doc: &impl serde::Serialize) -> Result<()> {
    if json {
        eprint!("{table}");
        output::print(&format!("{}\n", serde_json::to_string_pretty(doc)?))?;
    } else {
        output::print(table)?;
    }
    Ok(())
}

/// `export-ssp`: the experiment the arguments describe, as a package at `package` written
/// for the engines of `profile`. Options a package cannot carry are refused by name.
pub fn export_ssp(args: &ExperimentArgs, profile: &str, package: &Path) -> Result<i32> {
    let refused = args.run_only_options();
    if !refused.is_empty() {
        anyhow::bail!(
            "export-ssp cannot carry {}: an SSP package describes the experiment, not how a \
             run of it is executed or reported; give {} to the run (`hil-runner simulate --ssp \
             {} …`)",
            refused.join(", "),
            if refused.len() == 1 { "it" } else { "them" },
            package.display()
        );
    }
    let profile: experiment::ssp::export::Profile = profile.parse().map_err(anyhow::Error::msg)?;
    let source = args.source();
    let (cfg, opts) = experiment::resolve(&source)?;
    let mut infos = std::collections::BTreeMap::new();
    for (name, entry) in &cfg.fmus {
        if !entry.path.exists() {
            load_fmu(name, &entry.path, &source.origin())?; // names the missing path
        }
        let info =
            Fmu::read_info(&entry.path).map_err(|e| anyhow::anyhow!("instance '{name}': {e}"))?;
        infos.insert(name.clone(), info);
    }
    let lookup = |full: &str| {
        let (inst, var) = full.split_once('.')?;
        infos.get(inst)?.variable(var).cloned()
    };
    let starts = start_values(&cfg, &opts.sets, &lookup)?;
    let list: Vec<&ModelInfo> = infos.values().collect();
    let (start_time, stop_time, step) = timing(&cfg, &opts, &list)?;
    experiment::ssp::export::Export {
        cfg: &cfg,
        starts: &starts,
        infos: &infos,
        start_time,
        stop_time,
        step,
        order: opts.order.unwrap_or_else(|| cfg.order()),
        columns: opts.record.as_deref(),
        output_interval: opts.output_interval,
        profile,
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
    let source = experiment::Source {
        fmus: args.fmus.clone(),
        ..args.exp.source()
    };
    let (cfg, mut opts) = experiment::resolve(&source)?;
    opts.output_file.clone_from(&args.output_file);
    if args.live.live.is_some() && !args.realtime {
        anyhow::bail!(
            "--live needs --realtime for simulate: a run at full speed is over before a page \
             could follow it"
        );
    }
    let mut watch = live::Watch::default();
    if args.realtime {
        opts.realtime = true;
        opts.progress = false;
        opts.board = Some(Default::default());
        let about = "simulate, paced by the wall clock".to_string();
        watch = live::Watch::new(
            args.live.request().options(about)?,
            !args.live.quiet,
            true,
            None,
        );
    }
    let mut loader = args.exp.loader(&source, cfg.tolerance);
    loader.calls = args.fmi.settings(&args.exp.out);
    if let Some(solver) = &args.fmi.solver {
        refuse_solver_without_me(solver, &cfg)?;
    }
    let mut outcome = metrics::run(&cfg, &mut loader, &opts, &mut [&mut watch])?;
    outcome.not_started()?;
    if !args.exp.no_plot {
        outcome.files.extend(figures::draw_run(
            &args.exp.out,
            &cfg,
            &outcome.metrics.mode,
            &outcome.trace,
            &outcome.units,
        )?);
    }
    print_report(
        args.exp.json,
        &report::table(&outcome.metrics),
        &outcome.metrics,
    )?;
    if let Some(line) = report::stopped_early(None, &outcome.metrics) {
        eprintln!("{line}");
    }
    match &args.output_file {
        Some(file) => eprintln!(
            "wrote {} file(s) to {}, the results to {}",
            outcome.files.len().saturating_sub(1),
            args.exp.out.display(),
            file.display()
        ),
        None => eprintln!(
            "wrote {} file(s) to {}",
            outcome.files.len(),
            args.exp.out.display()
        ),
    }
    Ok(exit_code(&outcome.metrics))
}

/// `--solver` names the master's Model Exchange solver: a run without such a unit has none
/// to choose, which the user is told instead of a choice silently ignored.
fn refuse_solver_without_me(solver: &str, cfg: &experiment::Config) -> Result<()> {
    use experiment::config::InterfaceKind;
    if cfg.fmus.values().any(|e| e.interface == InterfaceKind::Me) {
        return Ok(());
    }
    let names: Vec<String> = cfg.fmus.keys().map(|n| format!("'{n}'")).collect();
    anyhow::bail!(
        "--solver {solver}: no unit of this run is integrated by the master (every one, {}, \
         runs as Co-Simulation with its own solver); --solver chooses the Model Exchange \
         solver: add --interface me (or interface = \"me\" in the experiment file)",
        names.join(", ")
    )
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
    let source = args.exp.source();
    let (base, opts) = experiment::resolve(&source)?;
    let Some(variable) = base
        .mode_variable
        .as_deref()
        .filter(|_| !base.modes.is_empty())
    else {
        anyhow::bail!(
            "compare runs the experiment's modes, and it declares none: give a mode_variable \
             and [[modes]] (label, value) in the experiment file"
        );
    };
    let labels: Vec<&str> = base.modes.iter().map(|m| m.label.as_str()).collect();
    if let Some((name, value)) = opts.sets.iter().find(|(n, _)| n == variable) {
        anyhow::bail!(
            "--set {name}={value}: compare runs every controller mode itself ({}); \
             drop the --set, or run one mode with `simulate --set {name}={value}`",
            labels.join(", ")
        );
    }
    let mut loader = args.exp.loader(&source, base.tolerance);
    let mut results = Vec::new();
    for mode in &base.modes {
        let label = mode.label.as_str();
        let mut cfg = base.clone();
        cfg.select_mode(mode).map_err(anyhow::Error::msg)?;
        let mut o = opts.clone();
        o.out_dir = Some(args.exp.out.join(label));
        eprintln!("running mode {label} ...");
        let outcome = metrics::run(&cfg, &mut loader, &o, &mut [])
            .with_context(|| format!("mode {label}"))?;
        outcome
            .not_started()
            .with_context(|| format!("mode {label}"))?;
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
    let shown_vars: Vec<_> = vars.iter().map(|v| shown(v)).collect();
    // Columns as wide as their longest entry: a long name keeps the table aligned.
    let name_w = vars
        .iter()
        .map(|v| v.name.chars().count())
        .max()
        .unwrap_or(0)
        .max(22);
    let unit_w = shown_vars
        .iter()
        .map(|(_, _, u)| u.chars().count())
        .max()
        .unwrap_or(0)
        .max(8);
    let _ = writeln!(
        s,
        "\n{:<w$} {:>5} {:<11} {:<12} {:<11} {:>14} {:<u$} {:<22} description",
        "variable",
        "vr",
        "type",
        "causality",
        "variability",
        "start",
        "unit",
        "range",
        w = name_w,
        u = unit_w,
    );
    for (v, (start, range, unit)) in vars.iter().zip(&shown_vars) {
        let _ = writeln!(
            s,
            "{:<w$} {:>5} {:<11} {:<12} {:<11} {:>14} {:<u$} {:<22} {}",
            v.name,
            v.vr,
            format!("{:?}", v.ty),
            format!("{:?}", v.causality),
            format!("{:?}", v.variability),
            start,
            unit,
            range,
            v.description.as_deref().unwrap_or(""),
            w = name_w,
            u = unit_w,
        );
    }
    s
}

/// A variable's start, range and unit as a user gives them: a Real in its display unit (start
/// `-45`, range `[-90, 90]`, unit `deg (rad)`: shown in deg, rad underneath), an Enumeration's
/// start with its item's name and its items as the range.
fn shown(v: &experiment::fmi::VarInfo) -> (String, String, String) {
    let display = v.display_unit.as_deref().and_then(|d| v.display(d));
    let num = |x: f64| match display {
        Some(d) => format!("{}", (d.show(x) * 1e9).round() / 1e9),
        None => format!("{x}"),
    };
    let base = v.unit.clone().unwrap_or_default();
    let unit = match display {
        Some(d) if d.name != base => format!("{} ({base})", d.name),
        _ => base,
    };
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
            unit,
        );
    }
    let start = match (v.start.as_deref(), v.ty) {
        (None, _) => "-".to_string(),
        (Some(t), experiment::fmi::VarType::Real) => match t.trim().parse::<f64>() {
            Ok(x) => num(x),
            Err(_) => t.to_string(),
        },
        (Some(t), _) => t.to_string(),
    };
    let range = match (v.min, v.max) {
        (None, None) => String::new(),
        (lo, hi) => format!(
            "[{}, {}]",
            lo.map_or("-inf".to_string(), num),
            hi.map_or("inf".to_string(), num)
        ),
    };
    (start, range, unit)
}

/// `info`.
pub fn info(path: &Path) -> Result<i32> {
    // The model description only: no binary is loaded (a library's constructor runs code).
    let info = Fmu::read_info(path)?;
    let mut text = describe(&info);
    if let Some(d) = Fmu::read_fmi3_description(path)? {
        text.push_str(&crate::info3::describe_fmi3(&d));
    }
    output::print(&text)?;
    Ok(0)
}

/// `validate`: each FMU checked as the importer loads it, every problem listed with its
/// location; 1 when any FMU has one.
pub fn validate(fmus: &[std::path::PathBuf]) -> Result<i32> {
    let mut text = String::new();
    let mut failed = 0;
    for path in fmus {
        let report = experiment::fmi::validate_fmu(path);
        let about = report
            .summary
            .as_deref()
            .map(|s| format!(" ({s})"))
            .unwrap_or_default();
        if report.problems.is_empty() {
            let _ = writeln!(text, "{}: valid{about}", path.display());
            continue;
        }
        failed += 1;
        let n = report.problems.len();
        let _ = writeln!(
            text,
            "{}: {n} problem{}{about}",
            path.display(),
            if n == 1 { "" } else { "s" }
        );
        for p in &report.problems {
            let _ = writeln!(text, "  {}: {}", p.location, p.message);
        }
    }
    output::print(&text)?;
    if failed > 0 && fmus.len() > 1 {
        eprintln!("{failed} of {} FMUs have problems", fmus.len());
    }
    Ok(if failed > 0 { 1 } else { 0 })
}

/// Runs a parsed command line; returns the exit status.
pub fn main_with(cli: &Cli) -> Result<i32> {
    match &cli.command {
        Command::Simulate(a) => simulate(a),
        Command::Compare(a) => compare(a),
        Command::Info { fmu } => info(fmu),
        Command::ExportSsp {
            exp,
            profile,
            package,
        } => export_ssp(exp, profile, package),
        Command::Hil(a) => hil::hil(&a.options(), &mut |text| output::print(text)),
        Command::Bench(a) => crate::bench::bench(a),
        Command::Sweep(a) => match &a.merge {
            Some(crate::args::SweepCommand::Merge { dirs, out, partial }) => {
                sweep::merge(dirs, out, *partial)?;
                Ok(0)
            }
            None => sweep::sweep(&a.options()?),
        },
        Command::Identify(a) => identify::command(&a.options()),
        Command::IsolateWorker {
            fmu,
            instance,
            interface,
            tolerance,
            solver,
            debug_logging,
            fmi_log,
        } => Ok(experiment::isolate::worker(
            fmu,
            instance,
            interface,
            &experiment::isolate::WorkerOptions {
                tolerance: *tolerance,
                solver: experiment::fmi::MeSolver::from_name(solver).unwrap_or_default(),
                debug_logging: *debug_logging,
                fmi_log: fmi_log.clone(),
            },
        )),
        Command::Validate { fmus } => validate(fmus),
    }
}
