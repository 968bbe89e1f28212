//! SSP 1.0 (System Structure and Parameterization): a system of FMUs read from an `.ssp`
//! package (or a bare `.ssd` file beside its resources) into an experiment, and any experiment
//! written out as one, so the same system runs here, in OMSimulator and in FMPy.
//!
//! Read: the root `<System>` with its FMU components (`implementation` CoSimulation or
//! ModelExchange; `any` is Co-Simulation where the FMU has it, else Model Exchange), their connectors, component-to-component connections, parameter bindings
//! (inline `<ParameterValues>` or `.ssv` files, at component and system level, the system's
//! applied last), and `<DefaultExperiment>`. A system input connector is driven by a signal
//! table: a column of that name in `--input`, or in the package's `resources/signals.csv` (an
//! FMPy input file, as this program exports it); every component output connector, and the
//! variable connected to a system output connector, is recorded. What would change numbers if ignored — transformations on
//! connections, parameter mappings, nested systems, other component types — is refused by
//! name, with the file and line.
//!
//! Reading is bounded: the SSD and each `.ssv` file at most [`cosim::file::SETTINGS_LIMIT`],
//! all parameter files read together at most [`PARAMETER_FILES_LIMIT`], a document at most
//! [`xml::MAX_ELEMENTS`] elements; a root element outside its SSP 1.0 namespace is refused. A
//! stop signal while a package is read ends the reading with an error, its folder removed.

pub mod export;
pub mod xml;

use crate::config::SignalInterpolation;
use crate::config::{
    AxisEntry, Config, ConnectionEntry, FmuEntry, InterfaceKind, LivePlotEntry, ModeEntry,
    MotorEntry, SignalEntry,
};
use crate::input::InputFile;
use cosim::file::{SETTINGS_LIMIT, human_bytes};
use cosim::system::StartValue;
use realtime::signals;
use std::cell::Cell;
use std::collections::{BTreeMap, HashMap};
use std::path::{Component as PathPart, Path, PathBuf};
use xml::Node;

/// The package's structure file.
pub const SSD: &str = "SystemStructure.ssd";
/// Where this program keeps an exported system's signal tables (an FMPy input file).
pub const SIGNALS_CSV: &str = "resources/signals.csv";
/// Annotation type of the settings SSP 1.0 has no place for, on `<ssd:DefaultExperiment>`:
/// one `<Experiment>` element in the namespace `urn:` + this, with the attributes `step`,
/// `order`, `sequence`, `tolerance`, `outputInterval`, `mode` and `modeVariable`, and the
/// children `<Recorded>` (the experiment's recorded columns), `<ResultColumns>` (`--record`:
/// the columns of results.csv), each a list of `<Column name>`; `<Mode label value>`,
/// `<Axis name output reference unit minSegment>`, `<Motor name signal>`, `<LivePlot
/// title>` with its `<Column name>`s, and `<Signal name>` with its `<Target name>`s (the
/// signals of a package without system connectors). The README's SSP section documents it.
pub const ANNOTATION: &str = "org.ce150-fmi.experiment";

/// The SSP 1.0 namespaces of the files read and written (the standard's schemas' target
/// namespaces).
pub mod ns {
    /// `ssd:`, the system structure description.
    pub const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
    /// `ssc:`, the elements the other formats share (connector types, annotations).
    pub const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
    /// `ssv:`, parameter values.
    pub const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
}

/// The most the parameter files a package binds may hold together, a file bound N times
/// counted N times: the work of reading them is bounded whatever the SSD repeats.
pub const PARAMETER_FILES_LIMIT: u64 = 4 * SETTINGS_LIMIT;

/// An experiment read from an SSP, with the folder its FMUs were extracted to.
#[derive(Debug)]
pub struct Imported {
    /// The experiment the SSD describes.
    pub config: Config,
    /// The columns of results.csv the package names (`--record` when it was written).
    pub columns: Option<Vec<String>>,
    /// The interval of results.csv's rows \[s\] the package names.
    pub output_interval: Option<f64>,
    /// The extracted package (None for a bare `.ssd`): the FMU paths point into it, so it must
    /// live as long as the run.
    pub dir: Option<tempfile::TempDir>,
}

