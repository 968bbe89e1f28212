//! Writes an experiment as an SSP 1.0 package: `SystemStructure.ssd`, each instance's FMU
//! under `resources/`, each instance's start values as a parameter set bound to its component
//! (`resources/INSTANCE.ssv`, the variables' own names, values in their own units), the
//! master's signals as typed system input connectors whose tables travel in
//! `resources/signals.csv` (an FMPy input file: a jump is a time given twice), and what SSP
//! 1.0 has no element for (step, order, the recorded columns, output interval, modes, axes,
//! motors, live plots) in this program's annotation (see [`super::ANNOTATION`]).
//!
//! Parameters go to the components, not to the system: libcosim and Ecos apply only
//! component-level bindings, FMPy takes a parameter set from its caller, and this program
//! reads both. [`Profile::NoSystemConnectors`] leaves the system-level connectors out for the
//! engines that refuse them (libcosim, Ecos): the signals are then listed in the annotation
//! only, their tables still in `resources/signals.csv` for the caller to play.

use super::ns::{SSC, SSD as SSD_NS, SSV};
use super::{ANNOTATION, SIGNALS_CSV, SSD};
use crate::config::Config;
use crate::fmi::{Causality, ModelInfo, VarInfo, VarType};
use crate::scenario::Source;
use cosim::system::{Order, StartValue, Value, convert};
use quick_xml::escape::escape;
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Which engines the package is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Profile {
    /// SSP 1.0 as the standard has it: the signals are system input connectors (FMPy's
    /// `simulate_ssp` feeds them from its `input` argument, fmucontainer makes them the
    /// container's inputs, this program fills them from `resources/signals.csv`).
    #[default]
    Standard,
    /// No system-level connectors or connections, for engines that read only connections
    /// between components (libcosim, Ecos): the signals and their targets are named in the
    /// annotation, their tables in `resources/signals.csv`, to be played by the caller.
    NoSystemConnectors,
}

impl std::str::FromStr for Profile {
    type Err = String;
    fn from_str(s: &str) -> Result<Profile, String> {
        match s {
            "standard" => Ok(Profile::Standard),
            "no-system-connectors" => Ok(Profile::NoSystemConnectors),
            _ => Err(format!(
                "unknown SSP profile '{s}' (expected standard or no-system-connectors)"
            )),
        }
    }
}

/// What the package holds besides the FMUs.
pub struct Export<'a> {
    /// The experiment to describe.
    pub cfg: &'a Config,
    /// The start values the run would apply, in order (a later one wins).
    pub starts: &'a [(String, StartValue)],
    /// Each instance's model description.
    pub infos: &'a BTreeMap<String, ModelInfo>,
    /// The run's start time \[s\] (the SSD's DefaultExperiment).
    pub start_time: f64,
    /// The run's stop time \[s\].
    pub stop_time: f64,
    /// The communication step \[s\].
    pub step: f64,
    /// The stepping order.
    pub order: Order,
    /// `--record`: the columns of results.csv (names or patterns), if given.
    pub columns: Option<&'a [String]>,
    /// `--output-interval` \[s\], if given.
    pub output_interval: Option<f64>,
    /// The engines the package is written for.
    pub profile: Profile,
}

/// Where an instance's parameter set goes.
pub fn parameters_file(instance: &str) -> String {
    format!("resources/{instance}.ssv")
}

/// The SSP connector type of a variable; an Enumeration's names its type in `<Enumerations>`.
fn connector_type(var: &VarInfo, enumerations: &mut Enumerations) -> String {
    match var.ty {
        VarType::Real => "<ssc:Real/>".into(),
        VarType::Integer => "<ssc:Integer/>".into(),
        VarType::Boolean => "<ssc:Boolean/>".into(),
        VarType::String => "<ssc:String/>".into(),
        VarType::Enumeration => format!(
            r#"<ssc:Enumeration name="{}"/>"#,
            escape(enumerations.name_of(var).as_str())
        ),
    }
}

/// The Enumeration types the connectors use, each item list once, named after the first
/// variable of that type (FMI 2.0 variables name their declared type, which the importer
/// does not keep: the items are what an SSP tool checks).
#[derive(Default)]
struct Enumerations {
    types: Vec<(String, Vec<(String, i32)>)>,
}

