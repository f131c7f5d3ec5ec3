//! A sweep's tables, made from its runs' summaries: `table.csv` (every varied value, status
//! and metric of every run) and a markdown table of chosen metrics for READMEs.

use std::path::{Path, PathBuf};

use anyhow::Context;

use serde::Deserialize;

use super::{Outcome, RunResult, SweepPlan};
use crate::metrics::{MetricColumns, Metrics, SlipComparison};
use crate::output::PartialFile;
use crate::summary::Summary;

/// The metric columns, `name [unit]`, in table order.
fn metric_headers() -> MetricColumns {
    Metrics::headers()
}

/// The analytic-versus-physics figures of a run's comparison (`.compare.json`, `--compare`)
/// that the table carries, with their units: per wheel, `_right` and `_left`.
const COMPARISON_COLUMNS: [(&str, &str); 4] = [
    ("rms_slip_difference_predict", "m/s"),
    ("rms_slip_difference_twin", "m/s"),
    ("onset_difference_predict", "s"),
    ("onset_difference_paper", "s"),
];

/// The comparison columns, `name_side [unit]`.
fn comparison_headers() -> Vec<String> {
    COMPARISON_COLUMNS
        .iter()
        .flat_map(|(name, unit)| ["right", "left"].map(|side| format!("{name}_{side} [{unit}]")))
        .collect()
}

/// What the table carries of a run's comparison, `COMPARISON_COLUMNS` in order, as read
/// back from its `.compare.json` (null, no onset, as NaN).
#[derive(Debug, Clone, Deserialize)]
pub struct ComparisonFigures {
    #[serde(deserialize_with = "crate::metrics::per_wheel::deserialize")]
    rms_slip_difference_predict: [Option<f64>; 2],
    #[serde(deserialize_with = "crate::metrics::per_wheel::deserialize")]
    rms_slip_difference_twin: [Option<f64>; 2],
    #[serde(deserialize_with = "crate::metrics::per_wheel::deserialize")]
    onset_difference_predict: [Option<f64>; 2],
    #[serde(deserialize_with = "crate::metrics::per_wheel::deserialize")]
    onset_difference_paper: [Option<f64>; 2],
}

impl ComparisonFigures {
    /// The figures of a comparison just made.
    pub fn of(c: &SlipComparison) -> Self {
        ComparisonFigures {
            rms_slip_difference_predict: c.rms_slip_difference_predict.map(Some),
            rms_slip_difference_twin: c.rms_slip_difference_twin.map(Some),
            onset_difference_predict: c.onset_difference_predict,
            onset_difference_paper: c.onset_difference_paper,
        }
    }

    /// The comparison in the file `path`, if there is one that reads.
    pub fn read(path: &Path) -> Option<Self> {
        serde_json::from_str(&crate::input::read_document(path).ok()?).ok()
    }

    /// The values in `comparison_headers` order, right then left of each.
    pub fn values(&self) -> Vec<f64> {
        [
            self.rms_slip_difference_predict,
            self.rms_slip_difference_twin,
            self.onset_difference_predict,
            self.onset_difference_paper,
        ]
        .iter()
        .flatten()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect()
    }
}

/// What the table needs of a run's summary, and of its comparison if it has one: its status
/// and metrics in table order.
pub fn result_of(summary: &Summary, comparison: Option<&ComparisonFigures>) -> RunResult {
    RunResult {
        comparison: comparison
            .map(ComparisonFigures::values)
            .unwrap_or_default(),
        status: summary.status.clone(),
        metrics: summary.metrics.columns().values(),
    }
}

/// A run's status in the table.
fn status_of(outcome: &Outcome) -> &'static str {
    match outcome {
        Outcome::Ran(r) | Outcome::Kept(r) => r.status.name(),
        Outcome::Failed(_) => "failed",
        Outcome::NotStarted => "not_started",
        Outcome::OtherShard => "other_shard",
    }
}

