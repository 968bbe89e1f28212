//! The FMI 2.0 reader: `modelDescription.xml` into a [`ModelInfo`] plus what an exporter and
//! an importer act on ([`Description`]).

pub mod validate;

use std::collections::HashMap;

use quick_xml::Reader;
use quick_xml::events::Event;

use crate::{
    Causality, DefaultExperiment, DisplayUnit, EnumItem, Initial, MAX_ARRAY, ModelInfo,
    OutputDependencies, ParseError, VarInfo, VarType, Variability, attributes, causality_text,
    display_unit, model_identifier, parse_bool, parse_f64, required, variability_text,
};

/// The model description: what a master needs ([`ModelInfo`]) plus the interface flags and
/// structure an importer and an exporter act on.
#[derive(Debug, Clone)]
pub struct Description {
    pub info: ModelInfo,
    /// `<ModelExchange completedIntegratorStepNotNeeded="true">`.
    pub me_completed_step_not_needed: bool,
    /// `canGetAndSetFMUstate` / `canSerializeFMUstate` of either interface.
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    /// The `<LogCategories>` names, in order.
    pub log_categories: Vec<String>,
    /// `<ModelStructure><Derivatives>`: indices (0-based) of the derivative variables.
    pub derivatives: Vec<usize>,
}

impl Description {
    /// The one model identifier: Co-Simulation and Model Exchange must agree when both are
    /// declared (an archive of this project holds one binary).
    pub fn model_identifier(&self) -> Result<&str, String> {
        let i = &self.info;
        match (&i.cs_model_identifier, &i.me_model_identifier) {
            (Some(a), Some(b)) if a != b => Err(format!(
                "CoSimulation modelIdentifier '{a}' differs from ModelExchange '{b}'"
            )),
            (Some(a), _) | (None, Some(a)) => Ok(a),
            (None, None) => Err("neither CoSimulation nor ModelExchange is declared".into()),
        }
    }
}

/// A variable while its `<ScalarVariable>` element is open.
struct OpenVar {
    name: String,
    vr: u32,
    causality: Causality,
    /// `None`: the attribute is absent (its default depends on the type).
    variability: Option<Variability>,
    initial: Option<Initial>,
    description: Option<String>,
    ty: Option<TypeElement>,
}

/// The `<Real>`/`<Integer>`/... child of a `<ScalarVariable>`.
struct TypeElement {
    ty: VarType,
    start: Option<String>,
    attrs: TypeAttrs,
    declared_type: Option<String>,
    /// `derivative="k"` of a Real: the 0-based index of the variable it is the derivative of.
    derivative: Option<usize>,
}

/// The attributes a variable's type element shares with a `<SimpleType>`: where the
/// variable leaves one out, it has its declared type's.
#[derive(Debug, Clone, Default)]
struct TypeAttrs {
    unit: Option<String>,
    display_unit: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
}

impl TypeAttrs {
    fn read(attrs: &HashMap<String, String>, elem: &str) -> Result<Self, String> {
        Ok(TypeAttrs {
            unit: attrs.get("unit").cloned(),
            display_unit: attrs.get("displayUnit").cloned(),
            min: parse_f64(attrs, "min", elem)?,
            max: parse_f64(attrs, "max", elem)?,
        })
    }

    fn or(self, declared: &TypeAttrs) -> Self {
        TypeAttrs {
            unit: self.unit.or_else(|| declared.unit.clone()),
            display_unit: self.display_unit.or_else(|| declared.display_unit.clone()),
            min: self.min.or(declared.min),
            max: self.max.or(declared.max),
        }
    }
}

/// The one `fmiVersion` of FMI 2.0 (its schema fixes the attribute to "2.0").
pub const FMI2_VERSION: &str = "2.0";

