//! The experiment file (TOML): FMUs, connections, start values, sources, timing,
//! ordering, recorded columns and the signals metrics are computed on.
//!
//! Every key, its type, default and meaning, with examples the test suite parses and runs:
//! `docs/experiment.md` (`hil-runner/tests/experiment_doc.rs` checks the page against this
//! parser's keys). What decides the timing: the command line, then the file, then the FMUs'
//! default experiment.

use crate::fmi::{DisplayUnit, VarInfo, VarType};
use crate::scenario::{Interpolation, InterpolationRule, Signal, Source};
use cosim::system::{Order, StartValue, TimedSet};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Which interface of an FMU the master instantiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum InterfaceKind {
    /// Co-Simulation: the FMU steps itself.
    #[default]
    Cs,
    /// Model Exchange: the master integrates the FMU's derivatives.
    Me,
}

impl std::str::FromStr for InterfaceKind {
    type Err = String;
    fn from_str(s: &str) -> Result<InterfaceKind, String> {
        match s {
            "cs" => Ok(InterfaceKind::Cs),
            "me" => Ok(InterfaceKind::Me),
            _ => Err(format!("unknown interface '{s}' (expected cs or me)")),
        }
    }
}

/// One FMU instance.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuEntry {
    /// The `.fmu` archive or an unpacked FMU's directory (relative paths: to the experiment
    /// file, once [`Config::load`] has read it).
    pub path: PathBuf,
    /// Which of its interfaces to run.
    #[serde(default)]
    pub interface: InterfaceKind,
}

/// An output → input connection.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConnectionEntry {
    /// The output, `instance.variable`.
    pub from: String,
    /// The input it feeds, `instance.variable`.
    pub to: String,
}

/// A source computed by the master from a table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalEntry {
    /// The source's name: its results column and what axes and `--set` call it.
    pub name: String,
    /// The inputs it drives, `instance.variable` each.
    #[serde(default)]
    pub to: Vec<String>,
    /// Non-decreasing; two equal times make a jump (the later value holds from then on).
    pub times: Vec<f64>,
    /// The value at each of `times`.
    pub values: Vec<f64>,
    /// The unit of `values`: the targets' own unit, one of their display units or an angle
    /// unit (`deg`, `rad`), read into the targets' unit by [`cosim::unit::reading`]; none:
    /// the values are in the targets' unit.
    #[serde(default)]
    pub unit: Option<String>,
    /// How the table is read between its times.
    #[serde(default)]
    pub interpolation: SignalInterpolation,
    /// The input file column the table came from, for messages; none: the experiment's own.
    #[serde(skip)]
    pub origin: Option<TableOrigin>,
}

/// Where a signal's table was read from: an input file's column (each row's line for
/// messages that name a value).
#[derive(Debug, Clone, PartialEq)]
pub struct TableOrigin {
    /// The input file.
    pub file: PathBuf,
    /// The column's header, as written (`psi_ref [deg]`).
    pub column: String,
    /// The line of each value of the table.
    pub lines: std::sync::Arc<[u64]>,
}

impl TableOrigin {
    /// Column `j` of `input`.
    pub fn column_of(input: &cosim::input::InputFile, j: usize) -> TableOrigin {
        let name = &input.names[j];
        TableOrigin {
            file: input.path.clone(),
            column: match &input.units[j] {
                Some(u) => format!("{name} [{u}]"),
                None => name.clone(),
            },
            lines: input.lines.clone(),
        }
    }
}

impl SignalEntry {
    /// Where the table stands, for messages: `input file F: column 'C'` or `signal 'S'`.
    pub fn described(&self) -> String {
        match &self.origin {
            Some(o) => format!("input file {}: column '{}'", o.file.display(), o.column),
            None => format!("signal '{}'", self.name),
        }
    }

    /// Where value `i` of the table stands: its line in the input file, or its index.
    fn value_described(&self, i: usize) -> String {
        let t = cosim::unit::number_text(self.times[i]);
        match self.origin.as_ref().and_then(|o| o.lines.get(i)) {
            Some(line) => format!("{}, line {line} (t = {t} s)", self.described()),
            None => format!("{}, value #{} (t = {t} s)", self.described(), i + 1),
        }
    }

