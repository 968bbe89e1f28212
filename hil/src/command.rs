//! `hil-runner hil`: the experiment of `simulate` with the plant instance replaced by the
//! MF624 adapter, on the real card (`--device /dev/uioN`) or the emulated one
//! (`--device emulated`, driving the plant FMU given by `--plant`).
//!
//! Outputs are those of `simulate` (results.csv, written through row by row; metrics.json;
//! figures) plus, in metrics.json, the `timing` object of docs/design.md §5 and a `hil` object
//! (device, clock, overrun policy, stop reason, exit code, compute and jitter figures,
//! SCHED_FIFO/mlockall outcome, faults), and `card_final.json`, the card's state after the
//! safe shutdown, written on every exit path including a panic:
//!
//! ```text
//! {"stop_reason": "safety stop: …", "stop": {"kind": "safety", "detail": "…"},
//!  "last_sample_time_s": 3.9, "periods": 3900, "safe_shutdown_ok": true,
//!  "card": {"device": "emulated MF624", "gpioc": 37750464, "dacen": false, "ldac_hold": false,
//!           "dac": [{"channel": 0, "code": 8192, "volts": 0.0, "output_volts": 0.0}, …]}}
//! ```
//!
//! On the emulated card `code` is the DAC data register and `output_volts` the output pin;
//! a real card's DAC registers cannot be read, so there `code` is the last code written and
//! `output_volts` is null, while `gpioc` (DACEN, LDAC) is read back from the card.
//!
//! Exit status: 0 for a completed run and for Ctrl-C (SIGINT, after the safe stop); 143 for
//! SIGTERM; 2 for every other early stop (safety check, card error, overrun policy, failing
//! unit); 1 when the run could not start; 101 when a panic unwound through the loop (the
//! card is shut down on the way).

use super::adapter::{self, HilReport, Mf624Plant, SharedReport};
use super::config::HilConfig;
use super::device::{CardBackend, EmulatedBackend, LatencyClock};
use super::faults::FaultSpec;
use super::supervisor;
use super::world::PlantWorld;
use anyhow::{Context, Result, anyhow, bail};
use cosim::system::{StartValue, StepPlan};
use experiment::Source;
use experiment::config::{Config, FmuEntry, InterfaceKind};
use experiment::fmi::{CoSimUnit, Interface, UnitOptions};
use experiment::loader::{FmuLoader, PathOrigin, load_fmu};
use experiment::products::write_json;
use experiment::run::{DEFAULT_STEP, UnitLoader};
use metrics::report;
use mf624::uio::UioBus;
use realtime::signals;
use realtime::{ClockKind, Pacer, parse_overrun};
use realtime::{OverrunPolicy, RealtimeStatus, VirtualClock, steal_time, try_realtime};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The instance the adapter replaces.
pub const PLANT_INSTANCE: &str = "plant";

/// The register state file written at the end of every run.
pub use experiment::products::CARD_FINAL;

/// Variables of the adapter; other `plant.*` settings are parameters of the emulated plant.
const ADAPTER_VARIABLES: [&str; 8] = [
    "u1", "u2", "d_psi", "d_phi", "psi", "psi_dot", "phi", "phi_dot",
];