/// A connector of the system or of a component.
#[derive(Debug, Clone)]
struct Connector {
    kind: String,
    line: usize,
}

/// Reads `path`: an `.ssp` package, or an `.ssd` file whose sources are relative to its
/// folder. Columns of `input` named after system input connectors drive them.
pub fn import(path: &Path, input: Option<&InputFile>) -> Result<Imported, String> {
    let shown = path.display().to_string();
    // A stop signal ends the reading, not the process: the extracted folder is removed.
    let imported = {
        let _catching = signals::Catching::start()
            .map_err(|e| format!("{shown}: cannot install the stop-signal handler: {e}"))?;
        read(path, &shown, input)
    }?;
    // One that came as the handler was restored.
    not_stopped(&shown)?;
    Ok(imported)
}

/// An error once a stop signal was received.
fn not_stopped(shown: &str) -> Result<(), String> {
    match signals::pending() {
        Some(sig) => Err(format!(
            "{shown}: reading stopped by {}",
            signals::name(sig)
        )),
        None => Ok(()),
    }
}

/// The text of an SSD or SSV file, at most [`SETTINGS_LIMIT`] bytes.
fn read_text(path: &Path) -> Result<String, std::io::Error> {
    cosim::file::read_text(path, SETTINGS_LIMIT)
}

fn read(path: &Path, shown: &str, input: Option<&InputFile>) -> Result<Imported, String> {
    let is_ssd = path.extension().is_some_and(|e| e == "ssd");
    let (dir, base, ssd_path) = if is_ssd {
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        (None, base, path.to_path_buf())
    } else {
        if !path.is_file() {
            return Err(format!("{shown}: no such SSP file"));
        }
        let keep = |name: &str| name == SSD || name.starts_with("resources/");
        let dir = fmi_import::unpack_archive(path, &keep, "ssp-").map_err(|e| match e {
            fmi_import::ImportError::CorruptArchive { reason, .. } => {
                format!("{shown} is not a valid SSP archive (zip): {reason}")
            }
            other => format!("{shown}: {other}"),
        })?;
        let base = dir.path().to_path_buf();
        let ssd = base.join(SSD);
        (Some(dir), base, ssd)
    };
    not_stopped(shown)?;
    let ssd_name = if is_ssd {
        shown.to_string()
    } else {
        format!("{shown}!{SSD}")
    };
    let text = read_text(&ssd_path).map_err(|e| format!("{ssd_name}: cannot read it: {e}"))?;
    let root = xml::parse(&text).map_err(|e| format!("{ssd_name}: {e}"))?;
    drop(text);
    not_stopped(shown)?;
    let (config, settings) = Reader {
        file: &ssd_name,
        package: shown,
        base: &base,
        parameter_bytes: Cell::new(0),
    }
    .experiment(&root, input)?;
    Ok(Imported {
        config,
        columns: settings.columns,
        output_interval: settings.output_interval,
        dir,
    })
}

/// What `<ssd:DefaultExperiment>` and this program's annotation on it say.
#[derive(Debug, Default)]
struct Settings {
    start_time: Option<f64>,
    stop_time: Option<f64>,
    step: Option<f64>,
    tolerance: Option<f64>,
    order: String,
    sequence: Vec<String>,
    output_interval: Option<f64>,
    mode: Option<String>,
    mode_variable: Option<String>,
    modes: Vec<ModeEntry>,
    /// The experiment's recorded columns; None: what the system's connectors say.
    recorded: Option<Vec<String>>,
    /// The columns of results.csv.
    columns: Option<Vec<String>>,
    axes: Vec<AxisEntry>,
    motors: Vec<MotorEntry>,
    live: Vec<LivePlotEntry>,
    /// Signals without system connectors: name, targets, line.
    signals: Vec<(String, Vec<String>, usize)>,
    /// Whether the package has this program's annotation (an export of it).
    annotated: bool,
}