    /// How the table's values are read into the unit of the inputs it drives (`targets`, the
    /// model description of each, where known): one conversion for all of them, or why there
    /// is none (a unit one of them lacks, or targets in different units).
    pub fn reading(&self, targets: &[(&str, Option<&VarInfo>)]) -> Result<DisplayUnit, String> {
        let unit = self.unit.as_deref().unwrap_or("");
        let mut found: Option<(&str, DisplayUnit)> = None;
        let known: Vec<(&str, &VarInfo)> = targets
            .iter()
            .filter_map(|&(name, v)| Some((name, v?)))
            .collect();
        if known.is_empty() {
            return cosim::unit::reading(unit, None).ok_or_else(|| {
                format!(
                    "{}: unit '{unit}' is not known without a variable to go by (deg or rad \
                     are)",
                    self.described()
                )
            });
        }
        for (name, var) in known {
            let d = var.reading(unit).ok_or_else(|| {
                format!(
                    "{}: '{name}' cannot be given in '{unit}': it is {}",
                    self.described(),
                    match var.ty {
                        VarType::Real => format!("a Real in {}", var.units_text()),
                        VarType::Integer => "an Integer, which has no unit".into(),
                        VarType::Enumeration => "an Enumeration, which has no unit".into(),
                        ty => format!("a {ty:?}, which has no unit"),
                    }
                )
            })?;
            match &found {
                Some((first, f)) if (f.factor, f.offset) != (d.factor, d.offset) => {
                    return Err(format!(
                        "{}: '{unit}' reads differently into '{first}' and '{name}' (their \
                         units differ); drive them from signals of their own",
                        self.described()
                    ));
                }
                Some(_) => {}
                None => found = Some((name, d)),
            }
        }
        Ok(found.map(|(_, d)| d).expect("a known target"))
    }
}

/// How a signal's table is read between its breakpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SignalInterpolation {
    /// Piecewise constant.
    #[default]
    Hold,
    /// Piecewise linear between the breakpoints.
    Linear,
    /// Linear when every target is a continuous Real input, else held (input files).
    Auto,
}

/// Tunable parameters set during the run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventEntry {
    /// When \[s\]: the values apply from the first communication point at or after it.
    pub at: f64,
    /// `instance.variable` = value, by name, read straight into start values: an event costs
    /// its names and values, not a table of TOML values (a run may have many).
    #[serde(deserialize_with = "set_values")]
    pub set: Box<[(String, StartValue)]>,
}

/// The most values `[[events]]` may set in one experiment (each `set` entry counts): far
/// beyond a schedule written by hand or generated for a run, and a bound on what a run keeps.
pub const MAX_EVENT_VALUES: usize = 1_000_000;

/// An event's `set` table as start values; a table or an array is refused where it stands.
fn set_values<'de, D>(d: D) -> Result<Box<[(String, StartValue)]>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    struct Value(StartValue);
    impl<'de> Deserialize<'de> for Value {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Value, D::Error> {
            struct Visit;
            impl serde::de::Visitor<'_> for Visit {
                type Value = Value;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("a number, boolean or string")
                }
                fn visit_f64<E>(self, x: f64) -> Result<Value, E> {
                    Ok(Value(StartValue::Real(x)))
                }
                fn visit_i64<E>(self, i: i64) -> Result<Value, E> {
                    Ok(Value(StartValue::Integer(i)))
                }
                fn visit_bool<E>(self, b: bool) -> Result<Value, E> {
                    Ok(Value(StartValue::Boolean(b)))
                }
                fn visit_str<E>(self, t: &str) -> Result<Value, E> {
                    Ok(Value(StartValue::Text(t.to_string())))
                }
            }
            d.deserialize_any(Visit)
        }
    }
    struct Visit;
    impl<'de> serde::de::Visitor<'de> for Visit {
        type Value = Box<[(String, StartValue)]>;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a table of instance.variable = value")
        }
        fn visit_map<M: serde::de::MapAccess<'de>>(
            self,
            mut m: M,
        ) -> Result<Self::Value, M::Error> {
            let mut out = Vec::with_capacity(m.size_hint().unwrap_or(0));
            while let Some((name, Value(v))) = m.next_entry::<String, Value>()? {
                out.push((name, v));
            }
            out.sort_by(|a: &(String, StartValue), b| a.0.cmp(&b.0));
            Ok(out.into_boxed_slice())
        }
    }
    d.deserialize_map(Visit)
}

/// The `[fmus.NAME]` instances in the order `text` declares them (a map keeps them by name).
fn declared_order(text: &str) -> Vec<String> {
    #[derive(Deserialize)]
    struct Spans {
        #[serde(default)]
        fmus: BTreeMap<String, toml::Spanned<toml::Value>>,
    }
    let Ok(spans) = toml::from_str::<Spans>(text) else {
        return Vec::new();
    };
    let mut named: Vec<(usize, String)> = spans
        .fmus
        .into_iter()
        .map(|(name, v)| (v.span().start, name))
        .collect();
    named.sort();
    named.into_iter().map(|(_, name)| name).collect()
}

/// A tracked axis for the metrics.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisEntry {
    /// The axis's name in metrics.json and the figures.
    pub name: String,
    /// The tracked output's column (`plant.psi`).
    pub output: String,
    /// The reference's column (a signal's name, or `instance.variable`).
    pub reference: String,
    /// `"rad"` plots the axis in degrees.
    #[serde(default)]
    pub unit: Option<String>,
    /// Shortest reference segment whose figures count \[s\] (default
    /// `metrics::MIN_SEGMENT_S`); shorter ones are reported as `too_short`.
    #[serde(default)]
    pub min_segment_s: Option<f64>,
}

/// A motor input for the metrics.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorEntry {
    /// The motor's name in metrics.json and the figures.
    pub name: String,
    /// The recorded column of its input (`controller.u1`).
    pub signal: String,
}

