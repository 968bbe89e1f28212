//! The "Logging" section of an FMU's documentation page: its `<LogCategories>` as a table, each
//! category's setting after instantiation taken from the export layer's own policy
//! ([`fmu_export::categories`]), so the page says what the binary does.

use std::fmt::Write as _;

use fmu_export::categories::{self, DebugCategories};
use quick_xml::Reader;
use quick_xml::events::Event;

/// The placeholder an FMU's `index.html` holds where the section goes.
pub const PLACEHOLDER: &str = "<!-- LOGGING -->";

/// `(name, description)` of each `<Category>` of the description, in order.
fn categories(xml: &str) -> Result<Vec<(String, String)>, String> {
    let mut reader = Reader::from_str(xml);
    let mut out = Vec::new();
    loop {
        match reader.read_event() {
            Ok(Event::Start(e) | Event::Empty(e)) if e.local_name().as_ref() == "Category" => {
                let mut name = None;
                let mut description = String::new();
                for a in e.attributes() {
                    let a = a.map_err(|err| format!("<Category>: malformed attribute: {err}"))?;
                    let value = a
                        .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .map_err(|err| format!("<Category>: {err}"))?
                        .into_owned();
                    match a.key.local_name().as_ref() {
                        "name" => name = Some(value),
                        "description" => description = value,
                        _ => {}
                    }
                }
                out.push((name.ok_or("<Category> without a name")?, description));
            }
            Ok(Event::Eof) => return Ok(out),
            Ok(_) => {}
            Err(err) => return Err(format!("model description: {err}")),
        }
    }
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The section's HTML for the model description `xml`.
pub fn logging_html(xml: &str) -> Result<String, String> {
    let cats = categories(xml)?;
    if cats.is_empty() {
        return Err("the model description declares no <LogCategories>".into());
    }
    let at_start = DebugCategories::at_instantiation(true);
    let mut s = String::from(
        "<p>Messages go to the importer's logger under these categories \
         (<code>&lt;LogCategories&gt;</code> of modelDescription.xml):</p>\n<table>\n\
         <tr><th>category</th><th>what it carries</th><th>after instantiation with \
         <code>loggingOn = fmi2True</code></th></tr>\n",
    );
    for (name, description) in &cats {
        let setting = match name.as_str() {
            categories::LOG_STATUS_ERROR | categories::LOG_STATUS_FATAL => "always passed on",
            categories::LOG_STATUS_WARNING => "always passed on (FMI 3.0 archive: on)",
            _ if at_start.enabled(name) => "on",
            categories::LOG_CALLS => {
                "<strong>off</strong>: on only when an importer names it in \
                 <code>fmi2SetDebugLogging</code>"
            }
            _ => "off",
        };
        writeln!(
            s,
            "<tr><td><code>{}</code></td><td>{}</td><td>{setting}</td></tr>",
            escape_html(name),
            escape_html(description),
        )
        .unwrap();
    }
    s.push_str(
        "</table>\n<ul>\n\
         <li><code>fmi2Instantiate(…, loggingOn = fmi2True)</code> turns on every category but \
         <code>logCalls</code>. That category writes one message per FMI call, which costs an \
         importer more than the call: an importer that instantiates every FMU with logging on \
         (libcosim does) would pay it on every step.</li>\n\
         <li><code>fmi2SetDebugLogging(c, on, n, categories)</code> sets each named category to \
         <code>on</code> and leaves the others as they are, so \
         <code>fmi2SetDebugLogging(c, fmi2True, 1, {\"logCalls\"})</code> turns the call trace \
         on. With <code>nCategories = 0</code> it sets every category, <code>logCalls</code> \
         included: FMI 2.0 §2.1.5 says <code>loggingOn</code> then applies to all categories. A \
         name not in the table is refused with fmi2Error.</li>\n\
         <li>Errors and fatal errors reach the logger whatever the settings, with the function \
         and the reason (and the variable, where there is one); so do warnings in FMI 2.0. FMI 3.0 \
         lets warnings and discards follow the settings, and its archive does so \
         (<code>logStatusWarning</code> is on after <code>loggingOn = fmi3True</code>).</li>\n\
         <li>A category that is off costs one test of a bit per message: its messages are not \
         even formatted.</li>\n\
         </ul>\n",
    );
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<fmiModelDescription fmiVersion="2.0">
  <LogCategories>
    <Category name="logEvents" description="Mode changes &amp; stops"/>
    <Category name="logCalls" description="Every FMI call"/>
    <Category name="logStatusError"/>
  </LogCategories>
</fmiModelDescription>"#;

    #[test]
    fn every_category_is_listed_with_its_setting_after_logging_on() {
        let html = logging_html(XML).unwrap();
        let row = |name: &str| {
            html.lines()
                .find(|l| l.starts_with(&format!("<tr><td><code>{name}</code>")))
                .unwrap_or_else(|| panic!("no row for {name}: {html}"))
                .to_string()
        };
        assert!(row("logEvents").contains("Mode changes &amp; stops</td><td>on</td>"));
        assert!(row("logCalls").contains("<strong>off</strong>"));
        assert!(row("logStatusError").contains("always passed on"));
        assert!(html.contains("§2.1.5"));
    }

    #[test]
    fn a_description_without_categories_is_an_error() {
        assert!(logging_html("<fmiModelDescription/>").is_err());
    }
}