impl Enumerations {
    fn name_of(&mut self, var: &VarInfo) -> String {
        let items: Vec<(String, i32)> = var
            .items
            .iter()
            .map(|i| (i.name.clone(), i.value))
            .collect();
        if let Some((name, _)) = self.types.iter().find(|(_, it)| *it == items) {
            return name.clone();
        }
        let mut name = format!("{}Type", var.name);
        while self.types.iter().any(|(n, _)| *n == name) {
            name.push('_');
        }
        self.types.push((name.clone(), items));
        name
    }

    fn write(&self, x: &mut String) {
        if self.types.is_empty() {
            return;
        }
        let _ = writeln!(x, "  <ssd:Enumerations>");
        for (name, items) in &self.types {
            let _ = writeln!(
                x,
                r#"    <ssc:Enumeration name="{}">"#,
                escape(name.as_str())
            );
            for (item, value) in items {
                let _ = writeln!(
                    x,
                    r#"      <ssc:Item name="{}" value="{value}"/>"#,
                    escape(item.as_str())
                );
            }
            let _ = writeln!(x, "    </ssc:Enumeration>");
        }
        let _ = writeln!(x, "  </ssd:Enumerations>");
    }
}

/// The system connector names of the signals, in their order: the signal's name where it is
/// a plain name, else with each '.' made '_' (and '_2', '_3' … until unique). A dotted name
/// (an input-file column `ft.Boolean_input`) would be read by SSP tools as the component
/// connector of that path: FMPy's `simulate_ssp` then fails with "field occurs more than
/// once". `time` is the results' first column in every tool.
pub fn connector_names(sources: &[Source]) -> Vec<String> {
    let plain = |n: &str| !n.contains('.') && n != "time" && !n.is_empty();
    let mut used: HashSet<String> = sources
        .iter()
        .filter(|s| plain(&s.name))
        .map(|s| s.name.clone())
        .collect();
    sources
        .iter()
        .map(|s| {
            if plain(&s.name) {
                return s.name.clone();
            }
            let base = match s.name.replace('.', "_") {
                b if b.is_empty() || b == "time" => format!("{b}_signal"),
                b => b,
            };
            let mut name = base.clone();
            let mut k = 2;
            while used.contains(&name) {
                name = format!("{base}_{k}");
                k += 1;
            }
            used.insert(name.clone());
            name
        })
        .collect()
}

