//! A small element tree of an XML document (local names, namespaces, attributes, line
//! numbers), enough to read SSP files whose elements nest deeply and whose prefixes vary
//! between tools.
//!
//! Reading is linear in the document: the line of an element is counted on from the previous
//! one's, namespace prefixes are looked up in a map, and the tree is bounded in depth and in
//! the number of its elements.

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};
use std::collections::HashMap;
use std::sync::Arc;

/// One element.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The local name (`System` of `ssd:System`).
    pub name: String,
    /// The namespace its prefix (or the default namespace) is bound to; None for none.
    pub namespace: Option<Arc<str>>,
    /// The attributes by local name, their values unescaped and normalized.
    pub attrs: HashMap<String, String>,
    /// The child elements, in document order.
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

    /// The attribute of local name `key`, if present.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.get(key).map(String::as_str)
    }
}

/// Deepest nesting accepted: a document nested deeper is refused, not followed.
const MAX_DEPTH: usize = 64;

/// Most elements in one document: far beyond any system description or parameter set, and
/// a bound on the tree's memory (some hundred bytes an element) that the file's size alone,
/// at a few bytes an element, would not give.
pub const MAX_ELEMENTS: usize = 1_000_000;

/// The namespace of the `xml:` prefix, bound in every document.
const XML_NAMESPACE: &str = "http://www.w3.org/XML/1998/namespace";

/// The line of a byte offset, counted on from the last one asked for (offsets only grow as
/// the parser advances), so that numbering a whole document reads it once.
struct Lines<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

impl Lines<'_> {
    fn at(&mut self, pos: u64) -> usize {
        let pos = (pos as usize).min(self.text.len());
        if pos > self.pos {
            let newlines = self.text[self.pos..pos].iter().filter(|&&b| b == b'\n');
            self.line += newlines.count();
            self.pos = pos;
        }
        self.line
    }
}

/// The namespace bindings in scope: per prefix (empty for the default namespace) its
/// bindings, innermost last, and the prefixes each open element declared.
#[derive(Default)]
struct Scopes {
    bound: HashMap<String, Vec<Arc<str>>>,
    declared: Vec<(usize, String)>,
}

impl Scopes {
    /// Takes the `xmlns` attributes of the element opened at `depth`.
    fn open(&mut self, e: &BytesStart<'_>, depth: usize, line: usize) -> Result<(), String> {
        for a in e.attributes().with_checks(false).flatten() {
            let key = a.key.into_inner();
            let prefix = match key {
                "xmlns" => "",
                _ => match key.strip_prefix("xmlns:") {
                    Some(p) => p,
                    None => continue,
                },
            };
            let uri = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|err| format!("line {line}: a namespace declaration: {err}"))?;
            self.bound
                .entry(prefix.to_string())
                .or_default()
                .push(Arc::from(uri.as_ref()));
            self.declared.push((depth, prefix.to_string()));
        }
        Ok(())
    }

    /// Ends the scope of the element at `depth`.
    fn close(&mut self, depth: usize) {
        while let Some((d, _)) = self.declared.last()
            && *d == depth
        {
            let (_, prefix) = self.declared.pop().expect("just seen");
            if let Some(stack) = self.bound.get_mut(&prefix) {
                stack.pop();
            }
        }
    }

    /// The namespace of an element's name: its prefix's, or the default one.
    fn resolve(&self, e: &BytesStart<'_>, line: usize) -> Result<Option<Arc<str>>, String> {
        let prefix = e.name().prefix().map(|p| p.into_inner());
        let uri = self
            .bound
            .get(prefix.unwrap_or(""))
            .and_then(|stack| stack.last());
        match (prefix, uri) {
            // An empty `xmlns=""` undeclares the default namespace.
            (None, Some(uri)) if uri.is_empty() => Ok(None),
            (_, Some(uri)) => Ok(Some(uri.clone())),
            (Some("xml"), None) => Ok(Some(Arc::from(XML_NAMESPACE))),
            (None, None) => Ok(None),
            (Some(p), None) => Err(format!(
                "line {line}: <{}>: the prefix '{p}' is not declared (no xmlns:{p} in scope)",
                e.name().into_inner()
            )),
        }
    }
}

/// Parses `text`; errors name the line.
pub fn parse(text: &str) -> Result<Node, String> {
    parse_at_most(text, MAX_ELEMENTS)
}

