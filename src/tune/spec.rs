//! What a tune optimises, written down (`scenes/tune/NAME.toml`): the cases a candidate is
//! scored on, the parameters and their bounds, the objectives, the constraints, the budget and
//! the optimizer with its seed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::experiment::spec::flatten;
use crate::input::check_file_name;

/// One scene a candidate is scored on: a scene file with overrides.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// The scene file.
    pub scene: PathBuf,
    /// Its overrides (`key=value`, as for `--set`), after the tune's `[set]`.
    pub overrides: Vec<String>,
    /// A short name for tables: the scene's stem and its own overrides.
    pub label: String,
}

/// A tuned scene key and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Parameter {
    /// Dotted scene key, e.g. `controller.k1`.
    pub key: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// Searched on a logarithmic scale (gains spanning decades).
    pub log: bool,
    /// Rounded to an integer (a count).
    pub integer: bool,
}

impl Parameter {
    /// The value at `u` ∈ [0, 1] of the search box (clamped): linear or logarithmic between
    /// the bounds.
    pub fn value_at(&self, u: f64) -> f64 {
        let u = if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.5
        };
        let v = if u == 0.0 {
            self.min
        } else if u == 1.0 {
            self.max
        } else if self.log {
            (self.min.ln() + u * (self.max.ln() - self.min.ln())).exp()
        } else {
            self.min + u * (self.max - self.min)
        };
        let v = v.clamp(self.min, self.max);
        if self.integer { v.round() } else { v }
    }

    /// Where `value` lies in the search box, in [0, 1].
    pub fn position_of(&self, value: f64) -> f64 {
        let value = value.clamp(self.min, self.max);
        let u = if self.log {
            (value.ln() - self.min.ln()) / (self.max.ln() - self.min.ln())
        } else {
            (value - self.min) / (self.max - self.min)
        };
        u.clamp(0.0, 1.0)
    }

    /// The value as a `--set` value: an integer, or the shortest decimal that reads back as
    /// the same f64.
    pub fn format(&self, value: f64) -> String {
        if self.integer {
            format!("{}", value as i64)
        } else {
            format!("{value:?}")
        }
    }
}

/// How an objective's metric is taken over the cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    /// The worst case (robustness).
    Max,
    /// The mean over the cases.
    Mean,
}

/// One objective, to be minimised.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// A summary metric: a table column (`rmse_after_transient`, `slip_time_right`) or the
    /// name of a per-wheel pair (`slip_time`, `torque_variation`), which sums both wheels.
    pub metric: String,
    /// Over the cases: `max` (default) or `mean`.
    #[serde(default = "default_aggregate")]
    pub over: Aggregate,
    /// Weight in the single score Σ weight · objective / scale; default 1.
    #[serde(default = "default_weight")]
    pub weight: f64,
    /// The objective's unit of exchange in the score, in the metric's unit (e.g. 0.01 m of
    /// RMSE counting as much as 10 N·m of torque variation); default: its value with the
    /// default parameters.
    #[serde(default)]
    pub scale: Option<f64>,
}

fn default_aggregate() -> Aggregate {
    Aggregate::Max
}

fn default_weight() -> f64 {
    1.0
}

impl Objective {
    /// The column name of the objective in the tables: `max_rmse_after_transient`.
    pub fn name(&self) -> String {
        let over = match self.over {
            Aggregate::Max => "max",
            Aggregate::Mean => "mean",
        };
        format!("{over}_{}", self.metric)
    }
}

/// When a candidate is infeasible, besides a run that does not complete (tips over,
/// diverges).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// Longest time a wheel may slip (leave the friction cone) in one case (s).
    #[serde(default)]
    pub max_slip_time: Option<f64>,
}

/// Which optimizer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// NSGA-II (`moors`): a Pareto front of the objectives.
    Nsga2,
    /// CMA-ES (`cmaes`): the weighted score.
    Cmaes,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::Nsga2 => "NSGA-II (moors)",
            Method::Cmaes => "CMA-ES (cmaes)",
        })
    }
}