/// Parses the document.
pub fn parse(xml: &str) -> Result<Description, ParseError> {
    let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
    let mut reader = Reader::from_str(xml);
    let mut stack: Vec<String> = Vec::new();
    let mut root: Option<HashMap<String, String>> = None;
    let mut cs_id = None;
    let mut cs_variable_step = false;
    let mut once_per_process = false;
    let mut me_id = None;
    let mut me_completed_step_not_needed = false;
    let mut default_experiment = None;
    let mut simple_types: HashMap<String, TypeAttrs> = HashMap::new();
    let mut open_simple_type: Option<String> = None;
    let mut enum_items: HashMap<String, Vec<EnumItem>> = HashMap::new();
    let mut display_units: HashMap<String, Vec<DisplayUnit>> = HashMap::new();
    let mut open_unit: Option<String> = None;
    let mut variables = Vec::new();
    let mut open_var: Option<OpenVar> = None;
    let mut derivatives = Vec::new();
    let mut can_get_and_set_fmu_state = false;
    let mut can_serialize_fmu_state = false;
    let mut log_categories = Vec::new();
    let mut outputs = Vec::new();
    // Either interface's capability: the archive holds one binary serving both.
    let mut state_flags = |attrs: &HashMap<String, String>, elem: &str| -> Result<(), String> {
        can_get_and_set_fmu_state |=
            parse_bool(attrs, "canGetAndSetFMUstate", elem)?.unwrap_or(false);
        can_serialize_fmu_state |=
            parse_bool(attrs, "canSerializeFMUstate", elem)?.unwrap_or(false);
        once_per_process |=
            parse_bool(attrs, "canBeInstantiatedOnlyOncePerProcess", elem)?.unwrap_or(false);
        Ok(())
    };
    let mut dependency_entries = 0usize;

    loop {
        let pos = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| ParseError::Invalid(format!("XML syntax error near byte {pos}: {e}")))?;
        let (element, is_empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                let closed = stack.pop();
                match closed.as_deref() {
                    Some("ScalarVariable")
                        if stack.last().map(String::as_str) == Some("ModelVariables") =>
                    {
                        if let Some(v) = open_var.take() {
                            variables.push(finish_var(v)?);
                        }
                    }
                    Some("SimpleType") => open_simple_type = None,
                    Some("Unit") => open_unit = None,
                    _ => {}
                }
                continue;
            }
            Event::Eof => {
                if let Some(open) = stack.last() {
                    return Err(format!("document ends inside <{open}>").into());
                }
                break;
            }
            _ => continue,
        };
        let name = element.local_name().into_inner().to_owned();
        let attrs = attributes(element, &name)?;
        let parent = stack.last().map(String::as_str);
        match (parent, name.as_str()) {
            (None, "fmiModelDescription") => {
                match attrs.get("fmiVersion") {
                    Some(v) if v == FMI2_VERSION => {}
                    other => return Err(ParseError::Version(other.cloned())),
                }
                root = Some(attrs)
            }
            (None, other) => {
                return Err(
                    format!("root element is <{other}>, expected <fmiModelDescription>").into(),
                );
            }
            (Some("fmiModelDescription"), "CoSimulation") => {
                cs_id = Some(model_identifier(&attrs, "<CoSimulation>")?);
                state_flags(&attrs, "<CoSimulation>")?;
                cs_variable_step = parse_bool(
                    &attrs,
                    "canHandleVariableCommunicationStepSize",
                    "<CoSimulation>",
                )?
                .unwrap_or(false);
            }
            (Some("fmiModelDescription"), "ModelExchange") => {
                me_id = Some(model_identifier(&attrs, "<ModelExchange>")?);
                state_flags(&attrs, "<ModelExchange>")?;
                me_completed_step_not_needed = parse_bool(
                    &attrs,
                    "completedIntegratorStepNotNeeded",
                    "<ModelExchange>",
                )?
                .unwrap_or(false);
            }
            (Some("fmiModelDescription"), "DefaultExperiment") => {
                let f = |key| parse_f64(&attrs, key, "<DefaultExperiment>");
                default_experiment = Some(DefaultExperiment {
                    start: f("startTime")?,
                    stop: f("stopTime")?,
                    tolerance: f("tolerance")?,
                    step: f("stepSize")?,
                });
            }
            (Some("TypeDefinitions"), "SimpleType") => {
                let type_name = required(&attrs, "name", "<SimpleType>")?;
                simple_types.insert(type_name.clone(), TypeAttrs::default());
                open_simple_type = Some(type_name);
            }
            (Some("SimpleType"), ty @ ("Real" | "Integer" | "Enumeration")) => {
                if let Some(t) = &open_simple_type {
                    let elem = format!("<{ty}> of type '{t}'");
                    simple_types.insert(t.clone(), TypeAttrs::read(&attrs, &elem)?);
                    if ty == "Enumeration" {
                        enum_items.entry(t.clone()).or_default();
                    }
                }
            }
            (Some("Enumeration"), "Item") => {
                if let Some(t) = &open_simple_type {
                    let elem = format!("<Item> of type '{t}'");
                    let item_name = required(&attrs, "name", &elem)?;
                    let text = required(&attrs, "value", &elem)?;
                    let value = text.trim().parse::<i32>().map_err(|_| {
                        format!("{elem} '{item_name}': value=\"{text}\" is not an integer")
                    })?;
                    let items = enum_items.entry(t.clone()).or_default();
                    if items
                        .iter()
                        .any(|i| i.name == item_name || i.value == value)
                    {
                        return Err(format!(
                            "{elem}: item '{item_name}' = {value} repeats a name or value"
                        )
                        .into());
                    }
                    items.push(EnumItem {
                        name: item_name,
                        value,
                        description: attrs.get("description").cloned(),
                    });
                }
            }
            (Some("UnitDefinitions"), "Unit") => {
                let unit = required(&attrs, "name", "<Unit>")?;
                display_units.entry(unit.clone()).or_default();
                open_unit = Some(unit);
            }
            (Some("Unit"), "DisplayUnit") => {
                if let Some(unit) = &open_unit {
                    display_units
                        .entry(unit.clone())
                        .or_default()
                        .push(display_unit(&attrs, unit)?);
                }
            }
            (Some("ModelVariables"), "ScalarVariable") => {
                let v = open_scalar_variable(&attrs, variables.len())?;
                if is_empty {
                    return Err(format!(
                        "variable '{}' has no type element (Real, Integer, ...)",
                        v.name
                    )
                    .into());
                }
                open_var = Some(v);
            }
            (
                Some("ScalarVariable"),
                ty @ ("Real" | "Integer" | "Boolean" | "String" | "Enumeration"),
            ) => {
                if let Some(v) = open_var.as_mut() {
                    let ty = match ty {
                        "Real" => VarType::Real,
                        "Integer" => VarType::Integer,
                        "Boolean" => VarType::Boolean,
                        "String" => VarType::String,
                        _ => VarType::Enumeration,
                    };
                    let elem = format!("the type element of variable '{}'", v.name);
                    v.ty = Some(TypeElement {
                        ty,
                        start: attrs.get("start").cloned(),
                        attrs: TypeAttrs::read(&attrs, &elem)?,
                        declared_type: attrs.get("declaredType").cloned(),
                        derivative: match attrs.get("derivative") {
                            None => None,
                            Some(d) => match d.trim().parse::<usize>() {
                                Ok(k) if k >= 1 => Some(k - 1),
                                _ => {
                                    return Err(format!(
                                        "variable '{}': derivative=\"{d}\" is not a variable \
                                         index (1, 2, ...)",
                                        v.name
                                    )
                                    .into());
                                }
                            },
                        },
                    });
                }
            }
            (Some("Derivatives"), "Unknown") => {
                let text = required(&attrs, "index", "<Derivatives><Unknown>")?;
                match text.trim().parse::<usize>() {
                    Ok(i) if i >= 1 => derivatives.push(i - 1),
                    _ => {
                        return Err(format!(
                            "<Derivatives><Unknown>: '{text}' is not a variable index (1, 2, ...)"
                        )
                        .into());
                    }
                }
            }
            (Some("LogCategories"), "Category") => {
                log_categories.push(required(&attrs, "name", "<Category>")?);
            }
            (Some("Outputs"), "Unknown") => {
                let index = |text: &str| -> Result<usize, String> {
                    match text.parse::<usize>() {
                        Ok(i) if i >= 1 => Ok(i - 1),
                        _ => Err(format!(
                            "<Outputs><Unknown>: '{text}' is not a variable index (1, 2, ...)"
                        )),
                    }
                };
                let variable = index(&required(&attrs, "index", "<Outputs><Unknown>")?)?;
                let depends_on = match attrs.get("dependencies") {
                    None => None,
                    Some(list) => Some(
                        list.split_whitespace()
                            .map(index)
                            .collect::<Result<Vec<_>, _>>()?,
                    ),
                };
                dependency_entries += depends_on.as_ref().map_or(1, Vec::len);
                if dependency_entries > MAX_ARRAY {
                    return Err(format!(
                        "<ModelStructure><Outputs> lists more than this importer's limit of \
                         {MAX_ARRAY} dependencies"
                    )
                    .into());
                }
                outputs.push(OutputDependencies {
                    variable,
                    depends_on,
                });
            }
            _ => {}
        }
        if !is_empty {
            stack.push(name);
        }
    }

    let root = root.ok_or("no <fmiModelDescription> element")?;
    let elem = "<fmiModelDescription>";
    let n_event_indicators = match root.get("numberOfEventIndicators") {
        None => 0,
        Some(s) => s.trim().parse::<usize>().map_err(|_| {
            format!(
                "{elem} attribute numberOfEventIndicators=\"{s}\" is not a non-negative integer"
            )
        })?,
    };
    // The master allocates arrays of these lengths: a huge number is refused, not trusted.
    if n_event_indicators > MAX_ARRAY {
        return Err(format!(
            "{elem} declares numberOfEventIndicators=\"{n_event_indicators}\", more than this \
             importer's limit of {MAX_ARRAY}"
        )
        .into());
    }
    let n_states = derivatives.len();
    if n_states > MAX_ARRAY {
        return Err(format!(
            "<ModelStructure><Derivatives> lists {n_states} states, more than this importer's \
             limit of {MAX_ARRAY}"
        )
        .into());
    }
    if cs_id.is_none() && me_id.is_none() {
        return Err("neither <CoSimulation> nor <ModelExchange> is declared".into());
    }
    // A variable without its own unit, display unit or range takes its declared type's.
    for v in &mut variables {
        let own = std::mem::take(&mut v.attrs);
        let declared = v.declared_type.as_ref().and_then(|t| simple_types.get(t));
        let a = match declared {
            Some(d) => own.or(d),
            None => own,
        };
        v.var.display_units = a
            .unit
            .as_ref()
            .and_then(|u| display_units.get(u))
            .cloned()
            .unwrap_or_default();
        (v.var.unit, v.var.display_unit, v.var.min, v.var.max) =
            (a.unit, a.display_unit, a.min, a.max);
        if v.var.ty == VarType::Enumeration {
            let t = v.declared_type.as_ref().ok_or_else(|| {
                format!(
                    "Enumeration variable '{}' has no declaredType (FMI 2.0 requires one)",
                    v.var.name
                )
            })?;
            v.var.items = enum_items.get(t).cloned().ok_or_else(|| {
                format!(
                    "variable '{}' is of type '{t}', which <TypeDefinitions> does not define \
                     as an Enumeration",
                    v.var.name
                )
            })?;
        }
    }
    check_variables(&variables)?;
    check_outputs(&outputs, &variables)?;
    let info = ModelInfo {
        model_name: required(&root, "modelName", elem)?,
        guid: required(&root, "guid", elem)?,
        fmi_version: required(&root, "fmiVersion", elem)?,
        description: root.get("description").cloned(),
        generation_tool: root.get("generationTool").cloned(),
        cs_model_identifier: cs_id,
        cs_variable_step,
        once_per_process,
        me_model_identifier: me_id,
        variables: variables.into_iter().map(|v| v.var).collect(),
        default_experiment,
        n_states,
        n_event_indicators,
        outputs,
    };
    Ok(Description {
        info,
        me_completed_step_not_needed,
        can_get_and_set_fmu_state,
        can_serialize_fmu_state,
        log_categories,
        derivatives,
    })
}

