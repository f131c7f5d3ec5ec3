//! Validation of parameter values: one error type that names the key, and the range checks
//! every module's parameter types use in their `validate()`.

/// A parameter value out of its range. `key` is relative to the parameter type that raised it
/// (`k1`); the scene prefixes its table (`controller.k1`) with [`ParamError::within`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct ParamError {
    /// The dotted key at fault.
    pub key: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl ParamError {
    /// An error at `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        ParamError {
            key: key.into(),
            message: message.into(),
        }
    }

    /// The same error with its key under `prefix` (`k1` within `controller` → `controller.k1`).
    pub fn within(self, prefix: &str) -> Self {
        ParamError {
            key: if self.key.is_empty() {
                prefix.to_string()
            } else {
                format!("{prefix}.{}", self.key)
            },
            message: self.message,
        }
    }
}

/// `v` as an error shows it: as Rust writes it for everyday numbers, in scientific notation
/// where that is shorter (`1e300` rather than 301 digits).
pub fn shown(v: f64) -> String {
    let plain = v.to_string();
    let scientific = format!("{v:e}");
    if plain.len() > 20 && scientific.len() < plain.len() {
        scientific
    } else {
        plain
    }
}

/// `v` is finite and > 0; `unit` is shown in the message, e.g. `"(m/s)"`.
pub fn positive(key: &str, v: f64, unit: &str) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            key,
            format!("got {}, expected a finite number > 0 {unit}", shown(v)),
        ))
    }
}

/// `v` is finite and ≥ 0.
pub fn non_negative(key: &str, v: f64, unit: &str) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            key,
            format!("got {}, expected a finite number ≥ 0 {unit}", shown(v)),
        ))
    }
}

/// `v` is finite.
pub fn finite(key: &str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ParamError::new(
            key,
            format!("got {}, expected a finite number", shown(v)),
        ))
    }
}
