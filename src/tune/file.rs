//! Reading a tune file (`scenes/tune/NAME.toml`) into a [`TuneSpec`]: the file as written,
//! deserialized through [`crate::load::Document`], then each part checked by itself (the
//! cases, the parameters' bounds, each objective, the constraints, the optimizer, the name);
//! an error names the file, the line, the key and what was expected.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::spec::{Case, Constraints, Objective, OptimizerSpec, Parameter, TuneSpec};
use crate::load::{Document, FileError, leaves, set_overrides};
use crate::param::ParamError;

/// A tune file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TuneFile {
    #[serde(default)]
    name: Option<String>,
    /// Overrides of every case.
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    case: Vec<CaseFile>,
    #[serde(default)]
    holdout: Vec<CaseFile>,
    #[serde(default)]
    parameters: toml::Table,
    #[serde(default)]
    objective: Vec<Objective>,
    #[serde(default)]
    constraints: Constraints,
    optimizer: OptimizerSpec,
}

/// A `[[case]]` or `[[holdout]]` as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    /// Scene file, relative to the tune file.
    scene: PathBuf,
    #[serde(default)]
    set: toml::Table,
}

/// A parameter's bounds as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsFile {
    min: f64,
    max: f64,
    #[serde(default)]
    log: bool,
    #[serde(default)]
    integer: bool,
}

/// The longest tune name (its folder adds `.tune`).
const NAME_LIMIT: usize = 200;

impl TuneSpec {
    /// Reads a tune file, with `overrides` (`--set`) applied to every case after the file's
    /// `[set]`; errors name the file, the line, the key and what was expected.
    pub fn load(path: &Path, overrides: &[String]) -> Result<TuneSpec, FileError> {
        let doc = Document::read(path, "tune file")?;
        let file: TuneFile = doc.deserialize()?;
        let mut common = set_overrides(&file.set);
        common.extend(overrides.iter().cloned());
        let cases_of = |section: &str, cases: Vec<CaseFile>| {
            cases
                .into_iter()
                .enumerate()
                .map(|(i, c)| {
                    c.case(doc.dir(), &common, overrides)
                        .map_err(|e| doc.param_error(e.within(&format!("{section}[{i}]"))))
                })
                .collect::<Result<Vec<_>, _>>()
        };
        let cases = cases_of("case", file.case)?;
        let holdout = cases_of("holdout", file.holdout)?;
        if cases.is_empty() {
            return Err(doc.error("case", "expected at least one [[case]] with a scene"));
        }
        let parameters = parameters_of(&file.parameters).map_err(|e| doc.param_error(e))?;
        if file.objective.is_empty() {
            return Err(doc.error(
                "objective",
                "expected at least one [[objective]] with a metric",
            ));
        }
        for (i, o) in file.objective.iter().enumerate() {
            o.validate()
                .map_err(|e| doc.param_error(e.within(&format!("objective[{i}]"))))?;
        }
        file.constraints
            .validate()
            .map_err(|e| doc.param_error(e.within("constraints")))?;
        file.optimizer
            .validate()
            .map_err(|e| doc.param_error(e.within("optimizer")))?;
        // The tune's folder is `<out>/<name>.tune`: a name that would leave `--out` (`..`,
        // `/`), hide or be empty is refused.
        let name = doc.name_or_stem(file.name, NAME_LIMIT)?;
        let spec = TuneSpec {
            name,
            cases,
            holdout,
            parameters,
            objectives: file.objective,
            constraints: file.constraints,
            optimizer: file.optimizer,
        };
        spec.check_budget()
            .map_err(|problem| doc.error("optimizer.evaluations", problem))?;
        Ok(spec)
    }
}

impl CaseFile {
    /// The case: its scene (relative to `dir`), the `common` overrides and then its own, and
    /// its label. A key it sets that `--set` (`given`) sets too is refused: the case's value
    /// would silently win. Keys relative to the case.
    fn case(self, dir: &Path, common: &[String], given: &[String]) -> Result<Case, ParamError> {
        let own = leaves(&self.set, &|v| !v.is_table());
        for (key, value) in &own {
            if let Some((set, set_value)) = conflicting_override(given, key) {
                return Err(ParamError::new(
                    format!("set.{key}"),
                    format!(
                        "{} here and --set {set}={set_value} on the command line: the case's value would win; expected the key in only one of them",
                        crate::input::shorten(&value.to_string(), 80)
                    ),
                ));
            }
        }
        let stem = self
            .scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let own: Vec<String> = own.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let label = std::iter::once(stem)
            .chain(own.iter().cloned())
            .collect::<Vec<_>>()
            .join(" ");
        Ok(Case {
            scene: dir.join(&self.scene),
            overrides: common.iter().cloned().chain(own).collect(),
            label,
        })
    }
}