/// A HIL run, as `hil-runner hil` takes it.
#[derive(Debug, Clone, Default)]
pub struct HilOptions {
    /// The experiment, as for simulate.
    pub exp: Source,
    /// Each FMU in a process of its own.
    pub isolate: bool,
    /// Print the metrics JSON (the table then goes to standard error).
    pub json: bool,
    /// Draw the figures.
    pub plots: bool,
    /// emulated, or the UIO device node of the uio_mf624 driver (/dev/uioN).
    pub device: String,
    /// Clock of the emulated card: virtual (deterministic, no sleeping) or wall. A real card
    /// always runs on the wall clock.
    pub clock: Option<String>,
    /// Missed deadlines: count, or stop:N after N consecutive ones.
    pub overrun: String,
    /// HIL configuration (TOML) with the tables wiring, safety and card.
    pub wiring: Option<PathBuf>,
    /// Fault injected into the emulated card, KIND@T or KIND@T:ARG (repeatable): encoder-stuck,
    /// encoder-jump, dac-dead, adc-timeout, delay@T:US, panic.
    pub faults: Vec<String>,
    /// SCHED_FIFO priority of the loop on the wall clock.
    pub priority: i32,
    /// Pin the loop's thread to this CPU (wall clock).
    pub cpu: Option<usize>,
    /// Busy-wait this many microseconds before each deadline instead of sleeping to it (wall clock):
    /// hides the kernel timer's wake-up latency up to that margin, keeping one core busy.
    pub spin_us: u64,
    /// Longest silence of the loop's heartbeat before the supervisor stops the loop and zeroes
    /// the card, in milliseconds (longer than the stalls a virtual machine's host causes).
    pub watchdog_ms: u64,
    /// Run the loop in this process, without the supervisor that zeroes the card when the loop
    /// process crashes, hangs or is killed.
    pub no_supervisor: bool,
    /// The live view and the progress line.
    pub live: live::LiveRequest,
}

/// Which card.
#[derive(Debug, Clone, PartialEq)]
pub enum Device {
    /// The emulated card with the plant FMU behind it ([`EmulatedBackend`]).
    Emulated,
    /// `/dev/uioN`.
    Uio(u32),
}

impl std::str::FromStr for Device {
    type Err = String;
    fn from_str(s: &str) -> Result<Device, String> {
        if s == "emulated" {
            return Ok(Device::Emulated);
        }
        s.strip_prefix("/dev/uio")
            .and_then(|n| n.parse().ok())
            .map(Device::Uio)
            .ok_or_else(|| format!("--device '{s}': expected emulated or /dev/uioN"))
    }
}

/// `plant.*` settings that belong to the emulated plant rather than the adapter.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorldSettings {
    /// Start values of the emulated plant's variables (names without `plant.`), in the order
    /// given (a later one wins).
    pub values: Vec<(String, StartValue)>,
    /// Factors on the emulated plant's parameters (names without `plant.`).
    pub scales: Vec<(String, f64)>,
}

fn world_name(full: &str) -> Option<&str> {
    full.strip_prefix("plant.")
        .filter(|v| !ADAPTER_VARIABLES.contains(v))
}

/// Moves the plant-parameter settings (config `start`, `--set`, `scale`/`--mismatch`) out of
/// the experiment, since the adapter has no parameters.
pub fn take_world_settings(
    cfg: &mut Config,
    sets: &mut Vec<(String, StartValue)>,
) -> Result<WorldSettings> {
    let mut w = WorldSettings::default();
    let keys: Vec<String> = cfg
        .start
        .keys()
        .filter(|k| world_name(k).is_some())
        .cloned()
        .collect();
    for k in keys {
        if let Some(v) = cfg.start.remove(&k) {
            let value = experiment::config::start_value(&k, &v)?;
            w.values
                .push((world_name(&k).unwrap_or_default().to_string(), value));
        }
    }
    sets.retain(|(k, v)| match world_name(k) {
        Some(name) => {
            w.values.push((name.to_string(), v.clone()));
            false
        }
        None => true,
    });
    let keys: Vec<String> = cfg
        .scale
        .keys()
        .filter(|k| world_name(k).is_some())
        .cloned()
        .collect();
    for k in keys {
        if let Some(f) = cfg.scale.remove(&k) {
            w.scales
                .push((world_name(&k).unwrap_or_default().to_string(), f));
        }
    }
    Ok(w)
}

/// Everything needed to build the adapter when the master asks for the plant unit.
struct PlantSetup {
    device: Device,
    clock: ClockKind,
    policy: OverrunPolicy,
    hil: HilConfig,
    faults: Vec<FaultSpec>,
    world: WorldSettings,
    entry: FmuEntry,
    t0: f64,
    h: f64,
    cycles: usize,
    virtual_clock: VirtualClock,
    spin: Duration,
    final_json: PathBuf,
    report: SharedReport,
    /// Where the emulated plant's FMU path came from.
    origin: PathOrigin,
    /// Each period's deadline figures, for the progress line and the live view.
    board: Arc<experiment::board::Board>,
}