/// One labelled value of the experiment's mode variable (`compare` runs each).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeEntry {
    /// The mode's name (`dob`, `pd`): metrics.json's `mode`, `--mode`'s value.
    pub label: String,
    /// The mode variable's value that selects it.
    pub value: i64,
}

/// A whole experiment.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The run's name in metrics.json and the figures' titles (default `custom`).
    #[serde(default = "default_scenario")]
    pub scenario: String,
    /// Label for metrics.json; derived from the mode variable's value when absent.
    #[serde(default)]
    pub mode: Option<String>,
    /// The parameter that selects a mode (`controller.mode`), and its labelled values.
    #[serde(default)]
    pub mode_variable: Option<String>,
    /// The mode variable's labelled values.
    #[serde(default)]
    pub modes: Vec<ModeEntry>,
    /// \[s\]; `--stop` wins, else the first FMU's default experiment.
    #[serde(default)]
    pub stop_time: Option<f64>,
    /// The communication step \[s\]; `--step` wins, else the first FMU's default experiment,
    /// else [`crate::run::DEFAULT_STEP`].
    #[serde(default)]
    pub step: Option<f64>,
    /// \[s\]; else the first FMU's default experiment, else 0.
    #[serde(default)]
    pub start_time: Option<f64>,
    /// Relative tolerance in (0, 1): given to every FMU's setup and to the integrator of
    /// Model Exchange units.
    #[serde(default)]
    pub tolerance: Option<f64>,
    /// `gauss-seidel` (default) or `jacobi`.
    #[serde(default = "default_order")]
    pub order: String,
    /// The Gauss–Seidel order by instance name; instances not listed follow in name order.
    #[serde(default)]
    pub sequence: Vec<String>,
    /// The FMU instances, by instance name.
    pub fmus: BTreeMap<String, FmuEntry>,
    /// The instances in the order the file declares them (empty when the experiment does not
    /// come from a file): the first of them with a default experiment gives the run's timing.
    #[serde(skip)]
    pub declared: Vec<String>,
    /// Output → input connections.
    #[serde(default)]
    pub connections: Vec<ConnectionEntry>,
    /// Start values and parameters by `instance.variable` (`[start]`).
    #[serde(default)]
    pub start: BTreeMap<String, toml::Value>,
    /// Factors on start values by `instance.variable` (`[scale]`): start = factor × (given
    /// or model-description start).
    #[serde(default)]
    pub scale: BTreeMap<String, f64>,
    /// The sources computed by the master.
    #[serde(default)]
    pub signals: Vec<SignalEntry>,
    /// The columns of results.csv (names or glob patterns; `--record` wins); `None`: every
    /// signal and every unit's outputs, as FMPy records.
    #[serde(default)]
    pub record: Option<Vec<String>>,
    /// Drop recorded columns the FMUs lack instead of failing (the built-in loop).
    #[serde(skip)]
    pub record_optional: bool,
    /// Tunable parameters changed during the run, in the file's order.
    #[serde(default)]
    pub events: Vec<EventEntry>,
    /// The tracked axes metrics.json scores.
    #[serde(default)]
    pub axes: Vec<AxisEntry>,
    /// The motor inputs metrics.json scores.
    #[serde(default)]
    pub motors: Vec<MotorEntry>,
    /// Plots of the live view besides one per axis and one of the motors (`[[live]]`).
    #[serde(default)]
    pub live: Vec<LivePlotEntry>,
}

/// One `[[live]]` plot: recorded columns shown together.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LivePlotEntry {
    /// The plot's caption.
    pub title: String,
    /// The recorded columns it shows.
    pub columns: Vec<String>,
}

fn default_scenario() -> String {
    "custom".into()
}

fn default_order() -> String {
    "gauss-seidel".into()
}

/// The experiment file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {path}: {cause}")]
    Read {
        /// The file.
        path: String,
        /// What the system said.
        cause: std::io::Error,
    },
    /// The text is not TOML of an experiment, or fails a check the file alone can tell.
    #[error("{path}: {message}")]
    Parse {
        /// The file (or the name given to [`Config::from_toml`]).
        path: String,
        /// What is wrong, naming the item.
        message: String,
    },
    /// A value cannot be used where it stands (a start value that is a table, a signal
    /// table that does not fit).
    #[error("{0}")]
    Invalid(String),
}

/// Converts a TOML value to a start value; tables and arrays are rejected by name.
pub fn start_value(name: &str, v: &toml::Value) -> Result<StartValue, ConfigError> {
    match v {
        toml::Value::Float(x) => Ok(StartValue::Real(*x)),
        toml::Value::Integer(i) => Ok(StartValue::Integer(*i)),
        toml::Value::Boolean(b) => Ok(StartValue::Boolean(*b)),
        toml::Value::String(s) => Ok(StartValue::Text(s.clone())),
        other => Err(ConfigError::Invalid(format!(
            "start value '{name}' must be a number, boolean or string, not {}",
            other.type_str()
        ))),
    }
}

