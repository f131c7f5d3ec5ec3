//! Overrides of scene values (`--set key=value`, a sweep's assignments, a tune's candidate):
//! parsed into a dotted key and a TOML value, and applied to a scene's table before it is
//! deserialized, so that an override is checked exactly like a value written in the file.

use crate::input::shorten;

/// The longest key shown in an override's error, in characters.
const SHOWN_KEY: usize = 80;
/// The longest value echoed in an error, in characters.
const SHOWN_VALUE: usize = 80;

/// A `--set` override that cannot be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    /// Not of the form `key=value`.
    #[error("expected key=value, got `{0}`")]
    NotKeyValue(String),
    /// A control character (a newline, say) in the override.
    #[error(
        "got `{0}`, expected key=value without control characters (write \\n inside a TOML string)"
    )]
    ControlCharacter(String),
    /// A key below a value that is not a table.
    #[error("`{table}` is not a table, cannot set `{key}`")]
    NotATable {
        /// The part of the key that holds a value.
        table: String,
        /// The whole key.
        key: String,
    },
}

/// One `--set` override, parsed: a dotted key and a TOML value.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted key, e.g. `ground.mu`.
    pub key: String,
    /// The value it gets.
    pub value: toml::Value,
}

/// Overrides of scene values (`--set`, a sweep's assignments, a tune's candidate), in order:
/// a later one wins.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides(pub(crate) Vec<Override>);

impl Overrides {
    /// Parses `key=value` assignments; the error names the key (cut) and what is wrong.
    pub fn parse(assignments: &[String]) -> Result<Overrides, (String, OverrideError)> {
        assignments
            .iter()
            .map(|a| {
                parse_override(a).map_err(|e| {
                    (
                        shorten(a.split('=').next().unwrap_or("").trim(), SHOWN_KEY),
                        e,
                    )
                })
            })
            .collect::<Result<_, _>>()
            .map(Overrides)
    }

    /// Adds `key = value` (after the others, so it wins).
    pub fn push(&mut self, key: impl Into<String>, value: toml::Value) {
        self.0.push(Override {
            key: key.into(),
            value,
        });
    }

    /// Whether an override sets `key` or a table above it.
    pub fn touches(&self, key: &str) -> bool {
        self.0.iter().any(|o| {
            key == o.key
                || key
                    .strip_prefix(o.key.as_str())
                    .is_some_and(|rest| rest.starts_with('.'))
        })
    }

    /// The overrides as `key=value` text (for an error that echoes a value).
    pub fn assignments(&self) -> Vec<String> {
        self.0
            .iter()
            .map(|o| format!("{}={}", o.key, o.value))
            .collect()
    }

    /// Sets each key in a scene table, creating the tables on the way; the error names the
    /// key (cut).
    pub fn apply_to(&self, table: &mut toml::Table) -> Result<(), (String, OverrideError)> {
        for o in &self.0 {
            set_key(table, &o.key, o.value.clone()).map_err(|e| (shorten(&o.key, SHOWN_KEY), e))?;
        }
        Ok(())
    }
}

/// Parses one `key=value` override. The value is read as a TOML value (`0.2`, `true`,
/// `"paper"`, `[1, 2]`); if it does not parse as one it is taken as a string.
fn parse_override(assignment: &str) -> Result<Override, OverrideError> {
    let shown = || shorten(&assignment.escape_debug().to_string(), SHOWN_VALUE);
    let not_key_value = || OverrideError::NotKeyValue(shown());
    if assignment.contains(|c: char| c.is_control()) {
        return Err(OverrideError::ControlCharacter(shown()));
    }
    let (key, value) = assignment.split_once('=').ok_or_else(not_key_value)?;
    let key = key.trim();
    let value = value.trim();
    if key.is_empty() {
        return Err(not_key_value());
    }
    let value: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("just parsed"),
        Err(_) => toml::Value::String(value.to_string()),
    };
    Ok(Override {
        key: key.to_string(),
        value,
    })
}

/// Sets the dotted `key` of `table` to `value`, creating the tables on the way.
fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), OverrideError> {
    let parts: Vec<&str> = key.split('.').collect();
    let not_a_table = |i: usize| OverrideError::NotATable {
        table: shorten(&parts[..=i].join("."), SHOWN_VALUE),
        key: shorten(key, SHOWN_VALUE),
    };
    let mut current = table;
    let mut i = 0;
    while i < parts.len() {
        let part = parts[i];
        if i + 1 == parts.len() {
            current.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = current
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = match entry {
            toml::Value::Table(t) => t,
            // An element of an array of tables by its index: `ground.ramps.0.grade_deg`.
            toml::Value::Array(items) if i + 2 < parts.len() => {
                let index: Option<usize> = parts[i + 1].parse().ok();
                match index.and_then(|k| items.get_mut(k)) {
                    Some(toml::Value::Table(t)) => {
                        i += 1;
                        t
                    }
                    _ => return Err(not_a_table(i + 1)),
                }
            }
            _ => return Err(not_a_table(i)),
        };
        i += 1;
    }
    Ok(())
}

/// Applies one `key=value` override to the scene table (see [`Overrides`]).
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), OverrideError> {
    let o = parse_override(assignment)?;
    set_key(table, &o.key, o.value)
}
