//! Generates the Rust tables a model is served from, from its `modelDescription.xml` read by the
//! project's one reader (`fmi-schema`, which the importer uses too).
//!
//! Build scripts call [`generate`], so the XML is the one source of truth: a variable renamed or
//! renumbered there is renamed or renumbered in the code, and a model that refers to a variable
//! the XML lacks does not compile; [`generate_starts`] gives a plain-Rust model its defaults.
//! `xtask` uses [`parse`] to learn the model identifier and [`variables_html`] for the page.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

pub use fmi_schema::{Causality, Description, Initial, VarInfo, VarType, Variability};

/// Reads a model description and checks what the export layer relies on beyond the standard:
/// one model identifier for both interfaces, one variable per value reference and access type
/// (the layer serves no aliases), every listed derivative naming its state, and every declared
/// range holding its variable's start (a default the FMU itself would refuse is a build error).
pub fn parse(xml: &str) -> Result<Description, String> {
    let md = fmi_schema::parse(xml).map_err(|e| match e {
        fmi_schema::ParseError::Version(v) => format!(
            "fmiVersion {} is not 2.0",
            v.as_deref().unwrap_or("(absent)")
        ),
        fmi_schema::ParseError::Invalid(reason) => reason,
    })?;
    check(&md)?;
    Ok(md)
}