impl PlantSetup {
    fn world_unit(&self) -> Result<PlantWorld> {
        let fmu = load_fmu(PLANT_INSTANCE, &self.entry.path, &self.origin)
            .context("the emulated card's plant")?;
        let interface = match self.entry.interface {
            InterfaceKind::Cs => Interface::CoSimulation,
            InterfaceKind::Me => Interface::ModelExchange,
        };
        let mut values = self.world.values.clone();
        for (name, factor) in &self.world.scales {
            let given = values
                .iter()
                .rev()
                .find(|(n, _)| n == name)
                .and_then(|(_, v)| match v {
                    StartValue::Real(x) => Some(*x),
                    StartValue::Integer(i) => Some(*i as f64),
                    _ => None,
                });
            let base = given
                .or_else(|| fmu.info().variable(name)?.start.as_deref()?.trim().parse().ok())
                .ok_or_else(|| anyhow!("cannot scale 'plant.{name}': the emulated plant has no such numeric parameter"))?;
            values.push((name.clone(), StartValue::Real(base * factor)));
        }
        let unit: Box<dyn CoSimUnit> =
            fmu.instantiate("emulated_plant", interface, &UnitOptions::default())?;
        PlantWorld::new(unit, self.hil.wiring.clone(), &values, self.t0)
            .map_err(|e| anyhow!("emulated plant {}: {e}", self.entry.path.display()))
    }

    fn build(&self) -> Result<Box<dyn CoSimUnit>> {
        let pacer = Pacer::new(
            self.clock,
            self.h,
            self.policy,
            self.virtual_clock.clone(),
            self.spin,
            self.cycles,
        )
        .map_err(anyhow::Error::msg)?;
        let final_json = Some(self.final_json.clone());
        match self.device {
            Device::Emulated => {
                let latency = match self.clock {
                    ClockKind::Virtual => LatencyClock::Virtual(self.virtual_clock.clone()),
                    ClockKind::Wall => LatencyClock::Wall,
                };
                let bus = EmulatedBackend::new(self.world_unit()?, self.faults.clone(), latency);
                self.adapter(bus, pacer, final_json)
            }
            Device::Uio(n) => {
                let bus = UioBus::open_index(n).with_context(|| {
                    format!("MF624 card /dev/uio{n} (instance '{PLANT_INSTANCE}')")
                })?;
                self.adapter(bus, pacer, final_json)
            }
        }
    }

    /// The same adapter over either card: only how the registers are reached differs.
    fn adapter<B: CardBackend + 'static>(
        &self,
        bus: B,
        pacer: Pacer,
        final_json: Option<PathBuf>,
    ) -> Result<Box<dyn CoSimUnit>> {
        let plant = Mf624Plant::new(
            PLANT_INSTANCE,
            bus,
            pacer,
            &self.hil,
            final_json,
            self.report.clone(),
        )
        .map_err(anyhow::Error::msg)?
        .with_board(self.board.clone());
        Ok(Box::new(plant))
    }
}

/// FMUs for every instance except the plant, which becomes the adapter.
struct HilLoader {
    fmus: FmuLoader,
    plant: PlantSetup,
}

impl UnitLoader for HilLoader {
    fn load(&mut self, instance: &str, entry: &FmuEntry) -> Result<Box<dyn CoSimUnit>> {
        if instance == PLANT_INSTANCE {
            self.plant.build()
        } else {
            self.fmus.load(instance, entry)
        }
    }
}

/// What the wall-clock loop was granted and what the host took from it.
#[derive(Debug, Clone, Default)]
pub struct RealtimeReport {
    /// `None` on the virtual clock.
    pub status: Option<RealtimeStatus>,
    /// The busy-wait before each deadline the loop ran with (`--spin-us`) \[µs\].
    pub spin_us: u64,
    /// Steal time of the loop's CPU (summed over all CPUs when not pinned) during the run \[ms\]: the
    /// hypervisor ran something else while the machine had work.
    pub host_steal_ms: Option<f64>,
}

