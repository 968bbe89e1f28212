//! The co-simulation model: units, typed connections, master-side sources, start
//! values; validated as a whole before anything runs, then initialized and stepped at
//! a fixed communication step.
//!
//! The master only talks to units through [`CoSimUnit`], so an FMU, an ME FMU behind
//! the master's solver, or a hardware adapter are stepped alike.
//!
//! Policy on inputs without a driver: an input that keeps a start value (from the model
//! description or set by the user) is left at that value with an info message; one
//! without any start value is a model error.

use crate::graph::Graph;
use crate::results::{CellFormat, Repeats, ResultSink};
use crate::signal::{Interpolation, InterpolationRule, Signal, Source};
use crate::steer::{Change, Ramp, Steering};
use crate::unit::{
    Causality, CoSimUnit, EventSample, EventWatch, FmuError, Initial, StepEnd, VarInfo, VarType,
    Variability, WatchedValues,
};
use std::collections::HashMap;
use std::fmt;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Largest number of output→input sweeps during initialization.
pub const INIT_SWEEPS: usize = 4;

/// Evaluation order of the units in one communication step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// Units step one after another in the configured sequence; each sees the outputs
    /// its predecessors produced in this step.
    GaussSeidel,
    /// All units step from the outputs of the previous communication point.
    Jacobi,
}

impl Order {
    /// The name an experiment file gives it.
    pub fn as_str(self) -> &'static str {
        match self {
            Order::GaussSeidel => "gauss-seidel",
            Order::Jacobi => "jacobi",
        }
    }
}

impl std::str::FromStr for Order {
    type Err = String;
    fn from_str(s: &str) -> Result<Order, String> {
        match s {
            "gauss-seidel" | "gauss_seidel" | "gs" => Ok(Order::GaussSeidel),
            "jacobi" => Ok(Order::Jacobi),
            _ => Err(format!(
                "unknown order '{s}' (expected gauss-seidel or jacobi)"
            )),
        }
    }
}

/// A value given for a start value or parameter, before it meets the variable's type.
#[derive(Debug, Clone, PartialEq)]
pub enum StartValue {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    Text(String),
}

impl StartValue {
    /// The value as the user gave it: text without the quotes `Display` adds.
    pub fn as_given(&self) -> String {
        self.given().to_string()
    }

    /// [`StartValue::as_given`] to write, without a String of its own.
    pub fn given(&self) -> impl fmt::Display + '_ {
        struct Given<'a>(&'a StartValue);
        impl fmt::Display for Given<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                match self.0 {
                    StartValue::Text(t) => f.write_str(t),
                    other => write!(f, "{other}"),
                }
            }
        }
        Given(self)
    }
}

impl fmt::Display for StartValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StartValue::Real(v) => write!(f, "{v}"),
            StartValue::Integer(v) => write!(f, "{v}"),
            StartValue::Boolean(v) => write!(f, "{v}"),
            StartValue::Text(v) => write!(f, "'{v}'"),
        }
    }
}

/// A typed scalar as exchanged with a unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl Value {
    pub fn as_f64(self) -> f64 {
        match self {
            Value::Real(v) => v,
            Value::Integer(v) => v.into(),
            Value::Boolean(v) => f64::from(u8::from(v)),
        }
    }
}

/// A value set on a tunable parameter during the run, from the first communication point at or
/// after `at`.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedSet {
    pub at: f64,
    /// `instance.variable`.
    pub name: String,
    pub value: StartValue,
}

/// A resolved [`TimedSet`]: no name of its own (a run may have many), the unit's model
/// description names the variable when a message needs it.
#[derive(Debug, Clone)]
struct Event {
    at: f64,
    key: VarKey,
    value: Value,
}

/// Everything the master needs to build a [`System`].
pub struct SystemSpec {
    pub units: Vec<Box<dyn CoSimUnit>>,
    /// `(from, to)` as `instance.variable`: an output to an input.
    pub connections: Vec<(String, String)>,
    pub sources: Vec<Source>,
    /// `instance.variable` = value, applied in order (a later one wins).
    pub start_values: Vec<(String, StartValue)>,
    pub order: Order,
    /// Gauss–Seidel sequence by instance name; units not listed follow in declared order.
    pub sequence: Vec<String>,
    /// Columns after `time`: a source name or `instance.variable`.
    pub record: Vec<String>,
    pub tolerance: Option<f64>,
    /// Tunable parameters changed during the run, in time order; shared with the caller's
    /// record of the run, not copied (a run may have many).
    pub events: Arc<[TimedSet]>,
}

/// The model is inconsistent; every problem found is listed.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    pub problems: Vec<String>,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid co-simulation model ({} problem(s)):",
            self.problems.len()
        )?;
        for p in &self.problems {
            write!(f, "\n  - {p}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}

/// Why a run stopped before its stop time.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Fmu(FmuError),
    /// A unit's value, read to be recorded or passed on, is NaN or infinite.
    #[error("variable '{variable}' of instance '{instance}' is {value} at t = {time} s")]
    NonFinite {
        instance: String,
        variable: String,
        value: f64,
        time: f64,
    },
    /// A master-side source's value (interpolated or ramped) is NaN or infinite; `driving`
    /// lists the inputs it feeds, ` (driving a.u, b.u)`, or is empty.
    #[error("source '{name}'{driving} is {value} at t = {time} s")]
    NonFiniteSource {
        name: String,
        driving: String,
        value: f64,
        time: f64,
    },
    #[error("writing results: {0}")]
    Record(#[from] std::io::Error),
    /// The caller stopped the run after the row of `time` (see [`System::run`]).
    #[error("{reason} at t = {time} s")]
    Stopped { reason: String, time: f64 },
}

/// What the master is waiting for, readable from another thread: the watchdog of
/// `--call-timeout` names the unit, the call and the time of a call that does not return.
#[derive(Debug)]
pub struct CallWatch {
    base: std::time::Instant,
    /// When the current call began (ns since `base`, plus 1), 0 while none is under way.
    since: AtomicU64,
    unit: AtomicUsize,
    what: AtomicUsize,
    time_bits: AtomicU64,
}

/// The calls [`CallWatch`] tells apart.
const CALLS: [&str; 5] = [
    "fmi2Set* (its inputs)",
    "fmi2DoStep",
    "fmi2Get* (its outputs)",
    "initialization",
    "fmi2Terminate",
];

impl CallWatch {
    fn new() -> CallWatch {
        CallWatch {
            base: std::time::Instant::now(),
            since: AtomicU64::new(0),
            unit: AtomicUsize::new(0),
            what: AtomicUsize::new(0),
            time_bits: AtomicU64::new(0),
        }
    }

    fn enter(&self, unit: usize, what: usize, t: f64) {
        self.unit.store(unit, Ordering::Relaxed);
        self.what.store(what, Ordering::Relaxed);
        self.time_bits.store(t.to_bits(), Ordering::Relaxed);
        let ns = self.base.elapsed().as_nanos() as u64 + 1;
        self.since.store(ns, Ordering::Release);
    }

    fn leave(&self) {
        self.since.store(0, Ordering::Release);
    }

    /// The call under way for longer than `limit`, if any: (unit, call, simulation time).
    pub fn overdue(&self, limit: std::time::Duration) -> Option<(usize, &'static str, f64)> {
        let since = self.since.load(Ordering::Acquire);
        if since == 0 {
            return None;
        }
        let now = self.base.elapsed().as_nanos() as u64 + 1;
        (now.saturating_sub(since) > limit.as_nanos() as u64).then(|| {
            (
                self.unit.load(Ordering::Relaxed),
                CALLS[self.what.load(Ordering::Relaxed)],
                f64::from_bits(self.time_bits.load(Ordering::Relaxed)),
            )
        })
    }
}

/// What a finished run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStats {
    pub steps: usize,
    pub rows: usize,
    /// Time of the last recorded row.
    pub end_time: f64,
    /// Set when a unit asked to end the simulation before the stop time.
    pub terminated: Option<Termination>,
}

/// A unit's request to end the simulation (FMI `terminateSimulation`): a normal end.
#[derive(Debug, Clone, PartialEq)]
pub struct Termination {
    pub instance: String,
    /// When the unit stopped.
    pub time: f64,
    /// Whether the row of `time` could be recorded: not when the unit stopped inside a
    /// communication step while other units were at other times (the last row is then the
    /// step's start).
    pub recorded: bool,
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "instance '{}' asked to end the simulation at t = {} s (terminateSimulation)",
            self.instance, self.time
        )?;
        if !self.recorded {
            write!(
                f,
                "; that is inside a communication step, so the last row is the step's start"
            )?;
        }
        Ok(())
    }
}

