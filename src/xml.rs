//! A small, hardened XML element tree with source positions, shared by every loader
//! (scene, figure, X3D).
//!
//! Why a tree and not serde: loaders must report `file:line:column` for every problem
//! (unknown attribute, bad number, out-of-range value), and must refuse hostile input
//! (entity expansion, external entities, deep nesting, huge files) before doing work.
//! quick-xml's event reader gives byte offsets; we turn them into line:column once here.
//!
//! Only this module and the loaders built on it see quick-xml.

use std::fmt;
use std::path::Path;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// A position in a source file: 1-based line and column (column counted in characters).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Loc {
    /// The file, as given by the user (or `<built-in>`).
    pub file: String,
    /// 1-based line.
    pub line: u32,
    /// 1-based column, in characters.
    pub col: u32,
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.col)
    }
}

/// An error in an XML source, with its position. Every loader error that points into a
/// file is one of these; the message says what is wrong and what is valid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{loc}: {}", printable(message, MAX_MESSAGE_CHARS))]
pub struct XmlError {
    /// Where in the file.
    pub loc: Loc,
    /// What is wrong, and what would be valid.
    pub message: String,
}

/// Limits checked while parsing, so a hostile file is refused in bounded time and memory.
#[derive(Debug, Clone, Copy)]
pub struct XmlLimits {
    /// Largest accepted file, bytes.
    pub max_bytes: usize,
    /// Deepest element nesting.
    pub max_depth: usize,
    /// Most elements in one document.
    pub max_elements: usize,
    /// Longest attribute value, bytes.
    pub max_attr_bytes: usize,
    /// Most attributes on one element.
    pub max_attrs: usize,
}

impl XmlLimits {
    /// Limits for scene and figure files: small, hand-written documents.
    pub const SCENE: XmlLimits = XmlLimits {
        max_bytes: 16 << 20,
        max_depth: 256,
        max_elements: 200_000,
        max_attr_bytes: 1 << 20,
        max_attrs: 64,
    };
    /// Limits for X3D humanoids, which may carry mesh geometry in long attributes.
    pub const X3D: XmlLimits = XmlLimits {
        max_bytes: 64 << 20,
        max_depth: 512,
        max_elements: 1_000_000,
        max_attr_bytes: 32 << 20,
        max_attrs: 256,
    };
}

/// Longest element or attribute name, bytes (ours are all short; this keeps messages,
/// which quote names, short too).
pub const MAX_NAME_BYTES: usize = 256;

/// One attribute with the position of its name.
#[derive(Debug, Clone)]
pub struct Attr {
    /// Attribute name as written.
    pub name: String,
    /// Unescaped value.
    pub value: String,
    /// Position of the attribute's name.
    pub loc: Loc,
}

/// One element of the tree.
#[derive(Debug, Clone)]
pub struct Element {
    /// Element name as written (with any namespace prefix).
    pub name: String,
    /// Attributes in document order.
    pub attrs: Vec<Attr>,
    /// Child elements in document order.
    pub children: Vec<Element>,
    /// Concatenated text content (trimmed), rarely used by our formats.
    pub text: String,
    /// Position of the `<` that opens the element.
    pub loc: Loc,
}

/// Maps byte offsets to line:column. Offsets normally arrive in order, so the index
/// walks forward and keeps the column count as it goes: the whole document costs
/// O(length) however many positions are asked for (a long single-line file with many
/// elements must not cost O(length²)).
struct LineIndex<'a> {
    src: &'a [u8],
    file: &'a str,
    offset: usize,
    /// Where counting starts: after a UTF-8 byte-order mark, which is not a column.
    first: usize,
    line: u32,
    /// Characters from the start of the current line up to `offset`.
    col_chars: u32,
}

impl<'a> LineIndex<'a> {
    fn new(src: &'a [u8], file: &'a str) -> Self {
        let first = if src.starts_with(b"\xEF\xBB\xBF") {
            3
        } else {
            0
        };
        LineIndex {
            src,
            file,
            offset: first,
            first,
            line: 1,
            col_chars: 0,
        }
    }

