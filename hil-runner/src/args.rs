//! The command line's arguments (clap), each turned into the options of the library that
//! carries the command out.

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use experiment::Source;
use std::path::PathBuf;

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
    /// Write the experiment as an SSP 1.0 package: its FMUs, connections, start values (a
    /// parameter set per component, resources/INSTANCE.ssv), signals (typed system inputs,
    /// tables in resources/signals.csv), and the step, order, recorded columns, output
    /// interval, modes, axes and motors in an annotation. Options of how a run is executed or
    /// reported (--isolate, --call-timeout, --json, --no-plot, --out) are refused.
    ExportSsp {
        #[command(flatten)]
        exp: ExperimentArgs,
        /// standard: the signals as system input connectors (FMPy, fmucontainer, this
        /// program); no-system-connectors: none at system level, for libcosim and Ecos, the
        /// signals named in the annotation with their tables in resources/signals.csv.
        #[arg(long, value_parser = ["standard", "no-system-connectors"], default_value = "standard")]
        profile: String,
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
    Hil(HilArgs),
    /// Time the closed-loop paper scenario: this master (in memory, with its CSV file, with
    /// --isolate) and an FMPy script; the direct Rust loop is cargo bench -p hil-runner.
    Bench(BenchArgs),
    /// Run the experiment many times with varied parameters (grid or Monte Carlo) on every
    /// core, and score every run; "sweep merge" combines shards run elsewhere.
    Sweep(SweepArgs),
    /// Estimate plant parameters from a logged run (CMA-ES on the plant FMU's output error).
    Identify(IdentifyArgs),
    /// (internal) Serve one FMU to the master of --isolate on standard input and output.
    #[command(hide = true)]
    IsolateWorker {
        fmu: PathBuf,
        instance: String,
        interface: String,
        #[arg(long)]
        tolerance: Option<f64>,
        #[arg(long, default_value = "dopri")]
        solver: String,
        #[arg(long)]
        debug_logging: bool,
        #[arg(long)]
        fmi_log: Option<PathBuf>,
    },
    /// Check FMUs as the importer would, reporting every problem at once: the archive, the
    /// model description (the FMI 2.0 schema's rules and the standard's), this platform's
    /// binaries and the functions they export. Exit status 1 when any FMU has a problem.
    Validate {
        /// .fmu files or unpacked FMU directories.
        #[arg(required = true, value_name = "FMU")]
        fmus: Vec<PathBuf>,
    },
}

/// The output directory of a run when `--out` is not given.
pub const DEFAULT_OUT: &str = "out";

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
    /// A parameter file: TOML whose start table maps "instance.variable" to a value (as
    /// identify writes one); --set values win over it.
    #[arg(long, value_name = "TOML")]
    pub params: Option<PathBuf>,
    /// Input file (CSV as FMPy and fmusim read it): a time column, then columns named
    /// instance.variable (or a signal of the experiment, whose table they replace).
    #[arg(long, value_name = "CSV")]
    pub input: Option<PathBuf>,
    /// Start time in seconds [default: the experiment's, else the FMU's default experiment, else 0].
    #[arg(long, allow_negative_numbers = true, value_name = "SECONDS")]
    pub start_time: Option<f64>,
    /// Stop time in seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub stop: Option<f64>,
    /// Communication step in seconds.
    #[arg(long, allow_negative_numbers = true)]
    pub step: Option<f64>,
    /// Relative tolerance of the Model Exchange solver (and of FMUs that take one) [default:
    /// the experiment's tolerance, else the solver's].
    #[arg(long, allow_negative_numbers = true, value_name = "TOL")]
    pub relative_tolerance: Option<f64>,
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
    #[arg(long, allow_negative_numbers = true, value_name = "FRACTION")]
    pub mismatch: Option<f64>,
    /// Columns of results.csv, comma-separated instance.variable names or glob patterns
    /// ("plant.*", "controller.u?"), and signal names [default: the experiment's own list].
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub record: Option<Vec<String>>,
    /// Interval of the rows of results.csv in seconds, a whole number of communication steps
    /// [default: every step]; metrics and figures still use every step.
    #[arg(long, allow_negative_numbers = true, value_name = "SECONDS")]
    pub output_interval: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
    /// Also print the metrics JSON on stdout (the table then goes to stderr).
    #[arg(long)]
    pub json: bool,
    /// Do not draw figures.
    #[arg(long)]
    pub no_plot: bool,
    /// End the run when a call into an FMU does not return within this many seconds, with
    /// the results so far (every row is then written through at once).
    #[arg(long, allow_negative_numbers = true, value_name = "SECONDS")]
    pub call_timeout: Option<f64>,
    /// Run each FMU in a process of its own: an FMU that crashes is reported with the results
    /// up to then, instead of ending the master.
    #[arg(long)]
    pub isolate: bool,
}