/// The communication points of a run: `whole` steps of `h` from `t0` (t = t0 + i·h, never
/// accumulated), then a shorter `last` step to the stop time when it is not a whole number of
/// steps away.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepPlan {
    pub t0: f64,
    pub h: f64,
    pub whole: usize,
    /// Length of the final partial step, if any.
    pub last: Option<f64>,
}

impl StepPlan {
    /// The plan from `t0` to `stop`; a remainder within rounding of a whole step is none.
    pub fn new(t0: f64, stop: f64, h: f64) -> StepPlan {
        let none = StepPlan {
            t0,
            h,
            whole: 0,
            last: None,
        };
        if !(h > 0.0 && stop > t0 && h.is_finite() && stop.is_finite() && t0.is_finite()) {
            return none;
        }
        let x = (stop - t0) / h;
        let n = x.round();
        if (x - n).abs() <= 1e-9 * x.max(1.0) {
            return StepPlan {
                whole: n as usize,
                ..none
            };
        }
        let whole = x.floor() as usize;
        let rest = stop - (t0 + whole as f64 * h);
        StepPlan {
            whole,
            last: (rest > 0.0).then_some(rest),
            ..none
        }
    }

    /// The plan without its partial last step.
    pub fn whole_steps_only(self) -> StepPlan {
        StepPlan { last: None, ..self }
    }

    /// Number of steps, the partial one included.
    pub fn steps(&self) -> usize {
        self.whole + usize::from(self.last.is_some())
    }

    /// Start time and length of step `i` (`i < steps()`).
    pub fn step(&self, i: usize) -> (f64, f64) {
        let t = self.t0 + i as f64 * self.h;
        match self.last {
            Some(rest) if i == self.whole => (t, rest),
            _ => (t, self.h),
        }
    }

    /// Time of communication point `i` (0 ≤ i ≤ steps()).
    pub fn point(&self, i: usize) -> f64 {
        match self.last {
            Some(rest) if i > self.whole => self.t0 + self.whole as f64 * self.h + rest,
            _ => self.t0 + i as f64 * self.h,
        }
    }

    /// The last communication point.
    pub fn end(&self) -> f64 {
        self.point(self.steps())
    }
}

/// Which family of `fmi2Get*`/`fmi2Set*` calls reaches a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    Real,
    /// Integer and Enumeration variables.
    Integer,
    Boolean,
}

/// One variable of one unit. FMI 2.0 value references are unique per type only (§2.2.7: a
/// Real and a Boolean may both be vr 0), so every table of the master — start values, input
/// drivers, connections, recorded columns — is keyed by all three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VarKey {
    pub unit: usize,
    pub kind: Kind,
    pub vr: u32,
}

/// A resolved variable of one unit, with its name for messages.
#[derive(Debug, Clone)]
struct Port {
    key: VarKey,
    variable: String,
}

impl Port {
    /// The port of `var` of unit `unit`; `None` for String variables, which the master does
    /// not exchange.
    fn of(unit: usize, var: &VarInfo) -> Option<Port> {
        Some(Port {
            key: VarKey {
                unit,
                kind: kind_of(var.ty)?,
                vr: var.vr,
            },
            variable: var.name.clone(),
        })
    }
}

/// A String variable of a unit. Strings travel on a path of their own (they are neither
/// numbers in a row nor Copy values on the stepping path): start values, connections between
/// String variables, and text columns of the results file.
#[derive(Debug, Clone)]
struct TextPort {
    unit: usize,
    vr: u32,
    variable: String,
}

/// A connection between String variables, with the latest value read and the one the
/// inputs see (Jacobi publishes after every unit has stepped).
#[derive(Debug, Clone)]
struct TextLink {
    from: TextPort,
    to: TextPort,
    read: Option<String>,
    value: Option<String>,
}

/// Where an input's value comes from.
#[derive(Debug, Clone, Copy)]
enum Feed {
    Link(usize),
    Source(usize),
}

struct Link {
    from: Port,
    /// Where the step-end readout of the driving unit holds the value.
    slot: Slot,
    value: Option<Value>,
}

#[derive(Debug, Clone, Copy)]
enum Column {
    Source(usize),
    /// Unit and readout slot.
    Probe(usize, Slot),
}

/// Position of a variable in its unit's [`Readout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Slot {
    kind: Kind,
    index: usize,
}

/// Every variable read from one unit after its step (link outputs and recorded columns,
/// each once), with the latest values: one get call per type and step instead of one
/// per variable, and no allocation on the stepping path. A unit's inputs are set only
/// right before its own step, so the values read then are still current when the row
/// of the communication point is recorded.
#[derive(Debug, Clone, Default)]
struct Readout {
    real_vrs: Vec<u32>,
    /// Variable names for the non-finite check's message.
    real_names: Vec<String>,
    reals: Vec<f64>,
    int_vrs: Vec<u32>,
    ints: Vec<i32>,
    bool_vrs: Vec<u32>,
    bools: Vec<bool>,
    /// The slot of each variable read, found in constant time while the system is built.
    slots: HashMap<(Kind, u32), usize>,
}

impl Readout {
    /// The slot of `port`, added on first use.
    fn slot(&mut self, port: &Port) -> Slot {
        let vrs = match port.key.kind {
            Kind::Real => &mut self.real_vrs,
            Kind::Integer => &mut self.int_vrs,
            Kind::Boolean => &mut self.bool_vrs,
        };
        let index = match self.slots.get(&(port.key.kind, port.key.vr)) {
            Some(&i) => i,
            None => {
                self.slots.insert((port.key.kind, port.key.vr), vrs.len());
                vrs.push(port.key.vr);
                match port.key.kind {
                    Kind::Real => {
                        self.real_names.push(port.variable.clone());
                        self.reals.push(f64::NAN);
                    }
                    Kind::Integer => self.ints.push(0),
                    Kind::Boolean => self.bools.push(false),
                }
                vrs.len() - 1
            }
        };
        Slot {
            kind: port.key.kind,
            index,
        }
    }

    fn value(&self, s: Slot) -> Value {
        match s.kind {
            Kind::Real => Value::Real(self.reals[s.index]),
            Kind::Integer => Value::Integer(self.ints[s.index]),
            Kind::Boolean => Value::Boolean(self.bools[s.index]),
        }
    }
}

/// Reusable argument buffers of one unit's set calls. Once every link into the unit carries
/// a value (after initialization) the value references are fixed and only the values change.
#[derive(Debug, Clone, Default)]
struct InputBuffers {
    /// The value-reference lists hold every input, in order: a step only rewrites values.
    complete: bool,
    real_vrs: Vec<u32>,
    reals: Vec<f64>,
    int_vrs: Vec<u32>,
    ints: Vec<i32>,
    bool_vrs: Vec<u32>,
    bools: Vec<bool>,
}