    fn loc(&mut self, offset: usize) -> Loc {
        let offset = offset.min(self.src.len()).max(self.first);
        if offset < self.offset {
            // Rare (error positions may point backwards): recount from the start.
            self.offset = self.first;
            self.line = 1;
            self.col_chars = 0;
        }
        for &b in &self.src[self.offset..offset] {
            if b == b'\n' {
                self.line = self.line.saturating_add(1);
                self.col_chars = 0;
            } else if b & 0xC0 != 0x80 {
                // Count characters, not bytes: skip UTF-8 continuation bytes. (A CR of
                // a CRLF pair is never before a position on the same line.)
                self.col_chars = self.col_chars.saturating_add(1);
            }
        }
        self.offset = offset;
        Loc {
            file: self.file.to_string(),
            line: self.line,
            col: self.col_chars.saturating_add(1),
        }
    }
}

/// The message of a parse stopped by the interrupt flag ([`crate::pipeline::Cancel::current`]).
pub const INTERRUPTED: &str = "interrupted while reading the file";

/// Parses a whole document into its root element.
///
/// Refuses: files over `limits.max_bytes`, invalid UTF-8, DOCTYPEs that declare entities
/// (billion laughs, external entities), references to entities other than the five
/// predefined ones, nesting deeper than `limits.max_depth`, more than
/// `limits.max_elements` elements, attribute values longer than `limits.max_attr_bytes`,
/// mismatched tags, an empty document and more than one root element. Stops with
/// [`INTERRUPTED`] once the thread's current [`crate::pipeline::Cancel`] is set.
pub fn parse_document(src: &[u8], file: &Path, limits: XmlLimits) -> Result<Element, XmlError> {
    let file_name = file.display().to_string();
    let mut lines = LineIndex::new(src, &file_name);
    let err_at = |lines: &mut LineIndex, offset: usize, message: String| XmlError {
        loc: lines.loc(offset),
        message,
    };
    if src.len() > limits.max_bytes {
        return Err(err_at(
            &mut lines,
            0,
            format!(
                "file is {} bytes; the limit is {} bytes",
                src.len(),
                limits.max_bytes
            ),
        ));
    }
    let text = match std::str::from_utf8(src) {
        Ok(t) => t,
        Err(e) => {
            return Err(err_at(
                &mut lines,
                e.valid_up_to(),
                "invalid UTF-8 (the file must be UTF-8 text)".to_string(),
            ))
        }
    };
    // XML 1.0 allows no control characters but tab, line feed and carriage return, in text
    // or between elements.
    if let Some(pos) = text
        .char_indices()
        .find(|&(_, c)| c.is_control() && !matches!(c, '\t' | '\n' | '\r'))
        .map(|(i, _)| i)
    {
        let c = text[pos..].chars().next().unwrap_or('\0');
        return Err(err_at(
            &mut lines,
            pos,
            format!(
                "control character U+{:04X} is not allowed in an XML file (only tab, line feed and carriage return are)",
                u32::from(c)
            ),
        ));
    }
    let mut reader = Reader::from_str(text);
    {
        let cfg = reader.config_mut();
        cfg.trim_text(true);
        cfg.check_end_names = true;
        cfg.expand_empty_elements = false;
    }
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    let mut elements = 0usize;
    // A 64 MB X3D file takes a second or more to parse: poll the interrupt flag.
    let cancel = crate::pipeline::Cancel::current();
    let mut events = 0usize;
    loop {
        let before = reader.buffer_position() as usize;
        events += 1;
        if events % 4096 == 0 && cancel.is_cancelled() {
            return Err(err_at(&mut lines, before, INTERRUPTED.to_string()));
        }
        let event = match reader.read_event() {
            Ok(ev) => ev,
            Err(e) => {
                let pos = reader.error_position() as usize;
                return Err(err_at(&mut lines, pos, format!("XML syntax error: {e}")));
            }
        };
        let after = reader.buffer_position() as usize;
        // The event's own text starts at its '<' (whitespace before it was trimmed away).
        let start = src[before..after]
            .iter()
            .position(|&b| b == b'<')
            .map(|p| before + p)
            .unwrap_or(before);
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let is_empty = matches!(event, Event::Empty(_));
                elements += 1;
                if elements > limits.max_elements {
                    return Err(err_at(
                        &mut lines,
                        start,
                        format!(
                            "more than {} elements; refusing the file",
                            limits.max_elements
                        ),
                    ));
                }
                if root.is_some() && stack.is_empty() {
                    return Err(err_at(
                        &mut lines,
                        start,
                        "a second root element; an XML document has exactly one".to_string(),
                    ));
                }
                if stack.len() >= limits.max_depth {
                    return Err(err_at(
                        &mut lines,
                        start,
                        format!("elements nested deeper than {} levels", limits.max_depth),
                    ));
                }
                let el = build_element(e, src, start, after, &mut lines, limits)?;
                if is_empty {
                    attach(&mut stack, &mut root, el);
                } else {
                    stack.push(el);
                }
            }
            Event::End(_) => {
                if let Some(el) = stack.pop() {
                    attach(&mut stack, &mut root, el);
                }
            }
            Event::Text(t) => {
                let s = t
                    .decode()
                    .map_err(|e| err_at(&mut lines, start, format!("bad text content: {e}")))?;
                if let Some(top) = stack.last_mut() {
                    if !s.trim().is_empty() {
                        top.text.push_str(s.trim());
                    }
                } else if !s.trim().is_empty() {
                    return Err(err_at(
                        &mut lines,
                        start,
                        "text outside the root element".to_string(),
                    ));
                }
            }
            Event::CData(c) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&String::from_utf8_lossy(&c));
                }
            }
            Event::GeneralRef(r) => {
                let name = String::from_utf8_lossy(&r).to_string();
                let resolved = match name.as_str() {
                    "lt" => Some("<".to_string()),
                    "gt" => Some(">".to_string()),
                    "amp" => Some("&".to_string()),
                    "apos" => Some("'".to_string()),
                    "quot" => Some("\"".to_string()),
                    _ => r
                        .resolve_char_ref()
                        .ok()
                        .flatten()
                        .map(|c: char| c.to_string()),
                };
                match resolved {
                    Some(s) => {
                        if let Some(top) = stack.last_mut() {
                            top.text.push_str(&s);
                        }
                    }
                    None => {
                        return Err(err_at(
                            &mut lines,
                            start,
                            format!("entity reference &{name}; is not supported (only the five predefined XML entities and character references are)"),
                        ))
                    }
                }
            }
            Event::DocType(d) => {
                let body = String::from_utf8_lossy(&d);
                if body.contains("<!ENTITY") || body.contains("[") {
                    return Err(err_at(
                        &mut lines,
                        start,
                        "DOCTYPE with an internal subset or entity declarations is refused (no entity expansion, no external entities)".to_string(),
                    ));
                }
            }
            Event::Decl(_) | Event::PI(_) | Event::Comment(_) => {}
            Event::Eof => break,
        }
    }
    if let Some(open) = stack.last() {
        return Err(XmlError {
            loc: open.loc.clone(),
            message: format!("element <{}> is never closed", open.name),
        });
    }
    root.ok_or_else(|| XmlError {
        loc: lines.loc(src.len()),
        message: "empty document: no root element".to_string(),
    })
}

