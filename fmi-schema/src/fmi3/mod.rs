//! The FMI 3.0 reader: `modelDescription.xml` into the FMI 3.0 variables as declared
//! ([`Variable`]: every scalar type, arrays with their `<Dimension>`s, clocks) and into the
//! master's view of them ([`Description::info`], the [`ModelInfo`] an FMI 2.0 description
//! gives), so FMI 3.0 and FMI 2.0 units sit in one system.
//!
//! The master's view maps each FMI 3.0 type onto the master's five ([`master_type`]): Float32
//! and Float64 are Real, the integer types Integer, Binary a String of hexadecimal digits,
//! and an array is one entry per element, named `x[1]`, `x[2]` (`x[1,2]` for a matrix, row
//! major) as FMPy names them. A scalar keeps its value reference; an array element gets one
//! past every declared reference ([`Element`] says which variable and element it is). Clocks
//! have no place in that view: they are listed in [`Description::variables`] only, for an
//! importer to refuse and `hil-runner info` to show.
//!
//! Bounded and linear like the FMI 2.0 reader: one pass over the document, every count read
//! from it (dimensions, start values, states) checked against [`MAX_ARRAY`].

use std::collections::HashMap;

use quick_xml::Reader;
use quick_xml::events::Event;

use crate::{
    Causality, DefaultExperiment, DisplayUnit, EnumItem, Initial, MAX_ARRAY, ModelInfo, ParseError,
    VarInfo, VarType, Variability, attributes, causality_text, default_initial, display_unit,
    model_identifier, parse_bool, parse_f64, required, variability_text,
};

mod view;

#[cfg(test)]
mod tests;

/// The FMI 3.0 types of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fmi3Type {
    Float32,
    Float64,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Boolean,
    String,
    Binary,
    Enumeration,
    Clock,
}

impl Fmi3Type {
    /// The element name, which is also the type's name in `fmi3Get<Type>`.
    pub fn name(self) -> &'static str {
        use Fmi3Type::*;
        match self {
            Float32 => "Float32",
            Float64 => "Float64",
            Int8 => "Int8",
            UInt8 => "UInt8",
            Int16 => "Int16",
            UInt16 => "UInt16",
            Int32 => "Int32",
            UInt32 => "UInt32",
            Int64 => "Int64",
            UInt64 => "UInt64",
            Boolean => "Boolean",
            String => "String",
            Binary => "Binary",
            Enumeration => "Enumeration",
            Clock => "Clock",
        }
    }

    fn from_element(name: &str) -> Option<Fmi3Type> {
        use Fmi3Type::*;
        Some(match name {
            "Float32" => Float32,
            "Float64" => Float64,
            "Int8" => Int8,
            "UInt8" => UInt8,
            "Int16" => Int16,
            "UInt16" => UInt16,
            "Int32" => Int32,
            "UInt32" => UInt32,
            "Int64" => Int64,
            "UInt64" => UInt64,
            "Boolean" => Boolean,
            "String" => String,
            "Binary" => Binary,
            "Enumeration" => Enumeration,
            "Clock" => Clock,
            _ => return None,
        })
    }

    /// The `<TypeDefinitions>` element of this type (`Float64Type`, ...).
    fn from_type_definition(name: &str) -> Option<Fmi3Type> {
        Fmi3Type::from_element(name.strip_suffix("Type")?)
    }

    pub fn is_float(self) -> bool {
        matches!(self, Fmi3Type::Float32 | Fmi3Type::Float64)
    }

    /// Whether the type is one of the eight integer types (not Enumeration).
    pub fn is_integer(self) -> bool {
        use Fmi3Type::*;
        matches!(
            self,
            Int8 | UInt8 | Int16 | UInt16 | Int32 | UInt32 | Int64 | UInt64
        )
    }

    /// The range of an integer type (Enumeration: Int64's), as `i128` to hold both ends of all.
    pub fn integer_range(self) -> Option<(i128, i128)> {
        use Fmi3Type::*;
        Some(match self {
            Int8 => (i8::MIN.into(), i8::MAX.into()),
            UInt8 => (0, u8::MAX.into()),
            Int16 => (i16::MIN.into(), i16::MAX.into()),
            UInt16 => (0, u16::MAX.into()),
            Int32 => (i32::MIN.into(), i32::MAX.into()),
            UInt32 => (0, u32::MAX.into()),
            Int64 | Enumeration => (i64::MIN.into(), i64::MAX.into()),
            UInt64 => (0, u64::MAX.into()),
            _ => return None,
        })
    }
}

