//! One way to read an input file (a scene, an experiment file, a tune file): its text through
//! [`crate::input`] (a regular file, capped), its TOML, and one error type, [`FileError`],
//! that names the file, the line, the dotted key at fault and what was expected.
//!
//! Each part of a file checks itself and reports a [`ParamError`] (a key relative to the
//! part, and the problem); [`Document::error`] and [`Document::param_error`] turn it into a
//! [`FileError`] with the line of the key in the file.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::input::shorten;
use crate::param::ParamError;

/// The longest key shown in an error, in characters.
const SHOWN_KEY: usize = 80;
/// The longest message shown in an error, in characters (a list of expected keys fits).
const SHOWN_MESSAGE: usize = 1500;

/// An error in an input file: always names the file, and the key (and its line) where one is
/// at fault. A key is shown cut to 80 characters, the message to 1500: the error stays a
/// readable line whatever was typed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{}: {}{}{}",
    file.display(),
    line.map(|l| format!("line {l}: ")).unwrap_or_default(),
    key.as_ref().map(|k| format!("{}: ", shorten(k, SHOWN_KEY))).unwrap_or_default(),
    shorten(message, SHOWN_MESSAGE)
)]
pub struct FileError {
    /// The file.
    pub file: PathBuf,
    /// The line (from 1) of the key or the syntax error, if known.
    pub line: Option<usize>,
    /// The dotted key at fault (`vary.ground.mu`, `plot[1].file`), if known.
    pub key: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl FileError {
    /// An error of the whole file.
    pub fn new(file: &Path, message: impl Into<String>) -> Self {
        FileError {
            file: file.to_path_buf(),
            line: None,
            key: None,
            message: message.into(),
        }
    }

    /// An error at `key`.
    pub fn at(file: &Path, key: impl Into<String>, message: impl Into<String>) -> Self {
        FileError {
            key: Some(key.into()),
            ..FileError::new(file, message)
        }
    }

    /// The same error at `line`.
    pub fn on_line(self, line: Option<usize>) -> Self {
        FileError { line, ..self }
    }
}

/// The message of a TOML syntax error: `line N: TOML syntax: …`.
pub fn syntax_message(text: &str, e: &toml::de::Error) -> String {
    let line = e.span().map(|s| line_at(text, s.start));
    format!(
        "{}TOML syntax: {}",
        line.map(|l| format!("line {l}: ")).unwrap_or_default(),
        e.message()
    )
}

/// The line (from 1) of byte `offset` in `text`.
fn line_at(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    let end = (0..=end)
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0);
    text[..end].matches('\n').count() + 1
}

/// A TOML file as read: its path, its text and its table.
#[derive(Debug, Clone)]
pub struct Document {
    /// The file.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// Its top-level table.
    pub table: toml::Table,
}

impl Document {
    /// Reads the TOML file `path`; `what` names the kind of file in a read error
    /// (`experiment file: cannot read …`).
    pub fn read(path: &Path, what: &str) -> Result<Document, FileError> {
        let text = crate::input::read_document(path)
            .map_err(|e| FileError::new(path, format!("{what}: {e}")))?;
        Self::parse(path, text)
    }

    /// The document of `text`, read from `path`.
    pub fn parse(path: &Path, text: String) -> Result<Document, FileError> {
        let table = text
            .parse::<toml::Table>()
            .map_err(|e| FileError::new(path, syntax_message(&text, &e)))?;
        Ok(Document {
            path: path.to_path_buf(),
            text,
            table,
        })
    }

    /// The folder the file's relative paths start from.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }

    /// The file's stem, for a default name.
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// Deserializes the whole table as `T`; an error names the key at fault and its line.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, FileError> {
        serde_path_to_error::deserialize(toml::Value::Table(self.table.clone())).map_err(|e| {
            let key = e.path().to_string();
            if key == "." {
                FileError::new(&self.path, e.inner().message())
            } else {
                self.error(&key, e.inner().message())
            }
        })
    }

    /// An error at `key`, on the key's line if the file has it.
    pub fn error(&self, key: &str, message: impl Into<String>) -> FileError {
        FileError::at(&self.path, key, message).on_line(self.line_of(key))
    }

    /// A part's error, its key taken as a key of the file.
    pub fn param_error(&self, e: ParamError) -> FileError {
        self.error(&e.key, e.message)
    }

    /// The name of what the file describes (its output folder's): `given`, or the file's
    /// stem; either must be a file name of at most `limit` bytes (not `..`, no `/`, not
    /// hidden), else the error is at `name`.
    pub fn name_or_stem(&self, given: Option<String>, limit: usize) -> Result<String, FileError> {
        match given {
            Some(name) => {
                crate::input::check_file_name(&name, limit).map_err(|m| self.error("name", m))?;
                Ok(name)
            }
            None => {
                let stem = self.stem();
                crate::input::check_file_name(&stem, limit).map_err(|m| {
                    self.error(
                        "name",
                        format!("absent, and the file's stem {m}; give a name"),
                    )
                })?;
                Ok(stem)
            }
        }
    }

    /// The line (from 1) of the dotted `key` (`vary.ground.mu`, `plot[1].file`) in the file:
    /// of the deepest part of it the file has, none if not even its first part.
    pub fn line_of(&self, key: &str) -> Option<usize> {
        line_of_key(&self.text, key)
    }
}