fn attach(stack: &mut [Element], root: &mut Option<Element>, el: Element) {
    match stack.last_mut() {
        Some(parent) => parent.children.push(el),
        None => *root = Some(el),
    }
}

fn build_element(
    e: &BytesStart,
    src: &[u8],
    start: usize,
    end: usize,
    lines: &mut LineIndex,
    limits: XmlLimits,
) -> Result<Element, XmlError> {
    let loc = lines.loc(start);
    if e.name().as_ref().len() > MAX_NAME_BYTES {
        return Err(XmlError {
            loc,
            message: format!("an element name longer than {MAX_NAME_BYTES} bytes"),
        });
    }
    let name = String::from_utf8_lossy(e.name().as_ref()).to_string();
    let tag = &src[start..end.min(src.len())];
    let mut attrs: Vec<Attr> = Vec::new();
    let mut search_from = 1 + name.len();
    // quick-xml's own duplicate check is quadratic in the attribute count; ours runs on
    // at most `max_attrs` attributes.
    for a in e.attributes().with_checks(false) {
        if attrs.len() >= limits.max_attrs {
            return Err(XmlError {
                loc: loc.clone(),
                message: format!(
                    "<{}> has more than {} attributes; refusing the file",
                    truncate(&name, 40),
                    limits.max_attrs
                ),
            });
        }
        let a = a.map_err(|err| attr_syntax_error(err, &name, start, lines))?;
        if a.key.as_ref().len() > MAX_NAME_BYTES {
            return Err(XmlError {
                loc: loc.clone(),
                message: format!(
                    "<{name}> has an attribute name longer than {MAX_NAME_BYTES} bytes"
                ),
            });
        }
        let key = String::from_utf8_lossy(a.key.as_ref()).to_string();
        // Positions only move forward, even if the name cannot be found in the tag.
        let offset = find_attr(tag, key.as_bytes(), search_from).unwrap_or(search_from);
        search_from = offset + key.len();
        let aloc = lines.loc(start + offset);
        if a.value.len() > limits.max_attr_bytes {
            return Err(XmlError {
                loc: aloc,
                message: format!(
                    "attribute `{key}` is {} bytes long; the limit is {} bytes",
                    a.value.len(),
                    limits.max_attr_bytes
                ),
            });
        }
        let value = a
            .unescape_value()
            .map_err(|err| XmlError {
                loc: aloc.clone(),
                message: format!(
                    "attribute `{key}`: {err} (only the five predefined XML entities and character references are supported)"
                ),
            })?
            .to_string();
        if attrs.iter().any(|x: &Attr| x.name == key) {
            return Err(XmlError {
                loc: aloc,
                message: format!("attribute `{}` given twice", truncate(&key, 40)),
            });
        }
        attrs.push(Attr {
            name: key,
            value,
            loc: aloc,
        });
    }
    Ok(Element {
        name,
        attrs,
        children: Vec::new(),
        text: String::new(),
        loc,
    })
}