fn realtime_json(rt: &RealtimeReport) -> serde_json::Value {
    match &rt.status {
        Some(s) => serde_json::json!({
            "sched_fifo": s.sched_fifo, "priority": s.priority, "memory_locked": s.memory_locked,
            "timer_slack_ns": s.timer_slack_ns, "cpu": s.cpu, "spin_us": rt.spin_us,
            "host_steal_ms": rt.host_steal_ms, "warning": s.warning,
        }),
        None => serde_json::Value::Null,
    }
}

/// The `timing` object of docs/design.md §5 and the `hil` object with the rest of the run.
pub fn timing_objects(
    r: &HilReport,
    device: &str,
    clock: ClockKind,
    args_overrun: &str,
    rt: &RealtimeReport,
    faults: &[FaultSpec],
) -> (serde_json::Value, serde_json::Value) {
    let t = r.timing.unwrap_or_default();
    let timing = serde_json::json!({
        "period_s": t.period_s,
        "latency_p50_us": t.latency_p50_us,
        "latency_p99_us": t.latency_p99_us,
        "latency_max_us": t.latency_max_us,
        "missed_deadlines": t.missed_deadlines,
        "cycles": t.cycles,
    });
    let stop = r.stop.clone();
    let hil = serde_json::json!({
        "device": device,
        "clock": clock.as_str(),
        "overrun_policy": args_overrun,
        "stop_reason": stop.as_ref().map(|s| s.to_string()),
        "exit_code": stop.as_ref().map_or(2, |s| s.exit_code()),
        "periods": r.periods,
        "last_sample_time_s": r.last_sample_time,
        "compute_p50_us": t.compute_p50_us,
        "compute_max_us": t.compute_max_us,
        "jitter_max_us": t.jitter_max_us,
        "realtime": realtime_json(rt),
        "faults": faults.iter().map(|f| f.to_string()).collect::<Vec<_>>(),
        "disturbances_ignored": r.disturbances_ignored,
    });
    (timing, hil)
}

/// Runs `hil`; returns the exit status. The steps: the clock (`clock_for`), the experiment
/// made ready for the card (`prepare`), the loop on its own thread (`run_loop`), then
/// metrics.json with the timing, figures and the terminal's report (`report`). `print` takes
/// what goes to standard output: the metrics table, or the metrics JSON with `json`.
pub fn hil(args: &HilOptions, print: &mut dyn FnMut(&str) -> Result<()>) -> Result<i32> {
    let device: Device = args.device.parse().map_err(anyhow::Error::msg)?;
    if !supervisor::attach()? && !args.no_supervisor {
        return supervised(args, &device);
    }
    let clock = clock_for(args, &device)?;
    let mut run = prepare(args, &device, clock)?;
    signals::install_for_hardware().context("installing the stop-signal handlers")?;
    let (outcome, rt) = run_loop(args, clock, &mut run)?;
    let HilRun {
        cfg,
        loader,
        report: shared,
        final_json,
        faults,
        ..
    } = run;
    drop(loader);
    let out: &Path = &args.exp.out;
    if args.plots && !outcome.trace.is_empty() {
        let title = format!(
            "{} ({}, HIL {})",
            cfg.scenario, outcome.metrics.mode, args.device
        );
        figures::run_figures(out, &title, &cfg.axes, &cfg.motors, &outcome.trace)?;
    }
    let r = adapter::lock(&shared).clone();
    let (timing, hil) = timing_objects(&r, &args.device, clock, &args.overrun, &rt, &faults);
    let mut doc = serde_json::to_value(&outcome.metrics)?;
    if let Some(map) = doc.as_object_mut() {
        map.insert("timing".into(), timing.clone());
        map.insert("hil".into(), hil);
    }
    write_json(&out.join(experiment::products::METRICS_JSON), &doc)?;
    if let Err(e) = outcome.not_started() {
        eprintln!("hil: {}", card_state(&r, &final_json));
        return Err(e);
    }
    report(args, clock, &outcome, &r, &rt, &doc, print)?;
    eprintln!("hil: {}", card_state(&r, &final_json));
    // Without a stop reason the adapter was never built or never shut down.
    Ok(r.stop.as_ref().map_or(2, |reason| reason.exit_code()))
}