/// The leaves of a TOML table as dotted keys and values, in file order; `is_leaf` says which
/// inner tables are values (a `{ from, to, step }` range, `{ min, max }` bounds) rather than
/// tables of keys.
pub fn leaves(
    table: &toml::Table,
    is_leaf: &dyn Fn(&toml::Value) -> bool,
) -> Vec<(String, toml::Value)> {
    fn walk(
        prefix: &str,
        table: &toml::Table,
        out: &mut Vec<(String, toml::Value)>,
        is_leaf: &dyn Fn(&toml::Value) -> bool,
    ) {
        for (k, v) in table {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(t) if !is_leaf(v) => walk(&key, t, out, is_leaf),
                v => out.push((key, v.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out, is_leaf);
    out
}

/// The leaves of a `[set]` table as `key=value` overrides, in file order.
pub fn set_overrides(table: &toml::Table) -> Vec<String> {
    leaves(table, &|v| !v.is_table())
        .into_iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect()
}

/// One step of a dotted key.
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

/// The steps of `a.b[2].c`.
fn steps(key: &str) -> Vec<Step<'_>> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = part.split_once('[').map_or((part, ""), |(n, r)| (n, r));
        if !name.is_empty() {
            out.push(Step::Key(name));
        }
        while let Some((index, after)) = rest.split_once(']') {
            match index.parse() {
                Ok(i) => out.push(Step::Index(i)),
                Err(_) => return out,
            }
            rest = after.strip_prefix('[').unwrap_or(after);
        }
    }
    out
}

/// See [`Document::line_of`].
pub fn line_of_key(text: &str, key: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let document = DeTable::parse(text).ok()?;
    let mut table: Option<&DeTable> = Some(document.get_ref());
    let mut array = None;
    let mut found = None;
    for step in steps(key) {
        let value = match step {
            Step::Key(name) => {
                let Some((k, v)) =
                    table.and_then(|t| t.iter().find(|(k, _)| k.get_ref().as_ref() == name))
                else {
                    break;
                };
                found = Some(k.span().start);
                v
            }
            Step::Index(i) => {
                let Some(v) = array.and_then(|a: &toml::de::DeArray| a.get(i)) else {
                    break;
                };
                found = Some(v.span().start);
                v
            }
        };
        table = None;
        array = None;
        match value.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => {}
        }
    }
    found.map(|offset| line_at(text, offset))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"e\"\nscenes = [\"a.toml\"]\n[vary]\nground.mu = 0.5\n\n[[plot]]\nx = \"a\"\n[[plot]]\nx = \"b\"\nfile = \"p\"\n";

    #[test]
    fn keys_are_found_on_their_lines() {
        assert_eq!(line_of_key(TEXT, "name"), Some(1));
        assert_eq!(line_of_key(TEXT, "vary.ground.mu"), Some(4));
        assert_eq!(line_of_key(TEXT, "plot[1].file"), Some(10));
        // The deepest part the file has: the second plot, for a key it lacks.
        assert_eq!(line_of_key(TEXT, "plot[1].title"), Some(8));
        assert_eq!(line_of_key(TEXT, "missing"), None);
        assert_eq!(line_of_key("a = [", "a"), None);
    }

    #[test]
    fn errors_name_the_file_the_line_and_the_key() {
        let doc = Document::parse(Path::new("e.toml"), TEXT.to_string()).unwrap();
        let e = doc.error("vary.ground.mu", "is 0.5, expected a list");
        assert_eq!(
            e.to_string(),
            "e.toml: line 4: vary.ground.mu: is 0.5, expected a list"
        );
        let e = Document::parse(Path::new("e.toml"), "a = 1\nb = [".into()).unwrap_err();
        assert!(
            e.to_string().starts_with("e.toml: line 2: TOML syntax:"),
            "{e}"
        );
    }
}