/// An attribute syntax error, at its own position (quick-xml counts from after the `<`).
fn attr_syntax_error(
    err: quick_xml::events::attributes::AttrError,
    name: &str,
    start: usize,
    lines: &mut LineIndex,
) -> XmlError {
    use quick_xml::events::attributes::AttrError as E;
    let (pos, what) = match err {
        E::ExpectedEq(p) => (p, "an attribute name must be followed by `=`".to_string()),
        E::ExpectedValue(p) => (p, "`=` must be followed by a quoted value".to_string()),
        E::UnquotedValue(p) => (
            p,
            "an attribute value must be in `\"` or `'` quotes".to_string(),
        ),
        E::ExpectedQuote(p, q) => (p, format!("missing closing quote `{}`", q as char)),
        E::Duplicated(p, _) => (p, "an attribute given twice".to_string()),
    };
    XmlError {
        loc: lines.loc(start + 1 + pos),
        message: format!("XML syntax error in <{}>: {what}", truncate(name, 40)),
    }
}

/// Finds `key` followed by optional spaces and `=` in the tag's bytes, at a word boundary.
fn find_attr(tag: &[u8], key: &[u8], from: usize) -> Option<usize> {
    let mut i = from;
    while i + key.len() <= tag.len() {
        if &tag[i..i + key.len()] == key && i > 0 && tag[i - 1].is_ascii_whitespace() {
            let mut j = i + key.len();
            while j < tag.len() && tag[j].is_ascii_whitespace() {
                j += 1;
            }
            if j < tag.len() && tag[j] == b'=' {
                return Some(i);
            }
        }
        i += 1;
    }
    None
}