/// The clock of the run: a real card's is the wall clock; the emulated card's is virtual
/// unless asked otherwise or watched live.
fn clock_for(args: &HilOptions, device: &Device) -> Result<ClockKind> {
    let live = args.live.addr.is_some();
    Ok(match (args.clock.as_deref(), device) {
        (Some("virtual"), Device::Uio(_)) => {
            bail!("--clock virtual needs --device emulated: a real card runs on the wall clock")
        }
        (Some("virtual"), _) if live => bail!(
            "--live needs the wall clock: on the virtual clock the run is over before a page \
             could follow it (give --clock wall, or leave --clock out)"
        ),
        (Some(c), _) => c.parse().map_err(anyhow::Error::msg)?,
        // Watched live, the emulated card runs in real time.
        (None, Device::Emulated) if live => ClockKind::Wall,
        (None, Device::Emulated) => ClockKind::Virtual,
        (None, Device::Uio(_)) => ClockKind::Wall,
    })
}

/// A HIL run made ready: the experiment with the card standing in for the plant.
struct HilRun {
    cfg: Config,
    opts: experiment::RunOptions,
    loader: HilLoader,
    watch: live::Watch,
    report: SharedReport,
    final_json: PathBuf,
    faults: Vec<FaultSpec>,
}

/// The experiment of `args` for the card: the plant's parameters moved to the emulated plant
/// (refused on a physical one), the period fixed, the rows written through, the loader that
/// builds the adapter.
fn prepare(args: &HilOptions, device: &Device, clock: ClockKind) -> Result<HilRun> {
    let (mut cfg, mut opts) = experiment::resolve(&args.exp)?;
    let policy = parse_overrun(&args.overrun).map_err(anyhow::Error::msg)?;
    let faults: Vec<FaultSpec> = args
        .faults
        .iter()
        .map(|f| f.parse())
        .collect::<Result<_, String>>()
        .map_err(anyhow::Error::msg)?;
    if !faults.is_empty() && *device != Device::Emulated {
        bail!("--fault needs --device emulated: faults are injected into the emulated card");
    }
    let hil_cfg = match &args.wiring {
        Some(p) => HilConfig::load(p).map_err(anyhow::Error::msg)?,
        None => HilConfig::default(),
    };
    let entry = cfg.fmus.get(PLANT_INSTANCE).cloned().ok_or_else(|| {
        anyhow!("the experiment has no instance '{PLANT_INSTANCE}' for the card to stand in for")
    })?;
    let world = take_world_settings(&mut cfg, &mut opts.sets)?;
    // The built-in loop records plant variables the card cannot provide (the motors' speeds):
    // not asked for by the user, so dropped without a word.
    if cfg.record_optional
        && args.exp.record.is_none()
        && let Some(record) = cfg.record.as_mut()
    {
        record.retain(|n| {
            n.strip_prefix("plant.")
                .is_none_or(|v| ADAPTER_VARIABLES.contains(&v))
        });
    }
    if *device != Device::Emulated && (!world.values.is_empty() || !world.scales.is_empty()) {
        let names: Vec<&str> = world
            .values
            .iter()
            .map(|(n, _)| n.as_str())
            .chain(world.scales.iter().map(|(n, _)| n.as_str()))
            .collect();
        bail!(
            "plant parameters cannot be set on a physical plant: plant.{}",
            names.join(", plant.")
        );
    }

    // The pacer's period and the master's step must be the same number.
    let h = opts.step.or(cfg.step).unwrap_or(DEFAULT_STEP);
    let stop = opts
        .stop
        .or(cfg.stop_time)
        .ok_or_else(|| anyhow!("no stop time: give stop_time in the config or --stop"))?;
    let t0 = cfg.start_time.unwrap_or(0.0);
    cfg.start_time = Some(t0);
    opts.step = Some(h);
    opts.stop = Some(stop);
    opts.flush_each_row = true;
    // The adapter answers the signals itself, with the card's safe stop.
    opts.stop_on_signal = false;
    opts.progress = clock == ClockKind::Virtual;
    let board = std::sync::Arc::new(experiment::board::Board::default());
    opts.board = Some(board.clone());
    let about = format!("HIL on the {} card, {} clock", args.device, clock.as_str());
    let watch = live::Watch::new(
        args.live.options(about)?,
        clock == ClockKind::Wall && !args.live.quiet,
        true,
        args.cpu,
    );
    let out: &Path = &args.exp.out;
    std::fs::create_dir_all(out)
        .with_context(|| format!("creating output directory {}", out.display()))?;
    // An earlier run's card_final.json goes with its other files, once this run is valid
    // and about to write (the run clears them): a refused run leaves it as it was.
    let final_json = out.join(CARD_FINAL);
    let report: SharedReport = Arc::new(Mutex::new(HilReport::default()));
    let origin = args.exp.origin();
    let loader = HilLoader {
        fmus: FmuLoader {
            tolerance: cfg.tolerance,
            origin: origin.clone(),
            isolate: args.isolate,
            calls: Default::default(),
        },
        plant: PlantSetup {
            device: device.clone(),
            clock,
            policy,
            hil: hil_cfg,
            faults: faults.clone(),
            world,
            entry,
            t0,
            h,
            // The card runs whole periods: the master drops a partial last step for it.
            cycles: StepPlan::new(t0, stop, h).whole,
            virtual_clock: VirtualClock::new(0),
            spin: Duration::from_micros(args.spin_us),
            final_json: final_json.clone(),
            report: report.clone(),
            origin,
            board,
        },
    };
    Ok(HilRun {
        cfg,
        opts,
        loader,
        watch,
        report,
        final_json,
        faults,
    })
}