/// The tuned keys of `[parameters]` (dotted keys down to a `{ min, max }` table), each with
/// checked bounds; keys of the file.
fn parameters_of(table: &toml::Table) -> Result<Vec<Parameter>, ParamError> {
    let is_bounds = |v: &toml::Value| match v {
        toml::Value::Table(t) => t.contains_key("min") || t.contains_key("max"),
        _ => true,
    };
    let parameters = leaves(table, &is_bounds)
        .into_iter()
        .map(|(key, value)| {
            let what = format!("parameters.{key}");
            let bounds: BoundsFile = value.try_into().map_err(|e: toml::de::Error| {
                ParamError::new(
                    &what,
                    format!(
                        "{}; expected {{ min, max }} (and optionally log = true, integer = true)",
                        e.message()
                    ),
                )
            })?;
            bounds.parameter(key).map_err(|m| ParamError::new(what, m))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if parameters.is_empty() {
        return Err(ParamError::new(
            "parameters",
            "expected at least one tuned key, e.g. controller.k1 = { min = 0.1, max = 10 }",
        ));
    }
    Ok(parameters)
}

impl BoundsFile {
    /// The parameter `key` within these bounds, if they are finite, ordered, and positive
    /// for a log scale.
    fn parameter(self, key: String) -> Result<Parameter, String> {
        if !(self.min.is_finite() && self.max.is_finite() && self.min < self.max) {
            return Err(format!(
                "min = {}, max = {}: expected finite bounds with min < max",
                self.min, self.max
            ));
        }
        if self.log && self.min <= 0.0 {
            return Err(format!(
                "min = {}: a log-scaled parameter needs min > 0",
                self.min
            ));
        }
        Ok(Parameter {
            key,
            min: self.min,
            max: self.max,
            log: self.log,
            integer: self.integer,
        })
    }
}

/// The `--set` override (key, value) that sets `key`, a table above it or a key below it, if
/// any.
fn conflicting_override<'a>(overrides: &'a [String], key: &str) -> Option<(&'a str, &'a str)> {
    overrides.iter().rev().find_map(|o| {
        let (given, value) = o.split_once('=')?;
        let given = given.trim();
        let within = |outer: &str, inner: &str| {
            inner == outer
                || inner
                    .strip_prefix(outer)
                    .is_some_and(|rest| rest.starts_with('.'))
        };
        (within(given, key) || within(key, given)).then_some((given, value.trim()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<TuneSpec, FileError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.toml");
        std::fs::write(&path, text).unwrap();
        TuneSpec::load(&path, &[])
    }

    const GOOD: &str = r#"
[[case]]
scene = "../circle.toml"
set = { ground.mu = 0.2 }
[parameters]
controller.k1 = { min = 0.1, max = 10, log = true }
[[objective]]
metric = "slip_time"
[optimizer]
method = "cmaes"
evaluations = 10
"#;

    #[test]
    fn a_tune_file_reads_its_cases_parameters_and_objectives() {
        let spec = load(GOOD).unwrap();
        assert_eq!(spec.cases[0].label, "circle ground.mu=0.2");
        assert_eq!(spec.parameters[0].key, "controller.k1");
        assert!(spec.parameters[0].log);
        assert_eq!(spec.objectives[0].name(), "max_slip_time");
    }

    #[test]
    fn bad_tune_files_name_the_key_and_what_was_expected() {
        for (change, expected) in [
            (
                ("min = 0.1", "min = 20"),
                "t.toml: line 6: parameters.controller.k1: min = 20, max = 10",
            ),
            (
                ("slip_time", "slip_tim"),
                "objective[0].metric: `slip_tim` is not",
            ),
            (
                ("evaluations = 10", "evaluations = 1"),
                "optimizer.evaluations: 1",
            ),
            (
                ("log = true", "log = true, step = 1"),
                "parameters.controller.k1",
            ),
            (
                ("min = 0.1", "min = 0.0"),
                "a log-scaled parameter needs min > 0",
            ),
            (
                ("\"cmaes\"", "\"pso\""),
                "t.toml: line 10: optimizer.method: unknown variant `pso`",
            ),
            (
                ("evaluations = 10", "evaluations = \"ten\""),
                "optimizer.evaluations: invalid type",
            ),
        ] {
            let err = load(&GOOD.replace(change.0, change.1))
                .unwrap_err()
                .to_string();
            assert!(err.contains(expected), "{change:?}: {err}");
        }
    }

    #[test]
    fn a_set_that_a_case_sets_too_is_refused_naming_the_key_and_both_values() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.toml");
        std::fs::write(&path, GOOD).unwrap();
        for given in ["ground.mu=0.5", "ground={mu=0.5}"] {
            let err = TuneSpec::load(&path, &[given.to_string()])
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("case[0].set.ground.mu: 0.2 here and --set")
                    && err.contains(given)
                    && err.contains("the case's value would win"),
                "{given}: {err}"
            );
        }
        let spec = TuneSpec::load(&path, &["ground.half_size=30".to_string()]).unwrap();
        assert!(
            spec.cases[0]
                .overrides
                .contains(&"ground.half_size=30".to_string())
        );
    }
}
