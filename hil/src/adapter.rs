//! [`Mf624Plant`]: the CE 150 behind an MF624 card, presented to the master as a unit with
//! the plant FMU's interface (inputs `u1`, `u2`, `d_psi`, `d_phi`; outputs `psi`,
//! `psi_dot`, `phi`, `phi_dot`, with the plant FMU's value references), so the built-in
//! wiring, scenario, metrics and plots apply unchanged.
//!
//! One communication step `[t, t+h]` is one real-time period:
//! DAC update (both motors together, LDAC) → sleep to the next absolute deadline → (emulated:
//! the world advances by the period) → read the encoders → safety checks. The master then
//! logs the sample and steps the controller, which closes the period.
//!
//! Safety: the first failure (a check, a card error, the overrun policy, a stop signal)
//! drives the DACs to 0 V and clears DACEN before the step returns its error; so do
//! `terminate` and, as a last resort, `Drop` (a failing controller, a panic). The final
//! register state goes to `card_final.json` when a path is given.

use super::config::HilConfig;
use super::device::{CardBackend, CardSnapshot};
use super::safety::{HoldMonitor, StallMonitor, StopReason, check_loopback};
use super::supervisor;
use experiment::board::Board;
use experiment::fmi::{
    Causality, CoSimUnit, FmuError, ModelInfo, Status, StepEnd, VarInfo, VarType,
};
use mf624::regs::{DAC_ZERO, dac_code_to_volts, volts_to_dac_code};
use mf624::{Axis, CardOptions, EncoderTracker, Mf624, Motor, WiringConfig};
use realtime::Pacer;
use realtime::signals;
use realtime::{TimerError, TimingStats};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

/// The plant FMU's model description: the adapter stands in for the plant, so its variables
/// (names, value references, units, ranges) are the plant's, read from the same file.
const PLANT_XML: &str = include_str!("../../modelDescription/CE150Plant.xml");

/// The plant variables the card provides, in the order of the adapter's value slots.
const SLOT_NAMES: [&str; 8] = [
    "u1", "u2", "d_psi", "d_phi", "psi", "psi_dot", "phi", "phi_dot",
];

/// Positions of the variables in the adapter's values.
mod slot {
    pub const U1: usize = 0;
    pub const U2: usize = 1;
    pub const D_PSI: usize = 2;
    pub const D_PHI: usize = 3;
    pub const PSI: usize = 4;
    pub const PSI_DOT: usize = 5;
    pub const PHI: usize = 6;
    pub const PHI_DOT: usize = 7;
}

/// The plant's model description, parsed once.
fn plant_info() -> &'static ModelInfo {
    static INFO: std::sync::OnceLock<ModelInfo> = std::sync::OnceLock::new();
    INFO.get_or_init(|| {
        fmi_import::read_model_description(
            std::path::Path::new("modelDescription/CE150Plant.xml"),
            PLANT_XML,
        )
        .expect("the plant's model description is valid (the FMU is built from it)")
    })
}

/// The plant's value reference of `name`, one of the variables the card provides.
pub fn vr_of(name: &str) -> u32 {
    plant_info()
        .variable(name)
        .map(|v| v.vr)
        .unwrap_or_else(|| panic!("the plant has no variable '{name}'"))
}

/// Time constant of the low-pass filter on the encoder difference quotient that gives
/// `psi_dot` and `phi_dot` \[s\]. One count per 1 ms period is already 2.9 rad/s, so the raw
/// quotient is mostly quantization noise; 20 ms keeps the ≈ 1 Hz body dynamics.
pub const RATE_FILTER_TAU_S: f64 = 0.02;

/// What the adapter leaves behind for the command: filled when the card is shut down.
#[derive(Debug, Clone, Default)]
pub struct HilReport {
    /// Why the loop ended.
    pub stop: Option<StopReason>,
    /// The pacer's wake-up latency and jitter over the run.
    pub timing: Option<TimingStats>,
    /// The card's registers after the shutdown zeroed it (`card_final.json`).
    pub snapshot: Option<CardSnapshot>,
    /// Master time of the last sample the adapter delivered.
    pub last_sample_time: Option<f64>,
    /// Periods stepped.
    pub periods: u64,
    /// Non-zero disturbance torques reached a device that cannot apply them.
    pub disturbances_ignored: bool,
}

/// The report, shared with the command that reads it after the run.
pub type SharedReport = Arc<Mutex<HilReport>>;

/// Locks the report; it is plain data, valid even if a holder panicked.
pub fn lock(report: &SharedReport) -> MutexGuard<'_, HilReport> {
    report.lock().unwrap_or_else(|e| e.into_inner())
}

