//! Turning a key path or a TOML parse error into a file, line and key.

use crate::keys::{self, Seg};
use crate::Error;
use std::path::Path;

/// Where the keys of one scenario file sit.
pub struct Locator<'a> {
    path: &'a Path,
    text: &'a str,
    doc: Option<toml::Spanned<toml::de::DeValue<'a>>>,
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
        let Some(doc) = &self.doc else { return 0 };
        let mut cur = doc;
        let mut span = None;
        for seg in path {
            let next = match seg {
                Seg::Key(k) => cur.get_ref().get(k.as_str()),
                Seg::Idx(i) => cur.get_ref().get(*i),
            };
            match next {
                Some(v) => {
                    span = Some(v.span());
                    cur = v;
                }
                None => break,
            }
        }
        span.map_or(1, |s| keys::line_of(self.text, s.start))
    }

    /// An error at `key`.
    pub fn error(&self, key: &str, message: impl Into<String>) -> Error {
        Error::invalid(self.path, self.line(key), key, message)
    }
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

/// A TOML syntax or type error of `text`, with its line and key.
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    let (line, key) = match e.span() {
        Some(span) => (keys::line_of(text, span.start), key_at(text, span.start)),
        None => (0, String::new()),
    };
    Error::invalid(path, line, key, e.message().trim().to_string())
}