/// The optimizer and its budget.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizerSpec {
    /// `nsga2` or `cmaes`.
    pub method: Method,
    /// Most candidates evaluated, the default parameters' included.
    pub evaluations: usize,
    /// Candidates per generation; default 12 for NSGA-II, CMA-ES's 4 + 3 ln n.
    #[serde(default)]
    pub population: Option<usize>,
    /// Seed of the optimizer's random numbers.
    #[serde(default)]
    pub seed: u64,
    /// CMA-ES's initial step, as a share of each parameter's search box; default 0.25.
    #[serde(default = "default_sigma")]
    pub sigma: f64,
}

fn default_sigma() -> f64 {
    0.25
}

/// A tune file, read and checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneSpec {
    /// The tune's name (its folder is `<out>/<name>.tune`).
    pub name: String,
    /// The cases a candidate is scored on.
    pub cases: Vec<Case>,
    /// Cases held out: only run to validate the result against the defaults.
    pub holdout: Vec<Case>,
    /// The tuned keys.
    pub parameters: Vec<Parameter>,
    /// The objectives.
    pub objectives: Vec<Objective>,
    /// The constraints.
    pub constraints: Constraints,
    /// The optimizer.
    pub optimizer: OptimizerSpec,
}

/// Most evaluations a tune may ask for.
pub const MAX_EVALUATIONS: usize = 100_000;