/// Levenshtein distance, for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The closest candidate to `name`, if it is close enough to be a plausible typo.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    candidates
        .into_iter()
        .map(|c| (edit_distance(&lower, &c.to_ascii_lowercase()), c))
        .filter(|(d, c)| *d <= (c.len() / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// " (did you mean `x`?)" or "".
pub fn suggestion<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    match closest(name, candidates) {
        Some(c) => format!(" (did you mean `{c}`?)"),
        None => String::new(),
    }
}

impl Element {
    /// An error located at this element.
    pub fn error(&self, message: impl Into<String>) -> XmlError {
        XmlError {
            loc: self.loc.clone(),
            message: message.into(),
        }
    }

    /// The attribute called `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }

    /// Fails on the first attribute not in `allowed`, naming it and the closest valid name.
    pub fn check_attrs(&self, allowed: &[&str]) -> Result<(), XmlError> {
        for a in &self.attrs {
            // Namespace declarations and schema hints are not attributes of our formats.
            if a.name.starts_with("xmlns")
                || a.name.starts_with("xsd:")
                || a.name.starts_with("xsi:")
            {
                continue;
            }
            if !allowed.contains(&a.name.as_str()) {
                return Err(XmlError {
                    loc: a.loc.clone(),
                    message: format!(
                        "unknown attribute `{}` on <{}>{}; valid attributes: {}",
                        a.name,
                        self.name,
                        suggestion(&a.name, allowed.iter().copied()),
                        allowed.join(", ")
                    ),
                });
            }
        }
        Ok(())
    }

    /// Fails on the first child element not in `allowed`, naming it and the closest name.
    pub fn check_children(&self, allowed: &[&str]) -> Result<(), XmlError> {
        // Elements of these formats carry everything in attributes: text inside one (e.g.
        // `<walk>1.3</walk>`) would be silently ignored, so it is an error.
        if !self.text.trim().is_empty() {
            return Err(self.error(format!(
                "<{}> has text content \"{}\"; this format takes no text inside elements, only attributes and the elements listed for it",
                self.name,
                printable(self.text.trim(), 40)
            )));
        }
        for c in &self.children {
            if !allowed.contains(&c.name.as_str()) {
                return Err(c.error(format!(
                    "unknown element <{}> inside <{}>{}; valid here: {}",
                    c.name,
                    self.name,
                    suggestion(&c.name, allowed.iter().copied()),
                    if allowed.is_empty() {
                        "nothing".to_string()
                    } else {
                        allowed
                            .iter()
                            .map(|a| format!("<{a}>"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                )));
            }
        }
        Ok(())
    }

    /// The child elements called `name`.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// At most one child called `name`; two is an error.
    pub fn single_child<'a>(&'a self, name: &'a str) -> Result<Option<&'a Element>, XmlError> {
        let mut it = self.children_named(name);
        let first = it.next();
        if let Some(second) = it.next() {
            return Err(second.error(format!(
                "<{name}> given twice inside <{}>; it may appear once",
                self.name
            )));
        }
        Ok(first)
    }

    /// A required attribute's raw value.
    pub fn required(&self, name: &str) -> Result<&Attr, XmlError> {
        self.attr(name)
            .ok_or_else(|| self.error(format!("<{}> needs the attribute `{name}`", self.name)))
    }

    /// An optional finite number in `[min, max]`. `what` describes the unit for messages.
    pub fn f64_in(
        &self,
        name: &str,
        min: f64,
        max: f64,
        unit: &str,
    ) -> Result<Option<f64>, XmlError> {
        let Some(a) = self.attr(name) else {
            return Ok(None);
        };
        let v = parse_f64(a)?;
        if !(min..=max).contains(&v) {
            return Err(XmlError {
                loc: a.loc.clone(),
                message: format!(
                    "`{name}` = {} is out of range; valid: {min} to {max}{}",
                    a.value.trim(),
                    if unit.is_empty() {
                        String::new()
                    } else {
                        format!(" {unit}")
                    }
                ),
            });
        }
        Ok(Some(v))
    }

    /// An optional number that must be strictly positive and at most `max`.
    pub fn positive(&self, name: &str, max: f64, unit: &str) -> Result<Option<f64>, XmlError> {
        let Some(a) = self.attr(name) else {
            return Ok(None);
        };
        let v = parse_f64(a)?;
        if v <= 0.0 || v > max {
            return Err(XmlError {
                loc: a.loc.clone(),
                message: format!(
                    "`{name}` = {} is out of range; valid: greater than 0 and at most {max}{}",
                    a.value.trim(),
                    if unit.is_empty() {
                        String::new()
                    } else {
                        format!(" {unit}")
                    }
                ),
            });
        }
        Ok(Some(v))
    }

    /// An optional boolean (`true`/`false`/`1`/`0`).
    pub fn bool(&self, name: &str) -> Result<Option<bool>, XmlError> {
        let Some(a) = self.attr(name) else {
            return Ok(None);
        };
        match a.value.trim() {
            "true" | "1" | "yes" => Ok(Some(true)),
            "false" | "0" | "no" => Ok(Some(false)),
            other => Err(XmlError {
                loc: a.loc.clone(),
                message: format!("`{name}` = `{other}` is not a boolean; valid: true or false"),
            }),
        }
    }

    /// An optional string from a fixed set of choices.
    pub fn choice<'c>(&self, name: &str, choices: &[&'c str]) -> Result<Option<&'c str>, XmlError> {
        let Some(a) = self.attr(name) else {
            return Ok(None);
        };
        let v = a.value.trim();
        choices
            .iter()
            .find(|c| **c == v)
            .copied()
            .map(Some)
            .ok_or_else(|| XmlError {
                loc: a.loc.clone(),
                message: format!(
                    "`{name}` = `{v}` is not valid{}; valid: {}",
                    suggestion(v, choices.iter().copied()),
                    choices.join(", ")
                ),
            })
    }
}

/// Parses one finite number from an attribute.
pub fn parse_f64(a: &Attr) -> Result<f64, XmlError> {
    let s = a.value.trim();
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(XmlError {
            loc: a.loc.clone(),
            message: format!("`{}` = `{s}` is not a finite number", a.name),
        }),
        Err(_) => Err(XmlError {
            loc: a.loc.clone(),
            message: format!("`{}` = `{s}` is not a number", a.name),
        }),
    }
}