fn check(md: &Description) -> Result<(), String> {
    md.model_identifier()?;
    let vars = &md.info.variables;
    let mut seen = HashSet::new();
    for v in vars {
        if !seen.insert((v.ty.access(), v.vr)) {
            return Err(format!(
                "value reference {} of type {:?} is used twice (variable '{}')",
                v.vr,
                v.ty.access(),
                v.name
            ));
        }
    }
    for v in vars {
        check_range(v)?;
    }
    let n = vars.len();
    for &i in &md.derivatives {
        let d = vars
            .get(i)
            .ok_or(format!("ModelStructure index {} is out of range", i + 1))?;
        match d.derivative {
            Some(k) if k < n => {}
            Some(k) => {
                return Err(format!(
                    "'{}': derivative index {} is out of range",
                    d.name,
                    k + 1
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

/// A range is a range (min <= max) and holds the start value, if the variable has both.
fn check_range(v: &VarInfo) -> Result<(), String> {
    let (lo, hi) = (
        v.min.unwrap_or(f64::NEG_INFINITY),
        v.max.unwrap_or(f64::INFINITY),
    );
    if lo > hi {
        return Err(format!("'{}': min {lo} exceeds max {hi}", v.name));
    }
    let start = v
        .start
        .as_deref()
        .and_then(|s| s.trim().parse::<f64>().ok());
    match start {
        Some(x) if !(lo..=hi).contains(&x) => Err(format!(
            "'{}': start {x} is outside its range [{lo}, {hi}]",
            v.name
        )),
        _ => Ok(()),
    }
}

/// `[min, max]` of a variable with a declared bound, for the documentation ("" without one).
fn range_text(v: &VarInfo) -> String {
    let bound = |b: Option<f64>, none: &str| b.map_or(none.to_string(), |b| b.to_string());
    match (v.min, v.max) {
        (None, None) => String::new(),
        (lo, hi) => format!("[{}, {}]", bound(lo, "−∞"), bound(hi, "∞")),
    }
}

/// The `initial` of `v`: its attribute, else the standard's default.
fn initial(v: &VarInfo) -> Initial {
    v.initial
        .unwrap_or_else(|| fmi_schema::default_initial(v.causality, v.variability))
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

/// The Rust source of the model's table (`DESCRIPTION`, `VARIABLES`, `vr::*`).
pub fn render(md: &Description) -> Result<String, String> {
    let mut s = String::new();
    let id = md.model_identifier()?;
    let info = &md.info;
    let n_states = md.derivatives.len();
    writeln!(
        s,
        "// Generated from modelDescription.xml by fmu-build. Do not edit."
    )
    .unwrap();
    writeln!(s, "pub const MODEL_IDENTIFIER: &str = {id:?};").unwrap();
    writeln!(s, "pub const GUID: &str = {:?};", info.guid).unwrap();
    writeln!(s, "pub const N_STATES: usize = {n_states};").unwrap();
    writeln!(
        s,
        "pub const N_EVENT_INDICATORS: usize = {};",
        info.n_event_indicators
    )
    .unwrap();
    writeln!(
        s,
        "pub static VARIABLES: [::fmu_export::Variable; {}] = [",
        info.variables.len()
    )
    .unwrap();
    for v in &info.variables {
        writeln!(
            s,
            "    ::fmu_export::Variable {{ name: {:?}, vr: {}, ty: ::fmu_export::VarType::{:?}, \
             causality: ::fmu_export::Causality::{:?}, variability: ::fmu_export::Variability::{:?}, \
             initial: ::fmu_export::Initial::{:?}, start: {:?}, min: {:?}, max: {:?} }},",
            v.name,
            v.vr,
            v.ty,
            v.causality,
            v.variability,
            initial(v),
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
        info.model_name,
        info.guid,
        info.cs_model_identifier.is_some(),
        info.me_model_identifier.is_some(),
        md.can_get_and_set_fmu_state,
        md.can_serialize_fmu_state,
        info.n_event_indicators,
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
    for v in &info.variables {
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
        .map(|&i| {
            let k = info.variables[i].derivative.expect("checked by parse");
            format!("{:?}", info.variables[k].name)
        })
        .collect();
    writeln!(
        s,
        "pub const STATE_NAMES: [&str; {n_states}] = [{}];",
        states.join(", ")
    )
    .unwrap();
    Ok(s)
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The variables as an HTML table, for the FMU's documentation (so the page cannot drift
/// from the model description it ships with).
pub fn variables_html(md: &Description) -> String {
    let mut s = String::from(
        "<table>\n<tr><th>name</th><th>causality</th><th>variability</th><th>type</th>\
         <th>unit</th><th>start</th><th>range</th><th>description</th></tr>\n",
    );
    let mut rows: Vec<&VarInfo> = md.info.variables.iter().collect();
    let rank = |c: Causality| match c {
        Causality::Input => 0,
        Causality::Output => 1,
        Causality::Parameter => 2,
        _ => 3,
    };
    rows.sort_by_key(|v| rank(v.causality));
    for v in rows {
        writeln!(
            s,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape_html(&v.name),
            fmi_schema::causality_text(v.causality),
            fmi_schema::variability_text(v.variability),
            v.ty,
            escape_html(v.unit.as_deref().unwrap_or("")),
            escape_html(v.start.as_deref().unwrap_or("")),
            range_text(v),
            escape_html(v.description.as_deref().unwrap_or("")),
        )
        .unwrap();
    }
    s.push_str("</table>\n");
    s
}

/// The start values of the parameters, as Rust constants: `REAL_STARTS`, `INTEGER_STARTS`
/// (Integer and Enumeration) and `BOOLEAN_STARTS`, each a list of (name, value), and
/// `REAL_RANGES`, (name, min, max) of the Real parameters (an undeclared bound infinite). A
/// plain-Rust model takes its defaults and checks its values from these, so the XML is the one
/// place a default or a range is written.
pub fn render_starts(md: &Description) -> Result<String, String> {
    let bound = |b: Option<f64>, none: &str| b.map_or(none.to_string(), |b| format!("{b:?}"));
    let mut ranges = Vec::new();
    let mut reals = Vec::new();
    let mut integers = Vec::new();
    let mut booleans = Vec::new();
    for v in md
        .info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        let Some(start) = v.start.as_deref().map(str::trim) else {
            return Err(format!("parameter '{}' has no start value", v.name));
        };
        let bad = |what: &str| format!("parameter '{}': start=\"{start}\" is not {what}", v.name);
        match v.ty {
            VarType::Real => {
                let x: f64 = start.parse().map_err(|_| bad("a number"))?;
                if !x.is_finite() {
                    return Err(bad("finite"));
                }
                reals.push(format!("({:?}, {x:?})", v.name));
                ranges.push(format!(
                    "({:?}, {}, {})",
                    v.name,
                    bound(v.min, "f64::NEG_INFINITY"),
                    bound(v.max, "f64::INFINITY")
                ));
            }
            VarType::Integer | VarType::Enumeration => {
                let i: i32 = start.parse().map_err(|_| bad("an integer"))?;
                integers.push(format!("({:?}, {i})", v.name));
            }
            VarType::Boolean => {
                let b = match start {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(bad("a boolean")),
                };
                booleans.push(format!("({:?}, {b})", v.name));
            }
            VarType::String => {}
        }
    }
    let list = |ty: &str, name: &str, items: &[String]| {
        format!(
            "/// (name, start) of every {ty} parameter of the model description.\n\
             pub const {name}: [(&str, {ty}); {}] = [{}];\n",
            items.len(),
            items.join(", ")
        )
    };
    let lookup = |ty: &str, fun: &str, list: &str, kind: &str| {
        format!(
            "/// The start of the {kind} parameter `name`; a name the model description lacks is a \
             bug of the model's table.\n\
             pub fn {fun}(name: &str) -> {ty} {{\n    {list}.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)\n        \
             .unwrap_or_else(|| panic!(\"{model}.xml declares no {kind} parameter {{name}}\"))\n}}\n",
            model = md.info.model_name
        )
    };
    let range_list = format!(
        "/// (name, min, max) of every Real parameter of the model description; an undeclared \
         bound is infinite.\n\
         pub const REAL_RANGES: [(&str, f64, f64); {}] = [{}];\n\
         /// Why `v` cannot be the Real parameter `name`: outside its declared range (`None` \
         inside it, or for a name that is no Real parameter).\n\
         pub fn outside_range(name: &str, v: f64) -> Option<String> {{\n    \
         let &(_, lo, hi) = REAL_RANGES.iter().find(|(n, ..)| *n == name)?;\n    \
         (!(lo..=hi).contains(&v)).then(|| format!(\"{{v}} is outside its declared range [{{lo}}, {{hi}}]\"))\n}}\n",
        ranges.len(),
        ranges.join(", ")
    );
    Ok(format!(
        "// Generated from modelDescription.xml by fmu-build. Do not edit.\n{}{}{}{}{}{}{}",
        list("f64", "REAL_STARTS", &reals),
        range_list,
        list("i32", "INTEGER_STARTS", &integers),
        list("bool", "BOOLEAN_STARTS", &booleans),
        lookup("f64", "real_start", "REAL_STARTS", "Real"),
        lookup("i32", "integer_start", "INTEGER_STARTS", "Integer"),
        lookup("bool", "boolean_start", "BOOLEAN_STARTS", "Boolean"),
    ))
}

/// Build-script entry: reads `xml`, writes `$OUT_DIR/<out_name>`, and tells Cargo to rerun
/// when the XML changes.
pub fn generate(xml: impl AsRef<Path>, out_name: &str) {
    write_generated(xml.as_ref(), out_name, render);
}

/// Build-script entry for a plain-Rust model: the parameters' start values
/// ([`render_starts`]) in `$OUT_DIR/<out_name>`.
pub fn generate_starts(xml: impl AsRef<Path>, out_name: &str) {
    write_generated(xml.as_ref(), out_name, render_starts);
}

fn write_generated(xml: &Path, out_name: &str, render: fn(&Description) -> Result<String, String>) {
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
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="tunable" description="gain &amp; more"><Real start="2.5" min="0" max="10"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="0" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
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
        assert_eq!(md.info.guid, "{g}");
        assert_eq!(md.info.n_event_indicators, 2);
        assert!(md.can_get_and_set_fmu_state && md.can_serialize_fmu_state);
        let vars = &md.info.variables;
        assert_eq!(vars.len(), 4);
        let d = &vars[1];
        assert_eq!(
            (d.causality, d.variability),
            (Causality::Local, Variability::Continuous)
        );
        assert_eq!(initial(d), Initial::Calculated);
        let k = &vars[2];
        assert_eq!(
            (initial(k), k.start.as_deref()),
            (Initial::Exact, Some("2.5"))
        );
        assert_eq!(k.description.as_deref(), Some("gain & more"));
        assert_eq!(vars[3].variability, Variability::Fixed);
        assert_eq!(md.derivatives, vec![1]);
        assert_eq!(md.info.outputs.len(), 1);
        assert_eq!(md.log_categories, ["logEvents"]);
        let src = render(&md).unwrap();
        let html = variables_html(&md);
        assert!(html.contains("<td><code>k</code></td><td>parameter</td><td>tunable</td><td>Real</td><td></td><td>2.5</td><td>[0, 10]</td><td>gain &amp; more</td>"), "{html}");
        // No range, an empty cell; one bound, the other infinite.
        assert!(html.contains("<td>1</td><td></td><td></td></tr>"), "{html}");
        let half = parse(&XML.replace(r#" min="0" max="10""#, r#" min="0""#)).unwrap();
        assert!(variables_html(&half).contains("<td>[0, ∞]</td>"));
        assert!(
            src.contains("initial: ::fmu_export::Initial::Calculated"),
            "{src}"
        );
        assert!(src.contains("ty: ::fmu_export::VarType::Real, causality: ::fmu_export::Causality::Parameter, variability: ::fmu_export::Variability::Tunable"), "{src}");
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
    fn parameter_starts_become_typed_constants() {
        let md = parse(XML).unwrap();
        let src = render_starts(&md).unwrap();
        assert!(
            src.contains(r#"pub const REAL_STARTS: [(&str, f64); 1] = [("k", 2.5)];"#),
            "{src}"
        );
        assert!(src.contains(r#"pub const INTEGER_STARTS: [(&str, i32); 1] = [("mode", 1)];"#));
        assert!(src.contains("pub const BOOLEAN_STARTS: [(&str, bool); 0] = [];"));
        assert!(
            src.contains("pub fn real_start(name: &str) -> f64"),
            "{src}"
        );
        assert!(src.contains("M.xml declares no Real parameter"), "{src}");
        assert!(
            src.contains(r#"pub const REAL_RANGES: [(&str, f64, f64); 1] = [("k", 0.0, 10.0)];"#),
            "{src}"
        );
        assert!(src.contains("pub fn outside_range(name: &str, v: f64) -> Option<String>"));
        let open = parse(&XML.replace(r#" min="0" max="10""#, "")).unwrap();
        assert!(
            render_starts(&open)
                .unwrap()
                .contains(r#"[("k", f64::NEG_INFINITY, f64::INFINITY)]"#)
        );
        let bad = parse(&XML.replace(r#"start="2.5""#, r#"start="2,5""#)).unwrap();
        assert!(
            render_starts(&bad)
                .unwrap_err()
                .contains("parameter 'k': start=\"2,5\"")
        );
        let none = parse(&XML.replace(r#"start="2.5""#, "")).unwrap();
        assert!(
            render_starts(&none)
                .unwrap_err()
                .contains("'k' has no start value")
        );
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
        let bad = XML.replace(
            r#"<Derivatives><Unknown index="2"/>"#,
            r#"<Derivatives><Unknown index="9"/>"#,
        );
        assert!(parse(&bad).unwrap_err().contains("out of range"));
        assert!(parse("<fmiModelDescription").is_err());
        // A default outside its own range, and a range that is none.
        let outside = XML.replace(r#"start="2.5""#, r#"start="12.5""#);
        assert_eq!(
            parse(&outside).unwrap_err(),
            "'k': start 12.5 is outside its range [0, 10]"
        );
        let inverted = XML.replace(r#"min="0" max="10""#, r#"min="10" max="0""#);
        assert_eq!(parse(&inverted).unwrap_err(), "'k': min 10 exceeds max 0");
        let noder = XML.replace(r#"<Real derivative="1"/>"#, "<Real/>");
        assert!(
            parse(&noder)
                .unwrap_err()
                .contains("no derivative attribute")
        );
    }
}