/// A validated co-simulation model, ready to run.
pub struct System {
    units: Vec<Box<dyn CoSimUnit>>,
    sequence: Vec<usize>,
    order: Order,
    links: Vec<Link>,
    sources: Vec<Source>,
    /// Per source: the breakpoint index its last lookup found (times advance in a run).
    source_hints: Vec<usize>,
    /// Per source: the ramp a [`Change::Source`] put in place of its table.
    overrides: Vec<Option<Ramp>>,
    /// Changes asked for during the run ([`System::set_steering`]).
    steering: Option<Box<dyn Steering>>,
    /// The text column that logs each applied change in the next row ([`System::add_change_column`]).
    change_column: Option<usize>,
    /// Per unit: its driven inputs and their feeds.
    inputs: Vec<Vec<(Port, Feed)>>,
    /// Per unit: the links it drives.
    outputs: Vec<Vec<usize>>,
    /// Per unit: what is read after its step.
    readouts: Vec<Readout>,
    /// Per unit: buffers for setting its inputs.
    buffers: Vec<InputBuffers>,
    starts: Vec<(Port, Value)>,
    columns: Vec<Column>,
    /// The row being recorded (`time` first), reused every step.
    row_buf: Vec<f64>,
    column_names: Vec<String>,
    tolerance: Option<f64>,
    /// Set by [`System::watch_calls`].
    watch: Option<Arc<CallWatch>>,
    /// Parameter changes in time order, and the first not yet applied.
    events: Vec<Event>,
    next_event: usize,
    loops: Vec<Vec<String>>,
    text_starts: Vec<(TextPort, String)>,
    text_links: Vec<TextLink>,
    /// Recorded String variables (text columns of the results file) and their names.
    text_columns: Vec<TextPort>,
    text_column_names: Vec<String>,
    /// The latest value of each text column.
    text_values: Vec<String>,
    /// The events inside the current step, with their unit, for the rows either side of each.
    pending_events: Vec<(usize, EventSample)>,
    /// The event row being recorded.
    event_row: Vec<f64>,
}

/// The units in the order of their connections (a unit before those it feeds; the units of a
/// feedback loop in declared order), and the algebraic loops: cycles of connections and direct
/// feedthrough (an output that depends on an input at the same instant, from the model
/// structure's `<Outputs>`; an output it does not describe is assumed to depend on every
/// input, as FMI 2.0 says), each as the variables on it.
fn dependency_order(
    units: &[Box<dyn CoSimUnit>],
    links: &[Link],
    inputs: &[Vec<(Port, Feed)>],
    text_links: &[TextLink],
) -> (Vec<usize>, Vec<Vec<String>>) {
    let mut by_unit = Graph::new(units.len());
    for l in text_links.iter().filter(|l| l.from.unit != l.to.unit) {
        by_unit.edge(l.from.unit, l.to.unit);
    }
    let mut nodes: Vec<(usize, usize)> = Vec::new();
    let mut node = |port: &Port| -> Option<usize> {
        let unit = port.key.unit;
        let var = units[unit]
            .info()
            .variables
            .iter()
            .position(|v| v.name == port.variable)?;
        Some(match nodes.iter().position(|&n| n == (unit, var)) {
            Some(i) => i,
            None => {
                nodes.push((unit, var));
                nodes.len() - 1
            }
        })
    };
    let mut edges = Vec::new();
    for (to, feed) in inputs.iter().flatten() {
        let Feed::Link(l) = *feed else { continue };
        let from = &links[l].from;
        if let (Some(a), Some(b)) = (node(from), node(to)) {
            edges.push((a, b));
        }
        if from.key.unit != to.key.unit {
            by_unit.edge(from.key.unit, to.key.unit);
        }
    }
    let mut vars = Graph::new(nodes.len());
    for &(a, b) in &edges {
        vars.edge(a, b);
    }
    let mut of_unit: Vec<Vec<usize>> = vec![Vec::new(); units.len()];
    for (i, &(u, _)) in nodes.iter().enumerate() {
        of_unit[u].push(i);
    }
    for (u, own) in of_unit.iter().enumerate() {
        let info = units[u].info();
        let is = |n: usize, c: Causality| info.variables[nodes[n].1].causality == c;
        for &i in own.iter().filter(|&&i| is(i, Causality::Input)) {
            for &o in own.iter().filter(|&&o| is(o, Causality::Output)) {
                if info.feeds_through(nodes[i].1, nodes[o].1) {
                    vars.edge(i, o);
                }
            }
        }
    }
    let name = |n: usize| {
        let (u, v) = nodes[n];
        format!(
            "{}.{}",
            units[u].instance_name(),
            units[u].info().variables[v].name
        )
    };
    let loops = vars
        .cycles()
        .into_iter()
        .map(|c| c.into_iter().map(name).collect())
        .collect();
    let order = by_unit.ordered_components().into_iter().flatten().collect();
    (order, loops)
}

/// The call family of a variable type; `None` for String.
pub fn kind_of(ty: VarType) -> Option<Kind> {
    match ty {
        VarType::Real => Some(Kind::Real),
        VarType::Integer | VarType::Enumeration => Some(Kind::Integer),
        VarType::Boolean => Some(Kind::Boolean),
        VarType::String => None,
    }
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "a parameter",
        Causality::CalculatedParameter => "a calculated parameter",
        Causality::Input => "an input",
        Causality::Output => "an output",
        Causality::Local => "a local variable",
        Causality::Independent => "the independent variable",
    }
}

/// Converts a user value to the variable's type, or says why it does not fit.
pub fn convert(var: &VarInfo, full: &str, v: &StartValue) -> Result<Value, String> {
    let bad = || format!("'{full}' is {:?}; {v} does not fit", var.ty);
    match kind_of(var.ty) {
        None => Err(format!(
            "'{full}' is a String variable; only Real, Integer and Boolean are supported"
        )),
        Some(Kind::Real) => match v {
            StartValue::Real(x) if x.is_finite() => in_range(var, full, *x).map(Value::Real),
            StartValue::Integer(i) => in_range(var, full, *i as f64).map(Value::Real),
            StartValue::Text(s) => {
                let x = with_unit(var, full, s.trim())?;
                in_range(var, full, x).map(Value::Real)
            }
            _ => Err(bad()),
        },
        Some(Kind::Integer) => {
            let i = match v {
                StartValue::Integer(i) => Some(*i),
                StartValue::Real(x) if x.fract() == 0.0 && x.abs() < 2.2e9 => Some(*x as i64),
                StartValue::Text(s) => s.trim().parse::<i64>().ok(),
                _ => None,
            };
            // An Enumeration also takes its items' names (`--set controller.mode=pd`).
            let item = match v {
                StartValue::Text(s) if !var.items.is_empty() => var.item(s.trim()),
                _ => None,
            };
            let i = item
                .or_else(|| i.and_then(|i| i32::try_from(i).ok()))
                .ok_or_else(|| match var.items.is_empty() {
                    true => bad(),
                    false => format!("'{full}' is an Enumeration; {v} is none of {}", items(var)),
                })?;
            if !var.items.is_empty() && var.item_name(i).is_none() {
                return Err(format!(
                    "'{full}' is an Enumeration; {i} is none of its items' values: {}",
                    items(var)
                ));
            }
            in_range(var, full, i.into()).map(|_| Value::Integer(i))
        }
        Some(Kind::Boolean) => match v {
            StartValue::Boolean(b) => Ok(Value::Boolean(*b)),
            StartValue::Integer(0) => Ok(Value::Boolean(false)),
            StartValue::Integer(1) => Ok(Value::Boolean(true)),
            StartValue::Text(s) => match s.trim() {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(bad()),
            },
            _ => Err(bad()),
        },
    }
}

/// An Enumeration's items as `name = value`, for messages.
fn items(var: &VarInfo) -> String {
    let all: Vec<String> = var
        .items
        .iter()
        .map(|i| format!("{} = {}", i.name, i.value))
        .collect();
    all.join(", ")
}

/// A Real given as text: a number in the variable's unit, or a number followed by the name of
/// its unit or of one of its display units (`-30deg`, `-30 deg`), read into its unit.
fn with_unit(var: &VarInfo, full: &str, text: &str) -> Result<f64, String> {
    let number = |s: &str| s.trim().parse::<f64>().ok().filter(|x| x.is_finite());
    if let Some(x) = number(text) {
        return Ok(x);
    }
    let unit = var.unit.as_deref();
    let mut names: Vec<&str> = unit.into_iter().collect();
    names.extend(var.display_units.iter().map(|d| d.name.as_str()));
    // The longest name first: "deg/s" is not read as "deg" and a stray "/s".
    names.sort_by_key(|n| std::cmp::Reverse(n.len()));
    for name in names {
        if let Some(x) = text.strip_suffix(name).and_then(number) {
            let read = var.reading(name).map_or(x, |d| d.read(x));
            // A display unit's factor or offset can carry a finite number beyond any.
            return match read.is_finite() {
                true => Ok(read),
                false => Err(format!(
                    "'{full}' = {text} is {read} in {}",
                    unit.unwrap_or("its unit")
                )),
            };
        }
    }
    let known: Vec<&str> = unit
        .into_iter()
        .chain(var.display_units.iter().map(|d| d.name.as_str()))
        .collect();
    Err(if known.is_empty() {
        format!("'{full}' is a Real without a unit; '{text}' is not a number")
    } else {
        format!(
            "'{full}' is a Real in {}; '{text}' is not a number, nor a number followed by {}",
            unit.unwrap_or("(no unit)"),
            known.join(" or ")
        )
    })
}