#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    /// FMUs to run alone (no connections), each with every output recorded and the first
    /// one's default experiment, instead of the built-in loop (as fmpy simulate X.fmu).
    #[arg(value_name = "FMU", conflicts_with_all = ["config", "ssp", "plant", "controller"])]
    pub fmus: Vec<PathBuf>,
    #[command(flatten)]
    pub exp: ExperimentArgs,
    /// The results file, as fmpy simulate --output-file names it [default: results.csv in
    /// --out, where the metrics and figures go in either case].
    #[arg(long, value_name = "CSV")]
    pub output_file: Option<PathBuf>,
    /// Pace the run by the wall clock, one communication step per step of time (with a
    /// progress line; --live serves a view of it).
    #[arg(long)]
    pub realtime: bool,
    #[command(flatten)]
    pub live: LiveArgs,
    #[command(flatten)]
    pub fmi: FmiArgs,
}

/// FMPy's simulate options for the FMUs themselves: the Model Exchange solver and the logging
/// of the FMUs' calls and messages.
#[derive(Debug, Clone, Default, Args)]
pub struct FmiArgs {
    /// The master's solver for Model Exchange units: dopri, adaptive Dormand-Prince 5(4) under
    /// --relative-tolerance with event location; rk4, classical fixed-step Runge-Kutta 4 with
    /// event location, one step per communication step (shorter when the FMU's default
    /// experiment gives a shorter stepSize) [default: dopri]. Refused when no unit runs as
    /// Model Exchange (--interface me).
    #[arg(long, value_name = "NAME", value_parser = ["dopri", "rk4"])]
    pub solver: Option<String>,
    /// Log every FMI call of every FMU with its arguments and status, as FMPy's --fmi-logging
    /// prints them: into OUT/fmi_calls.log, or --fmi-logging=FILE, or --fmi-logging=- for
    /// standard error. The FMUs' log messages are written between the calls.
    #[arg(long, value_name = "FILE", num_args = 0..=1, require_equals = true, default_missing_value = DEFAULT_CALL_LOG)]
    pub fmi_logging: Option<PathBuf>,
    /// Turn on every log category of every FMU (fmi2SetDebugLogging with loggingOn = true and
    /// no category named) and print each message the FMUs log on standard error, as FMPy's
    /// --debug-logging (RUST_LOG is not needed).
    #[arg(long)]
    pub debug_logging: bool,
}

impl FmiArgs {
    /// Where the call log goes, `out` the run's output directory.
    pub fn call_log(&self, out: &std::path::Path) -> Option<experiment::loader::CallLogTarget> {
        use experiment::loader::CallLogTarget;
        let given = self.fmi_logging.as_ref()?;
        Some(if given.as_os_str() == DEFAULT_CALL_LOG {
            CallLogTarget::File(out.join(FMI_CALL_LOG))
        } else {
            CallLogTarget::from_arg(given)
        })
    }

    /// The settings of every unit these ask for.
    pub fn settings(&self, out: &std::path::Path) -> experiment::loader::CallSettings {
        experiment::loader::CallSettings::new(
            self.solver
                .as_deref()
                .and_then(experiment::fmi::MeSolver::from_name)
                .unwrap_or_default(),
            self.debug_logging,
            self.call_log(out),
        )
    }
}

/// The call log's file in the output directory (`--fmi-logging` without a file).
pub const FMI_CALL_LOG: &str = "fmi_calls.log";

