//! Turning a key path or a TOML parse error into a file, line and key.

use crate::keys::{self, Seg};
use crate::Error;
use std::path::Path;

/// Where the keys of one scenario file sit.
pub struct Locator<'a> {
    path: &'a Path,
    text: &'a str,
    doc: Option<Value<'a>>,
}

impl<'a> Locator<'a> {
    /// The locator of `text`, read from `path`.
    pub fn new(path: &'a Path, text: &'a str) -> Self {
        let doc = toml::de::DeTable::parse(text).ok().map(|t| {
            let span = t.span();
            toml::Spanned::new(span, toml::de::DeValue::Table(t.into_inner()))
        });
        Self { path, text, doc }
    }

    /// The line of the deepest existing element along the dotted `key` (1 if none).
    pub fn line(&self, key: &str) -> usize {
        self.line_at(&keys::parse(key).unwrap_or_default())
    }

    /// The line of the deepest existing element along `path` (1 if none).
    pub fn line_at(&self, path: &[Seg]) -> usize {
        if self.doc.is_none() {
            return 0;
        }
        self.along(path)
            .last()
            .map_or(1, |v| keys::line_of(self.text, v.span().start))
    }

    /// The elements along `path` that exist, from the first step on.
    fn along(&self, path: &[Seg]) -> Vec<&Value<'a>> {
        let mut out = Vec::new();
        let Some(mut cur) = self.doc.as_ref() else {
            return out;
        };
        for seg in path {
            let next = match seg {
                Seg::Key(k) => cur.get_ref().get(k.as_str()),
                Seg::Idx(i) => cur.get_ref().get(*i),
            };
            let Some(v) = next else { break };
            out.push(v);
            cur = v;
        }
        out
    }

    /// An error at `key`.
    pub fn error(&self, key: &str, message: impl Into<String>) -> Error {
        Error::invalid(self.path, self.line(key), key, message)
    }

    /// The dotted key of the innermost value whose text holds `offset` (None without a parsed
    /// document or such a value). Arrays are entered only where they hold arrays or tables, so
    /// that a point [x, y] is named as a whole (`obstacles[0].motion.waypoints[2]`).
    fn key_of(&self, offset: usize) -> Option<Vec<Seg>> {
        let doc = self.doc.as_ref()?;
        let mut path = path_to(doc, offset)?;
        path.reverse();
        Some(path)
    }
}

type Value<'a> = toml::Spanned<toml::de::DeValue<'a>>;

/// The path (innermost step first) from `v` to the innermost value holding `offset`. Tables
/// are searched whatever their own spans (a `[[name]]` table's span is its header's).
fn path_to(v: &Value<'_>, offset: usize) -> Option<Vec<Seg>> {
    use toml::de::DeValue;
    let holds = |c: &Value<'_>| c.span().contains(&offset);
    match v.get_ref() {
        DeValue::Table(t) => t.iter().find_map(|(k, c)| {
            let mut p = path_to(c, offset)
                .or_else(|| (holds(c) || k.span().contains(&offset)).then(Vec::new))?;
            p.push(Seg::Key(k.get_ref().to_string()));
            Some(p)
        }),
        DeValue::Array(a) => a.iter().enumerate().find_map(|(i, c)| {
            if !matches!(c.get_ref(), DeValue::Table(_) | DeValue::Array(_)) {
                return None;
            }
            let mut p = path_to(c, offset).or_else(|| holds(c).then(Vec::new))?;
            p.push(Seg::Idx(i));
            Some(p)
        }),
        _ => None,
    }
}

/// `path` as a dotted key: `obstacles[0].motion.rate`.
fn dotted(path: &[Seg]) -> String {
    let mut key = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) if key.is_empty() => key.push_str(k),
            Seg::Key(k) => {
                key.push('.');
                key.push_str(k);
            }
            Seg::Idx(i) => key.push_str(&format!("[{i}]")),
        }
    }
    key
}

/// The dotted key on the line of a TOML error: the table header in force plus the key before
/// '=' on that line, when there is one.
fn key_at(text: &str, offset: usize) -> String {
    let before = &text[..offset.min(text.len())];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[line_start..]
        .find('\n')
        .map_or(text.len(), |i| line_start + i);
    let line = text[line_start..line_end].trim();
    let headers: Vec<&str> = text[..line_start]
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| l.starts_with('['))
        .collect();
    if line.starts_with('[') {
        return table_path(&headers, line.split('#').next().unwrap_or("").trim());
    }
    let table = match headers.split_last() {
        Some((h, before)) => table_path(before, h),
        None => String::new(),
    };
    match line.split_once('=') {
        Some((k, _)) => {
            let k = k.trim().trim_matches('"');
            if table.is_empty() {
                k.to_string()
            } else {
                format!("{table}.{k}")
            }
        }
        None => table,
    }
}

/// The dotted path of the table header `h` after the headers `before`: the i-th `[[name]]` is
/// `name[i]`, and a `[name.sub]` inside it is `name[i].sub`.
fn table_path(before: &[&str], h: &str) -> String {
    let name = |l: &str| l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
    let count = |array: &str| before.iter().filter(|l| **l == array).count();
    if h.starts_with("[[") {
        return format!("{}[{}]", name(h), count(h));
    }
    let path = name(h);
    let segs: Vec<&str> = path.split('.').collect();
    // The longest leading part that names an array of tables: the key lies in its last one.
    for n in (1..segs.len()).rev() {
        let array = segs[..n].join(".");
        let i = count(&format!("[[{array}]]"));
        if i > 0 {
            return format!("{array}[{}].{}", i - 1, segs[n..].join("."));
        }
    }
    path
}

/// A TOML syntax or type error of `text`, with its line and key. A type error (the text
/// parses) names the key of the value it is about, inline tables included
/// (`obstacles[0].motion.rate`), and an unknown field of a table the field itself; a syntax
/// error, the key on its line.
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    let message = e.message().trim().to_string();
    let Some(span) = e.span() else {
        return Error::invalid(path, 0, "", message);
    };
    let loc = Locator::new(path, text);
    let key = match loc.key_of(span.start) {
        Some(mut p) => {
            // An internally tagged table (`motion`) reports its unknown fields at itself.
            if let Some(field) = unknown_field(&message) {
                p.push(Seg::Key(field.to_string()));
                if loc.along(&p).len() < p.len() {
                    p.pop();
                }
            }
            dotted(&p)
        }
        None => key_at(text, span.start),
    };
    Error::invalid(path, keys::line_of(text, span.start), key, message)
}

/// The field of serde's "unknown field `name`, ..." message.
fn unknown_field(message: &str) -> Option<&str> {
    message
        .strip_prefix("unknown field `")?
        .split_once('`')
        .map(|(f, _)| f)
}