impl Export<'_> {
    /// Writes the package to `out`.
    pub fn write(&self, out: &Path) -> Result<(), String> {
        // What SSP 1.0 cannot carry is refused, not dropped: the package would run otherwise.
        if !self.cfg.events.is_empty() {
            return Err(
                "the experiment changes parameters during the run ([[events]]), which SSP 1.0 \
                 cannot describe; export it without them"
                    .into(),
            );
        }
        if let Some(dt) = self.output_interval {
            let n = (dt / self.step).round();
            if !(n >= 1.0 && (dt - n * self.step).abs() <= 1e-9 * dt) {
                return Err(format!(
                    "the output interval {dt} s is not a whole number of communication steps \
                     of {} s: give a multiple of the step (--step sets it)",
                    self.step
                ));
            }
        }
        let (sources, problems) = self.cfg.sources_for(&|t| self.var(t).ok());
        if !problems.is_empty() {
            return Err(problems.join("\n"));
        }
        for s in &sources {
            // The importer reads every table by its targets' variability (FMPy's rule): a
            // linear table into anything but continuous Real inputs would come back held.
            let continuous = s.targets.iter().all(|t| {
                self.var(t).is_ok_and(|v| {
                    v.ty == VarType::Real && v.variability == crate::fmi::Variability::Continuous
                })
            });
            if s.signal.interpolation() == crate::scenario::Interpolation::Linear && !continuous {
                return Err(format!(
                    "signal '{}' is interpolated linearly into an input that is not a continuous \
                     Real; SSP tools (and FMPy's input files) would hold it",
                    s.name
                ));
            }
        }
        if self.profile == Profile::NoSystemConnectors {
            // Both engines of this profile register no FMI 2.0 Enumeration variable: they
            // would skip such a value with a warning of their own (Ecos) or none (libcosim).
            let enums: Vec<&str> = self
                .starts
                .iter()
                .filter(|(n, _)| self.var(n).is_ok_and(|v| v.ty == VarType::Enumeration))
                .map(|(n, _)| n.as_str())
                .collect();
            if !enums.is_empty() {
                log::warn!(
                    "libcosim and Ecos do not apply values of Enumeration variables: {} \
                     will keep the FMU's start there (this program and FMPy apply them)",
                    enums.join(", ")
                );
            }
        }
        let names = connector_names(&sources);
        let ssd = self.ssd(&sources, &names)?;
        let sets = self.parameter_sets()?;
        let file = std::fs::File::create(out)
            .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let io = |e: std::io::Error| format!("writing {}: {e}", out.display());
        let zerr = |e: zip::result::ZipError| format!("writing {}: {e}", out.display());
        zip.start_file(SSD, opts).map_err(zerr)?;
        zip.write_all(ssd.as_bytes()).map_err(io)?;
        for (instance, ssv) in &sets {
            zip.start_file(parameters_file(instance), opts)
                .map_err(zerr)?;
            zip.write_all(ssv.as_bytes()).map_err(io)?;
        }
        if !sources.is_empty() {
            zip.start_file(SIGNALS_CSV, opts).map_err(zerr)?;
            zip.write_all(self.signals_csv(&sources, &names).as_bytes())
                .map_err(io)?;
        }
        for (name, entry) in &self.cfg.fmus {
            if !entry.path.is_file() {
                return Err(format!(
                    "instance '{name}': {} is not an FMU file (a folder cannot go into a package)",
                    entry.path.display()
                ));
            }
            let bytes = std::fs::read(&entry.path)
                .map_err(|e| format!("reading {}: {e}", entry.path.display()))?;
            // FMUs are zip files already: stored, not deflated again.
            let stored = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Stored);
            zip.start_file(format!("resources/{name}.fmu"), stored)
                .map_err(zerr)?;
            zip.write_all(&bytes).map_err(io)?;
        }
        zip.finish().map_err(zerr)?;
        Ok(())
    }

    fn var(&self, full: &str) -> Result<&VarInfo, String> {
        let (inst, name) = full
            .split_once('.')
            .ok_or_else(|| format!("'{full}' is not of the form instance.variable"))?;
        self.infos
            .get(inst)
            .and_then(|i| i.variable(name))
            .ok_or_else(|| format!("'{full}': no such variable"))
    }

    /// `instance.variable` of a recorded name: as given, or with one FMU the variable alone.
    fn qualified(&self, name: &str) -> String {
        let mut instances = self.cfg.fmus.keys();
        match (instances.next(), instances.next()) {
            (Some(only), None) if self.var(name).is_err() => format!("{only}.{name}"),
            _ => name.to_string(),
        }
    }

    /// The type every target of `s` has: one system connector has one type.
    fn source_type(&self, s: &Source) -> Result<Option<&VarInfo>, String> {
        let mut first: Option<(&str, &VarInfo)> = None;
        for t in &s.targets {
            let var = self.var(t)?;
            if var.ty == VarType::String {
                return Err(format!(
                    "signal '{}' drives the String input '{t}': a signal table holds numbers",
                    s.name
                ));
            }
            match first {
                Some((other, o)) if o.ty != var.ty || o.items != var.items => {
                    return Err(format!(
                        "signal '{}' drives '{other}' ({:?}) and '{t}' ({:?}): an SSP connector \
                         has one type; give each its own signal",
                        s.name, o.ty, var.ty
                    ));
                }
                Some(_) => {}
                None => first = Some((t, var)),
            }
        }
        Ok(first.map(|(_, v)| v))
    }

    /// The recorded columns the package names: the experiment's list, less the names the
    /// built-in loop drops when its FMUs lack them (as its run does).
    fn recorded(&self) -> Option<Vec<&str>> {
        let list = self.cfg.record.as_ref()?;
        Some(
            list.iter()
                .map(String::as_str)
                .filter(|n| {
                    !self.cfg.record_optional
                        || !n.contains('.')
                        || n.contains(['*', '?', '['])
                        || self.var(n).is_ok()
                })
                .collect(),
        )
    }

    fn ssd(&self, sources: &[Source], names: &[String]) -> Result<String, String> {
        let cfg = self.cfg;
        let mut enumerations = Enumerations::default();
        // Each component's connectors: the variables its connections and signals use.
        let mut used: BTreeMap<&str, BTreeMap<String, (&'static str, String)>> = BTreeMap::new();
        let mut add = |full: &str,
                       kind: &'static str,
                       enumerations: &mut Enumerations|
         -> Result<(), String> {
            let var = self.var(full)?;
            let ty = connector_type(var, enumerations);
            let (inst, name) = full.split_once('.').unwrap_or_default();
            let Some(inst) = cfg.fmus.keys().find(|k| k.as_str() == inst) else {
                return Err(format!("'{full}': no instance '{inst}'"));
            };
            used.entry(inst.as_str())
                .or_default()
                .insert(name.to_string(), (kind, ty));
            Ok(())
        };
        for c in &cfg.connections {
            add(&c.from, "output", &mut enumerations)?;
            add(&c.to, "input", &mut enumerations)?;
        }
        let mut system_types = Vec::new();
        for s in sources {
            for t in &s.targets {
                add(t, "input", &mut enumerations)?;
            }
            system_types.push(match self.source_type(s)? {
                Some(var) => connector_type(var, &mut enumerations),
                None => "<ssc:Real/>".to_string(),
            });
        }
        // Recorded outputs become connectors too: SSP tools record connectors.
        let recorded = self.recorded();
        for name in recorded.iter().flatten().copied().chain(
            self.columns
                .iter()
                .flat_map(|c| c.iter().map(String::as_str)),
        ) {
            let full = self.qualified(name);
            if self
                .var(&full)
                .is_ok_and(|v| v.causality == Causality::Output)
            {
                add(&full, "output", &mut enumerations)?;
            }
        }
        let system_io = self.profile == Profile::Standard;
        let sets: HashSet<&str> = self
            .starts
            .iter()
            .filter_map(|(n, _)| n.split_once('.').map(|(i, _)| i))
            .collect();
        let e = |s: &str| escape(s).into_owned();
        let mut x = String::new();
        let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            x,
            r#"<ssd:SystemStructureDescription xmlns:ssc="{SSC}" xmlns:ssd="{SSD_NS}" version="1.0" name="{}" generationTool="{}">"#,
            e(&cfg.scenario),
            e(&crate::provenance::tool())
        );
        let _ = writeln!(x, r#"  <ssd:System name="{}">"#, e(&cfg.scenario));
        if system_io && !sources.is_empty() {
            let _ = writeln!(x, "    <ssd:Connectors>");
            for (name, ty) in names.iter().zip(&system_types) {
                let _ = writeln!(
                    x,
                    r#"      <ssd:Connector name="{}" kind="input">{ty}</ssd:Connector>"#,
                    e(name)
                );
            }
            let _ = writeln!(x, "    </ssd:Connectors>");
        }
        let _ = writeln!(x, "    <ssd:Elements>");
        for (name, entry) in &cfg.fmus {
            let implementation = match entry.interface {
                crate::config::InterfaceKind::Cs => "CoSimulation",
                crate::config::InterfaceKind::Me => "ModelExchange",
            };
            let _ = writeln!(
                x,
                r#"      <ssd:Component name="{0}" type="application/x-fmu-sharedlibrary" source="resources/{0}.fmu" implementation="{implementation}">"#,
                e(name)
            );
            if let Some(conns) = used.get(name.as_str()) {
                let _ = writeln!(x, "        <ssd:Connectors>");
                for (var, (kind, ty)) in conns {
                    let _ = writeln!(
                        x,
                        r#"          <ssd:Connector name="{}" kind="{kind}">{ty}</ssd:Connector>"#,
                        e(var)
                    );
                }
                let _ = writeln!(x, "        </ssd:Connectors>");
            }
            if sets.contains(name.as_str()) {
                let _ = writeln!(
                    x,
                    r#"        <ssd:ParameterBindings><ssd:ParameterBinding source="{}"/></ssd:ParameterBindings>"#,
                    e(&parameters_file(name))
                );
            }
            let _ = writeln!(x, "      </ssd:Component>");
        }
        let _ = writeln!(x, "    </ssd:Elements>");
        // The schema wants at least one connection in <ssd:Connections>.
        let signal_connections = system_io && sources.iter().any(|s| !s.targets.is_empty());
        let any_connection = signal_connections || !cfg.connections.is_empty();
        if any_connection {
            let _ = writeln!(x, "    <ssd:Connections>");
        }
        if system_io {
            for (s, name) in sources.iter().zip(names) {
                for t in &s.targets {
                    let (el, conn) = t.split_once('.').unwrap_or_default();
                    let _ = writeln!(
                        x,
                        r#"      <ssd:Connection startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                        e(name),
                        e(el),
                        e(conn)
                    );
                }
            }
        }
        for c in &cfg.connections {
            let (a, ac) = c.from.split_once('.').unwrap_or_default();
            let (b, bc) = c.to.split_once('.').unwrap_or_default();
            let _ = writeln!(
                x,
                r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                e(a),
                e(ac),
                e(b),
                e(bc)
            );
        }
        if any_connection {
            let _ = writeln!(x, "    </ssd:Connections>");
        }
        let _ = writeln!(x, "  </ssd:System>");
        enumerations.write(&mut x);
        let _ = writeln!(
            x,
            r#"  <ssd:DefaultExperiment startTime="{}" stopTime="{}">"#,
            self.start_time, self.stop_time
        );
        let _ = writeln!(
            x,
            r#"    <ssd:Annotations><ssc:Annotation type="{ANNOTATION}">"#
        );
        self.annotation(&mut x, sources, names, recorded.as_deref());
        let _ = writeln!(x, "    </ssc:Annotation></ssd:Annotations>");
        let _ = writeln!(x, "  </ssd:DefaultExperiment>");
        let _ = writeln!(x, "</ssd:SystemStructureDescription>");
        Ok(x)
    }

    /// This program's annotation: what SSP 1.0 has no element for (README, "SSP").
    fn annotation(
        &self,
        x: &mut String,
        sources: &[Source],
        names: &[String],
        recorded: Option<&[&str]>,
    ) {
        let cfg = self.cfg;
        let e = |s: &str| escape(s).into_owned();
        let mut attrs = format!(
            r#" step="{:?}" order="{}" sequence="{}""#,
            self.step,
            self.order.as_str(),
            e(&cfg.sequence.join(" "))
        );
        if let Some(t) = cfg.tolerance {
            let _ = write!(attrs, r#" tolerance="{t:?}""#);
        }
        if let Some(dt) = self.output_interval {
            let _ = write!(attrs, r#" outputInterval="{dt:?}""#);
        }
        if let Some(m) = &cfg.mode {
            let _ = write!(attrs, r#" mode="{}""#, e(m));
        }
        if let Some(v) = &cfg.mode_variable {
            let _ = write!(attrs, r#" modeVariable="{}""#, e(v));
        }
        let _ = writeln!(x, r#"      <Experiment xmlns="urn:{ANNOTATION}"{attrs}>"#);
        let list = |x: &mut String, element: &str, names: &[&str]| {
            let _ = write!(x, "        <{element}>");
            for n in names {
                let _ = write!(x, r#"<Column name="{}"/>"#, e(n));
            }
            let _ = writeln!(x, "</{element}>");
        };
        if let Some(r) = recorded {
            list(x, "Recorded", r);
        }
        if let Some(c) = self.columns {
            let c: Vec<&str> = c.iter().map(String::as_str).collect();
            list(x, "ResultColumns", &c);
        }
        for m in &cfg.modes {
            let _ = writeln!(
                x,
                r#"        <Mode label="{}" value="{}"/>"#,
                e(&m.label),
                m.value
            );
        }
        for a in &cfg.axes {
            let mut extra = String::new();
            if let Some(u) = &a.unit {
                let _ = write!(extra, r#" unit="{}""#, e(u));
            }
            if let Some(m) = a.min_segment_s {
                let _ = write!(extra, r#" minSegment="{m:?}""#);
            }
            let _ = writeln!(
                x,
                r#"        <Axis name="{}" output="{}" reference="{}"{extra}/>"#,
                e(&a.name),
                e(&a.output),
                e(&a.reference)
            );
        }
        for m in &cfg.motors {
            let _ = writeln!(
                x,
                r#"        <Motor name="{}" signal="{}"/>"#,
                e(&m.name),
                e(&m.signal)
            );
        }
        for p in &cfg.live {
            let _ = write!(x, r#"        <LivePlot title="{}">"#, e(&p.title));
            for c in &p.columns {
                let _ = write!(x, r#"<Column name="{}"/>"#, e(c));
            }
            let _ = writeln!(x, "</LivePlot>");
        }
        if self.profile == Profile::NoSystemConnectors {
            for (s, name) in sources.iter().zip(names) {
                let _ = write!(x, r#"        <Signal name="{}">"#, e(name));
                for t in &s.targets {
                    let _ = write!(x, r#"<Target name="{}"/>"#, e(t));
                }
                let _ = writeln!(x, "</Signal>");
            }
        }
        let _ = writeln!(x, "      </Experiment>");
    }

    /// Each instance's start values as its own parameter set, the last value per variable,
    /// converted to the variable's unit (so a tool that ignores units reads the right
    /// number), named as the component's variables are.
    fn parameter_sets(&self) -> Result<Vec<(String, String)>, String> {
        let mut last: BTreeMap<&str, BTreeMap<&str, (&str, &StartValue)>> = BTreeMap::new();
        for (n, v) in self.starts {
            let (inst, var) = n
                .split_once('.')
                .ok_or_else(|| format!("'{n}' is not of the form instance.variable"))?;
            last.entry(inst).or_default().insert(var, (n, v));
        }
        let mut out = Vec::new();
        for (inst, values) in last {
            let mut x = String::new();
            let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
            let _ = writeln!(
                x,
                r#"<ssv:ParameterSet xmlns:ssv="{SSV}" version="1.0" name="{}">"#,
                escape(PARAMETER_SET)
            );
            let _ = writeln!(x, "  <ssv:Parameters>");
            for (var_name, (full, v)) in values {
                let var = self.var(full)?;
                let value = match (var.ty, v) {
                    (VarType::String, StartValue::Text(t)) => {
                        format!(r#"<ssv:String value="{}"/>"#, escape(t.as_str()))
                    }
                    _ => match convert(var, full, v)? {
                        Value::Real(r) => format!(r#"<ssv:Real value="{r:?}"/>"#),
                        Value::Integer(i) => format!(r#"<ssv:Integer value="{i}"/>"#),
                        Value::Boolean(b) => format!(r#"<ssv:Boolean value="{b}"/>"#),
                    },
                };
                let _ = writeln!(
                    x,
                    r#"    <ssv:Parameter name="{}">{value}</ssv:Parameter>"#,
                    escape(var_name)
                );
            }
            let _ = writeln!(x, "  </ssv:Parameters>");
            let _ = writeln!(x, "</ssv:ParameterSet>");
            out.push((inst.to_string(), x));
        }
        Ok(out)
    }

    /// The signals on one time grid: every breakpoint in the run, twice where a signal jumps
    /// (the value before, then after), and the stop time; columns named as the connectors.
    fn signals_csv(&self, sources: &[Source], names: &[String]) -> String {
        let mut times: Vec<f64> = sources
            .iter()
            .flat_map(|s| s.signal.times().iter().copied())
            .filter(|&t| t > self.start_time && t < self.stop_time)
            .chain([self.start_time, self.stop_time])
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut out = String::from("time");
        for n in names {
            out.push(',');
            out.push_str(n);
        }
        out.push('\n');
        let mut row = |t: f64, values: Vec<f64>| {
            let _ = write!(out, "{t:?}");
            for v in values {
                let _ = write!(out, ",{v:?}");
            }
            out.push('\n');
        };
        for t in times {
            let before: Vec<f64> = sources.iter().map(|s| s.signal.value_before(t)).collect();
            let after: Vec<f64> = sources.iter().map(|s| s.signal.value(t)).collect();
            if before != after && t > self.start_time {
                row(t, before);
            }
            row(t, after);
        }
        out
    }
}

/// The name of every component's parameter set: Ecos applies the sets of one name to all the
/// components that bind one, libcosim the first set of each component.
pub const PARAMETER_SET: &str = "initialValues";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::{EnumItem, Variability};
    use crate::scenario::{InterpolationRule, Signal};

    fn source(name: &str, targets: &[&str]) -> Source {
        Source {
            name: name.into(),
            signal: Signal::new(vec![0.0], vec![1.0]).unwrap(),
            targets: targets.iter().map(|t| t.to_string()).collect(),
            rule: InterpolationRule::Given,
        }
    }

    fn var(name: &str, ty: VarType, causality: Causality, items: &[(&str, i32)]) -> VarInfo {
        VarInfo {
            name: name.into(),
            vr: 0,
            ty,
            causality,
            variability: Variability::Discrete,
            initial: None,
            start: None,
            unit: None,
            display_unit: None,
            display_units: Vec::new(),
            min: None,
            max: None,
            description: None,
            items: items
                .iter()
                .map(|(n, v)| EnumItem {
                    name: n.to_string(),
                    value: *v,
                    description: None,
                })
                .collect(),
            derivative: None,
        }
    }

    #[test]
    fn connector_names_are_plain_names_unique_and_not_time() {
        let sources: Vec<Source> = ["psi_ref", "ft.n", "ft_n", "time", "a.b.c"]
            .iter()
            .map(|n| source(n, &[]))
            .collect();
        assert_eq!(
            connector_names(&sources),
            ["psi_ref", "ft_n_2", "ft_n", "time_signal", "a_b_c"]
        );
    }

    /// An Enumeration connector names its type (after the first variable of it), declared once in
    /// `<ssd:Enumerations>` with
    /// the items of the variables, between the system and the default experiment.
    #[test]
    fn an_enumeration_connector_names_its_type_with_the_variables_items() {
        let cfg = Config::from_toml(
            "[fmus.c]\npath = \"c.fmu\"\n[fmus.d]\npath = \"d.fmu\"\n\
             [[connections]]\nfrom = \"c.level\"\nto = \"d.level\"\n",
            "test",
        )
        .unwrap();
        let items = [("low", 1), ("high", 2)];
        let model = |vars: Vec<VarInfo>| ModelInfo {
            model_name: "m".into(),
            guid: "g".into(),
            fmi_version: "2.0".into(),
            description: None,
            generation_tool: None,
            cs_model_identifier: Some("m".into()),
            cs_variable_step: true,
            me_model_identifier: None,
            once_per_process: false,
            variables: vars,
            default_experiment: None,
            n_states: 0,
            n_event_indicators: 0,
            outputs: Vec::new(),
        };
        let infos = BTreeMap::from([
            (
                "c".to_string(),
                model(vec![
                    var("mode", VarType::Enumeration, Causality::Input, &items),
                    var("level", VarType::Enumeration, Causality::Output, &items),
                ]),
            ),
            (
                "d".to_string(),
                model(vec![var(
                    "level",
                    VarType::Enumeration,
                    Causality::Input,
                    &items,
                )]),
            ),
        ]);
        let export = Export {
            cfg: &cfg,
            starts: &[],
            infos: &infos,
            start_time: 0.0,
            stop_time: 1.0,
            step: 0.1,
            order: Order::Jacobi,
            columns: None,
            output_interval: None,
            profile: Profile::Standard,
        };
        let sources = [source("m", &["c.mode"])];
        let ssd = export.ssd(&sources, &connector_names(&sources)).unwrap();
        for line in [
            r#"<ssd:Connector name="m" kind="input"><ssc:Enumeration name="levelType"/></ssd:Connector>"#,
            r#"<ssd:Connector name="level" kind="output"><ssc:Enumeration name="levelType"/></ssd:Connector>"#,
            "</ssd:System>\n  <ssd:Enumerations>\n    <ssc:Enumeration name=\"levelType\">\n      \
             <ssc:Item name=\"low\" value=\"1\"/>\n      <ssc:Item name=\"high\" value=\"2\"/>\n    \
             </ssc:Enumeration>\n  </ssd:Enumerations>\n  <ssd:DefaultExperiment",
        ] {
            assert!(ssd.contains(line), "{line}\n{ssd}");
        }
        // Four connectors and the declaration.
        assert_eq!(ssd.matches("<ssc:Enumeration name=").count(), 5, "{ssd}");
        super::super::xml::parse(&ssd).unwrap();

        // One connector, one type: a signal into an Integer and a Real input is refused.
        let mut mixed = infos.clone();
        mixed
            .get_mut("c")
            .unwrap()
            .variables
            .push(var("u", VarType::Real, Causality::Input, &[]));
        let export = Export {
            infos: &mixed,
            ..export
        };
        let sources = [source("m", &["c.mode", "c.u"])];
        let err = export
            .ssd(&sources, &connector_names(&sources))
            .unwrap_err();
        assert_eq!(
            err,
            "signal 'm' drives 'c.mode' (Enumeration) and 'c.u' (Real): an SSP connector has \
             one type; give each its own signal"
        );
    }
}