/// Parses a list of finite numbers separated by spaces and/or commas (X3D `MFFloat` style).
pub fn parse_f64_list(a: &Attr) -> Result<Vec<f64>, XmlError> {
    let mut out = Vec::new();
    for tok in a
        .value
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
    {
        match tok.parse::<f64>() {
            Ok(v) if v.is_finite() => out.push(v),
            _ => {
                return Err(XmlError {
                    loc: a.loc.clone(),
                    message: format!(
                        "`{}`: `{}` is not a finite number",
                        a.name,
                        truncate(tok, 40)
                    ),
                })
            }
        }
    }
    Ok(out)
}

/// Parses exactly `N` numbers.
pub fn parse_vec<const N: usize>(a: &Attr) -> Result<[f64; N], XmlError> {
    let v = parse_f64_list(a)?;
    if v.len() != N {
        return Err(XmlError {
            loc: a.loc.clone(),
            message: format!(
                "`{}` needs {N} numbers separated by spaces, got {}",
                a.name,
                v.len()
            ),
        });
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(out)
}

/// Shortens a string for an error message.
pub fn truncate(s: &str, max: usize) -> String {
    printable(s, max)
}

/// Longest message an [`XmlError`] prints, characters: a file's own text quoted in a message
/// (a value, a name) never makes a log line longer than this.
pub const MAX_MESSAGE_CHARS: usize = 600;

/// `s` made safe to print on a terminal or in a CI log: control characters (ESC, BEL, NUL,
/// …; not tab or newline) as `\u{1b}`-style escapes, and at most `max` characters, with
/// `…` where it was cut.
pub fn printable(s: &str, max: usize) -> String {
    let mut out = String::new();
    for (n, c) in s.chars().enumerate() {
        if n == max {
            out.push('…');
            break;
        }
        if c.is_control() && c != '\n' && c != '\t' {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Element, XmlError> {
        parse_document(s.as_bytes(), Path::new("t.xml"), XmlLimits::SCENE)
    }

    #[test]
    fn control_characters_are_refused_where_they_are() {
        for (doc, at) in [
            ("<a>\n  <b/>\0<c/>\n</a>", (2, 7)),
            ("<a x=\"\u{1b}[31m\"/>", (1, 7)),
            ("<a>\u{7}</a>", (1, 4)),
        ] {
            let e = parse(doc).unwrap_err();
            assert_eq!((e.loc.line, e.loc.col), at, "{doc:?}: {e}");
            assert!(e.message.contains("control character"), "{e}");
        }
        // Tab, line feed and carriage return are whitespace.
        assert!(parse("<a>\t\r\n<b/>\r\n</a>").is_ok());
    }

    #[test]
    fn text_inside_an_element_is_an_error_not_ignored() {
        let root = parse("<scene>\n  <walk>1.3</walk>\n</scene>").unwrap();
        let e = root.children[0].check_children(&[]).unwrap_err();
        assert!(
            e.message.contains("text content") && e.message.contains("1.3"),
            "{e}"
        );
        assert_eq!((e.loc.line, e.loc.col), (2, 3));
        let ok = parse("<scene>\n  <walk/>\n</scene>").unwrap();
        assert!(ok.check_children(&["walk"]).is_ok());
    }

    #[test]
    fn messages_print_no_control_characters_and_stay_short() {
        let e = XmlError {
            loc: Loc {
                file: "s.xml".into(),
                line: 1,
                col: 1,
            },
            message: format!("bad value \u{1b}]0;title\u{7}{}", "x".repeat(900_000)),
        };
        let shown = e.to_string();
        assert!(
            !shown.chars().any(|c| c == '\u{1b}' || c == '\u{7}'),
            "{shown:.80}"
        );
        assert!(shown.contains("\\u{1b}"), "{shown:.80}");
        assert!(
            shown.chars().count() < MAX_MESSAGE_CHARS + 40,
            "{}",
            shown.len()
        );
        assert_eq!(printable("abc", 2), "ab…");
    }

    #[test]
    fn positions_are_line_and_column() {
        let doc = "<a>\n  <b x=\"1\"\n     y=\"2\"/>\n</a>";
        let root = parse(doc).unwrap();
        let b = &root.children[0];
        assert_eq!((b.loc.line, b.loc.col), (2, 3));
        assert_eq!((b.attrs[0].loc.line, b.attrs[0].loc.col), (2, 6));
        assert_eq!((b.attrs[1].loc.line, b.attrs[1].loc.col), (3, 6));
    }

    #[test]
    fn refuses_hostile_documents() {
        let laughs = "<?xml version=\"1.0\"?><!DOCTYPE lolz [<!ENTITY lol \"lol\"><!ENTITY lol2 \"&lol;&lol;\">]><lolz>&lol2;</lolz>";
        assert!(parse(laughs).unwrap_err().message.contains("DOCTYPE"));
        assert!(parse("").unwrap_err().message.contains("empty"));
        assert!(parse("<a/><b/>")
            .unwrap_err()
            .message
            .contains("second root"));
        assert!(parse("<a x=\"&foo;\"/>").is_err());
        let deep = "<a>".repeat(300) + &"</a>".repeat(300);
        assert!(parse(&deep).unwrap_err().message.contains("deeper"));
        assert!(parse_document(&[0xff, 0xfe, b'<'], Path::new("t"), XmlLimits::SCENE).is_err());
        assert!(parse("<a><b></a>").is_err());
        assert!(parse("<a>").unwrap_err().message.contains("never closed"));
    }

    #[test]
    fn suggestions_find_typos() {
        assert_eq!(
            closest("velocty", ["velocity", "step-length"]),
            Some("velocity")
        );
        assert_eq!(closest("zzzzzz", ["velocity"]), None);
    }
}

/// Problems reading a source file from disk.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file does not exist or cannot be opened.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A directory was given where a file is expected.
    #[error("{path}: is a directory, expected a file")]
    IsDirectory {
        /// The path as given.
        path: String,
    },
    /// A FIFO, socket or device where a regular file is expected.
    #[error("{path}: is not a regular file (a device, FIFO or socket); expected a file")]
    NotRegular {
        /// The path as given.
        path: String,
    },
    /// The file is larger than the loader accepts.
    #[error("{path}: file is {size} bytes; the limit is {limit} bytes")]
    TooLarge {
        /// The path as given.
        path: String,
        /// Its size, bytes.
        size: u64,
        /// The limit, bytes.
        limit: usize,
    },
}

/// Reads a whole file, refusing directories and files over `limit` bytes before reading.
pub fn read_limited(path: &Path, limit: usize) -> Result<Vec<u8>, FileError> {
    let shown = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|source| FileError::Io {
        path: shown.clone(),
        source,
    })?;
    if meta.is_dir() {
        return Err(FileError::IsDirectory { path: shown });
    }
    if !meta.is_file() {
        // A FIFO, socket or device (`/dev/stdin`, `/dev/zero`) could block forever or
        // never end.
        return Err(FileError::NotRegular { path: shown });
    }
    if meta.len() > limit as u64 {
        return Err(FileError::TooLarge {
            path: shown,
            size: meta.len(),
            limit,
        });
    }
    use std::io::Read;
    let mut buf = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(limit as u64 + 1).read_to_end(&mut buf))
        .map_err(|source| FileError::Io {
            path: shown.clone(),
            source,
        })?;
    if buf.len() > limit {
        return Err(FileError::TooLarge {
            path: shown,
            size: buf.len() as u64,
            limit,
        });
    }
    Ok(buf)
}
