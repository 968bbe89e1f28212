//! Writes an experiment as an SSP 1.0 package: `SystemStructure.ssd`, each instance's FMU
//! under `resources/`, the start values as one system-level parameter set
//! (`resources/parameters.ssv`, names `instance.variable`, values in the variables' own
//! units), and the master's signals as system input connectors whose tables travel in
//! `resources/signals.csv` (an FMPy input file: a jump is a time given twice).

use super::ns::{SSC, SSD as SSD_NS, SSV};
use super::{ANNOTATION, SIGNALS_CSV, SSD};
use crate::config::Config;
use crate::fmi::{ModelInfo, VarType};
use crate::scenario::Source;
use cosim::system::{Order, StartValue, Value, convert};
use quick_xml::escape::escape;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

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
}

const PARAMETERS: &str = "resources/parameters.ssv";

fn connector_type(ty: VarType) -> Option<&'static str> {
    match ty {
        VarType::Real => Some("ssc:Real"),
        VarType::Integer => Some("ssc:Integer"),
        VarType::Boolean => Some("ssc:Boolean"),
        VarType::String => Some("ssc:String"),
        VarType::Enumeration => None,
    }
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
        let ssd = self.ssd(&sources)?;
        let ssv = self.ssv()?;
        let file = std::fs::File::create(out)
            .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        let io = |e: std::io::Error| format!("writing {}: {e}", out.display());
        let zerr = |e: zip::result::ZipError| format!("writing {}: {e}", out.display());
        zip.start_file(SSD, opts).map_err(zerr)?;
        zip.write_all(ssd.as_bytes()).map_err(io)?;
        zip.start_file(PARAMETERS, opts).map_err(zerr)?;
        zip.write_all(ssv.as_bytes()).map_err(io)?;
        if !sources.is_empty() {
            zip.start_file(SIGNALS_CSV, opts).map_err(zerr)?;
            zip.write_all(self.signals_csv(&sources).as_bytes())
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

    fn var(&self, full: &str) -> Result<&crate::fmi::VarInfo, String> {
        let (inst, name) = full
            .split_once('.')
            .ok_or_else(|| format!("'{full}' is not of the form instance.variable"))?;
        self.infos
            .get(inst)
            .and_then(|i| i.variable(name))
            .ok_or_else(|| format!("'{full}': no such variable"))
    }

    fn ssd(&self, sources: &[Source]) -> Result<String, String> {
        let cfg = self.cfg;
        // Each component's connectors: the variables its connections and signals use.
        let mut used: BTreeMap<&str, BTreeMap<String, (&'static str, &'static str)>> =
            BTreeMap::new();
        let mut add = |full: &str, kind: &'static str| -> Result<(), String> {
            let var = self.var(full)?;
            let ty = connector_type(var.ty).ok_or_else(|| {
                format!("'{full}' is an Enumeration: an SSP connector of it needs its type, not exported")
            })?;
            let (inst, name) = full.split_once('.').unwrap_or_default();
            let inst = cfg
                .fmus
                .keys()
                .find(|k| k.as_str() == inst)
                .map(String::as_str)
                .unwrap_or_default();
            used.entry(inst)
                .or_default()
                .insert(name.to_string(), (kind, ty));
            Ok(())
        };
        for c in &cfg.connections {
            add(&c.from, "output")?;
            add(&c.to, "input")?;
        }
        for s in sources {
            for t in &s.targets {
                add(t, "input")?;
            }
        }
        // Recorded outputs become connectors too: SSP tools record connectors.
        for name in cfg.record.iter().flatten() {
            if self
                .var(name)
                .is_ok_and(|v| v.causality == crate::fmi::Causality::Output)
            {
                add(name, "output")?;
            }
        }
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
        if !sources.is_empty() {
            let _ = writeln!(x, "    <ssd:Connectors>");
            for s in sources {
                let _ = writeln!(
                    x,
                    r#"      <ssd:Connector name="{}" kind="input"><ssc:Real/></ssd:Connector>"#,
                    e(&s.name)
                );
            }
            let _ = writeln!(x, "    </ssd:Connectors>");
        }
        let _ = writeln!(
            x,
            r#"    <ssd:ParameterBindings><ssd:ParameterBinding source="{PARAMETERS}"/></ssd:ParameterBindings>"#
        );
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
                        r#"          <ssd:Connector name="{}" kind="{kind}"><{ty}/></ssd:Connector>"#,
                        e(var)
                    );
                }
                let _ = writeln!(x, "        </ssd:Connectors>");
            }
            let _ = writeln!(x, "      </ssd:Component>");
        }
        let _ = writeln!(x, "    </ssd:Elements>");
        let _ = writeln!(x, "    <ssd:Connections>");
        for s in sources {
            for t in &s.targets {
                let (el, conn) = t.split_once('.').unwrap_or_default();
                let _ = writeln!(
                    x,
                    r#"      <ssd:Connection startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                    e(&s.name),
                    e(el),
                    e(conn)
                );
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
        let _ = writeln!(x, "    </ssd:Connections>");
        let _ = writeln!(x, "  </ssd:System>");
        let order = self.order.as_str();
        let _ = writeln!(
            x,
            r#"  <ssd:DefaultExperiment startTime="{}" stopTime="{}">"#,
            self.start_time, self.stop_time
        );
        let _ = writeln!(
            x,
            r#"    <ssd:Annotations><ssc:Annotation type="{ANNOTATION}"><Experiment xmlns="urn:{ANNOTATION}" step="{}" order="{order}" sequence="{}"{}/></ssc:Annotation></ssd:Annotations>"#,
            self.step,
            e(&cfg.sequence.join(" ")),
            cfg.tolerance
                .map(|t| format!(r#" tolerance="{t:?}""#))
                .unwrap_or_default()
        );
        let _ = writeln!(x, "  </ssd:DefaultExperiment>");
        let _ = writeln!(x, "</ssd:SystemStructureDescription>");
        Ok(x)
    }

    /// The start values as one parameter set, the last value per variable, converted to the
    /// variable's unit (so a tool that ignores units reads the right number).
    fn ssv(&self) -> Result<String, String> {
        let mut last: BTreeMap<&str, &StartValue> = BTreeMap::new();
        for (n, v) in self.starts {
            last.insert(n, v);
        }
        let mut x = String::new();
        let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            x,
            r#"<ssv:ParameterSet xmlns:ssv="{SSV}" version="1.0" name="{}">"#,
            escape(self.cfg.scenario.as_str())
        );
        let _ = writeln!(x, "  <ssv:Parameters>");
        for (name, v) in last {
            let var = self.var(name)?;
            let value = match (var.ty, v) {
                (VarType::String, StartValue::Text(t)) => {
                    format!(r#"<ssv:String value="{}"/>"#, escape(t.as_str()))
                }
                _ => match convert(var, name, v)? {
                    Value::Real(r) => format!(r#"<ssv:Real value="{r:?}"/>"#),
                    Value::Integer(i) => format!(r#"<ssv:Integer value="{i}"/>"#),
                    Value::Boolean(b) => format!(r#"<ssv:Boolean value="{b}"/>"#),
                },
            };
            let _ = writeln!(
                x,
                r#"    <ssv:Parameter name="{}">{value}</ssv:Parameter>"#,
                escape(name)
            );
        }
        let _ = writeln!(x, "  </ssv:Parameters>");
        let _ = writeln!(x, "</ssv:ParameterSet>");
        Ok(x)
    }

    /// The signals on one time grid: every breakpoint in the run, twice where a signal jumps
    /// (the value before, then after), and the stop time.
    fn signals_csv(&self, sources: &[Source]) -> String {
        let mut times: Vec<f64> = sources
            .iter()
            .flat_map(|s| s.signal.times().iter().copied())
            .filter(|&t| t > self.start_time && t < self.stop_time)
            .chain([self.start_time, self.stop_time])
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut out = String::from("time");
        for s in sources {
            out.push(',');
            out.push_str(&s.name);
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
