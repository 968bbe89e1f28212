//! Every problem of a model description at once, each with its line (`hil-runner validate`).
//!
//! [`parse`](crate::parse) stops at the first problem, which is right for loading: the run
//! cannot start anyway. A user fixing an FMU wants the whole list, so this module reads the
//! document a second, lenient way into a small tree of what the FMI 2.0 schema and standard
//! constrain, and runs every check on it: the schema's (required attributes, their types and
//! enumerations, one type element per variable), the standard's (§2.2: causality,
//! variability and initial combinations, start values, units, aliases, the model structure,
//! as FMPy's `validate_fmu` checks them) and this importer's (C-identifier model
//! identifiers, array limits, start values inside `[min, max]`). Whatever `parse` still
//! refuses is reported too, so nothing the importer would refuse goes unsaid.

use std::collections::{BTreeMap, HashMap, HashSet};

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

use crate::{Causality, Initial, VarType, Variability, default_initial};

/// One problem: the line of the element it is about (1-based; 0 for the document as a
/// whole) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Problem {
    pub line: usize,
    pub message: String,
}

/// An element of interest: its line and attributes.
#[derive(Debug, Default, Clone)]
struct Elem {
    line: usize,
    attrs: HashMap<String, String>,
}

#[derive(Debug, Default)]
struct Var {
    elem: Elem,
    /// The type elements (`Real`, …) it holds: exactly one is valid.
    types: Vec<(String, Elem)>,
}

/// A `<SimpleType>`, its type elements (by name) and an Enumeration's items.
type SimpleType = (Elem, Vec<(String, Elem)>, Vec<Elem>);

#[derive(Debug, Default)]
struct Doc {
    root: Option<(String, Elem)>,
    cs: Option<Elem>,
    me: Option<Elem>,
    experiment: Option<Elem>,
    units: Vec<(Elem, Vec<Elem>)>,
    /// `<SimpleType>` with its type elements and, for an Enumeration, its items.
    types: Vec<SimpleType>,
    categories: Vec<Elem>,
    vars: Vec<Var>,
    outputs: Vec<Elem>,
    derivatives: Vec<Elem>,
    initial_unknowns: Vec<Elem>,
}

/// Every problem of the document `xml`, sorted by line.
pub fn validate(xml: &str) -> Vec<Problem> {
    let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
    let lines = LineIndex::new(xml);
    let mut out = Vec::new();
    let doc = match read(xml, &lines) {
        Ok(doc) => doc,
        Err(p) => return vec![p],
    };
    check(&doc, &mut out);
    // What the importer's reader still refuses, said in its words.
    if out.is_empty()
        && let Err(e) = crate::parse(xml)
    {
        out.push(Problem {
            line: 0,
            message: match e {
                crate::ParseError::Version(v) => format!(
                    "fmiVersion {} is not \"2.0\"",
                    v.map_or("missing".into(), |v| format!("\"{v}\""))
                ),
                crate::ParseError::Invalid(r) => r,
            },
        });
    }
    out.sort();
    out.dedup();
    out
}

/// Byte offsets of line starts: a position's line by binary search.
struct LineIndex(Vec<usize>);

impl LineIndex {
    fn new(text: &str) -> LineIndex {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex(starts)
    }

    fn line(&self, pos: usize) -> usize {
        match self.0.binary_search(&pos) {
            Ok(i) => i + 1,
            Err(i) => i,
        }
    }
}

fn attrs_of(e: &BytesStart<'_>, line: usize) -> Result<HashMap<String, String>, Problem> {
    let mut map = HashMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| Problem {
            line,
            message: format!("malformed attribute: {err}"),
        })?;
        let key = a.key.local_name().into_inner().to_owned();
        let value = a
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|err| Problem {
                line,
                message: format!("attribute {key}: {err}"),
            })?
            .into_owned();
        map.insert(key, value);
    }
    Ok(map)
}