/// `--fmi-logging` without a value: the file in the output directory, as --help shows it.
const DEFAULT_CALL_LOG: &str = "OUT/fmi_calls.log";

#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub exp: ExperimentArgs,
}

/// `--live` and `--quiet`, for the commands that run one experiment in real time.
#[derive(Debug, Clone, Default, Args)]
pub struct LiveArgs {
    /// Serve a live view of the run (plots, state, reference and parameter changes, STOP) at
    /// this address; without one at 127.0.0.1:8050, reachable from this machine only.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = live::DEFAULT_ADDR)]
    pub live: Option<String>,
    /// The live view's token from this file (at least 32 characters of A-Z a-z 0-9 - _ . ~)
    /// instead of a fresh random one each run. Whoever has the token can steer the run.
    #[arg(long, value_name = "FILE", requires = "live")]
    pub live_token: Option<PathBuf>,
    /// A host name the live view answers to besides its address, localhost and the loopback
    /// addresses (e.g. the rig's DNS name when it is served on the network); repeatable.
    #[arg(long, value_name = "NAME", requires = "live")]
    pub live_allow_host: Vec<String>,
    /// Let anyone who reaches the live view watch its plots and state without the token
    /// (commands always need it).
    #[arg(long, requires = "live")]
    pub live_public_view: bool,
    /// No progress line on the terminal during a wall-clock run.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Args)]
pub struct HilArgs {
    #[command(flatten)]
    pub exp: ExperimentArgs,
    /// emulated, or the UIO device node of the uio_mf624 driver (/dev/uioN).
    #[arg(long, default_value = "emulated")]
    pub device: String,
    /// Clock of the emulated card: virtual (deterministic, no sleeping) or wall. A real card
    /// always runs on the wall clock.
    #[arg(long, value_parser = ["virtual", "wall"])]
    pub clock: Option<String>,
    /// Missed deadlines: count, or stop:N after N consecutive ones.
    #[arg(long, default_value = "count")]
    pub overrun: String,
    /// HIL configuration (TOML) with the tables wiring, safety and card.
    #[arg(long, value_name = "FILE")]
    pub wiring: Option<PathBuf>,
    /// Fault injected into the emulated card, KIND@T or KIND@T:ARG (repeatable): encoder-stuck,
    /// encoder-jump, dac-dead, adc-timeout, delay@T:US, panic.
    #[arg(long = "fault", value_name = "SPEC")]
    pub faults: Vec<String>,
    /// SCHED_FIFO priority of the loop on the wall clock.
    #[arg(long, allow_negative_numbers = true, default_value_t = 80)]
    pub priority: i32,
    /// Pin the loop's thread to this CPU (wall clock).
    #[arg(long, allow_negative_numbers = true, value_name = "N")]
    pub cpu: Option<usize>,
    /// Busy-wait this many microseconds before each deadline instead of sleeping to it (wall clock):
    /// hides the kernel timer's wake-up latency up to that margin, keeping one core busy.
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "US",
        default_value_t = 0
    )]
    pub spin_us: u64,
    /// Longest silence of the loop's heartbeat before the supervisor stops the loop and zeroes
    /// the card, in milliseconds (longer than the stalls a virtual machine's host causes).
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "MS",
        default_value_t = 250
    )]
    pub watchdog_ms: u64,
    /// Run the loop in this process, without the supervisor that zeroes the card when the loop
    /// process crashes, hangs or is killed.
    #[arg(long)]
    pub no_supervisor: bool,
    #[command(flatten)]
    pub live: LiveArgs,
}

/// The sweep command's arguments.
#[derive(Debug, Clone, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub merge: Option<SweepCommand>,
    /// The sweep spec (TOML): parameters to vary, modes, samples, seed, base experiment.
    #[arg(value_name = "SPEC")]
    pub spec: Option<PathBuf>,
    /// Worker threads [default: every core].
    #[arg(long, allow_negative_numbers = true)]
    pub jobs: Option<usize>,
    /// Run only the slice K/N of the plan (the runs whose index is K modulo N).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Keep every run's results.csv and metrics.json in OUT/traces/run-INDEX.
    #[arg(long)]
    pub keep_traces: bool,
    /// Run the K runs with the largest steady-state errors again, with their results.csv,
    /// metrics.json and figures in OUT/worst/run-INDEX.
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "K",
        default_value_t = 1
    )]
    pub keep_worst: usize,
    /// The base experiment, as for simulate (a spec's config or ssp fills --config or --ssp).
    #[command(flatten)]
    pub exp: ExperimentArgs,
}