/// Refuses a value outside the variable's `min`/`max`, naming the range in its unit and in
/// its display unit (start values, and the experiment's tables before a run).
pub fn in_range(var: &VarInfo, full: &str, x: f64) -> Result<f64, String> {
    if var.min.is_none_or(|m| x >= m) && var.max.is_none_or(|m| x <= m) {
        return Ok(x);
    }
    let (lo, hi) = (
        var.min.unwrap_or(f64::NEG_INFINITY),
        var.max.unwrap_or(f64::INFINITY),
    );
    let unit = var
        .unit
        .as_deref()
        .map_or(String::new(), |u| format!(" {u}"));
    let n = crate::unit::number_text;
    let mut msg = format!(
        "'{full}' = {}{unit} is outside its range [{}, {}]{unit}",
        n(x),
        n(lo),
        n(hi)
    );
    if let Some(d) = var.display_unit.as_deref().and_then(|d| var.display(d)) {
        let (a, b) = (d.show(lo), d.show(hi));
        let name = &d.name;
        msg += &format!(
            " ({} {name}, outside [{}, {}] {name})",
            n(d.show(x)),
            n(a.min(b)),
            n(a.max(b))
        );
    }
    Err(msg)
}

/// Whether a signal can drive an input of `kind`: an Integer or Boolean input takes only a held
/// table of whole numbers (0 or 1 for Boolean), so no value is rounded on the way.
fn source_fits(signal: &Signal, kind: Kind) -> Result<(), String> {
    let (name, fits): (&str, fn(f64) -> bool) = match kind {
        Kind::Real => return Ok(()),
        Kind::Integer => ("an Integer", |v| {
            v.fract() == 0.0 && v >= f64::from(i32::MIN) && v <= f64::from(i32::MAX)
        }),
        Kind::Boolean => ("a Boolean", |v| v == 0.0 || v == 1.0),
    };
    if signal.interpolation() == Interpolation::Linear {
        return Err(format!("{name} input cannot be interpolated linearly"));
    }
    match signal.values().iter().find(|&&v| !fits(v)) {
        Some(v) => Err(format!(
            "{v} is not {}",
            if kind == Kind::Boolean {
                "0 or 1 (false or true)"
            } else {
                "a whole number in the Integer range"
            }
        )),
        None => Ok(()),
    }
}

/// A source's value at `t`: its table's, or the ramp a change put in its place from then on.
/// Its breakpoints are finite, but interpolating between two of them (or ramping) can
/// overflow: such a value ends the run here, before it is recorded or set.
#[inline]
fn source_at(src: &Source, hint: &mut usize, ramp: &Option<Ramp>, t: f64) -> Result<f64, RunError> {
    let v = match ramp {
        Some(r) if t >= r.t0 => r.value(t),
        _ => src.signal.value_near(t, hint),
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(non_finite_source(src, v, t))
    }
}

#[cold]
fn non_finite_source(src: &Source, value: f64, time: f64) -> RunError {
    RunError::NonFiniteSource {
        name: src.name.clone(),
        driving: match src.targets.is_empty() {
            true => String::new(),
            false => format!(" (driving {})", src.targets.join(", ")),
        },
        value,
        time,
    }
}

/// A source's value as the type of the input it drives ([`source_fits`] checked it fits).
fn typed(kind: Kind, v: f64) -> Value {
    match kind {
        Kind::Real => Value::Real(v),
        Kind::Integer => Value::Integer(v as i32),
        Kind::Boolean => Value::Boolean(v != 0.0),
    }
}

/// Whether a start value may be set on this variable before initialization.
fn settable(var: &VarInfo) -> bool {
    if var.variability == Variability::Constant {
        return false;
    }
    match var.causality {
        Causality::Parameter | Causality::Input => true,
        _ => matches!(var.initial, Some(Initial::Exact | Initial::Approx)),
    }
}

struct Resolver<'a> {
    units: &'a [Box<dyn CoSimUnit>],
    index: HashMap<String, usize>,
    /// Per unit, its variables by name: a name resolves in constant time, however many a
    /// model or an input file has.
    variables: Vec<HashMap<&'a str, usize>>,
}

impl<'a> Resolver<'a> {
    /// The names of `units`, and the problems with them (see [`validate::index_units`]).
    fn new(units: &'a [Box<dyn CoSimUnit>]) -> (Resolver<'a>, Vec<String>) {
        let (index, problems) = validate::index_units(units);
        let variables = units
            .iter()
            .map(|u| {
                let mut names = HashMap::new();
                for (i, v) in u.info().variables.iter().enumerate() {
                    // The first of a name, as a search from the front finds it.
                    names.entry(v.name.as_str()).or_insert(i);
                }
                names
            })
            .collect();
        let r = Resolver {
            units,
            index,
            variables,
        };
        (r, problems)
    }

    /// Resolves `instance.variable`.
    fn var(&self, full: &str) -> Result<(usize, &VarInfo), String> {
        let Some((inst, name)) = full.split_once('.') else {
            return Err(format!(
                "'{full}' is not of the form instance.variable{}",
                self.owners_hint(full)
            ));
        };
        let Some(&u) = self.index.get(inst) else {
            let mut known: Vec<&str> = self.index.keys().map(String::as_str).collect();
            known.sort_unstable();
            return Err(format!(
                "'{full}': unknown instance '{inst}' (instances: {}){}",
                known.join(", "),
                crate::suggest::did_you_mean(inst, known.iter().copied())
            ));
        };
        let info = self.units[u].info();
        let found = self.variables[u].get(name).map(|&i| &info.variables[i]);
        found.map(|v| (u, v)).ok_or_else(|| {
            format!(
                "'{full}': instance '{inst}' ({}) has no variable '{name}'{}",
                info.model_name,
                crate::suggest::did_you_mean(name, info.variables.iter().map(|v| v.name.as_str()))
            )
        })
    }

    /// `: did you mean a.x, b.x?` for a bare variable name that units have.
    fn owners_hint(&self, name: &str) -> String {
        let mut owners: Vec<String> = self
            .units
            .iter()
            .zip(&self.variables)
            .filter(|(_, vars)| vars.contains_key(name))
            .map(|(u, _)| format!("{}.{name}", u.instance_name()))
            .collect();
        owners.sort_unstable();
        match owners.is_empty() {
            true => String::new(),
            false => format!(": did you mean {}?", owners.join(", ")),
        }
    }

    /// A String variable of the wanted causality.
    fn text_port(&self, full: &str, want: Causality) -> Result<TextPort, String> {
        let (unit, var) = self.var(full)?;
        if var.ty != VarType::String {
            return Err(format!(
                "'{full}' is {:?}; a String connects only to a String",
                var.ty
            ));
        }
        if var.causality != want {
            return Err(format!(
                "'{full}' is {}, not {}",
                causality_name(var.causality),
                causality_name(want)
            ));
        }
        Ok(TextPort {
            unit,
            vr: var.vr,
            variable: var.name.clone(),
        })
    }

    fn port(&self, full: &str, want: Causality, role: &str) -> Result<Port, String> {
        let (unit, var) = self.var(full)?;
        if var.causality != want {
            return Err(format!(
                "'{full}' is {}; {role} must be {}",
                causality_name(var.causality),
                causality_name(want)
            ));
        }
        Port::of(unit, var).ok_or_else(|| {
            format!(
                "'{full}' is a String variable; only Real, Integer and Boolean can be connected"
            )
        })
    }
}

