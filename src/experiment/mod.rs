//! Sweeps: scenes run over every combination of varied values (μ and any other scene key),
//! many runs in parallel, with one table of their figures of merit, plots drawn from it, and
//! a markdown table of chosen metrics.
//!
//! Each run is the same deterministic [`run_scene`](crate::runner::run_scene) the CLI's `run` does, on its own thread:
//! a run's outputs are bit-identical to `twmr run` with the same overrides. A sweep resumes:
//! a run whose record and summary are on disk for the same inputs (the resolved scene and the
//! content of its robot's URDF and meshes, whatever their paths' spelling, [`fingerprint`]) is
//! not run again. A run that cannot run is a row of the table with its error; the others go
//! on. A sweep shards: `--shard I/N` runs every N-th run, and [`merge`] joins the shards'
//! folders into the table an unsharded sweep gives, if they are of one plan.

mod file;
pub mod fingerprint;
mod merge;
mod names;
mod plan;
mod record;
pub(crate) mod spec;
mod table;
mod variation;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::Context;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::output::write_atomically;
use crate::robot::RobotModel;
use crate::runner::RunOptions;
use crate::sample::Status;
use crate::scene::Scene;
use fingerprint::describe_differences;
pub use merge::merge;
use record::{kept_result, run_batch_of, run_one};
pub use spec::{Axis, ExperimentSpec, PlotRequest, Variation, VariationError};
pub use table::{
    ComparisonFigures, check_metrics, markdown_table, result_of, significant, write_table,
};

/// Most runs a sweep may plan.
pub const MAX_RUNS: usize = 100_000;

/// A robot as a sweep's runs share it, loaded once per distinct `[robot]` table: the model
/// and its [`fingerprint::robot_fingerprint`], or why it could not be loaded.
pub type SharedRobot = Arc<Result<(RobotModel, String), String>>;

/// One run of a sweep: its overrides, its scene and its robot.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// `key=value` of each varied key, in column order (`scene` first when the sweep has
    /// several base scenes).
    pub assignments: Vec<(String, String)>,
    /// The scene with the fixed overrides and these assignments applied.
    pub scene: Scene,
    /// Its robot, loaded when the sweep was planned (a run runs the robot it was planned
    /// with, whatever happens to the URDF meanwhile).
    pub robot: SharedRobot,
}

/// What the sweep folder's `sweep.json` keeps of a plan: enough to write the table and plots
/// again from the runs' summaries ([`merge`]), and to tell another sweep's folder apart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPlan {
    /// The sweep's name.
    pub name: String,
    /// The table's key columns.
    pub keys: Vec<String>,
    /// Each run's name and values, in plan order.
    pub runs: Vec<PlannedRun>,
    /// Plots drawn from the table.
    pub plots: Vec<PlotRequest>,
    /// Metrics of `table.md`.
    pub table: Vec<String>,
    /// Each base scene as resolved with the fixed overrides (`--set`, `[set]`), without its
    /// robot's paths: what tells shards run with different overrides apart, by key.
    pub scenes: Vec<serde_json::Value>,
}

/// A run as [`SweepPlan`] keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// The run's name (its files are `<name>.*`).
    pub name: String,
    /// Its value of each key column.
    pub values: Vec<String>,
    /// [`fingerprint::run_fingerprint`] of its inputs: its resolved scene and its robot's
    /// content.
    pub fingerprint: String,
}

/// A planned sweep: every run, and its folder `<out>/<name>.sweep/`, which holds the runs'
/// files, `sweep.json` (the plan), `table.csv`, `table.md` and the plots.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The runs, in plan order.
    pub runs: Vec<SweepRun>,
    /// The folder of the sweep.
    pub dir: PathBuf,
    /// What is kept of the plan.
    pub plan: SweepPlan,
}

/// Which runs of a sweep this process does: `index`-th of every `count` (`--shard I/N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` with 0 ≤ I < N.
    pub fn parse(s: &str) -> anyhow::Result<Shard> {
        let parsed = s.split_once('/').and_then(|(i, n)| {
            Some((
                i.trim().parse::<usize>().ok()?,
                n.trim().parse::<usize>().ok()?,
            ))
        });
        match parsed {
            Some((index, count)) if index < count => Ok(Shard { index, count }),
            _ => anyhow::bail!(
                "--shard {s}: expected I/N with 0 ≤ I < N (e.g. --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
            ),
        }
    }

    /// Whether run `i` of the plan is this shard's.
    pub fn has(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// What the sweep keeps of a run's summary: its status and its metrics in table order (a few
/// hundred bytes, so that a sweep's memory stays flat in the number of runs).
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// How the run ended.
    pub status: Status,
    /// [`crate::metrics::Metrics::columns`] values, in table order.
    pub metrics: Vec<f64>,
    /// Its analytic-versus-physics figures (`table::comparison_of`); empty without `--compare`.
    pub comparison: Vec<f64>,
}