fn parse_at_most(text: &str, max_elements: usize) -> Result<Node, String> {
    let mut lines = Lines {
        text: text.as_bytes(),
        pos: 0,
        line: 1,
    };
    let mut reader = Reader::from_str(text);
    let mut scopes = Scopes::default();
    let mut stack: Vec<Node> = Vec::new();
    let mut root = None;
    let mut elements = 0usize;
    loop {
        let pos = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| format!("line {}: XML syntax error: {e}", lines.at(pos)))?;
        let (e, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                scopes.close(stack.len());
                let done = stack.pop().ok_or("unbalanced end tag")?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => root = Some(done),
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let line = lines.at(pos);
        elements += 1;
        if elements > max_elements {
            return Err(format!(
                "line {line}: more than {max_elements} elements, the most this reader takes"
            ));
        }
        let depth = stack.len() + 1;
        scopes.open(e, depth, line)?;
        let node = node(e, scopes.resolve(e, line)?, line)?;
        if !empty {
            stack.push(node);
            if stack.len() > MAX_DEPTH {
                return Err(format!("line {line}: elements nest too deeply"));
            }
            continue;
        }
        scopes.close(depth);
        match stack.last_mut() {
            Some(parent) => parent.children.push(node),
            None => root = Some(node),
        }
    }
    if let Some(open) = stack.last() {
        return Err(format!("the document ends inside <{}>", open.name));
    }
    root.ok_or_else(|| "the document has no element".to_string())
}

fn node(e: &BytesStart<'_>, namespace: Option<Arc<str>>, line: usize) -> Result<Node, String> {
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
        namespace,
        attrs,
        children: Vec::new(),
        line,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespaces_follow_prefixes_defaults_and_scopes() {
        let root = parse(
            "<a:R xmlns:a=\"urn:a\" xmlns=\"urn:d\">\n\
             <Plain/>\n\
             <a:Inner xmlns:a=\"urn:other\"><a:Deep/></a:Inner>\n\
             <a:Again/>\n\
             <None xmlns=\"\"/>\n\
             </a:R>",
        )
        .unwrap();
        let ns = |n: &Node| n.namespace.as_deref().map(str::to_string);
        assert_eq!(ns(&root).as_deref(), Some("urn:a"));
        let [plain, inner, again, none] = &root.children[..] else {
            panic!("{:?}", root.children)
        };
        assert_eq!(ns(plain).as_deref(), Some("urn:d"));
        assert_eq!(ns(inner).as_deref(), Some("urn:other"));
        assert_eq!(ns(&inner.children[0]).as_deref(), Some("urn:other"));
        // The inner declaration ended with its element.
        assert_eq!(ns(again).as_deref(), Some("urn:a"));
        assert_eq!(ns(none), None);
        assert_eq!(
            [plain.line, inner.line, again.line, none.line],
            [2, 3, 4, 5]
        );
        let e = parse("<R>\n<x:Y/></R>").unwrap_err();
        assert_eq!(
            e,
            "line 2: <x:Y>: the prefix 'x' is not declared (no xmlns:x in scope)"
        );
    }

    /// Lines are counted once over the document: before, every element recounted them from
    /// the start, which for this document took minutes.
    #[test]
    fn a_long_document_is_numbered_in_one_pass() {
        let n = 300_000;
        let mut text = String::from("<R>\n");
        for i in 0..n {
            text.push_str(&format!("<E i=\"{i}\"/>\n"));
        }
        // Line 1 holds <R>, element i line i + 2: the last one's end tag is broken.
        text.push_str("<E/></R");
        let e = parse(&text).unwrap_err();
        assert!(
            e.starts_with(&format!("line {}: XML syntax error", n + 2)),
            "{e}"
        );
        text.truncate(text.len() - "<E/></R".len());
        text.push_str("</R>");
        let root = parse(&text).unwrap();
        assert_eq!(root.children.len(), n);
        let last = &root.children[n - 1];
        assert_eq!((last.attr("i"), last.line), (Some("299999"), n + 1));
    }

    #[test]
    fn too_many_elements_are_refused_naming_the_line() {
        let text = format!("<R>{}\n<E/></R>", "<E/>".repeat(9));
        assert_eq!(parse_at_most(&text, 11).unwrap().children.len(), 10);
        assert_eq!(
            parse_at_most(&text, 10).unwrap_err(),
            "line 2: more than 10 elements, the most this reader takes"
        );
    }
}