/// What the card makes of each variable, for `info` and messages.
const SLOT_DESCRIPTIONS: [&str; 8] = [
    "Main motor command [MU], to the DAC via volts_per_mu",
    "Side motor command [MU], to the DAC via volts_per_mu",
    "Disturbance torque (applied by an emulated plant only)",
    "Disturbance torque (applied by an emulated plant only)",
    "Elevation from the encoder count",
    "Elevation rate, filtered encoder difference",
    "Azimuth from the encoder count",
    "Azimuth rate, filtered encoder difference",
];

/// The adapter's model description: the plant's variables the card provides, as the plant's
/// model description declares them (value reference, type, causality, unit, range), with the
/// card's account of each.
pub fn model_info(device: &str) -> ModelInfo {
    use Causality::Output;
    let plant = plant_info();
    let variables: Vec<VarInfo> = SLOT_NAMES
        .iter()
        .zip(SLOT_DESCRIPTIONS)
        .map(|(name, description)| {
            let mut v = plant
                .variable(name)
                .unwrap_or_else(|| panic!("the plant has no variable '{name}'"))
                .clone();
            v.description = Some(description.into());
            v
        })
        .collect();
    let mut info = ModelInfo {
        model_name: "CE150 via MF624".into(),
        guid: "{ce150-mf624-adapter}".into(),
        fmi_version: "2.0".into(),
        description: Some(format!("CE 150 helicopter through the {device}")),
        generation_tool: None,
        cs_model_identifier: None,
        cs_variable_step: false,
        once_per_process: false,
        me_model_identifier: None,
        variables,
        default_experiment: None,
        n_states: 0,
        n_event_indicators: 0,
        outputs: Vec::new(),
    };
    // Every output is read from the card (encoders, filtered differences), none computed
    // from this period's commands: no direct feedthrough.
    info.outputs = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Output)
        .map(|(variable, _)| experiment::fmi::OutputDependencies {
            variable,
            depends_on: Some(Vec::new()),
        })
        .collect();
    info
}

/// The largest believable encoder change over a period that lasted `dt` instead of `h`:
/// `max_jump_counts` per nominal period, scaled up (never down) with the period's length.
pub fn jump_limit(max_jump_counts: u32, dt: f64, h: f64) -> u64 {
    let stretch = if dt.is_finite() && h > 0.0 {
        (dt / h).max(1.0)
    } else {
        1.0
    };
    (f64::from(max_jump_counts) * stretch).ceil() as u64
}

/// The CE 150 through an MF624 on bus `B`.
pub struct Mf624Plant<B: CardBackend> {
    name: String,
    info: ModelInfo,
    dev: Mf624<B>,
    wiring: WiringConfig,
    loopback: Option<[u8; 2]>,
    loopback_tolerance_v: f64,
    pacer: Pacer,
    trackers: [EncoderTracker; 2],
    /// Values by slot (the order of `SLOT_NAMES`, and of `info.variables`).
    values: [f64; 8],
    /// Motor voltages as the DAC codes represent them.
    written_volts: [f64; 2],
    written_codes: [u16; 8],
    stall: [StallMonitor; 2],
    hold: HoldMonitor,
    t_done: f64,
    periods: u64,
    stopped: bool,
    /// Whether the card was initialized (its DACs enabled) in this run.
    enabled: bool,
    warned_disturbances: bool,
    final_json: Option<PathBuf>,
    report: SharedReport,
    /// Where each period's deadline figures go (the progress line, the live view).
    board: Option<Arc<Board>>,
}

const AXES: [Axis; 2] = [Axis::Psi, Axis::Phi];

impl<B: CardBackend> Mf624Plant<B> {
    /// The slot and variable of the Real value reference `vr`.
    fn slot_of(&self, vr: u32) -> Option<(usize, &VarInfo)> {
        self.info
            .variables
            .iter()
            .enumerate()
            .find(|(_, var)| var.vr == vr && var.ty == VarType::Real)
    }