/// How one run of a sweep came out.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Run now.
    Ran(RunResult),
    /// Its record and summary were on disk for the same inputs, with its files: not run
    /// again.
    Kept(RunResult),
    /// Could not run: its robot could not be loaded, or its files could not be written. The
    /// error, for the table's `error` column; the other runs go on.
    Failed(String),
    /// Not started (the sweep was interrupted first).
    NotStarted,
    /// Another shard's.
    OtherShard,
}

impl Outcome {
    /// The run's result, if it has one.
    pub fn result(&self) -> Option<&RunResult> {
        match self {
            Outcome::Ran(r) | Outcome::Kept(r) => Some(r),
            _ => None,
        }
    }

    /// Whether the run is done (has a result that is not `interrupted`).
    pub fn done(&self) -> bool {
        self.result()
            .is_some_and(|r| !matches!(r.status, Status::Interrupted))
    }
}

impl Sweep {
    /// What changed since the sweep last ran in its folder (its `sweep.json`), as notes for
    /// the user: the keys of the base scenes that differ (old → new) and how many runs' robots
    /// changed. Runs whose inputs changed are run again; this says why.
    pub fn changes_since_last_run(&self) -> Vec<String> {
        let Some(before) = crate::input::read_document(&self.dir.join("sweep.json"))
            .ok()
            .and_then(|text| serde_json::from_str::<SweepPlan>(&text).ok())
        else {
            return Vec::new();
        };
        let mut notes = Vec::new();
        for (old, new) in before.scenes.iter().zip(&self.plan.scenes) {
            if old != new {
                notes.push(format!(
                    "the scene changed since the last sweep in {} ({}): its runs run again",
                    self.dir.display(),
                    describe_differences(old, new)
                ));
            }
        }
        if notes.is_empty() {
            let changed = self
                .plan
                .runs
                .iter()
                .filter(|r| {
                    before
                        .runs
                        .iter()
                        .any(|b| b.name == r.name && b.fingerprint != r.fingerprint)
                })
                .count();
            if changed > 0 {
                notes.push(format!(
                    "the inputs of {changed} runs changed since the last sweep in {} (their robot: the URDF or a mesh): they run again",
                    self.dir.display()
                ));
            }
        }
        notes
    }

    /// Runs this shard's runs (all without one) on `jobs` threads (0: one per core), each as
    /// `twmr run` would with `options` (its `out_dir` replaced by the sweep's folder). A run
    /// whose record and summary are on disk for the same inputs (scene and robot content),
    /// with the files `options` asks for, is kept unless `force`. A run that cannot run is
    /// [`Outcome::Failed`] and the others go on. `on_done` hears how many have finished.
    /// Outcomes come back in plan order; runs not started when `interrupt` was set are
    /// [`Outcome::NotStarted`].
    pub fn run(
        &self,
        options: &RunOptions,
        jobs: usize,
        shard: Option<Shard>,
        force: bool,
        interrupt: &AtomicBool,
        on_done: impl Fn(usize) + Sync,
    ) -> anyhow::Result<Vec<Outcome>> {
        let (options, pool) = self.prepare(options, jobs)?;
        let done = AtomicUsize::new(0);
        Ok(pool.install(|| {
            self.runs
                .par_iter()
                .zip(&self.plan.runs)
                .enumerate()
                .map(|(i, (run, planned))| {
                    if shard.is_some_and(|s| !s.has(i)) {
                        return Outcome::OtherShard;
                    }
                    // A user's law is part of a run's inputs.
                    let fingerprint = match &options.law {
                        Some(law) => format!("{} law={}", planned.fingerprint, law.name),
                        None => planned.fingerprint.clone(),
                    };
                    if !force && let Some(kept) = kept_result(run, &fingerprint, &options) {
                        on_done(done.fetch_add(1, Ordering::Relaxed) + 1);
                        return Outcome::Kept(kept);
                    }
                    if interrupt.load(Ordering::Relaxed) {
                        return Outcome::NotStarted;
                    }
                    let outcome = run_one(run, &fingerprint, &options, interrupt);
                    on_done(done.fetch_add(1, Ordering::Relaxed) + 1);
                    outcome
                })
                .collect()
        }))
    }