impl Config {
    /// `instance.variable` of a name: as given when its instance exists, else the variable of
    /// the experiment's one FMU (as FMPy names variables alone); `None` with several FMUs.
    pub fn qualify(&self, name: &str) -> Option<String> {
        if let Some((inst, _)) = name.split_once('.')
            && self.fmus.contains_key(inst)
        {
            return Some(name.to_string());
        }
        let mut instances = self.fmus.keys();
        match (instances.next(), instances.next()) {
            (Some(only), None) => Some(format!("{only}.{name}")),
            _ => None,
        }
    }

    /// Parses a TOML text; `path` only names the file in messages.
    pub fn from_toml(text: &str, path: &str) -> Result<Config, ConfigError> {
        let mut cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        cfg.declared = declared_order(text);
        cfg.check().map_err(|m| ConfigError::Parse {
            path: path.into(),
            message: m,
        })?;
        Ok(cfg)
    }

    /// Reads a file; relative FMU paths are taken relative to its directory.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = cosim::file::read_text(path, cosim::file::SETTINGS_LIMIT).map_err(|cause| {
            ConfigError::Read {
                path: path.display().to_string(),
                cause,
            }
        })?;
        let mut cfg = Config::from_toml(&text, &path.display().to_string())?;
        let base = path.parent().unwrap_or(Path::new("."));
        for fmu in cfg.fmus.values_mut() {
            if fmu.path.is_relative() {
                fmu.path = base.join(&fmu.path);
            }
        }
        Ok(cfg)
    }

    /// Checks what the file alone can tell (times, tolerance, signal tables, names).
    pub fn validate(&self) -> Result<(), String> {
        self.check()
    }

    fn check(&self) -> Result<(), String> {
        if self.fmus.is_empty() {
            return Err("no [fmus] given".into());
        }
        self.order.parse::<Order>()?;
        for (what, v) in [
            ("stop_time", self.stop_time),
            ("step", self.step),
            ("start_time", self.start_time),
        ] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Err(format!("{what} must be finite, got {v}"));
            }
        }
        if let Some(h) = self.step
            && h <= 0.0
        {
            return Err(format!("step must be positive, got {h}"));
        }
        for (name, f) in &self.scale {
            if !f.is_finite() {
                return Err(format!("scale factor of '{name}' must be finite"));
            }
        }
        if let Some(tol) = self.tolerance
            && !(tol.is_finite() && tol > 0.0 && tol < 1.0)
        {
            return Err(format!(
                "tolerance must be a relative tolerance between 0 and 1 (exclusive), got {tol}"
            ));
        }
        let mut names = std::collections::HashSet::new();
        for s in &self.signals {
            if !names.insert(s.name.as_str()) {
                return Err(format!("two signals are named '{}'", s.name));
            }
            self.signal_of(s)?;
        }
        if !self.modes.is_empty() && self.mode_variable.is_none() {
            return Err("[[modes]] need a mode_variable (the parameter that selects them)".into());
        }
        for (i, m) in self.modes.iter().enumerate() {
            if self.modes[..i]
                .iter()
                .any(|o| o.label == m.label || o.value == m.value)
            {
                return Err(format!(
                    "two modes share the label or value of '{}'",
                    m.label
                ));
            }
        }
        let mut values = 0;
        for e in &self.events {
            if !e.at.is_finite() {
                return Err(format!("event time must be finite, got {}", e.at));
            }
            if e.set.is_empty() {
                return Err(format!("the event at {} s sets nothing", e.at));
            }
            values += e.set.len();
        }
        if values > MAX_EVENT_VALUES {
            return Err(format!(
                "[[events]] set {values} values, more than the {MAX_EVENT_VALUES} an experiment \
                 may change during a run"
            ));
        }
        for a in &self.axes {
            if let Some(m) = a.min_segment_s
                && !(m.is_finite() && m >= 0.0)
            {
                return Err(format!(
                    "axis '{}': min_segment_s must be a finite number >= 0, got {m}",
                    a.name
                ));
            }
        }
        Ok(())
    }

    /// A signal's table as given (in its own unit), checked (times, finite values).
    pub(crate) fn signal_of(&self, s: &SignalEntry) -> Result<Signal, String> {
        let interpolation = match s.interpolation {
            SignalInterpolation::Linear => Interpolation::Linear,
            SignalInterpolation::Hold | SignalInterpolation::Auto => Interpolation::Hold,
        };
        Signal::with_jumps(s.times.clone(), s.values.clone())
            .map(|sig| sig.interpolated(interpolation))
            .map_err(|e| format!("signal '{}': {e}", s.name))
    }

    /// The master-side sources without the units' model descriptions: a table's unit can
    /// only be an angle unit then (`deg` read into radians, `rad`).
    pub fn sources(&self) -> Result<Vec<Source>, ConfigError> {
        let (sources, problems) = self.sources_for(&|_| None);
        match problems.is_empty() {
            true => Ok(sources),
            false => Err(ConfigError::Invalid(problems.join("\n"))),
        }
    }

    /// The master-side sources, each table read into the unit of the inputs it drives and
    /// checked against their `min`/`max` (`var` gives an input's model description): what
    /// the run would refuse at its first step is refused before it, once per table, naming
    /// the table (an input file's column and line, or the signal and value) and the range.
    /// The problems come beside the sources, so that a run lists them with the model's own.
    pub fn sources_for<'v>(
        &self,
        var: &dyn Fn(&str) -> Option<&'v VarInfo>,
    ) -> (Vec<Source>, Vec<String>) {
        let mut problems = Vec::new();
        let mut sources = Vec::with_capacity(self.signals.len());
        for s in &self.signals {
            let signal = match self.signal_of(s) {
                Ok(signal) => signal,
                Err(e) => {
                    problems.push(e);
                    continue;
                }
            };
            let targets: Vec<(&str, Option<&VarInfo>)> =
                s.to.iter().map(|t| (t.as_str(), var(t))).collect();
            let signal = match s.reading(&targets) {
                Ok(d) => {
                    let read = match (d.factor, d.offset) == (1.0, 0.0) {
                        true => signal,
                        false => signal.mapped(|v| d.read(v)),
                    };
                    problems.extend(out_of_range(s, &read, &d, &targets));
                    read
                }
                Err(e) => {
                    problems.push(e);
                    signal
                }
            };
            sources.push(Source {
                name: s.name.clone(),
                signal,
                targets: s.to.clone(),
                rule: if s.interpolation == SignalInterpolation::Auto {
                    InterpolationRule::ByTarget
                } else {
                    InterpolationRule::Given
                },
            });
        }
        (sources, problems)
    }

    /// The start values, in file order.
    pub fn start_values(&self) -> Result<Vec<(String, StartValue)>, ConfigError> {
        self.start
            .iter()
            .map(|(k, v)| Ok((k.clone(), start_value(k, v)?)))
            .collect()
    }

    /// The parameter changes in time order (file order among equal times).
    pub fn events(&self) -> Vec<TimedSet> {
        let mut out = Vec::with_capacity(self.events.iter().map(|e| e.set.len()).sum());
        for e in &self.events {
            for (name, value) in &e.set {
                out.push(TimedSet {
                    at: e.at,
                    name: name.clone(),
                    value: value.clone(),
                });
            }
        }
        out.sort_by(|a, b| a.at.total_cmp(&b.at));
        out
    }

    /// The label of a value of the mode variable.
    pub fn mode_label(&self, value: i64) -> Option<&str> {
        self.modes
            .iter()
            .find(|m| m.value == value)
            .map(|m| m.label.as_str())
    }

    /// Selects a mode by its label, for the runs of `compare`.
    pub fn select_mode(&mut self, mode: &ModeEntry) -> Result<(), String> {
        let variable = self
            .mode_variable
            .clone()
            .ok_or("the experiment names no mode_variable")?;
        self.start
            .insert(variable, toml::Value::Integer(mode.value));
        self.mode = Some(mode.label.clone());
        Ok(())
    }

    /// Whether this is the built-in CE 150 loop (whose figures are the paper's), not an
    /// experiment from a file.
    pub fn is_built_in(&self) -> bool {
        self.record_optional
    }

    /// The evaluation order.
    pub fn order(&self) -> Order {
        self.order.parse().unwrap_or(Order::GaussSeidel)
    }
}