/// `<Outputs>` must list outputs, by index, and depend on variables that exist.
fn check_outputs(outputs: &[OutputDependencies], variables: &[ParsedVar]) -> Result<(), String> {
    let n = variables.len();
    for o in outputs {
        let Some(v) = variables.get(o.variable) else {
            return Err(format!(
                "<Outputs><Unknown index=\"{}\">: there are {n} variables",
                o.variable + 1
            ));
        };
        if v.var.causality != Causality::Output {
            return Err(format!(
                "<Outputs><Unknown index=\"{}\"> is '{}', which is not an output",
                o.variable + 1,
                v.var.name
            ));
        }
        if let Some(bad) = o.depends_on.iter().flatten().find(|&&d| d >= n) {
            return Err(format!(
                "<Outputs>: output '{}' depends on variable {}, but there are {n}",
                v.var.name,
                bad + 1
            ));
        }
    }
    Ok(())
}

/// The rules of FMI 2.0 §2.2.7 a variable table must keep: unique names, at most one settable
/// variable (parameter or input) per alias set (same type and value reference), and only the
/// allowed causality/variability combinations.
fn check_variables(variables: &[ParsedVar]) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    let mut settable: HashMap<(cosim_unit::ValueKind, u32), &str> = HashMap::new();
    for v in variables.iter().map(|p| &p.var) {
        if !names.insert(v.name.as_str()) {
            return Err(format!("two variables are named '{}'", v.name));
        }
        if let Some(why) = forbidden_combination(v) {
            return Err(format!(
                "variable '{}': causality \"{}\" with variability \"{}\" is not allowed ({why})",
                v.name,
                causality_text(v.causality),
                variability_text(v.variability)
            ));
        }
        if matches!(v.causality, Causality::Parameter | Causality::Input)
            && let Some(other) = settable.insert((v.ty.value_kind(), v.vr), &v.name)
        {
            return Err(format!(
                "variables '{other}' and '{}' are aliases ({:?} value reference {}) and both \
                 settable: an alias set holds at most one parameter or input",
                v.name, v.ty, v.vr
            ));
        }
    }
    Ok(())
}

