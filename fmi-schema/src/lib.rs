//! The one reader of `modelDescription.xml` files, for the importer at run time
//! (`fmi-import`) and for the FMUs' build scripts (`fmu-build`): FMI 2.0 in [`fmi2`], FMI 3.0
//! in [`fmi3`], each quick-xml into a [`ModelInfo`] of `cosim-unit`'s types plus what an
//! exporter and an importer act on; what both versions share (errors, the attribute readers,
//! the spelling of causalities) is here, once.
//!
//! Hand-written readers rather than full schema bindings: unknown elements and attributes
//! (vendor annotations, newer minor versions) are skipped instead of rejected, every error
//! names the offending variable or attribute, and every size read from a file is bounded.

use std::collections::HashMap;

use quick_xml::events::BytesStart;

pub use cosim_unit::{
    Causality, DefaultExperiment, DisplayUnit, EnumItem, Initial, ModelInfo, OutputDependencies,
    VarInfo, VarType, Variability,
};

pub mod fmi2;
pub mod fmi3;

pub use fmi2::{Description, FMI2_VERSION, parse, validate};

/// The `initial` a variable has when its attribute is absent (the standard's table).
pub fn default_initial(causality: Causality, variability: Variability) -> Initial {
    match (causality, variability) {
        (_, Variability::Constant) | (Causality::Parameter, _) => Initial::Exact,
        (Causality::CalculatedParameter | Causality::Output | Causality::Local, _) => {
            Initial::Calculated
        }
        _ => Initial::Exact,
    }
}

/// Why a model description was not read.
#[derive(Debug, Clone, PartialEq)]
pub enum ParseError {
    /// The root element declares another FMI version (`fmiVersion` as found, or `None`):
    /// reported before anything else, since the rest of the file follows another schema.
    Version(Option<String>),
    /// A reason that the caller prefixes with the file name.
    Invalid(String),
}

impl From<String> for ParseError {
    fn from(reason: String) -> ParseError {
        ParseError::Invalid(reason)
    }
}

impl From<&str> for ParseError {
    fn from(reason: &str) -> ParseError {
        ParseError::Invalid(reason.to_string())
    }
}

/// Longest state or event-indicator vector accepted from a model description.
pub const MAX_ARRAY: usize = 1_000_000;

/// `modelIdentifier`: the name of the shared library, so a C identifier (FMI 2.0 §2.2.1), never a
/// path (`../../x` would load a library from outside the FMU).
pub(crate) fn model_identifier(
    attrs: &HashMap<String, String>,
    elem: &str,
) -> Result<String, String> {
    let id = required(attrs, "modelIdentifier", elem)?;
    let mut chars = id.chars();
    let valid = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(format!(
            "{elem} modelIdentifier=\"{id}\" is not a C identifier (it names the shared library \
             binaries/<platform>/<modelIdentifier>.so, so it must not be a path)"
        ));
    }
    Ok(id)
}

/// The XML spelling of a causality.
pub fn causality_text(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// The XML spelling of a variability.
pub fn variability_text(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// A `<DisplayUnit>` of `unit`; its factor must be a finite number other than 0.
pub(crate) fn display_unit(
    attrs: &HashMap<String, String>,
    unit: &str,
) -> Result<DisplayUnit, String> {
    let elem = format!("<DisplayUnit> of unit '{unit}'");
    let name = required(attrs, "name", &elem)?;
    let factor = parse_f64(attrs, "factor", &elem)?.unwrap_or(1.0);
    if factor == 0.0 {
        return Err(format!("{elem} '{name}' has factor=\"0\""));
    }
    let offset = parse_f64(attrs, "offset", &elem)?.unwrap_or(0.0);
    Ok(DisplayUnit {
        name,
        factor,
        offset,
    })
}

pub(crate) fn attributes(
    element: &BytesStart<'_>,
    name: &str,
) -> Result<HashMap<String, String>, String> {
    let mut map = HashMap::new();
    for attr in element.attributes() {
        let attr = attr.map_err(|e| format!("<{name}>: malformed attribute: {e}"))?;
        let key = attr.key.local_name().into_inner().to_owned();
        let value = attr
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|e| format!("<{name}> attribute {key}: {e}"))?
            .into_owned();
        map.insert(key, value);
    }
    Ok(map)
}

pub(crate) fn required(
    attrs: &HashMap<String, String>,
    key: &str,
    elem: &str,
) -> Result<String, String> {
    attrs
        .get(key)
        .cloned()
        .ok_or_else(|| format!("{elem} has no {key} attribute"))
}

pub(crate) fn parse_f64(
    attrs: &HashMap<String, String>,
    key: &str,
    elem: &str,
) -> Result<Option<f64>, String> {
    attrs
        .get(key)
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{elem} attribute {key}=\"{s}\" is not a finite number"))
        })
        .transpose()
}

pub(crate) fn parse_bool(
    attrs: &HashMap<String, String>,
    key: &str,
    elem: &str,
) -> Result<Option<bool>, String> {
    attrs
        .get(key)
        .map(|s| match s.trim() {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            _ => Err(format!("{elem} attribute {key}=\"{s}\" is not a boolean")),
        })
        .transpose()
}
