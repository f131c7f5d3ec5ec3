//! What a tune optimises, written down (`scenes/tune/NAME.toml`): the cases a candidate is
//! scored on, the parameters and their bounds, the objectives, the constraints, the budget and
//! the optimizer with its seed.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::metrics::Metrics;
use crate::param::ParamError;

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

    /// The value as a scene takes it: an integer, or the f64 itself (what [`Parameter::format`]
    /// reads back as).
    pub fn toml_value(&self, value: f64) -> toml::Value {
        if self.integer {
            toml::Value::Integer(value as i64)
        } else {
            toml::Value::Float(value)
        }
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

    /// Checks the metric, the weight and the scale; keys relative to the objective.
    pub fn validate(&self) -> Result<(), ParamError> {
        let known = Metrics::headers();
        if known.value_of(&self.metric).is_none() {
            return Err(ParamError::new(
                "metric",
                format!(
                    "`{}` is not a summary metric; expected one of {} (or a per-wheel pair's name: slip_time, torque_variation, ...)",
                    self.metric,
                    known.names()
                ),
            ));
        }
        if let Some(s) = self.scale
            && !(s.is_finite() && s > 0.0)
        {
            return Err(ParamError::new(
                "scale",
                format!("{s}: expected a scale > 0 in the metric's unit"),
            ));
        }
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return Err(ParamError::new(
                "weight",
                format!("{}: expected a weight ≥ 0", self.weight),
            ));
        }
        Ok(())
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

impl Constraints {
    /// Checks the limits; keys relative to `[constraints]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(t) = self.max_slip_time
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(ParamError::new(
                "max_slip_time",
                format!("{t}: expected a time ≥ 0 (s)"),
            ));
        }
        Ok(())
    }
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

impl OptimizerSpec {
    /// Checks the population and the step (the budget depends on the parameters too:
    /// `TuneSpec::check_budget`); keys relative to `[optimizer]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(p) = self.population
            && !(2..=MAX_EVALUATIONS).contains(&p)
        {
            return Err(ParamError::new(
                "population",
                format!("{p}: expected at least 2 candidates per generation"),
            ));
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0 && self.sigma <= 1.0) {
            return Err(ParamError::new(
                "sigma",
                format!(
                    "{}: expected a share of the search box in (0, 1]",
                    self.sigma
                ),
            ));
        }
        Ok(())
    }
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
    pub(super) fn check_budget(&self) -> Result<(), String> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