/// The first value of a table (read into its targets' unit by `reading`) that a target cannot
/// take: not finite once converted, or outside the target's range, which is named in the unit
/// the table is given in and in the target's own. Between breakpoints a table is held or
/// interpolated, so it stays within the range of its breakpoints.
fn out_of_range(
    s: &SignalEntry,
    read: &Signal,
    reading: &DisplayUnit,
    targets: &[(&str, Option<&VarInfo>)],
) -> Option<String> {
    let n = cosim::unit::number_text;
    let unit = s.unit.as_deref().unwrap_or_default();
    let values = read.values();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Some(format!(
            "{}: {} {unit} is {} in the inputs' unit",
            s.value_described(i),
            n(s.values[i]),
            values[i]
        ));
    }
    for &(name, var) in targets {
        let Some(var) = var.filter(|v| v.min.is_some() || v.max.is_some()) else {
            continue;
        };
        let Some(i) = values
            .iter()
            .position(|&v| cosim::system::in_range(var, name, v).is_err())
        else {
            continue;
        };
        let own = var.unit.as_deref().unwrap_or_default();
        // In the variable's unit the start values' message says it (with the display unit).
        if unit.is_empty() || unit == own {
            let e = cosim::system::in_range(var, name, values[i]).unwrap_err();
            return Some(format!("{}: {e}", s.value_described(i)));
        }
        let (lo, hi) = (
            var.min.unwrap_or(f64::NEG_INFINITY),
            var.max.unwrap_or(f64::INFINITY),
        );
        let (a, b) = (reading.show(lo), reading.show(hi));
        let own = match own {
            "" => String::new(),
            u => format!(" {u}"),
        };
        return Some(format!(
            "{}: '{name}' = {} {unit} is outside its range [{}, {}] {unit} ([{}, {}]{own})",
            s.value_described(i),
            n(s.values[i]),
            n(a.min(b)),
            n(a.max(b)),
            n(lo),
            n(hi)
        ));
    }
    None
}