/// The loop on a thread of its own, so that SCHED_FIFO ends with it: the figures are drawn
/// afterwards at normal priority. A panic in the loop (the card is already shut down by
/// then) stays a panic.
fn run_loop(
    args: &HilOptions,
    clock: ClockKind,
    run: &mut HilRun,
) -> Result<(metrics::RunOutcome, RealtimeReport)> {
    let (outcome, rt) = std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .name("hil-loop".into())
            .spawn_scoped(scope, || {
                let status =
                    (clock == ClockKind::Wall).then(|| try_realtime(args.priority, args.cpu));
                if let Some(w) = status.as_ref().and_then(|s| s.warning.as_deref()) {
                    eprintln!("warning: {w}");
                }
                let cpu = status.as_ref().and_then(|s| s.cpu);
                let steal_before = status.as_ref().and_then(|_| steal_time(cpu).ok());
                let outcome =
                    metrics::run(&run.cfg, &mut run.loader, &run.opts, &mut [&mut run.watch]);
                let host_steal_ms = steal_before
                    .zip(steal_time(cpu).ok())
                    .map(|(a, b)| b.saturating_sub(a).as_secs_f64() * 1e3);
                let rt = RealtimeReport {
                    status,
                    spin_us: args.spin_us,
                    host_steal_ms,
                };
                (outcome, rt)
            })?;
        Ok::<_, std::io::Error>(
            worker
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p)),
        )
    })
    .context("starting the HIL loop thread")?;
    Ok((outcome?, rt))
}