/// Writes the sweep table to `path`: one row per run (another shard's runs left out), its
/// varied values, name, status and every figure of [`Metrics`] (headed `name [unit]`), and
/// last its `error`; a run that never started has status `not_started` and no figures, one
/// that could not run has status `failed` and its error.
pub fn write_table(plan: &SweepPlan, outcomes: &[Outcome], path: &Path) -> anyhow::Result<PathBuf> {
    let file = PartialFile::new(path)?;
    let mut w = csv::Writer::from_path(file.partial())
        .with_context(|| format!("cannot create {}", file.path().display()))?;
    let metrics = metric_headers();
    let mut header: Vec<String> = plan.keys.clone();
    header.extend(["name".to_string(), "status".to_string()]);
    header.extend(metrics.iter().map(|c| c.header()));
    // Analytic versus physics, when the runs ran the analytic models (--compare).
    let compared = outcomes
        .iter()
        .any(|o| o.result().is_some_and(|r| !r.comparison.is_empty()));
    if compared {
        header.extend(comparison_headers());
    }
    header.push("error".to_string());
    w.write_record(&header)?;
    for (run, outcome) in plan.runs.iter().zip(outcomes) {
        if *outcome == Outcome::OtherShard {
            continue;
        }
        let mut row = run.values.clone();
        row.push(run.name.clone());
        row.push(status_of(outcome).to_string());
        if let Some(result) = outcome.result() {
            row.extend(result.metrics.iter().map(|v| v.to_string()));
            if compared {
                row.resize(plan.keys.len() + 2 + metrics.len(), String::new());
                row.extend(result.comparison.iter().map(|v| v.to_string()));
            }
        }
        row.resize(header.len() - 1, String::new());
        row.push(match outcome {
            Outcome::Failed(error) => error.replace(['\n', '\r'], " "),
            _ => String::new(),
        });
        w.write_record(&row)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", file.path().display()))?;
    drop(w);
    file.commit()
}

/// The place of each of `columns` among the metrics; an unknown one is an error that names it
/// and lists the metrics (checked before a sweep runs).
pub fn check_metrics(columns: &[String]) -> anyhow::Result<Vec<usize>> {
    let metrics = metric_headers();
    columns
        .iter()
        .map(|c| {
            metrics.iter().position(|m| m.name == *c).with_context(|| {
                format!(
                    "table column `{}` (--table, [table] columns) is not a metric; expected one of: {}",
                    crate::input::shorten(c, 80),
                    metrics.names()
                )
            })
        })
        .collect()
}

/// A markdown table of `columns` (metric names) with the varied values, one row per run
/// that has a summary or failed, numbers to 4 significant digits.
pub fn markdown_table(
    plan: &SweepPlan,
    outcomes: &[Outcome],
    columns: &[String],
) -> anyhow::Result<String> {
    let metrics = metric_headers();
    let units = check_metrics(columns)?;
    let mut md = String::new();
    let head: Vec<String> =
        plan.keys
            .iter()
            .cloned()
            .chain(std::iter::once("status".to_string()))
            .chain(
                columns.iter().zip(&units).map(|(c, &i)| {
                    format!("{c} [{}]", metrics.iter().nth(i).map_or("", |m| m.unit))
                }),
            )
            .collect();
    md.push_str(&format!("| {} |\n", head.join(" | ")));
    md.push_str(&format!("|{}\n", " --- |".repeat(head.len())));
    for (run, outcome) in plan.runs.iter().zip(outcomes) {
        let metrics_of = match outcome {
            Outcome::Ran(r) | Outcome::Kept(r) => Some(&r.metrics),
            Outcome::Failed(_) => None,
            Outcome::NotStarted | Outcome::OtherShard => continue,
        };
        let mut row: Vec<String> = run
            .values
            .iter()
            .map(|v| v.trim_matches('"').to_string())
            .collect();
        row.push(status_of(outcome).to_string());
        for &i in &units {
            row.push(significant(metrics_of.map_or(f64::NAN, |m| m[i]), 4));
        }
        md.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    Ok(md)
}

/// `v` to `digits` significant digits, without exponent for ordinary magnitudes.
pub fn significant(v: f64, digits: i32) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&magnitude) {
        return format!("{v:.*e}", (digits - 1) as usize);
    }
    let decimals = (digits - 1 - magnitude).max(0) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(significant(1.54236, 4), "1.542");
        assert_eq!(significant(0.0014583, 4), "0.001458");
        assert_eq!(significant(1234.6, 4), "1235");
        assert_eq!(significant(f64::NAN, 4), "–");
    }
}
