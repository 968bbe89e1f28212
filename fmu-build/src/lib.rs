//! Reads a `modelDescription.xml` and generates the Rust table a model is served from.
//!
//! Build scripts call [`generate`], so the XML is the one source of truth: a variable renamed or
//! renumbered there is renamed or renumbered in the code, and a model that refers to a variable
//! the XML lacks does not compile. `xtask` uses [`parse`] to learn the model identifier.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;

#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub vr: u32,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub ty: String,
    pub causality: String,
    pub variability: String,
    pub initial: String,
    pub start: Option<String>,
    pub description: Option<String>,
    /// `derivative="k"`: this variable is the derivative of variable `k` (1-based).
    pub derivative: Option<usize>,
    pub unit: Option<String>,
    /// The `min` and `max` attributes of the type element (Real, Integer, Enumeration).
    pub min: Option<f64>,
    pub max: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelDescription {
    pub model_name: String,
    pub guid: String,
    pub number_of_event_indicators: usize,
    pub cs_model_identifier: Option<String>,
    pub me_model_identifier: Option<String>,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub log_categories: Vec<String>,
    pub variables: Vec<ScalarVariable>,
    /// Indices (1-based, into `variables`) of the `ModelStructure/Derivatives` unknowns.
    pub derivatives: Vec<usize>,
    pub outputs: Vec<usize>,
}

impl ModelDescription {
    /// The one model identifier (CS and ME must agree: the archive holds one binary).
    pub fn model_identifier(&self) -> Result<&str, String> {
        match (&self.cs_model_identifier, &self.me_model_identifier) {
            (Some(a), Some(b)) if a != b => Err(format!(
                "CoSimulation modelIdentifier '{a}' differs from ModelExchange '{b}'"
            )),
            (Some(a), _) | (None, Some(a)) => Ok(a),
            (None, None) => Err("neither CoSimulation nor ModelExchange is declared".into()),
        }
    }
}

fn attrs(e: &BytesStart<'_>) -> Result<Vec<(String, String)>, String> {
    e.attributes()
        .map(|a| {
            let a = a.map_err(|e| e.to_string())?;
            let k = a.key.into_inner().to_string();
            let v = a
                .normalized_value(XmlVersion::Implicit1_0)
                .map_err(|e| e.to_string())?
                .into_owned();
            Ok((k, v))
        })
        .collect()
}

fn get<'a>(a: &'a [(String, String)], k: &str) -> Option<&'a str> {
    a.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str())
}

/// Default of `initial` when the XML omits it (FMI 2.0 table of section 2.2.7).
fn default_initial(causality: &str, variability: &str) -> &'static str {
    match (causality, variability) {
        (_, "constant") => "exact",
        ("parameter", _) => "exact",
        ("calculatedParameter", _) => "calculated",
        ("output" | "local", _) => "calculated",
        _ => "exact",
    }
}