/// The tree of what the checks look at; an XML syntax error is the one problem then.
fn read(xml: &str, lines: &LineIndex) -> Result<Doc, Problem> {
    let mut reader = Reader::from_str(xml);
    let mut stack: Vec<String> = Vec::new();
    let mut doc = Doc::default();
    loop {
        let pos = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| Problem {
            line: lines.line(reader.buffer_position() as usize),
            message: format!("XML syntax error: {e}"),
        })?;
        let (e, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                stack.pop();
                continue;
            }
            Event::Eof => {
                if let Some(open) = stack.last() {
                    return Err(Problem {
                        line: lines.line(pos),
                        message: format!("the document ends inside <{open}>"),
                    });
                }
                break;
            }
            _ => continue,
        };
        // The element starts at its '<', after any whitespace before it.
        let start = pos + xml[pos..].find('<').unwrap_or(0);
        let line = lines.line(start);
        let name = e.local_name().into_inner().to_owned();
        let elem = Elem {
            line,
            attrs: attrs_of(e, line)?,
        };
        let parent = stack.last().map(String::as_str);
        let grand = stack.len().checked_sub(2).map(|i| stack[i].as_str());
        match (grand, parent, name.as_str()) {
            (_, None, _) => doc.root = Some((name.clone(), elem)),
            (_, Some("fmiModelDescription"), "CoSimulation") => doc.cs = Some(elem),
            (_, Some("fmiModelDescription"), "ModelExchange") => doc.me = Some(elem),
            (_, Some("fmiModelDescription"), "DefaultExperiment") => doc.experiment = Some(elem),
            (_, Some("UnitDefinitions"), "Unit") => doc.units.push((elem, Vec::new())),
            (_, Some("Unit"), "DisplayUnit") => {
                if let Some(u) = doc.units.last_mut() {
                    u.1.push(elem);
                }
            }
            (_, Some("TypeDefinitions"), "SimpleType") => {
                doc.types.push((elem, Vec::new(), Vec::new()))
            }
            (_, Some("SimpleType"), _) => {
                if let Some(t) = doc.types.last_mut() {
                    t.1.push((name.clone(), elem));
                }
            }
            (Some("SimpleType"), Some("Enumeration"), "Item") => {
                if let Some(t) = doc.types.last_mut() {
                    t.2.push(elem);
                }
            }
            (_, Some("LogCategories"), "Category") => doc.categories.push(elem),
            (_, Some("ModelVariables"), "ScalarVariable") => doc.vars.push(Var {
                elem,
                types: Vec::new(),
            }),
            (
                _,
                Some("ScalarVariable"),
                "Real" | "Integer" | "Boolean" | "String" | "Enumeration",
            ) => {
                if let Some(v) = doc.vars.last_mut() {
                    v.types.push((name.clone(), elem));
                }
            }
            (Some("ModelStructure"), Some("Outputs"), "Unknown") => doc.outputs.push(elem),
            (Some("ModelStructure"), Some("Derivatives"), "Unknown") => doc.derivatives.push(elem),
            (Some("ModelStructure"), Some("InitialUnknowns"), "Unknown") => {
                doc.initial_unknowns.push(elem)
            }
            _ => {}
        }
        if !empty {
            stack.push(name);
        }
    }
    Ok(doc)
}

/// Collects the problems of one element.
struct At<'a> {
    out: &'a mut Vec<Problem>,
}

impl At<'_> {
    fn say(&mut self, line: usize, message: String) {
        self.out.push(Problem { line, message });
    }

    fn required<'e>(&mut self, e: &'e Elem, what: &str, key: &str) -> Option<&'e str> {
        let v = e.attrs.get(key).map(String::as_str);
        if v.is_none() {
            self.say(e.line, format!("{what} has no {key} attribute (required)"));
        }
        v
    }

    fn number(&mut self, e: &Elem, what: &str, key: &str) -> Option<f64> {
        let s = e.attrs.get(key)?;
        match s.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Some(x),
            _ => {
                self.say(
                    e.line,
                    format!("{what}: {key}=\"{s}\" is not a finite number (xs:double)"),
                );
                None
            }
        }
    }

    fn integer<T: std::str::FromStr>(
        &mut self,
        e: &Elem,
        what: &str,
        key: &str,
        kind: &str,
    ) -> Option<T> {
        let s = e.attrs.get(key)?;
        match s.trim().parse::<T>() {
            Ok(x) => Some(x),
            Err(_) => {
                self.say(e.line, format!("{what}: {key}=\"{s}\" is not {kind}"));
                None
            }
        }
    }

    fn boolean(&mut self, e: &Elem, what: &str, key: &str) -> Option<bool> {
        let s = e.attrs.get(key)?;
        match s.trim() {
            "true" | "1" => Some(true),
            "false" | "0" => Some(false),
            _ => {
                self.say(
                    e.line,
                    format!("{what}: {key}=\"{s}\" is not a boolean (true, false, 1, 0)"),
                );
                None
            }
        }
    }

    fn one_of(&mut self, e: &Elem, what: &str, key: &str, allowed: &[&str]) -> Option<String> {
        let s = e.attrs.get(key)?;
        if allowed.contains(&s.as_str()) {
            Some(s.clone())
        } else {
            self.say(
                e.line,
                format!(
                    "{what}: {key}=\"{s}\" is not one of the schema's values ({})",
                    allowed.join(", ")
                ),
            );
            None
        }
    }
}