/// Parses `instance.var=value` of `--set`: numbers, `true`/`false`, else text.
pub fn parse_set(arg: &str) -> Result<(String, StartValue), String> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| format!("--set '{arg}': expected instance.variable=value"))?;
    let (name, value) = (name.trim(), value.trim());
    if name.is_empty() {
        return Err(format!("--set '{arg}': expected instance.variable=value"));
    }
    let v = if let Ok(i) = value.parse::<i64>() {
        StartValue::Integer(i)
    } else if let Ok(x) = value.parse::<f64>() {
        StartValue::Real(x)
    } else if value == "true" || value == "false" {
        StartValue::Boolean(value == "true")
    } else {
        StartValue::Text(value.to_string())
    };
    Ok((name.to_string(), v))
}

#[cfg(test)]
mod tests {
    use super::*;

    const FULL: &str = r#"
scenario = "demo"
stop_time = 2.5
step = 0.01
order = "jacobi"
sequence = ["b", "a"]
record = ["ref", "a.y"]

[fmus.a]
path = "a.fmu"
[fmus.b]
path = "/abs/b.fmu"
interface = "me"

[[connections]]
from = "a.y"
to = "b.u"

[start]
"a.k" = 2
"a.gain" = 0.5
"a.on" = true
"b.name" = "x"

[scale]
"b.m" = 1.3

[[signals]]
name = "ref"
to = ["a.r"]
times = [0, 1]
values = [0, 90]
unit = "deg"

[[axes]]
name = "y"
output = "a.y"
reference = "ref"
"#;