/// Why a causality/variability pair is forbidden by the table of FMI 2.0 §2.2.7, if it is.
fn forbidden_combination(v: &VarInfo) -> Option<&'static str> {
    use Causality as C;
    use Variability as V;
    match (v.causality, v.variability) {
        (C::Parameter | C::CalculatedParameter | C::Input, V::Constant) => {
            Some("a constant cannot be set or calculated")
        }
        (C::Independent, V::Constant | V::Fixed | V::Tunable | V::Discrete) => {
            Some("the independent variable is continuous")
        }
        (C::Input | C::Output, V::Fixed | V::Tunable) => {
            Some("a fixed or tunable value is a parameter or a local variable")
        }
        (C::Parameter | C::CalculatedParameter, V::Discrete | V::Continuous) => {
            Some("parameters are fixed or tunable")
        }
        (_, V::Continuous) if v.ty != VarType::Real => Some("only Real variables are continuous"),
        _ => None,
    }
}

/// A finished variable and the declared type it refers to (for unit inheritance).
struct ParsedVar {
    var: VarInfo,
    attrs: TypeAttrs,
    declared_type: Option<String>,
}

fn finish_var(v: OpenVar) -> Result<ParsedVar, String> {
    let TypeElement {
        ty,
        start,
        attrs,
        declared_type,
        derivative,
    } = v.ty.ok_or_else(|| {
        format!(
            "variable '{}' has no type element (Real, Integer, ...)",
            v.name
        )
    })?;
    Ok(ParsedVar {
        var: VarInfo {
            name: v.name,
            vr: v.vr,
            ty,
            causality: v.causality,
            // Absent: continuous, which only a Real can be; others are discrete (as FMPy reads it).
            variability: v.variability.unwrap_or(if ty == VarType::Real {
                Variability::Continuous
            } else {
                Variability::Discrete
            }),
            initial: v.initial,
            start,
            unit: None,
            display_unit: None,
            display_units: Vec::new(),
            min: None,
            max: None,
            description: v.description,
            items: Vec::new(),
            derivative,
        },
        attrs,
        declared_type,
    })
}