fn c_identifier(id: &str) -> bool {
    let mut chars = id.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A variable as the checks see it, its attributes read (absent or unreadable: `None`).
struct Seen<'a> {
    line: usize,
    name: String,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    ty: Option<(VarType, &'a Elem)>,
}

fn check(doc: &Doc, out: &mut Vec<Problem>) {
    let mut at = At { out };
    let Some((root_name, root)) = &doc.root else {
        at.say(0, "the document has no element".into());
        return;
    };
    if root_name != "fmiModelDescription" {
        at.say(
            root.line,
            format!("the root element is <{root_name}>, not <fmiModelDescription>"),
        );
        return;
    }
    let what = "<fmiModelDescription>";
    match at.required(root, what, "fmiVersion") {
        Some(crate::FMI2_VERSION) | None => {}
        Some(other) => {
            at.say(
                root.line,
                format!("{what}: fmiVersion=\"{other}\" is not \"2.0\" (FMI 2.0 is read here)"),
            );
            return;
        }
    }
    at.required(root, what, "modelName");
    at.required(root, what, "guid");
    at.one_of(
        root,
        what,
        "variableNamingConvention",
        &["flat", "structured"],
    );
    if let Some(n) = at.integer::<usize>(
        root,
        what,
        "numberOfEventIndicators",
        "a non-negative integer",
    ) && n > crate::MAX_ARRAY
    {
        at.say(
            root.line,
            format!(
                "{what}: numberOfEventIndicators=\"{n}\" is more than this importer's limit of {}",
                crate::MAX_ARRAY
            ),
        );
    }

    // Interfaces.
    if doc.cs.is_none() && doc.me.is_none() {
        at.say(
            root.line,
            "neither <CoSimulation> nor <ModelExchange> is declared".into(),
        );
    }
    for (e, what) in [(&doc.cs, "<CoSimulation>"), (&doc.me, "<ModelExchange>")] {
        let Some(e) = e else { continue };
        if let Some(id) = at.required(e, what, "modelIdentifier")
            && !c_identifier(id)
        {
            at.say(
                e.line,
                format!(
                    "{what}: modelIdentifier=\"{id}\" is not a C identifier (it names the shared \
                     library binaries/<platform>/<modelIdentifier>.so, so it must not be a path)"
                ),
            );
        }
        for key in [
            "needsExecutionTool",
            "canHandleVariableCommunicationStepSize",
            "canInterpolateInputs",
            "canRunAsynchronuously",
            "canBeInstantiatedOnlyOncePerProcess",
            "canNotUseMemoryManagementFunctions",
            "canGetAndSetFMUstate",
            "canSerializeFMUstate",
            "providesDirectionalDerivative",
            "completedIntegratorStepNotNeeded",
        ] {
            at.boolean(e, what, key);
        }
        at.integer::<u32>(e, what, "maxOutputDerivativeOrder", "an unsigned integer");
    }

    // Default experiment.
    if let Some(e) = &doc.experiment {
        let what = "<DefaultExperiment>";
        let start = at.number(e, what, "startTime");
        let stop = at.number(e, what, "stopTime");
        if let (Some(a), Some(b)) = (start, stop)
            && b < a
        {
            at.say(
                e.line,
                format!("{what}: stopTime {b} is before startTime {a}"),
            );
        }
        for key in ["tolerance", "stepSize"] {
            if let Some(x) = at.number(e, what, key)
                && x <= 0.0
            {
                at.say(e.line, format!("{what}: {key}=\"{x}\" is not > 0"));
            }
        }
    }

    // Units and their display units.
    let mut units: BTreeMap<&str, (usize, HashSet<&str>)> = BTreeMap::new();
    for (u, displays) in &doc.units {
        let Some(name) = at.required(u, "<Unit>", "name") else {
            continue;
        };
        if let Some((first, _)) = units.get(name) {
            at.say(
                u.line,
                format!("unit '{name}' is defined twice (first on line {first})"),
            );
        }
        let mut names = HashSet::new();
        for d in displays {
            let what = format!("<DisplayUnit> of unit '{name}'");
            if let Some(dn) = at.required(d, &what, "name") {
                names.insert(dn);
            }
            if at.number(d, &what, "factor") == Some(0.0) {
                at.say(d.line, format!("{what} has factor=\"0\""));
            }
            at.number(d, &what, "offset");
        }
        units.insert(name, (u.line, names));
    }

    // Simple types: name → (kind, element).
    let mut types: HashMap<&str, (&str, &Elem)> = HashMap::new();
    for (t, elems, items) in &doc.types {
        let Some(name) = at.required(t, "<SimpleType>", "name") else {
            continue;
        };
        if types.contains_key(name) {
            at.say(t.line, format!("type '{name}' is defined twice"));
        }
        let kinds: Vec<&(String, Elem)> = elems
            .iter()
            .filter(|(k, _)| {
                matches!(
                    k.as_str(),
                    "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
                )
            })
            .collect();
        if kinds.len() != 1 {
            at.say(
                t.line,
                format!(
                    "type '{name}' has {} type elements (Real, Integer, Boolean, String, \
                     Enumeration); exactly one is required",
                    kinds.len()
                ),
            );
        }
        let Some((kind, e)) = kinds.first().map(|(k, e)| (k.as_str(), e)) else {
            continue;
        };
        let what = format!("<{kind}> of type '{name}'");
        type_attrs(&mut at, kind, e, &what, &units);
        if kind == "Enumeration" {
            let mut seen: HashMap<String, usize> = HashMap::new();
            let mut values: HashMap<i32, usize> = HashMap::new();
            for item in items {
                let iw = format!("<Item> of type '{name}'");
                let n = at.required(item, &iw, "name").map(str::to_owned);
                at.required(item, &iw, "value");
                let v = at.integer::<i32>(item, &iw, "value", "an integer");
                if let Some(n) = n
                    && let Some(first) = seen.insert(n.clone(), item.line)
                {
                    at.say(
                        item.line,
                        format!("{iw}: item name '{n}' repeats line {first}"),
                    );
                }
                if let Some(v) = v
                    && let Some(first) = values.insert(v, item.line)
                {
                    at.say(
                        item.line,
                        format!("{iw}: item value {v} repeats line {first}"),
                    );
                }
            }
            if items.is_empty() {
                at.say(e.line, format!("{what} has no <Item>"));
            }
        }
        types.insert(name, (kind, e));
    }
    for c in &doc.categories {
        at.required(c, "<Category>", "name");
    }

    let seen = variables(&mut at, doc, &types, &units);
    model_structure(&mut at, doc, &seen);
}

/// The attributes of a type element (a variable's or a simple type's): their types, the
/// unit and display unit defined, `min <= max`.
fn type_attrs(
    at: &mut At<'_>,
    kind: &str,
    e: &Elem,
    what: &str,
    units: &BTreeMap<&str, (usize, HashSet<&str>)>,
) -> (Option<f64>, Option<f64>) {
    let (min, max) = match kind {
        "Real" => {
            let nominal = at.number(e, what, "nominal");
            if nominal.is_some_and(|n| n <= 0.0) {
                at.say(e.line, format!("{what}: nominal must be > 0"));
            }
            at.boolean(e, what, "relativeQuantity");
            at.boolean(e, what, "unbounded");
            (at.number(e, what, "min"), at.number(e, what, "max"))
        }
        "Integer" | "Enumeration" => (
            at.integer::<i32>(e, what, "min", "a 32-bit integer")
                .map(f64::from),
            at.integer::<i32>(e, what, "max", "a 32-bit integer")
                .map(f64::from),
        ),
        _ => (None, None),
    };
    if let (Some(lo), Some(hi)) = (min, max)
        && lo > hi
    {
        at.say(e.line, format!("{what}: min {lo} is above max {hi}"));
    }
    if kind == "Real" {
        if let Some(u) = e.attrs.get("unit")
            && !units.contains_key(u.as_str())
        {
            at.say(
                e.line,
                format!("{what}: unit \"{u}\" is not defined in <UnitDefinitions>"),
            );
        }
        if let Some(d) = e.attrs.get("displayUnit")
            && let Some(u) = e.attrs.get("unit")
            && units
                .get(u.as_str())
                .is_some_and(|(_, ds)| !ds.contains(d.as_str()))
        {
            at.say(
                e.line,
                format!("{what}: displayUnit \"{d}\" is not a display unit of unit \"{u}\""),
            );
        }
    }
    (min, max)
}

/// The FMI 2.0 §2.2.7 table of (causality, variability, initial) FMPy holds legal too.
fn legal_initial(c: Causality, v: Variability, i: Option<Initial>) -> bool {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (c, v, i) {
        (C::Independent, V::Continuous, None) => true,
        (C::Independent, _, _) => false,
        (C::Parameter, V::Fixed | V::Tunable, Some(I::Exact)) => true,
        (C::CalculatedParameter, V::Fixed | V::Tunable, Some(I::Calculated | I::Approx)) => true,
        (C::Input, V::Discrete | V::Continuous, Some(I::Exact)) => true,
        (C::Output | C::Local, V::Constant, Some(I::Exact)) => true,
        (C::Output, V::Discrete | V::Continuous, Some(_)) => true,
        (C::Local, V::Fixed | V::Tunable, Some(I::Calculated | I::Approx)) => true,
        (C::Local, V::Discrete | V::Continuous, Some(_)) => true,
        _ => false,
    }
}

fn variables<'a>(
    at: &mut At<'_>,
    doc: &'a Doc,
    types: &HashMap<&str, (&str, &Elem)>,
    units: &BTreeMap<&str, (usize, HashSet<&str>)>,
) -> Vec<Seen<'a>> {
    let mut seen = Vec::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut settable: HashMap<(u8, u32), (String, usize)> = HashMap::new();
    let mut independents = 0;
    for (index, v) in doc.vars.iter().enumerate() {
        let e = &v.elem;
        let name = match at.required(e, &format!("ScalarVariable #{}", index + 1), "name") {
            Some(n) => n.to_owned(),
            None => format!("#{}", index + 1),
        };
        let what = format!("variable '{name}'");
        if let Some(first) = names.insert(name.clone(), e.line) {
            at.say(
                e.line,
                format!("{what}: the name is not unique (also on line {first})"),
            );
        }
        at.required(e, &what, "valueReference");
        let vr = at.integer::<u32>(e, &what, "valueReference", "an unsigned 32-bit integer");
        let causality = match at
            .one_of(
                e,
                &what,
                "causality",
                &[
                    "parameter",
                    "calculatedParameter",
                    "input",
                    "output",
                    "local",
                    "independent",
                ],
            )
            .as_deref()
        {
            Some("parameter") => Causality::Parameter,
            Some("calculatedParameter") => Causality::CalculatedParameter,
            Some("input") => Causality::Input,
            Some("output") => Causality::Output,
            Some("independent") => Causality::Independent,
            _ => Causality::Local,
        };
        let variability = at
            .one_of(
                e,
                &what,
                "variability",
                &["constant", "fixed", "tunable", "discrete", "continuous"],
            )
            .map(|s| match s.as_str() {
                "constant" => Variability::Constant,
                "fixed" => Variability::Fixed,
                "tunable" => Variability::Tunable,
                "discrete" => Variability::Discrete,
                _ => Variability::Continuous,
            });
        let initial = at
            .one_of(e, &what, "initial", &["exact", "approx", "calculated"])
            .map(|s| match s.as_str() {
                "exact" => Initial::Exact,
                "approx" => Initial::Approx,
                _ => Initial::Calculated,
            });
        at.boolean(e, &what, "canHandleMultipleSetPerTimeInstant");
        // An unreadable causality or variability: the rules that depend on them would judge
        // a guess.
        let readable = |key: &str, values: &[&str]| {
            e.attrs
                .get(key)
                .is_none_or(|v| values.contains(&v.as_str()))
        };
        let judged = readable(
            "causality",
            &[
                "parameter",
                "calculatedParameter",
                "input",
                "output",
                "local",
                "independent",
            ],
        ) && readable(
            "variability",
            &["constant", "fixed", "tunable", "discrete", "continuous"],
        ) && readable("initial", &["exact", "approx", "calculated"]);
        if v.types.len() != 1 {
            at.say(
                e.line,
                format!(
                    "{what} has {} type elements (Real, Integer, Boolean, String, Enumeration); \
                     exactly one is required",
                    v.types.len()
                ),
            );
        }
        let ty = v.types.first().map(|(k, te)| {
            let t = match k.as_str() {
                "Real" => VarType::Real,
                "Integer" => VarType::Integer,
                "Boolean" => VarType::Boolean,
                "String" => VarType::String,
                _ => VarType::Enumeration,
            };
            (t, te)
        });
        // Absent: continuous for a Real, else discrete (as the importer and FMPy read it).
        let variability = variability.unwrap_or(match ty {
            Some((VarType::Real, _)) | None => Variability::Continuous,
            _ => Variability::Discrete,
        });
        if causality == Causality::Independent {
            independents += 1;
        }
        if let Some((t, te)) = ty {
            let kind = v.types[0].0.as_str();
            let tw = format!("the <{kind}> of {what}");
            // The declared type: defined, of this kind; its attributes fill the variable's.
            // Problems of the variable at its <ScalarVariable>'s line, as FMPy names them.
            let mut merged = (*te).clone();
            merged.line = e.line;
            match te.attrs.get("declaredType") {
                Some(dt) => match types.get(dt.as_str()) {
                    None => at.say(
                        te.line,
                        format!("{tw}: declaredType \"{dt}\" is not defined in <TypeDefinitions>"),
                    ),
                    Some((dk, _)) if *dk != kind => at.say(
                        te.line,
                        format!("{tw}: declaredType \"{dt}\" is a {dk} type, not a {kind} type"),
                    ),
                    Some((_, de)) => {
                        for (k, val) in &de.attrs {
                            merged.attrs.entry(k.clone()).or_insert_with(|| val.clone());
                        }
                    }
                },
                None if t == VarType::Enumeration => at.say(
                    te.line,
                    format!("{tw} has no declaredType (an Enumeration requires one)"),
                ),
                None => {}
            }
            // The variable's own attributes checked on it; the inherited ones were checked on
            // the type, except a unit combination split between the two.
            let (min, max) = type_attrs(at, kind, &merged, &tw, units);
            let start = te.attrs.get("start");
            let start_value = match (t, start) {
                (_, None) => None,
                (VarType::Real, Some(_)) => at.number(te, &tw, "start"),
                (VarType::Integer | VarType::Enumeration, Some(_)) => at
                    .integer::<i32>(te, &tw, "start", "a 32-bit integer")
                    .map(f64::from),
                (VarType::Boolean, Some(_)) => {
                    at.boolean(te, &tw, "start");
                    None
                }
                (VarType::String, Some(_)) => None,
            };
            if let Some(x) = start_value
                && (min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi))
            {
                at.say(
                    e.line,
                    format!(
                        "{tw}: start {x} is outside its range [{}, {}]",
                        min.map_or("-inf".into(), |m| m.to_string()),
                        max.map_or("inf".into(), |m| m.to_string())
                    ),
                );
            }
            if t == VarType::Real {
                at.boolean(te, &tw, "reinit");
                if let Some(d) = at.integer::<usize>(te, &tw, "derivative", "a variable index") {
                    match d.checked_sub(1).and_then(|i| doc.vars.get(i)) {
                        None => at.say(
                            te.line,
                            format!(
                                "{tw}: derivative=\"{d}\" is not a variable index (1 to {})",
                                doc.vars.len()
                            ),
                        ),
                        Some(state)
                            if state.types.first().map(|(k, _)| k.as_str()) != Some("Real") =>
                        {
                            at.say(
                                te.line,
                                format!(
                                    "{tw}: derivative=\"{d}\" names a variable that is not a Real"
                                ),
                            )
                        }
                        Some(_) => {}
                    }
                }
            }
            if !judged {
                seen.push(Seen {
                    line: e.line,
                    name,
                    causality,
                    variability,
                    initial,
                    ty,
                });
                continue;
            }
            if variability == Variability::Continuous && t != VarType::Real {
                at.say(
                    e.line,
                    format!("{what} is of type {kind} and must have variability != \"continuous\""),
                );
            }
            let effective_initial = if causality == Causality::Independent {
                initial
            } else {
                Some(initial.unwrap_or_else(|| default_initial(causality, variability)))
            };
            if !legal_initial(causality, variability, effective_initial) {
                let initial_text = match initial {
                    Some(Initial::Exact) => " initial=\"exact\"",
                    Some(Initial::Approx) => " initial=\"approx\"",
                    Some(Initial::Calculated) => " initial=\"calculated\"",
                    None => "",
                };
                let why = super::forbidden_combination(&crate::VarInfo {
                    name: name.clone(),
                    vr: 0,
                    ty: t,
                    causality,
                    variability,
                    initial,
                    start: None,
                    unit: None,
                    display_unit: None,
                    display_units: Vec::new(),
                    min: None,
                    max: None,
                    description: None,
                    items: Vec::new(),
                    derivative: None,
                })
                .map(|w| format!(" ({w})"))
                .unwrap_or_default();
                at.say(
                    e.line,
                    format!(
                        "{what}: the combination causality=\"{}\" variability=\"{}\"{initial_text} \
                         is not allowed{why}",
                        crate::causality_text(causality),
                        crate::variability_text(variability)
                    ),
                );
            }
            let needs_start = causality == Causality::Input
                || matches!(effective_initial, Some(Initial::Exact | Initial::Approx));
            if needs_start && start.is_none() && causality != Causality::Independent {
                at.say(
                    e.line,
                    format!("{what} has no start value (its initial needs one)"),
                );
            }
            if start.is_some() && effective_initial == Some(Initial::Calculated) {
                at.say(
                    e.line,
                    format!("{what} has initial=\"calculated\" but provides a start value"),
                );
            }
            if start.is_some() && causality == Causality::Independent {
                at.say(
                    e.line,
                    format!("{what} has causality=\"independent\" but provides a start value"),
                );
            }
            // Aliases: at most one settable variable per (type, value reference).
            if let Some(vr) = vr
                && matches!(causality, Causality::Parameter | Causality::Input)
            {
                let key = (t.value_kind() as u8, vr);
                if let Some((other, line)) = settable.get(&key) {
                    at.say(
                        e.line,
                        format!(
                            "{what} and '{other}' (line {line}) are aliases ({t:?} value reference \
                             {vr}) and both settable: an alias set holds at most one parameter \
                             or input"
                        ),
                    );
                } else {
                    settable.insert(key, (name.clone(), e.line));
                }
            }
        }
        seen.push(Seen {
            line: e.line,
            name,
            causality,
            variability,
            initial,
            ty,
        });
    }
    if independents > 1 {
        at.say(
            0,
            format!("{independents} variables have causality=\"independent\"; at most one may"),
        );
    }
    seen
}