#[derive(Debug, Clone, clap::Subcommand)]
pub enum SweepCommand {
    /// Combine the output directories of shards into the files one process writes.
    Merge {
        /// The shards' output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write runs.csv, summary.json and sweep.json.
        #[arg(long)]
        out: PathBuf,
        /// Merge although runs are missing (an interrupted shard, a shard not given):
        /// summary.json and sweep.json then say `"partial": true` and how many are missing.
        #[arg(long)]
        partial: bool,
    },
}

/// The identify command's arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct IdentifyArgs {
    /// The logged run (CSV: time, u1, u2, psi, phi; optional d_psi, d_phi).
    #[arg(long, value_name = "CSV")]
    pub data: PathBuf,
    /// A plant parameter to estimate and its bounds, e.g. a_psi=0.003:0.008 (repeatable).
    #[arg(long = "param", value_name = "NAME=LO:HI", required = true)]
    pub params: Vec<String>,
    /// The plant FMU [default: CE150Plant.fmu as for simulate].
    #[arg(long, value_name = "FMU")]
    pub plant: Option<PathBuf>,
    /// Independent CMA-ES runs from different seeds (the estimates' spread).
    #[arg(long, allow_negative_numbers = true, default_value_t = 3)]
    pub restarts: usize,
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub seed: u64,
    /// Function evaluations per restart at most.
    #[arg(long, allow_negative_numbers = true, default_value_t = 600)]
    pub max_evals: usize,
    /// Output directory (identify.json, params.toml, fitted.csv, fit.png), as for the other commands.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Do not draw fit.png.
    #[arg(long)]
    pub no_plot: bool,
}

impl ExperimentArgs {
    /// The options given that say how a run is executed or reported, not what it is: an SSP
    /// package has no place for them (`export-ssp` refuses them rather than drop them).
    pub fn run_only_options(&self) -> Vec<&'static str> {
        let given = [
            ("--out", self.out != std::path::Path::new(DEFAULT_OUT)),
            ("--json", self.json),
            ("--no-plot", self.no_plot),
            ("--call-timeout", self.call_timeout.is_some()),
            ("--isolate", self.isolate),
        ];
        given.iter().filter(|(_, g)| *g).map(|(n, _)| *n).collect()
    }

    /// The experiment these name, for the experiment library.
    pub fn source(&self) -> Source {
        Source {
            fmus: Vec::new(),
            plant: self.plant.clone(),
            controller: self.controller.clone(),
            config: self.config.clone(),
            ssp: self.ssp.clone(),
            sets: self.sets.clone(),
            params: self.params.clone(),
            input: self.input.clone(),
            start_time: self.start_time,
            stop: self.stop,
            step: self.step,
            relative_tolerance: self.relative_tolerance,
            order: self.order.clone(),
            interface: self.interface.clone(),
            preset: self.preset.clone(),
            mismatch: self.mismatch,
            record: self.record.clone(),
            output_interval: self.output_interval,
            out: self.out.clone(),
            call_timeout: self.call_timeout,
        }
    }

    /// How these load the FMUs of the experiment `source` names (its paths' origin).
    pub fn loader(&self, source: &Source, tolerance: Option<f64>) -> experiment::FmuLoader {
        experiment::FmuLoader {
            tolerance,
            origin: source.origin(),
            isolate: self.isolate,
            calls: Default::default(),
        }
    }
}

impl LiveArgs {
    /// The live view and progress line these ask for.
    pub fn request(&self) -> live::LiveRequest {
        live::LiveRequest {
            addr: self.live.clone(),
            token_file: self.live_token.clone(),
            allow_host: self.live_allow_host.clone(),
            public_view: self.live_public_view,
            quiet: self.quiet,
        }
    }
}

