//! A small element tree of an XML document (local names, attributes, line numbers), enough
//! to read SSP files whose elements nest deeply and whose prefixes vary between tools.

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};
use std::collections::HashMap;

/// One element.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The local name (`System` of `ssd:System`).
    pub name: String,
    pub attrs: HashMap<String, String>,
    pub children: Vec<Node>,
    /// Line of its start tag, for messages.
    pub line: usize,
}

impl Node {
    /// The children called `name`.
    pub fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// The first child called `name`.
    pub fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }

    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.get(key).map(String::as_str)
    }
}

/// Deepest nesting accepted: a document nested deeper is refused, not followed.
const MAX_DEPTH: usize = 64;

/// Parses `text`; errors name the line.
pub fn parse(text: &str) -> Result<Node, String> {
    let line_of = |pos: u64| text[..(pos as usize).min(text.len())].matches('\n').count() + 1;
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<Node> = Vec::new();
    let mut root = None;
    loop {
        let pos = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| format!("line {}: XML syntax error: {e}", line_of(pos)))?;
        match event {
            Event::Start(e) => {
                stack.push(node(&e, line_of(pos))?);
                if stack.len() > MAX_DEPTH {
                    return Err(format!("line {}: elements nest too deeply", line_of(pos)));
                }
            }
            Event::Empty(e) => {
                let done = node(&e, line_of(pos))?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => root = Some(done),
                }
            }
            Event::End(_) => {
                let done = stack.pop().ok_or("unbalanced end tag")?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => root = Some(done),
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(format!("the document ends inside <{}>", open.name));
    }
    root.ok_or_else(|| "the document has no element".to_string())
}

fn node(e: &BytesStart<'_>, line: usize) -> Result<Node, String> {
    let name = e.local_name().into_inner().to_owned();
    let mut attrs = HashMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| format!("line {line}: <{name}>: malformed attribute: {err}"))?;
        let key = a.key.local_name().into_inner().to_owned();
        let value = a
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|err| format!("line {line}: <{name}> attribute {key}: {err}"))?
            .into_owned();
        attrs.insert(key, value);
    }
    Ok(Node {
        name,
        attrs,
        children: Vec::new(),
        line,
    })
}