    /// Nothing touches the card before `enter_initialization`.
    pub fn new(
        name: &str,
        bus: B,
        pacer: Pacer,
        cfg: &HilConfig,
        final_json: Option<PathBuf>,
        report: SharedReport,
    ) -> Result<Self, String> {
        cfg.validate()?;
        let wiring = cfg.wiring.clone();
        let loopback = cfg
            .safety
            .loopback_adc
            .or_else(|| bus.implied_loopback(&wiring));
        let threshold = cfg.safety.stall_fraction * 10.0;
        let stall = [
            StallMonitor::new(Axis::Psi, Motor::U1, cfg.safety.stall_time_s, threshold),
            StallMonitor::new(Axis::Phi, Motor::U2, cfg.safety.stall_time_s, threshold),
        ];
        let info = model_info(&bus.label());
        let options = CardOptions {
            adc_timeout: std::time::Duration::from_micros(cfg.card.adc_timeout_us),
            ..CardOptions::default()
        };
        Ok(Mf624Plant {
            name: name.into(),
            info,
            dev: Mf624::with_options(bus, options),
            wiring,
            loopback,
            loopback_tolerance_v: cfg.safety.loopback_tolerance_v,
            pacer,
            trackers: Default::default(),
            values: [0.0; 8],
            written_volts: [0.0; 2],
            written_codes: [DAC_ZERO; 8],
            stall,
            hold: HoldMonitor::new(cfg.safety.hold_u1, cfg.safety.hold_time_s),
            t_done: 0.0,
            periods: 0,
            stopped: false,
            enabled: false,
            warned_disturbances: false,
            final_json,
            report,
            board: None,
        })
    }

    /// Reports each period's missed deadlines and wake-up latency on `board`.
    pub fn with_board(mut self, board: Arc<Board>) -> Self {
        self.board = Some(board);
        self
    }

    /// The driver, e.g. to inspect an emulated card in tests.
    pub fn device(&self) -> &Mf624<B> {
        &self.dev
    }

    /// The driver, mutable (e.g. to change an emulated card's world in tests).
    pub fn device_mut(&mut self) -> &mut Mf624<B> {
        &mut self.dev
    }

    fn error(&self, call: &'static str, time: Option<f64>, message: String) -> FmuError {
        FmuError {
            instance: self.name.clone(),
            call,
            time,
            status: Status::Error,
            message,
        }
    }

    /// Reads both encoders. `dt` is the time since the last reading (`None` at
    /// initialization) and `h` the nominal period: the jump limit is per nominal period and
    /// grows in proportion when a period lasted longer (a host stall must not look like an
    /// encoder fault).
    fn read_axes(&mut self, dt: Option<f64>, h: f64) -> Result<(), StopReason> {
        let limit = jump_limit(self.wiring.max_jump_counts, dt.unwrap_or(h), h);
        let mut angles = [0.0; 2];
        for (k, axis) in AXES.into_iter().enumerate() {
            let ch = self.wiring.axis(axis).encoder;
            let raw = self
                .dev
                .read_encoder(ch)
                .map_err(|e| StopReason::Card(e.to_string()))?;
            let delta = match dt {
                Some(_) => self.trackers[k].update(raw),
                None => {
                    self.trackers[k] = EncoderTracker::new(i64::from(raw));
                    self.trackers[k].update(raw)
                }
            };
            if delta.unsigned_abs() > limit {
                return Err(StopReason::Safety(format!(
                    "{axis} encoder jumped {delta} counts in {:.2} ms (limit {limit})",
                    dt.unwrap_or(h) * 1e3
                )));
            }
            angles[k] = self.wiring.counts_to_rad(axis, self.trackers[k].position());
        }
        let (angle, rate) = ([slot::PSI, slot::PHI], [slot::PSI_DOT, slot::PHI_DOT]);
        for k in 0..2 {
            let (a, r) = (angle[k], rate[k]);
            match dt {
                Some(dt) if dt > 0.0 => {
                    let raw_rate = (angles[k] - self.values[a]) / dt;
                    self.values[r] += (raw_rate - self.values[r]) * dt / (RATE_FILTER_TAU_S + dt);
                }
                Some(_) => {}
                None => self.values[r] = 0.0,
            }
            self.values[a] = angles[k];
        }
        self.wiring
            .check_envelope(angles[0], angles[1])
            .map_err(|e| StopReason::Safety(e.to_string()))
    }