/// The master's type for an FMI 3.0 type; `None` for a Clock, which the master has no use of.
pub fn master_type(ty: Fmi3Type) -> Option<VarType> {
    use Fmi3Type::*;
    Some(match ty {
        Float32 | Float64 => VarType::Real,
        Int8 | UInt8 | Int16 | UInt16 | Int32 | UInt32 | Int64 | UInt64 => VarType::Integer,
        Boolean => VarType::Boolean,
        String | Binary => VarType::String,
        Enumeration => VarType::Enumeration,
        Clock => return None,
    })
}

/// FMI 3.0's causalities: FMI 2.0's and the structural parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality3 {
    Common(Causality),
    /// Sets array sizes; changeable in configuration mode only, which this master never
    /// enters, so it keeps its start value.
    StructuralParameter,
}

impl Causality3 {
    pub fn text(self) -> &'static str {
        match self {
            Causality3::Common(c) => causality_text(c),
            Causality3::StructuralParameter => "structuralParameter",
        }
    }
}

/// One `<Dimension>` of an array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// `start="n"`: a fixed size.
    Fixed(u64),
    /// `valueReference="vr"`: the size is the value of that structural parameter (or constant).
    Variable(u32),
}

/// An `<Alias>` of a variable: another name for the same value.
#[derive(Debug, Clone, PartialEq)]
pub struct Alias {
    pub name: String,
    pub description: Option<String>,
    pub display_unit: Option<String>,
}

/// The attributes of a `<Clock>` (or a `<ClockType>` it declares) that say when it ticks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClockAttrs {
    /// `intervalVariability`: constant, fixed, tunable, changing, countdown or triggered.
    pub interval_variability: Option<String>,
    pub interval_decimal: Option<f64>,
    pub shift_decimal: Option<f64>,
    pub supports_fraction: bool,
}

/// One variable as declared, an array or a scalar, of any type.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub ty: Fmi3Type,
    pub causality: Causality3,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub description: Option<String>,
    pub declared_type: Option<String>,
    /// The `<Dimension>`s, outermost first; empty for a scalar.
    pub dimensions: Vec<Dimension>,
    /// The size of each dimension, resolved (a structural parameter's start value).
    pub shape: Vec<usize>,
    /// The start value of each element, as written (Binary: hexadecimal digits).
    pub start: Vec<String>,
    /// From the variable or else its declared type.
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// An Enumeration's items, from its declared type.
    pub items: Vec<EnumItem>,
    /// `derivative="vr"`: the variable this one is the derivative of.
    pub derivative: Option<u32>,
    /// `clocks="vr ..."`: the clocks this variable is clocked by (empty: not clocked).
    pub clocks: Vec<u32>,
    /// `intermediateUpdate="true"`.
    pub intermediate_update: bool,
    pub aliases: Vec<Alias>,
    /// A Clock's own attributes (default for other types).
    pub clock: ClockAttrs,
}

impl Variable {
    /// Number of elements: 1 for a scalar, the product of the shape for an array.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn is_array(&self) -> bool {
        !self.dimensions.is_empty()
    }

    /// The name of element `k` (0-based, row major): `x[1]`, `m[2,1]`; the name itself for a
    /// scalar.
    pub fn element_name(&self, k: usize) -> String {
        element_name(&self.name, &self.shape, k)
    }
}

/// `name[i,j]` of element `k` (0-based, row major) of an array of `shape`, 1-based indices.
pub fn element_name(name: &str, shape: &[usize], k: usize) -> String {
    if shape.is_empty() {
        return name.to_owned();
    }
    let mut idx = vec![0usize; shape.len()];
    let mut rest = k;
    for (d, &n) in shape.iter().enumerate().rev() {
        let n = n.max(1);
        idx[d] = rest % n + 1;
        rest /= n;
    }
    let list: Vec<String> = idx.iter().map(usize::to_string).collect();
    format!("{name}[{}]", list.join(","))
}

/// One entry of the master's view ([`Description::info`]`.variables`): which declared variable
/// and which of its elements it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Element {
    /// Index into [`Description::variables`].
    pub variable: usize,
    /// The element, 0-based row major (0 for a scalar).
    pub index: usize,
}

/// `<CoSimulation>`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub can_handle_variable_communication_step_size: bool,
    pub has_event_mode: bool,
    pub might_return_early_from_do_step: bool,
    pub provides_intermediate_update: bool,
    pub fixed_internal_step_size: Option<f64>,
}

/// `<ModelExchange>`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub needs_completed_integrator_step: bool,
}

/// What every interface element declares alike.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InterfaceFlags {
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivatives: bool,
    pub provides_adjoint_derivatives: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub needs_execution_tool: bool,
}