fn model_structure(at: &mut At<'_>, doc: &Doc, vars: &[Seen<'_>]) {
    let n = vars.len();
    // An <Unknown>'s index and dependencies, each checked to name a variable.
    let read = |at: &mut At<'_>, e: &Elem, list: &str| -> Option<usize> {
        let what = format!("<{list}><Unknown>");
        at.required(e, &what, "index");
        let index = at
            .integer::<usize>(e, &what, "index", "a variable index (1, 2, ...)")
            .and_then(|i| {
                if (1..=n).contains(&i) {
                    Some(i - 1)
                } else {
                    at.say(
                        e.line,
                        format!("{what}: index=\"{i}\" is not a variable index (1 to {n})"),
                    );
                    None
                }
            });
        let deps = e.attrs.get("dependencies");
        if let Some(d) = deps {
            for item in d.split_whitespace() {
                match item.parse::<usize>() {
                    Ok(k) if (1..=n).contains(&k) => {}
                    _ => at.say(
                        e.line,
                        format!("{what}: dependency \"{item}\" is not a variable index (1 to {n})"),
                    ),
                }
            }
        }
        if let Some(kinds) = e.attrs.get("dependenciesKind") {
            const KINDS: [&str; 5] = ["dependent", "constant", "fixed", "tunable", "discrete"];
            for k in kinds.split_whitespace() {
                if !KINDS.contains(&k) {
                    at.say(
                        e.line,
                        format!(
                            "{what}: dependenciesKind \"{k}\" is not one of {}",
                            KINDS.join(", ")
                        ),
                    );
                }
            }
            match deps {
                None => at.say(
                    e.line,
                    format!("{what} has dependenciesKind but no dependencies"),
                ),
                Some(d) if d.split_whitespace().count() != kinds.split_whitespace().count() => at
                    .say(
                        e.line,
                        format!("{what}: dependencies and dependenciesKind differ in length"),
                    ),
                Some(_) => {}
            }
        }
        index
    };
    let mut listed = HashSet::new();
    for e in &doc.outputs {
        if let Some(i) = read(at, e, "Outputs") {
            if vars[i].causality != Causality::Output {
                at.say(
                    e.line,
                    format!(
                        "<Outputs><Unknown index=\"{}\"> is '{}', which is not an output",
                        i + 1,
                        vars[i].name
                    ),
                );
            }
            if !listed.insert(i) {
                at.say(e.line, format!("<Outputs> lists '{}' twice", vars[i].name));
            }
        }
    }
    for (i, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output && !listed.contains(&i) {
            at.say(
                v.line,
                format!(
                    "output '{}' is not listed in <ModelStructure><Outputs> (each output needs \
                     exactly one <Unknown>)",
                    v.name
                ),
            );
        }
    }
    let mut states = HashSet::new();
    for (k, e) in doc.derivatives.iter().enumerate() {
        if let Some(i) = read(at, e, "Derivatives") {
            match vars[i].ty {
                Some((_, te)) if te.attrs.contains_key("derivative") => {
                    if let Some(s) = te
                        .attrs
                        .get("derivative")
                        .and_then(|d| d.trim().parse::<usize>().ok())
                    {
                        states.insert(s.saturating_sub(1));
                    }
                    states.insert(i);
                }
                _ => at.say(
                    e.line,
                    format!(
                        "the variable '{}' (line {}) of continuous state derivative {} has no \
                         derivative attribute",
                        vars[i].name,
                        vars[i].line,
                        k + 1
                    ),
                ),
            }
        }
    }
    if doc.derivatives.len() > crate::MAX_ARRAY {
        at.say(
            0,
            "<Derivatives> lists more states than this importer's limit".into(),
        );
    }
    // InitialUnknowns: exactly the outputs (approx, calculated), calculated parameters and
    // the states and derivatives (approx, calculated) — FMI 2.0 §2.2.8.
    let mut given = HashSet::new();
    let mut any = false;
    for e in &doc.initial_unknowns {
        any = true;
        if let Some(i) = read(at, e, "InitialUnknowns") {
            given.insert(i);
        }
    }
    let calculated = |v: &Seen<'_>| {
        let i = v
            .initial
            .unwrap_or_else(|| default_initial(v.causality, v.variability));
        matches!(i, Initial::Approx | Initial::Calculated)
    };
    let expected: HashSet<usize> = vars
        .iter()
        .enumerate()
        .filter(|(i, v)| {
            (v.causality == Causality::Output && calculated(v))
                || v.causality == Causality::CalculatedParameter
                || (states.contains(i) && calculated(v))
        })
        .map(|(i, _)| i)
        .collect();
    if (any || !expected.is_empty()) && given != expected {
        let names = |set: &HashSet<usize>| {
            let mut v: Vec<&str> = set.iter().map(|&i| vars[i].name.as_str()).collect();
            v.sort_unstable();
            v.join(", ")
        };
        let line = doc.initial_unknowns.first().map_or(0, |e| e.line);
        at.say(
            line,
            format!(
                "<ModelStructure><InitialUnknowns> does not list the expected variables: expected \
                 {{{}}}, found {{{}}}",
                names(&expected),
                names(&given)
            ),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(xml: &str) -> Vec<(usize, String)> {
        validate(xml)
            .into_iter()
            .map(|p| (p.line, p.message))
            .collect()
    }

    const GOOD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{1}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="m"/>
  <UnitDefinitions><Unit name="rad"><DisplayUnit name="deg" factor="57.29577951308232"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real unit="rad" displayUnit="deg"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0" min="-1" max="1"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/></Outputs>
    <InitialUnknowns><Unknown index="1"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn a_valid_description_has_no_problem() {
        assert_eq!(problems(GOOD), vec![]);
        assert!(crate::parse(GOOD).is_ok());
    }

    #[test]
    fn every_planted_fault_is_reported_with_its_line() {
        // Five faults on four lines, each a rule of its own.
        let bad = GOOD
            .replace(
                r#"<Real unit="rad" displayUnit="deg"/>"#,
                r#"<Real unit="m" displayUnit="deg"/>"#,
            )
            .replace(r#"<Real start="0" min="-1" max="1"/>"#, r#"<Real start="2" min="-1" max="1"/>"#)
            .replace(
                r#"name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/>"#,
                r#"name="x" valueReference="two" causality="parameter" variability="continuous"><Real/>"#,
            );
        let found = problems(&bad);
        let on = |line: usize, text: &str| {
            assert!(
                found.iter().any(|(l, m)| *l == line && m.contains(text)),
                "line {line}: {text:?} in {found:#?}"
            )
        };
        on(6, "unit \"m\" is not defined");
        on(7, "start 2 is outside its range [-1, 1]");
        on(8, "the name is not unique (also on line 6)");
        on(8, "valueReference=\"two\" is not an unsigned");
        on(8, "causality=\"parameter\" variability=\"continuous\"");
        on(8, "has no start value");
        // The strict reader refuses it too, at its first fault only.
        assert!(crate::parse(&bad).is_err());
    }

    #[test]
    fn syntax_errors_and_structure_faults_are_located() {
        let p = problems(
            "<fmiModelDescription fmiVersion=\"2.0\">\n<ModelVariables>\n</fmiModelDescription>",
        );
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].1.contains("XML syntax error"), "{p:?}");
        let bad = GOOD.replace(
            r#"<Outputs><Unknown index="1"/></Outputs>"#,
            r#"<Outputs><Unknown index="2"/></Outputs>"#,
        );
        let found = problems(&bad);
        assert!(
            found
                .iter()
                .any(|(l, m)| *l == 11 && m.contains("'u', which is not an output")),
            "{found:?}"
        );
        assert!(
            found
                .iter()
                .any(|(l, m)| *l == 6 && m.contains("output 'x' is not listed")),
            "{found:?}"
        );
    }
}
