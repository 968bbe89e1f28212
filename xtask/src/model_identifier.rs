//! The interfaces a model description declares: an FMU's binary must be named after the
//! `modelIdentifier` of its `<CoSimulation>` / `<ModelExchange>` element, not after the crate.
//! The XML is read with `fmu-build`, the same reader that generates the models' tables.

use anyhow::{Result, anyhow};
use fmu_build::Description as ModelDescription;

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

/// Parses a model description; `origin` names the file in errors.
pub fn parse(xml: &str, origin: &str) -> Result<(Interfaces, ModelDescription)> {
    let md = fmu_build::parse(xml).map_err(|e| anyhow!("{origin}: {e}"))?;
    let interfaces = Interfaces {
        co_simulation: md.info.cs_model_identifier.clone(),
        model_exchange: md.info.me_model_identifier.clone(),
    };
    // The reader has checked that each identifier is a C identifier (it names the binary).
    Ok((interfaces, md))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn md(cs: &str, me: &str) -> String {
        format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">{cs}{me}
               <ModelVariables/></fmiModelDescription>"#
        )
    }

    #[test]
    fn reads_both_interfaces_and_packs_a_shared_identifier_once() {
        let (i, _) = parse(
            &md(
                r#"<CoSimulation modelIdentifier="A"/>"#,
                r#"<ModelExchange modelIdentifier="A"/>"#,
            ),
            "x.xml",
        )
        .unwrap();
        assert_eq!(i.co_simulation.as_deref(), Some("A"));
        assert_eq!(i.identifiers(), ["A"]);
        let (i, _) = parse(&md(r#"<CoSimulation modelIdentifier="B"/>"#, ""), "x.xml").unwrap();
        assert_eq!(i.identifiers(), ["B"]);
        assert_eq!(i.model_exchange, None);
    }

    #[test]
    fn errors_name_the_file_and_the_problem() {
        let e = parse(&md("", ""), "m.xml").unwrap_err().to_string();
        assert!(e.contains("m.xml") && e.contains("neither"), "{e}");
        let e = parse(&md(r#"<CoSimulation modelIdentifier="a-b"/>"#, ""), "m.xml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.xml") && e.contains(r#"modelIdentifier="a-b" is not a C identifier"#),
            "{e}"
        );
    }
}