/// The FMI 3.0 model description.
#[derive(Debug, Clone)]
pub struct Description {
    /// The master's view (see the module documentation); `fmi_version` is the document's,
    /// `guid` its `instantiationToken`.
    pub info: ModelInfo,
    /// One per entry of `info.variables`.
    pub elements: Vec<Element>,
    /// The variables as declared, in document order.
    pub variables: Vec<Variable>,
    pub co_simulation: Option<CoSimulation>,
    pub model_exchange: Option<ModelExchange>,
    /// `<ScheduledExecution modelIdentifier>`.
    pub scheduled_execution: Option<String>,
    /// Per interface element: CS, ME, SE.
    pub flags: [Option<InterfaceFlags>; 3],
    pub log_categories: Vec<String>,
    /// `<ModelStructure>`, as value references.
    pub outputs: Vec<u32>,
    pub continuous_state_derivatives: Vec<u32>,
    pub clocked_states: Vec<u32>,
    pub initial_unknowns: Vec<u32>,
    pub event_indicators: Vec<u32>,
}

impl Description {
    /// The declared variable of value reference `vr`.
    pub fn by_vr(&self, vr: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.vr == vr)
    }

    /// The declared variable called `name` (an alias's name finds the variable it names).
    pub fn by_name(&self, name: &str) -> Option<&Variable> {
        self.variables
            .iter()
            .find(|v| v.name == name || v.aliases.iter().any(|a| a.name == name))
    }

    /// Whether any declared interface offers FMU state get/set.
    pub fn can_get_and_set_fmu_state(&self) -> bool {
        self.flags
            .iter()
            .flatten()
            .any(|f| f.can_get_and_set_fmu_state)
    }
}

/// Whether `version` is an FMI 3.0 `fmiVersion` ("3.0", "3.0.1", "3.0.2", ...).
pub fn is_fmi3_version(version: &str) -> bool {
    version == "3.0" || version.starts_with("3.0.") || version.starts_with("3.")
}

/// A variable being read.
struct Open {
    var: Variable,
    dims_present: bool,
    /// `<Start value>` children of a String or Binary.
    start_children: Vec<String>,
    start_attr: Option<String>,
    /// Own attributes, before the declared type fills in what they leave out.
    own: TypeAttrs,
}

/// What a variable inherits from its declared type where it says nothing itself.
#[derive(Debug, Clone, Default)]
struct TypeAttrs {
    unit: Option<String>,
    display_unit: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
    clock: ClockAttrs,
}

impl TypeAttrs {
    fn read(attrs: &HashMap<String, String>, elem: &str) -> Result<Self, String> {
        Ok(TypeAttrs {
            unit: attrs.get("unit").cloned(),
            display_unit: attrs.get("displayUnit").cloned(),
            min: parse_number(attrs, "min", elem)?,
            max: parse_number(attrs, "max", elem)?,
            clock: ClockAttrs {
                interval_variability: attrs.get("intervalVariability").cloned(),
                interval_decimal: parse_f64(attrs, "intervalDecimal", elem)?,
                shift_decimal: parse_f64(attrs, "shiftDecimal", elem)?,
                supports_fraction: parse_bool(attrs, "supportsFraction", elem)?.unwrap_or(false),
            },
        })
    }

    fn or(self, declared: &TypeAttrs) -> Self {
        TypeAttrs {
            unit: self.unit.or_else(|| declared.unit.clone()),
            display_unit: self.display_unit.or_else(|| declared.display_unit.clone()),
            min: self.min.or(declared.min),
            max: self.max.or(declared.max),
            clock: ClockAttrs {
                interval_variability: self
                    .clock
                    .interval_variability
                    .or_else(|| declared.clock.interval_variability.clone()),
                interval_decimal: self
                    .clock
                    .interval_decimal
                    .or(declared.clock.interval_decimal),
                shift_decimal: self.clock.shift_decimal.or(declared.clock.shift_decimal),
                supports_fraction: self.clock.supports_fraction || declared.clock.supports_fraction,
            },
        }
    }
}

/// `min`/`max` of any numeric type: an integer bound beyond 2^53 is kept approximately (the
/// master compares in f64), which is what it is there for.
fn parse_number(
    attrs: &HashMap<String, String>,
    key: &str,
    elem: &str,
) -> Result<Option<f64>, String> {
    match attrs.get(key) {
        None => Ok(None),
        Some(s) => match s.trim().parse::<i128>() {
            Ok(i) => Ok(Some(i as f64)),
            Err(_) => parse_f64(attrs, key, elem),
        },
    }
}

/// A value-reference list attribute (`dependencies`, `clocks`).
fn vr_list(text: &str, what: &str) -> Result<Vec<u32>, String> {
    text.split_whitespace()
        .map(|t| {
            t.parse::<u32>()
                .map_err(|_| format!("{what}: '{t}' is not a value reference"))
        })
        .collect()
}