impl HilArgs {
    /// The HIL run these ask for.
    pub fn options(&self) -> hil::HilOptions {
        hil::HilOptions {
            exp: self.exp.source(),
            isolate: self.exp.isolate,
            json: self.exp.json,
            plots: !self.exp.no_plot,
            device: self.device.clone(),
            clock: self.clock.clone(),
            overrun: self.overrun.clone(),
            wiring: self.wiring.clone(),
            faults: self.faults.clone(),
            priority: self.priority,
            cpu: self.cpu,
            spin_us: self.spin_us,
            watchdog_ms: self.watchdog_ms,
            no_supervisor: self.no_supervisor,
            live: self.live.request(),
        }
    }
}

impl SweepArgs {
    /// The sweep these ask for (not a merge).
    pub fn options(&self) -> Result<sweep::SweepOptions> {
        let spec = self.spec.clone().ok_or_else(|| {
            anyhow::anyhow!("sweep needs a spec file (or `sweep merge DIR... --out DIR`)")
        })?;
        Ok(sweep::SweepOptions {
            spec,
            jobs: self.jobs,
            shard: self.shard.clone(),
            keep_traces: self.keep_traces,
            keep_worst: self.keep_worst,
            exp: self.exp.source(),
            plots: !self.exp.no_plot,
        })
    }
}

impl IdentifyArgs {
    /// The fit these ask for.
    pub fn options(&self) -> identify::IdentifyOptions {
        identify::IdentifyOptions {
            data: self.data.clone(),
            params: self.params.clone(),
            plant: self.plant.clone(),
            restarts: self.restarts,
            seed: self.seed,
            max_evals: self.max_evals,
            out: self.out.clone(),
            plots: !self.no_plot,
        }
    }
}

/// Options of `hil-runner bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Plant FMU [default: as for simulate]
    #[arg(long, value_name = "FMU", hide_default_value = true, default_value_os_t = experiment::ce150::default_fmu(experiment::ce150::PLANT_FILE))]
    pub plant: PathBuf,
    /// Controller FMU [default: as for simulate]
    #[arg(long, value_name = "FMU", hide_default_value = true, default_value_os_t = experiment::ce150::default_fmu(experiment::ce150::CONTROLLER_FILE))]
    pub controller: PathBuf,
    /// FMI 3.0 plant FMU of the FMI 3.0 row [default: fmi3/CE150Plant.fmu where simulate
    /// finds the FMUs]
    #[arg(long, value_name = "FMU", hide_default_value = true, default_value_os_t = experiment::ce150::default_fmu(&format!("fmi3/{}", experiment::ce150::PLANT_FILE)))]
    pub plant3: PathBuf,
    /// FMI 3.0 controller FMU of the FMI 3.0 row [default: fmi3/DOBController.fmu]
    #[arg(long, value_name = "FMU", hide_default_value = true, default_value_os_t = experiment::ce150::default_fmu(&format!("fmi3/{}", experiment::ce150::CONTROLLER_FILE)))]
    pub controller3: PathBuf,
    /// Skip the FMI 3.0 row.
    #[arg(long)]
    pub no_fmi3: bool,
    /// Timed runs of each master; the best one counts.
    #[arg(long, allow_negative_numbers = true, default_value_t = 3)]
    pub runs: usize,
    /// Skip the FMPy script.
    #[arg(long)]
    pub no_fmpy: bool,
    /// Python interpreter with FMPy.
    #[arg(long, default_value = ".venv/bin/python")]
    pub python: PathBuf,
    /// The FMPy master script.
    #[arg(long, default_value = "tests/tools/fmpy_master.py")]
    pub fmpy_script: PathBuf,
    /// Stop time in seconds (the paper scenario lasts 60 s).
    #[arg(long, allow_negative_numbers = true, default_value_t = 60.0)]
    pub stop: f64,
    /// Time the sweep of this spec (as hil-runner sweep SPEC runs it, on every core) against
    /// runs of the FMPy script before and after it, instead of the single-run masters.
    #[arg(long, value_name = "SPEC")]
    pub sweep: Option<PathBuf>,
}