/// The metrics table, the timing line and (with `--json`) the metrics document; and why the
/// run stopped early when the card's own reason does not say it.
fn report(
    args: &HilOptions,
    clock: ClockKind,
    outcome: &metrics::RunOutcome,
    r: &HilReport,
    rt: &RealtimeReport,
    doc: &serde_json::Value,
    print: &mut dyn FnMut(&str) -> Result<()>,
) -> Result<()> {
    let table = report::table(&outcome.metrics);
    let t = r.timing.unwrap_or_default();
    let steal = rt.host_steal_ms.map_or(String::new(), |ms| {
        let on = rt
            .status
            .as_ref()
            .and_then(|s| s.cpu)
            .map_or("all CPUs".to_string(), |c| format!("CPU {c}"));
        format!("; host steal time {ms:.1} ms ({on})")
    });
    // On the virtual clock a wake-up is exactly on time by construction: no latency figures.
    let summary = match clock {
        ClockKind::Wall => format!(
            "timing: {} cycles at {} s, wake-up latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs, {} missed deadline(s){steal}\n",
            t.cycles,
            t.period_s,
            t.latency_p50_us,
            t.latency_p99_us,
            t.latency_max_us,
            t.missed_deadlines
        ),
        ClockKind::Virtual => format!(
            "timing: {} cycles at {} s on the virtual clock (no wake-up latency: the clock \
             waits for the loop), {} missed deadline(s)\n",
            t.cycles, t.period_s, t.missed_deadlines
        ),
    };
    if args.json {
        eprint!("{table}{summary}");
        print(&format!("{}\n", serde_json::to_string_pretty(doc)?))?;
    } else {
        print(&format!("{table}{summary}"))?;
    }
    // The card's own stop (a safety check, a fault) is the "hil:" line; any other cause (a
    // failing controller FMU, say) is said as well.
    let card_reason = r.stop.as_ref().map(|s| s.to_string()).unwrap_or_default();
    if let Some(line) = report::stopped_early(None, &outcome.metrics)
        && (card_reason.is_empty() || !line.contains(&card_reason))
    {
        eprintln!("{line}");
    }
    Ok(())
}

/// The supervisor's side: its own access to the card, then the loop in a child process.
fn supervised(args: &HilOptions, device: &Device) -> Result<i32> {
    if args.watchdog_ms == 0 {
        bail!("--watchdog-ms must be at least 1");
    }
    let out: &Path = &args.exp.out;
    std::fs::create_dir_all(out)
        .with_context(|| format!("creating output directory {}", out.display()))?;
    let access = match device {
        Device::Emulated => supervisor::CardAccess::Emulated,
        Device::Uio(n) => supervisor::CardAccess::Uio(Box::new(
            UioBus::open_index(*n)
                .with_context(|| format!("MF624 card /dev/uio{n} (the supervisor's mapping)"))?,
        )),
    };
    supervisor::supervise(out, access, Duration::from_millis(args.watchdog_ms))
}

/// Why the run stopped and whether the card is safe, for the last line of the output.
fn card_state(r: &HilReport, final_json: &Path) -> String {
    let Some(reason) = &r.stop else {
        return "the card adapter was never started".into();
    };
    let safe = r.snapshot.as_ref().is_some_and(|s| !s.dacen);
    let state = if safe {
        "card at 0 V, DACEN cleared"
    } else {
        "CARD SHUTDOWN NOT CONFIRMED"
    };
    format!("{reason}; {state} (see {})", final_json.display())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_parse() {
        assert_eq!("emulated".parse::<Device>(), Ok(Device::Emulated));
        assert_eq!("/dev/uio3".parse::<Device>(), Ok(Device::Uio(3)));
        assert!(
            "/dev/ttyS0"
                .parse::<Device>()
                .unwrap_err()
                .contains("/dev/uioN")
        );
    }

    #[test]
    fn plant_parameters_move_to_the_world() {
        let mut cfg = experiment::ce150::paper_config(
            Path::new("p.fmu"),
            Path::new("c.fmu"),
            InterfaceKind::Cs,
        );
        experiment::ce150::apply_mismatch(&mut cfg, 0.2);
        cfg.start
            .insert("plant.tau_g".into(), toml::Value::Float(0.08));
        cfg.start.insert("plant.u1".into(), toml::Value::Float(0.1));
        cfg.start
            .insert("controller.k_psi".into(), toml::Value::Float(3.0));
        let mut sets = vec![
            ("plant.B_psi".to_string(), StartValue::Real(0.02)),
            ("controller.mode".to_string(), StartValue::Integer(2)),
        ];
        let w = take_world_settings(&mut cfg, &mut sets).unwrap();
        assert_eq!(
            w.values,
            vec![
                ("tau_g".to_string(), StartValue::Real(0.08)),
                ("B_psi".to_string(), StartValue::Real(0.02))
            ]
        );
        assert_eq!(w.scales.len(), 7);
        assert!(cfg.scale.is_empty());
        assert!(cfg.start.contains_key("plant.u1") && cfg.start.contains_key("controller.k_psi"));
        assert_eq!(sets.len(), 1);
    }
}