fn parse_vr(attrs: &HashMap<String, String>, elem: &str) -> Result<u32, String> {
    let text = required(attrs, "valueReference", elem)?;
    text.trim()
        .parse::<u32>()
        .map_err(|_| format!("{elem}: valueReference=\"{text}\" is not an unsigned 32-bit integer"))
}

fn flags(attrs: &HashMap<String, String>, elem: &str) -> Result<InterfaceFlags, String> {
    let b = |key| parse_bool(attrs, key, elem).map(|v| v.unwrap_or(false));
    Ok(InterfaceFlags {
        can_get_and_set_fmu_state: b("canGetAndSetFMUState")?,
        can_serialize_fmu_state: b("canSerializeFMUState")?,
        provides_directional_derivatives: b("providesDirectionalDerivatives")?,
        provides_adjoint_derivatives: b("providesAdjointDerivatives")?,
        can_be_instantiated_only_once_per_process: b("canBeInstantiatedOnlyOncePerProcess")?,
        needs_execution_tool: b("needsExecutionTool")?,
    })
}

fn causality(attrs: &HashMap<String, String>, what: &str) -> Result<Causality3, String> {
    Ok(match attrs.get("causality").map(String::as_str) {
        None | Some("local") => Causality3::Common(Causality::Local),
        Some("parameter") => Causality3::Common(Causality::Parameter),
        Some("calculatedParameter") => Causality3::Common(Causality::CalculatedParameter),
        Some("input") => Causality3::Common(Causality::Input),
        Some("output") => Causality3::Common(Causality::Output),
        Some("independent") => Causality3::Common(Causality::Independent),
        Some("structuralParameter") => Causality3::StructuralParameter,
        Some(other) => return Err(format!("{what}: unknown causality \"{other}\"")),
    })
}

fn open_variable(
    ty: Fmi3Type,
    attrs: &HashMap<String, String>,
    index: usize,
) -> Result<Open, String> {
    let name = attrs
        .get("name")
        .cloned()
        .ok_or_else(|| format!("{} variable #{} has no name", ty.name(), index + 1))?;
    let what = format!("variable '{name}'");
    let vr = parse_vr(attrs, &what)?;
    let causality = causality(attrs, &what)?;
    let variability = match attrs.get("variability").map(String::as_str) {
        None if ty.is_float() => Variability::Continuous,
        None => Variability::Discrete,
        Some("continuous") => Variability::Continuous,
        Some("constant") => Variability::Constant,
        Some("fixed") => Variability::Fixed,
        Some("tunable") => Variability::Tunable,
        Some("discrete") => Variability::Discrete,
        Some(other) => return Err(format!("{what}: unknown variability \"{other}\"")),
    };
    let initial = match attrs.get("initial").map(String::as_str) {
        None => None,
        Some("exact") => Some(Initial::Exact),
        Some("approx") => Some(Initial::Approx),
        Some("calculated") => Some(Initial::Calculated),
        Some(other) => return Err(format!("{what}: unknown initial \"{other}\"")),
    };
    let derivative = match attrs.get("derivative") {
        None => None,
        Some(d) => Some(
            d.trim()
                .parse::<u32>()
                .map_err(|_| format!("{what}: derivative=\"{d}\" is not a value reference"))?,
        ),
    };
    let clocks = match attrs.get("clocks") {
        None => Vec::new(),
        Some(list) => vr_list(list, &format!("{what} clocks"))?,
    };
    let own = TypeAttrs::read(attrs, &what)?;
    Ok(Open {
        var: Variable {
            name,
            vr,
            ty,
            causality,
            variability,
            initial,
            description: attrs.get("description").cloned(),
            declared_type: attrs.get("declaredType").cloned(),
            dimensions: Vec::new(),
            shape: Vec::new(),
            start: Vec::new(),
            unit: None,
            display_unit: None,
            min: None,
            max: None,
            items: Vec::new(),
            derivative,
            clocks,
            intermediate_update: parse_bool(attrs, "intermediateUpdate", &what)?.unwrap_or(false),
            aliases: Vec::new(),
            clock: ClockAttrs::default(),
        },
        dims_present: false,
        start_children: Vec::new(),
        start_attr: attrs.get("start").cloned(),
        own,
    })
}