    /// [`Self::run`] with the runs stepped `batch` at a time in one world
    /// ([`crate::batch`]; 1: each alone, as `run`). A batch is made of consecutive runs of this
    /// shard that can share a world ([`crate::runner::batches`]), so a run's batch, and with it
    /// its result, depends on the plan, the shard and `batch` only, not on `jobs`. A batch
    /// with any run to do is run whole again, its kept runs with it (they come out the same).
    #[allow(clippy::too_many_arguments)]
    pub fn run_batched(
        &self,
        options: &RunOptions,
        jobs: usize,
        batch: usize,
        shard: Option<Shard>,
        force: bool,
        interrupt: &AtomicBool,
        on_done: impl Fn(usize) + Sync,
    ) -> anyhow::Result<Vec<Outcome>> {
        if batch <= 1 {
            return self.run(options, jobs, shard, force, interrupt, on_done);
        }
        let (options, pool) = self.prepare(options, jobs)?;
        let mine: Vec<usize> = (0..self.runs.len())
            .filter(|&i| shard.is_none_or(|s| s.has(i)))
            .collect();
        let scenes: Vec<&Scene> = mine.iter().map(|&i| &self.runs[i].scene).collect();
        let chunks: Vec<Vec<usize>> = crate::runner::batches(&scenes, batch)
            .into_iter()
            .map(|c| c.into_iter().map(|j| mine[j]).collect())
            .collect();
        let done = AtomicUsize::new(0);
        let fingerprints: Vec<String> = (self.plan.runs.iter())
            .map(|planned| {
                let law = options.law.as_ref().map(|l| format!(" law={}", l.name));
                format!(
                    "{}{} batch={batch}",
                    planned.fingerprint,
                    law.unwrap_or_default()
                )
            })
            .collect();
        let finished: Vec<Vec<(usize, Outcome)>> = pool.install(|| {
            chunks
                .par_iter()
                .map(|chunk| {
                    let members: Vec<(&SweepRun, &str)> = (chunk.iter())
                        .map(|&i| (&self.runs[i], fingerprints[i].as_str()))
                        .collect();
                    let outcomes = run_batch_of(&members, &options, force, interrupt);
                    let n = outcomes
                        .iter()
                        .filter(|o| **o != Outcome::NotStarted)
                        .count();
                    on_done(done.fetch_add(n, Ordering::Relaxed) + n);
                    chunk.iter().copied().zip(outcomes).collect()
                })
                .collect()
        });
        let mut outcomes = vec![Outcome::OtherShard; self.runs.len()];
        for (i, outcome) in finished.into_iter().flatten() {
            outcomes[i] = outcome;
        }
        Ok(outcomes)
    }

    /// The sweep's folder with its plan written, `options` writing into it, and the pool of
    /// `jobs` threads.
    fn prepare(
        &self,
        options: &RunOptions,
        jobs: usize,
    ) -> anyhow::Result<(RunOptions, rayon::ThreadPool)> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("cannot create {}", self.dir.display()))?;
        write_atomically(
            &self.dir.join("sweep.json"),
            serde_json::to_string_pretty(&self.plan)?,
        )?;
        let options = RunOptions {
            out_dir: self.dir.clone(),
            ..options.clone()
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .context("cannot start the worker threads")?;
        Ok((options, pool))
    }

    /// Writes the sweep's outputs from `outcomes`: without a shard, `table.csv`, `table.md`
    /// (if the plan names metrics) and the plots (PNG and SVG; one that cannot be drawn is a
    /// warning); with one, `table.shard-I-of-N.csv` of its runs only. Returns the files
    /// written and the warnings.
    pub fn write_outputs(
        &self,
        outcomes: &[Outcome],
        shard: Option<Shard>,
    ) -> anyhow::Result<(Vec<PathBuf>, Vec<String>)> {
        write_outputs(&self.plan, &self.dir, outcomes, shard)
    }
}

/// See [`Sweep::write_outputs`].
fn write_outputs(
    plan: &SweepPlan,
    dir: &Path,
    outcomes: &[Outcome],
    shard: Option<Shard>,
) -> anyhow::Result<(Vec<PathBuf>, Vec<String>)> {
    let table_path = match shard {
        Some(s) => dir.join(format!("table.shard-{}-of-{}.csv", s.index, s.count)),
        None => dir.join("table.csv"),
    };
    let mut written = vec![write_table(plan, outcomes, &table_path)?];
    let mut warnings = Vec::new();
    if shard.is_some() {
        return Ok((written, warnings));
    }
    if !plan.table.is_empty() {
        let md = markdown_table(plan, outcomes, &plan.table)?;
        written.push(write_atomically(&dir.join("table.md"), md)?);
    }
    for p in &plan.plots {
        for ext in ["png", "svg"] {
            let out = dir.join(format!("{}.{ext}", p.file_stem()));
            match crate::plot::plot_table(&table_path, &p.spec(), &out) {
                Ok(()) => written.push(out),
                Err(e) => warnings.push(format!("plot {}: {e:#}", out.display())),
            }
        }
    }
    Ok((written, warnings))
}