    /// One period; an `Err` is the reason to stop.
    fn period(&mut self, t: f64, h: f64) -> Result<(), StopReason> {
        if let Some(sig) = signals::pending() {
            return Err(StopReason::Signal(sig));
        }
        self.dev.bus_mut().inject_faults(t, &self.wiring);
        let volts =
            [self.values[slot::U1], self.values[slot::U2]].map(|u| self.wiring.mu_to_volts(u));
        let (c1, c2) = (self.wiring.dac_u1, self.wiring.dac_u2);
        self.dev
            .write_dacs_synchronous(&[(c1, volts[0]), (c2, volts[1])])
            .map_err(|e| StopReason::Card(e.to_string()))?;
        for (ch, v) in [(c1, volts[0]), (c2, volts[1])] {
            self.written_codes[usize::from(ch)] = volts_to_dac_code(v);
        }
        self.written_volts =
            [c1, c2].map(|ch| dac_code_to_volts(self.written_codes[usize::from(ch)]));

        let dt = self.pacer.wait().map_err(|e| match e {
            TimerError::Overrun { .. } => StopReason::Overrun(e.to_string()),
            other => StopReason::Card(other.to_string()),
        })?;
        if let Some(b) = &self.board {
            let (missed, latency_ns) = self.pacer.progress();
            b.period(self.periods + 1, missed, latency_ns);
        }
        // A signal that arrived during the sleep stops the run now, not a period later.
        if let Some(sig) = signals::pending() {
            return Err(StopReason::Signal(sig));
        }
        self.dev.bus_mut().advance(dt).map_err(StopReason::World)?;
        self.read_axes(Some(dt), h)?;

        if let Some([a, b]) = self.loopback {
            let adc = self
                .dev
                .read_adc((1 << a) | (1 << b))
                .map_err(|e| StopReason::Card(e.to_string()))?;
            check_loopback(
                self.written_volts,
                [adc[usize::from(a)], adc[usize::from(b)]],
                self.loopback_tolerance_v,
            )
            .map_err(StopReason::Safety)?;
        }
        for k in 0..2 {
            self.stall[k]
                .check(t + h, self.written_volts[k], self.trackers[k].position())
                .map_err(StopReason::Safety)?;
        }
        self.hold
            .check(t + h, self.values[slot::U1], self.trackers[0].position())
            .map_err(StopReason::Safety)?;
        Ok(())
    }

    /// Drives the DACs to 0 V and clears DACEN (first, before anything else), then records
    /// the statistics and the final register state. Only the first call does anything.
    fn shutdown(&mut self, reason: StopReason) {
        if self.stopped {
            return;
        }
        self.stopped = true;
        let shutdown = self.dev.safe_shutdown();
        self.written_codes = [DAC_ZERO; 8];
        if let Err(e) = &shutdown {
            log::error!("{}: safe shutdown of the card failed: {e}", self.name);
        }
        let timing = self.pacer.finish();
        let snapshot = self.dev.bus_mut().snapshot(&self.written_codes);
        // A card this run never enabled has nothing to report, and an earlier run's
        // card_final.json stays as it was.
        if let Some(path) = self.final_json.as_ref().filter(|_| self.enabled) {
            let doc = serde_json::json!({
                "stop_reason": reason.to_string(),
                "stop": &reason,
                "last_sample_time_s": self.t_done,
                "periods": self.periods,
                "safe_shutdown_ok": shutdown.is_ok(),
                "card": &snapshot,
            });
            let text = serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n";
            if let Err(e) = std::fs::write(path, text) {
                log::error!("cannot write {}: {e}", path.display());
            }
        }
        let mut r = lock(&self.report);
        r.stop = Some(reason);
        r.timing = Some(timing);
        r.snapshot = Some(snapshot);
        r.last_sample_time = Some(self.t_done);
        r.periods = self.periods;
        drop(r);
        // Recorded: a repeated stop signal may now end the process at once (if the shutdown
        // failed, a supervisor, told nothing, still zeroes the card when this process ends).
        signals::set_card_live(false);
        if shutdown.is_ok() {
            supervisor::card_safe();
        }
    }
}

impl<B: CardBackend> CoSimUnit for Mf624Plant<B> {
    fn instance_name(&self) -> &str {
        &self.name
    }

    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn setup_experiment(
        &mut self,
        start: f64,
        _stop: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        self.t_done = start;
        Ok(())
    }