impl System {
    /// Validates the whole model and resolves every name; lists all problems at once.
    pub fn new(spec: SystemSpec) -> Result<System, ModelError> {
        let SystemSpec {
            units,
            connections,
            mut sources,
            start_values,
            order,
            sequence,
            record,
            tolerance,
            events,
        } = spec;
        let (r, mut problems) = Resolver::new(&units);
        let (mut w, found) = r.connect(&connections);
        problems.extend(found);
        problems.extend(r.feed_sources(&mut sources, &mut w));
        problems.extend(w.duplicate_drivers());
        let (
            validate::Starts {
                values: starts,
                texts: text_starts,
            },
            found,
        ) = r.start_values(&start_values);
        problems.extend(found);
        problems.extend(r.undriven_inputs(&w, &starts, &text_starts));
        let (unit_order, loops) = dependency_order(&units, &w.links, &w.inputs, &w.text_links);
        let (seq, found) = r.sequence(&sequence, unit_order);
        problems.extend(found);
        let mut readouts = vec![Readout::default(); units.len()];
        for link in &mut w.links {
            link.slot = readouts[link.from.key.unit].slot(&link.from);
        }
        let (cols, found) = r.columns(&record, &sources, &mut readouts);
        problems.extend(found);
        let (timed, found) = r.events(&events, "the event");
        problems.extend(found);
        let validate::Wiring {
            inputs,
            outputs,
            links,
            text_links,
            ..
        } = w;
        let validate::Columns {
            columns,
            text_columns,
            text_names: text_column_names,
        } = cols;

        if !problems.is_empty() {
            return Err(ModelError { problems });
        }
        Ok(System {
            buffers: vec![InputBuffers::default(); units.len()],
            units,
            sequence: seq,
            order,
            links,
            source_hints: vec![0; sources.len()],
            overrides: vec![None; sources.len()],
            steering: None,
            change_column: None,
            sources,
            inputs,
            outputs,
            readouts,
            starts,
            row_buf: Vec::with_capacity(columns.len() + 1),
            columns,
            column_names: {
                let texts: std::collections::HashSet<&String> = text_column_names.iter().collect();
                record.into_iter().filter(|n| !texts.contains(n)).collect()
            },
            tolerance,
            watch: None,
            events: timed,
            next_event: 0,
            loops,
            text_starts,
            text_links,
            text_values: vec![String::new(); text_columns.len()],
            text_columns,
            text_column_names,
            pending_events: Vec::new(),
            event_row: Vec::new(),
        })
    }

    /// Sets unit `u`'s String inputs from the links that drive them.
    fn feed_texts(&mut self, u: usize, t: f64) -> Result<(), RunError> {
        let (links, unit) = (&self.text_links, &mut self.units[u]);
        for l in links.iter().filter(|l| l.to.unit == u) {
            if let Some(v) = &l.value {
                unit.set_string(&[l.to.vr], &[v.as_str()])
                    .map_err(|e| Self::at(e, t))?;
            }
        }
        Ok(())
    }

    /// Reads unit `u`'s String outputs that links carry and that are recorded.
    fn read_texts(&mut self, u: usize, t: f64) -> Result<(), RunError> {
        if self.text_links.is_empty() && self.text_columns.is_empty() {
            return Ok(());
        }
        let unit = &mut self.units[u];
        let mut one = [String::new()];
        for l in self.text_links.iter_mut().filter(|l| l.from.unit == u) {
            unit.get_string(&[l.from.vr], &mut one)
                .map_err(|e| Self::at(e, t))?;
            l.read = Some(std::mem::take(&mut one[0]));
        }
        for (k, c) in self.text_columns.iter().enumerate() {
            if c.unit == u {
                unit.get_string(&[c.vr], &mut one)
                    .map_err(|e| Self::at(e, t))?;
                self.text_values[k] = std::mem::take(&mut one[0]);
            }
        }
        Ok(())
    }

    /// Makes unit `u`'s freshly read Strings what the inputs they drive see.
    fn publish_texts(&mut self, u: usize) {
        for l in self.text_links.iter_mut().filter(|l| l.from.unit == u) {
            l.value.clone_from(&l.read);
        }
    }

    /// The recorded String variables: text columns of the results file, after the numbers.
    pub fn text_column_names(&self) -> &[String] {
        &self.text_column_names
    }

    /// The algebraic loops among the connections (see `dependency_order`), each as the
    /// `instance.variable`s on it.
    pub fn algebraic_loops(&self) -> &[Vec<String>] {
        &self.loops
    }

    /// Marks every call into a unit from now on, for a watchdog thread.
    pub fn watch_calls(&mut self) -> Arc<CallWatch> {
        self.watch
            .get_or_insert_with(|| Arc::new(CallWatch::new()))
            .clone()
    }

    fn enter(&self, unit: usize, what: usize, t: f64) {
        if let Some(w) = &self.watch {
            w.enter(unit, what, t);
        }
    }

    fn leave(&self) {
        if let Some(w) = &self.watch {
            w.leave();
        }
    }

    /// The instance name of unit `u`.
    pub fn instance(&self, u: usize) -> &str {
        self.units[u].instance_name()
    }

    /// The recorded column names after `time`.
    pub fn column_names(&self) -> &[String] {
        &self.column_names
    }

    /// How each column of [`System::column_names`] is written to a results file: as its
    /// variable's type (a source's column, a signal, as a Real).
    pub fn column_formats(&self) -> Vec<CellFormat> {
        self.columns
            .iter()
            .map(|c| match c {
                Column::Probe(_, slot) => match slot.kind {
                    Kind::Real => CellFormat::Real,
                    Kind::Integer => CellFormat::Integer,
                    Kind::Boolean => CellFormat::Boolean,
                },
                Column::Source(_) => CellFormat::Real,
            })
            .collect()
    }

    /// The instance name of every unit in stepping order.
    pub fn sequence(&self) -> Vec<&str> {
        self.sequence
            .iter()
            .map(|&u| self.units[u].instance_name())
            .collect()
    }

    fn at(err: FmuError, t: f64) -> RunError {
        let mut err = err;
        if err.time.is_none() {
            err.time = Some(t);
        }
        RunError::Fmu(err)
    }

    /// Sets a unit's driven inputs from link caches and sources at time `t` (links not
    /// yet read, during initialization, leave their input alone).
    fn feed(&mut self, u: usize, t: f64) -> Result<(), RunError> {
        let b = &mut self.buffers[u];
        if b.complete {
            let (mut r, mut i, mut k) = (0, 0, 0);
            for (port, feed) in &self.inputs[u] {
                let value = match *feed {
                    Feed::Link(l) => self.links[l].value,
                    Feed::Source(s) => Some(typed(
                        port.key.kind,
                        source_at(
                            &self.sources[s],
                            &mut self.source_hints[s],
                            &self.overrides[s],
                            t,
                        )?,
                    )),
                };
                match value {
                    Some(Value::Real(x)) => (b.reals[r], r) = (x, r + 1),
                    Some(Value::Integer(x)) => (b.ints[i], i) = (x, i + 1),
                    Some(Value::Boolean(x)) => (b.bools[k], k) = (x, k + 1),
                    None => unreachable!("a link that carried a value lost it"),
                }
            }
        } else {
            b.real_vrs.clear();
            b.reals.clear();
            b.int_vrs.clear();
            b.ints.clear();
            b.bool_vrs.clear();
            b.bools.clear();
            b.complete = true;
            for (port, feed) in &self.inputs[u] {
                let value = match *feed {
                    Feed::Link(l) => match self.links[l].value {
                        Some(v) => v,
                        None => {
                            b.complete = false;
                            continue;
                        }
                    },
                    Feed::Source(s) => typed(
                        port.key.kind,
                        source_at(
                            &self.sources[s],
                            &mut self.source_hints[s],
                            &self.overrides[s],
                            t,
                        )?,
                    ),
                };
                match value {
                    Value::Real(x) => {
                        b.real_vrs.push(port.key.vr);
                        b.reals.push(x)
                    }
                    Value::Integer(x) => {
                        b.int_vrs.push(port.key.vr);
                        b.ints.push(x)
                    }
                    Value::Boolean(x) => {
                        b.bool_vrs.push(port.key.vr);
                        b.bools.push(x)
                    }
                }
            }
        }
        let unit = &mut self.units[u];
        if !b.real_vrs.is_empty() {
            unit.set_real(&b.real_vrs, &b.reals)
                .map_err(|e| Self::at(e, t))?;
        }
        if !b.int_vrs.is_empty() {
            unit.set_integer(&b.int_vrs, &b.ints)
                .map_err(|e| Self::at(e, t))?;
        }
        if !b.bool_vrs.is_empty() {
            unit.set_boolean(&b.bool_vrs, &b.bools)
                .map_err(|e| Self::at(e, t))?;
        }
        Ok(())
    }

