//! A small element tree over quick-xml's pull parser, for the XML files a
//! robot loader reads besides the URDF itself: Collada meshes (here), SRDFs
//! and ROS `package.xml` files (in `graspmap-kinematics`).
//!
//! quick-xml is already in the dependency tree (urdf-rs reads URDFs with
//! it), so this costs no new crate; the tree keeps local names (namespace
//! prefixes dropped), attributes, the text directly inside each element and
//! the line each element starts on, for error messages.

use quick_xml::events::{BytesStart, Event};

/// One element: local name, attributes, children and its own text.
#[derive(Debug, Default)]
pub struct Element {
    /// The local name (namespace prefix dropped).
    pub name: String,
    /// The attributes in document order, local names.
    pub attrs: Vec<(String, String)>,
    /// The child elements in document order.
    pub children: Vec<Element>,
    /// The text directly inside the element.
    pub text: String,
    /// 1-based line of the start tag.
    pub line: usize,
}

impl Element {
    /// The value of attribute `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// The first child named `name`.
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    /// Every child named `name`.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// Every element below this one (depth first, this one excluded).
    pub fn descendants(&self) -> Vec<&Element> {
        let mut out = Vec::new();
        let mut stack: Vec<&Element> = self.children.iter().rev().collect();
        while let Some(e) = stack.pop() {
            out.push(e);
            stack.extend(e.children.iter().rev());
        }
        out
    }
}

/// A document that is not well-formed XML: the line and the parser's message.
#[derive(Debug)]
pub struct XmlError {
    /// 1-based line of the fault.
    pub line: usize,
    /// The parser's message.
    pub message: String,
}

fn line_of(text: &str, byte: usize) -> usize {
    let end = byte.min(text.len());
    1 + text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

fn local(name: &[u8]) -> String {
    let n = match name.iter().rposition(|&b| b == b':') {
        Some(i) => &name[i + 1..],
        None => name,
    };
    String::from_utf8_lossy(n).into_owned()
}

fn element(e: &BytesStart<'_>, line: usize) -> Result<Element, XmlError> {
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| XmlError {
            line,
            message: err.to_string(),
        })?;
        let v = a.unescape_value().map_err(|err| XmlError {
            line,
            message: err.to_string(),
        })?;
        attrs.push((local(a.key.as_ref()), v.into_owned()));
    }
    Ok(Element {
        name: local(e.name().as_ref()),
        attrs,
        children: Vec::new(),
        text: String::new(),
        line,
    })
}

/// Parses `text` into its root element.
pub fn parse(text: &str) -> Result<Element, XmlError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let pos = reader.buffer_position() as usize;
        let ev = reader.read_event().map_err(|e| XmlError {
            line: line_of(text, reader.error_position() as usize),
            message: e.to_string(),
        })?;
        let err = |message: String| XmlError {
            line: line_of(text, pos),
            message,
        };
        match ev {
            Event::Start(e) => stack.push(element(&e, line_of(text, pos))?),
            Event::Empty(e) => {
                let el = element(&e, line_of(text, pos))?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None if root.is_none() => root = Some(el),
                    None => return Err(err("more than one root element".into())),
                }
            }
            Event::End(_) => {
                let el = stack
                    .pop()
                    .ok_or_else(|| err("closing tag without an opening one".into()))?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None if root.is_none() => root = Some(el),
                    None => return Err(err("more than one root element".into())),
                }
            }
            Event::Text(t) => {
                if let Some(top) = stack.last_mut() {
                    let s = t.xml10_content().map_err(|e| err(e.to_string()))?;
                    top.text.push_str(&s);
                }
            }
            Event::CData(t) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&String::from_utf8_lossy(&t));
                }
            }
            Event::GeneralRef(r) => {
                if let Some(top) = stack.last_mut() {
                    let resolved = match r.resolve_char_ref().map_err(|e| err(e.to_string()))? {
                        Some(c) => c,
                        None => match &*r {
                            b"lt" => '<',
                            b"gt" => '>',
                            b"amp" => '&',
                            b"quot" => '"',
                            b"apos" => '\'',
                            other => {
                                return Err(err(format!(
                                    "unknown entity `&{};`",
                                    String::from_utf8_lossy(other)
                                )));
                            }
                        },
                    };
                    top.text.push(resolved);
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(XmlError {
            line: open.line,
            message: format!("element `{}` is never closed", open.name),
        });
    }
    root.ok_or_else(|| XmlError {
        line: 1,
        message: "no root element".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tree_keeps_names_attributes_text_and_lines() {
        let doc = "<?xml version=\"1.0\"?>\n<a:root x=\"1 &amp; 2\">\n <b>one &lt;two&gt;</b>\n <c/>\n</a:root>";
        let r = parse(doc).unwrap();
        assert_eq!(r.name, "root");
        assert_eq!(r.attr("x"), Some("1 & 2"));
        assert_eq!(r.line, 2);
        let b = r.child("b").unwrap();
        assert_eq!(b.text, "one <two>");
        assert_eq!(b.line, 3);
        assert_eq!(r.child("c").unwrap().line, 4);
        assert_eq!(r.descendants().len(), 2);
    }

    #[test]
    fn broken_documents_are_errors_with_a_line() {
        assert!(parse("<a><b></a>").is_err());
        let e = parse("<a>\n<b>\n").unwrap_err();
        assert!(e.line >= 1 && !e.message.is_empty());
        assert!(parse("").is_err());
    }
}
