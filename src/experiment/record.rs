//! What a sweep knows of each run beside its outputs: `<run>.run.json`, the fingerprint of
//! the inputs the run's files were made from, and its error if it failed. A run's files are
//! results of a plan only while this record says so: the record is removed before a run
//! starts and written after its files are committed, so a kill between the two leaves no
//! record, and the run is run again.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::fingerprint::scene_without_paths;
use super::table::ComparisonFigures;
use super::{Outcome, RunResult, SweepRun, result_of};
use crate::output::write_atomically;
use crate::runner::{OutputPaths, RunOptions, run_batch, run_scene};
use crate::summary::Summary;
use std::sync::atomic::AtomicBool;

/// The record of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// [`super::fingerprint::run_fingerprint`] of the run's inputs.
    pub fingerprint: String,
    /// Why the run failed (its robot could not be loaded, a file could not be written); none
    /// if it ran.
    pub error: Option<String>,
}

impl RunRecord {
    /// `<dir>/<name>.run.json`.
    pub fn path(dir: &Path, name: &str) -> PathBuf {
        dir.join(format!("{name}.run.json"))
    }

    /// The record of run `name` in `dir`, if there is one that parses.
    pub fn read(dir: &Path, name: &str) -> Option<RunRecord> {
        serde_json::from_str(&crate::input::read_document(&Self::path(dir, name)).ok()?).ok()
    }

    /// Writes it (atomically) as the record of run `name` in `dir`.
    pub fn write(&self, dir: &Path, name: &str) -> anyhow::Result<()> {
        write_atomically(&Self::path(dir, name), serde_json::to_string_pretty(self)?)?;
        Ok(())
    }

    /// Removes the record of run `name` in `dir`, if any: from now on, its files are not the
    /// results of any plan.
    pub fn forget(dir: &Path, name: &str) -> anyhow::Result<()> {
        let path = Self::path(dir, name);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(anyhow::anyhow!("cannot remove {}: {e}", path.display()))
            }
            _ => Ok(()),
        }
    }
}

/// Runs one run of a sweep into `options.out_dir` and records it: its result, or
/// [`Outcome::Failed`] with the error.
pub fn run_one(
    run: &SweepRun,
    fingerprint: &str,
    options: &RunOptions,
    interrupt: &AtomicBool,
) -> Outcome {
    let dir = &options.out_dir;
    let name = &run.scene.name;
    // Until the record is written again, the run's files are not results of this plan.
    if let Err(e) = RunRecord::forget(dir, name) {
        return Outcome::Failed(format!("{e:#}"));
    }
    let result = (|| -> anyhow::Result<RunResult> {
        let (model, _) = run
            .robot
            .as_ref()
            .as_ref()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let report = run_scene(&run.scene, model, options, interrupt, |_| {})?;
        let comparison = report
            .comparison
            .as_ref()
            .map(|(c, _)| ComparisonFigures::of(c));
        Ok(result_of(&report.summary, comparison.as_ref()))
    })();
    record_outcome(result, fingerprint, dir, name)
}

/// Runs `members` (each a run and its fingerprint) in one world and records each, unless every
/// one of them is kept (then their kept results, unless `force`). A batch's runs depend on
/// each other's company, so a batch with any run to do runs whole.
pub fn run_batch_of(
    members: &[(&SweepRun, &str)],
    options: &RunOptions,
    force: bool,
    interrupt: &AtomicBool,
) -> Vec<Outcome> {
    if !force {
        let kept: Option<Vec<Outcome>> = (members.iter())
            .map(|(run, fingerprint)| kept_result(run, fingerprint, options).map(Outcome::Kept))
            .collect();
        if let Some(kept) = kept {
            return kept;
        }
    }
    if interrupt.load(std::sync::atomic::Ordering::Relaxed) {
        return members.iter().map(|_| Outcome::NotStarted).collect();
    }
    let dir = &options.out_dir;
    let mut outcomes: Vec<Option<Outcome>> = vec![None; members.len()];
    let mut runnable = Vec::new();
    for (k, (run, _)) in members.iter().enumerate() {
        // Until the record is written again, the run's files are not results of this plan.
        if let Err(e) = RunRecord::forget(dir, &run.scene.name) {
            outcomes[k] = Some(Outcome::Failed(format!("{e:#}")));
            continue;
        }
        match run.robot.as_ref() {
            Ok((model, _)) => runnable.push((k, (&run.scene, model))),
            Err(e) => outcomes[k] = Some(Outcome::Failed(e.clone())),
        }
    }
    let runs: Vec<_> = runnable.iter().map(|(_, r)| *r).collect();
    let reports = match run_batch(&runs, options, interrupt) {
        Ok(reports) => reports,
        Err(e) => runs.iter().map(|_| Err(anyhow::anyhow!("{e:#}"))).collect(),
    };
    for ((k, _), report) in runnable.iter().zip(reports) {
        let (run, fingerprint) = members[*k];
        let result = report.map(|report| {
            let comparison = (report.comparison.as_ref()).map(|(c, _)| ComparisonFigures::of(c));
            result_of(&report.summary, comparison.as_ref())
        });
        outcomes[*k] = Some(record_outcome(result, fingerprint, dir, &run.scene.name));
    }
    outcomes
        .into_iter()
        .map(|o| o.unwrap_or(Outcome::NotStarted))
        .collect()
}

/// Writes the record of run `name` that came out as `result`: its outcome.
fn record_outcome(
    result: anyhow::Result<RunResult>,
    fingerprint: &str,
    dir: &Path,
    name: &str,
) -> Outcome {
    let record = RunRecord {
        fingerprint: fingerprint.to_string(),
        error: result.as_ref().err().map(|e| format!("{e:#}")),
    };
    match (result, record.write(dir, name)) {
        (Ok(result), Ok(())) => Outcome::Ran(result),
        // Its files are written but not recorded: they will be run again.
        (Ok(_), Err(e)) | (Err(e), _) => Outcome::Failed(format!("{e:#}")),
    }
}

/// The result of `run` on disk, if its record has `fingerprint` and no error, its summary is
/// of the same scene and not interrupted, and the files `options` asks for are beside it.
pub fn kept_result(run: &SweepRun, fingerprint: &str, options: &RunOptions) -> Option<RunResult> {
    let record = RunRecord::read(&options.out_dir, &run.scene.name)?;
    if record.fingerprint != fingerprint || record.error.is_some() {
        return None;
    }
    let paths = OutputPaths::new(&options.out_dir, &run.scene);
    let summary = Summary::read(&paths.summary)?;
    let finished = summary.status.finished();
    let scene_of = |s| {
        serde_json::to_value(s)
            .ok()
            .map(|v| scene_without_paths(&v))
    };
    let same_scene = scene_of(&summary.scene)? == scene_of(&run.scene)?;
    let files = (!options.csv || paths.csv.is_file())
        && (!options.rrd || paths.rrd.is_file())
        && (!run.scene.analytic.enabled || paths.compare.is_file());
    (finished && same_scene && files).then(|| with_comparison(&summary, &paths.compare))
}

/// What the table needs of a run's `summary`, with its comparison if `compare_path` has one.
pub fn with_comparison(summary: &Summary, compare_path: &Path) -> RunResult {
    result_of(summary, ComparisonFigures::read(compare_path).as_ref())
}