    /// Reads everything unit `u` shows the others and the results (its [`Readout`]) at
    /// time `t`, checking that Real values are finite.
    fn read_unit(&mut self, u: usize, t: f64) -> Result<(), RunError> {
        let r = &mut self.readouts[u];
        let unit = self.units[u].as_mut();
        if !r.real_vrs.is_empty() {
            unit.get_real(&r.real_vrs, &mut r.reals)
                .map_err(|e| Self::at(e, t))?;
            if let Some(k) = r.reals.iter().position(|x| !x.is_finite()) {
                return Err(RunError::NonFinite {
                    instance: unit.instance_name().to_string(),
                    variable: r.real_names[k].clone(),
                    value: r.reals[k],
                    time: t,
                });
            }
        }
        if !r.int_vrs.is_empty() {
            unit.get_integer(&r.int_vrs, &mut r.ints)
                .map_err(|e| Self::at(e, t))?;
        }
        if !r.bool_vrs.is_empty() {
            unit.get_boolean(&r.bool_vrs, &mut r.bools)
                .map_err(|e| Self::at(e, t))?;
        }
        Ok(())
    }

    /// `instance.variable = value` of each link's output, for messages.
    fn describe_links(&self, links: &[usize]) -> String {
        let mut names: Vec<String> = links
            .iter()
            .map(|&l| {
                let from = &self.links[l].from;
                let value = self.links[l].value.map_or(f64::NAN, Value::as_f64);
                format!(
                    "{}.{} = {value}",
                    self.units[from.key.unit].instance_name(),
                    from.variable
                )
            })
            .collect();
        names.dedup();
        names.join(", ")
    }

    /// Copies unit `u`'s freshly read outputs into the links it drives.
    fn publish(&mut self, u: usize) {
        for &l in &self.outputs[u] {
            let v = self.readouts[u].value(self.links[l].slot);
            self.links[l].value = Some(v);
        }
    }

    /// Reads one typed, finite value.
    fn read(unit: &mut dyn CoSimUnit, port: &Port, t: f64) -> Result<Value, RunError> {
        let v = match port.key.kind {
            Kind::Real => {
                let mut x = [0.0];
                unit.get_real(&[port.key.vr], &mut x)
                    .map_err(|e| Self::at(e, t))?;
                if !x[0].is_finite() {
                    return Err(RunError::NonFinite {
                        instance: unit.instance_name().to_string(),
                        variable: port.variable.clone(),
                        value: x[0],
                        time: t,
                    });
                }
                Value::Real(x[0])
            }
            Kind::Integer => {
                let mut x = [0];
                unit.get_integer(&[port.key.vr], &mut x)
                    .map_err(|e| Self::at(e, t))?;
                Value::Integer(x[0])
            }
            Kind::Boolean => {
                let mut x = [false];
                unit.get_boolean(&[port.key.vr], &mut x)
                    .map_err(|e| Self::at(e, t))?;
                Value::Boolean(x[0])
            }
        };
        Ok(v)
    }

    /// Reads the outputs unit `u` drives, one call each; returns (link, value) pairs. For
    /// initialization only, where recorded variables need not be valid yet.
    fn outputs_of(&mut self, u: usize, t: f64) -> Result<Vec<(usize, Value)>, RunError> {
        let mut out = Vec::with_capacity(self.outputs[u].len());
        for &l in &self.outputs[u] {
            let v = Self::read(self.units[u].as_mut(), &self.links[l].from, t)?;
            out.push((l, v));
        }
        Ok(out)
    }

    /// Records the row of communication point `t` from the sources and the readouts.
    fn record(&mut self, t: f64, sink: &mut ResultSink) -> Result<(), RunError> {
        self.row_buf.clear();
        self.row_buf.push(t);
        for c in &self.columns {
            self.row_buf.push(match *c {
                Column::Source(s) => source_at(
                    &self.sources[s],
                    &mut self.source_hints[s],
                    &self.overrides[s],
                    t,
                )?,
                Column::Probe(u, slot) => self.readouts[u].value(slot).as_f64(),
            });
        }
        if !self.text_values.is_empty() {
            sink.texts.clone_from(&self.text_values);
        }
        sink.record(&self.row_buf)?;
        if let Some(c) = self.change_column {
            self.text_values[c].clear();
        }
        Ok(())
    }

    /// Asks each unit to read its recorded variables and the outputs it drives (its
    /// [`Readout`] and its text columns) either side of each event inside its steps.
    fn watch_events(&mut self, t0: f64) -> Result<(), RunError> {
        for u in 0..self.units.len() {
            let r = &self.readouts[u];
            let watch = EventWatch {
                reals: r.real_vrs.clone(),
                integers: r.int_vrs.clone(),
                booleans: r.bool_vrs.clone(),
                strings: self
                    .text_columns
                    .iter()
                    .filter(|c| c.unit == u)
                    .map(|c| c.vr)
                    .collect(),
            };
            self.units[u]
                .watch_events(&watch)
                .map_err(|e| Self::at(e, t0))?;
        }
        Ok(())
    }

