//! `twmr sweep merge`: the folders of a sharded sweep (or of one sweep run in parts) joined
//! into the table, markdown table and plots the unsharded sweep writes, and only if they are
//! of one plan: the same runs of the same scenes with the same robots.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::fingerprint::differences;
use super::record::{RunRecord, with_comparison};
use super::{Outcome, SweepPlan, write_outputs};
use crate::input::check_file_name;
use crate::summary::Summary;

/// Joins the folders of a sharded sweep: the plan is read from the first folder's
/// `sweep.json`, which every other folder's must equal (else the error says which key of the
/// scene, or which run's robot, differs); each run's result is taken from whichever folder
/// recorded it for the plan's inputs (a done one before an interrupted or failed one), and the
/// table, markdown table and plots are written to `out` (default: the first folder) as the
/// unsharded sweep would write them; if a run is in none of the folders (a shard missing),
/// nothing. Returns the outcomes, the files written and the warnings.
pub fn merge(
    dirs: &[PathBuf],
    out: Option<&Path>,
) -> anyhow::Result<(Vec<Outcome>, Vec<PathBuf>, Vec<String>)> {
    let first = dirs.first().context("expected at least one sweep folder")?;
    let plan = read_plan(first)?;
    for dir in &dirs[1..] {
        let other = read_plan(dir)?;
        if other != plan {
            anyhow::bail!(
                "{} is of another sweep than {}: {}",
                dir.display(),
                first.display(),
                how_plans_differ(&plan, &other)
            );
        }
    }
    let outcomes: Vec<Outcome> = plan
        .runs
        .iter()
        .map(|run| {
            let found: Vec<Outcome> = dirs
                .iter()
                .filter_map(|d| {
                    let record = RunRecord::read(d, &run.name)?;
                    if record.fingerprint != run.fingerprint {
                        return None;
                    }
                    if let Some(error) = record.error {
                        return Some(Outcome::Failed(error));
                    }
                    let summary = Summary::read(&d.join(format!("{}.summary.json", run.name)))?;
                    let compare = d.join(format!("{}.compare.json", run.name));
                    Some(Outcome::Kept(with_comparison(&summary, &compare)))
                })
                .collect();
            found
                .iter()
                .find(|o| o.done())
                .or_else(|| found.iter().find(|o| o.result().is_some()))
                .or(found.first())
                .cloned()
                .unwrap_or(Outcome::NotStarted)
        })
        .collect();
    // A run that no folder recorded is a shard missing: a table without it would pass for
    // the sweep's, so nothing is written.
    let missing: Vec<&str> = (plan.runs.iter().zip(&outcomes))
        .filter(|(_, o)| matches!(o, Outcome::NotStarted))
        .map(|(run, _)| run.name.as_str())
        .collect();
    if !missing.is_empty() {
        let shown: Vec<&str> = missing.iter().take(3).copied().collect();
        let more = if missing.len() > 3 { ", …" } else { "" };
        let warning = format!(
            "{} of {} runs are in none of the folders (a shard missing?), e.g. {}{more}: \
             wrote nothing",
            missing.len(),
            plan.runs.len(),
            shown.join(", ")
        );
        return Ok((outcomes, Vec::new(), vec![warning]));
    }
    let out = out.unwrap_or(first);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let (written, warnings) = write_outputs(&plan, out, &outcomes, None)?;
    Ok((outcomes, written, warnings))
}

/// The plan in `dir/sweep.json`, checked as untrusted input: its run and plot names must be
/// file names inside the folder.
fn read_plan(dir: &Path) -> anyhow::Result<SweepPlan> {
    let path = dir.join("sweep.json");
    let text = crate::input::read_document(&path)
        .with_context(|| format!("{} is not a sweep folder", dir.display()))?;
    let plan: SweepPlan = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a sweep plan of this version of twmr (run the sweep again to write one)",
            path.display()
        )
    })?;
    let bad = |key: String, m: String| anyhow::anyhow!("{}: {key}: {m}", path.display());
    check_file_name(&plan.name, 200).map_err(|m| bad("name".into(), m))?;
    for (i, run) in plan.runs.iter().enumerate() {
        check_file_name(&run.name, 200).map_err(|m| bad(format!("runs[{i}].name"), m))?;
        if run.values.len() != plan.keys.len() {
            return Err(bad(
                format!("runs[{i}].values"),
                format!(
                    "{} values, expected one per key ({})",
                    run.values.len(),
                    plan.keys.len()
                ),
            ));
        }
    }
    super::spec::check_plots(&plan.plots).map_err(|e| bad(e.key, e.message))?;
    super::check_metrics(&plan.table).map_err(|e| bad("table".into(), format!("{e:#}")))?;
    Ok(plan)
}

/// Why two plans differ, for the user: the first keys of the scenes that differ (the shards
/// were run with different `--set`), else the runs whose robot differs, else the field.
fn how_plans_differ(a: &SweepPlan, b: &SweepPlan) -> String {
    let json = |p: &SweepPlan| serde_json::to_value(p).unwrap_or_default();
    if a.scenes.len() == b.scenes.len() {
        for (x, y) in a.scenes.iter().zip(&b.scenes) {
            let found = differences(x, y, 3);
            if !found.is_empty() {
                return found
                    .iter()
                    .map(|(k, x, y)| {
                        format!("the scene's `{k}` is {x} in one and {y} in the other")
                    })
                    .collect::<Vec<_>>()
                    .join("; ");
            }
        }
    }
    if a.runs.len() == b.runs.len()
        && let Some(run) = a
            .runs
            .iter()
            .zip(&b.runs)
            .find(|(x, y)| x.name == y.name && x.fingerprint != y.fingerprint)
    {
        return format!(
            "run {} has other inputs (its robot: the URDF or a mesh differs)",
            run.0.name
        );
    }
    differences(&json(a), &json(b), 3)
        .iter()
        .map(|(k, x, y)| format!("`{k}` is {x} in one and {y} in the other"))
        .collect::<Vec<_>>()
        .join("; ")
}