    #[test]
    fn parses_every_section() {
        let c = Config::from_toml(FULL, "demo.toml").unwrap();
        assert_eq!(c.scenario, "demo");
        assert_eq!((c.stop_time, c.step), (Some(2.5), Some(0.01)));
        assert_eq!(c.order(), Order::Jacobi);
        assert_eq!(c.sequence, vec!["b", "a"]);
        assert_eq!(c.fmus["a"].interface, InterfaceKind::Cs);
        assert_eq!(c.fmus["b"].interface, InterfaceKind::Me);
        assert_eq!(
            c.connections[0],
            ConnectionEntry {
                from: "a.y".into(),
                to: "b.u".into()
            }
        );
        let starts = c.start_values().unwrap();
        assert!(starts.contains(&("a.k".into(), StartValue::Integer(2))));
        assert!(starts.contains(&("a.gain".into(), StartValue::Real(0.5))));
        assert!(starts.contains(&("a.on".into(), StartValue::Boolean(true))));
        assert!(starts.contains(&("b.name".into(), StartValue::Text("x".into()))));
        assert_eq!(c.scale["b.m"], 1.3);
        let src = c.sources().unwrap();
        assert_eq!(src[0].targets, vec!["a.r"]);
        assert!((src[0].signal.value(1.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(
            c.record.as_deref(),
            Some(&["ref".to_string(), "a.y".to_string()][..])
        );
        assert_eq!(c.axes[0].output, "a.y");
    }

    #[test]
    fn relative_fmu_paths_follow_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("exp.toml");
        std::fs::write(&path, FULL).unwrap();
        let c = Config::load(&path).unwrap();
        assert_eq!(c.fmus["a"].path, dir.path().join("a.fmu"));
        assert_eq!(c.fmus["b"].path, PathBuf::from("/abs/b.fmu"));
    }

    #[test]
    fn errors_name_the_file_and_item() {
        let e = Config::from_toml("stop_time = 1.0\n[fmus]\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.toml") && e.contains("no [fmus]"), "{e}");
        let e = Config::from_toml("order = \"sideways\"\n[fmus.a]\npath = \"a\"\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sideways"), "{e}");
        let e = Config::from_toml(
            "[fmus.a]\npath = \"a\"\n[[signals]]\nname = \"r\"\ntimes = [1, 0]\nvalues = [0, 1]\n",
            "x.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("signal 'r'") && e.contains("must not decrease"),
            "{e}"
        );
        let e = Config::from_toml("[fmus.a]\npath = \"a\"\ntypo = 1\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("typo"), "{e}");
        let e = Config::from_toml("step = -1.0\n[fmus.a]\npath = \"a\"\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("step must be positive"), "{e}");
        for tol in ["nan", "0.0", "10.0", "-1e-6", "inf"] {
            let e = Config::from_toml(
                &format!("tolerance = {tol}\n[fmus.a]\npath = \"a\"\n"),
                "x.toml",
            )
            .unwrap_err()
            .to_string();
            assert!(
                e.contains("tolerance must be a relative tolerance"),
                "{tol}: {e}"
            );
        }
        let twice = "[fmus.a]\npath = \"a\"\n[[signals]]\nname = \"r\"\ntimes = [0]\nvalues = [1]\n\
                     [[signals]]\nname = \"r\"\ntimes = [0]\nvalues = [2]\n";
        let e = Config::from_toml(twice, "x.toml").unwrap_err().to_string();
        assert!(
            e.contains("x.toml") && e.contains("two signals are named 'r'"),
            "{e}"
        );
        let e = Config::load(Path::new("/nonexistent/exp.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/exp.toml"), "{e}");
        let c = Config::from_toml(
            "[fmus.a]\npath = \"a\"\n[start]\n\"a.t\" = [1, 2]\n",
            "x.toml",
        )
        .unwrap();
        assert!(
            c.start_values()
                .unwrap_err()
                .to_string()
                .contains("'a.t' must be")
        );
    }

    #[test]
    fn event_values_are_start_values_and_their_count_is_bounded() {
        let text = "[fmus.a]\npath = \"a\"\n[[events]]\nat = 1.0\n\
                    set = { \"a.k\" = 2, \"a.g\" = 0.5, \"a.on\" = true, \"a.t\" = \"30 deg\" }\n";
        let mut c = Config::from_toml(text, "x.toml").unwrap();
        // By name, as the variables of one event are applied.
        let want = [
            ("a.g", StartValue::Real(0.5)),
            ("a.k", StartValue::Integer(2)),
            ("a.on", StartValue::Boolean(true)),
            ("a.t", StartValue::Text("30 deg".into())),
        ];
        let events = c.events();
        assert_eq!(events.len(), 4);
        for (e, (name, value)) in events.iter().zip(want) {
            assert_eq!((e.at, e.name.as_str(), &e.value), (1.0, name, &value));
        }
        let e = Config::from_toml(&text.replace("= 2,", "= [2],"), "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.toml") && e.contains("expected a number, boolean or string"),
            "{e}"
        );
        // The most a run takes, and one more.
        let set = vec![(String::new(), StartValue::Real(0.0)); MAX_EVENT_VALUES - 4];
        c.events.push(EventEntry {
            at: 2.0,
            set: set.into_boxed_slice(),
        });
        assert_eq!(c.validate(), Ok(()));
        c.events[0].set = c.events[0].set.iter().cloned().cycle().take(5).collect();
        assert_eq!(
            c.validate().unwrap_err(),
            format!(
                "[[events]] set {} values, more than the {MAX_EVENT_VALUES} an experiment may \
                 change during a run",
                MAX_EVENT_VALUES + 1
            )
        );
    }

    #[test]
    fn set_arguments() {
        assert_eq!(
            parse_set("controller.mode=2").unwrap(),
            ("controller.mode".into(), StartValue::Integer(2))
        );
        assert_eq!(
            parse_set("plant.a_psi = 0.006").unwrap(),
            ("plant.a_psi".into(), StartValue::Real(0.006))
        );
        assert_eq!(
            parse_set("a.b=true").unwrap(),
            ("a.b".into(), StartValue::Boolean(true))
        );
        assert_eq!(
            parse_set("a.b=hello").unwrap(),
            ("a.b".into(), StartValue::Text("hello".into()))
        );
        assert!(
            parse_set("a.b")
                .unwrap_err()
                .contains("expected instance.variable=value")
        );
        // A bare name is taken: with one FMU it is that FMU's variable (Config::qualify).
        assert_eq!(
            parse_set("mode=2").unwrap(),
            ("mode".into(), StartValue::Integer(2))
        );
        assert!(parse_set("=2").is_err());
    }

    /// `a.r`: a Real input in rad (display unit deg) within ±45°; `a.m`: one in m, unbounded;
    /// `a.d`: one in deg.
    fn angle_inputs() -> Vec<(String, VarInfo)> {
        use cosim::testing::var;
        use cosim::unit::{Causality, DisplayUnit};
        let mut r = var("r", 0, VarType::Real, Causality::Input, Some("0"));
        r.unit = Some("rad".into());
        r.display_unit = Some("deg".into());
        r.display_units = vec![DisplayUnit {
            name: "deg".into(),
            factor: 57.29577951308232,
            offset: 0.0,
        }];
        (r.min, r.max) = (
            Some(-std::f64::consts::FRAC_PI_4),
            Some(std::f64::consts::FRAC_PI_4),
        );
        let mut m = var("m", 1, VarType::Real, Causality::Input, Some("0"));
        m.unit = Some("m".into());
        let mut d = var("d", 2, VarType::Real, Causality::Input, Some("0"));
        d.unit = Some("deg".into());
        vec![("a.r".into(), r), ("a.m".into(), m), ("a.d".into(), d)]
    }

    fn signal(to: &[&str], values: &[f64], unit: Option<&str>) -> Config {
        let mut c = Config::from_toml("[fmus.a]\npath = \"a.fmu\"\n", "t").unwrap();
        c.signals.push(SignalEntry {
            name: "ref".into(),
            to: to.iter().map(|t| t.to_string()).collect(),
            times: (0..values.len()).map(|i| i as f64).collect(),
            values: values.to_vec(),
            unit: unit.map(String::from),
            interpolation: SignalInterpolation::Hold,
            origin: None,
        });
        c
    }

    #[test]
    fn a_table_is_read_into_its_targets_unit_and_refused_outside_their_range() {
        let vars = angle_inputs();
        let lookup = |full: &str| vars.iter().find(|(n, _)| n == full).map(|(_, v)| v);
        let run = |c: &Config| c.sources_for(&lookup);
        // -20° and 10° through a.r's display unit: the same numbers as Rust's own radians.
        let (src, problems) = run(&signal(&["a.r"], &[-20.0, 10.0], Some("deg")));
        assert_eq!(problems, Vec::<String>::new());
        assert_eq!(
            src[0].signal.values(),
            [-20f64.to_radians(), 10f64.to_radians()]
        );
        // Into a variable in degrees, degrees are read as they are and radians converted.
        let (src, _) = run(&signal(&["a.d"], &[std::f64::consts::PI], Some("rad")));
        assert!((src[0].signal.values()[0] - 180.0).abs() < 1e-12);
        // The first value out of range, once, with its index, time and the range in both units.
        let (_, problems) = run(&signal(&["a.r"], &[-20.0, 60.0, 70.0], Some("deg")));
        assert_eq!(
            problems,
            [
                "signal 'ref', value #2 (t = 1 s): 'a.r' = 60 deg is outside its range [-45, 45] \
              deg ([-0.7853981633974483, 0.7853981633974483] rad)"
            ]
        );
        // Without a unit the table is in the variable's: 2 is 2 rad.
        let (_, problems) = run(&signal(&["a.r"], &[2.0], None));
        assert!(problems[0].starts_with("signal 'ref', value #1 (t = 0 s): 'a.r' = 2 rad"));
        for (to, unit, want) in [
            (
                &["a.r"][..],
                "mm",
                "signal 'ref': 'a.r' cannot be given in 'mm': it is a Real in \
                              rad (or deg)",
            ),
            (
                &["a.m"][..],
                "deg",
                "signal 'ref': 'a.m' cannot be given in 'deg': it is a Real \
                               in m",
            ),
            (
                &["a.r", "a.d"][..],
                "deg",
                "signal 'ref': 'deg' reads differently into 'a.r' and \
                                      'a.d' (their units differ)",
            ),
        ] {
            let (_, problems) = run(&signal(to, &[1.0], Some(unit)));
            assert!(
                problems.len() == 1 && problems[0].starts_with(want),
                "{problems:?}"
            );
        }
        // Without model descriptions only the angle units are known.
        let c = signal(&["a.r"], &[90.0], Some("deg"));
        assert_eq!(
            c.sources().unwrap()[0].signal.values(),
            [std::f64::consts::FRAC_PI_2]
        );
        let e = signal(&["a.r"], &[1.0], Some("mm"))
            .sources()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unit 'mm' is not known without a variable to go by"),
            "{e}"
        );
    }

