//! Where an experiment comes from: the built-in CE 150 loop, a TOML experiment file or an SSP
//! package, with an input file, parameter files and `--set` values over it, as the command
//! line gives them ([`Source`]), resolved into a [`Config`] and [`RunOptions`] ([`resolve`]).

use crate::ce150;
use crate::config::{Config, InterfaceKind, parse_set};
use crate::loader::{PathOrigin, read_params};
use crate::run::RunOptions;
use anyhow::{Result, bail};
use cosim::system::Order;
use std::path::PathBuf;

/// An experiment and the adjustments to it, each as the command line's option of that name
/// gives it (`None`: not given).
#[derive(Debug, Clone, Default)]
pub struct Source {
    /// FMUs run alone, each with no connections (`simulate X.fmu [Y.fmu …]`), replacing the
    /// built-in loop: every output recorded, the first one's default experiment.
    pub fmus: Vec<PathBuf>,
    /// The built-in loop's plant FMU [default: [`ce150::default_fmu`]].
    pub plant: Option<PathBuf>,
    /// The built-in loop's controller FMU.
    pub controller: Option<PathBuf>,
    /// A TOML experiment file replacing the built-in loop.
    pub config: Option<PathBuf>,
    /// An SSP package (.ssp, or a .ssd beside its resources) replacing the built-in loop.
    pub ssp: Option<PathBuf>,
    /// `instance.variable=value` start values; they win over `params`.
    pub sets: Vec<String>,
    /// A parameter file (a TOML `[start]` table).
    pub params: Option<PathBuf>,
    /// An input file (CSV as FMPy reads it).
    pub input: Option<PathBuf>,
    /// The start time \[s\] (`--start-time`), over the file's and the FMUs' default.
    pub start_time: Option<f64>,
    /// The stop time \[s\].
    pub stop: Option<f64>,
    /// The communication step \[s\].
    pub step: Option<f64>,
    /// The relative tolerance of the master's Model Exchange solver and of FMUs that take one
    /// (`--relative-tolerance`), over the file's `tolerance`.
    pub relative_tolerance: Option<f64>,
    /// `gauss-seidel` or `jacobi`.
    pub order: Option<String>,
    /// The interface of instance `plant`: `cs` or `me`.
    pub interface: Option<String>,
    /// A controller preset of the built-in loop (`paper`).
    pub preset: Option<String>,
    /// The plant-parameter mismatch of the built-in loop, a fraction.
    pub mismatch: Option<f64>,
    /// The columns of results.csv (names or glob patterns).
    pub record: Option<Vec<String>>,
    /// The interval of results.csv's rows \[s\].
    pub output_interval: Option<f64>,
    /// The output directory.
    pub out: PathBuf,
    /// The call timeout \[s\].
    pub call_timeout: Option<f64>,
}

impl Source {
    /// Where the experiment's FMU paths come from.
    pub fn origin(&self) -> PathOrigin {
        match (&self.config, self.fmus.is_empty()) {
            (Some(file), _) => PathOrigin::Config(file.clone()),
            (None, false) => PathOrigin::Given,
            (None, true) => PathOrigin::BuiltIn,
        }
    }
}

/// The experiment `args` describe, and the adjustments to it; an error names the file or
/// option that cannot be taken.
pub fn resolve(args: &Source) -> Result<(Config, RunOptions)> {
    let input = match &args.input {
        Some(path) => Some(crate::input::InputFile::read(path).map_err(anyhow::Error::msg)?),
        None => None,
    };
    let mut resources = None;
    // What a package says of its results (the options win over it).
    let (mut columns, mut output_interval) = (None, None);
    let mut cfg = match (&args.config, &args.ssp) {
        _ if !args.fmus.is_empty() => of_fmus(&args.fmus)?,
        (Some(path), _) => Config::load(path)?,
        (None, Some(path)) => {
            let imported = crate::ssp::import(path, input.as_ref()).map_err(anyhow::Error::msg)?;
            resources = imported.dir.map(std::sync::Arc::new);
            (columns, output_interval) = (imported.columns, imported.output_interval);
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
        // The instance 'plant', or an experiment's one FMU.
        let single = cfg.fmus.len() == 1;
        match cfg.fmus.iter_mut().find(|(n, _)| *n == "plant" || single) {
            Some((_, p)) => p.interface = kind,
            None => bail!(
                "--interface applies to the instance 'plant' (or to an experiment's one FMU), \
                 which the experiment does not have"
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
    // With one FMU a variable may be named alone, as FMPy names it.
    for (name, _) in &mut sets {
        if let Some(full) = cfg.qualify(name) {
            *name = full;
        }
    }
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
    if let Some(t) = args.start_time {
        if !t.is_finite() {
            bail!("--start-time {t}: must be a finite number of seconds");
        }
        cfg.start_time = Some(t);
    }
    if let Some(tol) = args.relative_tolerance {
        if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
            bail!("--relative-tolerance {tol}: must be a number between 0 and 1");
        }
        cfg.tolerance = Some(tol);
    }
    let call_timeout = match args.call_timeout {
        Some(s) if s.is_finite() && s > 0.0 => Some(std::time::Duration::from_secs_f64(s)),
        Some(s) => bail!("--call-timeout {s}: must be a positive number of seconds"),
        None => None,
    };
    let opts = RunOptions {
        out_dir: Some(args.out.clone()),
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
        record: args.record.clone().or(columns),
        output_interval: args.output_interval.or(output_interval),
        output_file: None,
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
        board: None,
        realtime: false,
    };
    Ok((cfg, opts))
}

/// An experiment of FMUs alone: each an instance named after its model (`_2`, `_3` … for a
/// model given twice), in Co-Simulation where it has it, else Model Exchange.
pub fn of_fmus(paths: &[PathBuf]) -> Result<Config> {
    let mut text = String::new();
    let mut names: Vec<String> = Vec::new();
    let mut scenario = Vec::new();
    let mut timing = String::new();
    for path in paths {
        if !path.exists() {
            bail!("{} does not exist", path.display());
        }
        let info = crate::fmi::Fmu::read_info(path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let stem: String = info
            .model_name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let stem = if stem.is_empty() {
            "fmu".to_string()
        } else {
            stem
        };
        let mut name = stem.clone();
        let mut k = 1;
        while names.contains(&name) {
            k += 1;
            name = format!("{stem}_{k}");
        }
        let interface = match info.cs_model_identifier {
            Some(_) => "cs",
            None => "me",
        };
        let path = toml::Value::String(path.display().to_string());
        text.push_str(&format!(
            "[fmus.{name}]\npath = {path}\ninterface = \"{interface}\"\n"
        ));
        // The first FMU's default experiment is the run's (as the instances' alphabetical order
        // would not keep it).
        if names.is_empty()
            && let Some(d) = &info.default_experiment
        {
            for (key, v) in [
                ("start_time", d.start),
                ("stop_time", d.stop),
                ("step", d.step),
            ] {
                if let Some(v) = v {
                    timing.push_str(&format!("{key} = {}\n", toml::Value::Float(v)));
                }
            }
        }
        scenario.push(info.model_name.clone());
        names.push(name);
    }
    let scenario = toml::Value::String(scenario.join(" + "));
    let text = format!("scenario = {scenario}\n{timing}{text}");
    Ok(Config::from_toml(&text, "the FMUs given")?)
}
