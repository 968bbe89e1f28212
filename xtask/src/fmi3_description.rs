//! The FMI 3.0 `modelDescription.xml` of a model, written from its FMI 2.0 one, so the
//! project's one source of truth (`modelDescription/*.xml`) describes both archives.
//!
//! The translation is mechanical and total: every element the FMI 2.0 description uses is
//! carried over (units and display units, enumeration types, log categories, the default
//! experiment, each variable with its attributes, the model structure), value references are
//! renumbered by the FMI 3.0 binding's rule ([`fmu_export::fmi3::vr`]), and what FMI 3.0 asks
//! for beyond FMI 2.0 is added: the independent variable `time` and one `Float64` variable per
//! event indicator. The capability flags say what the FMI 3.0 binding does, not more:
//! Co-Simulation without event mode, early return or intermediate update, no directional
//! derivatives. Anything this reader does not know is an error rather than silently dropped.

use std::collections::HashMap;
use std::fmt::Write as _;

use fmu_export::fmi3::vr;
use quick_xml::Reader;
use quick_xml::events::Event;

use fmu_build::VarType;

/// One element of the source document: name, attributes in document order, children.
#[derive(Debug, Default)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn element(e: &quick_xml::events::BytesStart<'_>) -> Result<Element, String> {
    let name = e.local_name().into_inner().to_owned();
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| format!("<{name}>: malformed attribute: {err}"))?;
        let key = a.key.local_name().into_inner().to_owned();
        let value = a
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|err| format!("<{name}> attribute {key}: {err}"))?
            .into_owned();
        attrs.push((key, value));
    }
    Ok(Element {
        name,
        attrs,
        children: Vec::new(),
    })
}

/// Reads the document into a tree (text content is ignored: the FMI 2.0 schema has none).
fn tree(xml: &str) -> Result<Element, String> {
    let mut reader = Reader::from_str(xml);
    let mut stack: Vec<Element> = vec![Element::default()];
    loop {
        let pos = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| format!("XML syntax error near byte {pos}: {e}"))?;
        match event {
            Event::Start(e) => stack.push(element(&e)?),
            Event::Empty(e) => {
                let el = element(&e)?;
                stack.last_mut().ok_or("unbalanced tags")?.children.push(el);
            }
            Event::End(_) => {
                let done = stack.pop().ok_or("unbalanced end tag")?;
                stack
                    .last_mut()
                    .ok_or("unbalanced end tag")?
                    .children
                    .push(done);
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let mut root = stack.pop().ok_or("empty document")?;
    if !stack.is_empty() {
        return Err("the document ends inside an element".into());
    }
    root.children
        .pop()
        .filter(|r| r.name == "fmiModelDescription")
        .ok_or_else(|| "the root element is not <fmiModelDescription>".into())
}

/// Text for an attribute value in double quotes.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// ` key="value"` for each pair whose value is present.
fn attrs(pairs: &[(&str, Option<String>)]) -> String {
    let mut s = String::new();
    for (k, v) in pairs {
        if let Some(v) = v {
            write!(s, " {k}=\"{}\"", escape(v)).unwrap();
        }
    }
    s
}

/// The FMI 3.0 element of an FMI 2.0 type element.
fn type_name(fmi2: &str) -> Result<&'static str, String> {
    Ok(match fmi2 {
        "Real" => "Float64",
        "Integer" => "Int32",
        "Boolean" => "Boolean",
        "String" => "String",
        "Enumeration" => "Enumeration",
        other => return Err(format!("unknown variable type <{other}>")),
    })
}

fn var_type(fmi2: &str) -> VarType {
    match fmi2 {
        "Real" => VarType::Real,
        "Integer" => VarType::Integer,
        "Boolean" => VarType::Boolean,
        "Enumeration" => VarType::Enumeration,
        _ => VarType::String,
    }
}

/// The attributes of a type element that FMI 3.0 keeps under the same name.
const TYPE_ATTRIBUTES: [&str; 9] = [
    "declaredType",
    "quantity",
    "unit",
    "displayUnit",
    "relativeQuantity",
    "min",
    "max",
    "nominal",
    "unbounded",
];

/// The variables of the source, each with its type element and FMI 3.0 value reference.
struct Var<'a> {
    sv: &'a Element,
    ty: &'a Element,
    vr3: u32,
}