    #[test]
    fn an_input_files_column_is_named_by_file_column_and_line() {
        use std::io::Write;
        let vars = angle_inputs();
        let lookup = |full: &str| vars.iter().find(|(n, _)| n == full).map(|(_, v)| v);
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(b"time,ref,a.m [m]\n0,-20,1\n1,-20,1\n5,50,2\n")
            .unwrap();
        let input = crate::input::InputFile::read(f.path()).unwrap();
        let mut c = signal(&["a.r"], &[0.0], Some("deg"));
        c.apply_input(&input).unwrap();
        // `ref` keeps its unit (deg): 50° is out of range; `a.m [m]` is in range.
        let (_, problems) = c.sources_for(&lookup);
        let file = f.path().display();
        assert_eq!(
            problems,
            [format!(
                "input file {file}: column 'ref', line 4 (t = 5 s): 'a.r' = 50 deg is outside \
                 its range [-45, 45] deg ([-0.7853981633974483, 0.7853981633974483] rad)"
            )]
        );
        // A header's unit wins over the signal's.
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(b"time,ref [rad]\n0,0.5\n").unwrap();
        let mut c = signal(&["a.r"], &[0.0], Some("deg"));
        c.apply_input(&crate::input::InputFile::read(f.path()).unwrap())
            .unwrap();
        let (src, problems) = c.sources_for(&lookup);
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(src[0].signal.values(), [0.5]);
    }

    #[test]
    fn a_bare_name_is_the_variable_of_the_one_fmu() {
        let one = Config::from_toml("[fmus.ball]\npath = \"b.fmu\"\n", "t").unwrap();
        assert_eq!(one.qualify("h").as_deref(), Some("ball.h"));
        assert_eq!(one.qualify("ball.h").as_deref(), Some("ball.h"));
        // A variable whose name has a dot (a Modelica component's): still the one FMU's.
        assert_eq!(one.qualify("spring.s").as_deref(), Some("ball.spring.s"));
        let two = Config::from_toml(
            "[fmus.a]\npath = \"a.fmu\"\n[fmus.b]\npath = \"b.fmu\"\n",
            "t",
        )
        .unwrap();
        assert_eq!(two.qualify("h"), None);
        assert_eq!(two.qualify("b.h").as_deref(), Some("b.h"));
    }
}