impl TuneSpec {
    /// Reads a tune file, with `overrides` (`--set`) applied to every case after the file's
    /// `[set]`; errors name the file, the key and what was expected.
    pub fn load(path: &Path, overrides: &[String]) -> anyhow::Result<TuneSpec> {
        let text = crate::input::read_document(path)?;
        let fail =
            |key: &str, problem: String| anyhow::anyhow!("{}: {key}: {problem}", path.display());
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            anyhow::anyhow!(
                "{}: {}TOML syntax: {}",
                path.display(),
                line.map(|l| format!("line {l}: ")).unwrap_or_default(),
                e.message()
            )
        })?;
        // The path of a bad value names its key (`optimizer.method: unknown variant ...`).
        let file: TuneFile =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let key = e.path().to_string();
                anyhow::anyhow!("{}: {key}: {}", path.display(), e.inner().message())
            })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut common = Vec::new();
        let mut set = Vec::new();
        flatten("", &toml::Value::Table(file.set), &mut set, &|v| {
            !v.is_table()
        });
        common.extend(set.into_iter().map(|(k, v)| format!("{k}={v}")));
        common.extend(overrides.iter().cloned());
        let cases_of = |section: &str, cases: Vec<CaseFile>| -> anyhow::Result<Vec<Case>> {
            cases
                .into_iter()
                .enumerate()
                .map(|(i, c)| {
                    let mut own = Vec::new();
                    flatten("", &toml::Value::Table(c.set), &mut own, &|v| !v.is_table());
                    // A case's own value would silently win over --set: refuse the conflict.
                    for (key, value) in &own {
                        if let Some((given, given_value)) = conflicting_override(overrides, key) {
                            return Err(fail(
                                &format!("{section}[{i}].set.{key}"),
                                format!(
                                    "{} here and --set {given}={given_value} on the command line: the case's value would win; expected the key in only one of them",
                                    crate::input::shorten(&value.to_string(), 80)
                                ),
                            ));
                        }
                    }
                    let stem = c
                        .scene
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    let label = std::iter::once(stem)
                        .chain(own.iter().map(|(k, v)| format!("{k}={v}")))
                        .collect::<Vec<_>>()
                        .join(" ");
                    let mut overrides = common.clone();
                    overrides.extend(own.iter().map(|(k, v)| format!("{k}={v}")));
                    Ok(Case {
                        scene: dir.join(&c.scene),
                        overrides,
                        label,
                    })
                })
                .collect()
        };
        let cases = cases_of("case", file.case)?;
        let holdout = cases_of("holdout", file.holdout)?;
        if cases.is_empty() {
            return Err(fail(
                "case",
                "expected at least one [[case]] with a scene".into(),
            ));
        }
        let mut leaves = Vec::new();
        let is_leaf = |v: &toml::Value| match v {
            toml::Value::Table(t) => t.contains_key("min") || t.contains_key("max"),
            _ => true,
        };
        flatten(
            "",
            &toml::Value::Table(file.parameters),
            &mut leaves,
            &is_leaf,
        );
        let mut parameters = Vec::new();
        for (key, value) in leaves {
            let what = format!("parameters.{key}");
            let bounds: BoundsFile = value.try_into().map_err(|e: toml::de::Error| {
                fail(
                    &what,
                    format!(
                        "{}; expected {{ min, max }} (and optionally log = true, integer = true)",
                        e.message()
                    ),
                )
            })?;
            if !(bounds.min.is_finite() && bounds.max.is_finite() && bounds.min < bounds.max) {
                return Err(fail(
                    &what,
                    format!(
                        "min = {}, max = {}: expected finite bounds with min < max",
                        bounds.min, bounds.max
                    ),
                ));
            }
            if bounds.log && bounds.min <= 0.0 {
                return Err(fail(
                    &what,
                    format!("min = {}: a log-scaled parameter needs min > 0", bounds.min),
                ));
            }
            parameters.push(Parameter {
                key,
                min: bounds.min,
                max: bounds.max,
                log: bounds.log,
                integer: bounds.integer,
            });
        }
        if parameters.is_empty() {
            return Err(fail(
                "parameters",
                "expected at least one tuned key, e.g. controller.k1 = { min = 0.1, max = 10 }"
                    .into(),
            ));
        }
        if file.objective.is_empty() {
            return Err(fail(
                "objective",
                "expected at least one [[objective]] with a metric".into(),
            ));
        }
        let known = crate::metrics::Metrics::new(0.001).columns();
        for (i, o) in file.objective.iter().enumerate() {
            let what = format!("objective[{i}].metric");
            if metric_of(&known, &o.metric).is_none() {
                return Err(fail(
                    &what,
                    format!(
                        "`{}` is not a summary metric; expected one of {} (or a per-wheel pair's name: slip_time, torque_variation, ...)",
                        o.metric,
                        known
                            .iter()
                            .map(|c| c.0.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            if let Some(s) = o.scale
                && !(s.is_finite() && s > 0.0)
            {
                return Err(fail(
                    &format!("objective[{i}].scale"),
                    format!("{s}: expected a scale > 0 in the metric's unit"),
                ));
            }
            if !(o.weight.is_finite() && o.weight >= 0.0) {
                return Err(fail(
                    &format!("objective[{i}].weight"),
                    format!("{}: expected a weight ≥ 0", o.weight),
                ));
            }
        }
        if let Some(t) = file.constraints.max_slip_time
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(fail(
                "constraints.max_slip_time",
                format!("{t}: expected a time ≥ 0 (s)"),
            ));
        }
        let o = &file.optimizer;
        if let Some(p) = o.population
            && !(2..=MAX_EVALUATIONS).contains(&p)
        {
            return Err(fail(
                "optimizer.population",
                format!("{p}: expected at least 2 candidates per generation"),
            ));
        }
        if !(o.sigma.is_finite() && o.sigma > 0.0 && o.sigma <= 1.0) {
            return Err(fail(
                "optimizer.sigma",
                format!("{}: expected a share of the search box in (0, 1]", o.sigma),
            ));
        }
        // The tune's folder is `<out>/<name>.tune`: a name that would leave `--out` (`..`,
        // `/`), hide or be empty is refused.
        let name = match file.name {
            Some(name) => {
                check_file_name(&name, 200).map_err(|m| fail("name", m))?;
                name
            }
            None => {
                let stem = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                check_file_name(&stem, 200).map_err(|m| {
                    fail(
                        "name",
                        format!("absent, and the file's stem {m}; give a name"),
                    )
                })?;
                stem
            }
        };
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
            .map_err(|problem| fail("optimizer.evaluations", problem))?;
        Ok(spec)
    }
}

impl TuneSpec {
    /// Candidates per generation: the file's, or NSGA-II's 12, or CMA-ES's 4 + ⌊3 ln n⌋.
    pub fn population(&self) -> usize {
        self.optimizer
            .population
            .unwrap_or_else(|| match self.optimizer.method {
                Method::Nsga2 => 12,
                Method::Cmaes => 4 + (3.0 * (self.parameters.len() as f64).ln()).floor() as usize,
            })
    }

    /// The evaluations the optimizer spends of the budget: the defaults and whole
    /// generations (NSGA-II: a first population, then offspring of its size).
    pub fn planned_evaluations(&self) -> usize {
        let p = self.population();
        let budget = self.optimizer.evaluations.saturating_sub(1);
        match self.optimizer.method {
            Method::Nsga2 => 1 + p + budget.saturating_sub(p) / p * p,
            Method::Cmaes => 1 + budget / p * p,
        }
    }

    /// The fewest evaluations the optimizer can use: the defaults and two generations.
    pub fn min_evaluations(&self) -> usize {
        1 + 2 * self.population()
    }

    /// Checks the budget against the optimizer: the problem, starting with the value.
    fn check_budget(&self) -> Result<(), String> {
        let n = self.optimizer.evaluations;
        if !(self.min_evaluations()..=MAX_EVALUATIONS).contains(&n) {
            return Err(format!(
                "{n}: expected {} to {MAX_EVALUATIONS} evaluations (the defaults and at least two generations of {})",
                self.min_evaluations(),
                self.population()
            ));
        }
        Ok(())
    }

    /// Replaces the optimizer (`--method nsga2|cmaes`).
    pub fn set_method(&mut self, method: &str) -> anyhow::Result<()> {
        self.optimizer.method = match method {
            "nsga2" => Method::Nsga2,
            "cmaes" => Method::Cmaes,
            other => anyhow::bail!("--method {other}: expected nsga2 or cmaes"),
        };
        Ok(())
    }

    /// Replaces the budget (`--evaluations`).
    pub fn set_evaluations(&mut self, n: usize) -> anyhow::Result<()> {
        self.optimizer.evaluations = n;
        self.check_budget()
            .map_err(|problem| anyhow::anyhow!("--evaluations {problem}"))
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

/// The value of `metric` among a summary's metric columns: the column of that name, or the
/// sum of the pair `metric_right` + `metric_left`.
pub fn metric_of(columns: &[(String, &'static str, f64)], metric: &str) -> Option<f64> {
    if let Some(c) = columns.iter().find(|c| c.0 == metric) {
        return Some(c.2);
    }
    let side = |s: &str| {
        columns
            .iter()
            .find(|c| c.0 == format!("{metric}_{s}"))
            .map(|c| c.2)
    };
    Some(side("right")? + side("left")?)
}

/// The unit of `metric` among the columns.
pub fn unit_of(columns: &[(String, &'static str, f64)], metric: &str) -> &'static str {
    columns
        .iter()
        .find(|c| c.0 == metric || c.0 == format!("{metric}_right"))
        .map_or("", |c| c.1)
}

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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    /// Scene file, relative to the tune file.
    scene: PathBuf,
    #[serde(default)]
    set: toml::Table,
}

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

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> anyhow::Result<TuneSpec> {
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
                "parameters.controller.k1: min = 20, max = 10",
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
                "optimizer.method: unknown variant `pso`",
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

    #[test]
    fn parameter_positions_map_onto_the_bounds_and_back() {
        let p = Parameter {
            key: "k".into(),
            min: 0.1,
            max: 10.0,
            log: true,
            integer: false,
        };
        assert!((p.value_at(0.5) - 1.0).abs() < 1e-12);
        assert_eq!(p.value_at(-3.0), 0.1);
        assert_eq!(p.value_at(7.0), 10.0);
        assert!((p.position_of(p.value_at(0.3)) - 0.3).abs() < 1e-12);
        let v = p.value_at(0.123);
        assert_eq!(p.format(v).parse::<f64>().unwrap(), v);
    }
}