/// Parses the parts of a model description this project's FMUs rely on.
pub fn parse(xml: &str) -> Result<ModelDescription, String> {
    let mut r = Reader::from_str(xml);
    r.config_mut().trim_text(true);
    let mut md = ModelDescription::default();
    let mut path: Vec<String> = Vec::new();
    let mut current: Option<ScalarVariable> = None;
    loop {
        let ev = r
            .read_event()
            .map_err(|e| format!("XML error at byte {}: {e}", r.buffer_position()))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                if path.pop().as_deref() == Some("ScalarVariable") {
                    let v = current.take().ok_or("unbalanced ScalarVariable")?;
                    if v.ty.is_empty() {
                        return Err(format!("variable '{}' has no type element", v.name));
                    }
                    md.variables.push(v);
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = e.name().into_inner().to_string();
        let a = attrs(e)?;
        let parent = path.last().map(String::as_str);
        match (parent, name.as_str()) {
            (None, "fmiModelDescription") => {
                md.model_name = get(&a, "modelName").unwrap_or_default().into();
                md.guid = get(&a, "guid")
                    .ok_or("fmiModelDescription lacks guid")?
                    .into();
                md.number_of_event_indicators = get(&a, "numberOfEventIndicators")
                    .unwrap_or("0")
                    .parse()
                    .map_err(|_| "numberOfEventIndicators is not a number")?;
            }
            (Some("fmiModelDescription"), "CoSimulation" | "ModelExchange") => {
                let id = get(&a, "modelIdentifier")
                    .ok_or(format!("{name} lacks modelIdentifier"))?
                    .to_string();
                if name == "CoSimulation" {
                    md.cs_model_identifier = Some(id);
                } else {
                    md.me_model_identifier = Some(id);
                }
                md.can_get_and_set_fmu_state |= get(&a, "canGetAndSetFMUstate") == Some("true");
                md.can_serialize_fmu_state |= get(&a, "canSerializeFMUstate") == Some("true");
            }
            (Some("LogCategories"), "Category") => {
                md.log_categories
                    .push(get(&a, "name").ok_or("Category lacks name")?.into());
            }
            (Some("ModelVariables"), "ScalarVariable") => {
                let vname = get(&a, "name")
                    .ok_or("ScalarVariable lacks name")?
                    .to_string();
                let vr = get(&a, "valueReference")
                    .and_then(|v| v.parse().ok())
                    .ok_or(format!("variable '{vname}' lacks a valid valueReference"))?;
                let causality = get(&a, "causality").unwrap_or("local").to_string();
                let variability = get(&a, "variability")
                    .unwrap_or(if causality == "parameter" {
                        "fixed"
                    } else {
                        "continuous"
                    })
                    .to_string();
                let initial = get(&a, "initial")
                    .unwrap_or(default_initial(&causality, &variability))
                    .to_string();
                current = Some(ScalarVariable {
                    name: vname,
                    vr,
                    ty: String::new(),
                    causality,
                    variability,
                    initial,
                    start: None,
                    description: get(&a, "description").map(String::from),
                    derivative: None,
                    unit: None,
                    min: None,
                    max: None,
                });
            }
            (Some("ScalarVariable"), "Real" | "Integer" | "Boolean" | "String" | "Enumeration") => {
                let v = current
                    .as_mut()
                    .ok_or("type element outside ScalarVariable")?;
                v.ty = name.clone();
                v.start = get(&a, "start").map(String::from);
                v.unit = get(&a, "unit").map(String::from);
                for (key, slot) in [("min", &mut v.min), ("max", &mut v.max)] {
                    *slot = match get(&a, key) {
                        Some(t) => Some(t.trim().parse::<f64>().map_err(|_| {
                            format!("variable '{}': {key}=\"{t}\" is not a number", v.name)
                        })?),
                        None => None,
                    };
                }
                v.derivative = match get(&a, "derivative") {
                    Some(d) => Some(d.parse().map_err(|_| {
                        format!("variable '{}': derivative=\"{d}\" is not an index", v.name)
                    })?),
                    None => None,
                };
            }
            (Some("Derivatives" | "Outputs"), "Unknown") => {
                let i: usize = get(&a, "index")
                    .and_then(|v| v.parse().ok())
                    .ok_or("ModelStructure Unknown lacks a valid index")?;
                if parent == Some("Derivatives") {
                    md.derivatives.push(i);
                } else {
                    md.outputs.push(i);
                }
            }
            _ => {}
        }
        if !empty {
            path.push(name);
        } else if name == "ScalarVariable" {
            return Err("empty ScalarVariable element".into());
        }
    }
    check(&md)?;
    Ok(md)
}

fn check(md: &ModelDescription) -> Result<(), String> {
    md.model_identifier()?;
    let mut seen = HashSet::new();
    for v in &md.variables {
        let access = if v.ty == "Enumeration" {
            "Integer"
        } else {
            v.ty.as_str()
        };
        if !seen.insert((access.to_string(), v.vr)) {
            return Err(format!(
                "value reference {} of type {access} is used twice (variable '{}')",
                v.vr, v.name
            ));
        }
    }
    let n = md.variables.len();
    for &i in md.derivatives.iter().chain(&md.outputs) {
        if i == 0 || i > n {
            return Err(format!("ModelStructure index {i} is out of range"));
        }
    }
    for &i in &md.derivatives {
        let d = &md.variables[i - 1];
        match d.derivative {
            Some(k) if k >= 1 && k <= n => {}
            Some(k) => {
                return Err(format!(
                    "'{}': derivative index {k} is out of range",
                    d.name
                ));
            }
            None => {
                return Err(format!(
                    "'{}' is listed as a derivative but has no derivative attribute",
                    d.name
                ));
            }
        }
    }
    Ok(())
}

/// Rust constant name of a variable: `K_c` → `K_C`, `d_psi` → `D_PSI`.
pub fn const_name(var: &str) -> String {
    let mut s: String = var
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

fn variant(kind: &str, value: &str) -> Result<String, String> {
    let mut c = value.chars();
    let first = c
        .next()
        .ok_or(format!("empty {kind}"))?
        .to_ascii_uppercase();
    let v = format!("{first}{}", c.as_str());
    let known: &[&str] = match kind {
        "causality" => &[
            "Parameter",
            "CalculatedParameter",
            "Input",
            "Output",
            "Local",
            "Independent",
        ],
        "variability" => &["Constant", "Fixed", "Tunable", "Discrete", "Continuous"],
        _ => &["Exact", "Approx", "Calculated"],
    };
    if known.contains(&v.as_str()) {
        Ok(v)
    } else {
        Err(format!("unknown {kind} '{value}'"))
    }
}

/// The Rust source of the model's table (`DESCRIPTION`, `VARIABLES`, `vr::*`).
pub fn render(md: &ModelDescription) -> Result<String, String> {
    let mut s = String::new();
    let id = md.model_identifier()?;
    let n_states = md.derivatives.len();
    writeln!(
        s,
        "// Generated from modelDescription.xml by fmu-build. Do not edit."
    )
    .unwrap();
    writeln!(s, "pub const MODEL_IDENTIFIER: &str = {id:?};").unwrap();
    writeln!(s, "pub const GUID: &str = {:?};", md.guid).unwrap();
    writeln!(s, "pub const N_STATES: usize = {n_states};").unwrap();
    writeln!(
        s,
        "pub const N_EVENT_INDICATORS: usize = {};",
        md.number_of_event_indicators
    )
    .unwrap();
    writeln!(
        s,
        "pub static VARIABLES: [::fmu_export::Variable; {}] = [",
        md.variables.len()
    )
    .unwrap();
    for v in &md.variables {
        writeln!(
            s,
            "    ::fmu_export::Variable {{ name: {:?}, vr: {}, ty: ::fmu_export::VarType::{}, \
             causality: ::fmu_export::Causality::{}, variability: ::fmu_export::Variability::{}, \
             initial: ::fmu_export::Initial::{}, start: {:?}, min: {:?}, max: {:?} }},",
            v.name,
            v.vr,
            v.ty,
            variant("causality", &v.causality)?,
            variant("variability", &v.variability)?,
            variant("initial", &v.initial)?,
            v.start.as_deref(),
            v.min,
            v.max,
        )
        .unwrap();
    }
    writeln!(s, "];").unwrap();
    writeln!(
        s,
        "pub static DESCRIPTION: ::fmu_export::ModelDescription = ::fmu_export::ModelDescription {{\n    \
         model_name: {:?}, model_identifier: {id:?}, guid: {:?},\n    co_simulation: {}, model_exchange: {},\n    \
         can_get_and_set_fmu_state: {}, can_serialize_fmu_state: {},\n    \
         number_of_continuous_states: {n_states}, number_of_event_indicators: {},\n    \
         log_categories: &{:?},\n    variables: &VARIABLES,\n}};",
        md.model_name,
        md.guid,
        md.cs_model_identifier.is_some(),
        md.me_model_identifier.is_some(),
        md.can_get_and_set_fmu_state,
        md.can_serialize_fmu_state,
        md.number_of_event_indicators,
        md.log_categories,
    )
    .unwrap();
    writeln!(
        s,
        "/// Value references, one constant per variable, named after it."
    )
    .unwrap();
    writeln!(s, "#[allow(dead_code)]\npub mod vr {{").unwrap();
    let mut names = HashSet::new();
    for v in &md.variables {
        let c = const_name(&v.name);
        if !names.insert(c.clone()) {
            return Err(format!("variable names collide as Rust constant {c}"));
        }
        if let Some(d) = &v.description {
            writeln!(s, "    /// {d}").unwrap();
        }
        writeln!(s, "    pub const {c}: u32 = {};", v.vr).unwrap();
    }
    writeln!(s, "}}").unwrap();
    writeln!(
        s,
        "/// State vector layout: value references of the states, in derivative order."
    )
    .unwrap();
    let states: Vec<String> = md
        .derivatives
        .iter()
        .map(|&i| format!("{:?}", state_of(md, i)))
        .collect();
    writeln!(
        s,
        "pub const STATE_NAMES: [&str; {n_states}] = [{}];",
        states.join(", ")
    )
    .unwrap();
    Ok(s)
}

/// Name of the state whose derivative is variable `i` (1-based), via `derivative="k"`.
fn state_of(md: &ModelDescription, i: usize) -> String {
    let k = md.variables[i - 1].derivative.expect("checked by parse");
    md.variables[k - 1].name.clone()
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The variables as an HTML table, for the FMU's documentation (so the page cannot drift
/// from the model description it ships with).
pub fn variables_html(md: &ModelDescription) -> String {
    let mut s = String::from(
        "<table>\n<tr><th>name</th><th>causality</th><th>variability</th><th>type</th>\
         <th>unit</th><th>start</th><th>description</th></tr>\n",
    );
    let mut rows: Vec<&ScalarVariable> = md.variables.iter().collect();
    let rank = |c: &str| match c {
        "input" => 0,
        "output" => 1,
        "parameter" => 2,
        _ => 3,
    };
    rows.sort_by_key(|v| rank(&v.causality));
    for v in rows {
        writeln!(
            s,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape_html(&v.name),
            v.causality,
            v.variability,
            v.ty,
            escape_html(v.unit.as_deref().unwrap_or("")),
            escape_html(v.start.as_deref().unwrap_or("")),
            escape_html(v.description.as_deref().unwrap_or("")),
        )
        .unwrap();
    }
    s.push_str("</table>\n");
    s
}

/// Build-script entry: reads `xml`, writes `$OUT_DIR/<out_name>`, and tells Cargo to rerun
/// when the XML changes.
pub fn generate(xml: impl AsRef<Path>, out_name: &str) {
    let xml = xml.as_ref();
    println!("cargo:rerun-if-changed={}", xml.display());
    let text = std::fs::read_to_string(xml)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", xml.display()));
    let md = parse(&text).unwrap_or_else(|e| panic!("{}: {e}", xml.display()));
    let src = render(&md).unwrap_or_else(|e| panic!("{}: {e}", xml.display()));
    let out = Path::new(&std::env::var("OUT_DIR").expect("OUT_DIR is set by Cargo")).join(out_name);
    std::fs::write(&out, src).unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="M" canGetAndSetFMUstate="true"/>
  <CoSimulation modelIdentifier="M" canSerializeFMUstate="true"/>
  <LogCategories><Category name="logEvents"/></LogCategories>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="tunable" description="gain &amp; more"><Real start="2.5"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="0" causality="parameter"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/></Outputs>
    <Derivatives><Unknown index="2"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_attributes_defaults_and_structure() {
        let md = parse(XML).unwrap();
        assert_eq!(md.model_identifier().unwrap(), "M");
        assert_eq!(md.guid, "{g}");
        assert_eq!(md.number_of_event_indicators, 2);
        assert!(md.can_get_and_set_fmu_state && md.can_serialize_fmu_state);
        assert_eq!(md.variables.len(), 4);
        let d = &md.variables[1];
        assert_eq!(
            (d.causality.as_str(), d.variability.as_str()),
            ("local", "continuous")
        );
        assert_eq!(d.initial, "calculated");
        let k = &md.variables[2];
        assert_eq!(
            (k.initial.as_str(), k.start.as_deref()),
            ("exact", Some("2.5"))
        );
        assert_eq!(k.description.as_deref(), Some("gain & more"));
        assert_eq!(md.variables[3].variability, "fixed");
        assert_eq!(md.derivatives, vec![2]);
        assert_eq!(md.outputs, vec![1]);
        let src = render(&md).unwrap();
        let html = variables_html(&md);
        assert!(html.contains("<td><code>k</code></td><td>parameter</td><td>tunable</td><td>Real</td><td></td><td>2.5</td><td>gain &amp; more</td>"), "{html}");
        // Rows by causality, stable within one: x (output), k, mode (parameters), then the local
        // der(x), which the XML lists second, so only the sort puts it last.
        let row = |name: &str| html.find(&format!("<code>{name}</code>")).unwrap();
        assert!(
            row("x") < row("k") && row("k") < row("mode") && row("mode") < row("der(x)"),
            "outputs, parameters, locals: {html}"
        );
        assert!(src.contains("pub const DER_X_: u32 = 1;"));
        assert!(src.contains("pub const STATE_NAMES: [&str; 1] = [\"x\"];"));
    }

    #[test]
    fn rejects_inconsistent_descriptions() {
        let dup = XML.replace(
            r#"name="k" valueReference="2""#,
            r#"name="k" valueReference="1""#,
        );
        assert!(parse(&dup).unwrap_err().contains("used twice"));
        let ids = XML.replace(
            r#"<CoSimulation modelIdentifier="M""#,
            r#"<CoSimulation modelIdentifier="N""#,
        );
        assert!(parse(&ids).unwrap_err().contains("differs"));
        let bad = XML.replace(r#"<Unknown index="2"/>"#, r#"<Unknown index="9"/>"#);
        assert!(parse(&bad).unwrap_err().contains("out of range"));
        assert!(parse("<fmiModelDescription").is_err());
        let noder = XML.replace(r#"<Real derivative="1"/>"#, "<Real/>");
        assert!(
            parse(&noder)
                .unwrap_err()
                .contains("no derivative attribute")
        );
    }
}