/// Parses an FMI 3.0 document; another `fmiVersion` is [`ParseError::Version`].
pub fn parse(xml: &str) -> Result<Description, ParseError> {
    let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
    let mut reader = Reader::from_str(xml);
    let mut stack: Vec<String> = Vec::new();
    let mut root: Option<HashMap<String, String>> = None;
    let mut co_simulation = None;
    let mut model_exchange = None;
    let mut scheduled_execution = None;
    let mut iflags: [Option<InterfaceFlags>; 3] = [None, None, None];
    let mut default_experiment = None;
    let mut types: HashMap<String, (Fmi3Type, TypeAttrs)> = HashMap::new();
    let mut open_type: Option<String> = None;
    let mut enum_items: HashMap<String, Vec<EnumItem>> = HashMap::new();
    let mut display_units: HashMap<String, Vec<DisplayUnit>> = HashMap::new();
    let mut open_unit: Option<String> = None;
    let mut log_categories = Vec::new();
    let mut variables: Vec<Variable> = Vec::new();
    let mut opens: Vec<(TypeAttrs, Option<String>, Vec<String>)> = Vec::new();
    let mut open: Option<Open> = None;
    let (mut outputs, mut derivatives, mut clocked, mut initial_unknowns, mut indicators) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut dependencies: HashMap<u32, Option<Vec<u32>>> = HashMap::new();
    let mut dependency_entries = 0usize;
    let mut items_read = 0usize;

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
                if stack.last().map(String::as_str) == Some("ModelVariables")
                    && let Some(o) = open.take()
                {
                    opens.push((o.own, o.start_attr, o.start_children));
                    let mut v = o.var;
                    if !o.dims_present {
                        v.dimensions.clear();
                    }
                    variables.push(v);
                }
                match closed.as_deref() {
                    Some(t) if t.ends_with("Type") => open_type = None,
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
                    Some(v) if is_fmi3_version(v) => {}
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
                let elem = "<CoSimulation>";
                let b = |key| parse_bool(&attrs, key, elem).map(|v| v.unwrap_or(false));
                co_simulation = Some(CoSimulation {
                    model_identifier: model_identifier(&attrs, elem)?,
                    can_handle_variable_communication_step_size: b(
                        "canHandleVariableCommunicationStepSize",
                    )?,
                    has_event_mode: b("hasEventMode")?,
                    might_return_early_from_do_step: b("mightReturnEarlyFromDoStep")?,
                    provides_intermediate_update: b("providesIntermediateUpdate")?,
                    fixed_internal_step_size: parse_f64(&attrs, "fixedInternalStepSize", elem)?,
                });
                iflags[0] = Some(flags(&attrs, elem)?);
            }
            (Some("fmiModelDescription"), "ModelExchange") => {
                let elem = "<ModelExchange>";
                model_exchange = Some(ModelExchange {
                    model_identifier: model_identifier(&attrs, elem)?,
                    needs_completed_integrator_step: parse_bool(
                        &attrs,
                        "needsCompletedIntegratorStep",
                        elem,
                    )?
                    .unwrap_or(false),
                });
                iflags[1] = Some(flags(&attrs, elem)?);
            }
            (Some("fmiModelDescription"), "ScheduledExecution") => {
                let elem = "<ScheduledExecution>";
                scheduled_execution = Some(model_identifier(&attrs, elem)?);
                iflags[2] = Some(flags(&attrs, elem)?);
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
            (Some("LogCategories"), "Category") => {
                log_categories.push(required(&attrs, "name", "<Category>")?);
            }
            (Some("UnitDefinitions"), "Unit") => {
                let unit = required(&attrs, "name", "<Unit>")?;
                display_units.entry(unit.clone()).or_default();
                open_unit = Some(unit);
            }
            (Some("Unit"), "DisplayUnit") => {
                if let Some(unit) = &open_unit {
                    let elem = format!("<DisplayUnit> of unit '{unit}'");
                    // An inverse display unit (1/(factor·value + offset)) is not the master's
                    // affine kind: left out, so nothing is shown in it.
                    if !parse_bool(&attrs, "inverse", &elem)?.unwrap_or(false) {
                        display_units
                            .entry(unit.clone())
                            .or_default()
                            .push(display_unit(&attrs, unit)?);
                    }
                }
            }
            (Some("TypeDefinitions"), t) => {
                let Some(ty) = Fmi3Type::from_type_definition(t) else {
                    continue_unknown(&mut stack, &name, is_empty);
                    continue;
                };
                let type_name = required(&attrs, "name", &format!("<{t}>"))?;
                let elem = format!("<{t}> '{type_name}'");
                types.insert(type_name.clone(), (ty, TypeAttrs::read(&attrs, &elem)?));
                if ty == Fmi3Type::Enumeration {
                    enum_items.entry(type_name.clone()).or_default();
                }
                open_type = Some(type_name);
            }
            (Some("EnumerationType"), "Item") => {
                if let Some(t) = &open_type {
                    items_read += 1;
                    if items_read > MAX_ARRAY {
                        return Err(format!(
                            "<TypeDefinitions> hold more than this importer's limit of \
                             {MAX_ARRAY} enumeration items"
                        )
                        .into());
                    }
                    let elem = format!("<Item> of type '{t}'");
                    let item_name = required(&attrs, "name", &elem)?;
                    let text = required(&attrs, "value", &elem)?;
                    // FMI 3.0 enumerations are Int64; the master's Integer is 32-bit.
                    let value = text.trim().parse::<i32>().map_err(|_| {
                        format!(
                            "{elem} '{item_name}': value=\"{text}\" is not a 32-bit integer \
                             (the master's Enumeration values are 32-bit)"
                        )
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
            (Some("ModelVariables"), t) => {
                let Some(ty) = Fmi3Type::from_element(t) else {
                    return Err(format!(
                        "<ModelVariables> holds <{t}>, which is no FMI 3.0 variable type"
                    )
                    .into());
                };
                if variables.len() >= MAX_ARRAY {
                    return Err(format!(
                        "<ModelVariables> holds more than this importer's limit of {MAX_ARRAY} \
                         variables"
                    )
                    .into());
                }
                let o = open_variable(ty, &attrs, variables.len())?;
                if is_empty {
                    opens.push((o.own, o.start_attr, o.start_children));
                    variables.push(o.var);
                } else {
                    open = Some(o);
                }
            }
            (Some(_), "Dimension") if stack.len() == 3 && open.is_some() => {
                if let Some(o) = open.as_mut() {
                    let what = format!("<Dimension> of variable '{}'", o.var.name);
                    let dim = match (attrs.get("start"), attrs.get("valueReference")) {
                        (Some(s), None) => Dimension::Fixed(
                            s.trim()
                                .parse::<u64>()
                                .map_err(|_| format!("{what}: start=\"{s}\" is not a size"))?,
                        ),
                        (None, Some(_)) => Dimension::Variable(parse_vr(&attrs, &what)?),
                        _ => {
                            return Err(format!(
                                "{what} needs either start or valueReference, not both or none"
                            )
                            .into());
                        }
                    };
                    if o.var.dimensions.len() >= 32 {
                        return Err(format!("{what}: more than 32 dimensions").into());
                    }
                    o.var.dimensions.push(dim);
                    o.dims_present = true;
                }
            }
            (Some(_), "Start") if stack.len() == 3 && open.is_some() => {
                if let Some(o) = open.as_mut() {
                    let what = format!("<Start> of variable '{}'", o.var.name);
                    if o.start_children.len() >= MAX_ARRAY {
                        return Err(format!("{what}: more than {MAX_ARRAY} start values").into());
                    }
                    o.start_children.push(required(&attrs, "value", &what)?);
                }
            }
            (Some(_), "Alias") if stack.len() == 3 && open.is_some() => {
                if let Some(o) = open.as_mut() {
                    let what = format!("<Alias> of variable '{}'", o.var.name);
                    o.var.aliases.push(Alias {
                        name: required(&attrs, "name", &what)?,
                        description: attrs.get("description").cloned(),
                        display_unit: attrs.get("displayUnit").cloned(),
                    });
                }
            }
            (Some("ModelStructure"), kind) => {
                let elem = format!("<ModelStructure><{kind}>");
                let vr = parse_vr(&attrs, &elem)?;
                let list = match kind {
                    "Output" => &mut outputs,
                    "ContinuousStateDerivative" => &mut derivatives,
                    "ClockedState" => &mut clocked,
                    "InitialUnknown" => &mut initial_unknowns,
                    "EventIndicator" => &mut indicators,
                    _ => {
                        continue_unknown(&mut stack, &name, is_empty);
                        continue;
                    }
                };
                list.push(vr);
                if kind == "Output" {
                    let deps = match attrs.get("dependencies") {
                        None => None,
                        Some(text) => Some(vr_list(text, &elem)?),
                    };
                    dependency_entries += deps.as_ref().map_or(1, Vec::len);
                    if dependency_entries > MAX_ARRAY {
                        return Err(format!(
                            "<ModelStructure> lists more than this importer's limit of \
                             {MAX_ARRAY} dependencies"
                        )
                        .into());
                    }
                    dependencies.insert(vr, deps);
                }
            }
            _ => {}
        }
        if !is_empty {
            stack.push(name);
        }
    }

    let root = root.ok_or("no <fmiModelDescription> element")?;
    if co_simulation.is_none() && model_exchange.is_none() && scheduled_execution.is_none() {
        return Err(
            "neither <CoSimulation>, <ModelExchange> nor <ScheduledExecution> is declared".into(),
        );
    }
    finish_variables(&mut variables, opens, &types, &enum_items)?;
    let raw = Raw {
        root,
        co_simulation,
        model_exchange,
        scheduled_execution,
        flags: iflags,
        default_experiment,
        log_categories,
        variables,
        outputs,
        derivatives,
        clocked,
        initial_unknowns,
        indicators,
        dependencies,
        display_units,
    };
    Ok(view::build(raw)?)
}

/// An element the reader does not know, in a place where it skips such: nothing to do but
/// keep the nesting right (the caller pushes it).
fn continue_unknown(stack: &mut Vec<String>, name: &str, is_empty: bool) {
    if !is_empty {
        stack.push(name.to_owned());
    }
}

/// Everything read, before the master's view is made.
struct Raw {
    root: HashMap<String, String>,
    co_simulation: Option<CoSimulation>,
    model_exchange: Option<ModelExchange>,
    scheduled_execution: Option<String>,
    flags: [Option<InterfaceFlags>; 3],
    default_experiment: Option<DefaultExperiment>,
    log_categories: Vec<String>,
    variables: Vec<Variable>,
    outputs: Vec<u32>,
    derivatives: Vec<u32>,
    clocked: Vec<u32>,
    initial_unknowns: Vec<u32>,
    indicators: Vec<u32>,
    dependencies: HashMap<u32, Option<Vec<u32>>>,
    display_units: HashMap<String, Vec<DisplayUnit>>,
}

/// Declared types filled in, shapes resolved, start values split per element, and the rules
/// of the standard checked (unique names and references, allowed causality/variability).
fn finish_variables(
    variables: &mut [Variable],
    opens: Vec<(TypeAttrs, Option<String>, Vec<String>)>,
    types: &HashMap<String, (Fmi3Type, TypeAttrs)>,
    enum_items: &HashMap<String, Vec<EnumItem>>,
) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    let mut vrs: HashMap<u32, usize> = HashMap::new();
    for (i, v) in variables.iter().enumerate() {
        if !names.insert(v.name.as_str()) {
            return Err(format!("two variables are named '{}'", v.name));
        }
        for a in &v.aliases {
            if !names.insert(a.name.as_str()) {
                return Err(format!(
                    "two variables are named '{}' (one an alias)",
                    a.name
                ));
            }
        }
        if let Some(j) = vrs.insert(v.vr, i) {
            return Err(format!(
                "variables '{}' and '{}' share value reference {} (FMI 3.0 makes references \
                 unique; an alias is an <Alias> element)",
                variables[j].name, v.name, v.vr
            ));
        }
    }
    let starts: Vec<Option<String>> = opens.iter().map(|o| o.1.clone()).collect();
    for (v, (own, start_attr, start_children)) in variables.iter_mut().zip(opens) {
        let declared = match &v.declared_type {
            None => None,
            Some(t) => match types.get(t) {
                Some((ty, attrs)) if *ty == v.ty => Some(attrs),
                Some((ty, _)) => {
                    return Err(format!(
                        "variable '{}' ({}) declares type '{t}', which is a {}",
                        v.name,
                        v.ty.name(),
                        ty.name()
                    ));
                }
                None => {
                    return Err(format!(
                        "variable '{}' is of type '{t}', which <TypeDefinitions> does not define",
                        v.name
                    ));
                }
            },
        };
        let a = match declared {
            Some(d) => own.or(d),
            None => own,
        };
        (v.unit, v.display_unit, v.min, v.max, v.clock) =
            (a.unit, a.display_unit, a.min, a.max, a.clock);
        if v.ty == Fmi3Type::Enumeration {
            let t = v.declared_type.as_ref().ok_or_else(|| {
                format!(
                    "Enumeration variable '{}' has no declaredType (FMI 3.0 requires one)",
                    v.name
                )
            })?;
            v.items = enum_items.get(t).cloned().unwrap_or_default();
        }
        if let Some(why) = forbidden(v) {
            return Err(format!(
                "variable '{}': causality \"{}\" with variability \"{}\" is not allowed ({why})",
                v.name,
                v.causality.text(),
                variability_text(v.variability)
            ));
        }
        v.start = match (start_attr, start_children.is_empty()) {
            (Some(s), _) if matches!(v.ty, Fmi3Type::String) => vec![s],
            (Some(s), _) => s.split_whitespace().map(str::to_owned).collect(),
            (None, false) => start_children,
            (None, true) => Vec::new(),
        };
        if v.start.len() > MAX_ARRAY {
            return Err(format!(
                "variable '{}' has more than {MAX_ARRAY} start values",
                v.name
            ));
        }
    }
    // Shapes: fixed sizes, or the start value of the structural parameter named.
    for i in 0..variables.len() {
        let mut shape = Vec::with_capacity(variables[i].dimensions.len());
        for d in variables[i].dimensions.clone() {
            let n = match d {
                Dimension::Fixed(n) => n,
                Dimension::Variable(vr) => {
                    let what = format!(
                        "<Dimension valueReference=\"{vr}\"> of variable '{}'",
                        variables[i].name
                    );
                    let j = *vrs
                        .get(&vr)
                        .ok_or_else(|| format!("{what}: no variable has that reference"))?;
                    let p = &variables[j];
                    let is_size = p.ty.is_integer()
                        && !p.is_array()
                        && (p.causality == Causality3::StructuralParameter
                            || p.variability == Variability::Constant);
                    if !is_size {
                        return Err(format!(
                            "{what}: '{}' is not a scalar integer structural parameter or \
                             constant",
                            p.name
                        ));
                    }
                    let text = starts[j]
                        .as_deref()
                        .ok_or_else(|| format!("{what}: '{}' has no start value", p.name))?;
                    text.trim().parse::<u64>().map_err(|_| {
                        format!("{what}: '{}' starts at \"{text}\", not a size", p.name)
                    })?
                }
            };
            shape.push(usize::try_from(n).unwrap_or(usize::MAX));
        }
        let len = shape
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .filter(|&n| n <= MAX_ARRAY)
            .ok_or_else(|| {
                format!(
                    "variable '{}' has shape {shape:?}, more than this importer's limit of \
                     {MAX_ARRAY} elements",
                    variables[i].name
                )
            })?;
        let v = &mut variables[i];
        v.shape = shape;
        if !v.start.is_empty() && v.start.len() != len {
            if v.start.len() == 1 && v.is_array() {
                // One value for every element.
                let one = v.start[0].clone();
                v.start = vec![one; len];
            } else {
                return Err(format!(
                    "variable '{}' has {} start values for its {len} elements",
                    v.name,
                    v.start.len()
                ));
            }
        }
    }
    Ok(())
}

/// Why a causality/variability pair is forbidden by FMI 3.0 §2.4.7.4, if it is.
fn forbidden(v: &Variable) -> Option<&'static str> {
    use Causality as C;
    use Variability as V;
    let c = match v.causality {
        Causality3::StructuralParameter => {
            return match v.variability {
                V::Fixed | V::Tunable => None,
                _ => Some("structural parameters are fixed or tunable"),
            };
        }
        Causality3::Common(c) => c,
    };
    match (c, v.variability) {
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
        (_, V::Continuous) if !v.ty.is_float() => {
            Some("only Float32 and Float64 variables are continuous")
        }
        _ => None,
    }
}

/// The `initial` of a variable whose attribute is absent: FMI 2.0's table, a structural
/// parameter like a parameter.
pub fn default_initial3(causality: Causality3, variability: Variability) -> Initial {
    match causality {
        Causality3::StructuralParameter => Initial::Exact,
        Causality3::Common(c) => default_initial(c, variability),
    }
}

/// For the view: one entry of the master's variable list.
pub(crate) fn master_var(v: &Variable, k: usize, vr: u32) -> Option<VarInfo> {
    let ty = master_type(v.ty)?;
    let causality = match v.causality {
        // Never set by this master (no configuration mode): read like a local.
        Causality3::StructuralParameter => Causality::Local,
        Causality3::Common(c) => c,
    };
    Some(VarInfo {
        name: v.element_name(k),
        vr,
        ty,
        causality,
        variability: v.variability,
        initial: v.initial,
        start: v.start.get(k).cloned(),
        unit: v.unit.clone(),
        display_unit: v.display_unit.clone(),
        display_units: Vec::new(),
        min: tighter(v.min, type_bounds(v.ty).0, f64::max),
        max: tighter(v.max, type_bounds(v.ty).1, f64::min),
        description: v.description.clone(),
        items: v.items.clone(),
        derivative: None,
    })
}

/// The ends of an integer type's range that are narrower than the master's 32-bit Integer
/// (Int8's both, a UInt's 0; none of Int32's or Int64's): as the variable's `min`/`max` where
/// it declares none tighter, a start value or input the type cannot hold is refused before the
/// run, with the other range checks, rather than by the call that would set it.
fn type_bounds(ty: Fmi3Type) -> (Option<f64>, Option<f64>) {
    let Some((lo, hi)) = ty.integer_range() else {
        return (None, None);
    };
    let inside = |x: i128| i128::from(i32::MIN) < x && x < i128::from(i32::MAX);
    (
        inside(lo).then_some(lo as f64),
        inside(hi).then_some(hi as f64),
    )
}

/// The tighter of a declared bound and a type's (`pick`: `f64::max` for a minimum).
fn tighter(declared: Option<f64>, of_type: Option<f64>, pick: fn(f64, f64) -> f64) -> Option<f64> {
    match (declared, of_type) {
        (Some(d), Some(t)) => Some(pick(d, t)),
        (d, t) => d.or(t),
    }
}