    /// Records the rows either side of each event of the step from `t` (FMPy's rows at
    /// events: the same time twice, the values before and after), in time order, before the
    /// row of `t_end` that ends the step. A communication point's row is not repeated: the row
    /// of `t` holds the values before an event at `t`, the row of `t_end` those after an event
    /// at `t_end` (see [`Repeats`]). The other units' columns are those of the row of `t`.
    /// Returns the rows of their own recorded.
    fn record_events(
        &mut self,
        t: f64,
        t_end: f64,
        h: f64,
        sink: &mut ResultSink,
    ) -> Result<usize, RunError> {
        if self.pending_events.is_empty() {
            return Ok(0);
        }
        let mut events = std::mem::take(&mut self.pending_events);
        // Stable: the events of one unit stay in their order.
        events.sort_by(|a, b| a.1.time.total_cmp(&b.1.time));
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * h + 4.0 * f64::EPSILON * b.abs();
        let mut rows = 0;
        let mut result = Ok(());
        'events: for (u, e) in &events {
            let before = if near(e.time, t) {
                Repeats::Previous
            } else {
                Repeats::Nothing
            };
            let after = if near(e.time, t_end) {
                Repeats::Next
            } else {
                Repeats::Nothing
            };
            for (values, repeats) in [(&e.before, before), (&e.after, after)] {
                match self.record_event_row(*u, e.time, values, repeats, sink) {
                    Ok(own) => rows += usize::from(own),
                    Err(err) => {
                        result = Err(err);
                        break 'events;
                    }
                }
            }
        }
        events.clear();
        self.pending_events = events;
        result.map(|()| rows)
    }

    /// One row at event time `te`: unit `u`'s columns from `values`, the sources at `te`, the
    /// other columns as in the last row.
    fn record_event_row(
        &mut self,
        u: usize,
        te: f64,
        values: &WatchedValues,
        repeats: Repeats,
        sink: &mut ResultSink,
    ) -> Result<bool, RunError> {
        self.event_row.clone_from(&self.row_buf);
        self.event_row[0] = te;
        for (j, c) in self.columns.iter().enumerate() {
            let v = match *c {
                Column::Source(s) => source_at(
                    &self.sources[s],
                    &mut self.source_hints[s],
                    &self.overrides[s],
                    te,
                )?,
                Column::Probe(v, slot) if v == u => {
                    let x = match slot.kind {
                        Kind::Real => values.reals.get(slot.index).copied(),
                        Kind::Integer => values.integers.get(slot.index).map(|&i| f64::from(i)),
                        Kind::Boolean => values
                            .booleans
                            .get(slot.index)
                            .map(|&b| f64::from(u8::from(b))),
                    }
                    .unwrap_or(f64::NAN);
                    if !x.is_finite() {
                        return Err(RunError::NonFinite {
                            instance: self.units[u].instance_name().to_string(),
                            variable: self.column_names[j].clone(),
                            value: x,
                            time: te,
                        });
                    }
                    x
                }
                Column::Probe(..) => continue,
            };
            self.event_row[j + 1] = v;
        }
        // The last row's texts (the change column's entry belongs to the next row).
        let mut texts = sink.texts.clone();
        if let Some(t) = self.change_column.and_then(|c| texts.get_mut(c)) {
            t.clear();
        }
        let mut own = values.strings.iter();
        for (k, c) in self.text_columns.iter().enumerate() {
            if c.unit == u
                && let (Some(s), Some(t)) = (own.next(), texts.get_mut(k))
            {
                t.clone_from(s);
            }
        }
        Ok(sink.record_event(&self.event_row, &texts, repeats)?)
    }

    fn initialize(&mut self, t0: f64, stop: f64) -> Result<(), RunError> {
        let tol = self.tolerance;
        for u in 0..self.units.len() {
            self.enter(u, 3, t0);
            self.units[u]
                .setup_experiment(t0, Some(stop), tol)
                .map_err(|e| Self::at(e, t0))?;
        }
        for (port, value) in &self.starts {
            let (unit, vr) = (&mut self.units[port.key.unit], port.key.vr);
            match *value {
                Value::Real(x) => unit.set_real(&[vr], &[x]),
                Value::Integer(x) => unit.set_integer(&[vr], &[x]),
                Value::Boolean(x) => unit.set_boolean(&[vr], &[x]),
            }
            .map_err(|e| Self::at(e, t0))?;
        }
        for (port, text) in &self.text_starts {
            self.units[port.unit]
                .set_string(&[port.vr], &[text.as_str()])
                .map_err(|e| Self::at(e, t0))?;
        }
        for u in 0..self.units.len() {
            self.enter(u, 3, t0);
            self.units[u]
                .enter_initialization()
                .map_err(|e| Self::at(e, t0))?;
        }
        // Propagate outputs to inputs until nothing changes (algebraic chains settle in
        // as many sweeps as they are long).
        let mut changing = Vec::new();
        for sweep in 0..INIT_SWEEPS {
            changing.clear();
            for k in 0..self.sequence.len() {
                let u = self.sequence[k];
                self.enter(u, 3, t0);
                self.feed(u, t0)?;
                self.feed_texts(u, t0)?;
                if !self.text_links.is_empty() {
                    self.read_texts(u, t0)?;
                    self.publish_texts(u);
                }
                for (l, v) in self.outputs_of(u, t0)? {
                    // The first value a link receives is no change; a different one is.
                    if self.links[l].value.is_some_and(|old| old != v) {
                        changing.push(l);
                    }
                    self.links[l].value = Some(v);
                }
            }
            if changing.is_empty() && sweep > 0 {
                log::debug!("initialization converged after {} sweep(s)", sweep + 1);
                break;
            }
        }
        if !changing.is_empty() {
            log::warn!(
                "initialization did not converge in {INIT_SWEEPS} output-to-input sweeps (an \
                 algebraic loop?); still changing: {}. The run starts from the last values.",
                self.describe_links(&changing)
            );
        }
        for u in 0..self.units.len() {
            self.enter(u, 3, t0);
            self.units[u]
                .exit_initialization()
                .map_err(|e| Self::at(e, t0))?;
        }
        for k in 0..self.sequence.len() {
            let u = self.sequence[k];
            self.enter(u, 3, t0);
            self.read_unit(u, t0)?;
            self.read_texts(u, t0)?;
            self.publish(u);
            self.publish_texts(u);
        }
        self.leave();
        Ok(())
    }

    /// One communication step from `t` to `t_next` = t + h: Gauss–Seidel publishes each
    /// unit's outputs before the next unit is fed; Jacobi feeds every unit from the previous
    /// point's values. Returns the unit that asked to end the simulation and when, if one did:
    /// the other units still complete the step, so the row of `t_next` is whole when the
    /// request falls on it.
    fn step(&mut self, t: f64, h: f64, t_next: f64) -> Result<Option<(usize, f64)>, RunError> {
        self.apply_events(t, h)?;
        let mut stop = None;
        for k in 0..self.sequence.len() {
            let u = self.sequence[k];
            self.enter(u, 0, t);
            self.feed(u, t)?;
            self.feed_texts(u, t)?;
            self.enter(u, 1, t);
            let end = self.units[u].do_step(t, h).map_err(|e| Self::at(e, t))?;
            if let StepEnd::Terminated { time } = end {
                stop.get_or_insert((u, time));
            }
            let read_at = stop
                .filter(|(v, _)| *v == u)
                .map_or(t_next, |(_, time)| time);
            self.enter(u, 2, read_at);
            self.read_unit(u, read_at)?;
            self.read_texts(u, read_at)?;
            self.leave();
            let events = self.units[u].take_events();
            self.pending_events
                .extend(events.into_iter().map(|e| (u, e)));
            if self.order == Order::GaussSeidel {
                self.publish(u);
                self.publish_texts(u);
            }
        }
        if self.order == Order::Jacobi {
            for k in 0..self.sequence.len() {
                self.publish(self.sequence[k]);
                self.publish_texts(self.sequence[k]);
            }
        }
        Ok(stop)
    }

    /// Sets the parameters of every event due at communication point `t` (at or before it,
    /// within a billionth of a step).
    fn apply_events(&mut self, t: f64, h: f64) -> Result<(), RunError> {
        while let Some(e) = self.events.get(self.next_event)
            && e.at <= t + 1e-9 * h
        {
            let (key, value) = (e.key, e.value);
            self.set_now(key, value, t)?;
            self.next_event += 1;
        }
        Ok(())
    }

    /// Sets one checked value now (an event's or a change's).
    fn set_now(&mut self, key: VarKey, value: Value, t: f64) -> Result<(), RunError> {
        let (u, vr) = (key.unit, key.vr);
        if log::log_enabled!(log::Level::Info) {
            let info = self.units[u].info();
            let var = info
                .variables
                .iter()
                .find(|v| v.vr == vr && kind_of(v.ty) == Some(key.kind));
            log::info!(
                "t = {t} s: {}.{} = {}",
                self.units[u].instance_name(),
                var.map_or("?", |v| v.name.as_str()),
                value.as_f64()
            );
        }
        let unit = &mut self.units[u];
        match value {
            Value::Real(x) => unit.set_real(&[vr], &[x]),
            Value::Integer(x) => unit.set_integer(&[vr], &[x]),
            Value::Boolean(x) => unit.set_boolean(&[vr], &[x]),
        }
        .map_err(|err| Self::at(err, t))
    }

    /// Where the run's changes come from (polled at every communication point, before the
    /// step).
    pub fn set_steering(&mut self, steering: Box<dyn Steering>) {
        self.steering = Some(steering);
    }

    /// A text column `name` (after the String variables') in which each row lists the
    /// changes applied at the communication point before it. Call before the sink is made
    /// from [`System::text_column_names`].
    pub fn add_change_column(&mut self, name: &str) {
        if self.change_column.is_none() {
            self.change_column = Some(self.text_values.len());
            self.text_values.push(String::new());
            self.text_column_names.push(name.to_string());
        }
    }

    /// Applies every change the steering has for communication point `t`.
    fn steer(&mut self, t: f64) -> Result<(), RunError> {
        let Some(mut steering) = self.steering.take() else {
            return Ok(());
        };
        let mut result = Ok(());
        while let Some(change) = steering.next(t) {
            match self.apply_change(t, &change) {
                Ok(outcome) => {
                    if let (Ok(text), Some(c)) = (&outcome, self.change_column) {
                        let cell = &mut self.text_values[c];
                        if !cell.is_empty() {
                            cell.push_str("; ");
                        }
                        cell.push_str(&format!("t = {t} s: {text}"));
                    }
                    steering.outcome(t, &change, &outcome);
                }
                Err(e) => {
                    steering.outcome(t, &change, &Err(e.to_string()));
                    result = Err(e);
                    break;
                }
            }
        }
        self.steering = Some(steering);
        result
    }

    /// One change: `Ok(Ok(text))` applied, `Ok(Err(why))` refused (the run goes on), `Err`
    /// when a unit failed to take a checked value.
    fn apply_change(
        &mut self,
        t: f64,
        change: &Change,
    ) -> Result<Result<String, String>, RunError> {
        match change {
            Change::Set { variable, value } => {
                let (r, _) = Resolver::new(&self.units);
                let asked = TimedSet {
                    at: t,
                    name: variable.clone(),
                    value: StartValue::Real(*value),
                };
                let (mut events, problems) = r.events(&[asked], "the change");
                if let Some(why) = problems.into_iter().next() {
                    return Ok(Err(why));
                }
                let Some(e) = events.pop() else {
                    return Ok(Err(format!("'{variable}' did not resolve")));
                };
                self.set_now(e.key, e.value, t)?;
                Ok(Ok(format!("{variable} = {}", e.value.as_f64())))
            }
            Change::Source { name, to, ramp_s } => {
                let Some(s) = self.sources.iter().position(|src| &src.name == name) else {
                    let known: Vec<&str> = self.sources.iter().map(|s| s.name.as_str()).collect();
                    return Ok(Err(format!(
                        "no source '{name}' (sources: {})",
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known.join(", ")
                        }
                    )));
                };
                if !to.is_finite() {
                    return Ok(Err(format!("{name}: the value {to} is not finite")));
                }
                if !(ramp_s.is_finite() && *ramp_s >= 0.0) {
                    return Ok(Err(format!(
                        "{name}: the ramp time {ramp_s} s must be finite and not negative"
                    )));
                }
                // The value must fit every input the source drives, as its table had to.
                for (u, inputs) in self.inputs.iter().enumerate() {
                    for (port, feed) in inputs {
                        if !matches!(feed, Feed::Source(k) if *k == s) {
                            continue;
                        }
                        let info = self.units[u].info();
                        let full = format!("{}.{}", self.units[u].instance_name(), port.variable);
                        let Some(var) = info.variable(&port.variable) else {
                            continue;
                        };
                        // A ramp into an Integer or Boolean input would be rounded on the way.
                        if *ramp_s > 0.0 && var.ty != VarType::Real {
                            return Ok(Err(format!(
                                "{name} drives {full}, which is {:?}: only a step (ramp 0) \
                                 reaches it unrounded",
                                var.ty
                            )));
                        }
                        let value = match var.ty {
                            VarType::Boolean if *to == 0.0 || *to == 1.0 => {
                                StartValue::Boolean(*to == 1.0)
                            }
                            _ => StartValue::Real(*to),
                        };
                        if let Err(why) = convert(var, &full, &value) {
                            return Ok(Err(format!("{name} cannot go to {to}: {why}")));
                        }
                    }
                }
                let from = source_at(
                    &self.sources[s],
                    &mut self.source_hints[s],
                    &self.overrides[s],
                    t,
                )?;
                if *ramp_s > 0.0 && !(to - from).is_finite() {
                    return Ok(Err(format!(
                        "{name}: a ramp from {} to {} overflows; step there (ramp 0)",
                        crate::unit::number_text(from),
                        crate::unit::number_text(*to)
                    )));
                }
                self.overrides[s] = Some(Ramp {
                    t0: t,
                    from,
                    to: *to,
                    ramp_s: *ramp_s,
                });
                Ok(Ok(change.to_string()))
            }
        }
    }

    /// The times of the parameter changes.
    pub fn event_times(&self) -> Vec<f64> {
        self.events.iter().map(|e| e.at).collect()
    }

    /// The plan the units can follow: a partial last step only when every unit can vary its
    /// communication step; otherwise the run ends at the last whole step, which is said once.
    pub fn plan(&self, t0: f64, stop: f64, h: f64) -> StepPlan {
        let plan = StepPlan::new(t0, stop, h);
        let Some(rest) = plan.last else {
            return plan;
        };
        let fixed: Vec<&str> = self
            .units
            .iter()
            .filter(|u| !u.can_vary_step())
            .map(|u| u.instance_name())
            .collect();
        if fixed.is_empty() {
            log::info!(
                "stop time {stop} s is not a whole number of {h} s steps from {t0} s; the last \
                 step is {rest} s long"
            );
            return plan;
        }
        let plan = plan.whole_steps_only();
        log::warn!(
            "stop time {stop} s is not a whole number of {h} s steps from {t0} s, and {} cannot \
             take a shorter last step (fixed communication step); the run ends at {} s",
            fixed
                .iter()
                .map(|n| format!("'{n}'"))
                .collect::<Vec<_>>()
                .join(", "),
            plan.end()
        );
        plan
    }

    /// Runs `plan` (from [`System::plan`]), recording one row at t0 and after every step.
    /// A unit's request to end the simulation ends the run normally, at its time. `progress`
    /// sees the time of every row; its `Break(reason)` stops the run there (a signal, say) as
    /// [`RunError::Stopped`]. Results recorded so far are flushed whatever happens; units are
    /// terminated after a complete run.
    pub fn run(
        &mut self,
        plan: StepPlan,
        sink: &mut ResultSink,
        progress: &mut dyn FnMut(f64) -> ControlFlow<String>,
    ) -> Result<RunStats, RunError> {
        let result = self.run_inner(plan, sink, progress);
        let flushed = sink.flush();
        let stats = result?;
        flushed?;
        Ok(stats)
    }

    fn run_inner(
        &mut self,
        plan: StepPlan,
        sink: &mut ResultSink,
        progress: &mut dyn FnMut(f64) -> ControlFlow<String>,
    ) -> Result<RunStats, RunError> {
        let t0 = plan.t0;
        self.initialize(t0, plan.end())?;
        if sink.takes_event_rows() {
            self.watch_events(t0)?;
        }
        self.record(t0, sink)?;
        let mut stats = RunStats {
            steps: 0,
            rows: 1,
            end_time: t0,
            terminated: None,
        };
        for i in 0..plan.steps() {
            let (t, h) = plan.step(i);
            let t_next = plan.point(i + 1);
            self.steer(t)?;
            let stop = self.step(t, h, t_next)?;
            stats.steps += 1;
            let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * h + 4.0 * f64::EPSILON * b.abs();
            let row_end = match stop {
                Some((_, time)) if !near(time, t_next) => time,
                _ => t_next,
            };
            stats.rows += self.record_events(t, row_end, h, sink)?;
            if let Some((u, time)) = stop {
                // On the communication point, the row is complete; inside the step only a
                // lone unit's row is consistent (the others are at t or t_next); at the step's
                // start the row of t is there already.
                let (on_point, at_start) = (near(time, t_next), near(time, t));
                let recorded = on_point || at_start || self.units.len() == 1;
                if recorded && !at_start {
                    let at = if on_point { t_next } else { time };
                    self.record(at, sink)?;
                    stats.rows += 1;
                    stats.end_time = at;
                }
                stats.terminated = Some(Termination {
                    instance: self.units[u].instance_name().to_string(),
                    time,
                    recorded,
                });
                break;
            }
            self.record(t_next, sink)?;
            stats.rows += 1;
            stats.end_time = t_next;
            if let ControlFlow::Break(reason) = progress(t_next) {
                return Err(RunError::Stopped {
                    reason,
                    time: t_next,
                });
            }
        }
        for u in 0..self.units.len() {
            self.enter(u, 4, stats.end_time);
            self.units[u]
                .terminate()
                .map_err(|e| Self::at(e, stats.end_time))?;
        }
        self.leave();
        Ok(stats)
    }
}

mod validate;

#[cfg(test)]
mod tests;