/// Reads one SSD document into an experiment.
struct Reader<'a> {
    /// The SSD as named in messages.
    file: &'a str,
    /// The package (or SSD) as named in messages.
    package: &'a str,
    /// The folder that `source` attributes are relative to.
    base: &'a Path,
    /// The bytes of parameter files read so far (see [`PARAMETER_FILES_LIMIT`]).
    parameter_bytes: Cell<u64>,
}

impl Reader<'_> {
    fn err(&self, node: &Node, what: impl std::fmt::Display) -> String {
        format!("{} line {}: {what}", self.file, node.line)
    }

    /// Refuses `node` of `file` (the root of a document or of inline values) unless it is in
    /// `namespace`: a file of another format or version would be read as if it were SSP 1.0.
    fn in_namespace(node: &Node, file: &str, namespace: &str) -> Result<(), String> {
        let found = match node.namespace.as_deref() {
            Some(n) if n == namespace => return Ok(()),
            Some(n) => format!("in the namespace '{n}'"),
            None => "in no namespace".to_string(),
        };
        Err(format!(
            "{file} line {}: <{}> is {found}, not in SSP 1.0's '{namespace}'",
            node.line, node.name
        ))
    }

    fn required<'n>(&self, node: &'n Node, key: &str) -> Result<&'n str, String> {
        node.attr(key)
            .ok_or_else(|| self.err(node, format!("<{}> has no {key} attribute", node.name)))
    }

    /// A `source` inside the package or folder, never outside it.
    fn resource(&self, node: &Node, source: &str) -> Result<PathBuf, String> {
        let rel = Path::new(source);
        let inside = rel
            .components()
            .all(|c| matches!(c, PathPart::Normal(_) | PathPart::CurDir));
        if !inside || source.contains("://") {
            return Err(self.err(
                node,
                format!("source '{source}' is not a path inside the package"),
            ));
        }
        let path = self.base.join(rel);
        if !path.exists() {
            return Err(self.err(node, format!("source '{source}' is not in the package")));
        }
        Ok(path)
    }

    fn experiment(
        &self,
        root: &Node,
        input: Option<&InputFile>,
    ) -> Result<(Config, Settings), String> {
        if root.name != "SystemStructureDescription" {
            return Err(self.err(
                root,
                format!(
                    "the root element is <{}>, not <ssd:SystemStructureDescription>",
                    root.name
                ),
            ));
        }
        Self::in_namespace(root, self.file, ns::SSD)?;
        let version = self.required(root, "version")?;
        if !version.starts_with("1.") {
            return Err(self.err(root, format!("SSP version {version} is not 1.x")));
        }
        let systems: Vec<&Node> = root.all("System").collect();
        let [system] = systems[..] else {
            return Err(self.err(
                root,
                format!("expected one <ssd:System>, found {}", systems.len()),
            ));
        };

        let mut fmus = BTreeMap::new();
        // The components in the order the SSD lists them (the first one's default experiment
        // is the run's where the package gives no timing).
        let mut declared = Vec::new();
        let mut connectors = std::collections::BTreeSet::new();
        // Every output connector is recorded, as SSP tools record connectors.
        let mut outputs = Vec::new();
        let mut starts: Vec<(String, StartValue)> = Vec::new();
        // `implementation="any"`: each FMU's interfaces read once, however many use it.
        let mut interfaces: HashMap<PathBuf, InterfaceKind> = HashMap::new();
        if let Some(elements) = system.child("Elements") {
            for e in &elements.children {
                match e.name.as_str() {
                    "Component" => {
                        let name = self.required(e, "name")?.to_string();
                        if name.contains('.') || name.is_empty() {
                            return Err(self.err(
                                e,
                                format!("component name '{name}' must be non-empty, without '.'"),
                            ));
                        }
                        let ty = e.attr("type").unwrap_or("application/x-fmu-sharedlibrary");
                        if ty != "application/x-fmu-sharedlibrary" {
                            return Err(self.err(
                                e,
                                format!("component '{name}' is of type '{ty}'; only FMUs run here"),
                            ));
                        }
                        let source = self.required(e, "source")?;
                        let path = self.resource(e, source)?;
                        let interface = match e.attr("implementation").unwrap_or("any") {
                            "CoSimulation" => InterfaceKind::Cs,
                            "ModelExchange" => InterfaceKind::Me,
                            // Co-Simulation where the FMU has it, else Model Exchange.
                            "any" => *interfaces.entry(path.clone()).or_insert_with(|| {
                                match fmi_import::Fmu::read_info(&path) {
                                    Ok(info) if info.cs_model_identifier.is_none() => {
                                        InterfaceKind::Me
                                    }
                                    _ => InterfaceKind::Cs,
                                }
                            }),
                            other => {
                                return Err(self.err(
                                    e,
                                    format!("component '{name}': unknown implementation '{other}'"),
                                ));
                            }
                        };
                        if fmus
                            .insert(name.clone(), FmuEntry { path, interface })
                            .is_some()
                        {
                            return Err(self.err(e, format!("two components are named '{name}'")));
                        }
                        declared.push(name.clone());
                        for c in e
                            .child("Connectors")
                            .into_iter()
                            .flat_map(|c| c.all("Connector"))
                        {
                            let cname = self.required(c, "name")?.to_string();
                            if self.required(c, "kind")? == "output" {
                                outputs.push(format!("{name}.{cname}"));
                            }
                            connectors.insert((name.clone(), cname));
                        }
                        for (var, value) in self.bindings(e)? {
                            starts.push((format!("{name}.{var}"), value));
                        }
                    }
                    "System" => {
                        return Err(self.err(
                            e,
                            format!(
                                "nested system '{}' is not supported: flatten it into the root system",
                                e.attr("name").unwrap_or("?")
                            ),
                        ));
                    }
                    "SignalDictionaryReference" => {
                        return Err(self.err(e, "signal dictionaries are not supported"));
                    }
                    _ => {}
                }
            }
        }
        if fmus.is_empty() {
            return Err(self.err(system, "the system has no FMU component"));
        }
        let mut system_connectors: BTreeMap<String, Connector> = BTreeMap::new();
        for c in system
            .child("Connectors")
            .into_iter()
            .flat_map(|c| c.all("Connector"))
        {
            let name = self.required(c, "name")?.to_string();
            let kind = self.required(c, "kind")?.to_string();
            system_connectors.insert(name, Connector { kind, line: c.line });
        }
        // The system's bindings name component.variable and come last: they win.
        starts.extend(self.bindings(system)?);

        let mut connections = Vec::new();
        let mut inputs: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut recorded = Vec::new();
        for c in system
            .child("Connections")
            .into_iter()
            .flat_map(|c| c.all("Connection"))
        {
            if let Some(t) = c.children.iter().find(|t| t.name != "Annotations") {
                return Err(self.err(
                    c,
                    format!("a connection with <{}> is not supported (it would change the values it carries)", t.name),
                ));
            }
            let end = |element: &str, connector: &str| -> Result<Option<String>, String> {
                match c.attr(element) {
                    Some(el) => {
                        let conn = self.required(c, connector)?;
                        if !fmus.contains_key(el) {
                            return Err(
                                self.err(c, format!("connection names unknown element '{el}'"))
                            );
                        }
                        if !connectors.contains(&(el.to_string(), conn.to_string())) {
                            return Err(self.err(
                                c,
                                format!("component '{el}' declares no connector '{conn}'"),
                            ));
                        }
                        Ok(Some(format!("{el}.{conn}")))
                    }
                    None => Ok(None),
                }
            };
            let from = end("startElement", "startConnector")?;
            let to = end("endElement", "endConnector")?;
            let system_end = |key: &str, want: &[&str]| -> Result<String, String> {
                let name = self.required(c, key)?;
                match system_connectors.get(name) {
                    Some(k) if want.contains(&k.kind.as_str()) => Ok(name.to_string()),
                    Some(k) => Err(self.err(
                        c,
                        format!(
                            "system connector '{name}' (line {}) is of kind '{}' here",
                            k.line, k.kind
                        ),
                    )),
                    None => Err(self.err(c, format!("the system declares no connector '{name}'"))),
                }
            };
            match (from, to) {
                (Some(from), Some(to)) => connections.push(ConnectionEntry { from, to }),
                (None, Some(to)) => {
                    let name = system_end("startConnector", &["input", "parameter"])?;
                    inputs.entry(name).or_default().push(to);
                }
                (Some(from), None) => {
                    system_end("endConnector", &["output", "calculatedParameter"])?;
                    recorded.push(from);
                }
                (None, None) => {
                    return Err(self.err(
                        c,
                        "a connection between two system connectors is not supported",
                    ));
                }
            }
        }

        let settings = self.settings(root)?;
        for (name, targets, at) in &settings.signals {
            for t in targets {
                let known = t
                    .split_once('.')
                    .is_some_and(|(inst, _)| fmus.contains_key(inst));
                if !known {
                    return Err(format!(
                        "{} line {at}: signal '{name}' drives '{t}', which is no \
                         component.variable of the system",
                        self.file
                    ));
                }
            }
            inputs
                .entry(name.clone())
                .or_default()
                .extend(targets.iter().cloned());
        }
        let signals = self.signals(system, &inputs, input)?;
        let record = match (settings.recorded, settings.annotated) {
            // This program's export names what the experiment recorded, or that it named
            // nothing: the run's own default then applies, as it did to the experiment.
            (Some(list), _) => Some(list),
            (None, true) => None,
            (None, false) => {
                let mut record: Vec<String> = signals.iter().map(|s| s.name.clone()).collect();
                record.extend(connections.iter().map(|c| c.from.clone()));
                record.extend(recorded);
                record.extend(outputs);
                let mut seen = std::collections::HashSet::new();
                record.retain(|n| seen.insert(n.clone()));
                Some(record)
            }
        };
        let (start_time, stop_time) = (settings.start_time, settings.stop_time);
        let start = starts
            .into_iter()
            .map(|(name, v)| {
                let value = match v {
                    StartValue::Real(x) => toml::Value::Float(x),
                    StartValue::Integer(i) => toml::Value::Integer(i),
                    StartValue::Boolean(b) => toml::Value::Boolean(b),
                    StartValue::Text(t) => toml::Value::String(t),
                };
                (name, value)
            })
            .collect();
        let cfg = Config {
            scenario: system
                .attr("name")
                .or(root.attr("name"))
                .unwrap_or("ssp")
                .to_string(),
            mode: settings.mode,
            mode_variable: settings.mode_variable,
            modes: settings.modes,
            stop_time,
            step: settings.step,
            start_time,
            tolerance: settings.tolerance,
            order: settings.order,
            sequence: settings.sequence,
            fmus,
            declared,
            connections,
            start,
            scale: BTreeMap::new(),
            signals,
            record,
            record_optional: false,
            events: Vec::new(),
            axes: settings.axes,
            motors: settings.motors,
            live: settings.live,
        };
        cfg.validate().map_err(|e| format!("{}: {e}", self.file))?;
        let rest = Settings {
            columns: settings.columns,
            output_interval: settings.output_interval,
            ..Settings::default()
        };
        Ok((cfg, rest))
    }

    /// `<ssd:DefaultExperiment>` and the annotation of this program on it ([`ANNOTATION`]).
    fn settings(&self, root: &Node) -> Result<Settings, String> {
        let mut out = Settings {
            order: "gauss-seidel".to_string(),
            ..Settings::default()
        };
        let Some(d) = root.child("DefaultExperiment") else {
            return Ok(out);
        };
        out.start_time = self.number(d, "startTime")?;
        out.stop_time = self.number(d, "stopTime")?;
        let ours = d
            .child("Annotations")
            .into_iter()
            .flat_map(|a| a.all("Annotation"))
            .filter(|a| a.attr("type") == Some(ANNOTATION));
        for x in ours.filter_map(|a| a.child("Experiment")) {
            out.annotated = true;
            out.step = self.number(x, "step")?;
            out.tolerance = self.number(x, "tolerance")?;
            out.output_interval = self.number(x, "outputInterval")?;
            if let Some(o) = x.attr("order") {
                out.order = o.to_string();
            }
            if let Some(s) = x.attr("sequence") {
                out.sequence = s.split_whitespace().map(String::from).collect();
            }
            out.mode = x.attr("mode").map(String::from);
            out.mode_variable = x.attr("modeVariable").map(String::from);
            let names = |n: &Node, child: &str| -> Result<Vec<String>, String> {
                n.all(child)
                    .map(|c| self.required(c, "name").map(String::from))
                    .collect()
            };
            for c in &x.children {
                match c.name.as_str() {
                    "Recorded" => out.recorded = Some(names(c, "Column")?),
                    "ResultColumns" => out.columns = Some(names(c, "Column")?),
                    "Mode" => {
                        let value = self.required(c, "value")?;
                        out.modes.push(ModeEntry {
                            label: self.required(c, "label")?.to_string(),
                            value: value.trim().parse().map_err(|_| {
                                self.err(c, format!("value=\"{value}\" is not an integer"))
                            })?,
                        });
                    }
                    "Axis" => out.axes.push(AxisEntry {
                        name: self.required(c, "name")?.to_string(),
                        output: self.required(c, "output")?.to_string(),
                        reference: self.required(c, "reference")?.to_string(),
                        unit: c.attr("unit").map(String::from),
                        min_segment_s: self.number(c, "minSegment")?,
                    }),
                    "Motor" => out.motors.push(MotorEntry {
                        name: self.required(c, "name")?.to_string(),
                        signal: self.required(c, "signal")?.to_string(),
                    }),
                    "LivePlot" => out.live.push(LivePlotEntry {
                        title: self.required(c, "title")?.to_string(),
                        columns: names(c, "Column")?,
                    }),
                    "Signal" => out.signals.push((
                        self.required(c, "name")?.to_string(),
                        names(c, "Target")?,
                        c.line,
                    )),
                    _ => {}
                }
            }
        }
        Ok(out)
    }

    /// The number in attribute `key` of `node`, if it has one.
    fn number(&self, node: &Node, key: &str) -> Result<Option<f64>, String> {
        node.attr(key)
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| self.err(node, format!("{key}=\"{v}\" is not a number")))
            })
            .transpose()
    }

    /// The tables of the system inputs: `input`'s column of the connector's name, else the
    /// package's signals file.
    fn signals(
        &self,
        system: &Node,
        inputs: &BTreeMap<String, Vec<String>>,
        input: Option<&InputFile>,
    ) -> Result<Vec<SignalEntry>, String> {
        let packaged = self.base.join(SIGNALS_CSV);
        let packaged = if inputs.is_empty() || !packaged.is_file() {
            None
        } else {
            Some(InputFile::read(&packaged)?)
        };
        // Each file's columns by name, so that matching is linear in the inputs.
        let tables: Vec<(&InputFile, HashMap<&str, usize>)> = input
            .into_iter()
            .chain(packaged.as_ref())
            .map(|f| {
                let columns = f.names.iter().enumerate();
                (f, columns.map(|(j, n)| (n.as_str(), j)).collect())
            })
            .collect();
        let mut out = Vec::new();
        for (name, targets) in inputs {
            let Some((file, j)) = tables
                .iter()
                .find_map(|(f, columns)| Some((*f, *columns.get(name.as_str())?)))
            else {
                return Err(self.err(
                    system,
                    format!(
                        "system input '{name}' (to {}) has no signal: give it as a column '{name}' of --input",
                        targets.join(", ")
                    ),
                ));
            };
            out.push(SignalEntry {
                name: name.clone(),
                to: targets.clone(),
                times: file.times.clone(),
                values: file.columns[j].clone(),
                unit: file.units[j].clone(),
                interpolation: SignalInterpolation::Auto,
                origin: Some(crate::config::TableOrigin::column_of(file, j)),
            });
        }
        Ok(out)
    }

    /// The parameter values bound to `element` (inline or from `.ssv` files), in order, each
    /// name after its binding's `prefix`.
    fn bindings(&self, element: &Node) -> Result<Vec<(String, StartValue)>, String> {
        let mut out = Vec::new();
        for b in element
            .child("ParameterBindings")
            .into_iter()
            .flat_map(|b| b.all("ParameterBinding"))
        {
            if let Some(ty) = b.attr("type")
                && ty != "application/x-ssp-parameter-set"
            {
                return Err(self.err(
                    b,
                    format!("parameter binding of type '{ty}' is not supported"),
                ));
            }
            if b.child("ParameterMapping").is_some() {
                return Err(self.err(
                    b,
                    "parameter mappings are not supported (they would rename or transform values)",
                ));
            }
            let prefix = b.attr("prefix").unwrap_or("");
            let (set, file) = match (b.attr("source"), b.child("ParameterValues")) {
                (Some(source), None) => {
                    let path = self.resource(b, source)?;
                    let text = read_text(&path)
                        .map_err(|e| self.err(b, format!("cannot read '{source}': {e}")))?;
                    let read = self.parameter_bytes.get() + text.len() as u64;
                    self.parameter_bytes.set(read);
                    if read > PARAMETER_FILES_LIMIT {
                        return Err(self.err(
                            b,
                            format!(
                                "the parameter files bound up to '{source}' hold {} together, \
                                 more than the {} this reader takes (a file bound twice counts \
                                 twice)",
                                human_bytes(read),
                                human_bytes(PARAMETER_FILES_LIMIT)
                            ),
                        ));
                    }
                    let shown = format!("{}!{source}", self.package);
                    let root = xml::parse(&text).map_err(|e| format!("{shown}: {e}"))?;
                    not_stopped(self.package)?;
                    (root, shown)
                }
                (None, Some(values)) => match values.child("ParameterSet") {
                    Some(set) => (set.clone(), self.file.to_string()),
                    None => {
                        return Err(
                            self.err(values, "<ParameterValues> holds no <ssv:ParameterSet>")
                        );
                    }
                },
                (Some(_), Some(_)) => {
                    return Err(self.err(b, "a binding has both a source and inline values"));
                }
                (None, None) => {
                    return Err(self.err(b, "a binding has neither a source nor values"));
                }
            };
            let at = |n: &Node, what: String| format!("{file} line {}: {what}", n.line);
            if set.name != "ParameterSet" {
                return Err(at(
                    &set,
                    format!("expected <ssv:ParameterSet>, found <{}>", set.name),
                ));
            }
            Self::in_namespace(&set, &file, ns::SSV)?;
            for p in set
                .child("Parameters")
                .into_iter()
                .flat_map(|p| p.all("Parameter"))
            {
                let name = p
                    .attr("name")
                    .ok_or_else(|| at(p, "<ssv:Parameter> has no name".into()))?;
                // SSP 1.0: the binding's prefix is prepended to every name of its source.
                let name = format!("{prefix}{name}");
                let Some(v) = p.children.iter().find(|c| c.name != "Annotations") else {
                    return Err(at(p, format!("parameter '{name}' has no value")));
                };
                let text = v.attr("value").ok_or_else(|| {
                    at(v, format!("parameter '{name}': <{}> has no value", v.name))
                })?;
                let bad = |ty: &str| at(v, format!("parameter '{name}': '{text}' is not a{ty}"));
                let value = match v.name.as_str() {
                    "Real" => {
                        let x: f64 = text.trim().parse().map_err(|_| bad(" number"))?;
                        match v.attr("unit") {
                            // Read through the variable's units, as `--set` values are.
                            Some(unit) => StartValue::Text(format!("{x} {unit}")),
                            None => StartValue::Real(x),
                        }
                    }
                    "Integer" => {
                        StartValue::Integer(text.trim().parse().map_err(|_| bad("n integer"))?)
                    }
                    "Boolean" => match text.trim() {
                        "true" | "1" => StartValue::Boolean(true),
                        "false" | "0" => StartValue::Boolean(false),
                        _ => return Err(bad(" boolean")),
                    },
                    "String" => StartValue::Text(text.to_string()),
                    // An item's name, read through the variable's Enumeration type.
                    "Enumeration" => StartValue::Text(text.trim().to_string()),
                    other => {
                        return Err(at(
                            v,
                            format!("parameter '{name}': <ssv:{other}> values are not supported"),
                        ));
                    }
                };
                out.push((name, value));
            }
        }
        Ok(out)
    }
}