/// `index` (1-based, as FMI 2.0 writes it) to the FMI 3.0 value reference of that variable.
fn by_index(vars: &[Var<'_>], index: &str, what: &str) -> Result<u32, String> {
    let i: usize = index
        .trim()
        .parse()
        .map_err(|_| format!("{what}: index '{index}' is not a number"))?;
    i.checked_sub(1)
        .and_then(|i| vars.get(i))
        .map(|v| v.vr3)
        .ok_or_else(|| format!("{what}: index {i} names no variable"))
}

/// A dependency list of indices as a list of value references.
fn dependencies(vars: &[Var<'_>], list: &str, what: &str) -> Result<String, String> {
    list.split_whitespace()
        .map(|i| by_index(vars, i, what).map(|v| v.to_string()))
        .collect::<Result<Vec<_>, _>>()
        .map(|v| v.join(" "))
}

/// Writes `<Tag valueReference=".." [dependencies=".." dependenciesKind=".."]/>` per unknown
/// (but those `skip` names).
fn unknowns(
    out: &mut String,
    vars: &[Var<'_>],
    list: Option<&Element>,
    tag: &str,
    skip: &dyn Fn(u32) -> bool,
) -> Result<(), String> {
    for u in list.into_iter().flat_map(|l| l.children_named("Unknown")) {
        let index = u
            .attr("index")
            .ok_or(format!("<{tag}>: an Unknown without index"))?;
        let vr3 = by_index(vars, index, tag)?;
        if skip(vr3) {
            continue;
        }
        let deps = u
            .attr("dependencies")
            .map(|d| dependencies(vars, d, tag))
            .transpose()?;
        writeln!(
            out,
            "    <{tag} valueReference=\"{vr3}\"{}/>",
            attrs(&[
                ("dependencies", deps),
                (
                    "dependenciesKind",
                    u.attr("dependenciesKind").map(str::to_string)
                ),
            ])
        )
        .unwrap();
    }
    Ok(())
}

/// The FMI 3.0 model description of the FMI 2.0 document `fmi2_xml` (which must pass
/// [`fmu_build::parse`], the checks every build of the model makes).
pub fn model_description(fmi2_xml: &str) -> Result<String, String> {
    write(fmi2_xml, None)
}

/// The same model as FMI 3.0 Scheduled Execution only: one periodic input clock `sample`
/// (value reference [`vr::SAMPLE_CLOCK`]) whose interval is the Real parameter `period`, the
/// model's inputs and outputs clocked by it (inputs become discrete: they are read at the
/// ticks), and the clocked outputs out of the initial unknowns (they are computed at the ticks,
/// not in initialization). The model's `Model::SAMPLE_PERIOD` must name the same parameter.
pub fn scheduled_description(fmi2_xml: &str, period: &str) -> Result<String, String> {
    write(fmi2_xml, Some(period))
}

fn write(fmi2_xml: &str, scheduled: Option<&str>) -> Result<String, String> {
    let md = fmu_build::parse(fmi2_xml)?;
    if let Some(period) = scheduled {
        let p = md.info.variables.iter().find(|v| v.name == period);
        if !p.is_some_and(|v| {
            v.ty == VarType::Real && v.causality == fmu_build::Causality::Parameter
        }) {
            return Err(format!("the sample period '{period}' is no Real parameter"));
        }
        if md.info.cs_model_identifier.is_none() {
            return Err("Scheduled Execution takes the Co-Simulation model identifier".into());
        }
    }
    let root = tree(fmi2_xml)?;
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let get = |k: &str| root.attr(k).map(str::to_string);
    writeln!(
        out,
        "<fmiModelDescription\n  fmiVersion=\"3.0\"{}>",
        [
            ("modelName", get("modelName")),
            ("instantiationToken", get("guid")),
            ("description", get("description")),
            ("author", get("author")),
            ("version", get("version")),
            ("copyright", get("copyright")),
            ("license", get("license")),
            ("generationTool", get("generationTool")),
            ("variableNamingConvention", get("variableNamingConvention")),
        ]
        .iter()
        .filter_map(|(k, v)| v.as_ref().map(|v| format!("\n  {k}=\"{}\"", escape(v))))
        .collect::<String>()
    )
    .unwrap();

    // Interfaces: what the FMI 3.0 binding implements.
    let flag = |e: &Element, k: &str| e.attr(k).map(|v| v == "true" || v == "1");
    let common = |e: &Element| {
        vec![
            (
                "modelIdentifier",
                e.attr("modelIdentifier").map(str::to_string),
            ),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                flag(e, "canBeInstantiatedOnlyOncePerProcess")
                    .filter(|&b| b)
                    .map(|b| b.to_string()),
            ),
            (
                "canGetAndSetFMUState",
                Some(flag(e, "canGetAndSetFMUstate").unwrap_or(false).to_string()),
            ),
            (
                "canSerializeFMUState",
                Some(flag(e, "canSerializeFMUstate").unwrap_or(false).to_string()),
            ),
            ("providesDirectionalDerivatives", Some("false".into())),
            ("providesAdjointDerivatives", Some("false".into())),
        ]
    };
    if scheduled.is_some() {
        let cs = root.child("CoSimulation").ok_or("no <CoSimulation>")?;
        writeln!(out, "  <ScheduledExecution{}/>", attrs(&common(cs))).unwrap();
    }
    if let Some(me) = root.child("ModelExchange").filter(|_| scheduled.is_none()) {
        let mut a = common(me);
        let not_needed = flag(me, "completedIntegratorStepNotNeeded").unwrap_or(false);
        a.push((
            "needsCompletedIntegratorStep",
            Some((!not_needed).to_string()),
        ));
        a.push(("providesEvaluateDiscreteStates", Some("false".into())));
        writeln!(out, "  <ModelExchange{}/>", attrs(&a)).unwrap();
    }
    if let Some(cs) = root.child("CoSimulation").filter(|_| scheduled.is_none()) {
        let mut a = common(cs);
        a.push((
            "canHandleVariableCommunicationStepSize",
            Some(
                flag(cs, "canHandleVariableCommunicationStepSize")
                    .unwrap_or(false)
                    .to_string(),
            ),
        ));
        a.push(("maxOutputDerivativeOrder", Some("0".into())));
        a.push(("providesIntermediateUpdate", Some("false".into())));
        a.push(("mightReturnEarlyFromDoStep", Some("false".into())));
        a.push((
            "canReturnEarlyAfterIntermediateUpdate",
            Some("false".into()),
        ));
        a.push(("hasEventMode", Some("false".into())));
        a.push(("providesEvaluateDiscreteStates", Some("false".into())));
        writeln!(out, "  <CoSimulation{}/>", attrs(&a)).unwrap();
    }

    // Units: the same elements and attributes in both versions.
    let mut units = Vec::new();
    if let Some(defs) = root.child("UnitDefinitions") {
        out.push_str("  <UnitDefinitions>\n");
        for u in defs.children_named("Unit") {
            let name = u.attr("name").ok_or("a <Unit> without name")?;
            units.push(name.to_string());
            write!(out, "    <Unit name=\"{}\">", escape(name)).unwrap();
            for c in &u.children {
                if c.name != "BaseUnit" && c.name != "DisplayUnit" {
                    return Err(format!(
                        "<Unit name=\"{name}\">: unknown child <{}>",
                        c.name
                    ));
                }
                let a: Vec<(&str, Option<String>)> = c
                    .attrs
                    .iter()
                    .map(|(k, v)| (k.as_str(), Some(v.clone())))
                    .collect();
                write!(out, "<{}{}/>", c.name, attrs(&a)).unwrap();
            }
            out.push_str("</Unit>\n");
        }
        out.push_str("  </UnitDefinitions>\n");
    }

    // Declared types.
    if let Some(defs) = root.child("TypeDefinitions") {
        out.push_str("  <TypeDefinitions>\n");
        for t in defs.children_named("SimpleType") {
            let name = t.attr("name").ok_or("a <SimpleType> without name")?;
            let body = t
                .children
                .first()
                .ok_or(format!("<SimpleType name=\"{name}\"> has no type element"))?;
            let mut a = vec![
                ("name", Some(name.to_string())),
                ("description", t.attr("description").map(str::to_string)),
            ];
            for k in TYPE_ATTRIBUTES.iter().filter(|k| **k != "declaredType") {
                a.push((k, body.attr(k).map(str::to_string)));
            }
            let tag = format!("{}Type", type_name(&body.name)?);
            if body.name == "Enumeration" {
                writeln!(out, "    <{tag}{}>", attrs(&a)).unwrap();
                for item in body.children_named("Item") {
                    writeln!(
                        out,
                        "      <Item{}/>",
                        attrs(&[
                            ("name", item.attr("name").map(str::to_string)),
                            ("value", item.attr("value").map(str::to_string)),
                            ("description", item.attr("description").map(str::to_string)),
                        ])
                    )
                    .unwrap();
                }
                writeln!(out, "    </{tag}>").unwrap();
            } else {
                writeln!(out, "    <{tag}{}/>", attrs(&a)).unwrap();
            }
        }
        out.push_str("  </TypeDefinitions>\n");
    }

    if let Some(cats) = root.child("LogCategories") {
        out.push_str("  <LogCategories>\n");
        for c in cats.children_named("Category") {
            writeln!(
                out,
                "    <Category{}/>",
                attrs(&[
                    ("name", c.attr("name").map(str::to_string)),
                    ("description", c.attr("description").map(str::to_string)),
                ])
            )
            .unwrap();
        }
        out.push_str("  </LogCategories>\n");
    }
    if let Some(d) = root.child("DefaultExperiment") {
        let a: Vec<(&str, Option<String>)> = ["startTime", "stopTime", "tolerance", "stepSize"]
            .iter()
            .map(|k| (*k, d.attr(k).map(str::to_string)))
            .collect();
        writeln!(out, "  <DefaultExperiment{}/>", attrs(&a)).unwrap();
    }

    // Variables, renumbered.
    let model_vars = root.child("ModelVariables").ok_or("no <ModelVariables>")?;
    let mut vars = Vec::new();
    for sv in model_vars.children_named("ScalarVariable") {
        let name = sv.attr("name").unwrap_or("?");
        let ty = sv
            .children
            .iter()
            .find(|c| c.name != "Annotations")
            .ok_or(format!("variable '{name}' has no type element"))?;
        let vr2: u32 = sv
            .attr("valueReference")
            .and_then(|v| v.trim().parse().ok())
            .ok_or(format!("variable '{name}': no valueReference"))?;
        let vr3 = vr::of(var_type(&ty.name), vr2).ok_or(format!(
            "variable '{name}': value reference {vr2} is outside the FMI 3.0 numbering's block \
             (at most {})",
            vr::BLOCK - 1
        ))?;
        vars.push(Var { sv, ty, vr3 });
    }
    out.push_str("  <ModelVariables>\n");
    writeln!(
        out,
        "    <Float64 name=\"time\" valueReference=\"{}\" description=\"Simulation time\" \
         causality=\"independent\" variability=\"continuous\"{}/>",
        vr::TIME,
        if units.iter().any(|u| u == "s") {
            " unit=\"s\""
        } else {
            ""
        }
    )
    .unwrap();
    if let Some(period) = scheduled {
        writeln!(
            out,
            "    <Clock name=\"sample\" valueReference=\"{}\" description=\"Sample clock: a tick \
             every {} (fmi3GetIntervalDecimal); fmi3ActivateModelPartition at a tick computes one \
             sample\" causality=\"input\" variability=\"discrete\" intervalVariability=\"fixed\" \
             priority=\"0\"/>",
            vr::SAMPLE_CLOCK,
            escape(period)
        )
        .unwrap();
    }
    let is_port = |v: &Var<'_>| matches!(v.sv.attr("causality"), Some("input" | "output"));
    let clocked: Vec<u32> = match scheduled {
        Some(_) => vars.iter().filter(|v| is_port(v)).map(|v| v.vr3).collect(),
        None => Vec::new(),
    };
    for v in &vars {
        let name = v.sv.attr("name").unwrap_or("?");
        let tag = type_name(&v.ty.name)?;
        let is_clocked = clocked.contains(&v.vr3);
        let variability = match v.sv.attr("variability") {
            Some("continuous") if is_clocked => Some("discrete".to_string()),
            other => other.map(str::to_string),
        };
        let mut a = vec![
            ("name", Some(name.to_string())),
            ("valueReference", Some(v.vr3.to_string())),
            ("description", v.sv.attr("description").map(str::to_string)),
            ("causality", v.sv.attr("causality").map(str::to_string)),
            ("variability", variability),
            ("clocks", is_clocked.then(|| vr::SAMPLE_CLOCK.to_string())),
            ("initial", v.sv.attr("initial").map(str::to_string)),
        ];
        for k in TYPE_ATTRIBUTES {
            a.push((k, v.ty.attr(k).map(str::to_string)));
        }
        a.push(("start", v.ty.attr("start").map(str::to_string)));
        let derivative =
            v.ty.attr("derivative")
                .map(|k| by_index(&vars, k, &format!("'{name}' derivative")))
                .transpose()?;
        a.push(("derivative", derivative.map(|d| d.to_string())));
        a.push(("reinit", v.ty.attr("reinit").map(str::to_string)));
        writeln!(out, "    <{tag}{}/>", attrs(&a)).unwrap();
    }
    let n_indicators = md.info.n_event_indicators;
    if n_indicators > vr::MAX_EVENT_INDICATORS {
        return Err(format!(
            "{n_indicators} event indicators: at most {} fit the FMI 3.0 numbering",
            vr::MAX_EVENT_INDICATORS
        ));
    }
    let taken: HashMap<&str, ()> = vars
        .iter()
        .filter_map(|v| v.sv.attr("name"))
        .map(|n| (n, ()))
        .collect();
    let indicator_name = |k: usize| format!("event_indicator_{}", k + 1);
    for k in 0..n_indicators {
        let name = indicator_name(k);
        if taken.contains_key(name.as_str()) || name == "time" {
            return Err(format!(
                "a variable is named '{name}', which FMI 3.0 needs for an event indicator"
            ));
        }
        writeln!(
            out,
            "    <Float64 name=\"{name}\" valueReference=\"{}\" description=\"Event indicator {} \
             (fmi3GetEventIndicators): a zero crossing is a state event\" causality=\"local\" \
             variability=\"continuous\" initial=\"calculated\"/>",
            vr::EVENT_INDICATOR_BASE + k as u32,
            k + 1
        )
        .unwrap();
    }
    out.push_str("  </ModelVariables>\n");

    // The structure, by value reference.
    let structure = root.child("ModelStructure");
    out.push_str("  <ModelStructure>\n");
    let section = |name: &str| structure.and_then(|s| s.child(name));
    let none = |_: u32| false;
    unknowns(&mut out, &vars, section("Outputs"), "Output", &none)?;
    unknowns(
        &mut out,
        &vars,
        section("Derivatives"),
        "ContinuousStateDerivative",
        &none,
    )?;
    let clocked_output = |vr3: u32| clocked.contains(&vr3);
    unknowns(
        &mut out,
        &vars,
        section("InitialUnknowns"),
        "InitialUnknown",
        &clocked_output,
    )?;
    for k in 0..n_indicators {
        writeln!(
            out,
            "    <EventIndicator valueReference=\"{}\"/>",
            vr::EVENT_INDICATOR_BASE + k as u32
        )
        .unwrap();
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project_xml(name: &str) -> String {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../modelDescription")
            .join(name);
        std::fs::read_to_string(path).unwrap()
    }

    /// The attributes of the first element `<tag name="name" …/>` of `xml`.
    fn element<'a>(xml: &'a str, tag: &str, name: &str) -> &'a str {
        let key = format!("<{tag} name=\"{name}\"");
        let start = xml
            .find(&key)
            .unwrap_or_else(|| panic!("no {key} in\n{xml}"));
        &xml[start..start + xml[start..].find("/>").unwrap()]
    }

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}" generationTool="t"
  description="a &quot;quoted&quot; &amp; escaped text" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="M" canGetAndSetFMUstate="true" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="M" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="s"><BaseUnit s="1"/><DisplayUnit name="ms" factor="1000"/></Unit></UnitDefinitions>
  <TypeDefinitions><SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/></Enumeration></SimpleType></TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real unit="s" displayUnit="ms"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous" initial="calculated"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"><Real start="0" min="-1" max="1"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="0" causality="parameter" variability="tunable"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="1" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies="3"/></Outputs>
    <Derivatives><Unknown index="2"/></Derivatives>
    <InitialUnknowns><Unknown index="1"/><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn every_element_is_carried_over_and_renumbered() {
        let out = model_description(XML).unwrap();
        assert!(out.contains("fmiVersion=\"3.0\""), "{out}");
        assert!(out.contains("instantiationToken=\"{g}\""));
        assert!(out.contains("description=\"a &quot;quoted&quot; &amp; escaped text\""));
        assert!(!out.contains("guid=") && !out.contains("numberOfEventIndicators"));
        // One vr per type block: x, n, on share the FMI 2.0 number 0.
        assert!(element(&out, "Float64", "x").contains("valueReference=\"0\""));
        assert!(element(&out, "Int32", "n").contains("valueReference=\"10000\""));
        assert!(element(&out, "Boolean", "on").contains("valueReference=\"20000\""));
        let mode = element(&out, "Enumeration", "mode");
        assert!(
            mode.contains("valueReference=\"10001\"") && mode.contains("declaredType=\"Mode\"")
        );
        assert!(mode.contains("start=\"2\""));
        let u = element(&out, "Float64", "u");
        for a in [
            "min=\"-1\"",
            "max=\"1\"",
            "start=\"0\"",
            "causality=\"input\"",
        ] {
            assert!(u.contains(a), "{a} in {u}");
        }
        assert!(element(&out, "Float64", "x").contains("displayUnit=\"ms\""));
        // derivative="1" (the index of x) becomes x's value reference.
        assert!(element(&out, "Float64", "der(x)").contains("derivative=\"0\""));
        assert!(element(&out, "Float64", "time").contains("valueReference=\"40000\""));
        assert!(
            element(&out, "Float64", "time")
                .contains("causality=\"independent\" variability=\"continuous\" unit=\"s\"")
        );
        for k in 1..=2 {
            let z = element(&out, "Float64", &format!("event_indicator_{k}"));
            assert!(
                z.contains(&format!("valueReference=\"{}\"", 40000 + k)),
                "{z}"
            );
            assert!(out.contains(&format!(
                "<EventIndicator valueReference=\"{}\"/>",
                40000 + k
            )));
        }
        assert!(out.contains("<DisplayUnit name=\"ms\" factor=\"1000\"/>"));
        assert!(out.contains("<EnumerationType name=\"Mode\">"));
        assert!(out.contains("<Item name=\"b\" value=\"2\"/>"));
        // The structure by value reference, dependencies too (index 3 is u, vr 2).
        assert!(out.contains("<Output valueReference=\"0\" dependencies=\"2\"/>"));
        assert!(out.contains("<ContinuousStateDerivative valueReference=\"1\"/>"));
        assert!(out.contains(
            "<InitialUnknown valueReference=\"0\"/>\n    <InitialUnknown valueReference=\"1\"/>"
        ));
        // Capabilities: what the FMI 3.0 binding does.
        assert!(out.contains("needsCompletedIntegratorStep=\"false\""));
        assert!(out.contains("hasEventMode=\"false\""));
        assert!(out.contains("canHandleVariableCommunicationStepSize=\"true\""));
        assert!(out.contains("providesDirectionalDerivatives=\"false\""));
        // Sections in the order of the FMI 3.0 schema.
        let order = [
            "<ModelExchange",
            "<CoSimulation",
            "<UnitDefinitions",
            "<TypeDefinitions",
            "<ModelVariables",
            "<ModelStructure",
        ];
        let at: Vec<usize> = order.iter().map(|t| out.find(t).unwrap()).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{at:?}");
    }

    #[test]
    fn what_cannot_be_translated_is_refused() {
        let big = XML.replace(
            r#"name="u" valueReference="2""#,
            r#"name="u" valueReference="10000""#,
        );
        assert!(
            model_description(&big)
                .unwrap_err()
                .contains("outside the FMI 3.0 numbering")
        );
        let taken = XML.replace(r#"name="u""#, r#"name="event_indicator_2""#);
        assert!(
            model_description(&taken)
                .unwrap_err()
                .contains("event_indicator_2")
        );
        let unit = XML.replace(r#"<BaseUnit s="1"/>"#, r#"<Offset s="1"/>"#);
        assert!(
            model_description(&unit)
                .unwrap_err()
                .contains("unknown child <Offset>")
        );
        let dep = XML.replace(r#"dependencies="3""#, r#"dependencies="9""#);
        let e = model_description(&dep).unwrap_err();
        assert!(e.contains('9'), "{e}");
    }

    #[test]
    fn the_scheduled_flavour_clocks_the_ports_and_only_them() {
        let xml = XML.replace(
            r#"name="n" valueReference="0" causality="parameter" variability="fixed"><Integer start="3"/>"#,
            r#"name="T" valueReference="3" causality="parameter" variability="fixed"><Real start="0.01"/>"#,
        );
        let out = scheduled_description(&xml, "T").unwrap();
        assert!(
            out.contains("<ScheduledExecution modelIdentifier=\"M\""),
            "{out}"
        );
        assert!(!out.contains("<CoSimulation") && !out.contains("<ModelExchange"));
        let clock = element(&out, "Clock", "sample");
        assert!(
            clock.contains("valueReference=\"50000\"")
                && clock.contains("intervalVariability=\"fixed\"")
        );
        let u = element(&out, "Float64", "u");
        assert!(
            u.contains("variability=\"discrete\" clocks=\"50000\""),
            "{u}"
        );
        assert!(element(&out, "Float64", "x").contains("clocks=\"50000\""));
        assert!(!element(&out, "Float64", "T").contains("clocks="));
        assert!(!element(&out, "Float64", "der(x)").contains("clocks="));
        // The clocked output is no initial unknown; the state derivative stays one.
        assert!(!out.contains("<InitialUnknown valueReference=\"0\"/>"));
        assert!(out.contains("<InitialUnknown valueReference=\"1\"/>"));
        assert!(
            scheduled_description(&xml, "u")
                .unwrap_err()
                .contains("no Real parameter")
        );
        assert!(
            scheduled_description(&xml, "nope")
                .unwrap_err()
                .contains("no Real parameter")
        );
    }

    #[test]
    fn the_project_descriptions_translate() {
        let plant = model_description(&project_xml("CE150Plant.xml")).unwrap();
        assert_eq!(plant.matches("<EventIndicator ").count(), 4);
        assert_eq!(plant.matches("<ContinuousStateDerivative ").count(), 9);
        assert!(element(&plant, "Boolean", "quantize").contains("valueReference=\"20000\""));
        // tau_r (vr 15) depends on u1 (vr 0) directly.
        assert!(plant.contains("<Output valueReference=\"15\" dependencies=\"0\"/>"));
        assert!(element(&plant, "Float64", "psi_dot").contains("derivative=\"4\""));
        let controller = model_description(&project_xml("DOBController.xml")).unwrap();
        assert!(!controller.contains("<ModelExchange"));
        assert!(!controller.contains("<EventIndicator"));
        assert!(element(&controller, "Enumeration", "mode").contains("valueReference=\"10000\""));
    }
}
