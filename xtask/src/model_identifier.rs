//! Reads the interface elements of a `modelDescription.xml`: an FMU's binary must be named after
//! the `modelIdentifier` of its `<CoSimulation>` / `<ModelExchange>` element, not after the crate.
//!
//! A small scanner instead of an XML library: only two attributes of two elements are needed,
//! and the identifier is validated as the C identifier the standard requires.

use anyhow::{Result, bail};

/// The FMI 2.0 interfaces a model description declares, with their model identifiers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Interfaces {
    pub co_simulation: Option<String>,
    pub model_exchange: Option<String>,
}

impl Interfaces {
    /// Distinct identifiers, sorted: one shared library is packed under each.
    pub fn identifiers(&self) -> Vec<&str> {
        let mut ids: Vec<&str> = [&self.co_simulation, &self.model_exchange]
            .into_iter()
            .flatten()
            .map(String::as_str)
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}

/// Parses the interfaces out of model description text; `origin` names the file in errors.
pub fn parse(xml: &str, origin: &str) -> Result<Interfaces> {
    let xml = strip_comments(xml);
    let interfaces = Interfaces {
        co_simulation: identifier_of(&xml, "CoSimulation", origin)?,
        model_exchange: identifier_of(&xml, "ModelExchange", origin)?,
    };
    if interfaces.identifiers().is_empty() {
        bail!("{origin}: declares neither <CoSimulation> nor <ModelExchange>");
    }
    Ok(interfaces)
}

/// Removes `<!-- ... -->` so that a commented-out element is not mistaken for a real one.
fn strip_comments(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(start) = rest.find("<!--") {
        out.push_str(&rest[..start]);
        rest = match rest[start..].find("-->") {
            Some(end) => &rest[start + end + 3..],
            None => "",
        };
    }
    out.push_str(rest);
    out
}

fn identifier_of(xml: &str, element: &str, origin: &str) -> Result<Option<String>> {
    let Some(attributes) = start_tag_attributes(xml, element) else {
        return Ok(None);
    };
    let Some(id) = attribute(attributes, "modelIdentifier") else {
        bail!("{origin}: <{element}> has no modelIdentifier attribute");
    };
    let mut chars = id.chars();
    let valid_start = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    if !valid_start || !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        bail!("{origin}: <{element}> modelIdentifier {id:?} is not a C identifier");
    }
    Ok(Some(id.to_owned()))
}

/// The attribute text of the first `<element ...>` start tag (quote-aware, so `>` inside a
/// value does not end the tag).
fn start_tag_attributes<'a>(xml: &'a str, element: &str) -> Option<&'a str> {
    let open = format!("<{element}");
    let mut from = 0;
    while let Some(pos) = xml[from..].find(&open) {
        let after = from + pos + open.len();
        let next = xml[after..].chars().next();
        if next.is_some_and(|c| c.is_whitespace() || c == '>' || c == '/') {
            let mut quote = None;
            for (i, c) in xml[after..].char_indices() {
                match (quote, c) {
                    (None, '"' | '\'') => quote = Some(c),
                    (Some(q), c) if c == q => quote = None,
                    (None, '>') => return Some(&xml[after..after + i]),
                    _ => {}
                }
            }
            return None;
        }
        from = after;
    }
    None
}

fn attribute<'a>(attributes: &'a str, name: &str) -> Option<&'a str> {
    let mut rest = attributes;
    loop {
        let eq = rest.find('=')?;
        let key = rest[..eq].trim();
        let value_part = rest[eq + 1..].trim_start();
        let quote = value_part.chars().next()?;
        if quote != '"' && quote != '\'' {
            return None;
        }
        let end = value_part[1..].find(quote)?;
        if key == name {
            return Some(&value_part[1..1 + end]);
        }
        rest = &value_part[end + 2..];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOTH: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Plant" guid="{1}">
  <!-- <CoSimulation modelIdentifier="Commented"/> -->
  <ModelExchange modelIdentifier="PlantME" providesDirectionalDerivative='true'/>
  <CoSimulation
      canHandleVariableCommunicationStepSize="true"
      modelIdentifier="Plant_CS" canGetAndSetFMUstate="true">
    <SourceFiles/>
  </CoSimulation>
  <ModelVariables/>
</fmiModelDescription>"#;

    #[test]
    fn reads_both_interfaces_ignoring_comments() {
        let parsed = parse(BOTH, "both.xml").unwrap();
        assert_eq!(parsed.co_simulation.as_deref(), Some("Plant_CS"));
        assert_eq!(parsed.model_exchange.as_deref(), Some("PlantME"));
        assert_eq!(parsed.identifiers(), vec!["PlantME", "Plant_CS"]);
    }

    #[test]
    fn same_identifier_is_packed_once() {
        let xml =
            r#"<a><CoSimulation modelIdentifier="M"/><ModelExchange modelIdentifier="M"/></a>"#;
        assert_eq!(parse(xml, "x").unwrap().identifiers(), vec!["M"]);
    }

    #[test]
    fn element_name_prefix_is_not_a_match() {
        // `<CoSimulationX` is another element; only the real one counts.
        let xml =
            r#"<a><CoSimulationX modelIdentifier="No"/><CoSimulation modelIdentifier="Yes"/></a>"#;
        assert_eq!(
            parse(xml, "x").unwrap().co_simulation.as_deref(),
            Some("Yes")
        );
    }

    #[test]
    fn errors_name_the_file_and_the_problem() {
        let none = parse("<fmiModelDescription/>", "empty.xml").unwrap_err();
        assert!(none.to_string().contains("empty.xml"), "{none}");
        assert!(none.to_string().contains("neither"), "{none}");

        let missing = parse(
            "<a><CoSimulation needsExecutionTool=\"false\"/></a>",
            "m.xml",
        );
        let msg = missing.unwrap_err().to_string();
        assert!(
            msg.contains("m.xml") && msg.contains("modelIdentifier"),
            "{msg}"
        );

        let bad = parse("<a><ModelExchange modelIdentifier=\"1 bad\"/></a>", "b.xml");
        let msg = bad.unwrap_err().to_string();
        assert!(
            msg.contains("\"1 bad\"") && msg.contains("C identifier"),
            "{msg}"
        );
    }
}