    /// Initializes the card (DACs at 0 V before DACEN, encoders zeroed) and takes the first
    /// encoder reading.
    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        let t = Some(self.t_done);
        // From here until the safe shutdown, a repeated stop signal must not kill the process,
        // and a supervisor zeroes the card if this process dies.
        signals::set_card_live(true);
        supervisor::card_live();
        self.enabled = true;
        self.dev
            .init()
            .map_err(|e| self.error("fmi2EnterInitializationMode", t, format!("card init: {e}")))?;
        if let Err(reason) = self.read_axes(None, 1.0) {
            let message = reason.to_string();
            self.shutdown(reason);
            return Err(self.error("fmi2EnterInitializationMode", t, message));
        }
        Ok(())
    }

    /// Starts the real-time schedule: period 0 begins now.
    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        if let Err(e) = self.pacer.start() {
            let message = e.to_string();
            self.shutdown(StopReason::Card(message.clone()));
            return Err(self.error("fmi2ExitInitializationMode", Some(self.t_done), message));
        }
        Ok(())
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        if vrs.len() != values.len() {
            return Err(self.error(
                "fmi2SetReal",
                None,
                format!("{} value references for {} values", vrs.len(), values.len()),
            ));
        }
        let mut disturbance = false;
        for (&r, &v) in vrs.iter().zip(values) {
            let Some((k, var)) = self.slot_of(r) else {
                return Err(self.error(
                    "fmi2SetReal",
                    None,
                    format!("unknown value reference {r}"),
                ));
            };
            if var.causality != Causality::Input {
                return Err(self.error(
                    "fmi2SetReal",
                    None,
                    format!("'{}' is an output and cannot be set", var.name),
                ));
            }
            if !v.is_finite() {
                return Err(self.error(
                    "fmi2SetReal",
                    None,
                    format!("'{}' = {v} is not finite", var.name),
                ));
            }
            self.values[k] = v;
            disturbance |= k == slot::D_PSI || k == slot::D_PHI;
        }
        if disturbance {
            let d = [self.values[slot::D_PSI], self.values[slot::D_PHI]];
            if !self.dev.bus_mut().set_disturbances(d)
                && d != [0.0, 0.0]
                && !self.warned_disturbances
            {
                self.warned_disturbances = true;
                lock(&self.report).disturbances_ignored = true;
                log::warn!(
                    "{}: the scenario's disturbance torques cannot be applied to a physical plant; ignored",
                    self.name
                );
            }
        }
        Ok(())
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        if vrs.len() != values.len() {
            return Err(self.error(
                "fmi2GetReal",
                None,
                format!("{} value references for {} values", vrs.len(), values.len()),
            ));
        }
        for (&r, v) in vrs.iter().zip(values.iter_mut()) {
            let (k, _) = self.slot_of(r).ok_or_else(|| {
                self.error("fmi2GetReal", None, format!("unknown value reference {r}"))
            })?;
            *v = self.values[k];
        }
        Ok(())
    }

    fn set_integer(&mut self, vrs: &[u32], _: &[i32]) -> Result<(), FmuError> {
        no_such("fmi2SetInteger", self, vrs)
    }

    fn get_integer(&mut self, vrs: &[u32], _: &mut [i32]) -> Result<(), FmuError> {
        no_such("fmi2GetInteger", self, vrs)
    }

    fn set_boolean(&mut self, vrs: &[u32], _: &[bool]) -> Result<(), FmuError> {
        no_such("fmi2SetBoolean", self, vrs)
    }

    fn get_boolean(&mut self, vrs: &[u32], _: &mut [bool]) -> Result<(), FmuError> {
        no_such("fmi2GetBoolean", self, vrs)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        if self.stopped {
            return Err(self.error(CARD, Some(t), "the card has been shut down".into()));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(self.error(
                "fmi2DoStep",
                Some(t),
                format!("communication step {h} must be positive"),
            ));
        }
        match self.period(t, h) {
            Ok(()) => {
                self.t_done = t + h;
                self.periods += 1;
                // The heartbeat, with the DAC state a supervisor mirrors for the emulated card.
                supervisor::beat(self.t_done, self.periods, true, &self.written_codes);
                Ok(StepEnd::Completed)
            }
            Err(reason) => {
                let message = reason.to_string();
                self.shutdown(reason);
                // The card stopped the run (a safety check, a card fault): no FMI call failed.
                Err(self.error(CARD, Some(t), message))
            }
        }
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.shutdown(StopReason::Completed);
        Ok(())
    }
}

/// What the adapter's own failures name instead of an FMI call.
const CARD: &str = "MF624 card";

fn no_such<B: CardBackend>(
    call: &'static str,
    p: &Mf624Plant<B>,
    vrs: &[u32],
) -> Result<(), FmuError> {
    match vrs.first() {
        None => Ok(()),
        Some(r) => Err(p.error(
            call,
            None,
            format!("no variable of this type has value reference {r}"),
        )),
    }
}

impl<B: CardBackend> Drop for Mf624Plant<B> {
    fn drop(&mut self) {
        if !self.stopped {
            let why = if std::thread::panicking() {
                "a panic unwound through the control loop"
            } else {
                "the master ended the run before its stop time"
            };
            self.shutdown(StopReason::Aborted(why.into()));
        }
    }
}

#[cfg(test)]
mod tests;