fn open_scalar_variable(attrs: &HashMap<String, String>, index: usize) -> Result<OpenVar, String> {
    let name = attrs
        .get("name")
        .cloned()
        .ok_or_else(|| format!("ScalarVariable #{} has no name", index + 1))?;
    let what = format!("variable '{name}'");
    let vr_text = attrs
        .get("valueReference")
        .ok_or_else(|| format!("{what} has no valueReference"))?;
    let vr = vr_text.trim().parse::<u32>().map_err(|_| {
        format!("{what}: valueReference=\"{vr_text}\" is not an unsigned 32-bit integer")
    })?;
    let causality = match attrs.get("causality").map(String::as_str) {
        None | Some("local") => Causality::Local,
        Some("parameter") => Causality::Parameter,
        Some("calculatedParameter") => Causality::CalculatedParameter,
        Some("input") => Causality::Input,
        Some("output") => Causality::Output,
        Some("independent") => Causality::Independent,
        Some(other) => return Err(format!("{what}: unknown causality \"{other}\"")),
    };
    let variability = match attrs.get("variability").map(String::as_str) {
        None => None,
        Some("continuous") => Some(Variability::Continuous),
        Some("constant") => Some(Variability::Constant),
        Some("fixed") => Some(Variability::Fixed),
        Some("tunable") => Some(Variability::Tunable),
        Some("discrete") => Some(Variability::Discrete),
        Some(other) => return Err(format!("{what}: unknown variability \"{other}\"")),
    };
    let initial = match attrs.get("initial").map(String::as_str) {
        None => None,
        Some("exact") => Some(Initial::Exact),
        Some("approx") => Some(Initial::Approx),
        Some("calculated") => Some(Initial::Calculated),
        Some(other) => return Err(format!("{what}: unknown initial \"{other}\"")),
    };
    Ok(OpenVar {
        name,
        vr,
        causality,
        variability,
        initial,
        description: attrs.get("description").cloned(),
        ty: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A description in the style of the FMI 2.0 standard's examples, written out by hand.
    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Bouncing &amp; Ball" guid="{8c4e810f}"
    description="a ball" generationTool="hand" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="bb_me" completedIntegratorStepNotNeeded="true"/>
  <CoSimulation modelIdentifier="bb_cs" canHandleVariableCommunicationStepSize="true">
    <SourceFiles><File name="x.c"/></SourceFiles>
  </CoSimulation>
  <UnitDefinitions><Unit name="m"/></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Height"><Real quantity="Length" unit="m"/></SimpleType>
    <SimpleType name="Mode">
      <Enumeration><Item name="fast" value="1"/><Item name="slow" value="-2" description="s"/></Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" tolerance="1e-6"/>
  <VendorAnnotations><Tool name="t"><Real name="ignored"/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" initial="exact" description="height">
      <Real declaredType="Height" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2">
      <Real derivative="2" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="n" valueReference="1" causality="parameter" variability="fixed">
      <Integer start="3"/>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="1" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="4" causality="calculatedParameter" variability="tunable">
      <Enumeration declaredType="Mode"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/></Outputs>
    <Derivatives><Unknown index="3"/></Derivatives>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_display_units_and_ranges_from_the_variable_or_its_declared_type() {
        let xml = XML
            .replace(
                r#"<UnitDefinitions><Unit name="m"/></UnitDefinitions>"#,
                r#"<UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/>
      <DisplayUnit name="ft" factor="3.280839895"/></Unit>
    <Unit name="K"><DisplayUnit name="degC" offset="-273.15"/></Unit>
  </UnitDefinitions>"#,
            )
            .replace(
                r#"<Real quantity="Length" unit="m"/>"#,
                r#"<Real quantity="Length" unit="m" displayUnit="mm" min="0" max="5"/>"#,
            )
            .replace(
                r#"<Real declaredType="Height" start="1"/>"#,
                r#"<Real declaredType="Height" start="1" max="2"/>"#,
            )
            .replace(
                r#"<Integer start="3"/>"#,
                r#"<Integer start="3" min="1" max="9"/>"#,
            )
            .replace(
                r#"<Real derivative="2" unit="m/s"/>"#,
                r#"<Real derivative="2" unit="K"/>"#,
            );
        let d = parse(&xml).unwrap();
        let h = d.info.variable("h").unwrap();
        // unit, display unit and min from the type; its own max wins over the type's
        assert_eq!(h.unit.as_deref(), Some("m"));
        assert_eq!(h.display_unit.as_deref(), Some("mm"));
        assert_eq!((h.min, h.max), (Some(0.0), Some(2.0)));
        let names: Vec<&str> = h.display_units.iter().map(|u| u.name.as_str()).collect();
        assert_eq!(names, ["mm", "ft"]);
        let mm = h.display("mm").unwrap();
        assert_eq!((mm.factor, mm.offset), (1000.0, 0.0));
        assert_eq!(mm.show(0.25), 250.0);
        assert_eq!(mm.read(250.0), 0.25);
        // factor defaults to 1, offset as given: 25 °C is 298.15 K
        let der = d.info.variable("der(h)").unwrap();
        let c = der.display("degC").unwrap();
        assert_eq!((c.factor, c.offset), (1.0, -273.15));
        assert!((c.read(25.0) - 298.15).abs() < 1e-12);
        let n = d.info.variable("n").unwrap();
        assert_eq!((n.min, n.max), (Some(1.0), Some(9.0)));
        assert!(n.display_units.is_empty() && n.display_unit.is_none());

        let zero = xml.replace(
            r#"name="ft" factor="3.280839895""#,
            r#"name="ft" factor="0""#,
        );
        let reason = |xml: &str| match parse(xml) {
            Err(ParseError::Invalid(r)) => r,
            other => panic!("expected a refusal, got {other:?}"),
        };
        let err = reason(&zero);
        assert!(
            err.contains("<DisplayUnit> of unit 'm' 'ft' has factor=\"0\""),
            "{err}"
        );
        let bad = xml.replace(r#"min="1" max="9""#, r#"min="one""#);
        let err = reason(&bad);
        assert!(
            err.contains("variable 'n'") && err.contains(r#"min="one""#),
            "{err}"
        );
    }

    #[test]
    fn reads_output_dependencies_and_refuses_ones_that_name_no_variable() {
        let i = parse(XML).unwrap().info;
        // No dependencies attribute: the output may depend on every input.
        assert_eq!(
            i.outputs,
            [OutputDependencies {
                variable: 1,
                depends_on: None
            }]
        );
        assert!(i.feeds_through(4, 1));
        let with = |deps: &str| {
            XML.replace(
                r#"<Outputs><Unknown index="2"/></Outputs>"#,
                &format!(r#"<Outputs><Unknown index="2" {deps}/></Outputs>"#),
            )
        };
        let i = parse(&with(r#"dependencies="""#)).unwrap().info;
        assert_eq!(i.outputs[0].depends_on, Some(vec![]));
        assert!(!i.feeds_through(4, 1));
        let i = parse(&with(r#"dependencies=" 5  3 ""#)).unwrap().info;
        assert_eq!(i.outputs[0].depends_on, Some(vec![4, 2]));
        assert!(i.feeds_through(4, 1) && !i.feeds_through(3, 1));
        let err = invalid;
        assert!(
            err(&with(r#"dependencies="7""#)).contains("depends on variable 7, but there are 6")
        );
        assert!(err(&with(r#"dependencies="x""#)).contains("'x' is not a variable index"));
        let not_output = XML.replace(
            r#"<Outputs><Unknown index="2"/>"#,
            r#"<Outputs><Unknown index="4"/>"#,
        );
        assert!(err(&not_output).contains("index=\"4\"> is 'n', which is not an output"));
    }

    #[test]
    fn reads_header_interfaces_and_experiment() {
        let d = parse(XML).unwrap();
        let i = &d.info;
        assert_eq!(i.model_name, "Bouncing & Ball");
        assert_eq!(i.guid, "{8c4e810f}");
        assert_eq!(i.fmi_version, "2.0");
        assert_eq!(i.description.as_deref(), Some("a ball"));
        assert_eq!(i.generation_tool.as_deref(), Some("hand"));
        assert_eq!(i.me_model_identifier.as_deref(), Some("bb_me"));
        assert_eq!(i.cs_model_identifier.as_deref(), Some("bb_cs"));
        assert!(d.me_completed_step_not_needed);
        let de = i.default_experiment.unwrap();
        assert_eq!(
            (de.start, de.stop, de.tolerance, de.step),
            (Some(0.0), Some(3.0), Some(1e-6), None)
        );
        // One <Unknown> under <Derivatives>; the ones under Outputs/InitialUnknowns do not count.
        assert_eq!(i.n_states, 1);
        assert_eq!(i.n_event_indicators, 1);
    }

    #[test]
    fn reads_variables_with_defaults_and_inherited_unit() {
        let i = parse(XML).unwrap().info;
        let names: Vec<_> = i.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["time", "h", "der(h)", "n", "on", "mode"]);
        let h = i.variable("h").unwrap();
        assert_eq!(
            (h.vr, h.ty, h.causality, h.variability),
            (1, VarType::Real, Causality::Output, Variability::Continuous)
        );
        assert_eq!(h.initial, Some(Initial::Exact));
        assert_eq!(h.start.as_deref(), Some("1"));
        assert_eq!(h.unit.as_deref(), Some("m"), "unit of declared type Height");
        assert_eq!(h.description.as_deref(), Some("height"));
        let d = i.variable("der(h)").unwrap();
        assert_eq!(
            (d.causality, d.variability, d.unit.as_deref()),
            (Causality::Local, Variability::Continuous, Some("m/s"))
        );
        let n = i.variable("n").unwrap();
        assert_eq!(
            (n.ty, n.causality, n.variability, n.start.as_deref()),
            (
                VarType::Integer,
                Causality::Parameter,
                Variability::Fixed,
                Some("3")
            )
        );
        assert_eq!(i.variable("on").unwrap().ty, VarType::Boolean);
        let m = i.variable("mode").unwrap();
        assert_eq!(
            (m.ty, m.causality, m.variability),
            (
                VarType::Enumeration,
                Causality::CalculatedParameter,
                Variability::Tunable
            )
        );
        assert_eq!(
            (m.item("fast"), m.item("slow"), m.item("x")),
            (Some(1), Some(-2), None)
        );
        assert_eq!(m.item_name(-2), Some("slow"));
        assert_eq!(m.items[1].description.as_deref(), Some("s"));
        assert!(i.variable("nope").is_none());
    }

    #[test]
    fn reads_what_an_exporter_needs_structure_flags_and_categories() {
        let d = parse(XML).unwrap();
        assert_eq!(d.derivatives, [2]);
        assert_eq!(d.info.variable("der(h)").unwrap().derivative, Some(1));
        assert_eq!(d.info.variable("h").unwrap().derivative, None);
        assert!(!d.can_get_and_set_fmu_state && !d.can_serialize_fmu_state);
        assert!(d.log_categories.is_empty());
        assert_eq!(
            d.model_identifier(),
            Err("CoSimulation modelIdentifier 'bb_cs' differs from ModelExchange 'bb_me'".into())
        );
        let xml = XML
            .replace(
                r#"<CoSimulation modelIdentifier="bb_cs""#,
                r#"<CoSimulation modelIdentifier="bb_me" canSerializeFMUstate="true""#,
            )
            .replace(
                "<UnitDefinitions>",
                r#"<LogCategories><Category name="logA"/><Category name="logB"/></LogCategories><UnitDefinitions>"#,
            )
            .replace(
                r#"<ModelExchange modelIdentifier="bb_me""#,
                r#"<ModelExchange modelIdentifier="bb_me" canGetAndSetFMUstate="true""#,
            );
        let d = parse(&xml).unwrap();
        assert!(d.can_get_and_set_fmu_state && d.can_serialize_fmu_state);
        assert_eq!(d.log_categories, ["logA", "logB"]);
        assert_eq!(d.model_identifier(), Ok("bb_me"));
        let bad = XML.replace(r#"derivative="2""#, r#"derivative="0""#);
        assert!(invalid(&bad).contains("derivative=\"0\" is not a variable index"));
    }

    #[test]
    fn an_enumeration_needs_its_type_and_items_that_differ() {
        let undeclared = XML.replace(r#"<Enumeration declaredType="Mode"/>"#, "<Enumeration/>");
        assert!(invalid(&undeclared).contains("Enumeration variable 'mode' has no declaredType"));
        let unknown = XML.replace(r#"declaredType="Mode"/>"#, r#"declaredType="Gear"/>"#);
        assert!(invalid(&unknown).contains("variable 'mode' is of type 'Gear'"));
        let twice = XML.replace(r#"value="-2""#, r#"value="1""#);
        assert!(invalid(&twice).contains("item 'slow' = 1 repeats a name or value"));
        let bad = XML.replace(r#"value="-2""#, r#"value="two""#);
        assert!(invalid(&bad).contains("value=\"two\" is not an integer"));
    }

    /// The reason a description is invalid (panics on another kind of error).
    fn invalid(xml: &str) -> String {
        match parse(xml) {
            Err(ParseError::Invalid(reason)) => reason,
            other => panic!("expected an invalid description, got {other:?}"),
        }
    }

    #[test]
    fn another_fmi_version_is_refused_before_anything_else_is_read() {
        // An FMI 3.0 description has no guid (it has an instantiationToken) and other
        // elements: the version is what is reported, not the first missing FMI 2.0 item.
        let fmi3 = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="Stair" instantiationToken="{x}">
  <CoSimulation modelIdentifier="Stair"/>
  <ModelVariables><Float64 name="time" valueReference="0" causality="independent"/></ModelVariables>
</fmiModelDescription>"#;
        assert_eq!(
            parse(fmi3).unwrap_err(),
            ParseError::Version(Some("3.0".into()))
        );
        let fmi1 = XML.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#);
        assert_eq!(
            parse(&fmi1).unwrap_err(),
            ParseError::Version(Some("1.0".into()))
        );
        let banana = XML.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="2.banana""#);
        assert_eq!(
            parse(&banana).unwrap_err(),
            ParseError::Version(Some("2.banana".into()))
        );
        let none = XML.replace(r#"fmiVersion="2.0""#, "");
        assert_eq!(parse(&none).unwrap_err(), ParseError::Version(None));
    }

    #[test]
    fn untrusted_sizes_and_names_are_refused() {
        let huge = XML.replace(
            r#"numberOfEventIndicators="1""#,
            r#"numberOfEventIndicators="100000000000000""#,
        );
        let e = invalid(&huge);
        assert!(
            e.contains("numberOfEventIndicators=\"100000000000000\", more than"),
            "{e}"
        );
        for id in ["../../../x", "a/b", "", "1abc", "lib.so"] {
            let xml = XML.replace(
                r#"modelIdentifier="bb_cs""#,
                &format!(r#"modelIdentifier="{id}""#),
            );
            let e = invalid(&xml);
            assert!(e.contains("is not a C identifier"), "{id}: {e}");
        }
    }

    #[test]
    fn the_variable_rules_of_the_standard_are_kept() {
        let dup = XML.replace(
            r#"name="n" valueReference="1""#,
            r#"name="h" valueReference="1""#,
        );
        assert!(invalid(&dup).contains("two variables are named 'h'"));
        // Aliases (same type and reference) are legal; two settable ones are not.
        let alias_ok = XML.replace(
            r#"<ScalarVariable name="der(h)" valueReference="2">"#,
            r#"<ScalarVariable name="der(h)" valueReference="1">"#,
        );
        assert!(
            parse(&alias_ok).is_ok(),
            "an output and a local may share a reference"
        );
        let two_inputs = XML.replace(
            r#"name="n" valueReference="1" causality="parameter" variability="fixed">
      <Integer start="3"/>"#,
            r#"name="n" valueReference="1" causality="input" variability="discrete">
      <Boolean start="true"/>"#,
        );
        let e = invalid(&two_inputs);
        assert!(
            e.contains("'n' and 'on' are aliases") || e.contains("'on' and 'n'"),
            "{e}"
        );
        // Forbidden combinations of FMI 2.0 §2.2.7.
        for (from, to, why) in [
            (
                r#"causality="input" variability="discrete""#,
                r#"causality="input" variability="fixed""#,
                "fixed or tunable value is a parameter",
            ),
            (
                r#"causality="parameter" variability="fixed""#,
                r#"causality="parameter""#,
                "parameters are fixed or tunable",
            ),
            (
                r#"causality="input" variability="discrete""#,
                r#"causality="input" variability="continuous""#,
                "only Real variables are continuous",
            ),
            (
                r#"causality="output" initial="exact""#,
                r#"causality="input" variability="constant""#,
                "a constant cannot be set",
            ),
        ] {
            let xml = XML.replacen(from, to, 1);
            assert_ne!(xml, XML, "{from}");
            let e = invalid(&xml);
            assert!(e.contains("is not allowed") && e.contains(why), "{to}: {e}");
        }
        // Without the attribute, an Integer is discrete, not the Real default continuous.
        let integer = XML.replace(
            r#"name="on" valueReference="1" causality="input" variability="discrete""#,
            r#"name="on" valueReference="1" causality="input""#,
        );
        let info = parse(&integer).unwrap().info;
        assert_eq!(
            info.variable("on").unwrap().variability,
            Variability::Discrete
        );
        // A Real parameter without variability is continuous: not allowed.
        let real_param = XML.replace(
            r#"<ScalarVariable name="h" valueReference="1" causality="output" initial="exact" description="height">"#,
            r#"<ScalarVariable name="h" valueReference="1" causality="parameter" description="height">"#,
        );
        assert!(invalid(&real_param).contains("parameters are fixed or tunable"));
    }

    #[test]
    fn errors_name_the_offending_item() {
        let bad_vr = XML.replace(
            r#"name="n" valueReference="1""#,
            r#"name="n" valueReference="-3""#,
        );
        let e = invalid(&bad_vr);
        assert!(e.contains("variable 'n'") && e.contains("-3"), "{e}");

        let bad_causality = XML.replace(r#"causality="output""#, r#"causality="sideways""#);
        let e = invalid(&bad_causality);
        assert!(e.contains("variable 'h'") && e.contains("sideways"), "{e}");

        let no_type = XML.replace(r#"<Real derivative="2" unit="m/s"/>"#, "");
        let e = invalid(&no_type);
        assert!(
            e.contains("variable 'der(h)'") && e.contains("no type"),
            "{e}"
        );

        let no_guid = XML.replace(r#"guid="{8c4e810f}""#, "");
        assert!(invalid(&no_guid).contains("guid"));

        let no_interface = XML
            .replace(r#"<ModelExchange modelIdentifier="bb_me" completedIntegratorStepNotNeeded="true"/>"#, "")
            .replace(r#"<CoSimulation modelIdentifier="bb_cs" canHandleVariableCommunicationStepSize="true">"#, "<X>")
            .replace("</CoSimulation>", "</X>");
        assert!(invalid(&no_interface).contains("neither"));

        let truncated = &XML[..XML.len() / 2];
        assert!(parse(truncated).is_err());
        assert!(invalid("<html/>").contains("<html>"));
    }
}
